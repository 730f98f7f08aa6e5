"""Classic tyre models (camber.symbolic.tyres.classic) against their sources and physics.

Sources: Maalej (1988) chapter III (digest maalej1988_part1.md sections 3, 9: Table 3.3 and the
[DER] value tables) and the Calspan model of seed 002 (digest section 2.8, notes 3-5).
"""

from __future__ import annotations

import importlib
import math

import numpy as np
import pytest
import sympy as sp

from camber.symbolic.errors import CamberError
from camber.symbolic.parameters import ParameterSet
from camber.symbolic.tyres.base import STANDARD_INPUTS, Fz, alpha, gamma, kappa
from camber.symbolic.tyres.classic import (
    CLASSIC_MODELS, build_classic, combine_models, friction_cake, friction_ellipse,
    hvosm_aligning_model, shaping_g, trail_aligning_model)
from camber.symbolic.tyres.classic import _common, pacejka87, polynomial
from camber.symbolic.tyres.classic.combined import SHAPING_TABLE
from camber.symbolic.units import conversion_factor

# the builders segel(), dugoff(), calspan() shadow their modules as package attributes
segel_mod = importlib.import_module("camber.symbolic.tyres.classic.segel")
dugoff_mod = importlib.import_module("camber.symbolic.tyres.classic.dugoff")
calspan_mod = importlib.import_module("camber.symbolic.tyres.classic.calspan")

LBF = 0.45359237 * 9.80665        # N
DEG = math.pi / 180.0


# -- helpers -----------------------------------------------------------------------------------
def numeric(model, output):
    """NumPy function f(Fz, kappa, alpha, gamma=0, vx=10, p=0, phit=0) of one output."""
    f = sp.lambdify(STANDARD_INPUTS, model.at_defaults(output), modules="numpy", cse=True)

    def call(Fz, kappa=0.0, alpha=0.0, gamma=0.0, vx=10.0, p=0.0, phit=0.0):
        args = [np.asarray(a, float) for a in (Fz, kappa, alpha, gamma, vx, p, phit)]
        return np.asarray(f(*args), float) + np.zeros(np.broadcast_shapes(*(a.shape for a in args)))
    return call


def slope_at_zero(model, output, wrt, point):
    """Symbolic derivative d(output)/d(wrt) at *point* (dict of inputs), as a float."""
    expr = sp.diff(model.at_defaults(output), wrt)
    # subs (not xreplace): an inactive Piecewise branch may hold an unevaluated Derivative
    return float(expr.subs({k: sp.Float(v) for k, v in point.items()}).doit().evalf())


def pset(entries, name="synthetic"):
    return ParameterSet.from_dict({"set": {"name": name}, "parameters": entries})


SYNTH = {
    "pacejka87_fx": pset({
        "Fz_x1": {"value": 500, "unit": "lbf"}, "Fz_x2": {"value": 1000, "unit": "lbf"},
        "Fz_x3": {"value": 1500, "unit": "lbf"},
        "D_x1": {"value": 550, "unit": "lbf"}, "D_x2": {"value": 1050, "unit": "lbf"},
        "D_x3": {"value": 1500, "unit": "lbf"},
        "C_x1": 1.6, "C_x2": 1.6, "C_x3": 1.6, "B_x1": 12.0, "B_x2": 10.0, "B_x3": 9.0,
        "E_x1": 0.2, "E_x2": 0.1, "E_x3": 0.0}),
    "pacejka87_mz": pset({
        "Fz_z1": {"value": 500, "unit": "lbf"}, "Fz_z2": {"value": 1000, "unit": "lbf"},
        "Fz_z3": {"value": 1500, "unit": "lbf"},
        "D_z1": {"value": 40, "unit": "lbf*ft"}, "D_z2": {"value": 70, "unit": "lbf*ft"},
        "D_z3": {"value": 90, "unit": "lbf*ft"},
        "C_z1": 2.4, "C_z2": 2.4, "C_z3": 2.4,
        "B_z1": {"value": 0.2, "unit": "1/deg"}, "B_z2": {"value": 0.18, "unit": "1/deg"},
        "B_z3": {"value": 0.15, "unit": "1/deg"},
        "E_z1": -1.0, "E_z2": -1.5, "E_z3": -2.0,
        "S_hz": {"value": 0, "unit": "deg"}, "S_vz": {"value": 0, "unit": "lbf*ft"}}),
    "polynomial_fx": pset({
        **{f"{c}{j}": {"value": 0.0, "unit": polynomial.LONGITUDINAL_UNITS[f"{c}{j}"]}
           for c in ("Ax", "Bx", "Cx", "Dx") for j in range(3)},
        "Ax0": {"value": 5.0, "unit": "lbf"}, "Bx1": 5.0, "Cx1": -10.0, "Dx1": 6.25}),
    "polynomial_mz": pset({
        **{f"{c}{j}": {"value": 0.0, "unit": polynomial.ALIGNING_UNITS[f"{c}{j}"]}
           for c in ("Az", "Bz", "Cz", "Dz") for j in range(3)},
        "Az0": {"value": 2.0, "unit": "lbf*ft"}, "Bz1": {"value": 0.02, "unit": "ft/deg"},
        "Dz1": {"value": -1e-5, "unit": "ft/deg^3"}}),
}
TABLE32_X = pset({"k14": {"value": -1e-4, "unit": "1/lbf"}, "k15": 1.1, "k16": 1.6,
                  "k17": {"value": 0.0, "unit": "1/lbf"}, "k18": 18.0,
                  "k19": {"value": 1e-4, "unit": "1/lbf"}, "k20": {"value": 0.0, "unit": "1/lbf^2"},
                  "k21": {"value": 0.0, "unit": "1/lbf"}, "k22": 0.1})
TABLE32_Z = pset({"k23": {"value": -1e-5, "unit": "ft/lbf"}, "k24": {"value": 0.08, "unit": "ft"},
                  "k25": 2.4, "k26": {"value": 0.0, "unit": "ft/lbf*deg"},
                  "k27": {"value": 0.03, "unit": "ft/deg"}, "k28": {"value": 0.01, "unit": "1/deg"},
                  "k29": {"value": 2e-4, "unit": "1/lbf"}, "k30": {"value": 0.0, "unit": "1/lbf^2"},
                  "k31": {"value": 0.0, "unit": "1/lbf"}, "k32": -1.0,
                  "k33": {"value": 0.0, "unit": "1/deg"}, "k34": 0.1,
                  "k35": {"value": 0.0, "unit": "ft/lbf*deg"}, "k36": {"value": 0.002, "unit": "ft/deg"}})


@pytest.fixture(scope="module")
def models():
    built = {name: build_classic(name, SYNTH.get(name)) for name in CLASSIC_MODELS}
    built["pacejka87_fx_t32"] = build_classic("pacejka87_fx", TABLE32_X, load_law="table32")
    built["pacejka87_mz_t32"] = build_classic("pacejka87_mz", TABLE32_Z, load_law="table32")
    return built


@pytest.fixture(scope="module")
def calspan_fns():
    """Calspan Fx, Fy (NumPy) for K_mu = 0 and the default 0.124."""
    out = {}
    base = build_classic("calspan")
    for k_mu in (0.0, 0.124):
        m = build_classic("calspan", base.parameters.updated({"K_mu": k_mu}))
        out[k_mu] = (numeric(m, "Fx"), numeric(m, "Fy"))
    return out


# -- units, bundled sets -------------------------------------------------------------------------
def _all_units():
    units = set()
    for table in (pacejka87.LATERAL_UNITS, pacejka87.longitudinal_units("table32"),
                  pacejka87.aligning_units("quadratic"), pacejka87.aligning_units("table32"),
                  polynomial.lateral_units(True), polynomial.LONGITUDINAL_UNITS,
                  polynomial.ALIGNING_UNITS, segel_mod.UNITS, calspan_mod.UNITS,
                  dugoff_mod.UNITS):
        units |= set(table.values())
    return sorted(units)


@pytest.mark.parametrize("unit", _all_units())
def test_exact_factors_agree_with_the_unit_table(unit):
    assert float(_common.exact_factor(unit)) == pytest.approx(conversion_factor(unit), rel=1e-14)


def test_bundled_table33_is_read_in_si():
    prm = build_classic("pacejka87_fy").parameters
    assert prm["Fz_y3"].value == pytest.approx(1455 * LBF)       # OCR "1065" corrected
    assert prm["D_y1"].value == pytest.approx(-1009.72 * LBF)
    assert prm["B_y1"].value == pytest.approx(0.31 / DEG)        # 1/deg -> 1/rad
    assert prm["B_y1"].unit == "1/rad" and prm["D_y1"].unit == "N"
    cal = build_classic("calspan").parameters
    assert cal["K_mu"].value == 0.124 and "reimplementation" in cal["K_mu"].source
    assert cal["T_w"].value == pytest.approx(7.3 * 0.0254)


# -- Maalej sine (3.5), Table 3.3 ----------------------------------------------------------------
ANGLES = (1, 2, 4, 6, 8, 10, 12, 15)
DER_SINE = {462: (-114, -224, -374, -440, -471, -488, -499, -509),
            995: (-210, -394, -636, -755, -819, -858, -883, -908),
            1455: (-227, -450, -807, -1008, -1116, -1178, -1218, -1256)}
DER_POLY = {462: (-111, -216, -369, -463, -515, -545, -569, -636),
            995: (-204, -388, -649, -790, -845, -846, -824, -820),
            1455: (-210, -418, -747, -983, -1147, -1264, -1356, -1498)}


def _sae_lb(f, load_lb, angle_deg):
    """The source's SAE value F_SAE(alpha_SAE) in lbf: F_SAE(a) = -Fy(alpha = -a)."""
    return -f(load_lb * LBF, 0.0, -np.asarray(angle_deg, float) * DEG) / LBF


@pytest.mark.parametrize("load", sorted(DER_SINE))
def test_sine_reproduces_the_der_table(models, load):
    f = numeric(models["pacejka87_fy"], "Fy")
    np.testing.assert_allclose(_sae_lb(f, load, ANGLES), DER_SINE[load], atol=1.0)
    # odd model: the ISO-W value at +alpha is the same number, negative for positive alpha
    iso = f(load * LBF, 0.0, np.array(ANGLES) * DEG) / LBF
    np.testing.assert_allclose(iso, DER_SINE[load], atol=1.0)
    assert np.all(iso < 0)


@pytest.mark.parametrize("load, asymptote", [(462, -541), (995, -998), (1455, -1378)])
def test_sine_asymptote_and_slope(models, load, asymptote):
    m = models["pacejka87_fy"]
    f = numeric(m, "Fy")
    i = {462: 1, 995: 2, 1455: 3}[load]
    prm = {k: m.parameters[k].value for k in m.parameters}
    D, C = prm[f"D_y{i}"] / LBF, prm[f"C_y{i}"]
    far = f(load * LBF, 0.0, 1.0e4) / LBF                           # alpha -> +infinity
    assert far == pytest.approx(D * math.sin(C * math.pi / 2), abs=0.05)
    assert far == pytest.approx(asymptote, abs=1.0)
    slope = slope_at_zero(m, "Fy", alpha, {Fz: load * LBF, alpha: 0.0}) / LBF * DEG   # lbf/deg
    expected = {462: -112.68, 995: -213.88, 1455: -225.99}[load]      # A.B.C (digest 3.9)
    assert slope == pytest.approx(expected, abs=0.01)


def test_sine_load_quadratic_matches_the_derived_law(models):
    prm = models["pacejka87_fy"].parameters
    x = sp.Symbol("x")
    nodes = [prm[f"Fz_y{i}"].value / LBF for i in (1, 2, 3)]
    peaks = [prm[f"D_y{i}"].value / LBF for i in (1, 2, 3)]
    a2, a1, a0 = sp.Poly(sp.expand(_common.lagrange3(x, nodes, peaks)), x).all_coeffs()
    assert (float(a0), float(a1), float(a2)) == pytest.approx((1945.8, -7.6808, 0.0027783), rel=2e-4)


def test_sine_between_loads_is_smooth_and_finite(models):
    f = numeric(models["pacejka87_fy"], "Fy")
    loads = np.linspace(462, 1455, 50) * LBF
    values = f(loads, 0.0, 4 * DEG) / LBF
    assert np.all(np.isfinite(values)) and np.all(values < 0)


# -- polynomial (3.6)-(3.7) ----------------------------------------------------------------------
@pytest.mark.parametrize("load", sorted(DER_POLY))
def test_polynomial_reproduces_the_der_table_and_offsets(models, load):
    f = numeric(models["polynomial_fy"], "Fy")
    np.testing.assert_allclose(_sae_lb(f, load, ANGLES), DER_POLY[load], atol=1.0)
    c0 = {462: 15.6, 995: 22.8, 1455: 28.8}[load]
    assert _sae_lb(f, load, 0.0) == pytest.approx(c0, abs=1e-6)           # SAE offset C_0
    assert f(load * LBF, 0.0, 0.0) / LBF == pytest.approx(-c0, abs=1e-6)   # ISO-W: sign flips
    assert f(load * LBF, 0.0, 5 * DEG) < 0                                 # positive alpha
    # flipping alpha flips the odd part only
    plus, minus = f(load * LBF, 0.0, 5 * DEG), f(load * LBF, 0.0, -5 * DEG)
    assert (plus + minus) / LBF == pytest.approx(-2 * c0, abs=1e-6)


def test_polynomial_quadratics_match_table_rows_and_digest(models):
    prm = models["polynomial_fy"].parameters
    units = polynomial.lateral_units()
    src = {k: prm[k].value / conversion_factor(u) for k, u in units.items()}
    rows = {462: (15.6, -138.12, 12.01, -0.38), 995: (22.8, -248.67, 22.88, -0.67),
            1455: (28.8, -256.3, 17.5, -0.48)}
    for load, row in rows.items():
        for i, value in enumerate(row):
            c = src[f"A{i}0"] + src[f"A{i}1"] * load + src[f"A{i}2"] * load**2
            assert c == pytest.approx(value, abs=1e-9)
    digest = {"A00": 9.1439, "A01": 1.41907e-2, "A02": -4.6824e-7, "A10": 46.042,
              "A11": -0.487401, "A12": 1.92169e-4, "A20": -12.2673, "A21": 6.74782e-2,
              "A22": -3.23159e-5, "A30": 0.314456, "A31": -1.94846e-3, "A32": 9.63881e-7}
    for key, value in digest.items():
        assert src[key] == pytest.approx(value, rel=2e-5)


def test_polynomial_slope_is_c1_and_quartic_option(models):
    m = models["polynomial_fy"]
    slope = slope_at_zero(m, "Fy", alpha, {Fz: 462 * LBF, alpha: 0.0})
    assert slope / LBF * DEG == pytest.approx(-138.12, abs=1e-6)
    quartic = build_classic("polynomial_fy", quartic=True)
    f, g = numeric(m, "Fy"), numeric(quartic, "Fy")
    assert g(995 * LBF, 0, 7 * DEG) == pytest.approx(f(995 * LBF, 0, 7 * DEG))   # A4j = 0
    q4 = build_classic("polynomial_fy", quartic.parameters.updated(
        {"A40": 1e-3 * LBF / DEG**4}), quartic=True)       # C4 = 1e-3 lbf/deg^4, in SI
    h = numeric(q4, "Fy")
    # ISO-W: Fy = -F_SAE(-alpha), C4 a^3|a| is odd -> adds +C4 alpha^3|alpha|
    assert (h(995 * LBF, 0, 10 * DEG) - f(995 * LBF, 0, 10 * DEG)) / LBF == pytest.approx(1e-3 * 1e4)


# -- Segel (3.3)-(3.4) ---------------------------------------------------------------------------
def test_segel_saturation_function():
    s = sp.Symbol("s", real=True)
    g = segel_mod.segel_g(s)
    assert g.subs(s, 3) == 1 and g.subs(s, -3) == -1 and g.subs(s, 5) == 1
    cubic = g.args[0][0]
    assert sp.diff(cubic, s).subs(s, 3) == 0 and sp.diff(cubic, s).subs(s, -3) == 0
    assert float(g.subs(s, 1)) == pytest.approx(0.7037, abs=1e-4)
    assert g.subs(s, 1) == sp.Rational(19, 27) and g.subs(s, -1) == -sp.Rational(19, 27)


def test_segel_small_slip_slope_and_saturation(models):
    m = models["segel"]
    load = 507.2 * LBF
    c_y = 1068 + 11.3 * 507.2 - 11.3 / 2442.73 * 507.2**2            # lbf/rad, (3.4)
    slope = slope_at_zero(m, "Fy", alpha, {Fz: load, alpha: 0.0})
    assert slope / LBF == pytest.approx(-c_y, rel=1e-12)
    assert float(m.at_defaults("C_y").subs(Fz, load)) / LBF == pytest.approx(c_y, rel=1e-12)
    f = numeric(m, "Fy")
    assert f(load, 0, 0.5) == pytest.approx(-0.85 * load) and f(load, 0, -0.5) == pytest.approx(0.85 * load)
    grid = np.linspace(-0.5, 0.5, 201)
    assert np.all(np.abs(f(load, 0, grid)) <= 0.85 * load * (1 + 1e-12))
    # the stiffness law peaks at A2 / 2
    cy = numeric(m, "C_y")
    loads = np.linspace(500, 2000, 1501) * LBF
    assert loads[np.argmax(cy(loads))] / LBF == pytest.approx(2442.73 / 2, abs=1.0)


# -- Dugoff (3.1)-(3.2) --------------------------------------------------------------------------
def _dugoff_printed(fz, kap, alp, v, Cx=80000.0, Cy=213.9 * LBF / DEG, mu0=1.0, eps=0.01):
    s, t = -kap, math.tan(-alp)
    mu = mu0 * (1 - eps * v * math.sqrt(s * s + t * t))
    lam = mu * fz * (1 - s) / (2 * math.sqrt((Cx * s)**2 + (Cy * t)**2))
    f = (2 - lam) * lam if lam < 1 else 1.0
    return -Cx * s / (1 - s) * f, -(-Cy * t / (1 - s) * f)             # ISO-W (Fx, Fy)


def test_dugoff_equals_the_printed_form(models):
    m = models["dugoff"]
    fx, fy = numeric(m, "Fx"), numeric(m, "Fy")
    rng = np.random.default_rng(1)
    for _ in range(40):
        fz, kap, alp, v = rng.uniform(1000, 8000), rng.uniform(-0.9, 0.9), rng.uniform(-0.4, 0.4), rng.uniform(0, 40)
        ex, ey = _dugoff_printed(fz, kap, alp, v)
        assert fx(fz, kap, alp, vx=v) == pytest.approx(ex, rel=1e-9, abs=1e-6)
        assert fy(fz, kap, alp, vx=v) == pytest.approx(ey, rel=1e-9, abs=1e-6)


def test_dugoff_slopes_linear_regime_and_continuity(models):
    m = models["dugoff"]
    Cx, Cy = 80000.0, 213.9 * LBF / DEG
    point = {Fz: 4000.0, kappa: 0.0, alpha: 0.0, STANDARD_INPUTS[4]: 10.0}
    assert slope_at_zero(m, "Fx", kappa, point) == pytest.approx(Cx, rel=1e-9)
    assert slope_at_zero(m, "Fy", alpha, point) == pytest.approx(-Cy, rel=1e-9)
    fx, fy, lam = numeric(m, "Fx"), numeric(m, "Fy"), numeric(m, "lambda")
    # f(lambda) = 1 regime: the linear model
    assert lam(4000, -0.01, 0.01) > 1
    assert fx(4000, -0.01, 0.01) == pytest.approx(Cx * -0.01 / 0.99, rel=1e-12)
    assert fy(4000, -0.01, 0.01) == pytest.approx(-Cy * math.tan(0.01) / 0.99, rel=1e-12)
    # continuity (value and slope) at lambda = 1 along pure braking at vx = 0 (mu = mu0)
    s1 = 4000 / (2 * Cx + 4000)                   # mu Fz (1 - s) = 2 Cx s
    h = 1e-7
    assert lam(4000, -s1, 0, vx=0) == pytest.approx(1.0, rel=1e-12)
    left, right = fx(4000, -s1 + h, 0, vx=0), fx(4000, -s1 - h, 0, vx=0)
    assert left == pytest.approx(right, rel=1e-5)
    d_in = (fx(4000, -s1 + 2 * h, 0, vx=0) - left) / h
    d_out = (right - fx(4000, -s1 - 2 * h, 0, vx=0)) / h
    assert d_in == pytest.approx(d_out, rel=1e-3)
    lam_s = sp.Symbol("lam")
    f = dugoff_mod.dugoff_f(lam_s)
    assert f.subs(lam_s, 1) == 1 and sp.diff(f.args[0][0], lam_s).subs(lam_s, 1) == 0


def test_dugoff_locked_wheel_and_sliding_speed(models):
    fx = numeric(models["dugoff"], "Fx")
    assert fx(4000, -1.0, 0.0, vx=0.0) == pytest.approx(-4000.0)              # -mu0 Fz
    assert fx(4000, -1.0, 0.0, vx=30.0) == pytest.approx(-4000.0 * (1 - 0.01 * 30))
    assert np.isfinite(fx(4000, -1.0, 0.2, vx=30.0))


# -- HCVHP (3.12) --------------------------------------------------------------------------------
def test_hcvhp_two_lines(models):
    m = models["hcvhp"]
    fx = numeric(m, "Fx")
    mu_p, s_p, mu_s, load = 0.9, 0.15, 0.75, 4000.0
    assert fx(load, -s_p, 0) == pytest.approx(-mu_p * load)                   # peak
    assert fx(load, -s_p + 1e-9, 0) == pytest.approx(fx(load, -s_p - 1e-9, 0), rel=1e-7)
    assert fx(load, -1.0, 0) == pytest.approx(-mu_s * load)                   # locked
    grid = -np.linspace(0, 1, 2001)
    values = fx(load, grid, 0)
    assert np.argmin(values) == pytest.approx(1000 * s_p / 0.5, abs=1) and values.min() == pytest.approx(-mu_p * load)
    assert fx(load, 0.05, 0) == pytest.approx(-fx(load, -0.05, 0))            # odd
    assert fx(load, -0.05, 0) == pytest.approx(-mu_p / s_p * 0.05 * load)     # m1 s


# -- aligning moment ------------------------------------------------------------------------------
def test_aligning_forms_and_signs(models):
    seg = models["segel"]
    hv = hvosm_aligning_model(seg, pset({"A3": {"value": -2e-5, "unit": "m/N"},
                                         "A4": {"value": 1e-6, "unit": "m/N"}}))
    fy, mz = numeric(hv, "Fy"), numeric(hv, "Mz")
    load, a = 4000.0, 2 * DEG
    F = fy(load, 0, a)
    assert mz(load, 0, a) == pytest.approx((-2e-5 * load + 1e-6 * abs(F)) * F)    # (3.15)
    assert mz(load, 0, a) > 0 and mz(load, 0, -a) < 0                             # restoring
    tr = trail_aligning_model(models["pacejka87_fy"], pset({"t_p": {"value": 30, "unit": "mm"}}))
    assert numeric(tr, "Mz")(load, 0, a) == pytest.approx(-0.03 * numeric(tr, "Fy")(load, 0, a))
    assert numeric(tr, "Mz")(load, 0, a) > 0
    # sine (3.16): D_z > 0 restores; slope = B C D at the tabulated load
    mzs = models["pacejka87_mz"]
    f = numeric(mzs, "Mz")
    assert f(1000 * LBF, 0, a) > 0 and f(1000 * LBF, 0, -a) == pytest.approx(-f(1000 * LBF, 0, a))
    slope = slope_at_zero(mzs, "Mz", alpha, {Fz: 1000 * LBF, alpha: 0.0})
    assert slope * DEG / (LBF * 0.3048) == pytest.approx(0.18 * 2.4 * 70, rel=1e-9)
    # Table 3.2 law: slope (k26 Fz^2 + k27 Fz) exp(-k29 Fz) at zero camber, camber shifts
    t32 = models["pacejka87_mz_t32"]
    s32 = slope_at_zero(t32, "Mz", alpha, {Fz: 1000 * LBF, alpha: 0.0, gamma: 0.0})
    assert s32 * DEG / (LBF * 0.3048) == pytest.approx(0.03 * 1000 * math.exp(-0.2), rel=1e-9)
    g = numeric(t32, "Mz")
    assert g(1000 * LBF, 0, 0, 0.0) == pytest.approx(0.0, abs=1e-9)
    assert np.isfinite(g(1000 * LBF, 0, a, 2 * DEG)) and g(1000 * LBF, 0, 0, 2 * DEG) != 0
    # polynomial (3.17): ISO-W Mz(alpha) = -(Az - Bz alpha_deg ...) in lbf ft
    p = numeric(models["polynomial_mz"], "Mz")
    load_lb = 1000.0
    for adeg in (-5.0, 0.0, 3.0):
        a_sae = -adeg
        expected = -(2.0 + 0.02 * load_lb * a_sae - 1e-5 * load_lb * a_sae**3)
        assert p(load_lb * LBF, 0, adeg * DEG) / (LBF * 0.3048) == pytest.approx(expected)


# -- longitudinal sine and polynomial --------------------------------------------------------------
def test_longitudinal_sine_and_polynomial(models):
    fq, f32 = numeric(models["pacejka87_fx"], "Fx"), numeric(models["pacejka87_fx_t32"], "Fx")
    load = 1000 * LBF
    assert fq(load, -0.1) < 0 and fq(load, 0.1) == pytest.approx(-fq(load, -0.1))
    slope = slope_at_zero(models["pacejka87_fx"], "Fx", kappa, {Fz: load, kappa: 0.0})
    assert slope / LBF == pytest.approx(10.0 * 1.6 * 1050, rel=1e-9)            # B C D [lbf]
    s32 = slope_at_zero(models["pacejka87_fx_t32"], "Fx", kappa, {Fz: load, kappa: 0.0})
    assert s32 / LBF == pytest.approx(18.0 * 1000 * math.exp(-0.1), rel=1e-9)
    assert f32(load, -1e4) / LBF == pytest.approx(-1000 * math.sin(1.6 * math.pi / 2), rel=1e-3)
    fp = numeric(models["polynomial_fx"], "Fx")
    for kap in (-1.0, -0.2, 0.0, 0.3):
        s = -kap
        expected = -(5.0 + 1000 * (5 * s - 10 * s * abs(s) + 6.25 * s**3))
        assert fp(load, kap) / LBF == pytest.approx(expected)
    assert fp(load, -0.05) < 0


# -- combined slip -----------------------------------------------------------------------------------
def test_friction_ellipse(models):
    hc, sine = models["hcvhp"], models["pacejka87_fy"]
    mu_p = sp.Symbol("mu_p", real=True)
    comb = combine_models(hc, sine, "ellipse", Fx_max=mu_p * Fz)
    fy, fx = numeric(comb, "Fy"), numeric(comb, "Fx")
    fy0, fx0 = numeric(sine, "Fy"), numeric(hc, "Fx")
    load = 995 * LBF
    for a in (1, 4, 10):
        assert fy(load, 0.0, a * DEG) == fy0(load, 0, a * DEG)                    # kappa = 0
    k = -np.linspace(0, 1, 101)[:, None]
    a = np.linspace(-15, 15, 31)[None, :] * DEG
    ratio = np.sqrt((fx(load, k, a) / (0.9 * load))**2 + (fy(load, k, a) / fy0(load, 0, a + 1e-12))**2)
    assert np.all(ratio <= 1 + 1e-9)
    assert np.all(fx(load, k, a) == fx0(load, k, 0))
    out = friction_ellipse(sp.Float(2.0), sp.Float(-3.0), sp.Float(1.0))      # beyond: zero
    assert float(out["Fy"]) == pytest.approx(0.0, abs=1e-8)


def test_shaping_function(models):
    s = sp.Symbol("s", real=True)
    g = shaping_g(s)
    for node, value in SHAPING_TABLE:
        assert g.subs(s, node) == value
    assert g.subs(s, sp.Rational(1, 2)) == sp.Rational(45, 100)                 # digest fact 16
    assert g.subs(s, 2) == sp.Rational(18, 100)
    comb = combine_models(models["hcvhp"], models["pacejka87_fy"], "shaping")
    fy, fy0 = numeric(comb, "Fy"), numeric(models["pacejka87_fy"], "Fy")
    load, a = 995 * LBF, 8 * DEG
    assert fy(load, 0.0, a) == pytest.approx(fy0(load, 0, a))
    assert fy(load, -0.3, a) == pytest.approx(0.72 * fy0(load, 0, a))
    assert fy(load, -0.125, a) == pytest.approx(0.95 * fy0(load, 0, a))


def test_friction_cake():
    k = sp.Symbol("k", positive=True)
    R = 4000 * (1 - sp.exp(-k / sp.Rational(1, 10)))
    for basic in (R, lambda kk: 4000 * (1 - sp.exp(-10 * kk))):
        out = friction_cake(basic, k_symbol=k if isinstance(basic, sp.Basic) else None)
        f = {n: sp.lambdify((kappa, alpha), out[n]) for n in ("Fx", "Fy", "R", "k")}
        for kap, alp in ((-0.1, 8 * DEG), (-0.5, 2 * DEG), (0.2, -12 * DEG)):
            kk = math.hypot(kap, alp)
            fx, fy = f["Fx"](kap, alp), f["Fy"](kap, alp)
            assert math.hypot(fx, fy) == pytest.approx(4000 * (1 - math.exp(-10 * kk)), rel=1e-12)
            assert fx / fy == pytest.approx(-kap / alp, rel=1e-12)           # = s / alpha
            assert math.copysign(1, fx) == math.copysign(1, kap) and math.copysign(1, fy) == -math.copysign(1, alp)
        assert f["Fx"](0.0, 0.0) == 0.0 and f["Fy"](0.0, 0.0) == 0.0
        assert f["Fx"](-1e-6, 0.0) == pytest.approx(-40000 * 1e-6, rel=1e-4)  # R'(0) = 40000 N
    with pytest.raises(CamberError, match="k_symbol"):
        friction_cake(R)


# -- Calspan (29)-(38) -------------------------------------------------------------------------------
CALSPAN_FX = {0.0: (0.1765, 0.3445, 0.7017, 0.8450), 0.124: (0.1763, 0.3436, 0.6975, 0.8346)}
CAL_LOAD = 507.2 * LBF


def _calspan_converged(fz_lb, s, a, k_mu, n=40):
    """Reference: the source equations in closed form (T_w, T_p, F_ZT cancel), K_a loop to
    convergence (digest section 2.8 note 2)."""
    C1, C2, C3, C4, A0, A1, A2, Ka, CS, mu0 = 1.0, 0.34, 0.57, 0.32, 1068, 11.3, 2442.73, 0.05, 17.91, 0.85
    P = A0 + A1 * fz_lb - A1 / A2 * fz_lb**2
    Ks, Kc = 2 * P, 2 * CS * fz_lb
    r = math.sqrt(math.sin(a)**2 + s**2 * math.cos(a)**2)
    Kcp, mu = Kc + (Ks - Kc) * r, mu0 * (1 - k_mu * r)
    fx = 0.0
    for _ in range(n):
        sig = math.pi / (8 * mu0 * fz_lb) * (1 - Ka * fx / fz_lb)**2 * math.hypot(Ks * math.tan(a), Kc * s / (1 - s))
        f = (C1 * sig**3 + C2 * sig**2 + 4 / math.pi * sig) / (C1 * sig**3 + C3 * sig**2 + C4 * sig + 1)
        den = math.hypot(Ks * math.tan(a), Kcp * s)
        fx, fy = mu * fz_lb * f * Kcp * s / den, mu * fz_lb * f * Ks * math.tan(a) / den
    return fx / fz_lb, fy / fz_lb


@pytest.mark.parametrize("k_mu", [0.0, 0.124])
def test_calspan_longitudinal_check_values(calspan_fns, k_mu):
    fx, _ = calspan_fns[k_mu]
    braking = -fx(CAL_LOAD, -np.array([0.01, 0.02, 0.05, 0.10]), 0.0) / CAL_LOAD
    np.testing.assert_allclose(braking, CALSPAN_FX[k_mu], atol=0.002)
    assert np.all(fx(CAL_LOAD, -0.05, 0.0) < 0)                                 # braking -> Fx < 0
    for s in (0.01, 0.05, 0.3, 0.99):                                          # 3 iterations
        ref = _calspan_converged(507.2, s, 0.0, k_mu)[0]
        assert -fx(CAL_LOAD, -s, 0.0) / CAL_LOAD == pytest.approx(ref, abs=5e-5)
    s = np.linspace(0.001, 0.99, 990)
    curve = -fx(CAL_LOAD, -s, 0.0) / CAL_LOAD
    if k_mu == 0.0:
        # mu0 f(sigma): f peaks at 0.99907 (sigma = 2.105), dips to 0.98501 (sigma = 6.64) and
        # tends to 1, so the curve is not quite monotonic (the digest says "monotonically")
        assert curve.max() == pytest.approx(0.85, abs=0.002) and curve[-1] == pytest.approx(0.85, abs=0.002)
        assert curve[s > 0.15].min() == pytest.approx(0.85 * 0.98501, abs=0.002)
        assert curve[s < 0.2].max() == pytest.approx(0.85 * 0.99907, abs=0.002)
    else:
        assert curve.max() == pytest.approx(0.8368, abs=0.002)
        assert s[np.argmax(curve)] == pytest.approx(0.114, abs=0.01)
        assert curve[-1] == pytest.approx(0.7455, abs=0.002)


@pytest.mark.parametrize("k_mu, at1, at4, peak, peak_deg",
                         [(0.0, 0.1916, 0.6532, 0.849, 11.6), (0.124, 0.1911, 0.6476, 0.829, 10.4)])
def test_calspan_lateral_check_values(calspan_fns, k_mu, at1, at4, peak, peak_deg):
    _, fy = calspan_fns[k_mu]
    side = -fy(CAL_LOAD, 0.0, np.array([1.0, 4.0]) * DEG) / CAL_LOAD          # ISO-W: Fy < 0
    np.testing.assert_allclose(side, (at1, at4), atol=0.002)
    angles = np.linspace(0.1, 30, 2991)
    curve = -fy(CAL_LOAD, 0.0, angles * DEG) / CAL_LOAD
    assert curve.max() == pytest.approx(peak, abs=0.002)
    assert angles[np.argmax(curve)] == pytest.approx(peak_deg, abs=0.3)
    assert fy(CAL_LOAD, 0.0, -4 * DEG) == pytest.approx(-fy(CAL_LOAD, 0.0, 4 * DEG))


def test_calspan_stiffnesses_camber_and_residual(models, calspan_fns):
    fx, fy = calspan_fns[0.124]
    h = 1e-9
    cornering = (fy(CAL_LOAD, 0, h) - fy(CAL_LOAD, 0, -h)) / (2 * h) / LBF      # lbf/rad
    assert cornering == pytest.approx(-5610, abs=1.0)                        # digest note 1
    longitudinal = (fx(CAL_LOAD, h, 0) - fx(CAL_LOAD, -h, 0)) / (2 * h)
    assert longitudinal == pytest.approx(17.91 * CAL_LOAD, rel=1e-6)
    m = models["calspan"]
    res = numeric(m, "Fx_residual")
    for s in (0.02, 0.05, 0.1, 0.5):
        assert abs(res(CAL_LOAD, -s, 0.05)) / CAL_LOAD < 1.5e-3
    cam = build_classic("calspan", m.parameters.updated({"Y_gamma": 0.1}))
    fyc, mu = numeric(cam, "Fy"), numeric(cam, "mu")
    assert fyc(CAL_LOAD, 0, 0, 0.05) == pytest.approx(mu(CAL_LOAD, 0, 0) * CAL_LOAD * 0.1 * 0.05)
    assert build_classic("calspan", iterations=1).options == {"iterations": 1}
    with pytest.raises(CamberError, match="iterations"):
        build_classic("calspan", iterations=0)


# -- every model: finite and smooth at zero slip and locked; ISO-W boundary ---------------------------
def _casadi_check(model):
    import casadi
    from camber.codegen.translate import to_casadi

    syms = {s: casadi.SX.sym(s.name) for s in STANDARD_INPUTS}
    values = model.parameters.defaults()
    outs = [model.outputs[k].xreplace(values) for k in model.outputs]
    (y,) = to_casadi([sp.Matrix(outs)], syms)
    u = casadi.vertcat(*[syms[s] for s in STANDARD_INPUTS])
    return casadi.Function("f", [u], [y, casadi.jacobian(y, u)])


@pytest.mark.parametrize("name", list(CLASSIC_MODELS) + ["pacejka87_fx_t32", "pacejka87_mz_t32"])
def test_finite_and_smooth_at_zero_slip_and_locked(models, name):
    fn = _casadi_check(models[name])
    for kap in (0.0, -1.0):
        for alp in (0.0, 0.1):
            y, jac = fn([4000.0, kap, alp, 0.0, 10.0, 2e5, 0.0])
            assert np.all(np.isfinite(np.array(y))), (name, kap, alp)
            assert np.all(np.isfinite(np.array(jac))), (name, kap, alp)


@pytest.mark.parametrize("name", ["pacejka87_fy", "segel", "dugoff", "calspan"])
def test_flipping_alpha_flips_fy(models, name):
    fy = numeric(models[name], "Fy")
    for a in (0.5 * DEG, 3 * DEG, 12 * DEG):
        assert fy(4000.0, 0.0, a) < 0
        assert fy(4000.0, 0.0, -a) == pytest.approx(-fy(4000.0, 0.0, a), rel=1e-12)


@pytest.mark.parametrize("name", ["dugoff", "hcvhp", "calspan", "pacejka87_fx", "polynomial_fx"])
def test_braking_gives_negative_fx(models, name):
    fx = numeric(models[name], "Fx")
    for kap in (-0.02, -0.1, -0.5, -1.0):
        assert fx(4000.0, kap, 0.0) < 0
    if name != "polynomial_fx":
        assert fx(4000.0, 0.1, 0.0) > 0


# -- registry and errors -----------------------------------------------------------------------------
def test_registry_and_errors():
    assert set(CLASSIC_MODELS) >= {"pacejka87_fy", "polynomial_fy", "dugoff", "segel", "hcvhp", "calspan"}
    for name, (builder, description) in CLASSIC_MODELS.items():
        assert callable(builder) and description
    with pytest.raises(CamberError, match="valid: pacejka87_fy"):
        build_classic("magic")
    for name in ("pacejka87_fx", "pacejka87_mz", "polynomial_fx", "polynomial_mz"):
        with pytest.raises(CamberError, match="prints no constants"):
            build_classic(name)
    with pytest.raises(CamberError, match="missing parameter"):
        build_classic("segel", pset({"A0": 1.0}))
    wrong = pset({"A0": {"value": 1068, "unit": "lbf"}, "A1": {"value": 11.3, "unit": "1/rad"},
                  "A2": {"value": 2442.73, "unit": "lbf"}, "mu_y": 0.85})
    with pytest.raises(CamberError, match="expects 'N/rad'"):
        build_classic("segel", wrong)
    with pytest.raises(CamberError, match="load law"):
        build_classic("pacejka87_fx", SYNTH["pacejka87_fx"], load_law="cubic")
    with pytest.raises(CamberError, match="unexpected keyword"):
        build_classic("segel", colour="red")


def test_parameters_in_any_unit_give_the_same_model(models):
    si = pset({"A0": {"value": 1068 * LBF, "unit": "N/rad"}, "A1": 11.3,
               "A2": {"value": 2442.73 * LBF, "unit": "N"}, "mu_y": 0.85})
    a, b = numeric(models["segel"], "Fy"), numeric(build_classic("segel", si), "Fy")
    for alp in (0.01, 0.1, 0.3):
        assert b(3000.0, 0, alp) == pytest.approx(a(3000.0, 0, alp), rel=1e-12)
