"""Accuracy and cost of the error-controlled kernel at given tolerances (st_lp), against Radau.

    python benchmarks/accuracy.py [TOL ...]          # rtol = atol = TOL, default: 1e-3 1e-4 1e-5 5e-6

For each tolerance: the max position error (% of stroke, 2 kHz trace) against solve_ivp Radau at
rtol 1e-9 on the same rhs, with the accepted and rejected steps, for the review's cases (spool
sticking on the step), the healthy and contaminated consecutive ramps and the trip; then the wall
time per variant of 512 perturbed variants on the ramps, and the fraction of idle lane-attempts
(lanes that finished while others of their block still step).

The method is the one the kernels are generated with (sims.core.block_loop.KERNEL_METHOD); to
compare another, run with ``SIMS_KERNEL_METHOD=ros2`` in the environment (the kernels are re-rendered
on import, and back to the default on the next run without it).
"""
import sys
import time

import numpy as np

from sims import simulate
from sims.simulate import metric_settings, run_kernel
from sims.models import get_model
from sims.models.st_lp import kernel

CASES = [("step", {"fault_spool_sticking_severity": 0.25}), ("step", {"fault_spool_sticking_severity": 0.5}),
         ("consecutive_ramps", {}), ("consecutive_ramps", {"fault_contamination_friction_severity": 1.0}), ("trip", {})]


def main(argv) -> int:
    tols = [float(x) for x in argv] or [1e-3, 1e-4, 1e-5, 5e-6]
    spec = get_model("st_lp")
    table = spec.table
    stroke = table.by_name["stroke_m"].default
    refs = {}
    simulate("st_lp", "step", n_variants=16, duration_s=0.1)  # compile / load the cache
    print(f"method {kernel.METHOD}")
    for tol in tols:
        for name, ov in CASES:
            r = simulate("st_lp", name, overrides=ov, rtol=tol, atol=tol)
            tr = r.traces[0]
            key = (name, str(ov))
            if key not in refs:
                refs[key] = spec.solve_reference(spec, r.params[:, 0], r.profile, tr.time_s.to_numpy(), method="Radau",
                                                 rtol=1e-9, atol_scale=1e-10)[0][:, 0]
            err = np.max(np.abs(tr.position_m.to_numpy() - refs[key])) / stroke * 100
            m = r.metrics.iloc[0]
            print(f"tol {tol:g}  {name:18s} {str(ov):45s} error {err:7.4f} % of stroke, steps {m.solver_steps_accepted:6d}"
                  f" accepted {m.solver_steps_rejected:5d} rejected", flush=True)
        n = 512
        rng = np.random.default_rng(0)
        spread = {"friction_coulomb_rod_n": 0.3, "supply_pressure_pa": 0.1, "oil_bulk_modulus_pa": 0.2}
        params = table.build(n, {k: table.by_name[k].default * (1 + s * rng.uniform(-1, 1, n)) for k, s in spread.items()})
        best = np.inf
        for _ in range(2):
            t0 = time.perf_counter()
            r = simulate("st_lp", "consecutive_ramps", params=params, rtol=tol, atol=tol, record=())
            best = min(best, time.perf_counter() - t0)
        steps = r.metrics.solver_steps_accepted.to_numpy() + r.metrics.solver_steps_rejected.to_numpy()
        _m, _s, _c, _t, stats = run_kernel("st_lp", params, r.profile, r.solver, metric_settings(r.profile, model="st_lp"), ())
        idle = stats["idle_attempts"].sum() / (stats["idle_attempts"].sum() + steps.sum())
        print(f"tol {tol:g}  ramps, {n} variants: {best / n * 1e3:.3f} ms per variant, median {np.median(steps):.0f} "
              f"attempts, {best / steps.sum() * 1e9:.1f} ns per variant-attempt, idle lane-attempts {idle * 100:.1f} %",
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
