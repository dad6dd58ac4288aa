"""Report figures (matplotlib, Agg backend: no display needed). Each function returns PNG bytes."""
from __future__ import annotations

import io
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

DPI = 100
CLASS_ORDER = ["IV minor", "III marginal", "II critical", "I catastrophic"]


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def fragility_figure(family: str, curves: dict[str, pd.DataFrame], basis: str) -> bytes:
    """P(effect | fault, severity) per effect with its 95 % Wilson band."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for i, (effect, df) in enumerate(curves.items()):
        if df.empty:
            continue
        colour = f"C{i}"
        ax.plot(df.severity, df.p, "o-", color=colour, label=effect, ms=4)
        ax.fill_between(df.severity, df.ci_low, df.ci_high, color=colour, alpha=0.18, linewidth=0)
    ax.set_xlabel(f"fault severity ({family})")
    ax.set_ylabel("P(effect | fault)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(f"{family}: fragility ({basis.split(' (')[0]}), 95 % Wilson bands", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    return _png(fig)


def criticality_matrix(points: list[dict]) -> bytes:
    """MIL-STD-1629A criticality matrix: severity class (x) against Cm (log y), with intervals.

    One point per fault family and class (exclusive modes). Families sit side by side within a class at a fixed
    offset each and are named in the legend only: point labels written beside the points overlapped."""
    fig, ax = plt.subplots(figsize=(7.2, 4.4))
    fams = sorted({p["family"] for p in points})
    width = 0.7 / max(len(fams), 1)
    drawn = set()
    for p in points:
        if p["class"] not in CLASS_ORDER or not math.isfinite(p["cm"]):
            continue
        i = fams.index(p["family"])
        x = CLASS_ORDER.index(p["class"]) - 0.35 + width * (i + 0.5)
        cm = max(p["cm"], 1e-12)
        lo, hi = max(p["lo"], 1e-12), max(p["hi"], 1e-12)
        ax.errorbar([x], [cm], yerr=[[max(cm - lo, 0.0)], [max(hi - cm, 0.0)]], fmt="o", color=f"C{i % 10}", capsize=3,
                    label=p["family"] if p["family"] not in drawn else None)
        drawn.add(p["family"])
    ax.set_xticks(range(len(CLASS_ORDER)), CLASS_ORDER)
    ax.set_xlim(-0.5, len(CLASS_ORDER) - 0.5)
    ax.set_yscale("log")
    ax.set_xlabel("severity class of the worst effect (MIL-STD-1629A)")
    ax.set_ylabel("Cm = beta alpha lambda_p t")
    ax.set_title("criticality matrix (each fault counted once, at its worst effect)", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    if drawn:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _png(fig)


def tornado(corr: pd.DataFrame, top: int = 8) -> bytes:
    """Spearman rank correlation of the inputs with each effect, largest |rho| on top, 95 % whiskers."""
    effects = list(dict.fromkeys(corr.effect))
    ncol = 2 if len(effects) > 1 else 1
    nrow = math.ceil(len(effects) / ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(6.4 * ncol, 0.35 * top * nrow + 1.0 * nrow), squeeze=False)
    for ax, eff in zip(axes.flat, effects):
        df = corr[corr.effect == eff].dropna(subset=["rho"])
        df = df.reindex(df.rho.abs().sort_values(ascending=True).index).tail(top)
        y = np.arange(len(df))
        colours = ["C3" if r > 0 else "C0" for r in df.rho]
        ax.barh(y, df.rho, color=colours, alpha=0.8)
        ax.errorbar(df.rho, y, xerr=[(df.rho - df.ci_low).clip(lower=0), (df.ci_high - df.rho).clip(lower=0)], fmt="none", ecolor="k", capsize=2, lw=0.8)
        ax.set_yticks(y, df.input, fontsize=8)
        ax.axvline(0, color="k", lw=0.8)
        ax.set_xlim(-1, 1)
        ax.set_title(f"effect: {eff}" + ("" if len(df) else " (no variation)"), fontsize=10)
        ax.set_xlabel("Spearman rho with the effect (red: raises it)", fontsize=8)
        ax.grid(alpha=0.3, axis="x")
    for ax in list(axes.flat)[len(effects):]:
        ax.axis("off")
    fig.tight_layout()
    return _png(fig)


AP_COLOURS = {"H": "#d9534f", "M": "#f0ad4e", "L": "#5cb85c"}


def pareto_data(rows: list[dict], top: int = 25) -> tuple[list, list, np.ndarray, np.ndarray]:
    """The Pareto chart's bars: row keys, APs and RPNs of the first ``top`` rated rows in the worksheet's order,
    and the cumulative share (%) of the RPN summed over all rated rows."""
    rated = [r for r in rows if r.get("AP") in AP_COLOURS and r.get("RPN")]
    total = sum(float(r["RPN"]) for r in rated)
    shown = rated[:top]
    rpn = np.array([float(r["RPN"]) for r in shown])
    return ([r["row_key"] for r in shown], [r["AP"] for r in shown], rpn,
            100.0 * np.cumsum(rpn) / total if total else rpn)


def pareto(rows: list[dict], top: int = 25) -> bytes:
    """Pareto chart of the rated rows in the worksheet's order (AP, then RPN): one bar per cause x effect row,
    its height the RPN and its colour the AP, with the cumulative share of the total RPN on the right axis.
    The order is the AP's, not the RPN's: the AIAG & VDA handbook ranks by AP, and the RPN orders rows within
    an AP class (a high-S row of AP H may have a smaller RPN than an M row)."""
    labels, aps, rpn, cumulative = pareto_data(rows, top)
    fig, ax = plt.subplots(figsize=(9.0, 3.8))
    if not labels:
        ax.text(0.5, 0.5, "no rated row", ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
        return _png(fig)
    x = np.arange(len(labels))
    ax.bar(x, rpn, color=[AP_COLOURS[a] for a in aps], edgecolor="#555", linewidth=0.5)
    ax.set_xticks(x, labels, rotation=70, ha="right", fontsize=7)
    ax.set_ylabel("RPN (S x O x D)")
    ax.set_title(f"Pareto of the {len(labels)} highest rows: by AP (colour: H red, M amber, L green), then RPN", fontsize=10)
    share = ax.twinx()
    share.plot(x, cumulative, "k.-", ms=4, lw=1)
    share.set_ylim(0, 105)
    share.set_ylabel("cumulative share of all RPN (%)")
    ax.grid(axis="y", alpha=0.3)
    return _png(fig)
