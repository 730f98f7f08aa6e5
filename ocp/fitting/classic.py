"""Fitting the classic tyre models (Maalej 1988, chapter III; Calspan).

Two routes:

* :func:`fit_polynomial` -- Maalej's **two-stage linear least squares** for the polynomial models
  (section 3.2.2, eqs. 3.8-3.9; digest ``maalej1988_part1.md`` section 3.5).  Stage 1, at each
  load level, fits the slip polynomial

      F = C_0 + C_1 x + C_2 x|x| + C_3 x^3 [+ C_4 x^3|x|]                (3.6), (3.13), (3.17)

  to the points of that load (normal equations 3.8); stage 2 fits each C_i across the loads with
  the quadratic C_i = A_i0 + A_i1 F_z + A_i2 F_z^2 (3.7), by the normal equations (3.9).  Both
  stages are linear: the solution is unique and needs no start values.  The result is a
  :class:`~camber.symbolic.parameters.ParameterSet` that ``build_classic('polynomial_fy' |
  'polynomial_fx' | 'polynomial_mz', parameters=...)`` accepts.
* :func:`fit_classic` -- any classic model of
  :data:`~camber.symbolic.tyres.classic.CLASSIC_MODELS` by nonlinear least squares: the model is
  built from its bundled set (or the start given) and
  :func:`~camber.ocp.fitting.fit.fit_tyre` fits its coefficients (Levenberg-Marquardt on exact
  Jacobians, dropping coefficients the data do not determine).  ``joint=True`` fits one
  coefficient vector to several channels at once (e.g. Dugoff's Fx and Fy), which ``fit_tyre``'s
  channel-by-channel stages do not.

Units and axes
--------------
Data are SI and ISO-W (:class:`~camber.ocp.fitting.data.TyreData`).  The polynomial fit works in
the source's units and axes, as the polynomial builders do inside
(:mod:`camber.symbolic.tyres.classic.polynomial`): slip angle in degrees with alpha_SAE = -alpha,
SAE slip ratio s = -kappa, forces in lbf with F_SAE = -Fy and braking force F_b = -Fx, aligning
moment in lbf ft with M_SAE = -Mz, load in lbf.  The coefficients it reports (``C``, ``A``) are
in those units, so they read like Maalej's Table 3.3; the ParameterSet holds them in SI.

Examples
--------
>>> params, report = fit_polynomial(data, "Fy")                          # doctest: +SKIP
>>> model = build_classic("polynomial_fy", parameters=params)            # doctest: +SKIP
>>> result = fit_classic(data, "pacejka87_fy")                           # doctest: +SKIP
>>> model = fitted_classic(result)                                       # doctest: +SKIP
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from camber.symbolic.errors import CamberError, one_of
from camber.symbolic.parameters import Parameter, ParameterSet
from camber.symbolic.tyres.base import TyreModel
from camber.symbolic.tyres.classic import CLASSIC_MODELS, build_classic
from camber.symbolic.tyres.classic._common import DEG, FT, LBF
from camber.symbolic.tyres.classic.polynomial import ALIGNING_UNITS, LONGITUDINAL_UNITS, lateral_units
from camber.symbolic.units import to_si

from .data import TyreData
from .fit import FIXED_QUANTITIES, determined_coefficients, fit_tyre, iteration_printer, solve_least_squares
from .residuals import ModelResidual
from .result import FitResult, StageResult, confidence_intervals, group_errors
from .stages import BOUNDS, PURE_KAPPA, PURE_TOL

__all__ = ["fit_polynomial", "PolynomialFit", "polynomial_design", "load_groups", "fit_classic",
           "fitted_classic", "classic_start", "DEFAULT_HOLD", "DEFAULT_BOUNDS", "POLYNOMIAL_CHANNELS"]

_LBF = float(LBF)
_DEG = float(DEG)
_LBF_FT = float(LBF * FT)

#: ``{channel: (model name, slip input, coefficient prefixes, SI per source unit of the slip,
#: SI per source unit of the channel)}``.  Slip and channel change sign at the boundary
#: (alpha_SAE = -alpha, s = -kappa; F_SAE = -Fy, F_b = -Fx, M_SAE = -Mz).
POLYNOMIAL_CHANNELS = {
    "Fy": ("polynomial_fy", "alpha", ("A0", "A1", "A2", "A3", "A4"), _DEG, _LBF),
    "Fx": ("polynomial_fx", "kappa", ("Ax", "Bx", "Cx", "Dx"), 1.0, _LBF),
    "Mz": ("polynomial_mz", "alpha", ("Az", "Bz", "Cz", "Dz"), _DEG, _LBF_FT),
}
_SOURCE_UNITS = {"Fy": ("deg", "lbf"), "Fx": ("-", "lbf"), "Mz": ("deg", "lbf ft")}
_TERMS = ("1", "x", "x|x|", "x^3", "x^3|x|")

#: coefficients :func:`fit_classic` keeps at their start values unless ``hold`` is given: the
#: node loads of the three-load quadratic laws (they only place the interpolation nodes: any
#: distinct loads describe the same family of quadratics) and the Calspan tread width and pressure
#: (measured tyre properties, not fitted coefficients)
DEFAULT_HOLD = {
    "pacejka87_fy": ("Fz_y1", "Fz_y2", "Fz_y3"),
    "pacejka87_fx": ("Fz_x1", "Fz_x2", "Fz_x3"),
    "pacejka87_mz": ("Fz_z1", "Fz_z2", "Fz_z3"),
    "calspan": ("T_w", "T_p"),
}
#: bounds :func:`fit_classic` applies unless ``bounds`` overrides them (SI): friction
#: coefficients and Dugoff's stiffnesses positive, sliding-speed reduction non-negative, Segel's
#: load scale positive (s_i divides by it)
DEFAULT_BOUNDS = {
    "dugoff": {"C_x": (1.0, np.inf), "C_y": (1.0, np.inf), "mu0": (0.01, 5.0), "eps": (0.0, np.inf)},
    "segel": {"mu_y": (0.01, 5.0), "A2": (1.0, np.inf)},
}


# --------------------------------------------------------------------------------------------
# Polynomial models: two-stage linear least squares
# --------------------------------------------------------------------------------------------

def polynomial_design(x: np.ndarray, order: int = 3) -> np.ndarray:
    """Design matrix of the slip polynomial: columns 1, x, x|x|, x^3 (and x^3|x| for order 4).

    Parameters
    ----------
    x : array_like
        Slip in the source's unit (deg or -), shape (m,).
    order : {1, 2, 3, 4}
        Highest term: 1 -> (1, x), 2 -> (1, x, x|x|), 3 -> the cubic (3.6), 4 -> with C_4 x^3|x|.

    Returns
    -------
    numpy.ndarray
        Shape (m, order + 1).  ``Phi.T @ Phi`` is the matrix of (3.8), ``Phi.T @ F`` its
        right-hand side.
    """
    x = np.asarray(x, float).ravel()
    a = np.abs(x)
    cols = [np.ones_like(x), x, x * a, x**3, x**3 * a]
    return np.column_stack(cols[:order + 1])


def load_groups(Fz: np.ndarray, tolerance: float = 0.05) -> list[np.ndarray]:
    """Group points into load levels.

    Sorted loads are split where a load exceeds the first load of the current group by more than
    ``tolerance`` times that load.

    Parameters
    ----------
    Fz : array_like
        Vertical loads [N].
    tolerance : float
        Relative width of a load level [-] (default 5 %).

    Returns
    -------
    list of numpy.ndarray
        Index arrays into ``Fz``, one per level, in increasing load.
    """
    Fz = np.asarray(Fz, float).ravel()
    order = np.argsort(Fz, kind="stable")
    groups, current, first = [], [], None
    for i in order:
        if first is None or Fz[i] > first * (1.0 + tolerance) + 1e-12:
            if current:
                groups.append(np.array(current))
            current, first = [], Fz[i]
        current.append(i)
    if current:
        groups.append(np.array(current))
    return groups


def _solve(A: np.ndarray, b: np.ndarray, method: str) -> np.ndarray:
    """Least-squares solution of A c = b: ``lstsq`` (QR/SVD on A) or the normal equations
    A^T A c = A^T b solved directly (Maalej's (3.8), (3.9))."""
    if method == "lstsq":
        return np.linalg.lstsq(A, b, rcond=None)[0]
    return np.linalg.solve(A.T @ A, A.T @ b)


@dataclass
class PolynomialFit:
    """Report of :func:`fit_polynomial`.

    Attributes
    ----------
    channel : str
        'Fy', 'Fx' or 'Mz'.
    model : str
        The classic model the parameters are for ('polynomial_fy', ...).
    order : int
        Highest slip term (3: the cubic; 4: with C_4 x^3|x|).
    slip_unit, output_unit : str
        Source units of the slip ('deg' or '-') and of the channel ('lbf' or 'lbf ft').
    loads : numpy.ndarray
        Mean load of each level [N]; ``loads_lbf`` the same in lbf.
    C : numpy.ndarray
        Stage-1 coefficients, shape (levels, order + 1), source units and SAE axes (row i at
        ``loads_lbf[i]``; the layout of Maalej's Table 3.3).
    A : numpy.ndarray
        Stage-2 load quadratics, shape (order + 1, 3): ``C_i = A[i, 0] + A[i, 1] Fz + A[i, 2]
        Fz^2`` with Fz in lbf.  Terms the loads do not determine are zero (see ``load_degree``).
    load_degree : int
        Degree of the stage-2 polynomial in Fz: 2 with three or more load levels, 1 with two,
        0 with one.
    n_points : list of int
        Points per load level used in stage 1.
    rmse_stage1 : list of float
        RMSE of each level's stage-1 polynomial [SI: N or N m].
    rmse : float
        RMSE of the final model (stage-2 coefficients) over all points used [N or N m].
    rmse_levels : list of float
        The same per load level [N or N m].
    parameters : ParameterSet
        The stage-2 coefficients in SI, for ``build_classic(model, parameters=...)``.
    method : str
        'lstsq' or 'normal'.
    seconds : float
        Wall time of both stages [s].
    notes : list of str
    """

    channel: str
    model: str
    order: int
    slip_unit: str
    output_unit: str
    loads: np.ndarray
    C: np.ndarray
    A: np.ndarray
    load_degree: int
    n_points: list
    rmse_stage1: list
    rmse: float
    rmse_levels: list
    parameters: ParameterSet
    method: str
    seconds: float
    notes: list = field(default_factory=list)

    @property
    def loads_lbf(self) -> np.ndarray:
        return self.loads / _LBF

    def table(self) -> str:
        """Markdown table of the stage-1 coefficients per load (source units, SAE), as Table 3.3."""
        names = [f"C_{i}" for i in range(self.order + 1)]
        rows = [f"| F_z [lbf] | points | {' | '.join(names)} | stage-1 RMSE [SI] |",
                "|---" * (len(names) + 3) + "|"]
        for fz, n, c, r in zip(self.loads_lbf, self.n_points, self.C, self.rmse_stage1):
            rows.append(f"| {fz:.1f} | {n} | " + " | ".join(f"{v:.6g}" for v in c) + f" | {r:.4g} |")
        return "\n".join(rows)


def fit_polynomial(data: TyreData, channel: str = "Fy", slip: str | None = None, order: int = 3, *,
                   load_tolerance: float = 0.05, method: str = "lstsq", pure: bool = True
                   ) -> tuple[ParameterSet, PolynomialFit]:
    """Maalej's two-stage linear least squares for a polynomial tyre model (eqs. 3.8-3.9).

    Stage 1: at each load level (points grouped by :func:`load_groups`), the least-squares fit
    of ``F = C_0 + C_1 x + C_2 x|x| + C_3 x^3 [+ C_4 x^3|x|]`` -- the normal equations (3.8),
    ``(Phi^T Phi) C = Phi^T F``.  Stage 2: for each C_i, the least-squares quadratic in F_z
    across the levels -- the normal equations (3.9).  With ``method='lstsq'`` (default) both are
    solved by :func:`numpy.linalg.lstsq` on the design matrix (QR/SVD), which is mathematically
    the solution of the normal equations but without squaring the condition number;
    ``method='normal'`` forms and solves (3.8), (3.9) as printed.

    Parameters
    ----------
    data : TyreData
        Measured data (SI, ISO-W); points with the channel not finite are ignored.
    channel : {'Fy', 'Fx', 'Mz'}
        Lateral force (3.6) vs slip angle, longitudinal force (3.13) vs slip ratio, or aligning
        moment (3.17) vs slip angle.
    slip : {'alpha', 'kappa'}, optional
        The slip input; default (and the only one each model accepts) 'alpha' for Fy and Mz,
        'kappa' for Fx.
    order : {1, 2, 3, 4}
        Highest slip term; 3 is Maalej's cubic.  Terms above ``order`` are zero in the returned
        set.  4 (the quartic C_4 x^3|x| of L1275) is available for Fy only: build the model with
        ``build_classic('polynomial_fy', parameters=..., quartic=True)``.
    load_tolerance : float
        Relative width of a load level [-].
    method : {'lstsq', 'normal'}
    pure : bool
        Use only pure-slip points (|kappa| < 0.0025 for Fy and Mz, |alpha| < 0.25 deg for Fx;
        the polynomial models have no combined slip) at zero camber (|gamma| < 0.25 deg).

    Returns
    -------
    parameters : ParameterSet
        SI values of the model's A_ij (Fy), Ax0..Dx2 (Fx) or Az0..Dz2 (Mz).
    report : PolynomialFit
        Stage-1 coefficients per load (source units, as Table 3.3), the load quadratics,
        RMSE per level and overall, notes (e.g. fewer than three loads).

    Raises
    ------
    CamberError
        For an unknown channel, slip, order or method, a channel not measured, or no load level
        with enough distinct slips for stage 1.
    """
    t0 = time.perf_counter()
    if channel not in POLYNOMIAL_CHANNELS:
        raise one_of("polynomial channel", str(channel), POLYNOMIAL_CHANNELS, sort=False)
    model_name, slip_input, prefixes, slip_si, out_si = POLYNOMIAL_CHANNELS[channel]
    if slip is None:
        slip = slip_input
    if slip != slip_input:
        raise CamberError(f"fit_polynomial: {model_name} is a polynomial in '{slip_input}', not '{slip}'")
    max_order = 4 if channel == "Fy" else 3
    if order not in range(1, max_order + 1):
        raise CamberError(f"fit_polynomial: order must be 1..{max_order} for {channel}, got {order!r}")
    if method not in ("lstsq", "normal"):
        raise one_of("method", str(method), ("lstsq", "normal"), context="fit_polynomial")
    if channel not in data.outputs:
        raise CamberError(f"fit_polynomial: the data have no '{channel}' channel "
                          f"(have {', '.join(data.outputs) or 'none'})")
    notes = []
    mask = np.isfinite(data.outputs[channel])
    if pure:
        other = data.inputs["kappa"] if slip == "alpha" else data.inputs["alpha"]
        limit = PURE_KAPPA if slip == "alpha" else PURE_TOL
        keep = mask & (np.abs(other) < limit) & (np.abs(data.column("gamma")) < PURE_TOL)
        if keep.sum() < mask.sum():
            notes.append(f"{int(mask.sum() - keep.sum())} point(s) with combined slip or camber "
                         f"left out (pure=True)")
        mask = keep
    sub = data.select(mask)
    x_all = -sub.inputs[slip] / slip_si                 # SAE slip in deg (or -)
    f_all = -sub.outputs[channel] / out_si              # SAE force/moment in lbf (or lbf ft)
    fz_all = sub.inputs["Fz"]
    n_terms = order + 1

    # stage 1 (3.8) at each load level
    loads, C, npts, rmse1, kept = [], [], [], [], []
    for idx in load_groups(fz_all, load_tolerance):
        x, f = x_all[idx], f_all[idx]
        fz_mean = float(np.mean(fz_all[idx]))
        if np.unique(np.round(x, 12)).size < n_terms:
            notes.append(f"load {fz_mean / _LBF:.1f} lbf left out: {np.unique(x).size} distinct slips "
                         f"for {n_terms} coefficients")
            continue
        Phi = polynomial_design(x, order)
        c = _solve(Phi, f, method)
        loads.append(fz_mean)
        C.append(c)
        npts.append(int(idx.size))
        rmse1.append(float(np.sqrt(np.mean((Phi @ c - f) ** 2))) * out_si)
        kept.append(idx)
    if not loads:
        raise CamberError(f"fit_polynomial: no load level of '{channel}' has enough distinct slips "
                          f"for {n_terms} coefficients")
    loads = np.array(loads)
    C = np.array(C)

    # stage 2 (3.9): each C_i as a polynomial in Fz [lbf] across the levels
    n_levels = len(loads)
    degree = min(2, n_levels - 1)
    if degree < 2:
        notes.append(f"{n_levels} load level{'s' if n_levels > 1 else ''}: stage 2 fits "
                     f"{'the constant and linear terms' if degree == 1 else 'the constant term only'} "
                     f"of each C_i (A_i{degree + 1}..A_i2 = 0); the load dependence is not determined")
    L = np.vander(loads / _LBF, 3, increasing=True)[:, :degree + 1]
    A = np.zeros((n_terms, 3))
    for i in range(n_terms):
        A[i, :degree + 1] = _solve(L, C[:, i], method)

    # the final model at every point used
    fz_lb = fz_all / _LBF
    coeff = np.vander(fz_lb, 3, increasing=True) @ A.T          # (points, terms)
    resid_all = (np.sum(polynomial_design(x_all, order) * coeff, axis=1) - f_all) * out_si
    used = np.concatenate(kept)
    rmse = float(np.sqrt(np.mean(resid_all[used] ** 2)))
    rmse_levels = [float(np.sqrt(np.mean(resid_all[idx] ** 2))) for idx in kept]

    parameters = _polynomial_set(channel, prefixes, A, order, model_name)
    return parameters, PolynomialFit(channel, model_name, order, *_SOURCE_UNITS[channel], loads, C, A, degree,
                                     npts, rmse1, rmse, rmse_levels, parameters, method,
                                     time.perf_counter() - t0, notes)


def _polynomial_set(channel: str, prefixes: Sequence[str], A: np.ndarray, order: int, model: str
                    ) -> ParameterSet:
    """The ParameterSet (SI) of the stage-2 coefficients A (source units)."""
    if channel == "Fy":
        units = lateral_units(quartic=order == 4)
        prefixes = prefixes[:5 if order == 4 else 4]
    else:
        units = LONGITUDINAL_UNITS if channel == "Fx" else ALIGNING_UNITS
        prefixes = prefixes[:4]
    params = []
    for i, prefix in enumerate(prefixes):
        for j in range(3):
            name = f"{prefix}{j}"
            value = float(A[i, j]) if i < A.shape[0] else 0.0
            si, unit = to_si(value, units[name], where=f"fit_polynomial: {name}")
            params.append(Parameter(name, si, unit, description=f"load coefficient {j} of term "
                                    f"{_TERMS[i]} ({units[name] or '-'} in the source)",
                                    source="two-stage least squares (Maalej 1988, eqs. 3.8-3.9)"))
    return ParameterSet(f"{model}_fit", params, source="camber fit_polynomial")


# --------------------------------------------------------------------------------------------
# Any classic model: nonlinear least squares through fit_tyre
# --------------------------------------------------------------------------------------------

def classic_start(name: str, start: ParameterSet | Mapping[str, float] | None = None) -> ParameterSet | None:
    """The start ParameterSet of :func:`fit_classic`.

    Parameters
    ----------
    name : str
        A key of :data:`~camber.symbolic.tyres.classic.CLASSIC_MODELS`.
    start : ParameterSet or mapping of str to float, optional
        A full set; or values (SI) overriding the model's bundled set, or -- for a model without
        one -- every parameter (units unspecified, checked by the builder).  None: the bundled set.

    Returns
    -------
    ParameterSet or None
        None means "the builder's bundled default".
    """
    if name not in CLASSIC_MODELS:
        raise one_of("classic tyre model", str(name), CLASSIC_MODELS, sort=False)
    if start is None or isinstance(start, ParameterSet):
        return start
    if not isinstance(start, Mapping):
        raise CamberError(f"fit_classic: start must be a ParameterSet or a mapping of values, got "
                          f"{type(start).__name__}")
    try:
        base = build_classic(name).parameters
    except CamberError:           # "user set" model: no bundled values
        return ParameterSet(f"{name}_start", [Parameter(k, float(v), None) for k, v in start.items()],
                            source="fit_classic start values")
    return base.updated({k: float(v) for k, v in start.items()}, where="fit_classic start")


def fit_classic(data: TyreData, name: str, start: ParameterSet | Mapping[str, float] | None = None, *,
                options: Mapping | None = None, hold: Sequence[str] | None = None,
                bounds: Mapping[str, tuple] | None = None, channels: Sequence[str] | None = None,
                joint: bool = False, **kw) -> FitResult:
    """Fit a classic tyre model's coefficients to data.

    Builds ``build_classic(name, parameters=start, **options)`` and calls
    :func:`~camber.ocp.fitting.fit.fit_tyre` with that TyreModel: Levenberg-Marquardt on exact
    Jacobians over every point where the channel is measured, coefficients the data do not
    determine (zero or dependent Jacobian columns at the start) kept at their start values.

    Parameters
    ----------
    data : TyreData
        Measured data (SI, ISO-W).  Models with a speed input (Dugoff) need ``vx`` [m/s] in the
        data (otherwise 10 m/s is used).
    name : str
        A key of :data:`~camber.symbolic.tyres.classic.CLASSIC_MODELS`.
    start : ParameterSet or mapping, optional
        Start values (see :func:`classic_start`); default the bundled set.  Required for the
        "user set" models (pacejka87_fx/mz, polynomial_fx/mz).
    options : mapping, optional
        Builder options, e.g. ``{'load_law': 'table32'}``, ``{'quartic': True}``.
    hold : sequence of str, optional
        Coefficients kept at their start values; default :data:`DEFAULT_HOLD` for the model
        (e.g. the node loads of pacejka87's three-load laws).  Give ``()`` to free them.
    bounds : mapping, optional
        ``{name: (lower, upper)}`` (SI) over :data:`DEFAULT_BOUNDS` of the model.
    channels : sequence of str, optional
        Channels to fit (default every channel the model defines and the data measure).
    joint : bool
        False: ``fit_tyre``'s stages, one channel after the other, each over all the model's
        coefficients (a later channel's stage starts from, and may change, the earlier result).
        True: one least-squares problem over all channels together (residuals stacked, weighted
        by ``weights`` per channel, default 1), so the coefficients serve every channel; the
        result has one StageResult per channel with the same values.
    **kw
        Passed to ``fit_tyre`` (``weights``, ``loss``, ``solver``, ``max_iter``, ``fixed``,
        ``progress``, ``verbose``); ``joint=True`` takes the same except ``hessian='exact'``.

    Returns
    -------
    FitResult
        ``model`` is ``name``; ``values`` every coefficient (SI); ``seconds`` the wall time of
        the whole call (model build, code generation, solve) [s].  :func:`fitted_classic` builds
        the fitted TyreModel (give it the same ``start`` and ``options``).
    """
    t0 = time.perf_counter()
    pset = classic_start(name, start)
    model = build_classic(name, pset, **dict(options or {}))
    hold = tuple(DEFAULT_HOLD.get(name, ()) if hold is None else hold)
    bounds = {**DEFAULT_BOUNDS.get(name, {}), **(bounds or {})}
    defined = [c for c in ("Fx", "Fy", "Mz", "Mx", "My") if c in model.outputs]
    if channels is not None:
        bad = [c for c in channels if c not in defined]
        if bad:
            raise CamberError(f"fit_classic: model '{name}' defines {', '.join(defined)}, not {', '.join(bad)}")
        data = TyreData(dict(data.inputs), {c: v for c, v in data.outputs.items() if c in channels},
                        data.lines, data.source, list(data.notes))
    if joint:
        result = _fit_joint(data, model, hold, bounds, **kw)
    else:
        result = fit_tyre(data, model=model, hold=hold, bounds=bounds, **kw)
    result.model = name
    result.seconds = time.perf_counter() - t0
    return result


def fitted_classic(result: FitResult, start: ParameterSet | Mapping[str, float] | None = None,
                   **options) -> TyreModel:
    """The classic TyreModel with the coefficients of a :func:`fit_classic` result.

    Parameters
    ----------
    result : FitResult
        From :func:`fit_classic` (``result.model`` is the classic model name).
    start : ParameterSet or mapping, optional
        The start the fit was given (for the units of a "user set" model); default the bundled set.
    **options
        Builder options (as given to the fit).

    Returns
    -------
    TyreModel
    """
    base = classic_start(result.model, start)
    if base is None:
        base = build_classic(result.model, None, **options).parameters
    values = {k: v for k, v in result.values.items() if k in base}
    return build_classic(result.model, base.updated(values, where="fit_classic result"), **options)


def _fit_joint(data: TyreData, model: TyreModel, hold: Sequence[str], bounds: Mapping[str, tuple],
               weights: Mapping | None = None, loss: str = "linear", max_iter: int = 200,
               fixed: Mapping | None = None, progress=None, solver: str = "lm", hessian: str = "gauss-newton",
               verbose: bool = True, progress_after: float = 2.0, progress_interval: float = 0.25) -> FitResult:
    """One least-squares problem (LM or IPOPT) over every channel the model defines and the data
    measure."""
    t0 = time.perf_counter()
    if solver not in ("lm", "ipopt"):
        raise one_of("solver", solver, ("lm", "ipopt"))
    if loss not in ("linear", "huber"):
        raise one_of("loss", loss, ("linear", "huber"))
    if hessian != "gauss-newton":
        raise CamberError("fit_classic: joint=True solves with the Gauss-Newton Hessian; hessian='exact' is "
                          "available for channel-by-channel fits (joint=False)")
    channels = [c for c in ("Fx", "Fy", "Mz", "Mx", "My") if c in model.outputs and c in data.outputs]
    if not channels:
        raise CamberError(f"fit_classic: data have channels {', '.join(data.outputs) or 'none'}; "
                          f"model '{model.name}' defines none of them")
    values = {k: model.parameters[k].value for k in model.parameters}
    values.update(fixed or {})
    held_always = set(FIXED_QUANTITIES) | set(hold) | set(fixed or {})
    candidates = [k for k in model.parameter_names if k not in held_always]
    bounds = {**BOUNDS, **bounds}
    vx0 = values.get("LONGVL", 10.0)
    p0 = values.get("NOMPRES", 0.0) or 0.0
    parts = []
    for c in channels:
        m = np.isfinite(data.outputs[c])
        sub = data.select(m)
        wch = (weights or {}).get(c, 1.0)
        w = (np.broadcast_to(np.asarray(wch, float), (len(data),))[m] if np.ndim(wch)
             else np.full(len(sub), float(wch)))
        parts.append((c, sub, sub.input_matrix(vx0, p0), sub.outputs[c], w))

    def stacked(res, theta, jac=True):
        ys, Js = [], []
        for (c, _, U, y, _), r in zip(parts, res):
            out = r.evaluate(U, theta, jacobian=jac)
            ys.append((out[0] if jac else out) - y)
            if jac:
                Js.append(out[1])
        return np.concatenate(ys), (np.vstack(Js) if jac else None)

    w_all = np.concatenate([p[4] for p in parts])
    res0 = [ModelResidual(model, c, candidates, values) for c, *_ in parts]
    theta0 = np.array([values[k] for k in candidates])
    r0, J0 = stacked(res0, theta0)
    fitted = determined_coefficients(J0 * w_all[:, None], candidates)
    held = [k for k in candidates if k not in fitted]
    res = [ModelResidual(model, c, fitted, values) for c, *_ in parts]
    x0 = np.array([values[k] for k in fitted])
    lo = np.array([bounds.get(k, (-np.inf, np.inf))[0] for k in fitted])
    hi = np.array([bounds.get(k, (-np.inf, np.inf))[1] for k in fitted])
    printer = iteration_printer("joint", progress, verbose, progress_after, progress_interval, t0)
    out = solve_least_squares(lambda th: stacked(res, th), lambda th: stacked(res, th, jac=False)[0], x0, lo, hi,
                              w_all, loss=loss, solver=solver, max_iter=max_iter, progress=printer)
    r, J = out.residual, out.jacobian
    ci = dict(zip(fitted, confidence_intervals(J * w_all[:, None], r * w_all).tolist()))
    values.update(dict(zip(fitted, out.x.tolist())))
    seconds = time.perf_counter() - t0
    stages, start_at = [], 0
    fz_step = 0.05 * float(np.median(data.inputs["Fz"]))
    for c, sub, _, y, _ in parts:
        n = len(sub)
        rc = r[start_at:start_at + n]
        rc0 = r0[start_at:start_at + n]
        start_at += n
        rng = float(np.ptp(y)) or 1.0
        rmse = float(np.sqrt(np.mean(rc ** 2)))
        sr = StageResult(c.lower(), c, c, fitted, held, dict(zip(fitted, out.x.tolist())),
                         dict(zip(fitted, x0.tolist())), ci, n, rmse, rmse / rng,
                         float(np.sqrt(np.mean(rc0 ** 2))), out.iterations, out.evaluations,
                         f"joint fit of {', '.join(channels)}: {out.status}", out.success, seconds,
                         group_errors(sub.inputs, rc, fz_step), out.jacobian_evaluations)
        stages.append(sr)
        if progress is not None:
            progress(sr.line())
    notes = list(data.notes) + [f"joint fit: one coefficient vector for {', '.join(channels)}"]
    return FitResult(model.name, values, stages, solver, seconds, notes)
