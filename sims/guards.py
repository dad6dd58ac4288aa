"""Checks made before any work: budgets (memory, disk, time) and output paths.

Budgets: a campaign or ``sims simulate`` whose estimated memory or disk need
exceeds a limit is refused before anything is allocated, with the figure and
the flag that raises the limit (``--max-memory-gb``, ``--max-disk-gb``). The
estimates are upper bounds from the sizes that drive them:

- memory of a campaign: one chunk in flight (parameters, metrics and the
  result columns of ``chunk_size`` variants, a few copies each), the profile
  sampled on the integrator's grid (five float64 arrays of ``duration / dt``
  steps) and, for LHS, the whole design (``samples x dimensions``);
- disk of a campaign: ``samples x result columns x 8 bytes`` plus a per-chunk
  overhead (the Parquet footer and the campaign text in each chunk);
- memory of ``sims simulate``: the grid as above plus the recorded trace
  (``samples recorded x outputs``, three copies); disk: the CSV at 16 bytes
  a value;
- time: variant-steps over the throughput measured on one core of the
  development machine (``ModelSpec.variant_steps_per_s``); an estimate, not a limit.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

from .parameters import InputError

DEFAULT_MAX_MEMORY_GB = 4.0
DEFAULT_MAX_DISK_GB = 100.0
GRID_ARRAYS = 5          # time, command, supply, dump, hold on the integrator grid
CHUNK_COPIES = 4         # parameters/padded, the frame, its Arrow table, its Parquet bytes
CHUNK_OVERHEAD_BYTES = 16_384


def gib(n_bytes: float) -> str:
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n_bytes >= size:
            return f"{n_bytes / size:,.1f} {unit}"
    return f"{n_bytes:,.0f} B"


def duration_text(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    if seconds < 2 * 86400:
        return f"{seconds / 3600:.1f} h"
    return f"{seconds / 86400:,.0f} days"


@dataclass
class Estimate:
    memory_bytes: float
    disk_bytes: float
    seconds: float
    steps: float

    def text(self) -> str:
        return (f"estimated run time {duration_text(self.seconds)} on one core, memory {gib(self.memory_bytes)}, "
                f"disk {gib(self.disk_bytes)}")


def limit(value: float | None, default: float, flag: str) -> float:
    v = default if value is None else value
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"{flag}: must be a positive number of GB, got {value!r}")
    return v * 1e9


def check_budget(est: Estimate, max_memory_gb: float | None, max_disk_gb: float | None, what: str) -> None:
    mem = limit(max_memory_gb, DEFAULT_MAX_MEMORY_GB, "--max-memory-gb")
    disk = limit(max_disk_gb, DEFAULT_MAX_DISK_GB, "--max-disk-gb")
    if est.memory_bytes > mem:
        raise InputError(f"{what}: needs about {gib(est.memory_bytes)} of memory, more than the limit of {gib(mem)} "
                         f"(raise it with --max-memory-gb, or lower the size that drives it)")
    if est.disk_bytes > disk:
        raise InputError(f"{what}: needs about {gib(est.disk_bytes)} of disk, more than the limit of {gib(disk)} "
                         f"(raise it with --max-disk-gb, or run fewer samples)")


# Accepted steps per simulated second under error control at the default tolerance (median of 60 faulted
# st_lp variants on the consecutive ramps: 9,548 steps in 20 s, the population of tests/test_accuracy.py).
ADAPTIVE_STEPS_PER_S = 500.0


def solver_steps(solver, duration_s: float) -> float:
    """Steps of one variant: duration / dt at a fixed step, the measured typical count under error control."""
    return duration_s / solver.fixed_dt_s if solver.fixed_dt_s else duration_s * ADAPTIVE_STEPS_PER_S


def campaign_estimate(c) -> Estimate:
    from .campaign.sampling import dimensions
    from .models import get_model
    spec = c.spec
    # A programme runs every test on every variant: steps add up, and each test writes its metrics, its 3
    # solver_* columns and (a programme) its status_<test> column (sims.campaign.run).
    n_tests = len(c.tests)
    steps = sum(solver_steps(t.solver, t.duration_s) for t in c.tests)
    per_test_cols = len(spec.metric_names) + 3 + (1 if c.is_programme else 0)
    n_cols = 1 + len(c.tolerances) + 3 * len(c.faults) + n_tests * per_test_cols + len(c.criteria) + 2
    per_variant = 8.0 * (2 * len(spec.table) + len(spec.metric_names) + CHUNK_COPIES * n_cols)
    chunk = min(c.chunk_size, c.samples)
    grid = max((solver_steps(t.solver, t.duration_s) + 1 for t in c.tests if t.solver.fixed_dt_s), default=0.0)
    memory = chunk * per_variant + 8.0 * GRID_ARRAYS * grid  # the fixed-step grid of one test at a time
    if c.sampling == "lhs":
        memory += 8.0 * c.samples * len(dimensions(c))
    disk = 8.0 * c.samples * n_cols + c.n_chunks * (CHUNK_OVERHEAD_BYTES + len(c.text))
    return Estimate(memory, disk, c.samples * steps / spec.variant_steps_per_s, steps)


def check_campaign(c, max_memory_gb: float | None = None, max_disk_gb: float | None = None,
                   where: str | None = None) -> Estimate:
    """Estimate and check a campaign's budget; the message names the campaign file and what drives the need."""
    est = campaign_estimate(c)
    drivers = (f"samples {c.samples:,}, chunk_size {c.chunk_size:,}, about {est.steps:,.0f} steps (duration "
               f"{c.duration_s:g} s, {c.solver.describe()})")
    check_budget(est, max_memory_gb, max_disk_gb, f"{where or c.file}: {drivers}")
    return est


def simulate_estimate(model: str, duration_s: float, dt_s: float, record_every: int, n_recorded: int = 1) -> Estimate:
    from .models import get_model
    spec = get_model(model)
    steps = duration_s / dt_s
    samples = steps / max(record_every, 1) + 1
    outputs = len(spec.output_names) + 1
    memory = 8.0 * GRID_ARRAYS * (steps + 1) + 3 * 8.0 * n_recorded * samples * outputs
    disk = 16.0 * n_recorded * samples * outputs
    return Estimate(memory, disk, steps / spec.variant_steps_per_s, steps)


def positive_finite(value: float | None, flag: str, unit: str, high: float = math.inf) -> float | None:
    """A command-line number: None (not given) or finite, > 0 and <= high."""
    if value is None:
        return None
    if not (math.isfinite(value) and 0 < value <= high):
        rng = f"(0, {high:g}]" if math.isfinite(high) else "> 0"
        raise InputError(f"{flag}: must be {'in ' + rng if math.isfinite(high) else rng} {unit}, got {value:g}")
    return value


def _existing_parent(path: Path) -> Path:
    parent = path.resolve().parent
    while not parent.exists() and parent.parent != parent:
        parent = parent.parent
    return parent


def check_out_file(path: str | Path, flag: str = "--out", suffixes: tuple = (".csv", ".parquet")) -> Path:
    """An output file: of a known kind, not a folder, in an existing writable folder (checked before any work)."""
    out = Path(path)
    if out.is_dir():
        raise InputError(f"{flag} {out}: is a folder; give a file name ({' or '.join('NAME' + s for s in suffixes)})")
    if suffixes and out.suffix.lower() not in suffixes:
        raise InputError(f"{flag} {out}: must end in {' or '.join(suffixes)} (the file kind is taken from it)")
    parent = out.resolve().parent
    if not parent.exists():
        raise InputError(f"{flag}: folder {out.parent} does not exist")
    if not parent.is_dir():
        raise InputError(f"{flag}: {out.parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"{flag}: folder {out.parent} is not writable")
    if out.exists() and not os.access(out, os.W_OK):
        raise InputError(f"{flag} {out}: exists and is not writable")
    return out


def check_out_dir(path: str | Path, flag: str = "--out") -> Path:
    """An output folder: a folder or not yet there, under a writable existing folder (checked before any work)."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise InputError(f"{flag} {out}: is a file; give a folder")
    base = out if out.is_dir() else _existing_parent(out)
    if not base.is_dir():
        raise InputError(f"{flag} {out}: {base} is a file, not a folder")
    if not os.access(base, os.W_OK | os.X_OK):
        raise InputError(f"{flag} {out}: {base} is not writable")
    return out


def check_simulate(model, profile, args) -> Estimate:
    """``sims simulate``: the trace's memory and disk from --duration, --dt and --sample-rate (before allocating)."""
    duration = profile.duration_s if profile is not None else (args.duration or 10.0)
    own = getattr(profile, "default_dt", None)
    dt = args.dt or (own(model.default_dt_s) if own else model.default_dt_s)
    every = max(1, int(round(1.0 / (args.sample_rate * dt)))) if args.sample_rate else 1
    est = simulate_estimate(model.name, duration, dt, every)
    check_budget(est, getattr(args, "max_memory_gb", None), getattr(args, "max_disk_gb", None),
                 f"sims simulate: {est.steps:,.0f} steps (--duration {duration:g} s / --dt {dt:g} s), "
                 f"{est.steps / every:,.0f} samples recorded (--sample-rate)")
    return est
