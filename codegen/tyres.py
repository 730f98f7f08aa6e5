"""Compiled tyre models: NumPy and CasADi forms generated from one symbolic source.

:func:`compile_tyre` takes a :class:`~camber.symbolic.tyres.base.TyreModel` and gives a
:class:`CompiledTyre` with

* ``forces(Fz, kappa, alpha, gamma, vx, p)``: NumPy on scalars or arrays (broadcast), generated
  by ``sympy.lambdify`` with common-subexpression elimination from the expressions with the
  parameter values folded in (zero coefficients drop out) — the fastest path for bulk evaluation;
* ``function``: a ``casadi.Function('tyre', [u, p], [y])`` with u = (Fz, kappa, alpha, gamma,
  vx, p_inflation, phit) and p the coefficient vector — for simulation right-hand sides, C code
  and fitting (use ``.map(n)`` to vectorise);
* ``evaluate_symbolic``: exact SymPy evaluation, the reference the other two are tested against.

Inputs and outputs are SI and ISO-W (see :mod:`camber.symbolic.tyres.base`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import sympy as sp

from camber.symbolic.errors import CamberError, one_of
from camber.symbolic.tyres.base import OUTPUTS, STANDARD_INPUTS, TyreModel

from .tyre_inputs import warn_inputs
from .translate import to_casadi

__all__ = ["CompiledTyre", "compile_tyre", "INPUT_NAMES"]

INPUT_NAMES = tuple(s.name for s in STANDARD_INPUTS)   # Fz, kappa, alpha, gamma, vx, p, phit
CHUNK = 8192   # points per NumPy evaluation on long arrays


def _cheaper(expr: sp.Expr) -> sp.Expr:
    """Exact identities that save transcendental calls: cos(atan(x)) = 1/sqrt(1 + x^2),
    sin(atan(x)) = x/sqrt(1 + x^2) (they occur in the combined-slip weights and Mzr)."""
    return expr.replace(lambda e: isinstance(e, (sp.cos, sp.sin)) and isinstance(e.args[0], sp.atan),
                        lambda e: (1 if isinstance(e, sp.cos) else e.args[0].args[0])
                        / sp.sqrt(1 + e.args[0].args[0] ** 2))


def _select(condlist, choicelist, default=np.nan):
    """``numpy.select`` for lambdified Piecewise, with the common two-branch case as one ``where``."""
    if len(condlist) == 2 and condlist[1] is True:
        return np.where(condlist[0], choicelist[0], choicelist[1])
    return np.select(np.broadcast_arrays(*condlist), np.broadcast_arrays(*choicelist), default=default)


@dataclass
class CompiledTyre:
    """A tyre model in NumPy and CasADi form.

    Attributes
    ----------
    model : TyreModel
        The symbolic source.
    defaults : dict
        Input values used when an input is not given: gamma = 0, vx = LONGVL (or 10 m/s),
        p = the nominal pressure, phit = 0.
    """

    model: TyreModel
    defaults: dict
    _numpy: dict = field(default_factory=dict, repr=False)
    _function: ca.Function | None = field(default=None, repr=False)

    @property
    def name(self) -> str:
        return self.model.name

    @property
    def output_names(self) -> list[str]:
        """Standard outputs first (Fx, Fy, Mx, My, Mz), then the model's extra quantities."""
        return list(OUTPUTS) + [k for k in self.model.outputs if k not in OUTPUTS]

    @property
    def parameter_names(self) -> list[str]:
        return self.model.parameter_names

    @property
    def parameter_values(self) -> np.ndarray:
        return np.array([self.model.parameters[n].value for n in self.model.parameters], float)

    # --- NumPy ----------------------------------------------------------------------------------
    def _numpy_fn(self, outputs: tuple[str, ...]):
        if outputs not in self._numpy:
            values = self.model.parameters.defaults()
            exprs = [_cheaper(self.model.expression(o).xreplace(values)) for o in outputs]
            self._numpy[outputs] = sp.lambdify(list(STANDARD_INPUTS), exprs, modules=[{"select": _select}, "numpy"],
                                               cse=True)
        return self._numpy[outputs]

    def forces(self, Fz, kappa=0.0, alpha=0.0, gamma=None, vx=None, p=None, phit=None,
               outputs=OUTPUTS) -> dict[str, np.ndarray]:
        """Forces and moments on scalars or arrays (NumPy broadcasting).

        Parameters
        ----------
        Fz : array_like
            Vertical load [N] (positive).
        kappa : array_like
            Longitudinal slip [-] (ISO-W: positive driving).
        alpha : array_like
            Slip angle [rad].
        gamma : array_like, optional
            Inclination angle [rad], default 0.
        vx : array_like, optional
            Wheel-centre forward speed [m/s], default the file's LONGVL.
        p : array_like, optional
            Inflation pressure [Pa], default the nominal pressure.
        phit : array_like, optional
            Turn slip [1/m], default 0.
        outputs : sequence of str
            Which quantities to return (default Fx, Fy, Mx, My, Mz).

        Returns
        -------
        dict of numpy.ndarray
            One array per requested output, broadcast over the inputs.
        """
        outputs = tuple(outputs)
        for o in outputs:
            if o not in self.output_names:
                raise one_of("tyre output", o, self.output_names, context=f"tyre '{self.name}'", sort=False)
        args = [Fz, kappa, alpha, self.defaults["gamma"] if gamma is None else gamma,
                self.defaults["vx"] if vx is None else vx, self.defaults["p"] if p is None else p,
                0.0 if phit is None else phit]
        args = [np.asarray(a, float) for a in args]
        warn_inputs(args[0], args[3], where=f"tyre '{self.name}'")   # Fz <= 0 (SAE signs?), |gamma| > 45 deg
        shape = np.broadcast_shapes(*(a.shape for a in args))
        fn = self._numpy_fn(outputs)
        size = int(np.prod(shape))
        if size <= 2 * CHUNK:
            values = fn(*np.broadcast_arrays(*args))   # mixed scalar/array conditions in folded Piecewise
            return {o: np.broadcast_to(np.asarray(v, float), shape).copy() for o, v in zip(outputs, values)}
        # Long arrays in cache-sized chunks: the ~150 temporaries then stay in cache (about 1.5x faster).
        flat = [np.broadcast_to(a, shape).ravel() for a in args]
        result = {o: np.empty(size) for o in outputs}
        for start in range(0, size, CHUNK):
            part = fn(*(a[start:start + CHUNK] for a in flat))
            for o, v in zip(outputs, part):
                result[o][start:start + CHUNK] = v
        return {o: v.reshape(shape) for o, v in result.items()}

    # --- CasADi ---------------------------------------------------------------------------------
    @property
    def function(self) -> ca.Function:
        """``Function('tyre', [u, p], [y])``: u the 7 standard inputs, p the coefficient vector,
        y the outputs in :attr:`output_names` order."""
        if self._function is None:
            u = ca.SX.sym("u", len(STANDARD_INPUTS))
            prm = ca.SX.sym("p", len(self.parameter_names))
            symbols = {s: u[i] for i, s in enumerate(STANDARD_INPUTS)}
            symbols.update({s: prm[i] for i, s in enumerate(self.model.parameter_symbols)})
            exprs = sp.Matrix([_cheaper(self.model.expression(o)) for o in self.output_names])
            (y,) = to_casadi([exprs], symbols, cse=True)
            self._function = ca.Function("tyre", [u, prm], [y], ["u", "p"], ["y"])
        return self._function

    def function_with_parameters(self, params=None) -> ca.Function:
        """``Function('tyre', [u], [y])`` with the coefficients fixed (default: the file's values)."""
        pv = self.parameter_values if params is None else np.asarray(params, float)
        u = ca.SX.sym("u", len(STANDARD_INPUTS))
        return ca.Function("tyre", [u], [self.function(u, pv)], ["u"], ["y"])

    def evaluate_symbolic(self, Fz, kappa, alpha, gamma=0.0, vx=None, p=None, phit=0.0) -> dict:
        """Exact SymPy evaluation at one point (slow; the reference for tests)."""
        point = dict(zip(STANDARD_INPUTS, [Fz, kappa, alpha, gamma, self.defaults["vx"] if vx is None else vx,
                                           self.defaults["p"] if p is None else p, phit]))
        subs = {**{k: sp.Float(v, 30) for k, v in point.items()},
                **{k: sp.Float(v, 30) for k, v in self.model.parameters.defaults().items()}}
        return {o: float(self.model.expression(o).xreplace(subs).evalf(30)) for o in self.output_names}


def compile_tyre(model: TyreModel) -> CompiledTyre:
    """Wrap a symbolic tyre model; its NumPy and CasADi forms are generated on first use."""
    if not isinstance(model, TyreModel):
        raise CamberError(f"compile_tyre: expected a TyreModel, got {type(model).__name__}")
    prm = model.parameters
    vx = prm["LONGVL"].value if "LONGVL" in prm else 10.0
    p = prm["NOMPRES"].value if "NOMPRES" in prm else 0.0
    return CompiledTyre(model, {"gamma": 0.0, "vx": vx, "p": p})
