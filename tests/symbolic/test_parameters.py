"""Tests for camber.symbolic.units and camber.symbolic.parameters."""

from __future__ import annotations

import keyword
import math
import unicodedata
from pathlib import Path

import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from camber.symbolic.errors import CamberError
from camber.symbolic.parameters import Parameter, ParameterSet, load_parameter_set
from camber.symbolic.units import dimension, known_units, to_si

QUARTER_CAR = """\
[set]
name = "quarter_car"
source = "Mihon et al. 2018 (seed 001), S1:L186"

[parameters]
m_s = { value = 320.0, unit = "kg", description = "sprung mass", source = "S1:L186" }
k_t = { value = 225000.0, unit = "N/m", description = "tyre vertical stiffness", source = "S1:L186" }
k_s = { value = 1290, unit = "lbf/in" }      # converted to N/m on read
c_s = { value = 1.5, unit = "N*s/mm", description = "damper \\"rate\\"" }
g = 9.81
"""


def write(tmp_path: Path, text: str, name: str = "car.toml") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def raises_one_line(func, *args, **kwargs) -> str:
    """Call and return the CamberError message, checking it is one line."""
    with pytest.raises(CamberError) as info:
        func(*args, **kwargs)
    message = str(info.value)
    assert "\n" not in message
    return message


# -- units ------------------------------------------------------------------------------------

@pytest.mark.parametrize(
    ("unit", "expected", "si_unit", "rel"),
    [
        ("lbf/in", 175.126835, "N/m", 1e-8),
        ("lbf*s^2/in", 175.126835, "kg", 1e-8),
        ("mph", 0.44704, "m/s", 1e-15),
        ("deg", math.pi / 180.0, "rad", 1e-15),
        ("psi", 6894.757, "Pa", 1e-7),
        ("lbf*in*s^2", 0.112984829, "kg*m^2", 1e-8),
        ("lb", 0.45359237, "kg", 1e-15),
        ("lbf", 4.4482216152605, "N", 1e-15),
        ("lbf*s/in", 175.126835, "N*s/m", 1e-8),
        ("lbf*ft", 1.3558179483, "N*m", 1e-9),
        ("N*s/mm", 1000.0, "N*s/m", 1e-15),
        ("kN/m", 1000.0, "N/m", 1e-15),
        ("km/h", 1.0 / 3.6, "m/s", 1e-15),
        ("N*m/deg", 180.0 / math.pi, "N*m/rad", 1e-15),
        ("bar", 1e5, "Pa", 1e-15),
        ("min", 60.0, "s", 1e-15),
        ("g", 1e-3, "kg", 1e-15),
        ("1/s", 1.0, "Hz", 0.0),
        ("-", 1.0, "", 0.0),
    ],
)
def test_to_si_known_values(unit: str, expected: float, si_unit: str, rel: float) -> None:
    value, got_unit = to_si(1.0, unit)
    assert value == pytest.approx(expected, rel=rel, abs=0.0)
    assert got_unit == si_unit


def test_unit_spellings_spaces_and_dots() -> None:
    assert to_si(2.0, " N · s / mm ") == (2000.0, "N*s/m")
    assert dimension("kg / m^3") == "kg/m^3"
    assert dimension("lbf/in") == "N/m"
    assert dimension("J") == "N*m"
    assert dimension("") == dimension("1") == dimension("-") == ""


@pytest.mark.parametrize("unit", ["", "kg", "N/m", "N*s/m", "kg*m^2", "N*m/rad", "Pa", "m^3",
                                  "kg*m/s^3", "1/m", "m/s^2", "rad/s", "Hz"])
def test_canonical_units_are_fixed_points(unit: str) -> None:
    assert dimension(unit) == unit
    assert to_si(3.5, unit) == (3.5, unit)


def test_unknown_unit_names_unit_and_where() -> None:
    message = raises_one_line(to_si, 1.0, "furlong", where="car.toml: parameter 'x'")
    assert message.startswith("car.toml: parameter 'x': unknown unit 'furlong'")
    assert "known:" in message and "lbf" in message
    message = raises_one_line(dimension, "furlong/s")
    assert "'furlong'" in message
    assert "furlong" not in known_units()


@pytest.mark.parametrize("unit", ["N/m/s", "N/", "N*", "m^x", "s2"])
def test_malformed_units_rejected(unit: str) -> None:
    assert repr(unit) in raises_one_line(to_si, 1.0, unit)


# -- reading files ----------------------------------------------------------------------------

def test_read_example_and_convert(tmp_path: Path) -> None:
    pset = load_parameter_set(write(tmp_path, QUARTER_CAR))
    assert pset.name == "quarter_car"
    assert pset.source.startswith("Mihon")
    assert list(pset) == ["m_s", "k_t", "k_s", "c_s", "g"]
    assert pset["k_s"].value == pytest.approx(1290 * 175.126835, rel=1e-8)
    assert pset["k_s"].unit == "N/m"
    assert pset["c_s"].value == pytest.approx(1500.0) and pset["c_s"].unit == "N*s/m"
    assert pset["c_s"].description == 'damper "rate"'
    assert pset["m_s"].source == "S1:L186"
    assert pset["g"].unit is None and pset["g"].value == 9.81


def test_toml_file_round_trip(tmp_path: Path) -> None:
    first = ParameterSet.from_toml(write(tmp_path, QUARTER_CAR))
    second = ParameterSet.from_toml(write(tmp_path, first.to_toml(), "again.toml"))
    assert second == first
    assert second.as_floats() == first.as_floats()
    assert second.path == tmp_path / "again.toml"
    assert [p.unit for p in second.values()] == ["kg", "N/m", "N/m", "N*s/m", None]


def test_name_defaults_to_file_stem(tmp_path: Path) -> None:
    pset = ParameterSet.from_toml(write(tmp_path, "[parameters]\na = 1\n", "bicycle.toml"))
    assert pset.name == "bicycle"


@pytest.mark.parametrize(
    ("entry", "words"),
    [
        ('m_s = { value = -320.0, unit = "kg" }', ["'m_s'", "positive", "mass", "-320 kg"]),
        ('m_s = { value = 0, unit = "lb" }', ["'m_s'", "positive", "mass"]),
        ('I_z = { value = -1, unit = "kg*m^2" }', ["'I_z'", "positive", "inertia"]),
        ('k_s = { value = -1, unit = "lbf/in" }', ["'k_s'", "non-negative", "stiffness"]),
        ('c_s = { value = -1, unit = "N*s/m" }', ["'c_s'", "non-negative", "damping"]),
    ],
)
def test_wrong_sign_names_key_and_file(tmp_path: Path, entry: str, words: list[str]) -> None:
    path = write(tmp_path, f"[parameters]\n{entry}\n")
    message = raises_one_line(ParameterSet.from_toml, path)
    assert message.startswith(f"{path}: ")
    for word in words:
        assert word in message


def test_zero_stiffness_and_negative_force_are_fine() -> None:
    pset = ParameterSet.from_dict({"k": {"value": 0.0, "unit": "N/m"},
                                   "F": {"value": -5.0, "unit": "N"}})
    assert pset.as_floats() == {"k": 0.0, "F": -5.0}


@pytest.mark.parametrize("raw", ['"320"', "true", "[1, 2]", '{ unit = "kg" }'])
def test_non_numeric_value_names_file_and_key(tmp_path: Path, raw: str) -> None:
    text = f'[parameters]\nok = 1.0\nm_s = {raw}\n' if raw.startswith("{") else \
        f'[parameters]\nok = 1.0\nm_s = {{ value = {raw}, unit = "kg" }}\n'
    path = write(tmp_path, text)
    message = raises_one_line(ParameterSet.from_toml, path)
    assert str(path) in message and "'m_s'" in message


def test_bare_bool_is_not_a_number(tmp_path: Path) -> None:
    path = write(tmp_path, "[parameters]\nflag = false\n")
    message = raises_one_line(ParameterSet.from_toml, path)
    assert str(path) in message and "'flag'" in message and "number" in message


@pytest.mark.parametrize("raw", ["inf", "-inf", "nan"])
def test_non_finite_value_rejected(tmp_path: Path, raw: str) -> None:
    path = write(tmp_path, f"[parameters]\nx = {raw}\n")
    message = raises_one_line(ParameterSet.from_toml, path)
    assert str(path) in message and "'x'" in message and "finite" in message


def test_overflow_after_conversion_rejected() -> None:
    message = raises_one_line(ParameterSet.from_dict, {"F": {"value": 1e308, "unit": "kN"}})
    assert "'F'" in message and "finite" in message


def test_unknown_unit_in_file(tmp_path: Path) -> None:
    path = write(tmp_path, '[parameters]\nL = { value = 1, unit = "furlong" }\n')
    message = raises_one_line(ParameterSet.from_toml, path)
    assert str(path) in message and "'L'" in message and "unknown unit 'furlong'" in message


def test_invalid_toml_gives_file_and_line(tmp_path: Path) -> None:
    path = write(tmp_path, "[parameters]\na = 1.0\nb = = 2\n")
    message = raises_one_line(ParameterSet.from_toml, path)
    assert message.startswith(f"{path}: invalid TOML:")
    assert "line 3" in message


def test_missing_file_named(tmp_path: Path) -> None:
    path = tmp_path / "nope.toml"
    assert str(path) in raises_one_line(ParameterSet.from_toml, path)


def test_missing_parameters_table(tmp_path: Path) -> None:
    path = write(tmp_path, '[set]\nname = "x"\n')
    message = raises_one_line(ParameterSet.from_toml, path)
    assert str(path) in message and "[parameters]" in message


@pytest.mark.parametrize(
    ("text", "word"),
    [
        ('[parameter]\na = 1\n', "'parameter'"),
        ('[set]\nnmae = "x"\n[parameters]\na = 1\n', "'nmae'"),
        ('[parameters]\na = { value = 1, units = "kg" }\n', "'units'"),
        ('[parameters]\na = { unit = "kg" }\n', "'value'"),
        ('[parameters]\na = { value = 1, unit = 5 }\n', "unit"),
        ('[parameters]\na = { value = 1, description = 5 }\n', "description"),
    ],
)
def test_structure_errors(tmp_path: Path, text: str, word: str) -> None:
    path = write(tmp_path, text)
    message = raises_one_line(ParameterSet.from_toml, path)
    assert str(path) in message and word in message


@pytest.mark.parametrize("key", ["1abc", "k-s", "class", "a b", "ﬁ"])
def test_keys_must_be_identifiers(tmp_path: Path, key: str) -> None:
    path = write(tmp_path, f'[parameters]\n"{key}" = 1.0\n')
    message = raises_one_line(ParameterSet.from_toml, path)
    assert str(path) in message and repr(key) in message


# -- require / updated / symbols --------------------------------------------------------------

def test_require_missing_key_names_it_and_file(tmp_path: Path) -> None:
    path = write(tmp_path, QUARTER_CAR)
    pset = ParameterSet.from_toml(path)
    message = raises_one_line(pset.require, {"m_s": "kg", "m_u": "kg"}, where="QuarterCar")
    assert str(path) in message and "'m_u'" in message and "QuarterCar" in message
    assert "'m_s'" not in message.split(";")[0]


def test_require_wrong_dimension(tmp_path: Path) -> None:
    path = write(tmp_path, QUARTER_CAR)
    pset = ParameterSet.from_toml(path)
    message = raises_one_line(pset.require, {"k_s": "N*s/m"})
    assert str(path) in message and "'k_s'" in message
    assert "'N/m'" in message and "'N*s/m'" in message


def test_require_accepts_other_spellings_and_records_bare_units() -> None:
    pset = ParameterSet.from_dict({"k": {"value": 1.0, "unit": "N/m"}, "g": 9.81, "m": -1.0})
    pset.require({"k": "lbf/in", "g": "m/s^2"})
    assert pset["g"].unit == "m/s^2" and pset["g"].value == 9.81
    assert "'g'" in raises_one_line(pset.require, {"g": "kg"})
    # recording a unit applies the sign rules
    message = raises_one_line(pset.require, {"m": "kg"})
    assert "'m'" in message and "positive" in message


def test_updated_unknown_key_lists_valid_names(tmp_path: Path) -> None:
    pset = ParameterSet.from_toml(write(tmp_path, QUARTER_CAR))
    message = raises_one_line(pset.updated, {"k_z": 1.0})
    assert "'k_z'" in message
    for name in pset:
        assert name in message


def test_updated_replaces_values_in_si_and_checks_them(tmp_path: Path) -> None:
    pset = ParameterSet.from_toml(write(tmp_path, QUARTER_CAR))
    new = pset.updated({"k_s": 30000, "g": 9.80665}, where="--set")
    assert new["k_s"].value == 30000.0 and new["k_s"].unit == "N/m"
    assert new["k_s"].source == "--set"
    assert new["m_s"] == pset["m_s"]
    assert pset["k_s"].value == pytest.approx(225913.6175, rel=1e-9)  # original unchanged
    assert "'m_s'" in raises_one_line(pset.updated, {"m_s": -1.0})
    assert "'m_s'" in raises_one_line(pset.updated, {"m_s": "heavy"})


def test_symbols_are_real_sympy_symbols(tmp_path: Path) -> None:
    pset = ParameterSet.from_toml(write(tmp_path, QUARTER_CAR))
    symbols = pset.symbols()
    assert list(symbols) == list(pset)
    for name, symbol in symbols.items():
        assert isinstance(symbol, sympy.Symbol)
        assert symbol.name == name and symbol.is_real is True
        assert symbol == sympy.Symbol(name, real=True)
        assert pset[name].symbol == symbol
    m_s, k_s = symbols["m_s"], symbols["k_s"]
    omega = sympy.sqrt(k_s / m_s)
    assert float(omega.subs(pset.defaults())) == pytest.approx(
        math.sqrt(pset.as_floats()["k_s"] / 320.0))


def test_parameter_rejects_non_si_unit_and_bad_values() -> None:
    assert Parameter("k", 1, "N m").unit == "N*m"
    assert "'N/mm'" in raises_one_line(Parameter, "k", 1.0, "N/mm")
    assert "finite" in raises_one_line(Parameter, "k", math.nan, "N/m")
    assert "'k'" in raises_one_line(Parameter, "k", True, "N/m")
    p1, p2 = Parameter("a", 1.0, "kg"), Parameter("a", 2.0, "kg")
    assert "duplicate" in raises_one_line(ParameterSet, "s", [p1, p2])


# -- property: round trip ---------------------------------------------------------------------

UNITS = ["", "-", "kg", "g", "lb", "lbf*s^2/in", "m", "mm", "in", "ft", "s", "ms", "deg", "rad",
         "km/h", "mph", "N", "lbf", "N/m", "lbf/in", "N*s/mm", "lbf*s/in", "kg*m^2",
         "lbf*in*s^2", "N*m", "N*m/deg", "psi", "bar", "Hz", "m^2", "m^3", "kg/m^3"]
POSITIVE = {"kg", "kg*m^2"}
NON_NEGATIVE = {"N/m", "N*s/m"}

names = st.one_of(
    st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,8}", fullmatch=True),
    st.text(alphabet="θφψαβ_xyz01", min_size=1, max_size=5),
).filter(lambda n: n.isidentifier() and not keyword.iskeyword(n)
         and unicodedata.normalize("NFKC", n) == n)
texts = st.text(max_size=20)
any_float = st.floats(min_value=-1e200, max_value=1e200, allow_nan=False)
positive_float = st.floats(min_value=1e-200, max_value=1e200)


@st.composite
def entries(draw: st.DrawFn) -> object:
    unit = draw(st.sampled_from(UNITS))
    kind = dimension(unit)
    if kind in POSITIVE:
        value: float | int = draw(positive_float)
    elif kind in NON_NEGATIVE:
        value = draw(st.one_of(st.just(0.0), positive_float))
    else:
        value = draw(st.one_of(any_float, st.integers(-10**9, 10**9)))
    if draw(st.booleans()) and kind == "":
        return value  # bare number
    entry: dict[str, object] = {"value": value, "unit": unit}
    if draw(st.booleans()):
        entry["description"] = draw(texts)
    if draw(st.booleans()):
        entry["source"] = draw(texts)
    return entry


documents = st.fixed_dictionaries(
    {"set": st.fixed_dictionaries({"name": texts}, optional={"source": texts}),
     "parameters": st.dictionaries(names, entries(), max_size=6)},
)


@settings(max_examples=60, deadline=None)
@given(data=documents)
def test_random_sets_round_trip_exactly(tmp_path_factory: pytest.TempPathFactory,
                                        data: dict) -> None:
    pset = ParameterSet.from_dict(data)
    for name, entry in data["parameters"].items():
        if isinstance(entry, dict):
            assert pset[name].value == to_si(entry["value"], entry["unit"])[0]
        else:
            assert pset[name].value == float(entry) and pset[name].unit is None
    path = tmp_path_factory.mktemp("rt") / "set.toml"
    path.write_text(pset.to_toml(), encoding="utf-8")
    again = ParameterSet.from_toml(path)
    assert again == pset
    assert again.as_floats() == pset.as_floats()
    assert again.to_toml() == pset.to_toml()
