"""Rare-event campaigns: ``sampling: {method: subset | is, criterion: NAME, target_cov: 0.1, max_variants: N}``.

The campaign's uncertain inputs, in the order of ``sampling.dimensions`` (tolerances, then per fault
family its presence, severity and onset draw), are driven by independent standard normals z through
u = Phi(z) and the same inverse CDFs an ordinary campaign uses (``sampling.variants_from_uniforms``),
so fault presence is z_presence < Phi^-1(probability). The limit state of ``sims.rare.estimate`` is
the named criterion's signed margin, in the metric's unit: threshold - metric for ``>``/``>=``
criteria, metric - threshold for ``<``/``<=``, so margin <= 0 is a violation. A variant whose
integration failed numerically counts as a violation (margin -inf): for a safety probability the
conservative side; their number is reported.

Every limit-state batch (the level-0 sample of a subset run, one step of all its Markov chains, an IS
stage) is one call of the campaign kernel (``run.evaluate_variants``) and one Parquet chunk holding
the variants' standard normals (``normal_*`` columns), the usual parameter, fault, metric and verdict
columns, and ``margin`` and ``batch``. Resuming replays: the estimator is deterministic given the
seed and the margins, so a rerun recomputes each batch's inputs, checks them against the stored
chunk and takes its margins instead of simulating again. At the end every chunk gets its ``level``
and ``weight`` columns (``sims.rare.RareEventResult.sample_weight``: sum(weight * (margin <= 0)) is
the probability) and the manifest the estimate (``rare.result``), which ``sims summary`` prints.
"""
from __future__ import annotations

import difflib
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
from scipy.special import ndtr

from .. import rare as rare_methods
from ..models import get_model
from ..parameters import InputError
from ..io import atomic_write_bytes
from .chunks import chunk_bytes
from .run import MANIFEST, chunk_file, code_version, evaluate_variants
from .sampling import dimensions, variants_from_uniforms
from .schema import U_CLIP, Campaign, _mapping, _number, _Where

CAMPAIGN_METHODS = ("subset", "is")  # crude MC is the ordinary campaign (sampling: random)
SAMPLING_KEYS = ("method", "criterion", "target_cov", "max_variants", "samples_per_level", "mixture_components")
DEFAULT_SAMPLES_PER_LEVEL = {"subset": 1000, "is": None}  # subset: 100 chains, so kernel batches of >= 100 variants


@dataclass(frozen=True)
class RareSampling:
    method: str
    criterion: str
    target_cov: float
    max_variants: int
    samples_per_level: int | None
    mixture_components: int


def _continuity_problem(model, metric: str) -> str | None:
    """Why a metric cannot be a margin (None if it can).

    Counts are staircases; event times (unit s) are detected at integration steps, so they come in
    steps of dt and tie between variants, and are +inf when the event does not happen. Judge the
    state instead, e.g. final_position_m at the end of a test cut at the time limit.
    """
    unit = next(m[1] for m in model.metrics if m[0] == metric)
    if unit == "1":
        return "a count, whose margin is a staircase"
    if unit == "s":
        return "an event time (in steps of dt, +inf when the event does not happen)"
    return None


def _dimension_count(tolerances: dict, faults: dict) -> int:
    # what sampling.dimensions will list once the Campaign exists
    return len(tolerances) + sum(3 if f.onset.time_dist is not None else 2 for f in faults.values())


def parse_rare_sampling(spec, where: _Where, criteria: list, model, tolerances: dict, faults: dict,
                        budget_override: int | None = None) -> RareSampling:
    """Validate a rare-event ``sampling`` mapping (the schema calls this once the criteria are parsed)."""
    spec = _mapping(spec, where, SAMPLING_KEYS, ("method", "criterion", "max_variants"))
    method = spec["method"]
    if method not in CAMPAIGN_METHODS:
        raise (where / "method").error(f"must be one of {', '.join(CAMPAIGN_METHODS)} (crude Monte Carlo is "
                                       f"sampling: random), got {method!r}")
    names = [c.name for c in criteria]
    name = spec["criterion"]
    if name not in names:
        close = difflib.get_close_matches(str(name), names, n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else f" (criteria: {', '.join(names) or 'none'})"
        raise (where / "criterion").error(f"unknown criterion {name!r}{hint}")
    criterion = criteria[names.index(name)]
    problem = _continuity_problem(model, criterion.metric)
    if problem:
        raise (where / "criterion").error(f"{name} judges {criterion.metric}, {problem}: subset simulation and importance "
                                          f"sampling need a continuous margin")
    target_cov = _number(spec.get("target_cov", 0.1), where / "target_cov", 0.0, 1.0, strict_low=True)
    budget_where = _Where("--samples") if budget_override is not None else where / "max_variants"
    budget = budget_override if budget_override is not None else spec["max_variants"]
    max_variants = int(_number(budget, budget_where, 1, integer=True))
    per_level = spec.get("samples_per_level", DEFAULT_SAMPLES_PER_LEVEL[method])
    if per_level is not None:
        per_level = int(_number(per_level, where / "samples_per_level", 100, integer=True))
    components = int(_number(spec.get("mixture_components", 1), where / "mixture_components", 1, 10, integer=True))
    dim = _dimension_count(tolerances, faults)
    if dim == 0:
        raise where.error("the campaign has no uncertain input (no tolerances, no faults) to sample")
    try:
        rare_methods.check_arguments(dim, method, target_cov, max_variants, 0, per_level, components)
    except InputError as exc:  # "KEY: message" from sims.rare, which calls the budget max_calls
        key, message = str(exc).replace("max_calls", "max_variants").split(": ", 1)
        raise (where / key if key in SAMPLING_KEYS else where).error(message) from None
    return RareSampling(method, name, target_cov, max_variants, per_level, components)


def normal_columns(c: Campaign) -> list[str]:
    """Parquet column of each standard normal input, in the order of ``sampling.dimensions``."""
    return [f"normal_{kind}_{name}" for kind, name in dimensions(c)]


def signed_margin(criterion, values: np.ndarray, stroke_m: np.ndarray) -> np.ndarray:
    """Margin in the metric's unit, <= 0 where the criterion is violated."""
    value = np.abs(values) if criterion.absolute else values
    threshold = criterion.threshold_for(stroke_m)
    return threshold - value if criterion.op in (">", ">=") else value - threshold


class KernelLimitState:
    """The limit state ``sims.rare.estimate`` calls: standard normals -> variants -> campaign kernel -> margin.

    Batch k is chunk file k; a batch already in the manifest is replayed from its file after checking
    that its stored inputs are exactly the ones asked for.
    """

    def __init__(self, c: Campaign, manifest: dict, version: str, log, evaluate=None):
        self.c, self.manifest, self.version, self.log = c, manifest, version, log
        # (campaign, params, cols) -> frame: in process (looked up per call), or on Dask (distributed.py)
        self.evaluate = evaluate or (lambda c_, params, cols: evaluate_variants(c_, params, cols))
        self.spec = get_model(c.model)
        self.criterion = next(x for x in c.criteria if x.name == c.rare.criterion)
        self.columns = normal_columns(c)
        self.batch = 0
        self.variants = 0
        self.numerics_failed = 0
        self.stroke_row = self.spec.table.names.index(self.spec.stroke_parameter)

    def __call__(self, z: np.ndarray) -> np.ndarray:
        k, first = self.batch, self.variants
        self.batch += 1
        self.variants += len(z)
        done = self.manifest["chunks"].get(str(k))
        if done is not None:
            frame = pq.read_table(self.c.output / done["file"], columns=self.columns + ["margin", "status"]).to_pandas()
            if len(frame) != len(z) or not np.array_equal(frame[self.columns].to_numpy(), z):
                raise InputError(f"{self.c.output}: batch {k} on disk was drawn differently (code changed since?); "
                                 f"use another --out folder or delete it")
            self.numerics_failed += int((frame["status"] != "ok").sum())
            return frame["margin"].to_numpy()
        u = np.clip(ndtr(z), U_CLIP, 1.0 - U_CLIP)
        params, cols = variants_from_uniforms(self.c, u, np.arange(first, first + len(z), dtype=np.int64))
        frame = self.evaluate(self.c, params, cols)
        margin = signed_margin(self.criterion, frame[f"metric_{self.criterion.metric}"].to_numpy(), params[self.stroke_row])
        failed_numerically = (frame["status"] != "ok").to_numpy()
        margin = np.where(failed_numerically, -np.inf, margin)
        self.numerics_failed += int(failed_numerically.sum())
        for j, name in enumerate(self.columns):
            frame[name] = z[:, j]
        frame["margin"] = margin
        frame["batch"] = np.full(len(z), k, dtype=np.int64)
        atomic_write_bytes(self.c.output / chunk_file(k), _batch_bytes(frame, self.c, self.version, k, first))
        self.manifest["chunks"][str(k)] = {"file": chunk_file(k), "rows": len(frame)}
        _write_manifest(self.c.output, self.manifest)
        self.log(f"batch {k}: {len(z):,} variants ({self.variants:,} so far)")
        return margin


def _batch_bytes(frame: pd.DataFrame, c, version: str, k: int, first: int) -> bytes:
    """A batch's Parquet bytes with the campaign identity, its index and its variant range (the chunk
    metadata of sims.campaign.chunks; batches of a rare-event run differ in size, so the range is the
    batch's own, not chunk_size-based)."""
    import pyarrow as pa
    table = pa.Table.from_pandas(frame, preserve_index=False)
    return chunk_bytes(table, {"campaign_yaml": c.text, "campaign_hash": c.identity, "campaign_name": c.name,
                               "code_version": version, "model": c.model, "chunk_index": k, "variant_start": first,
                               "variant_stop": first + len(frame)})


def _write_manifest(folder: Path, manifest: dict) -> None:
    atomic_write_bytes(folder / MANIFEST, json.dumps(manifest, indent=1).encode())


def _prepare_folder(c: Campaign) -> dict:
    folder = c.output
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"output folder {folder}: not writable ({exc.strerror})") from None
    for leftover in folder.glob(".*.tmp-*"):
        leftover.unlink()
    path = folder / MANIFEST
    if path.exists():
        manifest = json.loads(path.read_text())
        if manifest.get("campaign_hash") != c.identity:
            raise InputError(f"{folder}: holds results of a different campaign (hash {manifest.get('campaign_hash')}, "
                             f"this file {c.identity}); use another --out folder or delete it")
        return manifest
    if any(folder.glob("chunk-*.parquet")):
        raise InputError(f"{folder}: has chunk files but no manifest; refusing to mix results")
    manifest = {"campaign_name": c.name, "campaign_file": c.file, "campaign_hash": c.identity,
                "code_version": code_version(), "model": c.model, "samples": c.samples, "chunk_size": c.chunk_size,
                "n_chunks": None, "chunks": {}, "complete": False,
                "rare": {"method": c.rare.method, "criterion": c.rare.criterion, "target_cov": c.rare.target_cov,
                         "max_variants": c.rare.max_variants, "result": None}}
    atomic_write_bytes(folder / "_campaign.yaml", c.text.encode())
    _write_manifest(folder, manifest)
    return manifest


def run_rare_campaign(c: Campaign, log=lambda msg: print(msg, file=sys.stderr), evaluate=None) -> dict:
    """Run (or resume) a rare-event campaign; returns the final manifest (its ``rare.result`` holds the estimate).
    ``evaluate``: how a batch of variants is simulated (in process; ``distributed.DaskBatchEvaluator`` on Dask)."""
    manifest = _prepare_folder(c)
    if manifest["complete"]:
        log(f"{c.output}: campaign '{c.name}' already complete; nothing to do")
        return manifest
    if manifest["chunks"]:
        log(f"{c.output}: resuming, replaying {len(manifest['chunks'])} batches from disk")
    limit_state = KernelLimitState(c, manifest, manifest["code_version"], log, evaluate)
    r = c.rare
    try:
        result = rare_methods.estimate(limit_state, len(limit_state.columns), r.method, target_cov=r.target_cov,
                                       max_calls=r.max_variants, seed=c.seed, samples_per_level=r.samples_per_level,
                                       mixture_components=r.mixture_components)
    except InputError as exc:  # name the campaign and its key; the batches so far stay on disk
        raise InputError(f"{c.file}: sampling: {str(exc).replace('max_calls', 'max_variants')}") from None
    # The level and weight of a variant are known only at the end (chain multiplicities, the pooled runs).
    offset = 0
    for k in range(limit_state.batch):
        path = c.output / chunk_file(k)
        frame = pq.read_table(path).to_pandas()
        rows = slice(offset, offset + len(frame))
        frame["level"] = result.sample_level[rows]
        frame["weight"] = result.sample_weight[rows]
        atomic_write_bytes(path, _batch_bytes(frame, c, manifest["code_version"], k, offset))
        offset += len(frame)
    manifest["rare"]["result"] = {
        "probability": result.probability, "cov": result.cov, "interval": list(result.interval),
        "variants": result.n_calls, "runs": result.runs, "levels_per_run": _levels_per_run(result),
        "numerics_failed": limit_state.numerics_failed, "converged": result.converged}
    manifest["complete"] = True
    _write_manifest(c.output, manifest)
    log(f"{c.output}: {result.summary()}")
    return manifest


def _levels_per_run(result) -> list[int]:
    counts = {}
    for level in result.levels:
        counts[level.run] = counts.get(level.run, 0) + 1
    return [counts[k] for k in sorted(counts)]


def weighted_probability(frame: pd.DataFrame) -> float:
    """The estimate recomputed from the stored variants: sum of weight over the violations (margin <= 0)."""
    return float(frame.loc[frame["margin"] <= 0, "weight"].sum())


def print_summary(frame: pd.DataFrame) -> int:
    """``sims summary`` of a rare-event results folder."""
    manifest = frame.attrs["manifest"]
    rare = manifest["rare"]
    result = rare["result"]
    print(f"# {manifest['campaign_name']} (hash {frame.attrs['campaign_hash']}, code {frame.attrs['code_version']}): "
          f"{rare['method']} on criterion {rare['criterion']}, target CoV {rare['target_cov']:g}, "
          f"budget {rare['max_variants']:,} variants{'' if result else '  [INCOMPLETE]'}")
    if not result:
        print(f"# {len(frame):,} variants evaluated so far; rerun `sims run` on the campaign to finish")
        return 0
    low, high = result["interval"]
    print(f"{'criterion':<22} {'P(fail)':>10} {'CoV':>6}   95 % interval            {'variants':>9} {'runs':>5}  levels")
    print(f"{rare['criterion']:<22} {result['probability']:>10.3e} {result['cov']:>6.3f}   [{low:.3e}, {high:.3e}]  "
          f"{result['variants']:>9,} {result['runs']:>5}  {min(result['levels_per_run'])}-{max(result['levels_per_run'])}")
    if result["numerics_failed"]:
        print(f"# {result['numerics_failed']} variants failed numerically and are counted as violations")
    if not result["converged"]:
        print(f"# the budget ran out above the target CoV {rare['target_cov']:g}")
    return 0
