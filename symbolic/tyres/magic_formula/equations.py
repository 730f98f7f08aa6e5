"""The Magic Formula, one function per equation group (Pacejka 2012, Ch. 4; MFeval's layout).

Every function takes the coefficient table ``c`` (:class:`.coefficients.Coefficients`), the
inputs and what earlier groups computed, and returns a dict of named SymPy expressions using the
book's names (``Dx``, ``Kxk``, ``SHy``, ``alphay``, ...).  Equation numbers from Pacejka,
*Tire and Vehicle Dynamics*, 3rd ed. (2012), Appendix 3 ("4.E*"), are given on each line.
Versions: ``'mf61'``/``'mf62'`` (identical force and moment equations; 6.2 differs only in
vertical/contact-patch terms camber does not model) and ``'mf52'`` (PAC2002: camber scaled by
LGAX/LGAY/LGAZ instead of LKYC/LKZC, Kya with a fixed curvature of 2, no pressure terms).

Choices where TNO's MF-Tyre 6.1.2 (as MFeval reproduces it) differs from the book, or where the
sources leave room — each is marked ``NOTE`` at its line:

1. A_mu = 1 in the digressive friction factor (4.E8), so LMUX' = LMUX* (book suggests 10).
2. The small epsilons take the sign of the quantity they regularise (sign(0) = +1): Bx, By
   (4.E16, 4.E26), Kya' (4.E39); the book writes a plain +epsilon.
3. No alpha* / gamma* (4.E3-4.E4): alpha* = alpha, gamma* = gamma, as MF-Tyre; the sign of Vcx
   enters through Dt and Dr.
4. Mz0' and the combined Mz use Fy0 evaluated at zero camber (4.E32, 4.E74), as MF-Tyre.
5. Bt and Dt camber terms as MF-Tyre evaluates them, not as the book prints them: the book's
   4.E40 has (1 + qBz5 |gamma*| + qBz6 gamma*^2) and 4.E43 (1 + qDz3 |gamma*| + qDz4 gamma*^2);
   MF-Tyre 6.1 files carry QBZ4 ("variation of slope Bpt with camber"), QBZ5 ("... with absolute
   camber") and no QBZ6, so camber uses Bt (1 + QBZ4 gamma + QBZ5 |gamma|) and, by the same
   reading of QDZ3 ("... Dpt with camber") and QDZ4 ("... squared"), Dt (1 + QDZ3 gamma + QDZ4
   gamma^2) — the MF 5.2 forms — for every version.
6. Mx: MF-Tyre's form (book 4.E69 with the QSX12-QSX14 terms; Fz0 = FNOMIN unscaled).
7. My: rolling resistance opposes rolling, My = -sign(Vx) R0 Fz0 (...) (Fz/Fz0)^QSY7 (p/p0)^QSY8
   LMY for 6.x (MF-Tyre uses Fz0 where 4.E70 prints Fz); 5.2: -sign(Vx) R0 Fz (QSY1..QSY4) LMY.
8. Low speed (|Vx| < VXLOW): the shifts SHx, SVx, SHy (all of it, camber part included), SVy
   and the residual torque Dr are
   multiplied by 1 - (1 + cos(pi Vx/VXLOW))/2 (smooth to zero at standstill) and My by |Vx|/VXLOW,
   as MFeval does.
9. Turn slip is not modelled (all zeta = 1): the phit input is accepted and ignored.
10. A tyre off the ground (Fz <= 0, tested on the load before any clipping to FZMIN) produces no
    force or moment: the outputs are multiplied by a contact indicator.
"""

from __future__ import annotations

import sympy as sp

from .coefficients import Coefficients

__all__ = ["basic", "fx0", "fy0", "mz0", "fx_combined", "fy_combined", "mz_combined", "mx", "my",
           "rolling_radius"]

EPS_X = EPS_Y = EPS_K = 1e-6   # regularisation of Bx, By, Kya' [-, -, N/rad]
EPS_V = 1e-6                   # [m/s] in Vc'


def sgn1(x):
    """sign(x) with sign(0) = +1 (NOTE 2)."""
    return sp.Piecewise((1, x >= 0), (-1, True))


def magic(B, C, D, E, x):
    """D sin(C atan(B x - E (B x - atan(B x)))): the Magic Formula sine form (4.E9)."""
    Bx = B * x
    return D * sp.sin(C * sp.atan(Bx - E * (Bx - sp.atan(Bx))))


def basic(c: Coefficients, version: str, Fz, kappa, alpha, gamma, vx, p) -> dict:
    """Normalised load and pressure, slip velocities, friction scalings (4.E1-4.E8)."""
    Fz0p = c["FNOMIN"] * c["LFZO"]                                  # (4.E1)
    dfz = (Fz - Fz0p) / Fz0p                                         # (4.E2a)
    dpi = (p - c["NOMPRES"]) / c["NOMPRES"] if version != "mf52" else sp.S.Zero   # (4.E2b)
    avx = sp.Abs(vx)
    Vsx = -kappa * avx                                               # (2.12), kappa = -Vsx/|Vcx|
    Vsy = sp.tan(alpha) * avx                                        # (2.12)
    Vs = sp.sqrt(Vsx**2 + Vsy**2)                                    # (3.39)
    Vc_prime = sp.sqrt(vx**2 + Vsy**2) + EPS_V                       # (4.E6a)
    cos_alpha_prime = vx / Vc_prime                                  # cos(alpha') (4.E6)
    if "LMUV" in c.values:                                           # (4.E7) slippery surface
        LMUX_star = c["LMUX"] / (1 + c["LMUV"] * Vs / c["LONGVL"])
        LMUY_star = c["LMUY"] / (1 + c["LMUV"] * Vs / c["LONGVL"])
    else:
        LMUX_star, LMUY_star = c["LMUX"], c["LMUY"]
    # (4.E8) NOTE 1: A_mu = 1, so the primed factors equal the starred ones.
    low = sp.Piecewise((1 - (1 + sp.cos(sp.pi * vx / c["VXLOW"])) / 2, avx < c["VXLOW"]), (1, True))
    low_linear = sp.Piecewise((avx / c["VXLOW"], avx < c["VXLOW"]), (1, True))
    if version == "mf52":   # camber scaled per direction (PAC2002)
        gx, gy, gz = gamma * c["LGAX"], gamma * c["LGAY"], gamma * c["LGAZ"]
    else:
        gx = gy = gz = gamma
    return dict(Fz0p=Fz0p, dfz=dfz, dpi=dpi, Vs=Vs, cos_alpha_prime=cos_alpha_prime,
                LMUX_star=LMUX_star, LMUY_star=LMUY_star, LMUX_prime=LMUX_star, LMUY_prime=LMUY_star,
                low=low, low_linear=low_linear, gamma_x=gx, gamma_y=gy, gamma_z=gz)


def fx0(c: Coefficients, version: str, b: dict, Fz, kappa) -> dict:
    """Pure longitudinal slip (4.E9-4.E18)."""
    dfz, dpi, g = b["dfz"], b["dpi"], b["gamma_x"]
    Cx = c["PCX1"] * c["LCX"]                                                          # (4.E11)
    mux = (c["PDX1"] + c["PDX2"] * dfz) * (1 - c["PDX3"] * g**2) * b["LMUX_star"]       # (4.E13)
    Kxk = Fz * (c["PKX1"] + c["PKX2"] * dfz) * sp.exp(c["PKX3"] * dfz) * c["LKX"]       # (4.E15)
    if version != "mf52":
        mux *= 1 + c["PPX3"] * dpi + c["PPX4"] * dpi**2
        Kxk *= 1 + c["PPX1"] * dpi + c["PPX2"] * dpi**2
    Dx = mux * Fz                                                                      # (4.E12)
    Bx = Kxk / (Cx * Dx + EPS_X * sgn1(Dx))                                            # (4.E16) NOTE 2
    SHx = (c["PHX1"] + c["PHX2"] * dfz) * c["LHX"] * b["low"]                          # (4.E17) NOTE 8
    SVx = Fz * (c["PVX1"] + c["PVX2"] * dfz) * c["LVX"] * b["LMUX_prime"] * b["low"]    # (4.E18)
    kappax = kappa + SHx                                                               # (4.E10)
    Ex = (c["PEX1"] + c["PEX2"] * dfz + c["PEX3"] * dfz**2) * (1 - c["PEX4"] * sp.sign(kappax)) * c["LEX"]  # (4.E14)
    if c.limits:
        Ex = sp.Min(Ex, 1)                                                             # (<= 1)
    Fx0 = magic(Bx, Cx, Dx, Ex, kappax) + SVx                                          # (4.E9)
    return dict(Cx=Cx, mux=mux, Dx=Dx, Kxk=Kxk, Bx=Bx, SHx=SHx, SVx=SVx, kappax=kappax, Ex=Ex, Fx0=Fx0)


def fy0(c: Coefficients, version: str, b: dict, Fz, alpha) -> dict:
    """Pure lateral slip (4.E19-4.E30)."""
    dfz, dpi, Fz0p, g = b["dfz"], b["dpi"], b["Fz0p"], b["gamma_y"]
    Cy = c["PCY1"] * c["LCY"]                                                          # (4.E21)
    if version == "mf52":
        muy = (c["PDY1"] + c["PDY2"] * dfz) * (1 - c["PDY3"] * g**2) * b["LMUY_star"]
        Kya0 = c["PKY1"] * Fz0p * sp.sin(2 * sp.atan(Fz / (c["PKY2"] * Fz0p))) * c["LKY"]   # PAC2002 Kya
        Kya = Kya0 * (1 - c["PKY3"] * sp.Abs(g))
        SVyg = Fz * (c["PVY3"] + c["PVY4"] * dfz) * g * b["LMUY_prime"] * b["low"]
        SVy = Fz * (c["PVY1"] + c["PVY2"] * dfz) * c["LVY"] * b["LMUY_prime"] * b["low"] + SVyg
        SHy = ((c["PHY1"] + c["PHY2"] * dfz) * c["LHY"] + c["PHY3"] * g) * b["low"]
        Kyg0 = Kya0 * c["PHY3"] * c["LGAY"] + Fz * (c["PVY3"] + c["PVY4"] * dfz) * c["LGAY"] * b["LMUY_prime"]
        shape_camber = 0
    else:
        pk = 1 + c["PPY1"] * dpi
        muy = ((c["PDY1"] + c["PDY2"] * dfz) * (1 + c["PPY3"] * dpi + c["PPY4"] * dpi**2)
               * (1 - c["PDY3"] * g**2) * b["LMUY_star"])                              # (4.E23)

        def stiffness(gm):                                                             # (4.E25)
            return (c["PKY1"] * Fz0p * pk * (1 - c["PKY3"] * sp.Abs(gm))
                    * sp.sin(c["PKY4"] * sp.atan((Fz / Fz0p) / ((c["PKY2"] + c["PKY5"] * gm**2)
                                                                * (1 + c["PPY2"] * dpi)))) * c["LKY"])
        Kya, Kya0 = stiffness(g), stiffness(0)
        SVyg = Fz * (c["PVY3"] + c["PVY4"] * dfz) * g * c["LKYC"] * b["LMUY_prime"] * b["low"]   # (4.E28)
        SVy = Fz * (c["PVY1"] + c["PVY2"] * dfz) * c["LVY"] * b["LMUY_prime"] * b["low"] + SVyg  # (4.E29)
        Kyg0 = Fz * (c["PKY6"] + c["PKY7"] * dfz) * (1 + c["PPY5"] * dpi) * c["LKYC"]            # (4.E30)
        Kya_p = Kya + EPS_K * sgn1(Kya)                                                           # (4.E39) NOTE 2
        SHy = ((c["PHY1"] + c["PHY2"] * dfz) * c["LHY"] + (Kyg0 * g - SVyg) / Kya_p) * b["low"]   # (4.E27) NOTE 8
        shape_camber = c["PEY5"] * g**2
    Dy = muy * Fz                                                                      # (4.E22)
    alphay = alpha + SHy                                                               # (4.E20)
    Ey = ((c["PEY1"] + c["PEY2"] * dfz) * (1 + shape_camber - (c["PEY3"] + c["PEY4"] * g) * sp.sign(alphay))
          * c["LEY"])                                                                  # (4.E24)
    if c.limits:
        Ey = sp.Min(Ey, 1)                                                             # (<= 1)
    By = Kya / (Cy * Dy + EPS_Y * sgn1(Dy))                                            # (4.E26) NOTE 2
    Fy0 = magic(By, Cy, Dy, Ey, alphay) + SVy                                          # (4.E19)
    return dict(Cy=Cy, muy=muy, Dy=Dy, Kya=Kya, Kya0=Kya0, Kyg0=Kyg0, SVyg=SVyg, SVy=SVy, SHy=SHy,
                alphay=alphay, Ey=Ey, By=By, Fy0=Fy0)


def _trail_and_residual(c: Coefficients, version: str, b: dict, y: dict, Fz, alpha, gamma, vx) -> dict:
    """Pneumatic trail and residual torque coefficients (4.E34-4.E47)."""
    dfz, dpi, Fz0p, g = b["dfz"], b["dpi"], b["Fz0p"], b["gamma_z"]
    R0 = c["UNLOADED_RADIUS"]
    SHt = c["QHZ1"] + c["QHZ2"] * dfz + (c["QHZ3"] + c["QHZ4"] * dfz) * g              # (4.E35)
    Kya_p = y["Kya"] + EPS_K * sgn1(y["Kya"])                                          # (4.E39)
    SHf = y["SHy"] + y["SVy"] / Kya_p                                                  # (4.E38)
    alphar = alpha + SHf                                                               # (4.E37)
    alphat = alpha + SHt                                                               # (4.E34)
    Ct = c["QCZ1"]                                                                     # (4.E41)
    Bt = ((c["QBZ1"] + c["QBZ2"] * dfz + c["QBZ3"] * dfz**2) * (1 + c["QBZ4"] * g + c["QBZ5"] * sp.Abs(g))
          * c["LKY"] / b["LMUY_star"])                                                 # (4.E40) NOTE 5
    Dt0 = Fz * (R0 / Fz0p) * (c["QDZ1"] + c["QDZ2"] * dfz) * c["LTR"] * sp.sign(vx)    # (4.E42)
    if version == "mf52":
        Dt = Dt0 * (1 + c["QDZ3"] * g + c["QDZ4"] * g**2)
        Dr = (Fz * R0 * ((c["QDZ6"] + c["QDZ7"] * dfz) * c["LRES"] + (c["QDZ8"] + c["QDZ9"] * dfz) * g)
              * b["LMUY_star"] * sp.sign(vx) * sp.cos(alpha))
    else:
        Dt0 *= 1 - c["PPZ1"] * dpi
        Dt = Dt0 * (1 + c["QDZ3"] * g + c["QDZ4"] * g**2)                              # (4.E43) NOTE 5
        Dr = (Fz * R0 * ((c["QDZ6"] + c["QDZ7"] * dfz) * c["LRES"]
                         + ((c["QDZ8"] + c["QDZ9"] * dfz) * (1 + c["PPZ2"] * dpi)
                            + (c["QDZ10"] + c["QDZ11"] * dfz) * sp.Abs(g)) * g * c["LKZC"])
              * b["LMUY_star"] * sp.sign(vx) * sp.cos(alpha))                          # (4.E47)
    Dr *= b["low"]                                                                     # NOTE 8
    Et = ((c["QEZ1"] + c["QEZ2"] * dfz + c["QEZ3"] * dfz**2)
          * (1 + (c["QEZ4"] + c["QEZ5"] * g) * (2 / sp.pi) * sp.atan(Bt * Ct * alphat)))  # (4.E44)
    if c.limits:
        Et = sp.Min(Et, 1)                                                             # (<= 1)
    Br = c["QBZ9"] * c["LKY"] / b["LMUY_star"] + c["QBZ10"] * y["By"] * y["Cy"]        # (4.E45)
    Cr = sp.S.One                                                                      # (4.E46) zeta7 = 1
    return dict(SHt=SHt, Kya_p=Kya_p, SHf=SHf, alphar=alphar, alphat=alphat, Bt=Bt, Ct=Ct, Dt=Dt, Et=Et,
                Br=Br, Cr=Cr, Dr=Dr)


def mz0(c: Coefficients, version: str, b: dict, y: dict, Fy0_no_camber, Fz, alpha, gamma, vx) -> dict:
    """Pure-slip aligning torque (4.E31-4.E47)."""
    t_ = _trail_and_residual(c, version, b, y, Fz, alpha, gamma, vx)
    cap = b["cos_alpha_prime"]
    t0 = magic_cos(t_["Bt"], t_["Ct"], t_["Dt"], t_["Et"], t_["alphat"]) * cap        # (4.E33)
    Mz0_prime = -t0 * Fy0_no_camber                                                    # (4.E32) NOTE 4
    Mzr0 = t_["Dr"] * sp.cos(t_["Cr"] * sp.atan(t_["Br"] * t_["alphar"]))             # (4.E36); cos(alpha) is in Dr
    return dict(t_, t0=t0, Mz0=Mz0_prime + Mzr0, Mzr0=Mzr0)                            # (4.E31)


def magic_cos(B, C, D, E, x):
    """D cos(C atan(B x - E (B x - atan(B x)))): the cosine form of the trail (4.E33)."""
    Bx = B * x
    return D * sp.cos(C * sp.atan(Bx - E * (Bx - sp.atan(Bx))))


def weighting(B, C, E, x, shift):
    """G = cos(C atan(B x - E(...))) / cos(C atan(B S - E(...))): combined-slip weighting (4.E51-52)."""
    def f(v):
        Bv = B * v
        return sp.cos(C * sp.atan(Bv - E * (Bv - sp.atan(Bv))))
    return f(x) / f(shift)


def fx_combined(c: Coefficients, b: dict, x: dict, kappa, alpha) -> dict:
    """Combined slip longitudinal force (4.E50-4.E57)."""
    g = b["gamma_x"]
    Cxa = c["RCX1"]                                                                    # (4.E55)
    Exa = c["REX1"] + c["REX2"] * b["dfz"]                                             # (4.E56)
    SHxa = c["RHX1"]                                                                   # (4.E57)
    Bxa = (c["RBX1"] + c["RBX3"] * g**2) * sp.cos(sp.atan(c["RBX2"] * kappa)) * c["LXAL"]   # (4.E54)
    Gxa = weighting(Bxa, Cxa, Exa, alpha + SHxa, SHxa)                                 # (4.E51-53)
    return dict(Gxa=Gxa, Fx=Gxa * x["Fx0"])                                            # (4.E50)


def fy_combined(c: Coefficients, b: dict, y: dict, Fy0, kappa, alpha) -> dict:
    """Combined slip lateral force (4.E58-4.E67); ``Fy0`` is the pure-slip force to weight."""
    g, dfz = b["gamma_y"], b["dfz"]
    DVyk = (y["Dy"] * (c["RVY1"] + c["RVY2"] * dfz + c["RVY3"] * g)
            * sp.cos(sp.atan(c["RVY4"] * alpha)))                                      # (4.E67) Dy = muy Fz
    SVyk = DVyk * sp.sin(c["RVY5"] * sp.atan(c["RVY6"] * kappa)) * c["LVYKA"]          # (4.E66)
    SHyk = c["RHY1"] + c["RHY2"] * dfz                                                 # (4.E65)
    Eyk = c["REY1"] + c["REY2"] * dfz                                                  # (4.E64)
    Cyk = c["RCY1"]                                                                    # (4.E63)
    Byk = ((c["RBY1"] + c["RBY4"] * g**2) * sp.cos(sp.atan(c["RBY2"] * (alpha - c["RBY3"]))) * c["LYKA"])  # (4.E62)
    Gyk = weighting(Byk, Cyk, Eyk, kappa + SHyk, SHyk)                                 # (4.E59-61)
    return dict(Gyk=Gyk, SVyk=SVyk, Fy=Gyk * Fy0 + SVyk)                               # (4.E58)


def mz_combined(c: Coefficients, b: dict, x: dict, z: dict, Fx, Fy, Fy_prime, kappa, gamma) -> dict:
    """Combined slip aligning torque (4.E71-4.E78); ``Fy_prime`` is Fy at zero camber without SVyk."""
    R0 = c["UNLOADED_RADIUS"]
    ratio2 = (x["Kxk"] / z["Kya_p"]) ** 2 * kappa**2
    alphat_eq = sp.sqrt(z["alphat"] ** 2 + ratio2) * sp.sign(z["alphat"])              # (4.E77)
    alphar_eq = sp.sqrt(z["alphar"] ** 2 + ratio2) * sp.sign(z["alphar"])              # (4.E78)
    s = R0 * (c["SSZ1"] + c["SSZ2"] * (Fy / b["Fz0p"]) + (c["SSZ3"] + c["SSZ4"] * b["dfz"]) * b["gamma_z"]) * c["LS"]  # (4.E76)
    cap = b["cos_alpha_prime"]
    t = magic_cos(z["Bt"], z["Ct"], z["Dt"], z["Et"], alphat_eq) * cap                 # (4.E73)
    Mz_prime = -t * Fy_prime                                                           # (4.E72) NOTE 4
    Mzr = z["Dr"] * sp.cos(z["Cr"] * sp.atan(z["Br"] * alphar_eq))                     # (4.E75)
    return dict(t=t, s=s, Mzr=Mzr, Mz=Mz_prime + Mzr + s * Fx)                         # (4.E71)


def mx(c: Coefficients, version: str, b: dict, Fz, Fy, gamma) -> sp.Expr:
    """Overturning moment (4.E69, MF-Tyre form; NOTE 6)."""
    R0, Fz0 = c["UNLOADED_RADIUS"], c["FNOMIN"]
    g = b["gamma_x"] if version == "mf52" else gamma
    if version == "mf52":
        return R0 * Fz * (c["QSX1"] * c["LVMX"] - c["QSX2"] * g + c["QSX3"] * Fy / Fz0) * c["LMX"]
    return (R0 * Fz * c["LMX"] * (c["QSX1"] * c["LVMX"] - c["QSX2"] * g * (1 + c["PPMX1"] * b["dpi"])
                                  - c["QSX12"] * g * sp.Abs(g) + c["QSX3"] * Fy / Fz0
                                  + c["QSX4"] * sp.cos(c["QSX5"] * sp.atan((c["QSX6"] * Fz / Fz0) ** 2))
                                  * sp.sin(c["QSX7"] * g + c["QSX8"] * sp.atan(c["QSX9"] * Fy / Fz0))
                                  + c["QSX10"] * sp.atan(c["QSX11"] * Fz / Fz0) * g)
            + R0 * c["LMX"] * Fy * (c["QSX13"] + c["QSX14"] * sp.Abs(g)))


def my(c: Coefficients, version: str, b: dict, Fz, Fx, gamma, vx, p) -> sp.Expr:
    """Rolling resistance moment (4.E70; NOTE 7 and 8)."""
    R0, Fz0, V0 = c["UNLOADED_RADIUS"], c["FNOMIN"], c["LONGVL"]
    v = vx / V0
    core = c["QSY1"] + c["QSY2"] * Fx / Fz0 + c["QSY3"] * sp.Abs(v) + c["QSY4"] * v**4
    if version == "mf52":
        M = R0 * Fz * core * c["LMY"]
    else:
        core += (c["QSY5"] + c["QSY6"] * Fz / Fz0) * gamma**2
        M = (R0 * Fz0 * core * (Fz / Fz0) ** c["QSY7"] * (p / c["NOMPRES"]) ** c["QSY8"] * c["LMY"])
    return -sp.sign(vx) * M * b["low_linear"]


def rolling_radius(c: Coefficients, version: str, b: dict, Fz, kappa, vx, Fx, Fy) -> dict:
    """Effective rolling radius Re and (6.x) loaded radius Rl from the vertical model (Pacejka 2012
    §4.3.2 / MF-Tyre 6.1; 5.2: Re only, linear vertical stiffness)."""
    R0, Fz0, V0 = c["UNLOADED_RADIUS"], c["FNOMIN"], c["LONGVL"]
    Cz = c["VERTICAL_STIFFNESS"]
    if version != "mf52":
        Cz = Cz * (1 + c["PFZ1"] * b["dpi"])
    Re_guess = R0 * c["Q_RE0"]
    omega = (1 + kappa) * vx / Re_guess                    # spin from kappa = Omega Re / Vx - 1
    R_omega = R0 * (c["Q_RE0"] + c["Q_V1"] * (omega * R0 / V0) ** 2)   # free radius grows with speed
    Re = R_omega - (Fz0 / Cz) * (c["DREFF"] * sp.atan(c["BREFF"] * Fz / Fz0) + c["FREFF"] * Fz / Fz0)
    out = dict(Re=Re, omega=omega)
    if version != "mf52":
        # Q_FZ1 from the nominal stiffness: the pressure factor enters once, through k below.
        q_fz1 = sp.sqrt((c["VERTICAL_STIFFNESS"] * R0 / Fz0) ** 2 - 4 * c["Q_FZ2"])
        k = ((1 + c["Q_V2"] * sp.Abs(omega) * R0 / V0 - c["Q_FCX"] * (Fx / Fz0) ** 2 - c["Q_FCY"] * (Fy / Fz0) ** 2)
             * (1 + c["PFZ1"] * b["dpi"]))
        load = Fz / (Fz0 * k)
        # Fz = Fz0 k (q_fz1 x + Q_FZ2 x^2) with x = rho/R0, solved in the form stable for Q_FZ2 -> 0
        x = 2 * load / (q_fz1 + sp.sqrt(q_fz1**2 + 4 * c["Q_FZ2"] * load))
        out.update(rho=x * R0, Rl=R_omega - x * R0)
    return out
