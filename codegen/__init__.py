"""camber.codegen: CasADi — SymPy->CasADi translation, compiled models, integrators, simulation, cache.

Road and bench input signals (:mod:`.road`) live here too: they are what a simulation consumes.
"""

from .cache import compiled_for
from .compiled import CompiledModel, compile_model
from .simulate import SimulationResult, simulate

__all__ = ["CompiledModel", "compile_model", "compiled_for", "simulate", "SimulationResult"]
