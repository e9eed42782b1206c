"""The inspector's HTML page: one template for the written file and the local server.

The page imports the vendored bundle (three.js and uPlot, ``data/inspector/vendor.min.js``)
under the bare name ``infantroll-vendor`` through an import map: the server maps it to
its own URL, a written file to a ``data:`` URL, so the file works offline on its own.
"""

from __future__ import annotations

import base64
import json
from functools import cache
from importlib import resources
from typing import Any

VENDOR_FILE = "vendor.min.js"
_ASSETS = ("viewer.js", "viewer.css", "uPlot.min.css", VENDOR_FILE)
#: Colours the page draws with (the screenshot test reads the background from here).
BACKGROUND = "#f4f4f0"
FLOOR = "#d8d4cc"


@cache
def asset(name: str) -> bytes:
    """A file of ``infantroll/data/inspector`` (vendored bundle, viewer code, styles)."""
    if name not in _ASSETS:
        raise FileNotFoundError(f"no inspector asset {name!r}")
    return resources.files("infantroll").joinpath("data", "inspector", name).read_bytes()


def _json_script(value: Any) -> str:
    # "</" would end the script element early; JSON allows the escaped form.
    return json.dumps(value, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")


def page(config: dict[str, Any], *, vendor_url: str | None = None) -> str:
    """The HTML document for ``config`` (see :func:`infantroll.inspector.view.view_config`).

    ``vendor_url`` None embeds the vendored bundle as a ``data:`` URL (a file that works
    without a server); otherwise the page imports it from that URL.
    """
    if vendor_url is None:
        vendor_url = ("data:text/javascript;base64,"
                      + base64.b64encode(asset(VENDOR_FILE)).decode("ascii"))
    config = {**config, "background": BACKGROUND, "floor": FLOOR}
    imports = json.dumps({"imports": {"infantroll-vendor": vendor_url}})
    css = asset("uPlot.min.css").decode() + asset("viewer.css").decode()
    title = f"infantroll inspect · {config['run']} · {config['embodiment']}"
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8">
<title>{_escape(title)}</title>
<link rel="icon" href="data:,">
<style>{css}</style>
<script type="importmap">{imports}</script>
</head><body>
<div id="bar">
  <span id="title"></span>
  <button id="play">play</button>
  <input id="scrub" type="range" min="0" max="0" step="1" value="0" aria-label="frame">
  <span id="clock"></span>
  <label>speed <select id="speed"><option value="0.1">0.1x</option><option value="0.25">0.25x
  </option><option value="0.5">0.5x</option><option value="1" selected>1x</option>
  <option value="2">2x</option></select></label>
  <label><input id="follow" type="checkbox"> follow camera</label>
  <label>layout <select id="layout"><option value="stack">one below another</option>
  <option value="columns">side by side</option><option value="sequence">one after another
  </option></select></label>
  <button id="prev">&lt;</button><button id="next">&gt;</button>
</div>
<div id="main">
  <div id="side"><select id="label" aria-label="label"></select>
    <div id="count"></div><div id="list"></div></div>
  <div id="panels"></div>
</div>
<script type="application/json" id="infantroll-config">{_json_script(config)}</script>
<script type="module">{asset("viewer.js").decode()}</script>
</body></html>
"""


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
