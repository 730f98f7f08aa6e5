"""Seed 004 end to end: dynamic parameters of the push-rod front suspension from rig data.

Mejía, Valero and Mata (2014) identify the dynamic parameters of a race car's push-rod front
suspension (22 moving bodies, 4 DOF) from virtual rig data and compare two reductions to base
parameters: SVD alone (method 1) and elimination of low-contribution parameters followed by SVD
(method 2); the abstract concludes that method 2 is the more robust with noise.  Their data came
from MSC Adams and the text gives no numbers (digest ``seed003_drift_seed004_identification.md``
PART 2, §2.5-2.7); this module reproduces the design on camber's illustrative geometry
(``camber/data/suspensions/pushrod_front.toml``):

1. **Model** (:class:`SuspensionRig`): :func:`~camber.symbolic.vehicles.pushrod_suspension.load_pushrod`,
   154 Euler-parameter coordinates, 150 constraints, 4 DOF.  Independent coordinates, wheel order
   FL, FR: the wheel-centre heights ``z_b4``, ``z_b16`` [m] (the wheel frames' origins are the wheel
   centres) and the wheels' second Euler parameters ``beta2_b4``, ``beta2_b16`` [-], which express
   the spin: the wheel frames are parallel to the vehicle axes at assembly and the spin axis is
   1 deg from y (camber), so ``beta2 = sin(theta/2) e_y`` with theta the wheel's rotation angle
   (e_y = 0.99985 for pure spin).  The regressor is
   :class:`~camber.symbolic.mechanics.regressor.RegressorForm` with gravity (0, 0, -9.81) m/s^2 and
   the five force elements (torsion bars ``t_L``, ``t_R``, anti-roll bar ``arb``, dampers
   ``strut_L``, ``strut_R``), each with a stiffness k and a damping c column: 220 inertial + 10 = 230
   parameters.
2. **Measured loads.**  The rig applies at each wheel centre a vertical force F_z [N] (global z,
   ISO 8855 up) and a torque T [N m] about the wheel's spin axis (right-handed, on the wheel), the
   tyre loads of §2.2 transferred to the wheel centre.  With their generalized-force matrix
   S (154 x 4) and the velocity transformation B (q' = B q'_ind), Jourdain's principle gives
   K phi = B' S tau; since D = B' S (4 x 4) is invertible for these coordinates, the 4 identification
   equations per sample are written directly in the measured loads,

       D^-1 K(q, q', q'') phi = tau = [F_z FL, F_z FR, T FL, T FR],

   so that noise on the loads is independent per row and per-equation weights 1/sigma_e^2 are exact.
3. **Forward model, independent of the regressor** (:meth:`SuspensionRig.forward_loads`): the
   Lagrange-multiplier inverse dynamics of digest eqs. (1)-(2).  Per body, the kinetic energy of
   eq. (2), T_i = 1/2 m r'^T r' - r'^T A skew(m u) G_bar beta' + 1/2 beta'^T G_bar^T I_O G_bar beta',
   is differentiated by SymPy into the mass matrix M_i = d^2 T_i / dq'^2 and the quadratic-velocity
   terms (d/dt dT/dq' - dT/dq - M q''); gravity is the external force Q_g = d/dq [g^T (m r + A m u)]
   and the elements Q_e = -(k delta + c delta') d(delta)/dq; then, sample by sample, the square
   system (eq. 1)

       M q'' - Q_g - Q_e = C_q^T lambda + S tau            (150 multipliers + 4 loads = 154 unknowns)

   is solved for lambda and tau.  It shares with the regressor only the kinematics along the
   trajectory (q, q', q''), the constraint Jacobian C_q and the element deflections delta(q); the
   inertial terms (energy and SymPy differentiation against body-frame Newton-Euler) and the
   elimination of the reactions (multipliers against the velocity transformation) are independent.
4. **Excitation**: periodic Fourier trajectories (Swevers) of the 4 independent coordinates, wheel
   travel +-40 mm about design, spin |beta2| <= 0.5 (+-60 deg), the left/right heave coefficients
   mixed with a strong out-of-phase part so the anti-roll bar twists; optimised for cond(Gamma_b)
   (:func:`~camber.ocp.identification.excitation.optimize_excitation`, few harmonics and samples, a
   ``max_iter``).  Validation trajectories have another fundamental frequency and other phases.
5. **Identification** (:func:`seed004_identification`): structurally null columns (over random
   states, :func:`~camber.ocp.identification.base_parameters.structural_null_columns`), method 1
   (:func:`~camber.ocp.identification.base_parameters.svd_base`), method 2
   (:func:`~camber.ocp.identification.base_parameters.eliminate_low_contribution`: contribution
   c_j = max over equations of ||Gamma_e,j phi_ref,j|| / ||tau_e|| with phi_ref the design values;
   a removal is accepted while the weighted relative prediction error on the identification data
   stays <= the full model's plus ``margin``; then SVD), QR-pivot groupings for the record,
   weighted least squares with standard deviations, and cross-validation on unseen trajectories,
   each without and with noise.

Noise: Gaussian, independent per sample and channel, sigma_e = ``noise`` x RMS of channel e of the
noise-free identification loads (N for forces, N m for torques); validation data get noise of the
same sigma_e.  Units SI throughout; axes ISO 8855 (x forward, y left, z up), wheel order FL, FR.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Sequence

import numpy as np
import sympy as sp

from camber.symbolic.errors import CamberError
from camber.symbolic.mechanics.constraints import euler_G_bar, euler_rotation, vectorized
from camber.symbolic.mechanics.kinematics import skew
from camber.symbolic.mechanics.regressor import RegressorForm, TorsionSpringDamper
from camber.symbolic.vehicles.pushrod_suspension import load_pushrod

from .base_parameters import (BaseParameters, Elimination, eliminate_low_contribution, null_columns, qr_base,
                              random_states, stack_regressor, svd_base, numerical_rank, _r_factor)
from .excitation import (ExcitationLimits, ExcitationResult, FourierTrajectory, limit_usage, optimize_excitation,
                         random_trajectory)
from .linear import CrossValidation, LinearEstimate, cross_validate, weighted_least_squares

__all__ = ["SuspensionRig", "build_rig", "MethodResult", "SuspensionIdentification", "seed004_identification",
           "INDEPENDENT", "EQUATIONS", "rig_trajectory", "stage_timings", "RigMeasurement",
           "identify_rig_measurements"]

#: Independent coordinates, wheel order FL, FR: wheel-centre heights [m], wheel Euler parameter beta2 [-].
INDEPENDENT = ("z_b4", "z_b16", "beta2_b4", "beta2_b16")

#: The measured loads, one identification equation each: vertical force [N], spin torque [N m].
EQUATIONS = ("Fz_FL", "Fz_FR", "T_FL", "T_FR")

_WHEELS = (4, 16)           # Table 1 numbers of the left (FL) and right (FR) wheels
_UPRIGHTS = (3, 17)
_CHUNK = 128                # samples per dense 154 x 154 solve in the forward model
_TWO_PI = 2.0 * np.pi


# ------------------------------------------------------------------------------------ the model
def _lagrange_body_functions(gravity: Sequence[float]):
    """Digest eqs. (1)-(2) for one generic Euler-parameter body, lambdified.

    Returns a function ``E(beta, beta_d, r_dd, beta_dd, phi)`` of stacks (N, 4), (N, 4), (N, 3),
    (N, 4), (N, 10) giving (N, 7): ``d/dt dT/dq' - dT/dq - Q_g`` in the body's coordinates
    (x, y, z, beta0..beta3), with T the kinetic energy of eq. (2) (body frame not centroidal) and
    Q_g = d/dq [g^T (m r + A m u)] the gravity force (digest §2.4: gravity as an external force).
    """
    b = sp.symbols("b0:4", real=True)
    bd = sp.symbols("bd0:4", real=True)
    rd = sp.symbols("rd0:3", real=True)
    rdd = sp.symbols("rdd0:3", real=True)
    bdd = sp.symbols("bdd0:4", real=True)
    m, mx, my, mz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz = sp.symbols("m mx my mz Ixx Ixy Ixz Iyy Iyz Izz", real=True)
    A = euler_rotation(list(b))
    G = euler_G_bar(list(b))
    mu = sp.Matrix([mx, my, mz])
    I_O = sp.Matrix([[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]])
    r_dot, beta_dot = sp.Matrix(rd), sp.Matrix(bd)
    # eq. (2): T = 1/2 m r'r' - r'^T A skew(m u) G beta' + 1/2 beta'^T G^T I_O G beta'
    T = (m * (r_dot.T * r_dot)[0] / 2 - (r_dot.T * A * skew(mu) * G * beta_dot)[0]
         + (beta_dot.T * G.T * I_O * G * beta_dot)[0] / 2)
    T = sp.expand(T)
    qd = list(rd) + list(bd)
    qdd = list(rdd) + list(bdd)
    p = [T.diff(v) for v in qd]                                    # dT/dq'
    g = sp.Matrix([float(x) for x in gravity])
    V_neg = sp.expand((g.T * (m * sp.Matrix(sp.symbols("x y z")) + A * mu))[0])   # -V (V: gravity potential)
    rows = []
    for i in range(7):
        inertia = sum((p[i].diff(v) * a for v, a in zip(qd, qdd)), sp.S.Zero)    # M q''
        # d/dt dT/dq' = M q'' + sum_k d(dT/dq'_i)/dbeta_k beta'_k  (T does not depend on r)
        quad = sum((p[i].diff(bk) * bdk for bk, bdk in zip(b, bd)), sp.S.Zero)
        dT_dq = T.diff(b[i - 3]) if i >= 3 else sp.S.Zero
        Qg = V_neg.diff(sp.Symbol("xyz"[i])) if i < 3 else V_neg.diff(b[i - 3])
        rows.append(inertia + quad - dT_dq - Qg)
    phi = [m, mx, my, mz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz]
    return vectorized([list(b), list(bd), list(rd), list(rdd), list(bdd), phi], rows)


@dataclass(eq=False)
class SuspensionRig:
    """The seed 004 suspension on a virtual rig: model, regressor, forward model.  Build with :func:`build_rig`.

    Attributes
    ----------
    suspension : PushrodSuspension
        :func:`load_pushrod` result (bodies ``b1`` ... ``b22``, Table 1 numbering).
    form : RegressorForm
        Regressor with gravity and the five force elements (230 parameters).
    names : tuple of str
        Parameter names (``m_b1`` ... ``Izz_b22``, ``k_t_L``, ``c_t_L``, ...).
    phi_true : numpy.ndarray
        Design values of the parameters (the truth of the virtual rig), SI.
    q_design : numpy.ndarray
        Independent coordinates at assembly (z_FL, z_FR [m], beta2_FL, beta2_FR [-]).
    limits : ExcitationLimits
        Travel, speed and acceleration limits of the independent coordinates.
    spin_axes : tuple of numpy.ndarray
        Spin axes of the FL and FR wheels in wheel-body axes (unit).
    """

    suspension: object
    form: RegressorForm
    names: tuple
    phi_true: np.ndarray
    q_design: np.ndarray
    limits: ExcitationLimits
    spin_axes: tuple
    timings: dict = field(default_factory=dict)

    @property
    def system(self):
        """The ClosedLoopSystem (154 coordinates, 150 constraints)."""
        return self.suspension.system

    @property
    def n_parameters(self) -> int:
        """Number of parameters (230)."""
        return len(self.names)

    # --- kinematics -------------------------------------------------------------------------
    def states(self, q_ind, qd_ind, qdd_ind) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """All coordinates, rates and accelerations (N, 154) from the independent ones (N, 4).

        Parameters
        ----------
        q_ind, qd_ind, qdd_ind : array_like, shape (N, 4)
            :data:`INDEPENDENT` values [m, m, -, -], rates [m/s, 1/s] and accelerations [m/s^2, 1/s^2].
        """
        q_ind, qd_ind, qdd_ind = (self._ind(x, n) for x, n in ((q_ind, "q_ind"), (qd_ind, "qd_ind"),
                                                               (qdd_ind, "qdd_ind")))
        s = self.system
        q = s.solve_positions(dict(zip(INDEPENDENT, q_ind.T)))
        qd = s.velocities(q, dict(zip(INDEPENDENT, qd_ind.T)))
        qdd = s.accelerations(q, qd, dict(zip(INDEPENDENT, qdd_ind.T)))
        return q, qd, qdd

    @staticmethod
    def _ind(x, name: str) -> np.ndarray:
        a = np.atleast_2d(np.asarray(x, dtype=float))
        if a.ndim != 2 or a.shape[1] != 4:
            raise CamberError(f"{name}: expected shape (N, 4) for {', '.join(INDEPENDENT)}, got {np.shape(x)}")
        if not np.all(np.isfinite(a)):
            raise CamberError(f"{name}: contains NaN or inf")
        return a

    # --- the loads' generalized forces -------------------------------------------------------
    def load_matrix(self, q) -> np.ndarray:
        """S (N, 154, 4): generalized forces of unit loads [F_z FL, F_z FR, T FL, T FR].

        F_z acts at the wheel centre (the wheel frame's origin) along global z: dr/dq' = [0, 0, 1] on
        the wheel's z coordinate.  T acts on the wheel about its spin axis h (body axes); its virtual
        work n_bar' delta(pi_bar) with delta(pi_bar) = G_bar delta(beta) gives G_bar' h on the wheel's
        Euler parameters (digest eq. 3).
        """
        q = np.atleast_2d(q)
        s = self.system
        S = np.zeros((q.shape[0], s.n, 4))
        for k, (n, h) in enumerate(zip(_WHEELS, self.spin_axes)):
            S[:, s.index(f"z_b{n}"), k] = 1.0
            i0 = s.index(f"beta0_b{n}")
            b0, b1, b2, b3 = q[:, i0:i0 + 4].T
            G = 2 * np.stack([np.stack([-b1, b0, b3, -b2], 1), np.stack([-b2, -b3, b0, b1], 1),
                              np.stack([-b3, b2, -b1, b0], 1)], 1)            # (N, 3, 4)
            S[:, i0:i0 + 4, 2 + k] = np.einsum("nij,i->nj", G, h)
        return S

    # --- regressor ---------------------------------------------------------------------------
    def regressor(self, q, qd, qdd) -> np.ndarray:
        """Identification regressor (N, 4, 230): rows D^-1 K with D = B' S, so that row e times phi
        is the measured load :data:`EQUATIONS` [e] (N or N m)."""
        q, qd, qdd = (np.atleast_2d(x) for x in (q, qd, qdd))
        K = self.form.evaluate(q, qd, qdd)                                   # (N, 4, p)
        B = self.system.velocity_transformation(q, INDEPENDENT)             # (N, n, 4)
        D = np.einsum("nik,nij->nkj", B, self.load_matrix(q))               # B' S
        return np.linalg.solve(D, K)

    def regressor_ind(self, q_ind, qd_ind, qdd_ind) -> np.ndarray:
        """:meth:`regressor` from the independent coordinates (N, 4): the callable for
        :func:`~camber.ocp.identification.excitation.optimize_excitation`."""
        return self.regressor(*self.states(q_ind, qd_ind, qdd_ind))

    # --- forward model (independent path) -----------------------------------------------------
    @cached_property
    def _lagrange(self):
        return _lagrange_body_functions(self.form.gravity)

    @cached_property
    def _element_fns(self) -> list:
        s = self.system
        out = []
        for e in self.form.elements:
            delta = e.deflection()
            syms = sorted(delta.free_symbols & set(s.q), key=s.q.index)
            out.append((vectorized([syms], [delta] + [delta.diff(c) for c in syms]),
                        np.array([s.q.index(c) for c in syms], dtype=int)))
        return out

    def forward_loads(self, q, qd, qdd, phi=None, return_multipliers: bool = False):
        """Rig loads tau (N, 4) that produce the motion (q, q', q''): Lagrange-multiplier inverse dynamics.

        Solves digest eq. (1), ``M q'' + h - Q_g - Q_e = C_q' lambda + S tau``, per sample for the 150
        multipliers and the 4 loads (a square 154 x 154 system; see the module docstring): M and h
        from the kinetic energy of eq. (2), gravity Q_g, elements Q_e = -(k delta + c delta') delta_q.
        Independent of :meth:`regressor` but for the kinematics, C_q and delta(q).

        Parameters
        ----------
        q, qd, qdd : array_like, shape (N, 154)
            Consistent coordinates, rates and accelerations (:meth:`states`).
        phi : array_like, shape (230,), optional
            Parameters (default the design values :attr:`phi_true`), order :attr:`names`.
        return_multipliers : bool
            Also return lambda (N, 150).

        Returns
        -------
        numpy.ndarray
            tau (N, 4): F_z FL, F_z FR [N] (up), T FL, T FR [N m] (about the spin axes).
        """
        s = self.system
        q, qd, qdd = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (q, qd, qdd))
        phi = self.phi_true if phi is None else np.asarray(phi, dtype=float)
        if phi.shape != (self.n_parameters,):
            raise CamberError(f"phi: expected {self.n_parameters} parameters, got shape {phi.shape}")
        N = q.shape[0]
        lhs = np.zeros((N, s.n))
        for i in range(len(s.bodies)):
            sl = slice(7 * i, 7 * i + 7)
            ph = np.broadcast_to(phi[10 * i:10 * i + 10], (N, 10))
            lhs[:, sl] = self._lagrange(q[:, sl][:, 3:], qd[:, sl][:, 3:], qd[:, sl][:, :3], qdd[:, sl][:, :3],
                                        qdd[:, sl][:, 3:], ph)
        off = 10 * len(s.bodies)
        for j, (fn, cols) in enumerate(self._element_fns):
            k, c = phi[off + 2 * j], phi[off + 2 * j + 1]
            vals = fn(q[:, cols])
            delta, grad = vals[:, 0], vals[:, 1:]
            rate = np.einsum("nj,nj->n", grad, qd[:, cols])
            lhs[:, cols] += (k * delta + c * rate)[:, None] * grad          # -Q_e moved to the left
        S = self.load_matrix(q)
        tau = np.zeros((N, 4))
        lam = np.zeros((N, s.constraints.shape[0]))
        for a in range(0, N, _CHUNK):
            sl = slice(a, a + _CHUNK)
            Cq = s.jacobian_values(q[sl])                                    # (n_c, 150, 154)
            Amat = np.concatenate([np.swapaxes(Cq, 1, 2), S[sl]], axis=2)    # [C_q', S]  (n_c, 154, 154)
            x = np.linalg.solve(Amat, lhs[sl][:, :, None])[:, :, 0]
            lam[sl], tau[sl] = x[:, :-4], x[:, -4:]
        return (tau, lam) if return_multipliers else tau


def build_rig(path: str | Path | None = None, *, travel: float = 0.040, spin: float = 0.5,
              speed: Sequence[float] = (1.0, 6.0), acceleration: Sequence[float] = (40.0, 150.0)) -> SuspensionRig:
    """Build the seed 004 rig: model, regressor, limits (symbolic set-up, 10-30 s the first time).

    Parameters
    ----------
    path : str or Path, optional
        Push-rod geometry file (default: the bundled illustrative ``pushrod_front.toml``).
    travel : float
        Wheel-centre travel about design, +- [m] (default 0.040).
    spin : float
        Limit on |beta2| of each wheel [-] (0.5 is +-60 deg of spin).
    speed : (float, float)
        |z'| [m/s] and |beta2'| [1/s] limits.
    acceleration : (float, float)
        |z''| [m/s^2] and |beta2''| [1/s^2] limits.

    Returns
    -------
    SuspensionRig
    """
    for name, v in (("travel", travel), ("spin", spin)):
        if not (np.isfinite(v) and v > 0):
            raise CamberError(f"build_rig: {name} must be > 0, got {v!r}")
    if not 0 < spin < 0.9:
        raise CamberError(f"build_rig: spin limit on |beta2| must be in (0, 0.9), got {spin}")
    timings = {}
    t0 = time.perf_counter()
    susp = load_pushrod(path)
    s = susp.system
    q0 = s.assembly()
    timings["load"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    form = RegressorForm(s, list(INDEPENDENT), susp.elements(), gravity=(0.0, 0.0, -9.81))
    names = tuple(p.name for p in form.parameters)
    phi_true = form.parameter_vector(susp.parameter_values())
    timings["regressor_setup"] = time.perf_counter() - t0
    z = np.array([q0[s.index(c)] for c in INDEPENDENT[:2]])
    qd_max = np.array([speed[0], speed[0], speed[1], speed[1]], dtype=float)
    qdd_max = np.array([acceleration[0], acceleration[0], acceleration[1], acceleration[1]], dtype=float)
    limits = ExcitationLimits(q_min=np.r_[z - travel, -spin, -spin], q_max=np.r_[z + travel, spin, spin],
                              qd_max=qd_max, qdd_max=qdd_max)
    axes = []
    for w, u in zip(_WHEELS, _UPRIGHTS):
        j = susp.data.joint(w, u)
        axes.append(susp.bodies[w].A0.T @ j.axes[0])
    return SuspensionRig(suspension=susp, form=form, names=names, phi_true=phi_true,
                         q_design=np.r_[z, 0.0, 0.0], limits=limits, spin_axes=tuple(axes), timings=timings)


# ------------------------------------------------------------------------------- trajectories
def rig_trajectory(rig: SuspensionRig, *, n_harmonics: int = 3, frequency: float = _TWO_PI, seed=0,
                   roll: float = 0.7, fill: float = 0.9) -> FourierTrajectory:
    """A random Fourier trajectory of the 4 independent coordinates with a strong roll component.

    The right wheel's heave coefficients are ``-roll`` times the left's plus ``(1 - roll)`` times
    independent random ones (so the left and right wheels move largely out of phase and the anti-roll
    bar twists); the spins are random.  Centred at design and scaled so the tightest of the travel,
    speed and acceleration limits is used to ``fill``.

    Parameters
    ----------
    rig : SuspensionRig
    n_harmonics : int
        Harmonics L.
    frequency : float
        Fundamental frequency w_f [rad/s].
    seed : int
        Random seed (the phases).
    roll : float
        Out-of-phase share in [0, 1].
    fill : float
        Fraction of the tightest limit used, (0, 1].
    """
    if not 0.0 <= roll <= 1.0:
        raise CamberError(f"rig_trajectory: roll must be in [0, 1], got {roll}")
    base = random_trajectory(rig.limits, n_harmonics, frequency, seed=seed, fill=1.0)
    a, b = base.a.copy(), base.b.copy()
    a[1] = -roll * a[0] + (1 - roll) * a[1]
    b[1] = -roll * b[0] + (1 - roll) * b[1]
    q0 = 0.5 * (rig.limits.q_min + rig.limits.q_max)
    traj = FourierTrajectory(q0, a, b, frequency)
    q, qd, qdd = traj(traj.times(40 * n_harmonics + 1))
    half = 0.5 * (rig.limits.q_max - rig.limits.q_min)
    ratio = max(np.max(np.abs(q - q0) / half), np.max(np.abs(qd) / rig.limits.qd_max),
                np.max(np.abs(qdd) / rig.limits.qdd_max))
    return FourierTrajectory(q0, a * fill / ratio, b * fill / ratio, frequency)


# ------------------------------------------------------------------------------------- results
@dataclass(frozen=True)
class RigMeasurement:
    """One rig run: the independent coordinates' motion and the measured loads (SI).

    Attributes
    ----------
    q_ind, qd_ind, qdd_ind : numpy.ndarray, shape (N, 4)
        :data:`INDEPENDENT` in wheel order FL, FR: wheel-centre heights z [m] (global z, up), the wheels'
        Euler parameters beta2 [-]; their rates [m/s, 1/s] and accelerations [m/s^2, 1/s^2].
    tau : numpy.ndarray, shape (N, 4)
        Measured loads :data:`EQUATIONS`: F_z FL, F_z FR [N] (global z, up), T FL, T FR [N m] (about
        the spin axes, on the wheel).
    t : numpy.ndarray or None, shape (N,)
        Times [s].
    tau_true : numpy.ndarray or None, shape (N, 4)
        Noise-free loads (virtual rig only; None for measured data, which have no truth).
    name : str
        Where the run comes from (a file name or ``rig_data``, ``validation_1`` ...).
    """

    q_ind: np.ndarray
    qd_ind: np.ndarray
    qdd_ind: np.ndarray
    tau: np.ndarray
    t: np.ndarray | None = None
    tau_true: np.ndarray | None = None
    name: str = ""

    @property
    def samples(self) -> int:
        """Number of samples N."""
        return int(np.shape(self.tau)[0])


def _measurement(m, what: str) -> RigMeasurement:
    """``m`` (a :class:`RigMeasurement`, an object with q_ind, qd_ind, qdd_ind, tau, or a 4-tuple of
    them) checked: four finite (N, 4) arrays of one N."""
    if isinstance(m, (tuple, list)):
        if len(m) != 4:
            raise CamberError(f"{what}: expected (q_ind, qd_ind, qdd_ind, tau), got {len(m)} items")
        arrays, t, name = list(m), None, what
    else:
        try:
            arrays = [m.q_ind, m.qd_ind, m.qdd_ind, m.tau]
        except AttributeError:
            raise CamberError(f"{what}: expected a RigMeasurement, RigData or (q_ind, qd_ind, qdd_ind, tau), "
                              f"got {type(m).__name__}") from None
        t, name = getattr(m, "t", None), str(getattr(m, "name", "") or getattr(m, "path", "") or what)
    out = []
    for label, a in zip(("q_ind", "qd_ind", "qdd_ind", "tau"), arrays):
        a = np.asarray(a, dtype=float)
        if a.ndim != 2 or a.shape[1] != 4:
            cols = INDEPENDENT if label != "tau" else EQUATIONS
            raise CamberError(f"{name}: {label}: expected shape (N, 4) for {', '.join(cols)}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise CamberError(f"{name}: {label}: contains NaN or inf")
        out.append(a)
    if len({a.shape[0] for a in out}) != 1:
        raise CamberError(f"{name}: q_ind, qd_ind, qdd_ind and tau have different sample counts "
                          f"({', '.join(str(a.shape[0]) for a in out)})")
    tau_true = None if isinstance(m, (tuple, list)) else getattr(m, "tau_true", None)
    return RigMeasurement(*out, t=None if t is None else np.asarray(t, float), tau_true=tau_true, name=name)


@dataclass(frozen=True)
class MethodResult:
    """One reduction method at one noise level.

    Attributes
    ----------
    method : str
        ``'svd'`` (method 1) or ``'elimination+svd'`` (method 2).
    noise : float
        Relative noise level of the data it was identified from (0 or the run's ``noise``).
    base : BaseParameters
        The base set (method 2: the SVD of the columns kept).
    elimination : Elimination or None
        Method 2's elimination record (contributions, steps, threshold).
    estimate : LinearEstimate
        Weighted least-squares estimate of the base parameters with standard deviations.
    reference : numpy.ndarray or None
        P phi_true, the base parameters of the true parameters (method 2: with the removed ones left
        out, i.e. the values the reduced model would have if it were exact).  None for measured data
        (no truth), like the next three.
    identification_error : float or None
        ||phi_b_hat - P phi_true|| / ||P phi_true|| [-].
    max_z : float or None
        max_j |phi_b_hat_j - (P phi_true)_j| / std_j (inf when a std is 0).
    within_3_sigma : float or None
        Fraction of base parameters within 3 std of P phi_true.
    fit_error : float
        ||tau - Gamma_b phi_b_hat|| / ||tau|| on the identification data [-].
    validation : list of CrossValidation
        Against the validation measurements (same noise level as the identification).
    validation_truth : list of CrossValidation
        Against the noise-free validation loads (model error alone); empty for measured data.
    scale : numpy.ndarray
        Channel scales s_e (N, N, N m, N m): the estimates and errors are of the row-scaled
        equations (loads / s_e), so an RMS of ``noise`` is the noise level.
    """

    method: str
    noise: float
    base: BaseParameters
    elimination: Elimination | None
    estimate: LinearEstimate
    reference: np.ndarray | None
    identification_error: float | None
    max_z: float | None
    within_3_sigma: float | None
    fit_error: float
    validation: list
    validation_truth: list
    scale: np.ndarray

    @property
    def n_base(self) -> int:
        """Number of base parameters."""
        return self.base.rank

    @property
    def condition(self) -> float:
        """cond(W^1/2 Gamma_b) of the weighted base regressor on the identification data."""
        return self.estimate.condition

    def row(self) -> dict:
        """A flat record of the key numbers (JSON-friendly); None where there is no truth (measured data)
        or no validation set."""
        def mean(cvs):
            return float(np.mean([c.relative_error for c in cvs])) if cvs else None

        rms = np.mean([c.rms_per_equation for c in self.validation], axis=0) if self.validation else None
        return {"method": self.method, "noise": self.noise, "n_base": self.n_base,
                "n_removed": len(self.base.removed), "condition": self.condition,
                "identification_error": self.identification_error, "max_z": self.max_z,
                "within_3_sigma": self.within_3_sigma, "fit_error": self.fit_error,
                "cv_relative_error": mean(self.validation),
                "cv_truth_relative_error": mean(self.validation_truth),
                "cv_rms_per_equation": None if rms is None else rms.tolist(),
                "cv_rms_per_equation_si": None if rms is None else (rms * self.scale).tolist()}


@dataclass(frozen=True)
class SuspensionIdentification:
    """Seed 004 identification: both methods with and without noise.  See :func:`seed004_identification`
    (virtual rig) and :func:`identify_rig_measurements` (measured data: no truth, so ``phi_true``,
    ``trajectory`` and ``agreement`` are None, one noise level, estimated from the fit).

    Attributes
    ----------
    names : tuple of str
        The 230 parameter names.
    phi_true : numpy.ndarray or None
        Design (true) values; None for measured data.
    null : tuple of int
        Structurally null columns.
    rank_over_samples : list of int
        Numerical rank of the non-null regressor on independent random state sets.
    excitation : ExcitationResult or None
        The excitation optimisation (None when not optimised).
    trajectory : FourierTrajectory or None
        Identification trajectory (None for measured data).
    validation_trajectories : list of FourierTrajectory
    samples : int
        Samples of the identification trajectory (one period) or of the measured identification set.
    noise : float
        Relative noise level (measured data: estimated, sqrt(sigma_hat^2) of method 1's scaled equations).
    sigma : numpy.ndarray
        Noise standard deviation per equation (N, N, N m, N m) (measured data: given, or estimated
        from method 1's residual per channel).
    agreement : float or None
        max |D^-1 K phi_true - tau_forward| / max |tau_forward| per channel on the identification
        data (regressor against the independent forward model); None for measured data.
    methods : dict
        ``{(method, noise): MethodResult}`` for method in ('svd', 'elimination+svd') and noise in (0, noise)
        (measured data: the one estimated level).
    qr : BaseParameters
        QR-pivot base set (physical groupings, for the record).
    timings : dict
        Seconds per stage.
    rtol : float
        Rank threshold used (relative, on the row- and column-scaled regressor).
    scale : numpy.ndarray
        Channel scales s_e [N, N, N m, N m] (RMS of the noise-free identification loads; measured data:
        of the measured loads, or the given sigmas).
    measurements : tuple of RigMeasurement
        The data: the identification set first, then the validation sets (what
        :func:`camber.ocp.identification.rig_data.rig_data_csv` writes).
    """

    names: tuple
    phi_true: np.ndarray | None
    null: tuple
    rank_over_samples: list
    excitation: ExcitationResult | None
    trajectory: FourierTrajectory | None
    validation_trajectories: list
    samples: int
    noise: float
    sigma: np.ndarray
    agreement: float | None
    methods: dict
    qr: BaseParameters
    timings: dict
    rtol: float
    scale: np.ndarray
    measurements: tuple = ()

    @property
    def has_truth(self) -> bool:
        """Whether the data come from the virtual rig with a known truth (False for measured data)."""
        return self.phi_true is not None

    def method(self, name: str, noisy: bool) -> MethodResult:
        """The result of method ``'svd'`` or ``'elimination+svd'`` identified from noisy or clean data."""
        key = (name, self.noise if noisy else 0.0)
        if key not in self.methods:
            raise CamberError(f"method: unknown {name!r}; valid: svd, elimination+svd")
        return self.methods[key]

    def rows(self) -> list[dict]:
        """One record per (method, noise level)."""
        return [r.row() for r in self.methods.values()]

    @property
    def paper_conclusion_holds(self) -> bool | None:
        """Whether method 2 predicts the noise-free validation loads better than method 1 when both
        are identified from noisy data (the abstract's claim); None without a truth (measured data)."""
        m1, m2 = self.method("svd", True), self.method("elimination+svd", True)
        if not (m1.validation_truth and m2.validation_truth):
            return None
        return bool(np.mean([c.relative_error for c in m2.validation_truth])
                    < np.mean([c.relative_error for c in m1.validation_truth]))

    def to_json(self) -> str:
        """The key numbers as one JSON object."""
        return json.dumps({"samples": self.samples, "noise": self.noise, "sigma": self.sigma.tolist(),
                           "has_truth": self.has_truth, "sources": [m.name for m in self.measurements],
                           "n_parameters": len(self.names), "n_null": len(self.null),
                           "rank_over_samples": self.rank_over_samples, "agreement": self.agreement,
                           "excitation_condition": None if self.excitation is None else self.excitation.condition,
                           "excitation_condition_start": None if self.excitation is None
                           else self.excitation.condition_start,
                           "paper_conclusion_holds": self.paper_conclusion_holds,
                           "methods": self.rows(), "timings": self.timings})

    def report(self, groupings: int = 12) -> str:
        """A readable text report: model, excitation or data, base sets, errors, conclusion, timings.

        Measured data (no truth): the columns against the truth are shown as ``-`` and the paper's
        conclusion is not assessed; the quality is the fit residual, the standard deviations and the
        cross-validation on the validation sets.

        Parameters
        ----------
        groupings : int
            How many QR-pivot groupings to print (all: ``len(self.qr.combinations())``).
        """
        def cell(v, width: int, spec: str) -> str:
            return f"{'-':>{width}s}" if v is None else f"{v:>{width}{spec}}"

        L = []
        L.append("seed 004 identification: push-rod front suspension (illustrative geometry), 22 bodies, 4 DOF")
        L.append(f"parameters {len(self.names)} (220 inertial + {len(self.names) - 220} spring/damper); "
                 f"structurally null {len(self.null)}; base rank over random samples {self.rank_over_samples}")
        if self.trajectory is not None:
            L.append(f"identification trajectory: {self.samples} samples over one period "
                     f"({self.trajectory.period:.3g} s, {self.trajectory.n_harmonics} harmonics); "
                     f"{len(self.validation_trajectories)} validation trajectories at "
                     + ", ".join(f"{t.frequency / _TWO_PI:.3g} Hz" for t in self.validation_trajectories))
        else:
            names = [m.name for m in self.measurements]
            L.append(f"measured data (no truth): identification set {names[0] if names else '?'} ({self.samples} "
                     f"samples); validation sets: {', '.join(names[1:]) or 'none'}")
        if self.excitation is not None:
            e = self.excitation
            L.append(f"excitation optimisation: cond(Gamma_b) {e.condition_start:.4g} -> {e.condition:.4g} "
                     f"({e.iterations} iterations, {e.evaluations} evaluations, {e.seconds:.1f} s, "
                     f"{e.times.size} samples)")
        if self.agreement is not None:
            L.append(f"regressor vs Lagrange-multiplier forward model: max relative difference {self.agreement:.2e}")
        if self.has_truth:
            L.append(f"noise: sigma = {self.noise:g} x RMS per channel = "
                     + ", ".join(f"{n} {s:.4g}" for n, s in zip(EQUATIONS, self.sigma)))
        else:
            L.append(f"rows scaled by s_e = " + ", ".join(f"{n} {s:.4g}" for n, s in zip(EQUATIONS, self.scale))
                     + f"; noise estimated from method 1's residual: {self.noise:.4g} x s_e, sigma = "
                     + ", ".join(f"{n} {s:.4g}" for n, s in zip(EQUATIONS, self.sigma)))
        L.append("")
        L.append(f"{'method':>16s} {'noise':>9s} {'n_b':>4s} {'cond':>10s} {'id err':>10s} {'max|z|':>8s} "
                 f"{'in 3sig':>7s} {'fit err':>9s} {'cv err':>9s} {'cv truth':>9s}")
        for r in self.rows():
            L.append(f"{r['method']:>16s} {r['noise']:>9.3g} {r['n_base']:>4d} {r['condition']:>10.4g} "
                     f"{cell(r['identification_error'], 10, '.3e')} {cell(r['max_z'], 8, '.3g')} "
                     f"{cell(r['within_3_sigma'], 7, '.3f')} {r['fit_error']:>9.3e} "
                     f"{cell(r['cv_relative_error'], 9, '.3e')} {cell(r['cv_truth_relative_error'], 9, '.3e')}")
        L.append("(id err: ||phi_b_hat - P phi_true|| / ||P phi_true||; cv err: relative error on the validation "
                 "measurements; cv truth: on the noise-free validation loads; '-': no truth or no validation set)")
        m2 = self.method("elimination+svd", True)
        el = m2.elimination
        L.append("")
        L.append(f"method 2 ({'noisy' if self.has_truth else 'measured'} data): measure max_e ||Gamma_e,j "
                 f"phi_ref,j|| / ||tau_e|| (phi_ref: design values), accept while the weighted relative prediction "
                 f"error <= {el.threshold:.4g} (full model {el.error_full:.4g}); removed {len(el.removed)}, final "
                 f"error {el.error:.4g}")
        m1 = self.method("svd", True)
        holds = self.paper_conclusion_holds
        if holds is None:
            r1, r2 = m1.row()["cv_relative_error"], m2.row()["cv_relative_error"]
            cv = ("no validation set" if r1 is None else
                  f"validation error on the measured validation sets {r1:.3e} (method 1) vs {r2:.3e} (method 2)")
            L.append(f"paper's conclusion (method 2 more robust with noise) not assessed: measured data have no truth; "
                     + cv)
        else:
            verdict = "HOLDS" if holds else "DOES NOT HOLD"
            L.append(f"paper's conclusion (method 2 more robust with noise) {verdict} on this model: validation "
                     f"error against the truth {np.mean([c.relative_error for c in m1.validation_truth]):.3e} "
                     f"(method 1) vs {np.mean([c.relative_error for c in m2.validation_truth]):.3e} (method 2)")
        L.append("")
        L.append(f"QR-pivot groupings (rank {self.qr.rank}), first {groupings}:")
        L.extend("  " + c for c in self.qr.combinations(4)[:groupings])
        L.append("")
        L.append("timings [s]: " + ", ".join(f"{k} {v:.3g}" for k, v in self.timings.items()))
        return "\n".join(L)


# ------------------------------------------------------------------------------ identification
def _evaluate(rig: SuspensionRig, traj: FourierTrajectory, samples: int, timings: dict | None = None,
              prefix: str = "", return_independent: bool = False):
    """(Gamma (4N, p), tau (N, 4)) along a trajectory, recording stage timings; with
    ``return_independent`` also (t, q_ind, qd_ind, qdd_ind), the times [s] and independent coordinates."""
    t = traj.times(samples)
    q_ind, qd_ind, qdd_ind = traj(t)
    s = rig.system
    stamps = [time.perf_counter()]
    q = s.solve_positions(dict(zip(INDEPENDENT, q_ind.T)))
    stamps.append(time.perf_counter())
    qd = s.velocities(q, dict(zip(INDEPENDENT, qd_ind.T)))
    stamps.append(time.perf_counter())
    qdd = s.accelerations(q, qd, dict(zip(INDEPENDENT, qdd_ind.T)))
    stamps.append(time.perf_counter())
    K = rig.regressor(q, qd, qdd)
    stamps.append(time.perf_counter())
    tau = rig.forward_loads(q, qd, qdd)
    stamps.append(time.perf_counter())
    if timings is not None:
        for k, name in enumerate(("positions", "velocities", "accelerations", "regressor", "forward")):
            timings[prefix + name] = timings.get(prefix + name, 0.0) + stamps[k + 1] - stamps[k]
    if return_independent:
        return K.reshape(-1, K.shape[2]), tau, (t, q_ind, qd_ind, qdd_ind)
    return K.reshape(-1, K.shape[2]), tau


def _fit(method: str, noise: float, base: BaseParameters, elim, G, y, phi_true, val, scale) -> MethodResult:
    """WLS of the base parameters on row-scaled data (rows divided by the channel scale s_e, so unit weights
    are the weights 1/sigma_e^2 up to a constant) and cross-validation.

    ``phi_true`` None (measured data): no reference, no errors against a truth.  ``val`` holds
    (Gamma_v, y_measured, y_true or None) per validation set; the clean runs (noise 0) of the virtual rig
    are validated on the true loads, every other run on the measured ones.
    """
    Gb = base.regressor(G)
    est = weighted_least_squares(Gb, y, names=base.base_names, n_equations=4)
    res = y - Gb @ est.values
    vals, truths = [], []
    for Gv, yv_noisy, yv_clean in val:
        Gvb = base.regressor(Gv)
        vals.append(cross_validate(est, Gvb, yv_noisy if (noise > 0 or yv_clean is None) else yv_clean,
                                   n_equations=4))
        if yv_clean is not None:
            truths.append(cross_validate(est, Gvb, yv_clean, n_equations=4))
    ref = id_err = max_z = within = None
    if phi_true is not None:
        ref = base.values(phi_true)
        err = est.values - ref
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.abs(err) / est.std
        z = np.where(np.isnan(z), 0.0, z)
        id_err = float(np.linalg.norm(err) / np.linalg.norm(ref))
        max_z, within = float(z.max()), float(np.mean(z <= 3.0))
    return MethodResult(method=method, noise=noise, base=base, elimination=elim, estimate=est, reference=ref,
                        identification_error=id_err, max_z=max_z, within_3_sigma=within,
                        fit_error=float(np.linalg.norm(res) / np.linalg.norm(y)), validation=vals,
                        validation_truth=truths, scale=scale)


def _structure(rig: SuspensionRig, scaled, seed: int, null_samples: int, rank_draws: int, rtol: float,
               timings: dict) -> tuple[tuple, list, np.ndarray]:
    """Structurally null columns, the base rank over random states (section 2.6, item 1) and the
    stacked row-scaled regressor on the first draw (4 ``null_samples`` x 230).

    Model-side only (no data): the row-scaled regressor ``scaled`` on ``null_samples`` random states
    uniform in the travel, speed and acceleration box of :attr:`SuspensionRig.limits`, and on
    ``rank_draws`` further draws (seeds ``seed + 1`` ...).
    """
    lim = rig.limits
    box = ((lim.q_min, lim.q_max), lim.qd_max, lim.qdd_max)
    t0 = time.perf_counter()
    G_r, _ = stack_regressor(scaled, *random_states(null_samples, *box, seed=seed))
    null = tuple(int(j) for j in null_columns(G_r))
    ranks = [svd_base(stack_regressor(scaled, *random_states(null_samples, *box, seed=seed + 1 + d))[0], rig.names,
                      null=null, rtol=rtol, scale_columns=True).rank for d in range(int(rank_draws))]
    timings["null_and_rank"] = time.perf_counter() - t0
    return null, ranks, G_r


def _identify(names, Gs, levels, val, *, scale, null, rtol: float, margin: float, phi_true, phi_ref,
              timings: dict):
    """The fitting part shared by the virtual rig and measured data: method 1 (SVD), method 2
    (elimination, then SVD), QR groupings, WLS and cross-validation of each, on row-scaled data.

    ``levels`` lists (noise level, y) pairs, y the row-scaled loads (4N,); a level None (measured data)
    becomes the noise estimated from method 1's fit, sqrt(sigma_hat^2) of the scaled equations.
    Returns (base of method 1, QR base, {(method, level): MethodResult}).
    """
    t0 = time.perf_counter()
    base1 = svd_base(Gs, names, null=null, rtol=rtol, scale_columns=True)
    timings["svd"] = time.perf_counter() - t0
    qr = qr_base(Gs, names, null=null, rtol=rtol, scale_columns=True)
    methods = {}
    for lev, y in levels:
        t0 = time.perf_counter()
        m1 = _fit("svd", 1.0 if lev is None else lev, base1, None, Gs, y, phi_true, val, scale)
        if lev is None:
            lev = float(np.sqrt(m1.estimate.residual_variance))
            m1 = replace(m1, noise=lev)
        methods[("svd", lev)] = m1
        el = eliminate_low_contribution(Gs, y, phi_ref, names, n_equations=4, rtol=rtol, null=null,
                                        margin=margin, scale_columns=True)
        methods[("elimination+svd", lev)] = _fit("elimination+svd", lev, el.base, el, Gs, y, phi_true, val, scale)
        timings[f"identification_noise_{lev:g}"] = time.perf_counter() - t0
    return base1, qr, methods


def seed004_identification(samples: int = 2000, noise: float = 0.01, seed: int = 0, *,
                           rig: SuspensionRig | None = None, n_harmonics: int = 3, frequency: float = _TWO_PI,
                           optimize: bool = True, optimize_samples: int = 40, max_iter: int = 20, d_optimal_iter: int = 10,
                           validation: int = 2, validation_frequency: float = 0.8 * _TWO_PI,
                           rtol: float = 1e-6, margin: float = 0.005, null_samples: int = 100,
                           rank_draws: int = 3) -> SuspensionIdentification:
    """The seed 004 identification end to end (issue 14; digest PART 2 §2.5-2.7).

    Every matrix is analysed **row-scaled**: row e of each sample is divided by s_e, the RMS of load
    channel e on the noise-free identification data (N or N m), which makes the equations
    dimensionless and gives them the weights 1/sigma_e^2 (sigma_e = noise s_e) of weighted least
    squares; columns are scaled to unit norm for the rank decisions (``scale_columns=True``).

    1. Structurally null columns: zero over ``null_samples`` random states (uniform in the travel,
       speed and acceleration box of :attr:`SuspensionRig.limits`).
    2. Method 1: :func:`svd_base` with rank threshold sigma_j > ``rtol`` sigma_1.
    3. Method 2: :func:`eliminate_low_contribution` (c_j = max_e ||Gamma_e,j phi_ref,j|| / ||tau_e||,
       phi_ref = design values; accept a removal while the relative prediction error on the
       identification data <= full model's + ``margin``), then :func:`svd_base` as in method 1.
    4. QR with column pivoting (same threshold) for the physical groupings.
    5. WLS (:func:`weighted_least_squares`, standard deviations from the residual variance) and
       cross-validation (:func:`cross_validate`) on ``validation`` trajectories, each method
       identified once from noise-free and once from noisy loads.

    Parameters
    ----------
    samples : int
        Samples of the identification trajectory, equally spaced over one period.
    noise : float
        Relative noise level: sigma_e = noise x s_e (>= 0; 0 gives only the clean runs).
    seed : int
        Seed of the start trajectory, the validation phases, the random states and the noise.
    rig : SuspensionRig, optional
        A rig from :func:`build_rig` (built when None).
    n_harmonics : int
        Harmonics of the identification and validation trajectories.
    frequency : float
        Fundamental frequency of the identification trajectory w_f [rad/s] (default 2 pi: 1 Hz).
    optimize : bool
        Optimise the identification trajectory for cond(Gamma_b)
        (:func:`~camber.ocp.identification.excitation.optimize_excitation`).
    optimize_samples : int
        Samples of one period in the condition number during optimisation.
    max_iter : int
        IPOPT iterations of the excitation optimisation's condition-number phase.
    d_optimal_iter : int
        IPOPT iterations of its first, D-optimal phase (the start trajectory leaves some of the
        identifiable combinations unexcited; the D-optimal criterion lifts them all at once).
    validation : int
        Number of validation trajectories (other seeds, fundamental ``validation_frequency``).
    validation_frequency : float
        Their fundamental frequency [rad/s] (default 0.8 Hz).
    rtol : float
        Relative singular-value threshold of the base rank (on the row- and column-scaled regressor).
    margin : float
        Method 2: allowed increase of the relative prediction error over the full model [-].
    null_samples : int
        Random states for the structurally null columns and each rank draw.
    rank_draws : int
        Random draws for the rank-stability check.

    Returns
    -------
    SuspensionIdentification
    """
    if int(samples) < 60:
        raise CamberError(f"samples: need at least 60 (got {samples}); 4 equations each for up to 230 parameters")
    if not (np.isfinite(noise) and noise >= 0):
        raise CamberError(f"noise: must be a relative level >= 0, got {noise!r}")
    if int(validation) < 1:
        raise CamberError(f"validation: need at least one validation trajectory, got {validation}")
    if not 0 < rtol < 1:
        raise CamberError(f"rtol: the relative singular-value threshold must be in (0, 1), got {rtol}")
    samples = int(samples)
    timings: dict[str, float] = {}
    if rig is None:
        rig = build_rig()
        timings.update(rig.timings)
    rng = np.random.default_rng(seed)
    lim = rig.limits

    # excitation start and the channel scales s_e
    start = rig_trajectory(rig, n_harmonics=n_harmonics, frequency=frequency, seed=seed)
    qs = rig.states(*start(start.times(max(optimize_samples, 40))))
    scale = np.sqrt(np.mean(rig.forward_loads(*qs) ** 2, axis=0))

    def scaled(q_ind, qd_ind, qdd_ind):
        return rig.regressor_ind(q_ind, qd_ind, qdd_ind) / scale[None, :, None]

    # structurally null columns and rank stability over random states (section 2.6, item 1)
    null, ranks, G_r = _structure(rig, scaled, seed, null_samples, rank_draws, rtol, timings)

    exc = None
    traj = start
    if optimize:
        t0 = time.perf_counter()
        # the base identifiable in principle (random states): the excitation must excite all of it
        base0 = svd_base(G_r, rig.names, null=null, rtol=rtol, scale_columns=True)
        exc = optimize_excitation(scaled, lim, frequency=frequency, n_harmonics=n_harmonics, base=base0,
                                  start=start, n_samples=optimize_samples, max_iter=max_iter,
                                  d_optimal_iter=d_optimal_iter, seed=seed)
        traj = exc.trajectory
        timings["excitation"] = time.perf_counter() - t0

    # data: identification and validation, row-scaled
    G, tau, ind = _evaluate(rig, traj, samples, timings, return_independent=True)
    agreement = float(np.max(np.abs((G @ rig.phi_true).reshape(-1, 4) - tau) / np.abs(tau).max(axis=0)))
    scale = np.sqrt(np.mean(tau ** 2, axis=0))
    rows = np.tile(scale, samples)
    Gs = G / rows[:, None]
    sigma = noise * scale
    y_clean = tau.ravel() / rows
    y_noisy = y_clean + noise * rng.standard_normal(y_clean.size)
    measurements = [RigMeasurement(ind[1], ind[2], ind[3], (y_noisy * rows).reshape(-1, 4), t=ind[0], tau_true=tau,
                                   name="rig_data")]
    vtraj = [rig_trajectory(rig, n_harmonics=n_harmonics, frequency=validation_frequency, seed=seed + 101 + k)
             for k in range(int(validation))]
    val = []
    for k, vt in enumerate(vtraj):
        nv = max(samples // 2, 60)
        Gv, tv, vind = _evaluate(rig, vt, nv, timings, prefix="validation_", return_independent=True)
        rv = np.tile(scale, nv)
        yv = tv.ravel() / rv
        yv_noisy = yv + noise * rng.standard_normal(yv.size)
        val.append((Gv / rv[:, None], yv_noisy, yv))
        measurements.append(RigMeasurement(vind[1], vind[2], vind[3], (yv_noisy * rv).reshape(-1, 4), t=vind[0],
                                           tau_true=tv, name=f"validation_{k + 1}"))

    levels = [(0.0, y_clean)] + ([(float(noise), y_noisy)] if noise > 0 else [])
    _, qr, methods = _identify(rig.names, Gs, levels, val, scale=scale, null=null, rtol=rtol, margin=margin,
                               phi_true=rig.phi_true, phi_ref=rig.phi_true, timings=timings)
    return SuspensionIdentification(names=rig.names, phi_true=rig.phi_true, null=null, rank_over_samples=ranks,
                                    excitation=exc, trajectory=traj, validation_trajectories=vtraj,
                                    samples=samples, noise=float(noise), sigma=sigma, agreement=agreement,
                                    methods=methods, qr=qr, timings=timings, rtol=rtol, scale=scale,
                                    measurements=tuple(measurements))


def identify_rig_measurements(rig: SuspensionRig, measured, validation: Sequence = (), *,
                              noise_sigma: Sequence[float] | None = None, rtol: float = 1e-6, margin: float = 0.005,
                              null_samples: int = 100, rank_draws: int = 3, seed: int = 0,
                              phi_ref=None) -> SuspensionIdentification:
    """Identify the base parameters from measured rig data (no truth): the fitting part of
    :func:`seed004_identification` on given motions and loads.

    The independent coordinates' motion of each set gives the states (positions by Newton on the
    constraints, then q' = B q'_ind and the accelerations) and the regressor D^-1 K (section 2.5);
    the rows of sample k, equation e are divided by s_e; then method 1 (SVD), method 2 (elimination
    of low-contribution parameters, then SVD), QR groupings for the record, weighted least squares
    with standard deviations (residual variance, Gautier & Khalil) and cross-validation on each
    validation set (section 2.7).  There is no truth: the result's ``phi_true``, every error against
    it and ``paper_conclusion_holds`` are None; the quality is the fit residual, the standard
    deviations and the cross-validation.  The structurally null columns and the rank over random
    states are the model's (random states in :attr:`SuspensionRig.limits`), not the data's.

    Parameters
    ----------
    rig : SuspensionRig
        From :func:`build_rig` (the geometry the data were measured on).
    measured : RigMeasurement, RigData or (q_ind, qd_ind, qdd_ind, tau)
        The identification set: :data:`INDEPENDENT` (N, 4) [m, m, -, -], their rates [m/s, 1/s] and
        accelerations [m/s^2, 1/s^2], and the loads :data:`EQUATIONS` (N, 4) [N, N, N m, N m];
        N >= 60.  Wheel order FL, FR; F_z along global z (ISO 8855, up), T about the spin axes.
    validation : sequence of the same
        Validation sets (other trajectories), predicted with the estimates.
    noise_sigma : sequence of 4 float, optional
        Known noise sigma of the loads [N, N, N m, N m]: the rows are then divided by sigma_e, so unit
        weights are exactly w_e = 1 / sigma_e^2.  Default: s_e = RMS of channel e of the identification
        loads (equal relative noise assumed), and sigma_e estimated from method 1's residual.
    rtol : float
        Relative singular-value threshold of the base rank (row- and column-scaled regressor).
    margin : float
        Method 2: allowed increase of the relative prediction error over the full model [-].
    null_samples, rank_draws : int
        Random states for the structurally null columns and each rank draw, and the number of draws.
    seed : int
        Seed of the random states.
    phi_ref : array_like, shape (230,), optional
        A-priori parameter values that rank the contributions in method 2 (default the geometry file's
        design values :attr:`SuspensionRig.phi_true`; used only for the ranking, never as a truth).

    Returns
    -------
    SuspensionIdentification
        One noise level (the estimated relative level), both methods; ``measurements`` holds the sets.
    """
    if not 0 < rtol < 1:
        raise CamberError(f"rtol: the relative singular-value threshold must be in (0, 1), got {rtol}")
    m0 = _measurement(measured, "measured")
    vsets = [_measurement(v, f"validation[{k}]") for k, v in enumerate(validation)]
    N = m0.samples
    if N < 60:
        raise CamberError(f"{m0.name}: need at least 60 samples (got {N}); 4 equations each for up to "
                          f"{rig.n_parameters} parameters")
    for v in vsets:
        if v.samples < 1:
            raise CamberError(f"{v.name}: no samples")
    if noise_sigma is None:
        scale = np.sqrt(np.mean(m0.tau ** 2, axis=0))
        for e, s_e in zip(EQUATIONS, scale):
            if not s_e > 0:
                raise CamberError(f"{m0.name}: load channel {e} is zero throughout; nothing to scale it by")
    else:
        scale = np.asarray(noise_sigma, dtype=float).ravel()
        if scale.shape != (4,) or not np.all(np.isfinite(scale) & (scale > 0)):
            raise CamberError(f"noise_sigma: expected 4 positive sigmas ({', '.join(EQUATIONS)}) [N, N, N m, N m], "
                              f"got {noise_sigma!r}")
    phi_ref = rig.phi_true if phi_ref is None else np.asarray(phi_ref, dtype=float)
    if phi_ref.shape != (rig.n_parameters,):
        raise CamberError(f"phi_ref: expected {rig.n_parameters} values, got shape {phi_ref.shape}")
    timings: dict[str, float] = {}

    def scaled(q_ind, qd_ind, qdd_ind):
        return rig.regressor_ind(q_ind, qd_ind, qdd_ind) / scale[None, :, None]

    null, ranks, _ = _structure(rig, scaled, seed, null_samples, rank_draws, rtol, timings)
    t0 = time.perf_counter()
    G = rig.regressor_ind(m0.q_ind, m0.qd_ind, m0.qdd_ind).reshape(-1, rig.n_parameters)
    rows = np.tile(scale, N)
    Gs, y = G / rows[:, None], m0.tau.ravel() / rows
    val = []
    for v in vsets:
        rv = np.tile(scale, v.samples)
        Gv = rig.regressor_ind(v.q_ind, v.qd_ind, v.qdd_ind).reshape(-1, rig.n_parameters)
        val.append((Gv / rv[:, None], v.tau.ravel() / rv, None))
    timings["regressor"] = time.perf_counter() - t0
    _, qr, methods = _identify(rig.names, Gs, [(None, y)], val, scale=scale, null=null, rtol=rtol, margin=margin,
                               phi_true=None, phi_ref=phi_ref, timings=timings)
    (_, level), m1 = next(iter(methods.items()))
    if noise_sigma is None:       # sigma_e = s_e x RMS of the scaled residual of equation e, dof-corrected
        est = m1.estimate
        sigma = scale * np.asarray(est.rms_per_equation) * np.sqrt(est.residual.size / est.dof)
    else:
        sigma = scale.copy()
    return SuspensionIdentification(names=rig.names, phi_true=None, null=null, rank_over_samples=ranks,
                                    excitation=None, trajectory=None, validation_trajectories=[], samples=N,
                                    noise=level, sigma=sigma, agreement=None, methods=methods, qr=qr,
                                    timings=timings, rtol=rtol, scale=scale, measurements=(m0, *vsets))


def stage_timings(rig: SuspensionRig, samples: int = 10_000, *, seed: int = 0) -> dict[str, float]:
    """Seconds per stage at ``samples`` samples of one trajectory period (for the benchmark).

    Stages: positions (Newton on C = 0), velocities (q' = B q'_ind), accelerations, regressor
    (D^-1 K), forward (Lagrange-multiplier loads), svd (base parameters of the stacked regressor).
    """
    traj = rig_trajectory(rig, seed=seed)
    timings: dict[str, float] = {}
    G, _ = _evaluate(rig, traj, samples, timings)
    t0 = time.perf_counter()
    svd_base(G, rig.names)
    timings["svd"] = time.perf_counter() - t0
    return timings
