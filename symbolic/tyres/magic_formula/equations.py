"""The Magic Formula, one function per equation group (Pacejka 2012, Ch. 4; MFeval's layout).

Every function takes the coefficient table ``c`` (:class:`.coefficients.Coefficients`), the
inputs and what earlier groups computed, and returns a dict of named SymPy expressions using the
book's names (``Dx``, ``Kxk``, ``SHy``, ``alphay``, ...).  Equation numbers from Pacejka,
*Tire and Vehicle Dynamics*, 3rd ed. (2012), Appendix 3 ("4.E*"), are given on each line.
Versions: ``'mf61'``/``'mf62'`` (identical force and moment equations; 6.2's own vertical
model is not modelled, NOTE 16) and ``'mf52'`` (PAC2002: camber scaled by LGAX/LGAY/LGAZ instead of LKYC/LKZC, Kya
with a fixed curvature of 2, no pressure terms, no turn slip).

Choices where TNO's MF-Tyre 6.1.2 (as MFeval reproduces it) differs from the book, or where the
sources leave room — each is marked ``NOTE`` at its line.  "MFeval" below is MFeval 4.0 (M. Furlan
Tassara, BSD-3), which is validated against TNO's MF-Tyre; where a form is known only from MFeval's
source comments ("empirically discovered", "from the MF-Tyre equation manual") this is said.

1. A_mu = 1 in the digressive friction factor (4.E8), so LMUX' = LMUX* (book suggests 10).
2. The small epsilons take the sign of the quantity they regularise (sign(0) = +1): Bx, By
   (4.E16, 4.E26), Kya' (4.E39); the book writes a plain +epsilon.
3. No alpha* / gamma* (4.E3-4.E4): alpha* = alpha, gamma* = gamma, as MF-Tyre; the sign of Vcx
   enters through Dt and Dr.
4. Mz0' and the combined Mz of MF 6.1/6.2 use Fy0 evaluated at zero camber (4.E32, 4.E74), as
   MF-Tyre.  In 4.E74, F'y = Gyk Fy0(gamma = 0) with Gyk evaluated *at the actual camber* (RBY4
   term): MFeval source comment "starVar is used instead of starVar_sub0 because it was found a
   better match with TNO".
5. Bt and Dt camber terms as MF-Tyre evaluates them, not as the book prints them: the book's
   4.E40 has (1 + qBz5 |gamma*| + qBz6 gamma*^2) and 4.E43 (1 + qDz3 |gamma*| + qDz4 gamma*^2);
   MF-Tyre 6.1 files carry QBZ4 ("variation of slope Bpt with camber"), QBZ5 ("... with absolute
   camber") and no QBZ6, so camber uses Bt (1 + QBZ4 gamma + QBZ5 |gamma|) and, by the same
   reading of QDZ3 ("... Dpt with camber") and QDZ4 ("... squared"), Dt (1 + QDZ3 gamma + QDZ4
   gamma^2) — the MF 5.2 forms, Besselink et al. (2010) A58/A60 — for every version.
6. Mx: MF-Tyre's form (book 4.E69 with the QSX12-QSX14 terms; Fz0 = FNOMIN unscaled).
7. My: rolling resistance opposes rolling, My = -sign(Vx) R0 Fz0 (...) (Fz/Fz0)^QSY7 (p/p0)^QSY8
   LMY for 6.x (MF-Tyre uses Fz0 where 4.E70 prints Fz); 5.2: -sign(Vx) R0 Fz (QSY1..QSY4) LMY.
8. Low speed (|Vx| < VXLOW): the shifts SHx, SVx, SHy (all of it, camber part included), SVy,
   the kappa-induced SVyk (4.E66), the residual torque Dr and the combined-slip trail t (4.E73)
   are multiplied by 1 - (1 + cos(pi Vx/VXLOW))/2 (smooth to zero at standstill) and My by
   |Vx|/VXLOW, as MFeval does (its "low speed model"; the pure-slip t0 is not reduced there).
9. Turn slip (MF 6.x, build option ``turn_slip``; off by default, then all zeta = 1 and the phit
   input is accepted and ignored): see :func:`turn_slip` and NOTE 17.
10. A tyre off the ground (Fz <= 0, tested on the load before any clipping to FZMIN) produces no
    force or moment: the outputs are multiplied by a contact indicator.
11. Curvature factors of the combined-slip weights are limited to E <= 1 like Ex, Ey, Et: Exa
    (4.E56) and Eyk (4.E64), under the same switch (``limits``) — MFeval clips all five in its
    limit-checking modes (useMode 1xx, its default) and leaves them free otherwise.
12. Equivalent slip angles of the combined Mz: alpha_t,eq = atan(sqrt(tan^2 alpha_t + (Kxk/K'ya)^2
    kappa^2)) sgn(alpha_t) and the same for alpha_r,eq (Besselink et al. 2010, A54/A55), not the
    book's sqrt(alpha_t^2 + ...) (4.E77/4.E78); MFeval source comment: the book form showed
    "small differences ... at negative camber angles with the TNO solver".
13. Moment arm of Fx: s = R0 (SSZ1 + SSZ2 Fy/Fz0 + (SSZ3 + SSZ4 dfz) gamma) LS with the unscaled
    Fz0 = FNOMIN (A56), where 4.E76 has Fz0' = LFZO FNOMIN.
14. The combined-slip trail t carries a factor LFZO: MFeval source comment "not written in any
    source, but t is multiplied by LFZO in the TNO dteval function ... empirically discovered".
15. MF 5.2 / PAC2002 combined Mz = -t (Fy - SVyk) + Mzr + s Fx with the full (camber-dependent)
    combined Fy (MFeval: "from the MF-Tyre equation manual"); MF 6.1/6.2 use 4.E71-4.E74
    (NOTE 4).  The pure-slip residual torque carries cos(alpha') like the trail:
    Mzr0 = Dr cos(Cr atan(Br alpha_r)) cos(alpha') (MFeval; 4.E36 with 4.E33's factor).
16. Radii and contact patch.  Re = R_Omega - (Fz0/Cz)(DREFF atan(BREFF Fz/Fz0) + FREFF Fz/Fz0)
    with Omega = (1 + kappa) Vx / (R0 Q_RE0) (MFeval iterates Omega = (1 + kappa) Vx / Re to
    convergence; the difference is O(Q_V1 (Omega R0/V0)^2 (R0 - Re)/R0), about 1e-5 relative).
    Deflection and loaded radius: the closed-form inverse of the 6.1 vertical model Fz(rho) =
    (1 + Q_V2 |Omega| R0/V0 - (Q_FCX Fx/Fz0)^2 - (Q_FCY Fy/Fz0)^2)(Q_FZ1 rho/R0 + Q_FZ2
    (rho/R0)^2)(1 + PFZ1 dpi) Fz0 (book A3.3, MFeval calculateRhoRl61), for 6.1 *and 6.2*.
    NOT modelled: MF-Tyre 6.2's own vertical model (MFeval calculateFz62: Q_FCY2, Q_CAM1-3,
    Q_FYS1-3, reference tread width (1.075 - 0.5 ASPECT_RATIO) WIDTH), which is implicit in Rl
    (MFeval solves it point by point with fminsearch); as a closed SymPy expression its fixed-point
    or Newton solution grows exponentially with the passes (Fy enters every pass), so an 'mf62'
    model's rho and Rl are the 6.1 ones (``benchmarks/mf_reference.py`` solves the 6.2 model and
    measures the difference).  Contact patch half length a and half width b (output
    'a', 'b'): 6.x a = R0 (Q_RA2 r + Q_RA1 sqrt(r)), b = WIDTH (Q_RB2 r + Q_RB1 r^(1/3)),
    r = Fz/(Cz R0) (Besselink et al. eqs 9, 10); 5.2 a = R0 (Q_A2 Fz/Fz0 + Q_A1 sqrt(Fz/Fz0)),
    b = WIDTH/2 (MF-Tyre 5.2 manual, as MFeval), with MFeval's empirical defaults of Q_A1/Q_A2 when
    both are zero; the load in a, b is capped where the tyre bottoms on the rim, R0 - Fz/Cz <
    RIM_RADIUS + BOTTOM_OFFST (MFeval: "empirically discovered").  Left out: BOTTOM_STIFF (no
    bottoming force: Fz is an input), the enveloping terms (ENV_C1/2), Q_CAM (6.1 key, unused by
    MFeval), the 6.2 vertical model (above); MFeval's low-load reductions of Mx and My below FZMIN
    ("empirically discovered") are not applied.
17. Turn slip is steady-state MF 6.1 turn slip (Pacejka 2012 §4.3.3, 4.E75-4.E105 of MFeval's
    numbering): the spin phi = phit + (1 - eps_gamma) Omega sin(gamma)/Vc' with phit = -psi_dot/Vc'
    (book 4.75-4.76, eps_gamma 4.90; the MFeval port read here writes both terms with the opposite
    sign, which turns the camber thrust of the turn-slip model against that of the plain model,
    so the book's signs are used) so camber acts through phi and zeta0 = 0 removes the explicit camber terms of SHy and
    Dr; zeta1 in Dx, SVx; zeta2 in Dy, SVy, SVyg, DVyk and Dr; zeta3 in Kya; zeta4 = 1 + SHyp -
    SVyg/K'ya in SHy; zeta5 in Dt; zeta6 in Br; Cr = zeta7 and Dr + zeta8 - 1 with the residual
    spin torque of the MF-Tyre manual as MFeval writes it (Drp and Mzp90 from phit; zeta7 =
    (2/pi) acos(Mzp90/|Drp|), with the argument clipped to [-1, 1] and |Drp| regularised so that
    zero turn slip gives zeta7 = 1).  K_zgamma_r0 = Fz R0 (QDZ8 + QDZ9 dfz)(1 + PPZ2 dpi) LKZC,
    the zero-camber slope of Dr's camber part (MFeval writes QDZ8 QDZ9 dfz + QDZ10 + QDZ11 dfz
    |gamma|, which reads as a typo).  Left out: MFeval's low-speed reduction of phit, its
    phit cos(alpha) modification ("empirically discovered") and the transient (relaxation) terms.
"""

from __future__ import annotations

import sympy as sp

from .coefficients import Coefficients

__all__ = ["basic", "fx0", "fy0", "mz0", "fx_combined", "fy_combined", "mz_combined", "mx", "my",
           "rolling_radius", "contact_patch", "turn_slip", "NO_TURN_SLIP"]

EPS_X = EPS_Y = EPS_K = 1e-6   # regularisation of Bx, By, Kya' [-, -, N/rad]
EPS_V = 1e-6                   # [m/s] in Vc'
EPS_R = 1e-12                  # [N m] regularises |Drp| in zeta7 (NOTE 17)

#: the turn-slip factors when turn slip is off (NOTE 9)
NO_TURN_SLIP = dict(zeta0=1, zeta1=1, zeta2=1, zeta3=1, zeta5=1, zeta6=1, phi=0, on=False)


def sgn1(x):
    """sign(x) with sign(0) = +1 (NOTE 2)."""
    return sp.Piecewise((1, x >= 0), (-1, True))


def _le1(c: Coefficients, E):
    """A curvature factor limited to E <= 1 when the model is built with limits (NOTE 11)."""
    return sp.Min(E, 1) if c.limits else E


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
    return dict(Fz=Fz, Fz0p=Fz0p, dfz=dfz, dpi=dpi, Vs=Vs, Vsy=Vsy, cos_alpha_prime=cos_alpha_prime,
                LMUX_star=LMUX_star, LMUY_star=LMUY_star, LMUX_prime=LMUX_star, LMUY_prime=LMUY_star,
                low=low, low_linear=low_linear, gamma_x=gx, gamma_y=gy, gamma_z=gz)


def turn_slip(c: Coefficients, b: dict, Fz, kappa, alpha, gamma, vx, phit, omega) -> dict:
    """Spin phi and the turn-slip factors zeta1, zeta2, zeta3, zeta5, zeta6 (Pacejka 2012 §4.3.3; NOTE 17).

    ``omega`` is the wheel spin speed [rad/s]; zeta4 (in :func:`fy0`), zeta7 and zeta8 (in
    :func:`mz0`) need quantities of their groups and are formed there.
    """
    R0, dfz = c["UNLOADED_RADIUS"], b["dfz"]
    eps_g = c["PECP1"] * (1 + c["PECP2"] * dfz)                                         # (4.90)
    Vc_p = sp.Piecewise((c["VXLOW"] * sgn1(vx), sp.Abs(vx) < c["VXLOW"]),
                        (sp.sqrt(vx**2 + b["Vsy"] ** 2), True))                         # MFeval: |Vc'| >= VXLOW
    phi = phit + (1 - eps_g) * omega * sp.sin(gamma) / Vc_p                             # (4.76), phit = -psi_dot/Vc'
    Bxp = c["PDXP1"] * (1 + c["PDXP2"] * dfz) * sp.cos(sp.atan(c["PDXP3"] * kappa))     # (4.106)
    zeta1 = sp.cos(sp.atan(Bxp * R0 * phi))                                             # (4.105)
    Byp = c["PDYP1"] * (1 + c["PDYP2"] * dfz) * sp.cos(sp.atan(c["PDYP3"] * sp.tan(alpha)))   # (4.78)
    spin = R0 * sp.Abs(phi)
    if c.value("PDYP4") != 0:      # its slope is infinite at zero spin: only when the file uses it
        spin = spin + c["PDYP4"] * sp.sqrt(spin)
    zeta2 = sp.cos(sp.atan(Byp * spin))                                                 # (4.77)
    zeta3 = sp.cos(sp.atan(c["PKYP1"] * R0**2 * phi**2))                                # (4.79)
    zeta5 = sp.cos(sp.atan(c["QDTP1"] * R0 * phi))                                      # (4.91)
    zeta6 = sp.cos(sp.atan(c["QBRP1"] * R0 * phi))                                      # (4.102)
    return dict(zeta0=0, zeta1=zeta1, zeta2=zeta2, zeta3=zeta3, zeta5=zeta5, zeta6=zeta6, phi=phi,
                phit=phit, eps_gamma=eps_g, on=True)


def fx0(c: Coefficients, version: str, b: dict, Fz, kappa, ts: dict = NO_TURN_SLIP) -> dict:
    """Pure longitudinal slip (4.E9-4.E18)."""
    dfz, dpi, g = b["dfz"], b["dpi"], b["gamma_x"]
    Cx = c["PCX1"] * c["LCX"]                                                          # (4.E11)
    mux = (c["PDX1"] + c["PDX2"] * dfz) * (1 - c["PDX3"] * g**2) * b["LMUX_star"]       # (4.E13)
    Kxk = Fz * (c["PKX1"] + c["PKX2"] * dfz) * sp.exp(c["PKX3"] * dfz) * c["LKX"]       # (4.E15)
    if version != "mf52":
        mux *= 1 + c["PPX3"] * dpi + c["PPX4"] * dpi**2
        Kxk *= 1 + c["PPX1"] * dpi + c["PPX2"] * dpi**2
    Dx = mux * Fz * ts["zeta1"]                                                        # (4.E12)
    Bx = Kxk / (Cx * Dx + EPS_X * sgn1(Dx))                                            # (4.E16) NOTE 2
    SHx = (c["PHX1"] + c["PHX2"] * dfz) * c["LHX"] * b["low"]                          # (4.E17) NOTE 8
    SVx = Fz * (c["PVX1"] + c["PVX2"] * dfz) * c["LVX"] * b["LMUX_prime"] * b["low"] * ts["zeta1"]   # (4.E18)
    kappax = kappa + SHx                                                               # (4.E10)
    Ex = _le1(c, (c["PEX1"] + c["PEX2"] * dfz + c["PEX3"] * dfz**2)
              * (1 - c["PEX4"] * sp.sign(kappax)) * c["LEX"])                          # (4.E14) (<= 1)
    Fx0 = magic(Bx, Cx, Dx, Ex, kappax) + SVx                                          # (4.E9)
    return dict(Cx=Cx, mux=mux, Dx=Dx, Kxk=Kxk, Bx=Bx, SHx=SHx, SVx=SVx, kappax=kappax, Ex=Ex, Fx0=Fx0)


def fy0(c: Coefficients, version: str, b: dict, Fz, alpha, ts: dict = NO_TURN_SLIP) -> dict:
    """Pure lateral slip (4.E19-4.E30); with turn slip zeta2, zeta3 and zeta4 (4.E80-4.E89)."""
    dfz, dpi, Fz0p, g = b["dfz"], b["dpi"], b["Fz0p"], b["gamma_y"]
    Cy = c["PCY1"] * c["LCY"]                                                          # (4.E21)
    z2 = ts["zeta2"]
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
                                                                * (1 + c["PPY2"] * dpi)))) * c["LKY"] * ts["zeta3"])
        Kya, Kya0 = stiffness(g), stiffness(0)
        SVyg = Fz * (c["PVY3"] + c["PVY4"] * dfz) * g * c["LKYC"] * b["LMUY_prime"] * b["low"] * z2   # (4.E28)
        SVy = Fz * (c["PVY1"] + c["PVY2"] * dfz) * c["LVY"] * b["LMUY_prime"] * b["low"] * z2 + SVyg  # (4.E29)
        Kyg0 = Fz * (c["PKY6"] + c["PKY7"] * dfz) * (1 + c["PPY5"] * dpi) * c["LKYC"]            # (4.E30)
        Kya_p = Kya + EPS_K * sgn1(Kya)                                                           # (4.E39) NOTE 2
        if ts["on"]:                                                                   # (4.E27) with zeta0 = 0
            KyRp0 = Kyg0 / (1 - ts["eps_gamma"])                                                  # (4.E89)
            CHyp = c["PHYP1"]                                                                     # (4.E85)
            DHyp = (c["PHYP2"] + c["PHYP3"] * dfz) * sgn1(b["cos_alpha_prime"])                   # (4.E86)
            EHyp = _le1(c, c["PHYP4"])                                                            # (4.E87)
            Kya0_p = Kya0 + EPS_K * sgn1(Kya0)
            BHyp = KyRp0 / (CHyp * DHyp * Kya0_p)                                                 # (4.E88)
            SHyp = magic(BHyp, CHyp, DHyp, EHyp, c["UNLOADED_RADIUS"] * ts["phi"]) * sgn1(b["cos_alpha_prime"])  # (4.E80)
            zeta4 = 1 + SHyp - SVyg / Kya_p                                                       # (4.E84)
            SHy = ((c["PHY1"] + c["PHY2"] * dfz) * c["LHY"] + zeta4 - 1) * b["low"]               # NOTE 8
        else:
            SHy = ((c["PHY1"] + c["PHY2"] * dfz) * c["LHY"] + (Kyg0 * g - SVyg) / Kya_p) * b["low"]   # (4.E27) NOTE 8
        shape_camber = c["PEY5"] * g**2
    Dy = muy * Fz * z2                                                                 # (4.E22)
    alphay = alpha + SHy                                                               # (4.E20)
    Ey = _le1(c, (c["PEY1"] + c["PEY2"] * dfz)
              * (1 + shape_camber - (c["PEY3"] + c["PEY4"] * g) * sp.sign(alphay)) * c["LEY"])   # (4.E24) (<= 1)
    By = Kya / (Cy * Dy + EPS_Y * sgn1(Dy))                                            # (4.E26) NOTE 2
    Fy0 = magic(By, Cy, Dy, Ey, alphay) + SVy                                          # (4.E19)
    return dict(Cy=Cy, muy=muy, Dy=Dy, Kya=Kya, Kya0=Kya0, Kyg0=Kyg0, SVyg=SVyg, SVy=SVy, SHy=SHy,
                alphay=alphay, Ey=Ey, By=By, Fy0=Fy0)


def _trail_and_residual(c: Coefficients, version: str, b: dict, y: dict, Fz, alpha, gamma, vx,
                        ts: dict = NO_TURN_SLIP, Gyk=None) -> dict:
    """Pneumatic trail and residual torque coefficients (4.E34-4.E47); ``Gyk`` for zeta7 (turn slip)."""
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
        Dt = Dt0 * (1 + c["QDZ3"] * g + c["QDZ4"] * g**2) * ts["zeta5"]                # (4.E43) NOTE 5
        Dr = (Fz * R0 * ((c["QDZ6"] + c["QDZ7"] * dfz) * c["LRES"] * ts["zeta2"]
                         + ((c["QDZ8"] + c["QDZ9"] * dfz) * (1 + c["PPZ2"] * dpi)
                            + (c["QDZ10"] + c["QDZ11"] * dfz) * sp.Abs(g)) * g * c["LKZC"] * ts["zeta0"])
              * b["LMUY_star"] * sp.sign(vx) * sp.cos(alpha))                          # (4.E47)
    Cr = sp.S.One                                                                      # (4.E46) zeta7 = 1
    if ts["on"]:                                                                       # NOTE 17
        Mzp_inf = c["QCRP1"] * sp.Abs(y["muy"]) * R0 * Fz * sp.sqrt(Fz / Fz0p) * c["LMP"]      # (4.95), > 0
        Mzp_inf = sp.Piecewise((Mzp_inf, Mzp_inf > 1e-6), (1e-6, True))
        CDrp = c["QDRP1"]                                                              # (4.96)
        DDrp = Mzp_inf / sp.sin(sp.pi / 2 * CDrp)                                      # (4.94)
        Kzgr0 = Fz * R0 * (c["QDZ8"] + c["QDZ9"] * dfz) * (1 + c["PPZ2"] * dpi) * c["LKZC"]   # (4.99)
        BDrp = Kzgr0 / (CDrp * DDrp * (1 - ts["eps_gamma"]))                           # MF-Tyre manual (MFeval)
        Drp = DDrp * sp.sin(CDrp * sp.atan(BDrp * R0 * ts["phit"]))                    # MF-Tyre manual (MFeval)
        Mzp90 = Mzp_inf * (2 / sp.pi) * sp.atan(c["QCRP2"] * R0 * sp.Abs(ts["phit"])) * Gyk   # (4.103)
        ratio = Mzp90 / (sp.Abs(Drp) + EPS_R)
        Cr = (2 / sp.pi) * sp.acos(sp.Piecewise((1, ratio > 1), (-1, ratio < -1), (ratio, True)))   # zeta7
        Dr = Dr + Drp                                                                  # + zeta8 - 1
    Dr *= b["low"]                                                                     # NOTE 8
    Et = _le1(c, (c["QEZ1"] + c["QEZ2"] * dfz + c["QEZ3"] * dfz**2)
              * (1 + (c["QEZ4"] + c["QEZ5"] * g) * (2 / sp.pi) * sp.atan(Bt * Ct * alphat)))   # (4.E44) (<= 1)
    Br = (c["QBZ9"] * c["LKY"] / b["LMUY_star"] + c["QBZ10"] * y["By"] * y["Cy"]) * ts["zeta6"]   # (4.E45)
    return dict(SHt=SHt, Kya_p=Kya_p, SHf=SHf, alphar=alphar, alphat=alphat, Bt=Bt, Ct=Ct, Dt=Dt, Et=Et,
                Br=Br, Cr=Cr, Dr=Dr)


def mz0(c: Coefficients, version: str, b: dict, y: dict, Fy0_no_camber, Fz, alpha, gamma, vx,
        ts: dict = NO_TURN_SLIP, Gyk=None) -> dict:
    """Pure-slip aligning torque (4.E31-4.E47)."""
    t_ = _trail_and_residual(c, version, b, y, Fz, alpha, gamma, vx, ts, Gyk)
    cap = b["cos_alpha_prime"]
    t0 = magic_cos(t_["Bt"], t_["Ct"], t_["Dt"], t_["Et"], t_["alphat"]) * cap        # (4.E33)
    Mz0_prime = -t0 * Fy0_no_camber                                                    # (4.E32) NOTE 4
    Mzr0 = t_["Dr"] * sp.cos(t_["Cr"] * sp.atan(t_["Br"] * t_["alphar"])) * cap       # (4.E36) NOTE 15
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
    Exa = _le1(c, c["REX1"] + c["REX2"] * b["dfz"])                                    # (4.E56) NOTE 11
    SHxa = c["RHX1"]                                                                   # (4.E57)
    Bxa = (c["RBX1"] + c["RBX3"] * g**2) * sp.cos(sp.atan(c["RBX2"] * kappa)) * c["LXAL"]   # (4.E54)
    Gxa = weighting(Bxa, Cxa, Exa, alpha + SHxa, SHxa)                                 # (4.E51-53)
    return dict(Gxa=Gxa, Exa=Exa, Fx=Gxa * x["Fx0"])                                   # (4.E50)


def fy_combined(c: Coefficients, b: dict, y: dict, Fy0, kappa, alpha, ts: dict = NO_TURN_SLIP) -> dict:
    """Combined slip lateral force (4.E58-4.E67); ``Fy0`` is the pure-slip force to weight."""
    g, dfz = b["gamma_y"], b["dfz"]
    DVyk = (y["muy"] * b["Fz"] * (c["RVY1"] + c["RVY2"] * dfz + c["RVY3"] * g)
            * sp.cos(sp.atan(c["RVY4"] * alpha)) * ts["zeta2"])                        # (4.E67)
    SVyk = DVyk * sp.sin(c["RVY5"] * sp.atan(c["RVY6"] * kappa)) * c["LVYKA"] * b["low"]   # (4.E66) NOTE 8
    SHyk = c["RHY1"] + c["RHY2"] * dfz                                                 # (4.E65)
    Eyk = _le1(c, c["REY1"] + c["REY2"] * dfz)                                         # (4.E64) NOTE 11
    Cyk = c["RCY1"]                                                                    # (4.E63)
    Byk = ((c["RBY1"] + c["RBY4"] * g**2) * sp.cos(sp.atan(c["RBY2"] * (alpha - c["RBY3"]))) * c["LYKA"])  # (4.E62)
    Gyk = weighting(Byk, Cyk, Eyk, kappa + SHyk, SHyk)                                 # (4.E59-61)
    return dict(Gyk=Gyk, Eyk=Eyk, SVyk=SVyk, Fy=Gyk * Fy0 + SVyk)                      # (4.E58)


def mz_combined(c: Coefficients, version: str, b: dict, x: dict, z: dict, Fx, Fy, Fy_prime, SVyk,
                kappa, gamma) -> dict:
    """Combined slip aligning torque (4.E71-4.E78 with NOTES 12-15).

    ``Fy_prime`` is F'y = Gyk Fy0(gamma = 0) (MF 6.x, 4.E74); ``SVyk`` the kappa-induced lateral
    force (MF 5.2 subtracts it from the full Fy)."""
    R0 = c["UNLOADED_RADIUS"]
    ratio2 = (x["Kxk"] / z["Kya_p"]) ** 2 * kappa**2
    alphat_eq = sp.atan(sp.sqrt(sp.tan(z["alphat"]) ** 2 + ratio2)) * sp.sign(z["alphat"])   # (A55) NOTE 12
    alphar_eq = sp.atan(sp.sqrt(sp.tan(z["alphar"]) ** 2 + ratio2)) * sp.sign(z["alphar"])   # (A54) NOTE 12
    s = R0 * (c["SSZ1"] + c["SSZ2"] * (Fy / c["FNOMIN"]) + (c["SSZ3"] + c["SSZ4"] * b["dfz"]) * b["gamma_z"]) * c["LS"]  # (A56) NOTE 13
    cap = b["cos_alpha_prime"]
    t = magic_cos(z["Bt"], z["Ct"], z["Dt"], z["Et"], alphat_eq) * cap * c["LFZO"] * b["low"]   # (4.E73) NOTES 14, 8
    Mzr = z["Dr"] * sp.cos(z["Cr"] * sp.atan(z["Br"] * alphar_eq))                     # (4.E75); low is in Dr
    if version == "mf52":
        Mz_prime = -t * (Fy - SVyk)                                                    # NOTE 15
    else:
        Mz_prime = -t * Fy_prime                                                       # (4.E72) NOTE 4
    return dict(t=t, s=s, Mzr=Mzr, alphat_eq=alphat_eq, alphar_eq=alphar_eq, Mz=Mz_prime + Mzr + s * Fx)   # (4.E71)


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
    """Effective rolling radius Re and (6.x) tyre deflection rho and loaded radius Rl from the vertical
    model (Pacejka 2012 §4.3.2, A3.2-A3.3 / MF-Tyre 6.1, also for 'mf62'; 5.2: Re only; NOTE 16)."""
    R0, Fz0, V0 = c["UNLOADED_RADIUS"], c["FNOMIN"], c["LONGVL"]
    Cz = c["VERTICAL_STIFFNESS"]
    if version != "mf52":
        Cz = Cz * (1 + c["PFZ1"] * b["dpi"])
    Re_guess = R0 * c["Q_RE0"]
    omega = (1 + kappa) * vx / Re_guess                    # spin from kappa = Omega Re / Vx - 1
    R_omega = R0 * (c["Q_RE0"] + c["Q_V1"] * (omega * R0 / V0) ** 2)   # free radius grows with speed
    Re = R_omega - (Fz0 / Cz) * (c["DREFF"] * sp.atan(c["BREFF"] * Fz / Fz0) + c["FREFF"] * Fz / Fz0)
    out = dict(Re=Re, omega=omega)
    if version == "mf52":
        return out
    # Q_FZ1 from the nominal stiffness: the pressure factor enters once, through k below.
    q_fz1 = sp.sqrt((c["VERTICAL_STIFFNESS"] * R0 / Fz0) ** 2 - 4 * c["Q_FZ2"])
    speed = 1 + c["Q_V2"] * sp.Abs(omega) * R0 / V0
    pressure = 1 + c["PFZ1"] * b["dpi"]
    k = (speed - (c["Q_FCX"] * Fx / Fz0) ** 2 - (c["Q_FCY"] * Fy / Fz0) ** 2) * pressure       # (A3.3)
    load = Fz / (Fz0 * k)
    # Fz = Fz0 k (q_fz1 x + Q_FZ2 x^2) with x = rho/R0, solved in the form stable for Q_FZ2 -> 0
    x = 2 * load / (q_fz1 + sp.sqrt(q_fz1**2 + 4 * c["Q_FZ2"] * load))
    rho, Rl = x * R0, R_omega - x * R0
    out.update(rho=rho, Rl=Rl)
    return out


def contact_patch(c: Coefficients, version: str, b: dict, Fz) -> dict:
    """Contact patch half length a and half width b [m] (NOTE 16): Besselink et al. (2010) eqs 9-10
    for 6.x, the MF-Tyre 5.2 manual for 5.2; the load is capped where the tyre would bottom
    (R0 - Fz/Cz < RIM_RADIUS + BOTTOM_OFFST), as MFeval does."""
    R0, Fz0, w = c["UNLOADED_RADIUS"], c["FNOMIN"], c["WIDTH"]
    Cz = c["VERTICAL_STIFFNESS"] * (1 + c["PFZ1"] * b["dpi"]) if version != "mf52" else c["VERTICAL_STIFFNESS"]
    if "RIM_RADIUS" in c.values:
        Fz = sp.Min(Fz, (R0 - c["RIM_RADIUS"] - c["BOTTOM_OFFST"]) * Cz)
    if version == "mf52":
        if c.value("Q_A1") == 0 and c.value("Q_A2") == 0:   # MFeval's empirical defaults
            import math
            y = math.log10(c.value("UNLOADED_RADIUS") * c.value("VERTICAL_STIFFNESS") / c.value("FNOMIN"))
            qa1 = -0.0388 * y**3 + 0.2509 * y**2 - 0.6283 * y + 0.6279
            qa1, qa2 = sp.Float(qa1), sp.Float(1.693 * qa1**2)
        else:
            qa1, qa2 = c["Q_A1"], c["Q_A2"]
        return dict(a=R0 * (qa2 * Fz / Fz0 + qa1 * sp.sqrt(Fz / Fz0)), b=w / 2)
    r = Fz / (Cz * R0)
    return dict(a=R0 * (c["Q_RA2"] * r + c["Q_RA1"] * sp.sqrt(r)), b=w * (c["Q_RB2"] * r + c["Q_RB1"] * sp.cbrt(r)))
