"""``sims diagnose``: registered in sims/cli.py with ``add_parser(sub)``."""
from __future__ import annotations

import sys
from pathlib import Path

from ..parameters import InputError


def add_parser(subparsers) -> None:
    p = subparsers.add_parser("diagnose", help="calibrate on measured tests, show the misfit, name its cause, extend the model")
    p.add_argument("--model", default="st_lp")
    p.add_argument("--data", action="append", required=True, metavar="FILE",
                   help="measured test (CSV/Parquet, shared/docs/measured-data.md); repeat: the last file is held out")
    p.add_argument("--holdout", action="append", default=None, metavar="FILE",
                   help="eha only: a measured run that is only predicted, never fitted (repeat); without it a single "
                        "--data file is split in time (fit on its first move, hold out the second)")
    p.add_argument("--out", default=None, metavar="DIR", help="write report.html, diagnosis.png, diagnosis.json, override.yaml")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the text report")
    p.add_argument("--dt", type=float, default=None, help="a fixed integration step [s] (default: error control)")
    p.set_defaults(func=cmd_diagnose)


def cmd_diagnose(args) -> int:
    from .core import diagnose
    from .report import text, to_json, write
    if args.dt is not None and not (0 < args.dt <= 0.01):  # (NaN fails this test too)
        raise InputError(f"--dt: must be in (0, 0.01] s, got {args.dt:g}")
    if args.out is not None:
        from ..guards import check_out_dir
        parent = Path(args.out).resolve().parent
        if not parent.exists():
            raise InputError(f"--out: folder {parent} does not exist")
        check_out_dir(args.out)  # a file, or an unwritable place, is refused before the fit, not after it
    if args.model == "eha":  # a model with its own position loop, calibrated on real data (sims/models/eha/diagnose.py)
        return _diagnose_eha(args)
    if args.holdout:
        raise InputError(f"--holdout: only for --model eha; for {args.model} repeat --data (the last file is held out)")
    result = diagnose(args.data, model=args.model, dt_s=args.dt, keep_traces=args.out is not None)
    return _emit(args, result, write, text, to_json)


def _emit(args, result: dict, write, text, to_json) -> int:
    """Write the report files (``--out``) and print the text or JSON: the same for every model's diagnosis."""
    if args.out is not None:
        written = write(result, Path(args.out))
        if not args.json:
            print("wrote " + ", ".join(str(p) for p in written), file=sys.stderr)
    print(to_json(result) if args.json else text(result))
    return 0


def _diagnose_eha(args) -> int:
    from ..models.eha import diagnose as eha
    if args.dt is not None:
        raise InputError("--dt: the eha diagnosis runs at the model's 0.2 ms step (sims.models.eha.calibrate.DT_S)")
    log = (lambda msg: print(msg, file=sys.stderr)) if not args.json else None
    result = eha.diagnose_files(args.data, args.holdout or [], log=log)
    return _emit(args, result, eha.write, eha.text, eha.to_json)


def main(argv=None) -> int:
    """Stand-alone entry (same behaviour as ``sims diagnose`` once registered)."""
    import argparse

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
