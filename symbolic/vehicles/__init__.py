"""Bundled vehicle models, by name.

Each builder takes an optional :class:`~camber.symbolic.parameters.ParameterSet` and a method
name, and returns a :class:`~camber.symbolic.model.Model`.
"""

from __future__ import annotations

from ..errors import one_of
from .half_car import half_car
from .quarter_car import quarter_car

#: name -> (builder, degrees of freedom, one-line description)
MODELS = {
    "quarter_car": (quarter_car, 2, "body and wheel bounce; seed 001 (Mihon et al. 2018)"),
    "half_car": (half_car, 4, "body bounce and pitch, front and rear wheel bounce"),
}


def build(name: str, parameters=None, method: str = "lagrange"):
    """Build the bundled model ``name`` (see :data:`MODELS`)."""
    if name not in MODELS:
        raise one_of("model", name, MODELS)
    return MODELS[name][0](parameters, method=method)


__all__ = ["MODELS", "build", "quarter_car", "half_car"]
