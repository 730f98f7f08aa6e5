"""Active suspension by optimisation: PID / pitch-moment-rejection gain tuning, LQR and MPC.

Seed 002 (Ahmad, Hudha, Harun, "Pneumatically actuated active suspension system for reducing
vehicle dive and squat", Jurnal Mekanikal 28, 2009) controls body heave and pitch of its 14-DOF car
with hand-tuned PID loops (eqs. 39-45, Table 3) and a pitch-moment-rejection feed-forward
(eqs. 46-52), judged by the PTP and RMS of pitch angle, pitch rate, body vertical acceleration and
body vertical displacement in sudden braking and full throttle (Tables 4-5).  This module replaces
the hand tuning and adds two model-based controllers, all bound to a model by role:

* :func:`tune_gains` - the controller gains (model parameters, e.g. ``kp_heave`` ... ``lambda_pmr``)
  minimising a weighted sum of the RMS criteria, each divided by its value for a reference run
  (normally the passive car), plus an actuator-effort term (without it the optimum is the largest
  gain allowed: the Table 3 gains are small next to the passive springs, digest section 2.12).
  Single shooting: the whole run is one CasADi graph (the RK4 step of
  :func:`camber.codegen.integrators.step_function` accumulated by ``mapaccum``, inputs sampled as
  :func:`~camber.codegen.simulate.simulate` samples them), so IPOPT gets the exact gradient of the
  objective with respect to the gains (reverse mode through the trajectory; limited-memory
  Hessian).  A derivative-free search would need 10^2-10^3 runs for 6-7 gains; the gradient costs
  about three runs.
* :func:`care` / :func:`lqr` - the continuous algebraic Riccati equation
  ``A'P + PA - PBR^-1B'P + Q = 0`` solved with NumPy: the stable invariant subspace of the
  Hamiltonian ``[[A, -BR^-1B'], [-Q, -A']]`` (Laub 1979), refined by Newton-Kleinman iterations
  (Kleinman 1968; each a Lyapunov equation solved by Kronecker products).
* :func:`ride_model` - the model linearised at straight running on its ride states (roles heave,
  pitch/roll angle and rate, wheel height and vertical speed) with the actuator forces (role
  actuator_force) as inputs and the longitudinal acceleration's effect on the ride as a
  disturbance column ``E`` (identified by a slip perturbation: the ride equations see the
  longitudinal motion only through a_x, seed 002 eqs. 25-26).
* :func:`feedback_loop` - a new :class:`~camber.codegen.compiled.CompiledModel`: the plant with
  ``F = F_ext - K (x - x_ref) - K_i z`` on its actuator inputs (z the integrals of chosen states),
  composed like :func:`camber.codegen.driver.close_loop`.
* :func:`run_mpc` - receding-horizon control on the linear ride model with actuator force and rate
  limits (:class:`camber.ocp.synthesis.OptimalControl`, multiple shooting, warm starts), the
  measured a_x held over the horizon, the plant advanced by :func:`simulate` between solves.

Conventions: SI units; ISO 8855 axes (x forward, z up, pitch + nose down); an actuator force is +
when it pushes body and wheel apart; wheel order FL FR RL RR.
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from camber.codegen.compiled import CompiledModel
from camber.codegen.compose import composed_functions
from camber.codegen.integrators import step_function
from camber.codegen.simulate import SimulationResult, simulate
from camber.symbolic.errors import CamberError
from camber.symbolic.interface import Interface, Port

__all__ = ["RIDE_ROLES", "CRITERIA", "care", "are_residual", "lqr", "lyapunov", "ride_states", "actuator_inputs",
           "RideModel", "ride_model", "bryson_weights", "feedback_loop", "seed002_test_inputs", "ride_rms",
           "TuningResult", "tune_gains", "gain_objective", "MpcResult", "run_mpc", "linear_model"]

#: state roles of the ride subsystem, in the order the ride model keeps them
RIDE_ROLES = ("heave", "pitch_angle", "roll_angle", "wheel_height", "vertical_speed", "pitch_rate", "roll_rate",
              "wheel_vertical_speed")
#: seed 002's criteria (Tables 4-5): name -> (kind, role)
CRITERIA = {"pitch_angle": ("state", "pitch_angle"), "pitch_rate": ("state", "pitch_rate"),
            "body_acceleration": ("output", "vertical_acceleration"), "body_displacement": ("state", "heave")}
_WHEELS = ("FL", "FR", "RL", "RR")


# ------------------------------------------------------------------------------------------------
# Riccati
# ------------------------------------------------------------------------------------------------

def _check_lq(A, B, Q, R):
    A, B, Q, R = (np.atleast_2d(np.asarray(M, float)) for M in (A, B, Q, R))
    n, m = A.shape[0], B.shape[1]
    if A.shape != (n, n) or B.shape[0] != n or Q.shape != (n, n) or R.shape != (m, m):
        raise CamberError(f"care: shapes A {A.shape}, B {B.shape}, Q {Q.shape}, R {R.shape} do not agree")
    if not all(np.all(np.isfinite(M)) for M in (A, B, Q, R)):
        raise CamberError("care: A, B, Q and R must be finite")
    if np.min(np.linalg.eigvalsh(0.5 * (R + R.T))) <= 0:
        raise CamberError("care: R must be symmetric positive definite")
    return A, B, 0.5 * (Q + Q.T), 0.5 * (R + R.T)


def lyapunov(A: np.ndarray, C: np.ndarray) -> np.ndarray:
    """X with ``A' X + X A + C = 0`` (Kronecker form; fine for the few tens of states here).

    Parameters
    ----------
    A : (n, n) array
        A Hurwitz matrix.
    C : (n, n) array
        Symmetric right-hand side.
    """
    n = A.shape[0]
    I = np.eye(n)
    # vec(A'X + XA) = (I kron A' + A' kron I) vec(X) (column-major vec)
    L = np.kron(I, A.T) + np.kron(A.T, I)
    X = np.linalg.solve(L, -C.reshape(-1, order="F")).reshape(n, n, order="F")
    return 0.5 * (X + X.T)


def are_residual(A, B, Q, R, P) -> float:
    """Relative residual ``||A'P + PA - PBR^-1B'P + Q||_F / max(||Q||_F, ||A'P + PA||_F)``."""
    A, B, Q, R = _check_lq(A, B, Q, R)
    P = np.asarray(P, float)
    res = A.T @ P + P @ A - P @ B @ np.linalg.solve(R, B.T @ P) + Q
    return float(np.linalg.norm(res) / max(np.linalg.norm(Q), np.linalg.norm(A.T @ P + P @ A), 1e-300))


def care(A, B, Q, R, refine: int = 4) -> np.ndarray:
    """The stabilising solution P of the continuous algebraic Riccati equation
    ``A'P + PA - P B R^-1 B' P + Q = 0`` (NumPy only).

    The n stable eigenvectors ``[U1; U2]`` of the Hamiltonian ``H = [[A, -G], [-Q, -A']]``,
    ``G = B R^-1 B'``, give ``P = U2 U1^-1`` (Laub 1979); Newton-Kleinman steps (Kleinman 1968:
    ``(A - GP_k)' P_k+1 + P_k+1 (A - GP_k) + Q + P_k G P_k = 0``) then polish it to round-off.

    Parameters
    ----------
    A : (n, n) array
    B : (n, m) array
    Q : (n, n) array
        Symmetric positive semi-definite state weight.
    R : (m, m) array
        Symmetric positive definite input weight.
    refine : int
        Newton-Kleinman steps after the eigenvector solution.

    Returns
    -------
    (n, n) numpy.ndarray
        Symmetric P; ``A - B R^-1 B' P`` is Hurwitz.

    Raises
    ------
    CamberError
        When (A, B) is not stabilisable or (Q, A) has unobservable modes on the imaginary axis (the
        Hamiltonian has no n stable eigenvalues or U1 is singular).
    """
    A, B, Q, R = _check_lq(A, B, Q, R)
    n = A.shape[0]
    G = B @ np.linalg.solve(R, B.T)
    H = np.block([[A, -G], [-Q, -A.T]])
    w, V = np.linalg.eig(H)
    stable = np.argsort(w.real)[:n]
    if not np.all(w.real[stable] < 0) or np.any(np.abs(w.real[stable]) < 1e-12 * max(1.0, np.abs(w).max())):
        raise CamberError("care: the Hamiltonian has eigenvalues on the imaginary axis ((A, B) not stabilisable "
                          "or (Q, A) not detectable)")
    U1, U2 = V[:n, stable], V[n:, stable]
    if np.linalg.cond(U1) > 1e12:
        raise CamberError("care: no stabilising solution ((A, B) not stabilisable)")
    P = np.real(np.linalg.solve(U1.T, U2.T).T)
    P = 0.5 * (P + P.T)
    for _ in range(int(refine)):
        Acl = A - G @ P
        if np.max(np.linalg.eigvals(Acl).real) >= 0:
            break
        P_new = lyapunov(Acl, Q + P @ G @ P)
        if not np.all(np.isfinite(P_new)):
            break
        P = P_new
    return P


def lqr(A, B, Q, R) -> tuple[np.ndarray, np.ndarray]:
    """Continuous LQR: ``u = -K x`` minimising ``int (x'Qx + u'Ru) dt``.

    Returns
    -------
    K : (m, n) array
        ``R^-1 B' P``.
    P : (n, n) array
        :func:`care`'s solution (the cost-to-go is x'Px).
    """
    A, B, Q, R = _check_lq(A, B, Q, R)
    P = care(A, B, Q, R)
    return np.linalg.solve(R, B.T @ P), P


# ------------------------------------------------------------------------------------------------
# the ride subsystem, by role
# ------------------------------------------------------------------------------------------------

def ride_states(cm: CompiledModel) -> list[str]:
    """The model's ride states (roles :data:`RIDE_ROLES`, wheels in FL FR RL RR order), coordinates first.

    Raises
    ------
    CamberError
        When the model has no heave or no pitch_angle state.
    """
    iface = cm.interface
    for role in ("heave", "pitch_angle", "vertical_speed", "pitch_rate"):
        if not iface.has("state", role):
            raise CamberError(f"active suspension: model '{cm.name}' has no state with role {role} "
                              f"(its states: {', '.join(sorted(set(iface.roles('state')))) or 'none'})")
    out = []
    for role in RIDE_ROLES:
        names = iface.names("state", role)
        names.sort(key=lambda n: _WHEELS.index(iface.states[n].wheel) if iface.states[n].wheel in _WHEELS else -1)
        out += names
    return out


def actuator_inputs(cm: CompiledModel) -> list[str]:
    """The model's actuator_force inputs, FL FR RL RR.

    Raises
    ------
    CamberError
        When it has none (a passive model without actuators).
    """
    names = cm.interface.names("input", "actuator_force")
    if not names:
        raise CamberError(f"active suspension: model '{cm.name}' has no input with role actuator_force "
                          f"(its inputs: {cm.interface.summary('input') or 'none'})")
    return sorted(names, key=lambda n: _WHEELS.index(cm.interface.inputs[n].wheel)
                  if cm.interface.inputs[n].wheel in _WHEELS else 9)


@dataclass
class RideModel:
    """The ride subsystem linearised at straight running: ``x' = A x + B F + E a_x``.

    Attributes
    ----------
    A : (n, n) array   [1/s]
    B : (n, m) array   per unit actuator force [SI/N]
    E : (n,) array     per unit longitudinal acceleration a_x [SI / (m/s^2)]
    states : list of str      ride state names (x is their deviation from ``x_ref``)
    inputs : list of str      actuator input names
    x_ref : (n,) array        their values at straight running
    x0 : array                the full plant state at straight running
    speed : float             [m/s]
    """

    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    states: list
    inputs: list
    x_ref: np.ndarray
    x0: np.ndarray
    speed: float


def _straight(cm: CompiledModel, speed: float, params=None) -> np.ndarray:
    from camber.codegen.trim import straight_running

    return np.asarray(straight_running(cm, speed, params=params), float)


def ride_model(cm: CompiledModel, speed: float, params=None, slip: float = 0.02) -> RideModel:
    """Linearise the ride states of ``cm`` at straight running at ``speed`` (exact CasADi Jacobians).

    ``E`` is the ride states' response to the longitudinal acceleration (output role
    longitudinal_acceleration): the wheel spins (role wheel_spin) are lowered by ``slip`` times
    their rolling value, which brakes the tyres, and ``E = d(ride rates) / d(a_x)`` from the two
    evaluations (the ride equations see the longitudinal motion only through a_x, seed 002
    eqs. 25-26: pitch ``- m_s a_x c``; linear, so the difference quotient is exact).

    Parameters
    ----------
    cm : CompiledModel
        A plant with actuator_force inputs.
    speed : float
        [m/s].
    params : dict or array_like, optional
        Parameter overrides.
    slip : float
        Relative spin reduction of the perturbation [-].
    """
    if not (np.isfinite(speed) and speed > 0):
        raise CamberError(f"ride_model: speed must be positive [m/s], got {speed!r}")
    states, inputs = ride_states(cm), actuator_inputs(cm)
    p = cm.parameter_vector(params)
    x0 = _straight(cm, speed, p)
    u0 = np.zeros(cm.n_inputs)
    Af, Bf = cm.linearize(x0, u0, p)
    ix = [cm.state_names.index(n) for n in states]
    iu = [cm.input_names.index(n) for n in inputs]
    A, B = Af[np.ix_(ix, ix)], Bf[np.ix_(ix, iu)]
    E = np.zeros(len(ix))
    ax_name = cm.interface.names("output", "longitudinal_acceleration")
    spins = cm.interface.names("state", "wheel_spin")
    if ax_name and spins:
        x1 = x0.copy()
        for n in spins:
            x1[cm.state_names.index(n)] *= 1.0 - slip
        iy = cm.output_names.index(ax_name[0])
        a0 = float(np.array(cm.outputs(x0, u0, p)).ravel()[iy])
        a1 = float(np.array(cm.outputs(x1, u0, p)).ravel()[iy])
        f0 = np.array(cm.rhs(x0, u0, p)).ravel()[ix]
        f1 = np.array(cm.rhs(x1, u0, p)).ravel()[ix]
        if abs(a1 - a0) > 1e-9:
            E = (f1 - f0) / (a1 - a0)
    return RideModel(A, B, E, states, inputs, x0[ix].copy(), x0, float(speed))


def bryson_weights(cm: CompiledModel, states: Sequence[str], *, heave: float = 0.005, pitch: float = 0.002,
                   roll: float = 0.005, heave_rate: float = 0.05, pitch_rate: float = 0.02, roll_rate: float = 0.05,
                   wheel: float = 0.05, wheel_rate: float = 1.0) -> np.ndarray:
    """Diagonal LQR state weight by Bryson's rule, ``Q_ii = 1 / x_max,i^2`` with the acceptable
    excursion of each ride state by role.

    Parameters
    ----------
    heave, roll, wheel : float
        Acceptable body heave, roll [m, rad] and wheel height [m].
    pitch : float
        Acceptable pitch [rad].
    heave_rate, pitch_rate, roll_rate, wheel_rate : float
        Acceptable rates [m/s, rad/s].
    """
    scale = {"heave": heave, "pitch_angle": pitch, "roll_angle": roll, "wheel_height": wheel,
             "vertical_speed": heave_rate, "pitch_rate": pitch_rate, "roll_rate": roll_rate,
             "wheel_vertical_speed": wheel_rate}
    q = []
    for n in states:
        role = cm.interface.states[n].role
        if role not in scale:
            raise CamberError(f"bryson_weights: state '{n}' has role {role}, not a ride role")
        q.append(1.0 / scale[role] ** 2)
    return np.diag(q)


# ------------------------------------------------------------------------------------------------
# composed models
# ------------------------------------------------------------------------------------------------

def _functions(x, u, p, xdot, y, nu_pos):
    io = (["x", "u", "p"],)
    n = x.numel()
    zero = ca.SX.zeros(nu_pos) if nu_pos else ca.SX(0, 1)
    return {"rhs": ca.Function("rhs", [x, u, p], [xdot], *io, ["xdot"]),
            "jac_x": ca.Function("jac_x", [x, u, p], [ca.jacobian(xdot, x)], *io, ["A"]),
            "jac_u": ca.Function("jac_u", [x, u, p], [ca.jacobian(xdot, u)], *io, ["B"]),
            "outputs": ca.Function("outputs", [x, u, p], [y], *io, ["y"]),
            "mass_matrix": ca.Function("mass_matrix", [x, u, p], [ca.SX.eye(n)], *io, ["M"]),
            "forcing": ca.Function("forcing", [x, u, p], [xdot], *io, ["f"]),
            "contact_forcing": ca.Function("contact_forcing", [x, u, p], [xdot], *io, ["f"]),
            "input_positions": ca.Function("input_positions", [x, u, p], [zero], *io, ["position"]),
            "input_ratios": ca.Function("input_ratios", [x, u, p], [zero + 1], *io, ["ratio"])}


def linear_model(rm: RideModel, plant: CompiledModel, disturbance: str = "a_x_measured",
                 name: str = "ride_linear") -> CompiledModel:
    """The ride model as a CompiledModel ``x' = A x + B F + E d`` (the MPC's prediction model).

    States: the ride states' deviations (named and roled as in the plant); inputs: the actuator
    forces (as in the plant) and ``disturbance`` [m/s^2] (role other: the measured a_x); no
    parameters; outputs: none.
    """
    n, m = rm.A.shape[0], rm.B.shape[1]
    x, u, p = ca.SX.sym("x", n), ca.SX.sym("u", m + 1), ca.SX.sym("p", 0)
    xdot = ca.mtimes(ca.DM(rm.A), x) + ca.mtimes(ca.DM(rm.B), u[:m]) + ca.DM(rm.E) * u[m]
    fns = _functions(x, u, p, xdot, ca.SX(0, 1), m + 1)
    iface = Interface(states={s: plant.interface.states[s] for s in rm.states},
                      inputs={**{i: plant.interface.inputs[i] for i in rm.inputs},
                              disturbance: Port("other", unit="m/s^2", description="measured longitudinal "
                                                "acceleration, held over the horizon")}, outputs={})
    units = {s: plant.units.get(s, "") for s in rm.states}
    units.update({i: "N" for i in rm.inputs})
    units[disturbance] = "m/s^2"
    digest = hashlib.sha256(np.concatenate([rm.A.ravel(), rm.B.ravel(), rm.E.ravel()]).tobytes()).hexdigest()
    return CompiledModel(name, list(rm.states), list(rm.inputs) + [disturbance], [], [], 0, np.zeros(0), units,
                         fns, {"fingerprint": digest}, [], iface, n)


def feedback_loop(cm: CompiledModel, K: np.ndarray, states: Sequence[str], inputs: Sequence[str],
                  x_ref=None, integrals: Sequence[str] = (), K_i=None, name: str | None = None,
                  label: str = "lqr") -> CompiledModel:
    """A new compiled model: ``cm`` with ``F = F_ext - K (x_s - x_ref) - K_i z`` on ``inputs``.

    ``F_ext`` (the same input names) stays an input, added to the feedback; ``z`` are new states
    ``<label>_int_<state>`` with ``z' = x_s - x_ref`` of the ``integrals`` states (integral action,
    as seed 002's PID, eqs. 39-40).

    Parameters
    ----------
    cm : CompiledModel
        The plant (a native model is composed through its in-process twin).
    K : (m, n) array
        Gain on the deviations of ``states`` [N per SI unit].
    states : sequence of str
        Fed-back states (n).
    inputs : sequence of str
        Driven inputs (m), e.g. :func:`actuator_inputs`.
    x_ref : array_like, optional
        Reference values of ``states`` (default 0).
    integrals : sequence of str
        States (a subset of ``states`` or any) whose deviations are integrated.
    K_i : (m, len(integrals)) array, optional
        Gain on the integrals.
    name : str, optional
        Default ``'<model>+<label>'``.

    Returns
    -------
    CompiledModel
        States: the plant's, then the integrals (role controller_state).  Outputs: the plant's,
        with the actuator forces the plant sees.
    """
    plant = cm.vm if getattr(cm, "vm", None) is not None else cm
    K = np.atleast_2d(np.asarray(K, float))
    states, inputs, integrals = list(states), list(inputs), list(integrals)
    for s in states + integrals:
        if s not in plant.state_names:
            raise CamberError(f"feedback_loop: model '{cm.name}' has no state '{s}'")
    for i in inputs:
        if i not in plant.input_names:
            raise CamberError(f"feedback_loop: model '{cm.name}' has no input '{i}'")
    if K.shape != (len(inputs), len(states)):
        raise CamberError(f"feedback_loop: K must be {len(inputs)} x {len(states)}, got {K.shape}")
    Ki = np.zeros((len(inputs), len(integrals))) if K_i is None else np.atleast_2d(np.asarray(K_i, float))
    if integrals and Ki.shape != (len(inputs), len(integrals)):
        raise CamberError(f"feedback_loop: K_i must be {len(inputs)} x {len(integrals)}, got {Ki.shape}")
    x_ref = np.zeros(len(states)) if x_ref is None else np.asarray(x_ref, float).ravel()
    nxp, nz = plant.n_states, len(integrals)
    x = ca.SX.sym("x", nxp + nz)
    u = ca.SX.sym("u", plant.n_inputs)
    p = ca.SX.sym("p", plant.n_params)
    xp, z = x[:nxp], x[nxp:]
    xs = ca.vertcat(*[xp[plant.state_names.index(s)] for s in states]) - ca.DM(x_ref)
    fb = -ca.mtimes(ca.DM(K), xs)
    if nz:
        iref = {s: x_ref[states.index(s)] if s in states else 0.0 for s in integrals}
        zdot = ca.vertcat(*[xp[plant.state_names.index(s)] - iref[s] for s in integrals])
        fb = fb - ca.mtimes(ca.DM(Ki), z)
    else:
        zdot = ca.SX(0, 1)
    ulist = [u[k] for k in range(plant.n_inputs)]
    for j, n in enumerate(inputs):
        ulist[plant.input_names.index(n)] = u[plant.input_names.index(n)] + fb[j]
    uf = ca.vertcat(*ulist)
    functions = composed_functions(plant, x, u, p, plant_state=xp, plant_inputs=uf, plant_params=p, extra_rates=zdot)
    znames = [f"{label}_int_{s}" for s in integrals]
    iface = plant.interface
    interface = Interface(states={**iface.states, **{zn: Port("controller_state", unit=f"({plant.units.get(s, '')})*s",
                                                                 description=f"integral of the deviation of {s}")
                                                     for zn, s in zip(znames, integrals)}},
                          inputs=dict(iface.inputs), outputs=dict(iface.outputs))
    units = dict(plant.units)
    units.update({zn: f"({plant.units.get(s, '')})*s" for zn, s in zip(znames, integrals)})
    digest = hashlib.sha256((str(plant.info.get("fingerprint", plant.name)) + label
                             + np.concatenate([K.ravel(), Ki.ravel(), x_ref]).tobytes().hex()).encode()).hexdigest()
    meta = dict(plant.info, fingerprint=digest, feedback={"label": label, "states": states, "inputs": inputs,
                                                           "integrals": integrals})
    meta.pop("native", None)
    return CompiledModel(name or f"{cm.name}+{label}", list(plant.state_names) + znames, list(plant.input_names),
                         list(plant.parameter_names), list(plant.output_names), plant.n_coordinates,
                         np.array(plant.defaults, float), units, functions, meta,
                         list(plant.parameter_units) if plant.parameter_units else [], interface, plant.n_speeds)


# ------------------------------------------------------------------------------------------------
# the seed 002 tests and criteria, by role
# ------------------------------------------------------------------------------------------------

def seed002_test_inputs(cm: CompiledModel, test: str, *, pressure: float = 6.0e6, throttle_torque: float | None = None,
                        t_on: float = 0.2, rise: float = 0.05, brake_gain: Mapping[str, float] | None = None) -> dict:
    """Seed 002's sudden braking (6 MPa, Table 4) or full-step throttle (Table 5) by input role.

    Braking: every brake_torque input gets ``brake_gain[axle] * pressure`` (default
    :data:`camber.symbolic.vehicles.full_car_14dof.BRAKE_GAIN`: a 0.7 g stop, 74 % front);
    throttle: every front drive_torque input gets ``throttle_torque`` (default
    :data:`~camber.symbolic.vehicles.full_car_14dof.THROTTLE_TORQUE`, 300 N m).  Each a (1 - cos)
    step over ``rise`` [s] from ``t_on`` [s].

    Returns
    -------
    dict
        ``{input name: f(t)}`` vectorised over t [s].
    """
    from camber.symbolic.vehicles.full_car_14dof import BRAKE_GAIN, THROTTLE_TORQUE

    if test not in ("braking", "throttle"):
        raise CamberError(f"test: expected 'braking' or 'throttle', got {test!r}")
    if not (rise > 0 and np.isfinite(t_on)):
        raise CamberError(f"rise: must be positive, got {rise}")
    gain = dict(BRAKE_GAIN if brake_gain is None else brake_gain)
    torque = THROTTLE_TORQUE if throttle_torque is None else float(throttle_torque)

    def step(level):
        def f(t):
            s = np.clip((np.asarray(t, float) - t_on) / rise, 0.0, 1.0)
            return level * 0.5 * (1 - np.cos(np.pi * s))
        return f

    role = "brake_torque" if test == "braking" else "drive_torque"
    names = cm.interface.names("input", role)
    if not names:
        raise CamberError(f"seed 002 {test} test: model '{cm.name}' has no input with role {role}")
    out = {}
    for n in names:
        port = cm.interface.inputs[n]
        axle = port.axle or ("front" if (port.wheel or "F")[0] == "F" else "rear")
        if test == "braking":
            out[n] = step(gain[axle] * pressure)
        elif axle == "front":
            out[n] = step(torque)
    return out


def _criterion_name(cm: CompiledModel, crit: str) -> str:
    kind, role = CRITERIA[crit]
    return cm.find(kind, role)


def ride_rms(cm: CompiledModel, res: SimulationResult) -> dict:
    """PTP and RMS (about the initial value) of seed 002's criteria, read by role.

    Returns
    -------
    dict
        ``{'<criterion>_ptp': ..., '<criterion>_rms': ...}`` [rad, rad/s, m/s^2, m], plus
        ``actuator_rms`` [N] (RMS over time of the four actuator forces' RMS) when the model reports
        its actuator forces (output role actuator_force).
    """
    out = {}
    for crit in CRITERIA:
        y = np.asarray(res[_criterion_name(cm, crit)], float)
        d = y - y[0]
        out[f"{crit}_ptp"] = float(np.ptp(d))
        out[f"{crit}_rms"] = float(np.sqrt(np.mean(d ** 2)))
    acts = cm.interface.names("output", "actuator_force")
    if acts:
        F = np.array([res[n] for n in acts])
        out["actuator_rms"] = float(np.sqrt(np.mean(F ** 2)))
        out["actuator_peak"] = float(np.max(np.abs(F)))
    return out


# ------------------------------------------------------------------------------------------------
# gain tuning: single shooting with exact gradients
# ------------------------------------------------------------------------------------------------

@dataclass
class TuningResult:
    """Tuned gains and the objective.

    Attributes
    ----------
    gains : dict          tuned parameter values [SI]
    initial : dict        the starting values
    objective, initial_objective : float   [-]
    status : str          IPOPT's return status
    iterations : int
    solve_time, build_time : float          [s]
    gradient : numpy.ndarray                objective gradient w.r.t. the gains at the start [1/SI]
    """

    gains: dict
    initial: dict
    objective: float
    initial_objective: float
    status: str
    iterations: int
    solve_time: float
    build_time: float
    gradient: np.ndarray = field(default_factory=lambda: np.zeros(0))


def _objective_graph(cm: CompiledModel, runs, gains: Sequence[str], weights: Mapping[str, float],
                     references: Sequence[Mapping[str, float]], effort: float, effort_scale: float, p0):
    """MX graph J(s): the gains are ``s * g0`` (``g0`` their values in p0, or 1 where 0)."""
    model = cm.vm if getattr(cm, "vm", None) is not None else cm
    step = step_function(model, "rk4")
    p0 = np.asarray(p0, float)
    ig = [model.parameter_names.index(g) for g in gains]
    g0 = np.array([p0[i] if p0[i] != 0 else 1.0 for i in ig])
    s = ca.MX.sym("s", len(gains))
    P = ca.MX(ca.DM(p0))
    for k, i in enumerate(ig):
        P[i] = s[k] * g0[k]
    J = 0
    crit_idx = {c: _criterion_name(model, c) for c in CRITERIA}
    acts = model.interface.names("output", "actuator_force")
    for (x0, t, inputs), ref in zip(runs, references):
        h = float(t[1] - t[0])
        n = t.size - 1
        tk = t[:-1]
        grid = np.hstack([_samples(model, inputs, t), _samples(model, inputs, tk + h / 2)])
        U, Um = grid[:, : n + 1], grid[:, n + 1:]
        acc = step.mapaccum("traj", n)
        X = acc(ca.DM(x0), ca.DM(U[:, :-1]), ca.DM(Um), ca.DM(U[:, 1:]), P, h)
        X = ca.horzcat(ca.DM(x0), X)
        Y = model.outputs.map(n + 1)(X, ca.DM(U), P)
        for c, w in weights.items():
            if w == 0:
                continue
            kind, _ = CRITERIA[c]
            nm = crit_idx[c]
            row = X[model.state_names.index(nm), :] if kind == "state" else Y[model.output_names.index(nm), :]
            d = row - row[0]
            J = J + w * ca.sqrt(ca.sumsqr(d) / (n + 1)) / ref[f"{c}_rms"]
        if effort and acts:
            F = ca.vertcat(*[Y[model.output_names.index(a), :] for a in acts])
            J = J + effort * ca.sqrt(ca.sumsqr(F) / F.numel()) / effort_scale
    return s, g0, J


def _samples(cm, inputs, times):
    out = np.zeros((cm.n_inputs, times.size))
    for name, spec in (inputs or {}).items():
        i = cm.input_names.index(name)
        out[i] = np.asarray(spec(times), float) if callable(spec) else np.broadcast_to(np.asarray(spec, float),
                                                                                        times.shape)
    return out


def gain_objective(cm: CompiledModel, runs, gains: Mapping[str, float], weights: Mapping[str, float],
                   references: Sequence[Mapping[str, float]], effort: float = 0.0, effort_scale: float = 1000.0,
                   params=None) -> float:
    """The tuning objective of :func:`tune_gains` evaluated through :func:`simulate` (an independent
    path: the same quantity as the single-shooting graph).

    ``J = sum_runs [ sum_c w_c rms_c / rms_c,ref + effort * rms(F_act) / effort_scale ]``.
    """
    p = np.array(cm.parameter_vector(params), float)
    for g, v in gains.items():
        p[cm.parameter_names.index(g)] = v
    J = 0.0
    for (x0, t, inputs), ref in zip(runs, references):
        res = simulate(cm, t, inputs, x0, p)
        m = ride_rms(cm, res)
        J += sum(w * m[f"{c}_rms"] / ref[f"{c}_rms"] for c, w in weights.items())
        if effort and "actuator_rms" in m:
            J += effort * m["actuator_rms"] / effort_scale
    return float(J)


def tune_gains(cm: CompiledModel, gains: Sequence[str], runs, references: Sequence[Mapping[str, float]],
               weights: Mapping[str, float] | None = None, effort: float = 5.0, effort_scale: float = 1000.0,
               bounds: tuple[float, float] = (0.0, 20.0), params=None, max_iter: int = 40) -> TuningResult:
    """Tune controller gains (model parameters) by single shooting with exact gradients (IPOPT).

    Parameters
    ----------
    cm : CompiledModel
        The controlled model (e.g. ``full_car_14dof(control='pid')``).
    gains : sequence of str
        The parameters tuned (e.g. ``kp_heave ... kd_pitch``, ``lambda_pmr``).
    runs : sequence of (x0, t, inputs)
        The manoeuvres: start state, uniform sample times [s] (the RK4 step is their spacing),
        ``{input name: f(t) | constant}``.
    references : sequence of dict
        :func:`ride_rms` of a reference run per manoeuvre (normally the passive car): each RMS
        criterion is divided by its reference value.
    weights : dict, optional
        ``{criterion: weight}`` over :data:`CRITERIA` (default 1 each).
    effort : float
        Weight of the actuator-force RMS (divided by ``effort_scale`` [N]).
    bounds : (float, float)
        Bounds of each gain as a multiple of its starting value (a gain starting at 0: absolute).
    params : dict or array_like, optional
        Parameter overrides (the starting gains included).
    max_iter : int
        IPOPT iterations.

    Returns
    -------
    TuningResult
        The better of the optimum and the start (never worse than the starting gains).
    """
    weights = dict.fromkeys(CRITERIA, 1.0) if weights is None else dict(weights)
    for c in weights:
        if c not in CRITERIA:
            raise CamberError(f"weights: unknown criterion '{c}' (criteria: {', '.join(CRITERIA)})")
    for g in gains:
        if g not in cm.parameter_names:
            raise CamberError(f"gains: model '{cm.name}' has no parameter '{g}'")
    if len(references) != len(runs):
        raise CamberError("tune_gains: one reference per run")
    lo, hi = (float(b) for b in bounds)
    if not (0 <= lo < 1 < hi):
        raise CamberError(f"bounds: need 0 <= lower < 1 < upper (multiples of the start), got {bounds}")
    p0 = np.array(cm.parameter_vector(params), float)
    t0 = time.perf_counter()
    s, g0, J = _objective_graph(cm, runs, gains, weights, references, effort, effort_scale, p0)
    fJ = ca.Function("J", [s], [J, ca.gradient(J, s)])
    solver = ca.nlpsol("tune", "ipopt", {"x": s, "f": J},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                        "ipopt.hessian_approximation": "limited-memory", "ipopt.max_iter": int(max_iter),
                        "ipopt.tol": 1e-6})
    build = time.perf_counter() - t0
    ones = np.ones(len(gains))
    J0, grad0 = (np.array(v).ravel() for v in fJ(ones))
    t1 = time.perf_counter()
    r = solver(x0=ones, lbx=lo, ubx=hi)
    solve = time.perf_counter() - t1
    st = solver.stats()
    s_opt = np.array(r["x"]).ravel()
    Jopt = float(r["f"])
    if not (np.isfinite(Jopt) and Jopt <= float(J0[0])):
        s_opt, Jopt = ones, float(J0[0])
    return TuningResult({g: float(v * k) for g, v, k in zip(gains, s_opt, g0)},
                        {g: float(p0[cm.parameter_names.index(g)]) for g in gains}, Jopt, float(J0[0]),
                        str(st.get("return_status", "")), int(st.get("iter_count", 0)), solve, build,
                        grad0 / g0)


# ------------------------------------------------------------------------------------------------
# MPC
# ------------------------------------------------------------------------------------------------

@dataclass
class MpcResult:
    """A receding-horizon run.

    Attributes
    ----------
    run : SimulationResult     the stitched closed-loop plant trajectory
    forces : dict              actuator input name -> force at the run's samples [N] (piecewise linear)
    solve_times : list         [s] per solve
    iterations : list          IPOPT iterations per solve
    statuses : list of str
    build_time : float         [s]
    warm_starts : int          solves started from the previous solution's multipliers
    """

    run: SimulationResult
    forces: dict
    solve_times: list
    iterations: list
    statuses: list
    build_time: float
    warm_starts: int


@dataclass
class MpcProblem:
    """The receding-horizon OCP of :func:`run_mpc`, built once (its NLP re-solved every interval).

    Attributes
    ----------
    ocp : OptimalControl        on the linear ride model (:func:`linear_model`)
    forces : list               the actuator-force control signals
    x_measured : Signal         NLP parameter: the measured ride deviation x(0)
    force_now : list            NLP parameters: the forces applied now (F(0) = force_now; None
                                when ``hold_force`` is False and F(0) is free)
    disturbance : str           the linear model's a_x input (fixed, set per solve)
    K, P : arrays               the LQR gain and cost-to-go of the same Q, R (P is the terminal cost)
    build_time : float          [s]
    """

    ocp: object
    forces: list
    x_measured: object
    force_now: list | None
    disturbance: str
    K: np.ndarray
    P: np.ndarray
    build_time: float


def mpc_problem(cm: CompiledModel, rm: RideModel, *, interval: float = 0.02, N: int = 10, Q=None, R=None,
                force_limit: float = 3000.0, rate_limit: float = 3.0e4, hold_force: bool = True) -> MpcProblem:
    """The OCP each step of :func:`run_mpc` solves (see there); ``hold_force=False`` leaves F(0)
    free (then, with limits that are not reached, the OCP is the LQR problem: its optimum is
    ``J = x0' P x0`` with ``F = -K x``, up to the grid's discretisation error).

    Parameters
    ----------
    interval : float
        Grid step h [s] (the horizon is N h).
    force_limit, rate_limit : float
        [N], [N/s].
    """
    from camber.ocp.synthesis import MultipleShooting, OptimalControl

    if not (interval > 0 and N >= 2 and force_limit > 0 and rate_limit > 0):
        raise CamberError("run_mpc: interval, force_limit and rate_limit must be positive, N >= 2")
    n, m = rm.A.shape[0], rm.B.shape[1]
    Q = bryson_weights(cm, rm.states) if Q is None else np.asarray(Q, float)
    R = np.eye(m) / 2000.0 ** 2 if R is None else np.asarray(R, float)
    K, P = lqr(rm.A, rm.B, Q, R)
    lin = linear_model(rm, cm)
    t0 = time.perf_counter()
    ocp = OptimalControl(lin, T=N * interval)
    F = [ocp.control(a, scale=force_limit) for a in rm.inputs]
    for j, s in enumerate(rm.states):
        ocp.state(s, scale=float(1.0 / np.sqrt(Q[j, j])))
    xq = ocp.parameter("x_measured", np.zeros(n))
    uq = [ocp.parameter(f"F_now_{a}", 0.0) for a in rm.inputs] if hold_force else None
    dist = lin.input_names[-1]
    ocp.fix(dist, 0.0)
    ocp.subject_to(ocp.at_t0(ocp.x) == xq, label="measured state")
    for j, f_ in enumerate(F):
        if hold_force:
            ocp.subject_to(ocp.at_t0(f_) == uq[j], label=f"{f_.name} now")
        ocp.subject_to(ocp.bounded(-force_limit, f_, force_limit), label=f"{f_.name} force limit")
        ocp.subject_to(ocp.bounded(-rate_limit, ocp.rate(f_), rate_limit), label=f"{f_.name} rate limit")
    xs, us = ocp.x.expr, ca.vertcat(*[f_.expr for f_ in F])
    stage = ocp.signal(ca.bilin(ca.DM(Q), xs, xs) + ca.bilin(ca.DM(R), us, us), "stage cost")
    xf = ocp.at_tf(ocp.x).expr
    ocp.minimize(ocp.integral(stage) + ocp.signal(ca.bilin(ca.DM(P), xf, xf), "terminal cost"))
    ocp.method(MultipleShooting(N=N, substeps=2))
    ocp.build()
    return MpcProblem(ocp, F, xq, uq, dist, K, P, time.perf_counter() - t0)


def run_mpc(cm: CompiledModel, rm: RideModel, inputs: Mapping[str, Callable], duration: float, *,
            dt: float = 0.005, interval: float = 0.02, N: int = 10, Q=None, R=None, force_limit: float = 3000.0,
            rate_limit: float = 3.0e4, params=None, x0=None,
            progress: Callable[[str], None] | None = None) -> MpcResult:
    """Receding-horizon control of the plant ``cm``'s actuator forces on the linear ride model.

    Every ``interval`` [s] the OCP ``min int_0^T (x'Qx + F'RF) dt + x(T)'P x(T)`` (P the LQR
    cost-to-go of :func:`care`, T = N * interval) subject to ``x' = A x + B F + E a_x`` (a_x the
    measured longitudinal acceleration, held), ``x(0)`` the measured ride deviation,
    ``F(0)`` the force applied now, ``|F| <= force_limit`` [N] and ``|F'| <= rate_limit`` [N/s]
    is solved (multiple shooting, piecewise-linear forces; warm-started from the previous solution);
    the force ramps to the plan's value at ``interval`` while the plant runs (RK4, step ``dt``).

    Parameters
    ----------
    cm : CompiledModel
        The plant (passive suspension with actuator_force inputs).
    rm : RideModel
        :func:`ride_model` of the plant.
    inputs : dict
        The manoeuvre's other inputs ``{name: f(t)}``.
    duration : float
        [s].
    Q, R : array_like, optional
        Weights (default :func:`bryson_weights` and ``I / 2000^2``).
    x0 : array_like, optional
        Plant start state (default ``rm.x0``).
    """
    if not (interval > 0 and dt > 0 and duration > 0 and N >= 2 and force_limit > 0 and rate_limit > 0):
        raise CamberError("run_mpc: duration, dt, interval, force_limit and rate_limit must be positive, N >= 2")
    sub = int(round(interval / dt))
    if sub < 1 or abs(sub * dt - interval) > 1e-9 * interval:
        raise CamberError(f"run_mpc: interval {interval} s must be a multiple of dt {dt} s")
    m = rm.B.shape[1]
    mp = mpc_problem(cm, rm, interval=interval, N=N, Q=Q, R=R, force_limit=force_limit, rate_limit=rate_limit)
    ocp, F, xq, uq, dist, build = mp.ocp, mp.forces, mp.x_measured, mp.force_now, mp.disturbance, mp.build_time

    p = np.array(cm.parameter_vector(params), float)
    x = np.array(rm.x0 if x0 is None else x0, float)
    ix = [cm.state_names.index(s) for s in rm.states]
    iu = [cm.input_names.index(a) for a in rm.inputs]
    ax_out = cm.interface.names("output", "longitudinal_acceleration")
    iax = cm.output_names.index(ax_out[0]) if ax_out else None
    steps = int(round(duration / interval))
    t_all = [np.array([0.0])]
    X_all = [x[:, None]]
    F_nodes = [np.zeros(m)]
    times, iters, stats_ = [], [], []
    warm, prev = 0, None
    u_now = np.zeros(m)
    for k in range(steps):
        tk = k * interval
        uvec = _samples(cm, inputs, np.array([tk]))[:, 0]
        uvec[iu] = u_now
        a_x = float(np.array(cm.outputs(x, uvec, p)).ravel()[iax]) if iax is not None else 0.0
        ocp.set_value(xq, x[ix] - rm.x_ref)
        for q_, v in zip(uq, u_now):
            ocp.set_value(q_, float(v))
        ocp.set_value(dist, a_x)
        ocp.clear_initial()
        if prev is not None:
            ocp.set_initial_from(prev)
        sol = ocp.solve()
        prev = sol
        times.append(float(sol.stats.get("solve_time", 0.0)) if isinstance(sol.stats, dict) else 0.0)
        iters.append(int(sol.stats.get("iterations", 0)) if isinstance(sol.stats, dict) else 0)
        stats_.append(str(sol.stats.get("status", "")) if isinstance(sol.stats, dict) else "")
        warm += bool(sol.stats.get("warm_start", False)) if isinstance(sol.stats, dict) else 0
        u_next = np.array([sol.sample(f_)[1][1] for f_ in F], float)
        tt = tk + dt * np.arange(sub + 1)
        seg_inputs = dict(inputs)
        for j, a in enumerate(rm.inputs):
            seg_inputs[a] = u_now[j] + (u_next[j] - u_now[j]) * (tt - tk) / interval
        res = simulate(cm, tt, seg_inputs, x, p)
        Xs = np.array([res[s] for s in cm.state_names])
        x = Xs[:, -1].copy()
        t_all.append(tt[1:])
        X_all.append(Xs[:, 1:])
        F_nodes.append(u_next)
        u_now = u_next
        if progress is not None and (k + 1) % 25 == 0:
            progress(f"MPC {tk + interval:.2f} / {duration:g} s")
    t = np.concatenate(t_all)
    tn = interval * np.arange(steps + 1)
    forces = {a: np.interp(t, tn, np.array(F_nodes)[:, j]) for j, a in enumerate(rm.inputs)}
    X = np.hstack(X_all)
    U = _samples(cm, inputs, t)
    for a in rm.inputs:
        U[cm.input_names.index(a)] = forces[a]
    Y = np.array(cm.outputs.map(t.size)(ca.DM(X), ca.DM(U), ca.DM(p)))
    data = {s: X[i] for i, s in enumerate(cm.state_names)}
    data.update({s: U[i] for i, s in enumerate(cm.input_names)})
    data.update({s: Y[i] for i, s in enumerate(cm.output_names)})
    run = SimulationResult(t, data, dict(cm.units), f"{cm.name}+mpc", "rk4",
                           {"states": list(cm.state_names), "inputs": list(cm.input_names),
                            "outputs": list(cm.output_names)})
    return MpcResult(run, forces, times, iters, stats_, build, warm)
