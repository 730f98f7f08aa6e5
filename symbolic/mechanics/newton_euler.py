"""Newton-Euler equations projected on the generalised speeds (body-centred Euler equations).

For every body with mass-centre velocity v (in the axes of a frame F rotating at omega_F) and
angular velocity w (body axes), both linear in the speeds u, the partial velocities are
J_v = dv/du and J_w = dw/du.  Projecting Newton's and Euler's laws on them (d'Alembert /
Jourdain; Kane's method) gives

    sum_b [ J_v^T m (dv/dt|_F + omega_F x v) + J_w^T (I dw/dt + w x I w) ] = sum J^T (F, tau),

i.e. M(q) u' = f(q, u) with

    M = sum J_v^T m J_v + J_w^T I J_w,
    f = sum J_v^T (F - m ((dv/dq) q' + omega_F x v)) + J_w^T (tau - I (dw/dq) q' - w x I w).

For a single free body with u = (U, V, W, p, q, r) in its own axes this is exactly
Maalej (1988), Eqs. 4.17-4.24:  M(U' + Wq - Vr) = sum F_x, ...,
I_x p' - I_xz r' + (I_z - I_y) q r - I_xz p q = sum M_x, ...
Springs and dampers enter as generalised forces through the Jacobian of their deflection.
"""

from __future__ import annotations

import sympy as sp

from .kinematics import cross
from .system import System

__all__ = ["NewtonEulerMethod"]


class NewtonEulerMethod:
    """Form ``M(q) u' = f(q, u)`` for a :class:`System` in its generalised speeds.

    Parameters
    ----------
    system : System
    """

    name = "newton-euler"

    def __init__(self, system: System):
        self.system = system
        self.mass_matrix: sp.Matrix | None = None
        self.forcing: sp.Matrix | None = None

    def form_equations(self) -> tuple[sp.Matrix, sp.Matrix]:
        """Return (M, f) with M u' = f."""
        s = self.system
        q, u = sp.Matrix(s.q), sp.Matrix(s.u)
        qdot = s.qdot
        n = len(s.u)
        M = sp.zeros(n, n)
        f = sp.zeros(n, 1)

        def rate(expr):  # (d expr/dq) q' in terms of (q, u)
            return expr.jacobian(q) * qdot

        for b in s.bodies:
            frame_v = b.masscenter.frame
            v = s.to_speeds(b.masscenter.velocity)
            Jv = v.jacobian(u)
            acc_rest = rate(v) + cross(s.to_speeds(frame_v.omega), v)
            M += Jv.T * b.mass * Jv
            f -= Jv.T * (b.mass * acc_rest)
            w = s.to_speeds(b.frame.omega)
            if b.inertia.is_zero_matrix:
                continue
            Jw = w.jacobian(u)
            I = b.inertia
            M += Jw.T * I * Jw
            f -= Jw.T * (I * rate(w) + cross(w, I * w))
        for force in list(s.forces) + s.gravity_forces():
            point = force.point
            vp = s.to_speeds(point.velocity)
            F = point.frame.express(force.vector, force.frame)
            f += vp.jacobian(u).T * F
        for t in s.torques:
            w = s.to_speeds(t.body_frame.omega)
            f += w.jacobian(u).T * t.in_body_frame()
        N = qdot.jacobian(u)
        for k in s.springs:
            grad = sp.Matrix([k.deflection]).jacobian(q) * N
            f -= grad.T * k.force()
        for d in s.dampers:
            grad = sp.Matrix([d.deflection]).jacobian(q) * N
            f -= grad.T * (d.damping * s.deflection_rate(d))
        self.mass_matrix, self.forcing = M, f
        return M, f
