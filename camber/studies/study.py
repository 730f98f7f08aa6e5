"""Study files: a TOML description of a sweep, run by :func:`run_study` (``camber sweep STUDY.toml``).

The file (every table but ``[model]`` and ``[parameters]`` optional; SI units, bare names)::

    [model]
    name = "quarter_car"            # a bundled model (hyphens or underscores)
    # parameters = "sedan"          # a parameter set (bundled name or .toml file)
    # tire = "mf61_example.tir"     # and any model option: camber.compiled(name, **[model])

    [maneuver]                      # one manoeuvre per case: its metrics ...
    name = "bump"
    options = { speed = 10.0, duration = 1.0 }

    # [kinematics]                  # ... or a kinematic analysis per hardpoint variation (no [model];
    # geometry = "sedan"            #     parameters are then "front.upper_outer.z" = {...} [m],
    # analysis = "parallel-travel"  #     metrics "design:camber_FL", "range:toe_FL" ...)
    # axle = "front"
    # n = 21

    # [fit]                         # ... or one tyre fit per data file (no [model], [parameters] or
    # files = ["data/*.csv"]        #     [sampling]; paths and globs relative to this file; fitted
    # model = "mf61"                #     sets in OUT/fits/<file stem>.tir; metrics "fy0.Fy.rmse" ...)
    # mode = "fy0"
    # start = "mf61_example.tir"
    # coefficients = ["PDY1", "PKY1"]

    # [simulation]                  # ... or one plain simulation per case (instead of [maneuver])
    # duration = 1.0                # [s]
    # dt = 0.001                    # [s]
    # inputs = "bump"               # an open-loop manoeuvre's inputs (camber maneuvers)
    # speed = 10.0                  # [m/s]
    # method = "rk4"
    # output_every = 1
    # x0: the static equilibrium (the default)

    [parameters]                    # the model's parameter names, SI
    k_s = { uniform = [20000.0, 30000.0] }
    c_s = [2000.0, 2500.0, 3000.0]
    m_s = { normal = [320.0, 15.0], min = 250.0 }

    [sampling]
    mode = "latin-hypercube"        # grid | monte-carlo | latin-hypercube
    n = 40                          # cases (not for a grid)
    seed = 1

    [metrics]
    names = ["weighted_rms_z", "dynamic_load_coefficient.FL"]   # default: every scalar metric

    [run]
    backend = "dask"                # dask (LocalCluster unless a scheduler is given) | local
    workers = 2                     # LocalCluster workers
    chunk_size = 10                 # cases per task (default: sweep.default_chunk_size; a resume keeps it)
    native = false                  # run the cases as generated C
    histories = false               # keep every case's time histories (histories.nc / per-case CSV)

Errors are one line naming the file, the table and the key (``study.toml: [sampling] mode: unknown ...``,
``study.toml: [run] chunk_size: expected a positive integer, got 'ten'``); every key's type is in
:data:`TYPES`.
"""

from __future__ import annotations

import json
import sys
import tomllib
from pathlib import Path
from typing import Mapping

from camber.symbolic.errors import CamberError, one_of

from .fits import FIT_KEYS, Fits
from .sampling import MODES
from .sweep import OptionError, SweepResult, check_value, optional, progress_line, sweep
from .tasks import Kinematics, Simulation

__all__ = ["TABLES", "TYPES", "load_study", "run_study", "OUTPUTS"]

#: the tables of a study file and their keys
TABLES = {
    "model": None,             # any key: the model's options (name required)
    "maneuver": ("name", "options"),
    "simulation": ("duration", "dt", "inputs", "speed", "method", "output_every", "check"),
    "kinematics": ("geometry", "analysis", "axle", "n", "range"),
    "fit": FIT_KEYS,
    "parameters": None,        # any parameter name
    "sampling": ("mode", "n", "seed"),
    "metrics": ("names",),
    "run": ("backend", "workers", "chunk_size", "native", "histories", "threads", "retries"),
}
#: the type of each key a study file gives (checked by :func:`load_study`; see :func:`check_value`)
TYPES = {
    ("model", "name"): "text",
    ("maneuver", "name"): "text",
    ("maneuver", "options"): "a table",
    ("simulation", "duration"): "a number",
    ("simulation", "dt"): "a number",
    ("simulation", "speed"): "a number",
    ("simulation", "method"): "text",
    ("simulation", "output_every"): "a positive integer",
    ("simulation", "check"): "true or false",
    ("kinematics", "analysis"): "text",
    ("kinematics", "axle"): "text",
    ("kinematics", "n"): "a positive integer",
    ("kinematics", "range"): "two numbers [low, high]",
    ("sampling", "n"): "a positive integer",
    ("sampling", "seed"): "an integer",
    ("metrics", "names"): "a list of metric names",
    ("run", "backend"): "text",
    ("run", "workers"): "a positive integer",
    ("run", "chunk_size"): "a positive integer",
    ("run", "native"): "true or false",
    ("run", "histories"): "true or false",
    ("run", "threads"): "a positive integer",
    ("run", "retries"): "a non-negative integer",
}
#: what :func:`run_study` writes into the output directory (besides ``chunks/`` and ``study.json``)
OUTPUTS = ("summary.csv", "failures.csv", "tornado.png", "scatter_matrix.png")


def load_study(source) -> tuple[dict, str]:
    """The study as a checked dict, and the name errors use (the file name, or ``'study'``).

    Parameters
    ----------
    source : str, Path or dict
        A TOML file, the name of a bundled one (``quarter_car_ride``: ``camber/data/studies/``), or
        the same content as a dict.
    """
    if isinstance(source, Mapping):
        data, where = dict(source), "study"
    else:
        path = Path(source)
        if not path.exists() and path.parent == Path(".") and path.suffix in ("", ".toml"):
            from importlib import resources

            bundled = Path(str(resources.files("camber.data").joinpath("studies", path.stem + ".toml")))
            if bundled.is_file():
                path = bundled          # a bundled study by name (camber/data/studies/)
        where = str(path)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise CamberError(f"{path}: cannot read the study file ({exc.strerror or exc})") from None
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise CamberError(f"{path}: not valid TOML ({exc})") from None
    for table, value in data.items():
        if table not in TABLES:
            raise one_of("table", table, TABLES, context=where, sort=False)
        if not isinstance(value, Mapping):
            raise CamberError(f"{where}: [{table}] must be a table, got {value!r}")
        keys = TABLES[table]
        if keys is not None:
            for k in value:
                if k not in keys:
                    raise one_of("key", k, keys, context=f"{where}: [{table}]", sort=False)
    for (table, key), expected in TYPES.items():
        if key in data.get(table, {}):
            try:
                check_value(data[table][key], expected, key, table, none=False)
            except OptionError as exc:
                raise CamberError(f"{where}: [{table}] {key}: {exc.text}") from None
    kinematic = "kinematics" in data
    if "fit" in data:
        for table in ("model", "parameters", "sampling"):
            if table in data:
                raise CamberError(f"{where}: a [fit] study has one case per data file; it takes no [{table}]")
        if "files" not in data["fit"]:
            raise CamberError(f"{where}: [fit] files: missing (data files or patterns, e.g. files = [\"data/*.csv\"])")
        kinematic = True            # no [model] either
    for table in (() if "fit" in data else ("parameters",) if kinematic else ("model", "parameters")):
        if table not in data:
            raise CamberError(f"{where}: missing table [{table}]")
    if "kinematics" in data and "model" in data:
        raise CamberError(f"{where}: a [kinematics] study has no [model] (the geometry is in [kinematics] geometry)")
    if not kinematic and "name" not in data["model"]:
        raise CamberError(f"{where}: [model] name: missing (a bundled model, e.g. name = \"quarter_car\")")
    if sum(t in data for t in ("maneuver", "simulation", "kinematics", "fit")) != 1:
        raise CamberError(f"{where}: give exactly one of [maneuver], [simulation], [kinematics] and [fit]")
    if "kinematics" in data and "geometry" not in data["kinematics"]:
        raise CamberError(f"{where}: [kinematics] geometry: missing (a bundled geometry or a geometry file)")
    if "maneuver" in data and "name" not in data["maneuver"]:
        raise CamberError(f"{where}: [maneuver] name: missing (see camber maneuvers)")
    mode = data.get("sampling", {}).get("mode", "grid")
    if not isinstance(mode, str):
        raise CamberError(f"{where}: [sampling] mode: expected text, got {mode!r}")
    from camber.symbolic.errors import canonical_name

    if canonical_name(mode, MODES) not in MODES:
        raise one_of("sampling mode", mode, MODES, context=f"{where}: [sampling] mode", sort=False)
    return data, where


def _label(where: str, table: str | None, key: str, text: str) -> str:
    """``where: [table] key: text`` (without the parts not given; a text naming ``where`` as is)."""
    if text.startswith(where):
        return text
    if table is None:
        return f"{where}: {text}"
    return f"{where}: [{table}] {key}: {text}" if key else f"{where}: [{table}] {text}"


def _keyed(where: str, table: str | None, key: str, call):
    """Run ``call()``, prefixing a CamberError with the file, and the table and key it blames: an
    :class:`~camber.studies.sweep.OptionError`'s own, else ``table`` and ``key``."""
    try:
        return call()
    except OptionError as exc:
        raise CamberError(_label(where, exc.table, exc.key, exc.text)) from None
    except CamberError as exc:
        raise CamberError(_label(where, table, key, str(exc))) from None


def run_study(source, out_dir, *, scheduler: str | None = None, workers: int | None = None, quiet: bool = False,
              force: bool = False) -> SweepResult:
    """Run a study file into ``out_dir``.

    Writes ``study.json`` (the study's fingerprint and description) and ``chunks/`` (each chunk's
    results as it completes: an interrupted study run again into the same directory resumes from
    them), then ``summary.csv`` (one row per case: parameters, metrics, error; atomically),
    ``failures.csv`` when a case failed, ``histories.nc`` or ``histories/`` when asked for, and
    after the table is saved the sensitivity plots ``tornado.png`` and ``scatter_matrix.png``.
    A ``[fit]`` study writes each file's fitted set to ``fits/<file stem>.tir`` as its case
    finishes, and no sensitivity plots (it has no parameters).

    Parameters
    ----------
    source : str, Path or dict
        The study file (see the module docstring) or its content.
    out_dir : str or Path
    scheduler : str, optional
        Dask scheduler address (``tcp://host:8786``); default ``$CAMBER_DASK_SCHEDULER``, else the
        file's ``[run] backend`` (a ``LocalCluster`` of ``[run] workers`` for ``'dask'``).
    workers : int, optional
        LocalCluster workers (overrides ``[run] workers``).
    quiet : bool
        No progress line on stderr.
    force : bool
        Replace a finished study's outputs, or start over in a directory holding another study.

    Returns
    -------
    SweepResult
    """
    import os

    from camber.codegen.files import atomic_write, write_csv
    from camber.models import compiled
    from camber.outputs import check_outputs_free
    from camber.plot_style import save_png

    from .plots import scatter_matrix_figure, tornado_figure
    from .sweep import SCHEDULER_ENV

    data, where = load_study(source)
    out = Path(out_dir)
    check_outputs_free(out, [], force)
    if (out / "summary.csv").exists() and not force:
        raise CamberError(f"{out / 'summary.csv'}: exists (a finished study); use --force to run it again")
    if "kinematics" in data or "fit" in data:
        cm = None
    else:
        model = dict(data["model"])
        name = model.pop("name")
        cm, _ = _keyed(where, "model", "name", lambda: compiled(name, **model))
    run = dict(data.get("run", {}))
    backend = run.get("backend", "dask")
    if scheduler or os.environ.get(SCHEDULER_ENV):
        backend = "dask"
    if "maneuver" in data:
        target = data["maneuver"]["name"]
        options = dict(data["maneuver"].get("options", {}))
        _keyed(where, "maneuver", "options", lambda: __import__("camber.maneuvers", fromlist=["maneuver"])
               .maneuver(target, **options).check(cm))
    elif "kinematics" in data:
        k = dict(data["kinematics"])
        relative = isinstance(k.get("geometry"), str) and not Path(k["geometry"]).is_absolute()
        if relative and not isinstance(source, Mapping):
            near = Path(source).parent / k["geometry"]
            if near.is_file():                   # a geometry file next to the study file
                k["geometry"] = str(near)
        if "range" in k:
            k["range"] = tuple(k["range"])
        target = Kinematics(**k)
        _keyed(where, "kinematics", "geometry", target.data)
        options = None
    elif "fit" in data:
        f = dict(data["fit"])
        if isinstance(f["files"], str):
            f["files"] = [f["files"]]
        root = None if isinstance(source, Mapping) else Path(source).parent
        target = Fits(**f, root=root)
        try:
            target.check()
        except CamberError as exc:
            raise CamberError(f"{where}: [fit] {exc}") from None
        _keyed(where, "fit", "files", target.paths)
        options = None
    else:
        s = data["simulation"]
        if "duration" not in s:
            raise CamberError(f"{where}: [simulation] duration: missing (simulated time [s])")
        target = Simulation(**{k: s[k] for k in s})
        _keyed(where, "simulation", "duration", target.times)
        options = None
    sampling = data.get("sampling", {})
    histories = bool(run.get("histories", False))
    show = None if quiet else progress_line(sys.stderr, f"sweep {Path(where).name}")
    if backend == "dask" and not (scheduler or os.environ.get(SCHEDULER_ENV)):
        _keyed(where, "run", "backend", lambda: optional("distributed", "backend = 'dask'"))
    # sweep's errors name their own table and key (OptionError); the rest only the file, or [fit]
    result = _keyed(where, "fit" if "fit" in data else None, "", lambda: sweep(
        cm, target, data.get("parameters"), mode=sampling.get("mode", "grid"), n=sampling.get("n"),
        seed=sampling.get("seed", 0), metrics=data.get("metrics", {}).get("names"), histories=histories,
        options=options, backend=backend, scheduler=scheduler, workers=workers or run.get("workers"),
        chunk_size=run.get("chunk_size"), out=out, force=force, threads=run.get("threads"),
        native=run.get("native", False), retries=run.get("retries", 2), progress=show))
    # the table first, the plots after it
    result.to_csv(out / "summary.csv", force=True)
    if result.errors:
        named = [*result.cases.names, *(["file"] if "file" in result.text else [])]
        rows = [[f["case"], *[f[n] for n in named], f["error"]] for f in result.failed()]
        write_csv(out / "failures.csv", ["case", *named, "error"], rows, force=True)
    elif (out / "failures.csv").exists():
        (out / "failures.csv").unlink()
    if histories:
        try:
            ds = result.to_xarray()
            tmp = out / "histories.nc.tmp"
            ds.to_netcdf(tmp)
            os.replace(tmp, out / "histories.nc")
        except (CamberError, ImportError, ValueError):
            result.save_histories(out / "histories", force=True)
    with atomic_write(out / "study.json", force=True) as fh:
        body = json.loads((out / "study.json").read_text(encoding="utf-8"))
        body["stats"] = {k: v for k, v in result.stats.items()}
        body["failed"] = len(result.errors)
        json.dump(body, fh, indent=1)
    if len(result) > 1 and result.metric_names and result.cases.names:     # (a fit study has no parameters)
        save_png(tornado_figure(result), out / "tornado.png", force=True)
        save_png(scatter_matrix_figure(result), out / "scatter_matrix.png", force=True)
    if not quiet:
        print(f"sweep {Path(where).name}: {len(result)} cases, {len(result.errors)} failed, "
              f"{result.stats['seconds']:.1f} s; summary in {out / 'summary.csv'}", file=sys.stderr)
    return result
