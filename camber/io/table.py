"""CSV tables with named columns and unit suffixes, read into SI arrays.

A column named ``alpha_deg`` holds ``alpha`` in degrees, ``Fz_lbf`` holds ``Fz`` in pound-force,
``p_psi`` pressure in psi, ``vx_kmh`` speed in km/h; a bare name (``alpha``, ``Fz``) is SI.
The suffix is the text after the last underscore when it names a unit (see
:mod:`camber.symbolic.units`; ``kmh`` is accepted for km/h and ``pct`` for percent, e.g.
``kappa_pct``; a compound unit is written with ``_per_``: ``rate_N_per_mm``, ``camber_gain_deg_per_m``);
otherwise the whole header is the
name (``z_road`` is the SI column ``z_road``).  Lines starting with ``#`` are comments.  Rows with
a missing or non-numeric value are reported by count and first line numbers and left out, never
silently used.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np

from camber.codegen.files import atomic_write
from camber.symbolic.errors import CamberError
from camber.symbolic.units import conversion_factor, known_units

__all__ = ["Table", "read_table", "read_rows", "write_table", "split_unit"]

_ALIASES = {"kmh": "km/h", "kph": "km/h", "ms": "m/s", "mps": "m/s", "Nm": "N*m"}


def split_unit(header: str) -> tuple[str, str | None]:
    """``'alpha_deg'`` -> ``('alpha', 'deg')``; ``'rate_N_per_mm'`` -> ``('rate', 'N/mm')``; ``'Fz'`` -> ``('Fz', None)``."""
    head, sep, den = header.strip().rpartition("_per_")
    if sep and den in known_units():
        name, sep2, num = head.rpartition("_")
        if sep2 and name and num in known_units():
            return name, f"{num}/{den}"
    name, sep, suffix = header.strip().rpartition("_")
    if sep and name:
        unit = _ALIASES.get(suffix, suffix)
        if unit in known_units() or suffix in _ALIASES or suffix == "pct":
            return name, unit
    return header.strip(), None


@dataclass
class Table:
    """Columns of a CSV file in SI.

    Attributes
    ----------
    columns : dict of numpy.ndarray
        SI values by bare name.
    units : dict
        The unit each column was given in (``None`` for SI).
    lines : numpy.ndarray
        The file line number of every kept row (1-based, header is line 1).
    dropped : list of int
        Line numbers of rows left out.
    path : Path
    """

    columns: dict
    units: dict
    lines: np.ndarray
    dropped: list
    path: Path

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __contains__(self, name: str) -> bool:
        return name in self.columns

    def __len__(self) -> int:
        return len(self.lines)

    def report(self) -> str:
        """One line on rows left out (empty if none)."""
        if not self.dropped:
            return ""
        first = ", ".join(map(str, self.dropped[:5]))
        return f"{self.path}: left out {len(self.dropped)} row(s) with missing or non-numeric values (lines {first}{', ...' if len(self.dropped) > 5 else ''})"


def read_rows(path: str | Path) -> tuple[int, list[str], list[tuple[int, list[str]]]]:
    """Header line number, headers and data rows ``(line number, cells)`` of a CSV file, ``#``
    comment lines skipped (what :func:`read_table` parses)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise CamberError(f"{path}: cannot read: {exc}") from None
    numbered = [(i, line) for i, line in enumerate(text.splitlines(), start=1) if not line.lstrip().startswith("#")]
    rows = list(csv.reader([line for _, line in numbered]))
    if not rows or not any(h.strip() for h in rows[0]):
        raise CamberError(f"{path}: no header row")
    return numbered[0][0], rows[0], [(n, r) for (n, _), r in zip(numbered[1:], rows[1:])]


def read_table(path: str | Path, required: Sequence[str] = (), optional: Sequence[str] = ()) -> Table:
    """Read a CSV file into SI columns.

    Parameters
    ----------
    path : str or Path
    required : sequence of str
        Bare column names that must be present (any unit suffix).
    optional : sequence of str
        Further names to read if present; other columns are read too.

    Raises
    ------
    CamberError
        Missing file, no header, a required column missing (the message lists the columns found),
        a column given twice (e.g. ``alpha`` and ``alpha_deg``), or an unknown unit suffix.
    """
    path = Path(path)
    head, headers, body = read_rows(path)
    numbers = [head] + [n for n, _ in body]
    rows = [headers] + [r for _, r in body]
    names, factors, units = [], [], {}
    for h in headers:
        name, unit = split_unit(h)
        if name in units:
            raise CamberError(f"{path}:{head}: column '{name}' given twice ('{h}')")
        factors.append(1.0 if unit is None else 0.01 if unit == "pct" else
                       conversion_factor(unit, where=f"{path}:{head}: column '{h}'"))
        names.append(name)
        units[name] = unit
    missing = [r for r in required if r not in units]
    if missing:
        raise CamberError(f"{path}:{head}: missing column{'s' if len(missing) > 1 else ''} "
                          f"{', '.join(repr(m) for m in missing)}; found: {', '.join(headers)}")
    data, kept, dropped = [], [], []
    for lineno, row in zip(numbers[1:], rows[1:]):
        if not row or all(not c.strip() for c in row):
            continue
        try:
            if len(row) != len(headers):
                raise ValueError
            vals = [float(v) * f for v, f in zip(row, factors)]
            if not all(math.isfinite(v) for v in vals):
                raise ValueError
        except ValueError:
            dropped.append(lineno)
            continue
        data.append(vals)
        kept.append(lineno)
    arr = np.array(data, float).reshape(len(data), len(headers))
    columns = {n: arr[:, i] for i, n in enumerate(names)}
    if not kept:
        raise CamberError(f"{path}: no usable rows ({len(dropped)} with missing or non-numeric values)")
    return Table(columns, units, np.array(kept), dropped, path)


def write_table(path: str | Path, columns: Mapping[str, Iterable[float]], force: bool = False) -> None:
    """Write SI columns as CSV (bare names), atomically; refuses to overwrite without ``force``."""
    names = list(columns)
    cols = np.column_stack([np.asarray(columns[n], float).ravel() for n in names])
    with atomic_write(path, "w", force=force) as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for row in cols:
            w.writerow([repr(float(v)) for v in row])
