"""Tyre test data as :class:`~camber.ocp.fitting.data.TyreData`: CSV files, rig logs, synthetic and
bundled data.

Everything returned is SI and in TNO MF-Tyre ISO-W axes and signs (see
:mod:`camber.symbolic.tyres.base`): ``Fz`` [N] positive load, ``kappa`` [-] positive when driving,
``alpha`` [rad] positive when the contact centre slides to the left (so a normal tyre gives
negative ``Fy``), ``gamma`` [rad], ``vx`` [m/s], ``p`` [Pa], ``phit`` [1/m]; forces [N] and moments
[N m].

* :func:`read_tyre_data` reads a CSV file with the standard column names (any unit suffix that
  :mod:`camber.io.table` understands) and reports every row it leaves out; by suffix it also reads
  TYDEX ``.tdx`` files (:mod:`camber.io.tydex`) and FSAE TTC ``.dat``/``.mat`` files in SAE axes
  (:mod:`camber.io.ttc`), and it reads a pandas DataFrame with CSV column names through the CSV path.
* :func:`checked_data` applies the same range checks to the columns of any reader;
  :func:`source_unit_factor` converts the unit spellings of rig files (``N-m``, ``kph``, ``lb`` ...).
* :func:`split_sweeps` bins a continuously recorded rig log (as consortia such as the FSAE TTC
  publish) by load, camber, pressure and speed, and drops the transitions.
* :func:`synthetic_data` generates data from a .tir model, with noise, for tests, the demo and
  benchmarks.
* :func:`maalej1988_data` is the bundled Maalej (1988) Appendix A data, converted to ISO-W.
* :func:`write_tyre_data` writes a CSV that :func:`read_tyre_data` reads back exactly.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from camber.codegen.files import write_csv
from camber.io.table import ALIAS_SUFFIXES, _header, _read_lines, _table, read_table, split_unit
from camber.ocp.fitting.data import CHANNELS, INPUTS, TyreData
from camber.symbolic.errors import CamberError, one_of
from camber.symbolic.units import conversion_factor, dimension, known_units

from camber.io.tyre_checks import SI_UNIT, checked_data, source_unit_factor

__all__ = ["read_tyre_data", "write_tyre_data", "checked_data", "source_unit_factor", "accepted_suffixes", "Sweep", "SweepList", "split_sweeps",
           "bin_table", "synthetic_data", "maalej1988_data", "doubtful_mask", "DOUBTFUL_PREFIX"]

#: inputs every file must have
REQUIRED = ("Fz", "kappa", "alpha")
#: suffixes :func:`camber.io.table.split_unit` knows besides the unit atoms
_ALIAS_SUFFIXES = ALIAS_SUFFIXES


def accepted_suffixes(name: str) -> list[str]:
    """Unit suffixes :func:`read_tyre_data` accepts for a standard column.

    Parameters
    ----------
    name : str
        A standard input (``Fz``, ``kappa``, ``alpha``, ``gamma``, ``vx``, ``p``, ``phit``) or channel
        (``Fx``, ``Fy``, ``Mx``, ``My``, ``Mz``).

    Returns
    -------
    list of str
        E.g. ``['N', 'kN', 'lbf']`` for ``Fz``; ``['N', 'kN', 'lbf']`` for ``Fy``; ``['J', 'Nm']`` for
        ``Mz``; ``['pct']`` for ``kappa``; ``['rad', 'deg', 'rev']`` for angles; ``[]`` for ``phit``
        (1/m, bare name only).  A bare name is always SI.
    """
    if name not in SI_UNIT:
        raise one_of("tyre data column", name, list(SI_UNIT), sort=False)
    out = []
    for suffix in tuple(known_units()) + _ALIAS_SUFFIXES:
        base, unit = split_unit(f"{name}_{suffix}")
        if base != name:
            continue
        if unit in (None, "pct"):   # 'pct' (percent): only for the dimensionless slip
            if SI_UNIT[name] == "":
                out.append(suffix)
        elif dimension(unit) == SI_UNIT[name]:
            out.append(suffix)
    return out


def _check_headers(path: Path, head: int, headers: list[str]) -> dict[str, str]:
    """Map standard names to their headers; raise on a standard name with a unit suffix that is
    unknown or of the wrong kind (``alpha_degs``, ``Fz_deg``, ``Mz_lbf*ft``)."""
    found = {}
    for h in headers:
        name, unit = split_unit(h)
        suffix = h.rpartition("_")[2]
        base = h.rpartition("_")[0]
        if name not in SI_UNIT:
            if base in SI_UNIT:
                ok = accepted_suffixes(base)
                raise CamberError(f"{path}:{head}: column '{h}': unknown unit suffix '{suffix}' for {base}; "
                                  f"accepted: {', '.join(ok) if ok else f'none (give {base} in SI, bare name)'}")
            continue
        if name != h and suffix not in accepted_suffixes(name):
            what = "percent" if unit in (None, "pct") else f"'{unit}' ({dimension(unit) or 'dimensionless'})"
            raise CamberError(f"{path}:{head}: column '{h}': {what} is not a unit of {name} "
                              f"({SI_UNIT[name] or 'dimensionless'}); accepted suffixes: "
                              f"{', '.join(accepted_suffixes(name)) or 'none (bare name, SI)'}")
        found[name] = h
    return found


def _empty_columns(head: int, headers: list[str], numbered: list[tuple[int, str]]) -> list[str]:
    """Headers of the columns without a single finite number."""
    good = [False] * len(headers)
    for row in csv.reader([t for _, t in numbered[1:]]):
        for j, cell in enumerate(row[:len(headers)]):
            if not good[j]:
                try:
                    good[j] = math.isfinite(float(cell))
                except ValueError:
                    pass
        if all(good):
            break
    return [h for h, g in zip(headers, good) if not g]


def read_tyre_data(path, *, channels: Iterable[str] | None = None) -> TyreData:
    """Read measured tyre data from a CSV, TYDEX or FSAE TTC file, or a pandas DataFrame.

    The reader is chosen by the file's suffix: ``.tdx`` is a TYDEX measurement file
    (:func:`camber.io.tydex.read_tydex`), ``.dat`` and ``.mat`` are FSAE Tire Test Consortium files
    in SAE axes (:func:`camber.io.ttc.read_ttc`, converted to ISO-W), anything else is CSV as
    described below.  A :class:`pandas.DataFrame` whose columns follow the CSV naming is read
    through the CSV path itself (the frame is rendered as CSV text with round-trip precision, so the
    result equals that of the same table saved as CSV): line numbers are then the row position
    plus 2, as in the CSV file with its header line.

    Columns are named after the standard quantities, bare (SI) or with a unit suffix (the text after
    the last underscore, converted by :mod:`camber.io.table`):

    Columns are named after the standard quantities, bare (SI) or with a unit suffix (the text after
    the last underscore, converted by :mod:`camber.io.table`):

    ============  ========  ============================================================
    column        SI unit   accepted suffixes (see :func:`accepted_suffixes`)
    ============  ========  ============================================================
    ``Fz``        N         ``_N``, ``_kN``, ``_lbf``                 (required)
    ``kappa``     -         ``_pct`` (percent)                        (required)
    ``alpha``     rad       ``_rad``, ``_deg``, ``_rev``              (required)
    ``gamma``     rad       ``_rad``, ``_deg``, ``_rev``
    ``vx``        m/s       ``_mph``, ``_kmh``, ``_kph``, ``_ms``, ``_mps``
    ``p``         Pa        ``_Pa``, ``_kPa``, ``_MPa``, ``_bar``, ``_psi``
    ``phit``      1/m       (bare name only)
    ``Fx Fy``     N         ``_N``, ``_kN``, ``_lbf``
    ``Mx My Mz``  N m       ``_Nm``, ``_J``
    ============  ========  ============================================================

    Suffixes are single unit atoms, so a moment in lbf*ft or lbf*in must be converted before
    (``Mz_lbf*ft`` is rejected).  Only these names are read: source-specific names such as the
    SAE slip ratio (``SR``, ``s``), ``SA``, ``FZ`` or ``IA`` are not recognised in a CSV file (an
    FSAE TTC ``.dat``/``.mat`` file is converted by :func:`camber.io.ttc.read_ttc`); rename the columns
    and convert SAE signs first (``kappa = -s``, ``alpha = -alpha_SAE``, ``Fy = -Fy_SAE``,
    ``Mz = -Mz_SAE``, ``My = -My_SAE``).  Other columns are ignored (listed in ``notes``) but must
    still be numeric, because the table reader checks every cell of a row.

    Parameters
    ----------
    path : str, Path or pandas.DataFrame
        The file (``.csv``: lines starting with ``#`` are comments; ``.tdx``; ``.dat``; ``.mat``),
        or a DataFrame with CSV column names.
    channels : iterable of str, optional
        Measured channels to read (among Fx, Fy, Mx, My, Mz); default every one present.

    Returns
    -------
    TyreData
        Inputs and outputs in SI, ISO-W; ``lines`` the file line number of each point; ``notes``
        the reports on left-out rows and ignored columns.

    Raises
    ------
    CamberError
        One line naming the file (and the header line and column where relevant): missing file, no
        header, a missing required column (the message lists those found), a column given twice, an
        unknown or unsuitable unit suffix, a column without any numeric value, a requested channel
        missing, no measured channel, or no row left.

    Notes
    -----
    Rows are left out, and reported by count and first line numbers in ``notes``:

    * with a missing, non-numeric or non-finite value in any column (by
      :func:`camber.io.table.read_table`);
    * out of range: ``Fz < 0``, ``kappa < -1`` or ``kappa > 10``, ``|alpha| > pi/2``,
      ``|gamma| > pi/4``, ``p <= 0``.  Message: ``"<file>: left out N row(s) out of range
      (Fz < 0 at lines 5, 9; |alpha| > 90 deg at line 12)"``.
    """
    if _is_frame(path):
        return _read_csv_lines("DataFrame", _frame_lines(path), channels)
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".tdx":
        from camber.io.tydex import read_tydex
        return read_tydex(path, channels=channels)
    if suffix in (".dat", ".mat"):
        from camber.io.ttc import read_ttc
        return read_ttc(path, channels=channels)
    return _read_csv_lines(path, _read_lines(path), channels)   # the file is read and parsed once


def _is_frame(obj) -> bool:
    """True for a pandas DataFrame (checked without importing pandas)."""
    return type(obj).__module__.split(".")[0] == "pandas" and hasattr(obj, "columns") and hasattr(obj, "to_csv")


def _frame_lines(frame) -> list[tuple[int, str]]:
    """The DataFrame as numbered CSV lines (header line 1), numbers with round-trip precision."""
    import io

    if frame.columns.duplicated().any():
        dup = [str(c) for c in frame.columns[frame.columns.duplicated()]]
        raise CamberError(f"DataFrame: column(s) {', '.join(dup)} given twice")
    buf = io.StringIO()
    frame.to_csv(buf, index=False, lineterminator="\n")   # float repr: exact round trip
    return list(enumerate(buf.getvalue().splitlines(), start=1))


def _read_csv_lines(path, numbered: list[tuple[int, str]], channels: Iterable[str] | None) -> TyreData:
    """:func:`read_tyre_data` on the numbered non-comment lines of a CSV text."""
    head, headers = _header(path, numbered)
    headers = [h.strip() for h in headers]
    found = _check_headers(path, head, headers)
    wanted = list(CHANNELS)
    if channels is not None:
        wanted = list(channels)
        for c in wanted:
            if c not in CHANNELS:
                raise one_of("channel", c, CHANNELS, context=str(path), sort=False)
        absent = [c for c in wanted if c not in found]
        if absent:
            raise CamberError(f"{path}:{head}: requested channel{'s' if len(absent) > 1 else ''} "
                              f"{', '.join(absent)} not found; found: {', '.join(headers)}")
    if any(r not in found for r in REQUIRED):
        _table(path, numbered[:1], REQUIRED)  # raises table.py's "missing column ...; found: ..."
    present = [c for c in CHANNELS if c in found and c in wanted]
    if not present:
        raise CamberError(f"{path}: no measured channel ({', '.join(CHANNELS)}); found: {', '.join(headers)}")
    try:
        table = _table(path, numbered, REQUIRED)
    except CamberError:
        empty = _empty_columns(head, headers, numbered)
        if empty:
            hint = "" if all(split_unit(e)[0] in found for e in empty) else "; every column must be numeric"
            raise CamberError(f"{path}:{head}: column{'s' if len(empty) > 1 else ''} "
                              f"{', '.join(repr(e) for e in empty)} ha{'ve' if len(empty) > 1 else 's'} "
                              f"no numeric value{hint}") from None
        raise
    notes = [table.report()] if table.report() else []
    ignored = [h for h in headers if split_unit(h)[0] not in found or split_unit(h)[0] in set(CHANNELS) - set(present)]
    if ignored:
        notes.append(f"{path}: ignored column(s) {', '.join(ignored)}")
    inputs = {k: table[k].copy() for k in INPUTS if k in found}
    outputs = {c: table[c].copy() for c in present}
    return checked_data(path, inputs, outputs, np.asarray(table.lines), notes)


def write_tyre_data(path: str | Path, data: TyreData, force: bool = False) -> Path:
    """Write tyre data as CSV (SI, bare column names), atomically.

    Columns: the inputs present in :data:`INPUTS` order, then the channels in :data:`CHANNELS`
    order; values with full double precision (``repr``), so :func:`read_tyre_data` reads back the
    same numbers.  ``data.source`` and ``data.notes`` become ``#`` comment lines at the top.

    Parameters
    ----------
    path : str or Path
    data : TyreData
    force : bool
        Replace an existing file.

    Returns
    -------
    Path

    Raises
    ------
    CamberError
        If ``path`` exists and ``force`` is false.
    """
    path = Path(path)
    names = [k for k in INPUTS if k in data.inputs] + [c for c in CHANNELS if c in data.outputs]
    cols = [data.inputs[k] if k in data.inputs else data.outputs[k] for k in names]
    comments = ["tyre data (camber.io.tyre_data): SI units, TNO ISO-W axes and signs"]
    comments += ([f"source: {data.source}"] if data.source else []) + [f"note: {n}" for n in data.notes]
    rows = np.column_stack([np.asarray(c, float) for c in cols]) if cols else np.zeros((0, 0))
    write_csv(path, names, rows, comments=comments, force=force)
    return path


# --- rig logs -------------------------------------------------------------------------------------
#: condition variables of :func:`split_sweeps`: name, summary label, unit shown, factor from SI
_CONDITIONS = (("Fz", "Fz", "N", 1.0, "{:.0f}"), ("gamma", "gamma", "deg", 180.0 / math.pi, "{:.1f}"),
               ("p", "p", "kPa", 1e-3, "{:.0f}"), ("vx", "vx", "m/s", 1.0, "{:.1f}"))


@dataclass
class Sweep:
    """The points of one test condition (one bin of load, camber, pressure and speed).

    Attributes
    ----------
    data : TyreData
        The points kept, in recording order.
    Fz : float
        Median load of the points kept [N].
    gamma, p, vx : float
        Median inclination [rad], pressure [Pa] and speed [m/s]; NaN if the data have no such column.
    n_kept : int
        Number of points kept.
    n_dropped : int
        Points within this bin's tolerances that were left out: transitions at the ends of a stretch
        in the bin, stretches shorter than ``min_points``, and slip segments shorter than
        ``min_points`` (at jumps).
    segment : numpy.ndarray of int
        Number of the steady sweep each kept point belongs to (0, 1, ...): a new sweep starts where
        the slip sweep reverses or jumps, or where the bin is entered again.
    """

    data: TyreData
    Fz: float
    gamma: float
    p: float
    vx: float
    n_kept: int
    n_dropped: int
    segment: np.ndarray = field(default_factory=lambda: np.zeros(0, int), repr=False)

    @property
    def n_segments(self) -> int:
        """Number of steady sweeps."""
        return int(self.segment.max()) + 1 if self.segment.size else 0

    def summary(self) -> str:
        """``'Fz 4000 N, gamma 0.0 deg, p 83 kPa, vx 11.1 m/s: 812 points kept, 37 dropped'``
        (quantities the data do not have are left out)."""
        parts = []
        for name, label, unit, factor, fmt in _CONDITIONS:
            value = getattr(self, name)
            if not math.isnan(value):
                text = fmt.format(value * factor)
                parts.append(f"{label} {fmt.format(0.0) if float(text) == 0 else text} {unit}")
        return f"{', '.join(parts)}: {self.n_kept} points kept, {self.n_dropped} dropped"


class SweepList(list):
    """The result of :func:`split_sweeps`: a list of :class:`Sweep`, plus

    Attributes
    ----------
    n_between : int
        Points whose load, camber, pressure or speed lies between the bins (left out).
    n_total : int
        Points in the data.
    source : str
    """

    def __init__(self, sweeps: Iterable[Sweep] = (), n_between: int = 0, n_total: int = 0, source: str = ""):
        super().__init__(sweeps)
        self.n_between = n_between
        self.n_total = n_total
        self.source = source

    def summary(self) -> str:
        """The table of :func:`bin_table`."""
        return bin_table(self)


def _default_step(name: str, v: np.ndarray) -> float:
    """Smallest spacing between test conditions assumed when none is given (SI)."""
    if name == "Fz":
        return max(0.1 * float(np.median(np.abs(v))), 100.0)      # 10 % of the typical load, >= 100 N
    if name == "gamma":
        return math.radians(1.0)                                   # 1 deg
    if name == "p":
        return 10e3                                                # 10 kPa (1.45 psi)
    return max(0.1 * float(np.median(np.abs(v))), 1.0)             # vx: 10 %, >= 1 m/s


def _levels(v: np.ndarray, step: float, frac: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """Value bands ``(lo, hi)`` of the levels of ``v`` (conditions at least ``step`` apart).

    Histogram with bins ``step/4`` wide; a bin is dense if it holds at least ``frac`` times the
    fullest bin (transitions pass quickly and leave sparse bins); dense bins closer than ``step/2``
    form one level, whose band is its dense bins widened by one bin on each side.
    """
    w = step / 4.0
    k = np.floor(v / w).astype(np.int64)
    k0 = int(k.min())
    counts = np.bincount(k - k0)
    dense = np.flatnonzero(counts >= max(frac * counts.max(), 1.0))
    groups = np.split(dense, np.flatnonzero(np.diff(dense) > 2) + 1)
    lo = np.array([(g[0] + k0 - 1) * w for g in groups])
    hi = np.array([(g[-1] + k0 + 2) * w for g in groups])
    return lo, hi


def _runs(code: np.ndarray) -> list[tuple[int, int]]:
    """``[(start, stop), ...]`` of the maximal stretches of equal, non-negative ``code``."""
    if code.size == 0:
        return []
    edges = np.flatnonzero(np.diff(code) != 0) + 1
    starts = np.r_[0, edges]
    stops = np.r_[edges, code.size]
    return [(int(a), int(b)) for a, b in zip(starts, stops) if code[a] >= 0]


def _trim(values: list[np.ndarray], steps: list[float]) -> tuple[int, int]:
    """Leading and trailing points of a stretch still moving towards or away from its level: more
    than 4 robust standard deviations (1.4826 MAD, at least 0.1 % of the step) from the median."""
    n = values[0].size
    out = np.zeros(n, bool)
    for v, step in zip(values, steps):
        med = np.median(v)
        sigma = max(1.4826 * float(np.median(np.abs(v - med))), 1e-3 * step)
        out |= np.abs(v - med) > 4.0 * sigma
    a, b = 0, n
    while a < b and out[a]:
        a += 1
    while b > a and out[b - 1]:
        b -= 1
    return a, b


def _slip_segments(s: np.ndarray) -> list[tuple[int, int]]:
    """Split a slip history into monotonic sweeps at reversals and jumps.

    A reversal is a retreat of more than 5 % of the slip range (1st to 99th percentile) from the
    running extreme; the sweep ends at the extreme.  A jump is a step between consecutive points of
    more than 10 % of the range and more than 20 times the median step.
    """
    n = s.size
    if n < 3:
        return [(0, n)]
    lo, hi = np.percentile(s, [1.0, 99.0])
    span = float(hi - lo)
    if not span > 0.0:
        return [(0, n)]
    d = np.abs(np.diff(s))
    jump = max(0.1 * span, 20.0 * float(np.median(d)))
    h = 0.05 * span
    bounds = [0]
    direction, i_max, i_min = 0, 0, 0
    sv = s.tolist()
    dv = d.tolist()
    for i in range(1, n):
        if dv[i - 1] > jump:
            bounds.append(i)
            direction, i_max, i_min = 0, i, i
            continue
        x = sv[i]
        if x > sv[i_max]:
            i_max = i
        if x < sv[i_min]:
            i_min = i
        if direction >= 0 and sv[i_max] - x > h:
            if direction > 0:
                bounds.append(i_max + 1)
            direction = -1
            i_min = i_max + 1 + int(np.argmin(s[i_max + 1:i + 1]))
        elif direction <= 0 and x - sv[i_min] > h:
            if direction < 0:
                bounds.append(i_min + 1)
            direction = 1
            i_max = i_min + 1 + int(np.argmax(s[i_min + 1:i + 1]))
    bounds.append(n)
    return [(a, b) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]


def split_sweeps(data: TyreData, *, load_step: float | None = None, camber_step: float | None = None,
                 pressure_step: float | None = None, speed_step: float | None = None,
                 min_points: int = 10) -> SweepList:
    """Bin a continuously recorded rig log by test condition and keep the steady sweeps.

    Rig data are often published as time series: slip sweeps at one load, camber, pressure and
    speed, then a ramp to the next condition, and so on (FSAE TTC, for instance).  This function,
    for each condition variable present (``Fz``, ``gamma``, ``p``, ``vx``):

    1. finds the levels: a histogram of the values with bins ``step/4`` wide, in which a bin is
       *dense* if it holds at least 5 % of the fullest bin; runs of dense bins less than ``step/2``
       apart are one level, and its band is those bins widened by ``step/4`` on each side.  Ramps
       between conditions are quick and leave only sparse bins, so they do not make levels.
       Points outside every band lie *between bins* and are left out;
    2. assigns each point the bin of its levels, and takes the stretches of consecutive points in the
       same bin.  At each end of a stretch, points more than 4 robust standard deviations
       (1.4826 x MAD) from the stretch's median in any condition variable are still ramping and are
       left out; stretches shorter than ``min_points`` are left out;
    3. splits each stretch into steady sweeps of the slip (``alpha`` or ``kappa``, whichever spans
       more) where it reverses (retreats by more than 5 % of its range from the running extreme) or
       jumps (a step of more than 10 % of the range and 20 median steps); sweeps shorter than
       ``min_points`` are left out.

    Parameters
    ----------
    data : TyreData
        Points in recording order.
    load_step : float, optional
        Smallest spacing between test loads [N]; default 10 % of the median load, at least 100 N.
    camber_step : float, optional
        Smallest spacing between inclinations [rad]; default 1 deg.
    pressure_step : float, optional
        Smallest spacing between pressures [Pa]; default 10 kPa.
    speed_step : float, optional
        Smallest spacing between speeds [m/s]; default 10 % of the median speed, at least 1 m/s.
    min_points : int
        Fewest points of a kept stretch or sweep.

    Returns
    -------
    SweepList
        One :class:`Sweep` per bin with points kept, ordered by load, camber, pressure and speed;
        ``n_between`` counts the points left out between bins.  A condition visited twice is one
        bin (its stretches are separate sweeps).

    Raises
    ------
    CamberError
        If a step is not positive.
    """
    n = len(data)
    names, steps, values = [], [], []
    for (name, *_), step in zip(_CONDITIONS, (load_step, camber_step, pressure_step, speed_step)):
        if name not in data.inputs:
            continue
        if step is not None and not (np.isfinite(step) and step > 0):
            raise CamberError(f"split_sweeps: the {name} step must be positive, got {step}")
        v = data.inputs[name]
        names.append(name)
        steps.append(float(step) if step is not None else _default_step(name, v))
        values.append(v)
    if n == 0:
        return SweepList([], 0, 0, data.source)
    # 1. levels of each variable; level index per point (-1: between bins)
    index = []
    for v, step in zip(values, steps):
        lo, hi = _levels(v, step)
        j = np.searchsorted(lo, v, side="right") - 1
        ok = (j >= 0) & (v < hi[np.clip(j, 0, None)])
        index.append(np.where(ok, j, -1))
    index = np.array(index)
    between = (index < 0).any(axis=0)
    sizes = index.max(axis=1) + 1
    code = np.where(between, -1, np.ravel_multi_index(np.where(between, 0, index), np.maximum(sizes, 1)))
    # 2. stretches, trimmed; 3. slip sweeps
    kept = {}     # bin code -> list of index arrays (one per sweep)
    dropped = {}  # bin code -> count
    slip = [data.inputs["alpha"], data.inputs["kappa"]]
    for a, b in _runs(code):
        c = int(code[a])
        dropped.setdefault(c, 0)
        kept.setdefault(c, [])
        ta, tb = _trim([v[a:b] for v in values], steps)
        ta, tb = a + ta, a + tb
        if tb - ta < min_points:
            dropped[c] += b - a
            continue
        dropped[c] += (ta - a) + (b - tb)
        spans = [np.ptp(np.percentile(s[ta:tb], [1.0, 99.0])) for s in slip]
        s = slip[int(np.argmax(spans))][ta:tb]
        for sa, sb in _slip_segments(s):
            if sb - sa < min_points:
                dropped[c] += sb - sa
            else:
                kept[c].append(np.arange(ta + sa, ta + sb))
    sweeps = []
    n_between = int(between.sum())
    for c, parts in kept.items():
        if not parts:
            n_between += dropped[c]    # a bin never steady is no bin
            continue
        idx = np.concatenate(parts)
        seg = np.concatenate([np.full(len(p), i) for i, p in enumerate(parts)])
        mask = np.zeros(n, bool)
        mask[idx] = True
        sub = data.select(mask)
        med = {name: float(np.median(v[idx])) for name, v in zip(names, values)}
        sweep = Sweep(sub, med["Fz"], med.get("gamma", math.nan), med.get("p", math.nan), med.get("vx", math.nan),
                      int(idx.size), int(dropped[c]), seg)
        sub.notes.append(f"split_sweeps: {sweep.summary()}")
        sweeps.append((np.unravel_index(c, np.maximum(sizes, 1)), sweep))
    sweeps.sort(key=lambda item: tuple(int(i) for i in item[0]))   # by load level, then camber, ...
    return SweepList([sw for _, sw in sweeps], n_between, n, data.source)


def bin_table(sweeps: Sequence[Sweep]) -> str:
    """The summary table of :func:`split_sweeps`: one line per bin, then the totals.

    Returns
    -------
    str
        E.g.::

            Fz 4000 N, gamma 0.0 deg, p 83 kPa, vx 11.1 m/s: 812 points kept, 37 dropped
            ...
            total: 9 bins, 7308 points kept, 333 dropped, 120 between bins (of 7761)
    """
    lines = [s.summary() for s in sweeps]
    kept = sum(s.n_kept for s in sweeps)
    drop = sum(s.n_dropped for s in sweeps)
    total = f"total: {len(sweeps)} bin{'s' if len(sweeps) != 1 else ''}, {kept} points kept, {drop} dropped"
    if isinstance(sweeps, SweepList):
        total += f", {sweeps.n_between} between bins (of {sweeps.n_total})"
    return "\n".join(lines + [total])


# --- synthetic data -------------------------------------------------------------------------------
_MODES = ("fy0", "fx0", "combined", "all")


def synthetic_data(tir="mf61_example.tir", *, loads: Sequence[float] = (0.5, 1.0, 1.5),
                   cambers_deg: Sequence[float] = (0.0, 2.0, 4.0),
                   kappa: Sequence[float] = tuple(np.linspace(-0.25, 0.25, 41)),
                   alpha_deg: Sequence[float] = tuple(np.linspace(-12.0, 12.0, 41)),
                   noise: float = 0.01, seed: int = 0, mode: str = "fy0",
                   pressure: float | Sequence[float] | None = None) -> TyreData:
    """Tyre data generated from a Magic Formula .tir model, with Gaussian noise.

    Parameters
    ----------
    tir : str, Path or CompiledTyre
        A .tir file (bundled ones by name) or an already compiled tyre (:func:`camber.tyre`).
    loads : sequence of float
        Vertical loads as multiples of the file's FNOMIN [-].
    cambers_deg : sequence of float
        Inclination angles [deg].
    kappa : sequence of float
        Longitudinal slips of the longitudinal and combined sweeps [-].
    alpha_deg : sequence of float
        Slip angles of the lateral and combined sweeps [deg].
    noise : float
        Standard deviation of the noise added to each channel, as a fraction of that channel's
        largest magnitude in the generated set [-]; 0 gives the model's values exactly.
    seed : int
        Seed of :func:`numpy.random.default_rng`.
    mode : {'fy0', 'fx0', 'combined', 'all'}
        ``'fy0'``: lateral sweeps at kappa = 0; ``'fx0'``: longitudinal sweeps at alpha = 0;
        ``'combined'``: the full kappa x alpha grid; ``'all'``: the three one after another.
        Each for every load and camber (and pressure).
    pressure : float or sequence of float, optional
        Inflation pressure(s) [Pa]; default the file's nominal pressure.

    Returns
    -------
    TyreData
        Inputs Fz, kappa, alpha, gamma, vx (the file's LONGVL), p; channels Fx, Fy, Mx, My, Mz
        (SI, ISO-W); ``source`` says how it was made.
    """
    from camber.codegen.tyres import CompiledTyre
    from camber.tyres import tyre as compile_tir

    if mode not in _MODES:
        raise one_of("synthetic data mode", mode, _MODES, sort=False)
    if not (np.isfinite(noise) and noise >= 0):
        raise CamberError(f"synthetic_data: noise must be >= 0, got {noise}")
    model = tir if isinstance(tir, CompiledTyre) else compile_tir(tir)
    fnomin = float(model.model.parameters["FNOMIN"].value)
    pressures = [model.defaults["p"]] if pressure is None else list(np.atleast_1d(np.asarray(pressure, float)))
    fz = np.asarray(loads, float) * fnomin
    ga = np.radians(np.asarray(cambers_deg, float))
    ka = np.asarray(kappa, float)
    al = np.radians(np.asarray(alpha_deg, float))
    grids = {"fy0": (np.zeros(1), al), "fx0": (ka, np.zeros(1)), "combined": (ka, al)}
    parts = []
    for m in (("fy0", "fx0", "combined") if mode == "all" else (mode,)):
        k, a = grids[m]
        P, F, G, K, A = np.meshgrid(pressures, fz, ga, k, a, indexing="ij")
        parts.append((F.ravel(), K.ravel(), A.ravel(), G.ravel(), P.ravel()))
    F, K, A, G, P = (np.concatenate(x) for x in zip(*parts))
    vx = np.full(F.size, float(model.defaults["vx"]))
    exact = model.forces(F, K, A, G, vx, P, outputs=CHANNELS)
    rng = np.random.default_rng(seed)
    outputs = {}
    for c in CHANNELS:
        peak = float(np.max(np.abs(exact[c]))) if exact[c].size else 0.0
        outputs[c] = exact[c] + (rng.normal(0.0, noise * peak, exact[c].size) if noise > 0 else 0.0)
    name = model.name
    return TyreData({"Fz": F, "kappa": K, "alpha": A, "gamma": G, "vx": vx, "p": P}, outputs, None,
                    f"synthetic_data({name}, mode={mode}, noise={noise:g}, seed={seed})",
                    [f"synthetic: {F.size} points from {name}, loads {', '.join(f'{x:g}' for x in loads)} x FNOMIN "
                     f"({fnomin:g} N), cambers {', '.join(f'{x:g}' for x in cambers_deg)} deg, Gaussian noise "
                     f"{noise:g} x each channel's peak"])


# --- Maalej (1988) Appendix A ---------------------------------------------------------------------
#: first words of the note that lists the doubtful points' line numbers
DOUBTFUL_PREFIX = "doubtful lines:"
#: (alpha [deg], s [-]) of the values the README marks doubtful ('?'), per file
_MAALEJ_DOUBTFUL = {
    "fx_vs_slip": ((12, 0.05),),
    "fy_vs_slip": ((2, 1.0), (4, 0.0), (8, 0.0), (8, 0.025), (16, 0.0), (16, 0.3), (16, 0.4), (16, 0.7), (16, 0.9)),
}
_MAALEJ_NOTES = {
    "fx_vs_slip": ["Fx beyond s = 0.225 is unrecoverable from the OCR text",
                   "digits repaired (OCR): (0 deg, 0.075), (0, 0.15), (0, 0.2), (12, 0.05), (12, 0.15), (16, 0.075)"],
    "fy_vs_slip": ["the row labelled 8 deg may be 6 deg (OCR)",
                   "several 2 and 4 deg values were marked in the source as interpolated or extrapolated",
                   "digits repaired (OCR): (2, 1.0), (4, 0), (8, 0), (8, 0.025), (8, 0.2), (8, 0.275), (12, 0..0.075), "
                   "(16, 0), (16, 0.075), (16, 0.3), (16, 0.4), (16, 0.7), (16, 0.9)"],
}
_LBF = conversion_factor("lbf")


def maalej1988_data() -> dict[str, TyreData]:
    """The tyre test data of Maalej (1988), Appendix A (after Segel), bundled in
    ``camber/data/maalej1988``, in SI and ISO-W.

    Bias-ply tyre on dry asphalt: Fz = 800 lbf (3558.6 N), vx = 20 mph (8.94 m/s), p = 28 psi
    (193 kPa), gamma = 0.  The files hold ``alpha_deg``, the SAE slip ``s = 1 - r omega / v``
    (braking positive) and force magnitudes in lbf.  Conversions:

    * ``kappa = -s`` (ISO-W slip is negative in braking);
    * ``alpha`` = the slip angle as given, in rad;
    * ``Fx = -|Fx|``: the braking force points backwards;
    * ``Fy = -sign(alpha) |Fy|``: a positive slip angle gives a negative lateral force in ISO-W.
      The tables have magnitudes only, so this is the ISO-W form of a tyre assumed symmetric; the
      SAE reading (alpha_SAE = -alpha, Fy_SAE = -Fy) is its mirror image.

    Returns
    -------
    dict of TyreData
        ``'fx_vs_slip'``: 40 points, channel Fx (alpha 0, 8, 12, 16 deg; s 0 to 0.225);
        ``'fy_vs_slip'``: 100 points, channel Fy (alpha 2, 4, 8, 12, 16 deg; s 0 to 1).
        ``lines`` are the CSV line numbers.  ``notes`` carry the OCR caveats of the README and one
        entry ``'doubtful lines: 23, 24, ...'`` listing the values marked doubtful ('?'); see
        :func:`doubtful_mask` to weight them down in a fit.
    """
    out = {}
    folder = resources.files("camber.data").joinpath("maalej1988")
    for name, channel in (("fx_vs_slip", "Fx"), ("fy_vs_slip", "Fy")):
        with resources.as_file(folder.joinpath(f"{name}.csv")) as path:
            table = read_table(path, required=("alpha", "s", channel))
            source = str(path)
        alpha = table["alpha"]
        s = table["s"]
        n = len(table)
        force = np.abs(table[channel])
        if channel == "Fx":
            value = -force + 0.0
        else:
            value = -np.sign(alpha) * force + 0.0
        doubtful = [int(table.lines[i]) for i in range(n)
                    if any(math.isclose(math.degrees(alpha[i]), a, abs_tol=1e-9) and math.isclose(s[i], q, abs_tol=1e-9)
                           for a, q in _MAALEJ_DOUBTFUL[name])]
        notes = ([table.report()] if table.report() else []) + [
            "Maalej (1988) Appendix A (after Segel): bias-ply tyre, dry asphalt, 800 lbf, 20 mph, 28 psi; "
            "converted to ISO-W: kappa = -s, Fx = -|Fx|, Fy = -sign(alpha)|Fy|",
            *_MAALEJ_NOTES[name],
            f"{DOUBTFUL_PREFIX} {', '.join(map(str, doubtful))} "
            "(OCR values marked '?'; weight them down or leave them out)",
        ]
        inputs = {"Fz": np.full(n, 800.0 * _LBF), "kappa": -s + 0.0, "alpha": alpha, "gamma": np.zeros(n),
                  "vx": np.full(n, conversion_factor("mph") * 20.0), "p": np.full(n, conversion_factor("psi") * 28.0)}
        out[name] = TyreData(inputs, {channel: value}, np.asarray(table.lines), source, notes)
    return out


def doubtful_mask(data: TyreData) -> np.ndarray:
    """Boolean array, true at the points whose line numbers a ``'doubtful lines: ...'`` note lists.

    Parameters
    ----------
    data : TyreData
        E.g. ``maalej1988_data()['fy_vs_slip']`` or a selection of it.

    Returns
    -------
    numpy.ndarray of bool
        All false if no such note.
    """
    lines = set()
    for note in data.notes:
        if isinstance(note, str) and note.startswith(DOUBTFUL_PREFIX):
            lines |= {int(x) for x in re.findall(r"\d+", note[len(DOUBTFUL_PREFIX):].split("(")[0])}
    return np.isin(data.lines, sorted(lines))
