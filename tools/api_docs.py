"""Build the API reference from the docstrings (pdoc), every pdoc warning an error.

    python tools/api_docs.py [OUT]          # default OUT: build/api (open OUT/index.html)

``.ci/run`` runs it, so a docstring that does not render, or a name in ``__all__`` that
does not resolve, fails CI.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import pdoc
import pdoc.render


def main(argv: list[str]) -> int:
    """Write the reference to ``argv[0]`` (default ``build/api``); 1 on any pdoc warning."""
    out = Path(argv[0]) if argv else Path("build/api")
    import infantroll.train as train

    for name in train._FROM_RUN:  # lazily imported names: make them real module members
        getattr(train, name)
    pdoc.render.configure(docformat="numpy", show_source=False)
    with warnings.catch_warnings():
        # pdoc reports unresolved names and unrenderable docstrings as warnings of its
        # own; third-party import warnings are not the reference's concern.
        warnings.filterwarnings("error", module=r"pdoc(\..*)?$")
        pdoc.pdoc("infantroll", "!infantroll.data", output_directory=out)
    print(f"API reference in {out}/index.html")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
