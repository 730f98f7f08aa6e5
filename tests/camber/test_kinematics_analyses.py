"""Suspension kinematics analyses (camber.kinematics) and derivative tables.

* Maalej's identities on the suspension-derivative table (digest part 1 §5.6, part 2 §3.2),
  derived here for the model's geometric contact point:

  - **yaw** about the CG moves the corner rigidly (the ground is unchanged):
    dx/dyaw = -(y_C - y_cg), dy/dyaw = x_C - x_cg, dsteer/dyaw = 1 and no camber, travel or
    spring change - exactly, for any geometry.
  - **roll** about the CG = roll about the x axis through the contact point C (for a thin wheel
    whose tangent at C is along x - zero toe - the wheel just tilts about its own tangent and C
    stays put) + a vertical translation y' = y_C - y_cg (a bounce of y') + a lateral translation
    h = z_cg - z_C (a sway: the contact point slides, nothing else moves).  Hence
    d./droll = y' d./dbounce for x, z, spring, steer; dcamber/droll = 1 + y' dcamber/dbounce;
    dy/droll = h + y' dy/dbounce.  Static camber does not spoil this (the tangent at C is still x).
    With static toe d the tangent is along the heading, and the x-axis rotation has a component
    sin(d) about the spin axis, which rolls the wheel along its heading by R per rad: dx/droll gets
    an extra sign R sin d cos d, dy/droll -R sin^2 d, dcamber/droll cos(d) - 1 (zero camber).
  - **pitch** about the CG = rotation about the y axis through C + translation (-h, 0, -x') with
    x' = x_C - x_cg.  For zero toe and camber the spin axis is along y, so that rotation turns the
    wheel in its own plane about its rim point C: the geometric contact point moves forward by the
    radius R per rad, no suspension motion.  Hence d./dpitch = -x' d./dbounce for y, z, spring,
    steer, camber and dx/dpitch = -h + R - x' dx/dbounce = (z_W - z_cg) - x' dx/dbounce.
* A planar-in-3-D double wishbone with known front-view instant centre, a parallelogram, hand-
  computed caster/KPI/scrub/trail, left/right signs, steer and opposite-travel sweeps.
* SuspensionDerivatives: SAE round trip, CSV round trip, symbols and parameter sets, and the
  published Table 6.2 (Maalej) read through from_sae.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from camber.kinematics import (KinematicSuspension, opposite_travel, parallel_travel, read_derivative_table,
                               steer_sweep, suspension_derivatives, write_derivative_table)
from camber.symbolic.errors import CamberError
from camber.symbolic.kinematics import SuspensionDerivatives, design_contact_point, geometry_from_dict
from camber.symbolic.kinematics.derivatives import MODES

IN = 0.0254

DW = {
    "lower_front": [200, 350, 150], "lower_rear": [-200, 350, 170], "lower_outer": [0, 720, 140],
    "upper_front": [150, 450, 520], "upper_rear": [-150, 450, 530], "upper_outer": [-10, 660, 540],
    "tie_rod_inner": [-120, 330, 200], "tie_rod_outer": [-130, 700, 190], "wheel_centre": [0, 780, 310],
    "spring_lower": [0, 600, 170], "spring_upper": [0, 560, 600],
    "damper_lower": [20, 640, 160], "damper_upper": [20, 580, 620],
}
ML = {
    "upper_front_inner": [150, 450, 500], "upper_front_outer": [20, 680, 520],
    "upper_rear_inner": [-150, 450, 510], "upper_rear_outer": [-20, 680, 515],
    "lower_front_inner": [200, 350, 150], "lower_front_outer": [30, 720, 130],
    "lower_rear_inner": [-250, 360, 160], "lower_rear_outer": [-30, 720, 135],
    "toe_link_inner": [-200, 340, 220], "toe_link_outer": [-150, 700, 200],
    "wheel_centre": [0, 780, 320], "spring_lower": [-40, 640, 200], "spring_upper": [-40, 600, 620],
}
WHEELBASE_MM = 2700


def shifted(points: dict, dx: float) -> dict:
    return {k: [v[0] + dx, v[1], v[2]] for k, v in points.items()}


def vehicle(front: dict | None, rear: dict | None = None, cg=(-1300, 0, 550), unit="mm", **meta) -> dict:
    data = {"geometry": {"source": "test geometry", "length_unit": unit},
            "vehicle": {"cg": list(cg), "brake_front_fraction": 0.65, "drive_front_fraction": 0.0, **meta}}
    if front:
        data["front"] = front
    if rear:
        data["rear"] = rear
    return data


def dw_axle(camber=0.0, toe=0.0, points=DW, radius=310, **kw) -> dict:
    return {"type": "double_wishbone", "wheel_radius": radius, "camber_deg": camber, "toe_deg": toe,
            "hardpoints": points, **kw}


def ml_axle(camber=0.0, toe=0.0, radius=320) -> dict:
    return {"type": "multilink", "wheel_radius": radius, "camber_deg": camber, "toe_deg": toe,
            "hardpoints": shifted(ML, -WHEELBASE_MM)}


@pytest.fixture(scope="module")
def straight():
    """Zero static toe and camber: a double wishbone front and a multilink rear."""
    return KinematicSuspension(geometry_from_dict(vehicle(dw_axle(), ml_axle()), name="straight"))


@pytest.fixture(scope="module")
def straight_table(straight):
    return suspension_derivatives(straight)


@pytest.fixture(scope="module")
def camber_toe():
    """Front: static camber only; rear: static toe only (both double wishbones)."""
    rear = dw_axle(toe=0.4, points=shifted(DW, -WHEELBASE_MM))
    return KinematicSuspension(geometry_from_dict(vehicle(dw_axle(camber=-1.2), rear), name="camber_toe"))


@pytest.fixture(scope="module")
def both_angles():
    """Front with static camber and toe together."""
    return KinematicSuspension(geometry_from_dict(vehicle(dw_axle(camber=-1.0, toe=0.3)), name="both"))


def lever_arms(geometry, corner):
    C = np.array(design_contact_point(corner))
    G = np.array(geometry.cg)
    W = np.array(corner.points["wheel_centre"])
    return {"xp": C[0] - G[0], "yp": C[1] - G[1], "h": G[2] - C[2], "zW": W[2] - G[2], "R": corner.wheel_radius}


def table_of(susp: KinematicSuspension) -> SuspensionDerivatives:
    return suspension_derivatives(susp)


# ------------------------------------------------------------------------- Maalej's identities

def test_table_has_every_wheel_quantity_and_mode(straight_table):
    T = straight_table
    assert T.wheels == ["FL", "FR", "RL", "RR"]
    assert T.quantities == ["x", "y", "z", "camber", "steer", "spring", "damper"]
    assert all(len(T.values[w]) == (7 if w in ("FL", "FR") else 6) * 4 for w in T.wheels)
    assert math.isnan(T.get("damper", "roll", "RL"))
    assert T.operating_point == {"bounce": 0.0, "roll": 0.0, "pitch": 0.0, "rack": 0.0}
    assert T.wheelbase == pytest.approx(2.7)
    assert T.track["front"] == pytest.approx(1.56) and T.track["rear"] == pytest.approx(1.56)


@pytest.mark.parametrize("which", ["straight", "camber_toe", "both_angles"])
def test_yaw_column_is_rigid_motion(request, which):
    susp = request.getfixturevalue(which)
    T = table_of(susp) if which != "straight" else request.getfixturevalue("straight_table")
    g = susp.geometry
    for c in g.corners:
        a = lever_arms(g, c)
        v = lambda q: T.get(q, "yaw", c.label)
        assert v("x") == pytest.approx(-a["yp"], abs=1e-12)
        assert v("y") == pytest.approx(a["xp"], abs=1e-12)
        assert v("steer") == pytest.approx(1.0, abs=1e-12)
        for q in ("camber", "z", "spring"):
            assert v(q) == pytest.approx(0.0, abs=1e-12), (c.label, q)


def _roll_residuals(T, g, c):
    a = lever_arms(g, c)
    v = lambda q, m: T.get(q, m, c.label)
    yp = a["yp"]
    return {"x": v("x", "roll") - yp * v("x", "bounce"),
            "y": v("y", "roll") - a["h"] - yp * v("y", "bounce"),
            "z": v("z", "roll") - yp * v("z", "bounce"),
            "spring": v("spring", "roll") - yp * v("spring", "bounce"),
            "steer": v("steer", "roll") - yp * v("steer", "bounce"),
            "camber": v("camber", "roll") - 1.0 - yp * v("camber", "bounce")}


def test_roll_column_identities_zero_toe_and_camber(straight, straight_table):
    g = straight.geometry
    for c in g.corners:
        res = _roll_residuals(straight_table, g, c)
        for q, r in res.items():
            assert r == pytest.approx(0.0, abs=1e-12), (c.label, q)
        # the identities are not vacuous: the bounce column moves things
        assert abs(straight_table.get("camber", "bounce", c.label)) > 0.05
        assert abs(straight_table.get("spring", "bounce", c.label)) > 0.3


def test_pitch_column_identities_zero_toe_and_camber(straight, straight_table):
    g, T = straight.geometry, straight_table
    for c in g.corners:
        a = lever_arms(g, c)
        v = lambda q, m: T.get(q, m, c.label)
        assert v("x", "pitch") == pytest.approx(a["zW"] - a["xp"] * v("x", "bounce"), abs=1e-12), c.label
        # equivalently: body lever -h, plus the wheel rolling about C by R per rad
        assert v("x", "pitch") == pytest.approx(-a["h"] + a["R"] - a["xp"] * v("x", "bounce"), abs=1e-12)
        for q in ("y", "z", "spring", "steer", "camber"):
            assert v(q, "pitch") == pytest.approx(-a["xp"] * v(q, "bounce"), abs=1e-12), (c.label, q)
    for w in ("FL", "FR", "RL", "RR"):
        assert abs(T.get("z", "pitch", w)) > 0.5          # about -x' (front down, rear up)


def test_damper_identities(straight, straight_table):
    g, T = straight.geometry, straight_table
    for c in g.axles["front"].corners:
        a = lever_arms(g, c)
        v = lambda m: T.get("damper", m, c.label)
        assert v("roll") == pytest.approx(a["yp"] * v("bounce"), abs=1e-12)
        assert v("pitch") == pytest.approx(-a["xp"] * v("bounce"), abs=1e-12)
        assert v("yaw") == pytest.approx(0.0, abs=1e-12)


def test_roll_identities_hold_with_static_camber(camber_toe):
    g = camber_toe.geometry
    T = table_of(camber_toe)
    for c in g.axles["front"].corners:
        assert c.camber != 0 and c.toe == 0
        for q, r in _roll_residuals(T, g, c).items():
            assert r == pytest.approx(0.0, abs=1e-12), (c.label, q)


def test_roll_identities_with_static_toe_are_off_by_the_wheel_rolling(camber_toe):
    """Zero camber, toe d: the x-axis roll about C has a component sin(d) about the spin axis, so
    the contact point rolls along the heading by R sin(d) per rad."""
    g = camber_toe.geometry
    T = table_of(camber_toe)
    for c in g.axles["rear"].corners:
        d, R = c.toe, c.wheel_radius
        assert d != 0 and c.camber == 0
        res = _roll_residuals(T, g, c)
        assert res["x"] == pytest.approx(c.sign * R * math.sin(d) * math.cos(d), abs=1e-12), c.label
        assert res["y"] == pytest.approx(-R * math.sin(d) ** 2, abs=1e-12)
        assert res["camber"] == pytest.approx(math.cos(d) - 1.0, abs=1e-12)
        for q in ("z", "spring", "steer"):
            assert res[q] == pytest.approx(0.0, abs=1e-12), (c.label, q)
        # "a small amount": a few mm per rad, below R |d|
        assert 0.5 * R * abs(d) < abs(res["x"]) <= R * abs(d)


def test_roll_identity_for_x_with_toe_and_camber_is_approximate(both_angles):
    g = both_angles.geometry
    T = table_of(both_angles)
    for c in g.corners:
        res = _roll_residuals(T, g, c)
        bound = c.wheel_radius * abs(math.sin(c.toe))
        assert 0.5 * bound < abs(res["x"]) <= 1.02 * bound
        assert np.sign(res["x"]) == c.sign
        assert abs(res["z"]) < 1e-12 and abs(res["spring"]) < 1e-12      # suspension-only: still exact


def test_sae_form_has_maalej_sign_pattern(straight_table):
    """In SAE axes (y right) the yaw column of Table 6.2: dx/dyaw = -y_i, dy/dyaw = x_i."""
    sae = straight_table.to_sae("in")
    assert sae["FR"][("x", "yaw")] < 0 < sae["FL"][("x", "yaw")]
    assert sae["RR"][("x", "yaw")] < 0 < sae["RL"][("x", "yaw")]
    assert sae["FL"][("y", "yaw")] > 0 > sae["RL"][("y", "yaw")]
    for w in ("FL", "FR", "RL", "RR"):
        assert sae[w][("steer", "yaw")] == pytest.approx(1.0)
        y_sae = (1 if w in ("FR", "RR") else -1) * 780 / 25.4          # contact points at 780 mm
        assert sae[w][("x", "yaw")] == pytest.approx(-y_sae, rel=1e-9)


# --------------------------------------------------------------------- textbook double wishbone

IC = (-1.20, 0.20)          # front-view instant centre (y, z), m
W_C = (0.78, 0.31)          # wheel centre, radius 0.31 -> contact point (0.78, 0)


def planar_dw(lower_outer, upper_outer, lower_inner_y, upper_inner_y, wheel_centre=W_C, d=0.2, x_tie=-0.15,
              ic=None):
    """3-D double wishbone whose arms pivot about axes parallel to x; the inner pivots lie on the
    line from each ball joint through ``ic`` (or at the ball joint's height for ``ic=None``)."""
    def on_line(outer, y):
        if ic is None:
            return outer[1]
        return ic[1] + (outer[1] - ic[1]) * (y - ic[0]) / (outer[0] - ic[0])
    li = (lower_inner_y, on_line(lower_outer, lower_inner_y))
    ui = (upper_inner_y, on_line(upper_outer, upper_inner_y))
    P = lambda p, x=0.0: [x, p[0], p[1]]
    return {"upper_front": P(ui, d), "upper_rear": P(ui, -d), "upper_outer": P(upper_outer),
            "lower_front": P(li, d), "lower_rear": P(li, -d), "lower_outer": P(lower_outer),
            "tie_rod_inner": P(li, x_tie), "tie_rod_outer": P(lower_outer, x_tie),
            "wheel_centre": P(wheel_centre), "spring_lower": P((0.60, li[1] + 0.02)), "spring_upper": P((0.56, 0.60))}


@pytest.fixture(scope="module")
def textbook():
    pts = planar_dw((0.72, 0.13), (0.66, 0.54), 0.35, 0.42, ic=IC)
    axle = {"type": "double_wishbone", "wheel_radius": 0.31, "hardpoints": pts}
    return KinematicSuspension(geometry_from_dict(vehicle(axle, cg=(-1.3, 0, 0.55), unit="m"), name="textbook"))


@pytest.fixture(scope="module")
def textbook_curves(textbook):
    return parallel_travel(textbook, n=9)


def test_textbook_instant_centre_is_the_arm_line_crossing(textbook_curves):
    s = textbook_curves.summary
    assert s["ic_y_FL"] == pytest.approx(IC[0], abs=1e-9)
    assert s["ic_z_FL"] == pytest.approx(IC[1], abs=1e-9)
    assert s["ic_y_FR"] == pytest.approx(-IC[0], abs=1e-9)
    assert s["ic_z_FR"] == pytest.approx(IC[1], abs=1e-9)
    assert s["bump_steer_FL"] == pytest.approx(0.0, abs=1e-12)           # the tie rod is parallel


def test_textbook_camber_gain(textbook_curves):
    """Rotation about the IC: v_z(W) = w_x (y_W - y_IC) = 1 per unit travel, and camber (top
    outward) changes by -w_x on the left: camber gain = -1 / L_ic, L_ic = y_W - y_IC."""
    L_ic = W_C[0] - IC[0]
    s = textbook_curves.summary
    assert s["camber_gain_FL"] == pytest.approx(-1.0 / L_ic, rel=1e-9)
    assert s["camber_gain_FR"] == pytest.approx(-1.0 / L_ic, rel=1e-9)


def test_textbook_roll_centre_height(textbook_curves):
    """The line from the contact point (0.78, 0) through the IC crosses the centre line at
    z = z_IC * y_C / (y_C - y_IC)."""
    yC = W_C[0]
    expected = IC[1] * yC / (yC - IC[0])
    s = textbook_curves.summary
    assert s["roll_centre_height"] == pytest.approx(expected, rel=1e-9)
    assert s["roll_centre_y"] == pytest.approx(0.0, abs=1e-12)


def test_textbook_instant_centre_moves_with_travel(textbook, textbook_curves):
    """Away from design the IC is still where the current arm lines cross."""
    c = textbook_curves
    cc = textbook.corner("FL")
    corner = cc.symbolic.corner
    j = 7                                                      # travel +0.06
    t = c["travel_FL"][j]
    P = cc.params(travel=t)
    out = cc.outputs(cc.solve("rig", P), P)

    def line(inner, outer):
        a = np.array(corner.points[inner])[1:]
        b = np.array([out[f"{outer}_y"][0], out[f"{outer}_z"][0]])
        return a, b - a
    (a1, d1), (a2, d2) = line("lower_front", "lower_outer"), line("upper_front", "upper_outer")
    s = np.linalg.solve(np.column_stack([d1, -d2]), a2 - a1)[0]
    ic = a1 + s * d1
    assert c["ic_y_FL"][j] == pytest.approx(ic[0], abs=1e-9)
    assert c["ic_z_FL"][j] == pytest.approx(ic[1], abs=1e-9)


PARALLEL_L = 0.37


@pytest.fixture(scope="module")
def parallelogram():
    pts = planar_dw((0.72, 0.15), (0.77, 0.50), 0.72 - PARALLEL_L, 0.77 - PARALLEL_L, wheel_centre=(0.80, 0.31))
    axle = {"type": "double_wishbone", "wheel_radius": 0.31, "hardpoints": pts}
    susp = KinematicSuspension(geometry_from_dict(vehicle(axle, cg=(-1.3, 0, 0.55), unit="m"), name="parallel"))
    return parallel_travel(susp, n=5, travel=(-0.04, 0.04))


def test_parallelogram_has_no_camber_gain_and_ic_at_infinity(parallelogram):
    c = parallelogram
    np.testing.assert_allclose(c["camber_gain_FL"], 0.0, atol=1e-12)
    np.testing.assert_allclose(c["camber_FL"], 0.0, atol=1e-12)
    assert np.all(np.isnan(c["ic_y_FL"])) and np.all(np.isnan(c["ic_z_FL"]))


def test_parallelogram_roll_centre_off_design(parallelogram):
    """The knuckle translates on a circle: the contact point's velocity is normal to the arms,
    so its line is parallel to them: height -y_C tan(alpha), sin(alpha) = travel / L."""
    c = parallelogram
    for j in (0, 1, 3, 4):
        t = c["travel_FL"][j]
        alpha = math.asin(t / PARALLEL_L)
        yC = 0.80 + PARALLEL_L * (math.cos(alpha) - 1)
        assert c["roll_centre_height"][j] == pytest.approx(-yC * math.tan(alpha), rel=1e-9)


def test_parallelogram_roll_centre_at_ground_at_design(parallelogram):
    """Both contact-point lines lie along the ground (collinear): the roll centre is taken on the
    centre plane, at ground level, the limit of the off-design values."""
    assert parallelogram["roll_centre_height"][2] == pytest.approx(0.0, abs=1e-12)
    assert parallelogram["roll_centre_y"][2] == pytest.approx(0.0, abs=1e-12)


# --------------------------------------------------------------- steering axis at design

def test_caster_kpi_scrub_trail_by_hand(straight):
    """Kingpin through lower_outer (0, 720, 140) and upper_outer (-10, 660, 540) mm; contact
    point (0, 780, 0).  u = (-10, -60, 400): caster atan(10/400) top rearward, KPI atan(60/400)
    top inward; the axis meets z = 0 at (3.5, 741) mm: scrub 39 mm (inboard), trail 3.5 mm (ahead)."""
    c = parallel_travel(straight, "front", n=5)
    for w in ("FL", "FR"):
        assert c.summary[f"caster_{w}"] == pytest.approx(math.atan2(10, 400), abs=1e-12)
        assert c.summary[f"kpi_{w}"] == pytest.approx(math.atan2(60, 400), abs=1e-12)
        assert c.summary[f"scrub_radius_{w}"] == pytest.approx(0.039, abs=1e-12)
        assert c.summary[f"trail_{w}"] == pytest.approx(0.0035, abs=1e-12)
    # units and display
    assert c.units["caster_FL"] == "rad" and c.display("caster_FL")[1] == "deg"


def test_left_right_signs(both_angles):
    c = parallel_travel(both_angles, n=5)
    s = c.summary
    assert s["camber_FL"] == pytest.approx(math.radians(-1.0), abs=1e-13)
    assert s["camber_FR"] == pytest.approx(math.radians(-1.0), abs=1e-13)
    assert s["toe_FL"] == pytest.approx(math.radians(0.3), abs=1e-13)
    assert s["toe_FR"] == pytest.approx(math.radians(0.3), abs=1e-13)
    assert s["steer_FL"] == pytest.approx(-s["steer_FR"], abs=1e-15)
    for name in ("camber", "toe", "camber_gain", "bump_steer", "half_track_change", "spring_length", "caster",
                 "kpi", "scrub_radius", "trail"):
        np.testing.assert_allclose(c[f"{name}_FL"], c[f"{name}_FR"], rtol=1e-10, atol=1e-13, err_msg=name)
    np.testing.assert_allclose(c["steer_FL"], -c["steer_FR"], atol=1e-13)
    np.testing.assert_allclose(c["ic_y_FL"], -c["ic_y_FR"], rtol=1e-10)
    np.testing.assert_allclose(c["roll_centre_y"], 0.0, atol=1e-10)


# ------------------------------------------------------------------------ sweeps

def test_steer_sweep_mirrors(straight):
    c = steer_sweep(straight, n=11, rack=(-0.04, 0.04))
    rack = c["rack"]
    np.testing.assert_allclose(rack, -rack[::-1], atol=1e-15)
    np.testing.assert_allclose(c["steer_FL"], -c["steer_FR"][::-1], atol=1e-12)
    np.testing.assert_allclose(c["toe_FL"], c["toe_FR"][::-1], atol=1e-12)
    np.testing.assert_allclose(c["camber_FL"], c["camber_FR"][::-1], atol=1e-12)
    # tie rods behind the axle: the rack to the left pushes the knuckles' rear to the left,
    # the wheels turn right (negative steer about +z)
    assert np.all(np.diff(c["steer_FL"]) < 0) and np.all(np.diff(c["steer_FR"]) < 0)
    assert np.all(c["rack_gain_FL"] < 0)
    np.testing.assert_allclose(c["rack_gain_FL"], np.gradient(c["steer_FL"], rack), rtol=2e-2)
    # with both axles present the Ackermann column exists (nan below 1 deg of steer)
    assert "ackermann" in c.columns
    assert np.isnan(c["ackermann"][5])


def test_steer_sweep_refuses_an_unsteered_axle(straight):
    with pytest.raises(CamberError, match="rear axle is not steered"):
        steer_sweep(straight, "rear")


def test_opposite_travel(straight):
    c = opposite_travel(straight, n=7, travel=(-0.03, 0.03))
    g = straight.geometry
    track = g.track("front")
    t = c["travel_FL"]
    np.testing.assert_allclose(c["travel_FR"], -t, atol=1e-15)
    np.testing.assert_allclose(c["roll_angle"], -np.arctan2(2 * t, track), atol=1e-15)
    assert c["roll_centre_y"][3] == pytest.approx(0.0, abs=1e-12)
    assert c.summary["roll_centre_y"] == pytest.approx(0.0, abs=1e-12)
    assert abs(c["roll_centre_y"][0]) > 1e-3                       # it moves off the centre line in roll
    # the design roll centre equals the parallel-travel one
    assert c.summary["roll_centre_height"] == pytest.approx(parallel_travel(straight, n=5).summary["roll_centre_height"],
                                                            rel=1e-12)
    for w, sign in (("FL", 1), ("FR", -1)):
        np.testing.assert_allclose(c[f"camber_ground_{w}"], c[f"camber_{w}"] - sign * c["roll_angle"], atol=1e-15)
    assert c["roll_angle"][-1] < 0                                # left in jounce: left side of the body down
    np.testing.assert_allclose(c["camber_ground_FL"], c["camber_ground_FR"][::-1], atol=1e-12)


def test_curves_csv(tmp_path, straight):
    c = parallel_travel(straight, n=5)
    path = c.to_csv(tmp_path / "pt.csv")
    lines = path.read_text().splitlines()
    assert lines[0].startswith("# camber kinematics: parallel-travel, front axle")
    header = lines[1].split(",")
    assert "camber_FL_deg" in header and "travel_FL_mm" in header and "camber_gain_FL_deg_per_m" in header
    row = [float(v) for v in lines[4].split(",")]
    assert row[header.index("travel_FL_mm")] == pytest.approx(0.0, abs=1e-9)
    with pytest.raises(CamberError):
        c.to_csv(path)                                       # exists, no force


# ---------------------------------------------------------------- SuspensionDerivatives I/O

def test_sae_round_trip(straight_table):
    T = straight_table
    for unit in ("in", "mm", "m"):
        back = SuspensionDerivatives.from_sae(T.to_sae(unit), length_unit=unit)
        for w in T.wheels:
            assert set(back.values[w]) == set(T.values[w])
            for k, v in T.values[w].items():
                assert back.values[w][k] == pytest.approx(v, rel=1e-13, abs=1e-15), (w, k, unit)
    sae = T.to_sae("in")
    # lengths per length scale by 1/0.0254, dimensionless entries keep their magnitude
    assert sae["FL"][("x", "yaw")] == pytest.approx(T.get("x", "yaw", "FL") / IN * -1)
    assert sae["FL"][("z", "bounce")] == pytest.approx(T.get("z", "bounce", "FL"))
    assert sae["FL"][("camber", "bounce")] == pytest.approx(-T.get("camber", "bounce", "FL") * IN)


@pytest.mark.parametrize("axes, unit", [("ISO", "m"), ("SAE", "in"), ("ISO", "mm")])
def test_csv_round_trip(tmp_path, straight_table, axes, unit):
    T = straight_table
    path = write_derivative_table(T, tmp_path / f"d_{axes}.csv", axes=axes, length_unit=unit)
    text = path.read_text()
    assert text.splitlines()[0] == f"# axes: {axes}"
    assert "derivative,unit,FL,FR,RL,RR" in text
    back = read_derivative_table(path)
    assert back.wheels == T.wheels
    for w in T.wheels:
        assert set(back.values[w]) == set(T.values[w]), w           # missing damper stays missing
        for k, v in T.values[w].items():
            assert back.values[w][k] == pytest.approx(v, rel=1e-7, abs=1e-12), (w, k)


def test_csv_errors(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("derivative,unit,FL\ndx/dbounce,,0.1\n")
    with pytest.raises(CamberError, match="axes"):
        read_derivative_table(bad)
    bad.write_text("# axes: ISO\nderivative,unit,FL\ndx/dbounce,m/rad,0.1\n")
    with pytest.raises(CamberError, match="dx/dbounce"):
        read_derivative_table(bad)
    bad.write_text("# axes: ISO\nderivative,unit,FL\ndq/dbounce,,0.1\n")
    with pytest.raises(CamberError, match="dq/dbounce"):
        read_derivative_table(bad)


def test_symbols_and_parameter_set(straight_table):
    T = straight_table
    ps = T.parameter_set()
    floats = ps.as_floats()
    for w in T.wheels:
        J = T.symbols(w)
        assert J.shape == (len(T.quantities), len(MODES))
        for i, q in enumerate(T.quantities):
            for j, m in enumerate(MODES):
                sym = J[i, j]
                assert sym == SuspensionDerivatives.symbol(q, m, w)
                assert sym.name == f"d{q}_d{m}_{w}"
                if (q, m) in T.values[w]:
                    assert floats[sym.name] == T.values[w][(q, m)]
                    assert ps[sym.name].symbol == sym
                else:
                    assert sym.name not in floats
    n_entries = sum(len(e) for e in T.values.values())
    assert len(ps) == n_entries
    assert ps["dy_droll_FL"].unit == "m/rad" and ps["dz_dbounce_FL"].unit == "" and ps["dcamber_dbounce_FL"].unit == "rad/m"
    defaults = ps.defaults()
    assert defaults[T.symbol("x", "yaw", "RR")] == T.get("x", "yaw", "RR")


def test_table_validation():
    with pytest.raises(CamberError, match="unknown wheel 'XX'"):
        SuspensionDerivatives({"XX": {}}, source="t")
    with pytest.raises(CamberError, match="unknown quantity 'toe'"):
        SuspensionDerivatives({"FL": {("toe", "roll"): 1.0}}, source="t")
    with pytest.raises(CamberError, match="finite"):
        SuspensionDerivatives({"FL": {("x", "roll"): math.inf}}, source="t")


# ---------------------------------------------------------------- Maalej Table 6.2 (published)

# Columns 1 = FR, 2 = FL, 3 = RL, 4 = RR; SAE axes; inches and radians (digest part 2 §3.2).
TABLE_6_2 = {
    ("steer", "bounce"): (0.00102, -0.00102, -0.00102, 0.00102),
    ("steer", "roll"): (0.032, 0.032, 0.032, 0.032),
    ("steer", "yaw"): (0.999, 0.999, 0.999, 0.999),
    ("y", "bounce"): (0.0441, -0.0441, 0.01495, -0.01495),
    ("y", "yaw"): (63.098, 63.098, -62.922, -62.922),
    ("x", "bounce"): (-0.0189, -0.0189, -0.0184, -0.0184),
    ("x", "roll"): (-0.5994, 0.5996, 0.58514, -0.5848),
    ("x", "yaw"): (-31.72, 31.72, 31.72, -31.72),
}
COLUMNS = ("FR", "FL", "RL", "RR")
HALF_TRACK_IN, HALF_BASE_IN = 31.72, 63.0


@pytest.fixture(scope="module")
def maalej_table():
    sae = {w: {k: v[i] for k, v in TABLE_6_2.items()} for i, w in enumerate(COLUMNS)}
    return SuspensionDerivatives.from_sae(sae, length_unit="in", source="Maalej 1988, Table 6.2")


def test_maalej_table_yaw_identities_in_iso(maalej_table):
    T = maalej_table
    yC = {"FL": HALF_TRACK_IN * IN, "FR": -HALF_TRACK_IN * IN, "RL": HALF_TRACK_IN * IN, "RR": -HALF_TRACK_IN * IN}
    xC = {"FL": HALF_BASE_IN * IN, "FR": HALF_BASE_IN * IN, "RL": -HALF_BASE_IN * IN, "RR": -HALF_BASE_IN * IN}
    for w in COLUMNS:
        assert T.get("x", "yaw", w) == pytest.approx(-yC[w], rel=1e-12)              # printed to 4 digits
        assert T.get("y", "yaw", w) == pytest.approx(xC[w], rel=2e-3)               # 63.098 / 62.922 vs 63
        assert T.get("steer", "yaw", w) == pytest.approx(1.0, abs=1.5e-3)


def test_maalej_table_roll_identities_in_iso(maalej_table):
    """Roll-induced travel y' * bounce: dx/droll and dsteer/droll (ISO) from the bounce rows."""
    T = maalej_table
    for w in COLUMNS:
        yp = (1 if w in ("FL", "RL") else -1) * HALF_TRACK_IN * IN
        assert T.get("x", "roll", w) == pytest.approx(yp * T.get("x", "bounce", w), rel=3e-2)
        assert T.get("steer", "roll", w) == pytest.approx(yp * T.get("steer", "bounce", w), rel=3e-2)


def test_maalej_table_si_values(maalej_table):
    """Spot values of the conversion: SAE in/in -> ISO m/m keeps the magnitude and flips the sign of
    (x, bounce) (z down); in/rad -> m/rad scales by 0.0254."""
    T = maalej_table
    assert T.get("x", "bounce", "FR") == pytest.approx(0.0189)
    assert T.get("y", "bounce", "FR") == pytest.approx(0.0441)        # y and z both flip: sign kept
    assert T.get("steer", "bounce", "FR") == pytest.approx(0.00102 / IN)
    assert T.get("x", "yaw", "FR") == pytest.approx(31.72 * IN)


# --------------------------------------------------------------- wheel rate

def test_wheel_rate_is_the_derivative_of_the_wheel_force():
    """wheel_rate (k MR^2 + F dMR/ds, dMR/ds from the implicit second derivative) equals the
    numerical derivative of the vertical wheel force F MR along a fine sweep; F = preload + k (L0 - L)."""
    k, preload = 30e3, 4200.0
    g = geometry_from_dict(vehicle(dw_axle(spring_rate={"value": 30, "unit": "N/mm"},
                                           spring_preload={"value": preload, "unit": "N"})))
    c = parallel_travel(g, "front", travel=(-0.05, 0.05), n=1001)
    s, L, mr = c["travel_FL"], c["spring_length_FL"], c["spring_motion_ratio_FL"]
    force = preload + k * (L[c.design_index] - L)
    numeric = np.gradient(force * mr, s)
    np.testing.assert_allclose(c["wheel_rate_FL"][2:-2], numeric[2:-2], rtol=2e-6)
    # and MR is the spring compression per unit travel
    np.testing.assert_allclose(mr[2:-2], -np.gradient(L, s)[2:-2], rtol=1e-6)
    # a steering sweep holds the travel fixed: the wheel rate stays finite and near the design value
    st = steer_sweep(g, "front", rack=(-0.02, 0.02), n=5)
    assert np.all(np.isfinite(st["wheel_rate_FL"]))
    assert st.summary["wheel_rate_FL"] == pytest.approx(c.summary["wheel_rate_FL"], rel=1e-9)


# --------------------------------------------------------------- measured tables and fitted derivatives

def test_maalej_tables_load_in_iso_si():
    from camber.kinematics import maalej_derivative_table
    spmd = maalej_derivative_table("6.4")
    assert spmd.wheels == ["FL"]
    assert spmd.get("camber", "roll", "FL") == pytest.approx(0.903)               # rotation about x: sign kept
    assert spmd.get("y", "roll", "FL") == pytest.approx(36.207 * IN)              # SAE y right -> ISO y left
    assert spmd.get("camber", "bounce", "FL") == pytest.approx(-0.0062 / IN)      # SAE z down -> ISO bounce up
    assert spmd.get("steer", "bounce", "FL") == pytest.approx(0.0022 / IN)        # steer and bounce both flip
    t61 = maalej_derivative_table("6.1")
    # the thesis's own 2-D table obeys the roll identity dspring/droll = y' dspring/dbounce to 0.5 %,
    # with y' = +-31.75 in (half the 63.5 in track) on the left/right wheels
    for wheel, y in (("FL", 31.75 * IN), ("FR", -31.75 * IN)):
        ratio = t61.get("spring", "roll", wheel) / (y * t61.get("spring", "bounce", wheel))
        assert ratio == pytest.approx(1.0, abs=5e-3)
    with pytest.raises(CamberError, match="unknown Maalej table '6.3'"):
        maalej_derivative_table("6.3")


def test_fit_derivatives_from_a_simulated_rig_roll_test():
    """A quasi-static roll test (body rolled +-3 deg with the tyres on the ground, as on the SPMD)
    fitted by fit_derivatives gives the implicit-function derivatives back."""
    from camber.kinematics import fit_derivatives
    s = KinematicSuspension(geometry_from_dict(vehicle(dw_axle(camber=-0.5, toe=0.1))))
    cc = s.corner("FL")
    roll = np.radians(np.linspace(-3, 3, 13))
    P = cc.params(roll=roll)
    out = cc.outputs(cc.solve("ground", P), P)
    data = {"roll": roll, "camber_FL": out["inclination_ground"], "y_FL": out["contact_ground_y"],
            "steer_FL": out["steer_ground"], "spring_FL": out["spring_length"]}
    fitted = fit_derivatives(data, "roll", degree=5, source="simulated roll test")
    exact = suspension_derivatives(s)
    for q in ("camber", "y", "steer", "spring"):
        assert fitted.get(q, "roll", "FL") == pytest.approx(exact.get(q, "roll", "FL"), rel=1e-4, abs=1e-7)
    merged = fitted.merged(exact)
    assert merged.get("x", "yaw", "FL") == exact.get("x", "yaw", "FL")
    with pytest.raises(CamberError, match="no 'bounce' column"):
        fit_derivatives(data, "bounce")


# --------------------------------------------------------------- hardpoint sensitivity

@pytest.mark.parametrize("travel", [0.0, 0.04])
def test_hardpoint_sensitivity_equals_finite_differences_of_the_geometry(travel):
    """d(camber gain, bump steer, motion ratio, camber, toe)/d(hardpoint) by the implicit-function
    theorem equals re-reading the geometry with the hardpoint moved by +-0.1 mm and re-solving."""
    from camber.kinematics import hardpoint_sensitivity
    axle = dw_axle(camber=-0.5, toe=0.1)
    sens = hardpoint_sensitivity(geometry_from_dict(vehicle(axle)), "front", travel=travel)
    assert sens.corner == "FL" and "tie_rod_outer_z" in sens.coordinates and "cg_z" not in sens.coordinates
    h = 0.1                                                            # mm
    for point, c in (("tie_rod_outer", 2), ("upper_outer", 2), ("lower_front", 1), ("spring_lower", 1)):
        curves = []
        for step in (h, -h):
            pts = {k: list(v) for k, v in DW.items()}
            pts[point][c] += step
            g = geometry_from_dict(vehicle(dw_axle(camber=-0.5, toe=0.1, points=pts)))
            curves.append(parallel_travel(g, "front", travel=(travel - 0.01, travel + 0.01), n=3))
        i = sens.coordinates.index(f"{point}_{'xyz'[c]}")
        for quantity, column in (("camber_gain", "camber_gain_FL"), ("bump_steer", "bump_steer_FL"),
                                 ("spring_motion_ratio", "spring_motion_ratio_FL"), ("camber", "camber_FL"),
                                 ("toe", "toe_FL")):
            fd = (curves[0][column][1] - curves[1][column][1]) / (2 * h * 1e-3)
            assert sens.values[quantity][i] == pytest.approx(fd, rel=1e-5, abs=1e-7), (point, c, quantity)
    if travel == 0.0:                      # static angles are set by the file: moving a point keeps them
        assert np.allclose(sens.values["camber"], 0, atol=1e-12) and np.allclose(sens.values["toe"], 0, atol=1e-12)
    else:                                  # in bump the tie-rod height is what steers the wheel
        assert sens.largest("bump_steer", 2)[0][0] in ("tie_rod_inner_z", "tie_rod_outer_z")
