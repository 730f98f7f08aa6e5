"""Multiple-shooting estimation of model parameters from measured time histories.

The problem (one or several runs sharing the parameters)::

    minimise   1/2 sum_runs sum_k sum_s ((y_s(x_k, u_k, p) - ym_s,k) / sigma_s)^2
    over       the states at the shooting nodes of every run and the parameters theta
    subject to x_(i+1) = F_i(x_i, p)           (continuity: "close the gaps")

with ``p`` the model's parameter vector in which the estimated entries are ``theta_j * scale_j``
(``scale_j`` = |start value|, or 1 where the start value is 0, so the decision variables are
O(1)), ``y_s`` a measured signal (a state or an output of the compiled model, by name), and
``F_i`` the model integrated from node ``i`` to node ``i+1`` by the classical RK4 step of
:func:`camber.codegen.integrators.step_function` (``substeps`` steps per sample interval, inputs
linear between samples with the midpoint value halfway, exactly as
:func:`camber.codegen.simulate.simulate` treats sampled inputs).  A drifting open-loop
simulation cannot ruin the fit: every node restarts from a free state.

States that neither are measured nor influence (structurally, through the sparsity of the
right-hand side's and the outputs' Jacobians) a measured signal or a state that does, are left
out (on a flat road: the earth position X, Y and the heading of a vehicle); they would be free
directions of the problem that no data fix.

Steady runs (``steady=True`` or a run's ``"steady"`` key; constant inputs): one state vector per
run on the equilibrium ``F(x, u, p) = 0`` of the retained states replaces the shooting nodes and
predicts every sample; the state then depends on theta only (no free initial state), which keeps
weakly observed initial-state directions (stiff wheel spins on a steady circle) out of the problem.

Solved with CasADi ``nlpsol`` IPOPT, Gauss-Newton Hessian ``J' J`` by default (the natural
Hessian of a least-squares objective: exact at zero residual, positive semi-definite) or the exact
Hessian of the Lagrangian.

Statistics (Gauss-Newton, at the solution).  The continuity constraints leave as independent
quantities only the first node of every run and theta; the others follow by the linearised
recursion ``dx_(i+1) = A_i dx_i + B_i dtheta``.  With ``Z`` that map (solved sparsely from the
constraint Jacobian, ``G_dep Z = -G_ind``) the reduced residual Jacobian is
``J_r = J_ind + J_dep Z`` (residuals already divided by sigma, so W = I), and the covariance of
the independent quantities is ``(J_r' J_r)^-1`` (sigma^2 (J' W J)^-1 of the reduced problem;
identical to the covariance of the constrained problem projected on the null space of the
constraint Jacobian).  The parameter block is ``(S' S)^-1`` with ``S`` the *weighted sensitivity
of the measurements to the parameters*: the columns of ``J_r`` for theta with the initial-state
directions projected out.

Identifiability.  ``S`` is decomposed by SVD (columns in relative units, d y / d(p_j / scale_j));
its numerical rank is the number of singular values above ``rank_tol`` times the largest
(default :data:`RANK_TOL` = 1e-7) *and* above ``1 / max_rel_std`` (default :data:`MAX_REL_STD` = 1:
since the residuals are divided by sigma, ``1 / s_i`` is the standard deviation of the combination
``v_i`` of relative parameter changes, so a direction known to worse than 100 % is not
identified by these data, even when it is not exactly singular).  The right singular vectors of the remaining singular values
span the unidentifiable directions: a parameter with a component above :data:`NULL_COMPONENT`
(1e-3) in that space is reported as unidentifiable (estimate, standard deviation and interval
NaN, with the singular vectors given) and never with a value; the others keep their estimates and
the standard deviations ``sqrt(diag(pinv(S' S)))`` (estimable: they are orthogonal to the null
space).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import casadi as ca
import numpy as np

from camber.codegen.compiled import CompiledModel
from camber.symbolic.errors import CamberError, one_of

__all__ = ["estimate", "EstimationResult", "RANK_TOL", "MAX_REL_STD", "NULL_COMPONENT", "Z95", "relevant_states"]

#: relative singular-value threshold of the identifiability (rank) test: s_i > RANK_TOL * s_1
RANK_TOL = 1e-7
#: practical identifiability: a direction of the relative parameters with a standard deviation above
#: this (singular value of S below 1 / MAX_REL_STD) is unidentifiable too (100 % of the start value)
MAX_REL_STD = 1.0
#: a parameter is unidentifiable when its component in the null space exceeds this (unit vectors)
NULL_COMPONENT = 1e-3
#: two-sided 95 % quantile of the standard normal distribution
Z95 = 1.959963984540054


# ------------------------------------------------------------------------------------------------
# result
# ------------------------------------------------------------------------------------------------

@dataclass
class EstimationResult:
    """Estimated parameters with their statistics and identifiability.

    Attributes
    ----------
    model : str
    names : list of str
        Estimated parameters, in the order given.
    units : list of str
        SI unit of each.
    start : numpy.ndarray
        Start values (SI); also the scales of the decision variables.
    estimate : numpy.ndarray
        Raw optimiser values (SI), NaN-free; use :attr:`values`, which hides unidentifiable ones.
    covariance : numpy.ndarray
        Parameter covariance (SI), ``scale_i scale_j pinv(S' S)_ij``; NaN rows/columns for
        unidentifiable parameters.
    identifiable_mask : numpy.ndarray of bool
    rank : int
        Numerical rank of the weighted sensitivity S.
    singular_values : numpy.ndarray
        Singular values of S (relative parameter units), largest first.
    null_vectors : numpy.ndarray
        n_params x (n_params - rank): right singular vectors of the unidentifiable directions
        (combinations of relative changes ``d p_j / scale_j``).
    rank_tol, max_rel_std : float
        The thresholds used (relative singular value; largest relative standard deviation).
    residual_rms : dict
        Per measured signal, the RMS of (prediction - measurement) [signal unit]; and
        ``'normalised'``: the RMS of the residuals divided by their sigma (about 1 when the fit
        and the stated sigma are right).
    cost : float
        1/2 sum of squared normalised residuals at the solution.
    n_residuals : int
    states : list of dict
        Per run, the estimated trajectories of the retained states at the samples ``{name: array}``.
    status : str
        IPOPT's return status; ``success`` whether it converged.
    iterations : int
    solve_time : float
        Wall time of the solve [s] (building the NLP excluded).
    """

    model: str
    names: list
    units: list
    start: np.ndarray
    estimate: np.ndarray
    covariance: np.ndarray
    identifiable_mask: np.ndarray
    rank: int
    singular_values: np.ndarray
    null_vectors: np.ndarray
    rank_tol: float
    max_rel_std: float
    residual_rms: dict
    cost: float
    n_residuals: int
    states: list = field(default_factory=list)
    status: str = ""
    success: bool = False
    iterations: int = 0
    solve_time: float = 0.0

    @property
    def values(self) -> dict:
        """``{name: estimate [SI]}``; NaN for an unidentifiable parameter."""
        return {n: (float(v) if ok else math.nan)
                for n, v, ok in zip(self.names, self.estimate, self.identifiable_mask)}

    @property
    def std(self) -> dict:
        """``{name: standard deviation [SI]}`` from the Gauss-Newton covariance; NaN if unidentifiable."""
        d = np.sqrt(np.clip(np.diag(self.covariance), 0.0, None))
        return {n: (float(s) if ok else math.nan) for n, s, ok in zip(self.names, d, self.identifiable_mask)}

    @property
    def interval(self) -> dict:
        """``{name: (lower, upper)}``: estimate -+ 1.96 standard deviations (95 %, normal)."""
        v, s = self.values, self.std
        return {n: (v[n] - Z95 * s[n], v[n] + Z95 * s[n]) for n in self.names}

    @property
    def identifiable(self) -> dict:
        """``{name: bool}`` from the rank test."""
        return {n: bool(ok) for n, ok in zip(self.names, self.identifiable_mask)}

    @property
    def correlation(self) -> np.ndarray:
        """Correlation matrix of the estimates (NaN where unidentifiable)."""
        d = np.sqrt(np.diag(self.covariance))
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.covariance / np.outer(d, d)

    def unidentifiable_directions(self) -> list[dict]:
        """Each null-space singular vector as ``{parameter: component}`` (components above
        :data:`NULL_COMPONENT`, relative units ``d p_j / scale_j``)."""
        out = []
        for k in range(self.null_vectors.shape[1]):
            v = self.null_vectors[:, k]
            v = v * np.sign(v[np.argmax(np.abs(v))])
            out.append({n: float(c) for n, c in zip(self.names, v) if abs(c) > NULL_COMPONENT})
        return out

    def table(self) -> list[dict]:
        """One row per parameter: name, unit, start, estimate, std, lower, upper (95 %),
        identifiable (bool)."""
        v, s, iv, ok = self.values, self.std, self.interval, self.identifiable
        return [{"parameter": n, "unit": u, "start": float(st), "estimate": v[n], "std": s[n],
                 "lower": iv[n][0], "upper": iv[n][1], "identifiable": ok[n]}
                for n, u, st in zip(self.names, self.units, self.start)]

    def to_dict(self) -> dict:
        """A JSON-ready summary (NaN written as null)."""
        def clean(x):
            if isinstance(x, float) and not math.isfinite(x):
                return None
            if isinstance(x, dict):
                return {k: clean(v) for k, v in x.items()}
            if isinstance(x, (list, tuple)):
                return [clean(v) for v in x]
            return x

        return clean({"model": self.model, "parameters": self.table(), "rank": int(self.rank),
                      "n_parameters": len(self.names), "rank_tol": self.rank_tol, "max_rel_std": self.max_rel_std,
                      "singular_values": [float(s) for s in self.singular_values],
                      "unidentifiable_directions": self.unidentifiable_directions(),
                      "residual_rms": {k: float(v) for k, v in self.residual_rms.items()},
                      "cost": float(self.cost), "n_residuals": int(self.n_residuals),
                      "status": self.status, "success": bool(self.success),
                      "iterations": int(self.iterations), "solve_time_s": float(self.solve_time)})

    def to_json(self) -> str:
        """:meth:`to_dict` as JSON text."""
        return json.dumps(self.to_dict(), indent=1)


# ------------------------------------------------------------------------------------------------
# input checking
# ------------------------------------------------------------------------------------------------

def _run_label(i: int, run: Mapping) -> str:
    return f"run {i}" + (f" ('{run['name']}')" if isinstance(run, Mapping) and "name" in run else "")


def _check_runs(cm: CompiledModel, runs, measured: list[str], steady: bool = False) -> list[dict]:
    if isinstance(runs, Mapping):
        runs = [runs]
    runs = list(runs)
    if not runs:
        raise CamberError("runs: at least one run is needed")
    out = []
    for i, run in enumerate(runs):
        where = _run_label(i, run)
        if not isinstance(run, Mapping):
            raise CamberError(f"{where}: expected a dict with 't', 'inputs', 'measurements'")
        for key in ("t", "measurements"):
            if key not in run:
                raise CamberError(f"{where}: missing '{key}'")
        t = np.asarray(run["t"], float).ravel()
        if t.size < 2 or not np.all(np.isfinite(t)) or not np.all(np.diff(t) > 0):
            raise CamberError(f"{where}: 't' must hold at least two finite, increasing times")
        U = np.zeros((cm.n_inputs, t.size))
        for name, val in dict(run.get("inputs") or {}).items():
            if name not in cm.input_names:
                raise one_of("input", name, cm.input_names, context=f"{where}, model '{cm.name}'", sort=False)
            arr = np.asarray(val, float)
            if arr.ndim == 0:
                arr = np.full(t.size, float(arr))
            if arr.shape != t.shape:
                raise CamberError(f"{where}: input '{name}' has {arr.size} samples for {t.size} times")
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                raise CamberError(f"{where}: input '{name}' is not finite at sample {bad[0]} (t = {t[bad[0]]:.6g} s)")
            U[cm.input_names.index(name)] = arr
        meas = dict(run["measurements"])
        Y = np.zeros((len(measured), t.size))
        for j, name in enumerate(measured):
            if name not in meas:
                raise CamberError(f"{where}: measured signal '{name}' missing from its measurements "
                                  f"(given: {', '.join(meas) or 'none'})")
            arr = np.asarray(meas[name], float).ravel()
            if arr.shape != t.shape:
                raise CamberError(f"{where}: measurement '{name}' has {arr.size} samples for {t.size} times")
            bad = np.flatnonzero(~np.isfinite(arr))
            if bad.size:
                raise CamberError(f"{where}: measurement '{name}' is NaN or infinite at sample {bad[0]} "
                                  f"(t = {t[bad[0]]:.6g} s)")
            Y[j] = arr
        is_steady = bool(run.get("steady", steady))
        if is_steady:
            # a steady run holds its inputs: one equilibrium explains every sample
            dev = np.max(np.abs(U - U[:, :1]), axis=1)
            tol = 1e-9 * np.maximum(1.0, np.abs(U[:, 0]))
            bad = np.flatnonzero(dev > tol)
            if bad.size:
                raise CamberError(f"{where}: a steady run needs constant inputs, but '{cm.input_names[bad[0]]}' "
                                  f"varies by {dev[bad[0]]:.3g}")
        out.append({"t": t, "U": U, "Y": Y, "x0": run.get("x0"), "where": where, "steady": is_steady})
    return out


def _sigmas(measured: list[str], sigma) -> np.ndarray:
    if isinstance(sigma, Mapping):
        for k in sigma:
            if k not in measured:
                raise one_of("measured signal", k, measured, context="sigma", sort=False)
        missing = [m for m in measured if m not in sigma]
        if missing:
            raise CamberError(f"sigma: no standard deviation for measured signal '{missing[0]}'")
        s = np.array([float(sigma[m]) for m in measured])
    elif np.ndim(sigma) == 0:
        s = np.full(len(measured), float(sigma))
    else:
        s = np.asarray(sigma, float).ravel()
        if s.size != len(measured):
            raise CamberError(f"sigma: {s.size} values for {len(measured)} measured signals")
    bad = [m for m, v in zip(measured, s) if not (np.isfinite(v) and v > 0)]
    if bad:
        raise CamberError(f"sigma: the standard deviation of '{bad[0]}' must be positive and finite")
    return s


# ------------------------------------------------------------------------------------------------
# the model pieces
# ------------------------------------------------------------------------------------------------

def _sym(cm: CompiledModel):
    return ca.SX if cm.rhs.is_a("SXFunction") else ca.MX


def relevant_states(cm: CompiledModel, measured: Sequence[str]) -> list[int]:
    """Indices of the states that a measured signal depends on, directly or through the dynamics.

    Start from the measured states and the states the measured outputs depend on (sparsity of
    d outputs / d x), then add every state on which the rate of a retained state depends
    (sparsity of d x' / d x) until nothing changes.

    Parameters
    ----------
    cm : CompiledModel
    measured : sequence of str
        State or output names.

    Returns
    -------
    list of int
        State indices, in the model's order.
    """
    S = _sym(cm)
    x, u, p = S.sym("x", cm.n_states), S.sym("u", cm.n_inputs), S.sym("p", cm.n_params)
    dyn = ca.jacobian(cm.rhs(x, u, p), x).sparsity()
    keep = set()
    out_rows = [cm.output_names.index(m) for m in measured if m not in cm.state_names]
    if out_rows:
        y = cm.outputs(x, u, p)
        jy = ca.jacobian(ca.vertcat(*[y[i] for i in out_rows]), x).sparsity()
        keep |= {int(c) for c in jy.get_col()}
    keep |= {cm.state_names.index(m) for m in measured if m in cm.state_names}
    rows, cols = np.array(dyn.get_triplet()[0], int), np.array(dyn.get_triplet()[1], int)
    while True:
        add = {int(c) for r, c in zip(rows, cols) if r in keep} - keep
        if not add:
            return sorted(keep)
        keep |= add


def _reduced_functions(cm: CompiledModel, keep: list[int], measured: list[str], substeps: int, fill: np.ndarray):
    """SX/MX Functions on the retained states: one sample interval ``S(x, u0, u1, p, dt)`` (RK4
    substeps, inputs linear), the measured signals ``Y(x, u, p)`` and the retained states' rates
    ``F(x, u, p)`` (the steady-state residual of a steady run)."""
    S = _sym(cm)
    nr = len(keep)
    xr, u0, u1 = S.sym("x", nr), S.sym("u0", cm.n_inputs), S.sym("u1", cm.n_inputs)
    p, dt = S.sym("p", cm.n_params), S.sym("dt")
    embed = np.zeros((cm.n_states, nr))
    embed[keep, np.arange(nr)] = 1.0
    other = np.array(fill, float).copy()
    other[keep] = 0.0

    def full(z):
        return ca.mtimes(ca.DM(embed), z) + ca.DM(other)

    def f(z, uu):
        return cm.rhs(full(z), uu, p)[keep]

    h = dt / substeps
    x = xr
    for j in range(substeps):
        # inputs at the start, middle and end of the substep, linear between the samples
        ua = u0 + (j / substeps) * (u1 - u0)
        um = u0 + ((j + 0.5) / substeps) * (u1 - u0)
        ub = u0 + ((j + 1) / substeps) * (u1 - u0)
        # classical RK4, as camber.codegen.integrators.step_function('rk4')
        k1 = f(x, ua)
        k2 = f(x + h / 2 * k1, um)
        k3 = f(x + h / 2 * k2, um)
        k4 = f(x + h * k3, ub)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    step = ca.Function("sample_step", [xr, u0, u1, p, dt], [x], ["x", "u0", "u1", "p", "dt"], ["xf"])
    u = S.sym("u", cm.n_inputs)
    need_out = any(m not in cm.state_names for m in measured)
    y_all = cm.outputs(full(xr), u, p) if need_out else None
    ys = []
    for m in measured:
        if m in cm.state_names:
            ys.append(full(xr)[cm.state_names.index(m)])
        else:
            ys.append(y_all[cm.output_names.index(m)])
    meas = ca.Function("measured", [xr, u, p], [ca.vertcat(*ys)], ["x", "u", "p"], ["y"])
    rate = ca.Function("rate", [xr, u, p], [f(xr, u)], ["x", "u", "p"], ["xdot"])
    if S is ca.MX:
        return step, meas, rate
    return step.expand() if not step.is_a("SXFunction") else step, meas, rate


def _segments(n_intervals: int, N: int | None) -> list[tuple[int, int]]:
    """Shooting intervals as (first sample, number of sample intervals); nodes at samples."""
    if N is None or N >= n_intervals:
        return [(k, 1) for k in range(n_intervals)]
    if N < 1:
        raise CamberError(f"N: the number of shooting intervals must be at least 1, got {N}")
    edges = np.unique(np.round(np.linspace(0, n_intervals, N + 1)).astype(int))
    return [(int(a), int(b - a)) for a, b in zip(edges[:-1], edges[1:])]


def _initial_guess(cm: CompiledModel, run: dict, p0: np.ndarray, substeps: int) -> np.ndarray:
    """States at every sample from a forward simulation with the start parameters (the given x0
    or the model's static equilibrium, overridden by a dict), else x0 held."""
    from camber.codegen.simulate import simulate

    x0 = run["x0"]
    inputs = {n: run["U"][i] for i, n in enumerate(cm.input_names)}
    try:
        res = simulate(cm, run["t"], inputs, x0=x0, params=p0, substeps=substeps)
        return np.vstack([res.data[n] for n in cm.state_names])
    except CamberError:
        if x0 is None or isinstance(x0, (str, Mapping)):
            from camber.codegen.simulate import _initial_state

            x = _initial_state(cm, x0, run["U"][:, 0], p0)
        else:
            x = np.asarray(x0, float).ravel()
        return np.repeat(x[:, None], run["t"].size, axis=1)


# ------------------------------------------------------------------------------------------------
# estimation
# ------------------------------------------------------------------------------------------------

def estimate(cm: CompiledModel, runs, parameters: Sequence[str], measured: Sequence[str], sigma, *,
             N: int | None = None, substeps: int = 2, params=None, start: Mapping[str, float] | None = None,
             bounds: Mapping[str, tuple[float, float]] | None = None, hessian: str = "gauss-newton",
             rank_tol: float = RANK_TOL, max_rel_std: float = MAX_REL_STD, tol: float = 1e-10, max_iter: int = 200,
             steady: bool = False, verbose: bool = False) -> EstimationResult:
    """Estimate parameters of a compiled model from measured runs by multiple shooting.

    Parameters
    ----------
    cm : CompiledModel
        E.g. ``camber.compiled('single_track', tyre_model='linear')[0]``.
    runs : dict or list of dict
        Each ``{"t": array [s], "inputs": {input name: array sampled at t | constant} (SI; missing
        inputs are 0), "measurements": {signal name: array sampled at t}, "x0": optional}``.
        ``x0`` (a full state vector, a ``{state: value}`` dict over the static equilibrium, or
        None for the equilibrium) only starts the guess: the initial state is estimated too.
        All runs share the parameters.
    parameters : sequence of str
        Model parameters to estimate (:attr:`CompiledModel.parameter_names`).
    measured : sequence of str
        Signals fitted: state or output names of the model (a state wins on a clash).
    sigma : float, sequence or dict
        Standard deviation of each measured signal's noise [signal unit]; the residuals are
        divided by it.
    N : int, optional
        Shooting intervals per run (nodes at samples, spread evenly); default one per sample
        interval.
    substeps : int
        RK4 steps per sample interval (match the data's simulation for exact recovery).
    params : dict, optional
        Values [SI] of the parameters *not* estimated (default the model's defaults).
    start : dict, optional
        Start values [SI] of the estimated parameters (default from ``params``/defaults); also
        their scales (decision variable = value / |start|, or value where start is 0).
    bounds : dict, optional
        ``{name: (lower, upper)}`` [SI] on estimated parameters.
    hessian : {'gauss-newton', 'exact'}
    rank_tol : float
        Relative singular-value threshold of the identifiability test (default 1e-7).
    max_rel_std : float
        Practical identifiability: a direction whose relative standard deviation ``1 / s_i``
        exceeds this (default 1: 100 % of the start values) counts as unidentifiable too.
    tol : float
        IPOPT tolerance.
    max_iter : int
    steady : bool
        Treat every run as a steady state (a run's own ``"steady"`` key overrides): its inputs
        must be constant, and its retained states are one vector ``x_r`` on the equilibrium
        ``F(x_r, u_r, p) = 0`` (the retained states' rates; an equality constraint) that predicts
        every sample, in place of the shooting nodes.  The steady state then follows from the
        parameters (no free initial state), which is what a steady circle measures.
    verbose : bool
        Print IPOPT's iteration log.

    Returns
    -------
    EstimationResult

    Raises
    ------
    CamberError
        One line naming the run and the signal, input or parameter: an unknown parameter or
        measured signal, a measured signal missing from a run, NaN in the data, a bad sigma.
    """
    parameters, measured = list(parameters), list(measured)
    if not parameters:
        raise CamberError("parameters: name at least one parameter to estimate")
    for name in parameters:
        if name not in cm.parameter_names:
            raise one_of("parameter", name, cm.parameter_names, context=f"model '{cm.name}'", sort=False)
    if len(set(parameters)) != len(parameters):
        raise CamberError("parameters: a parameter is named twice")
    if not measured:
        raise CamberError("measured: name at least one measured signal")
    for name in measured:
        if name not in cm.state_names and name not in cm.output_names:
            raise one_of("measured signal (state or output)", name, list(cm.state_names) + list(cm.output_names),
                         context=f"model '{cm.name}'", sort=False)
    if hessian not in ("gauss-newton", "exact"):
        raise one_of("hessian", hessian, ("gauss-newton", "exact"))
    if int(substeps) < 1:
        raise CamberError(f"substeps: must be a positive integer, got {substeps}")
    substeps = int(substeps)
    sig = _sigmas(measured, sigma)
    data = _check_runs(cm, runs, measured, steady)

    p_fixed = cm.parameter_vector(params)
    idx = [cm.parameter_names.index(n) for n in parameters]
    p_start = p_fixed.copy()
    for k, v in dict(start or {}).items():
        if k not in parameters:
            raise one_of("estimated parameter", k, parameters, context="start", sort=False)
        p_start[cm.parameter_names.index(k)] = float(v)
    scale = np.array([abs(p_start[i]) if p_start[i] != 0 else 1.0 for i in idx])
    theta0 = p_start[idx] / scale
    lb_t, ub_t = np.full(len(idx), -np.inf), np.full(len(idx), np.inf)
    for k, (lo, hi) in dict(bounds or {}).items():
        if k not in parameters:
            raise one_of("estimated parameter", k, parameters, context="bounds", sort=False)
        j = parameters.index(k)
        lb_t[j], ub_t[j] = float(lo) / scale[j], float(hi) / scale[j]

    keep = relevant_states(cm, measured)
    guesses = [_initial_guess(cm, r, p_start, substeps) for r in data]
    fill = guesses[0][:, 0]
    step, meas, rate = _reduced_functions(cm, keep, measured, substeps, fill)
    nr = len(keep)
    # state scales: the largest magnitude in the guess (floor 1e-3 of the overall scale)
    xs = np.max(np.abs(np.hstack([g[keep] for g in guesses])), axis=1)
    xs = np.maximum(xs, 1e-3 * max(float(np.max(xs)), 1.0))
    for j, m in enumerate(measured):       # measured states: at least their noise level
        if m in cm.state_names and cm.state_names.index(m) in keep:
            r = keep.index(cm.state_names.index(m))
            xs[r] = max(xs[r], sig[j])

    # --- decision variables: scaled node states of every run, then theta ----------------------
    theta = ca.MX.sym("theta", len(idx))
    P = ca.DM(p_fixed)
    sel = np.zeros((cm.n_params, len(idx)))
    sel[idx, np.arange(len(idx))] = scale
    mask = np.ones(cm.n_params)
    mask[idx] = 0.0
    p_expr = ca.DM(p_fixed * mask) + ca.mtimes(ca.DM(sel), theta)
    Xs = ca.DM(xs)
    w_nodes, w0_nodes, res, gaps, layout = [], [], [], [], []
    for r, run in enumerate(data):
        t, U, Y = run["t"], run["U"], run["Y"]
        if run["steady"]:
            # one state vector for the whole run, on the equilibrium F(x, u, p) = 0 of its inputs
            Wn = ca.MX.sym(f"x_run{r}", nr, 1)
            Xn = Wn * Xs
            w_nodes.append(Wn)
            x_ss = _steady_guess(rate, guesses[r][keep][:, -1], U[:, 0], p_start)
            w0_nodes.append(x_ss / xs)
            layout.append((1, [0], True))
            gaps.append(rate(Xn, U[:, 0], p_expr) / Xs)                    # equilibrium, scaled [1/s]
            Ypred = ca.repmat(meas(Xn, U[:, 0], p_expr), 1, t.size)
            res.append(ca.vec((Ypred - ca.DM(Y)) / ca.repmat(ca.DM(sig), 1, t.size)))
            continue
        segs = _segments(t.size - 1, N)
        node_samples = [a for a, _ in segs] + [t.size - 1]
        Wn = ca.MX.sym(f"x_run{r}", nr, len(node_samples))
        Xn = Wn * ca.repmat(Xs, 1, len(node_samples))
        w_nodes.append(ca.vec(Wn))
        w0_nodes.append((guesses[r][keep][:, node_samples] / xs[:, None]).ravel(order="F"))
        layout.append((len(node_samples), node_samples, False))
        Xsamples = [None] * t.size
        for i, k in enumerate(node_samples):
            Xsamples[k] = Xn[:, i]
        dt = np.diff(t)
        # group the shooting intervals by length: one mapaccum per length, mapped over intervals
        for L in sorted({L for _, L in segs}):
            which = [i for i, (_, Li) in enumerate(segs) if Li == L]
            grp = _segment_function(step, L).map(len(which))
            ks = np.array([[segs[i][0] + j for j in range(L)] for i in which])     # (n, L) sample idx
            U0 = np.hstack([U[:, ks[q]] for q in range(len(which))])
            U1 = np.hstack([U[:, ks[q] + 1] for q in range(len(which))])
            DT = np.hstack([dt[ks[q]] for q in range(len(which))])[None, :]
            X0 = ca.horzcat(*[Xn[:, i] for i in which])
            Xend = grp(X0, U0, U1, p_expr, DT)                             # nr x (n L)
            for q, i in enumerate(which):
                block = Xend[:, q * L:(q + 1) * L]
                for j in range(L - 1):
                    Xsamples[segs[i][0] + j + 1] = block[:, j]
                gaps.append((block[:, L - 1] - Xn[:, i + 1]) / Xs)      # continuity, scaled
        Xall = ca.horzcat(*Xsamples)
        ymap = meas.map(t.size)
        Ypred = ymap(Xall, U, p_expr)
        res.append(ca.vec((Ypred - ca.DM(Y)) / ca.repmat(ca.DM(sig), 1, t.size)))
    w = ca.vertcat(*w_nodes, theta)
    e = ca.vertcat(*res)
    g = ca.vertcat(*gaps)
    f = 0.5 * ca.sumsqr(e)
    n_nodes_total = sum(v.numel() for v in w_nodes)
    w0 = np.concatenate(w0_nodes + [theta0])
    lbw = np.concatenate([np.full(n_nodes_total, -np.inf), lb_t])
    ubw = np.concatenate([np.full(n_nodes_total, np.inf), ub_t])

    # --- solve -----------------------------------------------------------------------------------
    opts = {"ipopt.tol": tol, "ipopt.max_iter": int(max_iter), "ipopt.print_level": 5 if verbose else 0,
            "print_time": bool(verbose), "ipopt.sb": "yes"}
    Jsym = ca.jacobian(e, w)
    if hessian == "gauss-newton":
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.numel())
        pp = ca.MX.sym("p", 0)
        H = lam_f * ca.triu(ca.mtimes(Jsym.T, Jsym))
        opts["hess_lag"] = ca.Function("nlp_hess_l", {"x": w, "p": pp, "lam_f": lam_f, "lam_g": lam_g,
                                                      "triu_hess_gamma_x_x": H},
                                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    solver = ca.nlpsol("estimation", "ipopt", {"x": w, "f": f, "g": g}, opts)
    tic = time.perf_counter()
    sol = solver(x0=w0, lbx=lbw, ubx=ubw, lbg=0.0, ubg=0.0)
    solve_time = time.perf_counter() - tic
    stats = solver.stats()
    w_opt = np.array(sol["x"]).ravel()

    # --- statistics: reduced Gauss-Newton problem ------------------------------------------------
    jac = ca.Function("estimation_jacobians", [w], [Jsym, ca.jacobian(g, w), e])
    Jn, Gn, en = jac(w_opt)
    J, G = ca.sparsify(Jn), ca.sparsify(Gn)       # CasADi sparse matrices (scipy is not a core dependency)
    en = np.array(en).ravel()
    ind = []                                   # independent: first node of each run, then theta
    off = 0
    for (nn, _, steady_run) in layout:
        if not steady_run:                     # a steady run's state follows from theta
            ind.extend(range(off, off + nr))
        off += nn * nr
    ind.extend(range(n_nodes_total, w.numel()))
    ind = np.array(ind)
    dep = np.setdiff1d(np.arange(w.numel()), ind)
    if dep.size:
        Z = -np.array(ca.solve(G[:, dep.tolist()], ca.densify(G[:, ind.tolist()]), "qr"))   # sparse QR
        Z = Z.reshape(dep.size, ind.size)
        Jr = np.array(ca.densify(J[:, ind.tolist()])) + np.array(ca.mtimes(J[:, dep.tolist()], ca.DM(Z)))
    else:
        Jr = np.array(ca.densify(J[:, ind.tolist()]))
    n_x0 = ind.size - len(idx)
    Jx, Jt = Jr[:, :n_x0], Jr[:, n_x0:]
    if n_x0:   # project the initial-state directions out (nuisance parameters)
        Q, Rx = np.linalg.qr(Jx)
        keep_q = np.abs(np.diag(Rx)) > 1e-12 * max(float(np.max(np.abs(np.diag(Rx)))), 1e-300)
        Q = Q[:, keep_q]
        Sens = Jt - Q @ (Q.T @ Jt)
    else:
        Sens = Jt
    _, sv, Vt = np.linalg.svd(Sens, full_matrices=False)
    rank = int(np.sum((sv > rank_tol * sv[0]) & (sv * max_rel_std > 1.0))) if sv.size and sv[0] > 0 else 0
    null = Vt[rank:].T
    ident = np.linalg.norm(null, axis=1) <= NULL_COMPONENT if null.size else np.ones(len(idx), bool)
    pinv = (Vt[:rank].T / sv[:rank] ** 2) @ Vt[:rank]
    cov = pinv * np.outer(scale, scale)
    cov[~ident, :] = np.nan
    cov[:, ~ident] = np.nan

    # --- residuals and trajectories --------------------------------------------------------------
    theta_opt = w_opt[n_nodes_total:]
    p_opt = p_fixed * mask + sel @ theta_opt
    rms, states_out, off = {}, [], 0
    n_res = en.size
    E = []
    start_res = 0
    for r, run in enumerate(data):
        n = run["t"].size * len(measured)
        E.append(en[start_res:start_res + n].reshape(run["t"].size, len(measured)).T)
        start_res += n
    Eall = np.hstack(E)
    for j, m in enumerate(measured):
        rms[m] = float(np.sqrt(np.mean((Eall[j] * sig[j]) ** 2)))
    rms["normalised"] = float(np.sqrt(np.mean(en ** 2)))
    for r, run in enumerate(data):
        xr = _trajectory(step, w_opt, off, layout[r], run, p_opt, nr, xs)
        states_out.append({cm.state_names[k]: xr[i] for i, k in enumerate(keep)})
        off += layout[r][0] * nr
    return EstimationResult(
        model=cm.name, names=parameters,
        units=[(cm.parameter_units[i] if cm.parameter_units and cm.parameter_units[i] else "") for i in idx],
        start=p_start[idx].copy(), estimate=p_opt[idx].copy(), covariance=cov, identifiable_mask=ident,
        rank=rank, singular_values=sv, null_vectors=null, rank_tol=float(rank_tol),
        max_rel_std=float(max_rel_std), residual_rms=rms,
        cost=float(sol["f"]), n_residuals=int(n_res), states=states_out, status=str(stats.get("return_status")),
        success=bool(stats.get("success")), iterations=int(stats.get("iter_count", 0)), solve_time=solve_time)


def _steady_guess(rate: ca.Function, x: np.ndarray, u: np.ndarray, p: np.ndarray, iterations: int = 30) -> np.ndarray:
    """The equilibrium ``F(x, u, p) = 0`` of the retained states near ``x`` by Newton's method with
    a backtracking line search (exact Jacobian); ``x`` itself when it does not converge (the NLP
    then starts off its constraint and closes it)."""
    xs = ca.MX.sym("x", rate.size1_in(0))
    fj = ca.Function("rate_jac", [xs], [rate(xs, u, p), ca.jacobian(rate(xs, u, p), xs)])
    x0 = np.asarray(x, float).copy()
    x = x0.copy()
    for _ in range(iterations):
        F, J = (np.array(v) for v in fj(x))
        F = F.ravel()
        n0 = np.linalg.norm(F)
        if not np.isfinite(n0):
            return x0
        if n0 < 1e-12 * max(1.0, np.linalg.norm(x)):
            return x
        try:
            dx = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            return x0
        a = 1.0
        while a > 1e-4:
            xn = x + a * dx
            n1 = np.linalg.norm(np.array(fj(xn)[0]).ravel())
            if np.isfinite(n1) and n1 < (1 - 1e-4 * a) * n0:
                break
            a *= 0.5
        else:
            return x if np.linalg.norm(F) < np.linalg.norm(np.array(fj(x0)[0]).ravel()) else x0
        x = xn
    return x


def _segment_function(step: ca.Function, L: int) -> ca.Function:
    """``seg(x, U0, U1, p, DT)``: L sample intervals chained (mapaccum), states after each."""
    acc = step.mapaccum(f"acc{L}", L)
    S = ca.MX
    x = S.sym("x", step.size1_in(0))
    U0, U1 = S.sym("U0", step.size1_in(1), L), S.sym("U1", step.size1_in(2), L)
    p, DT = S.sym("p", step.size1_in(3)), S.sym("DT", 1, L)
    X = acc(x, U0, U1, ca.repmat(p, 1, L), DT)
    return ca.Function(f"seg{L}", [x, U0, U1, p, DT], [X], ["x", "U0", "U1", "p", "DT"], ["X"])


def _trajectory(step: ca.Function, w_opt, off: int, layout, run: dict, p, nr: int, xs) -> np.ndarray:
    """Retained states at every sample: each node, integrated to the samples before the next."""
    nn, node_samples, steady_run = layout
    X = w_opt[off:off + nn * nr].reshape(nn, nr).T * xs[:, None]
    t, U = run["t"], run["U"]
    if steady_run:
        return np.repeat(X[:, :1], t.size, axis=1)
    out = np.zeros((nr, t.size))
    for i, k in enumerate(node_samples):
        out[:, k] = X[:, i]
        if i + 1 < nn:
            x = X[:, i]
            for j in range(k, node_samples[i + 1] - 1):
                x = np.array(step(x, U[:, j], U[:, j + 1], p, t[j + 1] - t[j])).ravel()
                out[:, j + 1] = x
    return out
