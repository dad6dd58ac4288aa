"""Adaptive importance sampling: cross-entropy with a Gaussian mixture (CE-GM).

Kurtz, N., Song, J. (2013). Cross-entropy-based adaptive importance sampling using Gaussian mixture.
Structural Safety 42, 35-44.
Geyer, S., Papaioannou, I., Straub, D. (2019). Cross entropy-based importance sampling using Gaussian
densities revisited. Structural Safety 76, 15-27.

Adaptation (the multilevel CE method, Rubinstein & Kroese 2004 as in Geyer et al. 2019 Algorithm 1):
sample N inputs from the current proposal h (first the standard normal), set the intermediate
threshold b_t = max(0, rho-quantile of g) with rho = 0.1, and refit h to the samples in {g <= b_t}
weighted by phi(u) / h(u) (the likelihood ratio), by weighted expectation-maximisation for a mixture
of ``mixture_components`` Gaussians. When b_t reaches 0 the fitted h approximates the optimal
(zero-variance) density phi(u) 1{g <= 0} / P.

Estimation: fresh samples from that final h (the adaptation samples are not reused, so the estimate
is plain, unbiased importance sampling): P = mean(w), w = 1{g(u) <= 0} phi(u) / h(u),
CoV = sd(w) / (sqrt(n) P); a first batch of N sets the sample size for the target CoV (Stein's two-stage rule).

Assumptions and limits: the inputs are independent standard normals; the dimension is small (the
fitted covariance matrices need many more samples than dim^2; ``estimate`` refuses dim > 20, where
the weights degenerate, Geyer et al. 2019 Sect. 5); the final proposal must cover every failure
region: a region the adaptation missed is missed silently, with a CoV that looks fine, so give at
least as many mixture components as there are disjoint failure regions (or use subset simulation).
Each component's covariance eigenvalues are kept >= 1: with any eigenvalue below 1/2 the weights
phi/h have infinite variance (the integral of phi^2/h diverges) and the reported CoV would mean little;
at >= 1 it is finite with margin (measured: better coverage than a floor of 0.6, docs/rare.md).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.special import logsumexp

from ..parameters import InputError
from .result import Level, LimitStateCalls, RareEventResult, lognormal_interval

QUANTILE = 0.1  # rho: the share of samples that defines each intermediate threshold (Geyer et al. 2019)
MIN_VARIANCE = 1.0  # floor on each component's covariance eigenvalues: >= 1 keeps var(phi/h) finite
MAX_STAGES = 40
EM_ITERATIONS = 100
PLAN_MARGIN = 1.2  # 20 % more samples than the first batch's CoV asks: that CoV is itself uncertain


class GaussianMixture:
    """A mixture of multivariate normals (weights, means (k, dim), covariances (k, dim, dim))."""

    def __init__(self, weights: np.ndarray, means: np.ndarray, covariances: np.ndarray):
        values, vectors = np.linalg.eigh(covariances)
        values = np.maximum(values, MIN_VARIANCE)
        self.weights = weights / weights.sum()
        self.means = means
        self.covariances = np.einsum("kij,kj,klj->kil", vectors, values, vectors)
        self.cholesky = np.linalg.cholesky(self.covariances)
        self.log_det = np.sum(np.log(values), axis=1)

    @classmethod
    def standard_normal(cls, dim: int) -> "GaussianMixture":
        return cls(np.ones(1), np.zeros((1, dim)), np.eye(dim)[None])

    def sample(self, n: int, rng: np.random.Generator) -> np.ndarray:
        component = rng.choice(len(self.weights), size=n, p=self.weights)
        z = rng.standard_normal((n, self.means.shape[1]))
        return self.means[component] + np.einsum("nij,nj->ni", self.cholesky[component], z)

    def component_log_pdf(self, u: np.ndarray) -> np.ndarray:
        """log(weight_k N(u; mean_k, cov_k)), shape (n, k)."""
        dim = u.shape[1]
        out = np.empty((len(u), len(self.weights)))
        for k in range(len(self.weights)):
            z = np.linalg.solve(self.cholesky[k], (u - self.means[k]).T)
            out[:, k] = math.log(self.weights[k]) - 0.5 * (np.sum(z * z, axis=0) + self.log_det[k] + dim * math.log(2 * math.pi))
        return out

    def log_pdf(self, u: np.ndarray) -> np.ndarray:
        return logsumexp(self.component_log_pdf(u), axis=1)


def standard_normal_log_pdf(u: np.ndarray) -> np.ndarray:
    return -0.5 * (np.sum(u * u, axis=1) + u.shape[1] * math.log(2 * math.pi))


def fit_mixture(u: np.ndarray, weight: np.ndarray, components: int, rng: np.random.Generator) -> GaussianMixture:
    """Weighted EM for a Gaussian mixture (Geyer et al. 2019 eqs. 23-25), started from weighted k-means++ centres."""
    keep = weight > 0
    u, weight = u[keep], weight[keep] / weight[keep].sum()
    dim = u.shape[1]
    k = min(components, len(u))
    centres = [u[rng.choice(len(u), p=weight)]]
    for _ in range(1, k):
        distance = np.min([np.sum((u - c) ** 2, axis=1) for c in centres], axis=0) * weight
        if distance.sum() == 0:
            break
        centres.append(u[rng.choice(len(u), p=distance / distance.sum())])
    k = len(centres)
    nearest = np.argmin([np.sum((u - c) ** 2, axis=1) for c in centres], axis=0)
    responsibility = np.eye(k)[nearest]
    mixture = None
    previous = -math.inf
    for _ in range(EM_ITERATIONS):
        mass = weight @ responsibility  # (k,)
        alive = mass > 1e-12
        responsibility, mass = responsibility[:, alive], mass[alive]
        means = (responsibility * weight[:, None]).T @ u / mass[:, None]
        covariances = np.empty((len(mass), dim, dim))
        for j in range(len(mass)):
            centred = u - means[j]
            covariances[j] = (centred * (responsibility[:, j] * weight)[:, None]).T @ centred / mass[j]
        mixture = GaussianMixture(mass, means, covariances)
        log_joint = mixture.component_log_pdf(u)
        log_total = logsumexp(log_joint, axis=1)
        responsibility = np.exp(log_joint - log_total[:, None])
        objective = float(weight @ log_total)
        if objective - previous < 1e-8 * abs(objective):
            break
        previous = objective
    return mixture


def _estimate(ratio: np.ndarray, failed: np.ndarray) -> tuple[float, float]:
    """IS estimate mean(w), w = 1{g <= 0} phi / h, and its CoV sd(w) / (sqrt(n) mean(w)) (infinite without a failure)."""
    w = ratio * failed
    probability = float(w.mean())
    return probability, float(w.std(ddof=1) / math.sqrt(len(w)) / probability) if probability > 0 else math.inf


def cross_entropy(calls: LimitStateCalls, target_cov: float, rng: np.random.Generator, samples_per_level: int,
                  mixture_components: int) -> RareEventResult:
    """CE-GM importance sampling to ``target_cov`` (the sample size by Stein's two-stage rule; see the module doc)."""
    n = samples_per_level
    dim = calls.dim
    proposal = GaussianMixture.standard_normal(dim)
    stages = []
    threshold_before = math.inf
    n_rho = int(round(n * QUANTILE))
    for stage in range(MAX_STAGES):
        if calls.remaining() < 2 * n:  # this stage and at least one estimation batch
            raise InputError(f"max_calls = {calls.max_calls:,} is spent at importance-sampling stage {stage} "
                             f"(threshold {threshold_before:.4g}); raise max_calls")
        u = proposal.sample(n, rng)
        g = calls(u, stage)
        threshold = max(0.0, float(np.sort(g)[n_rho - 1]))
        if threshold >= threshold_before:
            raise InputError(f"limit_state: importance-sampling stage {stage} makes no progress (threshold "
                             f"{threshold:.6g}); g must be continuous")
        log_ratio = standard_normal_log_pdf(u) - proposal.log_pdf(u)
        inside = g <= threshold
        weight = np.where(inside, np.exp(log_ratio - log_ratio[inside].max()), 0.0)
        stages.append(Level(0, stage, threshold, float(inside.mean()), math.nan, math.nan, n, n, math.nan))
        proposal = fit_mixture(u, weight, mixture_components, rng)
        threshold_before = threshold
        if threshold == 0.0:
            break
    else:
        raise InputError(f"limit_state: no failure (g <= 0) after {MAX_STAGES} importance-sampling stages")
    final_stage = len(stages)
    first_final_call = calls.n_calls
    # Stein's two-stage rule, as for subset simulation: a first batch's CoV sets, once, the sample size.
    u = proposal.sample(n, rng)
    failed = calls(u, final_stage) <= 0.0
    ratio = np.exp(standard_normal_log_pdf(u) - proposal.log_pdf(u))
    probability, cov = _estimate(ratio, failed)
    if cov > target_cov:
        needed = int(math.ceil(PLAN_MARGIN * n * (cov / target_cov) ** 2)) - n if math.isfinite(cov) else calls.remaining() + 1
        if needed > calls.remaining():
            raise InputError(f"target_cov = {target_cov:g} needs about {calls.n_calls + needed:,} limit-state calls "
                             f"(importance sampling gave P = {probability:.3g} at CoV {cov:.3f} in {calls.n_calls:,} "
                             f"calls); max_calls is {calls.max_calls:,}")
        more = proposal.sample(needed, rng)
        failed = np.concatenate([failed, calls(more, final_stage) <= 0.0])
        ratio = np.concatenate([ratio, np.exp(standard_normal_log_pdf(more) - proposal.log_pdf(more))])
        probability, cov = _estimate(ratio, failed)
    weight = np.zeros(calls.n_calls)
    weight[first_final_call:] = ratio / len(ratio)  # likelihood ratios: they sum to about 1
    return RareEventResult("is", probability, cov, lognormal_interval(probability, cov), calls.n_calls, target_cov,
                           tuple(stages), 1, calls.sample_level, weight)
