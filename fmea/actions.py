"""The optimisation step of the form: recommended actions the team keeps in a YAML file beside the campaign.

``fmea report RESULTS --actions actions.yaml`` merges them into the worksheet by row key (the ``row_key``
column, ``<family>/<criterion>``; a not-exercised family is ``<family>/none``)::

    leakage/tracking:
      recommended_action: add a seal-wear trend check to the proof test
      responsibility: J. Smith (hydraulics)
      target_date: 2027-03-31
      status: open            # open | decision pending | implementation pending | completed | not implemented
      action_taken: ""        # with a pointer to the evidence
      completion_date: ""
      revised: {S: 6, O: 4, D: 5}   # the ratings expected after the action; revised AP from the AP table

Strict like the campaign: an unknown row key or field is one line naming the file and the key (exit 2).
"""
from __future__ import annotations

import datetime
from pathlib import Path

import yaml

from sims.parameters import InputError
from sims.strict import read_text

FIELDS = ("recommended_action", "responsibility", "target_date", "status", "action_taken", "completion_date", "revised")
STATUSES = ("open", "decision pending", "implementation pending", "completed", "not implemented")  # AIAG & VDA 2019


def load_actions(path: str | Path) -> dict:
    """row key -> {field: value} as checked (texts; revised as {S, O, D} integers 1-10)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"--actions {path}: file not found")
    try:
        raw = yaml.safe_load(read_text(path, "actions file"))
    except yaml.YAMLError as exc:
        raise InputError(f"{path}: not YAML ({str(exc).splitlines()[0]})") from None
    if raw is None:
        return {}
    if not isinstance(raw, dict):
        raise InputError(f"{path}: must map row keys (family/criterion) to actions")
    out = {}
    for key, spec in raw.items():
        if not isinstance(spec, dict):
            raise InputError(f"{path}: {key}: must be a mapping of {', '.join(FIELDS)}")
        row = {}
        for name, value in spec.items():
            if name not in FIELDS:
                raise InputError(f"{path}: {key}.{name}: unknown key (valid: {', '.join(FIELDS)})")
            if name == "revised":
                row[name] = _revised(path, key, value)
            elif name == "status":
                if value not in STATUSES:
                    raise InputError(f"{path}: {key}.status: must be one of {', '.join(STATUSES)}, got {value!r}")
                row[name] = value
            else:
                if isinstance(value, bool) or not isinstance(value, (str, int, float, datetime.date)):
                    raise InputError(f"{path}: {key}.{name}: must be text")
                row[name] = str(value)
        out[str(key)] = row
    return out


def _revised(path: Path, key: str, value) -> dict:
    if not isinstance(value, dict):
        raise InputError(f"{path}: {key}.revised: must be a mapping {{S: .., O: .., D: ..}}")
    out = {}
    for name, v in value.items():
        if name not in ("S", "O", "D"):
            raise InputError(f"{path}: {key}.revised.{name}: unknown key (valid: S, O, D)")
        if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 10:
            raise InputError(f"{path}: {key}.revised.{name}: must be an integer 1-10, got {v!r}")
        out[name] = v
    return out


def merge_actions(rows: list[dict], actions: dict, path: str | Path, ap_table) -> None:
    """Write the actions into their rows (in place); the revised AP from the revised S/O/D (a rating not revised
    keeps its current value). A row key that names no row is an error: the worksheet changed under the file."""
    by_key = {r["row_key"]: r for r in rows}
    for key, spec in actions.items():
        if key not in by_key:
            raise InputError(f"{path}: {key}: no worksheet row has this key (rows: {', '.join(sorted(by_key))})")
        r = by_key[key]
        for name in FIELDS[:-1]:
            if name in spec:
                r[name] = spec[name]
        if "revised" in spec:
            s, o, d = (spec["revised"].get(x, r.get(x)) for x in ("S", "O", "D"))
            r.update(revised_S=s, revised_O=o, revised_D=d)
            r["revised_AP"] = ap_table.priority(s, o, d) if None not in (s, o, d) else ""
