"""Helpers shared by the identification front ends: CSV text of rows, residual figures."""

from __future__ import annotations

import csv
import io
import math
from typing import Sequence


def rows_csv(rows: Sequence[dict], columns: Sequence[str] | None = None) -> str:
    """``rows`` as CSV text (numbers with 12 significant digits, empty cells for None or NaN)."""
    cols = list(columns or (rows[0].keys() if rows else []))
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        out = []
        for c in cols:
            v = r.get(c)
            if v is None or (isinstance(v, float) and math.isnan(v)):
                out.append("")
            elif isinstance(v, float):
                out.append(f"{v:.12g}")
            else:
                out.append(str(v))
        w.writerow(out)
    return buf.getvalue()


def data_items(data, what: str) -> list:
    """``data`` as a non-empty list (a single path or mapping wrapped)."""
    from camber.symbolic.errors import CamberError

    items = list(data) if isinstance(data, (list, tuple)) else ([] if data is None else [data])
    if not items:
        raise CamberError(f"{what}: no data given (--data FILE.csv, repeatable)")
    return items
