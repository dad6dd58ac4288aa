"""Benchmark of a rare-event campaign on the actuator (a script, not a test; minutes on one core).

    NUMBA_NUM_THREADS=1 python benchmarks/rare_campaign.py [--reference 200000] [--out results/bench_rare]

1. ``campaigns/rare_trip.yaml`` (valve still open 0.3 s after a trip, about 1e-3) by subset simulation
   with a budget of a tenth of the crude reference, against
2. the same uncertain inputs as an ordinary crude Monte Carlo campaign (sampling: random) of
   ``--reference`` variants, with its Wilson interval;
3. ``--deep``: a tolerance-only safety probability near 1e-6 (the valve still above 33 % of stroke
   0.1 s after the trip), by subset simulation to CoV 0.15, with its wall time, and by importance
   sampling as an independent cross-check.
Prints each estimate, its 95 % interval, the variants and the wall time; whether the intervals overlap.
"""
from __future__ import annotations

import argparse
import shutil
import time
from pathlib import Path

import yaml

from sims.campaign.run import run_campaign
from sims.campaign.schema import parse_campaign
from sims.results import load, summary_table

CAMPAIGN = Path(__file__).resolve().parents[1] / "campaigns" / "rare_trip.yaml"


def derived(changes: dict, drop: tuple = (), name: str = "") -> tuple[str, dict]:
    spec = yaml.safe_load(CAMPAIGN.read_text())
    for key in drop:
        spec.pop(key, None)
    spec.update(changes)
    spec["name"] = name or spec["name"]
    return yaml.safe_dump(spec, sort_keys=False), spec


def run(text: str, out: Path, fresh: bool) -> tuple[dict, float]:
    if fresh and out.exists():
        shutil.rmtree(out)
    c = parse_campaign(text, CAMPAIGN, output=out)
    start = time.perf_counter()
    manifest = run_campaign(c, log=lambda msg: None)
    return manifest, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reference", type=int, default=700_000, help="crude MC variants (default 700,000: a tenth of it is the subset budget; at P about 5e-4 the subset runs to CoV 0.25 need about 66,000)")
    parser.add_argument("--out", default="results/bench_rare", help="folder for the three results folders")
    parser.add_argument("--deep", action="store_true", help="also the ~1e-6 tolerance-only case")
    parser.add_argument("--fresh", action="store_true", help="delete earlier results first (else resume / reuse)")
    args = parser.parse_args()
    out = Path(args.out)

    budget = args.reference // 10
    text, spec = derived({"sampling": {**yaml.safe_load(CAMPAIGN.read_text())["sampling"], "max_variants": budget}})
    manifest, wall = run(text, out / "subset", args.fresh)
    r = manifest["rare"]["result"]
    print(f"subset   {spec['criteria'][0]['name']}: P = {r['probability']:.3e}, CoV {r['cov']:.3f}, 95 % "
          f"[{r['interval'][0]:.3e}, {r['interval'][1]:.3e}], {r['variants']:,} variants, {r['runs']} runs, {wall:.0f} s")

    text, _ = derived({"sampling": "random", "samples": args.reference, "chunk_size": 8192}, name="rare_trip_crude")
    _, wall_mc = run(text, out / "crude", args.fresh)
    row = summary_table(load(out / "crude")).query("group == 'all variants' and criterion == 'slow_trip'").iloc[0]
    print(f"crude MC {row.criterion}: P = {row.probability:.3e} ({row.failures} of {row.variants:,}), 95 % Wilson "
          f"[{row.ci_low:.3e}, {row.ci_high:.3e}], {wall_mc:.0f} s")
    overlap = r["interval"][0] <= row.ci_high and row.ci_low <= r["interval"][1]
    inside = r["interval"][0] <= row.probability <= r["interval"][1]
    print(f"intervals overlap: {overlap}; crude estimate inside the subset interval: {inside}; "
          f"variants subset / crude = {r['variants'] / row.variants:.3f}")

    if args.deep:
        profile = dict(spec["profile"])
        profile["settings"] = {**profile["settings"], "after_s": 0.1}
        # Judged while every valve is still moving (median 18 % of stroke left 0.1 s after the trip since issue
        # 16's friction and flow forces, sd 3.1 %; 22 % and 36 % before), so the margin is informative
        # everywhere; a closed valve's end position would be a near-plateau. 33 % of stroke is about 1e-6
        # (a normal fit to 4,000 crude variants says 1.6e-6; the friction's lognormal tail makes it heavier).
        criterion = {**spec["criteria"][0], "threshold": "33 % stroke"}
        for method in ("subset", "is"):  # importance sampling (5 inputs) as an independent cross-check
            sampling = {"method": method, "criterion": "slow_trip", "target_cov": 0.15, "max_variants": 600_000,
                        **({"samples_per_level": 500} if method == "subset" else {})}
            text, _ = derived({"profile": profile, "faults": {}, "criteria": [criterion], "sampling": sampling},
                              name=f"rare_trip_deep_{method}")
            manifest, wall = run(text, out / f"deep_{method}", args.fresh)
            r = manifest["rare"]["result"]
            print(f"deep {method:<6} above 33 % of stroke 0.1 s after the trip (tolerances only): P = {r['probability']:.3e}, "
                  f"CoV {r['cov']:.3f}, 95 % [{r['interval'][0]:.3e}, {r['interval'][1]:.3e}], {r['variants']:,} variants, "
                  f"{wall:.0f} s")


if __name__ == "__main__":
    main()
