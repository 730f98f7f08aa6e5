"""Vehicle parameters from manoeuvre data: multiple-shooting estimation against known truths.

Every "measured" run is simulated by camber.codegen.simulate with a known truth; the estimates
start from the model defaults.  Checks: exact recovery without noise, 3-sigma recovery with noise,
the reported sigma against the spread over noise realisations and against a finite-difference
single-shooting covariance, the optimum independent of the number of shooting intervals, the rank
test on parameters that cannot be identified, and one-line errors.
"""

import json
import math
import warnings

import numpy as np
import pytest

import camber
from camber.codegen.simulate import simulate
from camber.ocp.identification import handling as H
from camber.ocp.identification.estimation import estimate
from camber.symbolic.errors import CamberError, CamberWarning


@pytest.fixture(scope="module")
def st():
    cm, _ = camber.compiled("single_track", tyre_model="linear")
    return cm, H.steer_runs(cm, H.SINGLE_TRACK_TRUTH)


@pytest.fixture(scope="module")
def st_noisy(st):
    cm, clean = st
    return H.identify_single_track(cm, seed=0, runs=clean)


@pytest.fixture(scope="module")
def car():
    cm, _ = camber.compiled("full_car_14dof")
    return cm, H.circle_runs(cm, H.ROLL_TRUTH, lateral_accelerations=(2.0, 4.0))


# --- problem 1: single track ---------------------------------------------------------------------

def test_single_track_exact_recovery_without_noise(st):
    cm, clean = st
    hi = H.identify_single_track(cm, seed=None, runs=clean)
    r = hi.result
    assert r.success
    for n, v in H.SINGLE_TRACK_TRUTH.items():
        assert abs(r.values[n] / v - 1) < 1e-6, (n, r.values[n])
        assert abs(cm.defaults[cm.parameter_names.index(n)] / v - 1) > 0.05   # started away from it
    assert r.rank == 3 and all(r.identifiable.values())
    assert r.residual_rms["normalised"] < 1e-6
    # the estimated (unmeasured) lateral speed is the simulated one
    assert np.max(np.abs(r.states[0]["v_y"] - simulate(cm, clean[0]["t"], clean[0]["inputs"], x0=clean[0]["x0"],
                                                        params=H.SINGLE_TRACK_TRUTH, substeps=2)["v_y"])) < 1e-8
    # X, Y, psi influence no measured signal: left out of the estimation
    assert set(r.states[0]) == {"v_x", "v_y", "r"}


def test_single_track_within_three_sigma(st_noisy):
    r = st_noisy.result
    assert r.success
    z = st_noisy.errors_in_sigma()
    assert set(z) == set(H.SINGLE_TRACK_TRUTH)
    assert all(abs(v) < 3 for v in z.values()), z
    for n, (lo, hi) in r.interval.items():
        assert hi - lo == pytest.approx(2 * 1.959964 * r.std[n], rel=1e-6)
    # the fit reaches the noise level: normalised residual RMS about 1
    assert 0.9 < r.residual_rms["normalised"] < 1.1
    assert r.residual_rms["r"] == pytest.approx(H.SINGLE_TRACK_SIGMA["r"], rel=0.1)


def test_reported_sigma_matches_spread_over_noise_realisations(st, st_noisy):
    cm, clean = st
    est = np.array([[H.identify_single_track(cm, seed=s, runs=clean).result.values[n] for n in H.SINGLE_TRACK_TRUTH]
                    for s in range(1, 13)])
    spread = est.std(axis=0, ddof=1)
    reported = np.array([st_noisy.result.std[n] for n in H.SINGLE_TRACK_TRUTH])
    ratio = reported / spread
    assert np.all((ratio > 1 / 1.5) & (ratio < 1.5)), ratio


def test_sigma_agrees_with_finite_difference_single_shooting(st, st_noisy):
    """(J' J)^-1 of the single-shooting residual by central differences of forward simulations,
    over the free initial speeds and the parameters, against the reported standard deviations."""
    cm, _ = st
    r = st_noisy.result
    runs = st_noisy.runs
    sig = np.array([H.SINGLE_TRACK_SIGMA[m] for m in H.SINGLE_TRACK_SIGMA])
    p_hat = dict(r.values)
    x0s = [{k: r.states[i][k][0] for k in ("v_x", "v_y", "r")} for i in range(len(runs))]

    def residuals(vec):
        p = dict(zip(r.names, vec[:3]))
        out = []
        for i, run in enumerate(runs):
            x0 = {k: vec[3 + 3 * i + j] for j, k in enumerate(("v_x", "v_y", "r"))}
            res = simulate(cm, run["t"], run["inputs"], x0=x0, params=p, substeps=2)
            out.append(np.concatenate([res[m] / s for m, s in zip(H.SINGLE_TRACK_SIGMA, sig)]))
        return np.concatenate(out)

    v0 = np.array([p_hat[n] for n in r.names] + [x[k] for x in x0s for k in ("v_x", "v_y", "r")])
    steps = np.maximum(np.abs(v0) * 1e-5, 1e-7)
    J = np.column_stack([(residuals(v0 + np.eye(v0.size)[k] * steps[k]) - residuals(v0 - np.eye(v0.size)[k] * steps[k]))
                         / (2 * steps[k]) for k in range(v0.size)])
    std_fd = np.sqrt(np.diag(np.linalg.inv(J.T @ J)))[:3]
    for n, s in zip(r.names, std_fd):
        assert r.std[n] == pytest.approx(s, rel=2e-3), n


def test_optimum_does_not_depend_on_the_shooting_grid(st, st_noisy):
    cm, _ = st
    coarse = estimate(cm, st_noisy.runs, list(H.SINGLE_TRACK_TRUTH), list(H.SINGLE_TRACK_SIGMA),
                      H.SINGLE_TRACK_SIGMA, N=5)
    for n in H.SINGLE_TRACK_TRUTH:
        assert coarse.values[n] == pytest.approx(st_noisy.result.values[n], rel=1e-6)
        assert coarse.std[n] == pytest.approx(st_noisy.result.std[n], rel=1e-4)


def test_parameter_without_effect_is_reported_unidentifiable(st):
    """R_w only converts drive/brake torques (all zero here) into forces: no signal depends on it."""
    cm, clean = st
    hi = H.identify_single_track(cm, seed=0, runs=clean, parameters=("C_f", "C_r", "I_z", "R_w"))
    r = hi.result
    assert r.rank == 3
    assert r.identifiable == {"C_f": True, "C_r": True, "I_z": True, "R_w": False}
    assert math.isnan(r.values["R_w"]) and math.isnan(r.std["R_w"])
    assert all(math.isnan(b) for b in r.interval["R_w"])
    (direction,) = r.unidentifiable_directions()
    assert direction == {"R_w": pytest.approx(1.0)}
    assert r.singular_values[-1] < 1e-7 * r.singular_values[0]
    assert all(abs(v) < 3 for v in hi.errors_in_sigma().values())
    row = [row for row in json.loads(r.to_json())["parameters"] if row["parameter"] == "R_w"][0]
    assert row["estimate"] is None and row["identifiable"] is False


# --- problem 2: CG height and roll stiffness from steady circles ----------------------------------

@pytest.mark.parametrize("steady", [True, False])
def test_roll_with_wheel_loads_exact_recovery(car, steady):
    """Noise-free circles, as steady states and by multiple shooting (two formulations, one truth)."""
    cm, clean = car
    hi = H.identify_roll(cm, seed=None, runs=clean, steady=steady)
    r = hi.result
    assert r.success and r.rank == 3
    for n, v in H.ROLL_TRUTH.items():
        assert abs(r.values[n] / v - 1) < 1e-6, (n, r.values[n])
    assert r.std["h_cg"] < 0.02            # better than 2 cm at the stated noise
    k, s = H.roll_stiffness(r, cm)
    w = cm.parameter_vector()[cm.parameter_names.index("w")]
    assert k == pytest.approx((H.ROLL_TRUTH["K_sf"] + H.ROLL_TRUTH["K_sr"]) * w ** 2 / 2, rel=1e-6)
    assert 0 < s < 0.05 * k


@pytest.fixture(scope="module")
def roll_noisy(car):
    cm, clean = car
    return H.identify_roll(cm, seed=3, runs=clean)


@pytest.mark.parametrize("seed", [3, 0])
def test_noisy_roll_within_three_sigma(car, roll_noisy, seed):
    """Seed 3 is the realisation on which multiple shooting stalled (normalised residual 5)."""
    cm, clean = car
    hi = roll_noisy if seed == 3 else H.identify_roll(cm, seed=seed, runs=clean)
    r = hi.result
    assert r.success and r.iterations < 20 and r.rank == 3
    z = hi.errors_in_sigma()
    assert set(z) == set(H.ROLL_TRUTH) and all(abs(v) < 3 for v in z.values()), z
    assert 0.85 < r.residual_rms["normalised"] < 1.15          # the fit reaches the noise level
    assert r.residual_rms["Fz_FL"] == pytest.approx(H.ROLL_SIGMA["Fz_FL"], rel=0.25)
    # one state per steady run, held over the run, and on the model's equilibrium at the estimate
    x = np.array(cm.parameter_vector(r.values))
    st = r.states[0]
    assert all(np.ptp(v) == 0.0 for v in st.values())
    full = np.array(clean[0]["x0"], float)
    for k, v in st.items():
        full[cm.state_names.index(k)] = v[0]
    u = np.zeros(cm.n_inputs)
    for k, v in clean[0]["inputs"].items():
        u[cm.input_names.index(k)] = v[0]
    xdot = np.array(cm.rhs(full, u, x)).ravel()
    keep = [cm.state_names.index(k) for k in st]
    assert np.max(np.abs(xdot[keep])) < 1e-6


def test_noisy_roll_sigma_matches_spread_over_noise_realisations(car, roll_noisy):
    cm, clean = car
    est = np.array([[H.identify_roll(cm, seed=s, runs=clean).result.values[n] for n in H.ROLL_TRUTH]
                    for s in range(100, 124)])
    spread = est.std(axis=0, ddof=1)
    reported = np.array([roll_noisy.result.std[n] for n in H.ROLL_TRUTH])
    ratio = reported / spread
    assert np.all((ratio > 1 / 1.5) & (ratio < 1.5)), ratio
    # and the estimator is unbiased at this noise: mean error within 3 standard errors
    mean_err = est.mean(axis=0) - np.array(list(H.ROLL_TRUTH.values()))
    assert np.all(np.abs(mean_err) < 3 * spread / np.sqrt(len(est))), mean_err


def test_noisy_roll_sigma_agrees_with_finite_differences_of_the_equilibrium(car, roll_noisy):
    """(S' S)^-1 with S the sensitivity of the measured steady signals to the parameters, by
    central differences of equilibria solved with scipy's fsolve on the compiled right-hand side."""
    from scipy.optimize import fsolve

    cm, clean = car
    r = roll_noisy.result
    names = list(H.ROLL_SIGMA)
    sig = np.array([H.ROLL_SIGMA[m] for m in names])
    keep = [cm.state_names.index(k) for k in r.states[0]]

    def signals(theta, run):
        p = np.array(cm.parameter_vector(dict(zip(r.names, theta))))
        u = np.zeros(cm.n_inputs)
        for k, v in run["inputs"].items():
            u[cm.input_names.index(k)] = v[0]
        x = np.array(run["x0"], float)

        def f(z):
            xx = x.copy()
            xx[keep] = z
            return np.array(cm.rhs(xx, u, p)).ravel()[keep]

        x[keep] = fsolve(f, x[keep], xtol=1e-13)
        y = np.array(cm.outputs(x, u, p)).ravel()
        return np.array([x[cm.state_names.index(m)] if m in cm.state_names else y[cm.output_names.index(m)]
                         for m in names]) / sig

    th = np.array([r.values[n] for n in r.names])
    h = th * 1e-5
    S = []
    for run in clean:
        cols = [(signals(th + h[k] * np.eye(3)[k], run) - signals(th - h[k] * np.eye(3)[k], run)) / (2 * h[k])
                for k in range(3)]
        S.append(np.repeat(np.column_stack(cols), run["t"].size, axis=0))   # every sample, same equilibrium
    S = np.vstack(S)
    std_fd = np.sqrt(np.diag(np.linalg.inv(S.T @ S)))
    for n, s in zip(r.names, std_fd):
        assert r.std[n] == pytest.approx(s, rel=1e-3), n


def test_steady_run_needs_constant_inputs(car):
    cm, clean = car
    run = dict(clean[0], inputs=dict(clean[0]["inputs"]))
    d = run["inputs"]["delta_f"].copy()
    d[5:] += 1e-3
    run["inputs"]["delta_f"] = d
    with pytest.raises(CamberError) as e:
        estimate(cm, [run], ["h_cg"], ["phi"], 1e-3, steady=True)
    msg = _one_line(e)
    assert "run 0 ('circle a_y = 2 m/s^2')" in msg and "'delta_f'" in msg and "constant" in msg


@pytest.mark.parametrize("accelerations, steady", [((2.0,), True), ((2.0,), False), ((2.0, 4.0), False)])
def test_roll_angle_alone_does_not_identify_cg_height(car, accelerations, steady):
    """Roll angle, a_y and yaw rate give one roll gain m_s c / (K_phi - m_s g c) per circle, the same
    at every a_y in this linear roll model: the rank test finds fewer directions than parameters."""
    cm, clean = car
    runs = [run for run in clean if any(f"{a:g} m/s" in run["name"] for a in accelerations)]
    sigma = {k: H.ROLL_SIGMA[k] for k in ("phi", "a_y", "r")}
    hi = H.identify_roll(cm, seed=None, runs=runs, sigma=sigma, start=H.ROLL_TRUTH, steady=steady)
    r = hi.result
    assert r.rank < 3
    assert not r.identifiable["h_cg"] and math.isnan(r.values["h_cg"])
    assert r.unidentifiable_directions() and "h_cg" in r.unidentifiable_directions()[0]


def test_two_steady_circles_without_loads_identify_cg_height_only_weakly(car, roll_noisy):
    """As equilibria, two circles add the tyres' load sensitivity (the handling balance shifts with
    the lateral load transfer): rank 3, but h_cg about 40 times less certain than with wheel loads."""
    cm, clean = car
    sigma = {k: H.ROLL_SIGMA[k] for k in ("phi", "a_y", "r")}
    r = H.identify_roll(cm, seed=None, runs=clean, sigma=sigma, start=H.ROLL_TRUTH).result
    assert r.rank == 3
    assert r.singular_values[-1] < 0.1 * r.singular_values[1]
    assert r.std["h_cg"] > 20 * roll_noisy.result.std["h_cg"]


def test_cg_height_and_pitch_centre_height_enter_as_a_difference(car):
    cm, clean = car
    hi = H.identify_roll(cm, seed=None, runs=clean, parameters=("h_cg", "h_pc", "K_sf", "K_sr"), start=H.ROLL_TRUTH)
    r = hi.result
    assert r.rank == 3
    assert r.identifiable == {"h_cg": False, "h_pc": False, "K_sf": True, "K_sr": True}
    v = r.null_vectors[:, 0]
    # c = h_cg - h_pc unchanged: equal absolute changes, d h = v_j * scale_j
    assert v[0] * r.start[0] == pytest.approx(v[1] * r.start[1], rel=1e-6)
    assert r.values["K_sf"] == pytest.approx(H.ROLL_TRUTH["K_sf"], rel=1e-6)


# --- problem 3: Magic Formula scaling factors -----------------------------------------------------

def test_tyre_scaling_factors_within_three_sigma():
    with warnings.catch_warnings():   # the bundled sedan .tir lacks 33 optional coefficients (taken as 0)
        warnings.simplefilter("ignore", CamberWarning)
        cm, _ = camber.compiled("single_track", tyre_model="axle")
    hi = H.identify_tyre_scaling(cm, seed=5)
    r = hi.result
    assert r.success and r.rank == 4
    z = hi.errors_in_sigma()
    assert set(z) == set(H.TYRE_TRUTH) and all(abs(v) < 3 for v in z.values()), z
    assert r.std["front_LKY"] < 0.01 and r.std["front_LMUY"] < 0.03


# --- errors -----------------------------------------------------------------------------------------

def _one_line(exc) -> str:
    text = str(exc.value)
    assert "\n" not in text
    return text


def test_missing_measured_signal(st):
    cm, clean = st
    run = dict(clean[0], measurements={"r": clean[0]["measurements"]["r"]})
    with pytest.raises(CamberError) as e:
        estimate(cm, [run], ["C_f"], ["r", "a_y"], 0.01)
    assert "'a_y'" in _one_line(e) and "run 0 ('step')" in _one_line(e)


def test_nan_in_data(st):
    cm, clean = st
    y = clean[1]["measurements"]["a_y"].copy()
    y[17] = np.nan
    run = dict(clean[1], measurements=dict(clean[1]["measurements"], a_y=y))
    with pytest.raises(CamberError) as e:
        estimate(cm, [clean[0], run], ["C_f"], ["r", "a_y"], 0.01)
    msg = _one_line(e)
    assert "run 1 ('sine')" in msg and "'a_y'" in msg and "sample 17" in msg


def test_unknown_parameter_and_signal(st):
    cm, clean = st
    with pytest.raises(CamberError) as e:
        estimate(cm, clean, ["C_front"], ["r"], 0.01)
    assert "unknown parameter 'C_front'" in _one_line(e)
    with pytest.raises(CamberError) as e:
        estimate(cm, clean, ["C_f"], ["yaw"], 0.01)
    assert "'yaw'" in _one_line(e)
    with pytest.raises(CamberError) as e:
        estimate(cm, clean, ["C_f"], ["r"], {"r": -1.0})
    assert "sigma" in _one_line(e) and "'r'" in _one_line(e)
