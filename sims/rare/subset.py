"""Subset simulation (Au & Beck 2001) with adaptive conditional sampling (Papaioannou et al. 2015).

Au, S.-K., Beck, J. L. (2001). Estimation of small failure probabilities in high dimensions by subset
simulation. Probabilistic Engineering Mechanics 16(4), 263-277.
Papaioannou, I., Betz, W., Zwirglmaier, K., Straub, D. (2015). MCMC algorithms for subset simulation.
Probabilistic Engineering Mechanics 41, 89-103.

P(F) is written as the product P(F_1) P(F_2|F_1) ... P(F|F_m-1) over nested domains
F_j = {g <= b_j}, each threshold b_j chosen as the p0-quantile of the current level's samples, so each
conditional probability is p0 (0.1) and can be estimated with N samples. Level 0 is crude Monte Carlo;
each later level grows N p0 Markov chains of length 1/p0 from the samples of the previous level that
lie in F_j (the seeds), with the adaptive conditional-sampling move (aCS, Papaioannou et al. 2015
Algorithm 5): component-wise candidate v_k = rho_k u_k + sqrt(1 - rho_k^2) xi_k, accepted when
g(v) <= b_j; its spread sigma_k = min(1, lambda s_k) (s_k the seeds' sample standard deviation) is
adapted towards an acceptance rate of 0.44. The candidate leaves the standard normal density
invariant, so only the limit state decides acceptance, and the chains work in any dimension.

Here all chains advance together: one chain step of every chain is one batch of limit-state calls
(N p0 inputs), and lambda is adapted after each step (Papaioannou adapts after each group of chains).

Assumptions: the inputs are independent standard normals; g is continuous near every intermediate
threshold (ties between distinct inputs at a threshold are refused); the chains start in
stationarity (the seeds are distributed as the previous level's conditional law), so the estimate is
asymptotically unbiased with a bias of order 1/N.

Coefficient of variation. Au & Beck (2001) eqs. 27-29 give each level's
delta_j^2 = (1 - p_j) / (N p_j) (1 + gamma_j), gamma_j = 2 sum_k (1 - k N_c / N) rho_j(k), from the
indicator correlation along the chains; it is computed for every level (``Level.cov``, ``Level.gamma``).
Summing the delta_j^2 treats the levels as uncorrelated, and on the reference problems
(sims/rare/problems.py, docs/rare.md) that sum under-reports the scatter of the estimate by up to
40 % (the levels are correlated through their seeds). So the reported CoV is measured instead: the
method makes R >= 10 independent runs of N samples per level and reports the mean, with CoV
s / (sqrt(R) P) from the runs' sample standard deviation s (or Au & Beck's figure pooled over the
runs, if larger: ten runs can happen to agree) and a Student-t (R - 1 degrees of freedom) log-normal
interval. The number of runs follows Stein's two-stage rule: 10 runs, then, decided once, as many as
their scatter says the target needs, plus 20 %.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from ..parameters import InputError
from .result import CONFIDENCE, Level, LimitStateCalls, RareEventResult, lognormal_interval

CONDITIONAL_PROBABILITY = 0.1  # p0 of Au & Beck (2001); 0.1 is their and Papaioannou's recommendation
LAMBDA_START = 0.6  # aCS initial scaling, Papaioannou et al. (2015) Sect. 5.2
TARGET_ACCEPTANCE = 0.44  # optimal acceptance of a one-dimensional random walk (Papaioannou et al. 2015)
MIN_RUNS = 10  # independent runs before their scatter is trusted as the CoV (9 degrees of freedom)
PLAN_MARGIN = 1.2  # plan 20 % more runs than the first runs' CoV asks: that CoV is itself uncertain
MAX_LEVELS = 40  # p0^40 = 1e-40: beyond this the limit state is not meaningfully rare, it never fails


class _BudgetExhausted(Exception):
    def __init__(self, level: int, threshold: float):
        super().__init__(level, threshold)
        self.level, self.threshold = level, threshold


@dataclass
class _Run:
    samples_per_level: int
    probability: float
    cov: float
    levels: list
    weight_index: np.ndarray  # calls that carry probability mass in this run ...
    weight_value: np.ndarray  # ... and that mass
    n_calls: int


def _gamma(indicator: np.ndarray, p: float) -> float:
    """Au & Beck (2001) eq. 29: correlation factor of the level estimate from chains ``indicator`` (steps, chains)."""
    steps, chains = indicator.shape
    n = steps * chains
    r0 = p * (1.0 - p)
    if r0 == 0.0:
        return 0.0
    x = indicator.astype(float)
    gamma = 0.0
    for k in range(1, steps):
        r_k = np.sum(x[:-k] * x[k:]) / (n - k * chains) - p * p
        gamma += 2.0 * (1.0 - k * chains / n) * r_k / r0
    return gamma


def _one_run(calls: LimitStateCalls, rng: np.random.Generator, n: int, run: int, lam: float) -> tuple[_Run, float]:
    dim = calls.dim
    n_chains = int(round(n * CONDITIONAL_PROBABILITY))
    steps = n // n_chains
    if calls.remaining() < n:
        raise _BudgetExhausted(0, math.inf)
    first = calls.n_calls
    u = rng.standard_normal((n, dim))
    g = calls(u, 0)
    index = np.arange(first, first + n)
    levels = []
    weight_index, weight_value = [], []
    mass = 1.0  # P(F_j), the probability of the current level's domain (1 at level 0)
    delta2 = 0.0
    threshold_before = math.inf
    acceptance = math.nan
    calls_at_level = n
    for level in range(MAX_LEVELS):
        order = np.argsort(g, kind="stable")
        low, high = order[n_chains - 1], order[n_chains]
        threshold = 0.5 * (g[low] + g[high])
        final = threshold <= 0.0
        if final:
            threshold = 0.0
            inside = g <= 0.0
            p = float(inside.mean())
        else:
            if g[low] == g[high] and index[low] != index[high]:
                raise InputError(f"limit_state: distinct inputs tie at g = {g[low]:.6g} at subset level {level}: "
                                 f"g must be continuous (a count or a saturated metric has plateaus)")
            if threshold >= threshold_before:
                raise InputError(f"limit_state: subset level {level} makes no progress (threshold {threshold:.6g})")
            inside = np.zeros(n, dtype=bool)
            inside[order[:n_chains]] = True
            p = CONDITIONAL_PROBABILITY
        gamma = 0.0 if level == 0 else _gamma(inside.reshape(steps, n_chains), p)
        level_delta2 = (1.0 - p) / (n * p) * (1.0 + gamma)
        delta2 += level_delta2
        levels.append(Level(run, level, float(threshold), p, math.sqrt(level_delta2), gamma, n, calls_at_level, acceptance))
        # The population's samples outside the next domain stand for F_j minus F_j+1, each with mass P(F_j)/N
        # (at the last level all of them stand for F_m-1): these weights sum to 1 and give P for g <= 0.
        carries = np.ones(n, dtype=bool) if final else ~inside
        weight_index.append(index[carries])
        weight_value.append(np.full(int(carries.sum()), mass / n))
        if final:
            probability = mass * p
            return _Run(n, probability, math.sqrt(delta2), levels, np.concatenate(weight_index),
                        np.concatenate(weight_value), calls.n_calls - first), lam
        mass *= p
        threshold_before = threshold
        if calls.remaining() < n_chains * (steps - 1):
            raise _BudgetExhausted(level + 1, threshold)
        # Seeds: the population members in F_j+1; each grows one chain, the seed being its first state.
        seeds = order[:n_chains]
        state_u, state_g, state_index = u[seeds], g[seeds], index[seeds]
        spread = np.std(state_u, axis=0, ddof=1)
        chain_u, chain_g, chain_index = [state_u], [state_g], [state_index]
        accepted_total = 0
        for step in range(1, steps):
            sigma = np.minimum(1.0, lam * spread)
            rho = np.sqrt(1.0 - sigma * sigma)
            candidate = rho * state_u + sigma * rng.standard_normal((n_chains, dim))
            start = calls.n_calls
            candidate_g = calls(candidate, level + 1)
            accept = candidate_g <= threshold
            state_u = np.where(accept[:, None], candidate, state_u)
            state_g = np.where(accept, candidate_g, state_g)
            state_index = np.where(accept, np.arange(start, start + n_chains), state_index)
            chain_u.append(state_u)
            chain_g.append(state_g)
            chain_index.append(state_index)
            rate = float(accept.mean())
            accepted_total += int(accept.sum())
            lam = math.exp(math.log(lam) + (rate - TARGET_ACCEPTANCE) / math.sqrt(step))
        # Population in step-major order: row t * n_chains + c is chain c at step t (what _gamma reshapes).
        u = np.concatenate(chain_u)
        g = np.concatenate(chain_g)
        index = np.concatenate(chain_index)
        acceptance = accepted_total / (n_chains * (steps - 1))
        calls_at_level = n_chains * (steps - 1)
    raise InputError(f"limit_state: no failure (g <= 0) after {MAX_LEVELS} subset levels, P < 1e-{MAX_LEVELS}")


def subset_simulation(calls: LimitStateCalls, target_cov: float, rng: np.random.Generator,
                      samples_per_level: int) -> RareEventResult:
    """Independent subset-simulation runs of N = ``samples_per_level`` until the CoV of their mean reaches
    ``target_cov`` (see the module doc for why the CoV comes from the runs' scatter)."""
    n = samples_per_level
    runs: list[_Run] = []
    planned = MIN_RUNS
    lam = LAMBDA_START
    while True:
        # The number of levels is random: keep room for the longest run so far plus one level.
        next_cost = max((r.n_calls for r in runs), default=n) + n * (1 - CONDITIONAL_PROBABILITY)
        if runs and next_cost > calls.remaining():
            if len(runs) < MIN_RUNS:
                raise InputError(f"max_calls = {calls.max_calls:,} allows only {len(runs)} subset runs of about "
                                 f"{runs[0].n_calls:,} calls; the CoV estimate needs {MIN_RUNS} (about "
                                 f"{MIN_RUNS * max(r.n_calls for r in runs):,} calls)")
            break
        try:
            run, lam = _one_run(calls, rng, n, len(runs), lam)
        except _BudgetExhausted as stop:
            if len(runs) >= MIN_RUNS:  # a run longer than any before: keep the finished ones (its calls weigh 0)
                break
            raise InputError(f"max_calls = {calls.max_calls:,} is spent at subset level {stop.level} (threshold "
                             f"{stop.threshold:.4g}, P < {CONDITIONAL_PROBABILITY ** stop.level:.0e}); raise max_calls") from None
        runs.append(run)
        if len(runs) < planned:
            continue
        if len(runs) > MIN_RUNS:
            break
        probability, cov = _pooled(runs)
        if cov <= target_cov:
            break
        # Stein's two-stage rule: the first runs' CoV sets, once, how many runs the target needs. (Re-checking
        # the CoV after every run and stopping when it is low enough would favour runs that came out high.)
        planned = int(math.ceil(PLAN_MARGIN * len(runs) * (cov / target_cov) ** 2))
        needed_calls = calls.n_calls + (planned - len(runs)) * np.mean([r.n_calls for r in runs])
        if needed_calls > calls.max_calls:
            raise InputError(f"target_cov = {target_cov:g} needs about {needed_calls:,.0f} limit-state calls "
                             f"({planned} subset runs; {len(runs)} gave P = {probability:.3g} at CoV {cov:.3f} in "
                             f"{calls.n_calls:,} calls); max_calls is {calls.max_calls:,}")
    probability, cov = _pooled(runs)
    weight = np.zeros(calls.n_calls)
    for r in runs:
        np.add.at(weight, r.weight_index, r.weight_value / len(runs))
    t = float(stats.t.ppf(0.5 + CONFIDENCE / 2, len(runs) - 1))
    return RareEventResult("subset", probability, cov, lognormal_interval(probability, cov, t), calls.n_calls,
                           target_cov, tuple(lv for r in runs for lv in r.levels), len(runs), calls.sample_level, weight)


def _pooled(runs: list[_Run]) -> tuple[float, float]:
    """Mean of the runs' estimates and its CoV from their scatter (sample standard deviation / sqrt(R))."""
    estimates = np.array([r.probability for r in runs])
    mean = float(estimates.mean())
    scatter = float(estimates.std(ddof=1) / math.sqrt(len(runs)) / mean)
    formula = math.sqrt(sum(r.cov ** 2 for r in runs)) / len(runs)
    return mean, max(scatter, formula)
