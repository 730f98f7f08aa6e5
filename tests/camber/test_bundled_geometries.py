"""The bundled suspension geometries (camber/data/geometry): they load, every analysis runs, and
their design values lie in the ranges they were designed for (camber/data/geometry/README.md).

The ranges are the engineering sanity checks of a bundled file: typical published values for the
kind of car each file describes.  maalej_2d must reproduce the digest's 2-D derivatives
(maalej1988_part1.md section 5.8) with the axis mapping documented in the file: the digest's
(y, z) are read as ISO (y left = outboard of the left corner, z up), no sign changes.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from camber.kinematics import (KinematicSuspension, bundled_geometries, bundled_geometry, opposite_travel,
                               parallel_travel, steer_sweep, suspension_derivatives)
from camber.symbolic.errors import CamberError

DEG = 180 / math.pi
IN = 0.0254
BUNDLED = ("sedan", "macpherson", "maalej_2d")


@pytest.fixture(scope="module")
def susp():
    return {name: KinematicSuspension(name) for name in BUNDLED}


@pytest.fixture(scope="module")
def curves(susp):
    """All sweeps over their default ranges (parallel +-80 mm, opposite +-60 mm, rack +-60 mm)."""
    out = {}
    for name, s in susp.items():
        for axle in s.geometry.axles:
            out[name, axle, "parallel"] = parallel_travel(s, axle)
            out[name, axle, "opposite"] = opposite_travel(s, axle)
            if s.geometry.axle(axle).left.steered:
                out[name, axle, "steer"] = steer_sweep(s, axle)
    return out


@pytest.fixture(scope="module")
def derivs(susp):
    return {name: suspension_derivatives(s) for name, s in susp.items()}


def at(c, column, x_mm):
    """A column (display units) at the sweep value x (display units) by interpolation."""
    values, _ = c.display(column)
    return float(np.interp(x_mm, c.display(c.x)[0], values))


def design(c, column):
    """Design value in display units (deg, mm, %)."""
    values, _ = c.display(column)
    return float(values[len(values) // 2])


def change(c, column, x_mm):
    return at(c, column, x_mm) - design(c, column)


# --------------------------------------------------------------------------------- loading

def test_every_bundled_file_is_listed_and_loads(susp):
    assert set(BUNDLED) <= set(bundled_geometries())
    for name in BUNDLED:
        path = bundled_geometry(name)
        assert path.name == f"{name}.toml" and path.exists()
        g = susp[name].geometry
        assert g.source and g.cg is not None
    assert (bundled_geometry("sedan").parent / "README.md").exists()


def test_axles_and_types(susp):
    kinds = {name: {a: s.geometry.axle(a).kind.name for a in s.geometry.axles} for name, s in susp.items()}
    assert kinds["sedan"] == {"front": "double_wishbone", "rear": "multilink"}
    assert kinds["macpherson"] == {"front": "macpherson", "rear": "double_wishbone"}
    assert kinds["maalej_2d"] == {"front": "double_wishbone_2d"}
    g = susp["sedan"].geometry
    assert g.axle("front").left.steered and not g.axle("rear").left.steered
    assert not susp["macpherson"].geometry.axle("rear").left.steered


def test_sedan_vehicle_data(susp):
    g = susp["sedan"].geometry
    assert 2.75 <= g.wheelbase <= 2.85
    assert 1.55 <= g.track("front") <= 1.60 and 1.55 <= g.track("rear") <= 1.60
    assert 0.52 <= g.cg[2] <= 0.56
    assert 0.65 <= g.brake_front_fraction <= 0.70 and g.drive_front_fraction in (0.0, 1.0)
    for c in g.corners:
        assert c.wheel_radius == pytest.approx(0.31)
    # origin below the front-axle centre: front wheel centres at x = 0, rear axle at x = -wheelbase
    assert g.axle("front").left.points["wheel_centre"][0] == 0.0
    assert g.axle("rear").left.points["wheel_centre"][0] == pytest.approx(-g.wheelbase, abs=1e-4)
    assert g.axle("front").left.spring_rate > 0 and g.axle("front").left.spring_preload > 0


# ------------------------------------------------------------------------------ analyses run

def test_every_analysis_runs_over_its_default_range(susp, curves, derivs):
    for name, s in susp.items():
        for axle in s.geometry.axles:
            w = s.geometry.axle(axle).left.label
            p = curves[name, axle, "parallel"]
            assert p.display(f"travel_{w}")[0][[0, -1]] == pytest.approx([-80, 80])
            o = curves[name, axle, "opposite"]
            assert o.display(f"travel_{w}")[0][[0, -1]] == pytest.approx([-60, 60])
            for c in (p, o):
                assert all(np.all(np.isfinite(c[k])) for k in c.columns
                           if k.startswith(("camber_", "toe_", "spring_length", "roll_centre_height")))
        assert set(derivs[name].wheels) == {c.label for c in s.geometry.corners}
    with pytest.raises(CamberError, match="not steered"):
        steer_sweep(susp["maalej_2d"], "front")
    with pytest.raises(CamberError, match="not steered"):
        steer_sweep(susp["sedan"], "rear")


@pytest.mark.parametrize("name", ["sedan", "macpherson"])
def test_steering_reaches_30_to_40_degrees(curves, name):
    c = curves[name, "front", "steer"]
    assert c.display("rack")[0][[0, -1]] == pytest.approx([-60, 60])
    for w in ("FL", "FR"):
        steer = c.display(f"steer_{w}")[0]
        assert np.all(np.isfinite(steer))
        assert np.all(np.diff(steer) < 0)                 # monotonic (rack behind the axle)
        assert 28 <= min(abs(steer[0]), abs(steer[-1])) and max(abs(steer[0]), abs(steer[-1])) <= 40
    # the geometry lies between parallel steer and full Ackermann over the whole sweep (steer measured
    # from straight ahead, so the static toe does not enter); undefined within 1 deg of straight ahead
    ack, unit = c.display("ackermann")
    rack = c.display("rack")[0]
    assert unit == "pct"
    defined = np.isfinite(ack)
    assert defined[np.abs(rack) >= 15].all()
    assert np.all((ack[defined] > 20) & (ack[defined] < 100))
    left, right = c.display("steer_FL")[0], c.display("steer_FR")[0]
    assert left[0] > right[0] > 0                           # full left lock: the inner (left) wheel steers more


# ------------------------------------------------------------------------- design values

def test_sedan_front_design_values(curves):
    c = curves["sedan", "front", "parallel"]
    assert -1.5 <= design(c, "camber_FL") <= -0.5
    assert abs(design(c, "toe_FL")) <= 0.2
    assert -2.5 <= change(c, "camber_FL", 80) <= -1.5
    assert c["camber_gain_FL"][len(c["camber_gain_FL"]) // 2] < 0
    assert 8 <= design(c, "kpi_FL") <= 13
    assert 3 <= design(c, "caster_FL") <= 7
    assert -10 <= design(c, "scrub_radius_FL") <= 30
    assert 10 <= design(c, "trail_FL") <= 35
    for x in (-30, -15, 15, 30):
        assert abs(change(c, "toe_FL", x)) < 0.1
    assert 40 <= design(c, "roll_centre_height") <= 120
    assert 0.6 <= design(c, "spring_motion_ratio_FL") <= 0.95
    assert 5 <= design(c, "anti_dive_FL") <= 30


def test_sedan_rear_design_values(curves):
    c = curves["sedan", "rear", "parallel"]
    assert -1.5 <= design(c, "camber_RL") <= -0.5
    assert abs(design(c, "toe_RL")) <= 0.3
    assert change(c, "camber_RL", 80) < 0 and change(c, "camber_RL", -80) > 0
    assert 80 <= design(c, "roll_centre_height") <= 180
    assert -0.02 <= change(c, "toe_RL", 30) <= 0.1                # slight toe-in in bump, or about zero
    assert abs(change(c, "toe_RL", -30)) <= 0.1
    assert 20 <= design(c, "anti_squat_RL") <= 70
    assert 0.6 <= design(c, "spring_motion_ratio_RL") <= 1.0


def test_macpherson_design_values(curves):
    c = curves["macpherson", "front", "parallel"]
    assert 11 <= design(c, "kpi_FL") <= 15
    assert 2 <= design(c, "caster_FL") <= 6
    assert -10 <= design(c, "scrub_radius_FL") <= 20
    assert 30 <= design(c, "roll_centre_height") <= 120
    assert change(c, "camber_FL", 80) < 0
    assert design(c, "trail_FL") > 0
    for x in (-30, 30):
        assert abs(change(c, "toe_FL", x)) < 0.1
    assert 0.6 <= design(c, "spring_motion_ratio_FL") <= 1.05
    assert 0 < design(c, "anti_dive_FL") <= 30
    r = curves["macpherson", "rear", "parallel"]
    assert change(r, "camber_RL", 80) < 0
    assert 30 <= design(r, "roll_centre_height") <= 180


# ------------------------------------------------------------------------------ Maalej 2-D

#: digest section 5.8, 2-D: inches and radians, in the digest's (y, z) frame = ISO for the left wheel
MAALEJ_2D = {("y", "bounce"): -0.051042, ("y", "roll"): 18.621875, ("camber", "bounce"): 0.002083,
             ("camber", "roll"): 1.056250, ("spring", "bounce"): 0.592387, ("spring", "roll"): 15.994448}


def _inches(q, m, value):
    """SI derivative -> the digest's units (lengths in inches)."""
    return value * ((1 / IN) if q in ("y", "spring") else 1.0) / ((1 / IN) if m == "bounce" else 1.0)


def test_maalej_2d_derivatives_match_the_digest(derivs):
    d = derivs["maalej_2d"]
    for (q, m), expected in MAALEJ_2D.items():
        assert _inches(q, m, d.get(q, m, "FL")) == pytest.approx(expected, abs=1e-5), (q, m)


def test_maalej_2d_geometry_as_documented(susp):
    g = susp["maalej_2d"].geometry
    pts = {k: (v[1] / IN, v[2] / IN) for k, v in g.axle("front").left.points.items()}
    assert pts["upper_inner"] == pytest.approx((12, 5)) and pts["upper_outer"] == pytest.approx((22, 4))
    assert pts["lower_inner"] == pytest.approx((10, -9)) and pts["lower_outer"] == pytest.approx((24, -10))
    assert pts["spring_lower"] == pytest.approx((18.4, -9.6)) and pts["spring_upper"] == pytest.approx((16, 8))
    corner = g.axle("front").left
    assert pts["wheel_centre"][1] - corner.wheel_radius / IN == pytest.approx(-20)   # O' at z = -20 in
    assert g.cg == (0.0, 0.0, 0.0)


# -------------------------------------------------------------------------------- mirroring

#: sign of a derivative on the right wheel relative to the left (mirror y -> -y)
_Q_MIRROR = {"x": 1, "y": -1, "z": 1, "camber": -1, "steer": -1, "spring": 1, "damper": 1}
_M_MIRROR = {"bounce": 1, "roll": -1, "pitch": 1, "yaw": -1}


@pytest.mark.parametrize("name", BUNDLED)
def test_right_corner_mirrors_left(susp, curves, derivs, name):
    s = susp[name]
    for axle in s.geometry.axles:
        a = s.geometry.axle(axle)
        l, r = a.left.label, a.right.label
        p = curves[name, axle, "parallel"]
        for col in ("camber", "toe", "camber_gain", "bump_steer", "spring_length", "kpi", "scrub_radius",
                    "half_track_change", "spring_motion_ratio"):
            if f"{col}_{l}" in p.columns:
                np.testing.assert_allclose(p[f"{col}_{r}"], p[f"{col}_{l}"], atol=1e-10, err_msg=col)
        np.testing.assert_allclose(p[f"ic_y_{r}"], -p[f"ic_y_{l}"], atol=1e-9)
        np.testing.assert_allclose(p["roll_centre_y"], 0.0, atol=1e-9)
        o = curves[name, axle, "opposite"]                # left at +t, right at -t
        for col in ("camber", "toe", "spring_length"):
            if f"{col}_{l}" in o.columns:
                np.testing.assert_allclose(o[f"{col}_{r}"], o[f"{col}_{l}"][::-1], atol=1e-10, err_msg=col)
        if (name, axle, "steer") in curves:
            st = curves[name, axle, "steer"]
            np.testing.assert_allclose(st[f"steer_{r}"], -st[f"steer_{l}"][::-1], atol=1e-10)
        d = derivs[name]
        for (q, m), v in d.values[l].items():
            assert d.get(q, m, r) == pytest.approx(_Q_MIRROR[q] * _M_MIRROR[m] * v, abs=1e-10), (q, m)
