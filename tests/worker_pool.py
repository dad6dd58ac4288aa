"""Independent heavy computations of a test over the machine's cores (tests only).

The population tests check 60 variants each against scipy's Radau, one variant at a time in Python, and the
diagnosis sweeps diagnose one case after another: on a 2-core machine that left one core idle for most of
the test suite. ``map_in_workers`` hands the jobs to worker processes (``spawn``: a fresh interpreter, so the
parent's Numba threads are never forked; each worker runs Numba on one thread) and returns exactly what the
serial loop returns, in the same order: each result is computed by the same function on the same inputs,
only in another process.
"""
import functools
import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor

import numpy as np


def _single_threaded():
    os.environ["NUMBA_NUM_THREADS"] = "1"  # before the worker imports Numba (a parallel kernel then runs on one thread)


def _call(function, job: tuple):
    return function(*job)


def map_in_workers(function, jobs: list) -> list:
    """``[function(*job) for job in jobs]`` in ``os.cpu_count()`` worker processes (serially when there is one
    core or one job). ``function`` must be importable by name (a module-level function or a partial of one)."""
    workers = min(os.cpu_count() or 1, len(jobs))
    if workers <= 1:
        return [function(*job) for job in jobs]
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_single_threaded) as pool:
        return list(pool.map(functools.partial(_call, function), jobs, chunksize=1))


def _solve_one(model: str, column: np.ndarray, profile, t_eval: np.ndarray, options: dict):
    from sims.models import get_model  # imported in the worker: Numba loads the compiled rhs from its cache
    spec = get_model(model)
    return spec.solve_reference(spec, column, profile, t_eval, **options)


def solve_references(model: str, params: np.ndarray, profile, t_evals: list, **options) -> list:
    """``[spec.solve_reference(spec, params[:, i], profile, t_evals[i], **options) for i]`` in worker processes."""
    jobs = [(model, np.ascontiguousarray(params[:, i]), profile, np.asarray(t_evals[i]), options)
            for i in range(params.shape[1])]
    return map_in_workers(_solve_one, jobs)
