"""Tests for camber.codegen.tyres (CompiledTyre) and camber.tyres (the .tir front door).

Three evaluation paths come from one symbolic source: NumPy (lambdify, parameters folded in),
CasADi (``Function('tyre', [u, p], [y])``, parameters as an input) and exact SymPy.  They must
agree; and the numbers they give must follow the physics and the Magic Formula as documented in
``symbolic/tyres/magic_formula`` (Pacejka 2012, Appendix 3; NOTE 1-9 in ``equations.py``).

Every tyre is built once per module (fixtures); the NumPy path is asked only for the outputs a
test needs (each distinct ``outputs=`` tuple is lambdified once and cached by the tyre).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from camber.codegen.tyres import INPUT_NAMES, CompiledTyre, compile_tyre
from camber.errors import CamberError
from camber.io.tir import read_tir
from camber.tyres import _resolve, bundled_tyre_files, tyre

FORCES = ("Fx", "Fy", "Mx", "My", "Mz")
FXY = ("Fx", "Fy")
BUNDLED = ["335_65R22_5_G275MSA_60psi.tir", "Sedan_Pac02Tire.tir", "mf52_example.tir", "mf61_example.tir",
           "mf62_example.tir", "pacejka_book_defaults.tir"]


# ------------------------------------------------------------------------------------------------
# fixtures and helpers
# ------------------------------------------------------------------------------------------------

class _Tyres(dict):
    """Compiled tyres built on first request and kept for the module."""

    SPECS = {"mf52": ("mf52_example.tir", {}), "mf61": ("mf61_example.tir", {}),
             "mf62": ("mf62_example.tir", {}), "book": ("pacejka_book_defaults.tir", {}),
             "sedan": ("Sedan_Pac02Tire.tir", {}), "truck": ("335_65R22_5_G275MSA_60psi.tir", {}),
             "mf61_left": ("mf61_example.tir", {"mount": "left"}),
             "mf61_right": ("mf61_example.tir", {"mount": "right"}),
             "mf61_limits": ("mf61_example.tir", {"limits": True}),
             "book_limits": ("pacejka_book_defaults.tir", {"limits": True}),
             "truck_limits": ("335_65R22_5_G275MSA_60psi.tir", {"limits": True})}

    def __repr__(self):   # pytest shows fixture arguments in tracebacks: never print the SymPy models
        return f"<compiled tyres {sorted(self)}>"

    def __missing__(self, key):
        f, kw = self.SPECS[key]
        self[key] = tyre(f, **kw)
        return self[key]


@pytest.fixture(scope="module")
def tyres():
    return _Tyres()


@pytest.fixture(scope="module")
def values():
    """``{file: values_si()}`` for the bundled files."""
    return {f: read_tir(_resolve(f)).values_si() for f in BUNDLED}


def prm(t: CompiledTyre, key: str) -> float:
    return t.model.parameters[key].value


def casadi_eval(t: CompiledTyre, Fz, kappa, alpha, gamma=0.0, vx=None, p=None, params=None) -> dict:
    """The CasADi path on arrays, through ``function.map(n)`` (parameter vector optional)."""
    args = [Fz, kappa, alpha, gamma, t.defaults["vx"] if vx is None else vx, t.defaults["p"] if p is None else p, 0.0]
    args = np.broadcast_arrays(*[np.asarray(a, float) for a in args])
    shape = args[0].shape
    U = np.vstack([a.ravel() for a in args])
    pv = t.parameter_values if params is None else params
    Y = np.array(t.function.map(U.shape[1])(U, pv))
    return {o: Y[i].reshape(shape) for i, o in enumerate(t.output_names)}


def with_parameters(t: CompiledTyre, **changes) -> np.ndarray:
    pv = t.parameter_values.copy()
    for k, v in changes.items():
        pv[t.parameter_names.index(k)] = v
    return pv


# ------------------------------------------------------------------------------------------------
# the three evaluation paths agree
# ------------------------------------------------------------------------------------------------

def _random_points(t: CompiledTyre, n: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    Fz0 = prm(t, "FNOMIN")
    p0 = t.defaults["p"]
    pts = dict(Fz=rng.uniform(0.2, 1.8, n) * Fz0, kappa=rng.uniform(-0.6, 0.6, n),
               alpha=rng.uniform(-0.35, 0.35, n), gamma=rng.uniform(-0.1, 0.1, n),
               vx=rng.uniform(0.3, 35.0, n), p=(rng.uniform(0.8, 1.3, n) * p0 if p0 else np.zeros(n)))
    pts["vx"][:3] = [0.4, -12.0, 0.95]          # low speed (|vx| < VXLOW) and reversing points
    return pts


@pytest.mark.parametrize("key", ["mf52", "mf61", "book"])
def test_numpy_casadi_sympy_agree(tyres, key):
    """All outputs (Fx..Mz and the extras Kxk, Kya, Kyg0, mux, muy, t, Re, Rl) at 10 random points (three of
    them at low or negative speed): NumPy, CasADi (mapped, and with fixed parameters) against the exact
    SymPy value, 1e-12 relative + 1e-9 absolute (N, N m, m)."""
    t = tyres[key]
    pts = _random_points(t, 10, seed=7 + len(key))
    names = t.output_names
    assert names[:5] == list(FORCES) and {"Kxk", "Kya", "Kyg0", "mux", "muy", "Re"} <= set(names)
    num = t.forces(**pts, outputs=names)
    cas = casadi_eval(t, **pts)
    fixed = t.function_with_parameters()
    for i in range(len(pts["Fz"])):
        point = {k: float(v[i]) for k, v in pts.items()}
        ref = t.evaluate_symbolic(**point)
        row = np.array(fixed(list(point.values()) + [0.0])).ravel()
        for j, o in enumerate(names):
            tol = 1e-12 * abs(ref[o]) + 1e-9
            assert abs(num[o][i] - ref[o]) <= tol, (o, point, num[o][i], ref[o])
            assert abs(cas[o][i] - ref[o]) <= tol, (o, point, cas[o][i], ref[o])
            assert abs(row[j] - ref[o]) <= tol, (o, point)


@pytest.mark.parametrize("key", ["mf52", "mf61", "book"])
def test_numpy_and_casadi_agree_on_many_random_points(tyres, key):
    t = tyres[key]
    pts = _random_points(t, 300, seed=99)
    num = t.forces(**pts, outputs=t.output_names)
    cas = casadi_eval(t, **pts)
    for o in t.output_names:
        np.testing.assert_allclose(cas[o], num[o], rtol=1e-12, atol=1e-9, err_msg=o)


@pytest.mark.parametrize("key", ["mf52", "mf61", "book"])
def test_casadi_map_equals_numpy_arrays(tyres, key):
    """``function.map(n)`` on a 7 x n input matrix equals the broadcast NumPy path on a grid."""
    t = tyres[key]
    k, a = np.meshgrid(np.linspace(-0.8, 0.8, 17), np.linspace(-0.4, 0.4, 13))
    Fz = 0.8 * prm(t, "FNOMIN")
    num = t.forces(Fz, k, a, 0.02, 12.0, outputs=t.output_names)
    cas = casadi_eval(t, Fz, k, a, 0.02, 12.0)
    for o in t.output_names:
        assert num[o].shape == k.shape
        np.testing.assert_allclose(cas[o], num[o], rtol=1e-11, atol=1e-8, err_msg=o)


def test_function_signature(tyres):
    t = tyres["mf61"]
    f = t.function
    assert f.name() == "tyre" and f.n_in() == 2 and f.n_out() == 1
    assert f.size1_in(0) == 7 and f.size1_in(1) == len(t.parameter_names) == len(t.parameter_values)
    assert f.size1_out(0) == len(t.output_names)
    assert INPUT_NAMES == ("Fz", "kappa", "alpha", "gamma", "vx", "p", "phit")
    # the parameter input really is the coefficient vector: changing FNOMIN... via LMUY doubles muy
    u = [4000.0, 0.0, 0.0, 0.0, 15.0, t.defaults["p"], 0.0]
    i = t.output_names.index("muy")
    base = float(f(u, t.parameter_values)[i])
    assert float(f(u, with_parameters(t, LMUY=2.0))[i]) == pytest.approx(2 * base, rel=1e-14)
    assert float(t.function_with_parameters(with_parameters(t, LMUY=2.0))(u)[i]) == pytest.approx(2 * base, rel=1e-14)


def test_compiled_tyre_errors(tyres):
    with pytest.raises(CamberError, match="unknown tyre output 'Fq'"):
        tyres["mf61"].forces(4000.0, outputs=("Fq",))
    with pytest.raises(CamberError, match="TyreModel"):
        compile_tyre("mf61_example.tir")


def test_defaults(tyres):
    t = tyres["mf61"]
    assert t.defaults == {"gamma": 0.0, "vx": 16.6, "p": 260000.0}
    assert tyres["mf52"].defaults["p"] == 0.0
    a = t.forces(4000.0, 0.05, 0.03, outputs=FXY)
    b = t.forces(4000.0, 0.05, 0.03, 0.0, 16.6, 260000.0, outputs=FXY)
    assert a == b


# ------------------------------------------------------------------------------------------------
# combined slip envelope
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("key", ["mf61", "mf52", "book"])
@pytest.mark.parametrize("load", [0.5, 1.0, 1.5])
def test_combined_forces_inside_the_friction_envelope(tyres, key, load):
    """(Fx / max|Fx0|)^2 + (Fy / max|Fy0|)^2 <= 1.3 and |F| <= 1.15 max(|mux|, |muy|) Fz on a (kappa, alpha) grid.

    Tolerance: the MF weighting functions Gxa, Gyk (4.E51, 4.E59) are empirical and do not keep
    the resultant on an ellipse; for these three files the ratio reaches 1.16 (mf61), 1.24 (mf52)
    and 1.28 (book defaults, at kappa = -0.12, alpha = 0.11: Fx = 0.829 Fx0, Fy = 0.859 Fy0,
    checked by hand from RBX1, RBX2, RCX1, RBY1, RBY2, RCY1).  Without combined reduction the
    ratio is 2 (see the Sedan test below), so 1.3 still detects a missing or broken reduction.
    |F| / (mu Fz) reaches 1.118 (book, half load, with camber)."""
    t = tyres[key]
    Fz = load * prm(t, "FNOMIN")
    k, a = np.meshgrid(np.linspace(-1.0, 1.0, 161), np.linspace(-0.5, 0.5, 81))
    for g in (0.0, 0.05):
        r = t.forces(Fz, k, a, g, outputs=("Fx", "Fy", "mux", "muy"))
        fx0 = t.forces(Fz, np.linspace(-1, 1, 2001), 0.0, g, outputs=("Fx0",))["Fx0"]
        fy0 = t.forces(Fz, 0.0, np.linspace(-0.6, 0.6, 2001), g, outputs=("Fy0",))["Fy0"]
        ellipse = (r["Fx"] / np.abs(fx0).max()) ** 2 + (r["Fy"] / np.abs(fy0).max()) ** 2
        assert ellipse.max() <= 1.3
        mu = np.maximum(np.abs(r["mux"]), np.abs(r["muy"]))
        assert (np.hypot(r["Fx"], r["Fy"]) <= 1.15 * mu * Fz).all()


def test_sedan_without_combined_coefficients_reaches_both_peaks(tyres):
    """No RBX*/RBY*: Fx = Fx0 and Fy = Fy0 everywhere, so the 'ellipse' ratio reaches 2."""
    t = tyres["sedan"]
    k, a = np.meshgrid(np.linspace(-0.5, 0.5, 101), np.linspace(-0.4, 0.4, 81))
    r = t.forces(4850.0, k, a, outputs=("Fx", "Fy", "Fx0", "Fy0"))
    np.testing.assert_array_equal(r["Fx"], r["Fx0"])
    np.testing.assert_array_equal(r["Fy"], r["Fy0"])
    ellipse = (r["Fx"] / np.abs(r["Fx0"]).max()) ** 2 + (r["Fy"] / np.abs(r["Fy0"]).max()) ** 2
    assert ellipse.max() > 1.9


# ------------------------------------------------------------------------------------------------
# symmetry and mirroring
# ------------------------------------------------------------------------------------------------

def test_book_defaults_symmetry(tyres):
    """Book defaults: all shifts, conicity (PEY3, QHZ*), residual torque at gamma = 0 (QDZ6/7) and SSZ* are
    zero, so Fy and Mz are odd in alpha and Fx is even in alpha, also under combined slip (RBY3 = RVY1-3 = 0)."""
    t = tyres["book"]
    k, a = np.meshgrid(np.linspace(-0.6, 0.6, 25), np.linspace(0.0, 0.5, 21))
    pos = t.forces(4000.0, k, a, outputs=("Fx", "Fy", "Mz", "Mx"))
    neg = t.forces(4000.0, k, -a, outputs=("Fx", "Fy", "Mz", "Mx"))
    np.testing.assert_allclose(neg["Fy"], -pos["Fy"], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(neg["Mz"], -pos["Mz"], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(neg["Fx"], pos["Fx"], rtol=1e-12, atol=1e-9)
    assert np.abs(pos["Fy"]).max() > 3000 and np.abs(pos["Mz"]).max() > 50       # not all zero
    # and Fx0 is odd in kappa (no SHx, SVx)
    s = np.linspace(0, 1, 51)
    np.testing.assert_allclose(t.forces(4000.0, -s, outputs=("Fx",))["Fx"], -t.forces(4000.0, s, outputs=("Fx",))["Fx"],
                               rtol=1e-12, atol=1e-9)


def test_mf61_is_not_symmetric(tyres):
    """The fitted tyre has ply-steer/conicity: the symmetry above is a property of the book file only."""
    t = tyres["mf61"]
    r = t.forces(4000.0, 0.0, np.array([0.05, -0.05]), outputs=("Fy",))["Fy"]
    assert abs(r[0] + r[1]) > 10.0


def _mirror_grid():
    k, a, g = np.meshgrid(np.linspace(-0.5, 0.5, 9), np.linspace(-0.3, 0.3, 9), np.array([-0.06, 0.0, 0.04]))
    return k, a, g


def test_tyreside_mirroring(tyres):
    """mf61 is TYRESIDE RIGHT; mounted left: Fy, Mz, Mx at (alpha, gamma) are minus the right tyre's at
    (-alpha, -gamma); Fx and My are the right tyre's at (-alpha, -gamma)."""
    right, left = tyres["mf61"], tyres["mf61_left"]
    assert right.model.options["tyreside"] == "right" and left.model.options["tyreside"] == "left"
    k, a, g = _mirror_grid()
    L = left.forces(5000.0, k, a, g, outputs=FORCES)
    R = right.forces(5000.0, k, -a, -g, outputs=FORCES)
    for o, sign in (("Fy", -1), ("Mz", -1), ("Mx", -1), ("Fx", 1), ("My", 1)):
        np.testing.assert_allclose(L[o], sign * R[o], rtol=1e-12, atol=1e-9, err_msg=o)
    # the mirror is not the identity for this asymmetric tyre
    same = right.forces(5000.0, k, a, g, outputs=("Fy",))["Fy"]
    assert np.abs(L["Fy"] - same).max() > 10.0


def test_mount_on_the_files_side_changes_nothing(tyres):
    k, a, g = _mirror_grid()
    A = tyres["mf61"].forces(5000.0, k, a, g, outputs=FORCES)
    B = tyres["mf61_right"].forces(5000.0, k, a, g, outputs=FORCES)
    for o in FORCES:
        np.testing.assert_array_equal(A[o], B[o])


# ------------------------------------------------------------------------------------------------
# pressure, MF6.1 vs MF6.2
# ------------------------------------------------------------------------------------------------

PRESSURE_KEYS = ("PPX1", "PPX2", "PPX3", "PPX4", "PPY1", "PPY2", "PPY3", "PPY4", "PPY5", "PPZ1", "PPZ2",
                 "PPMX1", "PFZ1", "QSY8")


def test_pressure_terms_vanish_at_nominal_pressure(tyres):
    """At p = NOMPRES, dpi = 0 and (p/p0)^QSY8 = 1: every output equals that of the same file with all the
    pressure coefficients set to zero (CasADi path, parameter vector edited); at another pressure they differ."""
    t = tyres["mf61"]
    assert all(prm(t, k) != 0 for k in PRESSURE_KEYS)
    zero = with_parameters(t, **{k: 0.0 for k in PRESSURE_KEYS})
    k, a = np.meshgrid(np.linspace(-0.5, 0.5, 11), np.linspace(-0.3, 0.3, 11))
    base = casadi_eval(t, 5000.0, k, a, 0.03)
    nopp = casadi_eval(t, 5000.0, k, a, 0.03, params=zero)
    for o in t.output_names:
        np.testing.assert_allclose(nopp[o], base[o], rtol=1e-13, atol=1e-10, err_msg=o)
    high = casadi_eval(t, 5000.0, k, a, 0.03, p=1.3 * t.defaults["p"])
    high0 = casadi_eval(t, 5000.0, k, a, 0.03, p=1.3 * t.defaults["p"], params=zero)
    assert np.abs(high["Fy"] - high0["Fy"]).max() > 10.0


@pytest.mark.parametrize("ratio", [0.85, 1.2, 1.4])
def test_pressure_scales_kxk(tyres, values, ratio):
    """Kxk(p) / Kxk(p0) = 1 + PPX1 dpi + PPX2 dpi^2 (4.E15), dpi = (p - p0) / p0, at any load."""
    t, v = tyres["mf61"], values["mf61_example.tir"]
    p0 = v["NOMPRES"]
    dpi = ratio - 1.0
    Fz = np.array([2000.0, 6752.0, 11000.0])
    r = t.forces(Fz, p=ratio * p0, outputs=("Kxk",))["Kxk"] / t.forces(Fz, p=p0, outputs=("Kxk",))["Kxk"]
    np.testing.assert_allclose(r, 1 + v["PPX1"] * dpi + v["PPX2"] * dpi**2, rtol=1e-12)


def test_mf61_and_mf62_files_agree(tyres):
    """README: the MF6.2 file has the same force and moment coefficients; MF6.2 differs only in terms camber
    does not model, so Fx, Fy, Mz, Mx, My agree on a grid (and so do Re, Rl)."""
    a61, a62 = tyres["mf61"], tyres["mf62"]
    assert a62.model.options["version"] == "mf62" and a61.model.options["version"] == "mf61"
    k, a, g = np.meshgrid(np.linspace(-0.6, 0.6, 9), np.linspace(-0.3, 0.3, 9), np.array([-0.05, 0.0, 0.05]))
    for Fz, p in ((3000.0, 240000.0), (6752.0, 260000.0), (9000.0, 300000.0)):
        A = a61.forces(Fz, k, a, g, 14.0, p, outputs=FORCES)
        B = a62.forces(Fz, k, a, g, 14.0, p, outputs=FORCES)
        for o in FORCES:
            np.testing.assert_allclose(B[o], A[o], rtol=1e-13, atol=1e-10, err_msg=o)


# ------------------------------------------------------------------------------------------------
# low speed (NOTE 8) and rolling resistance (NOTE 7)
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("key", ["mf61", "mf52"])
def test_shifts_vanish_at_standstill(tyres, key):
    """At vx = 0 the smooth factor 1 - (1 + cos(pi vx / VXLOW)) / 2 is 0: Fx(kappa=0) = Fy(alpha=0) = 0 at zero
    camber, and Mz, My vanish; at vx = LONGVL the same point carries the shifts."""
    t = tyres[key]
    z = t.forces(4000.0, 0.0, 0.0, 0.0, 0.0, outputs=("Fx", "Fy", "Mz", "My"))
    for o, v in z.items():
        assert v == 0.0, o
    moving = t.forces(4000.0, 0.0, 0.0, 0.0, outputs=FXY)
    assert abs(moving["Fx"]) > 1.0 and abs(moving["Fy"]) > 1.0


def test_camber_shift_vanishes_at_standstill_mf61(tyres):
    """NOTE 8: at vx = 0, SHy = SVy = 0, so Fy0(alpha = 0) = Dy sin(0) = 0 also with camber.
    (Regression: the camber part (Kyg0 gamma - SVyg)/Kya' of SHy was once left unscaled, giving the full
    camber thrust Kyg0 gamma at standstill.)"""
    t = tyres["mf61"]
    Fy = t.forces(4000.0, 0.0, 0.0, np.array([-0.05, 0.05]), 0.0, outputs=("Fy",))["Fy"]
    np.testing.assert_allclose(Fy, 0.0, atol=1e-9)


def test_camber_shift_vanishes_at_standstill_mf52(tyres):
    """MF5.2: SHy (with PHY3 gamma) and SVy (with PVY3 gamma) are both scaled, so Fy(alpha = 0, vx = 0) = 0."""
    Fy = tyres["mf52"].forces(4000.0, 0.0, 0.0, np.array([-0.05, 0.05]), 0.0, outputs=("Fy",))["Fy"]
    np.testing.assert_allclose(Fy, 0.0, atol=1e-9)


@pytest.mark.parametrize("key", ["mf61", "mf52", "book"])
def test_low_speed_is_finite_and_continuous(tyres, key):
    t = tyres[key]
    vxlow = prm(t, "VXLOW")
    k, a = np.meshgrid(np.linspace(-0.5, 0.5, 11), np.linspace(-0.3, 0.3, 11))
    names = t.output_names
    for vx in (0.0, 1e-9, -1e-9, 0.3 * vxlow, -0.7 * vxlow):
        r = t.forces(3000.0, k, a, 0.02, vx, outputs=names)
        assert all(np.isfinite(r[o]).all() for o in names), vx
    lo = t.forces(3000.0, k, a, 0.02, vxlow * (1 - 1e-10), outputs=FORCES)
    hi = t.forces(3000.0, k, a, 0.02, vxlow * (1 + 1e-10), outputs=FORCES)
    for o in FORCES:
        np.testing.assert_allclose(lo[o], hi[o], rtol=1e-6, atol=1e-6, err_msg=o)


@pytest.mark.parametrize("key", ["mf61", "mf52", "book"])
def test_rolling_resistance(tyres, key):
    """My opposes rolling (< 0 for vx > 0 in ISO-W), is odd in vx, and -> 0 as vx -> 0 (linear below VXLOW)."""
    t = tyres[key]
    vx = np.array([0.05, 0.5, 3.0, 15.0, 30.0])
    for kappa in (0.0, 0.1):
        pos = t.forces(4000.0, kappa, 0.02, 0.0, vx, outputs=("My",))["My"]
        neg = t.forces(4000.0, kappa, 0.02, 0.0, -vx, outputs=("My",))["My"]
        assert (pos < 0).all()
        np.testing.assert_allclose(neg, -pos, rtol=1e-13)
    small = t.forces(4000.0, 0.0, 0.0, 0.0, np.array([1e-3, 1e-6, 0.0]), outputs=("My",))["My"]
    assert abs(small[0]) < 1e-2 * abs(pos[3]) and abs(small[1]) < 1e-5 * abs(pos[3]) and small[2] == 0.0


def test_rolling_resistance_mf52_closed_form(tyres, values):
    """PAC2002: My = -R0 Fz (QSY1 + QSY2 Fx/Fz0 + QSY3 |vx/V0| + QSY4 (vx/V0)^4) LMY (mf52_example: QSY1 only)."""
    v = values["mf52_example.tir"]
    Fz = np.array([2000.0, 9416.6, 15000.0])
    My = tyres["mf52"].forces(Fz, 0.0, 0.0, 0.0, 20.0, outputs=("My",))["My"]
    np.testing.assert_allclose(My, -v["UNLOADED_RADIUS"] * Fz * v["QSY1"] * v.get("LMY", 1.0), rtol=1e-13)


# ------------------------------------------------------------------------------------------------
# input limits
# ------------------------------------------------------------------------------------------------

def test_limits_clip_slip_and_load(tyres, values):
    v = values["mf61_example.tir"]
    t, free = tyres["mf61_limits"], tyres["mf61"]
    amax, kmax, fzmax = v["ALPMAX"], v["KPUMAX"], v["FZMAX"]
    a = np.array([amax, amax + 0.1, amax + 0.5, 1.4])
    Fy = t.forces(4000.0, 0.0, a, outputs=("Fy",))["Fy"]
    np.testing.assert_array_equal(Fy, Fy[0])
    assert np.ptp(free.forces(4000.0, 0.0, a, outputs=("Fy",))["Fy"]) > 1.0
    k = np.array([kmax, kmax + 0.2, 3.0])
    Fx = t.forces(4000.0, k, 0.0, outputs=("Fx",))["Fx"]
    np.testing.assert_array_equal(Fx, Fx[0])
    k = np.array([v["KPUMIN"], v["KPUMIN"] - 0.5])
    Fx = t.forces(4000.0, k, 0.05, outputs=("Fx",))["Fx"]
    assert Fx[0] == Fx[1]
    Fz = np.array([fzmax, 1.2 * fzmax, 2 * fzmax])
    r = t.forces(Fz, 0.05, 0.05, outputs=FXY)
    for o in FXY:
        np.testing.assert_array_equal(r[o], r[o][0])
    # inside the ranges the limited model is the free one
    k, a = np.meshgrid(np.linspace(-0.5, 0.5, 7), np.linspace(-0.3, 0.3, 7))
    A, B = t.forces(4000.0, k, a, 0.02, outputs=FXY), free.forces(4000.0, k, a, 0.02, outputs=FXY)
    for o in FXY:   # two different lambdified programs (CSE), so equal to rounding
        np.testing.assert_allclose(A[o], B[o], rtol=1e-14, atol=1e-10)


def test_truck_limits_braking_only_fit(tyres, values):
    """The truck fit is braking only (KPUMAX = 0): with limits, any driving slip acts as kappa = 0."""
    v = values["335_65R22_5_G275MSA_60psi.tir"]
    assert v["KPUMAX"] == 0.0
    Fx = tyres["truck_limits"].forces(20000.0, np.array([0.0, 0.1, 0.5]), 0.0, outputs=("Fx",))["Fx"]
    np.testing.assert_array_equal(Fx, Fx[0])


# ------------------------------------------------------------------------------------------------
# vertical load: off the ground
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("key", ["mf61", "mf52", "book"])
def test_no_load_no_force(tyres, key):
    """Fz <= 0: Fx = Fy = 0 (and Mz, Mx); every output finite (no 0/0 in Bx, By, SHy)."""
    t = tyres[key]
    Fz = np.array([0.0, -1.0, -5000.0])[:, None]
    k, a = np.linspace(-0.5, 0.5, 7), np.linspace(-0.3, 0.3, 7)
    r = t.forces(Fz, k, a, 0.03, outputs=t.output_names)
    for o in t.output_names:
        assert np.isfinite(r[o]).all(), o
    for o in ("Fx", "Fy", "Mx", "Mz", "My"):
        np.testing.assert_array_equal(r[o], 0.0, err_msg=o)


@pytest.mark.parametrize("key", ["book_limits", "mf61_limits"])
def test_no_load_no_force_with_limits(tyres, key):
    """NOTE 10: the contact test uses the unclipped load.  (Regression: Fz was clipped to FZMIN before
    the Fz > 0 test, so with limits a tyre off the ground carried the forces of Fz = FZMIN.)"""
    t = tyres[key]
    r = t.forces(np.array([0.0, -100.0]), 0.1, 0.1, outputs=FXY)
    for o in FXY:
        np.testing.assert_array_equal(r[o], 0.0, err_msg=o)


# ------------------------------------------------------------------------------------------------
# radii
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("key, file", [("mf61", "mf61_example.tir"), ("mf52", "mf52_example.tir"),
                                       ("book", "pacejka_book_defaults.tir")])
def test_effective_rolling_radius(tyres, values, key, file):
    """Re = R_Omega - (Fz0 / Cz)(DREFF atan(BREFF Fz/Fz0) + FREFF Fz/Fz0) with R_Omega = R0 (Q_RE0 + Q_V1
    (Omega R0/V0)^2): at Fz = 0 and vx -> 0 it is R0 Q_RE0; it decreases with load."""
    t, v = tyres[key], values[file]
    R0, Fz0, q_re0 = v["UNLOADED_RADIUS"], v["FNOMIN"], v.get("Q_RE0", 1.0)
    assert float(t.forces(0.0, 0.0, 0.0, 0.0, 1e-9, outputs=("Re",))["Re"]) == pytest.approx(R0 * q_re0, rel=1e-13)
    Fz = np.linspace(0.0, 2.0 * Fz0, 41)
    Re = t.forces(Fz, 0.0, 0.0, 0.0, 1e-9, outputs=("Re",))["Re"]
    assert (np.diff(Re) < 0).all()
    hand = R0 * q_re0 - (Fz0 / v["VERTICAL_STIFFNESS"]) * (v["DREFF"] * np.arctan(v["BREFF"] * Fz / Fz0)
                                                            + v["FREFF"] * Fz / Fz0)
    np.testing.assert_allclose(Re, hand, rtol=1e-12)
    assert Re[20] < R0 and Re[20] > 0.9 * R0                   # a few percent below R0 at nominal load


def _vertical_model_load(v, Rl, Fx, Fy, vx, kappa, p):
    """Fz = Fz0 k (Q_FZ1 x + Q_FZ2 x^2), x = (R_Omega - Rl)/R0, k = (1 + Q_V2 |Omega| R0/V0 - (Q_FCX Fx/Fz0)^2
    - (Q_FCY Fy/Fz0)^2)(1 + PFZ1 dpi), Q_FZ1 = sqrt((Cz R0/Fz0)^2 - 4 Q_FZ2), Cz = VERTICAL_STIFFNESS (the
    stiffness at nominal load and pressure; Pacejka 2012 4.E68, MF-Tyre 6.1)."""
    R0, Fz0, V0 = v["UNLOADED_RADIUS"], v["FNOMIN"], v["LONGVL"]
    dpi = (p - v["NOMPRES"]) / v["NOMPRES"]
    omega = (1 + kappa) * vx / (R0 * v["Q_RE0"])
    R_omega = R0 * (v["Q_RE0"] + v["Q_V1"] * (omega * R0 / V0) ** 2)
    x = (R_omega - Rl) / R0
    q_fz1 = math.sqrt((v["VERTICAL_STIFFNESS"] * R0 / Fz0) ** 2 - 4 * v["Q_FZ2"])
    k = ((1 + v["Q_V2"] * abs(omega) * R0 / V0 - (v["Q_FCX"] * Fx / Fz0) ** 2 - (v["Q_FCY"] * Fy / Fz0) ** 2)
         * (1 + v["PFZ1"] * dpi))
    return Fz0 * k * (q_fz1 * x + v["Q_FZ2"] * x**2)


@pytest.mark.parametrize("Fz, kappa, alpha, vx", [(1000.0, 0.0, 0.0, 5.0), (5000.0, 0.1, 0.05, 20.0),
                                                  (12000.0, -0.2, -0.1, 30.0)])
def test_loaded_radius_inverts_the_vertical_model_at_nominal_pressure(tyres, values, Fz, kappa, alpha, vx):
    v = values["mf61_example.tir"]
    r = tyres["mf61"].forces(Fz, kappa, alpha, 0.0, vx, v["NOMPRES"], outputs=("Fx", "Fy", "Rl"))
    Rl = float(r["Rl"])
    assert 0.8 * v["UNLOADED_RADIUS"] < Rl < v["UNLOADED_RADIUS"] * v["Q_RE0"] + 1e-3
    assert _vertical_model_load(v, Rl, float(r["Fx"]), float(r["Fy"]), vx, kappa, v["NOMPRES"]) == pytest.approx(
        Fz, rel=1e-10)


@pytest.mark.parametrize("ratio", [0.8, 1.25])
def test_loaded_radius_inverts_the_vertical_model_off_nominal_pressure(tyres, values, ratio):
    """(Regression: the pressure factor once entered twice, through Q_FZ1 from the pressure-corrected Cz
    and through k.)"""
    v = values["mf61_example.tir"]
    p = ratio * v["NOMPRES"]
    r = tyres["mf61"].forces(5000.0, 0.0, 0.0, 0.0, 10.0, p, outputs=("Fx", "Fy", "Rl"))
    load = _vertical_model_load(v, float(r["Rl"]), float(r["Fx"]), float(r["Fy"]), 10.0, 0.0, p)
    assert load == pytest.approx(5000.0, rel=1e-10)


def test_loaded_radius_at_no_load_is_the_free_radius(tyres, values):
    v = values["mf61_example.tir"]
    Rl = float(tyres["mf61"].forces(0.0, 0.0, 0.0, 0.0, 1e-9, outputs=("Rl",))["Rl"])
    assert Rl == pytest.approx(v["UNLOADED_RADIUS"] * v["Q_RE0"], rel=1e-13)


# ------------------------------------------------------------------------------------------------
# every bundled file; the front door
# ------------------------------------------------------------------------------------------------

VERSIONS = {"335_65R22_5_G275MSA_60psi.tir": "mf52", "Sedan_Pac02Tire.tir": "mf52", "mf52_example.tir": "mf52",
            "mf61_example.tir": "mf61", "mf62_example.tir": "mf62", "pacejka_book_defaults.tir": "mf61"}
KEYS = {"335_65R22_5_G275MSA_60psi.tir": "truck", "Sedan_Pac02Tire.tir": "sedan", "mf52_example.tir": "mf52",
        "mf61_example.tir": "mf61", "mf62_example.tir": "mf62", "pacejka_book_defaults.tir": "book"}


def test_bundled_files_are_listed():
    assert set(BUNDLED) <= set(bundled_tyre_files())


@pytest.mark.parametrize("file", BUNDLED)
def test_every_bundled_file_builds_and_is_finite(tyres, values, file):
    """FITTYP 5 / PAC2002 (truck) and PAC2002 without FITTYP (Sedan) build as mf52; forces are finite on a
    (Fz, kappa, alpha, gamma) grid spanning the file's load range, and the sign convention holds:
    positive alpha gives negative Fy and positive Mz near alpha = 0 (README), positive kappa a larger Fx."""
    t = tyres[KEYS[file]]
    v = values[file]
    assert t.model.options["version"] == VERSIONS[file]
    Fz0 = v["FNOMIN"]
    Fz, k, a, g = np.meshgrid(np.array([0.3, 1.0, 1.8]) * Fz0, np.linspace(-1, 1, 9), np.linspace(-0.4, 0.4, 9),
                              np.array([-0.05, 0.05]), indexing="ij")
    r = t.forces(Fz, k, a, g, outputs=FORCES)
    for o in FORCES:
        assert np.isfinite(r[o]).all(), o
    small = t.forces(Fz0, 0.0, np.array([0.0, 0.02]), outputs=("Fy", "Mz"))
    assert small["Fy"][1] < 0 and small["Fy"][1] < small["Fy"][0]
    assert small["Mz"][1] > 0 and small["Mz"][1] > small["Mz"][0]
    fx = t.forces(Fz0, np.array([-0.03, 0.0, 0.03]), 0.0, outputs=("Fx",))["Fx"]
    assert fx[0] < fx[1] < fx[2] and fx[0] < 0 < fx[2]


def test_truck_negative_pdy1_keeps_the_signs(tyres, values):
    """PDY1 < 0 (Dy < 0) with PKY1 < 0: Fy still opposes alpha and its peak magnitude is |muy| Fz."""
    t, v = tyres["truck"], values["335_65R22_5_G275MSA_60psi.tir"]
    assert v["PDY1"] < 0 and v["PKY1"] < 0
    a = np.linspace(0.0, 0.6, 6001)
    r = t.forces(v["FNOMIN"], 0.0, a, outputs=("Fy0", "muy"))
    assert r["muy"][0] < 0 and (r["Fy0"][200:] < 0).all()


def test_missing_required_key_in_a_file(tmp_path):
    """A .tir without FNOMIN: CamberError naming the key and the file."""
    src = _resolve("mf61_example.tir").read_bytes()
    lines = [ln for ln in src.split(b"\n") if not ln.lstrip().upper().startswith(b"FNOMIN")]
    assert len(lines) == src.count(b"\n")            # exactly one line removed
    f = tmp_path / "no_fnomin.tir"
    f.write_bytes(b"\n".join(lines))
    with pytest.raises(CamberError, match=r"no_fnomin\.tir.*FNOMIN"):
        tyre(str(f))


def test_unknown_tyre_file_raises():
    with pytest.raises(CamberError, match="not found"):
        tyre("no_such_tyre.tir")


# ------------------------------------------------------------------------------------------------
# plausibility anchored in the file values
# ------------------------------------------------------------------------------------------------

def test_mf61_peak_lateral_force_is_muy_fz(tyres, values):
    """At Fz = FNOMIN, zero camber, nominal pressure: muy = PDY1 LMUY (dfz = dpi = 0), Dy = muy Fz, and the
    sine part Fy0 - SVy peaks at exactly -Dy for alpha > 0 (C > 1 so the sine reaches -1)."""
    t, v = tyres["mf61"], values["mf61_example.tir"]
    Fz = v["FNOMIN"]
    SVy = Fz * v["PVY1"] * v.get("LVY", 1.0) * v.get("LMUY", 1.0)
    a = np.linspace(-0.9, 0.9, 36001)
    r = t.forces(Fz, 0.0, a, outputs=("Fy0", "muy"))
    assert r["muy"][0] == pytest.approx(v["PDY1"] * v.get("LMUY", 1.0), rel=1e-12)
    Dy = r["muy"][0] * Fz
    assert np.min(r["Fy0"] - SVy) == pytest.approx(-Dy, rel=1e-6)
    assert np.max(r["Fy0"] - SVy) == pytest.approx(Dy, rel=1e-6)
    assert 0.8 < abs(Dy) / Fz < 1.3                              # a passenger-car tyre on a dry road


def test_mf61_peak_longitudinal_force(tyres, values):
    """max Fx0 = Dx + SVx with Dx = PDX1 LMUX Fz at Fz = FNOMIN (4.E9, 4.E12, 4.E13; PDX3 gamma^2 = 0)."""
    t, v = tyres["mf61"], values["mf61_example.tir"]
    Fz = v["FNOMIN"]
    Dx, SVx = v["PDX1"] * Fz, Fz * v["PVX1"]
    fx = t.forces(Fz, np.linspace(-1, 1, 40001), outputs=("Fx0",))["Fx0"]
    assert fx.max() == pytest.approx(Dx + SVx, rel=1e-6)
    assert fx.min() == pytest.approx(-Dx + SVx, rel=1e-6)
