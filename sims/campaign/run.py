"""`sims run`: a campaign in chunks, each chunk one atomically written Parquet file, resumable.

A chunk runs every test of the campaign (one, or a programme's ``tests:``) on the same sampled
variants and writes one row per variant (``evaluate_variants``).

Folder layout (``results/<name>/``)::

    _manifest.json         campaign identity (hash), code version, chunks done (atomic rewrite)
    _campaign.yaml         the campaign file as run (the leading "_" keeps both out of read_parquet)
    chunk-000000.parquet   rows of variants [0, chunk_size), ...

A killed run loses at most the chunk in flight: a chunk exists only once its
file is renamed into place, and the manifest is rewritten (also by rename)
after each chunk. Every chunk file carries its campaign hash, chunk index,
variant range and data checksum (``chunks.py``); the manifest lists each
chunk's size and SHA-256. On restart the whole folder is verified before
anything is written (``scan_folder``): chunks of this campaign at their place
and intact are kept (or adopted, when a kill came between the chunk and the
manifest), damaged ones (truncated, corrupted, a copy under another index) are
recomputed, listed-but-missing ones rerun, a missing or corrupt manifest is
rebuilt from the verified chunks, and a folder with another campaign's chunk or
a foreign Parquet file is refused (one line, exit 2, nothing changed). Each
action is reported in one line.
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
from ..parameters import InputError
from ..models import embedded_parameter_rows, get_model
from ..results import manifest_from_text
from ..io import atomic_write_bytes
from .chunks import CHUNK_RE, chunk_bytes, chunk_file, chunk_range, inspect_chunk, sha256
from .sampling import sample_chunk
from .schema import OPERATORS, Campaign, metric_column

MANIFEST = "_manifest.json"  # leading "_": pyarrow (and pandas.read_parquet) skip it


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


SOLVER_STATS = ("steps_accepted", "steps_rejected", "error_estimate_max")  # the solver_* columns of each test
ALARM_METRICS = {"position_deviation": "position_alarm_time_s", "pressure_band": "pressure_alarm_time_s"}


def evaluate_variants(c: Campaign, params: np.ndarray, cols: pd.DataFrame) -> pd.DataFrame:
    """Simulate and judge sampled variants (``params``, ``cols`` as from sampling.sample_chunk).

    Every test of the campaign runs on the same parameter matrix (the same draws, the same fault
    onsets in each test's own time). A single-profile campaign's columns carry no test prefix.
    """
    spec = c.spec
    n = params.shape[1]
    cols = dict(cols.items())  # column -> Series: a frame built once at the end (a programme adds hundreds)
    ok = np.ones(n, dtype=bool)
    test_ok = {}
    values = {}  # metric column -> its array (what the criteria judge)
    for test in c.tests:
        # A test may bench a model the campaign's embeds (the actuator alone, out of its plant): it runs on
        # that model's rows of the same parameter matrix, so its draws are the variant's draws.
        test_spec = spec if test.model in ("", spec.name) else get_model(test.model)
        test_params = params if test_spec is spec else np.ascontiguousarray(params[embedded_parameter_rows(spec, test_spec)])
        profile = test_spec.profiles.build_profile(test.profile, test.profile_settings, test.duration_s)
        settings = test_spec.metric_settings(profile, test.metric_settings, "metrics")
        metrics, status, _cols, _tr, step_stats = test_spec.run_kernel(test_spec, test_params, profile, test.solver, settings,
                                                                       (), None, None)
        for j, name in enumerate(test_spec.metric_names):
            values[test.column(name)] = metrics[j]
            cols[test.column(name)] = metrics[j]
        for name in SOLVER_STATS:
            cols[test.column(name, "solver")] = step_stats[name]
        test_ok[test.name] = status == 0
        ok &= status == 0
    if c.is_programme:
        for column, times in _programme_time_columns(c, values, n).items():
            cols[column] = times
    stroke = params[spec.table.names.index(spec.stroke_parameter)]
    failed = np.zeros(n, dtype=bool)

    def nullable(flags: np.ndarray) -> pd.arrays.BooleanArray:
        # A numerically failed variant (in any of its tests) neither passes nor fails: its verdicts are null.
        return pd.arrays.BooleanArray(flags & ok, ~ok)

    for crit in c.criteria:
        judged = values[crit.column]
        violated = OPERATORS[crit.op](np.abs(judged) if crit.absolute else judged, crit.threshold_for(stroke))
        failed |= violated
        cols[f"fail_{crit.name}"] = nullable(violated)
    cols["failed"] = nullable(failed)
    cols["status"] = _status(ok)
    if c.is_programme:
        for name, passed in test_ok.items():
            cols[f"status_{name}"] = _status(passed)
    return pd.DataFrame(cols)


def _status(ok: np.ndarray) -> pd.Categorical:
    return pd.Categorical(np.where(ok, "ok", "numerics_failed"), categories=["ok", "numerics_failed"])


def _programme_time_columns(c: Campaign, values: dict, n: int) -> dict:
    """The alarm and tracking-exceedance times of a programme on one time line, its tests back to back
    (``Campaign.test_start_s``): what the FMEA's detection compares (an alarm counts if raised before or
    when the criterion is violated). A monitor counts only in the tests that declare it; inf = never."""
    start = c.test_start_s
    out = {}
    for monitor, metric in ALARM_METRICS.items():
        first = np.full(n, np.inf)
        for test in c.tests:
            if monitor in test.monitors:
                t = values[test.column(metric)]
                first = np.minimum(first, np.where(np.isnan(t), np.inf, start[test.name] + t))
        out[f"metric_{metric}"] = first
    tracking = c.tracking_test
    exceed = np.full(n, np.inf) if tracking is None else \
        start[tracking] + values[metric_column(tracking, "tracking_exceed_time_s")]
    out["metric_tracking_exceed_time_s"] = exceed
    return out


def _parquet_bytes(frame: pd.DataFrame, c: Campaign, version: str, k: int) -> bytes:
    table = pa.Table.from_pandas(frame, preserve_index=False)
    start, stop = chunk_range(k, c.chunk_size, c.samples)
    return chunk_bytes(table, {"campaign_yaml": c.text, "campaign_hash": c.identity, "campaign_name": c.name,
                               "code_version": version, "model": c.model, "chunk_index": k, "variant_start": start,
                               "variant_stop": stop})


def chunk_entry(k: int, data: bytes, rows: int) -> dict:
    """The manifest's record of a written chunk: what a resume and a reader check the file against."""
    return {"file": chunk_file(k), "rows": rows, "bytes": len(data), "sha256": sha256(data)}


def write_chunk(folder: Path, c: Campaign, version: str, k: int, frame: pd.DataFrame) -> dict:
    data = _parquet_bytes(frame, c, version, k)
    atomic_write_bytes(folder / chunk_file(k), data)
    return chunk_entry(k, data, len(frame))


def _write_manifest(folder: Path, manifest: dict) -> None:
    atomic_write_bytes(folder / MANIFEST, json.dumps(manifest, indent=1).encode())


def _read_manifest_state(path: Path) -> tuple[dict | None, str]:
    """(manifest, "") if the file is a well-formed manifest, else (None, why not)."""
    if not path.exists():
        return None, "missing"
    try:
        manifest = manifest_from_text(path.read_bytes(), path)
    except InputError as exc:
        return None, str(exc).replace(f"{path}: ", "")
    except OSError as exc:
        return None, f"unreadable ({exc.strerror})"
    return manifest, ""


def _new_manifest(c: Campaign, version: str) -> dict:
    return {"campaign_name": c.name, "campaign_file": c.file, "campaign_hash": c.identity, "code_version": version,
            "model": c.model, "samples": c.samples, "chunk_size": c.chunk_size, "n_chunks": c.n_chunks, "chunks": {},
            "complete": False}


def check_output_folder(folder: Path) -> None:
    """--out must be a folder (or not exist yet) in a writable place: checked before any work."""
    if folder.exists() and not folder.is_dir():
        raise InputError(f"output folder {folder}: not writable (it is a file, not a folder)")
    parent = folder
    while not parent.exists():
        if parent.parent == parent:
            break
        parent = parent.parent
    if not parent.is_dir():
        raise InputError(f"output folder {folder}: not writable ({parent} is a file, not a folder)")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"output folder {folder}: not writable (no write permission in {parent})")


def scan_folder(c: Campaign, log=lambda msg: None) -> tuple[dict, list[str], bool]:
    """Verify a results folder against campaign ``c`` without writing anything.

    Returns (manifest of the verified chunks, log lines, whether the manifest on disk must be rewritten).
    Raises InputError (one line) for a folder that holds another campaign's results or foreign files.
    """
    folder = c.output
    path = folder / MANIFEST
    manifest, why = _read_manifest_state(path)
    if manifest is not None and manifest.get("campaign_hash") != c.identity:
        raise InputError(
            f"{folder}: holds results of a different campaign (hash {manifest.get('campaign_hash')}, this file "
            f"{c.identity}); use another --out folder or delete it")
    listed = dict(manifest["chunks"]) if manifest is not None else {}
    lines = []
    files = {}
    for f in sorted(folder.iterdir()):
        m = CHUNK_RE.match(f.name)
        if m and not f.is_file():
            raise InputError(f"{f}: not a file (a chunk name taken by a folder or a device); move it out or use another --out")
        if m:
            files[int(m.group(1))] = f
        elif f.suffix == ".parquet" and not f.name.startswith((".", "_")):
            raise InputError(f"{f}: a Parquet file that is not a chunk of campaign '{c.name}' in its results folder "
                             "(pandas.read_parquet(folder) would mix it in); move it out or use another --out")
    verified, version, changed = {}, None, manifest is None
    for k, f in sorted(files.items()):
        if k >= c.n_chunks:
            raise InputError(f"{f}: not a chunk of campaign '{c.name}' (it has {c.n_chunks} chunks); move it out "
                             "or use another --out")
        start, stop = chunk_range(k, c.chunk_size, c.samples)
        entry = listed.get(str(k))
        check = inspect_chunk(f, c.identity, k, start, stop, listed=entry if isinstance(entry, dict) else None)
        if check.state == "foreign":
            raise InputError(f"{f}: {check.reason}; refusing to mix results (move it out or use another --out)")
        if check.state == "damaged":
            lines.append(f"{f.name}: damaged ({check.reason}); it will be recomputed")
            changed |= str(k) in listed
            continue
        verified[str(k)] = {"file": f.name, "rows": check.rows, "bytes": check.size, "sha256": check.sha256}
        version = version or check.code_version
        if str(k) not in listed:
            if manifest is not None:
                lines.append(f"{f.name}: finished but not in the manifest (killed before the manifest update); "
                             "verified and adopted")
            changed = True
        elif listed[str(k)] != verified[str(k)]:
            changed = True  # an entry of an older manifest format: rewritten with its size and checksum
    for k in sorted(set(listed) - set(verified), key=lambda x: int(x) if x.isdigit() else -1):
        if not (k.isdigit() and int(k) in files):
            lines.append(f"{chunk_file(int(k)) if k.isdigit() else k}: listed in the manifest but missing; "
                         "it will be recomputed")
            changed = True
    if manifest is None:
        if verified or path.exists():
            lines.insert(0, f"{path.name}: {why}; rebuilt from {len(verified)} verified chunk files")
        manifest = _new_manifest(c, version or code_version())
    manifest["chunks"] = dict(sorted(verified.items(), key=lambda kv: int(kv[0])))
    complete = len(verified) == c.n_chunks
    changed |= manifest.get("complete") != complete
    manifest["complete"] = complete
    return manifest, lines, changed


def prepare_folder(c: Campaign, log=lambda msg: print(msg, file=sys.stderr)) -> dict:
    """Create or reopen the output folder after verifying everything in it; returns the manifest.

    Nothing is written (and nothing removed) before the whole folder has been verified: a
    refusal leaves the folder exactly as it was.
    """
    folder = c.output
    check_output_folder(folder)
    if (folder / MANIFEST).is_dir() or (folder / "_campaign.yaml").is_dir():
        raise InputError(f"{folder}: {MANIFEST} or _campaign.yaml is a folder; not a results folder of sims run")
    fresh = not folder.exists()
    if fresh:
        manifest, lines, changed = _new_manifest(c, code_version()), [], True
    else:
        manifest, lines, changed = scan_folder(c)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise InputError(f"output folder {folder}: not writable ({exc.strerror})") from None
    for leftover in folder.glob(".*.tmp-*"):
        leftover.unlink()
    for line in lines:
        log(f"{folder}: {line}")
    if not (folder / "_campaign.yaml").exists():
        atomic_write_bytes(folder / "_campaign.yaml", c.text.encode())
    if changed:
        _write_manifest(folder, manifest)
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
    manifest = prepare_folder(c, log)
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
            manifest["chunks"][str(k)] = write_chunk(folder, c, version, k, frame)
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
