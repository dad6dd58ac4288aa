"""Benchmark of sims.rare (a script, not a test): limit-state calls and wall time to CoV 0.1.

    NUMBA_NUM_THREADS=1 python benchmarks/rare.py            # both tables, about a minute on one core

Table 1: for each reference problem (sims/rare/problems.py) and linear limit states at P = 1e-3 ...
1e-7 in 10 dimensions, the median over 5 seeds of the calls and the wall time each method needs for
CoV <= 0.1, against crude Monte Carlo's (1 - p) / (p delta^2). Table 2: calibration over 20 seeds
(the test's criterion): how often the exact P lies in the 95 % interval, the CoV measured over the
20 estimates against the mean reported CoV; and, for subset simulation, what Au & Beck's summed
level CoV alone (Level.cov) would have reported.
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from scipy import stats

from sims.rare import estimate, required_calls
from sims.rare.problems import linear, reference_problems

TARGET_COV = 0.1
IS_OPTIONS = {"series_four_branch": {"mixture_components": 4}, "two_opposite_planes": {"mixture_components": 2}}


def methods_for(problem) -> list[tuple[str, dict]]:
    out = [("subset", {})]
    if problem.dim <= 20:
        out.append(("is", IS_OPTIONS.get(problem.name, {})))
    if required_calls(problem.probability, TARGET_COV) <= 1e6:
        out.append(("mc", {}))
    return out


def problems_for_table_1():
    by_level = []
    for p in (1e-3, 1e-5, 1e-7):
        problem = linear(10, beta=float(stats.norm.isf(p)))
        by_level.append(problem.__class__(f"linear_10d_P{p:.0e}", problem.dim, problem.limit_state, problem.probability,
                                          problem.form_probability, problem.source))
    return reference_problems() + by_level


def table_1(seeds: int) -> None:
    print(f"# calls and wall time to CoV <= {TARGET_COV} (median over {seeds} seeds), against crude MC's (1-p)/(p d^2)")
    print(f"{'problem':<24} {'dim':>4} {'exact P':>10} {'method':<7} {'calls':>9} {'wall s':>7} {'CoV':>6} "
          f"{'P/exact':>8} {'crude MC calls':>15} {'saving':>8}")
    for problem in problems_for_table_1():
        crude = required_calls(problem.probability, TARGET_COV)
        for method, options in methods_for(problem):
            calls, walls, covs, ratios = [], [], [], []
            for seed in range(seeds):
                start = time.perf_counter()
                r = estimate(problem.limit_state, problem.dim, method, target_cov=TARGET_COV, max_calls=10_000_000,
                             seed=seed, **options)
                walls.append(time.perf_counter() - start)
                calls.append(r.n_calls)
                covs.append(r.cov)
                ratios.append(r.probability / problem.probability)
            print(f"{problem.name:<24} {problem.dim:>4} {problem.probability:>10.3e} {method:<7} {np.median(calls):>9,.0f} "
                  f"{np.median(walls):>7.2f} {np.median(covs):>6.3f} {np.median(ratios):>8.3f} {crude:>15,.0f} "
                  f"{crude / np.median(calls):>8.0f}", flush=True)


def table_2(seeds: int) -> None:
    print(f"\n# calibration over {seeds} seeds at target CoV {TARGET_COV}: exact P inside the 95 % interval, "
          f"measured CoV (sd of the estimates / exact P) against the mean reported CoV")
    print(f"{'problem':<24} {'method':<7} {'covered':>8} {'measured CoV':>13} {'reported CoV':>13} {'Au-Beck sum':>12} "
          f"{'mean P/exact':>13}")
    for problem in reference_problems():
        options_by_method = dict(methods_for(problem))
        if problem.dim <= 20:
            options_by_method["is"] = IS_OPTIONS.get(problem.name, {})
        for method, options in options_by_method.items():
            results = [estimate(problem.limit_state, problem.dim, method, target_cov=TARGET_COV, max_calls=10_000_000,
                                seed=s, **options) for s in range(seeds)]
            estimates = np.array([r.probability for r in results])
            covered = sum(r.interval[0] <= problem.probability <= r.interval[1] for r in results)
            formula = "-"
            if method == "subset":  # each run's levels summed (Au & Beck eq. 28), pooled over the runs
                per_result = []
                for r in results:
                    run_cov2 = [sum(lv.cov ** 2 for lv in r.levels if lv.run == k) for k in range(r.runs)]
                    per_result.append(np.sqrt(np.sum(run_cov2)) / r.runs)
                formula = f"{np.mean(per_result):.3f}"
            print(f"{problem.name:<24} {method:<7} {covered:>5}/{seeds} {estimates.std(ddof=1) / problem.probability:>13.3f} "
                  f"{np.mean([r.cov for r in results]):>13.3f} {formula:>12} {estimates.mean() / problem.probability:>13.3f}",
                  flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5, help="seeds per entry of table 1 (table 2 uses 20)")
    args = parser.parse_args()
    table_1(args.seeds)
    table_2(20)


if __name__ == "__main__":
    main()
