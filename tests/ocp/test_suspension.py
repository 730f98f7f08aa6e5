"""Active suspension by optimisation (seed 002, issue 13): Riccati, LQR, gain tuning, MPC.

Known answers (not camber's own output):
* the double integrator x'' = u with Q = I, R = 1 has the Riccati solution P = [[sqrt 3, 1], [1, sqrt 3]];
  the scalar x' = a x + b u: P = r (a + sqrt(a^2 + b^2 q / r)) / b^2;
* seed 002's ride equations (eqs. 1, 6, 8, 26): a unit actuator force at FL accelerates the body by
  1 / m_s, pitches it by -l_f / I_yy (eq. 42, + nose down) and pushes the wheel by -1 / m_u; a unit
  longitudinal acceleration pitches the body by -m_s (h_cg - h_pc) / I_yy (eq. 26);
* seed 002 Tables 4-5: passive > PID > PID+PMR on every criterion (facts 2.18-2.19).
"""

import math

import numpy as np
import pytest

from camber.codegen.simulate import simulate
from camber.ocp.problems import suspension as S
from camber.problems import problem
from camber.symbolic.errors import CamberError

CRIT = ("pitch_angle", "pitch_rate", "body_acceleration", "body_displacement")
STATS = ("ptp", "rms")
FORCE_LIMIT, RATE_LIMIT = 1500.0, 2.0e4


@pytest.fixture(scope="module")
def models():
    from camber.models import compiled

    return {c: compiled("full_car_14dof", control=c)[0] for c in ("passive", "pid", "pid_pmr")}


@pytest.fixture(scope="module")
def braking(models):
    """The problem on seed 002's sudden braking, every controller (about 4 s)."""
    return problem("active-suspension", test="braking", duration=1.6, force_limit=FORCE_LIMIT,
                   rate_limit=RATE_LIMIT).solve(models["passive"])


# --- Riccati ---------------------------------------------------------------------------------------

def test_care_closed_forms():
    A, B = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]])
    P = S.care(A, B, np.eye(2), np.eye(1))
    assert np.allclose(P, [[math.sqrt(3), 1.0], [1.0, math.sqrt(3)]], rtol=0, atol=1e-12)
    a, b, q, r = 0.7, 2.0, 3.0, 0.5
    P1 = S.care([[a]], [[b]], [[q]], [[r]])
    assert P1[0, 0] == pytest.approx(r * (a + math.sqrt(a * a + b * b * q / r)) / b ** 2, rel=1e-13)
    K, _ = S.lqr(A, B, np.eye(2), np.eye(1))
    assert np.allclose(K, [[1.0, math.sqrt(3)]], atol=1e-12)


def test_care_random_system_satisfies_the_are_to_1e_8():
    rng = np.random.default_rng(3)
    A = rng.normal(size=(12, 12))                      # unstable modes included
    B = rng.normal(size=(12, 3))
    Q, R = np.diag(rng.uniform(0.1, 10, 12)), np.diag([1e-2, 1.0, 1e2])
    P = S.care(A, B, Q, R)
    assert S.are_residual(A, B, Q, R, P) < 1e-8
    assert np.allclose(P, P.T) and np.min(np.linalg.eigvalsh(P)) > 0
    assert np.max(np.linalg.eigvals(A - B @ np.linalg.solve(R, B.T @ P)).real) < 0


def test_care_refuses_an_unstabilisable_system():
    with pytest.raises(CamberError, match="stabilisable"):
        S.care([[1.0, 0.0], [0.0, -1.0]], [[0.0], [1.0]], np.eye(2), np.eye(1))
    with pytest.raises(CamberError, match="R must be"):
        S.care([[1.0]], [[1.0]], [[1.0]], [[-1.0]])


# --- the ride model and the composed loop ----------------------------------------------------------

def test_ride_model_matches_seed002_equations(models):
    cm = models["passive"]
    p = dict(zip(cm.parameter_names, cm.parameter_vector()))
    rm = S.ride_model(cm, 60 / 3.6)
    i = {s: k for k, s in enumerate(rm.states)}
    assert rm.inputs == ["F_act_FL", "F_act_FR", "F_act_RL", "F_act_RR"]
    assert rm.B[i["zdot_s"], 0] == pytest.approx(1 / p["m_s"], rel=1e-10)
    assert rm.B[i["thetadot"], 0] == pytest.approx(-p["l_f"] / p["I_yy"], rel=1e-10)
    assert rm.B[i["thetadot"], 2] == pytest.approx(p["l_r"] / p["I_yy"], rel=1e-10)
    assert rm.B[i["zdot_FL"], 0] == pytest.approx(-1 / p["m_u"], rel=1e-10)
    assert rm.E[i["thetadot"]] == pytest.approx(-p["m_s"] * (p["h_cg"] - p["h_pc"]) / p["I_yy"], rel=1e-8)
    assert abs(rm.E[i["zdot_s"]]) < 1e-9 and np.allclose(rm.x_ref, 0, atol=1e-9)


def test_feedback_loop_is_the_plant_with_u_equal_minus_Kx(models):
    cm = models["passive"]
    rm = S.ride_model(cm, 15.0)
    K = np.random.default_rng(0).normal(scale=1e3, size=(4, len(rm.states)))
    clm = S.feedback_loop(cm, K, rm.states, rm.inputs, rm.x_ref)
    x = rm.x0 + np.random.default_rng(1).normal(scale=1e-3, size=rm.x0.size)
    p = cm.parameter_vector()
    u = np.zeros(cm.n_inputs)
    u[[cm.input_names.index(a) for a in rm.inputs]] = -K @ (x[[cm.state_names.index(s) for s in rm.states]] - rm.x_ref)
    assert np.allclose(np.array(clm.rhs(x, np.zeros(cm.n_inputs), p)).ravel(), np.array(cm.rhs(x, u, p)).ravel(),
                       rtol=1e-12, atol=1e-9)
    with pytest.raises(CamberError, match="K must be 4 x 14"):
        S.feedback_loop(cm, K[:, :3], rm.states, rm.inputs)


# --- the comparison (seed 002 braking) ---------------------------------------------------------------

def test_lqr_beats_passive_on_every_braking_metric(braking):
    m = braking.metrics
    assert m["braking_lqr_are_residual"] < 1e-8 and m["braking_lqr_closed_loop_max_real"] < 0
    for c in CRIT:
        for s in STATS:
            assert m[f"braking_lqr_{c}_{s}"] < 0.5 * m[f"braking_passive_{c}_{s}"], (c, s)


def test_ordering_passive_pid_pid_pmr(braking):
    m = braking.metrics
    for c in CRIT:
        for s in STATS:
            p, i, r = (m[f"braking_{k}_{c}_{s}"] for k in ("passive", "pid", "pid_pmr"))
            assert p > i > r > 0, (c, s, p, i, r)
    assert m["ordering_passive_pid_pmr"] is True and braking.passed is True


def test_tuned_pid_no_worse_than_table3_on_its_objective(braking, models):
    """Tuned <= Table 3 on the tuning objective, both recomputed through simulate (the other path)."""
    m = braking.metrics
    cm, pid = models["passive"], models["pid"]
    t = np.arange(0.0, 1.6 + 0.0025, 0.005)
    rm = S.ride_model(cm, 60 / 3.6)
    ref = S.ride_rms(cm, simulate(cm, t, S.seed002_test_inputs(cm, "braking"), rm.x0))
    x0 = np.concatenate([rm.x0, [0.0, 0.0]])
    runs = [(x0, t, S.seed002_test_inputs(pid, "braking"))]
    w = dict.fromkeys(S.CRITERIA, 1.0)
    from camber.problems.suspension import PID_GAINS
    table3 = {g: float(pid.parameter_vector()[pid.parameter_names.index(g)]) for g in PID_GAINS}
    tuned = {g: m[f"braking_tuned_pid_{g}"] for g in PID_GAINS}
    J3 = S.gain_objective(pid, runs, table3, w, [ref], effort=5.0)
    Jt = S.gain_objective(pid, runs, tuned, w, [ref], effort=5.0)
    assert J3 == pytest.approx(m["braking_tuned_pid_initial_objective"], rel=1e-9)
    assert Jt == pytest.approx(m["braking_tuned_pid_objective"], rel=1e-9)
    assert Jt < 0.9 * J3
    assert m["braking_tuned_pid_pmr_objective"] <= m["braking_tuned_pid_pmr_initial_objective"]


def test_tuning_gradient_agrees_with_finite_differences(models):
    cm, pid = models["passive"], models["pid"]
    t = np.arange(0.0, 0.8 + 0.0025, 0.005)
    rm = S.ride_model(cm, 60 / 3.6)
    ref = S.ride_rms(cm, simulate(cm, t, S.seed002_test_inputs(cm, "braking"), rm.x0))
    runs = [(np.concatenate([rm.x0, [0.0, 0.0]]), t, S.seed002_test_inputs(pid, "braking"))]
    gains = ["kd_heave", "kp_pitch"]
    tr = S.tune_gains(pid, gains, runs, [ref], max_iter=0)
    w = dict.fromkeys(S.CRITERIA, 1.0)
    for k, g in enumerate(gains):
        g0 = tr.initial[g]
        h = 1e-4 * g0
        Jp = S.gain_objective(pid, runs, {**tr.initial, g: g0 + h}, w, [ref], effort=5.0)
        Jm = S.gain_objective(pid, runs, {**tr.initial, g: g0 - h}, w, [ref], effort=5.0)
        assert tr.gradient[k] == pytest.approx((Jp - Jm) / (2 * h), rel=1e-5)


def test_mpc_respects_the_limits_replays_and_beats_passive(braking, models):
    m, run = braking.metrics, braking.runs["ocp"]
    F = np.array([run[a] for a in ("F_act_FL", "F_act_FR", "F_act_RL", "F_act_RR")])
    assert np.max(np.abs(F)) <= FORCE_LIMIT * (1 + 1e-6)
    assert np.max(np.abs(np.diff(F, axis=1))) / 0.005 <= RATE_LIMIT * (1 + 1e-6)
    assert np.max(np.abs(F)) > 0.5 * FORCE_LIMIT           # the limit matters in this run
    assert m["replay_error"] < 1e-9 and m["braking_mpc_replay_error"] == m["replay_error"]
    assert m["braking_mpc_warm_starts"] == m["braking_mpc_solves"] - 1 == 79
    for c in CRIT:
        assert m[f"braking_mpc_{c}_rms"] < m[f"braking_passive_{c}_rms"], c
    assert {"objective", "status", "iterations", "solve_time", "build_time", "replay_error"} <= set(m)


def test_result_saves_tables_and_figures(braking, tmp_path):
    files = {f.name for f in braking.save(tmp_path / "out")}
    assert {"comparison_braking.csv", "metrics.json", "braking_controllers.png", "ocp.csv", "replay.csv"} <= files


# --- errors ---------------------------------------------------------------------------------------

def test_bad_input_is_a_one_line_error_naming_it(models):
    from camber.models import compiled

    with pytest.raises(CamberError, match="controllers") as e:
        problem("active-suspension", controllers="lqr,fuzzy").solve(models["passive"])
    assert "\n" not in str(e.value)
    with pytest.raises(CamberError, match="already has a controller"):
        problem("active-suspension").solve(models["pid"])
    with pytest.raises(CamberError, match="actuator_force"):
        problem("active-suspension").solve(compiled("single_track", tyre_model="linear")[0])
    with pytest.raises(CamberError, match="mpc_interval"):
        problem("active-suspension", mpc_interval=-1.0).solve(models["passive"])


def test_mpc_with_limits_that_do_not_bind_is_the_lqr(models):
    """With F(0) free and limits far away, the MPC's OCP (stage cost x'Qx + F'RF, terminal cost x'Px
    with P the ARE solution) is the infinite-horizon LQR problem: its optimum is J = x0' P x0 and
    F(0) = -K x0.  The grid's errors: J second order in h (trapezoid, piecewise-linear F), the node
    value F(0) first order."""
    cm = models["passive"]
    rm = S.ride_model(cm, 60 / 3.6)
    Q = S.bryson_weights(cm, rm.states)
    R = np.eye(len(rm.inputs)) / 300.0 ** 2           # a closed loop the grids resolve (|lambda| <= 75 1/s)
    x0 = 0.3 / np.sqrt(np.diag(Q)) * np.where(np.arange(len(rm.states)) % 2 == 0, 1.0, -1.0)
    errors = []
    for h in (0.004, 0.002):
        mp = S.mpc_problem(cm, rm, interval=h, N=int(round(0.24 / h)), R=R, force_limit=1e7, rate_limit=1e9,
                           hold_force=False)
        mp.ocp.set_value(mp.x_measured, x0)
        mp.ocp.set_value(mp.disturbance, 0.0)
        sol = mp.ocp.solve()
        J, J_lqr = float(sol.stats["objective"]), float(x0 @ mp.P @ x0)
        F0 = np.array([sol.sample(f)[1][0] for f in mp.forces])
        F_lqr = -mp.K @ x0
        errors.append((abs(J - J_lqr) / J_lqr, np.linalg.norm(F0 - F_lqr) / np.linalg.norm(F_lqr)))
    (eJ1, eF1), (eJ2, eF2) = errors
    assert eJ1 < 3e-4 and eJ2 < 1e-4
    assert 3.5 < eJ1 / eJ2 < 4.6                     # second order
    assert eF1 < 0.04 and 1.7 < eF1 / eF2 < 2.3      # first order
