"""Fit tyre model coefficients to measured data.

``fit_tyre(data, model='mf61', mode='all', start=values)`` runs the Magic Formula stages of
:mod:`.stages` in MF-Tool order (each from the previous result), or fits a classic model's
coefficients to the channels it defines.  For each stage it

1. selects the points (pure longitudinal, pure lateral, combined or all) with the channel measured;
2. keeps only the coefficients the data determine: a column-pivoted Gram-Schmidt pass over the
   scaled Jacobian at the start drops coefficients whose column is zero (e.g. pressure terms with
   one pressure) or dependent on the others (e.g. load terms with one load);
3. solves the weighted least-squares problem, by Levenberg-Marquardt on exact Jacobians
   (``solver='lm'``, the default, NumPy throughout) or by IPOPT through CasADi with bounds
   (``solver='ipopt'``, Gauss-Newton Hessian by default, data passed as NLP parameters);
4. reports RMSE per channel and per load/camber group, iterations, status and approximate 95 %
   confidence intervals.

Units: SI; data and model in ISO-W.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import Callable, Mapping

import casadi as ca
import numpy as np

from camber.symbolic.errors import CamberError, one_of
from camber.symbolic.tyres import magic_formula
from camber.symbolic.tyres.base import TyreModel

from .data import TyreData
from .least_squares import IterationPrinter, levenberg_marquardt
from .residuals import ModelResidual, fit_cache_key, in_cache, value_pattern
from .result import FitResult, StageResult, confidence_intervals, confidence_intervals_gram, group_errors
from .stages import BOUNDS, Stage, stages_for

__all__ = ["fit_tyre", "FIXED_QUANTITIES", "determined_coefficients", "solve_least_squares", "huber_scale",
           "iteration_printer"]

#: quantities a fit never changes; give them explicitly (``fixed=``) or through the start values
FIXED_QUANTITIES = ("FNOMIN", "UNLOADED_RADIUS", "LONGVL", "NOMPRES")
MF_VERSIONS = ("mf52", "mf61", "mf62")
#: values the Magic Formula builder reads while building (beyond zero/non-zero decisions, which
#: the value pattern covers): MF 5.2's contact patch with Q_A1 = Q_A2 = 0 bakes in numbers from these
BUILD_TIME_VALUES = {"mf52": ("UNLOADED_RADIUS", "VERTICAL_STIFFNESS", "FNOMIN")}


def determined_coefficients(J: np.ndarray, names: list[str], tol: float = 1e-7) -> list[str]:
    """Names of the numerically independent columns of J.

    A column-pivoted Cholesky factorisation of the Gram matrix of the unit-scaled columns (the
    same selection as column-pivoted Gram-Schmidt on J, at the cost of an n x n problem): the
    column with the largest remaining squared norm is taken while that norm exceeds ``tol``.
    """
    return determined_from_gram(J.T @ J, names, tol)


def determined_from_gram(G0: np.ndarray, names: list[str], tol: float = 1e-7) -> list[str]:
    """:func:`determined_coefficients` from the Gram matrix J^T J (n, n) of the Jacobian."""
    G0 = np.asarray(G0, float)
    norms = np.sqrt(np.maximum(np.diag(G0), 0.0))
    live = [i for i in range(G0.shape[0]) if norms[i] > 1e-12 * max(1.0, float(norms.max()))]
    if not live:
        return []
    G = G0[np.ix_(live, live)] / np.outer(norms[live], norms[live])
    n = len(live)
    d = np.diag(G).copy()
    L = np.zeros((n, n))
    keep: list[int] = []
    for k in range(n):
        rest = [i for i in range(n) if i not in keep]
        j = max(rest, key=lambda i: d[i])
        if d[j] < tol:
            break
        L[j, k] = np.sqrt(d[j])
        for i in rest:
            if i != j:
                L[i, k] = (G[i, j] - L[i, :k] @ L[j, :k]) / L[j, k]
                d[i] -= L[i, k] ** 2
        keep.append(j)
        d[j] = -np.inf
    return [names[live[i]] for i in sorted(keep)]


def _structure_key(model: str, pure_only: bool, values: Mapping[str, float]) -> tuple:
    """What the symbolic model and its generated residual code depend on, for the cache key: the
    version, the set of keys given, the :func:`value_pattern` of each value (zero, one, sign) and the
    few values read while the model is built (:data:`BUILD_TIME_VALUES`).  Coefficient values
    themselves are inputs of the generated code, so another start file with the same keys and
    pattern reuses it without SymPy."""
    read = [k for k in BUILD_TIME_VALUES.get(model, ()) if k in values]
    if "NOMPRES" not in values and "INFLPRES" in values:   # NOMPRES defaults to INFLPRES's value
        read.append("INFLPRES")
    return ("magic_formula", model, pure_only, sorted((k, value_pattern(v)) for k, v in values.items()),
            sorted((k, float(values[k])) for k in set(read)))


def _residual_key(model_key: str | None, output: str, values: Mapping[str, float], free) -> str | None:
    """Cache key of a stage's generated residual: the model's structure key, the output and the
    :func:`value_pattern` of every coefficient not in ``free`` (their values are inputs)."""
    if model_key is None:
        return None
    return fit_cache_key(model_key, output, sorted((k, value_pattern(v)) for k, v in values.items() if k not in free))


def _cached_parameters(key: str, build, values: Mapping[str, float]) -> dict:
    """{coefficient: value} of the symbolic model, from the fit cache (or by building the model):
    the given ``values`` for the keys they hold, the model's defaults for the others."""
    import json
    import os
    import tempfile

    from camber.codegen.cache import cache_dir

    path = cache_dir() / "residual" / f"model-{key[:32]}.json"
    if path.exists():
        try:
            stored = json.loads(path.read_text())
            given = {k.upper(): v for k, v in values.items() if isinstance(v, (int, float))}
            return {k: float(given[k]) if k in given else float(v) for k, v in stored.items()}
        except (ValueError, OSError, TypeError, AttributeError):
            pass
    m = build()
    params = {k: m.parameters[k].value for k in m.parameters}
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        json.dump(params, fh)
    os.replace(tmp, path)
    return params


#: held coefficients: a residual generated for the fitted ones only (True; measured on 5*10^4 points
#: with 5 of 22 held, 10-15 % faster than the candidates' residual with the held columns dropped),
#: used when it is cached or derivable without SymPy; otherwise, and always with False, the
#: candidates' residual with the held ones at their start values (a start file that holds other
#: coefficients than the one that filled the cache then still skips SymPy)
SUBSET_RESIDUAL = True


class _Columns:
    """``res`` with only the coefficients ``idx`` free, the others at ``theta0``."""

    def __init__(self, res: ModelResidual, theta0: np.ndarray, idx: np.ndarray):
        self.res, self.theta0, self.idx = res, np.asarray(theta0, float), np.asarray(idx, int)
        self.model = res.model

    def _full(self, x: np.ndarray) -> np.ndarray:
        th = self.theta0.copy()
        th[self.idx] = x
        return th

    def evaluate(self, U: np.ndarray, x: np.ndarray, jacobian: bool = True):
        out = self.res.evaluate(U, self._full(x), jacobian)
        return (out[0], out[1][:, self.idx]) if jacobian else out

    def normal(self, U: np.ndarray, x: np.ndarray, r: np.ndarray, rw: np.ndarray | None = None):
        A, g = self.res.normal(U, self._full(x), r, rw)
        return A[np.ix_(self.idx, self.idx)], g[self.idx]


class _NumpyCallback(ca.Callback):
    """A CasADi Function evaluated by a Python (NumPy) function of dense column vectors."""

    def __init__(self, name: str, fn: Callable, inputs: list, outputs: list, gradient: Callable | None = None):
        ca.Callback.__init__(self)
        self._fn = fn
        self._inputs = inputs        # [(name, size)]
        self._outputs = outputs      # [(name, Sparsity)]
        self._gradient = gradient    # x, p -> [(1, n) row]: the Jacobian of a scalar output (x, p)
        self._jac = None
        self.construct(name, {})

    def has_jacobian(self):
        return self._gradient is not None

    def get_jacobian(self, name, inames, onames, opts):
        n, n_p = self._inputs[0][1], self._inputs[1][1]
        self._jac = _NumpyCallback(name, lambda x, p, f: self._gradient(x, p) + [ca.DM(1, n_p)],
                                   [(inames[0], n), (inames[1], n_p), (inames[2], 1)],
                                   [(onames[0], ca.Sparsity.dense(1, n)), (onames[1], ca.Sparsity.dense(1, n_p))])
        return self._jac

    def get_n_in(self):
        return len(self._inputs)

    def get_n_out(self):
        return len(self._outputs)

    def get_name_in(self, i):
        return self._inputs[i][0]

    def get_name_out(self, i):
        return self._outputs[i][0]

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self._inputs[i][1], 1)

    def get_sparsity_out(self, i):
        return self._outputs[i][1]

    def eval(self, arg):
        return self._fn(*[np.array(a, float).ravel() for a in arg])


class _GaussNewtonNLP:
    """0.5 sum rho(w r(x)) for IPOPT: value, gradient and Gauss-Newton Hessian from the NumPy
    residual and Jacobian (the same ones LM uses), evaluated at most once per point.

    Variables are scaled, x = scale * z.  rho is the square (loss 'linear') or Huber's function
    with threshold ``delta`` in units of w r: rho(s) = s^2/2 for |s| <= delta, delta |s| - delta^2/2
    beyond; its Gauss-Newton Hessian is J^T diag(w^2 [|s| <= delta]) J.  With ``normal(x, r, rw)``
    (weighted J^T J and J^T r without J, see :func:`levenberg_marquardt`) the N x n Jacobian is
    never formed.
    """

    def __init__(self, evaluate, residual, w, scale, delta=None, progress=None, normal=None):
        self.evaluate, self.residual, self.w, self.scale = evaluate, residual, w, scale
        self.delta, self.progress, self.normal = delta, progress, normal
        self._x = self._xr = self._xn = None
        self.evaluations = self.jacobian_evaluations = self.iterations = 0
        self._last_x = None

    def _rj(self, z):
        x = z * self.scale
        if self._x is None or not np.array_equal(x, self._x):
            self._r, self._J = self.evaluate(x)
            self._x = x
            self.jacobian_evaluations += 1
            self.evaluations += 1
        return self._r, self._J

    def _normal_at(self, z):
        """(r, A, g) at z: A the Gauss-Newton Hessian, g the gradient, both in x."""
        x = z * self.scale
        if self._xn is None or not np.array_equal(x, self._xn):
            r = self._r_only(z)
            s = self.w * r
            if self.delta is None:
                A, g = self.normal(x, r, self.w)
                self.jacobian_evaluations += 1
            else:
                inside = np.abs(s) <= self.delta
                A, _ = self.normal(x, r, self.w * inside)
                psi = np.clip(s, -self.delta, self.delta)    # J^T (w psi) = (w J)^T (w (psi / w))
                _, g = self.normal(x, np.divide(psi, self.w, out=np.zeros_like(psi), where=self.w != 0), self.w)
                self.jacobian_evaluations += 2
            self._n = (r, A, g)
            self._xn = x
        return self._n

    def _r_only(self, z):
        x = z * self.scale
        if self._x is not None and np.array_equal(x, self._x):
            return self._r
        if self._xr is None or not np.array_equal(x, self._xr):
            self._rr = self.residual(x)
            self._xr = x
            self.evaluations += 1
        return self._rr

    def _rho(self, s):
        if self.delta is None:
            return 0.5 * float(s @ s)
        a = np.abs(s)
        d = self.delta
        return float(np.sum(np.where(a <= d, 0.5 * s * s, d * a - 0.5 * d * d)))

    def cost(self, z):
        return self._rho(self.w * self._r_only(z))

    def f(self, z, p):
        return [ca.DM(self.cost(z))]

    def grad_f(self, z, p):
        if self.normal is not None:
            r, _, g = self._normal_at(z)
            return [ca.DM(self._rho(self.w * r)), ca.DM(g * self.scale)]
        r, J = self._rj(z)
        s = self.w * r
        psi = s if self.delta is None else np.clip(s, -self.delta, self.delta)
        g = (J.T @ (self.w * psi)) * self.scale
        return [ca.DM(self._rho(s)), ca.DM(g)]

    def hess(self, z, p, lam_f, lam_g):
        if self.normal is not None:
            r, A, _ = self._normal_at(z)
            s = self.w * r
            H = float(lam_f[0]) * (A * np.outer(self.scale, self.scale))
        else:
            r, J = self._rj(z)
            s = self.w * r
            h = self.w ** 2 if self.delta is None else self.w ** 2 * (np.abs(s) <= self.delta)
            Js = J * self.scale
            H = float(lam_f[0]) * (Js.T @ (Js * h[:, None]))
        self.iterations += 1
        if self.progress is not None:
            x = z * self.scale
            step = 0.0 if self._last_x is None else float(np.max(np.abs(x - self._last_x) / (np.abs(x) + 1e-8)))
            self.progress(self.iterations, self._rho(s), step, None)
            self._last_x = x.copy()
        sp_ = ca.Sparsity.upper(len(z))
        rows, cols = sp_.get_triplet()
        return [ca.DM(sp_, H[np.array(rows, int), np.array(cols, int)])]


def _ipopt_numpy(evaluate, residual, w, x0, lo, hi, max_iter: int, delta=None, progress=None, normal=None):
    """IPOPT through callbacks on the NumPy residual/Jacobian (Gauss-Newton Hessian)."""
    n = len(x0)
    scale = np.where(np.abs(x0) > 1e-8, np.abs(x0), 1.0)
    prob = _GaussNewtonNLP(evaluate, residual, w, scale, delta, progress, normal)
    dense = ca.Sparsity.dense
    f_cb = _NumpyCallback("fit_f", prob.f, [("x", n), ("p", 0)], [("f", dense(1, 1))],
                          gradient=lambda x, p: [prob.grad_f(x, p)[1].T])
    g_cb = _NumpyCallback("fit_grad_f", prob.grad_f, [("x", n), ("p", 0)],
                          [("f", dense(1, 1)), ("grad_f_x", dense(n, 1))])
    h_cb = _NumpyCallback("fit_hess", prob.hess, [("x", n), ("p", 0), ("lam_f", 1), ("lam_g", 0)],
                          [("triu_hess_gamma_x_x", ca.Sparsity.upper(n))])
    z = ca.MX.sym("z", n)
    p = ca.MX.sym("p", 0)
    nlp = {"x": z, "p": p, "f": f_cb(z, p)}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.max_iter": max_iter, "ipopt.tol": 1e-10,
            "grad_f": g_cb, "hess_lag": h_cb}
    solver = ca.nlpsol("fit", "ipopt", nlp, opts)
    sol = solver(x0=x0 / scale, lbx=lo / scale, ubx=hi / scale)
    stats = solver.stats()
    x = np.array(sol["x"]).ravel() * scale
    return (x, int(stats.get("iter_count", 0)), stats.get("return_status", ""), bool(stats.get("success", False)),
            prob.evaluations, prob.jacobian_evaluations)


def _ipopt_exact(res: ModelResidual, U: np.ndarray, y: np.ndarray, w: np.ndarray, x0, lo, hi, max_iter: int):
    """IPOPT with CasADi's exact Hessian of 0.5 sum (w r)^2 on the mapped residual (data as
    parameters); slow (second derivatives in CasADi's virtual machine), kept for comparison."""
    n, N = len(x0), U.shape[1]
    scale = np.where(np.abs(x0) > 1e-8, np.abs(x0), 1.0)
    z = ca.MX.sym("z", n)
    P = ca.MX.sym("data", 9, N)   # 7 inputs, y, w
    theta = z * ca.DM(scale)
    f_map = res.function.map(N, "thread", 2)
    yhat, _ = f_map(P[:7, :], theta)
    r = (yhat - P[7, :]) * P[8, :]
    nlp = {"x": z, "p": ca.vec(P), "f": 0.5 * ca.sumsqr(r)}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.max_iter": max_iter, "ipopt.tol": 1e-10}
    solver = ca.nlpsol("fit", "ipopt", nlp, opts)
    data = np.vstack([U, y, w])
    sol = solver(x0=x0 / scale, p=data.ravel(order="F"), lbx=lo / scale, ubx=hi / scale)
    stats = solver.stats()
    x = np.array(sol["x"]).ravel() * scale
    its = int(stats.get("iter_count", 0))
    return x, its, stats.get("return_status", ""), bool(stats.get("success", False)), its + 1, its + 1


def huber_scale(r: np.ndarray) -> float:
    """Huber threshold 1.345 x the robust scale (median absolute deviation / 0.6745) of ``r``."""
    mad = float(np.median(np.abs(r - np.median(r)))) / 0.6745
    return 1.345 * max(mad, 1e-12)


@dataclass
class _Solved:
    x: np.ndarray
    iterations: int
    evaluations: int
    jacobian_evaluations: int
    status: str
    success: bool
    residual: np.ndarray
    jacobian: np.ndarray
    gram: np.ndarray | None


def solve_least_squares(evaluate: Callable, residual: Callable, x0, lo, hi, w, loss: str = "linear",
                        solver: str = "lm", max_iter: int = 200, initial: tuple | None = None,
                        progress: Callable | None = None, hessian: str = "gauss-newton",
                        exact: Callable | None = None, normal: Callable | None = None) -> _Solved:
    """Minimise 0.5 sum rho(w r) over the box [lo, hi] by LM or IPOPT.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(x) -> (r, J)``: residual (N,) and Jacobian (N, n) (unweighted).
    residual : callable
        ``residual(x) -> r`` (no Jacobian; trial points).
    x0, lo, hi : numpy.ndarray
        Start and bounds (n,).
    w : numpy.ndarray
        Weights (N,).
    loss : {'linear', 'huber'}
        Huber with IPOPT: a least-squares solve first, then the Huber problem from there with
        the threshold fixed at 1.345 x the robust scale of its weighted residuals (LM re-estimates
        the threshold at every evaluation).
    solver : {'lm', 'ipopt'}
    progress : callable, optional
        ``progress(iteration, cost, step, lambda)`` per iteration.
    hessian : {'gauss-newton', 'exact'}
        IPOPT only; 'exact' calls ``exact(x0, lo, hi, max_iter)`` (CasADi's exact Hessian).
    normal : callable, optional
        ``normal(x, r, rw) -> (A, g)``, the weighted normal equations without the N x n Jacobian
        (see :func:`levenberg_marquardt`), for LM and IPOPT's Gauss-Newton Hessian; LM's returned
        ``jacobian`` is then None.

    Returns
    -------
    _Solved
        ``x``, iterations, residual and Jacobian evaluations, status, success, the residual and
        Jacobian at ``x`` and (LM, least squares) the Gram matrix (w J)^T (w J) there.

    Raises
    ------
    CamberError
        ``hessian='exact'`` with ``loss='huber'``.
    """
    if solver == "lm":
        out = levenberg_marquardt(evaluate, x0, lo, hi, weights=w, loss=loss, max_iter=max_iter, initial=initial,
                                  residual=residual, progress=progress, normal=normal)
        gram = out.gram if loss == "linear" else None
        return _Solved(out.x, out.iterations, out.evaluations, out.jacobian_evaluations, out.status, out.success,
                       out.residual, out.jacobian, gram)
    if hessian == "exact":
        if loss != "linear":
            raise CamberError("fit: solver='ipopt' with hessian='exact' fits least squares only; use "
                              "hessian='gauss-newton' (the default) for loss='huber'")
        x, its, status, ok, evals, jevals = exact(x0, lo, hi, max_iter)
    else:
        x, its, status, ok, evals, jevals = _ipopt_numpy(evaluate, residual, w, x0, lo, hi, max_iter,
                                                         progress=progress, normal=normal)
        if loss == "huber":
            delta = huber_scale(w * residual(np.clip(x, lo, hi)))
            x, its2, status, ok, evals2, jevals2 = _ipopt_numpy(evaluate, residual, w, np.clip(x, lo, hi), lo, hi,
                                                                max_iter, delta=delta, progress=progress, normal=normal)
            its, evals, jevals = its + its2, evals + evals2 + 1, jevals + jevals2
            status = f"{status} (Huber, delta {delta:.4g} in units of w r)"
    x = np.clip(x, lo, hi)   # IPOPT relaxes bounds by ~1e-8
    r, J = evaluate(x)
    return _Solved(x, its, evals + 1, jevals + 1, status, ok, r, J, None)


def iteration_printer(label: str, progress: Callable[[str], None] | None, verbose: bool, after: float = 2.0,
                      interval: float = 0.25, started: float | None = None) -> IterationPrinter | None:
    """The per-iteration progress of a stage (None when not ``verbose``): lines to ``progress``,
    or to stderr as ``[camber] <label> iteration ...``."""
    if not verbose:
        return None
    emit = progress if progress is not None else (lambda line: print(f"[camber] {line}", file=sys.stderr, flush=True))
    return IterationPrinter(emit, label, after, interval, started)


def fit_tyre(data: TyreData, model: str | TyreModel = "mf61", mode: str | tuple = "all",
             start: Mapping[str, float] | None = None, fixed: Mapping[str, float] | None = None,
             hold: tuple = (), bounds: Mapping[str, tuple] | None = None,
             weights: Mapping[str, float | np.ndarray] | None = None, loss: str = "linear",
             solver: str = "lm", hessian: str = "gauss-newton", max_iter: int = 200,
             progress: Callable[[str], None] | None = None, verbose: bool = True,
             progress_after: float = 2.0, progress_interval: float = 0.25) -> FitResult:
    """Fit coefficients to data.

    Parameters
    ----------
    data : TyreData
        Measured data (SI, ISO-W).
    model : {'mf52', 'mf61', 'mf62'} or TyreModel
        A Magic Formula version (its stages and coefficient groups are used), or any symbolic tyre
        model (e.g. a classic one), whose standard outputs are fitted to the channels measured.
    mode : str or tuple
        Magic Formula: 'fx0', 'fy0', 'mz0', 'combined', 'mx', 'my', 'all', or a tuple of stage names.
        Ignored for other models.
    start : mapping
        Start values of every coefficient (SI), e.g. ``read_tir(path).values_si()``; required for
        the Magic Formula.
    fixed : mapping, optional
        Values of the fixed quantities (FNOMIN [N], UNLOADED_RADIUS [m], LONGVL [m/s], NOMPRES [Pa]),
        overriding ``start``; they are never fitted.
    hold : tuple of str
        Further coefficients to keep at their start values.
    bounds : mapping, optional
        ``{name: (lower, upper)}``; defaults bound the shape factors C to [0.05, 3].
    weights : mapping, optional
        ``{channel: weight or per-point array}`` multiplying that channel's residuals.
    loss : {'linear', 'huber'}
    solver : {'lm', 'ipopt'}
        Levenberg-Marquardt (NumPy) or IPOPT; both evaluate the same NumPy residual and exact
        Jacobian, IPOPT through callbacks with the Gauss-Newton Hessian.  ``loss='huber'`` with
        IPOPT: a least-squares solve, then the Huber problem with the threshold fixed at 1.345 x
        the robust scale of those residuals.
    hessian : {'gauss-newton', 'exact'}
        IPOPT only; 'exact' builds CasADi's exact Hessian on the mapped residual (much slower;
        least squares only).
    max_iter : int
    progress : callable, optional
        Called with one line per stage (and the iteration lines, if ``verbose``).
    verbose : bool
        Show per-iteration progress (iteration, cost, relative step, LM damping lambda) of a
        stage once it has run for ``progress_after`` seconds [s], at most one line per
        ``progress_interval`` seconds [s]; to ``progress`` if given, else to stderr.
        ``False``: no iteration lines.
    progress_after : float
        Seconds [s] a stage runs before its iteration lines start (default 2).
    progress_interval : float
        Minimum seconds [s] between two iteration lines (default 0.25).

    Returns
    -------
    FitResult
    """
    t_all = time.perf_counter()
    if solver not in ("lm", "ipopt"):
        raise one_of("solver", solver, ("lm", "ipopt"))
    if loss not in ("linear", "huber"):
        raise one_of("loss", loss, ("linear", "huber"))
    if hessian not in ("gauss-newton", "exact"):
        raise one_of("hessian", hessian, ("gauss-newton", "exact"))
    if len(data) == 0:
        raise CamberError(f"{data.source or 'tyre data'}: no data points")
    values = dict(start or {})
    values.update(fixed or {})
    notes = list(data.notes)
    if isinstance(model, str):
        if model not in MF_VERSIONS:
            raise one_of("model", model, MF_VERSIONS, context="fit_tyre (classic models: pass the TyreModel)")
        if not start:
            raise CamberError("fit_tyre: a Magic Formula fit needs start values (a .tir file or the defaults)")
        missing = [k for k in FIXED_QUANTITIES if k not in values and not (k == "NOMPRES" and model == "mf52")]
        if missing:
            raise CamberError(f"fit_tyre: fixed quantit{'ies' if len(missing) > 1 else 'y'} {', '.join(missing)} "
                              "missing: give them in fixed= or in the start file")
        stages = stages_for(mode)
        pure_only = all(s.output in ("Fx0", "Fy0") for s in stages)   # then the pure-slip model suffices
        model_key = fit_cache_key(*_structure_key(model, pure_only, values))
        built: dict = {}

        def build_model():
            if "model" not in built:
                built["model"] = magic_formula(values_start, model, combined=not pure_only, name=model, where="fit",
                                               forces_only=pure_only)
            return built["model"]

        values_start = dict(values)
        coefficient_defaults = _cached_parameters(model_key, build_model, values_start)
        values = {**coefficient_defaults, **values}
        tyre_model = build_model
        name = model
    elif isinstance(model, TyreModel):
        tyre_model = model
        model_key = None
        coefficient_defaults = {k: model.parameters[k].value for k in model.parameters}
        values = {**{k: model.parameters[k].value for k in model.parameters}, **values}
        stages = [Stage(f"{c.lower()}", c, c, "all", tuple(model.parameter_names))
                  for c in ("Fx", "Fy", "Mz", "Mx", "My") if c in model.outputs and c in data.outputs]
        if not stages:
            raise CamberError(f"fit_tyre: data have channels {', '.join(data.outputs) or 'none'}; model "
                              f"'{model.name}' defines {', '.join(k for k in model.outputs if k in ('Fx', 'Fy', 'Mz', 'Mx', 'My'))}")
        name = model.name
    else:
        raise CamberError(f"fit_tyre: model must be a version name or a TyreModel, got {type(model).__name__}")
    vx0 = values.get("LONGVL", 10.0)
    p0 = values.get("NOMPRES", 0.0) or 0.0
    bounds = {**BOUNDS, **(bounds or {})}
    held_always = set(FIXED_QUANTITIES) | set(hold) | set(fixed or {})
    fz_step = 0.05 * values.get("FNOMIN", float(np.median(data.inputs["Fz"])))
    results = []
    for stage in stages:
        t0 = time.perf_counter()
        if stage.channel not in data.outputs:
            notes.append(f"stage {stage.name} skipped: no {stage.channel} measured")
            continue
        y_all = data.outputs[stage.channel]
        mask = stage.select(data.inputs) & np.isfinite(y_all)
        sub = data.select(mask)
        candidates = [k for k in stage.coefficients if k in coefficient_defaults and k not in held_always]
        if len(sub) < max(2 * len(candidates), 8) and len(sub) < 8:
            what = {"pure_x": "pure longitudinal", "pure_y": "pure lateral", "with_alpha": "combined-slip (alpha != 0)",
                    "with_kappa": "combined-slip (kappa != 0)", "all": ""}[stage.points]
            notes.append(f"stage {stage.name} skipped: only {len(sub)} {what} points with {stage.channel}")
            continue
        if not candidates:
            notes.append(f"stage {stage.name} skipped: no free coefficients")
            continue
        U = sub.input_matrix(vx0, p0)
        y = sub.outputs[stage.channel]
        wch = (weights or {}).get(stage.channel, 1.0)
        w = np.broadcast_to(np.asarray(wch, float), (len(data),))[mask] if np.ndim(wch) else np.full(len(sub), float(wch))
        key = _residual_key(model_key, stage.output, values, candidates)
        res = ModelResidual(tyre_model, stage.output, candidates, values, cache_key=key)
        theta0 = np.array([values[k] for k in candidates])
        y0 = res.evaluate(U, theta0, jacobian=False)
        w_uniform = bool(np.all(w == 1.0))
        # (w J)^T (w J) and (w J)^T (w r) at the start, chunk by chunk (the N x n J is never formed)
        A0, g0 = res.normal(U, theta0, y0 - y, None if w_uniform else w)
        fitted = determined_from_gram(A0, candidates)
        held = [k for k in candidates if k not in fitted]
        idx = np.array([candidates.index(k) for k in fitted], int)
        start_normal = (A0[np.ix_(idx, idx)], g0[idx])
        if len(fitted) < len(candidates):
            key = _residual_key(model_key, stage.output, values, fitted)
            # a residual of the fitted ones only when it costs no SymPy build (derived from the graph
            # built just now, or in the cache); else the same code with the held ones at their start
            if SUBSET_RESIDUAL and (res.has_graph or in_cache(key, stage.output, fitted)):
                res = res.subset(fitted, cache_key=key)
            else:
                res = _Columns(res, theta0, idx)

        def evaluate(th, jacobian=True):
            return res.evaluate(U, th, jacobian)

        x0 = theta0[idx]
        lo = np.array([bounds.get(k, (-np.inf, np.inf))[0] for k in fitted])
        hi = np.array([bounds.get(k, (-np.inf, np.inf))[1] for k in fitted])
        rmse_start = float(np.sqrt(np.mean((y0 - y) ** 2)))
        printer = iteration_printer(stage.name, progress, verbose, progress_after, progress_interval, t0)

        def exact(x0_, lo_, hi_, max_iter_):
            return _ipopt_exact(ModelResidual(res.model, stage.output, fitted, values), U, y, w, x0_, lo_, hi_,
                                max_iter_)

        out = solve_least_squares(lambda th: (lambda yj: (yj[0] - y, yj[1]))(evaluate(th)),
                                  lambda th: evaluate(th, False) - y, x0, lo, hi, w, loss=loss, solver=solver,
                                  max_iter=max_iter, initial=(y0 - y, start_normal), progress=printer,
                                  hessian=hessian, exact=exact,
                                  normal=lambda th, r_, rw_: res.normal(U, th, r_, rw_))
        x, its, evals, status, ok = out.x, out.iterations, out.evaluations, out.status, out.success
        r, Jf = out.residual, out.jacobian
        if out.gram is None and Jf is None:    # Huber with LM: the CI needs J at the solution
            Jf = evaluate(x)[1]
        if out.gram is not None:
            ci = confidence_intervals_gram(out.gram, float(np.sum((r * w) ** 2)), len(r))
        else:
            ci = confidence_intervals(Jf * w[:, None], r * w)
        values.update(dict(zip(fitted, x.tolist())))
        rng = float(np.ptp(y)) or 1.0
        sr = StageResult(stage.name, stage.channel, stage.output, fitted, held, dict(zip(fitted, x.tolist())),
                         dict(zip(fitted, x0.tolist())), dict(zip(fitted, ci.tolist())), len(sub),
                         float(np.sqrt(np.mean(r ** 2))), float(np.sqrt(np.mean(r ** 2)) / rng), rmse_start, its,
                         evals, status, ok, time.perf_counter() - t0, group_errors(sub.inputs, r, fz_step),
                         out.jacobian_evaluations)
        results.append(sr)
        if progress is not None:
            progress(sr.line())
    if not results:
        raise CamberError(f"{data.source or 'tyre data'}: nothing to fit: " + "; ".join(notes[-len(stages):]))
    return FitResult(name, values, results, solver, time.perf_counter() - t_all, notes)
