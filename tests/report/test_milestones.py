"""The milestone document from synthetic compact results with a known onset table."""

import json

import pytest

from infantroll.experiments.presets import milestones_quick_values
from infantroll.experiments.synthetic import write_synthetic_ladder, write_synthetic_reproduction
from infantroll.report.milestones import (
    head_lift_lines,
    load_ladder,
    milestones_document,
    strength_rows,
    write_milestones,
)
from infantroll.report.onset import success_shares

AGES = (1.0, 3.0, 6.0, 9.0, 12.0)
#: Successful models (of 4) per age: head lift 0, 0, 4, 4, 4 -> onset 6 months exactly;
#: sitting never -> not reached; the prone roll 0, 0, 0, 3, 4 -> 9 months.
SUCCESSES = {**{("head_lift", a): k for a, k in zip(AGES, (0, 0, 4, 4, 4), strict=True)},
             **{("roll_prone", a): k for a, k in zip(AGES, (0, 0, 0, 3, 4), strict=True)},
             ("roll_supine", 12.0): 4}
#: The reproduction's supine roll at 1-9 months (its seeds 0-3): 0, 1, 4, 4 -> 6 months.
REPRODUCTION = {1.0: 0, 3.0: 1, 6.0: 4, 9.0: 4}
STATIC = dict.fromkeys(AGES, 0.0)  # body --validate: 0 mm at every age


@pytest.fixture()
def ladder_folder(tmp_path):
    write_synthetic_reproduction(tmp_path / "reproduction", REPRODUCTION,
                                 altered={"age3_seed3": {"ppo.n_epochs": 5}})
    return write_synthetic_ladder(tmp_path / "milestones", SUCCESSES)


def _table(markdown, header):
    lines = markdown.splitlines()
    start = lines.index(header)
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


def test_the_document_has_the_known_onsets(ladder_folder, tmp_path):
    md = write_milestones(ladder_folder, tmp_path / "docs" / "milestones.md",
                          clearances=STATIC).read_text()
    assert md.startswith("# The milestone ladder")
    assert "infantroll report" in md.splitlines()[2] and "--markdown" in md.splitlines()[2]
    onsets = {r[0]: r[1:] for r in _table(md, "| milestone | model onset | 95 % interval | "
                                              "infants' window | infants' source | model "
                                              "onset in window |")}
    assert onsets["prone head lift"][:2] == ["6 mo", "6 mo"]
    assert onsets["prone head lift"][2:] == ["window not stated", "AIMS", "window not stated"]
    assert onsets["sitting without support"][:2] == ["not reached", "not reached"]
    assert onsets["sitting without support"][2].startswith("3.8-9.2 mo")
    assert onsets["sitting without support"][4] == "not reached"
    assert onsets["supine-to-prone roll"][0] == "6 mo"
    assert onsets["supine-to-prone roll"][2].startswith("2-6.8 mo")
    assert onsets["supine-to-prone roll"][4] == "inside"
    assert onsets["prone-to-supine roll"][0] == "9 mo"
    for section in ("## The plan", "## Successful models by age", "## Onset ages",
                    "## The order of the milestones", "## The ladder", "## Learning curves",
                    "## The strength check, reconsidered"):
        assert section in md
    assert "docs/tasks.md" in md and "at least 30 of its 40" in md
    assert (tmp_path / "docs" / "milestones" / "ladder.png").is_file()
    assert "](milestones/ladder.png)" in md and "](milestones/curves.png)" in md


def test_the_reused_runs_are_checked_and_a_changed_one_is_left_out(ladder_folder, tmp_path):
    ladder = load_ladder(ladder_folder, tmp_path / "reproduction", source="repro/")
    assert ladder.reuse is not None and len(ladder.reuse.used) == 15
    assert ladder.reuse.refused == {"age3_seed3": "ppo.n_epochs: saved 5, expected 10"}
    supine = ladder.models[ladder.models["milestone"] == "roll_supine"]
    assert sorted(supine["study"].unique()) == ["milestones", "reproduction"]
    assert len(supine) == 4 * 5 - 1
    md = milestones_document(ladder, clearances=STATIC, n_resamples=200).markdown()
    assert "15 run(s) pass and are used; left out: age3_seed3 (ppo.n_epochs" in md
    assert "(figure not drawn" in md  # no figures given
    # Learning curves of the reused runs are in the means too.
    curves = ladder.curves
    assert set(curves.loc[curves["milestone"] == "roll_supine", "age"]) == set(AGES)


def test_the_reused_runs_package_versions_are_compared_with_the_ladders(ladder_folder,
                                                                         tmp_path):
    same = load_ladder(ladder_folder, tmp_path / "reproduction")
    assert same.reuse.versions == ()
    md = milestones_document(same, clearances=STATIC, n_resamples=50).markdown()
    assert "They were made with the same package versions as this study's runs." in md
    # The committed reproduction was made with infantroll 0.1.0 and mujoco 4.1.0.
    path = tmp_path / "reproduction" / "versions.json"
    held = json.loads(path.read_text())
    held["versions"].update({"infantroll": "0.1.0", "mujoco": "4.1.0"})
    path.write_text(json.dumps(held))
    ladder = load_ladder(ladder_folder, tmp_path / "reproduction")
    ours = json.loads((ladder_folder / "versions.json").read_text())["versions"]
    assert ladder.reuse.versions == (("infantroll", "0.1.0", ours["infantroll"]),
                                     ("mujoco", "4.1.0", ours["mujoco"]))
    md = milestones_document(ladder, clearances=STATIC, n_resamples=50).markdown()
    assert (f"differ from this study's: infantroll 0.1.0 there, {ours['infantroll']} here, "
            f"mujoco 4.1.0 there, {ours['mujoco']} here; so the roll's reused rows") in md


def test_without_the_reproduction_beside_it_the_document_says_so(tmp_path):
    folder = write_synthetic_ladder(tmp_path / "milestones", SUCCESSES)
    ladder = load_ladder(folder)
    assert ladder.reuse is not None and ladder.reuse.used == ()
    assert "is not there" in ladder.reuse.refused["*"]


def test_a_folder_of_another_study_beside_it_is_not_reused(tmp_path):
    folder = write_synthetic_ladder(tmp_path / "milestones", SUCCESSES)
    other = write_synthetic_ladder(tmp_path / "reproduction", {},
                                   values={**milestones_quick_values(), "name": "other"})
    ladder = load_ladder(folder, other)
    assert ladder.reuse is not None and ladder.reuse.used == ()
    assert "holds the study 'other'" in ladder.reuse.refused["*"]


def test_the_order_table_compares_only_known_orders(ladder_folder, tmp_path):
    md = milestones_document(load_ladder(ladder_folder), clearances=STATIC,
                             n_resamples=200).markdown()
    rows = _table(md, "| infants: first | then | the model reaches the first | verdict |")
    got = {(a, b): (m, v) for a, b, m, v in rows}
    assert got[("prone head lift", "prone-to-supine roll")] == ("earlier", "as infants")
    assert got[("prone head lift", "supine-to-prone roll")] == ("same age", "tie")
    assert got[("prone head lift", "sitting without support")] == ("earlier", "as infants")
    assert ("prone-to-supine roll", "supine-to-prone roll") not in got
    assert len(rows) == 5


def test_the_strength_check_sits_beside_the_learned_head_lift(ladder_folder):
    shares = success_shares(load_ladder(ladder_folder).models)
    rows = strength_rows(shares, {**STATIC, 1.0: -0.0003})
    assert rows[0] == ("1 mo", "no lift (0 mm)", "0 of 4 models (0 %)")
    assert rows[2] == ("6 mo", "no lift (0 mm)", "4 of 4 models (100 %)")
    lines = head_lift_lines(ladder_folder, STATIC)
    assert lines[0].startswith("learned head lift (")
    assert lines[1:] == [f"  {a:g} mo: static no lift (0 mm); learned {k} of 4 models "
                         f"({25 * k} %)" for a, k in zip(AGES, (0, 0, 4, 4, 4), strict=True)]


def test_the_quick_ladder_reuses_nothing(tmp_path):
    folder = write_synthetic_ladder(tmp_path / "q", {("sit", 9.0): 1},
                                    values=milestones_quick_values())
    ladder = load_ladder(folder)
    assert ladder.reuse is None and len(ladder.models) == 8
    md = milestones_document(ladder, clearances={3.0: 0.0, 9.0: 0.0},
                             n_resamples=100).markdown()
    assert "not trained again" not in md and "| sitting without support | 9 mo |" in md
