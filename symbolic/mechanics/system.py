"""A mechanical system: coordinates, speeds, bodies and loads.

:class:`System` is the container the formulation methods (:class:`LagrangesMethod`,
:class:`NewtonEulerMethod`) read.  It owns the generalised coordinates ``q``, the speeds ``u``
and the kinematic equations ``q' = N(q) u``: by default the speeds are the coordinate rates
(``u = q'``), and floating frames and points contribute their quasi-velocity kinematics
(body-axis U, V, W, p, q, r).
"""

from __future__ import annotations

from typing import Sequence

import sympy as sp

from ..errors import CamberError
from .bodies import RigidBody
from .frames import Frame
from .kinematics import dot
from .loads import Damper, Force, Gravity, Spring, Torque

__all__ = ["System"]


class System:
    """Bodies, loads and the coordinates that describe them.

    Parameters
    ----------
    name : str
    frame : Frame
        The root (inertial) frame; ISO 8855 axes, z up.
    coordinates : sequence of sympy.Symbol
        Generalised coordinates q (SI: m or rad).
    speeds : sequence of sympy.Symbol, optional
        Generalised speeds u; default ``[dot(q) for q in coordinates]``.
    kinematic_equations : dict, optional
        ``{dot(q_i): expression in q and u}`` for every coordinate whose rate is not itself a
        speed (e.g. ``Frame.floating(...).kinematic_equations``).
    inputs : sequence of sympy.Symbol
        Exogenous inputs (forces, road heights, steer angles ...).
    gravity : Gravity, optional
    """

    def __init__(self, name: str, frame: Frame, coordinates: Sequence[sp.Symbol],
                 speeds: Sequence[sp.Symbol] | None = None, kinematic_equations: dict | None = None,
                 inputs: Sequence[sp.Symbol] = (), gravity: Gravity | None = None):
        self.name = name
        self.frame = frame
        self.q = list(coordinates)
        self.u = [dot(q) for q in self.q] if speeds is None else list(speeds)
        self.inputs = list(inputs)
        self.gravity = gravity
        self.bodies: list[RigidBody] = []
        self.forces: list[Force] = []
        self.torques: list[Torque] = []
        self.springs: list[Spring] = []
        self.dampers: list[Damper] = []
        kin = dict(kinematic_equations or {})
        problems = []
        if len(self.u) != len(self.q):
            problems.append(f"{len(self.q)} coordinates but {len(self.u)} speeds")
        self.kinematic_equations = {}
        for q in self.q:
            if dot(q) in kin:
                self.kinematic_equations[dot(q)] = sp.sympify(kin.pop(dot(q)))
            elif dot(q) in self.u:
                self.kinematic_equations[dot(q)] = dot(q)
            else:
                problems.append(f"coordinate '{q}' has neither a kinematic equation nor a speed '{dot(q)}'")
        if kin:
            problems.append("kinematic equations for unknown coordinates: " + ", ".join(map(str, kin)))
        if problems:
            raise CamberError(f"system '{name}': " + "; ".join(problems))

    # --- building --------------------------------------------------------------------------------
    def add(self, *items) -> "System":
        """Add bodies, forces, torques, springs and dampers (any order)."""
        for item in items:
            if isinstance(item, RigidBody):
                self.bodies.append(item)
            elif isinstance(item, Force):
                self.forces.append(item)
            elif isinstance(item, Torque):
                self.torques.append(item)
            elif isinstance(item, Spring):
                self.springs.append(item)
            elif isinstance(item, Damper):
                self.dampers.append(item)
            else:
                raise CamberError(f"system '{self.name}': cannot add {item!r}; expected a body, Force, "
                                  "Torque, Spring or Damper")
        return self

    # --- kinematics ------------------------------------------------------------------------------
    @property
    def qdot(self) -> sp.Matrix:
        """q' as expressions in (q, u): the kinematic equations stacked in coordinate order."""
        return sp.Matrix([self.kinematic_equations[dot(q)] for q in self.q])

    @property
    def speeds_are_rates(self) -> bool:
        """True when u = q' (the Lagrange setting)."""
        return all(self.kinematic_equations[dot(q)] == dot(q) for q in self.q) and \
            [dot(q) for q in self.q] == self.u

    def to_speeds(self, expr):
        """Replace coordinate rates by the kinematic equations (q' -> N(q) u)."""
        subs = {k: v for k, v in self.kinematic_equations.items() if k != v}
        return sp.sympify(expr).xreplace(subs) if subs else sp.sympify(expr)

    def deflection_rate(self, damper: Damper) -> sp.Expr:
        """d(delta)/dt of a damper, in (q, u)."""
        if damper.rate is not None:
            return self.to_speeds(damper.rate)
        bad = damper.deflection.free_symbols & set(self.inputs)
        if bad:
            names = ", ".join(sorted(map(str, bad)))
            raise CamberError(f"damper '{damper.name}': deflection depends on input(s) {names}; give its rate")
        rate = sum((damper.deflection.diff(q) * dot(q) for q in self.q), sp.S.Zero)
        return self.to_speeds(rate)

    def gravity_forces(self) -> list[Force]:
        """One weight force per body at its mass centre (root-frame components)."""
        if self.gravity is None:
            return []
        g = self.gravity.g
        e = sp.Matrix(self.gravity.direction)
        return [Force(b.masscenter, b.mass * g * e, self.frame, name=f"weight of {b.name}") for b in self.bodies]

    def symbols(self) -> set[sp.Symbol]:
        """Every free symbol of the bodies' mass properties and the loads (for validation)."""
        out: set = set()
        for b in self.bodies:
            out |= b.mass.free_symbols | b.inertia.free_symbols
        for f in self.forces:
            out |= f.vector.free_symbols
        for s in self.springs:
            out |= s.stiffness.free_symbols | s.deflection.free_symbols
        for d in self.dampers:
            out |= sp.sympify(d.damping).free_symbols | d.deflection.free_symbols
        return out
