"""Manoeuvres: standard vehicle tests bound to a model by role, with their metrics.

``camber.maneuver(name, **options).run(cm)`` runs one on a compiled model and returns a
:class:`~camber.maneuvers.base.ManeuverResult` (simulations, metrics, tables, figures).  The
registry below maps each name to the module and class that implement it; the modules are
imported on first use.  :mod:`.open_loop` keeps the input-signal functions of the simple
manoeuvres (``maneuver_inputs``, ``road_inputs``, ``initial_state`` ...).
"""

from __future__ import annotations



from .base import Maneuver, ManeuverResult, Need, Option, has_signal, registered_class, signal
from .open_loop import (BRAKING, LANE_CHANGE, MANEUVERS, ROLE_OF_KIND, brake_inputs, canonical_maneuver,
                        describe_maneuvers, initial_state, maneuver_inputs, road_inputs, steer_inputs)

__all__ = ["maneuver", "maneuver_names", "maneuver_class", "REGISTRY", "Maneuver", "ManeuverResult", "Need",
           "Option", "signal", "has_signal", "BRAKING", "LANE_CHANGE", "MANEUVERS", "ROLE_OF_KIND",
           "brake_inputs", "canonical_maneuver", "describe_maneuvers", "initial_state", "maneuver_inputs",
           "road_inputs", "steer_inputs"]

#: manoeuvre name -> (module of camber.maneuvers, class)
REGISTRY = {
    # ride (road and test bench)
    "bump": ("ride", "Bump"),
    "step": ("ride", "Step"),
    "sine": ("ride", "SineRoad"),
    "pothole": ("ride", "Pothole"),
    "random-road": ("ride", "RandomRoad"),
    "bench": ("ride", "BenchSine"),
    "bench-step": ("ride", "BenchStep"),
    "bench-sweep": ("ride", "BenchSweep"),
    # straight-line braking and throttle
    "braking": ("braking", "Braking"),
    "straight-braking": ("braking", "StraightBraking"),
    "sudden-braking": ("braking", "SuddenBraking"),
    "full-throttle": ("braking", "FullThrottle"),
    "split-mu-braking": ("braking", "SplitMuBraking"),
    # handling: open loop
    "lane-change": ("maalej", "LaneChange"),
    "turning": ("maalej", "Turning"),
    "change-of-lane": ("maalej", "ChangeOfLane"),
    "change-of-lane-braking": ("maalej", "ChangeOfLaneBraking"),
    "iso4138": ("iso4138", "SteadyStateCircular"),
    "iso7401-step": ("iso7401", "StepSteer"),
    "iso7401-sine": ("iso7401", "SineSteer"),
    "iso7401-random": ("iso7401", "RandomSteer"),
    "sine-with-dwell": ("sine_with_dwell", "SineWithDwell"),
    # closed loop (driver)
    "iso3888-1": ("iso3888", "DoubleLaneChange"),
    "iso3888-2": ("iso3888", "ObstacleAvoidance"),
    # straight-line drift, hands off
    "drift": ("drift", "StraightLineDrift"),
}


def maneuver_names() -> list[str]:
    """Every manoeuvre name, in the registry's order."""
    return list(REGISTRY)


def maneuver_class(name: str) -> type[Maneuver]:
    """The :class:`Maneuver` subclass ``name`` names (hyphens and underscores alike)."""
    return registered_class(REGISTRY, name, "camber.maneuvers", "manoeuvre")


def maneuver(name: str, **options) -> Maneuver:
    """The manoeuvre ``name`` with its options (SI units; see ``camber maneuvers``).

    >>> m = maneuver("iso3888-1", speed=80 / 3.6)      # doctest: +SKIP
    >>> result = m.run(cm)                              # doctest: +SKIP
    >>> result.metrics["passed"]                        # doctest: +SKIP
    """
    return maneuver_class(name)(**options)
