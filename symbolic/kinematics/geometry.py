"""Suspension geometry files: hardpoints in TOML, read into SI with the conventions made explicit.

Conventions
-----------
* **Axes**: ISO 8855 vehicle axes fixed in the body: x forward, y to the **left**, z up.  The
  origin is wherever the file puts it (commonly the ground below the front-axle centre); every
  point of a file is in the same frame.
* **Corners**: hardpoints are given for the **left** corner of each axle (y > 0).  The right
  corner is the mirror image (y -> -y) unless ``[AXLE.hardpoints_right]`` gives all its points.
  Wheels are labelled FL, FR, RL, RR (front-left first).
* **Units**: coordinates and lengths in ``[geometry] length_unit`` (default ``"m"``); angles are
  keys ending in ``_deg``; other quantities are SI numbers or ``{ value = ..., unit = "..." }``.
* **Angles** (design convention, ISO 8855): camber positive when the top of the wheel leans
  outward; toe positive for toe-in (front of the wheel towards the centre line).
* **Design position**: the hardpoints as written are the design (zero-travel) position; link
  lengths are taken from it.

File format
-----------
::

    [geometry]
    name = "sedan"                         # optional, default: file name
    source = "illustrative, not measured"  # required: where the numbers come from
    length_unit = "mm"                     # unit of every coordinate / length below

    [vehicle]                              # optional; needed for suspension derivatives and anti-dive
    cg = [-1250.0, 0.0, 550.0]             # sprung-mass centre of gravity; body modes turn about it
    brake_front_fraction = 0.65            # share of braking force on the front axle (anti-dive/lift)
    drive_front_fraction = 0.0             # share of drive force on the front axle (anti-squat/lift)

    [front]                                # an axle: [front] and/or [rear]
    type = "double_wishbone"               # double_wishbone | macpherson | multilink | double_wishbone_2d
    wheel_radius = 310.0                   # loaded radius, wheel centre to ground
    camber_deg = -0.5                      # static camber (sets the wheel's spin axis)
    toe_deg = 0.1                          # static toe-in
    steered = true                         # default: true at the front, false at the rear
    spring_rate = { value = 30.0, unit = "N/mm" }     # optional, for the wheel rate
    spring_preload = { value = 3800.0, unit = "N" }   # optional spring force at design

    [front.hardpoints]                     # left corner; names depend on the type
    upper_front = [...]                    # see SUSPENSION_TYPES for each type's names
    ...

    [front.attachments]                    # optional: the body a spring/damper end is fixed in
    spring_lower = "lower_arm"             # body | knuckle | an arm | a link (point on its axis)

A ``double_wishbone_2d`` axle gives its points as ``[y, z]`` in the front-view plane
``x = axle_x`` (an axle key, length unit, default 0); two 2-D axles need different ``axle_x``.

Every error is one line naming the file and the key, e.g.
``"sedan.toml: [front.hardpoints] missing points: tie_rod_outer"``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from camber.symbolic.errors import CamberError, one_of
from camber.symbolic.kinematics.design import Vec, design_contact_point
from camber.symbolic.kinematics.topology import OPTIONAL_POINTS, SUSPENSION_TYPES, SuspensionType
from camber.symbolic.reading import read_toml, toml_number as _number, toml_quantity as _quantity
from camber.symbolic.units import dimension, to_si, units_of

__all__ = ["CornerGeometry", "AxleGeometry", "VehicleGeometry", "load_geometry", "geometry_from_dict",
           "WHEELS"]

#: Wheel order everywhere in camber.
WHEELS = ("FL", "FR", "RL", "RR")

_TOP = ("geometry", "vehicle", "front", "rear")
_GEOMETRY_KEYS = ("name", "source", "length_unit")
_VEHICLE_KEYS = ("cg", "brake_front_fraction", "drive_front_fraction")
_AXLE_KEYS = ("type", "wheel_radius", "camber_deg", "toe_deg", "steered", "spring_rate", "spring_preload",
              "hardpoints", "hardpoints_right", "attachments", "kingpin", "axle_x")
#: Points closer than this are "coincident" (m).
COINCIDENT = 1e-6


@dataclass(frozen=True)
class CornerGeometry:
    """One corner's suspension at its design position, in SI and ISO 8855 body axes.

    Attributes
    ----------
    axle : {"front", "rear"}
    side : {"left", "right"}
    label : str
        ``"FL"``, ``"FR"``, ``"RL"`` or ``"RR"``.
    kind : SuspensionType
        The topology (names, links, joints).
    points : dict of str to (float, float, float)
        Hardpoints in m (2-D types: x = 0).
    wheel_radius : float
        Loaded radius (m), wheel centre to ground along the wheel plane.
    camber, toe : float
        Static camber (rad, top outward positive) and toe (rad, toe-in positive).
    steered : bool
        Whether the steer link's inner point moves with the rack.
    attachments : dict of str to str
        The body each spring/damper point present is fixed in.
    kingpin : tuple of str or None
        Explicit steering-axis points (lower, upper), overriding the type's.
    spring_rate : float or None
        Spring rate (N/m), for the wheel rate.
    spring_preload : float
        Spring force at design (N, compression positive).
    where : str
        ``"file.toml: [front]"``, for messages.
    """

    axle: str
    side: str
    label: str
    kind: SuspensionType
    points: dict[str, Vec]
    wheel_radius: float
    camber: float
    toe: float
    steered: bool
    attachments: dict[str, str]
    kingpin: tuple[str, str] | None
    spring_rate: float | None
    spring_preload: float
    where: str

    @property
    def sign(self) -> int:
        """+1 for a left corner, -1 for a right one (y of the outboard direction)."""
        return 1 if self.side == "left" else -1

    @property
    def kingpin_points(self) -> tuple[str, str] | None:
        """The (lower, upper) steering-axis points, or None for a virtual axis."""
        return self.kingpin or self.kind.kingpin


@dataclass(frozen=True)
class AxleGeometry:
    """The two corners of one axle."""

    axle: str
    left: CornerGeometry
    right: CornerGeometry

    @property
    def kind(self) -> SuspensionType:
        return self.left.kind

    @property
    def corners(self) -> tuple[CornerGeometry, CornerGeometry]:
        return (self.left, self.right)


@dataclass(frozen=True)
class VehicleGeometry:
    """A geometry file: one or two axles and the vehicle data the derivatives need.

    Attributes
    ----------
    name, source : str
    path : Path or None
    cg : (float, float, float) or None
        Sprung-mass centre of gravity (m), the centre of the body modes.
    brake_front_fraction, drive_front_fraction : float or None
    axles : dict of str to AxleGeometry
        ``"front"`` and/or ``"rear"``.
    """

    name: str
    source: str
    path: Path | None
    cg: Vec | None
    brake_front_fraction: float | None
    drive_front_fraction: float | None
    axles: dict[str, AxleGeometry] = field(default_factory=dict)
    origin: str = ""

    @property
    def label(self) -> str:
        """How messages name the geometry: the file name (or the name it was read under)."""
        return self.origin or (self.path.name if self.path else self.name)

    @property
    def corners(self) -> list[CornerGeometry]:
        """Corners in the order FL, FR, RL, RR (those present)."""
        out = []
        for axle in ("front", "rear"):
            if axle in self.axles:
                out += list(self.axles[axle].corners)
        return out

    def axle(self, name: str) -> AxleGeometry:
        """The named axle, or a one-line error listing the axles the file has."""
        if name not in self.axles:
            raise one_of("axle", name, self.axles, context=self.label, sort=False)
        return self.axles[name]

    def require_cg(self, purpose: str) -> Vec:
        """The CG, or an error naming the missing key and what needs it."""
        if self.cg is None:
            raise CamberError(f"{self.label}: [vehicle] cg is needed for {purpose}")
        return self.cg

    def track(self, axle: str) -> float:
        """Design track (m): lateral distance between the two contact points."""
        a = self.axle(axle)
        return design_contact_point(a.left)[1] - design_contact_point(a.right)[1]

    @property
    def wheelbase(self) -> float:
        """Design wheelbase (m): fore-aft distance between the left contact points."""
        if not {"front", "rear"} <= set(self.axles):
            raise CamberError(f"{self.label}: the wheelbase needs both a [front] and a [rear] axle")
        return design_contact_point(self.axles["front"].left)[0] - design_contact_point(self.axles["rear"].left)[0]


# ----------------------------------------------------------------------------------------- reading

def load_geometry(path: str | Path) -> VehicleGeometry:
    """Read a suspension geometry TOML file (format in the module docstring).

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    VehicleGeometry
        Hardpoints in m, ISO 8855 body axes, left and right corners.
    """
    path = Path(path)
    return geometry_from_dict(read_toml(path, "geometry file"), name=path.stem, path=path)


def geometry_from_dict(data: Mapping[str, Any], name: str = "geometry", path: Path | None = None) -> VehicleGeometry:
    """Build a :class:`VehicleGeometry` from the parsed TOML table ``data`` (see :func:`load_geometry`)."""
    label = str(path) if path else name      # the path as given, so the user finds the file
    _check_keys(data, _TOP, label, "top-level table")
    meta = _table(data, "geometry", label, required=True)
    _check_keys(meta, _GEOMETRY_KEYS, label, "key in [geometry]")
    source = meta.get("source")
    if not isinstance(source, str) or not source.strip():
        raise CamberError(f"{label}: [geometry] source is required (where the hardpoints come from)")
    unit = meta.get("length_unit", "m")
    where = f"{label}: [geometry] length_unit"
    if not isinstance(unit, str):
        raise CamberError(f"{where} must be a string such as \"mm\"")
    lengths = ", ".join(units_of("m"))
    try:
        unit_dim = dimension(unit)
    except CamberError:
        raise CamberError(f"{where}: unknown length unit '{unit}'; valid: {lengths}") from None
    if unit_dim != "m":
        raise CamberError(f"{where} '{unit}' is not a length unit; valid: {lengths}")
    scale = to_si(1.0, unit, where=where)[0]

    vehicle = _table(data, "vehicle", label)
    _check_keys(vehicle, _VEHICLE_KEYS, label, "key in [vehicle]")
    cg = None
    if "cg" in vehicle:
        cg = _point(vehicle["cg"], scale, f"{label}: [vehicle] cg", planar=False)
    fractions = {}
    for key in ("brake_front_fraction", "drive_front_fraction"):
        value = vehicle.get(key)
        if value is not None:
            value = _number(value, f"{label}: [vehicle] {key}")
            if not 0.0 <= value <= 1.0:
                raise CamberError(f"{label}: [vehicle] {key} must be between 0 and 1, got {value:g}")
        fractions[key] = value

    axles = {}
    for axle in ("front", "rear"):
        if axle in data:
            axles[axle] = _axle(data[axle], axle, scale, label)
    if not axles:
        raise CamberError(f"{label}: no axle; add a [front] or [rear] table")
    if len(axles) == 2 and all(a.kind.planar for a in axles.values()):
        xf, xr = (axles[a].left.points["wheel_centre"][0] for a in ("front", "rear"))
        if xf <= xr:
            raise CamberError(f"{label}: [rear] axle_x must be behind (less than) [front] axle_x for 2-D axles, "
                              f"got {xr:g} m and {xf:g} m")
    return VehicleGeometry(name=str(meta.get("name", name)), source=source.strip(), path=path, cg=cg,
                           brake_front_fraction=fractions["brake_front_fraction"],
                           drive_front_fraction=fractions["drive_front_fraction"], axles=axles,
                           origin=path.name if path else name)   # display name; load errors name the path


def _axle(table: Any, axle: str, scale: float, label: str) -> AxleGeometry:
    where = f"{label}: [{axle}]"
    if not isinstance(table, dict):
        raise CamberError(f"{where} must be a table")
    _check_keys(table, _AXLE_KEYS, label, f"key in [{axle}]")
    if "type" not in table:
        raise CamberError(f"{where} type is required; valid: {', '.join(SUSPENSION_TYPES)}")
    if table["type"] not in SUSPENSION_TYPES:
        raise one_of("suspension type", str(table["type"]), SUSPENSION_TYPES, context=where, sort=False)
    kind = SUSPENSION_TYPES[table["type"]]
    if "wheel_radius" not in table:
        raise CamberError(f"{where} wheel_radius is required (loaded radius, in the length unit)")
    radius = _number(table["wheel_radius"], f"{where} wheel_radius") * scale
    if radius <= 0:
        raise CamberError(f"{where} wheel_radius must be positive")
    camber = math.radians(_number(table.get("camber_deg", 0.0), f"{where} camber_deg"))
    toe = math.radians(_number(table.get("toe_deg", 0.0), f"{where} toe_deg"))
    if kind.planar and toe != 0.0:
        raise CamberError(f"{where} toe_deg: a 2-D (front view) suspension has no toe")
    steered = table.get("steered", axle == "front")
    if not isinstance(steered, bool):
        raise CamberError(f"{where} steered must be true or false")
    if kind.steer_link is None and "steered" in table and steered:
        raise CamberError(f"{where} steered: a {kind.name} suspension has no steer link")
    rate = _quantity(table["spring_rate"], "N/m", f"{where} spring_rate") if "spring_rate" in table else None
    if rate is not None and rate < 0:
        raise CamberError(f"{where} spring_rate must be >= 0")
    preload = _quantity(table.get("spring_preload", 0.0), "N", f"{where} spring_preload")

    axle_x = _number(table.get("axle_x", 0.0), f"{where} axle_x") * scale
    if "axle_x" in table and not kind.planar:
        raise CamberError(f"{where} axle_x: only a double_wishbone_2d axle takes it (3-D points carry their own x)")
    left = _points(table, "hardpoints", kind, scale, label, axle, required=True, x=axle_x)
    right = _points(table, "hardpoints_right", kind, scale, label, axle, required=False, x=axle_x)
    if right is None:
        right = {k: (x, -y, z) for k, (x, y, z) in left.items()}
    elif set(right) != set(left):
        raise CamberError(f"{where}.hardpoints_right must name the same points as [{axle}.hardpoints]; "
                          f"differ: {', '.join(sorted(set(right) ^ set(left)))}")

    attachments = dict((k, v) for k, v in kind.default_attachments.items() if k in left)
    extra = table.get("attachments", {})
    if not isinstance(extra, dict):
        raise CamberError(f"{where}.attachments must be a table")
    for key, body in extra.items():
        if key not in OPTIONAL_POINTS:
            raise one_of("attachment", key, OPTIONAL_POINTS, context=f"{label}: [{axle}.attachments]", sort=False)
        if key not in left:
            raise CamberError(f"{label}: [{axle}.attachments] {key}: the point is not in [{axle}.hardpoints]")
        if body not in kind.bodies:
            raise one_of("body", str(body), kind.bodies, context=f"{label}: [{axle}.attachments] {key}", sort=False)
        attachments[key] = body
    for end in ("spring", "damper"):
        present = [p for p in (f"{end}_lower", f"{end}_upper") if p in left]
        if len(present) == 1:
            raise CamberError(f"{label}: [{axle}.hardpoints] {present[0]} needs its other end "
                              f"{end}_{'upper' if present[0].endswith('lower') else 'lower'}")
    if rate is not None and "spring_lower" not in left:
        raise CamberError(f"{where} spring_rate needs spring_lower and spring_upper hardpoints")

    kingpin = table.get("kingpin")
    if kingpin is not None:
        if (not isinstance(kingpin, list) or len(kingpin) != 2
                or not all(isinstance(k, str) and k in left for k in kingpin)):
            raise CamberError(f"{where} kingpin must be two hardpoint names [lower, upper]")
        kingpin = (kingpin[0], kingpin[1])

    corners = []
    for side, pts in (("left", left), ("right", right)):
        corner = CornerGeometry(axle=axle, side=side, label=("F" if axle == "front" else "R") + side[0].upper(),
                                kind=kind, points=pts, wheel_radius=radius, camber=camber, toe=toe,
                                steered=steered and kind.steer_link is not None, attachments=attachments,
                                kingpin=kingpin, spring_rate=rate, spring_preload=preload,
                                where=f"{where} ({side})")
        _check_corner(corner, label)
        corners.append(corner)
    return AxleGeometry(axle=axle, left=corners[0], right=corners[1])


def _points(table, key, kind: SuspensionType, scale, label, axle, required, x: float = 0.0) -> dict[str, Vec] | None:
    where = f"{label}: [{axle}.{key}]"
    raw = table.get(key)
    if raw is None:
        if required:
            raise CamberError(f"{label}: [{axle}.{key}] is required: the {kind.name} hardpoints "
                              f"{', '.join(kind.required_points)}")
        return None
    if not isinstance(raw, dict):
        raise CamberError(f"{where} must be a table of points")
    valid = kind.required_points + OPTIONAL_POINTS
    for name in raw:
        if name not in valid:
            raise one_of("hardpoint", name, valid, context=f"{where} ({kind.name})", sort=False)
    missing = [p for p in kind.required_points if p not in raw]
    if missing:
        raise CamberError(f"{where} missing points: {', '.join(missing)}")
    return {name: _point(value, scale, f"{where} {name}", kind.planar, x) for name, value in raw.items()}


def _check_corner(corner: CornerGeometry, label: str) -> None:
    """Reject degenerate geometry with a message naming the points."""
    pts, kind, where = corner.points, corner.kind, corner.where
    wc = pts["wheel_centre"]
    if corner.side == "left" and wc[1] <= 0:
        raise CamberError(f"{where}: wheel_centre has y = {wc[1]:g} m; give the left corner "
                          f"(y > 0, ISO 8855 y points left)")
    if corner.side == "right" and wc[1] >= 0:
        raise CamberError(f"{where}: wheel_centre has y = {wc[1]:g} m; the right corner needs y < 0")

    def coincide(a: str, b: str, what: str) -> None:
        if _dist(pts[a], pts[b]) < COINCIDENT:
            raise CamberError(f"{where}: points {a} and {b} coincide ({what})")

    for link in kind.links:
        coincide(link.inner, link.outer, f"link {link.name} has zero length")
    for arm in kind.arms:
        if len(arm.pivots) == 2:
            coincide(arm.pivots[0], arm.pivots[1], f"{arm.name} has no pivot axis")
            if _line_distance(pts[arm.outer], pts[arm.pivots[0]], pts[arm.pivots[1]]) < COINCIDENT:
                raise CamberError(f"{where}: {arm.outer} lies on the pivot axis {arm.pivots[0]}-{arm.pivots[1]} "
                                  f"of {arm.name}")
    if kind.strut:
        coincide(kind.strut[0], kind.strut[1], "the strut has no axis")
        axis = _unit(_sub(pts[kind.strut[0]], pts[kind.strut[1]]))
        if abs(axis[0]) > 0.99:
            raise CamberError(f"{where}: the strut axis {kind.strut[1]}-{kind.strut[0]} is nearly along x")
    kp = corner.kingpin_points
    if kp:
        coincide(kp[0], kp[1], "the steering axis is undefined")
    for end in ("spring", "damper"):
        lo, up = f"{end}_lower", f"{end}_upper"
        if lo in pts:
            coincide(lo, up, f"the {end} has zero length")
            body = corner.attachments[lo]
            link = next((l for l in kind.links if l.name == body), None)
            if link is not None:
                off = _line_distance(pts[lo], pts[link.inner], pts[link.outer])
                if off > 1e-3:
                    raise CamberError(f"{where}: {lo} is {off * 1e3:.1f} mm off the axis of link {body}; a binary "
                                      f"link's spin is undetermined, attach it to the knuckle or an arm instead")


# ------------------------------------------------------------------------------------------ helpers

def _check_keys(table: Mapping, valid, label: str, kind: str) -> None:
    for key in table:
        if key not in valid:
            raise one_of(kind, key, valid, context=label, sort=False)


def _table(data: Mapping, key: str, label: str, required: bool = False) -> dict:
    value = data.get(key)
    if value is None:
        if required:
            raise CamberError(f"{label}: [{key}] table is required")
        return {}
    if not isinstance(value, dict):
        raise CamberError(f"{label}: [{key}] must be a table")
    return value






def _point(value: Any, scale: float, where: str, planar: bool, x: float = 0.0) -> Vec:
    n = 2 if planar else 3
    shape = "[y, z]" if planar else "[x, y, z]"
    if not isinstance(value, list) or len(value) != n:
        raise CamberError(f"{where} must be a point {shape}, got {value!r}")
    coords = [_number(v, where) * scale for v in value]
    return (x, coords[0], coords[1]) if planar else (coords[0], coords[1], coords[2])


def _sub(a: Vec, b: Vec) -> Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _dist(a: Vec, b: Vec) -> float:
    return math.dist(a, b)


def _unit(v: Vec) -> Vec:
    n = math.hypot(*v)
    return (v[0] / n, v[1] / n, v[2] / n)


def _line_distance(p: Vec, a: Vec, b: Vec) -> float:
    """Distance of point p from the line through a and b."""
    d, r = _sub(b, a), _sub(p, a)
    c = (d[1] * r[2] - d[2] * r[1], d[2] * r[0] - d[0] * r[2], d[0] * r[1] - d[1] * r[0])
    return math.hypot(*c) / math.hypot(*d)
