"""Many simulations of one compiled model as one vectorised CasADi call.

The engine behind :func:`camber.sweep`.  For a fixed-step method the whole horizon of one case is
the model's lifted trajectory (:func:`camber.codegen.integrators.trajectory_function`, the
``mapaccum`` that :func:`camber.codegen.simulate.simulate` runs) followed by the outputs at every
sample; :func:`case_function` wraps both into one Function of ``(x0, U, Um, p, h)`` and
:func:`batch_simulate` maps it over the cases with CasADi's thread pool
(``Function.map(n, "thread", n_threads)``): parameters and initial states are per-case inputs,
input grids shared by every case are passed once (map's non-repeated inputs).  Optionally the
case Function is generated as C and built with the system compiler first (``native=True``).

The arithmetic is that of ``simulate`` step for step (same step function, same inputs at the
start, middle and end of each step, same decimation), so a case equals ``simulate`` on it to
rounding.  Divergence is checked as ``simulate`` checks it (:data:`DIVERGENCE_FACTOR`); a case
that diverges, or whose step exceeds the linear stability limit at its initial state, fails on
its own with the message ``simulate`` would give, and the other cases go on.

:func:`batch_equilibrium` is the static equilibrium of every case at once (the Newton iteration
of :func:`camber.symbolic.operating_point.static_equilibrium`, contact stage then full, with the
residual and its Jacobian mapped over the cases and the least-squares steps batched in NumPy).
"""

from __future__ import annotations

import math
import threading
import os
from dataclasses import dataclass

import casadi as ca
import numpy as np

from camber.codegen.compiled import CompiledModel
from camber.codegen.integrators import STABILITY_POLYNOMIALS, trajectory_function
from camber.codegen.simulate import CHUNK_STEPS, DIVERGENCE_FACTOR, _check_step, _divergence_error, _unbounded
from camber.symbolic.errors import CamberError

__all__ = ["MAPPED_METHODS", "BatchResult", "case_function", "batch_simulate", "batch_equilibrium",
           "default_threads"]

#: integration methods the mapped path runs (CVODES falls back to one ``simulate`` per case)
MAPPED_METHODS = ("rk4", "rk2", "euler", "semi-implicit")
#: bytes of trajectories one mapped call may hold (cases are blocked to stay under it)
BLOCK_BYTES = 64 * 2**20


#: lifted Functions kept per compiled model (mapped case functions, their buffers, batched Jacobians)
MEMO_SIZE = 32


_MEMO_LOCK = threading.Lock()


def _memo(cm: CompiledModel, key, build):
    """A Function built once per model and key (kept in ``cm.memo['camber.studies']``, at most
    :data:`MEMO_SIZE`, the oldest dropped first).  Thread-safe: tasks of one Dask worker run in
    threads and share the model."""
    with _MEMO_LOCK:
        store = cm.memo.setdefault("camber.studies", {})
        if key not in store:
            while len(store) >= MEMO_SIZE:
                store.pop(next(iter(store)))
            store[key] = build()
        return store[key]


def default_threads() -> int:
    """Cores this process may use (``sched_getaffinity``; else ``os.cpu_count()``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def case_function(cm: CompiledModel, method: str, n_steps: int, stride: int = 1, native: bool = False) -> ca.Function:
    """One case's whole run: ``Function(x0, U, Um, p, h) -> (X, Y)``.

    Parameters
    ----------
    cm : CompiledModel
    method : {'rk4', 'rk2', 'euler', 'semi-implicit'}
    n_steps : int
        Fixed steps of length ``h`` [s].
    stride : int
        Keep every ``stride``-th state (``simulate``'s ``substeps``); ``n_steps`` must be a multiple.
    native : bool
        Generate C for the Function and build it (cached on disk by the code's hash).

    Returns
    -------
    casadi.Function
        Inputs ``x0`` (n_states), ``U`` (n_inputs x (n_steps + 1): inputs at the step times),
        ``Um`` (n_inputs x n_steps: at the step midpoints), ``p`` (n_params), ``h`` [s]; outputs
        ``X`` (n_states x n_samples, the first column ``x0``) and ``Y`` (n_outputs x n_samples),
        ``n_samples = n_steps / stride + 1``.
    """
    if method not in MAPPED_METHODS:
        raise CamberError(f"mapped simulation: method '{method}' is not a fixed-step method "
                          f"({', '.join(MAPPED_METHODS)})")
    if n_steps < 1 or n_steps % stride:
        raise CamberError(f"mapped simulation: {n_steps} steps is not a positive multiple of the stride {stride}")
    base = cm.vm if cm.vm is not None else cm
    traj = trajectory_function(base, method, n_steps)
    nx, nu, npar = cm.n_states, cm.n_inputs, cm.n_params
    ns = n_steps // stride + 1
    x0 = ca.MX.sym("x0", nx)
    U = ca.MX.sym("U", nu, n_steps + 1)
    Um = ca.MX.sym("Um", nu, n_steps)
    p = ca.MX.sym("p", npar)
    h = ca.MX.sym("h")
    X = traj(x0, U[:, :n_steps], Um, U[:, 1:], p, h)
    keep = list(range(stride - 1, n_steps, stride))
    Xs = ca.horzcat(x0, X[:, keep])
    Us = U[:, list(range(0, n_steps + 1, stride))]
    outs = [Xs]
    if cm.output_names:
        outs.append(base.outputs.map(ns)(Xs, Us, p))
    else:
        outs.append(ca.MX(0, ns))
    name = f"{cm.name}_{method.replace('-', '_')}_case_{n_steps}_{stride}"
    F = ca.Function(name, [x0, U, Um, p, h], outs, ["x0", "U", "Um", "p", "h"], ["X", "Y"])
    if native:
        from camber.codegen.native import compile_function

        F = compile_function(F)
    return F


@dataclass
class BatchResult:
    """States, inputs and outputs of many cases on one time grid (SI).

    Attributes
    ----------
    t : numpy.ndarray
        Sample times [s] (n_samples).
    X, U, Y : numpy.ndarray
        n_cases x n_states (n_inputs, n_outputs) x n_samples; NaN rows for failed cases.
    errors : list of (str or None)
        Per case: None, or the one-line message of why it failed.
    """

    t: np.ndarray
    X: np.ndarray
    U: np.ndarray
    Y: np.ndarray
    errors: list

    def data(self, cm: CompiledModel, i: int) -> dict:
        """``{name: time history}`` of case ``i`` (states, inputs, outputs), as ``SimulationResult.data``."""
        out = {n: self.X[i, k] for k, n in enumerate(cm.state_names)}
        out.update({n: self.U[i, k] for k, n in enumerate(cm.input_names)})
        out.update({n: self.Y[i, k] for k, n in enumerate(cm.output_names)})
        return out


def _screen_steps(cm: CompiledModel, X0: np.ndarray, u_start: np.ndarray, P: np.ndarray, method: str,
                  h: float) -> np.ndarray:
    """Cases whose step may exceed the explicit method's linear stability limit at the initial state.

    Every case's Jacobian in one mapped call, its eigenvalues batched.  ``simulate`` refuses a step
    beyond the largest stable step along the ray of an eigenvalue, i.e. where the method's
    amplification ``|R(h lambda)|`` exceeds 1 (the stability regions of Euler, RK2 and RK4 meet each
    ray from the origin in one interval); a case is flagged when ``|R(h lambda)| > 1 - 1e-9`` for a
    non-zero eigenvalue, and ``simulate``'s own check then decides and words the message.
    """
    if method not in STABILITY_POLYNOMIALS:
        return np.zeros(X0.shape[0], bool)
    N, nx = X0.shape
    U0 = np.tile(u_start[:, None], (1, N)) if u_start.ndim == 1 else u_start.T
    jac = _memo(cm, ("sweep-jac", N), lambda: cm.jac_x.map(N))
    J = np.array(jac(X0.T, U0, P.T), float).reshape(nx, N, nx)
    A = np.transpose(J, (1, 0, 2))
    with np.errstate(all="ignore"):
        lam = np.linalg.eigvals(A)
        scale = np.max(np.abs(lam), axis=1, keepdims=True)
        z = h * lam
        R = sum(c * z ** k for k, c in enumerate(STABILITY_POLYNOMIALS[method]))
        amp = np.where(np.abs(lam) <= 1e-9 * scale, 0.0, np.abs(R))     # zero modes: left out, as simulate does
        worst = np.max(amp, axis=1)
    return ~(worst <= 1.0 - 1e-9)


def batch_simulate(cm: CompiledModel, t: np.ndarray, U: np.ndarray, Um: np.ndarray, X0: np.ndarray,
                   P: np.ndarray, method: str = "rk4", stride: int = 1, check: bool = True, native: bool = False,
                   threads: int | None = None, block: int | None = None) -> BatchResult:
    """Simulate every case with one mapped call per block of cases.

    Parameters
    ----------
    cm : CompiledModel
    t : numpy.ndarray
        Uniform sample times [s] (n_samples); the step is ``(t[-1] - t[0]) / n_steps`` with
        ``n_steps = (n_samples - 1) * stride``.
    U, Um : numpy.ndarray
        Inputs at the step times (n_inputs x (n_steps + 1)) and midpoints (n_inputs x n_steps), shared
        by every case; or per case with a leading case axis (n_cases x n_inputs x ...).  SI units.
    X0 : numpy.ndarray
        Initial states, n_cases x n_states.
    P : numpy.ndarray
        Parameter vectors, n_cases x n_params (SI).
    method : {'rk4', 'rk2', 'euler', 'semi-implicit'}
    stride : int
        Steps per sample interval (``simulate``'s ``substeps``).
    check : bool
        As ``simulate``'s: refuse a step beyond the linear stability limit at the initial state,
        and stop a case whose states diverge.  Such a case fails alone (its message in ``errors``).
    native : bool
        Run generated C (see :func:`case_function`).
    threads : int, optional
        Threads of CasADi's map (default: 1 for generated C, which then runs CasADi's serial map,
        measured faster than its thread map here; every core this process may use for the VM).
    block : int, optional
        Cases per mapped call (default: as many as fit in :data:`BLOCK_BYTES`).

    Returns
    -------
    BatchResult
    """
    t = np.asarray(t, float)
    X0 = np.atleast_2d(np.asarray(X0, float))
    P = np.atleast_2d(np.asarray(P, float))
    N = X0.shape[0]
    n = (t.size - 1) * stride
    if n > CHUNK_STEPS:
        raise CamberError(f"mapped simulation: {n} steps exceed {CHUNK_STEPS}; use the per-case loop")
    h = (t[-1] - t[0]) / n
    shared = np.ndim(U) == 2
    nx, nu, ny, ns = cm.n_states, cm.n_inputs, len(cm.output_names), t.size
    # default: generated C on one thread (CasADi's serial map; its thread map measured 1.3-2x slower
    # per case for generated code on 2 cores: benchmarks/bench_sweep.py), the VM on every core;
    # more cores for generated code come from more processes (Dask workers)
    threads = (1 if native else default_threads()) if threads is None else max(1, int(threads))
    per_case = 8.0 * ns * (2 * nx + 2 * ny + nu) + (0 if shared else 8.0 * nu * (2 * n + 1) * 2)
    B = int(block) if block else int(max(1, min(N, BLOCK_BYTES // max(per_case, 1.0))))
    B = max(1, min(B, N))
    key = ("sweep-case", method, n, stride, bool(native))
    F = _memo(cm, key, lambda: case_function(cm, method, n, stride, native))
    Xout = np.empty((N, nx, ns))
    Yout = np.empty((N, ny, ns))
    Uout = np.empty((N, nu, ns))
    errors: list = [None] * N
    u_start = U[:, 0] if shared else U[:, :, 0]
    for i in np.flatnonzero(~np.all(np.isfinite(X0), axis=1)):
        errors[i] = f"simulation of '{cm.name}': the initial state is not finite"
    X0 = np.where(np.isfinite(X0), X0, 0.0)
    flagged = _screen_steps(cm, X0, u_start, P, method, h) if check else np.zeros(N, bool)
    for i in np.flatnonzero(flagged):
        if errors[i] is not None:
            continue
        try:
            _check_step(cm, X0[i], u_start if shared else u_start[i], P[i], method, h)
        except CamberError as exc:
            errors[i] = str(exc)
    if shared:
        Uout[:] = U[None, :, ::stride]
        Uc, Umc = np.ascontiguousarray(U.T), np.ascontiguousarray(Um.T)      # column-major nu x n
    else:
        Uout[:] = U[:, :, ::stride]
    hc = np.array([h], float)
    for start in range(0, N, B):
        idx = np.arange(start, min(N, start + B))
        b = idx.size
        reduce_in = [1, 2, 4] if shared else [4]        # shared inputs: U, Um (when shared) and h
        nt = min(threads, b)
        # one thread: CasADi's serial map (its thread map costs 1.5-2x more per case on one thread)
        fb = F if b == 1 else _memo(cm, key + ("map", b, nt, shared), lambda: F.map(
            f"{F.name()}_map{b}", "serial", b, reduce_in, []) if nt == 1 else F.map(
            f"{F.name()}_map{b}", "thread", b, reduce_in, [], {"max_num_threads": nt}))
        if shared:
            args_u = (Uc, Umc)
        else:   # case after case along the columns: (nu x (n+1) b) column-major is ((n+1) b) x nu row-major
            args_u = (np.ascontiguousarray(U[idx].transpose(0, 2, 1).reshape(-1, nu)),
                      np.ascontiguousarray(Um[idx].transpose(0, 2, 1).reshape(-1, nu)))
        # an evaluation buffer holds its inputs and outputs: one per thread, so concurrent tasks of
        # a multi-threaded worker never share one
        handle = _memo(cm, key + ("buffer", b, min(threads, b), shared, threading.get_ident()), lambda: _buffer(fb))
        Xb, Yb = _call(handle, [np.ascontiguousarray(X0[idx]), *args_u, np.ascontiguousarray(P[idx]), hc],
                       [(b * ns, nx), (b * ns, ny)])
        Xout[idx] = Xb.reshape(b, ns, nx).transpose(0, 2, 1)
        if ny:
            Yout[idx] = Yb.reshape(b, ns, ny).transpose(0, 2, 1)
    if check or not np.all(np.isfinite(Xout)):
        _mark_divergence(cm, t, stride, Xout, Yout, X0, u_start, P, method, h, errors, check)
    for i, e in enumerate(errors):
        if e is not None:
            Xout[i] = np.nan
            Yout[i] = np.nan
    return BatchResult(t, Xout, Uout, Yout, errors)


def _buffer(f: ca.Function):
    """``(f, buffer, run)``: CasADi's zero-copy evaluation handle of ``f`` (None without the API)."""
    try:
        buf, run = f.buffer()
    except (AttributeError, RuntimeError):     # pragma: no cover - CasADi without the buffer API
        return f, None, None
    return f, buf, run


def _call(handle, args: list, shapes: list) -> list:
    """Evaluate a :func:`_buffer` handle on NumPy arrays without DM copies.

    Each argument and result is a C-contiguous array whose memory is the dense column-major
    matrix CasADi expects (an ``m x n`` matrix is an ``(n, m)`` row-major array); ``shapes`` are
    those ``(n, m)`` of the results.
    """
    f, buf, run = handle
    outs = [np.empty(sh) for sh in shapes]
    if buf is None:                            # pragma: no cover
        res = f(*[ca.DM(a.T) if a.ndim == 2 else ca.DM(a) for a in args])
        res = res if isinstance(res, (tuple, list)) else [res]
        return [np.array(r, float).T.reshape(sh) for r, sh in zip(res, shapes)]
    for i, a in enumerate(args):
        buf.set_arg(i, memoryview(a))
    for i, o in enumerate(outs):
        buf.set_res(i, memoryview(o))
    run()
    return outs


def _mark_divergence(cm, t, stride, X, Y, X0, u_start, P, method, h, errors, check: bool) -> None:
    """Per case, ``simulate``'s divergence check (vectorised screen, exact message per failed case)."""
    bounded = np.array([not _unbounded(cm, n) for n in cm.state_names], bool)
    scale = np.max(np.abs(X0[:, bounded]), axis=1, initial=0.0) if bounded.any() else np.zeros(X0.shape[0])
    bound = DIVERGENCE_FACTOR * np.maximum(scale, 0.1)
    Xs = X[:, :, 1:]
    with np.errstate(invalid="ignore"):
        dev = np.max(np.abs(Xs - X0[:, :, None]), axis=2)          # NaN propagates: a non-finite state
        bad = ~np.isfinite(dev)
        if check:
            bad |= (dev > bound[:, None]) & bounded[None, :]
    bad = bad.any(axis=1)
    times = t[1:]
    shared = u_start.ndim == 1
    for i in np.flatnonzero(bad):
        if errors[i] is not None:
            continue
        err = _divergence_error(cm, Xs[i], times, X0[i], u_start if shared else u_start[i], P[i], method, h) \
            if check else None
        if err is None:
            err = CamberError(f"simulation of '{cm.name}' with '{method}' diverged (non-finite states); "
                              "reduce the time step or use 'semi-implicit' or 'cvodes'")
        errors[i] = str(err)


def batch_equilibrium(cm: CompiledModel, u: np.ndarray, P: np.ndarray, tol: float = 1e-10) -> tuple[np.ndarray, list]:
    """Static equilibrium of every case at once.

    The iteration of :func:`camber.symbolic.operating_point.static_equilibrium` (which
    :meth:`CompiledModel.static_equilibrium` runs for one case): the unknowns are the coordinates
    q and the auxiliary states z (speeds zero); first with every unilateral contact held closed
    (``contact_forcing``), then the full forcing from there; Newton steps of minimum norm
    (least squares, batched ``numpy.linalg.pinv``), stopping per case when the step falls below
    ``tol (1 + max |v|)``; the residual must fall to 1e-8 of its largest value.

    Parameters
    ----------
    cm : CompiledModel
    u : numpy.ndarray
        Inputs, n_inputs (shared) or n_cases x n_inputs (SI).
    P : numpy.ndarray
        n_cases x n_params (SI).
    tol : float

    Returns
    -------
    (numpy.ndarray, list)
        States n_cases x n_states, and per case None or the error message of a case that did not
        converge (its row NaN).
    """
    P = np.atleast_2d(np.asarray(P, float))
    N = P.shape[0]
    nq, nv = cm.n_coordinates, cm.n_speeds
    nz = cm.n_states - nq - nv
    m = nq + nz
    key = ("sweep-equilibrium", N)

    def build():
        vs = ca.SX.sym("v", m)
        us = ca.SX.sym("u", cm.n_inputs)
        ps = ca.SX.sym("p", cm.n_params)
        x_sx = ca.vertcat(vs[:nq], ca.DM.zeros(nv), vs[nq:])
        fns = {}
        for which, name in (("contact", "contact_forcing"), ("full", "forcing")):
            r = cm.functions[name](x_sx, us, ps)
            fns[which] = ca.Function("fj", [vs, us, ps], [r, ca.jacobian(r, vs)]).map(N)
        return fns

    fns = _memo(cm, key, build)
    U = np.asarray(u, float)
    U = np.tile(U.reshape(-1, 1), (1, N)) if U.ndim == 1 else U.T
    Pt = ca.DM(P.T)
    Ud = ca.DM(U)
    nr = nv + nz

    def residual(V, which):
        r, J = fns[which](ca.DM(V.T), Ud, Pt)
        r = np.array(r, float).reshape(nr, N).T
        J = np.array(J, float).reshape(nr, N, m).transpose(1, 0, 2)
        return r, J

    V = np.zeros((N, m))
    errors: list = [None] * N
    for which in ("contact", "full"):
        scale = np.ones(N)
        active = np.ones(N, bool)
        for _ in range(100):
            r, J = residual(V, which)
            scale = np.maximum(scale, np.max(np.abs(r), axis=1, initial=0.0))
            step = -np.einsum("nij,nj->ni", np.linalg.pinv(J), r)
            step[~active] = 0.0
            V = V + step
            done = np.max(np.abs(step), axis=1, initial=0.0) < tol * (1 + np.max(np.abs(V), axis=1, initial=0.0))
            active &= ~done
            if not active.any():
                break
        r, _ = residual(V, which)
        res = np.max(np.abs(r), axis=1, initial=0.0)
        for i in np.flatnonzero(~np.all(np.isfinite(V), axis=1) | (res > 1e-8 * scale)):
            if errors[i] is None:
                errors[i] = (f"model '{cm.name}': static equilibrium did not converge (residual {res[i]:.3g}); "
                             "give x0")
    X = np.concatenate([V[:, :nq], np.zeros((N, nv)), V[:, nq:]], axis=1)
    for i, e in enumerate(errors):
        if e is not None:
            X[i] = np.nan
    return X, errors


def input_grids(cm: CompiledModel, inputs, t: np.ndarray, stride: int) -> tuple[np.ndarray, np.ndarray]:
    """``(U, Um)``: inputs at the step times and midpoints of a run on ``t``, as ``simulate`` samples them.

    ``inputs`` as ``simulate`` takes them (``{name: f(t) | array on t | constant}``).
    """
    from camber.codegen.simulate import _input_samples

    n = (t.size - 1) * stride
    h = (t[-1] - t[0]) / n
    tk = t[0] + h * np.arange(0, n + 1)
    grid = _input_samples(cm, inputs, np.concatenate([tk, tk[:-1] + h / 2]), t)
    return grid[:, : n + 1], grid[:, n + 1:]


def fits_mapped(method: str, t: np.ndarray, stride: int) -> bool:
    """Whether a run on ``t`` with ``method`` and ``stride`` can take the mapped path."""
    return method in MAPPED_METHODS and (np.asarray(t).size - 1) * int(stride) <= CHUNK_STEPS and \
        math.isfinite(float(np.asarray(t)[-1]))
