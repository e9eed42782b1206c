import numpy as np
import pytest

from infantroll.train.state import (
    StateError,
    load_state,
    save_state,
    set_vec_env_state,
    state_paths,
    vec_env_state,
)


def test_state_files_round_trip_without_pickles(tmp_path):
    state = {"a": np.arange(3.0), "nested": {"n": 2**100, "s": "PCG64", "none": None,
                                             "list": [np.zeros((2, 2), np.float32), 1.5]}}
    save_state(tmp_path / "step", state)
    back = load_state(tmp_path / "step")
    np.testing.assert_array_equal(back["a"], state["a"])
    assert back["nested"]["n"] == 2**100 and back["nested"]["none"] is None
    assert back["nested"]["list"][0].dtype == np.float32
    with pytest.raises(TypeError, match="without pickling"):
        save_state(tmp_path / "bad", {"x": object()})
    state_paths(tmp_path / "step")[1].write_text("{")
    with pytest.raises(StateError, match="unreadable"):
        load_state(tmp_path / "step")


class _OwnState:
    """A vec env that describes itself (as a batched env does)."""

    def __init__(self):
        self.state = {"t": np.array([1, 2])}

    def get_state(self):
        return self.state

    def set_state(self, state):
        self.state = state


def test_a_vec_env_with_its_own_state_is_asked_for_it():
    env, fresh = _OwnState(), _OwnState()
    fresh.state = None
    set_vec_env_state(fresh, vec_env_state(env))
    np.testing.assert_array_equal(fresh.state["t"], [1, 2])


def test_rng_state_of_given_generators_continues_their_streams():
    """A cohort member's generators saved by ``rng_state`` and rebuilt by ``generators``
    draw what the originals draw next; without arguments it reads the global ones."""
    import torch

    from infantroll.train.state import generators, rng_state, set_rng_state

    gen, rs = torch.Generator().manual_seed(3), np.random.RandomState(4)
    torch.randn(5, generator=gen)
    rs.standard_normal()  # leaves a cached Gaussian (has_gauss) to carry over
    saved = rng_state(gen, rs)
    again_gen, again_rs = generators(saved)
    assert torch.equal(torch.randn(7, generator=again_gen), torch.randn(7, generator=gen))
    assert np.array_equal(again_rs.standard_normal(9), rs.standard_normal(9))
    torch.manual_seed(1)
    np.random.seed(2)
    before = rng_state()
    want = torch.rand(3), np.random.rand(3)
    set_rng_state(before)
    assert torch.equal(torch.rand(3), want[0]) and np.array_equal(np.random.rand(3), want[1])
    global_gen, global_rs = generators(before)
    assert torch.equal(torch.rand(3, generator=global_gen), want[0])
    assert np.array_equal(global_rs.rand(3), want[1])
