"""camber.symbolic: SymPy only — mechanics, equations of motion, parameter sets, vehicle models.

Never imports CasADi (tested).  See :mod:`.mechanics` for the building blocks, :class:`.model.Model`
for what is handed to ``camber.codegen``, and :mod:`.vehicles` for the bundled models.
"""

from .errors import CamberError
from .model import Model, OperationCounts
from .parameters import Parameter, ParameterSet, load_parameter_set

__all__ = ["CamberError", "Model", "OperationCounts", "Parameter", "ParameterSet", "load_parameter_set"]
