"""``sims diagnose``: registered in sims/cli.py with ``add_parser(sub)``; the same command for every diagnosable model.

``--model`` defaults to the ``model:`` key of the first file's sidecar (``<file>.meta.yaml``), else to the
model whose diagnosis setup is declared the one for unlabelled data (``sims.diagnose.core.default_model``).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..parameters import InputError


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("diagnose", help="calibrate on measured tests, show the misfit, name its cause, extend the model")
    p.add_argument("--model", default=None,
                   help="a diagnosable model (default: the model: key of the first file's sidecar, else the model "
                        "declared for unlabelled data)")
    p.add_argument("--data", action="append", required=True, metavar="FILE",
                   help="measured test (CSV/Parquet, shared/docs/measured-data.md); repeat: the last file is held out")
    p.add_argument("--holdout", action="append", default=None, metavar="FILE",
                   help="for models whose diagnosis takes held-out files: a measured run that is only predicted, never "
                        "fitted (repeat); without it a single --data file is split in time")
    p.add_argument("--out", default=None, metavar="DIR", help="write report.html, diagnosis.png, diagnosis.json (and override.yaml)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the text report")
    p.add_argument("--dt", type=float, default=None, help="a fixed integration step [s] (default: error control)")
    p.add_argument("--discover", action=argparse.BooleanOptionalAction, default=None,
                   help="fit sparse correction terms at the model's declared sites (default: after an 'unexplained' verdict)")
    p.add_argument("--starts", type=int, default=None, metavar="N",
                   help="forward-selection models (eha): fit the baseline from N starts and, above 1, each effect and term "
                        "from every scan value, the lowest cost kept (default: the model's, 5 for eha; 1 is about 5x "
                        "faster and may stop on the least-squares solver's path, docs/models/eha.md)")
    p.set_defaults(func=cmd_diagnose)


def cmd_diagnose(args) -> int:
    from .core import diagnose, resolve
    from .report import to_json, write
    if args.dt is not None and not (0 < args.dt <= 0.01):  # (NaN fails this test too)
        raise InputError(f"--dt: must be in (0, 0.01] s, got {args.dt:g}")
    if args.out is not None:
        from ..guards import check_out_dir
        parent = Path(args.out).resolve().parent
        if not parent.exists():
            raise InputError(f"--out: folder {parent} does not exist")
        check_out_dir(args.out)  # a file, or an unwritable place, is refused before the fit, not after it
    spec, setup, strategy = resolve(args.model, args.data)
    log = (lambda msg: print(msg, file=sys.stderr)) if not args.json else None
    options = {} if args.discover is None else {"discover": args.discover}
    if args.starts is not None:
        if setup.strategy != "forward_selection":
            raise InputError(f"--starts: the {spec.name} diagnosis ({setup.strategy}) chooses its own starts; "
                             "--starts is for forward-selection models (eha)")
        if not 1 <= args.starts <= 64:
            raise InputError(f"--starts: must be in 1 ... 64, got {args.starts}")
        options["starts"] = args.starts
    result = diagnose(args.data, model=spec.name, holdout=args.holdout or [], dt_s=args.dt,
                      keep_traces=args.out is not None, log=log, **options)
    if args.out is not None:
        written = write(result, Path(args.out), strategy)
        if not args.json:
            print("wrote " + ", ".join(str(p) for p in written), file=sys.stderr)
    print(to_json(result) if args.json else strategy.text(result))
    return 0


def main(argv=None) -> int:
    """Stand-alone entry (same behaviour as ``sims diagnose`` once registered)."""
    class _Parser(argparse.ArgumentParser):
        def error(self, message: str):
            raise InputError(f"{self.prog}: {message}")

    ap = _Parser(prog="sims")
    sub = ap.add_subparsers(dest="command", required=True)
    add_parser(sub)
    try:
        args = ap.parse_args(["diagnose", *(argv if argv is not None else sys.argv[1:])])
        return args.func(args)
    except InputError as exc:
        print(f"sims diagnose: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())

