"""eha: the model on the three measured runs of ivliev123/Electro-Hydraulic-Actuator (../shared/data/eha).

Two kinds of check:
* recorded: the fitted parameter sets in calibrated.json (``python -m sims.validation.eha_calibration``) are
  re-simulated on the runs they were not fitted on, and must stay within the held-out figures measured
  at commit time (hard-coded below) plus MARGIN, so that a model regression fails;
* live: ``sims diagnose --model eha`` runs the whole workflow on real data and must name the cause,
  gain on held-out data and beat the black box where the README says it does.
"""
import functools
import json
import subprocess
import sys

import numpy as np
import pytest

from sims.diagnose import forward_selection as FS
from sims.diagnose.core import diagnose
from sims.models import get_model
from sims.models.eha import diagnosis as D
from sims.models.eha.data import read_run, run_conditions
from sims.validation import eha_calibration as C
from sims.simulate import metric_settings, run_kernel

from worker_pool import map_in_workers

MARGIN = 1.05  # test bound = measured figure x 1.05

# Measured at commit (calibrated.json; docs/models/eha.md): held-out position RMSE [m] per fit run and held-out run.
# Re-recorded 2026-12-24, when the calibration moved from a fixed 0.2 ms step to error control (rtol 5e-6) and the
# rod seals to the elasto-plastic friction, then the same day to five starts (eha_calibration --starts 5: the baseline
# from the defaults and a Halton design, each effect from every scan value; docs/models/eha.md).
BASELINE_HELDOUT_M = {
    "eha_3_3": {"eha_1_4": 0.217e-3, "eha_5_2": 0.670e-3},
    "eha_5_2": {"eha_1_4": 0.399e-3, "eha_3_3": 0.358e-3},
    "eha_1_4+eha_5_2": {"eha_3_3": 0.288e-3},
}
# ... and of the extended model: (position [m], p1 [Pa], p2 [Pa]) RMSE.
EXTENDED_HELDOUT = {
    "eha_5_2": {"eha_1_4": (0.278e-3, 3.49e5, 4.20e5), "eha_3_3": (0.256e-3, 5.05e5, 4.63e5)},
    "eha_1_4+eha_5_2": {"eha_3_3": (0.261e-3, 10.79e5, 4.47e5)},
}


@pytest.fixture(scope="module")
def data_dir(shared_data):
    return shared_data / "eha"


@pytest.fixture(scope="module")
def problem(data_dir):
    return C.load_problem(data_dir)


@pytest.fixture(scope="module")
def cal():
    return C.load_calibrated()


def test_registered_and_faults_act(problem):
    spec = get_model("eha")
    assert "p1_pa" in spec.output_names and "lvdt_position_m" in spec.output_names
    run = problem.runs["eha_3_3"]
    prof = run.profile()
    prof.duration_s = 8.0
    over = {**problem.controller, **run_conditions(run, 2e4)}
    P = spec.table.build(3, {**over, "fault_contamination_friction_severity": np.array([0.0, 1.0, 0.0]),
                             "fault_leakage_severity": np.array([0.0, 0.0, 1.0])})
    m, status, _c, tr, _st = run_kernel("eha", P, prof, 2e-4, metric_settings(prof, model="eha"), (0, 1, 2), 2e-3, 4)
    assert (status == 0).all()
    # contamination friction (500 N at severity 1) raises the cap pressure on the extension ramp by F / A1
    t = np.arange(tr.shape[2]) * 2e-3
    ramp = np.interp(t, run.time_s, run.ramps(+1).astype(float)) > 0.5
    p1 = tr[:, spec.output_names.index("p1_pa")]
    expected = spec.table.by_name["contamination_friction_force_n"].default / spec.table.by_name["piston_area_a_m2"].default
    assert np.mean(p1[1, ramp] - p1[0, ramp]) == pytest.approx(expected, rel=0.15)
    # piston leakage (2e-11 m^3/(s Pa)) costs the pump flow, so the rod lags the reference more
    rms = m[spec.metric_names.index("tracking_error_rms_m")]
    assert rms[2] > rms[0] * 1.05


def test_position_span_error_acts_inside_the_loop():
    """A span error e of the position count (``sensor_span_error_fraction``, candidate ``decalibration@position_span``) is
    read by the controller, so at a hold the loop brings the *reading* to the reference and the rod itself stops
    at reading / (1 + e). Hand calculation for synth.py's 37.5 mm hold and e = +3 %: the rod stands
    37.5 e / (1 + e) = 1.092 mm short of where it stands without the error, while the reading is the same (both
    within the loop's load-dependent steady error, the same in both runs). Needs no shared data."""
    from sims.core.solver import Solver
    from sims.models.eha import synth
    from sims.models.eha.data import reference_profile
    spec = get_model("eha")
    t, ref = synth.reference()
    keep = t <= 10.5
    prof = reference_profile("span", t[keep], ref[keep])
    e = 0.03
    base = {**synth.TRUTH_BASELINE, "load_extend_force_n": 6000.0, "load_retract_force_n": 2000.0}
    P = spec.table.build(2, {**base, "sensor_span_error_fraction": np.array([0.0, e])})
    _m, status, _c, tr, _st = run_kernel("eha", P, prof, Solver(rtol=1e-7, atol=1e-7), metric_settings(prof, model="eha"),
                                         (0, 1), 1e-3, 4)
    assert (status == 0).all()
    at_hold = int(round(10.4 / 1e-3))                                   # end of the 4 s hold at 37.5 mm
    true_y = tr[:, spec.output_names.index("position_m"), at_hold]
    reading = tr[:, spec.output_names.index("lvdt_position_m"), at_hold]
    assert true_y[0] - true_y[1] == pytest.approx(0.0375 * e / (1 + e), abs=0.02e-3)
    assert reading[1] == pytest.approx(reading[0], abs=0.02e-3)
    assert reading[1] == pytest.approx((1 + e) * true_y[1], rel=1e-12)  # the reading's own law


def test_reader_offsets_and_controller(problem):
    for name, run in problem.runs.items():
        assert 4.0e5 < run.accumulator_pa < 6.0e5, name           # about 4.9 bar at the unloaded start
        assert -1.5e5 < run.p2_offset_pa < 0.5e5, name
    assert problem.runs["eha_5_2"].p2_offset_pa < -0.5e5          # the rod-side sensor reads about 0.9 bar low
    c = problem.controller
    assert 3.0e5 < c["controller_gain_cmd_m"] < 4.5e5             # about 370 counts per mm
    assert 0.6 < c["controller_retract_gain_ratio"] < 0.9
    assert 1100 < c["controller_saturation_cmd"] < 1400
    loads = [run_conditions(problem.runs[n], 0.0)["load_extend_force_n"] for n in C.RUN_NAMES]
    assert loads[0] < loads[1] < loads[2]                          # load levels 1 < 3 < 5


def test_black_box_bar(problem):
    """The bar of issue 9: about 0.25 mm on eha_1_4 / eha_3_3 and 0.6 mm on eha_5_2."""
    got = {}
    for name, run in problem.runs.items():
        bb = FS.fit_black_box(run, D.WARMUP_S)
        m = run.time_s >= D.WARMUP_S
        got[name] = FS.rmse(FS.black_box_response(run, **bb)[m], run.position_m[m])
    assert got["eha_1_4"] < 0.18e-3 and got["eha_3_3"] < 0.27e-3 and got["eha_5_2"] < 0.51e-3


def test_moves_and_time_split(problem):
    """The shared runs: a large move and a smaller one; the split falls in the rest between them."""
    run = problem.runs["eha_3_3"]
    m = D.moves(run)
    assert len(m) == 2 and m[0][1] < m[1][0]
    split = D.time_split(run, "eha_3_3.csv")
    assert m[0][1] < split < m[1][0]


def _heldout(problem, diagnosis, values, runs):
    """Held-out scores of a recorded parameter set, with the controller identified on that diagnosis' fit runs."""
    pr = FS.Problem(get_model("eha"), list(problem.runs.values()), diagnosis["controller"])
    return {p.key: s for p, s in zip(C.whole_runs(runs), pr.scores(C.whole_runs(runs), [values])[0].values())}


@pytest.mark.parametrize("fit_run", sorted(BASELINE_HELDOUT_M))
def test_calibrated_baseline_predicts_heldout_runs(problem, cal, fit_run):
    d = cal["diagnoses"][fit_run]
    got = _heldout(problem, d, d["baseline"]["values"], list(BASELINE_HELDOUT_M[fit_run]))
    for name, bound in BASELINE_HELDOUT_M[fit_run].items():
        assert got[name]["position_rmse_m"] <= bound * MARGIN, name


@pytest.mark.parametrize("fit_run", sorted(EXTENDED_HELDOUT))
def test_extended_beats_baseline_and_black_box(problem, cal, fit_run):
    """Fitted on the heavy run (alone or with the light one): the extended model beats its baseline by
    >= 9 % and the black box fitted on the same data, on every held-out run; and it predicts both pressures."""
    d = cal["diagnoses"][fit_run]
    runs = list(EXTENDED_HELDOUT[fit_run])
    ext = _heldout(problem, d, d["extended"]["values"], runs)
    base = _heldout(problem, d, d["baseline"]["values"], runs)
    # the black box refitted here on the same run(s), not read back from calibrated.json
    bb_fit = FS.fit_black_box_parts(problem.runs, C.whole_runs(fit_run.split("+")))
    bb = {n: FS.black_box_rmse(problem.runs, C.whole_runs([n])[0], bb_fit) for n in runs}
    for name, (pos, p1, p2) in EXTENDED_HELDOUT[fit_run].items():
        assert ext[name]["position_rmse_m"] <= pos * MARGIN, name
        assert ext[name]["position_rmse_m"] < bb[name], name
        assert ext[name]["p1_rmse_pa"] <= p1 * MARGIN and ext[name]["p2_rmse_pa"] <= p2 * MARGIN, name
    gain = 1.0 - np.mean([ext[n]["position_rmse_m"] for n in runs]) / np.mean([base[n]["position_rmse_m"] for n in runs])
    assert gain >= 0.09


@pytest.fixture(scope="module")
def live_diagnoses(data_dir):
    """The two live diagnoses below, side by side in worker processes (tests/worker_pool.py: the same function
    on the same files, so the same reports), from the eha setup's default five starts (435 and 587 s, 2026-12-24,
    with another job beside them)."""
    runs = {"medium": ("eha_3_3", ("eha_1_4", "eha_5_2")), "heavy": ("eha_5_2", ("eha_3_3",))}
    jobs = [([str(data_dir / f"{fit}.csv")], "eha", [str(data_dir / f"{h}.csv") for h in held]) for fit, held in runs.values()]
    return dict(zip(runs, map_in_workers(functools.partial(diagnose, max_effects=1), jobs)))


def test_live_diagnosis_medium_run_names_load_leakage(live_diagnoses):
    """Live, the whole workflow on the lighter side: calibrated on eha_3_3, held out eha_1_4 and eha_5_2: verdict
    load_circuit_leakage (the pressure decay at hold), held-out cost J gain >= 15 % (19.6 % measured from the default
    five starts, 19.1 % from one). With the heavy-run diagnosis below this is the README's 'the cause differs by load'."""
    r = live_diagnoses["medium"]
    assert r["cause"] == "load_circuit_leakage"
    assert r["gain_pct"] >= 15.0
    assert r["extended"]["heldout"]["pressure_rmse_pa"] < r["baseline"]["heldout"]["pressure_rmse_pa"]


def test_live_diagnosis_heavy_run_names_load_gas(live_diagnoses):
    """Live, the whole workflow: calibrated on eha_5_2, held out eha_3_3: verdict load_circuit_air, the extended
    model's held-out position RMSE under the black box's and its baseline's (measured 2026-12-24 from the default five
    starts: 0.300 vs 0.567 / 0.358 mm, held-out J gain 61.5 %; from one start 0.296 vs 0.567 / 0.333 mm)."""
    r = live_diagnoses["heavy"]
    assert r["cause"] == "load_circuit_air"
    ext = r["extended"]["heldout"]["position_rmse_m"]
    assert ext <= 0.300e-3 * MARGIN
    assert ext < r["black_box"]["heldout_position_rmse_m"] and r["beats_black_box"]
    assert r["position_gain_pct"] >= 9.0
    assert r["extended"]["heldout"]["pressure_rmse_pa"] < 6e5


def test_cli_single_file_time_split(data_dir, tmp_path):
    """``sims diagnose --model eha --data eha_3_3.csv``: fitted on the first move, held out the second; the
    physical model beats the black box there (measured 0.220 vs 0.231 mm) and the files are written. From one start
    (``--starts 1``, 52 s): with the default five (301 s, 2026-12-24) the verdict and the held-out RMSE were the
    same (0.22009 mm both)."""
    out = tmp_path / "diag"
    p = subprocess.run([sys.executable, "-m", "sims.cli", "diagnose", "--model", "eha", "--data", str(data_dir / "eha_3_3.csv"),
                        "--json", "--out", str(out), "--starts", "1"], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert r["starts"] == 1
    assert "split in time" in r["split"]
    # one schema for every model: the same key structure as the recorded st_lp diagnosis
    from pathlib import Path
    from sims.diagnose.report import schema_structure
    st_lp = json.loads((Path(__file__).parent / "data" / "behaviour" / "diagnosis_st_lp_leakage.json").read_text())
    assert schema_structure(r) == schema_structure(st_lp)
    assert r["extended"]["heldout"]["position_rmse_m"] <= 0.220e-3 * MARGIN
    assert r["beats_black_box"]
    assert {f.name for f in out.iterdir()} >= {"diagnosis.json", "diagnosis.png", "report.html"}


def test_cli_bad_input_one_line(tmp_path, data_dir):
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,reference_m,position_m,p1_pa\n0,0,0,1\n" + "".join(f"{i * 1e-3},0,0,1\n" for i in range(1, 2000)))
    p = subprocess.run([sys.executable, "-m", "sims.cli", "diagnose", "--model", "eha", "--data", str(bad)], capture_output=True, text=True)
    assert p.returncode == 2 and "bad.csv" in p.stderr and "p2_pa" in p.stderr
    assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1
    p = subprocess.run([sys.executable, "-m", "sims.cli", "diagnose", "--data", str(data_dir / "eha_3_3.csv"), "--holdout", str(bad)],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "--holdout" in p.stderr and "Traceback" not in p.stderr


def test_reader_rejects_bad_file(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,reference_m,position_m,p1_pa\n0,0,0,1\n0.001,0,0,1\n")
    with pytest.raises(Exception, match="bad.csv"):
        read_run(bad)


# The slowest first, so that two workers finish together (measured on znver1: 312, 154, 121, 92, 13 s alone).
SYNTHETIC_EFFECTS = ("position_friction", "load_circuit_leakage", "spool_deadband", "load_circuit_air", "none")


@pytest.fixture(scope="module")
def synthetic_diagnoses(tmp_path_factory):
    """Synthetic runs from the model itself (synth.py: baseline away from the defaults, the bench's sensor offset,
    noise and quantisation), calibrated at one load level (6 kN / 2 kN) and held out at another (9.5 kN / 5 kN),
    one pair per hidden effect, diagnosed side by side in worker processes. Needs no shared data. From one start
    (``starts=1``): five, the default, cost about 5.8x and these runs come from the model itself; the default is
    tested on the real runs (``live_diagnoses``)."""
    from sims.models.eha import synth
    tmp = tmp_path_factory.mktemp("eha_synthetic")
    jobs = []
    for effect in SYNTHETIC_EFFECTS:
        fit_file, held_file = tmp / f"{effect}_fit.csv", tmp / f"{effect}_held.csv"
        synth.make_run(fit_file, effect, 6000.0, 2000.0, seed=1)
        synth.make_run(held_file, effect, 9500.0, 5000.0, seed=2)
        jobs.append(([str(fit_file)], "eha", [str(held_file)]))
    return dict(zip(SYNTHETIC_EFFECTS, map_in_workers(functools.partial(diagnose, max_effects=1, starts=1), jobs)))


@pytest.mark.parametrize("effect", ["none", "load_circuit_leakage", "load_circuit_air", "spool_deadband"])
def test_synthetic_hidden_effect_is_found(effect, synthetic_diagnoses):
    """The diagnosis names the hidden effect (or "none" when there is none), and a named effect survives its check
    against discovery on the baseline (the guard: a named effect that explains the data is preferred to a
    discovered term that explains it no better)."""
    r = synthetic_diagnoses[effect]
    assert r["candidate"] == effect and r["cause"] == effect.split("@")[0]
    if effect != "none":
        assert r["gain_pct"] >= 50.0      # measured 92 / 70 / 99 %
        assert r["named_check"]["effects"] == [effect] and not r["named_check"]["overruled"]


def test_override_is_the_extended_model_at_the_fitted_run(synthetic_diagnoses, tmp_path):
    """``--out`` writes override.yaml for eha too, and a campaign includes it: the extended model's fitted values
    as they are, the controller gains estimated from motor_cmd, and the fitted run's conditions, checked against
    the truth synth.py wrote (the run fitted at 6 kN against extension and 2 kN against retraction; the held-out
    one at 9.5 and 5 kN), and not the pressure sensors' zeros (a recording property)."""
    from sims.campaign.schema import parse_campaign
    from sims.diagnose import forward_selection, report
    from sims.models.eha import synth
    r = synthetic_diagnoses["load_circuit_leakage"]
    over = r["override"]
    for name, value in r["extended"]["params"].items():
        assert over[name] == value
    assert r["extended"]["params"]["load_leakage_flow_gain"] > 0.0
    assert over["load_extend_force_n"] == pytest.approx(6000.0, rel=0.05)   # the fitted run's truth, not the held-out's 9.5 kN
    assert over["load_retract_force_n"] == pytest.approx(2000.0, rel=0.10)
    assert over["controller_gain_cmd_m"] == pytest.approx(synth.TRUTH_BASELINE["controller_gain_cmd_m"], rel=0.05)
    assert not any(k.startswith("sensor_") for k in over)
    report.write({k: v for k, v in r.items() if k != "_traces"}, tmp_path / "diag", forward_selection)
    text = (tmp_path / "diag" / "override.yaml").read_text()
    assert "load_circuit_leakage" in text.splitlines()[1]                    # the note says which model it is
    campaign = tmp_path / "c.yaml"
    campaign.write_text("name: c\nmodel: eha\ninclude: diag/override.yaml\nprofile: {name: consecutive_ramps}\nsamples: 2\n"
                        "criteria:\n  - {name: t, metric: tracking_error_max_m, op: '>', threshold: 8 % stroke, effect: lag, severity: 6}\n")
    c = parse_campaign(campaign.read_text(), campaign)
    assert c.parameters["load_leakage_flow_gain"] == pytest.approx(over["load_leakage_flow_gain"], rel=1e-12)
    assert c.parameters["load_extend_force_n"] == pytest.approx(over["load_extend_force_n"], rel=1e-12)


def test_load_estimate_takes_the_discovered_friction_out(tmp_path):
    """The reader's load level (data.run_conditions) on a synthetic run with friction growing along the stroke
    (synth.py's ``position_friction``, -6000 N sgn(v) y/stroke, generated at 6 kN extension / 2 kN retraction
    load): read alone, the friction's mean over the ramps is counted in the load (measured 7298 / 3181 N); given
    the term, the estimate is the generator's load again (6107 / 2004 N; the same run without the friction reads
    6110 / 1992 N: the estimate's own bias). Without terms it is the reader's estimate bit for bit (named effects and real
    runs unchanged)."""
    from sims.models.eha import synth
    f = tmp_path / "run.csv"
    synth.make_run(f, "position_friction", 6000.0, 2000.0, seed=1)
    run = read_run(f)
    viscous = synth.TRUTH_BASELINE["viscous_friction_n_s_m"]
    hidden = synth.EFFECTS["position_friction"]
    truth = {"load_extend_force_n": 6000.0, "load_retract_force_n": 2000.0}
    plain = run_conditions(run, viscous)
    joint = run_conditions(run, viscous, rod_force_terms=hidden)
    assert run_conditions(run, viscous, rod_force_terms={}) == plain
    for name, load in truth.items():
        assert joint[name] == pytest.approx(load, rel=0.025), name
        assert plain[name] > load * 1.15, name      # the friction lumped into the load


def test_discovery_finds_friction_rising_along_the_stroke(synthetic_diagnoses):
    """Outside the vocabulary: friction growing along the stroke (0 at the retracted end, 3 kN at mid-stroke;
    synth.py's ``position_friction``, -6000 N sgn(v) y/stroke inside the elasto-plastic law), calibrated at 6 kN
    and held out at 9.5 kN. The friction holds the rod at each start until the pressure has built, which a
    transport delay imitates: ``transport_delay`` cuts the held-out J by 47 % and is adopted by the 10 % margin,
    but the check against discovery on the baseline (forward_selection.run) finds the term that explains the
    data better by the margin, so the verdict is ``unexplained`` with the term in the rod force balance, on
    sgn(v) y/stroke, against the motion.

    Each run's load level is estimated from its own ramp pressures jointly with the term (data.run_conditions
    takes the term's force out of the ramp force), so the fit recovers the whole hidden coefficient: measured
    2026-12-24 (-5979 +- 33) N, the held-out J 13.37 -> 2.51 (81.2 %, 93 % of the cost above the noise of 1.67;
    position RMSE 66 %, p1 70 %, p2 27 % lower), 64.5 % below the transport delay's J of 7.08, no second term
    kept. With the regularised sgn(v) friction it replaced the verdict was ``unexplained`` too, but with 57.6 %
    of the J, and at a quarter of its smoothing velocity ``transport_delay`` (docs/models/eha.md). The generator
    writes the hidden effect through the same extension row, so this checks the choice of equation, feature,
    sign and size among the library's terms, not a shape outside the library."""
    from sims.models.eha import synth
    r = synthetic_diagnoses["position_friction"]
    assert r["cause"] == "unexplained"
    found = r["discovery"]["terms"]
    assert [site["site"] for site in found] == ["rod force balance"]
    assert len(found[0]["terms"]) == 1
    first = found[0]["terms"][0]
    assert first["parameter"] == "ext_rod_force_sign_position_n"
    hidden = synth.EFFECTS["position_friction"]["ext_rod_force_sign_position_n"]
    assert first["coefficient"] == pytest.approx(hidden, rel=0.05)      # measured -5971 N
    held = r["discovery"]["heldout"]
    assert held["gain_pct"] >= 50.0                                    # measured 57.6 %
    assert held["excess_removed"] >= 0.5                               # of the cost above the noise; measured 0.77
    assert held["gain_pct_by_channel"]["position_rmse_m"] >= 10.0      # measured 19.0 %
    assert r["discovery"]["extension"]["parameters"] == {"ext_rod_force_sign_position_n": first["coefficient"]}
    check = r["named_check"]                                            # the named effect the term overrules
    assert check["effects"] == ["transport_delay"] and check["overruled"]
    assert r["discovery"]["against_named"]["gain_pct"] >= 10.0          # the adoption margin; measured 64.5 %


@pytest.mark.parametrize("argv,key", [(["--fit-runs", "eha_9_9"], "--fit-runs"), (["--max-effects", "-1"], "--max-effects"),
                                      (["--starts", "0"], "--starts"), (["--data-dir", "/nonexistent"], "/nonexistent/eha_1_4.csv")])
def test_calibration_tool_bad_input_is_one_line(tmp_path, capsys, argv, key):
    """Bad arguments of the calibration tool: one line naming the argument or file, exit 2, no output written."""
    out = tmp_path / "out.json"
    assert C.main(argv + ["--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0]
    assert not out.exists()


@pytest.mark.parametrize("case", ["position_friction", "stiction"])
def test_rod_friction_has_no_numerical_knob(case):
    """The rod seals' friction is the elasto-plastic law (no smoothing velocity): on the bench's ramps with the
    discovery test's hidden friction (-6000 N sgn(v) y/stroke, inside the law) and with stiction (Fc 800 N,
    Fs 1200 N), the law's one regularisation (the loading velocity eps) divided by 10, the diagnosis's fixed
    step 2e-4 s against 5e-5 s, and the default tolerance against 100x tighter each move the position by
    < 0.01 % of stroke (7.5 um) and the pressures by < 0.05 bar at every 1 ms sample (measured 2026-12-24: at most
    0.39 um and 0.01 bar; at 2e-4 s the kernel is within 0.02 um of the Radau reference with stiction, by
    ``sims simulate eha --solver reference``). The regularised sgn(v) it replaced moved the discovered coefficient by
    4 % per halving of its smoothing velocity (docs/models/eha.md)."""
    import sims
    table = get_model("eha").table.by_name
    stroke = table["cylinder_stroke_m"].default
    eps = table["friction_loading_velocity_m_s"].default
    overrides = ({"ext_rod_force_sign_position_n": -6000.0} if case == "position_friction"
                 else {"friction_coulomb_n": 800.0, "friction_breakaway_n": 1200.0})

    def run(dt_s=None, rtol=None, **extra):
        r = sims.simulate("eha", "consecutive_ramps", overrides={**overrides, **extra}, dt_s=dt_s, rtol=rtol, atol=rtol,
                          sample_rate_hz=1000.0)
        assert r.metrics.status.iloc[0] == "ok"
        tr = r.traces[0]
        return tr.time_s.to_numpy(), tr.position_m.to_numpy(), tr.p1_true_pa.to_numpy(), tr.p2_true_pa.to_numpy()

    _t, y, p1, p2 = run()
    for other in (run(friction_loading_velocity_m_s=eps / 10.0), run(dt_s=2e-4), run(dt_s=5e-5), run(rtol=1e-8)):
        assert np.max(np.abs(other[1] - y)) < 1e-4 * stroke
        assert np.max(np.abs(other[2] - p1)) < 5e3 and np.max(np.abs(other[3] - p2)) < 5e3


def test_multistart_baseline_fit_is_free_of_the_tolerance(data_dir):
    """The light run's baseline fitted from the setup's fit_starts lands on the same minimum at rtol 5e-6 and 10x
    tighter.

    Measured 2026-12-24: from the table's defaults alone (the pipeline's one start) the least-squares fit stops at
    cost 8.277 at rtol 5e-6 (motor time constant 94 ms, bulk modulus 1.3e8 Pa) and at 8.164 at 5e-7 (85 ms,
    9.3e7 Pa), although the cost at either point is the same to 1e-5 at both tolerances: the solver's path, not
    the integration, chooses. From 5 starts both reach 8.163. The expectation is the agreement of the two
    tolerances (a result may not depend on a numerical knob) and a cost below the one start's stall."""
    parts = C.whole_runs(["eha_1_4"])
    fits = [FS.fit(C.load_problem(data_dir, ["eha_1_4"], rtol), parts, [], starts=get_model("eha").diagnosis.fit_starts) for rtol in (None, 5e-7)]
    default, tight = fits
    assert tight["cost"] == pytest.approx(default["cost"], rel=1e-3)
    assert default["cost"] < 8.2  # the one start's stall at rtol 5e-6: 8.277
    for name in ("motor_time_constant_s", "load_stiffness_n_m", "viscous_friction_n_s_m"):
        assert tight["values"][name] == pytest.approx(default["values"][name], rel=0.03), name
