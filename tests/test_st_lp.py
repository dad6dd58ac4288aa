"""st_lp model: fast core against the stiff reference, textbook and hand-calculated values."""
import math

import numpy as np

from sims.core.solver import Solver
import pytest
from numba import set_num_threads

from sims.models import get_model
from sims.profiles import build_profile
from sims.reference import solve_reference
from sims.simulate import run_kernel, metric_settings, simulate

MODEL = get_model("st_lp")
T = MODEL.table
STROKE = T.by_name["stroke_m"].default

PERTURBED = {  # parameter: relative spread of the random variants (within the table's ranges)
    "supply_pressure_pa": 0.15, "oil_bulk_modulus_pa": 0.3, "entrained_air_fraction": 0.3, "spool_spring_rate_n_m": 0.1, "spool_damping_n_s_m": 0.3,
    "spool_port_width_m": 0.3, "cylinder_damping_n_s_m": 0.5, "friction_coulomb_rod_n": 0.5, "guide_mass_kg": 0.3,
    "closing_spring_rate_n_m": 0.2, "closing_spring_preload_n": 0.2, "ih_time_constant_s": 0.3, "dead_volume_cap_m3": 0.3,
}


def random_variants(rng, n):
    return {k: T.by_name[k].default * (1 + s * rng.uniform(-1, 1, n)) for k, s in PERTURBED.items()}


def test_fast_core_matches_stiff_reference_on_consecutive_ramps(rng):
    n = 20
    result = simulate("st_lp", "consecutive_ramps", n_variants=n, overrides=random_variants(rng, n),
                      record=tuple(range(n)), sample_rate_hz=200)
    assert (result.status == 0).all()
    worst = 0.0
    for i in range(n):
        trace = result.traces[i]
        ref, stats = solve_reference("st_lp", result.params[:, i], result.profile, trace.time_s.to_numpy(),
                                     method="LSODA", rtol=1e-8, atol_scale=1e-9)
        assert stats["success"]
        worst = max(worst, np.max(np.abs(ref[:, 0] - trace.position_m.to_numpy())))
    assert worst < 0.001 * STROKE  # 0.1 % of stroke


def test_fast_core_matches_stiff_reference_on_a_trip():
    result = simulate("st_lp", "trip", n_variants=1, sample_rate_hz=2000)
    trace = result.traces[0]
    ref, stats = solve_reference("st_lp", result.params[:, 0], result.profile, trace.time_s.to_numpy(),
                                 method="Radau", rtol=1e-9, atol_scale=1e-10)
    assert stats["success"]
    assert result.solver.adaptive  # the default: error control, no fixed step
    assert np.max(np.abs(ref[:, 0] - trace.position_m.to_numpy())) < 0.001 * STROKE
    # Fail-safe: the spring closes the valve within the trip window.
    assert 0.0 < result.metrics.trip_closure_time_s[0] < 0.5


def mixture_bulk_modulus(p_gauge, air, p_atm=101325.0, beta_oil=1.6e9):
    """Oil with free air x0 (volume share at 1 atm) compressed isothermally to P = p + p_atm, written from the
    volumes: V = V_L + V_G0 p_atm / P, beta = -V dP/dV = (V_L + V_G) / (V_L / beta_L + V_G / P)."""
    v_l, v_g = 1.0 - air, air * p_atm / (p_gauge + p_atm)
    return (v_l + v_g) / (v_l / beta_oil + v_g / (p_gauge + p_atm))


@pytest.mark.parametrize("air, air_fault", [(0.0, 0.0), (0.01, 0.0), (0.01, 1.0)])
def test_hydraulic_natural_frequency_matches_merritt(air, air_fault):
    """Spool locked at centre, no friction, no load spring: w_h = sqrt((A1^2 beta1/V1 + A2^2 beta2/V2) / M)
    (Merritt sec. 6.3), beta_i the chamber's bulk modulus at its pressure: the air-free oil's without air,
    the mixture's with 1 % free air (written from the volumes), and the air_entrainment fault's signature:
    at severity 1 the free air is 1 % + air_entrainment_fraction (9 %), and the frequency falls to the one
    of that mixture."""
    p = {n: T.by_name[n].default for n in T.names}
    overrides = {"entrained_air_fraction": air, "fault_air_entrainment_severity": air_fault,
        "fault_spool_sticking_severity": 1.0, "fault_spool_sticking_jam": 1.0, "fault_spool_sticking_onset_s": 0.0,
        "spool_clearance_conductance_m3_s_pa": 0.0, "friction_coulomb_rod_n": 0.0, "friction_breakaway_rod_n": 0.0,
        "cylinder_damping_n_s_m": 0.0, "closing_spring_rate_n_m": 0.0,
        # excitation: a 10 % preload drop at t = 0.2 s, a force step on the locked hydraulic spring
        "fault_spring_loss_severity": 0.1, "fault_spring_loss_onset_s": 0.2,
    }
    result = simulate("st_lp", "hold", n_variants=1, overrides=overrides, dt_s=2e-6, duration_s=0.3,
                      profile_settings={"level": 0.5}, record=(0,))
    trace = result.traces[0]
    t = trace.time_s.to_numpy()
    y = trace.position_m.to_numpy()
    sel = t > 0.2
    yd = y[sel] - y[sel].mean()
    crossings = t[sel][1:][(yd[:-1] < 0) & (yd[1:] >= 0)]
    f_sim = (len(crossings) - 1) / (crossings[-1] - crossings[0])
    # Hand calculation at y = 25 mm.
    a1 = math.pi / 4 * p["piston_diameter_m"] ** 2
    a2 = a1 - math.pi / 4 * p["rod_diameter_m"] ** 2
    y0 = 0.5 * p["stroke_m"]
    v1 = p["dead_volume_cap_m3"] + a1 * y0
    v2 = p["dead_volume_rod_m3"] + a2 * (p["cylinder_stroke_m"] - y0)
    ratio = p["lever_valve_arm_m"] / p["lever_rod_arm_m"]
    mass = p["rod_mass_kg"] + p["lever_inertia_kg_m2"] / p["lever_rod_arm_m"] ** 2 + p["guide_mass_kg"] * ratio ** 2
    p1, p2 = trace.p1_pa.to_numpy()[sel].mean(), trace.p2_pa.to_numpy()[sel].mean()
    air_total = air + air_fault * p["air_entrainment_fraction"]
    beta1 = mixture_bulk_modulus(p1, air_total, beta_oil=p["oil_bulk_modulus_pa"])
    beta2 = mixture_bulk_modulus(p2, air_total, beta_oil=p["oil_bulk_modulus_pa"])
    w_h = math.sqrt((beta1 * a1 ** 2 / v1 + beta2 * a2 ** 2 / v2) / mass)
    assert f_sim == pytest.approx(w_h / (2 * math.pi), rel=0.02)


@pytest.mark.parametrize("current_ma,expected_frac", [(4.0, 0.0), (12.0, 0.5), (20.0, 1.0)])
def test_steady_state_command_map(current_ma, expected_frac):
    result = simulate("st_lp", "hold", n_variants=1, profile_settings={"level": (current_ma - 4) / 16, "seconds": 4.0})
    final = result.metrics.final_position_m[0]
    assert final == pytest.approx(expected_frac * STROKE, abs=0.005 * STROKE)


def test_chamber_pressure_conserved_with_all_ports_closed():
    """Spool jammed at centre, no leakage anywhere: the oil in each chamber is conserved, so
    p changes only by -beta dV / V as the rod settles (Merritt eq. 2-37)."""
    overrides = {"fault_spool_sticking_severity": 1.0, "fault_spool_sticking_jam": 1.0,
                 "spool_clearance_conductance_m3_s_pa": 0.0, "piston_leakage_m3_s_pa": 0.0, "entrained_air_fraction": 0.0}
    result = simulate("st_lp", "hold", n_variants=1, overrides=overrides, dt_s=1e-5, duration_s=1.0,
                      profile_settings={"level": 0.5}, record=(0,))
    tr = result.traces[0]
    p = {n: T.by_name[n].default for n in T.names}
    a1 = math.pi / 4 * p["piston_diameter_m"] ** 2
    v1_0 = p["dead_volume_cap_m3"] + a1 * tr.position_m.iloc[0]
    v1 = p["dead_volume_cap_m3"] + a1 * tr.position_m.to_numpy()
    beta = p["oil_bulk_modulus_pa"]  # no air: constant
    predicted = tr.p1_pa.iloc[0] - beta * np.log(v1 / v1_0)  # closed chamber, constant beta
    assert np.max(np.abs(tr.p1_pa.to_numpy() - predicted)) < 0.002 * (tr.p1_pa.max() - tr.p1_pa.min() + 1e3)


def test_deenergisation_closes_valve_and_load_pin_reads_moving_weight():
    """The load pin sits between rod and lever (seed 000 sec. 4): at rest it reads the weight of what is
    above it, lever and guide reflected to the rod (seed 000 eq. 2), not the rod's own (issue 16)."""
    result = simulate("st_lp", "deenergisation", n_variants=1, record=(0,))
    tr = result.traces[0]
    p = {n: T.by_name[n].default for n in T.names}
    weight = p["gravity_m_s2"] * (p["lever_mass_kg"] * p["lever_cog_arm_m"] / p["lever_rod_arm_m"]
                                  + p["guide_mass_kg"] * p["lever_valve_arm_m"] / p["lever_rod_arm_m"])
    assert abs(tr.position_m.iloc[-1]) < 0.001 * STROKE
    assert abs(tr.p_supply_pa.iloc[-1]) < 1.0
    assert tr.force_n.iloc[-1] == pytest.approx(weight, rel=0.005)
    # and the pressure force has vanished: the end stop carries the weight
    assert abs(tr.force_pressure_n.iloc[-1]) < 0.01 * weight


def _metrics_for(params, block=32, threads=None, record=()):
    prof = build_profile("consecutive_ramps", duration_s=6.0)
    if threads:
        set_num_threads(threads)
    m, status, _c, traces, _st = run_kernel("st_lp", params, prof, Solver(), metric_settings(prof, model="st_lp"), record,
                                            None, block)
    return (m, status, traces) if record else (m, status)


def test_bitwise_identical_across_block_size_order_and_threads(rng):
    """Block 32: 32 variants on the block's 32 lanes; 8: 8 on 16 (padding lanes); 64 and the default 256: 50
    variants on 32 lanes, so lanes take a second variant when their first finishes (lane refill). The metrics
    and the traces of refilled variants (40, 49) are bitwise those of block 32."""
    n = 50
    params = T.build(n, random_variants(rng, n))
    ref, _, ref_traces = _metrics_for(params, block=32, threads=2, record=(3, 40, 49))
    for block in (8, 16, 64, 256):
        m, _, traces = _metrics_for(params, block=block, record=(3, 40, 49))
        assert np.array_equal(m, ref, equal_nan=True), block
        assert np.array_equal(traces, ref_traces, equal_nan=True), block
    order = rng.permutation(n)
    m, _ = _metrics_for(params[:, order])
    assert np.array_equal(m, ref[:, order], equal_nan=True)
    m1, _ = _metrics_for(params, threads=1)
    set_num_threads(2)
    assert np.array_equal(m1, ref, equal_nan=True)


def _scheduled_idle(attempts, n_lanes=32, w=16, compact=True):
    """Idle lane-attempts of one block predicted from each variant's attempt count, by the block loop's rules
    written out again: chunks of w lanes; a chunk with an in-flight lane attempts all w; a finished lane takes
    the block's next variant (in lane order); with none left, the in-flight lanes of the higher chunks move
    into the lower chunks' free lanes when that empties a chunk (``compact``)."""
    n = len(attempts)
    n_lanes = min(n_lanes, -(-n // w) * w)
    left = [attempts[j] if j < n else 0 for j in range(n_lanes)]
    busy = [j < n for j in range(n_lanes)]
    next_var, idle = min(n, n_lanes), 0
    while any(busy):
        for c in range(n_lanes // w):
            lanes = range(c * w, (c + 1) * w)
            if any(busy[l] for l in lanes):
                idle += sum(not busy[l] for l in lanes)
                for l in lanes:
                    left[l] -= busy[l]
        for l in range(n_lanes):
            if busy[l] and left[l] == 0:
                busy[l] = next_var < n
                if busy[l]:
                    left[l] = attempts[next_var]
                    next_var += 1
        active = sum(busy)
        keep = -(-active // w)
        used = len({l // w for l in range(n_lanes) if busy[l]})
        if compact and next_var >= n and keep < used:
            for src in range(keep * w, n_lanes):
                if busy[src]:
                    dst = busy.index(False)
                    busy[dst], left[dst], busy[src] = True, left[src], False
    return idle


def test_tail_compaction_moves_lanes_into_one_chunk(rng):
    """At a block's tail the in-flight lanes of chunk 2 move into chunk 1's free lanes, so the total of idle
    lane-attempts is the one the loop's rules predict from the variants' own attempt counts with the move
    (and fewer than without it), while the metrics stay bitwise those of 16-variant blocks (no second chunk)."""
    n = 48
    params = T.build(n, random_variants(rng, n))
    prof = build_profile("consecutive_ramps", duration_s=6.0)
    settings = metric_settings(prof, model="st_lp")
    m, _s, _c, _t, stats = run_kernel("st_lp", params, prof, Solver(), settings, (), None, 48)
    attempts = list((stats["steps_accepted"] + stats["steps_rejected"]).astype(int))
    predicted = _scheduled_idle(attempts)
    assert predicted < _scheduled_idle(attempts, compact=False)
    assert int(stats["idle_attempts"].sum()) == predicted
    single_chunk, _s, _c, _t, _st = run_kernel("st_lp", params, prof, Solver(), settings, (), None, 16)
    assert np.array_equal(m, single_chunk, equal_nan=True)


def test_block_size_from_the_run():
    """At most 256 variants a block, at least the loop's 32 lanes, else 2 blocks per thread (by hand, 2 threads:
    ceil(200 / 4) = 50, ceil(1000 / 4) = 250, ceil(1500 / 4) = 375; 1 thread: ceil(300 / 2) = 150)."""
    from sims.core.tracking import block_size
    set_num_threads(2)
    assert [block_size(n) for n in (100, 200, 1000, 10000)] == [32, 50, 250, 256]
    assert block_size(1500, cap=512) == 375
    set_num_threads(1)
    assert block_size(300) == 150
    set_num_threads(2)


def test_nan_variant_is_flagged_and_neighbours_unchanged(rng):
    """40 variants on one block's 32 lanes: the NaN variant's lane fails at once and takes variant 32."""
    n = 40
    params = T.build(n, random_variants(rng, n))
    clean, status_clean = _metrics_for(params, block=256)
    broken = params.copy()
    broken[T.names.index("oil_bulk_modulus_pa"), 5] = np.nan
    m, status = _metrics_for(broken, block=256)
    assert status[5] == 1 and status_clean[5] == 0
    assert np.isnan(m[:, 5]).all()
    keep = np.arange(n) != 5
    assert np.array_equal(m[:, keep], clean[:, keep], equal_nan=True)
    assert (status[keep] == 0).all()


def test_backlash_lowers_the_lift_by_half_the_play_and_the_load_by_the_spring():
    """A play b in the rod-lever pin, held shut by the linkage's load (sims.components.lever.backlash_driven_position):
    the valve lift is (y - b/2) b_arm / a at every sample (the lever geometry, not a fitted figure), and in the
    holds, above the seat, the load pin reads k (b_arm / a)^2 b/2 less (the spring sees the lower lift; rate k at
    the guide). With b = 0 the lift is y b_arm / a bit for bit."""
    b = 2e-3
    ratio = T.by_name["lever_valve_arm_m"].default / T.by_name["lever_rod_arm_m"].default
    k = T.by_name["closing_spring_rate_n_m"].default
    prof = {"level": 0.5, "seconds": 2.0}
    plain = simulate("st_lp", "hold", n_variants=1, profile_settings=prof, record=(0,), sample_rate_hz=200).traces[0]
    play = simulate("st_lp", "hold", n_variants=1, profile_settings=prof, record=(0,), sample_rate_hz=200,
                    overrides={"lever_backlash_m": b}).traces[0]
    assert np.array_equal(plain["valve_lift_m"].to_numpy(), plain["position_m"].to_numpy() * ratio)
    np.testing.assert_allclose(play["valve_lift_m"], (play["position_m"] - 0.5 * b) * ratio, rtol=0, atol=1e-12)
    settled = plain["time_s"].to_numpy() > 1.0
    drop = (plain["force_n"] - play["force_n"]).to_numpy()[settled]
    assert drop == pytest.approx(k * ratio ** 2 * 0.5 * b, rel=0.01)
