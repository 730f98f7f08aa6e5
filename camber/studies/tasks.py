"""The chunk runner: a task is ``(kind, spec, cases)`` and returns one :class:`ChunkResult`.

Kinds (:data:`KINDS`):

* ``'simulation'``: one :class:`Simulation` (time grid, inputs, initial state, method) per case;
  the mapped path (:func:`camber.studies.batch.batch_simulate`) runs every case of the chunk in one
  vectorised call for fixed-step methods, with the metrics evaluated on the arrays
  (:func:`signal_metric`: ``'rms:body_acceleration'``, ``'peak:suspension_deflection'`` ...);
  CVODES and horizons over :data:`~camber.codegen.simulate.CHUNK_STEPS` steps loop over ``simulate``.
* ``'kinematics'``: one kinematic analysis (:class:`Kinematics`: parallel or opposite travel, steer)
  per case of a geometry whose hardpoint coordinates are the swept parameters; metrics
  ``'design:camber_FL'`` (at the design position) or ``'range:toe_FL'`` (any statistic of the curve).
* ``'fits'``: one tyre fit per data file (:class:`~camber.studies.fits.Fits`, run by
  :func:`~camber.studies.fits.run_fits`): RMSE per stage and channel, iterations, status, time and
  chosen coefficients; the fitted set written per file when the study has an output directory.
* ``'maneuver'``: a named manoeuvre (``camber.maneuver(name, **options)``) per case, its metrics
  (``ManeuverResult.metrics``, scalars; nested dicts flattened as ``outer.inner``).  Record and
  replay: each case's run is started once to capture its first ``simulate`` call (time grid,
  inputs, initial state, parameters); the captured calls sharing a grid and method run as one
  mapped call; each case's run is then replayed with that result, so the metrics are computed by
  the manoeuvre's own code.  Further ``simulate`` calls of a case (manoeuvres with per-case
  control logic: a speed search, a stop event, segments) run one by one as usual.  Which
  manoeuvres take how many mapped and looped simulations is counted in ``ChunkResult.stats``.

A case that fails (a divergence, a refused step, no equilibrium ...) is reported with its error
and leaves the other cases alone.  ``spec['model']`` is a :class:`ModelRef`: it pickles as the
compiled model's serialised CasADi Functions (``CompiledModel.to_files``), rebuilt once per
process (cached by hash), never re-derived per task.
"""

from __future__ import annotations

import hashlib
import inspect
import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from camber.codegen.compiled import CompiledModel
from camber.symbolic.errors import CamberError, canonical_name, one_of

from .batch import batch_equilibrium, batch_simulate, fits_mapped, input_grids
from .fits import Fits, run_fits

__all__ = ["KINDS", "STATISTICS", "ANALYSES", "ModelRef", "Simulation", "Kinematics", "Fits", "ChunkResult",
           "run_chunk", "signal_metric", "default_metrics", "check_simulation_metrics", "check_maneuver_metrics",
           "check_kinematics"]

#: what a statistic of a signal means (``'stat:signal'`` metrics), over the whole record
STATISTICS = {
    "rms": "root mean square",
    "mean": "mean",
    "std": "standard deviation",
    "min": "minimum",
    "max": "maximum",
    "peak": "largest absolute value",
    "range": "maximum - minimum",
    "final": "value at the last sample",
    "initial": "value at the first sample",
}


# ------------------------------------------------------------------------------------------------
# the model, shipped once
# ------------------------------------------------------------------------------------------------

#: bytes of time histories one mapped block may hold when only metrics are kept (the rest is reduced)
RESULT_BYTES = 64 * 2 ** 20

_MODELS: dict[str, CompiledModel] = {}
_MODELS_LOCK = threading.Lock()


class ModelRef:
    """A compiled model that travels as its serialised CasADi Functions.

    Pickling keeps only :meth:`CompiledModel.to_files` (text serialisation of every Function, the
    metadata, their hashes); :meth:`get` rebuilds it once per process (verified by
    :meth:`CompiledModel.from_files`) and then returns the same object, so its lifted Functions
    (the mapped case functions) are built once per worker.
    """

    def __init__(self, cm: CompiledModel):
        self._cm = cm
        self._files: dict | None = None
        # what identifies the model: its symbolic fingerprint, names, defaults and Function signatures
        ident = repr((cm.name, cm.info.get("fingerprint"), cm.state_names, cm.input_names, cm.parameter_names,
                      cm.output_names, cm.defaults.tolist(), sorted(cm.signatures().items()), cm.vm is not None))
        self.key = hashlib.sha256(ident.encode()).hexdigest()

    def files(self) -> dict:
        if self._files is None:
            self._files = self._cm.to_files()
        return self._files

    def __getstate__(self):
        return {"key": self.key, "files": self.files()}

    def __setstate__(self, state):
        self.key = state["key"]
        self._files = state["files"]
        self._cm = None

    def get(self) -> CompiledModel:
        """The model (rebuilt from the files at most once per process)."""
        if self._cm is not None:
            return self._cm
        with _MODELS_LOCK:
            cm = _MODELS.get(self.key)
            if cm is None:
                cm = CompiledModel.from_files(self._files, where="sweep task")
                _MODELS[self.key] = cm
        self._cm = cm
        return cm


# ------------------------------------------------------------------------------------------------
# a plain simulation per case
# ------------------------------------------------------------------------------------------------

@dataclass
class Simulation:
    """One simulation per case (the ``'simulation'`` kind).

    Attributes
    ----------
    duration : float
        Simulated time [s].
    dt : float
        Integration step [s].
    inputs : dict, str or callable, optional
        ``{input name: f(t) | array on the sample times | constant}`` shared by every case (SI);
        or the name of an open-loop manoeuvre of :func:`camber.maneuvers.maneuver_inputs`
        (``'bump'``, ``'sine'``, ``'bench'`` ...) at ``speed``, built per case where the swept
        parameters change it (wheel positions, steering ratio; braking always); or
        ``inputs(cm, p) -> dict`` per case (p the parameter vector).  Missing inputs are zero.
    x0 : None, dict or array_like
        As ``simulate``'s: static equilibrium under the initial inputs (default, every case at
        once), equilibrium with some states set, or a full state vector.
    method : str
        ``'rk4'``, ``'rk2'``, ``'euler'``, ``'semi-implicit'`` (mapped) or ``'cvodes'`` (looped).
    output_every : int
        Keep every N-th step (``simulate``'s ``substeps``); the sample interval is ``dt * N``.
    speed : float
        Forward speed [m/s] of a named open-loop manoeuvre.
    check : bool
        ``simulate``'s divergence and step checks.
    """

    duration: float
    dt: float = 1e-3
    inputs: Any = None
    x0: Any = None
    method: str = "rk4"
    output_every: int = 1
    speed: float = 10.0
    check: bool = True

    def times(self) -> np.ndarray:
        """The sample times [s] (``n_steps / output_every + 1`` of them)."""
        for k in ("duration", "dt"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise CamberError(f"simulation: '{k}' must be a positive number of seconds, got {v!r}")
        every = int(self.output_every)
        if every < 1 or every != self.output_every:
            raise CamberError(f"simulation: 'output_every' must be a positive integer, got {self.output_every!r}")
        n_steps = max(every, every * int(round(self.duration / (self.dt * every))))
        return np.linspace(0.0, n_steps * self.dt, n_steps // every + 1)


def signal_metric(spec: str, names: list[str]) -> tuple[str, str]:
    """``(statistic, signal)`` of a metric ``'stat:signal'`` (see :data:`STATISTICS`)."""
    if not isinstance(spec, str) or ":" not in spec:
        raise CamberError(f"metric {spec!r}: expected 'statistic:signal' with a statistic of "
                          f"{', '.join(STATISTICS)} (e.g. 'rms:body_acceleration')")
    stat, sig = (s.strip() for s in spec.split(":", 1))
    if stat not in STATISTICS:
        raise one_of(f"statistic of metric '{spec}'", stat, STATISTICS, sort=False)
    if sig not in names:
        raise one_of(f"signal of metric '{spec}'", sig, names, sort=False)
    return stat, sig


def _statistic(stat: str, a: np.ndarray) -> np.ndarray:
    """``stat`` of each row of ``a`` (cases x samples)."""
    with np.errstate(invalid="ignore"):
        if stat == "rms":
            return np.sqrt(np.mean(a * a, axis=-1))
        if stat == "mean":
            return np.mean(a, axis=-1)
        if stat == "std":
            return np.std(a, axis=-1)
        if stat == "min":
            return np.min(a, axis=-1)
        if stat == "max":
            return np.max(a, axis=-1)
        if stat == "peak":
            return np.max(np.abs(a), axis=-1)
        if stat == "range":
            return np.max(a, axis=-1) - np.min(a, axis=-1)
        if stat == "final":
            return a[..., -1].copy()
        return a[..., 0].copy()


def default_metrics(cm: CompiledModel) -> list[str]:
    """``'rms:'`` and ``'peak:'`` of every output of ``cm`` (of every state when it has none)."""
    names = list(cm.output_names) or list(cm.state_names)
    return [f"{s}:{n}" for n in names for s in ("rms", "peak")]


@dataclass
class ChunkResult:
    """What one task returns.

    Attributes
    ----------
    indices : numpy.ndarray
        Case numbers (rows of the study's case table).
    metrics : dict of numpy.ndarray
        One value per case and metric (NaN for a failed case).
    units : dict
    errors : dict
        ``{case number: one-line error}`` of the cases that failed.
    histories : dict, optional
        ``{'t': times, 'signals': {name: n_cases x n_samples}}`` when asked for.
    stats : dict
        ``mapped`` / ``looped`` simulations, ``seconds`` spent in the task.
    text : dict
        ``{column: [text per case]}``: text columns (a fit study's ``file`` and stage statuses).
    """

    indices: np.ndarray
    metrics: dict
    units: dict = field(default_factory=dict)
    errors: dict = field(default_factory=dict)
    histories: dict | None = None
    stats: dict = field(default_factory=dict)
    text: dict = field(default_factory=dict)


def _units(cm: CompiledModel, metric: str) -> str:
    if ":" in metric:
        return cm.units.get(metric.split(":", 1)[1].strip(), "")
    return ""


def _callable_metrics(metrics) -> dict:
    """``{name: f}`` of the callable metrics given (a dict's callables, or functions by ``__name__``)."""
    if isinstance(metrics, Mapping):
        return {str(k): v for k, v in metrics.items() if callable(v)}
    return {getattr(f, "__name__", f"metric_{i}"): f for i, f in enumerate(metrics or []) if callable(f)}


def _named_metrics(metrics) -> list:
    if isinstance(metrics, Mapping):
        return [v for v in metrics.values() if isinstance(v, str)]
    return [m for m in (metrics or []) if isinstance(m, str)]


class _InputsFailed(str):
    """A case whose ``inputs(cm, p)`` raised: its one-line error (the case runs on zero inputs and
    is then reported as failed)."""


def _case_inputs(cm: CompiledModel, sim: Simulation, P: np.ndarray, t: np.ndarray):
    """The inputs of every case: one dict shared by all, or a list of dicts (one per case)."""
    spec = sim.inputs
    if spec is None or isinstance(spec, Mapping):
        return dict(spec or {})
    if callable(spec):
        out = []
        for i in range(P.shape[0]):
            try:
                out.append(spec(cm, P[i]))
            except Exception as exc:        # noqa: BLE001 - this case's inputs fail: that case fails
                out.append(_InputsFailed(f"inputs: {_message(exc)}"))
        return out
    if isinstance(spec, str):
        from camber.maneuvers.open_loop import MANEUVERS, canonical_maneuver, maneuver_inputs

        name = canonical_maneuver(spec)
        if name not in MANEUVERS:
            raise one_of("open-loop manoeuvre of the simulation's inputs", spec, MANEUVERS)
        duration = float(t[-1] - t[0])
        if MANEUVERS[name].kind == "brake":
            return [maneuver_inputs(cm, name, sim.speed, duration, params=P[i])[0] for i in range(P.shape[0])]
        # the road and steer inputs depend on the parameters only through the wheel positions and ratios
        x, u = np.zeros((cm.n_states, P.shape[0])), np.zeros((cm.n_inputs, P.shape[0]))
        geo = np.vstack([np.array(cm.functions[f].map(P.shape[0])(x, u, P.T), float)
                         for f in ("input_positions", "input_ratios")]) if cm.n_inputs else np.zeros((0, P.shape[0]))
        rows, inverse = np.unique(np.round(geo.T, 12), axis=0, return_inverse=True)
        inverse = np.asarray(inverse).ravel()
        built = [maneuver_inputs(cm, name, sim.speed, duration, params=P[int(np.flatnonzero(inverse == k)[0])])[0]
                 for k in range(rows.shape[0])]
        return built[0] if len(built) == 1 else [built[k] for k in inverse]
    raise CamberError(f"simulation inputs: expected a dict, an open-loop manoeuvre name or a callable, got {spec!r}")


def _initial_states(cm: CompiledModel, x0, u_start: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, list]:
    """Initial states of every case (``simulate``'s rules), the equilibria in one batched solve."""
    N = P.shape[0]
    if x0 is not None and not (isinstance(x0, str) and x0 == "equilibrium") and not isinstance(x0, Mapping):
        x = np.asarray(x0, float).ravel()
        if x.size != cm.n_states:
            raise CamberError(f"x0: expected {cm.n_states} states ({', '.join(cm.state_names)}), got {x.size}")
        return np.tile(x, (N, 1)), [None] * N
    X, errors = batch_equilibrium(cm, u_start, P)
    if isinstance(x0, Mapping):
        for k, v in x0.items():
            if k not in cm.state_names:
                raise one_of("state", k, cm.state_names, context=f"model '{cm.name}'", sort=False)
            X[:, cm.state_names.index(k)] = float(v)
    return X, errors


def _run_simulation(cm: CompiledModel, spec: dict, P: np.ndarray) -> tuple[dict, dict, dict | None, dict]:
    from camber.codegen.simulate import SimulationResult, _canonical_method, simulate

    sim: Simulation = spec["simulation"]
    t = sim.times()
    stride = int(sim.output_every)
    method = _canonical_method(sim.method)
    N = P.shape[0]
    metrics = spec.get("metrics")
    names = list(cm.state_names) + list(cm.input_names) + list(cm.output_names)
    named = [signal_metric(m, names) for m in _named_metrics(metrics)] if metrics is not None else \
        [signal_metric(m, names) for m in default_metrics(cm)]
    labels = _named_metrics(metrics) if metrics is not None else default_metrics(cm)
    funcs = _callable_metrics(metrics)
    inputs = _case_inputs(cm, sim, P, t)
    errors: dict = {}
    if isinstance(inputs, list):
        for i, given in enumerate(inputs):
            if isinstance(given, _InputsFailed):
                inputs[i] = {}
                errors[i] = str(given)
    failed_inputs = dict(errors)
    stats = {"mapped": 0, "looped": 0}
    out = {lab: np.full(N, np.nan) for lab in labels}
    out.update({k: np.full(N, np.nan) for k in funcs})
    keep = spec.get("histories", False)
    hist = {n: np.full((N, t.size), np.nan) for n in names} if keep else None

    def record(i, data):
        for lab, (stat, sig) in zip(labels, named):
            out[lab][i] = float(_statistic(stat, np.asarray(data[sig], float)))
        if hist is not None:
            for n in names:
                hist[n][i] = data[n]

    if fits_mapped(method, t, stride):
        shared = isinstance(inputs, dict)
        if shared:
            U_shared, Um_shared = input_grids(cm, inputs, t, stride)
        signal_rows = {n: ("X", k) for k, n in enumerate(cm.state_names)}
        signal_rows.update({n: ("U", k) for k, n in enumerate(cm.input_names)})
        signal_rows.update({n: ("Y", k) for k, n in enumerate(cm.output_names)})
        groups = {"states": list(cm.state_names), "inputs": list(cm.input_names), "outputs": list(cm.output_names)}
        # without histories, the cases run in blocks whose time histories fit in RESULT_BYTES and are
        # reduced to metrics block by block: memory stays flat however many cases there are
        per_case = 8.0 * t.size * (2 * cm.n_states + 2 * len(cm.output_names) + cm.n_inputs)
        block = N if hist is not None else int(max(1, min(N, RESULT_BYTES // max(per_case, 1.0))))
        for a in range(0, N, block):
            idx = np.arange(a, min(N, a + block))
            if shared:
                U, Um = U_shared, Um_shared
            else:
                grids = [input_grids(cm, inputs[i], t, stride) for i in idx]
                U, Um = np.stack([g[0] for g in grids]), np.stack([g[1] for g in grids])
            X0, eq_errors = _initial_states(cm, sim.x0, U[:, 0] if shared else U[:, :, 0], P[idx])
            br = batch_simulate(cm, t, U, Um, X0, P[idx], method, stride, sim.check,
                                bool(spec.get("native", False)), spec.get("threads"))
            stats["mapped"] += idx.size
            for j, i in enumerate(idx):
                err = eq_errors[j] or br.errors[j]
                if err is not None:
                    errors[int(i)] = err
            S = {"X": br.X, "U": br.U, "Y": br.Y}
            for lab, (stat, sig) in zip(labels, named):
                which, k = signal_rows[sig]
                out[lab][idx] = _statistic(stat, S[which][:, k, :])
            if hist is not None:
                for n in names:
                    which, k = signal_rows[n]
                    hist[n][idx] = S[which][:, k, :]
            if funcs:
                for j, i in enumerate(idx):
                    if int(i) in errors:
                        continue
                    res = SimulationResult(t, br.data(cm, j), dict(cm.units), cm.name, method, groups)
                    _apply_callables(funcs, res, out, int(i), errors)
    else:
        for i in range(N):
            try:
                res = simulate(cm, t, inputs if isinstance(inputs, dict) else inputs[i], x0=sim.x0, params=P[i],
                               method=method, substeps=stride, check=sim.check)
            except Exception as exc:        # noqa: BLE001 - one case's failure is that case's, not the study's
                errors[i] = _message(exc)
                continue
            stats["looped"] += 1
            record(i, res.data)
            _apply_callables(funcs, res, out, i, errors)
    errors.update(failed_inputs)            # the zero-input runs of those cases are not results
    for i in errors:
        for k in out:
            out[k][i] = np.nan
        if hist is not None:
            for n in names:
                hist[n][i] = np.nan
    units = {lab: _units(cm, lab) for lab in labels}
    histories = {"t": t, "signals": hist, "units": {n: cm.units.get(n, "") for n in names}} if keep else None
    return out, units, histories, errors, stats


def _apply_callables(funcs: dict, res, out: dict, i: int, errors: dict) -> None:
    for k, f in funcs.items():
        try:
            out[k][i] = float(f(res))
        except Exception as exc:        # a user's metric failing fails that case, not the study
            errors[i] = f"metric '{k}': {type(exc).__name__}: {exc}"


# ------------------------------------------------------------------------------------------------
# manoeuvres: record the first simulate call of each case, run them mapped, replay
# ------------------------------------------------------------------------------------------------

class _Captured(BaseException):
    """Raised by the recorder to stop a manoeuvre's run at its first simulation (a BaseException,
    so the manoeuvre's own ``except Exception`` handlers do not swallow it)."""


def _hooked(hook):
    """Route :func:`camber.codegen.simulate.simulate` through ``hook`` in this context only
    (:func:`camber.codegen.simulate.simulation_hook`: a context variable, so other threads and
    contexts are unaffected)."""
    from camber.codegen.simulate import simulation_hook

    return simulation_hook(hook)


def _bind(original, args, kwargs) -> dict:
    sig = inspect.signature(original)
    bound = sig.bind(*args, **kwargs)
    bound.apply_defaults()
    return dict(bound.arguments)


class _Recorder:
    def __init__(self):
        self.call = None

    def __call__(self, original, *args, **kwargs):
        self.call = _bind(original, args, kwargs)
        raise _Captured()


class _Replayer:
    """Returns the mapped result for the case's first simulation; later ones run as usual."""

    def __init__(self, call: dict, result, stats: dict):
        self.call, self.result, self.stats, self.first = call, result, stats, True

    def __call__(self, original, *args, **kwargs):
        if self.first and self.result is not None:
            self.first = False
            got = _bind(original, args, kwargs)
            if _same_call(got, self.call):
                if isinstance(self.result, Exception):
                    raise self.result
                return self.result
        self.first = False
        self.stats["looped"] += 1
        return original(*args, **kwargs)


def _same_call(a: dict, b: dict) -> bool:
    for k in ("t", "x0", "params"):
        x, y = a.get(k), b.get(k)
        if (x is None) != (y is None):
            return False
        if x is not None and not isinstance(x, (Mapping, str)):
            xa, ya = np.asarray(x, float), np.asarray(y, float)
            if xa.shape != ya.shape or not np.array_equal(xa, ya):
                return False
        elif x is not None and x != y:
            return False
    if not all(a.get(k) == b.get(k) for k in ("method", "substeps", "check")):
        return False
    return _same_inputs(a.get("inputs"), b.get("inputs"), np.asarray(a["t"], float))


def _same_inputs(a, b, t: np.ndarray) -> bool:
    """Whether two ``simulate`` input dicts give the same values (checked at the first, middle and
    last sample times: a replayed run rebuilds its input objects, deterministically)."""
    a, b = dict(a or {}), dict(b or {})
    if set(a) != set(b):
        return False
    probe = t[[0, t.size // 2, -1]]
    for k in a:
        x, y = a[k], b[k]
        vx = np.asarray(x(probe) if callable(x) else x, float)
        vy = np.asarray(y(probe) if callable(y) else y, float)
        if vx.shape != vy.shape or not np.array_equal(vx, vy):
            return False
    return True


def _flatten(metrics: Mapping, prefix: str = "") -> dict:
    out = {}
    for k, v in metrics.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(_flatten(v, key + "."))
        elif isinstance(v, (bool, np.bool_)):
            out[key] = float(v)
        elif isinstance(v, (int, float, np.integer, np.floating)):
            out[key] = float(v)
    return out


def _equilibrium_memo(cm: CompiledModel) -> CompiledModel:
    """A shallow copy of ``cm`` (the same Functions and ``memo``) whose ``static_equilibrium``
    remembers its results by their arguments: a manoeuvre's replayed run reuses the equilibrium its
    recorded run computed instead of solving it again.  One copy per chunk (so threads of a worker
    never share the memo)."""
    import copy

    proxy = copy.copy(cm)
    solved: dict = {}
    solve = cm.static_equilibrium

    def static_equilibrium(u=None, p=None, tol: float = 1e-10) -> np.ndarray:
        uu = np.zeros(cm.n_inputs) if u is None else np.asarray(u, float).ravel()
        pp = cm.parameter_vector(p)
        key = (uu.tobytes(), pp.tobytes(), float(tol))
        if key not in solved:
            solved[key] = solve(uu, pp, tol)
        return solved[key].copy()

    static_equilibrium.__doc__ = cm.static_equilibrium.__doc__
    proxy.static_equilibrium = static_equilibrium
    return proxy


def _run_maneuver(cm: CompiledModel, spec: dict, P: np.ndarray):
    from camber.codegen.simulate import SimulationResult, _canonical_method, _initial_state
    from camber.maneuvers import maneuver

    name, options = spec["maneuver"]
    m = maneuver(name, **options)
    N = P.shape[0]
    stats = {"mapped": 0, "looped": 0}
    errors: dict = {}
    calls: dict = {}
    results: dict = {}
    model = cm
    cm = _equilibrium_memo(model)          # the manoeuvre's runs see this copy; the batch runs on `model`
    for i in range(N):
        rec = _Recorder()
        try:
            with _hooked(rec):
                results[i] = m.run(cm, params=P[i])
        except _Captured:
            calls[i] = rec.call
        except Exception as exc:       # one case failing must not stop the others
            errors[i] = _message(exc)
    # group the captured first simulations by (grid, method, stride, check) and run each group mapped
    mapped: dict = {}
    groups: dict = {}
    for i, c in calls.items():
        method = _canonical_method(c["method"])
        t = np.asarray(c["t"], float)
        if c["model"] is not cm or not fits_mapped(method, t, int(c["substeps"])):
            continue
        groups.setdefault((t.tobytes(), method, int(c["substeps"]), bool(c["check"])), []).append(i)
    sig_groups = {"states": list(cm.state_names), "inputs": list(cm.input_names), "outputs": list(cm.output_names)}
    for (tb, method, stride, check), idx in groups.items():
        t = np.frombuffer(tb, float)
        U, Um, X0, Pg, ok = [], [], [], [], []
        for i in idx:
            c = calls[i]
            try:
                p = cm.parameter_vector(c["params"])
                u, um = input_grids(cm, c["inputs"], t, stride)
                x0 = _initial_state(cm, c["x0"], u[:, 0], p)
            except Exception as exc:        # noqa: BLE001 - this case's inputs: the case fails, not the study
                mapped[i] = exc if isinstance(exc, CamberError) else CamberError(_message(exc))
                continue
            U.append(u), Um.append(um), X0.append(x0), Pg.append(p), ok.append(i)
        if not ok:
            continue
        br = batch_simulate(model, t, np.stack(U), np.stack(Um), np.stack(X0), np.stack(Pg), method, stride, check,
                            bool(spec.get("native", False)), spec.get("threads"))
        stats["mapped"] += len(ok)
        for j, i in enumerate(ok):
            if br.errors[j] is not None:
                mapped[i] = CamberError(br.errors[j])
            else:
                mapped[i] = SimulationResult(t, br.data(cm, j), dict(cm.units), cm.name, method, dict(sig_groups))
    for i, c in calls.items():
        rep = _Replayer(c, mapped.get(i), stats)
        try:
            with _hooked(rep):
                results[i] = m.run(cm, params=P[i])
        except Exception as exc:
            errors[i] = _message(exc)
    table: dict = {}
    units: dict = {}
    wanted = _named_metrics(spec.get("metrics")) if spec.get("metrics") is not None else None
    funcs = _callable_metrics(spec.get("metrics"))
    keep = spec.get("histories", False)
    hist_t, hist = None, None
    for i in sorted(results):
        res = results[i]
        flat = _flatten(res.metrics)
        if res.passed is not None:
            flat["passed"] = float(bool(res.passed))
        if wanted is not None:
            missing = [w for w in wanted if w not in flat]
            if missing:
                errors[i] = str(one_of("metric", missing[0], flat, context=f"manoeuvre '{m.name}'", sort=False))
                continue
            flat = {w: flat[w] for w in wanted}
        for k, v in flat.items():
            table.setdefault(k, np.full(N, np.nan))[i] = v
            units.setdefault(k, res.units.get(k.split(".")[0], "") if k != "passed" else "")
        for k, f in funcs.items():
            table.setdefault(k, np.full(N, np.nan))
            _apply_callables({k: f}, res, table, i, errors)
        if keep:
            main = res.main
            if hist is None:
                hist_t = main.t
                hist = {n: np.full((N, main.t.size), np.nan) for n in main.names}
            if main.t.size == hist_t.size:
                for n in hist:
                    hist[n][i] = main[n]
    for i in errors:
        for k in table:
            table[k][i] = np.nan
    histories = {"t": hist_t, "signals": hist, "units": dict(cm.units)} if keep and hist is not None else None
    return table, units, histories, errors, stats


def _message(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return text if isinstance(exc, CamberError) else f"{type(exc).__name__}: {text}"


# ------------------------------------------------------------------------------------------------
# kinematics sweeps over hardpoint variations
# ------------------------------------------------------------------------------------------------

#: the kinematic analyses a study can run (camber.kinematics)
ANALYSES = ("parallel-travel", "opposite-travel", "steer")
_COORDS = {"x": 0, "y": 1, "z": 2}


@dataclass
class Kinematics:
    """One kinematic analysis per case of a geometry whose hardpoints vary (the ``'kinematics'`` kind).

    The swept parameters are hardpoint coordinates named ``'<axle>.<point>.<x|y|z>'``
    (``'front.upper_outer.z'``) in m, ISO 8855 body axes, of the left corner as the geometry file
    gives it (the right corner is its mirror image); each case loads the geometry with those
    coordinates set, and runs the analysis on the compiled corners (one compiled corner serves
    every hardpoint set: the hardpoints are function inputs, nothing is re-derived per case).

    Attributes
    ----------
    geometry : str, Path or dict
        A bundled geometry name (``'sedan'``), a geometry TOML file, or its parsed content.
    analysis : {'parallel-travel', 'opposite-travel', 'steer'}
    axle : {'front', 'rear'}
    n : int
        Points of the analysis' sweep.
    range : (float, float), optional
        The sweep's range (travel [m], roll angle [rad] or rack [m]); default the analysis' own.
    """

    geometry: Any
    analysis: str = "parallel-travel"
    axle: str = "front"
    n: int = 21
    range: tuple | None = None

    def data(self) -> tuple[dict, str]:
        """The geometry as a parsed TOML dict, and its name."""
        import copy

        if isinstance(self.geometry, Mapping):
            return copy.deepcopy(dict(self.geometry)), "geometry"
        from camber.kinematics import bundled_geometry
        from camber.symbolic.reading import read_toml

        path = bundled_geometry(str(self.geometry))
        return read_toml(path, "geometry file"), path.stem

    def check_parameter(self, name: str, data: dict) -> tuple[str, str, int]:
        """``(axle, point, coordinate index)`` of a swept hardpoint coordinate (one-line error if unknown)."""
        parts = name.split(".")
        if len(parts) != 3 or parts[2] not in _COORDS:
            raise CamberError(f"kinematics study: parameter '{name}' must be '<axle>.<point>.<x|y|z>' "
                              "(e.g. 'front.upper_outer.z')")
        axle, point, c = parts
        if axle not in data or not isinstance(data[axle], Mapping):
            raise one_of("axle of a swept hardpoint", axle, [k for k in ("front", "rear") if k in data],
                         context=f"parameter '{name}'", sort=False)
        points = data[axle].get("hardpoints", {})
        if point not in points:
            raise one_of(f"hardpoint of the {axle} axle", point, points, context=f"parameter '{name}'", sort=False)
        coords = points[point]
        idx = _COORDS[c] if len(coords) == 3 else {"y": 0, "z": 1}.get(c)
        if idx is None:
            raise CamberError(f"parameter '{name}': the {axle} {point} of this planar geometry has only y and z")
        return axle, point, idx


def _analyse(job: "Kinematics", analysis: str, data: dict, label: str):
    """``job``'s analysis (canonical name) of the geometry ``data`` (a parsed geometry file): its curves."""
    from camber import kinematics as kin
    from camber.symbolic.kinematics.geometry import geometry_from_dict

    s = kin.KinematicSuspension(geometry_from_dict(data, name=label))
    if analysis == "parallel-travel":
        return kin.parallel_travel(s, job.axle, job.range, job.n)
    if analysis == "opposite-travel":
        return kin.opposite_travel(s, job.axle, job.range, job.n)
    return kin.steer_sweep(s, job.axle, job.range, job.n)


def _kinematics_metric_error(m: str, cols) -> str:
    return (f"kinematics metric '{m}': expected 'statistic:column' with a statistic of design, "
            f"{', '.join(STATISTICS)} and a column of {', '.join(cols)}")


def check_kinematics(job: "Kinematics", data: dict, label: str, metrics) -> None:
    """Check a kinematics study before its cases run: the analysis' name and every named metric
    (``'statistic:column'``, the columns those of the analysis of the unmodified geometry, run
    once here; if that run fails, the columns are left to the cases).  One-line CamberError.

    Parameters
    ----------
    job : Kinematics
    data : dict
        The parsed geometry (:meth:`Kinematics.data`).
    label : str
        The geometry's name.
    metrics : list, dict or None
        The study's metrics (None: the defaults, always valid).
    """
    analysis = canonical_name(job.analysis, ANALYSES) if isinstance(job.analysis, str) else job.analysis
    if analysis not in ANALYSES:
        raise one_of("kinematic analysis", str(job.analysis), ANALYSES, sort=False)
    named = _named_metrics(metrics) if metrics is not None else []
    for m in named:
        stat, _, col = m.partition(":")
        if not col or (stat not in STATISTICS and stat != "design"):
            raise CamberError(_kinematics_metric_error(m, ["(see the analysis' curves)"]))
    if not named:
        return
    try:
        curves = _analyse(job, analysis, data, label)
    except Exception:                       # noqa: BLE001 - the cases report their own failures
        return
    for m in named:
        if m.partition(":")[2] not in curves.columns:
            raise CamberError(_kinematics_metric_error(m, curves.columns))


def check_simulation_metrics(cm: CompiledModel, metrics) -> None:
    """Check a simulation study's named metrics (``'statistic:signal'``, :func:`signal_metric`)
    against the model's states, inputs and outputs before any case runs (one-line CamberError)."""
    names = list(cm.state_names) + list(cm.input_names) + list(cm.output_names)
    for m in _named_metrics(metrics):
        signal_metric(m, names)


def check_maneuver_metrics(cm: CompiledModel, name: str, options: dict, base: np.ndarray, metrics) -> None:
    """Check a manoeuvre study's named metrics before its cases run: the manoeuvre is run once on
    the base parameters ``base`` (SI vector) and every name must be one of its scalar metrics
    (nested ones as ``outer.inner``) or ``passed``.  If that run fails, the names are left to the
    cases (each failing case reports its own error).  One-line CamberError naming the metric and
    the valid ones."""
    named = _named_metrics(metrics) if metrics is not None else []
    if not named:
        return
    from camber.maneuvers import maneuver

    try:
        res = maneuver(name, **options).run(cm, params=base)
    except Exception:                       # noqa: BLE001 - the cases report their own failures
        return
    flat = _flatten(res.metrics)
    if res.passed is not None:
        flat["passed"] = 1.0
    for w in named:
        if w not in flat:
            raise one_of("metric", w, flat, context=f"manoeuvre '{res.maneuver}'", sort=False)


def _run_kinematics(cm, spec: dict, P) -> tuple:
    from camber.symbolic.units import to_si

    job: Kinematics = spec["kinematics"]
    names, values = spec["_names"], spec["_values"]
    base, label = job.data()
    scale = to_si(1.0, base.get("geometry", {}).get("length_unit", "m"))[0]        # file unit -> m
    where = [job.check_parameter(n, base) for n in names]
    analysis = canonical_name(job.analysis, ANALYSES)
    if analysis not in ANALYSES:
        raise one_of("kinematic analysis", job.analysis, ANALYSES, sort=False)
    N = values.shape[0]
    metrics = spec.get("metrics")
    errors: dict = {}
    out: dict = {}
    units: dict = {}
    funcs = _callable_metrics(metrics)
    keep = spec.get("histories", False)
    hist, hist_x, hist_units = None, None, {}
    import copy

    for i in range(N):
        data = copy.deepcopy(base)
        for (axle, point, k), v in zip(where, values[i]):
            pt = list(data[axle]["hardpoints"][point])
            pt[k] = float(v) / scale
            data[axle]["hardpoints"][point] = pt
        try:
            curves = _analyse(job, analysis, data, f"{label} (case {i})")
        except Exception as exc:            # noqa: BLE001 - this variation fails, not the study
            errors[i] = _message(exc)
            continue
        cols = curves.columns
        wanted = _named_metrics(metrics) if metrics is not None else \
            [f"{st}:{c}" for c in cols if c != curves.x and not c.endswith(("_FR", "_RR"))
             for st in ("design", "range")]
        for m in wanted:
            stat, _, col = m.partition(":")
            if col not in cols or stat not in STATISTICS and stat != "design":
                errors[i] = _kinematics_metric_error(m, cols)
                break
            v = np.asarray(cols[col], float)
            out.setdefault(m, np.full(N, np.nan))[i] = v[curves.design_index] if stat == "design" else \
                float(_statistic(stat, v))
            units.setdefault(m, curves.units.get(col, ""))
        for k, f in funcs.items():
            out.setdefault(k, np.full(N, np.nan))
            _apply_callables({k: f}, curves, out, i, errors)
        if keep:
            if hist is None:
                hist_x = np.asarray(cols[curves.x], float)
                hist = {c: np.full((N, hist_x.size), np.nan) for c in cols}
                hist_units = {c: curves.units.get(c, "") for c in cols}
            for c in hist:
                if c in cols and np.asarray(cols[c]).size == hist_x.size:
                    hist[c][i] = cols[c]
    for i in errors:
        for col in out.values():
            col[i] = np.nan
    histories = {"t": hist_x, "signals": hist, "units": dict(hist_units)} if keep and hist is not None else None
    return out, units, histories, errors, {"mapped": 0, "looped": N}


#: kind -> runner(cm, spec, P) -> (metrics, units, histories, errors, stats)
KINDS: dict[str, Callable] = {"simulation": _run_simulation, "maneuver": _run_maneuver,
                              "kinematics": _run_kinematics, "fits": run_fits}


def run_chunk(kind: str, spec: dict, cases: tuple) -> ChunkResult:
    """Run one chunk of a study.

    Parameters
    ----------
    kind : {'simulation', 'maneuver', 'kinematics', 'fits'}
        See :data:`KINDS` and the module docstring.
    spec : dict
        ``model`` (:class:`ModelRef`), ``simulation`` (:class:`Simulation`) or ``maneuver``
        (``(name, options)``), or ``kinematics`` (:class:`Kinematics`), or ``fits``
        (:class:`~camber.studies.fits.Fits`) with ``files`` (absolute paths, one per case number)
        and ``fits_dir``; ``metrics`` (None: the defaults), ``histories`` (bool), ``native``,
        ``threads``.
    cases : (indices, names, values)
        Case numbers, the swept parameter names and their values (n_cases x n_names, SI).

    Returns
    -------
    ChunkResult
    """
    kind = canonical_name(kind, KINDS)
    if kind not in KINDS:
        raise one_of("task kind", kind, KINDS, sort=False)
    start = time.perf_counter()
    indices, names, values = cases
    values = np.atleast_2d(np.asarray(values, float))
    if kind in ("kinematics", "fits"):
        cm, P = None, None
        spec = dict(spec, _names=list(names), _values=values, _indices=np.asarray(indices, int))
    else:
        cm = spec["model"].get()
        P = np.tile(cm.parameter_vector(spec.get("base_params")), (values.shape[0], 1))
        for k, n in enumerate(names):
            P[:, cm.parameter_names.index(n)] = values[:, k]
    metrics, units, histories, errors, stats = KINDS[kind](cm, spec, P)
    stats["seconds"] = time.perf_counter() - start
    idx = np.asarray(indices, int)
    text = stats.pop("text", None) or {}
    return ChunkResult(idx, metrics, units, {int(idx[i]): e for i, e in errors.items()}, histories, stats, text)
