"""Behaviour is preserved: the shipped campaigns, traces and diagnoses are bitwise what they were.

The expectation is independent of today's code: ``tests/data/behaviour/hashes.json`` holds the SHA-256
of every output column, first as produced by the code before the architecture refactor (issue 14, commit
d56109b; the refactor left all of it bitwise the same), then re-recorded after issue 16's first physics
changes (the commit is in the file), by ``python tests/behaviour_record.py record``. Bitwise identity is a property of one
CPU model (the compiled kernels use its vector instructions; LAPACK picks kernels by CPU), so on another
CPU the comparison is skipped and says why (per case: ``_cpu_by_case`` names the CPU of a case re-recorded
after an intended change, e.g. camless's move to the shared block loop in issue 13), unless the case also has
hashes of that CPU model (``_other_cpus``, ``python tests/behaviour_record.py add-cpu``: the outputs of the
commit in ``_other_cpus_recorded``). The slowest cases (the rare-event campaign, a second
diagnosis) are left to ``python tests/behaviour_record.py check``.
"""
import json
import sys
import tempfile
from pathlib import Path

import llvmlite.binding as llvm
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
import behaviour_record as record  # noqa: E402

STORED = json.loads((record.STORE / "hashes.json").read_text())
SLOW = {"rare_trip.yaml", "st_lp_leakage", "st_lp_step_reference", "eha_synth_leakage"}  # minutes each: record check only
CASES = [(kind, name, produce) for kind, name, produce in record.cases() if name not in SLOW]


@pytest.mark.parametrize("kind,name,produce", CASES, ids=[f"{k}/{n}" for k, n, _ in CASES])
def test_output_is_bitwise_what_it_was(kind, name, produce):
    key = f"{kind}/{name}"
    assert key in STORED, f"{key} was never recorded"
    host = llvm.get_host_cpu_name()
    expected = record.expected_hashes(STORED, key, host)  # the primary record, or this CPU model's hashes
    if expected is None:
        pytest.skip(f"{key}: bitwise identity was recorded on a {record.recorded_cpu(STORED, key)} CPU; this one is {host}")
    with tempfile.TemporaryDirectory() as tmp:
        value = produce(Path(tmp))
    if kind == "diagnosis":
        assert record.diagnosis_hash(value) == expected["json"]
        return
    hashes = record.column_hashes(value)
    changed = sorted(c for c in expected if hashes.get(c) != expected[c])
    added = sorted(set(hashes) - set(expected))
    assert not changed and not added, f"{key}: changed columns {changed}, new columns {added}"
