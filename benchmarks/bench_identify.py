#!/usr/bin/env python
"""Benchmark: regressor, base parameters and one identification of the seed 004 suspension, camber vs NumPy.

The work (issue 14's benchmark): the push-rod double-wishbone suspension of seed 004 (digest
``seed003_drift_seed004_identification.md`` PART 2, §2.2-2.6; ``load_pushrod()``, the bundled
illustrative geometry: 22 Euler-parameter bodies, 154 coordinates, 150 constraints, 4 DOF), the
independent coordinates the digest suggests (§2.5: the wheel-centre heights ``z_b4``, ``z_b16`` and
the wheels' Euler parameters ``beta2_b4``, ``beta2_b16``, i.e. the spin), 230 parameters (the 10
inertial parameters of each body about its frame origin, and k, c of the two torsion bars, the
anti-roll bar and the two struts).  One excitation trajectory of ``--samples`` samples (default
10^4, so Gamma is 4 10^4 x 230): a random periodic Fourier trajectory of the four independent
coordinates (``camber.ocp.identification.excitation.random_trajectory``, 5 harmonics, 1 Hz, half of
the travel/speed/acceleration limits below; not optimised: the optimisation is not the benchmark's
work), positions, velocities and accelerations of all 154 coordinates from
``ClosedLoopSystem.solve_positions / velocities / accelerations`` (shared, timed apart, not in the
ratio).  The "measured" forces are noise-free: y = K(q, q', q'') phi_true, the design parameters.

* camber (timed): ``RegressorForm(system, independent, elements)`` (the symbolic body regressors
  Y_i of §2.5 and their lambdified NumPy functions: *build*), ``RegressorForm.stack`` on the samples
  (the velocity transformation B by a sparse LU with a replayed pivot sequence, then
  K = sum_i J_i' Y_i: *regressor*), ``null_columns`` + ``svd_base`` (structurally null columns, then
  the SVD of R in Gamma = Q R: *base*), ``weighted_least_squares`` on the base regressor (*WLS*).
* baseline (timed): what someone without a symbolic regressor writes (:class:`NumpyInverseDynamics`
  below, written from the digest's equations, not from camber's regressor code): the velocity
  transformation by a dense ``numpy.linalg.solve`` of C_d B_d = -C_i per sample (C_q from the same
  lambdified constraint Jacobian both sides use), an inverse dynamics tau_ind = ID(q, q', q''; phi)
  (per body: the Newton-Euler wrench about the body origin from phi, mapped with
  J_i = [A_i' B_r,i; G_i B_beta,i]; per element: (k delta + c delta') d(delta)/dq_ind), vectorised over
  the samples with NumPy, and the regressor by unit vectors, Gamma[:, j] = ID(e_j) (exact: ID is
  linear in phi; the "finite differences" of a linear map), one ID call per parameter; then
  ``numpy.linalg.svd`` of the whole (column-scaled) Gamma and the least-squares solution
  phi_b = Sigma_1^-1 U_1' y on the numerical base.  The headline ID is self-contained (it computes
  the body kinematics A, G, a_O, omega, alpha, J_i from q, q', q'' and B on every call).  Two
  variants are reported besides (same Gamma, checked): *cached*, the kinematics computed once and
  only the wrenches per column (``ratio_cached``: the strongest straightforward baseline), and
  *per-sample*, the ID called one sample at a time in a Python loop, as the loop over samples is
  usually first written, timed on ``--per-sample`` samples and extrapolated (``ratio_per_sample``).

Both sides use the same rank rule: columns of rounding noise (norm <= 1e-12 of the largest: the
structurally null parameters) dropped, the others scaled to unit norm (camber: ``null_columns`` and
``scale_columns=True``; the parameters range from first moments of 0.01 kg m to damping of
10^4 N s/m), rank r = #{sigma_j > rtol sigma_1} with ``--rtol`` (default 1e-6).  The spectrum of
this model on this excitation decays without a gap (sigma_j / sigma_1 passes 1e-4 ... 1e-14 a
factor 2-6 at a time), so where the base is cut is a choice: the machine threshold
(max(M, n) eps sigma_1 ~ 1e-11) keeps directions determined to a few digits only (cond(Gamma_b)
~ 1e11 times the ~1e-13 by which the two sides' forces differ).  Measured at 2000 samples:
rtol 1e-6 -> rank 62, cond 6e5, estimates agree to 7e-10; 1e-7 -> 66, 1e7, 3e-8; 1e-8 -> 69, 6e7,
1.6e-7.  The cut directions are what the validation trajectory's prediction misses (relative
error 1e-4, 1e-5, 2e-6 for those rtol): an excitation optimised for cond(Gamma_b) would excite them.

Agreement reported (goal 1e-8 relative):

* regressor: ||Gamma_baseline - Gamma_camber||_F / ||Gamma_camber||_F, and the baseline's own
  ID(phi_true) against y;
* predicted forces on a validation trajectory (another seed, ``--validation`` samples, evaluated by
  both sides' regressors, untimed): ||Gamma_val,b phi_hat_b - Gamma_val,c phi_hat_c|| / ||y_val||, and
  each side against the truth y_val = K_val phi_true;
* estimates in a common basis: the camber base's projections P phi (phi_b = P phi, P = V_1' D) of
  each side's estimate (the baseline's lifted to a full vector D^-1 V_1,b phi_hat_b), against each
  other and against P phi_true, relative to ||P phi_true||.

Measured (2 shared cores, one BLAS thread, 10^4 samples, rtol 1e-6; timings vary some 30 % with the
machine's load): camber 4.8-7.3 s (build 1.8-3.0 s, regressor 2.4-3.8 s of which about 90 % is the
velocity transformation, base 0.45 s, WLS 0.1 s), baseline 70-84 s (ratio 11.5-14.8), the cached
variant 9.7 s (ratio 1.3), the per-sample loop about 3 hours extrapolated; rank 62 of 230 (25
structurally null), cond(Gamma_b) 6.3e5; regressors agree to 2.5e-14, validation forces to 2e-12,
estimates to 7e-10.  The whole run takes about 2.5 minutes (20 s of it the shared excitation data).

Threads: OPENBLAS_NUM_THREADS, OMP_NUM_THREADS and MKL_NUM_THREADS default to 1 (set before NumPy
is imported; set them to change it); the count is reported.  Ends with one line of JSON:
``ratio`` = baseline total / camber total.

Usage::

    python benchmarks/bench_identify.py [--samples 10000] [--validation 2000] [--rtol 1e-6] [--per-sample 10]
                                        [--seed 1]
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")           # before NumPy is imported (BLAS reads it at load)

import argparse  # noqa: E402
import json  # noqa: E402
import shutil  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from typing import Sequence  # noqa: E402

if "CAMBER_CACHE_DIR" not in os.environ:            # house rule: a private cache, removed at the end
    _TMP_CACHE = tempfile.mkdtemp(prefix="camber-bench-identify-")
    os.environ["CAMBER_CACHE_DIR"] = _TMP_CACHE
else:
    _TMP_CACHE = None

import numpy as np  # noqa: E402

from camber.symbolic.errors import CamberError  # noqa: E402

#: Independent coordinates (digest §2.5): wheel-centre heights, then the wheels' spin Euler parameter.
INDEPENDENT = ("z_b4", "z_b16", "beta2_b4", "beta2_b16")
#: Excitation limits about the assembly values: travel [m, -], speed [m/s, 1/s], acceleration [m/s^2, 1/s^2].
TRAVEL = np.array([0.03, 0.03, 0.3, 0.3])
SPEED = np.array([0.5, 0.5, 3.0, 3.0])
ACCELERATION = np.array([20.0, 20.0, 60.0, 60.0])
#: Fourier excitation: fundamental frequency [rad/s] and harmonics.
FREQUENCY, HARMONICS = 2.0 * np.pi, 5
GRAVITY = (0.0, 0.0, -9.81)                          # ISO 8855, z up [m/s^2]


# ==================================================================================== shared data
def excitation_samples(system, n_samples: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Consistent (q, q', q'') of ``n_samples`` samples over one period of a random Fourier excitation.

    Parameters
    ----------
    system : ClosedLoopSystem
        The push-rod suspension (154 coordinates).
    n_samples : int
        Samples N, equally spaced over one period (1 s).
    seed : int
        Seed of :func:`camber.ocp.identification.excitation.random_trajectory`.

    Returns
    -------
    q, qd, qdd : numpy.ndarray, shape (N, 154)
        Positions [m, -], rates [m/s, 1/s] and accelerations [m/s^2, 1/s^2] with C(q) = 0,
        C_q q' = 0 and C_q q'' = gamma (to 1e-12).
    """
    from camber.ocp.identification.excitation import ExcitationLimits, random_trajectory

    q0 = system.assembly()
    centre = np.array([q0[system.index(c)] for c in INDEPENDENT])
    limits = ExcitationLimits(centre - TRAVEL, centre + TRAVEL, SPEED, ACCELERATION)
    traj = random_trajectory(limits, HARMONICS, FREQUENCY, seed=seed, fill=0.5)
    qi, qdi, qddi = traj(traj.times(n_samples))
    q = system.solve_positions({c: qi[:, k] for k, c in enumerate(INDEPENDENT)})
    qd = system.velocities(q, {c: qdi[:, k] for k, c in enumerate(INDEPENDENT)})
    qdd = system.accelerations(q, qd, {c: qddi[:, k] for k, c in enumerate(INDEPENDENT)})
    return q, qd, qdd


# ======================================================================================= baseline
def _rotation(beta: np.ndarray) -> np.ndarray:
    """A(beta) (N, 3, 3), body -> global: (2 b0^2 - 1) I + 2 (b b' + b0 b~) (Shabana)."""
    b0, b = beta[:, 0], beta[:, 1:]
    A = (2 * b0 ** 2 - 1)[:, None, None] * np.eye(3) + 2 * b[:, :, None] * b[:, None, :]
    A += 2 * b0[:, None, None] * _skew(b)
    return A


def _skew(v: np.ndarray) -> np.ndarray:
    """v~ (N, 3, 3) with v~ w = v x w."""
    z = np.zeros(v.shape[0])
    return np.stack([np.stack([z, -v[:, 2], v[:, 1]], 1), np.stack([v[:, 2], z, -v[:, 0]], 1),
                     np.stack([-v[:, 1], v[:, 0], z], 1)], 1)


def _g_bar(beta: np.ndarray) -> np.ndarray:
    """Digest eq. (3): G_bar (N, 3, 4), omega_bar = G_bar beta'."""
    b0, b1, b2, b3 = beta.T
    return 2 * np.stack([np.stack([-b1, b0, b3, -b2], 1), np.stack([-b2, -b3, b0, b1], 1),
                         np.stack([-b3, b2, -b1, b0], 1)], 1)


def _np3(m) -> np.ndarray:
    return np.array([float(x) for x in m], dtype=float)


class NumpyInverseDynamics:
    """The seed 004 inverse dynamics in the independent coordinates, hand-written in NumPy.

    tau_ind(q, q', q''; phi) = sum_i J_i' [f_i; n_i] + sum_e (k_e delta_e + c_e delta_e' [+ F0_e]) g_e,
    per body (digest §2.5, body axes, about the frame origin O; a_O = A'(r'' - g), omega = G beta',
    alpha = G beta''):

        f_i = m a_O + alpha x (m u) + omega x (omega x (m u)),
        n_i = (m u) x a_O + I alpha + omega x (I omega),         J_i = [A' B_r; G B_beta],

    and per linear element the deflection delta (point-to-point length minus free length, or a
    revolute's relative rotation minus free angle), its rate delta' and g_e = d(delta)/d(q_ind)
    (from the points' velocities / the relative angular velocity about the joint axis, with
    q' = B q'_ind).  Takes the geometry (body order, joint and element vectors) from camber's system
    objects as numbers; the equations are written here, not taken from the regressor.

    Parameters
    ----------
    system : ClosedLoopSystem
        Bodies in Euler parameters (7 coordinates each).
    independent : sequence of str
        Independent coordinates (as many as the DOF).
    elements : sequence
        ``SpringDamper`` / ``TorsionSpringDamper`` elements (camber.symbolic.mechanics.regressor).
    gravity : sequence of 3
        g in global axes [m/s^2].
    """

    def __init__(self, system, independent: Sequence[str], elements: Sequence, gravity=GRAVITY):
        from camber.symbolic.mechanics.regressor import SpringDamper, TorsionSpringDamper

        self.system = system
        self.ind, self.dep = system._partition(list(independent))
        self.k = len(self.ind)
        self.g = np.asarray(gravity, dtype=float)
        self.index = {id(b): i for i, b in enumerate(system.bodies)}
        self.n_bodies = len(system.bodies)
        self.elements = []
        for e in elements:
            if isinstance(e, TorsionSpringDamper):
                j = e.joint
                self.elements.append(("torsion", self._at(j.a), self._at(j.b), _np3(j.f_a), _np3(j.g_a),
                                      _np3(j.f_b), _np3(j.h_b), e.free_angle, e.preload))
            elif isinstance(e, SpringDamper):
                self.elements.append(("spring", self._at(e.a), self._at(e.b), _np3(e.s_a), _np3(e.s_b),
                                      e.free_length, e.preload))
            else:
                raise CamberError(f"bench_identify: element {e!r} is neither a SpringDamper nor a TorsionSpringDamper")
        self.n_params = 10 * self.n_bodies + sum(3 if e[-1] else 2 for e in self.elements)

    def _at(self, body) -> int | None:
        """Body index (None for the ground)."""
        return self.index.get(id(body))

    # --- kinematics ------------------------------------------------------------------------------
    def velocity_transformation(self, q: np.ndarray, chunk: int = 250) -> np.ndarray:
        """B (N, n, k) with q' = B q'_ind: C_d B_d = -C_i by a dense ``numpy.linalg.solve`` per sample."""
        s = self.system
        N = q.shape[0]
        B = np.zeros((N, s.n, self.k))
        B[:, self.ind, :] = np.eye(self.k)
        for c in range(0, N, chunk):
            J = s.jacobian_values(q[c:c + chunk])
            B[c:c + chunk][:, self.dep, :] = np.linalg.solve(J[:, :, self.dep], -J[:, :, self.ind])
        return B

    def _frame(self, i, q, qd):
        """(r, A, G_bar, r', beta') of body i (None for the ground)."""
        if i is None:
            return None
        sl = slice(7 * i, 7 * i + 7)
        beta = q[:, sl][:, 3:]
        return q[:, sl][:, :3], _rotation(beta), _g_bar(beta), qd[:, sl][:, :3], qd[:, sl][:, 3:]

    def _point_velocity(self, fr, s_bar, rd, bd):
        """Velocity [m/s] of the body-fixed point s_bar for coordinate rates (r', beta'): r' + A (omega x s)."""
        if fr is None:
            return np.zeros((rd.shape[0] if rd is not None else bd.shape[0], 3))
        _, A, G, _, _ = fr
        w = np.einsum("nij,nj->ni", G, bd)
        return rd + np.einsum("nij,nj->ni", A, np.cross(w, s_bar))

    def kinematics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, B: np.ndarray) -> tuple[list, list]:
        """What the inverse dynamics needs besides phi: per body (a_O, omega, alpha, J_v, J_w), per element
        (delta, delta', d(delta)/d(q_ind)).

        Parameters
        ----------
        q, qd, qdd : numpy.ndarray, shape (N, n)
            Consistent positions [m, -], rates [m/s, 1/s] and accelerations [m/s^2, 1/s^2].
        B : numpy.ndarray, shape (N, n, k)
            Velocity transformation (:meth:`velocity_transformation`).
        """
        bodies = []
        for i in range(self.n_bodies):
            sl = slice(7 * i, 7 * i + 7)
            beta = q[:, sl][:, 3:]
            A, G = _rotation(beta), _g_bar(beta)
            a_O = np.einsum("nji,nj->ni", A, qdd[:, sl][:, :3] - self.g)          # A'(r'' - g), body axes
            w = np.einsum("nij,nj->ni", G, qd[:, sl][:, 3:])                       # omega_bar = G beta' (eq. 3)
            alpha = np.einsum("nij,nj->ni", G, qdd[:, sl][:, 3:])                  # G beta'' (G' beta' = 0)
            Jv = np.einsum("nji,njk->nik", A, B[:, sl, :][:, :3, :])               # d(v_bar_O)/d(q'_ind)
            Jw = np.einsum("nij,njk->nik", G, B[:, sl, :][:, 3:, :])               # d(omega_bar)/d(q'_ind)
            bodies.append((a_O, w, alpha, Jv, Jw))
        return bodies, [self._element(e, q, qd, B) for e in self.elements]

    def wrenches(self, kin: tuple[list, list], phi: np.ndarray) -> np.ndarray:
        """tau_ind (N, k) [N or N m per unit of each independent coordinate] from :meth:`kinematics` and phi.

        Parameters
        ----------
        kin : tuple
            :meth:`kinematics` of the samples.
        phi : numpy.ndarray, shape (n_params,)
            Per body [m, mx, my, mz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz] [kg, kg m, kg m^2] (about the origin, body
            axes, tensor entries), then per element k, c (and F0 with preload), the order of
            ``RegressorForm.parameters``.
        """
        bodies, elements = kin
        N = bodies[0][0].shape[0]
        tau = np.zeros((N, self.k))
        for i, (a_O, w, alpha, Jv, Jw) in enumerate(bodies):
            m, mu = phi[10 * i], phi[10 * i + 1:10 * i + 4]
            Ixx, Ixy, Ixz, Iyy, Iyz, Izz = phi[10 * i + 4:10 * i + 10]
            inertia = np.array([[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]])
            mu_n = np.broadcast_to(mu, (N, 3))
            f = m * a_O + np.cross(alpha, mu_n) + np.cross(w, np.cross(w, mu_n))
            n = np.cross(mu_n, a_O) + alpha @ inertia + np.cross(w, w @ inertia)
            tau += np.einsum("nik,ni->nk", Jv, f) + np.einsum("nik,ni->nk", Jw, n)
        p = 10 * self.n_bodies
        for e, (delta, rate, grad) in zip(self.elements, elements):
            force = phi[p] * delta + phi[p + 1] * rate + (phi[p + 2] if e[-1] else 0.0)
            tau += force[:, None] * grad
            p += 3 if e[-1] else 2
        return tau

    def inverse_dynamics(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, B: np.ndarray,
                         phi: np.ndarray) -> np.ndarray:
        """tau_ind (N, k) for parameters phi: :meth:`kinematics` then :meth:`wrenches` (a self-contained ID)."""
        return self.wrenches(self.kinematics(q, qd, qdd, B), phi)

    def _element(self, e, q, qd, B):
        """(delta, delta', d(delta)/d(q_ind)) of one element, shapes (N,), (N,), (N, k)."""
        N = q.shape[0]
        if e[0] == "spring":
            _, ia, ib, s_a, s_b, l0, _ = e
            fa, fb = self._frame(ia, q, qd), self._frame(ib, q, qd)
            Pa = s_a if fa is None else fa[0] + fa[1] @ s_a
            Pb = s_b if fb is None else fb[0] + fb[1] @ s_b
            d = np.broadcast_to(Pb - Pa, (N, 3))
            length = np.linalg.norm(d, axis=1)
            u = d / length[:, None]

            def relative(rates):                      # (v_Pb - v_Pa) . u for coordinate rates (N, n)
                out = np.zeros(N)
                for i, s_bar, fr, sign in ((ib, s_b, fb, 1.0), (ia, s_a, fa, -1.0)):
                    if i is not None:
                        sl = slice(7 * i, 7 * i + 7)
                        out += sign * np.einsum("ni,ni->n", self._point_velocity(fr, s_bar, rates[:, sl][:, :3],
                                                                                 rates[:, sl][:, 3:]), u)
                return out

            delta = length - l0
        else:
            _, ia, ib, f_a, g_a, f_b, h_b, angle0, _ = e
            fa, fb = self._frame(ia, q, qd), self._frame(ib, q, qd)
            Aa = np.broadcast_to(np.eye(3), (N, 3, 3)) if fa is None else fa[1]
            Ab = np.broadcast_to(np.eye(3), (N, 3, 3)) if fb is None else fb[1]
            fbg = Ab @ f_b
            delta = np.arctan2(np.einsum("ni,ni->n", Aa @ g_a, fbg), np.einsum("ni,ni->n", Aa @ f_a, fbg)) - angle0
            h = Ab @ h_b                                                           # the joint axis, global

            def relative(rates):                      # (omega_b - omega_a) . h, global axes
                out = np.zeros(N)
                for i, fr, sign in ((ib, fb, 1.0), (ia, fa, -1.0)):
                    if i is not None:
                        sl = slice(7 * i, 7 * i + 7)
                        w_bar = np.einsum("nij,nj->ni", fr[2], rates[:, sl][:, 3:])
                        out += sign * np.einsum("ni,nij,nj->n", h, fr[1], w_bar)
                return out

        grad = np.stack([relative(B[:, :, k]) for k in range(self.k)], axis=1)
        return delta, relative(qd), grad

    def regressor(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, B: np.ndarray,
                  cached: bool = False) -> np.ndarray:
        """Gamma (N k x n_params), sample-major: column j = ID(q, q', q''; e_j) (exact: ID is linear in phi).

        ``cached=False`` calls the self-contained :meth:`inverse_dynamics` per column (the headline
        baseline); ``cached=True`` computes :meth:`kinematics` once and only :meth:`wrenches` per column.
        """
        N = q.shape[0]
        G = np.empty((N * self.k, self.n_params))
        kin = self.kinematics(q, qd, qdd, B) if cached else None
        for j in range(self.n_params):
            e_j = np.eye(self.n_params)[j]
            G[:, j] = (self.wrenches(kin, e_j) if cached else self.inverse_dynamics(q, qd, qdd, B, e_j)).ravel()
        return G


def baseline_base(Gamma: np.ndarray, rtol: float) -> dict:
    """The numerical base by ``numpy.linalg.svd`` of the whole column-scaled Gamma.

    Parameters
    ----------
    Gamma : numpy.ndarray, shape (M, n)
        Stacked regressor.
    rtol : float
        Relative singular-value threshold [-]: rank r = #{sigma_j > rtol sigma_1}.

    Returns
    -------
    dict
        ``scale`` (1 / column norms, 0 for columns of rounding noise), ``U``, ``s``, ``Vt`` (the
        thin SVD of Gamma D^-1) and ``rank``; the base parameters are phi_b = V_1' D phi.
    """
    d = np.linalg.norm(Gamma, axis=0)
    # columns of rounding noise (norm <= 1e-12 of the largest) are zeroed, not scaled up to unit norm
    scale = np.where(d > 1e-12 * d.max(), 1.0 / np.where(d > 0, d, 1.0), 0.0)
    U, s, Vt = np.linalg.svd(Gamma * scale, full_matrices=False)
    return {"scale": scale, "U": U, "s": s, "Vt": Vt, "rank": int(np.sum(s > rtol * s[0]))}


def baseline_solve(base: dict, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Least squares on the numerical base: phi_b = Sigma_1^-1 U_1' y [units of V_1' D phi].

    Returns
    -------
    phi_b : numpy.ndarray, shape (r,)
    phi_full : numpy.ndarray, shape (n,)
        D^-1 V_1 phi_b, a full parameter vector whose base values are phi_b.
    """
    r = base["rank"]
    phi_b = (base["U"][:, :r].T @ y) / base["s"][:r]
    return phi_b, base["scale"] * (base["Vt"][:r].T @ phi_b)


# =========================================================================================== main
def _rel(a, b, ref=None) -> float:
    """||a - b|| / ||ref|| (ref defaults to b)."""
    ref = b if ref is None else ref
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(ref))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=10000, help="samples of the identification trajectory")
    ap.add_argument("--validation", type=int, default=2000, help="samples of the validation trajectory")
    ap.add_argument("--rtol", type=float, default=1e-6, help="rank threshold sigma_j > rtol sigma_1 (scaled columns)")
    ap.add_argument("--per-sample", type=int, default=10,
                    help="samples on which the per-sample-loop baseline is timed and extrapolated (0: skip)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the identification trajectory (validation: seed + 1)")
    args = ap.parse_args()
    if args.samples < 100 or args.validation < 10 or args.per_sample < 0:
        raise SystemExit("bench_identify: --samples must be >= 100, --validation >= 10, --per-sample >= 0")

    from camber.ocp.identification.base_parameters import null_columns, svd_base
    from camber.ocp.identification.linear import weighted_least_squares
    from camber.symbolic.mechanics.regressor import RegressorForm
    from camber.symbolic.vehicles.pushrod_suspension import load_pushrod

    try:
        try:
            from threadpoolctl import threadpool_info
            threads = ", ".join(f"{i['internal_api']} {i['num_threads']}" for i in threadpool_info())
        except ImportError:
            threads = f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}"
        t = time.perf_counter()
        ps = load_pushrod()
        system = ps.system
        t_load = time.perf_counter() - t
        t = time.perf_counter()
        q, qd, qdd = excitation_samples(system, args.samples, args.seed)
        t_data = time.perf_counter() - t
        t = time.perf_counter()
        qv, qdv, qddv = excitation_samples(system, args.validation, args.seed + 1)
        t_val = time.perf_counter() - t
        print(f"seed 004 push-rod suspension: {len(system.bodies)} bodies, {system.n} coordinates, "
              f"{system.constraints.shape[0]} constraints, {system.dof()} DOF; loaded in {t_load:.1f} s; BLAS threads: "
              f"{threads}")
        print(f"excitation: {args.samples} samples (seed {args.seed}) in {t_data:.1f} s, validation {args.validation} "
              f"(seed {args.seed + 1}) in {t_val:.1f} s (shared, not timed in the ratio); independent "
              f"{', '.join(INDEPENDENT)}")

        # ---------------------------------------------------------------------------- camber
        tc = {}
        t = time.perf_counter()
        rf = RegressorForm(system, list(INDEPENDENT), ps.elements(), gravity=GRAVITY)
        rf._body_fns, rf._element_fns                     # lambdify the symbolic pieces (cached properties)
        tc["build"] = time.perf_counter() - t
        names = [p.name for p in rf.parameters]
        phi_true = rf.parameter_vector(ps.parameter_values())
        t = time.perf_counter()
        Gc = rf.stack(q, qd, qdd)
        tc["regressor"] = time.perf_counter() - t
        y = Gc @ phi_true                                 # noise-free "measured" forces, K phi_true
        t = time.perf_counter()
        null = null_columns(Gc)
        base = svd_base(Gc, names, rtol=args.rtol, null=null, scale_columns=True)
        tc["base"] = time.perf_counter() - t
        t = time.perf_counter()
        est = weighted_least_squares(base.regressor(Gc), y, names=base.base_names, n_equations=rf.k)
        tc["WLS"] = time.perf_counter() - t
        camber_s = sum(tc.values())

        # ---------------------------------------------------------------------------- baseline
        tb = {"build": 0.0}
        nid = NumpyInverseDynamics(system, INDEPENDENT, ps.elements(), gravity=GRAVITY)
        if nid.n_params != len(names):
            raise CamberError(f"bench_identify: baseline has {nid.n_params} parameters, camber {len(names)}")
        t = time.perf_counter()
        B = nid.velocity_transformation(q)
        tb["B"] = time.perf_counter() - t
        t = time.perf_counter()
        Gb = nid.regressor(q, qd, qdd, B)
        tb["regressor"] = time.perf_counter() - t
        t = time.perf_counter()
        bl = baseline_base(Gb, args.rtol)
        tb["base"] = time.perf_counter() - t            # the SVD
        t = time.perf_counter()
        _, phi_full_b = baseline_solve(bl, y)
        tb["WLS"] = time.perf_counter() - t
        baseline_s = sum(tb.values())
        y_b = nid.inverse_dynamics(q, qd, qdd, B, phi_true).ravel()
        # variant: the per-sample kinematics computed once, only the wrenches per column
        t = time.perf_counter()
        Gb_cached = nid.regressor(q, qd, qdd, B, cached=True)
        t_cached = time.perf_counter() - t
        cached_s = baseline_s - tb["regressor"] + t_cached
        # variant: the literal per-sample loop (ID on one sample at a time), timed on a few, extrapolated
        K = min(args.per_sample, args.samples)
        t = time.perf_counter()
        Gb_loop = np.vstack([nid.regressor(q[i:i + 1], qd[i:i + 1], qdd[i:i + 1], B[i:i + 1]) for i in range(K)]
                            or [np.zeros((0, nid.n_params))])
        t_loop = (time.perf_counter() - t) / K * args.samples if K else float("nan")
        loop_s = baseline_s - tb["regressor"] + t_loop

        # ---------------------------------------------------------------------------- agreement
        Gcv = rf.stack(qv, qdv, qddv)
        Bv = nid.velocity_transformation(qv)
        Gbv = nid.regressor(qv, qdv, qddv, Bv, cached=True)
        y_val = Gcv @ phi_true
        pred_c = base.regressor(Gcv) @ est.values
        pred_b = Gbv @ phi_full_b
        Pt = base.values(phi_true)
        Pc = est.values                                   # = P phi_hat (camber's base)
        Pb = base.values(phi_full_b)                 # the baseline's estimate in camber's base
        agree = {
            "regressor_rel_diff": _rel(Gb, Gc),
            "regressor_cached_vs_headline": _rel(Gb_cached, Gb),
            "regressor_per_sample_vs_headline": _rel(Gb_loop, Gb[:rf.k * K]) if K else None,
            "forces_baseline_id_vs_K_phi": _rel(y_b, y),
            "validation_forces_rel_diff": _rel(pred_b, pred_c, y_val),
            "validation_camber_vs_truth": _rel(pred_c, y_val),
            "validation_baseline_vs_truth": _rel(pred_b, y_val),
            "estimates_rel_diff": _rel(Pb, Pc, Pt),
            "camber_estimate_vs_truth": _rel(Pc, Pt),
            "baseline_estimate_vs_truth": _rel(Pb, Pt),
        }

        print(f"\nGamma: {Gc.shape[0]} x {Gc.shape[1]} ({rf.k} equations x {args.samples} samples, {len(names)} "
              f"parameters); structurally null: {len(null)}; rank (sigma_j > {args.rtol:g} sigma_1, scaled columns): "
              f"camber {base.rank}, baseline {bl['rank']}; cond(Gamma_b) = {base.condition:.3g}")
        print(f"\n{'stage [s]':<28}{'camber':>10}{'baseline':>10}")
        rows = [("build (symbolic + lambdify)", tc["build"], tb["build"]),
                ("B (in camber's regressor)", float("nan"), tb["B"]),
                ("regressor Gamma", tc["regressor"], tb["regressor"]),
                ("null columns + SVD base", tc["base"], tb["base"]),
                ("least squares", tc["WLS"], tb["WLS"]),
                ("total", camber_s, baseline_s)]
        for label, a, b in rows:
            print(f"{label:<28}{'' if a != a else f'{a:.3f}':>10}{b:>10.3f}")
        print(f"ratio baseline / camber = {baseline_s / camber_s:.2f} (goal >= 5)")
        print(f"baseline variants: kinematics once, wrenches per column: regressor {t_cached:.3f} s, total "
              f"{cached_s:.3f} s, ratio {cached_s / camber_s:.2f}; per-sample loop (timed on {K} samples, "
              f"extrapolated to {args.samples}): regressor {t_loop:.1f} s, total {loop_s:.1f} s, ratio "
              f"{loop_s / camber_s:.1f}")
        print("\nagreement (goal 1e-8 relative):")
        for k, v in agree.items():
            print(f"  {k:<34}{'-' if v is None else f'{v:.3e}'}")
        out = {"benchmark": "identify_pushrod", "samples": args.samples, "rows": int(Gc.shape[0]),
               "parameters": len(names), "rtol": args.rtol, "camber_s": round(camber_s, 3),
               "baseline_s": round(baseline_s, 3), "ratio": round(baseline_s / camber_s, 2),
               **{f"camber_{k}_s": round(v, 3) for k, v in tc.items()},
               **{f"baseline_{k}_s": round(v, 3) for k, v in tb.items()},
               "baseline_cached_s": round(cached_s, 3), "ratio_cached": round(cached_s / camber_s, 2),
               "baseline_per_sample_s": round(loop_s, 1) if K else None,
               "ratio_per_sample": round(loop_s / camber_s, 1) if K else None,
               "null_columns": int(len(null)), "camber_rank": base.rank, "baseline_rank": bl["rank"],
               "condition": base.condition, "data_s": round(t_data, 2), **agree, "blas_threads": threads}
        print(json.dumps(out))
    finally:
        if _TMP_CACHE is not None:
            shutil.rmtree(_TMP_CACHE, ignore_errors=True)


if __name__ == "__main__":
    main()
