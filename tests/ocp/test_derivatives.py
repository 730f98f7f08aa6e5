"""camber.ocp.synthesis.derivatives: the structured constraint Jacobian and Lagrangian Hessian.

Every check compares two independent paths: the NLP of ``derivatives='structured'`` (or
``'native'``), assembled from one instance's SX derivatives mapped over the grid, against CasADi's
own ``nlp_jac_g`` / ``nlp_hess_l`` of the same problem built with ``derivatives='casadi'``, at
random points (decision vector, NLP parameters and multipliers perturbed), or the optimum of a
problem with a unique solution (rest-to-rest minimum time, T* = 2 sqrt(D / a_max) up to the
piecewise-linear ramp, see test_synthesis_core.py).
"""

import math

import casadi as ca
import numpy as np
import pytest

import camber.ocp.synthesis.derivatives as derivatives_module
from camber.ocp.synthesis import Collocation, FreeTime, MultipleShooting, OptimalControl
from camber.ocp.synthesis.derivatives import check_derivatives
from camber.symbolic.errors import CamberError

TOL = 1e-10
R = 50.0
D, A_MAX = 10.0, 1.0
T_STAR = 2.0 * math.sqrt(D / A_MAX)
METHODS = [MultipleShooting(N=6, substeps=2), Collocation(N=6, degree=3, scheme="radau"),
           Collocation(N=5, degree=2, scheme="legendre")]
POINT_LABELS = ("end x", "end speed")


@pytest.fixture(scope="module")
def single_track():
    import camber

    cm, _ = camber.compiled("single_track", tyre_model="linear")
    return cm


def polar_problem(cm, method, derivatives, *, threads=None, path_extra=None, T=None, options=None):
    """Free end time, two path constraints, a rate, two nonlinear point constraints (the initial
    state becomes bounds), an integral in the objective; ``path_extra(ocp, I)`` adds one more."""
    ocp = OptimalControl(cm, T=FreeTime(8.0) if T is None else T)
    ar, at = ocp.control("a_r"), ocp.control("a_t")
    r, th, vr, om = ocp.state("r", scale=R), ocp.state("theta"), ocp.state("v_r"), ocp.state("omega")
    I = ocp.integral(at ** 2 + r * ar ** 2 / R)
    ocp.subject_to(ar ** 2 + at ** 2 <= 81.0, label="friction circle")
    ocp.subject_to(r * om ** 2 <= 20.0, label="lateral")
    ocp.subject_to(ocp.bounded(-1.0, ocp.rate(at), 1.0), label="jerk")
    ocp.subject_to(ocp.at_t0(ocp.x) == [R, 0.0, 0.0, 0.3])
    ocp.subject_to(ocp.at_tf(r * np.cos(th)) == 0.0, label="end x")
    ocp.subject_to(ocp.at_tf(vr ** 2 + (r * om) ** 2) <= 400.0, label="end speed")
    if path_extra is not None:
        path_extra(ocp, I)
    ocp.minimize(ocp.T + 1e-2 * I)
    ocp.method(method)
    ocp.set_initial(r, R)
    ocp.solver(derivatives=derivatives, threads=threads, options=options)
    return ocp


def single_track_problem(cm, method, derivatives, fold):
    """Steer and drive, a model parameter in a path constraint and in a point constraint."""
    ocp = OptimalControl(cm, T=FreeTime(3.0), fold_parameters=fold)
    delta = ocp.control(role="steer_angle", axle="front", scale=0.1)
    drive = ocp.control(role="drive_torque", axle="rear", scale=500.0)
    vx = ocp.state(role="longitudinal_speed", scale=10.0)
    vy, Y, psi = ocp.state(role="lateral_speed"), ocp.state("Y"), ocp.state("psi")
    ocp.subject_to(ocp.bounded(-0.2, delta, 0.2))                       # bounds, not rows
    ocp.subject_to(drive * ocp.model_parameter("R_w") <= 300.0, label="scaled limit")
    ocp.subject_to(vy ** 2 + (0.1 * vx) ** 2 <= 50.0, label="slip")
    ocp.subject_to(ocp.bounded(-0.5, ocp.rate(delta), 0.5), label="steer rate")
    x0 = np.zeros(cm.n_states)
    x0[cm.state_names.index(vx.name)] = 10.0
    ocp.subject_to(ocp.at_t0(ocp.x) == x0)
    ocp.subject_to(ocp.at_tf(Y * vx) == 20.0, label="end Y")
    ocp.subject_to(ocp.at_tf(psi * ocp.model_parameter("m")) == 0.0, label="end psi")
    ocp.minimize(ocp.T + ocp.integral(delta ** 2 + 1e-6 * drive ** 2))
    ocp.set_initial(vx, 12.0)
    ocp.method(method)
    ocp.solver(derivatives=derivatives)
    return ocp


def rest_to_rest(cm, method, derivatives, options=None):
    ocp = OptimalControl(cm, T=FreeTime(3.0))
    a = ocp.control("a")
    ocp.subject_to(ocp.bounded(-A_MAX, a, A_MAX), label="accel limit")
    ocp.subject_to(ocp.at_t0(ocp.x) == [0.0, 0.0])
    ocp.subject_to(ocp.at_tf(ocp.state("x")) == ocp.parameter("D", D), label="arrive")
    ocp.subject_to(ocp.at_tf(ocp.state("v")) == 0.0, label="stop")
    ocp.minimize(ocp.T)
    ocp.method(method)
    ocp.solver(derivatives=derivatives, options=options)
    return ocp


def random_points(tr, ocp, n, seed, perturb_p=False):
    """(w, P, lam_f, lam_g): the initial guess and the NLP parameters perturbed, random multipliers."""
    rng = np.random.default_rng(seed)
    w0, _, _ = tr.initial_guess(ocp)
    P0 = tr.parameter_values(ocp)
    for _ in range(n):
        P = P0 * rng.uniform(0.8, 1.2, P0.size) if perturb_p else P0
        yield w0 + rng.uniform(-0.3, 0.3, tr.nw), P, float(rng.normal()), rng.normal(size=tr.ng)


def assert_agrees(ref, tr, ocp, n=3, seed=0, perturb_p=False, hessian=True):
    """check_derivatives < TOL at n random points; the solver really uses sd's functions; the Hessian
    is not trivially zero."""
    sd = tr.derivatives
    assert ref.derivatives is None and sd is not None
    assert (ref.nw, ref.ng) == (tr.nw, tr.ng)
    for w, P, lf, lg in random_points(tr, ocp, n, seed, perturb_p):
        jac_err, hess_err = check_derivatives(ref.solver, sd, w, P, lf, lg)
        assert jac_err < TOL and hess_err < TOL, (jac_err, hess_err)
        # the same comparison by hand (check_derivatives is under test too)
        Jc = np.array(ref.solver.get_function("nlp_jac_g")(w, P)[1])
        Js = np.array(sd.jac_g(w, P)[1])
        assert Js.shape == Jc.shape == (tr.ng, tr.nw)
        assert np.max(np.abs(Js - Jc)) <= TOL * max(1.0, np.max(np.abs(Jc)))
        assert jac_err == pytest.approx(np.max(np.abs(Js - Jc)) / max(1.0, np.max(np.abs(Jc))), abs=1e-300)
        assert np.array_equal(np.array(tr.solver.get_function("nlp_jac_g")(w, P)[1]), np.array(sd.jac_g(w, P)[1]))
        if hessian:
            H = np.array(sd.hess_lag(w, P, lf, lg))
            Hc = np.triu(np.array(ref.solver.get_function("nlp_hess_l")(w, P, lf, lg)))
            assert H.shape == Hc.shape == (tr.nw, tr.nw) and np.array_equal(H, np.triu(H))
            assert np.max(np.abs(H - Hc)) <= TOL * max(1.0, np.max(np.abs(Hc)))
            assert np.max(np.abs(H)) > 1e-3
            assert np.array_equal(np.array(tr.solver.get_function("nlp_hess_l")(w, P, lf, lg)), H)
    return sd


def point_rows(tr, labels=POINT_LABELS):
    return int(np.isin(tr.glabel, labels).sum())


# --- 1. every transcription, every kind of constraint, free time, an integral ---------------------

@pytest.mark.parametrize("method", METHODS, ids=lambda m: m.describe())
def test_structured_matches_casadi_on_a_nonlinear_problem(polar_mass, method):
    ref = polar_problem(polar_mass, method, "casadi").build()
    ocp = polar_problem(polar_mass, method, "structured")
    tr = ocp.build()
    sd = assert_agrees(ref, tr, ocp, n=3)
    N = method.N
    dyn = ["shooting_gap"] if isinstance(method, MultipleShooting) else ["collocation_residual", "continuity_gap"]
    assert sd.structured == [f"{d} x {N}" for d in dyn] + [f"path x {N + 1}", f"interval x {N}"]
    assert sd.rest == point_rows(tr) == 2 and sd.native == []


@pytest.mark.parametrize("fold", [False, True], ids=["nlp-parameters", "folded"])
@pytest.mark.parametrize("method", METHODS, ids=lambda m: m.describe())
def test_structured_matches_casadi_on_the_single_track(single_track, method, fold):
    ref = single_track_problem(single_track, method, "casadi", fold).build()
    ocp = single_track_problem(single_track, method, "structured", fold)
    tr = ocp.build()
    assert (tr.p_folded is not None) == fold
    # model parameters perturbed too: unfolded, the derivatives must follow them
    sd = assert_agrees(ref, tr, ocp, n=2, seed=1, perturb_p=True)
    assert sd.rest == point_rows(tr, ("end Y", "end psi")) == 2
    assert f"path x {method.N + 1}" in sd.structured and f"interval x {method.N}" in sd.structured


# --- 2. native code ---------------------------------------------------------------------------------

def per_instance_names(sd):
    return {f"group{i}_{s.split(' x ')[0]}"[:60] + suffix for i, s in enumerate(sd.structured)
            for suffix in ("_jac", "_hess")}


def test_native_matches_casadi_and_large_functions_stay_in_the_vm(polar_mass, monkeypatch):
    method = MultipleShooting(N=4, substeps=1)
    ref = polar_problem(polar_mass, method, "casadi").build()
    ocp = polar_problem(polar_mass, method, "native")
    tr = ocp.build()
    sd = assert_agrees(ref, tr, ocp, n=2, seed=2)
    names = per_instance_names(sd)
    assert len(names) == 6 and sd.native and set(sd.native) == names and sd.vm_functions == []
    # nothing small enough: every per-instance function in the VM, the same derivatives
    monkeypatch.setattr(derivatives_module, "NATIVE_LIMIT", 0)
    ocp = polar_problem(polar_mass, method, "native")
    tr = ocp.build()
    sd = assert_agrees(ref, tr, ocp, n=2, seed=3)
    assert sd.native == [] and sorted(sd.vm_functions) == sorted(names)
    # in between: the interval's RK4 gap (hundreds of instructions) in the VM, the small ones native
    monkeypatch.setattr(derivatives_module, "NATIVE_LIMIT", 100)
    ocp = polar_problem(polar_mass, method, "native")
    tr = ocp.build()
    sd = assert_agrees(ref, tr, ocp, n=2, seed=4)
    assert set(sd.vm_functions) == {"group0_shooting_gap_jac", "group0_shooting_gap_hess"}
    assert set(sd.native) == names - set(sd.vm_functions)


# --- 3. the same optimum ----------------------------------------------------------------------------

@pytest.mark.parametrize("method", [MultipleShooting(N=16, substeps=2), Collocation(N=16, degree=2, scheme="radau")],
                         ids=lambda m: m.describe())
def test_solutions_agree(point_mass, method):
    sols = {d: rest_to_rest(point_mass, method, d).solve() for d in ("casadi", "structured", "native")}
    ref = sols["casadi"]
    assert ref.T == pytest.approx(T_STAR * (1 + 2 / (3 * method.N ** 2)), rel=2e-3)    # the known optimum
    for d in ("structured", "native"):
        s = sols[d]
        assert s.stats["success"] and s.stats["objective"] == pytest.approx(ref.stats["objective"], abs=1e-7)
        assert abs(s.T - ref.T) < 1e-7
        assert np.max(np.abs(s.X - ref.X)) < 1e-7 and np.max(np.abs(s.U - ref.U)) < 1e-7


# --- 4. blocks over the same arguments are merged ----------------------------------------------------

def test_path_and_rate_constraints_are_merged(polar_mass):
    def more(ocp, I):
        at, om, vr = ocp.input("a_t"), ocp.state("omega"), ocp.state("v_r")
        ocp.subject_to(ocp.signal(ca.vertcat((vr * om).expr, (at * om).expr)) <= [3.0, 4.0], label="two rows")
        ocp.subject_to(ocp.bounded(-2.0, ocp.rate(vr * om), 2.0), label="rate of a product")

    method = Collocation(N=6, degree=2, scheme="radau")
    ref = polar_problem(polar_mass, method, "casadi", path_extra=more).build()
    ocp = polar_problem(polar_mass, method, "structured", path_extra=more)
    tr = ocp.build()
    sd = assert_agrees(ref, tr, ocp, n=2, seed=5)
    path = [s for s in sd.structured if s.startswith("path")]
    interval = [s for s in sd.structured if s.startswith("interval")]
    assert path == ["path x 7"] and interval == ["interval x 6"]     # four path rows per node, two rates
    n_path = int(np.isin(tr.glabel, ["friction circle", "lateral", "two rows"]).sum())
    assert n_path == 4 * 7
    assert sd.rest == point_rows(tr) == 2


# --- 5. path constraints with shared or nonlinear broadcast arguments -------------------------------

def final_state(ocp, I):
    r, om = ocp.state("r"), ocp.state("omega")
    ocp.subject_to(r * om <= ocp.at_tf(r * om) + ocp.T, label="below final")


def integral(ocp, I):
    ocp.subject_to(ocp.state("omega") * ocp.input("a_t") <= I, label="below integral")


@pytest.mark.parametrize("method", METHODS[:2], ids=lambda m: m.describe())
def test_shared_and_nonlinear_broadcast_arguments(polar_mass, method):
    N = method.N
    path_rows = ("friction circle", "lateral", "below final", "below integral")
    # x(tf) and T: linear in w, shared by all instances -> still assembled from instances
    ref = polar_problem(polar_mass, method, "casadi", path_extra=final_state).build()
    ocp = polar_problem(polar_mass, method, "structured", path_extra=final_state)
    tr = ocp.build()
    sd = assert_agrees(ref, tr, ocp, n=2, seed=6)
    assert f"path x {N + 1}" in sd.structured and sd.rest == point_rows(tr) == 2
    # an integral over a free horizon is not linear in w: that path constraint alone falls back to
    # 'rest', the other members of the merged path group are assembled one by one
    ref = polar_problem(polar_mass, method, "casadi", path_extra=integral).build()
    ocp = polar_problem(polar_mass, method, "structured", path_extra=integral)
    tr = ocp.build()
    sd = assert_agrees(ref, tr, ocp, n=2, seed=7)
    assert sum(s == f"path x {N + 1}" for s in sd.structured) == 2 and f"interval x {N}" in sd.structured
    assert sd.rest == point_rows(tr) + int(np.isin(tr.glabel, ["below integral"]).sum()) == 2 + (N + 1)
    assert int(np.isin(tr.glabel, path_rows).sum()) == 3 * (N + 1)
    # the same integral over a fixed horizon of a control alone is linear in w: a shared argument again
    def linear_integral(ocp, I):
        ocp.subject_to(ocp.state("omega") * ocp.input("a_t") <= ocp.integral(ocp.input("a_t")), label="below integral")

    ref = polar_problem(polar_mass, method, "casadi", path_extra=linear_integral, T=8.0).build()
    ocp = polar_problem(polar_mass, method, "structured", path_extra=linear_integral, T=8.0)
    tr = ocp.build()
    sd = assert_agrees(ref, tr, ocp, n=2, seed=8)
    assert f"path x {N + 1}" in sd.structured and sd.rest == point_rows(tr) == 2


# --- 6. threads, quasi-Newton ----------------------------------------------------------------------------

def test_threads_give_identical_derivatives(polar_mass):
    method = Collocation(N=6, degree=3, scheme="radau")
    built = {th: polar_problem(polar_mass, method, "structured", threads=th) for th in (1, 2)}
    trs = {th: o.build() for th, o in built.items()}
    for w, P, lf, lg in random_points(trs[1], built[1], 2, seed=9):
        J1, J2 = (np.array(trs[th].derivatives.jac_g(w, P)[1]) for th in (1, 2))
        H1, H2 = (np.array(trs[th].derivatives.hess_lag(w, P, lf, lg)) for th in (1, 2))
        assert np.array_equal(J1, J2) and np.array_equal(H1, H2) and np.abs(H1).max() > 0


def test_limited_memory_builds_no_hessian_and_solves(point_mass):
    method = MultipleShooting(N=16, substeps=2)
    opts = {"ipopt.hessian_approximation": "limited-memory"}
    ocp = rest_to_rest(point_mass, method, "structured", options=opts)
    tr = ocp.build()
    assert tr.derivatives.hess_lag is None and "hess_lag" not in tr.options and "jac_g" in tr.options
    ref = rest_to_rest(point_mass, method, "casadi", options=opts).build()
    assert_agrees(ref, tr, ocp, n=2, seed=10, hessian=False)
    exact = rest_to_rest(point_mass, method, "structured").solve()
    sol = ocp.solve()
    assert sol.stats["success"] and sol.T == pytest.approx(exact.T, rel=1e-6)


# --- 7. bad input ----------------------------------------------------------------------------------------

@pytest.mark.parametrize("kw, pattern", [(dict(derivatives="fast"), r"derivatives 'fast'.*casadi, structured, native"),
                                         (dict(threads=0), r"threads: expected a positive integer, got 0"),
                                         (dict(threads=True), r"threads: expected a positive integer, got True")])
def test_bad_options_are_one_line(point_mass, kw, pattern):
    ocp = OptimalControl(point_mass, T=1.0)
    with pytest.raises(CamberError, match=pattern) as exc:
        ocp.solver(**kw)
    assert "\n" not in str(exc.value)


def test_structured_is_the_default_and_none_keeps_the_choice(point_mass):
    ocp = OptimalControl(point_mass, T=2.0)
    a = ocp.control("a")
    ocp.subject_to(a ** 2 <= 1.0, label="a path row")
    ocp.minimize(ocp.integral(a ** 2))
    ocp.method(MultipleShooting(N=4, substeps=1))
    tr = ocp.build()
    assert tr.derivatives is not None and tr.derivatives.structured == ["shooting_gap x 4", "path x 5"]
    assert tr.options["jac_g"] is tr.derivatives.jac_g
    ocp.solver(derivatives="casadi")
    ocp.solver(options={"ipopt.max_iter": 50})                 # derivatives=None: still 'casadi'
    tr = ocp.build()
    assert ocp.derivatives == "casadi" and tr.derivatives is None and "jac_g" not in tr.options
