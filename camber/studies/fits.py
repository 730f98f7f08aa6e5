"""Tyre fits over many data files as a study (the ``'fits'`` kind of :data:`camber.studies.tasks.KINDS`).

``camber.sweep(None, Fits(["rig/*.csv"], model="mf61", mode="fy0", start="mf61_example.tir"))`` fits
one file per case with :func:`camber.fit` (the same reader, the same stages, the same solver),
through the study machinery: chunks of files run one after the other here (``threads`` fits at a
time), or as Dask tasks that receive the file paths (never the data; the workers read the files),
and an output directory keeps each finished chunk so a study run again resumes.

Per case (file) the metrics are, for every stage ``S`` (``fy0``, ``fx0``, ``mz0`` ...) and its
measured channel ``C`` (``Fy``, ``Fx``, ``Mz`` ...):

* ``S.C.rmse`` [N or N m] and ``S.C.nrmse`` [-] (the RMSE over the channel's range),
* ``S.points``, ``S.iterations``, ``S.success`` (1 converged, 0 not) and ``S.seconds`` [s];

then ``seconds`` [s] (the whole fit), ``points`` (data points after reading and splitting) and
the fitted values of the coefficients asked for (``coefficients=("PDY1", "PKY1")``, SI, as the
fit reports them).  Text columns: ``file`` (the data file) and ``S.status`` (the solver's words).
With an output directory the fitted set of each case is written to ``OUT/fits/<file stem>.tir``
(``.toml`` for the classic models), exactly as ``camber.fit(file, ..., out=...)`` writes it,
atomically, before any table or plot.  A file that cannot be read, has no usable channel, or
whose fit does not converge is a failed case with its one-line error (naming the file); its
fitted set is not written, and the other files go on.
"""

from __future__ import annotations

import glob as _glob
import hashlib
import os
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from camber.symbolic.errors import CamberError, one_of

__all__ = ["Fits", "run_fits", "files_key", "FIT_KEYS"]

#: the keys of a study file's ``[fit]`` table (the attributes of :class:`Fits`)
FIT_KEYS = ("files", "model", "mode", "start", "fixed", "solver", "loss", "max_iter", "split", "hold", "bounds",
            "weights", "coefficients", "require_convergence")
_GLOB = set("*?[")
_MOMENTS = ("Mx", "My", "Mz")


def _message(exc: BaseException) -> str:
    """One line of an exception (CamberError text as is, others with their type)."""
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return text if isinstance(exc, CamberError) else f"{type(exc).__name__}: {text}"


@dataclass
class Fits:
    """One tyre fit per data file (the ``'fits'`` kind of study).

    Attributes
    ----------
    files : str, Path or sequence of them
        Data files read by :func:`camber.io.tyre_data.read_tyre_data` (CSV, TYDEX ``.tdx``, FSAE
        TTC ``.dat``/``.mat``), or glob patterns (``"data/*.csv"``, sorted), relative to ``root``.
        A pattern that matches nothing is an error; a listed file that is missing or unreadable is
        a failed case.  The same file given twice is fitted once.
    model : str
        ``camber.fit``'s model: ``'mf52'``, ``'mf61'``, ``'mf62'``, ``'pacejka87'``, ``'dugoff'``,
        ``'segel'`` or ``'polynomial'``.
    mode : str
        Magic Formula stages: ``'fx0'``, ``'fy0'``, ``'mz0'``, ``'combined'``, ``'mx'``, ``'my'``,
        ``'all'`` (MF-Tool order).
    start : str or Path, optional
        Start .tir (bundled name or file, relative to ``root`` when it is there); default the
        bundled ``pacejka_book_defaults.tir``, which needs ``fixed``.
    fixed : dict, optional
        FNOMIN [N], UNLOADED_RADIUS [m], LONGVL [m/s], NOMPRES [Pa] (override the start file's).
    solver : {'lm', 'ipopt'}
    loss : {'linear', 'huber'}
    max_iter : int
        Solver iterations per stage.
    split : bool, optional
        Split continuous rig logs into steady sweeps (default: files with a time column).
    hold : sequence of str
        Coefficients kept at their start values.
    bounds : dict, optional
        ``{coefficient: (lower, upper)}`` (SI).
    weights : dict, optional
        ``{channel: weight}`` (scalars: every file has its own points).
    coefficients : sequence of str
        Fitted coefficients to report as metrics (``("PDY1", "PKY1")``).
    require_convergence : bool
        False (default, as :func:`camber.fit`): a fit that stops without converging (``max_iter``
        reached) is kept, flagged by ``S.success`` = 0 with ``S.status`` saying why, and written
        like the others (such fits are often usable: their RMSE is in line with the converged
        ones'); True: it is a failed case and its fitted set is not written.
    root : str or Path, optional
        Folder that relative files, patterns and ``start`` are taken from (default the working
        directory; a study file's own folder in :func:`camber.studies.run_study`).
    """

    files: Any
    model: str = "mf61"
    mode: str = "all"
    start: Any = None
    fixed: Mapping[str, float] | None = None
    solver: str = "lm"
    loss: str = "linear"
    max_iter: int = 200
    split: bool | None = None
    hold: Sequence[str] = ()
    bounds: Mapping[str, Sequence[float]] | None = None
    weights: Mapping[str, float] | None = None
    coefficients: Sequence[str] = field(default_factory=tuple)
    require_convergence: bool = False
    root: Any = None

    # -- checks ----------------------------------------------------------------------------------
    def check(self) -> None:
        """Validate the options (one-line :class:`CamberError` naming the option)."""
        from camber.fitting import MF_MODELS, MODELS
        from camber.ocp.fitting.stages import stages_for

        if self.model not in MODELS:
            raise one_of("fit model", str(self.model), MODELS, sort=False)
        if self.model in MF_MODELS:
            stages_for(self.mode)
        if self.solver not in ("lm", "ipopt"):
            raise one_of("fit solver", str(self.solver), ("lm", "ipopt"), sort=False)
        if self.loss not in ("linear", "huber"):
            raise one_of("fit loss", str(self.loss), ("linear", "huber"), sort=False)
        if not (isinstance(self.max_iter, (int, np.integer)) and not isinstance(self.max_iter, bool)
                and self.max_iter >= 1):
            raise CamberError(f"fits: 'max_iter' must be a positive integer, got {self.max_iter!r}")
        if not isinstance(self.require_convergence, bool):
            raise CamberError(f"fits: 'require_convergence' must be true or false, got {self.require_convergence!r}")
        if self.split is not None and not isinstance(self.split, bool):
            raise CamberError(f"fits: 'split' must be true, false or absent, got {self.split!r}")
        for name in ("fixed", "weights"):
            v = getattr(self, name)
            if v is not None and (not isinstance(v, Mapping) or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) for x in v.values())):
                raise CamberError(f"fits: '{name}' must map names to numbers, got {v!r}")
        if self.bounds is not None and (not isinstance(self.bounds, Mapping) or not all(
                isinstance(b, (list, tuple)) and len(b) == 2 for b in self.bounds.values())):
            raise CamberError(f"fits: 'bounds' must map coefficients to (lower, upper), got {self.bounds!r}")
        for name in ("hold", "coefficients"):
            v = getattr(self, name)
            if isinstance(v, str) or not all(isinstance(x, str) for x in (v or ())):
                raise CamberError(f"fits: '{name}' must be a list of coefficient names, got {v!r}")

    def _root(self) -> Path:
        return Path(self.root) if self.root is not None else Path.cwd()

    def paths(self) -> list[Path]:
        """The data files, absolute, patterns expanded (sorted), in order, each once.

        Raises
        ------
        CamberError
            No files given, a pattern that matches no file, or two files whose fitted sets would
            have the same name (``<stem>.tir``).
        """
        entries = [self.files] if isinstance(self.files, (str, os.PathLike)) else list(self.files or [])
        if not entries:
            raise CamberError("fits: 'files' is empty; give data files or patterns such as \"data/*.csv\"")
        root = self._root()
        found: list[Path] = []
        for e in entries:
            if not isinstance(e, (str, os.PathLike)):
                raise CamberError(f"fits: 'files' entries must be paths or patterns, got {e!r}")
            p = Path(e).expanduser()
            p = p if p.is_absolute() else root / p
            if _GLOB & set(str(e)):
                hits = sorted(Path(h) for h in _glob.glob(str(p)) if Path(h).is_file())
                if not hits:
                    raise CamberError(f"fits: pattern '{e}' matches no file (in {root})")
                found += hits
            else:
                found.append(p)
        out, stems = [], {}
        for p in found:
            p = Path(os.path.abspath(p))
            if p in out:
                continue
            if p.stem in stems:
                raise CamberError(f"fits: '{stems[p.stem]}' and '{p}' would both be fitted to fits/{p.stem}"
                                  f"{self.suffix()}; rename one")
            stems[p.stem] = p
            out.append(p)
        return out

    def suffix(self) -> str:
        """Suffix of the fitted sets: ``.tir`` (Magic Formula) or ``.toml`` (classic models)."""
        from camber.fitting import MF_MODELS

        return ".tir" if self.model in MF_MODELS else ".toml"

    def start_path(self) -> str | None:
        """``start`` as an absolute path when it names a file under ``root``, else as given (bundled name)."""
        if self.start is None:
            return None
        p = Path(self.start).expanduser()
        near = p if p.is_absolute() else self._root() / p
        return str(near.resolve()) if near.is_file() else str(self.start)

    def options(self) -> dict:
        """The keyword arguments of :func:`camber.fit` (besides the data and ``out``)."""
        opts: dict = {"model": self.model, "mode": self.mode, "start": self.start_path(), "split": self.split,
                      "solver": self.solver, "loss": self.loss, "max_iter": int(self.max_iter), "verbose": False}
        if self.fixed:
            opts["fixed"] = {k: float(v) for k, v in self.fixed.items()}
        if self.hold:
            opts["hold"] = tuple(self.hold)
        if self.bounds:
            opts["bounds"] = {k: (float(b[0]), float(b[1])) for k, b in self.bounds.items()}
        if self.weights:
            opts["weights"] = {k: float(v) for k, v in self.weights.items()}
        if self.model not in ("mf52", "mf61", "mf62"):
            for k in ("mode", "start", "fixed", "verbose"):      # classic fits take neither
                opts.pop(k, None)
            if opts.get("solver") == "lm" and self.model == "polynomial":
                opts.pop("solver")
            if opts.get("loss") == "linear" and self.model == "polynomial":
                opts.pop("loss")
            if self.model == "polynomial":
                opts.pop("max_iter", None)
        return opts

    def describe(self) -> str:
        """Text identifying the fit (for the study's fingerprint; the files are hashed separately)."""
        return repr((self.model, self.mode, self.start_path(), sorted((self.fixed or {}).items()), self.solver,
                     self.loss, int(self.max_iter), self.split, tuple(self.hold), sorted((self.bounds or {}).items()),
                     sorted((self.weights or {}).items()), tuple(self.coefficients), self.require_convergence))


def files_key(paths: Sequence[Path], job: Fits) -> str:
    """SHA-256 of the fit and of every file's name and content (missing files by name only):
    a study whose data changed is a different study (its finished chunks are not reused)."""
    h = hashlib.sha256(job.describe().encode())
    start = job.start_path()
    for p in [Path(start)] if start and Path(start).is_file() else []:
        h.update(p.read_bytes())
    for p in paths:
        h.update(str(p).encode() + b"|")
        try:
            with open(p, "rb") as fh:
                for block in iter(lambda: fh.read(1 << 20), b""):
                    h.update(block)
        except OSError:
            h.update(b"<missing>")
    return h.hexdigest()


# ------------------------------------------------------------------------------------------------
# the runner (one chunk of files)
# ------------------------------------------------------------------------------------------------

def _fit_one(path: Path, job: Fits, options: dict, fits_dir: Path | None) -> tuple[dict, dict, dict, str | None]:
    """Fit one file: ``(metrics, units, text, error)``; the fitted set goes to ``fits_dir`` on success."""
    from camber.fitting import fit

    t0 = time.perf_counter()
    text = {"file": str(path)}
    target = tmp = None
    if fits_dir is not None:
        target = fits_dir / f"{path.stem}{job.suffix()}"
        tmp = fits_dir / f".{path.stem}.{os.getpid()}-{uuid.uuid4().hex[:8]}.tmp{job.suffix()}"
    try:
        if not path.is_file():
            raise CamberError(f"{path}: no such data file")
        result = fit(str(path), out=None if tmp is None else str(tmp), force=True, **options)
    except Exception as exc:           # one file failing must not stop the others
        if tmp is not None and tmp.exists():
            tmp.unlink()
        msg = _message(exc)
        return {}, {}, text, msg if (str(path) in msg or path.name in msg) else f"{path.name}: {msg}"
    metrics: dict = {}
    units: dict = {}
    for s in result.stages:
        unit = "N m" if s.channel in _MOMENTS else "N"
        metrics[f"{s.name}.{s.channel}.rmse"], units[f"{s.name}.{s.channel}.rmse"] = float(s.rmse), unit
        metrics[f"{s.name}.{s.channel}.nrmse"], units[f"{s.name}.{s.channel}.nrmse"] = float(s.nrmse), ""
        for k, v, u in (("points", s.n_points, ""), ("iterations", s.iterations, ""),
                        ("success", float(bool(s.success)), ""), ("seconds", s.seconds, "s")):
            metrics[f"{s.name}.{k}"], units[f"{s.name}.{k}"] = float(v), u
        text[f"{s.name}.status"] = str(s.status)
    for c in job.coefficients:
        if c not in result.values:
            if tmp is not None and tmp.exists():
                tmp.unlink()
            return {}, {}, text, f"{path.name}: {one_of('coefficient', c, result.values, context='fit result')}"
        metrics[c], units[c] = float(result.values[c]), ""
    metrics["points"] = float(max((s.n_points for s in result.stages), default=0))
    metrics["seconds"], units["seconds"], units["points"] = time.perf_counter() - t0, "s", ""
    failed = [s for s in result.stages if not s.success]
    if not result.stages or (failed and job.require_convergence):
        if tmp is not None and tmp.exists():
            tmp.unlink()
        why = f"stage {failed[0].name} did not converge ({failed[0].status})" if failed else "no stage was fitted"
        return metrics, units, text, f"{path.name}: {why}"
    if tmp is not None:
        os.replace(tmp, target)        # the fitted set appears whole, under its final name
    return metrics, units, text, None


def run_fits(cm: Any, spec: dict, P: Any) -> tuple:
    """The ``'fits'`` runner: fit the files of the chunk's cases (``spec['_indices']`` into
    ``spec['files']``), ``spec['threads']`` at a time.

    ``cm`` and ``P`` are unused (None: a fit has no compiled vehicle model).  Returns
    ``(metrics, units, histories, errors, stats)`` as every runner of
    :data:`~camber.studies.tasks.KINDS`; ``stats['text']`` carries the text columns (``file``,
    ``S.status``) to :class:`~camber.studies.tasks.ChunkResult`.
    """
    job: Fits = spec["fits"]
    files = [Path(f) for f in spec["files"]]
    idx = [int(i) for i in spec["_indices"]]
    fits_dir = Path(spec["fits_dir"]) if spec.get("fits_dir") else None
    if fits_dir is not None:
        fits_dir.mkdir(parents=True, exist_ok=True)
    options = job.options()
    N = len(idx)
    threads = int(spec.get("threads") or 1)
    if threads > 1 and N > 1:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(max_workers=min(threads, N)) as pool:
            done = list(pool.map(lambda i: _fit_one(files[i], job, options, fits_dir), idx))
    else:
        done = [_fit_one(files[i], job, options, fits_dir) for i in idx]
    metrics: dict = {}
    units: dict = {}
    text: dict = {"file": [""] * N}
    errors: dict = {}
    wanted = spec.get("metrics")
    for j, (m, u, t, err) in enumerate(done):
        if err is None and wanted is not None:
            missing = [w for w in wanted if w not in m]
            if missing:
                err = f"{files[idx[j]].name}: {one_of('metric of the fit', missing[0], m, sort=False)}"
        for k, v in m.items():
            metrics.setdefault(k, np.full(N, np.nan))[j] = v
        units.update({k: v for k, v in u.items() if k not in units})
        for k, v in t.items():
            text.setdefault(k, [""] * N)[j] = v
        if err is not None:
            errors[j] = err
    if wanted is not None:
        metrics = {w: metrics.get(w, np.full(N, np.nan)) for w in wanted}
    for j in errors:
        for col in metrics.values():
            col[j] = np.nan
    return metrics, units, None, errors, {"mapped": 0, "looped": N, "text": text}


# ------------------------------------------------------------------------------------------------
# camber.sweep(None, Fits(...))
# ------------------------------------------------------------------------------------------------
