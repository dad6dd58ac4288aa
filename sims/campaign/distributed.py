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
from contextlib import contextmanager

import numpy as np
import pandas as pd

from .run import _Progress, _write_manifest, evaluate_chunk, evaluate_variants, prepare_folder, write_chunk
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
    from ..models import get_model
    from ..simulate import simulate
    simulate(model, get_model(model).profiles.PROFILE_NAMES[0], n_variants=1, duration_s=0.01)
    return time.perf_counter() - t0


def _chunk_task(c: Campaign, k: int, version: str) -> tuple[int, dict]:
    """Runs on a worker: sample, simulate, judge and write chunk k; returns (k, its manifest entry)."""
    _set_threads()
    return k, write_chunk(c.output, c, version, k, evaluate_chunk(c, k))


def _models_of(c: Campaign) -> list[str]:
    """The campaign's model and every model a test of it runs (a programme may bench an embedded one)."""
    return sorted({c.model} | {t.model for t in c.tests if t.model})


@contextmanager
def dask_client(c: Campaign, workers: int | None, scheduler: str | None, log):
    """A Dask client on an existing scheduler, or on a local cluster of ``workers`` processes (the cores
    shared out as Numba threads), with the campaign's kernels loaded on every worker before any task."""
    from dask.distributed import Client, LocalCluster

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
        warm = {}
        for model in _models_of(c):
            warm.update(client.run(_warm_up, model))
        log(f"dask: kernels loaded on every worker ({max(warm.values()):.1f} s at most)")
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _variants_task(c: Campaign, params: np.ndarray, cols: pd.DataFrame) -> pd.DataFrame:
    """Runs on a worker: simulate and judge the given variants (a slice of a rare-event batch)."""
    _set_threads()
    return evaluate_variants(c, params, cols)


class DaskBatchEvaluator:
    """``run.evaluate_variants`` for a rare-event batch on a Dask cluster: the batch is cut into one slice per
    worker, the slices simulated there and put back together in order. Every variant is integrated on
    its own lane with its own steps, so a variant's results do not depend on which slice it is in: the
    batch equals the in-process one bit for bit (tests/test_rare_campaign.py)."""

    def __init__(self, client):
        self.client = client

    def __call__(self, c: Campaign, params: np.ndarray, cols: pd.DataFrame) -> pd.DataFrame:
        n = params.shape[1]
        n_workers = max(1, len(self.client.scheduler_info()["workers"]))
        edges = np.linspace(0, n, min(n_workers, n) + 1).astype(int)
        futures = [self.client.submit(_variants_task, c, np.ascontiguousarray(params[:, a:b]), cols.iloc[a:b],
                                      pure=False, retries=3)
                   for a, b in zip(edges[:-1], edges[1:])]
        return pd.concat(self.client.gather(futures), ignore_index=True)


def run_rare_campaign_dask(c: Campaign, workers: int | None = None, scheduler: str | None = None,
                           log=lambda msg: print(msg, file=sys.stderr)) -> dict:
    """A rare-event campaign (sims/campaign/rare.py) with each limit-state batch simulated on Dask: the
    estimator, the chunk files and the manifest stay on the client, so resume works as in process."""
    from .rare import run_rare_campaign
    with dask_client(c, workers, scheduler, log) as client:
        return run_rare_campaign(c, log, evaluate=DaskBatchEvaluator(client))


def run_campaign_dask(c: Campaign, workers: int | None = None, scheduler: str | None = None,
                      log=lambda msg: print(msg, file=sys.stderr), window: int | None = None) -> dict:
    from dask.distributed import as_completed

    if c.rare is not None:
        return run_rare_campaign_dask(c, workers, scheduler, log)
    manifest = prepare_folder(c, log)
    todo = [k for k in range(c.n_chunks) if str(k) not in manifest["chunks"]]
    if not todo:
        log(f"{c.output}: campaign '{c.name}' already complete ({c.samples:,} variants); nothing to do")
        return manifest
    with dask_client(c, workers, scheduler, log) as client:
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
