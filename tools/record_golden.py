"""Record the default env's golden trajectory for the installed MuJoCo version.

Run it only with code that passes ``test_default_env_steps_exactly_as_before_the_switches``
on an earlier MuJoCo version's file, so each file is linked to the env before the
switches existed (tests/env/test_switches.py says how the chain works)::

    python tools/record_golden.py            # writes tests/env/data/default_env_mujoco-X.npz
"""

from __future__ import annotations

import importlib.util
import platform
import sys
from pathlib import Path
from types import ModuleType

import mujoco
import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _test_module() -> ModuleType:
    # The trajectory is defined once, in the test that checks it.
    spec = importlib.util.spec_from_file_location("golden_test",
                                                  ROOT / "tests" / "env" / "test_switches.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main() -> int:
    """Write the installed version's file; exit 2 if it exists."""
    test = _test_module()
    path = test.golden_path(mujoco.__version__)
    if path.exists():
        print(f"{path} exists; delete it first to record it again", file=sys.stderr)
        return 2
    arrays: dict[str, np.ndarray] = {"mujoco": np.array(mujoco.__version__),
                                     "machine": np.array(platform.machine())}
    for key, (age, start) in test.GOLDEN_CASES.items():
        arrays[f"{key}_obs"], arrays[f"{key}_reward"] = test.golden_series(age, start)
    np.savez_compressed(path, **arrays)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
