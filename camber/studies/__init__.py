"""Studies: many cases of one model, batched on one machine or distributed on Dask.

``camber.sweep(cm, maneuver, parameters={...}, mode=...)`` samples the parameters
(:mod:`.sampling`), runs every case (:mod:`.tasks`: a manoeuvre's metrics or a plain simulation,
vectorised over the cases by :mod:`.batch`; a kinematic analysis per hardpoint variation; or a
tyre fit per data file, :mod:`.fits`)
and returns a :class:`SweepResult` (a table of inputs
and metrics, time histories on request).  :func:`run_study` runs a study file (TOML,
:mod:`.study`) into an output directory with the summary table, per-chunk results and
sensitivity plots.  The optional packages (pandas, dask.distributed, xarray) come with
``pip install 'camber[studies]'``; the core install runs local studies and writes CSV without them.
"""

from __future__ import annotations

from .sampling import CaseTable, Distribution, case_table, grid, latin_hypercube, monte_carlo
from .sweep import SCHEDULER_ENV, SweepResult, sweep
from .tasks import STATISTICS, Kinematics, ModelRef, Simulation, run_chunk

__all__ = ["sweep", "SweepResult", "Simulation", "Kinematics", "Fits", "run_study", "load_study", "CaseTable", "Distribution",
           "case_table", "grid", "monte_carlo", "latin_hypercube", "run_chunk", "ModelRef", "STATISTICS",
           "SCHEDULER_ENV"]


def __getattr__(name: str):
    if name in ("run_study", "load_study"):
        from . import study

        return getattr(study, name)
    if name == "Fits":
        from .fits import Fits

        return Fits
    raise AttributeError(f"module 'camber.studies' has no attribute '{name}'")
