"""Write a ``Report``: self-contained report.html (figures as base64 PNG), report.md, worksheet.csv (and fmeda.csv),
report.xlsx (``fmea.xlsx``), PNGs."""
from __future__ import annotations

import base64
import html
import math
from pathlib import Path

import pandas as pd

from .fmeda import figures_frame, figures_lines, fmeda_frame
from .worksheet import WORKSHEET_COLUMNS

FORMATS = ("html", "md", "csv", "xlsx")
# The form as the reader sees it (AIAG & VDA 2019 DFMEA, steps 2-6); every column is in worksheet.csv.
SHOWN = ["component", "function", "failure_effect", "failure_mode", "failure_cause", "prevention_controls",
         "detection_controls", "S", "O", "D", "AP", "RPN", "recommended_action", "responsibility", "target_date", "status",
         "revised_S", "revised_O", "revised_D", "revised_AP", "note"]
# The evidence behind each rating (a second table under the form).
SHOWN_EVIDENCE = ["row_key", "cause_detail", "evidence_basis", "variants", "effect_variants", "p_effect", "p_effect_ci95",
                  "severities_that_matter", "lambda_per_h",
                  "lambda_error_factor", "lambda_source", "p_cause", "O_range", "detected_variants", "p_detect",
                  "p_detect_ci95", "D_ci95", "detection_rule", "S_note"]
HEADINGS = {"failure_effect": "failure effect (FE)", "failure_mode": "failure mode (FM)", "failure_cause": "failure cause (FC)",
            "prevention_controls": "prevention controls", "detection_controls": "detection controls",
            "recommended_action": "recommended action", "target_date": "target date", "revised_S": "rev. S",
            "revised_O": "rev. O", "revised_D": "rev. D", "revised_AP": "rev. AP", "row_key": "row", "cause_detail": "cause in the model",
            "effect_variants": "with effect", "p_effect": "P(effect|fault)", "p_effect_ci95": "95 % CI",
            "lambda_per_h": "lambda /h", "lambda_error_factor": "EF", "lambda_source": "lambda source",
            "p_cause": "P(cause in exposure)", "O_range": "O over lambda band", "p_detect": "P(detect|effect)",
            "p_detect_ci95": "95 % CI ", "D_ci95": "D at CI", "detection_rule": "detection rule", "S_note": "S source",
            "severities_that_matter": "fault severities with the effect"}


def header_lines(r) -> list[str]:
    done = f"{r.variants_done:,} of {r.samples:,} variants"
    c = r.ctx
    exposure = f"{c.exposure_time_h:g} h ({c.exposure_name})" if c.exposure_time_h is not None else "not given"
    lines = [
        f"team: {c.team or 'not stated'}; date: {c.date or 'not stated'}; revision: {c.revision or 'not stated'}",
        f"campaign: {r.campaign_name} (hash {r.campaign_hash}{', verified against the stored campaign' if r.hash_verified else ', DOES NOT match the stored campaign text'})",
        f"results: {r.folder}; {done}{'' if r.complete else ' - INCOMPLETE'}; {r.n_ok:,} ok, {r.n_numerics_failed:,} numerically failed (excluded)",
        f"code version: results {r.results_code_version}, report {r.report_code_version}; generated {r.generated}",
        f"item: {c.item}; model: {c.model}; function: {c.function}; exposure time {exposure}",
        f"detection controls: {detection_text(c)}",
    ]
    if r.rare is not None:
        res = r.rare["result"]
        lines.append(f"RARE-EVENT campaign ({r.rare['method']} on criterion {r.rare['criterion']}): P = {res['probability']:.3g}, "
                     f"CoV {res['cov']:.3g}, 95 % [{res['interval'][0]:.3g}, {res['interval'][1]:.3g}], {res['variants']:,} calls, "
                     f"{res['runs']} runs. The variants are weighted: the rows of that criterion and the FMEDA use the weights; "
                     "the evidence, baseline, coverage, criticality and sensitivity tables (counts) are not computed")
    return lines


def detection_text(ctx) -> str:
    from .worksheet import detection_controls_text
    return detection_controls_text(ctx)


def not_exercised(r) -> list[str]:
    return [row["family"] for row in r.rows if row["row_kind"] == "not exercised"]


def _healthy_failures(r) -> list[str]:
    rows = r.baseline[r.baseline.quantity.str.endswith("violated | no fault)") & (r.baseline.k > 0)]
    return [f"{q[2:-len(' violated | no fault)')]} {k}/{n}" for q, k, n in zip(rows.quantity, rows.k, rows.n)]


def summary(r) -> dict:
    """The first screen: AP counts, the top risks, what the bench does not test."""
    # the chain rows only: an "any of" row restates its cause's effect rows and would count them twice
    rated = [x for x in r.rows if x.get("AP") and x["row_kind"] in ("effect", "interaction", "rare-event estimate")]
    counts = {ap: sum(1 for x in rated if x["AP"] == ap) for ap in ("H", "M", "L")}
    top = pd.DataFrame([{"AP": x["AP"], "RPN": x["RPN"], "S": x["S"], "O": x["O"], "D": x["D"], "cause": x["family"],
                         "effect": x["failure_effect"], "component": x["component"]} for x in rated[:5]],
                       columns=["AP", "RPN", "S", "O", "D", "cause", "effect", "component"])
    no_credit = [m for m in r.ctx.monitors if m not in r.ctx.credited]
    unchecked = [m for m in r.ctx.monitors if not r.ctx.false_alarm[m].n]
    return {"counts": counts, "top": top, "not_exercised": not_exercised(r), "untested_functions": r.untested_functions,
            "no_credit": no_credit, "unchecked": unchecked, "healthy_fail": _healthy_failures(r), "no_ftti": [c.name for c in r.ctx.criteria if c.ftti_s is None]}


def summary_lines(r) -> list[str]:
    s = summary(r)
    c = s["counts"]
    lines = [f"Action Priority: {c['H']} high, {c['M']} medium, {c['L']} low ({sum(c.values())} rated cause x effect rows, "
             f"{len(s['not_exercised'])} causes not rated)"]
    if s["not_exercised"]:
        lines.append("NOT EXERCISED, NOT RATED (no test trips a criterion with these causes): " + ", ".join(s["not_exercised"]))
    if s["untested_functions"]:
        lines.append("functions no criterion judges: " + "; ".join(s["untested_functions"]))
    if s["no_credit"]:
        lines.append("monitors without detection credit (false alarms above the limit): " + ", ".join(s["no_credit"]))
    if s["healthy_fail"]:
        lines.append("criteria that fault-free variants violate (tolerances alone; P(effect | fault) does not isolate the "
                     "fault): " + ", ".join(s["healthy_fail"]))
    if s["no_ftti"]:
        lines.append("criteria without ftti_s (detection falls back to 'alarm at or before the violation'): "
                     + ", ".join(s["no_ftti"]))
    if s["unchecked"]:
        lines.append("monitors credited without a false-alarm check (no healthy variant in the campaign): "
                     + ", ".join(s["unchecked"]))
    if r.fmeda is not None:
        lines += figures_lines(r.fmeda)
    return lines


def _cell(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)) or v is pd.NA:
        return ""
    if isinstance(v, tuple):
        return "" if any(isinstance(x, float) and math.isnan(x) for x in v) else f"[{v[0]:.3g}, {v[1]:.3g}]"
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def md_table(df: pd.DataFrame, columns: list[str] | None = None) -> str:
    cols = columns or list(df.columns)
    out = ["| " + " | ".join(HEADINGS.get(c, c) for c in cols) + " |", "|" + "---|" * len(cols)]
    for _, row in df.iterrows():
        out.append("| " + " | ".join(_cell(row[c]).replace("|", "\\|").replace("\n", " ") for c in cols) + " |")
    return "\n".join(out)


def html_table(df: pd.DataFrame, columns: list[str] | None = None, cls: str = "") -> str:
    cols = columns or list(df.columns)
    head = "".join(f"<th>{html.escape(HEADINGS.get(c, c))}</th>" for c in cols)
    body = []
    for _, row in df.iterrows():
        cells = []
        for c in cols:
            v = _cell(row[c])
            klass = f' class="ap-{v}"' if c == "AP" and v in ("H", "M", "L") else ""
            cells.append(f"<td{klass}>{html.escape(v)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{"".join(body)}</tbody></table>'


METHOD = [
    ("Evidence: P(effect | fault) is estimated on the single-fault variants (only that fault family present); "
    "a family without single-fault variants falls back to all variants with the fault present, and its basis says so. "
    "Numerically failed variants are excluded and counted."),
    ("Rows: one failure chain each, cause (FC, a fault family) -> mode (FM, a criterion in words) -> effect (FE, the "
    "criterion's effect); sorted by AP, then RPN. A cause whose evidence trips no criterion is NOT EXERCISED, NOT RATED."),
    "S: the severity of each criterion, typed in by the campaign (criteria[].severity: N) or derived from the plant consequence (severity: consequence; the consequence table row is in the S note); a row joining several effects takes the worst.",
    ("O rates the cause, one O per family: P(cause within the exposure time) = 1 - exp(-lambda T), lambda = "
    "faults.<family>.occurrence_per_hour (median), T = fmea.exposure_time_h; 'O over lambda band' is O at lambda/EF and lambda*EF "
    "(EF = faults.<family>.occurrence_error_factor, a lognormal's 90 % band). No prevention control is credited."),
    ("D (DFMEA: detection by the design's own monitors): P(a credited monitor's alarm plus the criterion's reaction_s ends "
    "within its ftti_s after the fault's onset | effect). A criterion without ftti_s: alarm at or before the violation. "
    "A monitor whose false-alarm rate on healthy variants exceeds fmea.false_alarm_limit earns no credit."),
    "RPN = S x O x D; AP from the AIAG & VDA 2019 Action Priority table. Intervals: 95 % Wilson score.",
    ("Criticality (MIL-STD-1629A): the item is the actuator, lambda_p = sum of the families' rates, alpha = lambda_f / lambda_p "
    "(sums to 1), beta = P(worst effect in the class | fault): each fault counted once, so sum Cr <= sum lambda t."),
    ("Sensitivity: Spearman rank correlation of each tolerance and fault severity (absent fault = 0) with each effect over all "
    "ok variants, 95 % Fisher-z whiskers."),
]


FMEDA_METHOD = (
    "Each single-fault evidence variant is classed once: dangerous (violates a criterion of the safety function), safe "
    "(violates none of those but a safe criterion: a failure to the safe state), or no effect (neither; IEC 61508:2010 "
    "leaves no-effect failures out of the SFF, so they are out of lambda_S). Dangerous is detected when a credited "
    "diagnostic monitor alarms within the criterion's FTTI after the onset, or a diagnostic test's criterion fails. "
    "lambda_xx = lambda x k_xx / n; bounds: Wilson bounds of k_xx / n times [lambda / EF, lambda EF] (a bound, not a joint "
    "95 % interval). A family with no effect on any criterion counts wholly dangerous undetected.")


def _used_ap_cells(r) -> pd.DataFrame:
    seen = {}
    for row in r.rows:
        if row.get("AP"):
            key = (row["S"], row["O"], row["D"])
            seen[key] = {"S": key[0], "O": key[1], "D": key[2], "AP": row["AP"], "check": row.get("AP_check", "")}
    return pd.DataFrame(list(seen.values()), columns=["S", "O", "D", "AP", "check"])


def _corr_table(r) -> pd.DataFrame:
    df = r.correlations.dropna(subset=["rho"]).copy()
    df["abs"] = df.rho.abs()
    df = df.sort_values(["effect", "abs"], ascending=[True, False]).groupby("effect").head(3)
    df["ci95"] = list(zip(df.ci_low, df.ci_high))
    return df[["effect", "input", "rho", "ci95", "n"]]


CSS = """
body{font-family:Helvetica,Arial,sans-serif;margin:16px;color:#222;font-size:13px}
h1{font-size:20px}h2{font-size:16px;margin-top:22px;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:6px 0;font-size:11.5px}
th,td{border:1px solid #bbb;padding:2px 5px;vertical-align:top}th{background:#eef}
td.ap-H{background:#f4a6a6;font-weight:bold}td.ap-M{background:#f8d98b}td.ap-L{background:#b9e3b0}
.banner{background:#c00;color:#fff;padding:8px;font-weight:bold;font-size:15px}
.hdr{background:#f5f5f5;padding:6px;border:1px solid #ddd}img{max-width:100%;border:1px solid #eee;margin:4px}
div.fig{display:inline-block;vertical-align:top}
pre{background:#f8f8f8;padding:6px;font-size:11px;white-space:pre-wrap}
"""


def _banner(r) -> list[str]:
    out = []
    if not r.complete:
        out.append(f"INCOMPLETE campaign: {r.variants_done:,} of {r.samples:,} variants.")
    fams = not_exercised(r)
    if fams:
        out.append(f"NOT EXERCISED, NOT RATED: {', '.join(fams)}. No test of this campaign trips a criterion with "
                   "these causes; their risk is unknown, not low.")
    return out


def to_html(r) -> str:
    parts = [(f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>FMEA report: {html.escape(r.campaign_name)}</title>"
             f"<style>{CSS}</style></head><body>")]
    parts.append(f"<h1>FMEA / FMECA report: {html.escape(r.campaign_name)}</h1>")
    parts += [f"<div class='banner'>{html.escape(b)}</div>" for b in _banner(r)]
    parts.append("<div class='hdr'>" + "<br>".join(html.escape(x) for x in header_lines(r)) + "</div>")
    s = summary(r)
    parts.append("<h2>Summary</h2><ul>" + "".join(f"<li>{html.escape(x)}</li>" for x in summary_lines(r)) + "</ul>")
    if r.fmeda is not None:
        parts.append(f"<p>Safety function '{html.escape(r.fmeda.function.name)}' (FMEDA below):</p>"
                     + html_table(figures_frame(r.fmeda)))
    if len(s["top"]):
        parts.append("<p>Top risks (by AP, then RPN):</p>" + html_table(s["top"]))
    if "pareto.png" in r.figures:
        parts.append(_img("pareto.png", r.figures["pareto.png"]))
    parts.append("<h2>DFMEA form (AIAG &amp; VDA 2019; IEC 60812:2018 columns in the evidence table)</h2>")
    parts.append(f"<p>item: {html.escape(r.ctx.item)}; model {html.escape(r.ctx.model)} (each row's subsystem in worksheet.csv). "
                 "Sorted by AP, then RPN.</p>")
    parts.append(html_table(r.worksheet, SHOWN, "ws"))
    parts.append("<h2>Evidence behind each row</h2>" + html_table(r.worksheet, SHOWN_EVIDENCE, "ws"))
    parts.append("<h2>Test coverage (fault family x test)</h2>" + html_table(r.coverage))
    if r.fmeda is not None:
        parts.append(f"<h2>FMEDA of the safety function: {html.escape(r.fmeda.function.name)} "
                     "(IEC 61508-2 Annex C, PFDavg by IEC 61508-6 B.3.2.2)</h2>")
        parts.append(f"<p>{html.escape(FMEDA_METHOD)}</p>" + html_table(figures_frame(r.fmeda)) + html_table(fmeda_frame(r.fmeda)))
    parts.append("<h2>Method</h2><ul>" + "".join(f"<li>{html.escape(m)}</li>" for m in METHOD) + "</ul>")
    parts.append("<h2>Evidence per fault family and criterion</h2>")
    parts.append(html_table(r.evidence))
    parts.append("<p>Fault-free variants (baseline) and the false-alarm gate:</p>" + html_table(r.baseline))
    parts.append("<h2>Fragility curves</h2>")
    for name, png in r.figures.items():
        if name.startswith("fragility_"):
            parts.append(_img(name, png))
    parts.append("<h2>Criticality (MIL-STD-1629A, exclusive modes)</h2>")
    parts.append(html_table(_mode_criticality(r)))
    parts.append(html_table(_item_criticality(r)))
    if "criticality_matrix.png" in r.figures:
        parts.append(_img("criticality_matrix.png", r.figures["criticality_matrix.png"]))
    parts.append("<h2>Sensitivity (Spearman rank correlation)</h2>")
    if "tornado.png" in r.figures:
        parts.append(_img("tornado.png", r.figures["tornado.png"]))
    parts.append(html_table(_corr_table(r)))
    parts.append("<h2>Rating tables used</h2>")
    for role, path, sha, source in r.tables:
        parts.append(f"<p><b>{html.escape(role)}</b>: {html.escape(path)} (sha256 {sha})</p><pre>{html.escape(source)}</pre>")
    parts.append("<p>AP cells used by this worksheet and how each was verified:</p>" + html_table(_used_ap_cells(r)))
    parts.append("</body></html>")
    return "\n".join(parts)


def _mode_criticality(r) -> pd.DataFrame:
    c = r.criticality
    return pd.DataFrame({"family": c.family, "class (worst effect)": c["class"], "alpha": c.alpha, "beta": c.beta,
                         "k of n": [f"{k} of {n}" for k, n in zip(c.k, c.n)], "Cm": c.cm, "Cm bound": list(zip(c.lo, c.hi))})


def _item_criticality(r) -> pd.DataFrame:
    c = r.criticality
    rows = []
    for cls in ("I catastrophic", "II critical", "III marginal", "IV minor"):
        sel = c[c["class"] == cls]
        rows.append({"severity class": cls, "modes": len(sel), "Cr = sum Cm": float(sel.cm.sum()) if len(sel) else 0.0})
    rows.append({"severity class": "all classes (bound: sum lambda t)", "modes": len(c),
                 "Cr = sum Cm": f"{float(c.cm.sum()):.3g} <= {r.expected_faults:.3g}"})
    return pd.DataFrame(rows)


def _img(name: str, png: bytes) -> str:
    return f"<div class='fig'><img alt='{html.escape(name)}' src='data:image/png;base64,{base64.b64encode(png).decode()}'></div>"


def to_markdown(r) -> str:
    lines = [f"# FMEA / FMECA report: {r.campaign_name}", ""]
    lines += [f"**{b}**" for b in _banner(r)] + ([""] if _banner(r) else [])
    lines += [f"- {x}" for x in header_lines(r)] + ["", "## Summary", ""] + [f"- {x}" for x in summary_lines(r)] + [""]
    top = summary(r)["top"]
    if len(top):
        lines += ["Top risks (by AP, then RPN):", "", md_table(top), ""]
    lines += ["## DFMEA form (sorted by AP, then RPN)", "", md_table(r.worksheet, SHOWN), ""]
    lines += ["## Evidence behind each row", "", md_table(r.worksheet, SHOWN_EVIDENCE), ""]
    lines += ["## Test coverage (fault family x test)", "", md_table(r.coverage), ""]
    if r.fmeda is not None:
        lines += [f"## FMEDA of the safety function: {r.fmeda.function.name}", "", FMEDA_METHOD, "",
                  md_table(figures_frame(r.fmeda)), "", md_table(fmeda_frame(r.fmeda)), ""]
    lines += ["## Method", ""] + [f"- {m}" for m in METHOD]
    lines += ["", "## Evidence", "", md_table(r.evidence), "", md_table(r.baseline), "", "## Criticality (exclusive modes)", "",
              md_table(_mode_criticality(r)), "", md_table(_item_criticality(r)), "",
              "## Sensitivity (top 3 per effect)", "", md_table(_corr_table(r)), "",
              "Figures: " + ", ".join(f"[{n}](figures/{n})" for n in r.figures), ""]
    return "\n".join(lines)


def write_report(r, out: Path, formats: tuple = FORMATS) -> list[Path]:
    """Write the chosen formats and the PNG figures into ``out``; returns the files written.

    Every file is written atomically (temporary file, then rename) and report.html last, so an error
    part-way (a full disk) never leaves a half file or a report page whose figures are missing.
    """
    from sims.io import atomic_write_bytes
    out.mkdir(parents=True, exist_ok=True)
    written = []
    figdir = out / "figures"
    figdir.mkdir(exist_ok=True)
    for name, png in r.figures.items():
        atomic_write_bytes(figdir / name, png)
        written.append(figdir / name)
    if "csv" in formats:
        atomic_write_bytes(out / "worksheet.csv", r.worksheet[WORKSHEET_COLUMNS].to_csv(index=False).encode())
        written.append(out / "worksheet.csv")
        if r.fmeda is not None:
            atomic_write_bytes(out / "fmeda.csv", fmeda_frame(r.fmeda).to_csv(index=False).encode())
            written.append(out / "fmeda.csv")
    if "xlsx" in formats:
        from .xlsx import to_xlsx
        atomic_write_bytes(out / "report.xlsx", to_xlsx(r))
        written.append(out / "report.xlsx")
    if "md" in formats:
        atomic_write_bytes(out / "report.md", to_markdown(r).encode())
        written.append(out / "report.md")
    if "html" in formats:
        atomic_write_bytes(out / "report.html", to_html(r).encode())
        written.append(out / "report.html")
    return written
