"""Solver options for the infant scene: speed side by side, and deviation from strict.

Runs the 9-month body lying supine under one fixed seeded open-loop control sequence
(random commands within the force ranges, a new one every 10 ms, 5 s) once per option
set and prints mj_step/s (median of interleaved repeats), the speed ratio against the
strict reference options, and how far each trajectory departs from the strict one:
root orientation error (deg, max over time) and hinge-angle RMS (rad, over time).

    python bench/physics.py [--repeats 3] [--seconds 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco
import numpy as np

from infantroll.body import build_spec
from infantroll.body.pose import place_lying
from infantroll.body.scene import SolverOptions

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


def _controls(model: mujoco.MjModel, seconds: float, seed: int = 0) -> np.ndarray:
    steps = int(round(seconds / 0.01))
    lo, hi = model.actuator_forcerange.T
    return np.random.default_rng(seed).uniform(lo, hi, (steps, model.nu))


def _rollout(model: mujoco.MjModel, controls: np.ndarray) -> tuple[float, np.ndarray]:
    data = mujoco.MjData(model)
    place_lying(model, data, "supine", np.random.default_rng(1).uniform(-0.01, 0.01, 49))
    states = np.empty((len(controls), model.nq))
    start = time.perf_counter()
    for i, ctrl in enumerate(controls):
        data.ctrl[:] = ctrl
        mujoco.mj_step(model, data, nstep=2)
        states[i] = data.qpos
    elapsed = time.perf_counter() - start
    return 2 * len(controls) / elapsed, states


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
    args = parser.parse_args()
    models = {name: _model(opt) for name, opt in CANDIDATES.items()}
    controls = _controls(models["strict (reference)"], args.seconds)
    speeds: dict[str, list[float]] = {name: [] for name in models}
    states: dict[str, np.ndarray] = {}
    for _ in range(args.repeats):  # interleaved so load changes hit every option alike
        for name, model in models.items():
            speed, states[name] = _rollout(model, controls)
            speeds[name].append(speed)
    strict = statistics.median(speeds["strict (reference)"])
    print(f"{'options':52s} {'mj_step/s':>10s} {'x strict':>9s} {'root err deg':>13s}"
          f" {'hinge RMS rad':>14s}")
    for name in models:
        median = statistics.median(speeds[name])
        root, rms = _deviation(states[name], states["strict (reference)"])
        print(f"{name:52s} {median:10.0f} {median / strict:9.2f} {root:13.2e} {rms:14.2e}")


if __name__ == "__main__":
    main()
