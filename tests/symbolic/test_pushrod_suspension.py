"""Seed 004 push-rod front suspension: the bundled illustrative geometry and its closed-loop model.

Checks the file against Table 1 (digest PART 2 §2.2; fact 4.1-4.3 of §3.2), the parallel-axis
conversion against a hand computation and a point-mass cloud, the assembly (points shared, axes
consistent, mirror symmetry), the mobility twice (a NumPy twist Jacobian here and the
Euler-parameter constraint Jacobian of ``camber.symbolic.mechanics.constraints``, which must agree),
the kinematic ratios quoted in the file (velocity level against position-level finite differences)
and one-line errors for bad files.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import sympy

from camber.symbolic.errors import CamberError
from camber.symbolic.vehicles.pushrod_suspension import (PHI_NAMES, inertial_parameters, load_pushrod,
                                                         read_pushrod)

BUNDLED = Path(__file__).resolve().parents[2] / "camber" / "data" / "suspensions" / "pushrod_front.toml"

# Table 1 of seed 004, verbatim (digest §2.2), with the one decision of the file: 2-6 -> 1-6.
TABLE1_BODIES = {
    1: "left lower control arm", 2: "left upper control arm", 3: "left upright", 4: "left wheel",
    5: "left tie rod", 6: "left push rod", 7: "left bell crank", 8: "left upper strut",
    9: "left lower strut", 10: "left coupler bar", 11: "antiroll coupler", 12: "right coupler bar",
    13: "right bell crank", 14: "right push rod", 15: "right tie rod", 16: "right wheel",
    17: "right upright", 18: "right upper control arm", 19: "right lower control arm",
    20: "right upper strut", 21: "right lower strut", 22: "antiroll bar"}
TABLE1_JOINTS = {
    "revolute": ["0-1", "0-2", "3-4", "7-0", "11-22", "22-0", "13-0", "0-18", "0-19", "16-17"],
    "spherical": ["1-3", "2-3", "3-5", "1-6", "7-8", "10-11", "11-12", "21-13", "14-19", "15-17",
                  "17-18", "17-19"],
    "universal": ["6-7", "9-0", "5-0", "7-10", "12-13", "15-0", "20-0", "13-14"],
    "translational": ["8-9", "20-21"]}
M = np.diag([1.0, -1.0, 1.0])


@pytest.fixture(scope="module")
def data():
    return read_pushrod()


@pytest.fixture(scope="module")
def model():
    return load_pushrod()


def _null_twists(data) -> np.ndarray:
    """Orthonormal basis (132, dof) of the twist Jacobian's null space."""
    _, s, vt = np.linalg.svd(data.twist_jacobian())
    return vt[int(np.sum(s > 1e-9 * s[0])):].T


def _twist(data, wheel_z: tuple[float, float]) -> np.ndarray:
    """The mechanism's twist (132,) for wheel-centre vertical speeds (z4, z16) [m/s], no wheel spin."""
    N = _null_twists(data)
    idx = {b.number: i for i, b in enumerate(data.bodies)}

    def lin(n):
        return N[6 * idx[n]:6 * idx[n] + 3]

    def ang(n):
        return N[6 * idx[n] + 3:6 * idx[n] + 6]

    e_l, e_r = data.joint(3, 4).axes[0], data.joint(16, 17).axes[0]
    select = np.vstack([lin(4)[2], lin(16)[2], e_l @ (ang(4) - ang(3)), e_r @ (ang(16) - ang(17))])
    return N @ np.linalg.solve(select, [wheel_z[0], wheel_z[1], 0.0, 0.0])


def _qdot(twist: np.ndarray) -> np.ndarray:
    """Twists as Euler-parameter coordinate rates at assembly (identity orientation: r' = v,
    beta' = G_bar' omega / 4 = (0, omega / 2)), 7 per body."""
    n = twist.shape[0] // 6
    out = np.zeros((7 * n,) + twist.shape[1:])
    for i in range(n):
        out[7 * i:7 * i + 3] = twist[6 * i:6 * i + 3]
        out[7 * i + 4:7 * i + 7] = twist[6 * i + 3:6 * i + 6] / 2
    return out


def _ratios(data, wheel_z: tuple[float, float]):
    """Rates per unit wheel-centre vertical speeds (z4, z16) with no wheel spin, from the twist null
    space: bell crank 7 about its axis, coupler 11 on bar 22 about z, bar 22 about y, strut 8-9 extension."""
    v = _twist(data, wheel_z)
    idx = {b.number: i for i, b in enumerate(data.bodies)}
    w = {n: v[6 * idx[n] + 3:6 * idx[n] + 6] for n in idx}
    strut = data.joint(8, 9)

    def v_point(n, p):
        o = data.body(n).origin
        return v[6 * idx[n]:6 * idx[n] + 3] + np.cross(w[n], p - o)

    return {"rocker": w[7] @ data.joint(7, 0).axes[0],
            "coupler": (w[11] - w[22]) @ np.array([0.0, 0.0, 1.0]),
            "bar": w[22] @ np.array([0.0, 1.0, 0.0]),
            "strut": (v_point(8, strut.point) - v_point(9, strut.point)) @ strut.axes[0]}


# ------------------------------------------------------------------------------ file and topology
def test_file_parses_and_says_illustrative(data):
    assert data.name == "pushrod_front"
    assert "ILLUSTRATIVE" in data.source and "1-6" in data.source
    text = BUNDLED.read_text()
    assert "2-6" in text and "1-6" in text              # the push-rod decision is stated in the file
    readme = (BUNDLED.parent / "README.md").read_text()
    assert "ILLUSTRATIVE" in readme and "2-6" in readme


def test_bodies_are_table1(data):
    assert {b.number: b.name for b in data.bodies} == TABLE1_BODIES
    assert [b.key for b in data.bodies] == [f"b{n}" for n in range(1, 23)]
    assert data.coordinate_count == 154


def test_joints_are_table1(data):
    got = {kind: sorted(f"{j.a}-{j.b}" for j in data.joints if j.kind == kind) for kind in TABLE1_JOINTS}
    assert got == {kind: sorted(pairs) for kind, pairs in TABLE1_JOINTS.items()}
    counts = {kind: len(p) for kind, p in got.items()}
    assert counts == {"revolute": 10, "spherical": 12, "universal": 8, "translational": 2}
    removed = sum(j.removed for j in data.joints)
    assert (6 * 22, removed, data.gruebler_dof) == (132, 128, 4)
    assert not any({j.a, j.b} == {2, 6} for j in data.joints)   # the paper's 2-6 is read as 1-6


def test_force_elements(data):
    assert data.constants == {"k_t_L": 750.0, "k_t_R": 750.0, "k_arb": 3000.0, "c_strut_L": 10000.0,
                              "c_strut_R": 10000.0}
    where = {f.name: (f.kind, f.joint) for f in data.forces}
    assert where == {"k_t_L": ("torsion_bar", (7, 0)), "k_t_R": ("torsion_bar", (13, 0)),
                     "k_arb": ("anti_roll_bar", (11, 22)), "c_strut_L": ("damper", (8, 9)),
                     "c_strut_R": ("damper", (20, 21))}


# ------------------------------------------------------------------------------- inertial parameters
def test_parallel_axis_hand_computation():
    m, u = 2.0, np.array([0.1, 0.2, -0.3])
    ic = np.array([[1.0, 0.1, -0.05], [0.1, 2.0, 0.02], [-0.05, 0.02, 3.0]])
    phi = inertial_parameters(m, u, ic)
    # by hand: I_O = I_C + m (u.u 1 - u u^T); u.u = 0.14
    hand = [2.0, 0.2, 0.4, -0.6,
            1.0 + 2 * (0.04 + 0.09),      # Ixx = 1.26
            0.1 - 2 * 0.1 * 0.2,          # Ixy = 0.06
            -0.05 - 2 * 0.1 * (-0.3),     # Ixz = 0.01
            2.0 + 2 * (0.01 + 0.09),      # Iyy = 2.20
            0.02 - 2 * 0.2 * (-0.3),      # Iyz = 0.14
            3.0 + 2 * (0.01 + 0.04)]      # Izz = 3.10
    assert phi == pytest.approx(hand, abs=1e-15)
    assert phi[4:] == pytest.approx([1.26, 0.06, 0.01, 2.20, 0.14, 3.10], abs=1e-14)


def test_parallel_axis_against_point_masses():
    rng = np.random.default_rng(4)
    r = rng.normal(size=(200, 3)) * [0.3, 0.1, 0.05] + [0.2, -0.4, 0.1]   # points about the origin [m]
    w = rng.uniform(0.01, 0.05, size=200)                                 # masses [kg]
    m = w.sum()
    c = (w[:, None] * r).sum(0) / m

    def tensor(p):  # sum m (p.p 1 - p p^T): tensor entries, I_xy = -sum m x y
        return sum(wi * (pi @ pi * np.eye(3) - np.outer(pi, pi)) for wi, pi in zip(w, p))

    phi = inertial_parameters(m, c, tensor(r - c))
    io = tensor(r)
    direct = [m, *(w[:, None] * r).sum(0), io[0, 0], io[0, 1], io[0, 2], io[1, 1], io[1, 2], io[2, 2]]
    assert phi == pytest.approx(direct, rel=1e-12, abs=1e-14)


def test_bundled_phi(data):
    phi = data.phi
    assert phi.shape == (22, 10) and len(PHI_NAMES) == 10
    wheel = data.body(4)                       # frame origin at the centre of mass: phi holds I_C
    assert phi[3, 1:4] == pytest.approx(np.zeros(3), abs=1e-15)
    assert phi[3, 4:] == pytest.approx(wheel.inertia_com[np.triu_indices(3)], abs=1e-15)
    arm = data.body(1)                         # first moments: m (com - origin), origin = lower_front
    assert phi[0, 1:4] == pytest.approx(1.8 * (np.array([-3.9, 483.3, 133.3]) - [130.0, 220.0, 120.0]) * 1e-3)
    assert phi[0, 0] == arm.mass == 1.8
    # total mass of the 22 bodies and of each side
    assert phi[:, 0].sum() == pytest.approx(2 * (1.8 + 1.4 + 3.0 + 10.0 + 0.4 + 0.5 + 0.8 + 0.4 + 0.8 + 0.15)
                                            + 0.5 + 1.2)
    for b in data.bodies:                      # physical: positive principal moments, triangle inequality
        ev = np.linalg.eigvalsh(b.inertia_com)
        assert ev[0] > 0 and 2 * ev[-1] <= ev.sum() + 1e-15
        io = np.array([[b.phi[4], b.phi[5], b.phi[6]], [b.phi[5], b.phi[7], b.phi[8]], [b.phi[6], b.phi[8], b.phi[9]]])
        assert np.all(np.linalg.eigvalsh(io) > 0)


def test_wheel_inertia_is_about_its_spin_axis(data):
    for wheel, upright in ((4, 3), (16, 17)):
        ev, vec = np.linalg.eigh(data.body(wheel).inertia_com)
        spin = vec[:, np.argmax(ev)]
        assert abs(spin @ data.joint(wheel, upright).axes[0]) == pytest.approx(1.0, abs=1e-6)
        assert ev.max() == pytest.approx(0.40, rel=2e-3)


# ------------------------------------------------------------------------------------- assembly
def test_joint_points_consistent_at_assembly(model):
    data, system = model.data, model.system
    q0 = dict(zip(system.q, system.assembly()))
    for jd, j in zip(data.joints, model.joints):
        assert (j.kind, j.a.name, j.b.name) == (jd.kind, f"b{jd.a}" if jd.a else "ground",
                                                f"b{jd.b}" if jd.b else "ground")
        for n, body, local in ((jd.a, j.a, j.s_a), (jd.b, j.b, j.s_b)):
            origin = data.body(n).origin if n else np.zeros(3)
            # body axes are the vehicle axes at assembly: the local point is p - origin
            assert np.array(local, dtype=float).ravel() == pytest.approx(jd.point - origin, abs=1e-15)
            # and both bodies' local points map back to the same global point
            back = np.array(body.position(local).subs(q0), dtype=float).ravel()
            assert back == pytest.approx(jd.point, abs=1e-15)
    for n, b in model.bodies.items():
        assert b.origin0 == pytest.approx(data.body(n).origin, abs=0)
        assert list(b.beta0_value) == [1.0, 0.0, 0.0, 0.0]


def test_geometry_is_consistent(data):
    P = data.hardpoints
    for a, b, pivots in ((0, 1, ("lower_front", "lower_rear")), (0, 2, ("upper_front", "upper_rear")),
                         (0, 19, ("lower_front_right", "lower_rear_right")),
                         (0, 18, ("upper_front_right", "upper_rear_right"))):
        j = data.joint(a, b)                   # wishbones turn about their inner pivot axes
        for p in pivots:
            assert np.linalg.norm(np.cross(j.axes[0], P[p] - j.point)) < 1e-15
    for strut, eyes in (((8, 9), ((7, 8), (9, 0))), ((20, 21), ((21, 13), (20, 0)))):
        j = data.joint(*strut)                 # the strut slides along the line of its two eyes
        for eye in eyes:
            assert np.linalg.norm(np.cross(j.axes[0], data.joint(*eye).point - j.point)) < 1e-12
    for rocker in (7, 13):                     # bell-crank arms lie in the plane normal to its pivot axis
        pivot = data.joint(rocker, 0)
        for j in data.joints:
            if rocker in j.pair and j is not pivot:
                assert abs((j.point - pivot.point) @ pivot.axes[0]) < 1e-15
    # universal joints end two-joint links; the rotation each blocks (axis_a x axis_b) is close to
    # the link's axis, so the link cannot spin (a spherical-spherical link would add a passive DOF)
    links = {(6, 7): (1, 6), (9, 0): (7, 8), (5, 0): (3, 5), (7, 10): (10, 11),
             (13, 14): (14, 19), (20, 0): (21, 13), (15, 0): (15, 17), (12, 13): (11, 12)}
    assert sorted(links) == sorted(j.pair for j in data.joints if j.kind == "universal")
    for pair, other in links.items():
        j = data.joint(*pair)
        assert abs(j.axes[0] @ j.axes[1]) < 1e-12
        d = data.joint(*other).point - j.point
        assert abs(np.cross(j.axes[0], j.axes[1]) @ d / np.linalg.norm(d)) > 0.85


def test_right_side_mirrors_left(data):
    pairs = {1: 19, 2: 18, 3: 17, 4: 16, 5: 15, 6: 14, 7: 13, 8: 21, 9: 20, 10: 12}
    for left, right in pairs.items():
        bl, br = data.body(left), data.body(right)
        assert br.origin == pytest.approx(M @ bl.origin, abs=1e-15) and br.mass == bl.mass
        assert br.com == pytest.approx(M @ bl.com, abs=1e-15)
        assert br.inertia_com == pytest.approx(M @ bl.inertia_com @ M, abs=1e-15)
        sign = np.array([1, 1, -1, 1, 1, -1, 1, 1, -1, 1])   # m uy, Ixy, Iyz change sign
        assert br.phi == pytest.approx(sign * bl.phi, abs=1e-15)
    mapping = {0: 0, 11: 11, 22: 22, **pairs, **{r: l for l, r in pairs.items()}}
    for j in data.joints:
        if j.mirror_of is not None:
            left = data.joint(*j.mirror_of)
            assert {mapping[left.a], mapping[left.b]} == {j.a, j.b} and j.kind == left.kind
            assert j.point == pytest.approx(M @ left.point, abs=1e-15)
            for e in j.axes:
                assert any(abs(abs(e @ (M @ f)) - 1) < 1e-12 for f in left.axes)
    assert sum(j.mirror_of is not None for j in data.joints) == 15


# ------------------------------------------------------------------------------------- mobility
def test_twist_jacobian_gives_four_dof(data):
    dof, s = data.mobility()
    assert dof == 4
    assert data.twist_jacobian().shape == (128, 132)
    assert s[-1] / s[0] > 5e-3                  # far from a locked or redundant configuration
    N = _null_twists(data)
    idx = {b.number: i for i, b in enumerate(data.bodies)}
    for wheel, upright in ((4, 3), (16, 17)):   # a wheel spinning alone is a motion of the mechanism
        t = np.zeros(132)
        t[6 * idx[wheel] + 3:6 * idx[wheel] + 6] = data.joint(wheel, upright).axes[0]
        assert np.linalg.norm(data.twist_jacobian() @ t) < 1e-15
        assert np.linalg.norm(t - N @ (N.T @ t)) < 1e-12
    heights = np.vstack([N[6 * idx[4] + 2], N[6 * idx[16] + 2]])
    assert np.linalg.matrix_rank(heights) == 2   # the other two DOF move the wheel centres vertically


def test_quoted_kinematic_ratios(data):
    heave, roll = _ratios(data, (1.0, 1.0)), _ratios(data, (1.0, -1.0))
    text = BUNDLED.read_text()
    assert "bell crank 9.74 rad, strut 0.486 m shorter" in text and "coupler turns 3.90 rad" in text
    assert "bar turns 6.49 rad" in text
    assert abs(heave["rocker"]) == pytest.approx(9.74, abs=5e-3)
    assert heave["strut"] == pytest.approx(-0.486, abs=5e-4)          # struts shorten in bump
    assert abs(roll["coupler"]) == pytest.approx(3.90, abs=5e-3)
    assert abs(heave["bar"]) == pytest.approx(6.49, abs=5e-3)
    # symmetry: the coupler does not turn in heave, the bar does not swing in roll
    assert abs(heave["coupler"]) < 1e-10 and abs(roll["bar"]) < 1e-10
    assert roll["rocker"] == pytest.approx(heave["rocker"], rel=1e-10)


# ------------------------------------------------------------------- the Euler-parameter system
def test_constraints_vanish_at_assembly(model):
    system = model.system
    q0 = system.assembly()
    assert q0.shape == (154,)
    assert system.constraints.shape == (150, 1)
    assert np.max(np.abs(system.constraint_values(q0))) < 1e-12
    assert system.dof_grubler == 4


def test_constraint_jacobian_rank_and_agreement_with_twists(model):
    system, data = model.system, model.data
    q0 = system.assembly()
    C_q = system.jacobian_values(q0)
    assert C_q.shape == (150, 154)
    s = np.linalg.svd(C_q, compute_uv=False)
    assert int(np.sum(s > 1e-9 * s[0])) == 150
    assert system.dof() == 4
    # the twist null space, as Euler-parameter rates (identity orientation: r' = v, beta' = (0, w/2)),
    # is the null space of C_q
    Q = _qdot(_null_twists(data))
    assert Q.shape == (154, 4)
    assert np.max(np.abs(C_q @ Q)) < 1e-12


def test_rocker_ratio_by_finite_differences(model):
    """Position level (Newton on C(q) = 0 at +-1 mm of left wheel travel) against the twist ratio."""
    system, data = model.system, model.data
    q0 = system.assembly()
    z0, zr = q0[system.index("z_b4")], q0[system.index("z_b16")]
    pivot = next(j for jd, j in zip(data.joints, model.joints) if jd.pair == (7, 0))
    rocker = model.bodies[7]
    angle = sympy.lambdify(rocker.coordinates, pivot.angle(), "numpy")
    at = slice(system.index("x_b7"), system.index("x_b7") + 7)
    h = 1e-3
    ind = {"z_b16": zr, "beta2_b4": 0.0, "beta2_b16": 0.0}
    qp = system.solve_positions({"z_b4": z0 + h, **ind})
    qm = system.solve_positions({"z_b4": z0 - h, **ind})
    fd = (angle(*qp[at]) - angle(*qm[at])) / (2 * h)
    # beta2 fixed is not exactly zero spin; the wheel's spin does not move the rocker, so compare
    # with the twist ratio for the left wheel alone
    assert abs(fd) == pytest.approx(abs(_ratios(data, (1.0, 0.0))["rocker"]), rel=1e-4)


def test_regressor_elements_and_parameter_values(model):
    system, data = model.system, model.data
    elements = model.elements()
    values = model.parameter_values()
    names = [p.name for b in system.bodies for p in b.phi] + [p.name for e in elements for p in e.parameters]
    assert sorted(values) == sorted(names) and len(names) == 220 + 2 * 5
    assert values["m_b4"] == 10.0 and values["k_t_L"] == 750.0 and values["c_t_L"] == 0.0
    assert values["k_strut_R"] == 0.0 and values["c_strut_R"] == 10000.0
    assert [values[f"{n}_b19"] for n in ("m", "mx", "my", "mz")] == pytest.approx(data.body(19).phi[:4], abs=0)
    # deflections vanish at assembly, and their rates along the heave motion are the quoted ratios
    # (the dampers' eye-to-eye length against the translational joint's extension; the torsion
    # angle against the bell crank's angular velocity about its axis)
    q0 = system.assembly()
    qd = _qdot(_twist(data, (1.0, 1.0)))
    heave = _ratios(data, (1.0, 1.0))
    expect = {"t_L": -heave["rocker"], "t_R": None, "arb": 0.0, "strut_L": heave["strut"], "strut_R": heave["strut"]}
    for e in elements:
        delta = e.deflection()
        syms = sorted(delta.free_symbols, key=str)
        at = [q0[system.index(s)] for s in syms]
        value, *grad = sympy.lambdify(syms, [delta] + [delta.diff(s) for s in syms], "numpy")(*at)
        assert abs(value) < 1e-12
        rate = sum(g * qd[system.index(s)] for g, s in zip(grad, syms))
        if expect[e.name] is not None:
            assert rate == pytest.approx(expect[e.name], abs=1e-9), e.name
        else:
            assert abs(rate) == pytest.approx(abs(heave["rocker"]), rel=1e-10)


# ---------------------------------------------------------------------------------- bad input
def _write(tmp_path, old: str, new: str, count: int = 1) -> Path:
    text = BUNDLED.read_text()
    assert old in text, old
    path = tmp_path / "bad.toml"
    path.write_text(text.replace(old, new, count))
    return path


@pytest.mark.parametrize("old, new, message", [
    ("mass = 1.8\n", "", r"bad\.toml: \[\[body\]\] number 1: missing 'mass'"),
    ("type = \"spherical\"\nbodies = [1, 3]", "type = \"ball\"\nbodies = [1, 3]",
     r"bad\.toml: \[\[joint\]\] 1-3: unknown joint type 'ball'"),
    ("axis_a = [1.0, 0.0, 0.0]                   # on the push rod",
     "axis_a = [1.0, 0.0, 0.1]", r"bad\.toml: \[\[joint\]\] 6-7: axis_a and axis_b must be perpendicular"),
    ("point = \"lower_outer\"", "point = \"lower_outter\"",
     r"bad\.toml: \[\[joint\]\] 1-3 point: unknown hardpoint 'lower_outter'"),
    ("mirror = [17, 19]", "mirror = [17, 18]", r"bad\.toml: \[\[joint\]\] 1-3 mirror \[17, 18\] is not the mirror"),
    ("xx = 0.03858, yy = 0.01146, zz = 0.04981", "xx = 0.03858, yy = 0.01146, zz = 0.09981",
     r"bad\.toml: \[\[body\]\] number 1 inertia is not a physical inertia"),
    ("rate = { value = 750.0, unit = \"N*m/rad\" }", "rate = { value = 750.0, unit = \"N/m\" }",
     r"bad\.toml: \[\[force\]\] k_t_L rate: unit 'N/m' is not a N\*m/rad unit"),
    ("joint = [11, 22]", "joint = [8, 9]", r"bad\.toml: \[\[force\]\] k_arb: a anti_roll_bar acts at a revolute joint"),
    ("bodies = [3, 5]", "bodies = [3, 23]", r"bad\.toml: \[\[joint\]\] #\d+ bodies: no body 23"),
    ("length_unit = \"mm\"", "length_unit = \"kg\"", r"bad\.toml: \[geometry\] length_unit must name a length unit"),
])
def test_bad_files_give_one_line_errors(tmp_path, old, new, message):
    with pytest.raises(CamberError, match=message) as info:
        read_pushrod(_write(tmp_path, old, new))
    assert "\n" not in str(info.value)


def test_missing_file_and_loose_body(tmp_path):
    with pytest.raises(CamberError, match=r"nope\.toml: no such suspension file"):
        read_pushrod(tmp_path / "nope.toml")
    text = BUNDLED.read_text()
    block = re.search(r"\[\[joint\]\]\ntype = \"revolute\"\nbodies = \[3, 4\].*?mirror = \[16, 17\]\n", text, re.S)
    path = tmp_path / "loose.toml"
    path.write_text(text.replace(block.group(0), ""))
    with pytest.raises(CamberError, match=r"loose\.toml: bodies \[4, 16\] are in no joint"):
        read_pushrod(path)


def test_units_in_the_file_are_converted(tmp_path):
    path = _write(tmp_path, 'rate = { value = 750.0, unit = "N*m/rad" }',
                  'rate = { value = 13.08996939, unit = "N*m/deg" }')
    assert read_pushrod(path).constants["k_t_L"] == pytest.approx(750.0, rel=1e-9)
    # the same geometry in metres (every point and com / 1000; directions are scale-free): same SI data
    text = BUNDLED.read_text()
    metres = re.sub(r"^(\w+) = \[(-?[\d.]+), (-?[\d.]+), (-?[\d.]+)\]",
                    lambda m: f"{m.group(1)} = [{float(m.group(2)) / 1000!r}, {float(m.group(3)) / 1000!r}, "
                              f"{float(m.group(4)) / 1000!r}]", text, flags=re.M)
    path = tmp_path / "metres.toml"
    path.write_text(metres.replace('length_unit = "mm"', 'length_unit = "m"'))
    a, b = read_pushrod(), read_pushrod(path)
    assert np.max(np.abs(a.phi - b.phi)) < 1e-15
    assert all(np.allclose(ja.point, jb.point, atol=1e-15, rtol=0) for ja, jb in zip(a.joints, b.joints))
