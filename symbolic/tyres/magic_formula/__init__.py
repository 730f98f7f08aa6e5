"""Magic Formula tyre models (MF 5.2 / PAC2002, MF 6.1, MF 6.2), steady state, written once in SymPy.

:func:`magic_formula` assembles the equation groups of :mod:`.equations` into a
:class:`~camber.symbolic.tyres.base.TyreModel` whose parameters are the .tir coefficients it uses.
The deviations from the 2012 book (following TNO MF-Tyre as MFeval reproduces it) are listed in
:mod:`.equations`.

Options
-------
combined : bool
    Combined slip (4.E50-4.E78); ``False`` returns the pure-slip forces as Fx, Fy, Mz.
limits : bool
    Clip the inputs to the .tir ranges FZMIN/FZMAX, KPUMIN/KPUMAX, ALPMIN/ALPMAX, CAMMIN/CAMMAX,
    PRESMIN/PRESMAX (only those present in the file), and the curvature factors Ex, Ey, Et and
    the combined-slip Exa, Eyk to at most 1 (as MFeval's limit checks do).
turn_slip : bool
    MF 6.1/6.2 steady-state turn slip (Pacejka 2012 §4.3.3; NOTE 17 of :mod:`.equations`): the
    model takes the turn slip ``phit`` [1/m] as its last input and camber acts through the spin
    phi.  Off by default (the ``phit`` input is then ignored, NOTE 9).  With ``phit = 0`` and zero
    camber it gives exactly the model without turn slip.
mount : {'left', 'right', None}
    The side of the vehicle the tyre is mounted on.  When it differs from the file's TYRESIDE,
    the model is mirrored: it is evaluated at (-alpha, -gamma) and Fy, Mx, Mz change sign.
    ``None`` (default) uses the tyre as the file describes it.
"""

from __future__ import annotations

from typing import Mapping

import sympy as sp

from ...errors import CamberError, one_of
from ...parameters import Parameter, ParameterSet
from ..base import Fz as FZ, TyreModel, alpha as ALPHA, gamma as GAMMA, kappa as KAPPA, p as P, phit as PHIT, vx as VX
from . import equations as eq
from .coefficients import REQUIRED_KEYS, SCALING, VERSIONS, Coefficients

__all__ = ["magic_formula", "VERSIONS", "REQUIRED_KEYS", "SCALING"]

_LIMITS = {FZ: ("FZMIN", "FZMAX"), KAPPA: ("KPUMIN", "KPUMAX"), ALPHA: ("ALPMIN", "ALPMAX"),
           GAMMA: ("CAMMIN", "CAMMAX"), P: ("PRESMIN", "PRESMAX")}


def magic_formula(values: Mapping[str, float], version: str, *, tyreside: str = "unknown",
                  combined: bool = True, limits: bool = False, mount: str | None = None,
                  name: str = "", where: str = "<tyre>", forces_only: bool = False,
                  turn_slip: bool = False) -> TyreModel:
    """Build a Magic Formula model from .tir coefficient values.

    Parameters
    ----------
    values : mapping
        ``{KEY: value}`` in SI (as :class:`camber.io.tir.TirFile` gives them).
    version : {'mf52', 'mf61', 'mf62'}
    tyreside : {'left', 'right', 'unknown'}
        The file's TYRESIDE.
    combined, limits, mount : see the module docstring.
    name, where : str
        Model name and the file named in error messages.
    forces_only : bool
        Build only the pure-slip forces Fx0, Fy0 (and their stiffnesses): a much smaller model for
        the first fit stages.
    turn_slip : bool
        Turn slip (MF 6.x only): adds the input ``phit`` [1/m] (see the module docstring).

    Returns
    -------
    TyreModel
        Inputs (Fz [N], kappa [-], alpha [rad], gamma [rad], vx [m/s], p [Pa] (6.x), phit [1/m]
        (with ``turn_slip``)); outputs Fx, Fy [N], Mx, My, Mz [N m] (ISO-W), the pure-slip forces
        Fx0, Fy0, Mz0, the stiffnesses Kxk [N] (slip stiffness), Kya [N/rad] (cornering), Kyg0
        [N/rad] (camber, at zero slip), the friction coefficients mux, muy, the pneumatic trail t
        [m], the effective rolling radius Re [m] (with VERTICAL_STIFFNESS; 6.x also the deflection
        rho [m] and loaded radius Rl [m]), and the contact patch half length a and half width b [m]
        (with WIDTH and VERTICAL_STIFFNESS).
    """
    if version not in VERSIONS:
        raise one_of("Magic Formula version", version, VERSIONS, context=where)
    if mount not in (None, "left", "right"):
        raise one_of("mount side", str(mount), ["left", "right"], context=where)
    c = Coefficients(values, where)
    c.limits = limits
    if turn_slip:
        if version == "mf52":
            raise CamberError(f"{where}: turn slip needs an MF 6.1/6.2 file (PAC2002/MF 5.2 has no turn-slip "
                              "coefficients); build without turn_slip")
        zero = [k for k in ("PHYP1", "PHYP2", "QDRP1") if c.value(k) == 0]
        if zero:
            raise CamberError(f"{where}: turn slip needs non-zero {', '.join(repr(k) for k in zero)} "
                              "(turn-slip coefficients missing from the file?)")
    if version != "mf52" and not c.value("NOMPRES") > 0:
        raise CamberError(f"{where}: key 'NOMPRES' must be positive for {version}")
    Fz, kappa, alpha, gamma, vx, p = FZ, KAPPA, ALPHA, GAMMA, VX, P
    contact = sp.Piecewise((1, FZ > 0), (0, True))     # NOTE 10: on the unclipped load
    if limits:
        clipped = {}
        for sym, (lo, hi) in _LIMITS.items():
            e = sym
            if lo in c.values:
                e = sp.Max(e, c[lo])
            if hi in c.values:
                e = sp.Min(e, c[hi])
            clipped[sym] = e
        Fz, kappa, alpha, gamma, p = (clipped[s] for s in (FZ, KAPPA, ALPHA, GAMMA, P))
    Fz = sp.Max(Fz, 0)  # no tensile load: a tyre off the ground carries nothing

    b = eq.basic(c, version, Fz, kappa, alpha, gamma, vx, p)
    x = eq.fx0(c, version, b, Fz, kappa)
    y = eq.fy0(c, version, b, Fz, alpha)
    if forces_only:   # the pure-slip forces alone (what the Fx0 and Fy0 fit stages need)
        out = {"Fx0": contact * x["Fx0"], "Fy0": contact * y["Fy0"], "Kxk": x["Kxk"], "Kya": y["Kya"],
               "mux": x["mux"], "muy": y["muy"]}
        params = ParameterSet(name or version, [Parameter(k, v, None, source=where) for k, v in c.used.items()],
                              source=where)
        return TyreModel(name or version, (FZ, KAPPA, ALPHA, GAMMA, VX, P), params, out,
                         description=f"Magic Formula {version[2]}.{version[3]} pure-slip forces", source=where,
                         options=dict(version=version, combined=False, limits=limits, tyreside=tyreside))
    b0 = eq.basic(c, version, Fz, kappa, alpha, 0, vx, p)       # zero-camber copy for Mz (NOTE 4)
    y0 = eq.fy0(c, version, b0, Fz, alpha)                      # (no turn slip either: MFeval's sub0)
    has_radii = "VERTICAL_STIFFNESS" in c.values
    ts = eq.NO_TURN_SLIP
    if turn_slip:   # the spin needs Omega = (1 + kappa) Vx / Re
        Re = (eq.rolling_radius(c, version, b, Fz, kappa, vx, 0, 0)["Re"] if has_radii
              else c["UNLOADED_RADIUS"] * c["Q_RE0"])
        ts = eq.turn_slip(c, b, Fz, kappa, alpha, gamma, vx, PHIT, (1 + kappa) * vx / Re)
        x = eq.fx0(c, version, b, Fz, kappa, ts)
        y = eq.fy0(c, version, b, Fz, alpha, ts)
    fyc = eq.fy_combined(c, b, y, y["Fy0"], kappa, alpha, ts)
    z = eq.mz0(c, version, b, y, y0["Fy0"], Fz, alpha, gamma, vx, ts, fyc["Gyk"])
    out = {"Fx0": x["Fx0"], "Fy0": y["Fy0"], "Mz0": z["Mz0"], "Kxk": x["Kxk"], "Kya": y["Kya"],
           "Kyg0": y["Kyg0"], "mux": x["mux"], "muy": y["muy"], "t": z["t0"]}
    if combined:
        fxc = eq.fx_combined(c, b, x, kappa, alpha)
        # (4.E74) F'y = Gyk Fy0(gamma = 0), Gyk at the actual camber (NOTE 4)
        Fy_prime = eq.fy_combined(c, b, y0, y0["Fy0"], kappa, alpha)["Gyk"] * y0["Fy0"] if version != "mf52" else 0
        mzc = eq.mz_combined(c, version, b, x, z, fxc["Fx"], fyc["Fy"], Fy_prime, fyc["SVyk"], kappa, gamma)
        Fx, Fy, Mz = fxc["Fx"], fyc["Fy"], mzc["Mz"]
        out["t"] = mzc["t"]
    else:
        Fx, Fy, Mz = x["Fx0"], y["Fy0"], z["Mz0"]
    out.update(Fx=Fx, Fy=Fy, Mz=Mz, Mx=eq.mx(c, version, b, Fz, Fy, gamma), My=eq.my(c, version, b, Fz, Fx, gamma, vx, p))
    for k in ("Fx", "Fy", "Mx", "My", "Mz", "Fx0", "Fy0", "Mz0"):
        out[k] = contact * out[k]
    if has_radii:
        out.update({k: v for k, v in eq.rolling_radius(c, version, b, Fz, kappa, vx, Fx, Fy).items()
                    if k in ("Re", "rho", "Rl")})
        if "WIDTH" in c.values:
            out.update(eq.contact_patch(c, version, b, Fz))
    side = tyreside.lower() if tyreside else "unknown"
    if mount is not None and side in ("left", "right") and mount != side:
        flip = {ALPHA: -ALPHA, GAMMA: -GAMMA}
        out = {k: v.xreplace(flip) for k, v in out.items()}
        for k in ("Fy", "Mx", "Mz", "Fy0", "Mz0", "Kyg0"):
            out[k] = -out[k]
        if turn_slip:   # a mirrored tyre turns the other way
            out = {k: v.xreplace({PHIT: -PHIT}) for k, v in out.items()}
        side = mount
    params = ParameterSet(name or version, [Parameter(k, v, None, source=where) for k, v in c.used.items()],
                          source=where)
    inputs = (FZ, KAPPA, ALPHA, GAMMA, VX) + ((P,) if version != "mf52" else ()) + ((PHIT,) if turn_slip else ())
    return TyreModel(name or version, inputs, params, out,
                     description=f"Magic Formula {version[2]}.{version[3]} ({'combined' if combined else 'pure'} slip)",
                     source=where, options=dict(version=version, combined=combined, limits=limits,
                                                tyreside=side, turn_slip=turn_slip))
