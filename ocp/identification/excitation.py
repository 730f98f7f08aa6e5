"""Periodic excitation trajectories optimised for identification (seed 004, section 2.7; Swevers et al.).

Each independent coordinate follows a finite Fourier series of fundamental frequency w_f with L
harmonics (Swevers, Ganseman, Tukel, De Schutter, Van Brussel 1997):

    q_i(t)   = q0_i + sum_l  a_il / (w_f l) sin(w_f l t) - b_il / (w_f l) cos(w_f l t)
    q'_i(t)  =        sum_l  a_il cos(w_f l t) + b_il sin(w_f l t)
    q''_i(t) =        sum_l -a_il w_f l sin(w_f l t) + b_il w_f l cos(w_f l t)

so the trajectory is periodic (period T = 2 pi / w_f): measurements can be averaged over periods
and the data contain only the excited frequencies.  q, q' and q'' are linear in the coefficients
(q0, a, b), so position, speed and acceleration limits are linear constraints.

:func:`optimize_excitation` chooses the coefficients that minimise the condition number of the base
regressor, cond(Gamma_b) = sigma_max / sigma_min (objective log cond), with CasADi's ``nlpsol``
(IPOPT, limited-memory Hessian).  The base set is fixed, by default the one identifiable in
principle (:func:`identifiable_base`: SVD over random states in the limits), so the optimiser is
rewarded for exciting every identifiable combination.  The condition number of any regressor
callable is evaluated with NumPy; its gradient (:func:`excitation_objective`) is the exact derivative of
the singular values (d sigma = u^T dGamma v) chained through the Fourier basis, with only the
regressor's derivatives in the n independent states taken by central differences (6 n evaluations
per gradient, independent of the number of coefficients), so the regressor needs no CasADi form.
The limits are enforced at ``n_constraint_points`` equally spaced points of one period.

Units: coordinates in m or rad, speeds in m/s or rad/s, accelerations in m/s^2 or rad/s^2,
w_f in rad/s, t in s.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import casadi as ca
import numpy as np

from camber.symbolic.errors import CamberError

from .base_parameters import BaseParameters, null_columns, qr_base, random_states, stack_regressor, svd_base

__all__ = ["FourierTrajectory", "ExcitationLimits", "ExcitationResult", "fourier_basis", "random_trajectory",
           "limit_usage", "base_condition", "state_sensitivities", "excitation_objective", "CRITERIA", "identifiable_base",
           "optimize_excitation"]


def fourier_basis(t, frequency: float, n_harmonics: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Basis matrices of one coordinate's Fourier series.

    With c = [q0, a_1..a_L, b_1..b_L], q(t) = Bq c, q'(t) = Bqd c, q''(t) = Bqdd c.

    Parameters
    ----------
    t : array_like, shape (N,)
        Times [s].
    frequency : float
        Fundamental frequency w_f [rad/s].
    n_harmonics : int
        Number of harmonics L.

    Returns
    -------
    Bq, Bqd, Bqdd : ndarray, shape (N, 1 + 2L)
    """
    t = np.atleast_1d(np.asarray(t, dtype=float))
    wl = frequency * np.arange(1, n_harmonics + 1)           # w_f l
    arg = np.outer(t, wl)
    s, c = np.sin(arg), np.cos(arg)
    one, zero = np.ones((t.size, 1)), np.zeros((t.size, 1))
    Bq = np.hstack([one, s / wl, -c / wl])
    Bqd = np.hstack([zero, c, s])
    Bqdd = np.hstack([zero, -s * wl, c * wl])
    return Bq, Bqd, Bqdd


@dataclass(frozen=True)
class FourierTrajectory:
    """Finite Fourier series excitation of n independent coordinates (Swevers et al. 1997).

    Attributes
    ----------
    q0 : ndarray, shape (n,)
        Offsets [m or rad].
    a, b : ndarray, shape (n, L)
        Sine and cosine coefficients of q' [m/s or rad/s].
    frequency : float
        Fundamental frequency w_f [rad/s].
    """

    q0: np.ndarray
    a: np.ndarray
    b: np.ndarray
    frequency: float

    def __post_init__(self):
        q0 = np.atleast_1d(np.asarray(self.q0, dtype=float))
        a = np.atleast_2d(np.asarray(self.a, dtype=float))
        b = np.atleast_2d(np.asarray(self.b, dtype=float))
        if a.shape != b.shape or a.shape[0] != q0.size:
            raise CamberError(f"FourierTrajectory: q0 {q0.shape}, a {a.shape} and b {b.shape} must be "
                              "(n,), (n, L), (n, L)")
        if not self.frequency > 0:
            raise CamberError(f"FourierTrajectory: frequency must be > 0 rad/s, got {self.frequency}")
        object.__setattr__(self, "q0", q0)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)

    @property
    def n_coordinates(self) -> int:
        """Number of coordinates n."""
        return self.q0.size

    @property
    def n_harmonics(self) -> int:
        """Number of harmonics L."""
        return self.a.shape[1]

    @property
    def period(self) -> float:
        """T = 2 pi / w_f [s]."""
        return 2.0 * np.pi / self.frequency

    def vector(self) -> np.ndarray:
        """Coefficients as one vector [c_0, ..., c_(n-1)], c_i = [q0_i, a_i1..a_iL, b_i1..b_iL]."""
        return np.hstack([self.q0[:, None], self.a, self.b]).ravel()

    @classmethod
    def from_vector(cls, x, n_coordinates: int, n_harmonics: int, frequency: float) -> "FourierTrajectory":
        """Inverse of :meth:`vector`."""
        x = np.asarray(x, dtype=float).ravel()
        L = n_harmonics
        if x.size != n_coordinates * (1 + 2 * L):
            raise CamberError(f"x: expected {n_coordinates * (1 + 2 * L)} coefficients, got {x.size}")
        c = x.reshape(n_coordinates, 1 + 2 * L)
        return cls(c[:, 0], c[:, 1:1 + L], c[:, 1 + L:], frequency)

    def __call__(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, q', q'') at times t [s], each of shape (N, n)."""
        Bq, Bqd, Bqdd = fourier_basis(t, self.frequency, self.n_harmonics)
        C = np.hstack([self.q0[:, None], self.a, self.b]).T            # (1 + 2L, n)
        return Bq @ C, Bqd @ C, Bqdd @ C

    def times(self, n_samples: int, periods: float = 1.0) -> np.ndarray:
        """``n_samples`` equally spaced times over ``periods`` periods, end excluded [s]."""
        return np.linspace(0.0, periods * self.period, int(n_samples), endpoint=False)


@dataclass(frozen=True)
class ExcitationLimits:
    """Travel, speed and acceleration limits of the independent coordinates.

    Attributes
    ----------
    q_min, q_max : ndarray, shape (n,)
        Coordinate limits [m or rad].
    qd_max : ndarray, shape (n,)
        |q'| limits [m/s or rad/s].
    qdd_max : ndarray, shape (n,)
        |q''| limits [m/s^2 or rad/s^2].
    """

    q_min: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    qdd_max: np.ndarray

    def __post_init__(self):
        q_min = np.atleast_1d(np.asarray(self.q_min, dtype=float))
        n = q_min.size
        vals = {"q_min": q_min}
        for name in ("q_max", "qd_max", "qdd_max"):
            v = np.asarray(getattr(self, name), dtype=float).ravel()
            if v.size not in (1, n):
                raise CamberError(f"ExcitationLimits: {name} must have {n} entries like q_min (or one)")
            vals[name] = np.broadcast_to(v, (n,)).copy()
        if not all(np.all(np.isfinite(v)) for v in vals.values()):
            raise CamberError("ExcitationLimits: limits must be finite")
        if np.any(vals["q_max"] <= q_min):
            raise CamberError("ExcitationLimits: q_max must exceed q_min for every coordinate")
        if np.any(vals["qd_max"] <= 0) or np.any(vals["qdd_max"] <= 0):
            raise CamberError("ExcitationLimits: qd_max and qdd_max must be > 0")
        for k, v in vals.items():
            object.__setattr__(self, k, v)

    @property
    def n_coordinates(self) -> int:
        """Number of coordinates n."""
        return self.q_min.size


def limit_usage(trajectory: FourierTrajectory, limits: ExcitationLimits, n_points: int = 2000) -> dict[str, float]:
    """How much of each limit a trajectory uses, on ``n_points`` points of one period.

    Returns
    -------
    dict
        ``'q'``: max over coordinates and time of the larger of (q - q_max)/(q_max - q_min) + 1 and
        (q_min - q)/(q_max - q_min) + 1 (<= 1 inside the travel); ``'qd'``: max |q'| / qd_max;
        ``'qdd'``: max |q''| / qdd_max.  Every value <= 1 means the limits hold.
    """
    if trajectory.n_coordinates != limits.n_coordinates:
        raise CamberError(f"limits: for {limits.n_coordinates} coordinates, trajectory has {trajectory.n_coordinates}")
    q, qd, qdd = trajectory(trajectory.times(n_points))
    span = limits.q_max - limits.q_min
    over = np.maximum((q - limits.q_max) / span, (limits.q_min - q) / span) + 1.0
    return {"q": float(over.max()), "qd": float(np.max(np.abs(qd) / limits.qd_max)),
            "qdd": float(np.max(np.abs(qdd) / limits.qdd_max))}


def _rest_project(c: np.ndarray, L: int, frequency: float) -> np.ndarray:
    """Project one coordinate's coefficients onto q'(0) = 0 (sum a = 0) and q''(0) = 0 (sum l b = 0)."""
    c = c.copy()
    a, b = c[1:1 + L], c[1 + L:]
    a -= a.mean()
    ell = np.arange(1, L + 1, dtype=float)
    b -= (ell @ b) / (ell @ ell) * ell
    c[1:1 + L], c[1 + L:] = a, b
    return c


def _within_limits(trajectory: FourierTrajectory, limits: ExcitationLimits, n_points: int = 4000) -> FourierTrajectory:
    """Shrink the oscillation (a, b) about q0 so the limits hold on a fine grid, not only at the
    constraint points of :func:`optimize_excitation` (between them a trajectory can exceed a
    limit by a fraction of a per cent)."""
    q, qd, qdd = trajectory(trajectory.times(n_points))
    q0 = trajectory.q0
    with np.errstate(divide="ignore", invalid="ignore"):
        up = np.where(limits.q_max > q0, (q - q0) / (limits.q_max - q0), np.inf)
        down = np.where(q0 > limits.q_min, (q0 - q) / (q0 - limits.q_min), np.inf)
    factor = max(float(np.max(up)), float(np.max(down)), float(np.max(np.abs(qd) / limits.qd_max)),
                 float(np.max(np.abs(qdd) / limits.qdd_max)))
    if not factor > 1.0 or not np.isfinite(factor):
        return trajectory
    return FourierTrajectory(q0, trajectory.a / factor, trajectory.b / factor, trajectory.frequency)


def random_trajectory(limits: ExcitationLimits, n_harmonics: int, frequency: float, *, seed=None,
                      fill: float = 0.5, rest_start: bool = False) -> FourierTrajectory:
    """A random Fourier trajectory centred in the travel, scaled to use ``fill`` of the tightest limit.

    Parameters
    ----------
    limits : ExcitationLimits
        Limits (SI units of the coordinates).
    n_harmonics : int
        Harmonics L.
    frequency : float
        Fundamental frequency w_f [rad/s].
    seed : int, optional
        Random seed.
    fill : float
        Fraction (0, 1] of the tightest of the travel, speed and acceleration limits used.
    rest_start : bool
        Impose q'(0) = 0 and q''(0) = 0.

    Returns
    -------
    FourierTrajectory
    """
    if not 0 < fill <= 1:
        raise CamberError(f"fill: must be in (0, 1], got {fill}")
    if int(n_harmonics) < 1:
        raise CamberError(f"n_harmonics: must be >= 1, got {n_harmonics}")
    rng = np.random.default_rng(seed)
    n, L = limits.n_coordinates, int(n_harmonics)
    q0 = 0.5 * (limits.q_min + limits.q_max)
    a = rng.standard_normal((n, L)) / np.arange(1, L + 1)
    b = rng.standard_normal((n, L)) / np.arange(1, L + 1)
    if rest_start:
        c = np.array([_rest_project(np.r_[q0[i], a[i], b[i]], L, frequency) for i in range(n)])
        a, b = c[:, 1:1 + L], c[:, 1 + L:]
    traj = FourierTrajectory(q0, a, b, frequency)
    q, qd, qdd = traj(traj.times(40 * L))
    half = 0.5 * (limits.q_max - limits.q_min)
    ratio = np.max(np.r_[np.max(np.abs(q - q0) / half, axis=0), np.max(np.abs(qd) / limits.qd_max, axis=0),
                         np.max(np.abs(qdd) / limits.qdd_max, axis=0)])
    return FourierTrajectory(q0, a * fill / ratio, b * fill / ratio, frequency)


def base_condition(regressor: Callable, trajectory: FourierTrajectory, base: BaseParameters | None, times,
                   *, vectorized: bool = True) -> float:
    """cond(Gamma_b) = sigma_max / sigma_min of the base regressor along a trajectory.

    Parameters
    ----------
    regressor : callable
        See :func:`~camber.ocp.identification.base_parameters.stack_regressor`.
    trajectory : FourierTrajectory
    base : BaseParameters or None
        Base set whose regressor is used (None: the full regressor).
    times : array_like
        Sample times [s].
    vectorized : bool
        See ``stack_regressor``.
    """
    G, _ = stack_regressor(regressor, *trajectory(times), vectorized=vectorized)
    Gb = base.regressor(G) if base is not None else G
    s = np.linalg.svd(Gb, compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


@dataclass(frozen=True)
class ExcitationResult:
    """Result of :func:`optimize_excitation`.

    Attributes
    ----------
    trajectory : FourierTrajectory
        The optimised trajectory (the best feasible point evaluated).
    start : FourierTrajectory
        The starting trajectory.
    condition : float
        cond(Gamma_b) along ``trajectory`` at the sample times.
    condition_start : float
        cond(Gamma_b) along ``start``.
    base : BaseParameters
        The base set whose regressor was conditioned.
    times : ndarray
        Sample times of the condition number [s].
    status : str
        IPOPT's return status (last phase).
    iterations : int
        IPOPT iterations (all phases).
    evaluations : int
        Condition-number evaluations (starts and objective).
    usage : dict
        :func:`limit_usage` of ``trajectory`` on a fine grid.
    seconds : float
        Wall time.
    gradients : int
        Gradient evaluations (6 n regressor evaluations each).
    """

    trajectory: FourierTrajectory
    start: FourierTrajectory
    condition: float
    condition_start: float
    base: BaseParameters
    times: np.ndarray
    status: str
    iterations: int
    evaluations: int
    usage: dict
    seconds: float
    gradients: int = 0


def _evaluate_regressor(regressor: Callable, q, qd, qdd, vectorized: bool) -> np.ndarray:
    """K (N, m, p) of a regressor callable at N samples (see ``stack_regressor``)."""
    if vectorized:
        return np.asarray(regressor(q, qd, qdd), dtype=float)
    return np.stack([np.asarray(regressor(q[k], qd[k], qdd[k]), dtype=float) for k in range(q.shape[0])])


def state_sensitivities(regressor: Callable, q, qd, qdd, steps, *, vectorized: bool = True) -> np.ndarray:
    """Derivatives of the regressor with respect to each independent state, by central differences.

    Returns dK/dq_i, dK/dq'_i and dK/dq''_i at every sample: 6 n regressor evaluations, however
    many Fourier coefficients the trajectory has (the chain rule to the coefficients is exact, see
    :func:`excitation_objective`).

    Parameters
    ----------
    regressor : callable
        See :func:`~camber.ocp.identification.base_parameters.stack_regressor`.
    q, qd, qdd : ndarray, shape (N, n)
        States [m or rad, m/s or rad/s, m/s^2 or rad/s^2].
    steps : (ndarray, ndarray, ndarray)
        Difference steps of q, q', q'' per coordinate (each shape (n,), units of the state).
    vectorized : bool
        See ``stack_regressor``.

    Returns
    -------
    ndarray, shape (3, n, N, m, p)
        ``[kind, i, k, e, j]`` = dK_(k, e, j) / d(state ``kind`` of coordinate i at sample k), kind
        0: q, 1: q', 2: q''.
    """
    states = [np.array(q, dtype=float), np.array(qd, dtype=float), np.array(qdd, dtype=float)]
    n = states[0].shape[1]
    out = None
    for kind in range(3):
        for i in range(n):
            h = float(steps[kind][i])
            plus = [s.copy() for s in states]
            minus = [s.copy() for s in states]
            plus[kind][:, i] += h
            minus[kind][:, i] -= h
            d = (_evaluate_regressor(regressor, *plus, vectorized) -
                 _evaluate_regressor(regressor, *minus, vectorized)) / (2.0 * h)
            if out is None:
                out = np.empty((3, n) + d.shape)
            out[kind, i] = d
    return out


CRITERIA = ("condition", "d-optimal")


def excitation_objective(regressor: Callable, trajectory: FourierTrajectory, base: BaseParameters, times, *,
                         criterion: str = "condition", steps=None,
                         vectorized: bool = True) -> tuple[float, np.ndarray | None]:
    """An excitation criterion along a trajectory and, with ``steps``, its gradient in the coefficients.

    With Gamma_b = Gamma W = U S V^T (r singular values sigma_k), the criteria are

    * ``'condition'``: f = log cond(Gamma_b) = log sigma_1 - log sigma_r (Swevers et al. 1997; seed
      004 section 2.7);
    * ``'d-optimal'``: f = -(1/r) sum_k log sigma_k = -(1/2r) log det(Gamma_b^T Gamma_b), which
      raises every small singular value at once (useful while Gamma_b is nearly rank deficient,
      where the condition number sees only the smallest).

    Since d sigma_k = u_k^T dGamma_b v_k,  df/dx = sum_k w_k u_k^T (dGamma/dx) W v_k  with
    w = (1/sigma_1, 0, ..., -1/sigma_r) or w_k = -1/(r sigma_k), and dGamma/dx follows from the state
    sensitivities (:func:`state_sensitivities`) and the Fourier basis: q, q' and q'' are linear in
    the coefficients x (:func:`fourier_basis`).  Exact but for the central differences of the state
    sensitivities (valid while the singular values involved are simple).

    Parameters
    ----------
    regressor : callable
        See ``stack_regressor``.
    trajectory : FourierTrajectory
    base : BaseParameters
        Base set whose regressor Gamma W is used.
    times : array_like, shape (N,)
        Sample times [s].
    criterion : {'condition', 'd-optimal'}
        The criterion (both dimensionless).
    steps : (ndarray, ndarray, ndarray), optional
        Difference steps of q, q', q'' (see :func:`state_sensitivities`); None: no gradient.
    vectorized : bool
        See ``stack_regressor``.

    Returns
    -------
    f : float
        The criterion (sigma_r floored at 1e-300 sigma_1 so it stays finite).
    grad : ndarray, shape (n (1 + 2L),) or None
        df/dx in the order of :meth:`FourierTrajectory.vector`.
    """
    if criterion not in CRITERIA:
        raise CamberError(f"criterion: expected one of {', '.join(CRITERIA)}, got {criterion!r}")
    times = np.atleast_1d(np.asarray(times, dtype=float))
    q, qd, qdd = trajectory(times)
    K = _evaluate_regressor(regressor, q, qd, qdd, vectorized)
    N, m, p = K.shape
    W = base.W if base.method == "svd" else np.eye(p)[:, list(base.independent)]
    U, s, Vt = np.linalg.svd(K.reshape(N * m, p) @ W, full_matrices=False)
    if not s[0] > 0:
        raise CamberError("regressor: zero along the trajectory; nothing to excite")
    s = np.maximum(s, 1e-300 * s[0])          # exactly rank deficient: a huge but finite objective
    r = s.size
    if criterion == "condition":
        f = float(np.log(s[0] / s[-1]))
        weights = {0: 1.0 / s[0], r - 1: -1.0 / s[-1]}
    else:
        f = float(-np.mean(np.log(s)))
        weights = {k: -1.0 / (r * s[k]) for k in range(r)}
    if steps is None:
        return f, None
    dK = state_sensitivities(regressor, q, qd, qdd, steps, vectorized=vectorized)     # (3, n, N, m, p)
    ks = sorted(weights)
    WV = W @ Vt[ks].T                                                                # (p, k)
    Uk = U[:, ks].reshape(N, m, len(ks))
    w = np.array([weights[k] for k in ks])
    g_state = np.einsum("dinep,pk,nek,k->din", dK, WV, Uk, w, optimize=True)         # (3, n, N)
    Bq, Bqd, Bqdd = fourier_basis(times, trajectory.frequency, trajectory.n_harmonics)
    grad = g_state[0] @ Bq + g_state[1] @ Bqd + g_state[2] @ Bqdd                    # (n, 1 + 2L)
    return f, grad.ravel()


def identifiable_base(regressor: Callable, limits: ExcitationLimits, *, names=None, n_samples: int = 200,
                      rtol: float | None = 1e-6, seed=0, vectorized: bool = True) -> BaseParameters:
    """The base set identifiable in principle: SVD base of the regressor over random states in the limits.

    States uniform in the travel, speed and acceleration box of ``limits``
    (:func:`~camber.ocp.identification.base_parameters.random_states`); structurally null columns
    dropped, columns scaled to unit norm, rank threshold sigma_j > ``rtol`` sigma_1.  A trajectory
    whose base regressor in this set is well conditioned excites every identifiable combination;
    one that misses some has cond = inf (or huge), which is what :func:`optimize_excitation` corrects.

    Parameters
    ----------
    regressor : callable
        See ``stack_regressor``.
    limits : ExcitationLimits
        The box (SI units of the coordinates).
    names : sequence of str, optional
        Parameter names.
    n_samples : int
        Random states.
    rtol : float or None
        Relative singular-value threshold (None: machine rank).
    seed : int, optional
        Random seed.
    vectorized : bool
        See ``stack_regressor``.
    """
    G, _ = stack_regressor(regressor, *random_states(n_samples, (limits.q_min, limits.q_max), limits.qd_max,
                                                     limits.qdd_max, seed=seed), vectorized=vectorized)
    return svd_base(G, names, rtol=rtol, null=null_columns(G), scale_columns=True)


class _LogCond(ca.Callback):
    """CasADi callback: x -> log cond(Gamma_b(x)); its Jacobian from :func:`excitation_objective`."""

    def __init__(self, value, gradient, n):
        ca.Callback.__init__(self)
        self._value, self._gradient, self._n = value, gradient, n
        self._jac = None
        self.construct("log_cond", {"enable_fd": False})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self._n, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(1, 1)

    def eval(self, arg):
        return [self._value(np.array(arg[0]).ravel())]

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        self._jac = _LogCondJacobian(self._gradient, self._n, name, opts)
        return self._jac


class _LogCondJacobian(ca.Callback):
    def __init__(self, gradient, n, name, opts):
        ca.Callback.__init__(self)
        self._gradient, self._n = gradient, n
        self.construct(name, opts)

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self._n, 1) if i == 0 else ca.Sparsity.dense(1, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(1, self._n)

    def eval(self, arg):
        return [ca.DM(self._gradient(np.array(arg[0]).ravel())).T]


def optimize_excitation(regressor: Callable, limits: ExcitationLimits, *, frequency: float, n_harmonics: int = 5,
                        base: BaseParameters | str | None = None, start: FourierTrajectory | None = None,
                        starts: int = 1, n_samples: int = 100, n_constraint_points: int | None = None,
                        rest_start: bool = False, seed=0, max_iter: int = 60, fd_step: float = 1e-5,
                        vectorized: bool = True, names=None, rtol: float | None = None,
                        base_samples: int = 200, criterion: str = "condition",
                        d_optimal_iter: int = 0) -> ExcitationResult:
    """Fourier excitation coefficients minimising cond(Gamma_b) within the limits (seed 004, section 2.7).

    Solves  min_x log cond(Gamma_b(q(x), q'(x), q''(x)))  subject to, at ``n_constraint_points``
    equally spaced times of one period, q_min <= q <= q_max, |q'| <= qd_max, |q''| <= qdd_max
    (linear in x = (q0, a, b)) and, with ``rest_start``, q'(0) = q''(0) = 0; Gamma_b = Gamma W is
    the regressor of a fixed base set at ``n_samples`` equally spaced times of one period.  By
    default the base set is the one identifiable in principle (:func:`identifiable_base`, random
    states in the limits), so a trajectory that leaves some identifiable combination unexcited is
    penalised (its cond is huge) rather than measured on the fewer parameters it happens to excite.

    CasADi ``nlpsol`` (IPOPT, limited-memory Hessian); the gradient is :func:`excitation_objective`'s
    chain rule through the Fourier basis, which costs 6 n regressor evaluations (central
    differences in the n independent states) whatever the number of coefficients.  The best of
    ``starts`` random starts (or ``start``) is the initial point, and the best feasible point
    evaluated is returned, so the result is never worse than the start.

    Parameters
    ----------
    regressor : callable
        See :func:`~camber.ocp.identification.base_parameters.stack_regressor`.
    limits : ExcitationLimits
        Travel [m or rad], speed and acceleration limits.
    frequency : float
        Fundamental frequency w_f [rad/s].
    n_harmonics : int
        Harmonics L.
    base : BaseParameters or str, optional
        The base set conditioned: a :class:`BaseParameters`; ``'identifiable'`` (default, also
        None): :func:`identifiable_base` over ``base_samples`` random states with ``rtol``;
        ``'start'``: :func:`~camber.ocp.identification.base_parameters.qr_base` of the regressor
        along the start trajectory.
    start : FourierTrajectory, optional
        Start (default the best of ``starts`` :func:`random_trajectory` with seeds ``seed``,
        ``seed + 1``, ..., half the tightest limit).
    starts : int
        Random starts tried when ``start`` is None (one objective evaluation each).
    n_samples : int
        Samples of one period for the condition number.
    n_constraint_points : int, optional
        Points of one period where the limits are imposed (default 40 L).
    rest_start : bool
        Impose zero speed and acceleration at t = 0.
    seed : int, optional
        Seed of the random starts and of the random states of the base.
    max_iter : int
        IPOPT iterations.
    fd_step : float
        Central-difference step of the state sensitivities, relative to the travel, speed and
        acceleration limits.
    vectorized : bool
        See ``stack_regressor``.
    names : sequence of str, optional
        Parameter names for the default base set.
    rtol : float, optional
        Relative singular-value threshold of the default base set (None: machine rank).
    base_samples : int
        Random states of the default base set.
    criterion : {'condition', 'd-optimal'}
        The criterion minimised (:func:`excitation_objective`); the result is always the best
        feasible point by condition number.
    d_optimal_iter : int
        IPOPT iterations of a first, D-optimal phase (0: none).  From a nearly rank-deficient
        start the condition number sees only the smallest singular value; the D-optimal criterion
        lifts all the small ones at once, then ``criterion`` refines.

    Returns
    -------
    ExcitationResult
    """
    t0 = time.perf_counter()
    n, L = limits.n_coordinates, int(n_harmonics)
    if L < 1:
        raise CamberError(f"n_harmonics: must be >= 1, got {n_harmonics}")
    if int(starts) < 1:
        raise CamberError(f"starts: must be >= 1, got {starts}")
    if not fd_step > 0:
        raise CamberError(f"fd_step: must be > 0, got {fd_step}")
    if criterion not in CRITERIA:
        raise CamberError(f"criterion: expected one of {', '.join(CRITERIA)}, got {criterion!r}")
    if start is not None and (start.n_coordinates != n or start.n_harmonics != L or start.frequency != frequency):
        raise CamberError(f"start: expected {n} coordinates, {L} harmonics at {frequency} rad/s; got "
                          f"{start.n_coordinates}, {start.n_harmonics} at {start.frequency} rad/s")
    candidates = [start] if start is not None else [
        random_trajectory(limits, L, frequency, seed=None if seed is None else int(seed) + k, rest_start=rest_start)
        for k in range(int(starts))]
    times = candidates[0].times(n_samples)
    if base is None or isinstance(base, str):
        kind = "identifiable" if base is None else base
        if kind == "identifiable":
            base = identifiable_base(regressor, limits, names=names, n_samples=base_samples, rtol=rtol, seed=seed,
                                     vectorized=vectorized)
        elif kind == "start":
            G, _ = stack_regressor(regressor, *candidates[0](times), vectorized=vectorized)
            base = qr_base(G, names, rtol=rtol)
        else:
            raise CamberError(f"base: expected a BaseParameters, 'identifiable' or 'start', got {kind!r}")
    steps = (fd_step * (limits.q_max - limits.q_min), fd_step * limits.qd_max, fd_step * limits.qdd_max)

    def log_cond(traj):
        return excitation_objective(regressor, traj, base, times, vectorized=vectorized)[0]

    f_candidates = [log_cond(c) for c in candidates]
    start = candidates[int(np.argmin(f_candidates))]
    n_c = 40 * L if n_constraint_points is None else int(n_constraint_points)
    Bq, Bqd, Bqdd = fourier_basis(start.times(n_c), frequency, L)
    eye = np.eye(n)
    rows = [np.kron(eye, Bq), np.kron(eye, Bqd), np.kron(eye, Bqdd)]
    lbg = [np.repeat(limits.q_min, n_c), np.repeat(-limits.qd_max, n_c), np.repeat(-limits.qdd_max, n_c)]
    ubg = [np.repeat(limits.q_max, n_c), np.repeat(limits.qd_max, n_c), np.repeat(limits.qdd_max, n_c)]
    if rest_start:
        _, Bd0, Ba0 = fourier_basis([0.0], frequency, L)
        rows += [np.kron(eye, Bd0), np.kron(eye, Ba0)]
        lbg += [np.zeros(n), np.zeros(n)]
        ubg += [np.zeros(n), np.zeros(n)]
    A, lb, ub = np.vstack(rows), np.concatenate(lbg), np.concatenate(ubg)
    x_start = start.vector()
    scale = np.maximum(np.abs(x_start), 1e-3 * max(np.max(np.abs(x_start)), 1e-12))

    best = {"x": x_start, "f": float(min(f_candidates))}          # by log cond, whatever the phase
    count = {"f": len(candidates), "g": 0, "iter": 0}
    feas_tol = 1e-9 * np.maximum(1.0, np.abs(np.r_[lb, ub]).reshape(2, -1).max(axis=0))
    As = ca.DM(A * scale[None, :])
    status = "not run"
    phases = ([("d-optimal", int(d_optimal_iter))] if int(d_optimal_iter) > 0 else []) + [(criterion, int(max_iter))]
    for phase, iterations in phases:
        if iterations <= 0:
            continue

        def evaluate(z, grad, phase=phase):
            x = z * scale
            traj = FourierTrajectory.from_vector(x, n, L, frequency)
            f, g = excitation_objective(regressor, traj, base, times, criterion=phase,
                                        steps=steps if grad else None, vectorized=vectorized)
            c = f if phase == "condition" else log_cond(traj)
            gx = A @ x
            if c < best["f"] and np.all(gx >= lb - feas_tol) and np.all(gx <= ub + feas_tol):
                best["x"], best["f"] = x, c
            count["g" if grad else "f"] += 1
            return g * scale if grad else f

        cb = _LogCond(lambda z: evaluate(z, False), lambda z: evaluate(z, True), x_start.size)
        zs = ca.MX.sym("z", x_start.size)
        solver = ca.nlpsol("excitation", "ipopt", {"x": zs, "f": cb(zs), "g": ca.mtimes(As, zs)},
                           {"ipopt.hessian_approximation": "limited-memory", "ipopt.max_iter": iterations,
                            "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-6})
        solver(x0=best["x"] / scale, lbg=lb, ubg=ub)
        stats = solver.stats()
        status = str(stats.get("return_status", ""))
        count["iter"] += int(stats.get("iter_count", 0))
    traj = _within_limits(FourierTrajectory.from_vector(best["x"], n, L, frequency), limits)
    f_best = log_cond(traj)
    return ExcitationResult(trajectory=traj, start=start, condition=float(np.exp(f_best)),
                            condition_start=float(np.exp(min(f_candidates))), base=base, times=times,
                            status=status, iterations=count["iter"],
                            evaluations=count["f"], usage=limit_usage(traj, limits), seconds=time.perf_counter() - t0,
                            gradients=count["g"])
