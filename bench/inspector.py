"""How long `infantroll inspect` takes to open a 1000-episode evaluation in a browser.

Evaluates the shipped policy on 4 episodes, tiles them into a 1000-episode recording
(each copy keeps its seed, so the replay still matches it; arrays padded to the 500-step
limit, as any evaluation with one failed episode is) and analyses it with
`infantroll analyze`'s function. Then it starts the real command (`python -m infantroll
inspect RUN --port 0 --no-browser`) and times, in headless Chromium, from the command's
start to the page showing its first episodes (poses and curves drawn).

    PYTHONPATH=src python bench/inspector.py [--episodes 1000] [--keep DIR]
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd


def tiled_run(root: Path, episodes: int) -> Path:
    from infantroll.analysis.pipeline import analyze_run
    from infantroll.report.demo import install_shipped_run
    from infantroll.rollouts.evaluate import evaluate, summarize
    from infantroll.rollouts.records import EvaluationRecord, load_evaluation, save_evaluation

    run = install_shipped_run(root / "run")
    folder = evaluate(run, 4)
    small = load_evaluation(folder)
    pick = np.arange(episodes) % small.n_episodes
    steps = 501

    def pad(a: np.ndarray) -> np.ndarray:
        out = np.full((episodes, steps, *a.shape[2:]), np.nan, dtype=a.dtype)
        out[:, : a.shape[1]] = a[pick]
        return out

    table = small.episodes.iloc[pick].reset_index(drop=True)
    table["episode"] = np.arange(episodes)
    record = EvaluationRecord(table, pad(small.rho), pad(small.ctrl), pad(small.sites),
                              small.lateral_axis[pick], small.length[pick], small.dt)
    save_evaluation(folder, record, summarize(table))
    t = time.perf_counter()
    analyze_run(run)
    print(f"analysed {episodes} episodes in {time.perf_counter() - t:.1f} s")
    return run


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process so far (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def open_time(run: Path) -> dict[str, float]:
    from playwright.sync_api import sync_playwright

    flags = ["--headless=new", "--no-sandbox", "--enable-unsafe-swiftshader",
             "--use-angle=swiftshader"]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=flags)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        errors: list[str] = []
        page.on("console", lambda m: m.type == "error" and errors.append(m.text))
        start = time.perf_counter()
        env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1] / "src")}
        proc = subprocess.Popen([sys.executable, "-m", "infantroll", "inspect", str(run),
                                 "--port", "0", "--no-browser"], stdout=subprocess.PIPE,
                                text=True, env=env)
        try:
            line = proc.stdout.readline()
            url = re.search(r"http://\S+", line).group(0)
            served = time.perf_counter()
            page.goto(url)
            page.wait_for_function("window.infantroll && window.infantroll.opened")
            opened, opened_cpu = time.perf_counter(), cpu_seconds(proc.pid)
            page.wait_for_function("document.querySelectorAll('.panel .uplot').length >= 11",
                                   timeout=120_000)
            curves = time.perf_counter()
            page.wait_for_function("window.infantroll.ready", timeout=120_000)
            ready, ready_cpu = time.perf_counter(), cpu_seconds(proc.pid)
            listed = page.locator("#list .item").count()
            page.locator('#list .item[data-episode="999"] input').check()
            page.wait_for_function("document.querySelectorAll('.view3d canvas').length == 3")
            another = time.perf_counter()
        finally:
            proc.terminate()
            proc.wait(timeout=10)
            browser.close()
    if errors:
        raise RuntimeError(f"console errors: {errors}")
    return {"command_to_url_s": served - start, "command_to_page_with_list_s": opened - start,
            "command_to_first_labels_and_curves_s": curves - start,
            "command_to_first_episodes_in_3d_s": ready - start,
            "command_cpu_s_until_page": opened_cpu, "command_cpu_s_until_drawn": ready_cpu,
            "load_average_1min": os.getloadavg()[0],
            "listed_episodes": listed, "one_more_episode_s": another - ready}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--keep", type=Path, default=None,
                        help="Build the recording here and reuse it on later calls.")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = args.keep or Path(tmp)
        run = root / "run"
        if not (run / "analysis" / "summary.json").is_file():
            run = tiled_run(root, args.episodes)
        size = sum(f.stat().st_size for f in (run / "eval").rglob("*") if f.is_file())
        print(f"recording: {args.episodes} episodes, {size / 1e6:.1f} MB on disk")
        print(pd.Series(open_time(run)).to_string())


if __name__ == "__main__":
    main()
