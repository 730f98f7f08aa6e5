"""Helpers shared by the identification front ends: CSV text of rows, residual figures."""

from __future__ import annotations

import math
from typing import Sequence


def rows_csv(rows: Sequence[dict], columns: Sequence[str] | None = None) -> str:
    """``rows`` as CSV text, written the one way camber writes CSV (floats with ``repr``); empty
    cells for None or NaN."""
    from camber.codegen.files import csv_text

    cols = list(columns or (rows[0].keys() if rows else []))

    def cell(v):
        return "" if v is None or (isinstance(v, float) and math.isnan(v)) else v

    return csv_text(cols, [[cell(r.get(c)) for c in cols] for r in rows])


def data_items(data, what: str) -> list:
    """``data`` as a non-empty list (a single path or mapping wrapped)."""
    from camber.symbolic.errors import CamberError

    items = list(data) if isinstance(data, (list, tuple)) else ([] if data is None else [data])
    if not items:
        raise CamberError(f"{what}: no data given (--data FILE.csv, repeatable)")
    return items
