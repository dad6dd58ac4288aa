"""The FMEA worksheet: one row per fault family x effect, rated from the simulated evidence.

Columns follow the IEC 60812:2018 worksheet (item, function, failure mode, cause, local and
end/system effect, severity, occurrence, detection, RPN) and the AIAG & VDA 2019 risk analysis
step (S, O, current detection controls, D, Action Priority); the evidence columns after them
say what each number rests on.

Ratings (each a function below, each tested against hand calculations):

* S: the criterion's ``severity`` from the campaign; a row that joins several effects takes the
  worst of them.
* O: P(effect within the mission) = 1 - exp(-lambda * P(effect | fault) * T), lambda the family's
  ``occurrence_per_hour``, T ``fmea.mission_time_h``, P(effect | fault) simulated; mapped by the
  occurrence table.
* D: P(a declared monitor alarms at or before the criterion is violated | effect), simulated;
  mapped by the detection table.
* RPN = S x O x D; AP from the AP table.
* MIL-STD-1629A criticality Cm = beta x alpha x lambda_p x t with beta = P(effect | fault),
  alpha = 1 (each fault family is one failure mode with its own rate, lambda_p = its
  ``occurrence_per_hour``), t = T.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from sims.faults import FAMILIES
from sims.models import get_model

from . import evidence as ev
from .ratings import ActionPriorityTable, RatingTable

# MIL-STD-1629A severity classes from the 1-10 severity scale (this project's mapping).
SEVERITY_CLASSES = ((9, "I catastrophic"), (7, "II critical"), (4, "III marginal"), (1, "IV minor"))

WORKSHEET_COLUMNS = [
    "item", "function", "failure_mode", "failure_cause", "local_effect", "system_effect",
    "S", "O", "detection_controls", "D", "RPN", "AP",
    "evidence_basis", "variants", "effect_variants", "p_effect", "p_effect_ci95", "p_mission", "O_ci95",
    "detected_variants", "p_detect", "p_detect_ci95", "D_ci95", "Cm", "Cm_ci95", "severity_class", "AP_check", "note",
]


@dataclass
class Context:
    """Everything the ratings need besides the results: campaign facts and the three tables."""

    item: str
    function: str
    mission_time_h: float | None
    duration_s: float
    criteria: list  # sims.campaign.schema.Criterion
    faults: dict  # family -> sims.campaign.schema.Fault
    monitors: list[str]
    monitor_text: str
    tracking_criterion: str | None  # the criterion whose first exceedance time the kernel records
    occurrence: RatingTable
    detection: RatingTable
    ap: ActionPriorityTable
    mode_text: dict = field(default_factory=dict)  # family -> model's description
    # criterion -> when a whole-test criterion counts as violated: the end of the test it judges, on the
    # programme's clock (tests back to back, sims.campaign.schema.Campaign.test_start_s); a single-profile
    # campaign: its duration. An alarm raised in a later test of a programme must not detect it.
    criterion_end_s: dict = field(default_factory=dict)


def context_from_campaign(c, occurrence: RatingTable, detection: RatingTable, ap: ActionPriorityTable) -> Context:
    """A Context from a parsed ``sims.campaign.schema.Campaign``."""
    monitors = [m for m in ev.MONITOR_COLUMNS if m in c.monitors]
    parts = []
    if "position_deviation" in c.monitors:
        m = c.monitors["position_deviation"]
        parts.append(f"position-deviation alarm (band {m['band']}, delay {m.get('delay_s', 0.2):g} s)")
    if "pressure_band" in c.monitors:
        m = c.monitors["pressure_band"]
        parts.append(f"secondary-pressure band check ({m['band_pa']:g} Pa, delay {m.get('delay_s', 0.2):g} s)")
    exceed = c.metric_settings.get("exceed_threshold")
    tracking = next((x.name for x in c.criteria if x.metric == "tracking_error_max_m" and x.per_stroke
                     and exceed is not None and x.threshold == exceed), None)
    mode_text = dict(get_model(c.model).fault_effects)
    starts = c.test_start_s
    length = {t.name: t.duration_s for t in c.tests}
    ends = {x.name: (starts[x.test] + length[x.test] if x.test else c.duration_s) for x in c.criteria}
    return Context(criterion_end_s=ends, item=str(c.fmea.get("item", c.name)), function=str(c.fmea.get("function", c.description or "")),
                   mission_time_h=c.fmea.get("mission_time_h"), duration_s=c.duration_s, criteria=list(c.criteria),
                   faults=dict(c.faults), monitors=monitors, monitor_text=" + ".join(parts) or "none declared",
                   tracking_criterion=tracking, occurrence=occurrence, detection=detection, ap=ap, mode_text=mode_text)


def mission_probability(rate_per_hour: float, p_effect: float, mission_time_h: float) -> float:
    """P(effect within the mission) = 1 - exp(-lambda p T): a Poisson process of fault arrivals at
    rate lambda, each causing the effect with probability p (thinning), at least one in T hours."""
    return -math.expm1(-rate_per_hour * p_effect * mission_time_h)


def criticality(beta: float, rate_per_hour: float, mission_time_h: float, alpha: float = 1.0) -> float:
    """MIL-STD-1629A (task 102, eq. Cm = beta alpha lambda_p t): failure-mode criticality number."""
    return beta * alpha * rate_per_hour * mission_time_h


def severity_class(s: int | None) -> str:
    if s is None:
        return ""
    return next(label for floor, label in SEVERITY_CLASSES if s >= floor)


def rpn(s: int | None, o: int | None, d: int | None) -> int | None:
    return s * o * d if None not in (s, o, d) else None


def _fmt_p(p: float) -> str:
    if p is None or not math.isfinite(p):
        return ""
    return f"{p:.3g}"


def _fmt_ci(lo: float, hi: float) -> str:
    if lo is None or not (math.isfinite(lo) and math.isfinite(hi)):
        return ""
    return f"[{lo:.3g}, {hi:.3g}]"


def _rating_range(a: int | None, b: int | None) -> str:
    if a is None or b is None:
        return ""
    lo, hi = min(a, b), max(a, b)
    return str(lo) if lo == hi else f"{lo}-{hi}"


def _base_row(ctx: Context, family: str) -> dict:
    fault = ctx.faults.get(family)
    cause = FAMILIES[family].mechanism if family in FAMILIES else family.replace("_", " ")
    if fault is not None:
        sev = fault.severity
        sev_text = (f"{sev.params['low']:g}" if sev.kind == "uniform" and sev.params["low"] == sev.params["high"]
                    else f"{sev.kind} {', '.join(f'{k} {v:g}' for k, v in sev.params.items())}")
        cause += f" (injected: severity {sev_text}, onset {fault.onset.description}"
        cause += f", prior rate {fault.occurrence_per_hour:g}/h)" if fault.occurrence_per_hour is not None else ")"
    row = dict.fromkeys(WORKSHEET_COLUMNS, "")
    row.update(item=ctx.item, function=ctx.function, failure_mode=f"{family}: {ctx.mode_text.get(family, family)}",
               failure_cause=cause, detection_controls=ctx.monitor_text, family=family, criterion="", row_kind="")
    return row


def _violation_times(frame: pd.DataFrame, ctx: Context, names: list[str]) -> np.ndarray:
    """Per variant, the earliest violation time among the criteria in ``names`` that it violates."""
    t = np.full(len(frame), np.inf)
    for name in names:
        vt = ev.violation_time(frame, name, name == ctx.tracking_criterion, ctx.criterion_end_s.get(name, ctx.duration_s))
        t = np.where(ev.violated(frame, name), np.minimum(t, vt), t)
    return t


def rate_effect(frame: pd.DataFrame, ctx: Context, family: str, mask: np.ndarray, names: list[str], alarm_s: np.ndarray) -> dict:
    """Ratings and evidence of ``family`` causing any of the criteria ``names`` (one name: one effect)."""
    crit = {c.name: c for c in ctx.criteria}
    eff = np.zeros(len(frame), dtype=bool)
    for name in names:
        eff |= ev.violated(frame, name)
    n = int(mask.sum())
    k = int((eff & mask).sum())
    p_eff = ev.Proportion(k, n)
    lo, hi = p_eff.interval
    sevs = [crit[x].severity for x in names]
    s = None if any(v is None for v in sevs) else max(sevs)
    fault = ctx.faults.get(family)
    rate = fault.occurrence_per_hour if fault is not None else None
    notes = []
    if rate is None or ctx.mission_time_h is None:
        o = o_lo = o_hi = None
        p_mis = math.nan
        notes.append("O not rated: the campaign gives no " + ("faults." + family + ".occurrence_per_hour" if rate is None
                                                            else "fmea.mission_time_h"))
        cm = cm_lo = cm_hi = math.nan
    else:
        t = float(ctx.mission_time_h)
        p_mis = mission_probability(rate, p_eff.p, t)
        o = ctx.occurrence.rate(p_mis)
        o_lo, o_hi = ctx.occurrence.rate(mission_probability(rate, lo, t)), ctx.occurrence.rate(mission_probability(rate, hi, t))
        cm, cm_lo, cm_hi = criticality(p_eff.p, rate, t), criticality(lo, rate, t), criticality(hi, rate, t)
    hit = eff & mask
    det = ev.detected(alarm_s[hit], _violation_times(frame, ctx, names)[hit])
    p_det = ev.Proportion(int(det.sum()), k)
    d_lo, d_hi = p_det.interval
    d = ctx.detection.rate(p_det.p)
    if not ctx.monitors:
        notes.append("no monitor declared in the campaign")
    if s is None:
        notes.append("S not rated: a criterion has no severity in the campaign")
    ap = ctx.ap.priority(s, o, d) if None not in (s, o, d) else ""
    row = {
        "S": s, "O": o, "D": d, "RPN": rpn(s, o, d), "AP": ap, "AP_check": ctx.ap.check_of(s, o, d) if ap else "",
        "variants": n, "effect_variants": k, "p_effect": _fmt_p(p_eff.p), "p_effect_ci95": _fmt_ci(lo, hi),
        "p_mission": _fmt_p(p_mis), "O_ci95": _rating_range(o_lo, o_hi),
        "detected_variants": int(det.sum()), "p_detect": _fmt_p(p_det.p), "p_detect_ci95": _fmt_ci(d_lo, d_hi),
        "D_ci95": _rating_range(ctx.detection.rate(d_lo), ctx.detection.rate(d_hi)),
        "Cm": _fmt_p(cm), "Cm_ci95": _fmt_ci(cm_lo, cm_hi), "severity_class": severity_class(s), "note": "; ".join(notes),
        # numeric copies for figures and tests
        "_p_effect": p_eff.p, "_ci": (lo, hi), "_p_detect": p_det.p, "_ci_detect": (d_lo, d_hi),
        "_p_mission": p_mis, "_cm": cm, "_cm_ci": (cm_lo, cm_hi),
    }
    return row


def build_worksheet(frame: pd.DataFrame, ctx: Context) -> list[dict]:
    """All worksheet rows (dicts with WORKSHEET_COLUMNS plus ``family``, ``criterion``, ``row_kind``)."""
    fams = ev.families(frame)
    alarm_s = ev.alarm_time(frame, ctx.monitors)
    rows = []
    for family in fams:
        mask, basis, n_numerics = ev.evidence_set(frame, family, fams)
        base = _base_row(ctx, family)
        base["evidence_basis"] = basis
        extra = f"{n_numerics} variants failed numerically, excluded" if n_numerics else ""
        if not mask.any():
            r = dict(base, local_effect="not exercised", system_effect="not exercised", row_kind="not exercised",
                     variants=0, note="not exercised: no variant with this fault" + (f" ({extra})" if extra else ""))
            rows.append(r)
            continue
        effects = [c.name for c in ctx.criteria if (ev.violated(frame, c.name) & mask).any()]
        if not effects:
            r = dict(base, **rate_effect(frame, ctx, family, mask, [c.name for c in ctx.criteria], alarm_s))
            r.update(local_effect="none observed", system_effect="no criterion violated", row_kind="no effect",
                     S=None, RPN=None, AP="", AP_check="", D=None, D_ci95="", severity_class="",
                     note="; ".join(x for x in (f"no effect observed in {int(mask.sum())} variants; the interval bounds P(any effect)",
                                                extra) if x))
            rows.append(r)
            continue
        crit = {c.name: c for c in ctx.criteria}
        for name in effects:
            r = dict(base, **rate_effect(frame, ctx, family, mask, [name], alarm_s))
            r.update(local_effect=f"{name}: {crit[name].text}", system_effect=crit[name].effect, criterion=name, row_kind="effect")
            r["note"] = "; ".join(x for x in (r["note"], extra) if x)
            rows.append(r)
        if len(effects) > 1:
            r = dict(base, **rate_effect(frame, ctx, family, mask, effects, alarm_s))
            r.update(local_effect="any of: " + ", ".join(effects), criterion=ev.ANY_EFFECT, row_kind="all effects",
                     system_effect="worst of: " + "; ".join(crit[x].effect for x in effects))
            r["note"] = "; ".join(x for x in (r["note"], "failure-mode row: worst effect decides S", extra) if x)
            rows.append(r)
    return rows


def worksheet_frame(rows: list[dict]) -> pd.DataFrame:
    """The worksheet as a table (the CSV / Markdown / HTML view)."""
    df = pd.DataFrame([{c: r.get(c, "") for c in WORKSHEET_COLUMNS} for r in rows], columns=WORKSHEET_COLUMNS)
    for c in ("S", "O", "D", "RPN", "variants", "effect_variants", "detected_variants"):
        df[c] = pd.array([None if (isinstance(v, str) or pd.isna(v)) else int(v) for v in df[c]], dtype="Int64")
    return df
