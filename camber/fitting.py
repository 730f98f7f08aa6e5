"""The front door to fitting: data file (CSV, TYDEX, FSAE TTC), DataFrame or TyreData in, fitted
.tir (or TOML) and a report out.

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


def _data(data, split: bool | None, progress) -> TyreData:
    """Read the data (a path, a pandas DataFrame with CSV column names, or TyreData); split a
    continuous rig log into steady sweeps (``split=True``, or ``None`` and the data have a time
    column: ``t``/``time`` in CSV, ``ET`` in FSAE TTC files, ``RUNTIME`` in TYDEX) and keep the
    points inside the bins."""
    from camber.io.tyre_data import read_tyre_data, split_sweeps

    d = data if isinstance(data, TyreData) else read_tyre_data(data)
    timed = any("ignored column" in n and any(f"{t}" in n.split("column(s)")[-1].replace(",", " ").split()
                                              for t in ("t", "time", "t_s", "time_s", "ET", "RUNTIME"))
                for n in d.notes)   # ET: FSAE TTC elapsed time; RUNTIME: TYDEX run time
    if split or (split is None and timed):
        sweeps = split_sweeps(d)
        if progress is not None:
            for line in sweeps.summary().splitlines():
                progress(line)
        kept = np.zeros(len(d), bool)
        line_index = {int(v): i for i, v in enumerate(d.lines)}
        for sw in sweeps:
            kept[[line_index[int(v)] for v in sw.data.lines]] = True
        notes = list(d.notes) + [f"split into {len(sweeps)} steady bins; kept {int(kept.sum())} of {len(d)} points"]
        d = d.select(kept)
        d.notes = notes
    return d


CLASSIC_NAMES = {"pacejka87": "pacejka87_fy", "segel": "segel", "dugoff": "dugoff", "polynomial": "polynomial_fy"}


def _mirrored(d: TyreData) -> TyreData:
    """Lateral data given at positive slip angles only, completed by odd symmetry (-alpha, -Fy):
    for the odd classic models this is the same least-squares problem, and it gives the stage
    enough points."""
    if np.any(d.inputs["alpha"] < 0):
        return d
    inputs = {k: np.concatenate([v, -v if k == "alpha" else v]) for k, v in d.inputs.items()}
    outputs = {k: np.concatenate([v, -v if k in ("Fy", "Mz") else v]) for k, v in d.outputs.items()}
    return TyreData(inputs, outputs, np.concatenate([d.lines, d.lines]), d.source,
                    list(d.notes) + ["lateral points mirrored to negative slip angles (odd model)"])


def _fit_classic(d: TyreData, family: str, progress, **options):
    """Fit a classic model family; returns (FitResult, fitted ParameterSet).

    pacejka87, segel, polynomial: the lateral force at zero longitudinal slip; dugoff: Fx and Fy
    together on every point.  The polynomial uses Maalej's two-stage linear least squares.
    """
    from camber.codegen.tyres import compile_tyre
    from camber.ocp.fitting.classic import fit_classic, fit_polynomial, fitted_classic
    from camber.ocp.fitting.result import StageResult
    from camber.symbolic.tyres.classic import build_classic

    name = CLASSIC_NAMES[family]
    if family == "dugoff":
        result = fit_classic(d, name, joint=True, progress=progress, **options)
        return result, fitted_classic(result).parameters
    if "Fy" not in d.outputs:
        raise CamberError(f"{d.source or 'data'}: model '{family}' fits the lateral force; the data have no Fy")
    pure = d.select((np.abs(d.inputs["kappa"]) < 1e-6) & np.isfinite(d.outputs["Fy"]))
    if len(pure) < 3:
        raise CamberError(f"{d.source or 'data'}: fewer than 3 points with Fy at zero longitudinal slip")
    if family == "polynomial":
        extra = {k: v for k, v in options.items()
                 if not (v is None or isinstance(v, bool) or (isinstance(v, str) and v in ("lm", "linear")))}
        if extra:
            raise CamberError(f"model 'polynomial' is fitted by two-stage linear least squares; "
                              f"{', '.join(f'{k}={v!r}' for k, v in extra.items())} does not apply")
        t0 = time.perf_counter()
        pset, info = fit_polynomial(pure, "Fy")
        model = build_classic(name, pset)
        y = compile_tyre(model).forces(*pure.input_matrix(10.0, 0.0)[:6], outputs=("Fy",))["Fy"]
        r = y - pure.outputs["Fy"]
        rmse = float(np.sqrt(np.mean(r**2)))
        stage = StageResult("fy", "Fy", "Fy", list(pset), [], {k: pset[k].value for k in pset}, {}, {}, len(pure),
                            rmse, rmse / (float(np.ptp(pure.outputs["Fy"])) or 1.0), float("nan"), 1, 1,
                            "two-stage linear least squares (Maalej 1988, Eqs. 3.8-3.9)", True,
                            time.perf_counter() - t0, [])
        return FitResult(name, stage.values, [stage], "linear least squares", stage.seconds,
                         list(pure.notes) + list(getattr(info, "notes", []))), pset
    result = fit_classic(_mirrored(pure), name, progress=progress, **options)
    return result, fitted_classic(result).parameters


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
        fixed: Mapping[str, float] | None = None, force: bool = False, split: bool | None = None,
        progress: Callable[[str], None] | None = None, **options) -> FitResult:
    """Fit a tyre model to data; optionally write the result and a report.

    Parameters
    ----------
    data : path, pandas.DataFrame or TyreData
        A file read by :func:`camber.io.tyre_data.read_tyre_data` (``.csv``; TYDEX ``.tdx``;
        FSAE TTC ``.dat``/``.mat`` in SAE axes, converted to ISO-W), a DataFrame whose columns
        follow the CSV naming (unit suffixes honoured; read through the CSV path), or data.
    model : {'mf52', 'mf61', 'mf62', 'pacejka87', 'dugoff', 'segel', 'polynomial'}
    mode : str
        Magic Formula: 'fx0', 'fy0', 'mz0', 'combined', 'mx', 'my' or 'all' (MF-Tool order).
    start : path, optional
        Start .tir file; default the bundled ``pacejka_book_defaults.tir``, in which case the
        fixed quantities FNOMIN [N], UNLOADED_RADIUS [m], LONGVL [m/s], NOMPRES [Pa] must be
        given in ``fixed``.
    out : path, optional
        Where to write the fitted set (.tir for the Magic Formula, .toml for classic models:
        the fitted parameter set in camber's TOML format).
    report : path, optional
        Directory for the report (figures and ``report.md``).
    fixed : mapping, optional
        Values of the fixed quantities (override the start file's).
    force : bool
        Overwrite existing output.
    split : bool, optional
        Split a continuous rig log into steady sweeps by load, camber, pressure and speed bins
        (default: when the file has a time column ``t``/``time``); the bin table is reported.
    progress : callable, optional
        Receives one line per stage and, for stages running longer than about 2 s, one line per
        iteration (see ``verbose``).
    **options
        Passed to :func:`camber.ocp.fitting.fit_tyre` (``solver``, ``loss``, ``bounds``,
        ``weights``, ``hold``, ``max_iter``, ``verbose``, ``progress_after`` ...) or, for the
        classic models, to :func:`camber.ocp.fitting.fit_classic`.  ``model='polynomial'`` is
        linear and refuses other solvers or losses.

    Returns
    -------
    FitResult
        Fitted values (SI), one StageResult per stage (RMSE, iterations, status, intervals).

    Raises
    ------
    CamberError
        Unknown model or mode, unreadable data, an output file that exists (without ``force``)
        or has the wrong suffix, missing fixed quantities, or nothing to fit.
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
    d = _data(data, split, progress)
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
        result, parameter_set = _fit_classic(d, model, progress, **options)
        if out is not None:
            with atomic_write(out, "w", force=force) as fh:
                fh.write(parameter_set.to_toml())
    if report is not None:
        from camber.fit_report import write_report
        from camber.outputs import output_directory

        names = ["report.md"] + [f"fit_{s.name}.png" for s in result.stages]
        with output_directory(report, names, force) as tmp:   # whole or nothing (an error, Ctrl-C)
            write_report(result, d, tmp, force=True, written=out)
    return result
