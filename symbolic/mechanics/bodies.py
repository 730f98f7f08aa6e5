"""Bodies: mass properties attached to a point and a frame.

A body carries only its mass properties and where they sit; it knows nothing of how equations of
motion are formed (that is the job of :mod:`.lagrange` and :mod:`.newton_euler`).
"""

from __future__ import annotations

import sympy as sp

from .frames import Frame
from .points import Point

__all__ = ["RigidBody", "Particle", "inertia"]


def inertia(ixx=0, iyy=0, izz=0, ixy=0, iyz=0, izx=0) -> sp.Matrix:
    """Symmetric inertia tensor [kg m^2] from its six components (products of inertia taken as
    ``I_xy = -sum(m x y)``, i.e. the tensor's off-diagonal entries are the given values)."""
    return sp.Matrix([[ixx, ixy, izx], [ixy, iyy, iyz], [izx, iyz, izz]])


class RigidBody:
    """A rigid body.

    Parameters
    ----------
    name : str
    mass : sympy expression
        Mass [kg].
    masscenter : Point
        The centre of mass; its velocity is expressed in ``masscenter.frame``.
    frame : Frame
        A frame fixed in the body.
    inertia : sympy.Matrix
        3x3 inertia tensor about the mass centre, in ``frame`` axes [kg m^2].
    """

    def __init__(self, name: str, mass, masscenter: Point, frame: Frame, inertia: sp.Matrix):
        self.name = name
        self.mass = sp.sympify(mass)
        self.masscenter = masscenter
        self.frame = frame
        self.inertia = sp.Matrix(inertia)
        if self.inertia.shape != (3, 3):
            raise ValueError(f"body '{name}': inertia must be 3x3, got {self.inertia.shape}")

    def __repr__(self) -> str:
        return f"RigidBody({self.name!r})"

    def kinetic_energy(self) -> sp.Expr:
        """T = 1/2 m v.v + 1/2 w.I w [J] (velocity and rate relative to the root frame)."""
        v = self.masscenter.velocity
        w = self.frame.omega
        return (self.mass * (v.T * v)[0] + (w.T * self.inertia * w)[0]) / 2


class Particle(RigidBody):
    """A point mass (a rigid body with zero inertia), e.g. a lumped unsprung mass."""

    def __init__(self, name: str, mass, point: Point):
        super().__init__(name, mass, point, point.frame, sp.zeros(3, 3))

    def __repr__(self) -> str:
        return f"Particle({self.name!r})"
