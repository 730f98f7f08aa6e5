"""camber's generated MF 6.1 agrees with an independently hand-written implementation.

``benchmarks/mf61_reference.py`` writes the combined-slip equations out by hand (NumPy and
``math`` back ends); camber's NumPy (generated from SymPy) and CasADi paths must agree with it.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parents[2] / "benchmarks"))
from mf61_reference import SCALAR, Coefficients, mf61  # noqa: E402

from camber.io.tir import read_tir  # noqa: E402
from camber.tyres import _resolve, tyre  # noqa: E402

FILES = ["mf61_example.tir", "mf62_example.tir", "pacejka_book_defaults.tir"]


@pytest.fixture(scope="module", params=FILES)
def pair(request):
    return tyre(request.param), Coefficients(read_tir(_resolve(request.param)).values_si())


def grid(c, n=3000, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.uniform(0.2, 1.6, n) * c["FNOMIN"], rng.uniform(-0.4, 0.4, n), rng.uniform(-0.35, 0.35, n),
            rng.uniform(-0.1, 0.1, n), rng.uniform(-2.0, 40.0, n), rng.uniform(0.7, 1.3, n) * c["NOMPRES"]]


def test_numpy_path_matches_hand_written(pair):
    t, c = pair
    X = grid(c)
    ours = t.forces(*X)
    ref = mf61(c, *X)
    for name, r in zip(("Fx", "Fy", "Mx", "My", "Mz"), ref):
        scale = np.max(np.abs(r)) + 1e-12
        assert np.max(np.abs(ours[name] - r)) <= 1e-12 * scale, name


def test_casadi_scalar_path_matches_math_version(pair):
    t, c = pair
    f = t.function_with_parameters()
    for point in np.array(grid(c, n=25, seed=3)).T:
        ref = np.array(mf61(c, *map(float, point), xp=SCALAR))
        got = np.array(f([*point, 0.0])).ravel()[:5]
        assert np.allclose(got, ref, rtol=1e-12, atol=1e-9)


# ------------------------------------------------------------------------------------------------
# every output of every version against benchmarks/mf_reference.py (a second, independent evaluation)
# ------------------------------------------------------------------------------------------------

from mf_reference import evaluate  # noqa: E402

from camber.codegen.tyres import compile_tyre  # noqa: E402
from camber.symbolic.tyres import magic_formula  # noqa: E402

#: (file, build options): every version, the limits (E <= 1, clipped inputs), pure slip and turn slip
CASES = [("mf52_example.tir", {}), ("mf52_example.tir", {"limits": True}), ("mf52_example.tir", {"combined": False}),
         ("Sedan_Pac02Tire.tir", {}), ("mf61_example.tir", {}), ("mf61_example.tir", {"limits": True}),
         ("mf61_example.tir", {"combined": False}), ("mf62_example.tir", {}), ("pacejka_book_defaults.tir", {}),
         ("mf61_example.tir", {"turn_slip": True})]
OUTPUTS = ("Fx", "Fy", "Mx", "My", "Mz", "Fx0", "Fy0", "Mz0", "Kxk", "Kya", "muy", "mux", "t", "Re", "rho", "Rl",
           "a", "b")


@pytest.fixture(scope="module", params=CASES, ids=lambda case: f"{case[0]}-{'-'.join(case[1]) or 'default'}")
def built(request):
    f, kw = request.param
    tir = read_tir(_resolve(f))
    values = tir.values_si()
    model = magic_formula(values, tir.version, tyreside=tir.tyreside, where=f, **kw)
    return compile_tyre(model), values, tir.version, kw


def chosen_points(values, version, turn_slip):
    """Low load (Exa = 1.12 > 1 for mf52_example at 3 kN), nominal and high load, camber of both signs,
    combined slip, low and negative speed, off-nominal pressure, turn slip of both signs."""
    Fz0 = values["FNOMIN"]
    p0 = values.get("NOMPRES", values.get("INFLPRES", 2e5))
    pts = [(3000.0, 0.08, 0.09, 0.05, 16.0, p0), (3000.0, -0.1, -0.1, -0.05, 16.0, p0),
           (Fz0, 0.05, -0.06, 0.03, 25.0, 1.2 * p0), (1.4 * Fz0, -0.3, 0.2, -0.08, 30.0, 0.8 * p0),
           (0.6 * Fz0, 0.02, 0.15, 0.0, 0.4, p0), (0.9 * Fz0, 0.1, 0.05, 0.04, -5.0, p0),
           (0.5 * Fz0, 0.0, 0.0, 0.06, 12.0, p0)]
    phit = [0.0, 0.3, -0.2, 0.5, 0.1, -0.4, 0.25] if turn_slip else [0.0] * len(pts)
    return np.array([(*pt, ph) for pt, ph in zip(pts, phit)])


def random_points(values, n=600, seed=11):
    rng = np.random.default_rng(seed)
    p0 = values.get("NOMPRES", values.get("INFLPRES", 2e5))
    return np.array([rng.uniform(0.2, 1.6, n) * values["FNOMIN"], rng.uniform(-0.4, 0.4, n),
                     rng.uniform(-0.3, 0.3, n), rng.uniform(-0.1, 0.1, n), rng.uniform(-2.0, 40.0, n),
                     rng.uniform(0.7, 1.3, n) * p0, rng.uniform(-0.5, 0.5, n)])


def test_every_output_matches_the_independent_reference(built):
    """NumPy path (generated from SymPy) = mf_reference on random points, every output the file supports."""
    t, values, version, kw = built
    X = random_points(values)
    if not kw.get("turn_slip"):
        X[6] = 0.0
    ref = evaluate(values, version, *X, **kw)
    names = [o for o in OUTPUTS if o in t.output_names]
    assert {"Fx", "Fy", "Mx", "My", "Mz", "Re"} <= set(names) and set(names) <= set(ref)
    ours = t.forces(*X, outputs=names)
    for o in names:
        scale = np.max(np.abs(ref[o])) + 1e-12
        assert np.max(np.abs(ours[o] - ref[o])) <= 1e-11 * scale, o


def test_casadi_matches_the_reference_at_chosen_points(built):
    """CasADi path (parameters as an input) = mf_reference at hand-picked points (low load where E
    clamps, camber of both signs, low and reverse speed, turn slip)."""
    t, values, version, kw = built
    f = t.function_with_parameters()
    P = chosen_points(values, version, kw.get("turn_slip", False))
    names = t.output_names
    for pt in P:
        ref = evaluate(values, version, *pt, **kw)
        y = np.array(f(pt)).ravel()
        for i, o in enumerate(names):
            if o in ref:
                r = float(ref[o])
                assert y[i] == pytest.approx(r, rel=1e-10, abs=1e-9), (o, pt.tolist())


@pytest.mark.parametrize("limits", [False, True])
def test_the_reference_separates_the_mftyre_forms_from_the_book(limits):
    """The comparisons above would catch a return to the book's forms: on mf52_example at 3 kN
    Exa = REX1 + REX2 dfz = 1.12 > 1 (clipped with limits, changing Fx), and the book's combined Mz
    (NOTES 12-15 off) differs from the MF-Tyre form by several percent of max |Mz|."""
    tir = read_tir(_resolve("mf52_example.tir"))
    values = tir.values_si()
    dfz = 3000.0 / values["FNOMIN"] - 1
    assert values["REX1"] + values["REX2"] * dfz == pytest.approx(1.12, abs=0.01)
    Fz, k, a, g = np.meshgrid([3000.0, 9000.0], [-0.1, 0.0, 0.06], [-0.06, 0.1], [-0.05, 0.05])
    ours = evaluate(values, "mf52", Fz, k, a, g, 16.7, limits=limits)
    book = evaluate(values, "mf52", Fz, k, a, g, 16.7, limits=limits, book=True)
    assert np.max(np.abs(ours["Mz"] - book["Mz"])) > 0.03 * np.max(np.abs(book["Mz"]))
    fx = np.max(np.abs(ours["Fx"] - book["Fx"]))
    assert (fx > 1.0) if limits else (fx == 0.0)
