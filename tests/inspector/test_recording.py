import base64
import json
import re
import urllib.error
import urllib.request

import mujoco
import numpy as np
import pandas as pd
import pytest

from infantroll.analysis.patterns import LIMBS, TIMED_LIMBS
from infantroll.inspector import Recording, make_server, write_view
from infantroll.inspector.view import MAX_FILE_EPISODES


def f32(text):
    return np.frombuffer(base64.b64decode(text), dtype="<f4")


def kinematics(model, qpos):
    data = mujoco.MjData(model)
    out = []
    for q in qpos:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        out.append(np.concatenate([data.xpos, data.xquat], axis=1))
    return np.stack(out)


def test_poses_are_mujocos_kinematics_of_the_replayed_states(recording):
    view = recording.episode(0)
    states = recording.states(0)
    assert view["frames"] == len(states) == recording.record.length[0] + 1
    # The replay is the recorded episode: its analysis sites equal the recorded ones.
    assert view["replay_error_m"] < 1e-6
    poses = f32(view["poses"]).reshape(len(states), -1, 7)
    np.testing.assert_allclose(poses, kinematics(recording.model(), states), atol=1e-6)
    assert np.ptp(poses[:, 1:, :3], axis=0).max() > 0.05  # the body moves


def test_marks_and_labels_are_the_analysis_tables(recording, shipped_run):
    table = pd.read_parquet(shipped_run / "analysis" / "episodes.parquet")
    assert recording.labels_from == "analysis/episodes.parquet"
    for k in range(2):
        view, row = recording.episode(k), table.iloc[k]
        a = view["analysis"]
        assert view["labels_agree"]
        assert (a["support"], a["movement"]) == (row["support"], row["movement"])
        assert a["t_torso"] == pytest.approx(row["t_torso"], abs=1e-12)
        assert a["window_s"] == 0.083 and a["threshold_mm_s"] == 300.0
        for limb in LIMBS:
            limb_view = a["limbs"][limb]
            assert limb_view["fit_determined"] == row[f"fit_determined_{limb}"]
            vpeak = row[f"t_vpeak_{limb}"]
            assert (limb_view["t_vpeak"] is None) == bool(np.isnan(vpeak))
            if limb in TIMED_LIMBS:
                assert limb_view["timing_source"] == row[f"timing_source_{limb}"]
                assert limb_view["timing"] == row[f"timing_{limb}"]
        t = f32(a["t"])
        assert t.size == row["n_samples"]
        # The fit curve drawn is the fit's own: its steepest point sits at its midpoint.
        torso = a["limbs"]["TR"]
        assert t[np.argmax(f32(torso["fit_velocity"]))] == pytest.approx(torso["t_mid"], abs=0.011)


def test_select_by_label_and_episode(recording):
    movement = list(recording.table["movement"])
    other = [k for k, m in enumerate(movement) if m == "other"]
    assert recording.select(labels=["other"]) == other
    assert recording.select(labels=["rolled"]) == [0, 1]
    assert recording.select(labels=["failed"]) == []
    assert recording.select([1, 1, 0]) == [1, 0]
    with pytest.raises(ValueError, match="--label 'bogus' is not a label"):
        recording.select(labels=["bogus"])
    with pytest.raises(ValueError, match="--episode 5 is not an episode"):
        recording.select([5])


def test_written_file_is_self_contained(recording, tmp_path):
    out = write_view(recording, tmp_path / "view.html", [1])
    html = out.read_text()
    assert "data:text/javascript;base64," in html
    assert not re.search(r'(src|href)\s*=\s*"(https?:)?//', html)  # nothing fetched from outside
    config = json.loads(html.split('id="infantroll-config">')[1].split("</script>")[0])
    assert list(config["episodes"]) == ["1"] and [r["episode"] for r in config["index"]] == [1]
    with pytest.raises(ValueError, match=f"at most {MAX_FILE_EPISODES}"):
        write_view(recording, tmp_path / "big.html", [0, 1] * MAX_FILE_EPISODES)


def test_server_serves_page_bundle_and_episodes_on_localhost(recording):
    import threading

    server = make_server(recording, [0], port=0)
    server.start_prefetch()
    host, port = server.server_address
    assert host == "127.0.0.1"
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        base = f"http://{host}:{port}/"
        page = urllib.request.urlopen(base).read().decode()
        assert '"infantroll-vendor":"./vendor.min.js"' in page.replace(" ", "")
        assert len(urllib.request.urlopen(base + "vendor.min.js").read()) > 100_000
        episode = json.loads(urllib.request.urlopen(base + "api/episode/1.json").read())
        assert episode["episode"] == 1 and episode["analysis"] is not None
        assert "poses" not in episode  # labels and curves need no replay: sent at once
        poses = json.loads(urllib.request.urlopen(base + "api/poses/1.json").read())
        assert poses["frames"] == episode["frames"] and poses["replay_error_m"] < 1e-6
        assert poses["poses"] == recording.body_poses(1)["poses"]
        with pytest.raises(urllib.error.HTTPError, match="404"):
            urllib.request.urlopen(base + "api/episode/9.json")
    finally:
        server.shutdown()
        server.server_close()


def test_unanalysed_run_is_analysed_on_the_fly(shipped_run, tmp_path):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(shipped_run, run, ignore=shutil.ignore_patterns("analysis"))
    rec = Recording(run)
    try:
        assert rec.labels_from.startswith("analysed now")
        assert list(rec.table["movement"]) == list(
            pd.read_parquet(shipped_run / "analysis" / "episodes.parquet")["movement"])
    finally:
        rec.close()


def test_report_gets_one_view_per_condition(shipped_run, tmp_path):
    import shutil

    from infantroll.inspector.view import condition_views
    from infantroll.report.document import Document, Links

    exp = tmp_path / "exp"
    shutil.copytree(shipped_run, exp / "runs" / "age9_seed0")
    runs = pd.DataFrame({"run": ["age9_seed0", "age3_seed0"], "condition": ["age9", "age3"],
                         "role": ["main", "main"], "status": ["done", "failed"],
                         "seed": [0, 0]})
    views = condition_views(exp, runs, exp / "report" / "inspect")
    assert [(c, p is not None) for c, p, _ in views] == [("age9", True), ("age3", False)]
    html = views[0][1].read_text()
    config = json.loads(html.split('id="infantroll-config">')[1].split("</script>")[0])
    assert sorted(config["episodes"]) == ["0", "1"]
    doc = Document("t", [Links((("age9", "inspect/age9.html", views[0][2]),
                                ("age3", None, views[1][2])))])
    assert '<a href="inspect/age9.html">age9</a>' in doc.html()
    assert "- [age9](inspect/age9.html)" in doc.markdown()


def test_an_unclassified_episode_has_poses_and_rho_but_no_curves(shipped_run, tmp_path):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(shipped_run, run, ignore=shutil.ignore_patterns("analysis"))
    table = run / "eval" / "body9_act9" / "episodes.parquet"
    episodes = pd.read_parquet(table)
    episodes.loc[1, "success"] = False  # as if episode 1 had not rolled
    episodes.to_parquet(table, index=False)
    rec = Recording(run)
    try:
        assert rec.select(labels=["failed"]) == [1]
        assert rec.select(labels=["C", "other", "IA"]) == [0]  # patterns: classified rolls only
        view = rec.episode(1)
        assert view["analysis"] is None and view["labels"]["reason"] == "not successful"
        assert f32(view["poses"]).size == view["frames"] * rec.model().nbody * 7
        assert f32(view["rho"]).size == view["frames"]
    finally:
        rec.close()
