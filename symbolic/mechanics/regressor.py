"""The regressor form of a closed-loop system's dynamics: K(q, q', q'') phi = B' tau.

Digest PART 2 §2.5 (seed 004, standard practice of the Valero/Mata group's robot identification).
Every body i of a :class:`~camber.symbolic.mechanics.constraints.ClosedLoopSystem` has the inertial
parameter vector about its (non-centroidal) frame origin O, body axes,

    phi_i = [m, m ux, m uy, m uz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz],

products of inertia taken as **tensor entries** (``Ixy = -integral(x y dm)``, the convention of
:func:`camber.symbolic.mechanics.inertia`).  The body-frame Newton-Euler equations about O are linear
in phi_i (§2.5):

    f_bar   = m a_O + (alpha~ + omega~ omega~)(m u),                        a_O = A'(r'' - g),
    n_bar_O = -a_O~ (m u) + (L(alpha) + omega~ L(omega)) I_vec,             omega = G_bar beta',
                                                                           alpha = G_bar beta'',

so [f_bar; n_bar_O]_i = Y_i(q, q', q'') phi_i (6 x 10): the resultant of all non-gravity forces on
the body (body axes) and their moment about O.  Gravity is carried by a_O.  ``L(w)`` (3x6) is
defined by ``I w = L(w) [Ixx, Ixy, Ixz, Iyy, Iyz, Izz]'``.

Projecting on the independent speeds with J_i = d[v_bar_O; omega_bar]_i / dq'_ind
(``v_bar_O = A' r'``, so ``J_i = [A_i' B_r,i; G_bar_i B_beta,i]`` with the velocity transformation
``q' = B q'_ind``) removes the ideal joint reactions (C_q B = 0; Jourdain's principle):

    K phi = sum_i J_i' Y_i phi_i  (+ spring/damper columns)  = B' tau_applied.

Linear springs and dampers on a scalar deflection delta(q) (a point-to-point length, a revolute's
rotation) exert the generalised force ``Q = -(k delta + c delta') d(delta)/dq``; moved to the left
they add the columns ``delta (delta_q B)'`` for k and ``delta' (delta_q B)'`` for c, so k and c are
identified with the inertial parameters.  K is evaluated numerically at samples (B is numeric); the
symbolic pieces (Y_i, C_q, delta, delta_q) are SymPy for the code generator.
"""

from __future__ import annotations

from functools import cached_property
from typing import Mapping, Sequence

import numpy as np
import sympy as sp

from ..errors import CamberError
from .constraints import GROUND, ClosedLoopSystem, EulerBody, Ground, Revolute, _dot3, _vec3, vectorized
from .kinematics import dot, skew

__all__ = ["body_regressor", "L_matrix", "SpringDamper", "TorsionSpringDamper", "RegressorForm",
           "PHI_NAMES"]

PHI_NAMES = ("m", "mx", "my", "mz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz")


def L_matrix(w: sp.Matrix) -> sp.Matrix:
    """L(w) (3x6) with ``I w = L(w) [Ixx, Ixy, Ixz, Iyy, Iyz, Izz]'`` for a symmetric tensor I."""
    wx, wy, wz = w
    return sp.Matrix([[wx, wy, wz, 0, 0, 0],
                      [0, wx, 0, wy, wz, 0],
                      [0, 0, wx, 0, wy, wz]])


def body_regressor(body: EulerBody, gravity: Sequence = (0, 0, -9.81)) -> sp.Matrix:
    """Y_i (6 x 10) with ``[f_bar; n_bar_O] = Y_i phi_i`` (digest §2.5), body axes.

    Parameters
    ----------
    body : EulerBody
    gravity : sequence of 3
        Gravitational acceleration g in global axes [m/s^2] (ISO 8855: (0, 0, -9.81)).

    Returns
    -------
    sympy.Matrix
        In the body's coordinates, rates ``dot(q)`` and accelerations ``dot(dot(q))``.  Rows: body-axis
        force [N] (3), moment about the body origin [N m] (3); columns follow :attr:`EulerBody.phi`.
    """
    g = sp.Matrix(list(gravity))
    A, G = body.rotation, body.G_bar
    r_dd = sp.Matrix([dot(dot(c)) for c in body.r])
    beta_d = sp.Matrix([dot(c) for c in body.beta])
    beta_dd = sp.Matrix([dot(c) for c in beta_d])
    a_O = A.T * (r_dd - g)
    w = G * beta_d
    alpha = G * beta_dd            # + G_bar(beta') beta' = 0 identically for Euler parameters
    W = skew(w)
    Y = sp.zeros(6, 10)
    Y[0:3, 0] = a_O
    Y[0:3, 1:4] = skew(alpha) + W * W
    Y[3:6, 1:4] = -skew(a_O)
    Y[3:6, 4:10] = L_matrix(alpha) + W * L_matrix(w)
    return Y


# --- spring / damper elements ---------------------------------------------------------------------------
class _ScalarElement:
    """A linear spring and viscous damper on a scalar deflection delta(q).

    Generalised force ``Q = -(k delta + c delta' [+ F0]) d(delta)/dq``: the element resists positive
    deflection and its rate.  ``preload=True`` adds the constant ``F0`` (a free length or angle that is
    itself unknown) as a third parameter.
    """

    def __init__(self, name: str, preload: bool):
        if not isinstance(name, str) or not name.isidentifier():
            raise CamberError(f"spring-damper name {name!r}: use letters, digits and underscores")
        self.name = name
        self.preload = bool(preload)

    def deflection(self) -> sp.Expr:
        raise NotImplementedError

    @property
    def parameters(self) -> list:
        """Symbols ``k_<name>``, ``c_<name>`` (and ``F0_<name>`` with preload)."""
        out = [sp.Symbol(f"k_{self.name}", real=True), sp.Symbol(f"c_{self.name}", real=True)]
        if self.preload:
            out.append(sp.Symbol(f"F0_{self.name}", real=True))
        return out


class SpringDamper(_ScalarElement):
    """Point-to-point spring-damper between ``point_a`` on ``a`` and ``point_b`` on ``b`` (global, at assembly).

    Deflection ``delta = l - l0`` [m], l the distance between the points, ``l0`` the free length
    (default: the assembly length); force along the line ``k delta + c l'`` [N], positive in tension
    (it pulls the points together when stretched).  k [N/m], c [N s/m].
    """

    def __init__(self, a, b, point_a, point_b, name: str, free_length: float | None = None, preload: bool = False):
        super().__init__(name, preload)
        if a is b:
            raise CamberError(f"spring-damper '{name}': both ends are on body '{a.name}'")
        self.a, self.b = a, b
        pa = _vec3(point_a, f"spring-damper '{name}': point_a")
        pb = _vec3(point_b, f"spring-damper '{name}': point_b")
        l_asm = float(np.linalg.norm(pb - pa))
        if l_asm < 1e-9:
            raise CamberError(f"spring-damper '{name}': the two points coincide at assembly")
        self.free_length = l_asm if free_length is None else float(free_length)
        self.s_a, self.s_b = a.local_point(pa), b.local_point(pb)

    def deflection(self) -> sp.Expr:
        """``|P_b - P_a| - l0`` [m]."""
        d = self.b.position(self.s_b) - self.a.position(self.s_a)
        return sp.sqrt(_dot3(d, d)) - self.free_length


class TorsionSpringDamper(_ScalarElement):
    """Torsion spring-damper at a revolute joint (a torsion bar, an anti-roll bar): deflection = the
    joint's relative rotation minus ``free_angle`` [rad] (right-handed about the joint axis, zero at
    assembly); torque ``k delta + c delta'``, k [N m/rad], c [N m s/rad]."""

    def __init__(self, joint: Revolute, name: str, free_angle: float = 0.0, preload: bool = False):
        super().__init__(name, preload)
        if not isinstance(joint, Revolute):
            raise CamberError(f"torsion spring '{name}': needs a Revolute joint, got {joint!r}")
        self.joint = joint
        self.free_angle = float(free_angle)

    def deflection(self) -> sp.Expr:
        """Relative rotation of the joint minus the free angle [rad]."""
        return self.joint.angle() - self.free_angle


# --- the identification equations ------------------------------------------------------------------
class RegressorForm:
    """Identification equations ``K(q, q', q'') theta = B(q)' tau_applied`` of a closed-loop system.

    Parameters
    ----------
    system : ClosedLoopSystem
    independent : sequence of str or sympy.Symbol
        Independent coordinates (as many as the system's DOF), e.g. wheel-centre heights.
    elements : sequence of SpringDamper / TorsionSpringDamper
        Linear elements whose constants are identified with the inertial parameters.
    gravity : sequence of 3
        g in global axes [m/s^2], default ISO 8855 (0, 0, -9.81).

    Attributes
    ----------
    parameters : list of sympy.Symbol
        theta: the 10 inertial parameters of each body (body order, :attr:`EulerBody.phi`), then each
        element's ``k, c`` (``F0`` with preload).
    body_regressors : dict
        ``{body name: Y_i}`` (SymPy 6 x 10, :func:`body_regressor`).
    """

    def __init__(self, system: ClosedLoopSystem, independent: Sequence, elements: Sequence = (),
                 gravity: Sequence = (0, 0, -9.81)):
        if not isinstance(system, ClosedLoopSystem):
            raise CamberError(f"regressor: expected a ClosedLoopSystem, got {system!r}")
        self.system = system
        self.independent = list(independent)
        system._partition(self.independent)  # validates the names
        self.elements = list(elements)
        for e in self.elements:
            if not isinstance(e, _ScalarElement):
                raise CamberError(f"regressor: {e!r} is not a SpringDamper or TorsionSpringDamper")
            for body in getattr(e, "a", None), getattr(e, "b", None), *(
                    (e.joint.a, e.joint.b) if isinstance(e, TorsionSpringDamper) else ()):
                if body is None or body is GROUND:
                    continue
                if all(body is not b for b in system.bodies):
                    raise CamberError(f"regressor: element '{e.name}' uses body '{body.name}', not in the system")
        self.gravity = tuple(float(x) for x in _vec3(gravity, "regressor: gravity"))
        self.body_regressors = {b.name: body_regressor(b, self.gravity) for b in system.bodies}
        self.parameters = [p for b in system.bodies for p in b.phi] + [p for e in self.elements for p in e.parameters]

    @property
    def k(self) -> int:
        """Number of independent coordinates (rows of K per sample)."""
        return len(self.independent)

    def parameter_vector(self, values: Mapping) -> np.ndarray:
        """theta as an array from ``{symbol or name: value}`` (SI); every parameter must be given."""
        byname = {(k.name if isinstance(k, sp.Symbol) else str(k)): float(v) for k, v in values.items()}
        missing = [p.name for p in self.parameters if p.name not in byname]
        if missing:
            raise CamberError(f"regressor: no value for parameter(s) {', '.join(missing[:6])}"
                              + (" ..." if len(missing) > 6 else ""))
        return np.array([byname[p.name] for p in self.parameters])

    # --- numeric pieces ----------------------------------------------------------------------------
    @cached_property
    def _body_fns(self) -> list:
        out = []
        for b in self.system.bodies:
            beta_d = [dot(c) for c in b.beta]
            args = [[dot(dot(c)) for c in b.r], list(b.beta), beta_d, [dot(c) for c in beta_d]]
            Y = self.body_regressors[b.name]
            out.append((vectorized(args, list(Y)), vectorized([list(b.beta)], list(b.rotation))))
        return out

    @cached_property
    def _element_fns(self) -> list:
        s = self.system
        out = []
        for e in self.elements:
            delta = e.deflection()
            syms = sorted(delta.free_symbols & set(s.q), key=s.q.index)
            grad = [delta.diff(c) for c in syms]
            cols = np.array([s.q.index(c) for c in syms], dtype=int)
            out.append((vectorized([s.q], [delta] + grad), cols))
        return out

    def _arrays(self, q, qd, qdd):
        s = self.system
        q, qd, qdd = (np.atleast_2d(s._q(x)).astype(float) for x in (q, qd, qdd))
        if not (q.shape == qd.shape == qdd.shape):
            raise CamberError(f"regressor: q, qd, qdd shapes differ: {q.shape}, {qd.shape}, {qdd.shape}")
        return q, qd, qdd

    def evaluate(self, q, qd, qdd) -> np.ndarray:
        """K at samples: shape (k, p) for one sample (q, qd, qdd of shape (n,)), (N, k, p) for N.

        q, qd, qdd must be consistent (C = 0, C_q q' = 0, C_q q'' = gamma), e.g. from
        :meth:`ClosedLoopSystem.solve_positions`, ``velocities`` and ``accelerations``.
        """
        single = np.asarray(q).ndim == 1
        q, qd, qdd = self._arrays(q, qd, qdd)
        N = q.shape[0]
        B = self.system.velocity_transformation(q, self.independent)      # (N, n, k)
        blocks = []
        for i, (Y_fn, A_fn) in enumerate(self._body_fns):
            sl = slice(7 * i, 7 * i + 7)
            qi, qdi, qddi = q[:, sl], qd[:, sl], qdd[:, sl]
            Y = Y_fn(qddi[:, :3], qi[:, 3:], qdi[:, 3:], qddi[:, 3:]).reshape(N, 6, 10)
            A = A_fn(qi[:, 3:]).reshape(N, 3, 3)
            G = _G_bar_numeric(qi[:, 3:])
            Jv = np.swapaxes(A, 1, 2) @ B[:, 7 * i:7 * i + 3, :]           # d(v_bar_O)/d(q'_ind)
            Jw = G @ B[:, 7 * i + 3:7 * i + 7, :]                          # d(omega_bar)/d(q'_ind)
            blocks.append(np.swapaxes(Jv, 1, 2) @ Y[:, :3, :] + np.swapaxes(Jw, 1, 2) @ Y[:, 3:, :])
        for e, (fn, cols) in zip(self.elements, self._element_fns):
            vals = fn(q)
            delta, grad = vals[:, 0], vals[:, 1:]
            gB = np.einsum("nj,njk->nk", grad, B[:, cols, :])               # d(delta)/d(q_ind)
            rate = np.einsum("nj,nj->n", grad, qd[:, cols])
            cols_e = [delta[:, None] * gB, rate[:, None] * gB]
            if e.preload:
                cols_e.append(gB)
            blocks.append(np.stack(cols_e, axis=2))
        K = np.concatenate(blocks, axis=2)
        return K[0] if single else K

    def stack(self, q, qd, qdd) -> np.ndarray:
        """Gamma (N k x p): K of N samples stacked sample by sample (rows: sample 0's k equations, ...)."""
        K = self.evaluate(np.atleast_2d(q), np.atleast_2d(qd), np.atleast_2d(qdd))
        return K.reshape(-1, K.shape[2])

    def generalized_force(self, q, body, point, force) -> np.ndarray:
        """B' (dr_P/dq)' F: the applied force ``force`` [N, global axes] at ``point`` of ``body`` (global
        at assembly) in the independent coordinates, shape (k,) (or (N, k) for q of shape (N, n))."""
        s = self.system
        single = np.asarray(q).ndim == 1
        q = np.atleast_2d(s._q(q)).astype(float)
        F = np.broadcast_to(np.asarray(force, dtype=float), (q.shape[0], 3))
        if isinstance(body, Ground):
            return np.zeros(self.k) if single else np.zeros((q.shape[0], self.k))
        if all(body is not b for b in s.bodies):
            raise CamberError(f"regressor: body '{getattr(body, 'name', body)}' is not in the system")
        i = next(k for k, b in enumerate(s.bodies) if b is body)
        key = ("point", i, tuple(_vec3(point, "generalized_force: point")))
        cache = self.__dict__.setdefault("_point_fns", {})
        if key not in cache:
            P = body.position(body.local_point(point))
            cache[key] = vectorized([list(body.coordinates)], list(P.jacobian(list(body.coordinates))))
        JP = cache[key](q[:, 7 * i:7 * i + 7]).reshape(-1, 3, 7)
        B = s.velocity_transformation(q, self.independent)[:, 7 * i:7 * i + 7, :]
        out = np.einsum("nc,ncj,njk->nk", F, JP, B)
        return out[0] if single else out


def _G_bar_numeric(beta: np.ndarray) -> np.ndarray:
    """Digest eq. (3) on a stack of Euler parameters (N, 4) -> (N, 3, 4)."""
    b0, b1, b2, b3 = beta.T
    return 2 * np.stack([np.stack([-b1, b0, b3, -b2], axis=1),
                         np.stack([-b2, -b3, b0, b1], axis=1),
                         np.stack([-b3, b2, -b1, b0], axis=1)], axis=1)
