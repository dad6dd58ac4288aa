"""Reading campaign results: ``load`` (pandas, with pyarrow filter pushdown) and ``summary``.

A test programme's results are the same one row per variant, its per-test metrics in columns
``metric_<test>.<metric>`` (docs/results.md); ``programme_tests`` lists its tests.

``pandas.read_parquet(folder)`` works on a results folder too (only chunk
files are Parquet there: ``sims run`` and ``load`` refuse a folder holding any
other); ``load`` additionally verifies and reads only the chunks the manifest
lists and marks an unfinished campaign in ``frame.attrs``.
"""
from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.dataset as ds
import pyarrow.parquet as pq

from .campaign.chunks import CHUNK_RE, chunk_file, chunk_range, inspect_chunk
from .parameters import InputError
from .stats import wilson_interval
from .strict import decode, load_json, load_yaml, read_bytes


MANIFEST_KEYS = {"campaign_hash": str, "samples": int, "chunk_size": int, "chunks": dict}


def manifest_from_text(data: bytes, path: Path) -> dict:
    """A manifest from its bytes, checked: UTF-8, one JSON object, the keys a reader relies on, their types."""
    manifest = load_json(decode(data, str(path)), str(path))
    for key, kind in MANIFEST_KEYS.items():
        if key not in manifest:
            raise InputError(f"{path}: {key}: missing (not a manifest of sims run, or damaged)")
        value = manifest[key]
        if isinstance(value, bool) or not isinstance(value, kind) or (kind is int and value <= 0):
            raise InputError(f"{path}: {key}: must be {'a positive integer' if kind is int else 'a ' + kind.__name__}, "
                             f"got {value!r:.60}")
    if manifest["samples"] > 10**15 or manifest["chunk_size"] > 10**9:
        raise InputError(f"{path}: samples/chunk_size: implausible ({manifest['samples']}, {manifest['chunk_size']})")
    # A rare-event run (sims.campaign.rare) writes batches of its own sizes until its estimate converges.
    n_chunks = len(manifest["chunks"]) if "rare" in manifest else -(-manifest["samples"] // manifest["chunk_size"])
    for k, entry in manifest["chunks"].items():
        where = f"{path}: chunks.{k}"
        if not (k.isdigit() and int(k) < n_chunks):
            raise InputError(f"{where}: not a chunk index of a campaign of {n_chunks} chunks")
        if not isinstance(entry, dict) or entry.get("file") != chunk_file(int(k)):
            raise InputError(f"{where}: must be {{file: {chunk_file(int(k))}, rows: ...}}, got {entry!r:.60}")
        rows = entry.get("rows")
        if isinstance(rows, bool) or not isinstance(rows, int) or rows < 0:
            raise InputError(f"{where}.rows: must be a non-negative integer, got {rows!r:.60}")
    return manifest


def read_manifest(folder: str | Path) -> dict:
    folder = Path(folder)
    path = folder / "_manifest.json"
    if not folder.is_dir():
        raise InputError(f"{folder}: not a folder")
    if not path.exists():
        raise InputError(f"{folder}: no campaign results here (_manifest.json missing)")
    return manifest_from_text(read_bytes(path, "manifest"), path)


def verify(folder: str | Path, unlisted: list | None = None) -> tuple[dict, list[Path], bool]:
    """Check every chunk the manifest lists (size, checksum, campaign, index, variant range) and that the
    folder holds no foreign Parquet file; returns (manifest, chunk paths in order, complete).

    A damaged folder is one line (InputError) naming the file and what is wrong, never a crash later.
    ``unlisted`` (a list) receives the names of verified chunks the manifest does not list yet.
    """
    folder = Path(folder)
    manifest = read_manifest(folder)
    identity, samples, size = manifest["campaign_hash"], manifest["samples"], manifest["chunk_size"]
    repair = f"rerun `sims run` with this folder as --out to repair it"
    paths = []
    offset = 0  # a rare-event run's batches hold consecutive variant ids of their own sizes
    for k, entry in sorted(manifest["chunks"].items(), key=lambda kv: int(kv[0])):
        f = folder / entry["file"]
        if not f.exists():
            raise InputError(f"{f}: listed in the manifest but missing; {repair}")
        start, stop = (offset, offset + entry["rows"]) if "rare" in manifest else chunk_range(int(k), size, samples)
        offset += entry["rows"]
        check = inspect_chunk(f, identity, int(k), start, stop, listed=entry)
        if check.state != "ok":
            raise InputError(f"{f}: {'damaged' if check.state == 'damaged' else 'foreign'} ({check.reason}); {repair}")
        paths.append(f)
    listed = {folder / v["file"] for v in manifest["chunks"].values()}
    for f in sorted(folder.glob("*.parquet")):
        if f in listed:
            continue
        m = CHUNK_RE.match(f.name)
        if m and int(m.group(1)) < -(-samples // size):
            start, stop = chunk_range(int(m.group(1)), size, samples)
            if inspect_chunk(f, identity, int(m.group(1)), start, stop).state != "foreign":
                if unlisted is not None:
                    unlisted.append(f.name)
                continue  # a chunk of this campaign not yet in the manifest (killed between the two renames)
        raise InputError(f"{f}: not a chunk of this campaign's results (pandas.read_parquet(folder) would mix it in); "
                         "move it out")
    if not paths:
        raise InputError(f"{folder}: no finished chunks yet")
    if "rare" in manifest:
        return manifest, paths, "result" in manifest["rare"]
    return manifest, paths, len(paths) == -(-samples // size)


def load(folder: str | Path, filters=None, columns: list[str] | None = None) -> pd.DataFrame:
    """All variants of a results folder as one DataFrame, sorted by variant.

    ``filters`` is pyarrow's filter expression or DNF list, e.g.
    ``[("fault_leakage_present", "==", True)]``; it is pushed down to the Parquet reader.
    ``frame.attrs`` holds the manifest, ``complete`` and the campaign's metadata.
    Every chunk is verified first (``verify``): a damaged or mixed folder is refused in one line.
    """
    folder = Path(folder)
    pending = []
    manifest, paths, complete = verify(folder, pending)
    files = [str(p) for p in paths]
    dataset = ds.dataset(files, format="parquet")
    expr = pq.filters_to_expression(filters) if isinstance(filters, list) else filters
    try:
        table = dataset.to_table(filter=expr, columns=columns)
    except (pa.ArrowInvalid, pa.ArrowKeyError, KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{folder}: cannot select {columns or 'all columns'} / {filters} ({exc})") from None
    frame = table.to_pandas()
    if "variant" in frame:
        frame = frame.sort_values("variant", kind="stable").reset_index(drop=True)
    meta = pq.ParquetFile(files[0]).schema_arrow.metadata or {}
    frame.attrs.update(
        manifest=manifest,
        complete=complete,
        variants_done=sum(v["rows"] for v in manifest["chunks"].values()),
        campaign_yaml=meta.get(b"campaign_yaml", b"").decode(errors="replace"),
        campaign_hash=meta.get(b"campaign_hash", b"").decode(errors="replace"),
        code_version=meta.get(b"code_version", b"").decode(errors="replace"),
        unlisted_chunks=pending,
    )
    return frame


def fault_families(frame: pd.DataFrame) -> list[str]:
    return sorted(c[len("fault_"):-len("_present")] for c in frame.columns if c.startswith("fault_") and c.endswith("_present"))


def criteria_names(frame: pd.DataFrame) -> list[str]:
    return [c[len("fail_"):] for c in frame.columns if c.startswith("fail_")]


def summary_table(frame: pd.DataFrame, confidence: float = 0.95) -> pd.DataFrame:
    """Failure probability per fault family (given present, alone or with others) and for fault-free
    variants, overall and per criterion, with Wilson intervals. Numerically failed variants are
    counted apart, never as passes or failures."""
    ok = frame["status"] == "ok"
    families = fault_families(frame)
    groups = [("no fault", ~frame[[f"fault_{f}_present" for f in families]].any(axis=1) if families else ok | ~ok)]
    groups += [(f, frame[f"fault_{f}_present"]) for f in families]
    groups.append(("all variants", ok | ~ok))
    rows = []
    for label, mask in groups:
        sel = frame[mask & ok]
        n_failed_numerics = int((mask & ~ok).sum())
        for crit in ["failed"] + [f"fail_{c}" for c in criteria_names(frame)]:
            k = int(sel[crit].sum()) if len(sel) else 0
            n = len(sel)
            low, high = wilson_interval(k, n, confidence)
            rows.append({"group": label, "criterion": crit.replace("fail_", "") if crit != "failed" else "any", "variants": n,
                         "failures": k, "probability": k / n if n else float("nan"), "ci_low": low, "ci_high": high,
                         "numerics_failed": n_failed_numerics})
    return pd.DataFrame(rows)


def campaign_of(frame: pd.DataFrame) -> dict:
    return load_yaml(frame.attrs.get("campaign_yaml") or "{}", "campaign_yaml metadata") or {}


def programme_tests(frame: pd.DataFrame) -> list[dict]:
    """The tests of a test programme's results, in order: name, profile, duration_s (from the campaign in
    the results' metadata; the file was validated when it ran). [] for a single-profile campaign."""
    from .models import get_model
    spec = campaign_of(frame)
    if not isinstance(spec, dict) or not spec.get("tests"):
        return []
    out = []
    for test in spec["tests"]:
        profiles = get_model(test.get("model", spec["model"])).profiles  # a test may run a model the campaign's embeds
        prof = test["profile"]
        name, settings = (prof, {}) if isinstance(prof, str) else (prof["name"], prof.get("settings") or {})
        out.append({"name": test["name"], "profile": name,
                    "duration_s": profiles.build_profile(name, settings, test.get("duration")).duration_s})
    return out


def criterion_tests(frame: pd.DataFrame) -> dict:
    """Criterion name -> the programme test it judges ("" in a single-profile campaign)."""
    spec = campaign_of(frame)
    criteria = spec.get("criteria") if isinstance(spec, dict) else None
    return {c["name"]: c.get("test", "") for c in criteria or [] if isinstance(c, dict) and "name" in c}
