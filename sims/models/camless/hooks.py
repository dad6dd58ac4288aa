"""What ``camless`` hands to the shared block loop (sims.core.block_loop): one lane is one (variant, actuator)
pair with the engine's two states and the actuator's five (rhs.py says why that split is exact).

- the Jacobian approximation and its block solve: the engine's (theta, omega) block, the spool's diagonal,
  and the actuator's (p1, p2, x, v) arrowhead with the velocity as hub;
- the state events: the valve command switches when the measured crank angle crosses the switching
  window's bounds; ``next_state_event`` predicts the crossing so that a step lands just past it, and
  ``extra_update`` latches the new command at the end of that step;
- the camless metrics and monitors as the lane's own accumulators (``N_EXTRA_ACCUMULATORS``, ``extra_*``),
  weighted by the step and interpolated inside it; ``model.run_kernel`` reduces a variant's eight lanes.

The physics is in rhs.py and engine.py.
"""
import math

from ...components._jit import jit
from ...core import metrics as M
from ...core.ros2 import arrowhead3_solve
from .engine import piston_drop, sin_cos, wrap_cycle_deg, wrap_positive_deg
from .metrics import (
    S_EVENT_LIFT, S_POS_BAND, S_POS_DELAY, S_PRS_BAND, S_PRS_DELAY, S_START,
)
from .rhs import (
    ACT0, AP_ACTIVE, AP_CLOSE, AP_CLOSE_LEAD, AP_OPEN, AP_OPEN_LEAD, AP_PISTON_CLEARANCE, AP_STROKE, AP_SUPPLY,
    D_ACCEL, D_ALPHA, D_CONTACT, D_INV_RAMP, D_LATCH, DEG, FR, IX, K_DECAL, N_DERIVED, N_LANE_OUTPUTS, N_PARAMS, N_STATES, RPM, FIRING_PHASE_DEG,
    contact_state, crank_angle, cylinder, engine_speed, cylinder_sin_cos, derive, engine_rhs, lane_initial_state, lane_outputs, lane_rhs,
    lane_sound, lift_sensor_offset, measured_cycle_deg, select4, state_command,
)

# Typical magnitude of each state (the scale of atol): crank-angle drift 0.01 rad and speed change 1 rad/s (the
# valves' timing: 1e-3 rad is 3 us at 3000 rpm, 0.1 % of stroke at a 4 m/s valve speed), spool 0.1 mm,
# pressures 10 MPa, lift 1 mm, valve speed 1 m/s.
STATE_SCALE = (1e-2, 1.0, 1e-4, 1e7, 1e7, 1e-3, 1.0)
STROKE_ROW = IX.stroke_m
N_OUTPUTS = N_LANE_OUTPUTS
COMMAND_OUTPUT = N_LANE_OUTPUTS - 1  # the spare slot: camless has no command channel
FAULT_ROWS = FR

# camless's metrics are all its own (extra_*): the block loop leaves out the tracking metrics' per-step update.
TRACKING_METRICS = False
# The camless settings follow the tracking ones in the kernel's settings vector (model.run_kernel).
SETTINGS_OFFSET = len(M.SETTINGS)

# Event location of the valve switches (next_state_event). From farther than TAU_CLOSE_S the step lands
# TAU_CLOSE_S / 2 short of the predicted crossing, so that the last prediction is made from within
# TAU_CLOSE_S, where the neglected third-order term of the crank angle, jerk x tau^3 / 6, is below
# 1e-9 deg (jerk < 1e9 deg/s^3 here: the torque swing of Table 1 over a few degrees); the landing step then
# ends TAU_SNAP_S past the crossing (the switch is that late: the valve moves < 4 nm in it). Both are far
# below any time scale of the model (the spool's 0.3 ms); tests/test_camless.py checks that a 10x
# smaller TAU_SNAP_S does not move the results.
TAU_CLOSE_S = 2e-5
TAU_SNAP_S = 1e-9


@jit
def initial_state(blk, lane, stride, command_ma, supply_factor):
    return lane_initial_state(blk, lane, stride)


@jit
def rhs(blk, lane, stride, t, command_ma, supply_factor, dump_open, s):
    """The lane's rhs at the latched valve command and contact branch (constant over a step; next_state_event)."""
    return lane_rhs(blk, lane, stride, t, blk[lane + D_LATCH * stride], blk[lane + D_CONTACT * stride], s)


@jit
def w_factor(gh, j, c):
    """W = I - gh A with A: the engine's (theta' = omega, omega's friction damping), the spool's diagonal,
    and the (p1, p2, x, v) arrowhead (hub v: chamber stiffness on the diagonal, pressure-velocity and
    position-velocity couplings as spokes; x' = v exactly)."""
    return (gh, 1.0 / (1.0 - gh * j[1]), 1.0 / (1.0 - gh * j[2]), 1.0 / (1.0 - gh * j[3]), 1.0 / (1.0 - gh * j[4]),
            1.0 - gh * j[6], -gh * c[0], -gh * c[1], -gh * c[2], -gh * c[3], -gh * c[4])


@jit
def w_solve(fac, r):
    gh, w_omega, w_spool, ia1, ia2, ah, w1h, w2h, wh1, wh2, wh3 = fac
    x_omega = r[1] * w_omega
    k1, k2, k3, k4 = arrowhead3_solve(ia1, ia2, 1.0, ah, w1h, w2h, -gh, wh1, wh2, wh3, r[3], r[4], r[5], r[6])
    return (r[0] + gh * x_omega, x_omega, r[2] * w_spool, k1, k2, k3, k4)


@jit
def project(blk, lane, stride, y):
    return y


@jit
def outputs(blk, lane, stride, t, command_ma, supply_factor, dump_open, s):
    return lane_outputs(blk, lane, stride, t, s)


@jit
def numerically_sound(blk, lane, stride, s):
    return lane_sound(blk, lane, stride, s)


@jit
def monitor(blk, lane, stride, t, command_ma, supply_factor, s):
    """The tracking monitors' inputs (lift, lift, valve speed, 0, 0), which the block loop reads at the start;
    camless declares TRACKING_METRICS = False, so they are never updated, and model.run_kernel discards them."""
    return (s[5], s[5], s[6], 0.0, 0.0)


@jit
def command_delay(blk, lane, stride):
    return 0.0


@jit
def crank_offset_rate(blk, lane, stride, t):
    """d/dt of the crank-sensor error [deg/s]: nonzero while a decalibration drift ramps (steps land on its
    onset and end, so it is constant over a step)."""
    def p(i):
        return blk[lane + i * stride]
    onset = p(IX.fault_decalibration_onset_s)
    ramp = p(IX.fault_decalibration_ramp_s)
    if ramp > 0.0 and onset <= t < onset + ramp:
        return p(IX.fault_decalibration_severity) * p(D_INV_RAMP + K_DECAL) * p(IX.decal_crank_offset_deg)
    return 0.0


@jit
def first_crossing(d, v, a):
    """Smallest tau > 0 with d + v tau + a tau^2 / 2 = 0 (+inf if none): when a quantity now d away from a
    bound, moving at v and accelerating at a, reaches it (the root form without cancellation)."""
    half = 0.5 * a
    if half == 0.0:
        if v == 0.0:
            return math.inf
        tau = -d / v
        return tau if tau > 0.0 else math.inf
    disc = v * v - 4.0 * half * d
    if disc < 0.0:
        return math.inf
    q = -0.5 * (v + math.copysign(math.sqrt(disc), v))
    r1 = q / half
    r2 = d / q if q != 0.0 else math.inf
    best = math.inf
    if r1 > 0.0:
        best = r1
    if r2 > 0.0 and r2 < best:
        best = r2
    return best


@jit
def _landing(t, tau):
    """Where a step ends for a switch predicted tau ahead: from farther than TAU_CLOSE_S, TAU_CLOSE_S / 2
    short of it (to predict again from close); from closer, TAU_SNAP_S past it."""
    if tau > TAU_CLOSE_S:
        return t + tau - 0.5 * TAU_CLOSE_S
    return t + tau + TAU_SNAP_S


@jit
def next_state_event(blk, lane, stride, t, s):
    """Where the lane's step must end at the latest: just past the predicted next switch of its valve
    command or of its contact branch (both switch on a state crossing; the rhs reads them latched).

    Valve command: the latch is 0 outside the switching window and 1 inside (rhs.valve_command); the
    next switch is the crossing of the window's next bound B = target - lead x omega by the measured
    angle m: the gap B - m (deg, ahead along the cycle) closes at the rate omega + lead alpha + the
    sensor's drift rate, and its curvature is alpha (the engine's acceleration at t, seat 001 eqs. 1-2).
    Contact: the lift's crossing of the seat (0) or the stop (stroke) from x, v and the valve's
    acceleration over the last step.
    """
    ao = lane + ACT0 * stride
    if blk[ao + AP_ACTIVE * stride] < 0.5:
        return math.inf
    theta = crank_angle(blk, lane, stride, t, s[0])
    omega = engine_speed(blk, lane, stride, s[1])
    alpha = blk[lane + D_ALPHA * stride]
    is_open = blk[lane + D_LATCH * stride] > 0.5
    lead = blk[ao + AP_CLOSE_LEAD * stride] if is_open else blk[ao + AP_OPEN_LEAD * stride]
    target = blk[ao + AP_CLOSE * stride] if is_open else blk[ao + AP_OPEN * stride]
    gap = wrap_positive_deg(target - lead * omega * DEG - measured_cycle_deg(blk, lane, stride, t, theta))
    rate = (omega + lead * alpha) * DEG + crank_offset_rate(blk, lane, stride, t)
    tau = first_crossing(-gap, rate, alpha * DEG)
    x = s[5]
    v = s[6]
    a = blk[lane + D_ACCEL * stride]
    contact = blk[lane + D_CONTACT * stride]
    stroke = blk[ao + AP_STROKE * stride]
    if contact < -0.5 or contact > 0.5:  # leaving the seat (rising through 0) or the stop (falling through stroke)
        tau_c = first_crossing(x - (0.0 if contact < -0.5 else stroke), v, a)
    else:  # reaching the seat or the stop
        tau_c = min(first_crossing(x, v, a), first_crossing(x - stroke, v, a))
    return min(_landing(t, tau), _landing(t, tau_c))


# --- the camless metrics and monitors, per lane (model.run_kernel reduces a variant's lanes) -------------
(X_RPM_INTEGRAL, X_MEASURED_TIME, X_CYCLE, X_CYCLE_T0, X_CYC_MIN, X_CYC_MAX, X_RIPPLE, X_MEASURED_CYCLES,
 X_PEAK, X_WINDOW, X_OPENED, X_CLOSED, X_LIFT_MIN, X_OPEN_ERR, X_CLOSE_ERR, X_SEAT_V, X_INTERF,
 X_POS_SINCE, X_POS_ALARM, X_PRS_SINCE, X_PRS_ALARM, X_ACTIVE, X_LATCH) = range(23)
N_EXTRA_ACCUMULATORS = 23
# What a lane reports (rows from M.N_METRICS of the kernel's metrics_out), reduced by model.run_kernel.
LANE_METRICS = ("lift_min_m", "opening_error_deg", "closing_error_deg", "has_window", "seating_velocity_m_s",
                "interference_m", "position_alarm_s", "pressure_alarm_s", "active", "speed_mean_rpm",
                "speed_ripple_rpm")
N_LANE_METRICS = len(LANE_METRICS)


@jit
def _hermite(w, y0, y1, d0, d1):
    """Cubic Hermite interpolant at the fraction w of a step from values y0, y1 and the step x slopes d0, d1."""
    w2 = w * w
    w3 = w2 * w
    return (2.0 * w3 - 3.0 * w2 + 1.0) * y0 + (w3 - 2.0 * w2 + w) * d0 + (3.0 * w2 - 2.0 * w3) * y1 + (w3 - w2) * d1


@jit
def _hermite_crossing(y0, y1, d0, d1, level):
    """Fraction w of the step where the Hermite cubic reaches ``level`` (y0, y1 on either side): Newton from
    the chord's crossing, kept inside [0, 1]."""
    w = min(max((level - y0) / (y1 - y0), 0.0), 1.0)
    for _ in range(4):
        w2 = w * w
        slope = (6.0 * w2 - 6.0 * w) * y0 + (3.0 * w2 - 4.0 * w + 1.0) * d0 + (6.0 * w - 6.0 * w2) * y1 + (3.0 * w2 - 2.0 * w) * d1
        if slope == 0.0:
            break
        w = min(max(w - (_hermite(w, y0, y1, d0, d1) - level) / slope, 0.0), 1.0)
    return w


@jit
def _hermite_extremes(y0, y1, d0, d1):
    """(min, max) of the Hermite cubic over the step (its ends and its interior stationary points)."""
    lo = min(y0, y1)
    hi = max(y0, y1)
    # y(w) = a w^3 + b w^2 + d0 w + y0; y' = 3 a w^2 + 2 b w + d0
    a = 2.0 * (y0 - y1) + d0 + d1
    b = 3.0 * (y1 - y0) - 2.0 * d0 - d1
    qa = 3.0 * a
    qb = 2.0 * b
    if abs(qa) > 1e-300:
        disc = qb * qb - 4.0 * qa * d0
        if disc >= 0.0:
            r = math.sqrt(disc)
            for w in ((-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa)):
                if 0.0 < w < 1.0:
                    v = _hermite(w, y0, y1, d0, d1)
                    lo = min(lo, v)
                    hi = max(hi, v)
    elif abs(qb) > 1e-300:
        w = -d0 / qb
        if 0.0 < w < 1.0:
            v = _hermite(w, y0, y1, d0, d1)
            lo = min(lo, v)
            hi = max(hi, v)
    return lo, hi


@jit
def extra_start(blk, lane, stride, acc, s):
    for k in range(N_EXTRA_ACCUMULATORS):
        blk[acc + k * stride] = 0.0
    for slot in (X_CYCLE, X_CYCLE_T0, X_RIPPLE, X_INTERF):
        blk[acc + slot * stride] = -math.inf
    for slot in (X_LIFT_MIN, X_POS_ALARM, X_PRS_ALARM):
        blk[acc + slot * stride] = math.inf
    blk[acc + X_POS_SINCE * stride] = -1.0
    blk[acc + X_PRS_SINCE * stride] = -1.0
    blk[acc + X_ACTIVE * stride] = blk[lane + (ACT0 + AP_ACTIVE) * stride]
    blk[acc + X_LATCH * stride] = blk[lane + D_LATCH * stride]


@jit
def extra_update(blk, lane, stride, acc, settings, t0, t1, s0, s1):
    """The lane's metrics over one accepted step [t0, t1] (s0, s1: the states at its ends), then the valve
    command's switch if the step landed on one (the latch the next step's rhs reads).

    Between the ends the crank angle and the speed are the cubic Hermite interpolants of (theta, omega) and
    (omega, alpha), the lift that of (x, v): the metrics' crossing times and extremes are interpolated to
    the method's accuracy, not to the chord's.
    """
    def x_(slot):
        return blk[acc + slot * stride]

    def put(slot, value):
        blk[acc + slot * stride] = value
    h = t1 - t0
    start = settings[SETTINGS_OFFSET + S_START]
    measured = t0 >= start - 1e-12  # steps land on the start of the measurement (model.run_kernel's events)
    # --- engine: mean speed (integral of the Hermite cubic), ripple per engine cycle of cylinder 1 --------
    alpha0 = blk[lane + D_ALPHA * stride]
    theta0 = crank_angle(blk, lane, stride, t0, s0[0])
    theta1 = crank_angle(blk, lane, stride, t1, s1[0])
    w0 = engine_speed(blk, lane, stride, s0[1])
    w1 = engine_speed(blk, lane, stride, s1[1])
    _ft, alpha1, _j, _a, _p = engine_rhs(blk, lane, stride, theta1, w1)
    blk[lane + D_ALPHA * stride] = alpha1
    if measured:
        put(X_RPM_INTEGRAL, x_(X_RPM_INTEGRAL) + RPM * (0.5 * h * (w0 + w1) + h * h * (alpha0 - alpha1) / 12.0))
        put(X_MEASURED_TIME, x_(X_MEASURED_TIME) + h)
    cycle = math.floor((theta1 * DEG + 360.0) / 720.0)
    rpm1 = w1 * RPM
    if cycle != x_(X_CYCLE):
        if x_(X_CYCLE_T0) >= start - 1e-12 and x_(X_CYCLE) > -math.inf:
            put(X_RIPPLE, max(x_(X_RIPPLE), x_(X_CYC_MAX) - x_(X_CYC_MIN)))
            put(X_MEASURED_CYCLES, x_(X_MEASURED_CYCLES) + 1.0)
        put(X_CYCLE, cycle)
        put(X_CYCLE_T0, t1)
        put(X_CYC_MIN, rpm1)
        put(X_CYC_MAX, rpm1)
    else:
        lo, hi = _hermite_extremes(w0, w1, h * alpha0, h * alpha1)
        put(X_CYC_MIN, min(x_(X_CYC_MIN), lo * RPM))
        put(X_CYC_MAX, max(x_(X_CYC_MAX), hi * RPM))

    # --- the valve: the command that was in effect over the step, and the switches it landed on -----------
    in_effect = blk[lane + D_LATCH * stride]
    cmd1 = state_command(blk, lane, stride, t1, s1)
    blk[lane + D_LATCH * stride] = cmd1
    blk[lane + D_CONTACT * stride] = contact_state(s1[5], blk[lane + (ACT0 + AP_STROKE) * stride])
    blk[lane + D_ACCEL * stride] = (s1[6] - s0[6]) / h
    put(X_LATCH, cmd1)
    if x_(X_ACTIVE) < 0.5 or not measured:
        return
    ao = lane + ACT0 * stride
    x0 = s0[5]
    x1 = s1[5]
    v0 = s0[6]
    v1 = s1[6]
    thr = settings[SETTINGS_OFFSET + S_EVENT_LIFT]
    if cmd1 > in_effect:  # switched open: a new activation window
        if x_(X_WINDOW) > 0.0:
            put(X_LIFT_MIN, min(x_(X_LIFT_MIN), x_(X_PEAK)))
            if x_(X_OPENED) < 0.5:
                put(X_OPEN_ERR, math.inf)
            if x_(X_CLOSED) < 0.5:
                put(X_CLOSE_ERR, math.inf)
        put(X_WINDOW, 1.0)
        put(X_PEAK, x1)
        put(X_OPENED, 0.0)
        put(X_CLOSED, 0.0)
    put(X_PEAK, max(x_(X_PEAK), x1))
    phase = select4(cylinder(blk, lane, stride), FIRING_PHASE_DEG)
    if (x0 < thr <= x1) or (x0 >= thr > x1):
        w = _hermite_crossing(x0, x1, h * v0, h * v1, thr)
        angle = wrap_cycle_deg(_hermite(w, theta0, theta1, h * w0, h * w1) * DEG - phase)
        opening = x1 > x0
        slot = X_OPEN_ERR if opening else X_CLOSE_ERR
        err = wrap_cycle_deg(angle - blk[ao + (AP_OPEN if opening else AP_CLOSE) * stride])
        if abs(err) > abs(x_(slot)):
            put(slot, err)
        put(X_OPENED if opening else X_CLOSED, 1.0)
    if x0 > 0.0 >= x1:
        w = _hermite_crossing(x0, x1, h * v0, h * v1, 0.0)
        put(X_SEAT_V, max(x_(X_SEAT_V), abs(v0 + w * (v1 - v0))))
    sin_t, cos_t = sin_cos(theta1)
    s_c, c_c = cylinder_sin_cos(int(cylinder(blk, lane, stride) + 0.5), sin_t, cos_t)
    drop = piston_drop(blk[lane + IX.crank_radius_m * stride], blk[lane + IX.conrod_length_m * stride], s_c, c_c)
    put(X_INTERF, max(x_(X_INTERF), x1 - drop - blk[ao + AP_PISTON_CLEARANCE * stride]))
    # monitors: delay-qualified alarms on the deviation, linear over the step, under the command in effect
    stroke = blk[ao + AP_STROKE * stride]
    m0 = x0 + lift_sensor_offset(blk, lane, stride, t0)
    m1 = x1 + lift_sensor_offset(blk, lane, stride, t1)
    off0 = stroke - m0 if in_effect > 0.5 else m0
    off1 = stroke - m1 if in_effect > 0.5 else m1
    M._alarm(blk, acc, stride, X_POS_ALARM, X_POS_SINCE, t0, t1, off0, off1,
             settings[SETTINGS_OFFSET + S_POS_BAND] * stroke, settings[SETTINGS_OFFSET + S_POS_DELAY])
    p_s = blk[ao + AP_SUPPLY * stride]
    hold0 = abs(p_s - s0[4]) if in_effect < 0.5 else 0.0
    hold1 = abs(p_s - s1[4]) if in_effect < 0.5 else 0.0
    M._alarm(blk, acc, stride, X_PRS_ALARM, X_PRS_SINCE, t0, t1, hold0, hold1,
             settings[SETTINGS_OFFSET + S_PRS_BAND], settings[SETTINGS_OFFSET + S_PRS_DELAY])


@jit
def extra_finalize(blk, acc, stride, settings, t_end, out, col):
    """LANE_METRICS into out[M.N_METRICS:, col] (NaN if the lane failed numerically)."""
    def x_(slot):
        return blk[acc + slot * stride]
    failed = blk[acc - (M.N_ACCUMULATORS - M.A_FAILED) * stride] > 0.0
    lift = x_(X_LIFT_MIN)
    open_err = x_(X_OPEN_ERR)
    if x_(X_WINDOW) > 0.0 and x_(X_LATCH) < 0.5:  # the last window's command has fallen: its opening is complete
        lift = min(lift, x_(X_PEAK))
        if x_(X_OPENED) < 0.5:
            open_err = math.inf
    t_measured = x_(X_MEASURED_TIME)
    values = (lift, open_err, x_(X_CLOSE_ERR), x_(X_WINDOW), x_(X_SEAT_V), x_(X_INTERF), x_(X_POS_ALARM),
              x_(X_PRS_ALARM), x_(X_ACTIVE), x_(X_RPM_INTEGRAL) / t_measured if t_measured > 0.0 else math.nan,
              x_(X_RIPPLE) if x_(X_MEASURED_CYCLES) > 0.0 else math.nan)
    for k in range(N_LANE_METRICS):
        out[M.N_METRICS + k, col] = math.nan if failed else values[k]
