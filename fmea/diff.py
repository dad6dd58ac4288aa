"""``fmea diff OLD NEW``: what changed between two reports, read from the worksheet.csv each report writes.

Rows are matched by ``row_key`` (``<family>/<criterion>``). The answer lists rows added and removed, and for
rows in both, each rating or form column whose value changed (old -> new). Reading the CSV, not the results,
lets a reviewer compare revisions long after the results folders are gone.
"""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from sims.parameters import InputError

COMPARED = ("S", "O", "D", "AP", "RPN", "revised_S", "revised_O", "revised_D", "revised_AP", "status",
            "failure_effect", "failure_mode", "detection_controls")


def _worksheet(path: str | Path) -> pd.DataFrame:
    p = Path(path)
    if p.is_dir():
        p = p / "worksheet.csv"
    if not p.is_file():
        raise InputError(f"{p}: not found (give a report folder or its worksheet.csv)")
    try:
        df = pd.read_csv(p, dtype=str, keep_default_na=False)
    except (pd.errors.ParserError, UnicodeDecodeError, pd.errors.EmptyDataError) as exc:
        raise InputError(f"{p}: not a worksheet CSV ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None
    if "row_key" not in df.columns:
        raise InputError(f"{p}: column row_key missing (a worksheet.csv of an older fmea report?)")
    if df.row_key.duplicated().any():
        raise InputError(f"{p}: row_key {df.row_key[df.row_key.duplicated()].iloc[0]} appears twice")
    return df.set_index("row_key")


def diff_reports(old: str | Path, new: str | Path) -> list[str]:
    """Lines: '+ key (AP H, S/O/D 6/8/9)', '- key ...', '~ key: O 6 -> 8; AP M -> H'; or 'no change'."""
    a, b = _worksheet(old), _worksheet(new)

    def brief(row) -> str:
        return f"AP {row.get('AP') or '-'}, S/O/D {row.get('S') or '-'}/{row.get('O') or '-'}/{row.get('D') or '-'}"

    out = [f"+ {k} ({brief(b.loc[k])})" for k in b.index if k not in a.index]
    out += [f"- {k} ({brief(a.loc[k])})" for k in a.index if k not in b.index]
    for k in (k for k in b.index if k in a.index):
        changes = [f"{c} {a.at[k, c] or '-'} -> {b.at[k, c] or '-'}" for c in COMPARED
                   if c in a.columns and c in b.columns and a.at[k, c] != b.at[k, c]]
        if changes:
            out.append(f"~ {k}: " + "; ".join(changes))
    return out or ["no change"]
