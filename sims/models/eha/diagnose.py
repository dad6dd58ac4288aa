"""``sims diagnose --model eha``: the diagnosis workflow of issue 7 on measured EHA runs.

    sims diagnose --model eha --data eha_3_3.csv                 # fit on the first move, hold out the second
    sims diagnose --model eha --data eha_3_3.csv --holdout eha_1_4.csv --holdout eha_5_2.csv
    sims diagnose --model eha --data eha_3_3.csv --data eha_5_2.csv   # fit on the first file(s), hold out the last

1. Read the file(s) (``data.py``: offsets, accumulator pressure, load level, all from the data).
2. Split: ``--holdout`` files are only predicted; without them one file is split in time between its
   two moves (the shared runs: a large move, a rest, a smaller move), several files hold out the last.
3. The bar: a black box (first-order lag + dead time from reference_m to position_m) fitted on the
   fitted part by least squares and scored on the held-out part.
4. Calibrate the baseline (``calibrate.BASELINE``) on the fitted part: position and both pressures.
5. What the baseline gets wrong: held-out residuals, per segment of the test (extension ramp, hold,
   retraction ramp, rest), with their signature.
6. Candidate effects (``calibrate.CANDIDATES``), greedy forward selection scored on the held-out part
   (``calibrate.diagnose``); the verdict is the first effect adopted, ``unexplained`` if none.
7. The gain: held-out position and pressure RMSE of baseline and extended model, next to the black box.

Only the held-out part of a file that is split in time is kept out of the estimation: its load level
and the controller's gains are estimated on the fitted part. A held-out *file*'s load level (the
loading circuit's setting, which the files do not record) is estimated from its own ramp pressures,
the one piece of information taken from a held-out run.
"""
from __future__ import annotations

import base64
import dataclasses
import html
import io
import json
import time
from pathlib import Path

import numpy as np

from ...parameters import InputError
from ...traces import atomic_write_bytes
from . import calibrate as C
from .data import RAMP_SPEED_M_S, Run, controller_from_data, read_run

MOVE_THRESHOLD_M = 1e-5


def moves(run: Run) -> list[tuple[float, float]]:
    """(start, end) times of each excursion of the reference away from its initial value."""
    away = np.abs(run.reference_m - run.reference_m[0]) > MOVE_THRESHOLD_M
    edges = np.flatnonzero(np.diff(away.astype(int)))
    starts = [run.time_s[i + 1] for i in edges if not away[i]]
    ends = [run.time_s[i + 1] for i in edges if away[i]]
    if away[0]:
        starts = [run.time_s[0]] + starts
    if away[-1]:
        ends = ends + [run.time_s[-1]]
    return list(zip(starts, ends))


def time_split(run: Run, path: str) -> float:
    """Midway between the end of the first move and the start of the second."""
    m = moves(run)
    if len(m) < 2:
        raise InputError(f"{path}: column 'reference_m': one move only; a single file needs two moves (fit on the first, "
                         "hold out the second) - or give a second file to hold out")
    return 0.5 * (m[0][1] + m[1][0])


def segments(run: Run) -> dict:
    """Masks of the test's segments from the reference (the signature of an effect shows in one of them)."""
    rate = run.reference_rate()
    ext = rate > RAMP_SPEED_M_S
    ret = rate < -RAMP_SPEED_M_S
    moving = np.abs(rate) > RAMP_SPEED_M_S
    high = run.reference_m > run.reference_m[0] + MOVE_THRESHOLD_M
    return {"extension ramp": ext, "retraction ramp": ret, "hold (extended)": high & ~moving,
            "rest (retracted)": ~high & ~moving}


def _controller(runs: list[Run], windows: list[np.ndarray]) -> dict:
    """Controller gains identified on the fitted samples only (``data.controller_from_data``)."""
    if not any(np.isfinite(r.motor_cmd[w]).any() for r, w in zip(runs, windows)):
        return {}  # no motor_cmd column: the parameter table's controller defaults
    clipped = [dataclasses.replace(r, reference_m=r.reference_m[w], position_m=r.position_m[w], motor_cmd=r.motor_cmd[w])
               for r, w in zip(runs, windows)]
    return controller_from_data(clipped)


def diagnose_files(paths: list[str], holdout: list[str] = (), max_effects: int = 3, log=None) -> dict:
    """The whole workflow on measured files; returns a JSON-able dict (plus ``_traces`` for the plots).

    ``paths`` are fitted; ``holdout`` files are only predicted. Without holdout files a single fitted
    file is split in time, and several fitted files hold out the last of them.
    """
    t_start = time.perf_counter()
    log = log or (lambda *_a, **_k: None)
    runs = []
    paths = list(paths)
    holdout = list(holdout)
    for p in paths + holdout:
        run = read_run(p)
        if any(r.name == run.name for r in runs):
            raise InputError(f"--data: {p} given twice (or two files with the same name)")
        runs.append(run)
    by_name = {r.name: r for r in runs}
    if holdout:
        n_fit = len(paths)
        fit_parts = C.whole_runs([r.name for r in runs[:n_fit]])
        held_parts = C.whole_runs([r.name for r in runs[n_fit:]])
        windows = {}
        mode = f"fitted on {', '.join(r.name for r in runs[:n_fit])}, held out {', '.join(r.name for r in runs[n_fit:])}"
    elif len(runs) == 1:
        run = runs[0]
        split = time_split(run, paths[0])
        fit_parts = [C.Part(run.name, C.WARMUP_S, split)]
        held_parts = [C.Part(run.name, split, float("inf"))]
        windows = {run.name: (0.0, split)}
        mode = f"one file, split in time at {split:.2f} s: fitted on the first move, held out the second"
    else:
        fit_parts = C.whole_runs([r.name for r in runs[:-1]])
        held_parts = C.whole_runs([runs[-1].name])
        windows = {}
        mode = f"fitted on {', '.join(r.name for r in runs[:-1])}, held out {runs[-1].name}"
    fit_windows = [(by_name[p.run].time_s >= p.t0_s) & (by_name[p.run].time_s < p.t1_s) for p in fit_parts]
    controller = _controller([by_name[p.run] for p in fit_parts], fit_windows)
    problem = C.Problem(runs, controller, windows)
    log(f"sims diagnose --model eha: {mode}")

    bb = C.fit_black_box_parts(by_name, fit_parts)
    bb_held = {p.label(): C.black_box_rmse(by_name, p, bb) for p in held_parts}
    bb["heldout_position_rmse_m"] = float(np.mean(list(bb_held.values())))
    bb["heldout_parts"] = bb_held
    log(f"  black box: T = {bb['time_constant_s'] * 1e3:.1f} ms, dead time {bb['delay_s'] * 1e3:.1f} ms; held-out position RMSE "
        f"{bb['heldout_position_rmse_m'] * 1e3:.3f} mm")

    d = C.diagnose(problem, fit_parts, held_parts, max_effects, log=log)
    base_v, ext_v = d["baseline"]["values"], d["extended"]["values"]

    # 5. residuals per segment of the held-out part, before and after
    traces, seg_table = [], {}
    for run in runs:
        sim = problem.simulate(run.name, [base_v, ext_v], every=1)
        t = sim["time_s"]
        meas = problem.measured(run.name, t)
        ybb = np.interp(t, run.time_s, C.black_box_response(run, bb["time_constant_s"], bb["delay_s"]))
        held = np.zeros(t.size, bool)
        fitm = np.zeros(t.size, bool)
        for p in held_parts:
            if p.run == run.name:
                held |= (t >= p.t0_s) & (t < p.t1_s)
        for p in fit_parts:
            if p.run == run.name:
                fitm |= (t >= p.t0_s) & (t < p.t1_s)
        segs = {k: np.interp(t, run.time_s, v.astype(float)) > 0.5 for k, v in segments(run).items()}
        if held.any():
            for which, j in (("baseline", 0), ("extended", 1)):
                tab = seg_table.setdefault(which, {})
                for name, m in segs.items():
                    mm = m & held
                    if mm.sum() < 50:
                        continue
                    row = tab.setdefault(name, {"n": 0, "position_sq": 0.0, "p1_sq": 0.0, "p2_sq": 0.0, "position_mean": 0.0})
                    e = sim["lvdt_position_m"][j, mm] - meas["position_m"][mm]
                    row["n"] += int(mm.sum())
                    row["position_sq"] += float(np.sum(e ** 2))
                    row["position_mean"] += float(np.sum(e))
                    row["p1_sq"] += float(np.sum((sim["p1_pa"][j, mm] - meas["p1_pa"][mm]) ** 2))
                    row["p2_sq"] += float(np.sum((sim["p2_pa"][j, mm] - meas["p2_pa"][mm]) ** 2))
        traces.append({"run": run.name, "time_s": t, "reference_m": np.interp(t, run.time_s, run.reference_m),
                       "measured": meas, "black_box": ybb, "held": held, "fit": fitm,
                       "baseline": {k: sim[k][0] for k in ("lvdt_position_m", "p1_pa", "p2_pa")},
                       "extended": {k: sim[k][1] for k in ("lvdt_position_m", "p1_pa", "p2_pa")}})
    by_segment = {which: {name: {"position_rmse_m": float(np.sqrt(r["position_sq"] / r["n"])),
                                 "position_mean_m": r["position_mean"] / r["n"],
                                 "p1_rmse_pa": float(np.sqrt(r["p1_sq"] / r["n"])), "p2_rmse_pa": float(np.sqrt(r["p2_sq"] / r["n"])),
                                 "seconds": r["n"] * C.DT_S}
                          for name, r in tab.items()} for which, tab in seg_table.items()}

    pos_b = d["baseline"]["heldout"]["position_rmse_m"]
    pos_e = d["extended"]["heldout"]["position_rmse_m"]
    return {
        "model": "eha",
        "data": [str(p) for p in paths + holdout],
        "split": mode,
        "fit_parts": d["fit_parts"],
        "heldout_parts": d["heldout_parts"],
        "controller": controller or "parameter table defaults (no motor_cmd in the fitted part)",
        "black_box": bb,
        "baseline": {**d["baseline"], "heldout_by_segment": by_segment.get("baseline", {})},
        "extended": {**d["extended"], "heldout_by_segment": by_segment.get("extended", {})},
        "cause": d["cause"],
        "cause_meaning": C.WHAT.get(d["cause"], {"none": "the baseline explains the held-out data within its noise"}.get(
            d["cause"], "structure left that no candidate removes by the margin")),
        "noise_cost": d["noise_cost"],
        "adopt_margin_pct": 100.0 * C.ADOPT_MARGIN,
        "rounds": d["rounds"],
        "gain_pct": d["gain_pct"],
        "position_gain_pct": d["position_gain_pct"],
        "beats_black_box": bool(pos_e < bb["heldout_position_rmse_m"]),
        "position_vs_black_box_pct": 100.0 * (pos_e / bb["heldout_position_rmse_m"] - 1.0),
        "baseline_position_vs_black_box_pct": 100.0 * (pos_b / bb["heldout_position_rmse_m"] - 1.0),
        "timing": {"seconds": time.perf_counter() - t_start, "variant_simulations": problem.n_sim, "dt_s": C.DT_S},
        "_traces": traces,
    }


def public(result: dict) -> dict:
    return {k: v for k, v in result.items() if not k.startswith("_")}


def to_json(result: dict) -> str:
    return json.dumps(public(result), indent=1, default=float)


def text(result: dict) -> str:
    b, e, bb = result["baseline"], result["extended"], result["black_box"]
    mm = 1e3
    L = [f"sims diagnose: model eha, data {', '.join(result['data'])}", f"  {result['split']}",
         f"  fitted: {', '.join(result['fit_parts'])}; held out: {', '.join(result['heldout_parts'])}"]
    L.append(f"0. the bar: black box (lag {bb['time_constant_s'] * 1e3:.1f} ms + dead time {bb['delay_s'] * 1e3:.1f} ms), "
             f"held-out position RMSE {bb['heldout_position_rmse_m'] * mm:.3f} mm (no pressures)")
    ctl = result["controller"]
    L.append("   controller: " + (ctl if isinstance(ctl, str) else
             f"{ctl['controller_gain_cmd_m'] / 1e3:.0f} counts/mm, retraction x {ctl['controller_retract_gain_ratio']:.2f}, "
             f"saturation {ctl['controller_saturation_cmd']:.0f} counts (from motor_cmd on the fitted part)"))
    L.append("1. calibrated baseline: " + ", ".join(f"{n} = {v:.3g} +- {b['sd'][n]:.2g}" for n, v in b["values"].items()))
    if b["at_bound"]:
        L.append(f"   at the bound of its fitted range: {', '.join(b['at_bound'])}")
    h = b["heldout"]
    for which, sc in (("baseline", h), ("extended model", e["heldout"])):
        if sc["failed"]:
            L.append(f"   WARNING: the {which} failed numerically on a held-out part: its RMSE there is not a result")
    L.append(f"2. baseline on the held-out part: position RMSE {h['position_rmse_m'] * mm:.3f} mm, pressures "
             f"{h['pressure_rmse_pa'] / 1e5:.2f} bar (mean of p1, p2); cost J {h['cost']:.2f} against {result['noise_cost']:.2f} "
             "from the sensors' noise alone (0.05 mm = 1 bar = 1 unit); by segment:")
    for name, s in b["heldout_by_segment"].items():
        L.append(f"   {name:18s} {s['seconds']:5.1f} s  position RMSE {s['position_rmse_m'] * mm:6.3f} mm (mean {s['position_mean_m'] * mm:+.3f})"
                 f"  p1 {s['p1_rmse_pa'] / 1e5:5.2f} bar  p2 {s['p2_rmse_pa'] / 1e5:5.2f} bar")
    L.append(f"3. candidates, greedy forward selection (adopted when the held-out cost J falls by >= {result['adopt_margin_pct']:.0f} %):")
    for rnd in result["rounds"]:
        L.append(f"   on top of [{', '.join(rnd['on_top_of']) or 'baseline'}]:")
        for r in rnd["ranking"]:
            ps = ", ".join(f"{k} = {v:.3g}" for k, v in r["params"].items())
            L.append(f"     {r['effect']:21s} J {r['heldout_cost']:8.2f} ({r['gain_pct']:+6.1f} %)  position "
                     f"{r['heldout_position_rmse_m'] * mm:.3f} mm ({r['position_gain_pct']:+5.1f} %)  pressures "
                     f"{r['heldout_pressure_rmse_pa'] / 1e5:5.2f} bar  {ps}{'' if r['fitted'] else '  [scan only]'}")
    L.append(f"   verdict: {result['cause']} - {result['cause_meaning']}")
    if len(e["effects"]) > 1:
        L.append(f"   further adopted: {', '.join(e['effects'][1:])}")
    he = e["heldout"]
    L.append(f"4. extended model ({' + '.join(e['effects']) or 'none adopted'}): held-out position RMSE {he['position_rmse_m'] * mm:.3f} mm "
             f"(baseline {h['position_rmse_m'] * mm:.3f}, gain {result['position_gain_pct']:.1f} %), pressures {he['pressure_rmse_pa'] / 1e5:.2f} bar "
             f"(baseline {h['pressure_rmse_pa'] / 1e5:.2f}); held-out cost J gain {result['gain_pct']:.1f} %")
    for part, s in he["parts"].items():
        L.append(f"   {part}: position {s['position_rmse_m'] * mm:.3f} mm, p1 {s['p1_rmse_pa'] / 1e5:.2f} bar, p2 {s['p2_rmse_pa'] / 1e5:.2f} bar")
    verdict = "beats" if result["beats_black_box"] else "does NOT beat"
    L.append(f"5. against the bar: the extended model {verdict} the black box on held-out position "
             f"({he['position_rmse_m'] * mm:.3f} vs {bb['heldout_position_rmse_m'] * mm:.3f} mm, {result['position_vs_black_box_pct']:+.1f} %) "
             "and predicts both chamber pressures")
    tm = result["timing"]
    L.append(f"   ({tm['seconds']:.0f} s, {tm['variant_simulations']} variant simulations at dt {tm['dt_s'] * 1e3:g} ms)")
    return "\n".join(L)


def figure_png(result: dict) -> bytes:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    trs = result["_traces"]
    fig, axes = plt.subplots(5, len(trs), figsize=(7 * len(trs) + 4, 13), sharex="col", squeeze=False)
    ext = " + ".join(result["extended"]["effects"]) or "none"
    for c, tr in enumerate(trs):
        ax = axes[:, c]
        t = tr["time_s"]
        for a in ax:
            if tr["held"].any():
                a.axvspan(t[tr["held"]][0], t[tr["held"]][-1], color="0.93", lw=0)
        ax[0].plot(t, tr["reference_m"] * 1e3, "k:", lw=0.8, label="reference")
        ax[0].plot(t, tr["measured"]["position_m"] * 1e3, "k", lw=1.2, label="measured")
        ax[0].plot(t, tr["black_box"] * 1e3, color="tab:gray", lw=0.8, label="black box")
        ax[0].plot(t, tr["baseline"]["lvdt_position_m"] * 1e3, color="tab:blue", lw=0.8, label="baseline")
        ax[0].plot(t, tr["extended"]["lvdt_position_m"] * 1e3, color="tab:red", lw=0.8, label=f"extended ({ext})")
        ax[0].set_ylabel("position [mm]")
        for k, ch in enumerate(("p1_pa", "p2_pa")):
            a = ax[1 + k]
            a.plot(t, tr["measured"][ch] / 1e5, "k", lw=0.4, alpha=0.5, label="measured")
            a.plot(t, tr["baseline"][ch] / 1e5, color="tab:blue", lw=0.8, label="baseline")
            a.plot(t, tr["extended"][ch] / 1e5, color="tab:red", lw=0.8, label="extended")
            a.set_ylabel(f"{ch[:2]} [bar]")
        r_bb = (tr["black_box"] - tr["measured"]["position_m"]) * 1e3
        ax[3].plot(t, r_bb, color="tab:gray", lw=0.6, label="black box")
        ax[3].plot(t, (tr["baseline"]["lvdt_position_m"] - tr["measured"]["position_m"]) * 1e3, color="tab:blue", lw=0.6, label="baseline")
        ax[3].plot(t, (tr["extended"]["lvdt_position_m"] - tr["measured"]["position_m"]) * 1e3, color="tab:red", lw=0.6, label="extended")
        ax[3].set_ylabel("position residual\n(model - measured) [mm]")
        for ch, style in (("p1_pa", "-"), ("p2_pa", "--")):
            ax[4].plot(t, (tr["baseline"][ch] - tr["measured"][ch]) / 1e5, color="tab:blue", lw=0.5, ls=style, label=f"baseline {ch[:2]}")
            ax[4].plot(t, (tr["extended"][ch] - tr["measured"][ch]) / 1e5, color="tab:red", lw=0.5, ls=style, label=f"extended {ch[:2]}")
        ax[4].set_ylabel("pressure residual [bar]")
        ax[4].set_xlabel("time [s] (grey band: held out)")
        ax[0].set_title(tr["run"], fontsize=10)
        for a in ax:
            a.grid(alpha=0.3)
            a.legend(fontsize=7, loc="upper right")
    fig.suptitle(f"sims diagnose --model eha: verdict {result['cause']}; {result['split']}", fontsize=10)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=75)
    plt.close(fig)
    return buf.getvalue()


def write(result: dict, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    png = figure_png(result)
    paths = [out / "diagnosis.json", out / "diagnosis.png", out / "report.html"]
    atomic_write_bytes(paths[0], to_json(result).encode())
    atomic_write_bytes(paths[1], png)
    page = ("<!doctype html><html><head><meta charset='utf-8'><title>sims diagnose - eha</title>"
            "<style>body{font-family:sans-serif;max-width:1400px;margin:1em auto}pre{background:#f6f6f6;padding:1em;"
            "overflow-x:auto;font-size:12px}</style></head><body>"
            f"<h1>sims diagnose --model eha: verdict <code>{html.escape(result['cause'])}</code></h1>"
            f"<p>{html.escape(result['cause_meaning'])}</p><pre>{html.escape(text(result))}</pre>"
            f"<img style='width:100%' src='data:image/png;base64,{base64.b64encode(png).decode()}'>"
            "<p>Data of the shared runs: ivliev123/Electro-Hydraulic-Actuator (4_ANALIZE_DATA/DATA_Experiment).</p>"
            "</body></html>")
    atomic_write_bytes(paths[2], page.encode())
    return paths
