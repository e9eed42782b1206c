"""Rebuild docs/inspect.png: the inspector on the shipped policy's first three episodes.

PYTHONPATH=src python tools/inspect_screenshot.py   # needs chromium and playwright
"""

import tempfile
from pathlib import Path

from playwright.sync_api import sync_playwright

from infantroll.analysis.pipeline import analyze_run
from infantroll.inspector import inspect_run
from infantroll.report.demo import install_shipped_run
from infantroll.rollouts.evaluate import evaluate

FLAGS = ["--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"]

with tempfile.TemporaryDirectory() as tmp:
    run = install_shipped_run(Path(tmp) / "run")
    evaluate(run, 3)
    analyze_run(run)
    html = inspect_run(run, out=Path(tmp) / "view.html")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=FLAGS)
        page = browser.new_page(viewport={"width": 1280, "height": 800})
        page.goto(html.as_uri())
        page.wait_for_function("window.infantroll && window.infantroll.ready", timeout=60_000)
        page.evaluate("window.infantroll.setFrame(38)")
        out = Path(__file__).parents[1] / "docs" / "inspect.png"
        page.screenshot(path=str(out))
        browser.close()
    print(f"wrote {out} ({out.stat().st_size / 1e3:.0f} KB)")
