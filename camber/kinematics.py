"""Suspension kinematics analyses: parallel and opposite wheel travel, steering sweeps, derivatives.

The analyses a suspension design tool reports, computed from a geometry file
(:func:`camber.symbolic.kinematics.load_geometry`) by solving the closure equations
(:mod:`camber.codegen.kinematics`) along a sweep and differentiating them by the implicit-function
theorem.  Conventions (ISO 8855; angles in rad and lengths in m in the API, mm and deg in CSV):

* ``travel``: wheel-centre height relative to the body, jounce (bump) positive.
* ``camber``: top of the wheel outward positive.  ``toe``: toe-in positive.  ``steer``: rotation
  about +z (to the left positive), the same sense on both sides.
* ``caster``: steering axis top rearward positive.  ``kpi`` (kingpin inclination): top inward
  positive.  ``scrub_radius``: the axis meets the ground inboard of the contact point positive.
  ``trail`` (mechanical / caster trail): the axis meets the ground ahead of the contact point
  positive.  All measured in the ground plane through the contact point, in body axes.
* ``camber_gain`` (rad/m) and ``bump_steer`` (rad/m of toe): d camber / d travel, d toe / d travel.
* Instant centres are those of the knuckle's motion relative to the body for the travel degree of
  freedom, projected on the front view (``ic_y``, ``ic_z``) and the side view (``svic_x``,
  ``svic_z``); ``nan`` when at infinity.  The roll centre is where the two front-view lines
  (contact point to instant centre) of an axle cross: ``roll_centre_height`` above the ground line
  through the two contact points, ``roll_centre_y`` along it from their midpoint (left positive).
* Anti-dive / anti-lift / anti-squat: ``tan(theta) L / h * share`` (a fraction; CSV and plots in %), tan(theta) the slope
  of the side-view line from the contact point (braking, outboard brakes) or the wheel centre
  (traction, inboard drive) to the side-view instant centre, L the wheelbase, h the CG height,
  share the axle's share of brake or drive force ([vehicle] in the geometry file).
* ``spring_motion_ratio``: spring compression per unit wheel travel (-d spring length / d
  travel); ``wheel_rate`` = k MR^2 + F dMR/d travel with k the spring rate and F its force.

One source of truth: caster, KPI, scrub radius, trail, the instant centres, the anti-pitch
fractions and the half-track / wheelbase change are SymPy outputs of the symbolic corner
(:mod:`camber.symbolic.kinematics.quantities`), compiled with the rest of it, and the roll centre
is the SymPy formula of :func:`camber.symbolic.kinematics.quantities.roll_centre` of the two
corners' outputs; this module adds only the rates along a sweep (camber gain, bump steer, motion
ratios, wheel rate) and the tables.  So the hardpoint sensitivities and the derivative tables
(:func:`hardpoint_sensitivity`, :func:`suspension_derivatives`) differentiate them too.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from camber.codegen.files import atomic_write, check_writable, write_csv
from camber.codegen.kinematics import CompiledCorner, compile_corner, roll_centre
from camber.symbolic.errors import CamberError, CamberWarning, one_of
from camber.symbolic.kinematics.closure import DESIGN_QUANTITIES, POSE_PARAMETERS, anti_pitch_data
from camber.symbolic.kinematics.derivatives import MODES, SuspensionDerivatives
from camber.symbolic.kinematics.geometry import CornerGeometry, VehicleGeometry, load_geometry

__all__ = ["KinematicSuspension", "KinematicsCurves", "parallel_travel", "opposite_travel", "steer_sweep",
           "suspension_derivatives", "ANALYSES", "load_geometry", "write_derivative_table",
           "read_derivative_table", "bundled_geometry", "bundled_geometries",
           "maalej_derivative_table", "fit_derivatives", "hardpoint_sensitivity", "HardpointSensitivity"]

ANALYSES = ("parallel-travel", "opposite-travel", "steer", "derivatives", "sensitivity")

#: CSV / plot units of each column family (SI factor to the display unit).
_DISPLAY = {"m": ("mm", 1e3), "rad": ("deg", 180 / math.pi), "rad/m": ("deg/m", 180 / math.pi),
            "": ("", 1.0), "N/m": ("N/mm", 1e-3)}
_IP = POSE_PARAMETERS.index


_DATA = Path(__file__).parent / "data" / "geometry"


def bundled_geometries() -> list[str]:
    """Names of the geometry files shipped in ``camber/data/geometry``."""
    return sorted(p.stem for p in _DATA.glob("*.toml"))


def bundled_geometry(name: str) -> Path:
    """Path of a geometry file: an existing path as given, else a bundled geometry by name."""
    path = Path(name)
    if path.exists():
        return path
    bundled = _DATA / f"{path.stem}.toml"
    if path.suffix in ("", ".toml") and path.parent == Path(".") and bundled.exists():
        return bundled
    raise CamberError(f"{name}: no such geometry file (bundled: {', '.join(bundled_geometries()) or 'none'})")


class KinematicSuspension:
    """The compiled kinematics of every corner of a geometry file.

    Parameters
    ----------
    geometry : VehicleGeometry or str or Path
        A loaded geometry or the path of a geometry TOML file.
    """

    def __init__(self, geometry: VehicleGeometry | str | Path):
        self.geometry = (geometry if isinstance(geometry, VehicleGeometry)
                         else load_geometry(bundled_geometry(str(geometry))))
        self._corners: dict[str, CompiledCorner] = {}

    def corner(self, label: str) -> CompiledCorner:
        """The compiled corner ``"FL"``, ``"FR"``, ``"RL"`` or ``"RR"`` (built on first use)."""
        if label not in self._corners:
            corners = {c.label: c for c in self.geometry.corners}
            if label not in corners:
                raise one_of("wheel", label, corners, context=self.geometry.label, sort=False)
            corner = corners[label]
            self._corners[label] = compile_corner(corner, self.geometry.cg, anti_pitch_data(self.geometry, corner))
        return self._corners[label]

    def axle_corners(self, axle: str) -> tuple[CompiledCorner, CompiledCorner]:
        a = self.geometry.axle(axle)
        return self.corner(a.left.label), self.corner(a.right.label)


@dataclass
class KinematicsCurves:
    """The result of a sweep: named columns (SI) over the sweep variable.

    Attributes
    ----------
    analysis : str
        ``"parallel-travel"``, ``"opposite-travel"`` or ``"steer"``.
    axle : str
    x : str
        Name of the sweep column (``"travel_FL"``, ``"roll_angle"``, ``"rack"``).
    columns : dict of str to numpy.ndarray
        Quantities per point, SI; per-wheel names end in ``_FL`` etc.
    units : dict of str to str
        SI unit of each column (``"m"``, ``"rad"``, ``"rad/m"``, ``""``, ``"N/m"``); the anti-pitch
        and Ackermann columns (:data:`PERCENT`) are dimensionless fractions, shown in percent.
    design_index : int
        Index of the design position (zero travel / roll / rack) in the sweep.
    """

    analysis: str
    axle: str
    x: str
    columns: dict[str, np.ndarray]
    units: dict[str, str]
    design_index: int = 0
    source: str = ""

    @property
    def summary(self) -> dict[str, float]:
        """Every finite column at the design position (zero travel / roll / rack), SI."""
        i = self.design_index
        return {k: float(v[i]) for k, v in self.columns.items() if np.isfinite(v[i])}

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.columns:
            raise one_of("column", name, self.columns, context=self.analysis, sort=False)
        return self.columns[name]

    def _display_unit(self, name: str) -> tuple[str, float]:
        base = name.rsplit("_", 1)[0] if name.rsplit("_", 1)[-1] in ("FL", "FR", "RL", "RR") else name
        if base in PERCENT:
            return "pct", 100.0
        return _DISPLAY[self.units[name]]

    def display(self, name: str) -> tuple[np.ndarray, str]:
        """A column in display units (mm, deg, N/mm, pct) and the unit's name."""
        unit, factor = self._display_unit(name)
        return self.columns[name] * factor, unit

    def header(self, name: str) -> str:
        unit, _ = self._display_unit(name)
        return f"{name}_{unit.replace('/', '_per_')}" if unit else name

    def to_frame(self, display: bool = False):
        """The sweep as a pandas DataFrame indexed by the sweep variable :attr:`x`.

        Parameters
        ----------
        display : bool
            False (default): SI values under the bare names (``camber_FL`` in rad), the units in
            ``df.attrs["units"]``.  True: the values and column names of :meth:`to_csv` (display
            units: mm, deg, deg/m, N/mm, pct; ``camber_FL_deg``), so ``df.reset_index()`` is the CSV
            file's table.

        Returns
        -------
        pandas.DataFrame
            ``df.attrs`` holds ``units`` (per column and for the index), ``analysis``, ``axle`` and
            ``source``.  Needs pandas (``pip install 'camber[pandas]'``).
        """
        from camber.interop import pandas

        pd = pandas("KinematicsCurves.to_frame")
        if display:
            cols = {self.header(n): self.display(n)[0] for n in self.columns}
            units = {self.header(n): self._display_unit(n)[0] for n in self.columns}
            x = self.header(self.x)
        else:
            cols = {n: np.asarray(v, float) for n, v in self.columns.items()}
            units = dict(self.units)
            x = self.x
        df = pd.DataFrame(cols).set_index(x)
        df.attrs.update(units=units, analysis=self.analysis, axle=self.axle, source=self.source)
        return df

    def to_csv(self, path: str | Path, force: bool = False) -> Path:
        """Write the columns in display units, with unit suffixes (``camber_deg_FL`` -> ``camber_FL_deg``)."""
        path = check_writable(path, force)
        names = list(self.columns)
        data = np.column_stack([self.display(n)[0] for n in names])
        write_csv(path, [self.header(n) for n in names], ([f"{v:.10g}" for v in row] for row in data),
                  comments=[f"camber kinematics: {self.analysis}, {self.axle} axle; {self.source}"], force=force)
        return path


# --------------------------------------------------------------------------- per-corner quantities

def _corner_quantities(cc: CompiledCorner, Q: np.ndarray, P: np.ndarray) -> dict[str, np.ndarray]:
    """Design-report quantities of one corner along a rig sweep (SI).

    The pose and design quantities (caster, KPI, scrub radius, trail, instant centres, anti-pitch,
    half-track change ...) are outputs of the compiled symbolic corner; what is added here are the
    rates along the sweep (camber gain, bump steer, rack gain, motion ratios, wheel rate).
    """
    corner: CornerGeometry = cc.symbolic.corner
    out = cc.outputs(Q, P)
    rated = [n for n in ("camber", "toe", "steer", "spring_length", "damper_length") if n in out]
    dq, d = cc.derivatives("rig", Q, P, names=rated)
    dtr = _IP("travel")
    # knuckle speed per unit travel (rotations scaled by the wheel radius), relative to design:
    # it grows without bound as a link approaches full extension (the end of travel, a toggle)
    v = dq[:, :, dtr].copy()
    v[:, -3 if not corner.kind.planar else -1:] *= corner.wheel_radius
    speed = np.linalg.norm(v, axis=1)
    planar = corner.kind.planar
    res = {"travel": out["travel"], "camber": out["camber"], "_speed": speed}
    if not planar:                                  # a front-view mechanism neither steers nor moves fore-aft
        res.update(toe=out["toe"], steer=out["steer"], bump_steer=d["toe"][:, dtr])
    res["camber_gain"] = d["camber"][:, dtr]
    if corner.steered:
        res["rack_gain"] = d["steer"][:, _IP("rack")]
    for name in ("contact_x", "contact_y", "contact_z", "contact_rate_y", "contact_rate_z") + tuple(DESIGN_QUANTITIES):
        if name in out:
            res[name] = out[name]
    res["ground_z"] = out["contact_z"]
    for end in ("spring", "damper"):
        if f"{end}_length" in out:
            res[f"{end}_length"] = out[f"{end}_length"]
            res[f"{end}_motion_ratio"] = -d[f"{end}_length"][:, dtr]
    if corner.spring_rate is not None:
        mr = res["spring_motion_ratio"]
        force = corner.spring_preload + corner.spring_rate * (cc.design_output("spring_length") - res["spring_length"])
        dmr = -cc.second_derivatives("rig", Q, P, "travel", names=["spring_length"])["spring_length"]
        res["wheel_rate"] = corner.spring_rate * mr ** 2 + force * dmr
    return res


def _design_index(P: np.ndarray) -> int:
    return int(np.argmin(np.linalg.norm(P, axis=0)))


_UNITS = {"travel": "m", "camber": "rad", "toe": "rad", "steer": "rad", "camber_gain": "rad/m",
          "bump_steer": "rad/m", "contact_x": "m", "contact_y": "m", "contact_z": "m", "half_track_change": "m",
          "wheelbase_change": "m", "ground_z": "m", "caster": "rad", "kpi": "rad", "scrub_radius": "m",
          "trail": "m", "ic_y": "m", "ic_z": "m", "svic_x": "m", "svic_z": "m", "spring_length": "m",
          "damper_length": "m", "spring_motion_ratio": "", "damper_motion_ratio": "", "wheel_rate": "N/m",
          "camber_ground": "rad", "track_change": "m", "roll_centre_height": "m", "roll_centre_y": "m",
          "roll_angle": "rad", "rack": "m", "anti_dive": "", "anti_lift_braking": "", "anti_squat": "",
          "anti_lift_traction": "", "ackermann": "", "rack_gain": "rad/m"}
#: Dimensionless fractions shown in percent (CSV suffix ``_pct``, which read_table reads back as a fraction).
PERCENT = ("anti_dive", "anti_lift_braking", "anti_squat", "anti_lift_traction", "ackermann")
_REPORTED = ("travel", "camber", "toe", "steer", "camber_gain", "bump_steer", "caster", "kpi", "scrub_radius",
             "trail", "half_track_change", "wheelbase_change", "ic_y", "ic_z", "svic_x", "svic_z",
             "spring_length", "spring_motion_ratio", "damper_length", "damper_motion_ratio", "wheel_rate")


#: Knuckle speed per unit travel, relative to design, above which a sweep point is flagged.
LOCKUP_WARNING = 3.0


def _warn_near_lockup(cc: CompiledCorner, res: dict, P: np.ndarray) -> None:
    i0 = _design_index(P)
    ratio = res["_speed"] / res["_speed"][i0]
    bad = np.flatnonzero(ratio > LOCKUP_WARNING)
    if bad.size:
        j = bad[np.argmax(ratio[bad])]
        what = ", ".join(f"{n} {P[i, j]:+.3g} m" for i, n in enumerate(POSE_PARAMETERS[:2]) if P[i, j] != 0)
        warnings.warn(CamberWarning(
            f"{cc.where}: near the end of its travel at {what}: the knuckle moves {ratio[j]:.1f} times as fast "
            f"per unit input as at design (a link close to full extension); the curves change rapidly there"),
            stacklevel=3)


def _assemble(suspension: KinematicSuspension, analysis: str, axle: str, P_left: np.ndarray,
              P_right: np.ndarray, x: str, extra_x: dict | None = None, extra: tuple = ()) -> KinematicsCurves:
    g = suspension.geometry
    cl, cr = suspension.axle_corners(axle)
    rl = _corner_quantities(cl, cl.solve("rig", P_left), P_left)
    rr = _corner_quantities(cr, cr.solve("rig", P_right), P_right)
    _warn_near_lockup(cl, rl, P_left)
    _warn_near_lockup(cr, rr, P_right)
    cols: dict[str, np.ndarray] = dict(extra_x or {})
    units = {k: _UNITS[k] for k in cols}
    for name in _REPORTED + ("anti_dive", "anti_lift_braking", "anti_squat", "anti_lift_traction") + extra:
        for res, cc in ((rl, cl), (rr, cr)):
            if name in res:
                cols[f"{name}_{cc.label}"] = res[name]
                units[f"{name}_{cc.label}"] = _UNITS[name]
    cols["track_change"] = rl["half_track_change"] + rr["half_track_change"]
    units["track_change"] = "m"
    rc = roll_centre(rl, rr)
    cols["roll_centre_height"], cols["roll_centre_y"] = rc["roll_centre_height"], rc["roll_centre_y"]
    units["roll_centre_height"] = units["roll_centre_y"] = "m"
    return KinematicsCurves(analysis=analysis, axle=axle, x=x, columns=cols, units=units,
                            design_index=_design_index(P_left), source=f"{g.label} ({g.source})")


def _sweep(values, default: tuple[float, float], n: int, what: str) -> np.ndarray:
    lo, hi = default if values is None else values
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo >= hi:
        raise CamberError(f"{what} range must be increasing, got ({lo:g}, {hi:g})")
    if n < 3:
        raise CamberError(f"{what}: at least 3 points are needed, got {n}")
    return np.linspace(lo, hi, n)


def _suspension(geometry) -> KinematicSuspension:
    return geometry if isinstance(geometry, KinematicSuspension) else KinematicSuspension(geometry)


def parallel_travel(geometry, axle: str = "front", travel: tuple[float, float] | None = None,
                    n: int = 41) -> KinematicsCurves:
    """Both wheels of an axle move together (bump and rebound), body fixed.

    Parameters
    ----------
    geometry : KinematicSuspension, VehicleGeometry, str or Path
    axle : {"front", "rear"}
    travel : (float, float), optional
        Wheel-centre travel range (m, jounce positive); default (-0.08, 0.08).
    n : int
        Number of points.

    Returns
    -------
    KinematicsCurves
        Per wheel: camber, toe, caster, KPI, scrub radius, trail, camber gain, bump steer,
        half-track and wheelbase change, instant centres, motion ratios, wheel rate, anti-pitch
        percentages; per axle: track change and roll-centre height.
    """
    s = _suspension(geometry)
    t = _sweep(travel, (-0.08, 0.08), n, "travel")
    cl, cr = s.axle_corners(axle)
    P = cl.params(travel=t)
    return _assemble(s, "parallel-travel", axle, P, P, "travel_" + cl.label)


def opposite_travel(geometry, axle: str = "front", travel: tuple[float, float] | None = None,
                    n: int = 41) -> KinematicsCurves:
    """The wheels of an axle move in opposite directions (body roll on a rig), body fixed.

    The left wheel moves by ``travel``, the right by ``-travel``.  ``roll_angle`` is the body's
    roll relative to the axle, right-hand about +x (left side up positive): the left wheel in
    jounce means the body's left side is down, ``roll_angle = -atan(2 travel / track)``.
    ``camber_ground_XX`` is the camber relative to the ground the body would have on level
    ground at that roll angle.
    """
    s = _suspension(geometry)
    t = _sweep(travel, (-0.06, 0.06), n, "travel")
    cl, cr = s.axle_corners(axle)
    track = s.geometry.track(axle)
    roll = -np.arctan2(2 * t, track)
    curves = _assemble(s, "opposite-travel", axle, cl.params(travel=t), cr.params(travel=-t), "roll_angle",
                       {"roll_angle": roll})
    for cc in (cl, cr):
        sign = cc.symbolic.corner.sign
        name = f"camber_ground_{cc.label}"
        curves.columns[name] = curves.columns[f"camber_{cc.label}"] - sign * roll
        curves.units[name] = "rad"
    return curves


def steer_sweep(geometry, axle: str = "front", rack: tuple[float, float] | None = None,
                n: int = 41) -> KinematicsCurves:
    """Rack travel with the wheel centres at design height (a steering sweep on a rig).

    ``rack`` (m) moves the steering rack to the left (+y); default (-0.06, 0.06).  Adds
    ``rack_gain_XX`` (rad of steer per m of rack) and, with both axles in the file,
    ``ackermann`` (a fraction, 1 = ideal): (d_inner - d_outer) / (d_inner - d_outer,Ackermann) with
    cot d_outer,Ackermann - cot d_inner = track / wheelbase, the steer angles measured from their
    straight-ahead values (static toe removed).
    """
    s = _suspension(geometry)
    cl, cr = s.axle_corners(axle)
    if not cl.symbolic.corner.steered:
        raise CamberError(f"{s.geometry.label}: the {axle} axle is not steered (set steered = true in [{axle}])")
    r = _sweep(rack, (-0.06, 0.06), n, "rack")
    P = cl.params(rack=r)
    curves = _assemble(s, "steer", axle, P, P, "rack", {"rack": r}, extra=("rack_gain",))
    g = s.geometry
    if {"front", "rear"} <= set(g.axles) and axle == "front":
        i0 = curves.design_index                # steer angles from straight ahead (static toe removed)
        dl = curves.columns[f"steer_{cl.label}"] - curves.columns[f"steer_{cl.label}"][i0]
        dr = curves.columns[f"steer_{cr.label}"] - curves.columns[f"steer_{cr.label}"][i0]
        inner = np.where(dl > 0, dl, -dr)       # left turn: the left wheel is inside
        outer = np.where(dl > 0, dr, -dl)
        ratio = g.track(axle) / g.wheelbase
        with np.errstate(divide="ignore", invalid="ignore"):
            ideal = np.arctan(1.0 / (1.0 / np.tan(inner) + ratio))
            ack = (inner - outer) / (inner - ideal)
        curves.columns["ackermann"] = np.where(np.abs(inner) > math.radians(1.0), ack, np.nan)
        curves.units["ackermann"] = ""                 # a fraction, shown in percent
    return curves


# ------------------------------------------------------------------------------- derivatives

_TABLE_OUTPUTS = {"x": "contact_ground_x", "y": "contact_ground_y", "z": "travel", "camber": "inclination_ground",
                  "steer": "steer_ground", "spring": "spring_length", "damper": "damper_length"}


def suspension_derivatives(geometry, bounce: float = 0.0, roll: float = 0.0, pitch: float = 0.0,
                           rack: float = 0.0) -> SuspensionDerivatives:
    """Maalej's suspension derivatives of every wheel at a body operating point.

    Each corner's contact point stays on the ground plane while the body moves (Maalej §3.3); the
    derivatives of (x, y, z, camber, steer, spring, damper) with respect to (bounce, roll, pitch,
    yaw) about the CG come from the implicit-function theorem.  See
    :mod:`camber.symbolic.kinematics.derivatives` for the quantities and signs (ground frame;
    ``table.relative_to_body()`` for the suspension's own part).  A 2-D (front-view) corner gives
    Maalej's Table 6.1 entries only: y, z, camber, spring and damper against bounce and roll.

    The table also carries the derivatives of the kinematic design quantities with respect to the
    body modes (``table.design_derivative("caster", "pitch", "FL")``,
    ``table.design_derivative("roll_centre_height", "bounce", "front")``): the corners' symbolic
    design outputs, differentiated along the same ground-contact solution; the roll centre's by
    the chain rule through both corners of the axle.

    Parameters
    ----------
    geometry : KinematicSuspension, VehicleGeometry, str or Path
        Needs ``[vehicle] cg``.
    bounce : float
        Body heave from design (m, up).
    roll, pitch : float
        Body roll and pitch from design (rad, ISO 8855).
    rack : float
        Rack travel (m, to the left).
    """
    s = _suspension(geometry)
    g = s.geometry
    g.require_cg("the suspension derivatives (the body modes turn about it)")
    values, contact, design, design_values, solved = {}, {}, {}, {}, {}
    for corner in g.corners:
        cc = s.corner(corner.label)
        P = cc.params(bounce=bounce, roll=roll, pitch=pitch, rack=rack)
        Q = cc.solve("ground", P)
        _, d = cc.derivatives("ground", Q, P)
        out = cc.outputs(Q, P)
        solved[corner.label] = (out, d)
        names = [n for n in ("camber", "toe") + tuple(DESIGN_QUANTITIES) if n in out]
        design[corner.label] = {(n, m): float(d[n][0, _IP(m)]) for n in names for m in MODES}
        design_values[corner.label] = {n: float(out[n][0]) for n in names}
        contact[corner.label] = tuple(float(out[f"contact_ground_{c}"][0]) - g.cg[i] for i, c in enumerate("xyz"))
        planar = corner.kind.planar
        entries = {}
        for q, name in _TABLE_OUTPUTS.items():
            if name in d and not (planar and q in ("x", "steer")):
                for m in MODES:
                    if not (planar and m in ("pitch", "yaw")):     # a front-view mechanism: Maalej's Table 6.1
                        entries[(q, m)] = float(d[name][0, _IP(m)])
        values[corner.label] = entries
    for name, axle in g.axles.items():                 # the roll centre and its migration with the body modes
        (ol, dl), (orr, dr) = solved[axle.left.label], solved[axle.right.label]
        rc = roll_centre(ol, orr, dl, dr)
        design[name] = {(n, m): float(rc[f"d{n}"][0, _IP(m)]) for n in ("roll_centre_height", "roll_centre_y")
                        for m in MODES}
        design_values[name] = {n: float(rc[n][0]) for n in ("roll_centre_height", "roll_centre_y")}
    track = {a: g.track(a) for a in g.axles}
    wheelbase = g.wheelbase if {"front", "rear"} <= set(g.axles) else None
    return SuspensionDerivatives(values, source=f"{g.label} ({g.source})",
                                 operating_point={"bounce": bounce, "roll": roll, "pitch": pitch, "rack": rack},
                                 track=track, wheelbase=wheelbase, contact=contact, design=design,
                                 design_values=design_values)


def write_derivative_table(table: SuspensionDerivatives, path: str | Path, force: bool = False,
                           axes: str = "ISO", length_unit: str = "m") -> Path:
    """Write a derivative table as CSV: ``derivative,unit,FL,FR,RL,RR`` (Maalej Tables 6.1/6.2 form).

    ``axes="SAE"`` with ``length_unit="in"`` gives Maalej's own axes and units.  The first line
    records the axes (``# axes: ISO``), which :func:`read_derivative_table` needs.
    """
    path = check_writable(path, force)
    if axes not in ("ISO", "SAE"):
        raise CamberError(f"axes must be ISO or SAE, got {axes!r}")
    from camber.symbolic.kinematics.derivatives import MODE_UNITS, QUANTITY_UNITS
    from camber.symbolic.units import conversion_factor
    k = conversion_factor(length_unit, where="length unit")
    with atomic_write(path, force=force) as f:
        f.write(f"# axes: {axes}\n# {table.source}\n")
        if table.operating_point:
            f.write("# operating point (SI): "
                    + ", ".join(f"{n}={v:g}" for n, v in table.operating_point.items()) + "\n")
        f.write("derivative,unit," + ",".join(table.wheels) + "\n")
        sae = table.to_sae(length_unit) if axes == "SAE" else None
        for name, _, vals in table.rows():
            q, m = name[1:].split("/d")
            qu = length_unit if QUANTITY_UNITS[q] == "m" else "rad"
            mu = length_unit if MODE_UNITS[m] == "m" else "rad"
            if sae is not None:
                shown = [sae[w].get((q, m), math.nan) for w in table.wheels]
            else:
                factor = (1 / k if qu == length_unit else 1.0) / (1 / k if mu == length_unit else 1.0)
                shown = [vals[w] * factor for w in table.wheels]
            f.write(f"{name},{qu}/{mu}," + ",".join("" if math.isnan(v) else f"{v:.8g}" for v in shown) + "\n")
    return path


def read_derivative_table(path: str | Path) -> SuspensionDerivatives:
    """Read a derivative table written by :func:`write_derivative_table` or measured (SPMD).

    The file starts with ``# axes: ISO`` or ``# axes: SAE``; then a header
    ``derivative,unit,<wheels>`` with wheel labels FL, FR, RL, RR (any subset, any order); one
    row per derivative (``dcamber/droll,rad/rad,0.903``), empty cells for missing values.
    """
    from camber.io.table import read_rows
    path = Path(path)
    axes = None
    try:
        for line in path.read_text(encoding="utf-8").splitlines():
            if line.startswith("#") and "axes:" in line:
                axes = line.split("axes:", 1)[1].strip().split()[0]
                break
    except FileNotFoundError:
        raise CamberError(f"{path}: no such file") from None
    if axes is None:
        raise CamberError(f"{path.name}: line 1 must state the axes ('# axes: ISO' or '# axes: SAE')")
    _, header, rows = read_rows(path)
    if header[:2] != ["derivative", "unit"]:
        raise CamberError(f"{path.name}: header must start with 'derivative,unit', got {','.join(header[:2])}")
    wheels = header[2:]
    table_rows = []
    for line, cells in rows:
        if len(cells) != len(header):
            raise CamberError(f"{path.name}:{line}: expected {len(header)} cells, got {len(cells)}")
        vals = {}
        for w, cell in zip(wheels, cells[2:]):
            try:
                vals[w] = float(cell) if cell.strip() else math.nan
            except ValueError:
                raise CamberError(f"{path.name}:{line}: {w} value {cell!r} is not a number") from None
        table_rows.append((cells[0], cells[1], vals))
    return SuspensionDerivatives.from_rows(table_rows, source=path.name, axes=axes)


_MAALEJ_TABLES = {"6.1": "table_6_1_derivatives_2d.csv", "6.2": "table_6_2_derivatives_3d.csv",
                  "6.4": "table_6_4_spmd_camry.csv"}


def maalej_derivative_table(table: str) -> SuspensionDerivatives:
    """Maalej's published suspension derivatives (Tables 6.1, 6.2, 6.4) in SI and ISO 8855 axes.

    Parameters
    ----------
    table : {"6.1", "6.2", "6.4"}
        2-D SLA, 3-D SLA (both computed in the thesis), or the SPMD measurement of a 1983 Toyota
        Camry front suspension.  Provenance and the wheel-order inference are in
        ``camber/data/maalej1988/README.md``.
    """
    if table not in _MAALEJ_TABLES:
        raise one_of("Maalej table", table, _MAALEJ_TABLES, sort=False)
    return read_derivative_table(Path(__file__).parent / "data" / "maalej1988" / _MAALEJ_TABLES[table])


def fit_derivatives(data, mode: str, degree: int = 2, source: str = "") -> SuspensionDerivatives:
    """Suspension derivatives from a measured quasi-static sweep (an SPMD/K&C bounce or roll test).

    Maalej (§6.5) computes the derivatives "by statistical analysis" of SPMD test data.  Each
    measured quantity is fitted by least squares with a polynomial of ``degree`` in the mode
    variable, and the derivative is the polynomial's slope at the design point (mode = 0, or the
    middle of the data if 0 is outside it).

    Parameters
    ----------
    data : mapping of str to array
        SI columns (e.g. from :func:`camber.io.table.read_table`): the mode variable, named
        ``bounce`` (m) or ``roll``/``pitch``/``yaw`` (rad), and any of ``x_FL``, ``y_FL``,
        ``z_FL``, ``camber_FL``, ``steer_FL``, ``spring_FL``, ``damper_FL`` (m or rad, ISO 8855;
        camber and steer as rotations about +x and +z, ground frame) for the wheels measured.
        Side-signed rig angles must be converted first: rotation = -camber, steer = -toe on a
        left wheel; +camber, +toe on a right wheel.
    mode : {"bounce", "roll", "pitch", "yaw"}
    degree : int
        Polynomial degree (1 = straight line).
    source : str
        Provenance for the table.

    Returns
    -------
    SuspensionDerivatives
        One column of the table (the given mode) for each wheel present.
    """
    from camber.symbolic.kinematics.derivatives import QUANTITIES
    from camber.symbolic.kinematics.geometry import WHEELS
    if mode not in MODES:
        raise one_of("mode", mode, MODES, context=source, sort=False)
    if mode not in data:
        raise CamberError(f"{source or 'data'}: no '{mode}' column (the mode variable, SI)")
    x = np.asarray(data[mode], dtype=float)
    if x.size < degree + 2:
        raise CamberError(f"{source or 'data'}: {x.size} points cannot determine a degree-{degree} fit with a residual")
    x0 = 0.0 if x.min() <= 0.0 <= x.max() else 0.5 * (x.min() + x.max())
    values: dict[str, dict] = {}
    for name, column in data.items():
        q, _, wheel = name.rpartition("_")
        if q in QUANTITIES and wheel in WHEELS:
            y = np.asarray(column, dtype=float)
            V = np.vander(x - x0, degree + 1, increasing=True)
            coef, *_ = np.linalg.lstsq(V, y, rcond=None)
            values.setdefault(wheel, {})[(q, mode)] = float(coef[1])
    if not values:
        raise CamberError(f"{source or 'data'}: no measured columns; expected e.g. camber_FL, y_FL, steer_FL")
    return SuspensionDerivatives(values, source=source or f"fitted to a {mode} sweep",
                                 operating_point={mode: x0})


# ------------------------------------------------------------------------- hardpoint sensitivity

#: Quantities of :func:`hardpoint_sensitivity`: output, rate parameter, sign, SI unit.
_SENSITIVITY = {
    "camber": ("camber", None, 1.0, "rad"),
    "toe": ("toe", None, 1.0, "rad"),
    "half_track": ("contact_y", None, None, "m"),
    "camber_gain": ("camber", "travel", 1.0, "rad/m"),
    "bump_steer": ("toe", "travel", 1.0, "rad/m"),
    "spring_motion_ratio": ("spring_length", "travel", -1.0, ""),
}
#: Design quantities of the symbolic corner in :func:`hardpoint_sensitivity` (those the corner has).
_SENSITIVITY_DESIGN = ("caster", "kpi", "scrub_radius", "trail", "ic_y", "ic_z", "svic_x", "svic_z",
                       "anti_dive", "anti_lift_braking", "anti_squat", "anti_lift_traction")


@dataclass
class HardpointSensitivity:
    """How design quantities change when a hardpoint moves (left corner; the right is its mirror).

    Attributes
    ----------
    corner : str
        ``"FL"`` or ``"RL"``.
    travel : float
        Wheel travel (m) the quantities are taken at.
    coordinates : list of str
        Hardpoint coordinates (``"tie_rod_outer_z"``), as in the geometry file's left corner.
    values : dict of str to numpy.ndarray
        ``values[quantity][i]``: d quantity / d coordinate i, SI (quantity unit per m).
    units : dict of str to str
        SI unit of each quantity (divide by m for the sensitivity).
    """

    corner: str
    travel: float
    coordinates: list[str]
    values: dict[str, np.ndarray]
    units: dict[str, str]
    source: str = ""

    def largest(self, quantity: str, n: int = 5) -> list[tuple[str, float]]:
        """The ``n`` coordinates with the largest effect on ``quantity``: (name, SI sensitivity)."""
        v = self.values[quantity]
        order = np.argsort(-np.abs(v))[:n]
        return [(self.coordinates[i], float(v[i])) for i in order]

    def to_csv(self, path: str | Path, force: bool = False) -> Path:
        """Write ``coordinate,camber [deg per mm],...``: display units per mm of hardpoint motion."""
        path = check_writable(path, force)
        names = list(self.values)
        heads, factors = [], []
        for q in names:
            unit, k = _DISPLAY[self.units[q]]
            heads.append(f"{q} [{unit or '-'} per mm]")
            factors.append(k * 1e-3)
        with atomic_write(path, force=force) as f:
            f.write(f"# camber kinematics: hardpoint sensitivity of {self.corner} at travel {self.travel * 1e3:+g} mm; "
                    f"{self.source}\n")
            f.write("coordinate," + ",".join(heads) + "\n")
            for i, c in enumerate(self.coordinates):
                f.write(c + "," + ",".join(f"{self.values[q][i] * k:.8g}" for q, k in zip(names, factors)) + "\n")
        return path


def hardpoint_sensitivity(geometry, axle: str = "front", travel: float = 0.0) -> HardpointSensitivity:
    """Sensitivity of the kinematic design quantities to every hardpoint coordinate (rig, left corner).

    Derivatives by the implicit-function theorem with the hardpoints as parameters (no finite
    differences): d quantity / d coordinate = f_q dq/dhp + f_hp, dq/dhp = -G_q^{-1} G_hp, and for
    rates (camber gain, bump steer, motion ratio) the same applied to d f / d travel.  Moving a
    hardpoint moves the design position with it (the file's points *are* the design position), so
    at ``travel = 0`` camber and toe are fixed by the static angles and their sensitivities are 0;
    at a bump position (``travel = 0.05``) they say which point to move to change the curve.

    Parameters
    ----------
    geometry : KinematicSuspension, VehicleGeometry, str or Path
    axle : {"front", "rear"}
    travel : float
        Wheel travel (m, jounce positive) the quantities are evaluated at.

    Returns
    -------
    HardpointSensitivity
        Quantities ``camber``, ``toe`` (rad), ``half_track`` (m, contact point outward),
        ``camber_gain``, ``bump_steer`` (rad/m), ``spring_motion_ratio`` (when a spring is
        given), the design quantities of the symbolic corner it has (``caster``, ``kpi`` in rad;
        ``scrub_radius``, ``trail``, ``ic_y``, ``ic_z``, ``svic_x``, ``svic_z`` in m; anti-pitch
        fractions), each per metre of hardpoint motion, and the axle's ``roll_centre_height`` and
        ``roll_centre_y`` (m per m) for the point moved on **both** sides (the right corner's point
        by the mirror image of the left one's displacement), as when the file's right corner is
        mirrored.  Anti-pitch sensitivities hold the wheelbase fixed (a vehicle dimension).
    """
    s = _suspension(geometry)
    cl, cr = s.axle_corners(axle)
    sym = cl.symbolic
    P = cl.params(travel=travel)
    Q = cl.solve("rig", P)
    out_units, values = {}, {}
    for quantity, (name, rate, sign, unit) in _SENSITIVITY.items():
        if name not in cl.output_names:
            continue
        sens = cl.hardpoint_sensitivities("rig", Q, P, [name], rate)
        v = sens[f"d{name}/d{rate}" if rate else name][0]
        values[quantity] = v * (sign if sign is not None else sym.corner.sign)
        out_units[quantity] = unit
    design = [n for n in _SENSITIVITY_DESIGN if n in cl.output_names]
    sens = cl.hardpoint_sensitivities("rig", Q, P, design)
    for name in design:
        values[name] = sens[name][0]
        out_units[name] = DESIGN_QUANTITIES[name]
    # the roll centre: both corners, the right one's point moved by the mirrored displacement
    from camber.codegen.kinematics import ROLL_CENTRE_INPUTS
    names = list(ROLL_CENTRE_INPUTS)
    Qr = cr.solve("rig", P)
    mirror = np.array([-1.0 if h.name.endswith("_y") else 1.0 for h in cr.symbolic.hardpoints])
    if [h.name for h in cr.symbolic.hardpoints] == [h.name for h in sym.hardpoints]:
        left, right = cl.hardpoint_sensitivities("rig", Q, P, names), cr.hardpoint_sensitivities("rig", Qr, P, names)
        rc = roll_centre(cl.outputs(Q, P), cr.outputs(Qr, P), left, {k: v * mirror for k, v in right.items()})
        for name in ("roll_centre_height", "roll_centre_y"):
            values[name] = rc[f"d{name}"][0]
            out_units[name] = "m"
    point_names = set(sym.corner.points)
    cols = [i for i, h in enumerate(sym.hardpoints) if h.name.rpartition("_")[0] in point_names]
    coords = [sym.hardpoints[i].name for i in cols]
    return HardpointSensitivity(corner=cl.label, travel=travel, coordinates=coords,
                                values={k: v[cols] for k, v in values.items()}, units=out_units,
                                source=f"{s.geometry.label} ({s.geometry.source})")
