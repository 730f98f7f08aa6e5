"""Points: position in the root frame and velocity in a chosen frame.

A :class:`Point` knows its position in root (inertial) coordinates as a function of the
coordinates, and its velocity relative to the root frame, expressed in the coordinates of a frame
it is attached to.  Velocities are formed the way the theory writes them:

* a point located from another point of a moving frame,
  ``v_P = v_O + omega x r_OP + (dr_OP/dt)_frame`` (the "two-point" formula, Maalej 1988
  Eqs. 4.1-4.4);
* a point whose velocity is given directly as quasi-velocities (a floating body's reference
  point, velocities U, V, W in body axes);
* otherwise the chain-rule derivative of its root-frame position.
"""

from __future__ import annotations

from typing import Sequence

import sympy as sp

from .frames import Frame
from .kinematics import cross, dot

__all__ = ["Point"]


class Point:
    """A point.

    Parameters
    ----------
    name : str
    position : sympy.Matrix
        Position in the coordinates of ``frame`` [m] (3x1).
    frame : Frame
        The frame in which the velocity is expressed (and, for :meth:`locate`, which it moves with).
    velocity : sympy.Matrix, optional
        Velocity relative to the root frame [m/s], in ``frame`` coordinates; computed when omitted.
    """

    def __init__(self, name: str, position_root: sp.Matrix, frame: Frame, velocity=None,
                 coordinates: Sequence[sp.Symbol] | None = None):
        self.name = name
        self.position_root = sp.Matrix(position_root)
        self.frame = frame
        self._velocity = None if velocity is None else sp.Matrix(velocity)
        self._coordinates = coordinates

    def __repr__(self) -> str:
        return f"Point({self.name!r})"

    # --- construction -------------------------------------------------------------------------
    @classmethod
    def fixed(cls, name: str, frame: Frame, position=(0, 0, 0)) -> "Point":
        """A point at rest in the root frame ``frame`` at ``position`` [m]."""
        if frame.parent is not None:
            raise ValueError(f"point '{name}': Point.fixed needs a root frame, got '{frame.name}'")
        return cls(name, sp.Matrix(position), frame, velocity=sp.zeros(3, 1))

    @classmethod
    def in_root(cls, name: str, frame: Frame, position: Sequence, coordinates: Sequence[sp.Symbol]) -> "Point":
        """A point given by its root-frame position [m] as a function of ``coordinates``.

        Its velocity is the chain-rule derivative of the position.
        """
        if frame.parent is not None:
            raise ValueError(f"point '{name}': Point.in_root needs a root frame, got '{frame.name}'")
        pos = sp.Matrix(position)
        vel = sp.zeros(3, 1)
        for q in coordinates:
            vel += pos.diff(q) * dot(q)
        return cls(name, pos, frame, velocity=vel)

    @classmethod
    def floating(cls, name: str, frame: Frame, position: Sequence[sp.Symbol],
                 velocity: Sequence[sp.Symbol]) -> "Point":
        """Reference point of a floating body.

        Parameters
        ----------
        frame : Frame
            The body frame; ``velocity`` is in its axes (U, V, W) [m/s].
        position : sequence of 3 sympy.Symbol
            Root-frame coordinates (x, y, z) [m]; their kinematic equations
            ``(x, y, z)' = C (U, V, W)`` are stored in :attr:`kinematic_equations`.
        """
        pos = sp.Matrix(position)
        vel = sp.Matrix(velocity)
        point = cls(name, pos, frame, velocity=vel)
        rates = frame.dcm_root * vel
        point.kinematic_equations = {dot(c): rates[i] for i, c in enumerate(position)}
        return point

    def locate(self, name: str, offset: Sequence, frame: Frame | None = None,
               coordinates: Sequence[sp.Symbol] = ()) -> "Point":
        """A new point at ``offset`` [m] from this one, in ``frame`` coordinates.

        The new point moves with ``frame`` (default: this point's frame).  If the offset depends
        on ``coordinates`` (a wheel's travel relative to the body, say) their rates enter as the
        relative velocity.  Velocity: ``v = v_self + omega_frame x offset + d(offset)/dt``.
        """
        frame = self.frame if frame is None else frame
        r = sp.Matrix(offset)
        v_origin = frame.express(self.velocity, self.frame)
        v_rel = sp.zeros(3, 1)
        for q in coordinates:
            v_rel += r.diff(q) * dot(q)
        vel = v_origin + cross(frame.omega, r) + v_rel
        pos = self.position_root + frame.dcm_root * r
        return Point(name, pos, frame, velocity=vel)

    # --- queries --------------------------------------------------------------------------------
    @property
    def velocity(self) -> sp.Matrix:
        """Velocity relative to the root frame [m/s], in :attr:`frame` coordinates."""
        if self._velocity is None:
            raise ValueError(f"velocity of point '{self.name}' is not defined")
        return self._velocity

    def velocity_in(self, frame: Frame) -> sp.Matrix:
        """Velocity relative to the root frame, in ``frame`` coordinates."""
        return frame.express(self.velocity, self.frame)
