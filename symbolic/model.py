"""The symbolic model: what ``camber.symbolic`` hands to ``camber.codegen``.

A :class:`Model` holds named states (coordinates q and speeds u), inputs, parameters (SymPy
symbols with default values and units from a :class:`~camber.symbolic.parameters.ParameterSet`),
outputs, and the equations

    q' = N(q) u                     (kinematic equations)
    M(q) u' = f(q, u, inputs, p)    (dynamics; M is never inverted symbolically)

It prints itself (``str``, :meth:`latex`), counts its operations before and after common
subexpression elimination, and linearises about an operating point.  It imports no CasADi.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import sympy as sp

from .errors import CamberError, one_of
from .mechanics.kinematics import dot
from .parameters import ParameterSet

__all__ = ["Model", "OperationCounts"]


@dataclass(frozen=True)
class OperationCounts:
    """Operation counts of a model's expressions (M, f, q', outputs), before and after a joint CSE."""

    before_cse: int
    after_cse: int
    subexpressions: int

    def __str__(self) -> str:
        return (f"{self.before_cse} operations before CSE, {self.after_cse} after "
                f"({self.subexpressions} common subexpressions)")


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

    def __post_init__(self):
        self.coordinates = list(self.coordinates)
        self.speeds = list(self.speeds)
        self.inputs = list(self.inputs)
        self.kinematics = sp.Matrix(self.kinematics)
        self.mass_matrix = sp.Matrix(self.mass_matrix)
        self.forcing = sp.Matrix(self.forcing)
        self.outputs = {k: sp.sympify(v) for k, v in self.outputs.items()}
        n = len(self.speeds)
        if self.mass_matrix.shape != (n, n) or self.forcing.shape != (n, 1):
            raise CamberError(f"model '{self.name}': M is {self.mass_matrix.shape} and f is "
                              f"{self.forcing.shape} for {n} speeds")
        known = set(self.states) | set(self.inputs) | set(self.parameter_symbols) | set(self.accelerations)
        stray = set().union(*(e.free_symbols for e in self.expressions())) - known
        if stray:
            raise CamberError(f"model '{self.name}': symbols {', '.join(sorted(map(str, stray)))} are not "
                              "states, inputs or parameters")

    # --- names -----------------------------------------------------------------------------------
    @property
    def states(self) -> list[sp.Symbol]:
        """x = (q, u)."""
        return self.coordinates + self.speeds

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
        """[M, f, q', outputs] — everything that is compiled."""
        outs = sp.Matrix(list(self.outputs.values())) if self.outputs else sp.zeros(0, 1)
        return [self.mass_matrix, self.forcing, self.kinematics, outs]

    def fingerprint(self) -> str:
        """SHA-256 of the model's expressions and names (the compile-cache key)."""
        h = hashlib.sha256()
        for part in (self.name, self.state_names, self.input_names, self.parameter_names,
                     self.output_names, *self.expressions()):
            h.update(sp.srepr(part).encode() if isinstance(part, sp.Basic) else repr(part).encode())
        return h.hexdigest()

    def operation_counts(self) -> OperationCounts:
        """Operations in M, f, q' and outputs, before and after a joint common-subexpression pass."""
        flat = [e for m in self.expressions() for e in m]
        before = sum(sp.count_ops(e) for e in flat)
        replacements, reduced = sp.cse(flat, order="none")
        after = sum(sp.count_ops(r) for _, r in replacements) + sum(sp.count_ops(e) for e in reduced)
        return OperationCounts(int(before), int(after), len(replacements))

    def __str__(self) -> str:
        lines = [f"Model '{self.name}' ({self.method}): {self.degrees_of_freedom} degrees of freedom",
                 f"  coordinates q: {', '.join(map(str, self.coordinates))}",
                 f"  speeds u:      {', '.join(map(str, self.speeds))}",
                 f"  inputs:        {', '.join(map(str, self.inputs)) or '(none)'}",
                 f"  parameters:    {', '.join(self.parameter_names)}",
                 f"  outputs:       {', '.join(self.output_names) or '(none)'}",
                 "  kinematic equations q' = N(q) u:"]
        for q, k in zip(self.coordinates, self.kinematics):
            lines.append(f"    {dot(q)} = {k}")
        lines.append("  equations of motion M(q) u' = f:")
        for i, u in enumerate(self.speeds):
            lhs = " + ".join(f"({self.mass_matrix[i, j]})*{dot(s)}"
                             for j, s in enumerate(self.speeds) if self.mass_matrix[i, j] != 0)
            lines.append(f"    {lhs} = {self.forcing[i]}")
        lines.append(f"  {self.operation_counts()}")
        return "\n".join(lines)

    def latex(self) -> str:
        """The equations as a LaTeX ``align`` block (kinematics, then M u' = f row by row)."""
        rows = []
        for q, k in zip(self.coordinates, self.kinematics):
            rows.append(f"{sp.latex(dot(q))} &= {sp.latex(k)}")
        for i in range(self.degrees_of_freedom):
            lhs = " + ".join(f"\\left({sp.latex(self.mass_matrix[i, j])}\\right) {sp.latex(dot(s))}"
                             for j, s in enumerate(self.speeds) if self.mass_matrix[i, j] != 0)
            rows.append(f"{lhs} &= {sp.latex(self.forcing[i])}")
        return "\\begin{align}\n" + " \\\\\n".join(rows) + "\n\\end{align}\n"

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

        With a = M^-1 f at the point, d(u')/dz = M^-1 (df/dz - d(M a)/dz) for z in (x, inputs).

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
        """
        x_sym = sp.Matrix(self.states)
        w_sym = sp.Matrix(self.inputs) if self.inputs else sp.zeros(0, 1)
        a_sym = sp.Matrix(self.accelerations)
        Ma = self.mass_matrix * a_sym
        jac = [self.kinematics.jacobian(x_sym), self.forcing.jacobian(x_sym), Ma.jacobian(x_sym),
               self.forcing.jacobian(w_sym) if self.inputs else sp.zeros(len(self.speeds), 0),
               self.mass_matrix, self.forcing]
        fn = self._numeric(jac, with_acc=True)
        args = self._args(x, inputs, params)
        n = len(self.speeds)
        M0, f0 = [np.asarray(v, float) for v in fn(*args, *np.zeros(n))[4:]]
        a0 = np.linalg.solve(M0, f0.ravel())
        Kx, Fx, MAx, Fw, _, _ = [np.asarray(v, float) for v in fn(*args, *a0)]
        A = np.vstack([Kx, np.linalg.solve(M0, Fx - MAx)])
        B = np.vstack([np.zeros((len(self.coordinates), len(self.inputs))),
                       np.linalg.solve(M0, Fw.reshape(n, len(self.inputs)))])
        return A, B

    def static_equilibrium(self, inputs=None, params=None, q0=None, tol: float = 1e-10) -> np.ndarray:
        """State vector at rest (u = 0) with f = 0, by Newton's method on the forcing.

        Unilateral elements (tyres written as ``Piecewise``) make f flat where they are slack, so
        the default start is the solution with every ``Piecewise`` taking its first branch (tyres
        in contact), found by the same iteration.

        Parameters
        ----------
        inputs : array_like, optional
            Constant inputs (SI), default zeros.
        params : array_like, optional
            Parameter vector in :attr:`parameter_names` order, default the set's values.
        q0 : array_like, optional
            Starting coordinates.

        Raises
        ------
        CamberError
            If the iteration does not converge (e.g. no static stiffness in some coordinate).
        """
        q_sym = sp.Matrix(self.coordinates)
        args = lambda q: self._args(np.concatenate([q, np.zeros(len(self.speeds))]), inputs, params)

        def newton(forcing, q):
            fn = self._numeric([forcing, forcing.jacobian(q_sym)])
            scale = 1.0
            for _ in range(100):
                f, J = [np.asarray(v, float) for v in fn(*args(q))]
                f = f.ravel()
                scale = max(scale, float(np.max(np.abs(f))))
                step = np.linalg.lstsq(J, -f, rcond=None)[0]
                q = q + step
                if np.max(np.abs(step)) < tol * (1 + np.max(np.abs(q))):
                    f = np.asarray(fn(*args(q))[0], float).ravel()
                    if np.max(np.abs(f)) <= 1e-8 * scale:
                        return q
                    break
            raise CamberError(f"model '{self.name}': static equilibrium did not converge "
                              f"(residual {np.max(np.abs(f)):.3g})")

        if q0 is None:
            contact = self.forcing.replace(lambda e: isinstance(e, sp.Piecewise), lambda e: e.args[0][0])
            q0 = newton(contact, np.zeros(len(self.coordinates)))
        q = newton(self.forcing, np.asarray(q0, float))
        return np.concatenate([q, np.zeros(len(self.speeds))])
