"""report.xlsx: the FMEA report as a workbook a team edits and signs, formatted like report.html.

Sheets: ``DFMEA`` (the header with team, date and revision, the summary, then the form sorted by AP with its AP
cells coloured as in the HTML and its header row frozen), ``evidence`` (the evidence behind each row),
``criticality`` (MIL-STD-1629A, exclusive modes), ``coverage`` (fault family x test) and, when the campaign names a
safety function, ``FMEDA``. Written with openpyxl (pandas' own xlsx writer needs it too).
"""
from __future__ import annotations

import io
import math

import pandas as pd
from openpyxl import Workbook
from openpyxl.styles import Alignment, Font, PatternFill
from openpyxl.utils import get_column_letter

from .fmeda import figures_frame, fmeda_frame

# The HTML's colours (render.CSS): AP cells H red, M amber, L green; header cells light blue.
AP_FILLS = {"H": "F4A6A6", "M": "F8D98B", "L": "B9E3B0"}
HEADER_FILL = "EEEEFF"
MAX_WIDTH = 60  # characters: longer cells wrap


def _value(v):
    """A cell value: numbers stay numbers (so the sheet sorts and sums), tuples become "[lo, hi]", missing is empty."""
    if v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v)):
        return None
    if isinstance(v, tuple):
        return "" if any(isinstance(x, float) and math.isnan(x) for x in v) else f"[{v[0]:.3g}, {v[1]:.3g}]"
    if hasattr(v, "item") and not isinstance(v, str):  # numpy scalars
        return v.item()
    return v


def _table(ws, df: pd.DataFrame, columns: list[str], headings: dict, first_row: int) -> int:
    """Write ``df[columns]`` from ``first_row`` (its header row there); returns the header row's number."""
    bold = Font(bold=True)
    for j, c in enumerate(columns, start=1):
        cell = ws.cell(row=first_row, column=j, value=headings.get(c, c))
        cell.font, cell.fill = bold, PatternFill("solid", fgColor=HEADER_FILL)
        cell.alignment = Alignment(wrap_text=True, vertical="top")
    for i, row in enumerate(df[columns].itertuples(index=False), start=first_row + 1):
        for j, (c, v) in enumerate(zip(columns, row), start=1):
            cell = ws.cell(row=i, column=j, value=_value(v))
            cell.alignment = Alignment(wrap_text=True, vertical="top")
            if c == "AP" and v in AP_FILLS:
                cell.fill, cell.font = PatternFill("solid", fgColor=AP_FILLS[v]), Font(bold=v == "H")
    for j, c in enumerate(columns, start=1):
        longest = max([len(str(headings.get(c, c)))] + [len(str(_value(v) or "")) for v in df[c]])
        ws.column_dimensions[get_column_letter(j)].width = min(MAX_WIDTH, max(6, longest + 2))
    return first_row


def _lines(ws, lines: list[str], first_row: int, bold_first: bool = False) -> int:
    for i, text in enumerate(lines):
        cell = ws.cell(row=first_row + i, column=1, value=text)
        if bold_first and i == 0:
            cell.font = Font(bold=True, size=14)
    return first_row + len(lines)


def to_xlsx(r) -> bytes:
    from .render import HEADINGS, SHOWN, SHOWN_EVIDENCE, _banner, _item_criticality, _mode_criticality, header_lines, summary_lines
    wb = Workbook()
    ws = wb.active
    ws.title = "DFMEA"
    row = _lines(ws, [f"FMEA / FMECA report: {r.campaign_name}"] + _banner(r) + header_lines(r) + [""]
                 + ["Summary:"] + summary_lines(r) + [""], 1, bold_first=True)
    for i in range(2, 2 + len(_banner(r))):
        ws.cell(row=i, column=1).font = Font(bold=True, color="CC0000")
    columns = ["row_key"] + SHOWN
    header = _table(ws, r.worksheet, columns, HEADINGS, row)
    ws.freeze_panes = ws.cell(row=header + 1, column=2)  # the header row and the row key stay in view
    ws.auto_filter.ref = f"A{header}:{get_column_letter(len(columns))}{header + len(r.worksheet)}"
    ev_sheet = wb.create_sheet("evidence")
    _table(ev_sheet, r.worksheet, SHOWN_EVIDENCE, HEADINGS, 1)
    ev_sheet.freeze_panes = "B2"
    crit = wb.create_sheet("criticality")
    mode = _mode_criticality(r)
    _table(crit, mode, list(mode.columns), {}, 1)
    item = _item_criticality(r)
    _table(crit, item, list(item.columns), {}, len(mode) + 3)
    crit.freeze_panes = "A2"
    cov = wb.create_sheet("coverage")
    _table(cov, r.coverage, list(r.coverage.columns), {}, 1)
    cov.freeze_panes = "B2"
    if r.fmeda is not None:
        f = wb.create_sheet("FMEDA")
        figures, table = figures_frame(r.fmeda), fmeda_frame(r.fmeda)
        row = _lines(f, [f"FMEDA of the safety function: {r.fmeda.function.name}"], 1, bold_first=True) + 1
        _table(f, figures, list(figures.columns), {}, row)
        _table(f, table, list(table.columns), {}, row + len(figures) + 2)
    buf = io.BytesIO()
    wb.save(buf)
    return buf.getvalue()
