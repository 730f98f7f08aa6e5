"""Segel's (1972) lateral force model, Maalej (3.3)-(3.4): HVOSM-type cubic saturation.

Source: A. Y. Maalej, PhD dissertation, Ohio State University, 1988 (seed 000), Table 3.1
eq. (3.3) and eq. (3.4) (L881-905), after Segel [6], [16]; digest ``maalej1988_part1.md``
section 3.3.  SAE axes, lbf, slip angle in radians (C_y per radian)::

    C_y = A0 + A1 F_z - (A1/A2) F_z^2                                     (3.4)
    s_i = (A1 F_z (F_z - A2) - A0 A2) a / (A2 mu_y F_z)   (= -C_y a / (mu_y F_z))
    F_y = g(s_i) mu_y F_z                                                  (3.3)
    g(s) = s - s|s|/3 + s^3/27  for |s| < 3,   sign(s)  otherwise

Reconstruction choices
----------------------
* The OCR prints the cubic term of g as "(1/27) s^2" and the saturated branch as "|s_i|/s_i";
  s^3 is the reading with g(+-3) = +-1 and g'(+-3) = 0 (C^1 saturation; tested), and
  ``sign(s)`` is |s|/s without the 0/0.
* Axes: alpha_SAE = -alpha, Fy = -F_SAE, so Fy = -mu_y F_z g(C_y alpha / (mu_y F_z)), slope
  -C_y at zero slip (positive alpha gives negative Fy).
* Units: the builder converts F_z to lbf and A0 [lbf/rad], A2 [lbf] back to source units, evaluates
  (3.3)-(3.4) as printed and converts F_y back to N.
* The bundled ``segel_illustrative.toml`` is illustrative: Calspan Table 2's A0, A1, A2 (the same
  stiffness law, seed 002) and mu_y = 0.85.
* Requires F_z > 0 (s_i divides by F_z).
"""

from __future__ import annotations

import sympy as sp

from ...parameters import ParameterSet
from ..base import Fz as FZ, TyreModel, alpha as ALPHA
from ._common import LBF, load_bundled, source_symbols

__all__ = ["segel", "segel_g", "UNITS"]

#: source units of the parameters
UNITS = {"A0": "lbf/rad", "A1": "1/rad", "A2": "lbf", "mu_y": ""}


def segel_g(s):
    """Segel's saturation function g(s) of the normalised slip (Table 3.1).

    Parameters
    ----------
    s : sympy.Expr
        Normalised slip s_i [-].

    Returns
    -------
    sympy.Piecewise
        ``s - s|s|/3 + s^3/27`` for ``|s| < 3``, else ``sign(s)``; odd, g(1) = 19/27.
    """
    return sp.Piecewise((s - s * sp.Abs(s) / 3 + s**3 / 27, sp.Abs(s) < 3), (sp.sign(s), True))


def segel(parameters: ParameterSet | None = None) -> TyreModel:
    """Segel's lateral force (3.3) with the quadratic cornering-stiffness law (3.4).

    Parameters
    ----------
    parameters : ParameterSet, optional
        A0 [N/rad], A1 [1/rad], A2 [N], mu_y [-] (SI values).  Default: the bundled
        illustrative ``segel_illustrative.toml``.

    Returns
    -------
    TyreModel
        ``'segel'``; inputs (Fz [N], alpha [rad]); output Fy [N] (ISO-W) and the cornering
        stiffness ``C_y`` [N/rad] (positive; dFy/dalpha = -C_y at alpha = 0).
    """
    where = "segel"
    if parameters is None:
        parameters = load_bundled("segel_illustrative.toml")
    q = source_symbols(parameters, UNITS, where)
    A0, A1, A2, mu_y = q["A0"], q["A1"], q["A2"], q["mu_y"]
    fz_lb = FZ / LBF
    a_sae = -ALPHA                                                    # [rad]
    s_i = (A1 * fz_lb * (fz_lb - A2) - A0 * A2) * a_sae / (A2 * mu_y * fz_lb)   # Table 3.1
    fy_sae_lb = segel_g(s_i) * mu_y * fz_lb                           # (3.3) [lbf]
    c_y_lb = A0 + A1 * fz_lb - (A1 / A2) * fz_lb**2                   # (3.4) [lbf/rad]
    return TyreModel(
        name=where, inputs=(FZ, ALPHA), parameters=parameters,
        outputs={"Fy": -fy_sae_lb * LBF, "C_y": c_y_lb * LBF},
        description=("Segel (1972) lateral force, Maalej (1988) eqs. (3.3)-(3.4): cubic "
                     "saturation of the normalised slip; lbf, rad, SAE inside."),
        source="Maalej (1988), seed 000, Table 3.1 eq. (3.3), eq. (3.4); Segel [6], [16]")
