"""camber.ocp.synthesis.refinement: grid-convergence check with known answers.

Known answers (not camber's own output):
* minimum time rest to rest over D with |a| <= a_max: T* = 2 sqrt(D / a_max); piecewise-linear
  controls ramp the switch over two intervals, so T(N) = T* (1 + 2/(3 N^2) + O(N^-4)): the observed
  order is 2 and Richardson's extrapolation recovers T*;
* the scalar linear-quadratic regulator v' = a, minimize integral_0^T (v^2 + a^2) dt from v(0) = 1,
  free end: the Riccati equation P' = P^2 - 1, P(T) = 0 gives P(t) = tanh(T - t) and J* = tanh(T)
  (a* = -sinh(T - t) / cosh(T), smooth): the objective error of a piecewise-linear control is
  second order in the control error, O(h^4), when the quadrature is exact (Radau collocation);
* J(N) = J* + C N^-p on any three grids: the order and the extrapolation are exact.
"""

import math

import numpy as np
import pytest

from camber.ocp.synthesis import (Collocation, FreeTime, GridConvergence, MultipleShooting, OptimalControl,
                                  SolveFailed, grid_convergence, observed_order, richardson)
from camber.symbolic.errors import CamberError

D, A_MAX = 10.0, 1.0
T_STAR = 2.0 * math.sqrt(D / A_MAX)
T_LQ = 2.0


def rest_to_rest(cm, method, T=FreeTime(3.0), distance=D):
    ocp = OptimalControl(cm, T=T)
    a = ocp.control("a")
    ocp.subject_to(ocp.bounded(-A_MAX, a, A_MAX), label="accel limit")
    ocp.subject_to(ocp.at_t0(ocp.x) == [0.0, 0.0])
    ocp.subject_to(ocp.at_tf(ocp.x) == [distance, 0.0], label="arrive")
    ocp.minimize(ocp.T)
    ocp.method(method)
    return ocp


def regulator(cm, method):
    ocp = OptimalControl(cm, T=T_LQ)
    a, v = ocp.control("a"), ocp.state("v")
    ocp.subject_to(ocp.at_t0(ocp.x) == [0.0, 1.0])
    ocp.minimize(ocp.integral(v ** 2 + a ** 2))
    ocp.method(method)
    return ocp


SHOOTING = lambda N: MultipleShooting(N=N, substeps=2)
RADAU = lambda N: Collocation(N=N, degree=3, scheme="radau")


@pytest.mark.parametrize("method", [SHOOTING, RADAU], ids=["shooting", "radau"])
def test_minimum_time_order_two_and_richardson(point_mass, method):
    gc = grid_convergence(lambda N: rest_to_rest(point_mass, method(N)), grids=(20, 40, 80),
                          signals=["x", "v", "a"], tolerance=1e-3)
    assert isinstance(gc, GridConvergence) and gc.grids == (20, 40, 80)
    for N, J in zip(gc.grids, gc.objectives):
        assert J / T_STAR - 1 == pytest.approx(2 / (3 * N ** 2), rel=0.02)        # the ramp closed form
    assert gc.order == pytest.approx(2.0, abs=0.1) and gc.monotone
    assert gc.extrapolated == pytest.approx(T_STAR, abs=1e-5)
    assert gc.error_estimate == pytest.approx(gc.objectives[-1] - T_STAR, rel=0.01)
    # relative change 40 -> 80: (2/3)(1/40^2 - 1/80^2) = 3.1e-4 < 1e-3
    assert gc.change == pytest.approx((2 / 3) * (1 / 40 ** 2 - 1 / 80 ** 2), rel=0.02) and gc.converged
    # the control is +-a_max apart from the ramp: the switch moves by less than an interval, so the
    # largest control difference stays a_max / 2 (no pointwise convergence at a switch)
    assert gc.differences["a"] == pytest.approx([0.5 * A_MAX, 0.5 * A_MAX], abs=0.02)
    assert np.all(np.diff(gc.differences["x"]) < 0)                              # the path settles
    assert [s["warm_start"] for s in gc.stats] == [False, True, True]
    text = gc.table()
    assert "observed order p = 2.0" in text and "converged" in text and "NOT" not in text
    for N in gc.grids:
        assert f"\n{N:>6}  " in text


def test_tolerance_decides_and_signal_tolerance(point_mass):
    build = lambda N: rest_to_rest(point_mass, SHOOTING(N))
    gc = grid_convergence(build, grids=(20, 40), tolerance=1e-4, signals={"x": "x", "speed": "v"})
    assert not gc.converged and "NOT converged" in gc.table()                  # 3.1e-4 > 1e-4
    assert math.isnan(gc.order) and math.isnan(gc.extrapolated)                 # two grids, no order given
    gc = grid_convergence(build, grids=(40, 80), order=2.0, signals=["x"], signal_tolerance=1e-3)
    assert gc.extrapolated == pytest.approx(T_STAR, abs=1e-5)                   # Richardson with the known order
    assert gc.change < 1e-3 and gc.differences["x"][-1] > 1e-3 and not gc.converged   # x judged: 5.8e-3
    gc = grid_convergence(build, grids=(40, 80), order=2.0, signals=["x"], signal_tolerance={"x": 1e-2})
    assert gc.converged


def test_collocation_regulator_fourth_order_to_tanh(point_mass):
    gc = grid_convergence(lambda N: regulator(point_mass, RADAU(N)), grids=(5, 10, 20),
                          signals=["v", ("rate of a", lambda ocp: ocp.rate(ocp.input("a")))], tolerance=1e-5)
    J_star = math.tanh(T_LQ)
    assert np.all(gc.objectives > J_star)                                        # a restricted control costs more
    assert gc.order == pytest.approx(4.0, abs=0.1)
    assert gc.extrapolated == pytest.approx(J_star, abs=1e-8)
    assert abs(gc.extrapolated - J_star) < 0.05 * (gc.objectives[-1] - J_star)    # far better than N = 20
    assert gc.converged
    # the rate of a: piecewise constant per interval; a* has a' = cosh(T - t) / cosh(T), the PWL slopes
    # of successive grids differ by O(h) (the slope is a first-order difference of a*)
    d = gc.differences["rate of a"]
    assert d[1] < d[0] and gc.signal_orders["rate of a"] == pytest.approx(1.0, abs=0.25)
    # the trapezoid quadrature of shooting is second order on the same problem
    gs = grid_convergence(lambda N: regulator(point_mass, SHOOTING(N)), grids=(10, 20, 40), signals=["v"])
    assert gs.order == pytest.approx(2.0, abs=0.1)
    assert gs.extrapolated == pytest.approx(J_star, abs=5e-5)


def test_callable_build_and_warm_start(point_mass):
    seen = []

    def build(N):
        ocp = rest_to_rest(point_mass, SHOOTING(N))

        def solve(warm):
            seen.append(None if warm is None else warm.N)
            if warm is not None:
                ocp.set_initial_from(warm)
            return ocp.solve()
        return solve

    warm = grid_convergence(build, grids=(20, 40, 80), signals=["x"])
    assert seen == [None, 20, 40]
    cold = grid_convergence(lambda N: rest_to_rest(point_mass, SHOOTING(N)), grids=(20, 40, 80), signals=["x"],
                            warm_start=False)
    assert np.allclose(warm.objectives, cold.objectives, rtol=1e-9)
    assert sum(s["iterations"] for s in warm.stats[1:]) < sum(s["iterations"] for s in cold.stats[1:])
    assert not any(s["warm_start"] for s in cold.stats)


def test_order_and_richardson_closed_forms():
    grids = (10, 30, 50)                                                        # non-constant ratio
    J = [1.0 + 3.0 * N ** -1.5 for N in grids]
    assert observed_order(J, grids) == pytest.approx(1.5, abs=1e-9)
    assert richardson(J[1], J[2], 50 / 30, 1.5) == pytest.approx(1.0, abs=1e-12)
    assert observed_order([2.0, 1.25, 1.0625], (1, 2, 4)) == pytest.approx(2.0, abs=1e-12)   # 1 + N^-2
    assert math.isnan(observed_order([1.0, 1.0, 1.0], (10, 20, 40)))


def test_bad_input_is_one_line(point_mass):
    build = lambda N: rest_to_rest(point_mass, SHOOTING(N))
    cases = [
        (dict(build=42), "build must be a function of N"),
        (dict(build=build, grids=(40, 20)), r"grids must increase strictly, got \[40, 20\]"),
        (dict(build=build, grids=(20,)), "grids needs at least two"),
        (dict(build=build, grids=(20, 40.5)), "grids must be positive integers"),
        (dict(build=build, tolerance=-1.0), "tolerance must be a positive number, got -1.0"),
        (dict(build=build, order=0), "order must be a positive number"),
        (dict(build=build, signals=[3]), "signals must be names or"),
        (dict(build=build, grids=(4, 8), signals=["y"]), "unknown signal 'y'; valid: x, v, a, acc"),
        (dict(build=build, grids=(4, 8), signals=["x"], signal_tolerance={"v": 1.0}),
         "signal_tolerance names unknown signal 'v'"),
        (dict(build=lambda N: rest_to_rest(point_mass, SHOOTING(2 * N)), grids=(4, 8)),
         r"build\(4\) returned a problem with N = 8 intervals"),
        (dict(build=lambda N: "ocp", grids=(4, 8)), r"build\(4\) must return an OptimalControl"),
        (dict(build=build, grids=(4, 8), signals=[("T", lambda ocp: ocp.T)]), "signal 'T' is a boundary value"),
    ]
    for kwargs, msg in cases:
        with pytest.raises(CamberError, match=msg) as exc:
            grid_convergence(**kwargs)
        assert "\n" not in str(exc.value)
    with pytest.raises(CamberError, match="richardson: ratio"):
        richardson(1.0, 1.0, 1.0, 2.0)
    # 10 m with |a| <= 1 needs 6.32 s: a 3 s horizon cannot arrive
    with pytest.raises(SolveFailed, match=r"^grid_convergence N = 4: optimal control of 'point_mass'") as exc:
        grid_convergence(lambda N: rest_to_rest(point_mass, SHOOTING(N), T=3.0), grids=(4, 8))
    assert "\n" not in str(exc.value) and exc.value.last.N == 4
