"""Shared helpers of the classic tyre models: exact unit factors, bundled sets, regularisation.

Every classic model is evaluated in its source's units and axes, with SI/ISO-W symbols outside:
the builder converts the standard inputs to the source's units (``Fz / LBF`` is the load in lbf,
``alpha / DEG`` the angle in degrees), converts each SI parameter symbol back to the unit the
source prints it in (``symbol / exact_factor(unit)``), writes the source's formula as printed and
converts the result back to SI.  The factors are exact SymPy numbers (``LBF`` is exactly
0.45359237 x 9.80665 N), so SymPy cancels them wherever a formula is dimensionally homogeneous;
:func:`exact_factor` agrees with :func:`camber.symbolic.units.conversion_factor` for every unit
used here (tested).
"""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path
from typing import Mapping

import sympy as sp

from ...errors import CamberError
from ...parameters import Parameter, ParameterSet

__all__ = ["LBF", "INCH", "FT", "DEG", "PSI", "exact_factor", "bundled_path", "load_bundled",
           "source_symbols", "reg_sqrt", "smooth_pos", "lagrange3", "merge_sets", "EPS"]

#: pound-force in newtons, exact (0.45359237 kg x 9.80665 m/s^2)
LBF = sp.Rational(45359237, 10**8) * sp.Rational(980665, 10**5)
#: inch and foot in metres, exact
INCH = sp.Rational(254, 10**4)
FT = sp.Rational(3048, 10**4)
#: degree in radians, exact
DEG = sp.pi / 180
#: pound-force per square inch in pascals, exact
PSI = LBF / INCH**2

#: default regularisation constant of :func:`reg_sqrt` and :func:`smooth_pos`, in the units of
#: the quantity regularised (each model documents the constant it uses and its units)
EPS = sp.Rational(1, 10**9)

_EXACT: dict[str, sp.Expr] = {
    "N": sp.S.One, "m": sp.S.One, "s": sp.S.One, "rad": sp.S.One, "Pa": sp.S.One, "kg": sp.S.One,
    "lbf": LBF, "in": INCH, "ft": FT, "deg": DEG, "psi": PSI,
}
_ATOM = re.compile(r"([A-Za-z]+)(?:\^([+-]?\d+))?")


def exact_factor(unit: str) -> sp.Expr:
    """Exact SI value of one *unit* (a unit string of :mod:`camber.symbolic.units`).

    Parameters
    ----------
    unit : str
        E.g. ``"lbf/deg"``, ``"1/lbf*deg^2"`` (everything after ``/`` is the denominator),
        ``""`` for dimensionless.  Only the atoms N, m, s, rad, Pa, kg, lbf, in, ft, deg, psi.

    Returns
    -------
    sympy.Expr
        E.g. ``exact_factor("lbf/deg") == LBF * 180 / pi`` (N/rad per lbf/deg).

    Raises
    ------
    CamberError
        For an atom outside the table or a malformed string.
    """
    text = unit.strip().replace(" ", "")
    if text in ("", "1", "-"):
        return sp.S.One
    numerator, _, denominator = text.partition("/")
    factor = sp.S.One
    for part, sign in ((numerator, 1), (denominator, -1)):
        if not part or part == "1":
            continue
        for piece in part.split("*"):
            match = _ATOM.fullmatch(piece)
            if match is None or match.group(1) not in _EXACT:
                raise CamberError(f"classic tyres: no exact factor for unit {unit!r}")
            factor *= _EXACT[match.group(1)] ** (sign * int(match.group(2) or 1))
    return factor


def bundled_path(filename: str) -> Path:
    """Path of a bundled tyre parameter file ``camber/data/params/tyres/<filename>``."""
    return Path(str(resources.files("camber.data") / "params" / "tyres" / filename))


def load_bundled(filename: str) -> ParameterSet:
    """Read a bundled tyre parameter set (values converted to SI by the TOML reader).

    Parameters
    ----------
    filename : str
        File name under ``camber/data/params/tyres/``.

    Returns
    -------
    ParameterSet
    """
    return ParameterSet.from_toml(bundled_path(filename))


def source_symbols(parameters: ParameterSet, units: Mapping[str, str], where: str
                   ) -> dict[str, sp.Expr]:
    """Check *parameters* and return each parameter in its source unit, as an expression.

    Parameters
    ----------
    parameters : ParameterSet
        The set (values SI).
    units : mapping of str to str
        ``{name: source unit}``, e.g. ``{"A0": "lbf/rad"}``; the set must hold every name with a
        unit of the same dimension (or an unspecified unit).
    where : str
        Model name for error messages.

    Returns
    -------
    dict of str to sympy.Expr
        ``{name: Symbol(name, real=True) / exact_factor(unit)}``: the SI symbol expressed in the
        source unit.

    Raises
    ------
    CamberError
        For a missing parameter or a wrong dimension (from :meth:`ParameterSet.require`).
    """
    if not isinstance(parameters, ParameterSet):
        raise CamberError(f"{where}: parameters must be a ParameterSet, got "
                          f"{type(parameters).__name__}")
    parameters.require(dict(units), where=where)
    return {name: sp.Symbol(name, real=True) / exact_factor(unit) for name, unit in units.items()}


def reg_sqrt(x2: sp.Expr, eps: sp.Expr = EPS) -> sp.Expr:
    """``sqrt(x2 + eps**2)``: a square root that is smooth and positive where ``x2 = 0``.

    Parameters
    ----------
    x2 : sympy.Expr
        Non-negative argument (a sum of squares), in some unit u^2.
    eps : sympy.Expr
        Regularisation, in u; the result differs from ``sqrt(x2)`` by at most ``eps``.
    """
    return sp.sqrt(x2 + eps**2)


def smooth_pos(x: sp.Expr, eps: sp.Expr = EPS) -> sp.Expr:
    """``(x + sqrt(x**2 + eps**2)) / 2``: a smooth positive stand-in for ``max(x, 0)``.

    Equal to ``x`` to a relative ``eps**2 / (4 x**2)`` for ``x >> eps``; ``eps / 2`` at ``x = 0``.
    """
    return (x + sp.sqrt(x**2 + eps**2)) / 2


def lagrange3(x: sp.Expr, nodes, values) -> sp.Expr:
    """The quadratic in *x* through three points ``(nodes[i], values[i])`` (Lagrange form).

    Parameters
    ----------
    x : sympy.Expr
        Abscissa (e.g. the load in lbf).
    nodes, values : sequences of three sympy.Expr
        Distinct abscissae (same unit as *x*) and the ordinates.
    """
    total = sp.S.Zero
    for i in range(3):
        term = values[i]
        for j in range(3):
            if j != i:
                term = term * (x - nodes[j]) / (nodes[i] - nodes[j])
        total += term
    return total


def merge_sets(name: str, *sets: ParameterSet, source: str = "") -> ParameterSet:
    """One ParameterSet holding the parameters of *sets* (equal duplicates kept once).

    Raises
    ------
    CamberError
        If two sets hold different parameters of the same name.
    """
    merged: dict[str, Parameter] = {}
    for pset in sets:
        for key in pset:
            parameter = pset[key]
            if key in merged and merged[key] != parameter:
                raise CamberError(f"{name}: parameter {key!r} differs between the combined sets")
            merged.setdefault(key, parameter)
    return ParameterSet(name, merged.values(), source=source)
