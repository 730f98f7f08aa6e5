"""``min-time-lane-change``: the minimum-time ISO 3888-1 / -2 lane change (issue 13's headline problem).

The mathematics is in :mod:`camber.ocp.problems.lane_change` (free end time; steer and drive /
brake torques as bounded, rate-limited controls; the cones as path constraints on the footprint's
four corners through a smooth section indicator; the driver model's run as the initial guess).
This front end adds the options, the verdict (every corner inside every gate on the **replay**,
by the same :func:`camber.codegen.tracks.gate_clearances` as the ``iso3888-1`` / ``iso3888-2``
manoeuvres), the metrics and the figures: the path with the cone lane, the inputs, the slips and
the g-g diagram.  SI units, ISO 8855 axes (x forward, y left; steer + left).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from camber.codegen.tracks import cone_positions
from camber.maneuvers.base import ManeuverResult, has_signal, signal
from camber.ocp.problems.lane_change import LaneChangeSettings, lane_change_problem

from . import Need, Option, Problem

__all__ = ["MinimumTimeLaneChange"]


class MinimumTimeLaneChange(Problem):
    """Minimum time through an ISO 3888 cone lane from a given entry speed (module docstring).

    Metrics (SI): ``objective`` = ``minimum_time`` [s] (front of the footprint on the entry line
    at t = 0 to its rear past the last exit line), ``status``, ``iterations``, ``solve_time``,
    ``build_time``, ``derivatives`` and ``compile_time`` (of native derivatives; 0 from the cache),
    ``replay_error``, ``driver_time`` (the driver's run, the initial guess),
    ``exit_speed``, ``peak_lateral_acceleration``, ``peak_steer_angle`` (road wheel),
    ``peak_steer_rate``, ``peak_drive_torque`` / ``peak_brake_torque`` (sums), clearances per
    section and side on the replay; runs ``ocp``, ``replay`` and ``driver``.
    """

    name = "min-time-lane-change"
    description = ("minimum-time ISO 3888-1 / -2 lane change: free end time, steer and torques bounded and "
                   "rate-limited, the cones as constraints on the footprint's four corners")
    source = "ISO 3888-1:2018 / ISO 3888-2:2011 Table 1 (track); issue 13"
    standard = "ISO 3888-1:2018, ISO 3888-2:2011"
    options = {
        "standard": Option("iso3888-1", "", "the track", choices=("iso3888-1", "iso3888-2")),
        "speed": Option(80.0 / 3.6, "m/s", "entry speed at the first gate (80 km/h), straight running"),
        "vehicle_width": Option(1.8, "m", "footprint width (also the w of Table 1's lane widths)"),
        "lane_width_for": Option(None, "m", "vehicle width the lanes are laid out for (default vehicle_width)"),
        "front_overhang": Option(0.9, "m", "footprint ahead of the front axle"),
        "rear_overhang": Option(1.0, "m", "footprint behind the rear axle"),
        "direction": Option("left", "", "side of the first lane change", choices=("left", "right")),
        "N": Option(100, "", "multiple-shooting intervals"),
        "substeps": Option(None, "", "RK4 steps per interval (default: within 0.8 x the model's largest stable "
                                     "step in straight running, at least 2)"),
        "transcription": Option("multiple-shooting", "", "direct multiple shooting (RK4 substeps) or direct "
                                                         "collocation (implicit: for stiff models)",
                                choices=("multiple-shooting", "radau", "legendre")),
        "degree": Option(3, "", "collocation points per interval"),
        "steer_limit": Option(0.5, "rad", "largest road-wheel steer angle (a handwheel: times its ratio)"),
        "steer_rate_limit": Option(1.0, "rad/s", "largest road-wheel steer rate"),
        "drive": Option("rear", "", "driven axle(s)", choices=("rear", "front", "all")),
        "drive_torque_limit": Option(2000.0, "N*m", "largest sum of the drive torques"),
        "brake_torque_limit": Option(6000.0, "N*m", "largest sum of the brake torques"),
        "torque_rate_limit": Option(10000.0, "N*m/s", "largest rate of each torque input"),
        "cone_margin": Option(0.01, "m", "clearance the corners keep from the cone lines at the grid nodes"),
        "widening": Option(None, "m", "widening d of the smooth section indicator (default max(0.5, V T / N))"),
        "max_iter": Option(1000, "", "IPOPT iteration limit"),
        "derivatives": Option("structured", "", "how the NLP's Jacobian and Hessian are made: per interval in "
                                               "CasADi's VM, the same compiled to C (cached), or CasADi's own",
                              choices=("structured", "native", "casadi")),
        "dt": Option(5e-3, "s", "step of the driver simulation that makes the initial guess (rk4)"),
    }
    needs = (Need("state", ("position_x",), why="the cones are placed along x"),
             Need("state", ("position_y",), why="the lanes bound y"),
             Need("state", ("heading",), why="the footprint's corners"),
             Need("state", ("longitudinal_speed",), why="the entry speed"),
             Need("input", ("handwheel_angle", "steer_angle"), axle="front", why="the steer control"),
             Need("input", ("drive_torque",), why="the drive torque control"))

    def settings(self) -> LaneChangeSettings:
        """The options as :class:`~camber.ocp.problems.lane_change.LaneChangeSettings`."""
        v = self.values
        return LaneChangeSettings(
            standard=v["standard"], speed=v["speed"], vehicle_width=v["vehicle_width"],
            lane_width_for=v["lane_width_for"], front_overhang=v["front_overhang"], rear_overhang=v["rear_overhang"],
            direction=v["direction"], N=v["N"], substeps=v["substeps"], steer_limit=v["steer_limit"],
            steer_rate_limit=v["steer_rate_limit"], drive_torque_limit=v["drive_torque_limit"],
            brake_torque_limit=v["brake_torque_limit"], torque_rate_limit=v["torque_rate_limit"], drive=v["drive"],
            widening=v["widening"], cone_margin=v["cone_margin"], guess_dt=v["dt"], max_iter=v["max_iter"],
            derivatives=v["derivatives"], transcription=v["transcription"], degree=v["degree"])

    def run(self, cm, params=None, progress: Callable[[str], None] | None = None) -> ManeuverResult:
        """Pose, solve and replay the lane change on ``cm``.

        Parameters
        ----------
        cm : CompiledModel
            A moving vehicle (position_x, position_y, heading, longitudinal_speed states; a front
            steer and drive_torque inputs).
        params : dict or array_like, optional
            Model parameter overrides.
        progress : callable, optional
            Called with a line of text before the long steps.

        Raises
        ------
        camber.ocp.synthesis.SolveFailed
            IPOPT did not succeed; the message names the most violated constraint (a cone lane:
            ``'cone lane of section 1, left'``) and its time.
        """
        self.check(cm)
        say = progress or (lambda text: None)
        say(f"{self.name}: driver run through {self.standard_key()} at {self.speed * 3.6:.1f} km/h (initial guess)")
        prob = lane_change_problem(cm, self.settings(), params)
        say(f"{self.name}: solving (multiple shooting N={self.N}, IPOPT)")
        out = prob.solve()
        sol, g = out.solution, prob.geometry
        st = sol.stats
        ocp, rep = out.ocp_run, out.replay
        ratio = abs(g["steer_ratio"])
        steer = sol.inputs[g["steer"][0]] / ratio
        h = np.diff(sol.t)
        drive = sum(sol.inputs[n] for n in g["drive"])
        brake = sum(sol.inputs[n] for n in g["brake"]) if g["brake"] else np.zeros_like(sol.t)
        vx = sol.states[g["vx"]]
        metrics = {"objective": float(sol.objective), "status": st["status"], "iterations": st["iterations"],
                   "solve_time": float(st["solve_time"]), "build_time": float(st["build_time"]),
                   "replay_error": float(out.replay_error), "passed": bool(out.passed),
                   "minimum_time": float(sol.T), "driver_time": float(out.guess.time),
                   "driver_passed": bool(out.guess.passed), "time_saved": float(out.guess.time - sol.T),
                   "entry_speed": float(vx[0]), "exit_speed": float(vx[-1]),
                   "peak_steer_angle": float(np.max(np.abs(steer))),
                   "peak_steer_rate": float(np.max(np.abs(np.diff(steer) / h))),
                   "peak_drive_torque": float(np.max(drive)), "peak_brake_torque": float(np.max(brake)),
                   "min_clearance_ocp": float(out.min_clearance_ocp),
                   "min_clearance_replay": float(out.min_clearance_replay),
                   "widening": float(g["widening"]), "n_variables": st["n_variables"],
                   "n_constraints": st["n_constraints"], "derivatives": st["derivatives"],
                   "compile_time": float(st["compile_time"])}
        units = {"objective": "s", "status": "", "iterations": "", "solve_time": "s", "build_time": "s",
                 "replay_error": "SI", "passed": "", "minimum_time": "s", "driver_time": "s", "driver_passed": "",
                 "time_saved": "s", "entry_speed": "m/s", "exit_speed": "m/s", "peak_steer_angle": "rad",
                 "peak_steer_rate": "rad/s", "peak_drive_torque": "N*m", "peak_brake_torque": "N*m",
                 "min_clearance_ocp": "m", "min_clearance_replay": "m", "widening": "m", "n_variables": "",
                 "n_constraints": "", "derivatives": "", "compile_time": "s"}
        for role, key in (("lateral_acceleration", "peak_lateral_acceleration"),
                          ("longitudinal_acceleration", "peak_longitudinal_acceleration")):
            if has_signal(cm, "output", role):
                metrics[key] = float(np.max(np.abs(signal(rep, cm, role))))
                units[key] = "m/s^2"
        for k, c in out.clearances_replay.items():
            for side in ("left", "right"):
                metrics[f"clearance_{side}_section_{k}"] = float(c[side])
                units[f"clearance_{side}_section_{k}"] = "m"
        cones = cone_positions(self.standard_key(), prob.settings.layout_width, self.direction, 0.0)
        tables = {"cones": {"section": cones["section"].astype(float), "x": cones["x"], "y": cones["y"]}}
        notes = [f"cones enforced at the {self.N + 1} grid nodes with a smooth section indicator widened by "
                 f"{g['widening']:.2f} m (conservative by up to twice that in x); the verdict is the replay's"]
        if not out.guess.passed:
            notes.append("the driver's run (initial guess) hits a cone")
        figures = [("path", lambda: _draw_path(self, prob, out, cones)),
                   ("inputs", lambda: _draw_inputs(self, prob, out)),
                   ("g_g_diagram", lambda: _draw_gg(cm, out))]
        if _slip_outputs(cm):
            figures.insert(2, ("slips", lambda: _draw_slips(cm, out)))
        return self.result(cm, runs={"ocp": ocp, "replay": rep, "driver": out.guess.result}, metrics=metrics,
                           units=units, tables=tables, figures=figures, passed=bool(out.passed), notes=notes)

    def standard_key(self) -> str:
        """'iso3888-1' or 'iso3888-2'."""
        return self.values["standard"]


def _slip_outputs(cm) -> list[str]:
    return [n for n in cm.output_names if cm.interface.outputs[n].role in ("slip_angle", "slip_ratio")]


# ---------------------------------------------------------------------------------------------
# figures (matplotlib Figure, never pyplot)

def _draw_path(m, prob, out, cones):
    from camber.plot_style import new_figure, style

    g = prob.geometry
    with style():
        fig = new_figure(1, 1, width=10.0, height=4.2)
        ax = fig.add_subplot(1, 1, 1)
        for s in prob.sections:
            if s.gated:
                hit = out.clearances_replay.get(s.number, {}).get("hit", False)
                for y in (s.left, s.right):
                    ax.plot([s.x_start, s.x_end], [y, y], color="tab:red" if hit else "0.6", lw=0.8)
        ax.plot(cones["x"], cones["y"], "^", color="tab:orange", ms=6, label="cones")
        drv = out.guess.result
        ax.plot(drv[g["X"]], drv[g["Y"]], "--", color="0.4", lw=0.8, label=f"driver ({out.guess.time:.3f} s)")
        rep = out.replay
        X, Y, psi = rep[g["X"]], rep[g["Y"]], rep[g["psi"]]
        ax.plot(X, Y, color="tab:blue", label=f"minimum time ({out.solution.T:.3f} s), replay")
        cx, cy = prob.corners(X, Y, psi)
        step = max(1, X.size // 40)
        for k in range(0, X.size, step):
            ax.fill(cx[:, k], cy[:, k], facecolor="none", edgecolor="tab:blue", lw=0.3, alpha=0.5)
        ax.set_xlim(g["X0"] - 2.0, g["X_end"] + 2.0)
        ys = np.concatenate([cones["y"], Y])
        ax.set_ylim(float(np.min(ys)) - 1.0, float(np.max(ys)) + 1.0)     # y stretched: not to scale
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(f"{m.name} ({m.standard_key()}) on {prob.cm.name}: {'PASS' if out.passed else 'FAIL'} "
                     f"(footprint on the replay)")
        ax.legend(loc="upper left")
    return fig


def _draw_inputs(m, prob, out):
    from camber.plot_style import new_figure, style

    g, sol = prob.geometry, out.solution
    with style():
        fig = new_figure(1, 3, width=8.0, height=7.5)
        axes = fig.subplots(3, 1, sharex=True)
        axes[0].plot(sol.t, np.degrees(sol.inputs[g["steer"][0]] / abs(g["steer_ratio"])), label="OCP")
        drv = out.guess.result
        axes[0].plot(drv.t, np.degrees(drv["driver_steer"]), "--", color="0.4", label="driver")
        axes[0].set_ylabel("road-wheel steer [deg]")
        axes[0].legend(loc="upper right")
        for n in g["drive"] + g["brake"]:
            axes[1].plot(sol.t, sol.inputs[n], label=n)
        axes[1].set_ylabel("torque [N m]")
        axes[1].legend(loc="upper right")
        axes[2].plot(sol.t, sol.states[g["vx"]] * 3.6)
        axes[2].set_ylabel("speed [km/h]")
        axes[2].set_xlabel("time [s]")
        fig.suptitle(f"{m.name} on {prob.cm.name}: inputs")
    return fig


def _draw_slips(cm, out):
    from camber.plot_style import new_figure, style

    run = out.ocp_run
    with style():
        fig = new_figure(1, 2, width=8.0, height=6.0)
        axes = fig.subplots(2, 1, sharex=True)
        for n in _slip_outputs(cm):
            role = cm.interface.outputs[n].role
            if role == "slip_angle":
                axes[0].plot(run.t, np.degrees(run[n]), label=n)
            else:
                axes[1].plot(run.t, run[n], label=n)
        axes[0].set_ylabel("slip angle [deg]")
        axes[1].set_ylabel("slip ratio [-]")
        axes[1].set_xlabel("time [s]")
        for a in axes:
            if a.lines:
                a.legend(loc="upper right")
    return fig


def _draw_gg(cm, out):
    from camber.plot_style import new_figure, style

    rep = out.replay
    with style():
        fig = new_figure(1, 1)
        ax = fig.add_subplot(1, 1, 1)
        g0 = 9.80665
        if has_signal(cm, "output", "lateral_acceleration") and has_signal(cm, "output", "longitudinal_acceleration"):
            ax.plot(signal(rep, cm, "lateral_acceleration") / g0, signal(rep, cm, "longitudinal_acceleration") / g0)
        ax.set_xlabel("lateral acceleration [g]")
        ax.set_ylabel("longitudinal acceleration [g]")
        ax.set_title(f"g-g diagram (minimum time, {out.solution.T:.3f} s)")
        ax.set_aspect("equal", adjustable="datalim")
    return fig
