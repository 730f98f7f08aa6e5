"""camber.ocp.synthesis core: problems with closed-form answers, replay agreement, failure reports.

Known answers (not camber's own output):
* minimum time rest to rest over D with |a| <= a_max: bang-bang, T* = 2 sqrt(D / a_max), switch at
  T*/2; with piecewise-linear controls the switch is a ramp over two intervals and the optimum is
  T*(1 + 2/(3 N^2) + O(N^-4)) (the ramp loses a h^2/3 of distance, D = a T^2 / 4);
* a point mass held on a circle of radius R by a friction circle |a| <= mu g: the largest speed is
  sqrt(mu g R) (all the grip is centripetal), so a quarter arc from that speed takes (pi R/2) / sqrt(mu g R);
* the single-track model on a straight line: m v_x' = T_d / R_w (no resistance in the model), so
  10 -> 20 m/s under T_d <= T_max takes m (20 - 10) R_w / T_max.
"""

import math

import numpy as np
import pytest

from camber.ocp.synthesis import Collocation, FreeTime, MultipleShooting, OptimalControl, SolveFailed
from camber.symbolic import Model
from camber.symbolic.errors import CamberError

D, A_MAX = 10.0, 1.0
T_STAR = 2.0 * math.sqrt(D / A_MAX)
MU, G, R = 0.9, 9.81, 50.0
V_ARC = math.sqrt(MU * G * R)
METHODS = [MultipleShooting(N=40, substeps=4), Collocation(N=40, degree=3, scheme="radau"),
           Collocation(N=40, degree=3, scheme="legendre")]


def rest_to_rest(cm, method, T=FreeTime(3.0), distance=D):
    ocp = OptimalControl(cm, T=T)
    a = ocp.control("a")
    ocp.subject_to(ocp.bounded(-A_MAX, a, A_MAX), label="accel limit")
    ocp.subject_to(ocp.at_t0(ocp.x) == [0.0, 0.0])
    Dp = ocp.parameter("D", distance)
    ocp.subject_to(ocp.at_tf(ocp.state("x")) == Dp, label="arrive")
    ocp.subject_to(ocp.at_tf(ocp.state(role="longitudinal_speed")) == 0.0, label="stop")
    ocp.minimize(ocp.T)
    ocp.method(method)
    return ocp, a, Dp


@pytest.mark.parametrize("method", METHODS, ids=lambda m: m.describe())
def test_minimum_time_bang_bang(point_mass, method):
    ocp, a, _ = rest_to_rest(point_mass, method)
    sol = ocp.solve()
    T = sol.value(ocp.T)
    assert T == pytest.approx(T_STAR, rel=1e-3)
    assert T / T_STAR - 1 == pytest.approx(2 / (3 * method.N ** 2), rel=0.02)   # the ramp of a PWL control
    t, u = sol.sample(a)
    k = np.flatnonzero(np.diff(np.sign(np.round(u, 6))))[0]
    t_switch = t[k] - u[k] * (t[k + 1] - t[k]) / (u[k + 1] - u[k])           # zero of the linear piece
    assert t_switch == pytest.approx(T / 2, abs=1e-6)
    assert np.all(u[: k - 1] > 0.999 * A_MAX) and np.all(u[k + 2:] < -0.999 * A_MAX)
    assert sol.states["x"][-1] == pytest.approx(D, abs=1e-8)
    assert sol.stats["success"] and sol.stats["iterations"] > 0 and sol.stats["solve_time"] > 0


@pytest.mark.parametrize("method", METHODS[:2], ids=lambda m: m.describe())
def test_quarter_arc_on_the_friction_circle(polar_mass, method):
    ocp = OptimalControl(polar_mass, T=FreeTime(1.3 * (math.pi * R / 2) / V_ARC))
    ar, at = ocp.control("a_r"), ocp.control("a_t")
    r, th = ocp.state("r", scale=R), ocp.state(role="heading")
    ocp.subject_to(ar ** 2 + at ** 2 <= (MU * G) ** 2, label="friction circle")
    ocp.subject_to(r == R, label="on the arc")
    ocp.subject_to(ocp.at_t0(ocp.x) == [R, 0.0, 0.0, V_ARC / R])
    ocp.subject_to(ocp.at_tf(th) == math.pi / 2)
    ocp.minimize(ocp.T)
    ocp.method(method)
    sol = ocp.solve()
    assert sol.T == pytest.approx((math.pi * R / 2) / V_ARC, rel=1e-3)
    _, speed = sol.sample(r * ocp.state("omega"))
    assert np.max(speed) == pytest.approx(V_ARC, rel=1e-3)                     # the limit speed, held
    _, grip = sol.sample(np.hypot(ar, at))
    assert np.all(grip <= MU * G * (1 + 1e-6))


def test_replay_matches_shooting_to_round_off_and_reports_collocation(point_mass, polar_mass):
    ocp, _, _ = rest_to_rest(point_mass, MultipleShooting(N=30, substeps=3))
    rep = ocp.solve().replay()
    assert rep.substeps == 3 and rep.max_difference < 1e-7
    # collocation on a nonlinear model: the replay (RK4) differs by the discretisation error only
    ocp = OptimalControl(polar_mass, T=2.0)
    at = ocp.control("a_t")
    ocp.subject_to(ocp.at_t0(ocp.x) == [R, 0.0, 1.0, V_ARC / R])            # r' = 1: a real spiral
    ocp.subject_to(ocp.bounded(-1.0, at, 1.0))
    ocp.minimize(-ocp.at_tf(ocp.state("theta")) + 1e-3 * ocp.integral(at ** 2))
    ocp.method(Collocation(N=20, degree=3))
    sol = ocp.solve()
    rep = sol.replay(substeps=8)
    assert 0 < rep.max_difference < 1e-5 * R
    assert set(rep.difference) == {"r", "theta", "v_r", "omega"}


def test_free_time_warm_start_needs_fewer_iterations(point_mass):
    ocp, _, Dp = rest_to_rest(point_mass, MultipleShooting(N=40, substeps=2))
    first = ocp.solve()
    ocp.set_value(Dp, 12.0)                       # a new distance: same NLP, new parameter
    cold = ocp.solve()
    ocp.set_initial_from(first)
    warm = ocp.solve()
    for sol in (cold, warm):
        assert sol.T == pytest.approx(2 * math.sqrt(12.0 / A_MAX), rel=1e-3)
    assert warm.stats["warm_start"] and warm.stats["iterations"] < cold.stats["iterations"]
    assert warm.stats["build_time"] == cold.stats["build_time"]      # not rebuilt


def test_infeasible_problem_names_the_violated_constraint(point_mass):
    """Stop before a wall at 4 m (braking distance v^2 / 2 a_max included) yet arrive at 10 m."""
    ocp, _, _ = rest_to_rest(point_mass, MultipleShooting(N=20, substeps=2), T=1.2 * T_STAR)
    x, v = ocp.state("x"), ocp.state("v")
    ocp.subject_to(x + v ** 2 / (2 * A_MAX) <= 4.0, label="wall")
    with pytest.raises(SolveFailed, match=r"IPOPT Infeasible_Problem_Detected after \d+ iterations; most violated: "
                                          r"'(wall|arrive)' at t = [0-9.]+ s by [0-9.e-]+") as exc:
        ocp.solve()
    msg = str(exc.value)
    assert "'wall'" in msg and "\n" not in msg and isinstance(exc.value, CamberError)
    last = exc.value.last
    t, xs = last.sample("x")
    assert t[-1] == pytest.approx(1.2 * T_STAR) and xs.size == 21 and not last.stats["success"]
    worst = last.violations()[0]
    assert worst[1] in msg and worst[0] > 0.1


def test_bad_input_is_one_line(point_mass):
    ocp = OptimalControl(point_mass, T=1.0)
    a = ocp.control("a")
    with pytest.raises(CamberError, match="unknown state 'y'"):
        ocp.state("y")
    with pytest.raises(CamberError, match="chained comparison"):
        ocp.subject_to(-1 <= a <= 1)
    with pytest.raises(CamberError, match="input 'a' is a control"):
        ocp.fix("a", 0.0)
    with pytest.raises(CamberError, match="minimize: 'a' varies along the horizon"):
        ocp.minimize(a)
    with pytest.raises(CamberError, match="collocation scheme"):
        Collocation(N=10, scheme="gauss")


def test_single_track_straight_line_minimum_time():
    import camber

    cm, _ = camber.compiled("single_track", tyre_model="linear")
    T_max = 1000.0
    ocp = OptimalControl(cm, T=FreeTime(4.0))
    drive = ocp.control(role="drive_torque", axle="rear", scale=T_max)
    vx = ocp.state(role="longitudinal_speed", scale=10.0)
    ocp.subject_to(ocp.bounded(0.0, drive, T_max), label="drive torque")
    x0 = np.zeros(cm.n_states)
    x0[cm.state_names.index(vx.name)] = 10.0
    ocp.subject_to(ocp.at_t0(ocp.x) == x0)
    ocp.subject_to(ocp.at_tf(vx) == 20.0)
    ocp.minimize(ocp.T)
    ocp.method(MultipleShooting(N=20, substeps=2))
    sol = ocp.solve()
    p = dict(zip(cm.parameter_names, cm.defaults))
    assert sol.T == pytest.approx(p["m"] * 10.0 * p["R_w"] / T_max, rel=1e-2)
    t, ax = sol.sample(ocp.output(role="longitudinal_acceleration"))
    assert np.allclose(ax, T_max / p["R_w"] / p["m"], rtol=1e-6)
    assert sol.replay().max_difference < 1e-7


def test_folded_model_parameters_match_nlp_parameters():
    """Model parameters folded in as numbers (fold_parameters=True) give the NLP-parameter solution; folded,
    set_value refuses a model parameter in one line; unfolded, it changes it without a rebuild."""
    import camber

    cm, _ = camber.compiled("single_track", tyre_model="linear")
    T_max = 1000.0

    def problem(fold):
        ocp = OptimalControl(cm, T=FreeTime(4.0), fold_parameters=fold)
        drive = ocp.control(role="drive_torque", axle="rear", scale=T_max)
        vx = ocp.state(role="longitudinal_speed", scale=10.0)
        ocp.subject_to(ocp.bounded(0.0, drive, T_max), label="drive torque")
        ocp.subject_to(drive * ocp.model_parameter("R_w") <= 0.9 * T_max * cm.defaults[cm.parameter_names.index("R_w")],
                       label="scaled limit")                                # a model parameter in a user expression
        x0 = np.zeros(cm.n_states)
        x0[cm.state_names.index(vx.name)] = 10.0
        ocp.subject_to(ocp.at_t0(ocp.x) == x0)
        ocp.subject_to(ocp.at_tf(vx) == 20.0)
        ocp.minimize(ocp.T + 1e-9 * ocp.integral(drive ** 2))
        ocp.method(MultipleShooting(N=20, substeps=2))
        return ocp

    folded, free = problem(True), problem(False)
    assert folded.fold_parameters and not free.fold_parameters
    a, b = folded.solve(), free.solve()
    assert a.T == pytest.approx(b.T, rel=1e-9, abs=1e-9)
    assert np.allclose(a.X, b.X, rtol=1e-9, atol=1e-9) and np.allclose(a.U, b.U, rtol=1e-9, atol=1e-9)
    with pytest.raises(CamberError, match=r"model parameter 'm' is folded into the NLP as a constant; .*"
                                          r"fold_parameters=False") as exc:
        folded.set_value("m", 2000.0)
    assert "\n" not in str(exc.value)
    m = cm.defaults[cm.parameter_names.index("m")]
    free.set_value("m", 1.5 * m)
    c = free.solve()
    assert c.stats["build_time"] == b.stats["build_time"]                  # not rebuilt
    assert c.p[cm.parameter_names.index("m")] == 1.5 * m and c.T > 1.2 * b.T


def test_clear_initial_forgets_the_guesses(point_mass):
    ocp, a, _ = rest_to_rest(point_mass, MultipleShooting(N=10, substeps=1))
    tr = ocp.build()
    w_default = tr.initial_guess(ocp)[0].copy()
    ocp.set_initial(a, 0.7)
    w_given = tr.initial_guess(ocp)[0]
    assert not np.allclose(w_given, w_default)
    ocp.clear_initial()
    assert ocp.guesses == [] and np.array_equal(tr.initial_guess(ocp)[0], w_default)
