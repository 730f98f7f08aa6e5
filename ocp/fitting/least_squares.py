"""Levenberg-Marquardt / Gauss-Newton for weighted, bounded, optionally robust least squares.

Minimises  0.5 sum_i rho(w_i r_i(theta)^2)  with r = model - data, theta within [lower, upper].

* Gauss-Newton Hessian J^T J, Marquardt damping lambda diag(J^T J) (Fletcher's scale-invariant
  form), accepted steps shrink lambda, rejected ones grow it; ``lambda0 = 0`` and no rejection
  gives plain Gauss-Newton.
* Bounds by an active set: coefficients on a bound whose descent direction points outwards are
  left out of the step, the others are solved for, and the trial point is projected onto the box.
* Huber loss by iteratively reweighted least squares: weights min(1, delta/|w r|), delta in the
  residual's units (default 1.345 x the robust scale of the current residuals).
* Stops when the relative cost decrease and the relative step are below ``tol`` or after
  ``max_iter`` iterations; returns the status text and iteration count.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

__all__ = ["levenberg_marquardt", "LMResult"]


@dataclass
class LMResult:
    x: np.ndarray
    cost: float
    iterations: int
    evaluations: int
    status: str
    success: bool
    jacobian: np.ndarray
    residual: np.ndarray


def _robust_weights(r: np.ndarray, delta: float | None) -> np.ndarray:
    if delta is None:
        mad = np.median(np.abs(r - np.median(r))) / 0.6745
        delta = 1.345 * max(mad, 1e-12)
    a = np.abs(r)
    return np.where(a <= delta, 1.0, delta / np.maximum(a, 1e-300))


def levenberg_marquardt(fun: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]], x0, lower=None, upper=None,
                        weights=None, loss: str = "linear", huber_delta: float | None = None,
                        max_iter: int = 200, tol: float = 1e-10, lambda0: float = 1e-3,
                        callback: Callable | None = None, initial: tuple | None = None) -> LMResult:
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
    max_iter, tol, lambda0 : see the module docstring.
    callback : callable, optional
        ``callback(iteration, x, cost)`` after each accepted step.
    initial : (r, J), optional
        The residual and Jacobian at ``x0`` if the caller has them already.
    """
    x = np.asarray(x0, float).copy()
    n = x.size
    lo = np.full(n, -np.inf) if lower is None else np.asarray(lower, float)
    hi = np.full(n, np.inf) if upper is None else np.asarray(upper, float)
    x = np.clip(x, lo, hi)
    r, J = fun(x) if initial is None or np.any(x != np.asarray(x0, float)) else initial
    w = np.ones_like(r) if weights is None else np.asarray(weights, float)
    uniform = bool(np.all(w == 1.0))
    evals = 1

    def costs(r_, rw_):
        return 0.5 * float(np.sum((rw_ * r_) ** 2))

    rw = w * (_robust_weights(w * r, huber_delta) ** 0.5 if loss == "huber" else 1.0)
    cost = costs(r, rw)
    lam = lambda0
    status, success = "maximum iterations reached", False
    it = 0
    for it in range(1, max_iter + 1):
        if uniform and loss == "linear":      # no weights: skip the N x n weighted copy
            A = J.T @ J
            g = J.T @ r
        else:
            Jw = J * rw[:, None]
            A = Jw.T @ Jw
            g = Jw.T @ (rw * r)
        diag = np.maximum(np.diag(A), 1e-12 * max(1.0, float(np.max(np.diag(A)))))
        # active set: a coefficient on a bound whose descent direction points out of the box stays put
        blocked = ((x <= lo) & (g > 0)) | ((x >= hi) & (g < 0))
        free = ~blocked
        improved = False
        for _ in range(30):
            step = np.zeros(n)
            try:
                Af = A[np.ix_(free, free)] + lam * np.diag(diag[free])
                step[free] = -np.linalg.solve(Af, g[free])
            except np.linalg.LinAlgError:
                lam = max(lam * 10, 1e-6)
                continue
            x_new = np.clip(x + step, lo, hi)
            r_new, J_new = fun(x_new)
            evals += 1
            if loss == "huber":
                rw_new = w * _robust_weights(w * r_new, huber_delta) ** 0.5
            else:
                rw_new = rw
            cost_new = costs(r_new, rw_new) if np.all(np.isfinite(r_new)) else np.inf
            if cost_new <= cost:
                improved = True
                break
            lam = max(lam * 10, 1e-8)
        if not improved:
            status, success = "no decrease along the damped step (converged to the achievable accuracy)", True
            break
        dx = np.max(np.abs(x_new - x) / (np.abs(x) + 1e-8))
        dc = (cost - cost_new) / max(cost, 1e-300)
        x, r, J, rw, cost = x_new, r_new, J_new, rw_new, cost_new
        lam = max(lam / 10, 1e-12)
        if callback is not None:
            callback(it, x, cost)
        if dc < tol and dx < np.sqrt(tol):
            status, success = "converged (relative cost decrease and step below tolerance)", True
            break
    return LMResult(x, cost, it, evals, status, success, J, r)
