"""Weighted least squares for models linear in their parameters, Gamma phi = y (seed 004, section 2.6-2.7).

:func:`weighted_least_squares` estimates a full-column-rank parameter vector (usually the base
parameters, Gamma_b = :meth:`BaseParameters.regressor` of
:mod:`camber.ocp.identification.base_parameters`) with per-row or per-equation weights
w = 1 / sigma^2, and reports

* the estimate phi_hat = argmin ||W^1/2 (y - Gamma phi)||,
* its covariance sigma_hat^2 (Gamma^T W Gamma)^-1 with the residual variance
  sigma_hat^2 = ||W^1/2 (y - Gamma phi_hat)||^2 / (M - n) (Gautier & Khalil), or
  (Gamma^T W Gamma)^-1 when the sigmas given are taken as absolute, and the standard deviations,
* the condition number of W^1/2 Gamma and the relative error ||y - Gamma phi_hat|| / ||y||.

:func:`cross_validate` predicts other data (trajectories not used for the identification, section
2.7) and reports the prediction RMS and relative error of y, pooled and per equation.

Rows are stacked sample-major as in :func:`~camber.ocp.identification.base_parameters.stack_regressor`
(row k n_eq + e is equation e of sample k), so per-equation weights need only ``n_equations``.
Units are those of the model (SI): y in the units of each equation (N, N m), parameters in theirs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from camber.symbolic.errors import CamberError

from .base_parameters import _augmented_r, _equation_index, _matrix, _names, numerical_rank

__all__ = ["LinearEstimate", "CrossValidation", "weighted_least_squares", "cross_validate"]


@dataclass(frozen=True)
class CrossValidation:
    """Prediction of data not used for the identification.

    Attributes
    ----------
    rms : float
        sqrt(mean((y - Gamma phi_hat)^2)) over all rows (units of y).
    relative_error : float
        ||y - Gamma phi_hat|| / ||y|| [-].
    rms_per_equation, relative_error_per_equation : ndarray or None
        The same for each equation (when the equation of each row is known).
    residual : ndarray, shape (M,)
        y - Gamma phi_hat.
    """

    rms: float
    relative_error: float
    rms_per_equation: np.ndarray | None
    relative_error_per_equation: np.ndarray | None
    residual: np.ndarray


def _errors(y: np.ndarray, residual: np.ndarray, e: np.ndarray | None):
    rms = float(np.sqrt(np.mean(residual ** 2)))
    ny = np.linalg.norm(y)
    rel = float(np.linalg.norm(residual) / ny) if ny > 0 else float("inf")
    if e is None:
        return rms, rel, None, None
    k = int(e.max()) + 1
    rms_e = np.array([np.sqrt(np.mean(residual[e == i] ** 2)) if np.any(e == i) else np.nan for i in range(k)])
    rel_e = np.array([np.linalg.norm(residual[e == i]) / np.linalg.norm(y[e == i])
                      if np.any(e == i) and np.linalg.norm(y[e == i]) > 0 else np.nan for i in range(k)])
    return rms, rel, rms_e, rel_e


@dataclass(frozen=True)
class LinearEstimate:
    """A weighted least-squares estimate of Gamma phi = y.

    Attributes
    ----------
    names : tuple of str
        Parameter names.
    values : ndarray, shape (n,)
        phi_hat (units of the parameters).
    std : ndarray, shape (n,)
        Standard deviations sqrt(diag(covariance)).
    covariance : ndarray, shape (n, n)
        sigma_hat^2 (Gamma^T W Gamma)^-1 (or (Gamma^T W Gamma)^-1 with ``absolute_sigma``).
    residual_variance : float
        sigma_hat^2 = ||W^1/2 r||^2 / (M - n) (dimensionless when W = 1/sigma^2; 1 if absolute).
    dof : int
        M - n.
    condition : float
        cond(W^1/2 Gamma) = sigma_max / sigma_min.
    relative_error : float
        ||y - Gamma phi_hat|| / ||y|| (unweighted) [-].
    weighted_relative_error : float
        ||W^1/2 (y - Gamma phi_hat)|| / ||W^1/2 y|| [-].
    rms : float
        RMS of the unweighted residual (units of y).
    rms_per_equation : ndarray or None
        RMS residual of each equation.
    sigma_per_equation : ndarray or None
        The per-equation sigmas used for the weights (given, or estimated with ``weights='auto'``).
    weights : ndarray, shape (M,)
        Row weights used.
    residual : ndarray, shape (M,)
        y - Gamma phi_hat.
    n_equations : int or None
        Equations per sample (when known).
    """

    names: tuple[str, ...]
    values: np.ndarray
    std: np.ndarray
    covariance: np.ndarray
    residual_variance: float
    dof: int
    condition: float
    relative_error: float
    weighted_relative_error: float
    rms: float
    rms_per_equation: np.ndarray | None
    sigma_per_equation: np.ndarray | None
    weights: np.ndarray
    residual: np.ndarray
    n_equations: int | None = None

    @property
    def relative_std(self) -> np.ndarray:
        """100 std / |phi_hat| [%] (inf where phi_hat = 0)."""
        with np.errstate(divide="ignore"):
            return 100.0 * self.std / np.abs(self.values)

    def predict(self, Gamma) -> np.ndarray:
        """Gamma phi_hat for a regressor with the same columns (units of y)."""
        G = np.asarray(Gamma, dtype=float)
        if G.shape[-1] != self.values.size:
            raise CamberError(f"Gamma: expected {self.values.size} columns ({', '.join(self.names)}), "
                              f"got {G.shape[-1]}")
        return G @ self.values

    def cross_validate(self, Gamma, y, *, equation_index=None, n_equations: int | None = None) -> CrossValidation:
        """Predict other data; see :func:`cross_validate`."""
        if n_equations is None and equation_index is None:
            n_equations = self.n_equations
        return cross_validate(self, Gamma, y, equation_index=equation_index, n_equations=n_equations)

    def table(self, digits: int = 6) -> str:
        """One line per parameter: value, std and relative std."""
        lines = [f"{'parameter':>14s} {'value':>14s} {'std':>12s} {'std %':>9s}"]
        for name, v, s, r in zip(self.names, self.values, self.std, self.relative_std):
            lines.append(f"{name:>14s} {v:>14.{digits}g} {s:>12.4g} {r:>9.3g}")
        lines.append(f"cond = {self.condition:.4g}; relative error = {self.relative_error:.4g}; "
                     f"sigma_hat^2 = {self.residual_variance:.4g} (dof {self.dof})")
        return "\n".join(lines)


def _solve(Gw: np.ndarray, yw: np.ndarray, names, rtol):
    """Least squares through R of [Gw, yw] = Q R and the SVD R_G = U Sigma V^T (phi = V Sigma^-1 U^T Q^T yw)."""
    n = Gw.shape[1]
    Ra = _augmented_r(Gw, yw)
    U, s, Vt = np.linalg.svd(Ra[:n, :n], full_matrices=False)
    r, _ = numerical_rank(s, Gw.shape, rtol)
    if r < n:
        raise CamberError(f"Gamma: rank {r} < {n} columns ({', '.join(names)}); the parameters are not all "
                          "identifiable: reduce to base parameters first (base_parameters.qr_base / svd_base)")
    return Vt.T @ ((U.T @ Ra[:n, n]) / s), s, Vt


def weighted_least_squares(Gamma, y, *, names: Sequence[str] | None = None, weights=None, sigma=None,
                           equation_index=None, n_equations: int | None = None, absolute_sigma: bool = False,
                           rtol: float | None = None) -> LinearEstimate:
    """Weighted least-squares estimate of phi in Gamma phi = y, with standard deviations.

    Parameters
    ----------
    Gamma : array_like, shape (M, n)
        Stacked regressor of full column rank (reduce to base parameters first).
    y : array_like, shape (M,)
        Measurements (units of each equation, e.g. N or N m).
    names : sequence of str, optional
        Parameter names.
    weights : array_like or 'auto', optional
        Row weights (shape (M,)) or per-equation weights (shape (n_eq,)), w = 1 / sigma^2; or
        ``'auto'``: ordinary least squares first, then sigma_e^2 = ||r_e||^2 / (M_e - n) per
        equation and w = 1 / sigma_e^2 (Gautier & Poignet).  Default: unit weights.
    sigma : array_like, optional
        Standard deviations of the measurements per row or per equation (units of y); gives
        w = 1 / sigma^2.  Exclusive with ``weights``.
    equation_index : array_like of int, shape (M,), optional
        Equation of each row; or ``n_equations`` for sample-major stacking.
    n_equations : int, optional
        Equations per sample.
    absolute_sigma : bool
        Take ``sigma`` as the true noise level: covariance (Gamma^T W Gamma)^-1 instead of
        sigma_hat^2 (Gamma^T W Gamma)^-1.
    rtol : float, optional
        Relative singular-value threshold of the rank test (default machine rank).

    Returns
    -------
    LinearEstimate
    """
    G = _matrix("Gamma", Gamma)
    M, n = G.shape
    names = _names(names, n)
    y = np.asarray(y, dtype=float).ravel()
    if y.shape != (M,):
        raise CamberError(f"y: expected {M} values (one per regressor row), got {y.size}")
    if not np.all(np.isfinite(y)):
        raise CamberError("y: contains NaN or inf")
    if M <= n:
        raise CamberError(f"Gamma: {M} rows for {n} parameters; need more rows than parameters")
    e = _equation_index(M, equation_index, n_equations)
    n_eq = int(e.max()) + 1 if e is not None else None
    if weights is not None and sigma is not None:
        raise CamberError("weights and sigma: give one of them, not both")
    if absolute_sigma and sigma is None:
        raise CamberError("absolute_sigma: needs sigma")

    def per_row(name, value):
        v = np.asarray(value, dtype=float).ravel()
        if v.size == M:
            return v
        if e is not None and v.size == n_eq:
            return v[e]
        raise CamberError(f"{name}: expected {M} row values" + (f" or {n_eq} per-equation values" if e is not None else
                                                                   " (give n_equations for per-equation values)")
                          + f", got {v.size}")

    sigma_eq = None
    if isinstance(weights, str):
        if weights != "auto":
            raise CamberError(f"weights: expected an array or 'auto', got {weights!r}")
        if e is None:
            raise CamberError("weights='auto': needs n_equations or equation_index")
        r0 = y - G @ _solve(G, y, names, rtol)[0]
        sigma_eq = np.array([np.sqrt(np.sum(r0[e == k] ** 2) / max(np.sum(e == k) - n, 1)) for k in range(n_eq)])
        if np.any(sigma_eq <= 0):
            raise CamberError("weights='auto': an equation has zero residual; give weights explicitly")
        w = 1.0 / sigma_eq[e] ** 2
    elif sigma is not None:
        s = per_row("sigma", sigma)
        if np.any(s <= 0) or not np.all(np.isfinite(s)):
            raise CamberError("sigma: standard deviations must be positive and finite")
        w = 1.0 / s ** 2
        if np.asarray(sigma).size == n_eq and n_eq != M:
            sigma_eq = np.asarray(sigma, dtype=float).ravel()
    elif weights is not None:
        w = per_row("weights", weights)
        if np.any(w < 0) or not np.all(np.isfinite(w)):
            raise CamberError("weights: must be non-negative and finite")
    else:
        w = np.ones(M)
    sw = np.sqrt(w)
    Gw, yw = G * sw[:, None], y * sw
    phi, s, Vt = _solve(Gw, yw, names, rtol)
    residual = y - G @ phi
    rw = sw * residual
    dof = M - n
    s2 = 1.0 if absolute_sigma else float(rw @ rw / dof)
    cov = s2 * (Vt.T / s ** 2) @ Vt                  # sigma_hat^2 (G^T W G)^-1 = sigma_hat^2 V Sigma^-2 V^T
    rms, rel, rms_e, _ = _errors(y, residual, e)
    return LinearEstimate(names=names, values=phi, std=np.sqrt(np.diag(cov)), covariance=cov, residual_variance=s2,
                          dof=dof, condition=float(s[0] / s[-1]), relative_error=rel,
                          weighted_relative_error=float(np.linalg.norm(rw) / np.linalg.norm(yw)), rms=rms,
                          rms_per_equation=rms_e, sigma_per_equation=sigma_eq, weights=w, residual=residual,
                          n_equations=n_eq if (e is not None and equation_index is None) else None)


def cross_validate(estimate: LinearEstimate, Gamma, y, *, equation_index=None,
                   n_equations: int | None = None) -> CrossValidation:
    """Predict data not used for the identification (seed 004, section 2.7) and compare.

    Parameters
    ----------
    estimate : LinearEstimate
        From :func:`weighted_least_squares`.
    Gamma : array_like, shape (M, n)
        Regressor of the validation data, same columns as the estimate.
    y : array_like, shape (M,)
        Validation measurements (units of each equation).
    equation_index, n_equations
        Equation of each row, for the per-equation errors.

    Returns
    -------
    CrossValidation
        Prediction RMS and relative error of y, pooled and per equation.
    """
    G = _matrix("Gamma", Gamma)
    y = np.asarray(y, dtype=float).ravel()
    if y.shape != (G.shape[0],):
        raise CamberError(f"y: expected {G.shape[0]} values (one per regressor row), got {y.size}")
    if not np.all(np.isfinite(y)):
        raise CamberError("y: contains NaN or inf")
    residual = y - estimate.predict(G)
    e = _equation_index(G.shape[0], equation_index, n_equations)
    rms, rel, rms_e, rel_e = _errors(y, residual, e)
    return CrossValidation(rms=rms, relative_error=rel, rms_per_equation=rms_e, relative_error_per_equation=rel_e,
                           residual=residual)
