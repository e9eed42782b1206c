"""One-go GPU measurement for a session with a GPU (about 10 minutes): prints one table.

1. Physics alone: worlds x physics steps/s, CPU MuJoCo against MuJoCo Warp on the GPU,
   for 64 .. 2048 worlds (``bench/warp.py``).
2. Cohort training on the GPU (``ppo.backend = "warp"``): timesteps/s of cohorts of
   K = 1, 2, 4, .. 256 ``fast`` models (the scaling curve) and of K = 90 with ``paper``
   and with ``fast`` (the 90-run main study's size), each from two budgets (1 and 3
   rollouts per model) so that start-up and kernel compilation cancel:
   ``rate = K * (steps_3 - steps_1) / (wall_3 - wall_1)``. The projected study time is
   ``90 * 1e6 / rate`` (the issue's targets: ``paper`` under 15 min, ``fast`` under 5 min
   on one H100). All models here are 9-month ones; the main study mixes 1, 3, 6 and
   9-month bodies, whose worlds cost about the same physics.

3. With ``--learning`` (after the rest; minutes more): a cohort of 16 ``paper`` seeds
   (0-15) at 9 months trained to 1e6 timesteps on the GPU into ``--runs``, then
   ``bench/learning.py`` on them, with docs/learning.md's 34 CPU ``paper`` seeds as the
   reference (``bench/learning_paper_reference.csv``) for its sign, log-rank and Fisher
   tests (``--reference-runs`` adds CPU run folders to the same table).

Needs the ``gpu`` extra and the cohort trainer (``infantroll train --cohort K``); without
the latter only part 1 runs, and the table says so.

    python bench/gpu_study.py [--device cuda] [--quick] [--learning --runs runs/gpu_paper]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCALING = (1, 2, 4, 8, 16, 32, 64, 128, 256)
STUDY_RUNS, STUDY_TIMESTEPS = 90, 1_000_000
ROLLOUT = 2048  # timesteps per rollout per model, both presets


def _run(cmd: list[str], timeout: float) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=timeout,
                          check=False)


def has_cohort() -> bool:
    """Whether this checkout's CLI has ``train --cohort``."""
    out = _run([sys.executable, "-m", "infantroll", "train", "--help"], 120)
    return "--cohort" in out.stdout


def physics(device: str, worlds: list[int]) -> str:
    out = _run([sys.executable, "bench/warp.py", "--device", device, "--steps", "200",
                "--worlds", *map(str, worlds)], 300)
    return out.stdout if out.returncode == 0 else f"physics bench failed:\n{out.stderr[-2000:]}"


def cohort_wall(preset: str, k: int, rollouts: int, device: str, out: Path) -> float:
    """Wall seconds of one cohort training of ``k`` models for ``rollouts`` rollouts."""
    cmd = [sys.executable, "-m", "infantroll", "train", "--cohort", str(k), "--seed", "0",
           "--preset", preset, "--steps", str(rollouts * ROLLOUT), "--checkpoint-every",
           str(10**9), "--out", str(out), "--no-progress", "--set", "ppo.backend=warp",
           "--set", f"ppo.warp_device={device}"]
    start = time.perf_counter()
    result = _run(cmd, 600)
    wall = time.perf_counter() - start
    if result.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed: {result.stderr.strip()[-500:]}")
    meta = json.loads((out / "seed0" / "meta.json").read_text())
    if int(meta["timesteps"]) < rollouts * ROLLOUT:
        raise RuntimeError(f"{out} stopped at {meta['timesteps']} timesteps")
    return wall


def cohort_rate(preset: str, k: int, device: str, tmp: Path) -> float:
    """Timesteps/s of the whole cohort in steady state (start-up cancels)."""
    short = cohort_wall(preset, k, 1, device, tmp / f"{preset}_{k}_1")
    long = cohort_wall(preset, k, 3, device, tmp / f"{preset}_{k}_3")
    return k * 2 * ROLLOUT / max(long - short, 1e-9)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cuda")
    parser.add_argument("--quick", action="store_true",
                        help="K up to 16 and 64..256 worlds only (a smoke test)")
    parser.add_argument("--learning", action="store_true",
                        help="also train 16 paper seeds at 9 months to 1e6 (part 3)")
    parser.add_argument("--runs", type=Path, default=Path("runs/gpu_paper"),
                        help="cohort folder of part 3")
    parser.add_argument("--reference-runs", type=Path, nargs="*", default=[],
                        help="CPU paper run folders for bench/learning.py's tests")
    args = parser.parse_args()
    worlds = [64, 256] if args.quick else [64, 256, 1024, 2048]
    scaling = [k for k in SCALING if not args.quick or k <= 16]
    start = time.perf_counter()
    print("== physics alone (worlds x physics steps/s) ==", flush=True)
    print(physics(args.device, worlds), flush=True)
    if not has_cohort():
        print("cohort training: not measured (this checkout has no `train --cohort`)")
        return
    with tempfile.TemporaryDirectory() as tmp_dir:
        tmp = Path(tmp_dir)
        print(f"== cohort training on {args.device} (timesteps/s, all models) ==")
        print(f"{'preset':>7} {'K':>5} {'timesteps/s':>12} {'per model':>10}", flush=True)
        for k in scaling:
            rate = cohort_rate("fast", k, args.device, tmp)
            print(f"{'fast':>7} {k:>5} {rate:>12,.0f} {rate / k:>10,.0f}", flush=True)
        print(f"== the {STUDY_RUNS}-run main study ({STUDY_TIMESTEPS:.0e} timesteps each) ==")
        for preset, target in (("paper", 15), ("fast", 5)):
            rate = cohort_rate(preset, STUDY_RUNS, args.device, tmp)
            minutes = STUDY_RUNS * STUDY_TIMESTEPS / rate / 60
            print(f"{preset:>7}: {rate:>10,.0f} timesteps/s -> {minutes:6.1f} min "
                  f"(target < {target} min)", flush=True)
    print(f"(measured in {time.perf_counter() - start:.0f} s)", flush=True)
    if args.learning:
        learning(args.device, args.runs, args.reference_runs)


def learning(device: str, runs: Path, reference: list[Path]) -> None:
    """Part 3: 16 paper seeds at 9 months on the GPU, then bench/learning.py's tables."""
    cmd = [sys.executable, "-m", "infantroll", "train", "--cohort", "16", "--seed", "0",
           "--preset", "paper", "--out", str(runs), "--no-progress", "--set",
           "ppo.backend=warp", "--set", f"ppo.warp_device={device}"]
    start = time.perf_counter()
    result = subprocess.run(cmd, cwd=ROOT, check=False)
    if result.returncode:
        print(f"learning: {' '.join(cmd)} failed")
        return
    print(f"== learning: 16 paper seeds trained in {time.perf_counter() - start:.0f} s ==")
    folders = sorted(runs.glob("seed*")) + list(reference)
    subprocess.run([sys.executable, "bench/learning.py", *map(str, folders),
                    "--reference-csv", "bench/learning_paper_reference.csv"], cwd=ROOT,
                   check=False)


if __name__ == "__main__":
    main()
