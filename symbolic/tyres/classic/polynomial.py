"""Maalej's polynomial models: cubic lateral force (3.6)-(3.7), longitudinal (3.13) and aligning
(3.17) forms, and the optional quartic term.

Source: A. Y. Maalej, PhD dissertation, Ohio State University, 1988 (seed 000): Table 3.1
eq. (3.6) and eq. (3.7) (L915, L937-945), eq. (3.13) (L971), eq. (3.17) (L1023), the quartic
suggestion (L1275), Table 3.3 (L1283); digest ``maalej1988_part1.md`` sections 3.5-3.7, 3.9.

::

    F_y = C_0 + C_1 a + C_2 a|a| + C_3 a^3 [+ C_4 a^3 |a|]      (3.6), a = slip angle [deg]
    C_i = A_i0 + A_i1 F_z + A_i2 F_z^2                            (3.7), F_z [lbf], F_y [lbf]
    F_x = A_x + B_x s + C_x s|s| + D_x s^3                        (3.13), s = slip ratio
    M_z = A_z + B_z a + C_z a|a| + D_z a^3                        (3.17), M_z [lbf ft]

Reconstruction choices
----------------------
* Units and axes: lbf, degrees, lbf ft (Fig. 3.5), SAE axes, as Table 3.3.  Lateral:
  Fy = -F_SAE(alpha_SAE = -alpha), so in ISO-W ``Fy(alpha) = -C_0 + C_1 alpha + C_2 alpha|alpha|
  + C_3 alpha^3``: the offset C_0 (conicity/ply-steer-like, section 3.5) changes sign, the odd
  part does not.  Aligning likewise: Mz = -M_SAE(alpha_SAE = -alpha).
* Longitudinal: the thesis fits (3.13) to braking-force data (Appendix A, Fig. 3.4: positive
  forces for braking slip), so (3.13) is read as the braking force F_b(s) of the SAE slip
  s = -kappa and Fx = -F_b (B_x > 0 for a normal tyre; Fx < 0 when braking).
* The coefficients of (3.13) and (3.17) are made quadratic in F_z like (3.7) (the thesis says
  they are obtained "in a similar way as for the lateral force"): A_x = Ax0 + Ax1 Fz + Ax2 Fz^2,
  etc.  No values are printed for them; the builders require a user set.
* The bundled lateral set ``maalej1988_table33_poly.toml`` holds the exact load quadratics
  through Table 3.3's three polynomial rows (derived, not printed; see the file).
* The quartic term (L1275, OCR "... C 3 + C 4 1 S I") is taken as C_4 a^3 |a|, which keeps the
  model odd like the a|a| term (a^4 would be the even alternative); ``quartic=True`` adds it,
  with C_4 = A40 + A41 Fz + A42 Fz^2 (zero in the bundled set: the thesis prints none).
* Every form is a polynomial: finite and C^1 everywhere (C^2 except at zero slip).
"""

from __future__ import annotations

import sympy as sp

from ...errors import CamberError
from ...parameters import Parameter, ParameterSet
from ..base import Fz as FZ, TyreModel, alpha as ALPHA, kappa as KAPPA
from ._common import DEG, FT, LBF, load_bundled, source_symbols

__all__ = ["cubic", "lateral_units", "LONGITUDINAL_UNITS", "ALIGNING_UNITS",
           "polynomial_lateral", "polynomial_longitudinal", "polynomial_aligning"]

_SOURCE = "Maalej (1988), seed 000, section 3.2.2"


def _unit(lbf: int = 0, ft: int = 0, deg: int = 0) -> str:
    """Unit string of lbf^lbf ft^ft deg^deg, e.g. (-1, 1, -1) -> 'ft/lbf*deg'."""
    num, den = [], []
    for atom, power in (("lbf", lbf), ("ft", ft), ("deg", deg)):
        if power:
            (num if power > 0 else den).append(atom if abs(power) == 1 else f"{atom}^{abs(power)}")
    text = "*".join(num) or ("1" if den else "")
    return f"{text}/{'*'.join(den)}" if den else text


def _quadratic_units(names, out_lbf: int, out_ft: int, slip_deg: int) -> dict[str, str]:
    """Units of X0, X1, X2 for each term X of a polynomial in slip whose terms have powers 0..n."""
    units = {}
    for power, letter in enumerate(names):
        for j in range(3):
            units[f"{letter}{j}"] = _unit(out_lbf - j, out_ft, -power * slip_deg)
    return units


def lateral_units(quartic: bool = False) -> dict[str, str]:
    """Source units of the lateral parameters A00..A32 (and A40..A42 with *quartic*).

    Returns
    -------
    dict of str to str
        E.g. ``{'A00': 'lbf', 'A01': '', 'A02': '1/lbf', 'A10': 'lbf/deg', ...}``.
    """
    names = ["A0", "A1", "A2", "A3"] + (["A4"] if quartic else [])
    return _quadratic_units(names, 1, 0, 1)


#: source units of (3.13)'s load quadratics (slip ratio dimensionless, force in lbf)
LONGITUDINAL_UNITS = _quadratic_units(["Ax", "Bx", "Cx", "Dx"], 1, 0, 0)
#: source units of (3.17)'s load quadratics (slip angle in deg, moment in lbf ft)
ALIGNING_UNITS = _quadratic_units(["Az", "Bz", "Cz", "Dz"], 1, 1, 1)


def cubic(x, c0, c1, c2, c3, c4=0):
    """``c0 + c1 x + c2 x|x| + c3 x^3 + c4 x^3|x|`` (the form of (3.6), (3.13), (3.17)).

    Parameters
    ----------
    x : sympy.Expr
        Slip in the source's unit (deg or -).
    c0, c1, c2, c3, c4 : sympy.Expr
        Coefficients in output unit / unit(x)^power.

    Returns
    -------
    sympy.Expr
    """
    return c0 + c1 * x + c2 * x * sp.Abs(x) + c3 * x**3 + c4 * x**3 * sp.Abs(x)


def _coefficient(q: dict, prefix: str, fz_src: sp.Expr) -> sp.Expr:
    return q[f"{prefix}0"] + q[f"{prefix}1"] * fz_src + q[f"{prefix}2"] * fz_src**2   # (3.7)


def _need(parameters, where: str, units: dict) -> ParameterSet:
    if parameters is None:
        raise CamberError(f"{where}: the source prints no constants for this model; pass a "
                          f"ParameterSet with {', '.join(units)}")
    return parameters


def polynomial_lateral(parameters: ParameterSet | None = None, *, quartic: bool = False
                       ) -> TyreModel:
    """Cubic (or quartic) lateral force, Maalej (3.6)-(3.7).

    Parameters
    ----------
    parameters : ParameterSet, optional
        Values (SI) of :func:`lateral_units`: A_i0 [N/rad^i], A_i1 [1/rad^i], A_i2
        [1/(N rad^i)].  Default: the bundled ``maalej1988_table33_poly.toml``.
    quartic : bool
        Add the term C_4 alpha^3 |alpha|; a set without A40..A42 gets them as zeros when it is
        the bundled default (otherwise they are required).

    Returns
    -------
    TyreModel
        ``'polynomial_fy'``; inputs (Fz [N], alpha [rad]); output Fy [N] (ISO-W).
    """
    where = "polynomial_fy"
    if parameters is None:
        parameters = load_bundled("maalej1988_table33_poly.toml")
        if quartic:
            extra = [Parameter(f"A4{j}", 0.0, None, description="quartic coefficient (not printed)",
                               source="Maalej 1988 L1275 suggests the term; no values")
                     for j in range(3)]
            parameters = ParameterSet(parameters.name + "_quartic",
                                      [parameters[k] for k in parameters] + extra,
                                      source=parameters.source)
    units = lateral_units(quartic)
    q = source_symbols(parameters, units, where)
    fz_lb = FZ / LBF
    a = -ALPHA / DEG                                   # SAE slip angle [deg]
    c = [_coefficient(q, f"A{i}", fz_lb) for i in range(5 if quartic else 4)]
    fy_sae_lb = cubic(a, *c)                           # (3.6) [lbf]
    fy = -fy_sae_lb * LBF                              # ISO-W [N]
    return TyreModel(
        name=where, inputs=(FZ, ALPHA), parameters=parameters, outputs={"Fy": fy},
        description=("Maalej (1988) cubic lateral force (3.6) with load-quadratic coefficients "
                     "(3.7), deg/lbf/SAE inside" + ("; with the quartic term C4 a^3|a|" if quartic
                                                    else "") + "."),
        source=_SOURCE + " (eqs. 3.6-3.7, Table 3.3)", options={"quartic": quartic})


def polynomial_longitudinal(parameters: ParameterSet | None = None) -> TyreModel:
    """Polynomial longitudinal force, Maalej (3.13), as a braking force of the SAE slip ratio.

    Parameters
    ----------
    parameters : ParameterSet
        Required; :data:`LONGITUDINAL_UNITS` (Ax0 [N], Ax1 [-], Ax2 [1/N], same for Bx, Cx, Dx),
        values SI.

    Returns
    -------
    TyreModel
        ``'polynomial_fx'``; inputs (Fz [N], kappa [-]); output Fx [N] (ISO-W).
    """
    where = "polynomial_fx"
    q = source_symbols(_need(parameters, where, LONGITUDINAL_UNITS), LONGITUDINAL_UNITS, where)
    fz_lb = FZ / LBF
    s = -KAPPA                                         # SAE slip ratio, positive braking
    c = [_coefficient(q, name, fz_lb) for name in ("Ax", "Bx", "Cx", "Dx")]
    braking_lb = cubic(s, *c)                          # (3.13) [lbf]
    return TyreModel(
        name=where, inputs=(FZ, KAPPA), parameters=parameters, outputs={"Fx": -braking_lb * LBF},
        description="Maalej (1988) polynomial longitudinal force (3.13), braking force of s = -kappa.",
        source=_SOURCE + " (eq. 3.13)")


def polynomial_aligning(parameters: ParameterSet | None = None) -> TyreModel:
    """Polynomial aligning moment, Maalej (3.17).

    Parameters
    ----------
    parameters : ParameterSet
        Required; :data:`ALIGNING_UNITS` (Az0 [N m], Az1 [m], Az2 [m/N], Bz0 [N m/rad], ...),
        values SI.

    Returns
    -------
    TyreModel
        ``'polynomial_mz'``; inputs (Fz [N], alpha [rad]); output Mz [N m] (ISO-W).
    """
    where = "polynomial_mz"
    q = source_symbols(_need(parameters, where, ALIGNING_UNITS), ALIGNING_UNITS, where)
    fz_lb = FZ / LBF
    a = -ALPHA / DEG
    c = [_coefficient(q, name, fz_lb) for name in ("Az", "Bz", "Cz", "Dz")]
    mz_sae = cubic(a, *c)                              # (3.17) [lbf ft]
    return TyreModel(
        name=where, inputs=(FZ, ALPHA), parameters=parameters,
        outputs={"Mz": -mz_sae * LBF * FT},
        description="Maalej (1988) polynomial aligning moment (3.17), deg/lbf ft/SAE inside.",
        source=_SOURCE + " (eq. 3.17)")
