"""Batched least-squares fits of the model to measured tests (the ``bic_scan`` strategy's evaluator).

Every evaluation of the model goes through one vectorised kernel call per
test file for a whole batch of parameter sets: the finite-difference
Jacobian (the point plus one perturbed set per fitted parameter) is a single
call, and so is the start-value scan of all candidate effects.

Residual rows are (model - data) / noise sd per measured channel and sample
(so a perfect model leaves rows of unit variance), plus one row x_i per
baseline parameter for its Gaussian prior (x is measured in prior sds).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from ..profiles import Profile
from ..core.solver import Solver
from ..simulate import metric_settings, run_kernel
from .data import Test

FD_STEP = 0.02           # finite-difference step in x units (prior sds or effect scales)
FAILED_RESIDUAL = 1e3    # rows of a variant whose integration failed (pushes the optimiser back)


@dataclass
class Knob:
    name: str            # parameter of the table
    start: float         # value at x = 0
    unit: float          # value change per unit of x
    lo: float            # bounds on x
    hi: float
    prior: bool          # a baseline parameter with a Gaussian prior (x ~ N(0, 1))


TRACE_BUFFERS = 4  # traces arrays an Evaluator keeps for reuse (Evaluator.simulate(reuse=True))


def _block(n: int) -> int:
    return 4 if n <= 2 else 8 if n <= 12 else 16 if n <= 24 else 32


class Evaluator:
    """Simulates batches of parameter sets on the tests and returns normalised residuals."""

    def __init__(self, spec, tests: list[Test], base: np.ndarray, dt_s: float | None = None):
        """``dt_s``: a fixed step; None (the default) integrates under the kernel's error control."""
        self.spec = spec
        self.model = spec.name
        self.channels = spec.diagnosis.channels  # measured column -> model output
        self.tests = tests
        self.base = base
        self.dt_s = dt_s
        self.solver = Solver() if dt_s is None else Solver(fixed_dt_s=dt_s)
        self.out_index = {n: i for i, n in enumerate(self.spec.output_names)}
        self.n_sim = 0  # variant-simulations run (for the report)
        # (test index, part, sets) -> a traces array, reused by the callers that keep no view of it (residuals(),
        # discovery's rows); the last TRACE_BUFFERS shapes only (each is up to a few hundred MB)
        self._trace_buffers = {}

    def params(self, knobs: list[Knob], X: np.ndarray, ties: dict) -> np.ndarray:
        """Parameter matrix (n_params, n_sets) for x rows X (n_sets, n_knobs)."""
        P = np.repeat(self.base[:, None], X.shape[0], axis=1)
        names = self.spec.table.names
        for j, k in enumerate(knobs):
            P[names.index(k.name)] = k.start + k.unit * X[:, j]
        for dep, (src, offset) in ties.items():
            if any(k.name == src for k in knobs):
                P[names.index(dep)] = P[names.index(src)] + offset
        lo = np.array([p.min for p in self.spec.table.parameters])[:, None]
        hi = np.array([p.max for p in self.spec.table.parameters])[:, None]
        return np.clip(P, lo, hi)

    def simulate(self, P: np.ndarray, part: str, reuse: bool = False) -> list:
        """Per test: (model outputs at the data samples (n_sets, n_out, n_samples) or None, failed mask).

        ``reuse``: the traces are written into the previous call's array where the shape is the same (a fit
        simulates one shape dozens of times); only for a caller that drops the outputs before the next call."""
        out = []
        for i_test, test in enumerate(self.tests):
            mask = test.fit_mask if part == "fit" else test.heldout_mask if part == "heldout" else np.ones_like(test.fit_mask)
            if not mask.any():
                out.append((None, None))
                continue
            end = float(test.time_s[np.flatnonzero(mask)[-1]])
            prof = test.profile
            # traces on the data's own sample grid from the kernel's dense output (any step)
            sample_dt = float(np.median(np.diff(test.time_s))) if test.time_s.size > 1 else 1e-3
            if end < prof.duration_s - 1e-12:
                prof = Profile(**{**prof.__dict__, "duration_s": end + 2 * sample_dt})
            n = P.shape[1]
            _m, status, _cols, tr, _st = run_kernel(self.model, np.ascontiguousarray(P), prof, self.solver,
                                                    metric_settings(prof, model=self.model), tuple(range(n)), sample_dt, _block(n),
                                                    traces_out=self._trace_buffers.get((i_test, part, n)) if reuse else None)
            if reuse:  # a fit alternates its cost (one set) and its Jacobian (one set per knob, plus one): one array each
                self._trace_buffers.pop((i_test, part, n), None)
                self._trace_buffers[(i_test, part, n)] = tr  # the most recent last
                while len(self._trace_buffers) > TRACE_BUFFERS:
                    self._trace_buffers.pop(next(iter(self._trace_buffers)))
            self.n_sim += n
            t_sim = np.arange(tr.shape[2]) * sample_dt
            n_need = int(np.flatnonzero(mask)[-1]) + 1
            t = test.time_s[:n_need]
            on_grid = n_need <= tr.shape[2] and np.allclose(t, t_sim[:n_need], rtol=0, atol=1e-9)
            if on_grid:
                sampled = tr[:, :, :n_need]
            else:  # data off a regular grid: linear interpolation of the outputs that are measured
                tt = np.minimum(t, t_sim[-1])
                k = np.clip(np.searchsorted(t_sim, tt, side="right") - 1, 0, t_sim.size - 2)
                w = (tt - t_sim[k]) / (t_sim[k + 1] - t_sim[k])
                sampled = np.full((n, tr.shape[1], n_need), np.nan)
                rows = sorted({self.out_index[self.channels[c]] for c in test.channels} | {self.out_index["position_m"]})
                sampled[:, rows, :] = tr[:, rows, :][:, :, k] * (1 - w) + tr[:, rows, :][:, :, k + 1] * w
            out.append((sampled, status != 0))
        return out

    def residuals(self, P: np.ndarray, part: str) -> np.ndarray:
        """Normalised residual rows (n_sets, n_rows) over the tests' samples of ``part``."""
        rows = []
        sims = self.simulate(P, part, reuse=True)
        for test, (y, failed) in zip(self.tests, sims):
            if y is None:
                continue
            mask = test.fit_mask if part == "fit" else test.heldout_mask if part == "heldout" else (test.fit_mask | test.heldout_mask)
            mask = mask[: y.shape[2]]
            for col, meas in test.channels.items():
                r = (y[:, self.out_index[self.channels[col]], :][:, mask] - meas[: y.shape[2]][mask]) / test.sigma[col]
                r[failed] = FAILED_RESIDUAL
                r[~np.isfinite(r)] = FAILED_RESIDUAL
                rows.append(r)
        return np.concatenate(rows, axis=1)

    def traces(self, P: np.ndarray) -> list:
        """Model outputs at every data sample of every test for one parameter set: list of {column: values}."""
        out = []
        for test, (y, _failed) in zip(self.tests, self.simulate(P, "all")):
            out.append({f"model_{name}": y[0, i] for name, i in self.out_index.items()} |
                       {col: y[0, self.out_index[self.channels[col]]] for col in test.channels})
        return out


@dataclass
class FitResult:
    knobs: list
    x: np.ndarray
    values: dict          # parameter -> fitted value
    sd: dict              # parameter -> standard deviation (Jacobian, scaled by the reduced chi^2 when > 1)
    cost_fit: float       # mean squared normalised residual on the fit part
    n_fit: int
    nfev: int
    njev: int


def fit(ev: Evaluator, knobs: list[Knob], ties: dict, x0: np.ndarray, max_nfev: int = 15,
        fd_step: float = FD_STEP) -> FitResult:
    """scipy least_squares (trf, bounds) with the batched finite-difference Jacobian as ``jac``.

    ``fd_step`` (x units): a step of a whole scale unit gives a secant over the friction band of a part
    that sticks, where the default step sees the part stuck and a slope of 0 (``bic_scan``'s retry).
    """
    prior = np.array([k.prior for k in knobs])
    lo = np.array([k.lo for k in knobs])
    hi = np.array([k.hi for k in knobs])
    cache = {}

    def stack(x, rdata):
        return np.concatenate([rdata, x[prior]])

    def fun(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = ev.residuals(ev.params(knobs, x[None, :], ties), "fit")[0]
        return stack(x, cache[key])

    def jac(x):
        h = np.where(x + fd_step <= hi, fd_step, -fd_step)
        X = np.repeat(x[None, :], len(x) + 1, axis=0)
        X[1:] += np.diag(h)
        key = x.tobytes()
        have = key in cache
        R = ev.residuals(ev.params(knobs, X[1:] if have else X, ties), "fit")
        r0 = cache[key] if have else R[0]
        Rp = R if have else R[1:]
        J = ((Rp - r0[None, :]) / h[:, None]).T
        Jp = np.zeros((prior.sum(), len(x)))
        Jp[np.arange(prior.sum()), np.flatnonzero(prior)] = 1.0
        return np.vstack([J, Jp])

    x0 = np.clip(x0, lo + 1e-9, hi - 1e-9)
    sol = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf", x_scale=1.0,
                        ftol=1e-5, xtol=1e-5, gtol=1e-8, max_nfev=max_nfev)
    r = sol.fun
    n_data = r.size - int(prior.sum())
    dof = max(n_data - len(knobs), 1)
    chi2_red = float(np.sum(r[:n_data] ** 2) / dof)
    J = sol.jac
    try:
        cov_x = np.linalg.pinv(J.T @ J) * max(1.0, chi2_red)
    except np.linalg.LinAlgError:
        cov_x = np.full((len(knobs), len(knobs)), np.nan)
    values = {k.name: float(k.start + k.unit * xi) for k, xi in zip(knobs, sol.x)}
    sd = {k.name: float(abs(k.unit) * np.sqrt(max(cov_x[i, i], 0.0))) for i, k in enumerate(knobs)}
    return FitResult(knobs, sol.x, values, sd, float(np.mean(r[:n_data] ** 2)), n_data, int(sol.nfev), int(sol.njev or 0))
