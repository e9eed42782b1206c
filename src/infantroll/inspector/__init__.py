"""Inspect recorded rolls in the browser: 3D replay in step with the analysis behind the labels.

:func:`inspect_run` writes one self-contained HTML file or serves the view on 127.0.0.1;
:class:`Recording` computes what it shows (poses by MuJoCo's ``mj_kinematics``, curves
and marks by :mod:`infantroll.analysis`). See docs/inspect.md.
"""

from infantroll.inspector.recording import LABELS, Recording
from infantroll.inspector.view import inspect_run, make_server, write_view

__all__ = ["LABELS", "Recording", "inspect_run", "make_server", "write_view"]
