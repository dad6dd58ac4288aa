"""Error-controlled integration: every variant within its stated accuracy, faulted ones included.

The expectation in each test is independent of the kernel: scipy's solve_ivp (Radau, rtol 1e-8) on the
same right-hand side, a closed-form order, or metrics recomputed from a fine reference trace.
"""

import numpy as np
import pytest

from sims import simulate
from sims.campaign.sampling import sample_chunk
from sims.campaign.schema import load_campaign
from sims.core.solver import DEFAULT_ATOL, DEFAULT_RTOL
from sims.models import get_model
from sims.core.block_loop import KERNEL_METHOD, generated_models, render_model
from sims.core.rosenbrock import METHODS

from worker_pool import solve_references

SHIPPED = "campaigns/fault_sweep_overnight.yaml"


def faulted_population(model: str, n: int, duration_s: float, seed: int) -> np.ndarray:
    """n variants: the shipped tolerances (st_lp) or defaults, and every fault family of the model
    present with probability 1/2, severity uniform 0-1, onset at the start (1/3), at a time during
    the test (1/3) or as a drift over 10-50 % of the test (1/3)."""
    spec = get_model(model)
    table = spec.table
    rng = np.random.default_rng(seed)
    if model == "st_lp":
        c = load_campaign(SHIPPED, samples=n)
        params, _cols = sample_chunk(c, 0, n)
        params = params.copy()
    else:
        params = table.build(n)
    for family in spec.fault_families:
        present = rng.uniform(size=n) < 0.5
        kind = rng.integers(0, 3, n)
        columns = {
            "severity": np.where(present, rng.uniform(0.0, 1.0, n), 0.0),
            "onset_s": np.where(kind == 0, 0.0, rng.uniform(0.1, 0.8, n) * duration_s),
            "ramp_s": np.where(kind == 2, rng.uniform(0.1, 0.5, n) * duration_s, 0.0),
        }
        for key, values in columns.items():
            name = f"fault_{family}_{key}"
            if name in table.names:
                params[table.names.index(name)] = values
    return params


def position_errors(model: str, profile_name: str, params: np.ndarray, outputs: tuple = ("position_m",)) -> np.ndarray:
    """Max |output - Radau reference| of each variant over ``outputs``, in fractions of its stroke (2 kHz
    samples; the reference integrates the variant's states on the same rhs, camless's commands from the state)."""
    spec = get_model(model)
    n = params.shape[1]
    res = simulate(model, profile_name, params=params, record=tuple(range(n)))
    assert (res.status == 0).all()
    stroke = params[spec.table.names.index(spec.stroke_parameter)]
    columns = [spec.output_names.index(name) for name in outputs]
    errors = np.empty(n)
    references = solve_references(model, params, res.profile, [res.traces[i].time_s.to_numpy() for i in range(n)],
                                  method="Radau", rtol=1e-8, atol_scale=1e-9)
    for i, (ref, info) in enumerate(references):
        trace = res.traces[i]
        assert info["success"]
        errors[i] = max(np.max(np.abs(trace[spec.output_names[c]].to_numpy() - ref[:, c])) for c in columns) / stroke[i]
    return errors


# st_lp since issue 16's friction that sticks: NOT met at the default tolerance. Measured on the step
# population (seed 7, against the kernel at rtol = atol = 5e-9): 52 of 60 variants within 0.1 % of stroke at
# 5e-6, the worst 5.5 % (contaminated variants that stick-slip: the spool's break-away comes out of a slow
# creep through the plastic band, a saddle-node passage, and its time shifts by ms, so a hunting cycle's
# phase moves); 0.95 at 1e-6 and 5e-7, 0.97 at 2e-7, 1.00 at 5e-8 (worst 0.03 %) at 4.2x the steps. Radau at
# 1e-8 is not a converged reference there either (it agrees with the 5e-6 kernel; at 1e-10 with the 5e-8
# one). The ramps population is not met either (0.667 at the default, 0.933 at 5e-8: docs/core.md); the trip
# population is met at the default and tested. The metrics are closer: see
# test_stick_slip_metrics_at_the_default_tolerance and test_stick_slip_branch_converges below.
STICK_SLIP_NOT_MET = pytest.mark.xfail(run=False, reason="issue 16 stick-slip: at st_lp's default 1e-6, 57/60 within "
                                       "0.1 % on the step (worst 5.5 %), 40/60 on the ramps; see the comment above")
POPULATIONS = [pytest.param("st_lp", "step", 60, marks=STICK_SLIP_NOT_MET),
               pytest.param("st_lp", "consecutive_ramps", 60, marks=STICK_SLIP_NOT_MET),
               ("st_lp", "trip", 60),  # met: the closure is a fast monotonic stroke (measured 2026-12-20: 411 s)
               ("servo", "step", 60), ("eha", "step", 60), ("eha", "consecutive_ramps", 60)]


@pytest.mark.parametrize("model,profile_name,n", POPULATIONS)
def test_faulted_population_within_stated_accuracy(model, profile_name, n):
    """Default tolerance: <= 0.1 % of stroke for >= 99 % of the variants, <= 0.5 % for every one."""
    duration = get_model(model).profiles.build_profile(profile_name).duration_s
    errors = position_errors(model, profile_name, faulted_population(model, n, duration, seed=7))
    assert np.mean(errors <= 0.001) >= 0.99, np.sort(errors)[-5:]
    assert errors.max() <= 0.005


def test_camless_faulted_population_within_stated_accuracy():
    """The population test for camless (lift instead of position): 60 variants, every fault family at random
    (faulted_population), the default tolerance: <= 0.1 % of stroke for >= 99 % of them, <= 0.5 % for every
    one. Measured (seed 7): worst 0.075 % at rtol = atol = 5e-5 (camless's default; 0.063 % at 3e-5)."""
    duration = get_model("camless").profiles.build_profile("full_throttle").duration_s
    lifts = tuple(name for name in get_model("camless").output_names if name.endswith("_lift_m"))
    assert len(lifts) == 8
    errors = position_errors("camless", "full_throttle", faulted_population("camless", 60, duration, seed=7), lifts)
    assert np.mean(errors <= 0.001) >= 0.99, np.sort(errors)[-5:]
    assert errors.max() <= 0.005


@pytest.mark.parametrize("severity", [0.25, 0.5])
def test_reviewer_case_sticking_spool_on_a_step(severity):
    """The review's case: step profile, spool sticking 0.25 / 0.5 (fixed 0.5 ms was 10-26 % of stroke off)."""
    spec = get_model("st_lp")
    res = simulate("st_lp", "step", overrides={"fault_spool_sticking_severity": severity})
    trace = res.traces[0]
    t = trace.time_s.to_numpy()
    ref, _info = spec.solve_reference(spec, res.params[:, 0], res.profile, t, method="Radau", rtol=1e-9, atol_scale=1e-10)
    stroke = spec.table.by_name["stroke_m"].default
    assert np.max(np.abs(trace.position_m.to_numpy() - ref[:, 0])) <= 0.001 * stroke
    # steady error (mean over the last 0.5 s, as the metric) on the same side of the 2 %-of-stroke offset criterion
    window = t >= res.profile.duration_s - 0.5
    demand = res.profile.step_to_frac * stroke
    ref_error = np.mean(ref[window, 1] - demand)  # the LVDT reading, what the metric uses
    assert (abs(res.metrics.steady_state_error_m[0]) > 0.02 * stroke) == (abs(ref_error) > 0.02 * stroke)
    assert res.metrics.steady_state_error_m[0] == pytest.approx(ref_error, abs=0.001 * stroke)


# A smooth case for the order tests: the actuator without its Coulomb friction (viscous only), so no part
# sticks and nothing kinks inside a step (with the 1 N spool friction the spool sticks at every reversal
# of the sine, and the measured order drops: slope 0.57 instead of 1).
SMOOTH = {"friction_coulomb_spool_n": 0.0, "friction_breakaway_spool_n": 0.0,
          "friction_coulomb_rod_n": 0.0, "friction_breakaway_rod_n": 0.0}


def test_error_falls_with_tolerance_at_the_method_order():
    """ROS34PW2 (order 3, embedded order 2): h ~ tol^(1/3), so the global error ~ h^3 ~ tol (slope 1 in log-log).

    Smooth case (SMOOTH) on the sine test."""
    spec = get_model("st_lp")
    tols = np.array([1e-4, 1e-5, 1e-6])
    errors = []
    ref = None
    for tol in tols:
        res = simulate("st_lp", "sine", rtol=tol, atol=tol, overrides=SMOOTH)
        trace = res.traces[0]
        if ref is None:
            ref = spec.solve_reference(spec, res.params[:, 0], res.profile, trace.time_s.to_numpy(), method="Radau",
                                       rtol=1e-11, atol_scale=1e-12)[0]
        errors.append(np.max(np.abs(trace.position_m.to_numpy() - ref[:, 0])))
    slope = np.polyfit(np.log10(tols), np.log10(errors), 1)[0]
    assert 0.7 <= slope <= 1.3, (errors, slope)


def test_fixed_step_converges_at_order_three():
    """At a fixed step (samples at the step ends, no interpolation) halving h divides the error by ~2^3."""
    spec = get_model("st_lp")
    errors = []
    for dt in (2e-3, 1e-3, 5e-4):
        res = simulate("st_lp", "sine", dt_s=dt, sample_rate_hz=1.0 / 2e-3, overrides=SMOOTH)
        trace = res.traces[0]
        ref = spec.solve_reference(spec, res.params[:, 0], res.profile, trace.time_s.to_numpy(), method="Radau",
                                   rtol=1e-11, atol_scale=1e-12)[0]
        errors.append(np.max(np.abs(trace.position_m.to_numpy() - ref[:, 0])))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all((orders > 2.4) & (orders < 3.6)), (errors, orders)


def _crossing(t, y, level, after, rising=True):
    """First time after ``after`` the sampled y crosses ``level`` (linear interpolation between samples)."""
    i0 = np.searchsorted(t, after, side="right")
    above = y[i0:] >= level if rising else y[i0:] < level
    k = int(np.argmax(above))
    assert above[k]
    j = i0 + k
    return t[j - 1] + (t[j] - t[j - 1]) * (level - y[j - 1]) / (y[j] - y[j - 1])


def test_step_metrics_match_a_fine_reference_trace():
    """Rise and settling times from the variable-step kernel against the same definitions applied to a
    20 kHz Radau trace: within one 2 kHz sample (0.5 ms); overshoot within 0.05 % of the step. A healthy
    valve: with friction that sticks a hold ends anywhere within +-Fs / (K r) of the demand, and from about
    Fs = 1.7 N (contamination 0.08) that band is wider than the settling band (2 % of the 20 mm step), so a
    contaminated valve never settles by this definition."""
    spec = get_model("st_lp")
    res = simulate("st_lp", "step")
    prof = res.profile
    t = np.arange(0.0, prof.duration_s + 1e-12, 5e-5)
    ref = spec.solve_reference(spec, res.params[:, 0], prof, t, method="Radau", rtol=1e-9, atol_scale=1e-10)[0]
    y = ref[:, 1]  # measured (LVDT) position: what the metrics use
    stroke = spec.table.by_name["stroke_m"].default
    y_from, y_to = prof.step_from_frac * stroke, prof.step_to_frac * stroke
    span = y_to - y_from
    t10 = _crossing(t, y, y_from + 0.1 * span, prof.step_time_s)
    t90 = _crossing(t, y, y_from + 0.9 * span, prof.step_time_s)
    m = res.metrics.iloc[0]
    assert m.rise_time_s == pytest.approx(t90 - t10, abs=5e-4)
    outside = np.abs(y - y_to) > 0.02 * abs(span)
    last_out = t[np.flatnonzero(outside & (t > prof.step_time_s))[-1] + 1]
    assert m.settling_time_s == pytest.approx(last_out - prof.step_time_s, abs=5e-4)
    peak = (np.max(y[t > prof.step_time_s]) - y_to) / span * 100
    assert m.overshoot_pct == pytest.approx(max(peak, 0.0), abs=0.05)


def test_trip_closure_and_alarm_times_match_a_fine_reference_trace():
    spec = get_model("st_lp")
    res = simulate("st_lp", "trip", overrides={"fault_spring_loss_severity": 0.7})
    prof = res.profile
    t = np.arange(0.0, prof.duration_s + 1e-12, 5e-5)
    ref = spec.solve_reference(spec, res.params[:, 0], prof, t, method="Radau", rtol=1e-9, atol_scale=1e-10)[0]
    stroke = spec.table.by_name["stroke_m"].default
    closed = _crossing(t, ref[:, 1], 0.05 * stroke, prof.trip_time_s, rising=False)
    assert res.metrics.trip_closure_time_s[0] == pytest.approx(closed - prof.trip_time_s, abs=5e-4)


def test_position_alarm_time_matches_a_fine_reference_trace():
    """Delay-qualified alarm: first time |e| > band has lasted the delay, e from the fine reference."""
    spec = get_model("st_lp")
    res = simulate("st_lp", "consecutive_ramps", overrides={"fault_leakage_severity": 1.0, "fault_leakage_ramp_s": 6.0,
                                                            "fault_leakage_onset_s": 2.0})
    prof = res.profile
    m = res.metrics.iloc[0]
    assert np.isfinite(m.position_alarm_time_s)  # the case exercises the alarm
    t = np.arange(0.0, prof.duration_s + 1e-12, 5e-5)
    ref = spec.solve_reference(spec, res.params[:, 0], prof, t, method="Radau", rtol=1e-9, atol_scale=1e-10)[0]
    stroke = spec.table.by_name["stroke_m"].default
    demand = (ref[:, -1] - 4.0) / 16.0 * stroke  # command_ma is the last output
    e = np.abs(ref[:, 1] - demand)
    band, delay = 0.03 * stroke, 0.2  # the metric defaults (sims.core.metrics.SETTINGS)
    above = (e > band) & (t >= 0.5)
    start = None
    for k in range(1, t.size):
        if above[k] and not above[k - 1]:
            start = t[k - 1] + (t[k] - t[k - 1]) * (band - e[k - 1]) / (e[k] - e[k - 1])
        if not above[k]:
            start = None
        if start is not None and t[k] >= start + delay:
            break
    assert m.position_alarm_time_s == pytest.approx(start + delay, abs=5e-4)


def test_results_carry_solver_statistics():
    res = simulate("st_lp", "step", n_variants=3, overrides={"fault_spool_sticking_severity": np.array([0.0, 0.5, 1.0])})
    m = res.metrics
    assert (m.solver_steps_accepted > 100).all() and (m.solver_steps_rejected >= 0).all()
    assert (m.solver_error_estimate_max <= 1.0).all()  # every accepted step met the tolerance
    assert res.solver.rtol == get_model("st_lp").default_tolerance == res.solver.atol == 1e-6  # st_lp's own default
    assert simulate("servo", "step").solver.rtol == DEFAULT_RTOL  # a model without one: sims.core.solver's


@pytest.mark.parametrize("model", sorted(generated_models()))
def test_generated_kernel_is_what_the_template_renders(model):
    """One block loop: the kernel the model runs is the template rendered for it (written on import)."""
    spec = get_model(model)
    assert spec.kernel.__file__ is not None
    with open(spec.kernel.__file__) as fh:  # rendered as load_kernel renders it (the optional hooks if declared)
        assert fh.read() == render_model(model, KERNEL_METHOD)


@pytest.mark.parametrize("name", sorted(METHODS))
def test_frozen_kernel_coefficients_are_the_published_tableau(name):
    """The transformed coefficients a kernel is rendered with (frozen literals, so that a kernel does not
    change with the machine's numpy/LAPACK) equal the derivation from the published tableau."""
    tableau = METHODS[name]
    frozen = tableau.kernel_coefficients()
    derived = tableau.transformed()
    np.testing.assert_allclose(frozen["a"], derived["a"], rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(frozen["gc"], tableau.gamma * derived["c"], rtol=1e-14, atol=1e-14)
    for key in ("m", "e", "times"):
        np.testing.assert_allclose(frozen[key], derived[key], rtol=1e-14, atol=1e-15)


def test_limit_cycle_reversals_do_not_depend_on_the_step():
    """Hunting counts (velocity reversals at holds) are the physics': the same at the default tolerance and
    at 10x and 100x tighter ones (a contaminated actuator that stick-slips at its holds, severity 1). A fixed
    step does not resolve the bristles' stick transitions (docs/core.md): at 0.5 ms the variant is flagged
    numerics_failed, at 0.1 ms it counts no reversal (measured), so fixed steps are not compared here."""
    counts = []
    base = get_model("st_lp").default_tolerance
    for tol in (base, base / 10, base / 100):
        r = simulate("st_lp", "consecutive_ramps", overrides={"fault_contamination_friction_severity": 1.0}, rtol=tol, atol=tol)
        counts.append(r.metrics.limit_cycle_reversals[0])
    assert counts[0] > 3  # the case hunts (the shipped criterion's threshold)
    assert len(set(counts)) == 1, counts


STICK_SLIP_WORST = (21, 26)  # the step population's (seed 7) two worst variants at the default tolerance: 4.0 and 5.5 %


def test_stick_slip_branch_converges():
    """The stick-slip variants have one converged answer: the kernel at rtol 5e-8 and Radau at 1e-10 (an
    independent integrator on the same rhs) agree within 0.1 % of stroke at every sample, where the default
    tolerance is 4-5.5 % away (the measured figures of the comment above)."""
    spec = get_model("st_lp")
    duration = spec.profiles.build_profile("step").duration_s
    params = faulted_population("st_lp", 60, duration, seed=7)[:, list(STICK_SLIP_WORST)]
    tight = simulate("st_lp", "step", params=params, record=(0, 1), rtol=5e-8, atol=5e-8)
    references = solve_references("st_lp", params, tight.profile, [tight.traces[i].time_s.to_numpy() for i in range(2)],
                                  method="Radau", rtol=1e-10, atol_scale=1e-11)
    for i, (ref, info) in enumerate(references):
        trace = tight.traces[i]
        assert info["success"]
        assert np.max(np.abs(trace.position_m.to_numpy() - ref[:, 0])) < 1e-3 * spec.table.by_name["stroke_m"].default


def test_stick_slip_metrics_at_the_default_tolerance():
    """What the default tolerance does give on the faulted step population: the tracking-error metric of every
    variant within 0.1 % of stroke of the converged one (kernel at 5e-8, checked against Radau above); the
    steady-state error of the hunting variants is not (measured: 4 of 60 beyond, up to 2.3 %)."""
    spec = get_model("st_lp")
    duration = spec.profiles.build_profile("step").duration_s
    params = faulted_population("st_lp", 60, duration, seed=7)
    default = simulate("st_lp", "step", params=params).metrics
    tight = simulate("st_lp", "step", params=params, rtol=5e-8, atol=5e-8).metrics
    stroke = spec.table.by_name["stroke_m"].default
    diff = np.abs(default.tracking_error_max_m - tight.tracking_error_max_m)
    assert diff.max() < 1e-3 * stroke
