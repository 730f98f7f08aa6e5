"""The suspension geometry TOML reader (camber.symbolic.kinematics.geometry).

Units, left/right mirroring, the static camber/toe sign conventions (checked both on the design
spin axis and on the compiled ``camber``/``toe`` outputs of FL and FR), and every error path: a
one-line CamberError naming the file and the key or point at fault.
"""

from __future__ import annotations

import copy
import math
import subprocess
import sys

import numpy as np
import pytest

from camber.symbolic.errors import CamberError
from camber.symbolic.kinematics import (KinematicCorner, design_contact_point, design_spin_axis,
                                        geometry_from_dict, load_geometry)

FILE = "car.toml"

# The sample double wishbone (mm, ISO 8855, left corner).
DW_POINTS = {
    "lower_front": [200, 350, 150], "lower_rear": [-200, 350, 170], "lower_outer": [0, 720, 140],
    "upper_front": [150, 450, 520], "upper_rear": [-150, 450, 530], "upper_outer": [-10, 660, 540],
    "tie_rod_inner": [-120, 330, 200], "tie_rod_outer": [-130, 700, 190], "wheel_centre": [0, 780, 310],
    "spring_lower": [0, 600, 170], "spring_upper": [0, 560, 600],
}

MP_POINTS = {
    "lower_front": [200, 380, 120], "lower_rear": [-150, 400, 130], "lower_outer": [0, 720, 110],
    "tie_rod_inner": [-150, 360, 180], "tie_rod_outer": [-140, 690, 170], "strut_top": [-30, 560, 720],
    "strut_lower": [-15, 620, 400], "wheel_centre": [0, 780, 310],
}


def dw_data(unit: str = "mm", scale: float = 1.0, **front) -> dict:
    """A one-axle double-wishbone geometry table; coordinates in mm divided by ``scale``."""
    pts = {k: [c / scale for c in v] for k, v in DW_POINTS.items()}
    axle = {"type": "double_wishbone", "wheel_radius": 310 / scale, "camber_deg": 0.0, "toe_deg": 0.0,
            "hardpoints": pts}
    axle.update(front)
    return {"geometry": {"name": "test", "source": "made up for tests", "length_unit": unit},
            "vehicle": {"cg": [-1300 / scale, 0, 550 / scale], "brake_front_fraction": 0.65},
            "front": axle}


# --------------------------------------------------------------------------- a tiny TOML writer

def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_value(x)}" for k, x in v.items()) + " }"
    return repr(float(v)) if isinstance(v, float) else str(v)


def to_toml(data: dict, prefix: str = "") -> str:
    """TOML for nested tables of scalars, lists and inline ``{value, unit}`` tables."""
    lines, subtables = [], []
    for key, value in data.items():
        if isinstance(value, dict) and not ("value" in value and "unit" in value):
            subtables.append((key, value))
        else:
            lines.append(f"{key} = {_value(value)}")
    text = "\n".join(lines) + ("\n" if lines else "")
    for key, value in subtables:
        name = f"{prefix}.{key}" if prefix else key
        text += f"\n[{name}]\n" + to_toml(value, name)
    return text


def write(tmp_path, data: dict | str, name: str = FILE):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else to_toml(data), encoding="utf-8")
    return path


def load_error(tmp_path, data) -> str:
    """The message of the CamberError that loading ``data`` from a file raises (checked one line)."""
    path = write(tmp_path, data)
    with pytest.raises(CamberError) as info:
        load_geometry(path)
    msg = str(info.value)
    assert "\n" not in msg, msg
    assert msg.startswith(str(path) + ":"), msg          # the path as given, not its basename
    return msg


# ------------------------------------------------------------------------------------- reading

def test_toml_writer_round_trips_the_sample(tmp_path):
    g = load_geometry(write(tmp_path, dw_data()))
    assert g.name == "test" and g.source == "made up for tests" and g.label == FILE
    assert set(g.axles) == {"front"}
    assert [c.label for c in g.corners] == ["FL", "FR"]
    assert g.brake_front_fraction == 0.65 and g.drive_front_fraction is None


@pytest.mark.parametrize("unit, scale", [("mm", 1.0), ("m", 1000.0), ("in", 25.4), ("cm", 10.0)])
def test_length_units_convert_to_metres(tmp_path, unit, scale):
    g = load_geometry(write(tmp_path, dw_data(unit, scale)))
    fl = g.axles["front"].left
    for name, mm in DW_POINTS.items():
        np.testing.assert_allclose(fl.points[name], np.array(mm) / 1000.0, rtol=1e-12, atol=1e-15)
    assert fl.wheel_radius == pytest.approx(0.310, rel=1e-12)
    np.testing.assert_allclose(g.cg, [-1.3, 0.0, 0.55], rtol=1e-12)
    # the track follows the contact points (zero camber: right below the wheel centres)
    assert g.track("front") == pytest.approx(2 * 0.780, rel=1e-12)


def test_length_unit_defaults_to_metres():
    data = dw_data("m", 1000.0)
    del data["geometry"]["length_unit"]
    g = geometry_from_dict(data)
    assert g.axles["front"].left.points["wheel_centre"] == pytest.approx((0.0, 0.78, 0.31))


def test_inch_file_gives_exact_inch_values(tmp_path):
    data = dw_data("in", 25.4)
    data["front"]["hardpoints"]["wheel_centre"] = [0.0, 31.72, 12.0]
    g = load_geometry(write(tmp_path, data))
    assert g.axles["front"].left.points["wheel_centre"] == pytest.approx((0.0, 31.72 * 0.0254, 12 * 0.0254),
                                                                          rel=1e-14)


def test_quantities_with_units(tmp_path):
    data = dw_data(spring_rate={"value": 30.0, "unit": "N/mm"}, spring_preload={"value": 1.0, "unit": "kN"})
    c = load_geometry(write(tmp_path, data)).axles["front"].left
    assert c.spring_rate == pytest.approx(30e3)
    assert c.spring_preload == pytest.approx(1e3)


def test_right_corner_is_the_mirror_image():
    g = geometry_from_dict(dw_data())
    left, right = g.axles["front"].left, g.axles["front"].right
    assert (left.side, left.label, left.sign) == ("left", "FL", 1)
    assert (right.side, right.label, right.sign) == ("right", "FR", -1)
    assert set(left.points) == set(right.points) == set(DW_POINTS)
    for name, (x, y, z) in left.points.items():
        assert right.points[name] == pytest.approx((x, -y, z), abs=0), name
    assert right.attachments == left.attachments == {"spring_lower": "lower_arm", "spring_upper": "body"}
    cl, cr = design_contact_point(left), design_contact_point(right)
    assert cr == pytest.approx((cl[0], -cl[1], cl[2]))


def test_explicit_right_hardpoints_are_used():
    data = dw_data()
    right = {k: [v[0], -v[1], v[2]] for k, v in DW_POINTS.items()}
    right["wheel_centre"] = [5, -790, 312]
    data["front"]["hardpoints_right"] = right
    g = geometry_from_dict(data)
    assert g.axles["front"].right.points["wheel_centre"] == pytest.approx((0.005, -0.790, 0.312))
    assert g.axles["front"].left.points["wheel_centre"] == pytest.approx((0.0, 0.780, 0.310))


def test_rear_axle_is_not_steered_by_default_and_corners_are_ordered():
    data = dw_data()
    data["rear"] = copy.deepcopy(data["front"])
    data["rear"]["hardpoints"] = {k: [v[0] - 2600, v[1], v[2]] for k, v in DW_POINTS.items()}
    g = geometry_from_dict(data)
    assert [c.label for c in g.corners] == ["FL", "FR", "RL", "RR"]
    assert g.axles["front"].left.steered and not g.axles["rear"].left.steered
    assert g.wheelbase == pytest.approx(2.6)


# ----------------------------------------------------------------------- static camber and toe

CAMBER_DEG, TOE_DEG = 1.5, 0.4      # top outward, toe-in


@pytest.fixture(scope="module")
def angled():
    return geometry_from_dict(dw_data(camber_deg=CAMBER_DEG, toe_deg=TOE_DEG))


def test_design_spin_axis_signs(angled):
    """Camber top-outward tilts the leftward spin axis down on FL and up on FR; toe-in turns its
    leftward end forward on FL (front of the wheel towards the centre line) and rearward on FR."""
    a, d = math.radians(CAMBER_DEG), math.radians(TOE_DEG)
    fl, fr = angled.axles["front"].left, angled.axles["front"].right
    s_fl, s_fr = design_spin_axis(fl), design_spin_axis(fr)
    assert math.hypot(*s_fl) == pytest.approx(1.0) and math.hypot(*s_fr) == pytest.approx(1.0)
    assert s_fl[1] > 0 and s_fr[1] > 0                          # both point to the left (+y)
    assert s_fl == pytest.approx((math.sin(d) * math.cos(a), math.cos(d) * math.cos(a), -math.sin(a)), abs=1e-15)
    assert s_fr == pytest.approx((-math.sin(d) * math.cos(a), math.cos(d) * math.cos(a), math.sin(a)), abs=1e-15)
    # geometric check, independent of the formula: the top of the wheel (W + R * up-in-plane)
    # lies outboard of the wheel centre on both sides, the front of the wheel inboard
    for c, s in ((fl, s_fl), (fr, s_fr)):
        s = np.array(s)
        up = np.array([0, 0, 1.0]) - s[2] * s
        up /= np.linalg.norm(up)
        assert c.sign * up[1] > 0                                 # top leans outward
        fwd = np.cross(s, up)                                     # left axis x up = forward
        assert fwd[0] > 0
        assert c.sign * fwd[1] < 0                                # the front points inward
    # the contact point is below the centre, inboard of it for positive camber
    for c in (fl, fr):
        C, W = design_contact_point(c), c.points["wheel_centre"]
        assert C[2] == pytest.approx(W[2] - c.wheel_radius * math.cos(a), abs=1e-12)
        assert c.sign * (W[1] - C[1]) == pytest.approx(c.wheel_radius * math.sin(a) * math.cos(d), abs=1e-12)


def test_static_angles_are_the_design_outputs(angled):
    """The compiled camber/toe outputs at design equal the file's values on FL and FR."""
    from camber.codegen.kinematics import CompiledCorner
    steer = {}
    for c in angled.axles["front"].corners:
        cc = CompiledCorner(KinematicCorner(c, angled.cg))
        P = cc.params()
        out = cc.outputs(cc.solve("rig", P), P)
        assert out["camber"][0] == pytest.approx(math.radians(CAMBER_DEG), abs=1e-13), c.label
        assert out["toe"][0] == pytest.approx(math.radians(TOE_DEG), abs=1e-13), c.label
        assert out["travel"][0] == pytest.approx(0.0, abs=1e-15)
        # on flat ground the wheel's inclination is the axis-sense camber: -sign * camber
        assert out["inclination_ground"][0] == pytest.approx(-c.sign * math.radians(CAMBER_DEG), abs=1e-13)
        steer[c.label] = out["steer"][0]
    # steer is a rotation about +z, the same sense on both sides: toe-in is opposite steer
    assert steer["FL"] == pytest.approx(-math.radians(TOE_DEG), abs=1e-13)
    assert steer["FR"] == pytest.approx(math.radians(TOE_DEG), abs=1e-13)


# -------------------------------------------------------------------------------- error paths

def _modified(fn) -> dict:
    data = dw_data()
    fn(data)
    return data


def _hp(data):
    return data["front"]["hardpoints"]


def test_invalid_toml(tmp_path):
    msg = load_error(tmp_path, "[geometry]\nsource = \"x\nname = 3\n")
    assert "invalid TOML" in msg


def test_missing_file_names_the_path(tmp_path):
    with pytest.raises(CamberError, match="no such geometry file"):
        load_geometry(tmp_path / "nope.toml")


def test_missing_source(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: d["geometry"].pop("source")))
    assert "[geometry] source" in msg and "required" in msg


def test_missing_geometry_table(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: d.pop("geometry")))
    assert "[geometry]" in msg


def test_unknown_top_level_table(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: d.update(middle={"type": "x"})))
    assert "'middle'" in msg


def test_not_a_length_unit(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: d["geometry"].update(length_unit="kg")))
    assert "length_unit" in msg and "'kg'" in msg


def test_unknown_type(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: d["front"].update(type="swing_axle")))
    assert "[front]" in msg and "'swing_axle'" in msg and "double_wishbone" in msg and "macpherson" in msg


def test_unknown_axle_key(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: d["front"].update(camber=1.0)))
    assert "'camber'" in msg and "camber_deg" in msg


def test_unknown_hardpoint_name(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: _hp(d).update(upper_fornt=_hp(d).pop("upper_front"))))
    assert "[front.hardpoints]" in msg and "'upper_fornt'" in msg and "upper_front" in msg


def test_missing_point(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: _hp(d).pop("tie_rod_outer")))
    assert "[front.hardpoints]" in msg and "missing points: tie_rod_outer" in msg


def test_missing_hardpoints_table(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: d["front"].pop("hardpoints")))
    assert "[front.hardpoints]" in msg and "required" in msg


@pytest.mark.parametrize("value", [[0, 720], [0, 720, 140, 1], 720])
def test_wrong_point_shape(tmp_path, value):
    msg = load_error(tmp_path, _modified(lambda d: _hp(d).update(lower_outer=value)))
    assert "[front.hardpoints] lower_outer" in msg and "[x, y, z]" in msg


def test_planar_points_need_two_coordinates(tmp_path):
    data = {"geometry": {"source": "t"},
            "front": {"type": "double_wishbone_2d", "wheel_radius": 0.3,
                      "hardpoints": {"upper_inner": [0.45, 0.52], "upper_outer": [0.66, 0.54],
                                     "lower_inner": [0.35, 0.15], "lower_outer": [0, 0.72, 0.14],
                                     "wheel_centre": [0.78, 0.31]}}}
    msg = load_error(tmp_path, data)
    assert "lower_outer" in msg and "[y, z]" in msg


def test_non_number(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: _hp(d).update(lower_outer=[0, "720", 140])))
    assert "[front.hardpoints] lower_outer" in msg and "number" in msg


def test_non_number_radius(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: d["front"].update(wheel_radius="big")))
    assert "wheel_radius" in msg and "number" in msg


def test_left_corner_with_negative_y(tmp_path):
    data = _modified(lambda d: d["front"].update(hardpoints={k: [v[0], -v[1], v[2]] for k, v in DW_POINTS.items()}))
    msg = load_error(tmp_path, data)
    assert "wheel_centre" in msg and "left" in msg and "y" in msg


def test_explicit_right_corner_with_positive_y(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: d["front"].update(hardpoints_right=copy.deepcopy(DW_POINTS))))
    assert "right" in msg and "wheel_centre" in msg


def test_coincident_link_points(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: _hp(d).update(tie_rod_outer=list(DW_POINTS["tie_rod_inner"]))))
    assert "tie_rod_inner" in msg and "tie_rod_outer" in msg and "coincide" in msg


def test_coincident_arm_pivots(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: _hp(d).update(upper_rear=list(DW_POINTS["upper_front"]))))
    assert "upper_front" in msg and "upper_rear" in msg and "coincide" in msg


def test_spring_end_missing(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: _hp(d).pop("spring_upper")))
    assert "spring_lower" in msg and "spring_upper" in msg


def test_bad_attachment_body(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: d["front"].update(attachments={"spring_lower": "chassis"})))
    assert "[front.attachments] spring_lower" in msg and "'chassis'" in msg and "lower_arm" in msg


def test_attachment_of_an_absent_point(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: d["front"].update(attachments={"damper_lower": "knuckle"})))
    assert "damper_lower" in msg and "[front.hardpoints]" in msg


def test_spring_on_a_link_off_its_axis(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: d["front"].update(attachments={"spring_lower": "tie_rod"})))
    assert "spring_lower" in msg and "tie_rod" in msg and "mm off the axis" in msg


def test_spring_on_a_link_on_its_axis_is_accepted():
    inner, outer = np.array(DW_POINTS["tie_rod_inner"]), np.array(DW_POINTS["tie_rod_outer"])
    data = dw_data(attachments={"spring_lower": "tie_rod"})
    _hp(data)["spring_lower"] = list(inner + 0.6 * (outer - inner))
    g = geometry_from_dict(data)
    assert g.axles["front"].left.attachments["spring_lower"] == "tie_rod"


def test_strut_along_x(tmp_path):
    pts = dict(MP_POINTS, strut_lower=[-600, 560, 720])
    data = {"geometry": {"source": "t", "length_unit": "mm"},
            "front": {"type": "macpherson", "wheel_radius": 310, "hardpoints": pts}}
    msg = load_error(tmp_path, data)
    assert "strut" in msg and "along x" in msg and "strut_lower" in msg and "strut_top" in msg


def test_macpherson_accepted():
    data = {"geometry": {"source": "t", "length_unit": "mm"},
            "front": {"type": "macpherson", "wheel_radius": 310, "hardpoints": MP_POINTS}}
    c = geometry_from_dict(data).axles["front"].left
    assert c.kingpin_points == ("lower_outer", "strut_top")


@pytest.mark.parametrize("key, value", [("brake_front_fraction", 1.2), ("brake_front_fraction", -0.1),
                                        ("drive_front_fraction", 2.0)])
def test_fractions_outside_unit_interval(tmp_path, key, value):
    msg = load_error(tmp_path, _modified(lambda d: d["vehicle"].update({key: value})))
    assert f"[vehicle] {key}" in msg and "between 0 and 1" in msg


def test_no_axle(tmp_path):
    msg = load_error(tmp_path, _modified(lambda d: d.pop("front")))
    assert "[front]" in msg or "axle" in msg


def test_dict_errors_name_the_given_name():
    with pytest.raises(CamberError, match=r"^sedan: \[front.hardpoints\] missing points: wheel_centre$"):
        geometry_from_dict(_modified(lambda d: _hp(d).pop("wheel_centre")), name="sedan")


def test_missing_cg_is_named_when_needed():
    data = _modified(lambda d: (d.pop("vehicle"), d["geometry"].pop("name")))
    g = geometry_from_dict(data, name="sedan")
    with pytest.raises(CamberError, match=r"sedan: \[vehicle\] cg"):
        g.require_cg("the suspension derivatives")


# -------------------------------------------------------------------------------- layering

def test_symbolic_kinematics_does_not_import_casadi():
    code = ("import sys, camber.symbolic.kinematics as k\n"
            f"g = k.geometry_from_dict({dw_data()!r})\n"
            "c = k.KinematicCorner(g.axles['front'].left, g.cg)\n"
            "c.derivative_system('rig', ['camber'])\n"
            "print('casadi' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
