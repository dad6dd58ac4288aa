"""The diagnosis as text (terminal), JSON, a YAML override for campaigns, and an HTML page with PNG plots."""
from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np
import yaml

from ..traces import atomic_write_bytes

UNITS = {"position_m": (1e6, "um"), "force_n": (1.0, "N"), "p_sec_pa": (1e-5, "bar"), "p_supply_pa": (1e-5, "bar"),
         "p1_pa": (1e-5, "bar"), "p2_pa": (1e-5, "bar")}


def public(result: dict) -> dict:
    """The JSON object: everything but the traces."""
    return {k: v for k, v in result.items() if not k.startswith("_")}


def to_json(result: dict) -> str:
    return json.dumps(public(result), indent=1, default=float)


def _fmt(v: float) -> str:
    return f"{v:.4g}"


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
        lines.append(f"   {r['effect']:22s} score {r['score']:10.0f}  position RMSE {r['heldout_rmse'] * 1e6:9.3g} um  "
                     f"slow error {r['structure']:7.2f} sd  {'fitted' if r['fitted'] else 'scan only'}  {ps}")
    ru = result["runner_up"]
    lines.append(f"   verdict: {result['cause']}" + (f"; runner-up {ru['effect']}, {ru['score_gap']:.0f} score units behind"
                                                     if "score_gap" in ru else f"; best candidate {ru['effect']}"))
    if e["effect"]:
        lines.append(f"4. extended model ({e['effect']}): " + ", ".join(
            f"{n} = {_fmt(result['ranking'][0]['params'][n])} +- {_fmt(result['ranking'][0]['params_sd'].get(n, float('nan')))}"
            for n in result["ranking"][0]["params"]))
    lines.append(f"   held-out position RMSE {b['heldout_rmse'] * 1e6:.3g} um -> {e['heldout_rmse'] * 1e6:.3g} um: gain {result['gain_pct']:.1f} %")
    lines.append(f"   ({result['timing']['seconds']:.1f} s, {result['timing']['variant_simulations']} variant simulations, {result['timing']['solver']})")
    return "\n".join(lines)


def override_yaml(result: dict) -> str:
    head = (f"# sims diagnose: {result['model']} calibrated on {', '.join(result['data'])}; cause {result['cause']}, "
            f"held-out position RMSE gain {result['gain_pct']:.1f} %\n# include from a campaign: include: override.yaml\n")
    return head + yaml.safe_dump({"parameters": {k: float(v) for k, v in result["override"].items()}}, sort_keys=False)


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


def write(result: dict, out: Path) -> list[Path]:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    p = out / "diagnosis.json"
    atomic_write_bytes(p, to_json(result).encode())
    written.append(p)
    p = out / "override.yaml"
    atomic_write_bytes(p, override_yaml(result).encode())
    written.append(p)
    png = out / "diagnosis.png"
    if "_traces" in result:
        plot(result, png)
        written.append(png)
    page = ("<!doctype html><meta charset='utf-8'><title>sims diagnose</title>"
            "<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto}pre{font-size:12px;white-space:pre-wrap}</style>"
            f"<h1>sims diagnose: {html.escape(result['cause'])}</h1>"
            f"<p>held-out position RMSE {result['baseline']['heldout_rmse'] * 1e6:.3g} um &rarr; "
            f"{result['extended']['heldout_rmse'] * 1e6:.3g} um, gain {result['gain_pct']:.1f} %</p>"
            + ("<img src='diagnosis.png' style='width:100%'>" if png.exists() else "")
            + f"<pre>{html.escape(text(result))}</pre><p>Override for campaigns: <code>override.yaml</code>; "
            "full result: <code>diagnosis.json</code>.</p>")
    p = out / "report.html"
    atomic_write_bytes(p, page.encode())
    written.append(p)
    return written
