"""A path-following, speed-holding driver closed around a compiled vehicle model.

:func:`close_loop` composes a model's CasADi functions with a driver's control law into a **new**
:class:`~camber.codegen.compiled.CompiledModel` (one SX graph, no C compile): the driver's states
are appended to the plant's (after its auxiliary states), its gains are parameters, and
:func:`camber.codegen.simulate.simulate` runs the closed loop unchanged, the whole horizon in one
CasADi call.  Everything binds to the plant by **role** (:mod:`camber.symbolic.interface`), never
by model name.

Steering (a :class:`~camber.codegen.paths.Path` given), pure pursuit (Coulter 1992):

* the look-ahead point is the rear axle (where a kinematic vehicle has no sideslip),
  ``X_r = X - l_r cos psi``, ``Y_r = Y - l_r sin psi`` with ``l_r`` its distance behind the
  reference point, read (like the wheelbase) from the positions the model's per-axle inputs
  declare; position_x, position_y and heading are the states with those roles;
* look-ahead distance ``l_d = max(V * preview_time, min_preview)``, V the speed (output role
  ``speed``, else state ``longitudinal_speed``); target ``(X_t, Y_t) = path.target(X_r, Y_r, psi, l_d)``;
* target in vehicle axes ``(e_x, e_y)``, chord ``d = |(e_x, e_y)|``, bearing ``sin eta = e_y / d``;
  the arc through the look-ahead point and the target has curvature ``2 sin eta / d``, so the
  road-wheel command is ``delta_c = steer_gain * atan(2 L sin eta / d) - k_I * integral(e) dt``
  with L the wheelbase (:func:`camber.codegen.trim.wheelbase`, from the axle positions, evaluated
  from the parameters) and e the reference point's lateral deviation (+ left of the path), so a
  positive ``lateral_integral_gain`` k_I removes the steady error on a circle;
* curvature feed-forward (share ``curvature_feedforward`` = f, default 0): the pursuit term
  ``atan(2 L sin eta / d)`` becomes ``(1 - f) * pursuit + f * (ff + tangent)`` with
  ``ff = atan(L kappa) + K V^2 kappa`` (the steady-state steer of a vehicle with understeer
  gradient K = ``understeer_gradient`` on a radius 1/kappa, Gillespie 1992, ch. 6), kappa the
  path's curvature ``V * feedforward_time`` ahead of the rear axle (:meth:`Path.curvature_ahead`),
  and ``tangent`` the pure pursuit of the path's tangent line at the rear axle's projection
  (:meth:`Path.heading_at`), aimed along the rear axle's expected course ``psi + B V^2 kappa``
  (B = ``sideslip_gradient``, the steady rear-axle sideslip per lateral acceleration): zero when
  the car runs on the path with its steady sideslip, so it acts on the error only.  On a circle
  with f = 1 and K = B = 0 the command is again atan(L / R);
* reaction delay T by a first-order Pade approximant ``(1 - s T/2) / (1 + s T/2)`` (state z:
  ``z' = (delta_c - z) / (T/2)``, delayed command ``2 z - delta_c``; T = 0 passes delta_c through),
  then the neuromuscular lag and the rate limit: ``delta' = clip((delta_T - delta) / lag_time,
  -steer_rate_limit, +steer_rate_limit)``.  The road-wheel angle delta is a state
  (``driver_steer``); it drives the ``handwheel_angle`` input times its steering ratio, or else
  every front ``steer_angle`` input (as :func:`camber.maneuvers.binding.steer_inputs_for` does).

Speed (a target speed given), PI control of the longitudinal acceleration:

* ``a_c = speed_gain (V_t - V) + speed_integral_gain * integral(V_t - V) dt`` with ``V_t =
  driver_target_speed + target_speed_change`` (the closed loop's input with role
  ``target_speed``, 0 unless given, so a ramp of the target is an input signal);
* force ``F = m a_c`` with m the mass estimated from the static normal loads in straight running
  (sum of the ``normal_load`` outputs / g); ``F > 0`` is shared over the chosen ``drive_torque``
  inputs, ``F < 0`` over every ``brake_torque`` input (or the drive inputs, negated, when the
  model has no brakes), each in proportion to its static load, times its rolling radius (speed /
  wheel spin in straight running; where the model has no spin state, 1 / |dFx/dT| of the
  ``tyre_force_x`` output of that wheel or axle (the quasi-static wheel's own, loaded radius), else
  a wheel radius parameter: R_w, R, rolling_radius, h_0 or <axle>_UNLOADED_RADIUS).  Loads,
  shares, radii and the mass are evaluated once, at the target speed, when the loop is closed.

Conventions: SI units, ISO 8855 axes (x forward, y left, z up; yaw, steer and lateral deviation
+ to the left).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from camber.symbolic.errors import CamberError, one_of
from camber.symbolic.interface import Interface, Port

from .compiled import CompiledModel
from .compose import composed_functions
from .files import jsonable
from .paths import Path

__all__ = ["DriverParameters", "close_loop", "closed_loop_state", "operating_speed", "DRIVER_FIELDS", "G"]

#: standard gravity [m/s^2] (the mass estimate from static loads)
G = 9.80665

#: numeric fields of DriverParameters -> SI unit (each becomes the parameter ``driver_<field>``)
DRIVER_FIELDS = {
    "preview_time": "s",
    "min_preview": "m",
    "steer_gain": "",
    "lateral_integral_gain": "rad/m*s",
    "steer_rate_limit": "rad/s",
    "reaction_delay": "s",
    "lag_time": "s",
    "speed_gain": "1/s",
    "speed_integral_gain": "1/s^2",
    "curvature_feedforward": "",
    "feedforward_time": "s",
    "understeer_gradient": "rad*s^2/m",
    "sideslip_gradient": "rad*s^2/m",
}
DRIVES = ("all", "front", "rear")
#: the lag time used when a parameter override sets it to zero (a pure rate limit, stiff)
_MIN_LAG = 1e-4


@dataclass
class DriverParameters:
    """Gains and limits of the driver (SI units); each numeric field becomes a parameter
    ``driver_<field>`` of the closed loop, tunable without rebuilding it.

    Attributes
    ----------
    preview_time : float
        Preview (look-ahead) time [s]: look-ahead distance = max(V * preview_time, min_preview).
    min_preview : float
        Shortest look-ahead distance [m] (> 0).
    steer_gain : float
        Gain [-] on the pure-pursuit road-wheel angle.
    lateral_integral_gain : float
        Gain [rad/(m s)] on the time integral of the lateral deviation (removes the steady error
        on a circle; 0 = none).
    steer_rate_limit : float
        Largest road-wheel steer rate [rad/s] (> 0).
    reaction_delay : float
        Pure delay [s] of the steer command, as a first-order Pade approximant (0 = none).
    lag_time : float
        Neuromuscular first-order lag [s] of the steer (> 0).
    speed_gain : float
        Longitudinal acceleration command per speed error [1/s].
    speed_integral_gain : float
        Acceleration command per integrated speed error [1/s^2].
    curvature_feedforward : float
        Share f in [0, 1] of the path-curvature law (module docstring): 0 = pure pursuit of the
        path itself, 1 = curvature feed-forward ``atan(L kappa) + understeer_gradient V^2 kappa``
        plus pure pursuit of the path's tangent line (the error only); in between a blend.
    feedforward_time : float
        Preview time [s] (>= 0) of the curvature feed-forward: kappa is read
        ``V * feedforward_time`` ahead of the rear axle (covers the lag of steer and tyres).
    understeer_gradient : float
        Understeer gradient K [rad/(m/s^2)] of the feed-forward (Gillespie 1992, ch. 6:
        delta = L / R + K a_y); 0 = the kinematic steer L / R only.
    sideslip_gradient : float
        Rear-axle sideslip angle per lateral acceleration B [rad/(m/s^2)] (steady state, + left;
        negative for a car whose rear tyres slip outward in a turn): the tangent pursuit aims along
        ``psi + B V^2 kappa`` (the course the rear axle has on the path); 0 = along the body.
    drive : {'all', 'front', 'rear'}
        Which ``drive_torque`` inputs the speed controller uses.
    """

    preview_time: float = 1.0
    min_preview: float = 5.0
    steer_gain: float = 1.0
    lateral_integral_gain: float = 0.0
    steer_rate_limit: float = 1.0
    reaction_delay: float = 0.0
    lag_time: float = 0.05
    speed_gain: float = 1.0
    speed_integral_gain: float = 0.2
    curvature_feedforward: float = 0.0
    feedforward_time: float = 0.0
    understeer_gradient: float = 0.0
    sideslip_gradient: float = 0.0
    drive: str = "all"

    def __post_init__(self):
        for name in DRIVER_FIELDS:
            value = getattr(self, name)
            try:
                v = float(value)
            except (TypeError, ValueError):
                raise CamberError(f"driver: {name} must be a number, got {value!r}") from None
            if not math.isfinite(v):
                raise CamberError(f"driver: {name} must be finite, got {value!r}")
            setattr(self, name, v)
        for name in ("min_preview", "steer_rate_limit", "lag_time"):
            if getattr(self, name) <= 0:
                raise CamberError(f"driver: {name} must be positive, got {getattr(self, name):g}")
        for name in ("preview_time", "reaction_delay", "feedforward_time"):
            if getattr(self, name) < 0:
                raise CamberError(f"driver: {name} must be non-negative, got {getattr(self, name):g}")
        if not 0.0 <= self.curvature_feedforward <= 1.0:
            raise CamberError(f"driver: curvature_feedforward must be in [0, 1], got {self.curvature_feedforward:g}")
        if self.drive not in DRIVES:
            raise one_of("driver drive", self.drive, DRIVES, sort=False)

    def values(self) -> dict:
        """``{'driver_<field>': value}`` of the numeric fields (the closed loop's parameters)."""
        return {f"driver_{k}": float(getattr(self, k)) for k in DRIVER_FIELDS}


def _kind(cm: CompiledModel):
    return ca.SX if cm.rhs.is_a("SXFunction") else ca.MX


def _require_state(cm: CompiledModel, role: str, why: str) -> int:
    names = cm.interface.names("state", role)
    if not names:
        raise CamberError(f"close_loop: model '{cm.name}' has no state with role {role} ({why}); its states: "
                          f"{cm.interface.summary('state') or 'none'}")
    if len(names) > 1:
        raise CamberError(f"close_loop: model '{cm.name}' has several states with role {role}: {', '.join(names)}")
    return cm.state_names.index(names[0])


def _steer_inputs(cm: CompiledModel) -> tuple[list[str], bool]:
    """The handwheel input(s) if any, else every front road-wheel steer input (binding.py's rule)."""
    iface = cm.interface
    hand = iface.names("input", "handwheel_angle")
    if hand:
        return hand, True
    front = [n for n in iface.names("input", "steer_angle") if iface.inputs[n].axle == "front"]
    if not front:
        raise CamberError(f"close_loop: the driver steers the front wheels (an input with role handwheel_angle or "
                          f"steer_angle at the front); model '{cm.name}' has none (its inputs: "
                          f"{iface.summary('input') or 'none'})")
    return front, False


def _axle_inputs(cm: CompiledModel, p: np.ndarray) -> dict[str, list[int]]:
    """Indices of the inputs whose positions locate each axle (the selection of trim.wheelbase)."""
    iface = cm.interface
    pos = np.array(cm.functions["input_positions"](np.zeros(cm.n_states), np.zeros(cm.n_inputs), p), float).ravel()

    def gather(names):
        out = {"front": [], "rear": []}
        for n in names:
            axle = iface.inputs[n].axle
            if axle in out:
                out[axle].append(cm.input_names.index(n))
        return out

    sel = gather(iface.names("input", "road_height"))
    if not sel["front"] or not sel["rear"]:
        sel = gather(list(iface.inputs))
        for axle, idx in sel.items():
            declared = [i for i in idx if pos[i] != 0.0]
            if declared:
                sel[axle] = declared
    if not sel["front"] or not sel["rear"] or not np.mean(pos[sel["front"]]) > np.mean(pos[sel["rear"]]):
        raise CamberError(f"close_loop: model '{cm.name}': its inputs do not locate both axles (no wheelbase for "
                          f"the pure-pursuit steer; inputs: {cm.interface.summary('input') or 'none'})")
    return sel


def _speed_signal(cm: CompiledModel, S, xp, u_probe, pp, driven_idx: list[int]):
    """The measured speed [m/s]: output role ``speed`` (unless it depends on an input the driver
    drives: no algebraic loop), else the state with role ``longitudinal_speed`` (else ``speed``).
    Returns (expression, label)."""
    iface = cm.interface
    outs = iface.names("output", "speed")
    if len(outs) == 1:
        j = cm.output_names.index(outs[0])
        up = S.sym("u_probe", cm.n_inputs)
        dep = ca.jacobian(cm.outputs(xp, up, pp)[j], up).sparsity() if cm.n_inputs else None
        cols = set() if dep is None else {c for _, c in zip(*dep.get_triplet())}
        if not cols & set(driven_idx):
            return cm.outputs(xp, u_probe, pp)[j], f"output {outs[0]}"
    for role in ("longitudinal_speed", "speed"):
        names = iface.names("state", role)
        if len(names) == 1:
            return xp[cm.state_names.index(names[0])], f"state {names[0]}"
    raise CamberError(f"close_loop: model '{cm.name}' has no single output with role speed or state with role "
                      f"longitudinal_speed (the driver needs the vehicle's speed); its states: "
                      f"{iface.summary('state') or 'none'}")


def _longitudinal_plan(cm: CompiledModel, speed: float, p: np.ndarray, drive: str) -> dict:
    """Static loads, shares, rolling radii and mass for the speed controller (numbers)."""
    from .trim import straight_running

    iface = cm.interface

    axles = ("front", "rear") if drive == "all" else (drive,)
    drive_in = [n for n in iface.names("input", "drive_torque") if iface.inputs[n].axle in axles]   # a wheel's port carries its axle
    if not drive_in:
        raise CamberError(f"close_loop: the speed controller drives inputs with role drive_torque at the "
                          f"{' or '.join(axles)} axle; model '{cm.name}' has none (its inputs: "
                          f"{iface.summary('input') or 'none'})")
    brake_in = iface.names("input", "brake_torque")
    loads_out = iface.names("output", "normal_load")
    if not loads_out:
        raise CamberError(f"close_loop: model '{cm.name}' has no output with role normal_load (the speed "
                          "controller estimates the mass and shares the force by the static loads)")
    x0 = straight_running(cm, speed, None, p)
    y0 = np.array(cm.outputs(x0, np.zeros(cm.n_inputs), p), float).ravel()
    mass = float(sum(y0[cm.output_names.index(n)] for n in loads_out)) / G
    S = _kind(cm)
    u_sym = S.sym("u", cm.n_inputs)
    jac = np.array(ca.Function("dy_du", [u_sym], [ca.jacobian(cm.outputs(x0, u_sym, p), u_sym)])(
        np.zeros(cm.n_inputs)), float).reshape(len(cm.output_names), cm.n_inputs)     # d outputs / d inputs
    if not (math.isfinite(mass) and mass > 0):
        raise CamberError(f"close_loop: model '{cm.name}': the static normal loads sum to {mass * G:g} N")

    def load(n):
        port = iface.inputs[n]
        if port.wheel:
            found = iface.names("output", "normal_load", wheel=port.wheel)
            if found:
                return float(y0[cm.output_names.index(found[0])])
        on_axle = iface.names("output", "normal_load", axle=iface.inputs[n].axle)
        same = [m for m in iface.names("input", port.role) if iface.inputs[m].axle == iface.inputs[n].axle]
        return float(sum(y0[cm.output_names.index(m)] for m in on_axle)) / max(len(same), 1)

    def radius(n):
        port = iface.inputs[n]
        key = dict(wheel=port.wheel) if port.wheel else dict(axle=port.axle)
        spins = iface.names("state", "wheel_spin", **key)
        if not spins and port.wheel:
            spins = iface.names("state", "wheel_spin", axle=iface.inputs[n].axle)
        if spins:
            w = float(x0[cm.state_names.index(spins[0])])
            if abs(w) > 1e-9 and speed != 0:
                return speed / w
        # no spin state: the torque acts on the tyre force directly, Fx = T / R (quasi-static wheel), so the
        # model's own radius (loaded, as its tyre model gives it) is 1 / |dFx/dT| at straight running
        forces = iface.names("output", "tyre_force_x", **key)
        if not forces and port.wheel:
            forces = iface.names("output", "tyre_force_x", axle=iface.inputs[n].axle)
        if forces:
            gain = float(sum(jac[cm.output_names.index(f), cm.input_names.index(n)] for f in forces))
            if math.isfinite(gain) and abs(gain) > 1e-9:
                return 1.0 / abs(gain)
        axle = iface.inputs[n].axle
        for name in (f"R_w{axle[0]}", "R_w", "R", "rolling_radius", "h_0", f"{axle}_UNLOADED_RADIUS",
                     "UNLOADED_RADIUS"):
            if name in cm.parameter_names:
                return float(p[cm.parameter_names.index(name)])
        raise CamberError(f"close_loop: model '{cm.name}': no wheel_spin state, tyre_force_x output that the torque "
                          f"acts on, or wheel radius parameter (R_w, {axle}_UNLOADED_RADIUS) to find the rolling "
                          f"radius of input '{n}'")

    def shares(names):
        loads = {n: load(n) for n in names}
        total = sum(loads.values())
        if not total > 0:
            raise CamberError(f"close_loop: model '{cm.name}': zero static load on {', '.join(names)}")
        return {n: loads[n] / total * radius(n) for n in names}

    plan = {"mass": mass, "drive": shares(drive_in)}
    plan["brake"] = shares(brake_in) if brake_in else {n: -k for n, k in plan["drive"].items()}
    plan["brake_inputs"] = bool(brake_in)
    return plan


def close_loop(cm: CompiledModel, path: Path | None = None, speed: float | None = None,
               driver: DriverParameters | None = None, params=None, name: str | None = None) -> CompiledModel:
    """A new compiled model: ``cm`` with a driver that follows ``path`` and/or holds ``speed``.

    Parameters
    ----------
    cm : CompiledModel
        The vehicle (the plant).  A native model is composed through its in-process twin.
    path : Path, optional
        Reference path (earth axes, m).  Given: the driver steers (the steer inputs leave the
        closed loop's inputs); None: the steer inputs stay inputs.
    speed : float, optional
        Target speed [m/s] (the default of the parameter ``driver_target_speed``).  Given: a PI
        speed controller drives the drive/brake torque inputs (they leave the inputs; the input
        ``target_speed_change`` [m/s] is added); None: the longitudinal inputs stay inputs.
    driver : DriverParameters, optional
        Gains and limits (defaults: :class:`DriverParameters`); they become the defaults of the
        parameters ``driver_<field>``.
    params : dict or array_like, optional
        Plant parameter overrides used to locate the axles and, with ``speed``, to find the static
        loads, rolling radii and mass at straight running.
    name : str, optional
        Name of the closed loop (default ``'<model>+driver'``).

    Returns
    -------
    CompiledModel
        States: the plant's, then ``driver_steer`` (road-wheel angle [rad], role steer_angle),
        ``driver_delay`` [rad] and ``driver_lateral_integral`` [m s] (controller_state) with a path,
        ``driver_speed_integral`` [m] (controller_state) with a speed.  Inputs: the plant's that the
        driver does not drive, plus ``target_speed_change`` (role target_speed) with a speed.
        Parameters: the plant's, every ``driver_<field>`` and ``driver_target_speed`` [m/s].
        Outputs: the plant's, plus ``driver_steer_command`` [rad] (the road-wheel command before
        delay, lag and rate limit) and ``lateral_deviation`` [m] (role lateral_deviation, + left
        of the path) with a path, ``driver_force`` [N] (the longitudinal force command) with a speed.
        Start it with :func:`closed_loop_state`.

    Raises
    ------
    CamberError
        One line naming the role the driver needs and the model lacks (position_x, position_y,
        heading, handwheel_angle or steer_angle, drive_torque, normal_load, a speed), or the bad
        argument.
    """
    if not isinstance(cm, CompiledModel):
        raise CamberError(f"close_loop: expected a compiled model, got {type(cm).__name__}")
    if path is None and speed is None:
        raise CamberError("close_loop: give a path to follow, a target speed, or both")
    if path is not None and not isinstance(path, Path):
        raise CamberError(f"close_loop: path must be a camber.codegen.paths.Path, got {type(path).__name__}")
    if speed is not None:
        try:
            speed = float(speed)
        except (TypeError, ValueError):
            raise CamberError(f"close_loop: speed must be a number [m/s], got {speed!r}") from None
        if not math.isfinite(speed) or speed < 0:
            raise CamberError(f"close_loop: speed must be finite and non-negative [m/s], got {speed!r}")
    driver = DriverParameters() if driver is None else driver
    if not isinstance(driver, DriverParameters):
        raise CamberError(f"close_loop: driver must be DriverParameters, got {type(driver).__name__}")
    plant = cm.vm if getattr(cm, "vm", None) is not None else cm
    if getattr(plant, "interface", None) is None:
        raise CamberError(f"close_loop: model '{cm.name}' has no interface (roles of its states and inputs)")
    iface = plant.interface
    p_num = plant.parameter_vector(params)

    # --- what the driver reads and drives ----------------------------------------------------------
    driven: dict[str, object] = {}          # plant input name -> SX expression (filled below)
    if path is not None:
        ix = _require_state(plant, "position_x", "the driver follows a path by the vehicle's earth-fixed position")
        iy = _require_state(plant, "position_y", "the driver follows a path by the vehicle's earth-fixed position")
        ipsi = _require_state(plant, "heading", "the driver aims along the vehicle's heading")
        steer_names, hand = _steer_inputs(plant)
        axle_idx = _axle_inputs(plant, p_num)
    plan = _longitudinal_plan(plant, speed, p_num, driver.drive) if speed is not None else None
    if path is not None:
        driven.update({n: None for n in steer_names})
    if plan is not None:
        driven.update({n: None for n in plan["drive"]})
        driven.update({n: None for n in plan["brake"]})
    open_inputs = [n for n in plant.input_names if n not in driven]

    # --- symbols -------------------------------------------------------------------------------------
    S = _kind(plant)
    nxp, npp = plant.n_states, plant.n_params
    d_states: list[tuple[str, Port]] = []
    if path is not None:
        d_states += [("driver_steer", Port("steer_angle", axle="front", description="road-wheel steer angle the "
                                           "driver holds (after delay, lag and rate limit)")),
                     ("driver_delay", Port("controller_state", unit="rad", description="state of the first-order "
                                           "Pade approximant of the driver's reaction delay")),
                     ("driver_lateral_integral", Port("controller_state", unit="m*s", description="time integral "
                                                      "of the lateral deviation from the path"))]
    if plan is not None:
        d_states += [("driver_speed_integral", Port("controller_state", unit="m", description="time integral of "
                                                    "the speed error (target - actual)"))]
    d_params = [(f"driver_{k}", u, float(getattr(driver, k))) for k, u in DRIVER_FIELDS.items()]
    d_params.append(("driver_target_speed", "m/s", float(speed) if speed is not None else 0.0))
    extra_inputs = [("target_speed_change", Port("target_speed", description="added to driver_target_speed"))] \
        if plan is not None else []
    clash = {n for n, *_ in d_states} & set(plant.state_names) | {n for n, *_ in d_params} & set(plant.parameter_names) \
        | {n for n, _ in extra_inputs} & set(plant.input_names)
    if clash:
        raise CamberError(f"close_loop: model '{cm.name}' already has signals named {', '.join(sorted(clash))}")

    nd, nuo = len(d_states), len(open_inputs) + len(extra_inputs)
    x = S.sym("x", nxp + nd)
    u = S.sym("u", nuo)
    p = S.sym("p", npp + len(d_params))
    xp, xd, pp = x[:nxp], x[nxp:], p[:npp]
    dstate = {n: xd[k] for k, (n, _) in enumerate(d_states)}
    dpar = {n: p[npp + k] for k, (n, *_) in enumerate(d_params)}
    uin = {n: u[k] for k, n in enumerate(open_inputs)}
    zero_x, zero_u = S.zeros(nxp), S.zeros(plant.n_inputs)

    # measured speed: plant outputs with the driven inputs at zero (no algebraic loop)
    u_probe = ca.vertcat(*[uin.get(n, S(0)) for n in plant.input_names]) if plant.n_inputs else S(0, 1)
    V, v_label = _speed_signal(plant, S, xp, u_probe, pp, [plant.input_names.index(n) for n in driven])

    rates: dict[str, object] = {}
    outputs: list[tuple[str, Port, object]] = []
    info: dict = {"plant": cm.name, "states": [n for n, _ in d_states], "speed_signal": v_label,
                  "open_inputs": open_inputs}
    if path is not None:
        pos = plant.functions["input_positions"](zero_x, zero_u, pp)
        front = sum(pos[i] for i in axle_idx["front"]) / len(axle_idx["front"])
        rear = sum(pos[i] for i in axle_idx["rear"]) / len(axle_idx["rear"])
        L = front - rear                                    # wheelbase [m] (trim.wheelbase)
        X, Y, psi = xp[ix], xp[iy], xp[ipsi]
        c, s = ca.cos(psi), ca.sin(psi)
        Xr, Yr = X + rear * c, Y + rear * s                 # rear axle (rear < 0: behind)
        ld = ca.fmax(V * dpar["driver_preview_time"], dpar["driver_min_preview"])
        Xt, Yt = path.target(Xr, Yr, psi, ld)
        dx, dy = Xt - Xr, Yt - Yr
        ex, ey = c * dx + s * dy, -s * dx + c * dy          # target in vehicle axes
        d2 = ca.fmax(ex ** 2 + ey ** 2, 1e-12)
        e_lat = path.lateral_error(X, Y)
        # pure pursuit: delta = atan(2 L sin(eta) / d), sin(eta) = e_y / d (Coulter 1992)
        pursuit = ca.atan(2 * L * ey / d2)
        f_ff = dpar["driver_curvature_feedforward"]
        try:
            # pure pursuit of the path's tangent line at the rear axle's projection: the error only
            e_r, th = path.lateral_error(Xr, Yr), path.heading_at(Xr, Yr)
            X0, Y0 = Xr + e_r * ca.sin(th), Yr - e_r * ca.cos(th)       # the projection (left normal -sin, cos)
            dxt, dyt = X0 + ld * ca.cos(th) - Xr, Y0 + ld * ca.sin(th) - Yr
            # aimed along the rear axle's expected steady course psi + B a_y (B = sideslip_gradient, a_y =
            # V^2 kappa at the rear axle): a car on the path with its steady sideslip sees no error.  The
            # measured course (psi + atan((v_y + x_r r) / v_x)) would do the same but feeds the sideslip
            # back and leaves the loop poorly damped (at 80 km/h on the linear single track: unstable
            # with a 0.3 s preview); the body heading alone gives damping
            kappa_r = path.curvature_ahead(Xr, Yr, 0.0)
            chi = psi + dpar["driver_sideslip_gradient"] * V ** 2 * kappa_r
            eyt = -ca.sin(chi) * dxt + ca.cos(chi) * dyt
            tangent = ca.atan(2 * L * eyt / ca.fmax(dxt ** 2 + dyt ** 2, 1e-12))
            # curvature feed-forward: delta = L / R + K a_y (Gillespie 1992, ch. 6), the kinematic part as atan
            kappa = path.curvature_ahead(Xr, Yr, V * dpar["driver_feedforward_time"])
            feedforward = ca.atan(L * kappa) + dpar["driver_understeer_gradient"] * V ** 2 * kappa
            law = (1 - f_ff) * pursuit + f_ff * (feedforward + tangent)
        except NotImplementedError:
            if driver.curvature_feedforward:
                raise CamberError(f"close_loop: the path {path.describe()} has no heading_at / curvature_ahead "
                                  "(the curvature feed-forward needs them); use curvature_feedforward=0") from None
            law = pursuit
        command = dpar["driver_steer_gain"] * law \
            - dpar["driver_lateral_integral_gain"] * dstate["driver_lateral_integral"]
        T = dpar["driver_reaction_delay"]
        on = T > 0
        z = dstate["driver_delay"]
        delayed = ca.if_else(on, 2 * z - command, command)          # Pade (1 - sT/2)/(1 + sT/2)
        rates["driver_delay"] = ca.if_else(on, (command - z) / ca.fmax(T / 2, 1e-12), 0)
        lag = ca.fmax(dpar["driver_lag_time"], _MIN_LAG)
        limit = dpar["driver_steer_rate_limit"]
        delta = dstate["driver_steer"]
        rates["driver_steer"] = ca.fmin(ca.fmax((delayed - delta) / lag, -limit), limit)
        rates["driver_lateral_integral"] = e_lat
        ratios = plant.functions["input_ratios"](zero_x, zero_u, pp)
        for n in steer_names:
            driven[n] = delta * ratios[plant.input_names.index(n)] if hand else delta
        outputs += [("driver_steer_command", Port("other", unit="rad", description="driver's road-wheel steer command "
                                                 "before delay, lag and rate limit (+ left)"), command),
                    ("lateral_deviation", Port("lateral_deviation", description="lateral distance of the reference "
                                               "point from the path, + left of it"), e_lat)]
        info.update(path=path.describe(), steer_inputs=steer_names, handwheel=hand)
    if plan is not None:
        target = dpar["driver_target_speed"] + u[len(open_inputs)]
        err = target - V
        accel = dpar["driver_speed_gain"] * err + dpar["driver_speed_integral_gain"] * dstate["driver_speed_integral"]
        force = plan["mass"] * accel
        rates["driver_speed_integral"] = err
        for n, k in plan["drive"].items():
            driven[n] = k * ca.fmax(force, 0)
        for n, k in plan["brake"].items():
            driven[n] = (driven[n] if n in plan["drive"] else 0) + k * ca.fmax(-force, 0)
        outputs.append(("driver_force", Port("other", unit="N", description="the driver's longitudinal force command "
                                             "(+ drives, - brakes)"), force))
        info.update(mass=plan["mass"], drive_shares=plan["drive"], brake_shares=plan["brake"],
                    target_speed=float(speed))

    # --- the composed functions ----------------------------------------------------------------------
    u_full = ca.vertcat(*[driven[n] if n in driven else uin[n] for n in plant.input_names]) \
        if plant.n_inputs else S(0, 1)
    xd_dot = ca.vertcat(*[rates[n] for n, _ in d_states]) if nd else S(0, 1)
    open_idx = [plant.input_names.index(n) for n in open_inputs]

    def pick(vec, extra_value):
        parts = [vec[i] for i in open_idx] + [S(extra_value)] * len(extra_inputs)
        return ca.vertcat(*parts) if parts else S(0, 1)

    functions = composed_functions(plant, x, u, p, plant_state=xp, plant_inputs=u_full, plant_params=pp,
                                   extra_rates=xd_dot, extra_outputs=ca.vertcat(*[e for *_, e in outputs]),
                                   select_inputs=pick)
    interface = Interface(
        states={**iface.states, **{n: port for n, port in d_states}},
        inputs={**{n: iface.inputs[n] for n in open_inputs}, **{n: port for n, port in extra_inputs}},
        outputs={**iface.outputs, **{n: port for n, port, _ in outputs}})
    units = dict(plant.units)
    units.update({n: port.unit for n, port in d_states})
    units.update({n: port.unit for n, port in extra_inputs})
    units.update({n: port.unit for n, port, _ in outputs})
    p_units = list(plant.parameter_units) if plant.parameter_units else [None] * npp
    digest = hashlib.sha256((str(plant.info.get("fingerprint", plant.name)) + repr(sorted(info.items(), key=str))
                             + repr([n for n, *_ in d_params])).encode()).hexdigest()
    meta = dict(plant.info, fingerprint=digest, driver=jsonable(info),
                rhs_instructions=int(functions["rhs"].n_instructions()))
    meta.pop("native", None)
    return CompiledModel(name or f"{cm.name}+driver", list(plant.state_names) + [n for n, _ in d_states],
                         open_inputs + [n for n, _ in extra_inputs],
                         list(plant.parameter_names) + [n for n, *_ in d_params],
                         list(plant.output_names) + [n for n, *_ in outputs], plant.n_coordinates,
                         np.concatenate([plant.defaults, [v for *_, v in d_params]]), units, functions, meta,
                         p_units + [u_ for _, u_, _ in d_params], interface, plant.n_speeds)


def closed_loop_state(clm: CompiledModel, plant_x0, params=None, inputs=None) -> np.ndarray:
    """The closed loop's start state: the plant's ``plant_x0`` with the driver settled on it.

    The steer states (``driver_steer``, ``driver_delay``) take the driver's command at ``plant_x0``
    (so the steer starts without a jump), the lateral integral starts at 0, and the speed
    integral starts at ``-a0 / speed_integral_gain`` with a0 the coasting acceleration of the speed
    state at ``plant_x0`` (zero driver force): the controller starts by commanding the force that
    holds the drag and rolling resistance (exactly where the force acts directly on the speed, as
    in quasi-static wheel models; to first order where wheel spins carry it).

    Parameters
    ----------
    clm : CompiledModel
        A model made by :func:`close_loop`.
    plant_x0 : array_like
        The plant's state (e.g. :func:`camber.codegen.trim.straight_running` of the plant).
    params : dict or array_like, optional
        Parameter overrides of the closed loop (plant and ``driver_*``).
    inputs : dict or array_like, optional
        The closed loop's inputs at the start (default zero).

    Returns
    -------
    numpy.ndarray
        The full state vector (plant states, then driver states).
    """
    drv = (clm.info or {}).get("driver")
    if drv is None:
        raise CamberError(f"closed_loop_state: model '{clm.name}' was not made by close_loop")
    names = drv["states"]
    x0p = np.asarray(plant_x0, float).ravel()
    nxp = clm.n_states - len(names)
    if x0p.size != nxp:
        raise CamberError(f"closed_loop_state: expected the plant's {nxp} states, got {x0p.size}")
    p = clm.parameter_vector(params)
    if inputs is None:
        u = np.zeros(clm.n_inputs)
    elif isinstance(inputs, dict):
        u = np.zeros(clm.n_inputs)
        for k, v in inputs.items():
            if k not in clm.input_names:
                raise one_of("input", k, clm.input_names, context=f"model '{clm.name}'", sort=False)
            u[clm.input_names.index(k)] = float(v)
    else:
        u = np.asarray(inputs, float).ravel()
    x = np.concatenate([x0p, np.zeros(len(names))])
    if "driver_steer" in names:
        y = np.array(clm.outputs(x, u, p), float).ravel()
        cmd = float(y[clm.output_names.index("driver_steer_command")])
        x[clm.state_names.index("driver_steer")] = cmd
        x[clm.state_names.index("driver_delay")] = cmd
    if "driver_speed_integral" in names:
        from .trim import speed_state

        vname = speed_state(clm)
        if vname is not None:
            iv, ii = clm.state_names.index(vname), clm.state_names.index("driver_speed_integral")
            ki = float(p[clm.parameter_names.index("driver_speed_integral_gain")])
            coasting = p.copy()                      # both gains zero: no driver force
            for k in ("driver_speed_gain", "driver_speed_integral_gain"):
                coasting[clm.parameter_names.index(k)] = 0.0
            a0 = float(np.array(clm.rhs(x, u, coasting), float).ravel()[iv])
            # the integral whose command cancels the coasting acceleration a0
            if ki != 0 and math.isfinite(a0):
                x[ii] = -a0 / ki
    return x


def operating_speed(cm: CompiledModel, params=None) -> float | None:
    """The speed [m/s] a closed loop holds: its parameter ``driver_target_speed`` (with ``params``
    applied), or None for a model without a speed controller (not made by :func:`close_loop` with
    a speed).

    A closed loop trims (:func:`camber.codegen.trim.straight_running`) only at this speed: elsewhere
    the speed integral's derivative, the speed error, cannot vanish.  Analyses that linearise a
    model in straight running (``camber.codegen.integrators.stability``) should run a closed loop
    here: ``stability(clm, speed=operating_speed(clm))``.

    Parameters
    ----------
    cm : CompiledModel
    params : dict or array_like, optional
        Parameter overrides (e.g. ``{'driver_target_speed': 25.0}``).
    """
    drv = (getattr(cm, "info", None) or {}).get("driver")
    if not drv or "driver_speed_integral" not in drv.get("states", ()) \
            or "driver_target_speed" not in cm.parameter_names:
        return None
    return float(cm.parameter_vector(params)[cm.parameter_names.index("driver_target_speed")])
