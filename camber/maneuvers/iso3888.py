"""ISO 3888 severe lane changes, driven by the path-following driver through a cone lane.

* ``'iso3888-1'`` (:class:`DoubleLaneChange`): ISO 3888-1:2018 *Passenger cars - Test track for a
  severe lane-change manoeuvre - Part 1: Double lane-change*;
* ``'iso3888-2'`` (:class:`ObstacleAvoidance`): ISO 3888-2:2011 *... Part 2: Obstacle avoidance*
  (the "moose test").

The track is Table 1 of each part (section lengths, lane widths from the vehicle width w [m]; x
along the track from the entry gate, y + left of the entry lane's centre line, the lane change to
the left), tabulated and built once in :mod:`camber.codegen.tracks` for this manoeuvre and the
minimum-time lane change.

The exit lanes (sections 5 and 6) share the entry lane's right boundary.  The ISO 3888-1 lane
offset of 3.5 m is taken between the right-hand boundaries of sections 1 and 3 (so section 3's
centre is 3.5 + (w3 - w1)/2 m left of section 1's, 3.59 m for w = 1.8 m).  The evidence is
indirect (the standard's Figure 1 itself was not available to check): MathWorks' Simscape Vehicle
Templates (``sm_car_trajectory_double_lane_change_iso3888``: cone sets 3.5 m apart with equal lane
widths, where boundary and centre offsets coincide) and Inertial Simulation's CARLA/Mcity ISO
3888-1 example (lanes 3.5 m apart) shift the lane by 3.5 m; Project Chrono's
``demo_VEH_HMMWV_DoubleLaneChange`` alone puts section 3's right boundary 3.5 m left of section
1's *centre line* (``ofsB = widthB / 2 + 3.5``, a 4.7 m centre shift for w = 1.8 m), while its
ISO 3888-2 geometry (``widthB / 2 + widthA / 2 + 1``) is the one here.  All three use Table 1's
section lengths; Chrono also its lane widths.
The cones stand on the boundary lines (the lane limits are tangent to the cones' bases, clause 4.2),
here at the entry, middle and exit of each gated section.

The test (ISO 3888-1 clause 5 / ISO 3888-2 Annex A): the vehicle enters at the test speed and is
driven through the lane; a run is valid when no cone is touched.  Here the driver
(:func:`camber.codegen.driver.close_loop`) follows, from straight running on the path, either the
path a test driver flies (option ``path='lane_width'``, the default of both parts,
:func:`lane_change_path`: the lane changes start inside the entry lane and end inside the exit
lane, using the lane widths up to ``path_margin`` from the cones, and in the lanes entered at a
yaw angle up to ``path_margin + yawed_lane_margin``; at 80 km/h ISO 3888-1 then asks
V^2 kappa = 4.4 m/s^2 instead of 13.3) or the lane centre lines (``path='centre'``,
:func:`lane_center_path`, cosine blends across the free sections 2 and 4).  ISO 3888-2's short
middle and exit lanes are entered yawed, where the body's corners sweep wider than the reference
point and the driver's tracking error (0.06 m at 30 km/h, 0.17 m at 60 km/h on the single track)
is largest, while the entry lane is driven straight: a uniform margin either leaves no room for
that (the single track failed at 30 km/h with 0.1 m) or, limited by the 0.215 m slack of the
narrow entry lane, too little; the centre-line path keeps 0.5-0.6 m there but asks
V^2 kappa = 21 m/s^2 at 52.5 km/h, the single track's highest passing speed on it.  With
``path_margin`` 0.1 m and ``yawed_lane_margin`` 0.3 m (ISO 3888-2's defaults) the path asks
V^2 kappa = 0.0483 V^2 (9.0 m/s^2 at 49 km/h, 21 m/s^2 at 75 km/h) and the linear single track passes up
to 75.6 km/h (0.1 / 0.2 m extra: 66.3 / 75.0 km/h).  The
driver steers by the path's curvature feed-forward (option ``curvature_feedforward``, 0.25 s
ahead, with the vehicle's understeer and rear-sideslip gradients from steady turns at the entry
speed, ``understeer_feedforward``) plus pure pursuit of the error; a cone is hit when any corner
of the vehicle's footprint (a rectangle of the option
``vehicle_width`` by ``front_overhang + wheelbase + rear_overhang`` about the axles, at the
reference point's X, Y and heading) crosses a lane boundary inside a gated section (the
footprint's edges are intersected with the entry and exit lines too).  ISO 3888-1 holds the speed
(PI speed control), ISO 3888-2 releases the throttle at the entry gate (option ``coast``: the
drive torque that held the speed is removed when the reference point reaches the gate).  With
``search`` the highest passing entry speed is found by bisection (tolerance ``search_tolerance``).
Measured (dt 2.5-5 ms): the single track with linear tyres passes up to 85 km/h, Maalej's Model A
(mf61_example.tir) up to 86.7 km/h (peak lateral acceleration 4.1 m/s^2 at 80 km/h against the
path's 4.38).

SI units (speeds m/s), ISO 8855 axes (x forward, y left, yaw and steer + left).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from camber.codegen.tracks import (ISO3888_1_OFFSET, ISO3888_2_GAP, ISO3888_2_MIN_EXIT_WIDTH,  # the geometry
                                   SECTION_LENGTHS, Section, cone_positions, footprint_corners, gate_clearances,
                                   lane_center_path, lane_change_path, lane_widths, track_sections)
from camber.symbolic.errors import CamberError

from .base import Maneuver, ManeuverResult, Need, Option, has_signal, signal
from .binding import steer_input_names, steering_ratio, time_input

__all__ = ["DoubleLaneChange", "ObstacleAvoidance", "Section", "track_sections", "lane_widths", "cone_positions",
           "lane_center_path", "lane_change_path",
           "footprint_corners", "gate_clearances", "SECTION_LENGTHS", "ISO3888_1_OFFSET",
           "ISO3888_2_GAP", "ISO3888_2_MIN_EXIT_WIDTH"]

def _axle_positions(cm, p) -> tuple[float, float]:
    """(front, rear) axle positions [m] from the inputs' declared positions (the vehicle footprint needs them)."""
    from camber.codegen.trim import axle_positions

    return axle_positions(cm, p)


class _ISO3888(Maneuver):
    """Shared implementation of the two parts (see the module docstring)."""

    standard_key: str = ""
    needs = (Need("state", ("position_x",), why="the driver follows the lane by the earth-fixed position"),
             Need("state", ("position_y",), why="the driver follows the lane by the earth-fixed position"),
             Need("state", ("heading",), why="the vehicle footprint and the driver's aim"),
             Need("state", ("longitudinal_speed",), why="the test is driven at speed"),
             Need("input", ("handwheel_angle", "steer_angle"), axle="front", why="the driver steers"))

    @classmethod
    def _options(cls, speed: float, coast: bool, approach: float, path: str, margin: float,
                 yawed_margin: float = 0.0) -> dict:
        return {
            "speed": Option(speed, "m/s", "entry speed (80 km/h)"),
            "vehicle_width": Option(1.8, "m", "vehicle width w that sets the lane widths (Table 1); default 1.8 m, "
                                    "a mid-size car"),
            "front_overhang": Option(0.9, "m", "footprint ahead of the front axle"),
            "rear_overhang": Option(1.0, "m", "footprint behind the rear axle"),
            "direction": Option("left", "", "side of the (first) lane change", choices=("left", "right")),
            "approach": Option(approach, "m", "straight run of the reference point before the entry gate"),
            "run_out": Option(20.0, "m", "distance simulated beyond the last section"),
            "coast": Option(coast, "", "release the throttle at the entry gate (ISO 3888-2); otherwise a PI "
                            "driver holds the speed"),
            "path": Option(path, "", "reference path: 'lane_width' uses the lanes' width (transitions reach "
                           "into the gated sections, lane_change_path; the default), 'centre' follows "
                           "the lane centre lines (transitions confined to the free sections, lane_center_path)",
                           choices=("lane_width", "centre")),
            "path_margin": Option(margin, "m", "clearance kept between the footprint and the cones by the "
                                  "'lane_width' path (covers the driver's tracking error and the footprint's yaw; "
                                  "0.1 m; in the lanes entered yawed, yawed_lane_margin more)"),
            "yawed_lane_margin": Option(yawed_margin, "m", "extra clearance the 'lane_width' path keeps in the "
                                        "lanes after the entry lane, entered at a yaw angle (the body's corners "
                                        "sweep wider and the driver's error is largest there; ISO 3888-1 0, "
                                        "ISO 3888-2 0.3 m)"),
            "path_blend": Option("cosine", "", "shape of the path's transitions",
                                 choices=("cosine", "cubic", "quintic")),
            "preview_time": Option(0.5, "s", "driver preview time (look-ahead = max(V * preview_time, min_preview))"),
            "min_preview": Option(5.0, "m", "driver's shortest look-ahead distance"),
            "steer_gain": Option(1.0, "", "gain on the pure-pursuit road-wheel angle"),
            "lateral_integral_gain": Option(0.0, "rad/m*s", "gain on the integral of the lateral deviation"),
            "steer_rate_limit": Option(1.0, "rad/s", "largest road-wheel steer rate"),
            "curvature_feedforward": Option(1.0, "", "share (0..1) of the driver's path-curvature feed-forward with "
                                            "tangent-line pursuit of the error (0 = pure pursuit of the path)"),
            "feedforward_time": Option(0.25, "s", "preview time of the curvature feed-forward (covers the steer "
                                      "lag and the tyres' build-up: 0.25 s tracks the single track to 5 cm at "
                                      "80 km/h)"),
            "understeer_feedforward": Option(True, "", "add the vehicle's understeer gradient K V^2 kappa to the "
                                             "feed-forward (K from steady turns at the entry speed, ISO 4138)"),
            "reaction_delay": Option(0.0, "s", "driver reaction delay (first-order Pade)"),
            "lag_time": Option(0.05, "s", "neuromuscular lag of the steer"),
            "steering_ratio": Option(16.0, "", "handwheel / road-wheel ratio for a model without a handwheel "
                                     "input (for the peak handwheel angle; a model's own ratio otherwise)"),
            "search": Option(False, "", "find the highest passing entry speed by bisection"),
            "search_min": Option(40.0 / 3.6, "m/s", "lower end of the speed search"),
            "search_max": Option(120.0 / 3.6, "m/s", "upper end of the speed search"),
            "search_tolerance": Option(1.0 / 3.6, "m/s", "bracket width at which the search stops (1 km/h)"),
            "dt": Option(2e-3, "s", "integration step and sample interval"),
            "integrator": Option("rk4", "", "integration method",
                                 choices=("rk4", "rk2", "semi-implicit", "euler", "cvodes")),
        }

    # -- geometry ----------------------------------------------------------------------------
    def sections(self) -> list[Section]:
        """The track with the entry gate at ``x = approach`` (the reference point starts at x = 0)."""
        return track_sections(self.standard_key, self.vehicle_width, self.direction, x0=self.approach)

    def _validate(self) -> None:
        for key in ("speed", "vehicle_width", "min_preview", "steer_rate_limit", "lag_time", "steering_ratio",
                    "dt", "search_min", "search_max", "search_tolerance"):
            if not self.values[key] > 0:
                raise CamberError(f"manoeuvre '{self.name}': option '{key}' must be positive, got {self.values[key]}")
        for key in ("front_overhang", "rear_overhang", "approach", "run_out", "preview_time", "reaction_delay",
                    "path_margin", "yawed_lane_margin"):
            if not self.values[key] >= 0:
                raise CamberError(f"manoeuvre '{self.name}': option '{key}' must be >= 0, got {self.values[key]}")
        if self.search and not self.search_max > self.search_min:
            raise CamberError(f"manoeuvre '{self.name}': option 'search_max' must exceed 'search_min'")

    def _driver(self):
        from camber.codegen.driver import DriverParameters

        return DriverParameters(preview_time=self.preview_time, min_preview=self.min_preview,
                                steer_gain=self.steer_gain, lateral_integral_gain=self.lateral_integral_gain,
                                steer_rate_limit=self.steer_rate_limit, reaction_delay=self.reaction_delay,
                                lag_time=self.lag_time, curvature_feedforward=self.curvature_feedforward,
                                feedforward_time=self.feedforward_time)

    def _understeer(self, cm, speed: float, p: np.ndarray, rear: float) -> tuple[float, float, str | None]:
        """(K, B, note) for the driver's feed-forward at ``speed``: the linear-range understeer gradient
        K [rad/(m/s^2)] and the rear axle's sideslip gradient B = d beta_r / d a_y [rad/(m/s^2)],
        beta_r = atan((v_y + x_r r) / v_x) (x_r = ``rear`` < 0 the rear axle's position), both from
        steady turns at a_y = 0.5, 1, 2 m/s^2 (:func:`camber.codegen.trim.understeer_gradient`,
        ISO 4138); (0, 0, why) when the option is off or no steady turn is found."""
        if not self.understeer_feedforward or not self.curvature_feedforward:
            return 0.0, 0.0, None
        from camber.codegen.trim import understeer_gradient

        try:
            res = understeer_gradient(cm, speed, [0.5, 1.0, 2.0], params=p, steering_ratio=self.steering_ratio)
        except CamberError as exc:
            return 0.0, 0.0, f"no understeer feed-forward at {speed * 3.6:.1f} km/h ({exc})"
        K = float(res.value)
        B = 0.0
        names = [cm.interface.names("state", r) for r in ("longitudinal_speed", "lateral_speed", "yaw_rate")]
        if all(len(n) == 1 for n in names):
            iu, iv, ir = (cm.state_names.index(n[0]) for n in names)
            ay = np.array([t.lateral_acceleration for t in res.turns])
            beta_r = np.array([math.atan2(t.x[iv] + rear * t.x[ir], t.x[iu]) for t in res.turns])
            B = float(np.polyfit(ay, beta_r, 1)[0])
        if not (math.isfinite(K) and math.isfinite(B)):
            return 0.0, 0.0, "understeer / sideslip gradient not finite: feed-forward without them"
        return K, B, None

    def reference_path(self, sections: list[Section] | None = None):
        """The driver's reference path (option ``path``): :func:`lane_change_path` or
        :func:`lane_center_path` through ``sections`` (default :meth:`sections`)."""
        sections = self.sections() if sections is None else sections
        if self.path == "centre":
            return lane_center_path(sections, blend=self.path_blend)
        return lane_change_path(sections, self.vehicle_width, self.path_margin, self.path_blend,
                                yawed_margin=self.yawed_lane_margin)

    # -- one run -----------------------------------------------------------------------------
    def _trial(self, cm, clm, sections, path, speed: float, p_plant: np.ndarray, geometry: dict) -> dict:
        """Simulate one entry speed; returns {'result', 'clearances', 'passed', 'error'}."""
        from camber.codegen.driver import closed_loop_state
        from camber.codegen.simulate import simulate
        from camber.codegen.trim import straight_running, trim_straight

        inputs = {}
        if self.coast:
            try:                       # the drive torque that holds the speed, released at the entry gate
                trim = trim_straight(cm, speed, None, p_plant, hold_speed=True)
                x0p, hold = trim.x, {n: float(trim.u[cm.input_names.index(n)])
                                     for n in cm.interface.names("input", "drive_torque")}
            except CamberError:
                x0p, hold = straight_running(cm, speed, None, p_plant), {}
            t_gate = self.approach / speed
            for n, torque in hold.items():
                inputs[n] = time_input(lambda t, T=torque: np.where(np.asarray(t) < t_gate, T, 0.0),
                                       lambda t: 0.0 * np.asarray(t), name=f"hold {n} until the entry gate")
        else:
            x0p = straight_running(cm, speed, None, p_plant)
        # start on the path (it holds its entry level before the first transition)
        iy = cm.state_names.index(cm.find("state", "position_y"))
        ix = cm.state_names.index(cm.find("state", "position_x"))
        x0p = np.array(x0p, float)
        x0p[iy] = float(path.y_at(float(x0p[ix])))
        pv = np.concatenate([p_plant, clm.defaults[cm.n_params:]])
        K, B, why = self._understeer(cm, speed, p_plant, geometry["rear_axle"])
        pv[clm.parameter_names.index("driver_understeer_gradient")] = K
        pv[clm.parameter_names.index("driver_sideslip_gradient")] = B
        if not self.coast:
            pv[clm.parameter_names.index("driver_target_speed")] = speed
        x0 = closed_loop_state(clm, x0p, pv)
        length = sections[-1].x_end + self.run_out
        n = max(2, int(math.ceil(length / speed / self.dt)))
        t = self.dt * np.arange(n + 1)
        try:
            res = simulate(clm, t, inputs, x0=x0, params=pv, method=self.integrator)
        except CamberError as exc:
            return {"result": None, "clearances": {}, "passed": False, "error": str(exc), "understeer_gradient": K,
                    "sideslip_gradient": B, "note": why}
        X, Y, psi = (res[clm.find("state", r)] for r in ("position_x", "position_y", "heading"))
        cx, cy = footprint_corners(X, Y, psi, geometry["front"], geometry["rear"], self.vehicle_width)
        gates = gate_clearances(sections, cx, cy)
        reached = bool(np.max(cx) >= sections[-1].x_end)
        passed = reached and not any(g["hit"] for g in gates.values())
        return {"result": res, "clearances": gates, "passed": passed, "error": None if reached else
                "the vehicle did not reach the end of the track", "understeer_gradient": K, "sideslip_gradient": B,
                "note": why}

    def run(self, cm, params=None, progress: Callable[[str], None] | None = None) -> ManeuverResult:
        """Drive the lane change on ``cm`` (at ``speed``, or the search for the highest passing speed).

        Parameters
        ----------
        cm : CompiledModel
            A moving vehicle with position_x, position_y and heading states and a front steer input.
        params : dict or array_like, optional
            Parameter overrides of the vehicle.
        progress : callable, optional
            Called with a line of text before each simulation.
        """
        from camber.codegen.driver import close_loop

        self.check(cm)
        self._validate()
        say = progress or (lambda text: None)
        p = cm.parameter_vector(params)
        sections = self.sections()
        front_axle, rear_axle = _axle_positions(cm, p)
        geometry = {"front": front_axle + self.front_overhang, "rear": -rear_axle + self.rear_overhang,
                    "rear_axle": rear_axle}
        path = self.reference_path(sections)
        clm = close_loop(cm, path, speed=None if self.coast else self.speed, driver=self._driver(), params=p)
        trials, notes = [], []

        def trial(v):
            say(f"{self.name}: entry speed {v * 3.6:.1f} km/h")
            out = self._trial(cm, clm, sections, path, v, p, geometry)
            trials.append((v, out))
            return out

        highest = None
        if self.search:
            lo, hi = self.search_min, self.search_max
            top = trial(hi)
            if top["passed"]:
                highest, main = hi, top
                notes.append(f"passes at the top of the search bracket, {hi * 3.6:.1f} km/h")
            else:
                bottom = trial(lo)
                if not bottom["passed"]:
                    main = bottom
                    notes.append(f"fails already at the bottom of the search bracket, {lo * 3.6:.1f} km/h")
                else:
                    main = bottom
                    while hi - lo > self.search_tolerance:
                        mid = 0.5 * (lo + hi)
                        out = trial(mid)
                        if out["passed"]:
                            lo, main = mid, out
                        else:
                            hi = mid
                    highest = lo
            entry = highest if highest is not None else lo
        else:
            entry = self.speed
            main = trial(entry)
        if main["error"]:
            notes.append(main["error"])
        if main.get("note"):
            notes.append(main["note"])
        res = main["result"]
        metrics, units = self._metrics(cm, clm, sections, main, entry, p)
        metrics["feedforward_understeer_gradient"] = float(main.get("understeer_gradient", 0.0))
        metrics["feedforward_sideslip_gradient"] = float(main.get("sideslip_gradient", 0.0))
        units["feedforward_understeer_gradient"] = units["feedforward_sideslip_gradient"] = "rad*s^2/m"
        kappa = path.peak_curvature()
        metrics.update(path_peak_curvature=kappa, path_peak_lateral_acceleration=entry ** 2 * kappa)
        units.update(path_peak_curvature="1/m", path_peak_lateral_acceleration="m/s^2")
        if self.search:
            metrics["highest_passing_speed"] = math.nan if highest is None else float(highest)
            units["highest_passing_speed"] = "m/s"
            metrics["highest_passing_speed_kmh"] = math.nan if highest is None else float(highest) * 3.6
            units["highest_passing_speed_kmh"] = "km/h"
        tables = {"search": {"entry_speed": [v for v, _ in trials], "passed": [float(o["passed"]) for _, o in trials],
                             "min_clearance": [min((min(g["left"], g["right"]) for g in o["clearances"].values()),
                                                   default=math.nan) for _, o in trials]}} if self.search else {}
        cones = cone_positions(self.standard_key, self.vehicle_width, self.direction, self.approach)
        tables["cones"] = {"section": cones["section"].astype(float), "x": cones["x"], "y": cones["y"]}
        runs = {"main": res} if res is not None else {}
        figures = []
        if res is not None:
            figures = [("trajectory", lambda: _draw_trajectory(self, clm, res, sections, cones, geometry, main, path)),
                       ("histories", lambda: _draw_histories(self, clm, res, metrics)),
                       ("g_g_diagram", lambda: _draw_gg(clm, res))]
        return self.result(cm, runs=runs, metrics=metrics, units=units, tables=tables, figures=figures,
                           passed=bool(main["passed"]), notes=notes)

    def _metrics(self, cm, clm, sections, main: dict, entry: float, p) -> tuple[dict, dict]:
        res = main["result"]
        gates = main["clearances"]
        hits = [k for k, g in gates.items() if g["hit"]]
        metrics = {"passed": bool(main["passed"]), "cone_hits": len(hits), "gates_hit": hits,
                   "entry_speed": float(entry)}
        units = {"passed": "", "cone_hits": "", "gates_hit": "", "entry_speed": "m/s"}
        for k, g in gates.items():
            metrics[f"clearance_left_section_{k}"] = g["left"]
            metrics[f"clearance_right_section_{k}"] = g["right"]
            units[f"clearance_left_section_{k}"] = units[f"clearance_right_section_{k}"] = "m"
        if res is None:
            return metrics, units
        t = res.t
        X = res[clm.find("state", "position_x")]
        on_track = (X >= sections[0].x_start) & (X <= sections[-1].x_end)
        if not on_track.any():
            on_track = np.ones_like(X, bool)
        speed = signal(res, clm, "speed") if has_signal(clm, "output", "speed") else signal(res, clm, "longitudinal_speed")
        hand, is_hand = steer_input_names(cm)
        ratio = steering_ratio(cm, p) if is_hand else float(self.steering_ratio)
        steer = res["driver_steer"]
        metrics.update({
            "measured_entry_speed": float(np.interp(sections[0].x_start, X, speed)),
            "exit_speed": float(np.interp(sections[-1].x_end, X, speed)) if X[-1] >= sections[-1].x_end else math.nan,
            "max_lateral_deviation": float(np.max(np.abs(res["lateral_deviation"][on_track]))),
            "peak_yaw_rate": float(np.max(np.abs(signal(res, clm, "yaw_rate")[on_track]))),
            "peak_steer_angle": float(np.max(np.abs(steer[on_track]))),
            "peak_handwheel_angle": float(np.max(np.abs(steer[on_track]))) * ratio,
            "time_on_track": float(np.ptp(t[on_track])),
        })
        units.update({"measured_entry_speed": "m/s", "exit_speed": "m/s", "max_lateral_deviation": "m",
                      "peak_yaw_rate": "rad/s", "peak_steer_angle": "rad", "peak_handwheel_angle": "rad",
                      "time_on_track": "s"})
        if has_signal(clm, "output", "lateral_acceleration"):
            metrics["peak_lateral_acceleration"] = float(np.max(np.abs(signal(res, clm, "lateral_acceleration")[on_track])))
            units["peak_lateral_acceleration"] = "m/s^2"
        if has_signal(clm, "output", "longitudinal_acceleration"):
            metrics["peak_longitudinal_deceleration"] = float(max(0.0, -np.min(
                signal(res, clm, "longitudinal_acceleration")[on_track])))
            units["peak_longitudinal_deceleration"] = "m/s^2"
        return metrics, units


class DoubleLaneChange(_ISO3888):
    """ISO 3888-1:2018 double lane change (see the module docstring)."""

    name = "iso3888-1"
    description = ("ISO 3888-1 double lane change: 125 m cone lane (15/30/25/25/15/15 m, widths 1.1/1.2/1.3 w + "
                   "0.25, offset 3.5 m), driver model at constant entry speed; pass = no cone hit")
    standard = "ISO 3888-1:2018, Table 1"
    standard_key = "iso3888-1"
    options = _ISO3888._options(80.0 / 3.6, coast=False, approach=25.0, path="lane_width", margin=0.1)


class ObstacleAvoidance(_ISO3888):
    """ISO 3888-2:2011 obstacle avoidance (moose test; see the module docstring)."""

    name = "iso3888-2"
    description = ("ISO 3888-2 obstacle avoidance: 61 m cone lane (12/13.5/11/12.5/12 m, widths 1.1 w + 0.25, "
                   "w + 1, 1.3 w + 0.25 >= 3 m, gap 1 m), throttle released at the entry gate; pass = no cone hit")
    standard = "ISO 3888-2:2011, Table 1 and Annex A"
    standard_key = "iso3888-2"
    options = _ISO3888._options(80.0 / 3.6, coast=True, approach=25.0, path="lane_width", margin=0.1, yawed_margin=0.3)


# ---------------------------------------------------------------------------------------------
# figures (matplotlib Figure, never pyplot)

def _draw_trajectory(m, clm, res, sections, cones, geometry, main, path=None):
    from camber.plot_style import new_figure, style

    with style():
        fig = new_figure(1, 1, width=10.0, height=4.2)
        ax = fig.add_subplot(1, 1, 1)
        X, Y, psi = (res[clm.find("state", r)] for r in ("position_x", "position_y", "heading"))
        for s in sections:
            if s.gated:
                hit = main["clearances"].get(s.number, {}).get("hit", False)
                for y in (s.left, s.right):
                    ax.plot([s.x_start, s.x_end], [y, y], color="tab:red" if hit else "0.6", lw=0.8)
        ax.plot(cones["x"], cones["y"], "^", color="tab:orange", ms=6, label="cones")
        if path is not None:
            px, py = path.points(800, start=float(np.min(X)), end=float(np.max(X)))
            ax.plot(px, py, "--", color="0.3", lw=0.8, label="driver's reference path")
        ax.plot(X, Y, color="tab:blue", label="reference point")
        cx, cy = footprint_corners(X, Y, psi, geometry["front"], geometry["rear"], m.vehicle_width)
        step = max(1, int(round(0.25 / max(res.t[1] - res.t[0], 1e-9))))
        for k in range(0, X.size, step):
            ax.fill(cx[:, k], cy[:, k], facecolor="none", edgecolor="tab:blue", lw=0.3, alpha=0.5)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        verdict = "PASS" if main["passed"] else "FAIL"
        speed = float(np.hypot(res[clm.find("state", "longitudinal_speed")][0],
                               res[clm.find("state", "lateral_speed")][0] if has_signal(clm, "state", "lateral_speed") else 0.0))
        ax.set_title(f"{m.name} on {clm.name} at {speed * 3.6:.1f} km/h: {verdict} (footprint every 0.25 s)")
        ys = np.concatenate([cones["y"], Y])
        ax.set_ylim(float(np.min(ys)) - 1.5, float(np.max(ys)) + 1.5)    # y stretched: not to scale
        ax.legend(loc="upper left")
    return fig


def _draw_histories(m, clm, res, metrics):
    from camber.plot_style import new_figure, style

    with style():
        fig = new_figure(1, 3, width=8.0, height=7.5)
        axes = fig.subplots(3, 1, sharex=True)
        t = res.t
        axes[0].plot(t, np.degrees(res["driver_steer"]), label="road-wheel steer")
        axes[0].plot(t, np.degrees(res["driver_steer_command"]), "--", label="driver command")
        axes[0].set_ylabel("steer [deg]")
        axes[0].legend(loc="upper right")
        axes[1].plot(t, np.degrees(signal(res, clm, "yaw_rate")))
        axes[1].set_ylabel("yaw rate [deg/s]")
        if has_signal(clm, "output", "lateral_acceleration"):
            axes[2].plot(t, signal(res, clm, "lateral_acceleration"))
        axes[2].set_ylabel("lateral acceleration [m/s^2]")
        axes[2].set_xlabel("time [s]")
        fig.suptitle(f"{m.name} on {clm.name}")
    return fig


def _draw_gg(clm, res):
    from camber.plot_style import new_figure, style

    with style():
        fig = new_figure(1, 1)
        ax = fig.add_subplot(1, 1, 1)
        g = 9.80665
        ay = signal(res, clm, "lateral_acceleration") if has_signal(clm, "output", "lateral_acceleration") else None
        ax_ = signal(res, clm, "longitudinal_acceleration") if has_signal(clm, "output", "longitudinal_acceleration") else None
        if ay is not None and ax_ is not None:
            ax.plot(ay / g, ax_ / g)
        ax.set_xlabel("lateral acceleration [g]")
        ax.set_ylabel("longitudinal acceleration [g]")
        ax.set_title("g-g diagram")
        ax.set_aspect("equal", adjustable="datalim")
    return fig
