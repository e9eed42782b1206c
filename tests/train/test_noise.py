import numpy as np
import pytest
from scipy import signal

from infantroll.train.noise import ColoredNoiseProcess, NoiseSchedule


def _sequence(beta, length, channels=4, seed=0):
    process = ColoredNoiseProcess(beta, channels, length, seed=seed)
    return np.stack([process.sample()[0] for _ in range(length)])


@pytest.mark.parametrize("beta", [0.0, 0.5, 1.0])
def test_power_spectrum_slope_is_minus_beta(beta):
    x = _sequence(beta, 2**14)
    f, power = signal.welch(x, axis=0, nperseg=2048)
    band = (f > 1 / 512) & (f < 0.25)  # away from the finite-size ends of the spectrum
    slope = np.polyfit(np.log(f[band]), np.log(power[band].mean(axis=1)), 1)[0]
    assert abs(slope + beta) < 0.1, slope
    assert abs(x.var() - 1) < 0.1


def test_sequences_are_per_env_per_episode_and_seeded():
    a = ColoredNoiseProcess(1.0, 3, 50, seed=7, n_envs=2)
    b = ColoredNoiseProcess(1.0, 3, 50, seed=7, n_envs=2)
    first = np.stack([a.sample() for _ in range(10)])
    np.testing.assert_array_equal(first, np.stack([b.sample() for _ in range(10)]))
    assert not np.allclose(first[:, 0], first[:, 1])  # envs independent
    a.reset(np.array([True, False]))
    b_next = b.sample()
    a_next = a.sample()
    np.testing.assert_array_equal(a_next[1], b_next[1])  # env 1 continues its sequence
    assert not np.allclose(a_next[0], b_next[0])  # env 0 starts a fresh one
    other = ColoredNoiseProcess(1.0, 3, 50, seed=8, n_envs=2)
    assert not np.allclose(other.sample(), first[0])


def test_a_sequence_that_runs_out_continues_with_a_fresh_one():
    process = ColoredNoiseProcess(0.5, 2, 5, seed=0)
    samples = np.stack([process.sample() for _ in range(12)])
    assert samples.shape == (12, 1, 2) and np.isfinite(samples).all()
    with pytest.raises(ValueError, match="3 flags for 1 envs"):
        process.reset(np.ones(3, dtype=bool))


def test_schedule_runs_from_start_to_end_and_stays_there():
    schedule = NoiseSchedule(0.69, 0.88, 1000)
    assert schedule.beta_at(0) == pytest.approx(0.69)
    assert schedule.beta_at(500) == pytest.approx(0.785)
    assert schedule.beta_at(1000) == pytest.approx(0.88)
    assert schedule.beta_at(5000) == pytest.approx(0.88)
