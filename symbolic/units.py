"""A small unit table for converting parameter values to SI.

Pure Python, no dependencies beyond the standard library.  A unit string is a product of
*atoms* (``kg``, ``in``, ``lbf``, ...), each optionally raised to an integer power with ``^``,
with at most one ``/``::

    "N/m"   "lbf*s^2/in"   "kg*m^2"   "N*m/deg"   "km/h"   "1/s"   "kg / m^3"   "N·s/mm"

Rules
-----
* ``*`` and ``·`` (also ``⋅``) multiply; whitespace around operators is ignored and whitespace
  between two atoms also multiplies (``"N m"`` is ``"N*m"``).
* ``^n`` raises the preceding atom to the integer power *n* (``"s^2"``, ``"m^-1"``); ``**`` and
  the superscripts ``²`` / ``³`` are accepted too.  ``"s2"`` is *not* ``s^2``.
* Everything after the single ``/`` is the denominator: ``"N*s/m*rad"`` is N·s/(m·rad).  More
  than one ``/`` is rejected as ambiguous.  ``"1/s"`` is allowed.
* ``""``, ``"1"`` and ``"-"`` are dimensionless.
* ``ms`` is the *millisecond* (everywhere in camber: parameter files, CSV suffixes, .tir
  [UNITS]); a speed in metres per second is ``m/s``.
* ``g`` is the *gram*; there is no standard-gravity unit; ``kgf`` is the kilogram-force
  (9.80665 N), ``tonne`` the metric ton (1000 kg), ``atm`` the standard atmosphere (101325 Pa).  ``lb`` is the pound-mass
  (0.45359237 kg), ``lbf`` the pound-force (0.45359237 kg x 9.80665 m/s^2 = 4.4482216152605 N).

Dimensions are tracked over four base units: kg, m, s and **rad**.  Treating the radian as a base
unit (although SI calls it dimensionless) lets the table tell a rotational stiffness ``N*m/rad``
from a torque ``N*m``, a cornering stiffness ``N/rad`` from a force, and ``rad/s`` from ``Hz``.

Each dimension has one canonical SI unit string, returned by :func:`dimension` and by
:func:`to_si`: e.g. ``"N/m"`` for stiffness, ``"N*s/m"`` for damping, ``"kg*m^2"`` for inertia,
``"N*m"`` for torque (and energy: ``"J"`` converts to ``"N*m"``), ``"Pa"`` for pressure, ``"Hz"``
for ``1/s``.  A dimension without a preferred name is written in base units,
``"kg*m/s"`` for instance.  Canonical strings re-parse to themselves with factor exactly 1.

Examples
--------
>>> to_si(1290.0, "lbf/in")
(225913.6174679545, 'N/m')
>>> dimension("lbf*s^2/in")
'kg'
"""

from __future__ import annotations

import math
import re
from functools import lru_cache

from camber.symbolic.errors import CamberError

__all__ = ["to_si", "dimension", "conversion_factor", "known_units", "units_of", "QUANTITY_NAMES"]

#: Dimension exponents over the base units (kg, m, s, rad).
Dim = tuple[int, int, int, int]

_BASE_NAMES: tuple[str, ...] = ("kg", "m", "s", "rad")
_NONE: Dim = (0, 0, 0, 0)
_M: Dim = (1, 0, 0, 0)
_L: Dim = (0, 1, 0, 0)
_T: Dim = (0, 0, 1, 0)
_A: Dim = (0, 0, 0, 1)


def _mul(a: Dim, b: Dim, power: int = 1) -> Dim:
    return (a[0] + power * b[0], a[1] + power * b[1], a[2] + power * b[2], a[3] + power * b[3])


_FORCE: Dim = (1, 1, -2, 0)
_LBF = 0.45359237 * 9.80665  # N, exact by definition of the pound-force
_IN = 0.0254  # m, exact
_FT = 0.3048  # m, exact

#: atom -> (factor to SI, dimension).  SI atoms have factor exactly 1.0.
_ATOMS: dict[str, tuple[float, Dim]] = {
    # SI base and named derived units
    "kg": (1.0, _M),
    "m": (1.0, _L),
    "s": (1.0, _T),
    "rad": (1.0, _A),
    "N": (1.0, _FORCE),
    "Pa": (1.0, (1, -1, -2, 0)),
    "Hz": (1.0, (0, 0, -1, 0)),
    "J": (1.0, (1, 2, -2, 0)),
    "W": (1.0, (1, 2, -3, 0)),
    # mass
    "g": (1e-3, _M),
    "lb": (0.45359237, _M),
    "lbm": (0.45359237, _M),
    "slug": (_LBF / _FT, _M),
    "tonne": (1e3, _M),
    "oz": (0.45359237 / 16.0, _M),
    # length
    "mm": (1e-3, _L),
    "cm": (1e-2, _L),
    "km": (1e3, _L),
    "in": (_IN, _L),
    "ft": (_FT, _L),
    "mi": (1609.344, _L),
    # time
    "ms": (1e-3, _T),
    "min": (60.0, _T),
    "h": (3600.0, _T),
    # angle, angular speed
    "deg": (math.pi / 180.0, _A),
    "rev": (2.0 * math.pi, _A),
    "rpm": (2.0 * math.pi / 60.0, (0, 0, -1, 1)),
    # speed
    "mph": (1609.344 / 3600.0, (0, 1, -1, 0)),
    # force
    "kN": (1e3, _FORCE),
    "mN": (1e-3, _FORCE),
    "lbf": (_LBF, _FORCE),
    "kip": (1e3 * _LBF, _FORCE),
    "ozf": (_LBF / 16.0, _FORCE),
    "kgf": (9.80665, _FORCE),
    "dyn": (1e-5, _FORCE),
    # pressure
    "kPa": (1e3, (1, -1, -2, 0)),
    "MPa": (1e6, (1, -1, -2, 0)),
    "bar": (1e5, (1, -1, -2, 0)),
    "mbar": (1e2, (1, -1, -2, 0)),
    "atm": (101325.0, (1, -1, -2, 0)),
    "psi": (_LBF / _IN**2, (1, -1, -2, 0)),
    # power
    "kW": (1e3, (1, 2, -3, 0)),
}

_DIMENSIONLESS = frozenset({"", "1", "-"})

#: Preferred canonical spellings, first one wins for a dimension.
_PREFERRED: tuple[str, ...] = (
    "kg", "m", "s", "rad", "N", "Pa", "Hz", "W",
    "N*m", "N/m", "N*s/m", "N/rad", "N*m/rad", "N*m*s/rad",
    "kg*m^2", "kg/m^3", "m^2", "m^3", "m/s", "m/s^2", "rad/s", "rad/s^2", "N*s",
)

_FACTOR_RE = re.compile(r"([A-Za-z]+)(?:\^([+-]?\d+))?")


class _UnitError(Exception):
    """Internal: a unit string problem, turned into a CamberError with context."""


def _parse_product(text: str, sign: int, unit: str) -> tuple[float, Dim]:
    factor = 1.0
    dim = _NONE
    for piece in text.split("*"):
        match = _FACTOR_RE.fullmatch(piece)
        if match is None:
            raise _UnitError(f"invalid unit {unit!r} (cannot read {piece!r}; "
                             "write e.g. 'N*s/m', 'kg*m^2')")
        atom, exponent = match.group(1), int(match.group(2) or 1)
        if atom not in _ATOMS:
            detail = "" if atom == unit.strip() else f" (no unit {atom!r})"
            raise _UnitError(f"unknown unit {unit!r}{detail}; known: {', '.join(known_units())}"
                             " (combine with '*', '/', '^')")
        atom_factor, atom_dim = _ATOMS[atom]
        factor *= atom_factor ** (sign * exponent)
        dim = _mul(dim, atom_dim, sign * exponent)
    return factor, dim


@lru_cache(maxsize=512)
def _parse(unit: str) -> tuple[float, Dim]:
    """Return (factor to SI, dimension) of *unit*; raise _UnitError."""
    text = unit.strip()
    if text in _DIMENSIONLESS:
        return 1.0, _NONE
    text = (text.replace("·", "*").replace("⋅", "*").replace("**", "^")
            .replace("²", "^2").replace("³", "^3"))
    text = re.sub(r"\s*([*/^])\s*", r"\1", text)
    text = re.sub(r"\s+", "*", text)
    if text.count("/") > 1:
        raise _UnitError(f"ambiguous unit {unit!r}: use at most one '/', "
                         "everything after it is the denominator (e.g. 'N*s/m*rad')")
    numerator, slash, denominator = text.partition("/")
    if slash and not denominator:
        raise _UnitError(f"invalid unit {unit!r}: nothing after '/'")
    if numerator == "1" and slash:
        factor, dim = 1.0, _NONE
    else:
        factor, dim = _parse_product(numerator, 1, unit)
    if slash:
        den_factor, den_dim = _parse_product(denominator, -1, unit)
        factor *= den_factor
        dim = _mul(dim, den_dim)
    return factor, dim


def _format_dim(dim: Dim) -> str:
    """Canonical SI string of a dimension."""
    if dim == _NONE:
        return ""
    if dim in _CANONICAL:
        return _CANONICAL[dim]

    def join(items: list[tuple[str, int]]) -> str:
        return "*".join(name if e == 1 else f"{name}^{e}" for name, e in items)

    num = [(n, e) for n, e in zip(_BASE_NAMES, dim) if e > 0]
    den = [(n, -e) for n, e in zip(_BASE_NAMES, dim) if e < 0]
    text = join(num) or "1"
    return f"{text}/{join(den)}" if den else text


_CANONICAL: dict[Dim, str] = {}
for _name in _PREFERRED:
    _f, _d = _parse(_name)
    assert _f == 1.0, _name
    _CANONICAL.setdefault(_d, _name)


def _context(where: str, message: str) -> CamberError:
    return CamberError(f"{where}: {message}" if where else message)


def _checked_parse(unit: object, where: str) -> tuple[float, Dim]:
    if not isinstance(unit, str):
        raise _context(where, f"unit must be a string such as 'N/m', got {type(unit).__name__} "
                              f"{unit!r}")
    try:
        return _parse(unit)
    except _UnitError as exc:
        raise _context(where, str(exc)) from None


def known_units() -> tuple[str, ...]:
    """Names of the unit atoms that can be combined into unit strings.

    Returns
    -------
    tuple of str
        The atoms, in table order (SI first).
    """
    return tuple(_ATOMS)


#: A word for the canonical SI units of common quantities, for messages ("a time", "a force").
QUANTITY_NAMES: dict[str, str] = {
    "": "dimensionless", "kg": "mass", "m": "length", "s": "time", "rad": "angle", "N": "force",
    "N*m": "moment", "Pa": "pressure", "m/s": "speed", "m/s^2": "acceleration", "rad/s": "angular speed",
    "Hz": "frequency", "W": "power", "N/m": "stiffness", "N*s/m": "damping", "1/m": "curvature",
    "kg*m^2": "inertia", "N/rad": "cornering stiffness",
}


def units_of(si_unit: str) -> tuple[str, ...]:
    """The unit atoms of one dimension, e.g. ``units_of("m")`` -> ``('m', 'mm', 'cm', 'km', 'in', 'ft', 'mi')``.

    Parameters
    ----------
    si_unit : str
        Any unit string of the dimension wanted (``"m"``, ``"N"``, ``"lbf"``).

    Returns
    -------
    tuple of str
        The atoms of :func:`known_units` with that dimension, in table order.
    """
    dim = _checked_parse(si_unit, "")[1]
    return tuple(a for a, (_, d) in _ATOMS.items() if d == dim)


def conversion_factor(unit: str, *, where: str = "") -> float:
    """Factor that converts a value in *unit* to its canonical SI unit.

    Parameters
    ----------
    unit : str
        Unit string, e.g. ``"lbf/in"``.
    where : str, optional
        Context prefixed to error messages (file, key).

    Returns
    -------
    float
        SI value of one *unit*, e.g. 175.126835... for ``"lbf/in"`` (in N/m).

    Raises
    ------
    CamberError
        If the unit is unknown or malformed.
    """
    return _checked_parse(unit, where)[0]


def to_si(value: float, unit: str, *, where: str = "") -> tuple[float, str]:
    """Convert *value* in *unit* to SI.

    Parameters
    ----------
    value : float
        The value, in *unit*.
    unit : str
        Unit string, e.g. ``"lbf/in"``, ``"N*s/mm"``, ``"deg"``, ``""`` (dimensionless).
    where : str, optional
        Context prefixed to error messages, e.g. ``"car.toml: parameter 'k_s'"``.

    Returns
    -------
    si_value : float
        The value in the canonical SI unit.
    si_unit : str
        The canonical SI unit string, e.g. ``"N/m"``.

    Raises
    ------
    CamberError
        ``"<where>: unknown unit 'furlong'; known: ..."`` for an unknown unit, or a message
        naming the malformed unit string.
    """
    factor, dim = _checked_parse(unit, where)
    si_value = float(value) if factor == 1.0 else float(value) * factor
    return si_value, _format_dim(dim)


def dimension(unit: str, *, where: str = "") -> str:
    """Canonical SI unit string of *unit*.

    Parameters
    ----------
    unit : str
        Unit string, e.g. ``"lbf/in"``.
    where : str, optional
        Context prefixed to error messages.

    Returns
    -------
    str
        E.g. ``dimension("lbf/in") == "N/m"``, ``dimension("N*m/deg") == "N*m/rad"``,
        ``dimension("-") == ""``.

    Raises
    ------
    CamberError
        If the unit is unknown or malformed.
    """
    return _format_dim(_checked_parse(unit, where)[1])
