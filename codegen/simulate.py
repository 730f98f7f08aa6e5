"""Simulation: run a compiled model over a time grid and return named time series.

``simulate(model, t, inputs, x0, params)`` integrates from ``t[0]`` to ``t[-1]`` and samples the
states, inputs and outputs at every ``t``.  Inputs are given by name, each as a function of time
(called on arrays), an array sampled at ``t`` (interpolated linearly inside steps), or a constant;
inputs not given are zero.  The whole horizon is one CasADi call (``mapaccum``), outputs another
(``map``).
"""

from __future__ import annotations

import contextvars
import functools
import math
import os
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Callable, Iterator, Mapping

import casadi as ca
import numpy as np

from camber.symbolic.errors import CamberError, CamberWarning, canonical_name, one_of
from camber.symbolic.model import Model

from .compiled import CompiledModel
from .files import write_csv
from .integrators import METHODS, stability, trajectory_function

__all__ = ["simulate", "SimulationResult", "memory_estimate", "check_memory", "DIVERGENCE_FACTOR",
           "RESOLUTION_STEPS", "simulation_hook"]

#: the hook of :func:`simulation_hook` in the current context (None: simulate runs as written)
_HOOK: contextvars.ContextVar = contextvars.ContextVar("camber_simulation_hook", default=None)


@contextmanager
def simulation_hook(hook: Callable) -> Iterator[None]:
    """Route every :func:`simulate` call made in this context through ``hook``.

    ``hook(run, *args, **kwargs)`` receives the plain simulation ``run`` (call it to simulate; its
    own calls are not hooked) and :func:`simulate`'s arguments as given.  The hook is a context
    variable, so other threads and contexts are unaffected; hooks nest (the inner one wins).
    :mod:`camber.studies` uses it to record a manoeuvre's first simulation per case, run all the
    cases' simulations as one mapped call, then replay each case with its result.

    Parameters
    ----------
    hook : callable
        ``hook(run, *args, **kwargs) -> SimulationResult``.
    """
    if not callable(hook):
        raise CamberError(f"simulation_hook: expected a callable, got {type(hook).__name__}")
    token = _HOOK.set(hook)
    try:
        yield
    finally:
        _HOOK.reset(token)


#: a state has diverged when |x - x0| exceeds this many times max(max |x0|, 0.1) (SI units)
DIVERGENCE_FACTOR = 1e3
#: warn when fewer fixed steps than this cover an input's shortest feature (a bump, a period)
RESOLUTION_STEPS = 5
#: fixed-step horizons longer than this are integrated in chunks of this many steps, so the memory
#: held per step stays bounded and a divergence stops the run early
CHUNK_STEPS = 1 << 17


@dataclass
class SimulationResult:
    """Named time series of one simulation (SI units).

    Attributes
    ----------
    t : numpy.ndarray
        Sample times [s].
    data : dict of numpy.ndarray
        One array per state, input and output name, sampled at ``t``.
    units : dict
        SI unit per name.
    model : str
    method : str
    groups : dict
        Names by kind: ``'states'``, ``'inputs'``, ``'outputs'``.
    """

    t: np.ndarray
    data: dict
    units: dict
    model: str
    method: str
    groups: dict = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        if name in ("t", "time"):
            return self.t
        if name not in self.data:
            raise one_of("signal", name, self.data, context=f"simulation of '{self.model}'", sort=False)
        return self.data[name]

    @property
    def names(self) -> list[str]:
        return list(self.data)

    def to_frame(self):
        """The time series as a pandas DataFrame: the index is the time ``t`` [s], one column per
        state, input and output (:attr:`names` order, the columns of :meth:`to_csv`), SI.

        ``df.attrs`` holds ``units`` (``{name: SI unit}``, ``t`` included), ``groups`` (names by
        kind), ``model`` and ``method``.  Needs pandas (``pip install 'camber[pandas]'``).

        Returns
        -------
        pandas.DataFrame
        """
        from camber.symbolic.parameters import optional_module

        pd = optional_module("pandas", "SimulationResult.to_frame")
        df = pd.DataFrame({n: np.asarray(self.data[n], float) for n in self.names},
                          index=pd.Index(np.asarray(self.t, float), name="t"))
        df.attrs.update(units={"t": "s", **{n: self.units.get(n, "") for n in self.names}},
                        groups={k: list(v) for k, v in self.groups.items()}, model=self.model, method=self.method)
        return df

    def to_csv(self, path, force: bool = False) -> None:
        """Write ``t`` and every signal as CSV columns (SI units, bare names), atomically."""
        names = self.names
        cols = np.column_stack([self.t] + [self.data[n] for n in names]).astype(float)
        write_csv(path, ["t"] + names, cols, force=force)

    def plot(self, names=None, title: str | None = None):
        """A matplotlib Figure with one panel per unit, signals vs time.

        Parameters
        ----------
        names : list of str, optional
            Signals to draw; default every state and output.
        """
        from matplotlib.figure import Figure   # no pyplot: the user's backend is never touched

        names = names or (self.groups.get("states", []) + self.groups.get("outputs", []))
        for n in names:
            self[n]
        by_unit: dict[str, list[str]] = {}
        for n in names:
            by_unit.setdefault(self.units.get(n, ""), []).append(n)
        fig = Figure(figsize=(8, 2.2 * len(by_unit) + 0.6))
        axes = fig.subplots(len(by_unit), 1, sharex=True, squeeze=False)
        for ax, (unit, group) in zip(axes[:, 0], by_unit.items()):
            for n in group:
                ax.plot(self.t, self.data[n], label=n)
            ax.set_ylabel(f"[{unit}]" if unit else "[-]")
            ax.grid(True, alpha=0.3)
            ax.legend(loc="upper right", fontsize=7, ncol=2)
        axes[-1, 0].set_xlabel("time [s]")
        fig.suptitle(title or f"{self.model} ({self.method})")
        fig.tight_layout()
        return fig


def _input_samples(cm: CompiledModel, inputs, times: np.ndarray, t_grid: np.ndarray) -> np.ndarray:
    """n_inputs x len(times) input values."""
    inputs = dict(inputs or {})
    for k in inputs:
        if k not in cm.input_names:
            raise one_of("input", k, cm.input_names, context=f"model '{cm.name}'", sort=False)
    out = np.zeros((cm.n_inputs, times.size))
    for i, name in enumerate(cm.input_names):
        spec = inputs.get(name, 0.0)
        if callable(spec):
            vals = np.asarray(spec(times), float)
            if vals.shape == ():
                vals = np.full(times.size, float(vals))
        elif np.ndim(spec) == 0:
            vals = np.full(times.size, float(spec))
        else:
            arr = np.asarray(spec, float)
            if arr.shape != t_grid.shape:
                raise CamberError(f"input '{name}': {arr.size} samples for {t_grid.size} time points")
            vals = np.interp(times, t_grid, arr)
        if vals.shape != times.shape or not np.all(np.isfinite(vals)):
            raise CamberError(f"input '{name}': gave non-finite values or the wrong shape")
        out[i] = vals
    return out


def _initial_state(cm: CompiledModel, x0, u0: np.ndarray, p: np.ndarray) -> np.ndarray:
    if x0 is None or (isinstance(x0, str) and x0 == "equilibrium"):
        return cm.static_equilibrium(u0, p)
    if isinstance(x0, Mapping):
        x = cm.static_equilibrium(u0, p)
        for k, v in x0.items():
            if k not in cm.state_names:
                raise one_of("state", k, cm.state_names, context=f"model '{cm.name}'", sort=False)
            x[cm.state_names.index(k)] = float(v)
        return x
    x = np.asarray(x0, float).ravel()
    if x.size != cm.n_states:
        raise CamberError(f"x0: expected {cm.n_states} states ({', '.join(cm.state_names)}), got {x.size}")
    return x


def _memo(cm: CompiledModel, key, build):
    """Keep the few most recent lifted Functions of a compiled model (they are costly to build), in
    ``cm.memo['camber.codegen.simulate']``: other users of ``cm.memo`` keep their own entries."""
    store = cm.memo.setdefault("camber.codegen.simulate", {})
    if key not in store:
        while len(store) >= 8:
            store.pop(next(iter(store)))
        store[key] = build()
    return store[key]


def _available_memory() -> float:
    """Bytes of memory available to a new allocation (MemAvailable on Linux; else physical memory)."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:  # pragma: no cover - not Linux
        pass
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_AVPHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover
        return 8.0 * 2**30


def memory_estimate(cm: CompiledModel, n_steps: int, n_samples: int) -> float:
    """Bytes a simulation of ``n_steps`` steps returning ``n_samples`` samples holds at its peak.

    Per returned sample: states, inputs and outputs twice (CasADi and NumPy copies) and the time;
    per step (at most :data:`CHUNK_STEPS` at once): the input grids at the start and middle of every
    step, their CasADi copies, and the states.  Writing CSV and plotting need about as much again.
    """
    per_sample = 8.0 * (2 * (cm.n_states + cm.n_inputs + len(cm.output_names)) + 1)
    per_step = 8.0 * (6 * cm.n_inputs + 2 * cm.n_states + 3)
    return per_sample * n_samples + per_step * min(n_steps, CHUNK_STEPS)


def check_memory(cm: CompiledModel, n_steps: int, n_samples: int, limit: float | None = None,
                 factor: float = 1.0) -> float:
    """Refuse (CamberError) a simulation whose estimated memory exceeds ``limit``.

    Parameters
    ----------
    cm : CompiledModel
    n_steps, n_samples : int
        Integration steps and returned samples.
    limit : float, optional
        Bytes allowed; default half the memory available now.
    factor : float
        Extra copies the caller makes of the samples (writing CSV, plotting).

    Returns
    -------
    float
        The estimate [bytes].
    """
    need = memory_estimate(cm, n_steps, n_samples) * factor
    limit = 0.5 * _available_memory() if limit is None else float(limit)
    if need > limit:
        every = max(2, math.ceil(n_samples * need / limit / max(n_samples, 1)))
        raise CamberError(f"simulation of '{cm.name}': {n_samples:,} samples of {cm.n_states} states, "
                          f"{cm.n_inputs} inputs and {len(cm.output_names)} outputs need about {_gib(need)} "
                          f"of memory, more than the {_gib(limit)} allowed (half of what is free); keep "
                          f"every N-th sample (--output-every {every} or more) or simulate a shorter duration")
    return need


def _gib(b: float) -> str:
    return f"{b / 2**30:.3g} GiB" if b >= 2**28 else f"{b / 2**20:.3g} MiB"


def _canonical_method(method: str) -> str:
    if isinstance(method, str) and method not in METHODS:
        return canonical_name(method.lower(), METHODS)
    return method


def _check_resolution(cm: CompiledModel, inputs, h: float, method: str) -> None:
    """Warn when a fixed step is too coarse to resolve an input's shortest feature."""
    for name, spec in (inputs or {}).items():
        period = getattr(spec, "shortest_period", None)
        if period is None or not np.isfinite(period) or period <= 0:
            continue
        if period < RESOLUTION_STEPS * h:
            what = getattr(spec, "name", name)
            warnings.warn(CamberWarning(
                f"input '{name}' ({what}): its shortest feature lasts {period:.3g} s, covered by only "
                f"{period / h:.2g} steps of {h:.3g} s ({method}); the simulation cannot resolve it (it may "
                f"step over it entirely): use a step of at most {period / RESOLUTION_STEPS:.2g} s"), stacklevel=3)


def _check_step(cm: CompiledModel, x_init: np.ndarray, u0, p, method: str, h: float) -> None:
    """Refuse an explicit step beyond the linear stability limit at the initial state: the stiffest
    mode would grow by |R(h lambda)| > 1 every step (a contact nonlinearity may bound it, but the
    result is an artefact of the step either way)."""
    from .integrators import STABILITY_POLYNOMIALS

    from .integrators import stability_of

    A = np.array(cm.jac_x(x_init, u0, p), float).reshape(cm.n_states, cm.n_states)
    if not np.all(np.isfinite(A)):  # pragma: no cover - leave it to the divergence check
        return
    rep = stability_of(cm, A)
    h_ok, mode = rep.limits[method]
    if not (np.isfinite(h_ok) and h_ok > 0 and h > h_ok * (1 + 1e-9)) or mode is None:
        return
    z = h * mode.eigenvalue
    growth = abs(sum(c * z ** k for k, c in enumerate(STABILITY_POLYNOMIALS[method])))
    raise CamberError(f"simulation of '{cm.name}' with '{method}' would diverge: the step {h:.4g} s exceeds the "
                      f"largest stable {method} step at the initial state, {rep.describe(method)}, where that mode "
                      f"grows by {growth:.3g}x per step; use a step of at most {0.9 * h_ok:.2g} s, or 'semi-implicit' "
                      "or 'cvodes' (check=False runs it anyway)")


#: state roles that grow without bound in a healthy run (integrals of speeds): finiteness check only
UNBOUNDED_ROLES = ("position_x", "position_y", "heading", "wheel_angle")


def _unbounded(cm: CompiledModel, state: str) -> bool:
    port = cm.interface.port("state", state)
    return port is not None and port.role in UNBOUNDED_ROLES


def _divergence_error(cm: CompiledModel, X: np.ndarray, times: np.ndarray, x_init: np.ndarray, u0, p,
                      method: str, h: float) -> CamberError | None:
    """A CamberError naming the first sample and state that diverged, or None.

    A state has diverged when it is not finite or when ``|x - x0|`` exceeds
    ``DIVERGENCE_FACTOR * max(max |x0|, 0.1)``.  States that grow without bound in a healthy run
    (the roles in :data:`UNBOUNDED_ROLES`: earth position, heading, wheel spin angle) are checked for
    finiteness only, and left out of the initial scale.
    """
    bounded = np.array([not _unbounded(cm, n) for n in cm.state_names], bool)
    bound = DIVERGENCE_FACTOR * max(float(np.max(np.abs(x_init[bounded]), initial=0.0)), 0.1)
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(X) | ((np.abs(X - x_init[:, None]) > bound) & bounded[:, None])
    cols = np.flatnonzero(bad.any(axis=0))
    if cols.size == 0:
        return None
    k = int(cols[0])
    i = int(np.flatnonzero(bad[:, k])[0])
    state, value = cm.state_names[i], X[i, k]
    unit = cm.units.get(state, "")
    what = "became non-finite" if not np.isfinite(value) else f"reached {value:.3g} {unit}".rstrip()
    try:
        rep = stability(cm, x_init, u0, p)
        hint = f"the largest stable {method} step at the initial state is {rep.describe(method)}"
        h_ok = rep.step(method)
        if method in ("rk4", "rk2", "euler") and np.isfinite(h_ok) and h_ok > 0:
            hint += (f"; this run used {h:.4g} s: use a step of at most {0.9 * h_ok:.2g} s"
                     if h > h_ok else f" and this run's {h:.4g} s is within it (the instability is nonlinear)")
        elif method in ("rk4", "rk2", "euler"):
            hint += f" (this run used {h:.4g} s)"
    except CamberError:
        hint = f"(this run used a step of {h:.4g} s)"
    return CamberError(f"simulation of '{cm.name}' with '{method}' diverged at t = {times[k]:.6g} s: state "
                       f"'{state}' {what} (bound {bound:.3g}, {DIVERGENCE_FACTOR:g}x the initial state's scale); "
                       f"{hint}; or use 'semi-implicit' or 'cvodes'")


def _simulate(model: CompiledModel | Model, t, inputs: Mapping[str, Callable | np.ndarray | float] | None = None,
             x0=None, params=None, method: str = "rk4", substeps: int = 1, rtol: float = 1e-10,
             atol: float = 1e-12, check: bool = True, memory_limit: float | None = None,
             progress: Callable[[float, float], None] | None = None) -> SimulationResult:
    """Simulate a model on a uniform time grid.

    Parameters
    ----------
    model : CompiledModel or Model
        A symbolic model is compiled first (cached on disk).
    t : array_like
        Uniform, increasing sample times [s].
    inputs : dict, optional
        ``{input name: f(t) | array sampled at t | constant}`` (SI); missing inputs are zero.
    x0 : None, 'equilibrium', dict or array_like
        Initial state: static equilibrium under the initial inputs (default), equilibrium with some
        states overridden (dict), or a full state vector.
    params : dict or array_like, optional
        Parameter overrides ``{name: SI value}`` or a full vector.
    method : {'rk4', 'semi-implicit', 'euler', 'cvodes'}
        Underscores and hyphens are interchangeable (``'semi_implicit'``).
    substeps : int
        Fixed-step methods take this many steps per sample interval (the returned samples are every
        ``substeps``-th state: decimation).
    rtol, atol : float
        CVODES tolerances.
    check : bool
        Stop with a CamberError when the states diverge: a state non-finite, or ``|x - x0|`` beyond
        ``DIVERGENCE_FACTOR`` (1000) times ``max(max |x0|, 0.1)``.  The message names the time, the
        state and the largest stable step from the Jacobian's eigenvalues at the initial state.
        With ``check=False`` only non-finite states are an error.
    memory_limit : float, optional
        Bytes the simulation may hold (default half the available memory); see :func:`check_memory`.
    progress : callable, optional
        ``progress(t_done, t_end)`` [s] after each chunk of :data:`CHUNK_STEPS` steps (long runs only).

    Returns
    -------
    SimulationResult

    Warns
    -----
    CamberWarning
        When an input's shortest feature (``TimeInput.shortest_period``: a bump's passage, a
        sine's period) is covered by fewer than :data:`RESOLUTION_STEPS` steps.
    """
    if isinstance(model, Model):
        from .cache import compiled_for

        model = compiled_for(model)
    cm = model
    t = np.asarray(t, float).ravel()
    if t.size < 2 or not np.all(np.diff(t) > 0):
        raise CamberError("t: need at least two increasing time points")
    if not np.all(np.isfinite(t)):
        raise CamberError("t: the time points must be finite")
    dt = np.diff(t)
    if np.max(np.abs(dt - dt[0])) > 1e-9 * max(1.0, abs(t[-1])):
        raise CamberError("t: the time grid must be uniform")
    method = _canonical_method(method)
    if method not in METHODS:
        raise one_of("integration method", method, METHODS)
    if int(substeps) < 1:
        raise CamberError(f"substeps: must be a positive integer, got {substeps}")
    stride = 1 if method == "cvodes" else int(substeps)
    n = (t.size - 1) * stride
    check_memory(cm, n, t.size, memory_limit)
    h = (t[-1] - t[0]) / n
    p = cm.parameter_vector(params)
    _check_resolution(cm, inputs, h, method)
    options = {"rtol": rtol, "atol": atol} if method == "cvodes" else {}
    chunk = n if n <= CHUNK_STEPS else stride * max(1, CHUNK_STEPS // stride)
    key = (method, chunk, tuple(sorted(options.items())))
    traj = _memo(cm, key, lambda: trajectory_function(cm, method, chunk, **options))
    u_start = _input_samples(cm, inputs, t[:1], t)[:, 0]
    x_init = _initial_state(cm, x0, u_start, p)
    if check and method in ("rk4", "rk2", "euler"):
        _check_step(cm, x_init, u_start, p, method, h)
    x = ca.DM(x_init)
    pieces_X, pieces_Xn, pieces_U = [ca.DM(x_init)], [x_init[:, None]], [u_start[:, None]]
    done = 0
    while done < n:
        # steps done .. done + chunk (the last chunk runs past the end and is cut: one compiled length)
        tk = t[0] + h * np.arange(done, done + chunk + 1)
        grid = _input_samples(cm, inputs, np.concatenate([tk, tk[:-1] + h / 2]), t)
        U, Umid = grid[:, : chunk + 1], grid[:, chunk + 1:]
        # Stay in CasADi matrices for the outputs: NumPy -> DM conversion of long arrays is slow.
        Xc = traj(x, U[:, :-1], Umid, U[:, 1:], p, h)
        keep = min(chunk, n - done)
        Xs = Xc if (stride == 1 and keep == chunk) else Xc[:, stride - 1:keep:stride]
        Xn = np.array(Xs)
        err = _divergence_error(cm, Xn, tk[stride:keep + 1:stride], x_init, u_start, p, method, h) if check else None
        if err is None and not np.all(np.isfinite(Xn)):
            err = CamberError(f"simulation of '{cm.name}' with '{method}' diverged (non-finite states); "
                              "reduce the time step or use 'semi-implicit' or 'cvodes'")
        if err is not None:
            raise err
        pieces_X.append(Xs)
        pieces_Xn.append(Xn)
        pieces_U.append(U[:, stride:keep + 1:stride].copy())      # a copy: a view would keep the whole grid
        x = Xc[:, keep - 1]
        done += keep
        if progress is not None and n > chunk:
            progress(t[0] + h * done, t[-1])
    Xdm = ca.horzcat(*pieces_X)
    U = np.hstack(pieces_U)
    X = np.hstack(pieces_Xn)
    Y = None
    if cm.output_names:
        omap = _memo(cm, ("outputs", t.size), lambda: cm.outputs.map(t.size))
        Y = np.array(omap(Xdm, U, p)).reshape(len(cm.output_names), t.size)  # p broadcast by map
    data = {n_: X[i] for i, n_ in enumerate(cm.state_names)}
    data.update({n_: U[i] for i, n_ in enumerate(cm.input_names)})
    if Y is not None:
        data.update({n_: Y[i] for i, n_ in enumerate(cm.output_names)})
    groups = {"states": list(cm.state_names), "inputs": list(cm.input_names), "outputs": list(cm.output_names)}
    return SimulationResult(t, data, dict(cm.units), cm.name, method, groups)


@functools.wraps(_simulate)
def _unhooked(*args, **kwargs):
    """The plain simulation, with no hook active during it (what a hook receives as ``run``; its
    signature is :func:`simulate`'s)."""
    token = _HOOK.set(None)
    try:
        return _simulate(*args, **kwargs)
    finally:
        _HOOK.reset(token)


@functools.wraps(_simulate)
def simulate(*args, **kwargs):
    hook = _HOOK.get()
    if hook is None:
        return _simulate(*args, **kwargs)
    return hook(_unhooked, *args, **kwargs)


simulate.__name__ = simulate.__qualname__ = "simulate"
