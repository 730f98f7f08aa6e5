"""Parameter sets: default values, units and provenance for a symbolic model's symbols.

A :class:`ParameterSet` maps parameter names to :class:`Parameter` records.  Every value is held
in SI (see :mod:`camber.symbolic.units`); the name of a parameter is also the name of the SymPy
symbol it gives a value to (``sympy.Symbol(name, real=True)``), so
``expr.subs(pset.defaults())`` evaluates a model at the set's values.

TOML format
-----------
Parameter sets are stored as TOML files (read with the standard library's :mod:`tomllib`)::

    # quarter_car.toml
    [set]                       # optional
    name = "quarter_car"        # optional; defaults to the file name without ".toml"
    source = "Mihon et al. 2018 (seed 001), S1:L186"   # optional provenance of the set

    [parameters]                # required
    m_s = { value = 320.0, unit = "kg", description = "sprung mass", source = "S1:L186" }
    k_t = { value = 225000.0, unit = "N/m", description = "tyre vertical stiffness" }
    k_s = { value = 1290, unit = "lbf/in" }    # converted to 225913.6... N/m on read
    c_s = { value = 1.5, unit = "N*s/mm" }     # converted to 1500 N*s/m
    g = 9.81                                   # bare number: already SI, unit unspecified

The top level may hold only the tables ``[set]`` (keys ``name``, ``source``) and
``[parameters]``.  Each entry of ``[parameters]`` is either

* a **table** with the keys ``value`` (required, an integer or float), ``unit`` (a unit
  string, see :mod:`camber.symbolic.units`; ``""``, ``"1"`` or ``"-"`` for dimensionless),
  ``description`` and ``source`` (strings).  It may also be written as a sub-table
  ``[parameters.m_s]``.  Without ``unit`` the unit is *unspecified*, as for a bare number.
* a **bare number**, taken as already SI with an unspecified unit (``Parameter.unit is None``).
  :meth:`ParameterSet.require` accepts an unspecified unit for any expected unit and records
  the expected one.

Values are converted to SI when read; :meth:`ParameterSet.to_toml` writes the same format back
with SI values and canonical SI units, so writing and reading again gives an equal set.

Validation on read (every failure is a one-line :class:`~camber.symbolic.errors.CamberError`
naming the file and, where there is one, the parameter):

* invalid TOML: ``"<file>: invalid TOML: <message with line and column>"``;
* missing ``[parameters]`` table, unknown top-level tables, unknown keys in ``[set]`` or in a
  parameter table, ``name``/``source``/``description``/``unit`` that are not strings;
* keys that are not Python identifiers (or are Python keywords, or not NFKC-normalised);
* a value that is not a number (booleans are not numbers) or not finite (also after
  conversion);
* an unknown or malformed unit;
* physical signs, by dimension: mass (``kg``) and inertia (``kg*m^2``) must be > 0, stiffness
  (``N/m``) and damping (``N*s/m``) must be >= 0, e.g.
  ``"car.toml: parameter 'm_s' must be positive (mass), got -320 kg"``.

Examples
--------
>>> pset = ParameterSet.from_dict({"parameters": {"m": {"value": 2.0, "unit": "g"}, "g": 9.81}})
>>> pset["m"].value, pset["m"].unit, pset["g"].unit
(0.002, 'kg', None)
>>> pset.as_floats()
{'m': 0.002, 'g': 9.81}
"""

from __future__ import annotations

import html
import importlib
import keyword
import math
import tomllib
import unicodedata
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, replace
from numbers import Real
from pathlib import Path
from types import ModuleType
from typing import Any

import sympy

from camber.symbolic.errors import CamberError
from camber.symbolic.units import dimension, to_si

__all__ = ["Parameter", "ParameterSet", "load_parameter_set", "optional_module", "html_table", "format_value",
           "OPTIONAL_EXTRAS"]

_SET_KEYS = ("name", "source")
_PARAM_KEYS = ("value", "unit", "description", "source")
_TOP_KEYS = ("set", "parameters")

#: canonical SI unit -> (kind, strictly positive?)
_SIGN_RULES: dict[str, tuple[str, bool]] = {
    "kg": ("mass", True),
    "kg*m^2": ("inertia", True),
    "N/m": ("stiffness", False),
    "N*s/m": ("damping", False),
}


def _name_problem(name: object) -> str | None:
    """Why *name* is not usable as a parameter/symbol name, or None if it is."""
    if not isinstance(name, str):
        return f"name must be a string, got {type(name).__name__}"
    if not name.isidentifier() or keyword.iskeyword(name):
        return "is not a valid Python identifier"
    normal = unicodedata.normalize("NFKC", name)
    if normal != name:
        return f"is not NFKC-normalised (Python reads it as {normal!r})"
    return None


def _as_number(value: object) -> float | None:
    """*value* as a float if it is a real number (not a bool), else None."""
    if isinstance(value, bool) or not isinstance(value, Real):
        return None
    try:
        return float(value)
    except (OverflowError, ValueError):
        return math.inf


def _describe(value: object) -> str:
    text = repr(value)
    if len(text) > 40:
        text = text[:37] + "..."
    return f"{type(value).__name__} {text}"


@dataclass(frozen=True)
class Parameter:
    """One model parameter, in SI.

    Parameters
    ----------
    name : str
        Parameter and symbol name; a Python identifier.
    value : float
        Value in SI, in *unit*.
    unit : str or None
        Canonical SI unit string (e.g. ``"N/m"``; ``""`` for dimensionless), or None when
        unspecified (a bare number in a TOML file).  Other spellings with factor 1 (``"J"``,
        ``"N m"``) are normalised; non-SI units (``"N/mm"``) are rejected -- convert with
        :func:`camber.symbolic.units.to_si` first.
    description : str, optional
        What the parameter is, e.g. ``"sprung mass"``.
    source : str, optional
        Where the value comes from, e.g. ``"Maalej 1988, table 2"``.

    Raises
    ------
    CamberError
        For a bad name, a non-finite or non-numeric value, or a non-SI unit.
    """

    name: str
    value: float
    unit: str | None
    description: str = ""
    source: str = ""

    def __post_init__(self) -> None:
        problem = _name_problem(self.name)
        if problem is not None:
            raise CamberError(f"parameter {self.name!r} {problem}")
        number = _as_number(self.value)
        if number is None:
            raise CamberError(f"parameter {self.name!r}: value must be a number, got "
                              f"{_describe(self.value)}")
        if not math.isfinite(number):
            raise CamberError(f"parameter {self.name!r}: value must be finite, got {number}")
        object.__setattr__(self, "value", number)
        if self.unit is not None:
            where = f"parameter {self.name!r}"
            factor_one, si_unit = to_si(1.0, self.unit, where=where)
            if factor_one != 1.0:
                raise CamberError(f"{where}: unit {self.unit!r} is not SI; store the value in "
                                  f"{si_unit!r} (see camber.symbolic.units.to_si)")
            object.__setattr__(self, "unit", si_unit)
        for field in ("description", "source"):
            if not isinstance(getattr(self, field), str):
                raise CamberError(f"parameter {self.name!r}: {field} must be a string, got "
                                  f"{_describe(getattr(self, field))}")

    @property
    def symbol(self) -> sympy.Symbol:
        """The SymPy symbol this parameter gives a value to: ``Symbol(name, real=True)``."""
        return sympy.Symbol(self.name, real=True)


def _check_physical(parameter: Parameter, origin: str) -> None:
    rule = _SIGN_RULES.get(parameter.unit or "\0")
    if rule is None:
        return
    kind, strict = rule
    value = parameter.value
    if (value <= 0.0) if strict else (value < 0.0):
        need = "positive" if strict else "non-negative"
        raise CamberError(f"{origin}: parameter {parameter.name!r} must be {need} ({kind}), "
                          f"got {value:g} {parameter.unit}")


class ParameterSet(Mapping[str, Parameter]):
    """An immutable, ordered mapping ``name -> Parameter`` with provenance.

    Parameters
    ----------
    name : str
        Name of the set, e.g. ``"quarter_car"``.
    parameters : iterable of Parameter
        The parameters (values in SI); names must be unique.
    source : str, optional
        Provenance of the set as a whole.
    path : Path or None, optional
        File the set was read from, named in error messages.
    where : str, optional
        Origin named in error messages when there is no *path* (default: the set's name).

    Raises
    ------
    CamberError
        For duplicate names or a value of the wrong sign for its dimension (see the module
        docstring), naming the origin and the parameter.

    Notes
    -----
    The mapping interface (``pset["m_s"]``, ``len``, iteration, ``in``) gives
    :class:`Parameter` records.  Two sets are equal when their names, sources and parameters are
    equal (the path is not compared).  The only mutation is :meth:`require` recording the
    expected unit of a parameter whose unit was unspecified.
    """

    def __init__(self, name: str, parameters: Iterable[Parameter], source: str = "",
                 path: Path | str | None = None, *, where: str = "") -> None:
        self.name: str = name
        self.source: str = source
        self.path: Path | None = Path(path) if path is not None else None
        self._origin: str = str(self.path) if self.path is not None else (
            where or f"parameter set {name!r}")
        if not isinstance(name, str) or not isinstance(source, str):
            raise CamberError(f"{self._origin}: set name and source must be strings")
        self._params: dict[str, Parameter] = {}
        for parameter in parameters:
            if not isinstance(parameter, Parameter):
                raise CamberError(f"{self._origin}: expected Parameter, got "
                                  f"{_describe(parameter)}")
            if parameter.name in self._params:
                raise CamberError(f"{self._origin}: duplicate parameter {parameter.name!r}")
            _check_physical(parameter, self._origin)
            self._params[parameter.name] = parameter

    # -- Mapping -------------------------------------------------------------------------
    def __getitem__(self, name: str) -> Parameter:
        try:
            return self._params[name]
        except KeyError:
            raise KeyError(f"{self._origin}: no parameter {name!r}; valid: "
                           f"{', '.join(self._params) or '(none)'}") from None

    def __iter__(self) -> Iterator[str]:
        return iter(self._params)

    def __len__(self) -> int:
        return len(self._params)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ParameterSet):
            return NotImplemented
        return (self.name == other.name and self.source == other.source
                and list(self._params.items()) == list(other._params.items()))

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (f"ParameterSet(name={self.name!r}, {len(self)} parameters: "
                f"{', '.join(self._params)})")

    def _repr_html_(self) -> str:
        """Jupyter's view: one row per parameter (name, SI value, unit, description, source)."""
        caption = f"parameter set '{self.name}': {len(self)} parameters" + (f" ({self.source})" if self.source else "")
        rows = ([p.name, p.value, "(unspecified)" if p.unit is None else (p.unit or "-"), p.description, p.source]
                for p in self._params.values())
        return html_table(["name", "value", "unit", "description", "source"], rows, caption=caption)

    # -- construction --------------------------------------------------------------------
    @classmethod
    def from_toml(cls, path: str | Path) -> ParameterSet:
        """Read a parameter set from a TOML file (format in the module docstring).

        Parameters
        ----------
        path : str or Path
            The ``.toml`` file.

        Returns
        -------
        ParameterSet
            Values converted to SI; ``name`` defaults to the file stem.

        Raises
        ------
        CamberError
            If the file cannot be read, is not valid TOML (message gives line and column) or
            fails validation; the message names the file and the parameter.
        """
        path = Path(path)
        try:
            text = path.read_bytes().decode("utf-8")
        except OSError as exc:
            raise CamberError(f"{path}: cannot read parameter file: "
                              f"{exc.strerror or exc}") from None
        except UnicodeDecodeError as exc:
            raise CamberError(f"{path}: invalid TOML: not UTF-8 (byte {exc.start})") from None
        return cls._from_text(text, where=str(path), default_name=path.stem, path=path)

    @classmethod
    def from_toml_string(cls, text: str, *, name: str = "",
                         where: str = "<string>") -> ParameterSet:
        """Read a parameter set from TOML text (same format as :meth:`from_toml`).

        Parameters
        ----------
        text : str
            The TOML document.
        name : str, optional
            Name used when the document has no ``[set] name``.
        where : str, optional
            Origin named in error messages.

        Returns
        -------
        ParameterSet
        """
        return cls._from_text(text, where=where, default_name=name, path=None)

    @classmethod
    def _from_text(cls, text: str, *, where: str, default_name: str,
                   path: Path | None) -> ParameterSet:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            message = " ".join(str(exc).split())
            raise CamberError(f"{where}: invalid TOML: {message}") from None
        return cls._from_document(data, name=default_name, where=where, path=path)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, name: str = "",
                  where: str = "<dict>") -> ParameterSet:
        """Build a parameter set from a dict shaped like a parsed TOML file.

        Parameters
        ----------
        data : mapping
            Either the whole document, ``{"set": {...}, "parameters": {...}}``, or -- when it has
            neither a ``"set"`` nor a ``"parameters"`` key -- the ``[parameters]`` table alone,
            ``{"m_s": {"value": 320.0, "unit": "kg"}, "g": 9.81}``.  Values are in the given
            units and are converted to SI.
        name : str, optional
            Name used when there is no ``[set] name``.
        where : str, optional
            Origin named in error messages.

        Returns
        -------
        ParameterSet

        Raises
        ------
        CamberError
            On any validation failure (see the module docstring), naming *where* and the key.
        """
        if not isinstance(data, Mapping):
            raise CamberError(f"{where}: expected a table (dict), got {_describe(data)}")
        if "set" not in data and "parameters" not in data:
            data = {"parameters": data}
        return cls._from_document(data, name=name, where=where, path=None)

    @classmethod
    def _from_document(cls, data: Mapping[str, Any], *, name: str, where: str,
                       path: Path | None) -> ParameterSet:
        unknown = [key for key in data if key not in _TOP_KEYS]
        if unknown:
            raise CamberError(f"{where}: unknown top-level key {unknown[0]!r}; valid: "
                              f"{', '.join(_TOP_KEYS)}")
        header = data.get("set", {})
        if not isinstance(header, Mapping):
            raise CamberError(f"{where}: 'set' must be a table, got {_describe(header)}")
        unknown = [key for key in header if key not in _SET_KEYS]
        if unknown:
            raise CamberError(f"{where}: unknown key {unknown[0]!r} in [set]; valid: "
                              f"{', '.join(_SET_KEYS)}")
        for key in _SET_KEYS:
            if key in header and not isinstance(header[key], str):
                raise CamberError(f"{where}: [set] {key} must be a string, got "
                                  f"{_describe(header[key])}")
        if "parameters" not in data:
            raise CamberError(f"{where}: missing [parameters] table")
        table = data["parameters"]
        if not isinstance(table, Mapping):
            raise CamberError(f"{where}: 'parameters' must be a table, got {_describe(table)}")
        parameters = [_read_entry(key, entry, where) for key, entry in table.items()]
        return cls(header.get("name", name), parameters, source=header.get("source", ""),
                   path=path, where=where)

    # -- views ---------------------------------------------------------------------------
    def as_floats(self) -> dict[str, float]:
        """``{name: SI value}`` for every parameter, in order."""
        return {name: p.value for name, p in self._params.items()}

    def symbols(self) -> dict[str, sympy.Symbol]:
        """``{name: Symbol(name, real=True)}`` for every parameter, in order."""
        return {name: p.symbol for name, p in self._params.items()}

    def defaults(self) -> dict[sympy.Symbol, float]:
        """``{Symbol(name, real=True): SI value}``, ready for ``expr.subs(...)``."""
        return {p.symbol: p.value for p in self._params.values()}

    # -- derived sets and checks ---------------------------------------------------------
    def updated(self, overrides: Mapping[str, float], *, where: str = "") -> ParameterSet:
        """A copy with some values replaced.

        Parameters
        ----------
        overrides : mapping of str to float
            New values, **in SI** (the parameter's unit is kept).
        where : str, optional
            Who overrides, e.g. ``"--set k_s=..."``; recorded as the new ``source`` of each
            overridden parameter (``"override"`` if empty) and named in error messages.

        Returns
        -------
        ParameterSet
            Same name, source and path; overridden parameters keep their description.

        Raises
        ------
        CamberError
            For an unknown name (the message lists the valid names), a non-numeric or
            non-finite value, or a value of the wrong sign for its dimension.
        """
        prefix = f"{self._origin}: {where}" if where else self._origin
        for key in overrides:
            if key not in self._params:
                raise CamberError(f"{prefix}: unknown parameter {key!r}; valid: "
                                  f"{', '.join(self._params) or '(none)'}")
        new: list[Parameter] = []
        for name, parameter in self._params.items():
            if name in overrides:
                number = _as_number(overrides[name])
                if number is None or not math.isfinite(number):
                    raise CamberError(f"{prefix}: parameter {name!r} must be a finite number, "
                                      f"got {_describe(overrides[name])}")
                parameter = replace(parameter, value=number, source=where or "override")
            new.append(parameter)
        return ParameterSet(self.name, new, source=self.source, path=self.path,
                            where=self._origin if self.path is None else "")

    def require(self, names_and_units: Mapping[str, str], *, where: str = "") -> None:
        """Check that the set has the parameters a model needs, in the right dimensions.

        Parameters
        ----------
        names_and_units : mapping of str to str
            ``{name: expected unit}``, e.g. ``{"m_s": "kg", "k_s": "N/m", "zeta": ""}``.  Any
            spelling of the unit works (``"N/mm"`` expects a stiffness); only the dimension
            is compared.
        where : str, optional
            Who requires them (e.g. a model name), named in error messages.

        Raises
        ------
        CamberError
            ``"<file>: missing parameter(s) 'k_s' (N/m) required by <where>; have: ..."`` for
            missing names, or, for a wrong dimension,
            ``"<file>: parameter 'k_s' has unit 'kg' (mass) but <where> expects 'N/m' (stiffness)"``.

        Notes
        -----
        A parameter with an unspecified unit (a bare number in the file) is accepted for any
        expected unit, and the expected SI unit is recorded on it (so a later ``require`` with a
        different dimension fails, and the sign rules are then applied).
        """
        by = f" required by {where}" if where else ""
        expected = {name: dimension(unit, where=f"{self._origin}: required parameter {name!r}")
                    for name, unit in names_and_units.items()}
        missing = [name for name in expected if name not in self._params]
        if missing:
            listed = ", ".join(f"{name!r} ({expected[name] or 'dimensionless'})"
                               for name in missing)
            raise CamberError(f"{self._origin}: missing parameter{'s' if len(missing) > 1 else ''}"
                              f" {listed}{by}; have: {', '.join(self._params) or '(none)'}")
        for name, unit in expected.items():
            parameter = self._params[name]
            if parameter.unit is None:
                recorded = replace(parameter, unit=unit)
                _check_physical(recorded, self._origin)
                self._params[name] = recorded
            elif parameter.unit != unit:
                who = where or "the model"
                raise CamberError(f"{self._origin}: parameter {name!r} has unit "
                                  f"{parameter.unit!r} ({_dimension_word(parameter.unit)}) but "
                                  f"{who} expects {unit!r} ({_dimension_word(unit)})")

    # -- output --------------------------------------------------------------------------
    def to_toml(self) -> str:
        """The set as TOML text in the format of the module docstring, values in SI.

        Returns
        -------
        str
            ``ParameterSet.from_toml_string(pset.to_toml()) == pset`` holds exactly (floats
            are written with ``repr``, which round-trips).
        """
        lines = ["[set]", f"name = {_toml_string(self.name)}"]
        if self.source:
            lines.append(f"source = {_toml_string(self.source)}")
        lines += ["", "[parameters]"]
        for name, p in self._params.items():
            key = name if _is_bare_key(name) else _toml_string(name)
            number = repr(p.value)
            if p.unit is None and not p.description and not p.source:
                lines.append(f"{key} = {number}")
                continue
            fields = [f"value = {number}"]
            if p.unit is not None:
                fields.append(f"unit = {_toml_string(p.unit)}")
            if p.description:
                fields.append(f"description = {_toml_string(p.description)}")
            if p.source:
                fields.append(f"source = {_toml_string(p.source)}")
            lines.append(f"{key} = {{ {', '.join(fields)} }}")
        return "\n".join(lines) + "\n"


def load_parameter_set(path: str | Path) -> ParameterSet:
    """Read a parameter set from a TOML file; alias of :meth:`ParameterSet.from_toml`."""
    return ParameterSet.from_toml(path)


# -- helpers ---------------------------------------------------------------------------------
_KIND_WORDS: dict[str, str] = {
    "": "dimensionless", "kg": "mass", "m": "length", "s": "time", "rad": "angle",
    "N": "force", "N/m": "stiffness", "N*s/m": "damping", "kg*m^2": "inertia",
    "N*m": "torque", "N*m/rad": "rotational stiffness", "N/rad": "cornering stiffness",
    "m/s": "speed", "m/s^2": "acceleration", "Hz": "frequency", "Pa": "pressure",
}


def _dimension_word(si_unit: str) -> str:
    return _KIND_WORDS.get(si_unit, si_unit or "dimensionless")


def _read_entry(key: object, entry: object, where: str) -> Parameter:
    """One ``[parameters]`` entry -> Parameter (SI), or CamberError naming file and key."""
    problem = _name_problem(key)
    if problem is not None:
        raise CamberError(f"{where}: parameter key {key!r} {problem}")
    assert isinstance(key, str)
    at = f"{where}: parameter {key!r}"
    if isinstance(entry, Mapping):
        unknown = [k for k in entry if k not in _PARAM_KEYS]
        if unknown:
            raise CamberError(f"{at}: unknown field {unknown[0]!r}; valid: "
                              f"{', '.join(_PARAM_KEYS)}")
        if "value" not in entry:
            raise CamberError(f"{at}: missing 'value'")
        raw, unit = entry["value"], entry.get("unit")
        description, source = entry.get("description", ""), entry.get("source", "")
        for field, text in (("description", description), ("source", source)):
            if not isinstance(text, str):
                raise CamberError(f"{at}: {field} must be a string, got {_describe(text)}")
    else:
        raw, unit, description, source = entry, None, "", ""
    number = _as_number(raw)
    if number is None:
        raise CamberError(f"{at}: value must be a number, got {_describe(raw)}")
    if not math.isfinite(number):
        raise CamberError(f"{at}: value must be finite, got {raw!r}")
    si_unit: str | None = None
    if unit is not None:
        number, si_unit = to_si(number, unit, where=at)
        if not math.isfinite(number):
            raise CamberError(f"{at}: value {raw!r} {unit} is not finite in SI")
    return Parameter(key, number, si_unit, description=description, source=source)


def _is_bare_key(name: str) -> bool:
    return name.isascii() and all(c.isalnum() or c in "_-" for c in name) and bool(name)


def _toml_string(text: str) -> str:
    """A TOML basic string (double-quoted, escaped) for *text*."""
    out = ['"']
    for char in text:
        code = ord(char)
        if char == '"':
            out.append('\\"')
        elif char == "\\":
            out.append("\\\\")
        elif char == "\n":
            out.append("\\n")
        elif char == "\t":
            out.append("\\t")
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04X}")
        else:
            out.append(char)
    out.append('"')
    return "".join(out)


# -- optional dependencies and notebook display ----------------------------------------------
# Shared by every layer (``camber.symbolic`` is the lowest, so they live here); ``camber.interop``
# re-exports them for users.

#: optional package -> the extra of camber that installs it (``pip install 'camber[<extra>]'``)
OPTIONAL_EXTRAS: dict[str, str] = {"pandas": "pandas", "control": "control"}


def optional_module(name: str, purpose: str = "") -> ModuleType:
    """Import an optional dependency on first use (the core install is casadi, sympy, numpy and matplotlib).

    Parameters
    ----------
    name : str
        Module name, a key of :data:`OPTIONAL_EXTRAS` (``"pandas"``, ``"control"``).
    purpose : str, optional
        What needs it (``"SimulationResult.to_frame"``), named in the error.

    Returns
    -------
    module

    Raises
    ------
    CamberError
        ``"SimulationResult.to_frame needs pandas, which is not installed: pip install 'camber[pandas]'"``.
    """
    try:
        return importlib.import_module(name)
    except ImportError:
        extra = OPTIONAL_EXTRAS.get(name, name)
        who = f"{purpose} needs" if purpose else "this needs"
        raise CamberError(f"{who} {name}, which is not installed: pip install 'camber[{extra}]'") from None


def format_value(value: object, digits: int = 7) -> str:
    """A table cell's text: floats with ``digits`` significant digits (``nan``, ``inf`` as such),
    booleans and text as they are, ``None`` as empty."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, Real):
        return f"{float(value):.{digits}g}"
    return str(value)


def html_table(columns: Iterable[str], rows: Iterable[Iterable[object]], caption: str = "",
               notes: Iterable[str] = (), digits: int = 7) -> str:
    """An HTML ``<table>`` for Jupyter's ``_repr_html_``: a header row, one ``<tr>`` per row.

    Parameters
    ----------
    columns : iterable of str
        Header cells.
    rows : iterable of iterables
        Body cells; numbers are formatted by :func:`format_value` with ``digits`` significant
        digits, everything is HTML-escaped.
    caption : str, optional
        The table's ``<caption>``.
    notes : iterable of str, optional
        Lines after the table (``<p>`` each).
    digits : int
        Significant digits of numbers.

    Returns
    -------
    str
    """
    esc = html.escape
    out = ["<table>"]
    if caption:
        out.append(f"<caption>{esc(caption)}</caption>")
    out.append("<thead><tr>" + "".join(f"<th>{esc(str(c))}</th>" for c in columns) + "</tr></thead>")
    out.append("<tbody>")
    for row in rows:
        out.append("<tr>" + "".join(f"<td>{esc(format_value(v, digits))}</td>" for v in row) + "</tr>")
    out.append("</tbody></table>")
    out += [f"<p>{esc(str(n))}</p>" for n in notes]
    return "\n".join(out)
