"""`sims bench`: the figures the issues ask for, measured side by side in one run.

    sims bench [--quick] [--variants N] [--json] [--workers N]      # or: python -m benchmarks.sims_bench ...

st_lp on the consecutive-ramps test, every method at the loosest tolerance that still meets 0.1 % of stroke
against a tight Radau reference:
- the vectorised core (error-controlled ROS2, sims.core.block_loop): variants per second for N variants,
  steps taken, ns per variant-attempt;
- solve_ivp(LSODA) per variant, (a) with the model's equations as plain Python (a child process with
  NUMBA_DISABLE_JIT=1: what a user writing the same model in Python gets) and (b) on the compiled rhs
  (the project's reference path), at the loosest tolerance that still meets 0.1 % of stroke;
- numbalsoda (compiled LSODA called from Numba, in parallel) where installed;
- the max position error of each against a tight Radau reference.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np

from benchmarks import camless_speed, servo_speed
from sims.models import get_model
from sims.profiles import build_profile
from sims.reference import solve_reference
from sims.simulate import simulate

PROFILE = "consecutive_ramps"
ACCURACY_TARGET = 0.001  # of stroke
# Every solver (the core, LSODA with either rhs, numbalsoda) runs at the loosest tolerance of this one ladder
# that meets ACCURACY_TARGET on the reference variants: equal accuracy, the same search for each.
TOLERANCE_LADDER = (1e-2, 5e-3, 3e-3, 2e-3, 1e-3, 5e-4, 3e-4, 2e-4, 1e-4, 5e-5, 3e-5, 2e-5, 1e-5, 5e-6, 3e-6, 2e-6, 1e-6,
                    5e-7, 2e-7, 1e-7)


def _perturbed(table, n, seed=1):
    rng = np.random.default_rng(seed)
    spread = {"supply_pressure_pa": 0.1, "oil_bulk_modulus_pa": 0.2, "friction_coulomb_rod_n": 0.3,
              "guide_mass_kg": 0.2, "closing_spring_preload_n": 0.1, "spool_port_width_m": 0.2}
    return {k: table.by_name[k].default * (1 + s * rng.uniform(-1, 1, n)) for k, s in spread.items()}


def _child(job: dict) -> dict:
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    proc = subprocess.run([sys.executable, "-m", "benchmarks.plain_python_lsoda"], input=json.dumps(job), capture_output=True,
                          text=True, env=env, check=True)
    return json.loads(proc.stdout)


def _kernel_accuracy(res, tight, n_ref, stroke) -> float:
    return max(np.max(np.abs(res.traces[i].position_m.to_numpy() - tight[i])) for i in range(n_ref)) / stroke


def run_bench(variants: int = 10000, quick: bool = False, log=print) -> dict:
    spec = get_model("st_lp")
    table = spec.table
    prof = build_profile(PROFILE)
    stroke = table.by_name["stroke_m"].default
    n_ref = 2 if quick else 8  # the accuracy of each solver is judged on these variants (their max error)
    report = {"model": "st_lp", "profile": PROFILE, "variants": variants, "accuracy_target_frac_stroke": ACCURACY_TARGET}
    overrides = _perturbed(table, variants)
    params = table.build(variants, overrides)
    cols = [params[:, i] for i in range(n_ref)]
    t_eval = np.arange(0.0, prof.duration_s + 1e-9, 0.01)
    tight = [solve_reference("st_lp", c, prof, t_eval, method="Radau", rtol=1e-10, atol_scale=1e-11)[0][:, 0] for c in cols]

    # --- vectorised core at the loosest tolerance that meets the accuracy target --------------------------
    simulate("st_lp", PROFILE, n_variants=64, duration_s=0.05)  # compile / load cache outside the timing
    errors = {}
    for tol in TOLERANCE_LADDER:
        probe = simulate("st_lp", PROFILE, params=params[:, :n_ref], rtol=tol, atol=tol, record=tuple(range(n_ref)),
                         sample_rate_hz=100)
        errors[tol] = _kernel_accuracy(probe, tight, n_ref, stroke)
        if errors[tol] <= ACCURACY_TARGET:
            break
    tol = max(t for t, e in errors.items() if e <= ACCURACY_TARGET)
    t0 = time.perf_counter()
    res = simulate("st_lp", PROFILE, params=params, rtol=tol, atol=tol, record=())
    kernel_s = time.perf_counter() - t0
    steps = res.metrics.solver_steps_accepted.to_numpy()
    rejected = res.metrics.solver_steps_rejected.to_numpy()
    ns_step = kernel_s / (steps.sum() + rejected.sum()) * 1e9
    per_variant = kernel_s / variants
    report["kernel"] = {"rtol": tol, "atol": tol, "steps_median": float(np.median(steps)), "seconds": kernel_s,
                        "ns_per_variant_attempt": ns_step, "variants_per_s": variants / kernel_s,
                        "seconds_per_variant": per_variant, "failed": int((res.status != 0).sum()),
                        "max_error_frac_stroke": errors[tol], "error_by_tolerance": {str(k): v for k, v in errors.items()}}
    log(f"vectorised core, {PROFILE} ({prof.duration_s:g} s), {variants} variants at rtol = atol = {tol:g} (the loosest "
        f"within {ACCURACY_TARGET * 100:g} % of stroke; errors: "
        + ", ".join(f"{k:g} {v * 100:.4f} %" for k, v in errors.items()) + ")")
    log(f"  {kernel_s:.2f} s, {variants / kernel_s:,.0f} variants/s, {per_variant * 1e3:.3f} ms/variant, median "
        f"{np.median(steps):.0f} steps ({ns_step:.1f} ns per variant-attempt), error {errors[tol] * 100:.4f} % of stroke "
        f"against Radau rtol 1e-10")

    # --- LSODA at the loosest tolerance meeting the accuracy target ---------------------------------
    chosen = None
    for rtol in TOLERANCE_LADDER:
        errs = [np.max(np.abs(solve_reference("st_lp", c, prof, t_eval, method="LSODA", rtol=rtol, atol_scale=rtol * 0.1)[0][:, 0] - tight[i]))
                for i, c in enumerate(cols)]
        if max(errs) / stroke <= ACCURACY_TARGET:
            chosen = (rtol, max(errs) / stroke)
            break
    rtol, lsoda_err = chosen
    times = []
    for c in cols:
        t0 = time.perf_counter()
        solve_reference("st_lp", c, prof, t_eval, method="LSODA", rtol=rtol, atol_scale=rtol * 0.1)
        times.append(time.perf_counter() - t0)
    compiled_s = float(np.mean(times))
    child = _child({"job": "lsoda", "model": "st_lp", "profile": PROFILE, "rtol": rtol, "t_eval": t_eval.tolist(),
                    "params": [c.tolist() for c in cols]})
    python_s = float(np.mean([c["seconds"] for c in child]))
    python_err = max(np.max(np.abs(np.array(c["position"]) - tight[i])) for i, c in enumerate(child)) / stroke
    report["lsoda_python_rhs"] = {"rtol": rtol, "seconds_per_variant": python_s, "max_error_frac_stroke": python_err,
                                  "speedup_of_core": python_s / per_variant}
    report["lsoda_compiled_rhs"] = {"rtol": rtol, "seconds_per_variant": compiled_s, "max_error_frac_stroke": lsoda_err,
                                    "speedup_of_core": compiled_s / per_variant}
    log(f"solve_ivp LSODA, one variant at a time (rtol {rtol:g}, error {python_err * 100:.4f} % of stroke):")
    log(f"  plain-Python rhs : {python_s * 1e3:9.2f} ms/variant -> vectorised core {python_s / per_variant:,.0f}x faster per variant")
    log(f"  compiled rhs     : {compiled_s * 1e3:9.2f} ms/variant -> vectorised core {compiled_s / per_variant:,.0f}x faster per variant")
    report["numbalsoda"] = _bench_numbalsoda(spec, prof, params, t_eval, tight, stroke, per_variant, log)

    # --- a full campaign (sampling, kernel, metrics, Parquet) against the bare kernel ---------------------
    report["campaign"] = bench_campaign(variants, log)

    # --- the other models ------------------------------------------------------------------------------
    for name, other in (("servo", servo_speed), ("camless", camless_speed)):
        log(f"--- {name} ---")
        report[name] = other.bench(log)

    return report


def _bench_numbalsoda(spec, prof, params, t_eval, tight, stroke, per_variant, log) -> dict | str:
    try:
        from benchmarks.numbalsoda_lsoda import make_problem, solve_many
    except ImportError:
        msg = "not installed (pip install numbalsoda; building it needs gfortran); ratio not measured"
        log(f"numbalsoda: {msg}")
        return msg
    n = min(params.shape[1], 1000)
    funcptr, pack, initial = make_problem(spec, prof)
    data = np.stack([pack(params[:, i]) for i in range(n)])
    u0 = np.stack([initial(params[:, i]) for i in range(n)])
    out = np.empty((n, t_eval.size))
    pos = list(spec.state_names).index("position_m")
    solve_many(funcptr, u0[:2], t_eval, data[:2], 1e-3, 1e-6, pos, out[:2])  # compile
    for rtol in TOLERANCE_LADDER:
        atol = rtol * 1e-2  # m-scale states dominate the position error
        solve_many(funcptr, u0[:len(tight)], t_eval, data[:len(tight)], rtol, atol, pos, out[:len(tight)])
        err = max(np.max(np.abs(out[i] - tight[i])) for i in range(len(tight))) / stroke
        if err <= ACCURACY_TARGET:
            break
    t0 = time.perf_counter()
    ok = solve_many(funcptr, u0, t_eval, data, rtol, atol, pos, out)
    seconds = (time.perf_counter() - t0) / n
    log(f"numbalsoda LSODA in prange (rtol {rtol:g}, error {err * 100:.4f} % of stroke, {n} variants, {ok} succeeded): "
        f"{seconds * 1e3:.3f} ms/variant -> vectorised core {seconds / per_variant:.2f}x faster per variant")
    return {"rtol": rtol, "seconds_per_variant": seconds, "max_error_frac_stroke": err, "speedup_of_core": seconds / per_variant,
            "variants": n, "succeeded": int(ok)}


CAMPAIGN_TEMPLATE = """
name: bench_campaign
model: st_lp
profile: consecutive_ramps
samples: {samples}
seed: 3
sampling: random
chunk_size: {chunk}
tolerances:
  supply_pressure_pa: {{dist: normal, sd: 0.03, relative: true}}
  entrained_air_fraction: {{dist: lognormal, sigma: 0.3, relative: true}}
  friction_coulomb_rod_n: {{dist: uniform, low: -0.3, high: 0.3, relative: true}}
faults:
  contamination_friction: {{probability: 0.3, severity: {{dist: uniform, low: 0.0, high: 1.0}}}}
  leakage: {{probability: 0.3, severity: {{dist: uniform, low: 0.0, high: 1.0}}, onset: {{drift: {{start_s: 1, end_s: 10}}}}}}
  decalibration: {{probability: 0.3, severity: {{dist: uniform, low: 0.0, high: 1.0}}}}
criteria:
  - {{name: tracking, metric: tracking_error_max_m, op: ">", threshold: 4 % stroke, effect: position error}}
"""


def bench_campaign(variants: int, log=print) -> dict:
    """Throughput of `sims run` end to end against the bare kernel on the same variants, in one run."""
    import tempfile
    from pathlib import Path

    from sims.campaign.run import run_campaign
    from sims.campaign.sampling import sample_chunk
    from sims.campaign.schema import load_campaign
    from sims.simulate import metric_settings, run_kernel

    chunk = min(variants, 8192)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.yaml"
        path.write_text(CAMPAIGN_TEMPLATE.format(samples=variants, chunk=chunk))
        c = load_campaign(path, output=Path(tmp) / "out")
        prof = build_profile(c.profile)
        settings = metric_settings(prof, c.metric_settings, model=c.model)
        # bare kernel on exactly the campaign's parameter sets (sampled outside the timing); the two are
        # alternated twice and the faster of each kept, so that a noisy neighbour does not decide the ratio
        chunks = [sample_chunk(c, k * chunk, min((k + 1) * chunk, variants))[0] for k in range(c.n_chunks)]
        kernel_s = campaign_s = float("inf")
        for repeat in range(2):
            t0 = time.perf_counter()
            for params in chunks:
                run_kernel(c.model, params, prof, c.solver, settings)
            kernel_s = min(kernel_s, time.perf_counter() - t0)
            out = Path(tmp) / f"out{repeat}"
            c.output = out
            t0 = time.perf_counter()
            run_campaign(c, log=lambda m: None)
            campaign_s = min(campaign_s, time.perf_counter() - t0)
    overhead = campaign_s / kernel_s - 1.0
    log(f"campaign end to end: {variants / campaign_s:,.0f} variants/s, bare kernel {variants / kernel_s:,.0f} variants/s "
        f"-> overhead outside the kernel {overhead * 100:.1f} % (target < 10 %)")
    return {"variants": variants, "campaign_s": campaign_s, "kernel_s": kernel_s, "overhead_frac": overhead,
            "campaign_variants_per_s": variants / campaign_s, "kernel_variants_per_s": variants / kernel_s}


def bench_dask(workers: int, variants: int = 20000, log=print) -> dict:
    """The same campaign in-process and on a LocalCluster of ``workers`` processes, side by side.

    The cluster is started first and its start-up is reported on its own (a one-off cost of a run, not
    of its throughput); the Dask figure then includes everything else: connecting, the per-worker
    kernel warm-up, task dispatch, and the workers' Parquet writes.
    """
    import tempfile
    from pathlib import Path

    from dask.distributed import LocalCluster

    from sims.campaign.distributed import THREADS_ENV, run_campaign_dask
    from sims.campaign.run import run_campaign
    from sims.campaign.schema import load_campaign

    chunk = 2048
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.yaml"
        path.write_text(CAMPAIGN_TEMPLATE.format(samples=variants, chunk=chunk))
        c = load_campaign(path, output=Path(tmp) / "local")
        simulate("st_lp", PROFILE, n_variants=64, duration_s=0.05)
        t0 = time.perf_counter()
        run_campaign(c, log=lambda m: None)
        local_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        threads = max(1, (os.cpu_count() or 1) // workers)
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, env={THREADS_ENV: str(threads)},
                               dashboard_address=":0")
        start_s = time.perf_counter() - t0
        try:
            c.output = Path(tmp) / "dask"
            t0 = time.perf_counter()
            run_campaign_dask(c, scheduler=cluster.scheduler_address, log=lambda m: None)
            dask_s = time.perf_counter() - t0
        finally:
            cluster.close()
    n_tasks = c.n_chunks
    ratio = dask_s / local_s
    log(f"campaign of {variants:,} variants ({n_tasks} chunks of {chunk}): in-process {local_s:.1f} s "
        f"({variants / local_s:,.0f} variants/s); Dask LocalCluster of {workers} workers {dask_s:.1f} s "
        f"({variants / dask_s:,.0f} variants/s) after a {start_s:.1f} s cluster start -> Dask/in-process time "
        f"{ratio:.3f} ({(ratio - 1) * 100:+.1f} %, target <= +15 %), {(dask_s - local_s) / n_tasks * 1e3:+.0f} ms per task")
    return {"variants": variants, "workers": workers, "chunks": n_tasks, "local_s": local_s, "dask_s": dask_s,
            "cluster_start_s": start_s, "dask_over_local": ratio, "overhead_per_task_s": (dask_s - local_s) / n_tasks}


if __name__ == "__main__":  # the same command line as `sims bench` (one parser: sims.cli's)
    from sims.cli import main
    sys.exit(main(["bench", *sys.argv[1:]]))
