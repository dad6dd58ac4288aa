"""fmea report: ratings against hand calculations on small synthetic result sets, the AP table cell by
cell, intervals against known values, bad input, and the rendered report in headless Chromium."""
from __future__ import annotations

import io
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from fmea import evidence as ev
from fmea.cli import main as fmea_main
from fmea.ratings import TABLES, load_ap_table, load_rating_table
from fmea.report import build_report
from fmea.sensitivity import rank_correlations
from fmea.worksheet import NOT_RATED, criticality, mission_probability, severity_class
from sims.campaign.schema import parse_campaign
from sims.parameters import InputError
from sims.stats import clopper_pearson_interval, wilson_interval

INF = math.inf
CAMPAIGN = """\
name: synthetic
model: st_lp
profile: consecutive_ramps
samples: {samples}
seed: 1
chunk_size: {chunk}
tolerances:
  supply_pressure_pa: {{dist: normal, sd: 0.03, relative: true}}
faults:
  contamination_friction: {{probability: 0.0, severity: 0.5, occurrence_per_hour: 2.0e-5}}
  spool_sticking: {{probability: 0.1, severity: 1.0, occurrence_per_hour: 5.0e-6}}
  spring_loss: {{probability: 0.1, severity: {{dist: uniform, low: 0.0, high: 1.0}}, occurrence_per_hour: 1.0e-6}}
  leakage: {{probability: 0.2, severity: {{dist: uniform, low: 0.0, high: 1.0}}, occurrence_per_hour: 1.0e-5}}
  decalibration: {{probability: 0.2, severity: {{dist: uniform, low: 0.0, high: 1.0}}, occurrence_per_hour: 2.0e-5}}
criteria:
  - {{name: tracking, metric: tracking_error_max_m, op: ">", threshold: 4 % stroke, effect: "position deviates", severity: 6}}
  - {{name: offset, metric: steady_state_error_m, abs: true, op: ">", threshold: 0.001, effect: "steady offset", severity: 4}}
monitors:
  position_deviation: {{band: 3.5 % stroke, delay_s: 0.3}}
  pressure_band: {{band_pa: 15000, delay_s: 0.2}}
fmea:
  item: test actuator
  function: follow the demand
  mission_time_h: 1000
  false_alarm_limit: 0.5  # the standard rows' healthy set has 1 false alarm in 6; the gate's own tests lower it
{extra}"""
FAMILIES = ["contamination_friction", "spool_sticking", "spring_loss", "leakage", "decalibration"]


def variant(faults: dict, tracking=False, offset=False, exceed=INF, pos_alarm=INF, pres_alarm=INF, status="ok",
            supply=8e5) -> dict:
    """One results row: ``faults`` maps family -> severity of the faults present."""
    row = {"param_supply_pressure_pa": supply}
    for f in FAMILIES:
        row[f"fault_{f}_present"] = f in faults
        row[f"fault_{f}_severity"] = faults.get(f, np.nan)
        row[f"fault_{f}_onset_s"] = 0.0 if f in faults else np.nan
    row.update(metric_tracking_error_max_m=0.0, metric_steady_state_error_m=0.0, metric_position_alarm_time_s=pos_alarm,
               metric_pressure_alarm_time_s=pres_alarm, metric_tracking_exceed_time_s=exceed,
               fail_tracking=tracking, fail_offset=offset, failed=tracking or offset, status=status)
    return row


def write_results(folder: Path, rows: list[dict], samples: int | None = None, extra: str = "",
                  campaign_file: Path | None = None) -> Path:
    """A results folder as `sims run` writes it (chunk Parquet with campaign metadata, manifest)."""
    folder.mkdir(parents=True, exist_ok=True)
    samples = samples or len(rows)
    text = CAMPAIGN.format(samples=samples, chunk=max(len(rows), 1), extra=extra)
    c = parse_campaign(text, campaign_file or folder / "_campaign.yaml")
    frame = pd.DataFrame(rows)
    frame.insert(0, "variant", np.arange(len(frame), dtype=np.int64))
    ok = (frame.status == "ok").to_numpy()
    for col in ("fail_tracking", "fail_offset", "failed"):
        frame[col] = pd.arrays.BooleanArray(frame[col].to_numpy(dtype=bool) & ok, ~ok)
    frame["status"] = pd.Categorical(frame.status, categories=["ok", "numerics_failed"])
    table = pa.Table.from_pandas(frame, preserve_index=False)
    meta = {**(table.schema.metadata or {}), b"campaign_yaml": text.encode(), b"campaign_hash": c.identity.encode(),
            b"campaign_name": b"synthetic", b"code_version": b"test", b"model": b"st_lp"}
    buf = io.BytesIO()
    pq.write_table(table.replace_schema_metadata(meta), buf)
    (folder / "chunk-000000.parquet").write_bytes(buf.getvalue())
    if campaign_file is not None:
        campaign_file.write_text(text)
    manifest = {"campaign_name": "synthetic", "campaign_file": str(campaign_file or folder / "_campaign.yaml"),
                "campaign_hash": c.identity, "code_version": "test", "model": "st_lp", "samples": samples,
                "chunk_size": max(len(rows), 1), "n_chunks": math.ceil(samples / max(len(rows), 1)),
                "chunks": {"0": {"file": "chunk-000000.parquet", "rows": len(rows)}}, "complete": samples == len(rows)}
    (folder / "_manifest.json").write_text(json.dumps(manifest))
    (folder / "_campaign.yaml").write_text(text)
    return folder


def standard_rows() -> list[dict]:
    rows = []
    # leakage alone, 10 variants: 4 violate tracking (3 of them alarmed before the exceedance), none offset.
    for i in range(10):
        tr = i < 4
        rows.append(variant({"leakage": 0.1 * i}, tracking=tr, exceed=2.0 if tr else INF,
                            pos_alarm=1.5 if i < 3 else (3.0 if tr else INF)))
    # spring_loss alone, 5 variants: no effect at all (zero failures).
    rows += [variant({"spring_loss": 0.2 * i}) for i in range(5)]
    # decalibration alone: one variant (tracking violated at 1 s, alarm only at 4 s: not detected).
    rows.append(variant({"decalibration": 0.7}, tracking=True, exceed=1.0, pres_alarm=4.0))
    # spool_sticking never alone: 3 variants with leakage too, all violate offset (end-of-test criterion),
    # alarms at 5 s (before the end of the 20 s test) -> all detected. Also a numerically failed one.
    rows += [variant({"spool_sticking": 1.0, "leakage": 0.5}, offset=True, pos_alarm=5.0) for _ in range(3)]
    rows.append(variant({"spool_sticking": 1.0, "leakage": 0.5}, status="numerics_failed"))
    # fault-free variants: 6, one false alarm.
    rows += [variant({}, pos_alarm=(7.0 if i == 0 else INF)) for i in range(6)]
    return rows


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    folder = write_results(tmp_path_factory.mktemp("res") / "synthetic", standard_rows())
    return build_report(folder, make_figures=False)


def rows_of(report, family):
    return [r for r in report.rows if r["family"] == family]


# --- intervals against known values ----------------------------------------------------------------------------


def test_wilson_known_values():
    # 4 of 10: (0.1682, 0.6873) (Newcombe, Stat. Med. 17, 1998, Table I method 3 gives the same score interval)
    low, high = wilson_interval(4, 10)
    assert (round(low, 4), round(high, 4)) == (0.1682, 0.6873)
    # k = 0 and k = n: closed forms, z^2 / (n + z^2)
    z2 = 1.959963984540054 ** 2
    assert wilson_interval(0, 10)[0] == 0.0 and wilson_interval(0, 10)[1] == pytest.approx(z2 / (10 + z2), rel=1e-12)
    assert wilson_interval(10, 10)[0] == pytest.approx(10 / (10 + z2), rel=1e-12)
    assert wilson_interval(1, 1)[0] == pytest.approx(1 / (1 + z2), rel=1e-12)


def test_clopper_pearson_known_values():
    # zero failures in n: upper = 1 - (alpha/2)^(1/n) exactly
    assert clopper_pearson_interval(0, 10)[1] == pytest.approx(1 - 0.025 ** 0.1, rel=1e-10)
    assert clopper_pearson_interval(10, 10)[0] == pytest.approx(0.025 ** 0.1, rel=1e-10)


# --- ratings against hand calculations ------------------------------------------------------------------------


def test_single_fault_row_hand_computed(report):
    (r,) = rows_of(report, "leakage")
    assert r["evidence_basis"] == ev.SINGLE
    assert (r["variants"], r["effect_variants"], r["detected_variants"]) == (10, 4, 3)
    # O rates the cause: 1 - exp(-1e-5 * 1000) = 0.0099502 -> band [2e-3, 1e-2) -> 6
    assert r["_p_cause"] == pytest.approx(1 - math.exp(-1e-2), rel=1e-12)
    assert r["O"] == 6
    # D: 3 of 4 = 0.75 -> band [0.6, 0.8) -> 6
    assert r["_p_detect"] == 0.75 and r["D"] == 6
    assert (r["S"], r["RPN"]) == (6, 216)
    assert r["AP"] == "M"  # S 4-6, O 6-7, D 5-6
    assert r["_ci"] == pytest.approx((0.1682, 0.6873), abs=5e-5)
    # MIL-STD-1629A: Cm = beta alpha lambda_p t = 0.4 * (1e-5 / 5.6e-5) * 5.6e-5 * 1000 (tracking: S 6, class III)
    (cm,) = report.criticality[report.criticality.family == "leakage"].to_dict("records")
    assert cm["class"] == "III marginal" and cm["cm"] == pytest.approx(4e-3, rel=1e-12)
    assert cm["alpha"] == pytest.approx(1e-5 / 5.6e-5, rel=1e-12)


def test_zero_failures_row(report):
    (r,) = rows_of(report, "spring_loss")
    # zero effects in 5 variants: not exercised, never O 1 (issue 18); the 0-of-5 evidence is still shown
    assert r["row_kind"] == "not exercised" and r["failure_effect"] == NOT_RATED and NOT_RATED in r["note"]
    assert (r["variants"], r["effect_variants"]) == (5, 0)
    assert r["_p_effect"] == 0.0 and r["_ci"][1] == pytest.approx(wilson_interval(0, 5)[1])
    assert r["O"] is None and r["S"] is None and r["D"] is None and r["AP"] == ""
    assert r["_ci"][0] == 0.0 and r["p_effect_ci95"].startswith("[0, ")  # not 1.39e-17


def test_one_variant_row(report):
    (r,) = rows_of(report, "decalibration")
    assert (r["variants"], r["effect_variants"], r["detected_variants"]) == (1, 1, 0)
    # p = 1: 1 - exp(-2e-5 * 1000) = 0.0198 -> O 7; alarm (4 s) after the exceedance (1 s): D 10
    assert (r["O"], r["D"], r["S"], r["RPN"], r["AP"]) == (7, 10, 6, 420, "M")
    assert r["_ci"][0] == pytest.approx(wilson_interval(1, 1)[0])


def test_all_failures_multi_fault_fallback(report):
    (r,) = rows_of(report, "spool_sticking")
    assert r["evidence_basis"] == ev.MULTI
    assert "1 variants failed numerically" in r["note"]
    assert (r["variants"], r["effect_variants"], r["detected_variants"]) == (3, 3, 3)
    # p = 1: 1 - exp(-5e-6 * 1000) = 0.004988 -> O 6; offset judged at the end of the test, alarm at 5 s: D 1
    assert (r["S"], r["O"], r["D"], r["RPN"], r["AP"]) == (4, 6, 1, 24, "L")


def test_not_exercised_row_has_no_numbers(report):
    (r,) = rows_of(report, "contamination_friction")
    assert r["row_kind"] == "not exercised" and NOT_RATED in r["note"]
    assert all(r[k] in ("", None) for k in ("S", "O", "D", "RPN", "AP", "p_effect", "p_detect"))
    ws = report.worksheet[report.worksheet.family == "contamination_friction"]
    assert ws.O.isna().all() and ws.p_effect.eq("").all()


def test_several_effects_give_a_row_each_and_a_worst_effect_row(tmp_path):
    rows = [variant({"leakage": 0.5}, tracking=True, exceed=2.0, pos_alarm=1.0),
            variant({"leakage": 0.6}, offset=True), variant({"leakage": 0.1})]
    rep = build_report(write_results(tmp_path / "r", rows), make_figures=False)
    kinds = {r["criterion"]: (r["row_kind"], r["S"], r["effect_variants"]) for r in rows_of(rep, "leakage")}
    assert kinds == {"tracking": ("effect", 6, 1), "offset": ("effect", 4, 1), "any": ("all effects", 6, 2)}
    (worst,) = [r for r in rows_of(rep, "leakage") if r["criterion"] == "any"]
    # detection of "any": variant 1 alarmed at 1 s before its 2 s exceedance; variant 2 never alarmed
    assert (worst["detected_variants"], worst["D"]) == (1, 7)


def test_baseline_and_false_alarms(report):
    b = report.baseline.set_index("quantity")
    assert b.loc["P(tracking violated | no fault)", "k"] == 0 and b.loc["P(tracking violated | no fault)", "n"] == 6
    fa = b.loc["P(position_deviation alarms | no fault, no criterion violated) (false alarms)"]
    assert (fa.k, fa.n) == (1, 6) and fa.verdict.startswith("credited")  # 1/6 <= the fixture's limit 0.5
    assert b.loc["P(pressure_band alarms | no fault, no criterion violated) (false alarms)", "k"] == 0


def test_mission_probability_and_criticality_formulas():
    assert mission_probability(1e-5, 0.5, 8760) == pytest.approx(1 - math.exp(-0.0438), rel=1e-12)
    assert mission_probability(0.0, 0.5, 8760) == 0.0
    assert criticality(0.25, 2e-5, 8760, alpha=0.5) == pytest.approx(0.25 * 0.5 * 2e-5 * 8760)
    assert [severity_class(s) for s in (10, 9, 8, 7, 6, 4, 3, 1)] == [
        "I catastrophic", "I catastrophic", "II critical", "II critical", "III marginal", "III marginal", "IV minor", "IV minor"]


def test_rating_tables_band_edges():
    occ = load_rating_table(TABLES / "occurrence_aiag_fmea4.csv", "occurrence")
    det = load_rating_table(TABLES / "detection_monitor_coverage.csv", "detection")
    # FMEA-4 rates <= 0.001 per thousand (1e-6) as 2; rating 1 is elimination by prevention, never a probability
    assert [occ.rate(p) for p in (0.0, 9.99e-7, 1e-6, 9.99e-6, 1e-5, 1e-4, 5e-4, 2e-3, 1e-2, 2e-2, 5e-2, 0.1, 1.0)] == \
        [2, 2, 2, 2, 3, 4, 5, 6, 7, 8, 9, 10, 10]
    assert 1 not in occ.ratings
    assert [det.rate(p) for p in (0.0, 0.019, 0.02, 0.2, 0.4, 0.6, 0.8, 0.9, 0.97, 0.99, 0.999, 1.0)] == \
        [10, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 1]
    assert occ.rate(math.nan) is None


def test_fragility_bins_hand_computed():
    sev = np.array([0.0, 0.1, 0.2, 0.3, 0.6, 0.7, 0.8, 1.0])
    eff = np.array([0, 0, 0, 1, 1, 1, 0, 1], dtype=bool)
    f = ev.fragility(sev, eff, per_bin=4)  # 8 // 4 = 2 bins: [0, 0.5), [0.5, 1]
    assert f.n.tolist() == [4, 4] and f.k.tolist() == [1, 3]
    assert f.severity.tolist() == [0.25, 0.75]
    assert (f.ci_low[0], f.ci_high[0]) == pytest.approx(wilson_interval(1, 4))
    fixed = ev.fragility(np.full(5, 1.0), np.array([1, 1, 0, 1, 1], dtype=bool))
    assert fixed.n.tolist() == [5] and fixed.p.tolist() == [0.8]


def test_spearman_against_closed_form(rng):
    n = 20000
    x = rng.uniform(size=n)
    noise = rng.uniform(size=n)
    corr = rank_correlations({"x": x, "noise": noise}, {"e": x > 0.5}).set_index("input")
    # corr(U, 1{U > 1/2}) = (3/8 - 1/4) / (sqrt(1/12) * 1/2) = sqrt(3)/2
    assert corr.loc["x", "rho"] == pytest.approx(math.sqrt(3) / 2, abs=2e-3)
    assert corr.loc["noise", "ci_low"] < 0 < corr.loc["noise", "ci_high"]
    assert math.isnan(rank_correlations({"x": x}, {"never": np.zeros(n, bool)}).rho[0])


# --- the AP table, cell by cell -------------------------------------------------------------------------------

# AIAG & VDA FMEA Handbook (2019) Action Priority table as two public transcriptions agree (see
# fmea/README_SECTION.md). Per severity band, per occurrence band (8-10, 6-7, 4-5, 2-3, 1), the AP for the
# detection bands 7-10, 5-6, 2-4, 1.
PUBLISHED_AP = {
    (9, 10): ("HHHH", "HHHH", "HHHM", "HMLL", "LLLL"),
    (7, 8): ("HHHH", "HHHM", "HMMM", "MMLL", "LLLL"),
    (4, 6): ("HHMM", "MMML", "MLLL", "LLLL", "LLLL"),
    (2, 3): ("MMLL", "LLLL", "LLLL", "LLLL", "LLLL"),
    (1, 1): ("LLLL", "LLLL", "LLLL", "LLLL", "LLLL"),
}
O_BANDS = [(8, 10), (6, 7), (4, 5), (2, 3), (1, 1)]
D_BANDS = [(7, 10), (5, 6), (2, 4), (1, 1)]


def published(s: int, o: int, d: int) -> str:
    sb = next(b for b in PUBLISHED_AP if b[0] <= s <= b[1])
    oi = next(i for i, b in enumerate(O_BANDS) if b[0] <= o <= b[1])
    di = next(i for i, b in enumerate(D_BANDS) if b[0] <= d <= b[1])
    return PUBLISHED_AP[sb][oi][di]


@pytest.mark.parametrize("s", range(1, 11))
def test_ap_table_every_cell(s):
    ap = load_ap_table(TABLES / "action_priority_aiag_vda_2019.csv")
    got = {(o, d): ap.priority(s, o, d) for o in range(1, 11) for d in range(1, 11)}
    want = {(o, d): published(s, o, d) for o in range(1, 11) for d in range(1, 11)}
    assert got == want
    assert all(ap.check_of(s, o, d).startswith("secondary-2") for o in range(1, 11) for d in range(1, 11))


def test_ap_table_disputed_cells_are_marked():
    ap = load_ap_table(TABLES / "action_priority_aiag_vda_2019.csv")
    disputed = {(r["s_low"], r["o_low"], r["d_low"]) for r in ap.rows if "disputed" in r["check"]}
    assert disputed == {(9, 4, 1), (9, 2, 5), (9, 2, 2), (9, 2, 1), (9, 1, 7), (9, 1, 5)}


# --- bad input ------------------------------------------------------------------------------------------------


def _bad_table(tmp_path, text: str, key: str = "occurrence_table", name: str = "occ.csv"):
    camp_dir = tmp_path / "camp"
    camp_dir.mkdir()
    (camp_dir / name).write_text(text)
    folder = write_results(tmp_path / "res", standard_rows(), extra=f"  {key}: {name}\n", campaign_file=camp_dir / "c.yaml")
    return folder, camp_dir / name


@pytest.mark.parametrize("rows, message", [
    ("1,0,0.1\n2,0.2,1\n", "p_low/p_high: gap, no rating for probabilities [0.1, 0.2)"),
    ("1,0,0.3\n2,0.2,1\n", "p_low/p_high: overlap"),
    ("1,0.01,0.3\n2,0.3,1\n", "p_low: gap, no rating for probabilities [0, 0.01)"),
    ("1,0,0.3\n2,0.3,0.9\n", "p_high: gap"),
    ("2,0,0.3\n1,0.3,1\n", "rating: an occurrence rating must rise"),
])
def test_bad_rating_table_one_line_exit_2(tmp_path, capsys, rows, message):
    folder, table = _bad_table(tmp_path, "# test table\nrating,p_low,p_high\n" + rows)
    assert fmea_main(["report", str(folder), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and str(table) in err and message in err, err


def test_bad_ap_table_gap_and_overlap(tmp_path):
    base = (TABLES / "action_priority_aiag_vda_2019.csv").read_text().splitlines()
    gap = tmp_path / "gap.csv"
    gap.write_text("\n".join(ln for ln in base if not ln.startswith("4,6,6,7,5,6,")) + "\n")
    with pytest.raises(InputError, match=r"gap.csv: gap, no AP for S=4, O=6, D=5 \(12 cells"):
        load_ap_table(gap)
    over = tmp_path / "over.csv"
    over.write_text("\n".join(base) + "\n1,1,1,1,1,10,L,\n")
    with pytest.raises(InputError, match=r"over.csv: rows \d+ and 101 overlap"):
        load_ap_table(over)


def test_missing_custom_table_names_the_key(tmp_path, capsys):
    folder = write_results(tmp_path / "res", standard_rows(), extra="  detection_table: nowhere.csv\n")
    assert fmea_main(["report", str(folder)]) == 2
    assert "fmea.detection_table: file nowhere.csv not found" in capsys.readouterr().err


def test_custom_table_is_used(tmp_path):
    text = "# all-or-nothing detection\nrating,p_low,p_high\n10,0,0.5\n1,0.5,1\n"
    folder, table = _bad_table(tmp_path, text, key="detection_table", name="det.csv")
    rep = build_report(folder, make_figures=False)
    assert rows_of(rep, "leakage")[0]["D"] == 1  # 0.75 >= 0.5
    assert any(role == "detection_table" and path == str(table) for role, path, _sha, _src in rep.tables)


def test_no_results(tmp_path, capsys):
    assert fmea_main(["report", str(tmp_path / "missing")]) == 2
    assert "not a folder" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    assert fmea_main(["report", str(tmp_path / "empty")]) == 2
    assert "_manifest.json missing" in capsys.readouterr().err
    folder = write_results(tmp_path / "nochunks", standard_rows())
    m = json.loads((folder / "_manifest.json").read_text())
    m["chunks"] = {}
    (folder / "_manifest.json").write_text(json.dumps(m))
    assert fmea_main(["report", str(folder)]) == 2
    assert "no finished chunks" in capsys.readouterr().err


def test_bad_format_argument(tmp_path, capsys):
    folder = write_results(tmp_path / "res", standard_rows())
    assert fmea_main(["report", str(folder), "--format", "html,pdf"]) == 2
    assert "--format: unknown format pdf" in capsys.readouterr().err


def test_incomplete_campaign_is_marked(tmp_path):
    folder = write_results(tmp_path / "res", standard_rows(), samples=100)
    out = tmp_path / "out"
    assert fmea_main(["report", str(folder), "--out", str(out)]) == 0
    page = (out / "report.html").read_text()
    assert "INCOMPLETE campaign: 26 of 100 variants" in page
    assert "**INCOMPLETE campaign: 26 of 100 variants.**" in (out / "report.md").read_text()
    ws = pd.read_csv(out / "worksheet.csv")
    assert ws.loc[ws.family == "leakage", "RPN"].tolist() == [216]
    assert {p.name for p in (out / "figures").iterdir()} >= {"criticality_matrix.png", "tornado.png", "fragility_leakage.png"}


# --- the rendered report in a real browser --------------------------------------------------------------------


def test_report_renders_in_headless_chromium(tmp_path):
    from examples.report_screenshot import find_chromium, screenshot
    if find_chromium() is None:
        pytest.skip("chromium not installed (apt-get install -y chromium)")
    folder = write_results(tmp_path / "res", standard_rows())
    out = tmp_path / "out"
    assert fmea_main(["report", str(folder), "--out", str(out), "--format", "html"]) == 0
    png = screenshot(out / "report.html", tmp_path / "shot.png", 1200, 1600)
    import matplotlib.image as mpimg
    img = mpimg.imread(png)
    assert img.shape[:2] == (1600, 1200)
    assert img[..., :3].std() > 0.05  # not a blank page: tables and figures drawn
