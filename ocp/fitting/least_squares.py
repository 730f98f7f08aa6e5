"""Levenberg-Marquardt / Gauss-Newton for weighted, bounded, optionally robust least squares.

Minimises  0.5 sum_i rho(w_i r_i(theta)^2)  with r = model - data, theta within [lower, upper].

* Gauss-Newton Hessian J^T J, Marquardt damping lambda diag(J^T J) (Fletcher's scale-invariant
  form), accepted steps shrink lambda, rejected ones grow it; ``lambda0 = 0`` and no rejection
  gives plain Gauss-Newton.
* The step is solved on the column-scaled system: with D = diag(J^T J)^(1/2), the unit-diagonal
  matrix D^-1 J^T J D^-1 + lambda I is factored by Cholesky.  The scaling removes the spread of
  coefficient magnitudes (e.g. PKY1 ~ 20 against PHY1 ~ 1e-3), which is what makes J^T J of a
  Magic Formula fit look ill-conditioned; on the MF 6.1 Fy0 stage the scaled Jacobian's condition
  number is about 4e2, so the normal equations lose about 5 of 16 digits.  A QR factorisation of
  the 5*10^4 x 22 Jacobian costs 50 times more than forming J^T J (0.4 s against 7 ms, measured),
  so it is not used.  If the scaled matrix is not positive definite the step falls back to a
  least-squares solve of the same small system.
* With ``residual`` given, trial points are evaluated without the Jacobian; the Jacobian is
  evaluated only at accepted points (``LMResult.jacobian_evaluations`` = accepted iterations + 1).
* Bounds by an active set: coefficients on a bound whose descent direction points outwards are
  left out of the step, the others are solved for, and the trial point is projected onto the box.
* Huber loss by iteratively reweighted least squares: weights min(1, delta/|w r|), delta in the
  residual's units (default 1.345 x the robust scale of the current residuals).
* Stops when the relative cost decrease and the relative step are below ``tol`` or after
  ``max_iter`` iterations; returns the status text and iteration count.
* Progress: once the solve has run for ``progress_after`` seconds, one line per iteration
  (iteration, cost, relative step, lambda) goes to ``progress``, at most one per
  ``progress_interval`` seconds.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

__all__ = ["levenberg_marquardt", "LMResult", "IterationPrinter"]


@dataclass
class LMResult:
    """Result of :func:`levenberg_marquardt`.

    Attributes
    ----------
    x : numpy.ndarray
        Solution (n,).
    cost : float
        0.5 sum (w r)^2 (robust weights included for Huber) at ``x``.
    iterations : int
        Iterations (accepted steps; the last one may be the failed attempt that ended the solve).
    evaluations : int
        Residual evaluations (start and every trial point).
    status : str
    success : bool
    jacobian : numpy.ndarray or None
        Jacobian (N, n) at ``x`` (unweighted); None when solved with ``normal``.
    residual : numpy.ndarray
        Residual (N,) at ``x`` (unweighted).
    jacobian_evaluations : int
        Jacobian evaluations (start and accepted points only when ``residual`` was given).
    gram : numpy.ndarray or None
        (w J)^T (w J) at ``x`` (n, n), with the weights of the loss.
    """

    x: np.ndarray
    cost: float
    iterations: int
    evaluations: int
    status: str
    success: bool
    jacobian: np.ndarray | None
    residual: np.ndarray
    jacobian_evaluations: int = 0
    gram: np.ndarray | None = None


class IterationPrinter:
    """Per-iteration progress lines, shown only for long solves.

    Parameters
    ----------
    emit : callable
        Receives each line (e.g. ``print`` to stderr).
    label : str
        Prefix naming the stage, e.g. ``'fy0'``.
    after : float
        Seconds [s] since ``started`` before the first line is shown.
    interval : float
        Minimum seconds [s] between two lines.
    started : float, optional
        ``time.perf_counter()`` at the start of the stage (default: now).
    """

    def __init__(self, emit: Callable[[str], None], label: str = "", after: float = 2.0, interval: float = 0.25,
                 started: float | None = None):
        self.emit, self.label, self.after, self.interval = emit, label, after, interval
        self.started = time.perf_counter() if started is None else started
        self.last = -np.inf
        self.lines = 0

    def __call__(self, iteration: int, cost: float, step: float, lam: float | None) -> None:
        now = time.perf_counter()
        if now - self.started < self.after or now - self.last < self.interval:
            return
        self.last = now
        self.lines += 1
        lam_text = "-" if lam is None else f"{lam:.1e}"
        self.emit(f"{self.label + ' ' if self.label else ''}iteration {iteration}: cost {cost:.6e}, "
                  f"step {step:.2e}, lambda {lam_text} ({now - self.started:.1f} s)")


def _robust_weights(r: np.ndarray, delta: float | None) -> np.ndarray:
    if delta is None:
        mad = np.median(np.abs(r - np.median(r))) / 0.6745
        delta = 1.345 * max(mad, 1e-12)
    a = np.abs(r)
    return np.where(a <= delta, 1.0, delta / np.maximum(a, 1e-300))


def _scaled_step(A: np.ndarray, g: np.ndarray, lam: float, free: np.ndarray) -> np.ndarray:
    """The damped Gauss-Newton step of the free coefficients, on the unit-diagonal system."""
    n = g.size
    step = np.zeros(n)
    if not free.any():
        return step
    Af = A[np.ix_(free, free)]
    d = np.sqrt(np.maximum(np.diag(Af), 0.0))
    d = np.maximum(d, 1e-12 * max(1.0, float(d.max())))
    S = Af / np.outer(d, d)
    M = S + lam * np.eye(S.shape[0])
    rhs = -g[free] / d
    try:
        L = np.linalg.cholesky(M)
        z = np.linalg.solve(L.T, np.linalg.solve(L, rhs))
    except np.linalg.LinAlgError:
        z = np.linalg.lstsq(M, rhs, rcond=None)[0]
    step[free] = z / d
    return step


def levenberg_marquardt(fun: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]], x0, lower=None, upper=None,
                        weights=None, loss: str = "linear", huber_delta: float | None = None,
                        max_iter: int = 200, tol: float = 1e-10, lambda0: float = 1e-3,
                        callback: Callable | None = None, initial: tuple | None = None,
                        residual: Callable[[np.ndarray], np.ndarray] | None = None,
                        progress: Callable[[int, float, float, float | None], None] | None = None,
                        normal: Callable[[np.ndarray, np.ndarray, np.ndarray], tuple] | None = None) -> LMResult:
    """Solve the least-squares problem.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> (r, J)``: residuals (N,) and Jacobian (N, n).
    x0 : array_like
        Start (n,); it is projected onto the bounds.
    lower, upper : array_like, optional
        Bounds (use -inf / inf for none).
    weights : array_like, optional
        Per-residual weights w_i (N,), e.g. 1/sigma of each channel.
    loss : {'linear', 'huber'}
    huber_delta : float, optional
        Huber threshold in units of the weighted residual (default 1.345 x its robust scale).
    max_iter, tol, lambda0 : see the module docstring.
    callback : callable, optional
        ``callback(iteration, x, cost)`` after each accepted step.
    initial : (r, J), optional
        The residual and Jacobian at ``x0`` if the caller has them already.
    residual : callable, optional
        ``residual(x) -> r`` without the Jacobian, for trial points; then ``fun`` is called at
        accepted points only.  Without it every trial point is evaluated by ``fun``.
    progress : callable, optional
        ``progress(iteration, cost, relative step, lambda)`` after each accepted step, e.g. an
        :class:`IterationPrinter`.
    normal : callable, optional
        ``normal(x, r, rw) -> ((rw J)^T (rw J), (rw J)^T (rw r))`` at a point where ``residual``
        was just evaluated (r its value, rw the per-point weights of the loss there).  With it (and
        ``residual``) the N x n Jacobian is never formed: ``fun`` is not called, ``initial`` may be
        ``(r, (A, g))`` with A and g for the weights ``weights`` (used with ``loss='linear'``), and
        ``LMResult.jacobian`` is None.

    Returns
    -------
    LMResult
    """
    x = np.asarray(x0, float).copy()
    n = x.size
    lo = np.full(n, -np.inf) if lower is None else np.asarray(lower, float)
    hi = np.full(n, np.inf) if upper is None else np.asarray(upper, float)
    x = np.clip(x, lo, hi)
    fresh = initial is None or np.any(x != np.asarray(x0, float))
    if normal is not None and residual is not None:
        r, J = (residual(x), None) if fresh else initial
    else:
        normal = None
        r, J = fun(x) if fresh else initial
    w = np.ones_like(r) if weights is None else np.asarray(weights, float)
    uniform = bool(np.all(w == 1.0))
    evals, jevals = 1, 1

    def costs(r_, rw_):
        return 0.5 * float(np.sum((rw_ * r_) ** 2))

    def weights_at(r_):
        return w * _robust_weights(w * r_, huber_delta) ** 0.5 if loss == "huber" else w

    def normal_eq(x_, J_, r_, rw_):
        if normal is not None:
            return normal(x_, r_, None if uniform and loss == "linear" else rw_)
        if uniform and loss == "linear":      # no weights: skip the N x n weighted copy
            return J_.T @ J_, J_.T @ r_
        Jw = J_ * rw_[:, None]
        return Jw.T @ Jw, Jw.T @ (rw_ * r_)

    rw = weights_at(r)
    cost = costs(r, rw)
    if isinstance(J, tuple) and loss == "linear":
        (A, g), J = J, None
    else:
        A, g = normal_eq(x, J, r, rw)
    if normal is not None:
        J = None
    lam = lambda0
    status, success = "maximum iterations reached", False
    it = 0
    for it in range(1, max_iter + 1):
        # active set: a coefficient on a bound whose descent direction points out of the box stays put
        blocked = ((x <= lo) & (g > 0)) | ((x >= hi) & (g < 0))
        free = ~blocked
        improved = False
        J_new = None
        for _ in range(30):
            step = _scaled_step(A, g, lam, free)
            x_new = np.clip(x + step, lo, hi)
            if residual is not None:
                r_new = residual(x_new)
            else:
                r_new, J_new = fun(x_new)
                jevals += 1
            evals += 1
            rw_new = weights_at(r_new)
            cost_new = costs(r_new, rw_new) if np.all(np.isfinite(r_new)) else np.inf
            if cost_new <= cost:
                improved = True
                break
            lam = max(lam * 10, 1e-8)
        if not improved:
            status, success = "no decrease along the damped step (converged to the achievable accuracy)", True
            break
        if J_new is None and normal is None:
            r_new, J_new = fun(x_new)
            jevals += 1
        elif normal is not None:
            jevals += 1
        dx = float(np.max(np.abs(x_new - x) / (np.abs(x) + 1e-8))) if n else 0.0
        dc = (cost - cost_new) / max(cost, 1e-300)
        x, r, J, rw, cost = x_new, r_new, J_new, rw_new, cost_new
        A, g = normal_eq(x, J, r, rw)
        lam = max(lam / 10, 1e-12)
        if callback is not None:
            callback(it, x, cost)
        if progress is not None:
            progress(it, cost, dx, lam)
        if dc < tol and dx < np.sqrt(tol):
            status, success = "converged (relative cost decrease and step below tolerance)", True
            break
    return LMResult(x, cost, it, evals, status, success, J, r, jevals, A)
