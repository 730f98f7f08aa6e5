"""Tests for camber.codegen.translate: SymPy -> CasADi SX must agree with sympy.lambdify."""

from __future__ import annotations

import math

import casadi
import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from camber.codegen.translate import count_operations, count_operations_cse, to_casadi
from camber.symbolic.errors import CamberError

x, y, z = sp.symbols("x y z")
SX = {s: casadi.SX.sym(str(s)) for s in (x, y, z)}
ARGS = [SX[x], SX[y], SX[z]]


def compile_(exprs, cse=True):
    return casadi.Function("f", ARGS, to_casadi(exprs, SX, cse=cse))


def value(f, point, k=0):
    return float(f(*point)[k])


def close(a, b, rel=1e-12):
    return a == b or abs(a - b) <= rel * max(abs(a), abs(b))


RNG = np.random.default_rng(20240611)
WIDE, POS, UNIT = (-4.0, 4.0), (0.05, 8.0), (-0.99, 0.99)
CASES = [  # (expression, domain of x, y, z)
    (sp.exp(x), WIDE), (sp.log(x), POS), (sp.sin(x), WIDE), (sp.cos(x), WIDE),
    (sp.tan(x), (-1.5, 1.5)), (sp.asin(x), UNIT), (sp.acos(x), UNIT), (sp.atan(x), WIDE),
    (sp.atan2(y, x), WIDE), (sp.sinh(x), WIDE), (sp.cosh(x), WIDE), (sp.tanh(x), WIDE),
    (sp.asinh(x), WIDE), (sp.acosh(x), (1.0, 9.0)), (sp.atanh(x), UNIT), (sp.Abs(x), WIDE),
    (sp.sign(x), WIDE), (sp.Min(x, y, z), WIDE), (sp.Max(x, y, z), WIDE), (sp.Max(x, 1), WIDE),
    (sp.Heaviside(x), WIDE), (sp.Heaviside(x, 1), WIDE), (sp.floor(x), WIDE),
    (sp.ceiling(x), WIDE), (sp.Mod(x, y), WIDE), (sp.erf(x), WIDE), (sp.sqrt(x), POS),
    (1 / sp.sqrt(x), POS), (x**3, WIDE), (x**-2, WIDE), (x ** sp.Rational(1, 3), POS),
    (x**y, POS), (2**x, WIDE), (x**2.5, POS), (x / (y * z), WIDE), (sp.Rational(2, 7) * x, WIDE),
    (sp.pi * x + sp.E, WIDE), (sp.Float("0.1") * x - y, WIDE), (x + y * z - 3, WIDE),
    (sp.Piecewise((x, x > y), (y**2, sp.Eq(z, 0) | (y < 0)), (z, True)), WIDE),
    (sp.Piecewise((1, sp.And(x >= 0, y <= 1, sp.Ne(z, 0))), (2, sp.Not(x < -1)), (3, True)), WIDE),
    (sp.Piecewise((1, sp.ITE(x > 0, y > 0, z > 0)), (2, sp.Xor(x > 1, y > 1, z > 1)),
                  (3, sp.Implies(y > 0, z < 0)), (4, True)), WIDE),
]


@pytest.mark.parametrize("expr, dom", CASES, ids=[str(c[0]) for c in CASES])
def test_each_function_matches_lambdify(expr, dom):
    f, ref = compile_([expr]), sp.lambdify([x, y, z], expr, modules="math")
    points = RNG.uniform(*dom, size=(40, 3)).tolist()
    points += [[0.0, 1.0, -1.0], [1.0, 1.0, 1.0], [-2.0, 0.5, 0.0]]
    checked = 0
    for p in points:
        try:
            want = float(ref(*p))
        except (ValueError, ZeroDivisionError, OverflowError, TypeError):  # TypeError: complex
            continue
        if math.isfinite(want):
            got = value(f, p)
            assert close(got, want), (expr, p, got, want)
            checked += 1
    assert checked >= 30


def test_piecewise_first_true_branch_wins_and_no_default_is_nan():
    pw = sp.Piecewise((1, x > 0), (2, x > -1), (3, True))
    f = compile_([pw, sp.Piecewise((x, x > 0)), sp.Piecewise((1 / x, x > 0), (7, True))])
    assert [value(f, [v, 0, 0]) for v in (0.5, -0.5, -2.0)] == [1, 2, 3]
    assert math.isnan(value(f, [-1, 0, 0], 1)) and value(f, [2, 0, 0], 1) == 2
    assert value(f, [0, 0, 0], 2) == 7  # the untaken 1/0 branch does not leak inf/nan


def test_heaviside_at_zero():
    f = compile_([sp.Heaviside(x), sp.Heaviside(x, 1), sp.Heaviside(x, 0), sp.Heaviside(x, y)])
    assert [value(f, [0, 0.25, 0], k) for k in range(4)] == [0.5, 1, 0, 0.25]
    assert [value(f, [-1e-300, 0.25, 0], k) for k in range(4)] == [0, 0, 0, 0]
    assert [value(f, [1e-300, 0.25, 0], k) for k in range(4)] == [1, 1, 1, 1]


def test_min_max_n_ary():
    f = compile_([sp.Min(x, y, z, 2), sp.Max(x, y, z, -2)])
    for p in ([3, -1, 5], [0.5, 9, -7], [4, 4, 4], [-9, -8, -7]):
        assert value(f, p, 0) == min(*p, 2) and value(f, p, 1) == max(*p, -2)


@pytest.mark.parametrize("a, b", [(7, 3), (-7, 3), (7, -3), (-7, -3), (-6, 3), (-0.5, 2.5),
                                  (5.5, -2), (-1e-20, 1.0), (0, -4), (6, -3), (-0.0, 2),
                                  (-7312.715117751976, 1.813590367009101)])
def test_mod_is_floor_mod_like_sympy(a, b):
    # the last pair: a - b*floor(a/b) is off by 1e-13 there; fmod-based floor-mod is exact
    f = compile_([sp.Mod(x, y)])
    got = value(f, [a, b, 0])
    assert got == float(sp.Mod(sp.Rational(a), sp.Rational(b))) == a % b
    if got != 0:  # the sign of a zero result (-0.0 vs 0.0) is not part of the contract
        assert math.copysign(1, got) == math.copysign(1, a % b)


def big_shared(n=25):
    s = sum(sp.sin(i * x + y) * sp.cos(z - i) for i in range(1, n))
    return [s + z, s * x, sp.exp(s - y), sp.Matrix([[s + 1, s**2]])]


def test_cse_same_values_and_fewer_instructions():
    exprs = big_shared()
    with_cse, without = compile_(exprs, cse=True), compile_(exprs, cse=False)
    for p in RNG.uniform(-1, 1, size=(10, 3)).tolist():
        for k in range(len(exprs)):
            assert np.allclose(with_cse(*p)[k].full(), without(*p)[k].full(), rtol=1e-12, atol=0)
    # the memo already shares the sin*cos products; cse also shares the 24-term sum itself
    assert with_cse.n_instructions() < 0.85 * without.n_instructions()


def test_shared_subtree_translated_once_even_without_cse():
    s = sp.sin(x) * sp.cos(y) + sp.exp(z)
    one, many = compile_([s], cse=False), compile_([s * s + s / x + sp.tanh(s)], cse=False)
    assert many.n_instructions() < one.n_instructions() + 12


def test_matrix_keeps_shape_and_entries():
    m = sp.Matrix([[x, y * z, 0], [1, sp.sin(x), x - y]])
    out = to_casadi([m, x + 1], SX)
    assert out[0].shape == (2, 3) and out[1].shape == (1, 1)
    f = casadi.Function("f", ARGS, out)
    got = f(0.5, 2.0, -3.0)[0].full()
    want = np.array(m.subs({x: 0.5, y: 2.0, z: -3.0}), dtype=float)
    np.testing.assert_allclose(got, want, rtol=1e-14)
    assert to_casadi(sp.zeros(0, 3), SX)[0].shape == (0, 3)


def test_deep_tree_does_not_recurse():
    e = x
    for _ in range(3000):
        e = sp.sin(e, evaluate=False)
        hash(e)  # cache hashes bottom-up: sympy's own hashing is recursive
    want = 0.7
    for _ in range(3000):
        want = math.sin(want)
    assert close(value(compile_([e], cse=False), [0.7, 0, 0]), want)


@pytest.mark.parametrize("expr, name", [
    (sp.besselj(0, x), "besselj"), (sp.Function("tyre_force")(x), "tyre_force"),
    (sp.factorial(x), "factorial"), (sp.gamma(x) + 1, "gamma"), (sp.Integral(x, y), "Integral"),
])
def test_unsupported_function_raises(expr, name):
    with pytest.raises(CamberError, match=f"'{name}'") as err:
        to_casadi([expr], SX)
    assert "\n" not in str(err.value) and "supported functions are" in str(err.value)


def test_unknown_symbol_and_undefined_numbers_raise():
    k_x = sp.Symbol("k_x")
    with pytest.raises(CamberError, match="'k_x' that is not a model state, input or parameter"):
        to_casadi([x + sp.sin(k_x)], SX)
    for bad in (sp.nan, sp.zoo * x, x + sp.I):
        with pytest.raises(CamberError):
            to_casadi([bad], SX, cse=False)
    with pytest.raises(CamberError, match="'y'"):
        to_casadi([x], {x: SX[x], y: casadi.SX.sym("v", 2)})


def test_infinity_and_constants():
    f = compile_([sp.oo * 1 + 0 * x, -sp.oo + 0 * x, sp.Max(x, -sp.oo), sp.Integer(3), sp.true])
    assert value(f, [1, 0, 0], 0) == math.inf and value(f, [1, 0, 0], 1) == -math.inf
    assert value(f, [1, 0, 0], 2) == 1 and value(f, [1, 0, 0], 3) == 3


def test_count_operations():
    a, b, c, d = sp.symbols("a b c d")
    exprs = [(a + b) * c, (a + b) * d, sp.Matrix([a * b + sp.sin(a), 2 * b])]
    assert count_operations(exprs) == 2 + 2 + 3 + 1
    assert count_operations_cse(exprs) == 1 + 1 + 1 + 3 + 1
    big = big_shared()
    assert count_operations_cse(big) < count_operations(big) / 3


# -- random expression trees over the supported set -------------------------------------------
UNARY = [sp.sin, sp.cos, sp.tanh, sp.atan, sp.asinh, sp.exp, sp.Abs, sp.sign, sp.erf, sp.floor,
         sp.ceiling, sp.Heaviside, sp.sqrt, sp.log, lambda e: e**2, lambda e: e**3, lambda e: 1 / e,
         lambda e: -e]
BINARY = [sp.Add, sp.Mul, lambda a, b: a - b, lambda a, b: a / b, sp.atan2, sp.Min, sp.Max, sp.Mod,
          lambda a, b: sp.Abs(a) ** b, lambda a, b: sp.Piecewise((a, a > b), (b, True)),
          lambda a, b: sp.Piecewise((a, sp.And(a <= 1, b > 0)), (-b, sp.Or(a > 2, b < -1)),
                                    (1, True))]
CONSTANTS = [sp.Integer(2), sp.Integer(-1), sp.Rational(1, 3), sp.pi]
leaves = st.sampled_from([x, y, z, x, y, z, *CONSTANTS])


def apply(f, *args):
    """Build f(*args); constant sub-trees can make SymPy raise or go complex (Mod(1, 0), I > 0)."""
    try:
        e = f(*args)
    except (ZeroDivisionError, TypeError, ValueError):
        return sp.nan
    return sp.nan if e.has(sp.nan, sp.zoo, sp.oo, -sp.oo, sp.I, sp.re, sp.im, sp.arg) else e


trees = st.recursive(
    leaves,
    lambda kids: st.one_of(
        st.tuples(st.sampled_from(UNARY), kids).map(lambda t: apply(*t)),
        st.tuples(st.sampled_from(BINARY), kids, kids).map(lambda t: apply(*t))),
    max_leaves=8)
floats = st.floats(-3, 3).map(lambda v: v + 0.0)  # no -0.0: SymPy has no signed zero
FLOOR_MOD = lambda a, b: a % b  # noqa: E731


def reference(expr, point):
    """lambdify('math') value, or None where it is undefined or leaves the reals.

    SymPy's math printer writes -1/Mod(x, y) as "-1/x % y", so Mod is printed as a call; a
    fractional power of a negative base is complex in Python (real math gives NaN), so skipped.
    """
    expr = expr.replace(sp.Mod, sp.Function("floor_mod"))
    ref = lambda e: sp.lambdify([x, y, z], e, modules=[{"floor_mod": FLOOR_MOD}, "math"])(*point)
    try:
        if any(ref(p.base) < 0 for p in expr.atoms(sp.Pow) if not p.exp.is_integer):
            return None
        want = float(ref(expr))
    except (ValueError, ZeroDivisionError, OverflowError, TypeError):
        return None
    return want if math.isfinite(want) else None


@settings(max_examples=150, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(trees, st.tuples(floats, floats, floats))
def test_random_trees_match_lambdify(expr, point):
    assume(not expr.has(sp.nan))
    want = reference(expr, point)
    assume(want is not None)
    for cse in (True, False):
        got = value(compile_([expr], cse=cse), point)
        assert math.isclose(got, want, rel_tol=1e-9, abs_tol=1e-9), (expr, point, got, want, cse)
