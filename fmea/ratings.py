"""Rating tables as data: probability -> O or D (1-10), and the Action Priority table (S, O, D) -> H/M/L.

The shipped tables live in ``fmea/tables/`` (CSV with a ``#`` comment header that cites the
source); a campaign may name its own (``fmea.occurrence_table`` etc., relative to the campaign
file). Every table is checked when it is read: a probability table must cover [0, 1] without
gaps or overlaps and its ratings must run the right way; an AP table must give exactly one
priority to each of the 1000 (S, O, D) cells. A bad table is an ``InputError`` naming the file
and the column.
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from sims.parameters import InputError
from sims.strict import decode, read_text

TABLES = resources.files("fmea") / "tables"
DEFAULT_TABLES = {
    "occurrence_table": "occurrence_aiag_fmea4.csv",
    "detection_table": "detection_monitor_coverage.csv",
    "action_priority_table": "action_priority_aiag_vda_2019.csv",
    "severity_table": "severity_turbine_consequence.csv",
}


@dataclass(frozen=True)
class RatingTable:
    """Bands [p_low, p_high) of a probability, each with a rating; the band ending at 1 includes 1."""

    kind: str  # "occurrence" (rating rises with p) or "detection" (rating falls with p)
    path: str
    ratings: np.ndarray
    p_low: np.ndarray
    p_high: np.ndarray
    criteria: tuple
    source: str

    def rate(self, p: float) -> int | None:
        """The rating of probability ``p`` (None for nan: no evidence, no rating)."""
        if p is None or not math.isfinite(p):
            return None
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"probability {p} outside [0, 1]")
        i = int(np.searchsorted(self.p_low, p, side="right")) - 1
        return int(self.ratings[i])


@dataclass(frozen=True)
class ActionPriorityTable:
    path: str
    grid: np.ndarray  # [11, 11, 11] of "H"/"M"/"L", index = (S, O, D); index 0 unused
    check: np.ndarray  # same shape: how each cell was verified (text, may be empty)
    rows: tuple  # the band rows as read, for the report
    source: str

    def priority(self, s: int, o: int, d: int) -> str:
        for name, v in (("S", s), ("O", o), ("D", d)):
            if not (isinstance(v, (int, np.integer)) and 1 <= v <= 10):
                raise ValueError(f"{name} must be an integer 1-10, got {v!r}")
        return str(self.grid[s, o, d])

    def check_of(self, s: int, o: int, d: int) -> str:
        return str(self.check[s, o, d])


def _read_csv(path: str, text: str, required: tuple) -> tuple[list[dict], str]:
    """Rows of a ``#``-commented CSV and its comment header (the source citation)."""
    comments = [ln[1:].strip() for ln in text.splitlines() if ln.lstrip().startswith("#")]
    body = "\n".join(ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#"))
    reader = csv.DictReader(io.StringIO(body))
    try:
        header = [h.strip() for h in (reader.fieldnames or [])]
    except csv.Error as exc:
        raise InputError(f"{path}: not a CSV table ({exc})") from None
    for h in header:
        if header.count(h) > 1:
            raise InputError(f"{path}: column '{h}' appears more than once")
    for col in required:
        if col not in header:
            raise InputError(f"{path}: missing column '{col}' (columns: {', '.join(header) or 'none'})")
    try:
        rows = [{k.strip(): (v if isinstance(v, str) else "").strip() for k, v in r.items() if k is not None} for r in reader]
    except csv.Error as exc:
        raise InputError(f"{path}: not a CSV table ({exc})") from None
    if not rows:
        raise InputError(f"{path}: no rows")
    return rows, "\n".join(comments)


def _number(path: str, row: int, col: str, value: str, integer: bool = False) -> float:
    try:
        v = float(value)
    except ValueError:
        raise InputError(f"{path}: {col}: row {row}: not a number: {value!r}") from None
    if not math.isfinite(v) or (integer and v != int(v)):
        raise InputError(f"{path}: {col}: row {row}: must be {'an integer' if integer else 'finite'}, got {value!r}")
    return v


def _text(source) -> tuple[str, str]:
    """(name for messages, text) of a path or a package resource: UTF-8, no NUL bytes, a file of sane size."""
    if isinstance(source, Path):
        return str(source), read_text(source, "rating table")
    try:
        return str(source), decode(source.read_bytes(), str(source))
    except OSError as exc:
        raise InputError(f"{source}: cannot read ({exc.strerror})") from None


def load_rating_table(source, kind: str) -> RatingTable:
    """Read and check a probability -> rating table (``kind`` "occurrence" or "detection")."""
    path, text = _text(source)
    rows, comments = _read_csv(path, text, ("rating", "p_low", "p_high"))
    rating = np.array([_number(path, i + 1, "rating", r["rating"], integer=True) for i, r in enumerate(rows)], dtype=int)
    low = np.array([_number(path, i + 1, "p_low", r["p_low"]) for i, r in enumerate(rows)])
    high = np.array([_number(path, i + 1, "p_high", r["p_high"]) for i, r in enumerate(rows)])
    for i in range(len(rows)):
        if not 1 <= rating[i] <= 10:
            raise InputError(f"{path}: rating: row {i + 1}: must be 1-10, got {rating[i]}")
        if not (0.0 <= low[i] < high[i] <= 1.0):
            raise InputError(f"{path}: p_low/p_high: row {i + 1}: need 0 <= p_low < p_high <= 1, got [{low[i]:g}, {high[i]:g})")
    if len(set(rating.tolist())) != len(rating):
        raise InputError(f"{path}: rating: a rating appears in more than one row")
    order = np.argsort(low, kind="stable")
    rating, low, high = rating[order], low[order], high[order]
    criteria = tuple(rows[i].get("criterion", "") for i in order)
    if low[0] != 0.0:
        raise InputError(f"{path}: p_low: gap, no rating for probabilities [0, {low[0]:g})")
    if high[-1] != 1.0:
        raise InputError(f"{path}: p_high: gap, no rating for probabilities [{high[-1]:g}, 1]")
    for i in range(len(low) - 1):
        if high[i] < low[i + 1]:
            raise InputError(f"{path}: p_low/p_high: gap, no rating for probabilities [{high[i]:g}, {low[i + 1]:g}) "
                             f"(between ratings {rating[i]} and {rating[i + 1]})")
        if high[i] > low[i + 1]:
            raise InputError(f"{path}: p_low/p_high: overlap, probabilities [{low[i + 1]:g}, {high[i]:g}) have ratings "
                             f"{rating[i]} and {rating[i + 1]}")
    steps = np.diff(rating)
    if kind == "occurrence" and np.any(steps <= 0):
        raise InputError(f"{path}: rating: an occurrence rating must rise with the probability")
    if kind == "detection" and np.any(steps >= 0):
        raise InputError(f"{path}: rating: a detection rating must fall as the detection probability rises")
    return RatingTable(kind, path, rating, low, high, criteria, comments)


AP_COLUMNS = ("s_low", "s_high", "o_low", "o_high", "d_low", "d_high", "ap")


def load_ap_table(source) -> ActionPriorityTable:
    """Read and check an AP table: band rows, every (S, O, D) cell covered exactly once."""
    path, text = _text(source)
    rows, comments = _read_csv(path, text, AP_COLUMNS)
    grid = np.full((11, 11, 11), "", dtype=object)
    check = np.full((11, 11, 11), "", dtype=object)
    owner = np.zeros((11, 11, 11), dtype=int)
    parsed = []
    for i, r in enumerate(rows, start=1):
        b = {c: int(_number(path, i, c, r[c], integer=True)) for c in AP_COLUMNS[:-1]}
        for lo, hi in (("s_low", "s_high"), ("o_low", "o_high"), ("d_low", "d_high")):
            if not 1 <= b[lo] <= b[hi] <= 10:
                raise InputError(f"{path}: {lo}/{hi}: row {i}: need 1 <= {lo} <= {hi} <= 10, got {b[lo]}-{b[hi]}")
        ap = r["ap"].upper()
        if ap not in ("H", "M", "L"):
            raise InputError(f"{path}: ap: row {i}: must be H, M or L, got {r['ap']!r}")
        block = (slice(b["s_low"], b["s_high"] + 1), slice(b["o_low"], b["o_high"] + 1), slice(b["d_low"], b["d_high"] + 1))
        taken = owner[block]
        if np.any(taken):
            other = int(taken[taken > 0][0])
            raise InputError(f"{path}: rows {other} and {i} overlap (both give an AP to cells of S {b['s_low']}-{b['s_high']}, "
                             f"O {b['o_low']}-{b['o_high']}, D {b['d_low']}-{b['d_high']})")
        owner[block] = i
        grid[block] = ap
        check[block] = r.get("check", "")
        parsed.append({**b, "ap": ap, "check": r.get("check", "")})
    missing = np.argwhere(owner[1:, 1:, 1:] == 0)
    if len(missing):
        s, o, d = (int(x) + 1 for x in missing[0])
        raise InputError(f"{path}: gap, no AP for S={s}, O={o}, D={d} ({len(missing)} cells uncovered)")
    return ActionPriorityTable(path, grid, check, tuple(parsed), comments)


def resolve_table(key: str, fmea_spec: dict, anchors: list[Path]):
    """The table a campaign names under ``fmea.<key>`` (relative to the campaign file), else the shipped one.

    ``anchors`` are the folders to resolve a relative path against, in order (the campaign
    file's folder as recorded in the manifest, then the results folder).
    """
    name = fmea_spec.get(key)
    if not name:
        return TABLES / DEFAULT_TABLES[key]
    p = Path(name)
    candidates = [p] if p.is_absolute() else [a / p for a in anchors]
    for c in candidates:
        if c.is_file():
            return c
    for c in candidates:
        if c.is_dir():
            raise InputError(f"{c}: is a folder, not a rating table (campaign fmea.{key})")
    raise InputError(f"campaign fmea.{key}: file {name} not found (looked in {', '.join(str(c) for c in candidates)})")


@dataclass(frozen=True)
class SeverityRow:
    metric: str
    op: str
    threshold: float
    per_stroke: bool
    severity: int
    consequence: str
    reasoning: str


@dataclass(frozen=True)
class SeverityTable:
    """Severity from the consequence (issue 17): rows (metric, op, threshold) -> S, with the consequence."""
    rows: tuple
    source: str

    def severity_of(self, criterion) -> tuple[int, str] | None:
        """(S, source text) for a criterion: among the rows of its metric and sense whose threshold the
        criterion's failure set lies beyond (> T with row T' <= T; < T with T' >= T), the highest S."""
        rising = criterion.op in (">", ">=")
        best = None
        for k, r in enumerate(self.rows):
            if r.metric != criterion.metric or (r.op in (">", ">=")) != rising or r.per_stroke != criterion.per_stroke:
                continue
            beyond = r.threshold <= criterion.threshold if rising else r.threshold >= criterion.threshold
            if beyond and (best is None or r.severity > best[0]):
                best = (r.severity, f"consequence table row {k + 1}: {r.consequence} ({r.metric} {r.op} "
                                    f"{_threshold_text(r)}; {self.source})")
        return best


def _threshold_text(r) -> str:
    return f"{r.threshold * 100:g} % stroke" if r.per_stroke else f"{r.threshold:g}"


def load_severity_table(source) -> SeverityTable:
    """Read and check a consequence severity table (columns metric, op, threshold, S, consequence, reasoning)."""
    path, text = _text(source)
    rows, _comments = _read_csv(path, text, ("metric", "op", "threshold", "S", "consequence", "reasoning"))
    out = []
    for i, r in enumerate(rows):
        if r["op"] not in (">", ">=", "<", "<="):
            raise InputError(f"{path}: op: row {i + 1}: must be one of > >= < <=, got {r['op']!r}")
        thr = r["threshold"]
        per_stroke = thr.endswith("% stroke")
        value = _number(path, i + 1, "threshold", thr[: -len("% stroke")].strip() if per_stroke else thr)
        sev = int(_number(path, i + 1, "S", r["S"], integer=True))
        if not 1 <= sev <= 10:
            raise InputError(f"{path}: S: row {i + 1}: must be 1-10, got {sev}")
        if not r["metric"] or not r["consequence"]:
            raise InputError(f"{path}: row {i + 1}: metric and consequence must not be empty")
        out.append(SeverityRow(r["metric"], r["op"], value / 100.0 if per_stroke else value, per_stroke, sev,
                               r["consequence"], r["reasoning"]))
    return SeverityTable(tuple(out), Path(str(source)).name)
