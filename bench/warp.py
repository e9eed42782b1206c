"""Physics alone, CPU MuJoCo against MuJoCo Warp: worlds x physics steps per second.

Both backends step the same 9-month worlds (settled lying starts, the ``fast`` physics)
under the same recorded uniform commands, new every control step (2 physics steps), and
no learning. CPU MuJoCo runs ``mujoco.rollout`` over all worlds with a persistent thread
pool (one thread per usable core); MuJoCo Warp runs ``mjw.step`` on all worlds at once on
its device (a captured CUDA graph on a GPU). The first Warp run compiles kernels (minutes
on a small CPU; cached in ~/.cache/warp), which the timing excludes.

    python bench/warp.py [--worlds 2 8] [--steps 50] [--device cpu|cuda]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

from infantroll.body import build_model
from infantroll.env.config import RollConfig
from infantroll.env.task import reset_world

# Run as a script, this file's folder is sys.path[0], where ``import warp`` would find
# this file instead of the warp package: drop the folder before anything imports warp
# (only the functions below do).
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]


def _starts(model: mujoco.MjModel, n: int) -> list[mujoco.MjData]:
    cfg = RollConfig()
    out = []
    for i in range(n):
        data = mujoco.MjData(model)
        reset_world(model, data, cfg, np.random.default_rng(i))
        out.append(data)
    return out


def _controls(model: mujoco.MjModel, n: int, steps: int) -> np.ndarray:
    """(n, steps, nu): a new uniform command every 2 physics steps (one control step)."""
    rng = np.random.default_rng(0)
    per_control = rng.uniform(-1, 1, (n, (steps + 1) // 2, model.nu))
    return np.repeat(per_control, 2, axis=1)[:, :steps]


def bench_cpu(model: mujoco.MjModel, n: int, steps: int, threads: int) -> float:
    worlds = _starts(model, n)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    size = mujoco.mj_stateSize(model, spec)
    state = np.empty((n, size))
    for i, data in enumerate(worlds):
        mujoco.mj_getState(model, data, state[i], spec)
    ctrl = _controls(model, n, steps)
    datas = [mujoco.MjData(model) for _ in range(threads)]
    with rollout.Rollout(nthread=threads) as pool:
        pool.rollout([model] * n, datas, state, ctrl[:, :2])  # warm the pool
        start = time.perf_counter()
        pool.rollout([model] * n, datas, state, ctrl)
        wall = time.perf_counter() - start
    return n * steps / wall


def bench_warp(model: mujoco.MjModel, n: int, steps: int, device: str) -> float:
    import mujoco_warp as mjw
    import warp as wp

    from infantroll.env.warp import buffer_sizes

    wp.init()
    ctrl = _controls(model, n, steps).astype(np.float32)
    first = _starts(model, 1)[0]
    nconmax, njmax = buffer_sizes(model)
    with wp.ScopedDevice(device):
        wmodel = mjw.put_model(model)
        wdata = mjw.put_data(model, first, nworld=n, nconmax=nconmax, njmax=njmax)
        control = wp.to_torch(wdata.ctrl)
        mjw.step(wmodel, wdata)  # compile (excluded)
        graph = None
        if wp.get_device(device).is_cuda:
            with wp.ScopedCapture() as capture:
                mjw.step(wmodel, wdata)
                mjw.step(wmodel, wdata)
            graph = capture.graph
        import torch

        ctrl_t = torch.as_tensor(ctrl, device=control.device)
        wp.synchronize_device(device)
        start = time.perf_counter()
        for t in range(0, steps, 2):
            control.copy_(ctrl_t[:, t])
            if graph is not None:
                wp.capture_launch(graph)
            else:
                mjw.step(wmodel, wdata)
                mjw.step(wmodel, wdata)
        wp.synchronize_device(device)
        wall = time.perf_counter() - start
    return n * (steps // 2 * 2) / wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--worlds", type=int, nargs="+", default=[2, 8])
    parser.add_argument("--steps", type=int, default=50, help="physics steps per world")
    parser.add_argument("--device", default=None, help="Warp device (default: cuda if any, "
                        "else cpu)")
    args = parser.parse_args()
    model = build_model(9.0, 9.0, **RollConfig().scene())
    threads = len(os.sched_getaffinity(0))
    device = args.device
    try:
        import warp as wp

        from infantroll.env.warp.ready import quiet_warp

        quiet_warp(wp)
        wp.init()
        device = device or ("cuda" if wp.is_cuda_available() else "cpu")
    except ImportError:
        device = None
    print(f"{'worlds':>7} {'CPU MuJoCo (' + str(threads) + ' threads)':>26} "
          f"{'MuJoCo Warp (' + str(device) + ')':>24} {'ratio':>7}   (worlds x steps/s)")
    for n in args.worlds:
        cpu = bench_cpu(model, n, args.steps, threads)
        if device is None:
            print(f"{n:>7} {cpu:>26,.0f} {'not installed':>24} {'':>7}")
            continue
        gpu = bench_warp(model, n, args.steps, device)
        print(f"{n:>7} {cpu:>26,.0f} {gpu:>24,.0f} {gpu / cpu:>7.2f}", flush=True)


if __name__ == "__main__":
    main()
