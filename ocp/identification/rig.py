"""Suspension derivatives identified from rig sweeps (Maalej 1988 §6.5), with their uncertainty.

Maalej obtains the derivatives of a real suspension "by statistical analysis" of SPMD
(Suspension Parameter Measuring Device) data: the body is moved in bounce and in roll with the
tyres on the rig's ground plates, and the wheel positions and angles are recorded (his Table 6.4
is such a measurement of a 1983 Toyota Camry).  This module turns that into an identification:

1. every measured quantity ``q`` of every wheel is fitted, by weighted least squares, with a
   polynomial of a chosen degree in the mode variable ``m`` (``bounce`` or ``roll``; ``pitch``
   and ``yaw`` sweeps are accepted too), ``q(m) = c0 + c1 m + ... + cd m^d``;
2. the derivative is the slope at the design point, ``dq/dm = c1`` (m = 0); its standard
   deviation is ``sqrt(Cov[c1, c1])`` with ``Cov = s^2 (V^T W V)^-1`` (V the Vandermonde matrix,
   W the weights), ``s^2 = RSS_w / (n - d - 1)`` estimated from the residuals unless the
   measurement sigma is given (then ``s = 1`` with ``W = diag(1/sigma_i^2)``);
3. the 95 % confidence interval is ``c1 +- t_{0.975, n-d-1} std`` (Student's t with the residual
   degrees of freedom when the variance is estimated, the normal 1.95996 when sigma is given);
4. goodness of fit: R^2 (weighted, about the weighted mean), the residual RMS (SI) and, with a
   given sigma, the reduced chi-square (about 1 when the stated sigma is right);
5. ``degree="auto"`` picks, for each column separately, the degree 1 ... ``max_degree`` that
   minimises the corrected Akaike criterion AICc (Hurvich & Tsai 1989):
   ``AICc = n ln(RSS_w / n) + 2k + 2k(k + 1) / (n - k - 1)``, k = d + 1, with the variance
   estimated; with a given sigma ``chi^2 + 2k + 2k(k + 1) / (n - k - 1)``.

The result, :class:`RigIdentification`, holds the table as the
:class:`~camber.symbolic.kinematics.derivatives.SuspensionDerivatives` object that Maalej's Model B
takes (``camber.compiled("maalej_b", derivatives=result.table)``,
:func:`camber.symbolic.vehicles.maalej_b.model_b_parameters`), and
:meth:`RigIdentification.save` writes it in the derivative-table CSV format that
``camber.kinematics.read_derivative_table`` reads, with the uncertainties beside it (CSV, JSON).

Data and conventions
--------------------
One sweep per mode: a CSV file in the column format of ``camber.io.table.read_table`` (a unit
after the last underscore, ``_per_`` for a compound unit; a bare name is SI; ``#`` comments) or a
mapping of SI arrays.  Columns (ISO 8855: x forward, y left, z up; wheels FL FR RL RR):

* the mode variable, ``bounce`` (body heave, up positive; e.g. ``bounce_mm``) or ``roll`` /
  ``pitch`` / ``yaw`` (rotation about +x / +y / +z through the sprung-mass CG; e.g. ``roll_deg``),
  strictly monotonic (one pass of the sweep) and spanning the design point 0;
* ``<quantity>_<wheel>[_<unit>]`` with quantity ``x``, ``y`` (contact-point position, ground
  frame), ``z`` (wheel-centre travel relative to the body, jounce positive), ``camber``,
  ``steer`` (the wheel's rotations about +x and +z, ground frame: the same sense on both sides,
  as in Maalej's tables), ``spring``, ``damper`` (lengths); e.g. ``camber_FL_deg``, ``y_FR_mm``;
* with ``side_signed=True``, ``camber_<wheel>`` is instead the rig's side-signed camber (top of the
  wheel outward positive) and ``toe_<wheel>`` its toe (toe-in positive), both measured against
  the rig's ground plates; they are converted as ``camber rotation = -camber`` and
  ``steer = -toe`` on a left wheel, ``+camber`` and ``+toe`` on a right wheel;
* optionally ``<quantity>_<wheel>_sigma[_<unit>]``: the 1-sigma measurement uncertainty of each
  point of that column (weighted least squares with known sigma).

Bad input gives one-line :class:`~camber.symbolic.errors.CamberError` messages naming the file,
line and column: a missing mode column or no measured column, a missing or non-numeric cell
(``nan`` included), a mode variable that is not monotonic or does not span 0, too few points for
the degree, a unit suffix that is unknown or of the wrong dimension (``camber_FL_mm``), a column
given twice.
"""

from __future__ import annotations

import csv
import json
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from camber.codegen.files import atomic_write, check_writable, csv_text, jsonable
from camber.symbolic.reading import read_text
from camber.symbolic.errors import CamberError, one_of
from camber.symbolic.kinematics.derivatives import (MODE_UNITS, MODES, QUANTITIES, QUANTITY_UNITS,
                                                    SuspensionDerivatives, derivative_unit)
from camber.symbolic.kinematics.geometry import WHEELS
from camber.symbolic.units import conversion_factor, dimension

__all__ = ["identify_derivatives", "RigIdentification", "ColumnFit", "fit_polynomial", "read_rig_sweep",
           "rig_sweep", "write_rig_sweep", "student_t_quantile", "sweep_mode", "RIG_OUTPUTS", "FILES"]

#: The compiled-corner output behind each table quantity along a ground-contact sweep (the same
#: map as ``camber.kinematics.suspension_derivatives`` differentiates).
RIG_OUTPUTS = {"x": "contact_ground_x", "y": "contact_ground_y", "z": "travel", "camber": "inclination_ground",
               "steer": "steer_ground", "spring": "spring_length", "damper": "damper_length"}
#: Names of the files :meth:`RigIdentification.save` writes.
FILES = {"table": "suspension_derivatives.csv", "uncertainty": "suspension_derivatives_uncertainty.csv",
         "json": "suspension_derivatives_identification.json"}
_Z95 = 1.959963984540054            # the normal distribution's 0.975 quantile
_QUANTITY_RE = re.compile(r"^(?P<q>x|y|z|camber|steer|spring|damper|toe)_(?P<w>FL|FR|RL|RR)"
                          r"(?P<sigma>_sigma)?(?:_(?P<u>.+))?$")
_MODE_RE = re.compile(r"^(?P<m>bounce|roll|pitch|yaw)(?:_(?P<u>.+))?$")
_DISPLAY = {"m": ("mm", 1e3), "rad": ("deg", 180.0 / math.pi)}


# ------------------------------------------------------------------------------ statistics
def _betacf(a: float, b: float, x: float) -> float:
    """Continued fraction of the regularised incomplete beta function (modified Lentz)."""
    tiny, qab, qap, qam = 1e-300, a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 400):
        m2 = 2 * m
        for aa in (m * (b - m) * x / ((qam + m2) * (a + m2)), -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))):
            d = 1.0 + aa * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + aa / c
            c = c if abs(c) > tiny else tiny
            h *= d * c
        if abs(d * c - 1.0) < 1e-15:
            break
    return h


def _betainc(a: float, b: float, x: float) -> float:
    """Regularised incomplete beta function I_x(a, b), 0 <= x <= 1."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    ln = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(ln) * _betacf(a, b, x) / a
    return 1.0 - math.exp(ln) * _betacf(b, a, 1.0 - x) / b


def student_t_quantile(p: float, dof: float) -> float:
    """Quantile of Student's t distribution (``scipy.stats.t.ppf(p, dof)``), without SciPy.

    Parameters
    ----------
    p : float
        Probability, 0 < p < 1 (0.975 for a two-sided 95 % interval).
    dof : float
        Degrees of freedom, > 0.

    Returns
    -------
    float
        t with P(T <= t) = p, from the regularised incomplete beta function,
        P(T <= t) = 1 - I_{dof/(dof+t^2)}(dof/2, 1/2) / 2 for t >= 0, solved by bisection to 1e-12.
    """
    if not 0.0 < p < 1.0 or not dof > 0:
        raise CamberError(f"student_t_quantile: need 0 < p < 1 and dof > 0, got p={p!r}, dof={dof!r}")
    if p == 0.5:
        return 0.0
    if p < 0.5:
        return -student_t_quantile(1.0 - p, dof)
    tail = 1.0 - p                        # upper tail probability, < 0.5
    sf = lambda t: 0.5 * _betainc(0.5 * dof, 0.5, dof / (dof + t * t))
    lo, hi = 0.0, 1.0
    while sf(hi) > tail:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if sf(mid) > tail:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-12 * max(1.0, hi):
            break
    return 0.5 * (lo + hi)


@dataclass
class ColumnFit:
    """The weighted polynomial fit of one measured column against the mode variable.

    Attributes
    ----------
    quantity, mode, wheel : str
        The derivative ``d<quantity>/d<mode>`` of ``wheel`` this fit gives.
    column : str
        The column as named in the data (``"camber_FL_deg"``); ``where`` names the file.
    degree : int
        Polynomial degree used.
    coefficients : numpy.ndarray
        ``c0 ... cd`` of ``q(m) = sum c_k m^k`` (SI: quantity unit per mode unit^k).
    covariance : numpy.ndarray
        Covariance of the coefficients (SI), ``s^2 (V^T W V)^-1``.
    slope, std : float
        ``c1`` (the derivative at m = 0, SI, :func:`derivative_unit`) and its standard deviation.
    interval : (float, float)
        95 % confidence interval of the slope.
    n, dof : int
        Points and residual degrees of freedom (n - degree - 1).
    r2 : float
        Weighted coefficient of determination (``nan`` for a constant column).
    residual_rms : float
        Root mean square of the (unweighted) residuals, SI unit of the quantity.
    sigma : float
        The measurement sigma: estimated ``s`` (SI) when ``sigma_given`` is false, else the RMS of
        the given per-point sigmas.
    sigma_given : bool
    reduced_chi2 : float
        ``RSS_w / dof``: 1 on average when the given sigma is right (``nan`` when estimated).
    x, y, residuals : numpy.ndarray
        The data (SI) and ``y - q(x)``, for residual plots.
    where : str
        The file (or ``"data"``) the column came from.
    """

    quantity: str
    mode: str
    wheel: str
    column: str
    degree: int
    coefficients: np.ndarray
    covariance: np.ndarray
    slope: float
    std: float
    interval: tuple[float, float]
    n: int
    dof: int
    r2: float
    residual_rms: float
    sigma: float
    sigma_given: bool
    reduced_chi2: float
    x: np.ndarray = field(repr=False)
    y: np.ndarray = field(repr=False)
    residuals: np.ndarray = field(repr=False)
    where: str = "data"

    @property
    def name(self) -> str:
        """``"dcamber/dbounce"``."""
        return f"d{self.quantity}/d{self.mode}"

    @property
    def unit(self) -> str:
        """SI unit of the slope (``"rad/m"``; ``""`` for m/m and rad/rad)."""
        return derivative_unit(self.quantity, self.mode)

    def predict(self, x: np.ndarray) -> np.ndarray:
        """The fitted polynomial at mode values ``x`` (SI)."""
        return np.polynomial.polynomial.polyval(np.asarray(x, float), self.coefficients)


def fit_polynomial(x: np.ndarray, y: np.ndarray, degree: int, sigma: np.ndarray | float | None = None,
                   ) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
    """Weighted least-squares polynomial ``y = sum_k c_k x^k`` with the coefficients' covariance.

    Parameters
    ----------
    x, y : numpy.ndarray
        Abscissae and ordinates (any consistent units; SI in camber).
    degree : int
        Polynomial degree, >= 1, with ``len(x) >= degree + 2``.
    sigma : float or numpy.ndarray, optional
        1-sigma uncertainty of each ``y`` (same unit).  Given: weights ``1/sigma^2`` and the
        covariance ``(V^T W V)^-1`` (absolute sigma).  None: unit weights and the covariance scaled
        by the residual variance ``RSS / (n - degree - 1)``.

    Returns
    -------
    coefficients : numpy.ndarray
        ``c_0 ... c_degree``.
    covariance : numpy.ndarray
        Their covariance, (degree + 1) x (degree + 1).
    stats : dict
        ``rss`` (weighted), ``dof``, ``r2`` (weighted, about the weighted mean), ``rms``
        (unweighted residual RMS), ``s`` (estimated sigma, or the RMS of the given ones),
        ``reduced_chi2`` (given sigma only, else nan), ``aicc`` (the criterion of the module notes).

    Notes
    -----
    The abscissa is scaled by ``max|x|`` before the QR factorisation (``sqrt(W) V = Q R``), so that
    the Vandermonde matrix stays well conditioned; the coefficients and covariance are scaled back.
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    n, p = x.size, degree + 1
    dof = n - p
    if dof < 1:
        raise CamberError(f"fit_polynomial: {n} points cannot determine a degree-{degree} fit with a residual")
    scale = float(np.max(np.abs(x))) or 1.0
    V = np.vander(x / scale, p, increasing=True)
    given = sigma is not None
    sig = np.broadcast_to(np.asarray(sigma, float), (n,)) if given else np.ones(n)
    w = 1.0 / sig
    Q, R = np.linalg.qr(V * w[:, None])
    c_scaled = np.linalg.solve(R, Q.T @ (y * w))
    Rinv = np.linalg.solve(R, np.eye(p))
    cov_scaled = Rinv @ Rinv.T
    res = y - V @ c_scaled
    rss = float(np.sum((res * w) ** 2))
    s2 = 1.0 if given else rss / dof
    D = scale ** -np.arange(p)                       # c_k = c_scaled_k / scale^k
    coef = c_scaled * D
    cov = s2 * cov_scaled * np.outer(D, D)
    ybar = float(np.sum(y * w ** 2) / np.sum(w ** 2))
    tss = float(np.sum(((y - ybar) * w) ** 2))
    r2 = 1.0 - rss / tss if tss > 0 else math.nan
    k = p
    corr = 2 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else math.inf
    if given:
        aicc = rss + 2 * k + corr
    else:
        aicc = n * math.log(max(rss, 1e-300) / n) + 2 * k + corr
    stats = {"rss": rss, "dof": dof, "r2": r2, "rms": float(np.sqrt(np.mean(res ** 2))),
             "s": float(np.sqrt(np.mean(sig ** 2))) if given else math.sqrt(s2),
             "reduced_chi2": rss / dof if given else math.nan, "aicc": aicc}
    return coef, cov, stats


# ------------------------------------------------------------------------------ data
def _unit_of(suffix: str | None) -> str | None:
    return None if suffix is None else suffix.replace("_per_", "/")


def _factor(unit: str | None, expected_si: str, where: str, what: str) -> float:
    """SI factor of a column's unit, checking its dimension (``camber_FL_mm`` is an error)."""
    if unit is None:
        return 1.0
    factor = conversion_factor(unit, where=where)
    got = dimension(unit)
    if got != expected_si:
        word = {"m": "a length (m)", "rad": "an angle (rad)"}[expected_si]
        raise CamberError(f"{where}: unit '{unit}' is {got or 'dimensionless'}, but {what} is {word}; "
                          f"use e.g. {'_mm or _m' if expected_si == 'm' else '_deg or _rad'}")
    return factor


@dataclass
class _Sweep:
    mode: str
    x: np.ndarray
    columns: dict[tuple[str, str], np.ndarray]        # (quantity, wheel) -> SI values (table convention)
    sigmas: dict[tuple[str, str], np.ndarray]
    headers: dict[tuple[str, str], str]
    lines: np.ndarray
    where: str
    mode_header: str


def read_rig_sweep(path: str | Path, mode: str) -> dict[str, np.ndarray]:
    """Read a rig-sweep CSV file into SI columns (bare names: ``bounce``, ``camber_FL``, ``camber_FL_sigma``).

    Parameters
    ----------
    path : str or Path
        A UTF-8 CSV file in the ``camber.io.table.read_table`` format (module notes for the columns).
    mode : {"bounce", "roll", "pitch", "yaw"}
        The sweep's mode variable; its column must be present.

    Returns
    -------
    dict of str to numpy.ndarray
        The mode column and every measured (and sigma) column in SI; other columns are skipped.

    Raises
    ------
    CamberError
        One line naming the file, line and column: unreadable file, no header, missing mode column
        or no measured column, a missing, non-numeric or non-finite cell, a unit of the wrong
        dimension or unknown, a column given twice.
    """
    if mode not in MODES:
        raise one_of("mode", mode, MODES, context=str(path), sort=False)
    path = Path(path)
    text = read_text(path, encoding="utf-8-sig")
    numbered = [(i, line) for i, line in enumerate(text.splitlines(), start=1)
                if line.strip() and not line.lstrip().startswith("#")]
    if not numbered:
        raise CamberError(f"{path}: no header row")
    head, header_text = numbered[0]
    headers = [h.strip() for h in next(csv.reader([header_text]))]
    keep: list[tuple[int, str, str, float]] = []      # (index, header, bare name, SI factor)
    seen: dict[str, str] = {}
    for i, h in enumerate(headers):
        mq, mm = _QUANTITY_RE.match(h), _MODE_RE.match(h)
        if mm and mm["m"] == mode:
            bare, si, what = mode, MODE_UNITS[mode], f"the mode variable {mode}"
            unit = _unit_of(mm["u"])
        elif mq:
            bare = f"{mq['q']}_{mq['w']}" + ("_sigma" if mq["sigma"] else "")
            si = "rad" if mq["q"] == "toe" else QUANTITY_UNITS[mq["q"]]
            what = f"{mq['q']}{' (its sigma)' if mq['sigma'] else ''}"
            unit = _unit_of(mq["u"])
        else:
            continue
        where = f"{path}:{head}: column '{h}'"
        factor = _factor(unit, si, where, what)
        if bare in seen:
            raise CamberError(f"{where}: {bare} given twice (also as '{seen[bare]}')")
        seen[bare] = h
        keep.append((i, h, bare, factor))
    if mode not in seen:
        raise CamberError(f"{path}:{head}: no '{mode}' column (the mode variable, e.g. "
                          f"'{mode}_{'mm' if MODE_UNITS[mode] == 'm' else 'deg'}'); found: {', '.join(headers)}")
    values = {bare: [] for _, _, bare, _ in keep}
    lines = []
    for (lineno, line), cells in zip(numbered[1:], csv.reader([t for _, t in numbered[1:]])):
        if len(cells) != len(headers):
            raise CamberError(f"{path}:{lineno}: expected {len(headers)} cells, got {len(cells)}")
        for i, h, bare, factor in keep:
            cell = cells[i].strip()
            try:
                v = float(cell)
            except ValueError:
                v = math.nan
            if not math.isfinite(v):
                raise CamberError(f"{path}:{lineno}: column '{h}': missing or non-numeric value {cell!r}")
            values[bare].append(v * factor)
        lines.append(lineno)
    out = {bare: np.asarray(v, float) for bare, v in values.items()}
    out["_lines"] = np.asarray(lines, int)
    out["_headers"] = {bare: h for _, h, bare, _ in keep}       # type: ignore[assignment]
    return out


def sweep_mode(path: str | Path) -> str:
    """The mode a rig-sweep CSV file sweeps: its one strictly monotonic mode column.

    A file may carry more than one mode column (a roll test that also logs the body's heave): the
    sweep's mode is the column among ``bounce``, ``roll``, ``pitch``, ``yaw`` (any unit suffix)
    whose values are strictly monotonic.

    Parameters
    ----------
    path : str or Path
        A CSV file in the format of :func:`read_rig_sweep`.

    Returns
    -------
    str
        ``"bounce"``, ``"roll"``, ``"pitch"`` or ``"yaw"``.

    Raises
    ------
    CamberError
        No mode column, or none / more than one of them monotonic, naming the file and columns.
    """
    path = Path(path)
    text = read_text(path, encoding="utf-8-sig")
    lines = [t for t in text.splitlines() if t.strip() and not t.lstrip().startswith("#")]
    if not lines:
        raise CamberError(f"{path}: no header row")
    rows = list(csv.reader(lines))
    headers = [h.strip() for h in rows[0]]
    found = {}
    for i, h in enumerate(headers):
        m = _MODE_RE.match(h)
        if m:
            try:
                x = np.array([float(r[i]) for r in rows[1:]])
            except (ValueError, IndexError):
                x = np.array([math.nan])
            dx = np.diff(x)
            found[h] = (m["m"], bool(dx.size and np.all(np.isfinite(x)) and (np.all(dx > 0) or np.all(dx < 0))))
    if not found:
        raise CamberError(f"{path}: no mode column (bounce, roll, pitch or yaw, e.g. 'bounce_mm', 'roll_deg'); "
                          f"found: {', '.join(headers)}")
    swept = [h for h, (_, mono) in found.items() if mono]
    if len(swept) != 1:
        raise CamberError(f"{path}: columns {', '.join(repr(h) for h in (swept or found))}: "
                          f"{'none' if not swept else 'more than one'} is strictly monotonic; "
                          "give the files as {mode: path}")
    return found[swept[0]][0]


def _sweep(data: Any, mode: str, side_signed: bool, degree_need: int) -> _Sweep:
    """Validate one sweep (a path or a mapping of SI columns) into the table convention."""
    if isinstance(data, (str, Path)):
        cols = read_rig_sweep(data, mode)
        where = str(data)
    else:
        columns = getattr(data, "columns", data)          # a camber.io.table.Table or a mapping
        where = str(getattr(data, "path", None) or f"{mode} data")
        if not isinstance(columns, Mapping):
            raise CamberError(f"{mode} sweep: give a CSV path or a mapping of SI columns, got {type(data).__name__}")
        cols = {str(k): columns[k] for k in columns}
        if getattr(data, "lines", None) is not None and getattr(data, "path", None) is not None:
            cols["_lines"] = np.asarray(data.lines)          # a Table: report file line numbers
        if mode not in cols:
            raise CamberError(f"{where}: no '{mode}' column (the mode variable, SI); found: {', '.join(cols)}")
    from_file = "_lines" in cols
    headers = dict(cols.pop("_headers", {}))
    x = np.asarray(cols[mode], float).ravel()
    lines = np.asarray(cols.pop("_lines")) if from_file else np.arange(x.size)
    mode_header = headers.get(mode, mode)
    line_of = lambda j: (f":{int(lines[j])}" if from_file else f" (index {int(j)})") if j < len(lines) else ""
    bad = np.flatnonzero(~np.isfinite(x))
    if bad.size:
        raise CamberError(f"{where}{line_of(bad[0])}: column '{mode_header}': missing or non-finite value")
    measured, sigmas, names = {}, {}, {}
    for name, column in cols.items():
        m = _QUANTITY_RE.match(name)
        if not m:
            continue
        header = headers.get(name, name)
        if m["u"]:
            raise CamberError(f"{where}: column '{header}': columns given as a mapping are SI with bare names "
                              f"('{m['q']}_{m['w']}'); read a CSV file for unit suffixes")
        q, w = m["q"], m["w"]
        y = np.asarray(column, float).ravel()
        if y.shape != x.shape:
            raise CamberError(f"{where}: column '{header}' has {y.size} values, '{mode_header}' has {x.size}")
        bad = np.flatnonzero(~np.isfinite(y))
        if bad.size:
            raise CamberError(f"{where}{line_of(bad[0])}: column '{header}': missing or non-finite value")
        if q == "toe" and not side_signed:
            raise CamberError(f"{where}: column '{header}' is a side-signed toe; pass side_signed=True "
                              f"(or give steer_{w}, the rotation about +z)")
        if side_signed and q in ("camber", "toe"):
            sign = -1.0 if w[1] == "L" else 1.0        # rotation = -camber, steer = -toe on a left wheel
            y = sign * y
            q = "steer" if q == "toe" else q
        key = (q, w)
        if m["sigma"]:
            if np.any(y == 0):
                raise CamberError(f"{where}: column '{header}': a measurement sigma must not be 0")
            sigmas[key] = np.abs(y)
            continue
        if key in measured:
            raise CamberError(f"{where}: column '{header}' gives {q}_{w} a second time (steer_{w} and toe_{w}?)")
        measured[key], names[key] = y, header
    orphan = [k for k in sigmas if k not in measured]
    if orphan:
        q, w = orphan[0]
        raise CamberError(f"{where}: column '{headers.get(q + '_' + w + '_sigma', q + '_' + w + '_sigma')}' "
                          f"has no measured column {q}_{w}")
    if not measured:
        raise CamberError(f"{where}: no measured columns; expected e.g. camber_FL_deg, y_FL_mm, z_FL_mm, steer_FL_deg")
    if x.size < degree_need + 2:
        raise CamberError(f"{where}: column '{mode_header}': {x.size} points are too few for a degree-{degree_need} "
                          f"fit with a residual (need at least {degree_need + 2})")
    dx = np.diff(x)
    if not (np.all(dx > 0) or np.all(dx < 0)):
        j = 1 if dx[0] == 0 else int(np.flatnonzero(np.sign(dx) != np.sign(dx[0]))[0]) + 1
        raise CamberError(f"{where}{line_of(j)}: column '{mode_header}' is not strictly monotonic "
                          f"(one pass of the sweep expected; it turns or repeats here)")
    if not x.min() <= 0.0 <= x.max():
        raise CamberError(f"{where}: column '{mode_header}' spans {x.min():.4g} to {x.max():.4g} (SI), "
                          f"not the design point 0 where the derivative is taken")
    return _Sweep(mode, x, measured, sigmas, names, lines, where, mode_header)


# ------------------------------------------------------------------------------ identification
@dataclass
class RigIdentification:
    """Suspension derivatives identified from rig sweeps, with their uncertainty.

    Attributes
    ----------
    table : SuspensionDerivatives
        The identified derivatives (SI, ISO 8855, ground frame), the object Model B's
        ``derivatives=`` option takes; entries Model B needs and the rig did not measure (pitch,
        yaw) are completed by Model B from rigid-body identities.
    std : dict
        ``std[wheel][(quantity, mode)]``: standard deviation of each derivative (SI).
    interval : dict
        ``interval[wheel][(quantity, mode)] = (low, high)``: 95 % confidence interval (SI).
    fits : dict
        ``fits[(quantity, mode, wheel)]``: the :class:`ColumnFit` behind each entry.
    source : str
    """

    table: SuspensionDerivatives
    std: dict[str, dict[tuple[str, str], float]]
    interval: dict[str, dict[tuple[str, str], tuple[float, float]]]
    fits: dict[tuple[str, str, str], ColumnFit]
    source: str = ""

    @property
    def fit_quality(self) -> dict[tuple[str, str, str], dict[str, float]]:
        """Per ``(quantity, mode, wheel)``: degree, n, dof, r2, residual_rms (SI), sigma (SI),
        sigma_given, reduced_chi2."""
        return {k: {"degree": f.degree, "n": f.n, "dof": f.dof, "r2": f.r2, "residual_rms": f.residual_rms,
                    "sigma": f.sigma, "sigma_given": f.sigma_given, "reduced_chi2": f.reduced_chi2}
                for k, f in self.fits.items()}

    def rows(self) -> list[dict[str, Any]]:
        """One dict per derivative and wheel (table order, then FL FR RL RR): ``derivative``,
        ``unit`` (SI), ``wheel``, ``value``, ``std``, ``ci95_low``, ``ci95_high``, ``degree``, ``n``,
        ``dof``, ``r2``, ``residual_rms``, ``residual_unit``, ``sigma``, ``sigma_given``,
        ``reduced_chi2``, ``column``, ``file``."""
        out = []
        for q in QUANTITIES:
            for m in MODES:
                for w in WHEELS:
                    f = self.fits.get((q, m, w))
                    if f is None:
                        continue
                    out.append({"derivative": f.name, "unit": f.unit, "wheel": w, "value": f.slope, "std": f.std,
                                "ci95_low": f.interval[0], "ci95_high": f.interval[1], "degree": f.degree,
                                "n": f.n, "dof": f.dof, "r2": f.r2, "residual_rms": f.residual_rms,
                                "residual_unit": QUANTITY_UNITS[q], "sigma": f.sigma, "sigma_given": f.sigma_given,
                                "reduced_chi2": f.reduced_chi2, "column": f.column, "file": f.where})
        return out

    def save(self, folder: str | Path, force: bool = False) -> dict[str, Path]:
        """Write the table and its uncertainties into ``folder`` (created), each file atomically.

        * ``suspension_derivatives.csv``: the derivative table in the format of
          ``camber.kinematics.write_derivative_table`` (``# axes: ISO``, then
          ``derivative,unit,FL,FR,RL,RR``, SI), which ``camber.kinematics.read_derivative_table``
          reads back into the table Model B takes;
        * ``suspension_derivatives_uncertainty.csv``: :meth:`rows` (SI; unit column);
        * ``suspension_derivatives_identification.json``: the rows, the fit coefficients and the source.

        Parameters
        ----------
        folder : str or Path
        force : bool
            Replace existing files (otherwise an existing one is an error naming it, and nothing is written).

        Returns
        -------
        dict of str to Path
            ``{"table": ..., "uncertainty": ..., "json": ...}``.
        """
        folder = Path(folder)
        paths = {k: folder / n for k, n in FILES.items()}
        for p in paths.values():
            check_writable(p, force)
        table = self.table
        with atomic_write(paths["table"], force=force) as f:
            f.write(f"# axes: ISO\n# {table.source}\n")
            if table.operating_point:
                f.write("# operating point (SI): "
                        + ", ".join(f"{n}={v:g}" for n, v in table.operating_point.items()) + "\n")
            f.write("# identified from rig sweeps; uncertainties in " + FILES["uncertainty"] + "\n")
            f.write("derivative,unit," + ",".join(table.wheels) + "\n")
            for name, _, vals in table.rows():
                q, m = name[1:].split("/d")
                unit = f"{QUANTITY_UNITS[q]}/{MODE_UNITS[m]}"
                f.write(f"{name},{unit}," + ",".join("" if math.isnan(vals[w]) else repr(float(vals[w]))
                                                     for w in table.wheels) + "\n")
        rows = self.rows()
        keys = list(rows[0]) if rows else ["derivative"]
        with atomic_write(paths["uncertainty"], force=force) as f:
            f.write(f"# {self.source}\n# SI units; 95 % intervals: Student t (estimated sigma) or normal (given sigma)\n")
            f.write(csv_text(keys, [[repr(float(v)) if isinstance(v, float) else v for v in (r[k] for k in keys)]
                                    for r in rows]))
        doc = {"source": self.source, "axes": "ISO 8855", "units": "SI", "rows": rows,
               "fits": [{"derivative": f.name, "wheel": f.wheel, "coefficients": f.coefficients.tolist(),
                         "covariance": f.covariance.tolist()} for f in self.fits.values()]}
        with atomic_write(paths["json"], force=force) as f:
            json.dump(jsonable(doc), f, indent=1, allow_nan=True)
            f.write("\n")
        return paths


def _sigma_for(sigma: Any, sw: _Sweep, key: tuple[str, str]) -> np.ndarray | float | None:
    """The sigma of one column: the file's sigma column, else ``sigma`` by column, quantity or scalar."""
    if key in sw.sigmas:
        return sw.sigmas[key]
    if sigma is None:
        return None
    q, w = key
    if isinstance(sigma, Mapping):
        for k in (f"{q}_{w}", q):
            if k in sigma:
                value = sigma[k]
                break
        else:
            return None
    else:
        value = sigma
    arr = np.asarray(value, float)
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0) or arr.ndim > 1 or (arr.ndim == 1 and arr.size != sw.x.size):
        raise CamberError(f"{sw.where}: sigma for {q}_{w} must be a positive number (SI) or {sw.x.size} of them, "
                          f"got {value!r}")
    return arr


def identify_derivatives(files_or_data: Mapping[str, Any], degree: int | str = 2, sigma: Any = None,
                         source: str = "", side_signed: bool = False, max_degree: int = 5,
                         confidence: float = 0.95) -> RigIdentification:
    """Identify suspension derivatives, with confidence intervals, from SPMD-style rig sweeps.

    Parameters
    ----------
    files_or_data : mapping of str to (str, Path, mapping), or list of paths
        ``{mode: sweep}`` with mode ``"bounce"``, ``"roll"`` (``"pitch"``, ``"yaw"``); each sweep a
        CSV path or a mapping of SI columns (a ``camber.io.table.Table`` too); columns and
        conventions in the module notes (ISO 8855; bounce m up, roll rad about +x through the CG).
        A list of CSV paths is read as ``{sweep_mode(path): path}`` (:func:`sweep_mode`).
    degree : int or "auto"
        Polynomial degree in the mode variable (default 2), or ``"auto"``: per column the degree
        1 ... ``max_degree`` of least AICc (module notes).
    sigma : float or mapping, optional
        Known 1-sigma measurement noise (SI: m for lengths, rad for angles): one number for every
        column, or ``{"camber": 1e-4, "y_FL": 2e-4, ...}`` by quantity or column (per-point arrays
        allowed).  A ``<column>_sigma`` column in the data wins.  Columns without a sigma have it
        estimated from their residuals.
    source : str
        Provenance recorded in the table.
    side_signed : bool
        Read ``camber_XX`` as side-signed camber (top outward +) and ``toe_XX`` as toe-in, both to
        the rig's ground (module notes).
    max_degree : int
        Upper bound of ``degree="auto"``.
    confidence : float
        Level of the intervals (default 0.95).

    Returns
    -------
    RigIdentification

    Raises
    ------
    CamberError
        One line naming the file and column (module notes), or an unknown mode / bad degree.
    """
    if isinstance(files_or_data, (list, tuple)):
        by_mode: dict[str, Any] = {}
        for p in files_or_data:
            if not isinstance(p, (str, Path)):
                raise CamberError(f"identify_derivatives: a list holds CSV paths, got {type(p).__name__}")
            mode = sweep_mode(p)
            if mode in by_mode:
                raise CamberError(f"{p}: a second {mode} sweep (also {by_mode[mode]}); give one file per mode")
            by_mode[mode] = p
        files_or_data = by_mode
    if not isinstance(files_or_data, Mapping) or not files_or_data:
        raise CamberError("identify_derivatives: give {mode: CSV path or columns}, e.g. {'bounce': 'bounce.csv', "
                          "'roll': 'roll.csv'}")
    auto = degree == "auto"
    if not auto and not (isinstance(degree, (int, np.integer)) and not isinstance(degree, bool) and degree >= 1):
        raise CamberError(f"identify_derivatives: degree must be an integer >= 1 or 'auto', got {degree!r}")
    if auto and not (isinstance(max_degree, int) and max_degree >= 1):
        raise CamberError(f"identify_derivatives: max_degree must be an integer >= 1, got {max_degree!r}")
    if not 0.0 < confidence < 1.0:
        raise CamberError(f"identify_derivatives: confidence must be between 0 and 1, got {confidence!r}")
    values: dict[str, dict] = {}
    std: dict[str, dict] = {}
    interval: dict[str, dict] = {}
    fits: dict[tuple[str, str, str], ColumnFit] = {}
    wheres = []
    for mode, data in files_or_data.items():
        if mode not in MODES:
            raise one_of("mode", mode, MODES, context="identify_derivatives", sort=False)
        sw = _sweep(data, mode, side_signed, 1 if auto else int(degree))
        wheres.append(f"{mode}: {Path(sw.where).name}")
        for key, y in sw.columns.items():
            q, w = key
            sig = _sigma_for(sigma, sw, key)
            if auto:
                top = max(1, min(max_degree, sw.x.size - 3))
                best = None
                for d in range(1, top + 1):
                    trial = fit_polynomial(sw.x, y, d, sig)
                    if best is None or trial[2]["aicc"] < best[2]["aicc"]:
                        best, deg = trial, d
                coef, cov, st = best
            else:
                deg = int(degree)
                coef, cov, st = fit_polynomial(sw.x, y, deg, sig)
            s1 = float(math.sqrt(max(cov[1, 1], 0.0)))
            k = (_normal_quantile(0.5 + confidence / 2) if sig is not None
                 else student_t_quantile(0.5 + confidence / 2, st["dof"]))
            slope = float(coef[1])
            fit = ColumnFit(q, mode, w, sw.headers.get(key, f"{q}_{w}"), deg, coef, cov, slope, s1,
                            (slope - k * s1, slope + k * s1), int(sw.x.size), int(st["dof"]), st["r2"], st["rms"],
                            st["s"], sig is not None, st["reduced_chi2"], sw.x, y, y - np.polynomial.polynomial.polyval(sw.x, coef),
                            sw.where)
            fits[(q, mode, w)] = fit
            values.setdefault(w, {})[(q, mode)] = slope
            std.setdefault(w, {})[(q, mode)] = s1
            interval.setdefault(w, {})[(q, mode)] = fit.interval
    label = source or "identified from rig sweeps (" + "; ".join(wheres) + ")"
    table = SuspensionDerivatives(values, source=label, operating_point={m: 0.0 for m in files_or_data})
    return RigIdentification(table, std, interval, fits, source=label)


def _normal_quantile(p: float) -> float:
    """Standard normal quantile (0.975 -> 1.95996...), by bisection on ``erfc``."""
    if abs(p - 0.975) < 1e-15:
        return _Z95
    lo, hi = -40.0, 40.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if 0.5 * math.erfc(-mid / math.sqrt(2.0)) < p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


# ------------------------------------------------------------------------------ synthetic rig
def rig_sweep(suspension: Any, mode: str, values: np.ndarray, sigma_length: float = 0.0,
              sigma_angle: float = 0.0, seed: int | np.random.Generator | None = None,
              quantities: tuple[str, ...] = QUANTITIES) -> dict[str, np.ndarray]:
    """A virtual SPMD sweep of a geometry: the body moved in one mode, the tyres on the ground plane.

    Each corner's closure is solved with its contact point on the ground (the ``"ground"`` mode
    of :class:`camber.codegen.kinematics.CompiledCorner`, the solution that
    ``camber.kinematics.suspension_derivatives`` differentiates), at the body poses ``values`` of
    ``mode``; the measured quantities are the outputs of :data:`RIG_OUTPUTS` (table convention:
    ground frame, rotations about +x / +z), plus Gaussian noise.

    Parameters
    ----------
    suspension : camber.kinematics.KinematicSuspension or VehicleGeometry
        Anything with ``.geometry`` and ``.corner(label) -> CompiledCorner`` (compiled corners are
        reused), or a loaded :class:`~camber.symbolic.kinematics.geometry.VehicleGeometry`
        (compiled here).  Needs ``[vehicle] cg``.
    mode : {"bounce", "roll", "pitch", "yaw"}
    values : array_like
        The mode variable along the sweep (m for bounce, rad otherwise).
    sigma_length, sigma_angle : float
        Standard deviation of the noise on lengths (m) and on angles (rad); 0 for exact data.
    seed : int or numpy.random.Generator, optional
    quantities : tuple of str
        Which quantities to record (those a corner has; a front-view corner has no x, steer).

    Returns
    -------
    dict of str to numpy.ndarray
        ``{mode: values, "camber_FL": ..., ...}`` in SI, ready for :func:`identify_derivatives`
        or :func:`write_rig_sweep`.
    """
    from camber.codegen.kinematics import compile_corner
    from camber.symbolic.kinematics.closure import anti_pitch_data
    if mode not in MODES:
        raise one_of("mode", mode, MODES, context="rig_sweep", sort=False)
    geometry = getattr(suspension, "geometry", suspension)
    geometry.require_cg("a rig sweep (the body modes turn about it)")
    x = np.asarray(values, float).ravel()
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    out: dict[str, np.ndarray] = {mode: x.copy()}
    for corner in geometry.corners:
        cc = (suspension.corner(corner.label) if hasattr(suspension, "corner")
              else compile_corner(corner, geometry.cg, anti_pitch_data(geometry, corner)))
        P = cc.params(**{mode: x})
        res = cc.outputs(cc.solve("ground", P), P)
        for q in quantities:
            name = RIG_OUTPUTS[q]
            if name not in res or (corner.kind.planar and q in ("x", "steer")):
                continue
            sd = sigma_angle if QUANTITY_UNITS[q] == "rad" else sigma_length
            y = np.asarray(res[name], float).ravel()
            out[f"{q}_{corner.label}"] = y + (rng.normal(0.0, sd, y.shape) if sd > 0 else 0.0)
    return out


def write_rig_sweep(columns: Mapping[str, np.ndarray], path: str | Path, force: bool = False,
                    comments: tuple[str, ...] = ()) -> Path:
    """Write SI sweep columns as an SPMD-style CSV in rig units (mm and deg, unit-suffixed headers).

    ``bounce`` -> ``bounce_mm``, ``roll`` -> ``roll_deg``, ``camber_FL`` -> ``camber_FL_deg``,
    ``y_FL`` -> ``y_FL_mm``, ``camber_FL_sigma`` -> ``camber_FL_sigma_deg``; written atomically with
    full precision; :func:`read_rig_sweep` and ``camber.io.table.read_table`` read it back in SI.

    Parameters
    ----------
    columns : mapping of str to array_like
        SI columns: a mode variable and ``<quantity>_<wheel>[_sigma]`` columns.
    path : str or Path
    force : bool
        Replace an existing file.
    comments : tuple of str
        ``#`` lines written before the header (provenance).
    """
    names, data = [], []
    for name, col in columns.items():
        m = _QUANTITY_RE.match(name)
        if name in MODE_UNITS:
            si = MODE_UNITS[name]
        elif m and not m["u"]:
            si = "rad" if m["q"] == "toe" else QUANTITY_UNITS[m["q"]]
        else:
            raise CamberError(f"write_rig_sweep: column '{name}' is neither a mode nor <quantity>_<wheel>")
        unit, factor = _DISPLAY[si]
        names.append(f"{name}_{unit}")
        data.append(np.asarray(col, float).ravel() * factor)
    arr = np.column_stack(data)
    with atomic_write(path, force=force) as f:
        for c in comments:
            f.write(f"# {c}\n")
        f.write(",".join(names) + "\n")
        for row in arr:
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    return Path(path)
