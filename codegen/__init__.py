"""camber.codegen: CasADi — SymPy->CasADi translation, compiled models, integrators, simulation, cache.

Road and bench input signals (:mod:`.road`) live here too: they are what a simulation consumes.
"""

from .cache import compiled_for
from .compiled import CompiledModel, compile_model
from .simulate import SimulationResult

# ``simulate`` is not re-exported here: it would shadow the module ``camber.codegen.simulate``.
# Use ``camber.simulate`` or ``from camber.codegen.simulate import simulate``.
__all__ = ["CompiledModel", "compile_model", "compiled_for", "SimulationResult"]
