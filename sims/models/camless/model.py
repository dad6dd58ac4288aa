"""The camless model's entry points for the core, the CLI and the campaigns (ModelSpec callables).

A variant is eight lanes of the shared block loop, one per actuator (rhs.py says why that is exact):
``run_kernel`` expands the parameter matrix (each variant's column eight times, with the operating point
and the actuator index as lane input rows), calls the generated kernel, and reduces the lanes' metrics,
statuses and traces to the variant's. ``solve_reference`` integrates the variant's 42-state system with
solve_ivp on the same functions.
"""
from __future__ import annotations

import math

import numba
import numpy as np
from scipy.integrate import solve_ivp

from ...core import metrics as M
from ...core.tracking import DEFAULT_BLOCK, DEFAULT_RECORD_DT_S, as_solver, block_size
from . import hooks
from .rhs import (
    ACT0, AP_STROKE, L_ACTUATOR, L_LOAD, L_OMEGA0, L_THETA0, L_THROTTLE, N_ACT, N_ACT_STATES, N_DERIVED, N_LANE_OUTPUTS,
    N_OUTPUTS, N_PARAMS, N_STATES, N_TABLE, N_VALVE_OUT, OUT_VALVE0, lane_initial_state, lane_outputs, lane_rhs, derive,
    contact_state, state_command,
)
from .metrics import N_METRICS, S_START

LANE = {name: k for k, name in enumerate(hooks.LANE_METRICS)}


def lane_parameters(params: np.ndarray, profile) -> np.ndarray:
    """(N_PARAMS, 8 n): each variant's column for its actuators 0 ... 7, with the lane input rows."""
    n = params.shape[1]
    lanes = np.empty((N_PARAMS, N_ACT * n))
    lanes[:N_TABLE] = np.repeat(params, N_ACT, axis=1)
    throttle, load, omega0, theta0 = profile.operating()
    lanes[L_THROTTLE], lanes[L_LOAD], lanes[L_OMEGA0], lanes[L_THETA0] = throttle, load, omega0, theta0
    lanes[L_ACTUATOR] = np.tile(np.arange(N_ACT, dtype=np.float64), n)
    return np.ascontiguousarray(lanes)


def kernel_settings(settings: np.ndarray) -> np.ndarray:
    """The block loop's settings vector: the tracking settings (read by the tracking metrics every kernel
    computes, discarded here) with no step or trip marker, then camless's (hooks.SETTINGS_OFFSET)."""
    tracking = np.array([v for _name, v in M.SETTINGS], dtype=np.float64)
    return np.ascontiguousarray(np.concatenate([tracking, np.asarray(settings, dtype=np.float64)]))


def reduce_lanes(lane_metrics: np.ndarray, lane_status: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """A variant's METRICS (metrics.py) and status from its eight lanes' (hooks.LANE_METRICS rows)."""
    L = lane_metrics.reshape(lane_metrics.shape[0], n, N_ACT)
    failed = lane_status[:N_ACT * n].reshape(n, N_ACT).max(axis=1)
    active = L[LANE["active"]] > 0.5

    def over_active(row, reduce, empty):
        values = np.where(active, L[LANE[row]], empty)
        return reduce(values, axis=1)

    def worst_signed(row):
        values = np.where(active, L[LANE[row]], 0.0)
        pick = np.argmax(np.abs(values), axis=1)
        return values[np.arange(n), pick]

    with np.errstate(invalid="ignore"):
        windows = over_active("has_window", np.max, 0.0) > 0.0
        lift = over_active("lift_min_m", np.min, math.inf)
        out = np.full((N_METRICS, n), np.nan)
        out[0] = np.where(np.isfinite(lift), lift, np.nan)
        out[1] = np.where(windows, worst_signed("opening_error_deg"), np.nan)
        out[2] = np.where(windows, worst_signed("closing_error_deg"), np.nan)
        out[3] = over_active("seating_velocity_m_s", np.max, 0.0)
        interference = over_active("interference_m", np.max, -math.inf)
        out[4] = np.where(np.isfinite(interference), interference, np.nan)
        out[5] = L[LANE["speed_mean_rpm"], :, 0]  # the engine's metrics from the lane of actuator 0
        out[6] = L[LANE["speed_ripple_rpm"], :, 0]
        out[7] = over_active("position_alarm_s", np.min, math.inf)
        out[8] = over_active("pressure_alarm_s", np.min, math.inf)
        out[9] = np.nan  # tracking_exceed_time_s: not defined for camless
    out[:, failed > 0] = np.nan
    return out, failed.astype(np.int64)


def variant_traces(lane_traces: np.ndarray) -> np.ndarray:
    """(n_rec, N_OUTPUTS, samples) from the lanes' (8 n_rec, N_LANE_OUTPUTS, samples): the engine and the
    intake1 places from the lane of actuator 0, each valve's own outputs from its lane."""
    n_rec = lane_traces.shape[0] // N_ACT
    out = np.empty((n_rec, N_OUTPUTS, lane_traces.shape[2]))
    for r in range(n_rec):
        out[r, :OUT_VALVE0] = lane_traces[N_ACT * r, :OUT_VALVE0]
        for a in range(N_ACT):
            o = OUT_VALVE0 + a * N_VALVE_OUT
            out[r, o:o + N_VALVE_OUT] = lane_traces[N_ACT * r + a, OUT_VALVE0:OUT_VALVE0 + N_VALVE_OUT]
    return out


def kernel_events(profile, settings: np.ndarray) -> np.ndarray:
    """Times every step lands on: the start of the measurement and the end (the valve switches are state
    events, hooks.next_state_event)."""
    t = np.array([settings[S_START], profile.duration_s])
    t = np.unique(t[(t > 0) & (t <= profile.duration_s)])
    return np.ascontiguousarray(t)


def run_kernel(spec, params: np.ndarray, profile, solver, settings: np.ndarray, record: tuple = (),
               record_dt_s: float | None = None, block: int | None = None):
    """Returns (metrics (N_METRICS, n), status (n,), record_cols, traces (n_rec, N_OUTPUTS, n_samples), stats).

    ``solver``: error control (rtol, atol) or a fixed step; ``block``: lanes per block (8 per variant; default ``block_size`` of the lanes, at most 512).
    """
    solver = as_solver(solver)
    n = params.shape[1]
    if record_dt_s is None:
        record_dt_s = solver.fixed_dt_s or DEFAULT_RECORD_DT_S
    n_samples = int(math.floor(profile.duration_s / record_dt_s + 1e-9)) + 1
    lanes = np.ascontiguousarray(lane_parameters(params, profile), dtype=np.float64)
    block = block or block_size(lanes.shape[1], cap=2 * DEFAULT_BLOCK)
    record_cols = np.array(sorted(set(int(r) for r in record)), dtype=np.int64)
    record_lanes = (N_ACT * record_cols[:, None] + np.arange(N_ACT)[None, :]).ravel().astype(np.int64)
    lane_traces = np.full((record_lanes.size, N_LANE_OUTPUTS, n_samples if record_lanes.size else 1), np.nan)
    metrics_out = np.empty((M.N_METRICS + hooks.N_LANE_METRICS, lanes.shape[1]))
    status = np.zeros(lanes.shape[1], dtype=np.int64)
    stats = np.zeros((4, lanes.shape[1]))
    full_settings = kernel_settings(settings)
    events = kernel_events(profile, settings)
    no_channel_t = np.zeros(1)
    no_channel_v = np.zeros(1)
    with numba.parallel_chunksize(1):  # blocks one at a time, as sims.core.tracking.run_kernel
        spec.kernel.run_blocks(lanes, no_channel_t, np.full(1, 4.0), no_channel_t, np.ones(1), no_channel_t, no_channel_v,
                               events, np.zeros(0), full_settings, solver.vector(), float(profile.duration_s), block,
                               record_lanes, float(record_dt_s), lane_traces, metrics_out, status, stats)
    metrics, failed = reduce_lanes(metrics_out[M.N_METRICS:, :N_ACT * n], status, n)
    per_variant = stats[:, :N_ACT * n].reshape(4, n, N_ACT)
    step_stats = {"steps_accepted": per_variant[0].sum(axis=1).astype(np.int64),
                  "steps_rejected": per_variant[1].sum(axis=1).astype(np.int64),
                  "error_estimate_max": per_variant[2].max(axis=1),
                  "idle_attempts": per_variant[3].sum(axis=1).astype(np.int64)}
    traces = variant_traces(lane_traces) if record_cols.size else np.full((0, N_OUTPUTS, 1), np.nan)
    return metrics, failed, record_cols, traces, step_stats


# --- the reference: the variant's 42 states (engine once, eight actuators) by solve_ivp ---------------------
N_VARIANT_STATES = 2 + N_ACT * N_ACT_STATES
ROWS = N_PARAMS + N_DERIVED


@numba.njit(cache=True, error_model="numpy")
def prepare_variant(lanes):
    """Buffer of one variant's eight lanes (stride 8), derived; and its 42-state initial vector."""
    blk = np.zeros(ROWS * N_ACT)
    for a in range(N_ACT):
        for k in range(N_PARAMS):
            blk[a + k * N_ACT] = lanes[k, a]
        derive(blk, a, N_ACT)
    y0 = np.empty(N_VARIANT_STATES)
    for a in range(N_ACT):
        s = lane_initial_state(blk, a, N_ACT)
        y0[0] = s[0]
        y0[1] = s[1]
        for k in range(N_ACT_STATES):
            y0[2 + a * N_ACT_STATES + k] = s[2 + k]
    return blk, y0


@numba.njit(cache=True, error_model="numpy")
def variant_rhs(blk, t, y, out):
    """dy/dt of the 42 states: lane a's rhs on (theta, omega, actuator a's states), the valve command and the
    contact branch evaluated from the state (rhs.valve_command, rhs.contact_state) instead of the kernel's latches."""
    for a in range(N_ACT):
        k0 = 2 + a * N_ACT_STATES
        s = (y[0], y[1], y[k0], y[k0 + 1], y[k0 + 2], y[k0 + 3], y[k0 + 4])
        contact = contact_state(s[5], blk[a + (ACT0 + AP_STROKE) * N_ACT])
        f, _j, _c = lane_rhs(blk, a, N_ACT, t, state_command(blk, a, N_ACT, t, s), contact, s)
        if a == 0:
            out[0] = f[0]
            out[1] = f[1]
        for k in range(N_ACT_STATES):
            out[k0 + k] = f[2 + k]


@numba.njit(cache=True, error_model="numpy")
def variant_lane_outputs(blk, t, y, out):
    """(8, N_LANE_OUTPUTS) lane outputs of the variant at state y."""
    for a in range(N_ACT):
        k0 = 2 + a * N_ACT_STATES
        o = lane_outputs(blk, a, N_ACT, t, (y[0], y[1], y[k0], y[k0 + 1], y[k0 + 2], y[k0 + 3], y[k0 + 4]))
        for k in range(N_LANE_OUTPUTS):
            out[a, k] = o[k]


def make_rhs(params_column: np.ndarray, profile, compiled: bool = True):
    """(t, y) -> dy/dt of the variant's 42 states on the kernel's own functions, the buffer and y0."""
    lanes = lane_parameters(np.asarray(params_column, dtype=np.float64)[:, None], profile)
    blk, y0 = prepare_variant(lanes)
    rhs_fn = variant_rhs if compiled else getattr(variant_rhs, "py_func", variant_rhs)

    def fun(t, y):
        out = np.empty(N_VARIANT_STATES)
        rhs_fn(blk, t, np.ascontiguousarray(y), out)
        return out

    return fun, blk, y0


def solve_reference(spec, params_column: np.ndarray, profile, t_eval: np.ndarray, method: str = "Radau",
                    rtol: float = 1e-8, atol_scale: float = 1e-9, compiled: bool = True, max_step: float = 2e-4):
    """Outputs (len(t_eval), N_OUTPUTS) of one variant by solve_ivp on the same right-hand side.

    The valve commands switch with the (state) crank angle inside the rhs, so there are no breakpoints
    to split at; ``max_step`` keeps the solver from stepping over a switching window, and its error
    control finds the switches.
    """
    fun, blk, y0 = make_rhs(params_column, profile, compiled)
    atol = atol_scale * np.tile(np.asarray(hooks.STATE_SCALE[2:]), N_ACT) / 1e-3
    atol = np.concatenate([atol_scale * np.asarray(hooks.STATE_SCALE[:2]) / 1e-3, atol])
    t_end = max(float(t_eval[-1]), 0.0)
    sol = solve_ivp(fun, (0.0, t_end), y0, method=method, rtol=rtol, atol=atol, t_eval=t_eval, max_step=max_step)
    lane_out = np.full((t_eval.size, N_ACT, N_LANE_OUTPUTS), np.nan)
    tmp = np.empty((N_ACT, N_LANE_OUTPUTS))
    for j in range(sol.t.size):
        variant_lane_outputs(blk, sol.t[j], np.ascontiguousarray(sol.y[:, j]), tmp)
        lane_out[j] = tmp
    out = variant_traces(lane_out.transpose(1, 2, 0))[0].T  # (8, N_LANE_OUTPUTS, samples) -> (samples, N_OUTPUTS)
    return out, {"nfev": sol.nfev, "njev": getattr(sol, "njev", 0), "success": bool(sol.success and sol.t.size == t_eval.size)}
