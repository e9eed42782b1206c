"""What a checkpoint needs beyond SB3's model file for a bit-identical continuation.

SB3's ``model.zip`` holds the weights, the optimizer and the learner's counters. An
exact continuation also needs the environments (each world's MuJoCo state, reset RNG,
step counters, Monitor episode sums), the global torch / numpy / Python RNG states and
the training log's episode counters. :func:`capture` collects them into a nested dict of
numpy arrays, numbers, strings, lists and dicts; :func:`save_state` writes that as an
``.npz`` of arrays (read back with ``allow_pickle=False``) plus a ``.json`` of the rest,
so loading a checkpoint's state never unpickles anything. The ``.json`` records the
sha256 of the ``.npz`` and of its own state tree, so a truncated or altered state file
is refused (:class:`StateError`), never read as a good one; state files written before
these hashes load unchecked.
"""

from __future__ import annotations

import hashlib
import io
import json
import random
import zipfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from infantroll.atomic import atomic_write_bytes, atomic_write_text
from infantroll.runfolder import STATE_SUFFIXES
from infantroll.train import sb3_state

if TYPE_CHECKING:
    import torch

STATE_FORMAT = 1
_ARRAY = "__array__"


class StateError(ValueError):
    """A checkpoint's state files are missing, corrupt or do not fit this run."""


# -- files -----------------------------------------------------------------------------
def _split(value: Any, arrays: dict[str, np.ndarray], path: str) -> Any:
    if isinstance(value, np.ndarray):
        arrays[path] = value
        return {_ARRAY: path}
    if isinstance(value, dict):
        return {str(k): _split(v, arrays, f"{path}.{k}") for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_split(v, arrays, f"{path}.{i}") for i, v in enumerate(value)]
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, bool | int | float | str):
        return value
    raise TypeError(f"cannot store {type(value).__name__} at {path} without pickling")


def _join(value: Any, arrays: Any) -> Any:
    if isinstance(value, dict):
        if set(value) == {_ARRAY}:
            return arrays[value[_ARRAY]]
        return {k: _join(v, arrays) for k, v in value.items()}
    if isinstance(value, list):
        return [_join(v, arrays) for v in value]
    return value


def state_paths(stem: Path) -> tuple[Path, Path]:
    """The ``.npz`` and ``.json`` files of the state saved under ``stem``."""
    arrays, rest = STATE_SUFFIXES
    return stem.with_name(stem.name + arrays), stem.with_name(stem.name + rest)


def _tree_digest(tree: Any) -> str:
    """sha256 of the state tree in a canonical JSON form (key order does not count)."""
    return hashlib.sha256(json.dumps(tree, sort_keys=True).encode()).hexdigest()


def save_state(stem: Path, state: dict[str, Any]) -> None:
    """Write ``state`` as ``<stem>.state.npz`` (arrays) and ``<stem>.state.json`` (the rest)."""
    arrays: dict[str, np.ndarray] = {}
    tree = _split(state, arrays, "s")
    npz, js = state_paths(stem)
    buffer = io.BytesIO()
    # numpy's stub types **kwds as if a key could be its own allow_pickle flag
    np.savez(buffer, **arrays)  # type: ignore[arg-type]
    payload = buffer.getvalue()
    atomic_write_bytes(npz, payload)
    # The JSON goes last: its presence says the arrays are complete, and its hashes let
    # a load tell a damaged file from a good one.
    atomic_write_text(js, json.dumps({"format": STATE_FORMAT, "state": tree,
                                      "npz_sha256": hashlib.sha256(payload).hexdigest(),
                                      "state_sha256": _tree_digest(tree)}))


def has_state(stem: Path) -> bool:
    """True if both state files of ``stem`` exist."""
    return all(p.is_file() for p in state_paths(stem))


def load_state(stem: Path) -> dict[str, Any]:
    """Read a :func:`save_state` back; no pickles are loaded.

    Raises
    ------
    StateError
        If a file is missing, unreadable, or differs from the hash recorded for it.
    """
    npz, js = state_paths(stem)
    try:
        doc = json.loads(js.read_text())
        payload = npz.read_bytes()
        _check_digests(doc, payload, npz, js)
        with np.load(io.BytesIO(payload), allow_pickle=False) as archive:
            arrays = {k: archive[k] for k in archive.files}
        return _join(doc["state"], arrays)
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile) as err:
        if isinstance(err, StateError):
            raise
        raise StateError(f"the resume state of {stem} is unreadable: {err}") from None


def _check_digests(doc: dict[str, Any], payload: bytes, npz: Path, js: Path) -> None:
    """Refuse state files whose content is not what :func:`save_state` recorded."""
    if "npz_sha256" in doc and hashlib.sha256(payload).hexdigest() != doc["npz_sha256"]:
        raise StateError(f"{npz} differs from the sha256 recorded in {js.name} (truncated "
                         "or altered)")
    if "state_sha256" in doc and _tree_digest(doc["state"]) != doc["state_sha256"]:
        raise StateError(f"{js} differs from the sha256 it records (altered)")


# -- RNGs -----------------------------------------------------------------------------
def rng_state(torch_rng: torch.Generator | None = None,
              numpy_rng: np.random.RandomState | None = None) -> dict[str, Any]:
    """The torch, numpy and Python RNG states (PPO samples actions and minibatches).

    By default torch's and numpy's global generators (a plain run draws from them); a
    cohort member passes its own two. Python's is always the global one.
    """
    import torch

    torch_state = (torch_rng.get_state() if torch_rng is not None
                   else torch.get_rng_state()).numpy().copy()
    name, keys, pos, has_gauss, gauss = (numpy_rng.get_state() if numpy_rng is not None
                                         else np.random.get_state())
    version, internal, gauss_next = random.getstate()
    return {"torch": torch_state,
            "numpy": {"name": name, "keys": keys, "pos": int(pos), "has_gauss": int(has_gauss),
                      "gauss": float(gauss)},
            "python": {"version": version, "internal": np.array(internal, dtype=np.int64),
                       "gauss_next": gauss_next}}


def _numpy_tuple(n: dict[str, Any]) -> tuple[Any, ...]:
    """:func:`rng_state`'s numpy entry as the tuple ``RandomState.set_state`` takes."""
    return (n["name"], np.asarray(n["keys"], dtype=np.uint32), n["pos"], n["has_gauss"],
            n["gauss"])


def _torch_state(state: Any) -> torch.Tensor:
    import torch

    return torch.from_numpy(np.asarray(state, dtype=np.uint8))


def set_rng_state(state: dict[str, Any]) -> None:
    """Restore :func:`rng_state` into the global generators."""
    import torch

    torch.set_rng_state(_torch_state(state["torch"]))
    np.random.set_state(_numpy_tuple(state["numpy"]))
    p = state["python"]
    random.setstate((p["version"], tuple(int(v) for v in p["internal"]), p["gauss_next"]))


def generators(state: dict[str, Any]) -> tuple[torch.Generator, np.random.RandomState]:
    """A torch and a numpy generator continuing :func:`rng_state`'s two streams."""
    import torch

    gen = torch.Generator()
    gen.set_state(_torch_state(state["torch"]))
    rs = np.random.RandomState()
    rs.set_state(_numpy_tuple(state["numpy"]))
    return gen, rs


# -- vectorised envs -------------------------------------------------------------------
_MONITOR_FIELDS = ("rewards", "needs_reset", "episode_returns", "episode_lengths",
                   "episode_times", "total_steps")


def vec_env_state(vec_env: Any) -> dict[str, Any]:
    """State of every world of ``vec_env``.

    A vec env with its own ``get_state()`` (e.g. a batched one) describes itself; a
    ``DummyVecEnv`` of ``Monitor``-wrapped :class:`~infantroll.env.RollEnv` is read env by
    env (MuJoCo and RNG state, and the Monitor's episode sums).
    """
    if callable(getattr(vec_env, "get_state", None)):
        return {"kind": "own", "state": vec_env.get_state()}
    envs = getattr(vec_env, "envs", None)
    if envs is None:
        raise StateError(f"{type(vec_env).__name__} offers no get_state(); cannot save an "
                         "exact resume point")
    out = []
    for env in envs:
        if not callable(getattr(env.unwrapped, "get_state", None)):
            raise StateError(f"{type(env.unwrapped).__name__} offers no get_state(); cannot "
                             "save an exact resume point")
        monitor = {name: getattr(env, name) for name in _MONITOR_FIELDS if hasattr(env, name)}
        monitor["rewards"] = [float(r) for r in monitor.get("rewards", [])]
        out.append({"monitor": monitor, "env": env.unwrapped.get_state()})
    return {"kind": "envs", "envs": out}


def set_vec_env_state(vec_env: Any, state: dict[str, Any]) -> None:
    """Restore :func:`vec_env_state` into a freshly made ``vec_env`` of the same config."""
    if state["kind"] == "own":
        vec_env.set_state(state["state"])
    else:
        envs = getattr(vec_env, "envs", [])
        if len(envs) != len(state["envs"]):
            raise StateError(f"the checkpoint holds {len(state['envs'])} envs; this run has "
                             f"{len(envs)}")
        for env, saved in zip(envs, state["envs"], strict=True):
            for name, value in saved["monitor"].items():
                setattr(env, name, list(value) if isinstance(value, list) else value)
            env.unwrapped.set_state(saved["env"])
    # Loading a model re-seeds its env for the *next* reset; the run being continued had
    # used its seeds up at its first reset already.
    for reset in ("_reset_seeds", "_reset_options"):
        if callable(getattr(vec_env, reset, None)):
            getattr(vec_env, reset)()


# -- the learner -----------------------------------------------------------------------
def capture(model: Any, vec_env: Any, metrics: Any,
            rng: dict[str, Any] | None = None) -> dict[str, Any]:
    """Everything :func:`restore` needs, taken at a rollout boundary.

    ``rng``: the generators' states the run draws from (default: the global ones,
    :func:`rng_state`).
    """
    return {"num_timesteps": int(model.num_timesteps),
            "last_obs": np.asarray(sb3_state.last_obs(model)).copy(),
            "last_episode_starts": np.asarray(sb3_state.last_episode_starts(model)).copy(),
            "rng": rng_state() if rng is None else rng, "vec_env": vec_env_state(vec_env),
            "metrics": metrics.get_state(), "exploration": _exploration_state(model)}


def _exploration_state(model: Any) -> dict[str, Any]:
    # Coloured-noise sequences and their generators (ExplorationPPO); {} for plain PPO.
    get = getattr(model, "exploration_state", None)
    return get() if callable(get) else {}


def restore(model: Any, vec_env: Any, metrics: Any, state: dict[str, Any]) -> None:
    """Put a just-loaded ``model``, its fresh ``vec_env`` and ``metrics`` back in ``state``.

    Call it last before ``model.learn``: loading a model re-seeds the global RNGs.
    """
    if int(state["num_timesteps"]) != int(model.num_timesteps):
        raise StateError(f"the resume state is of timestep {state['num_timesteps']}, the "
                         f"model of {model.num_timesteps}")
    set_vec_env_state(vec_env, state["vec_env"])
    sb3_state.set_rollout_start(model, np.asarray(state["last_obs"]).copy(),
                                np.asarray(state["last_episode_starts"]).copy())
    metrics.set_state(state["metrics"])
    restore_exploration(model, state)
    set_rng_state(state["rng"])


def restore_exploration(model: Any, state: dict[str, Any]) -> None:
    """Put ``model``'s coloured-noise process back as :func:`capture` saved it in ``state``.

    Nothing for plain PPO, or for a state saved without exploration.
    """
    if state.get("exploration") and callable(getattr(model, "set_exploration_state", None)):
        model.set_exploration_state(state["exploration"])
