"""Test programmes (``tests:``): several tests per variant, the same draws, one results dataset.

Each expectation is computed apart from the code under test: the draws from ``SeedSequence([seed, i])``
and the distributions' formulas, the per-test metrics from single-profile campaigns run separately
with the same seed, the verdicts from the metrics and thresholds. No st_lp number is recorded here
(the model's physics changes; only programme against separate runs, computed in the same test).
"""
import json
import re
import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest
import yaml
from conftest import kill_mid_run

from fmea.cli import main as fmea_main
from sims.campaign.distributed import run_campaign_dask
from sims.campaign.run import run_campaign
from sims.campaign.sampling import sample_chunk
from sims.campaign.schema import load_campaign
from sims.cli import main
from sims.results import load

SEED = 17
FRICTION_LOW, FRICTION_HIGH = 100.0, 250.0
ONSET_LOW, ONSET_HIGH = 0.1, 0.9

# Three tests of different profiles, durations and monitors; faults with every kind of onset.
PROGRAMME = textwrap.dedent("""\
    name: prog
    model: st_lp
    tests:
      - name: ramps
        profile: {{name: consecutive_ramps, settings: {{ramp_s: 1.0, hold_s: 0.5}}}}
        duration: 3.0
        monitors:
          position_deviation: {{band: 3.5 % stroke, delay_s: 0.3}}
          pressure_band: {{band_pa: 15000, delay_s: 0.2}}
      - name: step
        profile: {{name: step, settings: {{settle_s: 0.5, after_s: 1.0}}}}
        monitors:
          position_deviation: {{band: 2 % stroke, delay_s: 0.1}}
      - name: trip
        profile: {{name: trip, settings: {{settle_s: 0.5, dump_s: 0.05, after_s: 0.6}}}}
    samples: {samples}
    seed: {SEED}
    sampling: random
    chunk_size: {chunk}
    tolerances:
      supply_pressure_pa: {{dist: normal, sd: 0.03, relative: true}}
      friction_coulomb_rod_n: {{dist: uniform, low: {FRICTION_LOW}, high: {FRICTION_HIGH}}}
    faults:
      contamination_friction: {{probability: 0.3, severity: {{dist: uniform, low: 0.0, high: 1.0}}}}
      decalibration: {{probability: 0.3, severity: 0.7, onset: {{time_s: {{dist: uniform, low: {ONSET_LOW}, high: {ONSET_HIGH}}}}}}}
      leakage: {{probability: 0.3, severity: 0.8, onset: {{drift: {{start_s: 0.2, end_s: 0.9}}}}}}
      spring_loss: {{probability: 0.4, severity: {{dist: uniform, low: 0.3, high: 1.0}}}}
    criteria:
      - {{name: tracking, test: ramps, metric: tracking_error_max_m, op: ">", threshold: 4 % stroke, effect: position error, severity: 6}}
      - {{name: offset, test: ramps, metric: steady_state_error_m, abs: true, op: ">", threshold: 0.02, effect: offset, severity: 4}}
      - {{name: step_tracking, test: step, metric: tracking_error_max_m, op: ">", threshold: 5 % stroke, effect: step error, severity: 5}}
      - {{name: slow_trip, test: trip, metric: trip_closure_time_s, op: ">", threshold: 0.2, effect: slow closure, severity: 10}}
    fmea:
      mission_time_h: 8760
    """)
TESTS = ("ramps", "step", "trip")
CONSTANTS = {"SEED": SEED, "FRICTION_LOW": FRICTION_LOW, "FRICTION_HIGH": FRICTION_HIGH, "ONSET_LOW": ONSET_LOW,
             "ONSET_HIGH": ONSET_HIGH}


def programme_text(samples: int, chunk: int) -> str:
    return PROGRAMME.format(samples=samples, chunk=chunk, **CONSTANTS)


def programme(tmp_path, samples=96, chunk=32, name="prog"):
    path = tmp_path / f"{name}.yaml"
    path.write_text(programme_text(samples, chunk))
    return path


def single(tmp_path, test, samples=96, chunk=32):
    """The single-profile campaign of one test of the programme: its profile, duration and monitors at the
    top level, its criteria without `test:`, everything else (seed, tolerances, faults) unchanged."""
    spec = yaml.safe_load(programme_text(samples, chunk))
    entry = next(t for t in spec.pop("tests") if t["name"] == test)
    spec.update({k: v for k, v in entry.items() if k != "name"})
    spec["criteria"] = [{k: v for k, v in c.items() if k != "test"} for c in spec["criteria"] if c["test"] == test]
    spec["name"] = f"single_{test}"
    path = tmp_path / f"single_{test}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def run(path, out):
    run_campaign(load_campaign(path, output=out), log=lambda m: None)
    return load(out)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The programme and its three tests as separate campaigns, all run whole in process."""
    base = tmp_path_factory.mktemp("programme")
    frames = {"programme": run(programme(base), base / "programme")}
    for test in TESTS:
        frames[test] = run(single(base, test), base / test)
    return base, frames


def test_draws_follow_seed_and_index_alone(tmp_path):
    """Variant i's draws are those of SeedSequence([seed, i]) through the distributions' formulas, and the
    same in the programme and in each single-profile campaign (the tests add no dimension)."""
    c = load_campaign(programme(tmp_path), output=tmp_path / "x")
    params, cols = sample_chunk(c, 0, 40)
    # dimensions: the tolerances in parameter-table order, then per fault family (sorted) presence,
    # severity and, for a drawn onset, the onset
    table = c.spec.table
    tolerances = [n for n in table.names if n in ("supply_pressure_pa", "friction_coulomb_rod_n")]
    dims = [("tolerance", n) for n in tolerances]
    for family in ("contamination_friction", "decalibration", "leakage", "spring_loss"):
        dims += [("presence", family), ("severity", family)] + ([("onset", family)] if family == "decalibration" else [])
    u = np.array([np.random.default_rng(np.random.SeedSequence([SEED, i])).random(len(dims)) for i in range(40)])
    u = np.clip(u, 1e-9, 1 - 1e-9)
    j = {d: k for k, d in enumerate(dims)}
    np.testing.assert_allclose(cols["param_friction_coulomb_rod_n"],
                               FRICTION_LOW + (FRICTION_HIGH - FRICTION_LOW) * u[:, j["tolerance", "friction_coulomb_rod_n"]],
                               rtol=1e-14)
    for family, p in (("contamination_friction", 0.3), ("decalibration", 0.3), ("leakage", 0.3), ("spring_loss", 0.4)):
        np.testing.assert_array_equal(cols[f"fault_{family}_present"], u[:, j["presence", family]] < p)
    present = cols["fault_spring_loss_present"].to_numpy()
    np.testing.assert_allclose(cols["fault_spring_loss_severity"][present], 0.3 + 0.7 * u[present, j["severity", "spring_loss"]],
                               rtol=1e-14)
    present = cols["fault_decalibration_present"].to_numpy()
    np.testing.assert_allclose(cols["fault_decalibration_onset_s"][present],
                               ONSET_LOW + (ONSET_HIGH - ONSET_LOW) * u[present, j["onset", "decalibration"]], rtol=1e-14)
    assert present.any() and cols["fault_spring_loss_present"].any()
    # the same draws in every single-profile campaign of the programme's tests
    for test in TESTS:
        p1, c1 = sample_chunk(load_campaign(single(tmp_path, test), output=tmp_path / test), 0, 40)
        np.testing.assert_array_equal(p1, params)
        pd.testing.assert_frame_equal(c1, cols, check_exact=True)


def test_programme_metrics_equal_the_tests_run_separately(runs):
    _base, f = runs
    prog = f["programme"]
    assert len(prog) == 96 and prog.variant.tolist() == list(range(96))
    draws = [c for c in f["ramps"].columns if c.startswith(("param_", "fault_"))]
    for test in TESTS:
        one = f[test]
        pd.testing.assert_frame_equal(prog[["variant"] + draws], one[["variant"] + draws], check_exact=True)
        for col in [c for c in one.columns if c.startswith(("metric_", "solver_"))]:
            kind, metric = col.split("_", 1)
            np.testing.assert_array_equal(prog[f"{kind}_{test}.{metric}"].to_numpy(), one[col].to_numpy(), err_msg=col)
        assert (prog[f"status_{test}"] == one["status"]).all()
    # verdicts: each criterion's own test judged as in its single run, `failed` the any over the tests
    ok = np.logical_and.reduce([f[t]["status"].to_numpy() == "ok" for t in TESTS])
    assert ok.sum() > 80  # the comparison below must rest on judged variants
    for crit, test in (("tracking", "ramps"), ("offset", "ramps"), ("step_tracking", "step"), ("slow_trip", "trip")):
        np.testing.assert_array_equal(prog[f"fail_{crit}"].to_numpy()[ok], f[test][f"fail_{crit}"].to_numpy()[ok])
        assert prog[f"fail_{crit}"][~ok].isna().all()
    any_failed = np.logical_or.reduce([f[t]["failed"].to_numpy(dtype=bool, na_value=False) for t in TESTS])
    np.testing.assert_array_equal(prog["failed"].to_numpy()[ok], any_failed[ok])
    assert set(prog["status"][ok]) == {"ok"}
    # the spring-loss variants are judged on the trip test: some fail it
    spring = prog["fault_spring_loss_present"].to_numpy() & ok
    assert prog["fail_slow_trip"][spring].any()


def test_programme_time_columns(runs):
    """Alarms and the tracking exceedance on the programme's time line: ramps from 0 s, step from its
    duration (3 s), trip from 3 s + the step's (1.5 s); a monitor only in the tests that declare it."""
    _base, f = runs
    prog = f["programme"]
    step_start = 3.0
    def t(frame, metric):
        v = frame[f"metric_{metric}"].to_numpy(dtype=float)
        return np.where(np.isnan(v), np.inf, v)
    expected_position = np.minimum(t(f["ramps"], "position_alarm_time_s"), step_start + t(f["step"], "position_alarm_time_s"))
    np.testing.assert_array_equal(prog["metric_position_alarm_time_s"].to_numpy(), expected_position)
    np.testing.assert_array_equal(prog["metric_pressure_alarm_time_s"].to_numpy(), t(f["ramps"], "pressure_alarm_time_s"))
    np.testing.assert_array_equal(prog["metric_tracking_exceed_time_s"].to_numpy(),
                                  f["ramps"]["metric_tracking_exceed_time_s"].to_numpy())
    assert np.isfinite(expected_position).any()


def test_programme_bitwise_same_whole_resumed_after_sigkill_and_on_dask(runs, tmp_path):
    base, f = runs
    path = programme(tmp_path, samples=640, chunk=32)
    whole = tmp_path / "whole"
    clean = run(path, whole)
    pd.testing.assert_frame_equal(clean.iloc[:96].reset_index(drop=True), f["programme"], check_exact=True)  # chunking
    killed = tmp_path / "killed"
    cmd = [sys.executable, "-m", "sims.cli", "run", str(path), "--out", str(killed)]
    n_before = kill_mid_run(cmd, killed, 2)
    assert 2 <= n_before < 20, "the run must be killed mid-way for this test to mean anything"
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    resumed = load(killed)
    assert resumed.attrs["complete"] and len(resumed) == 640 and resumed.variant.is_unique
    pd.testing.assert_frame_equal(resumed, clean, check_exact=True)
    dasked = tmp_path / "dask"
    run_campaign_dask(load_campaign(path, output=dasked), workers=2, log=lambda m: None)
    pd.testing.assert_frame_equal(load(dasked), clean, check_exact=True)
    manifests = [json.loads((d / "_manifest.json").read_text()) for d in (whole, killed, dasked)]
    assert manifests[0]["chunks"] == manifests[1]["chunks"] == manifests[2]["chunks"]  # sizes and SHA-256 of every file


def test_single_profile_campaign_keeps_its_columns(runs):
    """A `profile:` campaign writes the columns it always wrote: no test prefix, no per-test status."""
    _base, f = runs
    cols = list(f["trip"].columns)
    assert not [c for c in cols if "." in c or c.startswith("status_")]
    assert cols[-2:] == ["failed", "status"] and "metric_trip_closure_time_s" in cols and "solver_steps_accepted" in cols


def test_summary_and_fmea_report_read_a_programme(runs, tmp_path, capsys):
    base, f = runs
    folder = base / "programme"
    assert main(["summary", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "# tests: ramps (consecutive_ramps, 3 s), step (step, 1.5 s), trip (trip, 1.1 s)" in out
    prog = f["programme"]
    spring_alone = prog.fault_spring_loss_present & ~prog[[f"fault_{x}_present" for x in
                                                          ("contamination_friction", "decalibration", "leakage")]].any(axis=1)
    sel = prog[spring_alone & (prog.status == "ok")]
    k, n = int(sel.fail_slow_trip.sum()), len(sel)
    judged_all = prog[prog.fault_spring_loss_present & (prog.status == "ok")]
    line = next(ln for ln in out.splitlines() if re.match(r"spring_loss\s+slow_trip \(trip\)\s", ln))
    assert line.split()[3:5] == [str(len(judged_all)), str(int(judged_all.fail_slow_trip.sum()))]
    out_dir = tmp_path / "report"
    assert fmea_main(["report", str(folder), "--out", str(out_dir)]) == 0
    sheet = pd.read_csv(out_dir / "worksheet.csv")
    row = sheet[(sheet.family == "spring_loss") & (sheet.failure_effect == "slow closure")]
    assert len(row) == 1 and n > 0
    # P(slow trip | spring loss alone), from the trip test run on its own
    trip = f["trip"]
    alone = trip.fault_spring_loss_present & ~trip[[f"fault_{x}_present" for x in
                                                   ("contamination_friction", "decalibration", "leakage")]].any(axis=1)
    judged = trip[alone & (trip.status == "ok") & (prog.status == "ok")]
    assert float(row.p_effect.iloc[0]) == pytest.approx(judged.fail_slow_trip.sum() / len(judged), abs=5e-4)
    assert k == int(judged.fail_slow_trip.sum())


def test_shipped_programme_demo_is_valid_and_exercises_spring_loss_on_the_trip():
    c = load_campaign("campaigns/programme_demo.yaml")
    assert [t.name for t in c.tests] == ["ramps", "step", "trip"]
    assert [t.profile for t in c.tests] == ["consecutive_ramps", "step", "trip"]
    assert set(c.faults) == set(c.spec.fault_families)
    assert any(x.test == "trip" and x.metric == "trip_closure_time_s" for x in c.criteria)
    assert "spring_loss" in c.faults and c.faults["spring_loss"].probability > 0


# ---- schema errors: one line, naming the file and the key path, exit 2, nothing written

def edit(old, new):
    def f(text):
        assert old in text, old
        return text.replace(old, new, 1)
    return f


HOSTILE = [
    ("unknown key in a test", edit("    duration: 3.0\n", "    duraton: 3.0\n"),
     "tests[0].duraton: unknown key (did you mean 'duration'?)"),
    ("both profile and tests", edit("tests:\n", "profile: step\ntests:\n"),
     "tests: give either profile (one test) or tests (a test programme), not both"),
    ("duplicate test name", edit("  - name: trip\n", "  - name: step\n"), "tests[2].name: duplicate test name 'step'"),
    ("criterion naming no test", edit("test: trip, metric", "test: tirp, metric"),
     "criteria[3].test: no test named 'tirp' in tests (did you mean 'trip'?)"),
    ("criterion without its test", edit("test: step, metric", "metric"), "criteria[2]: missing required key 'test'"),
    ("metric the test's profile lacks", edit("test: trip, metric: trip_closure", "test: ramps, metric: trip_closure"),
     "criteria[3].metric: trip_closure_time_s is not defined for profile consecutive_ramps of test ramps"),
    ("duration for the whole programme", edit("tests:\n", "duration: 3.0\ntests:\n"),
     "duration: a test programme sets duration per test (tests[i].duration)"),
    ("tests not a list", lambda text: re.sub(r"tests:\n(?:  .*\n)+", "tests: consecutive_ramps\n", text),
     "tests: must be a list of tests"),
    ("a test name that is not a word", edit("  - name: ramps\n", "  - name: Ramps 1\n"), "tests[0].name: must be a lower-case word"),
    ("onset after the shortest test", edit("end_s: 0.9", "end_s: 1.2"),
     "faults.leakage.onset.drift.end_s: must be <= 1.1"),
    ("a test without a profile", edit("    profile: {name: step,", "    prfile: {name: step,"),
     "tests[1].prfile: unknown key (did you mean 'profile'?)"),
    ("monitor in a test out of its duration", edit("band: 2 % stroke, delay_s: 0.1", "band: 2 % stroke, delay_s: 2.0"),
     "tests[1].monitors.position_deviation.delay_s: must be <= 1.5"),
]


@pytest.mark.parametrize("case, mutate, says", HOSTILE, ids=[h[0] for h in HOSTILE])
def test_schema_errors_are_one_line_naming_file_and_key_path(tmp_path, capsys, case, mutate, says):
    path = tmp_path / "bad.yaml"
    path.write_text(mutate(programme_text(10, 10)))
    out = tmp_path / "out"
    for command in ("validate", "run"):
        assert main([command, str(path), "--out", str(out)]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "Traceback" not in err, err
        assert err.startswith(f"error: {path}: ") and says in err, err
    assert not out.exists()


def test_test_key_in_a_single_profile_campaign_is_refused(tmp_path, capsys):
    path = single(tmp_path, "trip")
    path.write_text(path.read_text().replace("name: slow_trip", "name: slow_trip\n  test: trip"))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{path}: criteria[0].test: unknown key" in err, err


def test_an_alarm_in_a_later_test_does_not_detect_a_criterion_of_an_earlier_one():
    """The FMEA's detection (an alarm counts if raised before or when the criterion is violated) on a
    programme: a whole-test criterion is violated at the end of its own test on the programme clock. For
    programme_demo by hand: ramps 20 s (consecutive_ramps), step 1 + 3 = 4 s, trip 1 + 1.5 s (the trip
    segment takes no time: the dump opens over the first 50 ms of the hold after it), so the ramps
    criteria end at 20 s, slow_step at 24 s, slow_trip at 26.5 s; an alarm at 21 s (in the step
    test) does not detect `offset` (ramps) and does detect `slow_step`."""
    from fmea import evidence as ev
    from fmea.worksheet import context_from_campaign
    c = load_campaign("campaigns/programme_demo.yaml")
    ctx = context_from_campaign(c, None, None, None)
    assert ctx.criterion_end_s == pytest.approx({"tracking": 20.0, "offset": 20.0, "slow_step": 24.0, "slow_trip": 26.5})
    alarm = np.array([21.0])
    frame = pd.DataFrame({"metric_tracking_exceed_time_s": [np.nan]})
    offset_at = ev.violation_time(frame, "offset", False, ctx.criterion_end_s["offset"])
    step_at = ev.violation_time(frame, "slow_step", False, ctx.criterion_end_s["slow_step"])
    assert not ev.detected(alarm, offset_at)[0]
    assert ev.detected(alarm, step_at)[0]


# A plant campaign whose programme benches the actuator alone (a test's `model:`, a model the plant embeds).
PLANT_PROGRAMME = textwrap.dedent("""\
    name: plant_prog
    model: st_turbine
    tests:
      - name: trip
        model: st_lp
        profile: {name: trip, settings: {settle_s: 0.5, dump_s: 0.05, after_s: 0.6}}
      - name: rejection
        profile: {name: load_rejection, settings: {settle_s: 0.5, after_s: 1.5}}
    samples: 24
    seed: 3
    chunk_size: 24
    tolerances:
      supply_pressure_pa: {dist: normal, sd: 0.05, relative: true}
      closing_spring_preload_n: {dist: normal, sd: 0.1, relative: true}
      inertia_constant_s: {dist: uniform, low: -0.2, high: 0.2, relative: true}
    faults:
      spring_loss: {probability: 0.5, severity: {dist: uniform, low: 0.0, high: 1.0}}
      esv_failure: {probability: 0.5, severity: 1.0}
    criteria:
      - {name: slow_trip, test: trip, metric: trip_flow_closure_time_s, op: ">", threshold: 0.3, effect: slow closure, severity: 9}
      - {name: overspeed, test: rejection, metric: overspeed_trip, op: ">", threshold: 0.5, effect: trip demanded, severity: 9}
    fmea:
      mission_time_h: 8760
    """)


def test_a_test_runs_the_embedded_actuator_on_the_variants_own_draws(tmp_path):
    """The st_lp test of a st_turbine programme equals st_lp simulated on its own, the parameters handed over
    by name (the tolerances and faults st_lp has), not by the campaign's row mapping."""
    from sims.models import get_model
    from sims.simulate import simulate
    path = tmp_path / "plant.yaml"
    path.write_text(PLANT_PROGRAMME)
    c = load_campaign(path, output=tmp_path / "out")
    assert [t.model for t in c.tests] == ["st_lp", "st_turbine"]
    params, cols = sample_chunk(c, 0, c.samples)
    frame = run(path, tmp_path / "out")
    plant = get_model("st_turbine").table.names
    actuator = get_model("st_lp").table.names
    overrides = {name: params[plant.index(name)] for name in actuator}
    alone = simulate("st_lp", profile="trip", n_variants=c.samples, overrides=overrides, record=(),
                     profile_settings={"settle_s": 0.5, "dump_s": 0.05, "after_s": 0.6})
    for metric in ("trip_flow_closure_time_s", "trip_closure_time_s", "final_position_m"):
        np.testing.assert_array_equal(frame[f"metric_trip.{metric}"].to_numpy(), alone.metrics[metric].to_numpy())
    # the draws the actuator does not have (the rotor's inertia, the ESV's fault) reach the plant test only
    assert frame["fault_esv_failure_present"].any() and not frame["fault_esv_failure_present"].all()
    esv = frame["fault_esv_failure_present"].to_numpy(dtype=bool)
    spring = frame["fault_spring_loss_present"].to_numpy(dtype=bool)
    healthy_spring = ~spring
    # with the trip path sound, the ESV's failure changes nothing in the actuator's own trip test
    closure = frame["metric_trip.trip_flow_closure_time_s"].to_numpy()
    assert closure[healthy_spring & esv].max() < 0.3 and closure[healthy_spring & ~esv].max() < 0.3


def test_coverage_matrix_says_a_fault_is_not_modelled_in_a_test_of_the_actuator_alone(tmp_path):
    from fmea.report import build_report
    path = tmp_path / "plant.yaml"
    path.write_text(PLANT_PROGRAMME)
    run(path, tmp_path / "out")
    report = build_report(tmp_path / "out", make_figures=False)
    table = report.coverage.set_index("family")
    assert table.loc["esv_failure", "trip: P(effect)"] == "not modelled (st_lp)"
    assert table.loc["spring_loss", "trip: P(effect)"] != "not modelled (st_lp)"
    assert table.loc["esv_failure", "rejection: P(effect)"] != "not modelled (st_lp)"
    # the structure: the spring is the actuator's (st_lp in the plant), the ESV the plant's
    subsystem = {r["family"]: r["subsystem"] for r in report.rows}
    assert subsystem["spring_loss"] == "actuator (model st_lp in st_turbine)"
    assert subsystem["esv_failure"] == "plant (model st_turbine)"


@pytest.mark.parametrize("model, says", [
    ("camless", "tests[0].model: a test runs the campaign's model st_turbine or one it embeds (it embeds st_lp), not 'camless'"),
    ("st_lpp", "tests[0].model: a test runs the campaign's model st_turbine or one it embeds (it embeds st_lp), not 'st_lpp'"),
    ("3", "tests[0].model: must be a model name, got"),
])
def test_a_test_model_the_campaign_does_not_embed_is_refused(tmp_path, capsys, model, says):
    path = tmp_path / "bad.yaml"
    path.write_text(PLANT_PROGRAMME.replace("    model: st_lp\n", f"    model: {model}\n"))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith(f"error: {path}: ") and says in err, err


def test_a_criterion_names_a_metric_of_its_tests_model(tmp_path, capsys):
    # overspeed_trip is the plant's metric: the actuator alone has none
    path = tmp_path / "bad.yaml"
    path.write_text(PLANT_PROGRAMME.replace("test: rejection, metric: overspeed_trip", "test: trip, metric: overspeed_trip"))
    assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert "criteria[1].metric: unknown metric 'overspeed_trip' of model st_lp" in err, err


def test_plant_programme_on_dask_equals_the_run_in_process(tmp_path):
    # the workers load both kernels (the plant's and the embedded actuator's) before the chunks
    path = tmp_path / "plant.yaml"
    path.write_text(PLANT_PROGRAMME.replace("chunk_size: 24", "chunk_size: 12"))
    local = run(path, tmp_path / "local")
    run_campaign_dask(load_campaign(path, output=tmp_path / "dask"), workers=2, log=lambda m: None)
    pd.testing.assert_frame_equal(load(tmp_path / "dask"), local)
