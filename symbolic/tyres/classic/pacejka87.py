"""Maalej's 1987-Pacejka "sine" models: lateral force (3.5), longitudinal force (3.14), aligning
moment (3.16).

Source: A. Y. Maalej, PhD dissertation, Ohio State University, 1988 (seed 000), section 3.2.2:
Table 3.1 eq. (3.5) (L891-915), eq. (3.14) (L975-979), eq. (3.16) (L1015-1019), Table 3.2
(L917-931), Table 3.3 (L1277-1283); digest ``maalej1988_part1.md`` sections 3.4, 3.6, 3.7, 3.9.

The curve (Pacejka names, as the code uses them)::

    F(x) = D sin(C arctan(B phi)) + Sv,    phi = (1 - E)(x + Sh) + (E / B) arctan(B (x + Sh))

Maalej names the factors differently: **his A is Pacejka's D (peak), his B is Pacejka's C
(shape), his C is Pacejka's B (stiffness)**; A.B.C (= D.C.B) is the slope at zero slip (L1249).

Reconstruction choices
----------------------
* The (E/B) form of Table 3.1 (the section 3.2.4 reprint at L1249 drops the 1/B); only this form
  reproduces the polynomial fits of the same data (digest section 3.4; tested), with the slip
  angle in **degrees** and forces in **lbf**, SAE axes.  The shift enters as (x + Sh) as in
  section 3.2.4 and (3.16) (Table 3.1 prints (alpha - Sh) once); Table 3.3 has Sh = Sv = 0.
* **Load law (camber's, not the thesis's).**  Table 3.2 gives the coefficients as functions of
  load and camber through 36 constants k_i, but prints none of them (and the lateral k-indices
  are illegible).  By default each of B, C, D, E is the *quadratic in Fz through three loads*:
  the parameter set holds the per-load values (for the lateral force Table 3.3's rows at 462, 995
  and 1455 lb, verbatim) and the builder forms the Lagrange quadratic, so the model is exact at
  the tabulated loads.  The equivalent monomial coefficients for D are 1945.8 - 7.6808 Fz
  + 0.0027783 Fz^2 [lbf] (digest [DER]; tested).  Outside 462..1455 lb the quadratics
  extrapolate.  Table 3.3's third load is printed "1065" in the OCR; 1455 is used (the
  polynomial block of the same table prints 1455, and the test loads are nominally 500/1000/1500
  lb).
* The shifts Sh, Sv are constant parameters (zero in Table 3.3, which is the zero-camber set);
  the lateral model does not use gamma.
* For (3.14) and (3.16) no constants are printed.  The builders take a user set, with either the
  same three-load quadratic law (``load_law="quadratic"``) or Table 3.2's printed laws
  (``load_law="table32"``, k14-k22 and k23-k36, which read legibly):

  - D_x = k14 Fz^2 + k15 Fz, C_x = k16, B_x = (k17 Fz^2 + k18 Fz) / (D_x C_x exp(k19 Fz)),
    E_x = k20 Fz^2 + k21 Fz + k22;
  - D_z = k23 Fz^2 + k24 Fz, C_z = k25,
    B_z = (k26 Fz^2 + k27 Fz)(1 - k28 |gamma|) / (D_z C_z exp(k29 Fz)),
    E_z = (k30 Fz^2 + k31 Fz + k32)(1 - k33 |gamma|), Sh = k34 gamma, Sv = (k35 Fz^2 + k36 Fz) gamma

  with Fz in lbf, slip angle and camber in degrees, Mz in lbf ft (Fig. 3.5's unit).
* Signs.  Lateral: Maalej's forces are SAE (Table 3.3's D < 0: positive alpha_SAE gives negative
  Fy_SAE), so Fy = -F_SAE(alpha_SAE = -alpha).  Aligning: Mz = -M_SAE(alpha_SAE = -alpha,
  gamma_SAE = -gamma) (camber: "top towards +y" in either system, y flips, so gamma_SAE =
  -gamma).  Longitudinal: the thesis's longitudinal data and fits (Appendix A, Fig. 3.4) are
  braking forces, positive for braking slip s > 0, so (3.14) is read as the braking force
  F_b(s) with s = -kappa and Fx = -F_b: a set with D_x > 0 gives Fx < 0 when braking.
* No singular points: the curve is finite for every slip (B must be non-zero).
"""

from __future__ import annotations

import sympy as sp

from ...errors import CamberError, one_of
from ...parameters import ParameterSet
from ..base import Fz as FZ, TyreModel, alpha as ALPHA, gamma as GAMMA, kappa as KAPPA
from ._common import DEG, FT, LBF, lagrange3, load_bundled, source_symbols

__all__ = ["sine_curve", "pacejka87_lateral", "pacejka87_longitudinal", "pacejka87_aligning",
           "LATERAL_UNITS", "longitudinal_units", "aligning_units", "LOAD_LAWS"]

LOAD_LAWS = ("quadratic", "table32")
_SOURCE = "Maalej (1988), seed 000, section 3.2.2, Tables 3.1-3.3"


def sine_curve(x, B, C, D, E, Sh=0, Sv=0):
    """Pacejka's 1987 sine curve ``D sin(C atan(B phi)) + Sv`` in the (E/B) form of Table 3.1.

    Parameters
    ----------
    x : sympy.Expr
        Slip in the source's unit (degrees for the slip angle, dimensionless for the slip ratio).
    B, C, D, E : sympy.Expr
        Stiffness factor [1/unit of x], shape factor [-], peak factor [force or moment unit],
        curvature factor [-] (Maalej's C, B, A, E).
    Sh, Sv : sympy.Expr, optional
        Horizontal shift [unit of x] and vertical shift [unit of D].

    Returns
    -------
    sympy.Expr
        The curve value in the unit of D.
    """
    xs = x + Sh
    phi = (1 - E) * xs + (E / B) * sp.atan(B * xs)
    return D * sp.sin(C * sp.atan(B * phi)) + Sv


def _load_units(axis: str, peak_unit: str, stiffness_unit: str, shifts: dict) -> dict:
    units = {f"Fz_{axis}{i}": "lbf" for i in (1, 2, 3)}
    for letter, unit in (("D", peak_unit), ("C", ""), ("B", stiffness_unit), ("E", "")):
        units.update({f"{letter}_{axis}{i}": unit for i in (1, 2, 3)})
    units.update(shifts)
    return units


#: source units of the lateral parameters (per-load values; Table 3.3)
LATERAL_UNITS = _load_units("y", "lbf", "1/deg", {"S_hy": "deg", "S_vy": "lbf"})

_TABLE32_X = {"k14": "1/lbf", "k15": "", "k16": "", "k17": "1/lbf", "k18": "", "k19": "1/lbf",
              "k20": "1/lbf^2", "k21": "1/lbf", "k22": ""}
_TABLE32_Z = {"k23": "ft/lbf", "k24": "ft", "k25": "", "k26": "ft/lbf*deg", "k27": "ft/deg",
              "k28": "1/deg", "k29": "1/lbf", "k30": "1/lbf^2", "k31": "1/lbf", "k32": "",
              "k33": "1/deg", "k34": "", "k35": "ft/lbf*deg", "k36": "ft/deg"}


def longitudinal_units(load_law: str = "quadratic") -> dict[str, str]:
    """Source units of the parameters of :func:`pacejka87_longitudinal`.

    Parameters
    ----------
    load_law : {'quadratic', 'table32'}

    Returns
    -------
    dict of str to str
        ``{name: unit}``; quadratic: Fz_x1..3 [lbf], D_x1..3 [lbf], C_x1..3, B_x1..3, E_x1..3 [-];
        table32: k14..k22.
    """
    _check_law(load_law, "pacejka87_fx")
    return _load_units("x", "lbf", "", {}) if load_law == "quadratic" else dict(_TABLE32_X)


def aligning_units(load_law: str = "quadratic") -> dict[str, str]:
    """Source units of the parameters of :func:`pacejka87_aligning`.

    Parameters
    ----------
    load_law : {'quadratic', 'table32'}

    Returns
    -------
    dict of str to str
        quadratic: Fz_z1..3 [lbf], D_z1..3 [lbf*ft], C_z1..3 [-], B_z1..3 [1/deg], E_z1..3 [-],
        S_hz [deg], S_vz [lbf*ft]; table32: k23..k36.
    """
    _check_law(load_law, "pacejka87_mz")
    if load_law == "quadratic":
        return _load_units("z", "lbf*ft", "1/deg", {"S_hz": "deg", "S_vz": "lbf*ft"})
    return dict(_TABLE32_Z)


def _check_law(load_law: str, where: str) -> None:
    if load_law not in LOAD_LAWS:
        raise one_of("load law", str(load_law), LOAD_LAWS, context=where, sort=False)


def _quadratic_coefficients(q: dict, axis: str, fz_src: sp.Expr) -> tuple:
    """B, C, D, E as the quadratics in the load (lbf) through the three per-load values."""
    nodes = [q[f"Fz_{axis}{i}"] for i in (1, 2, 3)]
    return tuple(lagrange3(fz_src, nodes, [q[f"{letter}_{axis}{i}"] for i in (1, 2, 3)])
                 for letter in "BCDE")


def _need(parameters, where: str, units: dict) -> ParameterSet:
    if parameters is None:
        raise CamberError(f"{where}: the source prints no constants for this model; pass a "
                          f"ParameterSet with {', '.join(units)} (source units in "
                          f"camber.symbolic.tyres.classic.pacejka87)")
    return parameters


def pacejka87_lateral(parameters: ParameterSet | None = None) -> TyreModel:
    """Lateral force, Maalej (3.5) with Table 3.3's constants and a quadratic load law.

    Parameters
    ----------
    parameters : ParameterSet, optional
        Values (SI) of :data:`LATERAL_UNITS`: the three loads Fz_y1..3 [N], the per-load peak
        D_y [N], shape C_y [-], stiffness B_y [1/rad], curvature E_y [-], and the shifts S_hy
        [rad], S_vy [N].  Default: the bundled ``maalej1988_table33.toml`` (Table 3.3, zero
        camber, Firestone P195/70R14 at 26 psi).

    Returns
    -------
    TyreModel
        ``'pacejka87_fy'``; inputs (Fz [N], alpha [rad]); output Fy [N] (ISO-W).
    """
    where = "pacejka87_fy"
    if parameters is None:
        parameters = load_bundled("maalej1988_table33.toml")
    q = source_symbols(parameters, LATERAL_UNITS, where)
    fz_lb = FZ / LBF                      # load in lbf
    alpha_sae_deg = -ALPHA / DEG          # SAE slip angle in degrees
    B, C, D, E = _quadratic_coefficients(q, "y", fz_lb)
    fy_sae_lb = sine_curve(alpha_sae_deg, B, C, D, E, q["S_hy"], q["S_vy"])   # (3.5) [lbf]
    fy = -fy_sae_lb * LBF                                                     # ISO-W [N]
    return TyreModel(
        name=where, inputs=(FZ, ALPHA), parameters=parameters, outputs={"Fy": fy},
        description=("Maalej (1988) sine model (3.5), Table 3.1 (E/B) form, slip angle in deg and "
                     "forces in lbf in SAE axes inside; B, C, D, E quadratic in Fz through the "
                     "three per-load values (camber's load law: Table 3.2's k-values are not "
                     "printed)."),
        source=_SOURCE + " (eq. 3.5, Table 3.3)", options={"load_law": "quadratic"})


def pacejka87_longitudinal(parameters: ParameterSet | None = None, *,
                           load_law: str = "quadratic") -> TyreModel:
    """Longitudinal force, Maalej (3.14), as a braking force of the SAE slip ratio.

    Parameters
    ----------
    parameters : ParameterSet
        Required (no constants are printed); the names and units of
        :func:`longitudinal_units` for *load_law*, values SI.  D_x > 0 describes a normal tyre
        (braking force positive for braking slip in the source's convention).
    load_law : {'quadratic', 'table32'}
        Three-load quadratic (default) or Table 3.2's k14-k22 laws (see the module docstring).

    Returns
    -------
    TyreModel
        ``'pacejka87_fx'``; inputs (Fz [N], kappa [-]); output Fx [N] (ISO-W, negative when
        braking).

    Raises
    ------
    CamberError
        Without a parameter set, or for missing parameters or wrong units.
    """
    where = "pacejka87_fx"
    units = longitudinal_units(load_law)
    q = source_symbols(_need(parameters, where, units), units, where)
    fz_lb = FZ / LBF
    s = -KAPPA                            # SAE slip ratio, positive braking (3.10)
    if load_law == "quadratic":
        B, C, D, E = _quadratic_coefficients(q, "x", fz_lb)
    else:                                 # Table 3.2, k14..k22 (Maalej's A_x, B_x, C_x, E_x)
        D = q["k14"] * fz_lb**2 + q["k15"] * fz_lb
        C = q["k16"]
        B = (q["k17"] * fz_lb**2 + q["k18"] * fz_lb) / (D * C * sp.exp(q["k19"] * fz_lb))
        E = q["k20"] * fz_lb**2 + q["k21"] * fz_lb + q["k22"]
    braking_lb = sine_curve(s, B, C, D, E)                                    # (3.14) [lbf]
    fx = -braking_lb * LBF                                                    # ISO-W [N]
    return TyreModel(
        name=where, inputs=(FZ, KAPPA), parameters=parameters, outputs={"Fx": fx},
        description=(f"Maalej (1988) sine longitudinal force (3.14) with the {load_law} load law; "
                     "read as the braking force of the SAE slip s = -kappa (lbf), Fx = -F_b."),
        source=_SOURCE + " (eq. 3.14, Table 3.2)", options={"load_law": load_law})


def pacejka87_aligning(parameters: ParameterSet | None = None, *,
                       load_law: str = "quadratic") -> TyreModel:
    """Aligning moment, Maalej (3.16), in SAE axes inside.

    Parameters
    ----------
    parameters : ParameterSet
        Required (no constants are printed); names and units of :func:`aligning_units`, values
        SI (peak D_z in N m, stiffness B_z in 1/rad, shifts in rad and N m).  D_z > 0 gives the
        restoring moment of a normal tyre (Mz > 0 for alpha > 0 in ISO-W).
    load_law : {'quadratic', 'table32'}
        Three-load quadratic (default) or Table 3.2's k23-k36 laws (with camber).

    Returns
    -------
    TyreModel
        ``'pacejka87_mz'``; inputs (Fz [N], alpha [rad]) and, for 'table32', gamma [rad];
        output Mz [N m] (ISO-W).

    Raises
    ------
    CamberError
        Without a parameter set, or for missing parameters or wrong units.
    """
    where = "pacejka87_mz"
    units = aligning_units(load_law)
    q = source_symbols(_need(parameters, where, units), units, where)
    fz_lb = FZ / LBF
    alpha_sae_deg = -ALPHA / DEG
    if load_law == "quadratic":
        B, C, D, E = _quadratic_coefficients(q, "z", fz_lb)
        Sh, Sv = q["S_hz"], q["S_vz"]
        inputs = (FZ, ALPHA)
    else:                                 # Table 3.2, k23..k36 (Maalej's A_m, B_m, C_m, E_m)
        gamma_sae_deg = -GAMMA / DEG
        D = q["k23"] * fz_lb**2 + q["k24"] * fz_lb
        C = q["k25"]
        B = ((q["k26"] * fz_lb**2 + q["k27"] * fz_lb) * (1 - q["k28"] * sp.Abs(gamma_sae_deg))
             / (D * C * sp.exp(q["k29"] * fz_lb)))
        E = (q["k30"] * fz_lb**2 + q["k31"] * fz_lb + q["k32"]) * (1 - q["k33"] * sp.Abs(gamma_sae_deg))
        Sh = q["k34"] * gamma_sae_deg
        Sv = (q["k35"] * fz_lb**2 + q["k36"] * fz_lb) * gamma_sae_deg
        inputs = (FZ, ALPHA, GAMMA)
    mz_sae = sine_curve(alpha_sae_deg, B, C, D, E, Sh, Sv)                    # (3.16) [lbf ft]
    mz = -mz_sae * LBF * FT                                                   # ISO-W [N m]
    return TyreModel(
        name=where, inputs=inputs, parameters=parameters, outputs={"Mz": mz},
        description=(f"Maalej (1988) sine aligning moment (3.16) with the {load_law} load law; "
                     "slip angle in deg, moment in lbf ft, SAE axes inside."),
        source=_SOURCE + " (eq. 3.16, Table 3.2)", options={"load_law": load_law})
