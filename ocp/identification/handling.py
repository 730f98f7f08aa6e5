"""Vehicle parameters from manoeuvre data: three identification problems on synthetic measurements.

Each problem generates its "measured" data with camber's own forward simulation
(:func:`camber.codegen.simulate.simulate`, RK4, inputs sampled and interpolated linearly) from a
known truth, adds Gaussian noise of stated standard deviation (fixed seed), and estimates the
parameters by multiple shooting (:func:`.estimation.estimate`) starting from the model's defaults.

1. :func:`identify_single_track`: front and rear cornering stiffness ``C_f``, ``C_r`` [N/rad]
   and yaw inertia ``I_z`` [kg m^2] of the linear single track
   (``camber.compiled('single_track', tyre_model='linear')``) from an ISO 7401 step steer and a
   sine steer at 80 km/h (:func:`steer_runs`), measured yaw rate ``r``, lateral acceleration
   ``a_y`` and speed ``v_x``.  No drive torque: the speed is held by the vehicle's momentum (it
   falls by about 0.5 % over a run through the steered wheel's drag).
2. :func:`identify_roll`: CG height ``h_cg`` [m] and the suspension spring rates ``K_sf``,
   ``K_sr`` [N/m] (the roll stiffness, :func:`roll_stiffness`) of seed 002's 14-DOF car
   (``camber.compiled('full_car_14dof')``: the cheapest bundled model with a roll degree of
   freedom and a CG-height parameter, about 1.5 s to compile) from steady-state circles (ISO 4138
   constant speed; :func:`circle_runs`): each run starts at the model's own steady turn
   (:func:`camber.codegen.trim.steady_turn`) and holds its steer and drive torques.  The runs are
   estimated as steady states (``estimate(..., steady=True)``): per run one state vector on the
   equilibrium ``f(x, u, p) = 0`` of the retained states, predicting every sample, so the state
   follows from the parameters and no initial state is free.
   The roll equation of that model (seed 002 eq. (7) + (25)) is
   ``I_xx phi'' = sum y_ij F_s,ij + m_s a_y c + m_s g c phi`` with ``c = h_cg - h_pc``, so

   * ``h_cg`` and ``h_pc`` enter only as their difference: never separately identifiable (the
     rank test shows the null vector);
   * from roll angle, lateral acceleration and yaw rate alone the steady roll gain
     ``phi / a_y = m_s c / (K_phi - m_s g c)`` is one number for (c, K_sf, K_sr), at one
     lateral acceleration *and at several* (the model's roll is linear, so a second a_y brings
     no independent equation); the rank test reports it (fitted as equilibria, two circles
     identify h_cg weakly, std about 8 cm, through the tyres' load sensitivity);
   * the wheel loads ``Fz_ij`` (a load-measuring wheel or a kinematics-and-compliance rig)
     separate them: front and rear lateral load transfer give each axle's roll stiffness, and the
     total gives the roll moment ``m_s a_y c``.

   Why not multiple shooting here: on noisy circle data (stated sigma, seed 3) it stalls at a
   normalised residual of about 5 after 200 iterations (h_cg 0.587 m for 0.60 m) with NaN trial
   points, even started at the truth.  A steady run excites nothing, so the 2 x 21 free initial
   states are fixed only by the short transients they would start: the reduced Jacobian of the
   normalised residuals in the scaled initial states has singular values down to 0.28 (pitch
   rate with the rear wheel spins) and 3 (wheel spins, unsprung heave rates).  The noise
   projected on those directions makes Gauss-Newton steps of size 5-30 in scaled units, and the
   wheel spins are scaled by their magnitude (about 66 rad/s), so a step is tens of rad/s: slip
   ratios of order 1, far outside the linearisation, NaN in the tyre forces, line-search steps of
   1e-2 to 1e-5.  Noise-free data put no weight on those directions, which is why they converged.
   The steady formulation removes the free initial states: 5 iterations, a few ms, the normalised
   residual about 1, and the same estimate without noise (rel. 1e-10).
3. :func:`identify_tyre_scaling`: the Magic Formula scaling factors ``LMUY`` (peak friction) and
   ``LKY`` (cornering stiffness) of the front and rear tyres of the single track with axle tyres
   (``camber.compiled('single_track', tyre_model='axle')``), where they are model parameters
   ``front_LMUY``, ``rear_LMUY``, ``front_LKY``, ``rear_LKY``, from ISO 7401 step and sine steer
   runs at a lateral acceleration high enough for the friction limit to show.

ISO 8855 axes (x forward, y left, z up; steer, yaw rate and a_y + left), SI units.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from camber.codegen.compiled import CompiledModel
from camber.codegen.simulate import simulate
from camber.symbolic.errors import CamberError, one_of

from .estimation import EstimationResult, estimate

__all__ = ["HandlingIdentification", "steer_runs", "circle_runs", "add_noise", "identify_single_track",
           "identify_roll", "identify_tyre_scaling", "roll_stiffness", "SINGLE_TRACK_TRUTH",
           "SINGLE_TRACK_SIGMA", "ROLL_TRUTH", "ROLL_SIGMA", "TYRE_TRUTH", "TYRE_SIGMA", "TEST_SPEED",
           "STEP_RAMP"]

#: ISO 7401:2011 clause 9: the standard test speed [m/s] (80 km/h)
TEST_SPEED = 80.0 / 3.6
#: ramp time of the step steer [s] (ISO 7401 clause 10: 10 %-90 % rise <= 0.15 s; here 0.08 s)
STEP_RAMP = 0.1

#: problem 1 truth (the defaults are 140 135 N/rad, 123 180 N/rad, 2500 kg m^2)
SINGLE_TRACK_TRUTH = {"C_f": 120000.0, "C_r": 140000.0, "I_z": 2800.0}
#: problem 1 noise: yaw rate [rad/s], lateral acceleration [m/s^2], speed [m/s]
SINGLE_TRACK_SIGMA = {"r": 0.002, "a_y": 0.05, "v_x": 0.05}
#: problem 2 truth (defaults h_cg 0.55 m, K_sf = K_sr = 30 000 N/m)
ROLL_TRUTH = {"h_cg": 0.60, "K_sf": 33000.0, "K_sr": 27000.0}
#: problem 2 noise: roll angle [rad], a_y [m/s^2], yaw rate [rad/s], wheel loads [N]
ROLL_SIGMA = {"phi": 1e-3, "a_y": 0.05, "r": 1e-3, "Fz_FL": 20.0, "Fz_FR": 20.0, "Fz_RL": 20.0, "Fz_RR": 20.0}
#: problem 3 truth (defaults 1)
TYRE_TRUTH = {"front_LKY": 0.9, "rear_LKY": 1.1, "front_LMUY": 0.95, "rear_LMUY": 1.05}
#: problem 3 noise
TYRE_SIGMA = {"r": 0.002, "a_y": 0.05, "v_x": 0.05}


@dataclass
class HandlingIdentification:
    """One identification problem: its data, truth and estimate.

    Attributes
    ----------
    result : EstimationResult
    truth : dict
        The parameter values [SI] the data were simulated with.
    runs : list of dict
        The runs given to :func:`~.estimation.estimate` (noisy measurements).
    sigma : dict
        Noise standard deviation per measured signal [signal unit].
    """

    result: EstimationResult
    truth: dict
    runs: list
    sigma: dict = field(default_factory=dict)

    def errors_in_sigma(self) -> dict:
        """``{parameter: (estimate - truth) / std}`` for the identifiable parameters."""
        v, s = self.result.values, self.result.std
        return {n: (v[n] - self.truth[n]) / s[n] for n in self.result.names
                if self.result.identifiable[n] and n in self.truth}


def add_noise(runs: Sequence[dict], sigma: Mapping[str, float], seed: int | None) -> list[dict]:
    """Copies of ``runs`` with Gaussian noise N(0, sigma^2) added to each measured signal.

    Parameters
    ----------
    runs : sequence of dict
        As :func:`~.estimation.estimate` takes them.
    sigma : dict
        Standard deviation per measurement name [signal unit]; names not in it are left out of
        the copies' measurements.
    seed : int or None
        Seed of ``numpy.random.default_rng``; None adds no noise.
    """
    rng = np.random.default_rng(seed) if seed is not None else None
    out = []
    for run in runs:
        meas = {}
        for name, s in sigma.items():
            if name not in run["measurements"]:
                raise CamberError(f"noise: run has no signal '{name}'")
            y = np.asarray(run["measurements"][name], float)
            meas[name] = y + (rng.normal(0.0, float(s), y.shape) if rng is not None else 0.0)
        out.append(dict(run, measurements=meas))
    return out


def _record(cm: CompiledModel, res, names: Sequence[str]) -> dict:
    return {n: np.asarray(res[n], float).copy() for n in names}


def steer_runs(cm: CompiledModel, truth: Mapping[str, float] | None = None, *, speed: float = TEST_SPEED,
               step_amplitude: float = 0.02, sine_amplitude: float = 0.02, sine_frequency: float = 0.7,
               duration: float = 4.0, dt: float = 0.02, substeps: int = 2,
               measured: Sequence[str] = ("r", "a_y", "v_x")) -> list[dict]:
    """Noise-free ISO 7401 step-steer and sine-steer runs of a single-track model.

    Parameters
    ----------
    cm : CompiledModel
        A single track (input ``delta_f`` [rad], road-wheel steer, + left; state ``v_x``).
    truth : dict, optional
        Parameter values [SI] to simulate with (default the model's defaults).
    speed : float
        Initial (test) speed [m/s]; no drive torque.
    step_amplitude : float
        Road-wheel steer of the step [rad], reached by a ramp of :data:`STEP_RAMP` starting at 0.5 s.
    sine_amplitude, sine_frequency : float
        Sine steer [rad], [Hz], starting at 0.5 s (ISO 7401 clause 11, one frequency).
    duration, dt : float
        Run length and sample interval [s].
    substeps : int
        RK4 steps per sample in the simulation.
    measured : sequence of str
        Signals recorded (states or outputs).

    Returns
    -------
    list of dict
        Two runs ``{"name", "t", "inputs", "measurements", "x0"}`` (steer sampled at t).
    """
    if "delta_f" not in cm.input_names or "v_x" not in cm.state_names:
        raise CamberError(f"model '{cm.name}': steer runs need the input 'delta_f' and the state 'v_x'")
    t = np.arange(0.0, duration + 0.5 * dt, dt)
    steers = {"step": step_amplitude * np.clip((t - 0.5) / STEP_RAMP, 0.0, 1.0),
              "sine": sine_amplitude * np.sin(2 * np.pi * sine_frequency * np.clip(t - 0.5, 0.0, None))}
    runs = []
    for name, delta in steers.items():
        x0 = {"v_x": float(speed)}
        res = simulate(cm, t, {"delta_f": delta}, x0=x0, params=dict(truth or {}), substeps=substeps)
        runs.append({"name": name, "t": t, "inputs": {"delta_f": delta}, "measurements": _record(cm, res, measured),
                     "x0": x0})
    return runs


def circle_runs(cm: CompiledModel, truth: Mapping[str, float] | None = None, *,
                lateral_accelerations: Sequence[float] = (2.0, 4.0), speed: float = 20.0,
                duration: float = 1.0, dt: float = 0.05, substeps: int = 5,
                measured: Sequence[str] = tuple(ROLL_SIGMA)) -> list[dict]:
    """Noise-free steady-state circular runs (ISO 4138, constant speed), one per lateral acceleration.

    Each run starts at :func:`camber.codegen.trim.steady_turn` of the truth (steer and drive
    torques solved for ``u r = a_y`` at constant speed) and is simulated with those inputs held.

    Parameters
    ----------
    cm : CompiledModel
        A model with a yaw rate, a steer input and drive torques (e.g. ``full_car_14dof``).
    truth : dict, optional
        Parameter values [SI] (default the defaults).
    lateral_accelerations : sequence of float
        Steady ``u r`` [m/s^2] (+ left) of each run.
    speed : float
        [m/s]
    duration, dt : float
        [s]
    substeps : int
        RK4 steps per sample (the 14-DOF car's wheel-spin modes need h <= 0.01 s).
    measured : sequence of str

    Returns
    -------
    list of dict
    """
    from camber.codegen.trim import steady_turn

    t = np.arange(0.0, duration + 0.5 * dt, dt)
    runs = []
    for ay in lateral_accelerations:
        trim = steady_turn(cm, speed, lateral_acceleration=float(ay), params=dict(truth or {}))
        inputs = {n: np.full(t.size, trim.u[i]) for i, n in enumerate(cm.input_names) if trim.u[i] != 0.0}
        res = simulate(cm, t, inputs, x0=trim.x, params=dict(truth or {}), substeps=substeps)
        runs.append({"name": f"circle a_y = {ay:g} m/s^2", "t": t, "inputs": inputs,
                     "measurements": _record(cm, res, measured), "x0": trim.x.copy()})
    return runs


def _check_truth(cm: CompiledModel, truth: Mapping[str, float], parameters: Sequence[str]) -> None:
    for k in list(truth) + list(parameters):
        if k not in cm.parameter_names:
            raise one_of("parameter", k, cm.parameter_names, context=f"model '{cm.name}'", sort=False)


def identify_single_track(cm: CompiledModel, *, truth: Mapping[str, float] = SINGLE_TRACK_TRUTH,
                          sigma: Mapping[str, float] = SINGLE_TRACK_SIGMA, seed: int | None = 0,
                          parameters: Sequence[str] = ("C_f", "C_r", "I_z"), runs: list | None = None,
                          **options) -> HandlingIdentification:
    """Problem 1: cornering stiffnesses and yaw inertia of the linear single track.

    Parameters
    ----------
    cm : CompiledModel
        ``camber.compiled('single_track', tyre_model='linear')[0]``.
    truth : dict
        Values [SI] the data are simulated with (:data:`SINGLE_TRACK_TRUTH`).
    sigma : dict
        Noise per measured signal (:data:`SINGLE_TRACK_SIGMA`: r [rad/s], a_y [m/s^2], v_x [m/s]).
    seed : int or None
        Noise seed; None: noise-free data.
    parameters : sequence of str
        Estimated (start: the model's defaults).
    runs : list, optional
        Noise-free runs to reuse (default :func:`steer_runs` with ``truth``).
    **options
        Passed to :func:`~.estimation.estimate` (``N``, ``substeps``, ``start`` ...).
    """
    _check_truth(cm, truth, parameters)
    clean = runs if runs is not None else steer_runs(cm, truth, measured=tuple(sigma))
    data = add_noise(clean, sigma, seed)
    res = estimate(cm, data, parameters, list(sigma), sigma, **options)
    return HandlingIdentification(res, dict(truth), data, dict(sigma))


def identify_roll(cm: CompiledModel, *, truth: Mapping[str, float] = ROLL_TRUTH,
                  sigma: Mapping[str, float] = ROLL_SIGMA, seed: int | None = 0,
                  parameters: Sequence[str] = ("h_cg", "K_sf", "K_sr"),
                  lateral_accelerations: Sequence[float] = (2.0, 4.0), runs: list | None = None,
                  **options) -> HandlingIdentification:
    """Problem 2: CG height and roll stiffness from steady-state circles.

    Parameters
    ----------
    cm : CompiledModel
        ``camber.compiled('full_car_14dof')[0]``.
    truth : dict
        :data:`ROLL_TRUTH`.
    sigma : dict
        Noise per measured signal; its keys are the measured signals (default
        :data:`ROLL_SIGMA`: roll angle phi [rad], a_y [m/s^2], yaw rate r [rad/s] and the four
        wheel loads [N]; leave the loads out to see the rank drop).
    seed : int or None
    parameters : sequence of str
    lateral_accelerations : sequence of float
        One circle run each [m/s^2].
    runs : list, optional
        Noise-free runs to reuse (default :func:`circle_runs`).
    **options
        Passed to :func:`~.estimation.estimate` (default ``steady=True``: each run as its
        equilibrium; ``steady=False`` fits it by multiple shooting with ``substeps=5``).
    """
    _check_truth(cm, truth, parameters)
    clean = runs if runs is not None else circle_runs(cm, truth, lateral_accelerations=lateral_accelerations,
                                                      measured=tuple(sigma))
    data = add_noise(clean, sigma, seed)
    options.setdefault("substeps", 5)
    options.setdefault("steady", True)
    res = estimate(cm, data, parameters, list(sigma), sigma, **options)
    return HandlingIdentification(res, dict(truth), data, dict(sigma))


def identify_tyre_scaling(cm: CompiledModel, *, truth: Mapping[str, float] = TYRE_TRUTH,
                          sigma: Mapping[str, float] = TYRE_SIGMA, seed: int | None = 0,
                          parameters: Sequence[str] = tuple(TYRE_TRUTH), step_amplitude: float = 0.05,
                          sine_amplitude: float = 0.04, runs: list | None = None,
                          **options) -> HandlingIdentification:
    """Problem 3: Magic Formula scaling factors LKY and LMUY of the front and rear axle tyres.

    Parameters
    ----------
    cm : CompiledModel
        ``camber.compiled('single_track', tyre_model='axle')[0]``: the .tir coefficients are
        model parameters prefixed by axle (``front_LKY`` ...).
    truth : dict
        :data:`TYRE_TRUTH`.
    sigma : dict
        :data:`TYRE_SIGMA`.
    seed : int or None
    parameters : sequence of str
    step_amplitude, sine_amplitude : float
        Road-wheel steer [rad] of the ISO 7401 step and sine runs at 80 km/h: large enough that
        the front axle nears its friction limit (otherwise LMUY would be unidentifiable: the rank
        test says so).
    runs : list, optional
    **options
        Passed to :func:`~.estimation.estimate`.
    """
    _check_truth(cm, truth, parameters)
    clean = runs if runs is not None else steer_runs(cm, truth, step_amplitude=step_amplitude,
                                                     sine_amplitude=sine_amplitude, measured=tuple(sigma))
    data = add_noise(clean, sigma, seed)
    res = estimate(cm, data, parameters, list(sigma), sigma, **options)
    return HandlingIdentification(res, dict(truth), data, dict(sigma))


def roll_stiffness(result: EstimationResult, cm: CompiledModel, params=None) -> tuple[float, float]:
    """Suspension roll stiffness of the 14-DOF car from estimated spring rates, with its std.

    ``K_phi = (K_sf + K_sr) w^2 / 2`` [N m/rad] (seed 002 eq. (7): each corner's spring at
    ``y = -+ w/2``; the tyres in series are left out), ``w`` the track width; the standard
    deviation propagates the covariance of (K_sf, K_sr).

    Returns
    -------
    (float, float)
        K_phi and its standard deviation [N m/rad]; NaN when a spring rate is unidentifiable.
    """
    for n in ("K_sf", "K_sr"):
        if n not in result.names:
            raise one_of("estimated parameter", n, result.names, context="roll_stiffness", sort=False)
    w = float(cm.parameter_vector(params)[cm.parameter_names.index("w")])
    i, j = result.names.index("K_sf"), result.names.index("K_sr")
    v = result.values
    g = 0.5 * w ** 2
    var = g ** 2 * (result.covariance[i, i] + result.covariance[j, j] + 2 * result.covariance[i, j])
    return g * (v["K_sf"] + v["K_sr"]), float(np.sqrt(var)) if np.isfinite(var) else float("nan")
