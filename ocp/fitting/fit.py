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

import time
from typing import Callable, Mapping

import casadi as ca
import numpy as np

from camber.symbolic.errors import CamberError, one_of
from camber.symbolic.tyres import magic_formula
from camber.symbolic.tyres.base import TyreModel

from .data import TyreData
from .least_squares import levenberg_marquardt
from .residuals import ModelResidual, fit_cache_key
from .result import FitResult, StageResult, confidence_intervals, group_errors
from .stages import BOUNDS, Stage, stages_for

__all__ = ["fit_tyre", "FIXED_QUANTITIES", "determined_coefficients"]

#: quantities a fit never changes; give them explicitly (``fixed=``) or through the start values
FIXED_QUANTITIES = ("FNOMIN", "UNLOADED_RADIUS", "LONGVL", "NOMPRES")
MF_VERSIONS = ("mf52", "mf61", "mf62")


def determined_coefficients(J: np.ndarray, names: list[str], tol: float = 1e-7) -> list[str]:
    """Names of the numerically independent columns of J.

    A column-pivoted Cholesky factorisation of the Gram matrix of the unit-scaled columns (the
    same selection as column-pivoted Gram-Schmidt on J, at the cost of an n x n problem): the
    column with the largest remaining squared norm is taken while that norm exceeds ``tol``.
    """
    norms = np.linalg.norm(J, axis=0)
    live = [i for i in range(J.shape[1]) if norms[i] > 1e-12 * max(1.0, float(norms.max()))]
    if not live:
        return []
    A = J[:, live] / norms[live]
    G = A.T @ A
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


def _cached_parameters(key: str, build) -> dict:
    """{coefficient: value} of the symbolic model, from the fit cache (or by building the model)."""
    import json
    import os
    import tempfile

    from camber.codegen.cache import cache_dir

    path = cache_dir() / "residual" / f"model-{key[:32]}.json"
    if path.exists():
        try:
            return {k: float(v) for k, v in json.loads(path.read_text()).items()}
        except (ValueError, OSError):
            pass
    m = build()
    params = {k: m.parameters[k].value for k in m.parameters}
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        json.dump(params, fh)
    os.replace(tmp, path)
    return params


def _ipopt(res: ModelResidual, U: np.ndarray, y: np.ndarray, w: np.ndarray, x0, lo, hi, hessian: str,
           max_iter: int, loss: str):
    """IPOPT on 0.5 sum (w r)^2 with r = model - y; data as parameters; variables scaled by |x0|."""
    n, N = len(x0), U.shape[1]
    scale = np.where(np.abs(x0) > 1e-8, np.abs(x0), 1.0)
    z = ca.MX.sym("z", n)
    P = ca.MX.sym("data", 9, N)   # 7 inputs, y, w
    theta = z * ca.DM(scale)
    f_map = res.function.map(N, "thread", 2)
    yhat, Jt = f_map(P[:7, :], theta)
    r = (yhat - P[7, :]) * P[8, :]
    obj = 0.5 * ca.sumsqr(r)
    nlp = {"x": z, "p": ca.vec(P), "f": obj}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.max_iter": max_iter, "ipopt.tol": 1e-10}
    if hessian == "gauss-newton":
        Jr = ca.reshape(Jt, n, N) * ca.repmat(P[8, :], n, 1) * ca.repmat(ca.DM(scale), 1, N)
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", 0)
        hess = ca.Function("hess_lag", [z, ca.vec(P), lam_f, lam_g], [ca.triu(lam_f * ca.mtimes(Jr, Jr.T))],
                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        opts["hess_lag"] = hess
    solver = ca.nlpsol("fit", "ipopt", nlp, opts)
    data = np.vstack([U, y, w])
    sol = solver(x0=x0 / scale, p=data.ravel(order="F"), lbx=lo / scale, ubx=hi / scale)
    stats = solver.stats()
    x = np.array(sol["x"]).ravel() * scale
    return x, int(stats.get("iter_count", 0)), stats.get("return_status", ""), bool(stats.get("success", False))


def fit_tyre(data: TyreData, model: str | TyreModel = "mf61", mode: str | tuple = "all",
             start: Mapping[str, float] | None = None, fixed: Mapping[str, float] | None = None,
             hold: tuple = (), bounds: Mapping[str, tuple] | None = None,
             weights: Mapping[str, float | np.ndarray] | None = None, loss: str = "linear",
             solver: str = "lm", hessian: str = "gauss-newton", max_iter: int = 200,
             progress: Callable[[str], None] | None = None) -> FitResult:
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
    hessian : {'gauss-newton', 'exact'}
        IPOPT only.
    max_iter : int
    progress : callable, optional
        Called with one line per stage.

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
        model_key = fit_cache_key("magic_formula", model, pure_only, sorted(values.items()))
        built: dict = {}

        def build_model():
            if "model" not in built:
                built["model"] = magic_formula(values_start, model, combined=not pure_only, name=model, where="fit",
                                               forces_only=pure_only)
            return built["model"]

        values_start = dict(values)
        coefficient_defaults = _cached_parameters(model_key, build_model)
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
        key = None if model_key is None else fit_cache_key(
            model_key, stage.output, sorted((k, v) for k, v in values.items() if k not in candidates))
        res = ModelResidual(tyre_model, stage.output, candidates, values, cache_key=key)
        theta0 = np.array([values[k] for k in candidates])
        y0, J0 = res.evaluate(U, theta0)
        fitted = determined_coefficients(J0 * w[:, None], candidates)
        held = [k for k in candidates if k not in fitted]
        idx = np.array([candidates.index(k) for k in fitted], int)
        start_jacobian = J0[:, idx]
        if len(fitted) < len(candidates):   # a residual of the fitted ones only: no column copies per step
            key = None if model_key is None else fit_cache_key(
                model_key, stage.output, sorted((k, v) for k, v in values.items() if k not in fitted))
            res = res.subset(fitted, cache_key=key)

        def evaluate(th, jacobian=True):
            return res.evaluate(U, th, jacobian)

        x0 = theta0[idx]
        lo = np.array([bounds.get(k, (-np.inf, np.inf))[0] for k in fitted])
        hi = np.array([bounds.get(k, (-np.inf, np.inf))[1] for k in fitted])
        rmse_start = float(np.sqrt(np.mean((y0 - y) ** 2)))
        if solver == "lm":
            out = levenberg_marquardt(lambda th: (lambda yj: (yj[0] - y, yj[1]))(evaluate(th)),
                                      x0, lo, hi, weights=w, loss=loss, max_iter=max_iter,
                                      initial=(y0 - y, start_jacobian))
            x, its, evals, status, ok = out.x, out.iterations, out.evaluations, out.status, out.success
        else:
            x, its, status, ok = _ipopt(ModelResidual(res.model, stage.output, fitted, values),
                                        U, y, w, x0, lo, hi, hessian, max_iter, loss)
            x = np.clip(x, lo, hi)   # IPOPT relaxes bounds by ~1e-8
            evals = its + 1
        if solver == "lm":
            r, Jf = out.residual, out.jacobian
        else:
            yf, Jf = evaluate(x)
            r = yf - y
        ci = confidence_intervals(Jf * w[:, None], r * w)
        values.update(dict(zip(fitted, x.tolist())))
        rng = float(np.ptp(y)) or 1.0
        sr = StageResult(stage.name, stage.channel, stage.output, fitted, held, dict(zip(fitted, x.tolist())),
                         dict(zip(fitted, x0.tolist())), dict(zip(fitted, ci.tolist())), len(sub),
                         float(np.sqrt(np.mean(r ** 2))), float(np.sqrt(np.mean(r ** 2)) / rng), rmse_start, its,
                         evals, status, ok, time.perf_counter() - t0, group_errors(sub.inputs, r, fz_step))
        results.append(sr)
        if progress is not None:
            progress(sr.line())
    if not results:
        raise CamberError(f"{data.source or 'tyre data'}: nothing to fit: " + "; ".join(notes[-len(stages):]))
    return FitResult(name, values, results, solver, time.perf_counter() - t_all, notes)
