"""One unit table: CSV suffixes, parameter files and .tir [UNITS] agree, and suffixes are checked
against what a column holds."""

import math

import numpy as np
import pytest

from camber.io.table import quantity_of, read_table, split_unit
from camber.io.tir import UNIT_FACTORS, parse_tir
from camber.io.tyre_data import read_tyre_data
from camber.symbolic.errors import CamberError
from camber.symbolic.units import conversion_factor, dimension, to_si, units_of


def csv(tmp_path, text, name="data.csv"):
    f = tmp_path / name
    f.write_text(text, encoding="utf-8")
    return f


# --- one table ------------------------------------------------------------------------------------
@pytest.mark.parametrize("unit, si, si_unit", [
    ("kgf", 9.80665, "N"),                  # kilogram-force, by definition
    ("atm", 101325.0, "Pa"),                # standard atmosphere, by definition
    ("mbar", 100.0, "Pa"),
    ("tonne", 1000.0, "kg"),
    ("ms", 1e-3, "s"),                      # the millisecond, never m/s
    ("kip", 4448.2216152605, "N"),
    ("dyn", 1e-5, "N"),
])
def test_added_units_have_their_defined_values(unit, si, si_unit):
    assert to_si(1.0, unit) == (pytest.approx(si, rel=1e-15), si_unit)


def test_tir_unit_names_convert_as_the_one_table_does():
    # every [UNITS] name of the .tir reader gives the factor of the same unit in camber.symbolic.units
    spelled = {"LENGTH": {"inch": "in", "mm": "mm", "mile": "mi"},
               "FORCE": {"kgf": "kgf", "kilogram_force": "kgf", "lbf": "lbf", "dyne": "dyn", "kip": "kip"},
               "MASS": {"tonne": "tonne", "mega_gram": "tonne", "slug": "slug", "ounce_mass": "oz"},
               "TIME": {"ms": "ms", "millisecond": "ms", "hr": "h"},
               "PRESSURE": {"atm": "atm", "mbar": "mbar", "psi": "psi", "kpa": "kPa"}}
    for dim, names in spelled.items():
        for name, unit in names.items():
            assert UNIT_FACTORS[dim][name] == conversion_factor(unit), (dim, name)
    si = {"LENGTH": "m", "FORCE": "N", "ANGLE": "rad", "MASS": "kg", "TIME": "s", "PRESSURE": "Pa"}
    for dim, table in UNIT_FACTORS.items():
        assert all(f > 0 for f in table.values())
        assert table[{"LENGTH": "m", "FORCE": "n", "ANGLE": "rad", "MASS": "kg", "TIME": "s",
                      "PRESSURE": "pa"}[dim]] == 1.0, si[dim]


def test_tir_file_in_kgf_and_atm_reads_in_si():
    text = ("[UNITS]\nFORCE = 'kgf'\nPRESSURE = 'atm'\nTIME = 'ms'\n"
            "[VERTICAL]\nFNOMIN = 400\n[OPERATING_CONDITIONS]\nNOMPRES = 2\n[MODEL]\nHMAX_LOCAL = 2.5\n")
    tf = parse_tir(text, "kgf.tir")
    assert tf["FNOMIN"] == pytest.approx(400 * 9.80665, rel=1e-15)
    assert tf["NOMPRES"] == pytest.approx(2 * 101325.0, rel=1e-15)
    assert tf["HMAX_LOCAL"] == pytest.approx(2.5e-3, rel=1e-15)


# --- ms is the millisecond everywhere ---------------------------------------------------------------
def test_ms_suffix_is_milliseconds_in_csv_tables(tmp_path):
    t = read_table(csv(tmp_path, "t_ms,vx_mps,v_m_per_s,vy_kmh\n250,10,20,36\n1500,11,21,72\n"))
    np.testing.assert_allclose(t["t"], [0.25, 1.5], rtol=1e-15)        # not 250 m/s
    np.testing.assert_allclose(t["vx"], [10, 11])
    np.testing.assert_allclose(t["v"], [20, 21])
    np.testing.assert_allclose(t["vy"], [10, 20])
    assert t.units["t"] == "ms" and split_unit("v_m_per_s") == ("v", "m/s")


def test_speed_in_ms_is_an_error_that_says_how_to_write_m_per_s(tmp_path):
    with pytest.raises(CamberError) as e:
        read_table(csv(tmp_path, "Fz,vx_ms\n1,2\n"))
    msg = str(e.value)
    assert "data.csv:1: column 'vx_ms'" in msg and "a time (s)" in msg and "vx is a speed (m/s)" in msg
    assert "_mps" in msg and "\n" not in msg


# --- the suffix's dimension is checked against the column -----------------------------------------
@pytest.mark.parametrize("header, got, expected", [
    ("Fz_min", "a time (s)", "Fz is a force (N)"),             # was read as minutes: x60
    ("Fz_kPa", "a pressure (Pa)", "Fz is a force (N)"),        # was x1000
    ("Fy_FL_deg", "an angle (rad)", "Fy_FL is a force (N)"),   # a wheel tag keeps the quantity
    ("Mz_N", "a force (N)", "Mz is a moment (N*m)"),
    ("alpha_mm", "a length (m)", "alpha is an angle (rad)"),
    ("p_psi_per_s", "kg/m*s^3", "p is a pressure (Pa)"),
    ("t_m", "a length (m)", "t is a time (s)"),
    ("alpha_pct", "percent", "alpha is an angle (rad)"),
])
def test_suffix_of_the_wrong_dimension_is_rejected(tmp_path, header, got, expected):
    f = csv(tmp_path, f"# rig\nx,{header}\n1,2\n")
    with pytest.raises(CamberError) as e:
        read_table(f)
    msg = str(e.value)
    assert msg.startswith(f"{f}:2: column '{header}'") and got in msg and expected in msg and "\n" not in msg


def test_fz_min_is_rejected_by_the_tyre_data_reader_too(tmp_path):
    with pytest.raises(CamberError, match=r"data\.csv:1: column 'Fz_min'"):
        read_tyre_data(csv(tmp_path, "Fz_min,kappa,alpha,Fy\n1,0,0,1\n"))


def test_names_that_do_not_say_what_they_hold_take_any_unit(tmp_path):
    t = read_table(csv(tmp_path, "duration_min,z_road_mm,Fz_lbf,gamma_deg,kappa_pct\n2,5,1000,1,5\n"))
    assert t["duration"][0] == 120.0 and t["z_road"][0] == pytest.approx(0.005)
    assert t["Fz"][0] == pytest.approx(4448.2216152605) and t["gamma"][0] == pytest.approx(math.radians(1))
    assert t["kappa"][0] == pytest.approx(0.05)
    assert quantity_of("duration") is None and quantity_of("z_road") is None and quantity_of("Fz_RR") == "N"


def test_units_of_lists_one_dimension():
    lengths = units_of("m")
    assert set(lengths) >= {"m", "mm", "cm", "in", "ft"} and all(dimension(u) == "m" for u in lengths)
    assert "kg" not in lengths and "s" not in lengths


# --- kinematics geometry files --------------------------------------------------------------------
_GEOMETRY = '''[geometry]
source = "made up"
length_unit = "{unit}"
'''


@pytest.mark.parametrize("unit, needle", [("furlong", "unknown length unit 'furlong'"),
                                          ("kg", "'kg' is not a length unit")])
def test_geometry_length_unit_errors_list_lengths_only(tmp_path, unit, needle):
    from camber.symbolic.kinematics.geometry import load_geometry

    sub = tmp_path / "cars"
    sub.mkdir()
    f = sub / "car.toml"
    f.write_text(_GEOMETRY.format(unit=unit), encoding="utf-8")
    with pytest.raises(CamberError) as e:
        load_geometry(f)
    msg = str(e.value)
    assert msg.startswith(f"{f}: ") and needle in msg           # the path given, not 'car.toml'
    valid = msg.split("valid: ", 1)[1].split(", ")
    assert "mm" in valid and "in" in valid and "kg" not in valid and "s" not in valid


def test_geometry_toml_error_names_the_path(tmp_path):
    from camber.symbolic.kinematics.geometry import load_geometry

    f = tmp_path / "sub" / "bad.toml"
    f.parent.mkdir()
    f.write_text("[geometry\n", encoding="utf-8")
    with pytest.raises(CamberError, match=f"^{f}: invalid TOML"):
        load_geometry(f)


def test_one_letter_suffixes_are_units_only_where_the_name_says_what_it_holds():
    assert split_unit("t_s") == ("t", "s") and split_unit("Fz_N") == ("Fz", "N")
    assert split_unit("z_s") == ("z_s", None) and split_unit("zdot_s") == ("zdot_s", None)   # state names
    assert split_unit("x_m") == ("x_m", None) and split_unit("x_mm") == ("x", "mm")
