"""Minimum-time ISO 3888-1 / -2 lane change as an optimal-control problem on a compiled model.

The problem (issue 13, the headline problem), bound to the model by role only:

    minimize    T
    subject to  x' = f(x, u, p)                                  (the compiled model)
                x(0) = straight running at the entry speed, heading 0, the footprint's front on
                       section 1's entry line (X(0) = x_start,1 - front); Y(0) free
                every rear corner past the last gate's exit line at T
                      (X - rear cos psi -+ w/2 sin psi >= x_end,last)
                |delta| <= steer_limit, |delta'| <= steer_rate_limit      (road-wheel angle)
                0 <= T_drive,i, sum T_drive,i <= drive_torque_limit, |T_drive,i'| <= torque_rate_limit
                0 <= T_brake,i, sum T_brake,i <= brake_torque_limit, |T_brake,i'| <= torque_rate_limit
                cones: every corner of the footprint inside every gated lane it is in, cone_margin
                       off the cone lines (below)

Controls: the steer (the ``handwheel_angle`` input if the model has one, its limits scaled by
the steering ratio; else the front ``steer_angle`` inputs, all equal), the ``drive_torque`` inputs
of the driven axle(s) and every ``brake_torque`` input; all other inputs are 0.  States and
inputs are found by role (position_x, position_y, heading, longitudinal_speed ...).

Cones.  The footprint is the rectangle of :func:`camber.codegen.tracks.footprint_corners`,
written here in CasADi: corner (l_x, l_y) at ``(X + l_x cos psi - l_y sin psi, Y + l_x sin psi +
l_y cos psi)`` with l_x in {front, -rear}, l_y = +-w/2.  Since X is a state and the grid is in
time, which section a corner is in is not known in advance.  Each gated section s (lane
``[right_s, left_s]``, x from ``a_s`` to ``b_s``) gets, per corner c and per side, the path
constraint

    I_s(x_c) (y_c - left_s + m) <= 0,     I_s(x_c) (right_s + m - y_c) <= 0,     (m = cone_margin)
    I_s(x) = sigma(k (x - a_s + d)) sigma(k (b_s + d - x)),   k = 20 / d,

a smooth indicator of the section widened by d on both sides: ``I_s = 1 - 2e-9`` on the entry
and exit lines themselves (so the lane holds exactly, to 2e-9 of the lateral offset, wherever
gate_clearances looks), falling to 2e-9 at 2 d outside.  The widening d = max(0.5 m, one grid
spacing V T / N) makes the formulation conservative by at most 2 d in x and guarantees that the
nodes bracketing the crossing of an entry or exit line are both constrained, so that between nodes
the corners can leave the lane only by the curvature of their path (O(a_y h^2 / 8), a few mm).
The product form keeps the constraint's gradient proportional to the violation (no big-M), and
a constraint far from its section is 0 <= 0 with a vanishing Jacobian row.  The alternative, an
X-parametrised problem with the grid fixed to the sections, needs a spatial reformulation of
the model (dt/dX = 1 / X') and is not used.

Each (section, side) constraint carries the label ``"cone lane of section S, SIDE"``, so a failed
solve (:class:`~camber.ocp.synthesis.SolveFailed`) names the cone and the time.

Initial guess: the path-following driver (:func:`camber.codegen.driver.close_loop`, curvature
feed-forward and pure pursuit, PI speed control at the entry speed) on
:func:`camber.codegen.tracks.lane_change_path`; its time to the end condition is T's guess.

SI units, ISO 8855 axes (x forward, y left; yaw and steer + left), x along the track from section
1's entry line, the lane change to the left unless ``direction='right'``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from camber.codegen.compiled import CompiledModel
from camber.codegen.simulate import SimulationResult, simulate
from camber.codegen.tracks import (Section, footprint_corners, gate_clearances, lane_center_path, lane_change_path,
                                   track_sections)
from camber.ocp.synthesis import Collocation, FreeTime, MultipleShooting, OptimalControl, Solution
from camber.ocp.synthesis.problem import DERIVATIVES
from camber.symbolic.errors import CamberError, one_of

__all__ = ["LaneChangeSettings", "LaneChangeProblem", "LaneChangeSolution", "lane_change_problem",
           "driver_guess", "corner_expressions", "section_indicator", "cone_label", "DRIVES"]

DRIVES = ("rear", "front", "all")
TRANSCRIPTIONS = ("multiple-shooting", "radau", "legendre")
#: IPOPT options of the problem (adaptive barrier: far fewer iterations on the cone constraints)
SOLVER_DEFAULTS = {"ipopt.mu_strategy": "adaptive"}
#: the smooth section indicator's steepness times its widening (sigma(20) = 1 - 2.1e-9)
INDICATOR_SHARPNESS = 20.0


def stable_substeps(cm: CompiledModel, params, speed: float, interval: float, least: int = 2,
                    margin: float = 0.8) -> int:
    """RK4 substeps per interval [s] that keep each step within ``margin`` x the largest stable RK4
    step of the model linearised in straight running at ``speed`` [m/s] (at least ``least``): the
    wheel-spin and tyre modes of a vehicle model are far faster than its handling."""
    from camber.codegen.integrators import stability

    try:
        h = stability(cm, None, None, params, speed=speed).step("rk4")
    except CamberError:
        return least
    if not (math.isfinite(h) and h > 0):
        return least
    return max(least, math.ceil(interval / (margin * h) - 1e-9))


@dataclass
class LaneChangeSettings:
    """Options of the minimum-time lane change (SI units).

    Attributes
    ----------
    standard : {'iso3888-1', 'iso3888-2'}
    speed : float
        Entry speed [m/s] at section 1's entry line (straight running).
    vehicle_width : float
        Footprint width w [m].
    lane_width_for : float or None
        Vehicle width [m] the cone lanes are laid out for (Table 1's w); None = ``vehicle_width``.
    front_overhang, rear_overhang : float
        Footprint ahead of the front axle and behind the rear axle [m].
    direction : {'left', 'right'}
    N, substeps : int
        Grid intervals, and RK4 steps per interval (of the multiple shooting, and of the replay).
    transcription : {'multiple-shooting', 'radau', 'legendre'}
        Direct multiple shooting, or direct collocation at Radau IIA / Gauss-Legendre points
        (``degree`` per interval): collocation is implicit, so a stiff model (wheel spin) needs no
        RK4 substeps in the NLP.
    degree : int
        Collocation points per interval.
    steer_limit, steer_rate_limit : float
        Road-wheel steer angle [rad] and rate [rad/s] limits (a handwheel: times its ratio).
    drive_torque_limit, brake_torque_limit : float
        Largest sum of the drive / brake torques [N m].
    torque_rate_limit : float
        Largest rate of each torque input [N m/s].
    drive : {'rear', 'front', 'all'}
        Driven axle(s).
    widening : float or None
        d [m] of the section indicator (module docstring); None = max(0.5, V T / N).
    cone_margin : float
        Clearance [m] the corners keep from the cone lines at the grid nodes; it must cover the
        corners' excursion between nodes, up to a_y h^2 / 8 (h = T / N): on ISO 3888-1 with the MF
        axle tyres 3 mm at N = 100, 18 mm at N = 40 (measured on the replay: 15 mm).
    path_margin, yawed_lane_margin : float
        The driver's reference path margins [m] (:func:`camber.codegen.tracks.lane_change_path`);
        ``yawed_lane_margin`` None = 0 for ISO 3888-1, 0.3 m for ISO 3888-2.
    guess_dt : float
        Step [s] of the driver simulation that makes the initial guess.
    max_iter : int
        IPOPT's iteration limit.
    solver_options : dict
        Further IPOPT options (``'ipopt.mu_strategy'`` ...), applied over camber's.
    expand : bool
        Expand the NLP to SX (faster iterations, slower build).
    derivatives : {'structured', 'native', 'casadi'}
        How the NLP's Jacobian and Hessian are made (:meth:`OptimalControl.solver`): ``'native'``
        compiles them to C (cached; 3 times faster solves on the single track, the first build
        compiles for about 15 s).
    """

    standard: str = "iso3888-1"
    speed: float = 80.0 / 3.6
    vehicle_width: float = 1.8
    lane_width_for: float | None = None
    front_overhang: float = 0.9
    rear_overhang: float = 1.0
    direction: str = "left"
    N: int = 100
    substeps: int | None = None
    transcription: str = "multiple-shooting"
    degree: int = 3
    steer_limit: float = 0.5
    steer_rate_limit: float = 1.0
    drive_torque_limit: float = 2000.0
    brake_torque_limit: float = 6000.0
    torque_rate_limit: float = 10000.0
    drive: str = "rear"
    widening: float | None = None
    cone_margin: float = 0.01
    path_margin: float = 0.1
    yawed_lane_margin: float | None = None
    guess_dt: float = 5e-3
    max_iter: int = 1000
    solver_options: dict = field(default_factory=dict)
    expand: bool = True
    derivatives: str = "structured"

    def __post_init__(self):
        if self.standard not in ("iso3888-1", "iso3888-2"):
            raise one_of("option 'standard'", self.standard, ("iso3888-1", "iso3888-2"), sort=False)
        if self.direction not in ("left", "right"):
            raise one_of("option 'direction'", self.direction, ("left", "right"), sort=False)
        if self.drive not in DRIVES:
            raise one_of("option 'drive'", self.drive, DRIVES, sort=False)
        if self.transcription not in TRANSCRIPTIONS:
            raise one_of("option 'transcription'", self.transcription, TRANSCRIPTIONS, sort=False)
        if self.derivatives not in DERIVATIVES:
            raise one_of("option 'derivatives'", self.derivatives, DERIVATIVES, sort=False)
        for name in ("speed", "vehicle_width", "steer_limit", "steer_rate_limit", "drive_torque_limit",
                     "brake_torque_limit", "torque_rate_limit", "guess_dt"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise CamberError(f"min-time lane change: option '{name}' must be a positive number, got {v!r}")
        for name in ("front_overhang", "rear_overhang", "path_margin", "cone_margin"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise CamberError(f"min-time lane change: option '{name}' must be >= 0, got {v!r}")
        for name in ("lane_width_for", "widening", "yawed_lane_margin"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and (v > 0 if name != "yawed_lane_margin" else v >= 0)):
                raise CamberError(f"min-time lane change: option '{name}' must be a positive number, got {v!r}")
        for name in ("N", "substeps", "max_iter", "degree"):
            v = getattr(self, name)
            if v is None and name == "substeps":       # chosen from the model's stability limit
                continue
            if not (float(v) == int(v) and int(v) >= 1):
                raise CamberError(f"min-time lane change: option '{name}' must be a positive integer, got {v!r}")
            setattr(self, name, int(v))

    @property
    def layout_width(self) -> float:
        """The width [m] the lanes are laid out for."""
        return float(self.vehicle_width if self.lane_width_for is None else self.lane_width_for)


def cone_label(section: int, side: str) -> str:
    """The label of one cone-lane constraint (what a failed solve names)."""
    return f"cone lane of section {section}, {side}"


def section_indicator(x, x_start: float, x_end: float, widening: float):
    """Smooth indicator [-] of ``x_start - widening <= x <= x_end + widening`` (module docstring):
    ``sigma(k (x - x_start + d)) sigma(k (x_end + d - x))``, k = 20 / d; works on CasADi
    expressions and NumPy arrays.  1 - 2e-9 at ``x_start`` and ``x_end``."""
    k = INDICATOR_SHARPNESS / widening
    # sigma(z) = (1 + tanh(z / 2)) / 2: no overflow of exp(-z) in the value or its derivatives
    tanh = ca.tanh if isinstance(x, (ca.SX, ca.MX)) else np.tanh
    sig = lambda z: 0.5 * (1 + tanh(0.5 * z))          # noqa: E731
    return sig(k * (x - x_start + widening)) * sig(k * (x_end + widening - x))


def corner_expressions(X, Y, psi, front: float, rear: float, width: float) -> list[tuple]:
    """The footprint's corners (x, y) as CasADi expressions, in the order of
    :func:`camber.codegen.tracks.footprint_corners` (front-left, front-right, rear-right, rear-left)."""
    c, s = ca.cos(psi), ca.sin(psi)
    out = []
    for lx, ly in ((front, width / 2), (front, -width / 2), (-rear, -width / 2), (-rear, width / 2)):
        out.append((X + lx * c - ly * s, Y + lx * s + ly * c))
    return out


def _steer_binding(cm: CompiledModel, p: np.ndarray) -> tuple[list[str], float]:
    """(steer inputs, ratio input / road-wheel angle): the handwheel if any, else the front steer inputs."""
    iface = cm.interface
    hand = iface.names("input", "handwheel_angle")
    if hand:
        ratios = np.array(cm.functions["input_ratios"](np.zeros(cm.n_states), np.zeros(cm.n_inputs), p), float).ravel()
        return hand[:1], float(ratios[cm.input_names.index(hand[0])])
    front = [n for n in iface.names("input", "steer_angle") if iface.inputs[n].axle == "front"]
    if not front:
        raise CamberError(f"min-time lane change: model '{cm.name}' has no input with role handwheel_angle or a front "
                          f"steer_angle (its inputs: {iface.summary('input') or 'none'})")
    return front, 1.0


def _torque_inputs(cm: CompiledModel, drive: str) -> tuple[list[str], list[str]]:
    iface = cm.interface

    axles = ("front", "rear") if drive == "all" else (drive,)
    drives = [n for n in iface.names("input", "drive_torque") if iface.inputs[n].axle in axles]   # a wheel's port carries its axle
    if not drives:
        raise CamberError(f"min-time lane change: option 'drive' = '{drive}': model '{cm.name}' has no input with role "
                          f"drive_torque there (its inputs: {iface.summary('input') or 'none'})")
    return drives, list(iface.names("input", "brake_torque"))


def _state(cm: CompiledModel, role: str) -> str:
    names = cm.interface.names("state", role)
    if len(names) != 1:
        raise CamberError(f"min-time lane change: model '{cm.name}' needs one state with role {role} "
                          f"(its states: {cm.interface.summary('state') or 'none'})")
    return names[0]


@dataclass
class DriverGuess:
    """The driver's run that starts the OCP (arrays on ``result.t`` [s]).

    Attributes
    ----------
    result : SimulationResult
        The closed loop's simulation (plant and driver states, outputs).
    time : float
        Time [s] at which the end condition (the footprint's rear past the last exit line) holds,
        nan if never.
    controls : dict
        Guess of each control input on ``result.t`` [SI].
    clearances : dict
        :func:`~camber.codegen.tracks.gate_clearances` of the run up to ``time``.
    passed : bool
        Every corner inside every gate.
    """

    result: SimulationResult
    time: float
    controls: dict
    clearances: dict
    passed: bool


def driver_guess(cm: CompiledModel, settings: LaneChangeSettings, sections: list[Section], geometry: dict,
                 p: np.ndarray) -> DriverGuess:
    """Drive the track with :func:`camber.codegen.driver.close_loop` at the entry speed (PI speed
    hold, curvature feed-forward with the model's understeer and rear-sideslip gradients from
    steady turns, ISO 4138) from straight running with the footprint's front on the entry line."""
    from camber.codegen.driver import DriverParameters, close_loop, closed_loop_state
    from camber.codegen.trim import straight_running, understeer_gradient

    s = settings
    yawed = s.yawed_lane_margin if s.yawed_lane_margin is not None else (0.3 if s.standard == "iso3888-2" else 0.0)
    try:
        path = lane_change_path(sections, s.vehicle_width, s.path_margin, "cosine", yawed_margin=yawed)
    except CamberError:             # a lane too narrow for the margins: the lane centres (the OCP then decides)
        path = lane_center_path(sections)
    driver = DriverParameters(preview_time=0.5, min_preview=5.0, steer_rate_limit=min(1.0, s.steer_rate_limit),
                              curvature_feedforward=1.0, feedforward_time=0.25, drive=s.drive)
    clm = close_loop(cm, path, speed=s.speed, driver=driver, params=p)
    pv = np.concatenate([p, clm.defaults[cm.n_params:]])
    try:        # the driver's feed-forward gradients (as camber.maneuvers.iso3888 does)
        res = understeer_gradient(cm, s.speed, [0.5, 1.0, 2.0], params=p)
        iu, iv, ir = (cm.state_names.index(_state(cm, r)) for r in ("longitudinal_speed", "lateral_speed", "yaw_rate"))
        ay = np.array([t.lateral_acceleration for t in res.turns])
        beta_r = np.array([math.atan2(t.x[iv] + geometry["rear_axle"] * t.x[ir], t.x[iu]) for t in res.turns])
        K, B = float(res.value), float(np.polyfit(ay, beta_r, 1)[0])
        if math.isfinite(K) and math.isfinite(B):
            pv[clm.parameter_names.index("driver_understeer_gradient")] = K
            pv[clm.parameter_names.index("driver_sideslip_gradient")] = B
    except CamberError:
        pass
    ix, iy = cm.state_names.index(geometry["X"]), cm.state_names.index(geometry["Y"])
    x0p = np.array(straight_running(cm, s.speed, None, p), float)
    x0p[ix] = geometry["X0"]
    x0p[iy] = float(path.y_at(geometry["X0"]))
    x0 = closed_loop_state(clm, x0p, pv)
    length = geometry["X_end"] - geometry["X0"]
    n = int(math.ceil(1.3 * length / s.speed / s.guess_dt))
    t = s.guess_dt * np.arange(n + 1)
    res = simulate(clm, t, {}, x0=x0, params=pv, method="rk4", check=False)
    X, Y, psi = (res[geometry[k]] for k in ("X", "Y", "psi"))
    cx, cy = footprint_corners(X, Y, psi, geometry["front"], geometry["rear"], s.vehicle_width)
    rear_x = np.minimum(cx[2], cx[3])
    done = np.flatnonzero(rear_x >= sections[-1].x_end)
    T = float(np.interp(sections[-1].x_end, rear_x[: done[0] + 1], t[: done[0] + 1])) if done.size else math.nan
    k_end = done[0] + 1 if done.size else t.size
    gates = gate_clearances(sections, cx[:, :k_end], cy[:, :k_end])
    info = clm.info["driver"]
    steer = np.asarray(res["driver_steer"], float) * geometry["steer_ratio"]
    force = np.asarray(res["driver_force"], float)
    controls = {n: steer for n in geometry["steer"][:1]}
    for n in geometry["drive"]:
        controls[n] = float(info["drive_shares"].get(n, 0.0)) * np.maximum(force, 0.0)
    for n in geometry["brake"]:
        controls[n] = float(info["brake_shares"].get(n, 0.0)) * np.maximum(-force, 0.0)
    return DriverGuess(res, T, controls, gates, bool(done.size) and not any(g["hit"] for g in gates.values()))


@dataclass
class LaneChangeSolution:
    """A solved minimum-time lane change.

    Attributes
    ----------
    solution : Solution
        The OCP's solution (grid ``solution.t``).
    replay : SimulationResult
        The synthesized inputs simulated by :func:`camber.codegen.simulate.simulate` on the RK4
        substep grid (every shooting substep a sample: the same arithmetic as the OCP).
    replay_error : float
        max over the nodes and states of |replay - OCP| [SI].
    ocp_run : SimulationResult
        The OCP trajectory on its grid: states, inputs and outputs (``cm.outputs``).
    clearances_ocp, clearances_replay : dict
        :func:`~camber.codegen.tracks.gate_clearances` of the footprint on the OCP grid and on the replay.
    min_clearance_ocp, min_clearance_replay : float
        Their smallest value [m] (< 0: a cone is hit).
    passed : bool
        The replay clears every cone (min_clearance_replay >= -tolerance).
    guess : DriverGuess
    """

    solution: Solution
    replay: SimulationResult
    replay_error: float
    ocp_run: SimulationResult
    clearances_ocp: dict
    clearances_replay: dict
    min_clearance_ocp: float
    min_clearance_replay: float
    passed: bool
    guess: DriverGuess
    metrics: dict = field(default_factory=dict)
    units: dict = field(default_factory=dict)


class LaneChangeProblem:
    """The minimum-time lane change on one model (module docstring); build with
    :func:`lane_change_problem`, then :meth:`solve`.

    Attributes
    ----------
    cm : CompiledModel
    settings : LaneChangeSettings
    sections : list of Section
    geometry : dict
        ``front``, ``rear`` (footprint from the reference point) [m], ``X0``, ``X_end`` [m], the
        bound state and input names, ``steer_ratio``, ``widening`` d [m].
    ocp : OptimalControl
    guess : DriverGuess
    """

    def __init__(self, cm: CompiledModel, settings: LaneChangeSettings, params=None):
        from camber.codegen.trim import axle_positions, straight_running

        s = self.settings = settings
        self.cm = cm
        p = self.p = cm.parameter_vector(params)
        self.sections = track_sections(s.standard, s.layout_width, s.direction, x0=0.0)
        front_axle, rear_axle = axle_positions(cm, p)
        steer, ratio = _steer_binding(cm, p)
        drives, brakes = _torque_inputs(cm, s.drive)
        g = self.geometry = {"front": front_axle + s.front_overhang, "rear": -rear_axle + s.rear_overhang,
                             "rear_axle": rear_axle, "steer": steer, "steer_ratio": ratio, "drive": drives,
                             "brake": brakes}
        for key, role in (("X", "position_x"), ("Y", "position_y"), ("psi", "heading"), ("vx", "longitudinal_speed")):
            g[key] = _state(cm, role)
        g["X0"] = self.sections[0].x_start - g["front"]
        g["X_end"] = self.sections[-1].x_end + g["rear"]
        self.guess = driver_guess(cm, s, self.sections, g, p)
        T_guess = self.guess.time if math.isfinite(self.guess.time) else (g["X_end"] - g["X0"]) / s.speed
        d = s.widening if s.widening is not None else max(0.5, s.speed * T_guess / s.N)
        g["widening"] = d

        if s.substeps is None:                    # RK4 steps within the stable step of the stiffest mode
            s.substeps = stable_substeps(cm, p, s.speed, T_guess / s.N)
        ocp = self.ocp = OptimalControl(cm, T=FreeTime(T_guess), params=p)
        guess = self.guess.result
        for n in cm.state_names:                                  # scales from the driver's run
            if n in guess.data:
                ocp.state(n, scale=float(max(np.max(np.abs(guess[n])), 0.05)))
        X, Y, psi = (ocp.state(g[k]) for k in ("X", "Y", "psi"))
        # controls: the steer (one control; further front steer inputs equal to it)
        lim, rate = s.steer_limit * abs(ratio), s.steer_rate_limit * abs(ratio)
        delta = ocp.control(steer[0], scale=0.05 * abs(ratio))
        ocp.subject_to(ocp.bounded(-lim, delta, lim), label="steer limit")
        ocp.subject_to(ocp.bounded(-rate, ocp.rate(delta), rate), label="steer rate limit")
        for n in steer[1:]:
            ocp.subject_to(ocp.control(n, scale=0.05) == delta, label=f"{n} equal to {steer[0]}")
        self.steer = delta
        self.torques = {}
        for kind, names, limit in (("drive", drives, s.drive_torque_limit), ("brake", brakes, s.brake_torque_limit)):
            total = 0
            for n in names:
                c = ocp.control(n, scale=limit / len(names))
                ocp.subject_to(c >= 0.0, label=f"{kind} torque {n} >= 0")
                ocp.subject_to(ocp.bounded(-s.torque_rate_limit, ocp.rate(c), s.torque_rate_limit),
                               label=f"{kind} torque rate limit {n}")
                self.torques[n] = c
                total = total + c
            if names:
                ocp.subject_to(total <= limit, label=f"{kind} torque limit")
        # entry: straight running at the entry speed, the footprint's front on the entry line, Y free
        x0 = np.array(straight_running(cm, s.speed, None, p), float)
        x0[cm.state_names.index(g["X"])] = g["X0"]
        for i, n in enumerate(cm.state_names):
            if n != g["Y"]:
                ocp.subject_to(ocp.at_t0(ocp.state(n)) == float(x0[i]), label=f"entry state {n}")
        self.x0 = x0
        # exit: both rear corners past the last gate's exit line
        corners = corner_expressions(X.expr, Y.expr, psi.expr, g["front"], g["rear"], s.vehicle_width)
        x_end = self.sections[-1].x_end
        for k in (2, 3):
            ocp.subject_to(ocp.at_tf(ocp.signal(corners[k][0], f"corner {k} x")) >= x_end,
                           label="footprint past the last exit line")
        # cones: smooth section indicator times the lane violation, per corner
        for sec in self.sections:
            if not sec.gated:
                continue
            lo, hi = sec.right + s.cone_margin, sec.left - s.cone_margin
            left = ca.vertcat(*[section_indicator(cx, sec.x_start, sec.x_end, d) * (cy - hi) for cx, cy in corners])
            right = ca.vertcat(*[section_indicator(cx, sec.x_start, sec.x_end, d) * (lo - cy) for cx, cy in corners])
            ocp.subject_to(ocp.signal(left, f"section {sec.number} left") <= 0.0, label=cone_label(sec.number, "left"))
            ocp.subject_to(ocp.signal(right, f"section {sec.number} right") <= 0.0,
                           label=cone_label(sec.number, "right"))
        ocp.minimize(ocp.T)
        ocp.method(MultipleShooting(N=s.N, substeps=s.substeps) if s.transcription == "multiple-shooting"
                   else Collocation(N=s.N, degree=s.degree, scheme=s.transcription))
        ocp.solver("ipopt", {"ipopt.max_iter": s.max_iter, **SOLVER_DEFAULTS, **s.solver_options}, expand=s.expand,
                   derivatives=s.derivatives)
        # the initial guess: the driver's states (by name, absolute time) and controls
        ocp.set_initial_from(guess)
        tg = T_guess * np.arange(s.N + 1) / s.N
        for n, values in self.guess.controls.items():
            v = np.interp(tg, guess.t, values)
            if n in drives or n in brakes:
                v = np.clip(v, 0.0, (s.drive_torque_limit if n in drives else s.brake_torque_limit) / 1.001)
            else:
                v = np.clip(v, -0.999 * lim, 0.999 * lim)
            ocp.set_initial(ocp.control(n), v)

    # -----------------------------------------------------------------------------------------
    def corners(self, X, Y, psi) -> tuple[np.ndarray, np.ndarray]:
        """The footprint's corners (4, n) [m] at reference-point positions and headings."""
        g = self.geometry
        return footprint_corners(X, Y, psi, g["front"], g["rear"], self.settings.vehicle_width)

    def clearances(self, run) -> dict:
        """:func:`~camber.codegen.tracks.gate_clearances` of a run (SimulationResult or Solution states)."""
        g = self.geometry
        data = run.states if isinstance(run, Solution) else run.data
        cx, cy = self.corners(data[g["X"]], data[g["Y"]], data[g["psi"]])
        return gate_clearances(self.sections, cx, cy)

    def solve(self, tolerance: float = 0.0) -> LaneChangeSolution:
        """Solve (IPOPT), replay on the RK4 substep grid and check the cones on both.

        Parameters
        ----------
        tolerance : float
            Clearance [m] the replay may lack and still pass (0: the manoeuvre's rule, no corner
            across a cone line; ``cone_margin`` covers the corners between the nodes).

        Raises
        ------
        SolveFailed
            The solver did not succeed; the message names the most violated constraint (a cone:
            ``'cone lane of section 3, left'``) and its time.
        """
        sol = self.ocp.solve()
        cm, s = self.cm, self.settings
        M = s.substeps
        t_fine = np.linspace(sol.t[0], sol.t[-1], s.N * M + 1)
        inputs = {n: np.interp(t_fine, sol.t, v) for n, v in sol.inputs.items()}
        rep = simulate(cm, t_fine, inputs, x0=sol.X[:, 0], params=sol.p, method="rk4", substeps=1, check=False)
        err = max(float(np.max(np.abs(rep[n][::M] - sol.states[n]))) for n in cm.state_names)
        ocp_run = solution_run(cm, sol)
        c_ocp, c_rep = self.clearances(sol), self.clearances(rep)
        low = lambda c: min(min(v["left"], v["right"]) for v in c.values())     # noqa: E731
        m_ocp, m_rep = low(c_ocp), low(c_rep)
        return LaneChangeSolution(sol, rep, err, ocp_run, c_ocp, c_rep, m_ocp, m_rep, bool(m_rep >= -tolerance),
                                  self.guess)


def solution_run(cm: CompiledModel, sol: Solution, method: str | None = None) -> SimulationResult:
    """The OCP trajectory as a SimulationResult on its grid: states, inputs and outputs (``cm.outputs``)."""
    Y = np.array(cm.outputs.map(sol.t.size)(sol.X, sol.U, sol.p), float).reshape(len(cm.output_names), -1)
    data = dict(sol.states)
    data.update(sol.inputs)
    data.update({n: Y[i] for i, n in enumerate(cm.output_names)})
    units = {n: cm.units.get(n, "") for n in data} if isinstance(cm.units, dict) else {}
    return SimulationResult(sol.t.copy(), data, units, cm.name, method or sol.stats["method"],
                            {"states": list(cm.state_names), "inputs": list(cm.input_names),
                             "outputs": list(cm.output_names)})


def lane_change_problem(cm: CompiledModel, settings: LaneChangeSettings | None = None, params=None,
                        **options) -> LaneChangeProblem:
    """The minimum-time ISO 3888 lane change on ``cm`` (module docstring).

    Parameters
    ----------
    cm : CompiledModel
        A moving vehicle: states position_x, position_y, heading, longitudinal_speed; a front steer
        (handwheel_angle or steer_angle) input and drive_torque inputs.
    settings : LaneChangeSettings, optional
    params : dict or array_like, optional
        Model parameter overrides.
    **options
        Fields of :class:`LaneChangeSettings` (when ``settings`` is not given).

    Returns
    -------
    LaneChangeProblem
        With its driver guess simulated and the OCP posed (``.solve()`` solves it).
    """
    if settings is None:
        settings = LaneChangeSettings(**options)
    elif options:
        raise CamberError("lane_change_problem: give settings or options, not both")
    return LaneChangeProblem(cm, settings, params)
