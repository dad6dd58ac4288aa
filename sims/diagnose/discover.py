"""Discovery (``sims diagnose --discover``): when no named effect explains the data, a sparse correction term,
written out, at a site the model declares.

What this first version covers: the **sensor output equations** (measured = model output + correction),
because a correction there needs no change of the model's kernel: it is added to the calibrated baseline's
simulated output afterwards. The force balances and chamber continuities of the issue need a correction
input inside the model's right-hand side (docs/diagnosis.md, "Discovery").

For each declared site (``DiagnosisSetup.discovery_sites``: the measured channel, the model output it
reads, the features), the correction is ``sum_k theta_k phi_k(y, dy/dt)`` over a small library of physical
features of the modelled quantity y, in SI units: an offset (1), a gain error (y), a delay or lead (dy/dt),
a quadratic and a cubic non-linearity (y^2, y^3, centred on the middle of the channel's travel). Forward
selection: at each step the feature (over all sites) that lowers the fitted part's chi^2 most is added and
the site's coefficients are refitted by linear least squares on the fitted part; the term is **kept only
if it pays on the held-out part**: the channel's held-out score N ln J + k ln N falls by at least
``KEEP_MARGIN`` (the verdict's score margin). At most ``MAX_TERMS`` terms in all.

Coefficient sds are the least-squares ones scaled by the reduced chi^2; the residuals are not white, so
they are lower bounds.
"""
from __future__ import annotations

import numpy as np

MAX_TERMS = 3
KEEP_MARGIN = 50.0   # held-out score units, as the verdict's SCORE_MARGIN

# feature -> (what it is, unit of its coefficient relative to the channel's unit u and the state's unit s)
FEATURES = {
    "offset": "a zero offset",
    "gain": "a span (gain) error",
    "rate": "a delay (coefficient < 0) or lead of the reading: theta dy/dt",
    "square": "a quadratic non-linearity: theta (y - y_mid)^2",
    "cube": "a cubic non-linearity: theta (y - y_mid)^3",
}


def _features(y: np.ndarray, time_s: np.ndarray, y_mid: float) -> dict:
    """The library's features of the modelled quantity y at every sample."""
    rate = np.gradient(y, time_s)
    d = y - y_mid
    return {"offset": np.ones_like(y), "gain": y, "rate": rate, "square": d ** 2, "cube": d ** 3}


def _unit(feature: str, channel_unit: str, state_unit: str) -> str:
    return {"offset": channel_unit, "gain": f"{channel_unit}/{state_unit}", "rate": f"{channel_unit} s/{state_unit}",
            "square": f"{channel_unit}/{state_unit}^2", "cube": f"{channel_unit}/{state_unit}^3"}[feature]


def _symbol(feature: str, state: str) -> str:
    return {"offset": "", "gain": f" {state}", "rate": f" d{state}/dt", "square": f" ({state} - {state}_mid)^2",
            "cube": f" ({state} - {state}_mid)^3"}[feature]


def _resembles(features: list[str], site: dict, signs: dict) -> str:
    """The nearest vocabulary effect of a set of selected features, or a plain-words reading."""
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


def discover(tests: list, baseline_traces: list, sites: dict, best_named: dict | None = None) -> dict:
    """Sparse correction terms at the declared sensor sites, fitted on the fitted parts, kept on the held-out.

    ``tests``: the measured tests (masks set); ``baseline_traces``: ``Evaluator.traces`` of the calibrated
    baseline, one dict per test; ``sites``: name -> {"channel", "state" (model output of the modelled
    quantity), "symbol", "channel_unit", "state_unit", "sensor", "features"}; ``best_named``: the best named
    candidate's held-out position RMSE, for the comparison.
    """
    data = {}
    for name, site in sites.items():
        rows = {"fit": [], "held": []}
        for test, tr in zip(tests, baseline_traces):
            col = site["channel"]
            if col not in test.channels:
                continue
            y = tr[f"model_{site['state']}"]
            modelled = tr[col]
            measured = test.channels[col][: y.size]
            y_mid = 0.5 * (float(np.min(y)) + float(np.max(y)))
            feats = _features(y, test.time_s[: y.size], y_mid)
            phi = np.column_stack([feats[f] for f in site["features"]])
            r = measured - modelled
            for part, mask in (("fit", test.fit_mask), ("held", test.heldout_mask)):
                m = mask[: y.size]
                rows[part].append((phi[m] / test.sigma[col], r[m] / test.sigma[col]))
        if rows["fit"] and rows["held"]:
            data[name] = {part: (np.vstack([p for p, _ in rs]), np.concatenate([z for _, z in rs]))
                          for part, rs in rows.items()}

    def solve(name, chosen):
        phi, z = data[name]["fit"]
        cols = [sites[name]["features"].index(f) for f in chosen]
        A = phi[:, cols]
        theta, *_ = np.linalg.lstsq(A, z, rcond=None)
        resid = z - A @ theta
        dof = max(z.size - len(cols), 1)
        cov = np.linalg.pinv(A.T @ A) * max(1.0, float(resid @ resid) / dof)
        return theta, np.sqrt(np.maximum(np.diag(cov), 0.0)), float(np.mean(resid ** 2))

    def held_score(name, chosen, theta):
        phi, z = data[name]["held"]
        if chosen:
            cols = [sites[name]["features"].index(f) for f in chosen]
            z = z - phi[:, cols] @ theta
        j = float(np.mean(z ** 2))
        return z.size * np.log(j) + len(chosen) * np.log(z.size), j

    chosen = {name: [] for name in data}
    trail = []
    for _step in range(MAX_TERMS):
        best = None
        for name in data:
            n_fit = data[name]["fit"][1].size
            now = solve(name, chosen[name])[2] if chosen[name] else float(np.mean(data[name]["fit"][1] ** 2))
            for feature in sites[name]["features"]:
                if feature in chosen[name]:
                    continue
                drop = n_fit * (now - solve(name, chosen[name] + [feature])[2])  # in chi^2 units, comparable across sites
                if best is None or drop > best[0]:
                    best = (drop, name, feature)
        if best is None:
            break
        _drop, name, feature = best
        before_theta = solve(name, chosen[name])[0] if chosen[name] else np.zeros(0)
        before, _ = held_score(name, chosen[name], before_theta)
        trial = chosen[name] + [feature]
        after, _ = held_score(name, trial, solve(name, trial)[0])
        kept = before - after >= KEEP_MARGIN
        trail.append({"site": name, "feature": feature, "heldout_score_gain": float(before - after), "kept": bool(kept)})
        if not kept:
            break
        chosen[name] = trial

    found = []
    for name, feats in chosen.items():
        if not feats:
            continue
        site = sites[name]
        # rows and features were both divided by the noise sd: the coefficients are in SI units
        theta, sd, _ = solve(name, feats)
        sigma = _channel_sigma(tests, site["channel"])
        _s0, j0 = held_score(name, [], np.zeros(0))
        _s1, j1 = held_score(name, feats, theta)
        terms = [{"feature": f, "meaning": FEATURES[f], "coefficient": float(t), "sd": float(s),
                  "unit": _unit(f, site["channel_unit"], site["state_unit"])} for f, t, s in zip(feats, theta, sd)]
        expression = f"extra {site['reading']} = " + " + ".join(
            f"({t['coefficient']:.4g} +- {t['sd']:.2g} {t['unit']}){_symbol(t['feature'], site['symbol'])}" for t in terms)
        rmse0, rmse1 = sigma * np.sqrt(j0), sigma * np.sqrt(j1)
        found.append({
            "site": name, "equation": site["equation"], "terms": terms, "expression": expression,
            "heldout": {"channel": site["channel"], "rmse_before": rmse0, "rmse_after": rmse1,
                        "gain_pct": 100.0 * (1.0 - rmse1 / rmse0) if rmse0 > 0 else 0.0,
                        "excess_removed": (j0 - j1) / (j0 - 1.0) if j0 > 1.0 else 0.0},
            "resembles": _resembles(feats, site, {t["feature"]: np.sign(t["coefficient"]) for t in terms}),
            "extension": _extension(feats, theta, site),
        })
    out = {"terms": found, "trail": trail, "max_terms": MAX_TERMS}
    if best_named is not None:
        out["best_named"] = best_named
    return out


def _channel_sigma(tests, col) -> float:
    sig = [t.sigma[col] for t in tests if col in t.sigma]
    return float(sig[0]) if len(set(sig)) == 1 else float(np.sqrt(np.mean(np.square(sig))))


def _extension(features: list[str], theta: np.ndarray, site: dict) -> dict:
    """The correction as parameter overrides for campaigns, where the model's table can carry it."""
    if features == ["offset"] and site.get("offset_parameter"):
        return {"usable": True, "parameters": {site["offset_parameter"]: float(theta[0])},
                "note": f"add to {site['offset_parameter']} of the calibrated baseline"}
    return {"usable": False, "parameters": {},
            "note": f"the parameter table has no {', '.join(f for f in features if f != 'offset')} term for the "
                    f"{site['sensor']}; a model extension would carry it (docs/diagnosis.md, Discovery)"}
