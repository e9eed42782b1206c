"""The view in a real browser: headless Chromium (Debian's package) driven by Playwright.

Skips with one line when no browser or no Playwright is installed (``.ci/run`` installs
both: apt ``chromium``, pip extra ``view``).
"""

import io
import shutil
import threading
import time

import mujoco
import numpy as np
import pytest

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
# Software WebGL (SwiftShader through ANGLE): renders without a GPU.
FLAGS = ["--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"]


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        pytest.skip("no chromium on PATH (apt-get install chromium)")
    sync_api = pytest.importorskip("playwright.sync_api",
                                   reason="playwright not installed (pip install -e '.[view]')")
    with sync_api.sync_playwright() as p:
        chrome = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield chrome
        chrome.close()


def open_view(browser, url):
    """Open ``url``; every console error, page error or failed request is collected."""
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    problems = []
    page.on("console", lambda m: m.type == "error" and problems.append(f"console: {m.text}"))
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url[:80]}"))
    page.on("response", lambda r: r.status >= 400 and problems.append(f"HTTP {r.status} {r.url}"))
    page.goto(url)
    page.wait_for_function("window.infantroll && window.infantroll.ready", timeout=60_000)
    return page, problems


def mujoco_positions(recording, k, frame):
    model, data = recording.model(), None
    data = mujoco.MjData(model)
    data.qpos[:] = recording.states(k)[frame]
    mujoco.mj_kinematics(model, data)
    return data.xpos[1:].copy()


def canvas_rgb(page, panel=0):
    import imageio.v3 as iio

    png = page.locator(".view3d canvas").nth(panel).screenshot()
    return iio.imread(io.BytesIO(png))[..., :3].astype(int)


def test_file_view_shows_mujocos_body_and_the_analysis(browser, recording, tmp_path):
    from infantroll.inspector import write_view

    started = time.perf_counter()
    out = write_view(recording, tmp_path / "view.html", [0, 1])
    page, problems = open_view(browser, out.as_uri())
    assert page.evaluate("window.infantroll.episodes()") == [0, 1]
    last = int(recording.record.length[0])
    for frame in (20, last):  # frame N, then scrub to another
        assert page.evaluate(f"window.infantroll.setFrame({frame})") == frame
        shown = np.array(page.evaluate("window.infantroll.bodyPositions(0)"))
        np.testing.assert_allclose(shown, mujoco_positions(recording, 0, frame), atol=1e-4)
    # Scrubbing with the slider moves the body too.
    page.locator("#scrub").fill("5")
    assert page.evaluate("window.infantroll.frame()") == 5
    shown = np.array(page.evaluate("window.infantroll.bodyPositions(1)"))
    np.testing.assert_allclose(shown, mujoco_positions(recording, 1, 5), atol=1e-4)

    # The body is drawn: where its bodies project, pixels change when it is hidden.
    page.evaluate("window.infantroll.setFrame(20)")
    pixels = np.array(page.evaluate("window.infantroll.bodyPixels(0)")).round().astype(int)
    drawn = canvas_rgb(page)
    page.evaluate("window.infantroll.setBodiesVisible(false, 0)")
    bare = canvas_rgb(page)
    page.evaluate("window.infantroll.setBodiesVisible(true, 0)")
    h, w, _ = drawn.shape
    inside = [(x, y) for x, y in pixels if 0 <= x < w and 0 <= y < h]
    changed = [np.abs(drawn[y, x] - bare[y, x]).sum() > 30 for x, y in inside]
    assert len(inside) == len(pixels) and np.mean(changed) > 0.5
    assert (np.abs(drawn - bare).sum(axis=2) > 30).mean() > 0.01  # a body, not a speck

    # The labels and the analysis marks are on the page.
    text = page.locator(".panel").first.inner_text()
    row = recording.table.iloc[0]
    assert f"support {row['support']}" in text and f"movement {row['movement']}" in text
    assert "T_TR" in text and "83 ms window" in text and "300 mm/s" in text
    assert page.locator(".panel").first.locator(".uplot").count() == 11  # rho + 5 x 2
    page.keyboard.press("ArrowRight")
    assert page.evaluate("window.infantroll.frame()") == 21
    page.locator("#play").click()
    page.wait_for_function("window.infantroll.frame() > 25", timeout=20_000)
    assert problems == []
    print(f"browser check of the file view: {time.perf_counter() - started:.1f} s")


def test_served_view_loads_episodes_on_demand(browser, recording):
    from infantroll.inspector import make_server

    server = make_server(recording, [1], port=0)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        host, port = server.server_address
        page, problems = open_view(browser, f"http://{host}:{port}/")
        assert page.evaluate("window.infantroll.episodes()") == [1]
        page.locator('#list .item[data-episode="0"] input').check()
        page.wait_for_function("window.infantroll.episodes().length == 2", timeout=30_000)
        # Labels and curves come first, the 3D view when the replay is done.
        page.wait_for_function("document.querySelectorAll('.panel .uplot').length == 22",
                               timeout=30_000)
        page.wait_for_function("document.querySelectorAll('.view3d canvas').length == 2",
                               timeout=30_000)
        assert page.evaluate("window.infantroll.setFrame(30)") == 30
        shown = np.array(page.evaluate("window.infantroll.bodyPositions(1)"))
        np.testing.assert_allclose(shown, mujoco_positions(recording, 0, 30), atol=1e-4)
        page.locator("#label").select_option("other")
        listed = page.locator("#list .item").count()
        assert listed == int((recording.table["movement"] == "other").sum())
        assert problems == []
    finally:
        server.shutdown()
        server.server_close()
