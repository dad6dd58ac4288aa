"""`sims run --workers N` / `--scheduler ADDRESS`: the same campaign on Dask's distributed scheduler.

One task per chunk (thousands of variants; never one per variant). The
worker samples, simulates and writes its chunk file itself, atomically
(temporary file + rename) into the shared output folder; the client keeps the
manifest, exactly as a local run does, so ``--resume`` and the results are the
same. A chunk's bytes depend only on the campaign and the chunk index, so a
chunk recomputed after a worker died (Dask's own retry) replaces nothing but
an identical file: one copy per chunk, equal to a local run bit for bit.

Numba kernels compile once per worker: the compiled code is cached on disk
next to the package (``__pycache__``), and every worker loads it before any
chunk is dispatched (``client.run(_warm_up)``).
"""
from __future__ import annotations

import os
import sys
import time

from .run import _Progress, _write_manifest, evaluate_chunk, prepare_folder, write_chunk
from .schema import Campaign

THREADS_ENV = "SIMS_NUMBA_THREADS"


def _set_threads() -> None:
    threads = os.environ.get(THREADS_ENV)
    if threads:
        import numba
        numba.set_num_threads(max(1, min(int(threads), numba.config.NUMBA_NUM_THREADS)))


def _warm_up(model: str) -> float:
    """Load (or compile) the model's kernel in this worker process; returns the seconds it took."""
    t0 = time.perf_counter()
    _set_threads()
    from ..simulate import simulate
    simulate(model, "hold", n_variants=1, duration_s=0.01)
    return time.perf_counter() - t0


def _chunk_task(c: Campaign, k: int, version: str) -> tuple[int, dict]:
    """Runs on a worker: sample, simulate, judge and write chunk k; returns (k, its manifest entry)."""
    _set_threads()
    return k, write_chunk(c.output, c, version, k, evaluate_chunk(c, k))


def run_campaign_dask(c: Campaign, workers: int | None = None, scheduler: str | None = None,
                      log=lambda msg: print(msg, file=sys.stderr), window: int | None = None) -> dict:
    from dask.distributed import Client, LocalCluster, as_completed

    manifest = prepare_folder(c, log)
    todo = [k for k in range(c.n_chunks) if str(k) not in manifest["chunks"]]
    if not todo:
        log(f"{c.output}: campaign '{c.name}' already complete ({c.samples:,} variants); nothing to do")
        return manifest
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cores = os.cpu_count() or 1
        threads = max(1, cores // max(workers, 1))
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                               env={THREADS_ENV: str(threads)}, dashboard_address=":0")
        client = Client(cluster)
    try:
        log(f"dask: {len(client.scheduler_info()['workers'])} workers, dashboard {client.dashboard_link}")
        warm = client.run(_warm_up, c.model)
        log(f"dask: kernels loaded on every worker ({max(warm.values()):.1f} s at most)")
        version = manifest["code_version"]
        done = sum(v["rows"] for v in manifest["chunks"].values())
        progress = _Progress(c.samples, done)
        n_workers = max(1, len(client.scheduler_info()["workers"]))
        window = window or 2 * n_workers  # chunks in flight: Ctrl-C stops after these
        pending = list(todo)
        futures = as_completed()

        def submit_next():
            k = pending.pop(0)
            futures.add(client.submit(_chunk_task, c, k, version, key=f"chunk-{c.identity}-{k}", pure=False, retries=3))

        for _ in range(min(window, len(pending))):
            submit_next()
        interrupted = False
        try:
            for fut in futures:
                k, entry = fut.result()
                manifest["chunks"][str(k)] = entry
                manifest["complete"] = len(manifest["chunks"]) == c.n_chunks
                _write_manifest(c.output, manifest)
                done += entry["rows"]
                progress.update(done, k, c.n_chunks)
                if pending and not interrupted:
                    submit_next()
        except KeyboardInterrupt:
            interrupted = True
            log("\ninterrupt: waiting for the chunks in flight (Ctrl-C again to abort them)")
            for fut in list(futures.futures):
                k, entry = fut.result()
                manifest["chunks"][str(k)] = entry
            manifest["complete"] = len(manifest["chunks"]) == c.n_chunks
            _write_manifest(c.output, manifest)
            log(f"stopped after {len(manifest['chunks'])} of {c.n_chunks} chunks; rerun the same command to resume")
            raise
        return manifest
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
