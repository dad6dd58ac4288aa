"""What a model declares to ``sims diagnose`` (its ModelSpec's ``diagnosis``), and how files split into fit / held out.

The pipeline (``sims.diagnose.pipeline``) is one for every model: read the measured files through the
model's reader, split them into fitted and held-out time windows (``split_parts``), calibrate the baseline,
screen the candidate effects, give the verdict, extend the model and report. Everything that is a model's
own lives in ``sims/models/<m>/diagnosis.py`` as one ``DiagnosisSetup``. This module imports nothing heavy:
a model package imports it when it is registered.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

# The ways of screening candidates and reaching a verdict: the module of sims.diagnose that does it.
STRATEGIES = {
    "bic_scan": "a batched scan and Gauss-Newton screen of every candidate, full fits of the best, "
                "verdict by a held-out BIC score and whiteness",
    "forward_selection": "greedy forward selection of candidates scored on the held-out cost, "
                         "against a black-box bar (lag + dead time)",
}


@dataclass(frozen=True)
class DiagnosisSetup:
    """A model's diagnosis: its knobs, its effects and its data, as the shared pipeline reads them."""
    strategy: str                 # a key of STRATEGIES
    baseline: dict                # calibrated knobs: name -> the strategy's prior / bound (nominal from the table)
    candidates: dict              # candidate -> {parameter: the strategy's start, bounds and scale}; a candidate is
                                  # a vocabulary effect, or "effect@site" for the same effect at another site
    read: Callable                # (path, spec) -> one measured file as the strategy uses it (the input adapter)
    split_single: Callable        # (that file, path) -> time [s] a lone file is split at: fit before, held out after
    warmup_s: float               # samples before this are neither fitted nor held out
    channels: dict                # measured column -> model output it is matched with
    ties: dict = field(default_factory=dict)       # effect -> {dependent: (fitted parameter, offset)}
    split_single_says: str = ""   # what the lone-file split means, appended to the report's split sentence
    channel_scales: dict = field(default_factory=dict)  # measured column -> residual unit (strategies that weigh by scale)
    effect_meanings: dict = field(default_factory=dict)  # effect -> one line for the report
    takes_holdout: bool = False   # --holdout files (predicted, never fitted) are meaningful for this model
    default_for_unlabelled: bool = False  # the model a file is taken for when its sidecar names none
    estimate: Callable | None = None  # (files, fit parts) -> parameter overrides estimated from the fitted data
    conditions: Callable | None = None  # (file, spec, values, window mask) -> per-file overrides (run conditions)
    segments: Callable | None = None    # (file, ...) -> {segment name: sample mask}: where the error sits
    synthetic_test: dict | None = None  # declarations of the command-test generator of ``sims.diagnose.synth``
    synthesise: Callable | None = None  # or main(argv) of the model's own synthetic-run generator
    sites: dict = field(default_factory=dict)  # candidate -> where it acts, in words (the verdict names it)
    discovery_sites: dict = field(default_factory=dict)  # site -> what sims.diagnose.discover may correct there
    stick_slip: tuple = ()        # candidates that make a part stick-slip: judged again on the slow cost after
                                  # `unexplained` (bic_scan's stick-slip pass; the phase of a slip is not comparable)
    fit_starts: int = 1           # forward_selection: the baseline fitted from this many starts and, above 1, each effect and
                                  # term from every scan value (sims diagnose --starts overrides; forward_selection.fit)
    discover_after: tuple = ("unexplained",)  # verdicts after which discovery runs by default (--discover: always).
                                  # With "none" too, a kept term makes the verdict `unexplained`: an effect the
                                  # calibration absorbed (white residuals) that a correction term still fits better
                                  # on the held-out data. Declared per model: it must keep nothing on clean data.


def vocabulary_effect(candidate: str) -> str:
    """The effect-vocabulary word of a candidate ("coulomb_friction@spool" -> "coulomb_friction")."""
    return candidate.split("@", 1)[0]


@dataclass(frozen=True)
class Part:
    """A time window [t0_s, t1_s) of one measured file (``key``), fitted or held out."""
    key: str
    t0_s: float
    t1_s: float = float("inf")
    warmup_s: float = 0.0

    def label(self) -> str:
        whole = self.t0_s <= self.warmup_s and not np.isfinite(self.t1_s)
        if whole:
            return self.key
        return f"{self.key} [{self.t0_s:.1f}, {self.t1_s:.1f}) s" if np.isfinite(self.t1_s) else f"{self.key} from {self.t0_s:.1f} s to the end"

    def mask(self, time_s: np.ndarray) -> np.ndarray:
        return (time_s >= self.t0_s) & (time_s < self.t1_s)


def split_parts(keys: list[str], n_holdout: int, split_single: Callable[[], float], warmup_s: float,
                split_single_says: str = "") -> tuple[list, list, str]:
    """The fitted and held-out parts of the files ``keys`` (the last ``n_holdout`` are --holdout files), and a sentence.

    --holdout files are only predicted; without them one file is split in time (``split_single()``), and
    several files hold out the last of them.
    """
    def whole(names):
        return [Part(k, warmup_s, warmup_s=warmup_s) for k in names]
    if n_holdout:
        fitted, held = keys[:len(keys) - n_holdout], keys[len(keys) - n_holdout:]
        return whole(fitted), whole(held), f"fitted on {', '.join(fitted)}, held out {', '.join(held)}"
    if len(keys) == 1:
        split = split_single()
        return ([Part(keys[0], warmup_s, split, warmup_s)], [Part(keys[0], split, warmup_s=warmup_s)],
                f"one file, split in time at {split:.2f} s" + (f": {split_single_says}" if split_single_says else ""))
    return whole(keys[:-1]), whole(keys[-1:]), f"fitted on {', '.join(keys[:-1])}, held out {keys[-1]}"
