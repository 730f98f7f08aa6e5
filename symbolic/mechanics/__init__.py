"""Multibody mechanics on plain SymPy symbols: frames, points, bodies, loads, a system, and two
methods that form M(q) u' = f (Lagrange; Newton-Euler in body-fixed quasi-velocities); closed
kinematic loops of Euler-parameter bodies and joints (constraints, velocity transformation) and the
identification form K(q, q', q'') phi, linear in the inertial and spring/damper parameters."""

from .bodies import Particle, RigidBody, inertia
from .constraints import (GROUND, ClosedLoopSystem, EulerBody, Revolute, Spherical, Translational, Universal,
                          euler_G_bar, euler_rotation)
from .frames import Frame, rotation_matrix
from .kinematics import cross, dot, time_derivative
from .lagrange import LagrangesMethod
from .loads import Damper, Force, Gravity, Spring, Torque
from .newton_euler import NewtonEulerMethod
from .points import Point
from .regressor import RegressorForm, SpringDamper, TorsionSpringDamper, body_regressor
from .system import System

METHODS = {"lagrange": LagrangesMethod, "newton-euler": NewtonEulerMethod}

__all__ = ["Frame", "rotation_matrix", "Point", "RigidBody", "Particle", "inertia", "Force", "Torque",
           "Spring", "Damper", "Gravity", "System", "LagrangesMethod", "NewtonEulerMethod", "METHODS",
           "dot", "cross", "time_derivative",
           "EulerBody", "GROUND", "Revolute", "Spherical", "Universal", "Translational", "ClosedLoopSystem",
           "euler_rotation", "euler_G_bar", "RegressorForm", "SpringDamper", "TorsionSpringDamper", "body_regressor"]
