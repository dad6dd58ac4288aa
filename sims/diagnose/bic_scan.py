"""The ``bic_scan`` strategy of ``sims diagnose``: screen every candidate at once, fit the best, verdict by a held-out BIC.

The verdict rule (all on the held-out part, residuals in noise sds):
* ``none`` when the calibrated baseline's residuals are white at the noise
  level on every channel (``stats.whiteness``: Ljung-Box p >= 0.01 on 10 ms
  block means, or a model-error rms below 0.5 noise sd);
* else the candidate with the lowest score ``N ln(J) + k ln(N)`` (J the mean
  squared normalised held-out residual over N rows, k fitted parameters:
  a BIC charging each extra parameter ln N) if it beats the baseline by at
  least ``SCORE_MARGIN``, removes at least ``EXCESS_REMOVED`` of the
  baseline's error power above the noise (J - 1), and leaves the slow model
  error on every channel below ``CLOSE_TO_WHITE`` noise sd;
* else, for the candidates the setup declares ``stick_slip`` (a break-away above
  the sliding friction), the same rules on the slow cost (``stick_slip_pass``:
  block means over SLOW_WINDOW_S, where the instant of each slip, a needle in
  the trajectory cost, no longer counts);
* else ``unexplained``.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..parameters import InputError
from .fit import FD_STEP, Evaluator, Knob, fit
from .setup import vocabulary_effect
from .stats import channel_stats

SCORE_MARGIN = 50.0      # BIC units (ln-likelihood x 2): "very strong" evidence is > 10
EXCESS_REMOVED = 0.5
CLOSE_TO_WHITE = 1.0
SCREEN_POINTS_PER_DECADE = 3  # magnitude grid of the screen: about x2.2 between points where a range spans decades
SCREEN_LINEAR_POINTS = 4      # a range within 10 scale steps of the start: this many evenly spaced points a side
GN_STEP_LENGTHS = (1.0, 0.3, 0.1)  # fractions of each Gauss-Newton step that are simulated (a line search)
FULL_FITS = 5            # candidates fully fitted after the screen (the rest keep their screen score): 4 left
                         # air_entrainment out once the I/H lag joined the candidates (its screen point is coarse)
REFIT_ABOVE_J = 2.0     # the best full fit, if it ends above twice the noise level, is tried again (below)
MAX_RETRIES = 3         # at most this many fits again


def _known_parameters(spec, tests) -> dict:
    known = {}
    for test in tests:
        for name, value in (test.meta.get("known") or {}).items():
            known[name] = spec.table.check_value(name, value, f"{test.path}.meta.yaml known")
    return known


def _baseline_knobs(setup, base, names) -> list[Knob]:
    out = []
    for name, spec in setup.baseline.items():
        v = base[names.index(name)]
        out.append(Knob(name, v, v * spec["prior_rel"], -3.0, 3.0, True))
    return out


def _effect_knobs(setup, effect, baseline_knobs) -> list[Knob]:
    spec = setup.candidates[effect]
    keep = [k for k in baseline_knobs if k.name not in spec]
    extra = [Knob(n, s["start"], s["scale"], (s["lo"] - s["start"]) / s["scale"], (s["hi"] - s["start"]) / s["scale"], False)
             for n, s in spec.items()]
    return keep + extra


def magnitude_grid(knob: Knob) -> np.ndarray:
    """Screen points of one effect knob (x, scale units from its "off" start) over its whole range [lo, hi].

    Each side of the start that the range allows gets points from 1 scale step to the bound: log-spaced
    (``SCREEN_POINTS_PER_DECADE``) where that side spans decades, else ``SCREEN_LINEAR_POINTS`` evenly
    spaced. Before issue 20 the screen looked 1-30 scale steps from "off", and a leakage a few times the
    top of the generator's range went unexplained.
    """
    points = []
    for side in (knob.hi, knob.lo):
        span = abs(side)
        if span < 1.0:
            if span > 0.0:
                points += [side / 2, side]
            continue
        if span <= 10.0:
            steps = np.linspace(span / SCREEN_LINEAR_POINTS, span, SCREEN_LINEAR_POINTS)
        else:
            steps = np.geomspace(1.0, span, int(np.ceil(SCREEN_POINTS_PER_DECADE * np.log10(span))) + 1)
        points += list(np.sign(side) * steps)
    return np.array(points)


def magnitude_rows(knobs, x_base: np.ndarray) -> list:
    """Screen rows of a candidate: x_base with one effect knob at a time on its ``magnitude_grid``."""
    rows = []
    for j, k in enumerate(knobs):
        if k.prior:
            continue
        for xj in magnitude_grid(k):
            x = x_base.copy()
            x[j] = xj
            rows.append(x)
    return rows


def _x_for(knobs, values: dict) -> np.ndarray:
    """x of a knob list reproducing parameter values (where known), else 0."""
    return np.array([(values[k.name] - k.start) / k.unit if k.name in values else 0.0 for k in knobs])


def _heldout_summary(ev, tests, P, stroke, n_params, segments) -> list[dict]:
    """Held-out statistics of each parameter set (columns of P)."""
    sims = ev.simulate(P, "heldout")
    out = []
    for j in range(P.shape[1]):
        chans, zs = {}, []
        for test, (y, failed) in zip(tests, sims):
            if y is None:
                continue
            m = test.heldout_mask
            labels = {k: v[m] for k, v in segments(test, stroke).items()}
            for col, meas in test.channels.items():
                r = y[j, ev.out_index[ev.channels[col]]][m] - meas[m]
                if failed[j] or not np.all(np.isfinite(r)):
                    r = np.full(m.sum(), 1e3 * test.sigma[col])
                zs.append(r / test.sigma[col])
                chans.setdefault(col, []).append((r, test.sigma[col], labels))
        stats = {}
        for col, parts in chans.items():
            r = np.concatenate([p[0] for p in parts])
            labels = {k: np.concatenate([p[2][k] for p in parts]) for k in parts[0][2]}
            stats[col] = channel_stats(r, parts[0][1], labels)
        z = np.concatenate(zs)
        n = z.size
        j_mean = float(np.mean(z ** 2))
        out.append({"J": j_mean, "n_rows": n, "score": float(n * np.log(j_mean) + n_params[j] * np.log(n)),
                    "rmse": stats["position_m"]["rmse"], "structure": max(s["structure_ratio"] for s in stats.values()),
                    "white": all(s["white"] for s in stats.values()), "channels": stats})
    return out


SLOW_WINDOW_S = 0.2  # s: the stick-slip pass compares block means over this window (longer than a slip cycle)
SLOW_REFINE_ROUNDS = 2    # the stick-slip screen: refinements of the best magnitude between its neighbours
SLOW_REFINE_POINTS = 9
SLOW_FD_STEP = 0.5        # x units (effect scales, prior sds) of the slow fit's finite differences


class SlowEvaluator:
    """An Evaluator's residuals as means over blocks of SLOW_WINDOW_S, times sqrt(samples per block).

    Where a part stick-slips, the instant of each slip moves by milliseconds with the break-away (and with
    the local error of any integrator: docs/core.md#accuracy), so the trajectory cost is a needle around the
    truth (docs/diagnosis.md). A block mean over a window longer than the slip cycle keeps where the part
    is on average (how far it lags, how much it overshoots) and averages the phase out, so the cost is a
    smooth bowl (measured on a rod stiction case, below). White noise of sd 1 stays sd 1 (the sqrt scaling),
    so the same rules read its rows, with one row per block instead of per sample.
    """

    def __init__(self, ev: Evaluator, window_s: float | None = None):
        self.ev = ev
        self.window_s = SLOW_WINDOW_S if window_s is None else window_s
        self.row_channels: list = []  # the channel of each row of the last residuals() call

    def params(self, knobs, X, ties):
        return self.ev.params(knobs, X, ties)

    def residuals(self, P: np.ndarray, part: str) -> np.ndarray:
        from .fit import FAILED_RESIDUAL
        ev = self.ev
        rows, labels = [], []
        for test, (y, failed) in zip(ev.tests, ev.simulate(P, part)):
            if y is None:
                continue
            mask = (test.fit_mask if part == "fit" else test.heldout_mask)[: y.shape[2]]
            dt = float(np.median(np.diff(test.time_s)))
            m = max(1, int(round(self.window_s / dt)))
            for col, meas in test.channels.items():
                r = (y[:, ev.out_index[ev.channels[col]], :][:, mask] - meas[: y.shape[2]][mask]) / test.sigma[col]
                r[failed] = FAILED_RESIDUAL
                r[~np.isfinite(r)] = FAILED_RESIDUAL
                k = (r.shape[1] // m) * m
                rows.append(r[:, :k].reshape(r.shape[0], -1, m).mean(axis=2) * np.sqrt(m))
                labels += [col] * (k // m)
        self.row_channels = labels
        return np.concatenate(rows, axis=1)

    def slow_error(self, R: np.ndarray) -> dict:
        """Per channel, the slow model error's rms in noise sds (0 for a perfect model: E[row^2] = 1 + m e^2)."""
        labels = np.array(self.row_channels)
        m = max(1, int(round(self.window_s / float(np.median(np.diff(self.ev.tests[0].time_s))))))
        return {col: np.sqrt(np.maximum(np.mean(R[:, labels == col] ** 2, axis=1) - 1.0, 0.0) / m)
                for col in dict.fromkeys(self.row_channels)}


def stick_slip_pass(ev, setup, cand_knobs: dict, bknobs: list, bfit, ties_all: dict) -> dict:
    """After ``unexplained``: the stick-slip candidates (``setup.stick_slip``) judged on the slow cost.

    The baseline is calibrated again on the slow cost (so it is not charged for the phase either), each
    candidate's effect parameter is screened over its whole range (``magnitude_grid``) from there in one
    batched call and the best point fitted (all the candidate's knobs). The verdict rules are the trajectory
    verdict's on the held-out slow rows: BIC gain >= SCORE_MARGIN (N = blocks), at least EXCESS_REMOVED of the
    baseline's slow excess removed, and the slow error below CLOSE_TO_WHITE noise sd on every channel.
    Returns {"candidate": name or None, "fit": FitResult or None, "slow": the figures for the report}.
    """
    slow = SlowEvaluator(ev)
    b_slow = fit(slow, bknobs, {}, bfit.x)
    fits, rows = {}, {}
    for effect in setup.stick_slip:
        knobs = cand_knobs[effect]
        grid = magnitude_rows(knobs, _x_for(knobs, b_slow.values))
        ties = ties_all.get(effect, {})
        j = next(i for i, k in enumerate(knobs) if not k.prior)
        for _round in range(SLOW_REFINE_ROUNDS + 1):
            P = np.column_stack([slow.params(knobs, x[None, :], ties)[:, 0] for x in grid])
            costs = np.mean(slow.residuals(P, "fit") ** 2, axis=1)
            at = sorted(x[j] for x in grid)
            x_best = grid[int(np.argmin(costs))]
            i = at.index(x_best[j])
            # between the best point's neighbours, SLOW_REFINE_POINTS more (the magnitude grid is x2.2 apart)
            lo_j, hi_j = at[max(i - 1, 0)], at[min(i + 1, len(at) - 1)]
            grid = [x_best]
            for xj in np.linspace(lo_j, hi_j, SLOW_REFINE_POINTS):
                x = x_best.copy()
                x[j] = xj
                grid.append(x)
        # a secant over a whole scale unit: at the scale of a few newtons the slow cost still carries the
        # slips' residual phase (a ripple of a few % of its value), which a 2 % finite difference would read as the slope
        fits[effect] = fit(slow, knobs, ties, x_best, fd_step=SLOW_FD_STEP)
    sets = [("baseline", bknobs, b_slow.x, {})] + [(e, cand_knobs[e], f.x, ties_all.get(e, {})) for e, f in fits.items()]
    P = np.column_stack([slow.params(k, x[None, :], ti)[:, 0] for _e, k, x, ti in sets])
    R = slow.residuals(P, "heldout")
    n = R.shape[1]
    J = np.mean(R ** 2, axis=1)
    errors = slow.slow_error(R)
    score = n * np.log(J) + np.array([len(k) for _e, k, _x, _ti in sets]) * np.log(n)
    for i, (effect, _k, _x, _ti) in enumerate(sets):
        rows[effect] = {"heldout_J": float(J[i]), "score": float(score[i]),
                        "slow_error_sd": {c: float(v[i]) for c, v in errors.items()}}
    best = min(fits, key=lambda e: rows[e]["score"]) if fits else None
    excess = rows["baseline"]["heldout_J"] - 1.0
    checks = {}
    named = None
    if best is not None:
        checks = {"score_gain": rows["baseline"]["score"] - rows[best]["score"],
                  "excess_removed": (rows["baseline"]["heldout_J"] - rows[best]["heldout_J"]) / excess if excess > 0 else 0.0,
                  "best_slow_error_sd": max(rows[best]["slow_error_sd"].values())}
        if (checks["score_gain"] >= SCORE_MARGIN and checks["excess_removed"] >= EXCESS_REMOVED
                and checks["best_slow_error_sd"] <= CLOSE_TO_WHITE):
            named = best
    return {"candidate": named, "fit": fits.get(named), "baseline_fit": b_slow,
            "slow": {"window_s": slow.window_s, "heldout_rows": int(n), "best": best, "checks": checks,
                     "sets": rows, "params": {e: {n_: f.values[n_] for n_ in setup.candidates[e]} for e, f in fits.items()},
                     "params_sd": {e: {n_: f.sd[n_] for n_ in setup.candidates[e]} for e, f in fits.items()}}}


def run(spec, setup, tests: list, fit_parts: list, held_parts: list, mode: str, dt_s: float | None = None,
        keep_traces: bool = True, log=None, full_fits: int = FULL_FITS, discover: bool | None = None) -> dict:
    """Diagnose measured tests (read and split by the pipeline); returns the report as a plain dict
    (JSON-able apart from ``_traces``). ``mode`` and ``log`` are not used: the split is reported per file.
    ``discover``: True runs ``sims.diagnose.discover`` after the verdict, False never, None (the default) when
    the verdict is one of the setup's ``discover_after`` (st_lp: ``none`` or ``unexplained``). After ``none`` a kept
    term makes the verdict ``unexplained``: the calibration absorbed an effect whose footprint a correction term
    still fits better on the held-out data (backlash in the lever linkage, docs/diagnosis.md)."""
    t_start = time.perf_counter()
    for test in tests:
        test.set_parts(fit_parts, held_parts)
    model = spec.name
    names = spec.table.names
    known = _known_parameters(spec, tests)
    base = spec.table.build(1, known)[:, 0]
    stroke = base[names.index(spec.stroke_parameter)]
    if not any(t.fit_mask.any() for t in tests) or not any(t.heldout_mask.any() for t in tests):
        raise InputError("--data: need samples both to fit and to hold out")
    ev = Evaluator(spec, tests, base, dt_s)  # dt_s None: the kernel's error control
    ties_all = setup.ties

    # 1. baseline calibration
    bknobs = _baseline_knobs(setup, base, names)
    bfit = fit(ev, bknobs, {}, np.zeros(len(bknobs)))
    bvalues = bfit.values

    # 3a. screen of every candidate (one batched call), baseline at its optimum: each effect parameter on a
    # grid over its whole physical range (``magnitude_grid``), around the calibrated baseline and around the
    # design values (a large effect pulls the calibration to its bounds, and a screen around that point alone
    # missed coulomb_friction; one around the design values alone missed a large decalibration)
    cand_knobs, rows, owners = {}, [], []
    for effect in setup.candidates:
        knobs = _effect_knobs(setup, effect, bknobs)
        cand_knobs[effect] = knobs
        for x_base in (_x_for(knobs, bvalues), np.zeros(len(knobs))):
            grid = magnitude_rows(knobs, x_base)
            rows += grid
            owners += [effect] * len(grid)
    # a Gauss-Newton step from the calibrated baseline per candidate (a score test): all the finite differences
    # of all candidates' parameters in the same call; it sees effects whose parameters only act jointly
    # (a decalibration: zero, span and LVDT offset together), which one-at-a-time screen points miss
    x_b = bfit.x
    fd_cols = []
    seen = {}
    for effect, knobs in cand_knobs.items():
        xb = _x_for(knobs, bvalues)
        for j, k in enumerate(knobs):
            key = k.name
            if key in seen:
                continue
            x = xb.copy()
            x[j] += FD_STEP if x[j] + FD_STEP <= k.hi else -FD_STEP
            seen[key] = (effect, j, x[j] - xb[j])
            fd_cols.append(ev.params(knobs, x[None, :], ties_all.get(effect, {}))[:, 0])
    P0 = ev.params(bknobs, x_b[None, :], {})[:, 0]
    R_fd = ev.residuals(np.column_stack([P0] + fd_cols), "fit")
    r0 = R_fd[0]
    cols = {name: (R_fd[1 + i] - r0) / seen[name][2] for i, name in enumerate(seen)}
    # Since the stick state (issue 16) the model is far from linear in these parameters: the linear
    # prediction of the step's cost was a promise the trajectory did not keep (a decalibration step
    # predicted J ~ 1 and landed at 10^5, then its full fit started there). So each step is simulated,
    # at GN_STEP_LENGTHS of its length (a line search in the same batched call), and ranked by its real cost.
    # Also a step fitted to each measured channel alone (the full step at 1 only): the pilot pressure alone
    # puts a decalibration's I/H zero where it is, where the whole residual, dominated by the LVDT, can put
    # it on the wrong side of a ridge (the zero's sign wrong, the LVDT offset making up the position).
    channel_rows = {col: np.concatenate([np.full(int(t.fit_mask.sum()), c == col) for t in tests if t.fit_mask.any()
                                         for c in t.channels]) for col in {c for t in tests for c in t.channels}}
    kinds = []
    for effect, knobs in cand_knobs.items():
        J = np.column_stack([cols[k.name] for k in knobs])
        xb = _x_for(knobs, bvalues)
        lo_x, hi_x = [k.lo for k in knobs], [k.hi for k in knobs]
        delta = np.linalg.lstsq(J, -r0, rcond=None)[0]
        for alpha in GN_STEP_LENGTHS:
            rows.append(np.clip(xb + alpha * delta, lo_x, hi_x))
            owners.append(effect)
            kinds.append("gauss-newton")
        free = np.array([not k.prior for k in knobs])  # one channel cannot pin the baseline knobs: they stay
        for col, sel in sorted(channel_rows.items()):
            delta = np.zeros(len(knobs))
            delta[free] = np.linalg.lstsq(J[sel][:, free], -r0[sel], rcond=None)[0]
            if np.max(np.abs(delta)) < 0.5:
                continue  # the channel does not see this effect
            rows.append(np.clip(xb + delta, lo_x, hi_x))
            owners.append(effect)
            kinds.append(f"gauss-newton on {col}")
    P_scan = np.column_stack([ev.params(cand_knobs[e], x[None, :], ties_all.get(e, {}))[:, 0] for e, x in zip(owners, rows)])
    costs = np.mean(ev.residuals(P_scan, "fit") ** 2, axis=1)
    kinds = ["grid"] * (len(rows) - len(kinds)) + kinds
    starts = {e: {"baseline": (float(bfit.cost_fit), _x_for(k, bvalues))} for e, k in cand_knobs.items()}
    for e, x, c, kind in zip(owners, rows, costs, kinds):
        if kind not in starts[e] or c < starts[e][kind][0]:
            starts[e][kind] = (float(c), x)
    scan = {e: min(xs.values(), key=lambda cx: cx[0])[::-1] for e, xs in starts.items()}
    order = sorted(scan, key=lambda e: scan[e][1])

    # 3b. full fits of the most promising candidates from their best screen point. Since the stick state a
    # fit can stop in a false minimum (a decalibration with the I/H zero's sign wrong and the LVDT offset
    # making up the position, 38 noise sds of pressure error left): between it and the truth the position
    # error rises to 56 noise sds (the servo spool's friction band shifts with the zero), a real ridge. So
    # the best fit, if it ends above ``REFIT_ABOVE_J``, is fitted again from the single-channel Gauss-Newton
    # steps (best first), then the best grid point and the calibrated baseline, at most ``MAX_RETRIES``
    # times, until one ends below.
    fits = {}
    for effect in order[:full_fits]:
        fits[effect] = fit(ev, cand_knobs[effect], ties_all.get(effect, {}), scan[effect][0])
    if fits:
        effect = min(fits, key=lambda e: fits[e].cost_fit)
        ties = ties_all.get(effect, {})
        tried = [scan[effect][0], fits[effect].x]
        by_channel = sorted((cx for kind, cx in starts[effect].items() if kind.startswith("gauss-newton on")),
                            key=lambda cx: cx[0])
        retries = 0
        for _cost, x0 in by_channel + [starts[effect][k] for k in ("grid", "baseline") if k in starts[effect]]:
            if fits[effect].cost_fit <= REFIT_ABOVE_J or retries >= MAX_RETRIES:
                break
            if any(np.max(np.abs(x0 - x)) < 0.5 for x in tried):
                continue
            tried.append(x0)
            retries += 1
            again = fit(ev, cand_knobs[effect], ties, x0)
            if again.cost_fit < fits[effect].cost_fit:
                fits[effect] = again

    # 2./3c. held-out evaluation of the baseline, the fitted and the scanned candidates in one call
    sets = [("baseline", bknobs, bfit.x, {}, True)]
    for effect in order:
        if effect in fits:
            sets.append((effect, cand_knobs[effect], fits[effect].x, ties_all.get(effect, {}), True))
        else:
            sets.append((effect, cand_knobs[effect], scan[effect][0], ties_all.get(effect, {}), False))
    P = np.column_stack([ev.params(k, x[None, :], ti)[:, 0] for _n, k, x, ti, _f in sets])
    held = _heldout_summary(ev, tests, P, stroke, [len(k) for _n, k, _x, _ti, _f in sets], setup.segments)

    base_h = held[0]
    ranking = []
    for (effect, knobs, x, _ti, fitted), h in zip(sets[1:], held[1:]):
        f = fits.get(effect)
        eff_names = list(setup.candidates[effect])
        vals = f.values if f else {k.name: float(k.start + k.unit * xi) for k, xi in zip(knobs, x)}
        ranking.append({"effect": vocabulary_effect(effect), "site": setup.sites.get(effect), "candidate": effect,
                        "score": h["score"], "heldout_rmse": h["rmse"], "heldout_J": h["J"],
                        "structure": h["structure"], "fitted": fitted,
                        "params": {n: vals[n] for n in eff_names},
                        "params_sd": {n: f.sd[n] for n in eff_names} if f else {},
                        "_all": vals, "_h": h})
    ranking.sort(key=lambda r: (not r["fitted"], r["score"]))

    # the verdict
    best = ranking[0]
    excess = base_h["J"] - 1.0
    removed = (base_h["J"] - best["heldout_J"]) / excess if excess > 0 else 0.0
    checks = {"baseline_white": base_h["white"], "score_gain": base_h["score"] - best["score"],
              "excess_removed": removed, "best_structure": best["structure"]}
    if base_h["white"]:
        verdict = "none"
    elif (checks["score_gain"] >= SCORE_MARGIN and removed >= EXCESS_REMOVED and best["structure"] <= CLOSE_TO_WHITE):
        verdict = best["candidate"]
    else:
        verdict = "unexplained"
    stick_slip = None
    if verdict == "unexplained" and setup.stick_slip:
        # a part that stick-slips: the slip's phase is not comparable, so its candidates are judged on the slow cost
        stick_slip = stick_slip_pass(ev, setup, cand_knobs, bknobs, bfit, ties_all)
        if stick_slip["candidate"] is not None:
            verdict = stick_slip["candidate"]
            fits[verdict] = stick_slip["fit"]
            knobs = cand_knobs[verdict]
            P_ss = ev.params(knobs, fits[verdict].x[None, :], ties_all.get(verdict, {}))
            h_ss = _heldout_summary(ev, tests, P_ss, stroke, [len(knobs)], setup.segments)[0]
            eff_names = list(setup.candidates[verdict])
            best = {"effect": vocabulary_effect(verdict), "site": setup.sites.get(verdict), "candidate": verdict,
                    "score": h_ss["score"], "heldout_rmse": h_ss["rmse"], "heldout_J": h_ss["J"],
                    "structure": h_ss["structure"], "fitted": True,
                    "params": {n: fits[verdict].values[n] for n in eff_names},
                    "params_sd": {n: fits[verdict].sd[n] for n in eff_names}, "_all": fits[verdict].values, "_h": h_ss}
            ranking = [r for r in ranking if r["candidate"] != verdict]
            ranking.insert(0, best)
        checks["stick_slip"] = stick_slip["slow"]
    named = verdict not in ("none", "unexplained")
    cause = vocabulary_effect(verdict)
    runner = ranking[1] if named else ranking[0]
    if not named:
        runner_up = {"effect": ranking[0]["effect"], "site": ranking[0]["site"],
                     "score_gap_to_baseline": base_h["score"] - ranking[0]["score"]}
    else:
        runner_up = {"effect": runner["effect"], "site": runner["site"], "score_gap": runner["score"] - best["score"],
                     "heldout_rmse": runner["heldout_rmse"]}
    ext = best if named else None
    ext_values = dict(ext["_all"]) if ext else dict(bvalues)
    ext_h = ext["_h"] if ext else base_h
    gain = 100.0 * (1.0 - ext_h["rmse"] / base_h["rmse"]) if base_h["rmse"] > 0 else 0.0
    overrides = {n: float(v) for n, v in ext_values.items()}
    for dep, (src, off) in (ties_all.get(verdict, {}) if ext else {}).items():
        overrides[dep] = float(overrides[src] + off)

    result = {
        "model": model,
        "data": [t.path for t in tests],
        "split": [{"file": t.path, "fit_s": [float(t.time_s[t.fit_mask][0]), float(t.time_s[t.fit_mask][-1])] if t.fit_mask.any() else None,
                   "heldout_s": [float(t.time_s[t.heldout_mask][0]), float(t.time_s[t.heldout_mask][-1])] if t.heldout_mask.any() else None,
                   "noise_sd": t.sigma} for t in tests],
        "cause": cause,
        "site": setup.sites.get(verdict) if named else None,   # where the named effect acts
        "candidate": verdict,                                  # the setup's candidate (effect@site), or the cause
        "runner_up": runner_up,
        "checks": checks,
        "ranking": [{k: v for k, v in r.items() if not k.startswith("_")} for r in ranking],
        "baseline": {"effect": None, "heldout_rmse": base_h["rmse"], "heldout_J": base_h["J"], "score": base_h["score"],
                     "params": bvalues, "params_sd": bfit.sd, "heldout": base_h["channels"]},
        "extended": {"effect": cause if ext else None, "site": setup.sites.get(verdict) if ext else None, "heldout_rmse": ext_h["rmse"], "heldout_J": ext_h["J"],
                     "params": ext_values, "params_sd": fits[verdict].sd if ext else bfit.sd,
                     "heldout": ext_h["channels"]},
        "gain_pct": gain,
        "override": overrides,
        "timing": {"seconds": time.perf_counter() - t_start, "variant_simulations": ev.n_sim, "dt_s": ev.dt_s,
                   "solver": ev.solver.describe()},
    }
    b_tr = None
    if (discover or (discover is None and verdict in setup.discover_after)) and setup.discovery_sites:
        from .discover import discover as discover_terms
        named = {"effect": ranking[0]["effect"], "site": ranking[0]["site"], "heldout_rmse": ranking[0]["heldout_rmse"],
                 "score": ranking[0]["score"]}
        if ext:  # asked for after a named verdict: what the extended model still misses
            start = ev.params(cand_knobs[verdict], fits[verdict].x[None, :], ties_all.get(verdict, {}))[:, 0]
        else:
            start = P[:, 0]
        result["discovery"] = found = discover_terms(ev, tests, start, setup.discovery_sites, named, bknobs)
        # the kept terms that the parameter table carries join the override: a campaign can include them
        for term in found["terms"]:
            if term["extension"]["usable"]:
                overrides.update(term["extension"]["parameters"])
        if found["terms"]:
            overrides.update(found["baseline_refit"])
            if verdict == "none" and found["heldout_score"]["after"] <= ranking[0]["score"] - SCORE_MARGIN:
                # white residuals, yet a term pays the held-out margin over the baseline and over the best named
                # candidate (a named effect that explains the data as well is preferred): an absorbed effect
                result["cause"] = result["candidate"] = "unexplained"
                checks["discovered_after_none"] = True
        result["timing"].update(seconds=time.perf_counter() - t_start, variant_simulations=ev.n_sim)
    if keep_traces:
        Pt = np.column_stack([P[:, 0], ev.params(cand_knobs[verdict], fits[verdict].x[None, :], ties_all.get(verdict, {}))[:, 0]]
                             if ext else [P[:, 0], P[:, 0]])
        b_tr = b_tr or ev.traces(Pt[:, :1])
        e_tr = ev.traces(Pt[:, 1:2])
        result["_traces"] = [{"time_s": t.time_s, "command_ma": t.command_ma, "data": t.channels, "heldout": t.heldout_mask,
                              "baseline": b, "extended": e} for t, b, e in zip(tests, b_tr, e_tr)]
    return result


# --- report: the text and the figure of this strategy (sims.diagnose.report writes the files) ---------
UNITS = {"position_m": (1e6, "um"), "force_n": (1.0, "N"), "p_sec_pa": (1e-5, "bar"), "p_supply_pa": (1e-5, "bar"),
         "p1_pa": (1e-5, "bar"), "p2_pa": (1e-5, "bar")}


def _fmt(v: float) -> str:
    return f"{v:.4g}"


def _ss_reason(ss: dict) -> str:
    c = ss["checks"]
    why = []
    if c["score_gain"] < SCORE_MARGIN:
        why.append(f"score gain {c['score_gain']:.0f} < {SCORE_MARGIN:g}")
    if c["excess_removed"] < EXCESS_REMOVED:
        why.append(f"{100 * c['excess_removed']:.0f} % of the slow excess removed < {100 * EXCESS_REMOVED:g} %")
    if c["best_slow_error_sd"] > CLOSE_TO_WHITE:
        why.append(f"slow error {c['best_slow_error_sd']:.2f} > {CLOSE_TO_WHITE:g} noise sd")
    return "; ".join(why)


def text(result: dict) -> str:
    b, e = result["baseline"], result["extended"]
    lines = [f"sims diagnose: model {result['model']}, data {', '.join(result['data'])}"]
    for s in result["split"]:
        lines.append(f"  {s['file']}: fit {s['fit_s']} s, held out {s['heldout_s']} s; noise sd "
                     + ", ".join(f"{c} {v * UNITS[c][0]:.3g} {UNITS[c][1]}" for c, v in s["noise_sd"].items()))
    lines.append("1. calibrated baseline: " + ", ".join(f"{n} = {_fmt(v)} +- {_fmt(b['params_sd'][n])}" for n, v in b["params"].items()))
    lines.append("2. what the baseline gets wrong on the held-out part:")
    for col, st in b["heldout"].items():
        k, u = UNITS[col]
        worst = max(st["by_segment"].items(), key=lambda kv: kv[1]["rmse"]) if st["by_segment"] else ("-", {"rmse": float("nan")})
        lines.append(f"   {col:12s} RMSE {st['rmse'] * k:9.3g} {u} ({st['nrmse']:.2f} noise sd), max {st['max_abs'] * k:9.3g} {u}, "
                     f"Ljung-Box p {st['ljung_box_p']:.2g}, slow error {st['structure_ratio']:.2f} noise sd "
                     f"[{'white' if st['white'] else 'NOT white'}]; worst in {worst[0]} ({worst[1]['rmse'] * k:.3g} {u})")
    pos = b["heldout"]["position_m"]["by_segment"]
    lines.append("   position RMSE by segment: " + ", ".join(f"{n} {v['rmse'] * 1e6:.3g} um" for n, v in pos.items()))
    lines.append("3. candidates (held-out score = N ln J + k ln N, lower is better; baseline "
                 f"{b['score']:.0f}):")
    for r in result["ranking"]:
        ps = ", ".join(f"{n} = {_fmt(v)}" + (f" +- {_fmt(r['params_sd'][n])}" if n in r["params_sd"] else "") for n, v in r["params"].items())
        lines.append(f"   {r['candidate']:30s} score {r['score']:10.0f}  position RMSE {r['heldout_rmse'] * 1e6:9.3g} um  "
                     f"slow error {r['structure']:7.2f} sd  {'fitted' if r['fitted'] else 'scan only'}  {ps}")
    ss = result["checks"].get("stick_slip")
    if ss and ss.get("best"):
        b_ss, c_ss = ss["sets"]["baseline"], ss["sets"][ss["best"]]
        lines.append(f"   stick-slip pass (the trajectory verdict was unexplained; {ss['window_s']:g} s block means, "
                     f"the slips' phase averaged out): best {ss['best']} "
                     + ", ".join(f"{n} = {_fmt(v)} +- {_fmt(ss['params_sd'][ss['best']][n])}" for n, v in ss["params"][ss["best"]].items())
                     + f"; held-out slow score {b_ss['score']:.0f} -> {c_ss['score']:.0f}, slow error "
                     + ", ".join(f"{c} {b_ss['slow_error_sd'][c]:.2f} -> {v:.2f}" for c, v in c_ss["slow_error_sd"].items())
                     + f" noise sd ({'named' if result['candidate'] == ss['best'] else 'not named: ' + _ss_reason(ss)})")
    ru = result["runner_up"]
    lines.append(f"   verdict: {result['cause']}" + (f" at the {result['site']}" if result.get("site") else "")
                 + (f"; runner-up {ru['effect']}" + (f" at the {ru['site']}" if ru.get("site") else "")
                    + f", {ru['score_gap']:.0f} score units behind"
                                                     if "score_gap" in ru else f"; best candidate {ru['effect']}")
                 + ("; the baseline's residuals are white, but the term discovered below pays for itself on the "
                    "held-out data: an effect the calibration absorbed" if result["checks"].get("discovered_after_none") else ""))
    if e["effect"]:
        lines.append(f"4. extended model ({e['effect']}): " + ", ".join(
            f"{n} = {_fmt(result['ranking'][0]['params'][n])} +- {_fmt(result['ranking'][0]['params_sd'].get(n, float('nan')))}"
            for n in result["ranking"][0]["params"]))
    lines.append(f"   held-out position RMSE {b['heldout_rmse'] * 1e6:.3g} um -> {e['heldout_rmse'] * 1e6:.3g} um: gain {result['gain_pct']:.1f} %")
    for term in (result.get("discovery") or {}).get("terms", []):
        h = term["heldout"]
        lines.append(f"5. discovered at the {term['site']} ({term['equation']}):")
        lines.append(f"   {term['expression']}")
        lines.append(f"   held-out {h['channel']} RMSE {h['rmse_before']:.4g} -> {h['rmse_after']:.4g} (gain {h['gain_pct']:.1f} %, "
                     f"{100 * h['excess_removed']:.0f} % of the error above the noise); resembles {term['resembles']}; "
                     f"campaign extension: {term['extension']['note']}")
    if "discovery" in result and not result["discovery"]["terms"]:
        lines.append("5. discovery: no correction term at the declared sites pays for itself on the held-out data")
    lines.append(f"   ({result['timing']['seconds']:.1f} s, {result['timing']['variant_simulations']} variant simulations, {result['timing']['solver']})")
    return "\n".join(lines)


def plot(result: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    tr = result["_traces"][-1]
    cols = [c for c in ("position_m", "force_n") if c in tr["data"]]
    fig, axes = plt.subplots(2 * len(cols) + 1, 1, figsize=(10, 2.3 * (2 * len(cols) + 1)), sharex=True)
    t = tr["time_s"]
    axes[0].plot(t, tr["command_ma"], color="tab:red", lw=0.8)
    axes[0].set_ylabel("command [mA]")
    held = tr["heldout"]
    for ax in axes:
        if held.any():
            ax.axvspan(t[held][0], t[held][-1], color="0.92", zorder=0)
    for i, col in enumerate(cols):
        k, u = UNITS[col]
        ax = axes[1 + 2 * i]
        ax.plot(t, tr["data"][col] * k, color="k", lw=0.6, label="measured")
        ax.plot(t, tr["baseline"][col] * k, color="tab:blue", lw=0.9, ls="--", label="calibrated baseline")
        if result["extended"]["effect"]:
            ax.plot(t, tr["extended"][col] * k, color="tab:green", lw=0.9, label=f"extended: {result['extended']['effect']}")
        ax.set_ylabel(f"{col} [{u}]")
        ax.legend(loc="upper right", fontsize=7)
        ax = axes[2 + 2 * i]
        ax.plot(t, (tr["baseline"][col] - tr["data"][col]) * k, color="tab:blue", lw=0.5, label="baseline residual")
        if result["extended"]["effect"]:
            ax.plot(t, (tr["extended"][col] - tr["data"][col]) * k, color="tab:green", lw=0.5, label="extended residual")
        ax.set_ylabel(f"residual [{u}]")
        ax.legend(loc="upper right", fontsize=7)
    axes[-1].set_xlabel("time [s] (grey: held out)")
    fig.suptitle(f"sims diagnose {result['model']}: cause {result['cause']}, held-out position RMSE "
                 f"{result['baseline']['heldout_rmse'] * 1e6:.3g} -> {result['extended']['heldout_rmse'] * 1e6:.3g} um "
                 f"({result['gain_pct']:.0f} %)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def headline(result: dict) -> str:
    """The line under the report page's title."""
    return (f"held-out position RMSE {result['baseline']['heldout_rmse'] * 1e6:.3g} um &rarr; "
            f"{result['extended']['heldout_rmse'] * 1e6:.3g} um, gain {result['gain_pct']:.1f} %")
