"""The diagnosis report files of every model: JSON, a YAML override for campaigns, a PNG figure and an HTML page.

The text and the figure are the strategy's own (``text(result)``, ``plot(result, path)``, ``headline(result)``
in ``bic_scan`` / ``forward_selection``); the files, their names and the page around them are the same for all.
"""
from __future__ import annotations

import html
import json
from pathlib import Path

import yaml

from ..io import atomic_write_bytes

# The JSON schema every strategy's result follows (docs/diagnosis.md, "The JSON object"): key -> type, a
# nested dict for an object, a one-item list for a list of objects. A strategy adds keys of its own next
# to these (bic_scan: checks, runner_up; forward_selection: black_box, rounds, ...); these keep one meaning.
_MODEL = {"effect": (str, type(None)),      # the effect(s) this parameter set includes (None: the baseline)
          "heldout_rmse": float,            # held-out position RMSE [m]
          "params": dict,                   # fitted parameter values (table names, SI units)
          "params_sd": dict,                # their standard deviations (may be empty for a scan-only entry)
          "heldout": dict}                  # the strategy's held-out figures (per channel / per part)
SCHEMA = {"model": str, "data": list, "cause": str, "candidate": str, "site": (str, type(None)), "gain_pct": float,
          "ranking": [{"effect": str, "candidate": str, "site": (str, type(None)), "heldout_rmse": float, "params": dict,
                       "params_sd": dict}],
          "baseline": _MODEL, "extended": _MODEL}


def schema_structure(obj, schema=SCHEMA):
    """The key structure of ``obj`` (a result or its JSON) restricted to ``schema``, with the JSON type of each
    leaf; raises ValueError naming the first key that is missing or of the wrong type."""
    out = {}
    for key, kind in schema.items():
        if key not in obj:
            raise ValueError(f"diagnosis JSON: key '{key}' missing")
        value = obj[key]
        if isinstance(kind, dict):
            out[key] = schema_structure(value, kind)
        elif isinstance(kind, list):
            if not isinstance(value, list):
                raise ValueError(f"diagnosis JSON: '{key}' must be a list")
            out[key] = [schema_structure(v, kind[0]) for v in value[:1]]
        else:
            kinds = kind if isinstance(kind, tuple) else (kind,)
            ok = isinstance(value, kinds) or (float in kinds and isinstance(value, (int, float)) and not isinstance(value, bool))
            if not ok:
                raise ValueError(f"diagnosis JSON: '{key}' is {type(value).__name__}, not {' or '.join(k.__name__ for k in kinds)}")
            out[key] = "/".join(k.__name__ for k in kinds)
    return out


def public(result: dict) -> dict:
    """The JSON object: everything but the traces."""
    return {k: v for k, v in result.items() if not k.startswith("_")}


def to_json(result: dict) -> str:
    return json.dumps(public(result), indent=1, default=float)


def override_yaml(result: dict) -> str:
    head = (f"# sims diagnose: {result['model']} calibrated on {', '.join(result['data'])}; cause {result['cause']}, "
            f"held-out gain {result['gain_pct']:.1f} % (gain_pct in diagnosis.json)\n"
            + (f"# {result['override_note']}\n" if result.get("override_note") else "")
            + "# include from a campaign: include: override.yaml\n")
    return head + yaml.safe_dump({"parameters": {k: float(v) for k, v in result["override"].items()}}, sort_keys=False)


def write(result: dict, out: Path, strategy) -> list[Path]:
    """diagnosis.json, override.yaml (when the strategy gives one parameter set for campaigns), diagnosis.png
    (when the result keeps its traces) and report.html in ``out``; returns the paths written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    p = out / "diagnosis.json"
    atomic_write_bytes(p, to_json(result).encode())
    written.append(p)
    if "override" in result:
        p = out / "override.yaml"
        atomic_write_bytes(p, override_yaml(result).encode())
        written.append(p)
    png = out / "diagnosis.png"
    if "_traces" in result:
        strategy.plot(result, png)
        written.append(png)
    page = (f"<!doctype html><meta charset='utf-8'><title>sims diagnose - {html.escape(result['model'])}</title>"
            "<style>body{font-family:sans-serif;max-width:1400px;margin:2em auto}pre{font-size:12px;white-space:pre-wrap}</style>"
            f"<h1>sims diagnose --model {html.escape(result['model'])}: verdict <code>{html.escape(result['cause'])}</code>"
            + (f" at the {html.escape(result['site'])}" if result.get("site") else "") + "</h1>"
            f"<p>{strategy.headline(result)}</p>"
            + ("<img src='diagnosis.png' style='width:100%'>" if png.exists() else "")
            + f"<pre>{html.escape(strategy.text(result))}</pre><p>"
            + ("Override for campaigns: <code>override.yaml</code>; " if "override" in result else "")
            + "full result: <code>diagnosis.json</code>.</p>")
    p = out / "report.html"
    atomic_write_bytes(p, page.encode())
    written.append(p)
    return written
