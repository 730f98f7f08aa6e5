"""A straightforward hand-written Magic Formula 6.1 (combined slip, steady state).

This is the baseline of ``bench_tire.py`` and an independent second implementation that the
tests compare camber's generated code against.  It is written directly from Pacejka (2012),
Appendix 3, with the same documented choices as ``camber.symbolic.tyres.magic_formula`` (A_mu =
1, signed epsilons, alpha* = alpha, Mz with zero-camber Fy, TNO Mx/My forms, low-speed
factors, the MF-Tyre combined-slip Mz forms of NOTES 12-14 (A54/A55 equivalent angles, s with
FNOMIN, t with LFZO), no turn slip).  ``benchmarks/mf_reference.py`` is the complete second
implementation (MF 5.2, 6.1, 6.2, every output, limits, turn slip) the tests use.  ``xp`` is the array namespace: ``numpy`` for arrays, ``math`` for
plain-Python scalars.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np


def _sign(x):
    return (x > 0) - (x < 0)


#: the few functions the formula needs, on Python floats and on NumPy arrays
SCALAR = SimpleNamespace(sin=math.sin, cos=math.cos, tan=math.tan, atan=math.atan, exp=math.exp, sqrt=math.sqrt,
                         pi=math.pi, abs=abs, sign=_sign, where=lambda c, a, b: a if c else b)
ARRAY = SimpleNamespace(sin=np.sin, cos=np.cos, tan=np.tan, atan=np.arctan, exp=np.exp, sqrt=np.sqrt, pi=np.pi,
                        abs=np.abs, sign=np.sign, where=np.where)



def mf61(c: dict, Fz, kappa, alpha, gamma, vx, p, xp=ARRAY):
    """Fx, Fy, Mx, My, Mz of MF 6.1 combined slip.  ``c``: .tir values (SI), missing keys default
    to 1 for scaling factors and 0 otherwise (the caller fills them)."""
    eps = 1e-6
    sgn1 = lambda v: xp.where(v >= 0, 1.0, -1.0)
    contact = xp.where(Fz > 0, 1.0, 0.0)   # no load, no force
    Fz = xp.where(Fz > 0, Fz, 0.0)
    R0, Fz0, V0 = c["UNLOADED_RADIUS"], c["FNOMIN"], c["LONGVL"]
    Fz0p = Fz0 * c["LFZO"]
    dfz = (Fz - Fz0p) / Fz0p
    dpi = (p - c["NOMPRES"]) / c["NOMPRES"]
    avx = xp.abs(vx)
    Vsy = xp.tan(alpha) * avx
    cos_ap = vx / (xp.sqrt(vx * vx + Vsy * Vsy) + eps)
    low = xp.where(avx < c["VXLOW"], 1 - 0.5 * (1 + xp.cos(xp.pi * vx / c["VXLOW"])), 1.0)
    low_lin = xp.where(avx < c["VXLOW"], avx / c["VXLOW"], 1.0)
    LMUX, LMUY = c["LMUX"], c["LMUY"]

    def mf(B, C, D, E, x):
        return D * xp.sin(C * xp.atan(B * x - E * (B * x - xp.atan(B * x))))

    # --- Fx0 ---
    Cx = c["PCX1"] * c["LCX"]
    mux = (c["PDX1"] + c["PDX2"] * dfz) * (1 + c["PPX3"] * dpi + c["PPX4"] * dpi**2) * (1 - c["PDX3"] * gamma**2) * LMUX
    Dx = mux * Fz
    Kxk = Fz * (c["PKX1"] + c["PKX2"] * dfz) * xp.exp(c["PKX3"] * dfz) * (1 + c["PPX1"] * dpi + c["PPX2"] * dpi**2) * c["LKX"]
    Bx = Kxk / (Cx * Dx + eps * sgn1(Dx))
    SHx = (c["PHX1"] + c["PHX2"] * dfz) * c["LHX"] * low
    SVx = Fz * (c["PVX1"] + c["PVX2"] * dfz) * c["LVX"] * LMUX * low
    kx = kappa + SHx
    Ex = (c["PEX1"] + c["PEX2"] * dfz + c["PEX3"] * dfz**2) * (1 - c["PEX4"] * xp.sign(kx)) * c["LEX"]
    Fx0 = mf(Bx, Cx, Dx, Ex, kx) + SVx

    # --- Fy0 (with camber, and at zero camber for Mz) ---
    def lateral(g):
        Kya = (c["PKY1"] * Fz0p * (1 + c["PPY1"] * dpi) * (1 - c["PKY3"] * xp.abs(g))
               * xp.sin(c["PKY4"] * xp.atan((Fz / Fz0p) / ((c["PKY2"] + c["PKY5"] * g**2) * (1 + c["PPY2"] * dpi))))
               * c["LKY"])
        muy = (c["PDY1"] + c["PDY2"] * dfz) * (1 + c["PPY3"] * dpi + c["PPY4"] * dpi**2) * (1 - c["PDY3"] * g**2) * LMUY
        Dy = muy * Fz
        Cy = c["PCY1"] * c["LCY"]
        SVyg = Fz * (c["PVY3"] + c["PVY4"] * dfz) * g * c["LKYC"] * LMUY * low
        SVy = Fz * (c["PVY1"] + c["PVY2"] * dfz) * c["LVY"] * LMUY * low + SVyg
        Kyg0 = Fz * (c["PKY6"] + c["PKY7"] * dfz) * (1 + c["PPY5"] * dpi) * c["LKYC"]
        Kyap = Kya + eps * sgn1(Kya)
        SHy = ((c["PHY1"] + c["PHY2"] * dfz) * c["LHY"] + (Kyg0 * g - SVyg) / Kyap) * low
        ay = alpha + SHy
        Ey = (c["PEY1"] + c["PEY2"] * dfz) * (1 + c["PEY5"] * g**2 - (c["PEY3"] + c["PEY4"] * g) * xp.sign(ay)) * c["LEY"]
        By = Kya / (Cy * Dy + eps * sgn1(Dy))
        Fy0 = mf(By, Cy, Dy, Ey, ay) + SVy
        # combined-slip weighting of this Fy0
        DVyk = Dy * (c["RVY1"] + c["RVY2"] * dfz + c["RVY3"] * g) * xp.cos(xp.atan(c["RVY4"] * alpha))
        SVyk = DVyk * xp.sin(c["RVY5"] * xp.atan(c["RVY6"] * kappa)) * c["LVYKA"] * low
        SHyk = c["RHY1"] + c["RHY2"] * dfz
        Eyk = c["REY1"] + c["REY2"] * dfz
        Cyk = c["RCY1"]
        Byk = (c["RBY1"] + c["RBY4"] * g**2) * xp.cos(xp.atan(c["RBY2"] * (alpha - c["RBY3"]))) * c["LYKA"]
        G = lambda v: xp.cos(Cyk * xp.atan(Byk * v - Eyk * (Byk * v - xp.atan(Byk * v))))
        Gyk = G(kappa + SHyk) / G(SHyk)
        return dict(Kya=Kya, Kyap=Kyap, SHy=SHy, SVy=SVy, By=By, Cy=Cy, Fy0=Fy0, Gyk=Gyk, SVyk=SVyk)

    y = lateral(gamma)
    y0 = lateral(0.0 * gamma)

    # --- combined Fx, Fy ---
    Bxa = (c["RBX1"] + c["RBX3"] * gamma**2) * xp.cos(xp.atan(c["RBX2"] * kappa)) * c["LXAL"]
    Cxa, Exa, SHxa = c["RCX1"], c["REX1"] + c["REX2"] * dfz, c["RHX1"]
    Gx = lambda v: xp.cos(Cxa * xp.atan(Bxa * v - Exa * (Bxa * v - xp.atan(Bxa * v))))
    Fx = Gx(alpha + SHxa) / Gx(SHxa) * Fx0
    Fy = y["Gyk"] * y["Fy0"] + y["SVyk"]
    Fy_prime = y["Gyk"] * y0["Fy0"]          # Gyk at the actual camber (NOTE 4)

    # --- Mz ---
    SHt = c["QHZ1"] + c["QHZ2"] * dfz + (c["QHZ3"] + c["QHZ4"] * dfz) * gamma
    alphar = alpha + y["SHy"] + y["SVy"] / y["Kyap"]
    alphat = alpha + SHt
    Bt = (c["QBZ1"] + c["QBZ2"] * dfz + c["QBZ3"] * dfz**2) * (1 + c["QBZ4"] * gamma + c["QBZ5"] * xp.abs(gamma)) * c["LKY"] / LMUY
    Ct = c["QCZ1"]
    Dt = (Fz * (R0 / Fz0p) * (c["QDZ1"] + c["QDZ2"] * dfz) * (1 - c["PPZ1"] * dpi) * c["LTR"] * xp.sign(vx)
          * (1 + c["QDZ3"] * gamma + c["QDZ4"] * gamma**2))
    Et = (c["QEZ1"] + c["QEZ2"] * dfz + c["QEZ3"] * dfz**2) * (1 + (c["QEZ4"] + c["QEZ5"] * gamma) * (2 / xp.pi) * xp.atan(Bt * Ct * alphat))
    Br = c["QBZ9"] * c["LKY"] / LMUY + c["QBZ10"] * y["By"] * y["Cy"]
    Dr = (Fz * R0 * ((c["QDZ6"] + c["QDZ7"] * dfz) * c["LRES"]
                     + ((c["QDZ8"] + c["QDZ9"] * dfz) * (1 + c["PPZ2"] * dpi) + (c["QDZ10"] + c["QDZ11"] * dfz) * xp.abs(gamma))
                     * gamma * c["LKZC"]) * LMUY * xp.sign(vx) * xp.cos(alpha)) * low
    r2 = (Kxk / y["Kyap"]) ** 2 * kappa**2
    at_eq = xp.atan(xp.sqrt(xp.tan(alphat)**2 + r2)) * xp.sign(alphat)      # (A55)
    ar_eq = xp.atan(xp.sqrt(xp.tan(alphar)**2 + r2)) * xp.sign(alphar)      # (A54)
    t = Dt * xp.cos(Ct * xp.atan(Bt * at_eq - Et * (Bt * at_eq - xp.atan(Bt * at_eq)))) * cos_ap * c["LFZO"] * low
    s = R0 * (c["SSZ1"] + c["SSZ2"] * (Fy / Fz0) + (c["SSZ3"] + c["SSZ4"] * dfz) * gamma) * c["LS"]   # (A56)
    Mzr = Dr * xp.cos(xp.atan(Br * ar_eq))
    Mz = -t * Fy_prime + Mzr + s * Fx

    # --- Mx, My ---
    Mx = (R0 * Fz * c["LMX"] * (c["QSX1"] * c["LVMX"] - c["QSX2"] * gamma * (1 + c["PPMX1"] * dpi)
                                - c["QSX12"] * gamma * xp.abs(gamma) + c["QSX3"] * Fy / Fz0
                                + c["QSX4"] * xp.cos(c["QSX5"] * xp.atan((c["QSX6"] * Fz / Fz0) ** 2))
                                * xp.sin(c["QSX7"] * gamma + c["QSX8"] * xp.atan(c["QSX9"] * Fy / Fz0))
                                + c["QSX10"] * xp.atan(c["QSX11"] * Fz / Fz0) * gamma)
          + R0 * c["LMX"] * Fy * (c["QSX13"] + c["QSX14"] * xp.abs(gamma)))
    v = vx / V0
    My = (-xp.sign(vx) * R0 * Fz0 * (c["QSY1"] + c["QSY2"] * Fx / Fz0 + c["QSY3"] * xp.abs(v) + c["QSY4"] * v**4
                                     + (c["QSY5"] + c["QSY6"] * Fz / Fz0) * gamma**2)
          * (Fz / Fz0) ** c["QSY7"] * (p / c["NOMPRES"]) ** c["QSY8"] * c["LMY"] * low_lin)
    return Fx * contact, Fy * contact, Mx * contact, My * contact, Mz * contact


SCALING = ("LFZO", "LCX", "LMUX", "LEX", "LKX", "LHX", "LVX", "LCY", "LMUY", "LEY", "LKY", "LKYC", "LKZC",
           "LHY", "LVY", "LTR", "LRES", "LXAL", "LYKA", "LVYKA", "LS", "LMX", "LVMX", "LMY", "LMP")


class Coefficients(dict):
    """.tir values with the defaults the formula needs (1 for scaling factors, 0 otherwise)."""

    def __missing__(self, key):
        if key == "VXLOW":
            return 1.0
        if key == "NOMPRES":
            return self.get("INFLPRES", 0.0)
        return 1.0 if key in SCALING else 0.0
