"""Python API: simulate many variants of a model on one test profile with the vectorised core."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .models import get_model
from .core.solver import DEFAULT_ATOL, DEFAULT_RTOL, Solver
from .core.tracking import DEFAULT_RECORD_DT_S
from .parameters import InputError



@dataclass
class SimulationResult:
    model: str
    profile: object             # the model's profile object (sims.profiles.Profile for tracking models)
    solver: Solver              # error control (rtol, atol) or a fixed step
    params: np.ndarray          # (n_parameters, n_variants)
    metrics: pd.DataFrame       # one row per variant, METRIC_NAMES columns, solver statistics, status
    status: np.ndarray          # 0 ok, 1 numerics_failed
    trace_time_s: np.ndarray    # (n_samples,)
    traces: dict                # variant index -> DataFrame of outputs

    @property
    def dt_s(self) -> float | None:
        """The fixed step, or None under error control."""
        return self.solver.fixed_dt_s


def metric_settings(profile, overrides: dict | None = None, where: str = "metrics", *, model: str) -> np.ndarray:
    """The metric/monitor settings vector of a model's kernel for a profile (with overrides)."""
    return get_model(model).metric_settings(profile, overrides, where)


def run_kernel(model_name: str, params: np.ndarray, profile, solver, settings: np.ndarray,
               record: tuple = (), record_dt_s: float | None = None, block: int | None = None,
               traces_out: np.ndarray | None = None):
    """Low-level call of a model's kernel (sims.core.tracking.run_kernel for the tracking models).

    Returns (metrics (N_METRICS, n), status (n,), record_cols, traces, step statistics). ``traces_out`` (the
    tracking models): an array to write the traces into when it has their shape (sims.core.tracking.run_kernel)."""
    spec = get_model(model_name)
    if traces_out is not None:
        return spec.run_kernel(spec, params, profile, solver, settings, record, record_dt_s, block, traces_out=traces_out)
    return spec.run_kernel(spec, params, profile, solver, settings, record, record_dt_s, block)


def make_solver(spec, profile, rtol: float | None = None, atol: float | None = None, dt_s: float | None = None) -> Solver:
    """The solver of a run: a fixed step if ``dt_s`` is given (or the model has no error control), else
    error control at rtol/atol (defaults: the model's, else sims.core.solver's)."""
    if dt_s is not None and (rtol is not None or atol is not None):
        raise InputError("solver: give either a fixed step (dt) or tolerances (rtol/atol), not both")
    if dt_s is not None:
        if not (isinstance(dt_s, (int, float)) and 0 < dt_s <= 0.01):
            raise InputError(f"dt: must be in (0, 0.01] s, got {dt_s!r}")
        return Solver(fixed_dt_s=float(dt_s))
    if not spec.error_control:
        own = getattr(profile, "default_dt", None)
        return Solver(fixed_dt_s=own(spec.default_dt_s) if own else spec.default_dt_s)
    d_rtol, d_atol = default_tolerances(spec)
    return Solver(rtol=d_rtol if rtol is None else float(rtol), atol=d_atol if atol is None else float(atol))


def default_tolerances(spec) -> tuple[float, float]:
    """(rtol, atol) of a run that gives none: the model's own default (ModelSpec.default_tolerance) or
    sims.core.solver's."""
    if spec.default_tolerance is not None:
        return spec.default_tolerance, spec.default_tolerance
    return DEFAULT_RTOL, DEFAULT_ATOL


def simulate(model: str, profile="consecutive_ramps", n_variants: int = 1,
             overrides: dict | None = None, params: np.ndarray | None = None, duration_s: float | None = None,
             rtol: float | None = None, atol: float | None = None, dt_s: float | None = None,
             profile_settings: dict | None = None, record: tuple = (0,),
             sample_rate_hz: float | None = None, metric_overrides: dict | None = None,
             block: int | None = None) -> SimulationResult:
    """Simulate ``n_variants`` variants (defaults + ``overrides``, or a full ``params`` matrix).

    ``overrides`` maps parameter names to a scalar or a per-variant array. The integrator keeps each
    variant's local error within ``rtol`` / ``atol`` (atol x each state's typical magnitude); ``dt_s``
    asks for a fixed step instead (comparisons). Traces of the variants in ``record`` are sampled at
    ``sample_rate_hz`` (default 2 kHz, the seed rig's rate; the fixed step's rate with ``dt_s``).
    """
    spec = get_model(model)
    prof = profile if not isinstance(profile, str) else spec.profiles.build_profile(profile, profile_settings, duration_s)
    solver = make_solver(spec, prof, rtol, atol, dt_s)
    if params is None:
        if n_variants < 1:
            raise InputError(f"n_variants: must be >= 1, got {n_variants}")
        params = spec.table.build(n_variants, overrides)
    record_dt = None
    if sample_rate_hz:
        if not (sample_rate_hz > 0 and np.isfinite(sample_rate_hz)):
            raise InputError(f"sample rate: must be a finite number > 0 Hz, got {sample_rate_hz!r}")
        record_dt = 1.0 / sample_rate_hz
    record = tuple(r for r in record if 0 <= r < params.shape[1])
    metrics, status, cols, traces, stats = run_kernel(model, params, prof, solver,
                                                      metric_settings(prof, metric_overrides, model=model),
                                                      record, record_dt, block)
    df = pd.DataFrame(metrics.T, columns=list(spec.metric_names))
    df.insert(0, "variant", np.arange(params.shape[1]))
    for name in ("steps_accepted", "steps_rejected", "error_estimate_max"):
        df[f"solver_{name}"] = stats[name]
    df["status"] = np.where(status == 0, "ok", "numerics_failed")
    step = record_dt or solver.fixed_dt_s or DEFAULT_RECORD_DT_S
    t = np.arange(traces.shape[2]) * step
    out = {int(c): pd.DataFrame(traces[i].T, columns=list(spec.output_names)).assign(time_s=t) for i, c in enumerate(cols)}
    return SimulationResult(model, prof, solver, params, df, status, t, out)
