"""Checks and unit spellings shared by the tyre-data readers (CSV, TYDEX, FSAE TTC, DataFrames).

:func:`checked_data` applies :func:`camber.io.tyre_data.read_tyre_data`'s range checks to SI,
ISO-W columns from any reader; :func:`source_unit_factor` converts the unit spellings of rig
files (``N-m``, ``kph``, ``lb``, ``%`` ...) to SI.  A module of its own so the readers
(:mod:`camber.io.tyre_data`, :mod:`camber.io.tydex`, :mod:`camber.io.ttc`) import it without
importing each other.
"""

from __future__ import annotations

import math
import warnings
from typing import Sequence

import numpy as np

from camber.codegen.tyre_inputs import warn_inputs
from camber.ocp.fitting.data import TyreData
from camber.symbolic.errors import CamberError, CamberWarning
from camber.symbolic.units import conversion_factor, dimension, known_units

__all__ = ["SI_UNIT", "checked_data", "source_unit_factor"]

#: SI unit (canonical string of :func:`camber.symbolic.units.dimension`) of every standard column
SI_UNIT = {"Fz": "N", "kappa": "", "alpha": "rad", "gamma": "rad", "vx": "m/s", "p": "Pa", "phit": "1/m",
           "Fx": "N", "Fy": "N", "Mx": "N*m", "My": "N*m", "Mz": "N*m"}
_SAE_HINT = ("; most loads are negative: Fz is the load, positive in ISO-W/TYDEX, and data in SAE axes "
             "(z down) have Fz < 0: negate it (and convert the other signs)")
#: out-of-range rules of :func:`read_tyre_data`: (column, label, test that flags a bad value)
_RANGES = (
    ("Fz", "Fz < 0", lambda v: v < 0.0),
    ("kappa", "kappa outside [-1, 10]", lambda v: (v < -1.0) | (v > 10.0)),
    ("alpha", "|alpha| > 90 deg", lambda v: np.abs(v) > math.pi / 2),
    ("gamma", "|gamma| > 45 deg", lambda v: np.abs(v) > math.pi / 4),
    ("p", "p <= 0", lambda v: v <= 0.0),
)


def _first(lines: Sequence[int], n: int = 5) -> str:
    """``'5, 9, 12'`` or ``'5, 9, 12, 14, 20, ...'``."""
    lines = [int(x) for x in lines]
    return ", ".join(map(str, lines[:n])) + (", ..." if len(lines) > n else "")


def _at_lines(lines: Sequence[int]) -> str:
    return f"line{'s' if len(lines) > 1 else ''} {_first(lines)}"


# --- reading --------------------------------------------------------------------------------------
def checked_data(path, inputs: dict, outputs: dict, lines: np.ndarray, notes: list) -> TyreData:
    """The range checks of :func:`read_tyre_data`, applied to SI, ISO-W columns from any reader.

    Parameters
    ----------
    path : str or Path
        Source named in the notes and messages.
    inputs, outputs : dict of numpy.ndarray
        Standard inputs (SI) and channels (SI, ISO-W), all of the same length.
    lines : numpy.ndarray of int
        Source line (or row) number of each point.
    notes : list of str
        Notes so far; the reports on zero loads and out-of-range rows are appended.

    Returns
    -------
    TyreData
        The points in range (rows out of range are left out and reported in ``notes``).

    Raises
    ------
    CamberError
        If no row is in range (with the SAE hint when most loads are negative).
    """
    notes = list(notes)
    zero = inputs["Fz"] == 0.0      # kept, but the model carries nothing there: say so
    if zero.any():
        notes += warn_inputs(inputs["Fz"][zero], where=str(path), lines=lines[zero])
    sae = _SAE_HINT if (inputs["Fz"] < 0).sum() * 2 >= len(lines) else ""
    bad = np.zeros(len(lines), bool)
    reasons = []
    for name, label, test in _RANGES:
        if name in inputs:
            flag = test(inputs[name])
            if flag.any():
                reasons.append(f"{label} at {_at_lines(lines[flag])}")
                bad |= flag
    if bad.any():
        notes.append(f"{path}: left out {int(bad.sum())} row(s) out of range ({'; '.join(reasons)})")
        if bad.all():
            raise CamberError(f"{path}: no usable rows ({int(bad.sum())} out of range: {'; '.join(reasons)}){sae}")
        if sae:
            warnings.warn(CamberWarning(notes[-1] + sae), stacklevel=4)   # the caller of read_tyre_data
            notes[-1] += sae
        keep = ~bad
        inputs = {k: v[keep] for k, v in inputs.items()}
        outputs = {k: v[keep] for k, v in outputs.items()}
        lines = lines[keep]
    return TyreData(inputs, outputs, lines, str(path), notes)


#: spellings of units in rig files (TYDEX, FSAE TTC) -> camber's unit table (None: dimensionless)
_SOURCE_UNITS = {"-": None, "": None, "1": None, "none": None, "n/a": None, "%": "pct",
                 "Nm": "N*m", "N-m": "N*m", "N.m": "N*m", "kNm": "kN*m", "kN-m": "kN*m",
                 "kph": "km/h", "kmh": "km/h", "km/hr": "km/h", "lb": "lbf", "lbs": "lbf",
                 "ft-lb": "lbf*ft", "lb-ft": "lbf*ft", "ft*lb": "lbf*ft", "ft-lbf": "lbf*ft", "lbf-ft": "lbf*ft",
                 "in-lb": "lbf*in", "lb-in": "lbf*in", "in*lb": "lbf*in", "in-lbf": "lbf*in", "lbf-in": "lbf*in"}


def source_unit_factor(unit: str, name: str, where: str) -> float:
    """Factor from a rig file's unit to SI for the standard column ``name``.

    Parameters
    ----------
    unit : str
        The unit as a TYDEX or FSAE TTC file writes it: any unit of :mod:`camber.symbolic.units`
        (``deg``, ``kN``, ``kPa``, ``psi``, ``km/h``, ``mph`` ...) or the spellings ``-``/``none``
        (dimensionless), ``%`` (percent), ``Nm``/``N-m``, ``kph``, ``lb`` (pound-force), ``ft-lb``,
        ``in-lb``.
    name : str
        The standard input or channel the values become (``Fz``, ``alpha``, ``Mz`` ...).
    where : str
        Start of the message (``"<file>:<line>: channel 'SA'"``).

    Returns
    -------
    float
        SI value = factor x value in ``unit``.

    Raises
    ------
    CamberError
        One line naming ``where``: an unknown unit, or one of the wrong kind for ``name``.
    """
    text = unit.strip()
    canon = _SOURCE_UNITS.get(text, _SOURCE_UNITS.get(text.lower(), text)) if text not in known_units() else text
    want = SI_UNIT[name]
    if canon in ("lb", "lbs") and want == "N":   # rig files write pound-force as lb
        canon = "lbf"
    if canon is None or canon == "pct":
        if want != "":
            raise CamberError(f"{where}: unit '{unit}' is dimensionless, but {name} is in {want}")
        return 1.0 if canon is None else 0.01
    try:
        got = dimension(canon)
        factor = conversion_factor(canon)
    except CamberError:
        raise CamberError(f"{where}: unknown unit '{unit}' for {name} ({want or 'dimensionless'})") from None
    if got != want:
        raise CamberError(f"{where}: unit '{unit}' is {got or 'dimensionless'}, but {name} is "
                          f"{'in ' + want if want else 'dimensionless'}")
    return factor
