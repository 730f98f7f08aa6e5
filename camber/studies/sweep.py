"""``camber.sweep``: a study of many cases, in this process or on a Dask cluster.

The cases (:mod:`.sampling`) are cut into chunks; each chunk is one task ``(kind, spec, cases)``
(:func:`camber.studies.tasks.run_chunk`) that runs its cases as one vectorised call where it can.

* ``backend='local'``: the chunks run here, one after the other (each one already uses every
  core through CasADi's thread map).
* ``backend='dask'``: the chunks are submitted to a ``dask.distributed`` cluster: the scheduler
  at ``scheduler`` (``'tcp://host:8786'``), else at ``$CAMBER_DASK_SCHEDULER``, else a
  ``LocalCluster`` of ``workers`` processes (default 2) with one thread each.  The compiled model
  is scattered once to every worker as its serialised CasADi Functions; results are collected as
  they complete (``as_completed``) into the table; a chunk whose worker dies is rerun by Dask on
  another worker (and ``retries`` more times on an error).

With ``out`` every finished chunk is written at once (``out/chunks/chunk_NNNNN.json``, atomically,
with the units of its time histories) next to ``out/study.json`` (the study's fingerprint and
chunk size); running the same study into the same directory again skips the chunks already there
(resume, with the stored chunk size whatever the workers now), a different study is refused
unless ``force``.  Without ``chunk_size`` a Dask study is cut by :func:`default_chunk_size` for
the workers of the connected cluster.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import pickle
import sys
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from camber.symbolic.errors import CamberError, canonical_name, one_of

from .sampling import CaseTable, case_table
from .fits import Fits, files_key
from .tasks import (ChunkResult, Kinematics, ModelRef, Simulation, check_kinematics, check_maneuver_metrics,
                    check_simulation_metrics, run_chunk)

__all__ = ["sweep", "SweepResult", "BACKENDS", "SCHEDULER_ENV", "optional", "check_value", "OptionError",
           "default_chunk_size", "MIN_CHUNK"]

BACKENDS = ("local", "dask")
#: environment variable naming a Dask scheduler address (``tcp://host:8786``)
SCHEDULER_ENV = "CAMBER_DASK_SCHEDULER"
#: the optional packages of the studies and the extra that installs them
EXTRA = {"pandas": "studies", "dask": "studies", "distributed": "studies", "xarray": "studies"}


class OptionError(CamberError):
    """A CamberError blamed on one option of :func:`sweep`, which a study file gives as ``key`` of
    its table ``[table]`` (``table`` None: an option of no table, e.g. the scheduler); ``text`` is
    the message without the option's name.  :func:`camber.studies.run_study` reports it as
    ``file.toml: [table] key: text``."""

    def __init__(self, table: str | None, key: str, text: str, option: str | None = None):
        # option: the keyword's name in sweep()'s message (default key; '' for the bare text)
        super().__init__(text if option == "" else f"sweep: {option or key}: {text}")
        self.table, self.key, self.text = table, key, text


#: what :func:`check_value` accepts, by the name its messages use
EXPECTED = ("a positive integer", "a non-negative integer", "an integer", "true or false", "text", "a table",
            "a list of metric names", "a number", "two numbers [low, high]")


def check_value(value, expected: str, name: str, table: str | None = None, *, none: bool = True) -> Any:
    """``value`` if it is of the ``expected`` type, else an :class:`OptionError` (one line).

    Parameters
    ----------
    value : object
        The option's value (a study file's or a keyword argument's).
    expected : str
        One of :data:`EXPECTED`: ``'a positive integer'``, ``'a non-negative integer'``,
        ``'an integer'`` (Python or NumPy integers, not booleans), ``'true or false'`` (a boolean),
        ``'text'``, ``'a table'`` (a mapping), ``'a list of metric names'`` (text), ``'a number'``
        (finite, not a boolean), ``'two numbers [low, high]'``.
    name : str
        The option's name (the study file's key).
    table : str, optional
        The study file's table holding the option (``'run'``, ``'sampling'`` ...).
    none : bool
        Whether None (not given) is accepted.

    Returns
    -------
    object
        ``value`` (an integer as ``int``, a boolean as ``bool``).
    """
    if value is None and none:
        return None
    integer = isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))
    if expected == "a positive integer":
        ok = integer and value >= 1
    elif expected == "a non-negative integer":
        ok = integer and value >= 0
    elif expected == "an integer":
        ok = integer
    elif expected == "true or false":
        ok = isinstance(value, (bool, np.bool_))
    elif expected == "text":
        ok = isinstance(value, str)
    elif expected == "a table":
        ok = isinstance(value, Mapping)
    elif expected == "a list of metric names":
        ok = isinstance(value, (list, tuple)) and all(isinstance(v, str) for v in value)
    elif expected in ("a number", "two numbers [low, high]"):
        items = [value] if expected == "a number" else list(value) if isinstance(value, (list, tuple)) else []
        ok = len(items) == (1 if expected == "a number" else 2) and all(
            isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))
            and math.isfinite(v) for v in items)
    else:
        raise one_of("expected type", expected, EXPECTED, sort=False)
    if not ok:
        raise OptionError(table, name, f"expected {expected}, got {value!r}")
    if integer:
        return int(value)
    return bool(value) if expected == "true or false" else value


def _check_options(*, n, seed, histories, options, params, backend, workers, chunk_size, force, threads, native,
                   retries) -> None:
    """One-line :class:`OptionError` for a keyword of :func:`sweep` of the wrong type."""
    check_value(n, "a positive integer", "n", "sampling")
    check_value(seed, "an integer", "seed", "sampling")
    check_value(histories, "true or false", "histories", "run", none=False)
    check_value(options, "a table", "options", "maneuver")
    check_value(params, "a table", "params", None)
    check_value(backend, "text", "backend", "run", none=False)
    check_value(workers, "a positive integer", "workers", "run")
    check_value(chunk_size, "a positive integer", "chunk_size", "run")
    check_value(force, "true or false", "force", None, none=False)
    check_value(threads, "a positive integer", "threads", "run")
    check_value(native, "true or false", "native", "run", none=False)
    check_value(retries, "a non-negative integer", "retries", "run", none=False)


def optional(module: str, purpose: str = "camber.studies"):
    """Import an optional package of the studies, or raise a one-line CamberError naming it, what
    needs it and the extra (as :func:`camber.symbolic.parameters.optional_module` does for pandas
    and python-control, with the ``studies`` extra)."""
    from importlib import import_module

    try:
        return import_module(module)
    except ImportError:
        top = module.split(".")[0]
        extra = EXTRA.get(top, "studies")
        raise CamberError(f"{purpose} needs {top}, which is not installed: pip install 'camber[{extra}]'") from None


@dataclass
class SweepResult:
    """The outcome of a study: one row per case.

    Attributes
    ----------
    cases : CaseTable
        Parameter values per case (SI).
    metrics : dict of numpy.ndarray
        One column per metric (NaN where a case failed).
    units : dict
        Unit of every parameter and metric column.
    errors : dict
        ``{case number: one-line error}`` of the failed cases.
    stats : dict
        ``chunks``, ``chunks_run``, ``chunks_skipped`` (resumed), ``mapped`` and ``looped``
        simulations, ``seconds`` (wall clock), ``task_seconds`` (time inside the tasks),
        ``backend``, ``workers``; on Dask also ``chunk_workers`` ``{chunk: worker address}`` and
        ``workers_seen``.
    histories : dict, optional
        ``{'t': times [s], 'signals': {name: n_cases x n_samples}, 'units': {...}}`` when asked for.
    text : dict
        ``{column: object array of text per case}`` (a fit study's ``file`` and stage statuses).
    """

    cases: CaseTable
    metrics: dict
    units: dict = field(default_factory=dict)
    errors: dict = field(default_factory=dict)
    stats: dict = field(default_factory=dict)
    histories: dict | None = None
    text: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.cases)

    @property
    def metric_names(self) -> list[str]:
        return list(self.metrics)

    def columns(self) -> dict:
        """``{column: array}``: ``case``, the parameters, ``file`` (a fit study), the metrics, the other
        text columns and ``error`` (text, '' if none)."""
        out = {"case": np.arange(len(self.cases))}
        out.update({n: self.cases.values[:, k] for k, n in enumerate(self.cases.names)})
        if "file" in self.text:
            out["file"] = self.text["file"]
        out.update(self.metrics)
        out.update({n: v for n, v in self.text.items() if n != "file"})
        out["error"] = np.array([self.errors.get(i, "") for i in range(len(self.cases))], dtype=object)
        return out

    def to_frame(self):
        """A pandas DataFrame: the parameters, the metrics and an ``error`` column, indexed by case.

        Needs pandas (``pip install 'camber[studies]'``).
        """
        pd = optional("pandas", "SweepResult.to_frame")
        cols = self.columns()
        index = cols.pop("case")
        df = pd.DataFrame(cols, index=pd.Index(index, name="case"))
        df.attrs["units"] = dict(self.units)
        return df

    @property
    def table(self):
        """:meth:`to_frame` (a pandas DataFrame)."""
        return self.to_frame()

    def failed(self) -> list[dict]:
        """``[{'case': i, **parameters, 'error': text}]`` of every failed case (and its ``file`` in a fit study)."""
        extra = {"file": self.text["file"]} if "file" in self.text else {}
        return [dict(case=i, **self.cases.case(i), **{k: v[i] for k, v in extra.items()}, error=e)
                for i, e in sorted(self.errors.items())]

    def to_csv(self, path, force: bool = False) -> Path:
        """Write :meth:`columns` as CSV (bare SI names; atomically)."""
        from camber.codegen.files import write_csv

        cols = self.columns()
        names = list(cols)
        rows = [[cols[n][i] if n != "case" else int(cols[n][i]) for n in names] for i in range(len(self.cases))]
        return write_csv(path, names, rows, force=force)

    def to_xarray(self):
        """The time histories as an xarray Dataset (dims ``case``, ``time``; one variable per signal,
        its unit in ``attrs``; the parameters as ``case`` coordinates).  Needs ``histories=True``."""
        if self.histories is None or self.histories.get("signals") is None:
            raise CamberError("sweep: no time histories kept; run the sweep with histories=True")
        xr = optional("xarray", "SweepResult.to_xarray")
        h = self.histories
        coords = {"case": np.arange(len(self.cases)), "time": np.asarray(h["t"], float)}
        coords.update({n: ("case", self.cases.values[:, k]) for k, n in enumerate(self.cases.names)})
        data = {n: (("case", "time"), v, {"units": h["units"].get(n, "")}) for n, v in h["signals"].items()}
        return xr.Dataset(data, coords=coords)

    def save_histories(self, directory, force: bool = False) -> list[Path]:
        """Write each case's time histories as ``case_NNNNN.csv`` (``t`` and every signal) into ``directory``."""
        from camber.codegen.files import write_csv

        if self.histories is None or self.histories.get("signals") is None:
            raise CamberError("sweep: no time histories kept; run the sweep with histories=True")
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        sig = self.histories["signals"]
        names = list(sig)
        paths = []
        for i in range(len(self.cases)):
            cols = np.column_stack([self.histories["t"]] + [sig[n][i] for n in names])
            paths.append(write_csv(d / f"case_{i:05d}.csv", ["t"] + names, cols, force=force))
        return paths


# ------------------------------------------------------------------------------------------------
# chunk files (resume)
# ------------------------------------------------------------------------------------------------

def _fingerprint(model_key: str, kind: str, described: str, cases: CaseTable, chunk: int) -> str:
    h = hashlib.sha256()
    for part in (model_key, kind, described, repr(cases.names), str(chunk)):
        h.update(part.encode())
        h.update(b"|")
    h.update(np.ascontiguousarray(cases.values, float).tobytes())
    return h.hexdigest()


def _chunk_path(out: Path, k: int) -> Path:
    return out / "chunks" / f"chunk_{k:05d}.json"


def _write_chunk(out: Path, k: int, fingerprint: str, res: ChunkResult) -> None:
    from camber.codegen.files import atomic_write, jsonable

    body = {"study": fingerprint, "chunk": k, "indices": res.indices.tolist(),
            "metrics": {n: [None if not np.isfinite(v) else float(v) for v in col] for n, col in res.metrics.items()},
            "units": res.units, "errors": {str(i): e for i, e in res.errors.items()}, "stats": jsonable(res.stats),
            "text": {n: [str(v) for v in col] for n, col in res.text.items()}}
    path = _chunk_path(out, k)
    path.parent.mkdir(parents=True, exist_ok=True)
    if res.histories is not None and res.histories.get("signals") is not None:
        body["history_units"] = {str(n): str(u) for n, u in (res.histories.get("units") or {}).items()}
    with atomic_write(path, force=True) as fh:
        json.dump(body, fh)
    if res.histories is not None and res.histories.get("signals") is not None:
        hp = path.with_suffix(".npz")
        tmp = hp.with_name(hp.stem + ".tmp.npz")
        np.savez(tmp, t=res.histories["t"], **{f"s_{n}": v for n, v in res.histories["signals"].items()})
        os.replace(tmp, hp)


def _read_chunk(out: Path, k: int, fingerprint: str, histories: bool) -> ChunkResult | None:
    path = _chunk_path(out, k)
    if not path.is_file():
        return None
    try:
        body = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None                  # a torn or foreign file: run the chunk again
    if body.get("study") != fingerprint or body.get("chunk") != k:
        return None
    hist = None
    if histories:
        hp = path.with_suffix(".npz")
        if not hp.is_file():
            return None
        with np.load(hp) as z:
            # the units of the signals (chunk files written before they were stored have none)
            hist = {"t": z["t"], "signals": {n[2:]: z[n] for n in z.files if n.startswith("s_")},
                    "units": dict(body.get("history_units") or {})}
    metrics = {n: np.array([np.nan if v is None else v for v in col], float) for n, col in body["metrics"].items()}
    return ChunkResult(np.asarray(body["indices"], int), metrics, body.get("units", {}),
                       {int(i): e for i, e in body.get("errors", {}).items()}, hist, dict(body.get("stats", {})),
                       {n: list(col) for n, col in body.get("text", {}).items()})


def _prepare_out(out: Path, fingerprint: str, force: bool, about: dict) -> None:
    from camber.codegen.files import atomic_write

    manifest = out / "study.json"
    if manifest.is_file():
        try:
            old = json.loads(manifest.read_text(encoding="utf-8")).get("fingerprint")
        except (OSError, ValueError):
            old = None
        if old != fingerprint and not force:
            raise CamberError(f"{manifest}: holds a different study (its chunks would be mixed with this one's); "
                              "use another output directory or force=True (--force) to start over")
    if force:
        chunks = out / "chunks"
        if chunks.is_dir():
            for f in chunks.iterdir():
                if f.name.startswith("chunk_"):
                    f.unlink()
    out.mkdir(parents=True, exist_ok=True)
    with atomic_write(manifest, force=True) as fh:
        json.dump({"fingerprint": fingerprint, **about}, fh, indent=1)


# ------------------------------------------------------------------------------------------------
# execution
# ------------------------------------------------------------------------------------------------

def _client(scheduler, workers: int | None):
    """``(client, owned)`` for ``scheduler`` (address, Client, or None: a new LocalCluster); ``owned`` is
    False for the caller's Client, True for a Client of ours, or the LocalCluster we started."""
    distributed = optional("distributed", "sweep(backend='dask')")
    if isinstance(scheduler, distributed.Client):
        return scheduler, False
    address = scheduler or os.environ.get(SCHEDULER_ENV) or None
    if address:
        try:
            return distributed.Client(address, timeout="20s"), True
        except (OSError, TimeoutError) as exc:
            raise CamberError(f"Dask scheduler '{address}': cannot connect ({exc})") from None
    n = 2 if workers is None else int(workers)
    if n < 1:
        raise CamberError(f"workers: must be a positive integer, got {workers}")
    try:
        cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                                           worker_dashboard_address=None, silence_logs=40)
    except RuntimeError as exc:
        raise CamberError(f"cannot start a Dask LocalCluster of {n} workers ({exc}); a script that starts one must "
                          "run it under `if __name__ == \"__main__\":`") from None
    return distributed.Client(cluster), cluster


def _remote_chunk(kind, spec, cases):
    """What a Dask worker runs (Dask resolves the scattered model future to the ModelRef); the
    worker's address goes into the chunk's stats."""
    res = run_chunk(kind, spec, cases)
    try:
        res.stats["worker"] = optional("distributed").get_worker().address
    except (CamberError, ValueError):  # pragma: no cover - not on a worker
        pass
    return res


def _n_workers(client) -> int:
    """Workers connected to ``client``'s scheduler now (at least 1)."""
    return len(client.scheduler_info().get("workers", {})) or 1


#: fewest cases per task on Dask, by kind, so that a task lasts a few hundred ms at least and Dask's
#: per-task cost (a few ms: scheduling, pickling the cases and the result) stays under 5 % of it
MIN_CHUNK = {"simulation": 128, "maneuver": 64, "kinematics": 4, "fits": 1}


def default_chunk_size(kind: str, n_cases: int, n_workers: int) -> int:
    """Cases per Dask task when none is given: four tasks per worker (load balance), but no fewer
    than :data:`MIN_CHUNK` cases of the kind per task, and no more than ``n_cases / n_workers``
    (every worker gets a task).

    Parameters
    ----------
    kind : {'simulation', 'maneuver', 'kinematics', 'fits'}
    n_cases : int
        Cases of the study.
    n_workers : int
        Workers of the connected cluster (``client.scheduler_info()``).
    """
    w = max(1, int(n_workers))
    chunk = max(math.ceil(n_cases / (4 * w)), MIN_CHUNK.get(kind, 1))
    return max(1, min(chunk, math.ceil(n_cases / w)))


def _run(kind: str, spec: dict, chunks: list, client, on_result: Callable, retries: int) -> dict:
    """Run ``chunks`` (``[(k, cases)]``) here (``client`` None) or on Dask; ``on_result(k, ChunkResult)``
    as each one completes."""
    if client is None:
        for k, cases in chunks:
            on_result(k, run_chunk(kind, spec, cases))
        return {"workers": 1}
    distributed = optional("distributed", "sweep(backend='dask')")
    n_workers = _n_workers(client)
    remote = dict(spec)
    if spec.get("model") is not None:
        remote["model"] = client.scatter(spec["model"], broadcast=True)
    remote["threads"] = spec.get("threads") or 1
    futures = {}
    run_id = uuid.uuid4().hex[:8]
    for k, cases in chunks:
        fut = client.submit(_remote_chunk, kind, remote, cases, key=f"camber-chunk-{spec['_fp'][:12]}-{run_id}-{k}",
                            retries=retries, pure=False)
        futures[fut] = k
    for fut in distributed.as_completed(list(futures)):
        k = futures[fut]
        try:
            res = fut.result()
        except Exception as exc:      # the whole chunk failed (after Dask's retries): report its cases
            text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            idx = dict(chunks)[k][0]
            res = ChunkResult(np.asarray(idx, int), {}, {}, {int(i): f"task failed: {text}" for i in idx}, None,
                              {"mapped": 0, "looped": 0, "seconds": 0.0, "task_failed": True})
        on_result(k, res)
    return {"workers": n_workers}


def _close(client, owned) -> None:
    """Close what :func:`_client` opened (a Client the caller passed stays open)."""
    if client is None or owned is False:
        return
    client.close()
    if not isinstance(owned, bool):         # the LocalCluster we started
        owned.close()


def _stored_chunk(outdir: Path | None, model_key: str, kind: str, described: str, cases: CaseTable) -> int | None:
    """The chunk size ``outdir/study.json`` was run with if it holds this very study (its
    fingerprint, computed with that chunk size, matches), else None."""
    if outdir is None or not (outdir / "study.json").is_file():
        return None
    try:
        body = json.loads((outdir / "study.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    size = body.get("chunk_size") if isinstance(body, dict) else None
    if not isinstance(size, int) or isinstance(size, bool) or size < 1:
        return None
    return size if _fingerprint(model_key, kind, described, cases, size) == body.get("fingerprint") else None


def _token(value) -> str:
    """What identifies a value in a study's fingerprint: its content (numbers, arrays, and objects
    by their pickled bytes, else by a repr that describes them, as camber's road signals' do), so a
    study rerun with other inputs never resumes from the old chunks.  A value with neither (a bare
    lambda) gets a token unique to this run: such a study never resumes (it starts again, with
    ``force``)."""
    if value is None or isinstance(value, (str, bool, int, float)):
        return repr(value)
    if isinstance(value, np.ndarray):
        return "array:" + hashlib.sha256(np.ascontiguousarray(value, dtype=float).tobytes()).hexdigest()[:16] + \
            repr(value.shape)
    try:
        return "pickle:" + hashlib.sha256(pickle.dumps(value, protocol=4)).hexdigest()[:16]
    except Exception:                      # noqa: BLE001 - unpicklable (lambda, closure)
        pass
    text = repr(value)
    if " at 0x" not in text:               # camber's road signals describe themselves completely
        return "repr:" + text
    return "unique:" + uuid.uuid4().hex    # nothing identifies it: never resumed


def _describe(kind: str, spec: dict) -> str:
    """Text that identifies the study's task (for the fingerprint)."""
    if kind == "maneuver":
        what = repr(spec["maneuver"])
    elif kind == "kinematics":
        job = spec["kinematics"]
        what = repr((job.analysis, job.axle, job.n, job.range))
    elif kind == "fits":
        what = spec["fits"].describe()
    else:
        sim = spec["simulation"]
        inputs = sim.inputs if isinstance(sim.inputs, (str, type(None))) else \
            [(k, _token(v)) for k, v in sorted(sim.inputs.items())] if isinstance(sim.inputs, Mapping) \
            else _token(sim.inputs)
        what = repr((sim.duration, sim.dt, inputs, _token(sim.x0), sim.method, sim.output_every, sim.speed, sim.check))
    metrics = spec.get("metrics")
    mtext = repr(sorted((k, _token(v)) for k, v in metrics.items()) if isinstance(metrics, Mapping) else
                 [m if isinstance(m, str) else _token(m) for m in (metrics or [])]) \
        if metrics is not None else "default"
    return "|".join([what, mtext, repr(spec.get("base_params")), str(spec.get("histories", False))])


def sweep(cm, maneuver=None, parameters=None, *, mode: str = "grid", n: int | None = None, seed: int | None = 0,
          metrics=None, histories: bool = False, options: Mapping | None = None, params: Mapping | None = None,
          backend: str = "local", scheduler=None, workers: int | None = None, chunk_size: int | None = None,
          out: str | Path | None = None, force: bool = False, threads: int | None = None, native: bool = False,
          retries: int = 2, progress: Callable[[int, int, int, float], None] | None = None) -> SweepResult:
    """Run a study: one manoeuvre or simulation per case, a table of parameters and metrics.

    Parameters
    ----------
    cm : CompiledModel, str or None
        The compiled model (a bundled model's name is compiled with :func:`camber.compiled`);
        None for a :class:`~camber.studies.tasks.Kinematics` or :class:`~camber.studies.fits.Fits` study.
    maneuver : str, Maneuver, Simulation or Kinematics
        A manoeuvre by name (``'bump'``, ``'iso4138'`` ...; its ``options``), a manoeuvre object
        (``camber.maneuver(name, **options)``), a :class:`~camber.studies.tasks.Simulation`, or a
        :class:`~camber.studies.tasks.Kinematics` analysis (the parameters are then hardpoint
        coordinates ``'front.upper_outer.z'`` [m]; metrics ``'design:camber_FL'``, ``'range:toe_FL'``),
        or :class:`~camber.studies.fits.Fits` (one tyre fit per data file, no ``parameters``;
        metrics ``'fy0.Fy.rmse'``, ``'fy0.iterations'``, chosen coefficients; with ``out`` the
        fitted sets go to ``out/fits/<file stem>.tir``; see :mod:`camber.studies.fits`).
    parameters : dict or CaseTable
        ``{parameter name: values or distribution}`` (see :mod:`camber.studies.sampling`; SI
        units, the model's parameter names), or a ready case table.
    mode : {'grid', 'monte-carlo', 'latin-hypercube'}
    n : int, optional
        Number of cases of Monte Carlo and the Latin hypercube.
    seed : int, optional
        Random seed of the sampling.
    metrics : list or dict, optional
        Checked before any task is submitted (a manoeuvre's names against one run of it on the
        base parameters).  Manoeuvre: names of its metrics to keep (default all its scalar metrics and ``passed``);
        simulation: ``'statistic:signal'`` (``'rms:body_acceleration'``; default rms and peak
        of every output).  Callables ``f(result) -> float`` (a ``ManeuverResult`` or
        ``SimulationResult``) are metrics too, named by the dict key or the function's name.
    histories : bool
        Keep every case's time histories (:meth:`SweepResult.to_xarray`,
        :meth:`SweepResult.save_histories`).
    options : dict, optional
        Options of a manoeuvre given by name.
    params : dict, optional
        Parameter values of every case besides the swept ones ``{name: SI value}``.
    backend : {'local', 'dask'}
    scheduler : str or distributed.Client, optional
        Dask scheduler address (default ``$CAMBER_DASK_SCHEDULER``, else a ``LocalCluster``).
    workers : int, optional
        Workers of the ``LocalCluster`` (default 2).
    chunk_size : int, optional
        Cases per task (default: every case in one task locally; on Dask :func:`default_chunk_size`
        of the connected cluster's workers).  Resuming into ``out`` keeps the chunk size its
        ``study.json`` records; another one given explicitly is refused.
    out : str or Path, optional
        Directory for the per-chunk results (resume: finished chunks are read back, not rerun).
    force : bool
        Start over in an ``out`` holding another study's (or this study's) chunks.
    threads : int, optional
        Threads of CasADi's map per task (default all cores locally, 1 per Dask worker).
    native : bool
        Run the cases as generated C (compiled once, cached).
    retries : int
        Dask retries of a task that raised.
    progress : callable, optional
        ``progress(done, failed, total, elapsed_s)`` after every chunk.

    Returns
    -------
    SweepResult

    Raises
    ------
    CamberError
        One line, before any case runs: an option of the wrong type (:func:`check_value`), an
        unknown parameter, metric, statistic, signal or analysis (an :class:`OptionError`
        naming the study file's table and key).
    """
    from camber.codegen.compiled import CompiledModel
    from camber.maneuvers.base import Maneuver

    _check_options(n=n, seed=seed, histories=histories, options=options, params=params, backend=backend,
                   workers=workers, chunk_size=chunk_size, force=force, threads=threads, native=native,
                   retries=retries)
    if metrics is not None and not isinstance(metrics, (list, tuple, Mapping)):
        raise OptionError("metrics", "names", f"expected a list of metric names, got {metrics!r}", "metrics")
    if isinstance(maneuver, Fits):
        return _sweep_fits(maneuver, parameters, metrics, histories, backend, scheduler, workers, chunk_size, out,
                          force, threads, retries, progress)
    if isinstance(maneuver, Kinematics):
        return _sweep_kinematics(maneuver, parameters, mode, n, seed, metrics, histories, backend, scheduler,
                                 workers, chunk_size, out, force, retries, progress)
    if isinstance(cm, str):
        from camber.models import compiled

        cm, _ = compiled(cm)
    if not isinstance(cm, CompiledModel):
        raise CamberError(f"sweep: expected a compiled model (camber.compiled(name)[0]) or a model name, got {cm!r}")
    backend = canonical_name(backend, BACKENDS) if isinstance(backend, str) else backend
    if backend not in BACKENDS:
        raise OptionError("run", "backend", str(one_of("sweep backend", str(backend), BACKENDS, sort=False)), "")
    cases = _cases(parameters, mode, n, seed)
    for name in cases.names:
        if name not in cm.parameter_names:
            raise OptionError("parameters", name, str(one_of("parameter to sweep", name, cm.parameter_names,
                                                             context=f"model '{cm.name}'", sort=False)), "")
    if isinstance(maneuver, Simulation):
        kind, spec = "simulation", {"simulation": maneuver}
    elif isinstance(maneuver, Maneuver):
        if options:
            raise CamberError("sweep: give the options to camber.maneuver(...) or the name with options=, not both")
        kind, spec = "maneuver", {"maneuver": (maneuver.name, dict(maneuver.values))}
    elif isinstance(maneuver, str):
        from camber.maneuvers import maneuver as make

        m = make(maneuver, **dict(options or {}))          # validates the name and options now
        m.check(cm)
        kind, spec = "maneuver", {"maneuver": (m.name, dict(m.values))}
    else:
        raise CamberError("sweep: expected a manoeuvre name, a Maneuver, a Simulation or a Kinematics, "
                          f"got {maneuver!r}")
    base = cm.parameter_vector(params)                      # checks the names and values
    # the metrics, checked before any task runs (on Dask a bad name would fail every chunk)
    if kind == "simulation":
        _blame_metrics(check_simulation_metrics, cm, metrics)
    else:
        _blame_metrics(check_maneuver_metrics, cm, *spec["maneuver"], base, metrics)
    spec.update(model=ModelRef(cm), metrics=metrics, histories=bool(histories), native=bool(native),
                threads=threads, base_params=base.tolist())
    return _execute(kind, spec, cases, spec["model"].key, backend, scheduler, workers, chunk_size, out, force,
                    retries, progress, histories, {"model": cm.name})


def _cases(parameters, mode, n, seed) -> CaseTable:
    """:func:`case_table`, its errors blamed on ``[sampling]`` or ``[parameters]`` (:class:`OptionError`)."""
    try:
        return case_table(parameters, mode, n, seed)
    except CamberError as exc:
        text = str(exc)
        if text.startswith("unknown sampling mode"):
            raise OptionError("sampling", "mode", text, "") from None
        if text.startswith("sampling '"):
            raise OptionError("sampling", "n", text, "") from None
        raise OptionError("parameters", "", text.removeprefix("parameters: "), "") from None


def _blame_metrics(check: Callable, *args) -> None:
    """Run a metric check, its CamberError blamed on the metrics (``[metrics] names`` of a study file)."""
    try:
        check(*args)
    except OptionError:
        raise
    except CamberError as exc:
        raise OptionError("metrics", "names", str(exc), "metrics") from None


def _sweep_kinematics(job: Kinematics, parameters, mode, n, seed, metrics, histories, backend, scheduler, workers,
                      chunk_size, out, force, retries, progress) -> SweepResult:
    """:func:`sweep` of a :class:`Kinematics` job (hardpoint coordinates as the parameters)."""
    backend = canonical_name(backend, BACKENDS) if isinstance(backend, str) else backend
    if backend not in BACKENDS:
        raise OptionError("run", "backend", str(one_of("sweep backend", str(backend), BACKENDS, sort=False)), "")
    cases = _cases(parameters, mode, n, seed)
    data, label = job.data()
    for name in cases.names:
        try:
            job.check_parameter(name, data)
        except CamberError as exc:
            raise OptionError("parameters", name, str(exc), "") from None
    try:
        check_kinematics(job, data, label, metrics)
    except CamberError as exc:
        text = str(exc)
        if text.startswith("unknown kinematic analysis"):
            raise OptionError("kinematics", "analysis", text, "analysis") from None
        raise OptionError("metrics", "names", text, "metrics") from None
    spec = {"kinematics": job, "metrics": metrics, "histories": bool(histories), "model": None}
    key = hashlib.sha256(repr(sorted(data.items())).encode()).hexdigest()
    return _execute("kinematics", spec, cases, key, backend, scheduler, workers, chunk_size, out, force, retries,
                    progress, histories, {"geometry": label})


def _execute(kind: str, spec: dict, cases: CaseTable, model_key: str, backend: str, scheduler, workers, chunk_size,
             out, force: bool, retries: int, progress, histories: bool, about: dict) -> SweepResult:
    """Chunk the cases, skip the chunks ``out`` already holds, run the rest, assemble the result."""
    N = len(cases)
    outdir = Path(out) if out is not None else None
    described = _describe(kind, spec)
    # a resumed study keeps its chunking (hence its fingerprint), whatever the workers now
    stored = None if force else _stored_chunk(outdir, model_key, kind, described, cases)
    chunk = check_value(chunk_size, "a positive integer", "chunk_size", "run")
    if chunk is not None and stored is not None and chunk != stored:
        raise OptionError("run", "chunk_size", f"{outdir / 'study.json'} holds this study run in chunks of {stored} "
                          f"cases, not {chunk}; resume with chunk_size={stored} (or none), or use force=True "
                          "(--force) to start over")
    chunk = chunk or stored
    box: dict = {"client": None, "owned": None}

    def connect():
        """The Dask client (connected at the first need: a finished study resumes without one)."""
        if box["client"] is None:
            box["client"], box["owned"] = _client(scheduler, workers)
        return box["client"]

    try:
        if chunk is None:                   # local: one chunk; Dask: sized to the connected cluster
            chunk = max(N, 1) if backend == "local" else default_chunk_size(kind, N, _n_workers(connect()))
        return _execute_chunks(kind, spec, cases, model_key, described, chunk, backend,
                               None if backend == "local" else connect, outdir, force, retries, progress,
                               histories, about)
    finally:
        _close(box["client"], box["owned"])


def _execute_chunks(kind: str, spec: dict, cases: CaseTable, model_key: str, described: str, chunk: int,
                    backend: str, connect, outdir: Path | None, force: bool, retries: int, progress,
                    histories: bool, about: dict) -> SweepResult:
    """:func:`_execute` once the chunk size is known (``connect()`` the Dask client, None: run here)."""
    N = len(cases)
    fp = _fingerprint(model_key, kind, described, cases, chunk)
    spec["_fp"] = fp
    chunks = [(k, (np.arange(s, min(N, s + chunk)), list(cases.names), cases.values[s:s + chunk]))
              for k, s in enumerate(range(0, N, chunk))]
    results: dict = {}
    skipped = 0
    if outdir is not None:
        _prepare_out(outdir, fp, force, {**about, "kind": kind, "cases": N, "chunk_size": chunk,
                                         "parameters": cases.names, "mode": cases.mode, "seed": cases.seed})
        todo = []
        for k, c in chunks:
            got = None if force else _read_chunk(outdir, k, fp, bool(histories))
            if got is not None:
                results[k] = got
                skipped += 1
            else:
                todo.append((k, c))
    else:
        todo = chunks
    start = time.perf_counter()
    counts = {"done": sum(len(r.indices) for r in results.values()),
              "failed": sum(len(r.errors) for r in results.values())}

    def on_result(k: int, res: ChunkResult) -> None:
        results[k] = res
        if outdir is not None and not res.stats.get("task_failed"):
            _write_chunk(outdir, k, fp, res)        # a chunk whose task failed is run again on resume
        counts["done"] += len(res.indices)
        counts["failed"] += len(res.errors)
        if progress is not None:
            progress(counts["done"], counts["failed"], N, time.perf_counter() - start)

    if progress is not None and skipped:
        progress(counts["done"], counts["failed"], N, 0.0)
    info = _run(kind, spec, todo, connect() if connect is not None else None, on_result, retries) if todo \
        else {"workers": 0}
    return _assemble(cases, results, len(chunks), len(todo), skipped, time.perf_counter() - start, backend,
                     info, bool(histories))


def _assemble(cases: CaseTable, results: dict, n_chunks: int, n_run: int, skipped: int, seconds: float,
              backend: str, info: dict, histories: bool) -> SweepResult:
    N = len(cases)
    metrics: dict = {}
    units = {n: "" for n in cases.names}
    errors: dict = {}
    stats = {"chunks": n_chunks, "chunks_run": n_run, "chunks_skipped": skipped, "mapped": 0, "looped": 0,
             "seconds": seconds, "task_seconds": 0.0, "backend": backend, **info}
    hist = None
    text: dict = {}
    for k in sorted(results):
        r = results[k]
        for name, col in r.metrics.items():
            metrics.setdefault(name, np.full(N, np.nan))[r.indices] = col
        for name, u in r.units.items():
            units.setdefault(name, u)
        errors.update(r.errors)
        for name, col in (r.text or {}).items():
            text.setdefault(name, np.full(N, "", dtype=object))[r.indices] = np.asarray(list(col), dtype=object)
        for key in ("mapped", "looped"):
            stats[key] += int(r.stats.get(key, 0))
        stats["task_seconds"] += float(r.stats.get("seconds", 0.0))
        if "worker" in r.stats:
            stats.setdefault("chunk_workers", {})[k] = r.stats["worker"]
        if histories and r.histories is not None and r.histories.get("signals") is not None:
            if hist is None:
                hist = {"t": np.asarray(r.histories["t"], float),
                        "signals": {n: np.full((N, v.shape[1]), np.nan) for n, v in r.histories["signals"].items()},
                        "units": dict(r.histories.get("units") or {})}
            for n, u in (r.histories.get("units") or {}).items():
                if u and not hist["units"].get(n):      # a resumed old chunk file may have none
                    hist["units"][n] = u
            for n, v in r.histories["signals"].items():
                if n in hist["signals"]:
                    hist["signals"][n][r.indices] = v
    for i in errors:
        for col in metrics.values():
            col[i] = np.nan
    if "chunk_workers" in stats:
        stats["workers_seen"] = sorted(set(stats["chunk_workers"].values()))
    return SweepResult(cases, metrics, units, dict(sorted(errors.items())), stats, hist, text)


def progress_line(stream=None, label: str = "sweep") -> Callable[[int, int, int, float], None]:
    """A ``progress(done, failed, total, elapsed)`` that rewrites one line on ``stream`` (stderr):
    cases done / failed / remaining and the estimated time left (from the rate so far)."""
    stream = stream or sys.stderr

    def show(done: int, failed: int, total: int, elapsed: float) -> None:
        left = total - done
        eta = f"{elapsed / done * left:.0f} s" if done and elapsed > 0 else "?"
        end = "\n" if left == 0 else "\r"
        stream.write(f"{label}: {done}/{total} cases done, {failed} failed, {left} remaining, about {eta} left{end}")
        stream.flush()

    return show


def _sweep_fits(job: Fits, parameters: Any = None, metrics: Sequence[str] | None = None, histories: bool = False,
               backend: str = "local", scheduler: Any = None, workers: int | None = None,
               chunk_size: int | None = None, out: str | os.PathLike | None = None, force: bool = False,
               threads: int | None = None, retries: int = 2, progress: Any = None) -> Any:
    """:func:`camber.sweep` of a :class:`Fits` job: one case per data file.

    Parameters
    ----------
    job : Fits
    parameters : None
        A fit study has no swept parameters (its cases are the files).
    metrics : list of str, optional
        Metrics to keep (default all; see the module docstring).
    histories : bool
        Must be False (a fit has no time histories).
    backend, scheduler, workers, chunk_size, retries, progress
        As :func:`camber.sweep`; on Dask the tasks receive the file paths (the workers read the files).
    out : str or Path, optional
        Output directory: per-chunk results (resume) and ``fits/<file stem>.tir`` per case.
    force : bool
    threads : int, optional
        Files fitted at a time within a task (default 1).

    Returns
    -------
    SweepResult
        ``cases`` has no parameter columns; ``text['file']`` names each case's file.
    """
    if not isinstance(job, Fits):
        raise CamberError(f"sweep: expected a Fits job, got {job!r}")
    if parameters is not None:
        raise CamberError("sweep: a Fits study has one case per data file; give no parameters")
    if histories:
        raise CamberError("sweep: a Fits study has no time histories; run it with histories=False")
    if metrics is not None and (isinstance(metrics, (str, Mapping)) or not all(isinstance(m, str) for m in metrics)):
        raise CamberError(f"sweep: the metrics of a Fits study are a list of names, got {metrics!r}")
    backend = canonical_name(backend, BACKENDS) if isinstance(backend, str) else backend
    if backend not in BACKENDS:
        raise OptionError("run", "backend", str(one_of("sweep backend", str(backend), BACKENDS, sort=False)), "")
    job.check()
    paths = job.paths()
    cases = CaseTable([], np.zeros((len(paths), 0)), "files", None)
    spec = {"fits": job, "files": [str(p) for p in paths], "metrics": list(metrics) if metrics is not None else None,
            "histories": False, "model": None, "threads": threads,
            "fits_dir": str(Path(out).resolve() / "fits") if out is not None else None}
    return _execute("fits", spec, cases, files_key(paths, job), backend, scheduler, workers, chunk_size, out, force,
                    retries, progress, False, {"files": [str(p) for p in paths], "model": job.model})
