"""FSAE Tire Test Consortium (TTC) data files: the ``.dat`` text layout and ``.mat`` (MATLAB v5).

Layout of a ``.dat`` file: one header line (the run description), a row of channel names, a row
of their units, then the data, one row per sample, values separated by tabs::

    Run 8: 18.0x6.0-10 R25B, 7 in rim, cornering
    ET    V    N    SA   IA   RL   RE   P    FX   FY   FZ   MX   MZ   NFX  NFY  RST  TSTI TSTC TSTO AMBTMP SR   SL
    s     kph  rpm  deg  deg  cm   cm   kPa  N    N    N    N-m  N-m  none none degC degC degC degC degC   none none
    0.000 40.2 ...

The ``.mat`` files hold one variable per channel (column vectors named as above) and, in the files
the TTC distributes, a ``channel`` struct array with fields ``name`` and ``units``; without it the
units are the metric ones of the example above (:data:`TTC_METRIC_UNITS`).  Files in US units
(mph, psi, lb, ft-lb, in) are converted too.

Axes and signs
--------------
TTC data are in SAE J670 tyre axes: x forward, y to the right, z down.  camber uses ISO-W (x
forward, y left, z up; TNO MF-Tyre, TYDEX W).  Both are right-handed and share the x axis; ISO-W is
SAE turned by 180 deg about x, so every y and z component changes sign and x components do not.
Slip angles follow their frames: SAE measures the slip angle about its z (down), ISO-W about z up,
so the same physical slip has opposite signs.  Worked through: a contact patch sliding to the left
(the velocity points left of the wheel heading) has a positive ISO-W slip angle and the road pushes
the tyre to the right, negative ISO-W ``Fy``; in SAE axes the same state has a negative ``SA``
and a positive ``FY``.  So (this reader, :func:`read_ttc`):

==========  ===================  ============================================================
camber      from TTC             why
==========  ===================  ============================================================
``Fz``      ``-FZ``              z flips: the load is negative in SAE (``FZ < 0``), positive in ISO-W
``alpha``   ``-SA``              a rotation about z: z flips
``gamma``   ``IA``               a rotation about x, shared: positive = top of the wheel to the right in both
``kappa``   ``SR`` (or ``SL``)   TTC slip ratio ``SR = Re Omega / V - 1`` is positive when driving, like kappa
``Fx``      ``FX``               x shared
``Fy``      ``-FY``              y flips
``Mx``      ``MX``               about x, shared
``My``      ``-MY``              about y (when present; TTC files usually have none)
``Mz``      ``-MZ``              about z
``vx``      ``V``                road speed
``p``       ``P``                inflation pressure
==========  ===================  ============================================================

This matches the conversion camber applies to Maalej's SAE tables (``alpha = -alpha_SAE``, ``Fy =
-Fy_SAE``, ``Mz = -Mz_SAE``, :func:`camber.io.tyre_data.read_tyre_data`), and the shape of the
curves is unchanged: in both frames a free-rolling tyre's lateral force has a negative slope in
slip angle.  ``SR`` uses the effective rolling radius ``RE`` (the radius the Magic Formula's kappa
uses); ``SL``, from the loaded radius, is available with ``slip='SL'``.  ``ET`` (elapsed time) is
not a tyre input: it is listed as an ignored column, which tells :func:`camber.fit` the file is a
continuous rig log to split into steady bins.
"""

from __future__ import annotations

from pathlib import Path
from typing import Iterable, Mapping, Sequence

import numpy as np

from camber.codegen.files import atomic_write
from camber.ocp.fitting.data import CHANNELS, INPUTS, TyreData
from camber.symbolic.errors import CamberError, one_of

__all__ = ["read_ttc", "write_ttc", "TTC_CHANNELS", "TTC_METRIC_UNITS", "TTC_SIGNS"]

#: camber column -> (TTC channel, sign applied to the TTC value after unit conversion)
TTC_CHANNELS: dict[str, tuple[str, float]] = {
    "Fz": ("FZ", -1.0), "alpha": ("SA", -1.0), "gamma": ("IA", 1.0), "kappa": ("SR", 1.0), "vx": ("V", 1.0),
    "p": ("P", 1.0), "Fx": ("FX", 1.0), "Fy": ("FY", -1.0), "Mx": ("MX", 1.0), "My": ("MY", -1.0),
    "Mz": ("MZ", -1.0),
}
#: sign of each camber column relative to its TTC channel (SAE -> ISO-W)
TTC_SIGNS: dict[str, float] = {k: s for k, (_, s) in TTC_CHANNELS.items()}
#: units of the metric TTC files (used for a .mat file without a ``channel`` struct)
TTC_METRIC_UNITS: dict[str, str] = {
    "ET": "s", "V": "kph", "N": "rpm", "SA": "deg", "IA": "deg", "RL": "cm", "RE": "cm", "P": "kPa",
    "FX": "N", "FY": "N", "FZ": "N", "MX": "N-m", "MY": "N-m", "MZ": "N-m", "NFX": "none", "NFY": "none",
    "RST": "degC", "TSTI": "degC", "TSTC": "degC", "TSTO": "degC", "AMBTMP": "degC", "SR": "none", "SL": "none",
}
#: TTC unit written for each camber column by :func:`write_ttc` (metric TTC units)
_WRITE_UNITS = {"Fz": "N", "alpha": "deg", "gamma": "deg", "kappa": "none", "vx": "kph", "p": "kPa",
                "Fx": "N", "Fy": "N", "Mx": "N-m", "My": "N-m", "Mz": "N-m"}


def _split(line: str) -> list[str]:
    """Cells of a .dat row: tab-separated when the row has tabs (units such as 'deg C' may hold
    blanks), otherwise blank-separated."""
    if "\t" in line:
        return [c.strip() for c in line.rstrip("\r\n").split("\t")]
    return line.split()


def _read_dat(path: Path) -> tuple[list[str], list[str], np.ndarray, np.ndarray, str, int]:
    """(names, units, values rows x channels, line numbers, header text, names line)."""
    try:
        text = path.read_bytes().decode("utf-8-sig", errors="replace")
    except OSError as exc:
        raise CamberError(f"{path}: cannot read: {exc.strerror or exc}") from None
    lines = text.splitlines()
    head = None
    for i, line in enumerate(lines[:6]):
        cells = _split(line)
        if "FZ" in cells and "SA" in cells:
            head = i
            break
    if head is None:
        raise CamberError(f"{path}: no channel-name row (ET V N SA IA ... FZ ...) in the first 6 lines; "
                          "not an FSAE TTC .dat file")
    names = _split(lines[head])
    if head + 1 >= len(lines):
        raise CamberError(f"{path}:{head + 1}: no units row after the channel names (expected units such as "
                          "s kph deg N ...)")
    units = _split(lines[head + 1])
    if units and all(_is_float(u) for u in units):   # a data row where the units belong: never read it as units
        raise CamberError(f"{path}:{head + 1}: no units row after the channel names (expected units such as "
                          "s kph deg N ...)")
    if len(units) != len(names):
        raise CamberError(f"{path}:{head + 2}: units row has {len(units)} entries, the channel row "
                          f"(line {head + 1}) has {len(names)}")
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise CamberError(f"{path}:{head + 1}: channel{'s' if len(dup) > 1 else ''} {', '.join(dup)} given twice")
    body = [(i, line) for i, line in enumerate(lines[head + 2:], start=head + 3) if line.strip()]
    rows, numbers = [], []
    for lineno, line in body:
        cells = _split(line)
        if len(cells) != len(names):
            raise CamberError(f"{path}:{lineno}: data row has {len(cells)} values, the channel row "
                              f"(line {head + 1}) has {len(names)}")
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            j = next(k for k, c in enumerate(cells) if not _is_float(c))
            raise CamberError(f"{path}:{lineno}: channel '{names[j]}': '{cells[j]}' is not a number") from None
        numbers.append(lineno)
    if not rows:
        raise CamberError(f"{path}: no data rows after the units row (line {head + 2})")
    return names, units, np.array(rows, float), np.array(numbers, int), "\n".join(lines[:head]), head + 1


def _is_float(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def _loadmat(path: Path) -> dict:
    try:
        import scipy.io
    except ImportError:
        raise CamberError(f"{path}: reading .mat files needs scipy: pip install 'camber[mat]'") from None
    try:
        return scipy.io.loadmat(str(path), squeeze_me=True, struct_as_record=False)
    except (OSError, ValueError, NotImplementedError, TypeError) as exc:
        raise CamberError(f"{path}: cannot read as a MATLAB .mat file (v5-v7.2): {exc}") from None


def _read_mat(path: Path, units: Mapping[str, str] | None) -> tuple[list[str], list[str], np.ndarray, np.ndarray, str]:
    mat = _loadmat(path)
    table = {}
    if "channel" in mat:
        ch = np.atleast_1d(mat["channel"])
        try:
            table = {str(c.name).strip(): str(c.units).strip() for c in ch}
        except AttributeError:
            raise CamberError(f"{path}: variable 'channel' is not a struct array with fields name and units") from None
    names = [k for k in mat if not k.startswith("__") and k not in ("channel", "source", "testid", "tireid")
             and isinstance(mat[k], np.ndarray) and mat[k].dtype.kind in "fiu" and mat[k].ndim <= 1]
    if "FZ" not in names or "SA" not in names:
        raise CamberError(f"{path}: no FZ and SA variables; not an FSAE TTC .mat file (variables: "
                          f"{', '.join(k for k in mat if not k.startswith('__'))})")
    n = np.atleast_1d(mat["FZ"]).size
    bad = [k for k in names if np.atleast_1d(mat[k]).size != n]
    if bad:
        raise CamberError(f"{path}: channel '{bad[0]}' has {np.atleast_1d(mat[bad[0]]).size} values, FZ has {n}")
    given = dict(units or {})
    unit_list = [given.get(k, table.get(k, TTC_METRIC_UNITS.get(k, ""))) for k in names]
    values = np.column_stack([np.atleast_1d(mat[k]).astype(float) for k in names])
    header = str(mat.get("source", "")) + (f" {mat['testid']}" if "testid" in mat else "")
    return names, unit_list, values, np.arange(1, n + 1), header.strip()


def read_ttc(path: str | Path, *, channels: Iterable[str] | None = None, slip: str = "SR",
             units: Mapping[str, str] | None = None) -> TyreData:
    """Read an FSAE TTC ``.dat`` or ``.mat`` file as tyre data in SI, ISO-W.

    Signs are converted from SAE to ISO-W as the module docstring derives (:data:`TTC_SIGNS`):
    ``Fz = -FZ``, ``alpha = -SA``, ``gamma = IA``, ``kappa = SR``, ``Fx = FX``, ``Fy = -FY``,
    ``Mx = MX``, ``My = -MY``, ``Mz = -MZ``; units by the units row (``.dat``) or the ``channel``
    struct (``.mat``) to SI (kph -> m/s, deg -> rad, kPa or psi -> Pa, lb -> N, ft-lb -> N m ...).
    Other channels (ET, N, RL, RE, NFX, NFY, temperatures, the other slip ratio) are listed in
    ``notes`` as ignored.  The range checks of :func:`camber.io.tyre_data.read_tyre_data` apply
    (rows with ``Fz < 0`` after conversion, i.e. the wheel off the belt, are left out).

    Parameters
    ----------
    path : str or Path
        ``.dat`` (text) or ``.mat`` (MATLAB v5; needs scipy).
    channels : iterable of str, optional
        Measured channels to read (among Fx, Fy, Mx, My, Mz); default every one present.
    slip : {'SR', 'SL'}
        The TTC slip ratio read as kappa: ``SR`` (effective radius, default) or ``SL`` (loaded
        radius).
    units : mapping, optional
        Units of ``.mat`` channels by TTC name, overriding the file's ``channel`` struct and the
        metric defaults (e.g. ``{"FZ": "lb", "P": "psi", "V": "mph"}``).

    Returns
    -------
    TyreData
        ``lines`` are file lines (``.dat``) or 1-based sample numbers (``.mat``).

    Raises
    ------
    CamberError
        One line naming the file (and line and channel): unreadable file, no channel-name row,
        no units row (the row after the names holds only numbers: a file without its units row
        is refused rather than guessed), a units row or data row of the wrong length, a non-number, a missing FZ, SA or slip
        channel, a unit unknown or of the wrong kind, a requested channel missing, scipy missing
        for ``.mat``.
    """
    from camber.io.tyre_checks import checked_data, source_unit_factor

    path = Path(path)
    if slip not in ("SR", "SL"):
        raise one_of("TTC slip channel", slip, ("SR", "SL"), sort=False)
    wanted = list(CHANNELS) if channels is None else list(channels)
    for c in wanted:
        if c not in CHANNELS:
            raise one_of("channel", c, CHANNELS, context=str(path), sort=False)
    if path.suffix.lower() == ".mat":
        names, unit_list, values, lines, header = _read_mat(path, units)
        where = {k: f"{path}: channel '{k}'" for k in names}
    else:
        names, unit_list, values, lines, header, head = _read_dat(path)
        where = {k: f"{path}:{head + 1}: channel '{k}'" for k in names}   # the units row (head: names row)
    mapping = dict(TTC_CHANNELS, kappa=(slip, 1.0))
    missing = [mapping[k][0] for k in ("Fz", "alpha", "kappa") if mapping[k][0] not in names]
    if missing:
        raise CamberError(f"{path}: missing channel{'s' if len(missing) > 1 else ''} {', '.join(missing)}; "
                          f"found: {', '.join(names)}")
    absent = [c for c in wanted if mapping[c][0] not in names] if channels is not None else []
    if absent:
        raise CamberError(f"{path}: requested channel{'s' if len(absent) > 1 else ''} {', '.join(absent)} "
                          f"({', '.join(mapping[c][0] for c in absent)}) not found; found: {', '.join(names)}")
    inputs, outputs, used = {}, {}, set()
    for key, (name, sign) in mapping.items():
        if name not in names or (key in CHANNELS and key not in wanted):
            continue
        j = names.index(name)
        factor = source_unit_factor(unit_list[j], key, where[name])
        v = sign * factor * values[:, j] + 0.0
        (outputs if key in CHANNELS else inputs)[key] = v
        used.add(name)
    if not outputs:
        raise CamberError(f"{path}: no measured channel (FX, FY, MX, MY, MZ); found: {', '.join(names)}")
    notes = [f"{path}: FSAE TTC data converted from SAE to ISO-W axes: Fz = -FZ, alpha = -SA, gamma = IA, "
             f"kappa = {slip}, Fy = -FY, Mz = -MZ" + (", My = -MY" if "My" in outputs else "")]
    if header:
        notes.append(f"{path}: header: {' '.join(header.split())}")
    ignored = [n for n in names if n not in used]
    if ignored:
        notes.append(f"{path}: ignored column(s) {', '.join(ignored)}")
    return checked_data(path, {k: inputs[k] for k in INPUTS if k in inputs}, outputs, lines, notes)


def write_ttc(path: str | Path, data: TyreData, *, time: Sequence[float] | None = None,
              header: str = "", force: bool = False) -> Path:
    """Write tyre data in the FSAE TTC layout (``.dat`` text or ``.mat``), SAE axes, atomically.

    The inverse of :func:`read_ttc`: SAE signs (``FZ = -Fz``, ``SA = -alpha``, ``FY = -Fy``,
    ``MZ = -Mz``, ``MY = -My``) and metric TTC units (N, N-m, deg, kph, kPa, slip ratio ``SR``
    dimensionless).  ``.dat``: the header line, the channel-name row, the units row and
    tab-separated rows with round-trip precision.  ``.mat``: one column vector per channel plus
    the ``channel`` struct (``name``, ``units``) and ``source``; needs scipy.

    Parameters
    ----------
    path : str or Path
        Ends in ``.dat`` or ``.mat``.
    data : TyreData
        SI, ISO-W.
    time : sequence of float, optional
        Elapsed time of each sample [s], written as channel ``ET`` first.
    header : str
        The first line of a ``.dat`` file (default: the data's source); ``source`` in a ``.mat``.
    force : bool
        Replace an existing file.

    Returns
    -------
    Path

    Raises
    ------
    CamberError
        Wrong suffix, ``path`` exists without ``force``, ``time`` of the wrong length, scipy
        missing for ``.mat``.
    """
    from camber.io.tyre_checks import source_unit_factor

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".dat", ".mat"):
        raise CamberError(f"{path}: the TTC layout is written as .dat or .mat")
    cols = [k for k in INPUTS if k in data.inputs and k in TTC_CHANNELS] + [c for c in CHANNELS if c in data.outputs]
    names = [TTC_CHANNELS[k][0] for k in cols]
    units = [_WRITE_UNITS[k] for k in cols]
    vals = [TTC_SIGNS[k] * (data.inputs[k] if k in data.inputs else data.outputs[k])
            / source_unit_factor(_WRITE_UNITS[k], k, "write_ttc") + 0.0 for k in cols]
    if time is not None:
        t = np.asarray(time, float).ravel()
        if t.size != len(data):
            raise CamberError(f"write_ttc: time has {t.size} values, the data {len(data)}")
        names, units, vals = ["ET"] + names, ["s"] + units, [t] + vals
    text = header or data.source or "camber tyre data"
    if suffix == ".mat":
        try:
            import scipy.io
        except ImportError:
            raise CamberError(f"{path}: writing .mat files needs scipy: pip install 'camber[mat]'") from None
        channel = np.array([(n, u) for n, u in zip(names, units)], dtype=[("name", object), ("units", object)])
        content = {n: np.asarray(v, float).reshape(-1, 1) for n, v in zip(names, vals)}
        content.update(channel=channel, source=text)
        with atomic_write(path, "wb", force=force) as fh:
            scipy.io.savemat(fh, content)
        return path
    rows = np.column_stack(vals) if vals else np.zeros((len(data), 0))
    out = [" ".join(text.split()), "\t".join(names), "\t".join(units)]
    out += ["\t".join(repr(float(x)) for x in row) for row in rows]
    with atomic_write(path, "w", force=force) as fh:
        fh.write("\n".join(out) + "\n")
    return path
