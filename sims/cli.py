"""The ``sims`` command line: params, simulate, bench (and, later, run/validate/summary/diagnose).

Bad input answers one line on stderr naming the file/key/argument and exits
with status 2; no traceback.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from .parameters import InputError


class OneLineErrorParser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2 (argparse's default prints usage too)
        raise InputError(f"{self.prog}: {message}")


def _parse_set(items: list[str], table) -> dict:
    overrides = {}
    for item in items or []:
        if "=" not in item:
            raise InputError(f"--set {item}: expected NAME=VALUE")
        name, value = item.split("=", 1)
        overrides[name] = table.check_value(name.strip(), value, f"--set {name.strip()}")
    return overrides


def cmd_params(args) -> int:
    from .models import get_model
    model = get_model(args.model, "model")
    rows = [p.as_dict() for p in model.table.parameters]
    if args.markdown:  # the generated docs page, relative to the current folder (the checkout's top level)
        if not Path("docs").is_dir():
            raise InputError("--markdown: no docs/ folder here: run it from the checkout's top level")
        path = Path("docs") / "parameters" / f"{model.name}.md"
        path.parent.mkdir(exist_ok=True)
        path.write_text(model.table.markdown())
        print(f"wrote {path}")
        return 0
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    width = max(len(p.name) for p in model.table.parameters)
    print(f"# {model.name}: {model.description} ({len(rows)} parameters)")
    print(f"{'name':<{width}}  {'unit':<11} {'default':>11} {'min':>11} {'max':>11}  group      description [source]")
    for p in model.table.parameters:
        print(f"{p.name:<{width}}  {p.unit:<11} {p.default:>11.4g} {p.min:>11.4g} {p.max:>11.4g}  {p.group:<10} {p.description} [{p.source}]")
    return 0


def cmd_simulate(args) -> int:
    from .models import get_model
    from .simulate import simulate
    from .traces import write_trace
    from .guards import check_out_file, check_simulate, positive_finite
    model = get_model(args.model, "model")
    positive_finite(args.dt, "--dt", "s", 0.01)  # 0 is refused, not read as "the default"
    positive_finite(args.duration, "--duration", "s", 3600.0)
    positive_finite(args.sample_rate, "--sample-rate", "Hz", 1e7)
    check_out_file(args.out)  # before any work: kind, folder, writability
    option = _model_option_given(model, args)
    if option is not None:  # a model-specific option does the whole command
        check_simulate(model, None, args)
        return option.run(model, args)
    overrides = _parse_set(args.set, model.table)
    out = Path(args.out)
    # No --profile: consecutive_ramps where the model has it (the seed's field test), else its first profile.
    names = model.profiles.PROFILE_NAMES
    profile_name = args.profile or ("consecutive_ramps" if "consecutive_ramps" in names else names[0])
    profile = model.profiles.build_profile(profile_name, duration_s=args.duration, where="--profile")
    for name in ("rtol", "atol"):
        v = getattr(args, name)
        if v is not None and not (0 < v < 0.1):
            raise InputError(f"--{name}: must be in (0, 0.1), got {v:g}")
    check_simulate(model, profile, args)  # memory and disk of the trace, before allocating it
    if args.solver == "reference":
        if args.dt is not None or args.rtol is not None or args.atol is not None:
            raise InputError("--solver reference: runs Radau at rtol 1e-9; --dt/--rtol/--atol do not apply")
        return _simulate_reference(model, profile, overrides, args, out)
    result = simulate(model.name, profile, n_variants=1, overrides=overrides, dt_s=args.dt, rtol=args.rtol,
                      atol=args.atol, sample_rate_hz=args.sample_rate, record=(0,))
    if result.status[0] != 0:
        print(f"sims simulate: the variant failed numerically (state NaN/inf or out of bounds); no trace written",
              file=sys.stderr)
        return 1
    meta = {"model": model.name, "test": profile.name, "source": "actuator-fmea sims simulate",
            "solver": result.solver.describe(), "overrides": overrides, "known": {model.stroke_parameter: float(result.params[model.table.names.index(model.stroke_parameter), 0])}}
    write_trace(out, result.traces[0], meta)
    m = result.metrics.iloc[0]
    # The tracking error where it means something for this model and profile, else the model's applicable metrics.
    if "tracking_error_max_m" in m and model.metric_applicable("tracking_error_max_m", profile) is None:
        summary = f"tracking error max {m.tracking_error_max_m * 1e3:.3f} mm, rms {m.tracking_error_rms_m * 1e3:.3f} mm"
    else:
        shown = [k for k in model.metric_names if model.metric_applicable(k, profile) is None][:4]
        summary = ", ".join(f"{k} {m[k]:.4g}" for k in shown)
    print(f"wrote {out} ({len(result.traces[0])} samples); {summary}")
    return 0


def _model_simulate_options() -> dict[str, tuple]:
    """{flag: (SimulateOption, names of the models declaring it)} over every model (a flag shared by two models once)."""
    from .models import get_model, model_names
    options: dict[str, tuple] = {}
    for name in model_names():
        for option in get_model(name).simulate_options:
            first, owners = options.get(option.flag, (option, ()))
            options[option.flag] = (first, owners + (name,))
    return options


def _option_dest(flag: str) -> str:
    return flag.lstrip("-").replace("-", "_")  # argparse's attribute name for the flag


def _model_option_given(model, args):
    """The chosen model's SimulateOption given on the command line, or None; one the model lacks is refused."""
    declared = {option.flag: option for option in model.simulate_options}
    for flag, (_option, owners) in _model_simulate_options().items():
        if not getattr(args, _option_dest(flag)):  # not given (an empty value counts as not given, as before)
            continue
        if flag not in declared:
            raise InputError(f"{flag}: not an option of model {model.name} (only of {', '.join(owners)})")
        return declared[flag]
    return None


def _simulate_reference(model, profile, overrides, args, out) -> int:
    """One variant by scipy's solve_ivp (Radau, rtol 1e-9) on the kernel's own rhs, in the same trace format."""
    import numpy as np
    import pandas as pd
    from .traces import write_trace
    rate = args.sample_rate or 2000.0
    t = np.arange(int(np.floor(profile.duration_s * rate + 1e-9)) + 1) / rate
    params = model.table.build(1, overrides)
    out_values, info = model.solve_reference(model, params[:, 0], profile, t, method="Radau", rtol=1e-9, atol_scale=1e-10)
    if not info["success"]:
        print("sims simulate: the reference solver failed on this variant; no trace written", file=sys.stderr)
        return 1
    frame = pd.DataFrame(out_values, columns=list(model.output_names)).assign(time_s=t)
    meta = {"model": model.name, "test": profile.name, "source": "actuator-fmea sims simulate --solver reference",
            "solver": "scipy solve_ivp Radau rtol 1e-9", "overrides": overrides,
            "known": {model.stroke_parameter: float(params[model.table.names.index(model.stroke_parameter), 0])}}
    write_trace(out, frame, meta)
    print(f"wrote {out} ({len(frame)} samples; reference solver, {info['nfev']} rhs evaluations)")
    return 0


def _bench_log(json_out: bool):
    """With --json the human-readable lines go to stderr, so stdout is exactly one JSON object."""
    return (lambda msg: print(msg, file=sys.stderr)) if json_out else print


def cmd_bench(args) -> int:
    from benchmarks.sims_bench import bench_dask, run_bench  # the benchmark scripts' package, installed beside sims
    if args.variants <= 0:
        raise InputError(f"--variants: must be a positive integer, got {args.variants}")
    if args.workers is not None:
        if args.workers <= 0:
            raise InputError(f"--workers: must be a positive integer, got {args.workers}")
        report = bench_dask(args.workers, variants=args.variants if args.variants != 10000 else 20000, log=_bench_log(args.json))
    else:
        report = run_bench(variants=args.variants, quick=args.quick, log=_bench_log(args.json))
    if args.json:
        print(json.dumps(report, indent=1))
    return 0


def cmd_validate(args) -> int:
    from .campaign.sampling import dimensions
    from .campaign.schema import load_campaign
    from .guards import check_campaign
    c = load_campaign(args.file, samples=args.samples, output=args.out)
    est = check_campaign(c, args.max_memory_gb, args.max_disk_gb)
    size = (f"at most {c.samples:,} variants to CoV {c.rare.target_cov:g} on criterion {c.rare.criterion}" if c.rare
            else f"{c.samples:,} variants in {c.n_chunks} chunks of {c.chunk_size}")
    print(f"{args.file}: valid. campaign '{c.name}' (hash {c.identity}): model {c.model}, profile {c.profile} "
          f"({c.duration_s:g} s, {c.solver.describe()}), {size}, "
          f"{c.sampling} sampling over {len(dimensions(c))} dimensions, {len(c.tolerances)} tolerances, "
          f"faults: {', '.join(c.faults) or 'none'}, criteria: {', '.join(x.name for x in c.criteria) or 'none'}; "
          f"output {c.output}; {est.text()}")
    return 0


def cmd_run(args) -> int:
    from .campaign.run import run_campaign
    from .campaign.schema import load_campaign
    from .guards import check_campaign
    c = load_campaign(args.file, samples=args.samples, output=args.out)
    check_campaign(c, args.max_memory_gb, args.max_disk_gb)
    if args.workers is not None or args.scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS"):
        from .campaign.distributed import run_campaign_dask
        manifest = run_campaign_dask(c, workers=args.workers, scheduler=args.scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS"))
    else:
        manifest = run_campaign(c)
    done = sum(v["rows"] for v in manifest["chunks"].values())
    print(f"{c.output}: {done:,} of {c.samples:,} variants ({'complete' if manifest['complete'] else 'incomplete'})")
    return 0


def cmd_summary(args) -> int:
    from .results import criterion_tests, load, programme_tests, summary_table
    frame = load(args.folder)
    if "rare" in frame.attrs["manifest"]:  # subset simulation / importance sampling: weighted variants
        from .campaign.rare import print_summary
        return print_summary(frame)
    table = summary_table(frame)
    done = frame.attrs["variants_done"]
    total = frame.attrs["manifest"]["samples"]
    print(f"# {frame.attrs['manifest']['campaign_name']} (hash {frame.attrs['campaign_hash']}, code {frame.attrs['code_version']}): "
          f"{done:,} of {total:,} variants{'' if frame.attrs['complete'] else '  [INCOMPLETE]'}")
    if frame.attrs.get("unlisted_chunks"):
        print(f"# {len(frame.attrs['unlisted_chunks'])} finished chunk file(s) not yet in the manifest (a run stopped before "
              f"its manifest update): rerun `sims run` on this folder to adopt them")
    tests = programme_tests(frame)
    if tests:
        print("# tests: " + ", ".join(f"{t['name']} ({t['profile']}, {t['duration_s']:g} s)" for t in tests)
              + "; every variant runs all of them")
    nf = int((frame["status"] != "ok").sum())
    if nf:
        print(f"# {nf} variants failed numerically and are excluded from the probabilities below")
    of_test = criterion_tests(frame)
    print(f"{'group':<24} {'criterion':<22} {'variants':>9} {'failures':>9} {'P(fail)':>9}   95 % Wilson interval")
    for r in table.itertuples():
        p = "n/a" if r.variants == 0 else f"{r.probability:.4f}"
        ci = "not exercised" if r.variants == 0 else f"[{r.ci_low:.4f}, {r.ci_high:.4f}]"
        label = f"{r.criterion} ({of_test[r.criterion]})" if of_test.get(r.criterion) else r.criterion
        print(f"{r.group:<24} {label:<22} {r.variants:>9,} {r.failures:>9,} {p:>9}   {ci}")
    return 0


def _budget_flags(p) -> None:
    from .guards import DEFAULT_MAX_DISK_GB, DEFAULT_MAX_MEMORY_GB
    p.add_argument("--max-memory-gb", type=float, help=f"refuse a run estimated to need more memory (default {DEFAULT_MAX_MEMORY_GB:g})")
    p.add_argument("--max-disk-gb", type=float, help=f"refuse a run estimated to need more disk (default {DEFAULT_MAX_DISK_GB:g})")


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineErrorParser(prog="sims", description="actuator-fmea simulation tool")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineErrorParser)
    p = sub.add_parser("params", help="list a model's parameter table")
    p.add_argument("model")
    p.add_argument("--json", action="store_true")
    p.add_argument("--markdown", action="store_true", help="write docs/parameters/MODEL.md (the generated docs page)")
    p.set_defaults(func=cmd_params)
    p = sub.add_parser("simulate", help="simulate one variant and write a trace in the measured-data format")
    p.add_argument("model")
    p.add_argument("--profile", default=None, help="test profile (default: consecutive_ramps, or the model's first)")
    p.add_argument("--set", action="append", metavar="NAME=VALUE", help="override a parameter (repeatable)")
    p.add_argument("--duration", type=float, help="test duration [s] (default: the profile's own)")
    p.add_argument("--sample-rate", type=float, default=2000.0, help="trace sample rate [Hz] (default 2000)")
    p.add_argument("--rtol", type=float, help="relative tolerance of the error control (default: the model's own, docs/models/MODEL.md; else 5e-6)")
    p.add_argument("--atol", type=float, help="absolute tolerance, x each state's typical magnitude (default: as --rtol)")
    p.add_argument("--dt", type=float, help="a fixed integrator step [s] instead of error control (comparisons)")
    p.add_argument("--solver", choices=("kernel", "reference"), default="kernel",
                   help="kernel: the vectorised core; reference: scipy solve_ivp Radau at rtol 1e-9 on the same rhs")
    p.add_argument("--out", required=True, help="trace file (.csv or .parquet)")
    _budget_flags(p)
    for flag, (option, owners) in _model_simulate_options().items():
        p.add_argument(flag, dest=_option_dest(flag), metavar=option.metavar, help=f"{', '.join(owners)} only: {option.help}")
    p.set_defaults(func=cmd_simulate)
    p = sub.add_parser("validate", help="check a campaign file without running it")
    p.add_argument("file")
    p.add_argument("--samples", type=int)
    p.add_argument("--out")
    _budget_flags(p)
    p.set_defaults(func=cmd_validate)
    p = sub.add_parser("run", help="run (or resume) a campaign into a Parquet results folder")
    p.add_argument("file")
    p.add_argument("--samples", type=int, help="override the campaign's sample count")
    p.add_argument("--out", help="results folder (default: the campaign's output, results/<name>/)")
    p.add_argument("--resume", action="store_true", help="continue an interrupted run (also the default when the folder exists)")
    p.add_argument("--workers", type=int, help="run on a local Dask cluster of N worker processes")
    p.add_argument("--scheduler", help="submit to an existing Dask scheduler (tcp://HOST:PORT)")
    _budget_flags(p)
    p.set_defaults(func=cmd_run)
    p = sub.add_parser("summary", help="failure probabilities per fault family and criterion")
    p.add_argument("folder")
    p.set_defaults(func=cmd_summary)
    p = sub.add_parser("bench", help="benchmarks: vectorised core against solve_ivp, in one run")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--variants", type=int, default=10000)
    p.add_argument("--quick", action="store_true", help="fewer reference variants (smoke run)")
    p.add_argument("--workers", type=int, help="instead: the same campaign through Dask (N workers) against in-process "
                                               "(20,000 variants unless --variants)")
    p.set_defaults(func=cmd_bench)
    from .diagnose.cli import add_parser as add_diagnose_parser
    add_diagnose_parser(sub)
    return parser


def run_cli(parser: argparse.ArgumentParser, argv: list[str] | None) -> int:
    """Parse and dispatch; bad input is one line on stderr and exit 2, Ctrl-C exit 130 (sims and fmea)."""
    try:
        args = parser.parse_args(argv)
        return args.func(args)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and closed: not an error of ours
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:  # disk full, a permission changed mid-run...: one line too, never a traceback
        print(f"error: {exc.filename or 'output'}: {exc.strerror or exc}", file=sys.stderr)
        return 2


def main(argv: list[str] | None = None) -> int:
    return run_cli(build_parser(), argv)


if __name__ == "__main__":
    sys.exit(main())
