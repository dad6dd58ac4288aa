"""Vectorised fixed-step kernel of ``camless``: N engine variants, eight valve actuators each.

Integrator: ROS2 (sims.core.ros2, Verwer et al. 1999), a W-method, so the
matrix A may be any approximation of the Jacobian. A is block diagonal here:
the engine's (theta, omega) with the speed's friction damping on the
diagonal, and per actuator the spool lag on the diagonal plus the
(p1, p2, x, v) block as an arrowhead with the velocity as hub: the chamber
pressures' orifice stiffness (diagonal), the pressure-velocity coupling of
the hydraulic resonance and the position-velocity coupling of spring, seat
and stop (spokes). With A block diagonal ROS2 decomposes exactly into the
engine step followed by each actuator's step (the actuators read the
engine's stage values), which the kernel exploits: the engine does not
depend on the valves.

Layout (see rhs.py): per chunk of W = 16 variants a variant region (row
stride W) and an actuator region (row stride W8 = 8 W: the eight actuators of
the 16 variants side by side). The step is two SIMD loops with compile-time
strides and no calls: the engine loop over 16 lanes (it also writes each
actuator's stage inputs: measured crank angle, speed, cylinder pressure),
then the actuator loop over 128 lanes. Metrics, monitors and the health check
follow in a scalar loop. Blocks run in parallel (``prange``), each its whole
time loop, so a variant's arithmetic never depends on its neighbours.
"""
import math

import numpy as np
from numba import njit, prange

from ...components._jit import jit
from ...core import metrics as core_metrics
from ...core.ros2 import GAMMA, arrowhead3_solve
from . import rhs as R
from .engine import piston_drop, sin_cos, wrap_cycle_deg
from .metrics import (
    N_METRICS, S_EVENT_LIFT, S_POS_BAND, S_POS_DELAY, S_PRS_BAND, S_PRS_DELAY, S_START,
)
from ...faults import fault_level
from .rhs import (
    A_ACC, A_IN, A_STATE, AA_ANGLE_PREV, AA_CLOSE_ERR, AA_CLOSED, AA_CMD_PREV, AA_CMD_T, AA_INTERF, AA_LIFT_MIN,
    AA_OPEN_ERR, AA_OPENED, AA_PEAK, AA_POS_ALARM, AA_POS_SINCE, AA_PRS_ALARM, AA_PRS_SINCE, AA_SEAT_V, AA_V_PREV,
    AA_WINDOW, AA_X_PREV, AP_ACTIVE, AP_CLOSE, AP_OPEN, AP_PISTON_CLEARANCE, AP_STROKE, AP_SUPPLY, DEG,
    EA_CYC_MAX, EA_CYC_MIN, EA_CYCLE, EA_CYCLE_T0, EA_FAILED, EA_MEASURED_CYCLES, EA_N, EA_RIPPLE, EA_SUM_RPM, IX,
    N_ACT, N_ACT_ACC, N_ACT_STATES, N_ENGINE_ACC, N_OUTPUTS, N_PARAMS, N_STATES, NA_ROWS, NV_ROWS, OUT_VALVE0,
    N_VALVE_OUT, V_ACC, V_OMEGA, V_THETA, V_THETA_PREV, actuator_forces, actuator_initial_state, actuator_rhs,
    actuator_sound, crank_offset_deg, cylinder_sin_cos, engine_rhs, engine_sound,
    valve_command,
)

W = 16
W8 = N_ACT * W
CHUNK = NV_ROWS * W + NA_ROWS * W8
INF = math.inf
RPM = 30.0 / math.pi

# Typical magnitude of each state, for the reference solver's absolute tolerances.
STATE_SCALE = (1.0, 100.0) + (1e-4, 1e7, 1e7, 1e-3, 1.0) * N_ACT


@jit
def _vo(lane):
    return (lane // W) * CHUNK + lane % W


@jit
def _ao(lane):
    """Offset of actuator 0 of a variant lane (actuator a is at + a * W, rows at stride W8)."""
    return (lane // W) * CHUNK + NV_ROWS * W + lane % W


@jit
def _write_inputs(blk, ab, stage, angles, omega, pressures, offset_deg):
    """Engine values a stage of the actuators reads: measured cycle angle, speed, cylinder pressure."""
    r = ab + (A_IN + 3 * stage) * W8
    for c in range(4):
        m = wrap_cycle_deg(angles[c] + offset_deg)
        for k in range(2):
            o = r + (2 * c + k) * W
            blk[o] = m
            blk[o + W8] = omega
            blk[o + 2 * W8] = pressures[c]


@jit
def _reset_engine_acc(blk, base, stride):
    for k in range(N_ENGINE_ACC):
        blk[base + k * stride] = 0.0
    blk[base + EA_CYCLE * stride] = -INF
    blk[base + EA_CYCLE_T0 * stride] = -INF
    blk[base + EA_RIPPLE * stride] = -INF


@jit
def _reset_actuator_acc(blk, base, stride):
    for k in range(N_ACT_ACC):
        blk[base + k * stride] = 0.0
    blk[base + AA_LIFT_MIN * stride] = INF
    blk[base + AA_SEAT_V * stride] = 0.0
    blk[base + AA_INTERF * stride] = -INF
    blk[base + AA_POS_ALARM * stride] = INF
    blk[base + AA_PRS_ALARM * stride] = INF
    blk[base + AA_POS_SINCE * stride] = -1.0
    blk[base + AA_PRS_SINCE * stride] = -1.0


@jit
def initialise_variant(blk, vo, vs, ao0, a_step, as_, operating, table_pa):
    """Derived rows, engine and actuator initial states, metric slots of one variant."""
    R.derive(blk, vo, vs, ao0, a_step, as_, operating[0], operating[1], table_pa)
    theta = operating[3]
    omega = operating[2]
    blk[vo + V_THETA * vs] = theta
    blk[vo + V_OMEGA * vs] = omega
    blk[vo + V_THETA_PREV * vs] = theta
    _reset_engine_acc(blk, vo + V_ACC * vs, vs)
    _f, _fo, _j, angles, _pc = engine_rhs(blk, vo, vs, theta, omega)
    offset = crank_offset_deg(blk, vo, vs, 0.0)
    for a in range(N_ACT):
        ao = ao0 + a * a_step
        cmd = valve_command(blk, ao, as_, wrap_cycle_deg(angles[a // 2] + offset), omega)
        s0 = actuator_initial_state(blk, ao, as_, cmd)
        for k in range(N_ACT_STATES):
            blk[ao + (A_STATE + k) * as_] = s0[k]
        base = ao + A_ACC * as_
        _reset_actuator_acc(blk, base, as_)
        blk[base + AA_X_PREV * as_] = s0[3]
        blk[base + AA_ANGLE_PREV * as_] = angles[a // 2]
        blk[base + AA_CMD_PREV * as_] = cmd


@jit
def _update_metrics(blk, vo, ao0, settings, t, t_prev):
    """Advance one variant's metric slots by one step (true physics for the metrics, measured for the monitors)."""
    acc = vo + V_ACC * W
    theta = blk[vo + V_THETA * W]
    omega = blk[vo + V_OMEGA * W]
    theta_prev = blk[vo + V_THETA_PREV * W]
    start = settings[S_START]
    rpm = omega * RPM
    if t >= start:
        blk[acc + EA_SUM_RPM * W] += rpm
        blk[acc + EA_N * W] += 1.0
    # Engine cycles of cylinder 1 (720 degrees from start_deg = -360): ripple = max - min speed within a cycle.
    cycle = math.floor((theta * DEG + 360.0) / 720.0)
    if cycle != blk[acc + EA_CYCLE * W]:
        if blk[acc + EA_CYCLE_T0 * W] >= start - 1e-12 and blk[acc + EA_CYCLE * W] > -INF:
            ripple = blk[acc + EA_CYC_MAX * W] - blk[acc + EA_CYC_MIN * W]
            blk[acc + EA_RIPPLE * W] = max(blk[acc + EA_RIPPLE * W], ripple)
            blk[acc + EA_MEASURED_CYCLES * W] += 1.0
        blk[acc + EA_CYCLE * W] = cycle
        blk[acc + EA_CYCLE_T0 * W] = t
        blk[acc + EA_CYC_MIN * W] = rpm
        blk[acc + EA_CYC_MAX * W] = rpm
    else:
        blk[acc + EA_CYC_MIN * W] = min(blk[acc + EA_CYC_MIN * W], rpm)
        blk[acc + EA_CYC_MAX * W] = max(blk[acc + EA_CYC_MAX * W], rpm)

    sin_t, cos_t = sin_cos(theta)
    theta_deg = theta * DEG
    offset = crank_offset_deg(blk, vo, W, t)
    lift_offset = blk[vo + IX.lift_sensor_offset_m * W] + fault_level(
        t, blk[vo + IX.fault_decalibration_severity * W], blk[vo + IX.fault_decalibration_onset_s * W],
        blk[vo + R.V_INV_RAMP_DC * W]) * blk[vo + IX.decal_lift_offset_m * W]
    thr = settings[S_EVENT_LIFT]
    for a in range(N_ACT):
        ao = ao0 + a * W
        if blk[ao + AP_ACTIVE * W8] < 0.5:
            continue
        c = a // 2
        base = ao + A_ACC * W8
        x = blk[ao + (A_STATE + 3) * W8]
        v = blk[ao + (A_STATE + 4) * W8]
        p2 = blk[ao + (A_STATE + 2) * W8]
        x_prev = blk[base + AA_X_PREV * W8]
        v_prev = blk[base + AA_V_PREV * W8]
        ang_prev = blk[base + AA_ANGLE_PREV * W8]
        ang = R.cycle_angle_of(c, theta_deg)
        d_ang = ang - ang_prev
        if d_ang < -360.0:
            d_ang += 720.0
        cmd = valve_command(blk, ao, W8, wrap_cycle_deg(ang + offset), omega)
        stroke = blk[ao + AP_STROKE * W8]
        if t >= start:
            if cmd > blk[base + AA_CMD_PREV * W8]:  # switched open: a new activation window
                if blk[base + AA_WINDOW * W8] > 0.0:
                    blk[base + AA_LIFT_MIN * W8] = min(blk[base + AA_LIFT_MIN * W8], blk[base + AA_PEAK * W8])
                    if blk[base + AA_OPENED * W8] < 0.5:
                        blk[base + AA_OPEN_ERR * W8] = INF
                    if blk[base + AA_CLOSED * W8] < 0.5:
                        blk[base + AA_CLOSE_ERR * W8] = INF
                blk[base + AA_WINDOW * W8] = 1.0
                blk[base + AA_PEAK * W8] = x
                blk[base + AA_OPENED * W8] = 0.0
                blk[base + AA_CLOSED * W8] = 0.0
                blk[base + AA_CMD_T * W8] = t
            blk[base + AA_PEAK * W8] = max(blk[base + AA_PEAK * W8], x)
            if x_prev < thr <= x:
                phi = (thr - x_prev) / (x - x_prev)
                err = wrap_cycle_deg(ang_prev + phi * d_ang - blk[ao + AP_OPEN * W8])
                if abs(err) > abs(blk[base + AA_OPEN_ERR * W8]):
                    blk[base + AA_OPEN_ERR * W8] = err
                blk[base + AA_OPENED * W8] = 1.0
            if x_prev >= thr > x:
                phi = (x_prev - thr) / (x_prev - x)
                err = wrap_cycle_deg(ang_prev + phi * d_ang - blk[ao + AP_CLOSE * W8])
                if abs(err) > abs(blk[base + AA_CLOSE_ERR * W8]):
                    blk[base + AA_CLOSE_ERR * W8] = err
                blk[base + AA_CLOSED * W8] = 1.0
            if x_prev > 0.0 >= x:
                phi = x_prev / (x_prev - x)
                blk[base + AA_SEAT_V * W8] = max(blk[base + AA_SEAT_V * W8], abs(v_prev + phi * (v - v_prev)))
            s_c, c_c = cylinder_sin_cos(c, sin_t, cos_t)
            drop = piston_drop(blk[vo + IX.crank_radius_m * W], blk[vo + IX.conrod_length_m * W], s_c, c_c)
            blk[base + AA_INTERF * W8] = max(blk[base + AA_INTERF * W8], x - drop - blk[ao + AP_PISTON_CLEARANCE * W8])
            measured = x + lift_offset
            band = settings[S_POS_BAND] * stroke
            off_position = (measured < stroke - band) if cmd > 0.5 else (measured > band)
            core_metrics.alarm_at_sample(blk, base, W8, AA_POS_ALARM, AA_POS_SINCE, off_position, t, settings[S_POS_DELAY])
            low_hold = (cmd < 0.5) & (abs(blk[ao + AP_SUPPLY * W8] - p2) > settings[S_PRS_BAND])
            core_metrics.alarm_at_sample(blk, base, W8, AA_PRS_ALARM, AA_PRS_SINCE, low_hold, t, settings[S_PRS_DELAY])
        blk[base + AA_X_PREV * W8] = x
        blk[base + AA_V_PREV * W8] = v
        blk[base + AA_ANGLE_PREV * W8] = ang
        blk[base + AA_CMD_PREV * W8] = cmd


@jit
def _finalize(blk, vo, ao0, out, col):
    """One variant's METRICS into out[:, col] (NaN everywhere if it failed numerically)."""
    acc = vo + V_ACC * W
    if blk[acc + EA_FAILED * W] > 0.0:
        for k in range(N_METRICS):
            out[k, col] = math.nan
        return
    lift = INF
    open_err = 0.0
    close_err = 0.0
    seat_v = 0.0
    interf = -INF
    pos_alarm = INF
    prs_alarm = INF
    windows = 0.0
    for a in range(N_ACT):
        ao = ao0 + a * W
        if blk[ao + AP_ACTIVE * W8] < 0.5:
            continue
        base = ao + A_ACC * W8
        lift_a = blk[base + AA_LIFT_MIN * W8]
        oe = blk[base + AA_OPEN_ERR * W8]
        if blk[base + AA_WINDOW * W8] > 0.0 and blk[base + AA_CMD_PREV * W8] < 0.5:
            # The last window's command has fallen: its opening is complete.
            lift_a = min(lift_a, blk[base + AA_PEAK * W8])
            if blk[base + AA_OPENED * W8] < 0.5:
                oe = INF
        if blk[base + AA_WINDOW * W8] > 0.0:
            windows += 1.0
        lift = min(lift, lift_a)
        if abs(oe) > abs(open_err):
            open_err = oe
        if abs(blk[base + AA_CLOSE_ERR * W8]) > abs(close_err):
            close_err = blk[base + AA_CLOSE_ERR * W8]
        seat_v = max(seat_v, blk[base + AA_SEAT_V * W8])
        interf = max(interf, blk[base + AA_INTERF * W8])
        pos_alarm = min(pos_alarm, blk[base + AA_POS_ALARM * W8])
        prs_alarm = min(prs_alarm, blk[base + AA_PRS_ALARM * W8])
    n = blk[acc + EA_N * W]
    out[0, col] = lift if lift < INF else math.nan
    out[1, col] = open_err if windows > 0 else math.nan
    out[2, col] = close_err if windows > 0 else math.nan
    out[3, col] = seat_v
    out[4, col] = interf if interf > -INF else math.nan
    out[5, col] = blk[acc + EA_SUM_RPM * W] / n if n > 0 else math.nan
    out[6, col] = blk[acc + EA_RIPPLE * W] if blk[acc + EA_MEASURED_CYCLES * W] > 0 else math.nan
    out[7, col] = pos_alarm
    out[8, col] = prs_alarm
    out[9, col] = math.nan


@jit
def variant_outputs(blk, vo, vs, ao0, a_step, as_, t, y, out):
    """OUTPUT_NAMES of one variant from its state vector y (N_STATES) into out."""
    theta = y[0]
    omega = y[1]
    _f, _fo, _j, angles, pcyl = engine_rhs(blk, vo, vs, theta, omega)
    sin_t, cos_t = sin_cos(theta)
    offset = crank_offset_deg(blk, vo, vs, t)
    total = 0.0
    bore = blk[vo + IX.bore_m * vs]
    for c in range(4):
        s_c, c_c = cylinder_sin_cos(c, sin_t, cos_t)
        force = R.piston_force(bore, pcyl[c], blk[vo + IX.surroundings_pressure_pa * vs])
        torque = blk[vo + (R.V_ACTIVE + c) * vs] * R.slider_crank_torque(
            force, blk[vo + IX.crank_radius_m * vs], blk[vo + R.V_RATIO * vs], s_c, c_c)
        total += torque
        o = 9 + 4 * c
        out[o] = pcyl[c]
        out[o + 1] = force
        out[o + 2] = torque
        out[o + 3] = piston_drop(blk[vo + IX.crank_radius_m * vs], blk[vo + IX.conrod_length_m * vs], s_c, c_c)
    lift_offset = blk[vo + IX.lift_sensor_offset_m * vs] + fault_level(
        t, blk[vo + IX.fault_decalibration_severity * vs], blk[vo + IX.fault_decalibration_onset_s * vs],
        blk[vo + R.V_INV_RAMP_DC * vs]) * blk[vo + IX.decal_lift_offset_m * vs]
    for a in range(N_ACT):
        ao = ao0 + a * a_step
        k0 = 2 + a * N_ACT_STATES
        s = (y[k0], y[k0 + 1], y[k0 + 2], y[k0 + 3], y[k0 + 4])
        f_act, f_gas = actuator_forces(blk, ao, as_, pcyl[a // 2], s)
        o = OUT_VALVE0 + a * N_VALVE_OUT
        out[o] = s[3]
        out[o + 1] = f_act
        out[o + 2] = f_gas
        out[o + 3] = s[1]
        out[o + 4] = s[2]
        out[o + 5] = s[0]
        out[o + 6] = valve_command(blk, ao, as_, wrap_cycle_deg(angles[a // 2] + offset), omega)
    out[0] = y[5] + lift_offset
    out[1] = y[5]
    out[2] = y[3]
    out[3] = y[4]
    out[4] = out[OUT_VALVE0 + 1]
    out[5] = blk[ao0 + AP_SUPPLY * as_]
    out[6] = angles[0]
    out[7] = omega * RPM
    out[8] = total


@jit
def _gather(blk, vo, ao0, y):
    y[0] = blk[vo + V_THETA * W]
    y[1] = blk[vo + V_OMEGA * W]
    for a in range(N_ACT):
        for k in range(N_ACT_STATES):
            y[2 + a * N_ACT_STATES + k] = blk[ao0 + a * W + (A_STATE + k) * W8]


@njit(cache=True, error_model="numpy", parallel=True)
def run_blocks(params, operating, table_pa, settings, dt, n_steps, block, record_cols, record_every, traces,
               metrics_out, status_out):
    """Integrate params.shape[1] variants (a multiple of ``block``) over n_steps of dt.

    operating: (throttle, load per cylinder [N m], initial speed [rad/s], initial crank angle [rad]);
    table_pa: seed 001 Table 1 [Pa] (8 x 4); settings: metrics.SETTINGS vector; record_cols: sorted
    variant columns whose outputs are recorded every ``record_every`` steps into traces
    (len(record_cols), N_OUTPUTS, n_samples); metrics_out (N_METRICS, n); status_out 0 ok, 1 failed.
    """
    n_blocks = params.shape[1] // block
    for b in prange(n_blocks):
        integrate_block(b * block, params, operating, table_pa, settings, dt, n_steps, block, record_cols,
                        record_every, traces, metrics_out, status_out)


@njit(cache=True, error_model="numpy")
def integrate_block(lo, params, operating, table_pa, settings, dt, n_steps, block, record_cols, record_every,
                    traces, metrics_out, status_out):
    h = dt
    gh = GAMMA * h
    n_chunks = (block + W - 1) // W
    n_lanes = n_chunks * W
    blk = np.zeros(n_chunks * CHUNK)
    for lane in range(n_lanes):
        vo = _vo(lane)
        for k in range(N_PARAMS):
            blk[vo + k * W] = params[k, lo + min(lane, block - 1)]
        initialise_variant(blk, vo, W, _ao(lane), W, W8, operating, table_pa)
    rec_first = np.searchsorted(record_cols, lo)
    rec_last = np.searchsorted(record_cols, lo + block)
    y = np.empty(N_STATES)
    o_ = np.empty(N_OUTPUTS)
    for r in range(rec_first, rec_last):
        lane = record_cols[r] - lo
        _gather(blk, _vo(lane), _ao(lane), y)
        variant_outputs(blk, _vo(lane), W, _ao(lane), W, W8, 0.0, y, o_)
        for k in range(N_OUTPUTS):
            traces[r, k, 0] = o_[k]

    for n in range(n_steps):
        t0 = n * h
        t1 = t0 + h
        # --- engine: ROS2 with the diagonal; writes the actuators' stage inputs ---------------------
        for c in range(n_chunks):
            base = c * CHUNK
            for l in range(W):  # SIMD loop, 16 lanes
                vo = base + l
                ab = base + NV_ROWS * W + l
                theta = blk[vo + V_THETA * W]
                omega = blk[vo + V_OMEGA * W]
                f_t, f_o, j_o, ang1, pc1 = engine_rhs(blk, vo, W, theta, omega)
                w_o = 1.0 / (1.0 - gh * j_o)
                k1t = f_t
                k1o = f_o * w_o
                theta2 = theta + h * k1t
                omega2 = omega + h * k1o
                f2t, f2o, _j2, ang2, pc2 = engine_rhs(blk, vo, W, theta2, omega2)
                k2t = f2t - 2.0 * k1t
                k2o = (f2o - 2.0 * k1o) * w_o
                blk[vo + V_THETA_PREV * W] = theta
                blk[vo + V_THETA * W] = theta + 1.5 * h * k1t + 0.5 * h * k2t
                blk[vo + V_OMEGA * W] = omega + 1.5 * h * k1o + 0.5 * h * k2o
                _write_inputs(blk, ab, 0, ang1, omega, pc1, crank_offset_deg(blk, vo, W, t0))
                _write_inputs(blk, ab, 1, ang2, omega2, pc2, crank_offset_deg(blk, vo, W, t1))
        # --- actuators: ROS2 with spool diagonal + (p1, p2, x, v) arrowhead ----------------------------
        for c in range(n_chunks):
            abase = c * CHUNK + NV_ROWS * W
            for L in range(W8):  # SIMD loop, 128 actuator lanes
                ao = abase + L
                r = ao + A_STATE * W8
                s = (blk[r], blk[r + W8], blk[r + 2 * W8], blk[r + 3 * W8], blk[r + 4 * W8])
                ri = ao + A_IN * W8
                f, j, cp = actuator_rhs(blk, ao, W8, t0, blk[ri], blk[ri + W8], blk[ri + 2 * W8], s)
                w0 = 1.0 / (1.0 - gh * j[0])
                ia1 = 1.0 / (1.0 - gh * j[1])
                ia2 = 1.0 / (1.0 - gh * j[2])
                ah = 1.0 - gh * j[4]
                w1h = -gh * cp[0]
                w2h = -gh * cp[1]
                w3h = -gh
                wh1 = -gh * cp[2]
                wh2 = -gh * cp[3]
                wh3 = -gh * cp[4]
                k11, k12, k13, k14 = arrowhead3_solve(ia1, ia2, 1.0, ah, w1h, w2h, w3h, wh1, wh2, wh3,
                                                      f[1], f[2], f[3], f[4])
                k10 = f[0] * w0
                s2 = (s[0] + h * k10, s[1] + h * k11, s[2] + h * k12, s[3] + h * k13, s[4] + h * k14)
                f2, _j2, _c2 = actuator_rhs(blk, ao, W8, t1, blk[ri + 3 * W8], blk[ri + 4 * W8], blk[ri + 5 * W8], s2)
                k21, k22, k23, k24 = arrowhead3_solve(ia1, ia2, 1.0, ah, w1h, w2h, w3h, wh1, wh2, wh3,
                                                      f2[1] - 2.0 * k11, f2[2] - 2.0 * k12, f2[3] - 2.0 * k13,
                                                      f2[4] - 2.0 * k14)
                k20 = (f2[0] - 2.0 * k10) * w0
                blk[r] = s[0] + 1.5 * h * k10 + 0.5 * h * k20
                blk[r + W8] = s[1] + 1.5 * h * k11 + 0.5 * h * k21
                blk[r + 2 * W8] = s[2] + 1.5 * h * k12 + 0.5 * h * k22
                blk[r + 3 * W8] = s[3] + 1.5 * h * k13 + 0.5 * h * k23
                blk[r + 4 * W8] = s[4] + 1.5 * h * k14 + 0.5 * h * k24
        # --- health check and metrics (scalar) -----------------------------------------------------------
        for lane in range(block):
            vo = _vo(lane)
            ao0 = _ao(lane)
            acc = vo + V_ACC * W
            if blk[acc + EA_FAILED * W] > 0.0:
                continue
            ok = engine_sound(blk[vo + V_THETA * W], blk[vo + V_OMEGA * W])
            for a in range(N_ACT):
                ao = ao0 + a * W
                r = ao + A_STATE * W8
                s = (blk[r], blk[r + W8], blk[r + 2 * W8], blk[r + 3 * W8], blk[r + 4 * W8])
                if not actuator_sound(blk, ao, W8, s):
                    ok = False
            if not ok:
                blk[acc + EA_FAILED * W] = 1.0
                continue
            _update_metrics(blk, vo, ao0, settings, t1, t0)
        if (n + 1) % record_every == 0:
            for r in range(rec_first, rec_last):
                lane = record_cols[r] - lo
                _gather(blk, _vo(lane), _ao(lane), y)
                variant_outputs(blk, _vo(lane), W, _ao(lane), W, W8, t1, y, o_)
                for k in range(N_OUTPUTS):
                    traces[r, k, (n + 1) // record_every] = o_[k]

    for lane in range(block):
        vo = _vo(lane)
        status_out[lo + lane] = 1 if blk[vo + (V_ACC + EA_FAILED) * W] > 0.0 else 0
        _finalize(blk, vo, _ao(lane), metrics_out, lo + lane)


# --- one variant, stride 1: the reference solver's view of the same equations ---------------------------
SINGLE_ROWS = NV_ROWS + NA_ROWS * N_ACT


@njit(cache=True, error_model="numpy")
def prepare_single(params_column, operating, table_pa):
    """Buffer of one variant (variant rows at stride 1, actuator a at NV_ROWS + a, stride 8), initialised."""
    blk = np.zeros(SINGLE_ROWS)
    for k in range(N_PARAMS):
        blk[k] = params_column[k]
    initialise_variant(blk, 0, 1, NV_ROWS, 1, N_ACT, operating, table_pa)
    return blk


@njit(cache=True, error_model="numpy")
def initial_vector(blk):
    y = np.empty(N_STATES)
    y[0] = blk[V_THETA]
    y[1] = blk[V_OMEGA]
    for a in range(N_ACT):
        for k in range(N_ACT_STATES):
            y[2 + a * N_ACT_STATES + k] = blk[NV_ROWS + a + (A_STATE + k) * N_ACT]
    return y


@njit(cache=True, error_model="numpy")
def rhs_vector(blk, t, y, out):
    """dy/dt of one variant into ``out`` (the reference solver's right-hand side)."""
    f_t, f_o, _j, angles, pcyl = engine_rhs(blk, 0, 1, y[0], y[1])
    out[0] = f_t
    out[1] = f_o
    offset = crank_offset_deg(blk, 0, 1, t)
    for a in range(N_ACT):
        k0 = 2 + a * N_ACT_STATES
        s = (y[k0], y[k0 + 1], y[k0 + 2], y[k0 + 3], y[k0 + 4])
        f, _jj, _cc = actuator_rhs(blk, NV_ROWS + a, N_ACT, t, wrap_cycle_deg(angles[a // 2] + offset), y[1],
                                   pcyl[a // 2], s)
        for k in range(N_ACT_STATES):
            out[k0 + k] = f[k]


@njit(cache=True, error_model="numpy")
def outputs_vector(blk, t, y, out):
    variant_outputs(blk, 0, 1, NV_ROWS, 1, N_ACT, t, y, out)
