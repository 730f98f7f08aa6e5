"""The HCVHP two-line longitudinal friction model, Maalej (3.11)-(3.12).

Source: A. Y. Maalej, PhD dissertation, Ohio State University, 1988 (seed 000), eqs. (3.11) and
(3.12) (L957-969), Fig. 3.3; digest ``maalej1988_part1.md`` section 3.6::

    F_x = mu_x(s) F_z                                   (3.11)
    mu_x = m1 s           for s < s_p                   (3.12)
         = m2 s + mu0     for s >= s_p

Reconstruction choices
----------------------
* Natural parametrisation (digest [EXT]): peak mu_p at s_p and sliding mu_s at s = 1, so
  m1 = mu_p / s_p, m2 = (mu_s - mu_p) / (1 - s_p), mu0 = mu_p - m2 s_p (OCR "Uq" read as mu0).
  The curve is continuous at s_p (value mu_p) with a slope jump there, as the thesis says.
* (3.11)-(3.12) give the braking force for braking slip s = -kappa >= 0 (Fig. 3.3).  camber
  extends it oddly to driving slip (mu_x(-s) = -mu_x(s)) and returns Fx = -mu_x(s) Fz, so
  Fx = -mu_p Fz at the braking peak and Fx = -mu_s Fz locked (kappa = -1).
* For |s| > 1 the second line is continued (it is not clipped).
"""

from __future__ import annotations

import sympy as sp

from ...parameters import ParameterSet
from ..base import Fz as FZ, TyreModel, kappa as KAPPA
from ._common import load_bundled, source_symbols

__all__ = ["hcvhp", "hcvhp_mu", "UNITS"]

#: parameter units (all dimensionless)
UNITS = {"mu_p": "", "s_p": "", "mu_s": ""}


def hcvhp_mu(s, mu_p, s_p, mu_s):
    """Two-line friction coefficient mu_x(s) of (3.12), extended oddly to s < 0.

    Parameters
    ----------
    s : sympy.Expr
        SAE slip ratio [-] (positive braking).
    mu_p, s_p, mu_s : sympy.Expr
        Peak friction [-], slip at the peak [-] (0 < s_p < 1), sliding friction at s = 1 [-].

    Returns
    -------
    sympy.Piecewise
        mu_x [-], odd in s.
    """
    m1 = mu_p / s_p
    m2 = (mu_s - mu_p) / (1 - s_p)
    mu0 = mu_p - m2 * s_p
    return sp.Piecewise((m1 * s, sp.Abs(s) < s_p), (sp.sign(s) * (m2 * sp.Abs(s) + mu0), True))


def hcvhp(parameters: ParameterSet | None = None) -> TyreModel:
    """HCVHP two-line longitudinal force (3.11)-(3.12).

    Parameters
    ----------
    parameters : ParameterSet, optional
        mu_p, s_p, mu_s [-].  Default: the bundled illustrative ``hcvhp_illustrative.toml``.

    Returns
    -------
    TyreModel
        ``'hcvhp'``; inputs (Fz [N], kappa [-]); output Fx [N] (ISO-W) and ``mu_x`` [-]
        (the braking-positive coefficient of the source).
    """
    where = "hcvhp"
    if parameters is None:
        parameters = load_bundled("hcvhp_illustrative.toml")
    q = source_symbols(parameters, UNITS, where)
    s = -KAPPA
    mu_x = hcvhp_mu(s, q["mu_p"], q["s_p"], q["mu_s"])          # (3.12)
    return TyreModel(
        name=where, inputs=(FZ, KAPPA), parameters=parameters,
        outputs={"Fx": -mu_x * FZ, "mu_x": mu_x},                # (3.11), braking force -> ISO-W
        description=("HCVHP two-line longitudinal friction (Maalej 1988, eqs. 3.11-3.12) with "
                     "peak mu_p at s_p and sliding mu_s at s = 1; odd in slip."),
        source="Maalej (1988), seed 000, eqs. (3.11)-(3.12), Fig. 3.3")
