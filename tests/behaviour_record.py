"""Record (or check) what the shipped campaigns, traces and diagnoses produce, bit for bit.

The architecture refactor (issue 14) had one rule: behaviour stays as it is. Before it started, this
script ran every shipped campaign (at a reduced sample count, the same variants' first rows), a trace
of every model on every profile (healthy, faulted, the reference solver, the Hopsan import) and a
diagnosis of each diagnosable model, and stored the outputs under ``tests/data/behaviour/``:

    python tests/behaviour_record.py record    # once, on the code before the change
    python tests/behaviour_record.py check     # after it: exit 0 only if every output is bitwise the same
    python tests/behaviour_record.py add-cpu   # this CPU model's hashes of today's outputs, beside the record

Bitwise identity holds per CPU model, and the CI machine's model varies from run to run, so ``add-cpu``
keeps a second set of hashes per CPU model (``_other_cpus``: the outputs of the commit named in
``_other_cpus_recorded``, which changes nothing in the primary record) for the test to compare on that
model. ``record`` of a case (an intended change) drops that case's other-CPU hashes: they describe the
old behaviour, and only the recording CPU can say what the new one is.

``tests/test_behaviour.py`` runs the same cases under pytest and compares with the stored outputs. The
SHA-256 of every column is kept in ``hashes.json``; ``check`` compares those (bitwise), the test compares
the stored values themselves (so a future, intended change shows the rows and columns that moved).
Parameter columns renamed by the refactor (one naming rule for shared rows) are mapped back by
``RENAMED`` before the comparison: a rename changes a label, not a number.
"""
from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import llvmlite.binding as llvm
import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
STORE = ROOT / "tests" / "data" / "behaviour"
SHARED = ROOT.parent / "shared" / "data"

# old name -> new name of parameter columns renamed in issue 14 (shared component rows, one naming rule)
RENAMED: dict[str, str] = {}

CAMPAIGNS = {  # campaign file -> --samples (a prefix of the shipped run: variants are seeded by index)
    "quick.yaml": 300,
    "nominal_tolerances.yaml": 64,
    "fault_sweep_overnight.yaml": 96,
    "camless_leakage_spring.yaml": 48,
    "eha_bench_faults.yaml": 48,
    "rare_trip.yaml": None,  # the shipped budget: a subset run needs all its levels
    "programme_demo.yaml": 40,   # test programmes (issue 17)
    "fmea_programme.yaml": 24,   # the actuator alone and in its turbine
}

TRACES = {  # case name -> sims simulate arguments (after the model)
    "st_lp_ramps": ["st_lp"],
    "st_lp_step_sticking": ["st_lp", "--profile", "step", "--set", "fault_spool_sticking_severity=0.5"],
    "st_lp_trip_spring": ["st_lp", "--profile", "trip", "--set", "fault_spring_loss_severity=0.6"],
    "st_lp_step_fixed_dt": ["st_lp", "--profile", "step", "--dt", "5e-4"],
    "st_lp_step_reference": ["st_lp", "--profile", "step", "--solver", "reference", "--duration", "1.0"],
    "servo_step": ["servo", "--profile", "step"],
    "eha_ramps": ["eha"],
    "camless_part_throttle": ["camless", "--profile", "part_throttle", "--duration", "0.2"],
    "st_turbine_load_rejection": ["st_turbine", "--profile", "load_rejection"],
    "st_turbine_governor_hold_sticking": ["st_turbine", "--profile", "governor_hold", "--set",
                                          "fault_contamination_friction_severity=0.8"],
}

DIAGNOSES = {  # case name -> (generator command or None, sims diagnose arguments); {dir} is the case folder
    "st_lp_none": (["-m", "sims.diagnose.synth", "--seed", "3", "--effect", "none", "--out", "{dir}"],
                   ["--data", "{dir}/test.csv"]),
    "st_lp_leakage": (["-m", "sims.diagnose.synth", "--seed", "11", "--effect", "internal_leakage", "--out", "{dir}"],
                      ["--data", "{dir}/test.csv"]),
    # one start (--starts 1, the eha default before 2026-12-24 and 5.8x cheaper than its five): the record keeps its
    # path; the five-start default is tested on the real runs (tests/test_eha.py)
    "eha_synth_leakage": (["-m", "sims.models.eha.synth", "--effect", "load_circuit_leakage", "--out", "{dir}/run.csv"],
                           ["--model", "eha", "--data", "{dir}/run.csv", "--starts", "1"]),
}


def _sims(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "sims.cli", *args], cwd=cwd, capture_output=True, text=True)


def column_hashes(frame: pd.DataFrame) -> dict[str, str]:
    out = {}
    for name in frame.columns:
        col = frame[name]
        data = col.astype(str).to_numpy() if col.dtype == object or str(col.dtype) == "category" else col.to_numpy()
        h = hashlib.sha256()
        h.update(str(col.dtype).encode())
        h.update(np.ascontiguousarray(data).tobytes() if data.dtype != object else "\x1f".join(map(str, data)).encode())
        out[RENAMED.get(name, name)] = h.hexdigest()
    return out


def _campaign_frame(name: str, samples: int, work: Path) -> pd.DataFrame:
    out = work / f"camp_{name}"
    r = _sims("run", f"campaigns/{name}", *(["--samples", str(samples)] if samples else []), "--out", str(out))
    if r.returncode != 0:
        raise RuntimeError(f"{name}: {r.stderr.strip().splitlines()[-1:]}")
    from sims.results import load
    frame = load(out).reset_index(drop=True)
    return frame


def _trace_frame(args: list[str], work: Path) -> pd.DataFrame:
    out = work / "trace.csv"
    r = _sims("simulate", *args, "--out", str(out))
    if r.returncode != 0:
        raise RuntimeError(f"{args}: {r.stderr.strip()}")
    return pd.read_csv(out, comment="#")


def _diagnosis(gen: list[str] | None, args: list[str], work: Path) -> dict:
    case = work / "case"
    case.mkdir(exist_ok=True)
    if gen is not None:
        subprocess.run([sys.executable, *[a.format(dir=case) for a in gen]], cwd=ROOT, check=True, capture_output=True)
    r = _sims("diagnose", *[a.format(dir=case) for a in args], "--json")
    if r.returncode != 0:
        raise RuntimeError(f"diagnose {args}: {r.stderr.strip()}")
    return json.loads(r.stdout)


def _commit() -> str:
    """The checkout's commit, with '+changes' when the working tree differs from it."""
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=ROOT, capture_output=True,
                           text=True).stdout.strip()
    return head + ("+changes" if dirty else "")


def recorded_cpu(stored: dict, key: str) -> str | None:
    """The CPU model of a case's primary record."""
    return stored.get("_cpu_by_case", {}).get(key, stored.get("_recorded_on", {}).get("cpu"))


def expected_hashes(stored: dict, key: str, cpu: str) -> dict | None:
    """The hashes a case must reproduce bitwise on a CPU model: its primary record on the recording CPU, else
    that model's added hashes (``add-cpu``); None where nothing was recorded on that model."""
    if cpu == recorded_cpu(stored, key):
        return stored.get(key)
    return stored.get("_other_cpus", {}).get(key, {}).get(cpu)


def cases():
    """(kind, name, producer) for every recorded output; the producer takes a scratch folder."""
    for name, samples in CAMPAIGNS.items():
        yield "campaign", name, (lambda w, n=name, s=samples: _campaign_frame(n, s, w))
    for name, args in TRACES.items():
        yield "trace", name, (lambda w, a=args: _trace_frame(a, w))
    if (SHARED / "hopsan" / "servo_step_damped.params.csv").exists():
        yield "trace", "servo_from_hopsan", (lambda w: _trace_frame(
            ["servo", "--from-hopsan", str(SHARED / "hopsan" / "servo_step_damped.params.csv")], w))
    for name, (gen, args) in DIAGNOSES.items():
        yield "diagnosis", name, (lambda w, g=gen, a=args: _diagnosis(g, a, w))


def normalised(diagnosis: dict) -> dict:
    """A diagnosis JSON without what differs between two identical runs: the wall-clock ``timing`` and
    the scratch folder in the file paths (kept as file names)."""
    def strip(o):
        if isinstance(o, dict):
            return {k: strip(v) for k, v in o.items() if k != "timing"}
        if isinstance(o, list):
            return [strip(v) for v in o]
        if isinstance(o, str) and o.startswith(tempfile.gettempdir()):
            return Path(o).name
        return o
    return strip(diagnosis)


def diagnosis_hash(diagnosis: dict) -> str:
    return hashlib.sha256(json.dumps(normalised(diagnosis), sort_keys=True).encode()).hexdigest()


def flatten(obj, prefix="") -> dict:
    """A diagnosis JSON as {dotted.key: value}: numbers compared as numbers, the rest as text."""
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            out.update(flatten(v, f"{prefix}{k}."))
        return out
    if isinstance(obj, list):
        out = {}
        for i, v in enumerate(obj):
            out.update(flatten(v, f"{prefix}{i}."))
        return out
    return {prefix[:-1]: obj}


def main(argv: list[str]) -> int:
    mode = argv[0] if argv else "check"
    only = set(argv[1:])
    STORE.mkdir(parents=True, exist_ok=True)
    stored = json.loads((STORE / "hashes.json").read_text()) if (STORE / "hashes.json").exists() else {}
    stored.pop("_recorded_on", None) if mode == "record" and not only else None
    bad = 0
    for kind, name, produce in cases():
        key = f"{kind}/{name}"
        if only and name not in only:
            continue
        with tempfile.TemporaryDirectory() as tmp:
            value = produce(Path(tmp))
        if kind == "diagnosis":
            hashes = {"json": diagnosis_hash(value)}
        else:
            hashes = column_hashes(value)
        if mode == "add-cpu":
            cpu = llvm.get_host_cpu_name()
            if recorded_cpu(stored, key) == cpu:
                print(f"{key}: recorded on this CPU model already (primary record)", flush=True)
                continue
            stored.setdefault("_other_cpus", {}).setdefault(key, {})[cpu] = hashes
            stored.setdefault("_other_cpus_recorded", {}).setdefault(key, {})[cpu] = _commit()
            (STORE / "hashes.json").write_text(json.dumps(stored, indent=1, sort_keys=True))
            print(f"added {key} on {cpu} ({len(hashes)} hashes)", flush=True)
        elif mode == "record":
            stored[key] = hashes
            # the other CPU models' hashes describe the behaviour before this intended change
            stored.get("_other_cpus", {}).pop(key, None)
            stored.get("_other_cpus_recorded", {}).pop(key, None)
            # bitwise identity is a property of one CPU model: the test compares a case only on the CPU it was recorded on
            stored.setdefault("_cpu_by_case", {})[key] = llvm.get_host_cpu_name()
            if kind == "diagnosis":
                (STORE / f"{kind}_{name}.json").write_text(json.dumps(value, indent=1, sort_keys=True))
            else:
                value.to_parquet(STORE / f"{kind}_{name}.parquet", index=False)
            (STORE / "hashes.json").write_text(json.dumps(stored, indent=1, sort_keys=True))
            print(f"recorded {key} ({len(hashes)} hashes)", flush=True)
        else:
            host = llvm.get_host_cpu_name()
            expected = expected_hashes(stored, key, host)
            old = expected if expected is not None else stored.get(key)
            diff = sorted(k for k in (old or {}) if old[k] != hashes.get(k)) if old else ["(not recorded)"]
            extra = sorted(set(hashes) - set(old or {}))
            status = "same" if not diff and not extra else f"CHANGED {diff[:6]} new {extra[:6]}"
            if status != "same" and expected is None:
                status += f" (recorded on a {recorded_cpu(stored, key)} CPU, this one is {host}: not comparable bitwise)"
            bad += status != "same"
            print(f"{key}: {status}", flush=True)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    sys.exit(main(sys.argv[1:]))
