"""camber.symbolic.tyres: tyre models written once as SymPy expressions.

* :mod:`.base`: the standard inputs and conventions (SI, ISO-W) and :class:`TyreModel`;
* :mod:`.magic_formula`: MF 5.2 / 6.1 / 6.2 from .tir coefficients;
* :mod:`.classic`: the models of Maalej (1988) and the Calspan model (seed 002).
"""

from .base import OUTPUTS, STANDARD_INPUTS, TyreModel
from .magic_formula import magic_formula

__all__ = ["TyreModel", "STANDARD_INPUTS", "OUTPUTS", "magic_formula"]
