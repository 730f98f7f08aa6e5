"""The fitter's solvers and hot path: the staged NumPy residual against CasADi's own evaluation,
its disk cache (SHA-256 checked), Levenberg-Marquardt against SciPy's least_squares with the same
exact Jacobian, Jacobian evaluations only at accepted points, IPOPT on the NumPy callbacks (least
squares and Huber), per-iteration progress, weights, and refusing what does not apply.

Data: pure lateral sweeps of mf61_example.tir (3 loads x 3 cambers x 41 slip angles) evaluated with
camber's full model, 1 % noise; the start perturbs ten coefficients by 10-25 %.  SI, ISO-W.
"""

from __future__ import annotations

import hashlib
import json
import re

import casadi as ca
import numpy as np
import pytest

from camber.io.tir import read_tir
from camber.ocp.fitting import TyreData, fit_tyre
from camber.ocp.fitting.emit import StagedResidual, load_staged, staged_source
from camber.ocp.fitting.fit import solve_least_squares
from camber.ocp.fitting.least_squares import IterationPrinter, levenberg_marquardt
from camber.codegen import cache
from camber.ocp.fitting.residuals import ModelResidual, _ident
from camber.symbolic.errors import CamberError
from camber.symbolic.tyres import magic_formula
from camber.tyres import _resolve, tyre

TIR = "mf61_example.tir"
FACTORS = {"PCY1": 1.1, "PDY1": 0.9, "PDY2": 1.2, "PKY1": 1.2, "PKY2": 0.85, "PKY4": 1.1, "PEY1": 1.25,
           "PEY2": 0.8, "PHY1": 1.2, "PVY1": 1.2}


@pytest.fixture(scope="module")
def truth() -> dict:
    return read_tir(_resolve(TIR)).values_si()


@pytest.fixture(scope="module")
def start(truth) -> dict:
    return {**truth, **{k: f * truth[k] for k, f in FACTORS.items()}}


@pytest.fixture(scope="module")
def lateral(truth) -> TyreData:
    fz, g, a = np.meshgrid(truth["FNOMIN"] * np.array([0.5, 1.0, 1.5]), np.radians([-3.0, 0.0, 3.0]),
                           np.radians(np.linspace(-12, 12, 41)), indexing="ij")
    fz, g, a = fz.ravel(), g.ravel(), a.ravel()
    fy = tyre(TIR).forces(fz, 0.0, a, g, outputs=("Fy",))["Fy"]
    rng = np.random.default_rng(21)
    fy = fy + 0.01 * np.std(fy) * rng.standard_normal(fy.size)
    return TyreData({"Fz": fz, "kappa": np.zeros_like(fz), "alpha": a, "gamma": g}, {"Fy": fy}, source="lateral")


@pytest.fixture(scope="module")
def lm_fit(lateral, start):
    return fit_tyre(lateral, "mf61", "fy0", start=start, verbose=False)


def _stage_residual(result, start, lateral):
    """(ModelResidual, U, y, x0) of the fy0 stage with the coefficients the fit determined."""
    st = result.stage("fy0")
    values = dict(result.values)
    model = magic_formula(values, "mf61", combined=False, name="mf61", where="test", forces_only=True)
    res = ModelResidual(model, "Fy0", st.fitted, values)
    U = lateral.input_matrix(values["LONGVL"], values["NOMPRES"])
    return res, U, lateral.outputs["Fy"], np.array([st.start[k] for k in st.fitted])


# ------------------------------------------------------------------------------------------
# staged residual
# ------------------------------------------------------------------------------------------

def test_staged_residual_equals_casadi_values_and_jacobian(lm_fit, start, lateral):
    res, U, _, x0 = _stage_residual(lm_fit, start, lateral)
    cols = np.r_[0:U.shape[1]:7]
    Us = U[:, cols].copy()
    Us[0, 0] = -50.0                       # a negative load: the max(0, Fz) branch is exercised
    rng = np.random.default_rng(2)
    for theta in (x0, x0 * (1 + 0.05 * rng.standard_normal(x0.size))):
        y, J = res.evaluate(Us, theta)
        fm = res.function.map(Us.shape[1])          # CasADi's own evaluation, column by column
        yc, Jc = (np.array(v) for v in fm(Us, ca.repmat(ca.DM(theta), 1, Us.shape[1])))
        np.testing.assert_allclose(y, yc.ravel(), rtol=1e-13, atol=1e-9)
        np.testing.assert_allclose(J, Jc.reshape(Us.shape[1], -1), rtol=1e-12, atol=1e-9)


def test_staged_code_splits_data_coefficient_and_jacobian_work(lm_fit, start, lateral):
    res, U, _, x0 = _stage_residual(lm_fit, start, lateral)
    src = staged_source(res.function)
    ns = load_staged(src)
    # data-only terms exist (dfz, |gamma|, ...) and the Jacobian part reuses the value part
    assert ns["N_DATA"] > 0 and ns["N_STORE"] > 0
    value_ops = src.split("def value")[1].split("\ndef ")[0].count("\n")
    jac_ops = src.split("def jacobian")[1].split("\ndef ")[0].count("\n")
    full = res.function.n_instructions()
    assert value_ops + jac_ops < full          # hoisting removed work from the per-point passes
    b = StagedResidual(ns, U)
    y = b.value(x0)
    J = b.jacobian(x0)
    y2, J2 = res.evaluate(U, x0)
    np.testing.assert_array_equal(y, y2)
    np.testing.assert_array_equal(J, J2)


def test_planted_or_edited_residual_code_is_never_executed(tmp_path, monkeypatch, lm_fit, start, lateral):
    monkeypatch.setenv("CAMBER_CACHE_DIR", str(tmp_path))
    st = lm_fit.stage("fy0")
    values = dict(lm_fit.values)
    model = magic_formula(values, "mf61", combined=False, name="mf61", where="test", forces_only=True)
    U = lateral.input_matrix(values["LONGVL"], values["NOMPRES"])
    theta = np.array([st.values[k] for k in st.fitted])
    first = ModelResidual(model, "Fy0", st.fitted, values, cache_key="k1")
    assert not first.cache_hit
    y_ref = first.evaluate(U, theta, jacobian=False)
    again = ModelResidual(model, "Fy0", st.fitted, values, cache_key="k1")
    assert again.cache_hit
    np.testing.assert_array_equal(again.evaluate(U, theta, jacobian=False), y_ref)
    # tamper with the code, even with its sha256 in the manifest recomputed: the manifest's signature
    # no longer matches, so the code is refused (never run), rebuilt, and the result is still right
    marker = tmp_path / "executed"
    entry = cache._entry("residual", _ident("k1", "Fy0", list(st.fitted)))
    code = (entry / "staged.py").read_text()
    (entry / "staged.py").write_text(code.replace(
        "def value(D, U, S):", f"open({str(marker)!r}, 'w').close()\ndef value(D, U, S):\n    raise SystemExit"))
    manifest = json.loads((entry / "entry.json").read_text())
    manifest["files"]["staged.py"] = hashlib.sha256((entry / "staged.py").read_bytes()).hexdigest()
    (entry / "entry.json").write_text(json.dumps(manifest))
    with pytest.warns(Warning, match="signature"):
        third = ModelResidual(model, "Fy0", st.fitted, values, cache_key="k1")
    assert not third.cache_hit and not marker.exists()
    np.testing.assert_array_equal(third.evaluate(U, theta, jacobian=False), y_ref)
    assert (entry / "staged.py").read_text() == first._source


# ------------------------------------------------------------------------------------------
# Levenberg-Marquardt
# ------------------------------------------------------------------------------------------

def test_lm_optimum_equals_scipy_least_squares_with_the_same_exact_jacobian(lm_fit, start, lateral):
    import scipy.optimize as scipy_opt          # the test extra carries SciPy
    res, U, y, x0 = _stage_residual(lm_fit, start, lateral)
    st = lm_fit.stage("fy0")
    sol = scipy_opt.least_squares(lambda x: res.evaluate(U, x, jacobian=False) - y, x0,
                                  jac=lambda x: res.evaluate(U, x)[1], method="lm", x_scale="jac",
                                  ftol=1e-14, xtol=1e-14, gtol=1e-14)
    cost_scipy = 0.5 * float(sol.fun @ sol.fun)
    x_lm = np.array([st.values[k] for k in st.fitted])
    r_lm = res.evaluate(U, x_lm, jacobian=False) - y
    cost_lm = 0.5 * float(r_lm @ r_lm)
    assert cost_lm == pytest.approx(cost_scipy, rel=1e-8)
    assert cost_lm < 0.01 * 0.5 * float(np.sum((res.evaluate(U, x0, jacobian=False) - y) ** 2))
    for i, k in enumerate(st.fitted):    # same optimum: within a small fraction of the 95 % interval
        assert abs(x_lm[i] - sol.x[i]) <= 1e-3 * st.ci[k] + 1e-12 * abs(sol.x[i]), k


def test_lm_evaluates_the_jacobian_only_at_accepted_points():
    t = np.linspace(0, 4, 60)
    y = 3.0 * np.exp(-1.7 * t) - 0.4
    calls = {"fun": 0, "residual": 0}

    def model(th):
        a, b, c = th
        e = np.exp(-b * t)
        return a * e + c, np.column_stack([e, -a * t * e, np.ones_like(t)])

    def fun(th):
        calls["fun"] += 1
        m, J = model(th)
        return m - y, J

    def residual(th):
        calls["residual"] += 1
        return model(th)[0] - y

    accepted = []
    out = levenberg_marquardt(fun, [1.0, 5.0, 0.5], residual=residual, lambda0=1e-6, tol=1e-14,
                              callback=lambda it, x, c: accepted.append(c))
    np.testing.assert_allclose(out.x, [3.0, 1.7, -0.4], rtol=1e-9)
    assert calls["residual"] > len(accepted)        # some trial steps were rejected ...
    assert calls["fun"] == len(accepted) + 1        # ... and none of them cost a Jacobian
    assert out.jacobian_evaluations == calls["fun"] and out.evaluations == calls["residual"] + 1
    assert all(b <= a for a, b in zip(accepted, accepted[1:]))


def test_fit_stage_reports_jacobian_evaluations(lm_fit):
    st = lm_fit.stage("fy0")
    # the start Jacobian comes from the identifiability check; one more per accepted step
    assert 1 <= st.jacobian_evaluations <= st.iterations + 1
    assert st.evaluations >= st.jacobian_evaluations


def test_lm_scaled_step_copes_with_badly_scaled_coefficients():
    # y = a exp(-b t) with a ~ 1e6 and b ~ 1e-6 (t up to 1e6): J^T J has a condition number ~1e24,
    # its unit-diagonal scaling ~1e1
    t = np.linspace(0, 2e6, 80)
    true = np.array([2e6, 1.3e-6])

    def fun(th):
        e = np.exp(-th[1] * t)
        return th[0] * e - true[0] * np.exp(-true[1] * t), np.column_stack([e, -th[0] * t * e])

    out = levenberg_marquardt(fun, [1e6, 1e-6], tol=1e-15)
    np.testing.assert_allclose(out.x, true, rtol=1e-9)


# ------------------------------------------------------------------------------------------
# IPOPT on the NumPy callbacks
# ------------------------------------------------------------------------------------------

def test_ipopt_callbacks_reach_the_lm_optimum(lm_fit, lateral, start):
    ip = fit_tyre(lateral, "mf61", "fy0", start=start, solver="ipopt", verbose=False).stage("fy0")
    st = lm_fit.stage("fy0")
    assert ip.success and ip.fitted == st.fitted
    assert ip.rmse == pytest.approx(st.rmse, rel=1e-8)
    for k in st.fitted:
        assert abs(ip.values[k] - st.values[k]) <= 1e-3 * st.ci[k] + 1e-12, k
    # Jacobians only where IPOPT asked for a gradient or Hessian, not at every line-search point
    assert ip.jacobian_evaluations <= ip.iterations + 3


def test_ipopt_huber_resists_outliers_and_agrees_with_lm_huber(lateral, start, truth):
    fy = lateral.outputs["Fy"].copy()
    bad = np.arange(3, len(fy), 29)
    fy[bad] += 5000.0
    data = TyreData(dict(lateral.inputs), {"Fy": fy})
    lin = fit_tyre(data, "mf61", "fy0", start=start, solver="ipopt", verbose=False)
    hub = fit_tyre(data, "mf61", "fy0", start=start, solver="ipopt", loss="huber", verbose=False)
    lm_hub = fit_tyre(data, "mf61", "fy0", start=start, solver="lm", loss="huber", verbose=False)
    assert "Huber" in hub.stage("fy0").status
    err = {n: abs(r.values["PDY1"] / truth["PDY1"] - 1) for n, r in (("lin", lin), ("hub", hub), ("lm", lm_hub))}
    assert err["hub"] < 0.01 and err["lin"] > 3 * err["hub"], err
    assert hub.values["PDY1"] == pytest.approx(lm_hub.values["PDY1"], rel=5e-3)
    assert hub.values["PKY1"] == pytest.approx(lm_hub.values["PKY1"], rel=2e-2)


def test_ipopt_exact_hessian_reaches_the_lm_optimum(lateral, start):
    few = lateral.select(np.arange(len(lateral)) % 3 == 0)      # CasADi's exact Hessian is slow: 123 points
    ex = fit_tyre(few, "mf61", "fy0", start=start, solver="ipopt", hessian="exact", verbose=False).stage("fy0")
    st = fit_tyre(few, "mf61", "fy0", start=start, verbose=False).stage("fy0")
    assert ex.success and ex.fitted == st.fitted and ex.rmse == pytest.approx(st.rmse, rel=1e-8)


def test_ipopt_huber_with_the_exact_hessian_is_refused(lateral, start):
    with pytest.raises(CamberError, match="hessian='exact'.*least squares only"):
        fit_tyre(lateral, "mf61", "fy0", start=start, solver="ipopt", loss="huber", hessian="exact",
                 verbose=False)


def test_solve_least_squares_ipopt_huber_on_a_line():
    # y = 2 x + 1 with three gross outliers: Huber (IPOPT) finds the line, least squares does not
    x = np.linspace(0, 10, 50)
    y = 2 * x + 1 + 0.01 * np.sin(7 * x)
    y[[4, 20, 33]] += [40.0, -35.0, 50.0]
    A = np.column_stack([x, np.ones_like(x)])
    w = np.ones_like(x)
    inf = np.full(2, np.inf)
    ev = (lambda th: (A @ th - y, A))
    ls = solve_least_squares(ev, lambda th: A @ th - y, np.array([1.0, 0.0]), -inf, inf, w, solver="ipopt")
    hub = solve_least_squares(ev, lambda th: A @ th - y, np.array([1.0, 0.0]), -inf, inf, w, loss="huber",
                              solver="ipopt")
    np.testing.assert_allclose(ls.x, np.linalg.lstsq(A, y, rcond=None)[0], rtol=1e-7)
    np.testing.assert_allclose(hub.x, [2.0, 1.0], atol=0.06)       # Huber: outliers pull by <= delta each
    assert np.max(np.abs(ls.x - [2.0, 1.0])) > 10 * np.max(np.abs(hub.x - [2.0, 1.0]))


# ------------------------------------------------------------------------------------------
# progress
# ------------------------------------------------------------------------------------------

def _iteration_lines(text: str) -> list[tuple[int, float]]:
    pat = re.compile(r"fy0 iteration (\d+): cost ([0-9.e+-]+), step ([0-9.e+-]+), lambda (\S+)")
    return [(int(m.group(1)), float(m.group(2))) for m in pat.finditer(text)]


@pytest.mark.parametrize("solver", ["lm", "ipopt"])
def test_iteration_progress_on_stderr_with_decreasing_cost(capsys, lateral, start, solver):
    fit_tyre(lateral, "mf61", "fy0", start=start, solver=solver, progress_after=0.0, progress_interval=0.0)
    err = capsys.readouterr().err
    lines = _iteration_lines(err)
    assert len(lines) >= 3, err
    assert [i for i, _ in lines] == list(range(1, len(lines) + 1))
    costs = [c for _, c in lines]
    if solver == "lm":        # LM accepts only decreasing steps
        assert all(b <= a for a, b in zip(costs, costs[1:])), costs
    assert costs[-1] < costs[0]
    assert all(ln.startswith("[camber] fy0 iteration") for ln in err.splitlines() if "iteration" in ln)


def test_no_iteration_progress_when_quiet_or_short(capsys, lateral, start):
    fit_tyre(lateral, "mf61", "fy0", start=start, verbose=False, progress_after=0.0, progress_interval=0.0)
    fit_tyre(lateral, "mf61", "fy0", start=start)          # default: only after 2 s; this fit is shorter
    assert _iteration_lines(capsys.readouterr().err) == []


def test_iteration_printer_rate_limit():
    lines = []
    p = IterationPrinter(lines.append, "x", after=0.0, interval=3600.0)
    for i in range(5):
        p(i + 1, 10.0 - i, 0.1, 1e-3)
    assert len(lines) == 1 and lines[0].startswith("x iteration 1: cost 1.000000e+01")


def test_progress_goes_to_the_given_callable(lateral, start):
    got = []
    fit_tyre(lateral, "mf61", "fy0", start=start, progress=got.append, progress_after=0.0, progress_interval=0.0)
    its = [ln for ln in got if " iteration " in ln]
    stages = [ln for ln in got if ln.lstrip().startswith("fy0 Fy:")]
    assert len(its) >= 3 and len(stages) == 1


# ------------------------------------------------------------------------------------------
# weights
# ------------------------------------------------------------------------------------------

def test_per_point_weights_equal_repeated_points(lateral, start):
    # weight sqrt(2) on a point is the same least-squares problem as that point measured twice
    heavy = np.abs(lateral.inputs["alpha"]) > np.radians(6)
    w = np.where(heavy, np.sqrt(2.0), 1.0)
    weighted = fit_tyre(lateral, "mf61", "fy0", start=start, weights={"Fy": w}, verbose=False).stage("fy0")
    dup = lateral.select(heavy)
    both = TyreData({k: np.concatenate([lateral.inputs[k], dup.inputs[k]]) for k in lateral.inputs},
                    {"Fy": np.concatenate([lateral.outputs["Fy"], dup.outputs["Fy"]])})
    repeated = fit_tyre(both, "mf61", "fy0", start=start, verbose=False).stage("fy0")
    plain = fit_tyre(lateral, "mf61", "fy0", start=start, verbose=False).stage("fy0")
    assert weighted.fitted == repeated.fitted
    moved = 0
    for k in weighted.fitted:
        assert weighted.values[k] == pytest.approx(repeated.values[k], rel=1e-6, abs=1e-3 * weighted.ci[k]), k
        moved += abs(weighted.values[k] - plain.values[k]) > 1e-2 * plain.ci[k]
    assert moved >= 3            # the weights changed the answer


def test_scalar_channel_weight_does_not_move_the_optimum(lateral, start):
    a = fit_tyre(lateral, "mf61", "fy0", start=start, weights={"Fy": 1e-3}, verbose=False).stage("fy0")
    b = fit_tyre(lateral, "mf61", "fy0", start=start, verbose=False).stage("fy0")
    for k in a.fitted:
        assert a.values[k] == pytest.approx(b.values[k], rel=1e-6, abs=1e-3 * b.ci[k]), k
    assert a.ci == pytest.approx(b.ci, rel=1e-6)         # intervals from the unweighted scale


# ------------------------------------------------------------------------------------------
# normal equations per chunk, threads, cache keyed by structure
# ------------------------------------------------------------------------------------------

def test_normal_equations_per_chunk_equal_the_jacobian_products(lm_fit, start, lateral):
    res, U, y, x0 = _stage_residual(lm_fit, start, lateral)
    ns = res._namespace
    rng = np.random.default_rng(5)
    rw = rng.uniform(0.5, 2.0, U.shape[1])
    plain = StagedResidual(ns, U, chunk=100, threads=False, fixed=res.fixed_values)   # 4 chunks
    threaded = StagedResidual(ns, U, chunk=100, threads=True, fixed=res.fixed_values)
    y0 = plain.value(x0)
    J = plain.jacobian(x0)
    r = y0 - y
    for weights in (None, rw):
        Jw = J if weights is None else J * weights[:, None]
        rr = r if weights is None else weights * r
        for b in (plain, threaded):
            A, g = b.normal(x0, r, weights)
            np.testing.assert_allclose(A, Jw.T @ Jw, rtol=1e-12, atol=1e-12 * np.abs(Jw.T @ Jw).max())
            np.testing.assert_allclose(g, Jw.T @ rr, rtol=1e-12, atol=1e-12 * np.abs(Jw.T @ rr).max())
    # threads change the schedule, not the numbers
    np.testing.assert_array_equal(threaded.value(x0), y0)
    np.testing.assert_array_equal(threaded.jacobian(x0), J)


def test_lm_on_normal_equations_equals_lm_on_the_jacobian():
    t = np.linspace(0, 4, 60)
    y = 3.0 * np.exp(-1.7 * t) - 0.4 + 0.02 * np.sin(7 * t)
    w = 1.0 + 0.5 * np.cos(t)

    def model(th):
        a, b, c = th
        e = np.exp(-b * t)
        return a * e + c, np.column_stack([e, -a * t * e, np.ones_like(t)])

    def fun(th):
        m, J = model(th)
        return m - y, J

    calls = {"normal": 0}

    def normal(th, r, rw):
        calls["normal"] += 1
        J = model(th)[1]
        Jw = J if rw is None else J * rw[:, None]
        return Jw.T @ Jw, Jw.T @ (r if rw is None else rw * r)

    for loss in ("linear", "huber"):
        ref = levenberg_marquardt(fun, [1.0, 5.0, 0.5], weights=w, loss=loss, residual=lambda th: fun(th)[0],
                                  tol=1e-14)
        out = levenberg_marquardt(fun, [1.0, 5.0, 0.5], weights=w, loss=loss, residual=lambda th: fun(th)[0],
                                  tol=1e-14, normal=normal)
        np.testing.assert_allclose(out.x, ref.x, rtol=1e-10)
        assert out.jacobian is None and out.iterations == ref.iterations
        assert out.jacobian_evaluations == ref.jacobian_evaluations
    assert calls["normal"] > 2


def _other_tyre(values: dict, factor: float = 1.03) -> dict:
    """Another tyre with the same .tir keys: every value other than 0 and 1 scaled."""
    return {k: v if v in (0.0, 1.0) else factor * v for k, v in values.items()}


def test_generated_code_does_not_depend_on_fixed_values(tmp_path, monkeypatch, lm_fit, start, lateral):
    from camber.ocp.fitting.fit import _residual_key

    monkeypatch.setenv("CAMBER_CACHE_DIR", str(tmp_path))
    st = lm_fit.stage("fy0")
    a = dict(lm_fit.values)
    b = _other_tyre(a)
    free = list(st.fitted)
    key_a, key_b = (_residual_key("m", "Fy0", v, free) for v in (a, b))
    assert key_a == key_b
    assert "LMUY" not in free and a["LMUY"] == 1.0 and a["FNOMIN"] > 0
    assert _residual_key("m", "Fy0", {**a, "LMUY": 0.0}, free) != key_a    # 0 and 1 fold terms away
    assert _residual_key("m", "Fy0", {**a, "LMUY": 0.9}, free) != key_a
    assert _residual_key("m", "Fy0", {**a, "LMUY": 0.8}, free) == _residual_key("m", "Fy0", {**a, "LMUY": 0.9}, free)
    assert _residual_key("m", "Fy0", {**a, "FNOMIN": -a["FNOMIN"]}, free) != key_a   # the sign too

    def model(v):
        return magic_formula(v, "mf61", combined=False, name="mf61", where="test", forces_only=True)

    first = ModelResidual(model(a), "Fy0", free, a, cache_key=key_a)
    assert not first.cache_hit and first.fixed_names
    # the cached code of tyre a, evaluated with the values of tyre b, is tyre b's residual
    hit = ModelResidual(lambda: pytest.fail("SymPy model built on a cache hit"), "Fy0", free, b, cache_key=key_b)
    assert hit.cache_hit
    U = lateral.input_matrix(b["LONGVL"], b["NOMPRES"])
    theta = np.array([b[k] for k in free])
    y, J = hit.evaluate(U, theta)
    fresh = ModelResidual(model(b), "Fy0", free, b)
    assert fresh._source == first._source
    fm = fresh.function.map(U.shape[1])                # CasADi's own evaluation with b's constants
    yc, Jc = (np.array(v) for v in fm(U, ca.repmat(ca.DM(theta), 1, U.shape[1])))
    np.testing.assert_allclose(y, yc.ravel(), rtol=1e-13, atol=1e-9)
    np.testing.assert_allclose(J, Jc.reshape(U.shape[1], -1), rtol=1e-12, atol=1e-9)
    assert np.max(np.abs(y - first.evaluate(U, theta, jacobian=False))) > 1.0   # the values did matter
    # an entry whose built-in constants (0, 1) differ from the values is refused even under its key
    changed = ModelResidual(first.model, "Fy0", free, {**b, "LMUY": 0.9}, cache_key=key_b)
    assert not changed.cache_hit and "LMUY" in changed.fixed_names


def test_fit_of_another_tyre_reuses_the_cache_without_sympy(tmp_path, monkeypatch, lateral, start):
    import camber.ocp.fitting.fit as fit_module

    other = _other_tyre(start)
    monkeypatch.setenv("CAMBER_CACHE_DIR", str(tmp_path / "reference"))
    ref = fit_tyre(lateral, "mf61", "fy0", start=start, verbose=False)   # built from scratch
    monkeypatch.setenv("CAMBER_CACHE_DIR", str(tmp_path / "shared"))
    fit_tyre(lateral, "mf61", "fy0", start=other, verbose=False)          # fills the cache
    monkeypatch.setattr(fit_module, "magic_formula", lambda *a, **k: pytest.fail("SymPy model built"))
    res = fit_tyre(lateral, "mf61", "fy0", start=start, verbose=False)
    s, r = res.stage("fy0"), ref.stage("fy0")
    assert s.fitted == r.fitted and s.iterations == r.iterations
    assert s.rmse == pytest.approx(r.rmse, rel=1e-10)
    for k in s.fitted:
        assert s.values[k] == pytest.approx(r.values[k], rel=1e-8, abs=1e-12), k


def test_build_time_value_decisions_are_covered_by_the_cache_key():
    # the fit cache keys the Magic Formula model by its keys and each value's zero/one/sign pattern,
    # plus BUILD_TIME_VALUES; a builder decision on another value must be added there (this fails)
    import importlib
    from pathlib import Path

    from camber.ocp.fitting.fit import BUILD_TIME_VALUES

    mf = importlib.import_module("camber.symbolic.tyres.magic_formula")

    read = set()
    for f in Path(mf.__file__).parent.glob("*.py"):
        read |= set(re.findall(r"\bc\.value\(\"([A-Z0-9_]+)\"\)", f.read_text()))
    zero_or_sign = {"PHYP1", "PHYP2", "QDRP1", "NOMPRES", "PDYP4", "Q_A1", "Q_A2"}   # tests on 0 or > 0
    assert read, "no c.value(...) found: the scan is broken"
    assert read <= zero_or_sign | set(BUILD_TIME_VALUES["mf52"]), sorted(read - zero_or_sign)


def test_compiled_staged_code_is_cached_and_checked(tmp_path, monkeypatch, lm_fit, start, lateral):
    import camber.ocp.fitting.emit as emit

    monkeypatch.setenv("CAMBER_CACHE_DIR", str(tmp_path))
    res, U, _, x0 = _stage_residual(lm_fit, start, lateral)
    src = res._source + "\n# test copy\n"            # a source this process has not loaded
    monkeypatch.setattr(emit, "_LOADED", {})
    y_ref = StagedResidual(load_staged(src), U, fixed=res.fixed_values).value(x0)
    import sys

    entry = cache._entry("residual-code", f"{hashlib.sha256(src.encode()).hexdigest()}|{sys.implementation.cache_tag}")
    path = entry / "code.bin"
    assert path.exists()
    # a fresh load uses the stored code object: no compile
    monkeypatch.setattr(emit, "_LOADED", {})
    monkeypatch.setattr(emit, "compile", lambda *a, **k: pytest.fail("compiled again"), raising=False)
    np.testing.assert_array_equal(StagedResidual(load_staged(src), U, fixed=res.fixed_values).value(x0), y_ref)
    monkeypatch.delattr(emit, "compile")
    # damaged marshal data (hash no longer matches): refused, compiled again and rewritten, same result
    blob = bytearray(path.read_bytes())
    blob[-5] ^= 0xFF
    path.write_bytes(bytes(blob))
    monkeypatch.setattr(emit, "_LOADED", {})
    with pytest.warns(Warning, match="hash"):
        np.testing.assert_array_equal(StagedResidual(load_staged(src), U, fixed=res.fixed_values).value(x0), y_ref)
    assert path.read_bytes() != bytes(blob)


@pytest.mark.parametrize("delta", [None, 0.05])
def test_ipopt_gauss_newton_terms_from_normal_equations_equal_those_from_the_jacobian(delta):
    from camber.ocp.fitting.fit import _GaussNewtonNLP

    t = np.linspace(0, 4, 50)
    y = 3.0 * np.exp(-1.7 * t) - 0.4 + 0.1 * np.sin(9 * t)
    w = np.where(t < 3.5, 1.0 + 0.5 * np.cos(t), 0.0)       # some zero weights

    def model(th):
        e = np.exp(-th[1] * t)
        return th[0] * e + th[2] - y, np.column_stack([e, -th[0] * t * e, np.ones_like(t)])

    def normal(th, r, rw):
        J = model(th)[1] * rw[:, None]
        return J.T @ J, J.T @ (rw * r)

    scale = np.array([2.0, 1.5, 0.5])
    z = np.array([1.1, 1.2, -0.9])
    ref = _GaussNewtonNLP(model, lambda th: model(th)[0], w, scale, delta)
    new = _GaussNewtonNLP(model, lambda th: model(th)[0], w, scale, delta, normal=normal)
    f0, g0 = (np.array(v) for v in ref.grad_f(z, None))
    f1, g1 = (np.array(v) for v in new.grad_f(z, None))
    np.testing.assert_allclose(f1, f0, rtol=1e-14)
    np.testing.assert_allclose(g1, g0, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(np.array(new.hess(z, None, [2.0], [])[0]), np.array(ref.hess(z, None, [2.0], [])[0]),
                               rtol=1e-12, atol=1e-14)
    if delta is not None:   # the threshold cuts: some points outside
        s = w * model(z * scale)[0]
        assert 0 < np.sum(np.abs(s) > delta) < np.sum(w > 0)
