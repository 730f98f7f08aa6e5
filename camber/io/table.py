"""CSV tables with named columns and unit suffixes, read into SI arrays.

A column named ``alpha_deg`` holds ``alpha`` in degrees, ``Fz_lbf`` holds ``Fz`` in pound-force,
``p_psi`` pressure in psi, ``vx_kmh`` speed in km/h; a bare name (``alpha``, ``Fz``) is SI.

Suffix grammar
--------------
The suffix is the text after the last underscore when it is a unit atom of
:mod:`camber.symbolic.units` (``deg``, ``lbf``, ``kPa``, ``ms`` ...) or one of the aliases ``kmh`` /
``kph`` (km/h), ``mps`` (m/s), ``Nm`` (N*m) and ``pct`` (percent, read as a fraction, e.g.
``kappa_pct``).  A compound unit is written with ``_per_``: ``rate_N_per_mm``,
``camber_gain_deg_per_m``, ``vx_m_per_s``.  Otherwise the whole header is the name (``z_road`` is
the SI column ``z_road``).  The unit table is camber's one table: **``ms`` is the millisecond**
(``t_ms``); metres per second are ``mps`` or ``m_per_s``.  A one-letter suffix (``s m g h N J W``)
is a unit only on the columns of :data:`QUANTITIES` (``t_s``, ``Fz_N``): ``z_s`` is the column
``z_s``, not ``z`` in seconds.

Dimension check
---------------
Columns whose name says what they hold (:data:`QUANTITIES`: ``Fx Fy Fz`` forces, ``Mx My Mz``
moments, ``alpha gamma delta`` angles, ``kappa`` a slip ratio, ``vx vy v`` speeds, ``p``
pressure, ``t`` time, ``phit`` turn slip [1/m], also with a wheel or other tag after an underscore
such as ``Fz_FL``) must carry a suffix of that dimension: ``Fz_min`` (minutes) or ``Fz_kPa`` is an
error naming the file, line, column and the dimension expected, never a silent factor of 60 or
1000.  Other names accept any unit.

Lines starting with ``#`` are comments.  Rows with a missing or non-numeric value are reported by
count and first line numbers and left out, never silently used.  Files are decoded as UTF-8 (a
byte-order mark is allowed).  When every row is good the numbers are parsed by NumPy in one go;
only a file with bad rows goes through the row-by-row reader that finds them.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np

from camber.codegen.files import write_csv
from camber.symbolic.errors import CamberError
from camber.symbolic.units import QUANTITY_NAMES, conversion_factor, dimension, known_units

__all__ = ["Table", "read_table", "read_rows", "write_table", "split_unit", "QUANTITIES", "quantity_of",
           "check_unit"]

_ALIASES = {"kmh": "km/h", "kph": "km/h", "mps": "m/s", "Nm": "N*m"}
#: suffixes besides the unit atoms (``pct``: percent, for dimensionless columns only)
ALIAS_SUFFIXES = ("kmh", "kph", "mps", "Nm", "pct")

#: Canonical SI unit (see :func:`camber.symbolic.units.dimension`) of the columns whose name says
#: what they hold; a column ``<name>`` or ``<name>_<tag>`` (``Fz_FL``) must be given in a unit of it.
QUANTITIES: dict[str, str] = {
    **dict.fromkeys(("Fx", "Fy", "Fz", "Fx0", "Fy0"), "N"),
    **dict.fromkeys(("Mx", "My", "Mz", "Mz0"), "N*m"),
    **dict.fromkeys(("alpha", "gamma", "delta"), "rad"),
    "kappa": "",
    **dict.fromkeys(("vx", "vy", "vz", "v"), "m/s"),
    "p": "Pa",
    "t": "s",
    "phit": "1/m",
}


def quantity_of(name: str) -> str | None:
    """SI unit a column called *name* must hold (``'Fz'``, ``'Fz_FL'`` -> ``'N'``), or None if any.

    Parameters
    ----------
    name : str
        The bare column name (without unit suffix).

    Returns
    -------
    str or None
        A key of :data:`QUANTITIES`' values, or None for a name that does not say.
    """
    if name in QUANTITIES:
        return QUANTITIES[name]
    first = name.split("_", 1)[0]
    return QUANTITIES.get(first) if first != name else None


def _describe(si: str) -> str:
    word = QUANTITY_NAMES.get(si)
    if si == "":
        return "dimensionless"
    return f"{word} ({si})" if word else si


def _accepted(si: str) -> list[str]:
    if si == "":
        return ["pct"]
    out = [a for a in known_units() if dimension(a) == si]
    out += [a for a, u in _ALIASES.items() if dimension(u) == si]
    return out


def check_unit(name: str, unit: str | None, where: str) -> None:
    """Raise if the unit of column *name* has the wrong dimension for what the name says.

    Parameters
    ----------
    name : str
        Bare column name (``'Fz'``).
    unit : str or None
        The unit from its suffix (``'min'``), None for a bare (SI) column, ``'pct'`` for percent.
    where : str
        Prefix of the message (``"<file>:<line>: column 'Fz_min'"``).

    Raises
    ------
    CamberError
        ``"<file>:1: column 'Fz_min': 'min' is a time (s), but Fz is a force (N); accepted
        suffixes: N, kN, lbf, ..."``.
    """
    si = quantity_of(name)
    if unit is None or si is None:
        return
    got = "" if unit == "pct" else dimension(unit)
    if got == si and not (unit == "pct" and si != ""):
        return
    what = "percent" if unit == "pct" else f"'{unit}' is {_article(_describe(got))}"
    hint = ""
    if unit == "ms" and si == "m/s":
        hint = " ('ms' is the millisecond; write m/s as '_mps' or '_m_per_s')"
    raise CamberError(f"{where}: {what}, but {name} is {_article(_describe(si))}{hint}; accepted suffixes: "
                      f"{', '.join(_accepted(si))} (or the bare name, SI); rename the column if "
                      "the suffix is not a unit")


def _article(text: str) -> str:
    if text == "dimensionless":
        return text
    return ("an " if text[0] in "aeiou" else "a ") + text


def split_unit(header: str) -> tuple[str, str | None]:
    """Bare name and unit of a column header.

    ``'alpha_deg'`` -> ``('alpha', 'deg')``; ``'rate_N_per_mm'`` -> ``('rate', 'N/mm')``;
    ``'Fz'`` -> ``('Fz', None)``; ``'t_s'`` -> ``('t', 's')`` but ``'z_s'`` -> ``('z_s', None)``: a
    one-letter suffix (``s m g h N J W``) is a unit only on a column whose name says what it holds
    (:data:`QUANTITIES`), so state names such as ``z_s`` (sprung-mass height) keep their name.

    Parameters
    ----------
    header : str

    Returns
    -------
    (str, str or None)
        The bare name and the unit string (None: SI; ``'pct'``: percent).
    """
    head, sep, den = header.strip().rpartition("_per_")
    if sep and den in known_units():
        name, sep2, num = head.rpartition("_")
        if sep2 and name and num in known_units():
            return name, f"{num}/{den}"
    name, sep, suffix = header.strip().rpartition("_")
    if sep and name:
        unit = _ALIASES.get(suffix, suffix)
        if unit in known_units() or suffix in _ALIASES or suffix == "pct":
            if len(suffix) == 1 and quantity_of(name) is None:
                return header.strip(), None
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


def _read_lines(path: Path) -> list[tuple[int, str]]:
    """``(line number, text)`` of the non-comment lines of a UTF-8 text file."""
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise CamberError(f"{path}: cannot read: {exc}") from None
    return [(i, line) for i, line in enumerate(text.splitlines(), start=1) if not line.lstrip().startswith("#")]


def _header(path: Path, numbered: list[tuple[int, str]]) -> tuple[int, list[str]]:
    if not numbered:
        raise CamberError(f"{path}: no header row")
    headers = next(csv.reader([numbered[0][1]]))
    if not any(h.strip() for h in headers):
        raise CamberError(f"{path}: no header row")
    return numbered[0][0], headers


def read_rows(path: str | Path) -> tuple[int, list[str], list[tuple[int, list[str]]]]:
    """Header line number, headers and data rows ``(line number, cells)`` of a CSV file, ``#``
    comment lines skipped (what :func:`read_table` parses).

    Parameters
    ----------
    path : str or Path
        A UTF-8 CSV file.

    Returns
    -------
    header_line : int
    headers : list of str
    rows : list of (int, list of str)

    Raises
    ------
    CamberError
        The file cannot be read or has no header row.
    """
    path = Path(path)
    numbered = _read_lines(path)
    head, headers = _header(path, numbered)
    rows = list(csv.reader([line for _, line in numbered[1:]]))
    return head, headers, [(n, r) for (n, _), r in zip(numbered[1:], rows)]


def _columns(path: Path, head: int, headers: Sequence[str], required: Sequence[str]):
    names, factors, units = [], [], {}
    for h in headers:
        name, unit = split_unit(h)
        if name in units:
            raise CamberError(f"{path}:{head}: column '{name}' given twice ('{h}')")
        where = f"{path}:{head}: column '{h}'"
        factors.append(1.0 if unit is None else 0.01 if unit == "pct" else conversion_factor(unit, where=where))
        check_unit(name, unit, where)
        names.append(name)
        units[name] = unit
    missing = [r for r in required if r not in units]
    if missing:
        raise CamberError(f"{path}:{head}: missing column{'s' if len(missing) > 1 else ''} "
                          f"{', '.join(repr(m) for m in missing)}; found: {', '.join(headers)}")
    return names, np.array(factors, float), units


_BLOCK = 4096   # rows per NumPy parse in the fallback (a bad row costs a row-by-row pass over its block only)


def _numpy_rows(texts: list[str], ncol: int) -> np.ndarray | None:
    """The rows parsed by NumPy's C reader, or None unless every row has ``ncol`` finite numbers."""
    try:
        arr = np.loadtxt(texts, delimiter=",", ndmin=2, comments=None, dtype=float)
    except ValueError:
        return None
    if arr.shape != (len(texts), ncol) or not np.isfinite(arr).all():
        return None
    return arr


def _csv_rows(lines: list[tuple[int, str]], ncol: int):
    """Row by row with the csv module: good rows, their line numbers, and the bad rows' lines."""
    data, kept, dropped = [], [], []
    for (lineno, _), row in zip(lines, csv.reader([t for _, t in lines])):
        if not row or all(not c.strip() for c in row):
            continue
        try:
            if len(row) != ncol:
                raise ValueError
            vals = [float(v) for v in row]
            if not all(math.isfinite(v) for v in vals):
                raise ValueError
        except ValueError:
            dropped.append(lineno)
            continue
        data.append(vals)
        kept.append(lineno)
    return np.array(data, float).reshape(len(data), ncol), kept, dropped


def _parse(body: list[tuple[int, str]], ncol: int) -> tuple[np.ndarray, np.ndarray, list]:
    """(values, kept line numbers, dropped line numbers) of the data lines.

    Fast path: one NumPy parse of every non-blank line.  If that fails (a bad row somewhere), the
    lines are parsed in blocks of :data:`_BLOCK` by NumPy, and only a block that fails goes through
    the row-by-row reader, which finds and reports its bad rows.
    """
    lines = [(n, t) for n, t in body if t.strip()]
    if not lines:
        return np.zeros((0, ncol)), np.zeros(0, int), []
    arr = _numpy_rows([t for _, t in lines], ncol)
    if arr is not None:
        return arr, np.fromiter((n for n, _ in lines), int, len(lines)), []
    parts, kept, dropped = [], [], []
    for start in range(0, len(lines), _BLOCK):
        block = lines[start:start + _BLOCK]
        arr = _numpy_rows([t for _, t in block], ncol)
        if arr is not None:
            parts.append(arr)
            kept += [n for n, _ in block]
        else:
            a, k, d = _csv_rows(block, ncol)
            parts.append(a)
            kept += k
            dropped += d
    return np.vstack(parts), np.array(kept, int), dropped


def _table(path: Path, numbered: list[tuple[int, str]], required: Sequence[str]) -> Table:
    head, headers = _header(path, numbered)
    names, factors, units = _columns(path, head, headers, required)
    arr, kept, dropped = _parse(numbered[1:], len(headers))
    if np.any(factors != 1.0):
        arr = arr * factors
    if not len(kept):
        raise CamberError(f"{path}: no usable rows ({len(dropped)} with missing or non-numeric values)")
    columns = {n: np.ascontiguousarray(arr[:, i]) for i, n in enumerate(names)}
    return Table(columns, units, kept, dropped, path)


def read_table(path: str | Path, required: Sequence[str] = (), optional: Sequence[str] = ()) -> Table:
    """Read a CSV file into SI columns.

    Parameters
    ----------
    path : str or Path
        A UTF-8 CSV file; ``#`` lines are comments; the first other line is the header.
    required : sequence of str
        Bare column names that must be present (any unit suffix).
    optional : sequence of str
        Further names to read if present; other columns are read too.

    Returns
    -------
    Table
        SI columns by bare name, the unit each was given in, the line numbers kept and dropped.

    Raises
    ------
    CamberError
        Missing file, no header, a required column missing (the message lists the columns found),
        a column given twice (e.g. ``alpha`` and ``alpha_deg``), an unknown unit suffix, a suffix
        of the wrong dimension for the column (``Fz_min``, ``vx_ms``), or no usable row.
    """
    path = Path(path)
    return _table(path, _read_lines(path), required)


def write_table(path: str | Path, columns: Mapping[str, Iterable[float]], force: bool = False) -> None:
    """Write SI columns as CSV (bare names), atomically; refuses to overwrite without ``force``.

    Parameters
    ----------
    path : str or Path
    columns : mapping of str to array_like
        Column name -> values (SI); written with full precision, so :func:`read_table` reads back
        the same numbers.
    force : bool
        Replace an existing file.

    Raises
    ------
    CamberError
        If ``path`` exists and ``force`` is false.
    """
    names = list(columns)
    cols = np.column_stack([np.asarray(columns[n], float).ravel() for n in names])
    write_csv(path, names, cols, force=force)
