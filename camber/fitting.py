"""The front door to fitting: data file (or TyreData) in, fitted .tir (or TOML) and a report out.

>>> result = camber.fit("rig.csv", model="mf61", mode="all", start="mf61_example.tir",
...                     out="fitted.tir", report="fit-report")

The fitted coefficients are written first (atomically); the report (figures of data against the
fit per load and camber, and a summary table) is drawn afterwards, so a plotting problem never
loses a result.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Callable, Mapping

import numpy as np

from camber.codegen.files import atomic_write, check_writable
from camber.ocp.fitting import FIXED_QUANTITIES, FitResult, TyreData, fit_tyre
from camber.symbolic.errors import CamberError, one_of

__all__ = ["fit", "MODELS", "write_fitted_tir", "DEFAULT_START"]

MF_MODELS = ("mf52", "mf61", "mf62")
CLASSIC = ("pacejka87", "dugoff", "segel", "polynomial")
MODELS = MF_MODELS + CLASSIC
DEFAULT_START = "pacejka_book_defaults.tir"
_FITTYP = {"mf52": 6, "mf61": 61, "mf62": 62}


def _data(data) -> TyreData:
    if isinstance(data, TyreData):
        return data
    from camber.io.tyre_data import read_tyre_data

    return read_tyre_data(data)


def write_fitted_tir(result: FitResult, template, path, force: bool = False) -> Path:
    """Write ``result.values`` into a copy of the template .tir (keys updated in place, missing ones
    added in their sections), with FITTYP set to the fitted version; atomically."""
    from camber.io.tir import TirFile, read_tir

    tir = template if isinstance(template, TirFile) else read_tir(template)
    tir = read_tir(tir.path) if tir.path is not None else tir
    check_writable(path, force)
    version = result.model
    if "FITTYP" in tir:
        tir.set("FITTYP", float(_FITTYP[version]))
    else:
        tir.add("FITTYP", float(_FITTYP[version]), section="MODEL")
    for key, value in result.values.items():
        if key in tir:
            if isinstance(tir[key], (int, float)):
                tir.set(key, float(value))
        else:
            try:
                tir.add(key, float(value), comment="fitted by camber")
            except CamberError:
                tir.add(key, float(value), section="MODEL", comment="fitted by camber")
    return tir.write(path, force=force)


def fit(data, model: str = "mf61", mode: str = "all", start=None, out=None, report=None,
        fixed: Mapping[str, float] | None = None, force: bool = False,
        progress: Callable[[str], None] | None = None, **options) -> FitResult:
    """Fit a tyre model to data; optionally write the result and a report.

    Parameters
    ----------
    data : path or TyreData
        CSV file (see :func:`camber.io.tyre_data.read_tyre_data`) or data.
    model : {'mf52', 'mf61', 'mf62', 'pacejka87', 'dugoff', 'segel', 'polynomial'}
    mode : str
        Magic Formula: 'fx0', 'fy0', 'mz0', 'combined', 'mx', 'my' or 'all' (MF-Tool order).
    start : path, optional
        Start .tir file; default the bundled ``pacejka_book_defaults.tir``, in which case the
        fixed quantities FNOMIN [N], UNLOADED_RADIUS [m], LONGVL [m/s], NOMPRES [Pa] must be
        given in ``fixed``.
    out : path, optional
        Where to write the fitted set (.tir for the Magic Formula, .toml for classic models).
    report : path, optional
        Directory for the report (figures and ``report.md``).
    fixed : mapping, optional
        Values of the fixed quantities (override the start file's).
    force : bool
        Overwrite existing output.
    **options
        Passed to :func:`camber.ocp.fitting.fit_tyre` (solver, loss, bounds, weights, hold, ...).
    """
    if model not in MODELS:
        raise one_of("fit model", model, MODELS)
    if out is not None:
        check_writable(out, force)
        suffix = ".tir" if model in MF_MODELS else ".toml"
        if Path(out).suffix.lower() != suffix:
            raise CamberError(f"{out}: {'Magic Formula fits are written as .tir' if suffix == '.tir' else 'classic models are written as TOML parameter sets'}; use a {suffix} file")
    if report is not None and (Path(report) / "report.md").exists() and not force:
        raise CamberError(f"{Path(report) / 'report.md'}: exists; use --force to overwrite")
    d = _data(data)
    if model in MF_MODELS:
        from camber.io.tir import read_tir
        from camber.tyres import _resolve

        template = read_tir(_resolve(start or DEFAULT_START))
        values = template.values_si()
        if start is None:
            missing = [k for k in FIXED_QUANTITIES if k not in (fixed or {}) and not (k == "NOMPRES" and model == "mf52")]
            if missing:
                raise CamberError(f"starting from the defaults needs the fixed quantities {', '.join(missing)} "
                                  "(--fnomin, --r0, --longvl, --nompres)")
        result = fit_tyre(d, model, mode, start=values, fixed=fixed, progress=progress, **options)
        if out is not None:
            write_fitted_tir(result, template, out, force=force)
    else:
        from camber.ocp.fitting.classic import fit_classic_family

        result = fit_classic_family(d, model, progress=progress, **options)
        if out is not None:
            from camber.ocp.fitting.classic import classic_parameter_toml

            with atomic_write(out, "w", force=force) as fh:
                fh.write(classic_parameter_toml(result))
    if report is not None:
        from camber.fit_report import write_report

        write_report(result, d, report, force=force, written=out)
    return result
