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
(IPOPT, limited-memory Hessian); the condition number of any regressor callable is evaluated with
NumPy and its gradient by central differences, so the regressor needs no CasADi form.  The limits
are enforced at ``n_constraint_points`` equally spaced points of one period.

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

from .base_parameters import BaseParameters, qr_base, stack_regressor

__all__ = ["FourierTrajectory", "ExcitationLimits", "ExcitationResult", "fourier_basis", "random_trajectory",
           "limit_usage", "base_condition", "optimize_excitation"]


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
        IPOPT's return status.
    iterations : int
        IPOPT iterations.
    evaluations : int
        Condition-number evaluations (objective and finite differences).
    usage : dict
        :func:`limit_usage` of ``trajectory`` on a fine grid.
    seconds : float
        Wall time.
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


class _LogCond(ca.Callback):
    """CasADi callback: x -> log cond(Gamma_b(x)), Jacobian by central differences."""

    def __init__(self, objective, n, step):
        ca.Callback.__init__(self)
        self._objective, self._n, self._step = objective, n, step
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
        return [self._objective(np.array(arg[0]).ravel())]

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        self._jac = _LogCondJacobian(self._objective, self._n, self._step, name, opts)
        return self._jac


class _LogCondJacobian(ca.Callback):
    def __init__(self, objective, n, step, name, opts):
        ca.Callback.__init__(self)
        self._objective, self._n, self._step = objective, n, step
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
        x = np.array(arg[0]).ravel()
        g = np.zeros(self._n)
        for j in range(self._n):
            h = self._step * max(1.0, abs(x[j]))
            xp, xm = x.copy(), x.copy()
            xp[j] += h
            xm[j] -= h
            g[j] = (self._objective(xp) - self._objective(xm)) / (2.0 * h)
        return [ca.DM(g).T]


def optimize_excitation(regressor: Callable, limits: ExcitationLimits, *, frequency: float, n_harmonics: int = 5,
                        base: BaseParameters | None = None, start: FourierTrajectory | None = None,
                        n_samples: int = 100, n_constraint_points: int | None = None, rest_start: bool = False,
                        seed=0, max_iter: int = 60, fd_step: float = 1e-6, vectorized: bool = True,
                        names=None) -> ExcitationResult:
    """Fourier excitation coefficients minimising cond(Gamma_b) within the limits (seed 004, section 2.7).

    Solves  min_x log cond(Gamma_b(q(x), q'(x), q''(x)))  subject to, at ``n_constraint_points``
    equally spaced times of one period, q_min <= q <= q_max, |q'| <= qd_max, |q''| <= qdd_max
    (linear in x = (q0, a, b)) and, with ``rest_start``, q'(0) = q''(0) = 0; Gamma_b is the base
    regressor of ``base`` at ``n_samples`` equally spaced times of one period.  CasADi ``nlpsol``
    (IPOPT, limited-memory Hessian) with the objective and its central-difference gradient
    evaluated in NumPy.  The best feasible point evaluated is returned, so the result is never
    worse than the start.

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
    base : BaseParameters, optional
        Base set (default: :func:`~camber.ocp.identification.base_parameters.qr_base` of the
        regressor along the start trajectory, with ``names``).
    start : FourierTrajectory, optional
        Start (default :func:`random_trajectory` with ``seed``, half the tightest limit).
    n_samples : int
        Samples of one period for the condition number.
    n_constraint_points : int, optional
        Points of one period where the limits are imposed (default 40 L).
    rest_start : bool
        Impose zero speed and acceleration at t = 0.
    seed : int, optional
        Seed of the random start.
    max_iter : int
        IPOPT iterations.
    fd_step : float
        Relative central-difference step of the gradient.
    vectorized : bool
        See ``stack_regressor``.
    names : sequence of str, optional
        Parameter names for the default base set.

    Returns
    -------
    ExcitationResult
    """
    t0 = time.perf_counter()
    n, L = limits.n_coordinates, int(n_harmonics)
    if start is None:
        start = random_trajectory(limits, L, frequency, seed=seed, rest_start=rest_start)
    if start.n_coordinates != n or start.n_harmonics != L or start.frequency != frequency:
        raise CamberError(f"start: expected {n} coordinates, {L} harmonics at {frequency} rad/s; got "
                          f"{start.n_coordinates}, {start.n_harmonics} at {start.frequency} rad/s")
    times = start.times(n_samples)
    if base is None:
        G, _ = stack_regressor(regressor, *start(times), vectorized=vectorized)
        base = qr_base(G, names)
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

    best = {"x": x_start, "f": np.inf}
    count = [0]
    feas_tol = 1e-9 * np.maximum(1.0, np.abs(np.r_[lb, ub]).reshape(2, -1).max(axis=0))

    def objective(z):
        x = z * scale
        count[0] += 1
        traj = FourierTrajectory.from_vector(x, n, L, frequency)
        f = float(np.log(base_condition(regressor, traj, base, times, vectorized=vectorized)))
        g = A @ x
        if f < best["f"] and np.all(g >= lb - feas_tol) and np.all(g <= ub + feas_tol):
            best["x"], best["f"] = x, f
        return f

    f_start = objective(x_start / scale)
    cb = _LogCond(objective, x_start.size, fd_step)
    z = ca.MX.sym("z", x_start.size)
    As = ca.DM(A * scale[None, :])
    solver = ca.nlpsol("excitation", "ipopt", {"x": z, "f": cb(z), "g": ca.mtimes(As, z)},
                       {"ipopt.hessian_approximation": "limited-memory", "ipopt.max_iter": int(max_iter),
                        "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-6})
    solver(x0=x_start / scale, lbg=lb, ubg=ub)
    stats = solver.stats()
    traj = FourierTrajectory.from_vector(best["x"], n, L, frequency)
    return ExcitationResult(trajectory=traj, start=start, condition=float(np.exp(best["f"])),
                            condition_start=float(np.exp(f_start)), base=base, times=times,
                            status=str(stats.get("return_status", "")), iterations=int(stats.get("iter_count", 0)),
                            evaluations=count[0], usage=limit_usage(traj, limits), seconds=time.perf_counter() - t0)
