"""The manoeuvre object: options, role requirements, a run on a compiled model, a result.

A manoeuvre is a test a vehicle-dynamics engineer runs on a car (ISO 3888-1 double lane change,
FMVSS 126 sine with dwell, ISO 4138 steady-state circular driving ...).  Each is a subclass of
:class:`Maneuver` with

* ``name`` (hyphenated, e.g. ``'iso3888-1'``), a one-line ``description`` and the ``standard`` or
  source it follows;
* ``options``: ``{name: Option(default, unit, description)}``, the knobs of the test (speed [m/s],
  amplitudes, durations ...), validated when the manoeuvre is made: an unknown option or a value of
  the wrong kind is a one-line :class:`~camber.symbolic.errors.CamberError` listing the valid ones;
* ``needs``: the input (and output/state) roles it binds to, as :class:`Need` entries; a model
  without one is refused by :meth:`Maneuver.check` with a one-line message naming the role;
* :meth:`Maneuver.run` ``(cm, params=None, progress=None) -> ManeuverResult``.

No manoeuvre knows a model by its name: every signal is found by role through the model's
:class:`~camber.symbolic.interface.Interface`.  SI units throughout, ISO 8855 axes (x forward, y
left, z up; yaw and steer + to the left).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, ClassVar, Mapping

import numpy as np

from camber.codegen.files import jsonable
from camber.symbolic.errors import CamberError, canonical_name, one_of

__all__ = ["Option", "Need", "Maneuver", "SingleRunManeuver", "RUN_OPTIONS", "ManeuverResult", "signal", "has_signal"]


@dataclass(frozen=True)
class Option:
    """One option of a manoeuvre.

    Attributes
    ----------
    default : float, int, bool, str or None
        Value when not given; its type is the option's type (a float option accepts ints).
    unit : str
        SI unit ('' for none).
    description : str
    choices : tuple of str, optional
        The valid values of a text option.
    """

    default: Any
    unit: str
    description: str
    choices: tuple | None = None

    def convert(self, name: str, value, context: str) -> Any:
        """``value`` converted to the option's type (text from the command line included)."""
        d = self.default
        if value is None and d is None:
            return None
        try:
            if isinstance(d, bool):
                if isinstance(value, str):
                    low = value.strip().lower()
                    if low not in ("true", "false", "1", "0", "yes", "no", "on", "off"):
                        raise ValueError
                    return low in ("true", "1", "yes", "on")
                return bool(value)
            if isinstance(d, int) and not isinstance(d, bool):
                v = float(value)
                if not math.isfinite(v) or v != int(v):
                    raise ValueError
                return int(v)
            if isinstance(d, float) or d is None and self.choices is None:
                v = float(value)
                if not math.isfinite(v):
                    raise ValueError
                return v
        except (TypeError, ValueError):
            kind = {bool: "true or false", int: "an integer"}.get(type(d), "a finite number")
            raise CamberError(f"{context}: option '{name}' must be {kind}, got {value!r}") from None
        value = str(value)
        if self.choices is not None and value not in self.choices:
            from camber.symbolic.errors import canonical_name

            value = canonical_name(value, self.choices)
            if value not in self.choices:
                raise one_of(f"value of option '{name}'", value, self.choices, context=context, sort=False)
        return value


@dataclass(frozen=True)
class Need:
    """A role a manoeuvre binds to: any one of ``roles`` (alternatives) of ``kind``.

    ``axle`` / ``wheel`` narrow the search (``Need('input', ('handwheel_angle', 'steer_angle'),
    axle='front')`` is satisfied by a handwheel, or by a front steer angle per axle or per wheel).
    """

    kind: str          # 'input', 'output' or 'state'
    roles: tuple
    axle: str | None = None
    why: str = ""

    def satisfied(self, cm) -> bool:
        return any(_names(cm, self.kind, r, self.axle) for r in self.roles)

    def text(self) -> str:
        where = f" at the {self.axle}" if self.axle else ""
        return " or ".join(self.roles) + f" ({self.kind}{where})" + (f": {self.why}" if self.why else "")


def _names(cm, kind: str, role: str, axle: str | None = None) -> list[str]:
    names = cm.interface.names(kind, role)
    if axle is None:
        return names
    out = []
    for n in names:
        port = cm.interface.port(kind, n)
        if port.axle == axle or (port.role == "handwheel_angle" and axle == "front"):   # a wheel's port carries its axle
            out.append(n)
    return out


def has_signal(cm, kind: str, role: str, wheel: str | None = None, axle: str | None = None) -> bool:
    """Whether ``cm`` has exactly one ``kind`` ('state'/'input'/'output') with this role."""
    try:
        cm.find(kind, role, wheel=wheel, axle=axle)
        return True
    except CamberError:
        return False


def signal(result, cm, role: str, wheel: str | None = None, axle: str | None = None,
           kinds=("output", "state", "input")) -> np.ndarray:
    """The time history of the one signal with ``role`` in a simulation ``result`` of ``cm``.

    Searches outputs, then states, then inputs.  Raises a one-line CamberError naming the role
    when the model has none (or several, without a wheel/axle to choose).
    """
    for kind in kinds:
        if has_signal(cm, kind, role, wheel, axle):
            return np.asarray(result[cm.find(kind, role, wheel=wheel, axle=axle)], float)
    where = f" at {wheel or axle}" if (wheel or axle) else ""
    raise CamberError(f"model '{cm.name}' has no single signal with role '{role}'{where}")


@dataclass
class ManeuverResult:
    """What one manoeuvre run on one model produced.

    Attributes
    ----------
    maneuver, model : str
    options : dict
        The manoeuvre's options as used (SI).
    runs : dict of SimulationResult
        Every simulation the test needed, by a short name (``'main'`` for a single run,
        ``'scalar_5.0_left'`` ...).
    metrics : dict
        The test's metrics (JSON-able: numbers, booleans, text, lists, nested dicts), SI units.
    units : dict
        Unit of each metric (same keys, '' for none).
    tables : dict
        ``{name: {column: list}}``: sweeps and point lists (written as ``<name>.csv``).
    figures : list of (str, callable)
        ``(file stem, draw)`` with ``draw() -> matplotlib.figure.Figure``; drawn by :meth:`save`
        only after every data file is written.
    passed : bool or None
        The test's verdict where the standard defines one.
    notes : list of str
        What the reader should know (e.g. a speed search's bracket).
    documents : dict
        ``{file name: text}``: further files written as they are (e.g. an identification's
        estimates with their names, a derivative table in the format its reader takes).
    """

    maneuver: str
    model: str
    options: dict
    runs: dict = field(default_factory=dict)
    metrics: dict = field(default_factory=dict)
    units: dict = field(default_factory=dict)
    tables: dict = field(default_factory=dict)
    figures: list = field(default_factory=list)
    passed: bool | None = None
    notes: list = field(default_factory=list)
    documents: dict = field(default_factory=dict)

    def __getitem__(self, name: str):
        if name not in self.metrics:
            raise one_of("metric", name, self.metrics, context=f"manoeuvre '{self.maneuver}'", sort=False)
        return self.metrics[name]

    @property
    def main(self):
        """The first (or only) simulation."""
        return next(iter(self.runs.values()))

    def summary(self) -> str:
        """Readable lines: the verdict, then each scalar metric with its unit."""
        lines = [f"{self.maneuver} on {self.model}"
                 + ("" if self.passed is None else f": {'PASS' if self.passed else 'FAIL'}")]
        for k, v in self.metrics.items():
            if isinstance(v, (dict, list)):
                continue
            u = self.units.get(k, "")
            u = "" if u in ("1", "-") else u
            text = f"{v:.6g}" if isinstance(v, float) else str(v)
            lines.append(f"  {k:<40}{text:>16} {u}".rstrip())
        lines += [f"  note: {n}" for n in self.notes]
        return "\n".join(lines)

    def scalar_metrics(self) -> dict:
        """The scalar metrics (numbers, booleans, text) by name, nested dicts flattened with dots
        (``{"peak": {"FL": 1.0}}`` gives ``"peak.FL"``); lists are left out (sweeps are :attr:`tables`)."""
        out: dict = {}

        def walk(prefix: str, value) -> None:
            if isinstance(value, Mapping):
                for k, v in value.items():
                    walk(f"{prefix}.{k}" if prefix else str(k), v)
            elif not isinstance(value, (list, tuple, np.ndarray)):
                out[prefix] = value.item() if isinstance(value, np.generic) else value

        walk("", self.metrics)
        return out

    def _metric_unit(self, name: str) -> str:
        unit = self.units.get(name, self.units.get(name.split(".", 1)[0], ""))
        return unit if isinstance(unit, str) else ""

    def to_frame(self, table: str | None = None):
        """The metrics, or one of the :attr:`tables`, as a pandas DataFrame.

        Parameters
        ----------
        table : str, optional
            A table's name (the ``<name>.csv`` :meth:`save` writes): its columns as they are.
            Default: the metrics, one row per scalar metric (:meth:`scalar_metrics`), index
            ``metric``, columns ``value`` and ``unit`` (SI).

        Returns
        -------
        pandas.DataFrame
            ``df.attrs`` holds ``maneuver``, ``model``, ``passed`` and ``options`` (and, for the
            metrics, ``units``).  Needs pandas (``pip install 'camber[pandas]'``).

        Raises
        ------
        CamberError
            For a table the result does not have (the message lists them).
        """
        from camber.interop import pandas

        pd = pandas("ManeuverResult.to_frame")
        if table is not None:
            if table not in self.tables:
                raise one_of("table", table, self.tables, context=f"manoeuvre '{self.maneuver}'", sort=False)
            df = pd.DataFrame({c: np.asarray(v) for c, v in self.tables[table].items()})
        else:
            metrics = self.scalar_metrics()
            numeric = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in metrics.values())
            values = np.array(list(metrics.values()), dtype=float if numeric else object)
            df = pd.DataFrame({"value": values, "unit": [self._metric_unit(k) for k in metrics]},
                              index=pd.Index(list(metrics), name="metric"))
            df.attrs["units"] = dict(zip(df.index, df["unit"]))
        df.attrs.update(maneuver=self.maneuver, model=self.model, passed=self.passed, options=dict(self.options))
        return df

    def _repr_html_(self) -> str:
        """Jupyter's view: the verdict, one row per scalar metric (name, value, SI unit), the notes."""
        from camber.interop import html_table

        verdict = "" if self.passed is None else (": PASS" if self.passed else ": FAIL")
        rows = ([k, v, self._metric_unit(k)] for k, v in self.scalar_metrics().items())
        extra = [f"tables: {', '.join(self.tables)}"] if self.tables else []
        extra += [f"runs: {', '.join(self.runs)}"] if len(self.runs) > 1 else []
        return html_table(["metric", "value", "unit"], rows, caption=f"{self.maneuver} on {self.model}{verdict}",
                          notes=[f"note: {n}" for n in self.notes] + extra)

    def to_json(self) -> str:
        return json.dumps({"maneuver": self.maneuver, "model": self.model, "options": self.options,
                           "passed": self.passed, "metrics": jsonable(self.metrics), "units": self.units,
                           "notes": self.notes}, indent=2, allow_nan=True)

    def files(self) -> list[str]:
        """The file names :meth:`save` writes."""
        single = len(self.runs) == 1
        names = ["simulation.csv"] if single else [f"{k}.csv" for k in self.runs]
        names += [f"{k}.csv" for k in self.tables] + list(self.documents) + ["metrics.json", "summary.txt"]
        return names + [f"{stem}.png" for stem, _ in self.figures]

    def write_tables(self, directory) -> list[Path]:
        """Write each table as ``<name>.csv`` into ``directory`` (overwriting: a fresh work directory)."""
        from camber.codegen.files import write_csv

        paths = []
        for k, table in self.tables.items():
            cols = list(table)
            data = np.column_stack([np.asarray(table[c], float) for c in cols]) if cols else np.zeros((0, 0))
            paths.append(write_csv(Path(directory) / f"{k}.csv", cols, data, force=True))
        return paths

    def save(self, out, force: bool = False, dpi: int = 110) -> list[Path]:
        """Write the runs (CSV), tables (CSV), metrics.json and summary.txt, then the figures (PNG).

        Refuses to overwrite existing files unless ``force``; every file is written atomically,
        the data before any figure is drawn.
        """
        from camber.codegen.files import atomic_write
        from camber.outputs import output_directory

        out = Path(out)
        names = self.files()
        single = len(self.runs) == 1
        with output_directory(out, names, force) as work:
            for k, res in self.runs.items():
                res.to_csv(work / ("simulation.csv" if single else f"{k}.csv"), force=True)
            self.write_tables(work)
            for name, text in self.documents.items():
                with atomic_write(work / name, force=True) as fh:
                    fh.write(text)
            with atomic_write(work / "metrics.json", force=True) as fh:
                fh.write(self.to_json() + "\n")
            with atomic_write(work / "summary.txt", force=True) as fh:
                fh.write(self.summary() + "\n")
            for stem, draw in self.figures:
                fig = draw()
                with atomic_write(work / f"{stem}.png", "wb", force=True) as fh:
                    fig.savefig(fh, format="png", dpi=dpi)
        return [out / n for n in names]


class Maneuver:
    """Base class of the standard manoeuvres (see the module docstring).

    Parameters
    ----------
    **options
        Values for the entries of :attr:`options` (SI units); text values (from the command line)
        are converted.
    """

    name: ClassVar[str] = ""
    description: ClassVar[str] = ""
    standard: ClassVar[str] = ""
    options: ClassVar[Mapping[str, Option]] = {}
    needs: ClassVar[tuple] = ()
    #: what the errors call it ("manoeuvre 'iso4138': unknown option ...")
    kind: ClassVar[str] = "manoeuvre"

    def __init__(self, **options):
        context = f"{self.kind} '{self.name}'"
        values = {}
        for k, v in options.items():
            key = k.replace("-", "_")
            if key not in self.options:
                raise one_of("option", k, self.options, context=context, sort=False)
            values[key] = self.options[key].convert(key, v, context)
        self.values = {k: values.get(k, o.default) for k, o in self.options.items()}

    def __getattr__(self, name):
        values = self.__dict__.get("values")
        if values is not None and name in values:
            return values[name]
        raise AttributeError(name)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.values.items())
        return f"maneuver({self.name!r}, {args})"

    def check(self, cm) -> None:
        """Refuse (one-line CamberError) a model lacking a role this manoeuvre needs."""
        for need in self.needs:
            if not need.satisfied(cm):
                raise CamberError(f"{self.kind} '{self.name}' needs {need.text()}; model '{cm.name}' has none "
                                  f"(its inputs: {cm.interface.summary('input') or 'none'})")

    def run(self, cm, params=None, progress: Callable[[str], None] | None = None) -> ManeuverResult:
        """Run the test on compiled model ``cm`` with parameter overrides ``params``."""
        raise NotImplementedError

    def result(self, cm, **fields) -> ManeuverResult:
        """A :class:`ManeuverResult` stamped with this manoeuvre, the model and the options."""
        return ManeuverResult(self.name, cm.name, dict(self.values), **fields)

    @classmethod
    def describe_options(cls) -> str:
        """One line per option: name, default, unit, description."""
        lines = []
        for k, o in cls.options.items():
            d = "" if o.default is None else f" = {o.default}"
            choices = f" (one of {', '.join(o.choices)})" if o.choices else ""
            lines.append(f"{k}{d} {o.unit}".rstrip() + f": {o.description}{choices}")
        return "\n".join(lines)


#: options every single-run manoeuvre has (speed and duration defaults are the subclass's own)
RUN_OPTIONS = {
    "dt": Option(1e-3, "s", "integration step and output sample interval"),
    "integrator": Option("rk4", "", "integration method", choices=("rk4", "rk2", "semi-implicit", "euler", "cvodes")),
    "output_every": Option(1, "", "keep every N-th step in the output (decimation of long runs)"),
}


class SingleRunManeuver(Maneuver):
    """A manoeuvre that is one simulation of open-loop input signals, then its metrics.

    Subclasses define :meth:`inputs` (the signals by role and the duration) and may define
    :meth:`evaluate` (metrics) and :meth:`draw` (figures); their ``options`` should include
    ``speed`` and ``duration`` (``None`` = the manoeuvre's own) and :data:`RUN_OPTIONS`.  The run
    starts from :func:`camber.maneuvers.open_loop.initial_state` (straight running at ``speed`` for a
    moving vehicle, static equilibrium otherwise).
    """

    def inputs(self, cm, params=None) -> tuple[dict, float]:
        """``({input name: signal}, duration [s])``."""
        raise NotImplementedError

    def evaluate(self, cm, res, params=None) -> tuple[dict, dict]:
        """``(metrics, units)`` of a finished simulation ``res``; none by default."""
        return {}, {}

    def draw(self, cm, res) -> list:
        """``[(file stem, draw)]`` figures beyond the standard ``simulation`` plot."""
        return []

    def run(self, cm, params=None, progress: Callable[[str], None] | None = None) -> ManeuverResult:
        from camber.codegen.simulate import check_memory, simulate

        from .open_loop import initial_state

        self.check(cm)
        p = cm.parameter_vector(params)
        inputs, duration = self.inputs(cm, p)
        dt = float(self.values.get("dt", 1e-3))
        every = int(self.values.get("output_every", 1))
        if not (math.isfinite(dt) and dt > 0):
            raise CamberError(f"manoeuvre '{self.name}': option 'dt' must be positive, got {dt}")
        if every < 1:
            raise CamberError(f"manoeuvre '{self.name}': option 'output_every' must be a positive integer, got {every}")
        speed = float(self.values.get("speed") or 0.0)
        n_steps = max(every, every * int(round(duration / (dt * every))))
        n_samples = n_steps // every + 1
        check_memory(cm, n_steps, n_samples, factor=4.0)
        t = np.linspace(0.0, n_steps * dt, n_samples)
        x0 = initial_state(cm, speed, p)
        if progress is not None:
            progress(f"simulating '{self.name}' for {t[-1]:g} s ({self.values.get('integrator', 'rk4')}, dt {dt:g} s)")
        res = simulate(cm, t, inputs, x0=x0, params=p, method=self.values.get("integrator", "rk4"), substeps=every)
        metrics, units = self.evaluate(cm, res, p)
        figures = [("simulation", lambda: res.plot(title=f"{cm.name}: {self.name}"
                                                   + (f" at {speed:g} m/s" if speed else "")))]
        figures += self.draw(cm, res)
        return self.result(cm, runs={"main": res}, metrics=metrics, units=units, figures=figures)


def registered_class(registry: Mapping[str, tuple[str, str]], name: str, package: str, what: str) -> type:
    """The class a registry ``{name: (module, class)}`` names, imported on first use.

    ``name`` is matched with hyphens and underscores alike; an unknown name is a one-line error
    listing the valid ones (``what`` names the kind: 'manoeuvre', 'problem', 'identification').
    """
    from importlib import import_module

    key = canonical_name(name, registry)
    if key not in registry:
        raise one_of(what, name, registry, sort=False)
    module, cls = registry[key]
    try:
        return getattr(import_module(f"{package}.{module}"), cls)
    except (ImportError, AttributeError) as exc:  # pragma: no cover - a registry entry without its code
        raise CamberError(f"{what} '{key}' is not available: {exc}") from None
