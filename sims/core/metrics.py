"""Online outcome metrics and monitors, computed inside the kernel at every step.

A campaign need not store traces: each variant ends with one row of these
values. Definitions (y = the true position of the actuator, y_m = what its position sensor
reads, r = stroke x commanded fraction, e = y - r; band/threshold settings in the ``settings``
vector below). Criteria judge what the valve does, so everything but the monitors uses y; a
monitor sees only the sensor, so the position alarm uses y_m - r (a drifted LVDT moves the alarm,
not the valve; issue 16):

- tracking_error_max_m / _rms_m: max |e| and RMS e from ``metrics_start_s``.
- rise_time_s: 10 % to 90 % of the first commanded step (ISA-S51.1 / IEC 60050 351-45-...). inf if never reached.
- settling_time_s: from the step until |y - r_end| stays within ``settle_band`` x |step| (2 %). inf if never settled.
- overshoot_pct: peak excursion beyond the step target in % of the step (0 if none).
- steady_state_error_m: mean e over the final ``ss_window_s`` of the test.
- trip_closure_time_s: from the trip until y < ``trip_closed_frac`` x stroke (5 %). inf if it never closes.
- trip_flow_closure_time_s: from the trip until the flow the valve passes (st_lp: the steam-flow fraction
  of its shutters; models without a flow model: y / stroke) is below ``trip_flow_closed_frac`` (1 %) of
  full flow: what a turbine's overspeed depends on. inf if it never gets there.
- limit_cycle_reversals: velocity sign reversals beyond +-``reversal_velocity_m_s`` during settled holds.
- position_alarm_time_s: first time |y_m - r| > ``position_alarm_band`` x stroke continuously for ``position_alarm_delay_s``.
- pressure_alarm_time_s: first time the model's auxiliary check (st_lp: secondary pressure against the
  calibrated I/H map) deviates by more than ``pressure_alarm_band_pa`` for ``pressure_alarm_delay_s``.
- tracking_exceed_time_s: first time |e| > ``exceed_threshold`` x stroke (when a tracking criterion is first violated).
Times are from the start of the test; NaN where the metric does not apply to the profile
(no step, no trip); alarm/exceed times are +inf when it never happens.

A model with outcome metrics of its own (a plant: peak speed, energy let through) adds them through the
block loop's optional extra-metric hooks, built from the excursion helpers at the end of this module
(``time_above``, ``integral_after``, ``window_extremes``).
"""
import math

from ..components._jit import jit

METRICS = (
    ("tracking_error_max_m", "m", "max |position - commanded position| after metrics_start_s (true position)"),
    ("tracking_error_rms_m", "m", "RMS tracking error after metrics_start_s"),
    ("rise_time_s", "s", "10-90 % rise time of the first command step"),
    ("settling_time_s", "s", "time from the step to staying within the settling band"),
    ("overshoot_pct", "%", "overshoot beyond the step target, % of the step"),
    ("steady_state_error_m", "m", "mean tracking error over the final window"),
    ("trip_closure_time_s", "s", "time from trip until the valve is closed (below trip_closed_frac of stroke)"),
    ("limit_cycle_reversals", "1", "velocity reversals during settled holds (hunting)"),
    ("position_alarm_time_s", "s", "first position-deviation alarm (inf = none)"),
    ("pressure_alarm_time_s", "s", "first auxiliary pressure-band alarm (inf = none)"),
    ("tracking_exceed_time_s", "s", "first time the tracking error exceeds exceed_threshold (inf = never)"),
    ("final_position_m", "m", "true position at the end of the test"),
    ("trip_flow_closure_time_s", "s", "time from trip until the flow is below trip_flow_closed_frac of full flow"),
    ("final_measured_position_m", "m", "position the sensor reads at the end of the test"),
)
METRIC_NAMES = tuple(m[0] for m in METRICS)
N_METRICS = len(METRICS)

# Settings vector passed to the kernel (profile markers + metric/monitor definitions).
SETTINGS = (
    ("step_time_s", -1.0), ("step_from_frac", 0.0), ("step_to_frac", 0.0), ("trip_time_s", -1.0),
    ("metrics_start_s", 0.5), ("ss_window_start_s", 0.0), ("reversal_velocity_m_s", 2e-4),
    ("position_alarm_band", 0.03), ("position_alarm_delay_s", 0.2),
    ("pressure_alarm_band_pa", 0.15e5), ("pressure_alarm_delay_s", 0.2),
    ("exceed_threshold", 0.02), ("settle_band", 0.02), ("trip_closed_frac", 0.05), ("trip_flow_closed_frac", 0.01),
)
SETTING_NAMES = tuple(s[0] for s in SETTINGS)
(S_STEP_T, S_STEP_FROM, S_STEP_TO, S_TRIP_T, S_START, S_SS_START, S_REV_V, S_POS_BAND, S_POS_DELAY,
 S_AUX_BAND, S_AUX_DELAY, S_EXCEED, S_SETTLE, S_TRIP_CLOSED, S_TRIP_FLOW_CLOSED) = range(len(SETTINGS))

# Accumulator slots per lane (blk region after the states).
(A_ERR_MAX, A_ERR_SQ, A_ERR_N, A_T10, A_T90, A_PEAK, A_LAST_OUT, A_SS_SUM, A_SS_N, A_TRIP, A_REV, A_LAST_SIGN,
 A_POS_ALARM, A_POS_SINCE, A_AUX_ALARM, A_AUX_SINCE, A_EXCEED, A_FINAL, A_FAILED, A_PREV_Y, A_PREV_AUX,
 A_PREV_YM, A_FINAL_M, A_FLOW_TRIP, A_PREV_FLOW) = range(25)
N_ACCUMULATORS = 25
INF = math.inf


@jit
def reset_accumulators(blk, base, stride):
    for k in range(N_ACCUMULATORS):
        blk[base + k * stride] = 0.0
    for k in (A_T10, A_T90, A_TRIP, A_POS_ALARM, A_AUX_ALARM, A_EXCEED, A_FLOW_TRIP):
        blk[base + k * stride] = INF
    blk[base + A_PEAK * stride] = -INF
    blk[base + A_LAST_OUT * stride] = -INF
    blk[base + A_POS_SINCE * stride] = -1.0
    blk[base + A_AUX_SINCE * stride] = -1.0


@jit
def start(blk, base, stride, position_m, measured_m, aux_deviation, flow_fraction):
    """Values at t = 0, the left end of the first step: what ``update`` keeps of the step before."""
    for slot, value in ((A_PREV_Y, position_m), (A_PREV_YM, measured_m), (A_PREV_AUX, aux_deviation),
                        (A_PREV_FLOW, flow_fraction), (A_FINAL, position_m), (A_FINAL_M, measured_m)):
        blk[base + slot * stride] = value


@jit
def crossing(t0, t1, a0, a1, level):
    """Time in [t0, t1] where the linear a(t) from a0 to a1 reaches ``level`` (t1 if it does not move)."""
    if a1 == a0:
        return t1
    w = min(max((level - a0) / (a1 - a0), 0.0), 1.0)
    return t0 + (t1 - t0) * w


@jit
def _above_since(t0, t1, a0, a1, level):
    """First time in [t0, t1] at which the linear a(t) is above ``level`` (a1 > level assumed)."""
    if a0 > level:
        return t0
    return crossing(t0, t1, a0, a1, level)


@jit
def alarm_at_sample(blk, base, stride, slot_alarm, slot_since, violated, t, delay):
    """Delay-qualified alarm on samples of a fixed-step loop (camless): latched at the first sample at
    which the violation has lasted ``delay``."""
    if violated:
        since = blk[base + slot_since * stride]
        if since < 0.0:
            since = t
            blk[base + slot_since * stride] = t
        if t - since >= delay and blk[base + slot_alarm * stride] == INF:
            blk[base + slot_alarm * stride] = t
    else:
        blk[base + slot_since * stride] = -1.0


@jit
def _alarm(blk, base, stride, slot_alarm, slot_since, t0, t1, a0, a1, band, delay):
    """Delay-qualified alarm on a(t) = |deviation| > band, a linear over the step: latched at the
    first time the violation has lasted ``delay`` (interpolated inside the step)."""
    since = blk[base + slot_since * stride]
    if a1 > band:
        if since < 0.0:
            since = _above_since(t0, t1, a0, a1, band)
            blk[base + slot_since * stride] = since
        if t1 >= since + delay and blk[base + slot_alarm * stride] == INF:
            blk[base + slot_alarm * stride] = since + delay
    else:
        if since >= 0.0 and a0 > band:
            t_out = crossing(t0, t1, a0, a1, band)  # the violation ended inside this step
            if t_out >= since + delay and blk[base + slot_alarm * stride] == INF:
                blk[base + slot_alarm * stride] = since + delay
        blk[base + slot_since * stride] = -1.0


@jit
def update(blk, base, stride, settings, t0, t1, holding, position_m, measured_m, ref0_m, ref1_m, stroke_m,
           velocity_m_s, aux_deviation, flow_fraction):
    """Advance every accumulator of one lane over one accepted step [t0, t1].

    Between the step's ends the measured position and the reference are taken as linear (the
    integrator's dense output; its error is a quarter of the controlled error estimate, see
    sims.core.block_loop): time integrals are exact for that, crossing and alarm times are
    interpolated inside the step. ``position_m`` is the true position at t1 and ``measured_m`` what
    the sensor reads, the values at t0 are the ones stored by the previous step; ``ref0_m`` / ``ref1_m``
    the reference just after t0 and just before t1 (steps end on command jumps); ``aux_deviation``
    |auxiliary - expected| and ``flow_fraction`` the flow the valve passes (of full flow) at t1.
    """
    h = t1 - t0
    y0 = blk[base + A_PREV_Y * stride]
    y1 = position_m
    e0 = y0 - ref0_m
    e1 = y1 - ref1_m
    aux0 = blk[base + A_PREV_AUX * stride]
    if t0 >= settings[S_START] - 1e-12:  # metrics_start_s is an event: steps start on it
        a0 = abs(e0)
        a1 = abs(e1)
        if a1 > blk[base + A_ERR_MAX * stride]:
            blk[base + A_ERR_MAX * stride] = a1
        if a0 > blk[base + A_ERR_MAX * stride]:
            blk[base + A_ERR_MAX * stride] = a0
        blk[base + A_ERR_SQ * stride] += h * (e0 * e0 + e0 * e1 + e1 * e1) / 3.0
        blk[base + A_ERR_N * stride] += h
        thr = settings[S_EXCEED] * stroke_m
        if a1 > thr and blk[base + A_EXCEED * stride] == INF:
            blk[base + A_EXCEED * stride] = _above_since(t0, t1, a0, a1, thr)
        m0 = abs(blk[base + A_PREV_YM * stride] - ref0_m)  # the monitor sees the sensor, not the valve
        m1 = abs(measured_m - ref1_m)
        _alarm(blk, base, stride, A_POS_ALARM, A_POS_SINCE, t0, t1, m0, m1, settings[S_POS_BAND] * stroke_m,
               settings[S_POS_DELAY])
        _alarm(blk, base, stride, A_AUX_ALARM, A_AUX_SINCE, t0, t1, aux0, aux_deviation, settings[S_AUX_BAND],
               settings[S_AUX_DELAY])
    if t0 >= settings[S_SS_START] - 1e-12:
        blk[base + A_SS_SUM * stride] += 0.5 * h * (e0 + e1)
        blk[base + A_SS_N * stride] += h
    t_step = settings[S_STEP_T]
    if t_step >= 0.0 and t0 >= t_step - 1e-12:
        y_from = settings[S_STEP_FROM] * stroke_m
        y_to = settings[S_STEP_TO] * stroke_m
        span = y_to - y_from
        if span != 0.0:
            g0 = (y0 - y_from) / span
            g1 = (y1 - y_from) / span
            if g1 >= 0.1 and blk[base + A_T10 * stride] == INF:
                blk[base + A_T10 * stride] = t0 if g0 >= 0.1 else crossing(t0, t1, g0, g1, 0.1)
            if g1 >= 0.9 and blk[base + A_T90 * stride] == INF:
                blk[base + A_T90 * stride] = t0 if g0 >= 0.9 else crossing(t0, t1, g0, g1, 0.9)
            if g1 - 1.0 > blk[base + A_PEAK * stride]:
                blk[base + A_PEAK * stride] = g1 - 1.0
            band = settings[S_SETTLE] * abs(span)
            d0 = abs(y0 - y_to)
            d1 = abs(y1 - y_to)
            if d1 > band:
                blk[base + A_LAST_OUT * stride] = t1
            elif d0 > band:
                blk[base + A_LAST_OUT * stride] = crossing(t0, t1, d0, d1, band)
    t_trip = settings[S_TRIP_T]
    if t_trip >= 0.0 and t0 >= t_trip - 1e-12 and blk[base + A_TRIP * stride] == INF:
        closed = settings[S_TRIP_CLOSED] * stroke_m
        if y1 < closed:
            blk[base + A_TRIP * stride] = (t0 if y0 < closed else crossing(t0, t1, y0, y1, closed)) - t_trip
    if t_trip >= 0.0 and t0 >= t_trip - 1e-12 and blk[base + A_FLOW_TRIP * stride] == INF:
        q0 = blk[base + A_PREV_FLOW * stride]
        q_closed = settings[S_TRIP_FLOW_CLOSED]
        if flow_fraction < q_closed:
            blk[base + A_FLOW_TRIP * stride] = (t0 if q0 < q_closed else crossing(t0, t1, q0, flow_fraction, q_closed)) - t_trip
    if holding > 0.5:
        v_th = settings[S_REV_V]
        sign = blk[base + A_LAST_SIGN * stride]
        if velocity_m_s > v_th:
            if sign < 0.0:
                blk[base + A_REV * stride] += 1.0
            blk[base + A_LAST_SIGN * stride] = 1.0
        elif velocity_m_s < -v_th:
            if sign > 0.0:
                blk[base + A_REV * stride] += 1.0
            blk[base + A_LAST_SIGN * stride] = -1.0
    else:
        blk[base + A_LAST_SIGN * stride] = 0.0
    start(blk, base, stride, y1, measured_m, aux_deviation, flow_fraction)  # this step's end: the next one's start


@jit
def finalize(blk, base, stride, settings, t_end, out, col):
    """Write the METRICS of one lane into out[:, col] (NaN everywhere if the lane failed numerically)."""
    if blk[base + A_FAILED * stride] > 0.0:
        for k in range(N_METRICS):
            out[k, col] = math.nan
        return
    n = blk[base + A_ERR_N * stride]  # seconds of metric window integrated
    out[0, col] = blk[base + A_ERR_MAX * stride] if n > 0 else math.nan
    out[1, col] = math.sqrt(max(blk[base + A_ERR_SQ * stride], 0.0) / n) if n > 0 else math.nan
    t_step = settings[S_STEP_T]
    if t_step >= 0.0:
        t10 = blk[base + A_T10 * stride]
        t90 = blk[base + A_T90 * stride]
        out[2, col] = t90 - t10 if t90 < INF else INF
        last_out = blk[base + A_LAST_OUT * stride]
        # Still outside the band at the last sample: never settled within the test.
        out[3, col] = INF if last_out >= t_end - 1e-9 else max(last_out - t_step, 0.0)
        out[4, col] = max(blk[base + A_PEAK * stride], 0.0) * 100.0
    else:
        out[2, col] = math.nan
        out[3, col] = math.nan
        out[4, col] = math.nan
    n_ss = blk[base + A_SS_N * stride]
    out[5, col] = blk[base + A_SS_SUM * stride] / n_ss if n_ss > 0 else math.nan
    out[6, col] = blk[base + A_TRIP * stride] if settings[S_TRIP_T] >= 0.0 else math.nan
    out[7, col] = blk[base + A_REV * stride]
    out[8, col] = blk[base + A_POS_ALARM * stride]
    out[9, col] = blk[base + A_AUX_ALARM * stride]
    out[10, col] = blk[base + A_EXCEED * stride]
    out[11, col] = blk[base + A_FINAL * stride]
    out[12, col] = blk[base + A_FLOW_TRIP * stride] if settings[S_TRIP_T] >= 0.0 else math.nan
    out[13, col] = blk[base + A_FINAL_M * stride]


# --- excursion metrics: building blocks for a model's own online metrics -------------------------------
# A model whose outcome is a plant quantity (a speed, a power) rather than a tracking error declares
# ``N_EXTRA_ACCUMULATORS`` and ``extra_start`` / ``extra_update`` / ``extra_finalize`` in its hooks.py
# (sims.core.block_loop renders the calls for it only) and composes them from these, each over the
# linear dense output of one accepted step [t0, t1] (a0 at t0, a1 at t1).

@jit
def time_above(t0, t1, a0, a1, level):
    """Time [s] inside [t0, t1] during which the linear a(t) is above ``level``."""
    if a0 > level and a1 > level:
        return t1 - t0
    if a0 <= level and a1 <= level:
        return 0.0
    tc = crossing(t0, t1, a0, a1, level)
    return t1 - tc if a1 > level else tc - t0


@jit
def integral_after(t0, t1, a0, a1, start_s):
    """Integral of the linear a(t) over [max(t0, start_s), t1] (0 if the step ends before start_s)."""
    if t1 <= start_s:
        return 0.0
    if t0 >= start_s:
        return 0.5 * (t1 - t0) * (a0 + a1)
    a_start = a0 + (a1 - a0) * (start_s - t0) / (t1 - t0)
    return 0.5 * (t1 - start_s) * (a_start + a1)


@jit
def window_extremes(blk, at_min, at_max, t0, start_s, a1):
    """Keep min and max of a signal (at buffer offsets at_min, at_max) at the ends of the steps that start
    at or after ``start_s``."""
    if t0 >= start_s - 1e-12:
        if a1 < blk[at_min]:
            blk[at_min] = a1
        if a1 > blk[at_max]:
            blk[at_max] = a1
