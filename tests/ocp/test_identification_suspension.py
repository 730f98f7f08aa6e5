"""Seed 004 identification end to end (camber.ocp.identification.suspension).

Every check compares against something that could fail: the constraint Jacobian's rank, the
regressor against the independent Lagrange-multiplier forward model, the truth used to generate the
data, the noise level used to corrupt it.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from camber.ocp.identification.base_parameters import random_states, stack_regressor, svd_base
from camber.ocp.identification.excitation import (FourierTrajectory, excitation_objective, limit_usage,
                                                  optimize_excitation, random_trajectory)
from camber.ocp.identification.suspension import (EQUATIONS, INDEPENDENT, build_rig, rig_trajectory,
                                                  seed004_identification)
from camber.symbolic.errors import CamberError

NOISE = 0.01


@pytest.fixture(scope="module")
def rig():
    return build_rig()


@pytest.fixture(scope="module")
def result(rig):
    return seed004_identification(samples=240, noise=NOISE, seed=0, rig=rig, optimize=False, null_samples=80,
                                  rank_draws=2)


def _box(rig):
    lim = rig.limits
    return (lim.q_min, lim.q_max), lim.qd_max, lim.qdd_max


def test_dof_from_constraint_jacobian_rank(rig):
    s = rig.system
    assert s.n == 154 and s.constraints.shape[0] == 150
    assert s.dof_grubler == 132 - 128 == 4
    # at design and along a trajectory within the travel: rank C_q = 150, so 154 - 150 = 4 DOF
    traj = rig_trajectory(rig, seed=3)
    q, _, _ = rig.states(*traj(traj.times(5)))
    for qk in (s.assembly(), *q):
        sv = np.linalg.svd(s.jacobian_values(qk), compute_uv=False)
        assert int(np.sum(sv > 1e-9 * sv[0])) == 150
        assert s.dof(qk) == 4


def test_regressor_against_lagrange_multiplier_forward_model(rig):
    """D^-1 K phi_true against tau from M q'' - Q = C_q' lambda + S tau, on random states."""
    q, qd, qdd = rig.states(*random_states(12, *_box(rig), seed=7))
    tau, lam = rig.forward_loads(q, qd, qdd, return_multipliers=True)
    K = rig.regressor(q, qd, qdd)
    pred = K @ rig.phi_true
    assert np.max(np.abs(pred - tau) / np.abs(tau).max(axis=0)) < 1e-10
    # the multipliers are not trivially zero and the loads are not trivially small
    assert np.abs(lam).max() > 10.0 and np.abs(tau[:, :2]).max() > 100.0
    # linear in phi on both paths: a perturbed parameter vector agrees too
    phi2 = rig.phi_true * (1 + 0.3 * np.sin(np.arange(rig.n_parameters)))
    tau2 = rig.forward_loads(q, qd, qdd, phi2)
    assert np.max(np.abs(K @ phi2 - tau2) / np.abs(tau2).max(axis=0)) < 1e-10


def test_static_vertical_loads_carry_the_weight(rig):
    """At rest at design (springs undeflected) only gravity loads the rig: the spin torques vanish (the
    wheels' centres of mass are on their spin axes), the mirrored sides carry equal F_z, and the loads
    scale with the inertial parameters."""
    s = rig.system
    q0 = s.assembly()[None]
    z = np.zeros_like(q0)
    tau = rig.forward_loads(q0, z, z)
    # zero spring deflection at design, zero rates: only gravity; the spin torques vanish by symmetry
    # of the wheel about its spin axis (the wheel's centre of mass is on the axis)
    assert np.all(np.abs(tau[0, 2:]) < 1e-9)
    assert tau[0, 0] == pytest.approx(tau[0, 1], rel=1e-9)                  # left/right mirror images
    # a pure mass scaling: doubling every inertial parameter doubles the static loads
    phi2 = rig.phi_true.copy()
    phi2[:220] *= 2
    assert rig.forward_loads(q0, z, z, phi2)[0, :2] == pytest.approx(2 * tau[0, :2], rel=1e-10)


def test_structural_null_columns_and_rank_stable(result, rig):
    assert len(result.null) > 0
    null_names = {result.names[j] for j in result.null}
    # bodies jointed to the chassis by a revolute: their mass never acts (the origin is on the axis)
    assert {"m_b7", "m_b13", "m_b22"} <= null_names
    assert len(set(result.rank_over_samples)) == 1
    # the same count on another draw, evaluated here directly
    scale = result.scale
    G, _ = stack_regressor(lambda *a: rig.regressor_ind(*a) / scale[None, :, None],
                           *random_states(80, *_box(rig), seed=99))
    assert svd_base(G, rig.names, null=result.null, rtol=result.rtol, scale_columns=True).rank == \
        result.rank_over_samples[0]


def test_exact_recovery_without_noise(result):
    m1 = result.method("svd", noisy=False)
    assert m1.identification_error < 1e-8
    assert m1.fit_error < 1e-5


def test_recovery_within_three_sigma_with_noise(result):
    m1 = result.method("svd", noisy=True)
    assert m1.within_3_sigma >= 0.99
    # the residual variance of the scaled equations is the noise variance used to make the data
    assert np.sqrt(m1.estimate.residual_variance) == pytest.approx(NOISE, rel=0.15)


def test_cross_validation_at_noise_level(result):
    m2 = result.method("elimination+svd", noisy=True)
    # the reduced model predicts unseen trajectories' true loads better than the noise level (pooled), and
    # the noisy validation measurements at the noise level (model error and noise add in quadrature;
    # the spin-torque equations carry most of the model error, about 1.4 %)
    for c, truth in zip(m2.validation, m2.validation_truth):
        assert truth.rms < NOISE
        assert c.rms ** 2 == pytest.approx(NOISE ** 2 + truth.rms ** 2, rel=0.2)
        assert np.max(c.rms_per_equation) < 2 * NOISE
    m1c = result.method("svd", noisy=False)
    assert max(c.relative_error for c in m1c.validation_truth) < 5 * NOISE


def test_both_methods_reported(result):
    rows = result.rows()
    assert {(r["method"], r["noise"]) for r in rows} == {("svd", 0.0), ("svd", NOISE), ("elimination+svd", 0.0),
                                                        ("elimination+svd", NOISE)}
    m1, m2 = result.method("svd", True), result.method("elimination+svd", True)
    assert m2.n_base < m1.n_base and m2.condition < m1.condition
    text = result.report()
    assert "elimination+svd" in text and "paper's conclusion" in text and "QR-pivot groupings" in text
    data = json.loads(result.to_json())
    assert data["n_parameters"] == 230 and len(data["methods"]) == 4
    assert isinstance(data["paper_conclusion_holds"], bool)
    assert len(result.qr.combinations()) == result.qr.rank == m1.n_base


def test_excitation_gradient_on_the_rig(rig, result):
    """The excitation gradient through the closed-loop kinematics (positions by Newton, rates by the
    velocity transformation) agrees with central differences of log cond itself."""
    scale = result.scale

    def reg(*a):
        return rig.regressor_ind(*a) / scale[None, :, None]

    G_r, _ = stack_regressor(reg, *random_states(80, *_box(rig), seed=0))
    base = svd_base(G_r, rig.names, null=result.null, rtol=1e-6, scale_columns=True)
    traj = random_trajectory(rig.limits, 6, 2 * np.pi, seed=14, fill=0.9)
    times = traj.times(60)
    lim = rig.limits
    steps = (1e-5 * (lim.q_max - lim.q_min), 1e-5 * lim.qd_max, 1e-5 * lim.qdd_max)
    f, g = excitation_objective(reg, traj, base, times, steps=steps)
    assert np.exp(f) < 1e12                          # this start excites every identifiable combination
    x = traj.vector()
    for j in (0, 1, 8, 14, 27, 40):
        h = 1e-5 * max(1e-2, abs(x[j]))
        xp, xm = x.copy(), x.copy()
        xp[j] += h
        xm[j] -= h
        fp = excitation_objective(reg, FourierTrajectory.from_vector(xp, 4, 6, traj.frequency), base, times)[0]
        fm = excitation_objective(reg, FourierTrajectory.from_vector(xm, 4, 6, traj.frequency), base, times)[0]
        assert g[j] == pytest.approx((fp - fm) / (2 * h), rel=2e-3, abs=2e-3 * np.abs(g).max()), j


def test_excitation_optimisation_never_worse_and_within_limits(rig, result):
    scale = result.scale
    start = rig_trajectory(rig, n_harmonics=1, seed=5)

    def reg(*a):
        return rig.regressor_ind(*a) / scale[None, :, None]

    G, _ = stack_regressor(reg, *start(start.times(20)))
    base = svd_base(G, rig.names, null=result.null, rtol=1e-6, scale_columns=True)
    out = optimize_excitation(reg, rig.limits, frequency=start.frequency, n_harmonics=1, base=base, start=start,
                              n_samples=20, max_iter=1)
    assert out.condition <= out.condition_start
    usage = limit_usage(out.trajectory, rig.limits)
    assert max(usage.values()) <= 1.0 + 1e-9


def test_bad_input(rig):
    with pytest.raises(CamberError, match="noise"):
        seed004_identification(samples=100, noise=-1, rig=rig)
    with pytest.raises(CamberError, match="samples"):
        seed004_identification(samples=10, rig=rig)
    with pytest.raises(CamberError, match="q_ind"):
        rig.states(np.zeros((3, 3)), np.zeros((3, 4)), np.zeros((3, 4)))
    with pytest.raises(CamberError, match="phi"):
        s = rig.system
        q0 = s.assembly()[None]
        rig.forward_loads(q0, 0 * q0, 0 * q0, np.ones(5))
    with pytest.raises(CamberError, match="travel"):
        build_rig(travel=-0.01)
    assert INDEPENDENT == ("z_b4", "z_b16", "beta2_b4", "beta2_b16") and len(EQUATIONS) == 4
