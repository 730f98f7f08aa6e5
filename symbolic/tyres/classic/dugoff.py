"""Dugoff's combined-slip model, Maalej (3.1)-(3.2), with friction reduced by sliding speed.

Source: A. Y. Maalej, PhD dissertation, Ohio State University, 1988 (seed 000), Table 3.1
eq. (3.1) and eq. (3.2) (L867-869, L891-897), after Dugoff et al. [13, 14]; digest
``maalej1988_part1.md`` section 3.2.  SAE axes, any consistent units (SI here)::

    F_y = -C_y tan(a) f(lam) / (1 - s)                          (3.1)
    F_x = -C_x s f(lam) / (1 - s)                               (3.2)
    lam = mu F_z (1 - s) / (2 sqrt((C_x s)^2 + (C_y tan a)^2))  (Table 3.1)
    f(lam) = (2 - lam) lam  if lam < 1,  1  otherwise
    mu = mu0 (1 - eps V sqrt(s^2 + tan^2 a))                    (Table 3.1)

Reconstruction choices
----------------------
* Axes: s = -kappa (SAE slip ratio, positive braking), alpha_SAE = -alpha, Fy = -Fy_SAE, Fx as
  (3.2) (x forward in both systems): Fx = C_x kappa f / (1 + kappa), Fy = -C_y tan(alpha) f /
  (1 + kappa).  V is the wheel-centre speed |vx|.
* **Locked wheel.**  f(lam)/(1 - s) is written without dividing by 1 - s:
  ``f(lam)/(1 - s) = (2 - min(lam, 1)) mu F_z / max(2 D, (1 - s) mu F_z)`` with D the root in
  lam; identical to the printed form wherever 1 - s > 0 (tested), and finite at s = 1
  (kappa = -1), where it gives the sliding limit F = -mu F_z (C_x s, C_y tan a) / D.
* **Zero slip.**  D = sqrt((C_x s)^2 + (C_y tan a)^2 + eps_F^2) with eps_F = 1e-6 N, so lam is
  finite (and huge, f = 1) at kappa = alpha = 0 and the forces are the linear model there.  The
  root in mu is regularised by 1e-9 (dimensionless) so mu is smooth at zero slip.
* mu is clipped at zero (``max(0, ...)``) so that a very large sliding speed cannot reverse the
  forces (Dugoff's linear reduction would turn negative beyond eps V sqrt(.) = 1).
* No fitted Dugoff constants are printed; the bundled ``dugoff_illustrative.toml`` is
  illustrative (see the file).
* Requires Fz >= 0.
"""

from __future__ import annotations

import sympy as sp

from ...parameters import ParameterSet
from ..base import Fz as FZ, TyreModel, alpha as ALPHA, kappa as KAPPA, vx as VX
from ._common import load_bundled, reg_sqrt, source_symbols

__all__ = ["dugoff", "dugoff_f", "UNITS", "EPS_FORCE", "EPS_SLIP"]

#: parameter units (SI: the model is written in any consistent units)
UNITS = {"C_x": "N", "C_y": "N/rad", "mu0": "", "eps": "s/m"}
#: regularisation of the root in lambda [N]
EPS_FORCE = sp.Rational(1, 10**6)
#: regularisation of the sliding-slip root in mu [-]
EPS_SLIP = sp.Rational(1, 10**9)


def dugoff_f(lam):
    """Dugoff's saturation ``f(lam) = (2 - lam) lam`` for ``lam < 1``, else 1 (Table 3.1).

    Parameters
    ----------
    lam : sympy.Expr
        The dimensionless ratio lambda.

    Returns
    -------
    sympy.Piecewise
        Continuous with a continuous first derivative at lam = 1.
    """
    return sp.Piecewise(((2 - lam) * lam, lam < 1), (sp.S.One, True))


def dugoff(parameters: ParameterSet | None = None) -> TyreModel:
    """Dugoff's tyre model (3.1)-(3.2) with speed-dependent friction.

    Parameters
    ----------
    parameters : ParameterSet, optional
        C_x [N] (longitudinal stiffness per unit slip), C_y [N/rad] (cornering stiffness),
        mu0 [-] (friction at zero sliding speed), eps [s/m] (friction reduction per unit
        sliding speed).  Default: the bundled illustrative set ``dugoff_illustrative.toml``.

    Returns
    -------
    TyreModel
        ``'dugoff'``; inputs (Fz [N], kappa [-], alpha [rad], vx [m/s]); outputs Fx, Fy [N]
        (ISO-W), plus ``lambda`` [-] and ``mu`` [-].
    """
    where = "dugoff"
    if parameters is None:
        parameters = load_bundled("dugoff_illustrative.toml")
    q = source_symbols(parameters, UNITS, where)
    Cx, Cy, mu0, eps = q["C_x"], q["C_y"], q["mu0"], q["eps"]
    s = -KAPPA                                 # SAE slip ratio, positive braking
    tan_a = sp.tan(-ALPHA)                     # tan(alpha_SAE)
    sliding = sp.Abs(VX) * reg_sqrt(s**2 + tan_a**2, EPS_SLIP)           # V sqrt(s^2 + tan^2 a)
    mu = mu0 * sp.Max(0, 1 - eps * sliding)                             # Table 3.1, clipped
    D = reg_sqrt((Cx * s)**2 + (Cy * tan_a)**2, EPS_FORCE)
    mu_fz = mu * FZ
    lam = mu_fz * (1 - s) / (2 * D)                                     # Table 3.1
    f_over = (2 - sp.Min(lam, 1)) * mu_fz / sp.Max(2 * D, (1 - s) * mu_fz)   # = f(lam) / (1 - s)
    fx_sae = -Cx * s * f_over                                           # (3.2)
    fy_sae = -Cy * tan_a * f_over                                       # (3.1)
    return TyreModel(
        name=where, inputs=(FZ, KAPPA, ALPHA, VX), parameters=parameters,
        outputs={"Fx": fx_sae, "Fy": -fy_sae, "lambda": lam, "mu": mu},
        description=("Dugoff (Maalej 1988, eqs. 3.1-3.2) with friction reduced by sliding speed; "
                     "combined slip; SAE inside, ISO-W outside; finite at the locked wheel."),
        source="Maalej (1988), seed 000, Table 3.1 eq. (3.1), eq. (3.2); Dugoff et al. [13, 14]")
