import numpy as np
import pytest

from infantroll.analysis.filtering import lowpass, min_filter_length

FS = 100.0
T = np.arange(400) / FS


def test_constant_passes_unchanged():
    out = lowpass(np.full(T.size, 3.5), fs=FS)
    np.testing.assert_allclose(out[20:-20], 3.5, rtol=1e-12)


def test_removes_most_of_a_20_hz_sine():
    x = np.sin(2 * np.pi * 20.0 * T)
    out = lowpass(x, fs=FS, cutoff_hz=6.0)
    core = slice(50, -50)
    assert np.abs(out[core]).max() < 0.1 * np.abs(x[core]).max()


def test_keeps_a_slow_sine_and_has_no_phase_lag():
    x = np.sin(2 * np.pi * 1.0 * T)
    out = lowpass(x, fs=FS)
    np.testing.assert_allclose(out[50:-50], x[50:-50], atol=0.01)


def test_filters_along_the_given_axis():
    x = np.stack([np.full(T.size, 1.0), np.sin(2 * np.pi * 20.0 * T)], axis=0)
    out = lowpass(x, fs=FS, axis=1)
    assert out.shape == x.shape
    np.testing.assert_allclose(out[0], 1.0)


@pytest.mark.parametrize(
    ("x", "kwargs", "match"),
    [
        (np.ones(min_filter_length() - 1), {}, "samples"),
        (np.float64(1.0), {}, "scalar"),
        (np.ones(50), {"cutoff_hz": 50.0}, "Nyquist"),
        (np.ones(50), {"fs": 0.0}, "fs"),
        (np.ones(50), {"cutoff_hz": -1.0}, "cutoff_hz"),
        (np.ones(50), {"order": 0}, "order"),
        (np.ones(50), {"axis": 2}, "axis"),
        (np.array([1.0, np.nan] * 20), {}, "NaN"),
    ],
)
def test_bad_inputs_raise(x, kwargs, match):
    with pytest.raises(ValueError, match=match):
        lowpass(x, **{"fs": FS, **kwargs})
