"""Combined braking and cornering, Maalej section 3.2.3: friction ellipse (3.18), shaping function
(3.19) and friction cake (3.20)-(3.22).

Source: A. Y. Maalej, PhD dissertation, Ohio State University, 1988 (seed 000), L1103-1139,
Figs. 3.6-3.8; digest ``maalej1988_part1.md`` section 3.8.  Each function takes pure-slip
expressions (SI, ISO-W) and returns combined ones::

    friction ellipse (3.18):  F_y = F_y0 sqrt(1 - (F_x / F_x,max)^2)
    shaping function (3.19):  F_y(a, s) = F_y(a, 0) g(s),  g tabulated, linearly interpolated
    friction cake (3.20)-(3.22):  F_y / a = F_x / s = R / k,  R^2 = F_x^2 + F_y^2,
                                  k^2 = a^2 + s^2,  R = R(k) one basic curve

Reconstruction choices
----------------------
* Ellipse: F_x is the longitudinal force, F_x,max the largest longitudinal force at the actual
  load (positive), F_y0 the pure lateral force; F_x is returned unchanged.  The root is taken of
  ``max(0, 1 - (F_x/F_x,max)^2) + 1e-18`` so the force is zero (not NaN) beyond the ellipse and
  the derivative stays finite; the 1e-18 does not change a double-precision result at F_x = 0.
* Shaping: the table of L1119 verbatim, including the abscissa printed ".21" (possibly 0.20 in
  the original).  g is evaluated at |s| (the table covers braking slip 0..1; camber uses the same
  g for driving slip) and held at g(1) = 0.18 beyond |s| = 1.
* Cake: the printed resolution (3.22), F_x = R sin(b), F_y = R cos(b) with b = arctan(a/s),
  contradicts (3.20) (it swaps the components).  camber uses the consistent form F_x = R s/k,
  F_y = R a/k (b = arctan(s/a)).  The basic curve R(k) is a magnitude of the braking-positive,
  lateral-positive thesis data (Fig. 3.6), a in radians; in ISO-W: s = -kappa,
  Fx = -R s/k = R kappa/k, Fy = -R alpha/k.  k = sqrt(alpha^2 + kappa^2 + 1e-18) so the
  resolution is finite at zero slip (R(k)/k -> the slope of R at 0).
"""

from __future__ import annotations


import sympy as sp

from ...errors import CamberError, one_of
from ..base import STANDARD_INPUTS, TyreModel, alpha as ALPHA, kappa as KAPPA
from ._common import merge_sets, reg_sqrt

__all__ = ["SHAPING_TABLE", "friction_ellipse", "shaping_g", "shaping_function", "friction_cake",
           "combine_models", "TREATMENTS"]

#: side-force shaping function of Maalej L1119 (slip, g), verbatim
SHAPING_TABLE = tuple((sp.Rational(s), sp.Rational(g)) for s, g in (
    ("0", "1.00"), ("0.05", "0.99"), ("0.10", "0.97"), ("0.15", "0.93"), ("0.21", "0.86"),
    ("0.30", "0.72"), ("0.40", "0.56"), ("0.60", "0.34"), ("0.80", "0.25"), ("1.00", "0.18")))

TREATMENTS = ("ellipse", "shaping")
_EPS = sp.Rational(1, 10**9)


def friction_ellipse(Fx, Fy0, Fx_max) -> dict:
    """Friction ellipse (3.18): reduce the pure lateral force by the longitudinal force.

    Parameters
    ----------
    Fx : sympy.Expr
        Longitudinal force [N] (either sign).
    Fy0 : sympy.Expr
        Lateral force at zero longitudinal slip [N], at the actual load and slip angle.
    Fx_max : sympy.Expr
        Largest longitudinal force at the actual load [N], positive.

    Returns
    -------
    dict
        ``{'Fx': Fx, 'Fy': Fy0 sqrt(1 - (Fx/Fx_max)^2)}`` [N] (zero beyond the ellipse).
    """
    inside = sp.Max(0, 1 - (Fx / Fx_max)**2)
    return {"Fx": Fx, "Fy": Fy0 * reg_sqrt(inside, _EPS)}


def shaping_g(s, table=SHAPING_TABLE):
    """The tabulated shaping function g(s), linearly interpolated (Piecewise).

    Parameters
    ----------
    s : sympy.Expr
        Slip ratio magnitude [-] (>= 0; below the first node the first segment is extended).
    table : sequence of (s_i, g_i)
        Nodes in increasing s; default :data:`SHAPING_TABLE`.

    Returns
    -------
    sympy.Piecewise
        g [-]; constant g_last beyond the last node.
    """
    nodes = [(sp.sympify(a), sp.sympify(b)) for a, b in table]
    if len(nodes) < 2 or any(nodes[i + 1][0] <= nodes[i][0] for i in range(len(nodes) - 1)):
        raise CamberError("shaping_g: the table needs at least two nodes in increasing slip")
    pieces = []
    for (s0, g0), (s1, g1) in zip(nodes[:-1], nodes[1:]):
        pieces.append((g0 + (g1 - g0) * (s - s0) / (s1 - s0), s < s1))
    pieces.append((nodes[-1][1], True))
    return sp.Piecewise(*pieces)


def shaping_function(Fy0, kappa_expr=KAPPA, Fx=None, table=SHAPING_TABLE) -> dict:
    """Shaping function (3.19): ``Fy(alpha, s) = Fy(alpha, 0) g(|s|)``.

    Parameters
    ----------
    Fy0 : sympy.Expr
        Pure lateral force [N].
    kappa_expr : sympy.Expr, optional
        Longitudinal slip [-] (ISO-W; s = -kappa); default the standard input.
    Fx : sympy.Expr, optional
        Longitudinal force [N], returned unchanged.
    table : sequence of (s_i, g_i), optional

    Returns
    -------
    dict
        ``{'Fy': ..., 'Fx': Fx}`` [N] (``'Fx'`` only if given).
    """
    out = {"Fy": Fy0 * shaping_g(sp.Abs(kappa_expr), table)}
    if Fx is not None:
        out["Fx"] = Fx
    return out


def friction_cake(R, kappa_expr=KAPPA, alpha_expr=ALPHA, k_symbol=None) -> dict:
    """Friction cake (3.20)-(3.22), consistent resolution ``Fx = R s/k``, ``Fy = R alpha/k``.

    Parameters
    ----------
    R : callable or sympy.Expr
        The basic curve R(k) [N] (a positive magnitude): a callable ``k -> expr``, or an
        expression in *k_symbol*.
    kappa_expr, alpha_expr : sympy.Expr, optional
        Longitudinal slip [-] (ISO-W) and slip angle [rad]; default the standard inputs.
    k_symbol : sympy.Symbol, optional
        The variable of *R* when it is an expression.

    Returns
    -------
    dict
        ``{'Fx', 'Fy'}`` [N] (ISO-W), ``'R'`` [N] and the resultant slip ``'k'`` [-].
    """
    s = -kappa_expr                                            # SAE slip, positive braking
    k = reg_sqrt(alpha_expr**2 + s**2, _EPS)                   # (3.21)
    if callable(R) and not isinstance(R, sp.Basic):
        r = R(k)
    elif isinstance(R, sp.Basic):
        if k_symbol is None:
            raise CamberError("friction_cake: give k_symbol, the variable of the basic curve R")
        r = R.xreplace({k_symbol: k})
    else:
        raise CamberError(f"friction_cake: R must be a callable or a SymPy expression, got "
                          f"{type(R).__name__}")
    braking = r * s / k                                        # (3.20): F_x / s = R / k
    lateral = r * alpha_expr / k                               # (3.20): F_y / a = R / k
    return {"Fx": -braking, "Fy": -lateral, "R": r, "k": k}


def combine_models(fx_model: TyreModel, fy_model: TyreModel, treatment: str = "ellipse", *,
                   Fx_max=None, table=SHAPING_TABLE, name: str = "") -> TyreModel:
    """Combine a pure longitudinal and a pure lateral model by the ellipse or shaping function.

    Parameters
    ----------
    fx_model, fy_model : TyreModel
        Models with an ``Fx`` and an ``Fy`` output.
    treatment : {'ellipse', 'shaping'}
    Fx_max : sympy.Expr
        For 'ellipse': the largest longitudinal force at the load [N] (e.g. ``mu_p * Fz``).
    table : sequence of (s_i, g_i), optional
        For 'shaping'.
    name : str, optional
        Model name (default ``'<fx>+<fy>_<treatment>'``).

    Returns
    -------
    TyreModel
        Outputs Fx, Fy [N] (ISO-W); the merged parameter set.

    Raises
    ------
    CamberError
        For an unknown treatment, a missing output or Fx_max, or conflicting parameters.
    """
    if treatment not in TREATMENTS:
        raise one_of("combined-slip treatment", str(treatment), TREATMENTS, sort=False)
    name = name or f"{fx_model.name}+{fy_model.name}_{treatment}"
    if "Fx" not in fx_model.outputs or "Fy" not in fy_model.outputs:
        raise CamberError(f"{name}: need a model with Fx and a model with Fy")
    fx, fy0 = fx_model.outputs["Fx"], fy_model.outputs["Fy"]
    if treatment == "ellipse":
        if Fx_max is None:
            raise CamberError(f"{name}: the friction ellipse needs Fx_max (an expression in N)")
        out = friction_ellipse(fx, fy0, Fx_max)
    else:
        out = shaping_function(fy0, KAPPA, fx, table)
    used = set(fx_model.inputs) | set(fy_model.inputs) | {KAPPA}
    inputs = tuple(s for s in STANDARD_INPUTS if s in used)
    return TyreModel(
        name=name, inputs=inputs,
        parameters=merge_sets(name, fx_model.parameters, fy_model.parameters),
        outputs={"Fx": out["Fx"], "Fy": out["Fy"]},
        description=(f"{fx_model.name} (Fx) and {fy_model.name} (Fy) combined by the "
                     f"{'friction ellipse (3.18)' if treatment == 'ellipse' else 'shaping function (3.19)'}."),
        source=f"{fx_model.source}; {fy_model.source}; Maalej (1988) section 3.2.3",
        options={"treatment": treatment})
