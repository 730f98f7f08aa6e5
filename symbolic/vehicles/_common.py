"""Helpers shared by the bundled vehicle models: parameter symbols and the bundled sets."""

from __future__ import annotations

from importlib import resources
from typing import Mapping

import sympy as sp

from ..errors import CamberError, one_of
from ..mechanics import METHODS
from ..parameters import ParameterSet

__all__ = ["bundled_parameters", "parameter_symbols", "method_class"]


def bundled_parameters(name: str) -> ParameterSet:
    """The parameter set shipped as ``camber/data/params/<name>.toml``."""
    path = resources.files("camber.data").joinpath("params", f"{name}.toml")
    with resources.as_file(path) as p:
        return ParameterSet.from_toml(p)


def parameter_symbols(parameters: ParameterSet | None, model: str, required: Mapping[str, str]):
    """Validate ``parameters`` against ``required`` ({name: SI unit}) and return (set, symbols).

    The symbols are ``sympy.Symbol(name, real=True)``, the same objects as ``Parameter.symbol``.
    """
    if parameters is None:
        parameters = bundled_parameters(model)
    extra = [n for n in parameters if n not in required]
    if extra:
        origin = str(parameters.path) if parameters.path is not None else f"parameter set '{parameters.name}'"
        raise CamberError(f"{origin}: unknown parameter{'s' if len(extra) > 1 else ''} "
                          f"{', '.join(repr(n) for n in extra)} for model '{model}'; valid: {', '.join(required)}")
    parameters.require(required, where=f"model '{model}'")
    used = ParameterSet(parameters.name, [parameters[n] for n in required], source=parameters.source,
                        path=parameters.path)
    return used, {n: sp.Symbol(n, real=True) for n in required}


def method_class(method: str):
    """The formulation class for a method name ('lagrange' or 'newton-euler')."""
    if method not in METHODS:
        raise one_of("method", method, METHODS)
    return METHODS[method]
