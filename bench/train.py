"""PPO throughput of the training presets, side by side in one run.

Trains each preset for a short budget in a fresh subprocess (so imports, threads and
caches do not leak between them), several times, and prints timesteps/s (median) and
the ratio against the reference stack's 748 timesteps/s (performance anchors; compare
roughly, that number was measured on another machine of this kind).

    python bench/train.py [--steps 30720] [--repeats 3] [--presets paper fast]
    python bench/train.py --presets paper fast fast:ppo.batch_size=256,ppo.learning_rate=6e-4

A preset may carry ``:key=value,...`` overrides (any ``infantroll train --set`` key).

    python bench/train.py --exploration [--presets paper fast] [--steps 8192]

measures each exploration option (pink noise, the infant schedule, gSDE, RND) as a
throughput ratio to the same preset without it, all in one run (see ``exploration``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile

MIMO_ANCHOR = 748.0
_CHILD = """
import json, sys, time
from infantroll.train import make_config, train
variant, steps, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
preset, _, extra = variant.partition(":")
overrides = dict(kv.split("=") for kv in extra.split(",") if kv)
overrides = {k: float(v) if "." in v or "e" in v else int(v) for k, v in overrides.items()}
cfg = make_config(9, preset=preset, steps=steps, checkpoint_every=10**9).with_overrides(overrides)
start = time.perf_counter()
train(cfg, out, progress=False)
print(json.dumps({"fps": steps / (time.perf_counter() - start)}))
"""


def measure(preset: str, steps: int) -> float:
    """Timesteps per second of one fresh training process (setup included)."""
    with tempfile.TemporaryDirectory() as tmp:
        result = subprocess.run([sys.executable, "-c", _CHILD, preset, str(steps), f"{tmp}/r"],
                                capture_output=True, text=True, check=True)
    return float(json.loads(result.stdout.strip().splitlines()[-1])["fps"])


#: Exploration options of issue 12, as ``--set`` overrides.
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
        print(f"{'option':8s} {'timesteps/s':>12s} {'x none':>7s}  all runs")
        for name, values in rates.items():
            median = statistics.median(values)
            runs = " ".join(f"{v:.0f}" for v in values)
            print(f"{name:8s} {median:12.0f} {median / base:7.2f}  {runs}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=30720)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--presets", nargs="+", default=["paper", "fast"])
    parser.add_argument("--exploration", action="store_true",
                        help="ratio of each exploration option to its preset without it")
    args = parser.parse_args()
    if args.exploration:
        exploration(args.presets, args.steps, args.repeats)
        return
    rates: dict[str, list[float]] = {p: [] for p in args.presets}
    for _ in range(args.repeats):
        for preset in args.presets:
            rates[preset].append(measure(preset, args.steps))
    base = statistics.median(rates[args.presets[0]])
    width = max(len(p) for p in rates)
    print(f"{'preset':{width}s} {'timesteps/s':>12s} {'x ' + args.presets[0]:>9s}"
          f" {'x MIMo 748':>11s}")
    for preset, values in rates.items():
        median = statistics.median(values)
        print(f"{preset:{width}s} {median:12.0f} {median / base:9.2f}"
              f" {median / MIMO_ANCHOR:11.2f}")


if __name__ == "__main__":
    main()
