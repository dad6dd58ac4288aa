"""`sims run`: a campaign in chunks, each chunk one atomically written Parquet file, resumable.

Folder layout (``results/<name>/``)::

    _manifest.json         campaign identity (hash), code version, chunks done (atomic rewrite)
    _campaign.yaml         the campaign file as run (the leading "_" keeps both out of read_parquet)
    chunk-000000.parquet   rows of variants [0, chunk_size), ...

A killed run loses at most the chunk in flight: a chunk exists only once its
file is renamed into place, and the manifest is rewritten (also by rename)
after each chunk. On restart, leftover temporary files are removed and chunk
files missing from the manifest (killed between the two renames) are
verified and adopted, so no chunk is ever duplicated or half-written.
"""
from __future__ import annotations

import io
import json
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from .. import __version__
from ..models import get_model
from ..parameters import InputError
from ..simulate import metric_settings, run_kernel
from ..traces import atomic_write_bytes
from .sampling import sample_chunk
from .schema import OPERATORS, Campaign

MANIFEST = "_manifest.json"  # leading "_": pyarrow (and pandas.read_parquet) skip it


def chunk_file(k: int) -> str:
    return f"chunk-{k:06d}.parquet"


def code_version() -> str:
    """Package version plus the git commit of the checkout, when there is one."""
    root = Path(__file__).resolve().parents[2]
    head = root / ".git" / "HEAD"
    try:
        ref = head.read_text().strip()
        if ref.startswith("ref: "):
            ref = (root / ".git" / ref[5:]).read_text().strip()
        return f"{__version__}+g{ref[:10]}"
    except OSError:
        return __version__


def evaluate_chunk(c: Campaign, k: int) -> pd.DataFrame:
    """Sample, simulate and judge chunk k: one row per variant (the results schema)."""
    start = k * c.chunk_size
    stop = min(start + c.chunk_size, c.samples)
    params, cols = sample_chunk(c, start, stop)
    return evaluate_variants(c, params, cols)


def evaluate_variants(c: Campaign, params: np.ndarray, cols: pd.DataFrame) -> pd.DataFrame:
    """Simulate and judge sampled variants (``params``, ``cols`` as from sampling.sample_chunk)."""
    spec = get_model(c.model)
    n = params.shape[1]
    profile = spec.profiles.build_profile(c.profile, c.profile_settings, c.duration_s)
    settings = metric_settings(profile, c.metric_settings, model=c.model)
    metrics, status, _cols, _tr = run_kernel(c.model, params, profile, c.dt_s, settings)
    ok = status == 0
    for j, name in enumerate(spec.metric_names):
        cols[f"metric_{name}"] = metrics[j]
    stroke = params[spec.table.names.index(spec.stroke_parameter)]
    failed = np.zeros(n, dtype=bool)

    def nullable(flags: np.ndarray) -> pd.arrays.BooleanArray:
        # A numerically failed variant neither passes nor fails: its verdicts are null.
        return pd.arrays.BooleanArray(flags & ok, ~ok)

    for crit in c.criteria:
        values = metrics[list(spec.metric_names).index(crit.metric)]
        violated = OPERATORS[crit.op](np.abs(values) if crit.absolute else values, crit.threshold_for(stroke))
        failed |= violated
        cols[f"fail_{crit.name}"] = nullable(violated)
    cols["failed"] = nullable(failed)
    cols["status"] = pd.Categorical(np.where(ok, "ok", "numerics_failed"), categories=["ok", "numerics_failed"])
    return pd.DataFrame(cols)


def _parquet_bytes(frame: pd.DataFrame, c: Campaign, version: str) -> bytes:
    table = pa.Table.from_pandas(frame, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta.update({b"campaign_yaml": c.text.encode(), b"campaign_hash": c.identity.encode(),
                 b"campaign_name": c.name.encode(), b"code_version": version.encode(), b"model": c.model.encode()})
    buf = io.BytesIO()
    pq.write_table(table.replace_schema_metadata(meta), buf)
    return buf.getvalue()


def _write_manifest(folder: Path, manifest: dict) -> None:
    atomic_write_bytes(folder / MANIFEST, json.dumps(manifest, indent=1).encode())


def prepare_folder(c: Campaign) -> dict:
    """Create or reopen the output folder; returns the manifest (chunks done so far)."""
    folder = c.output
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise InputError(f"output folder {folder}: not writable ({exc.strerror})") from None
    for leftover in folder.glob(".*.tmp-*"):
        leftover.unlink()
    path = folder / MANIFEST
    if path.exists():
        manifest = json.loads(path.read_text())
        if manifest.get("campaign_hash") != c.identity:
            raise InputError(
                f"{folder}: holds results of a different campaign (hash {manifest.get('campaign_hash')}, this file "
                f"{c.identity}); use another --out folder or delete it")
    else:
        if any(folder.glob("chunk-*.parquet")):
            raise InputError(f"{folder}: has chunk files but no manifest; refusing to mix results")
        manifest = {"campaign_name": c.name, "campaign_file": c.file, "campaign_hash": c.identity,
                    "code_version": code_version(), "model": c.model, "samples": c.samples, "chunk_size": c.chunk_size,
                    "n_chunks": c.n_chunks, "chunks": {}, "complete": False}
        atomic_write_bytes(folder / "_campaign.yaml", c.text.encode())
        _write_manifest(folder, manifest)
    # Adopt chunk files renamed into place after the last manifest write (a kill between the two renames).
    for f in sorted(folder.glob("chunk-*.parquet")):
        k = int(f.stem.split("-")[1])
        if str(k) not in manifest["chunks"]:
            expected = min(c.chunk_size, c.samples - k * c.chunk_size)
            try:
                rows = pq.ParquetFile(f).metadata.num_rows
            except Exception:  # noqa: BLE001 - unreadable means not a finished chunk
                rows = -1
            if rows == expected:
                manifest["chunks"][str(k)] = {"file": f.name, "rows": rows}
            else:
                f.unlink()
    return manifest


class _Progress:
    def __init__(self, total: int, done: int, stream=sys.stderr):
        self.total, self.done0, self.stream = total, done, stream
        self.tty = stream.isatty()
        self.t0 = time.perf_counter()

    def update(self, done: int, chunk: int, n_chunks: int) -> None:
        elapsed = time.perf_counter() - self.t0
        rate = (done - self.done0) / elapsed if elapsed > 0 else 0.0
        eta = (self.total - done) / rate if rate > 0 else float("inf")
        line = (f"{done:>9,}/{self.total:,} variants  chunk {chunk + 1}/{n_chunks}  {rate:,.0f} variants/s  "
                f"ETA {eta:,.0f} s")
        if self.tty:
            width = 30
            filled = int(width * done / self.total)
            self.stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {line}")
            if done >= self.total:
                self.stream.write("\n")
        else:
            self.stream.write(line + "\n")
        self.stream.flush()


def run_campaign(c: Campaign, log=lambda msg: print(msg, file=sys.stderr), max_chunks: int | None = None) -> dict:
    """Run (or resume) a campaign; returns the final manifest."""
    if c.rare is not None:  # subset simulation / importance sampling: sims/campaign/rare.py
        from .rare import run_rare_campaign
        return run_rare_campaign(c, log)
    manifest = prepare_folder(c)
    folder = c.output
    todo = [k for k in range(c.n_chunks) if str(k) not in manifest["chunks"]]
    if not todo:
        log(f"{folder}: campaign '{c.name}' already complete ({c.samples:,} variants); nothing to do")
        return manifest
    if manifest["chunks"]:
        log(f"{folder}: resuming, {len(manifest['chunks'])} of {c.n_chunks} chunks already done")
    version = manifest["code_version"]
    done = sum(v["rows"] for v in manifest["chunks"].values())
    progress = _Progress(c.samples, done)
    stop = {"now": False}

    def on_sigint(signum, frame):
        if stop["now"]:
            raise KeyboardInterrupt
        stop["now"] = True
        log("\ninterrupt: finishing the chunk in flight, then stopping (Ctrl-C again to abort it)")

    previous = signal.signal(signal.SIGINT, on_sigint)
    try:
        for count, k in enumerate(todo):
            if stop["now"] or (max_chunks is not None and count >= max_chunks):
                break
            frame = evaluate_chunk(c, k)
            atomic_write_bytes(folder / chunk_file(k), _parquet_bytes(frame, c, version))
            manifest["chunks"][str(k)] = {"file": chunk_file(k), "rows": len(frame)}
            manifest["complete"] = len(manifest["chunks"]) == c.n_chunks
            _write_manifest(folder, manifest)
            done += len(frame)
            progress.update(done, k, c.n_chunks)
    finally:
        signal.signal(signal.SIGINT, previous)
    if stop["now"]:
        log(f"stopped after {len(manifest['chunks'])} of {c.n_chunks} chunks; rerun the same command to resume")
        raise KeyboardInterrupt
    return manifest
