"""The FMEDA of the safety function (fmea/fmeda.py), the interaction rows, the xlsx export and the rare-event rows, on
small hand-built result sets whose expected figures are computed by hand here (never copied from the code's output)."""
from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

import test_fmea as tf
from fmea import fmeda
from fmea.cli import main as fmea_main
from fmea.report import build_report
from sims.campaign.schema import parse_campaign
from sims.parameters import InputError
from sims.stats import wilson_interval
from test_fmea import INF, variant, write_results
from test_fmea_method import campaign_with

ROOT = Path(__file__).resolve().parents[1]
SAFETY = """  safety_function:
    name: trip protection
    criteria: [tracking]
    safe_criteria: [offset]
    diagnostics: [position_deviation]
    proof_test_interval_h: 8760
    mttr_h: 8
    mrt_h: 8
"""


def fmeda_rows() -> list[dict]:
    """Tracking plays the dangerous failure of the function (FTTI 1 s), offset the safe one (spurious closure)."""
    rows = []
    # leakage alone, 10: 3 tracking with an alarm at 0.5 s (DD), 1 tracking with an alarm at 3 s (late: DU),
    # 1 offset with an alarm (SD), 1 offset without (SU), 4 with no effect (NE)
    rows += [variant({"leakage": 0.5}, tracking=True, exceed=0.4, pos_alarm=0.5) for _ in range(3)]
    rows += [variant({"leakage": 0.5}, tracking=True, exceed=0.4, pos_alarm=3.0)]
    rows += [variant({"leakage": 0.5}, offset=True, pos_alarm=2.0), variant({"leakage": 0.5}, offset=True)]
    rows += [variant({"leakage": 0.1}) for _ in range(4)]
    # decalibration alone, 5: tracking, never an alarm (DU 5 of 5)
    rows += [variant({"decalibration": 0.8}, tracking=True, exceed=1.0) for _ in range(5)]
    # spring loss alone, 5: no effect on any criterion: NOT EXERCISED, counted wholly DU
    rows += [variant({"spring_loss": 0.5}) for _ in range(5)]
    # spool sticking alone, 2: offset, no alarm (SU 2 of 2)
    rows += [variant({"spool_sticking": 1.0}, offset=True) for _ in range(2)]
    # contamination alone, 1: tracking, alarm at 0.2 s (DD 1 of 1)
    rows += [variant({"contamination_friction": 0.5}, tracking=True, exceed=0.1, pos_alarm=0.2)]
    rows += [variant({}) for _ in range(4)]  # healthy, no false alarm: the monitor keeps its credit
    return rows


@pytest.fixture
def fmeda_report(tmp_path, monkeypatch):
    campaign_with(monkeypatch, ('effect: "position deviates", severity: 6',
                                'effect: "position deviates", severity: 6, ftti_s: 1.0'),
                  ("occurrence_per_hour: 1.0e-5}", "occurrence_per_hour: 1.0e-5, occurrence_error_factor: 3}"),
                  ("  false_alarm_limit: 0.5", SAFETY + "  false_alarm_limit: 0.5"))
    return build_report(write_results(tmp_path / "res", fmeda_rows()), make_figures=False)


def test_fmeda_figures_by_hand(fmeda_report):
    f = fmeda_report.fmeda
    t = f.totals
    rows = f.table.set_index("family")
    assert [rows.loc["leakage", f"k_{k}"] for k in fmeda.CLASSES] == [3, 1, 1, 1, 4]
    # spring loss ran in the function's own test (the campaign's one profile) and never violated its criterion:
    # no-effect, 5 of 5, with the Wilson bound of 0 of 5 on its dangerous share (not assumed DU)
    assert [rows.loc["spring_loss", f"k_{k}"] for k in fmeda.CLASSES] == [0, 0, 0, 0, 5]
    assert rows.loc["spring_loss", "note"] != fmeda.ASSUMED_DU
    # lambda_xx = lambda_f k_xx / n, summed over the families (rates: leakage 1e-5, decalibration 2e-5,
    # spring loss 1e-6, spool sticking 5e-6, contamination 2e-5)
    dd = 1e-5 * 3 / 10 + 2e-5 * 1  # leakage, contamination
    du = 1e-5 * 1 / 10 + 2e-5 * 1  # leakage, decalibration
    sd, su, ne = 1e-5 / 10, 1e-5 / 10 + 5e-6, 1e-5 * 4 / 10 + 1e-6
    for key, value in (("DD", dd), ("DU", du), ("SD", sd), ("SU", su), ("NE", ne)):
        assert t[f"lambda_{key}"][0] == pytest.approx(value, rel=1e-12), key
    assert (dd, du) == pytest.approx((2.3e-5, 2.1e-5), rel=1e-12)
    # DC = 2.3e-5 / 4.4e-5; SFF = (7e-6 + 2.3e-5) / (7e-6 + 4.4e-5): no-effect failures are not in it
    assert t["DC"][0] == pytest.approx(23 / 44, rel=1e-12)
    assert t["SFF"][0] == pytest.approx(30 / 51, rel=1e-12)
    # PFDavg = 2.1e-5 (8760 / 2 + 8) + 2.3e-5 * 8 = 0.092148 + 0.000184
    assert t["PFDavg"][0] == pytest.approx(0.092332, rel=1e-12)
    assert t["SIL"] == "SIL 1"
    # tolerances alone: 0 of the 4 fault-free variants fail the function (Wilson upper bound z^2 / (4 + z^2))
    assert t["P_dangerous_no_fault"][:3] == pytest.approx((0.0, 0.0, wilson_interval(0, 4)[1]), rel=1e-12)
    # the upper bound of lambda_DU: Wilson upper of each fraction x the top of the rate band (leakage EF 3)
    du_hi = (wilson_interval(1, 10)[1] * 3e-5 + 1.0 * 2e-5 + wilson_interval(0, 5)[1] * 1e-6 + wilson_interval(0, 1)[1] * 2e-5
             + wilson_interval(0, 2)[1] * 5e-6)
    assert t["lambda_DU"][2] == pytest.approx(du_hi, rel=1e-12)
    dd_lo = wilson_interval(3, 10)[0] * 1e-5 / 3 + wilson_interval(1, 1)[0] * 2e-5
    assert t["lambda_DD"][1] == pytest.approx(dd_lo, rel=1e-12)
    assert t["DC"][1] == pytest.approx(dd_lo / (dd_lo + du_hi), rel=1e-12)
    assert t["PFDavg"][2] == pytest.approx(du_hi * 4388 + t["lambda_DD"][2] * 8, rel=1e-12)


def test_fmeda_on_the_first_screen_and_in_the_exports(fmeda_report, tmp_path):
    from fmea.render import summary_lines, to_html, write_report
    line = next(x for x in summary_lines(fmeda_report) if x.startswith("FMEDA of 'trip protection'"))
    assert "DC 0.523" in line and "SFF 0.588" in line and "PFDavg 0.0923" in line and "SIL 1 band" in line  # 23/44, 30/51
    assert not any("counted dangerous undetected (conservative)" in x for x in summary_lines(fmeda_report))
    assert "FMEDA of the safety function: trip protection" in to_html(fmeda_report)
    write_report(fmeda_report, tmp_path / "out", ("csv", "md"))
    csv = pd.read_csv(tmp_path / "out" / "fmeda.csv").set_index("family")
    assert csv.loc["total", "lambda_DD"] == pytest.approx(2.3e-5) and csv.loc["leakage", "DD/DU/SD/SU/NE (variants)"] == "3/1/1/1/4"
    assert "## FMEDA of the safety function" in (tmp_path / "out" / "report.md").read_text()


def test_sil_bands_low_demand():
    assert [fmeda.sil_band(p) for p in (5e-2, 1e-2, 5e-3, 1e-3, 2e-4, 1e-4, 3e-5, 1e-5)] == \
        ["SIL 1", "SIL 1", "SIL 2", "SIL 2", "SIL 3", "SIL 3", "SIL 4", "SIL 4"]
    assert fmeda.sil_band(0.2).startswith("no SIL") and fmeda.sil_band(1e-6).startswith("below the SIL 4 band")
    assert fmeda.pfd_avg_1oo1(1e-6, 1e-5, 8760, 8, 24) == pytest.approx(1e-6 * 4388 + 1e-5 * 24, rel=1e-12)


def test_diagnostic_test_of_a_programme_detects():
    """A partial-stroke test's failing criterion detects; a monitor declared only on another test reads that test's
    alarm column; the trip criterion's FTTI applies to it."""
    frame = pd.DataFrame([variant({"spring_loss": 0.5}) for _ in range(4)])
    frame["fail_slow_trip"] = [True, True, True, False]
    frame["fail_pst"] = [True, False, False, False]
    frame["fail_spurious"] = [False, False, False, True]
    frame["metric_ops.position_alarm_time_s"] = [INF, 0.5, 5.0, 1.0]
    crit = [SimpleNamespace(name="slow_trip", test="trip", ftti_s=2.0, reaction_s=0.5),
            SimpleNamespace(name="pst", test="pst", ftti_s=None, reaction_s=0.0),
            SimpleNamespace(name="spurious", test="trip", ftti_s=None, reaction_s=0.0)]
    ctx = SimpleNamespace(criteria=crit, credited=["position_deviation"], tests=[("ops", "ramps"), ("pst", "p"), ("trip", "t")],
                          test_monitors={"ops": ["position_deviation"], "pst": [], "trip": []})
    sf = fmeda.SafetyFunction("trip", ("slow_trip",), ("spurious",), ("position_deviation", "pst"), 8760.0, 8.0, 8.0)
    c = fmeda.classify(frame, ctx, sf)
    # variant 0: the PST fails -> DD; 1: alarm 0.5 + 0.5 <= 2 -> DD; 2: alarm 5 s too late -> DU; 3: safe, alarm -> SD
    assert c["dangerous"].tolist() == [True, True, True, False]
    assert c["detected"].tolist() == [True, True, False, False]
    assert c["safe_detected"].tolist() == [False, False, False, True]


PROGRAMME = (ROOT / "campaigns" / "programme_demo.yaml").read_text()


@pytest.mark.parametrize("block, message", [
    ("{name: t, criteria: [slow_trip], diagnostics: [], proof_test_interval_h: 8760, mttr_h: 8}", "missing required key 'mrt_h'"),
    ("{name: t, criteria: [slow_trip], diagnostics: [], proof_test_interval_h: 8760, mttr_h: 8, mrt_h: 8, sil: 2}",
     "safety_function.sil: unknown key"),
    ("{name: t, criteria: [slow_closure], diagnostics: [], proof_test_interval_h: 8760, mttr_h: 8, mrt_h: 8}",
     "safety_function.criteria: slow_closure: no such criterion"),
    ("{name: t, criteria: [slow_trip], safe_criteria: [slow_trip], diagnostics: [], proof_test_interval_h: 1, mttr_h: 8, mrt_h: 8}",
     "safety_function.safe_criteria: slow_trip: also a dangerous criterion"),
    ("{name: t, criteria: [slow_trip], diagnostics: [pst], proof_test_interval_h: 8760, mttr_h: 8, mrt_h: 8}",
     "safety_function.diagnostics: pst: neither a declared monitor"),
    ("{name: t, criteria: [slow_trip], diagnostics: [trip], proof_test_interval_h: 8760, mttr_h: 8, mrt_h: 8}",
     "safety_function.diagnostics: trip: its criteria slow_trip judge the safety function"),
    ("{name: t, criteria: [slow_trip], diagnostics: [step], proof_test_interval_h: 0, mttr_h: 8, mrt_h: 8}",
     "safety_function.proof_test_interval_h: must be > 0"),
    ("{name: t, criteria: [], diagnostics: [step], proof_test_interval_h: 1, mttr_h: 8, mrt_h: 8}",
     "safety_function.criteria: must name at least one criterion"),
])
def test_safety_function_keys_strict(tmp_path, block, message):
    text = PROGRAMME + f"  safety_function: {block}\n"
    with pytest.raises(InputError, match=message) as err:
        parse_campaign(text, tmp_path / "p.yaml")
    assert "\n" not in str(err.value)
    good = PROGRAMME + ("  safety_function: {name: t, criteria: [slow_trip], diagnostics: [step, position_deviation], "
                        "proof_test_interval_h: 8760, mttr_h: 8, mrt_h: 24}\n")
    sf = parse_campaign(good, tmp_path / "p.yaml").fmea["safety_function"]
    assert sf == {"name": "t", "criteria": ["slow_trip"], "safe_criteria": [], "diagnostics": ["step", "position_deviation"],
                  "proof_test_interval_h": 8760.0, "mttr_h": 8.0, "mrt_h": 24.0}


def test_sims_validate_exit_2_on_a_bad_safety_function(tmp_path, capsys):
    from sims.cli import main as sims_main
    path = tmp_path / "p.yaml"
    path.write_text(PROGRAMME + "  safety_function: {name: t, criteria: [nowhere], diagnostics: [], "
                                "proof_test_interval_h: 8760, mttr_h: 8, mrt_h: 8}\n")
    assert sims_main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "fmea.safety_function.criteria: nowhere" in err


# --- interaction rows ------------------------------------------------------------------------------------------


def interaction_rows_frame() -> list[dict]:
    rows = []
    # single-fault evidence: leakage 1 of 10 tracking, decalibration 1 of 10, spool sticking 5 of 10
    rows += [variant({"leakage": 0.5}, tracking=(i == 0), exceed=1.0 if i == 0 else INF) for i in range(10)]
    rows += [variant({"decalibration": 0.5}, tracking=(i == 0), exceed=1.0 if i == 0 else INF) for i in range(10)]
    rows += [variant({"spool_sticking": 1.0}, tracking=(i < 5), exceed=1.0 if i < 5 else INF) for i in range(10)]
    # leakage + decalibration: 10 of 10 tracking. Prediction 1 - 0.9 * 0.9 = 0.19, its interval from Wilson(1, 10)
    # = [0.0179, 0.404]: [0.0355, 0.645]; the joint's Wilson(10, 10) = [0.722, 1]: no overlap -> an interaction row
    rows += [variant({"leakage": 0.5, "decalibration": 0.5}, tracking=True, exceed=1.0, pos_alarm=0.5) for _ in range(10)]
    # leakage + spool sticking: 5 of 10. Prediction 1 - 0.9 * 0.5 = 0.55: Wilson(5, 10) overlaps it -> no row
    rows += [variant({"leakage": 0.5, "spool_sticking": 1.0}, tracking=(i < 5), exceed=1.0 if i < 5 else INF)
             for i in range(10)]
    # three faults at once are never used for a pair
    rows += [variant({"leakage": 0.5, "decalibration": 0.5, "spool_sticking": 1.0}) for _ in range(10)]
    return rows


def test_interaction_rows_synergistic_pair_only(tmp_path):
    rep = build_report(write_results(tmp_path / "res", interaction_rows_frame()), make_figures=False)
    inter = [r for r in rep.rows if r["row_kind"] == "interaction"]
    assert [r["row_key"] for r in inter] == ["decalibration+leakage/tracking"]
    (r,) = inter
    assert r["failure_cause"].startswith("decalibration + leakage") and (r["variants"], r["effect_variants"]) == (10, 10)
    lo, hi = wilson_interval(1, 10)
    assert f"= {0.19:.3g} [{1 - (1 - lo) ** 2:.3g}, {1 - (1 - hi) ** 2:.3g}]" in r["note"] and "synergistic" in r["note"]
    # rated like the others: S 6; O of both causes within 1000 h: (1 - e^-0.02)(1 - e^-0.01) = 1.97e-4 -> 4 (FMEA-4
    # band [1e-4, 5e-4)); D: all 10 alarmed at 0.5 s, before the exceedance at 1 s -> 10 of 10 -> 1
    p = (1 - math.exp(-2e-5 * 1000)) * (1 - math.exp(-1e-5 * 1000))
    assert r["p_cause"] == f"{p:.3g}"
    assert (r["S"], r["O"], r["D"]) == (6, 4, 1)
    assert r["AP"] == rep.ctx.ap.priority(6, r["O"], 1)
    assert rep.worksheet.set_index("row_key").loc["decalibration+leakage/tracking", "row_kind"] == "interaction"


# --- report.xlsx -----------------------------------------------------------------------------------------------


def test_xlsx_matches_the_worksheet(fmeda_report, tmp_path):
    openpyxl = pytest.importorskip("openpyxl")
    from fmea.render import write_report
    write_report(fmeda_report, tmp_path / "out", ("xlsx",))
    wb = openpyxl.load_workbook(tmp_path / "out" / "report.xlsx")
    assert wb.sheetnames == ["DFMEA", "evidence", "criticality", "coverage", "FMEDA"]
    ws = wb["DFMEA"]
    col_a = [ws.cell(row=i, column=1).value for i in range(1, ws.max_row + 1)]
    assert col_a[0] == "FMEA / FMECA report: synthetic"
    assert any(str(v).startswith("team: not stated; date: not stated; revision: not stated") for v in col_a)
    header = col_a.index("row")
    heads = [c.value for c in ws[header + 1]]
    assert heads[:3] == ["row", "component", "function"] and "failure mode (FM)" in heads
    assert ws.freeze_panes == f"B{header + 2}"
    keys = [r["row_key"] for r in fmeda_report.rows]
    assert col_a[header + 1:header + 1 + len(keys)] == keys  # the form's order: by AP, then RPN
    ap, s, rpn = heads.index("AP") + 1, heads.index("S") + 1, heads.index("RPN") + 1
    for i, r in enumerate(fmeda_report.rows, start=header + 2):
        assert ws.cell(row=i, column=ap).value == (r["AP"] or None)
        assert ws.cell(row=i, column=s).value == r["S"] and ws.cell(row=i, column=rpn).value == r["RPN"]
    # leakage/tracking: S 6, O 6 (1 - e^-0.01 = 0.00995), D: 3 of 4 within the 1 s FTTI = 0.75 -> 6; AP M: amber
    i = header + 2 + keys.index("leakage/tracking")
    assert (ws.cell(row=i, column=s).value, ws.cell(row=i, column=ap).value) == (6, "M")
    assert ws.cell(row=i, column=ap).fill.fgColor.rgb.endswith("F8D98B")
    f = wb["FMEDA"]
    values = [[c.value for c in row] for row in f.iter_rows()]
    dc = next(row for row in values if row[0] == "DC = lambda_DD / lambda_D")
    assert dc[1] == f"{23 / 44:.3g}"


# --- rare-event rows -------------------------------------------------------------------------------------------


def rare_rows_frame() -> list[dict]:
    """Two subset-simulation runs (weights of each run sum to 1/2; levels restart at 0): margin <= 0 is the effect."""
    def v(faults, w, level, margin, alarm=INF):
        row = variant(faults, tracking=margin <= 0, exceed=0.5 if margin <= 0 else INF, pos_alarm=alarm)
        row.update(weight=w, level=level, margin=margin)
        return row
    run0 = [v({}, 0.4, 0, 1.0), v({"leakage": 0.5}, 0.05, 0, 0.5), v({"leakage": 0.5}, 0.025, 1, -0.1),
            v({"leakage": 0.5}, 0.025, 1, -0.2, alarm=0.3)]
    run1 = [v({}, 0.4, 0, 2.0), v({"leakage": 0.5}, 0.05, 0, 0.3), v({"leakage": 0.5}, 0.025, 1, -0.05),
            v({}, 0.025, 1, -0.3)]
    return run0 + run1


def write_rare_results(folder: Path) -> Path:
    import json
    write_results(folder, rare_rows_frame())
    manifest = json.loads((folder / "_manifest.json").read_text())
    manifest["rare"] = {"method": "subset", "criterion": "tracking", "target_cov": 0.2, "max_variants": 100,
                        "result": {"probability": 0.1, "cov": 0.2, "interval": [0.06, 0.15], "variants": 8, "runs": 2,
                                   "levels_per_run": [2, 2], "numerics_failed": 0, "converged": True}}
    (folder / "_manifest.json").write_text(json.dumps(manifest))
    return folder


def test_rare_event_rows_hand_computed(tmp_path, monkeypatch):
    from scipy import stats
    campaign_with(monkeypatch, ('effect: "position deviates", severity: 6',
                                'effect: "position deviates", severity: 6, ftti_s: 1.0'),
                  ("  false_alarm_limit: 0.5", SAFETY.replace("safe_criteria: [offset]", "safe_criteria: []")
                   + "  false_alarm_limit: 0.5"))
    rep = build_report(write_rare_results(tmp_path / "rare"), make_figures=False)
    rows = {r["row_key"]: r for r in rep.rows}
    assert set(rows) == {"all/tracking", "leakage/tracking", "spool_sticking/tracking", "spring_loss/tracking",
                         "decalibration/tracking", "none/tracking"}  # contamination: presence 0, no row
    whole = rows["all/tracking"]
    assert whole["p_effect"] == "0.1" and whole["p_effect_ci95"] == "[0.06, 0.15]" and whole["row_kind"] == "rare-event estimate"
    assert "subset simulation" in whole["evidence_basis"] and "CoV 0.2" in whole["evidence_basis"] and "8 calls" in whole["evidence_basis"]
    # P(only leakage) = 0.2 (1 - 0.1)(1 - 0.1)(1 - 0.2)(1 - 0) = 0.1296; P(effect, only leakage) = 0.025 + 0.025 + 0.025
    leak = rows["leakage/tracking"]
    p = 0.075 / 0.1296
    assert leak["_p_effect"] == pytest.approx(p, rel=1e-12)
    # per run: 2 x 0.05 / 0.1296 and 2 x 0.025 / 0.1296, i.e. 2x and x: mean 1.5x, sd x / sqrt 2, CoV = 1/3
    assert leak["_cov"] == pytest.approx(1 / 3, rel=1e-12)
    s = math.sqrt(math.log(1 + 1 / 9))
    t = stats.t.ppf(0.975, 1)
    # (the log-normal upper end, 35.8 with Student's t at 1 degree of freedom, is cut at 1: a probability)
    assert leak["_ci"] == pytest.approx((p * math.exp(-t * s), min(1.0, p * math.exp(t * s))), rel=1e-12)
    assert "rare-event estimate, weighted" in leak["note"] and "CoV 0.333" in leak["note"]
    # P(detect | effect): 0.025 of 0.075 (the alarm at 0.3 s, within the 1 s FTTI) = 1/3 -> D 8 ([0.2, 0.4)); S 6, O 6
    assert (leak["S"], leak["O"], leak["D"]) == (6, 6, 8) and leak["AP"] == rep.ctx.ap.priority(6, 6, 8)
    # tolerances alone: P(no fault) = 0.9 * 0.9 * 0.8 * 0.8 = 0.5184; only run 1 shows it: per run (0, 2x): CoV 1
    none = rows["none/tracking"]
    assert none["_p_effect"] == pytest.approx(0.025 / 0.5184, rel=1e-12) and none["_cov"] == pytest.approx(1.0, rel=1e-12)
    assert rows["spring_loss/tracking"]["p_effect"] == "" and "not estimable" in rows["spring_loss/tracking"]["note"]
    # the FMEDA from the weights: leakage's lambda_DD = 1e-5 x 0.025 / 0.1296, lambda_DU = 1e-5 x 0.05 / 0.1296;
    # families with no single-fault variant count wholly DU: spool sticking 5e-6, spring loss 1e-6, decalibration 2e-5,
    # contamination 2e-5
    t = rep.fmeda.totals
    assert t["lambda_DD"][0] == pytest.approx(1e-5 * 0.025 / 0.1296, rel=1e-12)
    assert t["lambda_DU"][0] == pytest.approx(1e-5 * 0.05 / 0.1296 + 5e-6 + 1e-6 + 2e-5 + 2e-5, rel=1e-12)
    assert t["P_dangerous_no_fault"][0] == pytest.approx(0.025 / 0.5184, rel=1e-12)
    from fmea.render import header_lines, to_html
    assert any(x.startswith("RARE-EVENT campaign (subset on criterion tracking): P = 0.1, CoV 0.2") for x in header_lines(rep))
    assert "rare-event estimate" in to_html(rep)
    from fmea.render import summary
    assert sum(summary(rep)["counts"].values()) == 1  # leakage/tracking: the one weighted row with S, O and D


def test_fmea_report_on_a_rare_folder_cli(tmp_path, capsys):
    folder = write_rare_results(tmp_path / "rare")
    assert fmea_main(["report", str(folder), "--out", str(tmp_path / "out")]) == 0
    assert (tmp_path / "out" / "report.xlsx").exists() and (tmp_path / "out" / "report.html").exists()
    import json
    manifest = json.loads((folder / "_manifest.json").read_text())
    manifest["rare"]["result"] = None
    (folder / "_manifest.json").write_text(json.dumps(manifest))
    capsys.readouterr()
    assert fmea_main(["report", str(folder), "--out", str(tmp_path / "out2")]) == 2
    assert "rare-event run not finished" in capsys.readouterr().err


def test_a_fault_outside_the_functions_model_is_left_out_and_one_without_evidence_is_assumed_du():
    # the function is judged on the actuator alone (test trip runs st_lp): the ESV's failure is not in its hardware
    sf = fmeda.SafetyFunction("trip closure", ("slow_trip",), (), (), 8760.0, 8.0, 8.0)
    ctx = SimpleNamespace(criteria=[SimpleNamespace(name="slow_trip", test="trip")],
                          test_models={"trip": ("st_lp", ("spring_loss", "leakage")),
                                       "rejection": ("st_turbine", ("spring_loss", "leakage", "esv_failure"))})
    assert not fmeda.in_the_function(ctx, sf, "esv_failure")
    assert fmeda.in_the_function(ctx, sf, "spring_loss")
    # a Context that does not say which model a test runs keeps every family in the function
    assert fmeda.in_the_function(SimpleNamespace(criteria=ctx.criteria), sf, "esv_failure")
