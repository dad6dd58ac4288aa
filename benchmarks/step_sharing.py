"""How the lanes of a block step: per-lane steps with lane refill and tail compaction (the kernels' way),
refill without compaction, per-lane steps without refill, and one shared step per block; at the default
tolerance (st_lp, faulted population).

    python benchmarks/step_sharing.py [N_VARIANTS]

N_VARIANTS (default 1024) variants of tests/test_accuracy.py's faulted population (every fault family at
random, the shipped tolerances) on the consecutive ramps and the step, all four arrangements in one run,
alternated, best of 2 (the machine's noise hits them alike): wall time per variant, attempts per variant and the fraction of idle
lane-attempts (lanes whose variant finished while others of their block still step).

- ``refill``: blocks of sims.core.tracking.DEFAULT_BLOCK variants on LANE_CHUNKS x 16 lanes; a lane whose
  variant finishes takes the block's next one, so lanes idle only at the block's end, and there the
  in-flight lanes are compacted into one chunk once they fit (the kernels' default);
- ``refill, no compaction``: the same without the tail compaction (``Solver(keep_tail_chunks=True)``);
- ``no refill``: blocks of 32 variants on 32 lanes, no compaction (the block loop before refill: a block
  runs until its slowest variant ends);
- ``shared``: blocks of 32 variants on one step, the smallest any lane needs.

The metrics of the three per-lane arrangements are checked bitwise equal (a lane never reads another lane).
Run from the repository root.
"""
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_accuracy import faulted_population  # noqa: E402

from sims.core.solver import Solver  # noqa: E402
from sims.core.tracking import DEFAULT_BLOCK  # noqa: E402
from sims.models import get_model  # noqa: E402
from sims.simulate import metric_settings, run_kernel  # noqa: E402

ARRANGEMENTS = (("refill", Solver(), DEFAULT_BLOCK), ("refill, no compaction", Solver(keep_tail_chunks=True), DEFAULT_BLOCK),
                ("no refill", Solver(keep_tail_chunks=True), 32), ("shared", Solver(shared_step=True), 32))


def main(n: int) -> None:
    spec = get_model("st_lp")
    for prof_name in ("consecutive_ramps", "step"):
        prof = spec.profiles.build_profile(prof_name)
        P = faulted_population("st_lp", n, prof.duration_s, seed=3)
        settings = metric_settings(prof, model="st_lp")
        run_kernel("st_lp", P[:, :32], prof, Solver(), settings, ())  # compile outside the timing
        metrics, walls, runs = {}, {}, {}
        for _round in range(2):  # alternated, best of 2: the first timed run of a process is slower (measured)
            for name, solver, block in ARRANGEMENTS:
                t0 = time.perf_counter()
                m, status, _c, _t, stats = run_kernel("st_lp", P, prof, solver, settings, (), None, block)
                walls[name] = min(walls.get(name, np.inf), time.perf_counter() - t0)
                metrics[name], runs[name] = m, (status, stats)
        for name, solver, block in ARRANGEMENTS:
            status, stats = runs[name]
            wall = walls[name]
            att = stats["steps_accepted"].sum() + stats["steps_rejected"].sum()
            idle = stats["idle_attempts"].sum() / (att + stats["idle_attempts"].sum())
            print(f"{prof_name} {name} (block {block}): {wall / n * 1e3:.3f} ms/variant, attempts/variant {att / n:.0f}, "
                  f"idle lane-attempts {idle * 100:.1f} %, failed {int((status != 0).sum())}", flush=True)
        same = all(np.array_equal(metrics["refill"], metrics[k], equal_nan=True) for k in ("refill, no compaction", "no refill"))
        print(f"{prof_name}: refill, refill without compaction and no refill bitwise equal: {same}", flush=True)


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 1024)
