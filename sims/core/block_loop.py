"""The one block loop of every model, generated into each model's ``kernel.py`` from one template.

Why generated: Numba caches a compiled function on disk only when it is a plain module-level
function of a real file. A kernel built by a factory, or one taking the model's rhs as an argument,
gets a new cache entry on every run (measured: a recompile each time). So the loop is written once,
here, and rendered into ``sims/models/<model>/kernel.py`` with the model's hooks imported by name
and the state-tuple arithmetic written out for its number of states. The rendered file is written
when the model is first imported (``load_kernel``: rewritten whenever it differs from what this
template renders, so it can never be stale) and is not committed: the template is the one source.
Where the package folder is read-only (an installed wheel) it goes to a per-user cache folder.
``python -m sims.core.block_loop`` renders them by hand, to read one; ``SIMS_KERNEL_METHOD=ros2``
in the environment renders another tableau, only to compare methods (benchmarks/accuracy.py).

What a model supplies (its ``hooks.py``, all ``@jit`` functions over the block buffer layout
``blk[row * stride + lane]``; see docs/architecture.md):

=================================  ==============================================================
``N_PARAMS, N_DERIVED``            parameter rows and derived rows of the buffer
``N_STATES, N_OUTPUTS``            sizes; ``STATE_SCALE``: typical magnitude per state (atol scale)
``derive(blk, lane, stride)``      fill the derived rows
``initial_state(..., cmd, sup)``   state tuple at t = 0
``rhs(..., t, cmd, sup, dmp, s)``  (f, j, c): derivatives, Jacobian diagonal, couplings
``w_factor(gh, j, c)``             factor W = I - gamma h A of the model's Jacobian approximation
``w_solve(fac, r)``                solve W x = r (a state tuple)
``project(blk, lane, stride, y)``  map a new state onto the physical set (identity for most)
``outputs(..., t, cmd, sup, dmp, s)``  the trace signals (OUTPUT_NAMES)
``numerically_sound(..., s)``      False flags the variant numerics_failed
``monitor(..., t, cmd, sup, s)``   (true position, sensor reading, velocity, |aux - expected|, flow
                                   fraction) for the metrics (sims.core.metrics)
``FAULT_ROWS``                      each fault family's rows (sims.faults.fault_rows): steps land on
                                   every present fault's onset and ramp end
``command_delay(blk, lane, stride)``  transport delay of the command [s]
=================================  ==============================================================

Optional, for a model with outcome metrics of its own beyond the tracking ones (a plant: peak speed,
energy let through): ``N_EXTRA_ACCUMULATORS`` and ``extra_start(blk, lane, stride, acc, s)``,
``extra_update(blk, lane, stride, acc, settings, t0, t1, s0, s1)``, ``extra_finalize(blk, acc, stride,
settings, t_end, out, col)`` over its own accumulator rows ``acc`` (after the tracking ones), writing
``out`` rows from ``metrics.N_METRICS`` on (helpers: ``metrics.time_above``, ``integral_after``,
``window_extremes``). Only a hooks.py that declares ``N_EXTRA_ACCUMULATORS`` gets these calls rendered:
every other kernel's source stays byte for byte what it was.

Optional, for a model whose inputs switch on a state crossing, not at a time known beforehand (camless:
the valve commands switch with the crank angle): ``next_state_event(blk, lane, stride, t, s)``, the time
[s] (> t, +inf for none) the lane's next step must not go past, predicted from the state s at t. It is
called at every plan and lowers the lane's next event, so a step lands on it as on a time event (and
keeps its proposal). The model makes the switch itself at the end of the accepted step (its rhs reads
a latched value from its own rows, which its ``extra_update`` sets), so no step integrates across it.
Rendered only for a hooks.py that defines ``next_state_event``.

The loop (per block of lanes, blocks in parallel with ``prange``; bitwise independent of the block
size, the variant order and the thread count because a lane's arithmetic never reads another lane):

1. plan: each lane's next step ends at t + h, or exactly on its next event (profile breakpoint,
   metric-window start, hold bound, fault onset or ramp end, delayed command breakpoint, t_end);
   the stage inputs are read there, right limit at the start, left limit at the end
   (sims.core.stepping);
2. attempt (the SIMD loop over lanes): one Rosenbrock-W step (sims.core.rosenbrock) with its embedded error
   estimate; accepted or rejected per lane by a select, so lanes keep their own time and step;
3. per lane: on acceptance the health check, the metrics over [t0, t1] (sims.core.metrics.update)
   and the trace samples inside the step; then the next step size from the controller;
4. refill: a lane whose variant has finished (t_end reached or flagged) writes its results and takes the
   block's next variant, so a block of many variants keeps its LANE_CHUNKS x W lanes busy and lanes idle
   only at its end (a faulted variant can take 100x the steps of a healthy one; without refill 70-80 % of
   the lane-attempts of a faulted population were idle: benchmarks/step_sharing.py). Under a shared step
   (Solver.shared_step, a comparison only) every variant of the block is in flight at once, no refill;
5. tail compaction: once the block has no variant left to start, the in-flight lanes of the higher chunks
   move into idle lanes of the lower ones whenever that leaves fewer chunks to attempt (two chunks holding
   one hunting variant each become one), copying every row of the lane.

Dense output between the step's ends is linear (the chord): it deviates from a smooth y by at most
h^2 |y''| / 8. Steps are at most ``Solver.h_max_s`` (20 ms) and end on every profile breakpoint, so
the chord error is small where the solution is smooth and the steps are short where it is not; it is
part of what tests/test_accuracy.py measures (2 kHz traces against the Radau reference).
"""
from __future__ import annotations

import ast
import importlib
import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType

from ..io import atomic_write_bytes
from .rosenbrock import METHODS, error_exponent

MODELS_ROOT = Path(__file__).resolve().parents[1] / "models"
# The method every generated kernel uses. Measured on st_lp (tests' reviewer cases and the ramps, rtol = atol):
# at 1e-4 ros34pw2 takes 2,925 steps on the consecutive ramps (0.0099 % of stroke) where ros2 takes 12,498
# (0.0106 %), and 1,467 against 15,905 on the sticking-spool step (0.070 % against 0.27 %): README "Accuracy".
KERNEL_METHOD = "ros34pw2"

TEMPLATE = '''"""GENERATED by sims.core.block_loop for model ``<<MODEL>>``: do not edit, edit the template.

Written on import of the model (sims.core.block_loop.load_kernel) whenever it differs from the template.
The physics is in ``hooks.py`` and ``rhs.py`` beside this file; the loop is described in sims/core/block_loop.py.
"""
import math

import numpy as np
from numba import njit, prange

from ...components._jit import jit
from ...core import metrics as M
from ...core import solver as S
from ...core.stepping import EVENT_EPS_S, LAND_MARGIN, channel_at, in_holds, next_after, step_factor
from ...faults import next_fault_event
from .hooks import (
    FAULT_ROWS, N_DERIVED, N_OUTPUTS, N_PARAMS, N_STATES, STATE_SCALE, command_delay, derive, initial_state,
    monitor, numerically_sound, outputs, project, rhs, w_factor, w_solve,
)
<<EXTRA_IMPORT>><<STATE_EVENT_IMPORT>>
METHOD = "<<METHOD>>"  # sims.core.rosenbrock; its transformed coefficients are written out in _attempt
STAGES = <<N_STAGES>>
GAMMA = <<GAMMA>>
ERROR_EXPONENT = <<EXPONENT>>
ROW_DERIVED = N_PARAMS
ROW_STATE = ROW_DERIVED + N_DERIVED
ROW_PREV = ROW_STATE + N_STATES   # state at the start of the last accepted step (dense output)
ROW_ACC = ROW_PREV + N_STATES     # metric accumulators (sims.core.metrics)
# Between two events every profile channel is linear in time (the steps land on every breakpoint), so each
# lane keeps value = a + b t per channel until its next event: the stage inputs are then two flops, not a
# search. Channels: delayed command, supply, dump, reference command. They are evaluated in _plan, not in the
# SIMD loop: computed there, LLVM reports an "unsafe indirect dependence" and leaves the loop scalar (measured).
ROW_CH = ROW_ACC + M.N_ACCUMULATORS<<EXTRA_ROWS>>
ROW_IN = ROW_CH + 8     # the stage inputs of the next attempt (3 a stage), written by _plan
ROW_T = ROW_IN + 3 * STAGES  # lane time
ROW_T1 = ROW_T + 1      # end of the attempted step
ROW_H = ROW_T + 2       # step proposed by the controller
ROW_EVENT = ROW_T + 3   # next event the lane must land on
ROW_CLIPPED = ROW_T + 4  # 1 if the attempted step was shortened to land on the event
ROW_ERR = ROW_T + 5     # normalised error estimate of the last attempt
ROW_REF0 = ROW_T + 6    # reference position just after t0 (metrics)
ROW_DONE = ROW_T + 7    # 1 when the lane reached t_end or failed
ROW_FORCED = ROW_T + 8  # 1: rejected with its block (shared step) although its own estimate passed
ROW_STATS = ROW_T + 9   # accepted, rejected, largest accepted error norm (idle lane-attempts: per lane, not a row)
N_STATS = 3
N_ROWS = ROW_STATS + N_STATS
W = 16  # lanes per chunk: a compile-time row stride lets LLVM vectorise the attempt loop
CHUNK = N_ROWS * W
# Chunks of W lanes in flight per block: a lane whose variant finishes takes the block's next variant, so
# lanes idle only at the block's end (a block's variants differ by up to 100x in steps once faults are in).
LANE_CHUNKS = 2


@jit
def _off(lane):
    """Offset of lane ``lane`` in row 0 of a block buffer (row r is at r * W + _off(lane))."""
    return (lane // W) * CHUNK + lane % W


@jit
def _load(blk, row, lane):
    r = row * W + lane
    return <<LOAD>>


@jit
def _frac(command_ma):
    return min(max((command_ma - 4.0) / 16.0, 0.0), 1.0)


@jit
def _attempt_chunk(blk, base, rtol, atol, fixed):
    """One <<METHOD>> step attempt of each lane of a chunk, with its error estimate, accepted in place by a select.

    The lane loop is a function of its own so that LLVM vectorises it when this function is compiled:
    written inside integrate_block, values of the loop body stay live after it and the loop is left
    scalar (measured: no packed instructions).
    """
    base = max(base, 0)  # provably non-negative indices: LLVM drops Numba's negative-index wraparound and vectorises
    for l in range(W):  # the SIMD loop: one <<METHOD>> attempt per lane, accepted in place by a select
        lane = base + l
        t0 = blk[ROW_T * W + lane]
        t1 = blk[ROW_T1 * W + lane]
        h = t1 - t0
        gh = GAMMA * h
        s = _load(blk, ROW_STATE, lane)
<<STAGES>>
        acc = 0.0
<<ERR>>
        err = math.sqrt(acc * <<INV_N>>)
        ok = (fixed > 0.0) | (err <= 1.0)
        r = ROW_STATE * W + lane
        p = ROW_PREV * W + lane
<<STORE>>
        blk[ROW_ERR * W + lane] = err


@jit
def _linear(blk, row, o, times, values, t, t_next, shift):
    """a, b of channel(t' - shift) = a + b t' on [t, t_next] (right limit at t, left limit at t_next)."""
    v0 = channel_at(times, values, t - shift, 1)
    v1 = channel_at(times, values, t_next - shift, -1)
    slope = (v1 - v0) / (t_next - t)
    blk[row * W + o] = v0 - slope * t
    blk[(row + 1) * W + o] = slope


@jit
def _channel(blk, row, lane, t):
    return blk[row * W + lane] + blk[(row + 1) * W + lane] * t


@jit
def _plan(blk, o, cmd_t, cmd_v, sup_t, sup_v, dmp_t, dmp_v, events):
    """Where the lane's next attempt ends; at a new event interval, the channels' linear coefficients."""
    t = blk[ROW_T * W + o]
    h = blk[ROW_H * W + o]
    ev = blk[ROW_EVENT * W + o]
    if ev <= t + EVENT_EPS_S:
        delay = command_delay(blk, o, W)
        ev = next_after(events, t, 0.0)
        if delay > 0.0:
            ev = min(ev, next_after(cmd_t, t, delay))
        ev = next_fault_event(blk, o, W, FAULT_ROWS, t + EVENT_EPS_S, ev)
        blk[ROW_EVENT * W + o] = ev
        _linear(blk, ROW_CH, o, cmd_t, cmd_v, t, ev, delay)
        _linear(blk, ROW_CH + 2, o, sup_t, sup_v, t, ev, 0.0)
        _linear(blk, ROW_CH + 4, o, dmp_t, dmp_v, t, ev, 0.0)
        _linear(blk, ROW_CH + 6, o, cmd_t, cmd_v, t, ev, 0.0)
<<STATE_EVENT>>    t1 = t + h
    if t + LAND_MARGIN * h >= ev:
        t1 = ev
    _set_end(blk, o, t1)


@jit
def _set_end(blk, o, t1):
    """End the lane's next attempt at t1 (clipped if that is its event) and read its stage inputs there."""
    t = blk[ROW_T * W + o]
    blk[ROW_T1 * W + o] = t1
    blk[ROW_CLIPPED * W + o] = 1.0 if t1 >= blk[ROW_EVENT * W + o] else 0.0
<<PLAN_INPUTS>>


@njit(cache=True, error_model="numpy", parallel=True)
def run_blocks(params, cmd_t, cmd_v, sup_t, sup_v, dmp_t, dmp_v, events, hold_bounds, settings, solver, t_end,
               block, record_cols, record_dt, traces, metrics_out, status_out, stats_out):
    """Integrate params.shape[1] variants from 0 to t_end, ``block`` variants per parallel task.

    params: (N_PARAMS, n); cmd/sup/dmp: piecewise-linear profile channels (times, values; a repeated
    time is a jump); events: sorted times every step must land on; hold_bounds: flattened (lo, hi)
    hold intervals; settings: sims.core.metrics.SETTINGS vector; solver: sims.core.solver.Solver.vector();
    record_cols: sorted variant columns whose outputs are sampled every record_dt into traces
    (len(record_cols), N_OUTPUTS, n_samples); metrics_out: (N_METRICS, n); status_out: 0 ok, 1 numerics
    failed; stats_out: (4, n) accepted steps, rejected steps, largest accepted error norm, idle attempts.
    """
    n_blocks = (params.shape[1] + block - 1) // block
    for b in prange(n_blocks):
        integrate_block(b * block, params, cmd_t, cmd_v, sup_t, sup_v, dmp_t, dmp_v, events, hold_bounds, settings,
                        solver, t_end, block, record_cols, record_dt, traces, metrics_out, status_out, stats_out)


@njit(cache=True, error_model="numpy")
def integrate_block(lo, params, cmd_t, cmd_v, sup_t, sup_v, dmp_t, dmp_v, events, hold_bounds, settings, solver,
                    t_end, block, record_cols, record_dt, traces, metrics_out, status_out, stats_out):
    """The block of (at most) ``block`` variants from column ``lo`` on at most LANE_CHUNKS * W lanes: a lane
    whose variant finishes takes the block's next one (kept out of the parfor: Numba's parfor analysis does
    not accept the inlined model code)."""
    n_var = min(block, params.shape[1] - lo)
    shared = solver[S.V_SHARED_STEP] > 0.0
    compact = not shared and solver[S.V_KEEP_TAIL] == 0.0  # tail compaction (off: a comparison only)
    n_chunks = (n_var + W - 1) // W
    if not shared:  # a shared step needs every variant of the block in flight at once (same time)
        n_chunks = min(n_chunks, LANE_CHUNKS)
    n_lanes = n_chunks * W
    blk = np.empty(n_chunks * CHUNK)
    rtol = solver[S.V_RTOL]
    a = solver[S.V_ATOL]
    atol = <<ATOL>>
    fixed = solver[S.V_FIXED_DT]
    h_min = solver[S.V_H_MIN]
    h_max = solver[S.V_H_MAX]
    max_attempts = solver[S.V_MAX_ATTEMPTS]
    n_samples = traces.shape[2]
    # recorded variant (index in the block) -> its row in traces (-1: not recorded), and its next sample index
    rec_row = np.full(n_var, -1, dtype=np.int64)
    rec_next = np.ones(n_var, dtype=np.int64)
    for r in range(np.searchsorted(record_cols, lo), np.searchsorted(record_cols, lo + n_var)):
        rec_row[record_cols[r] - lo] = r
    lane_var = np.full(n_lanes, -1, dtype=np.int64)  # the lane's variant (index in the block), -1: idle
    last_var = np.empty(n_lanes, dtype=np.int64)     # the last variant it held: its idle attempts go there
    idle = np.zeros(n_lanes)
    chunk_active = np.zeros(n_chunks, dtype=np.int64)
    next_var = 0
    for lane in range(n_lanes):
        o = _off(lane)
        j = min(lane, n_var - 1)  # lanes past the block's variants: copies of its last one, idle from the start
        _start_lane(blk, o, params, lo + j, cmd_t, cmd_v, sup_t, sup_v, dmp_t, dmp_v, events, solver, h_max, traces,
                    rec_row[j] if lane < n_var else -1)
        last_var[lane] = j
        if lane < n_var:
            lane_var[lane] = j
            next_var += 1
            chunk_active[lane // W] += 1
        else:
            blk[ROW_DONE * W + o] = 1.0

    if shared:
        _block_step(blk, n_lanes)
    n_active = min(n_var, n_lanes)
    while n_active > 0:
        for c in range(n_chunks):
            if chunk_active[c] > 0:  # a chunk of idle lanes only: nothing to attempt
                _attempt_chunk(blk, c * CHUNK, rtol, atol, fixed)
        if shared:
            _block_decision(blk, n_lanes, fixed)
        n_active = 0
        for lane in range(n_lanes):
            o = _off(lane)
            if blk[ROW_DONE * W + o] > 0.0:
                if chunk_active[lane // W] > 0:
                    idle[lane] += 1.0
                continue
            j = lane_var[lane]
            t0 = blk[ROW_T * W + o]
            t1 = blk[ROW_T1 * W + o]
            err = blk[ROW_ERR * W + o]
            accepted = (fixed > 0.0 or err <= 1.0) and blk[ROW_FORCED * W + o] == 0.0
            blk[ROW_FORCED * W + o] = 0.0
            acc = ROW_ACC * W + o
            if accepted:
                blk[ROW_STATS * W + o] += 1.0
                if err > blk[(ROW_STATS + 2) * W + o]:
                    blk[(ROW_STATS + 2) * W + o] = err
                blk[ROW_T * W + o] = t1
                s = _load(blk, ROW_STATE, o)
                if not numerically_sound(blk, o, W, s):
                    blk[acc + M.A_FAILED * W] = 1.0
                    blk[ROW_DONE * W + o] = 1.0
                    blk[ROW_T1 * W + o] = t1
                    continue
                cmd1 = channel_at(cmd_t, cmd_v, t1, -1)
                sup1 = channel_at(sup_t, sup_v, t1, -1)
                stroke = blk[STROKE_ROW * W + o]
                y_true, ym, v, aux, q = monitor(blk, o, W, t1, cmd1, sup1, s)
<<TRACKING_UPDATE>><<EXTRA_UPDATE>>                r = rec_row[j]
                if r >= 0:
                    _record(blk, o, traces, r, rec_next, j, record_dt, n_samples, t0, t1,
                            cmd_t, cmd_v, sup_t, sup_v, dmp_t, dmp_v)
                if t1 >= t_end - EVENT_EPS_S:
                    blk[ROW_DONE * W + o] = 1.0
                    blk[ROW_T1 * W + o] = t1
                    continue
            else:
                blk[(ROW_STATS + 1) * W + o] += 1.0
            h = blk[ROW_H * W + o]
            if fixed <= 0.0:
                h_used = t1 - t0
                h_new = h_used * step_factor(err, accepted, ERROR_EXPONENT)
                if accepted and blk[ROW_CLIPPED * W + o] > 0.0:
                    h_new = max(h_new, h)  # a step shortened to land on an event keeps the proposal
                elif not accepted:
                    h_new = min(h_new, h)
                h = min(h_new, h_max)
            attempts = blk[ROW_STATS * W + o] + blk[(ROW_STATS + 1) * W + o]
            if h < h_min or attempts >= max_attempts:
                blk[acc + M.A_FAILED * W] = 1.0
                blk[ROW_DONE * W + o] = 1.0
                blk[ROW_T1 * W + o] = blk[ROW_T * W + o]
                continue
            blk[ROW_H * W + o] = h
            _plan(blk, o, cmd_t, cmd_v, sup_t, sup_v, dmp_t, dmp_v, events)
            if accepted:  # reference just after t1 (a command jump at an event is on the new coefficients)
                blk[ROW_REF0 * W + o] = _frac(_channel(blk, ROW_CH + 6, o, t1)) * blk[STROKE_ROW * W + o]
            n_active += 1
        # a finished variant's results are written now; its lane takes the block's next variant (a lane's
        # arithmetic never reads another lane, so a variant's result does not depend on which lane, or when)
        for lane in range(n_lanes):
            j = lane_var[lane]
            o = _off(lane)
            if j < 0 or blk[ROW_DONE * W + o] == 0.0:
                continue
            _finish_lane(blk, o, lo + j, settings, t_end, metrics_out, status_out, stats_out)
            lane_var[lane] = -1
            chunk_active[lane // W] -= 1
            if next_var < n_var:
                _start_lane(blk, o, params, lo + next_var, cmd_t, cmd_v, sup_t, sup_v, dmp_t, dmp_v, events, solver,
                            h_max, traces, rec_row[next_var])
                lane_var[lane] = next_var
                last_var[lane] = next_var
                chunk_active[lane // W] += 1
                next_var += 1
                n_active += 1
        if next_var >= n_var and compact and n_chunks > 1 and n_active > 0:
            _compact(blk, lo, lane_var, last_var, idle, chunk_active, stats_out)
        if shared and n_active > 0:
            _block_step(blk, n_lanes)

    for lane in range(n_lanes):  # idle lane-attempts: a lane waiting, its last variant finished, for the block's end
        stats_out[N_STATS, lo + last_var[lane]] += idle[lane]


@jit
def _compact(blk, lo, lane_var, last_var, idle, chunk_active, stats_out):
    """Move in-flight lanes of the higher chunks into idle lanes of the lower ones when that empties a chunk.

    Only at a block's tail (no variant left to start). A lane's arithmetic never reads another lane and every
    row of the lane is copied, so a variant's results are bitwise those without the move (tests/test_st_lp.py);
    what changes is the count of idle lane-attempts, and a chunk emptied here is no longer attempted.
    """
    n_chunks = chunk_active.shape[0]
    total = 0
    busy = 0
    for c in range(n_chunks):
        total += chunk_active[c]
        if chunk_active[c] > 0:
            busy += 1
    keep = (total + W - 1) // W  # the chunks the in-flight lanes fit in
    if keep >= busy:
        return
    dst = 0
    for src in range(keep * W, n_chunks * W):
        if lane_var[src] < 0:
            continue
        while lane_var[dst] >= 0:
            dst += 1
        o_src = _off(src)
        o_dst = _off(dst)
        for row in range(N_ROWS):
            blk[row * W + o_dst] = blk[row * W + o_src]
        blk[ROW_DONE * W + o_src] = 1.0
        # the idle attempts the destination lane waited so far belong to its last (finished) variant
        stats_out[N_STATS, lo + last_var[dst]] += idle[dst]
        idle[dst] = 0.0
        lane_var[dst] = lane_var[src]
        last_var[dst] = lane_var[src]
        lane_var[src] = -1
        chunk_active[src // W] -= 1
        chunk_active[dst // W] += 1


@jit
def _start_lane(blk, o, params, col, cmd_t, cmd_v, sup_t, sup_v, dmp_t, dmp_v, events, solver, h_max, traces, r):
    """Load variant ``col`` into the lane at offset o: parameters, derived rows, initial state, metric
    accumulators, first step and plan, and trace sample 0 if it is recorded (r: its row, -1: not)."""
    for k in range(N_PARAMS):
        blk[k * W + o] = params[k, col]
    derive(blk, o, W)
    c0 = channel_at(cmd_t, cmd_v, -command_delay(blk, o, W), 1)
    u0 = channel_at(sup_t, sup_v, 0.0, 1)
    d0 = channel_at(dmp_t, dmp_v, 0.0, 1)
    s0 = initial_state(blk, o, W, c0, u0)
    for k in range(N_STATES):
        blk[(ROW_STATE + k) * W + o] = s0[k]
        blk[(ROW_PREV + k) * W + o] = s0[k]
    acc = ROW_ACC * W + o
    M.reset_accumulators(blk, acc, W)
    y_true, ym, _v, aux, q = monitor(blk, o, W, 0.0, channel_at(cmd_t, cmd_v, 0.0, 1), u0, s0)
    M.start(blk, acc, W, y_true, ym, aux, q)
<<EXTRA_START>>    blk[ROW_T * W + o] = 0.0
    blk[ROW_T1 * W + o] = 0.0
    blk[ROW_H * W + o] = min(solver[S.V_H_INIT], h_max)
    blk[ROW_EVENT * W + o] = -1.0
    blk[ROW_DONE * W + o] = 0.0
    blk[ROW_FORCED * W + o] = 0.0
    for k in range(N_STATS):
        blk[(ROW_STATS + k) * W + o] = 0.0
    blk[ROW_REF0 * W + o] = _frac(channel_at(cmd_t, cmd_v, 0.0, 1)) * blk[STROKE_ROW * W + o]
    _plan(blk, o, cmd_t, cmd_v, sup_t, sup_v, dmp_t, dmp_v, events)
    if r >= 0:
        o_ = outputs(blk, o, W, 0.0, c0, u0, d0, s0)
        for k in range(N_OUTPUTS):
            traces[r, k, 0] = o_[k]
        traces[r, COMMAND_OUTPUT, 0] = channel_at(cmd_t, cmd_v, 0.0, 1)


@jit
def _finish_lane(blk, o, col, settings, t_end, metrics_out, status_out, stats_out):
    """Write the results of the lane's finished variant into column ``col``."""
    acc = ROW_ACC * W + o
    status_out[col] = 1 if blk[acc + M.A_FAILED * W] > 0.0 else 0
    M.finalize(blk, acc, W, settings, t_end, metrics_out, col)
<<EXTRA_FINALIZE>>    for k in range(N_STATS):
        stats_out[k, col] = blk[(ROW_STATS + k) * W + o]
    stats_out[N_STATS, col] = 0.0


@jit
def _block_decision(blk, n_lanes, fixed):
    """Shared step: if any active lane rejects, every lane rejects (the accepted ones are put back)."""
    reject = False
    for lane in range(n_lanes):
        o = _off(lane)
        if blk[ROW_DONE * W + o] == 0.0 and not (fixed > 0.0 or blk[ROW_ERR * W + o] <= 1.0):
            reject = True
    if reject:
        for lane in range(n_lanes):
            o = _off(lane)
            if blk[ROW_DONE * W + o] == 0.0 and blk[ROW_ERR * W + o] <= 1.0:
                for k in range(N_STATES):
                    blk[(ROW_STATE + k) * W + o] = blk[(ROW_PREV + k) * W + o]
                blk[ROW_FORCED * W + o] = 1.0


@jit
def _block_step(blk, n_lanes):
    """Shared step: every active lane takes the block's smallest step end (its steps then land on every
    lane's events)."""
    t1 = math.inf
    h = math.inf
    for lane in range(n_lanes):
        o = _off(lane)
        if blk[ROW_DONE * W + o] == 0.0:
            t1 = min(t1, blk[ROW_T1 * W + o])
            h = min(h, blk[ROW_H * W + o])
    for lane in range(n_lanes):
        o = _off(lane)
        if blk[ROW_DONE * W + o] == 0.0:
            blk[ROW_H * W + o] = h
            _set_end(blk, o, t1)


@jit
def _record(blk, o, traces, r, rec_next, j, record_dt, n_samples, t0, t1, cmd_t, cmd_v, sup_t, sup_v, dmp_t, dmp_v):
    """Trace samples at i * record_dt inside the accepted step (t0, t1], from the linear dense output
    (rec_next[j]: the next sample of the block's variant j)."""
    delay = command_delay(blk, o, W)
    i = rec_next[j]
    while i < n_samples and i * record_dt <= t1 + EVENT_EPS_S:
        ts = i * record_dt
        w = min(max((ts - t0) / (t1 - t0), 0.0), 1.0)
        y = <<DENSE>>
        o_ = outputs(blk, o, W, ts, channel_at(cmd_t, cmd_v, ts - delay, 1), channel_at(sup_t, sup_v, ts, 1),
                     channel_at(dmp_t, dmp_v, ts, 1), y)
        for k in range(N_OUTPUTS):
            traces[r, k, i] = o_[k]
        traces[r, COMMAND_OUTPUT, i] = channel_at(cmd_t, cmd_v, ts, 1)  # logged as sent, before the delay
        i += 1
    rec_next[j] = i


# Single-variant adapters (stride 1): the reference solver integrates the very same rhs.
@njit(cache=True, error_model="numpy")
def rhs_vector(blk, t, command_ma, supply_factor, dump_open, y, out):
    """dy/dt of one variant (stride 1) into ``out``: the reference solver's right-hand side."""
    f, _j, _c = rhs(blk, 0, 1, t, command_ma, supply_factor, dump_open, <<YVEC>>)
    for k in range(N_STATES):
        out[k] = f[k]


@njit(cache=True, error_model="numpy")
def outputs_vector(blk, t, command_ma, supply_factor, dump_open, y, out):
    o = outputs(blk, 0, 1, t, command_ma, supply_factor, dump_open, <<YVEC>>)
    for k in range(N_OUTPUTS):
        out[k] = o[k]


@njit(cache=True, error_model="numpy")
def prepare_single(params_column):
    """Block buffer of one variant (stride 1) with derived values filled in."""
    blk = np.zeros(N_ROWS)
    for k in range(N_PARAMS):
        blk[k] = params_column[k]
    derive(blk, 0, 1)
    return blk


@njit(cache=True, error_model="numpy")
def initial_vector(blk, command_ma, supply_factor):
    s = initial_state(blk, 0, 1, command_ma, supply_factor)
    out = np.empty(N_STATES)
    for k in range(N_STATES):
        out[k] = s[k]
    return out
'''


def _tuple(expr: str, n: int) -> str:
    return "(" + ", ".join(expr.format(k=k) for k in range(n)) + ("," if n == 1 else "") + ")"


def _stages_source(tableau, n: int) -> tuple[str, str, str]:
    """The stage code of _attempt_chunk, its error-norm lines and the stage inputs of _plan."""
    plan = []
    T = tableau.kernel_coefficients()
    s = tableau.stages
    lines = []
    for i in range(s):
        c_i = float(T["times"][i])
        if i == 0:
            t_expr, side = "t0", 1
        elif abs(c_i - 1.0) < 1e-14:
            t_expr, side = "t1 - EVENT_EPS_S", -1
        else:
            t_expr, side = f"t0 + {c_i!r} * h", 1
        t_in = {"t0": "t", "t1 - EVENT_EPS_S": "t1"}.get(t_expr, f"t + {c_i!r} * (t1 - t)")
        ins = ", ".join(f"blk[(ROW_IN + {3 * i + c}) * W + lane]" for c in range(3))
        plan += [f"    blk[(ROW_IN + {3 * i + c}) * W + o] = _channel(blk, ROW_CH + {2 * c}, o, {t_in})" for c in range(3)]
        if i == 0:
            lines.append(f"    f1, jac, cpl = rhs(blk, lane, W, {t_expr}, {ins}, s)")
            lines.append("    fac = w_factor(gh, jac, cpl)")
        else:
            terms = [(float(T["a"][i, j]), j) for j in range(i) if T["a"][i, j] != 0.0 and abs(T["a"][i, j]) > 1e-15]
            y_expr = _tuple("s[{k}]" + "".join(f" + {a!r} * u{j + 1}[{{k}}]" for a, j in terms), n)
            lines.append(f"    y{i + 1} = {y_expr}")
            lines.append(f"    f{i + 1}, _j{i + 1}, _c{i + 1} = rhs(blk, lane, W, {t_expr}, {ins}, y{i + 1})")
        cterms = [(float(T["gc"][i, j]), j) for j in range(i) if abs(T["gc"][i, j]) > 1e-15]
        r_expr = _tuple(f"gh * f{i + 1}[{{k}}]" + "".join(f" + {c!r} * u{j + 1}[{{k}}]" for c, j in cterms), n)
        lines.append(f"    u{i + 1} = w_solve(fac, {r_expr})")
    m = [float(x) for x in T["m"]]
    e = [float(x) for x in T["e"]]
    y_new = _tuple("s[{k}]" + "".join(f" + {m[j]!r} * u{j + 1}[{{k}}]" for j in range(s) if m[j] != 0.0), n)
    lines.append(f"    y = project(blk, lane, W, {y_new})")
    err = []
    for k in range(n):
        est = " + ".join(f"{e[j]!r} * u{j + 1}[{k}]" for j in range(s) if e[j] != 0.0)
        err.append(f"    q = ({est}) / (atol[{k}] + rtol * max(abs(s[{k}]), abs(y[{k}])))\n    acc += q * q")
    indent = " " * 4
    return ("\n".join(indent + x for x in lines), "\n".join(indent + x for x in "\n".join(err).split("\n")),
            "\n".join(plan))


EXTRA_METRIC_CALLS = {  # rendered only for a hooks.py that declares N_EXTRA_ACCUMULATORS (module docstring)
    "EXTRA_IMPORT": "from .hooks import N_EXTRA_ACCUMULATORS, extra_finalize, extra_start, extra_update\n",
    "EXTRA_ROWS": " + N_EXTRA_ACCUMULATORS",
    "EXTRA_START": "    extra_start(blk, o, W, acc + M.N_ACCUMULATORS * W, s0)\n",
    "EXTRA_UPDATE": "                extra_update(blk, o, W, acc + M.N_ACCUMULATORS * W, settings, t0, t1, _load(blk, ROW_PREV, o), s)\n",
    "EXTRA_FINALIZE": "    extra_finalize(blk, acc + M.N_ACCUMULATORS * W, W, settings, t_end, metrics_out, col)\n",
}


TRACKING_UPDATE = (  # the tracking metrics' update, left out for a hooks.py that declares TRACKING_METRICS = False
    "                M.update(blk, acc, W, settings, t0, t1, in_holds(hold_bounds, t0, t1), y_true, ym, blk[ROW_REF0 * W + o],\n"
    "                         _frac(cmd1) * stroke, stroke, v, aux, q)\n")

STATE_EVENT_CALLS = {  # rendered only for a hooks.py that defines next_state_event (module docstring)
    "STATE_EVENT_IMPORT": "from .hooks import next_state_event\n",
    "STATE_EVENT": "    ev = min(ev, next_state_event(blk, o, W, t, _load(blk, ROW_STATE, o)))\n"
                   "    blk[ROW_EVENT * W + o] = ev\n",
}


def has_state_events(hooks_file: Path) -> bool:
    """True if a model's hooks.py defines ``next_state_event`` (read without importing it)."""
    if not hooks_file.exists():
        return False
    tree = ast.parse(hooks_file.read_text())
    return any(isinstance(node, ast.FunctionDef) and node.name == "next_state_event" for node in tree.body)


def has_tracking_metrics(hooks_file: Path) -> bool:
    """False if a model's hooks.py declares ``TRACKING_METRICS = False`` (read without importing it)."""
    if not hooks_file.exists():
        return True
    tree = ast.parse(hooks_file.read_text())
    return not any(isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "TRACKING_METRICS" for t in node.targets)
                   and isinstance(node.value, ast.Constant) and node.value.value is False for node in tree.body)


def has_extra_metrics(hooks_file: Path) -> bool:
    """True if a model's hooks.py declares ``N_EXTRA_ACCUMULATORS`` (read without importing it)."""
    if not hooks_file.exists():
        return False
    tree = ast.parse(hooks_file.read_text())
    return any(isinstance(node, ast.Assign) and any(getattr(t, "id", None) == "N_EXTRA_ACCUMULATORS" for t in node.targets)
               for node in tree.body)


def render(model: str, n_states: int, method: str = KERNEL_METHOD, extra_metrics: bool = False,
           state_events: bool = False, tracking_metrics: bool = True) -> str:
    """Source of ``sims/models/<model>/kernel.py`` for a model with ``n_states`` states (``extra_metrics``:
    with the calls of the model's own metric hooks; ``state_events``: with its next_state_event;
    ``tracking_metrics``: False leaves out the tracking metrics' update, for a model whose metrics are all
    its own)."""
    n = n_states
    tableau = METHODS[method]
    stages, err_lines, plan_lines = _stages_source(tableau, n)
    # Both operands of every select are loaded first: a load inside one branch of a conditional
    # expression is control flow LLVM cannot turn into a select, and the lane loop stays scalar.
    store_lines = "\n".join(
        f"        prev = blk[p + {k} * W]\n"
        f"        blk[p + {k} * W] = s[{k}] if ok else prev\n"
        f"        blk[r + {k} * W] = y[{k}] if ok else s[{k}]" for k in range(n))
    src = TEMPLATE
    parts = {
        "MODEL": model,
        "METHOD": tableau.name,
        "N_STAGES": str(tableau.stages),
        "GAMMA": repr(tableau.gamma),
        "EXPONENT": repr(error_exponent(tableau)),
        "LOAD": _tuple("blk[r + {k} * W]", n),
        "STAGES": stages,
        "ERR": err_lines,
        "PLAN_INPUTS": plan_lines,
        "INV_N": repr(1.0 / n),
        "STORE": store_lines,
        "ATOL": _tuple("a * STATE_SCALE[{k}]", n),
        "DENSE": _tuple("blk[(ROW_PREV + {k}) * W + o] + w * (blk[(ROW_STATE + {k}) * W + o] - blk[(ROW_PREV + {k}) * W + o])", n),
        "YVEC": _tuple("y[{k}]", n),
        "STROKE": "STROKE_ROW",
    }
    parts.update({key: (call if extra_metrics else "") for key, call in EXTRA_METRIC_CALLS.items()})
    parts.update({key: (call if state_events else "") for key, call in STATE_EVENT_CALLS.items()})
    parts["TRACKING_UPDATE"] = TRACKING_UPDATE if tracking_metrics else ""
    for key, value in parts.items():
        src = src.replace(f"<<{key}>>", value)
    src = src.replace("from .hooks import (\n", "from .hooks import (\n    COMMAND_OUTPUT, STROKE_ROW,\n", 1)
    return src


def render_model(model: str, method: str = KERNEL_METHOD) -> str:
    """``render`` for the model package ``model``, with the optional hooks its hooks.py declares."""
    hooks = MODELS_ROOT / model / "hooks.py"
    return render(model, _state_count(MODELS_ROOT / model / "rhs.py"), method, has_extra_metrics(hooks),
                  has_state_events(hooks), has_tracking_metrics(hooks))


def kernel_path(model: str) -> Path:
    return MODELS_ROOT / model / "kernel.py"


def _state_count(rhs_file: Path) -> int:
    """Number of states, read from the literal ``STATE_NAMES`` tuple of a model's rhs.py without importing
    it (so a kernel can be rendered before its model package has finished importing)."""
    tree = ast.parse(rhs_file.read_text())
    names = [node.value for node in tree.body if isinstance(node, ast.Assign)
             and any(getattr(t, "id", None) == "STATE_NAMES" for t in node.targets)]
    if not names or not isinstance(names[0], ast.Tuple):
        raise SystemExit(f"{rhs_file}: STATE_NAMES must be a literal tuple (the kernel generator counts it)")
    return len(names[0].elts)


def generated_models() -> dict:
    """Models whose kernel is generated (those with a hooks.py): name -> number of states."""
    return {folder.name: _state_count(folder / "rhs.py")
            for folder in sorted(MODELS_ROOT.iterdir()) if (folder / "hooks.py").exists()}


def _user_cache_folder() -> Path:
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return root / "actuator-fmea" / "kernels"


def load_kernel(package: str) -> ModuleType:
    """The compiled kernel module of the model package ``package`` (e.g. ``sims.models.servo``).

    Renders the template, writes ``<package folder>/kernel.py`` if its content differs (atomically:
    concurrent imports by Dask workers see the old or the new file, never half of one), and imports
    it as ``<package>.kernel``. A read-only package folder gets the file in a per-user cache folder,
    imported under the same module name, so its relative imports and Numba's on-disk cache still work.
    """
    model = package.rsplit(".", 1)[1]
    method = os.environ.get("SIMS_KERNEL_METHOD", KERNEL_METHOD)  # another tableau only to compare methods
    if method not in METHODS:
        raise SystemExit(f"SIMS_KERNEL_METHOD={method}: not one of {', '.join(METHODS)}")
    src = render_model(model, method)
    path = kernel_path(model)
    if not (path.exists() and path.read_text() == src):
        try:
            atomic_write_bytes(path, src.encode())
        except OSError:  # an installed, read-only package
            path = _user_cache_folder() / model / "kernel.py"
            path.parent.mkdir(parents=True, exist_ok=True)
            if not (path.exists() and path.read_text() == src):
                atomic_write_bytes(path, src.encode())
    name = f"{package}.kernel"
    if name in sys.modules:
        return sys.modules[name]
    if path == kernel_path(model):
        return importlib.import_module(name)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def main(argv=None) -> int:
    """Render every generated kernel, to read one (imports render them anyway)."""
    method = os.environ.get("SIMS_KERNEL_METHOD", KERNEL_METHOD)
    for model, n in generated_models().items():
        src = render_model(model, method)
        atomic_write_bytes(kernel_path(model), src.encode())
        print(f"wrote {kernel_path(model)} ({method})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
