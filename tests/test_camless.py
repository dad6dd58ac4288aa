"""camless model: Table 1, torque, valve stroke, 1- vs 4-cylinder ripple, reference agreement, fault effects, campaign."""
import json
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from numba import config as numba_config
from numba import set_num_threads

from sims.core.solver import Solver
from sims.models import get_model
from sims.models.camless import engine
from sims.reference import solve_reference
from sims.simulate import simulate

SPEC = get_model("camless")
STROKE = 0.011
FAMILIES = ("contamination_friction", "spool_sticking", "spring_loss", "leakage", "decalibration")

# Seed 001 Table 1 typed in again here (bar), rows = crank angle, columns = throttle 0, 0.3, 0.8, 1.0.
ANGLES = [-360, -90, -30, 10, 30, 90, 160, 360]
THROTTLES = [0.0, 0.3, 0.8, 1.0]
TABLE_BAR = [[0, 0, 0, 0], [0, 0.9, 2.4, 3], [0, 6, 16, 20], [0, 15, 40, 50], [0, 6, 16, 20], [0, 3, 8, 10],
             [0, 2.4, 6.4, 8], [0, 0, 0, 0]]


def test_table1_reproduced_at_all_32_nodes():
    for i, a in enumerate(ANGLES):
        for j, th in enumerate(THROTTLES):
            assert engine.cylinder_pressure(a, th) == TABLE_BAR[i][j] * 1e5, (a, th)


def test_table1_linear_between_nodes():
    # Midpoints in angle, in throttle, and both (bilinear: the mean of the four corners).
    for i in range(7):
        for j in range(3):
            a0, a1 = ANGLES[i], ANGLES[i + 1]
            t0, t1 = THROTTLES[j], THROTTLES[j + 1]
            c = [[TABLE_BAR[i][j], TABLE_BAR[i][j + 1]], [TABLE_BAR[i + 1][j], TABLE_BAR[i + 1][j + 1]]]
            am, tm = 0.5 * (a0 + a1), 0.5 * (t0 + t1)
            assert engine.cylinder_pressure(am, t0) == pytest.approx(0.5 * (c[0][0] + c[1][0]) * 1e5, rel=1e-12, abs=1e-6)
            assert engine.cylinder_pressure(a0, tm) == pytest.approx(0.5 * (c[0][0] + c[0][1]) * 1e5, rel=1e-12, abs=1e-6)
            assert engine.cylinder_pressure(am, tm) == pytest.approx(0.25 * sum(map(sum, c)) * 1e5, rel=1e-12, abs=1e-6)
            # a quarter of the way along the angle: linear, not any other shape
            aq = a0 + 0.25 * (a1 - a0)
            assert engine.cylinder_pressure(aq, t1) == pytest.approx((0.75 * c[0][1] + 0.25 * c[1][1]) * 1e5, rel=1e-12, abs=1e-6)


def test_cylinder_pressure_wraps_the_cycle():
    assert engine.cylinder_pressure(10.0 + 720.0, 1.0) == pytest.approx(50e5)
    assert engine.cylinder_pressure(10.0 - 1440.0, 1.0) == pytest.approx(50e5)


@pytest.mark.parametrize("deg", [0.0, 30.0, 90.0, 135.0, 180.0, 250.0, -45.0])
def test_slider_crank_torque_by_hand(deg):
    force, radius, length = 12000.0, 0.043, 0.143
    r = radius / length
    a = math.radians(deg)
    expected = force * radius * (math.sin(a) + r * math.sin(2 * a) / (2 * math.sqrt(1 - r * r * math.sin(a) ** 2)))
    s, c = engine.sin_cos(a)
    assert s == pytest.approx(math.sin(a), abs=1e-13) and c == pytest.approx(math.cos(a), abs=1e-13)
    got = engine.slider_crank_torque(force, radius, r, s, c)
    assert got == pytest.approx(expected, rel=1e-12, abs=1e-9)
    if deg in (0.0, 180.0):
        assert abs(got) < 1e-9  # dead centres: no torque
    if deg == 90.0:
        assert got == pytest.approx(force * radius)  # sin 2a = 0: the full crank radius


def test_piston_force_eq1():
    assert engine.piston_force(0.086, 50e5, 1e5) == pytest.approx(math.pi * 0.086 ** 2 / 4 * 49e5)


def test_kernel_torque_matches_hand_calculation_along_a_trace():
    r = simulate("camless", "full_throttle", duration_s=0.02, sample_rate_hz=20000, overrides={"cylinder_count": 4.0})
    tr = r.traces[0]
    p = {n: SPEC.table.by_name[n].default for n in ("bore_m", "crank_radius_m", "conrod_length_m")}
    ratio = p["crank_radius_m"] / p["conrod_length_m"]
    total = np.zeros(len(tr))
    for phase in (0.0, 540.0, 180.0, 360.0):
        a = (tr.crank_angle_deg.to_numpy() - phase + 360.0) % 720.0 - 360.0
        pres = np.interp(a, ANGLES, np.array(TABLE_BAR)[:, 3] * 1e5)
        al = np.radians(a)
        total += math.pi * p["bore_m"] ** 2 / 4 * pres * p["crank_radius_m"] * (
            np.sin(al) + ratio * np.sin(2 * al) / (2 * np.sqrt(1 - ratio ** 2 * np.sin(al) ** 2)))
    np.testing.assert_allclose(tr.engine_torque_nm.to_numpy(), total, atol=1e-8)


def test_valve_reaches_full_stroke_at_100_mpa():
    r = simulate("camless", "full_throttle", sample_rate_hz=20000)
    m = r.metrics.iloc[0]
    assert SPEC.table.by_name["supply_pressure_pa"].default == 100e6
    assert SPEC.table.by_name["stroke_m"].default == STROKE
    assert m.achieved_lift_m >= STROKE * 0.999  # every valve of every measured cycle
    tr = r.traces[0]
    for v in ("intake1", "exhaust1", "intake4"):
        lift = tr[f"{v}_lift_m"].to_numpy()
        assert lift.max() == pytest.approx(STROKE, abs=1.5e-4)  # on the stop (contact penetration only)
        assert lift.min() > -2e-4
    # healthy timing within 2 crank degrees of the targets, and no valve-piston contact
    assert abs(m.opening_angle_error_deg) < 2.0 and abs(m.closing_angle_error_deg) < 2.0
    assert m.valve_piston_interference_m < -1e-3


def test_four_cylinders_ripple_smaller_than_one_at_same_mean_speed():
    r = simulate("camless", "full_throttle", n_variants=2, overrides={"cylinder_count": np.array([1.0, 4.0])}, record=())
    one, four = r.metrics.iloc[0], r.metrics.iloc[1]
    assert one.engine_speed_mean_rpm == pytest.approx(four.engine_speed_mean_rpm, rel=0.02)
    assert 2900 < four.engine_speed_mean_rpm < 3100
    # measured: 1 cylinder about 200 rpm, 4 cylinders about 91 rpm peak-to-peak within a cycle
    assert four.engine_speed_ripple_rpm < 0.6 * one.engine_speed_ripple_rpm
    assert 150 < one.engine_speed_ripple_rpm < 260 and 60 < four.engine_speed_ripple_rpm < 120


def test_fast_core_agrees_with_radau():
    """The error-controlled kernel at its default tolerance against Radau (rtol 1e-8, the same rhs)."""
    prof = SPEC.profiles.build_profile("full_throttle", duration_s=0.03)
    params = SPEC.table.build(1)[:, 0]
    t_eval = np.arange(0.0, 0.03, 1e-4)
    ref, stats = solve_reference("camless", params, prof, t_eval, rtol=1e-8, atol_scale=1e-9)
    assert stats["success"]
    r = simulate("camless", prof, sample_rate_hz=1e4)
    tr = r.traces[0]
    names = SPEC.output_names
    n = t_eval.size
    for v in ("intake1", "exhaust1", "intake3", "exhaust3", "intake2"):
        err = np.max(np.abs(tr[f"{v}_lift_m"].to_numpy()[:n] - ref[:, names.index(f"{v}_lift_m")]))
        assert err < 0.001 * STROKE, v
    err_rpm = np.max(np.abs(tr.engine_speed_rpm.to_numpy()[:n] - ref[:, names.index("engine_speed_rpm")]))
    assert err_rpm < 0.5  # 0.02 % of the speed (measured 0.20 rpm at the default tolerance)


def test_stable_across_parameter_ranges():
    """Log-uniform draws over the ranges of the stiffest parameters: every variant is integrated (error
    control; the fixed 10 us step of the former kernel failed the stiffest seats on the lightest valves)."""
    rng = np.random.default_rng(3)
    n = 32
    ov = {}
    for k in ("supply_pressure_pa", "bulk_modulus_pa", "valve_orifice_area_m2", "dead_volume_1_m3", "dead_volume_2_m3",
              "moving_mass_kg", "seat_stiffness_n_m", "spool_time_constant_s", "actuator_bore_m"):
        p = SPEC.table.by_name[k]
        ov[k] = np.exp(rng.uniform(np.log(p.min), np.log(p.max), n))
    ov["actuator_rod_diameter_m"] = np.maximum(ov["actuator_bore_m"] * 0.6, 1e-3)
    r = simulate("camless", "full_throttle", n_variants=n, overrides=ov, duration_s=0.05, record=())
    assert (r.status == 0).all()
    assert (r.metrics.solver_error_estimate_max <= 1.0).all()


def _crossings(t, y, level):
    """(times, rising) of every crossing of ``level`` by the sampled y (linear between samples)."""
    k = np.flatnonzero((y[:-1] < level) != (y[1:] < level))
    w = (level - y[k]) / (y[k + 1] - y[k])
    return t[k] + w * (t[k + 1] - t[k]), y[k + 1] > y[k], k


def test_event_metrics_match_a_fine_reference_trace():
    """Opening and closing angle errors, achieved lift and seating velocity of the kernel (variable steps,
    crossings interpolated inside the step) against the same definitions applied to a 1 MHz Radau trace of
    every valve (metrics.py): angles within 0.05 deg, lift within 0.1 % of stroke, seating velocity within 1 %."""
    prof = SPEC.profiles.build_profile("full_throttle")
    params = SPEC.table.build(1)[:, 0]
    m = simulate("camless", prof, record=()).metrics.iloc[0]
    t = np.arange(0.0, prof.duration_s, 1e-6)
    ref, info = solve_reference("camless", params, prof, t, rtol=1e-9, atol_scale=1e-10)
    assert info["success"]
    names = SPEC.output_names
    by = SPEC.table.by_name
    start = prof.metrics_start_s
    cyl1 = ref[:, names.index("crank_angle_deg")]
    open_err, close_err, seat_v, lift = 0.0, 0.0, 0.0, np.inf
    for c, phase in enumerate((0.0, 540.0, 180.0, 360.0)):  # firing order 1-3-4-2
        angle = (cyl1 - phase + 360.0) % 720.0 - 360.0
        for kind in ("intake", "exhaust"):
            x = ref[:, names.index(f"{kind}{c + 1}_lift_m")]
            times, rising, k = _crossings(t, x, 1e-3)
            for tc, up, kk in zip(times, rising, k):
                if tc < start:
                    continue
                a = angle[kk] + (angle[kk + 1] - angle[kk]) * (tc - t[kk]) / (t[kk + 1] - t[kk])
                target = by[f"{kind}_open_deg" if up else f"{kind}_close_deg"].default
                e = (a - target + 360.0) % 720.0 - 360.0
                if up and abs(e) > abs(open_err):
                    open_err = e
                if not up and abs(e) > abs(close_err):
                    close_err = e
            _times, rising, k = _crossings(t, x, 0.0)
            for up, kk in zip(rising, k):
                if not up and t[kk] >= start:  # touch-down: the speed over the sample interval before it
                    seat_v = max(seat_v, abs(x[kk] - x[kk - 1]) / 1e-6)
            command = ref[:, names.index(f"{kind}{c + 1}_command")]
            opens = np.flatnonzero((command[1:] > 0.5) & (command[:-1] < 0.5) & (t[1:] >= start)) + 1
            for a0, a1 in zip(opens[:-1], opens[1:]):  # each activation window (switch-open to the next)
                lift = min(lift, x[a0:a1].max())
    assert m.opening_angle_error_deg == pytest.approx(open_err, abs=0.05)
    assert m.closing_angle_error_deg == pytest.approx(close_err, abs=0.05)
    assert m.seating_velocity_m_s == pytest.approx(seat_v, rel=0.01)
    assert m.achieved_lift_m == pytest.approx(lift, abs=0.001 * STROKE)


def _metrics_for(params, block=32, threads=None):
    prof = SPEC.profiles.build_profile("full_throttle", duration_s=0.05)
    if threads:
        set_num_threads(threads)
    m, status, _c, _t, _st = SPEC.run_kernel(SPEC, params, prof, Solver(), SPEC.metric_settings(prof), (), None, block)
    return m, status


def _random_variants(n, seed=13):
    rng = np.random.default_rng(seed)
    ov = {f"fault_{f}_severity": rng.uniform(0, 1, n) * (rng.uniform(size=n) < 0.5) for f in FAMILIES}
    ov["supply_pressure_pa"] = rng.uniform(0.8e8, 1.2e8, n)
    ov["cylinder_count"] = rng.choice([1.0, 4.0], n)
    return SPEC.table.build(n, ov)


def test_bitwise_identical_across_block_size_order_and_threads():
    """A lane's arithmetic never reads another lane: the metrics are bitwise the same whatever the block
    size (lanes per block, 8 per variant), the variant order and the thread count. Blocks of 64 and 512 lanes
    run on 32 lanes, so a lane whose actuator finishes takes the block's next one (lane refill)."""
    n = 9
    params = _random_variants(n)
    ref, _ = _metrics_for(params, block=32)
    for block in (16, 24, 64, 512):
        m, _ = _metrics_for(params, block=block)
        assert np.array_equal(m, ref, equal_nan=True), block
    order = np.random.default_rng(1).permutation(n)
    m, _ = _metrics_for(params[:, order])
    assert np.array_equal(m, ref[:, order], equal_nan=True)
    if numba_config.NUMBA_NUM_THREADS >= 2:  # the suite's default (conftest.py); a run with one thread skips this part
        m2, _ = _metrics_for(params, threads=2)
        m1, _ = _metrics_for(params, threads=1)
        set_num_threads(numba_config.NUMBA_NUM_THREADS)
        assert np.array_equal(m1, ref, equal_nan=True) and np.array_equal(m2, ref, equal_nan=True)


def test_nan_variant_is_flagged_and_neighbours_unchanged():
    n = 5
    params = _random_variants(n, seed=4)
    clean, status_clean = _metrics_for(params)
    broken = params.copy()
    broken[SPEC.table.names.index("bulk_modulus_pa"), 2] = np.nan
    m, status = _metrics_for(broken)
    assert status[2] == 1 and status_clean[2] == 0
    assert np.isnan(m[:, 2]).all()
    keep = np.arange(n) != 2
    assert np.array_equal(m[:, keep], clean[:, keep], equal_nan=True)
    assert (status[keep] == 0).all()


KNOB_METRICS = (("opening_angle_error_deg", 0.01), ("closing_angle_error_deg", 0.01), ("achieved_lift_m", 1e-4 * STROKE),
                ("engine_speed_mean_rpm", 0.1), ("seating_velocity_m_s", 0.01), ("valve_piston_interference_m", 1e-4 * STROKE))


def test_a_tighter_switch_landing_does_not_move_the_results(tmp_path):
    """The event-location knobs of hooks.py are numerical: with TAU_SNAP_S 10x and TAU_CLOSE_S 4x smaller (a
    copy of the package in a child process: they are compiled in), the metrics move by less than 0.01 deg,
    0.01 % of stroke, 0.1 rpm, 0.01 m/s."""
    base = simulate("camless", "full_throttle", record=()).metrics.iloc[0]
    root = Path(__file__).resolve().parents[1]
    shutil.copytree(root / "sims", tmp_path / "sims", ignore=shutil.ignore_patterns("__pycache__", "kernel.py"))
    hooks_file = tmp_path / "sims" / "models" / "camless" / "hooks.py"
    src = hooks_file.read_text()
    assert "TAU_SNAP_S = 1e-9\n" in src and "TAU_CLOSE_S = 2e-5\n" in src
    hooks_file.write_text(src.replace("TAU_SNAP_S = 1e-9\n", "TAU_SNAP_S = 1e-10\n").replace("TAU_CLOSE_S = 2e-5\n", "TAU_CLOSE_S = 5e-6\n"))
    code = ("import json; from sims.simulate import simulate; m = simulate('camless', 'full_throttle', record=()).metrics.iloc[0]; "
            f"print(json.dumps({{k: float(m[k]) for k in {[k for k, _ in KNOB_METRICS]!r}}}))")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=dict(os.environ, PYTHONPATH=str(tmp_path)),
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    tight = json.loads(done.stdout.strip().splitlines()[-1])
    for name, tol in KNOB_METRICS:
        assert tight[name] == pytest.approx(base[name], abs=tol), name


def _faults_alone():
    names = ("none",) + FAMILIES
    ov = {f"fault_{f}_severity": np.array([1.0 if g == f else 0.0 for g in names]) for f in FAMILIES}
    r = simulate("camless", "full_throttle", n_variants=len(names), overrides=ov, record=())
    return {name: r.metrics.iloc[i] for i, name in enumerate(names)}


@pytest.fixture(scope="module")
def faults_alone():
    return _faults_alone()


def test_contamination_delays_the_valve_events(faults_alone):
    h, f = faults_alone["none"], faults_alone["contamination_friction"]
    assert f.opening_angle_error_deg > h.opening_angle_error_deg + 5.0
    assert f.closing_angle_error_deg > h.closing_angle_error_deg + 5.0


def test_spool_sticking_cuts_the_lift(faults_alone):
    assert faults_alone["none"].achieved_lift_m > 0.999 * STROKE
    assert faults_alone["spool_sticking"].achieved_lift_m < 0.5 * STROKE


def test_spool_jam_freezes_the_valve():
    r = simulate("camless", "full_throttle", record=(),
                 overrides={"fault_spool_sticking_severity": 1.0, "fault_spool_sticking_jam": 1.0,
                            "fault_spool_sticking_onset_s": 0.0})
    m = r.metrics.iloc[0]
    assert math.isinf(m.opening_angle_error_deg) or math.isinf(m.closing_angle_error_deg)


def test_spring_loss_closes_later(faults_alone):
    assert faults_alone["spring_loss"].closing_angle_error_deg > faults_alone["none"].closing_angle_error_deg + 5.0


def test_leakage_slows_the_valve_and_trips_the_pressure_monitor(faults_alone):
    h, f = faults_alone["none"], faults_alone["leakage"]
    assert f.opening_angle_error_deg > h.opening_angle_error_deg + 5.0
    assert math.isinf(h.pressure_alarm_time_s) and math.isfinite(f.pressure_alarm_time_s)


def test_decalibration_shifts_timing_by_the_sensor_offset(faults_alone):
    h, f = faults_alone["none"], faults_alone["decalibration"]
    offset = SPEC.table.by_name["decal_crank_offset_deg"].default
    # measured angle = true + offset: the valve switches `offset` degrees early
    assert f.opening_angle_error_deg - h.opening_angle_error_deg == pytest.approx(-offset, abs=0.5)
    assert f.closing_angle_error_deg - h.closing_angle_error_deg == pytest.approx(-offset, abs=0.5)


def test_shipped_campaign_runs_end_to_end(tmp_path):
    from sims.campaign.run import run_campaign
    from sims.campaign.schema import load_campaign
    from sims.results import load, summary_table
    c = load_campaign("campaigns/camless_leakage_spring.yaml", samples=24, output=str(tmp_path / "out"))
    manifest = run_campaign(c, log=lambda m: None)
    assert manifest["complete"]
    df = load(tmp_path / "out")
    assert len(df) == 24 and (df.status == "ok").all()
    assert {"metric_opening_angle_error_deg", "metric_engine_speed_ripple_rpm", "fail_piston_contact"} <= set(df.columns)
    healthy = df[~df.fault_leakage_present & ~df.fault_spring_loss_present]
    assert not healthy.failed.any()
    assert len(summary_table(df))


def test_params_listing_has_fault_columns_campaigns_set():
    names = SPEC.table.names
    for f in FAMILIES:
        for suffix in ("severity", "onset_s", "ramp_s"):
            assert f"fault_{f}_{suffix}" in names
    assert "fault_spool_sticking_jam" in names and SPEC.stroke_parameter == "stroke_m"
