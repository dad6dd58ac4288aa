"""Throughput of the servo model on the Hopsan case, next to Hopsan's published characteristic.

Hopsan's core takes about 0.33 us per step for this 20-component model on one core (one variant at
a time) at its fixed 1e-4 s step (issue 8). The servo kernel is timed (after compilation) on the same
case (Hopsan's parameters, 0-3 s): one variant alone and a batch of perturbed variants under its default
error control, and the batch **within Hopsan's own 1e-4 s step error**, in seconds per simulated second.

Equal accuracy (issue 13: "at the accuracy of Hopsan's own 1e-4 s step"): the yardstick of Hopsan's step
error is the one published with the reference trace (../shared/data/hopsan/README.md: rerun at 1e-5 s
instead of 1e-4 s, Hopsan's position moves by at most 2.1 mm, RMS 0.46 mm, and p1 by at most 2.3 MPa, RMS
0.36 MPa). The batch is timed at the loosest tolerance of TOLERANCE_LADDER whose errors against Radau
(rtol 1e-10), on ACCURACY_VARIANTS perturbed variants at 10 kHz, are within all four. For comparison the
bench also reports this model at a fixed 1e-4 s step (the 3rd-order ROS34PW2 is far more accurate at that
step than Hopsan's TLM).

    python -m benchmarks.servo_speed [--variants 10000] [--duration 3.0] [--json]     # bench(log) -> dict for `sims bench`
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np

from sims.models import get_model
from sims.simulate import simulate

HOPSAN_NS_PER_STEP = 330.0
HOPSAN_STEP_S = 1e-4
ACCURACY_VARIANTS = 6
TOLERANCE_LADDER = (3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 5e-6)  # rtol = atol, loosest first
ACCURACY_SAMPLE_HZ = 10000.0  # the ringing after each step lasts a few ms
# Hopsan's own step error on this case, 1e-4 s against 1e-5 s (../shared/data/hopsan/README.md, "As a yardstick")
HOPSAN_STEP_ERROR = {"position_max_m": 2.1e-3, "position_rms_m": 0.46e-3, "p1_max_pa": 2.3e6, "p1_rms_pa": 0.36e6}


def _perturbed(table, n: int, seed: int = 1) -> dict:
    rng = np.random.default_rng(seed)
    spread = {"viscous_friction_n_s_m": 0.3, "load_mass_kg": 0.2, "bulk_modulus_pa": 0.2, "relief_pressure_pa": 0.05,
              "controller_gain_p_m_m": 0.1, "dead_volume_a_m3": 0.2}
    return {k: table.by_name[k].default * (1 + s * rng.uniform(-1, 1, n)) for k, s in spread.items()}


def _errors(prof, ov: dict, refs: list, out_index: dict, **solver) -> dict:
    """Max and RMS position and p1 errors against the references (worst variant of each)."""
    n = len(refs)
    r = simulate("servo", prof, n_variants=n, overrides=ov, record=tuple(range(n)), sample_rate_hz=ACCURACY_SAMPLE_HZ, **solver)
    out = {"position_max_m": 0.0, "position_rms_m": 0.0, "p1_max_pa": 0.0, "p1_rms_pa": 0.0}
    for i in range(n):
        for col, key_max, key_rms in (("position_m", "position_max_m", "position_rms_m"), ("p1_pa", "p1_max_pa", "p1_rms_pa")):
            d = r.traces[i][col].to_numpy() - refs[i][:, out_index[col]]
            out[key_max] = max(out[key_max], float(np.max(np.abs(d))))
            out[key_rms] = max(out[key_rms], float(np.sqrt(np.mean(d ** 2))))
    return out


def equal_accuracy_tolerance(prof, base: dict, log=print) -> dict:
    """The loosest tolerance of TOLERANCE_LADDER within Hopsan's own 1e-4 s step error (HOPSAN_STEP_ERROR)."""
    from sims.reference import solve_reference
    model = get_model("servo")
    out_index = {name: i for i, name in enumerate(model.output_names)}
    ov = _perturbed(model.table, ACCURACY_VARIANTS, seed=2)
    ov.update(base)
    probe = simulate("servo", prof, n_variants=ACCURACY_VARIANTS, overrides=ov, record=tuple(range(ACCURACY_VARIANTS)),
                     sample_rate_hz=ACCURACY_SAMPLE_HZ)
    refs = [solve_reference("servo", probe.params[:, i], prof, probe.traces[i].time_s.to_numpy(), method="Radau",
                            rtol=1e-10, atol_scale=1e-11)[0] for i in range(ACCURACY_VARIANTS)]
    fixed = _errors(prof, ov, refs, out_index, dt_s=HOPSAN_STEP_S)
    errors, chosen = {}, None
    for tol in TOLERANCE_LADDER:
        errors[tol] = _errors(prof, ov, refs, out_index, rtol=tol, atol=tol)
        if chosen is None and all(errors[tol][k] <= HOPSAN_STEP_ERROR[k] for k in HOPSAN_STEP_ERROR):
            chosen = tol
    def show(e):
        return (f"position {e['position_max_m'] * 1e3:.3f} mm max / {e['position_rms_m'] * 1e3:.3f} mm RMS, "
                f"p1 {e['p1_max_pa'] / 1e6:.3f} / {e['p1_rms_pa'] / 1e6:.3f} MPa")
    log(f"  Hopsan's own 1e-4 s step error (its 1e-5 s run): {show(HOPSAN_STEP_ERROR)}")
    log(f"  this model at a fixed 1e-4 s step, against Radau rtol 1e-10 ({ACCURACY_VARIANTS} variants): {show(fixed)}")
    for tol, e in errors.items():
        log(f"  error control rtol = atol {tol:g}: {show(e)}")
    if chosen is None:
        raise RuntimeError("no tolerance of the ladder is within Hopsan's own step error")
    return {"hopsan_step_error": HOPSAN_STEP_ERROR, "fixed_step_1e-4_error": fixed,
            "errors": {f"{t:g}": e for t, e in errors.items()}, "rtol": chosen}


def bench(log=print, variants: int = 10000, duration_s: float = 3.0) -> dict:
    """Seconds per simulated second, one variant alone and a batch, under the default error control, next
    to Hopsan's fixed 1e-4 s step (330 ns a step = 3.3 ms per simulated second, one variant at a time)."""
    model = get_model("servo")
    prof = model.profiles.build_profile("hopsan_servo_step", duration_s=duration_s)
    base = {"cold_start_switch": 1.0}
    simulate("servo", prof, n_variants=64, overrides=base, record=(), duration_s=None)  # compile / load the cache
    single = np.inf
    for _ in range(3):  # one variant at a time, as Hopsan runs (best of 3)
        t0 = time.perf_counter()
        one = simulate("servo", prof, n_variants=1, overrides=base, record=())
        single = min(single, time.perf_counter() - t0)
    ov = _perturbed(model.table, variants)
    ov.update(base)
    t0 = time.perf_counter()
    res = simulate("servo", prof, n_variants=variants, overrides=ov, record=())
    batch = time.perf_counter() - t0
    equal = equal_accuracy_tolerance(prof, base, log)
    t0 = time.perf_counter()
    res_eq = simulate("servo", prof, n_variants=variants, overrides=ov, record=(), rtol=equal["rtol"], atol=equal["rtol"])
    batch_eq = time.perf_counter() - t0
    hopsan_per_sim_s = HOPSAN_NS_PER_STEP * 1e-9 / HOPSAN_STEP_S
    per_sim_s_batch = batch / variants / prof.duration_s
    per_sim_s_eq = batch_eq / variants / prof.duration_s
    per_sim_s_single = single / prof.duration_s
    report = {
        "model": "servo", "case": "hopsan_servo_step (Hopsan's servo_step_damped parameters)",
        "solver": res.solver.describe(), "duration_s": prof.duration_s,
        "steps_median": float(np.median(res.metrics.solver_steps_accepted)),
        "single_variant": {"seconds": single, "seconds_per_simulated_s": per_sim_s_single,
                           "steps": int(one.metrics.solver_steps_accepted[0])},
        "batch": {"variants": variants, "seconds": batch, "seconds_per_variant": batch / variants,
                  "seconds_per_simulated_s": per_sim_s_batch, "failed": int((res.status != 0).sum())},
        "hopsan": {"ns_per_step": HOPSAN_NS_PER_STEP, "step_s": HOPSAN_STEP_S, "seconds_per_simulated_s": hopsan_per_sim_s},
        "speedup_per_simulated_s_batch": hopsan_per_sim_s / per_sim_s_batch,
        "equal_accuracy": {**equal, "seconds": batch_eq, "seconds_per_simulated_s": per_sim_s_eq,
                           "steps_median": float(np.median(res_eq.metrics.solver_steps_accepted)),
                           "failed": int((res_eq.status != 0).sum()),
                           "speedup_per_simulated_s": hopsan_per_sim_s / per_sim_s_eq},
        "speedup_per_simulated_s_single": hopsan_per_sim_s / per_sim_s_single,
    }
    log(f"servo on the Hopsan case, {prof.duration_s:g} s, {res.solver.describe()} (median "
        f"{report['steps_median']:.0f} steps; Hopsan: fixed 1e-4 s, {HOPSAN_NS_PER_STEP:.0f} ns a step):")
    log(f"  one variant alone : {single * 1e3:8.1f} ms = {per_sim_s_single * 1e3:.2f} ms per simulated s "
        f"({report['speedup_per_simulated_s_single']:.1f}x Hopsan's {hopsan_per_sim_s * 1e3:.1f} ms)")
    log(f"  {variants} variants: {batch:8.2f} s = {per_sim_s_batch * 1e3:.3f} ms per variant and simulated s "
        f"({report['speedup_per_simulated_s_batch']:.0f}x Hopsan)")
    eq = report["equal_accuracy"]
    log(f"  {variants} variants within Hopsan's own step error (rtol = atol {eq['rtol']:g}, median "
        f"{eq['steps_median']:.0f} steps): {batch_eq:8.2f} s = {per_sim_s_eq * 1e3:.3f} ms per variant and simulated s "
        f"({eq['speedup_per_simulated_s']:.0f}x Hopsan)")
    return report


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.servo_speed")
    parser.add_argument("--variants", type=int, default=10000)
    parser.add_argument("--duration", type=float, default=3.0)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    report = bench(variants=args.variants, duration_s=args.duration)
    if args.json:
        print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
