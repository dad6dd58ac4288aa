"""The FMEA worksheet: the AIAG & VDA 2019 DFMEA form, one row per failure chain (cause x effect), rated from
the simulated evidence.

A row is one failure chain: failure cause (FC, a fault family and its mechanism) -> failure mode (FM, what the
actuator does wrong: a criterion of the campaign, in words) -> failure effect (FE, the criterion's ``effect``
at the next higher level). Structure: item (``fmea.item``) / subsystem (the model) / component (the family's
component, ``fmea/tables/fault_components.csv``). Ratings (each a function below, tested against hand
calculations; docs/fmea.md says where each follows its standard and where it adapts it):

* S: the criterion's ``severity``; an "any of" row (several effects of one cause) takes the worst.
* O rates the cause, one O per family: P(the cause occurs within the exposure time) = 1 - exp(-lambda T),
  lambda the family's ``occurrence_per_hour`` (a median, with a lognormal ``occurrence_error_factor``),
  T ``fmea.exposure_time_h`` (or the older ``mission_time_h``). The interval is O at lambda / EF and lambda EF.
* D (DFMEA: detection by the design's own monitors, verified on the simulated bench): P(a credited monitor's
  alarm plus the reaction time ends within the criterion's fault-tolerant time interval after the fault's
  onset | effect). A monitor whose false-alarm rate on healthy variants exceeds ``fmea.false_alarm_limit``
  earns no credit. A criterion without ``ftti_s`` falls back to "alarm at or before the violation".
* RPN = S x O x D (kept for sorting ties); AP from the AP table. Rows sort by AP, then RPN.
* A family whose evidence shows no effect (or that no variant carries) is NOT EXERCISED, NOT RATED: no O 1.
* MIL-STD-1629A criticality: ``criticality_table`` (exclusive modes, each fault counted once at its worst effect).
"""
from __future__ import annotations

import csv
import dataclasses
import io
import math
from dataclasses import dataclass, field
from importlib import resources

import numpy as np
import pandas as pd

from sims.faults import FAMILIES
from sims.parameters import InputError
from sims.models import get_model

from . import evidence as ev
from .ratings import ActionPriorityTable, RatingTable

# MIL-STD-1629A severity classes from the 1-10 severity scale (this project's mapping).
SEVERITY_CLASSES = ((9, "I catastrophic"), (7, "II critical"), (4, "III marginal"), (1, "IV minor"))
NOT_RATED = "NOT EXERCISED, NOT RATED"
DEFAULT_FALSE_ALARM_LIMIT = 0.01
# The two-sided 90 % band of a lognormal rate with error factor EF (EF = 95th / 50th percentile) is [lambda/EF, lambda EF].
EXPOSURE_NAMES = {"design_life": "design life", "proof_test_interval": "proof-test interval"}
AP_ORDER = {"H": 0, "M": 1, "L": 2}

# Human names of the metrics for the form (the identifier stays in the row's note).
METRIC_NAMES = {
    "tracking_error_max_m": "largest tracking error", "tracking_error_rms_m": "RMS tracking error",
    "rise_time_s": "rise time", "settling_time_s": "settling time", "overshoot_pct": "overshoot",
    "steady_state_error_m": "steady-state position error", "trip_closure_time_s": "closure time after a trip",
    "limit_cycle_reversals": "hunting (velocity reversals while holding)", "final_position_m": "final position",
    "trip_flow_closure_time_s": "flow cut-off time after a trip", "final_measured_position_m": "final measured position",
}

FORM_COLUMNS = [
    "row_key", "item", "subsystem", "component", "function", "failure_effect", "failure_mode", "failure_cause",
    "prevention_controls", "detection_controls", "S", "O", "D", "AP", "RPN",
    "recommended_action", "responsibility", "target_date", "status", "action_taken", "completion_date",
    "revised_S", "revised_O", "revised_D", "revised_AP",
]
EVIDENCE_COLUMNS = [
    "family", "criterion", "row_kind", "cause_detail", "evidence_basis", "variants", "effect_variants", "p_effect", "p_effect_ci95",
    "lambda_per_h", "lambda_error_factor", "lambda_source", "exposure_h", "p_cause", "O_range",
    "detected_variants", "p_detect", "p_detect_ci95", "D_ci95", "detection_rule", "severity_class", "S_note", "AP_check",
    "severities_that_matter", "note",
]
WORKSHEET_COLUMNS = FORM_COLUMNS + EVIDENCE_COLUMNS


def _component_table() -> dict:
    text = (resources.files("fmea") / "tables" / "fault_components.csv").read_text()
    body = "\n".join(ln for ln in text.splitlines() if ln.strip() and not ln.startswith("#"))
    return {r["family"]: r["component"] for r in csv.DictReader(io.StringIO(body))}


COMPONENTS = _component_table()


@dataclass(frozen=True)
class Function:
    """A function of the item (``fmea.function``: ``text [criterion, ...]; text [...]``) and the criteria judging it."""

    text: str
    criteria: tuple


def parse_functions(text: str, criteria: list[str]) -> list[Function]:
    """Functions of ``fmea.function``, separated by ';', each with its criteria in brackets at its end.

    A text with no brackets at all and one function: every criterion judges it (the older campaigns).
    A function with no bracket list, or naming an unknown criterion, is judged by none (it is flagged)."""
    parts = [p.strip() for p in (text or "").split(";") if p.strip()]
    if not parts:
        return []
    if "[" not in text and len(parts) == 1:
        return [Function(parts[0], tuple(criteria))]
    out = []
    for p in parts:
        if p.endswith("]") and "[" in p:
            head, _, names = p[:-1].rpartition("[")
            named = tuple(n.strip() for n in names.split(",") if n.strip() in criteria)
            out.append(Function(head.strip(), named))
        else:
            out.append(Function(p, ()))
    return out


@dataclass
class Context:
    """Everything the ratings need besides the results: campaign facts and the three tables."""

    item: str
    function: str
    model: str
    exposure_time_h: float | None
    exposure_name: str  # "design life", "proof-test interval", or "mission time" (the older key)
    duration_s: float
    criteria: list  # sims.campaign.schema.Criterion
    faults: dict  # family -> sims.campaign.schema.Fault
    monitors: list[str]
    monitor_text: dict  # monitor -> its description
    tracking_criterion: str | None  # the criterion whose first exceedance time the kernel records
    occurrence: RatingTable
    detection: RatingTable
    ap: ActionPriorityTable
    false_alarm_limit: float = DEFAULT_FALSE_ALARM_LIMIT
    team: str = ""
    date: str = ""
    revision: str = ""
    functions: list = field(default_factory=list)  # Function
    mode_text: dict = field(default_factory=dict)  # family -> model's description
    metric_units: dict = field(default_factory=dict)
    tests: list = field(default_factory=list)  # (test name, profile) in programme order; ("", profile) for one profile
    test_models: dict = field(default_factory=dict)  # test name -> (model it runs, the fault families that model has)
    # criterion -> when a whole-test criterion counts as violated: the end of its test on the programme's clock
    criterion_end_s: dict = field(default_factory=dict)
    # programme test -> the monitors it declares (a criterion's FTTI detection reads its own test's alarms)
    test_monitors: dict = field(default_factory=dict)
    credited: list = field(default_factory=list)  # monitors that pass the false-alarm gate (set by build_worksheet)
    false_alarm: dict = field(default_factory=dict)  # monitor -> ev.Proportion on healthy variants


def criteria_with_consequence_severity(criteria: list, table) -> list:
    """The criteria with ``severity: consequence`` given their S from the consequence table (issue 17; the
    table's rule: ratings.SeverityTable.severity_of) and its row as their ``severity_source``. A criterion the
    table has no row for is an error naming it: a severity nobody derived must not be guessed."""
    out = []
    for x in criteria:
        if getattr(x, "severity_source", "typed in") == "consequence":
            found = table.severity_of(x) if table is not None else None
            if found is None:
                raise InputError(f"criterion {x.name}: severity: consequence, but the consequence table "
                                 f"{getattr(table, 'source', '(none)')} has no row for {x.metric} {x.op} beyond its threshold")
            x = dataclasses.replace(x, severity=found[0], severity_source=found[1])
        out.append(x)
    return out


def context_from_campaign(c, occurrence: RatingTable, detection: RatingTable, ap: ActionPriorityTable,
                          severity_table=None) -> Context:
    """A Context from a parsed ``sims.campaign.schema.Campaign`` (``severity_table``: the consequence
    severity table for criteria with ``severity: consequence``)."""
    monitors = [m for m in ev.MONITOR_COLUMNS if m in c.monitors]
    text = {}
    if "position_deviation" in c.monitors:
        m = c.monitors["position_deviation"]
        text["position_deviation"] = f"position-deviation alarm (band {m['band']}, delay {m.get('delay_s', 0.2):g} s)"
    if "pressure_band" in c.monitors:
        m = c.monitors["pressure_band"]
        text["pressure_band"] = f"secondary-pressure band check ({m['band_pa']:g} Pa, delay {m.get('delay_s', 0.2):g} s)"
    exceed = c.metric_settings.get("exceed_threshold")
    tracking = next((x.name for x in c.criteria if x.metric == "tracking_error_max_m" and x.per_stroke
                     and exceed is not None and x.threshold == exceed), None)
    model = get_model(c.model)
    starts = c.test_start_s
    length = {t.name: t.duration_s for t in c.tests}
    ends = {x.name: (starts[x.test] + length[x.test] if x.test else c.duration_s) for x in c.criteria}
    f = c.fmea
    if "exposure_time_h" in f:
        exposure, name = f["exposure_time_h"], EXPOSURE_NAMES.get(f.get("exposure", ""), "exposure time (not named)")
    else:
        exposure, name = f.get("mission_time_h"), "mission time"
    return Context(item=str(f.get("item", c.name)), function=str(f.get("function", c.description or "")), model=c.model,
                   exposure_time_h=exposure, exposure_name=name, duration_s=c.duration_s,
                   criteria=criteria_with_consequence_severity(list(c.criteria), severity_table),
                   faults=dict(c.faults), monitors=monitors, monitor_text=text, tracking_criterion=tracking,
                   occurrence=occurrence, detection=detection, ap=ap,
                   false_alarm_limit=float(f.get("false_alarm_limit", DEFAULT_FALSE_ALARM_LIMIT)),
                   team=f.get("team", ""), date=f.get("date", ""), revision=f.get("revision", ""),
                   functions=parse_functions(str(f.get("function", c.description or "")), [x.name for x in c.criteria]),
                   mode_text=dict(model.fault_effects), metric_units={m[0]: m[1] for m in model.metrics},
                   tests=[(t.name, t.profile) for t in c.tests], criterion_end_s=ends,
                   test_models={t.name: (t.model or c.model, get_model(t.model or c.model).fault_families) for t in c.tests},
                   test_monitors={t.name: [m for m in ev.MONITOR_COLUMNS if m in t.monitors] for t in c.tests if t.name})


def cause_probability(rate_per_hour: float, exposure_h: float) -> float:
    """P(the cause occurs at least once within the exposure time) = 1 - exp(-lambda T) (constant rate)."""
    return -math.expm1(-rate_per_hour * exposure_h)


def rate_band(rate_per_hour: float, error_factor: float | None) -> tuple[float, float]:
    """The 90 % band of a lognormal rate whose median is ``rate_per_hour``: [lambda / EF, lambda EF]."""
    ef = error_factor or 1.0
    return rate_per_hour / ef, rate_per_hour * ef


def mission_probability(rate_per_hour: float, p_effect: float, mission_time_h: float) -> float:
    """P(effect within the exposure) = 1 - exp(-lambda p T): fault arrivals at rate lambda, each causing the
    effect with probability p (thinning). Used for the criticality's check, not for O (O rates the cause)."""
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


def fmt_p(p: float) -> str:
    if p is None or not math.isfinite(p):
        return ""
    return f"{p:.3g}"


def fmt_ci(lo: float, hi: float) -> str:
    if lo is None or not (math.isfinite(lo) and math.isfinite(hi)):
        return ""
    return f"[{fmt_p(lo)}, {fmt_p(hi)}]"


def _rating_range(a: int | None, b: int | None) -> str:
    if a is None or b is None:
        return ""
    lo, hi = min(a, b), max(a, b)
    return str(lo) if lo == hi else f"{lo}-{hi}"


def failure_mode_text(criterion, ctx: Context) -> str:
    """The criterion in words: what the actuator does wrong (human metric name; identifier in the note)."""
    name = METRIC_NAMES.get(criterion.metric, criterion.metric.replace("_", " "))
    rule = criterion.text.replace(criterion.metric, name)
    unit = ctx.metric_units.get(criterion.metric, "")
    if not criterion.per_stroke and unit not in ("", "1"):
        rule += f" {unit}"
    on = f" on test {criterion.test}" if criterion.test else ""
    return f"{rule}{on}"


def functions_of(ctx: Context, criteria: list[str]) -> str:
    """The functions any of ``criteria`` judges (all declared functions for a row no criterion names)."""
    judged = [f.text for f in ctx.functions if any(c in f.criteria for c in criteria)]
    return "; ".join(judged or [f.text for f in ctx.functions])


def cause_occurrence(ctx: Context, family: str) -> dict:
    """O of the cause (one per family): the point rating at the median rate, the range over the rate's band."""
    fault = ctx.faults.get(family)
    rate = fault.occurrence_per_hour if fault is not None else None
    if rate is None or ctx.exposure_time_h is None:
        missing = f"faults.{family}.occurrence_per_hour" if rate is None else "fmea.exposure_time_h"
        return {"O": None, "O_range": "", "p_cause": math.nan, "rate": rate, "note": f"O not rated: the campaign gives no {missing}"}
    t = float(ctx.exposure_time_h)
    low, high = rate_band(rate, fault.occurrence_error_factor)
    p = cause_probability(rate, t)
    o_lo, o_hi = ctx.occurrence.rate(cause_probability(low, t)), ctx.occurrence.rate(cause_probability(high, t))
    note = "" if fault.occurrence_error_factor else "no occurrence_error_factor: the rate's uncertainty is not carried"
    return {"O": ctx.occurrence.rate(p), "O_range": _rating_range(o_lo, o_hi), "p_cause": p, "rate": rate, "note": note,
            "rate_band": (low, high)}


def pair_occurrence(ctx: Context, a: str, b: str) -> dict:
    """O of the cause "a + b": both causes occur within the exposure time, independently: P = P_a P_b, each
    1 - exp(-lambda T); the range takes both rates at the same end of their bands."""
    one, two = cause_occurrence(ctx, a), cause_occurrence(ctx, b)
    if one["O"] is None or two["O"] is None:
        return {**(one if one["O"] is None else two), "p_cause": math.nan}
    t = float(ctx.exposure_time_h)
    ends = [cause_probability(x, t) * cause_probability(y, t) for x, y in zip(one["rate_band"], two["rate_band"])]
    p = one["p_cause"] * two["p_cause"]
    notes = "; ".join(x for x in (one["note"] and f"{a}: {one['note']}", two["note"] and f"{b}: {two['note']}") if x)
    return {"O": ctx.occurrence.rate(p), "O_range": _rating_range(*(ctx.occurrence.rate(e) for e in ends)), "p_cause": p,
            "rate": None, "note": notes}


def interaction_candidates(frame: pd.DataFrame, ctx: Context, fams: list[str]) -> list[dict]:
    """Pairs of co-present faults whose joint effect probability differs from the single-fault prediction.

    For each pair (a, b) and criterion: the variants with exactly a and b present (status ok) give the joint
    proportion with its Wilson interval; the prediction for independent causes is 1 - (1 - p_a)(1 - p_b) with p from
    each family's single-fault evidence, its interval from the Wilson bounds of p_a and p_b (the expression rises in
    both). A pair differs when the two intervals do not overlap; a family without single-fault variants has no
    prediction and its pairs are not judged."""
    present = ev.present_matrix(frame, fams)
    ok = ev.ok_mask(frame)
    two = present.sum(axis=1) == 2
    single = {}
    for f in fams:
        mask, basis, _ = ev.evidence_set(frame, f, fams)
        if basis == ev.SINGLE and mask.any():
            single[f] = mask
    out = []
    for i, a in enumerate(fams):
        for j in range(i + 1, len(fams)):
            b = fams[j]
            mask = two & present[:, i] & present[:, j] & ok
            if a not in single or b not in single or not mask.any():
                continue
            for c in ctx.criteria:
                hit = ev.violated(frame, c.name)
                pa, pb = (ev.Proportion(int((hit & single[f]).sum()), int(single[f].sum())) for f in (a, b))
                joint = ev.Proportion(int((hit & mask).sum()), int(mask.sum()))
                (a_lo, a_hi), (b_lo, b_hi) = pa.interval, pb.interval
                pred = 1 - (1 - pa.p) * (1 - pb.p)
                pred_lo, pred_hi = 1 - (1 - a_lo) * (1 - b_lo), 1 - (1 - a_hi) * (1 - b_hi)
                j_lo, j_hi = joint.interval
                if j_lo > pred_hi or j_hi < pred_lo:
                    out.append({"a": a, "b": b, "criterion": c.name, "mask": mask, "joint": joint,
                                "prediction": (pred, pred_lo, pred_hi),
                                "kind": "synergistic" if j_lo > pred_hi else "antagonistic"})
    return out


def monitor_credit(frame: pd.DataFrame, ctx: Context, fams: list[str]) -> None:
    """The false-alarm gate: each declared monitor's rate on healthy variants; over the limit, no D credit."""
    ctx.false_alarm = {m: ev.false_alarms(frame, fams, m) for m in ctx.monitors}
    ctx.credited = [m for m in ctx.monitors if not ctx.false_alarm[m].n or ctx.false_alarm[m].p <= ctx.false_alarm_limit]


MONITOR_NAMES = {"position_deviation": "position-deviation alarm", "pressure_band": "secondary-pressure band check"}


def detection_controls_text(ctx: Context, brief: bool = False) -> str:
    """The monitors with their false-alarm rates and credit; ``brief``: the form's cell (settings in the header)."""
    if not ctx.monitors:
        return "none declared"
    parts = []
    for m in ctx.monitors:
        fa = ctx.false_alarm.get(m)
        measured = fa is not None and fa.n
        rate = f"false alarms {fa.k}/{fa.n}" if measured else "false alarms not measured (no healthy variant)"
        credit = "" if m in ctx.credited else f", NO CREDIT (above the {ctx.false_alarm_limit:g} limit)"
        if brief:
            parts.append(MONITOR_NAMES.get(m, m) + ("" if m in ctx.credited else f" (NO CREDIT: {rate})"))
        else:
            parts.append(f"{ctx.monitor_text.get(m, m)} [{rate}{credit}]")
    return " + ".join(parts)


def detected_variants(frame: pd.DataFrame, ctx: Context, names: list[str], onset_s: np.ndarray, alarm_s: np.ndarray) -> tuple:
    """(per-variant detected, rule text): detected for every criterion in ``names`` the variant violates."""
    crit = {c.name: c for c in ctx.criteria}
    det = np.ones(len(frame), dtype=bool)
    rules = []
    for name in names:
        c = crit[name]
        hit = ev.violated(frame, name)
        if c.ftti_s is not None:
            # onsets are on each test's own clock: a programme's criterion reads its own test's alarms
            alarm = alarm_s if not c.test else ev.alarm_time_in_test(
                frame, c.test, [m for m in ctx.test_monitors.get(c.test, []) if m in ctx.credited])
            ok = ev.detected_within_ftti(alarm, c.reaction_s, onset_s, c.ftti_s)
            rules.append(f"{name}: alarm + reaction {c.reaction_s:g} s within FTTI {c.ftti_s:g} s of the onset")
        else:
            vt = ev.violation_time(frame, name, name == ctx.tracking_criterion, ctx.criterion_end_s.get(name, ctx.duration_s))
            ok = ev.detected(alarm_s, vt)
            rules.append(f"{name}: no FTTI stated, alarm at or before the violation")
        det &= ~hit | ok
    return det, "; ".join(rules)


def severities_that_matter(frame: pd.DataFrame, family: str, mask: np.ndarray, effect: np.ndarray) -> str:
    """Which fault severities cause the effect, from the evidence variants (the fragility curve's edges, exactly):
    the lowest severity with the effect and the highest without it. P(effect | fault) averages over the campaign's
    severity distribution; this says where in it the effect lives."""
    column = f"fault_{family}_severity"
    if column not in frame.columns or not mask.any():
        return ""
    sev = frame[column].to_numpy(dtype=float)
    hit, miss = sev[mask & effect], sev[mask & ~effect]
    if not len(hit):
        return ""
    if not len(miss):
        return f"every severity tried ({sev[mask].min():.2f}-{sev[mask].max():.2f})"
    lowest, highest = hit.min(), miss.max()
    if highest < lowest:
        return f"from severity {lowest:.2f} on (none of {int(mask.sum())} below it, every one above {highest:.2f})"
    return f"effect seen from severity {lowest:.2f}; variants without it up to {highest:.2f} (fragility figure)"


def rate_effect(frame: pd.DataFrame, ctx: Context, family: str, mask: np.ndarray, names: list[str], alarm_s: np.ndarray,
                onset_s: np.ndarray, occurrence: dict | None = None) -> dict:
    """Ratings and evidence of ``family`` causing any of the criteria ``names`` (one name: one effect).
    ``alarm_s``: the credited monitors' first alarm (``ev.alarm_time``); ``onset_s``: ``ev.onset_time``;
    ``occurrence``: O of another cause than the family alone (an interaction's pair, ``pair_occurrence``)."""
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
    occ = occurrence or cause_occurrence(ctx, family)
    notes = [occ["note"]] if occ["note"] else []
    o = occ["O"]
    hit = eff & mask
    det_all, rule = detected_variants(frame, ctx, names, onset_s, alarm_s)
    det = det_all[hit]
    p_det = ev.Proportion(int(det.sum()), k)
    d_lo, d_hi = p_det.interval
    d = ctx.detection.rate(p_det.p)
    if not ctx.monitors:
        notes.append("no monitor declared in the campaign")
    elif not ctx.credited:
        notes.append("no monitor passes the false-alarm gate: D from no detection")
    if s is None:
        notes.append("S not rated: a criterion has no severity in the campaign")
    ap = ctx.ap.priority(s, o, d) if None not in (s, o, d) else ""
    fault = ctx.faults.get(family)
    return {
        "S": s, "O": o, "D": d, "RPN": rpn(s, o, d), "AP": ap, "AP_check": ctx.ap.check_of(s, o, d) if ap else "",
        "variants": n, "effect_variants": k, "p_effect": fmt_p(p_eff.p), "p_effect_ci95": fmt_ci(lo, hi),
        "lambda_per_h": fmt_p(occ["rate"]) if occ["rate"] is not None else "",
        "lambda_error_factor": fmt_p(fault.occurrence_error_factor) if fault is not None and fault.occurrence_error_factor else "",
        "lambda_source": (fault.occurrence_source or "not stated") if fault is not None else "",
        "exposure_h": fmt_p(ctx.exposure_time_h) if ctx.exposure_time_h is not None else "",
        "p_cause": fmt_p(occ["p_cause"]), "O_range": occ["O_range"],
        "detected_variants": int(det.sum()), "p_detect": fmt_p(p_det.p), "p_detect_ci95": fmt_ci(d_lo, d_hi),
        "D_ci95": _rating_range(ctx.detection.rate(d_lo), ctx.detection.rate(d_hi)), "detection_rule": rule,
        "severity_class": severity_class(s), "note": "; ".join(notes),
        "S_note": "; ".join(f"{x}: {getattr(crit[x], 'severity_source', 'typed in')}" for x in names),
        "severities_that_matter": severities_that_matter(frame, family, mask, eff),
        # numeric copies for figures and tests
        "_p_effect": p_eff.p, "_ci": (lo, hi), "_p_detect": p_det.p, "_ci_detect": (d_lo, d_hi), "_p_cause": occ["p_cause"],
    }


def subsystem_of(ctx: Context, family: str) -> str:
    """The structure level of a cause: the actuator, or, in a plant model that embeds the actuator (st_turbine),
    the actuator when the embedded model has the fault and the plant when only the plant does (the ESV)."""
    try:
        embedded = [get_model(m) for m in get_model(ctx.model).embeds]
    except InputError:  # a hand-built context naming no registered model
        embedded = []
    if not embedded:
        return f"actuator (model {ctx.model})"
    inside = next((m.name for m in embedded if family in m.fault_families), None)
    return f"actuator (model {inside} in {ctx.model})" if inside else f"plant (model {ctx.model})"


def _base_row(ctx: Context, family: str) -> dict:
    fault = ctx.faults.get(family)
    cause = f"{family}: " + (FAMILIES[family].mechanism if family in FAMILIES else family.replace("_", " "))
    detail = f"in this model: {ctx.mode_text[family]}" if family in ctx.mode_text else ""
    if fault is not None:
        sev = fault.severity
        sev_text = (f"{sev.params['low']:g}" if sev.kind == "uniform" and sev.params["low"] == sev.params["high"]
                    else f"{sev.kind} {', '.join(f'{k} {v:g}' for k, v in sev.params.items())}")
        detail += f" (injected: severity {sev_text}, onset {fault.onset.description})"
    row = dict.fromkeys(WORKSHEET_COLUMNS, "")
    row.update(item=ctx.item, subsystem=subsystem_of(ctx, family), component=COMPONENTS.get(family, "not mapped"),
               function=functions_of(ctx, []), failure_cause=cause, cause_detail=detail.strip(), family=family, criterion="", row_kind="",
               prevention_controls="none stated (O credits no prevention)",
               detection_controls=detection_controls_text(ctx, brief=True))
    return row


def _key(family: str, criterion: str) -> str:
    return f"{family}/{criterion or 'none'}"


def build_worksheet(frame: pd.DataFrame, ctx: Context) -> list[dict]:
    """All worksheet rows (dicts with WORKSHEET_COLUMNS), sorted by AP, then RPN."""
    fams = ev.families(frame)
    monitor_credit(frame, ctx, fams)
    alarm_s = ev.alarm_time(frame, ctx.credited)
    onset_s = ev.onset_time(frame, fams)
    crit = {c.name: c for c in ctx.criteria}
    rows = []
    for family in fams:
        mask, basis, n_numerics = ev.evidence_set(frame, family, fams)
        base = _base_row(ctx, family)
        base["evidence_basis"] = basis
        extra = f"{n_numerics} variants failed numerically, excluded" if n_numerics else ""
        effects = [c.name for c in ctx.criteria if (ev.violated(frame, c.name) & mask).any()] if mask.any() else []
        if not effects:
            r = dict(base)
            if mask.any():
                r.update(rate_effect(frame, ctx, family, mask, [c.name for c in ctx.criteria], alarm_s, onset_s))
                why = (f"no effect in {int(mask.sum())} variants: no test with a criterion exercised this cause "
                       f"(the interval bounds P(any effect))")
            else:
                r["variants"] = 0
                why = "no variant carries this fault"
            r.update(row_key=_key(family, ""), failure_effect=NOT_RATED, failure_mode=NOT_RATED, row_kind="not exercised",
                     S=None, O=None, O_range="", D=None, RPN=None, AP="", AP_check="", D_ci95="", p_detect="", p_detect_ci95="",
                     severity_class="", detection_rule="", S_note="",
                     note="; ".join(x for x in (f"{NOT_RATED}: {why}", extra) if x))
            rows.append(r)
            continue
        for name in effects:
            r = dict(base, **rate_effect(frame, ctx, family, mask, [name], alarm_s, onset_s))
            c = crit[name]
            r.update(row_key=_key(family, name), failure_effect=c.effect, failure_mode=failure_mode_text(c, ctx),
                     function=functions_of(ctx, [name]), criterion=name, row_kind="effect")
            r["note"] = "; ".join(x for x in (f"criterion {name}: metric {c.metric}", r["note"], extra) if x)
            rows.append(r)
        if len(effects) > 1:
            r = dict(base, **rate_effect(frame, ctx, family, mask, effects, alarm_s, onset_s))
            r.update(row_key=_key(family, ev.ANY_EFFECT), failure_mode="any of: " + ", ".join(effects),
                     function=functions_of(ctx, effects),
                     criterion=ev.ANY_EFFECT, row_kind="all effects",
                     failure_effect="worst of: " + "; ".join(crit[x].effect for x in effects))
            r["note"] = "; ".join(x for x in (r["note"], "failure-chain row of the cause: the worst effect decides S", extra) if x)
            rows.append(r)
    rows += interaction_rows(frame, ctx, fams, alarm_s, onset_s)
    return sort_rows(rows)


def interaction_rows(frame: pd.DataFrame, ctx: Context, fams: list[str], alarm_s: np.ndarray, onset_s: np.ndarray) -> list[dict]:
    """A worksheet row (row_kind "interaction", cause "a + b") per pair and criterion ``interaction_candidates`` finds,
    rated like a single cause's row: S of the criterion, O of both causes occurring, D on the pair's effect variants."""
    crit = {c.name: c for c in ctx.criteria}
    rows = []
    for x in interaction_candidates(frame, ctx, fams):
        a, b, name = x["a"], x["b"], x["criterion"]
        c = crit[name]
        base = _base_row(ctx, a)
        r = dict(base, **rate_effect(frame, ctx, a, x["mask"], [name], alarm_s, onset_s, pair_occurrence(ctx, a, b)))
        pred, lo, hi = x["prediction"]
        j_lo, j_hi = x["joint"].interval
        r.update(row_key=f"{a}+{b}/{name}", family=f"{a}+{b}", criterion=name, row_kind="interaction",
                 component=" + ".join(COMPONENTS.get(f, "not mapped") for f in (a, b)),
                 failure_cause=f"{a} + {b}: " + " + ".join(FAMILIES[f].mechanism if f in FAMILIES else f for f in (a, b)),
                 cause_detail="", failure_effect=c.effect, failure_mode=failure_mode_text(c, ctx), function=functions_of(ctx, [name]),
                 evidence_basis="variants with exactly these two faults present",
                 lambda_per_h="; ".join(fmt_p(ctx.faults[f].occurrence_per_hour) if f in ctx.faults and
                                        ctx.faults[f].occurrence_per_hour is not None else "" for f in (a, b)),
                 lambda_error_factor="", lambda_source="both causes' rates (O: both occur within the exposure)")
        r["note"] = "; ".join(v for v in (
            f"interaction ({x['kind']}): joint P {x['joint'].k}/{x['joint'].n} {fmt_ci(j_lo, j_hi)} against the "
            f"single-fault prediction 1 - (1 - p_a)(1 - p_b) = {fmt_p(pred)} {fmt_ci(lo, hi)}",
            f"criterion {name}: metric {c.metric}", r["note"]) if v)
        rows.append(r)
    return rows


def sort_rows(rows: list[dict]) -> list[dict]:
    """By AP (H, M, L, not rated), then RPN (largest first), then the row key (a stable order)."""
    return sorted(rows, key=lambda r: (AP_ORDER.get(r.get("AP") or "", 3), -(r.get("RPN") or 0), r.get("row_key", "")))


def criticality_table(frame: pd.DataFrame, ctx: Context) -> pd.DataFrame:
    """MIL-STD-1629A, exclusive modes: per family, its evidence variants classed once by their worst effect.

    The item is the actuator: lambda_p = sum of the families' rates, alpha_f = lambda_f / lambda_p (the alphas
    sum to 1), beta_f,c = P(the worst effect is of class c | fault f); Cm = beta alpha lambda_p t, and
    Cr(c) = sum over f. Since each evidence variant falls in at most one class, sum_c Cr <= lambda_p t.
    The interval takes beta's Wilson bounds times the rate's [lambda / EF, lambda EF] band (a bound, not a joint
    95 % interval)."""
    fams = ev.families(frame)
    rated = {f: ctx.faults[f].occurrence_per_hour for f in fams
             if f in ctx.faults and ctx.faults[f].occurrence_per_hour is not None}
    out = []
    cols = ["family", "class", "alpha", "lambda_p", "beta", "k", "n", "cm", "lo", "hi"]
    if ctx.exposure_time_h is None or not rated:
        return pd.DataFrame(out, columns=cols)
    t = float(ctx.exposure_time_h)
    lam_item = sum(rated.values())
    worst = np.zeros(len(frame), dtype=int)  # each variant's worst effect: the one class it counts in
    for c in ctx.criteria:
        if c.severity is not None:
            worst = np.where(ev.violated(frame, c.name), np.maximum(worst, c.severity), worst)
    classes = np.array([severity_class(int(s)) if s else "" for s in worst])
    for family, lam in rated.items():
        mask, _basis, _ = ev.evidence_set(frame, family, fams)
        n = int(mask.sum())
        if not n:
            continue
        alpha = lam / lam_item if lam_item > 0 else 0.0
        low, high = rate_band(lam, ctx.faults[family].occurrence_error_factor)
        for cls in (label for _f, label in SEVERITY_CLASSES):
            p = ev.Proportion(int((mask & (classes == cls)).sum()), n)
            if p.k == 0:
                continue
            b_lo, b_hi = p.interval
            out.append({"family": family, "class": cls, "alpha": alpha, "lambda_p": lam_item, "beta": p.p, "k": p.k, "n": n,
                        "cm": criticality(p.p, lam_item, t, alpha), "lo": b_lo * low * t, "hi": b_hi * high * t})
    return pd.DataFrame(out, columns=cols)


def coverage_matrix(frame: pd.DataFrame, ctx: Context) -> pd.DataFrame:
    """Fault family x test: variants with the family present (status ok), and the fraction of them that violate a
    criterion of that test. A family no test trips is not exercised by the programme."""
    fams = ev.families(frame)
    ok = ev.ok_mask(frame)
    rows = []
    for family in fams:
        present = frame[f"fault_{family}_present"].to_numpy(dtype=bool) & ok
        row = {"family": family, "variants with the fault": int(present.sum())}
        for test, profile in ctx.tests:
            names = [c.name for c in ctx.criteria if c.test == test]
            label = f"{test or profile}: P(effect)"
            test_model, modelled = getattr(ctx, "test_models", {}).get(test, ("", fams))
            if family not in modelled:  # the test benches a model without this fault (the actuator out of its plant)
                row[label] = f"not modelled ({test_model})"
                continue
            if not names:
                row[label] = "no criterion"
                continue
            hit = np.zeros(len(frame), dtype=bool)
            for name in names:
                hit |= ev.violated(frame, name)
            p = ev.Proportion(int((hit & present).sum()), int(present.sum()))
            row[label] = fmt_p(p.p) if p.n else "not run"
        rows.append(row)
    return pd.DataFrame(rows)


def untested_functions(ctx: Context) -> list[str]:
    """Declared functions that no criterion judges (a function the bench never checks)."""
    return [f.text for f in ctx.functions if not f.criteria]


def worksheet_frame(rows: list[dict]) -> pd.DataFrame:
    """The worksheet as a table (the CSV / Markdown / HTML view)."""
    df = pd.DataFrame([{c: r.get(c, "") for c in WORKSHEET_COLUMNS} for r in rows], columns=WORKSHEET_COLUMNS)
    for c in ("S", "O", "D", "RPN", "variants", "effect_variants", "detected_variants",
              "revised_S", "revised_O", "revised_D"):
        df[c] = pd.array([None if (isinstance(v, str) or v is None or pd.isna(v)) else int(v) for v in df[c]], dtype="Int64")
    return df
