"""Right-hand side of ``eha``: the component equations wired into one ODE system.

State, SI units, gauge pressures:

====  ===================  =====  ===========================================================
 0    motor_speed_rad_s    rad/s  motor and pump shaft speed (first-order lag of the command)
 1    p1_pa                Pa     cap-side chamber with its hose (port A)
 2    p2_pa                Pa     rod-side chamber with its hose (port B)
 3    position_m           m      rod position, 0 = retracted, + = extension
 4    velocity_m_s         m/s
 5    load_force_n         N      force of the load circuit on the rod, + opposes extension
 6    rod_bristle_m        m      rod seals' bristle deflection (elasto-plastic friction's stick state)
====  ===================  =====  ===========================================================

The rod seals' friction is the elasto-plastic law of sims.components.friction (Dupont et al. 2002; the
rod of st_lp uses the same law, docs/friction.md): a part whose friction level is 0 (the baseline, which
carries the rod's losses as viscous friction) has no bristle, and its z stays 0.

The circuit: the pump moves D n / (2 pi) from line B to line A (n > 0 extends), slips
``pump_internal_leakage`` (p1 - p2) back and leaks ``pump_external_leakage`` p of each line
to the reservoir. The area difference A1 - A2 is made up by the accumulator through a pair of
cross-piloted check valves: the line at the lower pressure is open to the accumulator, the other
is closed; the simplest physical equivalent used here is one laminar makeup conductance whose
share between the lines switches smoothly with p1 - p2 over ``makeup_pilot_pressure_pa`` (at
rest, p1 = p2, both lines see the accumulator). The accumulator is a constant pressure: its 0.35 l
of gas against the 23 cm^3 area-difference volume changes its pressure by a few percent.

The pump draws from the low line; when the rod stalls, all of its inlet flow must come from the
accumulator through the makeup path, and if that path cannot pass it the inlet line falls to its
vapour floor and the pump delivers only the oil it draws (``q_pump - q_vapour``, see rhs): the
stall at the start of each loaded extension.

The load: the second circuit's loading cylinder is rigidly coupled to the rod and its oil leaves
through a relief valve in whichever direction the rod moves. So the load opposes the motion in
both directions (the data: p1 high on extension, p2 high on retraction, load pressure in the
opposite line at each hold). Modelled as a trapped-oil spring between relief limits
(elastoplastic): dF/dt = k v inside [-F_retract, F_extend], relaxed onto the limit outside;
when the rod stops the force stays where it is (the trapped load pressure at a hold). Two candidate
extensions (off by default): free gas in the loading circuit (k falls at low load pressure) and the
trapped chamber's leakage (F relaxes at a hold).

Parameters are read from the block buffer ``blk[index * stride + lane]`` as in st_lp.
"""
import math

from ...components._jit import jit
from ...core.stepping import all_finite
from ...components.chamber import cavitation_floor_rate, chamber_pressure_rate
from ...components.cylinder import chamber_volumes, end_stop_force, pressure_force
from ...components.friction import discovered_friction_levels, elastoplastic_friction
from ...components.ih_converter import first_order_lag_rate
from ...components.orifice import orifice_flow
from ...components.smooth import clip, smooth_sign
from ...faults import fault_rows, fill_inverse_ramps, inverse_ramp_names, level_at
from ...parameters import model_table, row_index

TABLE = model_table(__package__)  # parameters.csv beside this file
FAULT_FAMILIES = TABLE.fault_families
IX = TABLE.index
N_PARAMS = len(TABLE)
STATE_NAMES = ("motor_speed_rad_s", "p1_pa", "p2_pa", "position_m", "velocity_m_s", "load_force_n", "rod_bristle_m")
N_STATES = len(STATE_NAMES)
ATMOSPHERE_PA = 1.01325e5  # absolute pressure of the load circuit's gas when unloaded (gauge 0)

DERIVED_NAMES = (
    "inv_motor_tau", "pump_flow_per_rad", "inv_mass", "inv_stribeck", "inv_loading_v", "inv_pilot",
) + inverse_ramp_names(FAULT_FAMILIES)
N_DERIVED = len(DERIVED_NAMES)
DX = row_index("derived", DERIVED_NAMES)  # derived rows by name: DX.inv_mass, ...
FR = fault_rows(IX, FAULT_FAMILIES, N_PARAMS + DX.inv_ramp_contamination_friction)  # per family: its rows (sims.faults)


OUTPUT_NAMES = ("position_m", "lvdt_position_m", "reference_m", "p1_pa", "p2_pa", "p1_true_pa", "p2_true_pa",
                "motor_cmd", "motor_speed_rad_s", "pump_flow_m3_s", "velocity_m_s", "load_force_n", "force_n",
                "command_ma")
N_OUTPUTS = len(OUTPUT_NAMES)


@jit
def derive(blk, lane, stride):
    """Per-variant constants (reciprocals), once before the time loop."""
    def p(i):
        return blk[i * stride + lane]
    base = N_PARAMS * stride + lane
    blk[base + DX.inv_motor_tau * stride] = 1.0 / p(IX.motor_time_constant_s)
    blk[base + DX.pump_flow_per_rad * stride] = p(IX.pump_displacement_m3_rev) / (2.0 * math.pi)
    blk[base + DX.inv_mass * stride] = 1.0 / p(IX.moving_mass_kg)
    blk[base + DX.inv_stribeck * stride] = 1.0 / p(IX.friction_stribeck_velocity_m_s)
    blk[base + DX.inv_loading_v * stride] = 1.0 / p(IX.friction_loading_velocity_m_s)
    blk[base + DX.inv_pilot * stride] = 3.0 / p(IX.makeup_pilot_pressure_pa)  # smooth_sign saturates at 3
    fill_inverse_ramps(blk, lane, stride, FR)


@jit
def measured_position(blk, lane, stride, t, y):
    """Position sensor reading [m]: what the controller sees and what the data logs."""
    def p(i):
        return blk[i * stride + lane]
    s_dc = level_at(blk, lane, stride, t, FR.decalibration)
    return y * (1.0 + p(IX.sensor_span_error_fraction)) + p(IX.sensor_offset_m) + s_dc * p(IX.decal_sensor_offset_m)


@jit
def motor_command(blk, lane, stride, t, command_ma, y):
    """(reference [m], controller output [counts], the output after the motor's deadband)."""
    def p(i):
        return blk[i * stride + lane]
    reference = clip((command_ma - 4.0) * 0.0625, 0.0, 1.0) * p(IX.stroke_m)
    error = reference - measured_position(blk, lane, stride, t, y)
    gain = p(IX.controller_gain_cmd_m) * (1.0 if error >= 0.0 else p(IX.controller_retract_gain_ratio))
    sat = p(IX.controller_saturation_cmd)
    u = clip(gain * error, -sat, sat)
    band = p(IX.motor_deadband_cmd)
    return reference, u, u - clip(u, -band, band)


@jit
def rhs(blk, lane, stride, t, command_ma, supply_factor, dump_open, s):
    """Time derivatives of the 7 states and the part of their Jacobian the integrator uses.

    Returns (f, j, c): j[i] = d f[i] / d s[i] (<= 0); c = (df_p1/dv, df_p2/dv, df_v/dp1, df_v/dp2, df_v/dz,
    df_z/dv), the (p1, p2, z; v) arrowhead block of sims.core.ros2 (hub v). ``supply_factor`` and
    ``dump_open`` are unused.
    """
    def p(i):
        return blk[i * stride + lane]
    def d(i):
        return blk[(N_PARAMS + i) * stride + lane]

    n, p1, p2, y, v, f_load, z = s
    s_cf = level_at(blk, lane, stride, t, FR.contamination_friction)
    s_lk = level_at(blk, lane, stride, t, FR.leakage)

    # --- controller and motor: speed lag towards k u - droop (p1 - p2) ---------------------------------
    _ref, _u, u_eff = motor_command(blk, lane, stride, t, command_ma, y)
    inv_tau = d(DX.inv_motor_tau)
    target = p(IX.motor_speed_per_cmd_rad_s) * u_eff - p(IX.motor_droop_rad_s_pa) * (p1 - p2)
    f_n = first_order_lag_rate(target, n, inv_tau)

    # --- pump, makeup valves, leakage ------------------------------------------------------------------------
    q_pump = d(DX.pump_flow_per_rad) * n
    c_int = p(IX.pump_internal_leakage_m3_s_pa) + s_lk * p(IX.leakage_pump_m3_s_pa)
    c_ext = p(IX.pump_external_leakage_m3_s_pa)
    c_pis = p(IX.piston_leakage_m3_s_pa) + s_lk * p(IX.leakage_piston_m3_s_pa)
    q_cross = (c_int + c_pis) * (p1 - p2)  # A -> B through pump slip and piston seal
    sel, _ds = smooth_sign((p1 - p2) * d(DX.inv_pilot))
    g = p(IX.makeup_conductance_m3_s_pa)
    g1 = g * 0.5 * (1.0 - sel)  # line A open to the accumulator when it is the low line
    g2 = g * 0.5 * (1.0 + sel)
    p_acc = p(IX.accumulator_pressure_pa)
    q1 = q_pump - q_cross - c_ext * p1 + g1 * (p_acc - p1)
    q2 = -q_pump + q_cross - c_ext * p2 + g2 * (p_acc - p2)

    # --- chambers (Merritt eq. 2-37) -------------------------------------------------------------------
    area_a = p(IX.piston_area_a_m2)
    area_b = p(IX.piston_area_b_m2)
    stroke = p(IX.cylinder_stroke_m)
    v1, v2 = chamber_volumes(y, stroke, area_a, area_b, p(IX.dead_volume_a_m3), p(IX.dead_volume_b_m3))
    beta = p(IX.bulk_modulus_pa)
    inv_v1v2 = chamber_pressure_rate(beta, v1 * v2, 1.0)
    stiff1 = inv_v1v2 * v2
    stiff2 = inv_v1v2 * v1
    floor = p(IX.cavitation_pressure_pa)
    cav1, dcav1 = cavitation_floor_rate(p1, floor, p(IX.cavitation_rate_1_s))
    cav2, dcav2 = cavitation_floor_rate(p2, floor, p(IX.cavitation_rate_1_s))
    # Pump inlet starvation: when the line the pump draws from is at its vapour floor, the volume the
    # floor creates there is vapour/released gas, which the pump carries to its outlet where it
    # collapses: the outlet line receives only the oil, q_pump - q_vapour [m^3/s] (q_vapour =
    # floor rate / (beta / V) of the inlet line). Assumed, because the lumped lines have no two-phase
    # state; it makes the makeup path's capacity (makeup_conductance_m3_s_pa) limit the pump's delivery
    # when the rod stalls and all the pump's inlet flow must come from the accumulator.
    if q_pump > 0.0:
        q1 -= cav2 / stiff2
    else:
        q2 -= cav1 / stiff1
    f_p1 = stiff1 * (q1 - area_a * v) + cav1
    f_p2 = stiff2 * (q2 + area_b * v) + cav2
    j_p1 = -stiff1 * (c_int + c_pis + c_ext + g1) + dcav1
    j_p2 = -stiff2 * (c_int + c_pis + c_ext + g2) + dcav2
    # discovery extension (0 in the physical model): an extra flow from chamber 1 to 2, theta sgn(dp) sqrt|dp|
    # [m^3/s] (Merritt eq. 2-54 with its laminar transition). Added only when present, so that the physical
    # model's arithmetic stays bit for bit what it was.
    k_x = p(IX.ext_cross_flow_sqrt_m3_s_pa05)
    if k_x != 0.0:
        q_x, dq_x = orifice_flow(k_x, p1 - p2, p(IX.load_leakage_transition_pa))
        f_p1 -= stiff1 * q_x
        f_p2 += stiff2 * q_x
        j_p1 -= stiff1 * abs(dq_x)
        j_p2 -= stiff2 * abs(dq_x)
    # the same orifice-like cross flow growing along the stroke, theta (y/stroke) sgn(dp) sqrt|dp| [m^3/s]
    # (a clearance that opens with the rod's travel: a scored bore)
    k_xy = p(IX.ext_cross_flow_position_sqrt_m3_s_pa05)
    if k_xy != 0.0:
        q_x, dq_x = orifice_flow(k_xy * (y / stroke), p1 - p2, p(IX.load_leakage_transition_pa))
        f_p1 -= stiff1 * q_x
        f_p2 += stiff2 * q_x
        j_p1 -= stiff1 * abs(dq_x)
        j_p2 -= stiff2 * abs(dq_x)

    # --- rod: m y'' = p1 A1 - p2 A2 - friction - load + stops ----------------------------------------------
    # Seal friction: the elasto-plastic law (sims.components.friction.elastoplastic_friction) at the levels
    # Fc, Fs (contamination adds contamination_friction_force_n to both), with the discovery extension's
    # two sgn(v) terms as friction levels inside the law (discovered_friction_levels: theta_1 + theta_2 y/stroke
    # < 0 is more friction against the motion), so that no sgn(v) needs a smoothing velocity.
    stroke_frac = y / stroke
    coulomb = p(IX.friction_coulomb_n) + s_cf * p(IX.contamination_friction_force_n)
    breakaway = max(p(IX.friction_breakaway_n) + s_cf * p(IX.contamination_friction_force_n), coulomb)
    coulomb, breakaway = discovered_friction_levels(
        coulomb, breakaway, p(IX.ext_rod_force_sign_n) + p(IX.ext_rod_force_sign_position_n) * stroke_frac)
    fr, dfz, dfr, rate_z, drz, drv = elastoplastic_friction(
        v, z, coulomb, breakaway, d(DX.inv_stribeck), p(IX.friction_presliding_displacement_m),
        p(IX.friction_bristle_damping_ratio), p(IX.friction_elastic_fraction), d(DX.inv_loading_v),
        p(IX.viscous_friction_n_s_m), p(IX.moving_mass_kg))
    # A rod without a friction level (Fs = 0: the baseline) has no bristle: z stays 0 (its rate would be v,
    # a state without a force that the error control would have to follow). There dz/dt = -z / (1 s), exactly 0
    # from z = 0: it only keeps the state's Jacobian column nonzero, which the reference's finite-difference
    # Jacobian needs (scipy's num_jac grows its step without bound on a column that is 0, until it overflows).
    rubs = 1.0 if breakaway > 0.0 else 0.0
    stop, dstop = end_stop_force(y, v, p(IX.stop_low_m), stroke, p(IX.stop_stiffness_n_m), p(IX.stop_damping_n_s_m))
    inv_m = d(DX.inv_mass)
    f_v = (pressure_force(p1, p2, area_a, area_b) - fr - f_load + stop) * inv_m
    j_v = (dstop - dfr) * inv_m
    # discovery extensions (0 in the physical model): an extra rod force [N], + in extension,
    # theta_3 v|v| + theta_4 y/stroke + theta_5 (p1 - p2) + theta_6 (y/stroke)^2 + theta_7 (1 - d)^2 for
    # d = (y - stop_low)/(0.1 stroke) < 1 (a force within 10 % of the stroke of the retracted stop, 0 beyond:
    # a cushion or a seat), as st_lp's library (theta_1 sgn(v) and theta_2 sgn(v) y/stroke are in the friction
    # above; theta_5 enters the (v, p1, p2) couplings of the Jacobian; the position terms' y-derivatives are
    # left out of the W-method's Jacobian approximation, as theta_4's)
    e_v2 = p(IX.ext_rod_force_velocity_squared_n_s2_m2)
    e_y = p(IX.ext_rod_force_position_n)
    e_dp = p(IX.ext_rod_force_pressure_m2)
    if (e_v2 != 0.0) | (e_y != 0.0) | (e_dp != 0.0):
        f_v += (e_v2 * v * abs(v) + e_y * stroke_frac + e_dp * (p1 - p2)) * inv_m
        j_v += 2.0 * e_v2 * abs(v) * inv_m
    e_y2 = p(IX.ext_rod_force_position_squared_n)
    e_stop = p(IX.ext_rod_force_near_stop_n)
    if (e_y2 != 0.0) | (e_stop != 0.0):
        near = min(max(1.0 - (y - p(IX.stop_low_m)) / (0.1 * stroke), 0.0), 1.0)
        f_v += (e_y2 * stroke_frac * stroke_frac + e_stop * near * near) * inv_m

    # --- load circuit: trapped-oil spring between the relief limits -------------------------------------
    # dF/dt = k(F) (v - q_leak / A_L): the chamber of the loading cylinder that the motion compresses,
    # its oil (stiffness k_oil) in series with any free gas (isothermal, V_g at 1 bar abs; Merritt 1967
    # sec. 2.3 for the effective bulk modulus of oil with entrained air): the hydraulic compliance is
    # C = A_L^2 / k_oil + V_g p_atm / (p_L + p_atm)^2 [m^3/Pa] with p_L = |F| / A_L, so
    # k(F) = A_L^2 / C [N/m]. q_leak: the trapped chamber's leakage past the relief seat relaxes F at a hold.
    rate = p(IX.load_limit_rate_1_s)
    hi = p(IX.load_extend_force_n)
    lo = -p(IX.load_retract_force_n)
    over = max(f_load - hi, 0.0) - max(lo - f_load, 0.0)
    k_oil = p(IX.load_stiffness_n_m)
    area_l = p(IX.load_piston_area_m2)
    gas = p(IX.load_gas_volume_m3)
    if gas > 0.0:
        p_abs = abs(f_load) / area_l + ATMOSPHERE_PA
        k_load = 1.0 / (1.0 / k_oil + gas * ATMOSPHERE_PA / (p_abs * p_abs * area_l * area_l))
    else:
        k_load = k_oil
    # trapped-chamber leakage past the relief seat, an orifice on the load pressure p_L = F / A_L [m^3/s]
    q_leak, dq_leak = orifice_flow(p(IX.load_leakage_flow_gain), f_load / area_l, p(IX.load_leakage_transition_pa))
    f_f = k_load * (v - q_leak / area_l) - rate * over
    j_f = -k_load * dq_leak / (area_l * area_l) - (rate if (f_load > hi) | (f_load < lo) else 0.0)

    f = (f_n, f_p1, f_p2, v, f_v, f_f, rubs * rate_z - (1.0 - rubs) * z)
    j = (-inv_tau, min(j_p1, 0.0), min(j_p2, 0.0), 0.0, min(j_v, 0.0), j_f, rubs * min(drz, 0.0) - (1.0 - rubs))
    c = (-stiff1 * area_a, stiff2 * area_b, (area_a + e_dp) * inv_m, -(area_b + e_dp) * inv_m, -dfz * inv_m, rubs * drv)
    return f, j, c


@jit
def outputs(blk, lane, stride, t, command_ma, supply_factor, dump_open, s):
    """Measured and derived signals at one instant (OUTPUT_NAMES order)."""
    def p(i):
        return blk[i * stride + lane]
    n, p1, p2, y, v, f_load, _z = s
    reference, u, _ue = motor_command(blk, lane, stride, t, command_ma, y)
    area_a = p(IX.piston_area_a_m2)
    area_b = p(IX.piston_area_b_m2)
    return (y, measured_position(blk, lane, stride, t, y), reference,
            p1 + p(IX.sensor_p1_offset_pa), p2 + p(IX.sensor_p2_offset_pa), p1, p2,
            u, n, p(IX.pump_displacement_m3_rev) / (2.0 * math.pi) * n, v, f_load,
            pressure_force(p1, p2, area_a, area_b), command_ma)


@jit
def initial_state(blk, lane, stride, command_ma, supply_factor):
    """At rest at the commanded position, both lines at the accumulator pressure, no load force."""
    def p(i):
        return blk[i * stride + lane]
    y0 = clip(clip((command_ma - 4.0) * 0.0625, 0.0, 1.0) * p(IX.stroke_m), 0.0, p(IX.cylinder_stroke_m))
    pa = p(IX.accumulator_pressure_pa)
    return (0.0, pa, pa, y0, 0.0, 0.0, 0.0)  # friction unloaded: the bristle at 0


@jit
def numerically_sound(blk, lane, stride, s):
    """False if a state is NaN/inf or outside physical bounds (the variant is then flagged)."""
    def p(i):
        return blk[i * stride + lane]
    ok = all_finite(s)
    if abs(s[1]) > 1e9 or abs(s[2]) > 1e9:
        ok = False
    if s[3] < p(IX.stop_low_m) - 0.01 or s[3] > p(IX.cylinder_stroke_m) + 0.01:
        ok = False
    # A bristle never deflects much beyond its presliding displacement (|z_ss| <= x_ps): far beyond is a
    # numerical failure, not friction.
    if abs(s[6]) > 100.0 * p(IX.friction_presliding_displacement_m):
        ok = False
    return ok
