"""The ``forward_selection`` strategy of ``sims diagnose``: greedy forward selection against a black-box bar.

For models calibrated on a few long runs with their own position loop (a reference_m column):

1. The bar: a black box (first-order lag + dead time from reference_m to position_m) fitted on the
   fitted part by least squares and scored on the held-out part.
2. Calibrate the baseline (``setup.baseline``: each knob fitted as value = table default x exp(x),
   |x| <= its bound) on the fitted part, on every channel of ``setup.channels`` weighed by
   ``setup.channel_scales``; the model-specific estimation step (``setup.estimate``: e.g. controller gains)
   and the per-run conditions (``setup.conditions``: e.g. offsets, load level) come from the data.
3. What the baseline gets wrong: held-out residuals per segment of the test (``setup.segments``).
4. Candidate effects (``setup.candidates``: parameter -> (unit, lo, hi, scan values)): each round every
   remaining candidate is scanned (batched), the best SCAN_FULL_FITS are fitted with the baseline and all
   are scored on the held-out parts by the scaled cost J; the best is adopted if it lowers J by at least
   ADOPT_MARGIN. The verdict is the first adopted effect, ``none`` at the noise level, ``unexplained`` else.
5. A named verdict is checked against discovery on the baseline (``check_named``): where the discovered
   correction terms explain the held-out data better than the named model by ADOPT_MARGIN, the verdict is
   ``unexplained`` with those terms. After ``unexplained`` (or with --discover) discovery (``discover_terms``).
6. The gain: held-out position and pressure RMSE of baseline and extended model, next to the black box.

The simulations run under the kernel's error control at the model's default tolerance (``Problem``; a fixed
step with --dt).

Only the held-out part of a file that is split in time is kept out of the estimation: its run conditions
and the estimated parameters come from the fitted part. A held-out *file*'s conditions are estimated from
its own data, the one piece of information taken from a held-out run.
"""
from __future__ import annotations

import html
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import qmc
from scipy.signal import lfilter

from ..parameters import InputError
from ..simulate import make_solver, metric_settings, run_kernel
from .setup import Part, vocabulary_effect

FIT_SAMPLE_S = 0.01       # the fit's residuals every 10 ms
SCORE_SAMPLE_S = 1e-3     # held-out scores every 1 ms (the bench's sample rate)
ADOPT_MARGIN = 0.10       # an effect is adopted if it cuts the held-out cost J by >= 10 %
NONE_RATIO = 2.5          # verdict "none" when the baseline's held-out J is within 2.5 x the noise alone (see select())
SCAN_FULL_FITS = 8        # named candidates fully fitted per round (the best by the scan)
DISCOVERY_FULL_FITS = 16  # discovery terms fully fitted per round: every term of a library up to this size
RESTART_GAIN = 1e-3       # a fit is restarted from its result until a restart lowers its cost by less than this fraction
MAX_RESTARTS = 3          # at most this many restarts (each at most max_nfev evaluations)


def whole_runs(names, warmup_s: float) -> list[Part]:
    """Each named run from its warm-up on to its end."""
    return [Part(n, warmup_s, warmup_s=warmup_s) for n in names]


def _rmse_key(channel: str) -> str:
    """The score key of a measured column: position_m -> position_rmse_m, p1_pa -> p1_rmse_pa."""
    name, unit = channel.rsplit("_", 1)
    return f"{name}_rmse_{unit}"


# --- black box (the bar) ------------------------------------------------------------------------------------------
def black_box_response(run, time_constant_s: float, delay_s: float) -> np.ndarray:
    """y' = (r(t - delay) - y) / T, exact discretisation on the sample grid (zero-order hold)."""
    dt = float(np.median(np.diff(run.time_s)))
    r = np.interp(run.time_s - delay_s, run.time_s, run.reference_m, left=run.reference_m[0])
    a = np.exp(-dt / max(time_constant_s, 1e-6))
    return lfilter([1.0 - a], [1.0, -a], r, zi=[a * run.reference_m[0]])[0]


def fit_black_box(run, t0_s: float, t1_s: float = float("inf")) -> dict:
    """Least-squares lag and dead time on the samples in [t0_s, t1_s) (the response itself runs over the whole run)."""
    return fit_black_box_parts({run.key: run}, [Part(run.key, t0_s, t1_s)])


def fit_black_box_parts(runs: dict, parts) -> dict:
    def stacked(x):
        out = []
        for part in parts:
            run = runs[part.key]
            m = (run.time_s >= part.t0_s) & (run.time_s < part.t1_s)
            out.append((black_box_response(run, x[0], x[1]) - run.position_m)[m])
        return np.concatenate(out)
    sol = least_squares(stacked, [0.1, 0.05], bounds=([1e-3, 0.0], [2.0, 1.0]), x_scale=[0.05, 0.05])
    return {"time_constant_s": float(sol.x[0]), "delay_s": float(sol.x[1])}


def black_box_rmse(runs: dict, part, bb: dict) -> float:
    run = runs[part.key]
    m = (run.time_s >= part.t0_s) & (run.time_s < part.t1_s)
    return rmse(black_box_response(run, bb["time_constant_s"], bb["delay_s"])[m], run.position_m[m])


def rmse(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


class Problem:
    """Runs, their conditions and batched simulation of parameter sets on them.

    ``estimated``: parameter overrides estimated from the fitted data (``setup.estimate``).
    ``condition_windows``: run -> (t0, t1) over which the run's conditions are estimated; a run split in
    time into a fitted and a held-out part estimates them on the fitted part only.
    ``dt_s``: a fixed step (``sims diagnose --dt``, comparisons); None (the default) integrates under the
    kernel's error control at the model's default tolerances (``rtol``: rtol = atol instead), as a campaign
    does: a fixed step does not resolve a rod that sticks (docs/core.md, Accuracy).
    """

    def __init__(self, spec, runs: list, estimated: dict, condition_windows: dict | None = None, dt_s: float | None = None,
                 rtol: float | None = None):
        self.spec = spec
        self.setup = spec.diagnosis
        self.solver = make_solver(spec, None, rtol=rtol, atol=rtol, dt_s=dt_s)
        self.channels = self.setup.channels          # measured column -> model output
        self.scales = self.setup.channel_scales      # measured column -> residual unit
        self.runs = {r.key: r for r in runs}
        self.controller = estimated
        self.condition_windows = condition_windows or {}
        self.names = spec.table.names
        self.n_sim = 0
        # what fit() may free besides the baseline: the named candidates and the discovery terms
        self.candidates = {**self.setup.candidates, **discovery_terms(self.setup.discovery_sites, spec.table)}

    def conditions(self, run, values: dict) -> dict:
        window = self.condition_windows.get(run.key)
        mask = None if window is None else (run.time_s >= window[0]) & (run.time_s < window[1])
        return self.setup.conditions(run, self.spec, values, mask)

    def base_column(self, run, values: dict) -> np.ndarray:
        over = {**self.controller, **self.conditions(run, values), **values}
        return self.spec.table.build(1, over)[:, 0]

    def simulate(self, run_name: str, sets: list[dict], sample_s: float = FIT_SAMPLE_S) -> dict:
        """Outputs of each parameter set on one run every ``sample_s``: {output: (n_sets, n_samples)} plus the
        sample times and status."""
        run = self.runs[run_name]
        P = np.stack([self.base_column(run, s) for s in sets], axis=1)
        prof = run.profile()
        n = P.shape[1]
        block = 4 if n <= 4 else 8 if n <= 16 else 16
        _m, status, _c, tr, _st = run_kernel(self.spec.name, np.ascontiguousarray(P), prof, self.solver,
                                             metric_settings(prof, model=self.spec.name), tuple(range(n)), sample_s, block)
        self.n_sim += n
        t = np.arange(tr.shape[2]) * sample_s
        out = {name: tr[:, i] for i, name in enumerate(self.spec.output_names)}
        out["time_s"] = t
        out["status"] = status
        return out

    def measured(self, run_name: str, t: np.ndarray) -> dict:
        run = self.runs[run_name]
        idx = np.clip(np.round(t / np.median(np.diff(run.time_s))).astype(int), 0, run.time_s.size - 1)
        return {ch: getattr(run, ch)[idx] for ch in self.channels}

    def noise_cost(self, parts: list[Part]) -> float:
        """The scaled cost J that measurement noise alone gives: each channel's variance over the run's unloaded
        rest window (``Run.rest``), in the fit's units, averaged over channels and parts."""
        out = []
        for part in parts:
            run = self.runs[part.key]
            sds = [np.std(getattr(run, ch)[run.rest]) / self.scales[ch] for ch in self.channels]
            out.append(float(np.mean(np.square(sds))))
        return float(np.mean(out))

    def _per_run(self, parts, sets, sample_s):
        sims = {}
        for part in parts:
            if part.key not in sims:
                sim = self.simulate(part.key, sets, sample_s)
                sims[part.key] = (sim, self.measured(part.key, sim["time_s"]))
        return sims

    def residuals(self, parts: list[Part], sets: list[dict]) -> np.ndarray:
        """Scaled residuals (model - measured) / scale of each set, rows = sets (``setup.channel_scales``)."""
        sims = self._per_run(parts, sets, FIT_SAMPLE_S)
        rows = []
        for part in parts:
            sim, meas = sims[part.key]
            m = (sim["time_s"] >= part.t0_s) & (sim["time_s"] < part.t1_s)
            for ch in self.channels:
                scale = self.scales[ch]
                model = sim[self.channels[ch]]
                r = (model[:, m] - meas[ch][m]) / scale
                r[sim["status"] != 0] = 1e3
                r[~np.isfinite(r)] = 1e3
                rows.append(r)
        return np.concatenate(rows, axis=1)

    def scores(self, parts: list[Part], sets: list[dict]) -> list[dict]:
        """Per set and part: each channel's RMSE and the scaled cost J every SCORE_SAMPLE_S."""
        sims = self._per_run(parts, sets, SCORE_SAMPLE_S)
        out = [dict() for _ in sets]
        for part in parts:
            sim, meas = sims[part.key]
            m = (sim["time_s"] >= part.t0_s) & (sim["time_s"] < part.t1_s)
            for j in range(len(sets)):
                e = {ch: (sim[out_name][j, m] - meas[ch][m]) for ch, out_name in self.channels.items()}
                failed = bool(sim["status"][j]) or not all(np.all(np.isfinite(v)) for v in e.values())
                z = np.concatenate([e[ch] / self.scales[ch] for ch in self.channels])
                out[j][part.label()] = {**{_rmse_key(ch): rmse(e[ch], 0.0) for ch in self.channels},
                                        "cost": float(np.mean(z ** 2)), "failed": failed}
        return out


def _knobs(problem: Problem, effects: list[str]) -> list[tuple]:
    """(parameter, kind, start, unit, lo, hi) of the baseline plus the effects' parameters."""
    table = problem.spec.table
    out = [(n, "log", table.by_name[n].default, 1.0, -bound, bound) for n, bound in problem.setup.baseline.items()]
    for e in effects:
        for n, (unit, lo, hi, _scan) in problem.candidates[e].items():
            off = table.by_name[n].default
            out.append((n, "lin", off, unit, (lo - off) / unit, (hi - off) / unit))
    return out


def _values(knobs, x) -> dict:
    return {k[0]: (k[2] * float(np.exp(xi)) if k[1] == "log" else k[2] + k[3] * float(xi)) for k, xi in zip(knobs, x)}


def fit(problem: Problem, parts: list[Part], effects: list[str], start: dict | None = None, max_nfev: int = 25,
        starts: int = 1, other_starts: tuple = ()) -> dict:
    """Least-squares fit of the baseline (+ effects) on ``parts``; the Jacobian is one batched kernel call.

    ``starts`` > 1 (the eha setup's ``fit_starts`` and ``eha_calibration``'s default, 5): also from starts - 1
    more points of a Halton design over the middle half of each knob's range (deterministic), each fit restarted
    from its own result until a restart gains less than RESTART_GAIN, keeping the lowest cost (docs/models/eha.md
    measures one start against five; ``sims diagnose --starts 1`` is the one start).
    ``other_starts``: more start points (parameter dicts, as ``start``), each descended the same way."""
    knobs = _knobs(problem, effects)
    lo = np.array([k[4] for k in knobs])
    hi = np.array([k[5] for k in knobs])

    def scaled(point):
        x = np.zeros(len(knobs))
        for i, k in enumerate(knobs):
            if point and k[0] in point:
                x[i] = np.log(point[k[0]] / k[2]) if k[1] == "log" else (point[k[0]] - k[2]) / k[3]
            elif k[1] == "lin":  # a zero-gradient start at exactly "off" can stall
                x[i] = min(max(1.0, lo[i]), hi[i])
        return np.clip(x, lo + 1e-6, hi - 1e-6)
    x0 = scaled(start)
    cache = {}
    step = 0.02

    def fun(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = problem.residuals(parts, [_values(knobs, x)])[0]
        return cache[key]

    def jac(x):
        h = np.where(x + step <= hi, step, -step)
        X = [x] + [x + h[i] * np.eye(len(x))[i] for i in range(len(x))]
        R = problem.residuals(parts, [_values(knobs, xx) for xx in X])
        return ((R[1:] - R[0][None, :]) / h[:, None]).T

    def solve(x_start):
        return least_squares(fun, x_start, jac=jac, bounds=(lo, hi), method="trf", x_scale=1.0, ftol=1e-4, xtol=1e-4,
                             max_nfev=max_nfev)

    # With starts > 1 or other_starts each start is restarted from its own result until a restart no longer lowers the cost by
    # RESTART_GAIN: the trust-region solver can stop on a flat stretch of a valley (ftol, xtol), and where it stops
    # then moves with integration errors of 1e-6 (measured on the light run eha_1_4's loading-circuit leakage:
    # stopped at cost 8.070 at rtol 5e-7, 7.945 at 5e-6; one restart from the first reaches 7.945 too).
    def descend(x_start):
        sol = solve(x_start)
        nfev = int(sol.nfev)
        restarts = 0
        for _ in range(MAX_RESTARTS if starts > 1 or other_starts else 0):
            again = solve(sol.x)
            nfev += int(again.nfev)
            restarts += 1
            lower = again.cost < sol.cost * (1.0 - RESTART_GAIN)
            if again.cost < sol.cost:
                sol = again
            if not lower:
                break
        return sol, nfev, restarts

    # Other starts: the baseline's cost on the light run eha_1_4 has two minima 1.4 % apart (motor time constant
    # 94 against 85 ms, bulk modulus 1.3e8 against 9.3e7 Pa), both stationary for the solver at either tolerance.
    points = [x0]
    if starts > 1:
        design = qmc.Halton(d=len(x0), scramble=False).random(starts)[1:]  # row 0 of the unscrambled design is 0
        mid, half = 0.5 * (lo + hi), 0.25 * (hi - lo)
        points += [np.clip(mid + half * (2.0 * u - 1.0), lo + 1e-6, hi - 1e-6) for u in design]
    points += [scaled(point) for point in other_starts]
    sol, nfev, restarts = descend(points[0])
    costs = [float(sol.cost)]
    for x_start in points[1:]:
        other, n_other, r_other = descend(x_start)
        nfev += n_other
        restarts += r_other
        costs.append(float(other.cost))
        if other.cost < sol.cost:
            sol = other
    J = sol.jac
    dof = max(sol.fun.size - len(x0), 1)
    cov = np.linalg.pinv(J.T @ J) * float(np.sum(sol.fun ** 2) / dof)
    values = _values(knobs, sol.x)
    sd = {}
    for i, k in enumerate(knobs):
        sdx = float(np.sqrt(max(cov[i, i], 0.0)))
        sd[k[0]] = values[k[0]] * sdx if k[1] == "log" else abs(k[3]) * sdx
    at_bound = [k[0] for i, k in enumerate(knobs) if sol.x[i] <= lo[i] + 1e-3 or sol.x[i] >= hi[i] - 1e-3]
    return {"effects": list(effects), "values": values, "sd": sd, "cost": float(np.mean(sol.fun ** 2)),
            "nfev": nfev, "restarts": restarts, "start_costs": [2.0 * c / sol.fun.size for c in costs], "at_bound": at_bound}


def heldout(problem: Problem, parts: list[Part], sets: list[dict]) -> list[dict]:
    """Per set: per-part scores, the mean held-out position and pressure RMSE and the mean scaled cost J."""
    per = problem.scores(parts, sets)
    pressures = [_rmse_key(ch) for ch in problem.channels if ch.endswith("_pa")]  # their mean: "pressure_rmse_pa"
    out = []
    for sc in per:
        vals = list(sc.values())
        out.append({"parts": sc, "position_rmse_m": float(np.mean([v["position_rmse_m"] for v in vals])),
                    "pressure_rmse_pa": float(np.mean([sum(v[k] for k in pressures) / len(pressures) for v in vals])),
                    "cost": float(np.mean([v["cost"] for v in vals])), "failed": any(v["failed"] for v in vals)})
    return out


def _scan_start(problem: Problem, parts, current: dict, effects: list[str]) -> dict:
    """Best scan value of each effect's parameter on top of ``current`` (one batched call): effect -> start values."""
    sets, owners = [], []
    for e in effects:
        for n, (_u, _lo, _hi, scan) in problem.candidates[e].items():
            for v in scan:
                sets.append({**current, n: v})
                owners.append((e, n, v))
    R = problem.residuals(parts, sets)
    cost = np.mean(R ** 2, axis=1)
    best = {}
    for (e, n, v), c in zip(owners, cost):
        if e not in best or c < best[e][1]:
            best[e] = ({**current, n: v}, float(c))
    return best


def select(problem: Problem, fit_parts: list[Part], held_parts: list[Part], max_effects: int = 3, log=print,
           baseline_starts: int = 1) -> dict:
    """Calibrate the baseline on ``fit_parts``, then greedy forward selection of effects scored on ``held_parts``.

    Each round: every remaining candidate is scanned (batched), the best SCAN_FULL_FITS are fitted together
    with the baseline parameters, all are scored on the held-out parts by the mean scaled cost J (position
    in 0.05 mm, pressures in bar, the fit's own weighting). The best is adopted if it lowers the held-out J
    by at least ADOPT_MARGIN; the verdict is the first adopted effect ("unexplained" if none). When the
    baseline's held-out J is already within NONE_RATIO of what the measurement noise alone gives
    (``Problem.noise_cost``), the verdict is "none" and no effect is tried: a correctly specified model
    calibrated on one load level and scored on another leaves 1.9x the noise (the model's synthetic runs
    without a hidden effect), every real diagnosis of the shared bench runs more than 5x (docs/diagnose).
    """
    base = fit(problem, fit_parts, [], starts=baseline_starts)
    base_score = heldout(problem, held_parts, [base["values"]])[0]
    noise = problem.noise_cost(held_parts)
    log(f"  baseline: fit cost {base['cost']:.2f}, held-out position RMSE {base_score['position_rmse_m'] * 1e3:.3f} mm, "
        f"pressure {base_score['pressure_rmse_pa'] / 1e5:.2f} bar, J {base_score['cost']:.2f} (noise alone: {noise:.2f})")
    explained = base_score["cost"] <= NONE_RATIO * noise
    adopted, current, current_score, rounds = grow(problem, fit_parts, held_parts, list(problem.setup.candidates), [], base,
                                                   base_score, 0 if explained else max_effects, log,
                                                   effect_starts=baseline_starts > 1)
    return {"fit_parts": [p.label() for p in fit_parts], "heldout_parts": [p.label() for p in held_parts],
            "baseline": {"values": base["values"], "sd": base["sd"], "at_bound": base["at_bound"], "heldout": base_score},
            "extended": {"effects": adopted, "values": current["values"], "sd": current["sd"], "heldout": current_score},
            "cause": "none" if explained else adopted[0] if adopted else "unexplained", "rounds": rounds,
            "noise_cost": noise, "none_ratio": NONE_RATIO, "starts": baseline_starts,
            "gain_pct": 100.0 * (1.0 - current_score["cost"] / base_score["cost"]),
            "position_gain_pct": 100.0 * (1.0 - current_score["position_rmse_m"] / base_score["position_rmse_m"])}


def grow(problem: Problem, fit_parts, held_parts, pool: list[str], adopted: list[str], current: dict, current_score: dict,
         max_new: int, log=print, full_fits: int = SCAN_FULL_FITS, effect_starts: bool = False) -> tuple:
    """Greedy forward selection from ``pool`` on top of ``adopted``: each round every remaining member is scanned
    (batched), the best ``full_fits`` (SCAN_FULL_FITS for the named effects) are fitted with the baseline and all
    adopted ones, all are scored on the held-out parts by the mean scaled cost J, and the best is adopted if it
    lowers J by >= ADOPT_MARGIN; at most ``max_new`` adopted. Only a fitted member can be adopted.
    ``effect_starts`` (``select`` with baseline_starts > 1: eha_calibration): each member fitted from every scan value of its parameters, not
    only from the best one, and the lowest fitted cost kept.
    Returns (adopted, its fit, its held-out score, the rounds' rankings)."""
    adopted = list(adopted)
    n_start = len(adopted)
    rounds = []
    while len(adopted) - n_start < max_new:
        remaining = [e for e in pool if e not in adopted]
        if not remaining:
            break
        scan = _scan_start(problem, fit_parts, current["values"], remaining)
        order = sorted(remaining, key=lambda e: scan[e][1])
        tried = {e: fit(problem, fit_parts, adopted + [e], start=scan[e][0],
                        other_starts=tuple({**current["values"], n: v} for n, (_u, _lo, _hi, values) in problem.candidates[e].items()
                                           for v in values if v != scan[e][0].get(n)) if effect_starts else ())
                 for e in order[:full_fits]}
        names = order
        sets = [tried[e]["values"] if e in tried else scan[e][0] for e in names]
        scores = heldout(problem, held_parts, sets)
        ranking = []
        for e, vals, sc in zip(names, sets, scores):
            f = tried.get(e)
            ranking.append({"effect": e, "fitted": f is not None, "heldout_cost": sc["cost"],
                            "heldout_position_rmse_m": sc["position_rmse_m"], "heldout_pressure_rmse_pa": sc["pressure_rmse_pa"],
                            "gain_pct": 100.0 * (1.0 - sc["cost"] / current_score["cost"]),
                            "position_gain_pct": 100.0 * (1.0 - sc["position_rmse_m"] / current_score["position_rmse_m"]),
                            "params": {k: vals[k] for k in problem.candidates[e]},
                            "sd": {k: f["sd"][k] for k in problem.candidates[e]} if f else {},
                            # a parameter the fit left at the end of its range: the data did not bound it there
                            "at_bound": [k for k in f["at_bound"] if k in problem.candidates[e]] if f else [],
                            "_fit": f, "_score": sc,
                            # a set that fails numerically on a held-out part is flagged, ranked last, never adopted
                            **({"numerics_failed": True} if sc["failed"] or not np.isfinite(sc["cost"]) else {})})
        ranking.sort(key=lambda r: (not r["fitted"], r.get("numerics_failed", False), r["heldout_cost"]))
        for r in ranking:
            log(f"    + {r['effect']:<28s} held-out J {r['heldout_cost']:8.2f} ({r['gain_pct']:+.1f} %), position "
                f"{r['heldout_position_rmse_m'] * 1e3:.3f} mm ({r['position_gain_pct']:+.1f} %)" + ("" if r["fitted"] else "  [scan only]")
                + (f"  [at the bound of its range: {', '.join(r['at_bound'])}]" if r["at_bound"] else "")
                + ("  [numerics failed on a held-out part]" if r.get("numerics_failed") else ""))
        best = ranking[0]
        rounds.append({"on_top_of": list(adopted), "ranking": [{k: v for k, v in r.items() if not k.startswith("_")} for r in ranking]})
        if not best["fitted"] or best.get("numerics_failed") or not best["gain_pct"] >= 100.0 * ADOPT_MARGIN:
            break
        adopted.append(best["effect"])
        current, current_score = best["_fit"], best["_score"]
    return adopted, current, current_score, rounds


# --- discovery: correction terms in the model's balance equations ---------------------------------------------------
MAX_TERMS = 3  # at most three discovered terms in all (issue 20)


def discovery_terms(sites: dict, table) -> dict:
    """The discovery library as fit-able groups: "site:parameter" -> {parameter: (unit, lo, hi, scan values)}.

    ``sites`` (the setup's ``discovery_sites``): site -> {"equation", "reading", "terms": {extension parameter:
    {"symbol", "unit", "scan", "resembles"}}}; the bounds are the parameter table's range of each extension row.
    """
    out = {}
    for site, decl in sites.items():
        for name, term in decl["terms"].items():
            row = table.by_name[name]
            out[f"{site}:{name}"] = {name: (term["unit"], row.min, row.max, tuple(term["scan"]))}
    return out


def discover_terms(problem: Problem, fit_parts, held_parts, d: dict, black_box: dict, log=print) -> dict:
    """Sparse correction terms in the balance equations the setup declares, on top of the named selection.

    Forward selection (``grow``) over the library's terms, with the adoption rule of the named effects: a term
    is kept only if it cuts the held-out cost J of the model it is added to by >= ADOPT_MARGIN; at most
    MAX_TERMS. Every remaining term is fitted each round (up to DISCOVERY_FULL_FITS of them, the best by the
    scan): with the named effects' SCAN_FULL_FITS = 8 a 9-term library left its last-scanned term unfitted, and
    only a fitted term can be adopted. The coefficients are fitted together with the baseline knobs and the adopted named effects (the
    correction enters the dynamics, so each fit simulates); their sds are the least-squares ones from the
    Jacobian scaled by the residual variance, lower bounds because the residuals are not white.
    """
    sites = problem.setup.discovery_sites
    pool = [k for k in problem.candidates if k not in problem.setup.candidates]
    named_effects = list(d["extended"]["effects"])
    named_fit = {"values": d["extended"]["values"], "sd": d["extended"]["sd"]}
    named_score = d["extended"]["heldout"]
    log(f"  discovery on top of [{', '.join(named_effects) or 'baseline'}]: {len(pool)} terms at {len(sites)} sites")
    # with more than one start (``select``'s baseline_starts) each term is fitted from every scan value, as the named effects
    adopted, fit_, score, rounds = grow(problem, fit_parts, held_parts, pool, named_effects, named_fit, named_score,
                                        MAX_TERMS, log, full_fits=DISCOVERY_FULL_FITS, effect_starts=d.get("starts", 1) > 1)
    kept = adopted[len(named_effects):]
    by_site = {}
    for key in kept:
        site, name = key.split(":", 1)
        term = sites[site]["terms"][name]
        row = problem.spec.table.by_name[name]
        value, sd = fit_["values"][name], fit_["sd"][name]
        by_site.setdefault(site, []).append({
            "parameter": name, "feature": term["symbol"], "coefficient": value, "sd": sd, "unit": row.unit,
            "meaning": row.description, "resembles": term["resembles"](value)})
    channels = [_rmse_key(ch) for ch in problem.channels]
    before = {k: float(np.mean([v[k] for v in named_score["parts"].values()])) for k in channels}
    after = {k: float(np.mean([v[k] for v in score["parts"].values()])) for k in channels}
    found = []
    for site, terms in by_site.items():
        expression = f"extra {sites[site]['reading']} = " + " + ".join(
            f"({t['coefficient']:.4g} +- {t['sd']:.2g} {t['unit']}) {t['feature']}" for t in terms)
        found.append({"site": site, "equation": sites[site]["equation"], "terms": terms, "expression": expression,
                      "resembles": "; ".join(t["resembles"] for t in terms)})
    pos_after = score["position_rmse_m"]
    return {
        "terms": found,
        "max_terms": MAX_TERMS,
        "on_top_of": named_effects,
        "rounds": rounds,
        "params": {k: fit_["values"][k] for k in fit_["values"]},
        "heldout": {"cost_before": named_score["cost"], "cost_after": score["cost"],
                    "gain_pct": 100.0 * (1.0 - score["cost"] / named_score["cost"]),
                    "rmse_before": before, "rmse_after": after,
                    "gain_pct_by_channel": {k: 100.0 * (1.0 - after[k] / before[k]) if before[k] > 0 else 0.0 for k in channels},
                    "excess_removed": ((named_score["cost"] - score["cost"]) / (named_score["cost"] - d["noise_cost"])
                                       if named_score["cost"] > d["noise_cost"] else 0.0)},
        "best_named": {"effects": named_effects, "heldout_position_rmse_m": named_score["position_rmse_m"],
                       "heldout_cost": named_score["cost"]},
        "black_box": {"heldout_position_rmse_m": black_box["heldout_position_rmse_m"],
                      "position_vs_black_box_pct": 100.0 * (pos_after / black_box["heldout_position_rmse_m"] - 1.0)},
        "extension": {"usable": bool(kept), "parameters": {k.split(":", 1)[1]: fit_["values"][k.split(":", 1)[1]] for k in kept},
                      "note": "extension rows of the parameter table: an override on top of the calibrated model"},
        "_fit": fit_,
    }


def check_named(problem: Problem, fit_parts, held_parts, d: dict, black_box: dict, discover: bool | None = None,
                log=print) -> tuple[dict, dict | None]:
    """A named verdict checked against its rival, discovery on the baseline; returns (d, the discovery or None).

    An effect adopted by the 10 % margin may only stand in for something outside the vocabulary (a friction
    that grows along the stroke delays every start, and a transport delay takes half of its cost). Where the
    discovered terms explain the held-out data better than the named model by the adoption margin, the verdict
    is "unexplained" with those terms; otherwise the named effect stands (the issue's guard: a named effect that
    explains the data is preferred to a discovered term that explains it no better), and discovery runs on top
    of it only with ``discover`` True. ``discover`` False (--no-discover), a verdict "none" or "unexplained",
    or a setup without discovery sites: d unchanged, no discovery. ``d["named_check"]`` records the check.
    """
    setup = problem.setup
    if d["cause"] in ("none", "unexplained") or not setup.discovery_sites or discover is False:
        return d, None
    named = d["extended"]["heldout"]["cost"]
    base_cost = d["baseline"]["heldout"]["cost"]
    removed = (base_cost - named) / (base_cost - d["noise_cost"]) if base_cost > d["noise_cost"] else 1.0
    log(f"  {d['cause']} removes {100 * removed:.0f} % of the held-out cost above the noise: discovery on the baseline "
        "as its rival")
    on_baseline = {**d, "extended": {"effects": [], "values": d["baseline"]["values"], "sd": d["baseline"]["sd"],
                                     "heldout": d["baseline"]["heldout"]}}
    rival = discover_terms(problem, fit_parts, held_parts, on_baseline, black_box, log=log)
    overruled = bool(rival["terms"]) and rival["heldout"]["cost_after"] <= (1.0 - ADOPT_MARGIN) * named
    check = {"effects": list(d["extended"]["effects"]), "heldout_cost": named, "excess_removed": removed,
             "discovered_on_baseline": [t["expression"] for t in rival["terms"]],
             "discovered_on_baseline_heldout_cost": rival["heldout"]["cost_after"], "overruled": overruled}
    rival["against_named"] = {"effects": list(d["extended"]["effects"]), "heldout_cost": named,
                              "gain_pct": 100.0 * (1.0 - rival["heldout"]["cost_after"] / named)}
    if overruled:
        return {**on_baseline, "cause": "unexplained", "gain_pct": 0.0, "position_gain_pct": 0.0, "named_check": check}, rival
    d = {**d, "named_check": check}
    return d, (discover_terms(problem, fit_parts, held_parts, d, black_box, log=log) if discover else None)


def run(spec, setup, runs: list, fit_parts: list[Part], held_parts: list[Part], mode: str, dt_s: float | None = None,
        keep_traces: bool = True, log=None, max_effects: int = 3, discover: bool | None = None,
        starts: int | None = None) -> dict:
    """The whole strategy on measured runs (read and split by the pipeline); returns a JSON-able dict (plus
    ``_traces`` for the plots). ``dt_s``: a fixed step instead of error control (``Problem``); the traces are
    always kept (the figure needs them). ``starts``: the fit's starts (``select``'s baseline_starts; default the
    setup's ``fit_starts``)."""
    starts = setup.fit_starts if starts is None else starts
    if not (isinstance(starts, int) and 1 <= starts <= 64):
        raise InputError(f"--starts: must be an integer in 1 ... 64, got {starts!r}")
    if discover and not setup.discovery_sites:
        raise InputError(f"--discover: the {spec.name} diagnosis declares no discovery sites")
    t_start = time.perf_counter()
    log = log or (lambda *_a, **_k: None)
    by_name = {r.key: r for r in runs}
    # a run that is both fitted and held out (split in time) estimates its conditions on its fitted part only
    held_keys = {p.key for p in held_parts}
    windows = {p.key: (0.0, p.t1_s) for p in fit_parts if p.key in held_keys}
    fit_windows = [p.mask(by_name[p.key].time_s) for p in fit_parts]
    controller = setup.estimate([by_name[p.key] for p in fit_parts], fit_windows) if setup.estimate else {}
    problem = Problem(spec, runs, controller, windows, dt_s)
    log(f"sims diagnose --model {spec.name}: {mode}; every fit from {starts} start{'s' if starts > 1 else ''}")

    bb = fit_black_box_parts(by_name, fit_parts)
    bb_held = {p.label(): black_box_rmse(by_name, p, bb) for p in held_parts}
    bb["heldout_position_rmse_m"] = float(np.mean(list(bb_held.values())))
    bb["heldout_parts"] = bb_held
    log(f"  black box: T = {bb['time_constant_s'] * 1e3:.1f} ms, dead time {bb['delay_s'] * 1e3:.1f} ms; held-out position RMSE "
        f"{bb['heldout_position_rmse_m'] * 1e3:.3f} mm")

    d = select(problem, fit_parts, held_parts, max_effects, log=log, baseline_starts=starts)
    d, found = check_named(problem, fit_parts, held_parts, d, bb, discover, log)
    if found is None and (discover or (discover is None and d["cause"] in setup.discover_after)) and setup.discovery_sites:
        found = discover_terms(problem, fit_parts, held_parts, d, bb, log=log)
    base_v, ext_v = d["baseline"]["values"], d["extended"]["values"]
    # The override a campaign can include (``include: override.yaml``): the final model (the extended one, with the
    # discovered terms the parameter table carries where any were kept) at the conditions of the first fitted run
    # (its controller gains, accumulator pressure and load levels; not the pressure sensors' zeros, which are that
    # run's recording and do not act on the rod)
    final_v = found["_fit"]["values"] if found and found["extension"]["usable"] else ext_v
    first_fit = by_name[fit_parts[0].key]
    override = {**{k: float(v) for k, v in (controller or {}).items()},
                **{k: float(v) for k, v in problem.conditions(first_fit, final_v).items() if not k.startswith("sensor_")},
                **{k: float(v) for k, v in final_v.items()}}

    # 3. residuals per segment of the held-out part, before and after
    position = setup.channels["position_m"]
    traces, seg_table = [], {}
    sets = [base_v, ext_v] + ([found["_fit"]["values"]] if found else [])
    for run in runs:
        sim = problem.simulate(run.key, sets, SCORE_SAMPLE_S)
        t = sim["time_s"]
        meas = problem.measured(run.key, t)
        ybb = np.interp(t, run.time_s, black_box_response(run, bb["time_constant_s"], bb["delay_s"]))
        held = np.zeros(t.size, bool)
        fitm = np.zeros(t.size, bool)
        for p in held_parts:
            if p.key == run.key:
                held |= (t >= p.t0_s) & (t < p.t1_s)
        for p in fit_parts:
            if p.key == run.key:
                fitm |= (t >= p.t0_s) & (t < p.t1_s)
        segs = {k: np.interp(t, run.time_s, v.astype(float)) > 0.5 for k, v in setup.segments(run).items()}
        if held.any():
            for which, j in (("baseline", 0), ("extended", 1)):
                tab = seg_table.setdefault(which, {})
                for name, m in segs.items():
                    mm = m & held
                    if mm.sum() < 50:
                        continue
                    row = tab.setdefault(name, {"n": 0, "position_sq": 0.0, "p1_sq": 0.0, "p2_sq": 0.0, "position_mean": 0.0})
                    e = sim[position][j, mm] - meas["position_m"][mm]
                    row["n"] += int(mm.sum())
                    row["position_sq"] += float(np.sum(e ** 2))
                    row["position_mean"] += float(np.sum(e))
                    row["p1_sq"] += float(np.sum((sim["p1_pa"][j, mm] - meas["p1_pa"][mm]) ** 2))
                    row["p2_sq"] += float(np.sum((sim["p2_pa"][j, mm] - meas["p2_pa"][mm]) ** 2))
        traces.append({"run": run.key, "time_s": t, "reference_m": np.interp(t, run.time_s, run.reference_m),
                       "measured": meas, "black_box": ybb, "held": held, "fit": fitm, "position_output": position,
                       "baseline": {k: sim[k][0] for k in setup.channels.values()},
                       "extended": {k: sim[k][1] for k in setup.channels.values()},
                       **({"discovered": {k: sim[k][2] for k in setup.channels.values()}} if found else {})})
    by_segment = {which: {name: {"position_rmse_m": float(np.sqrt(r["position_sq"] / r["n"])),
                                 "position_mean_m": r["position_mean"] / r["n"],
                                 "p1_rmse_pa": float(np.sqrt(r["p1_sq"] / r["n"])), "p2_rmse_pa": float(np.sqrt(r["p2_sq"] / r["n"])),
                                 "seconds": r["n"] * SCORE_SAMPLE_S}
                          for name, r in tab.items()} for which, tab in seg_table.items()}

    pos_b = d["baseline"]["heldout"]["position_rmse_m"]
    pos_e = d["extended"]["heldout"]["position_rmse_m"]
    return {
        "model": spec.name,
        "data": [r.path for r in runs],
        "split": mode,
        "fit_parts": d["fit_parts"],
        "heldout_parts": d["heldout_parts"],
        "controller": controller or "parameter table defaults (no motor_cmd in the fitted part)",
        "black_box": bb,
        # the common schema of every model (sims.diagnose.report.SCHEMA): cause is the vocabulary word, candidate
        # the setup's candidate (effect@site) and site where it acts, in words; the first round's candidates
        # on top of the baseline, and the baseline and extended model with heldout_rmse and params
        "cause": vocabulary_effect(d["cause"]),
        "candidate": d["cause"],
        "site": setup.sites.get(d["cause"]),
        "ranking": [_schema_entry(r, setup.sites) for r in (d["rounds"][0]["ranking"] if d["rounds"] else [])],
        "baseline": _schema_model(d["baseline"], None, by_segment.get("baseline", {})),
        "extended": _schema_model(d["extended"], " + ".join(d["extended"]["effects"]) or None,
                                  by_segment.get("extended", {})),
        "cause_meaning": setup.effect_meanings.get(d["cause"], {"none": "the baseline explains the held-out data within its noise"}.get(
            d["cause"], (f"a discovered term explains the held-out data better than the best named effect "
                         f"({' + '.join(d['named_check']['effects'])}, {100 * d['named_check']['excess_removed']:.0f} % of the "
                         "cost above the noise removed) by the adoption margin")
            if d.get("named_check", {}).get("overruled") else "structure left that no candidate removes by the margin")),
        **({"named_check": d["named_check"]} if "named_check" in d else {}),
        "noise_cost": d["noise_cost"],
        "adopt_margin_pct": 100.0 * ADOPT_MARGIN,
        "rounds": d["rounds"],
        "gain_pct": d["gain_pct"],
        "position_gain_pct": d["position_gain_pct"],
        "beats_black_box": bool(pos_e < bb["heldout_position_rmse_m"]),
        "position_vs_black_box_pct": 100.0 * (pos_e / bb["heldout_position_rmse_m"] - 1.0),
        "baseline_position_vs_black_box_pct": 100.0 * (pos_b / bb["heldout_position_rmse_m"] - 1.0),
        **({"discovery": {k: v for k, v in found.items() if not k.startswith("_")}} if found else {}),
        "override": override,
        "override_note": (f"the {'extended model with its discovered terms' if final_v is not ext_v else 'extended model'} "
                          f"({' + '.join(d['extended']['effects']) or 'baseline'}) at the conditions of {first_fit.key} "
                          "(controller, accumulator pressure, load levels)"),
        "starts": starts,
        "timing": {"seconds": time.perf_counter() - t_start, "variant_simulations": problem.n_sim, "dt_s": dt_s,
                   "solver": (f"fixed step {dt_s * 1e3:g} ms" if dt_s is not None else
                              f"error control rtol {problem.solver.rtol:g}, atol {problem.solver.atol:g}")},
        "_traces": traces,
    }


def _schema_entry(candidate: dict, sites: dict) -> dict:
    """A ranking entry in the common schema: effect the vocabulary word, candidate the setup's name (effect@site),
    site where it acts; heldout_rmse is the held-out position RMSE [m], params_sd the sds."""
    out = {k: v for k, v in candidate.items() if k != "sd"}
    name = out.pop("effect")
    return {"effect": vocabulary_effect(name), "candidate": name, "site": sites.get(name),
            "heldout_rmse": candidate["heldout_position_rmse_m"], "params": out.pop("params"), "params_sd": candidate["sd"], **out}


def _schema_model(model: dict, effect: str | None, by_segment: dict) -> dict:
    """The baseline or extended model in the common schema (params, params_sd, heldout_rmse [m]; the
    held-out figures of this strategy under heldout)."""
    rest = {k: v for k, v in model.items() if k not in ("values", "sd", "heldout")}
    return {"effect": effect, "heldout_rmse": model["heldout"]["position_rmse_m"], "params": model["values"],
            "params_sd": model["sd"], "heldout": model["heldout"], **rest, "heldout_by_segment": by_segment}


# --- report: the text and the figure of this strategy (sims.diagnose.report writes the files) -------------
def text(result: dict) -> str:
    b, e, bb = result["baseline"], result["extended"], result["black_box"]
    mm = 1e3
    windows = [p for p in result["fit_parts"] + result["heldout_parts"] if p.endswith((") s", " s to the end"))]
    L = [f"sims diagnose: model {result['model']}, data {', '.join(result['data'])}", f"  {result['split']}"]
    if windows:  # the time windows of a split file (whole files are named by the split line already)
        L.append(f"  fitted: {', '.join(result['fit_parts'])}; held out: {', '.join(result['heldout_parts'])}")
    L += [f"  every fit from {result['starts']} start{'s' if result['starts'] > 1 else ''}"
         + (" (the baseline's defaults and a Halton design; each effect from every scan value)" if result["starts"] > 1 else "")]
    L.append(f"0. the bar: black box (lag {bb['time_constant_s'] * 1e3:.1f} ms + dead time {bb['delay_s'] * 1e3:.1f} ms), "
             f"held-out position RMSE {bb['heldout_position_rmse_m'] * mm:.3f} mm (no pressures)")
    ctl = result["controller"]
    L.append("   controller: " + (ctl if isinstance(ctl, str) else
             f"{ctl['controller_gain_cmd_m'] / 1e3:.0f} counts/mm, retraction x {ctl['controller_retract_gain_ratio']:.2f}, "
             f"saturation {ctl['controller_saturation_cmd']:.0f} counts (from motor_cmd on the fitted part)"))
    L.append("1. calibrated baseline: " + ", ".join(f"{n} = {v:.3g} +- {b['params_sd'][n]:.2g}" for n, v in b["params"].items()))
    if b["at_bound"]:
        L.append(f"   at the bound of its fitted range: {', '.join(b['at_bound'])}")
    h = b["heldout"]
    for which, sc in (("baseline", h), ("extended model", e["heldout"])):
        if sc["failed"]:
            L.append(f"   WARNING: the {which} failed numerically on a held-out part: its RMSE there is not a result")
    L.append(f"2. baseline on the held-out part: position RMSE {h['position_rmse_m'] * mm:.3f} mm, pressures "
             f"{h['pressure_rmse_pa'] / 1e5:.2f} bar (mean of p1, p2); cost J {h['cost']:.2f} against {result['noise_cost']:.2f} "
             "from the sensors' noise alone (0.05 mm = 1 bar = 1 unit); by segment:")
    for name, s in b["heldout_by_segment"].items():
        L.append(f"   {name:18s} {s['seconds']:5.1f} s  position RMSE {s['position_rmse_m'] * mm:6.3f} mm (mean {s['position_mean_m'] * mm:+.3f})"
                 f"  p1 {s['p1_rmse_pa'] / 1e5:5.2f} bar  p2 {s['p2_rmse_pa'] / 1e5:5.2f} bar")
    L.append(f"3. candidates, greedy forward selection (adopted when the held-out cost J falls by >= {result['adopt_margin_pct']:.0f} %):")
    for rnd in result["rounds"]:
        L.append(f"   on top of [{', '.join(rnd['on_top_of']) or 'baseline'}]:")
        for r in rnd["ranking"]:
            ps = ", ".join(f"{k} = {v:.3g}" for k, v in r["params"].items())
            L.append(f"     {r['effect']:27s} J {r['heldout_cost']:8.2f} ({r['gain_pct']:+6.1f} %)  position "
                     f"{r['heldout_position_rmse_m'] * mm:.3f} mm ({r['position_gain_pct']:+5.1f} %)  pressures "
                     f"{r['heldout_pressure_rmse_pa'] / 1e5:5.2f} bar  {ps}{'' if r['fitted'] else '  [scan only]'}"
                     + (f"  [at the bound of its range: {', '.join(r['at_bound'])}]" if r.get("at_bound") else ""))
    check = result.get("named_check")
    if check:
        L.append(f"   checked against discovery on the baseline: {' + '.join(check['effects'])} J {check['heldout_cost']:.2f} "
                 f"({100 * check['excess_removed']:.0f} % of the cost above the noise removed), discovered "
                 f"[{'; '.join(check['discovered_on_baseline']) or 'no term'}] J {check['discovered_on_baseline_heldout_cost']:.2f}: "
                 + ("the named effect is overruled" if check["overruled"] else "the named effect stands"))
    L.append(f"   verdict: {result['cause']}" + (f" at the {result['site']}" if result.get("site") else "")
             + f" - {result['cause_meaning']}")
    if len(e["effects"]) > 1:
        L.append(f"   further adopted: {', '.join(e['effects'][1:])}")
    he = e["heldout"]
    L.append(f"4. extended model ({' + '.join(e['effects']) or 'none adopted'}): held-out position RMSE {he['position_rmse_m'] * mm:.3f} mm "
             f"(baseline {h['position_rmse_m'] * mm:.3f}, gain {result['position_gain_pct']:.1f} %), pressures {he['pressure_rmse_pa'] / 1e5:.2f} bar "
             f"(baseline {h['pressure_rmse_pa'] / 1e5:.2f}); held-out cost J gain {result['gain_pct']:.1f} %")
    for part, s in he["parts"].items():
        L.append(f"   {part}: position {s['position_rmse_m'] * mm:.3f} mm, p1 {s['p1_rmse_pa'] / 1e5:.2f} bar, p2 {s['p2_rmse_pa'] / 1e5:.2f} bar")
    verdict = "beats" if result["beats_black_box"] else "does NOT beat"
    L.append(f"5. against the bar: the extended model {verdict} the black box on held-out position "
             f"({he['position_rmse_m'] * mm:.3f} vs {bb['heldout_position_rmse_m'] * mm:.3f} mm, {result['position_vs_black_box_pct']:+.1f} %) "
             "and predicts both chamber pressures")
    disc = result.get("discovery")
    if disc is not None:
        hd = disc["heldout"]
        if not disc["terms"]:
            L.append(f"6. discovery: no correction term at the declared sites cuts the held-out cost J by >= "
                     f"{result['adopt_margin_pct']:.0f} % (on top of [{', '.join(disc['on_top_of']) or 'baseline'}])")
        for site in disc["terms"]:
            L.append(f"6. discovered in the {site['site']} ({site['equation']}):")
            L.append(f"   {site['expression']}")
            L.append(f"   resembles: {site['resembles']}")
        if disc["terms"]:
            ch = ", ".join(f"{k} {hd['rmse_before'][k] * (1e3 if k.endswith('_m') else 1e-5):.3f} -> "
                           f"{hd['rmse_after'][k] * (1e3 if k.endswith('_m') else 1e-5):.3f} {'mm' if k.endswith('_m') else 'bar'} "
                           f"({hd['gain_pct_by_channel'][k]:+.1f} %)" for k in hd["rmse_before"])
            L.append(f"   held out, against the best named model [{', '.join(disc['on_top_of']) or 'baseline'}]: J "
                     f"{hd['cost_before']:.2f} -> {hd['cost_after']:.2f} ({hd['gain_pct']:.1f} %, "
                     f"{100 * hd['excess_removed']:.0f} % of the cost above the noise); {ch}")
            if "against_named" in disc:
                an = disc["against_named"]
                L.append(f"   against the best named effect [{' + '.join(an['effects'])}]: J {an['heldout_cost']:.2f} -> "
                         f"{hd['cost_after']:.2f} ({an['gain_pct']:.1f} %)")
            L.append(f"   against the black box: position {disc['black_box']['position_vs_black_box_pct']:+.1f} %")
            L.append("   as a campaign extension: " + ", ".join(f"{k}: {v:.4g}" for k, v in disc["extension"]["parameters"].items()))
    tm = result["timing"]
    L.append(f"   ({tm['seconds']:.0f} s, {tm['variant_simulations']} variant simulations, {tm['solver']})")
    return "\n".join(L)


def plot(result: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    trs = result["_traces"]
    fig, axes = plt.subplots(5, len(trs), figsize=(7 * len(trs) + 4, 13), sharex="col", squeeze=False)
    ext = " + ".join(result["extended"]["effects"]) or "none"
    for c, tr in enumerate(trs):
        ax = axes[:, c]
        t = tr["time_s"]
        for a in ax:
            if tr["held"].any():
                a.axvspan(t[tr["held"]][0], t[tr["held"]][-1], color="0.93", lw=0)
        ax[0].plot(t, tr["reference_m"] * 1e3, "k:", lw=0.8, label="reference")
        ax[0].plot(t, tr["measured"]["position_m"] * 1e3, "k", lw=1.2, label="measured")
        ax[0].plot(t, tr["black_box"] * 1e3, color="tab:gray", lw=0.8, label="black box")
        ax[0].plot(t, tr["baseline"][tr["position_output"]] * 1e3, color="tab:blue", lw=0.8, label="baseline")
        ax[0].plot(t, tr["extended"][tr["position_output"]] * 1e3, color="tab:red", lw=0.8, label=f"extended ({ext})")
        ax[0].set_ylabel("position [mm]")
        for k, ch in enumerate(("p1_pa", "p2_pa")):
            a = ax[1 + k]
            a.plot(t, tr["measured"][ch] / 1e5, "k", lw=0.4, alpha=0.5, label="measured")
            a.plot(t, tr["baseline"][ch] / 1e5, color="tab:blue", lw=0.8, label="baseline")
            a.plot(t, tr["extended"][ch] / 1e5, color="tab:red", lw=0.8, label="extended")
            a.set_ylabel(f"{ch[:2]} [bar]")
        r_bb = (tr["black_box"] - tr["measured"]["position_m"]) * 1e3
        ax[3].plot(t, r_bb, color="tab:gray", lw=0.6, label="black box")
        ax[3].plot(t, (tr["baseline"][tr["position_output"]] - tr["measured"]["position_m"]) * 1e3, color="tab:blue", lw=0.6, label="baseline")
        ax[3].plot(t, (tr["extended"][tr["position_output"]] - tr["measured"]["position_m"]) * 1e3, color="tab:red", lw=0.6, label="extended")
        ax[3].set_ylabel("position residual\n(model - measured) [mm]")
        for ch, style in (("p1_pa", "-"), ("p2_pa", "--")):
            ax[4].plot(t, (tr["baseline"][ch] - tr["measured"][ch]) / 1e5, color="tab:blue", lw=0.5, ls=style, label=f"baseline {ch[:2]}")
            ax[4].plot(t, (tr["extended"][ch] - tr["measured"][ch]) / 1e5, color="tab:red", lw=0.5, ls=style, label=f"extended {ch[:2]}")
        ax[4].set_ylabel("pressure residual [bar]")
        ax[4].set_xlabel("time [s] (grey band: held out)")
        ax[0].set_title(tr["run"], fontsize=10)
        for a in ax:
            a.grid(alpha=0.3)
            a.legend(fontsize=7, loc="upper right")
    fig.suptitle(f"sims diagnose --model {result['model']}: verdict {result['cause']}; {result['split']}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, format="png", dpi=75)
    plt.close(fig)


def headline(result: dict) -> str:
    """The line under the report page's title."""
    return html.escape(result["cause_meaning"])
