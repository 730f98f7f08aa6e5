"""The seed 004 push-rod double-wishbone front suspension as data, and its closed-loop model.

Mejía, Valero and Mata (2014), *Ingeniería y Competitividad* 16(1), §2 and Table 1 (project digest
``seed003_drift_seed004_identification.md`` PART 2, §2.2-2.5) model a race car's front suspension as
22 moving bodies and the fixed chassis (body 0): double wishbones, uprights, wheels, tie rods jointed
to the chassis (steering locked), push rods from the lower arms to bell cranks that turn on torsion
bars, struts (linear dampers) from the bell cranks to the chassis, and an anti-roll mechanism (bar 22
turning on the chassis, coupler 11 turning on 22, coupler bars 10 and 12 from the bell cranks).
Joints: 10 revolute, 12 spherical, 8 universal, 2 translational; Grübler count
22 x 6 - (10 x 5 + 12 x 3 + 8 x 4 + 2 x 5) = 132 - 128 = 4 DOF (vertical motion and wheel spin per
side).

The paper gives **no hardpoints, masses or inertias**. The bundled file
``camber/data/suspensions/pushrod_front.toml`` is an ILLUSTRATIVE formula-style geometry designed for
camber (see the README beside it); its topology is Table 1's, with one decision: the left push rod is
jointed to the **lower** arm (pair 1-6), where the paper prints 2-6 (see the file).

Conventions
-----------
* Axes: ISO 8855 vehicle axes fixed in the chassis, x forward, y to the **left**, z up; origin on the
  ground below the centre of the front axle.  SI units in every result (the file's lengths are in its
  ``[geometry] length_unit``; masses in kg, inertias in kg*m^2 unless given as ``{value, unit}``).
* The file gives the left side (y > 0) and the centre line; the right side is its mirror image
  (y -> -y), built by the loader: points and directions (x, y, z) -> (x, -y, z), inertia tensors
  M I M with M = diag(1, -1, 1) (products I_xy and I_yz change sign).
* Every body frame is parallel to the vehicle axes at assembly (orientation = identity, Euler
  parameters [1, 0, 0, 0]); its origin is a hardpoint (non-centroidal frames, as in the paper, §2.3).
* Inertia tensors are tensor entries: I_xy = -sum(m x y), the convention of
  :func:`camber.symbolic.mechanics.inertia`.
* Per-body inertial parameters about the frame origin, in body axes (digest §2.5):
  phi_i = [m, m u_x, m u_y, m u_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz], with u the centre of mass in
  body axes and I_O = I_C + m (u.u 1 - u u^T) (parallel-axis theorem).
* Joints are given in the global frame at assembly.  A universal joint's ``axis_a`` is fixed in its
  first body and ``axis_b`` in its second, perpendicular to each other; a joint pair ``[a, b]`` keeps
  Table 1's order.  Force elements: torsion bars act at the bell-crank revolutes (7-0, 13-0) as
  torques -k_t (phi - phi_0) about the joint axis; the anti-roll bar's stiffness acts at revolute 11-22
  the same way; dampers act along the strut translational joints (8-9, 20-21) as -c d', with d the
  strut extension (digest §2.4, elastic and dissipative terms).  phi_0 and the damper's free length
  are the design (assembly) values.

Two entry points: :func:`read_pushrod` reads and checks the file (NumPy only), and
:func:`load_pushrod` also builds the :class:`~camber.symbolic.mechanics.constraints.ClosedLoopSystem`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..errors import CamberError, one_of
from ..reading import read_toml, toml_number as _number, toml_quantity as _quantity
from ..units import dimension, to_si

__all__ = ["PushrodBody", "PushrodJoint", "ForceElement", "PushrodData", "PushrodSuspension",
           "read_pushrod", "load_pushrod", "pushrod_from_dict", "inertial_parameters", "JOINT_TYPES",
           "PHI_NAMES", "FORCE_TYPES", "BUNDLED_PUSHROD"]

#: Bundled geometry: ``camber/data/suspensions/pushrod_front.toml``.
BUNDLED_PUSHROD = "pushrod_front.toml"

#: Joint types and the number of relative degrees of freedom each removes.
JOINT_TYPES = {"revolute": 5, "spherical": 3, "universal": 4, "translational": 5}

#: Force-element types and the joint type each acts at.
FORCE_TYPES = {"torsion_bar": "revolute", "anti_roll_bar": "revolute", "damper": "translational"}

#: Names of the ten inertial parameters of a body about its frame origin (digest §2.5).
PHI_NAMES = ("m", "mux", "muy", "muz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz")

#: Tolerance (on unit vectors) for "perpendicular" universal-joint axes.
_PERPENDICULAR = 1e-9

_MIRROR = np.diag([1.0, -1.0, 1.0])
_TOP = ("geometry", "hardpoints", "body", "joint", "force")
_GEOMETRY_KEYS = ("name", "source", "length_unit", "topology")
_BODY_KEYS = ("number", "name", "origin", "mass", "com", "inertia", "mirror")
_INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")
_JOINT_KEYS = ("type", "bodies", "point", "axis", "axis_a", "axis_b", "mirror", "note")
_FORCE_KEYS = ("type", "name", "joint", "rate", "mirror")
_FORCE_UNITS = {"torsion_bar": "N*m/rad", "anti_roll_bar": "N*m/rad", "damper": "N*s/m"}


# --------------------------------------------------------------------------------------- data


@dataclass(frozen=True)
class PushrodBody:
    """One moving body at the design (assembly) position, SI, ISO 8855 vehicle axes.

    Attributes
    ----------
    number : int
        Table 1 number (1-22).
    name : str
        Table 1 name, e.g. ``"left lower control arm"``.
    key : str
        Identifier used for the model's body (``"b1"`` ... ``"b22"``, the paper's indices).
    origin : numpy.ndarray
        Body-frame origin [m], global (vehicle) axes at assembly.
    mass : float
        Mass [kg].
    com : numpy.ndarray
        Centre of mass [m], global axes at assembly.
    inertia_com : numpy.ndarray
        3x3 inertia tensor about the centre of mass [kg*m^2], body axes (= vehicle axes at assembly),
        tensor entries (I_xy = -sum(m x y)).
    mirror_of : int or None
        The left body this right body was mirrored from (None for bodies given in the file).
    """

    number: int
    name: str
    key: str
    origin: np.ndarray
    mass: float
    com: np.ndarray
    inertia_com: np.ndarray
    mirror_of: int | None = None

    @property
    def phi(self) -> np.ndarray:
        """Inertial parameters about the frame origin, body axes: see :func:`inertial_parameters`."""
        return inertial_parameters(self.mass, self.com - self.origin, self.inertia_com)


@dataclass(frozen=True)
class PushrodJoint:
    """One joint at assembly, in the global frame.

    Attributes
    ----------
    kind : {"revolute", "spherical", "universal", "translational"}
    a, b : int
        The two bodies, in Table 1's order (0 = chassis).
    point : numpy.ndarray
        Joint point [m], global axes.
    axes : tuple of numpy.ndarray
        Unit vectors, global axes: () for a spherical joint, (axis,) for a revolute (rotation axis) or
        translational (sliding axis) joint, (axis_a, axis_b) for a universal joint (axis_a fixed in
        body ``a``, axis_b in body ``b``, perpendicular).
    point_name : str
        The hardpoint the point came from (``""`` when given as coordinates).
    mirror_of : tuple of int or None
        The left joint's pair this right joint was mirrored from.
    """

    kind: str
    a: int
    b: int
    point: np.ndarray
    axes: tuple[np.ndarray, ...]
    point_name: str = ""
    mirror_of: tuple[int, int] | None = None

    @property
    def pair(self) -> tuple[int, int]:
        """``(a, b)`` as in Table 1."""
        return (self.a, self.b)

    @property
    def removed(self) -> int:
        """Relative degrees of freedom removed (5, 3, 4 or 5)."""
        return JOINT_TYPES[self.kind]


@dataclass(frozen=True)
class ForceElement:
    """A torsion bar, anti-roll bar or damper acting at a joint.

    Attributes
    ----------
    kind : {"torsion_bar", "anti_roll_bar", "damper"}
    name : str
        Parameter name: ``k_<element>`` for a bar (``"k_t_L"``, ``"k_arb"``), ``c_<element>`` for a
        damper (``"c_strut_L"``).
    joint : tuple of int
        The joint's body pair ``(a, b)`` it acts at.
    rate : float
        Torsional stiffness [N*m/rad] (torque -rate (phi - phi_0) about the revolute axis, phi the
        rotation of ``a`` relative to ``b`` about the axis) or damping rate [N*s/m] (force
        -rate d' along the translational axis, d the extension of the strut).
    unit : str
        ``"N*m/rad"`` or ``"N*s/m"``.
    """

    kind: str
    name: str
    joint: tuple[int, int]
    rate: float
    unit: str

    @property
    def element(self) -> str:
        """The element's name without the ``k_`` / ``c_`` prefix (``"t_L"``, ``"arb"``, ``"strut_L"``):
        the regressor names its constants ``k_<element>`` and ``c_<element>``."""
        return self.name[2:]


@dataclass(frozen=True)
class PushrodData:
    """The push-rod suspension read from its file: bodies, joints, force elements, in SI.

    Attributes
    ----------
    name, source, topology : str
        From ``[geometry]``.
    path : Path or None
        The file read (None when built from a dict).
    hardpoints : dict of str to numpy.ndarray
        Named points [m]; right-side mirrors are added as ``"<name>_right"``.
    bodies : tuple of PushrodBody
        Ordered by number (1 ... 22).
    joints : tuple of PushrodJoint
        File order, each mirrored joint right after its left original.
    forces : tuple of ForceElement
    """

    name: str
    source: str
    topology: str
    path: Path | None
    hardpoints: dict[str, np.ndarray]
    bodies: tuple[PushrodBody, ...]
    joints: tuple[PushrodJoint, ...]
    forces: tuple[ForceElement, ...]

    # -- lookups ----------------------------------------------------------------------------------
    def body(self, number: int) -> PushrodBody:
        """The body with Table 1 number ``number``."""
        for b in self.bodies:
            if b.number == number:
                return b
        raise one_of("body", str(number), [str(b.number) for b in self.bodies], context=self.name, sort=False)

    def joint(self, a: int, b: int) -> PushrodJoint:
        """The joint between bodies ``a`` and ``b`` (either order)."""
        for j in self.joints:
            if {j.a, j.b} == {a, b}:
                return j
        raise CamberError(f"{self.name}: no joint between bodies {a} and {b}")

    @property
    def wheels(self) -> dict[str, int]:
        """Wheel bodies by wheel label: ``{"FL": 4, "FR": 16}``."""
        return {"FL": 4, "FR": 16}

    @property
    def phi(self) -> np.ndarray:
        """(22, 10) inertial parameters about the body-frame origins, rows by body number, columns
        :data:`PHI_NAMES` [kg, kg*m, kg*m^2]."""
        return np.array([b.phi for b in self.bodies])

    @property
    def constants(self) -> dict[str, float]:
        """Spring and damper constants by parameter name [N*m/rad, N*s/m]."""
        return {f.name: f.rate for f in self.forces}

    @property
    def coordinate_count(self) -> int:
        """Coordinates of the Euler-parameter model: 7 per body (154)."""
        return 7 * len(self.bodies)

    @property
    def gruebler_dof(self) -> int:
        """6 per body minus what the joints remove (132 - 128 = 4 for Table 1)."""
        return 6 * len(self.bodies) - sum(j.removed for j in self.joints)

    # -- velocity-level check, independent of any coordinates ------------------------------------
    def twist_jacobian(self) -> np.ndarray:
        """Joint constraints on the body twists at assembly, shape (sum of removed DOF, 6 x bodies).

        Column block i is body i's twist [v_O, omega] (origin velocity and angular velocity, global
        axes, m/s and rad/s).  For a joint between a and b at point p, with
        v_p = v_O - (p - o) x omega for each body:

        * spherical: v_p,a - v_p,b = 0 (3 rows);
        * revolute about e: spherical rows and t_k . (omega_a - omega_b) = 0, t_1, t_2 perpendicular
          to e (5 rows);
        * universal with axes e_a, e_b: spherical rows and (e_a x e_b) . (omega_a - omega_b) = 0
          (4 rows);
        * translational along e: omega_a - omega_b = 0 and t_k . (v_p,a - v_p,b) = 0 (5 rows).

        Its null space is the mechanism's instantaneous mobility, so ``6 x 22 - rank`` is the number
        of degrees of freedom whatever coordinates a model uses.
        """
        index = {b.number: i for i, b in enumerate(self.bodies)}
        origin = {b.number: b.origin for b in self.bodies}
        rows: list[np.ndarray] = []
        n = 6 * len(self.bodies)

        def block(body: int, lin: np.ndarray, ang: np.ndarray, sign: float) -> np.ndarray:
            row = np.zeros((lin.shape[0], n))
            if body != 0:
                c = 6 * index[body]
                row[:, c:c + 3] = sign * lin
                row[:, c + 3:c + 6] = sign * ang
            return row

        for j in self.joints:
            def point_rows(directions: np.ndarray) -> np.ndarray:
                out = np.zeros((directions.shape[0], n))
                for body, sign in ((j.a, 1.0), (j.b, -1.0)):
                    if body != 0:
                        r = j.point - origin[body]
                        out += block(body, directions, -directions @ _skew(r), sign)
                return out

            def angle_rows(directions: np.ndarray) -> np.ndarray:
                zero = np.zeros_like(directions)
                return block(j.a, zero, directions, 1.0) + block(j.b, zero, directions, -1.0)

            if j.kind in ("spherical", "revolute", "universal"):
                rows.append(point_rows(np.eye(3)))
            if j.kind == "revolute":
                rows.append(angle_rows(_perpendiculars(j.axes[0])))
            elif j.kind == "universal":
                rows.append(angle_rows(np.cross(j.axes[0], j.axes[1])[None, :]))
            elif j.kind == "translational":
                rows.append(angle_rows(np.eye(3)))
                rows.append(point_rows(_perpendiculars(j.axes[0])))
        return np.vstack(rows)

    def mobility(self) -> tuple[int, np.ndarray]:
        """Degrees of freedom from :meth:`twist_jacobian` and its singular values (descending).

        The rank counts singular values above ``1e-9 x`` the largest; the smallest counted one
        measures how far the assembly is from a singular (locked or redundant) configuration.
        """
        s = np.linalg.svd(self.twist_jacobian(), compute_uv=False)
        rank = int(np.sum(s > 1e-9 * s[0]))
        return 6 * len(self.bodies) - rank, s


@dataclass(frozen=True)
class PushrodSuspension:
    """The push-rod suspension: its data and the closed-loop multibody system built from it.

    Attributes
    ----------
    data : PushrodData
        Bodies, joints and force elements in SI (see :class:`PushrodData`).
    system : ClosedLoopSystem
        22 Euler-parameter bodies (154 coordinates) and the Table 1 joints.
    bodies : dict of int to EulerBody
        The system's bodies by Table 1 number.
    joints : tuple
        The system's joint objects, in the order of ``data.joints``.
    """

    data: PushrodData
    system: Any
    bodies: dict[int, Any] = field(default_factory=dict)
    joints: tuple = ()

    @property
    def phi(self) -> np.ndarray:
        """(22, 10) inertial parameters about the body origins (see :attr:`PushrodData.phi`)."""
        return self.data.phi

    @property
    def constants(self) -> dict[str, float]:
        """Spring and damper constants by name (see :attr:`PushrodData.constants`)."""
        return self.data.constants

    def elements(self) -> list:
        """The force elements as :mod:`camber.symbolic.mechanics.regressor` elements, in file order.

        Torsion and anti-roll bars become ``TorsionSpringDamper`` at their revolute (deflection: the
        joint's relative rotation, zero at assembly); a damper becomes a ``SpringDamper`` between the
        strut's two eyes (the points of the other joint of each strut half, on the strut axis), whose
        deflection is the strut's extension from its assembly length.  Element names are
        :attr:`ForceElement.element`, so their constants are ``k_<element>`` and ``c_<element>``.
        """
        from ..mechanics.regressor import SpringDamper, TorsionSpringDamper

        out = []
        for f in self.data.forces:
            joint = self.joints[next(i for i, j in enumerate(self.data.joints) if j.pair == f.joint)]
            if f.kind == "damper":
                eyes = []
                for n in f.joint:
                    others = [j for j in self.data.joints if n in j.pair and j.pair != f.joint]
                    if len(others) != 1:
                        raise CamberError(f"{self.data.name}: damper {f.name}: strut half {n} must have exactly "
                                          f"one other joint (its eye), has {len(others)}")
                    eyes.append(others[0].point)
                a, b = (self.bodies[n] for n in f.joint)
                out.append(SpringDamper(a, b, eyes[0], eyes[1], f.element))
            else:
                out.append(TorsionSpringDamper(joint, f.element))
        return out

    def parameter_values(self) -> dict[str, float]:
        """The design values of every identification parameter, by symbol name (SI).

        The ten inertial parameters of each body as :attr:`EulerBody.phi` names them (``m_b1``,
        ``mx_b1`` ... ``Izz_b22``; about the frame origin, body axes, tensor entries) and, per element of
        :meth:`elements`, ``k_<element>`` and ``c_<element>`` (a torsion bar has no damping and a
        damper no stiffness: those are 0).
        """
        out: dict[str, float] = {}
        for n, body in self.bodies.items():
            for symbol, value in zip(body.phi, self.data.body(n).phi):
                out[symbol.name] = float(value)
        for f in self.data.forces:
            stiff = f.kind != "damper"
            out[f"k_{f.element}"] = f.rate if stiff else 0.0
            out[f"c_{f.element}"] = 0.0 if stiff else f.rate
        return out


# --------------------------------------------------------------------------------- functions


def inertial_parameters(mass: float, com: np.ndarray, inertia_com: np.ndarray) -> np.ndarray:
    """The ten inertial parameters of a body about its frame origin, in body axes (digest §2.5).

    Parameters
    ----------
    mass : float
        Mass m [kg].
    com : array_like, shape (3,)
        Centre of mass u relative to the frame origin, in body axes [m].
    inertia_com : array_like, shape (3, 3)
        Inertia tensor about the centre of mass, body axes [kg*m^2], tensor entries
        (I_xy = -sum(m x y)).

    Returns
    -------
    numpy.ndarray, shape (10,)
        [m, m u_x, m u_y, m u_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz] [kg, kg*m, kg*m^2], the inertia
        about the origin by the parallel-axis theorem I_O = I_C + m (u.u 1 - u u^T).
    """
    u = np.asarray(com, dtype=float)
    ic = np.asarray(inertia_com, dtype=float)
    io = ic + mass * (u @ u * np.eye(3) - np.outer(u, u))
    return np.array([mass, *(mass * u), io[0, 0], io[0, 1], io[0, 2], io[1, 1], io[1, 2], io[2, 2]])


def read_pushrod(path: str | Path | None = None) -> PushrodData:
    """Read and check a push-rod suspension file (the bundled illustrative one by default).

    Parameters
    ----------
    path : str or Path, optional
        A TOML file in the format of ``camber/data/suspensions/pushrod_front.toml`` (lengths in its
        ``[geometry] length_unit``, ISO 8855 axes, left side and centre line given, right side
        mirrored).  Default: that bundled file.

    Returns
    -------
    PushrodData
        Bodies, joints and force elements in SI.

    Raises
    ------
    CamberError
        One line naming the file and key of a missing or bad entry.
    """
    if path is None:
        ref = resources.files("camber.data").joinpath("suspensions", BUNDLED_PUSHROD)
        with resources.as_file(ref) as p:
            return read_pushrod(p)
    path = Path(path)
    return pushrod_from_dict(read_toml(path, "suspension file"), name=path.stem, path=path)


def load_pushrod(path: str | Path | None = None) -> PushrodSuspension:
    """Read a push-rod suspension file and build its closed-loop multibody system.

    Parameters
    ----------
    path : str or Path, optional
        As for :func:`read_pushrod` (default: the bundled illustrative geometry).

    Returns
    -------
    PushrodSuspension
        ``.system`` is a :class:`~camber.symbolic.mechanics.constraints.ClosedLoopSystem` of 22
        :class:`EulerBody` objects named ``b1`` ... ``b22`` (frames parallel to the vehicle axes at
        assembly, origins at the body hardpoints) and the file's joints; ``.data.phi`` and
        ``.data.constants`` are the inertial parameters and the spring/damper constants.
    """
    data = read_pushrod(path)
    from ..mechanics.constraints import (GROUND, ClosedLoopSystem, EulerBody, Revolute, Spherical,
                                         Translational, Universal)

    bodies = {b.number: EulerBody(b.key, tuple(float(v) for v in b.origin)) for b in data.bodies}

    def body(n: int):
        return GROUND if n == 0 else bodies[n]

    joints = []
    for j in data.joints:
        p = tuple(float(v) for v in j.point)
        axes = [tuple(float(v) for v in e) for e in j.axes]
        if j.kind == "revolute":
            joints.append(Revolute(body(j.a), body(j.b), p, axes[0]))
        elif j.kind == "spherical":
            joints.append(Spherical(body(j.a), body(j.b), p))
        elif j.kind == "universal":
            joints.append(Universal(body(j.a), body(j.b), p, axes[0], axes[1]))
        else:
            joints.append(Translational(body(j.a), body(j.b), p, axes[0]))
    system = ClosedLoopSystem([bodies[n] for n in sorted(bodies)], joints)
    return PushrodSuspension(data=data, system=system, bodies=bodies, joints=tuple(joints))


def pushrod_from_dict(data: Mapping[str, Any], name: str = "pushrod", path: Path | None = None) -> PushrodData:
    """Build :class:`PushrodData` from a parsed TOML table (format: :func:`read_pushrod`).

    Parameters
    ----------
    data : mapping
        The parsed file.
    name : str
        Name used when ``[geometry] name`` is absent and in messages when ``path`` is None.
    path : Path, optional
        The file, for messages.

    Returns
    -------
    PushrodData
    """
    label = str(path) if path else name
    _check_keys(data, _TOP, label, "top-level table")
    meta = _table(data, "geometry", label)
    _check_keys(meta, _GEOMETRY_KEYS, label, "key in [geometry]")
    source = meta.get("source")
    if not isinstance(source, str) or not source.strip():
        raise CamberError(f"{label}: [geometry] source is required (where the numbers come from)")
    unit = meta.get("length_unit", "m")
    where = f"{label}: [geometry] length_unit"
    if not isinstance(unit, str) or dimension(unit, where=where) != "m":
        raise CamberError(f"{where} must name a length unit such as \"mm\", got {unit!r}")
    scale = to_si(1.0, unit, where=where)[0]

    # hardpoints: left side and centre line, plus their mirrors
    table = _table(data, "hardpoints", label)
    if not table:
        raise CamberError(f"{label}: [hardpoints] table is required")
    points: dict[str, np.ndarray] = {}
    for key, value in table.items():
        if key.endswith("_right"):
            raise CamberError(f"{label}: [hardpoints] {key}: names ending in '_right' are reserved for the "
                              "mirrored right side; give the left point only")
        points[key] = _point(value, scale, f"{label}: [hardpoints] {key}")
    for key in list(points):
        points[f"{key}_right"] = _MIRROR @ points[key]

    # bodies
    bodies: dict[int, PushrodBody] = {}
    mirror_map: dict[int, int] = {0: 0}
    for i, entry in enumerate(_array(data, "body", label)):
        where = f"{label}: [[body]] #{i + 1}"
        if not isinstance(entry, dict):
            raise CamberError(f"{where} must be a table")
        _check_keys(entry, _BODY_KEYS, where, "key")
        number = _integer(_require(entry, "number", where), f"{where} number")
        where = f"{label}: [[body]] number {number}"
        body = _body(entry, number, points, scale, where)
        _add_body(bodies, body, where)
        mirror_map.setdefault(number, number)
        if "mirror" in entry:
            m = entry["mirror"]
            mw = f"{where} mirror"
            if not isinstance(m, dict) or set(m) != {"number", "name"}:
                raise CamberError(f"{mw} must be {{ number = ..., name = \"...\" }}")
            mnum = _integer(m["number"], f"{mw} number")
            mname = _string(m["name"], f"{mw} name")
            right = PushrodBody(number=mnum, name=mname, key=f"b{mnum}", origin=_MIRROR @ body.origin,
                                mass=body.mass, com=_MIRROR @ body.com,
                                inertia_com=_MIRROR @ body.inertia_com @ _MIRROR, mirror_of=number)
            _add_body(bodies, right, mw)
            mirror_map[number] = mnum
            mirror_map[mnum] = number
    numbers = sorted(bodies)
    if numbers != list(range(1, len(numbers) + 1)):
        raise CamberError(f"{label}: body numbers must run 1 ... {len(numbers)} without gaps, got {numbers}")

    # joints
    joints: list[PushrodJoint] = []
    seen: dict[frozenset, str] = {}
    for i, entry in enumerate(_array(data, "joint", label)):
        where = f"{label}: [[joint]] #{i + 1}"
        if not isinstance(entry, dict):
            raise CamberError(f"{where} must be a table")
        _check_keys(entry, _JOINT_KEYS, where, "key")
        a, b = _pair(_require(entry, "bodies", where), f"{where} bodies", bodies)
        where = f"{label}: [[joint]] {a}-{b}"
        joint = _joint(entry, a, b, points, scale, where)
        for new in [joint] + ([_mirror_joint(joint, entry["mirror"], mirror_map, bodies, where)]
                              if "mirror" in entry else []):
            key = frozenset(new.pair)
            if key in seen:
                raise CamberError(f"{where}: a second joint between bodies {new.a} and {new.b} "
                                  f"(first: {seen[key]})")
            seen[key] = where
            joints.append(new)
    used = {n for j in joints for n in j.pair} - {0}
    loose = [n for n in numbers if n not in used]
    if loose:
        raise CamberError(f"{label}: bodies {loose} are in no joint")

    # force elements
    forces: list[ForceElement] = []
    names: set[str] = set()
    entries = data.get("force", [])
    if not isinstance(entries, list):
        raise CamberError(f"{label}: force must be an array of tables [[force]]")
    for i, entry in enumerate(entries):
        where = f"{label}: [[force]] #{i + 1}"
        if not isinstance(entry, dict):
            raise CamberError(f"{where} must be a table")
        _check_keys(entry, _FORCE_KEYS, where, "key")
        kind = _require(entry, "type", where)
        if kind not in FORCE_TYPES:
            raise one_of("force type", str(kind), FORCE_TYPES, context=where, sort=False)
        fname = _force_name(_require(entry, "name", where), kind, f"{where} name")
        where = f"{label}: [[force]] {fname}"
        pair = _pair(_require(entry, "joint", where), f"{where} joint", bodies)
        si = _FORCE_UNITS[kind]
        rate = _quantity(_require(entry, "rate", where), si, f"{where} rate")
        if rate < 0:
            raise CamberError(f"{where} rate must be >= 0, got {rate:g} {si}")
        items = [(fname, pair)]
        if "mirror" in entry:
            m = entry["mirror"]
            mw = f"{where} mirror"
            if not isinstance(m, dict) or set(m) != {"name", "joint"}:
                raise CamberError(f"{mw} must be {{ name = \"...\", joint = [a, b] }}")
            mpair = _pair(m["joint"], f"{mw} joint", bodies)
            if {mirror_map[pair[0]], mirror_map[pair[1]]} != set(mpair):
                raise CamberError(f"{mw} joint {list(mpair)} is not the mirror of {list(pair)}")
            items.append((_force_name(m["name"], kind, f"{mw} name"), mpair))
        for n, p in items:
            if n in names:
                raise CamberError(f"{where}: parameter name '{n}' used twice")
            names.add(n)
            j = next((j for j in joints if set(j.pair) == set(p)), None)
            if j is None:
                raise CamberError(f"{where}: no joint between bodies {p[0]} and {p[1]}")
            if j.kind != FORCE_TYPES[kind]:
                raise CamberError(f"{where}: a {kind} acts at a {FORCE_TYPES[kind]} joint; "
                                  f"{p[0]}-{p[1]} is {j.kind}")
            forces.append(ForceElement(kind=kind, name=n, joint=j.pair, rate=rate, unit=si))

    return PushrodData(name=str(meta.get("name", name)), source=source.strip(),
                       topology=str(meta.get("topology", "")), path=path, hardpoints=points,
                       bodies=tuple(bodies[n] for n in numbers), joints=tuple(joints), forces=tuple(forces))


# ------------------------------------------------------------------------------------ helpers


def _body(entry: Mapping, number: int, points: Mapping[str, np.ndarray], scale: float, where: str) -> PushrodBody:
    name = _string(_require(entry, "name", where), f"{where} name")
    origin = _where_point(_require(entry, "origin", where), points, scale, f"{where} origin")
    mass = _quantity(_require(entry, "mass", where), "kg", f"{where} mass")
    if mass <= 0:
        raise CamberError(f"{where} mass must be > 0, got {mass:g} kg")
    com = _point(_require(entry, "com", where), scale, f"{where} com")
    table = _require(entry, "inertia", where)
    iw = f"{where} inertia"
    if not isinstance(table, dict):
        raise CamberError(f"{iw} must be a table {{ xx, yy, zz, xy, xz, yz }} [kg*m^2]")
    _check_keys(table, _INERTIA_KEYS, iw, "component")
    missing = [k for k in _INERTIA_KEYS if k not in table]
    if missing:
        raise CamberError(f"{iw} missing components: {', '.join(missing)}")
    c = {k: _quantity(table[k], "kg*m^2", f"{iw} {k}") for k in _INERTIA_KEYS}
    inertia = np.array([[c["xx"], c["xy"], c["xz"]], [c["xy"], c["yy"], c["yz"]], [c["xz"], c["yz"], c["zz"]]])
    principal = np.linalg.eigvalsh(inertia)
    if principal[0] <= 0 or 2 * principal.max() > principal.sum() * (1 + 1e-12):
        moments = ", ".join(f"{v:.4g}" for v in principal)
        raise CamberError(f"{iw} is not a physical inertia (principal moments {moments}"
                          f" kg*m^2 must be positive and satisfy the triangle inequality)")
    return PushrodBody(number=number, name=name, key=f"b{number}", origin=origin, mass=mass, com=com,
                       inertia_com=inertia)


def _force_name(value: Any, kind: str, where: str) -> str:
    """A force element's parameter name: ``k_<element>`` (bars) or ``c_<element>`` (dampers)."""
    name = _string(value, where)
    prefix = "c_" if kind == "damper" else "k_"
    if not name.startswith(prefix) or not name[2:].isidentifier():
        raise CamberError(f"{where} must be '{prefix}<element>' (letters, digits, underscores), got {name!r}")
    return name


def _add_body(bodies: dict[int, PushrodBody], body: PushrodBody, where: str) -> None:
    if body.number < 1:
        raise CamberError(f"{where}: body number must be >= 1 (0 is the chassis), got {body.number}")
    if body.number in bodies:
        raise CamberError(f"{where}: body number {body.number} given twice")
    bodies[body.number] = body


def _joint(entry: Mapping, a: int, b: int, points: Mapping[str, np.ndarray], scale: float, where: str) -> PushrodJoint:
    kind = _require(entry, "type", where)
    if kind not in JOINT_TYPES:
        raise one_of("joint type", str(kind), JOINT_TYPES, context=where, sort=False)
    raw = _require(entry, "point", where)
    point = _where_point(raw, points, scale, f"{where} point")
    needs = {"revolute": ("axis",), "translational": ("axis",), "universal": ("axis_a", "axis_b"),
             "spherical": ()}[kind]
    for key in ("axis", "axis_a", "axis_b"):
        if key in entry and key not in needs:
            raise CamberError(f"{where}: a {kind} joint takes no '{key}'")
    axes = tuple(_direction(_require(entry, key, where), points, f"{where} {key}") for key in needs)
    if kind == "universal" and abs(float(axes[0] @ axes[1])) > _PERPENDICULAR:
        raise CamberError(f"{where}: axis_a and axis_b must be perpendicular (cosine {float(axes[0] @ axes[1]):.3g})")
    return PushrodJoint(kind=kind, a=a, b=b, point=point, axes=axes,
                        point_name=raw if isinstance(raw, str) else "")


def _mirror_joint(joint: PushrodJoint, value: Any, mirror_map: Mapping[int, int], bodies, where: str) -> PushrodJoint:
    """The right-side image of a left joint: points and axes y -> -y, bodies by their mirrors; the
    pair order is the one given (Table 1's), universal axes swapped with it."""
    ma, mb = _pair(value, f"{where} mirror", bodies)
    ia, ib = mirror_map.get(joint.a), mirror_map.get(joint.b)
    axes = tuple(_MIRROR @ e for e in joint.axes)
    if (ma, mb) == (ia, ib):
        pass
    elif (ma, mb) == (ib, ia):
        axes = axes[::-1] if joint.kind == "universal" else axes
    else:
        raise CamberError(f"{where} mirror [{ma}, {mb}] is not the mirror of [{joint.a}, {joint.b}] "
                          f"(the bodies' mirrors are {ia} and {ib})")
    name = f"{joint.point_name}_right" if joint.point_name else ""
    return PushrodJoint(kind=joint.kind, a=ma, b=mb, point=_MIRROR @ joint.point, axes=axes,
                        point_name=name, mirror_of=joint.pair)


def _pair(value: Any, where: str, bodies: Mapping[int, PushrodBody]) -> tuple[int, int]:
    if not isinstance(value, list) or len(value) != 2:
        raise CamberError(f"{where} must be a pair of body numbers [a, b], got {value!r}")
    a, b = (_integer(v, where) for v in value)
    for n in (a, b):
        if n != 0 and n not in bodies:
            raise CamberError(f"{where}: no body {n} (0 is the chassis; bodies: 1 ... {max(bodies)})")
    if a == b:
        raise CamberError(f"{where}: a joint needs two different bodies, got [{a}, {b}]")
    return a, b


def _where_point(value: Any, points: Mapping[str, np.ndarray], scale: float, where: str) -> np.ndarray:
    """A hardpoint name or coordinates [x, y, z] in the length unit."""
    if isinstance(value, str):
        if value not in points:
            raise one_of("hardpoint", value, [k for k in points if not k.endswith("_right")], context=where)
        return points[value].copy()
    return _point(value, scale, where)


def _direction(value: Any, points: Mapping[str, np.ndarray], where: str) -> np.ndarray:
    """A unit vector from [x, y, z] (any scale) or from two hardpoint names ["from", "to"]."""
    if isinstance(value, list) and len(value) == 2 and all(isinstance(v, str) for v in value):
        p, q = (_where_point(v, points, 1.0, where) for v in value)
        d = q - p
    elif isinstance(value, list) and len(value) == 3:
        d = np.array([_number(v, where) for v in value])
    else:
        raise CamberError(f"{where} must be a direction [x, y, z] or two hardpoint names [\"from\", \"to\"], "
                          f"got {value!r}")
    norm = float(np.linalg.norm(d))
    if norm < 1e-12:
        raise CamberError(f"{where} is a zero vector")
    return d / norm


def _perpendiculars(e: np.ndarray) -> np.ndarray:
    """Two unit vectors perpendicular to the unit vector e and to each other (rows)."""
    helper = np.eye(3)[int(np.argmin(np.abs(e)))]
    t1 = np.cross(e, helper)
    t1 /= np.linalg.norm(t1)
    return np.array([t1, np.cross(e, t1)])


def _skew(r: np.ndarray) -> np.ndarray:
    """[r]x: the matrix with [r]x w = r x w."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def _check_keys(table: Mapping, valid, label: str, kind: str) -> None:
    for key in table:
        if key not in valid:
            raise one_of(kind, key, valid, context=label, sort=False)


def _table(data: Mapping, key: str, label: str) -> dict:
    value = data.get(key)
    if value is None:
        raise CamberError(f"{label}: [{key}] table is required")
    if not isinstance(value, dict):
        raise CamberError(f"{label}: [{key}] must be a table")
    return value


def _array(data: Mapping, key: str, label: str) -> list:
    value = data.get(key)
    if not value:
        raise CamberError(f"{label}: [[{key}]] entries are required")
    if not isinstance(value, list):
        raise CamberError(f"{label}: {key} must be an array of tables [[{key}]]")
    return value


def _require(table: Mapping, key: str, where: str) -> Any:
    if key not in table:
        raise CamberError(f"{where}: missing '{key}'")
    return table[key]


def _string(value: Any, where: str) -> str:
    if not isinstance(value, str) or not value.strip():
        raise CamberError(f"{where} must be a non-empty string, got {value!r}")
    return value.strip()


def _integer(value: Any, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise CamberError(f"{where} must be an integer, got {value!r}")
    return int(value)






def _point(value: Any, scale: float, where: str) -> np.ndarray:
    if not isinstance(value, list) or len(value) != 3:
        raise CamberError(f"{where} must be a point [x, y, z], got {value!r}")
    return np.array([_number(v, where) * scale for v in value])
