"""Base parameters of a model linear in its parameters, K(q, q', q'') phi = y (seed 004, section 2.6).

A regressor K stacked over N samples, Gamma phi = y (Gamma of size N n_eq x n_phi), rarely has full
column rank: some parameters never enter the equations (structurally null columns) and others enter
only in fixed combinations (a link's inertia always together with the next link's mass times a
length squared).  Only the *base parameters*, r = rank(Gamma) independent combinations, can be
identified.  This module finds them in the three ways of digest ``seed003_drift_seed004_identification.md``
PART 2, section 2.6 (Gautier & Khalil's numerical base parameters; the Valero/Mata "relevant
parameter" approach):

1. :func:`null_columns` / :func:`structural_null_columns`: parameters that never affect y over
   random samples of (q, q', q'') (section 2.6, item 1);
2. :func:`svd_base`: Gamma = U Sigma V^T, numerical rank r = #{sigma_j > tol} with
   tol = max(rows, cols) eps sigma_1 (machine rank) or tol = rtol sigma_1 (a user threshold), base
   combinations phi_b = V_1^T phi (no physical meaning); :func:`qr_base`: QR with column pivoting,
   Gamma P = Q [R11 R12], giving physically meaningful groupings phi_b = phi_1 + R11^-1 R12 phi_2
   (section 2.6, item 2), printed as readable strings or as SymPy expressions;
3. :func:`eliminate_low_contribution`: the paper's second method (section 2.6, item 3): with a
   reference phi, the contribution c_j = ||Gamma_:,j phi_j|| / ||y|| of each parameter (pooled and
   per equation); the smallest is removed, the rest re-identified, and the removal accepted while
   the relative prediction error ||y - Gamma_red phi_red|| / ||y|| stays below a stated threshold;
   then the SVD of step 2 on what is left.

Every analysis returns a :class:`BaseParameters` that maps the full parameter vector to the base
one (``values``, phi_b = P phi) and the full regressor to the base regressor (``regressor``,
Gamma_b = Gamma W), with Gamma W P = Gamma on the data analysed, so that Gamma phi = Gamma_b phi_b.

Regressors
----------
A regressor is given either as a stacked matrix or as a callable
``regressor(q, qd, qdd) -> K`` taking arrays of shape (N, n_q) (generalized coordinates [m or rad],
speeds [m/s or rad/s], accelerations [m/s^2 or rad/s^2]) and returning K of shape (N, n_eq, n_phi);
:func:`stack_regressor` stacks it sample-major (rows k n_eq ... k n_eq + n_eq - 1 are sample k).
Units follow the model (SI, DESIGN.md); nothing here assumes a vehicle axis convention.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from camber.symbolic.errors import CamberError, CamberWarning

__all__ = ["stack_regressor", "random_states", "null_columns", "structural_null_columns",
           "numerical_rank", "BaseParameters", "svd_base", "qr_base", "base_rank_over_samples",
           "Contributions", "contributions", "Elimination", "eliminate_low_contribution",
           "prediction_error"]

Regressor = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]
_EPS = np.finfo(float).eps


# ------------------------------------------------------------------------------------------------
# regressors and samples
# ------------------------------------------------------------------------------------------------
def _as_states(name: str, value, n_samples: int | None = None) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2:
        raise CamberError(f"{name}: expected an array of shape (N, n_q), got shape {arr.shape}")
    if n_samples is not None and arr.shape[0] != n_samples:
        raise CamberError(f"{name}: expected {n_samples} samples, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise CamberError(f"{name}: contains NaN or inf")
    return arr


def stack_regressor(regressor: Regressor, q, qd, qdd, *, vectorized: bool = True) -> tuple[np.ndarray, int]:
    """Evaluate a regressor at N samples and stack it into Gamma (seed 004, section 2.5).

    Parameters
    ----------
    regressor : callable
        ``regressor(q, qd, qdd)``; with ``vectorized=True`` it takes arrays of shape (N, n_q) and
        returns K of shape (N, n_eq, n_phi); with ``vectorized=False`` it takes one sample (1-D
        arrays of length n_q) and returns K of shape (n_eq, n_phi).
    q, qd, qdd : array_like, shape (N, n_q)
        Coordinates [m or rad], speeds [m/s or rad/s] and accelerations [m/s^2 or rad/s^2].
    vectorized : bool
        Whether ``regressor`` takes all samples at once.

    Returns
    -------
    Gamma : ndarray, shape (N n_eq, n_phi)
        Stacked sample-major: rows ``k*n_eq + e`` hold equation e of sample k.
    n_eq : int
        Equations per sample.
    """
    q = _as_states("q", q)
    n = q.shape[0]
    qd = _as_states("qd", qd, n)
    qdd = _as_states("qdd", qdd, n)
    if vectorized:
        K = np.asarray(regressor(q, qd, qdd), dtype=float)
        if K.ndim == 2 and n == 1:
            K = K[None]
        if K.ndim != 3 or K.shape[0] != n:
            raise CamberError(f"regressor: expected an array of shape ({n}, n_eq, n_phi) for {n} samples, "
                              f"got shape {K.shape}")
    else:
        K = np.stack([np.asarray(regressor(q[k], qd[k], qdd[k]), dtype=float) for k in range(n)])
        if K.ndim != 3:
            raise CamberError(f"regressor: expected an (n_eq, n_phi) array per sample, got shape {K.shape[1:]}")
    if not np.all(np.isfinite(K)):
        raise CamberError("regressor: returned NaN or inf")
    return K.reshape(n * K.shape[1], K.shape[2]), int(K.shape[1])


def random_states(n_samples: int, q_bounds, qd_bound, qdd_bound, *,
                  seed=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random (q, q', q'') samples, uniform in a box, for structural and rank analyses.

    Parameters
    ----------
    n_samples : int
        Number of samples N.
    q_bounds : (array_like, array_like)
        Lower and upper coordinate bounds [m or rad], each of length n_q.
    qd_bound, qdd_bound : array_like
        Speed [m/s or rad/s] and acceleration [m/s^2 or rad/s^2] bounds (length n_q or scalar):
        samples are uniform in [-bound, bound].
    seed : int or numpy.random.Generator, optional
        Random seed.

    Returns
    -------
    q, qd, qdd : ndarray, shape (N, n_q)
    """
    if int(n_samples) < 1:
        raise CamberError(f"n_samples: must be >= 1, got {n_samples}")
    rng = np.random.default_rng(seed)
    lo, hi = (np.atleast_1d(np.asarray(b, dtype=float)) for b in q_bounds)
    if lo.shape != hi.shape or np.any(hi < lo):
        raise CamberError("q_bounds: lower and upper bounds must have the same length and lower <= upper")
    nq = lo.size
    vd = np.broadcast_to(np.abs(np.asarray(qd_bound, dtype=float)), (nq,))
    va = np.broadcast_to(np.abs(np.asarray(qdd_bound, dtype=float)), (nq,))
    q = lo + (hi - lo) * rng.random((n_samples, nq))
    qd = vd * rng.uniform(-1.0, 1.0, (n_samples, nq))
    qdd = va * rng.uniform(-1.0, 1.0, (n_samples, nq))
    return q, qd, qdd


def _matrix(name: str, Gamma) -> np.ndarray:
    G = np.asarray(Gamma, dtype=float)
    if G.ndim != 2 or G.shape[0] == 0 or G.shape[1] == 0:
        raise CamberError(f"{name}: expected a non-empty 2-D regressor matrix, got shape {G.shape}")
    if not np.all(np.isfinite(G)):
        raise CamberError(f"{name}: contains NaN or inf")
    return G


def _names(names, n: int) -> tuple[str, ...]:
    if names is None:
        return tuple(f"phi{j}" for j in range(n))
    names = tuple(str(s) for s in names)
    if len(names) != n:
        raise CamberError(f"names: {len(names)} names for {n} regressor columns")
    if len(set(names)) != n:
        dup = sorted({s for s in names if names.count(s) > 1})
        raise CamberError(f"names: duplicate parameter names {', '.join(dup)}")
    return names


def null_columns(Gamma, *, rtol: float = 1e-12) -> np.ndarray:
    """Indices of the (numerically) null columns of a stacked regressor.

    A column is null when its 2-norm is at most ``rtol`` times the largest column norm
    (all columns are null when Gamma is zero).

    Parameters
    ----------
    Gamma : array_like, shape (M, n_phi)
        Stacked regressor.
    rtol : float
        Relative threshold on the column norms [-].

    Returns
    -------
    ndarray of int
    """
    G = _matrix("Gamma", Gamma)
    norms = np.linalg.norm(G, axis=0)
    return np.flatnonzero(norms <= rtol * norms.max()) if norms.max() > 0 else np.arange(G.shape[1])


def structural_null_columns(regressor: Regressor, q_bounds, qd_bound, qdd_bound, *, n_samples: int = 50,
                            seed=0, rtol: float = 1e-12, vectorized: bool = True) -> np.ndarray:
    """Parameters that never affect y: columns null over random (q, q', q'') samples (section 2.6, item 1).

    Parameters
    ----------
    regressor : callable
        See :func:`stack_regressor`.
    q_bounds, qd_bound, qdd_bound
        Sample box, see :func:`random_states` (SI units of the coordinates).
    n_samples : int
        Random samples N.
    seed : int, optional
        Random seed.
    rtol : float
        Relative column-norm threshold of :func:`null_columns`.
    vectorized : bool
        See :func:`stack_regressor`.

    Returns
    -------
    ndarray of int
        Column indices.
    """
    G, _ = stack_regressor(regressor, *random_states(n_samples, q_bounds, qd_bound, qdd_bound, seed=seed),
                           vectorized=vectorized)
    return null_columns(G, rtol=rtol)


def numerical_rank(singular_values, shape: tuple[int, int], rtol: float | None = None) -> tuple[int, float]:
    """Numerical rank from singular values (section 2.6, item 2).

    Parameters
    ----------
    singular_values : array_like
        Singular values in decreasing order.
    shape : (int, int)
        Shape of the matrix they come from.
    rtol : float, optional
        User threshold on sigma_j / sigma_1; default the machine rank threshold
        tol = max(rows, cols) eps sigma_1.

    Returns
    -------
    rank : int
        #{sigma_j > tol}.
    tol : float
        The absolute threshold used.
    """
    s = np.asarray(singular_values, dtype=float)
    if s.size == 0 or s[0] == 0.0:
        return 0, 0.0
    if rtol is None:
        tol = max(shape) * _EPS * s[0]
    else:
        if not 0.0 < rtol < 1.0:
            raise CamberError(f"rtol: the relative singular-value threshold must be in (0, 1), got {rtol}")
        tol = rtol * s[0]
    return int(np.sum(s > tol)), float(tol)


def _r_factor(G: np.ndarray) -> np.ndarray:
    """R of G = Q R when G is tall (same singular values, right singular vectors and pivoted QR)."""
    return np.linalg.qr(G, mode="r") if G.shape[0] > G.shape[1] else G


def _augmented_r(G: np.ndarray, y: np.ndarray) -> np.ndarray:
    """R of [G, y] = Q R (at most n + 1 rows).

    Every least-squares problem on a subset S of G's columns has the same solution and residual
    norm on R: ||y - G_S phi|| = ||R[:, -1] - R[:, S] phi||, since y and G_S lie in range(Q).
    """
    return np.linalg.qr(np.column_stack([G, y]), mode="r")


# ------------------------------------------------------------------------------------------------
# base parameter sets
# ------------------------------------------------------------------------------------------------
def _format_coefficient(c: float, digits: int) -> str:
    return f"{c:.{digits}g}"


@dataclass(frozen=True)
class BaseParameters:
    """A base parameter set: phi_b = P phi (r values) and Gamma_b = Gamma W, with Gamma W P = Gamma.

    Attributes
    ----------
    names : tuple of str
        The full parameter vector's names (length n).
    method : str
        ``'svd'`` (phi_b = V_1^T phi) or ``'qr'`` (phi_b = phi_1 + R11^-1 R12 phi_2).
    rank : int
        Number of base parameters r.
    P : ndarray, shape (r, n)
        Full -> base parameter map.
    W : ndarray, shape (n, r)
        Full -> base regressor map (a column selection for ``'qr'``).
    base_names : tuple of str
        ``'qr'``: the independent parameters' names (each stands for its group); ``'svd'``:
        ``b1 ... br``.
    null : tuple of int
        Structurally null columns (dropped before the analysis).
    removed : tuple of int
        Columns removed by contribution elimination (dropped before the analysis).
    independent, dependent : tuple of int
        ``'qr'``: the parameters kept as independent (in base order) and those regrouped into them;
        ``'svd'``: the analysed columns and ().
    singular_values : ndarray
        Singular values of the analysed (non-null, non-removed, possibly scaled) columns.
    tol : float
        Absolute rank threshold on those singular values; ``rtol`` the relative one given (or None
        for machine rank, tol = max(rows, cols) eps sigma_1).
    condition : float
        cond(Gamma_b) = sigma_max / sigma_min of the base regressor on the data analysed.
    scaled : bool
        Whether the columns were scaled to unit norm for the rank and pivot decisions.
    """

    names: tuple[str, ...]
    method: str
    rank: int
    P: np.ndarray
    W: np.ndarray
    base_names: tuple[str, ...]
    null: tuple[int, ...]
    removed: tuple[int, ...]
    independent: tuple[int, ...]
    dependent: tuple[int, ...]
    singular_values: np.ndarray
    tol: float
    rtol: float | None
    condition: float
    scaled: bool = False
    _drop: float = field(default=1e-9, repr=False)

    def values(self, phi) -> np.ndarray:
        """Base parameter values phi_b = P phi of a full parameter vector phi (units of phi)."""
        phi = np.asarray(phi, dtype=float)
        if phi.shape[-1] != len(self.names):
            raise CamberError(f"phi: expected {len(self.names)} parameters ({', '.join(self.names)}), "
                              f"got {phi.shape[-1]}")
        return phi @ self.P.T

    def regressor(self, Gamma) -> np.ndarray:
        """Base regressor Gamma_b = Gamma W of a full stacked regressor (M x n -> M x r)."""
        G = np.asarray(Gamma, dtype=float)
        if G.shape[-1] != len(self.names):
            raise CamberError(f"Gamma: expected {len(self.names)} columns, got {G.shape[-1]}")
        if self.method == "qr":
            return G[..., list(self.independent)]
        return G @ self.W

    def full(self, phi_b) -> np.ndarray:
        """A full parameter vector phi with P phi = phi_b (W phi_b for 'svd'; the independent entries for 'qr')."""
        phi_b = np.asarray(phi_b, dtype=float)
        if phi_b.shape[-1] != self.rank:
            raise CamberError(f"phi_b: expected {self.rank} base parameters, got {phi_b.shape[-1]}")
        return phi_b @ self.W.T

    def combinations(self, digits: int = 6) -> list[str]:
        """Each base parameter as a readable combination, e.g. ``'zz1_R = zz1 + 0.49*m2'``.

        Coefficients are printed to ``digits`` significant digits; those below 1e-9 of the row's
        largest are left out.
        """
        out = []
        for i in range(self.rank):
            row = self.P[i]
            big = np.max(np.abs(row)) if row.size else 0.0
            terms = []
            for j in np.flatnonzero(np.abs(row) > self._drop * big):
                c = row[j]
                if self.method == "qr" and j == self.independent[i] and abs(c - 1.0) < 1e-12:
                    body = self.names[j]
                else:
                    body = f"{_format_coefficient(abs(c), digits)}*{self.names[j]}"
                terms.append(("- " if c < 0 else "+ ") + body)
            text = " ".join(terms)
            text = text[2:] if text.startswith("+ ") else "-" + text[2:] if text else "0"
            label = f"{self.base_names[i]}_R" if self.method == "qr" else self.base_names[i]
            out.append(f"{label} = {text}")
        return out

    def expressions(self, symbols=None, *, rational: bool = False, digits: int = 12) -> list:
        """Each base parameter as a SymPy expression of named symbols.

        Parameters
        ----------
        symbols : sequence of sympy.Symbol, optional
            One symbol per full parameter (default ``sympy.Symbol(name)``).
        rational : bool
            Convert the coefficients to nearby rationals (``sympy.nsimplify``) so that e.g. 0.49
            reads ``49/100``.
        digits : int
            Significant digits kept of each coefficient.
        """
        import sympy as sp

        syms = [sp.Symbol(s) for s in self.names] if symbols is None else list(symbols)
        if len(syms) != len(self.names):
            raise CamberError(f"symbols: expected {len(self.names)} symbols, got {len(syms)}")
        out = []
        for i in range(self.rank):
            row = self.P[i]
            big = np.max(np.abs(row)) if row.size else 0.0
            expr = sp.Integer(0)
            for j in np.flatnonzero(np.abs(row) > self._drop * big):
                c = float(f"{row[j]:.{digits}g}")
                coeff = sp.nsimplify(c, rational=True, tolerance=10.0 ** (-digits) * max(1.0, abs(c))) if rational \
                    else (sp.Integer(1) if c == 1.0 else sp.Float(c, digits))
                expr += coeff * syms[j]
            out.append(expr)
        return out

    def describe(self, digits: int = 6) -> str:
        """A multi-line summary: method, rank and threshold, condition number, null and removed
        parameters, and the combinations."""
        lines = [f"base parameters ({self.method}{', scaled columns' if self.scaled else ''}): rank {self.rank} of "
                 f"{len(self.names)} parameters; rank threshold "
                 + (f"sigma_j > {self.rtol:g} sigma_1" if self.rtol is not None else
                    "sigma_j > max(rows, cols) eps sigma_1")
                 + f" = {self.tol:.3g}; cond(Gamma_b) = {self.condition:.4g}"]
        if self.null:
            lines.append("structurally null: " + ", ".join(self.names[j] for j in self.null))
        if self.removed:
            lines.append("removed (low contribution): " + ", ".join(self.names[j] for j in self.removed))
        if self.method == "qr" and self.dependent:
            lines.append("regrouped: " + ", ".join(self.names[j] for j in self.dependent))
        lines.extend("  " + c for c in self.combinations(digits))
        return "\n".join(lines)


def _prepare(Gamma, names, null, exclude, null_rtol, scale_columns):
    G = _matrix("Gamma", Gamma)
    n = G.shape[1]
    names = _names(names, n)
    null_idx = tuple(int(j) for j in (null_columns(G, rtol=null_rtol) if null is None else null))
    excl = tuple(int(j) for j in (exclude or ()))
    for j in null_idx + excl:
        if not 0 <= j < n:
            raise CamberError(f"column index {j} out of range for {n} parameters")
    dropped = set(null_idx) | set(excl)
    cols = np.array([j for j in range(n) if j not in dropped], dtype=int)
    if cols.size == 0:
        raise CamberError("Gamma: every column is null or removed; nothing to identify")
    Gc = G[:, cols]
    d = np.linalg.norm(Gc, axis=0) if scale_columns else np.ones(cols.size)
    d[d == 0.0] = 1.0
    return G, names, null_idx, tuple(j for j in excl if j not in null_idx), cols, Gc / d, d


def svd_base(Gamma, names: Sequence[str] | None = None, *, rtol: float | None = None,
             null: Sequence[int] | None = None, exclude: Sequence[int] | None = None,
             null_rtol: float = 1e-12, scale_columns: bool = False) -> BaseParameters:
    """Numerical base parameters by singular value decomposition (section 2.6, item 2).

    After dropping the null (and ``exclude``-d) columns, Gamma = U Sigma V^T; the rank is
    r = #{sigma_j > tol}, tol = max(rows, cols) eps sigma_1 or ``rtol`` sigma_1, and the base
    parameters are phi_b = V_1^T phi (V_1: the first r right singular vectors), with
    Gamma_b = Gamma V_1 = U_1 Sigma_1 and cond(Gamma_b) = sigma_1 / sigma_r.  For a tall Gamma
    the SVD is taken of R in Gamma = Q R (same Sigma and V, much cheaper).

    Parameters
    ----------
    Gamma : array_like, shape (M, n)
        Stacked regressor (units of y per unit of each parameter).
    names : sequence of str, optional
        Parameter names (default ``phi0 ...``).
    rtol : float, optional
        Relative singular-value threshold (default: machine rank).
    null : sequence of int, optional
        Structurally null columns (default: found by :func:`null_columns` with ``null_rtol``).
    exclude : sequence of int, optional
        Further columns left out (e.g. removed by contribution elimination).
    null_rtol : float
        Relative column-norm threshold for null columns.
    scale_columns : bool
        Scale the columns to unit norm first (parameters of very different magnitudes, e.g.
        inertias with stiffnesses); then phi_b = V_1^T D phi with D the column norms.

    Returns
    -------
    BaseParameters
    """
    G, names, null_idx, excl, cols, Gs, d = _prepare(Gamma, names, null, exclude, null_rtol, scale_columns)
    _, s, Vt = np.linalg.svd(_r_factor(Gs), full_matrices=False)
    r, tol = numerical_rank(s, Gs.shape, rtol)
    if r == 0:
        raise CamberError("Gamma: numerical rank 0; nothing to identify")
    n = G.shape[1]
    V1 = Vt[:r].T                                   # (n_c, r), orthonormal
    P = np.zeros((r, n))
    W = np.zeros((n, r))
    P[:, cols] = V1.T * d                           # phi_b = V_1^T D phi
    W[cols, :] = V1 / d[:, None]                    # Gamma_b = Gamma D^-1 V_1
    return BaseParameters(names=names, method="svd", rank=r, P=P, W=W,
                          base_names=tuple(f"b{i + 1}" for i in range(r)), null=null_idx, removed=excl,
                          independent=tuple(int(j) for j in cols), dependent=(), singular_values=s, tol=tol,
                          rtol=rtol, condition=float(s[0] / s[r - 1]), scaled=scale_columns)


def _householder_pivoted(A: np.ndarray, rank: int, order: str, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """Rank-``rank`` QR with column pivoting of A (Businger-Golub), returning (R[:rank], permutation).

    ``order='pivoted'`` takes the column of largest remaining norm; ``order='given'`` the first
    column, in the given order, whose remaining norm exceeds ``tol``.  The chosen column is moved
    to position k and the others keep their relative order.
    """
    A = np.array(A, dtype=float, copy=True)
    m, n = A.shape
    perm = np.arange(n)
    for k in range(rank):
        rem = np.linalg.norm(A[k:, k:], axis=0)
        if order == "given":
            above = np.flatnonzero(rem > tol)
            j = int(above[0]) if above.size else int(np.argmax(rem))
        else:
            j = int(np.argmax(rem))
        j += k
        if j != k:                                   # move column j to k, keep the order of the rest
            idx = np.r_[np.arange(k), j, np.arange(k, j), np.arange(j + 1, n)]
            A = A[:, idx]
            perm = perm[idx]
        x = A[k:, k]
        alpha = -np.copysign(np.linalg.norm(x), x[0] if x[0] != 0 else 1.0)
        v = x.copy()
        v[0] -= alpha
        vv = v @ v
        if vv > 0.0:
            A[k:, k:] -= np.outer(v, (2.0 / vv) * (v @ A[k:, k:]))
        A[k + 1:, k] = 0.0
    return np.triu(A[:rank]), perm


def qr_base(Gamma, names: Sequence[str] | None = None, *, order: str = "pivoted", rtol: float | None = None,
            null: Sequence[int] | None = None, exclude: Sequence[int] | None = None, null_rtol: float = 1e-12,
            scale_columns: bool = False) -> BaseParameters:
    """Physically meaningful base parameters by QR with column pivoting (section 2.6, item 2).

    The rank r is the SVD rank of :func:`svd_base` (same threshold).  QR with column pivoting,
    Gamma [P_1 P_2] = Q [[R11, R12], [0, ~0]], splits the parameters into r independent ones
    phi_1 (the first r pivots) and dependent ones phi_2, with Gamma_2 = Gamma_1 R11^-1 R12, so

        Gamma phi = Gamma_1 phi_b,  phi_b = phi_1 + R11^-1 R12 phi_2,

    each base parameter being an independent parameter plus the dependent ones regrouped into it.
    For a tall Gamma the pivoted QR is run on R of Gamma = Q R (same pivots and R up to signs).

    Parameters
    ----------
    Gamma : array_like, shape (M, n)
        Stacked regressor.
    names : sequence of str, optional
        Parameter names.
    order : {'pivoted', 'given'}
        ``'pivoted'``: Businger-Golub pivoting (largest remaining column norm first, numerically
        safest); ``'given'``: keep the parameters in the given order and regroup each parameter
        that depends on earlier ones into them (list the parameters you want to keep first:
        Gautier & Khalil's convention regroups a link's mass into the previous link's inertia
        and first moment).
    rtol, null, exclude, null_rtol, scale_columns
        As in :func:`svd_base`.

    Returns
    -------
    BaseParameters
        ``independent`` and ``dependent`` name the two sets; ``combinations()`` prints the groups.
    """
    if order not in ("pivoted", "given"):
        raise CamberError(f"order: expected 'pivoted' or 'given', got {order!r}")
    G, names, null_idx, excl, cols, Gs, d = _prepare(Gamma, names, null, exclude, null_rtol, scale_columns)
    R0 = _r_factor(Gs)
    s = np.linalg.svd(R0, compute_uv=False)
    r, tol = numerical_rank(s, Gs.shape, rtol)
    if r == 0:
        raise CamberError("Gamma: numerical rank 0; nothing to identify")
    R, perm = _householder_pivoted(R0, r, order, tol)
    R11, R12 = R[:, :r], R[:, r:]
    beta_s = np.linalg.solve(R11, R12) if R12.size else np.zeros((r, 0))
    ind_c, dep_c = perm[:r], perm[r:]
    # unscale: Gamma_2 = Gamma_1 beta with beta = D_1^-1 beta_s D_2
    beta = beta_s / d[ind_c][:, None] * d[dep_c][None, :]
    # check that the dependent columns are reproduced (the split is only valid if they are); on
    # R0 D, which has the column geometry of Gamma (Gamma_c = Q R0 D)
    R0u = R0 * d
    if dep_c.size:
        miss = np.linalg.norm(R0u[:, dep_c] - R0u[:, ind_c] @ beta) / max(np.linalg.norm(R0u), 1e-300)
        if miss > max(1e-6, 1e3 * (tol / s[0] if s[0] > 0 else 0.0)):
            warnings.warn(f"qr_base(order={order!r}): the dependent columns are reproduced only to {miss:.2e} "
                          "relative; the rank is ill-defined at this threshold (try rtol or order='pivoted')",
                          CamberWarning, stacklevel=2)
    n = G.shape[1]
    independent = tuple(int(cols[j]) for j in ind_c)
    dependent = tuple(int(cols[j]) for j in dep_c)
    P = np.zeros((r, n))
    W = np.zeros((n, r))
    for i, j in enumerate(independent):
        P[i, j] = 1.0
        W[j, i] = 1.0
    for k, j in enumerate(dependent):
        P[:, j] = beta[:, k]
    condition = np.linalg.svd(R0u[:, ind_c], compute_uv=False)      # = singular values of Gamma_1
    return BaseParameters(names=names, method="qr", rank=r, P=P, W=W,
                          base_names=tuple(names[j] for j in independent), null=null_idx, removed=excl,
                          independent=independent, dependent=dependent, singular_values=s, tol=tol, rtol=rtol,
                          condition=float(condition[0] / condition[-1]), scaled=scale_columns)


def base_rank_over_samples(regressor: Regressor, q_bounds, qd_bound, qdd_bound, *, n_samples: int = 50,
                           n_draws: int = 5, seed=0, rtol: float | None = None,
                           vectorized: bool = True) -> list[int]:
    """Numerical rank of the stacked regressor over independent random sample sets.

    The base-parameter count is a structural property: it must not depend on the samples
    (unless they are degenerate).  Returns the rank of each draw (:func:`numerical_rank` with
    ``rtol``) so that callers can check it is the same every time.

    Parameters
    ----------
    regressor : callable
        See :func:`stack_regressor`.
    q_bounds, qd_bound, qdd_bound
        Sample box, see :func:`random_states`.
    n_samples : int
        Samples per draw.
    n_draws : int
        Number of independent draws.
    seed : int, optional
        Seed of the first draw (draw i uses ``seed + i``).
    rtol : float, optional
        Relative singular-value threshold.
    vectorized : bool
        See :func:`stack_regressor`.

    Returns
    -------
    list of int
    """
    ranks = []
    for i in range(int(n_draws)):
        G, _ = stack_regressor(regressor, *random_states(n_samples, q_bounds, qd_bound, qdd_bound, seed=seed + i),
                               vectorized=vectorized)
        s = np.linalg.svd(_r_factor(G), compute_uv=False)
        ranks.append(numerical_rank(s, G.shape, rtol)[0])
    return ranks


# ------------------------------------------------------------------------------------------------
# method 2: elimination of low-contribution parameters, then SVD
# ------------------------------------------------------------------------------------------------
def _equation_index(M: int, equation_index, n_equations) -> np.ndarray | None:
    if equation_index is not None:
        e = np.asarray(equation_index, dtype=int)
        if e.shape != (M,):
            raise CamberError(f"equation_index: expected {M} entries (one per row), got shape {e.shape}")
        if np.any(e < 0):
            raise CamberError("equation_index: entries must be >= 0")
        return e
    if n_equations is None:
        return None
    n_equations = int(n_equations)
    if n_equations < 1 or M % n_equations:
        raise CamberError(f"n_equations: {M} rows are not a whole number of samples of {n_equations} equations")
    return np.tile(np.arange(n_equations), M // n_equations)


def _row_weights(M: int, weights) -> np.ndarray:
    if weights is None:
        return np.ones(M)
    w = np.asarray(weights, dtype=float)
    if w.shape != (M,) or np.any(w < 0) or not np.all(np.isfinite(w)):
        raise CamberError(f"weights: expected {M} non-negative finite row weights, got shape {w.shape}")
    return w


@dataclass(frozen=True)
class Contributions:
    """Dynamic contributions of the parameters (seed 004, section 2.6, item 3).

    Attributes
    ----------
    names : tuple of str
        Parameter names.
    pooled : ndarray, shape (n,)
        c_j = ||Gamma_:,j phi_j|| / ||y|| over all rows [-].
    per_equation : ndarray, shape (n_eq, n) or None
        c_ej = ||Gamma_(rows of e),j phi_j|| / ||y_e|| for each equation e [-].
    measure : ndarray, shape (n,)
        The ranking measure: max_e c_ej when equations are known (a parameter that matters in
        one equation is kept), else the pooled c_j.
    """

    names: tuple[str, ...]
    pooled: np.ndarray
    per_equation: np.ndarray | None
    measure: np.ndarray

    def table(self) -> str:
        """One line per parameter, smallest ranking measure first."""
        lines = []
        for j in np.argsort(self.measure):
            extra = "" if self.per_equation is None else \
                "  per equation " + " ".join(f"{c:.3e}" for c in self.per_equation[:, j])
            lines.append(f"{self.names[j]:>12s}  measure {self.measure[j]:.3e}  pooled {self.pooled[j]:.3e}{extra}")
        return "\n".join(lines)


def contributions(Gamma, y, phi_ref, names: Sequence[str] | None = None, *, equation_index=None,
                  n_equations: int | None = None, measure: str = "per_equation") -> Contributions:
    """Contribution of each parameter to y along the data (section 2.6, item 3).

    Parameters
    ----------
    Gamma : array_like, shape (M, n)
        Stacked regressor.
    y : array_like, shape (M,)
        Measured (or reference) generalized forces.
    phi_ref : array_like, shape (n,)
        Reference parameter values (e.g. CAD values), units of the parameters.
    names : sequence of str, optional
        Parameter names.
    equation_index : array_like of int, shape (M,), optional
        Equation of each row; or ``n_equations`` for sample-major stacking.
    n_equations : int, optional
        Equations per sample.
    measure : {'per_equation', 'pooled'}
        Ranking measure (see :class:`Contributions`).

    Returns
    -------
    Contributions
    """
    G = _matrix("Gamma", Gamma)
    M, n = G.shape
    names = _names(names, n)
    y = np.asarray(y, dtype=float).ravel()
    phi = np.asarray(phi_ref, dtype=float).ravel()
    if y.shape != (M,):
        raise CamberError(f"y: expected {M} values (one per regressor row), got {y.size}")
    if phi.shape != (n,):
        raise CamberError(f"phi_ref: expected {n} reference values, got {phi.size}")
    ny = np.linalg.norm(y)
    if ny == 0.0:
        raise CamberError("y: is zero; contributions are relative to ||y||")
    cols = G * phi
    pooled = np.linalg.norm(cols, axis=0) / ny
    e = _equation_index(M, equation_index, n_equations)
    per = None
    if e is not None:
        per = np.zeros((int(e.max()) + 1, n))
        for k in range(per.shape[0]):
            rows = e == k
            nk = np.linalg.norm(y[rows])
            per[k] = np.linalg.norm(cols[rows], axis=0) / nk if nk > 0 else 0.0
    if measure not in ("per_equation", "pooled"):
        raise CamberError(f"measure: expected 'per_equation' or 'pooled', got {measure!r}")
    rank_by = per.max(axis=0) if (measure == "per_equation" and per is not None) else pooled
    return Contributions(names=names, pooled=pooled, per_equation=per, measure=rank_by)


def _subset_error(Ra: np.ndarray, columns, shape: tuple[int, int], rtol: float | None) -> float:
    """Relative least-squares residual of the last column of ``Ra`` on ``columns`` (min-norm, rank ``rtol``)."""
    r_y = Ra[:, -1]
    cols = list(columns)
    if not cols:
        return 1.0
    U, s, _ = np.linalg.svd(Ra[:, cols], full_matrices=False)
    r, _ = numerical_rank(s, (shape[0], len(cols)), rtol)
    fit = U[:, :r] @ (U[:, :r].T @ r_y)
    return float(np.linalg.norm(r_y - fit) / np.linalg.norm(r_y))


def prediction_error(Gamma, y, columns, *, weights=None, rtol: float | None = None) -> float:
    """Relative prediction error of a least-squares fit on a subset of columns.

    ||sqrt(w) (y - Gamma_c phi_c)|| / ||sqrt(w) y|| with phi_c the minimum-norm (rank ``rtol``)
    least-squares solution on ``columns`` (rank-deficient subsets are allowed).  Computed on R of
    [W^1/2 Gamma, W^1/2 y] = Q R, which gives the same residual norm for any column subset.

    Parameters
    ----------
    Gamma : array_like, shape (M, n)
    y : array_like, shape (M,)
    columns : sequence of int
    weights : array_like, shape (M,), optional
        Row weights (1 / sigma^2).
    rtol : float, optional
        Relative singular-value threshold for the pseudo-inverse (default machine rank).

    Returns
    -------
    float
    """
    G = _matrix("Gamma", Gamma)
    y = np.asarray(y, dtype=float).ravel()
    if y.shape != (G.shape[0],):
        raise CamberError(f"y: expected {G.shape[0]} values (one per regressor row), got {y.size}")
    sw = np.sqrt(_row_weights(G.shape[0], weights))
    if not np.any(sw * y):
        raise CamberError("y: is zero (after weighting); the prediction error is relative to ||y||")
    Ra = _augmented_r(G * sw[:, None], sw * y)
    return _subset_error(Ra, columns, G.shape, rtol)


@dataclass(frozen=True)
class Elimination:
    """Result of :func:`eliminate_low_contribution` (method 2 of seed 004).

    Attributes
    ----------
    removed : tuple of str
        Parameters removed, in the order removed.
    removed_indices : tuple of int
        Their column indices.
    kept : tuple of int
        Columns left (neither null nor removed).
    contributions : Contributions
        The contributions used to rank the parameters.
    steps : list of (str, float, bool)
        Each removal tried: parameter, relative prediction error after removing it, accepted.
    error_full : float
        Relative prediction error ||y - Gamma phi_hat|| / ||y|| with all non-null parameters.
    threshold : float
        Acceptance threshold on the relative prediction error.
    error : float
        Relative prediction error of the final reduced model.
    base : BaseParameters
        SVD base parameters of the reduced regressor (removed columns excluded).
    """

    removed: tuple[str, ...]
    removed_indices: tuple[int, ...]
    kept: tuple[int, ...]
    contributions: Contributions
    steps: list
    error_full: float
    threshold: float
    error: float
    base: BaseParameters

    def describe(self) -> str:
        """Readable summary: measure, threshold, each step and the resulting base set."""
        lines = [f"contribution elimination: measure c_j = ||Gamma_:,j phi_j|| / ||y|| (ranking: "
                 f"{'max over equations' if self.contributions.per_equation is not None else 'pooled'}); accept a "
                 f"removal while ||y - Gamma_red phi_red|| / ||y|| <= {self.threshold:.4g} "
                 f"(full model {self.error_full:.4g})"]
        for name, err, ok in self.steps:
            lines.append(f"  remove {name}: error {err:.4g} -> {'accepted' if ok else 'rejected, stop'}")
        lines.append(self.base.describe())
        return "\n".join(lines)


def eliminate_low_contribution(Gamma, y, phi_ref, names: Sequence[str] | None = None, *, equation_index=None,
                               n_equations: int | None = None, threshold: float | None = None,
                               margin: float = 0.01, measure: str = "per_equation", weights=None,
                               rtol: float | None = None, null: Sequence[int] | None = None,
                               null_rtol: float = 1e-12, scale_columns: bool = False,
                               max_removed: int | None = None) -> Elimination:
    """Method 2 of seed 004: eliminate low-contribution parameters, then SVD (section 2.6, item 3).

    1. Contributions c_j = ||Gamma_:,j phi_ref_j|| / ||y|| (pooled and per equation, see
       :func:`contributions`) rank the non-null parameters.
    2. The smallest-ranked parameter is removed and the rest re-identified (minimum-norm least
       squares); the removal is accepted while the relative prediction error
       e = ||sqrt(w)(y - Gamma_red phi_red)|| / ||sqrt(w) y|| stays at or below ``threshold``.
       Elimination stops at the first rejected removal.
    3. :func:`svd_base` on the remaining columns.

    Parameters
    ----------
    Gamma : array_like, shape (M, n)
        Stacked regressor.
    y : array_like, shape (M,)
        Measured generalized forces (units of the equations).
    phi_ref : array_like, shape (n,)
        Reference parameters (e.g. CAD values) for the contributions.
    names : sequence of str, optional
        Parameter names.
    equation_index, n_equations
        Equation of each row (see :func:`contributions`).
    threshold : float, optional
        Acceptance threshold on e [-]; default the full model's error plus ``margin``.
    margin : float
        Allowed increase of e over the full model when ``threshold`` is None [-] (default 0.01,
        one percentage point).
    measure : {'per_equation', 'pooled'}
        Ranking measure.
    weights : array_like, shape (M,), optional
        Row weights (1 / sigma^2) for the prediction error.
    rtol : float, optional
        Relative singular-value threshold (pseudo-inverse and final SVD).
    null, null_rtol
        Structurally null columns (default found by :func:`null_columns`).
    scale_columns : bool
        Passed to :func:`svd_base`.
    max_removed : int, optional
        Upper bound on the number of removals.

    Returns
    -------
    Elimination
    """
    G = _matrix("Gamma", Gamma)
    M, n = G.shape
    names = _names(names, n)
    contrib = contributions(G, y, phi_ref, names, equation_index=equation_index, n_equations=n_equations,
                            measure=measure)
    null_idx = tuple(int(j) for j in (null_columns(G, rtol=null_rtol) if null is None else null))
    kept = [j for j in range(n) if j not in null_idx]
    sw = np.sqrt(_row_weights(M, weights))
    y = np.asarray(y, dtype=float).ravel()
    if not np.any(sw * y):
        raise CamberError("y: is zero (after weighting); the prediction error is relative to ||y||")
    Ra = _augmented_r(G * sw[:, None], sw * y)          # all subset fits on n + 1 rows
    e_full = _subset_error(Ra, kept, G.shape, rtol)
    thr = e_full + float(margin) if threshold is None else float(threshold)
    if thr <= 0:
        raise CamberError(f"threshold: must be > 0, got {thr}")
    steps, removed = [], []
    error = e_full
    limit = len(kept) - 1 if max_removed is None else min(int(max_removed), len(kept) - 1)
    for j in sorted(kept, key=lambda j: contrib.measure[j]):
        if len(removed) >= limit:
            break
        trial = [k for k in kept if k != j]
        e = _subset_error(Ra, trial, G.shape, rtol)
        ok = e <= thr
        steps.append((names[j], e, ok))
        if not ok:
            break
        kept, error = trial, e
        removed.append(j)
    base = svd_base(G, names, rtol=rtol, null=null_idx, exclude=removed, scale_columns=scale_columns)
    return Elimination(removed=tuple(names[j] for j in removed), removed_indices=tuple(removed), kept=tuple(kept),
                       contributions=contrib, steps=steps, error_full=e_full, threshold=thr, error=error, base=base)
