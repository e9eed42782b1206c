"""PPO throughput of the training presets, side by side in one run.

Trains each preset for a short budget in a fresh subprocess (so imports, threads and
caches do not leak between them), several times, and prints timesteps/s (median) and
the ratio against the reference stack's 748 timesteps/s (performance anchors; compare
roughly, that number was measured on another machine of this kind).

    python bench/train.py [--steps 30720] [--repeats 3] [--presets paper fast]
    python bench/train.py --presets paper fast fast:ppo.batch_size=256,ppo.learning_rate=6e-4

A preset may carry ``:key=value,...`` overrides (any ``infantroll train --set`` key).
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=30720)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--presets", nargs="+", default=["paper", "fast"])
    args = parser.parse_args()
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
