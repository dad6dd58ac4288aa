"""The turbine plant around st_lp (``st_turbine``, issue 17), each test against an independent expectation:

- energy: the rotor's kinetic energy gain from the rejection to the speed peak against the integral of
  the shaft power minus the losses, both from the trace (1 %);
- droop: the steady speed after a load step against the droop law solved by hand (2 %); the small-signal
  loop against the closed-form transfer function of the linearised plant (actuator lag identified on st_lp
  open loop, shutter slope from the component function);
- a healthy full load rejection stays below the trip setting (IEC 60045-1) and its peak agrees with the
  first-order estimate from H, the valve's closure and T_CH (10 %);
- the barriers: with the governor's path lost the trip is needed; spring loss or a failed dump valve then
  leaves the ESV as the only barrier (past 120 % without it);
- contamination stick-slip hunts in closed loop and not open loop; a partial-stroke test finds a stuck ESV.
"""
import numpy as np
import pytest
from scipy import optimize, signal

from sims.components.shutters import full_opening_spacing, steam_flow_fraction
from sims.models import get_model
from sims.simulate import simulate

MODEL = "st_turbine"
DESTRUCTIVE = 1.20  # pu: rotor damage beyond about 120 % (issue 17)
NO_FRICTION = {k: 0.0 for k in ("friction_breakaway_rod_n", "friction_coulomb_rod_n",
                                "friction_breakaway_spool_n", "friction_coulomb_spool_n")}


@pytest.fixture(scope="module")
def p():
    spec = get_model(MODEL)
    return dict(zip(spec.table.names, spec.table.defaults()))


@pytest.fixture(scope="module")
def rejection():
    return simulate(MODEL, profile="load_rejection")


def _losses(p, w):
    return p["bearing_friction_loss_fraction"] * w ** 2 + p["windage_loss_fraction"] * w ** 3


def test_table_is_the_plant_rows_then_st_lp_unchanged(p):
    valve = get_model("st_lp").table
    names = get_model(MODEL).table.names
    assert names[-len(valve.names):] == valve.names
    assert "esv_failure" in get_model(MODEL).fault_families and set(valve.fault_families) <= set(get_model(MODEL).fault_families)


def test_energy_balance_on_full_load_rejection(rejection, p):
    tr, t = rejection.traces[0], rejection.trace_time_s
    t_event = rejection.profile.event_time_s
    w = tr["speed_fraction"].to_numpy()
    k0 = np.searchsorted(t, t_event)
    k_peak = int(np.argmax(w))
    assert k_peak > k0 and np.all(tr["electrical_power_fraction"].to_numpy()[k0 + 1:] == 0.0)
    rated = p["rated_power_w"]
    # 1/2 J w^2 with J = 2 H S / w_rated^2: 1/2 J (w_p^2 - w_0^2) = H S (omega_p^2 - omega_0^2) in per unit of speed
    kinetic_mj = p["inertia_constant_s"] * rated * (w[k_peak] ** 2 - w[k0] ** 2) * 1e-6
    net = tr["mechanical_power_fraction"].to_numpy() - tr["loss_power_fraction"].to_numpy()
    work_mj = np.trapezoid(net[k0:k_peak + 1], t[k0:k_peak + 1]) * rated * 1e-6
    assert kinetic_mj == pytest.approx(work_mj, rel=0.01)
    # the online metric is the shaft's steam energy to the peak (losses included)
    steam_mj = np.trapezoid(tr["mechanical_power_fraction"].to_numpy()[k0:k_peak + 1], t[k0:k_peak + 1]) * rated * 1e-6
    assert rejection.metrics.energy_let_through_mj[0] == pytest.approx(steam_mj, rel=0.01)


def test_steady_speed_deviation_is_droop_times_load_change(p):
    load0, load1 = 0.5, 0.7
    r = simulate(MODEL, profile="load_rejection", profile_settings={"load": load0, "to": load1, "after_s": 25.0})
    tr, t = r.traces[0], r.trace_time_s
    late = t > t[-1] - 10.0  # mean over the last 10 s: the healthy valve's friction leaves a small limit cycle
    w_sim = tr["speed_fraction"].to_numpy()[late].mean()
    # By hand: the droop law omega = omega_ref - R (P_m - P_ref), P_ref the power at the start, and the power
    # balance P_m = L (1 + D (omega - 1)) + losses(omega) at the new load.
    ref = p["governor_speed_reference_fraction"]
    p_ref = load0 * (1 + p["load_damping_factor"] * (ref - 1)) + _losses(p, ref)
    def residual(w):
        p_m = load1 * (1 + p["load_damping_factor"] * (w - 1)) + _losses(p, w)
        return w - (ref - p["governor_droop_fraction"] * (p_m - p_ref))
    w_expected = optimize.brentq(residual, 0.9, 1.1)
    assert (w_sim - ref) == pytest.approx(w_expected - ref, rel=0.02)
    # droop x the change of the power the turbine delivers (the load with its frequency damping, and losses)
    p_m = tr["mechanical_power_fraction"].to_numpy()
    assert (w_sim - ref) == pytest.approx(-p["governor_droop_fraction"] * (p_m[late].mean() - p_m[0]), rel=0.02)
    # and to first order that is droop x load change
    assert (w_expected - ref) == pytest.approx(-p["governor_droop_fraction"] * (load1 - load0), rel=0.05)


def test_small_signal_loop_matches_the_linearised_plant(p):
    # Actuator: identified open loop on st_lp (no friction: the linear plant), a small step's 63 % time.
    r = simulate("st_lp", profile="step", profile_settings={"start": 0.5, "end": 0.52, "after_s": 2.0}, overrides=NO_FRICTION)
    t, y = r.trace_time_s, r.traces[0]["position_m"].to_numpy()
    y0, y1 = y[np.searchsorted(t, 1.0) - 1], y[-1]
    tau = t[np.nonzero((t >= 1.0) & (y - y0 >= 0.632 * (y1 - y0)))[0][0]] - 1.0
    load0, d_load = 0.7, 0.02
    r = simulate(MODEL, profile="load_rejection", profile_settings={"load": load0, "to": load0 + d_load, "after_s": 8.0},
                 overrides=NO_FRICTION, sample_rate_hz=1000)
    tr, t = r.traces[0], r.trace_time_s
    k0 = np.searchsorted(t, r.profile.event_time_s) - 1
    u0 = tr["governor_demand_fraction"].to_numpy()[k0]
    # Shutter slope at the operating point, from the component function (sims.components.shutters).
    lift = p["stroke_m"] * p["lever_valve_arm_m"] / p["lever_rod_arm_m"]
    spacing = full_opening_spacing(lift, p["shutter_count"], p["shutter_span_m"], p["shutter_spacing_m"])
    def flow(u):
        return steam_flow_fraction(u * lift, p["shutter_count"], spacing, 1.0 / p["shutter_span_m"])
    k_v = p["full_flow_power_fraction"] * (flow(u0 + 1e-5) - flow(u0 - 1e-5)) / 2e-5
    h, t_ch, droop = p["inertia_constant_s"], p["steam_chest_time_constant_s"], p["governor_droop_fraction"]
    kp, ki = p["governor_proportional_coefficient"], p["governor_integral_rate_1_s"]
    damping = load0 * p["load_damping_factor"] + 2 * p["bearing_friction_loss_fraction"] + 3 * p["windage_loss_fraction"]
    # d_omega / d_L = -1 / (2 H s + D_e + V C / (1 + R V C)), V = k_v / ((tau s + 1)(T_CH s + 1)), C = kp + ki / s
    lags = np.polymul([tau, 1.0], [t_ch, 1.0])
    pi = np.array([kp, ki])
    inner = np.polyadd(np.polymul([1.0, 0.0], lags), droop * k_v * pi)
    den = np.polyadd(np.polymul([2 * h, damping], inner), k_v * pi)
    tt = t[k0:] - t[k0]
    _, expected = signal.step(signal.lti(-d_load * inner, den), T=tt)
    simulated = tr["speed_fraction"].to_numpy()[k0:] - tr["speed_fraction"].to_numpy()[k0]
    assert simulated.min() == pytest.approx(expected.min(), rel=0.05)
    assert tt[simulated.argmin()] == pytest.approx(tt[expected.argmin()], rel=0.1)
    assert np.sqrt(np.mean((simulated - expected) ** 2)) < 0.03 * abs(expected.min())


def test_healthy_full_rejection_stays_below_trip_and_matches_first_order_estimate(rejection, p):
    m = rejection.metrics.iloc[0]
    assert m.peak_speed_pct < 100 * p["overspeed_trip_fraction"] and m.overspeed_trip == 0  # IEC 60045-1
    tr, t = rejection.traces[0], rejection.trace_time_s
    t_event = rejection.profile.event_time_s
    q = tr["steam_flow_total_fraction"].to_numpy()
    k0 = np.searchsorted(t, t_event) - 1
    after = t > t_event
    def first_below(level):
        return t[np.nonzero(after & (q < level * q[k0]))[0][0]] - t_event
    # First order: the flow falls linearly over the closure T_c (its 90-10 % time / 0.8) after a dead time,
    # the steam chest adds T_CH: energy = P_m0 (t_dead + T_c / 2 + T_CH); H (omega_p^2 - 1) = energy - losses.
    t90, t10 = first_below(0.9), first_below(0.1)
    closure = (t10 - t90) / 0.8
    dead = t90 - 0.1 * closure
    p_m0 = tr["mechanical_power_fraction"].to_numpy()[k0]
    energy = p_m0 * (dead + 0.5 * closure + p["steam_chest_time_constant_s"])
    energy -= _losses(p, 1.0) * (dead + closure + p["steam_chest_time_constant_s"])
    w_estimate = np.sqrt(1.0 + energy / p["inertia_constant_s"])
    assert (m.peak_speed_pct / 100 - 1) == pytest.approx(w_estimate - 1, rel=0.10)


@pytest.fixture(scope="module")
def barriers():
    """Full load rejection, faults in combination (jam: the spool jams at the rejection, the governor's path lost)."""
    cases = {  # name: (spool jam, spring loss, dump failure, esv failure)
        "spring_loss": (0, 1, 0, 0), "dump_failure": (0, 0, 1, 0),
        "jam": (1, 0, 0, 0), "jam_esv": (1, 0, 0, 1), "jam_spring": (1, 1, 0, 0), "jam_spring_esv": (1, 1, 0, 1),
        "jam_dump": (1, 0, 1, 0), "jam_dump_esv": (1, 0, 1, 1),
    }
    cols = np.array(list(cases.values()), dtype=float).T
    overrides = {"fault_spool_sticking_severity": cols[0], "fault_spool_sticking_jam": cols[0],
                 "fault_spool_sticking_onset_s": np.full(len(cases), 3.0), "fault_spring_loss_severity": cols[1],
                 "fault_trip_dump_failure_severity": cols[2], "fault_esv_failure_severity": cols[3]}
    r = simulate(MODEL, profile="load_rejection", n_variants=len(cases), overrides=overrides, record=())
    assert (r.status == 0).all()
    return {name: r.metrics.iloc[k] for k, name in enumerate(cases)}


def test_spring_loss_or_dump_failure_alone_do_not_matter_while_the_governor_closes(barriers, rejection):
    """Finding: the governor closes the valve hydraulically (double-acting cylinder, seed 000), so a lost
    spring or a dump valve that would not open change nothing on a rejection the governor handles."""
    healthy = rejection.metrics.peak_speed_pct[0]
    for case in ("spring_loss", "dump_failure"):
        assert barriers[case].peak_speed_pct == pytest.approx(healthy, abs=0.1)
        assert barriers[case].overspeed_trip == 0


def test_trip_esv_and_destructive_limit(barriers, p):
    trip = 100 * p["overspeed_trip_fraction"]
    for case in barriers:
        if case.startswith("jam"):  # the governor cannot close: the speed passes the trip setting
            assert barriers[case].peak_speed_pct > trip and barriers[case].overspeed_trip == 1
    # healthy trip path: the dump and the spring close the valve (the ESV is not what stops it)
    assert barriers["jam_esv"].peak_speed_pct < 100 * DESTRUCTIVE
    # spring loss or a failed dump valve: the ESV is needed, and it is enough
    for case in ("jam_spring", "jam_dump"):
        assert barriers[case].peak_speed_pct < 100 * DESTRUCTIVE and barriers[case].esv_travel_min < 0.01
    # ... and with esv_failure too the turbine runs away past the destructive limit
    for case in ("jam_spring_esv", "jam_dump_esv"):
        assert barriers[case].peak_speed_pct > 100 * DESTRUCTIVE and barriers[case].esv_travel_min == 1.0


def test_contamination_hunts_in_closed_loop_only():
    # closed loop healthy, closed loop contaminated, open loop contaminated, open loop healthy
    severity = np.array([0.0, 1.0, 1.0, 0.0])
    closed = np.array([1.0, 1.0, 0.0, 0.0])
    r = simulate(MODEL, profile="governor_hold", n_variants=4, record=(),
                 overrides={"fault_contamination_friction_severity": severity, "governor_closed_loop_switch": closed})
    m = r.metrics
    assert (r.status == 0).all()
    # hunting: valve reversals in the settled hold, and the load swing they make
    assert m.limit_cycle_reversals[1] > 2 * m.limit_cycle_reversals[0] and m.limit_cycle_reversals[1] >= 20
    assert m.load_swing_pct[1] > 3 * m.load_swing_pct[0]
    assert m.limit_cycle_reversals[2] == 0 and m.limit_cycle_reversals[3] == 0


def test_partial_stroke_test_moves_a_healthy_esv_and_finds_a_stuck_one():
    r = simulate(MODEL, profile="partial_stroke_test", n_variants=2, record=(),
                 overrides={"fault_esv_failure_severity": np.array([0.0, 1.0])})
    travel = r.profile.settings["travel"]
    assert r.metrics.esv_travel_min[0] == pytest.approx(1.0 - travel, abs=1e-3)  # inside its full-flow travel
    assert r.metrics.esv_travel_min[1] == 1.0
    assert (r.metrics.peak_speed_pct < 100.5).all() and (r.metrics.overspeed_trip == 0).all()


def test_only_a_model_declaring_extra_metrics_gets_their_calls_rendered():
    """The block loop's extra-metric hooks change no other model's kernel (its source is rendered as before)."""
    from sims.core import block_loop
    for model, n in block_loop.generated_models().items():
        has = block_loop.has_extra_metrics(block_loop.MODELS_ROOT / model / "hooks.py")
        src = block_loop.render(model, n, extra_metrics=has)
        assert has == (model in (MODEL, "camless"))  # camless: its engine and valve metrics (issue 13)
        assert ("extra_update" in src) == has and "<<" not in src
        if not has:
            assert src == block_loop.render(model, n)
