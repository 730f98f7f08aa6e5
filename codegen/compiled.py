"""A compiled model: the symbolic equations as CasADi Functions.

``compile_model(model)`` translates M, f, q' and the outputs of a
:class:`~camber.symbolic.model.Model` to CasADi SX with one joint common-subexpression pass and
builds named Functions (all with inputs ``x``, ``u``, ``p``):

* ``rhs``: x' = (q', u') with u' from ``casadi.solve(M, f)`` (M is never inverted symbolically);
* ``jac_x``, ``jac_u``: d(x')/dx and d(x')/du;
* ``outputs``: the model's named outputs (accelerations substituted from the same solve);
* ``mass_matrix``, ``forcing`` (f stacked on the auxiliary rates z' = g), and ``contact_forcing``
  (the same with unilateral elements in contact, for the static-equilibrium start);
* ``input_positions``: each input's longitudinal position [m] from the parameters (0 where none);
  ``input_ratios``: each input's steering ratio (1 where none).

A :class:`CompiledModel` carries the names, units and default parameter values with it, so it can
be saved, loaded and simulated without the symbolic model (see :mod:`.cache`).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import casadi as ca
import numpy as np
import sympy as sp

from camber.symbolic import operating_point
from camber.symbolic.errors import CamberError, one_of
from camber.symbolic.interface import Interface
from camber.symbolic.model import Model, in_contact
from camber.symbolic.parameters import Parameter, ParameterSet

from .translate import to_casadi

__all__ = ["CompiledModel", "compile_model"]

_FUNCTIONS = ("rhs", "jac_x", "jac_u", "outputs", "mass_matrix", "forcing", "contact_forcing", "input_positions",
              "input_ratios")


@dataclass
class CompiledModel:
    """CasADi Functions of a model with its names, units and defaults.

    Attributes
    ----------
    name : str
    state_names, input_names, parameter_names, output_names : list of str
    n_coordinates : int
        Number of coordinates q (the first states); the rest are speeds u.
    defaults : numpy.ndarray
        Default parameter values (SI), :attr:`parameter_names` order.
    units : dict
        SI unit per state, input and output name.
    functions : dict of casadi.Function
        ``rhs``, ``jac_x``, ``jac_u``, ``outputs``, ``mass_matrix``, ``forcing``, ``contact_forcing``.
    info : dict
        Operation counts and the fingerprint of the symbolic expressions.
    parameter_units : list of str
    interface : Interface
        The roles of the states, inputs and outputs (positions through :meth:`input_position`).
    n_speeds : int
        Number of speeds u (after the coordinates); the remaining states are auxiliary (z).
    """

    name: str
    state_names: list
    input_names: list
    parameter_names: list
    output_names: list
    n_coordinates: int
    defaults: np.ndarray
    units: dict
    functions: dict
    info: dict = field(default_factory=dict)
    parameter_units: list = field(default_factory=list)
    interface: Interface = field(default_factory=Interface)
    n_speeds: int | None = None
    memo: dict = field(default_factory=dict, repr=False, compare=False)  # lifted Functions, per run shape
    vm: "CompiledModel | None" = field(default=None, repr=False, compare=False)  # set for native models

    def __post_init__(self):
        if self.n_speeds is None:
            self.n_speeds = len(self.state_names) - self.n_coordinates

    # --- conveniences ----------------------------------------------------------------------------
    def _input_geometry(self, function: str, name: str, params) -> float:
        if name not in self.input_names:
            raise one_of("input", name, self.input_names, context=f"model '{self.name}'", sort=False)
        return float(np.array(self.functions[function](np.zeros(self.n_states), np.zeros(self.n_inputs),
                                                       self.parameter_vector(params))).ravel()[self.input_names.index(name)])

    def input_position(self, name: str, params=None) -> float:
        """Longitudinal position [m] (+ forward of the reference point) of the wheel/axle an input acts at."""
        return self._input_geometry("input_positions", name, params)

    def input_ratio(self, name: str, params=None) -> float:
        """Steering ratio of a ``handwheel_angle`` input (handwheel / road-wheel angle; 1 for other inputs)."""
        return self._input_geometry("input_ratios", name, params)

    def find(self, kind: str, role: str, wheel: str | None = None, axle: str | None = None,
             component: str | None = None) -> str:
        """The one state/input/output with this role (see :meth:`Interface.find`)."""
        return self.interface.find(kind, role, wheel, axle, component, context=f"model '{self.name}'")

    @property
    def rhs(self) -> ca.Function:
        return self.functions["rhs"]

    @property
    def jac_x(self) -> ca.Function:
        return self.functions["jac_x"]

    @property
    def jac_u(self) -> ca.Function:
        return self.functions["jac_u"]

    @property
    def outputs(self) -> ca.Function:
        return self.functions["outputs"]

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)

    @property
    def n_params(self) -> int:
        return len(self.parameter_names)

    def parameter_vector(self, params=None) -> np.ndarray:
        """Parameter vector: defaults updated by a ``{name: SI value}`` mapping, or an array as given.

        Values are checked as a parameter file's are (finite; masses and inertias positive,
        stiffnesses and dampings non-negative).
        """
        if params is None:
            return self.defaults.copy()
        if isinstance(params, Mapping):
            p = self.defaults.copy()
            for k, v in params.items():
                if k not in self.parameter_names:
                    raise one_of("parameter", k, self.parameter_names, context=f"model '{self.name}'", sort=False)
                p[self.parameter_names.index(k)] = v
        else:
            p = np.asarray(params, float).ravel()
            if p.size != self.n_params:
                raise CamberError(f"model '{self.name}': expected {self.n_params} parameters "
                                  f"({', '.join(self.parameter_names)}), got {p.size}")
        units = self.parameter_units or [None] * self.n_params
        ParameterSet(self.name, [Parameter(n, v, u) for n, v, u in zip(self.parameter_names, p, units)],
                     source="parameters given to simulate")
        return np.asarray(p, float)

    def evaluate(self, function: str, x, u=None, p=None) -> np.ndarray:
        """Evaluate one of :attr:`functions` at a single point; returns a NumPy array."""
        if function not in self.functions:
            raise one_of("compiled function", function, self.functions)
        u = np.zeros(self.n_inputs) if u is None else u
        return np.array(self.functions[function](x, u, self.parameter_vector(p))).squeeze()

    def linearize(self, x, u=None, p=None) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) = (d(x')/dx, d(x')/du) at a point, from CasADi's exact Jacobians.

        :meth:`state_space` gives the same as a ``control.StateSpace`` with C, D of the outputs.
        """
        A = np.atleast_2d(self.evaluate("jac_x", x, u, p))
        B = np.array(self.functions["jac_u"](x, np.zeros(self.n_inputs) if u is None else u,
                                             self.parameter_vector(p))).reshape(self.n_states, self.n_inputs)
        return A.reshape(self.n_states, self.n_states), B

    def output_matrices(self, x, u=None, p=None, outputs=None) -> tuple[np.ndarray, np.ndarray]:
        """(C, D) = (dy/dx, dy/du) of outputs y at a point, from CasADi's exact Jacobians of the
        ``outputs`` Function (its accelerations are already ``solve(M, f)``, so they are included).

        Parameters
        ----------
        x : array_like
            States (SI), :attr:`state_names` order.
        u : array_like, optional
            Inputs (SI), default zeros.
        p : dict or array_like, optional
            Parameters as :meth:`parameter_vector` takes them.
        outputs : sequence of str, optional
            Output or state names (a state's row is a unit row); default every output, or every
            state when the model has no outputs.

        Returns
        -------
        C, D : numpy.ndarray
            (len(outputs), n_states) and (len(outputs), n_inputs), SI.
        """
        names = self._signal_names(outputs)
        u = np.zeros(self.n_inputs) if u is None else np.asarray(u, float)
        p = self.parameter_vector(p)
        C = np.zeros((len(names), self.n_states))
        D = np.zeros((len(names), self.n_inputs))
        if self.output_names:
            if "output_jacobians" not in self.memo:
                fy = (self.vm or self).functions["outputs"]   # a native model differentiates its VM twin
                xs, us, ps = (ca.MX.sym(k, n) for k, n in (("x", self.n_states), ("u", self.n_inputs),
                                                           ("p", self.n_params)))
                y = fy(xs, us, ps)
                self.memo["output_jacobians"] = ca.Function("output_jacobians", [xs, us, ps],
                                                            [ca.jacobian(y, xs), ca.jacobian(y, us)],
                                                            ["x", "u", "p"], ["C", "D"])
            Cy, Dy = self.memo["output_jacobians"](np.asarray(x, float), u, p)
            Cy = np.array(Cy).reshape(len(self.output_names), self.n_states)
            Dy = np.array(Dy).reshape(len(self.output_names), self.n_inputs)
        for i, k in enumerate(names):
            if k in self.output_names:
                C[i], D[i] = Cy[self.output_names.index(k)], Dy[self.output_names.index(k)]
            else:
                C[i, self.state_names.index(k)] = 1.0
        return C, D

    def _signal_names(self, outputs) -> list[str]:
        from camber.symbolic.model import signal_names

        return signal_names(outputs, self.output_names, self.state_names, self.name)

    def state_space(self, x="equilibrium", u=None, p=None, outputs=None):
        """The linearisation as a ``control.StateSpace`` with named states, inputs and outputs.

        x' = A x + B u, y = C x + D u in deviations from the operating point, with A, B from
        :meth:`linearize` and C, D from :meth:`output_matrices`; python-control then gives Bode
        plots (``control.bode_plot``), poles, LQR and the like.  Needs python-control >= 0.10
        (``pip install 'camber[control]'``).

        Parameters
        ----------
        x : array_like or 'equilibrium'
            Operating-point states (SI); default ``'equilibrium'``: the static equilibrium under
            ``u`` (:meth:`static_equilibrium`), as :meth:`camber.symbolic.model.Model.state_space`
            does, so the same call gives the same system on both (a tyre with a unilateral contact
            is only stiff there).
        u : array_like, optional
            Operating-point inputs (SI), default zeros.
        p : dict or array_like, optional
            Parameters as :meth:`parameter_vector` takes them.
        outputs : sequence of str, optional
            Output or state names; default every output (every state when there are none).

        Returns
        -------
        control.StateSpace
            Named ``states``, ``inputs`` and ``outputs``; SI units (see :attr:`units`).

        Raises
        ------
        CamberError
            For an unknown output name, wrong vector sizes, or python-control not installed.
        """
        from camber.symbolic.model import statespace_system

        if isinstance(x, str):
            if x != "equilibrium":
                raise CamberError(f"model '{self.name}': x must be a state vector or 'equilibrium', got {x!r}")
            x = self.static_equilibrium(u, p)
        x = np.asarray(x, float).ravel()
        if x.size != self.n_states:
            raise CamberError(f"model '{self.name}': x has {x.size} values for {self.n_states} states "
                              f"({', '.join(self.state_names)})")
        names = self._signal_names(outputs)
        A, B = self.linearize(x, u, p)
        C, D = self.output_matrices(x, u, p, names)
        return statespace_system(A, B, C, D, self.state_names, self.input_names, names, self.name)

    def static_equilibrium(self, u=None, p=None, tol: float = 1e-10) -> np.ndarray:
        """States at rest with the forcing and auxiliary rates zero, as a state vector
        (:func:`camber.symbolic.operating_point.static_equilibrium`, shared with the symbolic model).

        The start is the equilibrium with unilateral contacts held closed (``contact_forcing``), so
        slack tyres at the zero state do not stall the iteration.
        """
        nq, nv = self.n_coordinates, self.n_speeds
        nz = self.n_states - nq - nv
        u = np.zeros(self.n_inputs) if u is None else np.asarray(u, float)
        p = self.parameter_vector(p)
        vs = ca.SX.sym("v", nq + nz)
        x_sx = ca.vertcat(vs[:nq], ca.DM.zeros(nv), vs[nq:])
        fns = {}
        for which, name in (("contact", "contact_forcing"), ("full", "forcing")):
            r = self.functions[name](x_sx, u, p)
            fns[which] = ca.Function("fj", [vs], [r, ca.jacobian(r, vs)])

        def residual(v, which):
            return [np.array(a) for a in fns[which](v)]

        context = f"model '{self.name}' under inputs {dict(zip(self.input_names, np.round(u, 6).tolist()))}"
        v = operating_point.static_equilibrium(residual, nq + nz, tol=tol, context=context)
        return np.concatenate([v[:nq], np.zeros(nv), v[nq:]])

    # --- persistence -----------------------------------------------------------------------------
    def signatures(self) -> dict:
        """Name and input/output sparsity shapes of every Function.

        Returns
        -------
        dict
            ``{'rhs': {'name': 'rhs', 'inputs': [[nx, 1], [nu, 1], [np, 1]], 'outputs': [[nx, 1]]}, ...}``.
        """
        return {k: _signature(f) for k, f in self.functions.items()}

    def expected_signatures(self) -> dict:
        """The signatures the names, coordinates and outputs of this model imply (see :meth:`signatures`)."""
        return _expected(len(self.state_names), len(self.input_names), len(self.parameter_names),
                         len(self.output_names), self.n_coordinates, self.n_speeds)

    def to_files(self) -> dict[str, bytes]:
        """The model as files: ``meta.json`` (names, units, defaults, the sha256 and signature of
        every Function) and one ``<function>.casadi`` (CasADi's text serialisation) per Function.

        Returns
        -------
        dict of str to bytes
        """
        files = {f"{name}.casadi": fn.serialize().encode("ascii") for name, fn in self.functions.items()}
        meta = {"name": self.name, "state_names": self.state_names, "input_names": self.input_names,
                "parameter_names": self.parameter_names, "output_names": self.output_names,
                "n_coordinates": self.n_coordinates, "defaults": self.defaults.tolist(),
                "units": self.units, "info": self.info, "parameter_units": self.parameter_units,
                "interface": self.interface.to_dict(), "n_speeds": self.n_speeds,
                "functions": {name: dict(_signature(fn), sha256=hashlib.sha256(files[f"{name}.casadi"]).hexdigest())
                              for name, fn in self.functions.items()}}
        files["meta.json"] = json.dumps(meta, indent=1).encode("utf-8")
        return files

    @classmethod
    def from_files(cls, files: Mapping[str, bytes], where: str = "compiled model") -> "CompiledModel":
        """Rebuild a model from :meth:`to_files` output, verifying it first.

        Every ``<function>.casadi`` must have the sha256 recorded in ``meta.json``, deserialise to a
        Function of that name, and have the input/output shapes both recorded and implied by the
        metadata (states, inputs, parameters, outputs, coordinates).  Nothing is deserialised
        before its hash matches.

        Raises
        ------
        CamberError
            ``"<where>: function 'rhs' has outputs [[4, 1]], expected [[6, 1]]"`` and the like.
        """
        try:
            meta = json.loads(files["meta.json"].decode("utf-8"))
            recorded = meta["functions"]
        except (KeyError, ValueError, UnicodeDecodeError) as exc:
            raise CamberError(f"{where}: meta.json missing or unreadable ({exc})") from None
        expected = _expected(len(meta["state_names"]), len(meta["input_names"]), len(meta["parameter_names"]),
                             len(meta["output_names"]), int(meta["n_coordinates"]), meta.get("n_speeds"))
        functions = {}
        for name in _FUNCTIONS:
            data = files.get(f"{name}.casadi")
            if data is None or name not in recorded:
                raise CamberError(f"{where}: function '{name}' missing")
            if hashlib.sha256(data).hexdigest() != recorded[name].get("sha256"):
                raise CamberError(f"{where}: function '{name}': content hash does not match meta.json")
            fn = ca.Function.deserialize(data.decode("ascii"))
            got = _signature(fn)
            for label, want in (("recorded", {k: recorded[name].get(k) for k in got}), ("implied", expected[name])):
                for part in ("name", "inputs", "outputs"):
                    if got[part] != want[part]:
                        raise CamberError(f"{where}: function '{name}' has {part} {got[part]}, expected "
                                          f"{want[part]} ({label} by meta.json)")
            functions[name] = fn
        return cls(meta["name"], meta["state_names"], meta["input_names"], meta["parameter_names"],
                   meta["output_names"], meta["n_coordinates"], np.array(meta["defaults"], float),
                   meta["units"], functions, meta.get("info", {}), meta.get("parameter_units", []),
                   Interface.from_dict(meta.get("interface"), where), meta.get("n_speeds"))

    def save(self, directory: str | Path) -> None:
        """Write :meth:`to_files` into ``directory`` (``meta.json`` and ``<function>.casadi``)."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        for name, data in self.to_files().items():
            (d / name).write_bytes(data)

    @classmethod
    def load(cls, directory: str | Path) -> "CompiledModel":
        """Read a model written by :meth:`save`, verified as :meth:`from_files` does."""
        d = Path(directory)
        names = ["meta.json"] + [f"{n}.casadi" for n in _FUNCTIONS]
        try:
            files = {n: (d / n).read_bytes() for n in names}
        except OSError as exc:
            raise CamberError(f"{d}: cannot read compiled model: {exc}") from None
        return cls.from_files(files, where=str(d))


def _signature(fn: ca.Function) -> dict:
    return {"name": fn.name(),
            "inputs": [list(fn.sparsity_in(i).shape) for i in range(fn.n_in())],
            "outputs": [list(fn.sparsity_out(i).shape) for i in range(fn.n_out())]}


def _expected(nx: int, nu: int, npar: int, ny: int, nq: int, nv: int | None = None) -> dict:
    """Signatures of the functions of a model with these sizes (see :func:`compile_model`)."""
    nv = nx - nq if nv is None else int(nv)
    nz = nx - nq - nv
    ins = [[nx, 1], [nu, 1], [npar, 1]]
    outs = {"rhs": [nx, 1], "jac_x": [nx, nx], "jac_u": [nx, nu], "outputs": [ny, 1],
            "mass_matrix": [nv, nv], "forcing": [nv + nz, 1], "contact_forcing": [nv + nz, 1],
            "input_positions": [nu, 1], "input_ratios": [nu, 1]}
    return {k: {"name": k, "inputs": ins, "outputs": [v]} for k, v in outs.items()}


def compile_model(model: Model, *, cse: bool = True) -> CompiledModel:
    """Translate a symbolic model into CasADi Functions (no caching; see :func:`.cache.compiled`).

    Parameters
    ----------
    model : Model
    cse : bool
        Joint common-subexpression elimination of M, f, q' and the outputs before translation.

    Returns
    -------
    CompiledModel
    """
    nx, nu, npar, nv = len(model.states), len(model.inputs), len(model.parameter_names), len(model.speeds)
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", nu)
    p = ca.SX.sym("p", npar)
    acc = ca.SX.sym("acc", nv)
    symbols = {s: x[i] for i, s in enumerate(model.states)}
    symbols.update({s: u[i] for i, s in enumerate(model.inputs)})
    symbols.update({s: p[i] for i, s in enumerate(model.parameter_symbols)})
    symbols.update({s: acc[i] for i, s in enumerate(model.accelerations)})
    M, f, qdot, y, g = model.expressions()
    fg = sp.Matrix.vstack(f, g)
    contact = in_contact(fg)
    positions = sp.Matrix(model.input_positions()) if nu else sp.zeros(0, 1)
    ratios = sp.Matrix(model.input_ratios()) if nu else sp.zeros(0, 1)
    M_sx, fg_sx, qdot_sx, y_sx, fc_sx, pos_sx, rat_sx = to_casadi([M, fg, qdot, y, contact, positions, ratios],
                                                                  symbols, cse=cse)
    nz = len(model.auxiliary)
    f_sx = fg_sx[:nv, 0]
    a = ca.solve(M_sx, f_sx)
    xdot = ca.vertcat(qdot_sx, a, fg_sx[nv:, 0] if nz else ca.SX(0, 1))
    y_sx = ca.substitute(y_sx, acc, a) if y.shape[0] else ca.SX(0, 1)
    fg_sx = ca.substitute(fg_sx, acc, a)
    fc_sx = ca.substitute(fc_sx, acc, a)
    io = (["x", "u", "p"],)
    functions = {
        "rhs": ca.Function("rhs", [x, u, p], [xdot], *io, ["xdot"]),
        "jac_x": ca.Function("jac_x", [x, u, p], [ca.jacobian(xdot, x)], *io, ["A"]),
        "jac_u": ca.Function("jac_u", [x, u, p], [ca.jacobian(xdot, u)], *io, ["B"]),
        "outputs": ca.Function("outputs", [x, u, p], [y_sx], *io, ["y"]),
        "mass_matrix": ca.Function("mass_matrix", [x, u, p], [M_sx], *io, ["M"]),
        "forcing": ca.Function("forcing", [x, u, p], [fg_sx], *io, ["f"]),
        "contact_forcing": ca.Function("contact_forcing", [x, u, p], [fc_sx], *io, ["f"]),
        "input_positions": ca.Function("input_positions", [x, u, p], [ca.densify(pos_sx)], *io, ["position"]),
        "input_ratios": ca.Function("input_ratios", [x, u, p], [ca.densify(rat_sx)], *io, ["ratio"]),
    }
    counts = model.operation_counts()
    info = {"fingerprint": model.fingerprint(), "method": model.method, "description": model.description,
            "source": model.source,
            "ops_before_cse": counts.before_cse, "ops_after_cse": counts.after_cse,
            "rhs_instructions": int(functions["rhs"].n_instructions())}
    units = {k: v for k, v in model.units.items()}
    return CompiledModel(model.name, model.state_names, model.input_names, model.parameter_names,
                         model.output_names, len(model.coordinates), model.parameter_values(), units,
                         functions, info, [model.parameters[n].unit for n in model.parameter_names],
                         Interface.from_dict(model.interface.to_dict()), len(model.speeds))
