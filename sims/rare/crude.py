"""Crude Monte Carlo with the rare-event result object: the reference the other methods are judged by.

P = k / n for k failures (g <= 0) in n independent standard normal inputs; CoV sqrt((1 - P) / (n P))
(infinite while k = 0); 95 % Wilson score interval (Wilson 1927, ``sims.stats.wilson_interval``),
which keeps its coverage at k = 0 (upper bound about 3.8 / n). To reach CoV delta it needs about
(1 - P) / (P delta^2) calls, the figure the other methods are compared with.
"""
from __future__ import annotations

import math

import numpy as np

from ..parameters import InputError
from ..stats import wilson_interval
from .result import LimitStateCalls, RareEventResult

MIN_FAILURES_TO_PROJECT = 10  # fewer failures give too rough a P to predict the calls the target needs


def required_calls(probability: float, target_cov: float) -> float:
    """Calls crude Monte Carlo needs for CoV ``target_cov`` at ``probability``: (1 - p) / (p delta^2)."""
    return (1.0 - probability) / (probability * target_cov ** 2)


def crude_monte_carlo(calls: LimitStateCalls, target_cov: float, rng: np.random.Generator,
                      batch_size: int) -> RareEventResult:
    failures = 0
    while True:
        batch = min(batch_size, calls.remaining())
        g = calls(rng.standard_normal((batch, calls.dim)), 0)
        failures += int(np.count_nonzero(g <= 0.0))
        n = calls.n_calls
        probability = failures / n
        cov = math.sqrt((1.0 - probability) / (n * probability)) if failures else math.inf
        if cov <= target_cov or calls.remaining() == 0:
            break
        if failures >= MIN_FAILURES_TO_PROJECT and required_calls(probability, target_cov) > calls.max_calls:
            raise InputError(f"target_cov = {target_cov:g} needs about {required_calls(probability, target_cov):,.0f} "
                             f"crude Monte Carlo calls at P = {probability:.3g} ({failures} failures in {n:,}); "
                             f"max_calls is {calls.max_calls:,}")
    return RareEventResult("mc", probability, cov, wilson_interval(failures, n), n, target_cov, (), 1,
                           calls.sample_level, np.full(n, 1.0 / n))
