"""sims.rare against reference problems with independently computed probabilities.

For each (problem, method) pair, 20 seeds at target CoV 0.1: the exact probability must lie in the
reported 95 % interval for at least 18 of them, and the CoV measured over the 20 estimates must be
within +-50 % of the mean reported CoV. The problems and the sources of their exact values are in
sims/rare/problems.py; the 95 % coverage of 20 seeds can fail by chance (about 7 % for an exactly
calibrated method), so these seeds are fixed and a failure after a change is a real signal.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, stats

from sims.parameters import InputError
from sims.rare import estimate, required_calls
from sims.rare.problems import linear, paraboloid, series_four_branch, two_opposite_planes

SEEDS = range(20)

PROBLEMS = {p.name: p for p in (linear(10), linear(100), series_four_branch(), two_opposite_planes(), paraboloid())}

# (problem, method, options): subset simulation on every problem; importance sampling where it is meant
# to work (low dimension, one mixture component per failure region); crude MC where it is affordable.
CASES = [(name, "subset", {}) for name in PROBLEMS] + [
    ("linear_10d", "is", {}),
    ("series_four_branch", "is", {"mixture_components": 4}),
    ("two_opposite_planes", "is", {"mixture_components": 2}),
    ("series_four_branch", "mc", {}),
]


def test_reference_probabilities_against_second_derivation():
    """The exact values of sims.rare.problems, re-derived here along another route (or the published figure)."""
    assert PROBLEMS["linear_10d"].probability == pytest.approx(2.866515718791933e-07, rel=1e-12)  # Phi(-5)
    # Waarts (2000) gives 2.22e-3 for k = 7, to the digits printed.
    assert PROBLEMS["series_four_branch"].probability == pytest.approx(2.22e-3, abs=0.005e-3)
    # Paraboloid: condition on the last coordinate instead of on the chi-square sum.
    beta, kappa, dim = 5.0, 0.1, 10
    other, _ = integrate.quad(lambda y: stats.norm.pdf(y) * stats.chi2.sf(2 * (beta - y) / kappa, dim - 1),
                              -np.inf, np.inf, epsabs=1e-16, epsrel=1e-12, limit=200)
    assert PROBLEMS["paraboloid_10d"].probability == pytest.approx(other, rel=1e-8)
    assert PROBLEMS["paraboloid_10d"].probability > 15 * PROBLEMS["paraboloid_10d"].form_probability  # FORM badly wrong
    assert PROBLEMS["two_opposite_planes"].probability == pytest.approx(stats.norm.sf(4.0) + stats.norm.sf(4.3), rel=1e-12)


@pytest.mark.parametrize("name, method, options", CASES, ids=[f"{n}-{m}" for n, m, _ in CASES])
def test_interval_covers_and_cov_is_calibrated(name, method, options):
    problem = PROBLEMS[name]
    results = [estimate(problem.limit_state, problem.dim, method, target_cov=0.1, max_calls=2_000_000, seed=s, **options)
               for s in SEEDS]
    covered = sum(r.interval[0] <= problem.probability <= r.interval[1] for r in results)
    estimates = np.array([r.probability for r in results])
    measured_cov = estimates.std(ddof=1) / problem.probability
    reported_cov = np.mean([r.cov for r in results])
    assert covered >= 18, f"exact P {problem.probability:.4g} inside only {covered} of 20 intervals"
    assert abs(measured_cov / reported_cov - 1) <= 0.5, f"measured CoV {measured_cov:.3f}, reported {reported_cov:.3f}"
    assert all(r.n_calls <= 2_000_000 for r in results)


def test_same_seed_same_result_and_weights_reproduce_the_estimate():
    problem = PROBLEMS["two_opposite_planes"]
    for method, options in (("subset", {}), ("is", {"mixture_components": 2}), ("mc", {"samples_per_level": 100_000})):
        seen = []

        def recording(u):
            seen.append(u.copy())
            return problem.limit_state(u)

        kwargs = dict(target_cov=0.3, max_calls=3_000_000, seed=7, **options)
        a = estimate(recording, problem.dim, method, **kwargs)
        b = estimate(problem.limit_state, problem.dim, method, **kwargs)
        assert (a.probability, a.cov, a.n_calls) == (b.probability, b.cov, b.n_calls)
        assert estimate(problem.limit_state, problem.dim, method, **{**kwargs, "seed": 8}).probability != a.probability
        u = np.concatenate(seen)
        assert len(u) == a.n_calls == len(a.sample_weight) == len(a.sample_level)
        failed = problem.limit_state(u) <= 0
        assert np.sum(a.sample_weight * failed) == pytest.approx(a.probability, rel=1e-12)
        if method != "is":  # subset and MC weights are masses of a partition of the input space
            assert a.sample_weight.sum() == pytest.approx(1.0, rel=1e-12)


def test_subset_levels_follow_p0():
    problem = PROBLEMS["linear_100d"]
    r = estimate(problem.limit_state, problem.dim, "subset", target_cov=0.3, seed=1)
    first_run = [lv for lv in r.levels if lv.run == 0]
    # Phi(-5) = 2.9e-7 lies between 1e-7 and 1e-6: six intermediate levels at p0 = 0.1 and a last one.
    assert len(first_run) == 7
    assert all(lv.conditional_probability == 0.1 for lv in first_run[:-1])
    thresholds = [lv.threshold for lv in first_run]
    assert thresholds == sorted(thresholds, reverse=True) and thresholds[-1] == 0.0
    # Level j's threshold is where P(g <= b) = 0.1^(j+1): b = 5 - Phi^-1(1 - 0.1^(j+1)), within sampling error.
    for j, lv in enumerate(first_run[:-1]):
        assert lv.threshold == pytest.approx(5 - stats.norm.isf(0.1 ** (j + 1)), abs=0.25)
    assert 0.2 < np.mean([lv.acceptance_rate for lv in first_run[1:]]) < 0.7  # aCS adapts towards 0.44


def test_crude_mc_interval_and_required_calls():
    # P(u1 > 1) = 0.1587: 10,000 samples at seed 3 give k failures; the interval is Wilson's for k of n.
    r = estimate(lambda u: 1.0 - u[:, 0], 1, "mc", target_cov=0.05, seed=3, samples_per_level=1000)
    k = round(r.probability * r.n_calls)
    z = stats.norm.ppf(0.975)
    centre = (k / r.n_calls + z * z / (2 * r.n_calls)) / (1 + z * z / r.n_calls)
    assert 0.5 * (r.interval[0] + r.interval[1]) == pytest.approx(centre, rel=1e-9)
    # It stops at the first batch of 1000 past (1 - p) / (p delta^2) = 2121 calls (10 % for the noise in p).
    assert r.cov <= 0.05 and r.n_calls <= 1.1 * required_calls(stats.norm.sf(1.0), 0.05) + 1000
    assert required_calls(1e-6, 0.1) == pytest.approx(99_999_900)


def _wrong_shape(u):
    return np.ones((len(u), 2))


def _nan_at_origin(u):
    return np.where(np.abs(u[:, 0]) < 3, 1.0, np.nan)


@pytest.mark.parametrize("kwargs, message", [
    (dict(limit_state=lambda u: 5 - u[:, 0], dim=2, max_calls=200), "below one level"),
    (dict(limit_state=lambda u: 5 - u[:, 0], dim=2, max_calls=4000), "subset runs"),
    (dict(limit_state=lambda u: 5 - u[:, 0], dim=2, max_calls=20_000, target_cov=0.01), "target_cov"),
    (dict(limit_state=lambda u: 4.5 - u[:, 0], dim=2, max_calls=20_000, method="is", target_cov=0.001), "target_cov"),
    (dict(limit_state=lambda u: 5 - u[:, 0], dim=0), "dim"),
    (dict(limit_state=lambda u: 5 - u[:, 0], dim=2.5), "dim"),
    (dict(limit_state=_wrong_shape, dim=2), "shape (500, 2)"),
    (dict(limit_state=_nan_at_origin, dim=2), "NaN"),
    (dict(limit_state=lambda u: 5 - u[:, 0], dim=2, method="form"), "method"),
    (dict(limit_state=lambda u: 5 - u[:, 0], dim=30, method="is"), "dim <= 20"),
    (dict(limit_state=lambda u: np.floor(3 - u[:, 0]), dim=2), "continuous"),
    (dict(limit_state=lambda u: 5 - u[:, 0], dim=2, target_cov=0), "target_cov"),
    (dict(limit_state=lambda u: 5 - u[:, 0], dim=2, samples_per_level=505), "multiple of 10"),
])
def test_bad_input_is_one_clear_input_error(kwargs, message):
    with pytest.raises(InputError) as caught:
        estimate(**kwargs)
    text = str(caught.value)
    assert message in text and "\n" not in text


def test_a_count_of_zero_failures_gives_an_honest_mc_interval():
    r = estimate(lambda u: 10 - u[:, 0], 1, "mc", max_calls=10_000, seed=0)
    assert r.probability == 0 and math.isinf(r.cov) and not r.converged
    assert r.interval[1] == pytest.approx(3.84 / 10_000, rel=0.01)  # Wilson's upper bound at k = 0: z^2 / (n + z^2)
