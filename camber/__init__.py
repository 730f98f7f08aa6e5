"""camber: ground-vehicle dynamics from symbols to optimal control.

The front door.  ``camber.symbolic`` derives equations with SymPy, ``camber.codegen`` compiles and
simulates them with CasADi, ``camber.ocp`` builds optimisation problems on them.  The names below
are re-exported lazily, so ``import camber.symbolic`` never loads CasADi.  An overview (the
README and ``docs/`` hold complete, tested examples)::

    import camber
    model = camber.model("quarter_car")                 # symbolic: M(q) u' = f
    cm, hit = camber.compiled("quarter_car")            # CasADi Functions, cached on disk
    result = camber.simulate(cm, t, {"z_r": road})      # named time series
    tyre = camber.tyre("mf61_example.tir")              # Magic Formula from a .tir file
    test = camber.maneuver("iso3888-1", speed=80 / 3.6).run(cm)   # a standard test and its metrics
    result = camber.fit("rig.csv", model="mf61", start="mf61_example.tir", out="fitted.tir")
    table = camber.suspension_derivatives("sedan")      # Maalej's suspension derivatives
    est = camber.identify("vehicle-handling", ["step.csv"], model=cm, estimate="C_f,C_r")   # identification
    study = camber.sweep(cm, "bump", {"k_s": [2e4, 3e4], "c_s": [2e3, 3e3]})  # batch or Dask studies
"""

from __future__ import annotations

from importlib import import_module

__version__ = "0.1.0"

_EXPORTS = {
    "CamberError": "camber.symbolic.errors",
    "Model": "camber.symbolic.model",
    "ParameterSet": "camber.symbolic.parameters",
    "model": "camber.models",
    "compiled": "camber.models",
    "model_names": "camber.models",
    "compile_model": "camber.codegen.compiled",
    "CompiledModel": "camber.codegen.compiled",
    "simulate": "camber.codegen.simulate",
    "SimulationResult": "camber.codegen.simulate",
    "road": "camber.codegen",
    "tyre": "camber.tyres",
    "fit": "camber.fitting",
    "read_tir": "camber.io.tir",
    "compile_tyre": "camber.codegen.tyres",
    "maneuver": "camber.maneuvers",
    "maneuver_names": "camber.maneuvers",
    "problem": "camber.problems",
    "problem_names": "camber.problems",
    "identify": "camber.identification",
    "sweep": "camber.studies",
    "run_study": "camber.studies",
    "identification_names": "camber.identification",
    "maneuver_inputs": "camber.maneuvers",
    "MANEUVERS": "camber.maneuvers",
    "initial_state": "camber.maneuvers",
    "straight_running": "camber.codegen.trim",
    "steady_turn": "camber.codegen.trim",
    "understeer_gradient": "camber.codegen.trim",
    "modes": "camber.codegen.modes",
    "stability": "camber.codegen.integrators",
    "axle_tyres": "camber.tyres",
    "steering_parameters": "camber.steering",
    "load_geometry": "camber.kinematics",
    "KinematicSuspension": "camber.kinematics",
    "parallel_travel": "camber.kinematics",
    "opposite_travel": "camber.kinematics",
    "steer_sweep": "camber.kinematics",
    "suspension_derivatives": "camber.kinematics",
    "SuspensionDerivatives": "camber.symbolic.kinematics.derivatives",
}

__all__ = ["__version__", *_EXPORTS]


def __getattr__(name: str):
    if name in _EXPORTS:
        module = import_module(_EXPORTS[name])
        return getattr(module, name) if name != "road" else import_module("camber.codegen.road")
    raise AttributeError(f"module 'camber' has no attribute '{name}'")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
