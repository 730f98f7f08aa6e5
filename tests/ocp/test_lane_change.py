"""Minimum-time ISO 3888-1 lane change (camber.ocp.problems.lane_change, camber.problems.lane_change).

Known answers (not camber's own output):
* the cones of ISO 3888-1 Table 1 (camber.codegen.tracks.gate_clearances, the manoeuvre's check),
  evaluated on the OCP grid and on an independent replay through simulate;
* the single-track model has no resistance (m v_x' = sum T / R_w in a straight line): from v0 with
  the drive torque at its limit T_max the distance D takes (sqrt(v0^2 + 2 a D) - v0) / a,
  a = T_max / (R_w m); a lane change can only be slower (steer drag), and not by much with
  unlimited (linear) grip;
* the driver model's passing run at the same entry speed is a feasible point: the optimum is no slower.
"""

import math

import numpy as np
import pytest

import camber
from camber.codegen.tracks import footprint_corners, gate_clearances, track_sections
from camber.ocp.problems.lane_change import (LaneChangeSettings, corner_expressions, lane_change_problem,
                                             section_indicator)
from camber.ocp.synthesis import SolveFailed
from camber.problems import problem
from camber.symbolic.errors import CamberError

V0 = 80.0 / 3.6
T_MAX = 2000.0


@pytest.fixture(scope="module")
def linear():
    return camber.compiled("single_track", tyre_model="linear")[0]


@pytest.fixture(scope="module")
def front_door(linear):
    return problem("min-time-lane-change", N=60).solve(linear)


def test_footprint_and_indicator_agree_with_the_geometry():
    import casadi as ca

    X, Y, psi = ca.SX.sym("X"), ca.SX.sym("Y"), ca.SX.sym("psi")
    f = ca.Function("c", [X, Y, psi], [ca.vertcat(*[ca.vertcat(*c) for c in corner_expressions(X, Y, psi, 2.16, 2.54, 1.8)])])
    v = np.array(f(3.0, -0.4, 0.2)).ravel()
    cx, cy = footprint_corners(3.0, -0.4, 0.2, 2.16, 2.54, 1.8)
    assert np.allclose(v[0::2], cx[:, 0], atol=1e-14) and np.allclose(v[1::2], cy[:, 0], atol=1e-14)
    sig = lambda z: 1 / (1 + math.exp(-z))                       # noqa: E731
    d, k = 0.8, 20 / 0.8                                        # k d = 20: sigma(20) = 1 - 2.06e-9
    for x, want in ((10.0, sig(20) * sig(20 + k * 25)), (35.0, sig(20 + k * 25) * sig(20)),
                    (10.0 - d, sig(0) * sig(20 + k * (25 + d))), (10.0 - 2 * d, sig(-20) * sig(20 + k * (25 + 2 * d)))):
        assert section_indicator(np.array(x), 10.0, 35.0, d) == pytest.approx(want, rel=1e-12)
    assert 1 - section_indicator(np.array(10.0), 10.0, 35.0, d) < 3e-9


def test_linear_single_track_stays_inside_every_cone(front_door, linear):
    res = front_door
    m = res.metrics
    assert res.passed and m["status"] == "Solve_Succeeded"
    assert m["replay_error"] < 1e-6
    sections = track_sections("iso3888-1", 1.8)
    p = dict(zip(linear.parameter_names, linear.defaults))
    front, rear = p["a"] + 0.9, p["b"] + 1.0
    for run, tol in (("ocp", 1e-6), ("replay", 0.0)):          # the manoeuvre's own check, two trajectories
        r = res.runs[run]
        cx, cy = footprint_corners(r["X"], r["Y"], r["psi"], front, rear, 1.8)
        gates = gate_clearances(sections, cx, cy)
        assert set(gates) == {1, 3, 5, 6}
        for k, g in gates.items():
            assert min(g["left"], g["right"]) >= (0.01 - 1e-6 if run == "ocp" else -tol), (run, k, g)
        assert np.max(cx) >= sections[-1].x_end - 1e-9                      # the whole track is run
    ocp = res.runs["ocp"]
    assert ocp["X"][0] == pytest.approx(-front, abs=1e-9) and ocp["v_x"][0] == pytest.approx(V0, abs=1e-9)
    cx, _ = footprint_corners(ocp["X"], ocp["Y"], ocp["psi"], front, rear, 1.8)
    # rear on the exit line at T (IPOPT tol 1e-8 on X scaled by ~130 m)
    assert np.min(cx[2:, -1]) == pytest.approx(sections[-1].x_end, abs=1e-5)
    # limits: steer, steer rate, torque sum
    dt = np.diff(ocp.t)
    assert np.max(np.abs(ocp["delta_f"])) <= 0.5 + 1e-9
    assert np.max(np.abs(np.diff(ocp["delta_f"]) / dt)) <= 1.0 + 1e-6
    assert np.max(ocp["T_dr"]) <= T_MAX * (1 + 1e-6) and np.min(ocp["T_dr"]) >= -1e-6
    # closed form: the straight-line time at full drive torque is a lower bound, within 2 %
    a = T_MAX / (p["R_w"] * p["m"])
    D = sections[-1].x_end + rear + front
    T_line = (math.sqrt(V0 ** 2 + 2 * a * D) - V0) / a
    assert T_line < m["minimum_time"] < 1.02 * T_line
    assert m["exit_speed"] < math.sqrt(V0 ** 2 + 2 * a * D)
    assert m["objective"] == pytest.approx(m["minimum_time"]) and m["iterations"] > 0
    for key in ("solve_time", "build_time", "peak_lateral_acceleration", "peak_steer_angle", "peak_drive_torque"):
        assert m[key] > 0


def test_no_slower_than_the_iso3888_driver(front_door, linear):
    """The iso3888-1 manoeuvre's driver passes at 80 km/h; over the same distance it is slower."""
    drive = camber.maneuver("iso3888-1", speed=V0, dt=5e-3).run(linear)
    assert drive.passed
    r = drive.main
    p = dict(zip(linear.parameter_names, linear.defaults))
    X = r["X"]
    x_a, x_b = -(p["a"] + 0.9), 125.0 + p["b"] + 1.0        # the OCP's start and end, on the manoeuvre's track
    t_driver = np.interp(x_b + 25.0, X, r.t) - np.interp(x_a + 25.0, X, r.t)   # its entry gate at x = 25 m
    assert front_door["minimum_time"] < t_driver
    assert front_door["driver_time"] == pytest.approx(t_driver, rel=0.02)   # the guess is the same driver
    assert front_door["minimum_time"] < front_door["driver_time"]


def test_front_door_writes_its_files(front_door, tmp_path):
    paths = front_door.save(tmp_path / "out")
    names = {p.name for p in paths}
    assert {"ocp.csv", "replay.csv", "driver.csv", "cones.csv", "metrics.json", "path.png", "inputs.png",
            "slips.png", "g_g_diagram.png"} <= names
    assert all(p.exists() and p.stat().st_size > 0 for p in paths)


def test_magic_formula_axle_tyres_inside_every_cone():
    cm, _ = camber.compiled("single_track", tyre_model="axle")
    # a coarse grid (h = 0.12 s): between nodes the corners swing out by up to a_y h^2 / 8 = 18 mm
    prob = lane_change_problem(cm, N=40, cone_margin=0.03)
    assert prob.guess.passed
    out = prob.solve()
    assert out.replay_error < 1e-6
    assert out.min_clearance_ocp >= 0.03 - 1e-6
    assert out.passed and out.min_clearance_replay >= 0.0
    assert set(out.clearances_replay) == {1, 3, 5, 6}
    assert out.solution.T < prob.guess.time
    v_x = out.solution.states["v_x"]
    assert v_x[0] == pytest.approx(V0, abs=1e-9) and v_x[-1] > V0


def test_a_vehicle_too_wide_for_the_entry_gate_names_the_cone(linear):
    """A 2.25 m footprint in lanes laid out for 1.8 m: section 1 is 1.1 * 1.8 + 0.25 = 2.23 m wide."""
    prob = lane_change_problem(linear, N=30, vehicle_width=2.25, lane_width_for=1.8, max_iter=1500)
    with pytest.raises(SolveFailed, match=r"IPOPT Infeasible_Problem_Detected after [0-9]+ iterations; most violated: "
                                          r"'cone lane of section 1, (left|right)' at t = [0-9.]+ s by [0-9.e-]+") as exc:
        prob.solve()
    assert "\n" not in str(exc.value) and isinstance(exc.value, CamberError)
    worst = exc.value.last.violations()[0]
    assert worst[1].startswith("cone lane of section 1") and worst[0] > 0.01


def test_bad_options_are_one_line(linear):
    with pytest.raises(CamberError, match="value of option 'standard'"):
        problem("min-time-lane-change", standard="iso3888-3")
    with pytest.raises(CamberError, match="option 'N' must be a positive integer"):
        LaneChangeSettings(N=0)
    with pytest.raises(CamberError, match="option 'speed' must be a positive number"):
        LaneChangeSettings(speed=-1.0)
    with pytest.raises(CamberError, match="option 'drive'"):
        lane_change_problem(linear, drive="bogus")
    qc = camber.compiled("quarter_car")[0]
    with pytest.raises(CamberError, match="needs position_x"):
        problem("min-time-lane-change").solve(qc)
