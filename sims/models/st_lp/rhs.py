"""Right-hand side of ``st_lp``: wires the component equations into one ODE system.

State (per variant), SI units, gauge pressures:

====  ===============  =====  ==========================================
 0    p_sec            Pa     secondary oil pressure (I/H converter output)
 1    spool_position   m      servo spool, + opens P->A (valve opening)
 2    spool_velocity   m/s
 3    p_cap            Pa     cylinder chamber 1 (cap side, port A)
 4    p_rod            Pa     cylinder chamber 2 (rod side, port B)
 5    rod_position     m      0 = valve closed, + = opening (upward)
 6    rod_velocity     m/s
 7    lvdt_filtered    m      position measurement lag state (sensor_lag)
 8    spool_bristle    m      spool friction's bristle deflection (elasto-plastic stick state)
 9    rod_bristle      m      rod/packing friction's bristle deflection
====  ===============  =====  ==========================================

Every function reads its parameters from a block buffer ``blk`` laid out as
``blk[index * stride + lane]``: the vectorised kernel uses stride = block
size, the reference solver stride = 1 and lane = 0, so both integrate the
very same equations.
"""

from ...components._jit import jit
from ...core.stepping import all_finite
from ...components.chamber import cavitation_floor_rate, chamber_pressure_rate, effective_bulk_modulus
from ...components.cylinder import chamber_volumes, end_stop_force, piston_areas, pressure_force
from ...components.friction import contaminated_friction_levels, discovered_friction_levels, elastoplastic_friction
from ...components.ih_converter import first_order_lag_rate, ih_static_pressure
from ...components.lever import backlash_driven_position, lever_reflected_mass, lever_reflected_weight
from ...components.orifice import orifice_flow, orifice_flow_gain
from ...components.shutters import full_opening_spacing, guide_steam_force, steam_flow_fraction
from ...components.spool_valve import flow_force_gain, four_way_valve_flow_force, four_way_valve_flows
from ...components.spring import spring_pack_force
from ...faults import fault_rows, fill_inverse_ramps, inverse_ramp_names, level_at
from ...parameters import model_table, row_index

TABLE = model_table(__package__)  # parameters.csv beside this file
FAULT_FAMILIES = TABLE.fault_families
IX = TABLE.index
N_PARAMS = len(TABLE)
STATE_NAMES = ("p_sec_pa", "spool_position_m", "spool_velocity_m_s", "p1_pa", "p2_pa", "position_m", "velocity_m_s", "lvdt_state_m",
               "spool_bristle_m", "rod_bristle_m")
N_STATES = len(STATE_NAMES)

# Derived quantities, computed once per variant (``derive``) after the parameters.
DERIVED_NAMES = (
    "area_cap_m2", "area_rod_side_m2", "moving_mass_kg", "weight_n", "lever_ratio", "spool_preload_m", "edge_gain", "dump_gain",
) + inverse_ramp_names(FAULT_FAMILIES) + (
    "inv_mass", "inv_spool_mass", "inv_ih_tau", "inv_lvdt_tau", "inv_stribeck_v", "inv_loading_v", "inv_spring_engagement", "inv_shutter_span",
    "shutter_spacing_full_m", "shutter_seat_area_m2", "inv_shutter_pickup", "flow_force_gain",
    "inv_stroke",
)
N_DERIVED = len(DERIVED_NAMES)
DX = row_index("derived", DERIVED_NAMES)  # derived rows by name: DX.inv_mass, ...
FR = fault_rows(IX, FAULT_FAMILIES, N_PARAMS + DX.inv_ramp_contamination_friction)  # per family: its rows (sims.faults)
LVDT_TAU_FLOOR_S = 1e-4  # with lvdt_time_constant_s = 0 the lag state is unused; keep its rate finite

# Outputs per time step (traces, metrics, monitors).
OUTPUT_NAMES = (
    "position_m", "lvdt_position_m", "force_pressure_n", "force_dynamic_n", "force_n", "p1_pa", "p2_pa",
    "p_sec_pa", "spool_position_m", "valve_lift_m", "steam_flow_fraction", "p_supply_pa", "command_ma",
)
N_OUTPUTS = len(OUTPUT_NAMES)


@jit
def derive(blk, lane, stride):
    """Fill the derived block (after the N_PARAMS parameter rows) for one lane."""
    def p(i):
        return blk[i * stride + lane]
    base = N_PARAMS * stride + lane
    cap, annulus, _rod = piston_areas(p(IX.piston_diameter_m), p(IX.rod_diameter_m))
    blk[base + DX.area_cap_m2 * stride] = cap
    blk[base + DX.area_rod_side_m2 * stride] = annulus
    blk[base + DX.moving_mass_kg * stride] = lever_reflected_mass(
        p(IX.rod_mass_kg), p(IX.lever_inertia_kg_m2), p(IX.guide_mass_kg), p(IX.lever_rod_arm_m), p(IX.lever_valve_arm_m))
    blk[base + DX.weight_n * stride] = lever_reflected_weight(
        p(IX.rod_mass_kg), p(IX.lever_mass_kg), p(IX.lever_cog_arm_m), p(IX.guide_mass_kg),
        p(IX.lever_rod_arm_m), p(IX.lever_valve_arm_m), p(IX.gravity_m_s2))
    blk[base + DX.lever_ratio * stride] = p(IX.lever_valve_arm_m) / p(IX.lever_rod_arm_m)
    blk[base + DX.spool_preload_m * stride] = p(IX.spool_centre_pressure_pa) * p(IX.spool_pilot_area_m2) / p(IX.spool_spring_rate_n_m)
    blk[base + DX.edge_gain * stride] = orifice_flow_gain(p(IX.orifice_discharge_coefficient), p(IX.spool_port_width_m), p(IX.oil_density_kg_m3))
    blk[base + DX.dump_gain * stride] = orifice_flow_gain(p(IX.orifice_discharge_coefficient), p(IX.trip_dump_area_m2), p(IX.oil_density_kg_m3))
    fill_inverse_ramps(blk, lane, stride, FR)
    blk[base + DX.inv_mass * stride] = 1.0 / blk[base + DX.moving_mass_kg * stride]
    blk[base + DX.inv_spool_mass * stride] = 1.0 / p(IX.spool_mass_kg)
    blk[base + DX.inv_ih_tau * stride] = 1.0 / p(IX.ih_time_constant_s)
    blk[base + DX.inv_lvdt_tau * stride] = 1.0 / max(p(IX.lvdt_time_constant_s), LVDT_TAU_FLOOR_S)
    blk[base + DX.inv_stribeck_v * stride] = 1.0 / p(IX.friction_stribeck_velocity_m_s)
    blk[base + DX.inv_loading_v * stride] = 1.0 / p(IX.friction_loading_velocity_m_s)
    blk[base + DX.inv_spring_engagement * stride] = 1.0 / p(IX.spring_engagement_m)
    blk[base + DX.inv_shutter_span * stride] = 1.0 / p(IX.shutter_span_m)
    # The spacing at which the last shutter is fully open at 100 % command (5 shutters: 7 mm, not 8 mm;
    # docs/fluid_and_steam.md, issue 16: 97.8 % of the flow at 100 % before).
    blk[base + DX.shutter_spacing_full_m * stride] = full_opening_spacing(
        p(IX.stroke_m) * blk[base + DX.lever_ratio * stride], p(IX.shutter_count), p(IX.shutter_span_m), p(IX.shutter_spacing_m))
    blk[base + DX.shutter_seat_area_m2 * stride] = 0.25 * 3.141592653589793 * p(IX.shutter_seat_diameter_m) ** 2
    blk[base + DX.inv_shutter_pickup * stride] = 1.0 / p(IX.shutter_pickup_m)
    blk[base + DX.flow_force_gain * stride] = p(IX.flow_force_switch) * flow_force_gain(
        p(IX.orifice_discharge_coefficient), p(IX.flow_force_velocity_coefficient), p(IX.spool_port_width_m),
        p(IX.flow_force_jet_angle_deg))
    blk[base + DX.inv_stroke * stride] = 1.0 / p(IX.stroke_m)


@jit
def linkage_position(blk, lane, stride, y):
    """Position of the rod pin the lever follows [m], in rod coordinates (lift = this x b / a, seed 000 eq. 2).

    The rod position y through the play of the rod-lever pin joint (lever_backlash_m, total width b;
    sims.components.lever.backlash_driven_position with s = +1): the linkage's load at the pin (the weight of
    lever and guide, 385 N, and above the seat the fail-safe spring, >= 2 kN at the rod; both closing) holds
    the closing flank shut, so the lever follows at y - b/2. The contact reverses only when the pin force
    does (an opening steam force above spring and weight, a downward acceleration of the rod above the
    linkage's load over its reflected mass, the seat): not modelled. Plus the discovery extension
    extra_linkage_offset_m. Each is applied only when nonzero: with both at 0 this is y, bit for bit.
    """
    play = blk[IX.lever_backlash_m * stride + lane]
    offset = blk[IX.extra_linkage_offset_m * stride + lane]
    y_pin = y if play == 0.0 else backlash_driven_position(y, play, 1.0)
    return y_pin if offset == 0.0 else y_pin + offset


@jit
def steam_and_spring_load(blk, lane, stride, t, y):
    """Load at the rod [N] of the fail-safe spring, the steam and the weight, and the steam-flow fraction [-].

    Seed 000 eq. 3's F_load: the reflected weight plus the guide's spring pack and steam force through the
    lever (lift = y b / a, y through the pin's play: linkage_position). Steam: the pressure unbalance of each shutter (guide_steam_force, zero without
    steam) plus the diagnosis extension steam_force_closed_n that fades with the steam flow.
    """
    def p(i):
        return blk[i * stride + lane]
    def d(i):
        return blk[(N_PARAMS + i) * stride + lane]
    s_sl = level_at(blk, lane, stride, t, FR.spring_loss)
    ratio = d(DX.lever_ratio)
    lift = linkage_position(blk, lane, stride, y) * ratio
    spacing = d(DX.shutter_spacing_full_m)
    frac = steam_flow_fraction(lift, p(IX.shutter_count), spacing, d(DX.inv_shutter_span))
    spring_guide = spring_pack_force(lift, p(IX.closing_spring_rate_n_m) * (1.0 - s_sl),
                                     p(IX.closing_spring_preload_n) * (1.0 - s_sl), d(DX.inv_spring_engagement))
    seat = d(DX.shutter_seat_area_m2)
    steam_guide = guide_steam_force(
        lift, p(IX.shutter_count), spacing, d(DX.inv_shutter_span), (seat, seat, seat, seat, seat),
        p(IX.steam_chest_pressure_pa), p(IX.steam_closed_pressure_ratio), p(IX.steam_full_lift_loss_fraction),
        d(DX.inv_shutter_pickup)) + p(IX.steam_force_closed_n) * (1.0 - frac)
    return d(DX.weight_n) + (spring_guide + steam_guide) * ratio, frac


@jit
def spool_friction(blk, lane, stride, t, vs, zs):
    """Spool friction (sims.components.friction.elastoplastic_friction's six results) with its faults:
    contamination raises break-away more than Coulomb (contaminated_friction_levels, the same mapping as the
    rod's), spool sticking adds spool_sticking_force_n x severity to the break-away force; the discovery
    extension extra_spool_force_sgn_v_n adds to both levels (as the rod's, rod_friction)."""
    def p(i):
        return blk[i * stride + lane]
    def d(i):
        return blk[(N_PARAMS + i) * stride + lane]
    s_cf = level_at(blk, lane, stride, t, FR.contamination_friction)
    s_ss = level_at(blk, lane, stride, t, FR.spool_sticking)
    coulomb, breakaway = contaminated_friction_levels(
        p(IX.friction_coulomb_spool_n), p(IX.friction_breakaway_spool_n), s_cf,
        p(IX.contamination_coulomb_factor), p(IX.contamination_breakaway_factor))
    coulomb, breakaway = discovered_friction_levels(coulomb, breakaway, p(IX.extra_spool_force_sgn_v_n))
    return elastoplastic_friction(
        vs, zs, coulomb, breakaway + s_ss * p(IX.spool_sticking_force_n), d(DX.inv_stribeck_v),
        p(IX.friction_presliding_displacement_spool_m), p(IX.friction_bristle_damping_ratio),
        p(IX.friction_elastic_fraction), d(DX.inv_loading_v), p(IX.spool_damping_n_s_m), p(IX.spool_mass_kg))


@jit
def rod_friction(blk, lane, stride, t, v, z, xi):
    """Rod/packing and guide friction (elastoplastic_friction's six results), seed 000 eq. 3's F_r and
    sigma_cyl y', with contamination on break-away, Coulomb and the viscous part (its own factors: silt
    locks the spool's micrometre clearances, while the rod's seals wipe it and wear; parameters.csv), and the
    discovery extension's friction (extra_rod_force_sgn_v_n + extra_rod_force_sgn_v_x_n xi, xi = y / stroke,
    on both levels: discovered_friction_levels)."""
    def p(i):
        return blk[i * stride + lane]
    def d(i):
        return blk[(N_PARAMS + i) * stride + lane]
    s_cf = level_at(blk, lane, stride, t, FR.contamination_friction)
    coulomb, breakaway = contaminated_friction_levels(
        p(IX.friction_coulomb_rod_n), p(IX.friction_breakaway_rod_n), s_cf,
        p(IX.contamination_rod_coulomb_factor), p(IX.contamination_rod_breakaway_factor))
    coulomb, breakaway = discovered_friction_levels(
        coulomb, breakaway, p(IX.extra_rod_force_sgn_v_n) + p(IX.extra_rod_force_sgn_v_x_n) * xi)
    viscous = p(IX.cylinder_damping_n_s_m) * (1.0 + s_cf * (p(IX.contamination_viscous_factor) - 1.0))
    return elastoplastic_friction(
        v, z, coulomb, breakaway, d(DX.inv_stribeck_v), p(IX.friction_presliding_displacement_rod_m),
        p(IX.friction_bristle_damping_ratio), p(IX.friction_elastic_fraction), d(DX.inv_loading_v), viscous,
        d(DX.moving_mass_kg))


@jit
def rhs(blk, lane, stride, t, command_ma, supply_factor, dump_open, s):
    """Time derivatives of the 10 states and the part of their Jacobian the integrator uses.

    Returns (f, j, c): f and j are 10-tuples, j[i] = d f[i] / d s[i] clamped to <= 0; c holds the
    couplings W keeps (hooks.w_factor): the rod's arrowhead with hub v and spokes p1, p2, z_rod
    (d f_p1/d v, d f_p2/d v, d f_v/d p1, d f_v/d p2, d f_v/d z_rod, d f_zrod/d v; the hydraulic resonance
    and the rod's stick mode) and the spool's (v_s, z_s) block (d f_vs/d z_s, d f_zs/d v_s; its stick mode).
    """
    def p(i):
        return blk[i * stride + lane]
    def d(i):
        return blk[(N_PARAMS + i) * stride + lane]

    p_sec, xs, vs, p1, p2, y, v, y_lag, zs, zr = s

    # --- faults as time-dependent parameter changes -----------------------------------------
    s_sl = level_at(blk, lane, stride, t, FR.spring_loss)
    s_lk = level_at(blk, lane, stride, t, FR.leakage)
    s_dc = level_at(blk, lane, stride, t, FR.decalibration)
    s_td = level_at(blk, lane, stride, t, FR.trip_dump_failure)
    s_if = level_at(blk, lane, stride, t, FR.ih_nozzle_fouling)
    s_ae = level_at(blk, lane, stride, t, FR.air_entrainment)
    # Branch-free (a select, not a short-circuit `and`): conditional loads would stop SIMD.
    jam_flag = p(IX.fault_spool_sticking_jam)
    jam_severity = p(IX.fault_spool_sticking_severity)
    jam_onset = p(IX.fault_spool_sticking_onset_s)
    jammed = 1.0 if (jam_flag > 0.5) & (jam_severity > 0.0) & (t >= jam_onset) else 0.0

    # --- primary header [Pa]: it feeds the 4-way valve and the I/H converter --------------------
    p_tank = p(IX.tank_pressure_pa)
    p_supply = p_tank + (p(IX.supply_pressure_pa) * (1.0 - p(IX.supply_drop_fraction)) - p_tank) * supply_factor

    # --- I/H converter: static map + first-order lag --------------------------------------------
    # Seed 000 sec. 3: the secondary (control) oil is made from the primary by the I/H converter, both
    # from the same console header, so its output cannot exceed the header pressure: a loss of primary
    # oil collapses the secondary pressure too (issue 16; before, it held the valve open).
    p_sec_target = min(ih_static_pressure(
        command_ma, p(IX.ih_pressure_at_4ma_pa), p(IX.ih_pressure_at_20ma_pa),
        p(IX.ih_zero_offset_pa) + s_dc * p(IX.decal_ih_zero_pa),
        p(IX.ih_span_factor) * (1.0 + s_dc * p(IX.decal_ih_span_fraction)) * (1.0 + s_if * p(IX.ih_fouling_span_fraction)),
        p(IX.ih_max_output_pa)), p_supply)
    inv_tau_ih = d(DX.inv_ih_tau) / (1.0 + s_if * (p(IX.ih_fouling_lag_factor) - 1.0))
    f_psec = first_order_lag_rate(p_sec_target, p_sec, inv_tau_ih)

    # --- servo spool, seed 000 eq. 1: M x'' + sigma x' + K (x + x0 + r y) = P_sec A + F_flow -------------
    # sigma x' is the viscous part of the spool's elasto-plastic friction (spool_friction).
    spool_rate = p(IX.spool_spring_rate_n_m) * (1.0 - s_sl * p(IX.spring_loss_centring_share))
    f_spring_spool = spool_rate * (xs + d(DX.spool_preload_m) + p(IX.feedback_ratio) * y)
    fr_spool, dfz_spool, dfv_spool, rate_zs, drz_spool, drv_spool = spool_friction(blk, lane, stride, t, vs, zs)
    travel = p(IX.spool_travel_max_m)
    f_stop_spool, dstop_spool = end_stop_force(xs, vs, -travel, travel, p(IX.spool_stop_stiffness_n_m), p(IX.spool_stop_damping_n_s_m))
    # Steady flow force of the metering jets (Merritt sec. 5.4), a centring spring of ~0.43 w dp per edge.
    f_flow_spool, _dflow = four_way_valve_flow_force(xs, p_supply, p_tank, p1, p2, d(DX.flow_force_gain),
                                                     p(IX.spool_overlap_m), p(IX.spool_max_opening_m))
    # Discovery extension (sims diagnose --discover; parameters.csv "discovery extensions"): an extra force on
    # the spool [N], + = opening, a sparse correction of seed 000 eq. 1; exactly 0 with its parameters at 0.
    # Its sgn(v_s) term is a friction level inside spool_friction (discovered_friction_levels).
    f_extra_spool = p(IX.extra_spool_force_v_n_s_m) * vs + p(IX.extra_spool_force_x_n_m) * xs
    df_extra_spool_dv = p(IX.extra_spool_force_v_n_s_m)
    inv_ms = d(DX.inv_spool_mass)
    jam_rate = 1.0e3  # 1/s: a jammed spool's velocity decays in ~1 ms and its position is frozen
    free = 1.0 - jammed
    f_xs = vs * free
    f_vs = free * (p_sec * p(IX.spool_pilot_area_m2) - f_spring_spool - fr_spool + f_stop_spool + f_flow_spool
                   + f_extra_spool) * inv_ms - jammed * jam_rate * vs
    j_vs = free * (dstop_spool - dfv_spool + df_extra_spool_dv) * inv_ms - jammed * jam_rate
    f_zs = rate_zs

    # --- 4-way valve on the primary header ------------------------------------------------------
    clearance = p(IX.spool_clearance_conductance_m3_s_pa) * (1.0 + s_lk * (p(IX.leakage_spool_wear_factor) - 1.0))
    q_a, q_b, q_s, dqa, dqb, dqa_ds, dqb_ds = four_way_valve_flows(
        xs, p_supply, p_tank, p1, p2, d(DX.edge_gain), p(IX.spool_overlap_m), p(IX.spool_max_opening_m),
        clearance, p(IX.orifice_transition_pressure_pa))
    # Supply-line sag (supply_pressure_drop): one Newton step on the supply node
    # p_P = p_s - R q_s(p_P), then the port flows corrected to first order in the sag.
    r_line = p(IX.supply_line_resistance_pa_s_m3)
    sag = r_line * q_s / (1.0 + r_line * (dqa_ds + dqb_ds))
    q_a -= dqa_ds * sag
    q_b -= dqb_ds * sag

    # Trip dump valve, cap chamber to drain.
    dump_gain = d(DX.dump_gain) * dump_open * (1.0 - s_td * p(IX.trip_dump_failure_area_share))
    transition = p(IX.orifice_transition_pressure_pa)
    # Computed for every lane (zero gain when shut): lanes keep their own time, so a branch would diverge.
    q_dump, g_dump = orifice_flow(dump_gain, p1 - p_tank, transition)

    # --- cylinder chambers (Merritt eq. 2-37; seed 001 eqs. 4-5) ---------------------------------------
    area_cap = d(DX.area_cap_m2)
    area_rod = d(DX.area_rod_side_m2)
    v1, v2 = chamber_volumes(y, p(IX.cylinder_stroke_m), area_cap, area_rod, p(IX.dead_volume_cap_m3), p(IX.dead_volume_rod_m3))
    # Oil with entrained air: the tangent bulk modulus of each chamber at its own pressure
    # (sims.components.chamber.effective_bulk_modulus; the air_entrainment fault adds free air).
    air = p(IX.entrained_air_fraction) + s_ae * p(IX.air_entrainment_fraction)
    beta1, dbeta1 = effective_bulk_modulus(p1, air, p(IX.air_polytropic_coefficient), p(IX.oil_bulk_modulus_pa), p(IX.atmospheric_pressure_pa))
    beta2, dbeta2 = effective_bulk_modulus(p2, air, p(IX.air_polytropic_coefficient), p(IX.oil_bulk_modulus_pa), p(IX.atmospheric_pressure_pa))
    factor = p(IX.bulk_modulus_factor)
    c_leak = p(IX.piston_leakage_m3_s_pa) + s_lk * p(IX.leakage_piston_m3_s_pa)
    q_leak = c_leak * (p1 - p2)
    cav1, dcav1 = cavitation_floor_rate(p1, p(IX.cavitation_pressure_pa), p(IX.cavitation_rate_1_s))
    cav2, dcav2 = cavitation_floor_rate(p2, p(IX.cavitation_pressure_pa), p(IX.cavitation_rate_1_s))
    # dp/dt = beta(p) / V * (net inflow): chamber_pressure_rate (Merritt eq. 2-37) with the two
    # 1 / V factors from one division, 1 / V1 = V2 / (V1 V2); reused for the Jacobian.
    inv_v1v2 = 1.0 / (v1 * v2)
    stiff1 = chamber_pressure_rate(beta1 * factor, 1.0, v2 * inv_v1v2)
    stiff2 = chamber_pressure_rate(beta2 * factor, 1.0, v1 * inv_v1v2)
    # Discovery extension: an extra inflow into each chamber [m^3/s], in its own pressure minus the other's
    # (dp, the orifice law's signed sqrt|dp| with its laminar transition, and y / stroke times that); exactly
    # 0 with its parameters at 0. sgn(p2 - p1) sqrt|p2 - p1| = -(that of p1 - p2): the law is odd.
    xi = y * d(DX.inv_stroke)
    dp12 = p1 - p2
    sq12, dsq12 = orifice_flow(1.0, dp12, transition)
    k_cap_sq = p(IX.extra_cap_flow_sqrt_dp_m3_s_pa05) + p(IX.extra_cap_flow_x_sqrt_dp_m3_s_pa05) * xi
    k_rod_sq = p(IX.extra_rod_flow_sqrt_dp_m3_s_pa05) + p(IX.extra_rod_flow_x_sqrt_dp_m3_s_pa05) * xi
    q_extra1 = p(IX.extra_cap_flow_dp_m3_s_pa) * dp12 + k_cap_sq * sq12
    q_extra2 = -p(IX.extra_rod_flow_dp_m3_s_pa) * dp12 - k_rod_sq * sq12
    dq_extra1 = p(IX.extra_cap_flow_dp_m3_s_pa) + k_cap_sq * dsq12   # d q_extra1 / d p1
    dq_extra2 = p(IX.extra_rod_flow_dp_m3_s_pa) + k_rod_sq * dsq12   # d q_extra2 / d p2
    inflow1 = q_a - q_dump - q_leak - area_cap * v + q_extra1
    inflow2 = q_b + q_leak + area_rod * v + q_extra2
    f_p1 = stiff1 * inflow1 + cav1
    f_p2 = stiff2 * inflow2 + cav2
    j_p1 = stiff1 * (dqa - g_dump - c_leak + dq_extra1) + dbeta1 * factor * v2 * inv_v1v2 * inflow1 + dcav1
    j_p2 = stiff2 * (dqb - c_leak + dq_extra2) + dbeta2 * factor * v1 * inv_v1v2 * inflow2 + dcav2

    # --- rod, lever, spring, guide (seed 000 eqs. 2-3) ----------------------------------------------------
    f_load, _frac = steam_and_spring_load(blk, lane, stride, t, y)
    fr_rod, dfz_rod, dfv_rod, rate_zr, drz_rod, drv_rod = rod_friction(blk, lane, stride, t, v, zr, xi)
    f_stop, dstop = end_stop_force(y, v, 0.0, p(IX.cylinder_stroke_m), p(IX.rod_stop_stiffness_n_m), p(IX.rod_stop_damping_n_s_m))
    # Discovery extension: an extra force on the piston and rod [N], + = opening, acting below the load pin
    # (as the packing friction), a sparse correction of seed 000 eq. 3; exactly 0 with its parameters at 0.
    # Features: v, v |v|, y / stroke, (y / stroke)^2, p1 - p2, and (1 - y / (0.1 stroke))^2 within 10 % of
    # stroke of the seat; the sgn(v) and sgn(v) y / stroke terms are a friction level inside rod_friction.
    near = max(1.0 - 10.0 * xi, 0.0)
    f_extra_rod = (p(IX.extra_rod_force_v_n_s_m) * v + p(IX.extra_rod_force_v_abs_v_n_s2_m2) * v * abs(v)
                   + p(IX.extra_rod_force_x_n) * xi + p(IX.extra_rod_force_x2_n) * xi * xi
                   + p(IX.extra_rod_force_dp_m2) * dp12 + p(IX.extra_rod_force_near_stop_n) * near * near)
    df_extra_rod_dv = p(IX.extra_rod_force_v_n_s_m) + 2.0 * p(IX.extra_rod_force_v_abs_v_n_s2_m2) * abs(v)
    inv_m = d(DX.inv_mass)
    f_y = v
    f_v = (pressure_force(p1, p2, area_cap, area_rod) - fr_rod - f_load + f_stop + f_extra_rod) * inv_m
    j_v = (dstop - dfv_rod + df_extra_rod_dv) * inv_m
    f_zr = rate_zr

    # --- LVDT lag (sensor_lag); with tau = 0 the state is unused (see outputs) ----------------------------------
    inv_tau_lvdt = d(DX.inv_lvdt_tau)
    f_lag = (y - y_lag) * inv_tau_lvdt

    f = (f_psec, f_xs, f_vs, f_p1, f_p2, f_y, f_v, f_lag, f_zs, f_zr)
    j = (-inv_tau_ih, 0.0, min(j_vs, 0.0), min(j_p1, 0.0), min(j_p2, 0.0), 0.0, min(j_v, 0.0), -inv_tau_lvdt,
         min(drz_spool, 0.0), min(drz_rod, 0.0))
    c = (-stiff1 * area_cap, stiff2 * area_rod, (area_cap + p(IX.extra_rod_force_dp_m2)) * inv_m,
         -(area_rod + p(IX.extra_rod_force_dp_m2)) * inv_m, -dfz_rod * inv_m, drv_rod,
         -free * dfz_spool * inv_ms, drv_spool)
    return f, j, c


@jit
def outputs(blk, lane, stride, t, command_ma, supply_factor, dump_open, s):
    """Measured and derived signals at one instant (OUTPUT_NAMES order)."""
    def p(i):
        return blk[i * stride + lane]
    def d(i):
        return blk[(N_PARAMS + i) * stride + lane]
    p_sec, xs, vs, p1, p2, y, v, y_lag, zs, zr = s
    f, _j, _c = rhs(blk, lane, stride, t, command_ma, supply_factor, dump_open, s)
    acceleration = f[6]
    s_dc = level_at(blk, lane, stride, t, FR.decalibration)
    # LVDT reading: span x (lagged) position + offset (lvdt_span_factor 1: calibrated; decalibration@lvdt)
    measured = (p(IX.lvdt_span_factor) * (y_lag if p(IX.lvdt_time_constant_s) > 0.0 else y) + p(IX.lvdt_offset_m)
                + s_dc * p(IX.decal_lvdt_offset_m))
    area_cap = d(DX.area_cap_m2)
    area_rod = d(DX.area_rod_side_m2)
    f_pressure = pressure_force(p1, p2, area_cap, area_rod)
    lift = linkage_position(blk, lane, stride, y) * d(DX.lever_ratio)
    f_load, frac = steam_and_spring_load(blk, lane, stride, t, y)
    fr_rod = rod_friction(blk, lane, stride, t, v, zr, y * d(DX.inv_stroke))[0]
    mass = d(DX.moving_mass_kg)
    # Seed 000 eq. 3, right side: M y'' + sigma y' + F_load + F_r (sigma y' is inside fr_rod).
    f_dynamic = mass * acceleration + fr_rod + f_load
    # Load pin between rod and lever (seed 000 sec. 4): it carries what acts above it, the linkage's load
    # and the inertia of the lever and guide, not the rod's own weight and inertia (which act below it;
    # issue 16: the rod's 147 N were counted in the 532 N before).
    rod_mass = p(IX.rod_mass_kg)
    f_pin = (mass - rod_mass) * acceleration + f_load - rod_mass * p(IX.gravity_m_s2)
    p_tank = p(IX.tank_pressure_pa)
    p_supply = p_tank + (p(IX.supply_pressure_pa) * (1.0 - p(IX.supply_drop_fraction)) - p_tank) * supply_factor
    return (y, measured, f_pressure, f_dynamic, f_pin, p1, p2, p_sec, xs, lift, frac, p_supply, command_ma)


@jit
def steam_fraction(blk, lane, stride, y):
    """Steam-flow fraction the shutters pass at rod position y [-] (sims.components.shutters; the lift through
    linkage_position)."""
    lift = linkage_position(blk, lane, stride, y) * blk[(N_PARAMS + DX.lever_ratio) * stride + lane]
    return steam_flow_fraction(lift, blk[IX.shutter_count * stride + lane],
                               blk[(N_PARAMS + DX.shutter_spacing_full_m) * stride + lane],
                               blk[(N_PARAMS + DX.inv_shutter_span) * stride + lane])


@jit
def nominal_secondary_pressure(blk, lane, stride, command_ma):
    """p_sec the healthy, calibrated I/H converter gives for a command (monitor reference) [Pa]."""
    def p(i):
        return blk[i * stride + lane]
    return ih_static_pressure(command_ma, p(IX.ih_pressure_at_4ma_pa), p(IX.ih_pressure_at_20ma_pa), 0.0, 1.0, p(IX.ih_max_output_pa))


@jit
def initial_state(blk, lane, stride, command_ma, supply_factor):
    """Near-equilibrium start: rod at the commanded position, spool centred, chambers balancing the load."""
    def p(i):
        return blk[i * stride + lane]
    def d(i):
        return blk[(N_PARAMS + i) * stride + lane]
    frac = min(max((command_ma - 4.0) / 16.0, 0.0), 1.0)
    y0 = frac * p(IX.stroke_m) if supply_factor > 0.0 else 0.0
    p_sec0 = ih_static_pressure(command_ma, p(IX.ih_pressure_at_4ma_pa), p(IX.ih_pressure_at_20ma_pa),
                                p(IX.ih_zero_offset_pa), p(IX.ih_span_factor), p(IX.ih_max_output_pa))
    ratio = d(DX.lever_ratio)
    load = steam_and_spring_load(blk, lane, stride, 0.0, y0)[0]  # weight, spring and steam at the start
    ps = p(IX.supply_pressure_pa) * supply_factor
    a1 = d(DX.area_cap_m2)
    a2 = d(DX.area_rod_side_m2)
    # p1 A1 - p2 A2 = load with p1 + p2 = p_s (symmetric critical-centre valve at null).
    p1 = (load + ps * a2) / (a1 + a2) if ps > 0.0 else 0.0
    p2 = ps - p1 if ps > 0.0 else 0.0
    return (p_sec0, 0.0, 0.0, p1, p2, y0, 0.0, y0, 0.0, 0.0)  # friction unloaded: both bristles at 0


@jit
def numerically_sound(blk, lane, stride, s):
    """False if a state is NaN/inf or outside physical bounds (the variant is then flagged)."""
    def p(i):
        return blk[i * stride + lane]
    ok = all_finite(s)
    limit_p = 10.0 * p(IX.supply_pressure_pa) + 1e6
    if abs(s[3]) > limit_p or abs(s[4]) > limit_p or abs(s[0]) > 1e7:
        ok = False
    if s[5] < -0.01 or s[5] > p(IX.cylinder_stroke_m) + 0.01 or abs(s[1]) > 0.1:
        ok = False
    # A bristle never deflects much beyond its presliding displacement (|z_ss| <= x_ps): far beyond is a
    # numerical failure, not friction.
    # A frictionless part (Fs = Fc = 0) has no bristle force, its z just integrates v: not checked.
    spool_rubs = max(p(IX.friction_breakaway_spool_n), p(IX.friction_coulomb_spool_n)) > 0.0
    rod_rubs = max(p(IX.friction_breakaway_rod_n), p(IX.friction_coulomb_rod_n)) > 0.0
    if (spool_rubs and abs(s[8]) > 100.0 * p(IX.friction_presliding_displacement_spool_m)) or (
            rod_rubs and abs(s[9]) > 100.0 * p(IX.friction_presliding_displacement_rod_m)):
        ok = False
    return ok
