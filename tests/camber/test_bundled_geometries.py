"""The bundled suspension geometries (camber/data/geometry): they load, every analysis runs, and
their design values lie in the ranges they were designed for (camber/data/geometry/README.md).

The ranges are the engineering sanity checks of a bundled file: typical published values for the
kind of car each file describes.  maalej_2d must reproduce the digest's 2-D derivatives
(maalej1988_part1.md section 5.8) with the axis mapping documented in the file: the digest's
(y, z) are read as ISO (y left = outboard of the left corner, z up), no sign changes.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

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


# ---------------------------------------------------------- documented values, to the digits documented
#
# Every number camber/data/geometry/README.md quotes for the bundled files, pinned to the digits it is
# written with: |computed - documented| <= half a unit in the documented last digit.  Each row names the
# README text it comes from, and that text must be in the README, so the two cannot drift apart.

README = (Path(__file__).resolve().parents[2] / "camber" / "data" / "geometry" / "README.md").read_text()


def _end(c, column, end):
    v = c.display(column)[0]
    return float(v[0] if end == "first" else v[-1])


def _arm_length(susp, axle, arm):
    """A wishbone's length [mm]: distance of its ball joint from the line through its two body pivots."""
    pts = susp.geometry.axle(axle).left.points
    a, b, p = (np.asarray(pts[f"{arm}_{k}"], float) for k in ("front", "rear", "outer"))
    u = (b - a) / np.linalg.norm(b - a)
    v = p - a
    return 1e3 * float(np.linalg.norm(v - np.dot(v, u) * u))


def _rack_gain_deg_per_mm(c, wheel):
    return abs(float(c[f"rack_gain_{wheel}"][len(c[f"rack_gain_{wheel}"]) // 2])) * DEG / 1e3


def _camber_curve(c, column, fn):
    return float(fn(c.display(column)[0]))


def _max_abs_toe_change(c, column, within_mm):
    x, toe = c.display(c.x)[0], c.display(column)[0]
    return float(np.max(np.abs(toe[np.abs(x) <= within_mm] - design(c, column))))


#: (README text, documented value, function of (curves, susp) giving the computed value in the same units)
_P = ("sedan", "front", "parallel")
_R = ("sedan", "rear", "parallel")
_S = ("sedan", "front", "steer")
_M = ("macpherson", "front", "parallel")
_MS = ("macpherson", "front", "steer")
_MR = ("macpherson", "rear", "parallel")
_2D = ("maalej_2d", "front", "parallel")
DOCUMENTED = [
    # vehicle data
    ("| wheelbase | 2800 mm | 2600 mm |", "2800", lambda c, s: 1e3 * s["sedan"].geometry.wheelbase),
    ("| wheelbase | 2800 mm | 2600 mm |", "2600", lambda c, s: 1e3 * s["macpherson"].geometry.wheelbase),
    ("| 1579 / 1583 mm | 1505 / 1500 mm |", "1579", lambda c, s: 1e3 * s["sedan"].geometry.track("front")),
    ("| 1579 / 1583 mm | 1505 / 1500 mm |", "1583", lambda c, s: 1e3 * s["sedan"].geometry.track("rear")),
    ("| 1579 / 1583 mm | 1505 / 1500 mm |", "1505", lambda c, s: 1e3 * s["macpherson"].geometry.track("front")),
    ("| 1579 / 1583 mm | 1505 / 1500 mm |", "1500", lambda c, s: 1e3 * s["macpherson"].geometry.track("rear")),
    ("| loaded radius | 310 mm | 300 mm |", "310", lambda c, s: 1e3 * s["sedan"].geometry.axle("front").left.wheel_radius),
    ("| loaded radius | 310 mm | 300 mm |", "300",
     lambda c, s: 1e3 * s["macpherson"].geometry.axle("front").left.wheel_radius),
    ("x = -1260 mm (55/45 front/rear), h = 540 mm", "-1260", lambda c, s: 1e3 * s["sedan"].geometry.cg[0]),
    ("x = -1260 mm (55/45 front/rear), h = 540 mm", "55",
     lambda c, s: 100 * (1 + s["sedan"].geometry.cg[0] / s["sedan"].geometry.wheelbase)),
    ("x = -1260 mm (55/45 front/rear), h = 540 mm", "540", lambda c, s: 1e3 * s["sedan"].geometry.cg[2]),
    ("x = -1015 mm (61/39), h = 530 mm", "-1015", lambda c, s: 1e3 * s["macpherson"].geometry.cg[0]),
    ("x = -1015 mm (61/39), h = 530 mm", "61",
     lambda c, s: 100 * (1 + s["macpherson"].geometry.cg[0] / s["macpherson"].geometry.wheelbase)),
    ("x = -1015 mm (61/39), h = 530 mm", "530", lambda c, s: 1e3 * s["macpherson"].geometry.cg[2]),
    ("| brake front fraction | 0.67 | 0.70 |", "0.67", lambda c, s: s["sedan"].geometry.brake_front_fraction),
    ("| brake front fraction | 0.67 | 0.70 |", "0.70", lambda c, s: s["macpherson"].geometry.brake_front_fraction),
    ("| 57 N/mm, 5600 N | 24 N/mm, 3550 N |", "57", lambda c, s: 1e-3 * s["sedan"].geometry.axle("front").left.spring_rate),
    ("| 57 N/mm, 5600 N | 24 N/mm, 3550 N |", "5600", lambda c, s: s["sedan"].geometry.axle("front").left.spring_preload),
    ("| 57 N/mm, 5600 N | 24 N/mm, 3550 N |", "24",
     lambda c, s: 1e-3 * s["macpherson"].geometry.axle("front").left.spring_rate),
    ("| 57 N/mm, 5600 N | 24 N/mm, 3550 N |", "3550",
     lambda c, s: s["macpherson"].geometry.axle("front").left.spring_preload),
    ("| 60 N/mm, 4550 N | 40 N/mm, 3150 N |", "60", lambda c, s: 1e-3 * s["sedan"].geometry.axle("rear").left.spring_rate),
    ("| 60 N/mm, 4550 N | 40 N/mm, 3150 N |", "4550", lambda c, s: s["sedan"].geometry.axle("rear").left.spring_preload),
    ("| 60 N/mm, 4550 N | 40 N/mm, 3150 N |", "40",
     lambda c, s: 1e-3 * s["macpherson"].geometry.axle("rear").left.spring_rate),
    ("| 60 N/mm, 4550 N | 40 N/mm, 3150 N |", "3150",
     lambda c, s: s["macpherson"].geometry.axle("rear").left.spring_preload),
    # sedan front
    ("Upper arm 232 mm, lower arm 381 mm", "232", lambda c, s: _arm_length(s["sedan"], "front", "upper")),
    ("Upper arm 232 mm, lower arm 381 mm", "381", lambda c, s: _arm_length(s["sedan"], "front", "lower")),
    ("| static camber / toe | -0.80 deg / +0.05 deg |", "-0.80", lambda c, s: design(c[_P], "camber_FL")),
    ("| static camber / toe | -0.80 deg / +0.05 deg |", "0.05", lambda c, s: design(c[_P], "toe_FL")),
    ("| camber change at +80 mm / -80 mm | -2.01 / +0.64 deg |", "-2.01", lambda c, s: change(c[_P], "camber_FL", 80)),
    ("| camber change at +80 mm / -80 mm | -2.01 / +0.64 deg |", "0.64", lambda c, s: change(c[_P], "camber_FL", -80)),
    ("| camber gain at design | -0.0166 deg/mm |", "-0.0166", lambda c, s: design(c[_P], "camber_gain_FL") / 1e3),
    ("within +-0.001 deg (+0.045 / -0.031 deg at +-80 mm)", "0.045", lambda c, s: change(c[_P], "toe_FL", 80)),
    ("within +-0.001 deg (+0.045 / -0.031 deg at +-80 mm)", "-0.031", lambda c, s: change(c[_P], "toe_FL", -80)),
    ("| KPI | 11.0 deg | 8 ... 13 |", "11.0", lambda c, s: design(c[_P], "kpi_FL")),
    ("| caster | 5.0 deg | 3 ... 7 |", "5.0", lambda c, s: design(c[_P], "caster_FL")),
    ("| scrub radius | +22.0 mm |", "22.0", lambda c, s: design(c[_P], "scrub_radius_FL")),
    ("| mechanical trail | +22.3 mm |", "22.3", lambda c, s: design(c[_P], "trail_FL")),
    ("| roll-centre height | 90 mm | 40 ... 120 |", "90", lambda c, s: design(c[_P], "roll_centre_height")),
    ("| front-view instant centre | y = -2658 mm, z = 393 mm", "-2658", lambda c, s: design(c[_P], "ic_y_FL")),
    ("| front-view instant centre | y = -2658 mm, z = 393 mm", "393", lambda c, s: design(c[_P], "ic_z_FL")),
    ("(about 3.4 m inboard of the wheel)", "3.4", lambda c, s: (
        0.5 * s["sedan"].geometry.track("front") - c[_P]["ic_y_FL"][len(c[_P]["ic_y_FL"]) // 2])),
    ("| spring (= damper) motion ratio | 0.675 (0.665 ... 0.691 over +-80 mm)", "0.675",
     lambda c, s: design(c[_P], "spring_motion_ratio_FL")),
    ("| spring (= damper) motion ratio | 0.675 (0.665 ... 0.691 over +-80 mm)", "0.665",
     lambda c, s: _camber_curve(c[_P], "spring_motion_ratio_FL", np.min)),
    ("| spring (= damper) motion ratio | 0.675 (0.665 ... 0.691 over +-80 mm)", "0.691",
     lambda c, s: _camber_curve(c[_P], "spring_motion_ratio_FL", np.max)),
    ("| wheel rate | 25.2 N/mm |", "25.2", lambda c, s: design(c[_P], "wheel_rate_FL")),
    ("| anti-dive | 15.2 % |", "15.2", lambda c, s: design(c[_P], "anti_dive_FL")),
    ("| +38.6 / -30.9 deg (inner / outer wheel); 0.52 deg per mm", "38.6", lambda c, s: _end(c[_S], "steer_FL", "first")),
    ("| +38.6 / -30.9 deg (inner / outer wheel); 0.52 deg per mm", "-30.9", lambda c, s: _end(c[_S], "steer_FL", "last")),
    ("| +38.6 / -30.9 deg (inner / outer wheel); 0.52 deg per mm", "0.52", lambda c, s: _rack_gain_deg_per_mm(c[_S], "FL")),
    ("| Ackermann | 48 % (15 mm rack) ... 80 % (60 mm rack) |", "48", lambda c, s: at(c[_S], "ackermann", 15)),
    ("| Ackermann | 48 % (15 mm rack) ... 80 % (60 mm rack) |", "80", lambda c, s: at(c[_S], "ackermann", 60)),
    # sedan rear
    ("| static camber / toe | -1.20 deg / +0.15 deg |", "-1.20", lambda c, s: design(c[_R], "camber_RL")),
    ("| static camber / toe | -1.20 deg / +0.15 deg |", "0.15", lambda c, s: design(c[_R], "toe_RL")),
    ("| camber change at +80 mm / -80 mm | -1.99 / +0.85 deg |", "-1.99", lambda c, s: change(c[_R], "camber_RL", 80)),
    ("| camber change at +80 mm / -80 mm | -1.99 / +0.85 deg |", "0.85", lambda c, s: change(c[_R], "camber_RL", -80)),
    ("| toe change at +30 mm / -30 mm | +0.037 / -0.038 deg", "0.037", lambda c, s: change(c[_R], "toe_RL", 30)),
    ("| toe change at +30 mm / -30 mm | +0.037 / -0.038 deg", "-0.038", lambda c, s: change(c[_R], "toe_RL", -30)),
    ("| roll-centre height | 120 mm | 80 ... 180 |", "120", lambda c, s: design(c[_R], "roll_centre_height")),
    ("| spring motion ratio / damper motion ratio | 0.682 / 0.961 |", "0.682",
     lambda c, s: design(c[_R], "spring_motion_ratio_RL")),
    ("| spring motion ratio / damper motion ratio | 0.682 / 0.961 |", "0.961",
     lambda c, s: design(c[_R], "damper_motion_ratio_RL")),
    ("| wheel rate | 28.1 N/mm |", "28.1", lambda c, s: design(c[_R], "wheel_rate_RL")),
    ("| anti-squat / anti-lift (braking) | 40.0 % / 11.9 % |", "40.0", lambda c, s: design(c[_R], "anti_squat_RL")),
    ("| anti-squat / anti-lift (braking) | 40.0 % / 11.9 % |", "11.9", lambda c, s: design(c[_R], "anti_lift_braking_RL")),
    ("| 7.0 deg, -1.7 deg, -50 mm, -58 mm |", "7.0", lambda c, s: design(c[_R], "kpi_RL")),
    ("| 7.0 deg, -1.7 deg, -50 mm, -58 mm |", "-1.7", lambda c, s: design(c[_R], "caster_RL")),
    ("| 7.0 deg, -1.7 deg, -50 mm, -58 mm |", "-50", lambda c, s: design(c[_R], "scrub_radius_RL")),
    ("| 7.0 deg, -1.7 deg, -50 mm, -58 mm |", "-58", lambda c, s: design(c[_R], "trail_RL")),
    # macpherson front
    ("| static camber / toe | -0.50 deg / +0.05 deg |", "-0.50", lambda c, s: design(c[_M], "camber_FL")),
    ("| static camber / toe | -0.50 deg / +0.05 deg |", "0.05", lambda c, s: design(c[_M], "toe_FL")),
    ("| camber change at +80 mm / -80 mm | -1.22 / +2.39 deg |", "-1.22", lambda c, s: change(c[_M], "camber_FL", 80)),
    ("| camber change at +80 mm / -80 mm | -1.22 / +2.39 deg |", "2.39", lambda c, s: change(c[_M], "camber_FL", -80)),
    ("within +-0.002 deg (-0.11 / +0.11 deg at +-80 mm)", "-0.11", lambda c, s: change(c[_M], "toe_FL", 80)),
    ("within +-0.002 deg (-0.11 / +0.11 deg at +-80 mm)", "0.11", lambda c, s: change(c[_M], "toe_FL", -80)),
    ("| KPI | 13.0 deg | 11 ... 15 |", "13.0", lambda c, s: design(c[_M], "kpi_FL")),
    ("| caster | 4.0 deg | 2 ... 6 |", "4.0", lambda c, s: design(c[_M], "caster_FL")),
    ("| scrub radius | +9.9 mm |", "9.9", lambda c, s: design(c[_M], "scrub_radius_FL")),
    ("| mechanical trail | +16.3 mm |", "16.3", lambda c, s: design(c[_M], "trail_FL")),
    ("| roll-centre height | 80 mm | 30 ... 120 |", "80", lambda c, s: design(c[_M], "roll_centre_height")),
    ("| spring (= damper) motion ratio | 0.945 (0.90 ... 1.01 over +-80 mm)", "0.945",
     lambda c, s: design(c[_M], "spring_motion_ratio_FL")),
    ("| spring (= damper) motion ratio | 0.945 (0.90 ... 1.01 over +-80 mm)", "0.90",
     lambda c, s: _camber_curve(c[_M], "spring_motion_ratio_FL", np.min)),
    ("| spring (= damper) motion ratio | 0.945 (0.90 ... 1.01 over +-80 mm)", "1.01",
     lambda c, s: _camber_curve(c[_M], "spring_motion_ratio_FL", np.max)),
    ("| anti-dive / anti-lift (traction) | 11.0 % / -2.0 % |", "11.0", lambda c, s: design(c[_M], "anti_dive_FL")),
    ("| anti-dive / anti-lift (traction) | 11.0 % / -2.0 % |", "-2.0", lambda c, s: design(c[_M], "anti_lift_traction_FL")),
    ("| +34.0 / -29.3 deg (inner / outer wheel); 0.49 deg per mm", "34.0", lambda c, s: _end(c[_MS], "steer_FL", "first")),
    ("| +34.0 / -29.3 deg (inner / outer wheel); 0.49 deg per mm", "-29.3", lambda c, s: _end(c[_MS], "steer_FL", "last")),
    ("| +34.0 / -29.3 deg (inner / outer wheel); 0.49 deg per mm", "0.49", lambda c, s: _rack_gain_deg_per_mm(c[_MS], "FL")),
    ("| Ackermann | 37 % (15 mm rack) ... 59 % (60 mm rack) |", "37", lambda c, s: at(c[_MS], "ackermann", 15)),
    ("| Ackermann | 37 % (15 mm rack) ... 59 % (60 mm rack) |", "59", lambda c, s: at(c[_MS], "ackermann", 60)),
    # macpherson rear
    ("camber -1.0 deg (-2.0 deg change at +80 mm)", "-1.0", lambda c, s: design(c[_MR], "camber_RL")),
    ("camber -1.0 deg (-2.0 deg change at +80 mm)", "-2.0", lambda c, s: change(c[_MR], "camber_RL", 80)),
    ("toe-in +0.03 deg at +30 mm, roll centre 110 mm", "0.03", lambda c, s: change(c[_MR], "toe_RL", 30)),
    ("toe-in +0.03 deg at +30 mm, roll centre 110 mm", "110", lambda c, s: design(c[_MR], "roll_centre_height")),
    ("spring motion ratio 0.685, anti-lift in braking\n14 %", "0.685", lambda c, s: design(c[_MR], "spring_motion_ratio_RL")),
    ("spring motion ratio 0.685, anti-lift in braking\n14 %", "14", lambda c, s: design(c[_MR], "anti_lift_braking_RL")),
    # maalej_2d
    ("design camber gain +0.082 rad/m (+0.0021 rad/in)", "0.082",
     lambda c, s: float(c[_2D]["camber_gain_FL"][len(c[_2D]["camber_gain_FL"]) // 2])),
    ("design camber gain +0.082 rad/m (+0.0021 rad/in)", "0.0021",
     lambda c, s: float(c[_2D]["camber_gain_FL"][len(c[_2D]["camber_gain_FL"]) // 2]) * IN),
    ("KPI 8.1 deg, scrub radius 40 mm (1.57 in), roll centre 35 mm (1.38 in)", "8.1", lambda c, s: design(c[_2D], "kpi_FL")),
    ("KPI 8.1 deg, scrub radius 40 mm (1.57 in), roll centre 35 mm (1.38 in)", "40",
     lambda c, s: design(c[_2D], "scrub_radius_FL")),
    ("KPI 8.1 deg, scrub radius 40 mm (1.57 in), roll centre 35 mm (1.38 in)", "1.57",
     lambda c, s: design(c[_2D], "scrub_radius_FL") / 25.4),
    ("KPI 8.1 deg, scrub radius 40 mm (1.57 in), roll centre 35 mm (1.38 in)", "35",
     lambda c, s: design(c[_2D], "roll_centre_height")),
    ("KPI 8.1 deg, scrub radius 40 mm (1.57 in), roll centre 35 mm (1.38 in)", "1.38",
     lambda c, s: design(c[_2D], "roll_centre_height") / 25.4),
    ("* spring motion ratio 0.592.", "0.592", lambda c, s: design(c[_2D], "spring_motion_ratio_FL")),
]

#: the "camber FL" column of the README's Maalej 2-D table (in and rad), to its digits
MAALEJ_2D_CAMBER_COLUMN = {("y", "bounce"): "-0.0510417", ("y", "roll"): "18.621875", ("camber", "bounce"): "0.0020833",
                           ("camber", "roll"): "1.056250", ("spring", "bounce"): "0.5923870",
                           ("spring", "roll"): "15.994448"}


def _half_unit(text: str) -> float:
    return 0.5 * 10.0 ** -(len(text.split(".")[1]) if "." in text else 0)


def test_documented_rows_are_in_the_readme():
    for snippet, value, _ in DOCUMENTED:
        assert snippet in README, f"camber/data/geometry/README.md no longer says: {snippet!r}"
        assert re.search(rf"(?<![\d.]){re.escape(value.lstrip('-'))}(?![\d])", snippet), (snippet, value)


@pytest.mark.parametrize("row", range(len(DOCUMENTED)), ids=lambda i: f"{i:02d}-{DOCUMENTED[i][1]}")
def test_documented_design_values_to_their_digits(curves, susp, row):
    snippet, value, compute = DOCUMENTED[row]
    got = compute(curves, susp)
    assert abs(got - float(value)) <= _half_unit(value) * (1 + 1e-9), \
        f"README says {value} ({snippet!r}); camber computes {got:.6g}"


def test_maalej_2d_table_camber_column_to_its_digits(derivs):
    d = derivs["maalej_2d"]
    for (q, m), text in MAALEJ_2D_CAMBER_COLUMN.items():
        row = [line for line in README.splitlines() if line.startswith(f"| d{q}/d{m} |")]
        assert row and row[0].rstrip(" |").endswith(text), (q, m, row)
        assert abs(_inches(q, m, d.get(q, m, "FL")) - float(text)) <= _half_unit(text) * (1 + 1e-9), (q, m)
