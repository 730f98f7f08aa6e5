"""Plausibility notes on tyre inputs given by the user (loads off the ground, impossible camber).

A Magic Formula tyre carries nothing when ``Fz <= 0``: its forces and moments are exactly zero
there.  That is right for a wheel lifted off the road, but a whole file of ``Fz <= 0`` almost always
means data in SAE axes (z down, so the load is negative) read as ISO-W / TYDEX (z up, load
positive).  :func:`input_notes` says so, with the count, instead of returning zeros silently; it
also flags inclination angles beyond 45 deg (``gamma_deg = 95``), which no tyre test reaches.

Used where forces are evaluated from user data: ``CompiledTyre.forces`` (the front door
``camber.tyre(...).forces``), ``camber tire eval``, and the fitting data readers.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from camber.symbolic.errors import CamberWarning

__all__ = ["input_notes", "warn_inputs", "GAMMA_LIMIT"]

#: largest plausible |inclination angle| [rad] (45 deg, the fitting data reader's range)
GAMMA_LIMIT = math.pi / 4


def input_notes(Fz, gamma=None, *, where: str = "", lines=None) -> list[str]:
    """One-line notes on implausible tyre inputs (empty list if none).

    Parameters
    ----------
    Fz : array_like
        Vertical loads [N], ISO-W (positive when the tyre is loaded).
    gamma : array_like, optional
        Inclination angles [rad].
    where : str
        Prefix naming the data (a file, ``"tyre 'mf61_example'"``).
    lines : array_like of int, optional
        File line number of each point, to name the first offending lines.

    Returns
    -------
    list of str
        E.g. ``"grid.csv: 12 of 12 rows have Fz <= 0 (off the ground): their forces and moments are
        zero; Fz is the load, positive in ISO-W/TYDEX; data in SAE axes (z down) have Fz < 0:
        negate it"``.
    """
    prefix = f"{where}: " if where else ""
    notes = []
    fz = np.atleast_1d(np.asarray(Fz, float)).ravel()
    n = fz.size

    def at(mask) -> str:
        if lines is None:
            return ""
        ln = np.atleast_1d(np.asarray(lines)).ravel()
        if ln.size != mask.size:
            return ""
        first = [str(int(v)) for v in ln[mask][:5]]
        return f" (line{'s' if mask.sum() > 1 else ''} {', '.join(first)}{', ...' if mask.sum() > 5 else ''})"

    off = ~(fz > 0)
    off &= ~np.isnan(fz)
    k = int(off.sum())
    if k:
        what = "row has" if n == 1 else f"of {n} rows have" if k > 1 else f"of {n} rows has"
        text = (f"{prefix}{k} {what} Fz <= 0 (off the ground){at(off)}: "
                f"{'its' if k == 1 else 'their'} forces and moments are zero")
        if (fz[off] < 0).any() and k * 2 >= n:
            text += ("; Fz is the load, positive in ISO-W/TYDEX: data in SAE axes (z down) have Fz < 0, "
                     "negate it (and convert the other signs)")
        notes.append(text)
    if gamma is not None:
        g = np.atleast_1d(np.asarray(gamma, float)).ravel()
        bad = np.abs(g) > GAMMA_LIMIT
        m = int(bad.sum())
        if m:
            worst = float(np.degrees(np.max(np.abs(g[bad]))))
            notes.append(f"{prefix}{m} {'point has' if m == 1 else 'points have'} |gamma| > 45 deg{at(bad)} "
                         f"(up to {worst:.4g} deg): check the unit (gamma_deg for degrees, bare gamma is rad)")
    return notes


def warn_inputs(Fz, gamma=None, *, where: str = "", lines=None, stacklevel: int = 3) -> list[str]:
    """Issue each note of :func:`input_notes` as a :class:`~camber.symbolic.errors.CamberWarning`.

    Parameters
    ----------
    Fz, gamma, where, lines : see :func:`input_notes`.
    stacklevel : int
        Passed to :func:`warnings.warn` (3: the caller of the function that calls this).

    Returns
    -------
    list of str
        The notes issued.
    """
    notes = input_notes(Fz, gamma, where=where, lines=lines)
    for text in notes:
        warnings.warn(CamberWarning(text), stacklevel=stacklevel)
    return notes
