"""Maalej's (1988) closed-form suspension derivatives, literally, as SymPy expressions.

This module writes down the formulas of Maalej's PhD thesis, section 3.3 (Eqs. 3.23-3.69),
as they appear in the thesis. The digest ``maalej1988_part1.md`` covers them in sections 5.1-5.8.
camber computes suspension derivatives in general with its implicit-function solver, which
differentiates the loop-closure constraints. These hand-derived closed forms are an
**independent check** on that solver. They are not the production path.

What a suspension derivative is
-------------------------------
It is the quasi-static rate of change of a wheel coordinate with respect to a body mode. The
wheel coordinates are the contact point's fore-aft and lateral motion x_i and y_i, the steer
delta_i and the camber phi_i. The body modes are bounce z, roll phi, pitch theta and yaw psi.
The links are rigid and the contact point O' stays on the ground: its vertical velocity is zero.
The knuckle's rotation about y (spin/caster) is neglected, so it has 4 unknown rates.

Frames and conventions
----------------------
* Points are tuples or sequences of SymPy expressions or numbers: 2-D ``(y, z)`` and
  3-D ``(x, y, z)``. They are given in the body frame at the instant considered.
* The body modes are taken **about the frame origin**, which Maalej puts at the sprung-mass CG.
  Roll is about x, pitch about y and yaw about z through that origin. Bounce translates the body
  along +z.
* Any right-handed frame works. Every velocity is an omega x r cross product, so results stay
  consistent with whatever frame the points are given in. Maalej's own tables use SAE axes
  (x forward, y right, z down). Yaw derivatives computed in SAE therefore match his Table 6.2.
* Angles are in rad and lengths in any consistent unit. A derivative has the units of its ratio:
  d(y_i)/d(phi) is a length per rad, d(phi_i)/d(z) is rad per length, and so on.
* The camber phi_i and steer delta_i are **absolute** knuckle rotations about the x and z axes.
  They are not measured relative to the body.

Every function builds expressions without simplifying them. Symbolic inputs give symbolic
results; call :func:`sympy.simplify` if needed. Numeric inputs give SymPy numbers, exact for
ints and Rationals.

OCR reconstruction caveats ([R] items in the digest that this module relies on)
-------------------------------------------------------------------------------
* (3.28) and its Cramer determinants Delta_1..Delta_4 were reconstructed from a garbled OCR.
  Only Delta_3 = s1*c2 - s2*c1 is legible.
* IC method (section 5.2): the printed formulas give magnitudes only. The signs used here come
  from the geometry (see :func:`sla_2d_instant_centre`).
* (3.46)/(3.47): the OCR prints "+ p_i (z - z_O')" in the knuckle velocity. It is read as
  "- p_i (z - z_O')", as in (3.44)/(3.45).
* (3.63): the OCR prints "-(d delta/dm)(x_F - x_O')" in the y row. It is read as "+", as in
  (3.61).
* Equations 3.54-3.60 are missing from the thesis (UMI note "page(s) missing").
* (3.64): which angular-rate component the thesis eliminates is illegible.
  :func:`sla_3d_spring` lets you choose, or uses the closed form a = d x b / |d|^2.
* The 2-D node update for body node F: the OCR prints "Delta z_F = Delta z + z_F Delta phi".
  It is read as y_F.
* Topology of the 3-D SLA (Fig. 3.13 is illegible), from the matrix rows:
  * inboard body points A, B, C, D and outboard knuckle points E, F, G;
  * links AE, CF, DG, BE, with AE + BE the upper A-arm;
  * CF carries the spring (probably the lower arm) and DG is probably the tie rod.

All of these were checked against exact position-level kinematics: nonlinear loop closure
solved numerically, then central differences (digest section 5.8 and
``tests/symbolic/test_maalej_kinematics.py``). The checks agree to better than 1e-6.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Union

import sympy as sp

from ..errors import CamberError

__all__ = [
    "sla_2d_matrices", "sla_2d_vectorial", "sla_2d_instant_centre", "sla_2d_spring",
    "sla_3d_matrices", "sla_3d_derivatives", "sla_3d_spring",
    "node_updates_2d", "node_updates_3d",
    "MODES_3D", "UNKNOWNS_3D",
]

Scalar = Union[sp.Expr, int, float]
Point = Sequence[Scalar]

#: column order of the 3-D derivative matrices (body modes: bounce w, roll p, pitch q, yaw r)
MODES_3D = ("bounce", "roll", "pitch", "yaw")
#: row order of the 3-D derivative matrix (contact-point x, y, steer delta, camber phi)
UNKNOWNS_3D = ("x", "y", "steer", "camber")


# -- helpers -----------------------------------------------------------------------------------
def _pt(P: Point, n: int, name: str) -> tuple:
    """Return point *P* as a tuple of *n* sympified coordinates (CamberError otherwise)."""
    try:
        coords = tuple(P)
    except TypeError:
        raise CamberError(f"maalej: point {name} must be a sequence of {n} coordinates, "
                          f"got {P!r}") from None
    if len(coords) != n:
        raise CamberError(f"maalej: point {name} must have {n} coordinates "
                          f"({'(y, z)' if n == 2 else '(x, y, z)'}), got {len(coords)}")
    return tuple(sp.sympify(c) for c in coords)


def _dir2(P: tuple, K: tuple) -> tuple:
    """Direction cosines (c, s) of the line from P to K in the (y, z) plane."""
    L = sp.sqrt((K[0] - P[0]) ** 2 + (K[1] - P[1]) ** 2)
    return (K[0] - P[0]) / L, (K[1] - P[1]) / L


def _dir3(P: tuple, K: tuple) -> tuple:
    """Direction cosines (l, m, n) of the line from P to K."""
    L = sp.sqrt(sum((K[i] - P[i]) ** 2 for i in range(3)))
    return tuple((K[i] - P[i]) / L for i in range(3))


def _det(M: sp.Matrix) -> sp.Expr:
    # division-free (no cancellation of symbolic entries), fine for 2x2 and 4x4
    return M.det(method="berkowitz")


def _points2(A, B, C, D, O):
    return (_pt(A, 2, "A"), _pt(B, 2, "B"), _pt(C, 2, "C"), _pt(D, 2, "D"), _pt(O, 2, "O"))


# -- 2-D SLA: vectorial method (Eqs. 3.23-3.28) ------------------------------------------------
def sla_2d_matrices(A: Point, B: Point, C: Point, D: Point, O: Point) -> tuple[sp.Matrix, sp.Matrix]:
    """Matrices of Maalej's Eq. (3.28) for the 2-D SLA.

    The rigid-link conditions (3.25)-(3.27) say that each link's two end points have equal
    velocity components along the link. With the body velocities (3.23) and the knuckle
    velocities (3.24) they give::

        a_jk @ [p_i, ydot_i]^T = rhs @ [p, zdot]^T

    Parameters
    ----------
    A, D : sequence of 2 scalars
        Body (inboard) pivots of links AB and CD, ``(y, z)``.
    B, C : sequence of 2 scalars
        Knuckle (outboard) ball joints of links AB and CD, ``(y, z)``.
    O : sequence of 2 scalars
        Tyre-road contact point O', ``(y, z)``.

    Returns
    -------
    a_jk : sympy.Matrix
        2x2. Rows are links AB and CD; columns are the knuckle camber rate p_i and the contact
        point's lateral velocity ydot_i. Row k is ``[(y_P - y_O') s_k - (z_P - z_O') c_k, c_k]``,
        with P = B or C.
    rhs : sympy.Matrix
        2x2. Columns are the body roll rate p and the bounce velocity zdot. Row k is
        ``[y_K s_k - z_K c_k, s_k]``, with K = A or D.

    Notes
    -----
    The direction cosines follow the thesis: (c1, s1) runs from A to B and (c2, s2) from C to D.
    Their orientation does not matter, because each appears on both sides. Coordinates are in
    the body frame, with roll about the origin (x axis).
    """
    A, B, C, D, O = _points2(A, B, C, D, O)
    c1, s1 = _dir2(A, B)          # link AB, from A to B
    c2, s2 = _dir2(C, D)          # link CD, from C to D
    yO, zO = O
    a_jk = sp.Matrix([
        [(B[0] - yO) * s1 - (B[1] - zO) * c1, c1],
        [(C[0] - yO) * s2 - (C[1] - zO) * c2, c2],
    ])
    rhs = sp.Matrix([
        [A[0] * s1 - A[1] * c1, s1],
        [D[0] * s2 - D[1] * c2, s2],
    ])
    return a_jk, rhs


def sla_2d_vectorial(A: Point, B: Point, C: Point, D: Point, O: Point) -> dict[str, sp.Expr]:
    """2-D SLA suspension derivatives by Maalej's vectorial method (Eqs. 3.23-3.28).

    Eq. (3.28) is solved by Cramer's rule with Delta = det[a_jk]::

        dy_i/dz      = Delta_1 / Delta,   Delta_1 = det[[a11, s1], [a21, s2]]
        dy_i/dphi    = Delta_2 / Delta,   Delta_2 = det[[a11, y_A s1 - z_A c1], [a21, y_D s2 - z_D c2]]
        dphi_i/dz    = Delta_3 / Delta,   Delta_3 = s1 c2 - s2 c1
        dphi_i/dphi  = Delta_4 / Delta,   Delta_4 = det[[y_A s1 - z_A c1, c1], [y_D s2 - z_D c2, c2]]

    Parameters
    ----------
    A, B, C, D, O : sequence of 2 scalars
        ``(y, z)`` body-frame coordinates. A and D are the body pivots, B and C the knuckle
        ball joints (links AB and CD), and O the contact point O'. See :func:`sla_2d_matrices`.

    Returns
    -------
    dict
        Four SymPy expressions:

        * ``"dy_dz"``: lateral contact-point motion per unit bounce, dy_i/dz [-];
        * ``"dy_droll"``: lateral motion per unit body roll, dy_i/dphi [length/rad];
        * ``"dcamber_dz"``: camber change per unit bounce, dphi_i/dz [rad/length];
        * ``"dcamber_droll"``: camber change per unit roll, dphi_i/dphi [-].

        The camber phi_i is the knuckle's absolute rotation about x. Roll and bounce are
        about and along the frame's x and z axes through the origin.
    """
    a, r = sla_2d_matrices(A, B, C, D, O)
    (a11, c1), (a21, c2) = a.tolist()
    (t1, s1), (t2, s2) = r.tolist()
    delta = _det(a)
    delta1 = _det(sp.Matrix([[a11, s1], [a21, s2]]))
    delta2 = _det(sp.Matrix([[a11, t1], [a21, t2]]))
    delta3 = s1 * c2 - s2 * c1
    delta4 = _det(sp.Matrix([[t1, c1], [t2, c2]]))
    return {
        "dy_dz": delta1 / delta,
        "dy_droll": delta2 / delta,
        "dcamber_dz": delta3 / delta,
        "dcamber_droll": delta4 / delta,
    }


# -- 2-D SLA: instantaneous-centre (Kennedy) method (section 3.3.1, Fig. 3.12) ----------------
def sla_2d_instant_centre(A: Point, B: Point, C: Point, D: Point, O: Point) -> dict:
    """2-D SLA suspension derivatives by the instantaneous-centre (Kennedy) method.

    Maalej's Kennedy numbering: 1 ground, 2 and 4 the arms, 3 the knuckle, 5 the body and 6 the
    contact-patch slider, so O36 = O'. The instant centres are:

    * O35: the knuckle-body centre, where arm lines AB and DC meet;
    * O16: at infinity vertically, because the patch slides laterally;
    * O13: the knuckle-ground centre. It lies on the vertical through O' and, by the
      three-centre theorem, on line O15-O35.
      * Bounce: O15 is at infinity horizontally, so O13 = (y_O', z_35).
      * Roll: O15 is the body origin, so O13 = O35 * y_O' / y_35.

    The thesis formulas are::

        dphi_i/dz   = 1 / O35O31,            dy_i/dz   = O13O36 / O35O31
        dphi_i/dphi = O15O35 / O35O31,       dy_i/dphi = O15O35 * O13O36 / O35O31

    **Signs.** The thesis uses unsigned lengths. Here every length is a signed coordinate
    difference:

    * O35O31 := y_35 - y_13 and O15O35 := y_35 - y_15 (y_15 = 0), both horizontal. O15, O13
      and O35 are collinear, so the ratio of these horizontal projections equals the ratio of
      the segments along their common line.
    * O13O36 := z_13 - z_O'. Both points are on the vertical through O'.

    These signs follow from the knuckle's absolute angular velocity omega_3 about x:

    * O13 has zero velocity, and the knuckle's velocity at O35 equals the body's.
    * The k component gives omega_3 (y_35 - y_13) = w + p y_35.
    * The velocity of O' (taken about O13) has j component omega_3 (z_13 - z_O').

    With this sign choice the results equal :func:`sla_2d_vectorial` identically, signs
    included. They hold in any right-handed (y, z) plane with roll about +x.

    Parameters
    ----------
    A, B, C, D, O : sequence of 2 scalars
        As in :func:`sla_2d_vectorial`.

    Returns
    -------
    dict
        ``"dy_dz"``, ``"dy_droll"``, ``"dcamber_dz"``, ``"dcamber_droll"`` (signed, as in
        :func:`sla_2d_vectorial`), plus ``"O35"``, ``"O13_bounce"`` and ``"O13_roll"``, the
        instant centres as ``(y, z)`` tuples.

    Notes
    -----
    Degenerate cases are not handled:

    * parallel arms put O35 at infinity;
    * y_35 = y_O' makes O35O31 zero;
    * y_35 = 0 (O35 on the body's z axis) puts the roll O13 at infinity.
    """
    A, B, C, D, O = _points2(A, B, C, D, O)

    def cross(u, v):
        return u[0] * v[1] - u[1] * v[0]

    # O35: intersection of the lines AB and DC (A + t (B - A))
    u = (B[0] - A[0], B[1] - A[1])
    v = (C[0] - D[0], C[1] - D[1])
    t = cross((D[0] - A[0], D[1] - A[1]), v) / cross(u, v)
    O35 = (A[0] + t * u[0], A[1] + t * u[1])
    O15 = (sp.Integer(0), sp.Integer(0))      # roll about the body origin
    yO, zO = O

    # bounce: O15 at infinity horizontally -> O13 at the height of O35 on the vertical through O'
    O13_b = (yO, O35[1])
    O35O31_b = O35[0] - O13_b[0]               # signed horizontal distance O13 -> O35
    O13O36_b = O13_b[1] - zO                   # signed vertical distance O' -> O13
    dcamber_dz = 1 / O35O31_b
    dy_dz = O13O36_b / O35O31_b

    # roll: O13 on the line O15-O35 and on the vertical through O'
    O13_r = (yO, O15[1] + (O35[1] - O15[1]) * (yO - O15[0]) / (O35[0] - O15[0]))
    O35O31_r = O35[0] - O13_r[0]
    O15O35 = O35[0] - O15[0]
    O13O36_r = O13_r[1] - zO
    dcamber_droll = O15O35 / O35O31_r
    dy_droll = O15O35 * O13O36_r / O35O31_r

    return {
        "dy_dz": dy_dz,
        "dy_droll": dy_droll,
        "dcamber_dz": dcamber_dz,
        "dcamber_droll": dcamber_droll,
        "O35": O35,
        "O13_bounce": O13_b,
        "O13_roll": O13_r,
    }


# -- 2-D spring/damper length derivatives (Eqs. 3.29-3.40) -------------------------------------
def _link_cd_rates(C: tuple, D: tuple, O: tuple, d: Mapping) -> dict[str, sp.Expr]:
    """Angular rate of link CD per unit bounce and roll, from both the j and k forms."""
    yC, zC = C
    yD, zD = D
    yO, zO = O
    return {
        # (3.31) j component and (3.32) k component of V_C, bounce
        "da_dz_j": ((zC - zO) * d["dcamber_dz"] - d["dy_dz"]) / (zC - zD),
        "da_dz_k": ((yC - yO) * d["dcamber_dz"] - 1) / (yC - yD),
        # (3.38) j component and (3.39) k component of V_C, roll
        "da_droll_j": ((zC - zO) * d["dcamber_droll"] - d["dy_droll"] - zD) / (zC - zD),
        "da_droll_k": ((yC - yO) * d["dcamber_droll"] - yD) / (yC - yD),
    }


def sla_2d_spring(A: Point, B: Point, C: Point, D: Point, O: Point, E: Point, F: Point,
                  derivatives: Mapping[str, Scalar] | None = None) -> dict[str, sp.Expr]:
    """Spring/damper length derivatives of the 2-D SLA (Eqs. 3.29-3.40).

    The spring runs from E, rigidly attached to link CD, to F on the body. The absolute angular
    rate of link CD about x is a. Its derivatives come from equating two expressions for the
    velocity of C: from the body side, V_D + a x DC (3.29, 3.37), and from the knuckle side
    (3.30, 3.36). The j and k components give two equivalent forms:

    * bounce, da/dz: (3.31) j form and (3.32) k form;
    * roll, da/dphi: (3.38) j form and (3.39) k form.

    The spring-length rates are then::

        dL/dz   = [(y_E - y_D) s3 - (z_E - z_D) c3] da/dz                                (3.35)
        dL/dphi = [(z_F - z_D) + (z_D - z_E) da/dphi] c3
                  + [(y_D - y_F) + (y_E - y_D) da/dphi] s3                               (3.40)

    Here (c3, s3) = (E - F)/L_EF, so L increases as E moves away from F.

    Parameters
    ----------
    A, B, C, D, O : sequence of 2 scalars
        As in :func:`sla_2d_vectorial`: ``(y, z)`` body-frame coordinates.
    E : sequence of 2 scalars
        Spring end on link CD (any point rigidly attached to CD).
    F : sequence of 2 scalars
        Spring end on the body.
    derivatives : mapping, optional
        The four knuckle derivatives (keys as returned by :func:`sla_2d_vectorial`). They are
        computed with :func:`sla_2d_vectorial` when omitted.

    Returns
    -------
    dict
        * ``"da_dz_j"`` and ``"da_dz_k"``: da/dz from (3.31) and (3.32) [rad/length];
        * ``"da_droll_j"`` and ``"da_droll_k"``: da/dphi from (3.38) and (3.39) [-];
        * ``"dL_dz"``: dL_EF/dz from (3.35) [-];
        * ``"dL_droll"``: dL_EF/dphi from (3.40) [length/rad].

        The spring derivatives use the k forms, as the thesis recommends. CD is nearly
        horizontal, so the j forms divide by z_C - z_D, which tends to zero. The j and k forms
        are equal identically.
    """
    A, B, C, D, O = _points2(A, B, C, D, O)
    E, F = _pt(E, 2, "E"), _pt(F, 2, "F")
    d = dict(derivatives) if derivatives is not None else sla_2d_vectorial(A, B, C, D, O)
    out = _link_cd_rates(C, D, O, d)
    yD, zD = D
    yE, zE = E
    yF, zF = F
    c3, s3 = _dir2(F, E)                     # (y_E - y_F)/L_EF, (z_E - z_F)/L_EF
    out["dL_dz"] = ((yE - yD) * s3 - (zE - zD) * c3) * out["da_dz_k"]                  # (3.35)
    out["dL_droll"] = (((zF - zD) + (zD - zE) * out["da_droll_k"]) * c3
                       + ((yD - yF) + (yE - yD) * out["da_droll_k"]) * s3)             # (3.40)
    return out


# -- 3-D SLA (Eqs. 3.41-3.52) ------------------------------------------------------------------
def _points3(**pts) -> dict[str, tuple]:
    return {k: _pt(v, 3, k) for k, v in pts.items()}


def sla_3d_matrices(A: Point, B: Point, C: Point, D: Point, E: Point, F: Point, G: Point,
                    O: Point) -> tuple[sp.Matrix, sp.Matrix]:
    """Matrices [S] and [Q] of Maalej's 3-D SLA equation (3.50), ``S @ u = Q @ m``.

    Unknowns u = (xdot_i, ydot_i, deltadot_i, p_i): the contact point's translation rates, the
    steer rate about z and the camber rate about x. Knuckle rotation about y is neglected. Modes
    m = (w, p, q, r): bounce velocity and roll, pitch and yaw rates about the origin.

    Links, in row order, with outboard (knuckle) point P and inboard (body) point K:

    1. AE: P = E, K = A
    2. CF: P = F, K = C
    3. DG: P = G, K = D
    4. BE: P = E, K = B

    With (l_k, m_k, n_k) = (P - K)/|P - K| and primed coordinates relative to O', the rows of
    (3.51) and (3.52) are::

        S_k = [l_k, m_k, -y'_P l_k + x'_P m_k, -z'_P m_k + y'_P n_k]
        Q_k = [n_k, -z_K m_k + y_K n_k, z_K l_k - x_K n_k, -y_K l_k + x_K m_k]

    They express that each link's two ends have equal velocity components along the link,
    (3.48)/(3.49). The body velocities are (3.41)-(3.43) and the knuckle velocities
    (3.44)-(3.47).

    Parameters
    ----------
    A, B, C, D : sequence of 3 scalars
        Inboard body points ``(x, y, z)``, body frame, origin at the sprung-mass CG.
    E, F, G : sequence of 3 scalars
        Outboard knuckle points. E is the upper ball joint, shared by links AE and BE.
    O : sequence of 3 scalars
        Contact point O'. Its vertical velocity is zero.

    Returns
    -------
    S, Q : sympy.Matrix
        Both are 4x4. S has columns (x_i, y_i, delta_i, phi_i) and Q has columns (bounce, roll,
        pitch, yaw). In the thesis notation, [S] = [a_ij] and [Q] = [n | t | h | k].
    """
    p = _points3(A=A, B=B, C=C, D=D, E=E, F=F, G=G, O=O)
    xO, yO, zO = p["O"]
    S_rows, Q_rows = [], []
    for P_name, K_name in (("E", "A"), ("F", "C"), ("G", "D"), ("E", "B")):
        P, K = p[P_name], p[K_name]
        l, m, n = _dir3(K, P)
        xp, yp, zp = P[0] - xO, P[1] - yO, P[2] - zO
        xK, yK, zK = K
        S_rows.append([l, m, -yp * l + xp * m, -zp * m + yp * n])
        Q_rows.append([n, -zK * m + yK * n, zK * l - xK * n, -yK * l + xK * m])
    return sp.Matrix(S_rows), sp.Matrix(Q_rows)


def sla_3d_derivatives(A: Point, B: Point, C: Point, D: Point, E: Point, F: Point, G: Point,
                       O: Point) -> sp.Matrix:
    """The 16 suspension derivatives of the 3-D SLA, [S]^-1 [Q], by Cramer's rule.

    As in the thesis, each entry is ``Delta_um / Delta``:

    * ``Delta = det[S]``;
    * ``Delta_um`` is det[S] with column u (1 = x, 2 = y, 3 = delta, 4 = phi) replaced by the
      column of [Q] for mode m.

    Parameters
    ----------
    A, B, C, D, E, F, G, O : sequence of 3 scalars
        As in :func:`sla_3d_matrices`.

    Returns
    -------
    sympy.Matrix
        4x4 matrix J with ``J[u, m] = d(u)/d(m)``.

        * Rows u are :data:`UNKNOWNS_3D`: the contact-point fore-aft x_i and lateral y_i, the
          steer delta_i and the camber phi_i.
        * Columns m are :data:`MODES_3D`: bounce z, roll phi, pitch theta and yaw psi.
        * Units: x and y per z are [-], x and y per angle are [length/rad], angles per z are
          [rad/length], and angles per angle are [-].

    Notes
    -----
    Yaw about the origin moves the whole corner rigidly. The yaw column is therefore
    ``(-y_O', x_O', 1, 0)`` for any geometry. The formulas reproduce this identically.
    """
    S, Q = sla_3d_matrices(A, B, C, D, E, F, G, O)
    delta = _det(S)
    J = sp.zeros(4, 4)
    for u in range(4):
        for m in range(4):
            Sm = S.copy()
            Sm[:, u] = Q[:, m]
            J[u, m] = _det(Sm) / delta
    return J


# -- 3-D spring length derivatives (Eqs. 3.61-3.69) --------------------------------------------
_AXES = {"x": 0, "y": 1, "z": 2}


def sla_3d_spring(C: Point, F: Point, H: Point, Qp: Point, O: Point, J: sp.Matrix, *,
                  method: str = "closed_form", eliminate: str = "auto") -> dict:
    """Spring-length derivatives of the 3-D SLA and angular rates of link CF (Eqs. 3.61-3.69).

    The spring runs from H on link CF (C on the body, F on the knuckle) to Qp on the body.

    **Link rate.** The velocity of F is known from the knuckle side, (3.61) with the knuckle
    derivatives J. The link's angular velocity a then follows from
    V_F = V_C + a x (F - C), the skew system (3.62) ``a x d = b_m`` with d = F - C. Per mode
    m, the right-hand side (3.63) is::

        b_m = [dx/dm - (ddelta/dm)(y_F - y_O'),
               dy/dm + (ddelta/dm)(x_F - x_O') - (dphi/dm)(z_F - z_O'),
               (dphi/dm)(y_F - y_O')] - dV_C/dm

    Here dV_C/dm is (0, 0, 1) for bounce, (0, -z_C, y_C) for roll, (z_C, 0, -x_C) for pitch
    and (-y_C, x_C, 0) for yaw.

    The skew matrix is singular, because spin about the link's own axis is undetermined. The
    thesis adds (3.64), a . d = 0: no spin about CF.

    **Spring rate.** With (l_s, m_s, n_s) = (H - Qp)/L_s, Eqs. (3.65)-(3.69) give::

        dL/dm = [(y_H - y_C) n_s - (z_H - z_C) m_s] da_x/dm
              + [(z_H - z_C) l_s - (x_H - x_C) n_s] da_y/dm
              + [(x_H - x_C) m_s - (y_H - y_C) l_s] da_z/dm + e_m

    The mode terms are::

        e_z     = 0
        e_phi   = -(z_C - z_Q) m_s + (y_C - y_Q) n_s
        e_theta = (z_C - z_Q) l_s - (x_C - x_Q) n_s
        e_psi   = -(y_C - y_Q) l_s + (x_C - x_Q) m_s

    Parameters
    ----------
    C, F : sequence of 3 scalars
        Inboard (body) and outboard (knuckle) ends of link CF, ``(x, y, z)``, body frame.
    H : sequence of 3 scalars
        Spring end on link CF. Link spin about its axis is set to zero by (3.64), so H should
        lie on the line CF for the result to be the true rate of a ball-jointed binary link.
    Qp : sequence of 3 scalars
        Spring end on the body (the thesis's Q, renamed so it does not clash with matrix [Q]).
    O : sequence of 3 scalars
        Contact point O'.
    J : sympy.Matrix
        4x4 knuckle derivatives, rows (x, y, delta, phi) and columns (bounce, roll, pitch, yaw),
        as returned by :func:`sla_3d_derivatives`.
    method : {"closed_form", "cramer"}
        How to solve the skew system for a:

        * ``"closed_form"``: a = d x b_m / |d|^2. This needs b_m . d = 0, which holds whenever
          J satisfies the CF link constraint (row 2 of [S]). It is then exact; otherwise it is
          the least-squares solution.
        * ``"cramer"``: the thesis's route. Eliminate component k with (3.64), then solve the two
          rows of (3.62) that contain a_k by Cramer's rule. Their 2x2 determinant is |d|^2.
    eliminate : {"auto", "x", "y", "z"}
        The component eliminated by ``method="cramer"``. Its d component must be non-zero.
        ``"auto"`` takes the largest |d_k| when d is numeric, and ``"y"`` otherwise (the arm
        is mostly lateral).

    Returns
    -------
    dict
        * ``"dL"``: 1x4 sympy.Matrix, dL/d(bounce, roll, pitch, yaw), from (3.66)-(3.69).
          Units are [-] for bounce and [length/rad] for the angles.
        * ``"dL_dz"``, ``"dL_droll"``, ``"dL_dpitch"``, ``"dL_dyaw"``: the same four entries.
        * ``"a"``: 3x4 sympy.Matrix, the derivatives of link CF's angular velocity
          (a_x, a_y, a_z) with respect to each mode.
        * ``"b"``: 3x4 sympy.Matrix, the right-hand sides b_m of (3.63), one per column.
    """
    p = _points3(C=C, F=F, H=H, Q=Qp, O=O)
    C, F, H, Qp, O = p["C"], p["F"], p["H"], p["Q"], p["O"]
    J = sp.Matrix(J)
    if J.shape != (4, 4):
        raise CamberError(f"maalej.sla_3d_spring: J must be 4x4, got {J.shape}")
    xC, yC, zC = C
    xF, yF, zF = F
    xO, yO, zO = O
    d = [F[i] - C[i] for i in range(3)]
    dV_C = [(0, 0, 1), (0, -zC, yC), (zC, 0, -xC), (-yC, xC, 0)]   # bounce, roll, pitch, yaw

    b = sp.zeros(3, 4)
    for m in range(4):
        dx, dy, ds, dp = (J[u, m] for u in range(4))
        b[0, m] = dx - ds * (yF - yO) - dV_C[m][0]                       # (3.63)
        b[1, m] = dy + ds * (xF - xO) - dp * (zF - zO) - dV_C[m][1]
        b[2, m] = dp * (yF - yO) - dV_C[m][2]

    a = sp.zeros(3, 4)
    if method == "closed_form":
        d2 = d[0] ** 2 + d[1] ** 2 + d[2] ** 2
        for m in range(4):
            bm = b[:, m]
            a[0, m] = (d[1] * bm[2] - d[2] * bm[1]) / d2
            a[1, m] = (d[2] * bm[0] - d[0] * bm[2]) / d2
            a[2, m] = (d[0] * bm[1] - d[1] * bm[0]) / d2
    elif method == "cramer":
        if eliminate == "auto":
            if all(di.is_number for di in d):
                k = max(range(3), key=lambda i: abs(float(d[i])))
            else:
                k = 1
        elif eliminate in _AXES:
            k = _AXES[eliminate]
        else:
            raise CamberError(f"maalej.sla_3d_spring: eliminate must be 'auto', 'x', 'y' or 'z', "
                              f"got {eliminate!r}")
        i, j = [c for c in range(3) if c != k]
        ai, aj = sp.Dummy("ai"), sp.Dummy("aj")
        for m in range(4):
            av = [None, None, None]
            av[i], av[j] = ai, aj
            av[k] = -(d[i] * ai + d[j] * aj) / d[k]                          # (3.64)
            cross = (av[1] * d[2] - av[2] * d[1],                             # a x d, (3.62)
                     av[2] * d[0] - av[0] * d[2],
                     av[0] * d[1] - av[1] * d[0])
            # the two rows that contain a_k (row k does not); their determinant is |d|^2
            eqs = [sp.expand(cross[r] - b[r, m]) for r in (i, j)]
            M, rhs = sp.linear_eq_to_matrix(eqs, [ai, aj])
            den = _det(M)
            sol_i = _det(sp.Matrix([[rhs[0], M[0, 1]], [rhs[1], M[1, 1]]])) / den
            sol_j = _det(sp.Matrix([[M[0, 0], rhs[0]], [M[1, 0], rhs[1]]])) / den
            a[i, m], a[j, m] = sol_i, sol_j
            a[k, m] = av[k].subs({ai: sol_i, aj: sol_j})
    else:
        raise CamberError(f"maalej.sla_3d_spring: method must be 'closed_form' or 'cramer', "
                          f"got {method!r}")

    ls, ms, ns = _dir3(Qp, H)                                                # (H - Q)/L_s
    xH, yH, zH = H
    xQ, yQ, zQ = Qp
    kx = (yH - yC) * ns - (zH - zC) * ms
    ky = (zH - zC) * ls - (xH - xC) * ns
    kz = (xH - xC) * ms - (yH - yC) * ls
    e = [sp.Integer(0),                                                      # (3.66)
         -(zC - zQ) * ms + (yC - yQ) * ns,                                   # (3.67)
         (zC - zQ) * ls - (xC - xQ) * ns,                                    # (3.68)
         -(yC - yQ) * ls + (xC - xQ) * ms]                                   # (3.69)
    dL = sp.Matrix([[kx * a[0, m] + ky * a[1, m] + kz * a[2, m] + e[m] for m in range(4)]])
    return {"dL": dL, "dL_dz": dL[0], "dL_droll": dL[1], "dL_dpitch": dL[2], "dL_dyaw": dL[3],
            "a": a, "b": b}


# -- discrete node updates (section 3.3.1 end, Eq. 3.53, spring nodes) -------------------------
def node_updates_2d(A: Point, B: Point, C: Point, D: Point, O: Point, dz: Scalar, droll: Scalar,
                    *, E: Point | None = None, F: Point | None = None,
                    derivatives: Mapping[str, Scalar] | None = None) -> dict[str, tuple]:
    """First-order node increments of the 2-D SLA for body increments (dz, droll).

    Maalej applies these once per time step, with the geometry frozen within the step. The
    derivatives are then re-evaluated at the new node positions. The increments are:

    * body nodes K = A, D, F: ``dy_K = -z_K droll`` and ``dz_K = dz + y_K droll``;
    * contact point: ``dy_O' = (dy/dz) dz + (dy/dphi) droll``, and its dz is zero;
    * knuckle nodes P = B, C, with ``dphi_i = (dphi_i/dz) dz + (dphi_i/dphi) droll``:
      ``dy_P = dy_O' - (z_P - z_O') dphi_i`` and ``dz_P = (y_P - y_O') dphi_i``;
    * spring point E on CD, with ``da = (da/dz) dz + (da/dphi) droll`` in the k forms:
      ``dy_E = dy_D - (z_E - z_D) da`` and ``dz_E = dz_D + (y_E - y_D) da``.

    Parameters
    ----------
    A, B, C, D, O : sequence of 2 scalars
        As in :func:`sla_2d_vectorial`.
    dz, droll : scalar
        Bounce increment [length] and roll increment [rad].
    E, F : sequence of 2 scalars, optional
        Spring end on link CD and spring end on the body. Their increments are included when
        given.
    derivatives : mapping, optional
        Knuckle derivatives as from :func:`sla_2d_vectorial`, which computes them when omitted.

    Returns
    -------
    dict
        ``{name: (dy, dz)}`` for ``"A"``, ``"B"``, ``"C"``, ``"D"``, ``"O"`` and, when given,
        ``"E"`` and ``"F"``. Also ``"camber"``, the camber increment dphi_i (a scalar).
    """
    A, B, C, D, O = _points2(A, B, C, D, O)
    dz, droll = sp.sympify(dz), sp.sympify(droll)
    d = dict(derivatives) if derivatives is not None else sla_2d_vectorial(A, B, C, D, O)

    def body(K):
        return (-K[1] * droll, dz + K[0] * droll)

    dyO = d["dy_dz"] * dz + d["dy_droll"] * droll
    dphi_i = d["dcamber_dz"] * dz + d["dcamber_droll"] * droll

    def knuckle(P):
        return (dyO - (P[1] - O[1]) * dphi_i, (P[0] - O[0]) * dphi_i)

    out = {"A": body(A), "D": body(D), "B": knuckle(B), "C": knuckle(C),
           "O": (dyO, sp.Integer(0)), "camber": dphi_i}
    if F is not None:
        out["F"] = body(_pt(F, 2, "F"))
    if E is not None:
        E = _pt(E, 2, "E")
        rates = _link_cd_rates(C, D, O, d)
        da = rates["da_dz_k"] * dz + rates["da_droll_k"] * droll
        dD = out["D"]
        out["E"] = (dD[0] - (E[1] - D[1]) * da, dD[1] + (E[0] - D[0]) * da)
    return out


def node_updates_3d(body_nodes: Mapping[str, Point], knuckle_nodes: Mapping[str, Point],
                    O: Point, J: sp.Matrix, increments: Sequence[Scalar], *,
                    spring: tuple[Point, Point, sp.Matrix] | None = None) -> dict[str, tuple]:
    """First-order node increments of the 3-D SLA for body-mode increments (Eq. 3.53).

    The increments are:

    * body nodes k: ``dx_k = z_k dtheta - y_k dpsi``, ``dy_k = -z_k dphi + x_k dpsi`` and
      ``dz_k = dz + y_k dphi - x_k dtheta``;
    * knuckle state: ``(dx_i, dy_i, ddelta_i, dphi_i) = J @ (dz, dphi, dtheta, dpsi)``;
    * knuckle nodes j: ``dx_j = dx_i - (y_j - y_O') ddelta_i``,
      ``dy_j = dy_i + (x_j - x_O') ddelta_i - (z_j - z_O') dphi_i`` and
      ``dz_j = (y_j - y_O') dphi_i``;
    * spring node H on link CF (section 3.3.2 end): ``dH = dC + da x (H - C)`` with
      ``da = a @ increments``.

    Parameters
    ----------
    body_nodes : mapping of name to sequence of 3 scalars
        Nodes fixed to the body, e.g. ``{"A": A, "B": B, "C": C, "D": D, "Q": Qp}``.
    knuckle_nodes : mapping of name to sequence of 3 scalars
        Nodes fixed to the knuckle, e.g. ``{"E": E, "F": F, "G": G}``.
    O : sequence of 3 scalars
        Contact point O'.
    J : sympy.Matrix
        4x4 knuckle derivatives from :func:`sla_3d_derivatives`.
    increments : sequence of 4 scalars
        (dz, dphi, dtheta, dpsi): bounce [length], then roll, pitch and yaw [rad].
    spring : tuple (C, H, a), optional
        The inboard end C of link CF, the spring node H on it, and the 3x4 link-rate matrix
        ``a`` from :func:`sla_3d_spring`. When given, ``"H"`` is added to the result.

    Returns
    -------
    dict
        ``{name: (dx, dy, dz)}`` for every node given, plus ``"O"`` = (dx_i, dy_i, 0). Also
        ``"knuckle"``, the 4-tuple (dx_i, dy_i, ddelta_i, dphi_i).
    """
    if len(increments) != 4:
        raise CamberError(f"maalej.node_updates_3d: increments must be (dz, droll, dpitch, dyaw), "
                          f"got {len(increments)} values")
    dz, dphi, dth, dpsi = (sp.sympify(v) for v in increments)
    O = _pt(O, 3, "O")
    J = sp.Matrix(J)
    dm = sp.Matrix([dz, dphi, dth, dpsi])
    dxi, dyi, ddel, dphii = tuple(J * dm)

    def body(K):
        x, y, z = K
        return (z * dth - y * dpsi, -z * dphi + x * dpsi, dz + y * dphi - x * dth)

    out: dict[str, tuple] = {}
    for name, K in body_nodes.items():
        out[name] = body(_pt(K, 3, name))
    for name, P in knuckle_nodes.items():
        x, y, z = _pt(P, 3, name)
        out[name] = (dxi - (y - O[1]) * ddel,
                     dyi + (x - O[0]) * ddel - (z - O[2]) * dphii,
                     (y - O[1]) * dphii)
    out["O"] = (dxi, dyi, sp.Integer(0))
    out["knuckle"] = (dxi, dyi, ddel, dphii)
    if spring is not None:
        C, H, a = spring
        C, H, a = _pt(C, 3, "C"), _pt(H, 3, "H"), sp.Matrix(a)
        dC = body(C)
        dax, day, daz = tuple(a * dm)
        r = [H[i] - C[i] for i in range(3)]
        out["H"] = (dC[0] + r[2] * day - r[1] * daz,
                    dC[1] + r[0] * daz - r[2] * dax,
                    dC[2] + r[1] * dax - r[0] * day)
    return out
