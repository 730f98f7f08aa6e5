"""Parameter identification from measurements: the front door of :mod:`camber.ocp.identification`.

``camber.identify(name, data, model=None, **options)`` (command line: ``camber identify NAME
--data FILE.csv [--data ...] [--model MODEL] --out DIR``) runs one of the identifications below on
measured data and returns a :class:`~camber.maneuvers.base.ManeuverResult`: the estimates with
standard deviations and 95 % intervals as the table ``estimates`` (an unidentifiable parameter
has no value, it is named in the notes), condition numbers and residuals as metrics, residual
plots as figures; ``result.save(dir)`` writes the tables and ``metrics.json`` before any figure.

* ``vehicle-handling``: parameters of a compiled vehicle model from manoeuvre time histories
  (multiple-shooting estimation, :func:`camber.ocp.identification.estimation.estimate`);
* ``suspension-derivatives``: Maalej's suspension derivatives from SPMD-style bounce and roll
  sweeps, written as the derivative table Model B reads
  (:func:`camber.ocp.identification.rig.identify_derivatives`);
* ``suspension-inertial``: seed 004's push-rod suspension, its base inertial and spring/damper
  parameters from rig forces (:mod:`camber.ocp.identification.suspension`).

Identifications are :class:`Identification` objects: typed options, a one-line error for an
unknown option or a bad value, like manoeuvres and problems.
"""

from __future__ import annotations

from camber.maneuvers.base import Maneuver, ManeuverResult, Option, registered_class
from camber.symbolic.errors import CamberError

__all__ = ["Identification", "IDENTIFICATIONS", "identify", "identification", "identification_names",
           "identification_class", "Option"]


class Identification(Maneuver):
    """An identification (see the package docstring).

    Subclasses set ``name``, ``description``, ``source``, ``options``, ``needs_model`` and
    implement :meth:`run` ``(data, cm=None, params=None, progress=None) -> ManeuverResult``.
    """

    kind = "identification"
    source: str = ""
    #: whether a compiled model must be given (``--model``)
    needs_model: bool = False

    def run(self, data, cm=None, params=None, progress=None) -> ManeuverResult:  # noqa: D401
        """Identify from ``data`` (paths of CSV files, or mappings of SI columns)."""
        raise NotImplementedError

    def result(self, model_name: str, **fields) -> ManeuverResult:
        """A result stamped with this identification, the model and the options."""
        return ManeuverResult(self.name, model_name, dict(self.values), **fields)


#: identification name -> (module of camber.identification, class)
IDENTIFICATIONS = {
    "vehicle-handling": ("handling", "VehicleHandling"),
    "suspension-derivatives": ("rig", "SuspensionDerivativesFromRig"),
    "suspension-inertial": ("suspension", "SuspensionInertial"),
}


def identification_names() -> list[str]:
    """Every identification name, in the registry's order."""
    return list(IDENTIFICATIONS)


def identification_class(name: str) -> type[Identification]:
    """The :class:`Identification` subclass ``name`` names (hyphens and underscores alike)."""
    return registered_class(IDENTIFICATIONS, name, "camber.identification", "identification")


def identification(name: str, **options) -> Identification:
    """The identification ``name`` with its options (SI units; see ``camber identify --help``)."""
    return identification_class(name)(**options)


def identify(name: str, data=None, model=None, params=None, progress=None, **options) -> ManeuverResult:
    """Run the identification ``name`` on ``data``.

    Parameters
    ----------
    name : str
        One of :data:`IDENTIFICATIONS`.
    data : path, mapping, or list of them
        Measured data: CSV files (SI columns or unit suffixes, as every camber CSV) or mappings of
        SI columns; one run or sweep each.
    model : str or CompiledModel, optional
        The model (a name is compiled with defaults); needed by ``vehicle-handling``.
    params : dict, optional
        Model parameter values [SI] not estimated (default: the model's).
    **options
        The identification's options.

    Returns
    -------
    ManeuverResult
    """
    ident = identification(name, **options)
    cm = None
    if model is not None:
        if isinstance(model, str):
            from camber.models import compiled

            cm = compiled(model)[0]
        else:
            cm = model
    elif ident.needs_model:
        raise CamberError(f"identification '{ident.name}' needs a model (model=..., --model)")
    items = [] if data is None else (list(data) if isinstance(data, (list, tuple)) else [data])
    return ident.run(items, cm, params, progress)
