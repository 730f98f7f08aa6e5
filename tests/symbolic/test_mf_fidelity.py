"""MF-Tyre / MFeval forms of the combined slip (NOTES 4, 11-16 in ``equations.py``), by hand.

Each test computes one quantity with plain ``math`` from the .tir coefficients at one point and
checks camber's SymPy model against it, and checks that the book's form (what camber computed
before) gives a different number there, so the test fails if the book form came back.

Coefficients are overridden where that isolates a term: e.g. QBZ1 = QBZ2 = QBZ3 = 0 makes
Bt = 0 (4.E40), so the trail is t = Dt cos(alpha') LFZO exactly; QDZ6..QDZ9 = 0 make Dr = 0, so
Mzr = 0; SSZ1..SSZ4 = 0 make s = 0 (4.E71-4.E76).
"""

from __future__ import annotations

import math

import pytest
import sympy as sp

from camber.io.tir import read_tir
from camber.symbolic.tyres import magic_formula
from camber.symbolic.tyres.base import Fz as FZ, alpha as ALPHA, gamma as GAMMA, kappa as KAPPA, p as P, vx as VX
from camber.tyres import _resolve


@pytest.fixture(scope="module")
def files():
    return {k: read_tir(_resolve(f)).values_si() for k, f in
            (("mf52", "mf52_example.tir"), ("mf61", "mf61_example.tir"))}


@pytest.fixture(scope="module")
def models(files):
    out = {}
    for key, v in files.items():
        for limits in (False, True):
            out[key, limits] = magic_formula(v, key, tyreside="right", limits=limits, where=key)
    return out


def coef(v, k):
    return v[k] if k in v else (1.0 if k.startswith("L") else 0.0)


def value(model, name, overrides=None, *, Fz, kappa=0.0, alpha=0.0, gamma=0.0, vx=15.0):
    """One output at one point, exact SymPy, with coefficient overrides {KEY: value}."""
    subs = model.parameters.defaults()
    subs.update({sp.Symbol(k, real=True): x for k, x in (overrides or {}).items()})
    prm = model.parameters
    pt = {FZ: Fz, KAPPA: kappa, ALPHA: alpha, GAMMA: gamma, VX: vx,
          P: prm["NOMPRES"].value if "NOMPRES" in prm else 0.0}
    return float(model.expression(name).xreplace(subs).xreplace(pt).evalf(30))


def weight(B, C, E, x, S):
    f = lambda u: math.cos(C * math.atan(B * u - E * (B * u - math.atan(B * u))))  # noqa: E731
    return f(x) / f(S)


def cos_alpha_prime(vx, alpha):
    vsy = math.tan(alpha) * abs(vx)
    return vx / (math.sqrt(vx**2 + vsy**2) + 1e-6)


# trail isolated: Bt = 0, Dr = 0, s = 0
ISOLATE_TRAIL = {"QBZ1": 0.0, "QBZ2": 0.0, "QBZ3": 0.0, "QDZ6": 0.0, "QDZ7": 0.0, "QDZ8": 0.0, "QDZ9": 0.0,
                 "QDZ10": 0.0, "QDZ11": 0.0, "SSZ1": 0.0, "SSZ2": 0.0, "SSZ3": 0.0, "SSZ4": 0.0}


def trail_dt(v, Fz, gamma, lfzo=None, version="mf61"):
    """Dt (4.E42-43 with NOTE 5; nominal pressure, vx > 0)."""
    c = lambda k: coef(v, k)  # noqa: E731
    Fz0p = v["FNOMIN"] * (c("LFZO") if lfzo is None else lfzo)
    dfz = Fz / Fz0p - 1
    g = gamma * (c("LGAZ") if version == "mf52" else 1.0)
    return Fz * (v["UNLOADED_RADIUS"] / Fz0p) * (c("QDZ1") + c("QDZ2") * dfz) * c("LTR") * (1 + c("QDZ3") * g + c("QDZ4") * g**2)


# ------------------------------------------------------------------------------------------------
# 1. E <= 1 in the combined-slip weights (NOTE 11)
# ------------------------------------------------------------------------------------------------

def test_exa_is_limited_to_one_with_limits(models, files):
    """mf52_example at Fz = 3 kN: Exa = REX1 + REX2 dfz = 1.12 (4.E56).  With limits (MFeval's default
    mode) Gxa uses Exa = 1; without, the file's 1.12."""
    v = files["mf52"]
    Fz, kappa, alpha = 3000.0, 0.06, 0.1
    dfz = Fz / v["FNOMIN"] - 1
    Exa = v["REX1"] + v["REX2"] * dfz
    assert Exa == pytest.approx(1.12, abs=0.01)
    Bxa = v["RBX1"] * math.cos(math.atan(v["RBX2"] * kappa))          # RBX3 = 0, LXAL = 1 in the file
    assert coef(v, "RBX3") == 0 and coef(v, "LXAL") == 1
    S = v["RHX1"]                                                     # SHxa (4.E57)
    G_clipped = weight(Bxa, v["RCX1"], 1.0, alpha + S, S)
    G_book = weight(Bxa, v["RCX1"], Exa, alpha + S, S)
    assert abs(G_clipped - G_book) > 1e-3 * G_book
    for limits, G in ((True, G_clipped), (False, G_book)):
        m = models["mf52", limits]
        ratio = value(m, "Fx", Fz=Fz, kappa=kappa, alpha=alpha) / value(m, "Fx0", Fz=Fz, kappa=kappa, alpha=alpha)
        assert ratio == pytest.approx(G, rel=1e-10), limits


def test_eyk_is_limited_to_one_with_limits(models, files):
    """Eyk = REY1 + REY2 dfz (4.E64), REY1 set to 1.4 so that Eyk > 1 at nominal load: with limits Gyk uses 1."""
    v = files["mf61"]
    Fz, kappa, alpha = v["FNOMIN"], 0.1, 0.05
    over = {"REY1": 1.4, "REY2": 0.0, "RVY1": 0.0, "RVY2": 0.0, "RVY3": 0.0}     # SVyk = 0
    Byk = (v["RBY1"] + coef(v, "RBY4") * 0.0) * math.cos(math.atan(v["RBY2"] * (alpha - v["RBY3"]))) * coef(v, "LYKA")
    S = coef(v, "RHY1")
    G_clipped, G_book = weight(Byk, v["RCY1"], 1.0, kappa + S, S), weight(Byk, v["RCY1"], 1.4, kappa + S, S)
    assert abs(G_clipped - G_book) > 1e-3
    for limits, G in ((True, G_clipped), (False, G_book)):
        m = models["mf61", limits]
        fy, fy0 = (value(m, o, over, Fz=Fz, kappa=kappa, alpha=alpha) for o in ("Fy", "Fy0"))
        assert fy / fy0 == pytest.approx(G, rel=1e-10), limits


# ------------------------------------------------------------------------------------------------
# 2. MF 5.2 combined Mz with the full, camber-dependent Fy (NOTE 15); MF 6.x with F'y (NOTE 4)
# ------------------------------------------------------------------------------------------------

def test_mf52_mz_uses_the_full_cambered_fy(models, files):
    """MF 5.2: Mz = -t (Fy - SVyk) + Mzr + s Fx.  With the trail isolated and kappa = 0 (SVyk = 0,
    alpha_eq = alpha): Mz = -Dt cos(alpha') LFZO Fy(gamma), not -t Fy(gamma = 0) (the 6.x form)."""
    v, m = files["mf52"], models["mf52", False]
    Fz, alpha, gamma, vx = 5000.0, 0.03, 0.1, 15.0
    t = trail_dt(v, Fz, gamma, version="mf52") * cos_alpha_prime(vx, alpha) * coef(v, "LFZO")
    fy = value(m, "Fy", Fz=Fz, alpha=alpha, gamma=gamma)
    fy_flat = value(m, "Fy0", Fz=Fz, alpha=alpha, gamma=0.0)
    assert abs(fy - fy_flat) > 0.005 * abs(fy)                     # camber matters at this point (1.2 %)
    assert value(m, "Mz", ISOLATE_TRAIL, Fz=Fz, alpha=alpha, gamma=gamma, vx=vx) == pytest.approx(-t * fy, rel=1e-10)


def test_mf61_mz_uses_gyk_at_camber_times_flat_fy0(models, files):
    """MF 6.1: F'y = Gyk(gamma) Fy0(gamma = 0) (4.E74, NOTE 4).  RBY4 = 100 makes Gyk depend on camber;
    trail isolated (t = Dt cos(alpha') LFZO is then exact only at kappa = 0, so the equivalent slip angle
    is checked separately): Mz / (-t) = Gyk(gamma) Fy0(0), which differs from Gyk(0) Fy0(0)."""
    v, m = files["mf61"], models["mf61", False]
    Fz, alpha, gamma, kappa, vx = 5000.0, 0.05, 0.06, 0.08, 15.0
    over = dict(ISOLATE_TRAIL, RBY4=100.0)
    Byk = lambda g: (v["RBY1"] + 100.0 * g**2) * math.cos(math.atan(v["RBY2"] * (alpha - v["RBY3"]))) * coef(v, "LYKA")  # noqa: E731
    dfz = Fz / v["FNOMIN"] - 1
    S = coef(v, "RHY1") + coef(v, "RHY2") * dfz
    Eyk = v["REY1"] + v["REY2"] * dfz
    G_cambered = weight(Byk(gamma), v["RCY1"], Eyk, kappa + S, S)
    G_flat = weight(Byk(0.0), v["RCY1"], Eyk, kappa + S, S)
    assert abs(G_cambered - G_flat) > 3e-3
    fy0_flat = value(m, "Fy0", over, Fz=Fz, alpha=alpha, gamma=0.0)
    # with Bt = 0 the trail does not depend on alpha_eq: t = Dt cos(alpha') LFZO
    t = trail_dt(v, Fz, gamma) * cos_alpha_prime(vx, alpha) * coef(v, "LFZO")
    Mz = value(m, "Mz", over, Fz=Fz, kappa=kappa, alpha=alpha, gamma=gamma, vx=vx)
    assert Mz == pytest.approx(-t * G_cambered * fy0_flat, rel=1e-10)


# ------------------------------------------------------------------------------------------------
# 3. equivalent slip angles (A54/A55, NOTE 12)
# ------------------------------------------------------------------------------------------------

def test_equivalent_trail_angle_is_the_a55_form(models, files):
    """alpha_t,eq = atan(sqrt(tan^2 alpha_t + (Kxk/K'ya)^2 kappa^2)) sgn(alpha_t).  Isolate the trail but
    keep Bt (QBZ* from the file), Et = 0 (QEZ* = 0), alpha_t = alpha (QHZ* = 0), SVyk = 0 (RVY* = 0),
    zero camber so F'y = Fy: Mz = -Dt cos(Ct atan(Bt alpha_t,eq)) cos(alpha') LFZO Fy."""
    v, m = files["mf61"], models["mf61", False]
    Fz, kappa, alpha, vx = 4500.0, 0.05, -0.25, 15.0
    over = {k: 0.0 for k in ("QDZ6", "QDZ7", "QDZ8", "QDZ9", "QDZ10", "QDZ11", "SSZ1", "SSZ2", "SSZ3", "SSZ4",
                             "QEZ1", "QEZ2", "QEZ3", "QEZ4", "QEZ5", "QHZ1", "QHZ2", "QHZ3", "QHZ4",
                             "RVY1", "RVY2", "RVY3")}
    dfz = Fz / v["FNOMIN"] - 1
    Bt = (v["QBZ1"] + v["QBZ2"] * dfz + v["QBZ3"] * dfz**2) * coef(v, "LKY") / coef(v, "LMUY")
    Kxk, Kya = value(m, "Kxk", over, Fz=Fz), value(m, "Kya", over, Fz=Fz, alpha=alpha)
    r = (Kxk / (Kya + 1e-6 * math.copysign(1, Kya))) * kappa
    a_eq = math.atan(math.sqrt(math.tan(alpha) ** 2 + r**2)) * math.copysign(1, alpha)      # A55
    a_book = math.sqrt(alpha**2 + r**2) * math.copysign(1, alpha)                           # 4.E77
    t = lambda a: trail_dt(v, Fz, 0.0) * math.cos(v["QCZ1"] * math.atan(Bt * a)) * cos_alpha_prime(vx, alpha) * coef(v, "LFZO")  # noqa: E731
    assert abs(t(a_eq) - t(a_book)) > 0.003 * abs(t(a_eq))
    fy = value(m, "Fy", over, Fz=Fz, kappa=kappa, alpha=alpha)
    assert value(m, "Mz", over, Fz=Fz, kappa=kappa, alpha=alpha, vx=vx) == pytest.approx(-t(a_eq) * fy, rel=1e-9)
    assert value(m, "t", over, Fz=Fz, kappa=kappa, alpha=alpha, vx=vx) == pytest.approx(t(a_eq), rel=1e-9)


# ------------------------------------------------------------------------------------------------
# 4. s with the unscaled FNOMIN (A56, NOTE 13) and the LFZO factor on t (NOTE 14)
# ------------------------------------------------------------------------------------------------

def test_moment_arm_s_uses_unscaled_fnomin(models, files):
    """Dt = 0 (QDZ1 = QDZ2 = 0) and Dr = 0 leave Mz = s Fx; with LFZO = 1.5,
    s = R0 (SSZ1 + SSZ2 Fy/FNOMIN + (SSZ3 + SSZ4 dfz) gamma) LS, dfz from Fz0' = LFZO FNOMIN."""
    v, m = files["mf61"], models["mf61", False]
    Fz, kappa, alpha, gamma = 5000.0, 0.07, 0.08, 0.03
    over = {"LFZO": 1.5, "QDZ1": 0.0, "QDZ2": 0.0, "QDZ6": 0.0, "QDZ7": 0.0, "QDZ8": 0.0, "QDZ9": 0.0,
            "QDZ10": 0.0, "QDZ11": 0.0}
    fx, fy = (value(m, o, over, Fz=Fz, kappa=kappa, alpha=alpha, gamma=gamma) for o in ("Fx", "Fy"))
    dfz = Fz / (1.5 * v["FNOMIN"]) - 1
    s = lambda fz0: v["UNLOADED_RADIUS"] * (v["SSZ1"] + v["SSZ2"] * fy / fz0 + (v["SSZ3"] + v["SSZ4"] * dfz) * gamma) * coef(v, "LS")  # noqa: E731
    assert abs(s(v["FNOMIN"]) - s(1.5 * v["FNOMIN"])) > 0.01 * abs(s(v["FNOMIN"]))
    assert value(m, "Mz", over, Fz=Fz, kappa=kappa, alpha=alpha, gamma=gamma) == pytest.approx(s(v["FNOMIN"]) * fx, rel=1e-10)


@pytest.mark.parametrize("key", ["mf61", "mf52"])
def test_trail_carries_lfzo(models, files, key):
    """t = Dt cos(alpha') LFZO with Bt = 0 (MFeval: 'multiplied by LFZO in the TNO dteval function'),
    Dt with Fz0' = LFZO FNOMIN; LFZO = 1.3, kappa = 0, zero camber."""
    v, m = files[key], models[key, False]
    Fz, alpha, vx = 6000.0, 0.07, 15.0
    over = dict(ISOLATE_TRAIL, LFZO=1.3)
    t = trail_dt(v, Fz, 0.0, lfzo=1.3, version=key) * cos_alpha_prime(vx, alpha)
    assert value(m, "t", over, Fz=Fz, alpha=alpha, vx=vx) == pytest.approx(1.3 * t, rel=1e-10)
    fy = value(m, "Fy", over, Fz=Fz, alpha=alpha, vx=vx)
    assert value(m, "Mz", over, Fz=Fz, alpha=alpha, vx=vx) == pytest.approx(-1.3 * t * fy, rel=1e-10)


# ------------------------------------------------------------------------------------------------
# pure-slip Mzr0 with cos(alpha') (NOTE 15), low-speed reductions of SVyk and t (NOTE 8)
# ------------------------------------------------------------------------------------------------

def test_pure_residual_torque_carries_cos_alpha_prime(models, files):
    """Mz0 with Dt = 0 is Mzr0 = Dr cos(atan(Br alpha_r)) cos(alpha') (4.E36 as MFeval), Dr by hand
    (4.E47, zero camber, nominal pressure): the cos(alpha') factor is 0.98 at alpha = 0.2."""
    v, m = files["mf61"], models["mf61", False]
    Fz, alpha, vx = 5000.0, 0.2, 15.0
    over = {"QDZ1": 0.0, "QDZ2": 0.0, "QBZ10": 0.0}
    dfz = Fz / v["FNOMIN"] - 1
    Dr = Fz * v["UNLOADED_RADIUS"] * (v["QDZ6"] + v["QDZ7"] * dfz) * coef(v, "LRES") * coef(v, "LMUY") * math.cos(alpha)
    Br = v["QBZ9"] * coef(v, "LKY") / coef(v, "LMUY")
    # alpha_r = alpha + SHy + SVy/Kya' with the zero-camber shifts (4.E27, 4.E29, 4.E38)
    c = lambda k: coef(v, k)  # noqa: E731
    SHy = (c("PHY1") + c("PHY2") * dfz) * c("LHY")
    SVy = Fz * (c("PVY1") + c("PVY2") * dfz) * c("LVY") * c("LMUY")
    Kya = value(m, "Kya", over, Fz=Fz, alpha=alpha)
    a_r = alpha + SHy + SVy / (Kya + 1e-6 * math.copysign(1, Kya))
    hand = Dr * math.cos(math.atan(Br * a_r)) * cos_alpha_prime(vx, alpha)
    assert value(m, "Mz0", over, Fz=Fz, alpha=alpha, vx=vx) == pytest.approx(hand, rel=1e-10)


def test_low_speed_reduces_svyk_and_the_combined_trail(models, files):
    """At vx = VXLOW/2 the smooth factor is 1 - (1 + cos(pi/2))/2 = 1/2: SVyk and the combined-slip t are
    halved (MFeval's low-speed model)."""
    v, m = files["mf61"], models["mf61", False]
    vlow = v["VXLOW"] / 2
    Fz, kappa, alpha = 5000.0, 0.1, 0.0
    # alpha = 0: Fy = Gyk Fy0 + SVyk; the SVyk part is what changes with RVY1 (4.E67)
    d = lambda vx: (value(m, "Fy", {"RVY1": v["RVY1"] + 0.1}, Fz=Fz, kappa=kappa, vx=vx)  # noqa: E731
                    - value(m, "Fy", Fz=Fz, kappa=kappa, vx=vx))
    assert abs(d(20.0)) > 1.0
    assert d(vlow) == pytest.approx(0.5 * d(20.0), rel=1e-9)
    over = dict(ISOLATE_TRAIL)
    t = lambda vx: value(m, "t", over, Fz=Fz, alpha=0.05, vx=vx) / cos_alpha_prime(vx, 0.05)  # noqa: E731
    assert t(vlow) == pytest.approx(0.5 * t(20.0), rel=1e-9)


# ------------------------------------------------------------------------------------------------
# contact patch and the 6.x vertical model with squared force coefficients (NOTE 16)
# ------------------------------------------------------------------------------------------------

def test_contact_patch_by_hand(models, files):
    """6.1: a = R0 (Q_RA2 r + Q_RA1 sqrt r), b = WIDTH (Q_RB2 r + Q_RB1 r^(1/3)), r = Fz/(Cz R0);
    5.2 (no Q_A1/Q_A2 in the file): MFeval's defaults Q_A1 = poly(log10(R0 Cz/Fz0)), Q_A2 = 1.693 Q_A1^2,
    a = R0 (Q_A2 Fz/Fz0 + Q_A1 sqrt(Fz/Fz0)), b = WIDTH/2."""
    v = files["mf61"]
    Fz = 4000.0
    r = Fz / (v["VERTICAL_STIFFNESS"] * v["UNLOADED_RADIUS"])
    a = v["UNLOADED_RADIUS"] * (v["Q_RA2"] * r + v["Q_RA1"] * math.sqrt(r))
    b = v["WIDTH"] * (v["Q_RB2"] * r + v["Q_RB1"] * r ** (1 / 3))
    assert value(models["mf61", False], "a", Fz=Fz) == pytest.approx(a, rel=1e-12)
    assert value(models["mf61", False], "b", Fz=Fz) == pytest.approx(b, rel=1e-12)
    w = files["mf52"]
    assert "Q_A1" not in w and "Q_A2" not in w
    y = math.log10(w["UNLOADED_RADIUS"] * w["VERTICAL_STIFFNESS"] / w["FNOMIN"])
    qa1 = -0.0388 * y**3 + 0.2509 * y**2 - 0.6283 * y + 0.6279
    a52 = w["UNLOADED_RADIUS"] * (1.693 * qa1**2 * Fz / w["FNOMIN"] + qa1 * math.sqrt(Fz / w["FNOMIN"]))
    assert value(models["mf52", False], "a", Fz=Fz) == pytest.approx(a52, rel=1e-12)
    assert value(models["mf52", False], "b", Fz=Fz) == pytest.approx(w["WIDTH"] / 2, rel=1e-14)
