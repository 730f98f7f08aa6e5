"""One look for every figure camber draws: size, resolution, fonts and display units.

camber's figures (tyre curves, fit reports, kinematics curves, derivative heat maps) are drawn on
:class:`matplotlib.figure.Figure` objects created here, never through :mod:`matplotlib.pyplot`,
so drawing them never selects, switches or needs a GUI backend: a Jupyter user's backend stays
what it was, and a figure can be shown in a notebook simply by returning it from a cell.

Display units
-------------
The API is SI; figures show the units engineers read: angles in degrees, forces in kN, moments in
N m, lengths in mm, slip ratios dimensionless.  :data:`DISPLAY` holds each quantity's unit and
factor from SI, :func:`to_display` converts, :func:`axis_label` writes ``"Fy [kN]"``.

Examples
--------
>>> from camber.plot_style import axis_label, to_display
>>> axis_label("Fy", "force")
'Fy [kN]'
>>> float(to_display(3140.0, "force"))
3.14
"""

from __future__ import annotations

import math
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import numpy as np

__all__ = ["DISPLAY", "DPI", "PANEL_SIZE", "RC", "to_display", "from_display", "unit", "axis_label",
           "new_figure", "style", "save_png"]

#: Resolution of written PNG files [dots per inch].
DPI = 100
#: Size of one panel [inch]: (width, height); a figure of ``c`` x ``r`` panels is ``c*w`` x ``r*h``.
PANEL_SIZE = (5.0, 3.8)
#: Fonts and line widths applied while a figure is drawn and saved (never to matplotlib globally).
RC = {
    "font.size": 9.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 9.0,
    "figure.titlesize": 11.0,
    "legend.fontsize": 7.5,
    "xtick.labelsize": 8.0,
    "ytick.labelsize": 8.0,
    "lines.linewidth": 1.4,
    "axes.grid": True,
    "grid.alpha": 0.3,
}
#: Display unit and factor from SI of each kind of quantity (display value = SI value * factor).
DISPLAY = {
    "angle": ("deg", 180.0 / math.pi),
    "force": ("kN", 1e-3),
    "moment": ("N m", 1.0),
    "length": ("mm", 1e3),
    "slip": ("-", 1.0),
    "speed": ("m/s", 1.0),
    "time": ("s", 1.0),
}


def _kind(quantity: str) -> tuple[str, float]:
    if quantity not in DISPLAY:
        from camber.symbolic.errors import one_of

        raise one_of("display quantity", quantity, list(DISPLAY))
    return DISPLAY[quantity]


def unit(quantity: str) -> str:
    """Display unit of a kind of quantity, e.g. ``unit("force") == "kN"``.

    Parameters
    ----------
    quantity : str
        One of the keys of :data:`DISPLAY` (``"angle"``, ``"force"``, ``"moment"``, ...).
    """
    return _kind(quantity)[0]


def to_display(values, quantity: str) -> np.ndarray:
    """SI values in display units (``to_display(0.1, "angle")`` is 5.73 deg).

    Parameters
    ----------
    values : array_like
        Values in SI units (rad, N, N m, m, ...).
    quantity : str
        Kind of quantity, a key of :data:`DISPLAY`.
    """
    return np.asarray(values, float) * _kind(quantity)[1]


def from_display(values, quantity: str) -> np.ndarray:
    """The inverse of :func:`to_display`: display units back to SI.

    Parameters
    ----------
    values : array_like
        Values in display units (deg, kN, N m, mm, ...).
    quantity : str
        Kind of quantity, a key of :data:`DISPLAY`.
    """
    return np.asarray(values, float) / _kind(quantity)[1]


def axis_label(name: str, quantity: str) -> str:
    """``"<name> [<display unit>]"``, e.g. ``axis_label("slip angle alpha", "angle")``.

    Parameters
    ----------
    name : str
        What the axis shows.
    quantity : str
        Kind of quantity, a key of :data:`DISPLAY`.
    """
    return f"{name} [{unit(quantity)}]"


@contextmanager
def style() -> Iterator[None]:
    """Apply :data:`RC` while drawing or saving a figure; matplotlib's settings are restored after."""
    import matplotlib

    with matplotlib.rc_context(RC):
        yield


def new_figure(cols: int = 1, rows: int = 1, *, width: float | None = None, height: float | None = None):
    """A :class:`matplotlib.figure.Figure` sized for ``cols`` x ``rows`` panels (no pyplot, no backend).

    Parameters
    ----------
    cols, rows : int
        Number of panels across and down; sets the default size from :data:`PANEL_SIZE`.
    width, height : float, optional
        Override the figure's width or height [inch].

    Returns
    -------
    matplotlib.figure.Figure
        Not registered with pyplot: it is garbage-collected like any object, and shown in Jupyter
        when it is a cell's value.
    """
    from matplotlib.figure import Figure

    w = PANEL_SIZE[0] * cols if width is None else width
    h = PANEL_SIZE[1] * rows if height is None else height
    return Figure(figsize=(w, h), dpi=DPI, layout="tight")


def save_png(fig, path: str | Path, force: bool = False, dpi: int | None = None) -> Path:
    """Write a figure as PNG atomically (temporary file, then rename); refuses to overwrite unless ``force``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or Path
        PNG file to write.
    force : bool
        Replace an existing file.
    dpi : int, optional
        Resolution [dots per inch], default :data:`DPI`.
    """
    from camber.codegen.files import atomic_write

    path = Path(path)
    with style(), atomic_write(path, "wb", force=force) as fh:
        fig.savefig(fh, format="png", dpi=DPI if dpi is None else dpi)
    return path
