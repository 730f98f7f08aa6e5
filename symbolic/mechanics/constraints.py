"""Closed kinematic loops: bodies in Euler parameters, joints as constraint equations C(q) = 0.

Seed 004 (Mejia, Valero, Mata 2014; digest PART 2 §2.2-2.5) describes a push-rod double-wishbone
suspension as rigid bodies in *absolute* coordinates: every body i carries the global position of
its frame origin r_i = (x, y, z) and four Euler parameters beta_i = (beta0, beta1, beta2, beta3),
7 coordinates per body.  Joints to the fixed chassis (body 0, :data:`GROUND`) and to each other are
algebraic equations C(q) = 0, one normalisation ``beta' beta - 1 = 0`` per body closes the set, and
the degrees of freedom are ``n - rank(C_q)``.

Conventions
-----------
* Global frame: ISO 8855 (x forward, y left, z up), SI units.
* Rotation matrix (Shabana, *Computational Dynamics*, Euler parameters):
  ``A(beta) = (2 beta0^2 - 1) I + 2 (b b' + beta0 b~)`` with ``b = (beta1, beta2, beta3)``, so that
  a vector with body coordinates ``u_bar`` has global coordinates ``A u_bar`` (body -> global).
* Angular velocity in body axes (digest eq. 3): ``omega_bar = G_bar beta'`` with
  ``G_bar = 2 [-b, -b~ + beta0 I]``; ``G_bar' beta' = 0`` identically, so ``alpha_bar = G_bar beta''``.
* Hardpoints are given Adams-style, **in the global frame at assembly**: a body's frame sits at a
  given ``origin`` with a given orientation (default aligned with ground); joint points and axes are
  given in the global frame and converted to body-fixed vectors once, at construction.

Nothing here is simplified or inverted symbolically: C and C_q stay small per-row SymPy expressions
(a row depends on at most the 14 coordinates of two bodies), the Jacobian is built row by row from
each row's own free symbols, and numeric evaluation is by ``sympy.lambdify(..., 'numpy', cse=True)``.
The velocity transformation ``q' = B(q) q'_ind`` and the accelerations are numeric (partitioned
Jacobian, least squares so that redundant constraint rows, e.g. a planar loop of spatial revolutes,
are handled).
"""

from __future__ import annotations

import re
from functools import cached_property
from typing import Mapping, Sequence

import numpy as np
import sympy as sp

from ..errors import CamberError
from .kinematics import dot, skew

__all__ = ["EulerBody", "GROUND", "Ground", "Joint", "Revolute", "Spherical", "Universal", "Translational",
           "ClosedLoopSystem", "euler_rotation", "euler_G_bar", "euler_parameters_from_matrix"]

_CHUNK = 256          # samples per block in stacked evaluations (bounds the dense (N, m, n) Jacobians)
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9]*(?:_[A-Za-z0-9]+)*$")


# --- Euler-parameter kinematics ----------------------------------------------------------------------
def euler_rotation(beta: Sequence) -> sp.Matrix:
    """Rotation matrix A(beta) (body -> global) of Euler parameters ``beta = (b0, b1, b2, b3)``.

    ``A = (2 b0^2 - 1) I + 2 (b b' + b0 b~)``, b = (b1, b2, b3) (Shabana); a proper rotation when
    ``b0^2 + |b|^2 = 1``.
    """
    b0 = beta[0]
    b = sp.Matrix(beta[1:4])
    return (2 * b0**2 - 1) * sp.eye(3) + 2 * (b * b.T + b0 * skew(b))


def euler_G_bar(beta: Sequence) -> sp.Matrix:
    """Digest eq. (3): G_bar (3x4) with body-axis angular velocity ``omega_bar = G_bar beta'`` [rad/s]."""
    b0, b1, b2, b3 = beta
    return 2 * sp.Matrix([[-b1, b0, b3, -b2],
                          [-b2, -b3, b0, b1],
                          [-b3, b2, -b1, b0]])


def euler_parameters_from_matrix(A) -> np.ndarray:
    """Euler parameters (b0 >= 0) of a 3x3 rotation matrix ``A`` (body -> global), Shepperd's method.

    Raises
    ------
    CamberError
        If ``A`` is not a proper rotation (orthonormal, det +1) to 1e-9.
    """
    A = np.asarray(A, dtype=float)
    if A.shape != (3, 3) or not np.allclose(A.T @ A, np.eye(3), atol=1e-9) or np.linalg.det(A) < 0:
        raise CamberError(f"orientation must be a proper 3x3 rotation matrix, got {A.tolist()}")
    tr = np.trace(A)
    cands = [tr, A[0, 0], A[1, 1], A[2, 2]]
    k = int(np.argmax(cands))
    if k == 0:
        b0 = 0.5 * np.sqrt(1 + tr)
        b = np.array([A[2, 1] - A[1, 2], A[0, 2] - A[2, 0], A[1, 0] - A[0, 1]]) / (4 * b0)
        beta = np.r_[b0, b]
    else:
        i = k - 1
        j, m = (i + 1) % 3, (i + 2) % 3
        bi = 0.5 * np.sqrt(1 + 2 * A[i, i] - tr)
        beta = np.zeros(4)
        beta[1 + i] = bi
        beta[0] = (A[m, j] - A[j, m]) / (4 * bi)
        beta[1 + j] = (A[j, i] + A[i, j]) / (4 * bi)
        beta[1 + m] = (A[m, i] + A[i, m]) / (4 * bi)
    if beta[0] < 0:
        beta = -beta
    return beta / np.linalg.norm(beta)


def _vec3(value, what: str) -> np.ndarray:
    try:
        v = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise CamberError(f"{what} must be three numbers [m], got {value!r}") from None
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise CamberError(f"{what} must be three finite numbers, got {value!r}")
    return v


def _unit(value, what: str) -> np.ndarray:
    v = _vec3(value, what)
    n = np.linalg.norm(v)
    if n < 1e-12:
        raise CamberError(f"{what} must be a non-zero direction, got {value!r}")
    return v / n


def _perpendiculars(h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors f, g with (f, g, h) right-handed and orthonormal."""
    trial = np.eye(3)[int(np.argmin(np.abs(h)))]
    f = np.cross(h, trial)
    f /= np.linalg.norm(f)
    return f, np.cross(h, f)


def _col(v) -> sp.Matrix:
    return sp.Matrix([sp.Float(float(x)) if abs(float(x)) > 1e-15 else sp.S.Zero for x in v])


# --- bodies -------------------------------------------------------------------------------------------
class Ground:
    """The fixed chassis (body 0): global frame, no coordinates.  Use the module instance :data:`GROUND`."""

    name = "ground"
    coordinates: tuple = ()

    def __repr__(self) -> str:
        return "GROUND"

    @property
    def rotation(self) -> sp.Matrix:
        """Identity: ground axes are the global axes."""
        return sp.eye(3)

    def local_point(self, point) -> sp.Matrix:
        """Body-fixed coordinates [m] of a global point: the point itself."""
        return _col(_vec3(point, "ground point"))

    def local_vector(self, vector) -> sp.Matrix:
        """Body-fixed components of a global direction: the direction itself."""
        return _col(vector)

    def position(self, local: sp.Matrix) -> sp.Matrix:
        """Global position [m] of a body-fixed point (ground: unchanged)."""
        return sp.Matrix(local)

    def direction(self, local: sp.Matrix) -> sp.Matrix:
        """Global components of a body-fixed vector (ground: unchanged)."""
        return sp.Matrix(local)


GROUND = Ground()


class EulerBody:
    """A rigid body in absolute coordinates: origin position r (3) and Euler parameters beta (4).

    Parameters
    ----------
    name : str
        Letters, digits and underscores (starts with a letter); names the coordinates
        ``x_<name>, y_<name>, z_<name>, beta0_<name> ... beta3_<name>`` and the inertial parameters.
    origin : sequence of 3 float
        Global position of the body-frame origin at assembly [m] (the frame need not be centroidal).
    orientation : 3x3 array or 4 Euler parameters, optional
        Body-frame orientation at assembly, as the rotation matrix body -> global or as Euler
        parameters; default aligned with ground (identity).
    mass : sympy expression, optional
        m [kg]; default the symbol ``m_<name>``.
    first_moment : sequence of 3, optional
        m u_bar [kg m], mass times the mass-centre position in body axes; default symbols
        ``mx_<name>, my_<name>, mz_<name>``.
    inertia : 3x3, optional
        Inertia tensor about the body-frame **origin**, body axes [kg m^2], as tensor entries
        (off-diagonal ``I_xy = -integral(x y dm)``, the convention of
        :func:`camber.symbolic.mechanics.inertia`); default symbols ``Ixx_<name>``, ``Ixy_<name>`` ...

    Attributes
    ----------
    r, beta : sympy.Matrix
        Coordinate symbols (3x1, 4x1); ``coordinates`` lists all seven.
    origin0, beta0_value : numpy.ndarray
        Assembly values of r and beta.
    """

    def __init__(self, name: str, origin, orientation=None, mass=None, first_moment=None, inertia=None):
        if not isinstance(name, str) or not _NAME.match(name):
            raise CamberError(f"body name {name!r}: use letters, digits and single underscores")
        self.name = name
        self.origin0 = _vec3(origin, f"body '{name}': origin")
        if orientation is None:
            self.beta0_value = np.array([1.0, 0.0, 0.0, 0.0])
        else:
            o = np.asarray(orientation, dtype=float)
            if o.shape == (4,):
                if abs(np.linalg.norm(o) - 1) > 1e-9:
                    raise CamberError(f"body '{name}': orientation Euler parameters must have unit norm")
                self.beta0_value = o / np.linalg.norm(o)
            elif o.shape == (3, 3):
                try:
                    self.beta0_value = euler_parameters_from_matrix(o)
                except CamberError as exc:
                    raise CamberError(f"body '{name}': {exc}") from None
            else:
                raise CamberError(f"body '{name}': orientation must be a 3x3 rotation matrix or 4 Euler "
                                  f"parameters, got shape {o.shape}")
        self.A0 = np.array(euler_rotation(list(self.beta0_value)), dtype=float)
        self.r = sp.Matrix([sp.Symbol(f"{c}_{name}", real=True) for c in "xyz"])
        self.beta = sp.Matrix([sp.Symbol(f"beta{k}_{name}", real=True) for k in range(4)])
        self.coordinates = tuple(self.r) + tuple(self.beta)
        self.mass = sp.Symbol(f"m_{name}", real=True) if mass is None else sp.sympify(mass)
        if first_moment is None:
            first_moment = [sp.Symbol(f"m{c}_{name}", real=True) for c in "xyz"]
        self.first_moment = sp.Matrix(first_moment)
        if self.first_moment.shape != (3, 1):
            raise CamberError(f"body '{name}': first_moment must be 3 values [kg m]")
        if inertia is None:
            s = {k: sp.Symbol(f"I{k}_{name}", real=True) for k in ("xx", "xy", "xz", "yy", "yz", "zz")}
            inertia = [[s["xx"], s["xy"], s["xz"]], [s["xy"], s["yy"], s["yz"]], [s["xz"], s["yz"], s["zz"]]]
        self.inertia = sp.Matrix(inertia)
        if self.inertia.shape != (3, 3) or self.inertia != self.inertia.T:
            raise CamberError(f"body '{name}': inertia must be a symmetric 3x3 tensor [kg m^2]")

    def __repr__(self) -> str:
        return f"EulerBody({self.name!r})"

    # --- kinematics ------------------------------------------------------------------------------
    @cached_property
    def rotation(self) -> sp.Matrix:
        """A(beta), body -> global (Shabana)."""
        return euler_rotation(list(self.beta))

    @cached_property
    def G_bar(self) -> sp.Matrix:
        """G_bar(beta) of digest eq. (3): omega_bar = G_bar beta'."""
        return euler_G_bar(list(self.beta))

    @property
    def phi(self) -> list:
        """Inertial parameters ``[m, m ux, m uy, m uz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz]`` (digest §2.5) about the
        body origin, body axes; products of inertia as tensor entries (``Ixy = -integral(x y dm)``)."""
        I = self.inertia
        return [self.mass, *self.first_moment, I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2]]

    def assembly_coordinates(self) -> np.ndarray:
        """(x, y, z, beta0, beta1, beta2, beta3) at assembly."""
        return np.r_[self.origin0, self.beta0_value]

    def local_point(self, point) -> sp.Matrix:
        """Body-fixed coordinates [m] of a point given in the global frame at assembly."""
        p = _vec3(point, f"body '{self.name}': point")
        return _col(self.A0.T @ (p - self.origin0))

    def local_vector(self, vector) -> sp.Matrix:
        """Body-fixed components of a direction given in the global frame at assembly."""
        return _col(self.A0.T @ np.asarray(vector, dtype=float))

    def position(self, local: sp.Matrix) -> sp.Matrix:
        """Global position [m] of the body-fixed point ``local``: ``r + A u_bar``."""
        return self.r + self.rotation * sp.Matrix(local)

    def direction(self, local: sp.Matrix) -> sp.Matrix:
        """Global components of the body-fixed vector ``local``: ``A v_bar``."""
        return self.rotation * sp.Matrix(local)


def _dot3(a: sp.Matrix, b: sp.Matrix) -> sp.Expr:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


# --- joints -------------------------------------------------------------------------------------------
class Joint:
    """Base class: a joint between bodies ``a`` and ``b`` (either may be :data:`GROUND`).

    Subclasses set :attr:`removed` (degrees of freedom removed) and build :meth:`equations`.
    """

    kind = "joint"
    removed = 0

    def __init__(self, a, b, point, name: str | None = None):
        for body, label in ((a, "a"), (b, "b")):
            if not isinstance(body, (EulerBody, Ground)):
                raise CamberError(f"{self.kind} joint: body {label} must be an EulerBody or GROUND, got {body!r}")
        if a is b:
            raise CamberError(f"{self.kind} joint: both ends are body '{a.name}'")
        self.a, self.b = a, b
        self.name = name or f"{self.kind} {a.name}-{b.name}"
        self.point = _vec3(point, f"joint '{self.name}': point")
        self.s_a = a.local_point(self.point)
        self.s_b = b.local_point(self.point)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.a.name!r}, {self.b.name!r})"

    def _coincident(self) -> list:
        d = self.a.position(self.s_a) - self.b.position(self.s_b)
        return list(d)

    def equations(self) -> list:
        """The joint's constraint equations C_j(q) = 0 (SymPy expressions)."""
        raise NotImplementedError


class Spherical(Joint):
    """Ball joint: the point ``point`` (global, at assembly) of ``a`` and of ``b`` coincide (3 equations)."""

    kind = "spherical"
    removed = 3

    def __init__(self, a, b, point, name: str | None = None):
        super().__init__(a, b, point, name)

    def equations(self) -> list:
        """``r_a + A_a s_a - r_b - A_b s_b = 0``."""
        return self._coincident()


class Universal(Joint):
    """Universal (Hooke) joint: spherical at ``point`` plus axis ``axis_a`` (fixed in a) perpendicular to
    ``axis_b`` (fixed in b), both given globally at assembly and perpendicular there (4 equations)."""

    kind = "universal"
    removed = 4

    def __init__(self, a, b, point, axis_a, axis_b, name: str | None = None):
        super().__init__(a, b, point, name)
        ha = _unit(axis_a, f"joint '{self.name}': axis_a")
        hb = _unit(axis_b, f"joint '{self.name}': axis_b")
        if abs(ha @ hb) > 1e-9:
            raise CamberError(f"joint '{self.name}': axis_a and axis_b must be perpendicular at assembly "
                              f"(cosine {ha @ hb:.3g})")
        self.axis_a, self.axis_b = ha, hb
        self.h_a, self.h_b = a.local_vector(ha), b.local_vector(hb)

    def equations(self) -> list:
        """Spherical equations and ``(A_a h_a) . (A_b h_b) = 0``."""
        return self._coincident() + [_dot3(self.a.direction(self.h_a), self.b.direction(self.h_b))]


class Revolute(Joint):
    """Hinge about ``axis`` through ``point`` (global, at assembly): spherical plus the axis of b
    perpendicular to two vectors of a normal to the axis (5 equations)."""

    kind = "revolute"
    removed = 5

    def __init__(self, a, b, point, axis, name: str | None = None):
        super().__init__(a, b, point, name)
        h = _unit(axis, f"joint '{self.name}': axis")
        f, g = _perpendiculars(h)
        self.axis = h
        self.h_b = b.local_vector(h)
        self.f_a, self.g_a = a.local_vector(f), a.local_vector(g)
        self.f_b = b.local_vector(f)

    def equations(self) -> list:
        """Spherical equations, ``(A_a f_a).(A_b h_b) = 0`` and ``(A_a g_a).(A_b h_b) = 0``."""
        hb = self.b.direction(self.h_b)
        return self._coincident() + [_dot3(self.a.direction(self.f_a), hb), _dot3(self.a.direction(self.g_a), hb)]

    def angle(self) -> sp.Expr:
        """Rotation of b relative to a about the axis [rad], zero at assembly, right-handed about ``axis``:
        ``atan2((A_a g_a).(A_b f_b), (A_a f_a).(A_b f_b))``."""
        fb = self.b.direction(self.f_b)
        return sp.atan2(_dot3(self.a.direction(self.g_a), fb), _dot3(self.a.direction(self.f_a), fb))


class Translational(Joint):
    """Prismatic joint along ``axis`` through ``point`` (global, at assembly): no relative rotation and
    relative displacement only along the axis (5 equations)."""

    kind = "translational"
    removed = 5

    def __init__(self, a, b, point, axis, name: str | None = None):
        super().__init__(a, b, point, name)
        h = _unit(axis, f"joint '{self.name}': axis")
        f, g = _perpendiculars(h)
        self.axis = h
        self.h_a, self.h_b = a.local_vector(h), b.local_vector(h)
        self.f_a, self.g_a = a.local_vector(f), a.local_vector(g)
        self.g_b = b.local_vector(g)

    def equations(self) -> list:
        """Axis of b parallel to a's (``f_a.h_b = g_a.h_b = 0``), displacement d = P_b - P_a normal to
        f_a and g_a, and no twist about the axis (``f_a.g_b = 0``)."""
        fa, ga = self.a.direction(self.f_a), self.a.direction(self.g_a)
        hb = self.b.direction(self.h_b)
        d = self.b.position(self.s_b) - self.a.position(self.s_a)
        return [_dot3(fa, hb), _dot3(ga, hb), _dot3(fa, d), _dot3(ga, d), _dot3(fa, self.b.direction(self.g_b))]

    def displacement(self) -> sp.Expr:
        """Slide of b relative to a along the axis [m], zero at assembly: ``(A_a h_a) . d``."""
        d = self.b.position(self.s_b) - self.a.position(self.s_a)
        return _dot3(self.a.direction(self.h_a), d)


# --- numeric helpers ------------------------------------------------------------------------------------
def vectorized(args: Sequence, exprs: Sequence):
    """Lambdify ``exprs`` (flat list) of ``args`` (lists of symbols) with CSE; the returned function takes
    one array per argument group, shape (n_i,) or (N, n_i), and returns shape (len(exprs),) or
    (N, len(exprs)) (constant entries broadcast)."""
    exprs = list(exprs)
    fn = sp.lambdify([list(a) for a in args], exprs, "numpy", cse=True)

    def call(*arrays):
        arrays = [np.asarray(x, dtype=float) for x in arrays]
        batch = arrays[0].ndim == 2
        cols = [x.T if batch else x for x in arrays]
        vals = fn(*cols)
        if not batch:
            return np.array([float(v) for v in vals]) if exprs else np.zeros(0)
        N = arrays[0].shape[0]
        out = np.empty((N, len(exprs)))
        for k, v in enumerate(vals):
            out[:, k] = v
        return out

    return call


# --- the system -------------------------------------------------------------------------------------
class ClosedLoopSystem:
    """Bodies in Euler parameters closed into kinematic loops by joints.

    Parameters
    ----------
    bodies : sequence of EulerBody
        The moving bodies (the chassis is :data:`GROUND`, not listed); coordinates are stacked in this
        order, seven per body: ``x, y, z, beta0 .. beta3``.
    joints : sequence of Joint
        Revolute, Spherical, Universal, Translational joints between listed bodies or GROUND.
    name : str

    Attributes
    ----------
    q : list of sympy.Symbol
        All coordinates (7 per body).
    qdot : list of sympy.Symbol
        Their rates ``dot(q)``.
    constraints : sympy.Matrix
        C(q): the joints' equations in joint order, then one ``beta'beta - 1`` per body.
    rows : list of str
        A label per constraint row (joint name or normalisation).
    """

    def __init__(self, bodies: Sequence[EulerBody], joints: Sequence[Joint], name: str = "closed loop"):
        self.name = name
        self.bodies = list(bodies)
        self.joints = list(joints)
        seen = set()
        for b in self.bodies:
            if not isinstance(b, EulerBody):
                raise CamberError(f"system '{name}': {b!r} is not an EulerBody")
            if b.name in seen:
                raise CamberError(f"system '{name}': two bodies are named '{b.name}'")
            seen.add(b.name)
        for j in self.joints:
            if not isinstance(j, Joint):
                raise CamberError(f"system '{name}': {j!r} is not a joint")
            for body in (j.a, j.b):
                if body is not GROUND and all(body is not b for b in self.bodies):
                    raise CamberError(f"system '{name}': joint '{j.name}' uses body '{body.name}', which is not "
                                      "in the body list")
        self.q = [c for b in self.bodies for c in b.coordinates]
        self.qdot = [dot(c) for c in self.q]
        self._index = {c: i for i, c in enumerate(self.q)}
        self._by_name = {c.name: i for i, c in enumerate(self.q)}
        rows, labels = [], []
        for j in self.joints:
            eqs = j.equations()
            rows += eqs
            labels += [j.name] * len(eqs)
        for b in self.bodies:
            rows.append(sum((x**2 for x in b.beta), sp.S.Zero) - 1)
            labels.append(f"normalisation {b.name}")
        self.constraints = sp.Matrix(rows)
        self.rows = labels

    def __repr__(self) -> str:
        return (f"ClosedLoopSystem({self.name!r}: {len(self.bodies)} bodies, {len(self.q)} coordinates, "
                f"{self.constraints.shape[0]} constraints)")

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return len(self.q)

    @property
    def dof_grubler(self) -> int:
        """Chebychev-Grubler-Kutzbach count: 6 per body minus the DOF each joint removes (ignores redundancy)."""
        return 6 * len(self.bodies) - sum(j.removed for j in self.joints)

    def index(self, coordinate) -> int:
        """Position in :attr:`q` of a coordinate given by name or symbol."""
        key = coordinate.name if isinstance(coordinate, sp.Symbol) else coordinate
        if key not in self._by_name:
            raise CamberError(f"system '{self.name}': unknown coordinate '{key}'; coordinates are named like "
                              f"{', '.join(c.name for c in self.q[:7])} ...")
        return self._by_name[key]

    # --- symbolic ----------------------------------------------------------------------------------
    @cached_property
    def _row_derivatives(self) -> list:
        """Per constraint row: [(column, first derivative as Poly or expression)].

        The rows are polynomials in q (quadratic in each body's Euler parameters), so they are
        differentiated as sparse polynomials, which is several times faster than ``Expr.diff``.
        """
        out = []
        for c in self.constraints:
            gens = sorted(c.free_symbols & self._index.keys(), key=self._index.get)
            try:
                p = sp.Poly(c, *gens) if gens else None
            except sp.PolynomialError:
                p = None
            row = []
            for s in gens:
                d = p.diff(s) if p is not None else c.diff(s)
                if (d.is_zero if p is not None else d == 0):
                    continue
                row.append((self._index[s], d))
            out.append(row)
        return out

    @cached_property
    def _sparse_jacobian(self) -> list:
        """[(row, col, dC_row/dq_col)] for the structurally non-zero entries, sorted by row."""
        return [(r, c, d.as_expr() if isinstance(d, sp.Poly) else d)
                for r, row in enumerate(self._row_derivatives) for c, d in row]

    @cached_property
    def jacobian(self) -> sp.Matrix:
        """C_q = dC/dq (SymPy, m x n), built row by row (no simplification)."""
        J = sp.zeros(self.constraints.shape[0], self.n)
        for r, c, d in self._sparse_jacobian:
            J[r, c] = d
        return J

    @cached_property
    def gamma(self) -> sp.Matrix:
        """gamma(q, q') = -(C_q q')_q q' (m x 1): the right-hand side of ``C_q q'' = gamma``."""
        g = []
        for row in self._row_derivatives:
            acc = sp.S.Zero
            for c, d in row:
                if isinstance(d, sp.Poly):
                    rate = sum((d.diff(s).as_expr() * dot(s) for s in d.gens), sp.S.Zero)
                else:
                    rate = sum((d.diff(s) * dot(s) for s in d.free_symbols & self._index.keys()), sp.S.Zero)
                acc -= rate * dot(self.q[c])
            g.append(acc)
        return sp.Matrix(g)

    # --- numeric ----------------------------------------------------------------------------------
    @cached_property
    def _C_fn(self):
        return vectorized([self.q], list(self.constraints))

    @cached_property
    def _J_fn(self):
        ent = self._sparse_jacobian
        fn = vectorized([self.q], [e[2] for e in ent])
        rows = np.array([e[0] for e in ent], dtype=int)
        cols = np.array([e[1] for e in ent], dtype=int)
        return fn, rows, cols

    @cached_property
    def _gamma_fn(self):
        return vectorized([self.q, self.qdot], list(self.gamma))

    def _q(self, q) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if q.shape[-1] != self.n:
            raise CamberError(f"system '{self.name}': q must have {self.n} entries, got {q.shape[-1]}")
        return q

    def constraint_values(self, q) -> np.ndarray:
        """C(q), shape (m,) or (N, m) for q of shape (n,) or (N, n)."""
        return self._C_fn(self._q(q))

    def jacobian_values(self, q) -> np.ndarray:
        """C_q(q), shape (m, n) or (N, m, n)."""
        q = self._q(q)
        fn, rows, cols = self._J_fn
        vals = fn(q)
        m = self.constraints.shape[0]
        if q.ndim == 1:
            J = np.zeros((m, self.n))
            J[rows, cols] = vals
        else:
            J = np.zeros((q.shape[0], m, self.n))
            J[:, rows, cols] = vals
        return J

    def gamma_values(self, q, qd) -> np.ndarray:
        """-(C_q q')_q q', shape (m,) or (N, m)."""
        return self._gamma_fn(self._q(q), self._q(qd))

    def assembly(self) -> np.ndarray:
        """q at the assembly configuration (given origins and orientations), where C(q) = 0 holds.

        Raises
        ------
        CamberError
            If the hardpoints are inconsistent (max |C| > 1e-9), naming the worst joint.
        """
        q0 = np.concatenate([b.assembly_coordinates() for b in self.bodies])
        res = self.constraint_values(q0)
        if res.size and np.max(np.abs(res)) > 1e-9:
            k = int(np.argmax(np.abs(res)))
            raise CamberError(f"system '{self.name}': joint '{self.rows[k]}' is not satisfied at assembly "
                              f"(residual {res[k]:.3g}); check its point/axes against the body frames")
        return q0

    def dof(self, q=None, tol: float | None = None) -> int:
        """Degrees of freedom ``n - rank(C_q(q))`` (numerical rank by SVD; default q: assembly)."""
        q = self.assembly() if q is None else self._q(q)
        J = self.jacobian_values(q)
        return self.n - int(np.linalg.matrix_rank(J, tol=tol))

    def _partition(self, independent) -> tuple[np.ndarray, np.ndarray]:
        ind = [self.index(c) for c in independent]
        if len(set(ind)) != len(ind):
            raise CamberError(f"system '{self.name}': independent coordinates repeat")
        mask = np.ones(self.n, dtype=bool)
        mask[ind] = False
        return np.array(ind, dtype=int), np.flatnonzero(mask)

    def _values(self, mapping: Mapping, what: str) -> tuple[list, np.ndarray]:
        """Names and values (N, k) or (k,) of ``{coordinate: value or array}``."""
        names = list(mapping)
        try:
            vals = np.broadcast_arrays(*[np.asarray(v, dtype=float) for v in mapping.values()])
        except ValueError:
            raise CamberError(f"system '{self.name}': {what} arrays have different lengths") from None
        if vals and vals[0].ndim > 1:
            raise CamberError(f"system '{self.name}': {what} must be scalars or 1-D arrays")
        return names, (np.stack(vals, axis=-1) if vals else np.zeros(0))

    def _batched_solve(self, J, ind, dep, rhs, independent, check: bool = True) -> np.ndarray:
        """x (N, nd, k) with C_d x = rhs for a stack J (N, m, n), rhs (N, m, k): replayed sparse LU; with
        ``check``, samples whose residual exceeds 1e-9 (relative) are re-solved densely (least squares)."""
        lu = self._static_lu(tuple(ind), J[0][:, dep], independent)
        x = lu.solve(J[:, :, dep], rhs.copy(), overwrite=True)
        if check:
            _, rows, cols = self._J_fn
            starts = np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])   # entries are sorted by row
            full = np.zeros((J.shape[0], self.n, rhs.shape[2]))
            full[:, dep, :] = x
            Cx = np.add.reduceat(J[:, rows, cols][:, :, None] * full[:, cols, :], starts, axis=1)
            res = np.abs(Cx - rhs[:, rows[starts], :]).max(axis=(1, 2))
            scale = 1 + np.abs(rhs).max(axis=(1, 2))
            for s in np.flatnonzero(~(res < 1e-9 * scale)):
                x[s] = self._dense_dependent(J[s][:, dep], -rhs[s], independent)
        return x

    def solve_positions(self, independent: Mapping, guess=None, tol: float = 1e-12, max_iter: int = 50) -> np.ndarray:
        """Positions with the chosen independent coordinates fixed: Newton-Raphson on C(q) = 0.

        Parameters
        ----------
        independent : dict
            ``{coordinate name or symbol: value}`` (m or Euler parameter); values may be 1-D arrays of
            N samples (all the same length), solved together.
        guess : array (n,) or (N, n), optional
            Starting point (default: assembly); picks the assembly branch.
        tol : float
            Convergence: max |C| below ``tol``.
        max_iter : int

        Returns
        -------
        numpy.ndarray
            (n,), or (N, n) for array values.
        """
        names, vals = self._values(independent, "independent coordinate")
        ind, dep = self._partition(names)
        q0 = self.assembly() if guess is None else self._q(guess).astype(float)
        if vals.ndim == 2:
            return self._solve_positions_batch(names, ind, dep, vals, q0, tol, max_iter)
        q = q0.copy()
        q[ind] = vals
        for _ in range(max_iter):
            res = self.constraint_values(q)
            if np.max(np.abs(res)) < tol:
                break
            Jd = self.jacobian_values(q)[:, dep]
            # least squares: exact Newton when C_d is square, Gauss-Newton on redundant rows
            step = np.linalg.lstsq(Jd, -res, rcond=None)[0]
            q[dep] += step
        else:
            raise CamberError(f"system '{self.name}': positions did not converge for independent coordinates "
                              f"{', '.join(map(str, names))} (max |C| = {np.max(np.abs(res)):.3g})")
        Jd = self.jacobian_values(q)[:, dep]
        if np.linalg.matrix_rank(Jd) < len(dep):
            raise CamberError(f"system '{self.name}': coordinates {', '.join(map(str, names))} do not fix "
                              "the configuration (dependent Jacobian rank-deficient); choose others")
        return q

    def _solve_positions_batch(self, names, ind, dep, vals, q0, tol, max_iter) -> np.ndarray:
        N = vals.shape[0]
        q = np.array(np.broadcast_to(q0, (N, self.n)))
        q[:, ind] = vals
        if N > _CHUNK:
            for c in range(0, N, _CHUNK):
                sl = slice(c, c + _CHUNK)
                q[sl] = self._solve_positions_batch(names, ind, dep, vals[sl], q[sl], tol, max_iter)
            return q
        for _ in range(max_iter):
            res = self.constraint_values(q)
            err = np.abs(res).max(axis=1)
            todo = np.flatnonzero(~(err < tol))
            if todo.size == 0:
                break
            J = self.jacobian_values(q[todo])
            q[np.ix_(todo, dep)] += self._batched_solve(J, ind, dep, -res[todo][:, :, None], names,
                                                        check=False)[:, :, 0]
        else:
            bad = np.flatnonzero(~(np.abs(self.constraint_values(q)).max(axis=1) < tol))
            raise CamberError(f"system '{self.name}': positions did not converge at {bad.size} of {N} samples "
                              f"(first: sample {bad[0]}) for {', '.join(map(str, names))}")
        return q

    def velocity_transformation(self, q, independent: Sequence, chunk: int = 256) -> np.ndarray:
        """B(q) (n x k) with ``q' = B q'_ind`` and ``C_q B = 0``: ``C_d B_dep = -C_i``, ``B_ind = I``.

        Works on a stack q (N, n) too, returning (N, n, k).  Stacks are solved by a sparse LU with a
        pivot sequence fixed once (Markowitz order with threshold pivoting at the first sample) and
        replayed on all samples at once; samples where that sequence is not accurate (residual of
        ``C_d B_dep + C_i`` above 1e-9 relative) are re-solved densely.  Redundant constraint rows (a planar
        loop of spatial revolutes) are handled by least squares; a rank-deficient C_d raises CamberError.
        """
        q = self._q(q)
        ind, dep = self._partition(independent)
        k = len(ind)
        if q.ndim == 1:
            J = self.jacobian_values(q)
            Bd = self._dense_dependent(J[:, dep], J[:, ind], independent)
            B = np.zeros((self.n, k))
            B[dep], B[ind] = Bd, np.eye(k)
            return B
        B = np.zeros((q.shape[0], self.n, k))
        B[:, ind, :] = np.eye(k)
        for start in range(0, q.shape[0], chunk):
            J = self.jacobian_values(q[start:start + chunk])
            B[start:start + chunk, dep, :] = self._batched_solve(J, ind, dep, -J[:, :, ind], independent)
        return B

    def _dense_dependent(self, Cd, Ci, independent) -> np.ndarray:
        """-C_d^+ C_i (least squares when C_d has redundant rows)."""
        if np.linalg.matrix_rank(Cd) < Cd.shape[1]:
            raise CamberError(f"system '{self.name}': independent coordinates {', '.join(map(str, independent))} "
                              "leave C_d rank-deficient; choose others")
        if Cd.shape[0] == Cd.shape[1]:
            return -np.linalg.solve(Cd, Ci)
        x = -np.linalg.lstsq(Cd, Ci, rcond=None)[0]
        if np.max(np.abs(Cd @ x + Ci), initial=0.0) > 1e-8 * (1 + np.max(np.abs(Ci), initial=0.0)):
            raise CamberError(f"system '{self.name}': {len(independent)} independent coordinates "
                              f"({', '.join(map(str, independent))}) are more than the system's "
                              f"{self.n - int(np.linalg.matrix_rank(np.hstack([Cd, Ci])))} degrees of freedom allow")
        return x

    def _static_lu(self, ind: tuple, Cd_ref: np.ndarray, independent) -> "_StaticLU":
        cache = self.__dict__.setdefault("_lu_cache", {})
        if ind not in cache:
            dep = np.setdiff1d(np.arange(self.n), ind)
            col_of = -np.ones(self.n, dtype=int)
            col_of[dep] = np.arange(len(dep))
            _, rows, cols = self._J_fn
            pattern = np.zeros(Cd_ref.shape, dtype=bool)
            keep = col_of[cols] >= 0
            pattern[rows[keep], col_of[cols[keep]]] = True
            try:
                cache[ind] = _StaticLU(pattern, Cd_ref)
            except np.linalg.LinAlgError:
                raise CamberError(f"system '{self.name}': independent coordinates {', '.join(map(str, independent))} "
                                  "leave C_d rank-deficient; choose others") from None
        return cache[ind]

    def velocities(self, q, independent_speeds: Mapping) -> np.ndarray:
        """All coordinate rates q' = B(q) q'_ind from ``{independent coordinate: rate}``.

        q (n,) with scalar rates, or q (N, n) with rates of N samples (arrays); returns (n,) or (N, n).
        """
        names, vals = self._values(independent_speeds, "independent speed")
        B = self.velocity_transformation(q, names)
        if B.ndim == 2:
            return B @ vals
        return np.einsum("nij,nj->ni", B, np.broadcast_to(vals, B.shape[:1] + vals.shape[-1:]))

    def accelerations(self, q, qd, independent_accelerations: Mapping) -> np.ndarray:
        """All q'' from ``C_q q'' = -(C_q q')_q q'`` with the independent accelerations given.

        Parameters
        ----------
        q, qd : array (n,) or (N, n)
            Consistent positions (C = 0) and velocities (C_q q' = 0).
        independent_accelerations : dict
            ``{independent coordinate: acceleration}`` (scalars, or arrays of N samples).

        Returns
        -------
        numpy.ndarray
            (n,) or (N, n).
        """
        q, qd = self._q(q), self._q(qd)
        names, a_ind = self._values(independent_accelerations, "independent acceleration")
        ind, dep = self._partition(names)
        if q.ndim == 1:
            J = self.jacobian_values(q)
            rhs = self.gamma_values(q, qd) - J[:, ind] @ a_ind
            qdd = np.zeros(self.n)
            qdd[ind] = a_ind
            qdd[dep] = np.linalg.lstsq(J[:, dep], rhs, rcond=None)[0]
            return qdd
        N = q.shape[0]
        a_ind = np.broadcast_to(a_ind, (N, len(ind)))
        qdd = np.zeros((N, self.n))
        qdd[:, ind] = a_ind
        for c in range(0, N, _CHUNK):
            sl = slice(c, c + _CHUNK)
            J = self.jacobian_values(q[sl])
            rhs = self.gamma_values(q[sl], qd[sl]) - np.einsum("nij,nj->ni", J[:, :, ind], a_ind[sl])
            qdd[sl, dep] = self._batched_solve(J, ind, dep, rhs[:, :, None], names)[:, :, 0]
        return qdd


class _StaticLU:
    """Sparse LU of the dependent Jacobian C_d (m x nd, m >= nd) with a fixed pivot sequence.

    The sequence is chosen once on reference values (Markowitz: least fill ``(r - 1)(c - 1)`` among
    entries within 0.1 of their column's largest magnitude) and then replayed, vectorised over a stack
    of samples, touching only the structurally non-zero rows and columns (fill included).  Rows left
    without a pivot are redundant constraints and are ignored.
    """

    def __init__(self, pattern: np.ndarray, ref: np.ndarray, threshold: float = 0.1):
        S = pattern.copy()
        V = np.where(S, ref, 0.0).astype(float)
        m, nd = S.shape
        rows_left = np.ones(m, dtype=bool)
        cols_left = np.ones(nd, dtype=bool)
        self.ops = []
        for _ in range(nd):
            A = np.abs(V) * (rows_left[:, None] & cols_left[None, :])
            colmax = A.max(axis=0)
            ok = (A >= threshold * colmax[None, :]) & (A > 1e-12 * max(1.0, colmax.max()))
            if not ok.any():
                raise np.linalg.LinAlgError("rank-deficient C_d")
            Sl = S & rows_left[:, None] & cols_left[None, :]
            rc = Sl.sum(axis=1)
            cc = Sl.sum(axis=0)
            cost = np.where(ok, (rc[:, None] - 1) * (cc[None, :] - 1), np.iinfo(np.int64).max)
            r, c = np.unravel_index(np.argmin(cost), cost.shape)
            E = np.flatnonzero(Sl[:, c] & (np.arange(m) != r))
            R = np.flatnonzero(Sl[r])
            if E.size:
                f = V[E, c] / V[r, c]
                V[np.ix_(E, R)] -= f[:, None] * V[r, R][None, :]
                S[np.ix_(E, R)] = True
                V[E, c] = 0.0
                S[E, c] = False
            self.ops.append((r, c, E, R))
            rows_left[r] = False
            cols_left[c] = False
        self.nd = nd

    def solve(self, M: np.ndarray, rhs: np.ndarray, overwrite: bool = False) -> np.ndarray:
        """x (N, nd, k) with ``M x = rhs`` for stacks M (N, m, nd), rhs (N, m, k) (overwritten if asked)."""
        if not overwrite:
            M, rhs = M.copy(), rhs.copy()
        for r, c, E, R in self.ops:
            if E.size:
                f = M[:, E, c] / M[:, r, c][:, None]
                M[:, E[:, None], R[None, :]] -= f[:, :, None] * M[:, r, R][:, None, :]
                rhs[:, E, :] -= f[:, :, None] * rhs[:, r, :][:, None, :]
        x = np.zeros((M.shape[0], self.nd, rhs.shape[2]))
        for r, c, E, R in reversed(self.ops):
            others = R[R != c]
            acc = rhs[:, r, :]
            if others.size:
                acc = acc - np.einsum("nj,njk->nk", M[:, r, others], x[:, others, :])
            x[:, c, :] = acc / M[:, r, c][:, None]
        return x
