import pandas as pd

from infantroll.report.claims import NO_CONTRAST, NO_DATA, NOT_TESTED, findings


def by_claim(tables):
    return {f.claim: f for f in findings(tables)}


def test_findings_cover_every_figure(tables):
    figures = {f.figure for f in findings(tables)}
    assert {"2a", "2b", "2c", "3", "4", "5", "6a", "7a", "7b"} <= figures


def test_synthetic_trends_are_read_correctly(tables):
    found = by_claim(tables)
    assert found["Increasingly older bodies reach higher success rates"].verdict == "consistent"
    assert found["Every model has an absolute laterality index of 1"].verdict == "consistent"
    assert found["Every model has an absolute laterality index of 1"].ours.endswith(
        "models (deterministic actions)")
    weak = found["Actuation age 1 mo gives low success across all body sizes"]
    assert weak.verdict == "consistent" and "actuation 1 mo" in weak.ours


def test_missing_data_is_said_not_guessed(tables):
    empty = {k: v.iloc[0:0] for k, v in tables.items()}
    empty["reference_durations"] = tables["reference_durations"]
    assert {f.verdict for f in findings(empty)} == {NO_DATA}


def _grid(tables, *, actuation_ages=None, share=None):
    """``tables`` with the grid limited to some actuation ages and/or every model alike."""
    out = dict(tables)
    grid = tables["grid"].copy()
    if actuation_ages is not None:
        grid = grid[grid["actuation_age"].isin(actuation_ages)]
    if share is not None:
        grid["successful_model"] = share
        grid["success_rate"] = float(share)
    out["grid"] = grid
    return out


def test_a_claim_about_missing_conditions_is_not_tested(tables):
    # No 1-month actuation in the grid: 3-month data must not stand in for it.
    found = by_claim(_grid(tables, actuation_ages=[3.0, 6.0, 9.0]))
    weak = found["Actuation age 1 mo gives low success across all body sizes"]
    assert weak.verdict == NOT_TESTED and weak.ours == "n/a"
    found = by_claim(_grid(tables, actuation_ages=[1.0, 3.0]))
    assert found["With actuation age 6 or 9 mo, body size has little impact"].verdict == \
        NOT_TESTED
    sweep = tables["sweep"]
    no_selected = dict(tables, sweep=sweep[~sweep["value"].isin([0.02, 3e-4])])
    found = by_claim(no_selected)
    assert found["alpha = 0.02 is the highest value with > 90 % successful models"].verdict \
        == NOT_TESTED
    assert found["lr 3e-4 gives the best balance of training speed and end performance"] \
        .verdict == NOT_TESTED


def test_a_direction_claim_without_contrast_says_so(tables):
    # As in the `quick` grid: no model rolls on any embodiment.
    flat = _grid(tables, share=False)
    found = by_claim(flat)
    assert found["Actuation age 1 mo gives low success across all body sizes"].verdict == \
        NO_CONTRAST
    assert found["With actuation age 6 or 9 mo, body size has little impact"].verdict == \
        NO_CONTRAST
    conditions = tables["conditions"].copy()
    conditions["share_successful_models"] = 0.0
    found = by_claim(dict(tables, conditions=conditions))
    assert found["Increasingly older bodies reach higher success rates"].verdict == NO_CONTRAST
    sweep = tables["sweep"].copy()
    sweep["share_successful_models"] = 0.0
    found = by_claim(dict(tables, sweep=sweep))
    assert found["alpha = 0.02 is the highest value with > 90 % successful models"].verdict \
        == NO_CONTRAST
    assert found["lr 3e-4 gives the best balance of training speed and end performance"] \
        .verdict == NO_CONTRAST


def test_pattern_claims_name_the_action_mode_of_their_episodes(tables):
    from infantroll.report.claims import pattern_actions

    mode = pattern_actions(tables)
    assert mode in ("deterministic", "sampled")
    for f in findings(tables):
        if f.figure in ("4", "5", "6a") and f.verdict != NO_DATA:
            assert f"{mode} actions" in f.ours, f
    sampled = dict(tables)
    ep = tables["episodes"].copy()
    ep["actions"] = "sampled"
    sampled["episodes"] = ep
    assert pattern_actions(sampled) == "sampled"


def _grid_of(shares, n_models=10):
    """Grid rows of ``n_models`` per condition whose shares of successful models per cell
    are ``shares[condition][actuation_age]`` over body ages 1, 3, 6, 9 (tenths)."""
    rows = []
    for cond, by_act in shares.items():
        for i in range(n_models):
            for act, row in by_act.items():
                for body, share in zip((1.0, 3.0, 6.0, 9.0), row, strict=True):
                    rows.append({"run": f"{cond}_seed{i}", "condition": cond,
                                 "actuation_age": act, "body_age": body,
                                 "successful_model": i < round(share * n_models)})
    return pd.DataFrame(rows)


def _body_size(shares, monkeypatch):
    from infantroll.report import claims, measures

    grid = _grid_of(shares)
    runs = pd.DataFrame({"run": grid["run"].unique()})
    monkeypatch.setattr(claims, "_cells", lambda tables: grid.groupby(
        ["condition", "actuation_age", "body_age"], as_index=False)["successful_model"]
        .mean().rename(columns={"successful_model": "share_successful_models"}))
    monkeypatch.setattr(measures, "main_runs", lambda tables: runs)
    monkeypatch.setattr(measures, "main_grid_effects", lambda tables: pd.DataFrame())
    return claims.body_size_matters_little({"grid": grid})


def test_body_size_claim_counts_only_conditions_that_mostly_succeed(monkeypatch):
    # age1's models fail everywhere (flat at 0): no evidence either way, left out;
    # age9 varies by 0.5 over body ages at actuation 6, by 0.1 at 9: mean spread 30
    # points, and every resample of age9's models has some spread at actuation 6.
    shares = {"age1": {6.0: [0, 0, 0, 0], 9.0: [0, 0, 0, 0]},
              "age9": {6.0: [0.4, 0.8, 0.9, 0.9], 9.0: [0.9, 1.0, 1.0, 1.0]}}
    found = _body_size(shares, monkeypatch)
    assert "in the 1 training condition(s)" in found.ours and "(age9)" in found.ours
    assert found.ours.startswith("mean spread over body ages 30 points")
    assert "without the cell that moves it most (age9 models at actuation 6 mo on the " \
        "1-month body, 40 %)" in found.ours
    # The interval decides: at 10 points the whole interval lies above.
    assert "10: not reproduced" in found.ours
    # Every model alike at actuation 6 and 9 (no spread at all): consistent everywhere.
    shares["age9"] = {6.0: [1, 1, 1, 1], 9.0: [1, 1, 1, 1]}
    found = _body_size(shares, monkeypatch)
    assert found.verdict == "consistent (threshold 20 points)"
    assert "10: consistent, 15: consistent, 20: consistent" in found.ours


def _fig6(tables):
    return [f for f in findings(tables) if f.figure == "6a"]


def _named_counts(ep, run, mask):
    """Distinct A-F support and movement labels of ``run``'s included episodes in ``mask``."""
    mine = ep[mask & (ep["run"] == run) & ep["included"].astype(bool)]
    return [mine[k][~mine[k].isin(["other", "undetermined"])].nunique()
            for k in ("support", "movement")]


def test_fig6_verdict_row_is_the_lowest_successful_seed_and_seed0_stays(seed1_wins):
    from infantroll.report.verdicts import verdict_from_counts

    rule, fixed = _fig6(seed1_wins)
    ep = seed1_wins["episodes"]
    want = _named_counts(ep, "age9_seed1", ep["pattern_set"])
    assert rule.claim == "A single 9-month model uses several support and movement patterns"
    assert "age9_seed1's 20 pattern episodes" in rule.ours
    assert "the lowest seed successful at the trained embodiment, 10/10 episodes" in rule.ours
    assert rule.ours.startswith(f"{want[0]} support pattern")
    assert rule.verdict == verdict_from_counts(want, 2)
    assert fixed.claim.endswith("(the seed fixed in advance)")
    assert "age9_seed0's 60 single-model episodes" in fixed.ours
    assert "0/10 successful episodes" in fixed.ours and fixed.verdict == "-"


def _with_rule_patterns(tables, movement):
    """``tables`` with the rule model's patterns replaced: TS 5, IA 3 and ``movement``."""
    patterns = tables["patterns"]
    rows = [("support", p, c) for p, c in (("TS", 5), ("IA", 3))]
    rows += [("movement", p, c) for p, c in movement.items()]
    mine = pd.DataFrame([{"scope": "rule_model", "group": "age9_seed1", "kind": k,
                          "pattern": p, "count": c} for k, p, c in rows])
    return dict(tables, patterns=pd.concat([patterns[patterns["scope"] != "rule_model"],
                                            mine], ignore_index=True))


def test_other_and_undetermined_are_no_patterns_of_the_rule_model(seed1_wins):
    one = _fig6(_with_rule_patterns(seed1_wins, {"A": 4, "other": 3, "undetermined": 1}))[0]
    assert one.ours.startswith("2 support patterns, 1 movement pattern (A-F) in 8 rolls")
    assert one.verdict == "not reproduced"
    two = _fig6(_with_rule_patterns(seed1_wins, {"A": 4, "B": 1, "other": 3}))[0]
    assert two.ours.startswith("2 support patterns, 2 movement patterns (A-F) in 8 rolls")
    assert two.verdict == "consistent"


def test_no_successful_model_is_said_and_never_replaced(every_model_fails):
    rule, fixed = _fig6(every_model_fails)
    assert rule.ours.startswith("no successful model") and rule.verdict == NO_DATA
    assert "age9_seed" not in rule.ours
    assert "age9_seed0" in fixed.ours and fixed.verdict == "-"


def test_rule_none_keeps_the_fixed_seed_as_the_only_verdict_row(seed1_wins_rule_none):
    from infantroll.report.verdicts import verdict_from_counts

    plain = seed1_wins_rule_none
    (only,) = _fig6(plain)
    ep = plain["episodes"]
    want = _named_counts(ep, "age9_seed0", ep["single_model"])
    assert "age9_seed0's 60 single-model episodes" in only.ours
    assert "fixed in advance" not in only.claim
    assert only.verdict == verdict_from_counts(want, 2)


# -- the sweep's claims (Fig. 7), from hand-made tables with a known answer -------------
ALPHA_CLAIM = "alpha = 0.02 is the highest value with > 90 % successful models"
LR_CLAIM = "lr 3e-4 gives the best balance of training speed and end performance"


def _sweep_tables(points, budget=1_000_000):
    """``points``: (parameter, value, selected, successes, times to 70 % or None) rows."""
    sweep, runs = [], []
    for parameter, value, selected, successes, times in points:
        condition = f"{parameter}{value:g}"
        n = len(successes) if successes is not None else 0
        sweep.append({"parameter": parameter, "value": value, "selected": selected,
                      "condition": condition, "n_models": n or float("nan"),
                      "n_successful_models": sum(successes or []) if n else float("nan"),
                      "share_successful_models": sum(successes) / n if n else float("nan")})
        for ok, t in zip(successes or [], times or [None] * n, strict=True):
            runs.append({"condition": condition, "successful_model": ok,
                         "first_70_timestep": float("nan") if t is None else t,
                         "timesteps": budget, "status": "done"})
    return {"sweep": pd.DataFrame(sweep), "runs": pd.DataFrame(runs)}


def _alpha(shares, n=40):
    """alpha rows with ``round(share * n)`` of ``n`` successful models (None: no models)."""
    return [("alpha", a, a == 0.02,
             None if s is None else [i < round(s * n) for i in range(n)], None)
            for a, s in shares.items()]


def test_the_alpha_claim_needs_both_parts_from_their_intervals():
    from infantroll.report.claims import alpha_choice

    # 40/40 at 0.02 (Wilson 91-100 %) and 2/40 at 0.04: both parts hold.
    assert alpha_choice(_sweep_tables(_alpha({0.01: 1.0, 0.02: 1.0, 0.04: 0.05}))).verdict \
        == "consistent"
    # A larger alpha that is itself wholly above 90 %: 0.02 is not the highest.
    assert alpha_choice(_sweep_tables(_alpha({0.02: 1.0, 0.04: 1.0}))).verdict \
        == "not reproduced"
    # 0.02 wholly below 90 % (20/40): not reproduced whatever the larger values do.
    assert alpha_choice(_sweep_tables(_alpha({0.02: 0.5, 0.04: 0.0}))).verdict \
        == "not reproduced"


def test_the_alpha_claim_at_eight_models_is_undecided_and_says_why():
    from infantroll.report.claims import alpha_choice

    # 8/8 reaches down to 68 %: no count of 8 models can show "> 90 %".
    found = alpha_choice(_sweep_tables(_alpha({0.02: 1.0, 0.04: 0.0}, n=8)))
    assert found.verdict == "undecided"
    assert "0.02: 8/8 (68 %-100 %)" in found.ours
    assert "no number of models below 35 can show > 90 %" in found.ours
    # A planned larger alpha without models keeps the claim undecided and is named.
    found = alpha_choice(_sweep_tables(_alpha({0.02: 1.0, 0.04: 0.0, 0.06: None})))
    assert found.verdict == "undecided" and "no models yet at 0.06" in found.ours


def _lr(rows, n=8):
    """lr rows: value -> (successful models, time to 70 % of every model or None)."""
    return [("lr", lr, lr == 3e-4, [i < k for i in range(n)], [t] * n)
            for lr, (k, t) in rows.items()]


def test_the_lr_claim_ranks_success_first_then_speed():
    from infantroll.report.claims import lr_choice

    fast, slow = 300_000.0, 800_000.0
    # Every other rate has significantly fewer successful models (0/8 against 8/8),
    # or the same success and a significantly longer time to 70 %.
    worse = {3e-4: (8, fast), 5e-5: (0, None), 1e-3: (8, slow)}
    found = lr_choice(_sweep_tables(_lr(worse)))
    assert found.verdict == "consistent"
    assert "Fisher p = 0.00016" in found.ours and "Mann-Whitney p = " in found.ours
    # A rate as successful and significantly faster is better: not reproduced.
    better = {3e-4: (8, slow), 1e-3: (8, fast)}
    assert lr_choice(_sweep_tables(_lr(better))).verdict == "not reproduced"
    # More successful but slower is still better (end performance first).
    assert lr_choice(_sweep_tables(_lr({3e-4: (2, fast), 1e-3: (8, slow)}))).verdict \
        == "not reproduced"
    # A rate that differs in neither leaves it undecided, with the test's power stated.
    found = lr_choice(_sweep_tables(_lr({3e-4: (7, fast), 1e-4: (6, fast)})))
    assert found.verdict == "undecided" and "detects a drop from 88 % of" in found.ours
    assert "Mann-Whitney p = n/a" in found.ours  # every model at the same time: no test


def test_the_lr_claim_counts_a_model_that_never_reached_70_percent_as_the_budget():
    from infantroll.report.claims import _times_to_70

    tables = _sweep_tables([("lr", 3e-4, True, [True, False], [300_000.0, None])],
                           budget=2_000_000)
    assert _times_to_70(tables, "lr0.0003").tolist() == [300_000.0, 2_000_000.0]
    # A planned run not yet done (runs.csv lists it) is no model.
    runs = tables["runs"]
    planned = dict(runs.iloc[0], status="missing", first_70_timestep=float("nan"))
    tables["runs"] = pd.concat([runs, pd.DataFrame([planned])], ignore_index=True)
    assert len(_times_to_70(tables, "lr0.0003")) == 2
