"""Right-hand side of ``camless``: the engine and its hydraulic valve actuators as one ODE system.

States of one variant (SI units, gauge pressures)::

    engine      theta [rad] crank angle (cylinder 1's cycle angle = theta, unwrapped), omega [rad/s]
    actuator a  spool [m] directional-valve spool (+ opens P->1, 2->T), p1 [Pa] opening chamber,
                p2 [Pa] closing chamber, x [m] valve lift (0 = seated, + into the cylinder), v [m/s]

Eight actuators, a = 2 c + k: cylinder c = 0 ... 3 (cylinders 1 ... 4), k = 0 intake, 1 exhaust.
Cylinders beyond ``cylinder_count`` carry no gas torque and their valves stay
commanded closed (they are computed anyway: every lane does the same work).

The engine does not depend on the valves (the supply is an external
constant-pressure source, so driving the valves costs the crankshaft
nothing, and Table 1 prescribes the cylinder pressure), the valves depend on
the engine (crank angle and speed for the activation, cylinder pressure for
the gas force on the valve head). The kernel exploits that cascade.

Buffer layout. A variant's own rows (parameters, derived engine values,
engine states, engine metric slots) are read as ``blk[vo + row * vs]``; each
actuator has its own rows (a copy of every parameter it reads, its states,
the engine inputs it needs, its metric slots) read as ``blk[ao + row * as_]``.
The kernel uses vs = 16 lanes and as_ = 8 x 16 (all actuators of 16 variants
side by side, one SIMD loop over 128 actuator lanes); the reference solver a
single variant with vs = 1 and as_ = 8. Both integrate the very same functions.
"""
import math

from ...components._jit import jit
from ...components.chamber import cavitation_floor_rate, chamber_pressure_rate
from ...components.cylinder import chamber_volumes, end_stop_force, piston_areas, pressure_force
from ...components.friction import friction_force
from ...components.ih_converter import first_order_lag_rate
from ...components.orifice import orifice_flow_gain
from ...components.spool_valve import four_way_valve_flows
from ...components.spring import preloaded_spring_force
from ...parameters import model_table
from ...faults import fault_level, inverse_ramp_fixed_step
from .engine import (
    FIRING_PHASE_DEG, FIRING_RANK, TABLE1_CRANK_DEG, piston_drop, piston_force, pressure_at_angle, sin_cos, slider_crank_torque,
    table_column, wrap_cycle_deg, wrap_positive_deg,
)

TABLE = model_table(__package__)  # parameters.csv beside this file
IX = TABLE.index
N_PARAMS = len(TABLE)
N_CYL = 4
N_ACT = 8
DEG = 180.0 / math.pi

ENGINE_STATE_NAMES = ("crank_angle_rad", "engine_speed_rad_s")
ACTUATOR_STATE_NAMES = ("spool_m", "p1_pa", "p2_pa", "lift_m", "velocity_m_s")
N_ENGINE_STATES = 2
N_ACT_STATES = 5
VALVE_NAMES = tuple(f"{kind}{c + 1}" for c in range(N_CYL) for kind in ("intake", "exhaust"))
STATE_NAMES = ENGINE_STATE_NAMES + tuple(f"{v}_{s}" for v in VALVE_NAMES for s in ACTUATOR_STATE_NAMES)
N_STATES = len(STATE_NAMES)

# --- variant rows (after the N_PARAMS parameter rows) -----------------------------------------------
V_COLUMN = N_PARAMS            # 8 Table 1 pressures at this throttle [Pa]
V_SLOPE = V_COLUMN + 8         # 7 slopes between them [Pa/deg]
V_ACTIVE = V_SLOPE + 7         # 4 cylinder-active flags
V_INV_J = V_ACTIVE + 4
V_DRAG = V_INV_J + 1           # cylinder_count x friction per cylinder [N m s/rad]
V_LOAD = V_DRAG + 1            # cylinder_count x load per cylinder [N m]
V_RATIO = V_LOAD + 1           # S / l
V_INV_RAMP_DC = V_RATIO + 1    # decalibration ramp reciprocal
V_THETA = V_INV_RAMP_DC + 1    # engine states
V_OMEGA = V_THETA + 1
V_THETA_PREV = V_OMEGA + 1     # crank angle at the start of the step (metrics interpolate in it)
V_ACC = V_THETA_PREV + 1       # engine metric slots
(EA_SUM_RPM, EA_N, EA_CYCLE, EA_CYCLE_T0, EA_CYC_MIN, EA_CYC_MAX, EA_RIPPLE, EA_FAILED, EA_MEASURED_CYCLES) = range(9)
N_ENGINE_ACC = 9
NV_ROWS = V_ACC + N_ENGINE_ACC

# --- actuator rows ---------------------------------------------------------------------------------
ACT_PARAM_NAMES = (
    "supply", "tank", "gain", "travel", "overlap", "inv_tau", "clearance", "dp_t", "area1", "area2", "stroke",
    "v01", "v02", "beta", "leak", "inv_mass", "damping", "coulomb", "breakaway", "inv_vs", "inv_vreg",
    "spring_rate", "preload", "seat_k", "seat_c", "head_area", "open_deg", "close_deg", "open_lead_deg",
    "close_lead_deg", "active", "p_cav", "cav_rate",
    "cf_sev", "cf_onset", "cf_inv_ramp", "cf_friction", "cf_slowdown",
    "ss_sev", "ss_onset", "ss_inv_ramp", "ss_band", "ss_jam",
    "sl_sev", "sl_onset", "sl_inv_ramp",
    "lk_sev", "lk_onset", "lk_inv_ramp", "lk_leak",
    "clearance_piston", "is_exhaust",
)
A = {name: i for i, name in enumerate(ACT_PARAM_NAMES)}
(AP_SUPPLY, AP_TANK, AP_GAIN, AP_TRAVEL, AP_OVERLAP, AP_INV_TAU, AP_CLEAR, AP_DPT, AP_A1, AP_A2, AP_STROKE,
 AP_V01, AP_V02, AP_BETA, AP_LEAK, AP_INV_M, AP_B, AP_FC, AP_FS, AP_INV_VS, AP_INV_VREG,
 AP_K, AP_F0, AP_SEAT_K, AP_SEAT_C, AP_HEAD, AP_OPEN, AP_CLOSE, AP_OPEN_LEAD, AP_CLOSE_LEAD, AP_ACTIVE,
 AP_PCAV, AP_CAV_RATE,
 AP_CF_SEV, AP_CF_ONSET, AP_CF_INV_RAMP, AP_CF_FRICTION, AP_CF_SLOW,
 AP_SS_SEV, AP_SS_ONSET, AP_SS_INV_RAMP, AP_SS_BAND, AP_SS_JAM,
 AP_SL_SEV, AP_SL_ONSET, AP_SL_INV_RAMP,
 AP_LK_SEV, AP_LK_ONSET, AP_LK_INV_RAMP, AP_LK_LEAK,
 AP_PISTON_CLEARANCE, AP_IS_EXHAUST) = range(len(ACT_PARAM_NAMES))
A_STATE = len(ACT_PARAM_NAMES)          # 5 actuator states
A_IN = A_STATE + N_ACT_STATES           # engine inputs: (measured cycle angle [deg], omega, cylinder pressure) x 2 stages
A_ACC = A_IN + 6                        # actuator metric slots
(AA_X_PREV, AA_V_PREV, AA_ANGLE_PREV, AA_CMD_PREV, AA_PEAK, AA_WINDOW, AA_OPENED, AA_CLOSED, AA_LIFT_MIN,
 AA_OPEN_ERR, AA_CLOSE_ERR, AA_SEAT_V, AA_INTERF, AA_POS_SINCE, AA_POS_ALARM, AA_PRS_SINCE, AA_PRS_ALARM,
 AA_CMD_T) = range(18)
N_ACT_ACC = 18
NA_ROWS = A_ACC + N_ACT_ACC

# Outputs of one variant at one instant (traces). The first six use the names of the measured-data format
# (sims/traces.py), for valve intake1.
OUTPUT_NAMES = (
    ("lvdt_position_m", "position_m", "p1_pa", "p2_pa", "force_n", "p_supply_pa",
     "crank_angle_deg", "engine_speed_rpm", "engine_torque_nm")
    + tuple(f"cylinder{c + 1}_{q}" for c in range(N_CYL) for q in ("pressure_pa", "force_n", "torque_nm", "piston_drop_m"))
    + tuple(f"{v}_{q}" for v in VALVE_NAMES for q in ("lift_m", "actuator_force_n", "gas_force_n", "p1_pa", "p2_pa",
                                                         "spool_m", "command"))
)
N_OUTPUTS = len(OUTPUT_NAMES)
N_VALVE_OUT = 7
OUT_VALVE0 = 9 + 4 * N_CYL


@jit
def derive(blk, vo, vs, ao0, a_step, as_, throttle, load_per_cylinder_nm, table_pa):
    """Fill a variant's derived rows and its eight actuators' parameter rows (actuator a at ao0 + a * a_step)."""
    def p(i):
        return blk[vo + i * vs]
    col = table_column(throttle, table_pa)
    for i in range(8):
        blk[vo + (V_COLUMN + i) * vs] = col[i]
    for i in range(7):
        blk[vo + (V_SLOPE + i) * vs] = (col[i + 1] - col[i]) / (TABLE1_CRANK_DEG[i + 1] - TABLE1_CRANK_DEG[i])
    n_cyl = p(IX.cylinder_count)
    for c in range(N_CYL):
        blk[vo + (V_ACTIVE + c) * vs] = 1.0 if FIRING_RANK[c] < n_cyl - 0.5 else 0.0
    n_active = 0.0
    for c in range(N_CYL):
        n_active += blk[vo + (V_ACTIVE + c) * vs]
    blk[vo + V_INV_J * vs] = 1.0 / p(IX.crank_inertia_kg_m2)
    blk[vo + V_DRAG * vs] = n_active * p(IX.friction_per_cylinder_n_m_s)
    blk[vo + V_LOAD * vs] = n_active * load_per_cylinder_nm
    blk[vo + V_RATIO * vs] = p(IX.crank_radius_m) / p(IX.conrod_length_m)
    blk[vo + V_INV_RAMP_DC * vs] = inverse_ramp_fixed_step(p(IX.fault_decalibration_ramp_s))

    a1, a2, _rod = piston_areas(p(IX.actuator_bore_m), p(IX.actuator_rod_diameter_m))
    travel = p(IX.spool_travel_m)
    gain = orifice_flow_gain(p(IX.orifice_discharge_coefficient), p(IX.valve_orifice_area_m2) / travel, p(IX.oil_density_kg_m3))
    for a in range(N_ACT):
        c = a // 2
        exhaust = a % 2
        ao = ao0 + a * a_step
        blk[ao + AP_SUPPLY * as_] = p(IX.supply_pressure_pa)
        blk[ao + AP_TANK * as_] = p(IX.tank_pressure_pa)
        blk[ao + AP_GAIN * as_] = gain
        blk[ao + AP_TRAVEL * as_] = travel
        blk[ao + AP_OVERLAP * as_] = p(IX.spool_overlap_m)
        blk[ao + AP_INV_TAU * as_] = 1.0 / p(IX.spool_time_constant_s)
        blk[ao + AP_CLEAR * as_] = p(IX.spool_clearance_conductance_m3_s_pa)
        blk[ao + AP_DPT * as_] = p(IX.orifice_transition_pressure_pa)
        blk[ao + AP_A1 * as_] = a1
        blk[ao + AP_A2 * as_] = a2
        blk[ao + AP_STROKE * as_] = p(IX.stroke_m)
        blk[ao + AP_V01 * as_] = p(IX.dead_volume_1_m3)
        blk[ao + AP_V02 * as_] = p(IX.dead_volume_2_m3)
        blk[ao + AP_BETA * as_] = p(IX.bulk_modulus_pa)
        blk[ao + AP_LEAK * as_] = p(IX.piston_leakage_m3_s_pa)
        blk[ao + AP_INV_M * as_] = 1.0 / p(IX.moving_mass_kg)
        blk[ao + AP_B * as_] = p(IX.valve_damping_n_s_m)
        blk[ao + AP_FC * as_] = p(IX.friction_coulomb_n)
        blk[ao + AP_FS * as_] = p(IX.friction_breakaway_n)
        blk[ao + AP_INV_VS * as_] = 1.0 / p(IX.friction_stribeck_velocity_m_s)
        blk[ao + AP_INV_VREG * as_] = 1.0 / p(IX.friction_smoothing_velocity_m_s)
        blk[ao + AP_K * as_] = p(IX.spring_rate_n_m)
        blk[ao + AP_F0 * as_] = p(IX.spring_preload_n)
        blk[ao + AP_SEAT_K * as_] = p(IX.seat_stiffness_n_m)
        blk[ao + AP_SEAT_C * as_] = p(IX.seat_damping_n_s_m)
        head = p(IX.exhaust_valve_head_diameter_m) if exhaust else p(IX.intake_valve_head_diameter_m)
        blk[ao + AP_HEAD * as_] = 0.25 * math.pi * head * head
        blk[ao + AP_OPEN * as_] = p(IX.exhaust_open_deg) if exhaust else p(IX.intake_open_deg)
        blk[ao + AP_CLOSE * as_] = p(IX.exhaust_close_deg) if exhaust else p(IX.intake_close_deg)
        blk[ao + AP_OPEN_LEAD * as_] = p(IX.open_lead_s)
        blk[ao + AP_CLOSE_LEAD * as_] = p(IX.close_lead_s)
        blk[ao + AP_ACTIVE * as_] = blk[vo + (V_ACTIVE + c) * vs]
        blk[ao + AP_PCAV * as_] = p(IX.cavitation_pressure_pa)
        blk[ao + AP_CAV_RATE * as_] = p(IX.cavitation_rate_1_s)
        blk[ao + AP_CF_SEV * as_] = p(IX.fault_contamination_friction_severity)
        blk[ao + AP_CF_ONSET * as_] = p(IX.fault_contamination_friction_onset_s)
        blk[ao + AP_CF_INV_RAMP * as_] = inverse_ramp_fixed_step(p(IX.fault_contamination_friction_ramp_s))
        blk[ao + AP_CF_FRICTION * as_] = p(IX.contamination_friction_factor)
        blk[ao + AP_CF_SLOW * as_] = p(IX.contamination_spool_slowdown_factor)
        blk[ao + AP_SS_SEV * as_] = p(IX.fault_spool_sticking_severity)
        blk[ao + AP_SS_ONSET * as_] = p(IX.fault_spool_sticking_onset_s)
        blk[ao + AP_SS_INV_RAMP * as_] = inverse_ramp_fixed_step(p(IX.fault_spool_sticking_ramp_s))
        blk[ao + AP_SS_BAND * as_] = p(IX.spool_sticking_band_fraction) * travel
        blk[ao + AP_SS_JAM * as_] = p(IX.fault_spool_sticking_jam)
        blk[ao + AP_SL_SEV * as_] = p(IX.fault_spring_loss_severity)
        blk[ao + AP_SL_ONSET * as_] = p(IX.fault_spring_loss_onset_s)
        blk[ao + AP_SL_INV_RAMP * as_] = inverse_ramp_fixed_step(p(IX.fault_spring_loss_ramp_s))
        blk[ao + AP_LK_SEV * as_] = p(IX.fault_leakage_severity)
        blk[ao + AP_LK_ONSET * as_] = p(IX.fault_leakage_onset_s)
        blk[ao + AP_LK_INV_RAMP * as_] = inverse_ramp_fixed_step(p(IX.fault_leakage_ramp_s))
        blk[ao + AP_LK_LEAK * as_] = p(IX.leakage_piston_m3_s_pa)
        blk[ao + AP_PISTON_CLEARANCE * as_] = p(IX.valve_piston_clearance_m)
        blk[ao + AP_IS_EXHAUST * as_] = float(exhaust)


# ---------------------------------------------------------------------------------------------------
# Engine
# ---------------------------------------------------------------------------------------------------
@jit
def cylinder_sin_cos(c, sin_t, cos_t):
    """(sin, cos) of cylinder c's angle from its firing TDC: phases 0/360 keep, 180/540 flip sign."""
    flip = 1.0 if (c == 0) | (c == 3) else -1.0
    return flip * sin_t, flip * cos_t


@jit
def cylinder_pressure_row(blk, vo, vs, cycle_deg):
    """Table 1 pressure [Pa] at a cycle angle, from the variant's throttle column."""
    def r(i):
        return blk[vo + i * vs]
    return pressure_at_angle(cycle_deg, r(V_COLUMN), r(V_COLUMN + 1), r(V_COLUMN + 2), r(V_COLUMN + 3),
                             r(V_COLUMN + 4), r(V_COLUMN + 5), r(V_COLUMN + 6), r(V_COLUMN + 7),
                             r(V_SLOPE), r(V_SLOPE + 1), r(V_SLOPE + 2), r(V_SLOPE + 3), r(V_SLOPE + 4),
                             r(V_SLOPE + 5), r(V_SLOPE + 6))


@jit
def engine_rhs(blk, vo, vs, theta, omega):
    """Crankshaft: J omega' = sum_c T_c - n (b omega + T_load) (seed 001 eqs. 1-2 per cylinder).

    Returns (f_theta, f_omega, j_omega, cycle angles (4) [deg], cylinder pressures (4) [Pa]).
    """
    def p(i):
        return blk[vo + i * vs]
    sin_t, cos_t = sin_cos(theta)
    theta_deg = theta * DEG
    bore = p(IX.bore_m)
    p_surr = p(IX.surroundings_pressure_pa)
    radius = p(IX.crank_radius_m)
    ratio = blk[vo + V_RATIO * vs]
    torque = 0.0
    a0 = wrap_cycle_deg(theta_deg - FIRING_PHASE_DEG[0])
    a1 = wrap_cycle_deg(theta_deg - FIRING_PHASE_DEG[1])
    a2 = wrap_cycle_deg(theta_deg - FIRING_PHASE_DEG[2])
    a3 = wrap_cycle_deg(theta_deg - FIRING_PHASE_DEG[3])
    pc0 = cylinder_pressure_row(blk, vo, vs, a0)
    pc1 = cylinder_pressure_row(blk, vo, vs, a1)
    pc2 = cylinder_pressure_row(blk, vo, vs, a2)
    pc3 = cylinder_pressure_row(blk, vo, vs, a3)
    # Cylinders 1 and 4 (phases 0, 360) see (sin, cos), cylinders 2 and 3 (540, 180) (-sin, -cos).
    torque += blk[vo + V_ACTIVE * vs] * slider_crank_torque(piston_force(bore, pc0, p_surr), radius, ratio, sin_t, cos_t)
    torque += blk[vo + (V_ACTIVE + 1) * vs] * slider_crank_torque(piston_force(bore, pc1, p_surr), radius, ratio, -sin_t, -cos_t)
    torque += blk[vo + (V_ACTIVE + 2) * vs] * slider_crank_torque(piston_force(bore, pc2, p_surr), radius, ratio, -sin_t, -cos_t)
    torque += blk[vo + (V_ACTIVE + 3) * vs] * slider_crank_torque(piston_force(bore, pc3, p_surr), radius, ratio, sin_t, cos_t)
    inv_j = blk[vo + V_INV_J * vs]
    drag = blk[vo + V_DRAG * vs]
    f_omega = (torque - drag * omega - blk[vo + V_LOAD * vs]) * inv_j
    return omega, f_omega, -drag * inv_j, (a0, a1, a2, a3), (pc0, pc1, pc2, pc3)


@jit
def crank_offset_deg(blk, vo, vs, t):
    """Crank-angle sensor error in effect at t [deg] (offset plus decalibration fault)."""
    def p(i):
        return blk[vo + i * vs]
    level = fault_level(t, p(IX.fault_decalibration_severity), p(IX.fault_decalibration_onset_s), blk[vo + V_INV_RAMP_DC * vs])
    return p(IX.crank_sensor_offset_deg) + level * p(IX.decal_crank_offset_deg)


# ---------------------------------------------------------------------------------------------------
# Valve actuator
# ---------------------------------------------------------------------------------------------------
@jit
def valve_command(blk, ao, as_, measured_cycle_deg, omega):
    """Open-loop activation: 1 while the measured crank angle is inside the valve's switching window, else 0.

    The window runs from (target opening - open lead x speed) to (target
    closing - close lead x speed) along the cycle (wrapping at 720 degrees):
    the controller switches the directional valve early by the actuator's
    known delay at the measured speed. Inactive cylinders stay closed.
    """
    def q(i):
        return blk[ao + i * as_]
    omega_deg = omega * DEG
    start = q(AP_OPEN) - q(AP_OPEN_LEAD) * omega_deg
    stop = q(AP_CLOSE) - q(AP_CLOSE_LEAD) * omega_deg
    inside = wrap_positive_deg(measured_cycle_deg - start) < wrap_positive_deg(stop - start)
    return 1.0 if inside & (q(AP_ACTIVE) > 0.5) else 0.0


@jit
def actuator_rhs(blk, ao, as_, t, measured_cycle_deg, omega, cylinder_pressure_pa, s):
    """Time derivatives of one actuator's 5 states and the Jacobian part the integrator uses.

    Directional valve: the spool follows its solenoid command (+travel = open,
    -travel = close) as a first-order lag (the valve's response time); a
    sticking spool stops ``band`` short of its end position (dead zone), a
    jammed one is frozen. Flows: ``four_way_valve_flows`` with the physically
    right routing, supply to the pressurised chamber and the other chamber
    to tank, swapped by the spool (seed 001 eqs. 6-7 as printed take both
    Q1 and Q2 from the supply, P_s - P_1 and P_s - P_2, which would fill both
    chambers at once; the routing here is the 4/3 valve of the seed's Fig. 2
    text). Chambers: seed 001 eqs. 4-5 in rate form with volumes that change
    with lift and the cross-piston leakage C (p1 - p2). Valve: seed 001 eq. 3,
    m x'' + b x' + k x + F_spring = p1 A1 - p2 A2, plus seal friction, the
    cylinder gas force on the valve head (closing, the full cylinder
    pressure on the head area: an upper bound once the valve is open), the
    seat at x = 0 and the actuator's stop at x = stroke.

    Returns (f, j, c): f, j 5-tuples (j = diagonal of the Jacobian, clamped
    <= 0), c = (df_p1/dv, df_p2/dv, df_v/dp1, df_v/dp2, df_v/dx) for the
    pressure-velocity-position arrowhead block.
    """
    def q(i):
        return blk[ao + i * as_]
    xs, p1, p2, x, v = s

    s_cf = fault_level(t, q(AP_CF_SEV), q(AP_CF_ONSET), q(AP_CF_INV_RAMP))
    s_ss = fault_level(t, q(AP_SS_SEV), q(AP_SS_ONSET), q(AP_SS_INV_RAMP))
    s_sl = fault_level(t, q(AP_SL_SEV), q(AP_SL_ONSET), q(AP_SL_INV_RAMP))
    s_lk = fault_level(t, q(AP_LK_SEV), q(AP_LK_ONSET), q(AP_LK_INV_RAMP))
    jammed = 1.0 if (q(AP_SS_JAM) > 0.5) & (q(AP_SS_SEV) > 0.0) & (t >= q(AP_SS_ONSET)) else 0.0

    # --- directional valve spool ------------------------------------------------------------------
    travel = q(AP_TRAVEL)
    command = valve_command(blk, ao, as_, measured_cycle_deg, omega)
    target = travel * (2.0 * command - 1.0)
    inv_tau = q(AP_INV_TAU) / (1.0 + s_cf * (q(AP_CF_SLOW) - 1.0))
    band = s_ss * q(AP_SS_BAND)
    error = target - xs
    excess = error - min(max(error, -band), band)  # dead zone of the sticking spool
    moving = 1.0 if abs(error) > band else 0.0
    f_xs = (1.0 - jammed) * first_order_lag_rate(excess, 0.0, inv_tau)
    j_xs = -(1.0 - jammed) * moving * inv_tau

    # --- flows and chambers -----------------------------------------------------------------------
    p_s = q(AP_SUPPLY)
    p_t = q(AP_TANK)
    q1, q2, _qs, dq1, dq2, _d1s, _d2s = four_way_valve_flows(
        xs, p_s, p_t, p1, p2, q(AP_GAIN), q(AP_OVERLAP), travel, q(AP_CLEAR), q(AP_DPT))
    a1 = q(AP_A1)
    a2 = q(AP_A2)
    stroke = q(AP_STROKE)
    v1, v2 = chamber_volumes(x, stroke, a1, a2, q(AP_V01), q(AP_V02))
    beta = q(AP_BETA)
    c_leak = q(AP_LEAK) + s_lk * q(AP_LK_LEAK)
    q_leak = c_leak * (p1 - p2)
    cav1, dcav1 = cavitation_floor_rate(p1, q(AP_PCAV), q(AP_CAV_RATE))
    cav2, dcav2 = cavitation_floor_rate(p2, q(AP_PCAV), q(AP_CAV_RATE))
    stiff1 = chamber_pressure_rate(beta, v1, 1.0)
    stiff2 = chamber_pressure_rate(beta, v2, 1.0)
    f_p1 = stiff1 * (q1 - q_leak - a1 * v) + cav1
    f_p2 = stiff2 * (q2 + q_leak + a2 * v) + cav2
    j_p1 = stiff1 * (dq1 - c_leak) + dcav1
    j_p2 = stiff2 * (dq2 - c_leak) + dcav2

    # --- valve and actuator piston (seed 001 eq. 3) ---------------------------------------------------
    gain_f = 1.0 + s_cf * (q(AP_CF_FRICTION) - 1.0)
    fr, dfr = friction_force(v, q(AP_FC) * gain_f, q(AP_FS) * gain_f, q(AP_INV_VS), q(AP_B), q(AP_INV_VREG))
    rate = q(AP_K) * (1.0 - s_sl)
    spring = preloaded_spring_force(x, rate, q(AP_F0) * (1.0 - s_sl))
    gas = cylinder_pressure_pa * q(AP_HEAD)
    seat_k = q(AP_SEAT_K)
    stop, dstop = end_stop_force(x, v, 0.0, stroke, seat_k, q(AP_SEAT_C))
    contact = 1.0 if (x < 0.0) | (x > stroke) else 0.0
    inv_m = q(AP_INV_M)
    f_v = (pressure_force(p1, p2, a1, a2) - spring - gas - fr + stop) * inv_m
    j_v = (dstop - dfr) * inv_m

    f = (f_xs, f_p1, f_p2, v, f_v)
    j = (j_xs, min(j_p1, 0.0), min(j_p2, 0.0), 0.0, min(j_v, 0.0))
    c = (-stiff1 * a1, stiff2 * a2, a1 * inv_m, -a2 * inv_m, -(rate + contact * seat_k) * inv_m)
    return f, j, c


@jit
def actuator_forces(blk, ao, as_, cylinder_pressure_pa, s):
    """(actuator force p1 A1 - p2 A2 [N], gas force on the valve head [N]) for traces and plots."""
    xs, p1, p2, x, v = s
    return (pressure_force(p1, p2, blk[ao + AP_A1 * as_], blk[ao + AP_A2 * as_]),
            cylinder_pressure_pa * blk[ao + AP_HEAD * as_])


@jit
def actuator_initial_state(blk, ao, as_, command):
    """Start at rest in the commanded end position: open on the stop (p1 = p_s) or seated (p2 = p_s)."""
    p_s = blk[ao + AP_SUPPLY * as_]
    p_t = blk[ao + AP_TANK * as_]
    travel = blk[ao + AP_TRAVEL * as_]
    if command > 0.5:
        return (travel, p_s, p_t, blk[ao + AP_STROKE * as_], 0.0)
    return (-travel, p_t, p_s, 0.0, 0.0)


@jit
def actuator_sound(blk, ao, as_, s):
    """False if an actuator state is NaN/inf or outside physical bounds."""
    ok = True
    for k in range(N_ACT_STATES):
        if not math.isfinite(s[k]):
            ok = False
    # Far above any physical pressure: a retreating valve with a small outlet orifice can intensify p1
    # beyond the supply (spring and gas force over A1), so only a diverging state is caught here.
    limit_p = 5.0 * blk[ao + AP_SUPPLY * as_] + 5e8
    if abs(s[1]) > limit_p or abs(s[2]) > limit_p:
        ok = False
    if s[3] < -0.002 or s[3] > blk[ao + AP_STROKE * as_] + 0.002 or abs(s[0]) > 0.01:
        ok = False
    return ok


@jit
def engine_sound(theta, omega):
    return math.isfinite(theta) and math.isfinite(omega) and omega > 0.0 and omega < 2000.0


@jit
def cycle_angle_of(c, theta_deg):
    return wrap_cycle_deg(theta_deg - FIRING_PHASE_DEG[c])


@jit
def piston_drop_of(blk, vo, vs, c, sin_t, cos_t):
    s, co = cylinder_sin_cos(c, sin_t, cos_t)
    return piston_drop(blk[vo + IX.crank_radius_m * vs], blk[vo + IX.conrod_length_m * vs], s, co)
