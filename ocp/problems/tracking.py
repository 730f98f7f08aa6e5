"""Path and speed tracking as an optimal-control problem, and nonlinear MPC in closed loop.

The tracking OCP (:func:`tracking_problem`) follows a reference :class:`~camber.codegen.paths.Path`
and a speed over a fixed horizon T from a given state x0::

    minimize   integral_0^T [ w_e e^2 + w_chi sin^2(chi - theta) + w_v (V - V_ref)^2
                              + w_delta (delta - delta_ff)^2 + w_T sum_i T_i^2 ] dt
               + T * [ w_e,f e(T)^2 + w_chi,f sin^2(chi(T) - theta(T)) ]
    subject to x' = f(x, u, p) (the compiled model), x(0) = x0, delta(0) = delta0, T_i(0) = T_i0,
               |delta| <= delta_max, |d delta / dt| <= delta_rate_max, |T_i| <= T_max

with e = ``path.lateral_error(X, Y)`` [m] (+ left of the path), theta = ``path.heading_at(X, Y)``
the path's tangent, chi = psi + atan2(v_y, v_x) the course of the reference point (so the heading
term vanishes on the path whatever the vehicle's sideslip; psi alone when the model has no lateral
speed state), V the speed, delta the front road-wheel steer angle (handwheel angle / steering ratio
on a handwheel-steered model), delta_ff = atan(L kappa) the kinematic (Ackermann) steer of the
path's curvature kappa at the rear axle (L the wheelbase), T_i the drive torques the speed
controller uses (signed: a negative torque brakes through the driveline; the brake inputs stay 0).
The steer rate is a hard bound: the controls are piecewise linear, so ``ocp.rate`` is their slope.
The initial state and initial controls are NLP parameters, so a receding-horizon controller
re-solves the same NLP (built once).

:class:`RecedingHorizon` is that controller (nonlinear MPC): every ``step`` seconds it solves the
tracking OCP over the horizon from the plant's current state (one OCP interval per step), applies
the first interval's piecewise-linear inputs, advances the plant with
:func:`camber.codegen.simulate.simulate` (RK4, the OCP's substeps), shifts the solution by one
interval (primal values and multipliers) and warm-starts the next solve from it.

Initial guesses come from the path-following driver (:func:`camber.codegen.driver.close_loop`),
simulated from the same state.

Conventions: SI units, ISO 8855 axes (x forward, y left, z up; yaw, steer and lateral deviation
+ to the left).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from camber.codegen.compiled import CompiledModel
from camber.codegen.driver import DriverParameters, close_loop, closed_loop_state
from camber.codegen.paths import Path
from camber.codegen.simulate import SimulationResult, simulate
from camber.codegen.trim import wheelbase
from camber.ocp.synthesis import MultipleShooting, OptimalControl, Solution, SolveFailed
from camber.symbolic.errors import CamberError, one_of

__all__ = ["TrackingWeights", "TrackingProblem", "tracking_problem", "driver_guess", "guess_from_driver", "RecedingHorizon",
           "MpcRun", "trajectory_result", "shift_solution", "DRIVES"]

#: which drive_torque inputs the speed control uses
DRIVES = ("rear", "front", "all", "none")


@dataclass
class TrackingWeights:
    """Weights of the tracking objective (module docstring); each term is in s (integrated over time).

    Attributes
    ----------
    lateral : float
        w_e [1/m^2] on the squared lateral error.
    course : float
        w_chi [-] on sin^2 of the course error.
    speed : float
        w_v [s^2/m^2] on the squared speed error.
    steer : float
        w_delta [1/rad^2] on the squared steer beyond the path's kinematic steer.
    torque : float
        w_T [1/(N m)^2] on each squared drive torque.
    terminal_lateral, terminal_course : float
        w_e,f [1/m^2], w_chi,f [-]: end-of-horizon weights (multiplied by T so the terms are in s).
    """

    lateral: float = 1.0
    course: float = 5.0
    speed: float = 0.1
    steer: float = 1.0
    torque: float = 1e-8
    terminal_lateral: float = 1.0
    terminal_course: float = 5.0

    def __post_init__(self):
        for k in ("lateral", "course", "speed", "steer", "torque", "terminal_lateral", "terminal_course"):
            v = getattr(self, k)
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise CamberError(f"tracking weights: {k} must be a number, got {v!r}") from None
            if not (math.isfinite(v) and v >= 0):
                raise CamberError(f"tracking weights: {k} must be finite and non-negative, got {v!r}")
            setattr(self, k, v)


@dataclass
class TrackingProblem:
    """A posed tracking OCP (:func:`tracking_problem`) and the handles a caller needs.

    Attributes
    ----------
    ocp : OptimalControl
        The problem (its NLP is built on the first solve and reused).
    cm : CompiledModel
    path : Path
    speed : float
        Reference speed [m/s].
    steer : str
        The steer input (a control) [rad].
    steer_ratio : float
        Input per road-wheel angle [-] (1 for a road-wheel steer input).
    torques : list of str
        The drive torque inputs that are controls [N m].
    x0, u0 : Signal
        NLP parameters: the initial state and the controls' initial values (``ocp.set_value``).
    lateral_error, course_error, speed_error : Signal
        e [m], sin(chi - theta) [-], V - V_ref [m/s] as signals of the problem.
    wheelbase : float
        L [m].
    """

    ocp: OptimalControl
    cm: CompiledModel
    path: Path
    speed: float
    steer: str
    steer_ratio: float
    torques: list
    x0: object
    u0: object
    lateral_error: object
    course_error: object
    speed_error: object
    wheelbase: float
    horizon: float
    N: int
    substeps: int
    params: np.ndarray = field(repr=False, default=None)

    @property
    def controls(self) -> list[str]:
        """The control inputs in the order of :attr:`u0`: the steer, then the torques."""
        return [self.steer] + list(self.torques)

    def start(self, x0, u0=None) -> None:
        """Set the initial state x0 (``cm.state_names`` order) and the controls' initial values u0
        (default: zero steer and torques) for the next solve (no rebuild), and a default initial
        guess: the states held at x0 but the position, moved on at x0's earth-axes velocity, and
        the controls held at u0 (a later ``set_initial`` / :func:`guess_from_driver` overrides it)."""
        x = np.asarray(x0, float).ravel()
        if x.size != self.cm.n_states or not np.all(np.isfinite(x)):
            raise CamberError(f"tracking: x0 needs {self.cm.n_states} finite values (the states of '{self.cm.name}'), "
                              f"got {x.size}")
        u = np.zeros(len(self.controls)) if u0 is None else np.asarray(u0, float).ravel()
        if u.size != len(self.controls):
            raise CamberError(f"tracking: u0 needs {len(self.controls)} values ({', '.join(self.controls)}), got {u.size}")
        self.ocp.set_value(self.x0, x)
        self.ocp.set_value(self.u0, u)
        # default guess: x0 held, the position moving on at the start's earth-axes velocity
        ocp = self.ocp
        m = ocp.model
        tg = self.horizon * np.arange(self.N + 1) / self.N
        rows = {n: np.full(tg.size, x[i]) for i, n in enumerate(m.state_names)}
        iface = m.interface
        names = {r: iface.names("state", r) for r in ("position_x", "position_y", "heading", "longitudinal_speed",
                                                         "lateral_speed")}
        if all(len(v) == 1 for k, v in names.items() if k != "lateral_speed") and names["longitudinal_speed"]:
            val = lambda r: x[m.state_names.index(names[r][0])] if names[r] else 0.0
            psi, vx, vy = val("heading"), val("longitudinal_speed"), val("lateral_speed")
            rows[names["position_x"][0]] += tg * (vx * math.cos(psi) - vy * math.sin(psi))
            rows[names["position_y"][0]] += tg * (vx * math.sin(psi) + vy * math.cos(psi))
        for n, v in rows.items():
            ocp.set_initial(ocp.state(n), v)
        for n, v in zip(self.controls, u):
            ocp.set_initial(ocp.input(n), float(v))


def _positive(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise CamberError(f"tracking: {name} must be a positive number, got {value!r}") from None
    if not (math.isfinite(v) and v > 0):
        raise CamberError(f"tracking: {name} must be a positive number, got {value!r}")
    return v


def _single(cm: CompiledModel, kind: str, role: str, why: str) -> str:
    names = cm.interface.names(kind, role)
    if len(names) != 1:
        found = "none" if not names else "several (" + ", ".join(names) + ")"
        raise CamberError(f"tracking: model '{cm.name}' needs one {kind} with role {role} ({why}); it has {found}")
    return names[0]


def _steer_input(cm: CompiledModel, p: np.ndarray) -> tuple[str, float]:
    """The steer control and its ratio (input per road-wheel angle)."""
    iface = cm.interface
    hand = iface.names("input", "handwheel_angle")
    if len(hand) == 1:
        ratios = np.array(cm.functions["input_ratios"](np.zeros(cm.n_states), np.zeros(cm.n_inputs), p), float).ravel()
        return hand[0], float(ratios[cm.input_names.index(hand[0])])
    front = [n for n in iface.names("input", "steer_angle") if iface.inputs[n].axle == "front"]
    if len(front) != 1:
        raise CamberError(f"tracking: model '{cm.name}' needs one handwheel_angle input or one front steer_angle "
                          f"input (the steer control); its inputs: {iface.summary('input') or 'none'}")
    return front[0], 1.0


def _torque_inputs(cm: CompiledModel, drive: str) -> list[str]:
    if drive not in DRIVES:
        raise one_of("tracking drive", drive, DRIVES, sort=False)
    if drive == "none":
        return []
    iface = cm.interface
    names = iface.names("input", "drive_torque")
    wheel_axle = {"FL": "front", "FR": "front", "RL": "rear", "RR": "rear"}
    if drive != "all":
        names = [n for n in names if (iface.inputs[n].axle or wheel_axle.get(iface.inputs[n].wheel or "")) == drive]
    if not names:
        raise CamberError(f"tracking: model '{cm.name}' has no drive_torque input on the {drive} axle (option drive; "
                          f"its inputs: {iface.summary('input') or 'none'})")
    return names


def tracking_problem(cm: CompiledModel, path: Path, speed: float, horizon: float, N: int = 30, substeps: int = 2,
                     params=None, weights: TrackingWeights | None = None, steer_limit: float = 0.5,
                     steer_rate_limit: float = 1.0, torque_limit: float = 2000.0, drive: str = "rear",
                     solver_options: dict | None = None, expand: bool | None = None) -> TrackingProblem:
    """Pose the tracking OCP (module docstring) on ``cm``; set its start with :meth:`TrackingProblem.start`.

    Parameters
    ----------
    cm : CompiledModel
        The vehicle: states with roles position_x, position_y, heading (and longitudinal_speed /
        lateral_speed for the course), a handwheel_angle or front steer_angle input, drive_torque
        inputs unless ``drive='none'``, an output ``speed`` or a state longitudinal_speed.
    path : Path
        Reference path (earth axes, m).
    speed : float
        Reference speed V_ref [m/s].
    horizon : float
        T [s].
    N : int
        Control intervals (the grid step is T / N) [-].
    substeps : int
        RK4 steps per interval (multiple shooting) [-].
    params : dict or array_like, optional
        Model parameter overrides (SI).
    weights : TrackingWeights, optional
    steer_limit : float
        |delta| bound [rad] (road-wheel angle).
    steer_rate_limit : float
        |d delta/dt| bound [rad/s] (road-wheel angle).
    torque_limit : float
        |T_i| bound [N m] of each drive torque control.
    drive : {'rear', 'front', 'all', 'none'}
        The drive_torque inputs made controls ('none': the speed is not controlled).
    solver_options : dict, optional
        IPOPT options (``'ipopt.max_iter'`` ...).
    expand : bool, optional
        Expand the NLP to SX (fast solves, slow build and much memory on a big model); default:
        only for models of at most 12 states.

    Returns
    -------
    TrackingProblem

    Raises
    ------
    CamberError
        One line naming the role the model lacks or the bad argument.
    """
    if not isinstance(cm, CompiledModel):
        raise CamberError(f"tracking: expected a compiled model, got {type(cm).__name__}")
    if not isinstance(path, Path):
        raise CamberError(f"tracking: path must be a camber.codegen.paths.Path, got {type(path).__name__}")
    try:
        speed = float(speed)
    except (TypeError, ValueError):
        raise CamberError(f"tracking: speed must be a number [m/s], got {speed!r}") from None
    if not (math.isfinite(speed) and speed > 0):
        raise CamberError(f"tracking: speed must be positive [m/s], got {speed!r}")
    horizon = _positive("horizon", horizon)
    for k, v in (("steer_limit", steer_limit), ("steer_rate_limit", steer_rate_limit), ("torque_limit", torque_limit)):
        _positive(k, v)
    if not (isinstance(N, (int, np.integer)) and N >= 2):
        raise CamberError(f"tracking: N must be an integer >= 2, got {N!r}")
    weights = TrackingWeights() if weights is None else weights
    if not isinstance(weights, TrackingWeights):
        raise CamberError(f"tracking: weights must be TrackingWeights, got {type(weights).__name__}")
    p = cm.parameter_vector(params)
    model = cm.vm if getattr(cm, "vm", None) is not None else cm
    X_n = _single(model, "state", "position_x", "the path is followed by the earth-fixed position")
    Y_n = _single(model, "state", "position_y", "the path is followed by the earth-fixed position")
    psi_n = _single(model, "state", "heading", "the course error")
    steer, ratio = _steer_input(model, p)
    torques = _torque_inputs(model, drive)
    L = wheelbase(model, p)
    from camber.codegen.trim import axle_positions

    rear = float(axle_positions(model, p)[1])               # rear axle position [m] (< 0: behind)

    ocp = OptimalControl(cm, T=float(horizon), params=p)
    X, Y, psi = ocp.state(X_n, scale=max(speed * horizon, 1.0)), ocp.state(Y_n), ocp.state(psi_n)
    d = ocp.control(steer, scale=abs(ratio) * 0.1)
    Ts = [ocp.control(n, scale=max(torque_limit / 4, 1.0)) for n in torques]
    delta = d / ratio                                        # road-wheel angle [rad]
    # speed: output role speed, else the longitudinal speed state
    if len(model.interface.names("output", "speed")) == 1:
        V = ocp.output(role="speed")
    else:
        V = ocp.state(_single(model, "state", "longitudinal_speed", "the speed tracked"))
    vx_names, vy_names = model.interface.names("state", "longitudinal_speed"), model.interface.names("state", "lateral_speed")
    chi = psi
    if len(vx_names) == 1 and len(vy_names) == 1:
        vx, vy = ocp.state(vx_names[0]), ocp.state(vy_names[0])
        chi = psi + np.arctan2(vy, vx)                       # course of the reference point
    e_expr = path.lateral_error(X.expr, Y.expr)
    th_expr = path.heading_at(X.expr, Y.expr)
    c, s = ca.cos(psi.expr), ca.sin(psi.expr)
    Xr, Yr = X.expr + rear * c, Y.expr + rear * s            # the rear axle (Ackermann steer of the curvature)
    kappa = path.curvature_ahead(Xr, Yr, 0.0)
    e = ocp.signal(e_expr, "lateral_error")
    ce = ocp.signal(ca.sin(chi.expr - th_expr), "course_error")
    dff = ocp.signal(ca.atan(L * kappa), "kinematic_steer")
    ev = V - speed
    w = weights
    L_run = w.lateral * e ** 2 + w.course * ce ** 2 + w.speed * ev ** 2 + w.steer * (delta - dff) ** 2
    for Tq in Ts:
        L_run = L_run + w.torque * Tq ** 2
    J = ocp.integral(L_run) + horizon * (w.terminal_lateral * ocp.at_tf(e) ** 2
                                         + w.terminal_course * ocp.at_tf(ce) ** 2)
    ocp.minimize(J)
    x0 = ocp.parameter("x0", np.zeros(cm.n_states))
    u0 = ocp.parameter("u0", np.zeros(1 + len(Ts)))
    ocp.subject_to(ocp.at_t0(ocp.x) == x0, label="initial state")
    ocp.subject_to(ocp.at_t0(d) == u0[0], label="initial steer")
    for i, Tq in enumerate(Ts):
        ocp.subject_to(ocp.at_t0(Tq) == u0[1 + i], label=f"initial {torques[i]}")
        ocp.subject_to(ocp.bounded(-torque_limit, Tq, torque_limit), label=f"{torques[i]} limit")
    lim = abs(ratio) * float(steer_limit)
    ocp.subject_to(ocp.bounded(-lim, d, lim), label="steer limit")
    rate = ocp.rate(d)
    rlim = abs(ratio) * float(steer_rate_limit)
    ocp.subject_to(rate <= rlim, label="steer rate limit")
    ocp.subject_to(rate >= -rlim, label="steer rate limit")
    for n in model.input_names:
        if n != steer and n not in torques:
            ocp.fix(n, 0.0)
    ocp.method(MultipleShooting(N=int(N), substeps=int(substeps)))
    opts = {"ipopt.max_iter": 200, "ipopt.tol": 1e-8}
    opts.update(solver_options or {})
    ocp.solver("ipopt", opts, expand=cm.n_states <= 12 if expand is None else bool(expand))
    return TrackingProblem(ocp, cm, path, speed, steer, ratio, torques, x0, u0, e, ce, ev, L, float(horizon),
                           int(N), int(substeps), p)


def driver_guess(cm: CompiledModel, path: Path, speed: float, x0, duration: float, dt: float = 0.01,
                 params=None, driver: DriverParameters | None = None) -> SimulationResult:
    """The path-following driver (:func:`camber.codegen.driver.close_loop`: pure pursuit and a PI
    speed controller) simulated from the plant state ``x0`` for ``duration`` [s] (RK4, step ``dt``
    [s]): an initial guess for the tracking OCP and the baseline an MPC is compared with.

    Returns
    -------
    SimulationResult
        Of the closed loop: the plant's states and outputs, ``driver_steer`` (road-wheel angle
        [rad]) and ``lateral_deviation`` [m] (+ left of the path).
    """
    clm = close_loop(cm, path=path, speed=float(speed), driver=driver, params=params)
    pc = _closed_params(clm, cm, params)
    xc = closed_loop_state(clm, x0, params=pc)
    n = max(1, int(round(duration / dt)))
    return simulate(clm, np.linspace(0.0, n * dt, n + 1), {}, x0=xc, params=pc, method="rk4")


def _closed_params(clm: CompiledModel, cm: CompiledModel, params) -> np.ndarray:
    p = clm.parameter_vector(None)
    p[:cm.n_params] = cm.parameter_vector(params)
    return p


def guess_from_driver(tp: TrackingProblem, res: SimulationResult, t0: float = 0.0) -> None:
    """Initial guess of every state and of the steer control from a driver simulation ``res``
    (resampled on the OCP grid, from time ``t0`` [s] of ``res``); torques guessed 0."""
    ocp = tp.ocp
    tg = t0 + tp.horizon * np.arange(tp.N + 1) / tp.N
    for n in tp.cm.state_names:
        if n in res.data:
            ocp.set_initial(ocp.state(n), np.interp(tg, res.t, res[n]))
    ocp.set_initial(ocp.input(tp.steer), tp.steer_ratio * np.interp(tg, res.t, res["driver_steer"]))


def trajectory_result(tp: TrackingProblem, sol: Solution, name: str = "ocp") -> SimulationResult:
    """The OCP trajectory on its grid as a :class:`SimulationResult`: states, inputs and the model's
    outputs (``cm.outputs`` evaluated at the grid values), plus ``lateral_error`` [m]."""
    cm = tp.cm.vm if getattr(tp.cm, "vm", None) is not None else tp.cm
    data = {n: sol.states[n].copy() for n in cm.state_names}
    data.update({n: sol.inputs[n].copy() for n in cm.input_names})
    X, U = sol.X, sol.U
    F = cm.outputs.map(X.shape[1])
    Y = np.array(F(X, U, np.repeat(sol.p[:, None], X.shape[1], 1)), float).reshape(len(cm.output_names), -1)
    data.update({n: Y[i].copy() for i, n in enumerate(cm.output_names)})
    data["lateral_error"] = np.asarray(tp.path.lateral_error(sol.states[_state(cm, "position_x")],
                                                              sol.states[_state(cm, "position_y")]), float)
    units = {n: cm.units.get(n, "") for n in data}
    units["lateral_error"] = "m"
    return SimulationResult(sol.t.copy(), data, units, cm.name, name,
                            {"states": list(cm.state_names), "inputs": list(cm.input_names),
                             "outputs": list(cm.output_names) + ["lateral_error"]})


def _state(cm: CompiledModel, role: str) -> str:
    return cm.interface.names("state", role)[0]


def shift_solution(sol: Solution) -> Solution:
    """A copy of ``sol`` moved one interval earlier (the receding horizon's warm start): every
    state, control and constraint multiplier of node/interval k+1 becomes that of k, the last
    repeated.  Fixed horizon, multiple shooting (the layout of a tracking problem)."""
    tr = sol.transcript
    ctx = tr.ctx
    new = copy.copy(sol)
    w, lx = sol.w.copy(), sol.lam_x.copy()
    for idx in (ctx.Xi, ctx.Ui):
        if idx.size:
            for arr in (w, lx):
                arr[idx[:, :-1]] = arr[idx[:, 1:]]
    lg = sol.lam_g.copy()
    N, off = ctx.N, 0
    for b in tr.blocks:
        n_b = len(b.lo)
        for per in (N, N + 1):           # interval blocks (dynamics, rates) and path blocks
            if n_b % per == 0 and n_b >= per and np.all(np.isfinite(b.fractions)) \
                    and np.unique(b.fractions).size == per:
                k = n_b // per
                seg = lg[off:off + n_b]
                seg[:-k] = sol.lam_g[off + k:off + n_b]
                break
        off += n_b
    new.w, new.lam_x, new.lam_g = w, lx, lg
    return new


@dataclass
class MpcRun:
    """A closed-loop receding-horizon run (:meth:`RecedingHorizon.run`).

    Attributes
    ----------
    result : SimulationResult
        The plant on the control grid: states, inputs, outputs and ``lateral_error`` [m].
    solve_times : numpy.ndarray
        Wall time of each step's NLP solve [s].
    iterations : numpy.ndarray
        IPOPT iterations of each step.
    statuses : list of str
        IPOPT's return status of each step.
    builds : int
        How many NLPs were built over the run (1: the NLP was reused throughout).
    build_time : float
        Time to build it [s].
    prediction_error : float
        max over the steps of |plant state after one step - the OCP's predicted state at node 1| [SI]
        (round-off when plant and prediction are the same model and integrator).
    first : Solution
        The first step's solution (a full-horizon open-loop plan).
    """

    result: SimulationResult
    solve_times: np.ndarray
    iterations: np.ndarray
    statuses: list
    builds: int
    build_time: float
    prediction_error: float
    first: Solution


class RecedingHorizon:
    """Nonlinear MPC of a :class:`TrackingProblem` in closed loop with ``simulate`` (module docstring).

    Parameters
    ----------
    tp : TrackingProblem
        The OCP; its grid step T / N is the control step.
    plant_params : dict or array_like, optional
        Parameters of the simulated plant (default: the OCP's own, a nominal loop).
    """

    def __init__(self, tp: TrackingProblem, plant_params=None):
        self.tp = tp
        self.step = tp.horizon / tp.N
        self.plant_p = tp.cm.parameter_vector(plant_params) if plant_params is not None else tp.params.copy()

    def run(self, x0, duration: float, u0=None, guess: SimulationResult | None = None,
            progress=None) -> MpcRun:
        """Run the loop for ``duration`` [s] from plant state ``x0`` (controls from ``u0``, default 0).

        Parameters
        ----------
        guess : SimulationResult, optional
            A driver simulation from ``x0`` (:func:`driver_guess`) for the first solve; later solves
            are warm-started from the shifted previous solution.

        Raises
        ------
        CamberError
            When a step's solve fails (the step, its time and IPOPT's message).
        """
        tp, ocp, cm = self.tp, self.tp.ocp, self.tp.cm
        duration = _positive("duration", duration)
        n_steps = max(1, int(round(duration / self.step)))
        x = np.asarray(x0, float).ravel().copy()
        u = np.zeros(len(tp.controls)) if u0 is None else np.asarray(u0, float).ravel().copy()
        ic = [cm.input_names.index(n) for n in tp.controls]
        fixed = {n: float(ocp.fixed.get(n, 0.0)) for n in cm.input_names if n not in tp.controls}
        times, iters, statuses, transcripts = [], [], [], set()
        xs, us = [x.copy()], []
        pred_err, prev, first, build_time = 0.0, None, None, 0.0
        M = tp.substeps
        for k in range(n_steps):
            tp.start(x, u)
            ocp.clear_initial()                 # one guess per solve (the list would grow every step)
            if prev is not None:
                ocp.set_initial_from(shift_solution(prev))
            elif guess is not None:
                guess_from_driver(tp, guess)
            try:
                sol = ocp.solve()
            except SolveFailed as exc:
                raise CamberError(f"mpc: the solve at step {k} (t = {k * self.step:.4g} s) failed: {exc}") from None
            transcripts.add(id(sol.transcript))
            build_time = sol.stats["build_time"]
            times.append(sol.stats["solve_time"])
            iters.append(sol.stats["iterations"])
            statuses.append(sol.stats["status"])
            first = sol if first is None else first
            # the first interval: controls linear from node 0 to node 1, the fixed inputs constant
            U0, U1 = sol.U[:, 0], sol.U[:, 1]
            ins = {n: np.array([U0[i], U1[i]]) for i, n in zip(ic, tp.controls)}
            ins.update(fixed)
            res = simulate(cm, np.array([0.0, self.step]), ins, x0=x, params=self.plant_p, method="rk4",
                           substeps=M, check=False)
            x = np.array([res[n][-1] for n in cm.state_names])
            pred_err = max(pred_err, float(np.max(np.abs(x - sol.X[:, 1]))))
            us.append(U0.copy())
            u = np.array([U1[i] for i in ic])
            xs.append(x.copy())
            prev = sol
            if progress is not None and (k + 1) % 20 == 0:
                progress(f"mpc step {k + 1}/{n_steps}: {np.mean(times) * 1e3:.1f} ms per solve")
        us.append(prev.U[:, 1].copy())
        result = self._history(np.arange(n_steps + 1) * self.step, np.array(xs).T, np.array(us).T)
        return MpcRun(result, np.array(times), np.array(iters), statuses, len(transcripts), build_time, pred_err, first)

    def _history(self, t, X, U) -> SimulationResult:
        tp, cm = self.tp, self.tp.cm
        cm = cm.vm if getattr(cm, "vm", None) is not None else cm
        data = {n: X[i].copy() for i, n in enumerate(cm.state_names)}
        data.update({n: U[i].copy() for i, n in enumerate(cm.input_names)})
        Y = np.array(cm.outputs.map(t.size)(X, U, np.repeat(self.plant_p[:, None], t.size, 1)), float)
        Y = Y.reshape(len(cm.output_names), -1)
        data.update({n: Y[i].copy() for i, n in enumerate(cm.output_names)})
        data["lateral_error"] = np.asarray(tp.path.lateral_error(data[_state(cm, "position_x")],
                                                                  data[_state(cm, "position_y")]), float)
        units = {n: cm.units.get(n, "") for n in data}
        units["lateral_error"] = "m"
        return SimulationResult(t, data, units, cm.name, "mpc (rk4)",
                                {"states": list(cm.state_names), "inputs": list(cm.input_names),
                                 "outputs": list(cm.output_names) + ["lateral_error"]})
