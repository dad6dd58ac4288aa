"""Fault signatures against hand calculations (issue 16): what each fault does to the valve, by physics.

Each expectation is computed here from the parameter table and the seed's geometry, not read from the
kernel: the shutter law for the steam flow at a lift, the LVDT offset for the sensor reading, the
force balance for a valve that has lost its oil.
"""
import numpy as np
import pytest

import sims
from sims.models import get_model

TABLE = get_model("st_lp").table
P = {p.name: p.default for p in TABLE.parameters}
STROKE = P["stroke_m"]


def shutter_flow(lift_m: float) -> float:
    """sims.components.shutters written out: shutter i opens over [i spacing, i spacing + span], f = s (2 - s)."""
    n, spacing, span = int(P["shutter_count"]), P["shutter_spacing_m"], P["shutter_span_m"]
    total = 0.0
    for i in range(n):
        s = min(max((lift_m - i * spacing) / span, 0.0), 1.0)
        total += s * (2.0 - s)
    return total / n


def test_five_percent_of_stroke_still_passes_steam():
    """The reviewer's point: 'closed' at 5 % of stroke still passes about 7 % of the steam (lift = y b / a)."""
    lift = 0.05 * STROKE * P["lever_valve_arm_m"] / P["lever_rod_arm_m"]
    assert shutter_flow(lift) == pytest.approx(0.0764, abs=5e-4)  # s = 2 mm / 12 mm, f = s (2 - s) / 4


def test_trip_closure_by_steam_flow_is_the_lift_where_flow_is_one_percent():
    """trip_flow_closure_time_s is the time the rod passes the lift at which the shutters pass 1 % of the
    steam: by hand, the first shutter alone, s (2 - s) / n = 0.01, so s = 1 - sqrt(1 - 0.04), and the
    lift-based closure time with that threshold must give the same time."""
    n = P["shutter_count"]
    s = 1.0 - np.sqrt(1.0 - 0.01 * n)
    y_closed = s * P["shutter_span_m"] * P["lever_rod_arm_m"] / P["lever_valve_arm_m"]
    by_flow = sims.simulate("st_lp", "trip").metrics.iloc[0]
    by_lift = sims.simulate("st_lp", "trip", metric_overrides={"trip_closed_frac": y_closed / STROKE}).metrics.iloc[0]
    assert by_flow.trip_flow_closure_time_s == pytest.approx(by_lift.trip_closure_time_s, abs=2e-3)
    assert by_flow.trip_flow_closure_time_s > by_flow.trip_closure_time_s + 0.005  # 1 % steam is later than 5 % lift


def test_lvdt_drift_moves_the_reading_and_not_the_valve():
    """Decalibration of the LVDT alone (I/H rows zeroed): the valve ends where the healthy one does, the
    reading is off by exactly the offset, and the position alarm (on the reading) fires at metrics_start
    + delay because 4 % of stroke exceeds the 3 % band from the start."""
    lvdt_only = {"decal_ih_zero_pa": 0.0, "decal_ih_span_fraction": 0.0, "decal_lvdt_offset_m": 0.002}
    healthy = sims.simulate("st_lp", "hold", overrides=lvdt_only).metrics.iloc[0]
    drifted = sims.simulate("st_lp", "hold", overrides={**lvdt_only, "fault_decalibration_severity": 1.0}).metrics.iloc[0]
    assert abs(drifted.final_position_m - healthy.final_position_m) < 1e-9
    assert abs(drifted.tracking_error_max_m - healthy.tracking_error_max_m) < 1e-9
    assert drifted.final_measured_position_m - drifted.final_position_m == pytest.approx(0.002, abs=1e-12)
    assert np.isinf(healthy.position_alarm_time_s)
    assert drifted.position_alarm_time_s == pytest.approx(0.5 + 0.2, abs=1e-9)


@pytest.mark.parametrize("spring_loss", [0.0, 1.0])
def test_loss_of_primary_oil_closes_the_valve(spring_loss):
    """Primary oil lost at an 80 % hold, no trip: the I/H converter is fed from the same header, so the
    secondary pressure collapses, the spool drains the cap chamber and the valve closes, even without its
    spring: the weight reflected to the rod (seed 000 eq. 2) exceeds the rod's break-away friction."""
    g = P["gravity_m_s2"]
    a, b, c = P["lever_rod_arm_m"], P["lever_valve_arm_m"], P["lever_cog_arm_m"]
    weight = g * (P["rod_mass_kg"] + P["lever_mass_kg"] * c / a + P["guide_mass_kg"] * b / a)
    assert weight > P["friction_breakaway_rod_n"]  # the hand reason it must close
    m = sims.simulate("st_lp", "oil_loss", overrides={"fault_spring_loss_severity": spring_loss}).metrics.iloc[0]
    assert m.final_position_m < 0.01 * STROKE


def test_trip_dump_failure_closes_only_by_the_servo_path():
    """trip_dump_failure at severity 1: no flow through the dump valve, so the trip closes exactly as a
    trip of an actuator without a dump path (dump area at its lower bound, 0) and later than a healthy trip."""
    failed = sims.simulate("st_lp", "trip", overrides={"fault_trip_dump_failure_severity": 1.0}).metrics.iloc[0]
    no_dump = sims.simulate("st_lp", "trip", overrides={"trip_dump_area_m2": TABLE.by_name["trip_dump_area_m2"].min}).metrics.iloc[0]
    healthy = sims.simulate("st_lp", "trip").metrics.iloc[0]
    assert TABLE.by_name["trip_dump_area_m2"].min == 0.0
    assert failed.trip_flow_closure_time_s == pytest.approx(no_dump.trip_flow_closure_time_s, rel=1e-6)
    assert failed.trip_flow_closure_time_s > healthy.trip_flow_closure_time_s


def test_ih_nozzle_fouling_slows_and_weakens_the_converter():
    """ih_nozzle_fouling at severity 1: the I/H lag is tau x ih_fouling_lag_factor (0.02 s x 10) and its
    span x (1 + ih_fouling_span_fraction) (0.7): the secondary pressure after the command step reaches
    1 - 1/e of its (smaller) change one time constant after the step (a first-order lag, by hand)."""
    settle = 1.0
    tau = P["ih_time_constant_s"] * P["ih_fouling_lag_factor"]

    def p_sec(fouling):
        r = sims.simulate("st_lp", "step", overrides={"fault_ih_nozzle_fouling_severity": fouling}, sample_rate_hz=2000.0)
        tr = r.traces[0]
        return tr.time_s.to_numpy(), tr.p_sec_pa.to_numpy()

    t, healthy = p_sec(0.0)
    _t, fouled = p_sec(1.0)
    before = np.searchsorted(t, settle) - 1
    dh = healthy[-1] - healthy[before]
    df = fouled[-1] - fouled[before]
    assert df / dh == pytest.approx(1.0 + P["ih_fouling_span_fraction"], rel=2e-3)
    k = np.searchsorted(t, settle + tau)
    assert (fouled[k] - fouled[before]) / df == pytest.approx(1.0 - np.exp(-1.0), abs=5e-3)


def test_leakage_droop_of_the_proportional_servo():
    """Piston leakage at severity 1 (spool wear left out): at a hold the 4-way valve must pass the leak,
    Q = C (p1 - p2), through P->A, so the spool sits open by x = Q / (Cd w sqrt(2/rho) sqrt(p_s - p1));
    the mechanical feedback holds x + r y constant (seed 000 eq. 1 at rest), so the valve droops by x / r.
    The operating pressures are read from the run; the droop is computed from them by hand."""
    iso = {"leakage_spool_wear_factor": 1.0}
    healthy = sims.simulate("st_lp", "hold", overrides=iso)
    leaky = sims.simulate("st_lp", "hold", overrides={**iso, "fault_leakage_severity": 1.0})
    end = leaky.traces[0].iloc[-1]
    c_leak = P["piston_leakage_m3_s_pa"] + P["leakage_piston_m3_s_pa"]
    q = c_leak * (end.p1_pa - end.p2_pa)
    gain = P["orifice_discharge_coefficient"] * P["spool_port_width_m"] * np.sqrt(2.0 / P["oil_density_kg_m3"])
    x = q / (gain * np.sqrt(P["supply_pressure_pa"] - end.p1_pa))
    # At rest the spool balances K (x + x0 + r y) = P_sec A + F_flow, and the steady flow force of the two
    # open edges (P->A, B->T) is a spring k_f x with k_f = 2 Cd Cv w cos(69 deg) (dp_PA + dp_BT) (Merritt
    # sec. 5.4), so x + r y is no longer constant: the valve droops by x (K + k_f) / (K r). The spool's
    # own friction (1 N) may hold it anywhere within +-F / (K r) = 0.24 mm of that, 7 % of the droop.
    k_f = (2.0 * P["orifice_discharge_coefficient"] * P["flow_force_velocity_coefficient"] * P["spool_port_width_m"]
           * np.cos(np.radians(P["flow_force_jet_angle_deg"])) * (P["supply_pressure_pa"] - end.p1_pa + end.p2_pa))
    k = P["spool_spring_rate_n_m"]
    droop_by_hand = x * (k + k_f) / (k * P["feedback_ratio"])
    droop = healthy.metrics.iloc[0].final_position_m - leaky.metrics.iloc[0].final_position_m
    assert droop > 0.01 * STROKE  # a droop worth checking
    assert droop == pytest.approx(droop_by_hand, rel=0.10)


def test_ih_zero_drift_moves_the_valve_by_the_pilot_force_over_the_feedback_spring():
    """Decalibration of the I/H alone (LVDT and span rows zeroed): the zero drift dp raises the pilot force by
    dp A, and the mechanical feedback balances it with K r dy (seed 000 eq. 1 at rest), so the valve moves by
    dy = dp A / (K r) = 5.0 mm at the 30 kPa drift, within the spool's friction band +-Fs / (K r) = 0.24 mm."""
    ih_only = {"decal_lvdt_offset_m": 0.0, "decal_ih_span_fraction": 0.0}
    healthy = sims.simulate("st_lp", "hold", overrides=ih_only).metrics.iloc[0]
    drifted = sims.simulate("st_lp", "hold", overrides={**ih_only, "fault_decalibration_severity": 1.0}).metrics.iloc[0]
    k, r = P["spool_spring_rate_n_m"], P["feedback_ratio"]
    by_hand = P["decal_ih_zero_pa"] * P["spool_pilot_area_m2"] / (k * r)
    band = P["friction_breakaway_spool_n"] / (k * r)
    assert drifted.final_position_m - healthy.final_position_m == pytest.approx(by_hand, abs=2.0 * band)
    assert drifted.final_measured_position_m - drifted.final_position_m == pytest.approx(0.0, abs=1e-12)


# --- friction that sticks (elasto-plastic, sims.components.friction) -------------------------------------
K_SPOOL = P["spool_spring_rate_n_m"]
RATIO = P["feedback_ratio"]
PILOT_AREA = P["spool_pilot_area_m2"]
IH_SPAN_PA = P["ih_pressure_at_20ma_pa"] - P["ih_pressure_at_4ma_pa"]


def test_a_stuck_spool_holds_the_valve_through_the_step():
    """Spool sticking at severity 1 (break-away 1 + 150 N): the 20 -> 60 % step changes the pilot force by
    A dp = 7.07e-4 m^2 x 0.4 x 3 bar = 85 N, inside the stuck spool's elastic range beta Fs = 0.8 x 151 N,
    so the spool does not move and the valve stays within 0.5 % of stroke of where it was for the whole
    step (the reviewer's regularised friction crept to 92 % of stroke). The healthy valve follows the step."""
    pilot_span = PILOT_AREA * 0.4 * IH_SPAN_PA
    breakaway = P["friction_breakaway_spool_n"] + P["spool_sticking_force_n"]
    assert pilot_span < P["friction_elastic_fraction"] * breakaway  # the hand reason it must stick
    stuck = sims.simulate("st_lp", "step", overrides={"fault_spool_sticking_severity": 1.0}, sample_rate_hz=1000.0)
    tr = stuck.traces[0]
    t, y = tr.time_s.to_numpy(), tr.position_m.to_numpy()
    at_step = y[np.searchsorted(t, 1.0)]
    assert np.max(np.abs(y[t >= 1.0] - at_step)) < 0.005 * STROKE
    healthy = sims.simulate("st_lp", "step").metrics.iloc[0]
    assert healthy.final_position_m == pytest.approx(0.6 * STROKE, abs=0.01 * STROKE)


def hold_errors(result):
    """Position error at the end of each hold of consecutive_ramps [m]: (0.9, from below), (0.1, from above),
    (0.6, from below), (0.3, from above); the hold ends from the profile's segments (1 + 4 + 2, +4 + 2, ...)."""
    tr = result.traces[0]
    t, y = tr.time_s.to_numpy(), tr.position_m.to_numpy()
    ends = ((7.0, 0.9), (13.0, 0.1), (16.5, 0.6), (20.0, 0.3))
    return np.array([y[np.searchsorted(t, te) - 1] - level * STROKE for te, level in ends])


@pytest.mark.parametrize("contamination", [0.0, 1.0])
def test_spool_friction_sets_the_hold_hysteresis(contamination):
    """A mechanically fed-back spool stops where its spring force is within its friction of the pilot force:
    |P A - K (x0 + r y)| <= Fs, so a hold ends within +-Fs / (K r) of the demand, the band edge reached on
    the side the valve came from or the other (seed 000 eq. 1 at rest). Fs is the spool's break-away
    friction raised by contamination (x contamination_breakaway_factor at severity 1): +-0.24 mm healthy
    (1 N), +-2.36 mm = 4.7 % of stroke contaminated (10 N), the reviewer's figure. Every hold lies in the band
    and the largest reaches its edge, within 20 %."""
    fs = P["friction_breakaway_spool_n"] * (1.0 + contamination * (P["contamination_breakaway_factor"] - 1.0))
    band = fs / (K_SPOOL * RATIO)
    run = sims.simulate("st_lp", "consecutive_ramps", overrides={"fault_contamination_friction_severity": contamination},
                        sample_rate_hz=1000.0)
    errors = hold_errors(run)
    assert np.all(np.abs(errors) <= 1.2 * band)
    assert np.max(np.abs(errors)) == pytest.approx(band, rel=0.2)


def orifice_drop(flow, gain, transition_pa):
    """Pressure drop of sims.components.orifice's law Q = K dp / (dp^2 + dp_t^2)^(1/4) for a flow, inverted
    in closed form: dp^4 = (Q/K)^4 (dp^2 + dp_t^2), a quadratic in dp^2 (turbulent Merritt eq. 2-54 above
    dp_t, laminar below)."""
    q4 = (flow / gain) ** 4
    return np.sqrt(0.5 * (q4 + np.sqrt(q4 * q4 + 4.0 * q4 * transition_pa ** 2)))


def trip_closure_by_hand(spring_scale: float, y_closed: float) -> float:
    """Trip from 80 % to the 1 %-steam position, quasi-static (inertia, oil compliance and the spool and I/H
    lags left out): the spool is at full closing opening at once (p_sec -> 0), the dump area and the supply
    ramp linearly over the profile's 50 ms, and at each instant the rod speed v balances
        W + S(y) - Fc - c v + p2 A2 - p1 A1 = 0,
    p1 the drop that drives A1 v out through dump + A->T, p2 = p_s - the drop that feeds A2 v in through P->B
    (held at the cavitation floor when that is lower). W the weight at the rod (seed 000 eq. 2), S the
    closing spring through the lever. Euler in time (0.1 ms), bisection for v."""
    rho, cd = P["oil_density_kg_m3"], P["orifice_discharge_coefficient"]
    d, dr = P["piston_diameter_m"], P["rod_diameter_m"]
    a1, a2 = np.pi / 4 * d * d, np.pi / 4 * (d * d - dr * dr)
    a, b, c = P["lever_rod_arm_m"], P["lever_valve_arm_m"], P["lever_cog_arm_m"]
    weight = P["gravity_m_s2"] * (P["rod_mass_kg"] + P["lever_mass_kg"] * c / a + P["guide_mass_kg"] * b / a)
    edge = P["spool_port_width_m"] * P["spool_max_opening_m"]
    gain = cd * np.sqrt(2.0 / rho)
    dp_t = P["orifice_transition_pressure_pa"]
    dump_s, dt = 0.05, 1e-4
    y, t = 0.8 * STROKE, 0.0
    while y > y_closed:
        k = min((t + 0.5 * dt) / dump_s, 1.0)
        k_out, k_in = gain * (P["trip_dump_area_m2"] * k + edge), gain * edge
        supply = P["supply_pressure_pa"] * (1.0 - k)
        spring = spring_scale * (P["closing_spring_preload_n"] + P["closing_spring_rate_n_m"] * y * b / a) * b / a

        def residual(v):
            p1 = orifice_drop(a1 * v, k_out, dp_t)
            p2 = max(supply - orifice_drop(a2 * v, k_in, dp_t), P["cavitation_pressure_pa"])
            return weight + spring - P["friction_coulomb_rod_n"] - P["cylinder_damping_n_s_m"] * v + p2 * a2 - p1 * a1

        lo, hi = 0.0, 5.0
        for _ in range(50):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if residual(mid) > 0.0 else (lo, mid)
        y -= lo * dt
        t += dt
    return t


@pytest.mark.parametrize("spring_loss", [0.0, 0.5, 1.0])
def test_trip_closure_of_the_weaker_spring_by_hand(spring_loss):
    """Spring loss scales the closing spring's rate and preload by (1 - severity): the trip's time to 1 % steam
    against the quasi-static hand model, within 10 % (no spring: the weight alone closes it, in 0.67 s by hand)."""
    n = P["shutter_count"]
    y_closed = (1.0 - np.sqrt(1.0 - 0.01 * n)) * P["shutter_span_m"] * P["lever_rod_arm_m"] / P["lever_valve_arm_m"]
    m = sims.simulate("st_lp", "trip", overrides={"fault_spring_loss_severity": spring_loss}).metrics.iloc[0]
    by_hand = trip_closure_by_hand(1.0 - spring_loss, y_closed)
    assert m.trip_flow_closure_time_s == pytest.approx(by_hand, rel=0.10)  # both from the trip command


# --- independence from numerics ---------------------------------------------------------------------------
SIGNATURE_RUNS = {  # every signature test's run: profile, overrides
    "spool_sticking": ("step", {"fault_spool_sticking_severity": 1.0}),
    "contamination": ("consecutive_ramps", {"fault_contamination_friction_severity": 1.0}),
    "spring_loss": ("trip", {"fault_spring_loss_severity": 1.0}),
    "leakage": ("hold", {"fault_leakage_severity": 1.0, "leakage_spool_wear_factor": 1.0}),
    "lvdt_drift": ("hold", {"fault_decalibration_severity": 1.0, "decal_ih_zero_pa": 0.0, "decal_ih_span_fraction": 0.0}),
    "oil_loss": ("oil_loss", {"fault_spring_loss_severity": 1.0}),
    "trip_dump_failure": ("trip", {"fault_trip_dump_failure_severity": 1.0}),
    "ih_nozzle_fouling": ("step", {"fault_ih_nozzle_fouling_severity": 1.0}),
    "ih_zero_drift": ("hold", {"fault_decalibration_severity": 1.0, "decal_lvdt_offset_m": 0.0, "decal_ih_span_fraction": 0.0}),
    "air_entrainment": ("trip", {"fault_air_entrainment_severity": 1.0}),
}


@pytest.mark.parametrize("case", sorted(SIGNATURE_RUNS))
def test_signatures_do_not_depend_on_numerics(case):
    """Each signature run again with the tolerance tightened 100x and the friction's one regularisation (the
    loading velocity eps) divided by 10: the valve position moves by < 0.1 % of stroke at every sample."""
    profile, overrides = SIGNATURE_RUNS[case]
    eps = P["friction_loading_velocity_m_s"]

    def positions(rtol=None, **extra):
        run = sims.simulate("st_lp", profile, overrides={**overrides, **extra}, rtol=rtol, atol=rtol, sample_rate_hz=1000.0)
        assert run.metrics.status.iloc[0] == "ok"
        return run.traces[0].position_m.to_numpy()

    base = positions()
    tight = positions(rtol=5e-8)
    smooth = positions(friction_loading_velocity_m_s=eps / 10.0)
    assert np.max(np.abs(tight - base)) < 1e-3 * STROKE
    assert np.max(np.abs(smooth - base)) < 1e-3 * STROKE
