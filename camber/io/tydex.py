"""TYDEX measurement files (``.tdx``, TYDEX format release 1.3, as MF-Tool and TNO write them).

A TYDEX file is plain text in blocks, each opened by a keyword line:

``**HEADER``
    ``NAME  description  value`` lines: ``RELEASE`` (format release), ``MEASID``, ``SUPPLIER``,
    ``DATE`` ...
``**COMMENTS``
    Free text.
``**CONSTANTS``
    Quantities held constant over the measurement: ``NAME  description  unit  value`` (for
    example ``FZW ... N 4000``, ``INFLPRES ... kPa 220``, ``INCLANGL ... deg 0``).
``**MEASURCHANNELS``
    One line per data column: ``NAME  description  unit  factor``; the value in ``unit`` is the
    number in the data block times ``factor``.
``**MEASURDATA``
    One row per measurement point, the columns in the order of the channel table, separated by
    blanks.
``**END``
    End of the file.

Entries are written in fixed columns (name 10 characters, description 30, unit 10, then the
value); the reader takes those columns and falls back to blank-separated words (name first, value
last, unit before it) for files written less strictly.  Lines starting with ``!`` are comments.

Axes and signs: the channels with a ``W`` suffix (``FXW``, ``FYW``, ``FZW``, ``MXW``, ``MYW``,
``MZW``) are in TYDEX's W axis system, which *is* camber's ISO-W system (TNO MF-Tyre; origin at
the contact point, x forward along the intersection of the wheel plane and the road, y left in the
road plane, z up; ``FZW`` positive for load, positive ``SLIPANGL`` gives negative ``FYW``), so they
are taken as they are, with units converted to SI (deg -> rad, kN -> N, kPa -> Pa, km/h -> m/s,
% -> fraction ...).  Plain ``FY``, ``FZ`` are in TYDEX's C axis system (at the wheel centre, tilted
with the wheel by the inclination): they are used only when the W channel is absent, rotated into
W axes through ``INCLANGL``.  C-axis moments are not read (moving them to the contact point needs
the loaded radius); give ``MXW``, ``MYW``, ``MZW``.

:func:`read_tydex` returns :class:`~camber.ocp.fitting.data.TyreData`; :func:`parse_tydex` the file's
blocks; :func:`write_tydex` writes the same layout (so data can be exported to MF-Tool and round
trips are exact to rounding).
"""

from __future__ import annotations

import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np

from camber.codegen.files import atomic_write
from camber.ocp.fitting.data import CHANNELS, INPUTS, TyreData
from camber.symbolic.errors import CamberError, CamberWarning, one_of

__all__ = ["TydexEntry", "TydexFile", "parse_tydex", "read_tydex", "write_tydex", "TYDEX_NAMES", "TYDEX_UNITS"]

#: camber column -> TYDEX names it is read from, preferred first (W axes; C-axis FZ/FY last)
TYDEX_NAMES: dict[str, tuple[str, ...]] = {
    "Fz": ("FZW", "FZ"), "kappa": ("LONGSLIP",), "alpha": ("SLIPANGL",), "gamma": ("INCLANGL",),
    "vx": ("LONGVEL",), "p": ("INFLPRES",), "phit": ("TURNSLIP",),
    "Fx": ("FXW", "FX"), "Fy": ("FYW", "FY"), "Mx": ("MXW",), "My": ("MYW",), "Mz": ("MZW",),
}
#: TYDEX unit spelling of camber's SI units (what :func:`write_tydex` writes by default)
TYDEX_UNITS: dict[str, str] = {"Fz": "N", "kappa": "-", "alpha": "rad", "gamma": "rad", "vx": "m/s", "p": "Pa",
                               "phit": "1/m", "Fx": "N", "Fy": "N", "Mx": "Nm", "My": "Nm", "Mz": "Nm"}
_DESCRIPTIONS = {"MEASNUMB": "Number of measurement", "FZW": "Vertical force (W)", "LONGSLIP": "Longitudinal slip",
                 "SLIPANGL": "Slip angle", "INCLANGL": "Inclination angle", "LONGVEL": "Longitudinal velocity",
                 "INFLPRES": "Inflation pressure", "TURNSLIP": "Turn slip", "FXW": "Longitudinal force (W)",
                 "FYW": "Lateral force (W)", "MXW": "Overturning moment (W)", "MYW": "Rolling resistance moment (W)",
                 "MZW": "Aligning moment (W)"}
_BLOCKS = ("**HEADER", "**COMMENTS", "**CONSTANTS", "**MEASURCHANNELS", "**MEASURDATA", "**END")
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eEdD][+-]?\d+)?$")


@dataclass
class TydexEntry:
    """One line of the header, constants or channel table.

    Attributes
    ----------
    name : str
        The TYDEX name (``FZW``, ``SLIPANGL``, ``RELEASE`` ...).
    description : str
    unit : str
        As written (``deg``, ``kN``, ``-`` ...); empty for header entries.
    value : float or str
        The constant's value, the channel's conversion factor, or the header's text.
    line : int
        Line number in the file (1-based).
    """

    name: str
    description: str
    unit: str
    value: float | str
    line: int


@dataclass
class TydexFile:
    """The blocks of a TYDEX file.

    Attributes
    ----------
    path : Path
    header : dict of TydexEntry
        By name.
    comments : list of str
    constants : dict of TydexEntry
        By name; ``value`` in ``unit`` (a float, or the text of a non-numeric constant).
    channels : list of TydexEntry
        The channel table in column order; ``value`` is the conversion factor.
    data : numpy.ndarray
        Rows x channels, the numbers as written (times each channel's factor gives its unit).
    lines : numpy.ndarray of int
        File line of each row.
    complete : bool
        Whether the file ends with ``**END``.
    """

    path: Path
    header: dict = field(default_factory=dict)
    comments: list = field(default_factory=list)
    constants: dict = field(default_factory=dict)
    channels: list = field(default_factory=list)
    data: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    lines: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    complete: bool = False

    def channel(self, name: str) -> np.ndarray:
        """Values of channel ``name`` in its unit (data times the conversion factor)."""
        for j, c in enumerate(self.channels):
            if c.name == name:
                return self.data[:, j] * float(c.value)
        raise one_of("TYDEX channel", name, [c.name for c in self.channels], context=str(self.path), sort=False)


def _number(text: str) -> float | None:
    t = text.strip()
    return float(t.replace("D", "e").replace("d", "e")) if _NUMBER.match(t) else None


def _entry(path: Path, lineno: int, line: str, numeric: bool, what: str) -> tuple[TydexEntry, list[float]]:
    """Split a ``NAME description unit value...`` line: fixed columns (10/30/10) when they fit,
    otherwise words.  Returns the entry and every trailing number (factor and any offsets)."""
    words = line.split()
    if not numeric:   # header: name, then the value in the fixed column or the last word
        value = line[40:].strip() if len(line) > 40 and line[:40].split() and line[:10].strip() == words[0] else ""
        if not value:
            value = words[-1] if len(words) > 1 else ""
        desc = line[10:40].strip() if len(line) > 40 else " ".join(words[1:-1])
        return TydexEntry(words[0], desc, "", value, lineno), []
    fixed = line[50:].split() if len(line) > 50 else []
    if fixed and all(_number(w) is not None for w in fixed) and len(line[40:50].split()) <= 1 \
            and line[:10].strip() == words[0]:
        name, desc, unit, nums = words[0], line[10:40].strip(), line[40:50].strip(), [_number(w) for w in fixed]
    else:
        nums = []
        rest = words[1:]
        while rest and _number(rest[-1]) is not None and len(nums) < 3:
            nums.insert(0, _number(rest.pop()))
        if not nums:
            raise CamberError(f"{path}:{lineno}: {what} '{words[0]}' has no numeric value")
        unit = rest.pop() if rest else ""
        name, desc = words[0], " ".join(rest)
    return TydexEntry(name, desc, unit, nums[0], lineno), nums


def parse_tydex(path: str | Path) -> TydexFile:
    """Read the blocks of a TYDEX file (no unit conversion).

    Parameters
    ----------
    path : str or Path
        A ``.tdx`` file (UTF-8 or Latin-1 text).

    Returns
    -------
    TydexFile

    Raises
    ------
    CamberError
        One line naming the file and line: unreadable file, no ``**MEASURCHANNELS`` or
        ``**MEASURDATA`` block, a channel or constant without a numeric value, a nonzero offset in
        the channel table (not supported: apply it first), a data row whose number of values
        differs from the channel table or that holds a non-number, or no data row.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise CamberError(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")
    out = TydexFile(path)
    block = None
    rows, lines = [], []
    for lineno, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if stripped.startswith("**"):
            key = stripped.split()[0].upper()
            if key not in _BLOCKS:
                raise CamberError(f"{path}:{lineno}: unknown block '{stripped}'; TYDEX blocks: {', '.join(_BLOCKS)}")
            block = key
            if key == "**END":
                out.complete = True
                break
            continue
        if not stripped or stripped.startswith("!"):
            continue
        if block is None:
            raise CamberError(f"{path}:{lineno}: text before the first block; a TYDEX file starts with **HEADER")
        if block == "**HEADER":
            e, _ = _entry(path, lineno, line, False, "header entry")
            out.header[e.name] = e
        elif block == "**COMMENTS":
            out.comments.append(stripped)
        elif block == "**CONSTANTS":
            try:
                e, _ = _entry(path, lineno, line, True, "constant")
            except CamberError:     # a text constant (e.g. the tyre side): the last word, as text
                words = line.split()
                unit = line[40:50].strip() if len(line) > 50 and len(line[40:50].split()) == 1 else ""
                e = TydexEntry(words[0], line[10:40].strip(), unit if unit != words[-1] else "",
                               words[-1] if len(words) > 1 else "", lineno)
            out.constants[e.name] = e
        elif block == "**MEASURCHANNELS":
            e, nums = _entry(path, lineno, line, True, "channel")
            if any(x != 0.0 for x in nums[1:]):
                raise CamberError(f"{path}:{lineno}: channel '{e.name}': nonzero offsets "
                                  f"({', '.join(f'{x:g}' for x in nums[1:])}) are not supported; apply them to the data")
            if e.value == 0.0:
                raise CamberError(f"{path}:{lineno}: channel '{e.name}': conversion factor 0")
            out.channels.append(e)
        else:   # **MEASURDATA
            if not out.channels:
                raise CamberError(f"{path}:{lineno}: data before the channel table (**MEASURCHANNELS)")
            words = stripped.split()
            if len(words) != len(out.channels):
                raise CamberError(f"{path}:{lineno}: data row has {len(words)} values, the channel table "
                                  f"(lines {out.channels[0].line}-{out.channels[-1].line}) has {len(out.channels)}")
            vals = [_number(w) for w in words]
            if any(v is None for v in vals):
                j = next(i for i, v in enumerate(vals) if v is None)
                raise CamberError(f"{path}:{lineno}: channel '{out.channels[j].name}': '{words[j]}' is not a number")
            rows.append(vals)
            lines.append(lineno)
    if not out.channels:
        raise CamberError(f"{path}: no **MEASURCHANNELS block (is this a TYDEX measurement file?)")
    if not rows:
        raise CamberError(f"{path}: no data rows in **MEASURDATA")
    out.data = np.array(rows, float)
    out.lines = np.array(lines, int)
    return out


def _side_note(path: Path, entry: TydexEntry) -> str:
    """The note :func:`read_tydex` keeps for TYRESIDE (the rig side the tyre was mounted on)."""
    side = str(entry.value).strip().upper()
    if side in ("LEFT", "RIGHT"):
        return (f"{path}:{entry.line}: TYRESIDE = '{side}': measured mounted on the {side.lower()}; the data are "
                f"kept as measured (ISO-W, not mirrored), so a .tir fitted from them should state TYRESIDE = '{side}'")
    return f"{path}:{entry.line}: TYRESIDE = '{side}' (no side stated: the data are kept as measured, ISO-W)"


def _gamma_column(tdx: TydexFile, n: int) -> np.ndarray | None:
    from camber.io.tyre_checks import source_unit_factor

    for c in tdx.channels:
        if c.name == "INCLANGL":
            return tdx.channel("INCLANGL") * source_unit_factor(c.unit, "gamma", f"{tdx.path}:{c.line}: channel 'INCLANGL'")
    e = tdx.constants.get("INCLANGL")
    if e is not None:
        return np.full(n, float(e.value) * source_unit_factor(e.unit, "gamma", f"{tdx.path}:{e.line}: constant 'INCLANGL'"))
    return None


def read_tydex(path: str | Path, *, channels: Iterable[str] | None = None) -> TyreData:
    """Read a TYDEX measurement file as tyre data in SI, ISO-W.

    Channels and constants are mapped by name (:data:`TYDEX_NAMES`): ``FZW`` -> ``Fz``,
    ``LONGSLIP`` -> ``kappa``, ``SLIPANGL`` -> ``alpha``, ``INCLANGL`` -> ``gamma``, ``LONGVEL`` ->
    ``vx``, ``INFLPRES`` -> ``p``, ``TURNSLIP`` -> ``phit``, ``FXW``/``FX`` -> ``Fx``, ``FYW`` ->
    ``Fy``, ``MXW``, ``MYW``, ``MZW`` -> ``Mx``, ``My``, ``Mz``.  A quantity held constant (in
    ``**CONSTANTS``) is used at every point when no channel carries it.  W axes are ISO-W, so no
    sign changes; units are converted to SI (:func:`camber.io.tyre_checks.source_unit_factor`).
    C-axis forces (``FY``, ``FZ``, used only without ``FYW``, ``FZW``) are rotated into W axes by
    the inclination gamma: ``Fy_W = Fy_C cos(gamma) - Fz_C sin(gamma)``, ``Fz_W = Fy_C sin(gamma) +
    Fz_C cos(gamma)`` (the C axes are the W axes turned by gamma about x).  Other channels
    (``MEASNUMB``, ``RUNTIME``, ``WHROTSPD`` ...) are listed in ``notes`` as ignored, and so are
    constants not used (a quantity a channel already carries, or one camber does not model).  The
    range checks of :func:`camber.io.tyre_data.read_tyre_data` apply.

    ``TYRESIDE`` (a constant or header entry, ``LEFT`` or ``RIGHT``: the rig side the tyre was
    mounted on) is kept in ``notes`` as ``TYRESIDE = 'LEFT'``.  Nothing is mirrored: the data stay
    as measured, in ISO-W, and a Magic Formula set fitted from them describes the tyre on that side,
    so the ``.tir`` written from the fit should state the same TYRESIDE (``camber.fit`` copies the
    start file's TYRESIDE; set it with ``TirFile.set("TYRESIDE", "LEFT")``).  MF-Tyre mirrors a
    file for the other side of the vehicle by its TYRESIDE (:func:`camber.tyre` with ``mount=``).

    Parameters
    ----------
    path : str or Path
        The ``.tdx`` file.
    channels : iterable of str, optional
        Measured channels to read (among Fx, Fy, Mx, My, Mz); default every one present.

    Returns
    -------
    TyreData
        ``lines`` are the file lines of the data rows; ``notes`` carry the header (RELEASE,
        MEASID, SUPPLIER ...), the constants used, TYRESIDE, the constants not used and the
        ignored channels.

    Raises
    ------
    CamberError
        One line naming the file (and line and channel): see :func:`parse_tydex`; a required
        input (Fz, kappa, alpha) neither a channel nor a constant; a unit of the wrong kind; a
        requested channel missing; no measured channel.
    """
    from camber.io.tyre_checks import checked_data, source_unit_factor

    tdx = parse_tydex(path)
    path = tdx.path
    n = len(tdx.lines)
    names = [c.name for c in tdx.channels]
    wanted = list(CHANNELS) if channels is None else list(channels)
    for c in wanted:
        if c not in CHANNELS:
            raise one_of("channel", c, CHANNELS, context=str(path), sort=False)
    notes = []
    if tdx.header:
        notes.append(f"{path}: TYDEX header " + "; ".join(f"{e.name} {e.value}" for e in tdx.header.values()))
    if not tdx.complete:
        msg = f"{path}: no **END line: the file may be truncated (last data row at line {tdx.lines[-1]})"
        warnings.warn(CamberWarning(msg), stacklevel=3)
        notes.append(msg)
    values, used, constants_used, constant_names = {}, set(), [], set()
    gamma = None
    for key, candidates in TYDEX_NAMES.items():
        if key in CHANNELS and key not in wanted:
            continue
        for name in candidates:
            if name in names:
                c = tdx.channels[names.index(name)]
                v = tdx.channel(name) * source_unit_factor(c.unit, key, f"{path}:{c.line}: channel '{name}'")
                if name in ("FY", "FZ"):   # C axes -> W axes, through the inclination
                    gamma = _gamma_column(tdx, n) if gamma is None else gamma
                    other = "FZ" if name == "FY" else "FY"
                    if gamma is not None and np.any(gamma != 0.0):
                        if other not in names:
                            raise CamberError(f"{path}:{c.line}: channel '{name}' is in C axes and gamma is not zero: "
                                              f"rotating it into W axes needs '{other}' too (or give '{name}W')")
                        o = tdx.channels[names.index(other)]
                        w = tdx.channel(other) * source_unit_factor(o.unit, "Fz" if other == "FZ" else "Fy",
                                                                    f"{path}:{o.line}: channel '{other}'")
                        fy, fz = (v, w) if name == "FY" else (w, v)
                        v = fy * np.cos(gamma) - fz * np.sin(gamma) if name == "FY" else fy * np.sin(gamma) + fz * np.cos(gamma)
                    notes.append(f"{path}: {key} from the C-axis channel {name}, rotated into W axes by gamma")
                values[key] = v
                used.add(name)
                break
            if name in tdx.constants:
                e = tdx.constants[name]
                if not isinstance(e.value, float):
                    raise CamberError(f"{path}:{e.line}: constant '{name}': '{e.value}' is not a number")
                values[key] = np.full(n, float(e.value) * source_unit_factor(e.unit, key, f"{path}:{e.line}: constant '{name}'"))
                constants_used.append(f"{name} = {e.value:g} {e.unit}".rstrip())
                constant_names.add(name)
                break
    missing = [k for k in ("Fz", "kappa", "alpha") if k not in values]
    if missing:
        need = ", ".join(f"{k} ({' or '.join(TYDEX_NAMES[k])})" for k in missing)
        raise CamberError(f"{path}: missing {need}: neither a channel nor a constant; channels: {', '.join(names)}"
                          + (f"; constants: {', '.join(tdx.constants)}" if tdx.constants else ""))
    absent = [c for c in wanted if c not in values] if channels is not None else []
    if absent:
        raise CamberError(f"{path}: requested channel{'s' if len(absent) > 1 else ''} {', '.join(absent)} not found "
                          f"({', '.join('/'.join(TYDEX_NAMES[c]) for c in absent)}); channels: {', '.join(names)}")
    outputs = {c: values[c] for c in CHANNELS if c in values}
    if not outputs:
        raise CamberError(f"{path}: no measured channel ({', '.join('/'.join(TYDEX_NAMES[c]) for c in CHANNELS)}); "
                          f"channels: {', '.join(names)}")
    if constants_used:
        notes.append(f"{path}: constants used at every point: {', '.join(constants_used)}")
    side = tdx.constants.get("TYRESIDE") or tdx.header.get("TYRESIDE")
    if side is not None:
        notes.append(_side_note(path, side))
    unused = [e for name, e in tdx.constants.items() if name != "TYRESIDE" and name not in constant_names]
    if unused:
        notes.append(f"{path}: constants not used: "
                     + ", ".join(f"{e.name} = {e.value:g} {e.unit}".rstrip() if isinstance(e.value, float)
                                 else f"{e.name} = {e.value}" for e in unused))
    ignored = [c for c in names if c not in used]
    if ignored:
        notes.append(f"{path}: ignored column(s) {', '.join(ignored)}")
    inputs = {k: values[k] for k in INPUTS if k in values}
    return checked_data(path, inputs, outputs, tdx.lines.copy(), notes)


def _line(name: str, desc: str, unit: str, value: str) -> str:
    return f"{name:<10}{desc[:29]:<30}{unit:<10}{value}"


def write_tydex(path: str | Path, data: TyreData, *, units: Mapping[str, str] | None = None,
                header: Mapping[str, str] | None = None, comments: Sequence[str] = (),
                constants: bool = True, force: bool = False) -> Path:
    """Write tyre data as a TYDEX 1.3 measurement file (W axes), atomically.

    Blocks: ``**HEADER`` (``RELEASE 1.3``, ``MEASID`` the file's stem, ``SUPPLIER camber``, then
    ``header``), ``**COMMENTS`` (``comments``, the data's source and notes), ``**CONSTANTS`` (the
    inputs with one value at every point, when ``constants``), ``**MEASURCHANNELS`` (``MEASNUMB``,
    the other inputs, then the channels; conversion factor 1) and ``**MEASURDATA``, each value
    with round-trip precision (``repr``), then ``**END``.  Names as in :data:`TYDEX_NAMES` (the W
    ones); signs unchanged (camber's ISO-W is TYDEX's W system).

    Parameters
    ----------
    path : str or Path
    data : TyreData
        SI, ISO-W.
    units : mapping, optional
        Unit to write a column in, by camber name (``{"alpha": "deg", "Fz": "kN", "p": "kPa",
        "vx": "km/h", "kappa": "%"}``); default SI (:data:`TYDEX_UNITS`).
    header : mapping, optional
        Further header entries, name -> text (``{"DATE": "24-Dec-2026"}``).
    comments : sequence of str
    constants : bool
        Write inputs that are the same at every point as constants instead of channels.
    force : bool
        Replace an existing file.

    Returns
    -------
    Path

    Raises
    ------
    CamberError
        If ``path`` exists and ``force`` is false, or a unit is unknown or of the wrong kind.
    """
    from camber.io.tyre_checks import source_unit_factor

    path = Path(path)
    units = dict(units or {})
    for k in units:
        if k not in TYDEX_UNITS:
            raise one_of("column", k, list(TYDEX_UNITS), context="write_tydex units", sort=False)
    n = len(data)
    cols = [k for k in INPUTS if k in data.inputs] + [c for c in CHANNELS if c in data.outputs]
    value = {k: (data.inputs[k] if k in data.inputs else data.outputs[k]) for k in cols}
    unit = {k: units.get(k, TYDEX_UNITS[k]) for k in cols}
    factor = {k: source_unit_factor(unit[k], k, f"write_tydex: unit of {k}") for k in cols}
    const = [k for k in cols if k in INPUTS and constants and n > 0 and np.all(value[k] == value[k][0])]
    chans = [k for k in cols if k not in const]
    out = ["**HEADER", _line("RELEASE", "Release of TYDEX-Format", "", "1.3"),
           _line("MEASID", "Measurement ID", "", path.stem), _line("SUPPLIER", "Data supplier", "", "camber")]
    for k, v in (header or {}).items():
        out.append(_line(str(k), str(k).title(), "", str(v)))
    out.append("**COMMENTS")
    out += [str(c).replace("\n", " ") for c in comments]
    out += ([f"source: {data.source}"] if data.source else []) + [f"note: {str(x).replace(chr(10), ' ')}" for x in data.notes]
    out.append("**CONSTANTS")
    for k in const:
        name = TYDEX_NAMES[k][0]
        out.append(_line(name, _DESCRIPTIONS.get(name, name), unit[k], repr(float(value[k][0] / factor[k]))))
    out.append("**MEASURCHANNELS")
    out.append(_line("MEASNUMB", _DESCRIPTIONS["MEASNUMB"], "-", "1"))
    for k in chans:
        name = TYDEX_NAMES[k][0]
        out.append(_line(name, _DESCRIPTIONS.get(name, name), unit[k], "1"))
    out.append("**MEASURDATA")
    table = np.column_stack([np.arange(1, n + 1, dtype=float)] + [value[k] / factor[k] for k in chans])
    for i, row in enumerate(table):
        out.append(" ".join([str(i + 1)] + [repr(float(x)) for x in row[1:]]))
    out.append("**END")
    with atomic_write(path, "w", force=force) as fh:
        fh.write("\n".join(out) + "\n")
    return path
