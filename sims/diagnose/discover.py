"""Discovery (``sims diagnose --discover``): when no named effect explains the data, a sparse correction term,
written out, in the equation of the model where it acts.

The sites are the model's declaration (``DiagnosisSetup.discovery_sites``), of two kinds:

* a **sensor output** (measured = model output + correction): the correction is
  ``sum_k theta_k phi_k(y, dy/dt)`` over a small library of features of the modelled quantity y (an offset
  (1), a gain error (y), a delay or lead (dy/dt), a quadratic and a cubic non-linearity ((y - y_mid)^2,
  (y - y_mid)^3)), added to the simulated output, so it is linear in theta;
* a **balance** (a force balance, a chamber's continuity, ``kind: "balance"``): the correction is an extra
  force or flow inside the model's right-hand side, ``sum_k theta_k phi_k(states, inputs)``, one extension
  parameter of the model's table per (site, feature), 0 in the physical model (for st_lp:
  ``sims/models/st_lp/rhs.py``, the ``extra_*`` rows of its ``parameters.csv``). It enters the dynamics,
  so the fit is a Gauss-Newton one with the simulator.

Forward selection over all (site, feature) columns at once, at most ``MAX_TERMS`` terms in all, the model's
baseline knobs refitted with every term under their Gaussian priors:

1. sensitivities at the current model: the balance columns and the baseline knobs by simulating each
   perturbed by its scale (one vectorised kernel call, the fitted part only), the sensor columns
   analytically (phi / noise sd on that channel's rows);
2. every column's candidate steps, simulated in a few batched calls and ranked by the fitted part's real
   chi^2: its linear least-squares step with the chosen terms and the knobs (at ``STEP_LENGTHS``), and for a
   balance column a signed magnitude grid (``GRID_SCALES``; at the first step also around the knobs' design
   values), refined at a log-parabola's vertex, its best points with the knobs re-solved
   (``PROFILE_STEPS``);
3. the best ``TRIES_PER_STEP`` columns are each refitted with the chosen terms and the knobs by
   Gauss-Newton with the simulator (finite-difference Jacobian in one call per iteration, the step
   simulated at ``LINE_SEARCH`` of its length in one more, at most ``GN_ITERATIONS``) and taken in the
   order of their refitted cost (the ranking of step 2 moves the knobs by one linear step only);
4. a term is **kept only if the held-out score** N ln J + k ln N (all channels, J the mean squared
   normalised residual, k the number of terms: the verdict's score) **falls by at least** ``KEEP_MARGIN``;
   then each earlier term is refitted away once and dropped if it no longer pays for itself (backward
   elimination). Selection stops at the first step whose tries all fail to pay.

Coefficient sds come from the Gauss-Newton Jacobian, (J^T J)^-1 scaled by the reduced chi^2 when above 1;
the residuals are not white, so they are lower bounds. A variant whose integration failed is counted in
``failed_variants`` and its rows are set to the evaluator's failure residual (it can never be selected).
"""
from __future__ import annotations

import numpy as np

from .fit import FAILED_RESIDUAL

MAX_TERMS = 3
KEEP_MARGIN = 50.0        # held-out score units, as the verdict's SCORE_MARGIN
GN_ITERATIONS = 3         # Gauss-Newton refits of the chosen terms with the simulator
LINE_SEARCH = (1.0, 0.5, 0.2)  # fractions of each Gauss-Newton step simulated (one batched call)
STEP_LENGTHS = (1.0, 0.3)  # fractions of each candidate's first linear step simulated in the selection
GRID_SCALES = (3.0, 10.0, 30.0, 100.0)  # balance columns alone at +- these many scale units (selection)
PROFILE_STEPS = 2         # linear knob steps after a balance column's best grid point (each one batched call)
TRIES_PER_STEP = 4        # candidates refitted with the simulator, then scored on the held-out part in the order of their refitted cost

SENSOR_FEATURES = {
    "offset": "a zero offset",
    "gain": "a span (gain) error",
    "rate": "a delay (coefficient < 0) or lead of the reading: theta dy/dt",
    "square": "a quadratic non-linearity: theta (y - y_mid)^2",
    "cube": "a cubic non-linearity: theta (y - y_mid)^3",
}



def _sensor_features(y: np.ndarray, time_s: np.ndarray, y_mid: float) -> dict:
    """The library's features of the modelled quantity y at every sample."""
    rate = np.gradient(y, time_s)
    d = y - y_mid
    return {"offset": np.ones_like(y), "gain": y, "rate": rate, "square": d ** 2, "cube": d ** 3}


def _sensor_unit(feature: str, channel_unit: str, state_unit: str) -> str:
    return {"offset": channel_unit, "gain": f"{channel_unit}/{state_unit}", "rate": f"{channel_unit} s/{state_unit}",
            "square": f"{channel_unit}/{state_unit}^2", "cube": f"{channel_unit}/{state_unit}^3"}[feature]


def _sensor_symbol(feature: str, state: str) -> str:
    return {"offset": "", "gain": f" {state}", "rate": f" d{state}/dt", "square": f" ({state} - {state}_mid)^2",
            "cube": f" ({state} - {state}_mid)^3"}[feature]


def _sensor_resembles(features: list[str], site: dict, signs: dict) -> str:
    """The nearest vocabulary effect of a sensor site's selected features, or a plain-words reading."""
    chosen = set(features)
    if chosen & {"square", "cube"}:
        return f"a non-linearity of the {site['sensor']} (not in the effect vocabulary)"
    if chosen == {"rate"}:
        return ("sensor_lag or transport_delay: the reading lags the model" if signs.get("rate", 0) < 0
                else "the reading leads the model (no vocabulary effect)")
    if chosen <= {"offset", "gain"}:
        kind = {frozenset({"offset"}): "a zero", frozenset({"gain"}): "a span"}.get(frozenset(chosen), "a zero and span")
        return f"decalibration: {kind} error of the {site['sensor']}"
    return f"a mixed correction of the {site['sensor']} reading"


class _Columns:
    """The candidate columns: (site, feature) with how each enters the model."""

    def __init__(self, ev, sites: dict, base: np.ndarray, baseline_knobs=()):
        self.ev = ev
        self.sites = sites
        names = ev.spec.table.names
        self.lo = np.array([p.min for p in ev.spec.table.parameters])
        self.hi = np.array([p.max for p in ev.spec.table.parameters])
        self.base = base
        self.cols = []
        for site_name, site in sites.items():
            if site.get("kind") == "balance":
                for feature, spec in site["features"].items():
                    # one extension parameter, or several moved together (a flow across the piston: out of one
                    # chamber's continuity and into the other's)
                    params = (spec["parameter"],) if isinstance(spec["parameter"], str) else tuple(spec["parameter"])
                    self.cols.append({"site": site_name, "feature": feature, "kind": "balance", **spec, "parameters": params,
                                      "rows": [names.index(n) for n in params], "scale": spec["scale"]})
            else:
                for feature in site["features"]:
                    self.cols.append({"site": site_name, "feature": feature, "kind": "sensor", "scale": 1.0,
                                      "channel": site["channel"], "state": site["state"]})
        # the baseline knobs are refitted with every term, under their Gaussian priors (as a candidate's fit
        # frees them): a calibration that absorbed part of the hidden effect is not left for the terms to undo
        self.knobs = []
        for k in baseline_knobs:
            self.knobs.append(len(self.cols))
            self.cols.append({"site": "baseline", "feature": k.name, "kind": "baseline", "row": names.index(k.name),
                              "rows": [names.index(k.name)],
                              "scale": 0.1 * k.unit, "prior_centre": k.start, "prior_sd": k.unit})
        self.candidates = [i for i, c in enumerate(self.cols) if c["kind"] != "baseline"]

    def prior_rows(self, theta: dict) -> np.ndarray:
        """The baseline knobs' prior rows (x in prior sds) at theta."""
        return np.array([(self.base[self.cols[i]["row"]] + theta.get(i, 0.0) - self.cols[i]["prior_centre"])
                         / self.cols[i]["prior_sd"] for i in self.knobs])

    def params(self, theta: dict) -> np.ndarray:
        """The parameter column with the balance coefficients of ``theta`` (column index -> SI value)."""
        P = self.base.copy()
        for i, v in theta.items():
            c = self.cols[i]
            if c["kind"] != "sensor":
                for row in c["rows"]:
                    P[row] = self.base[row] + v
        return np.clip(P, self.lo, self.hi)


def _sensor_column(test, y, ev, c: dict, s: int) -> np.ndarray:
    """One sensor feature of set s's own trace at every simulated sample (y_mid: the fitted part's centre)."""
    state = y[s, ev.out_index[c["state"]], :]
    on_fit = state[test.fit_mask[: y.shape[2]]]  # the same centre in both parts
    y_mid = 0.5 * (float(np.min(on_fit)) + float(np.max(on_fit))) if on_fit.size else float(np.mean(state))
    return _sensor_features(state, test.time_s[: y.shape[2]], y_mid)[c["feature"]]


def _rows(ev, tests, P: np.ndarray, part: str, cols: _Columns, theta_sets: list[dict]):
    """Normalised residual rows (n_sets, n_rows) of the parameter columns P with each set's sensor
    corrections, the sensor feature columns of the first set (n_rows, n_cols: 0 for the other columns),
    the failed mask and the rows' channel labels."""
    n = P.shape[1]
    sims = ev.simulate(P, part, reuse=True)  # every row below is a new array: no view of the traces is kept
    R, F, labels = [], [], []
    failed = np.zeros(n, bool)
    for test, (y, bad) in zip(tests, sims):
        if y is None:
            continue
        mask = (test.fit_mask if part == "fit" else test.heldout_mask)[: y.shape[2]]
        if not mask.any():
            continue
        failed |= bad
        for col, meas in test.channels.items():
            r = y[:, ev.out_index[ev.channels[col]], :] - meas[: y.shape[2]][None, :]
            for s, theta in enumerate(theta_sets):
                for j, v in theta.items():
                    c = cols.cols[j]
                    if c["kind"] == "sensor" and c["channel"] == col:
                        r[s] += v * _sensor_column(test, y, ev, c, s)
            feats = np.zeros((int(mask.sum()), len(cols.cols)))
            for j, c in enumerate(cols.cols):
                if c["kind"] == "sensor" and c["channel"] == col:
                    feats[:, j] = _sensor_column(test, y, ev, c, 0)[mask] / test.sigma[col]
            r = r[:, mask] / test.sigma[col]
            r[bad] = FAILED_RESIDUAL
            r[~np.isfinite(r)] = FAILED_RESIDUAL
            R.append(r)
            F.append(feats)
            labels += [col] * int(mask.sum())
    return np.concatenate(R, axis=1), np.concatenate(F, axis=0), failed, np.array(labels)


def _score(z: np.ndarray, k: int) -> tuple[float, float]:
    j = float(np.mean(z ** 2))
    return z.size * np.log(j) + k * np.log(z.size), j


class _Search:
    def __init__(self, ev, tests, cols: _Columns):
        self.ev, self.tests, self.cols = ev, tests, cols
        self.failed = 0

    def evaluate(self, theta_sets: list[dict], part: str):
        P = np.column_stack([self.cols.params(t) for t in theta_sets])
        R, F, failed, labels = _rows(self.ev, self.tests, P, part, self.cols, theta_sets)
        self.failed += int(failed.sum())
        return R, F, failed, labels

    def jacobian(self, theta: dict, which: list[int]):
        """Residual rows of the fitted part at theta (the baseline knobs' prior rows appended) and their
        derivatives (n_rows, len(which)) per SI unit of each column's coefficient: balance and baseline
        columns by a finite difference of one scale (one call), sensor columns analytically."""
        sim = [i for i in which if self.cols.cols[i]["kind"] != "sensor"]
        sets = [theta] + [{**theta, i: theta.get(i, 0.0) + self.cols.cols[i]["scale"]} for i in sim]
        R, F, failed, _labels = self.evaluate(sets, "fit")
        r0 = R[0]
        J = np.zeros((r0.size, len(which)))
        for k, i in enumerate(which):
            c = self.cols.cols[i]
            if c["kind"] != "sensor":
                s = 1 + sim.index(i)
                J[:, k] = 0.0 if failed[s] else (R[s] - r0) / c["scale"]
            else:
                J[:, k] = F[:, i]
        Jp = np.zeros((len(self.cols.knobs), len(which)))
        for k, i in enumerate(which):
            if i in self.cols.knobs:
                Jp[self.cols.knobs.index(i), k] = 1.0 / self.cols.cols[i]["prior_sd"]
        return np.concatenate([r0, self.cols.prior_rows(theta)]), np.vstack([J, Jp]), bool(failed[0])

    def fit_costs(self, sets: list[dict]) -> np.ndarray:
        """Mean squared residual of the fitted part's data rows of each set (inf where it failed)."""
        R, _F, failed, _l = self.evaluate(sets, "fit")
        return np.where(failed, np.inf, np.mean(R ** 2, axis=1))


def _lstsq(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Least-squares step delta minimising |r + J delta|, columns normalised first (their SI magnitudes
    span many decades)."""
    norms = np.linalg.norm(J, axis=0)
    norms[norms == 0] = 1.0
    return np.linalg.lstsq(J / norms, -r, rcond=None)[0] / norms


def _refit(search: _Search, theta: dict, chosen: list[int]) -> tuple[dict, np.ndarray, float]:
    """Gauss-Newton on the chosen columns' coefficients and the baseline knobs with the simulator; returns
    theta, the chosen coefficients' sds (SI) and the fitted part's mean squared residual."""
    which = chosen + search.cols.knobs
    n_prior = len(search.cols.knobs)
    r, J, _ = search.jacobian(theta, which)
    cost = float(np.mean(r[: r.size - n_prior] ** 2))
    for _it in range(GN_ITERATIONS):
        delta = _lstsq(J, r)
        trials = [{**theta, **{i: theta.get(i, 0.0) + a * d for i, d in zip(which, delta)}} for a in LINE_SEARCH]
        costs = search.fit_costs(trials)
        best = int(np.argmin(costs))
        if not costs[best] < cost * (1.0 - 1e-4):
            break
        theta = trials[best]
        r, J, _ = search.jacobian(theta, which)
        cost = float(np.mean(r[: r.size - n_prior] ** 2))
    n_data = r.size - n_prior
    dof = max(n_data - len(which), 1)
    norms = np.linalg.norm(J, axis=0)
    norms[norms == 0] = 1.0
    Jn = J / norms  # normalised columns: pinv's cut-off must not drop a column for its SI magnitude
    cov = np.linalg.pinv(Jn.T @ Jn) / np.outer(norms, norms) * max(1.0, float(r[:n_data] @ r[:n_data]) / dof)
    return theta, np.sqrt(np.maximum(np.diag(cov)[: len(chosen)], 0.0)), cost


def discover(ev, tests: list, start: np.ndarray, sites: dict, best_named: dict | None = None, baseline_knobs=()) -> dict:
    """Sparse correction terms at the declared sites, fitted on the fitted parts, kept on the held-out ones.

    ``ev``: the strategy's ``Evaluator``; ``start``: the parameter column of the model the terms correct (the
    calibrated baseline, or the extended model after a named verdict); ``sites``: the setup's
    ``discovery_sites``; ``best_named``: the best named candidate (effect, site, held-out position RMSE and
    score), for the comparison.
    """
    cols = _Columns(ev, sites, start, baseline_knobs)
    search = _Search(ev, tests, cols)
    R_h, _F, _f, held_labels = search.evaluate([{}], "heldout")
    score0, _j0 = _score(R_h[0], 0)
    score_now = score0
    theta: dict = {}
    chosen: list[int] = []
    sds = np.zeros(0)
    trail = []
    steps = []
    design = {i: cols.cols[i]["prior_centre"] - start[cols.cols[i]["row"]] for i in cols.knobs}
    for _step in range(MAX_TERMS):
        others = [i for i in cols.candidates if i not in chosen]
        fixed = chosen + cols.knobs
        r, J, _ = search.jacobian(theta, fixed + others)
        # each candidate column with the chosen ones and the baseline knobs: its linear least-squares step,
        # then the real cost of that step, simulated at STEP_LENGTHS of its length (the knobs move too), and each balance column also alone on a
        # signed magnitude grid (GRID_SCALES, the stick state makes a linear step from 0 an unreliable
        # promise: a friction of 30 scale units is not 30 times one); all in one batched call
        ranked, trials, owners = [], [], []
        for k, i in enumerate(others):
            cand = fixed + [i]
            A = np.column_stack([J[:, :len(fixed)], J[:, len(fixed) + k]])
            if not np.any(A[:, -1]):
                continue
            delta = _lstsq(A, r)
            for a in STEP_LENGTHS:
                trials.append({**theta, **{j: theta.get(j, 0.0) + a * d for j, d in zip(cand, delta)}})
                owners.append(i)
            if cols.cols[i]["kind"] == "balance":
                # around the current model, and at the first step also around the design values of the
                # baseline knobs: a calibration that absorbed part of a large hidden effect can make the
                # effect's own magnitude look worse than a wrong term (as the screen's grid, bic_scan)
                for around in ([theta, design] if not chosen else [theta]):
                    for g in GRID_SCALES:
                        for sign in (1.0, -1.0):
                            trials.append({**around, i: sign * g * cols.cols[i]["scale"]})
                            owners.append(i)
        if trials:
            R, _F, failed, _l = search.evaluate(trials, "fit")
            costs = np.where(failed, np.inf, np.mean(R ** 2, axis=1))
            # the best grid point of each balance column and sign with the baseline knobs re-solved for it
            # (one linear step with the knobs' sensitivities at the current model, simulated): a term alone,
            # the knobs left where a calibration without it put them, can look worse than no term at all
            knob_cols = slice(len(chosen), len(fixed))
            Jk = J[:, knob_cols]
            pick = {}
            for n_, (c_, i, t_) in enumerate(zip(costs, owners, trials)):
                if cols.cols[i]["kind"] == "balance" and np.isfinite(c_):
                    key = (i, any(j in t_ and j not in theta for j in cols.knobs))  # around the current / design knobs
                    if key not in pick or c_ < costs[pick[key]]:
                        pick[key] = n_
            batch = [(i, trials[n_], R[n_]) for (i, _a), n_ in pick.items()]
            del R
            for _it in range(PROFILE_STEPS):
                profiled = []
                for i, t_, r_ in batch:
                    dk = _lstsq(Jk, np.concatenate([r_, cols.prior_rows(t_)]))
                    profiled.append({**t_, **{j: t_.get(j, 0.0) + d for j, d in zip(cols.knobs, dk)}})
                if not profiled:
                    break
                Rp, _F, failed_p, _l = search.evaluate(profiled, "fit")
                cp = np.where(failed_p, np.inf, np.mean(Rp ** 2, axis=1))
                trials += profiled
                owners += [i for i, _t, _r in batch]
                costs = np.concatenate([costs, cp])
                batch = [(i, t_, Rp[k]) for k, (i, _t0, _r) in enumerate(batch) for t_ in [profiled[k]] if np.isfinite(cp[k])]
                del Rp
            best_of = {}
            for c_, i, t_ in zip(costs, owners, trials):
                if i not in best_of or c_ < best_of[i][0]:
                    best_of[i] = (float(c_), t_)
            # each balance column's grid refined once: the vertex of a parabola in log-magnitude through its
            # best grid point and its two neighbours (one more batched call)
            grid = {}
            for c_, i, t_ in zip(costs, owners, trials):
                if cols.cols[i]["kind"] == "balance" and set(t_) == set(theta) | {i} and i not in theta and all(
                        t_.get(j) == v for j, v in theta.items()):
                    grid.setdefault(i, {})[t_[i]] = float(c_)
            refined = []
            for i, pts in grid.items():
                for sign in (1.0, -1.0):
                    mags = sorted(abs(v) for v in pts if np.sign(v) == sign)
                    cs = [pts[sign * m] for m in mags]
                    k = int(np.argmin(cs))
                    if 0 < k < len(mags) - 1 and np.isfinite(cs[k - 1] + cs[k] + cs[k + 1]):
                        u = np.log(mags[k - 1: k + 2])
                        a2, a1, _a0 = np.polyfit(u, cs[k - 1: k + 2], 2)
                        if a2 > 0:
                            refined.append((i, {**theta, i: sign * float(np.exp(np.clip(-a1 / (2 * a2), u[0], u[2])))}))
            if refined:
                for c_, (i, t_) in zip(search.fit_costs([t_ for _i, t_ in refined]), refined):
                    if c_ < best_of[i][0]:
                        best_of[i] = (float(c_), t_)
            ranked += [(c_, i, t_) for i, (c_, t_) in best_of.items()]
        ranked.sort(key=lambda x: x[0])
        steps.append([{"site": cols.cols[i]["site"], "feature": cols.cols[i]["feature"], "fit_cost": c_} for c_, i, _t in ranked[:6]])
        kept = False
        # the best TRIES_PER_STEP columns refitted with the simulator, then tried on the held-out part in the
        # order of their refitted cost: the cheap ranking above moves only the knobs' linear step, and a
        # calibration that absorbed part of the effect can put a wrong term first there (measured, docs/diagnosis.md)
        refits = []
        for cost_step, i, t_start in ranked[:TRIES_PER_STEP]:
            trial_theta, trial_sd, cost_refit = _refit(search, t_start, chosen + [i])
            refits.append((cost_refit, cost_step, i, trial_theta, trial_sd))
            steps[-1][len(refits) - 1]["fit_cost_refitted"] = float(cost_refit)
        refits.sort(key=lambda x: x[0])
        for cost_refit, cost_step, i, trial_theta, trial_sd in refits:
            trial_chosen = chosen + [i]
            R_h, _F, failed, _l = search.evaluate([trial_theta], "heldout")
            score_trial, _j = _score(R_h[0], len(trial_chosen))
            c = cols.cols[i]
            kept = bool(not failed[0] and score_now - score_trial >= KEEP_MARGIN)
            trail.append({"site": c["site"], "feature": c["feature"], "fit_cost_of_step": float(cost_step),
                          "fit_cost_refitted": float(cost_refit), "heldout_score_gain": float(score_now - score_trial), "kept": kept, "failed": bool(failed[0])})
            if kept:
                theta, chosen, sds, score_now = trial_theta, trial_chosen, trial_sd, score_trial
                break
        if not kept:
            break
        # backward: a term chosen earlier that no longer pays for itself with the new one is dropped
        for i in list(chosen[:-1]):
            rest = [j for j in chosen if j != i]
            t_rest, sd_rest, _cost = _refit(search, {j: v for j, v in theta.items() if j != i}, rest)
            R_h, _F, failed, _l = search.evaluate([t_rest], "heldout")
            score_rest, _j = _score(R_h[0], len(rest))
            dropped = bool(not failed[0] and score_rest - score_now < KEEP_MARGIN)
            trail.append({"site": cols.cols[i]["site"], "feature": cols.cols[i]["feature"], "backward": True,
                          "heldout_score_gain": float(score_rest - score_now), "kept": not dropped, "failed": bool(failed[0])})
            if dropped:
                theta, chosen, sds, score_now = t_rest, rest, sd_rest, score_rest

    out = {"terms": [], "trail": trail, "ranked": steps, "max_terms": MAX_TERMS, "failed_variants": search.failed,
           "heldout_score": {"before": float(score0), "after": float(score_now)}}
    if best_named is not None:
        out["best_named"] = best_named
        if "score" in best_named:
            out["heldout_score"]["best_named"] = float(best_named["score"])
    if not chosen:
        return out
    # the coefficients as the simulation used them (params() clips to the table's range): what the override holds
    for i in list(theta):
        c = cols.cols[i]
        if c["kind"] != "sensor":
            row = c["rows"][0]
            theta[i] = float(np.clip(start[row] + theta[i], cols.lo[row], cols.hi[row]) - start[row])
    # per-channel held-out figures: the start model and the corrected one (one call)
    R_both, _F, _f, _l = search.evaluate([{}, theta], "heldout")
    channels = {}
    for col in dict.fromkeys(held_labels):
        sel = held_labels == col
        sigma = _channel_sigma(tests, col)
        jb, ja = float(np.mean(R_both[0][sel] ** 2)), float(np.mean(R_both[1][sel] ** 2))
        rb, ra = sigma * np.sqrt(jb), sigma * np.sqrt(ja)
        channels[col] = {"rmse_before": rb, "rmse_after": ra, "gain_pct": 100.0 * (1.0 - ra / rb) if rb > 0 else 0.0,
                         "excess_removed": (jb - ja) / (jb - 1.0) if jb > 1.0 else 0.0}
    out["heldout_channels"] = channels
    out["baseline_refit"] = {cols.cols[i]["feature"]: float(start[cols.cols[i]["row"]] + theta.get(i, 0.0)) for i in cols.knobs}
    by_site: dict = {}
    for i, sd in zip(chosen, sds):
        by_site.setdefault(cols.cols[i]["site"], []).append((i, theta[i], float(sd)))
    for site_name, items in by_site.items():
        out["terms"].append(_write_term(site_name, sites[site_name], items, cols, channels, ev))
    return out


def _write_term(site_name: str, site: dict, items: list, cols: _Columns, channels: dict, ev) -> dict:
    """One site's discovered correction: where, what (coefficients, sds, units), how much, what it resembles."""
    table = ev.spec.table
    terms = []
    for i, value, sd in items:
        c = cols.cols[i]
        if c["kind"] == "balance":
            unit = table.by_name[c["parameters"][0]].unit
            terms.append({"feature": c["feature"], "meaning": c["meaning"], "symbol": c["symbol"], "parameter": list(c["parameters"]),
                          "coefficient": float(value), "sd": sd, "unit": unit})
        else:
            terms.append({"feature": c["feature"], "meaning": SENSOR_FEATURES[c["feature"]],
                          "symbol": _sensor_symbol(c["feature"], site["symbol"]),
                          "coefficient": float(value), "sd": sd,
                          "unit": _sensor_unit(c["feature"], site["channel_unit"], site["state_unit"])})
    expression = f"extra {site['reading']} = " + " + ".join(
        f"({t['coefficient']:.4g} +- {t['sd']:.2g} {t['unit']})" + (f" {t['symbol']}" if "parameter" in t else t["symbol"])
        for t in terms)
    if site.get("kind") == "balance":
        signs = {t["feature"]: float(np.sign(t["coefficient"])) for t in terms}
        resembles = site["resembles"](signs) if callable(site.get("resembles")) else site.get("resembles", "")
        channel = site.get("channel", "position_m")
        extension = {"usable": True, "parameters": {n: t["coefficient"] for t in terms for n in t["parameter"]},
                     "note": "the extension parameters " + ", ".join(n for t in terms for n in t["parameter"])
                             + " in override.yaml (a campaign includes it)"}
    else:
        resembles = _sensor_resembles([t["feature"] for t in terms], site, {t["feature"]: np.sign(t["coefficient"]) for t in terms})
        channel = site["channel"]
        extension = _sensor_extension([t["feature"] for t in terms], np.array([t["coefficient"] for t in terms]), site, ev)
    h = channels.get(channel, {})
    return {"site": site_name, "kind": site.get("kind", "sensor"), "equation": site["equation"], "terms": terms,
            "expression": expression, "heldout": {"channel": channel, **h}, "resembles": resembles, "extension": extension}


def _channel_sigma(tests, col) -> float:
    sig = [t.sigma[col] for t in tests if col in t.sigma]
    return float(sig[0]) if len(set(sig)) == 1 else float(np.sqrt(np.mean(np.square(sig))))


def _sensor_extension(features: list[str], theta: np.ndarray, site: dict, ev) -> dict:
    """A sensor correction as parameter overrides for campaigns, where the model's table can carry it."""
    carried = {f: site.get(f"{f}_parameter") for f in features}
    if all(carried.values()):
        base = {name: ev.base[ev.spec.table.names.index(name)] for name in carried.values()}
        params = {name: float(base[name] + v) for (f, name), v in zip(carried.items(), theta)}
        return {"usable": True, "parameters": params,
                "note": "add to " + ", ".join(carried.values()) + " of the calibrated baseline"}
    return {"usable": False, "parameters": {},
            "note": f"the parameter table has no {', '.join(f for f, p in carried.items() if not p)} term for the "
                    f"{site['sensor']}; a model extension would carry it (docs/diagnosis.md, Discovery)"}
