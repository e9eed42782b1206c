import numpy as np
import pytest
from scipy.spatial.distance import jensenshannon as scipy_js_distance

from infantroll.analysis.divergence import as_distribution, jensen_shannon

RNG = np.random.default_rng(0)


@pytest.mark.parametrize("base", [2, np.e, 10])
@pytest.mark.parametrize("trial", range(5))
def test_matches_squared_scipy_distance(base, trial):
    p = RNG.random(6)
    q = RNG.random(6) * (RNG.random(6) > 0.3)
    q[0] += 0.1
    assert jensen_shannon(p, q, base) == pytest.approx(scipy_js_distance(p, q, base) ** 2)


def test_default_base_is_two_and_bounded_by_one():
    p, q = [0.2, 0.8, 0.0], [0.5, 0.0, 0.5]
    assert jensen_shannon(p, q) == pytest.approx(scipy_js_distance(p, q, 2) ** 2)
    assert 0.0 <= jensen_shannon(p, q) <= 1.0


def test_zero_for_equal_inputs_even_if_scaled():
    p = np.array([62.8, 32.6, 0.0, 1.2, 0.0, 3.5])
    assert jensen_shannon(p, p) == 0.0
    assert jensen_shannon(p, p / 100) == pytest.approx(0.0, abs=1e-15)


def test_one_for_disjoint_supports_at_base_two():
    assert jensen_shannon([1, 1, 0, 0], [0, 0, 3, 1]) == pytest.approx(1.0)
    assert jensen_shannon([1, 0], [0, 1], base=np.e) == pytest.approx(np.log(2))


def test_symmetric():
    p, q = [1, 2, 3], [3, 1, 1]
    assert jensen_shannon(p, q) == pytest.approx(jensen_shannon(q, p))


@pytest.mark.parametrize(
    ("p", "q", "match"),
    [
        ([0.5, -0.1, 0.6], [0.3, 0.3, 0.4], "non-negative"),
        ([0, 0, 0], [0.3, 0.3, 0.4], "sums to 0"),
        ([0.5, 0.5], [0.3, 0.3, 0.4], "same length"),
        ([], [], "non-empty"),
        ([[0.5, 0.5]], [[0.5, 0.5]], "1-D"),
        ([np.nan, 1.0], [0.5, 0.5], "finite"),
    ],
)
def test_not_distributions_raise(p, q, match):
    with pytest.raises(ValueError, match=match):
        jensen_shannon(p, q)


@pytest.mark.parametrize("base", [1, 0, -2, np.inf])
def test_bad_base_raises(base):
    with pytest.raises(ValueError, match="base"):
        jensen_shannon([1, 0], [0, 1], base)


def test_as_distribution_normalises():
    np.testing.assert_allclose(as_distribution([2, 6]), [0.25, 0.75])


# -- bootstrap intervals ---------------------------------------------------------------
from infantroll.analysis.divergence import bootstrap_jsd  # noqa: E402


def test_bootstrap_is_reproducible_and_brackets_a_large_sample():
    model = np.array([400, 300, 200, 100, 0, 0, 50])
    ref = np.array([300, 300, 250, 150, 0, 0])
    first = bootstrap_jsd(model, ref, 6)
    assert first == bootstrap_jsd(model, ref, 6)
    point = jensen_shannon(model[:6], ref)
    low, high = first
    assert low <= point <= high
    assert high - low < 0.05


def test_bootstrap_interval_widens_with_fewer_rolls():
    ref = np.array([30, 20, 10, 10, 5, 5])
    wide = bootstrap_jsd(np.array([4, 3, 2, 1, 0, 0]), ref, 6)
    narrow = bootstrap_jsd(np.array([400, 300, 200, 100, 0, 0]), ref, 6)
    assert wide[1] - wide[0] > narrow[1] - narrow[0]


def test_bootstrap_without_rolls_is_nan_and_checks_compared():
    assert all(np.isnan(bootstrap_jsd(np.array([0, 0, 5]), np.array([1, 2, 3]), 2)))
    with pytest.raises(ValueError, match="compared"):
        bootstrap_jsd(np.array([1, 2]), np.array([1, 2]), 3)
