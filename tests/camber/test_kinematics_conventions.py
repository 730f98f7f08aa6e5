"""Conventions settled in review: the roll centre in roll, body-relative derivatives, 2-D axles,
percent columns, end-of-travel warnings."""

from __future__ import annotations

import tomllib
import warnings

import numpy as np
import pytest

from camber.kinematics import (KinematicSuspension, bundled_geometry, opposite_travel, parallel_travel,
                               suspension_derivatives)
from camber.symbolic.errors import CamberError, CamberWarning
from camber.symbolic.kinematics import geometry_from_dict


@pytest.fixture(scope="module")
def sedan():
    return KinematicSuspension("sedan")


def test_roll_centre_in_roll_is_measured_from_the_ground_line(sedan):
    """In opposite travel the ground is the line through the two contact points; the roll centre's
    height is its perpendicular distance from that line (recomputed here from the contact points and
    the axle's crossing point in body axes)."""
    c = opposite_travel(sedan, "front", travel=(-0.06, 0.06), n=7)
    cl, cr = sedan.axle_corners("front")
    t = np.linspace(-0.06, 0.06, 7)
    Pl, Pr = cl.params(travel=t), cr.params(travel=-t)
    ol, orr = cl.outputs(cl.solve("rig", Pl), Pl), cr.outputs(cr.solve("rig", Pr), Pr)
    for j in range(7):
        L = np.array([ol["contact_y"][j], ol["contact_z"][j]])
        R = np.array([orr["contact_y"][j], orr["contact_z"][j]])
        g = (L - R) / np.linalg.norm(L - R)                      # along the ground, to the left
        n = np.array([-g[1], g[0]])                              # normal, upward
        mid = 0.5 * (L + R)
        rc = mid + c["roll_centre_y"][j] * g + c["roll_centre_height"][j] * n
        # rc lies on both contact-point lines: perpendicular to each contact point's velocity
        for side, P, cc, out in (("L", Pl, cl, ol), ("R", Pr, cr, orr)):
            C = L if side == "L" else R
            _, d = cc.derivatives("rig", cc.solve("rig", P[:, j:j + 1]), P[:, j:j + 1])
            # the knuckle point at C moves with v_W + omega x (C - W), omega from dR/dtravel R^T
            W3 = np.array([out[f"wheel_centre_{a}"][j] for a in "xyz"])
            C3 = np.array([out[f"contact_{a}"][j] for a in "xyz"])
            R_ = np.array([[out[f"R{a}{b}"][j] for b in range(3)] for a in range(3)])
            dR = np.array([[d[f"R{a}{b}"][0, 0] for b in range(3)] for a in range(3)])
            Om = dR @ R_.T
            w = np.array([Om[2, 1], Om[0, 2], Om[1, 0]])
            v3 = np.array([d[f"wheel_centre_{a}"][0, 0] for a in "xyz"]) + np.cross(w, C3 - W3)
            v = v3[1:]
            assert abs(np.dot(rc - C, v)) < 1e-9 * np.linalg.norm(rc - C) * np.linalg.norm(v)
    # level body: the old and the new definitions coincide (height above the ground, on the centre line)
    i0 = c.design_index
    p = parallel_travel(sedan, "front", n=5)
    assert c["roll_centre_height"][i0] == pytest.approx(p.summary["roll_centre_height"], abs=1e-12)
    assert c["roll_centre_y"][i0] == pytest.approx(0.0, abs=1e-12)
    # symmetric geometry: the height is even in roll, the position along the ground odd
    np.testing.assert_allclose(c["roll_centre_height"], c["roll_centre_height"][::-1], atol=1e-10)
    np.testing.assert_allclose(c["roll_centre_y"], -c["roll_centre_y"][::-1], atol=1e-10)


def test_relative_to_body_removes_the_rigid_motion(sedan):
    """Body-relative derivatives: d steer/d yaw = 0, d x/d yaw = d y/d yaw = 0, and for roll the
    suspension's own part only, y' d./d bounce (Maalej's roll identity, exact for a wheel with zero
    static toe; the sedan has 0.05 deg, so to R sin(toe) accuracy)."""
    table = suspension_derivatives(sedan)
    rel = table.relative_to_body()
    assert rel.relative and rel.relative_to_body() is rel
    for w in rel.wheels:
        for q in ("x", "y", "steer", "camber"):
            assert abs(rel.get(q, "yaw", w)) < 1e-12, (q, w)
        for q in ("z", "spring", "damper"):                              # already body-relative
            for m in ("bounce", "roll", "pitch", "yaw"):
                assert rel.get(q, m, w) == table.get(q, m, w)
        yp = table.contact[w][1]
        for q in ("y", "camber", "z", "spring"):
            assert rel.get(q, "roll", w) == pytest.approx(yp * rel.get(q, "bounce", w), abs=2e-3), (q, w)
    measured = suspension_derivatives(sedan)
    measured.contact = {}
    with pytest.raises(CamberError, match="relative_to_body needs the contact points of FL"):
        measured.relative_to_body()
    with pytest.raises(CamberError, match="cannot merge a body-relative table"):
        rel.merged(table)


def test_two_dimensional_axles_sit_at_their_axle_x():
    data = tomllib.loads(bundled_geometry("maalej_2d").read_text())
    data["rear"] = dict(data["front"], axle_x=-126.0)
    data["vehicle"]["cg"] = [-63.0, 0.0, 0.0]
    g = geometry_from_dict(data, name="two_2d")
    assert g.wheelbase == pytest.approx(126 * 0.0254)
    table = suspension_derivatives(g)
    assert [n for n, _, _ in table.rows()] == ["dy/dbounce", "dy/droll", "dz/dbounce", "dz/droll", "dcamber/dbounce",
                                               "dcamber/droll", "dspring/dbounce", "dspring/droll"]
    for q in ("y", "camber", "spring"):                                   # the same suspension front and rear
        assert table.get(q, "roll", "RL") == pytest.approx(table.get(q, "roll", "FL"), rel=1e-12)
    c = parallel_travel(g, "rear", n=5)
    assert not any(k.startswith(("toe_", "steer_", "bump_steer_", "wheelbase_change_")) for k in c.columns)
    bad = dict(data, rear=dict(data["front"], axle_x=0.0))
    with pytest.raises(CamberError, match=r"\[rear\] axle_x must be behind"):
        geometry_from_dict(bad, name="two_2d")
    sedan = tomllib.loads(bundled_geometry("sedan").read_text())
    sedan["front"]["axle_x"] = 0.0
    with pytest.raises(CamberError, match="axle_x: only a double_wishbone_2d axle takes it"):
        geometry_from_dict(sedan, name="sedan")


def test_percent_columns_are_fractions_shown_in_percent(sedan):
    c = parallel_travel(sedan, "rear", n=5)
    assert c.units["anti_squat_RL"] == ""                                 # SI: dimensionless
    shown, unit = c.display("anti_squat_RL")
    assert unit == "pct" and shown[c.design_index] == pytest.approx(100 * c["anti_squat_RL"][c.design_index])
    assert c.header("anti_squat_RL") == "anti_squat_RL_pct"
    assert steer_sweep_units(sedan) == ("", "pct")
    assert 0.2 < c.summary["anti_squat_RL"] < 0.7
    # rear-wheel drive: the undriven front has no traction anti-lift column
    assert "anti_lift_traction_FL" not in parallel_travel(sedan, "front", n=5).columns


def test_a_sweep_into_the_end_of_travel_warns(sedan):
    with warnings.catch_warnings():
        warnings.simplefilter("error", CamberWarning)
        parallel_travel(sedan, "front", n=9)                               # the default range is quiet
    with pytest.warns(CamberWarning, match=r"near the end of its travel at travel -0.2 m") as record:
        parallel_travel(sedan, "front", travel=(-0.2, 0.08), n=15)
    assert sorted(str(r.message).split(": ")[1].split(" ")[1] for r in record) == ["(left)", "(right)"]
    with pytest.raises(CamberError, match="cannot reach travel"):
        parallel_travel(sedan, "front", travel=(-0.25, 0.08), n=15)


def steer_sweep_units(sedan):
    from camber.kinematics import steer_sweep
    c = steer_sweep(sedan, "front", n=5)
    return c.units["ackermann"], c.display("ackermann")[1]
