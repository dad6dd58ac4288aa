"""FMEDA of the safety function (IEC 61508-2:2010 Annex C; PFDavg by IEC 61508-6:2010 B.3.2.2): each fault family's
rate split into safe / dangerous and detected / undetected by the simulated evidence, with DC, SFF, PFDavg and the
SIL band it falls in (IEC 61508-1 Table 2, low demand).

The campaign names the function (``fmea.safety_function``, validated by ``sims.campaign.schema``)::

    safety_function: {name: trip and overspeed protection, criteria: [slow_trip], safe_criteria: [spurious_trip],
                      diagnostics: [position_deviation, partial_stroke], proof_test_interval_h: 8760, mttr_h: 8, mrt_h: 8}

Each single-fault evidence variant of a family (``evidence.evidence_set``, as the worksheet uses) is classed once:

* dangerous (D): it violates a criterion of ``criteria`` (the safety function fails on demand);
* safe (S): not dangerous, and it violates a criterion of ``safe_criteria`` (it fails to the safe state, e.g. a
  spurious closure);
* no effect (NE): neither. IEC 61508:2010 introduced the no-effect failure and does not count it in the SFF (under
  the first edition such failures were commonly counted safe, which inflated the SFF): here it is left out of
  lambda_S, of the SFF and of the PFDavg, and shown in its own column.

and a dangerous variant is detected (DD) when, for every dangerous criterion it violates, a diagnostic catches it:

* a monitor of ``diagnostics`` that passes the false-alarm gate alarms within that criterion's FTTI after the
  fault's onset (the worksheet's rule, ``evidence.detected_within_ftti``), in any test that declares the monitor;
  a dangerous criterion without ``ftti_s`` gets no monitor credit (a detection with no time limit is no safety
  credit), or
* a criterion of a diagnostic test of the programme (``diagnostics`` naming a test, e.g. a partial-stroke test) is
  violated: that test's failing verdict is the detection.

A safe variant is detected (SD) when a credited diagnostic monitor alarms at or after the onset or a diagnostic test
fails (no time limit: it does not change SFF or PFDavg). lambda_xx = lambda_f k_xx / n over the family's n evidence
variants; the bound of each is the Wilson bound of k_xx / n times the rate band [lambda / EF, lambda EF] (a bound,
not a joint 95 % interval), and DC, SFF and PFDavg bounds take the ends that make each smallest and largest.

A family that the tests judging the function's criteria do not model (the ESV's failure when the function is the
control valve's trip closure benched on the actuator alone) is not in the function's hardware and is left out,
named in a note. A family they model but with no evidence variant cannot be split: its whole rate counts as
dangerous undetected ("assumed, not exercised"), the conservative side. A family they model that never violates a
criterion of the function is no-effect, with the Wilson bound of 0 of n on its dangerous share: the function's own
test ran with the fault and the function held (free air on the trip test). A hand-built Context that does not say
which model a test runs falls back to the worksheet's NOT EXERCISED (no effect on any criterion) as assumed DU. A family
without a rate (``occurrence_per_hour``) is listed and left out of the sums; the summary says so.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import evidence as ev
from .rare_rows import only_present_mask, only_present_probability, weighted_estimate
from .worksheet import fmt_ci, fmt_p, rate_band

CLASSES = ("DD", "DU", "SD", "SU", "NE")
# IEC 61508-1:2010 Table 2, low demand mode: PFDavg bands (lower edge inclusive) and their SIL.
SIL_BANDS_LOW_DEMAND = ((1e-5, 1e-4, "SIL 4"), (1e-4, 1e-3, "SIL 3"), (1e-3, 1e-2, "SIL 2"), (1e-2, 1e-1, "SIL 1"))
ASSUMED_DU = "not exercised: whole rate counted DU"  # no criterion violated, or no variant (module docstring)


@dataclass(frozen=True)
class SafetyFunction:
    name: str
    criteria: tuple  # dangerous: violating one means the function fails on demand
    safe_criteria: tuple  # violating one (and no dangerous one) is a failure to the safe state
    diagnostics: tuple  # monitor names and programme test names
    proof_test_interval_h: float  # T1
    mttr_h: float  # mean time to restore after a detected failure
    mrt_h: float  # mean repair time after a failure found by the proof test


def safety_function_from(fmea: dict) -> SafetyFunction | None:
    spec = fmea.get("safety_function")
    if not spec:
        return None
    return SafetyFunction(spec["name"], tuple(spec["criteria"]), tuple(spec.get("safe_criteria", ())),
                          tuple(spec["diagnostics"]), float(spec["proof_test_interval_h"]), float(spec["mttr_h"]),
                          float(spec["mrt_h"]))


def sil_band(pfd_avg: float) -> str:
    """The SIL whose low-demand PFDavg band holds ``pfd_avg`` (IEC 61508-1 Table 2)."""
    if not math.isfinite(pfd_avg):
        return ""
    for low, high, sil in SIL_BANDS_LOW_DEMAND:
        if low <= pfd_avg < high:
            return sil
    return "below the SIL 4 band (< 1e-5; the table ends at SIL 4)" if pfd_avg < 1e-5 else "no SIL (>= 1e-1)"


def pfd_avg_1oo1(lambda_du: float, lambda_dd: float, t1_h: float, mrt_h: float, mttr_h: float) -> float:
    """PFDavg of a 1oo1 channel, IEC 61508-6 B.3.2.2: lambda_DU (T1 / 2 + MRT) + lambda_DD MTTR."""
    return lambda_du * (t1_h / 2 + mrt_h) + lambda_dd * mttr_h


def _monitor_alarms(frame: pd.DataFrame, ctx, monitors: list[str]) -> list[np.ndarray]:
    """Every (test, monitor) first-alarm column of the credited diagnostic monitors, each on its test's own clock."""
    named = [t for t, _profile in ctx.tests if t]
    if not named:
        return [frame[ev.MONITOR_COLUMNS[m]].to_numpy(dtype=float) for m in monitors]
    return [ev.alarm_time_in_test(frame, t, [m]) for t in named for m in ctx.test_monitors.get(t, []) if m in monitors]


def classify(frame: pd.DataFrame, ctx, sf: SafetyFunction) -> dict:
    """Per variant: dangerous, safe, detected (for dangerous and for safe variants) boolean arrays."""
    fams = ev.families(frame)
    onset = ev.onset_time(frame, fams)
    crit = {c.name: c for c in ctx.criteria}
    credited = [m for m in sf.diagnostics if m in ctx.credited]
    alarms = [np.where(np.isnan(a), np.inf, a) for a in _monitor_alarms(frame, ctx, credited)]
    by_test = np.zeros(len(frame), dtype=bool)
    for t in sf.diagnostics:
        for c in ctx.criteria:
            if c.test == t and c.test:
                by_test |= ev.violated(frame, c.name)
    dangerous = np.zeros(len(frame), dtype=bool)
    detected = np.ones(len(frame), dtype=bool)
    for name in sf.criteria:
        c = crit[name]
        hit = ev.violated(frame, name)
        caught = by_test.copy()
        if c.ftti_s is not None:
            for a in alarms:
                caught |= ev.detected_within_ftti(a, c.reaction_s, onset, c.ftti_s)
        dangerous |= hit
        detected &= ~hit | caught
    safe = np.zeros(len(frame), dtype=bool)
    for name in sf.safe_criteria:
        safe |= ev.violated(frame, name)
    safe &= ~dangerous
    safe_detected = by_test.copy()
    for a in alarms:
        safe_detected |= np.isfinite(a) & (a >= onset)
    return {"dangerous": dangerous, "detected": dangerous & detected, "safe": safe, "safe_detected": safe & safe_detected,
            "onset": onset, "credited_monitors": credited}


@dataclass
class Fmeda:
    """The FMEDA table (one row per family, then the totals) and the safety function's figures."""

    function: SafetyFunction
    table: pd.DataFrame  # per family: rate, counts and the five lambdas with bounds
    totals: dict  # lambda_xx (point, low, high), DC, SFF, PFDavg (point, low, high), SIL
    notes: list  # what the figures leave out or assume
    monitors: list  # the diagnostic monitors that earn credit


def _ratio_bounds(num: tuple, den_other: tuple) -> tuple:
    """x / (x + y) with x in [x_lo, x_hi], y in [y_lo, y_hi]: smallest at (x_lo, y_hi), largest at (x_hi, y_lo)."""
    (x, x_lo, x_hi), (y, y_lo, y_hi) = num, den_other
    f = lambda a, b: a / (a + b) if a + b > 0 else math.nan  # noqa: E731
    return f(x, y), f(x_lo, y_hi), f(x_hi, y_lo)


def function_models(ctx, sf: SafetyFunction) -> dict:
    """Test -> (its model, the fault families it has) for the tests that judge the function's criteria ({}: a
    Context that does not say, e.g. a hand-built one)."""
    models = getattr(ctx, "test_models", None) or {}
    return {c.test: models[c.test] for c in ctx.criteria if c.name in sf.criteria and c.test in models}


def in_the_function(ctx, sf: SafetyFunction, family: str) -> bool:
    """Whether the fault is in the hardware of the function: some test judging its criteria runs a model that has
    it (the ESV's failure is not in the control valve's trip closure benched on the actuator alone)."""
    tests = function_models(ctx, sf)
    return not tests or any(family in fams for _model, fams in tests.values())


def build_fmeda(frame: pd.DataFrame, ctx, sf: SafetyFunction, not_exercised: list[str], rare: dict | None = None) -> Fmeda:
    """The FMEDA from the results frame; ``not_exercised``: the worksheet's NOT EXERCISED families; ``rare``: the
    manifest's ``rare`` entry of a rare-event campaign, whose weighted variants give the fractions
    (``rare_rows.weighted_estimate``: P(class | only f present), with the CoV-based interval instead of Wilson's)."""
    fams = ev.families(frame)
    cls = classify(frame, ctx, sf)
    kinds = {"DD": cls["detected"], "DU": cls["dangerous"] & ~cls["detected"], "SD": cls["safe_detected"],
             "SU": cls["safe"] & ~cls["safe_detected"]}
    kinds["NE"] = ~(kinds["DD"] | kinds["DU"] | kinds["SD"] | kinds["SU"])
    rows, notes, unbounded, assumed_families, outside = [], [], [], [], []
    sums = {k: [0.0, 0.0, 0.0] for k in CLASSES}  # point, low, high
    for family in fams:
        fault = ctx.faults.get(family)
        lam = fault.occurrence_per_hour if fault is not None else None
        mask, basis, _ = ev.evidence_set(frame, family, fams)
        if rare is not None:  # the weighted fractions are conditional on this fault alone: no multi-fault fallback
            mask, basis = only_present_mask(frame, family, fams) & ev.ok_mask(frame), ev.SINGLE
        n = int(mask.sum())
        counts = {k: int((v & mask).sum()) for k, v in kinds.items()}
        row = {"family": family, "lambda_per_h": lam, "EF": fault.occurrence_error_factor if fault else None,
               "variants": n, **{f"k_{k}": counts[k] for k in CLASSES}, "basis": basis, "note": ""}
        if not in_the_function(ctx, sf, family):
            row["note"] = "not in the function's model: left out"
            outside.append(family)
            rows.append(row)
            continue
        # The function's own tests ran this fault: no dangerous variant is no-effect, bounded by the Wilson bound
        # of 0 of n. Only a Context that does not say which model a test runs falls back to the worksheet's
        # NOT EXERCISED (no effect on any criterion), counted dangerous undetected.
        assumed = n == 0 or (not function_models(ctx, sf) and family in not_exercised)
        if assumed:
            assumed_families.append(family)
            counts = {k: 0 for k in CLASSES}
            counts["DU"] = n = max(n, 1)
            row["note"] = ASSUMED_DU
        if lam is None:
            row["note"] = "no occurrence_per_hour: not in the sums"
            notes.append(f"{family}: no rate (faults.{family}.occurrence_per_hour), left out of the FMEDA sums")
            rows.append(row)
            continue
        low, high = rate_band(lam, fault.occurrence_error_factor)
        fraction = {}
        for k in CLASSES:
            if rare is not None and not assumed:
                est = weighted_estimate(frame, rare["method"], kinds[k] & mask, only_present_probability(ctx, family, fams))
                w_lo, w_hi = est.interval if est.p > 0 else (0.0, 0.0)
                if est.p == 0:
                    unbounded.append(f"{family} {k}")
                fraction[k] = est.p
            else:
                p = ev.Proportion(counts[k], n)
                w_lo, w_hi = (p.p, p.p) if assumed else p.interval
                fraction[k] = p.p
            point, lo, hi = lam * fraction[k], low * w_lo, high * w_hi
            row[f"lambda_{k}"], row[f"lambda_{k}_bound"] = point, (lo, hi)
            for i, v in enumerate((point, lo, hi)):
                sums[k][i] += v
        d = fraction["DD"] + fraction["DU"]
        row["DC"] = fraction["DD"] / d if d else math.nan
        if rare is not None and not assumed:
            row["basis"] = "weighted rare-event variants (fractions P(class | only this fault), CoV-based intervals)"
        rows.append(row)
    if rare is not None:
        notes.append("fractions from the weighted rare-event variants: P(class | only that fault), intervals from their "
                     "measured CoV (not Wilson)")
    if unbounded:
        notes.append("weighted estimate 0 (no variant of the class), its bound not estimable and shown as 0: "
                     + ", ".join(unbounded))
    if outside:
        tests = ", ".join(f"{t or 'the test'} runs {m}" for t, (m, _f) in function_models(ctx, sf).items())
        notes.append(f"not in the function's model ({tests}), left out: {', '.join(outside)}")
    if assumed_families:
        notes.append(f"not exercised (no effect, or no single-fault variant), counted dangerous undetected (conservative): "
                     f"{', '.join(assumed_families)}")
    # Tolerances alone (no fault): a per-demand probability of the design, not a random hardware failure rate
    healthy = ev.fault_free(frame, fams)
    if rare is not None:
        est = weighted_estimate(frame, rare["method"], cls["dangerous"] & healthy, only_present_probability(ctx, None, fams))
        totals_healthy = (est.p, *est.interval, "weighted rare-event estimate")
    else:
        p = ev.Proportion(int((cls["dangerous"] & healthy).sum()), int(healthy.sum()))
        totals_healthy = (p.p, *p.interval, f"{p.k} of {p.n} fault-free variants")
    t = {k: tuple(v) for k, v in sums.items()}
    dd, du, sd, su = t["DD"], t["DU"], t["SD"], t["SU"]
    s = tuple(a + b for a, b in zip(sd, su))
    dc = _ratio_bounds(dd, du)
    # SFF = 1 - DU / (S + DD + DU): smallest with DU high and S, DD low
    safe_or_dd = tuple(a + b for a, b in zip(s, dd))
    sff = _ratio_bounds(safe_or_dd, du)
    pfd = tuple(pfd_avg_1oo1(u, d_, sf.proof_test_interval_h, sf.mrt_h, sf.mttr_h) for u, d_ in zip(du, dd))
    totals = {**{f"lambda_{k}": t[k] for k in CLASSES}, "lambda_S": s, "lambda_D": tuple(a + b for a, b in zip(dd, du)),
              "DC": dc, "SFF": sff, "PFDavg": pfd, "SIL": sil_band(pfd[0]),
              "SIL_over_bound": f"{sil_band(pfd[1])} at its low end, {sil_band(pfd[2])} at its high end",
              "P_dangerous_no_fault": totals_healthy}
    if not cls["credited_monitors"] and any(m in ctx.monitors for m in sf.diagnostics):
        notes.append("no diagnostic monitor passes the false-alarm gate: monitors detect nothing")
    no_ftti = [c.name for c in ctx.criteria if c.name in sf.criteria and c.ftti_s is None]
    if no_ftti:
        notes.append(f"dangerous criteria without ftti_s get no monitor credit: {', '.join(no_ftti)}")
    return Fmeda(sf, pd.DataFrame(rows), totals, notes, cls["credited_monitors"])


def fmeda_frame(f: Fmeda) -> pd.DataFrame:
    """The FMEDA as a printable table: one row per family and a totals row (lambdas per hour, bounds in brackets)."""
    out = []
    for r in f.table.to_dict("records"):
        row = {"family": r["family"], "lambda /h": fmt_p(r["lambda_per_h"]) if r["lambda_per_h"] is not None else "",
               "EF": fmt_p(r["EF"]) if r["EF"] else "", "variants": r["variants"],
               "DD/DU/SD/SU/NE (variants)": "/".join(str(r[f"k_{k}"]) for k in CLASSES)}
        for k in CLASSES:
            b = r.get(f"lambda_{k}_bound")
            b = b if isinstance(b, tuple) else None  # a family left out (or without a rate) has none: NaN in the frame
            row[f"lambda_{k}"] = fmt_p(r.get(f"lambda_{k}", math.nan)) if b else ""
            row[f"lambda_{k} bound"] = fmt_ci(*b) if b else ""
        row["DC"] = fmt_p(r.get("DC", math.nan))
        row["note"] = r["note"]
        out.append(row)
    t = f.totals
    total = {"family": "total", "lambda /h": fmt_p(sum(t[f"lambda_{k}"][0] for k in CLASSES)), "EF": "", "variants": "",
             "DD/DU/SD/SU/NE (variants)": ""}
    for k in CLASSES:
        total[f"lambda_{k}"] = fmt_p(t[f"lambda_{k}"][0])
        total[f"lambda_{k} bound"] = fmt_ci(*t[f"lambda_{k}"][1:])
    total["DC"] = fmt_p(t["DC"][0])
    total["note"] = (f"SFF {fmt_p(t['SFF'][0])} {fmt_ci(*t['SFF'][1:])}; PFDavg {fmt_p(t['PFDavg'][0])} "
                     f"{fmt_ci(*t['PFDavg'][1:])}: {t['SIL']}")
    out.append(total)
    return pd.DataFrame(out)


def figures_lines(f: Fmeda) -> list[str]:
    """The safety function's figures in words (the first screen)."""
    t, sf = f.totals, f.function
    pfd = t["PFDavg"]
    return [
        f"FMEDA of '{sf.name}' (1oo1, low demand; T1 {sf.proof_test_interval_h:g} h, MRT {sf.mrt_h:g} h, "
        f"MTTR {sf.mttr_h:g} h): DC {fmt_p(t['DC'][0])} (bound {fmt_ci(*t['DC'][1:])}), "
        f"SFF {fmt_p(t['SFF'][0])} (bound {fmt_ci(*t['SFF'][1:])}), "
        f"PFDavg {fmt_p(pfd[0])} (bound {fmt_ci(*pfd[1:])}): {t['SIL'] or 'not computed'} band "
        f"(IEC 61508-1 Table 2; the bound: {t['SIL_over_bound']})",
    ] + [f"FMEDA: {n}" for n in f.notes] + _healthy_line(t["P_dangerous_no_fault"])


def _healthy_line(figure: tuple) -> list[str]:
    p, lo, hi, basis = figure
    if not math.isfinite(p):
        return ["FMEDA: no fault-free variant: whether tolerances alone fail the function on demand is not measured"]
    return [f"FMEDA: tolerances alone (no fault) fail the function on demand with P = {fmt_p(p)} {fmt_ci(lo, hi)} "
            f"({basis}; a property of the design, not in PFDavg)"]


def figures_frame(f: Fmeda) -> pd.DataFrame:
    """DC, SFF, PFDavg and the lambdas with their bounds (the figures table, and fmeda.csv's second part)."""
    t = f.totals
    names = {"lambda_S": "lambda_S /h", "lambda_D": "lambda_D /h", "lambda_DD": "lambda_DD /h", "lambda_DU": "lambda_DU /h",
             "lambda_NE": "lambda_NE /h (not in SFF)", "DC": "DC = lambda_DD / lambda_D",
             "SFF": "SFF = (lambda_S + lambda_DD) / (lambda_S + lambda_D)",
             "PFDavg": "PFDavg = lambda_DU (T1/2 + MRT) + lambda_DD MTTR"}
    rows = [{"figure": label, "value": fmt_p(t[k][0]), "bound": fmt_ci(*t[k][1:])} for k, label in names.items()]
    rows.append({"figure": "SIL band of PFDavg (low demand)", "value": t["SIL"], "bound": t["SIL_over_bound"]})
    p, lo, hi, basis = t["P_dangerous_no_fault"]
    rows.append({"figure": "P(dangerous on demand | no fault): tolerances alone (a property of the design, not in PFDavg)",
                 "value": f"{fmt_p(p)} ({basis})", "bound": fmt_ci(lo, hi)})
    return pd.DataFrame(rows)

