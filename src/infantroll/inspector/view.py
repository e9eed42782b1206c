"""``infantroll inspect``: write the view to one HTML file, or serve it on 127.0.0.1."""

from __future__ import annotations

import json
import re
import threading
from collections import OrderedDict
from collections.abc import Callable, Sequence
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

from infantroll.atomic import atomic_write_text
from infantroll.inspector.page import VENDOR_FILE, asset, page
from infantroll.inspector.recording import LABELS, Recording

#: Episodes one written file may hold (each embeds its poses and curves); the server
#: loads any number on demand.
MAX_FILE_EPISODES = 24
#: Episodes the page opens at first (more are picked from its list).
INITIAL_PANELS = 2
_EPISODE_URL = re.compile(r"^/api/(episode|poses)/(\d+)\.json$")


def view_config(recording: Recording, selected: Sequence[int], labels: Sequence[str] = (),
                *, embedded: dict[int, Any] | None = None) -> dict[str, Any]:
    """What the page needs besides the per-episode data (index, model, choices).

    ``embedded`` holds the episodes of a written file; None means they are fetched
    from the server (``api/episode/K.json``). The server's index lists every episode,
    a file's only the ones it holds.
    """
    index = recording.index()
    if embedded is not None:
        index = [index[k] for k in selected]
    return {
        "run": recording.run_dir.name, "embodiment": recording.embodiment,
        "dt": recording.dt, "labels_from": recording.labels_from,
        "timing_convention": recording.options.timing_convention,
        "scene": recording.scene(), "index": index,
        "initial": list(selected[:INITIAL_PANELS]),
        "label": labels[0] if len(labels) == 1 else "", "label_choices": list(LABELS),
        "episodes": None if embedded is None else {str(k): v for k, v in embedded.items()},
    }


def write_view(recording: Recording, out: Path | str, selected: Sequence[int],
               labels: Sequence[str] = ()) -> Path:
    """Write a self-contained HTML view of the ``selected`` episodes to ``out``."""
    if not selected:
        raise ValueError("no episode selected: nothing to write")
    if len(selected) > MAX_FILE_EPISODES:
        raise ValueError(f"{len(selected)} episodes selected; a file holds at most "
                         f"{MAX_FILE_EPISODES}: pick some with --episode or --label, or leave "
                         "out --out to browse them all from the local server")
    embedded = {k: recording.episode(k) for k in selected}
    out = Path(out)
    atomic_write_text(out, page(view_config(recording, selected, labels, embedded=embedded)))
    return out


class _Cache:
    """The last few episodes' view data (a replay takes a fraction of a second)."""

    def __init__(self, make: Callable[[int], dict[str, Any]], size: int = 16) -> None:
        self._make, self._size = make, size
        self._items: OrderedDict[int, bytes] = OrderedDict()
        # One computation at a time: a request for an episode being prefetched waits for
        # it instead of computing it twice.
        self._lock = threading.Lock()

    def __call__(self, k: int) -> bytes:
        with self._lock:
            if k not in self._items:
                self._items[k] = json.dumps(self._make(k), separators=(",", ":"),
                                            allow_nan=False).encode()
                while len(self._items) > self._size:
                    self._items.popitem(last=False)
            self._items.move_to_end(k)
            return self._items[k]


def make_server(recording: Recording, selected: Sequence[int], labels: Sequence[str] = (),
                *, host: str = "127.0.0.1", port: int = 8765) -> InspectorServer:
    """An HTTP server for the view; episodes are replayed when the page asks for them.

    Routes: ``/`` (the page, with the index of every episode), ``/vendor.min.js``,
    ``/api/episode/K.json`` (labels and curves, at once) and ``/api/poses/K.json`` (the
    replayed body poses, once the policy is loaded). Bound to ``host`` (127.0.0.1: this
    machine only); port 0 picks a free one (``server.server_address``).
    """
    html = page(view_config(recording, selected, labels), vendor_url="./" + VENDOR_FILE).encode()
    cached = {"episode": _Cache(lambda k: recording.episode(k, poses=False)),
              "poses": _Cache(recording.body_poses)}
    n = recording.n_episodes

    class Handler(BaseHTTPRequestHandler):
        def do_GET(self) -> None:  # noqa: N802 (http.server's name)
            path = self.path.split("?")[0]
            if path in ("/", "/index.html"):
                self._send(200, "text/html; charset=utf-8", html)
            elif path == "/" + VENDOR_FILE:
                self._send(200, "text/javascript", asset(VENDOR_FILE), cache=True)
            elif (m := _EPISODE_URL.match(path)) and int(m.group(2)) < n:
                try:
                    body = cached[m.group(1)](int(m.group(2)))
                except Exception as err:  # the page shows it; the server keeps serving
                    self._send(500, "text/plain", f"{type(err).__name__}: {err}".encode())
                    return
                self._send(200, "application/json", body)
            else:
                self._send(404, "text/plain", f"not found: {path}".encode())

        def _send(self, code: int, kind: str, body: bytes, cache: bool = False) -> None:
            self.send_response(code)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(body)))
            if cache:
                self.send_header("Cache-Control", "max-age=3600")
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, format: str, *args: Any) -> None:  # noqa: A002
            pass  # one line per request would drown the URL the command printed

    return InspectorServer((host, port), Handler,
                           lambda: _prefetch(cached, list(selected[:INITIAL_PANELS])))


def _prefetch(cached: dict[str, _Cache], first: list[int]) -> None:
    """Compute what the page asks for first, in the order it needs it.

    Labels and curves of the first episodes (no policy needed), then their poses (the
    policy takes seconds to load).
    """
    for kind in ("episode", "poses"):
        for k in first:
            try:
                cached[kind](k)
            except Exception:  # noqa: BLE001 (the page's own request reports it)
                return


class InspectorServer(ThreadingHTTPServer):
    """The view's HTTP server; :meth:`start_prefetch` computes the first episodes ahead."""

    def __init__(self, address: tuple[str, int], handler: type[BaseHTTPRequestHandler],
                 prefetch: Callable[[], None]) -> None:
        super().__init__(address, handler)
        self._prefetch = prefetch

    def start_prefetch(self) -> None:
        """Compute the first episodes in the background (while the browser opens)."""
        threading.Thread(target=self._prefetch, daemon=True, name="inspector-prefetch").start()


def inspect_run(run_dir: Path | str, *, episodes: Sequence[int] = (),
                embodiment: str | None = None, labels: Sequence[str] = (),
                out: Path | str | None = None, host: str = "127.0.0.1", port: int = 8765,
                open_browser: bool = True, echo: Callable[[str], None] = print) -> Path | None:
    """Write (``out``) or serve the inspector view of a run's evaluation episodes.

    Parameters
    ----------
    run_dir
        A run folder, evaluated (``infantroll evaluate``); analysed or not.
    episodes, labels
        Episodes to show (all if none), kept if they carry any of ``labels``
        (:data:`~infantroll.inspector.recording.LABELS`, e.g. ``other``).
    embodiment
        Evaluation folder (default: the trained embodiment's).
    out
        Write a self-contained HTML file here and return its path; None serves the view
        until interrupted (Ctrl-C) and returns None.
    host, port, open_browser
        Server address (127.0.0.1: only this machine) and whether to open a browser.
    echo
        Where the server's address is printed.

    Raises
    ------
    FileNotFoundError, ValueError
        No evaluation, unknown embodiment, episode or label, or nothing selected.
    """
    recording = Recording(run_dir, embodiment)
    try:
        selected = recording.select(episodes, labels)
        if not selected:
            raise ValueError(f"no episode of {recording.embodiment} carries "
                             f"{' or '.join(labels)}; labels come from "
                             f"{recording.labels_from}")
        if out is not None:
            return write_view(recording, out, selected, labels)
        server = make_server(recording, selected, labels, host=host, port=port)
        server.start_prefetch()
        bound = server.server_address[0]  # typed str | bytes: socketserver serves AF_UNIX too
        bound_host = bound.decode() if isinstance(bound, bytes | bytearray) else bound
        url = f"http://{bound_host}:{server.server_address[1]}/"
        echo(f"inspecting {len(selected)} of {recording.n_episodes} episodes of "
             f"{recording.embodiment} at {url} (Ctrl-C stops)")
        if open_browser:
            import webbrowser

            webbrowser.open(url)
        try:
            server.serve_forever()
        except KeyboardInterrupt:
            pass
        finally:
            server.server_close()
        return None
    finally:
        recording.close()


#: Rolls one report view per condition shows.
REPORT_EPISODES = 4


def condition_views(exp_dir: Path | str, runs: Any, out_dir: Path | str,
                    ) -> list[tuple[str, Path | None, str]]:
    """One inspector file per main condition of an experiment, for its report.

    For each condition, the lowest-seed finished run with an evaluation of its own
    embodiment: up to :data:`REPORT_EPISODES` included rolls (else its first episodes),
    written to ``out_dir/<condition>.html``. Returns ``(condition, file or None, note)``;
    a condition whose view cannot be made gets None and the reason, never an error.
    """
    from infantroll.runfolder import RUNS_DIR

    exp_dir, out_dir = Path(exp_dir), Path(out_dir)
    done = runs[(runs["role"] == "main") & (runs["status"] == "done")].sort_values("seed")
    views: list[tuple[str, Path | None, str]] = []
    for condition in dict.fromkeys(runs.loc[runs["role"] == "main", "condition"]):
        mine = done[done["condition"] == condition]
        note, path = "no finished run folder with an evaluation", None
        for run in mine["run"]:
            run_dir = exp_dir / RUNS_DIR / run
            if not (run_dir / "eval").is_dir():
                continue
            try:
                recording = Recording(run_dir)
                try:
                    rolls = recording.select(labels=("rolled",))
                    chosen = [k for k in rolls if bool(recording.table["included"].iloc[k])]
                    chosen = (chosen or list(range(recording.n_episodes)))[:REPORT_EPISODES]
                    path = write_view(recording, out_dir / f"{condition}.html", chosen)
                    note = f"{run}, {recording.embodiment}, episodes {chosen}"
                finally:
                    recording.close()
            except (OSError, ValueError, KeyError, RuntimeError) as err:
                note = f"{run}: {err}"
                continue
            break
        views.append((condition, path, note))
    return views

