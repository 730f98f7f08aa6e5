"""Classic tyre models: Maalej (1988) chapter III and the Calspan model (seed 002).

Each model is built once as SymPy expressions, SI in and SI out, ISO-W signs (see
:mod:`camber.symbolic.tyres.base`); sources in SAE axes or US units are converted at their
boundary (inputs to the source's units and axes, the formula as printed, outputs back).  Every
builder returns a :class:`~camber.symbolic.tyres.base.TyreModel` whose parameters default to a
bundled TOML set under ``camber/data/params/tyres/`` where the source (or an illustrative
choice, said so) provides values.

Modules
-------
:mod:`.pacejka87`
    Maalej's 1987-Pacejka sine forms (3.5), (3.14), (3.16); Table 3.3 bundled for Fy.
:mod:`.polynomial`
    Cubic lateral (3.6)-(3.7) (Table 3.3 bundled), longitudinal (3.13), aligning (3.17), quartic.
:mod:`.dugoff`
    Dugoff (3.1)-(3.2) with sliding-speed friction (illustrative set).
:mod:`.segel`
    Segel (3.3)-(3.4) (illustrative set from Calspan Table 2).
:mod:`.longitudinal`
    HCVHP two-line friction (3.11)-(3.12) (illustrative set).
:mod:`.aligning`
    (3.15), the trail form, and re-exports of (3.16), (3.17).
:mod:`.combined`
    Friction ellipse (3.18), shaping function (3.19), friction cake (3.20)-(3.22).
:mod:`.calspan`
    Calspan (29)-(38) with Table 2 (P185/70R13).

Examples
--------
>>> from camber.symbolic.tyres.classic import build_classic
>>> model = build_classic("segel")
>>> model.inputs
(Fz, alpha)
"""

from __future__ import annotations

import inspect

from ...errors import CamberError, one_of
from ...parameters import ParameterSet
from ..base import TyreModel
from .aligning import hvosm_aligning, hvosm_aligning_model, trail_aligning, trail_aligning_model
from .calspan import calspan
from .combined import combine_models, friction_cake, friction_ellipse, shaping_function, shaping_g
from .dugoff import dugoff
from .longitudinal import hcvhp
from .pacejka87 import pacejka87_aligning, pacejka87_lateral, pacejka87_longitudinal
from .polynomial import polynomial_aligning, polynomial_lateral, polynomial_longitudinal
from .segel import segel

__all__ = ["CLASSIC_MODELS", "build_classic", "pacejka87_lateral", "pacejka87_longitudinal",
           "pacejka87_aligning", "polynomial_lateral", "polynomial_longitudinal",
           "polynomial_aligning", "dugoff", "segel", "hcvhp", "calspan", "hvosm_aligning",
           "trail_aligning", "hvosm_aligning_model", "trail_aligning_model", "friction_ellipse",
           "shaping_g", "shaping_function", "friction_cake", "combine_models"]

#: ``{name: (builder, description)}``; ``builder(parameters=None, **options) -> TyreModel``.
#: Builders marked "user set" have no bundled values and need a ParameterSet.
CLASSIC_MODELS = {
    "pacejka87_fy": (pacejka87_lateral,
                     "Maalej (3.5) sine lateral force; bundled Table 3.3 (P195/70R14), "
                     "quadratic load law"),
    "pacejka87_fx": (pacejka87_longitudinal,
                     "Maalej (3.14) sine longitudinal force; user set (load_law 'quadratic' or "
                     "'table32')"),
    "pacejka87_mz": (pacejka87_aligning,
                     "Maalej (3.16) sine aligning moment; user set (load_law 'quadratic' or "
                     "'table32')"),
    "polynomial_fy": (polynomial_lateral,
                      "Maalej (3.6)-(3.7) cubic lateral force; bundled Table 3.3 load quadratics "
                      "(option quartic)"),
    "polynomial_fx": (polynomial_longitudinal, "Maalej (3.13) polynomial longitudinal force; user set"),
    "polynomial_mz": (polynomial_aligning, "Maalej (3.17) polynomial aligning moment; user set"),
    "dugoff": (dugoff, "Dugoff (3.1)-(3.2), combined slip, sliding-speed friction; illustrative set"),
    "segel": (segel, "Segel (3.3)-(3.4) cubic-saturation lateral force; illustrative set"),
    "hcvhp": (hcvhp, "HCVHP two-line longitudinal friction (3.11)-(3.12); illustrative set"),
    "calspan": (calspan, "Calspan (29)-(38), combined slip; bundled Table 2 (P185/70R13), "
                         "K_mu = 0.124"),
}


def build_classic(name: str, parameters: ParameterSet | None = None, **options) -> TyreModel:
    """Build a classic tyre model by name.

    Parameters
    ----------
    name : str
        A key of :data:`CLASSIC_MODELS`.
    parameters : ParameterSet, optional
        Values in SI; default the model's bundled set (required for the "user set" models).
    **options
        Passed to the builder (e.g. ``load_law='table32'``, ``quartic=True``,
        ``iterations=4``).

    Returns
    -------
    TyreModel

    Raises
    ------
    CamberError
        For an unknown name (listing the valid ones), a missing required set, or parameters
        that are missing or in the wrong units.
    """
    if name not in CLASSIC_MODELS:
        raise one_of("classic tyre model", str(name), CLASSIC_MODELS, sort=False)
    builder = CLASSIC_MODELS[name][0]
    try:
        inspect.signature(builder).bind(parameters, **options)
    except TypeError as exc:          # an unknown option
        raise CamberError(f"classic tyre model '{name}': {exc}") from None
    return builder(parameters, **options)
