"""The simulated evidence behind each rating: counts, conditional probabilities, detection, fragility.

All functions take the results frame of ``sims.results.load`` (or a frame with the same
columns) and return plain numbers or small frames; they know nothing of rating tables.

Attribution with several faults per variant: the evidence for P(effect | fault) is the set of
*single-fault* variants (only that family present); when a family has none, all variants with
the fault present are used and the basis says so. Numerically failed variants are never
counted as passes or failures; they are reported apart.

A test programme's results (``tests:``, docs/campaigns.md) read the same: each ``fail_<criterion>``
already judges its own test's metric, and the alarm and tracking-exceedance columns read here are
on the programme's time line (its tests back to back), so alarms and violations compare on one clock.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from sims.stats import wilson_interval

SINGLE = "single-fault variants"
MULTI = "all variants with the fault (no single-fault variants; other faults may contribute)"
ANY_EFFECT = "any"  # pseudo-criterion: any criterion violated
MONITOR_COLUMNS = {"position_deviation": "metric_position_alarm_time_s", "pressure_band": "metric_pressure_alarm_time_s"}


@dataclass(frozen=True)
class Proportion:
    """k of n with its 95 % Wilson interval; n = 0 means no evidence (all nan)."""

    k: int
    n: int

    @property
    def p(self) -> float:
        return self.k / self.n if self.n else math.nan

    @property
    def interval(self) -> tuple[float, float]:
        """Wilson 95 %; the bound at k = 0 (k = n) is exactly 0 (1): the closed form, not the 1e-17 of rounding."""
        low, high = wilson_interval(self.k, self.n, 0.95)
        if self.n and self.k == 0:
            low = 0.0
        if self.n and self.k == self.n:
            high = 1.0
        return low, high


def families(frame: pd.DataFrame) -> list[str]:
    return sorted(c[len("fault_"):-len("_present")] for c in frame.columns if c.startswith("fault_") and c.endswith("_present"))


def present_matrix(frame: pd.DataFrame, fams: list[str]) -> np.ndarray:
    if not fams:
        return np.zeros((len(frame), 0), dtype=bool)
    return np.column_stack([frame[f"fault_{f}_present"].to_numpy(dtype=bool) for f in fams])


def ok_mask(frame: pd.DataFrame) -> np.ndarray:
    return (frame["status"] == "ok").to_numpy(dtype=bool)


def evidence_set(frame: pd.DataFrame, family: str, fams: list[str]) -> tuple[np.ndarray, str, int]:
    """(mask of the variants that carry the evidence for ``family``, basis, numerically failed count).

    Primary: single-fault variants; fallback: every variant with the fault present. The mask
    holds only variants with status ok; the count is the excluded numerically failed ones.
    """
    present = present_matrix(frame, fams)
    j = fams.index(family)
    single = present[:, j] & (present.sum(axis=1) == 1)
    basis_mask, basis = (single, SINGLE) if single.any() else (present[:, j], MULTI)
    ok = ok_mask(frame)
    return basis_mask & ok, basis, int((basis_mask & ~ok).sum())


def violated(frame: pd.DataFrame, criterion: str) -> np.ndarray:
    """Boolean array: criterion violated (``any``: the ``failed`` column). Null verdicts count as not violated;
    they only occur for numerically failed variants, which the evidence sets exclude."""
    col = "failed" if criterion == ANY_EFFECT else f"fail_{criterion}"
    return frame[col].fillna(False).to_numpy(dtype=bool)


def fault_free(frame: pd.DataFrame, fams: list[str]) -> np.ndarray:
    """Variants with no fault present and status ok (the healthy population of the false-alarm gate)."""
    return ~present_matrix(frame, fams).any(axis=1) & ok_mask(frame)


def false_alarms(frame: pd.DataFrame, fams: list[str], monitor: str) -> Proportion:
    """How often ``monitor`` alarms on a healthy actuator: fault-free variants that violate no criterion
    (an alarm on a tolerance-only violation is a true alarm, not a false one)."""
    quiet = fault_free(frame, fams) & ~violated(frame, ANY_EFFECT)
    t = frame[MONITOR_COLUMNS[monitor]].to_numpy(dtype=float)
    return Proportion(int((np.isfinite(t) & quiet).sum()), int(quiet.sum()))


def onset_time(frame: pd.DataFrame, fams: list[str]) -> np.ndarray:
    """Per variant, the earliest onset of the faults present (each test's own clock; inf = no fault)."""
    t = np.full(len(frame), np.inf)
    for f in fams:
        col = f"fault_{f}_onset_s"
        if col not in frame:
            continue
        on = frame[col].to_numpy(dtype=float)
        present = frame[f"fault_{f}_present"].to_numpy(dtype=bool)
        t = np.where(present & np.isfinite(on), np.minimum(t, on), t)
    return t


def detected_within_ftti(alarm_s: np.ndarray, reaction_s: float, onset_s: np.ndarray, ftti_s: float) -> np.ndarray:
    """Detected when the alarm and the system's reaction are complete within the fault-tolerant time interval
    that starts at the fault's onset: onset <= alarm and alarm + reaction <= onset + FTTI (ISO 26262-1 FTTI;
    IEC 61508 process safety time).

    An alarm before the onset is not caused by this fault (a tolerance, or in a programme an earlier test):
    it does not count. The results keep only each monitor's first alarm (per test, in a programme), so a later
    alarm inside the window is then invisible and the detection rate is a lower bound (docs/fmea.md)."""
    return (alarm_s >= onset_s) & (alarm_s + reaction_s <= onset_s + ftti_s)


def alarm_time_in_test(frame: pd.DataFrame, test: str, monitors: list[str]) -> np.ndarray:
    """First alarm of any of ``monitors`` within programme test ``test``, on that test's own clock (the
    ``metric_<test>.<alarm metric>`` columns; inf = none). ``monitors``: those the test declares and that earn
    credit; a test's column of a monitor it does not declare holds the kernel's default band, never used."""
    t = np.full(len(frame), np.inf)
    for m in monitors:
        col = f"metric_{test}.{MONITOR_COLUMNS[m][len('metric_'):]}"
        t = np.minimum(t, frame[col].to_numpy(dtype=float))
    return np.where(np.isnan(t), np.inf, t)


def alarm_time(frame: pd.DataFrame, monitors: list[str]) -> np.ndarray:
    """First alarm of any declared monitor, s (inf = none; no monitor declared = inf everywhere)."""
    t = np.full(len(frame), np.inf)
    for m in monitors:
        t = np.minimum(t, frame[MONITOR_COLUMNS[m]].to_numpy(dtype=float))
    return np.where(np.isnan(t), np.inf, t)


def violation_time(frame: pd.DataFrame, criterion, tracking_exceed: bool, duration_s: float) -> np.ndarray:
    """When the criterion counts as violated, s.

    The kernel records the first time the tracking threshold was exceeded
    (``metric_tracking_exceed_time_s``); that is the violation time of the tracking criterion
    whose threshold the kernel monitored (``tracking_exceed``). Every other criterion is judged
    on a whole-test metric (max, steady-state error, reversal count), so it is violated at the
    end of the test it judges: ``duration_s`` is that end (in a programme, on the programme's clock,
    worksheet.Context.criterion_end_s).
    """
    if tracking_exceed:
        t = frame["metric_tracking_exceed_time_s"].to_numpy(dtype=float)
        return np.where(np.isfinite(t), t, duration_s)
    return np.full(len(frame), float(duration_s))


def detected(alarm_s: np.ndarray, violation_s: np.ndarray) -> np.ndarray:
    """An alarm counts when it is raised before or when the failure criterion is violated."""
    return alarm_s <= violation_s


def fragility(severity: np.ndarray, effect: np.ndarray, max_bins: int = 10, per_bin: int = 5) -> pd.DataFrame:
    """P(effect) against fault severity in equal-width bins, with 95 % Wilson bands.

    Bins span the observed severities; their number is about n / ``per_bin`` (1 to ``max_bins``).
    A fixed severity gives one point.
    """
    sev = np.asarray(severity, dtype=float)
    eff = np.asarray(effect, dtype=bool)
    good = np.isfinite(sev)
    sev, eff = sev[good], eff[good]
    if len(sev) == 0:
        return pd.DataFrame(columns=["severity", "n", "k", "p", "ci_low", "ci_high"])
    lo, hi = float(sev.min()), float(sev.max())
    nb = 1 if hi <= lo else int(np.clip(len(sev) // per_bin, 1, max_bins))
    edges = np.linspace(lo, hi, nb + 1) if nb > 1 else np.array([lo, hi])
    idx = np.clip(np.searchsorted(edges, sev, side="right") - 1, 0, nb - 1)
    n = np.bincount(idx, minlength=nb)
    k = np.bincount(idx, weights=eff, minlength=nb).astype(int)
    rows = []
    for b in range(nb):
        if n[b] == 0:
            continue
        low, high = wilson_interval(int(k[b]), int(n[b]))
        centre = 0.5 * (edges[b] + edges[b + 1])
        rows.append({"severity": centre, "n": int(n[b]), "k": int(k[b]), "p": k[b] / n[b], "ci_low": low, "ci_high": high})
    return pd.DataFrame(rows)
