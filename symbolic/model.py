"""The symbolic model: what ``camber.symbolic`` hands to ``camber.codegen``.

A :class:`Model` holds named states (coordinates q and speeds u), inputs, parameters (SymPy
symbols with default values and units from a :class:`~camber.symbolic.parameters.ParameterSet`),
outputs, and the equations

    q' = N(q) u                     (kinematic equations)
    M(q) u' = f(q, u, z, inputs, p) (dynamics; M is never inverted symbolically)
    z' = g(q, u, z, inputs, p)      (auxiliary first-order states: tyre lags, controller integrators)

and an :class:`~camber.symbolic.interface.Interface` that says what every state, input and output
is (its role, wheel, unit), so that consumers bind to the model by role, never by name.

It prints itself (``str``, :meth:`latex`), counts its operations before and after common
subexpression elimination, and linearises about an operating point.  It imports no CasADi.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import sympy as sp
from sympy.printing.latex import LatexPrinter as _LatexPrinter
from sympy.printing.str import StrPrinter as _StrPrinter

from . import operating_point
from .errors import CamberError, one_of
from .interface import Interface, Port
from .mechanics.kinematics import dot
from .parameters import ParameterSet, optional_module

__all__ = ["Model", "OperationCounts", "LONG_EQUATIONS", "LATEX_ROWS", "LATEX_NODES", "in_contact",
           "statespace_system"]

#: above this many operations (before CSE) a model prints its equations in CSE form
LONG_EQUATIONS = 5000
#: Jupyter's view of a model (``_repr_latex_``) shows at most this many equation rows ...
LATEX_ROWS = 16
#: ... and elides any expression (a mass-matrix entry, a forcing row) of more tree nodes than this
LATEX_NODES = 400
#: ... and any row whose LaTeX is longer than this many characters
LATEX_ROW_CHARS = 3000


def _digest(expr, memo: dict) -> bytes:
    """SHA-256 of an expression's tree (or a matrix's shape and entries), each distinct subtree
    hashed once: linear in the expression's DAG, where ``srepr``/``str`` walk (and ``str`` sorts)
    every repeated subtree again (35 s of printing for a 7-DoF model with four Magic Formula tyres)."""
    if isinstance(expr, sp.MatrixBase):
        h = hashlib.sha256(repr(expr.shape).encode())
        for e in expr:
            h.update(_digest(e, memo))
        return h.digest()
    d = memo.get(expr)
    if d is None:
        if expr.args:
            h = hashlib.sha256(type(expr).__name__.encode())
            for a in expr.args:
                h.update(_digest(a, memo))
        else:
            h = hashlib.sha256(sp.srepr(expr).encode())
        d = memo[expr] = h.digest()
    return d


#: a subtree with at most this many distinct nodes is counted by ``sympy.count_ops`` itself
_SMALL_TREE = 2000


def _tree_size(expr, memo: dict) -> int:
    """Number of nodes of the expression *tree* (repeats counted), in time linear in its DAG."""
    hit = memo.get(id(expr))
    if hit is not None and hit[0] is expr:
        return hit[1]
    n = 1 + sum(_tree_size(a, memo) for a in expr.args)
    memo[id(expr)] = (expr, n)
    return n


def _count_ops(expr, memo: dict, sizes: dict | None = None, top: bool = True) -> int:
    """``sympy.count_ops`` of an expression tree, in time linear in its DAG.

    ``count_ops`` walks every repeated subtree again (minutes for a 14-DOF model with Magic Formula
    tyres: 1.8 million operations in about 3000 distinct nodes).  Here each distinct node is counted
    once, as ``count_ops`` of the node with its arguments replaced by symbols plus its arguments'
    counts; an expression of at most ``_SMALL_TREE`` tree nodes is counted by ``count_ops`` itself,
    so small models get exactly its numbers.
    """
    sizes = memo.setdefault("__sizes__", {}) if sizes is None else sizes
    hit = memo.get(id(expr))
    if hit is not None and hit[0] is expr:
        return hit[1]
    if expr.is_Atom or not expr.args:
        n = 0
    elif top and _tree_size(expr, sizes) <= _SMALL_TREE:
        n = int(sp.count_ops(expr))
    else:
        children = sum(_count_ops(a, memo, sizes, top=False) for a in expr.args)
        if isinstance(expr, (sp.Piecewise, sp.functions.elementary.piecewise.ExprCondPair)):
            own = int(isinstance(expr, sp.Piecewise))          # count_ops counts one PIECEWISE
        else:
            try:
                with sp.evaluate(False):
                    own = int(sp.count_ops(expr.func(*[a if a.is_Atom else sp.Dummy() for a in expr.args])))
            except Exception:   # a node that cannot hold bare symbols (a Boolean's arguments ...)
                own = 1
        n = own + children
    memo[id(expr)] = (expr, n)
    return n


def in_contact(matrix: sp.Matrix) -> sp.Matrix:
    """``matrix`` with every ``Piecewise`` taking its first branch (unilateral elements closed).

    The static-equilibrium start and the compiled ``contact_forcing`` use it.  Rebuilt once per
    distinct subexpression (``Basic.replace`` walks every repeated subtree: 430 s on Model B with
    Calspan tyres, 39 million visits), without re-evaluation.
    """
    memo: dict = {}

    def rebuild(e):
        hit = memo.get(id(e))
        if hit is not None and hit[0] is e:
            return hit[1]
        if e.is_Atom or not e.args:
            out = e
        else:
            if isinstance(e, sp.Piecewise):
                out = rebuild(e.args[0].expr)
            else:
                args = [rebuild(a) for a in e.args]
                out = e.func(*args) if any(a is not b for a, b in zip(args, e.args)) else e
        memo[id(e)] = (e, out)
        return out

    with sp.evaluate(False):
        return sp.Matrix(matrix.shape[0], matrix.shape[1], [rebuild(sp.sympify(e)) for e in matrix])


def statespace_system(A, B, C, D, states: Sequence[str], inputs: Sequence[str], outputs: Sequence[str],
                      name: str):
    """A ``control.StateSpace`` with named states, inputs and outputs (python-control >= 0.10).

    Shared by :meth:`Model.state_space` and :meth:`camber.codegen.compiled.CompiledModel.state_space`;
    python-control is imported here, on first use (``pip install 'camber[control]'``).

    Parameters
    ----------
    A, B, C, D : array_like
        x' = A x + B w, y = C x + D w (deviations from the operating point; SI).
    states, inputs, outputs : sequence of str
        Signal names, in the matrices' order.
    name : str
        The system's name.

    Returns
    -------
    control.StateSpace
    """
    ct = optional_module("control", f"the state-space form of model '{name}'")
    return ct.ss(np.asarray(A, float), np.asarray(B, float), np.asarray(C, float), np.asarray(D, float),
                 states=list(states), inputs=list(inputs), outputs=list(outputs), name=name)


def _free_symbols(matrices) -> set:
    """Free symbols of matrices of expressions, each distinct subexpression visited once (a DAG
    walk; ``Basic.free_symbols`` revisits every shared subtree: 11 s for Maalej's Model A with four
    Magic Formula tyres, whose expressions have about 3000 distinct nodes)."""
    seen, out = set(), set()
    stack = [e for m in matrices for e in m]
    while stack:
        e = stack.pop()
        if e in seen:
            continue
        seen.add(e)
        if isinstance(e, sp.Symbol):
            out.add(e)
        else:
            stack.extend(a for a in e.args if isinstance(a, sp.Basic))
    return out


@dataclass(frozen=True)
class OperationCounts:
    """Operation counts of a model's expressions (M, f, q', outputs), before and after a joint CSE."""

    before_cse: int
    after_cse: int
    subexpressions: int

    def __str__(self) -> str:
        out = _StrPrinter({"order": "none"}).doprint   # the sorting printer takes seconds on a 14-DOF model
        return (f"{self.before_cse} operations before CSE, {self.after_cse} after "
                f"({self.subexpressions} common subexpressions)")


def signal_names(outputs, output_names: Sequence[str], state_names: Sequence[str], model: str) -> list[str]:
    """The signals of a state-space model's C and D rows: ``outputs`` (output or state names, or one
    name) checked against the model's, or every output (every state if it has none).

    Raises
    ------
    CamberError
        One line naming the unknown signal, the model and the valid names.
    """
    if outputs is None:
        return list(output_names or state_names)
    names = [outputs] if isinstance(outputs, str) else list(outputs)
    for k in names:
        if k not in output_names and k not in state_names:
            raise one_of("output or state", k, list(output_names) + list(state_names), context=f"model '{model}'",
                         sort=False)
    return names


@dataclass
class Model:
    """A vehicle (or any mechanical) model in symbolic form.

    Parameters
    ----------
    name : str
    coordinates, speeds : sequence of sympy.Symbol
        q [m or rad] and u [m/s or rad/s].
    kinematics : sympy.Matrix
        q' as a function of (q, u), one row per coordinate.
    mass_matrix : sympy.Matrix
        M(q), n_u x n_u.
    forcing : sympy.Matrix
        f(q, u, inputs, parameters), n_u x 1.
    inputs : sequence of sympy.Symbol
    parameters : ParameterSet
        Defaults, units and provenance of every parameter symbol.
    outputs : dict
        ``{name: expression}`` in states, inputs, parameters and the accelerations ``u'``.
    units : dict
        SI unit of each state, input and output name.
    method : str
        The formulation that produced the equations ('lagrange' or 'newton-euler').
    description : str
    interface : Interface
        A :class:`~camber.symbolic.interface.Port` for every input and output (and for the states
        that have a meaning).  Units given there fill :attr:`units`.
    auxiliary : sequence of sympy.Symbol
        First-order states z (tyre relaxation lags, controller integrators), after q and u.
    auxiliary_rates : sympy.Matrix
        z' = g(q, u, z, inputs, p), one row per auxiliary state.
    source : str
        Where the equations come from (paper, section, equation numbers).
    """

    name: str
    coordinates: Sequence[sp.Symbol]
    speeds: Sequence[sp.Symbol]
    kinematics: sp.Matrix
    mass_matrix: sp.Matrix
    forcing: sp.Matrix
    inputs: Sequence[sp.Symbol]
    parameters: ParameterSet
    outputs: dict = field(default_factory=dict)
    units: dict = field(default_factory=dict)
    method: str = ""
    description: str = ""
    interface: Interface | None = None
    auxiliary: Sequence[sp.Symbol] = ()
    auxiliary_rates: sp.Matrix | None = None
    source: str = ""

    def __post_init__(self):
        self.coordinates = list(self.coordinates)
        self.speeds = list(self.speeds)
        self.inputs = list(self.inputs)
        self.auxiliary = list(self.auxiliary)
        self.kinematics = sp.Matrix(self.kinematics)
        self.mass_matrix = sp.Matrix(self.mass_matrix)
        self.forcing = sp.Matrix(self.forcing)
        self.auxiliary_rates = (sp.Matrix(self.auxiliary_rates) if self.auxiliary_rates is not None
                                else sp.zeros(0, 1))
        self.outputs = {k: sp.sympify(v) for k, v in self.outputs.items()}
        n = len(self.speeds)
        if self.mass_matrix.shape != (n, n) or self.forcing.shape != (n, 1):
            raise CamberError(f"model '{self.name}': M is {self.mass_matrix.shape} and f is "
                              f"{self.forcing.shape} for {n} speeds")
        if self.auxiliary_rates.shape != (len(self.auxiliary), 1):
            raise CamberError(f"model '{self.name}': {self.auxiliary_rates.shape[0]} auxiliary rates for "
                              f"{len(self.auxiliary)} auxiliary states")
        if self.interface is None:
            raise CamberError(f"model '{self.name}': no interface (a Port per input and output)")
        self.interface.check(self.state_names, self.input_names, self.output_names, f"model '{self.name}'")
        for kind, table in (("state", self.interface.states), ("input", self.interface.inputs),
                            ("output", self.interface.outputs)):
            for sig, port in table.items():
                self.units.setdefault(sig, port.unit)
        known = set(self.states) | set(self.inputs) | set(self.parameter_symbols) | set(self.accelerations)
        stray = _free_symbols(self.expressions()) - known
        if stray:
            raise CamberError(f"model '{self.name}': symbols {', '.join(sorted(map(str, stray)))} are not "
                              "states, inputs or parameters")

    # --- names -----------------------------------------------------------------------------------
    @property
    def states(self) -> list[sp.Symbol]:
        """x = (q, u, z)."""
        return self.coordinates + self.speeds + self.auxiliary

    @property
    def accelerations(self) -> list[sp.Symbol]:
        """Symbols for u' (usable in outputs)."""
        return [dot(s) for s in self.speeds]

    @property
    def state_names(self) -> list[str]:
        return [s.name for s in self.states]

    @property
    def input_names(self) -> list[str]:
        return [s.name for s in self.inputs]

    @property
    def output_names(self) -> list[str]:
        return list(self.outputs)

    @property
    def parameter_names(self) -> list[str]:
        return list(self.parameters)

    @property
    def parameter_symbols(self) -> list[sp.Symbol]:
        return [self.parameters[n].symbol for n in self.parameters]

    @property
    def degrees_of_freedom(self) -> int:
        return len(self.speeds)

    def parameter_values(self, overrides: Mapping[str, float] | None = None) -> np.ndarray:
        """Parameter vector (SI) in :attr:`parameter_names` order, defaults updated by ``overrides``."""
        ps = self.parameters.updated(overrides or {}, where=f"model '{self.name}'")
        return np.array([ps[n].value for n in self.parameter_names], dtype=float)

    def index(self, kind: str, name: str) -> int:
        """Position of a state, input, parameter or output name; clear error listing the valid ones."""
        names = {"state": self.state_names, "input": self.input_names,
                 "parameter": self.parameter_names, "output": self.output_names}[kind]
        if name not in names:
            raise one_of(kind, name, names, context=f"model '{self.name}'", sort=False)
        return names.index(name)

    # --- expressions -----------------------------------------------------------------------------
    def expressions(self) -> list[sp.Matrix]:
        """[M, f, q', outputs, z'] — everything that is compiled."""
        outs = sp.Matrix(list(self.outputs.values())) if self.outputs else sp.zeros(0, 1)
        return [self.mass_matrix, self.forcing, self.kinematics, outs, self.auxiliary_rates]

    def input_positions(self) -> list:
        """Per input, its port's ``position`` (an expression in parameters, a number, or 0)."""
        return [sp.sympify(self.interface.inputs[n].position or 0) for n in self.input_names]

    def input_ratios(self) -> list:
        """Per input, its port's steering ``ratio`` (an expression in parameters, a number, or 1)."""
        return [sp.sympify(self.interface.inputs[n].ratio or 1) for n in self.input_names]

    def fingerprint(self) -> str:
        """SHA-256 of the model's expressions and names (the compile-cache key)."""
        h, memo = hashlib.sha256(), {}
        for part in (self.name, self.state_names, self.input_names, self.parameter_names,
                     self.output_names, repr(self.interface.to_dict()), *self.expressions(),
                     *self.input_positions(), *self.input_ratios()):
            h.update(_digest(part, memo) if isinstance(part, (sp.Basic, sp.MatrixBase)) else repr(part).encode())
        return h.hexdigest()

    def _cse(self):
        """(replacements, reduced expressions, counts) of one joint CSE pass, computed once."""
        memo = self.__dict__.get("_cse_memo")
        key = self.fingerprint()
        if memo is None or memo[0] != key:
            flat = [e for m in self.expressions() for e in m]
            counted: dict = {}
            before = sum(_count_ops(sp.sympify(e), counted) for e in flat)
            replacements, reduced = sp.cse(flat, order="none")
            after = sum(sp.count_ops(r) for _, r in replacements) + sum(sp.count_ops(e) for e in reduced)
            memo = (key, replacements, reduced, OperationCounts(int(before), int(after), len(replacements)))
            self.__dict__["_cse_memo"] = memo
        return memo[1:]

    def operation_counts(self) -> OperationCounts:
        """Operations in M, f, q', outputs and z', before and after a joint common-subexpression pass."""
        return self._cse()[2]

    def __str__(self) -> str:
        out = _StrPrinter({"order": "none"}).doprint   # the sorting printer takes seconds on a 14-DOF model
        lines = [f"Model '{self.name}' ({self.method}): {self.degrees_of_freedom} degrees of freedom",
                 f"  coordinates q: {', '.join(map(str, self.coordinates))}",
                 f"  speeds u:      {', '.join(map(str, self.speeds))}",
                 f"  inputs:        {', '.join(map(str, self.inputs)) or '(none)'}",
                 f"  parameters:    {', '.join(self.parameter_names)}",
                 f"  auxiliary z:   {', '.join(map(str, self.auxiliary)) or '(none)'}",
                 f"  outputs:       {', '.join(self.output_names) or '(none)'}",
                 f"  input roles:   {self.interface.summary('input') or '(none)'}",
                 "  kinematic equations q' = N(q) u:"]
        for q, k in zip(self.coordinates, self.kinematics):
            lines.append(f"    {dot(q)} = {out(k)}")
        replacements, reduced, counts = self._cse()
        if counts.before_cse > LONG_EQUATIONS:   # print the CSE form: the expanded one runs to megabytes
            n_m = len(self.mass_matrix)
            n_f = len(self.forcing) + len(self.kinematics)
            M_red = sp.Matrix(self.mass_matrix.shape[0], self.mass_matrix.shape[1], reduced[:n_m])
            f_red = reduced[n_m:n_m + len(self.forcing)]
            g_red = reduced[n_m + n_f + len(self.outputs):]
            lines.append(f"  common subexpressions ({len(replacements)}; the expanded equations have "
                         f"{counts.before_cse} operations):")
            lines += [f"    {sym} = {out(e)}" for sym, e in replacements]
        else:
            M_red, f_red, g_red = self.mass_matrix, list(self.forcing), list(self.auxiliary_rates)
        lines.append("  equations of motion M(q) u' = f:")
        for i, u in enumerate(self.speeds):
            lhs = " + ".join(f"({out(M_red[i, j])})*{dot(s)}"
                             for j, s in enumerate(self.speeds) if M_red[i, j] != 0)
            lines.append(f"    {lhs} = {out(f_red[i])}")
        if self.auxiliary:
            lines.append("  auxiliary states z' = g:")
            for z, g in zip(self.auxiliary, g_red):
                lines.append(f"    {dot(z)} = {out(g)}")
        lines.append(f"  {counts}")
        return "\n".join(lines)

    def latex(self) -> str:
        """The equations as a LaTeX ``align`` block (kinematics, then M u' = f row by row)."""
        tex = _LatexPrinter({"order": "none"}).doprint
        rows = []
        for q, k in zip(self.coordinates, self.kinematics):
            rows.append(f"{tex(dot(q))} &= {tex(k)}")
        for i in range(self.degrees_of_freedom):
            lhs = " + ".join(f"\\left({tex(self.mass_matrix[i, j])}\\right) {tex(dot(s))}"
                             for j, s in enumerate(self.speeds) if self.mass_matrix[i, j] != 0)
            rows.append(f"{lhs} &= {tex(self.forcing[i])}")
        for z, g in zip(self.auxiliary, self.auxiliary_rates):
            rows.append(f"{tex(dot(z))} &= {tex(g)}")
        return "\\begin{align}\n" + " \\\\\n".join(rows) + "\n\\end{align}\n"

    def _repr_latex_(self) -> str:
        r"""Jupyter's view: the equations q' = N(q) u, M(q) u' = f and z' = g as a LaTeX ``aligned`` block.

        Bounded in size for big models: at most :data:`LATEX_ROWS` rows (the rest counted in a
        note), an expression of more than :data:`LATEX_NODES` tree nodes shown as
        :math:`[\ldots]_n` (n its node count) and a row longer than :data:`LATEX_ROW_CHARS`
        characters shown the same way; :meth:`latex` prints everything.
        """
        tex = _LatexPrinter({"order": "none"}).doprint
        sizes: dict = {}
        elided = False

        def show(e) -> str:
            nonlocal elided
            n = _tree_size(sp.sympify(e), sizes)
            if n > LATEX_NODES:
                elided = True
                return f"\\left[\\ldots\\right]_{{{n}}}"
            return tex(e)

        def row(lhs: str, rhs_expr, lhs_nodes: int = 0) -> str:
            nonlocal elided
            rhs = show(rhs_expr)
            if len(lhs) > LATEX_ROW_CHARS // 2:
                elided, lhs = True, f"\\left[\\ldots\\right]_{{{lhs_nodes}}}"
            if len(rhs) > LATEX_ROW_CHARS // 2:
                elided, rhs = True, f"\\left[\\ldots\\right]_{{{_tree_size(sp.sympify(rhs_expr), sizes)}}}"
            return f"{lhs} &= {rhs}"

        def dynamics(i: int) -> str:
            terms = [(self.mass_matrix[i, j], s) for j, s in enumerate(self.speeds) if self.mass_matrix[i, j] != 0]
            lhs = " + ".join(f"\\left({show(m)}\\right) {tex(dot(s))}" for m, s in terms) or "0"
            return row(lhs, self.forcing[i], sum(_tree_size(sp.sympify(m) * s, sizes) for m, s in terms))

        n_kin, n_dyn, n_aux = len(self.coordinates), self.degrees_of_freedom, len(self.auxiliary)
        total = n_kin + n_dyn + n_aux
        makers = ([lambda i=i: row(tex(dot(self.coordinates[i])), self.kinematics[i]) for i in range(n_kin)]
                  + [lambda i=i: dynamics(i) for i in range(n_dyn)]
                  + [lambda i=i: row(tex(dot(self.auxiliary[i])), self.auxiliary_rates[i]) for i in range(n_aux)])
        if total > LATEX_ROWS:      # show the start of each block rather than the kinematics only
            share = [min(n, max(1, LATEX_ROWS * n // total)) for n in (n_kin, n_dyn, n_aux)]
            starts = (0, n_kin, n_kin + n_dyn)
            chosen = [starts[b] + k for b in range(3) for k in range(share[b])][:LATEX_ROWS]
        else:
            chosen = list(range(total))
        name = self.name.replace("_", "\\_")
        head = (f"&\\text{{model {name} ({self.method or 'equations'}): {n_dyn} degrees of freedom, "
                f"{len(self.inputs)} inputs, {len(self.parameter_names)} parameters}}")
        rows = [head]
        last = -1
        for k in chosen:
            if k != last + 1:
                rows.append("&\\;\\vdots")
            rows.append(makers[k]())
            last = k
        if last != total - 1:
            rows.append("&\\;\\vdots")
        notes = []
        if len(chosen) < total:
            notes.append(f"{len(chosen)} of {total} rows shown")
        if elided:
            notes.append("[...]_n: an expression of n tree nodes, elided")
        if notes:
            rows.append(f"&\\text{{({'; '.join(notes)}; Model.latex() prints everything)}}")
        return "$$\\begin{aligned}\n" + " \\\\\n".join(rows) + "\n\\end{aligned}$$"

    # --- numeric helpers (NumPy, not CasADi) ------------------------------------------------------
    def _numeric(self, exprs, with_acc: bool = False):
        args = self.states + self.inputs + self.parameter_symbols + (self.accelerations if with_acc else [])
        return sp.lambdify(args, exprs, modules="numpy", cse=True)

    def _args(self, x, w, p):
        x = np.zeros(len(self.states)) if x is None else np.asarray(x, float)
        w = np.zeros(len(self.inputs)) if w is None else np.asarray(w, float)
        p = self.parameter_values() if p is None else np.asarray(p, float)
        if x.shape != (len(self.states),) or w.shape != (len(self.inputs),) or p.shape != (len(self.parameter_names),):
            raise CamberError(f"model '{self.name}': expected {len(self.states)} states, {len(self.inputs)} inputs "
                              f"and {len(self.parameter_names)} parameters, got {x.size}, {w.size}, {p.size}")
        return [*x, *w, *p]

    def linearize(self, x=None, inputs=None, params=None) -> tuple[np.ndarray, np.ndarray]:
        """State-space matrices A = d(x')/dx, B = d(x')/d(inputs) at an operating point.

        Assembled from the symbolic pieces by :func:`camber.symbolic.operating_point.state_space`
        (the compiled model differentiates its own graph; the two are tested against each other).

        Parameters
        ----------
        x : array_like, optional
            Operating-point states (SI), default zeros.
        inputs : array_like, optional
            Operating-point inputs (SI), default zeros.
        params : array_like, optional
            Parameter vector in :attr:`parameter_names` order, default the parameter set's values.

        Returns
        -------
        A, B : numpy.ndarray

        See Also
        --------
        state_space : the same linearisation as a ``control.StateSpace`` with C, D of the outputs.
        """
        x_sym = sp.Matrix(self.states)
        w_sym = sp.Matrix(self.inputs) if self.inputs else sp.zeros(0, 1)
        n, nw, nx = len(self.speeds), len(self.inputs), len(self.states)
        Ma = self.mass_matrix * sp.Matrix(self.accelerations)
        jw = (lambda m: m.jacobian(w_sym) if nw else sp.zeros(m.shape[0], 0))
        g = self.auxiliary_rates
        jac = [self.kinematics.jacobian(x_sym), self.forcing.jacobian(x_sym), Ma.jacobian(x_sym),
               jw(self.forcing), g.jacobian(x_sym) if g.shape[0] else sp.zeros(0, nx), jw(g),
               self.mass_matrix, self.forcing, jw(self.kinematics)]
        fn = self._numeric(jac, with_acc=True)
        args = self._args(x, inputs, params)
        M0, f0 = [np.asarray(v, float) for v in fn(*args, *np.zeros(n))[6:8]]
        a0 = np.linalg.solve(M0, f0.ravel())
        Kx, Fx, MAx, Fw, Gx, Gw, M, _, Kw = [np.asarray(v, float) for v in fn(*args, *a0)]
        return operating_point.state_space(Kx.reshape(-1, nx), Fx.reshape(n, nx), MAx.reshape(n, nx),
                                           Fw.reshape(n, nw), Gx, Gw, M, Kw)

    def output_matrices(self, x=None, inputs=None, params=None,
                        outputs: Sequence[str] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """C = dy/dx and D = dy/d(inputs) of outputs y at an operating point (the y = C x + D w of a
        linearisation; :meth:`linearize` gives A and B).

        An output may depend on the accelerations u' (a body acceleration); with u' = M^-1 f,
        dy/dx = dy/dx|_u' + dy/du' A_u and dy/dw = dy/dw|_u' + dy/du' B_u, where A_u and B_u are the
        speed rows of :meth:`linearize`'s A and B.

        Parameters
        ----------
        x : array_like, optional
            Operating-point states (SI), default zeros.
        inputs : array_like, optional
            Operating-point inputs (SI), default zeros.
        params : array_like, optional
            Parameter vector in :attr:`parameter_names` order, default the parameter set's values.
        outputs : sequence of str, optional
            Output or state names (a state's row is a unit row); default every output, or every
            state when the model declares no outputs.

        Returns
        -------
        C, D : numpy.ndarray
            (len(outputs), n_states) and (len(outputs), n_inputs), SI.
        """
        names = self._signal_names(outputs)
        nx, nw, nq, n = len(self.states), len(self.inputs), len(self.coordinates), len(self.speeds)
        picked = [self.outputs[k] for k in names if k in self.outputs]
        C = np.zeros((len(names), nx))
        D = np.zeros((len(names), nw))
        if picked:
            y = sp.Matrix(picked)
            w_sym = sp.Matrix(self.inputs) if nw else sp.zeros(0, 1)
            jac = [y.jacobian(sp.Matrix(self.states)),
                   y.jacobian(w_sym) if nw else sp.zeros(len(picked), 0),
                   y.jacobian(sp.Matrix(self.accelerations)) if n else sp.zeros(len(picked), 0),
                   self.mass_matrix, self.forcing]
            fn = self._numeric(jac, with_acc=True)
            args = self._args(x, inputs, params)
            M0, f0 = [np.asarray(v, float) for v in fn(*args, *np.zeros(n))[3:5]]
            a0 = np.linalg.solve(M0, f0.ravel())
            Yx, Yw, Ya = [np.asarray(v, float) for v in fn(*args, *a0)[:3]]
            A, B = self.linearize(x, inputs, params)
            Ya = Ya.reshape(len(picked), n)
            Cy = Yx.reshape(len(picked), nx) + Ya @ A[nq:nq + n]
            Dy = Yw.reshape(len(picked), nw) + Ya @ B[nq:nq + n]
            rows = [i for i, k in enumerate(names) if k in self.outputs]
            C[rows], D[rows] = Cy, Dy
        for i, k in enumerate(names):
            if k not in self.outputs:
                C[i, self.state_names.index(k)] = 1.0
        return C, D

    def _signal_names(self, outputs) -> list[str]:
        return signal_names(outputs, self.output_names, self.state_names, self.name)

    def state_space(self, x="equilibrium", inputs=None, params=None, outputs: Sequence[str] | None = None):
        """The linearisation as a ``control.StateSpace`` with named states, inputs and outputs.

        x' = A x + B w, y = C x + D w in deviations from the operating point, with A, B from
        :meth:`linearize` and C, D from :meth:`output_matrices`; python-control then gives Bode
        plots (``control.bode_plot``), poles, LQR and the like.  Needs python-control >= 0.10
        (``pip install 'camber[control]'``).

        Parameters
        ----------
        x : array_like or 'equilibrium'
            Operating-point states (SI); default ``'equilibrium'``: :meth:`static_equilibrium`
            under ``inputs``, as :meth:`camber.codegen.compiled.CompiledModel.state_space` does, so
            the same call gives the same system on both.  (:meth:`linearize` and
            :meth:`output_matrices` default to zero states instead; a tyre with a unilateral
            contact is only stiff at the equilibrium: the quarter car at zero states has its tyre
            just touching, and slack.)
        inputs : array_like, optional
            Operating-point inputs (SI), default zeros.
        params : array_like, optional
            Parameter vector in :attr:`parameter_names` order, default the parameter set's values.
        outputs : sequence of str, optional
            Output or state names; default every output (every state when there are none).

        Returns
        -------
        control.StateSpace
            Named ``states`` (:attr:`state_names`), ``inputs`` (:attr:`input_names`) and
            ``outputs``; SI units (the units are in :attr:`units`).

        Raises
        ------
        CamberError
            For an unknown output name, wrong vector sizes, or python-control not installed.
        """
        if isinstance(x, str):
            if x != "equilibrium":
                raise CamberError(f"model '{self.name}': x must be a state vector or 'equilibrium', got {x!r}")
            x = self.static_equilibrium(inputs, params)
        elif x is None:
            raise CamberError(f"model '{self.name}': x must be a state vector or 'equilibrium' (the default), "
                              "got None")
        names = self._signal_names(outputs)
        A, B = self.linearize(x, inputs, params)
        C, D = self.output_matrices(x, inputs, params, names)
        return statespace_system(A, B, C, D, self.state_names, self.input_names, names, self.name)

    def static_equilibrium(self, inputs=None, params=None, q0=None, tol: float = 1e-10) -> np.ndarray:
        """State vector at rest (u = 0) with f = 0 and z' = 0, by Newton's method
        (:func:`camber.symbolic.operating_point.static_equilibrium`, shared with the compiled model).

        Parameters
        ----------
        inputs : array_like, optional
            Constant inputs (SI), default zeros.
        params : array_like, optional
            Parameter vector in :attr:`parameter_names` order, default the set's values.
        q0 : array_like, optional
            Starting coordinates (and auxiliary states after them).

        Raises
        ------
        CamberError
            If the iteration does not converge (e.g. no static stiffness in some coordinate).
        """
        nq, nu, nz = len(self.coordinates), len(self.speeds), len(self.auxiliary)
        unknowns = sp.Matrix(self.coordinates + self.auxiliary)
        full = sp.Matrix.vstack(self.forcing, self.auxiliary_rates)
        contact = in_contact(full)
        fns = {which: self._numeric([r, r.jacobian(unknowns)]) for which, r in (("full", full), ("contact", contact))}

        def residual(v, which):
            x = np.concatenate([v[:nq], np.zeros(nu), v[nq:]])
            return [np.asarray(a, float) for a in fns[which](*self._args(x, inputs, params))]

        start = None if q0 is None else np.asarray(q0, float).ravel()
        if start is not None and start.size == nq and nz:
            start = np.concatenate([start, np.zeros(nz)])
        v = operating_point.static_equilibrium(residual, nq + nz, start=start, tol=tol,
                                               context=f"model '{self.name}'")
        return np.concatenate([v[:nq], np.zeros(nu), v[nq:]])
