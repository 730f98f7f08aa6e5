"""Multibody mechanics on plain SymPy symbols: frames, points, bodies, loads, a system, and two
methods that form M(q) u' = f (Lagrange; Newton-Euler in body-fixed quasi-velocities)."""

from .bodies import Particle, RigidBody, inertia
from .frames import Frame, rotation_matrix
from .kinematics import cross, dot, time_derivative
from .lagrange import LagrangesMethod
from .loads import Damper, Force, Gravity, Spring, Torque
from .newton_euler import NewtonEulerMethod
from .points import Point
from .system import System

METHODS = {"lagrange": LagrangesMethod, "newton-euler": NewtonEulerMethod}

__all__ = ["Frame", "rotation_matrix", "Point", "RigidBody", "Particle", "inertia", "Force", "Torque",
           "Spring", "Damper", "Gravity", "System", "LagrangesMethod", "NewtonEulerMethod", "METHODS",
           "dot", "cross", "time_derivative"]
