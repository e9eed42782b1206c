"""The package versions of a results folder's runs, and how to install them.

One results folder holds runs of one set of versions (``versions.json``); a run or a
folder made with others is refused with the install command that continues it.
"""

from __future__ import annotations

import platform
from collections.abc import Mapping
from pathlib import Path

from infantroll.experiments.results_files import _corrupt, _read_json
from infantroll.runfolder import RUN_FILE, RUNS_DIR, VERSIONS_FILE

#: Packages whose versions must agree between runs of one results folder.
VERSIONED: tuple[str, ...] = ("python", "infantroll", "mujoco", "gymnasium",
                              "stable-baselines3", "torch", "numpy")
#: The constraints file (in a source checkout) pinning the versions the committed study
#: ``results/reproduction`` was made with.
CONSTRAINTS_FILE = "constraints/reproduction.txt"


def held_versions(results: Path | str) -> dict[str, str]:
    """The versions a results folder's runs were made with ({} for a new folder).

    Raises
    ------
    ResultsCorrupt
        If ``versions.json`` is there but holds no ``versions`` table.
    """
    path = Path(results) / VERSIONS_FILE
    values = _read_json(path)
    if path.is_file() and not isinstance(values.get("versions"), dict):
        raise _corrupt(path, 'no "versions" table')
    return dict(values.get("versions", {}))


def _pins(path: Path) -> dict[str, str]:
    """``name==version`` lines of a pip constraints file ({} if there is none)."""
    try:
        lines = path.read_text().splitlines()
    except OSError:
        return {}
    pins = (line.split("#")[0].strip().partition("==") for line in lines)
    return {name.strip().lower(): version.strip() for name, sep, version in pins if sep}


def study_commit(results: Path | str) -> str | None:
    """The git commit of the code that made a results folder's newest run, if recorded."""
    newest: tuple[str, str] | None = None
    for path in sorted((Path(results) / RUNS_DIR).glob(f"*/{RUN_FILE}")):
        meta = _read_json(path)
        commit, finished = meta.get("git_commit"), str(meta.get("finished", ""))
        if commit and (newest is None or finished > newest[0]):
            newest = (finished, str(commit))
    return newest[1] if newest else None


def install_hint(held: Mapping[str, str], commit: str | None = None) -> str:
    """How to install the versions ``held`` (a results folder's), as one clause.

    Names :data:`CONSTRAINTS_FILE` when it pins exactly these versions (the committed
    study's), else lists them. Local version labels (``+cpu``) are not pip's to pin.
    Where infantroll's own version differs from this one, its code is part of the
    install: a worktree at ``commit`` (the study's, :func:`study_commit`), installed with
    this checkout's constraints file.
    """
    def plain(version: str) -> str:
        return version.split("+")[0]

    target, code = ".", ""
    ours = current_versions()["infantroll"]
    if commit and held.get("infantroll") not in (None, "unknown", ours):
        target = f"../infantroll-{held['infantroll']}"
        code = f"git worktree add {target} {commit[:12]} && "
    pins = _pins(Path(__file__).resolve().parents[3] / CONSTRAINTS_FILE)
    pinned = [k for k in VERSIONED if k in pins]
    if pinned and all(plain(held.get(k, "")) == pins[k] for k in pinned):
        torch = f"pip install torch=={pins['torch']} && " if "torch" in pins else ""
        constraints = CONSTRAINTS_FILE if target == "." else Path(
            __file__).resolve().parents[3] / CONSTRAINTS_FILE
        return (f"to continue it, install the code and versions it was made with: {code}"
                f"{torch}pip install -c {constraints} -e {target}")
    packages = " ".join(f"{k}=={plain(held[k])}" for k in VERSIONED[2:]
                        if held.get(k) not in (None, "unknown", "not installed"))
    return (f"to continue it, install the code and versions it was made with (Python "
            f"{held.get('python', 'unknown')}): {code}pip install {packages}"
            + (f" && pip install --no-deps -e {target}" if code else ""))


def normalise_versions(versions: Mapping[str, str]) -> dict[str, str]:
    """The :data:`VERSIONED` packages of a run's ``meta.json`` versions; Python as X.Y."""
    out = {k: str(versions.get(k, "unknown")) for k in VERSIONED}
    out["python"] = ".".join(out["python"].split(".")[:2])
    return out


def current_versions() -> dict[str, str]:
    """:func:`normalise_versions` of this Python environment."""
    from importlib import metadata

    found = {"python": platform.python_version()}
    for pkg in VERSIONED[1:]:
        try:
            found[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            found[pkg] = "not installed"
    return normalise_versions(found)


def version_pairs(a: Mapping[str, str], b: Mapping[str, str]) -> list[tuple[str, str, str]]:
    """(package, version in ``a``, version in ``b``) for each package whose versions differ.

    Every package of either mapping, sorted by name; ``-`` where one of them lacks it.
    """
    return [(k, a.get(k, "-"), b.get(k, "-")) for k in sorted(set(a) | set(b))
            if a.get(k) != b.get(k)]


def _version_difference(a: Mapping[str, str], b: Mapping[str, str]) -> str:
    return ", ".join(f"{k} {a.get(k)} vs {b.get(k)}" for k in VERSIONED if a.get(k) != b.get(k))


