"""A second, independently hand-written Magic Formula: MF 5.2 / PAC2002, MF 6.1 and MF 6.2, steady state.

Written straight from the documented equations (Pacejka 2012, Appendix 3, "4.E*"; Besselink et al.
2010, "A*"; the MF-Tyre forms MFeval reproduces) with the choices listed as NOTE 1-17 in
``camber/symbolic/tyres/magic_formula/equations.py`` — but *not* from that code: this is plain
vectorised NumPy in one straight pass per output, with its own coefficient defaults, so that a
slip in camber's SymPy source (a flipped sign, a wrong coefficient, a missing factor) shows up as a
mismatch in ``tests/codegen/test_tyre_reference.py``.

It also evaluates what camber deliberately leaves out, so that the difference can be measured:

* ``book=True``: the book's forms where MF-Tyre differs (NOTES 11-15 off): E not limited in the
  combined weights, 4.E77/4.E78 equivalent slip angles, Fz0' in s, no LFZO on t, the 6.x Mz form
  for MF 5.2 too;
* ``Rl62``: MF-Tyre 6.2's implicit vertical model (MFeval ``calculateFz62``) solved by bisection.

Use :func:`evaluate` (arrays or scalars; NumPy broadcasting).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["evaluate", "Tyre", "rl62"]

EPS = 1e-6
_ONE_BY_DEFAULT = {"VXLOW": 1.0, "Q_RE0": 1.0}


class Tyre:
    """.tir values (SI) with the documented defaults: 1 for the L* scaling factors, VXLOW = 1 m/s,
    Q_RE0 = 1, NOMPRES = INFLPRES, everything else 0."""

    def __init__(self, values: dict, version: str):
        self.v = {k.upper(): float(x) for k, x in values.items() if isinstance(x, (int, float))}
        self.version = version

    def __getattr__(self, key):
        v = self.__dict__["v"]
        if key in v:
            return v[key]
        if key in _ONE_BY_DEFAULT:
            return _ONE_BY_DEFAULT[key]
        if key == "NOMPRES":
            return v.get("INFLPRES", 0.0)
        if key.startswith("L") and key.isupper() and key not in ("LONGVL",):
            return 1.0
        return 0.0

    def has(self, key):
        return key in self.v


def _s1(x):
    """sign with sign(0) = +1."""
    return np.where(x >= 0, 1.0, -1.0)


def _sine(B, C, D, E, x):
    return D * np.sin(C * np.arctan(B * x - E * (B * x - np.arctan(B * x))))


def _cosine(B, C, D, E, x):
    return D * np.cos(C * np.arctan(B * x - E * (B * x - np.arctan(B * x))))


def evaluate(values: dict, version: str, Fz, kappa, alpha, gamma=0.0, vx=None, p=None, phit=0.0, *,
             combined=True, limits=False, turn_slip=False, book=False) -> dict:
    """All outputs of the steady-state Magic Formula at the given inputs (SI, ISO-W).

    Returns a dict with Fx, Fy, Mx, My, Mz (combined, or pure with ``combined=False``), Fx0, Fy0,
    Mz0, Kxk, Kya, muy, t, and, where the file has the data, Re, rho, Rl, a, b.
    """
    T = Tyre(values, version)
    mf52 = version == "mf52"
    vx = T.LONGVL if vx is None else vx
    p = T.NOMPRES if p is None else p
    Fz_in, kap, alp, gam, vx, pr, ph = np.broadcast_arrays(*[np.asarray(a, float) for a in
                                                            (Fz, kappa, alpha, gamma, vx, p, phit)])
    on_ground = Fz_in > 0
    Fz, kap, alp, gam, pr = Fz_in, kap, alp, gam, pr
    if limits:
        def clip(x, lo, hi):
            if T.has(lo):
                x = np.maximum(x, getattr(T, lo))
            if T.has(hi):
                x = np.minimum(x, getattr(T, hi))
            return x
        Fz, kap, alp = clip(Fz, "FZMIN", "FZMAX"), clip(kap, "KPUMIN", "KPUMAX"), clip(alp, "ALPMIN", "ALPMAX")
        gam, pr = clip(gam, "CAMMIN", "CAMMAX"), clip(pr, "PRESMIN", "PRESMAX")
    Fz = np.maximum(Fz, 0.0)

    def lim(E):
        return np.minimum(E, 1.0) if limits else E

    R0, FN, V0 = T.UNLOADED_RADIUS, T.FNOMIN, T.LONGVL
    Fz0 = FN * T.LFZO                         # 4.E1
    dfz = Fz / Fz0 - 1.0                      # 4.E2a
    dpi = 0.0 if mf52 else pr / T.NOMPRES - 1.0
    Vsy = np.tan(alp) * np.abs(vx)
    Vsx = -kap * np.abs(vx)
    cosap = vx / (np.hypot(vx, Vsy) + EPS)    # 4.E6
    if T.has("LMUV"):
        red = 1.0 + T.LMUV * np.hypot(Vsx, Vsy) / V0
        lmux, lmuy = T.LMUX / red, T.LMUY / red
    else:
        lmux, lmuy = T.LMUX, T.LMUY
    slow = np.abs(vx) < T.VXLOW
    w_low = np.where(slow, 0.5 - 0.5 * np.cos(np.pi * vx / T.VXLOW), 1.0)
    w_lin = np.where(slow, np.abs(vx) / T.VXLOW, 1.0)
    gx = gam * (T.LGAX if mf52 else 1.0)
    gy = gam * (T.LGAY if mf52 else 1.0)
    gz = gam * (T.LGAZ if mf52 else 1.0)
    sv = np.sign(vx)

    # ---- turn slip: spin and the zetas (MF 6.x) ----
    if turn_slip:
        assert not mf52
        Cz_n = T.VERTICAL_STIFFNESS * (1 + T.PFZ1 * dpi)
        om0 = (1 + kap) * vx / (R0 * T.Q_RE0)
        Re_ts = (R0 * (T.Q_RE0 + T.Q_V1 * (om0 * R0 / V0) ** 2)
                 - FN / Cz_n * (T.DREFF * np.arctan(T.BREFF * Fz / FN) + T.FREFF * Fz / FN)) \
            if T.has("VERTICAL_STIFFNESS") else R0 * T.Q_RE0
        omega_ts = (1 + kap) * vx / Re_ts
        eg = T.PECP1 * (1 + T.PECP2 * dfz)
        Vcp = np.where(slow, T.VXLOW * _s1(vx), np.sqrt(vx**2 + Vsy**2))
        phi = ph + (1 - eg) * omega_ts * np.sin(gam) / Vcp          # book 4.76, phit = -psi_dot/Vc'
        z1 = np.cos(np.arctan(T.PDXP1 * (1 + T.PDXP2 * dfz) * np.cos(np.arctan(T.PDXP3 * kap)) * R0 * phi))
        Rp = R0 * np.abs(phi)
        z2 = np.cos(np.arctan(T.PDYP1 * (1 + T.PDYP2 * dfz) * np.cos(np.arctan(T.PDYP3 * np.tan(alp)))
                              * (Rp + T.PDYP4 * np.sqrt(Rp))))
        z3 = np.cos(np.arctan(T.PKYP1 * (R0 * phi) ** 2))
        z5 = np.cos(np.arctan(T.QDTP1 * R0 * phi))
        z6 = np.cos(np.arctan(T.QBRP1 * R0 * phi))
        z0 = 0.0
    else:
        z0 = z1 = z2 = z3 = z5 = z6 = 1.0

    # ---- Fx0 ----
    mux = (T.PDX1 + T.PDX2 * dfz) * (1 - T.PDX3 * gx * gx) * lmux
    Kxk = Fz * (T.PKX1 + T.PKX2 * dfz) * np.exp(T.PKX3 * dfz) * T.LKX
    if not mf52:
        mux = mux * (1 + T.PPX3 * dpi + T.PPX4 * dpi * dpi)
        Kxk = Kxk * (1 + T.PPX1 * dpi + T.PPX2 * dpi * dpi)
    Cx = T.PCX1 * T.LCX
    Dx = mux * Fz * z1
    Bx = Kxk / (Cx * Dx + EPS * _s1(Dx))
    SHx = (T.PHX1 + T.PHX2 * dfz) * T.LHX * w_low
    SVx = Fz * (T.PVX1 + T.PVX2 * dfz) * T.LVX * lmux * w_low * z1
    kx = kap + SHx
    Ex = lim((T.PEX1 + T.PEX2 * dfz + T.PEX3 * dfz * dfz) * (1 - T.PEX4 * np.sign(kx)) * T.LEX)
    Fx0 = _sine(Bx, Cx, Dx, Ex, kx) + SVx

    # ---- Fy0 (at camber g, or at zero camber without turn slip) ----
    def lateral(g, ts):
        zz2, zz3 = (z2, z3) if ts else (1.0, 1.0)
        if mf52:
            muy = (T.PDY1 + T.PDY2 * dfz) * (1 - T.PDY3 * g * g) * lmuy
            K0 = T.PKY1 * Fz0 * np.sin(2 * np.arctan(Fz / (T.PKY2 * Fz0))) * T.LKY
            Kya = K0 * (1 - T.PKY3 * np.abs(g))
            SVg = Fz * (T.PVY3 + T.PVY4 * dfz) * g * lmuy * w_low
            SVy = Fz * (T.PVY1 + T.PVY2 * dfz) * T.LVY * lmuy * w_low + SVg
            SHy = ((T.PHY1 + T.PHY2 * dfz) * T.LHY + T.PHY3 * g) * w_low
            Kyg = K0 * T.PHY3 * T.LGAY + Fz * (T.PVY3 + T.PVY4 * dfz) * T.LGAY * lmuy
            Ey_c = 0.0
        else:
            muy = ((T.PDY1 + T.PDY2 * dfz) * (1 + T.PPY3 * dpi + T.PPY4 * dpi**2) * (1 - T.PDY3 * g * g) * lmuy)

            def K(gg):
                return (T.PKY1 * Fz0 * (1 + T.PPY1 * dpi) * (1 - T.PKY3 * np.abs(gg)) * T.LKY * zz3
                        * np.sin(T.PKY4 * np.arctan(Fz / Fz0 / ((T.PKY2 + T.PKY5 * gg * gg) * (1 + T.PPY2 * dpi)))))
            Kya, K0 = K(g), K(0.0)
            Kyg = Fz * (T.PKY6 + T.PKY7 * dfz) * (1 + T.PPY5 * dpi) * T.LKYC
            SVg = Fz * (T.PVY3 + T.PVY4 * dfz) * g * T.LKYC * lmuy * w_low * zz2
            SVy = Fz * (T.PVY1 + T.PVY2 * dfz) * T.LVY * lmuy * w_low * zz2 + SVg
            Kp = Kya + EPS * _s1(Kya)
            base = (T.PHY1 + T.PHY2 * dfz) * T.LHY
            if ts and turn_slip:
                KyR = Kyg / (1 - eg)
                DH = (T.PHYP2 + T.PHYP3 * dfz) * _s1(vx)
                EH = lim(T.PHYP4)
                BH = KyR / (T.PHYP1 * DH * (K0 + EPS * _s1(K0)))
                SHyp = _sine(BH, T.PHYP1, DH, EH, R0 * phi) * _s1(vx)
                SHy = (base + SHyp - SVg / Kp) * w_low          # zeta0 = 0, zeta4 - 1
            else:
                SHy = (base + (Kyg * g - SVg) / Kp) * w_low
            Ey_c = T.PEY5 * g * g
        Dy = muy * Fz * zz2
        ay = alp + SHy
        Ey = lim((T.PEY1 + T.PEY2 * dfz) * (1 + Ey_c - (T.PEY3 + T.PEY4 * g) * np.sign(ay)) * T.LEY)
        Cy = T.PCY1 * T.LCY
        By = Kya / (Cy * Dy + EPS * _s1(Dy))
        return dict(Fy0=_sine(By, Cy, Dy, Ey, ay) + SVy, muy=muy, Kya=Kya, SHy=SHy, SVy=SVy, By=By, Cy=Cy)

    L = lateral(gy, True)
    L0 = lateral(0.0 * gy, False)

    # ---- combined weights ----
    def G(B, C, E, x, S):
        return np.cos(C * np.arctan(B * x - E * (B * x - np.arctan(B * x)))) / \
            np.cos(C * np.arctan(B * S - E * (B * S - np.arctan(B * S))))
    Exa = T.REX1 + T.REX2 * dfz
    Eyk = T.REY1 + T.REY2 * dfz
    if limits and not book:
        Exa, Eyk = np.minimum(Exa, 1.0), np.minimum(Eyk, 1.0)
    Bxa = (T.RBX1 + T.RBX3 * gx * gx) * np.cos(np.arctan(T.RBX2 * kap)) * T.LXAL
    Gxa = G(Bxa, T.RCX1, Exa, alp + T.RHX1, T.RHX1)
    Byk = (T.RBY1 + T.RBY4 * gy * gy) * np.cos(np.arctan(T.RBY2 * (alp - T.RBY3))) * T.LYKA
    SHyk = T.RHY1 + T.RHY2 * dfz
    Gyk = G(Byk, T.RCY1, Eyk, kap + SHyk, SHyk)          # camber in Byk: also for F'y (NOTE 4)
    SVyk = (L["muy"] * Fz * (T.RVY1 + T.RVY2 * dfz + T.RVY3 * gy) * np.cos(np.arctan(T.RVY4 * alp)) * z2
            * np.sin(T.RVY5 * np.arctan(T.RVY6 * kap)) * T.LVYKA * w_low)
    Fx_c = Gxa * Fx0
    Fy_c = Gyk * L["Fy0"] + SVyk

    # ---- aligning torque ----
    Kyp = L["Kya"] + EPS * _s1(L["Kya"])
    a_r = alp + L["SHy"] + L["SVy"] / Kyp
    a_t = alp + T.QHZ1 + T.QHZ2 * dfz + (T.QHZ3 + T.QHZ4 * dfz) * gz
    Bt = (T.QBZ1 + T.QBZ2 * dfz + T.QBZ3 * dfz**2) * (1 + T.QBZ4 * gz + T.QBZ5 * np.abs(gz)) * T.LKY / lmuy
    Ct = T.QCZ1
    Dt = Fz * R0 / Fz0 * (T.QDZ1 + T.QDZ2 * dfz) * T.LTR * sv * (1 + T.QDZ3 * gz + T.QDZ4 * gz * gz)
    if mf52:
        Dr_c = (T.QDZ8 + T.QDZ9 * dfz) * gz
    else:
        Dt = Dt * (1 - T.PPZ1 * dpi) * z5
        Dr_c = ((T.QDZ8 + T.QDZ9 * dfz) * (1 + T.PPZ2 * dpi) + (T.QDZ10 + T.QDZ11 * dfz) * np.abs(gz)) * gz * T.LKZC * z0
    Dr = Fz * R0 * ((T.QDZ6 + T.QDZ7 * dfz) * T.LRES * z2 + Dr_c) * lmuy * sv * np.cos(alp)
    Cr = 1.0
    if turn_slip:
        Mi = np.maximum(T.QCRP1 * np.abs(L["muy"]) * R0 * Fz * np.sqrt(Fz / Fz0) * T.LMP, 1e-6)
        DD = Mi / np.sin(0.5 * np.pi * T.QDRP1)
        Kz = Fz * R0 * (T.QDZ8 + T.QDZ9 * dfz) * (1 + T.PPZ2 * dpi) * T.LKZC
        BD = Kz / (T.QDRP1 * DD * (1 - eg))
        Drp = DD * np.sin(T.QDRP1 * np.arctan(BD * R0 * ph))
        M90 = Mi * (2 / np.pi) * np.arctan(T.QCRP2 * R0 * np.abs(ph)) * Gyk
        Cr = (2 / np.pi) * np.arccos(np.clip(M90 / (np.abs(Drp) + 1e-12), -1.0, 1.0))
        Dr = Dr + Drp
    Dr = Dr * w_low
    Et = lim((T.QEZ1 + T.QEZ2 * dfz + T.QEZ3 * dfz**2) * (1 + (T.QEZ4 + T.QEZ5 * gz) * (2 / np.pi) * np.arctan(Bt * Ct * a_t)))
    Br = (T.QBZ9 * T.LKY / lmuy + T.QBZ10 * L["By"] * L["Cy"]) * z6
    t0 = _cosine(Bt, Ct, Dt, Et, a_t) * cosap
    Mz0 = -t0 * L0["Fy0"] + Dr * np.cos(Cr * np.arctan(Br * a_r)) * cosap
    r2 = (Kxk / Kyp * kap) ** 2
    if book:
        at_eq, ar_eq = np.sqrt(a_t**2 + r2) * np.sign(a_t), np.sqrt(a_r**2 + r2) * np.sign(a_r)
        s = R0 * (T.SSZ1 + T.SSZ2 * Fy_c / Fz0 + (T.SSZ3 + T.SSZ4 * dfz) * gz) * T.LS
        t = _cosine(Bt, Ct, Dt, Et, at_eq) * cosap * w_low
    else:
        at_eq = np.arctan(np.sqrt(np.tan(a_t) ** 2 + r2)) * np.sign(a_t)
        ar_eq = np.arctan(np.sqrt(np.tan(a_r) ** 2 + r2)) * np.sign(a_r)
        s = R0 * (T.SSZ1 + T.SSZ2 * Fy_c / FN + (T.SSZ3 + T.SSZ4 * dfz) * gz) * T.LS
        t = _cosine(Bt, Ct, Dt, Et, at_eq) * cosap * T.LFZO * w_low
    Mzr = Dr * np.cos(Cr * np.arctan(Br * ar_eq))
    if mf52 and not book:
        Mz_c = -t * (Fy_c - SVyk) + Mzr + s * Fx_c
    else:
        Mz_c = -t * (Gyk * L0["Fy0"]) + Mzr + s * Fx_c

    Fx, Fy, Mz = (Fx_c, Fy_c, Mz_c) if combined else (Fx0, L["Fy0"], Mz0)

    # ---- overturning and rolling resistance moments ----
    if mf52:
        Mx = R0 * Fz * T.LMX * (T.QSX1 * T.LVMX - T.QSX2 * gx + T.QSX3 * Fy / FN)
        My = R0 * Fz * T.LMY * (T.QSY1 + T.QSY2 * Fx / FN + T.QSY3 * np.abs(vx / V0) + T.QSY4 * (vx / V0) ** 4)
    else:
        q = Fy / FN
        Mx = R0 * T.LMX * (Fz * (T.QSX1 * T.LVMX - T.QSX2 * gam * (1 + T.PPMX1 * dpi) - T.QSX12 * gam * np.abs(gam)
                                 + T.QSX3 * q
                                 + T.QSX4 * np.cos(T.QSX5 * np.arctan((T.QSX6 * Fz / FN) ** 2))
                                 * np.sin(T.QSX7 * gam + T.QSX8 * np.arctan(T.QSX9 * q))
                                 + T.QSX10 * np.arctan(T.QSX11 * Fz / FN) * gam)
                           + Fy * (T.QSX13 + T.QSX14 * np.abs(gam)))
        My = (R0 * FN * T.LMY * (T.QSY1 + T.QSY2 * Fx / FN + T.QSY3 * np.abs(vx / V0) + T.QSY4 * (vx / V0) ** 4
                                 + (T.QSY5 + T.QSY6 * Fz / FN) * gam**2)
              * (Fz / FN) ** T.QSY7 * (pr / T.NOMPRES) ** T.QSY8)
    My = -np.sign(vx) * My * w_lin

    c = on_ground.astype(float)
    out = dict(Fx=Fx * c, Fy=Fy * c, Mx=Mx * c, My=My * c, Mz=Mz * c, Fx0=Fx0 * c, Fy0=L["Fy0"] * c, Mz0=Mz0 * c,
               Kxk=Kxk, Kya=L["Kya"], muy=L["muy"], mux=mux, t=t if combined else t0)

    # ---- radii, contact patch ----
    if T.has("VERTICAL_STIFFNESS"):
        Cz0 = T.VERTICAL_STIFFNESS
        Cz = Cz0 * (1 + T.PFZ1 * dpi) if not mf52 else Cz0
        om = (1 + kap) * vx / (R0 * T.Q_RE0)
        Rw = R0 * (T.Q_RE0 + T.Q_V1 * (om * R0 / V0) ** 2)
        out["Re"] = Rw - FN / Cz * (T.DREFF * np.arctan(T.BREFF * Fz / FN) + T.FREFF * Fz / FN)
        if not mf52:
            QFZ1 = math.sqrt((Cz0 * R0 / FN) ** 2 - 4 * T.Q_FZ2)
            ext = (1 + T.Q_V2 * R0 / V0 * np.abs(om) - (T.Q_FCX * Fx / FN) ** 2 - (T.Q_FCY * Fy / FN) ** 2) \
                * (1 + T.PFZ1 * dpi) * FN
            # Q_FZ2 x^2 + QFZ1 x - Fz/ext = 0, positive root
            if T.Q_FZ2 != 0:
                xx = (-QFZ1 + np.sqrt(QFZ1**2 + 4 * T.Q_FZ2 * Fz / ext)) / (2 * T.Q_FZ2)
            else:
                xx = Fz / ext / QFZ1
            out["rho"] = xx * R0
            out["Rl"] = Rw - xx * R0
            if version == "mf62":
                out["Rl62"] = rl62(T, gam, om, Rw, dpi, Fx, Fy, Fz)
        if T.has("WIDTH"):
            Fzc = Fz
            if T.has("RIM_RADIUS"):
                Fzc = np.minimum(Fz, (R0 - T.RIM_RADIUS - T.BOTTOM_OFFST) * Cz)
            if mf52:
                qa1, qa2 = T.Q_A1, T.Q_A2
                if qa1 == 0 and qa2 == 0:
                    yl = math.log10(R0 * Cz0 / FN)
                    qa1 = -0.0388 * yl**3 + 0.2509 * yl**2 - 0.6283 * yl + 0.6279
                    qa2 = 1.693 * qa1**2
                out["a"] = R0 * (qa2 * Fzc / FN + qa1 * np.sqrt(Fzc / FN))
                out["b"] = np.full_like(Fzc, T.WIDTH / 2)
            else:
                n = Fzc / (Cz * R0)
                out["a"] = R0 * (T.Q_RA2 * n + T.Q_RA1 * np.sqrt(n))
                out["b"] = T.WIDTH * (T.Q_RB2 * n + T.Q_RB1 * n ** (1 / 3))
    return out


def _fz62(T: Tyre, gam, om, Rw, dpi, Rl, Fx, Fy):
    """MF-Tyre 6.2 vertical force at a loaded radius (MFeval calculateFz62, as NOTE 16 describes)."""
    R0, FN, V0 = T.UNLOADED_RADIUS, T.FNOMIN, T.LONGVL
    QFZ1 = math.sqrt((T.VERTICAL_STIFFNESS * R0 / FN) ** 2 - 4 * T.Q_FZ2)
    Sfyg = (T.Q_FYS1 + T.Q_FYS2 * (Rl / Rw) + T.Q_FYS3 * (Rl / Rw) ** 2) * gam
    rho_fr = np.maximum(Rw - Rl, 0.0)
    rtw = (1.075 - 0.5 * T.ASPECT_RATIO) * T.WIDTH
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = ((T.Q_CAM1 * Rl + T.Q_CAM2 * Rl**2) * gam) / ((T.Q_CAM1 * Rw + T.Q_CAM2 * Rw**2) * gam)
    rho_g = np.where(gam == 0, 0.0, np.nan_to_num(ratio) ** 2 * rtw / 8 * np.abs(np.tan(gam))) \
        - T.Q_CAM3 * rho_fr * np.abs(gam)
    rho = np.maximum(rho_fr + rho_g, 1e-12)
    f = (1 + T.Q_V2 * R0 / V0 * np.abs(om) - (T.Q_FCX * Fx / FN) ** 2
         - ((rho / R0) ** T.Q_FCY2 * T.Q_FCY * (Fy - Sfyg) / FN) ** 2) * (1 + T.PFZ1 * dpi)
    return f * (QFZ1 * rho / R0 + T.Q_FZ2 * (rho / R0) ** 2) * FN


def rl62(T: Tyre, gam, om, Rw, dpi, Fx, Fy, Fz, iterations=80):
    """Loaded radius of the MF-Tyre 6.2 vertical model: Fz62(Rl) = Fz by bisection on [0.5 R0, R_Omega]."""
    lo = np.broadcast_to(0.5 * T.UNLOADED_RADIUS, np.shape(Fz)).astype(float).copy()
    hi = np.broadcast_to(Rw, np.shape(Fz)).astype(float).copy()
    for _ in range(iterations):      # Fz62 falls as Rl grows
        mid = 0.5 * (lo + hi)
        too_stiff = _fz62(T, gam, om, Rw, dpi, mid, Fx, Fy) > Fz
        lo, hi = np.where(too_stiff, mid, lo), np.where(too_stiff, hi, mid)
    return 0.5 * (lo + hi)
