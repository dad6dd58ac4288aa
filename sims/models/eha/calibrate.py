"""Calibrate the ``eha`` model on measured runs, beat the black box, and name what the baseline misses.

``python -m sims.models.eha.calibrate [--data-dir ../shared/data/eha] [--out sims/models/eha/calibrated.json]``

1. Black box (the bar): first-order lag + dead time from reference_m to position_m, two parameters
   fitted by least squares, per run (in-sample) and fitted on one run and applied to the others.
2. Baseline: the physical model's uncertain parameters (motor gain, lag and droop, pump slip, viscous
   friction, load-circuit stiffness, effective bulk modulus; log-scaled) fitted by
   ``scipy.optimize.least_squares`` on one run (position and both pressures), the finite-difference
   Jacobian evaluated as one batched kernel call of n + 1 parameter sets per run.
3. Diagnosis: for each candidate effect of the vocabulary the model expresses (kernel extensions,
   off by default) the baseline parameters plus the effect's own are refitted on the fit run and
   scored on the held-out runs (position RMSE). Greedy forward selection: the best candidate is
   adopted if it lowers the held-out position RMSE by at least ``ADOPT_MARGIN`` (10 %); then the
   remaining candidates are tried on top of it, and so on. The verdict is the first adopted effect.
This is the workflow of `sims diagnose` (issue 7), done here for the eha model until that tool
drives models with their own position loop (reference_m).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import lfilter

from ...simulate import metric_settings, run_kernel
from .data import Run, controller_from_data, read_run, run_conditions
from .parameters import TABLE

DT_S = 2e-4
FIT_EVERY = 50            # residual sample every 50 steps = 10 ms
WARMUP_S = 0.5
POSITION_SCALE_M = 5e-5   # residual units: 0.05 mm of position ...
PRESSURE_SCALE_PA = 1e5   # ... weighs as much as 1 bar of pressure
ADOPT_MARGIN = 0.10       # an effect is adopted if it cuts the held-out position RMSE by >= 10 %
RUN_NAMES = ("eha_1_4", "eha_3_3", "eha_5_2")
FIT_RUN = "eha_3_3"
DEFAULT_OUT = Path(__file__).with_name("calibrated.json")

# Baseline parameters fitted as value = start exp(x), |x| <= bound (log scale: all positive, orders uncertain);
# the start is the parameter table's default (its estimate), the bound how far the data may move it.
BASELINE = {
    "motor_speed_per_cmd_rad_s": 1.0,      # within e^1 of the ramp-flow estimate
    "motor_time_constant_s": 1.5,
    "motor_droop_rad_s_pa": 3.0,
    "pump_internal_leakage_m3_s_pa": 3.0,
    "viscous_friction_n_s_m": 2.0,
    "load_stiffness_n_m": 2.0,
    "bulk_modulus_pa": 1.0,                # 7e7-5e8 Pa: oil with rubber hoses (Watton 2009, ch. 2: hoses cut beta by 2-10x)
    "makeup_conductance_m3_s_pa": 2.0,
}
# effect -> {parameter: (start, unit, lo, hi)}: value = start + unit x, within the table's range.
CANDIDATES = {
    "coulomb_friction": {"friction_coulomb_n": (0.0, 200.0, 0.0, 4000.0)},
    "stiction": {"friction_breakaway_n": (0.0, 300.0, 0.0, 8000.0)},
    "spool_deadband": {"motor_deadband_cmd": (0.0, 50.0, 0.0, 800.0)},
    "internal_leakage": {"piston_leakage_m3_s_pa": (0.0, 1e-12, 0.0, 5e-11)},
    "transport_delay": {"command_delay_s": (0.0, 0.01, 0.0, 0.3)},
    "decalibration": {"sensor_offset_m": (0.0, 1e-4, -2e-3, 2e-3)},
    "load_circuit_air": {"load_gas_volume_m3": (0.0, 5e-7, 0.0, 2e-5)},
    "load_circuit_leakage": {"load_leakage_m3_s_pa": (0.0, 2e-15, 0.0, 1e-12)},
}
WHAT = {"spool_deadband": "motor/pump dead band (no rotation below a command level): the pump-controlled form of a spool deadband"}


# --- black box ------------------------------------------------------------------------------------------
def black_box_response(run: Run, time_constant_s: float, delay_s: float) -> np.ndarray:
    """y' = (r(t - delay) - y) / T, exact discretisation on the sample grid (zero-order hold)."""
    dt = float(np.median(np.diff(run.time_s)))
    r = np.interp(run.time_s - delay_s, run.time_s, run.reference_m, left=run.reference_m[0])
    a = np.exp(-dt / max(time_constant_s, 1e-6))
    return lfilter([1.0 - a], [1.0, -a], r, zi=[a * run.reference_m[0]])[0]


def fit_black_box(run: Run) -> dict:
    m = run.time_s >= WARMUP_S
    sol = least_squares(lambda x: (black_box_response(run, x[0], x[1]) - run.position_m)[m], [0.1, 0.05],
                        bounds=([1e-3, 0.0], [2.0, 1.0]), x_scale=[0.05, 0.05])
    return {"time_constant_s": float(sol.x[0]), "delay_s": float(sol.x[1])}


def rmse(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


# --- physical model -------------------------------------------------------------------------------------------
class Problem:
    """Runs, their conditions and batched simulation of parameter sets on them."""

    def __init__(self, runs: list[Run], controller: dict):
        self.runs = {r.name: r for r in runs}
        self.controller = controller
        self.names = TABLE.names
        self.n_sim = 0

    def base_column(self, run: Run, values: dict) -> np.ndarray:
        viscous = values.get("viscous_friction_n_s_m", TABLE.by_name["viscous_friction_n_s_m"].default)
        over = {**self.controller, **run_conditions(run, viscous), **values}
        return TABLE.build(1, over)[:, 0]

    def simulate(self, run_name: str, sets: list[dict], every: int = FIT_EVERY) -> dict:
        """Outputs of each parameter set on one run: {output: (n_sets, n_samples)} plus the sample times and status."""
        run = self.runs[run_name]
        P = np.stack([self.base_column(run, s) for s in sets], axis=1)
        prof = run.profile()
        n = P.shape[1]
        block = 4 if n <= 4 else 8 if n <= 16 else 16
        _m, status, _c, tr = run_kernel("eha", np.ascontiguousarray(P), prof, DT_S, metric_settings(prof, model="eha"),
                                        tuple(range(n)), every, block)
        self.n_sim += n
        from . import MODEL
        t = np.arange(tr.shape[2]) * DT_S * every
        out = {name: tr[:, i] for i, name in enumerate(MODEL.output_names)}
        out["time_s"] = t
        out["status"] = status
        return out

    def measured(self, run_name: str, t: np.ndarray) -> dict:
        run = self.runs[run_name]
        idx = np.clip(np.round(t / np.median(np.diff(run.time_s))).astype(int), 0, run.time_s.size - 1)
        return {"position_m": run.position_m[idx], "p1_pa": run.p1_pa[idx], "p2_pa": run.p2_pa[idx]}

    def residuals(self, run_names, sets: list[dict], channels=("position_m", "p1_pa", "p2_pa")) -> np.ndarray:
        rows = []
        for name in run_names:
            sim = self.simulate(name, sets)
            meas = self.measured(name, sim["time_s"])
            m = sim["time_s"] >= WARMUP_S
            for ch in channels:
                scale = POSITION_SCALE_M if ch == "position_m" else PRESSURE_SCALE_PA
                model = sim["lvdt_position_m" if ch == "position_m" else ch]
                r = (model[:, m] - meas[ch][m]) / scale
                r[sim["status"] != 0] = 1e3
                r[~np.isfinite(r)] = 1e3
                rows.append(r)
        return np.concatenate(rows, axis=1)

    def scores(self, run_name: str, sets: list[dict]) -> list[dict]:
        """Position RMSE [m] and pressure RMSE [Pa] at every 1 ms sample after the warm-up, per set."""
        sim = self.simulate(run_name, sets, every=5)
        meas = self.measured(run_name, sim["time_s"])
        m = sim["time_s"] >= WARMUP_S
        return [{"position_rmse_m": rmse(sim["lvdt_position_m"][j, m], meas["position_m"][m]),
                 "p1_rmse_pa": rmse(sim["p1_pa"][j, m], meas["p1_pa"][m]),
                 "p2_rmse_pa": rmse(sim["p2_pa"][j, m], meas["p2_pa"][m]),
                 "failed": bool(sim["status"][j])} for j in range(len(sets))]


def _knobs(effects: list[str]) -> list[tuple]:
    """(parameter, kind, start, unit, lo, hi) of the baseline plus the effects' parameters."""
    out = [(n, "log", TABLE.by_name[n].default, 1.0, -bound, bound) for n, bound in BASELINE.items()]
    for e in effects:
        for n, (start, unit, lo, hi) in CANDIDATES[e].items():
            out.append((n, "lin", start, unit, (lo - start) / unit, (hi - start) / unit))
    return out


def _values(knobs, x) -> dict:
    return {k[0]: (k[2] * float(np.exp(xi)) if k[1] == "log" else k[2] + k[3] * float(xi)) for k, xi in zip(knobs, x)}


def fit(problem: Problem, run_names, effects: list[str], start: dict | None = None, max_nfev: int = 20) -> dict:
    """Least-squares fit of the baseline (+ effects) on ``run_names``; the Jacobian is one batched call."""
    knobs = _knobs(effects)
    lo = np.array([k[4] for k in knobs])
    hi = np.array([k[5] for k in knobs])
    x0 = np.zeros(len(knobs))
    for i, k in enumerate(knobs):
        if start and k[0] in start:
            x0[i] = np.log(start[k[0]] / k[2]) if k[1] == "log" else (start[k[0]] - k[2]) / k[3]
    # effects start a little inside their range (a zero-gradient start at exactly "off" can stall)
    for i, k in enumerate(knobs):
        if k[1] == "lin" and not (start and k[0] in start):
            x0[i] = min(max(1.0, lo[i]), hi[i])
    x0 = np.clip(x0, lo + 1e-6, hi - 1e-6)
    cache = {}
    step = 0.02

    def fun(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = problem.residuals(run_names, [_values(knobs, x)])[0]
        return cache[key]

    def jac(x):
        h = np.where(x + step <= hi, step, -step)
        X = [x] + [x + h[i] * np.eye(len(x))[i] for i in range(len(x))]
        R = problem.residuals(run_names, [_values(knobs, xx) for xx in X])
        return ((R[1:] - R[0][None, :]) / h[:, None]).T

    sol = least_squares(fun, x0, jac=jac, bounds=(lo, hi), method="trf", x_scale=1.0, ftol=1e-4, xtol=1e-4, max_nfev=max_nfev)
    J = sol.jac
    dof = max(sol.fun.size - len(x0), 1)
    cov = np.linalg.pinv(J.T @ J) * float(np.sum(sol.fun ** 2) / dof)
    values = _values(knobs, sol.x)
    sd = {}
    for i, k in enumerate(knobs):
        s = float(np.sqrt(max(cov[i, i], 0.0)))
        sd[k[0]] = values[k[0]] * s if k[1] == "log" else abs(k[3]) * s
    return {"effects": list(effects), "values": values, "sd": sd, "cost": float(np.mean(sol.fun ** 2)),
            "nfev": int(sol.nfev)}


def heldout(problem: Problem, names, sets: list[dict]) -> list[dict]:
    """Per set: per-run scores and the mean held-out position RMSE."""
    per = {n: problem.scores(n, sets) for n in names}
    return [{"runs": {n: per[n][j] for n in names},
             "position_rmse_m": float(np.mean([per[n][j]["position_rmse_m"] for n in names]))} for j in range(len(sets))]


def diagnose(problem: Problem, fit_run: str, max_effects: int = 2, log=print) -> dict:
    """Calibrate the baseline on ``fit_run``, then greedy forward selection of effects scored on the other runs."""
    fit_runs = fit_run.split("+")
    others = [n for n in problem.runs if n not in fit_runs]
    base = fit(problem, fit_runs, [])
    base_score = heldout(problem, others, [base["values"]])[0]
    log(f"  baseline on {fit_run}: held-out position RMSE {base_score['position_rmse_m'] * 1e3:.3f} mm")
    adopted, current, current_score = [], base, base_score
    rounds = []
    while len(adopted) < max_effects:
        tried = {}
        for effect in CANDIDATES:
            if effect in adopted:
                continue
            tried[effect] = fit(problem, fit_runs, adopted + [effect], start=current["values"])
        names = list(tried)
        scores = heldout(problem, others, [tried[e]["values"] for e in names])
        ranking = sorted(({"effect": e, "heldout_position_rmse_m": s["position_rmse_m"], "params":
                           {k: tried[e]["values"][k] for k in CANDIDATES[e]}, "sd": {k: tried[e]["sd"][k] for k in CANDIDATES[e]},
                           "gain_pct": 100.0 * (1.0 - s["position_rmse_m"] / current_score["position_rmse_m"]),
                           "fit": tried[e], "score": s} for e, s in zip(names, scores)), key=lambda r: r["heldout_position_rmse_m"])
        for r in ranking:
            log(f"    + {r['effect']:<17s} held-out {r['heldout_position_rmse_m'] * 1e3:.3f} mm ({r['gain_pct']:+.1f} %)")
        best = ranking[0]
        rounds.append({"on_top_of": list(adopted), "ranking": [{k: v for k, v in r.items() if k not in ("fit", "score")} for r in ranking]})
        if best["gain_pct"] < 100.0 * ADOPT_MARGIN:
            break
        adopted.append(best["effect"])
        current, current_score = best["fit"], best["score"]
    return {"fit_run": fit_run, "heldout_runs": others, "baseline": {"values": base["values"], "sd": base["sd"], "heldout": base_score},
            "extended": {"effects": adopted, "values": current["values"], "sd": current["sd"], "heldout": current_score},
            "cause": adopted[0] if adopted else "unexplained", "rounds": rounds,
            "gain_pct": 100.0 * (1.0 - current_score["position_rmse_m"] / base_score["position_rmse_m"])}


def load_problem(data_dir: str | Path) -> Problem:
    runs = [read_run(Path(data_dir) / f"{n}.csv") for n in RUN_NAMES]
    return Problem(runs, controller_from_data(runs))


def load_calibrated(path: str | Path = DEFAULT_OUT) -> dict:
    return json.loads(Path(path).read_text())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sims.models.eha.calibrate", description=__doc__.split("\n\n")[0])
    ap.add_argument("--data-dir", default=str(Path(__file__).resolve().parents[4] / "shared" / "data" / "eha"))
    ap.add_argument("--out", default=str(DEFAULT_OUT))
    ap.add_argument("--fit-runs", default=",".join(RUN_NAMES) + ",eha_1_4+eha_5_2", help="comma-separated fit runs, each fitted in turn (a+b: fitted together); the others are held out")
    ap.add_argument("--max-effects", type=int, default=2)
    args = ap.parse_args(argv)
    t0 = time.time()
    problem = load_problem(args.data_dir)
    out = {"controller": problem.controller, "conditions": {n: run_conditions(r, 0.0) for n, r in problem.runs.items()},
           "black_box": {}, "diagnoses": {}}
    for name, run in problem.runs.items():
        bb = fit_black_box(run)
        out["black_box"][name] = {**bb, "rmse_m": rmse(black_box_response(run, **bb)[run.time_s >= WARMUP_S],
                                                        run.position_m[run.time_s >= WARMUP_S])}
        print(f"black box {name}: T = {bb['time_constant_s'] * 1e3:.1f} ms, delay = {bb['delay_s'] * 1e3:.1f} ms, "
              f"RMSE {out['black_box'][name]['rmse_m'] * 1e3:.3f} mm (fitted on itself)")
    for fit_run in args.fit_runs.split(","):
        fit_runs = fit_run.split("+")
        if len(fit_runs) == 1:
            bb = out["black_box"][fit_run]
        else:  # one black box on the fit runs together
            def stacked(x):
                return np.concatenate([(black_box_response(problem.runs[n], x[0], x[1]) - problem.runs[n].position_m)[problem.runs[n].time_s >= WARMUP_S]
                                       for n in fit_runs])
            sol = least_squares(stacked, [0.1, 0.1], bounds=([1e-3, 0.0], [2.0, 1.0]), x_scale=[0.05, 0.05])
            bb = out["black_box"][fit_run] = {"time_constant_s": float(sol.x[0]), "delay_s": float(sol.x[1])}
        cross = {n: rmse(black_box_response(r, bb["time_constant_s"], bb["delay_s"])[r.time_s >= WARMUP_S], r.position_m[r.time_s >= WARMUP_S])
                 for n, r in problem.runs.items() if n not in fit_runs}
        bb["heldout_rmse_m"] = cross
        print(f"diagnosis, fit on {fit_run} (black box fitted there, held out: "
              + ", ".join(f"{n} {v * 1e3:.3f} mm" for n, v in cross.items()) + ")")
        out["diagnoses"][fit_run] = diagnose(problem, fit_run, args.max_effects)
        d = out["diagnoses"][fit_run]
        print(f"  verdict {d['cause']}, extended {d['extended']['effects']}: held-out {d['extended']['heldout']['position_rmse_m'] * 1e3:.3f} mm, "
              f"gain {d['gain_pct']:.1f} %")
    out["simulations"] = problem.n_sim
    out["elapsed_s"] = time.time() - t0
    Path(args.out).write_text(json.dumps(out, indent=1, default=float))
    print(f"wrote {args.out} ({problem.n_sim} variant simulations, {out['elapsed_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
