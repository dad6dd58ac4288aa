"""``fmea report``: read a results folder and its campaign, compute the worksheet and its evidence.

``build_report(folder)`` returns a ``Report`` (numbers, tables, figures as PNG bytes);
``fmea.render`` writes it as HTML / Markdown / CSV / PNG.
"""
from __future__ import annotations

import datetime as _dt
import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq

from sims.campaign.run import code_version
from sims.campaign.schema import parse_campaign
from sims.parameters import InputError
from sims.results import load, verify
from sims.strict import read_text

from . import evidence as ev
from . import figures
from .fmeda import Fmeda, build_fmeda, safety_function_from
from .ratings import load_ap_table, load_rating_table, load_severity_table, resolve_table
from .sensitivity import inputs, rank_correlations
from .actions import load_actions, merge_actions
from .rare_rows import build_rare_worksheet
from .worksheet import (Context, build_worksheet, context_from_campaign, coverage_matrix, criticality_table, rate_effect,
                        untested_functions, worksheet_frame)

RARE_COLUMNS = ("weight", "level", "margin")  # a rare-event campaign's weighted variants (docs/rare.md)
NEEDED_METRICS = ("metric_position_alarm_time_s", "metric_pressure_alarm_time_s", "metric_tracking_exceed_time_s")


@dataclass
class Report:
    folder: str
    campaign_name: str
    campaign_hash: str
    hash_verified: bool
    samples: int
    variants_done: int
    complete: bool
    results_code_version: str
    report_code_version: str
    generated: str
    n_ok: int
    n_numerics_failed: int
    ctx: Context
    rows: list
    worksheet: pd.DataFrame
    evidence: pd.DataFrame
    baseline: pd.DataFrame
    correlations: pd.DataFrame
    criticality: pd.DataFrame  # MIL-STD-1629A, exclusive modes (worksheet.criticality_table)
    coverage: pd.DataFrame  # fault family x test
    untested_functions: list
    expected_faults: float  # sum of lambda T over the rated families: the bound of sum Cr
    tables: list  # (role, path, sha256[:12], source text)
    fmeda: Fmeda | None = None  # of fmea.safety_function (fmea/fmeda.py); None when the campaign names none
    rare: dict | None = None  # the manifest's rare-event entry (method, criterion, result) of a rare-event folder
    figures: dict = field(default_factory=dict)  # file name -> PNG bytes
    fragility: dict = field(default_factory=dict)  # family -> {effect: frame}


def _columns(folder: Path, manifest: dict) -> list[str]:
    """The result columns the report reads (a pushdown: metrics it does not need stay on disk)."""
    chunks = sorted(manifest.get("chunks", {}).items(), key=lambda kv: int(kv[0]))
    if not chunks:
        raise InputError(f"{folder}: no finished chunks yet (no results to report)")
    names = pq.ParquetFile(folder / chunks[0][1]["file"]).schema_arrow.names
    per_test_alarms = tuple("." + m[len("metric_"):] for m in ev.MONITOR_COLUMNS.values())  # metric_<test>.<alarm>
    keep = [n for n in names if n in ("variant", "failed", "status", *RARE_COLUMNS) or n.startswith(("param_", "fault_", "fail_"))
            or n in NEEDED_METRICS or (n.startswith("metric_") and n.endswith(per_test_alarms))]
    for n in ("status", "failed", *NEEDED_METRICS):
        if n not in names:
            raise InputError(f"{folder / chunks[0][1]['file']}: column {n} missing (not a results file of sims run?)")
    return keep


def _campaign(folder: Path, frame: pd.DataFrame, manifest: dict):
    text = frame.attrs.get("campaign_yaml") or ""
    if not text and (folder / "_campaign.yaml").exists():
        text = read_text(folder / "_campaign.yaml", "campaign")
    if not text:
        raise InputError(f"{folder}: the results hold no campaign (no campaign_yaml metadata, no _campaign.yaml)")
    original = Path(str(manifest.get("campaign_file", "")))
    anchor = original if original.name and original.exists() else folder / "_campaign.yaml"
    return parse_campaign(text, anchor, samples=manifest.get("samples")), [original.parent, folder]


def _sha(source) -> str:
    return hashlib.sha256(source.read_bytes()).hexdigest()[:12]


def _evidence_table(frame: pd.DataFrame, ctx: Context, fams: list[str], alarm_s: np.ndarray) -> pd.DataFrame:
    """Per family and criterion (and 'any'): counts, P(effect | fault), P(detected | effect), intervals."""
    rows = []
    names = [c.name for c in ctx.criteria]
    onset_s = ev.onset_time(frame, fams)
    for family in fams:
        mask, basis, n_numerics = ev.evidence_set(frame, family, fams)
        for crit in names + ([ev.ANY_EFFECT] if len(names) > 1 else []):
            group = names if crit == ev.ANY_EFFECT else [crit]
            if not mask.any():
                rows.append({"family": family, "criterion": crit, "basis": basis, "variants": 0, "effect_variants": 0,
                             "p_effect": "not exercised", "p_effect_ci95": "", "detected_variants": 0, "p_detect": "",
                             "p_detect_ci95": "", "numerics_failed": n_numerics})
                continue
            r = rate_effect(frame, ctx, family, mask, group, alarm_s, onset_s)
            rows.append({"family": family, "criterion": crit, "basis": basis, "variants": r["variants"],
                         "effect_variants": r["effect_variants"], "p_effect": r["p_effect"], "p_effect_ci95": r["p_effect_ci95"],
                         "detected_variants": r["detected_variants"],
                         "p_detect": r["p_detect"] or ("no effect" if r["effect_variants"] == 0 else ""),
                         "p_detect_ci95": r["p_detect_ci95"], "numerics_failed": n_numerics})
    return pd.DataFrame(rows)


def _baseline(frame: pd.DataFrame, ctx: Context, fams: list[str]) -> pd.DataFrame:
    """Fault-free variants: how often tolerances alone violate a criterion, and each monitor's false alarms
    against the limit that decides its detection credit."""
    none = ev.fault_free(frame, fams)
    n = int(none.sum())
    rows = []
    for c in ctx.criteria:
        p = ev.Proportion(int((ev.violated(frame, c.name) & none).sum()), n)
        rows.append({"quantity": f"P({c.name} violated | no fault)", "k": p.k, "n": n, "p": p.p, "ci95": p.interval,
                     "verdict": ""})
    for m in ctx.monitors:
        fa = ctx.false_alarm[m]
        verdict = ("credited" if m in ctx.credited else "NO CREDIT") + f" (limit {ctx.false_alarm_limit:g})"
        rows.append({"quantity": f"P({m} alarms | no fault, no criterion violated) (false alarms)", "k": fa.k, "n": fa.n,
                     "p": fa.p, "ci95": fa.interval, "verdict": verdict if fa.n else "not measured: credited, unchecked"})
    return pd.DataFrame(rows)


def build_report(folder: str | Path, make_figures: bool = True, actions: str | Path | None = None) -> Report:
    folder = Path(folder)
    manifest, _paths, _complete = verify(folder)  # every listed chunk checked: a damaged folder is one line
    rare = manifest.get("rare")  # subset / IS variants are a weighted, deliberately biased sample (fmea/rare_rows.py)
    if rare is not None and not rare.get("result"):
        raise InputError(f"{folder}: rare-event run not finished (no estimate yet): rerun `sims run` on its campaign")
    frame = load(folder, columns=_columns(folder, manifest))
    campaign, anchors = _campaign(folder, frame, manifest)
    sources = {k: resolve_table(k, campaign.fmea, anchors)
               for k in ("occurrence_table", "detection_table", "action_priority_table", "severity_table")}
    occurrence = load_rating_table(sources["occurrence_table"], "occurrence")
    detection = load_rating_table(sources["detection_table"], "detection")
    ap = load_ap_table(sources["action_priority_table"])
    severity = load_severity_table(sources["severity_table"])
    ctx = context_from_campaign(campaign, occurrence, detection, ap, severity)
    fams = ev.families(frame)
    # both also decide which monitors earn credit (ctx.credited)
    rows = build_worksheet(frame, ctx) if rare is None else build_rare_worksheet(frame, ctx, rare)
    alarm_s = ev.alarm_time(frame, ctx.credited)
    if actions is not None:
        merge_actions(rows, load_actions(actions), actions, ap)
    rated = [f for f in fams if f in ctx.faults and ctx.faults[f].occurrence_per_hour is not None]
    expected = sum(ctx.faults[f].occurrence_per_hour for f in rated) * float(ctx.exposure_time_h or 0.0)
    ok = ev.ok_mask(frame)
    if rare is None:
        effects = {c.name: ev.violated(frame, c.name)[ok] for c in ctx.criteria}
        if len(effects) > 1:
            effects[ev.ANY_EFFECT] = ev.violated(frame, ev.ANY_EFFECT)[ok]
        corr = rank_correlations({k: v[ok] for k, v in inputs(frame).items()}, effects)
        tables = {"evidence": _evidence_table(frame, ctx, fams, alarm_s), "baseline": _baseline(frame, ctx, fams),
                  "criticality": criticality_table(frame, ctx), "coverage": coverage_matrix(frame, ctx)}
    else:  # counts over a biased sample would mislead: a rare-event folder gets its weighted rows and FMEDA only
        corr = pd.DataFrame(columns=["effect", "input", "rho", "ci_low", "ci_high", "n"])
        tables = {"evidence": pd.DataFrame(), "baseline": pd.DataFrame(columns=["quantity", "k", "n", "p", "ci95", "verdict"]),
                  "criticality": criticality_table(frame.iloc[:0], ctx), "coverage": pd.DataFrame()}
    function = safety_function_from(campaign.fmea)
    not_exercised = [r["family"] for r in rows if r["row_kind"] == "not exercised"]
    report = Report(
        folder=str(folder), campaign_name=campaign.name, campaign_hash=str(manifest.get("campaign_hash", "")),
        hash_verified=campaign.identity == manifest.get("campaign_hash"), samples=int(manifest.get("samples", 0)),
        variants_done=int(frame.attrs.get("variants_done", len(frame))), complete=bool(frame.attrs.get("complete")),
        results_code_version=str(manifest.get("code_version", "")), report_code_version=code_version(),
        generated=_dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        n_ok=int(ok.sum()), n_numerics_failed=int((~ok).sum()), ctx=ctx, rows=rows, worksheet=worksheet_frame(rows),
        evidence=tables["evidence"], baseline=tables["baseline"], correlations=corr, criticality=tables["criticality"],
        coverage=tables["coverage"],
        untested_functions=untested_functions(ctx), expected_faults=expected,
        tables=[(k, str(v), _sha(v), t.source) for (k, v), t in zip(sources.items(), (occurrence, detection, ap, severity))],
        fmeda=build_fmeda(frame, ctx, function, not_exercised, rare) if function is not None else None, rare=rare,
    )
    for family in (fams if rare is None else []):
        mask, basis, _ = ev.evidence_set(frame, family, fams)
        if not mask.any():
            continue
        sev = frame[f"fault_{family}_severity"].to_numpy(dtype=float)[mask]
        curves = {c.name: ev.fragility(sev, ev.violated(frame, c.name)[mask]) for c in ctx.criteria}
        report.fragility[family] = curves
        if make_figures:
            report.figures[f"fragility_{family}.png"] = figures.fragility_figure(family, curves, basis)
    if make_figures:
        report.figures["pareto.png"] = figures.pareto(report.rows)
        report.figures["criticality_matrix.png"] = figures.criticality_matrix(report.criticality.to_dict("records"))
        if len(corr):
            report.figures["tornado.png"] = figures.tornado(corr)
    return report
