"""Lagrange's equations with potential energy, Rayleigh dissipation and virtual work.

With kinetic energy T(q, q'), potential energy V(q), Rayleigh's dissipation function D(q, q')
and generalised forces Q from virtual work,

    d/dt (dT/dq') - dT/dq + dV/dq + dD/dq' = Q.

Writing p = dT/dq' (the generalised momenta), d/dt p = (dp/dq') q'' + (dp/dq) q', so

    M(q) q'' = f(q, q', u, p),  M = dp/dq',
    f = Q + dT/dq - (dp/dq) q' - dV/dq - dD/dq'.

M and f are kept apart; nothing is inverted or simplified.
"""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from ..errors import CamberError
from .kinematics import dot
from .system import System

__all__ = ["LagrangesMethod"]


class LagrangesMethod:
    """Form ``M(q) q'' = f`` for a :class:`System` whose speeds are its coordinate rates.

    Parameters
    ----------
    system : System

    Attributes
    ----------
    kinetic_energy, potential_energy, dissipation : sympy.Expr
        T [J], V [J] and Rayleigh's D [W/2].
    generalized_forces : sympy.Matrix
        Q from the applied forces and torques by virtual work.
    mass_matrix, forcing : sympy.Matrix
    """

    name = "lagrange"

    def __init__(self, system: System):
        if not system.speeds_are_rates:
            raise CamberError(f"system '{system.name}': Lagrange's equations need speeds equal to the "
                              "coordinate rates; use NewtonEulerMethod for quasi-velocities")
        self.system = system
        self.mass_matrix: sp.Matrix | None = None
        self.forcing: sp.Matrix | None = None

    def form_equations(self) -> tuple[sp.Matrix, sp.Matrix]:
        """Return (M, f) with M q'' = f."""
        s = self.system
        q = sp.Matrix(s.q)
        qd = sp.Matrix([dot(c) for c in s.q])
        T = sum((b.kinetic_energy() for b in s.bodies), sp.S.Zero)
        V_gravity = sp.S.Zero
        if s.gravity is not None:
            e = sp.Matrix(s.gravity.direction)
            V_gravity = sum((-b.mass * s.gravity.g * (e.T * b.masscenter.position_root)[0] for b in s.bodies),
                            sp.S.Zero)
        # Elastic and dissipative terms by the chain rule through each element's own deflection,
        # dV/dq = sum_i V_i'(delta_i) d(delta_i)/dq, so the forces print as k*delta, not (2*x)/2.
        d = sp.Dummy("delta")
        grad_V = sp.Matrix([V_gravity]).jacobian(q)
        for k in s.springs:
            dV = replace(k, deflection=d).potential_energy().diff(d).subs(d, k.deflection)
            grad_V += dV * sp.Matrix([k.deflection]).jacobian(q)
        grad_D = sp.zeros(1, len(s.q))
        rates = [(dmp, s.deflection_rate(dmp)) for dmp in s.dampers]
        for dmp, rate in rates:
            grad_D += dmp.damping * rate * sp.Matrix([rate]).jacobian(qd)
        V = V_gravity + sum((k.potential_energy() for k in s.springs), sp.S.Zero)
        D = sum((dmp.damping * rate**2 / 2 for dmp, rate in rates), sp.S.Zero)
        # Generalised forces by virtual work: Q_j = sum F . dr/dq_j + tau . d(omega)/dq'_j.
        Q = sp.zeros(len(s.q), 1)
        for f in s.forces:
            r = f.point.position_root
            F = s.frame.express(f.vector, f.frame)
            Q += r.jacobian(q).T * F
        for t in s.torques:
            w = t.body_frame.omega
            Q += w.jacobian(qd).T * t.in_body_frame()
        p = sp.Matrix([T]).jacobian(qd).T
        M = p.jacobian(qd)
        # EOM = d/dt(dT/dq') - dT/dq + dV/dq + dD/dq' - Q = 0
        f = Q + sp.Matrix([T]).jacobian(q).T - p.jacobian(q) * qd - grad_V.T - grad_D.T
        self.kinetic_energy, self.potential_energy, self.dissipation = T, V, D
        self.generalized_forces = Q
        self.mass_matrix, self.forcing = M, f
        return M, f
