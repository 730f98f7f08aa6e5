"""Named manoeuvres: the input signals of a simulation, by model.

Road manoeuvres drive every road-height input of a model with one road profile, each wheel
seeing it at its own distance behind the front axle (the half car's rear wheels see the road a
wheelbase ``a + b`` later).  The bench manoeuvres reproduce the test bench of Mihon et al.
(2018), where an electric actuator drives the wheel with a force and the road is still.
Distances in m, speeds in m/s, forces in N, ISO 8855 z up.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from camber.codegen import road
from camber.codegen.compiled import CompiledModel
from camber.symbolic.errors import CamberError, canonical_name, one_of

__all__ = ["MANEUVERS", "maneuver_inputs", "road_inputs", "canonical_maneuver", "describe_maneuvers"]

#: road-height input -> which axle's distance behind the front axle [m] it sees, per model
ROAD_INPUTS: dict[str, dict[str, Callable[[dict], float]]] = {
    "quarter_car": {"z_r": lambda p: 0.0},
    "half_car": {"z_rf": lambda p: 0.0, "z_rr": lambda p: p["a"] + p["b"]},
}
BENCH_INPUTS = {"quarter_car": "F_a"}


@dataclass(frozen=True)
class Maneuver:
    """A named manoeuvre: description and default duration [s]."""

    name: str
    description: str
    duration: float
    kind: str  # 'road' or 'bench'


MANEUVERS = {m.name: m for m in [
    Maneuver("bump", "(1 - cos) bump 80 mm high and 2 m long, starting 5 m ahead", 3.0, "road"),
    Maneuver("step", "50 mm step up (a kerb), 5 m ahead", 3.0, "road"),
    Maneuver("sine", "sinusoidal road, 20 mm amplitude, 5 m wavelength", 5.0, "road"),
    Maneuver("random-road", "ISO 8608 class C random road (seed 0)", 10.0, "road"),
    Maneuver("bench", "test bench: actuator force 1 kN at 2 Hz on the wheel from 0.5 s", 4.0, "bench"),
    Maneuver("bench-step", "test bench: 1 kN actuator force step on the wheel at 0.5 s", 3.0, "bench"),
    Maneuver("bench-sweep", "test bench: 1 kN actuator chirp 0.5 to 20 Hz over 10 s", 11.0, "bench"),
]}


def canonical_maneuver(name: str) -> str:
    """The manoeuvre ``name`` names, hyphens and underscores alike (``'random_road'``)."""
    return canonical_name(name, MANEUVERS)


def describe_maneuvers() -> list[tuple[str, str, float, str, str]]:
    """(name, kind, default duration [s], input roles and the models that have them, description)."""
    out = []
    for m in MANEUVERS.values():
        if m.kind == "road":
            roles = "road height under each wheel (" + ", ".join(ROAD_INPUTS) + ")"
        else:
            roles = "wheel actuator force (" + ", ".join(BENCH_INPUTS) + ")"
        out.append((m.name, m.kind, m.duration, roles, m.description))
    return out


def _profile(name: str, length: float) -> road.RoadProfile:
    if name == "bump":
        return road.bump()
    if name == "step":
        return road.step(ramp_length=0.05)
    if name == "sine":
        return road.sine()
    if name == "random-road":
        return road.iso8608("C", length=max(200.0, length))
    raise one_of("road manoeuvre", name, [m for m, v in MANEUVERS.items() if v.kind == "road"])


def road_inputs(cm: CompiledModel, profile: road.RoadProfile, speed: float, params=None) -> dict:
    """``{input: f(t)}`` driving every road input of ``cm`` with ``profile`` at ``speed`` [m/s]."""
    if cm.name not in ROAD_INPUTS:
        raise CamberError(f"model '{cm.name}' has no road inputs")
    p = dict(zip(cm.parameter_names, cm.parameter_vector(params)))
    return {inp: profile.at_speed(speed, offset=0.0 - lag(p) + 0.0) for inp, lag in ROAD_INPUTS[cm.name].items()}


def maneuver_inputs(cm: CompiledModel, name: str, speed: float = 10.0, duration: float | None = None,
                    params=None) -> tuple[dict, float]:
    """Inputs and duration [s] of manoeuvre ``name`` for compiled model ``cm``.

    Parameters
    ----------
    cm : CompiledModel
    name : str
        One of :data:`MANEUVERS`.
    speed : float
        Forward speed [m/s] for road manoeuvres (> 0).
    duration : float, optional
        Simulated time [s]; default the manoeuvre's own.
    params : dict, optional
        Parameter overrides (the wheelbase of the half car comes from them).
    """
    name = canonical_maneuver(name)
    if name not in MANEUVERS:
        raise one_of("manoeuvre", name, MANEUVERS)
    m = MANEUVERS[name]
    duration = m.duration if duration is None else float(duration)
    if not np.isfinite(duration) or duration <= 0:
        raise CamberError(f"--duration: must be positive, got {duration}")
    if m.kind == "bench":
        if cm.name not in BENCH_INPUTS:
            raise CamberError(f"manoeuvre '{name}' needs a bench actuator input; models that have one: "
                              f"{', '.join(BENCH_INPUTS)}")
        kind = {"bench": "sine", "bench-step": "step", "bench-sweep": "sweep"}[name]
        freq = 20.0 if kind == "sweep" else 2.0
        return {BENCH_INPUTS[cm.name]: road.bench_force(1000.0, freq, kind=kind)}, duration
    speed = float(speed)
    if not np.isfinite(speed) or speed <= 0:
        raise CamberError(f"--speed: must be positive for road manoeuvres, got {speed}")
    profile = _profile(name, speed * duration + 20.0)
    return road_inputs(cm, profile, speed, params), duration
