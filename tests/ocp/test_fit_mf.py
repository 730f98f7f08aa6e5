"""Fitting Magic Formula coefficients: the NumPy emitter of CasADi functions, Levenberg-Marquardt,
data-determined coefficients, recovery of bundled .tir coefficients from generated data (pure,
combined and moment stages in MF-Tool order), LM against IPOPT, fixed / held / bounded
coefficients, bad input, and the fitted .tir written by camber.fitting.fit.

Generated data are honest rig data: the full (combined-slip) model of a bundled .tir evaluated on
pure lateral sweeps (3 loads x 3 cambers x 31 slip angles), pure longitudinal sweeps (3 loads x
3 cambers x 31 slips) and a combined grid (3 loads x 6 slip angles x 21 slips, camber 0), with
Gaussian noise of 1 % of each channel's standard deviation.  SI, ISO-W throughout.
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np
import pytest

from camber.codegen.numpy_emit import numpy_function
from camber.codegen.tyres import compile_tyre
from camber.io.tir import read_tir
from camber.ocp.fitting import MF_STAGES, MODES, TyreData, determined_coefficients, fit_tyre
from camber.ocp.fitting.least_squares import levenberg_marquardt
from camber.ocp.fitting.result import confidence_intervals
from camber.symbolic.errors import CamberError
from camber.symbolic.tyres import magic_formula
from camber.tyres import _resolve, tyre

CHANNELS = ("Fx", "Fy", "Mz", "Mx", "My")
#: the ~10 main coefficients perturbed by +-20 % for the start
PERTURBED = ("PCY1", "PDY1", "PKY1", "PCX1", "PDX1", "PKX1", "PEY1", "PEX1", "QBZ1", "QDZ1", "RBX1", "RBY1")
MAIN = ("PCY1", "PDY1", "PKY1", "PCX1", "PDX1", "PKX1")
ALL_ORDER = ["fx0", "fy0", "mz0", "fx", "fy", "mz", "mx", "my"]


# ------------------------------------------------------------------------------------------
# generated data
# ------------------------------------------------------------------------------------------

@lru_cache(maxsize=None)
def _compiled(name: str):
    return tyre(name)


@lru_cache(maxsize=None)
def _true_values(name: str, version: str) -> dict:
    """Every coefficient of the .tir (file values over the model defaults), SI."""
    vals = read_tir(_resolve(name)).values_si()
    model = magic_formula(vals, version, combined=True)
    return {**{k: model.parameters[k].value for k in model.parameters}, **vals}


@lru_cache(maxsize=None)
def _exact(name: str):
    """Inputs (N x 4: Fz, kappa, alpha, gamma) and exact channels of the sweeps."""
    fnomin = read_tir(_resolve(name)).values_si()["FNOMIN"]
    cambers = np.radians([-3.0, 0.0, 3.0])
    rows = []
    for fz in fnomin * np.array([0.5, 1.0, 1.5]):
        for g in cambers:
            rows += [(fz, 0.0, a, g) for a in np.radians(np.linspace(-15, 15, 31))]
            rows += [(fz, k, 0.0, g) for k in np.linspace(-0.2, 0.2, 31)]
        rows += [(fz, k, a, 0.0) for a in np.radians([-6, -3, -1, 1, 3, 6]) for k in np.linspace(-0.1, 0.1, 21)]
    R = np.array(rows)
    f = _compiled(name).forces(R[:, 0], R[:, 1], R[:, 2], R[:, 3], outputs=CHANNELS)
    return R, {c: np.asarray(f[c], float) for c in CHANNELS}


def sweeps(name: str, noise: float = 0.01, seed: int = 0, channels=CHANNELS):
    """(TyreData, sigma per channel) of the sweeps above with Gaussian noise."""
    R, exact = _exact(name)
    rng = np.random.default_rng(seed)
    sigma = {c: noise * float(np.std(exact[c])) for c in CHANNELS}
    noisy = {c: exact[c] + sigma[c] * rng.standard_normal(len(R)) for c in CHANNELS}
    data = TyreData({"Fz": R[:, 0], "kappa": R[:, 1], "alpha": R[:, 2], "gamma": R[:, 3]},
                    {c: noisy[c] for c in channels}, source=f"sweeps({name}, noise={noise}, seed={seed})")
    return data, sigma


def perturbed_start(name: str) -> dict:
    start = dict(read_tir(_resolve(name)).values_si())
    for i, k in enumerate(PERTURBED):
        if k in start:
            start[k] *= 1.2 if i % 2 else 0.8
    return start


def stage_points(stage_name: str, data: TyreData) -> TyreData:
    stage = MF_STAGES[stage_name]
    return data.select(stage.select(data.inputs) & np.isfinite(data.outputs[stage.channel]))


def model_output(values: dict, version: str, output: str, data: TyreData) -> np.ndarray:
    """The model with these coefficients (independently compiled) at the data points."""
    t = compile_tyre(magic_formula(values, version, combined=True))
    U = data.input_matrix(values["LONGVL"], values.get("NOMPRES", 0.0) or 0.0)
    return np.asarray(t.forces(*U[:6], outputs=(output,))[output], float)


@lru_cache(maxsize=None)
def _fit_all(name: str, version: str, seed: int, noise: float = 0.01):
    data, sigma = sweeps(name, noise, seed)
    start = perturbed_start(name)
    return data, sigma, start, fit_tyre(data, version, "all", start=start)


# ------------------------------------------------------------------------------------------
# numpy_function: CasADi SX Function -> vectorised NumPy
# ------------------------------------------------------------------------------------------

def _random_expression(rng, leaves, depth):
    """A random SX expression over ``leaves`` built from the operations the MF uses."""
    if depth == 0 or rng.random() < 0.15:
        return leaves[rng.integers(len(leaves))] if rng.random() < 0.8 else ca.SX(float(rng.uniform(-2, 2)))
    a = _random_expression(rng, leaves, depth - 1)
    b = _random_expression(rng, leaves, depth - 1)
    ops = [
        lambda: ca.sin(a), lambda: ca.cos(a), lambda: ca.atan(a), lambda: ca.tanh(a), lambda: ca.exp(ca.sin(a)),
        lambda: ca.sqrt(a * a + 0.5), lambda: ca.fabs(a), lambda: ca.sign(a) * b, lambda: ca.atan2(a, b),
        lambda: ca.fmin(a, b), lambda: ca.fmax(a, b), lambda: ca.if_else(a > b, a * b, a - b),
        lambda: ca.if_else(a < 0.3, ca.sin(b), b * b), lambda: ca.power(ca.fabs(a) + 0.5, ca.sin(b)),
        lambda: ca.power(a, 3), lambda: a / (1.0 + b * b), lambda: a + b, lambda: a - b, lambda: a * b,
        lambda: ca.log(1.0 + a * a), lambda: ca.hypot(a, b), lambda: ca.copysign(a, b),
    ]
    return ops[rng.integers(len(ops))]()


@pytest.mark.parametrize("seed", range(12))
def test_numpy_function_matches_casadi_values_and_jacobians(seed):
    rng = np.random.default_rng(seed)
    u = ca.SX.sym("u", 3)      # per point
    p = ca.SX.sym("p", 2)      # shared (coefficients)
    leaves = [u[0], u[1], u[2], p[0], p[1]]
    e = ca.vertcat(*[_random_expression(rng, leaves, 5) for _ in range(3)])
    f = ca.Function("f", [u, p], [e, ca.jacobian(e, p)])
    fn = numpy_function(f)
    N = 257
    U = rng.uniform(-2.0, 2.0, (3, N))
    P = rng.uniform(-1.5, 1.5, 2)
    y_np, J_np = fn(U, P)
    y_ca, J_ca = (np.array(v) for v in f.map(N)(U, np.tile(P[:, None], (1, N))))
    # map puts the 3 x 2 Jacobians side by side; numpy_function has one column-major column per point
    J_ref = J_ca.reshape(3, N, 2).transpose(2, 0, 1).reshape(6, N)
    assert y_np.shape == (3, N) and J_np.shape == (6, N)
    np.testing.assert_allclose(y_np, y_ca, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(J_np, J_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(J_np[:, 7], np.array(f(U[:, 7], P)[1]).ravel(order="F"), rtol=1e-12, atol=1e-12)
    assert np.isfinite(y_np).mean() > 0.9


def test_numpy_function_every_listed_operation_once():
    u = ca.SX.sym("u", 2)
    p = ca.SX.sym("p")
    a, b = u[0], u[1]
    e = (ca.sin(a) * ca.atan(p * b) + ca.if_else(a > b, ca.fmin(a, p), ca.fmax(b, p))
         + ca.power(ca.fabs(a) + 0.1, p) + ca.sqrt(b * b + p * p) + ca.atan2(a, b - p) * ca.sign(b)
         + ca.fabs(a * p))
    f = ca.Function("every", [u, p], [e, ca.jacobian(e, p)])
    ops = {f.instruction_id(k) for k in range(f.n_instructions())}
    for op in ("OP_SIN", "OP_ATAN", "OP_FMIN", "OP_FMAX", "OP_POW", "OP_SQRT", "OP_ATAN2", "OP_SIGN", "OP_FABS",
               "OP_IF_ELSE_ZERO"):
        assert getattr(ca, op) in ops, op
    rng = np.random.default_rng(42)
    U = rng.uniform(-3, 3, (2, 500))
    y, J = numpy_function(f)(U, np.array([0.7]))
    y_ref, J_ref = (np.array(v).ravel() for v in f.map(500)(U, 0.7))
    np.testing.assert_allclose(y[0], y_ref, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(J[0], J_ref, rtol=1e-12, atol=1e-12)
    assert np.all(np.isfinite(y))


def test_numpy_function_shared_inputs_broadcast_and_sparse_outputs():
    x = ca.SX.sym("x", 2)
    c = ca.SX.sym("c")
    e = ca.vertcat(ca.sin(x[0]) * c, ca.SX(0), ca.atan2(x[1], c))
    f = ca.Function("g", [x, c], [e, ca.jacobian(e, c)])
    fn = numpy_function(f)
    X = np.array([[0.1, 0.2, 0.3], [1.0, -1.0, 2.0]])
    y, J = fn(X, np.array([2.0]))
    np.testing.assert_allclose(y[0], np.sin(X[0]) * 2.0, rtol=1e-15)
    np.testing.assert_array_equal(y[1], 0.0)
    np.testing.assert_allclose(y[2], np.arctan2(X[1], 2.0), rtol=1e-15)
    np.testing.assert_allclose(J[2], -X[1] / (X[1] ** 2 + 4.0), rtol=1e-13)


@pytest.mark.parametrize("op", [ca.erf, ca.erfinv], ids=["erf", "erfinv"])
def test_numpy_function_unsupported_operation_raises(op):
    x = ca.SX.sym("x")
    with pytest.raises(CamberError, match="OP_ERF.*has no NumPy form") as e:
        numpy_function(ca.Function("h", [x], [op(x) + 1.0]))
    assert "\n" not in str(e.value) and "'h'" in str(e.value)


# ------------------------------------------------------------------------------------------
# Levenberg-Marquardt
# ------------------------------------------------------------------------------------------

def _decay(t):
    def fun(th):
        a, b, c = th
        e = np.exp(-b * t)
        return a * e + c, np.column_stack([e, -a * t * e, np.ones_like(t)])
    return fun


def test_lm_recovers_exponential_decay_from_exact_data():
    t = np.linspace(0, 4, 60)
    true = np.array([3.0, 1.7, -0.4])
    y = _decay(t)(true)[0]
    fun = lambda th: (lambda m: (m[0] - y, m[1]))(_decay(t)(th))
    out = levenberg_marquardt(fun, [1.0, 0.5, 0.5], tol=1e-14)
    assert out.success, out.status
    np.testing.assert_allclose(out.x, true, rtol=1e-10, atol=1e-10)
    assert out.cost < 1e-20 and out.iterations > 3


def test_lm_recovers_a_magic_formula_curve():
    x = np.linspace(-0.3, 0.3, 81)
    true = np.array([10.0, 1.3, 5000.0, -0.5])   # B C D E

    def model(th):
        B, C, D, E = th
        bx = B * x
        phi = bx - E * (bx - np.arctan(bx))
        s = np.sin(C * np.arctan(phi))
        c = np.cos(C * np.arctan(phi))
        dphi_dB = x - E * (x - x / (1 + bx ** 2))
        dy_dphi = D * c * C / (1 + phi ** 2)
        J = np.column_stack([dy_dphi * dphi_dB, D * c * np.arctan(phi), s, dy_dphi * (-(bx - np.arctan(bx)))])
        return D * s, J

    y = model(true)[0]
    fun = lambda th: (lambda m: (m[0] - y, m[1]))(model(th))
    out = levenberg_marquardt(fun, [8.0, 1.5, 4000.0, 0.0], tol=1e-14)
    np.testing.assert_allclose(out.x, true, rtol=1e-10)


def _bounded_decay_problem():
    t = np.linspace(0, 4, 60)
    y = _decay(t)(np.array([3.0, 1.7, -0.4]))[0]
    fun = lambda th: (lambda m: (m[0] - y, m[1]))(_decay(t)(th))
    # the optimum with b held at 1.2: linear least squares in a and c
    A = np.column_stack([np.exp(-1.2 * t), np.ones_like(t)])
    ac = np.linalg.lstsq(A, y, rcond=None)[0]
    return fun, np.array([ac[0], 1.2, ac[1]]), 0.5 * float(np.sum((A @ ac - y) ** 2))


def test_lm_solution_on_the_bound_when_the_optimum_is_outside():
    fun, _, best = _bounded_decay_problem()
    out = levenberg_marquardt(fun, [1.0, 0.5, 0.5], lower=[-np.inf, 0.0, -np.inf], upper=[np.inf, 1.2, np.inf])
    assert out.x[1] == 1.2
    assert out.cost >= best * (1 - 1e-12) and best > 0.1     # the unconstrained optimum is not reachable
    assert out.success


def test_lm_bounded_solution_is_optimal_in_the_free_coefficients():
    fun, best_x, best = _bounded_decay_problem()
    out = levenberg_marquardt(fun, [1.0, 0.5, 0.5], lower=[-np.inf, 0.0, -np.inf], upper=[np.inf, 1.2, np.inf])
    assert out.cost == pytest.approx(best, rel=1e-8)
    np.testing.assert_allclose(out.x, best_x, rtol=1e-7)


def test_lm_start_outside_the_bounds_is_projected():
    t = np.linspace(0, 4, 30)
    y = _decay(t)(np.array([3.0, 1.7, -0.4]))[0]
    fun = lambda th: (lambda m: (m[0] - y, m[1]))(_decay(t)(th))
    out = levenberg_marquardt(fun, [1.0, 5.0, 0.5], lower=[0, 0, -1], upper=[10, 2, 1])
    np.testing.assert_allclose(out.x, [3.0, 1.7, -0.4], rtol=1e-8)


def test_lm_huber_ignores_gross_outliers_linear_does_not():
    rng = np.random.default_rng(3)
    t = np.linspace(0, 4, 80)
    true = np.array([3.0, 1.7, -0.4])
    y = _decay(t)(true)[0] + 0.01 * rng.standard_normal(t.size)
    y[[5, 30, 55]] += [4.0, -5.0, 6.0]
    fun = lambda th: (lambda m: (m[0] - y, m[1]))(_decay(t)(th))
    lin = levenberg_marquardt(fun, [1.0, 1.0, 0.0])
    hub = levenberg_marquardt(fun, [1.0, 1.0, 0.0], loss="huber")
    err_lin = np.max(np.abs(lin.x - true))
    err_hub = np.max(np.abs(hub.x - true))
    assert err_hub < 0.03, hub.x
    assert err_lin > 0.1, lin.x
    assert err_lin > 5 * err_hub


def test_lm_weights_scale_the_residuals():
    # two inconsistent measurements of one constant: the weighted mean wins
    y = np.array([1.0, 2.0])
    fun = lambda th: (th[0] - y, np.ones((2, 1)))
    out = levenberg_marquardt(fun, [0.0], weights=[1.0, 3.0])
    np.testing.assert_allclose(out.x, [(1.0 + 9.0 * 2.0) / 10.0], rtol=1e-10)


# ------------------------------------------------------------------------------------------
# confidence intervals
# ------------------------------------------------------------------------------------------

def test_confidence_intervals_of_a_straight_line():
    rng = np.random.default_rng(0)
    x = np.linspace(0, 1, 200)
    J = np.column_stack([np.ones_like(x), x])
    r = 0.1 * rng.standard_normal(x.size)
    ci = confidence_intervals(J, r)
    s = np.sqrt(r @ r / (x.size - 2))
    cov = np.linalg.inv(J.T @ J) * s ** 2
    np.testing.assert_allclose(ci, 1.96 * np.sqrt(np.diag(cov)), rtol=1e-10)


def test_confidence_intervals_are_invariant_to_the_scale_of_a_coefficient():
    rng = np.random.default_rng(1)
    x = np.linspace(0, 1, 100)
    J = np.column_stack([np.ones_like(x), x, np.sin(3 * x)])
    r = 0.1 * rng.standard_normal(x.size)
    ci = confidence_intervals(J, r)
    scale = 1e-9          # the same model with coefficient 3 measured in units 1e9 times larger
    ci_scaled = confidence_intervals(J * np.array([1.0, 1.0, scale]), r)
    np.testing.assert_allclose(ci_scaled, ci / np.array([1.0, 1.0, scale]), rtol=1e-6)


# ------------------------------------------------------------------------------------------
# coefficients the data determine
# ------------------------------------------------------------------------------------------

def test_determined_coefficients_drops_zero_and_dependent_columns():
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((2, 50))
    J = np.column_stack([a, np.zeros(50), b, 3.0 * a - 2.0 * b, 1e-3 * b + a ** 2])
    kept = determined_coefficients(J, ["a", "zero", "b", "combo", "c"])
    assert "zero" not in kept and "c" in kept
    assert len(kept) == 3
    assert len({"a", "b", "combo"} & set(kept)) == 2


def _fy0_subset(mask_fn):
    data, _ = sweeps("mf61_example.tir", seed=4)
    pure = np.abs(data.inputs["kappa"]) < 1e-12
    return data.select(pure & mask_fn(data))


def test_one_load_holds_the_load_dependence():
    fnomin = read_tir(_resolve("mf61_example.tir")).values_si()["FNOMIN"]
    d = _fy0_subset(lambda d: np.abs(d.inputs["Fz"] - fnomin) < 1.0)
    s = fit_tyre(d, "mf61", "fy0", start=perturbed_start("mf61_example.tir")).stage("fy0")
    for k in ("PDY2", "PEY2", "PHY2", "PVY2", "PVY4"):
        assert k in s.held and k not in s.values
    assert len({"PKY1", "PKY2", "PKY4"} & set(s.fitted)) == 1     # one load: Ky is one number per camber
    assert {"PCY1", "PDY1", "PDY3"} <= set(s.fitted)


def test_zero_camber_holds_the_camber_terms():
    d = _fy0_subset(lambda d: d.inputs["gamma"] == 0.0)
    start = perturbed_start("mf61_example.tir")
    r = fit_tyre(d, "mf61", "fy0", start=start)
    s = r.stage("fy0")
    for k in ("PDY3", "PEY4", "PEY5", "PKY3", "PKY5", "PKY6", "PKY7", "PVY3", "PVY4"):
        assert k in s.held
        assert r.values[k] == start[k]
    assert {"PDY2", "PEY2", "PKY2", "PHY2", "PVY2"} <= set(s.fitted)


def test_one_pressure_holds_the_pressure_terms():
    d = _fy0_subset(lambda d: np.ones(len(d), bool))
    s = fit_tyre(d, "mf61", "fy0", start=perturbed_start("mf61_example.tir")).stage("fy0")
    assert {"PPY1", "PPY2", "PPY3", "PPY4", "PPY5"} <= set(s.held)
    assert not {"PPY1", "PPY2", "PPY3", "PPY4", "PPY5"} & set(s.fitted)


# ------------------------------------------------------------------------------------------
# recovery of bundled coefficients
# ------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name, version", [("mf61_example.tir", "mf61"), ("mf52_example.tir", "mf52")])
def test_recovery_from_exact_data_pure_and_combined_forces(name, version):
    """Exact data, perturbed start: the force stages reach the true coefficients."""
    data, _ = sweeps(name, noise=0.0)
    true = _true_values(name, version)
    r = fit_tyre(data, version, ("fx0", "fy0", "combined"), start=perturbed_start(name))
    assert [s.name for s in r.stages] == ["fx0", "fy0", "fx", "fy", "mz"]
    # three loads fix Kx = Fz (PKX1 + PKX2 dfz) exp(PKX3 dfz) (MF 5.2) at three points only, and
    # (PKX2, PKX3) = (-0.04552, 0.4205) and (+0.04552, 0.4150) both meet them exactly
    ambiguous = {"PKX2", "PKX3"} if version == "mf52" else set()
    for name_ in ("fx0", "fy0", "fx"):
        s = r.stage(name_)
        assert s.rmse < 1e-7 * s.rmse_start, (name_, s.rmse, s.rmse_start)
        for k in set(s.fitted) - ambiguous:
            assert s.values[k] == pytest.approx(true[k], rel=1e-6, abs=1e-9), (name_, k)
    for k in MAIN:
        assert r.values[k] == pytest.approx(true[k], rel=1e-7)


def test_all_mode_mf61_recovers_coefficients_and_noise_level():
    data, sigma, start, r = _fit_all("mf61_example.tir", "mf61", 1)
    true = _true_values("mf61_example.tir", "mf61")
    assert [s.name for s in r.stages] == ALL_ORDER
    assert list(MODES["all"]) == ALL_ORDER
    for s in r.stages:
        assert 0.85 < s.rmse / sigma[s.channel] < 1.15, (s.name, s.rmse / sigma[s.channel])
        assert s.rmse < s.rmse_start or s.name in ("mx", "my"), s.name
    for k in MAIN:
        assert r.values[k] == pytest.approx(true[k], rel=0.05), k
        assert start[k] != pytest.approx(true[k], rel=0.1)
    for name_ in ("fx0", "fy0", "fx", "mx", "my"):
        s = r.stage(name_)
        assert len(s.fitted) >= 5 and s.success, (name_, s.status)
        for k in s.fitted:
            assert abs(s.values[k] - true[k]) <= 3 * s.ci[k], (name_, k, s.values[k], true[k], s.ci[k])
    assert r.stage("mz0").n_points == len(stage_points("mz0", data))
    assert r.stage("mx").n_points == r.stage("my").n_points == len(data)


def test_all_mode_stages_start_from_the_previous_results():
    data, _, start, r = _fit_all("mf61_example.tir", "mf61", 1)
    values = dict(start)
    for s in r.stages:
        assert s.start == {k: values[k] for k in s.fitted}
        sub = stage_points(s.name, data)
        y = model_output(values, "mf61", s.output, sub)
        rmse_start = float(np.sqrt(np.mean((y - sub.outputs[s.channel]) ** 2)))
        assert s.rmse_start == pytest.approx(rmse_start, rel=1e-8), s.name
        assert s.n_points == len(sub)
        values.update(s.values)
    assert all(r.values[k] == values[k] for k in values)
    assert all(r.values[k] == start[k] for k in start if not any(k in s.fitted for s in r.stages))
    # the final coefficients reproduce the last stage's RMSE
    s = r.stage("my")
    sub = stage_points("my", data)
    y = model_output(r.values, "mf61", "My", sub)
    assert np.sqrt(np.mean((y - sub.outputs["My"]) ** 2)) == pytest.approx(s.rmse, rel=1e-8)


def test_all_mode_mf52_recovers_force_coefficients():
    data, sigma, start, r = _fit_all("mf52_example.tir", "mf52", 0)
    true = _true_values("mf52_example.tir", "mf52")
    assert [s.name for s in r.stages] == ALL_ORDER
    for name_ in ("fx0", "fy0", "fx", "fy", "mx", "my"):
        s = r.stage(name_)
        assert 0.85 < s.rmse / sigma[s.channel] < 1.15, (name_, s.rmse / sigma[s.channel])
    for name_ in ("fx0", "fy0", "fx", "fy"):
        s = r.stage(name_)
        for k in s.fitted:
            assert abs(s.values[k] - true[k]) <= 3 * s.ci[k], (name_, k, s.values[k], true[k], s.ci[k])
    for k in MAIN:
        assert r.values[k] == pytest.approx(true[k], rel=0.05), k


def test_moment_stages_only_when_measured():
    data, _ = sweeps("mf61_example.tir", seed=2, channels=("Fx", "Fy", "Mz"))
    r = fit_tyre(data, "mf61", ("mx", "my", "mz0"), start=perturbed_start("mf61_example.tir"))
    assert [s.name for s in r.stages] == ["mz0"]
    assert any("mx" in n and "no Mx" in n for n in r.notes)
    assert any("my" in n and "no My" in n for n in r.notes)


def test_fitted_model_matches_fy_measured_in_longitudinal_sweeps():
    data, sigma, _, r = _fit_all("mf61_example.tir", "mf61", 0)
    pure_x = MF_STAGES["fx0"].select(data.inputs) & (np.abs(data.inputs["kappa"]) > 0.0025)
    sub = data.select(pure_x)
    fy = model_output(r.values, "mf61", "Fy", sub)
    assert np.sqrt(np.mean((fy - sub.outputs["Fy"]) ** 2)) < 1.25 * sigma["Fy"]
    assert r.stage("mx").rmse < 1.15 * sigma["Mx"]


@pytest.mark.parametrize("name, version", [("mf61_example.tir", "mf61"), ("mf52_example.tir", "mf52")])
def test_exact_data_at_the_true_coefficients_is_a_fixed_point(name, version):
    data, _ = sweeps(name, noise=0.0)
    r = fit_tyre(data, version, "all", start=read_tir(_resolve(name)).values_si())
    assert [s.name for s in r.stages] == ALL_ORDER
    for s in r.stages:
        assert s.rmse_start < 1e-9 * (1.0 + np.ptp(data.outputs[s.channel])), (s.name, s.rmse_start)


def test_huber_loss_in_a_fit_resists_outliers():
    d = _fy0_data()
    fy = d.outputs["Fy"].copy()
    bad = np.arange(0, len(fy), 37)
    fy[bad] += 4000.0
    data = TyreData(dict(d.inputs), {"Fy": fy})
    true = _true_values("mf61_example.tir", "mf61")
    start = perturbed_start("mf61_example.tir")
    lin = fit_tyre(data, "mf61", "fy0", start=start)
    hub = fit_tyre(data, "mf61", "fy0", start=start, loss="huber")
    clean = np.ones(len(fy), bool)
    clean[bad] = False
    rms = {}
    for label, r in (("linear", lin), ("huber", hub)):
        y = model_output(r.values, "mf61", "Fy0", data)
        rms[label] = float(np.sqrt(np.mean((y - d.outputs["Fy"])[clean] ** 2)))
    assert rms["huber"] < 0.5 * rms["linear"], rms
    assert hub.values["PDY1"] == pytest.approx(true["PDY1"], rel=0.01)


def test_lm_and_ipopt_agree():
    data, _ = sweeps("mf61_example.tir", seed=5, channels=("Fy",))
    d = data.select(np.abs(data.inputs["kappa"]) < 1e-12)
    start = perturbed_start("mf61_example.tir")
    a = fit_tyre(d, "mf61", "fy0", start=start, solver="lm").stage("fy0")
    b = fit_tyre(d, "mf61", "fy0", start=start, solver="ipopt").stage("fy0")
    assert b.success and "Succeeded" in b.status
    assert a.fitted == b.fitted
    assert b.rmse == pytest.approx(a.rmse, rel=1e-6)
    assert b.rmse < 0.1 * b.rmse_start
    for k in a.fitted:
        assert abs(a.values[k] - b.values[k]) <= 1e-3 * a.ci[k] + 1e-12, k


def test_ipopt_respects_bounds_too():
    data, _ = sweeps("mf61_example.tir", seed=5, channels=("Fy",))
    d = data.select(np.abs(data.inputs["kappa"]) < 1e-12)
    true = _true_values("mf61_example.tir", "mf61")
    r = fit_tyre(d, "mf61", "fy0", start=perturbed_start("mf61_example.tir"), solver="ipopt",
                 bounds={"PDY1": (0.5, 0.95 * true["PDY1"])})
    # IPOPT relaxes bounds by its bound_relax_factor (1e-8) and the result is not clipped back
    assert r.values["PDY1"] <= 0.95 * true["PDY1"] * (1 + 1e-7)
    assert r.values["PDY1"] == pytest.approx(0.95 * true["PDY1"], rel=1e-6)


# ------------------------------------------------------------------------------------------
# fixed, held and bounded coefficients
# ------------------------------------------------------------------------------------------

def _fy0_data():
    data, _ = sweeps("mf61_example.tir", seed=6, channels=("Fy",))
    return data.select(np.abs(data.inputs["kappa"]) < 1e-12)


def test_fixed_quantities_never_change():
    start = perturbed_start("mf61_example.tir")
    fixed = {"FNOMIN": start["FNOMIN"] * 1.1, "LONGVL": 20.0}
    r = fit_tyre(_fy0_data(), "mf61", "fy0", start=start, fixed=fixed)
    assert r.values["FNOMIN"] == fixed["FNOMIN"] and r.values["LONGVL"] == 20.0
    assert r.values["UNLOADED_RADIUS"] == start["UNLOADED_RADIUS"] and r.values["NOMPRES"] == start["NOMPRES"]
    s = r.stage("fy0")
    assert not {"FNOMIN", "LONGVL", "UNLOADED_RADIUS", "NOMPRES"} & set(s.fitted + s.held)


def test_hold_keeps_coefficients():
    start = perturbed_start("mf61_example.tir")
    r = fit_tyre(_fy0_data(), "mf61", "fy0", start=start, hold=("PKY1", "PEY1"))
    s = r.stage("fy0")
    assert r.values["PKY1"] == start["PKY1"] and r.values["PEY1"] == start["PEY1"]
    assert "PKY1" not in s.fitted and "PKY1" not in s.held
    assert r.values["PDY1"] != start["PDY1"]


def test_bounds_are_respected():
    true = _true_values("mf61_example.tir", "mf61")
    start = perturbed_start("mf61_example.tir")
    hi = 0.9 * true["PKY1"]
    r = fit_tyre(_fy0_data(), "mf61", "fy0", start=start, bounds={"PKY1": (0.5 * true["PKY1"], hi)})
    assert r.values["PKY1"] <= hi
    assert r.values["PKY1"] == pytest.approx(hi, rel=1e-9)
    free = fit_tyre(_fy0_data(), "mf61", "fy0", start=start).stage("fy0")
    assert r.stage("fy0").rmse > free.rmse


def test_a_bounded_fit_is_as_good_as_holding_the_coefficient_on_its_bound():
    true = _true_values("mf61_example.tir", "mf61")
    start = perturbed_start("mf61_example.tir")
    hi = 0.9 * true["PKY1"]
    bounded = fit_tyre(_fy0_data(), "mf61", "fy0", start=start, bounds={"PKY1": (0.3 * true["PKY1"], hi)})
    assert bounded.values["PKY1"] == pytest.approx(hi, rel=1e-9)
    held = fit_tyre(_fy0_data(), "mf61", "fy0", start={**start, "PKY1": hi}, hold=("PKY1",))
    assert bounded.stage("fy0").rmse <= 1.01 * held.stage("fy0").rmse


def test_default_shape_factor_bounds():
    start = perturbed_start("mf61_example.tir")
    start["PCY1"] = 5.0      # outside the default [0.05, 3]: projected
    r = fit_tyre(_fy0_data(), "mf61", "fy0", start=start)
    assert 0.05 <= r.values["PCY1"] <= 3.0
    s = r.stage("fy0")
    assert "PCY1" in s.fitted and s.rmse < 0.1 * s.rmse_start


def test_summary_and_table():
    r = fit_tyre(_fy0_data(), "mf61", "fy0", start=perturbed_start("mf61_example.tir"))
    s = r.stage("fy0")
    text = r.summary()
    assert "mf61" in text and "fy0 Fy" in text and f"{s.rmse:.4g}" in text
    table = r.table().splitlines()
    assert table[0].startswith("| stage |") and len(table) == 3 and table[2].startswith("| fy0 | Fy |")
    assert len(s.groups) == 9 and sum(g["n"] for g in s.groups) == s.n_points
    assert all(g["rmse"] > 0 for g in s.groups)
    assert s.nrmse == pytest.approx(s.rmse / np.ptp(_fy0_data().outputs["Fy"]))
    with pytest.raises(KeyError):
        r.stage("fx0")


# ------------------------------------------------------------------------------------------
# bad input
# ------------------------------------------------------------------------------------------

def _one_line(exc) -> str:
    text = str(exc.value)
    assert "\n" not in text and text
    return text


def test_wrong_columns():
    with pytest.raises(CamberError) as e:
        TyreData({"Fz": [1.0], "kappa": [0.0]}, {"Fy": [1.0]}, source="rig.csv")
    assert "rig.csv" in _one_line(e) and "'alpha'" in str(e.value)
    with pytest.raises(CamberError) as e:
        TyreData({"Fz": [1.0], "kappa": [0.0], "alpha": [0.0], "slip": [1.0]}, {"Fq": [1.0]}, source="rig.csv")
    assert "slip" in _one_line(e) and "Fq" in str(e.value)
    with pytest.raises(CamberError) as e:
        TyreData({"Fz": [1.0, 2.0], "kappa": [0.0, 0.0], "alpha": [0.0, 0.1]}, {"Fy": [1.0]})
    assert "'Fy' has 1 values" in _one_line(e)


@pytest.mark.parametrize("kwargs, needle", [
    ({"model": "mf99"}, "mf99"),
    ({"mode": "fz0"}, "fz0"),
    ({"solver": "newton"}, "newton"),
    ({"loss": "cauchy"}, "cauchy"),
    ({"hessian": "bfgs"}, "bfgs"),
])
def test_unknown_names(kwargs, needle):
    args = {"model": "mf61", "mode": "fy0", **kwargs}
    with pytest.raises(CamberError) as e:
        fit_tyre(_fy0_data(), args.pop("model"), args.pop("mode"), start=perturbed_start("mf61_example.tir"),
                 **args)
    assert needle in _one_line(e)


def test_missing_fixed_quantities_and_start():
    start = perturbed_start("mf61_example.tir")
    for k in ("FNOMIN", "LONGVL"):
        start.pop(k)
    with pytest.raises(CamberError) as e:
        fit_tyre(_fy0_data(), "mf61", "fy0", start=start)
    assert "FNOMIN" in _one_line(e) and "LONGVL" in str(e.value) and "fixed=" in str(e.value)
    r = fit_tyre(_fy0_data(), "mf61", "fy0", start=start,
                 fixed={"FNOMIN": 6752.0, "LONGVL": 16.6})
    assert r.values["FNOMIN"] == 6752.0
    with pytest.raises(CamberError) as e:
        fit_tyre(_fy0_data(), "mf61", "fy0", start=None)
    assert "start values" in _one_line(e)


def test_no_points():
    d = _fy0_data()
    with pytest.raises(CamberError) as e:
        fit_tyre(d.select(np.zeros(len(d), bool)), "mf61", "fy0", start=perturbed_start("mf61_example.tir"))
    assert "no data points" in _one_line(e)


@pytest.mark.parametrize("outputs, reason", [("none", "no Fy measured"), ("all-nan", "only 0 pure lateral points")])
def test_nothing_to_fit_raises(tmp_path, outputs, reason):
    from camber.fitting import fit

    d = _fy0_data()
    data = TyreData(dict(d.inputs), {} if outputs == "none" else {"Fy": np.full(len(d), np.nan)}, source="rig.csv")
    with pytest.raises(CamberError) as e:
        fit_tyre(data, "mf61", "fy0", start=perturbed_start("mf61_example.tir"))
    msg = _one_line(e)
    assert "rig.csv" in msg and "nothing to fit" in msg and reason in msg
    out = tmp_path / "f.tir"
    with pytest.raises(CamberError, match="nothing to fit"):
        fit(data, "mf61", "fy0", start="mf61_example.tir", out=out)
    assert not out.exists()


def test_nan_rows_are_left_out_of_a_stage():
    d = _fy0_data()
    fy = d.outputs["Fy"].copy()
    fy[::10] = np.nan
    data = TyreData(dict(d.inputs), {"Fy": fy})
    s = fit_tyre(data, "mf61", "fy0", start=perturbed_start("mf61_example.tir")).stage("fy0")
    assert s.n_points == int(np.isfinite(fy).sum()) and np.isfinite(s.rmse)


# ------------------------------------------------------------------------------------------
# camber.fitting.fit: the fitted .tir
# ------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def fy0_small():
    data, _ = sweeps("mf61_example.tir", seed=7, channels=("Fy",))
    sel = (np.abs(data.inputs["kappa"]) < 1e-12) & (np.abs(data.inputs["alpha"]) <= np.radians(10.5))
    return data.select(sel)


def test_fitted_tir_reads_back_identically(tmp_path, fy0_small):
    from camber.fitting import fit

    out = tmp_path / "fitted.tir"
    r = fit(fy0_small, "mf61", "fy0", start="mf61_example.tir", out=out)
    template_text = _resolve("mf61_example.tir").read_text()
    back = read_tir(out)
    values = back.values_si()
    assert set(r.values) <= set(values)
    bad = {k: (v, values[k]) for k, v in r.values.items() if values[k] != v}
    assert not bad
    assert back["FITTYP"] == 61 and back.version == "mf61"
    template = read_tir(_resolve("mf61_example.tir"))
    assert set(template.keys()) <= set(back.keys())
    assert "NEVER MODIFY THIS PARAMETER" in out.read_text()
    # every comment line of the template is kept
    comments = [ln for ln in template_text.splitlines() if ln.lstrip().startswith(("$", "!"))]
    text = out.read_text()
    assert all(c in text for c in comments)
    # fitted values changed, others did not
    assert values["PDY1"] != template["PDY1"] and values["QSX1"] == template["QSX1"]


def test_fitted_tir_of_mf52_has_its_fittyp(tmp_path):
    from camber.fitting import fit

    data, _ = sweeps("mf52_example.tir", seed=8, channels=("Fy",))
    data = data.select(np.abs(data.inputs["kappa"]) < 1e-12)
    out = tmp_path / "f52.tir"
    r = fit(data, "mf52", "fy0", start="mf52_example.tir", out=out)
    back = read_tir(out)
    assert back["FITTYP"] == 6 and back.version == "mf52"
    assert all(back.values_si()[k] == v for k, v in r.values.items())


def test_refuses_to_overwrite_without_force(tmp_path, fy0_small):
    from camber.fitting import fit

    out = tmp_path / "f.tir"
    out.write_text("keep me")
    with pytest.raises(CamberError) as e:
        fit(fy0_small, "mf61", "fy0", start="mf61_example.tir", out=out)
    assert "exists" in _one_line(e) and "force" in str(e.value)
    assert out.read_text() == "keep me"
    fit(fy0_small, "mf61", "fy0", start="mf61_example.tir", out=out, force=True)
    assert read_tir(out)["FITTYP"] == 61


def test_wrong_suffix_and_unknown_model(tmp_path, fy0_small):
    from camber.fitting import fit

    with pytest.raises(CamberError) as e:
        fit(fy0_small, "mf61", "fy0", start="mf61_example.tir", out=tmp_path / "f.toml")
    assert ".tir" in _one_line(e)
    with pytest.raises(CamberError) as e:
        fit(fy0_small, "mf7", "fy0", start="mf61_example.tir", out=tmp_path / "f.tir")
    assert "mf7" in _one_line(e) and "mf61" in str(e.value)
    assert not (tmp_path / "f.tir").exists()


def test_defaults_need_the_fixed_quantities(tmp_path, fy0_small):
    from camber.fitting import fit

    with pytest.raises(CamberError) as e:
        fit(fy0_small, "mf61", "fy0", out=tmp_path / "f.tir", fixed={"FNOMIN": 6752.0})
    msg = _one_line(e)
    assert "UNLOADED_RADIUS" in msg and "LONGVL" in msg and "NOMPRES" in msg and "FNOMIN" not in msg
    assert not (tmp_path / "f.tir").exists()


def test_tir_written_even_if_the_report_fails(tmp_path, monkeypatch, fy0_small):
    import camber.fit_report
    from camber.fitting import fit

    def broken(*args, **kwargs):
        raise RuntimeError("plotting broke")

    monkeypatch.setattr(camber.fit_report, "write_report", broken)
    out = tmp_path / "f.tir"
    with pytest.raises(RuntimeError, match="plotting broke"):
        fit(fy0_small, "mf61", "fy0", start="mf61_example.tir", out=out, report=tmp_path / "rep")
    assert out.exists() and read_tir(out)["FITTYP"] == 61
    assert not (tmp_path / "rep" / "report.md").exists()


def test_report_files(tmp_path, fy0_small):
    from camber.fitting import fit

    r = fit(fy0_small, "mf61", "fy0", start="mf61_example.tir", out=tmp_path / "f.tir", report=tmp_path / "rep")
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "| fy0 | Fy |" in md and "fit_fy0.png" in md and "f.tir" in md
    assert "PDY1" in md and "Not determined by these data" in md and "PPY1" in md
    png = (tmp_path / "rep" / "fit_fy0.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    with pytest.raises(CamberError, match="report.md: exists"):
        fit(fy0_small, "mf61", "fy0", start="mf61_example.tir", out=tmp_path / "g.tir", report=tmp_path / "rep")
    assert r.stage("fy0").rmse > 0
