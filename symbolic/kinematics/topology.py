"""Suspension types: which hardpoints a suspension has, which body each belongs to, how they are joined.

A *topology* is the part of a suspension that does not depend on numbers: the names of its
hardpoints, the rigid body each one is fixed in (``body``, ``knuckle`` or a control arm), the
binary links (two ball joints, constant length) and other joints that close the kinematic loops,
and the points that define the steering (kingpin) axis.  :mod:`.geometry` reads the numbers for a
topology from a TOML file; :mod:`.closure` turns topology plus numbers into constraint equations.

Every topology leaves the knuckle (upright, wheel carrier) with exactly **one** degree of freedom
relative to the body for a fixed rack position, the wheel travel:

=====================  =========================================================  ===============
type                   loop-closure constraints on the 6-DOF knuckle              steering axis
=====================  =========================================================  ===============
``double_wishbone``    upper and lower A-arm (2 links each), tie rod: 5           ball joints
``macpherson``         lower A-arm (2 links), tie rod, strut slides in top mount  lower ball joint
                       (point on strut axis: 2): 5                                to top mount
``multilink``          five binary links (upper front/rear, lower front/rear,     virtual: the two
                       toe link): 5                                               link pairs
``double_wishbone_2d`` Maalej's planar SLA (§3.3.1): knuckle has 3 planar DOF      ball joints
                       (y, z, rotation about x), two links: 2                     (front view)
=====================  =========================================================  ===============

The sixth (planar: third) equation is chosen by the analysis: the wheel-centre height relative to
the body (rig analyses: parallel/opposite travel, steer) or the contact point on the ground (body
motion, suspension derivatives).

A double wishbone is a five-link suspension whose upper links share one outer point and whose
lower links share another; the same closure code serves both.
"""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Link", "Arm", "SuspensionType", "SUSPENSION_TYPES", "OPTIONAL_POINTS"]

#: Optional spring and damper attachment points (any type).
OPTIONAL_POINTS = ("spring_lower", "spring_upper", "damper_lower", "damper_upper")


@dataclass(frozen=True)
class Link:
    """A rigid binary link: a ball joint on the body (``inner``) and one on the knuckle (``outer``)."""

    name: str
    inner: str
    outer: str


@dataclass(frozen=True)
class Arm:
    """A control arm pivoting about the axis through two body points, carrying ``outer``.

    The arm's rotation about its pivot axis follows from where its outer ball joint is, so a point
    fixed in the arm (a spring seat) has a definite position.  In 2-D ``pivots`` has one point and
    the pivot axis is the x axis through it.
    """

    name: str
    pivots: tuple[str, ...]
    outer: str


@dataclass(frozen=True)
class SuspensionType:
    """Names and joints of one kind of suspension (see the module table).

    Attributes
    ----------
    name : str
        The ``type`` key in a geometry file.
    description : str
        One line for listings.
    body_points, knuckle_points : tuple of str
        Required hardpoints fixed in the body and in the knuckle.
    links : tuple of Link
        Binary links (distance constraints).
    arms : tuple of Arm
        Control arms a spring or damper may be seated on.
    strut : tuple of str or None
        ``(top_mount, strut_point)``: a body point that must stay on the knuckle-fixed line
        through ``strut_point`` along the design strut axis (MacPherson).
    kingpin : tuple of str or None
        ``(lower, upper)`` points of the steering axis; ``None`` for a virtual axis (multilink:
        each pair of links in :attr:`virtual_kingpin` defines a virtual ball joint at the closest
        approach of the two link lines).
    virtual_kingpin : tuple
        ``((lower link, lower link), (upper link, upper link))`` for a virtual steering axis.
    steer_link : str or None
        The link whose inner point rides on the steering rack (tie rod, toe link).
    default_attachments : dict
        Which body each optional spring/damper point is fixed in when the file does not say.
    planar : bool
        True for the 2-D type: points are ``[y, z]``.
    """

    name: str
    description: str
    body_points: tuple[str, ...]
    knuckle_points: tuple[str, ...]
    links: tuple[Link, ...]
    arms: tuple[Arm, ...] = ()
    strut: tuple[str, str] | None = None
    kingpin: tuple[str, str] | None = None
    virtual_kingpin: tuple[tuple[str, str], tuple[str, str]] | None = None
    steer_link: str | None = None
    default_attachments: dict[str, str] = field(default_factory=dict)
    planar: bool = False

    @property
    def required_points(self) -> tuple[str, ...]:
        """Every hardpoint the type needs, body points first."""
        return self.body_points + self.knuckle_points

    @property
    def bodies(self) -> tuple[str, ...]:
        """Names a spring or damper end may be attached to."""
        return ("body", "knuckle") + tuple(a.name for a in self.arms) + tuple(l.name for l in self.links)


_DW_LINKS = (
    Link("upper_front", "upper_front", "upper_outer"),
    Link("upper_rear", "upper_rear", "upper_outer"),
    Link("lower_front", "lower_front", "lower_outer"),
    Link("lower_rear", "lower_rear", "lower_outer"),
    Link("tie_rod", "tie_rod_inner", "tie_rod_outer"),
)

_LOWER_ARM = Arm("lower_arm", ("lower_front", "lower_rear"), "lower_outer")


def _seated(lower: str) -> dict[str, str]:
    """Spring and damper with their lower ends in ``lower`` and their upper ends on the body."""
    return {"spring_lower": lower, "spring_upper": "body", "damper_lower": lower, "damper_upper": "body"}


_ML_LINKS = tuple(Link(n, f"{n}_inner", f"{n}_outer")
                  for n in ("upper_front", "upper_rear", "lower_front", "lower_rear", "toe_link"))

SUSPENSION_TYPES: dict[str, SuspensionType] = {
    "double_wishbone": SuspensionType(
        name="double_wishbone",
        description="double wishbone / short-long arm: two A-arms and a tie rod (3-D)",
        body_points=("upper_front", "upper_rear", "lower_front", "lower_rear", "tie_rod_inner"),
        knuckle_points=("upper_outer", "lower_outer", "tie_rod_outer", "wheel_centre"),
        links=_DW_LINKS,
        arms=(Arm("upper_arm", ("upper_front", "upper_rear"), "upper_outer"), _LOWER_ARM),
        kingpin=("lower_outer", "upper_outer"),
        steer_link="tie_rod",
        default_attachments=_seated("lower_arm"),
    ),
    "macpherson": SuspensionType(
        name="macpherson",
        description="MacPherson strut: lower A-arm, tie rod, strut sliding in a body top mount",
        body_points=("lower_front", "lower_rear", "tie_rod_inner", "strut_top"),
        knuckle_points=("lower_outer", "tie_rod_outer", "strut_lower", "wheel_centre"),
        links=(_DW_LINKS[2], _DW_LINKS[3], _DW_LINKS[4]),
        arms=(_LOWER_ARM,),
        strut=("strut_top", "strut_lower"),
        kingpin=("lower_outer", "strut_top"),
        steer_link="tie_rod",
        default_attachments=_seated("knuckle"),
    ),
    "multilink": SuspensionType(
        name="multilink",
        description="five-link: upper front/rear, lower front/rear and toe link, all binary (3-D)",
        body_points=tuple(l.inner for l in _ML_LINKS),
        knuckle_points=tuple(l.outer for l in _ML_LINKS) + ("wheel_centre",),
        links=_ML_LINKS,
        virtual_kingpin=(("lower_front", "lower_rear"), ("upper_front", "upper_rear")),
        steer_link="toe_link",
        default_attachments=_seated("knuckle"),
    ),
    "double_wishbone_2d": SuspensionType(
        name="double_wishbone_2d",
        description="planar short-long arm in the front view (Maalej §3.3.1), points [y, z]",
        body_points=("upper_inner", "lower_inner"),
        knuckle_points=("upper_outer", "lower_outer", "wheel_centre"),
        links=(Link("upper", "upper_inner", "upper_outer"), Link("lower", "lower_inner", "lower_outer")),
        arms=(Arm("upper_arm", ("upper_inner",), "upper_outer"),
              Arm("lower_arm", ("lower_inner",), "lower_outer")),
        kingpin=("lower_outer", "upper_outer"),
        default_attachments=_seated("lower_arm"),
        planar=True,
    ),
}
