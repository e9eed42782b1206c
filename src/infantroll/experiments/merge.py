"""Merging: two specs of one study (their seeds' union), two results folders of it.

A merge (``infantroll experiment merge``) keeps a run held by both folders once when both
copies are the same computation with the same results, and refuses anything else.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from infantroll.atomic import atomic_write_bytes, atomic_write_text
from infantroll.experiments.results_files import ResultsMismatch, _write_json
from infantroll.experiments.spec import ExperimentSpec, spec_from_dict
from infantroll.experiments.stored import load_spec_of, stored_runs, update_results
from infantroll.experiments.versions import _version_difference, held_versions
from infantroll.runfolder import RUN_FILE, RUNS_DIR, SPEC_FILE, VERSIONS_FILE


def _without_seeds(values: dict[str, Any]) -> dict[str, Any]:
    # max_runs bounds a spec's size; it is no setting of the study's runs.
    out = {k: v for k, v in values.items() if k not in ("seeds", "max_runs")}
    out["conditions"] = [{k: v for k, v in c.items() if k != "seeds"}
                         for c in values["conditions"]]
    if "sweep" in out:
        out["sweep"] = {k: v for k, v in out["sweep"].items() if k != "seeds"}
    return out


def spec_differences(a: ExperimentSpec, b: ExperimentSpec) -> list[str]:
    """Settings (other than seeds) in which two specs differ; empty: the same study."""
    da, db = _without_seeds(a.to_dict()), _without_seeds(b.to_dict())
    return sorted(k for k in set(da) | set(db) if da.get(k) != db.get(k))


def _presets(spec: ExperimentSpec) -> list[str]:
    return sorted({c.preset for c in spec.all_conditions()})


def check_same_study(a: ExperimentSpec, b: ExperimentSpec, what: str) -> None:
    """Refuse (one line) two specs that are not the same study with possibly other seeds.

    Raises
    ------
    ResultsMismatch
        Naming the preset, or the settings, that differ.
    """
    if _presets(a) != _presets(b):
        raise ResultsMismatch(f"{what}: presets differ ({_presets(a)} vs {_presets(b)}); "
                              "results of different PPO presets are not one study")
    diff = spec_differences(a, b)
    if diff:
        raise ResultsMismatch(f"{what}: the specs differ in {diff} (studies {a.name!r} and "
                              f"{b.name!r}); only seeds may differ")


def union_spec(a: ExperimentSpec, b: ExperimentSpec) -> ExperimentSpec:
    """``a`` with every seed list the union of ``a``'s and ``b``'s (same study)."""
    check_same_study(a, b, "union of specs")
    da, db = a.to_dict(), b.to_dict()

    def union(x: list[int], y: list[int]) -> list[int]:
        return sorted(set(x) | set(y))

    da["seeds"] = union(da["seeds"], db["seeds"])
    if max(a.max_runs, b.max_runs) != a.max_runs:
        da["max_runs"] = b.max_runs
    for ca, cb in zip(da["conditions"], db["conditions"], strict=True):
        ca["seeds"] = union(ca["seeds"], cb["seeds"])
    if "sweep" in da:
        da["sweep"]["seeds"] = union(da["sweep"]["seeds"], db["sweep"]["seeds"])
    return spec_from_dict(da)


def merge_results(a: Path | str, b: Path | str, out: Path | str) -> Path:
    """Merge two results folders of one study into ``out`` (new, empty, ``a`` or ``b``).

    A run held by both is kept once if both copies are the same computation with the
    same results (costs may differ); otherwise the merge is refused.

    Raises
    ------
    ResultsMismatch
        One line: the specs (other than seeds), presets or versions disagree, a run
        conflicts, or ``out`` holds something else.
    """
    a, b, out = Path(a).resolve(), Path(b).resolve(), Path(out).resolve()
    spec_a, spec_b = load_spec_of(a), load_spec_of(b)
    check_same_study(spec_a, spec_b, f"cannot merge {a} and {b}")
    va, vb = held_versions(a), held_versions(b)
    if va != vb:
        raise ResultsMismatch(f"cannot merge {a} and {b}: versions differ "
                              f"({_version_difference(va, vb)})")
    if out not in (a, b) and out.exists() and any(out.iterdir()):
        raise ResultsMismatch(f"--out {out} is not empty; give a new folder (or A or B)")
    runs_a, runs_b = stored_runs(a), stored_runs(b)
    for stored in [*runs_a.values(), *runs_b.values()]:
        stored.check()  # a damaged copy is neither compared nor copied
    for run in sorted(set(runs_a) & set(runs_b)):
        if not runs_a[run].same_content(runs_b[run]):
            raise ResultsMismatch(f"cannot merge {a} and {b}: run {run} is in both with "
                                  "different results; remove one copy first")
    spec = union_spec(spec_a, spec_b)
    out.mkdir(parents=True, exist_ok=True)
    for run, stored in {**runs_b, **runs_a}.items():
        target = out / RUNS_DIR / run
        if stored.path.resolve() != target:
            _copy_run(stored.path, target)
    atomic_write_text(out / SPEC_FILE, spec.to_toml())
    _write_json(out / VERSIONS_FILE, {"versions": va})
    atomic_write_text(out / ".gitignore", "report/\n")
    update_results(out)
    return out


def _copy_run(src: Path, dst: Path) -> None:
    # Every file atomically, run.json last, as export_run writes them.
    files = sorted(p for p in src.iterdir() if p.is_file() and p.name != RUN_FILE)
    for path in [*files, src / RUN_FILE]:
        atomic_write_bytes(dst / path.name, path.read_bytes())
