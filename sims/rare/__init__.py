"""Rare-event estimation: P[g(U) <= 0] for U independent standard normal, down to 1e-7 and below.

``estimate(limit_state, dim, method=...)`` with ``limit_state`` taking an (n, dim) array of standard
normal inputs and returning n values (failure where <= 0). It is called in batches (hundreds to
thousands of inputs per call), which is what makes it fast on a vectorised kernel. Model-independent:
a campaign maps its uncertain inputs to standard normals (``sims.campaign.rare``).

Methods (each module cites its source and states its assumptions):

- ``"subset"``: subset simulation (Au & Beck 2001) with adaptive conditional sampling (Papaioannou
  et al. 2015); any dimension, any number of failure regions the levels reach. ``sims.rare.subset``
- ``"is"``: cross-entropy importance sampling with a Gaussian mixture (Kurtz & Song 2013; Geyer et
  al. 2019); fewest calls in low dimension (<= 20). ``sims.rare.importance``
- ``"mc"``: crude Monte Carlo with a Wilson interval, the reference. ``sims.rare.crude``

When to use which, and the measured figures: docs/rare.md.
"""
from __future__ import annotations

import math

import numpy as np

from ..parameters import InputError
from .crude import crude_monte_carlo, required_calls
from .importance import cross_entropy
from .result import Level, LimitState, LimitStateCalls, RareEventResult
from .subset import CONDITIONAL_PROBABILITY, MIN_RUNS, subset_simulation

METHODS = ("subset", "is", "mc")
IS_MAX_DIM = 20  # beyond, the Gaussian-mixture fit needs far more samples than a stage has (Geyer et al. 2019)

__all__ = ["METHODS", "Level", "RareEventResult", "check_arguments", "estimate", "required_calls"]


def _positive_int(value, name: str, low: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise InputError(f"{name}: must be an integer >= {low}, got {value!r}")
    return int(value)


def check_arguments(dim: int, method: str, target_cov: float, max_calls: int, seed: int = 0,
                    samples_per_level: int | None = None, mixture_components: int = 1) -> tuple:
    """The arguments of ``estimate`` checked and completed (default samples_per_level), before any call.

    The budget checks: at least one level; for subset simulation the MIN_RUNS runs its CoV estimate
    needs, and a target CoV not below what even a one-level problem (P = p0) allows with the budget.
    """
    dim = _positive_int(dim, "dim")
    if method not in METHODS:
        raise InputError(f"method: must be one of {', '.join(METHODS)}, got {method!r}")
    if isinstance(target_cov, bool) or not isinstance(target_cov, (int, float)) or not 0 < target_cov < 1:
        raise InputError(f"target_cov: must be a number in (0, 1), got {target_cov!r}")
    max_calls = _positive_int(max_calls, "max_calls")
    seed = _positive_int(seed, "seed", 0)
    mixture_components = _positive_int(mixture_components, "mixture_components")
    if samples_per_level is None:
        samples_per_level = {"subset": 500, "is": 500 * max(2, mixture_components), "mc": 10_000}[method]
    samples_per_level = _positive_int(samples_per_level, "samples_per_level", 100)
    if method == "subset" and samples_per_level % 10:
        raise InputError(f"samples_per_level: must be a multiple of 10 for subset simulation (p0 = 0.1), got {samples_per_level}")
    if max_calls < samples_per_level:
        raise InputError(f"max_calls: {max_calls:,} is below one level ({samples_per_level:,} samples_per_level)")
    if method == "is" and dim > IS_MAX_DIM:
        raise InputError(f"method: 'is' is for dim <= {IS_MAX_DIM} (the mixture fit degenerates beyond), got dim {dim}; "
                         f"use 'subset'")
    if method == "subset":
        if max_calls < MIN_RUNS * samples_per_level:
            raise InputError(f"max_calls: {max_calls:,} is below the {MIN_RUNS} subset runs of at least "
                             f"{samples_per_level:,} calls that the CoV estimate needs")
        smallest_cov = math.sqrt((1 - CONDITIONAL_PROBABILITY) / (CONDITIONAL_PROBABILITY * max_calls))
        if target_cov < smallest_cov:
            raise InputError(f"target_cov: {target_cov:g} is below what max_calls = {max_calls:,} allows for subset "
                             f"simulation (CoV >= {smallest_cov:.3g} even at P = {CONDITIONAL_PROBABILITY:g})")
    return dim, method, float(target_cov), max_calls, seed, samples_per_level, mixture_components


def estimate(limit_state: LimitState, dim: int, method: str = "subset", target_cov: float = 0.1,
             max_calls: int = 1_000_000, seed: int = 0, samples_per_level: int | None = None,
             mixture_components: int = 1) -> RareEventResult:
    """Estimate P[limit_state(U) <= 0], U ~ N(0, I_dim), to coefficient of variation ``target_cov``.

    limit_state: maps an (n, dim) float array of standard normals to n floats (any unit; failure <= 0);
      NaN is refused, +-inf allowed (ordered as usual).
    dim: number of independent standard normal inputs (>= 1).
    method: "subset", "is" or "mc" (see the module docstring).
    target_cov: stop once the estimated CoV (sd / mean, dimensionless) is at most this.
    max_calls: limit-state evaluations allowed (counted per input, not per batch).
    seed: seeds numpy's default generator; the same arguments give the same result.
    samples_per_level: subset: samples per level N of each run (a multiple of 10, p0 = 0.1; default
      500); is: samples per adaptation stage and first estimation batch (default 500 per mixture
      component, at least 1000, so each component is fitted to >= 50 samples at rho = 0.1); mc: batch
      size (default 10,000).
    mixture_components: is only: Gaussians in the mixture (at least the number of disjoint failure regions).

    Raises InputError (one line naming the argument) for bad arguments, a budget too small for one
    level, a target CoV the budget cannot reach, or a limit state returning the wrong shape or NaN.
    """
    if not callable(limit_state):
        raise InputError(f"limit_state: must be a function of an (n, dim) array, got {type(limit_state).__name__}")
    dim, method, target_cov, max_calls, seed, samples_per_level, mixture_components = check_arguments(
        dim, method, target_cov, max_calls, seed, samples_per_level, mixture_components)
    calls = LimitStateCalls(limit_state, dim, max_calls)
    rng = np.random.default_rng(seed)
    if method == "subset":
        return subset_simulation(calls, float(target_cov), rng, samples_per_level)
    if method == "is":
        return cross_entropy(calls, float(target_cov), rng, samples_per_level, mixture_components)
    return crude_monte_carlo(calls, float(target_cov), rng, samples_per_level)
