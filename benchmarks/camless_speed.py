"""camless: the error-controlled kernel on the shared block loop against the fixed-step kernel it replaced,
in one run, side by side, at equal accuracy (issue 13).

Both are timed (best of ``--repeat`` runs: the machine is shared) on the same variants (``--variants`` healthy engines with +-5 % spreads of supply, bulk
modulus, valve orifice and moving mass, full-throttle profile, 3 cycles), after compilation, one after the
other in the same run. Their accuracy is the largest lift error of any of the eight valves against the
Radau reference (rtol 1e-8, on the same rhs: ``sims simulate camless --solver reference``) on the first
``--accuracy-variants`` of them, sampled at 10 kHz, in % of the stroke.

The fixed-step kernel is the one of commit BASELINE_COMMIT (the last with it: ``sims/models/camless/kernel.py``
of its tree, ROS2 at a fixed step); it is extracted with ``git archive`` into a cache folder and run in a
child process with that tree first on the path (the same Python, the same machine, the same moment).
It is timed at its default step (10 us) and at halvings of it until it meets 0.1 % of stroke. The block loop
is timed at its default tolerance and at the loosest of TOLERANCE_LADDER that meets 0.1 % of stroke on the
same accuracy variants: the ratio at equal accuracy is between the two that each meet it at their loosest.

    python -m benchmarks.camless_speed [--variants 64] [--accuracy-variants 6] [--repeat 3] [--json]     # bench(log) -> dict
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tarfile
import io
import time
from pathlib import Path

import numpy as np

from sims.models import get_model
from sims.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]
BASELINE_COMMIT = "870e27e2513a6c6e8cbcc41a7ade22d5e5840d65"  # main before issue 13's camless part: the fixed-step kernel
PROFILE = "full_throttle"
SAMPLE_HZ = 1e4
FIXED_STEPS_S = (1e-5, 5e-6, 2.5e-6, 1.25e-6)  # the old default first, then halvings
TARGET = 0.001  # fraction of stroke
TOLERANCE_LADDER = (1e-3, 5e-4, 3e-4, 2e-4, 1e-4, 5e-5, 3e-5)  # rtol = atol of the block loop, loosest first
VALVES = tuple(f"{kind}{c}" for c in range(1, 5) for kind in ("intake", "exhaust"))


def perturbed(table, n: int, seed: int = 1) -> dict:
    rng = np.random.default_rng(seed)
    return {k: table.by_name[k].default * (1 + 0.05 * rng.uniform(-1, 1, n))
            for k in ("supply_pressure_pa", "bulk_modulus_pa", "valve_orifice_area_m2", "moving_mass_kg")}


def baseline_tree() -> Path:
    """The baseline commit's ``sims`` package, extracted once into a per-user cache folder."""
    root = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "actuator-fmea" / f"baseline-{BASELINE_COMMIT[:12]}"
    if not (root / "sims" / "models" / "camless" / "kernel.py").exists():
        archive = subprocess.run(["git", "archive", BASELINE_COMMIT, "sims"], cwd=ROOT, check=True, capture_output=True).stdout
        root.mkdir(parents=True, exist_ok=True)
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
            tar.extractall(root)
    return root


CHILD = r"""
import json, sys, time
import numpy as np
from sims.models import get_model
from sims.simulate import simulate
spec = get_model("camless")
args = json.loads(sys.argv[1])
n = args["variants"]
rng = np.random.default_rng(1)
ov = {k: spec.table.by_name[k].default * (1 + 0.05 * rng.uniform(-1, 1, n))
      for k in ("supply_pressure_pa", "bulk_modulus_pa", "valve_orifice_area_m2", "moving_mass_kg")}
prof = spec.profiles.build_profile(args["profile"])
simulate("camless", prof, n_variants=16, dt_s=args["steps"][0], record=())  # compile / load the cache
out = []
for dt in args["steps"]:
    seconds = float("inf")
    for _ in range(args["repeat"]):  # best of: the machine is shared
        t0 = time.perf_counter()
        r = simulate("camless", prof, n_variants=n, overrides=ov, dt_s=dt, record=())
        seconds = min(seconds, time.perf_counter() - t0)
    rec = simulate("camless", prof, n_variants=n, overrides=ov, dt_s=dt, record=tuple(range(args["accuracy_variants"])),
                   sample_rate_hz=args["sample_hz"])
    lifts = {str(i): {v: rec.traces[i][v + "_lift_m"].tolist() for v in args["valves"]} for i in rec.traces}
    out.append({"dt_s": dt, "seconds": seconds, "failed": int((r.status != 0).sum()), "lifts": lifts})
print(json.dumps(out))
"""


def run_baseline(variants: int, accuracy_variants: int, repeat: int) -> list[dict]:
    env = dict(os.environ, PYTHONPATH=str(baseline_tree()))
    args = {"variants": variants, "profile": PROFILE, "steps": list(FIXED_STEPS_S), "accuracy_variants": accuracy_variants,
            "repeat": repeat,
            "sample_hz": SAMPLE_HZ, "valves": list(VALVES)}
    done = subprocess.run([sys.executable, "-c", CHILD, json.dumps(args)], env=env, cwd=str(baseline_tree()), check=True,
                          capture_output=True, text=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def recorded_lifts(result) -> dict:
    """{variant: {valve: lift samples}} of a run's recorded traces (the form run_baseline's child returns)."""
    return {str(i): {v: result.traces[i][v + "_lift_m"].tolist() for v in VALVES} for i in result.traces}


def lift_error(lifts: dict, references: dict, stroke: np.ndarray) -> float:
    """Largest |lift - reference| of any valve and variant, as a fraction of that variant's stroke."""
    worst = 0.0
    for i, ref in references.items():
        for v in VALVES:
            n = min(len(lifts[str(i)][v]), ref[v].size)
            worst = max(worst, float(np.max(np.abs(np.asarray(lifts[str(i)][v][:n]) - ref[v][:n]))) / stroke[i])
    return worst


def bench(log=print, variants: int = 64, accuracy_variants: int = 6, repeat: int = 3) -> dict:
    spec = get_model("camless")
    prof = spec.profiles.build_profile(PROFILE)
    ov = perturbed(spec.table, variants)
    params = spec.table.build(variants, ov)
    stroke = params[spec.table.names.index("stroke_m")]
    names = spec.output_names

    # --- the reference (Radau, tight) on the accuracy variants -------------------------------------------
    t_eval = np.arange(int(np.floor(prof.duration_s * SAMPLE_HZ + 1e-9)) + 1) / SAMPLE_HZ
    references = {}
    for i in range(accuracy_variants):
        ref, info = spec.solve_reference(spec, params[:, i], prof, t_eval, method="Radau", rtol=1e-8, atol_scale=1e-9)
        assert info["success"], f"reference failed on variant {i}"
        references[i] = {v: ref[:, names.index(v + "_lift_m")] for v in VALVES}

    # --- the new kernel at its default tolerance ------------------------------------------------------------
    simulate("camless", prof, n_variants=16, record=())  # compile / load the cache
    new_s = np.inf
    for _ in range(repeat):  # best of: the machine is shared
        t0 = time.perf_counter()
        new = simulate("camless", prof, n_variants=variants, overrides=ov, record=())
        new_s = min(new_s, time.perf_counter() - t0)
    rec = simulate("camless", prof, n_variants=variants, overrides=ov, record=tuple(range(accuracy_variants)),
                   sample_rate_hz=SAMPLE_HZ)
    new_err = lift_error(recorded_lifts(rec), references, stroke)
    new_ms = new_s / variants * 1e3
    report = {"model": "camless", "profile": PROFILE, "variants": variants, "accuracy_variants": accuracy_variants,
              "baseline_commit": BASELINE_COMMIT, "repeat": repeat,
              "block_loop": {"solver": new.solver.describe(), "ms_per_variant": new_ms, "max_lift_error_pct_stroke": 100 * new_err,
                             "steps_accepted_median": float(np.median(new.metrics.solver_steps_accepted)),
                             "steps_rejected_median": float(np.median(new.metrics.solver_steps_rejected)),
                             "failed": int((new.status != 0).sum())},
              "fixed_step": []}
    log(f"camless, {variants} variants of {PROFILE} ({prof.duration_s * 1e3:.1f} ms), accuracy on {accuracy_variants} "
        f"against Radau rtol 1e-8 (all 8 valves, 10 kHz):")
    log(f"  block loop, {new.solver.describe()}: {new_ms:8.2f} ms/variant, max lift error {100 * new_err:.4f} % of stroke "
        f"(median {np.median(new.metrics.solver_steps_accepted):.0f} accepted steps over the 8 lanes)")

    # --- the block loop at the loosest tolerance of the ladder that meets the target ---------------------------
    loose = None
    for tol in TOLERANCE_LADDER:
        probe = simulate("camless", prof, n_variants=accuracy_variants, overrides={k: v[:accuracy_variants] for k, v in ov.items()},
                         record=tuple(range(accuracy_variants)), sample_rate_hz=SAMPLE_HZ, rtol=tol, atol=tol)
        err = lift_error(recorded_lifts(probe), references, stroke)
        if (probe.status == 0).all() and err <= TARGET:
            loose_s = np.inf
            for _ in range(repeat):
                t0 = time.perf_counter()
                timed = simulate("camless", prof, n_variants=variants, overrides=ov, record=(), rtol=tol, atol=tol)
                loose_s = min(loose_s, time.perf_counter() - t0)
            loose = {"rtol": tol, "ms_per_variant": loose_s / variants * 1e3, "max_lift_error_pct_stroke": 100 * err,
                     "failed": int((timed.status != 0).sum())}
            break
    report["block_loop_loosest"] = loose
    if loose:
        log(f"  block loop at the loosest tolerance within 0.1 % (rtol = atol {loose['rtol']:g}): {loose['ms_per_variant']:8.2f} "
            f"ms/variant, max lift error {loose['max_lift_error_pct_stroke']:.4f} % of stroke")

    # --- the fixed-step kernel of the baseline commit, same run -----------------------------------------------
    for row in run_baseline(variants, accuracy_variants, repeat):
        err = lift_error(row["lifts"], references, stroke)
        ms = row["seconds"] / variants * 1e3
        entry = {"dt_s": row["dt_s"], "ms_per_variant": ms, "max_lift_error_pct_stroke": 100 * err,
                 "failed": row["failed"], "meets_target": bool(err <= TARGET),
                 "block_loop_speedup": ms / new_ms}
        report["fixed_step"].append(entry)
        log(f"  fixed-step ROS2 (commit {BASELINE_COMMIT[:7]}), dt {row['dt_s'] * 1e6:5.2f} us: {ms:8.2f} ms/variant, "
            f"max lift error {100 * err:.4f} % of stroke{'' if err <= TARGET else ' (> 0.1 %)'}: "
            f"block loop {ms / new_ms:.2f}x faster per variant")
    meeting = [e for e in report["fixed_step"] if e["meets_target"]]
    report["speedup_at_equal_accuracy"] = meeting[0]["block_loop_speedup"] if meeting else None
    report["speedup_at_equal_accuracy_loosest"] = (meeting[0]["ms_per_variant"] / loose["ms_per_variant"]
                                                   if meeting and loose else None)
    report["speedup_at_old_default_step"] = report["fixed_step"][0]["block_loop_speedup"]
    if meeting:
        log(f"  at 0.1 % of stroke: the fixed step needs {meeting[0]['dt_s'] * 1e6:g} us; block loop "
            f"{meeting[0]['block_loop_speedup']:.2f}x faster per variant at its default tolerance"
            + (f", {report['speedup_at_equal_accuracy_loosest']:.2f}x at its loosest within 0.1 %" if loose else ""))
    else:
        log("  the fixed-step kernel met 0.1 % of stroke at none of the steps tried")
    return report


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.camless_speed", description=__doc__.split("\n")[0])
    parser.add_argument("--variants", type=int, default=64)
    parser.add_argument("--accuracy-variants", type=int, default=6)
    parser.add_argument("--repeat", type=int, default=3, help="timings are the best of this many runs (a shared machine)")
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout (the lines on stderr)")
    args = parser.parse_args(argv)
    log = (lambda m: print(m, file=sys.stderr)) if args.json else print
    report = bench(log, args.variants, args.accuracy_variants, args.repeat)
    if args.json:
        print(json.dumps(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
