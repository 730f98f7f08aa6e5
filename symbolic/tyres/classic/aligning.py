"""Aligning-moment forms of Maalej section 3.2.2.3: (3.15), (3.16), (3.17) and the trail form.

Source: A. Y. Maalej, PhD dissertation, Ohio State University, 1988 (seed 000), L1009-1031;
digest ``maalej1988_part1.md`` section 3.7.

* (3.15), Segel/HVOSM [16]: ``M_z = (A3 F_z + A4 |F_y|) F_y`` (OCR "«2 = <*3 '■z + *4 |Fy I ) Fy",
  the structure is a reconstruction).  It is homogeneous and odd in F_y, so with SAE axes
  (M_SAE = -Mz, Fy_SAE = -Fy) it keeps its form in ISO-W; the parameters are SI here
  (A3, A4 in m/N; in the thesis's units, ft/lbf).  A restoring moment needs A3 F_z + A4 |F_y| < 0
  (the pneumatic trail is -(A3 F_z + A4 |F_y|)).  No values are printed.
* (3.16): :func:`~camber.symbolic.tyres.classic.pacejka87.pacejka87_aligning`.
* (3.17): :func:`~camber.symbolic.tyres.classic.polynomial.polynomial_aligning`.
* Trail form: the thesis writes "M_z = F_y t"; with the pneumatic trail t > 0 behind the contact
  centre, the moment is restoring, and in ISO-W (and SAE) that is **Mz = -t Fy**: positive
  alpha, negative Fy, positive Mz.
"""

from __future__ import annotations

import sympy as sp

from ...errors import CamberError
from ...parameters import ParameterSet
from ..base import STANDARD_INPUTS, Fz as FZ, TyreModel
from ._common import merge_sets, source_symbols
from .pacejka87 import pacejka87_aligning
from .polynomial import polynomial_aligning

__all__ = ["hvosm_aligning", "trail_aligning", "hvosm_aligning_model", "trail_aligning_model",
           "pacejka87_aligning", "polynomial_aligning", "HVOSM_UNITS"]

#: parameter units of (3.15) (SI; the thesis's would be ft/lbf)
HVOSM_UNITS = {"A3": "m/N", "A4": "m/N"}


def hvosm_aligning(Fy, A3=None, A4=None, Fz=FZ):
    """(3.15): ``Mz = (A3 Fz + A4 |Fy|) Fy``.

    Parameters
    ----------
    Fy : sympy.Expr
        Lateral force [N] (ISO-W), e.g. a model's ``outputs['Fy']``.
    A3, A4 : sympy.Expr, optional
        Coefficients [m/N]; default the symbols ``A3``, ``A4``.
    Fz : sympy.Expr, optional
        Vertical load [N]; default the standard input.

    Returns
    -------
    sympy.Expr
        Mz [N m] (ISO-W).
    """
    A3 = sp.Symbol("A3", real=True) if A3 is None else A3
    A4 = sp.Symbol("A4", real=True) if A4 is None else A4
    return (A3 * Fz + A4 * sp.Abs(Fy)) * Fy


def trail_aligning(Fy, t):
    """Trail form ``Mz = -t Fy`` (ISO-W; restoring for a positive pneumatic trail t).

    Parameters
    ----------
    Fy : sympy.Expr
        Lateral force [N] (ISO-W).
    t : sympy.Expr
        Pneumatic trail [m], positive behind the contact centre; may depend on the inputs.

    Returns
    -------
    sympy.Expr
        Mz [N m].
    """
    return -t * Fy


def _with_fy(fy_model: TyreModel, where: str) -> sp.Expr:
    if not isinstance(fy_model, TyreModel) or "Fy" not in fy_model.outputs:
        raise CamberError(f"{where}: expected a TyreModel with an 'Fy' output")
    return fy_model.outputs["Fy"]


def hvosm_aligning_model(fy_model: TyreModel, parameters: ParameterSet) -> TyreModel:
    """A TyreModel with *fy_model*'s outputs and Mz from (3.15).

    Parameters
    ----------
    fy_model : TyreModel
        Any model with an ``Fy`` output (e.g. Segel's).
    parameters : ParameterSet
        A3, A4 [m/N] (SI); no values are printed in the source.

    Returns
    -------
    TyreModel
        ``'<fy_model>+hvosm_mz'``; the merged parameter set.
    """
    where = f"{getattr(fy_model, 'name', '?')}+hvosm_mz"
    fy = _with_fy(fy_model, where)
    if parameters is None:
        raise CamberError(f"{where}: the source prints no values for A3, A4; pass a ParameterSet")
    q = source_symbols(parameters, HVOSM_UNITS, where)
    outputs = dict(fy_model.outputs)
    outputs["Mz"] = hvosm_aligning(fy, q["A3"], q["A4"])
    inputs = tuple(s for s in STANDARD_INPUTS if s == FZ or s in fy_model.inputs)
    return TyreModel(
        name=where, inputs=inputs,
        parameters=merge_sets(where, fy_model.parameters, parameters, source=fy_model.parameters.source),
        outputs=outputs,
        description=fy_model.description + " Mz from Maalej (3.15): (A3 Fz + A4 |Fy|) Fy.",
        source=fy_model.source + "; Maalej (1988) eq. (3.15)")


def trail_aligning_model(fy_model: TyreModel, parameters: ParameterSet) -> TyreModel:
    """A TyreModel with *fy_model*'s outputs and Mz = -t_p Fy (constant pneumatic trail).

    Parameters
    ----------
    fy_model : TyreModel
        Any model with an ``Fy`` output.
    parameters : ParameterSet
        ``t_p`` [m], the pneumatic trail (positive behind the contact centre).

    Returns
    -------
    TyreModel
        ``'<fy_model>+trail_mz'``.
    """
    where = f"{getattr(fy_model, 'name', '?')}+trail_mz"
    fy = _with_fy(fy_model, where)
    if parameters is None:
        raise CamberError(f"{where}: pass a ParameterSet with t_p [m]")
    q = source_symbols(parameters, {"t_p": "m"}, where)
    outputs = dict(fy_model.outputs)
    outputs["Mz"] = trail_aligning(fy, q["t_p"])
    return TyreModel(
        name=where, inputs=fy_model.inputs,
        parameters=merge_sets(where, fy_model.parameters, parameters, source=fy_model.parameters.source),
        outputs=outputs, description=fy_model.description + " Mz = -t_p Fy (trail form).",
        source=fy_model.source + "; Maalej (1988) section 3.2.2.3 (trail form)")
