"""Compiled models and simulation: agreement with the symbolic model, conservation laws,
convergence orders, Maalej's (1988) Euler stability results (digest maalej1988_part2.md §2.4-2.6),
the input/initial-state/parameter interface, CSV output, the compile cache and the bench case.
"""

from __future__ import annotations

import csv

import numpy as np
import pytest
import sympy as sp
from scipy.linalg import expm

from camber.codegen import road
from camber.codegen.cache import cache_dir, cached, compiled_for
from camber.codegen.compiled import CompiledModel, compile_model
from camber.codegen.simulate import simulate
from camber.symbolic.errors import CamberError
from camber.symbolic.vehicles import build

RNG = np.random.default_rng(5021)
METHODS = ("lagrange", "newton-euler")


@pytest.fixture(scope="module")
def models():
    out = {}
    for name in ("quarter_car", "half_car"):
        for method in METHODS:
            model = build(name, method=method)
            out[name, method] = (model, compile_model(model))
    return out


@pytest.fixture(scope="module")
def qc(models):
    return models["quarter_car", "lagrange"]


@pytest.fixture(scope="module")
def hc(models):
    return models["half_car", "lagrange"]


ROAD_OF = {"z_r": "z_u", "z_rf": "z_uf", "z_rr": "z_ur"}


def random_point(model, contact=True):
    names = model.state_names
    x = RNG.uniform(-0.2, 0.2, len(names))
    speeds = [i for i, n in enumerate(names) if "dot" in n]
    x[speeds] = RNG.uniform(-2, 2, len(speeds))
    w = np.array([x[names.index(ROAD_OF[n])] + (1 if contact else -1) * RNG.uniform(1e-3, 0.05)
                  if n in ROAD_OF else RNG.uniform(-500, 500) for n in model.input_names])
    p = model.parameter_values() * RNG.uniform(0.5, 1.5, len(model.parameter_names))
    return x, w, p


def assert_close(actual, expected, rtol):
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    assert actual.shape == expected.shape
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * max(np.max(np.abs(expected)), 1e-300))


def deviation(result, x_ref, names):
    return np.column_stack([result[n] for n in names]) - np.asarray(x_ref)[None, :]


# --------------------------------------------------------------------------------------------
# compiled functions vs the symbolic model
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["quarter_car", "half_car"])
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("contact", [True, False])
def test_compiled_rhs_equals_symbolic_solve(models, name, method, contact):
    model, cm = models[name, method]
    args = model.states + model.inputs + model.parameter_symbols
    sym = sp.lambdify(args, [model.mass_matrix, model.forcing, model.kinematics], modules="numpy")
    for _ in range(5):
        x, w, p = random_point(model, contact)
        M, f, qd = (np.asarray(v, float) for v in sym(*x, *w, *p))
        expected = np.concatenate([qd.ravel(), np.linalg.solve(M, f.ravel())])
        assert_close(cm.evaluate("rhs", x, w, p), expected, rtol=1e-12)


@pytest.mark.parametrize("name", ["quarter_car", "half_car"])
@pytest.mark.parametrize("method", METHODS)
def test_compiled_linearize_equals_model_linearize(models, name, method):
    model, cm = models[name, method]
    for _ in range(4):
        x, w, p = random_point(model, contact=True)
        A1, B1 = cm.linearize(x, w, p)
        A2, B2 = model.linearize(x, w, p)
        assert_close(A1, A2, rtol=1e-10)
        assert_close(B1, B2, rtol=1e-10)


@pytest.mark.parametrize("name", ["quarter_car", "half_car"])
def test_compiled_static_equilibrium_equals_model(models, name):
    model, cm = models[name, "lagrange"]
    p = model.parameter_values() * RNG.uniform(0.8, 1.2, len(model.parameter_names))
    x1, x2 = cm.static_equilibrium(p=p), model.static_equilibrium(params=p)
    assert_close(x1, x2, rtol=1e-10)
    assert np.max(np.abs(cm.evaluate("rhs", x1, None, p))) < 1e-9


# --------------------------------------------------------------------------------------------
# energy conservation and order of accuracy (dampers off)
# --------------------------------------------------------------------------------------------

def qc_energy(P, r):
    zs, zu, vs, vu, zr = r["z_s"], r["z_u"], r["zdot_s"], r["zdot_u"], r["z_r"]
    return (P["m_s"] * vs**2 / 2 + P["m_u"] * vu**2 / 2 + P["k_s"] * (zu - zs) ** 2 / 2
            + P["k_t"] * np.maximum(zr - zu, 0) ** 2 / 2 + P["g"] * (P["m_s"] * zs + P["m_u"] * zu))


def hc_energy(P, r):
    z, th, zf, zr = r["z"], r["theta"], r["z_uf"], r["z_ur"]
    df = zf - (z - P["a"] * np.sin(th))
    dr = zr - (z + P["b"] * np.sin(th))
    return (P["m"] * r["zdot"] ** 2 / 2 + P["I_y"] * r["thetadot"] ** 2 / 2 + P["m_uf"] * r["zdot_uf"] ** 2 / 2
            + P["m_ur"] * r["zdot_ur"] ** 2 / 2 + P["k_sf"] * df**2 / 2 + P["k_sr"] * dr**2 / 2
            + P["k_tf"] * np.maximum(r["z_rf"] - zf, 0) ** 2 / 2 + P["k_tr"] * np.maximum(r["z_rr"] - zr, 0) ** 2 / 2
            + P["g"] * (P["m"] * z + P["m_uf"] * zf + P["m_ur"] * zr))


ENERGY_CASES = {
    "quarter_car": ({"c_s": 0.0}, [0.02, 0, 0, 0], qc_energy, "tyre_load"),
    "half_car": ({"c_sf": 0.0, "c_sr": 0.0}, [0.02, 0.02, 0, 0, 0, 0, 0, 0], hc_energy, "rear_tyre_load"),
}


@pytest.mark.parametrize("name", ["quarter_car", "half_car"])
def test_energy_is_conserved_without_dampers(models, name):
    """RK4 conserves the total energy up to its truncation error, which falls at least as h^4.

    The drift is measured relative to the oscillation energy E(0) - E(equilibrium), which does
    not depend on the (arbitrary) datum of the gravity potential.  For these nearly linear
    oscillators RK4's energy error per unit time is O(h^5), so halving h gives ~32x; a 4th-order
    method must give at least 16x.
    """
    model, cm = models[name, "lagrange"]
    overrides, displaced, energy, load = ENERGY_CASES[name]
    P = dict(zip(model.parameter_names, model.parameter_values(overrides)))
    x_eq = cm.static_equilibrium(p=overrides)
    at_rest = {n: np.array([v]) for n, v in zip(cm.state_names, x_eq)}
    at_rest.update({n: np.zeros(1) for n in cm.input_names})
    drifts, total = [], []
    for h in (1e-3, 5e-4):
        t = np.arange(int(round(2.0 / h)) + 1) * h
        r = simulate(cm, t, x0=x_eq + np.array(displaced), params=overrides)
        assert np.min(r[load]) > 0                       # tyres stay on the road: no contact kinks
        E = energy(P, r)
        E_osc = E[0] - energy(P, at_rest)[0]
        assert E_osc > 1.0                               # a real oscillation [J]
        drifts.append(np.max(np.abs(E - E[0])) / E_osc)
        total.append(np.max(np.abs(E - E[0])) / abs(E[0]))
    assert total[0] < 1e-7              # relative to the total energy (datum: free spring lengths, z = 0)
    assert drifts[0] < 1e-6
    assert drifts[1] < 1e-7
    assert drifts[0] / drifts[1] > 16


def test_rk4_global_error_is_fourth_order(qc):
    """Against the exact solution x_eq + expm(A t)(x0 - x_eq) of the (linear, in-contact) quarter car."""
    model, cm = qc
    overrides = {"c_s": 0.0}
    x_eq = cm.static_equilibrium(p=overrides)
    A, _ = cm.linearize(x_eq, p=overrides)
    x0 = x_eq + np.array([0.02, 0.0, 0.0, 0.1])
    errors = []
    for h in (2e-3, 1e-3, 5e-4):
        t = np.arange(int(round(1.0 / h)) + 1) * h
        r = simulate(cm, t, x0=x0, params=overrides)
        exact = x_eq + (expm(A * t[-1]) @ (x0 - x_eq))
        errors.append(np.max(np.abs(deviation(r, exact, cm.state_names)[-1] / (np.abs(x0 - x_eq).max()))))
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert all(13 < q < 19 for q in ratios), ratios
    assert errors[-1] < 1e-5


# --------------------------------------------------------------------------------------------
# bump road: RK4, CVODES and semi-implicit Euler
# --------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def bump_runs(qc, hc):
    bump = road.bump(height=0.03, length=2.0, start=2.0)
    speed = 10.0
    t = np.arange(2001) * 1e-3
    out = {}
    for name, (model, cm) in (("quarter_car", qc), ("half_car", hc)):
        if name == "quarter_car":
            inputs = {"z_r": bump.at_speed(speed)(t)}
        else:
            L = float(model.parameter_values()[model.parameter_names.index("a")]
                      + model.parameter_values()[model.parameter_names.index("b")])
            inputs = {"z_rf": bump.at_speed(speed)(t), "z_rr": bump.at_speed(speed, offset=-L)(t)}
        runs = {"cvodes": simulate(cm, t, inputs=inputs, method="cvodes"),
                "rk4": simulate(cm, t, inputs=inputs, method="rk4")}
        for k in (1, 2, 4):
            runs["semi", k] = simulate(cm, t, inputs=inputs, method="semi-implicit", substeps=k)
        out[name] = (cm, runs)
    return out


@pytest.mark.parametrize("name", ["quarter_car", "half_car"])
def test_rk4_and_cvodes_agree_on_bump(bump_runs, name):
    cm, runs = bump_runs[name]
    ref, rk4 = runs["cvodes"], runs["rk4"]
    names = cm.state_names[: cm.n_coordinates]
    dev = deviation(ref, [ref[n][0] for n in names], names)
    peak = np.max(np.abs(dev), axis=0)
    assert np.all(peak > 1e-3 * np.array([1 if "theta" not in n else 1e-2 for n in names]))  # a real response
    assert np.max(np.abs(rk4[names[0]] - ref[names[0]]) / peak[0]) < 1e-6
    for i, n in enumerate(names):
        assert np.max(np.abs(rk4[n] - ref[n])) < 1e-6 * peak[i], n
    for n in cm.input_names:
        np.testing.assert_array_equal(rk4[n], ref[n])
    loads = [n for n in cm.output_names if n.endswith("tyre_load")]
    assert all(np.min(ref[n]) > 0 for n in loads)            # no lift-off in this case


@pytest.mark.parametrize("name", ["quarter_car", "half_car"])
def test_semi_implicit_converges_at_first_order(bump_runs, name):
    cm, runs = bump_runs[name]
    ref = runs["cvodes"]
    names = cm.state_names
    scale = np.max(np.abs(deviation(ref, [ref[n][0] for n in names], names)), axis=0)
    err = [np.max(np.abs(deviation(runs["semi", k], np.zeros(len(names)), names)
                         - deviation(ref, np.zeros(len(names)), names)) / scale) for k in (1, 2, 4)]
    assert err[0] < 0.05
    for coarse, fine in zip(err, err[1:]):
        assert 1.8 < coarse / fine < 2.2


# --------------------------------------------------------------------------------------------
# Maalej (1988) §5.3.5: stability of explicit and linearly implicit Euler
# --------------------------------------------------------------------------------------------

def one_step_matrix(cm, method, h, x_eq, params, eps=1e-3):
    """The one-step map of ``method`` about x_eq, column by column, through simulate()."""
    n = cm.n_states
    Phi = np.zeros((n, n))
    for j in range(n):
        x0 = x_eq.copy()
        x0[j] += eps
        r = simulate(cm, np.array([0.0, h]), x0=x0, params=params, method=method)
        Phi[:, j] = (np.array([r[s][1] for s in cm.state_names]) - x_eq) / eps
    return Phi


@pytest.fixture(scope="module")
def light(qc):
    """Lightly damped quarter car, linearised at static equilibrium (tyre in contact: linear)."""
    model, cm = qc
    params = {"c_s": 800.0}
    x_eq = cm.static_equilibrium(p=params)
    A, _ = cm.linearize(x_eq, p=params)
    lam = np.linalg.eigvals(A)
    omega, zeta = np.abs(lam), -lam.real / np.abs(lam)
    assert np.all(zeta < 0.2)                             # lightly damped, both modes
    return cm, params, x_eq, A, lam, omega, zeta


@pytest.mark.parametrize("h", [1e-3, 5e-3, 0.05, 0.5])
def test_semi_implicit_step_is_backward_euler_on_a_linear_model(light, h):
    cm, params, x_eq, A, lam, omega, zeta = light
    n = cm.n_states
    Phi = one_step_matrix(cm, "semi-implicit", h, x_eq, params)
    assert_close(Phi, np.linalg.inv(np.eye(n) - h * A), rtol=1e-10)
    # Eq. 5.25: |lambda| = 1 / (1 + 2 h zeta w + h^2 w^2)^(1/2) < 1 for every h > 0
    mod = np.sort(np.abs(np.linalg.eigvals(Phi)))
    assert_close(mod, np.sort(1 / np.sqrt(1 + 2 * h * zeta * omega + h**2 * omega**2)), rtol=1e-9)
    assert np.all(mod < 1)


@pytest.mark.parametrize("method, poly", [("euler", [1, 1]), ("rk4", [1, 1, 1 / 2, 1 / 6, 1 / 24])])
def test_explicit_step_matrices(light, method, poly):
    cm, params, x_eq, A, lam, omega, zeta = light
    h = 2e-3
    Phi = one_step_matrix(cm, method, h, x_eq, params)
    expected = sum(c * np.linalg.matrix_power(h * A, k) for k, c in enumerate(poly))
    assert_close(Phi, expected, rtol=1e-10)
    if method == "euler":   # Eq. 5.20: |lambda|^2 = (1 - h zeta w)^2 + (1 - zeta^2) h^2 w^2
        mod = np.sort(np.abs(np.linalg.eigvals(Phi)))
        ref = np.sqrt((1 - h * zeta * omega) ** 2 + (1 - zeta**2) * h**2 * omega**2)
        assert_close(mod, np.sort(ref), rtol=1e-9)


def test_explicit_euler_stability_limit(light):
    """Eq. 5.21: forward Euler is stable iff h < 2 zeta / omega (for every mode); beyond it the
    wheel-hop mode grows by |lambda| of Eq. 5.20 per step."""
    cm, params, x_eq, A, lam, omega, zeta = light
    h_c = np.min(2 * zeta / omega)
    assert 1e-3 < h_c < 5e-3                               # set by the wheel-hop mode
    x0 = x_eq.copy()
    x0[1] += 1e-5                                         # small: the tyre must stay in contact
    rho = lambda h: np.max(np.sqrt((1 - h * zeta * omega) ** 2 + (1 - zeta**2) * (h * omega) ** 2))  # noqa: E731
    assert rho(0.9 * h_c) < 1 < rho(1.1 * h_c)
    n = int(np.log(300) / np.log(rho(1.1 * h_c)))          # steps for a predicted 300x growth
    size = {}
    for factor in (0.9, 1.1):
        t = np.arange(n + 1) * factor * h_c
        r = simulate(cm, t, x0=x0, params=params, method="euler", check=False)   # 1.1 h_c is refused otherwise
        assert np.min(r["tyre_load"]) > 0
        dev = np.abs(deviation(r, x_eq[:2], cm.state_names[:2]))
        size[factor] = np.max(dev[-50:]) / 1e-5
    assert size[0.9] < 0.05
    assert 100 < size[1.1] < 1000


def test_semi_implicit_is_bounded_for_large_steps(light):
    """Eq. 5.25: no step-size limit; at h = 25 h_c the response still decays to equilibrium."""
    cm, params, x_eq, A, lam, omega, zeta = light
    h = 25 * np.min(2 * zeta / omega)
    x0 = x_eq.copy()
    x0[0] += 0.01
    t = np.arange(int(10.0 / h) + 1) * h
    r = simulate(cm, t, x0=x0, params=params, method="semi-implicit")
    dev = np.abs(deviation(r, x_eq, cm.state_names))
    assert np.max(dev[:, :2]) <= 0.0101
    assert np.max(dev[-5:, :2]) < 1e-3 * 0.01
    # forward Euler at the same step grows without bound ...
    r = simulate(cm, t[:60], x0=x0, params=params, method="euler", check=False)
    assert np.max(np.abs(r["z_u"] - x_eq[1])) > 1e6
    # ... until it overflows, which simulate() reports; with the check on it refuses the step up front
    t = np.arange(2000) * h
    with pytest.raises(CamberError, match="'euler' diverged.*semi-implicit"):
        simulate(cm, t, x0=x0, params=params, method="euler", check=False)
    with pytest.raises(CamberError, match="'euler' would diverge.*semi-implicit"):
        simulate(cm, t, x0=x0, params=params, method="euler")


# --------------------------------------------------------------------------------------------
# the simulate() interface
# --------------------------------------------------------------------------------------------

def test_array_and_callable_inputs_agree(qc):
    _, cm = qc
    t = np.linspace(0.0, 1.0, 201)
    knots_t, knots_z = [0.0, 0.2, 0.35, 0.6, 1.0], [0.0, 0.0, 0.02, -0.01, 0.0]
    ramp = lambda s: np.interp(s, knots_t, knots_z)                  # noqa: E731
    r_fun = simulate(cm, t, inputs={"z_r": ramp, "F_a": 150.0})
    r_arr = simulate(cm, t, inputs={"z_r": ramp(t), "F_a": np.full(t.size, 150.0)})
    for n in r_fun.names:
        np.testing.assert_allclose(r_arr[n], r_fun[n], rtol=1e-12, atol=1e-12 * np.max(np.abs(r_fun[n])))
    assert np.max(np.abs(r_fun["z_s"] - r_fun["z_s"][0])) > 1e-3     # the ramp moved the car
    np.testing.assert_array_equal(r_fun["z_r"], ramp(t))
    np.testing.assert_array_equal(r_fun["F_a"], np.full(t.size, 150.0))


def test_constant_inputs_in_every_form(qc):
    _, cm = qc
    t = np.linspace(0.0, 0.5, 51)
    forms = [150.0, lambda s: 150.0, lambda s: np.full_like(s, 150.0), np.full(t.size, 150.0)]
    runs = [simulate(cm, t, inputs={"F_a": f}, x0={"z_s": -0.13}) for f in forms]
    for r in runs[1:]:
        for n in r.names:
            np.testing.assert_allclose(r[n], runs[0][n], rtol=1e-14, atol=1e-16)
    # missing inputs are zero
    r0 = simulate(cm, t, x0={"z_s": -0.13})
    r1 = simulate(cm, t, inputs={"z_r": 0.0, "F_a": 0.0}, x0={"z_s": -0.13})
    np.testing.assert_array_equal(r0["z_s"], r1["z_s"])
    assert not np.allclose(r0["z_u"], runs[0]["z_u"])


def test_initial_state_forms(qc):
    _, cm = qc
    t = np.linspace(0.0, 0.1, 11)
    x_eq = cm.static_equilibrium()
    r = simulate(cm, t)
    np.testing.assert_allclose([r[n][0] for n in cm.state_names], x_eq, rtol=0, atol=0)
    for n in cm.state_names:                              # at rest stays at rest
        np.testing.assert_allclose(r[n], x_eq[cm.state_names.index(n)], atol=1e-12)
    r = simulate(cm, t, x0={"zdot_s": 0.5})
    assert [r[n][0] for n in cm.state_names] == [x_eq[0], x_eq[1], 0.5, 0.0]
    r = simulate(cm, t, x0=x_eq + [0.01, 0, 0, 0])
    assert r["z_s"][0] == x_eq[0] + 0.01


def test_interface_errors(qc):
    _, cm = qc
    t = np.linspace(0.0, 0.1, 11)
    with pytest.raises(CamberError, match=r"unknown input .*'z_road'; valid: z_r, F_a"):
        simulate(cm, t, inputs={"z_road": 0.0})
    with pytest.raises(CamberError, match=r"unknown state .*'z_b'; valid: z_s, z_u, zdot_s, zdot_u"):
        simulate(cm, t, x0={"z_b": 0.0})
    with pytest.raises(CamberError, match=r"unknown parameter .*'k_x'; valid: m_s, m_u, k_s, c_s, k_t, g"):
        simulate(cm, t, params={"k_x": 1.0})
    with pytest.raises(CamberError, match="uniform"):
        simulate(cm, np.array([0.0, 0.1, 0.25, 0.3]))
    with pytest.raises(CamberError, match="increasing"):
        simulate(cm, t[::-1])
    with pytest.raises(CamberError, match="increasing"):
        simulate(cm, [0.0])
    with pytest.raises(CamberError, match="input 'z_r': 5 samples for 11"):
        simulate(cm, t, inputs={"z_r": np.zeros(5)})
    with pytest.raises(CamberError, match="x0: expected 4 states"):
        simulate(cm, t, x0=[0.0, 0.0])
    with pytest.raises(CamberError, match="unknown integration method 'rk45'"):
        simulate(cm, t, method="rk45")
    with pytest.raises(CamberError, match="substeps"):
        simulate(cm, t, substeps=0)
    with pytest.raises(CamberError, match="non-finite"):
        simulate(cm, t, inputs={"z_r": lambda s: np.full_like(s, np.nan)})


def test_outputs_are_consistent_with_states(qc):
    model, cm = qc
    t = np.linspace(0.0, 0.5, 101)
    r = simulate(cm, t, inputs={"z_r": 0.01, "F_a": 50.0})
    P = dict(zip(cm.parameter_names, cm.defaults))
    np.testing.assert_allclose(r["tyre_load"], P["k_t"] * np.maximum(r["z_r"] - r["z_u"], 0), rtol=1e-12)
    np.testing.assert_allclose(r["suspension_deflection"], r["z_u"] - r["z_s"], rtol=1e-12, atol=1e-15)
    acc = np.array([cm.evaluate("rhs", [r[n][k] for n in cm.state_names], [0.01, 50.0])[2] for k in (0, 50, 100)])
    np.testing.assert_allclose(r["body_acceleration"][[0, 50, 100]], acc, rtol=1e-12, atol=1e-12)


def test_symbolic_model_is_accepted(qc):
    model, cm = qc
    t = np.linspace(0.0, 0.2, 21)
    a = simulate(model, t, inputs={"F_a": 100.0})
    b = simulate(cm, t, inputs={"F_a": 100.0})
    for n in b.names:
        np.testing.assert_allclose(a[n], b[n], rtol=1e-13, atol=1e-16)


# --------------------------------------------------------------------------------------------
# CSV output
# --------------------------------------------------------------------------------------------

def test_to_csv_round_trip_and_overwrite(qc, tmp_path):
    _, cm = qc
    t = np.linspace(0.0, 0.3, 31)
    r = simulate(cm, t, inputs={"z_r": lambda s: 0.01 * np.sin(20 * s)})
    path = tmp_path / "out.csv"
    r.to_csv(path)
    with open(path, newline="") as fh:
        header = next(csv.reader(fh))
    assert header == ["t"] + r.names
    assert set(cm.state_names + cm.input_names + cm.output_names) == set(r.names)
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(data, np.column_stack([r.t] + [r[n] for n in r.names]))
    before = path.read_bytes()
    r2 = simulate(cm, t, inputs={"F_a": 300.0})
    with pytest.raises(CamberError, match="exists"):
        r2.to_csv(path)
    assert path.read_bytes() == before
    r2.to_csv(path, force=True)
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(data[:, header.index("F_a")], 300.0)
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]       # no temporary files left


# --------------------------------------------------------------------------------------------
# compile cache
# --------------------------------------------------------------------------------------------

def test_compiled_for_loads_from_disk_the_second_time(qc, tmp_path, monkeypatch):
    model, _ = qc
    monkeypatch.setenv("CAMBER_CACHE_DIR", str(tmp_path / "cache"))
    assert cache_dir() == tmp_path / "cache"
    first = compiled_for(model)
    entries = list((tmp_path / "cache" / "expr").glob("*/meta.json"))
    assert len(entries) == 1
    assert {p.name for p in entries[0].parent.iterdir()} >= {"rhs.casadi", "jac_x.casadi", "meta.json"}

    def must_not_build():
        raise AssertionError("cache miss: the model was compiled again")

    loaded, hit = cached("expr", model.fingerprint(), must_not_build)
    assert hit is True
    assert isinstance(loaded, CompiledModel)
    assert loaded.state_names == first.state_names and loaded.parameter_names == first.parameter_names
    np.testing.assert_array_equal(loaded.defaults, first.defaults)
    second = compiled_for(model)
    for _ in range(4):
        x, w, p = random_point(model)
        np.testing.assert_array_equal(loaded.evaluate("rhs", x, w, p), first.evaluate("rhs", x, w, p))
        np.testing.assert_array_equal(second.evaluate("jac_x", x, w, p), first.evaluate("jac_x", x, w, p))
    assert len(list((tmp_path / "cache" / "expr").glob("*/meta.json"))) == 1


def test_cached_builds_once_and_rebuilds_corrupt_entries(qc, tmp_path, monkeypatch):
    model, cm = qc
    monkeypatch.setenv("CAMBER_CACHE_DIR", str(tmp_path))
    calls = []

    def build_it():
        calls.append(1)
        return cm

    assert cached("test", "key-1", build_it)[1] is False
    assert cached("test", "key-1", build_it)[1] is True
    assert cached("test", "key-2", build_it)[1] is False
    assert len(calls) == 2
    for meta in tmp_path.glob("test/*/meta.json"):
        meta.write_text("{ not json")
    again, hit = cached("test", "key-1", build_it)
    assert hit is False and len(calls) == 3
    assert cached("test", "key-1", build_it)[1] is True
    x, w, p = random_point(model)
    np.testing.assert_array_equal(again.evaluate("rhs", x, w, p), cm.evaluate("rhs", x, w, p))


# --------------------------------------------------------------------------------------------
# test bench: actuator force on the wheel
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("F_a", [-800.0, 500.0, 1500.0])
def test_constant_actuator_force_shifts_equilibrium_by_force_over_tyre_rate(qc, F_a):
    model, cm = qc
    k_t = cm.defaults[cm.parameter_names.index("k_t")]
    x0 = cm.static_equilibrium()
    for x1 in (cm.static_equilibrium(u=[0.0, F_a]), model.static_equilibrium(inputs=[0.0, F_a])):
        shift = x1 - x0
        assert shift[1] == pytest.approx(F_a / k_t, rel=1e-9)     # wheel
        assert shift[0] == pytest.approx(F_a / k_t, rel=1e-9)     # body rides on an unchanged spring
        assert np.all(shift[2:] == 0)


def test_bench_step_settles_at_the_new_equilibrium(qc):
    _, cm = qc
    F = 600.0
    k_t = cm.defaults[cm.parameter_names.index("k_t")]
    t = np.linspace(0.0, 6.0, 3001)
    r = simulate(cm, t, inputs={"F_a": road.bench_force(amplitude=F, kind="step", start=0.5)})
    x0 = cm.static_equilibrium()
    np.testing.assert_array_equal(r["F_a"][t < 0.5], 0.0)
    np.testing.assert_array_equal(r["F_a"][t >= 0.5], F)
    assert r["z_u"][-1] - x0[1] == pytest.approx(F / k_t, rel=1e-6)
    assert r["z_s"][-1] - x0[0] == pytest.approx(F / k_t, rel=1e-6)
    # the tyre load falls by the actuator force once settled
    P = dict(zip(cm.parameter_names, cm.defaults))
    assert r["tyre_load"][-1] == pytest.approx((P["m_s"] + P["m_u"]) * P["g"] - F, rel=1e-6)


def test_model_static_equilibrium_reports_lift_off(qc):
    """An upward actuator force above the car's weight lifts the wheel: there is no equilibrium."""
    model, _ = qc
    weight = 362.0 * 9.80665
    with pytest.raises(CamberError, match="static equilibrium did not converge"):
        model.static_equilibrium(inputs=[0.0, 1.4 * weight])


def test_compiled_static_equilibrium_reports_lift_off(qc):
    _, cm = qc
    weight = 362.0 * 9.80665
    with pytest.raises(CamberError, match="static equilibrium"):
        x = cm.static_equilibrium(u=[0.0, 1.4 * weight])
        # (reached only if the check is missing) the returned state is not at rest:
        assert np.max(np.abs(cm.evaluate("rhs", x, [0.0, 1.4 * weight]))) < 1e-9


def test_simulate_rejects_unphysical_parameter_overrides(qc):
    _, cm = qc
    t = np.linspace(0.0, 0.1, 11)
    with pytest.raises(CamberError, match="'m_s' must be positive"):
        simulate(cm, t, params={"m_s": -320.0})
    with pytest.raises(CamberError, match="'c_s'"):
        simulate(cm, t, params={"c_s": -1.0})
    with pytest.raises(CamberError, match="'k_t'.*finite"):
        simulate(cm, t, params={"k_t": float("nan")})


# --------------------------------------------------------------------------------------------
# result access and plotting
# --------------------------------------------------------------------------------------------

def test_result_access_and_plot(qc):
    _, cm = qc
    t = np.linspace(0.0, 0.2, 21)
    r = simulate(cm, t, inputs={"F_a": 100.0})
    assert r["t"] is r.t and r["time"] is r.t
    assert r.groups == {"states": cm.state_names, "inputs": cm.input_names, "outputs": cm.output_names}
    assert r.units["z_s"] == "m" and r.units["tyre_load"] == "N"
    with pytest.raises(CamberError, match="unknown signal .*'z_x'; valid: z_s, z_u"):
        r["z_x"]
    fig = r.plot()
    units = {cm.units[n] for n in cm.state_names + cm.output_names}
    assert len(fig.axes) == len(units)
    assert sum(len(ax.lines) for ax in fig.axes) == len(cm.state_names + cm.output_names)
    with pytest.raises(CamberError, match="unknown signal"):
        r.plot(["nope"])
    import matplotlib.pyplot as plt
    plt.close(fig)


def test_simulation_hook_routes_calls_in_its_context_only(qc):
    """simulation_hook: the hook sees simulate's arguments and the plain run; the run it calls is not
    hooked again; hooks nest; another thread (another context) is not hooked."""
    import threading

    from camber.codegen.simulate import simulation_hook

    cm = qc[1]
    t = np.linspace(0.0, 0.2, 21)
    plain = simulate(cm, t, {"z_r": 0.01})
    seen = []

    def hook(run, *args, **kwargs):
        seen.append((args[0].name, len(args[1]), sorted(kwargs)))
        return run(*args, **kwargs)

    def other(run, *args, **kwargs):
        seen.append("inner")
        return "replaced"

    box = {}
    with simulation_hook(hook):
        res = simulate(cm, t, {"z_r": 0.01})
        with simulation_hook(other):
            assert simulate(cm, t) == "replaced"
        thread = threading.Thread(target=lambda: box.setdefault("r", simulate(cm, t, {"z_r": 0.01})))
        thread.start()
        thread.join()
    assert seen == [("quarter_car", 21, []), "inner"]
    for name in cm.state_names:
        np.testing.assert_array_equal(res[name], plain[name])
        np.testing.assert_array_equal(box["r"][name], plain[name])
    assert simulate.__name__ == "simulate" and "inputs" in str(__import__("inspect").signature(simulate))
    with pytest.raises(CamberError, match="callable"):
        with simulation_hook(42):
            pass
