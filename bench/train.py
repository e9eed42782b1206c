"""PPO throughput side by side in one run: plain SB3 against the training presets.

Each measurement is a fresh process pinned to one core (``taskset -c CORE``) with one
torch thread:

* ``plain SB3``: ``PPO("MlpPolicy", RollEnv(), learning_rate=3e-4)`` (SB3 wraps the env
  in Monitor + DummyVecEnv), timesteps / wall seconds of ``learn``;
* every preset: ``infantroll train --preset P``, timesteps / wall seconds from the run's
  ``meta.json`` (``timesteps`` / ``wall_s_last_session``, the figure that counts for a
  run);

repeated ``--repeats`` times in alternation, each repeat ending with the machine figure:
``--side-by-side`` (default 2) ``fast`` runs started together, one per core, their
timesteps/s summed, against one plain-SB3 run alone. Printed: medians with ranges, the
ratio of the medians to plain SB3's, and the median of the per-repeat ratios (each
set-up against the plain-SB3 run of its own repeat, minutes apart), which a machine
whose speed drifts between repeats moves less.

    python bench/train.py [--steps 20480] [--repeats 3] [--presets paper fast]
    python bench/train.py --presets paper fast fast:ppo.batch_size=512,ppo.learning_rate=2e-3

A preset may carry ``:key=value,...`` overrides (any ``infantroll train --set`` key).

    python bench/train.py --exploration [--presets paper fast] [--steps 8192]

measures each exploration option (pink noise, the infant schedule, gSDE, RND) as a
throughput ratio to the same preset without it, all in one run (see ``exploration``).
    python bench/train.py --cohort [--cohort-sizes paper=16 fast=8] [--cohort-steps 2048]
                          [--cohort-processes 1]

measures the user's command, ``infantroll train --cohort K --preset P`` (a subprocess, as
typed: one pinned process per usable core, docs/cohort.md; ``--cohort-processes N``
measures it with ``--processes N`` too): per preset, the timesteps/s of all K models
together (the members' ``meta.json``: all timesteps over the longest session) against two
plain runs of the preset side by side (one per core, summed), and the machine's physics
limit measured in the same run (each core stepping half of the same K x N worlds through
``CohortWorlds`` in a pinned process of its own, with recorded controls of an untrained
policy, no learning), each figure also as a share of that limit. Every figure is the
median over ``--repeats``, alternated.

    python bench/train.py --cohort-scaling 1 2 4 8 16 32 [--cohort-preset paper]

prints the scaling curve of ``infantroll train --cohort K --processes 1`` (one process,
its physics threaded over all cores, one stacked group): timesteps/s of all K models, per
CPU second of the process, and each as a ratio to K = 1.

Every table prints the CPU's capability (``torch.backends.cpu.get_cpu_capability()``:
``avx2``, ``avx512``, ...) beside its ratios: the stacked matmuls and the update are
slower relative to the physics on a CPU without AVX-512.

Needs ``taskset`` (util-linux); the machine should be otherwise idle, and timings on a
shared machine are noisy: compare only numbers from the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

_PLAIN = """
import json, sys, time, torch
torch.set_num_threads(1)
from stable_baselines3 import PPO
from infantroll.env import RollEnv
model = PPO("MlpPolicy", RollEnv(), learning_rate=3e-4, seed=0, device="cpu")
start, cpu = time.perf_counter(), time.process_time()
model.learn(int(sys.argv[1]))
wall, cpu = time.perf_counter() - start, time.process_time() - cpu
print(json.dumps({"fps": model.num_timesteps / wall, "cpu": model.num_timesteps / cpu}))
"""


def _env() -> dict[str, str]:
    src = str(Path(__file__).resolve().parents[1] / "src")
    path = os.environ.get("PYTHONPATH")
    return {**os.environ, "PYTHONPATH": src if not path else f"{src}{os.pathsep}{path}",
            "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _preset_command(variant: str, steps: int, out: Path) -> list[str]:
    preset, _, extra = variant.partition(":")
    sets = [arg for kv in extra.split(",") if kv for arg in ("--set", kv)]
    return [sys.executable, "-m", "infantroll", "train", "--preset", preset, "--seed", "0",
            "--steps", str(steps), "--checkpoint-every", str(10**9), "--out", str(out),
            "--no-progress", *sets]


def _rate_of_run(out: Path) -> tuple[float, float]:
    meta = json.loads((out / "meta.json").read_text())
    return (meta["timesteps"] / meta["wall_s_last_session"],
            meta["timesteps"] / meta["cpu_s_last_session"])


def _start(variant: str, steps: int, core: int, out: Path) -> subprocess.Popen[str]:
    if variant == "plain SB3":
        cmd = [sys.executable, "-c", _PLAIN, str(steps)]
    else:
        cmd = _preset_command(variant, steps, out)
    return subprocess.Popen(["taskset", "-c", str(core), *cmd], env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _finish(proc: subprocess.Popen[str], variant: str, out: Path) -> tuple[float, float]:
    stdout, stderr = proc.communicate()
    if proc.returncode:
        raise SystemExit(f"{variant} failed:\n{stderr[-2000:]}")
    if variant == "plain SB3":
        result = json.loads(stdout.strip().splitlines()[-1])
        return float(result["fps"]), float(result["cpu"])
    return _rate_of_run(out)


def measure(variant: str, steps: int, core: int = 0) -> tuple[float, float]:
    """(timesteps per wall second, per CPU second) of one fresh process on ``core``."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        return _finish(_start(variant, steps, core, out), variant, out)


def side_by_side(variant: str, steps: int, cores: list[int]) -> tuple[float, float]:
    """Summed timesteps/s (wall, CPU) of one ``variant`` run per core, started together."""
    with tempfile.TemporaryDirectory() as tmp:
        outs = [Path(tmp) / f"run{c}" for c in cores]
        procs = [_start(variant, steps, c, o) for c, o in zip(cores, outs, strict=True)]
        results = [_finish(p, variant, o) for p, o in zip(procs, outs, strict=True)]
        return sum(r[0] for r in results), sum(r[1] for r in results)


#: Exploration options, as ``--set`` overrides.
EXPLORATION_OPTIONS = {"pink": "ppo.noise_beta=1.0", "infant": "ppo.noise_schedule=infant",
                       "gsde": "ppo.use_sde=true", "rnd": "ppo.intrinsic=rnd"}
_EXPLORATION_CHILD = """
import json, sys, time, tomllib
from infantroll.train import make_config, train
preset, overrides, steps, out = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
def value(raw):
    try:
        return tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        return raw
sets = dict(kv.split("=") for kv in overrides.split(",") if kv)
cfg = make_config(9, preset=preset, steps=steps, checkpoint_every=10**9).with_overrides(
    {k: value(v) for k, v in sets.items()})
start = time.perf_counter()
train(cfg, out, progress=False)
print(json.dumps({"fps": steps / (time.perf_counter() - start)}))
"""


def measure_exploration(preset: str, overrides: str, steps: int) -> float:
    """Timesteps per second of one fresh training process with ``overrides``."""
    with tempfile.TemporaryDirectory() as tmp:
        result = subprocess.run([sys.executable, "-c", _EXPLORATION_CHILD, preset, overrides,
                                 str(steps), f"{tmp}/r"], capture_output=True, text=True,
                                check=True)
    return float(json.loads(result.stdout.strip().splitlines()[-1])["fps"])


def exploration(presets: list[str], steps: int, repeats: int) -> None:
    """Print each exploration option's throughput as a ratio to its preset without it.

    Variants are interleaved within each repeat, so a load change on a shared machine
    hits them alike; medians over repeats.
    """
    variants = {"none": "", **EXPLORATION_OPTIONS}
    for preset in presets:
        rates: dict[str, list[float]] = {v: [] for v in variants}
        for _ in range(repeats):
            for name, overrides in variants.items():
                rates[name].append(measure_exploration(preset, overrides, steps))
        base = statistics.median(rates["none"])
        print(f"preset {preset}: {steps} timesteps, {repeats} repeats")
        print(f"{'option':8s} {'timesteps/s':>12s} {'x none':>7s} {'cpu':>8s}  all runs")
        for name, values in rates.items():
            median = statistics.median(values)
            runs = " ".join(f"{v:.0f}" for v in values)
            print(f"{name:8s} {median:12.0f} {median / base:7.2f} {cpu_capability():>8s}"
                  f"  {runs}")


_PHYSICS_CHILD = """
import json, sys, time
import numpy as np
from infantroll.env.cohort import CohortWorlds
from infantroll.env.config import RollConfig
k, n, steps = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
worlds = CohortWorlds([RollConfig()] * k, n)
worlds.seed(list(range(k)))
worlds.reset()
space = worlds.action_space
# An untrained policy's actions: mean ~0 and unit standard deviation, clipped as SB3 does.
rng = np.random.default_rng(0)
controls = np.clip(rng.standard_normal((steps, k, n, space.shape[0])), space.low,
                   space.high).astype(np.float32)
start, cpu = time.perf_counter(), time.process_time()
for action in controls:
    worlds.step(action)
wall, cpu = time.perf_counter() - start, time.process_time() - cpu
print(json.dumps({"fps": k * n * steps / wall, "cpu": k * n * steps / cpu}))
"""


def _pinned_children(code: str, cores: list[int], *args: object) -> float:
    """Summed timesteps/s of one child per core, started together, each pinned to its
    core with ``taskset`` (so a cohort's physics pool has one thread)."""
    procs = [subprocess.Popen(["taskset", "-c", str(c), sys.executable, "-c", code,
                               *map(str, args)], env=_env(),
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for c in cores]
    total = 0.0
    for proc in procs:
        out, err = proc.communicate()
        if proc.returncode:
            raise SystemExit(f"bench child failed:\n{err[-2000:]}")
        total += float(json.loads(out.strip().splitlines()[-1])["fps"])
    return total


def _cohort_command(preset: str, k: int, steps: int, out: Path,
                    processes: int | None) -> list[str]:
    """``infantroll train --cohort K``, as a user types it (``processes``: None, the
    command's default)."""
    placed = [] if processes is None else ["--processes", str(processes)]
    return [sys.executable, "-m", "infantroll", "train", "--cohort", str(k), "--preset",
            preset, "--seed", "0", "--steps", str(steps), "--checkpoint-every", str(10**9),
            "--out", str(out), "--no-progress", *placed]


def measure_cohort(preset: str, k: int, steps: int,
                   processes: int | None = None) -> tuple[float, float]:
    """(timesteps per wall second, per CPU second) of all members of one cohort command.

    Read from the members' ``meta.json`` as a plain run's figure is: all members'
    timesteps over the longest member session; per CPU second, over the CPU time of its
    processes (the members of a group share theirs).
    """
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "cohort"
        result = subprocess.run(_cohort_command(preset, k, steps, out, processes),
                                env=_env(), capture_output=True, text=True)
        if result.returncode:
            raise SystemExit(f"cohort of {k} {preset} failed:\n{result.stderr[-2000:]}")
        metas = [json.loads(m.read_text()) for m in sorted(out.glob("seed*/meta.json"))]
    timesteps = sum(m["timesteps"] for m in metas)
    wall = max(m["wall_s_last_session"] for m in metas)
    cpu = {m["cohort"].get("group", 0): m["cpu_s_last_session"] for m in metas}
    return timesteps / wall, timesteps / sum(cpu.values())


def _placement_name(processes: int | None) -> str:
    if processes is None:
        return "default: a process per core"
    return f"--processes {processes}"


def cohorts(sizes: list[str], steps: int, repeats: int,
            processes: list[int | None]) -> None:
    """Print each cohort command's timesteps/s against two plain runs and the physics
    limit.

    ``processes``: the cohort command is measured with each of these ``--processes``
    (None: the command's default, one per usable core).
    """
    from infantroll.train.config import ppo_preset

    capability = cpu_capability()
    for item in sizes:
        preset, _, k_text = item.partition("=")
        k, n = int(k_text), ppo_preset(preset).n_envs
        names = {f"cohort{p}": f"train --cohort {k} ({_placement_name(p)})"
                 for p in processes}
        rates: dict[str, list[float]] = {name: [] for name in names}
        rates.update(two=[], physics=[])
        for _ in range(repeats):  # alternated, so load changes hit every set-up alike
            for p in processes:
                rates[f"cohort{p}"].append(measure_cohort(preset, k, steps, p)[0])
            rates["two"].append(side_by_side(preset, steps, [0, 1])[0])
            # The limit: each core steps half the worlds in a process of its own, so no
            # Python of one half waits for the other's.
            rates["physics"].append(_pinned_children(_PHYSICS_CHILD, [0, 1], k // 2, n,
                                                     max(steps // 8, 64)))
        med = {name: statistics.median(v) for name, v in rates.items()}
        print(f"cohort of {k} {preset} ({k} x {n} worlds), {steps} timesteps per model, "
              f"{repeats} repeats; medians, timesteps/s of all models together; CPU "
              f"capability {capability}")
        print(f"{'set-up':44s} {'timesteps/s':>12s} {'x two runs':>11s} {'of physics':>11s}"
              f" {'cpu':>8s}  all runs")
        names.update(two=f"two {preset} side by side", physics="physics limit (2 pinned)")
        for name, values in rates.items():
            runs = " ".join(f"{v:.0f}" for v in values)
            print(f"{names[name]:44s} {med[name]:12.0f} {med[name] / med['two']:10.2f}x "
                  f"{med[name] / med['physics']:10.0%} {capability:>8s}  {runs}")


def scaling(preset: str, sizes: list[int], steps: int, repeats: int) -> None:
    """Print one process's timesteps/s (wall, CPU) for each cohort size in ``sizes``."""
    capability = cpu_capability()
    rates: dict[int, list[tuple[float, float]]] = {k: [] for k in sizes}
    for _ in range(repeats):  # alternated, so load changes hit every size alike
        for k in sizes:
            rates[k].append(measure_cohort(preset, k, steps, processes=1))
    med = {k: (statistics.median(r[0] for r in v), statistics.median(r[1] for r in v))
           for k, v in rates.items()}
    base = med[sizes[0]]
    print(f"scaling of `infantroll train --cohort K --processes 1 --preset {preset}` (one "
          f"process, its physics threaded over all cores, 1 group), {steps} timesteps per "
          f"model, {repeats} repeats; medians, timesteps/s of all K models together; "
          f"ratios to K = {sizes[0]}")
    print(f"{'K':>4s} {'timesteps/s':>12s} {'ratio':>7s} {'per CPU s':>10s} {'ratio':>7s}"
          f" {'cpu':>8s}")
    for k, (wall, cpu) in med.items():
        print(f"{k:4d} {wall:12.0f} {wall / base[0]:6.2f}x {cpu:10.0f} {cpu / base[1]:6.2f}x"
              f" {capability:>8s}")


def cpu_capability() -> str:
    """The CPU kernels torch runs here (``default``, ``avx2``, ``avx512``, ...): they set
    how fast the stacked matmuls and the update are, so every ratio is printed with it."""
    import torch

    return str(torch.backends.cpu.get_cpu_capability()).lower()


def _row(name: str, values: list[tuple[float, float]], plain: list[tuple[float, float]],
         width: int) -> str:
    wall = [v[0] for v in values]
    cpu = statistics.median(v[1] for v in values)
    med = statistics.median(wall)
    base = (statistics.median(p[0] for p in plain), statistics.median(p[1] for p in plain))
    paired = statistics.median(v[0] / p[0] for v, p in zip(values, plain, strict=True))
    return (f"{name:{width}s} {med:12.0f} {min(wall):7.0f}-{max(wall):<7.0f}"
            f" {med / base[0]:8.2f}x {paired:8.2f}x {cpu:10.0f} {cpu / base[1]:8.2f}x"
            f" {cpu_capability():>8s}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20480)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--presets", nargs="+", default=["paper", "fast"])
    parser.add_argument("--core", type=int, default=0, help="core for the pinned runs")
    parser.add_argument("--side-by-side", type=int, default=2,
                        help="fast runs started together, one per core (0: skip)")
    parser.add_argument("--exploration", action="store_true",
                        help="ratio of each exploration option to its preset without it")
    parser.add_argument("--cohort", action="store_true",
                        help="cohort training against two plain runs and the physics limit")
    parser.add_argument("--cohort-sizes", nargs="+", default=["paper=16", "fast=8"],
                        help="PRESET=K cohorts to measure")
    parser.add_argument("--cohort-steps", type=int, default=2048,
                        help="timesteps per model (and per side-by-side run)")
    parser.add_argument("--cohort-processes", type=int, nargs="+", metavar="N",
                        help="also measure the cohort command with --processes N (default: "
                        "only as typed, one process per usable core)")
    parser.add_argument("--cohort-scaling", type=int, nargs="+", metavar="K",
                        help="the scaling curve over these cohort sizes (one process each)")
    parser.add_argument("--cohort-preset", default="paper",
                        help="preset of the --cohort-scaling cohorts")
    args = parser.parse_args()
    if args.exploration:
        exploration(args.presets, args.steps, args.repeats)
        return
    if args.cohort_scaling:
        scaling(args.cohort_preset, args.cohort_scaling, args.cohort_steps, args.repeats)
        return
    if args.cohort:
        cohorts(args.cohort_sizes, args.cohort_steps, args.repeats,
                [None, *(args.cohort_processes or [])])
        return
    variants = ["plain SB3", *args.presets]
    rates: dict[str, list[tuple[float, float]]] = {v: [] for v in variants}
    together: list[tuple[float, float]] = []
    cores = list(range(args.side_by_side))
    for _ in range(args.repeats):  # alternated, so load changes hit every variant alike
        for variant in variants:
            rates[variant].append(measure(variant, args.steps, args.core))
        if cores:
            together.append(side_by_side("fast", args.steps, cores))
    plain = rates["plain SB3"]
    width = max(len(v) for v in [*variants, "fast x2 side by side"]) + 1
    print(f"{args.steps} timesteps per run, {args.repeats} repeats, each pinned to core "
          f"{args.core}, one torch thread; medians, wall range, ratio of medians to plain SB3's, "
          "'paired' = median of per-repeat ratios to that repeat's plain SB3; "
          "'per CPU s' = timesteps per second of the process's own CPU time (robust to "
          "a shared machine)")
    print(f"{'set-up':{width}s} {'timesteps/s':>12s} {'range':^15s} {'ratio':>9s}"
          f" {'paired':>9s} {'per CPU s':>10s} {'ratio':>9s} {'cpu':>8s}")
    for variant in variants:
        print(_row(variant, rates[variant], plain, width))
    if together:
        name = f"fast x{args.side_by_side} side by side"
        print(_row(name, together, plain, width) + " (sum over the runs; machine figure)")


if __name__ == "__main__":
    main()
