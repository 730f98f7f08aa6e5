"""Loads: forces and torques, springs, dampers and gravity.

``Force`` and ``Torque`` are applied loads whose generalised forces come from virtual work
(the Jacobian of the application point's velocity, or of the frame's angular velocity, with
respect to the speeds).  ``Spring`` and ``Damper`` act along a scalar *deflection* expression of
the coordinates (and inputs, e.g. a road height) and enter Lagrange's equations through the
potential energy and Rayleigh's dissipation function; the Newton-Euler method turns them into
generalised forces with the same Jacobians, so one definition feeds both methods.

Sign convention: a spring's deflection ``delta`` is positive in compression or extension as the
caller chooses; the spring force does work ``-k delta d(delta)``, i.e. it always opposes the
deflection.  A *unilateral* spring (a tyre that can leave the road) pushes only while
``delta > 0`` and is slack otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from .frames import Frame
from .points import Point

__all__ = ["Force", "Torque", "Spring", "Damper", "Gravity"]


@dataclass(frozen=True)
class Force:
    """A force [N] acting at ``point``, components in ``frame`` axes."""

    point: Point
    vector: sp.Matrix
    frame: Frame
    name: str = ""

    def __post_init__(self):
        object.__setattr__(self, "vector", sp.Matrix(self.vector))
        if self.vector.shape != (3, 1):
            raise ValueError(f"force '{self.name}' on '{self.point.name}' must be a 3-vector")

    def in_point_frame(self) -> sp.Matrix:
        return self.point.frame.express(self.vector, self.frame)


@dataclass(frozen=True)
class Torque:
    """A torque [N m] acting on the body with frame ``body_frame``, components in ``frame`` axes."""

    body_frame: Frame
    vector: sp.Matrix
    frame: Frame
    name: str = ""

    def __post_init__(self):
        object.__setattr__(self, "vector", sp.Matrix(self.vector))

    def in_body_frame(self) -> sp.Matrix:
        return self.body_frame.express(self.vector, self.frame)


@dataclass(frozen=True)
class Spring:
    """A linear spring of stiffness ``stiffness`` [N/m or N m/rad] on a scalar deflection [m or rad].

    Potential energy ``V = 1/2 k delta^2`` (unilateral: ``1/2 k max(delta, 0)^2``).
    """

    stiffness: sp.Expr
    deflection: sp.Expr
    name: str = ""
    unilateral: bool = False

    def _active(self, expr):
        # Piecewise rather than Max: its derivatives stay piecewise (no DiracDelta).
        if not self.unilateral:
            return expr
        return sp.Piecewise((expr, self.deflection > 0), (0, True))

    def force(self) -> sp.Expr:
        """Spring force along the deflection, positive when it resists positive deflection [N]."""
        return self._active(self.stiffness * self.deflection)

    def potential_energy(self) -> sp.Expr:
        return self._active(self.stiffness * self.deflection**2 / 2)


@dataclass(frozen=True)
class Damper:
    """A linear viscous damper [N s/m] on a scalar deflection; rate from the coordinates' rates.

    Rayleigh dissipation ``D = 1/2 c (d delta/dt)^2``.  ``rate`` may be given explicitly (e.g. when
    the deflection involves an input whose rate is another input).
    """

    damping: sp.Expr
    deflection: sp.Expr
    name: str = ""
    rate: sp.Expr | None = field(default=None)


@dataclass(frozen=True)
class Gravity:
    """Uniform gravity of magnitude ``g`` [m/s^2] along ``direction`` of the root frame (default -z,
    ISO 8855 z up)."""

    g: sp.Expr
    direction: tuple = (0, 0, -1)
