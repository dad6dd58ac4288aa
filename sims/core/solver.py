"""Integrator settings: the user's accuracy knob (rtol, atol) or, for comparisons, a fixed step.

``Solver`` is what a campaign's ``solver:`` block, ``sims simulate --rtol/--atol/--dt`` and
``sims.simulate(..., rtol=, atol=, dt_s=)`` build; the kernels receive it as a small float vector
(``Solver.vector``). The defaults are chosen so that every variant of the shipped models, faulted
ones included, stays within 0.1 % of stroke of the Radau reference (tests/test_accuracy.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..parameters import InputError

DEFAULT_RTOL = 5e-6
DEFAULT_ATOL = 5e-6   # x each state's typical magnitude (the model's STATE_SCALE)
H_INIT_S = 1e-5       # first trial step; the controller grows it (x5 per accepted step at most)
H_MIN_S = 1e-10       # below this a lane is numerics_failed (a stiff blow-up, not a physical time scale)
MAX_ATTEMPTS = 5_000_000  # per variant and test; beyond it the lane is numerics_failed

# Order of the vector handed to the kernels.
V_RTOL, V_ATOL, V_H_INIT, V_H_MIN, V_H_MAX, V_MAX_ATTEMPTS, V_FIXED_DT, V_SHARED_STEP, V_KEEP_TAIL = range(9)


@dataclass(frozen=True)
class Solver:
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    fixed_dt_s: float | None = None   # a fixed step instead of error control (steps still end on events)
    h_max_s: float = 0.02             # s; keeps the step below the shortest hold/ramp feature of the profiles
    shared_step: bool = False         # True: the lanes of a block share one step (measured slower: README)
    keep_tail_chunks: bool = False    # True: no tail compaction (a comparison only: benchmarks/step_sharing.py)

    def __post_init__(self):
        for name in ("rtol", "atol", "h_max_s"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InputError(f"solver.{name}: must be a finite number > 0, got {v!r}")
        if self.rtol >= 0.1 or self.rtol < 1e-12:
            raise InputError(f"solver.rtol: must be in [1e-12, 0.1), got {self.rtol:g}")
        if self.fixed_dt_s is not None and not (math.isfinite(self.fixed_dt_s) and 0 < self.fixed_dt_s <= 0.01):
            raise InputError(f"solver.dt: must be in (0, 0.01] s, got {self.fixed_dt_s!r}")

    @property
    def adaptive(self) -> bool:
        return self.fixed_dt_s is None

    def describe(self) -> str:
        if self.adaptive:
            return f"error control rtol {self.rtol:g}, atol {self.atol:g} x state scale"
        return f"fixed step {self.fixed_dt_s:g} s"

    def vector(self) -> np.ndarray:
        v = np.zeros(V_KEEP_TAIL + 1)
        v[V_RTOL] = self.rtol
        v[V_ATOL] = self.atol
        v[V_H_INIT] = self.fixed_dt_s or H_INIT_S
        v[V_H_MIN] = H_MIN_S
        v[V_H_MAX] = self.fixed_dt_s or self.h_max_s
        v[V_MAX_ATTEMPTS] = MAX_ATTEMPTS
        v[V_FIXED_DT] = self.fixed_dt_s or 0.0
        v[V_SHARED_STEP] = 1.0 if self.shared_step else 0.0
        v[V_KEEP_TAIL] = 1.0 if self.keep_tail_chunks else 0.0
        return v

    def as_dict(self) -> dict:
        return {"rtol": self.rtol, "atol": self.atol, "dt": self.fixed_dt_s, "h_max_s": self.h_max_s}
