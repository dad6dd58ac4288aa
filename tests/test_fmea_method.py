"""The FMEA method of issue 18, rule by rule, on small hand-built result sets with hand-computed expectations:
exclusive-mode criticality (Cr <= sum lambda T), not exercised is not rated, the coverage matrix, detection within
the fault-tolerant time interval and the false-alarm gate, O of the cause with its error factor and exposure,
the actions merge, the form's order and names, the summary and ``fmea diff``."""
from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

import test_fmea as tf
from fmea import evidence as ev
from fmea.cli import main as fmea_main
from fmea.report import build_report
from fmea.worksheet import NOT_RATED, Function, coverage_matrix, parse_functions
from sims.campaign.run import run_campaign
from sims.campaign.schema import load_campaign, parse_campaign
from sims.parameters import InputError
from sims.results import load
from sims.stats import wilson_interval
from test_fmea import INF, rows_of, standard_rows, variant, write_results

RATES = {"contamination_friction": 2e-5, "spool_sticking": 5e-6, "spring_loss": 1e-6, "leakage": 1e-5, "decalibration": 2e-5}
T_H = 1000.0


def campaign_with(monkeypatch, *edits: tuple[str, str]) -> None:
    """The shared synthetic campaign with text edits (each old text must be in it)."""
    text = tf.CAMPAIGN
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new)
    monkeypatch.setattr(tf, "CAMPAIGN", text)


def report_of(tmp_path, rows, **kw):
    return build_report(write_results(tmp_path / "res", rows), make_figures=False, **kw)


# --- 1. criticality, MIL-STD-1629A with exclusive modes ---------------------------------------------------------


def test_cr_cannot_exceed_the_expected_fault_count(tmp_path):
    # every family, alone, in 2 variants that violate BOTH criteria (tracking S 6, offset S 4: both class III).
    # Summing one Cm per effect (the old report) gives 2 sum(lambda t) = 0.112; counted once at the worst effect,
    # beta = 1 for each family and Cr(III) = sum(lambda t) = 5.6e-5 * 1000 = 0.056 exactly.
    rows = [variant({f: 0.5}, tracking=True, offset=True, exceed=1.0) for f in RATES for _ in range(2)]
    rep = report_of(tmp_path, rows)
    c = rep.criticality
    assert set(c["class"]) == {"III marginal"} and len(c) == 5
    assert c.alpha.sum() == pytest.approx(1.0, rel=1e-12)
    assert c.beta.tolist() == [1.0] * 5
    expected = sum(RATES.values()) * T_H
    assert rep.expected_faults == pytest.approx(0.056, rel=1e-12)
    assert c.cm.sum() == pytest.approx(expected, rel=1e-12)
    assert c.cm.sum() <= rep.expected_faults * (1 + 1e-12)
    for f, lam in RATES.items():
        assert c.set_index("family").loc[f, "cm"] == pytest.approx(lam * T_H, rel=1e-12)


def test_cr_counts_each_fault_at_its_worst_effect(tmp_path, monkeypatch):
    # offset made class II (S 7): a leakage variant with both effects counts once, in class II, not in III.
    campaign_with(monkeypatch, ('effect: "steady offset", severity: 4', 'effect: "steady offset", severity: 7'))
    rows = [variant({"leakage": 0.5}, tracking=True, offset=True, exceed=1.0),  # worst: offset (II)
            variant({"leakage": 0.5}, tracking=True, exceed=1.0),  # III
            variant({"leakage": 0.5}), variant({"leakage": 0.5})]  # none
    c = report_of(tmp_path, rows).criticality.set_index("class")
    # beta = 1/4 in each class; Cm = 0.25 * 1e-5 * 1000 = 2.5e-3
    assert c.loc["II critical", "k"] == 1 and c.loc["III marginal", "k"] == 1
    assert c.loc["II critical", "cm"] == pytest.approx(2.5e-3, rel=1e-12)
    assert c.cm.sum() == pytest.approx(5e-3, rel=1e-12) and c.cm.sum() <= 1e-5 * T_H
    # the bound: beta's Wilson bounds x the rate (no error factor: the rate itself)
    lo, hi = wilson_interval(1, 4)
    assert (c.loc["II critical", "lo"], c.loc["II critical", "hi"]) == pytest.approx((lo * 1e-2, hi * 1e-2), rel=1e-12)


# --- 2. not exercised is not rated; coverage; untested functions -------------------------------------------------


def test_zero_effects_is_not_exercised_never_o1(tmp_path):
    rep = report_of(tmp_path, standard_rows())
    (r,) = rows_of(rep, "spring_loss")
    assert (r["O"], r["S"], r["D"], r["AP"]) == (None, None, None, "")
    assert r["failure_effect"] == NOT_RATED and r["row_key"] == "spring_loss/none"
    assert "spring_loss" in rep_banner(rep) and "contamination_friction" in rep_banner(rep)


def rep_banner(rep) -> str:
    from fmea.render import to_html
    page = to_html(rep)
    start = page.index("<div class='banner'>NOT EXERCISED, NOT RATED")
    return page[start:page.index("</div>", start)]


def test_coverage_matrix_hand_computed(tmp_path):
    rep = report_of(tmp_path, standard_rows())
    cov = rep.coverage.set_index("family")
    col = "consecutive_ramps: P(effect)"
    # leakage present in 10 alone + 3 with sticking (ok; the 4th failed numerically): 4 + 3 with an effect -> 7/13
    assert cov.loc["leakage", "variants with the fault"] == 13 and cov.loc["leakage", col] == f"{7 / 13:.3g}"
    assert cov.loc["spring_loss", col] == "0" and cov.loc["contamination_friction", col] == "not run"


def test_coverage_matrix_per_test_of_a_programme():
    frame = pd.DataFrame([variant({"spring_loss": 0.5}, tracking=True), variant({"spring_loss": 0.9}),
                          variant({"leakage": 0.5}, offset=True), variant({})])
    crit = [SimpleNamespace(name="tracking", test="ramps"), SimpleNamespace(name="offset", test="trip")]
    ctx = SimpleNamespace(tests=[("ramps", "consecutive_ramps"), ("trip", "trip"), ("step", "step")], criteria=crit)
    cov = coverage_matrix(frame, ctx).set_index("family")
    assert cov.loc["spring_loss", "ramps: P(effect)"] == "0.5" and cov.loc["spring_loss", "trip: P(effect)"] == "0"
    assert cov.loc["leakage", "trip: P(effect)"] == "1" and cov.loc["leakage", "step: P(effect)"] == "no criterion"


def test_functions_without_a_criterion_are_flagged(tmp_path):
    names = ["tracking", "offset", "slow_trip"]
    assert parse_functions("follow the demand", names) == [Function("follow the demand", tuple(names))]
    got = parse_functions("position the valve [tracking, offset]; close on trip [slow_trip]; hold on loss of signal", names)
    assert got == [Function("position the valve", ("tracking", "offset")), Function("close on trip", ("slow_trip",)),
                   Function("hold on loss of signal", ())]
    assert parse_functions("a [nothing_known]", names) == [Function("a", ())]
    rep = report_of(tmp_path, standard_rows())
    assert rep.untested_functions == []  # one function, no brackets: every criterion judges it


def test_each_row_names_the_functions_its_criterion_judges(tmp_path, monkeypatch):
    campaign_with(monkeypatch, ("function: follow the demand",
                                'function: "follow the demand [tracking]; hold the position [offset]; close on trip"'))
    rep = report_of(tmp_path, standard_rows())
    assert rep.untested_functions == ["close on trip"]
    assert rows_of(rep, "leakage")[0]["function"] == "follow the demand"
    (sticking,) = rows_of(rep, "spool_sticking")
    assert sticking["function"] == "hold the position"
    assert sticking["failure_mode"] == "|steady-state position error| > 0.001 m"  # the metric's unit added
    assert rows_of(rep, "spring_loss")[0]["function"] == "follow the demand; hold the position; close on trip"
    from fmea.render import summary_lines
    assert "functions no criterion judges: close on trip" in summary_lines(rep)


# --- 3. detection within the fault-tolerant time interval; the false-alarm gate ----------------------------------


@pytest.mark.parametrize("ftti, reaction, detected", [(1.0, 0.0, True), (0.1, 0.0, False), (1.0, 0.3, False)])
def test_ftti_detection(tmp_path, monkeypatch, ftti, reaction, detected):
    # onset 0 s, tracking violated at 0.5 s, alarm at 0.75 s (0.25 s after the violation):
    # detected when 0.75 + reaction <= 0 + FTTI
    campaign_with(monkeypatch, ('effect: "position deviates", severity: 6',
                                f'effect: "position deviates", severity: 6, ftti_s: {ftti}, reaction_s: {reaction}'))
    rep = report_of(tmp_path, [variant({"leakage": 0.5}, tracking=True, exceed=0.5, pos_alarm=0.75)])
    (r,) = rows_of(rep, "leakage")
    assert r["detected_variants"] == int(detected)
    assert r["D"] == (1 if detected else 10)
    assert f"FTTI {ftti:g} s" in r["detection_rule"]


def test_ftti_without_it_the_alarm_must_precede_the_violation(tmp_path):
    rep = report_of(tmp_path, [variant({"leakage": 0.5}, tracking=True, exceed=0.5, pos_alarm=0.75)])
    (r,) = rows_of(rep, "leakage")
    assert r["detected_variants"] == 0 and "no FTTI stated" in r["detection_rule"]


def test_ftti_counts_from_the_earliest_onset():
    frame = pd.DataFrame([variant({"leakage": 0.5, "decalibration": 0.5})])
    frame["fault_leakage_onset_s"] = 2.0
    frame["fault_decalibration_onset_s"] = 1.0
    onset = ev.onset_time(frame, ev.families(frame))
    assert onset.tolist() == [1.0]
    assert ev.detected_within_ftti(onset + 0.9, 0.1, onset, 1.0).tolist() == [True]
    assert ev.detected_within_ftti(onset + 0.9, 0.2, onset, 1.0).tolist() == [False]
    # an alarm before the onset (a tolerance, or an earlier test of a programme) is not caused by the fault
    assert ev.detected_within_ftti(onset - 0.1, 0.0, onset, 1.0).tolist() == [False]


def test_ftti_in_a_programme_reads_the_criterion_tests_own_alarms():
    # a programme's fault onset is on each test's own clock, and so are the per-test alarm columns
    # metric_<test>.position_alarm_time_s; the test's undeclared monitors (here pressure_band) are never read.
    frame = pd.DataFrame({"metric_step.position_alarm_time_s": [0.4, INF, 2.0],
                          "metric_step.pressure_alarm_time_s": [INF, 0.1, INF]})
    alarm = ev.alarm_time_in_test(frame, "step", ["position_deviation"])
    assert alarm.tolist() == [0.4, INF, 2.0]
    # onset 0 s, FTTI 1 s, reaction 0.5 s: 0.4 + 0.5 <= 1 detected; none; 2.0 too late
    assert ev.detected_within_ftti(alarm, 0.5, np.zeros(3), 1.0).tolist() == [True, False, False]


def test_false_alarm_gate(tmp_path, monkeypatch):
    # 1 false alarm (position) in 6 healthy variants = 0.167 > 0.1: the position monitor earns no credit, and
    # leakage's 3 position-alarm detections of 4 go: D from 0 of 4 = 10. The pressure monitor (0 of 6) keeps it.
    campaign_with(monkeypatch, ("false_alarm_limit: 0.5", "false_alarm_limit: 0.1"))
    rep = report_of(tmp_path, standard_rows())
    assert rep.ctx.credited == ["pressure_band"]
    (r,) = rows_of(rep, "leakage")
    assert (r["detected_variants"], r["D"]) == (0, 10)
    assert "NO CREDIT" in r["detection_controls"] and "false alarms 1/6" in r["detection_controls"]
    b = rep.baseline.set_index("quantity")
    fa = b.loc["P(position_deviation alarms | no fault, no criterion violated) (false alarms)"]
    assert (fa.k, fa.n) == (1, 6) and fa.verdict.startswith("NO CREDIT")


def test_false_alarm_limit_default_and_strict_keys(tmp_path, monkeypatch):
    campaign_with(monkeypatch, ("  false_alarm_limit: 0.5  #", "  #"))
    rep = report_of(tmp_path, standard_rows())
    assert rep.ctx.false_alarm_limit == 0.01 and "position_deviation" not in rep.ctx.credited
    base = tf.CAMPAIGN.format(samples=1, chunk=1, extra="")
    for old, new, message in [
        ("severity: 6}", "severity: 6, ftti_s: -1}", "ftti_s"),
        ("severity: 6}", "severity: 6, reaction: 1}", "unknown key"),
        ("mission_time_h: 1000", "mission_time_h: 1000\n  exposure_time_h: 10", "not both"),
        ("mission_time_h: 1000", "exposure_time_h: 10\n  exposure: overhaul", "exposure"),
        ("occurrence_per_hour: 1.0e-5}", "occurrence_per_hour: 1.0e-5, occurrence_error_factor: 0.5}", "occurrence_error_factor"),
    ]:
        with pytest.raises(InputError, match=message):
            parse_campaign(base.replace(old, new, 1), tmp_path / "c.yaml")


# --- 4. occurrence of the cause --------------------------------------------------------------------------------


def test_o_rates_the_cause_with_its_error_factor(tmp_path, monkeypatch):
    campaign_with(monkeypatch, ("occurrence_per_hour: 1.0e-5}",
                                'occurrence_per_hour: 1.0e-5, occurrence_error_factor: 3, occurrence_source: "assumed: seal wear, OREDA-like"}'))
    rows = [variant({"leakage": 0.5}, tracking=True, offset=(i == 0), exceed=1.0) for i in range(4)] + \
        [variant({"leakage": 0.1}) for _ in range(6)]
    rep = report_of(tmp_path, rows)
    leak = rows_of(rep, "leakage")
    # one O for the cause on every row: 1 - exp(-1e-5 * 1000) = 0.00995 -> 6; band [1e-5/3, 3e-5] x 1000 h:
    # 1 - exp(-3.33e-3) = 3.33e-3 -> 6, 1 - exp(-3e-2) = 0.0296 -> 8
    assert {r["O"] for r in leak} == {6} and {r["O_range"] for r in leak} == {"6-8"}
    assert {r["lambda_source"] for r in leak} == {"assumed: seal wear, OREDA-like"}
    assert {r["lambda_error_factor"] for r in leak} == {"3"}
    assert leak[0]["p_cause"] == f"{1 - math.exp(-1e-2):.3g}"
    # Cm's bound carries the rate's band: beta (tracking, class III: 4 of 10) hi x 3e-5 x 1000
    (c,) = rep.criticality.to_dict("records")
    assert c["hi"] == pytest.approx(wilson_interval(4, 10)[1] * 3e-5 * T_H, rel=1e-12)
    assert c["lo"] == pytest.approx(wilson_interval(4, 10)[0] * 1e-5 / 3 * T_H, rel=1e-12)
    # no error factor: the row says the uncertainty is not carried
    assert "no occurrence_error_factor" in rows_of(report_of(tmp_path / "b", [variant({"decalibration": 1.0}, tracking=True, exceed=1.0)]),
                                                   "decalibration")[0]["note"]


def test_exposure_time_named(tmp_path, monkeypatch):
    campaign_with(monkeypatch, ("mission_time_h: 1000", "exposure_time_h: 2000\n  exposure: proof_test_interval"))
    rep = report_of(tmp_path, standard_rows())
    (r,) = rows_of(rep, "leakage")
    assert r["O"] == 7  # 1 - exp(-1e-5 * 2000) = 0.0198
    from fmea.render import header_lines
    assert any("exposure time 2000 h (proof-test interval)" in x for x in header_lines(rep))


# --- 5. the DFMEA form -----------------------------------------------------------------------------------------


def test_form_columns_names_and_order(tmp_path, monkeypatch):
    campaign_with(monkeypatch, ("mission_time_h: 1000", "mission_time_h: 1000\n  team: A. Engineer, B. Reviewer\n"
                                                        "  date: 2026-12-16\n  revision: 3"))
    rep = report_of(tmp_path, standard_rows())
    (r,) = rows_of(rep, "leakage")
    assert r["failure_mode"] == "largest tracking error > 4 % stroke"  # human name; the identifier in the note
    assert "metric tracking_error_max_m" in r["note"]
    assert r["failure_effect"] == "position deviates" and r["failure_cause"].startswith("leakage: wear of the piston seal")
    assert r["component"] == "piston seal and spool lands" and r["subsystem"] == "actuator (model st_lp)"
    assert r["item"] == "test actuator" and r["prevention_controls"].startswith("none stated")
    assert r["S_note"] == "tracking: typed in"
    aps = [x["AP"] for x in rep.rows]
    order = {"H": 0, "M": 1, "L": 2, "": 3}
    keys = [(order[x["AP"]], -(x["RPN"] or 0)) for x in rep.rows]
    assert keys == sorted(keys) and aps[-1] == ""
    from fmea.render import header_lines
    assert header_lines(rep)[0] == "team: A. Engineer, B. Reviewer; date: 2026-12-16; revision: 3"


def test_actions_merge(tmp_path):
    actions = tmp_path / "actions.yaml"
    actions.write_text("leakage/tracking:\n  recommended_action: trend the seal leakage at each proof test\n"
                       "  responsibility: J. Smith\n  target_date: 2027-03-31\n  status: open\n  revised: {O: 3, D: 4}\n")
    rep = report_of(tmp_path, standard_rows(), actions=actions)
    (r,) = rows_of(rep, "leakage")
    assert (r["responsibility"], r["target_date"], r["status"]) == ("J. Smith", "2027-03-31", "open")
    # revised S stays 6; S 4-6 x O 2-3 x D 2-4 -> L
    assert (r["revised_S"], r["revised_O"], r["revised_D"], r["revised_AP"]) == (6, 3, 4, "L")
    assert rep.worksheet.set_index("row_key").loc["leakage/tracking", "revised_O"] == 3


@pytest.mark.parametrize("text, message", [
    ("leakage/tracking:\n  owner: me\n", "leakage/tracking.owner: unknown key"),
    ("leakage/tracking:\n  revised: {X: 1}\n", "leakage/tracking.revised.X: unknown key"),
    ("leakage/tracking:\n  status: done\n", "leakage/tracking.status: must be one of"),
    ("leakage/nowhere:\n  status: open\n", "leakage/nowhere: no worksheet row has this key"),
])
def test_actions_strict_one_line_exit_2(tmp_path, capsys, text, message):
    actions = tmp_path / "actions.yaml"
    actions.write_text(text)
    folder = write_results(tmp_path / "res", standard_rows())
    assert fmea_main(["report", str(folder), "--out", str(tmp_path / "out"), "--actions", str(actions)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and str(actions) in err and message in err, err


# --- 6. the first screen and fmea diff -------------------------------------------------------------------------


def test_summary_counts_and_top_risks(tmp_path):
    from fmea.render import summary, summary_lines
    rep = report_of(tmp_path, standard_rows())
    s = summary(rep)
    # leakage/tracking M (S6 O6 D6), decalibration/tracking M (S6 O7 D10), spool_sticking/offset L (S4 O6 D1)
    assert s["counts"] == {"H": 0, "M": 2, "L": 1}
    assert s["top"].cause.tolist() == ["decalibration", "leakage", "spool_sticking"]
    assert s["not_exercised"] == ["contamination_friction", "spring_loss"]
    assert summary_lines(rep)[0].startswith("Action Priority: 0 high, 2 medium, 1 low (3 rated cause x effect rows, 2 causes")


def test_fmea_diff(tmp_path, capsys):
    old, new = tmp_path / "old", tmp_path / "new"
    assert fmea_main(["report", str(write_results(tmp_path / "r1", standard_rows())), "--out", str(old), "--format", "csv"]) == 0
    rows = [r for r in standard_rows() if r["fault_decalibration_present"] is False]  # decalibration no longer run
    rows += [variant({"spring_loss": 1.0}, offset=True)]  # spring loss now trips the offset criterion
    actions = tmp_path / "a.yaml"
    actions.write_text("leakage/tracking:\n  status: completed\n  revised: {D: 2}\n")
    assert fmea_main(["report", str(write_results(tmp_path / "r2", rows)), "--out", str(new), "--format", "csv",
                      "--actions", str(actions)]) == 0
    capsys.readouterr()
    assert fmea_main(["diff", str(old), str(new / "worksheet.csv")]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    # O: 1 - exp(-1e-6 * 1000) = 1.0e-3 -> 5; no alarm: D 10; S 4-6 x O 4-5 x D 7-10 -> M
    assert "+ spring_loss/offset (AP M, S/O/D 4/5/10)" in lines
    assert "- spring_loss/none (AP -, S/O/D -/-/-)" in lines
    assert any(x.startswith("- decalibration/tracking (AP M, S/O/D 6/7/10)") for x in lines)
    leak = next(x for x in lines if x.startswith("~ leakage/tracking: "))
    assert "revised_D - -> 2" in leak and "status - -> completed" in leak
    assert fmea_main(["diff", str(old), str(old)]) == 0
    assert capsys.readouterr().out.strip() == "no change"
    assert fmea_main(["diff", str(old), str(tmp_path / "nowhere")]) == 2


# --- a real (tiny) programme run ---------------------------------------------------------------------------------


def test_programme_run_ftti_from_each_tests_own_alarms(tmp_path):
    """campaigns/programme_demo.yaml, 40 variants, with FTTIs added: each criterion's detection equals the rule
    computed by hand from its own test's alarm columns, and the trip test (no monitor declared) detects nothing."""
    text = (Path(__file__).resolve().parents[1] / "campaigns" / "programme_demo.yaml").read_text()
    text = text.replace("severity: 6}", "severity: 6, ftti_s: 3.0, reaction_s: 0.2}").replace(
        "severity: 5}", "severity: 5, ftti_s: 2.0}").replace("severity: 10}", "severity: 10, ftti_s: 2.5}")
    path = tmp_path / "prog.yaml"
    path.write_text(text)
    out = tmp_path / "res"
    run_campaign(load_campaign(path, samples=40, output=out), log=lambda m: None)
    frame = load(out)
    rep = build_report(out, make_figures=False)
    assert [c for c in rep.coverage.columns if c.endswith("P(effect)")] == ["ramps: P(effect)", "step: P(effect)", "trip: P(effect)"]
    fams = ev.families(frame)
    onset = ev.onset_time(frame, fams)
    checked = set()
    for r in rep.rows:
        if r["row_kind"] != "effect":
            continue
        mask, _basis, _ = ev.evidence_set(frame, r["family"], fams)
        hit = mask & ev.violated(frame, r["criterion"])
        test, ftti, reaction = {"tracking": ("ramps", 3.0, 0.2), "offset": ("ramps", None, 0.0),
                                "slow_step": ("step", 2.0, 0.0), "slow_trip": ("trip", 2.5, 0.0)}[r["criterion"]]
        if ftti is None:
            continue
        monitors = {"ramps": ["position_deviation", "pressure_band"], "step": ["position_deviation"], "trip": []}[test]
        # the false-alarm gate by hand: a monitor that alarms (anywhere in the programme) on more than the limit
        # (0.01) of the fault-free, ok variants that fail no criterion earns no credit
        quiet = (~frame[[f"fault_{f}_present" for f in fams]].astype(bool).any(axis=1) & (frame.status == "ok")
                 & ~frame.failed.astype(bool)).to_numpy()
        def false_alarm_rate(m):
            column = {"position_deviation": "metric_position_alarm_time_s", "pressure_band": "metric_pressure_alarm_time_s"}[m]
            return np.isfinite(frame[column].to_numpy(dtype=float))[quiet].mean() if quiet.any() else 0.0
        monitors = [m for m in monitors if false_alarm_rate(m) <= 0.01]
        alarm = np.full(len(frame), np.inf)
        for m in monitors:
            column = {"position_deviation": "position_alarm_time_s", "pressure_band": "pressure_alarm_time_s"}[m]
            alarm = np.minimum(alarm, frame[f"metric_{test}.{column}"].to_numpy(dtype=float))
        alarm = np.where(np.isnan(alarm), np.inf, alarm)
        by_hand = int(((alarm >= onset) & (alarm + reaction <= onset + ftti))[hit].sum())
        assert r["detected_variants"] == by_hand, r["row_key"]
        checked.add(r["criterion"])
        if test == "trip":
            assert r["detected_variants"] == 0 and r["D"] == 10
    assert checked == {"tracking", "slow_step", "slow_trip"}  # every test's rule met at least once (seeded run)


# ---- severity from the consequence (issue 17) ------------------------------------------------------------

def _criterion(metric, op, threshold, per_stroke=False):
    from sims.campaign.schema import Criterion
    return Criterion("c", metric, op, threshold, per_stroke, False, "effect", None, "rule", "", None, 0.0, "consequence")


def test_consequence_severity_by_the_table_rule():
    """The shipped table by hand: a criterion's failure set {peak > 115 %} lies beyond the 110 % row (S 9) but
    not the 120 % one, so S 9; {peak > 125 %} lies beyond both: S 10; {|offset| > 3 % stroke} beyond the 2 %
    row: S 4; {overspeed_trip > 0.5}: S 9; a metric the table does not list is refused, naming the criterion."""
    from fmea.ratings import TABLES, load_severity_table
    from fmea.worksheet import criteria_with_consequence_severity
    from sims.parameters import InputError
    table = load_severity_table(TABLES / "severity_turbine_consequence.csv")
    cases = [(("peak_speed_pct", ">", 115.0), 9), (("peak_speed_pct", ">", 125.0), 10),
             (("steady_state_error_m", ">", 0.03, True), 4), (("overspeed_trip", ">", 0.5), 9),
             (("load_swing_pct", ">", 3.0), 6), (("final_speed_pct", "<", 90.0), 8)]
    for args, s in cases:
        (c,) = criteria_with_consequence_severity([_criterion(*args)], table)
        assert c.severity == s, args
        assert c.severity_source.startswith("consequence table row")
    with pytest.raises(InputError, match="criterion c: severity: consequence"):
        criteria_with_consequence_severity([_criterion("rise_time_s", ">", 1.0)], table)
    with pytest.raises(InputError, match="criterion c"):  # below every row: nothing the table can vouch for
        criteria_with_consequence_severity([_criterion("peak_speed_pct", ">", 105.0)], table)


def test_consequence_severity_in_a_campaign_and_the_report_says_which_kind(tmp_path):
    """`severity: consequence` in a campaign file: the report's row carries S from the table and names the
    row in its S note; a typed-in severity says "typed in"; a bad value is one line naming the key."""
    text = (Path(__file__).resolve().parents[1] / "campaigns" / "quick.yaml").read_text()
    text = text.replace('effect: "steady position offset (miscalibrated steam flow)", severity: 4}',
                        'effect: "steady position offset (miscalibrated steam flow)", severity: consequence}')
    assert "severity: consequence" in text
    path = tmp_path / "q.yaml"
    path.write_text(text)
    c = load_campaign(path)
    offset = next(x for x in c.criteria if x.name == "offset")
    assert offset.severity is None and offset.severity_source == "consequence"
    out = tmp_path / "res"
    run_campaign(load_campaign(path, samples=60, output=out), log=lambda m: None)
    rep = build_report(out, make_figures=False)
    rows = [r for r in rep.rows if r["row_kind"] == "effect" and r["criterion"] == "offset"]
    assert rows and all(r["S"] == 4 for r in rows)
    assert all("consequence table row" in r["S_note"] for r in rows)
    tracking = [r for r in rep.rows if r["row_kind"] == "effect" and r["criterion"] == "tracking"]
    assert tracking and all("typed in" in r["S_note"] for r in tracking)
    bad = tmp_path / "bad.yaml"
    bad.write_text(text.replace("severity: consequence}", "severity: conseqence}"))
    from sims.parameters import InputError
    with pytest.raises(InputError, match=r"criteria\[2\]\.severity: must be an integer 1-10 or 'consequence'"):
        load_campaign(bad)


def test_each_row_says_which_severities_cause_its_effect(tmp_path):
    # leakage alone at severities 0.1 .. 1.0: tracking fails from 0.6 on (a clean edge); offset at 0.3 and 0.9
    # only (overlapping: variants without it up to 1.0); healthy variants keep the monitors credited
    sevs = [round(0.1 * i, 1) for i in range(1, 11)]
    rows = [variant({"leakage": s}, tracking=s >= 0.6, offset=s in (0.3, 0.9)) for s in sevs] + [variant({}) for _ in range(4)]
    rep = report_of(tmp_path, rows)
    by = {r["row_key"]: r for r in rep.rows}
    assert by["leakage/tracking"]["severities_that_matter"] == "from severity 0.60 on (none of 10 below it, every one above 0.50)"
    assert by["leakage/offset"]["severities_that_matter"] == ("effect seen from severity 0.30; variants without it "
                                                               "up to 1.00 (fragility figure)")


def test_pareto_follows_the_worksheet_order_and_sums_the_rpn():
    from fmea.figures import pareto, pareto_data
    rows = [{"row_key": "a/x", "AP": "H", "RPN": 90}, {"row_key": "b/x", "AP": "H", "RPN": 120},
            {"row_key": "c/none", "AP": "", "RPN": None}, {"row_key": "d/y", "AP": "M", "RPN": 300},
            {"row_key": "e/y", "AP": "L", "RPN": 90}]
    labels, aps, rpn, cumulative = pareto_data(rows, top=3)
    # the worksheet's order (AP first), not re-sorted by RPN; the unrated row is left out; shares of 600
    assert labels == ["a/x", "b/x", "d/y"] and aps == ["H", "H", "M"]
    assert rpn.tolist() == [90, 120, 300] and cumulative.tolist() == pytest.approx([15.0, 35.0, 85.0])
    assert pareto(rows)[:8] == b"\x89PNG\r\n\x1a\n"
