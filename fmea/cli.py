"""The ``fmea`` command line: ``fmea report RESULTS_FOLDER [--out DIR] [--format html,md,csv,xlsx] [--actions FILE]`` and
``fmea diff OLD NEW`` (two reports' worksheet.csv: the rows and ratings that changed).

Bad input answers one line on stderr naming the file/column/argument and exits with status 2;
no traceback.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from sims.cli import OneLineErrorParser, run_cli
from sims.parameters import InputError


def _formats(text: str) -> tuple:
    from .render import FORMATS
    chosen = tuple(x.strip().lower() for x in text.split(",") if x.strip())
    bad = [x for x in chosen if x not in FORMATS]
    if bad or not chosen:
        raise InputError(f"--format: unknown format {', '.join(bad) or '(none)'} (valid: {', '.join(FORMATS)})")
    return chosen


def cmd_report(args) -> int:
    from .render import write_report
    from .report import build_report
    from sims.guards import check_out_dir
    formats = _formats(args.format)
    t0 = time.perf_counter()
    folder = Path(args.folder)
    out = Path(args.out) if args.out else folder / "fmea_report"
    if folder.is_dir():
        check_out_dir(out)  # before the report is computed
    report = build_report(folder, actions=args.actions)
    try:
        written = write_report(report, out, formats)
    except OSError as exc:
        raise InputError(f"--out {out}: cannot write ({exc.strerror})") from None
    state = "complete" if report.complete else f"INCOMPLETE ({report.variants_done:,} of {report.samples:,} variants)"
    print(f"{out}: {len(written)} files ({', '.join(formats)} + {len(report.figures)} figures) for campaign "
          f"'{report.campaign_name}' ({state}), {len(report.worksheet)} worksheet rows, in {time.perf_counter() - t0:.1f} s")
    return 0


def cmd_diff(args) -> int:
    from .diff import diff_reports
    for line in diff_reports(args.old, args.new):
        print(line)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineErrorParser(prog="fmea", description="FMEA/FMECA reports from sims campaign results")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineErrorParser)
    p = sub.add_parser("report", help="worksheet, evidence, criticality and sensitivity from a results folder")
    p.add_argument("folder", help="results folder of `sims run`")
    p.add_argument("--out", help="output folder (default: RESULTS_FOLDER/fmea_report)")
    p.add_argument("--format", default="html,md,csv,xlsx",
                   help="comma-separated: html, md, csv, xlsx (PNG figures are always written)")
    p.add_argument("--actions", help="YAML of recommended actions merged by row key (docs/fmea.md)")
    p.set_defaults(func=cmd_report)
    d = sub.add_parser("diff", help="rows and ratings that changed between two reports (their worksheet.csv)")
    d.add_argument("old", help="report folder (or its worksheet.csv) before")
    d.add_argument("new", help="report folder (or its worksheet.csv) after")
    d.set_defaults(func=cmd_diff)
    return parser


def main(argv: list[str] | None = None) -> int:
    return run_cli(build_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
