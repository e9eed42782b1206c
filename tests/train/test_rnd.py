import numpy as np
import torch

from infantroll.train.rnd import RND


def test_intrinsic_reward_falls_on_states_seen_repeatedly():
    rng = np.random.default_rng(0)
    seen = rng.normal(size=(64, 1, 12))
    rnd = RND(12, seed=0)
    first_reward = rnd.rewards(seen).mean()
    first_error = rnd.error(seen).mean()
    for _ in range(30):
        rnd.update(seen)
    assert rnd.error(seen).mean() < 0.2 * first_error
    assert rnd.rewards(seen).mean() < 0.2 * first_reward
    novel = rng.normal(loc=3.0, size=(64, 1, 12))
    assert rnd.error(novel).mean() > 3 * rnd.error(seen).mean()


def test_networks_are_seeded_without_touching_torch_global_stream():
    torch.manual_seed(123)
    expected = torch.rand(3)
    torch.manual_seed(123)
    a, b = RND(5, seed=1), RND(5, seed=1)
    np.testing.assert_array_equal(torch.rand(3), expected)
    obs = np.ones((2, 3, 5))
    np.testing.assert_array_equal(a.error(obs), b.error(obs))
    assert a.rewards(obs).shape == (2, 3)
