"""FMEA rows from a rare-event campaign (``sampling: {method: subset | is, criterion: ...}``, docs/rare.md).

Its variants are a deliberately biased sample: each carries a ``weight`` (``sims.rare``'s ``sample_weight``) such
that sum(weight x indicator of an event) estimates the event's probability under the campaign's own input
distribution. Counting them as k of n would mislead, so the rows of the targeted criterion here are weighted:

* ``all/<criterion>``: the campaign's estimate itself (manifest ``rare.result``: probability, CoV, 95 % interval,
  calls), over every sampled input (tolerances and the faults as the campaign draws them);
* ``<family>/<criterion>``: P(effect | only that fault present) = sum of w over (effect, only f present) divided by
  P(only f present), which the campaign's presence probabilities give exactly; ``none/<criterion>``: likewise for
  no fault at all (tolerances alone).

The CoV of a conditional is measured like the campaign's (docs/rare.md): subset simulation's independent runs each
give an estimate (a run's calls are contiguous and start at level 0; the pooled weights are divided by the number
of runs R), CoV = sd / (sqrt(R) mean) with a Student-t log-normal interval; importance sampling's final-stage
samples are independent, CoV = sd(w_i x_i) / (sqrt(N) mean). The campaign's own row also takes the Au-Beck bound
into its CoV; the conditionals carry only the measured scatter, and the row says so.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from sims.rare.result import lognormal_interval

from . import evidence as ev
from .worksheet import (WORKSHEET_COLUMNS, _base_row, cause_occurrence, detected_variants, failure_mode_text, fmt_ci, fmt_p,
                        functions_of, monitor_credit, rpn, severity_class, sort_rows)

METHOD_NAMES = {"subset": "subset simulation (Au & Beck 2001)", "is": "importance sampling (cross-entropy, Gaussian mixture)"}


@dataclass(frozen=True)
class WeightedEstimate:
    """A probability from weighted variants, with its CoV and 95 % interval (nan when not estimable)."""

    p: float
    cov: float
    interval: tuple


def subset_runs(frame: pd.DataFrame) -> np.ndarray:
    """Each variant's subset-simulation run: runs are sequential in call order and each starts at level 0."""
    level = frame["level"].to_numpy()
    starts = (level == 0) & np.concatenate([[True], level[:-1] != 0])
    return np.cumsum(starts) - 1


def weighted_estimate(frame: pd.DataFrame, method: str, event: np.ndarray, given_probability: float = 1.0) -> WeightedEstimate:
    """P(event) / ``given_probability`` from the weights, with the CoV measured as docs/rare.md measures the campaign's."""
    w = frame["weight"].to_numpy(dtype=float)
    x = np.where(event, w, 0.0)
    p = float(x.sum()) / given_probability
    if p <= 0:
        return WeightedEstimate(0.0, math.nan, (math.nan, math.nan))
    if method == "subset":
        run = subset_runs(frame)
        carrying = np.unique(run[w > 0])  # a run cut by the budget carries no weight and is not one of the R
        per_run = np.array([x[run == r].sum() for r in carrying]) * len(carrying) / given_probability
        r = len(per_run)
        cov = float(per_run.std(ddof=1) / (math.sqrt(r) * p)) if r > 1 else math.nan
        z = float(stats.t.ppf(0.975, r - 1)) if r > 1 else None
    else:
        final = w > 0
        n = int(final.sum())
        terms = x[final] * n / given_probability  # w_i = ratio_i / N
        cov = float(terms.std(ddof=1) / (math.sqrt(n) * p)) if n > 1 else math.nan
        z = None
    if not math.isfinite(cov):
        return WeightedEstimate(p, cov, (math.nan, math.nan))
    low, high = lognormal_interval(p, cov, z)
    return WeightedEstimate(p, cov, (low, min(high, 1.0) if p <= 1.0 else high))  # a probability: at most 1


def only_present_probability(ctx, family: str | None, fams: list[str]) -> float:
    """P(exactly ``family`` present, no other fault) (``None``: no fault at all) from the campaign's probabilities."""
    p = 1.0
    for f in fams:
        q = ctx.faults[f].probability
        p *= q if f == family else 1.0 - q
    return p


def only_present_mask(frame: pd.DataFrame, family: str | None, fams: list[str]) -> np.ndarray:
    present = ev.present_matrix(frame, fams)
    if family is None:
        return ~present.any(axis=1)
    j = fams.index(family)
    return present[:, j] & (present.sum(axis=1) == 1)


def method_text(rare: dict) -> str:
    result = rare["result"]
    return (f"rare-event estimate: {METHOD_NAMES.get(rare['method'], rare['method'])}, CoV {result['cov']:.3g}, "
            f"{result['variants']:,} calls (variants), {result['runs']} runs")


def _rated(ctx, s, o, d) -> dict:
    ap = ctx.ap.priority(s, o, d) if None not in (s, o, d) else ""
    return {"S": s, "O": o, "D": d, "RPN": rpn(s, o, d), "AP": ap, "AP_check": ctx.ap.check_of(s, o, d) if ap else ""}


def build_rare_worksheet(frame: pd.DataFrame, ctx, rare: dict) -> list[dict]:
    """The rows of the targeted criterion from a rare-event campaign's weighted variants (module docstring)."""
    fams = ev.families(frame)
    monitor_credit(frame, ctx, fams)  # counts on the biased sample: see docs/fmea.md (conservative)
    crit = next(c for c in ctx.criteria if c.name == rare["criterion"])
    effect = frame["margin"].to_numpy(dtype=float) <= 0  # the estimate's own event: a numerical failure counts
    onset, alarm = ev.onset_time(frame, fams), ev.alarm_time(frame, ctx.credited)
    detected, rule = detected_variants(frame, ctx, [crit.name], onset, alarm)
    method, result = rare["method"], rare["result"]
    common = {"failure_effect": crit.effect, "failure_mode": failure_mode_text(crit, ctx), "criterion": crit.name,
              "function": functions_of(ctx, [crit.name]), "row_kind": "rare-event estimate", "severity_class": severity_class(crit.severity),
              "S_note": f"{crit.name}: {getattr(crit, 'severity_source', 'typed in')}", "detection_rule": rule}
    low, high = result["interval"]
    rows = []
    row = dict.fromkeys(WORKSHEET_COLUMNS, "")
    inputs = ", ".join([*(f"{f} (p {ctx.faults[f].probability:g})" for f in fams)]) or "no fault families"
    row.update(common, row_key=f"all/{crit.name}", family="all", item=ctx.item, subsystem=f"actuator (model {ctx.model})",
               component="whole actuator", failure_cause=f"the campaign's sampled inputs: tolerances and faults as drawn ({inputs})",
               prevention_controls="none stated (O credits no prevention)", detection_controls="",
               evidence_basis=method_text(rare), variants=int(len(frame)), effect_variants=int(effect.sum()),
               p_effect=fmt_p(result["probability"]), p_effect_ci95=fmt_ci(low, high),
               note=(f"{method_text(rare)}; the campaign's estimate (sims summary), not a k-of-n count; O and D not rated: "
                     "the cause is the whole input population (a probability per demand), not one cause with a rate"),
               **_rated(ctx, crit.severity, None, None))
    row["_p_effect"], row["_ci"], row["_cov"] = result["probability"], (low, high), result["cov"]
    rows.append(row)
    for family in (fams + [None]) if fams else []:
        given = only_present_mask(frame, family, fams)
        p_given = only_present_probability(ctx, family, fams)
        if p_given <= 0:
            continue
        est = weighted_estimate(frame, method, effect & given, p_given)
        hit_w = float(frame["weight"].to_numpy()[effect & given].sum())
        p_det = float(frame["weight"].to_numpy()[effect & given & detected].sum()) / hit_w if hit_w > 0 else math.nan
        if family is None:
            r = dict.fromkeys(WORKSHEET_COLUMNS, "")
            r.update(item=ctx.item, subsystem=f"actuator (model {ctx.model})", component="whole actuator (tolerances)",
                     failure_cause="tolerances alone (no fault present)", prevention_controls="none stated", family="none")
            o = None
        else:
            r = _base_row(ctx, family)
            occ = cause_occurrence(ctx, family)
            o = occ["O"]
            r.update(p_cause=fmt_p(occ["p_cause"]), O_range=occ["O_range"],
                     lambda_per_h=fmt_p(occ["rate"]) if occ["rate"] is not None else "")
        d = ctx.detection.rate(p_det) if math.isfinite(p_det) else None
        zero = "no weighted variant shows the effect (not estimable, not 0)" if est.p == 0 else ""
        r.update(common, row_key=f"{family or 'none'}/{crit.name}", evidence_basis=method_text(rare),
                 variants=int(given.sum()), effect_variants=int((effect & given).sum()),
                 p_effect=fmt_p(est.p) if est.p > 0 else "", p_effect_ci95=fmt_ci(*est.interval),
                 p_detect=fmt_p(p_det), **_rated(ctx, crit.severity, o, d))
        r["note"] = "; ".join(x for x in (
            zero or f"rare-event estimate, weighted: P(effect | {'no fault' if family is None else 'only ' + family}) with "
                    f"CoV {est.cov:.3g} measured over the {'runs' if method == 'subset' else 'final IS samples'} "
            "(the campaign's Au-Beck bound is not in it)", "P(detect | effect) weighted, no interval",
            "" if family is not None else "O not rated: tolerances are not a cause with a rate") if x)
        r["_p_effect"], r["_ci"], r["_cov"] = est.p, est.interval, est.cov
        rows.append(r)
    return sort_rows(rows)
