"""Residuals of a tyre model against data, with exact Jacobians, evaluated as NumPy arrays.

The model expression of one output (e.g. MF ``Fy0``) is translated to CasADi SX with the fitted
coefficients as symbols and every other coefficient folded in as a number; CasADi's AD gives the
Jacobian with respect to the fitted coefficients; :func:`camber.codegen.numpy_emit.numpy_function`
turns value and Jacobian into one vectorised NumPy function.  Data stay NumPy arrays (passed as
inputs, never baked in as constants) and are evaluated in cache-sized chunks.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

import casadi as ca
import numpy as np
import sympy as sp

from camber.codegen.numpy_emit import numpy_function
from camber.codegen.translate import to_casadi
from camber.symbolic.errors import CamberError
from camber.symbolic.tyres.base import STANDARD_INPUTS, TyreModel

__all__ = ["ModelResidual", "CHUNK"]

CHUNK = 4096   # points per NumPy evaluation


@dataclass
class ModelResidual:
    """y(u, theta) and dy/dtheta of one model output, for the fitted coefficient names.

    Parameters
    ----------
    model : TyreModel
    output : str
        e.g. ``'Fy0'``, ``'Fx'``, ``'Mz'``.
    fitted : sequence of str
        Coefficients to fit (the others keep ``values``).
    values : mapping
        Value of every coefficient (SI): the start for fitted ones, fixed for the rest.
    """

    model: TyreModel
    output: str
    fitted: Sequence[str]
    values: Mapping[str, float]

    def __post_init__(self):
        self.fitted = list(self.fitted)
        missing = [k for k in self.fitted if k not in self.model.parameters]
        if missing:
            raise CamberError(f"model '{self.model.name}' has no coefficient {', '.join(missing)} "
                              f"in its '{self.output}' equations")
        u = ca.SX.sym("u", len(STANDARD_INPUTS))
        th = ca.SX.sym("theta", len(self.fitted))
        symbols = {s: u[i] for i, s in enumerate(STANDARD_INPUTS)}
        for name in self.model.parameters:
            sym = sp.Symbol(name, real=True)
            symbols[sym] = th[self.fitted.index(name)] if name in self.fitted else ca.SX(float(self.values[name]))
        (y,) = to_casadi([self.model.expression(self.output)], symbols)
        self.function = ca.Function(f"residual_{self.output}", [u, th], [y, ca.densify(ca.jacobian(y, th))],
                                    ["u", "theta"], ["y", "J"])
        self._numpy = numpy_function(self.function)
        self._value = numpy_function(ca.Function(f"value_{self.output}", [u, th], [y]))

    def evaluate(self, U: np.ndarray, theta: np.ndarray, jacobian: bool = True):
        """y (N,) and J (N, n_theta) at the 7 x N input matrix U."""
        n = U.shape[1]
        y = np.empty(n)
        J = np.empty((n, len(self.fitted))) if jacobian else None
        fn = self._numpy if jacobian else self._value
        for s in range(0, n, CHUNK):
            out = fn(U[:, s:s + CHUNK], theta)
            y[s:s + CHUNK] = out[0][0]
            if jacobian:
                J[s:s + CHUNK] = out[1].T
        return (y, J) if jacobian else y
