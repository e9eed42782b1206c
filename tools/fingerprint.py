"""Fingerprint what the package computes, to check a refactor changes no number.

Trains a few small runs (plain and cohort, `paper` and `fast`), evaluates and analyses
them, and writes one JSON of hashes of the numbers: progress.csv without its timing
columns, every weight tensor, the evaluation and analysis tables. Timing, host and
version fields are left out; everything else must be equal bit for bit::

    python tools/fingerprint.py /tmp/before.json      # on the commit before the change
    python tools/fingerprint.py /tmp/after.json       # on the change
    python tools/fingerprint.py --compare /tmp/before.json /tmp/after.json

Runs in about two minutes on one idle core. The numbers depend on the CPU's kernels, so
compare fingerprints made on one machine.
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import sys
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import torch

#: Columns that measure time or machines, not what was computed.
TIMING = ("fps", "wall_s", "cpu_s", "time_s", "seconds", "duration_wall_s")


def _digest(payload: bytes) -> str:
    return hashlib.sha256(payload).hexdigest()[:16]


def _frame(frame: pd.DataFrame) -> dict[str, str]:
    """One hash per column, so an added column shows as just that."""
    keep = [c for c in frame.columns if not any(t in c for t in TIMING)]
    return {c: _digest(frame[[c]].to_csv(index=False).encode()) for c in keep}


def _weights(run: Path) -> dict[str, str]:
    with zipfile.ZipFile(run / "model.zip") as archive:
        state = torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)
    return {k: _digest(v.detach().cpu().numpy().tobytes()) for k, v in sorted(state.items())}


def _tables(folder: Path) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for path in sorted(folder.rglob("*")):
        if path.suffix == ".parquet":
            out[str(path.relative_to(folder))] = _frame(pd.read_parquet(path))
        elif path.suffix == ".csv":
            out[str(path.relative_to(folder))] = _frame(pd.read_csv(path))
        elif path.suffix == ".npz":
            with np.load(path) as arrays:
                out[str(path.relative_to(folder))] = _digest(
                    b"".join(arrays[k].tobytes() for k in sorted(arrays.files)))
    return out


def _run(run: Path) -> dict[str, Any]:
    return {"progress": _frame(pd.read_csv(run / "progress.csv")), "weights": _weights(run),
            "eval": _tables(run / "eval"), "analysis": _tables(run / "analysis")}


def fingerprint(out: Path) -> dict[str, Any]:
    """Train, evaluate and analyse the small runs in ``out``; their hashes by run."""
    from infantroll.analysis.pipeline import analyze_run
    from infantroll.rollouts.evaluate import evaluate
    from infantroll.train import make_config, train
    from infantroll.train.cohort import cohort_configs, train_cohort

    torch.set_num_threads(1)
    small = {"env.max_steps": 150}
    runs: dict[str, Path] = {}
    for preset, steps in (("paper", 4096), ("fast", 4096)):
        config = make_config(9, preset=preset, steps=steps, checkpoint_every=2048,
                             seed=3).with_overrides(small)
        runs[f"plain_{preset}"] = train(config, out / f"plain_{preset}", progress=False)
        members = train_cohort(cohort_configs(config, 2), out / f"cohort_{preset}",
                               progress=False)
        runs.update({f"cohort_{preset}_{m.name}": m for m in members})
    result = {}
    for name, run in runs.items():
        evaluate(run, 3)
        analyze_run(run)
        result[name] = _run(run)
    return result


def compare(a: dict[str, Any], b: dict[str, Any], where: str = "") -> list[str]:
    """The keys whose hashes differ (or that only one side has)."""
    diffs = []
    for key in sorted(set(a) | set(b)):
        if key not in a or key not in b:
            diffs.append(f"{where}{key}: only in {'second' if key not in a else 'first'}")
        elif isinstance(a[key], dict) and isinstance(b[key], dict):
            diffs += compare(a[key], b[key], f"{where}{key}/")
        elif a[key] != b[key]:
            diffs.append(f"{where}{key}: {a[key]} != {b[key]}")
    return diffs


def main(argv: list[str]) -> int:
    """Write a fingerprint, or compare two (exit 1 if they differ)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("paths", nargs="+", type=Path)
    parser.add_argument("--compare", action="store_true")
    args = parser.parse_args(argv)
    if args.compare:
        first, second = (json.loads(p.read_text()) for p in args.paths[:2])
        diffs = compare(first, second)
        print("\n".join(diffs) if diffs else "identical")
        return 1 if diffs else 0
    with tempfile.TemporaryDirectory() as tmp:
        result = fingerprint(Path(tmp))
    args.paths[0].write_text(json.dumps(result, indent=1, sort_keys=True))
    print(f"wrote {args.paths[0]} ({len(result)} runs)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
