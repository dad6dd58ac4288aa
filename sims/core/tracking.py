"""Shared machinery of the position-tracking models (st_lp, servo, eha): a command profile in,
online tracking metrics out.

A model whose kernel follows st_lp's interface (``run_blocks`` on the profile's
command / supply / dump / hold grids, ``rhs_vector``, ``outputs_vector``,
``prepare_single``, ``initial_vector``, ``STATE_SCALE``) gets metric settings,
kernel calls and the solve_ivp reference from here. A model with other inputs
(camless: crank angle, not a command) supplies its own functions in its ModelSpec.
"""
from __future__ import annotations

import math

import numba
import numpy as np
from scipy.integrate import solve_ivp

from ..parameters import InputError
from ..profiles import Profile, channel_value
from . import metrics as M
from .solver import Solver

DEFAULT_RECORD_DT_S = 5e-4  # s: traces at the seed rig's 2 kHz unless asked otherwise
# Most variants per parallel task of the block loop (sims.core.block_loop: each task keeps LANE_CHUNKS x 16 lanes
# busy, a lane taking the task's next variant when its own finishes; benchmarks/step_sharing.py)
DEFAULT_BLOCK = 256
MIN_BLOCK = 32        # the block loop's lanes: a smaller block leaves lanes idle from the start
# Blocks per thread at least: a run's end waits for the last block (up to one block's time on one thread), and
# every block ends with a tail of idle lanes (its slowest variant); 2 balances the two (benchmarks/step_sharing.py:
# 1,024 faulted variants in 4 blocks of 256 on 2 threads; camless_speed: 64 variants in 2 blocks of 256 lanes)
BLOCKS_PER_THREAD = 2


def block_size(n_columns: int, cap: int = DEFAULT_BLOCK) -> int:
    """Columns per block for a run of n_columns: at most ``cap`` (a lane refills within its block), at least
    MIN_BLOCK, and at least BLOCKS_PER_THREAD blocks per thread where the run is large enough. Results do not
    depend on it (a lane never reads another lane), only the wall time does."""
    return int(max(MIN_BLOCK, min(cap, math.ceil(n_columns / (BLOCKS_PER_THREAD * numba.get_num_threads())))))

# Metrics that only exist for some profiles (NaN otherwise): a criterion on them needs that profile.
PROFILE_METRICS = {"rise_time_s": "step", "settling_time_s": "step", "overshoot_pct": "step", "trip_closure_time_s": "trip", "trip_flow_closure_time_s": "trip"}


def metric_settings(profile: Profile, overrides: dict | None = None, where: str = "metrics") -> np.ndarray:
    values = dict(M.SETTINGS)
    values.update(step_time_s=profile.step_time_s, step_from_frac=profile.step_from_frac,
                  step_to_frac=profile.step_to_frac, trip_time_s=profile.trip_time_s,
                  ss_window_start_s=max(profile.duration_s - 0.5, 0.0))
    for k, v in (overrides or {}).items():
        if k not in values:
            raise InputError(f"{where}.{k}: unknown metric setting (valid: {', '.join(M.SETTING_NAMES)})")
        values[k] = float(v)
    return np.array([values[name] for name in M.SETTING_NAMES], dtype=np.float64)


def metric_applicable(metric: str, profile: Profile) -> str | None:
    """None if the metric is defined for this profile, else what the profile lacks."""
    need = PROFILE_METRICS.get(metric)
    if need == "step" and profile.step_time_s < 0 or need == "trip" and profile.trip_time_s < 0:
        return f"it has no {need}"
    return None


def kernel_events(profile: Profile, settings: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sorted times every step lands on (profile breakpoints, markers, metric windows, hold bounds,
    the end) and the flattened hold intervals."""
    holds = np.array([b for iv in profile.hold_intervals for b in iv], dtype=np.float64)
    marks = [settings[M.S_START], settings[M.S_SS_START], settings[M.S_STEP_T], settings[M.S_TRIP_T], profile.duration_s]
    t = np.concatenate([profile.breakpoints(), holds, np.array(marks, dtype=np.float64)])
    t = np.unique(t[(t > 0) & (t <= profile.duration_s)])
    return np.ascontiguousarray(t), np.ascontiguousarray(holds)


def as_solver(solver) -> Solver:
    """A Solver, or a float taken as a fixed step [s] (the diagnosis and the fixed-step comparisons)."""
    if isinstance(solver, Solver):
        return solver
    return Solver(fixed_dt_s=float(solver))


def run_kernel(spec, params: np.ndarray, profile: Profile, solver, settings: np.ndarray,
               record: tuple = (), record_dt_s: float | None = None, block: int | None = None,
               traces_out: np.ndarray | None = None):
    """Call a tracking model's kernel (``block``: variants per block, default ``block_size(n)``).

    ``solver``: a sims.core.solver.Solver (or a float: a fixed step). Traces of the ``record``
    variants are sampled every ``record_dt_s`` (default: the fixed step, else 0.5 ms, the seed rig's
    2 kHz). Returns (metrics (N_METRICS, n), status (n,), record_cols, traces, stats) with stats a
    DataFrame-ready dict of per-variant arrays: accepted and rejected steps, the largest accepted
    normalised error estimate, idle lane-attempts. ``traces_out``: an array of the traces' shape to write them
    into (refilled with NaN first), for a caller that simulates the same shape many times: a fresh array of a
    few hundred MB costs its page faults at every call (a diagnosis, sims.diagnose.fit).
    """
    solver = as_solver(solver)
    n = params.shape[1]
    if record_dt_s is None:
        record_dt_s = solver.fixed_dt_s or DEFAULT_RECORD_DT_S
    n_samples = int(math.floor(profile.duration_s / record_dt_s + 1e-9)) + 1
    params = np.ascontiguousarray(params, dtype=np.float64)
    block = block or block_size(n)
    record_cols = np.array(sorted(set(int(r) for r in record)), dtype=np.int64)
    shape = (record_cols.size, len(spec.output_names), n_samples if record_cols.size else 1)
    if traces_out is not None and traces_out.shape == shape and traces_out.dtype == np.float64 and traces_out.flags.c_contiguous:
        traces = traces_out
        traces.fill(np.nan)  # a variant that fails leaves the rest of its trace unwritten: NaN, as in a fresh array
    else:
        traces = np.full(shape, np.nan)
    metrics_out = np.empty((len(spec.metrics), n))
    status = np.zeros(n, dtype=np.int64)
    stats = np.zeros((4, n))
    events, holds = kernel_events(profile, settings)
    f = np.ascontiguousarray
    # blocks handed out one at a time (Numba's default gives each thread n_blocks / threads up front): a block's
    # cost depends on its variants' faults, and a thread that drew cheap ones takes the next block instead of waiting
    with numba.parallel_chunksize(1):
        spec.kernel.run_blocks(params, f(profile.command_times), f(profile.command_ma), f(profile.supply_times),
                               f(profile.supply_factor), f(profile.dump_times), f(profile.dump_open), events, holds,
                               np.ascontiguousarray(settings, dtype=np.float64), solver.vector(), float(profile.duration_s),
                               block, record_cols, float(record_dt_s), traces, metrics_out, status, stats)
    step_stats = {"steps_accepted": stats[0].astype(np.int64), "steps_rejected": stats[1].astype(np.int64),
                  "error_estimate_max": stats[2], "idle_attempts": stats[3].astype(np.int64)}
    return metrics_out, status, record_cols, traces, step_stats


def make_rhs(spec, params_column: np.ndarray, profile: Profile, compiled: bool = True):
    """(t, y) -> dy/dt for solve_ivp on the kernel's own rhs, and the prepared block buffer.

    ``compiled=False`` calls the rhs through Numba's ``py_func`` (the Python source); run with
    NUMBA_DISABLE_JIT=1 (as `sims bench` does) the whole model is then plain Python.
    """
    k = spec.kernel
    blk = k.prepare_single(np.ascontiguousarray(params_column, dtype=np.float64))
    delay = _delay(spec, params_column)
    rhs_fn = k.rhs_vector if compiled else getattr(k.rhs_vector, "py_func", k.rhs_vector)
    ct, cv, st, sv, dt_, dv = (profile.command_times, profile.command_ma, profile.supply_times,
                               profile.supply_factor, profile.dump_times, profile.dump_open)
    n = len(spec.state_names)

    def fun(t, y):
        out = np.empty(n)
        rhs_fn(blk, t, channel_value(ct, cv, t - delay), channel_value(st, sv, t), channel_value(dt_, dv, t), y, out)
        return out

    return fun, blk


def _delay(spec, params_column) -> float:
    names = spec.table.names
    return float(params_column[names.index("command_delay_s")]) if "command_delay_s" in names else 0.0


def solve_reference(spec, params_column: np.ndarray, profile: Profile, t_eval: np.ndarray, method: str = "Radau",
                    rtol: float = 1e-8, atol_scale: float = 1e-9, compiled: bool = True):
    """Outputs (len(t_eval), n_outputs) of one variant by solve_ivp, split at the profile's breakpoints."""
    k = spec.kernel
    fun, blk = make_rhs(spec, params_column, profile, compiled)
    y0 = k.initial_vector(blk, profile.command_ma[0], profile.supply_factor[0])
    atol = atol_scale * np.asarray(k.STATE_SCALE) / 1e-3
    delay = _delay(spec, params_column)
    edges = [0.0] + [float(b) for b in profile.breakpoints()]
    if delay > 0:
        edges += [float(b) + delay for b in profile.command_times if 0 < b + delay < profile.duration_s]
    edges = np.array(sorted(set(edges + [profile.duration_s])))
    out = np.full((t_eval.size, len(spec.output_names)), np.nan)
    tmp = np.empty(len(spec.output_names))
    ct, cv, st, sv, dt_, dv = (profile.command_times, profile.command_ma, profile.supply_times,
                               profile.supply_factor, profile.dump_times, profile.dump_open)
    # Each requested time belongs to the segment [a, b) that contains it (the last one includes its end).
    segment = np.clip(np.searchsorted(edges, t_eval, side="right") - 1, 0, edges.size - 2)
    command_col = list(spec.output_names).index("command_ma") if "command_ma" in spec.output_names else None
    y = y0
    nfev = 0
    ok = True
    for i in range(edges.size - 1):
        a, b = edges[i], edges[i + 1]
        idx = np.nonzero(segment == i)[0]
        points = t_eval[idx] if (idx.size and t_eval[idx[-1]] >= b) else np.append(t_eval[idx], b)
        sol = solve_ivp(fun, (a, b), y, method=method, rtol=rtol, atol=atol, t_eval=points)
        nfev += sol.nfev
        ok = ok and sol.success and sol.t.size == points.size
        if not ok:
            break
        for j, row in enumerate(idx):
            t = sol.t[j]
            k.outputs_vector(blk, t, channel_value(ct, cv, t - delay), channel_value(st, sv, t), channel_value(dt_, dv, t),
                             sol.y[:, j], tmp)
            out[row] = tmp
            if command_col is not None:
                out[row, command_col] = channel_value(ct, cv, t)  # logged as sent, before the delay (as the kernel)
        y = sol.y[:, -1]
    return out, {"nfev": nfev, "success": ok}
