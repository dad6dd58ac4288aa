"""For each fault family of a test programme: which tests exercise it and its worst consequence.

    python examples/fault_consequences.py results/fmea_programme [--markdown]

"Exercises" means: among the family's single-fault variants (the FMEA's evidence set, no other fault
present), the share that violates a criterion of that test, with its 95 % Wilson interval; a test whose
model lacks the fault says "not modelled". The worst consequence is the criterion of highest severity S
that any of those variants violates (S from the campaign's criterion or its consequence table, as the
FMEA report rates it), with how often. Everything is read from the FMEA report's own tables
(fmea.report.build_report), so it matches the worksheet number for number.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np
import pandas as pd

from fmea import evidence as ev
from fmea.render import md_table
from fmea.report import build_report
from sims.results import load


def consequence_table(folder: str) -> pd.DataFrame:
    report = build_report(folder, make_figures=False)
    ctx = report.ctx
    frame = load(folder)
    fams = ev.families(frame)
    ok = ev.ok_mask(frame)
    rows = []
    for family in fams:
        mask, basis, _ = ev.evidence_set(frame, family, fams)
        mask &= ok
        row = {"fault family": family, "single-fault variants": int(mask.sum())}
        for test, profile in ctx.tests:
            model, modelled = ctx.test_models.get(test, (ctx.model, fams))
            if family not in modelled:
                row[test or profile] = f"not modelled ({model})"
                continue
            names = [c.name for c in ctx.criteria if c.test == test]
            hit = np.zeros(len(frame), dtype=bool)
            for name in names:
                hit = hit | ev.violated(frame, name)
            p = ev.Proportion(int((hit & mask).sum()), int(mask.sum()))
            low, high = p.interval
            row[test or profile] = f"{p.k}/{p.n} [{low:.2f}, {high:.2f}]" if p.n else "no variant"
        worst = None
        for c in sorted((c for c in ctx.criteria if c.severity is not None), key=lambda c: -c.severity):
            k = int((ev.violated(frame, c.name) & mask).sum())
            if k:
                worst = f"S {c.severity}: {c.effect} ({c.name}, {k}/{int(mask.sum())})"
                break
        row["worst consequence"] = worst or "no criterion violated"
        rows.append(row)
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results")
    parser.add_argument("--markdown", action="store_true")
    args = parser.parse_args(argv)
    table = consequence_table(args.results)
    print(md_table(table) if args.markdown else table.to_string(index=False))
    return 0


if __name__ == "__main__":
    sys.exit(main())
