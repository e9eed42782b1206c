"""Solver options for the infant scene: speed side by side, and deviation from strict.

Runs the 9-month body lying supine under fixed open-loop control sequences once per
option set and prints mj_step/s (median of interleaved repeats), the speed ratio against
the strict reference options, and how far each trajectory departs from the strict one:
root orientation error (deg, max over time) and hinge-angle RMS (rad, over time).

Control regimes (``--controls``), each a new command every control step (10 ms):

* ``uniform``: seeded uniform random commands within the force ranges;
* ``gaussian``: what an untrained SB3 policy sends, N(0, 1) clipped to the force ranges
  (about a third of the commands sit at each limit);
* ``policy``: the shipped trained 9-month policy's commands (recorded closed-loop in the
  env, episodes restarted as the env does; replayed open-loop);
* ``zero``: no command (the body lies still).

The table also gives the mean number of contacts and constraint rows per step, which is
what the Jacobian choice acts on. Only the first two candidates run under every regime
unless ``--all`` is given.

    python bench/physics.py [--repeats 3] [--seconds 5] [--controls uniform gaussian policy zero]
"""

from __future__ import annotations

import argparse
import statistics
import time
from pathlib import Path

import mujoco
import numpy as np

from infantroll.body import build_spec
from infantroll.body.pose import place_lying
from infantroll.body.scene import SolverOptions

PRETRAINED = Path(__file__).resolve().parents[1] / "src/infantroll/data/pretrained/body9_act9_seed0"
REGIMES = ("uniform", "gaussian", "policy", "zero")

CANDIDATES: dict[str, SolverOptions] = {
    "strict (reference)": SolverOptions(),
    "sparse Jacobian [fast default]": SolverOptions(jacobian="sparse"),
    "MuJoCo defaults (auto Jacobian, 100 it, tol 1e-8)": SolverOptions(
        jacobian="auto", iterations=100, tolerance=1e-8),
    "sparse + implicitfast": SolverOptions(jacobian="sparse", integrator="implicitfast"),
    "sparse + tol 1e-6": SolverOptions(jacobian="sparse", tolerance=1e-6),
    "sparse + 10 iterations": SolverOptions(jacobian="sparse", iterations=10),
    "sparse + pyramidal cone": SolverOptions(jacobian="sparse", cone="pyramidal"),
    "sparse + CG solver": SolverOptions(jacobian="sparse", solver="cg"),
}


def _model(options: SolverOptions) -> mujoco.MjModel:
    spec = build_spec(9)
    options.apply(spec.option)
    return spec.compile()


def _policy_controls(steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Commands of the shipped policy over ``steps`` env steps, and the reset flags."""
    from infantroll.env import RollEnv
    from infantroll.rollouts.episode import load_policy

    act = load_policy(PRETRAINED / "model.zip")
    env = RollEnv(body_age=9)
    obs, _ = env.reset(seed=0)
    controls, resets = np.empty((steps, env.model.nu)), np.zeros(steps, dtype=bool)
    for i in range(steps):
        controls[i] = np.clip(act(obs), -1, 1)
        obs, _, terminated, truncated, _ = env.step(controls[i])
        if terminated or truncated:
            resets[i] = True
            obs, _ = env.reset()
    return controls, resets


def _controls(model: mujoco.MjModel, regime: str, seconds: float,
              seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    steps = int(round(seconds / 0.01))
    lo, hi = model.actuator_forcerange.T
    rng = np.random.default_rng(seed)
    no_resets = np.zeros(steps, dtype=bool)
    if regime == "uniform":
        return rng.uniform(lo, hi, (steps, model.nu)), no_resets
    if regime == "gaussian":
        return np.clip(rng.standard_normal((steps, model.nu)), lo, hi), no_resets
    if regime == "zero":
        return np.zeros((steps, model.nu)), no_resets
    if regime == "policy":
        return _policy_controls(steps)
    raise SystemExit(f"--controls {regime!r}; allowed: {', '.join(REGIMES)}")


def _place(model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
    place_lying(model, data, "supine", rng.uniform(-0.01, 0.01, model.njnt - 1))
    mujoco.mj_step(model, data, nstep=30)  # settle, as the env does


def _rollout(model: mujoco.MjModel, controls: np.ndarray,
             resets: np.ndarray) -> tuple[float, np.ndarray, float, float]:
    data = mujoco.MjData(model)
    rng = np.random.default_rng(1)
    _place(model, data, rng)
    states = np.empty((len(controls), model.nq))
    ncon = nefc = 0
    elapsed = 0.0
    for i, ctrl in enumerate(controls):
        data.ctrl[:] = ctrl
        start = time.perf_counter()
        mujoco.mj_step(model, data, nstep=2)
        elapsed += time.perf_counter() - start
        ncon += data.ncon
        nefc += data.nefc
        states[i] = data.qpos
        if resets[i]:
            _place(model, data, rng)
    n = len(controls)
    return 2 * n / elapsed, states, ncon / n, nefc / n


def _deviation(states: np.ndarray, reference: np.ndarray) -> tuple[float, float]:
    angles = []
    for q, r in zip(states[:, 3:7], reference[:, 3:7]):
        diff = np.zeros(3)
        mujoco.mju_subQuat(diff, q, r)
        angles.append(np.degrees(np.linalg.norm(diff)))
    rms = float(np.sqrt(np.mean((states[:, 7:] - reference[:, 7:]) ** 2)))
    return float(np.max(angles)), rms


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--controls", nargs="+", default=list(REGIMES))
    parser.add_argument("--all", action="store_true", help="every candidate in every regime")
    args = parser.parse_args()
    models = {name: _model(opt) for name, opt in CANDIDATES.items()}
    strict_name = "strict (reference)"
    for regime in args.controls:
        controls, resets = _controls(models[strict_name], regime, args.seconds)
        names = list(models) if args.all or regime == args.controls[0] else list(models)[:2]
        speeds: dict[str, list[float]] = {name: [] for name in names}
        states: dict[str, np.ndarray] = {}
        rows: dict[str, tuple[float, float]] = {}
        for _ in range(args.repeats):  # interleaved so load changes hit every option alike
            for name in names:
                speed, states[name], ncon, nefc = _rollout(models[name], controls, resets)
                speeds[name].append(speed)
                rows[name] = (ncon, nefc)
        strict = statistics.median(speeds[strict_name])
        print(f"\ncontrols: {regime} ({len(controls)} control steps, "
              f"{int(resets.sum())} resets)")
        print(f"{'options':52s} {'mj_step/s':>10s} {'x strict':>9s} {'root err deg':>13s}"
              f" {'hinge RMS rad':>14s} {'contacts':>9s} {'rows':>6s}")
        for name in names:
            median = statistics.median(speeds[name])
            root, rms = _deviation(states[name], states[strict_name])
            print(f"{name:52s} {median:10.0f} {median / strict:9.2f} {root:13.2e} "
                  f"{rms:14.2e} {rows[name][0]:9.1f} {rows[name][1]:6.1f}")


if __name__ == "__main__":
    main()
