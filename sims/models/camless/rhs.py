"""Right-hand side of ``camless``: the engine and one of its hydraulic valve actuators, one lane of the block loop.

States of one lane (SI units, gauge pressures)::

    engine      drift [rad]: crank angle theta minus theta0 + omega0 t (theta: cylinder 1's cycle angle,
                unwrapped; theta0, omega0: the profile's start), speed change [rad/s]: omega - omega0
    actuator    spool [m] directional-valve spool (+ opens P->1, 2->T), p1 [Pa] opening chamber,
                p2 [Pa] closing chamber, x [m] valve lift (0 = seated, + into the cylinder), v [m/s]

A variant is an engine with eight actuators, a = 2 c + k: cylinder c = 0 ... 3 (cylinders 1 ... 4),
k = 0 intake, 1 exhaust. Cylinders beyond ``cylinder_count`` carry no gas torque and their valves stay
commanded closed.

The engine does not depend on the valves (the supply is an external constant-pressure source, so
driving the valves costs the crankshaft nothing, and Table 1 prescribes the cylinder pressure); each
valve depends only on the engine (crank angle and speed for the activation, its cylinder's pressure for
the gas force on the valve head). So the 42-state system of a variant splits exactly into eight
7-state systems, one per actuator, each carrying its own copy of the engine's two states: one lane of
the shared block loop (sims.core.block_loop) is one (variant, actuator) pair. ``model.run_kernel``
expands the parameter matrix to eight lanes per variant (the actuator index and the operating point
are lane input rows after the table) and reduces the lanes' metrics to the variant's; the reference
(``model.solve_reference``) integrates the 42-state system of the variant with the same functions.

The valve command is switched by the (state) crank angle. The lane's rhs reads it from a latch row
(``D_LATCH``), constant over a step: the block loop's steps land just past each predicted switch
(``hooks.next_state_event``) and the latch takes the state's command at the end of every accepted
step (``hooks.extra_update``), so no step integrates across a switch. The reference evaluates the
command from the state inside the rhs (``valve_command``), the same function.

Buffer layout (``blk[lane + row * stride]``): the parameter table's rows, the lane inputs (``L_*``),
the engine's derived rows (``D_*``), the latch, then the actuator's rows (``AP_*`` from ``ACT0``: a
copy of every parameter the actuator reads, so its functions take an offset ``ao = lane + ACT0 *
stride`` and the stride).
"""
import math

from ...components._jit import jit
from ...components.chamber import cavitation_floor_rate, chamber_pressure_rate
from ...components.cylinder import chamber_volumes, piston_areas, pressure_force
from ...components.friction import friction_force
from ...components.ih_converter import first_order_lag_rate
from ...components.orifice import orifice_flow_gain
from ...components.spool_valve import four_way_valve_flows
from ...components.spring import preloaded_spring_force
from ...parameters import model_table
from ...faults import fault_level, fault_rows, inverse_ramp
from .engine import (
    FIRING_PHASE_DEG, FIRING_RANK, TABLE1_CRANK_DEG, TABLE1_PA, piston_drop, piston_force, pressure_at_angle, sin_cos,
    slider_crank_torque, table_column, wrap_cycle_deg, wrap_positive_deg,
)
TABLE = model_table(__package__)  # parameters.csv beside this file
IX = TABLE.index
N_TABLE = len(TABLE)
N_CYL = 4
N_ACT = 8
DEG = 180.0 / math.pi
RPM = 30.0 / math.pi

# The lane's states, a literal tuple (the kernel generator counts it).
# The crank angle and the speed are integrated as their deviations from the uniform rotation theta0 + omega0 t:
# the error control's relative tolerance then applies to small quantities, not to an angle that grows by 2 pi
# a revolution or to the whole speed (rtol x theta or x omega would let the valves' timing drift by several
# us over a test: measured 0.3 rpm and 0.14 % of stroke at rtol 5e-6 before this change).
STATE_NAMES = ("crank_angle_drift_rad", "engine_speed_change_rad_s", "spool_m", "p1_pa", "p2_pa", "lift_m", "velocity_m_s")
N_STATES = 7
N_ENGINE_STATES = 2
N_ACT_STATES = 5
VALVE_NAMES = tuple(f"{kind}{c + 1}" for c in range(N_CYL) for kind in ("intake", "exhaust"))
FAMILIES = tuple(TABLE.fault_families)

# --- lane input rows (after the table; written by model.run_kernel from the profile and the lane) --------
(L_THROTTLE, L_LOAD, L_OMEGA0, L_THETA0, L_ACTUATOR) = range(N_TABLE, N_TABLE + 5)
N_PARAMS = N_TABLE + 5

# --- derived rows -----------------------------------------------------------------------------------------
D_COLUMN = N_PARAMS            # 8 Table 1 pressures at this throttle [Pa]
D_SLOPE = D_COLUMN + 8         # 7 slopes between them [Pa/deg]
D_ACTIVE = D_SLOPE + 7         # 4 cylinder-active flags
D_INV_J = D_ACTIVE + 4
D_DRAG = D_INV_J + 1           # cylinder_count x friction per cylinder [N m s/rad]
D_LOAD = D_DRAG + 1            # cylinder_count x load per cylinder [N m]
D_RATIO = D_LOAD + 1           # S / l
D_INV_RAMP = D_RATIO + 1       # 1 / ramp of each fault family, in table order (sims.faults.fault_rows)
D_LATCH = D_INV_RAMP + len(FAMILIES)  # the valve command in effect (1 open, 0 closed), switched at step ends
D_CONTACT = D_LATCH + 1        # the contact in effect (-1 on the seat, 0 free, +1 on the stop), switched at step ends
D_ALPHA = D_CONTACT + 1        # engine acceleration [rad/s^2] at the last accepted step's end (event prediction)
D_ACCEL = D_ALPHA + 1          # valve acceleration [m/s^2] over the last accepted step (event prediction)
D_CYLINDER = D_ACCEL + 1       # this lane's cylinder index c = actuator // 2
ACT0 = D_CYLINDER + 1          # the actuator's rows (AP_*)
FR = fault_rows(IX, TABLE.fault_families, D_INV_RAMP)
K_DECAL = FAMILIES.index("decalibration")

# --- actuator rows (from ACT0) ------------------------------------------------------------------------------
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
(AP_SUPPLY, AP_TANK, AP_GAIN, AP_TRAVEL, AP_OVERLAP, AP_INV_TAU, AP_CLEAR, AP_DPT, AP_A1, AP_A2, AP_STROKE,
 AP_V01, AP_V02, AP_BETA, AP_LEAK, AP_INV_M, AP_B, AP_FC, AP_FS, AP_INV_VS, AP_INV_VREG,
 AP_K, AP_F0, AP_SEAT_K, AP_SEAT_C, AP_HEAD, AP_OPEN, AP_CLOSE, AP_OPEN_LEAD, AP_CLOSE_LEAD, AP_ACTIVE,
 AP_PCAV, AP_CAV_RATE,
 AP_CF_SEV, AP_CF_ONSET, AP_CF_INV_RAMP, AP_CF_FRICTION, AP_CF_SLOW,
 AP_SS_SEV, AP_SS_ONSET, AP_SS_INV_RAMP, AP_SS_BAND, AP_SS_JAM,
 AP_SL_SEV, AP_SL_ONSET, AP_SL_INV_RAMP,
 AP_LK_SEV, AP_LK_ONSET, AP_LK_INV_RAMP, AP_LK_LEAK,
 AP_PISTON_CLEARANCE, AP_IS_EXHAUST) = range(len(ACT_PARAM_NAMES))
N_DERIVED = ACT0 + len(ACT_PARAM_NAMES) - N_PARAMS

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
# A lane's outputs: the variant's first OUT_VALVE0 (engine, and the lane's own valve in the places of
# intake1's), its own valve's N_VALVE_OUT, and one slot the block loop writes its (unused) command channel to.
N_LANE_OUTPUTS = OUT_VALVE0 + N_VALVE_OUT + 1


@jit
def derive(blk, lane, stride):
    """Fill the lane's derived rows: the engine's, and its actuator's (``L_ACTUATOR``) parameter rows."""
    def p(i):
        return blk[lane + i * stride]

    def put(row, value):
        blk[lane + row * stride] = value
    col = table_column(p(L_THROTTLE), TABLE1_PA)
    for i in range(8):
        put(D_COLUMN + i, col[i])
    for i in range(7):
        put(D_SLOPE + i, (col[i + 1] - col[i]) / (TABLE1_CRANK_DEG[i + 1] - TABLE1_CRANK_DEG[i]))
    n_cyl = p(IX.cylinder_count)
    n_active = 0.0
    for c in range(N_CYL):
        active = 1.0 if FIRING_RANK[c] < n_cyl - 0.5 else 0.0
        put(D_ACTIVE + c, active)
        n_active += active
    put(D_INV_J, 1.0 / p(IX.crank_inertia_kg_m2))
    put(D_DRAG, n_active * p(IX.friction_per_cylinder_n_m_s))
    put(D_LOAD, n_active * p(L_LOAD))
    put(D_RATIO, p(IX.crank_radius_m) / p(IX.conrod_length_m))
    for k in range(len(FR)):
        put(D_INV_RAMP + k, inverse_ramp(p(FR[k][2])))
    put(D_LATCH, 0.0)
    put(D_CONTACT, 0.0)
    put(D_ALPHA, 0.0)
    put(D_ACCEL, 0.0)

    a = int(p(L_ACTUATOR) + 0.5)
    c = a // 2
    exhaust = a % 2
    put(D_CYLINDER, float(c))
    a1, a2, _rod = piston_areas(p(IX.actuator_bore_m), p(IX.actuator_rod_diameter_m))
    travel = p(IX.spool_travel_m)
    gain = orifice_flow_gain(p(IX.orifice_discharge_coefficient), p(IX.valve_orifice_area_m2) / travel, p(IX.oil_density_kg_m3))
    head = p(IX.exhaust_valve_head_diameter_m) if exhaust else p(IX.intake_valve_head_diameter_m)

    def act(row, value):
        put(ACT0 + row, value)
    act(AP_SUPPLY, p(IX.supply_pressure_pa))
    act(AP_TANK, p(IX.tank_pressure_pa))
    act(AP_GAIN, gain)
    act(AP_TRAVEL, travel)
    act(AP_OVERLAP, p(IX.spool_overlap_m))
    act(AP_INV_TAU, 1.0 / p(IX.spool_time_constant_s))
    act(AP_CLEAR, p(IX.spool_clearance_conductance_m3_s_pa))
    act(AP_DPT, p(IX.orifice_transition_pressure_pa))
    act(AP_A1, a1)
    act(AP_A2, a2)
    act(AP_STROKE, p(IX.stroke_m))
    act(AP_V01, p(IX.dead_volume_1_m3))
    act(AP_V02, p(IX.dead_volume_2_m3))
    act(AP_BETA, p(IX.bulk_modulus_pa))
    act(AP_LEAK, p(IX.piston_leakage_m3_s_pa))
    act(AP_INV_M, 1.0 / p(IX.moving_mass_kg))
    act(AP_B, p(IX.valve_damping_n_s_m))
    act(AP_FC, p(IX.friction_coulomb_n))
    act(AP_FS, p(IX.friction_breakaway_n))
    act(AP_INV_VS, 1.0 / p(IX.friction_stribeck_velocity_m_s))
    act(AP_INV_VREG, 1.0 / p(IX.friction_smoothing_velocity_m_s))
    act(AP_K, p(IX.spring_rate_n_m))
    act(AP_F0, p(IX.spring_preload_n))
    act(AP_SEAT_K, p(IX.seat_stiffness_n_m))
    act(AP_SEAT_C, p(IX.seat_damping_n_s_m))
    act(AP_HEAD, 0.25 * math.pi * head * head)
    act(AP_OPEN, p(IX.exhaust_open_deg) if exhaust else p(IX.intake_open_deg))
    act(AP_CLOSE, p(IX.exhaust_close_deg) if exhaust else p(IX.intake_close_deg))
    act(AP_OPEN_LEAD, p(IX.open_lead_s))
    act(AP_CLOSE_LEAD, p(IX.close_lead_s))
    act(AP_ACTIVE, p(D_ACTIVE + c))
    act(AP_PCAV, p(IX.cavitation_pressure_pa))
    act(AP_CAV_RATE, p(IX.cavitation_rate_1_s))
    act(AP_CF_SEV, p(IX.fault_contamination_friction_severity))
    act(AP_CF_ONSET, p(IX.fault_contamination_friction_onset_s))
    act(AP_CF_INV_RAMP, p(FR.contamination_friction[3]))
    act(AP_CF_FRICTION, p(IX.contamination_friction_factor))
    act(AP_CF_SLOW, p(IX.contamination_spool_slowdown_factor))
    act(AP_SS_SEV, p(IX.fault_spool_sticking_severity))
    act(AP_SS_ONSET, p(IX.fault_spool_sticking_onset_s))
    act(AP_SS_INV_RAMP, p(FR.spool_sticking[3]))
    act(AP_SS_BAND, p(IX.spool_sticking_band_fraction) * travel)
    act(AP_SS_JAM, p(IX.fault_spool_sticking_jam))
    act(AP_SL_SEV, p(IX.fault_spring_loss_severity))
    act(AP_SL_ONSET, p(IX.fault_spring_loss_onset_s))
    act(AP_SL_INV_RAMP, p(FR.spring_loss[3]))
    act(AP_LK_SEV, p(IX.fault_leakage_severity))
    act(AP_LK_ONSET, p(IX.fault_leakage_onset_s))
    act(AP_LK_INV_RAMP, p(FR.leakage[3]))
    act(AP_LK_LEAK, p(IX.leakage_piston_m3_s_pa))
    act(AP_PISTON_CLEARANCE, p(IX.valve_piston_clearance_m))
    act(AP_IS_EXHAUST, float(exhaust))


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
    return pressure_at_angle(cycle_deg, r(D_COLUMN), r(D_COLUMN + 1), r(D_COLUMN + 2), r(D_COLUMN + 3),
                             r(D_COLUMN + 4), r(D_COLUMN + 5), r(D_COLUMN + 6), r(D_COLUMN + 7),
                             r(D_SLOPE), r(D_SLOPE + 1), r(D_SLOPE + 2), r(D_SLOPE + 3), r(D_SLOPE + 4),
                             r(D_SLOPE + 5), r(D_SLOPE + 6))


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
    ratio = blk[vo + D_RATIO * vs]
    a0 = wrap_cycle_deg(theta_deg - FIRING_PHASE_DEG[0])
    a1 = wrap_cycle_deg(theta_deg - FIRING_PHASE_DEG[1])
    a2 = wrap_cycle_deg(theta_deg - FIRING_PHASE_DEG[2])
    a3 = wrap_cycle_deg(theta_deg - FIRING_PHASE_DEG[3])
    pc0 = cylinder_pressure_row(blk, vo, vs, a0)
    pc1 = cylinder_pressure_row(blk, vo, vs, a1)
    pc2 = cylinder_pressure_row(blk, vo, vs, a2)
    pc3 = cylinder_pressure_row(blk, vo, vs, a3)
    # Cylinders 1 and 4 (phases 0, 360) see (sin, cos), cylinders 2 and 3 (540, 180) (-sin, -cos); eq. 2 is linear
    # in the force, so each pair's forces are summed first (one slider-crank evaluation per pair).
    def force(c, pressure):
        return blk[vo + (D_ACTIVE + c) * vs] * piston_force(bore, pressure, p_surr)
    torque = (slider_crank_torque(force(0, pc0) + force(3, pc3), radius, ratio, sin_t, cos_t)
              + slider_crank_torque(force(1, pc1) + force(2, pc2), radius, ratio, -sin_t, -cos_t))
    inv_j = blk[vo + D_INV_J * vs]
    drag = blk[vo + D_DRAG * vs]
    f_omega = (torque - drag * omega - blk[vo + D_LOAD * vs]) * inv_j
    return omega, f_omega, -drag * inv_j, (a0, a1, a2, a3), (pc0, pc1, pc2, pc3)


@jit
def crank_offset_deg(blk, vo, vs, t):
    """Crank-angle sensor error in effect at t [deg] (offset plus decalibration fault)."""
    def p(i):
        return blk[vo + i * vs]
    level = fault_level(t, p(IX.fault_decalibration_severity), p(IX.fault_decalibration_onset_s), blk[vo + (D_INV_RAMP + K_DECAL) * vs])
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
def contact_state(x, stroke):
    """-1 on the seat (x < 0), +1 on the actuator's stop (x > stroke), 0 between."""
    if x < 0.0:
        return -1.0
    if x > stroke:
        return 1.0
    return 0.0


@jit
def contact_force(contact, x, v, stroke, stiffness, damping):
    """Seat and stop contact force [N] and its d/dv [N s/m] on the branch ``contact`` (contact_state).

    The penalty contact of sims.components.cylinder.end_stop_force (F = k x penetration - c v while in
    contact, assumed: a rigid seat has no ODE form), with the branch passed in rather than read from x:
    its damping term jumps by c v at the touch-down, so the block loop lands a step on it and switches
    the branch at the step's end (hooks.next_state_event); contact_force(contact_state(x, stroke), ...)
    is end_stop_force exactly (the reference's rhs).
    """
    if contact < -0.5:
        return stiffness * (0.0 - x) - damping * v, -damping
    if contact > 0.5:
        return -stiffness * (x - stroke) - damping * v, -damping
    return 0.0, 0.0


@jit
def actuator_rhs(blk, ao, as_, t, command, contact, cylinder_pressure_pa, s):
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

    ``command``: the valve command in effect (1 open, 0 closed; ``valve_command``); ``contact``: which
    contact branch of the seat and stop is in effect (``contact_state``; ``contact_force``).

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
    stop, dstop = contact_force(contact, x, v, stroke, seat_k, q(AP_SEAT_C))
    touching = 1.0 if contact != 0.0 else 0.0
    inv_m = q(AP_INV_M)
    f_v = (pressure_force(p1, p2, a1, a2) - spring - gas - fr + stop) * inv_m
    j_v = (dstop - dfr) * inv_m

    f = (f_xs, f_p1, f_p2, v, f_v)
    j = (j_xs, min(j_p1, 0.0), min(j_p2, 0.0), 0.0, min(j_v, 0.0))
    c = (-stiff1 * a1, stiff2 * a2, a1 * inv_m, -a2 * inv_m, -(rate + touching * seat_k) * inv_m)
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


# ---------------------------------------------------------------------------------------------------
# One lane: the engine and the lane's actuator
# ---------------------------------------------------------------------------------------------------
@jit
def select4(c, v):
    """v[c] of a 4-tuple for a cylinder index c (a float row) by selects: a variable tuple index would be
    a branch, and the lane loop would not vectorise."""
    out = v[0]
    if c > 0.5:
        out = v[1]
    if c > 1.5:
        out = v[2]
    if c > 2.5:
        out = v[3]
    return out


@jit
def cylinder(blk, lane, stride):
    return blk[lane + D_CYLINDER * stride]


@jit
def crank_angle(blk, lane, stride, t, drift):
    """Crank angle theta [rad] at t from the lane's drift state: theta0 + omega0 t + drift."""
    return blk[lane + L_THETA0 * stride] + blk[lane + L_OMEGA0 * stride] * t + drift


@jit
def engine_speed(blk, lane, stride, change):
    """Crankshaft speed omega [rad/s] from the lane's speed-change state: omega0 + change."""
    return blk[lane + L_OMEGA0 * stride] + change


@jit
def measured_cycle_deg(blk, lane, stride, t, theta):
    """Cycle angle of the lane's cylinder as the crank sensor reads it [deg] (offset and decalibration)."""
    phase = select4(cylinder(blk, lane, stride), FIRING_PHASE_DEG)
    return wrap_cycle_deg(theta * DEG - phase + crank_offset_deg(blk, lane, stride, t))


@jit
def state_command(blk, lane, stride, t, s):
    """The valve command the controller gives at state s and time t (seed 001 sec. 3: open loop on the crank angle)."""
    return valve_command(blk, lane + ACT0 * stride, stride,
                         measured_cycle_deg(blk, lane, stride, t, crank_angle(blk, lane, stride, t, s[0])),
                         engine_speed(blk, lane, stride, s[1]))


@jit
def lane_rhs(blk, lane, stride, t, command, contact, s):
    """(f, j, c) of one lane at valve command ``command`` and contact branch ``contact``: engine (seed 001
    eqs. 1-2) and actuator (eqs. 3-7).

    j: the Jacobian diagonal (drift' = omega - omega0 has none; omega's is the friction damping), c: the
    actuator's couplings (actuator_rhs). The engine's own coupling d drift'/d omega = 1 is exact (hooks.w_factor).
    """
    _omega, f_o, j_o, _angles, pcyl = engine_rhs(blk, lane, stride, crank_angle(blk, lane, stride, t, s[0]),
                                                 engine_speed(blk, lane, stride, s[1]))
    f_t = s[1]  # d drift / dt = omega - omega0
    fa, ja, ca = actuator_rhs(blk, lane + ACT0 * stride, stride, t, command, contact, select4(cylinder(blk, lane, stride), pcyl),
                              (s[2], s[3], s[4], s[5], s[6]))
    return ((f_t, f_o, fa[0], fa[1], fa[2], fa[3], fa[4]), (0.0, j_o, ja[0], ja[1], ja[2], ja[3], ja[4]), ca)


@jit
def lane_initial_state(blk, lane, stride):
    """Engine at the profile's speed and angle, the valve at rest in its commanded end position; sets the latch."""
    theta = blk[lane + L_THETA0 * stride]
    omega = blk[lane + L_OMEGA0 * stride]
    cmd = valve_command(blk, lane + ACT0 * stride, stride, measured_cycle_deg(blk, lane, stride, 0.0, theta), omega)
    blk[lane + D_LATCH * stride] = cmd
    a = actuator_initial_state(blk, lane + ACT0 * stride, stride, cmd)
    blk[lane + D_CONTACT * stride] = contact_state(a[3], blk[lane + (ACT0 + AP_STROKE) * stride])
    blk[lane + D_ALPHA * stride] = engine_rhs(blk, lane, stride, theta, omega)[1]
    blk[lane + D_ACCEL * stride] = 0.0
    return (0.0, 0.0, a[0], a[1], a[2], a[3], a[4])


@jit
def lane_sound(blk, lane, stride, s):
    return engine_sound(s[0], engine_speed(blk, lane, stride, s[1])) and actuator_sound(blk, lane + ACT0 * stride, stride, (s[2], s[3], s[4], s[5], s[6]))


@jit
def lift_sensor_offset(blk, lane, stride, t):
    """Valve-position sensor error in effect at t [m] (offset plus decalibration fault)."""
    def p(i):
        return blk[lane + i * stride]
    level = fault_level(t, p(IX.fault_decalibration_severity), p(IX.fault_decalibration_onset_s), p(D_INV_RAMP + K_DECAL))
    return p(IX.lift_sensor_offset_m) + level * p(IX.decal_lift_offset_m)


@jit
def lane_outputs(blk, lane, stride, t, s):
    """The lane's N_LANE_OUTPUTS: OUTPUT_NAMES[:OUT_VALVE0] with this lane's valve in intake1's places, its
    valve's N_VALVE_OUT, and a spare slot (the block loop's command channel)."""
    theta = crank_angle(blk, lane, stride, t, s[0])
    omega = engine_speed(blk, lane, stride, s[1])
    _f, _fo, _j, angles, pcyl = engine_rhs(blk, lane, stride, theta, omega)
    sin_t, cos_t = sin_cos(theta)
    bore = blk[lane + IX.bore_m * stride]
    radius = blk[lane + IX.crank_radius_m * stride]
    rod = blk[lane + IX.conrod_length_m * stride]
    cyl = []
    total = 0.0
    for c in range(N_CYL):
        s_c, c_c = cylinder_sin_cos(c, sin_t, cos_t)
        force = piston_force(bore, pcyl[c], blk[lane + IX.surroundings_pressure_pa * stride])
        torque = blk[lane + (D_ACTIVE + c) * stride] * slider_crank_torque(force, radius, blk[lane + D_RATIO * stride], s_c, c_c)
        total += torque
        cyl.append((pcyl[c], force, torque, piston_drop(radius, rod, s_c, c_c)))
    ao = lane + ACT0 * stride
    act = (s[2], s[3], s[4], s[5], s[6])
    f_act, f_gas = actuator_forces(blk, ao, stride, select4(cylinder(blk, lane, stride), pcyl), act)
    cmd = state_command(blk, lane, stride, t, s)
    return (s[5] + lift_sensor_offset(blk, lane, stride, t), s[5], s[3], s[4], f_act, blk[ao + AP_SUPPLY * stride],
            angles[0], omega * RPM, total,
            cyl[0][0], cyl[0][1], cyl[0][2], cyl[0][3], cyl[1][0], cyl[1][1], cyl[1][2], cyl[1][3],
            cyl[2][0], cyl[2][1], cyl[2][2], cyl[2][3], cyl[3][0], cyl[3][1], cyl[3][2], cyl[3][3],
            s[5], f_act, f_gas, s[3], s[4], s[2], cmd, 0.0)
