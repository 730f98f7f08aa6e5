"""Simulation: run a compiled model over a time grid and return named time series.

``simulate(model, t, inputs, x0, params)`` integrates from ``t[0]`` to ``t[-1]`` and samples the
states, inputs and outputs at every ``t``.  Inputs are given by name, each as a function of time
(called on arrays), an array sampled at ``t`` (interpolated linearly inside steps), or a constant;
inputs not given are zero.  The whole horizon is one CasADi call (``mapaccum``), outputs another
(``map``).
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from typing import Callable, Mapping

import casadi as ca
import numpy as np

from camber.symbolic.errors import CamberError, one_of
from camber.symbolic.model import Model

from .compiled import CompiledModel
from .files import atomic_write
from .integrators import METHODS, trajectory_function

__all__ = ["simulate", "SimulationResult"]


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

    def to_csv(self, path, force: bool = False) -> None:
        """Write ``t`` and every signal as CSV columns (SI units, bare names), atomically."""
        names = self.names
        with atomic_write(path, "w", force=force) as fh:
            w = csv.writer(fh)
            w.writerow(["t"] + names)
            cols = np.column_stack([self.t] + [self.data[n] for n in names])
            for row in cols:
                w.writerow([repr(float(v)) for v in row])

    def plot(self, names=None, title: str | None = None):
        """A matplotlib Figure with one panel per unit, signals vs time.

        Parameters
        ----------
        names : list of str, optional
            Signals to draw; default every state and output.
        """
        import matplotlib.pyplot as plt

        names = names or (self.groups.get("states", []) + self.groups.get("outputs", []))
        for n in names:
            self[n]
        by_unit: dict[str, list[str]] = {}
        for n in names:
            by_unit.setdefault(self.units.get(n, ""), []).append(n)
        fig, axes = plt.subplots(len(by_unit), 1, sharex=True, figsize=(8, 2.2 * len(by_unit) + 0.6),
                                 squeeze=False)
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
    """Keep the few most recent lifted Functions of a compiled model (they are costly to build)."""
    if key not in cm.memo:
        while len(cm.memo) >= 8:
            cm.memo.pop(next(iter(cm.memo)))
        cm.memo[key] = build()
    return cm.memo[key]


def simulate(model: CompiledModel | Model, t, inputs: Mapping[str, Callable | np.ndarray | float] | None = None,
             x0=None, params=None, method: str = "rk4", substeps: int = 1, rtol: float = 1e-10,
             atol: float = 1e-12) -> SimulationResult:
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
    substeps : int
        Fixed-step methods take this many steps per sample interval.
    rtol, atol : float
        CVODES tolerances.

    Returns
    -------
    SimulationResult
    """
    if isinstance(model, Model):
        from .cache import compiled_for

        model = compiled_for(model)
    cm = model
    t = np.asarray(t, float).ravel()
    if t.size < 2 or not np.all(np.diff(t) > 0):
        raise CamberError("t: need at least two increasing time points")
    dt = np.diff(t)
    if np.max(np.abs(dt - dt[0])) > 1e-9 * max(1.0, abs(t[-1])):
        raise CamberError("t: the time grid must be uniform")
    if method not in METHODS:
        raise one_of("integration method", method, METHODS)
    if int(substeps) < 1:
        raise CamberError(f"substeps: must be a positive integer, got {substeps}")
    n = (t.size - 1) * (1 if method == "cvodes" else int(substeps))
    h = (t[-1] - t[0]) / n
    tk = t[0] + h * np.arange(n + 1)
    p = cm.parameter_vector(params)
    grid = _input_samples(cm, inputs, np.concatenate([tk, tk[:-1] + h / 2]), t)
    U, Umid = grid[:, : n + 1], grid[:, n + 1:]
    x_init = _initial_state(cm, x0, U[:, 0], p)
    options = {"rtol": rtol, "atol": atol} if method == "cvodes" else {}
    key = (method, n, tuple(sorted(options.items())))
    traj = _memo(cm, key, lambda: trajectory_function(cm, method, n, **options))
    # Stay in CasADi matrices between the two calls: NumPy <-> DM conversion of long arrays is slow.
    Xdm = ca.horzcat(ca.DM(x_init), traj(x_init, U[:, :-1], Umid, U[:, 1:], p, h))
    stride = n // (t.size - 1)
    if stride > 1:
        Xdm = Xdm[:, ::stride]
    U = U[:, ::stride]
    X = np.array(Xdm)
    if not np.all(np.isfinite(X)):
        raise CamberError(f"simulation of '{cm.name}' with '{method}' diverged (non-finite states); "
                          "reduce the time step or use 'semi-implicit' or 'cvodes'")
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
