"""Optimal-control problems on the compiled models: the front door of :mod:`camber.ocp.synthesis`.

``camber.problem(name, **options).solve(cm)`` poses one of the problems below on a compiled model,
solves it (IPOPT), replays the synthesized inputs through :func:`camber.codegen.simulate.simulate`
and returns a :class:`~camber.maneuvers.base.ManeuverResult`: the OCP trajectory and its replay as
runs, the objective, solver statistics and replay error as metrics, tables and figures.  Problems
are :class:`Problem` objects (a :class:`~camber.maneuvers.base.Maneuver` whose ``run`` solves):
typed options, the roles they need, a one-line error when a model lacks one.  The registry maps
each name to its module here and its class; modules are imported on first use.
"""

from __future__ import annotations

from camber.maneuvers.base import Maneuver, ManeuverResult, Need, Option, registered_class


__all__ = ["Problem", "PROBLEMS", "problem", "problem_names", "problem_class", "Need", "Option"]


class Problem(Maneuver):
    """An optimal-control problem on a compiled model (see the package docstring).

    Subclasses set ``name``, ``description``, ``source`` (what the problem follows), ``options``
    and ``needs``, and implement :meth:`run` ``(cm, params=None, progress=None) -> ManeuverResult``
    (the result's metrics include ``objective``, ``status``, ``iterations``, ``solve_time`` and
    ``replay_error``).  :meth:`solve` is the same call under the name a user expects.
    """

    kind = "problem"

    def solve(self, cm, params=None, progress=None) -> ManeuverResult:
        """Pose, solve and replay the problem on ``cm`` (see :meth:`run`)."""
        return self.run(cm, params, progress)


#: problem name -> (module of camber.problems, class)
PROBLEMS = {
    "min-time-lane-change": ("lane_change", "MinimumTimeLaneChange"),
    "min-distance-braking": ("braking", "MinimumDistanceBraking"),
    "limit-cornering": ("cornering", "LimitCornering"),
    "min-time-arc": ("cornering", "MinimumTimeArc"),
    "tracking": ("tracking", "Tracking"),
    "mpc-tracking": ("tracking", "MpcTracking"),
    "active-suspension": ("suspension", "ActiveSuspension"),
}


def problem_names() -> list[str]:
    """Every problem name, in the registry's order."""
    return list(PROBLEMS)


def problem_class(name: str) -> type[Problem]:
    """The :class:`Problem` subclass ``name`` names (hyphens and underscores alike)."""
    return registered_class(PROBLEMS, name, "camber.problems", "problem")


def problem(name: str, **options) -> Problem:
    """The optimal-control problem ``name`` with its options (SI units; see ``camber problems``)."""
    return problem_class(name)(**options)
