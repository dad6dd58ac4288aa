"""The result object shared by all rare-event methods, and the one place limit-state calls are made.

Every method calls the limit state through ``LimitStateCalls``: it checks each batch (shape, NaN), counts
calls against the budget, and records for every evaluated input its level and its weight, so that the
weighted evaluated samples estimate the probability of any event (see ``RareEventResult``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from scipy import stats

from ..parameters import InputError

LimitState = Callable[[np.ndarray], np.ndarray]
CONFIDENCE = 0.95


@dataclass(frozen=True)
class Level:
    """One level of subset simulation (or one adaptation stage of importance sampling).

    threshold: the level's intermediate failure domain is ``g <= threshold`` (0 at the last level);
    conditional_probability: P(F_j+1 | F_j) estimated at this level (the probability of the final
      domain given the level for the last one); cov: its coefficient of variation (Au & Beck 2001
      eq. 28, with the chain correlation factor ``gamma``); n_samples: population size; n_calls:
      limit-state calls made at this level; acceptance_rate: of the MCMC move (nan for level 0);
      run: index of the independent subset run the level belongs to.
    """

    run: int
    index: int
    threshold: float
    conditional_probability: float
    cov: float
    gamma: float
    n_samples: int
    n_calls: int
    acceptance_rate: float


@dataclass(frozen=True)
class RareEventResult:
    """A failure-probability estimate P[g(U) <= 0], U standard normal.

    probability: the estimate; cov: its estimated coefficient of variation (standard deviation /
    mean, dimensionless); interval: 95 % confidence interval (Wilson for crude MC, log-normal
    P exp(+-1.96 sqrt(ln(1 + cov^2))) otherwise); n_calls: limit-state evaluations made;
    levels: subset levels or IS adaptation stages (empty for crude MC); runs: independent runs
    pooled (subset simulation repeats runs until the target CoV is met).

    sample_level and sample_weight hold, for every evaluated input in call order, its level and
    its weight: sum(weight * (g <= 0)) is ``probability``. For subset simulation and crude MC the
    weights are the probability masses the samples stand for (they sum to 1), so sum(weight * 1_A)
    estimates P(A) for other events A the levels resolve; for importance sampling they are the
    likelihood ratios phi/h over n of the estimation samples (0 for the adaptation stages).
    """

    method: str
    probability: float
    cov: float
    interval: tuple[float, float]
    n_calls: int
    target_cov: float
    levels: tuple[Level, ...] = ()
    runs: int = 1
    sample_level: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64), repr=False)
    sample_weight: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    @property
    def converged(self) -> bool:
        return self.cov <= self.target_cov

    def summary(self) -> str:
        low, high = self.interval
        return (f"{self.method}: P = {self.probability:.4g}, CoV {self.cov:.3f}, 95 % interval [{low:.4g}, {high:.4g}], "
                f"{self.n_calls:,} limit-state calls")


def lognormal_interval(probability: float, cov: float, z: float | None = None) -> tuple[float, float]:
    """95 % interval P exp(+-z sqrt(ln(1 + cov^2))) of a positive estimator with the given CoV, taken as log-normal.

    Subset estimates are products of level estimates and IS weights are right-skewed, so the log-normal
    interval (never below 0) covers better than P +- z sd when the CoV is large. ``z``: the normal
    quantile by default; subset simulation passes Student's t for its few runs.
    """
    if probability <= 0 or not math.isfinite(cov):
        return 0.0, math.nan if not math.isfinite(cov) else 0.0
    z = float(stats.norm.ppf(0.5 + CONFIDENCE / 2)) if z is None else z
    s = math.sqrt(math.log1p(cov * cov))
    return probability * math.exp(-z * s), probability * math.exp(z * s)


class LimitStateCalls:
    """Calls the user's limit state in batches, checks what it returns and records each call's level."""

    def __init__(self, limit_state: LimitState, dim: int, max_calls: int):
        self.limit_state = limit_state
        self.dim = dim
        self.max_calls = max_calls
        self.n_calls = 0
        self._levels: list[np.ndarray] = []

    def remaining(self) -> int:
        return self.max_calls - self.n_calls

    def __call__(self, u: np.ndarray, level: int) -> np.ndarray:
        n = len(u)
        if self.n_calls + n > self.max_calls:  # pragma: no cover - every method checks its budget first
            raise AssertionError("limit-state budget overrun")
        g = np.asarray(self.limit_state(u))
        if g.shape != (n,):
            raise InputError(f"limit_state: returned shape {g.shape} for {n} inputs of dim {self.dim}; expected ({n},)")
        g = g.astype(float)
        nan = np.isnan(g)
        if nan.any():
            raise InputError(f"limit_state: returned NaN for {int(nan.sum())} of {n} inputs "
                             f"(first at u = {np.array2string(u[np.argmax(nan)], precision=3, threshold=6)})")
        self.n_calls += n
        self._levels.append(np.full(n, level, dtype=np.int64))
        return g

    @property
    def sample_level(self) -> np.ndarray:
        return np.concatenate(self._levels) if self._levels else np.zeros(0, dtype=np.int64)
