"""Closed kinematic loops (Euler-parameter bodies, joints) and the regressor form K phi = B' tau.

Every check compares camber against an independent path:
* four-bar positions against Freudenstein's equation and its closed-form root;
* slider-crank positions against the closed-form slider travel;
* B(q) against C_q B = 0 and against finite differences of Newton-solved positions;
* accelerations against second differences of solved positions;
* the body regressor Y phi against Newton-Euler summed over point masses whose positions come from
  Rodrigues' rotation formula and exact SymPy time derivatives (no Euler parameters, no G_bar);
* the closed-loop K theta against the four-bar's generalised force written by hand with the
  principle of virtual work in the crank angle (planar angles from the closed-form loop solution).
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from camber.symbolic.errors import CamberError
from camber.symbolic.mechanics.constraints import (GROUND, ClosedLoopSystem, EulerBody, Revolute, Spherical,
                                                   Translational, Universal)
from camber.symbolic.mechanics.regressor import RegressorForm, SpringDamper, TorsionSpringDamper, body_regressor
from camber.symbolic.mechanics.kinematics import dot

# --- four-bar geometry (Grashof crank-rocker: s + l = 1.2 <= p + q = 1.4) -----------------------------
A_LEN, B_LEN, C_LEN, D_LEN = 0.3, 0.9, 0.6, 0.8      # crank, coupler, rocker, ground [m]
TH2_0 = np.radians(60.0)                             # crank angle at assembly
Z = np.array([0.0, 0.0, 1.0])
O2, O4 = np.zeros(3), np.array([D_LEN, 0.0, 0.0])
K1, K2 = D_LEN / A_LEN, D_LEN / C_LEN
K3 = (A_LEN**2 - B_LEN**2 + C_LEN**2 + D_LEN**2) / (2 * A_LEN * C_LEN)


def freudenstein_roots(th2: float) -> np.ndarray:
    """Both rocker angles theta4 solving K1 cos th4 - K2 cos th2 + K3 = cos(th2 - th4)
    (Freudenstein 1955; half-angle solution as in Norton, Design of Machinery, ch. 4)."""
    A = np.cos(th2) - K1 - K2 * np.cos(th2) + K3
    B = -2 * np.sin(th2)
    C = K1 - (K2 + 1) * np.cos(th2) + K3
    disc = np.sqrt(B**2 - 4 * A * C)
    return np.array([2 * np.arctan2(-B - disc, 2 * A), 2 * np.arctan2(-B + disc, 2 * A)])


def wrap(x):
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi


def crank_tip(th2):
    return np.array([A_LEN * np.cos(th2), A_LEN * np.sin(th2), 0.0])


TH4_0 = freudenstein_roots(TH2_0)[0]                 # the open branch (rocker pin above the ground link)
PA0 = crank_tip(TH2_0)
PB0 = O4 + C_LEN * np.array([np.cos(TH4_0), np.sin(TH4_0), 0.0])
TH3_0 = np.arctan2(*(PB0 - PA0)[[1, 0]])


def _bodies():
    # body frames deliberately off the joints (Adams-style hardpoints), aligned with ground at assembly
    crank = EulerBody("crank", [0.1, 0.05, 0.02])
    coupler = EulerBody("coupler", (PA0 + PB0) / 2 + [0.0, 0.03, 0.01])
    rocker = EulerBody("rocker", O4 + [0.02, 0.1, -0.01])
    return crank, coupler, rocker


@pytest.fixture(scope="module")
def four_bar():
    """Planar 4R loop of spatial revolutes: 21 coordinates, 23 rows, 3 of them redundant."""
    crank, coupler, rocker = _bodies()
    joints = [Revolute(GROUND, crank, O2, Z), Revolute(crank, coupler, PA0, Z),
              Revolute(coupler, rocker, PB0, Z), Revolute(rocker, GROUND, O4, Z)]
    return ClosedLoopSystem([crank, coupler, rocker], joints, name="4R")


@pytest.fixture(scope="module")
def rsur():
    """The same linkage as a spatial R-S-U-R loop (no redundant rows, no coupler spin)."""
    crank, coupler, rocker = _bodies()
    along = (PB0 - PA0) / np.linalg.norm(PB0 - PA0)
    joints = [Revolute(GROUND, crank, O2, Z), Spherical(crank, coupler, PA0),
              Universal(coupler, rocker, PB0, np.cross(Z, along), Z), Revolute(rocker, GROUND, O4, Z)]
    return ClosedLoopSystem([crank, coupler, rocker], joints, name="RSUR")


def rotation_angle(q, system, body_name):
    """Planar rotation [rad] of a body about z from its Euler parameters (2 atan2(beta3, beta0))."""
    i = system.index(f"beta0_{body_name}")
    return 2 * np.arctan2(q[i + 3], q[i])


# --- DOF -------------------------------------------------------------------------------------------
def test_dof_from_jacobian_rank(four_bar, rsur):
    # 4R: Grubler counts 18 - 20 = -2, the rank sees the 3 redundant planar rows -> 1 DOF
    assert four_bar.dof_grubler == -2
    assert four_bar.dof() == 1
    assert (four_bar.n, four_bar.constraints.shape[0]) == (21, 23)
    # RSUR: 18 - 5 - 3 - 4 - 5 = 1, and no redundancy: C_q has full row rank
    assert rsur.dof_grubler == 1 and rsur.dof() == 1
    assert np.linalg.matrix_rank(rsur.jacobian_values(rsur.assembly())) == rsur.constraints.shape[0]
    # away from assembly too
    q = rsur.solve_positions({"beta3_crank": np.sin(0.4)})
    assert rsur.dof(q) == 1


def test_symbolic_jacobian_matches_finite_differences(rsur):
    q0 = rsur.assembly()
    q = rsur.solve_positions({"beta3_crank": np.sin(-0.2)})
    J = np.array(rsur.jacobian.subs(dict(zip(rsur.q, q))), dtype=float)
    assert np.allclose(J, rsur.jacobian_values(q), atol=1e-14)
    h = 1e-6
    fd = np.column_stack([(rsur.constraint_values(q + h * e) - rsur.constraint_values(q - h * e)) / (2 * h)
                          for e in np.eye(rsur.n)])
    assert np.max(np.abs(fd - J)) < 1e-8
    assert np.max(np.abs(rsur.constraint_values(q0))) < 1e-14


# --- positions ------------------------------------------------------------------------------------
@pytest.mark.parametrize("which", ["four_bar", "rsur"])
def test_positions_match_freudenstein(which, request):
    system = request.getfixturevalue(which)
    # beta3_crank = sin(psi/2) fixes the crank for |psi| < 180 deg (at 180 deg d(beta3)/d(psi) = 0)
    guess = system.assembly()
    for th2 in TH2_0 + np.radians(np.r_[np.arange(0.0, 170.0, 20.0), np.arange(-20.0, -170.0, -20.0)]):
        if th2 == TH2_0 - np.radians(20.0):
            guess = system.assembly()
        psi2 = th2 - TH2_0
        q = system.solve_positions({"beta3_crank": np.sin(psi2 / 2)}, guess=guess)
        guess = q
        assert np.max(np.abs(system.constraint_values(q))) < 1e-12
        assert np.isclose(rotation_angle(q, system, "crank"), wrap(psi2), atol=1e-12)
        th4 = TH4_0 + rotation_angle(q, system, "rocker")
        # Freudenstein's equation holds, and th4 is its open-branch root
        assert abs(K1 * np.cos(th4) - K2 * np.cos(th2) + K3 - np.cos(th2 - th4)) < 1e-12
        assert abs(wrap(th4 - freudenstein_roots(th2)[0])) < 1e-10


def test_slider_crank_translational_joint():
    """Offset slider-crank R-R-R-P: slider travel x = a cos th + sqrt(b^2 - (a sin th - e)^2)."""
    a, b, e = 0.1, 0.35, 0.03
    th0 = np.radians(30)
    P1 = np.array([a * np.cos(th0), a * np.sin(th0), 0.0])
    P2 = np.array([P1[0] + np.sqrt(b**2 - (P1[1] - e)**2), e, 0.0])
    crank, rod, slider = EulerBody("crk", [0, 0, 0]), EulerBody("rod", (P1 + P2) / 2), EulerBody("sld", P2)
    x = [1.0, 0.0, 0.0]
    s = ClosedLoopSystem([crank, rod, slider], [Revolute(GROUND, crank, [0, 0, 0], Z), Revolute(crank, rod, P1, Z),
                                                 Revolute(rod, slider, P2, Z), Translational(slider, GROUND, P2, x)])
    assert s.dof() == 1
    guess = s.assembly()
    for th in th0 + np.radians(np.r_[np.arange(0, 170, 30), np.arange(-30, -170, -30)]):
        if th == th0 - np.radians(30):
            guess = s.assembly()
        q = s.solve_positions({"beta3_crk": np.sin((th - th0) / 2)}, guess=guess)
        guess = q
        assert np.max(np.abs(s.constraint_values(q))) < 1e-12
        x_closed = a * np.cos(th) + np.sqrt(b**2 - (a * np.sin(th) - e)**2)
        assert abs(q[s.index("x_sld")] - x_closed) < 1e-12
        assert abs(q[s.index("y_sld")] - e) < 1e-12
        # the slider does not rotate
        assert np.allclose(q[s.index("beta0_sld"):s.index("beta0_sld") + 4], [1, 0, 0, 0], atol=1e-12)
    disp = sp.lambdify([s.q], s.joints[3].displacement())(q)
    assert np.isclose(-disp, q[s.index("x_sld")] - P2[0], atol=1e-12)   # b = GROUND: slide of ground on slider


# --- velocities and accelerations ---------------------------------------------------------------
@pytest.mark.parametrize("which", ["four_bar", "rsur"])
def test_velocity_transformation_against_finite_differences(which, request):
    s = request.getfixturevalue(which)
    b3 = np.sin(0.35)
    q = s.solve_positions({"beta3_crank": b3}, tol=1e-15)
    B = s.velocity_transformation(q, ["beta3_crank"])
    assert np.max(np.abs(s.jacobian_values(q) @ B)) < 1e-12
    h = 1e-5
    qp = s.solve_positions({"beta3_crank": b3 + h}, guess=q, tol=1e-15)
    qm = s.solve_positions({"beta3_crank": b3 - h}, guess=q, tol=1e-15)
    assert np.max(np.abs((qp - qm) / (2 * h) - B[:, 0])) < 1e-8
    # stacked evaluation agrees with the single one
    Bs = s.velocity_transformation(np.stack([q, s.assembly()]), ["beta3_crank"])
    assert np.allclose(Bs[0], B, atol=1e-14)


@pytest.mark.parametrize("which", ["four_bar", "rsur"])
def test_accelerations_against_finite_differences(which, request):
    s = request.getfixturevalue(which)
    b0, v, acc = np.sin(-0.25), 0.8, -1.7            # beta3_crank(t) = b0 + v t + acc t^2 / 2
    traj = lambda t: b0 + v * t + acc * t**2 / 2
    q = s.solve_positions({"beta3_crank": b0}, tol=1e-15)
    qd = s.velocities(q, {"beta3_crank": v})
    qdd = s.accelerations(q, qd, {"beta3_crank": acc})
    h = 1e-4
    qp = s.solve_positions({"beta3_crank": traj(h)}, guess=q, tol=1e-15)
    qm = s.solve_positions({"beta3_crank": traj(-h)}, guess=q, tol=1e-15)
    assert np.max(np.abs((qp - qm) / (2 * h) - qd)) < 1e-7
    assert np.max(np.abs((qp - 2 * q + qm) / h**2 - qdd)) < 1e-5
    # the acceleration equation itself
    J = s.jacobian_values(q)
    assert np.max(np.abs(J @ qdd - s.gamma_values(q, qd))) < 1e-12


@pytest.mark.parametrize("which", ["four_bar", "rsur"])
def test_batched_kinematics_agree_with_single_samples(which, request):
    """Stacked positions / velocities / accelerations (replayed sparse LU) against one-by-one dense solves."""
    s = request.getfixturevalue(which)
    psi = np.linspace(-1.2, 1.4, 7)
    b3, b3d, b3dd = np.sin(psi / 2), 0.5 + psi, 2.0 - psi**2
    Q = s.solve_positions({"beta3_crank": b3}, tol=1e-14)
    QD = s.velocities(Q, {"beta3_crank": b3d})
    QDD = s.accelerations(Q, QD, {"beta3_crank": b3dd})
    assert Q.shape == QD.shape == QDD.shape == (7, s.n)
    for i in range(7):
        q = s.solve_positions({"beta3_crank": b3[i]}, guess=Q[i - 1] if i else None, tol=1e-14)
        assert np.max(np.abs(Q[i] - q)) < 1e-12
        assert np.max(np.abs(QD[i] - s.velocities(q, {"beta3_crank": b3d[i]}))) < 1e-12
        assert np.max(np.abs(QDD[i] - s.accelerations(q, QD[i], {"beta3_crank": b3dd[i]}))) < 1e-10
    # the replayed LU alone (no dense fallback) solves C_d x = -C_i on every sample
    ind = [s.index("beta3_crank")]
    dep = np.setdiff1d(np.arange(s.n), ind)
    J = s.jacobian_values(Q)
    lu = s._static_lu(tuple(ind), J[0][:, dep], ["beta3_crank"])
    x = lu.solve(J[:, :, dep], -J[:, :, ind])
    assert np.max(np.abs(np.einsum("nij,njk->nik", J[:, :, dep], x) + J[:, :, ind])) < 1e-12


def test_seed004_scale_system():
    """22 bodies / 154 coordinates as in seed 004 Table 1 (7 R-S-U-R loops and a wheel on a revolute):
    DOF 8 from the rank of C_q, equal to the Grubler count; the stacked B satisfies C_q B = 0."""
    bodies, joints = [], []
    along = (PB0 - PA0) / np.linalg.norm(PB0 - PA0)
    for k in range(7):
        off = np.array([0.0, 0.0, 0.5 * k])
        cr = EulerBody(f"crank{k}", [0.1, 0.05, 0.02] + off)
        co = EulerBody(f"coupler{k}", (PA0 + PB0) / 2 + off)
        ro = EulerBody(f"rocker{k}", O4 + [0.02, 0.1, 0.0] + off, orientation=[np.cos(0.1), 0, np.sin(0.1), 0])
        joints += [Revolute(GROUND, cr, O2 + off, Z), Spherical(cr, co, PA0 + off),
                   Universal(co, ro, PB0 + off, np.cross(Z, along), Z), Revolute(ro, GROUND, O4 + off, Z)]
        bodies += [cr, co, ro]
    wheel = EulerBody("wheel", [0.0, 1.0, 0.0])
    bodies.append(wheel)
    joints.append(Revolute(GROUND, wheel, [0.0, 1.0, 0.0], [0.0, 1.0, 0.0]))
    s = ClosedLoopSystem(bodies, joints, name="scale")
    assert (s.n, s.constraints.shape[0]) == (154, 146)
    assert s.dof() == s.dof_grubler == 8
    ind = [f"beta3_crank{k}" for k in range(7)] + ["beta2_wheel"]
    Q = s.solve_positions({n: np.linspace(-0.3, 0.3, 5) * (1 + 0.1 * i) for i, n in enumerate(ind)})
    assert np.max(np.abs(s.constraint_values(Q))) < 1e-12
    B = s.velocity_transformation(Q, ind)
    assert np.max(np.abs(s.jacobian_values(Q) @ B)) < 1e-12
    # the rocker of loop 3 follows Freudenstein; its frame was tilted at assembly, so take the rotation
    # relative to assembly, R(beta) R(beta_0)', from the textbook quaternion matrix
    def quat_matrix(b):
        b0, b1, b2, b3 = b
        return np.array([[1 - 2 * (b2**2 + b3**2), 2 * (b1 * b2 - b0 * b3), 2 * (b1 * b3 + b0 * b2)],
                         [2 * (b1 * b2 + b0 * b3), 1 - 2 * (b1**2 + b3**2), 2 * (b2 * b3 - b0 * b1)],
                         [2 * (b1 * b3 - b0 * b2), 2 * (b2 * b3 + b0 * b1), 1 - 2 * (b1**2 + b2**2)]])
    i0, ic = s.index("beta0_rocker3"), s.index("beta0_crank3")
    R0 = quat_matrix(bodies[3 * 3 + 2].beta0_value)
    for qj in Q:
        Rrel = quat_matrix(qj[i0:i0 + 4]) @ R0.T
        assert np.allclose(Rrel[2], [0, 0, 1], atol=1e-12)            # a rotation about z only
        th4 = TH4_0 + np.arctan2(Rrel[1, 0], Rrel[0, 0])
        th2 = TH2_0 + 2 * np.arctan2(qj[ic + 3], qj[ic])
        assert abs(wrap(th4 - freudenstein_roots(th2)[0])) < 1e-10


# --- body regressor vs point masses ---------------------------------------------------------------
def test_body_regressor_against_point_masses():
    """Y(q, q', q'') phi vs sum over particles of m_k (p_k'' - g) and (p_k - r) x m_k (p_k'' - g).

    The particle positions use Rodrigues' formula of an axis-angle motion, differentiated exactly in t;
    phi is formed from the particles (products of inertia as tensor entries, I_xy = -sum m x y).
    """
    rng = np.random.default_rng(4)
    t = sp.Symbol("t", real=True)
    body = EulerBody("free", [0.0, 0.0, 0.0])
    g = np.array([0.3, -0.2, -9.81])          # tilted on purpose, to exercise every component
    r_t = sp.Matrix([0.3 * sp.sin(1.3 * t), -0.2 * t**2, 0.1 * sp.cos(2.1 * t) + t])
    az, el = 0.7 * t + 0.2, 0.4 * t + 0.9                 # unit axis on the sphere
    n_t = sp.Matrix([sp.cos(az) * sp.sin(el), sp.sin(az) * sp.sin(el), sp.cos(el)])
    phi_t = 1.1 * sp.sin(0.9 * t) + 0.4 * t
    nx = sp.Matrix([[0, -n_t[2], n_t[1]], [n_t[2], 0, -n_t[0]], [-n_t[1], n_t[0], 0]])
    R_t = sp.cos(phi_t) * sp.eye(3) + sp.sin(phi_t) * nx + (1 - sp.cos(phi_t)) * n_t * n_t.T   # Rodrigues
    beta_t = sp.Matrix([sp.cos(phi_t / 2), *(sp.sin(phi_t / 2) * n_t)])
    masses = rng.uniform(0.5, 3.0, 5)
    points = rng.uniform(-0.4, 0.4, (5, 3))
    m = masses.sum()
    mu = masses @ points
    I = sum(mk * (pk @ pk * np.eye(3) - np.outer(pk, pk)) for mk, pk in zip(masses, points))
    phi = np.r_[m, mu, I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2]]
    assert I[0, 1] == pytest.approx(-np.sum(masses * points[:, 0] * points[:, 1]))

    Y = body_regressor(body, gravity=g)
    coords = list(body.r) + list(body.beta)
    q_t = list(r_t) + list(beta_t)
    Y_fn = sp.lambdify([coords, [dot(c) for c in coords], [dot(dot(c)) for c in coords]], Y, "numpy")
    qs = sp.lambdify(t, [q_t, [sp.diff(x, t) for x in q_t], [sp.diff(x, t, 2) for x in q_t]], "numpy")
    R_fn = sp.lambdify(t, R_t, "numpy")
    rR_dd = sp.lambdify(t, [sp.diff(r_t, t, 2), sp.diff(R_t, t, 2)], "numpy", cse=True)
    for tv in (0.0, 0.37, 1.9):
        q, qd, qdd = qs(tv)
        R = np.array(R_fn(tv), dtype=float)
        # the Euler parameters of the axis-angle motion reproduce Rodrigues' matrix
        A = np.array(body.rotation.subs(dict(zip(body.beta, q[3:]))), dtype=float)
        assert np.allclose(A, R, atol=1e-13)
        r_dd, R_dd = (np.array(x, dtype=float) for x in rR_dd(tv))
        F = np.zeros(3)
        N = np.zeros(3)
        for mk, pk in zip(masses, points):
            f_k = mk * (r_dd.ravel() + R_dd @ pk - g)           # p_k'' = r'' + R'' s_k
            F += f_k
            N += np.cross(R @ pk, f_k)
        expected = np.r_[R.T @ F, R.T @ N]       # body axes, moment about the body origin
        got = np.array(Y_fn(q, qd, qdd), dtype=float) @ phi
        assert np.max(np.abs(got - expected)) < 1e-10 * max(1.0, np.max(np.abs(expected)))


# --- closed-loop regressor vs virtual work by hand -------------------------------------------------
def _hand_four_bar(bodies, phis, spring_pts, torsion_k_c, spring_k_c, force_pt, force, g2):
    """Generalised force in the crank angle theta2, by virtual work, as numeric functions of
    (th2, th4, th2', th2'') with th4 the Freudenstein root.  Planar: body i rotates by
    psi_i = theta_i - theta_i0 about z.  d(th4)/d(th2) by implicit differentiation of Freudenstein's
    equation F(th2, th4) = 0, so the expressions stay small."""
    th, t4 = sp.symbols("th t4", real=True)
    thd, thdd = sp.symbols("thd thdd", real=True)
    F = K1 * sp.cos(t4) - K2 * sp.cos(th) + K3 - sp.cos(th - t4)
    t4p = -F.diff(th) / F.diff(t4)

    def D(e):                       # total derivative d/d(th2) along the loop
        return e.diff(th) + e.diff(t4) * t4p

    PA = sp.Matrix([A_LEN * sp.cos(th), A_LEN * sp.sin(th)])
    PB = sp.Matrix([D_LEN + C_LEN * sp.cos(t4), C_LEN * sp.sin(t4)])
    th3 = sp.atan2(PB[1] - PA[1], PB[0] - PA[0])
    psis = [th - TH2_0, th3 - TH3_0, t4 - TH4_0]
    pivots = [(sp.Matrix([0, 0]), O2[:2]), (PA, PA0[:2]), (sp.Matrix(O4[:2]), O4[:2])]

    def rot(p):
        return sp.Matrix([[sp.cos(p), -sp.sin(p)], [sp.sin(p), sp.cos(p)]])

    def body_point(i, P0):          # a point fixed in body i, given at assembly (planar part)
        piv, piv0 = pivots[i]
        return piv + rot(psis[i]) * sp.Matrix(np.asarray(P0[:2]) - piv0)

    def vel(e):
        return D(e) * thd

    def acc(e):
        De = D(e)
        return D(De) * thd**2 + De * thdd

    gv = sp.Matrix(g2)
    Q = sp.S.Zero
    for i, (body, phi) in enumerate(zip(bodies, phis)):
        m, mu, Izz = phi[0], np.asarray(phi[1:3]), phi[9]
        u = mu / m
        rC = body_point(i, body.origin0[:2] + u)              # mass centre (body axes = global at assembly)
        I_C = Izz - m * (u @ u)                                # parallel axes to the mass centre
        Q += m * ((rC.applyfunc(acc) - gv).T * rC.applyfunc(D))[0] + I_C * acc(psis[i]) * D(psis[i])
    # point-to-point spring-damper from ground to the rocker
    (pg, pr), (k, c) = spring_pts, spring_k_c
    dvec = body_point(2, pr) - sp.Matrix(pg[:2])
    ell = sp.sqrt((dvec.T * dvec)[0])
    l0 = np.linalg.norm(pr - pg)
    Q += (k * (ell - l0) + c * vel(ell)) * D(ell)
    # torsion bar at the rocker-ground revolute (a = rocker, b = ground): rotation of ground rel. rocker
    kt, ct = torsion_k_c
    rel = -psis[2]
    Q += (kt * rel + ct * vel(rel)) * D(rel)
    # an applied force at a point of the coupler (its virtual work, separately)
    Pf = body_point(1, force_pt)
    Qf = (sp.Matrix(force[:2]).T * Pf.applyfunc(D))[0]
    return (sp.lambdify([th, t4, thd, thdd], Q, "numpy", cse=True),
            sp.lambdify([th, t4], Qf, "numpy", cse=True))


@pytest.mark.parametrize("which", ["four_bar", "rsur"])
def test_regressor_against_virtual_work(which, request):
    s = request.getfixturevalue(which)
    crank, coupler, rocker = s.bodies
    rng = np.random.default_rng(14)
    # the linkage lies in the x-y plane; gravity along -y (on a vertical wall) so that it does work
    g = np.array([0.0, -9.81, 0.0])
    spring_pts = (np.array([0.5, 0.7, 0.0]), PB0 + [0.05, -0.1, 0.0])
    elements = [SpringDamper(GROUND, rocker, *spring_pts, name="strut"),
                TorsionSpringDamper(s.joints[3], name="bar")]
    rf = RegressorForm(s, ["beta3_crank"], elements, gravity=g)
    assert len(rf.parameters) == 3 * 10 + 4
    phis = []
    for _ in s.bodies:
        m = rng.uniform(1, 4)
        I_full = rng.uniform(-0.02, 0.02, (3, 3))
        I_full = I_full @ I_full.T + 0.05 * np.eye(3)
        phis.append(np.r_[m, m * rng.uniform(-0.1, 0.1, 3), I_full[0, 0], I_full[0, 1], I_full[0, 2],
                          I_full[1, 1], I_full[1, 2], I_full[2, 2]])
    k, c, kt, ct = 2.0e4, 350.0, 120.0, 4.5
    theta = np.r_[np.concatenate(phis), k, c, kt, ct]
    named = dict(zip([p.name for p in rf.parameters], theta))
    assert np.array_equal(rf.parameter_vector(named), theta)
    force_pt, force = PA0 + [0.1, 0.05, 0.0], np.array([30.0, -45.0, 0.0])
    Q_fn, Qf_fn = _hand_four_bar(s.bodies, phis, spring_pts, (kt, ct), (k, c), force_pt, force, g[:2])

    samples = [(0.3, 1.5, -4.0), (-0.7, -2.2, 3.0), (1.9, 0.4, 10.0), (0.0, 3.0, 0.0)]
    qs, qds, qdds, expected, expected_f = [], [], [], [], []
    guess = s.assembly()
    for psi, w, al in samples:
        th2 = TH2_0 + psi
        # beta3 = sin(psi/2): rates by the chain rule
        b3, b3d = np.sin(psi / 2), np.cos(psi / 2) / 2 * w
        b3dd = np.cos(psi / 2) / 2 * al - np.sin(psi / 2) / 4 * w**2
        q = s.solve_positions({"beta3_crank": b3}, guess=guess)
        qd = s.velocities(q, {"beta3_crank": b3d})
        qdd = s.accelerations(q, qd, {"beta3_crank": b3dd})
        dth_db3 = 2 / np.cos(psi / 2)                   # Q_beta3 = Q_theta2 d(theta2)/d(beta3)
        qs.append(q), qds.append(qd), qdds.append(qdd)
        th4 = freudenstein_roots(th2)[0]
        expected.append(Q_fn(th2, th4, w, al) * dth_db3)
        expected_f.append(Qf_fn(th2, th4) * dth_db3)
    K = rf.evaluate(np.array(qs), np.array(qds), np.array(qdds))
    assert K.shape == (len(samples), 1, len(theta))
    got = K[:, 0, :] @ theta
    scale = np.max(np.abs(expected))
    assert np.max(np.abs(got - np.array(expected))) < 1e-10 * scale
    # single-sample evaluation and the stacked form agree with the batch
    assert np.allclose(rf.evaluate(qs[1], qds[1], qdds[1]), K[1], rtol=1e-13, atol=1e-12)
    assert rf.stack(np.array(qs), np.array(qds), np.array(qdds)).shape == (len(samples), len(theta))
    # applied force through B' J_P' F against its virtual work
    Qf = rf.generalized_force(np.array(qs), coupler, force_pt, force)[:, 0]
    assert np.max(np.abs(Qf - np.array(expected_f))) < 1e-10 * np.max(np.abs(expected_f))
    # the out-of-plane parameters (m uz, Ixz, Iyz) and Ixx, Iyy do not enter planar motion: null columns
    null = [10 * i + j for i in range(3) for j in (3, 4, 6, 7, 8)]
    assert np.max(np.abs(K[:, 0, null])) < 1e-9 * np.max(np.abs(K))


# --- spatial loop: regressor vs Lagrange's equations (digest eq. 1) on point masses ----------------------
def _quat_matrix_sym(b):
    """Textbook unit-quaternion rotation matrix (not camber's Shabana form)."""
    b0, b1, b2, b3 = b
    return sp.Matrix([[1 - 2 * (b2**2 + b3**2), 2 * (b1 * b2 - b0 * b3), 2 * (b1 * b3 + b0 * b2)],
                      [2 * (b1 * b2 + b0 * b3), 1 - 2 * (b1**2 + b3**2), 2 * (b2 * b3 - b0 * b1)],
                      [2 * (b1 * b3 - b0 * b2), 2 * (b2 * b3 + b0 * b1), 1 - 2 * (b1**2 + b2**2)]])


@pytest.fixture(scope="module")
def spatial_loop():
    """A spatial R-S-U-R loop (rocker axis tilted out of the crank's plane) with a pendulum hinged on the
    coupler about a skew axis: 4 bodies, 2 DOF, motion genuinely three-dimensional."""
    O4s = np.array([0.8, 0.1, 0.15])
    axis_r = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
    PBs = O4s + 0.6 * np.cross(axis_r, [0.0, 1.0, 0.0]) / np.linalg.norm(np.cross(axis_r, [0.0, 1.0, 0.0]))
    PBs = PBs + [0.0, 0.55, 0.0]
    along = (PBs - PA0) / np.linalg.norm(PBs - PA0)
    ua = np.cross(axis_r, along)
    ua /= np.linalg.norm(ua)
    crank = EulerBody("crank", [0.05, 0.1, -0.02])
    coupler = EulerBody("coupler", (PA0 + PBs) / 2 + [0.02, -0.03, 0.04],
                        orientation=[np.cos(0.2), np.sin(0.2) * 0.6, 0.0, np.sin(0.2) * 0.8])
    rocker = EulerBody("rocker", O4s + [0.03, 0.2, 0.0])
    hinge = (PA0 + PBs) / 2
    pend = EulerBody("pend", hinge + [0.05, -0.02, -0.25])
    joints = [Revolute(GROUND, crank, O2, Z), Spherical(crank, coupler, PA0),
              Universal(coupler, rocker, PBs, ua, axis_r), Revolute(rocker, GROUND, O4s, axis_r),
              Revolute(coupler, pend, hinge, [0.2, 1.0, 0.3])]
    return ClosedLoopSystem([crank, coupler, rocker, pend], joints, name="spatial")


def test_spatial_regressor_against_lagrange(spatial_loop):
    s = spatial_loop
    assert s.dof() == s.dof_grubler == 2
    ind = ["beta3_crank", "x_pend"]
    rng = np.random.default_rng(7)
    g = np.array([0.4, 0.3, -9.81])
    spring_pts = (np.array([0.4, -0.3, 0.5]), s.joints[4].point + [0.0, 0.05, -0.3])   # ground -> pendulum
    k, c = 1.5e3, 40.0
    rf = RegressorForm(s, ind, [SpringDamper(GROUND, s.bodies[3], *spring_pts, name="sd")], gravity=g)
    # point masses per body -> phi (tensor-entry products of inertia) and the Lagrangian
    # digest eq. (1) without the multipliers, body by body (T and V are sums over bodies), with
    # T = 1/2 q'^T M(q) q', M = sum_k m_k P_k^T P_k, P_k = d(position of mass k)/dq:
    # E = M q'' + (dM/dt) q' - 1/2 [q'^T dM/dq_i q']_i + dV/dq + dD/dq'
    E, theta = [], []
    pend = s.bodies[3]
    for b in s.bodies:
        masses, pts = rng.uniform(0.5, 2.0, 4), rng.uniform(-0.3, 0.3, (4, 3))
        I = sum(mk * (pk @ pk * np.eye(3) - np.outer(pk, pk)) for mk, pk in zip(masses, pts))
        theta += [masses.sum(), *(masses @ pts), I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2]]
        R = _quat_matrix_sym(list(b.beta))
        coords = list(b.coordinates)
        qv = sp.Matrix(coords)
        qdv = sp.Matrix([dot(x) for x in coords])
        qddv = qdv.applyfunc(dot)
        M, V = sp.zeros(7, 7), sp.S.Zero
        for mk, pk in zip(masses, pts):
            p = b.r + R * sp.Matrix(pk)
            P = p.jacobian(coords)
            M += mk * P.T * P
            V -= mk * (sp.Matrix(g).T * p)[0]
        M = M.applyfunc(sp.expand)
        dM = [M.diff(x) for x in coords]
        Mdot = sum((dM[j] * qdv[j] for j in range(7)), sp.zeros(7, 7))
        Eb = M * qddv + Mdot * qdv - sp.Matrix([(qdv.T * dM[i] * qdv)[0] / 2 for i in range(7)])
        Eb += sp.Matrix([V]).jacobian(qv).T
        if b is pend:
            # the spring-damper by hand: the pendulum point via the textbook matrix, free length at assembly
            Pp = b.r + R * sp.Matrix(spring_pts[1] - b.origin0)
            dvec = Pp - sp.Matrix(spring_pts[0])
            ell = sp.sqrt((dvec.T * dvec)[0])
            grad = sp.Matrix([ell]).jacobian(qv)
            Eb += (k * (ell - np.linalg.norm(spring_pts[1] - spring_pts[0])) + c * (grad * qdv)[0]) * grad.T
        E += list(Eb)
    theta = np.r_[theta, k, c]
    q_sym, qd_sym = s.q, s.qdot
    E_fn = sp.lambdify([q_sym, qd_sym, [dot(x) for x in qd_sym]], E, "numpy", cse=True)

    x0 = s.assembly()[s.index("x_pend")]
    Q = s.solve_positions({"beta3_crank": [0.0, 0.08, -0.1, 0.15], "x_pend": x0 + np.array([0.0, 0.03, -0.05, 0.06])})
    assert np.max(np.abs(s.constraint_values(Q))) < 1e-12
    QD = s.velocities(Q, {"beta3_crank": [0.5, -1.2, 0.9, 2.0], "x_pend": [-0.4, 0.7, 0.2, -1.1]})
    QDD = s.accelerations(Q, QD, {"beta3_crank": [1.0, -3.0, 4.0, 0.5], "x_pend": [2.0, 0.3, -5.0, 1.5]})
    K = rf.evaluate(Q, QD, QDD)
    B = s.velocity_transformation(Q, ind)
    for i in range(len(Q)):
        expected = B[i].T @ np.array(E_fn(Q[i], QD[i], QDD[i]), dtype=float)
        got = K[i] @ theta
        assert np.max(np.abs(got - expected)) < 1e-10 * max(1.0, np.max(np.abs(expected)))
    # spatial motion: every inertial parameter of the coupler and the pendulum enters (no null column),
    # while the crank, turning about a fixed axis, shows only m, m ux, m uy and Izz
    assert np.min(np.abs(K[:, :, np.r_[10:20, 30:40]]).max(axis=(0, 1))) > 1e-3
    assert np.max(np.abs(K[:, :, [3, 4, 5, 6, 7, 8]])) < 1e-9 * np.max(np.abs(K))


# --- bad input ------------------------------------------------------------------------------------
def test_bad_input_is_one_line_camber_error(four_bar):
    crank, coupler, rocker = _bodies()
    with pytest.raises(CamberError, match="perpendicular"):
        Universal(crank, coupler, PA0, Z, Z)
    with pytest.raises(CamberError, match="both ends"):
        Spherical(crank, crank, PA0)
    with pytest.raises(CamberError, match="not in the body list"):
        ClosedLoopSystem([crank], [Revolute(crank, coupler, PA0, Z)])
    with pytest.raises(CamberError, match="unknown coordinate 'beta3_crnk'"):
        four_bar.solve_positions({"beta3_crnk": 0.1})
    with pytest.raises(CamberError, match="unknown coordinate 'phi_crank'"):
        RegressorForm(four_bar, ["phi_crank"])
    with pytest.raises(CamberError, match="body name"):
        EulerBody("left arm", [0, 0, 0])
    with pytest.raises(CamberError, match="rotation"):
        EulerBody("arm", [0, 0, 0], orientation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(CamberError, match="do not fix"):
        four_bar.solve_positions({"z_crank": 0.02})
    with pytest.raises(CamberError, match="more than the system's 1 degrees of freedom"):
        four_bar.velocity_transformation(four_bar.assembly(), ["beta3_crank", "beta3_rocker"])
    with pytest.raises(CamberError, match="rank-deficient"):
        four_bar.velocity_transformation(four_bar.assembly(), ["z_coupler"])
