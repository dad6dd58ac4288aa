"""Chunk files that say what they are, and the checks that read them back.

Each ``chunk-NNNNNN.parquet`` carries in its Parquet key-value metadata the
campaign hash, its chunk index, its variant-id range ``[variant_start,
variant_stop)`` and ``data_sha256``: the SHA-256 of the file's column data (the
bytes between the leading ``PAR1`` and the footer, which the key-value metadata
does not change). The manifest lists each chunk with its size and the SHA-256
of the whole file.

``inspect_chunk`` classifies one file without trusting its name:

- ``ok``: of this campaign, at its place (index and variant range), data intact;
- ``foreign``: readable, but of another campaign (or not a chunk of ``sims run``
  at all): never adopted, never deleted; the folder is refused;
- ``damaged``: of this campaign (or unreadable, e.g. truncated) but wrong:
  data checksum, row count, index or variant range (a copy of chunk 0 saved as
  chunk 1): rerun, replacing it.

Chunks written before these keys existed (campaign hash only) are checked by
their ``variant`` column instead of the checksum.
"""
from __future__ import annotations

import hashlib
import re
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

CHUNK_RE = re.compile(r"^chunk-(\d{6})\.parquet$")


def chunk_file(k: int) -> str:
    return f"chunk-{k:06d}.parquet"


def chunk_range(k: int, chunk_size: int, samples: int) -> tuple[int, int]:
    start = k * chunk_size
    return start, min(start + chunk_size, samples)


def data_region(data: bytes) -> bytes | None:
    """The column-data bytes of a Parquet file (between the magic and the footer), None if not Parquet."""
    if len(data) < 12 or data[:4] != b"PAR1" or data[-4:] != b"PAR1":
        return None
    footer = struct.unpack("<I", data[-8:-4])[0]
    end = len(data) - 8 - footer
    if end < 4:
        return None
    return data[4:end]


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def chunk_bytes(table: pa.Table, meta: dict) -> bytes:
    """Parquet bytes of a chunk with ``meta`` plus ``data_sha256`` in the key-value metadata."""
    import io

    def write(m: dict) -> bytes:
        buf = io.BytesIO()
        pq.write_table(table.replace_schema_metadata(m), buf)
        return buf.getvalue()

    base = {**(table.schema.metadata or {}), **{k.encode(): str(v).encode() for k, v in meta.items()}}
    first = write(base)
    digest = sha256(data_region(first))
    final = write({**base, b"data_sha256": digest.encode()})
    if sha256(data_region(final)) != digest:  # the writer changed its column bytes with the metadata
        raise RuntimeError("chunk checksum: Parquet column data changed with the key-value metadata")
    return final


@dataclass
class ChunkCheck:
    state: str      # ok | foreign | damaged
    reason: str     # one phrase, for the log line
    rows: int = 0
    size: int = 0
    sha256: str = ""
    campaign_hash: str = ""
    code_version: str = ""


def inspect_chunk(path: Path, identity: str, k: int, start: int, stop: int, data: bytes | None = None,
                  listed: dict | None = None) -> ChunkCheck:
    """Classify one chunk file (see the module docstring). ``listed``: its manifest entry, if any."""
    try:
        data = path.read_bytes() if data is None else data
    except OSError as exc:
        return ChunkCheck("damaged", f"cannot be read ({exc.strerror})")
    size, digest = len(data), sha256(data)
    region = data_region(data)
    if region is None:
        return ChunkCheck("damaged", f"not a complete Parquet file ({size:,} bytes; truncated?)", size=size, sha256=digest)
    try:
        pf = pq.ParquetFile(pa.BufferReader(data))
        meta = {k_.decode(errors="replace"): v.decode(errors="replace") for k_, v in (pf.schema_arrow.metadata or {}).items()}
        rows = pf.metadata.num_rows
    except Exception as exc:  # noqa: BLE001 - any parser failure: not a readable Parquet file
        return ChunkCheck("damaged", f"not a readable Parquet file ({exc.__class__.__name__})", size=size, sha256=digest)
    owner = meta.get("campaign_hash", "")
    if not owner:
        return ChunkCheck("foreign", "not a chunk written by sims run (no campaign_hash metadata)", rows, size, digest)
    if owner != identity:
        return ChunkCheck("foreign", f"belongs to campaign {owner}, not {identity}", rows, size, digest, owner)
    out = ChunkCheck("ok", "", rows, size, digest, owner, meta.get("code_version", ""))
    if rows != stop - start:
        return ChunkCheck("damaged", f"{rows} rows, expected {stop - start}", rows, size, digest, owner)
    if "chunk_index" in meta:
        if meta.get("chunk_index") != str(k) or meta.get("variant_start") != str(start) or meta.get("variant_stop") != str(stop):
            return ChunkCheck("damaged", f"holds chunk {meta.get('chunk_index')} (variants {meta.get('variant_start')}-"
                              f"{int(meta.get('variant_stop', 0)) - 1}), not chunk {k} (a copy?)", rows, size, digest, owner)
        if meta.get("data_sha256") != sha256(region):
            return ChunkCheck("damaged", "data checksum mismatch (corrupted)", rows, size, digest, owner)
        return _against_manifest(out, listed)
    # A chunk from before the chunk metadata: check its variant ids.
    try:
        variants = pf.read(columns=["variant"]).column("variant").to_numpy()
    except Exception as exc:  # noqa: BLE001
        return ChunkCheck("damaged", f"variant column unreadable ({exc.__class__.__name__})", rows, size, digest, owner)
    if not np.array_equal(variants, np.arange(start, stop)):
        return ChunkCheck("damaged", f"variant ids are not {start}-{stop - 1} (a copy?)", rows, size, digest, owner)
    return _against_manifest(out, listed)


def _against_manifest(check: ChunkCheck, listed: dict | None) -> ChunkCheck:
    """A chunk intact in itself that is not the file the manifest recorded (size or SHA-256) is damaged."""
    if listed is None:
        return check
    if listed.get("rows") not in (None, check.rows):
        return ChunkCheck("damaged", f"{check.rows} rows, the manifest recorded {listed['rows']}", check.rows,
                          check.size, check.sha256, check.campaign_hash, check.code_version)
    if listed.get("bytes") not in (None, check.size):
        return ChunkCheck("damaged", f"{check.size:,} bytes, the manifest recorded {listed['bytes']}", check.rows,
                          check.size, check.sha256, check.campaign_hash, check.code_version)
    if listed.get("sha256") not in (None, check.sha256):
        return ChunkCheck("damaged", "SHA-256 differs from the manifest's", check.rows, check.size, check.sha256,
                          check.campaign_hash, check.code_version)
    return check
