"""camber.ocp.identification: base parameters, weighted least squares and excitation (seed 004, section 2.5-2.7).

The system under test is independent of camber: a planar two-link arm in a vertical plane (gravity
-g along the world y axis), derived here with ``sympy.physics.mechanics.LagrangesMethod``.  Link i
has mass m_i, first moments (mx_i, my_i) = m_i c_i in its own frame about its joint, inertia zz_i
about its joint axis, and a viscous joint friction c_i: ten raw parameters

    phi = [m1, mx1, my1, zz1, m2, mx2, my2, zz2, c1, c2].

The joint torques tau = K(q, q', q'') phi are linear in phi; K is the Jacobian of tau with respect to
phi.  Base parameters, by hand (Khalil & Dombre, planar 2R arm): m1 never enters (link 1 turns
about a fixed joint, so only its moments about that joint appear), and m2 enters only as the point
mass at the elbow, in 1/2 m2 l1^2 q1'^2 (with zz1) and g m2 l1 sin q1 (with mx1).  So the column of
m2 is l1^2 (column of zz1) + l1 (column of mx1), and the 10 raw parameters reduce to 8 base ones:

    zz1_R = zz1 + l1^2 m2,  mx1_R = mx1 + l1 m2,  my1, zz2, mx2, my2, c1, c2.

The hand-derived closed form of tau in those 8 (below, ``hand_regressor``) is checked against the
mechanics derivation, and the QR grouping is checked against it.
"""


import numpy as np
import pytest
import sympy as sp
from sympy.physics import mechanics as me

from camber.ocp.identification.base_parameters import (
    base_rank_over_samples, contributions, eliminate_low_contribution, null_columns, prediction_error, qr_base,
    random_states,
    stack_regressor, structural_null_columns, svd_base)
from camber.ocp.identification.excitation import (
    ExcitationLimits, FourierTrajectory, base_condition, excitation_objective, fourier_basis, identifiable_base,
    limit_usage, optimize_excitation, random_trajectory, state_sensitivities)
from camber.ocp.identification.linear import cross_validate, weighted_least_squares
from camber.symbolic.errors import CamberError

L1, G = 0.7, 9.81
NAMES = ("m1", "mx1", "my1", "zz1", "m2", "mx2", "my2", "zz2", "c1", "c2")
PHI_TRUE = np.array([2.0, 0.6, 0.05, 0.35, 1.5, 0.375, -0.03, 0.15, 0.4, 0.25])
BASE_NAMES = ("mx1", "my1", "zz1", "mx2", "my2", "zz2", "c1", "c2")
SIGMA = np.array([0.05, 0.02])                 # noise on tau1, tau2 [N m]
W_F = 2 * np.pi * 0.2                          # fundamental frequency [rad/s], period 5 s
LIMITS = ExcitationLimits(q_min=[-1.5, -1.5], q_max=[1.5, 1.5], qd_max=[3.0, 3.0], qdd_max=[15.0, 15.0])
Q_BOUNDS = ([-np.pi, -np.pi], [np.pi, np.pi])


def known_base(phi):
    """The hand-derived base parameters (module docstring) of a full phi."""
    m1, mx1, my1, zz1, m2, mx2, my2, zz2, c1, c2 = phi
    return np.array([mx1 + L1 * m2, my1, zz1 + L1 ** 2 * m2, mx2, my2, zz2, c1, c2])


def hand_regressor(q, qd, qdd):
    """Closed-form regressor of the 8 base parameters (mx1_R, my1, zz1_R, mx2, my2, zz2, c1, c2).

    T = 1/2 zz1_R q1'^2 + l1 D q1'(q1' + q2') + 1/2 zz2 (q1' + q2')^2, D = mx2 cos q2 - my2 sin q2,
    V = g [mx1_R sin q1 + my1 cos q1 + mx2 sin(q1 + q2) + my2 cos(q1 + q2)]; with E = dD/dq2:
    tau1 = zz1_R q1'' + zz2 (q1'' + q2'') + l1 D (2 q1'' + q2'') + l1 E q2' (2 q1' + q2') + dV/dq1 + c1 q1',
    tau2 = zz2 (q1'' + q2'') + l1 D q1'' - l1 E q1'^2 + dV/dq2 + c2 q2'.
    """
    q1, q2 = q[:, 0], q[:, 1]
    u1, u2 = qd[:, 0], qd[:, 1]
    a1, a2 = qdd[:, 0], qdd[:, 1]
    c2_, s2_ = np.cos(q2), np.sin(q2)
    c12, s12 = np.cos(q1 + q2), np.sin(q1 + q2)
    z = np.zeros_like(q1)
    # D = mx2 * dmx + my2 * dmy ; E = mx2 * emx + my2 * emy
    dmx, dmy, emx, emy = c2_, -s2_, -s2_, -c2_
    t1 = [G * np.cos(q1), -G * np.sin(q1), a1, L1 * (dmx * (2 * a1 + a2) + emx * u2 * (2 * u1 + u2)) + G * c12,
          L1 * (dmy * (2 * a1 + a2) + emy * u2 * (2 * u1 + u2)) - G * s12, a1 + a2, u1, z]
    t2 = [z, z, z, L1 * (dmx * a1 - emx * u1 ** 2) + G * c12, L1 * (dmy * a1 - emy * u1 ** 2) - G * s12,
          a1 + a2, z, u2]
    return np.stack([np.stack(t1, axis=-1), np.stack(t2, axis=-1)], axis=1)


@pytest.fixture(scope="module")
def arm():
    """tau(q, q', q'') and its regressor K from sympy.physics.mechanics (LagrangesMethod)."""
    q1, q2 = me.dynamicsymbols("q1 q2")
    q1d, q2d = me.dynamicsymbols("q1 q2", 1)
    m1, mx1, my1, zz1, m2, mx2, my2, zz2, c1, c2 = phi = sp.symbols(" ".join(NAMES))
    cx1, cy1, cx2, cy2, ic1, ic2 = sp.symbols("cx1 cy1 cx2 cy2 ic1 ic2")
    l1, g = sp.symbols("l1 g")
    N = me.ReferenceFrame("N")
    A = N.orientnew("A", "Axis", (q1, N.z))
    B = A.orientnew("B", "Axis", (q2, A.z))
    O = me.Point("O")
    O.set_vel(N, 0)
    J = O.locatenew("J", l1 * A.x)
    G1 = O.locatenew("G1", cx1 * A.x + cy1 * A.y)
    G2 = J.locatenew("G2", cx2 * B.x + cy2 * B.y)
    for P, F in ((J, A), (G1, A), (G2, B)):
        P.v2pt_theory(O if P is not G2 else J, N, F)
    link1 = me.RigidBody("link1", G1, A, m1, (me.inertia(A, 0, 0, ic1), G1))
    link2 = me.RigidBody("link2", G2, B, m2, (me.inertia(B, 0, 0, ic2), G2))
    link1.potential_energy = m1 * g * G1.pos_from(O).dot(N.y)
    link2.potential_energy = m2 * g * G2.pos_from(O).dot(N.y)
    lagrangian = me.Lagrangian(N, link1, link2)
    loads = [(A, -c1 * q1d * N.z + c2 * q2d * A.z), (B, -c2 * q2d * A.z)]   # viscous joint friction
    lm = me.LagrangesMethod(lagrangian, [q1, q2], forcelist=loads, frame=N)
    eom = lm.form_lagranges_equations()            # d/dt dL/dq' - dL/dq - Q = tau (applied joint torques)
    s = sp.symbols("q1 q2 u1 u2 a1 a2")
    sub = {q1.diff(t, 2): s[4] for t in [me.dynamicsymbols._t]} | {q2.diff(me.dynamicsymbols._t, 2): s[5]}
    sub |= {q1d: s[2], q2d: s[3]}
    tau = eom.subs(sub).subs({q1: s[0], q2: s[1]})
    # barycentric -> phi: c = m c / m, central inertia = zz - m |c|^2 (parallel axes)
    tau = tau.subs({cx1: mx1 / m1, cy1: my1 / m1, cx2: mx2 / m2, cy2: my2 / m2,
                    ic1: zz1 - (mx1 ** 2 + my1 ** 2) / m1, ic2: zz2 - (mx2 ** 2 + my2 ** 2) / m2})
    tau = sp.expand(tau).subs({l1: L1, g: G})
    K = tau.jacobian(phi)
    tau_f = sp.lambdify(s + tuple(phi), list(tau), "numpy")
    K_f = sp.lambdify(s, K.tolist(), "numpy")

    def regressor(q, qd, qdd):
        n = q.shape[0]
        out = K_f(q[:, 0], q[:, 1], qd[:, 0], qd[:, 1], qdd[:, 0], qdd[:, 1])
        return np.stack([np.stack([np.broadcast_to(np.asarray(e, dtype=float), (n,)) for e in row], axis=-1)
                         for row in out], axis=1)

    def torques(q, qd, qdd, phi_values):
        out = tau_f(q[:, 0], q[:, 1], qd[:, 0], qd[:, 1], qdd[:, 0], qdd[:, 1], *phi_values)
        return np.stack([np.broadcast_to(np.asarray(e, dtype=float), (q.shape[0],)) for e in out], axis=1)

    return {"K": K, "tau": tau, "phi": phi, "regressor": regressor, "torques": torques}


@pytest.fixture(scope="module")
def excitation(arm):
    return optimize_excitation(arm["regressor"], LIMITS, frequency=W_F, n_harmonics=4, n_samples=100,
                               names=NAMES, seed=3, max_iter=40)


def data(arm, trajectory, n_samples=200, noise=None, seed=0):
    """Stacked regressor and measured torques along a trajectory (noise: Gaussian, sigma per joint)."""
    q, qd, qdd = trajectory(trajectory.times(n_samples))
    Gam, n_eq = stack_regressor(arm["regressor"], q, qd, qdd)
    y = arm["torques"](q, qd, qdd, PHI_TRUE).ravel()
    if noise is not None:
        y = y + (np.random.default_rng(seed).standard_normal((n_samples, 2)) * noise).ravel()
    return Gam, y, n_eq


# ------------------------------------------------------------------------------------------------
def test_regressor_is_linear_and_matches_closed_form(arm):
    K = arm["K"]
    assert not (K.free_symbols & set(arm["phi"])), "tau must be linear in phi"
    q, qd, qdd = random_states(40, Q_BOUNDS, 3.0, 10.0, seed=11)
    Gam, n_eq = stack_regressor(arm["regressor"], q, qd, qdd)
    assert n_eq == 2 and Gam.shape == (80, 10)
    rng = np.random.default_rng(5)
    for _ in range(3):
        phi = rng.uniform(0.1, 2.0, 10)
        tau = arm["torques"](q, qd, qdd, phi).ravel()
        np.testing.assert_allclose(Gam @ phi, tau, rtol=1e-12, atol=1e-12)
        # the hand closed form in the 8 known base parameters reproduces the mechanics torques
        Kh, _ = stack_regressor(hand_regressor, q, qd, qdd)
        np.testing.assert_allclose(Kh @ known_base(phi), tau, rtol=1e-11, atol=1e-11)
    # per-sample call path gives the same stack
    Gam_loop, _ = stack_regressor(lambda a, b, c: arm["regressor"](a[None], b[None], c[None])[0],
                                  q, qd, qdd, vectorized=False)
    np.testing.assert_array_equal(Gam_loop, Gam)


def test_null_columns_and_rank_stable(arm):
    null = structural_null_columns(arm["regressor"], Q_BOUNDS, 3.0, 10.0, n_samples=30, seed=1)
    assert [NAMES[j] for j in null] == ["m1"]
    ranks = base_rank_over_samples(arm["regressor"], Q_BOUNDS, 3.0, 10.0, n_samples=30, n_draws=6, seed=100)
    assert ranks == [8] * 6
    # a user threshold far above the machine one still gives 8 (the gap is structural) ...
    ranks_user = base_rank_over_samples(arm["regressor"], Q_BOUNDS, 3.0, 10.0, n_samples=30, n_draws=3, rtol=1e-8)
    assert ranks_user == [8] * 3
    # ... and a degenerate sample set (q' = q'' = 0, static) loses the inertial columns
    q, _, _ = random_states(30, Q_BOUNDS, 0.0, 0.0, seed=2)
    Gs, _ = stack_regressor(arm["regressor"], q, 0 * q, 0 * q)
    assert svd_base(Gs, NAMES).rank == 4          # mx1_R, my1, mx2, my2 only


def test_svd_and_qr_base_reproduce_the_regressor(arm):
    q, qd, qdd = random_states(50, Q_BOUNDS, 3.0, 10.0, seed=7)
    Gam, _ = stack_regressor(arm["regressor"], q, qd, qdd)
    rng = np.random.default_rng(8)
    phi = rng.uniform(-1, 1, 10)
    for base in (svd_base(Gam, NAMES), qr_base(Gam, NAMES), qr_base(Gam, NAMES, order="given"),
                 svd_base(Gam, NAMES, scale_columns=True), qr_base(Gam, NAMES, scale_columns=True)):
        assert base.rank == 8 and base.null == (0,)
        Gb = base.regressor(Gam)
        np.testing.assert_allclose(Gb @ base.values(phi), Gam @ phi, rtol=1e-10, atol=1e-10 * np.abs(Gam @ phi).max())
        np.testing.assert_allclose(base.values(base.full(base.values(phi))), base.values(phi), rtol=1e-10, atol=1e-12)
        assert base.condition == pytest.approx(np.linalg.cond(Gb), rel=1e-8)
    # SVD and pivoted QR span the same base: the two base vectors are related by an invertible map
    b_svd, b_qr = svd_base(Gam, NAMES), qr_base(Gam, NAMES)
    T = np.linalg.lstsq(b_svd.regressor(Gam), b_qr.regressor(Gam), rcond=None)[0]
    np.testing.assert_allclose(b_svd.regressor(Gam) @ T, b_qr.regressor(Gam), atol=1e-9 * np.abs(Gam).max())


def test_qr_grouping_is_the_known_one(arm):
    q, qd, qdd = random_states(50, Q_BOUNDS, 3.0, 10.0, seed=9)
    Gam, _ = stack_regressor(arm["regressor"], q, qd, qdd)
    base = qr_base(Gam, NAMES, order="given")
    assert tuple(NAMES[j] for j in base.independent) == BASE_NAMES
    assert tuple(NAMES[j] for j in base.dependent) == ("m2",)
    rng = np.random.default_rng(10)
    for _ in range(3):
        phi = rng.uniform(0.1, 2.0, 10)
        np.testing.assert_allclose(base.values(phi), known_base(phi), rtol=1e-10)
    combos = base.combinations()
    assert "zz1_R = zz1 + 0.49*m2" in combos and "mx1_R = mx1 + 0.7*m2" in combos and "c2_R = c2" in combos
    m2, mx1, zz1 = sp.symbols("m2 mx1 zz1")
    exprs = base.expressions(rational=True)
    assert sp.simplify(exprs[2] - (zz1 + sp.Rational(49, 100) * m2)) == 0
    assert sp.simplify(exprs[0] - (mx1 + sp.Rational(7, 10) * m2)) == 0
    # pivoted order: a different but equivalent split of the group {mx1, zz1, m2}
    piv = qr_base(Gam, NAMES)
    assert len(piv.dependent) == 1 and NAMES[piv.dependent[0]] in ("mx1", "zz1", "m2")
    assert "rank 8 of 10" in base.describe() and "structurally null: m1" in base.describe()


def test_excitation_lowers_condition_number_within_limits(arm, excitation):
    result = excitation
    assert result.condition < 0.7 * result.condition_start, (result.condition_start, result.condition)
    # limits hold on a fine grid (they are imposed at 160 points; allow the overshoot between them)
    for key, used in result.usage.items():
        assert used <= 1.0 + 2e-3, (key, used)
    assert limit_usage(result.start, LIMITS)["qd"] <= 0.5 + 1e-9
    # the trajectory sampler: q' and q'' are the time derivatives of q (central differences)
    traj, t, h = result.trajectory, np.linspace(0.1, 4.9, 7), 1e-5
    q, qd, qdd = traj(t)
    qp, qdp, _ = traj(t + h)
    qm, qdm, _ = traj(t - h)
    np.testing.assert_allclose((qp - qm) / (2 * h), qd, rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose((qdp - qdm) / (2 * h), qdd, rtol=1e-7, atol=1e-6)
    np.testing.assert_allclose(traj(t + traj.period)[0], q, atol=1e-12)       # periodic
    v = traj.vector()
    back = FourierTrajectory.from_vector(v, 2, 4, W_F)
    np.testing.assert_array_equal(back.a, traj.a)
    Bq, _, _ = fourier_basis(t, W_F, 4)
    np.testing.assert_allclose(Bq @ v.reshape(2, 9)[1], q[:, 1], atol=1e-13)


def test_identifiable_base_is_the_hand_base(arm):
    """Random states in the limits excite all 8 hand-derived base parameters, and no more."""
    base = identifiable_base(arm["regressor"], LIMITS, names=NAMES, seed=1)
    assert base.rank == len(BASE_NAMES)
    assert set(base.null) == {NAMES.index("m1")}
    # the base values are a linear map of the hand base (Gamma W P = Gamma): P phi is constant on
    # the null space of the regressor, e.g. along the m2 / mx1 / zz1 regrouping
    d = np.zeros(10)
    d[NAMES.index("m2")], d[NAMES.index("mx1")], d[NAMES.index("zz1")] = 1.0, -L1, -L1 ** 2
    np.testing.assert_allclose(base.values(PHI_TRUE + 0.3 * d), base.values(PHI_TRUE), atol=1e-12)


@pytest.mark.parametrize("criterion", ["condition", "d-optimal"])
def test_excitation_gradient_against_finite_differences(arm, criterion):
    """The chain-rule gradient (singular-value derivatives x state sensitivities x Fourier basis)
    equals central differences of the criterion itself in every coefficient."""
    base = identifiable_base(arm["regressor"], LIMITS, names=NAMES, seed=1)
    traj = random_trajectory(LIMITS, 3, W_F, seed=2)
    times = traj.times(50)
    steps = (1e-6 * (LIMITS.q_max - LIMITS.q_min), 1e-6 * LIMITS.qd_max, 1e-6 * LIMITS.qdd_max)
    f, g = excitation_objective(arm["regressor"], traj, base, times, criterion=criterion, steps=steps)
    x = traj.vector()
    fd = np.empty_like(x)
    for j in range(x.size):
        h = 1e-6 * max(1.0, abs(x[j]))
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        fp = excitation_objective(arm["regressor"], FourierTrajectory.from_vector(xp, 2, 3, W_F), base, times,
                                  criterion=criterion)[0]
        fm = excitation_objective(arm["regressor"], FourierTrajectory.from_vector(xm, 2, 3, W_F), base, times,
                                  criterion=criterion)[0]
        fd[j] = (fp - fm) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())
    if criterion == "condition":
        assert f == pytest.approx(np.log(base_condition(arm["regressor"], traj, base, times)), rel=1e-12)


def test_state_sensitivities_against_the_closed_form(arm):
    """dK/dq'' is exact by central differences (the arm's K is affine in q''): a unit step in q''_2
    changes K by exactly dK/dq''_2; dK/dq_1 agrees with a one-sided difference to O(h)."""
    q, qd, qdd = random_states(5, Q_BOUNDS, 2.0, 10.0, seed=4)
    dK = state_sensitivities(arm["regressor"], q, qd, qdd, (np.full(2, 1e-6), np.full(2, 1e-6), np.full(2, 0.5)))
    qdd1 = qdd.copy()
    qdd1[:, 1] += 1.0
    np.testing.assert_allclose(dK[2, 1], arm["regressor"](q, qd, qdd1) - arm["regressor"](q, qd, qdd), atol=1e-9)
    h = 1e-4
    qp = q.copy()
    qp[:, 0] += h
    np.testing.assert_allclose(dK[0, 0], (arm["regressor"](qp, qd, qdd) - arm["regressor"](q, qd, qdd)) / h,
                               atol=1e-3)


def test_d_optimal_phase_then_condition(arm):
    """A D-optimal first phase, then the condition number: still never worse than the start, and
    better than it on this arm; the criteria are checked at the returned point."""
    res = optimize_excitation(arm["regressor"], LIMITS, frequency=W_F, n_harmonics=3, names=NAMES, starts=2,
                              n_samples=60, max_iter=6, d_optimal_iter=6, seed=7)
    assert res.condition < res.condition_start
    assert res.iterations > 6
    assert res.condition == pytest.approx(base_condition(arm["regressor"], res.trajectory, res.base, res.times),
                                          rel=1e-10)
    assert max(res.usage.values()) <= 1.0 + 1e-9
    with pytest.raises(CamberError, match="criterion"):
        optimize_excitation(arm["regressor"], LIMITS, frequency=W_F, criterion="a-optimal")


def test_rest_start_excitation(arm):
    start = random_trajectory(LIMITS, 3, W_F, seed=4, rest_start=True)
    _, qd0, qdd0 = start([0.0])
    np.testing.assert_allclose(qd0, 0, atol=1e-12)
    np.testing.assert_allclose(qdd0, 0, atol=1e-12)
    res = optimize_excitation(arm["regressor"], LIMITS, frequency=W_F, n_harmonics=3, start=start, names=NAMES,
                              rest_start=True, max_iter=8, n_samples=60)
    _, qd0, qdd0 = res.trajectory([0.0])
    np.testing.assert_allclose(qd0, 0, atol=1e-6)
    np.testing.assert_allclose(qdd0, 0, atol=1e-5)
    assert res.condition <= res.condition_start


def test_exact_recovery_without_noise_and_cross_validation(arm, excitation):
    result = excitation
    base = result.base
    Gam, y, n_eq = data(arm, result.trajectory)
    est = weighted_least_squares(base.regressor(Gam), y, names=base.base_names, n_equations=n_eq)
    truth = base.values(PHI_TRUE)
    np.testing.assert_allclose(est.values, truth, rtol=1e-8, atol=1e-10)
    assert est.relative_error < 1e-12
    assert est.condition == pytest.approx(np.linalg.cond(base.regressor(Gam)), rel=1e-8)
    assert base_condition(arm["regressor"], result.trajectory, base, result.times) == pytest.approx(result.condition)
    other = random_trajectory(LIMITS, 4, W_F, seed=42, fill=0.8)
    Gv, yv, _ = data(arm, other, 150)
    cv = est.cross_validate(base.regressor(Gv), yv)
    assert cv.relative_error < 1e-10 and cv.rms_per_equation.shape == (2,)


def test_noise_within_three_sigma_and_std_matches_spread(arm, excitation):
    result = excitation
    base = result.base
    Gam, y0, n_eq = data(arm, result.trajectory, 200)
    Gb = base.regressor(Gam)
    truth = base.values(PHI_TRUE)
    rng = np.random.default_rng(2024)
    n_rep = 300
    est, stds = np.zeros((n_rep, base.rank)), np.zeros((n_rep, base.rank))
    for k in range(n_rep):
        y = y0 + (rng.standard_normal((200, 2)) * SIGMA).ravel()
        e = weighted_least_squares(Gb, y, names=base.base_names, sigma=SIGMA, n_equations=n_eq)
        est[k], stds[k] = e.values, e.std
    inside = np.abs(est - truth) <= 3 * stds
    assert inside.mean() >= 0.98, inside.mean()
    spread = est.std(axis=0, ddof=1)
    ratio = spread / stds.mean(axis=0)
    assert np.all((ratio > 1 / 1.5) & (ratio < 1.5)), ratio
    # the residual variance estimates the (weighted) noise level: sigma_hat^2 ~ 1 with w = 1/sigma^2
    assert e.residual_variance == pytest.approx(1.0, abs=0.25)
    # 'auto' weights estimate the per-equation sigma from the residuals
    ea = weighted_least_squares(Gb, y, weights="auto", n_equations=n_eq)
    np.testing.assert_allclose(ea.sigma_per_equation, SIGMA, rtol=0.2)
    # cross-validation on another trajectory: prediction RMS at the noise level against noisy data,
    # well below it against the noise-free torques
    Gv, yv0, _ = data(arm, random_trajectory(LIMITS, 4, W_F, seed=43, fill=0.8), 300)
    yv = yv0 + (np.random.default_rng(99).standard_normal((300, 2)) * SIGMA).ravel()
    cv_noisy = cross_validate(e, base.regressor(Gv), yv, n_equations=2)
    cv_clean = cross_validate(e, base.regressor(Gv), yv0, n_equations=2)
    np.testing.assert_allclose(cv_noisy.rms_per_equation, SIGMA, rtol=0.2)
    assert np.all(cv_clean.rms_per_equation < 0.5 * SIGMA)
    assert cv_noisy.relative_error < 0.02


def test_method2_removes_negligible_parameter(arm, excitation):
    result = excitation
    phi = PHI_TRUE.copy()
    phi[9] = 1e-4                                   # c2 made negligible: c2 q2' ~ 3e-4 N m against tau2 ~ 1 N m
    q, qd, qdd = result.trajectory(result.trajectory.times(200))
    Gam, n_eq = stack_regressor(arm["regressor"], q, qd, qdd)
    y = arm["torques"](q, qd, qdd, phi).ravel() + (np.random.default_rng(1).standard_normal((200, 2)) * SIGMA).ravel()
    c = contributions(Gam, y, phi, NAMES, n_equations=n_eq)
    assert np.argmin(np.where(c.pooled > 0, c.measure, np.inf)) == 9           # c2 is the smallest non-null
    np.testing.assert_allclose(c.pooled[9], np.linalg.norm(Gam[:, 9] * phi[9]) / np.linalg.norm(y))
    # default threshold: the full model's error + 1 point; every accepted step is below it, the
    # last (rejected) one above, and c2 goes first
    loose = eliminate_low_contribution(Gam, y, phi, NAMES, n_equations=n_eq)
    assert loose.removed[0] == "c2" and loose.threshold == pytest.approx(loose.error_full + 0.01)
    assert all((err <= loose.threshold) == ok for _, err, ok in loose.steps) and not loose.steps[-1][2]
    # a tight threshold (+0.2 point) removes only the negligible parameter
    elim = eliminate_low_contribution(Gam, y, phi, NAMES, n_equations=n_eq, margin=0.002)
    assert elim.removed == ("c2",)
    assert elim.error <= elim.threshold == pytest.approx(elim.error_full + 0.002)
    assert elim.base.rank == 7 and 9 in elim.base.removed and elim.base.null == (0,)
    assert "accepted" in elim.describe() and "c2" in elim.describe()
    # the reduced model identifies and predicts another trajectory as well as the full one
    Gb = elim.base.regressor(Gam)
    est = weighted_least_squares(Gb, y, sigma=SIGMA, n_equations=n_eq)
    qv, qdv, qddv = random_trajectory(LIMITS, 4, W_F, seed=44, fill=0.8)(np.linspace(0, 5, 250, endpoint=False))
    Gv, _ = stack_regressor(arm["regressor"], qv, qdv, qddv)
    yv = arm["torques"](qv, qdv, qddv, phi).ravel()
    cv = cross_validate(est, elim.base.regressor(Gv), yv, n_equations=2)
    assert np.all(cv.rms_per_equation < 0.5 * SIGMA)
    # with the parameter not negligible, it is kept
    elim_full = eliminate_low_contribution(Gam, arm["torques"](q, qd, qdd, PHI_TRUE).ravel(), PHI_TRUE, NAMES,
                                           n_equations=n_eq, margin=0.002)
    assert elim_full.removed == () and not elim_full.steps[0][2] and elim_full.base.rank == 8


def test_wls_and_prediction_error_against_normal_equations(arm):
    """The QR/SVD paths against the textbook formulas written out with explicit inverses."""
    q, qd, qdd = random_states(60, Q_BOUNDS, 3.0, 10.0, seed=21)
    Gam, _ = stack_regressor(arm["regressor"], q, qd, qdd)
    y = Gam @ PHI_TRUE + (np.random.default_rng(3).standard_normal((60, 2)) * SIGMA).ravel()
    Gb = qr_base(Gam, NAMES, order="given").regressor(Gam)
    w = np.tile(1 / SIGMA ** 2, 60)
    est = weighted_least_squares(Gb, y, weights=1 / SIGMA ** 2, n_equations=2)
    GtWG = Gb.T @ (w[:, None] * Gb)
    phi = np.linalg.solve(GtWG, Gb.T @ (w * y))
    r = y - Gb @ phi
    s2 = (r * w) @ r / (120 - 8)
    np.testing.assert_allclose(est.values, phi, rtol=1e-9)
    np.testing.assert_allclose(est.covariance, s2 * np.linalg.inv(GtWG), rtol=1e-8)
    assert est.residual_variance == pytest.approx(s2, rel=1e-10)
    np.testing.assert_allclose(est.rms_per_equation, [np.sqrt(np.mean(r[0::2] ** 2)), np.sqrt(np.mean(r[1::2] ** 2))])
    absolute = weighted_least_squares(Gb, y, sigma=SIGMA, n_equations=2, absolute_sigma=True)
    np.testing.assert_allclose(absolute.covariance, np.linalg.inv(GtWG), rtol=1e-8)
    # prediction error on a (rank-deficient) column subset against lstsq on the weighted rows
    cols = [1, 2, 3, 4, 5, 9]                       # mx1, my1, zz1, m2 (dependent), mx2, c2
    sw = np.sqrt(w)
    sol = np.linalg.lstsq(Gam[:, cols] * sw[:, None], sw * y, rcond=None)[0]
    direct = np.linalg.norm(sw * (y - Gam[:, cols] @ sol)) / np.linalg.norm(sw * y)
    assert prediction_error(Gam, y, cols, weights=w) == pytest.approx(direct, rel=1e-9)


def test_bad_input_raises_one_line_errors(arm):
    q, qd, qdd = random_states(20, Q_BOUNDS, 3.0, 10.0, seed=0)
    Gam, _ = stack_regressor(arm["regressor"], q, qd, qdd)
    y = Gam @ PHI_TRUE
    cases = [
        (lambda: weighted_least_squares(Gam, y, names=NAMES), "base parameters"),
        (lambda: weighted_least_squares(Gam[:, 1:4], y[:-1]), "y: expected 40"),
        (lambda: weighted_least_squares(Gam[:, 1:4], y, sigma=[1.0, 2.0, 3.0], n_equations=2), "sigma: expected 40"),
        (lambda: svd_base(Gam, NAMES[:-1]), "names: 9 names for 10"),
        (lambda: qr_base(Gam, order="sorted"), "order:"),
        (lambda: svd_base(Gam, rtol=2.0), "rtol"),
        (lambda: stack_regressor(arm["regressor"], q, qd[:5], qdd), "qd: expected 20 samples"),
        (lambda: contributions(Gam, y, PHI_TRUE[:3]), "phi_ref: expected 10"),
        (lambda: ExcitationLimits([0, 0], [1, -1], 1, 1), "q_max must exceed q_min"),
        (lambda: weighted_least_squares(Gam[:, 1:4], np.where(np.arange(40) == 3, np.nan, y)), "y: contains NaN"),
    ]
    for call, text in cases:
        with pytest.raises(CamberError, match=text) as info:
            call()
        assert "\n" not in str(info.value)
    assert list(null_columns(np.c_[np.ones(5), np.zeros(5)])) == [1]
