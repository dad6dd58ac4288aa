"""Variant sampling: variant i's draws depend only on (seed, i) (or on the seed and the sample count for LHS).

- ``random``: one ``numpy.random.SeedSequence([seed, i])`` stream per variant, so results are the same
  whatever the chunk size, the chunk order or the number of workers;
- ``sobol``: scrambled Sobol' points (scipy.stats.qmc), variant i is point i (``fast_forward``);
- ``lhs``: Latin hypercube over all ``samples`` variants (the design needs all of them), variant i is row i.
A test programme's tests add no dimension: a variant's draws are the same whatever tests it runs.
Uniforms are clipped to [1e-9, 1 - 1e-9], the quantiles at which the schema checked each distribution
against its parameter's allowed range.
"""
from __future__ import annotations

import functools
import warnings

import numpy as np
import pandas as pd
from scipy.stats import qmc

from ..faults import FAMILIES
from .schema import U_CLIP, Campaign


def dimensions(c: Campaign) -> list[tuple[str, str]]:
    """The uniform dimensions of a campaign, in a fixed order: (kind, name)."""
    table = c.spec.table
    dims = [("tolerance", n) for n in table.names if n in c.tolerances]
    for family in sorted(c.faults):
        dims += [("presence", family), ("severity", family)]
        if c.faults[family].onset.time_dist is not None:
            dims.append(("onset", family))
    return dims


@functools.lru_cache(maxsize=4)
def _lhs_design(seed: int, n: int, d: int) -> np.ndarray:
    return qmc.LatinHypercube(d=d, seed=seed).random(n)


def uniforms(c: Campaign, start: int, stop: int) -> np.ndarray:
    d = len(dimensions(c))
    n = stop - start
    if d == 0:
        return np.zeros((n, 0))
    if c.sampling == "random":
        u = np.empty((n, d))
        for k, i in enumerate(range(start, stop)):
            u[k] = np.random.default_rng(np.random.SeedSequence([c.seed, i])).random(d)
    elif c.sampling == "sobol":
        engine = qmc.Sobol(d=d, scramble=True, seed=c.seed)
        if start:
            engine.fast_forward(start)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # balance warning for non-power-of-2 counts
            u = engine.random(n)
    else:
        u = _lhs_design(c.seed, c.samples, d)[start:stop]
    return np.clip(u, U_CLIP, 1.0 - U_CLIP)


def sample_chunk(c: Campaign, start: int, stop: int) -> tuple[np.ndarray, pd.DataFrame]:
    """Parameter matrix (n_params x n) for variants [start, stop) and the per-variant columns of the results."""
    return variants_from_uniforms(c, uniforms(c, start, stop), np.arange(start, stop, dtype=np.int64))


def variants_from_uniforms(c: Campaign, u: np.ndarray, variant: np.ndarray) -> tuple[np.ndarray, pd.DataFrame]:
    """Parameter matrix and result columns for uniforms ``u`` (n x len(dimensions(c)), in [U_CLIP, 1 - U_CLIP])."""
    table = c.spec.table
    n = len(u)
    params = table.build(n, c.parameters, where=f"{c.file}: parameters")
    index = table.index._asdict()
    cols = {"variant": variant}
    nominal = {name: params[index[name], 0] for name in table.names}
    for j, (kind, name) in enumerate(dimensions(c)):
        if kind == "tolerance":
            values = c.tolerances[name].ppf(u[:, j], nominal[name])
            params[index[name]] = values
            cols[f"param_{name}"] = values
    dims = dimensions(c)
    for family in sorted(c.faults):
        f = c.faults[family]
        j_presence = dims.index(("presence", family))
        present = u[:, j_presence] < f.probability
        severity = f.severity.ppf(u[:, j_presence + 1], 0.0)
        if f.onset.time_dist is not None:
            onset = f.onset.time_dist.ppf(u[:, dims.index(("onset", family))], 0.0)
        else:
            onset = np.full(n, f.onset.time_s)
        params[index[f"fault_{family}_severity"]] = np.where(present, severity, 0.0)
        params[index[f"fault_{family}_onset_s"]] = onset
        params[index[f"fault_{family}_ramp_s"]] = f.onset.ramp_s
        for option in FAMILIES[family].options:  # every option row set, on or off (its default is off)
            params[index[f"fault_{family}_{option.name}"]] = 1.0 if option.name in f.options else 0.0
        cols[f"fault_{family}_present"] = present
        cols[f"fault_{family}_severity"] = np.where(present, severity, np.nan)
        cols[f"fault_{family}_onset_s"] = np.where(present, onset, np.nan)
    # Range check of every sampled value (a final guard; the schema checked the distributions).
    for name in table.names:
        p = table.by_name[name]
        row = params[index[name]]
        if np.any(row < p.min) or np.any(row > p.max):
            raise AssertionError(f"sampled {name} outside [{p.min}, {p.max}]")
    return params, pd.DataFrame(cols)
