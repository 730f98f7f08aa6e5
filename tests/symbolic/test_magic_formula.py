"""Tests for camber.symbolic.tyres.magic_formula: the equations against closed forms and hand values.

Reference: Pacejka, *Tire and Vehicle Dynamics*, 3rd ed. (2012), Appendix 3 (4.E1-4.E78), and the
choices listed (NOTE 1-9) in ``symbolic/tyres/magic_formula/equations.py``.  Every hand value
below is computed from the .tir coefficients directly, not from the model, so that a wrong
equation, a wrong coefficient lookup or a wrong scaling factor shows up as a mismatch.

The models are evaluated here with SymPy only (``xreplace`` of the parameter values, then either
a scalar substitution or ``sympy.lambdify`` for grids); the compiled NumPy/CasADi paths are
tested in ``tests/codegen/test_tyres.py``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import sympy as sp

from camber.errors import CamberError
from camber.io.tir import read_tir
from camber.symbolic.tyres import STANDARD_INPUTS, magic_formula
from camber.symbolic.tyres.base import Fz as FZ, alpha as ALPHA, gamma as GAMMA, kappa as KAPPA, p as P, vx as VX
from camber.tyres import _resolve

FILES = {"mf52": "mf52_example.tir", "mf61": "mf61_example.tir", "book": "pacejka_book_defaults.tir",
         "sedan": "Sedan_Pac02Tire.tir"}


# ------------------------------------------------------------------------------------------------
# fixtures and helpers
# ------------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def tirs():
    """``{key: TirFile}`` of the bundled files used here (read once)."""
    return {k: read_tir(_resolve(f)) for k, f in FILES.items()}


@pytest.fixture(scope="module")
def models(tirs):
    """Combined-slip models as the files describe them (no limits, no mirroring), built once."""
    return {k: magic_formula(t.values_si(), t.version, tyreside=t.tyreside, where=FILES[k])
            for k, t in tirs.items()}


def coef(values, key):
    """A coefficient as the documented default rule gives it: the file value, else 1 for L*, else 0."""
    if key in values:
        return values[key]
    return 1.0 if key.startswith("L") else 0.0


def point(model, Fz, kappa=0.0, alpha=0.0, gamma=0.0, vx=None, p=None):
    """Input substitution with the compiled-tyre defaults (vx = LONGVL, p = NOMPRES)."""
    prm = model.parameters
    vx = prm["LONGVL"].value if vx is None else vx
    p = (prm["NOMPRES"].value if "NOMPRES" in prm else 0.0) if p is None else p
    return {FZ: Fz, KAPPA: kappa, ALPHA: alpha, GAMMA: gamma, VX: vx, P: p}


def value(model, name, overrides=None, **inputs):
    """One output at one point, exact SymPy, with optional coefficient overrides ``{KEY: value}``."""
    subs = model.parameters.defaults()
    if overrides:
        subs.update({sp.Symbol(k, real=True): v for k, v in overrides.items()})
    expr = model.expression(name).xreplace(subs)
    return float(expr.xreplace(point(model, **inputs)).evalf(30))


def grid_function(model, name, overrides=None):
    """``f(Fz, kappa, alpha, gamma, vx, p, phit)`` on NumPy arrays, lambdified from the SymPy output."""
    subs = model.parameters.defaults()
    if overrides:
        subs.update({sp.Symbol(k, real=True): v for k, v in overrides.items()})
    return sp.lambdify(list(STANDARD_INPUTS), model.expression(name).xreplace(subs), modules="numpy")


def slope(model, name, wrt, overrides=None, **inputs):
    """d(output)/d(wrt) at a point, by SymPy differentiation.  The other inputs are substituted first, so
    that sign(alpha_y) in Ey (4.E24) has a plainly real argument and differentiates to a DiracDelta that
    multiplies (B x - atan(B x)) = 0 at the points used here."""
    subs = model.parameters.defaults()
    if overrides:
        subs.update({sp.Symbol(k, real=True): v for k, v in overrides.items()})
    pt = point(model, **inputs)
    at = pt.pop(wrt)
    d = sp.diff(model.expression(name).xreplace(subs).xreplace(pt), wrt).xreplace({wrt: at})
    return float(d.evalf(30))


def hand_lateral(v, version, Fz, g):
    """(SHy, SVy, Kya) by hand from the .tir values at nominal pressure and |vx| > VXLOW.

    MF6.x: Kya (4.E25), Kyg0 (4.E30), SVyg (4.E28), SHy (4.E27), SVy (4.E29);
    MF5.2 (PAC2002): Kya = PKY1 Fz0' sin(2 atan(Fz/(PKY2 Fz0'))) (1 - PKY3 |gy|) LKY, SHy with PHY3 gy,
    SVy with (PVY3 + PVY4 dfz) gy, gy = gamma LGAY."""
    c = lambda k: coef(v, k)  # noqa: E731
    Fz0p = v["FNOMIN"] * c("LFZO")
    dfz = (Fz - Fz0p) / Fz0p
    if version == "mf52":
        gy = g * c("LGAY")
        Kya = (c("PKY1") * Fz0p * math.sin(2 * math.atan(Fz / (c("PKY2") * Fz0p))) * (1 - c("PKY3") * abs(gy))
               * c("LKY"))
        SHy = (c("PHY1") + c("PHY2") * dfz) * c("LHY") + c("PHY3") * gy
        SVy = Fz * ((c("PVY1") + c("PVY2") * dfz) * c("LVY") + (c("PVY3") + c("PVY4") * dfz) * gy) * c("LMUY")
        return SHy, SVy, Kya
    Kya = (c("PKY1") * Fz0p * (1 - c("PKY3") * abs(g))
           * math.sin(c("PKY4") * math.atan((Fz / Fz0p) / (c("PKY2") + c("PKY5") * g**2))) * c("LKY"))
    Kyg0 = Fz * (c("PKY6") + c("PKY7") * dfz) * c("LKYC")
    SVyg = Fz * (c("PVY3") + c("PVY4") * dfz) * g * c("LKYC") * c("LMUY")
    SHy = (c("PHY1") + c("PHY2") * dfz) * c("LHY") + (Kyg0 * g - SVyg) / (Kya + 1e-6 * math.copysign(1, Kya))
    SVy = Fz * (c("PVY1") + c("PVY2") * dfz) * c("LVY") * c("LMUY") + SVyg
    return SHy, SVy, Kya



# ------------------------------------------------------------------------------------------------
# shifts: the sine vanishes at zero shifted slip, leaving the vertical shift (4.E9, 4.E19)
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("key", ["mf61", "mf52"])
@pytest.mark.parametrize("load", [0.7, 1.3])
def test_fx0_at_minus_shx_equals_svx(models, tirs, key, load):
    """Fx0(kappa = -SHx) = SVx with SHx = (PHX1 + PHX2 dfz) LHX, SVx = Fz (PVX1 + PVX2 dfz) LVX LMUX
    (4.E17, 4.E18), zero camber, vx = LONGVL well above VXLOW, p = NOMPRES."""
    v, m = tirs[key].values_si(), models[key]
    c = lambda k: coef(v, k)  # noqa: E731
    Fz0p = v["FNOMIN"] * c("LFZO")
    Fz = load * v["FNOMIN"]
    dfz = (Fz - Fz0p) / Fz0p
    SHx = (c("PHX1") + c("PHX2") * dfz) * c("LHX")
    SVx = Fz * (c("PVX1") + c("PVX2") * dfz) * c("LVX") * c("LMUX")
    assert abs(SVx) > 1.0 and abs(SHx) > 1e-5                 # the check is not trivially 0 = 0
    assert value(m, "Fx0", Fz=Fz, kappa=-SHx) == pytest.approx(SVx, rel=1e-10)
    # and combined Fx at alpha = 0 is the same (Gxa = 1 at alpha = 0)
    assert value(m, "Fx", Fz=Fz, kappa=-SHx) == pytest.approx(SVx, rel=1e-10)


@pytest.mark.parametrize("key", ["mf61", "mf52"])
@pytest.mark.parametrize("load, gamma", [(0.7, 0.0), (1.3, 0.0), (0.8, 0.04), (1.2, -0.05)])
def test_fy0_at_minus_shy_equals_svy(models, tirs, key, load, gamma):
    """Fy0(alpha = -SHy) = SVy, shifts by hand (see :func:`hand_lateral`): for MF6.1 the camber part
    (Kyg0 gamma - SVyg)/Kya' of SHy and SVyg of SVy (4.E27-4.E30); for MF5.2 PHY3 gamma_y and
    (PVY3 + PVY4 dfz) gamma_y."""
    v, m = tirs[key].values_si(), models[key]
    Fz = load * v["FNOMIN"]
    SHy, SVy, _ = hand_lateral(v, key, Fz, gamma)
    assert abs(SVy) > 1.0
    assert value(m, "Fy0", Fz=Fz, alpha=-SHy, gamma=gamma) == pytest.approx(SVy, rel=1e-9)
    assert value(m, "Fy", Fz=Fz, alpha=-SHy, gamma=gamma) == pytest.approx(SVy, rel=1e-9)   # kappa = 0
    if gamma == 0.0:   # the camber-free shifts in their plain closed forms
        c = lambda k: coef(v, k)  # noqa: E731
        dfz = (Fz - v["FNOMIN"] * c("LFZO")) / (v["FNOMIN"] * c("LFZO"))
        assert SHy == pytest.approx((c("PHY1") + c("PHY2") * dfz) * c("LHY"), rel=1e-9)
        assert SVy == pytest.approx(Fz * (c("PVY1") + c("PVY2") * dfz) * c("LVY") * c("LMUY"), rel=1e-12)


# ------------------------------------------------------------------------------------------------
# stiffnesses: closed forms and slopes at zero shifted slip
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("key", ["mf52", "mf61", "book"])
@pytest.mark.parametrize("load", [0.6, 1.0, 1.4])
def test_kxk_closed_form_and_slope(models, tirs, key, load):
    """Kxk = Fz (PKX1 + PKX2 dfz) exp(PKX3 dfz) LKX (4.E15, nominal pressure) is the output 'Kxk' and the
    slope dFx0/dkappa at kappa_x = 0 (exact up to the epsilon in Bx, 4.E16)."""
    v, m = tirs[key].values_si(), models[key]
    c = lambda k: coef(v, k)  # noqa: E731
    Fz0p = v["FNOMIN"] * c("LFZO")
    Fz = load * v["FNOMIN"]
    dfz = (Fz - Fz0p) / Fz0p
    Kxk = Fz * (c("PKX1") + c("PKX2") * dfz) * math.exp(c("PKX3") * dfz) * c("LKX")
    assert value(m, "Kxk", Fz=Fz) == pytest.approx(Kxk, rel=1e-12)
    SHx = (c("PHX1") + c("PHX2") * dfz) * c("LHX")
    assert slope(m, "Fx0", KAPPA, Fz=Fz, kappa=-SHx) == pytest.approx(Kxk, rel=1e-8)


def test_book_defaults_kya_hand_value(models, tirs):
    """README: Kya(Fz0) = PKY1 Fz0 sin(2 atan(1/PKY2)) = -15 * 4000 * sin(2 atan(1/2)) = -48000 N/rad
    (PKY4 = 2, the book's default curvature)."""
    v = tirs["book"].values_si()
    assert (v["PKY1"], v["PKY2"], v["PKY4"], v["FNOMIN"]) == (-15, 2, 2, 4000)
    hand = v["PKY1"] * v["FNOMIN"] * math.sin(2 * math.atan(1 / v["PKY2"]))
    assert hand == pytest.approx(-48000.0, rel=1e-14)
    assert value(models["book"], "Kya", Fz=4000.0) == pytest.approx(hand, rel=1e-12)
    # and at half load: PKY1 Fz0 sin(2 atan(0.5/2))
    assert value(models["book"], "Kya", Fz=2000.0) == pytest.approx(-15 * 4000 * math.sin(2 * math.atan(0.25)),
                                                                    rel=1e-12)


def test_mf52_kya_closed_form(models, tirs):
    """PAC2002: Kya = PKY1 Fz0' sin(2 atan(Fz / (PKY2 Fz0'))) (1 - PKY3 |gamma_y|) LKY."""
    v = tirs["mf52"].values_si()
    c = lambda k: coef(v, k)  # noqa: E731
    Fz0p = v["FNOMIN"] * c("LFZO")
    for Fz, g in [(3000.0, 0.0), (12000.0, 0.06), (9416.6, -0.1)]:
        hand = (c("PKY1") * Fz0p * math.sin(2 * math.atan(Fz / (c("PKY2") * Fz0p)))
                * (1 - c("PKY3") * abs(g * c("LGAY"))) * c("LKY"))
        assert value(models["mf52"], "Kya", Fz=Fz, gamma=g) == pytest.approx(hand, rel=1e-12)


@pytest.mark.parametrize("key", ["mf52", "mf61", "book"])
@pytest.mark.parametrize("gamma", [0.0, 0.03])
def test_kya_is_the_slope_at_alphay_zero(models, tirs, key, gamma):
    """By Cy Dy = Kya (4.E26): dFy0/dalpha at alpha_y = alpha + SHy = 0 equals the output 'Kya' (and the
    hand value), with SHy computed by hand (4.E27 / PAC2002)."""
    m, v = models[key], tirs[key].values_si()
    Fz = 0.9 * v["FNOMIN"]
    SHy, _, Kya = hand_lateral(v, m.options["version"], Fz, gamma)
    assert value(m, "Kya", Fz=Fz, gamma=gamma) == pytest.approx(Kya, rel=1e-12)
    assert slope(m, "Fy0", ALPHA, Fz=Fz, alpha=-SHy, gamma=gamma) == pytest.approx(Kya, rel=1e-8)


def test_book_camber_stiffness_is_dfy_dgamma(models, tirs):
    """Kyg0 = Fz (PKY6 + PKY7 dfz) LKYC (4.E30) = dFy/dgamma at alpha = gamma = 0 when all shifts are zero
    (pacejka_book_defaults: PHY*, PVY* = 0, so Fy ~ Kya SHy = Kyg0 gamma)."""
    v, m = tirs["book"].values_si(), models["book"]
    for Fz in (2500.0, 4000.0, 6000.0):
        dfz = (Fz - v["FNOMIN"]) / v["FNOMIN"]
        hand = Fz * (v["PKY6"] + coef(v, "PKY7") * dfz) * coef(v, "LKYC")
        assert value(m, "Kyg0", Fz=Fz) == pytest.approx(hand, rel=1e-12)
        for out in ("Fy0", "Fy"):
            assert slope(m, out, GAMMA, Fz=Fz) == pytest.approx(hand, rel=1e-8), out


# ------------------------------------------------------------------------------------------------
# scaling factors (Pacejka 2012, Table 4.4)
# ------------------------------------------------------------------------------------------------

def _peak(model, name, over, slip, overrides=None, Fz=None, gamma=0.0):
    """max |output| over a fine slip grid (kappa or alpha)."""
    f = grid_function(model, name, overrides)
    prm = model.parameters
    Fz = prm["FNOMIN"].value if Fz is None else Fz
    p0 = prm["NOMPRES"].value if "NOMPRES" in prm else 0.0
    s = np.linspace(*slip, 40001)
    args = dict(Fz=Fz, kappa=0.0, alpha=0.0, gamma=gamma, vx=prm["LONGVL"].value, p=p0, phit=0.0)
    args[over] = s
    return float(np.max(np.abs(f(*args.values()))))


def test_lmuy_doubles_the_peak_and_keeps_kya(models):
    """LMUY = 2: Dy = muy Fz doubles (4.E22-23); for the book tyre (no shifts) the peak |Fy0| is Dy, so it
    doubles too; By = Kya / (Cy Dy) halves, so the cornering stiffness is unchanged."""
    m = models["book"]
    muy1, muy2 = value(m, "muy", Fz=4000.0), value(m, "muy", {"LMUY": 2.0}, Fz=4000.0)
    assert muy2 == pytest.approx(2 * muy1, rel=1e-14)
    peak1 = _peak(m, "Fy0", "alpha", (0.0, 1.2))
    peak2 = _peak(m, "Fy0", "alpha", (0.0, 1.2), {"LMUY": 2.0})
    assert peak1 == pytest.approx(muy1 * 4000.0, rel=1e-6)        # sine peak = Dy
    assert peak2 == pytest.approx(2 * peak1, rel=1e-6)
    assert value(m, "Kya", {"LMUY": 2.0}, Fz=4000.0) == value(m, "Kya", Fz=4000.0)
    assert slope(m, "Fy0", ALPHA, {"LMUY": 2.0}, Fz=4000.0) == pytest.approx(
        slope(m, "Fy0", ALPHA, Fz=4000.0), rel=1e-9)


@pytest.mark.parametrize("key", ["book", "mf61"])
def test_lky_doubles_the_cornering_stiffness(models, tirs, key):
    """LKY = 2 doubles Kya (4.E25) and so the slope dFy0/dalpha at alpha_y = 0 (SHy at zero camber does not
    contain LKY)."""
    m, v = models[key], tirs[key].values_si()
    Fz = 0.8 * v["FNOMIN"]
    k1, k2 = value(m, "Kya", Fz=Fz), value(m, "Kya", {"LKY": 2.0}, Fz=Fz)
    assert k2 == pytest.approx(2 * k1, rel=1e-13)
    SHy = hand_lateral(v, "mf61", Fz, 0.0)[0]
    for lky, kya in ((1.0, k1), (2.0, k2)):
        assert slope(m, "Fy0", ALPHA, {"LKY": lky}, Fz=Fz, alpha=-SHy) == pytest.approx(kya, rel=1e-8)


@pytest.mark.parametrize("key", ["book", "mf61"])
def test_lmux_halves_the_peak_fx(models, key):
    """LMUX = 0.5 halves Dx and SVx (both carry LMUX, 4.E13, 4.E18), so max Fx0 = Dx + SVx halves."""
    m = models[key]
    peak1 = _peak(m, "Fx0", "kappa", (-1.0, 1.0))
    peak2 = _peak(m, "Fx0", "kappa", (-1.0, 1.0), {"LMUX": 0.5})
    assert peak2 == pytest.approx(0.5 * peak1, rel=1e-6)
    assert value(m, "mux", {"LMUX": 0.5}, Fz=3000.0) == pytest.approx(0.5 * value(m, "mux", Fz=3000.0), rel=1e-14)


def test_lfzo_scales_the_nominal_load(models, tirs):
    """LFZO = 1.5 makes Fz0' = 1.5 FNOMIN (4.E1): at Fz = Fz0', dfz = 0, so Kxk = Fz0' PKX1 LKX,
    mux = PDX1 LMUX and (book tyre) Kya = PKY1 Fz0' sin(2 atan(1/PKY2))."""
    v = tirs["mf61"].values_si()
    Fz0p = 1.5 * v["FNOMIN"]
    m = models["mf61"]
    over = {"LFZO": 1.5}
    assert value(m, "Kxk", over, Fz=Fz0p) == pytest.approx(Fz0p * v["PKX1"] * coef(v, "LKX"), rel=1e-12)
    assert value(m, "mux", over, Fz=Fz0p) == pytest.approx(v["PDX1"] * coef(v, "LMUX"), rel=1e-12)
    assert value(m, "Kxk", over, Fz=Fz0p) != pytest.approx(value(m, "Kxk", Fz=Fz0p), rel=1e-3)
    b = tirs["book"].values_si()
    hand = b["PKY1"] * 1.5 * b["FNOMIN"] * math.sin(2 * math.atan(1 / b["PKY2"]))
    assert value(models["book"], "Kya", over, Fz=1.5 * b["FNOMIN"]) == pytest.approx(hand, rel=1e-12)


# ------------------------------------------------------------------------------------------------
# combined slip
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("key", ["mf61", "mf52"])
@pytest.mark.parametrize("gamma", [0.0, 0.05])
def test_combined_reduces_to_pure_slip(models, key, gamma):
    """Gxa(alpha = 0) = 1 (4.E51: the weighting is normalised at alpha_s = SHxa, whatever RHX1), and at
    kappa = 0 Gyk = 1 and SVyk = DVyk sin(RVY5 atan(0)) = 0 (4.E59, 4.E66)."""
    m = models[key]
    Fz = 0.9 * m.parameters["FNOMIN"].value
    s = np.linspace(-0.8, 0.8, 321)
    p0 = m.parameters["NOMPRES"].value if "NOMPRES" in m.parameters else 0.0
    vx = m.parameters["LONGVL"].value
    fx, fx0 = (grid_function(m, o)(Fz, s, 0.0, gamma, vx, p0, 0.0) for o in ("Fx", "Fx0"))
    fy, fy0 = (grid_function(m, o)(Fz, 0.0, s, gamma, vx, p0, 0.0) for o in ("Fy", "Fy0"))
    np.testing.assert_allclose(fx, fx0, rtol=1e-13, atol=1e-9)
    np.testing.assert_allclose(fy, fy0, rtol=1e-13, atol=1e-9)
    # and the reduction does act away from the axes
    assert abs(value(m, "Fx", Fz=Fz, kappa=0.1, alpha=0.1, gamma=gamma)) < 0.95 * abs(
        value(m, "Fx0", Fz=Fz, kappa=0.1, alpha=0.1, gamma=gamma))


def _weight(B, C, E, x):
    return math.cos(C * math.atan(B * x - E * (B * x - math.atan(B * x))))


@pytest.mark.parametrize("kappa, alpha, gamma", [(0.05, 0.08, 0.0), (-0.2, -0.05, 0.03), (0.4, 0.2, -0.02)])
def test_combined_weights_by_hand_mf61(models, tirs, kappa, alpha, gamma):
    """Fx / Fx0 = Gxa (4.E51-4.E57) and Fy - Gyk Fy0 = SVyk (4.E58-4.E67), coefficients from the file."""
    v, m = tirs["mf61"].values_si(), models["mf61"]
    c = lambda k: coef(v, k)  # noqa: E731
    Fz = 5000.0
    dfz = (Fz - v["FNOMIN"] * c("LFZO")) / (v["FNOMIN"] * c("LFZO"))
    g = gamma
    Bxa = (c("RBX1") + c("RBX3") * g**2) * math.cos(math.atan(c("RBX2") * kappa)) * c("LXAL")
    Cxa, Exa, SHxa = c("RCX1"), c("REX1") + c("REX2") * dfz, c("RHX1")
    Gxa = _weight(Bxa, Cxa, Exa, alpha + SHxa) / _weight(Bxa, Cxa, Exa, SHxa)
    pt = dict(Fz=Fz, kappa=kappa, alpha=alpha, gamma=g)
    assert value(m, "Fx", **pt) / value(m, "Fx0", **pt) == pytest.approx(Gxa, rel=1e-11)
    Byk = (c("RBY1") + c("RBY4") * g**2) * math.cos(math.atan(c("RBY2") * (alpha - c("RBY3")))) * c("LYKA")
    Cyk, Eyk, SHyk = c("RCY1"), c("REY1") + c("REY2") * dfz, c("RHY1") + c("RHY2") * dfz
    Gyk = _weight(Byk, Cyk, Eyk, kappa + SHyk) / _weight(Byk, Cyk, Eyk, SHyk)
    Dy = value(m, "muy", **pt) * Fz
    DVyk = Dy * (c("RVY1") + c("RVY2") * dfz + c("RVY3") * g) * math.cos(math.atan(c("RVY4") * alpha))
    SVyk = DVyk * math.sin(c("RVY5") * math.atan(c("RVY6") * kappa)) * c("LVYKA")
    assert value(m, "Fy", **pt) == pytest.approx(Gyk * value(m, "Fy0", **pt) + SVyk, rel=1e-11)


def test_sedan_without_combined_coefficients_has_no_reduction(models, tirs):
    """Sedan_Pac02Tire has no RBX*/RBY*/RVY*: they default to 0, so Bxa = Byk = 0, G = 1, SVyk = 0."""
    v = tirs["sedan"].values_si()
    assert not any(k.startswith(("RBX", "RBY", "RCX", "RCY", "RVY")) for k in v)
    m = models["sedan"]
    assert m.parameters["RBX1"].value == 0.0 and m.parameters["LXAL"].value == 1.0
    for k, a in [(0.1, 0.1), (-0.3, 0.2), (0.6, -0.4)]:
        assert value(m, "Fx", Fz=4000.0, kappa=k, alpha=a) == pytest.approx(
            value(m, "Fx0", Fz=4000.0, kappa=k, alpha=a), rel=1e-14)
        assert value(m, "Fy", Fz=4000.0, kappa=k, alpha=a) == pytest.approx(
            value(m, "Fy0", Fz=4000.0, kappa=k, alpha=a), rel=1e-14)


def test_pure_option_returns_pure_forces(tirs):
    t = tirs["mf61"]
    pure = magic_formula(t.values_si(), "mf61", tyreside=t.tyreside, combined=False)
    assert pure.expression("Fx") == pure.expression("Fx0")
    assert pure.expression("Fy") == pure.expression("Fy0")
    assert pure.expression("Mz") == pure.expression("Mz0")
    assert "pure" in pure.description and pure.options["combined"] is False


# ------------------------------------------------------------------------------------------------
# pressure (MF6.1, 4.E2b, 4.E13, 4.E15, 4.E23, 4.E30)
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("ratio", [0.8, 1.25, 1.5])
def test_pressure_factors_mf61(models, tirs, ratio):
    v, m = tirs["mf61"].values_si(), models["mf61"]
    c = lambda k: coef(v, k)  # noqa: E731
    p0 = v["NOMPRES"]
    dpi = ratio - 1.0
    Fz = 5000.0
    at = lambda name, p: value(m, name, Fz=Fz, p=p)  # noqa: E731
    assert at("Kxk", ratio * p0) / at("Kxk", p0) == pytest.approx(1 + c("PPX1") * dpi + c("PPX2") * dpi**2,
                                                                  rel=1e-12)
    assert at("mux", ratio * p0) / at("mux", p0) == pytest.approx(1 + c("PPX3") * dpi + c("PPX4") * dpi**2,
                                                                  rel=1e-12)
    assert at("muy", ratio * p0) / at("muy", p0) == pytest.approx(1 + c("PPY3") * dpi + c("PPY4") * dpi**2,
                                                                  rel=1e-12)
    assert at("Kyg0", ratio * p0) / at("Kyg0", p0) == pytest.approx(1 + c("PPY5") * dpi, rel=1e-12)


def test_mf52_has_no_pressure_input(models):
    m = models["mf52"]
    assert P not in m.inputs and m.inputs == STANDARD_INPUTS[:5]
    assert all(P not in e.free_symbols for e in m.outputs.values())
    assert P in models["mf61"].inputs


# ------------------------------------------------------------------------------------------------
# mirroring, parameter sets, errors
# ------------------------------------------------------------------------------------------------

def test_mount_on_the_files_side_changes_nothing(models, tirs):
    t = tirs["mf61"]
    same = magic_formula(t.values_si(), "mf61", tyreside=t.tyreside, mount="right")
    for k, e in models["mf61"].outputs.items():
        assert same.outputs[k] == e, k
    assert same.options["tyreside"] == "right"
    other = magic_formula(t.values_si(), "mf61", tyreside=t.tyreside, mount="left")
    assert other.options["tyreside"] == "left"
    flip = {ALPHA: -ALPHA, GAMMA: -GAMMA}
    pt = point(other, 5000.0, kappa=0.07, alpha=0.06, gamma=0.02)
    for k, sign in (("Fy", -1), ("Mz", -1), ("Mx", -1), ("Fx", 1), ("My", 1), ("Kya", 1)):
        right = models["mf61"].at_defaults(k).xreplace(flip).xreplace(pt)
        assert float(other.at_defaults(k).xreplace(pt)) == pytest.approx(sign * float(right), rel=1e-12), k


def test_mount_without_a_known_side_changes_nothing(models, tirs):
    t = tirs["mf52"]
    assert t.tyreside == "unknown"
    left = magic_formula(t.values_si(), "mf52", tyreside=t.tyreside, mount="left")
    assert all(left.outputs[k] == e for k, e in models["mf52"].outputs.items())


def test_parameters_are_exactly_the_coefficients_used(models, tirs):
    """Every free symbol of the outputs is an input or a parameter, and every parameter appears;
    values are the file's (SI), missing keys take the documented defaults."""
    for key, m in models.items():
        free = set().union(*(e.free_symbols for e in m.outputs.values())) - set(STANDARD_INPUTS)
        assert free == set(m.parameter_symbols), key
        v = tirs[key].values_si()
        physical = {"VXLOW": 1.0, "Q_RE0": 1.0, "NOMPRES": v.get("INFLPRES", 0.0)}
        for name in m.parameters:
            expected = v[name] if name in v else physical.get(name, coef(v, name))
            assert m.parameters[name].value == expected, (key, name)
    # the Sedan file lacks the combined-slip and rolling coefficients: they are parameters at their defaults
    sedan = models["sedan"].parameters
    assert (sedan["RBY1"].value, sedan["LYKA"].value, sedan["Q_RE0"].value) == (0.0, 1.0, 1.0)


def test_missing_required_key_names_key_and_file(tirs):
    values = dict(tirs["mf61"].values_si())
    del values["FNOMIN"]
    with pytest.raises(CamberError, match=r"mf61_example\.tir.*'FNOMIN'"):
        magic_formula(values, "mf61", where="mf61_example.tir")


@pytest.mark.parametrize("change, match", [({"FNOMIN": 0.0}, "FNOMIN"), ({"NOMPRES": 0.0}, "NOMPRES"),
                                           ({"UNLOADED_RADIUS": -0.3}, "UNLOADED_RADIUS")])
def test_nonpositive_keys_rejected(tirs, change, match):
    values = {**tirs["mf61"].values_si(), **change}
    values.pop("INFLPRES", None)
    with pytest.raises(CamberError, match=f"x.tir.*{match}"):
        magic_formula(values, "mf61", where="x.tir")


def test_unknown_version_and_mount_raise(tirs):
    values = tirs["mf61"].values_si()
    with pytest.raises(CamberError, match=r"mf70.*mf52, mf61, mf62"):
        magic_formula(values, "mf70", where="f.tir")
    with pytest.raises(CamberError, match="mount"):
        magic_formula(values, "mf61", mount="front", where="f.tir")


def test_no_load_no_force(models):
    """Fz <= 0 is clipped to 0 (tyre off the ground): forces and moments vanish, no NaN."""
    for key in ("mf61", "mf52", "book"):
        m = models[key]
        for Fz in (0.0, -300.0):
            for o in ("Fx", "Fy", "Mx", "My", "Mz"):
                assert value(m, o, Fz=Fz, kappa=0.1, alpha=0.05, gamma=0.02) == 0.0, (key, Fz, o)


def test_no_load_no_rolling_resistance_without_qsy7(tirs):
    """A 6.x file without QSY7 (default 0): (Fz/Fz0)^0 = 1 even at Fz = 0, so My needs the contact factor
    (NOTE 10) to vanish off the ground."""
    values = dict(tirs["mf61"].values_si())
    del values["QSY7"]
    m = magic_formula(values, "mf61", tyreside="right")
    assert value(m, "My", Fz=0.0, vx=10.0) == 0.0
