"""camber's command line (names are stable: see DESIGN.md, "Command line").

    camber --version
    camber models
    camber derive MODEL [--method M] [--params FILE] [--latex FILE] [--force]
    camber simulate MODEL --maneuver NAME [--maneuver-option NAME=VALUE ...] [--speed M_S] [--duration S]
                    [--params FILE] [--set NAME=VALUE ...] [--method M] [--integrator I] [--dt S]
                    [--output-every N] --out DIR [--force]
    camber tire eval FILE.tir --input GRID.csv --output OUT.csv [--pure] [--limits] [--mount SIDE] [--turn-slip] [--strict] [--force]
    camber tire plot FILE.tir --out DIR [--pure] [--limits] [--mount SIDE] [--strict] [--force]
    camber fit DATA.csv --model MODEL [--mode MODE] [--start START.tir] --out FITTED.tir [--report DIR] [--quiet] [--force]
    camber export MODEL --out DIR [--tire FILE.tir] [--bake-parameters] [--force]
    camber kinematics GEOMETRY --analysis NAME --out DIR [--axle AXLE] [--travel MIN MAX] [--rack MIN MAX]
                      [--points N] [--force]
    camber stability MODEL [--params FILE] [--set NAME=VALUE ...] [--method M]
    camber maneuvers
    camber problems
    camber optimize PROBLEM --model MODEL [--problem-option NAME=VALUE ...] [--speed M_S] [--tire FILE.tir]
                    [--params FILE] [--set NAME=VALUE ...] --out DIR [--force]
    camber demo [--out DIR] [--force]

Names of models, manoeuvres, integrators, methods and analyses may be typed with hyphens or
underscores (``quarter-car``, ``random_road``).  Bad input ends with one line on stderr naming the
file, key or value, and exit status 2; a file that cannot be written gives
``camber: error: cannot write DIR/FILE: <reason>`` (status 2); Ctrl-C gives ``camber: interrupted``
(status 130).  Commands that write several files write them whole or not at all
(:func:`camber.outputs.output_directory`).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

from camber import __version__
from camber.outputs import check_outputs_free, describe_os_error, output_directory, write_error
from camber.symbolic.errors import CamberError, canonical_name

#: exit status on Ctrl-C (128 + SIGINT, as shells report it)
EXIT_INTERRUPTED = 130


#: set by ``--quiet`` (every command has it): no progress lines on stderr; errors and warnings still show
_QUIET = False


def _progress(msg: str) -> None:
    """One progress line on stderr (``[camber] ...``), unless ``--quiet``."""
    if not _QUIET:
        print(f"[camber] {msg}", file=sys.stderr, flush=True)


def _outputs_free(out: Path, names, force: bool) -> None:
    """Refuse to overwrite any of ``names`` in ``out`` unless ``force``."""
    check_outputs_free(out, names, force)


def _positive(option: str, value, integer: bool = False):
    if value is None:
        return None
    if value <= 0:
        kind = "a positive integer" if integer else "a positive number"
        raise CamberError(f"{option} {value:g}: must be {kind}")
    return value


def _overrides(items) -> dict:
    """``['k_s=30000', ...]`` -> ``{'k_s': 30000.0}``, with a one-line error for a malformed item."""
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            if not sep or not name.strip():
                raise ValueError
            out[name.strip()] = float(value)
        except ValueError:
            raise CamberError(f"--set {item}: expected NAME=VALUE with a number, e.g. --set k_s=30000") from None
    return out


def _option_value(text: str):
    """'true'/'false' -> bool, numbers -> int/float, anything else the string."""
    low = text.strip().lower()
    if low in ("true", "yes", "on"):
        return True
    if low in ("false", "no", "off"):
        return False
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text.strip()


def _model_options(items) -> dict:
    """``['variant=kinematic', 'wheel_spin=true']`` -> ``{'variant': 'kinematic', 'wheel_spin': True}``."""
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise CamberError(f"--option {item}: expected NAME=VALUE, e.g. --option variant=kinematic")
        out[name.strip().replace("-", "_")] = _option_value(value)
    return out


def _model_kwargs(args) -> dict:
    """The model's tyre and option arguments shared by derive, simulate, stability and export."""
    kw = _model_options(getattr(args, "option", None))
    if getattr(args, "tire", None) is not None:
        kw["tire"] = args.tire
    if getattr(args, "tire_rear", None) is not None:
        kw["tire_rear"] = args.tire_rear
    return kw


def _add_parameter_arguments(s) -> None:
    """--params, --set, --method, the model options and tyres, --out and --force: a command that
    compiles a model with overrides (optimize, identify) and writes an output folder."""
    s.add_argument("--params", help="parameter set (TOML) replacing the bundled one")
    s.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override one parameter (SI value); repeatable")
    s.add_argument("--method", help="equation formulation: lagrange or newton-euler (default: the model's own)")
    _add_model_arguments(s)
    s.add_argument("--out", required=True, help="output directory")
    s.add_argument("--force", action="store_true", help="overwrite existing output")


def _add_model_arguments(s, tire_help: str | None = None) -> None:
    s.add_argument("--tire", help=tire_help or "tyre of every axle (or the front one with --tire-rear): a .tir "
                   "file (bundled ones by name) or a classic model name; models with tyres only")
    s.add_argument("--tire-rear", help="tyre of the rear axle (.tir or classic name)")
    s.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                   help="a model option, e.g. --option variant=kinematic (camber models lists them); repeatable")


def cmd_models(args) -> int:
    from camber.symbolic.vehicles import MODELS

    print(f"{'model':<16}{'DOF':>4}  description")
    for name, info in MODELS.items():
        print(f"{name:<16}{info.dof:>4}  {info.description}")
        print(f"{'':<22}inputs: {info.inputs}")
        extra = []
        if info.takes_tyres:
            extra.append(f"tyres: {info.default_tyre} (--tire)")
        if info.options():
            extra.append("options: " + ", ".join(info.options()))
        if extra:
            print(f"{'':<22}{'; '.join(extra)}")
    return 0


def cmd_derive(args) -> int:
    from camber.codegen.files import atomic_write
    from camber.models import model

    if args.latex and Path(args.latex).exists() and not args.force:
        raise CamberError(f"{args.latex}: exists; use --force to overwrite")
    t0 = time.perf_counter()
    m = model(args.model, args.params, method=args.method, **_model_kwargs(args))
    print(m)
    print(f"  derived in {time.perf_counter() - t0:.3f} s")
    if args.latex:
        try:
            with atomic_write(args.latex, force=args.force) as fh:
                fh.write(m.latex())
        except OSError as exc:
            raise write_error(exc, args.latex) from None
        print(f"  LaTeX written to {args.latex}")
    return 0


def _maneuver_options(items, flag: str = "--maneuver-option") -> dict:
    """``['radius=100', ...]`` -> ``{'radius': '100'}`` (converted by the manoeuvre or problem), one-line errors
    naming ``flag``."""
    out = {}
    for item in items or []:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise CamberError(f"{flag} {item}: expected NAME=VALUE, e.g. {flag} radius=100")
        out[name.strip().replace("-", "_")] = value.strip()
    return out


def _compiled_with_overrides(args):
    """``(compiled model, cache hit, parameter vector)`` of ``args.model`` with its options, tyres,
    parameter set and ``--set`` overrides, with progress lines on a cache miss or hit."""
    from camber.models import compiled

    cm, hit = compiled(args.model, args.params, method=args.method, **_model_kwargs(args),
                       progress=lambda: _progress(f"model {args.model}: deriving and compiling (cached for the next run)"))
    if hit:
        _progress(f"model {args.model}: loaded from the cache")
    return cm, hit, cm.parameter_vector(_overrides(args.set))


def _build_maneuver(args):
    """The manoeuvre object of ``args``: --speed, --duration, --dt, --integrator and --output-every
    become its options where it has them; --maneuver-option NAME=VALUE sets any option."""
    from camber.maneuvers import maneuver_class

    cls = maneuver_class(args.maneuver)
    options = _maneuver_options(getattr(args, "maneuver_option", None))
    for flag, key in (("--speed", "speed"), ("--duration", "duration"), ("--dt", "dt"),
                      ("--integrator", "integrator"), ("--output-every", "output_every")):
        value = getattr(args, key, None)
        if value is None:
            continue
        if key not in cls.options:
            raise CamberError(f"{flag}: manoeuvre '{cls.name}' has no option '{key}' (its options: "
                              f"{', '.join(cls.options) or 'none'})")
        options.setdefault(key, value)
    return cls(**options)


def cmd_simulate(args) -> int:
    import numpy as np

    from camber.codegen.files import atomic_write
    from camber.codegen.integrators import METHODS
    from camber.models import model_names
    from camber.symbolic.errors import one_of

    # validate every name and number before the (possibly slow) derivation
    if args.model not in model_names():
        raise one_of("model", args.model, model_names())
    if args.integrator is not None and args.integrator not in METHODS:
        raise one_of("integration method", args.integrator, METHODS)
    _positive("--dt", args.dt)
    _positive("--duration", args.duration)
    _positive("--speed", args.speed)
    _positive("--output-every", args.output_every, integer=True)
    m = _build_maneuver(args)
    out = Path(args.out)
    _outputs_free(out, ["summary.txt", "metrics.json"], args.force)
    cm, hit, params = _compiled_with_overrides(args)
    m.check(cm)
    _progress(f"running '{m.name}' on {cm.name}")
    t0 = time.perf_counter()
    result = m.run(cm, params, progress=_progress)
    wall = time.perf_counter() - t0
    head = f"model {cm.name} ({'cached' if hit else 'compiled now'}), manoeuvre '{m.name}': {m.description}"
    if len(result.runs) != 1:        # a test of several runs: its own files
        _outputs_free(out, result.files(), args.force)
        result.notes.append(f"{len(result.runs)} simulations, {wall:.2f} s wall")
        files = result.save(out, force=args.force)
        print(head)
        print(result.summary())
        print("wrote " + ", ".join(str(f) for f in files))
        return 0
    # one run: its CSV and plot, the signal table of every state and output, and the metrics
    res = result.main
    speed = m.values.get("speed")
    every = int(m.values.get("output_every", 1))
    h = float(res.t[1] - res.t[0]) / every if res.t.size > 1 else float(m.values.get("dt", 0.0))
    lines = [head, (f"speed {speed:g} m/s, " if speed else "") + f"{res.t[-1]:g} s simulated in {wall:.3f} s wall "
             f"({res.method}, dt {h:g} s" + (f", output every {every} steps" if every > 1 else "") + ")",
             f"{'signal':<30}{'min':>14}{'max':>14}{'rms(dev)':>14}  unit"]
    for name in res.groups["states"] + res.groups["outputs"]:
        v = res[name]
        lines.append(f"{name:<30}{v.min():>14.6g}{v.max():>14.6g}{np.std(v):>14.6g}  {res.units.get(name, '')}")
    if result.metrics:
        lines += ["", "metrics:"] + result.summary().splitlines()[1:]
    summary = "\n".join(lines) + "\n"
    figures = [f for f in result.figures if f[0] != "simulation"]
    files = (["simulation.csv", "simulation.png", "summary.txt", "metrics.json"] + [f"{k}.csv" for k in result.tables]
             + [f"{s}.png" for s, _ in figures])
    _outputs_free(out, files, args.force)
    with output_directory(out, files, args.force) as work:
        res.to_csv(work / "simulation.csv", force=True)
        result.write_tables(work)
        with atomic_write(work / "summary.txt", force=True) as fh:
            fh.write(summary)
        with atomic_write(work / "metrics.json", force=True) as fh:
            fh.write(result.to_json() + "\n")
        fig = res.plot(title=f"{cm.name}: {m.name}" + (f" at {speed:g} m/s" if speed else ""))
        with atomic_write(work / "simulation.png", "wb", force=True) as fh:
            fig.savefig(fh, format="png", dpi=110)
        for stem, draw in figures:
            with atomic_write(work / f"{stem}.png", "wb", force=True) as fh:
                draw().savefig(fh, format="png", dpi=110)
    print(summary, end="")
    print("wrote " + ", ".join(str(out / f) for f in files))
    return 0


def cmd_problems(args) -> int:
    from camber.problems import problem_class, problem_names

    for name in problem_names():
        cls = problem_class(name)
        print(f"{name:<24}{cls.description}" + (f" [{cls.standard}]" if cls.standard else ""))
        print(f"{'':<24}needs: {'; '.join(n.text() for n in cls.needs) or 'none'}")
        opts = ", ".join(f"{k}={'' if o.default is None else o.default}" + (f" {o.unit}" if o.unit else "")
                         for k, o in cls.options.items())
        print(f"{'':<24}options: {opts or 'none'}")
    print("set an option with --problem-option NAME=VALUE (SI units); --speed sets the option 'speed'")
    return 0


def cmd_optimize(args) -> int:
    from camber.models import model_names
    from camber.problems import problem_class
    from camber.symbolic.errors import one_of

    if args.model not in model_names():
        raise one_of("model", args.model, model_names())
    _positive("--speed", args.speed)
    cls = problem_class(args.problem)
    options = _maneuver_options(getattr(args, "problem_option", None), "--problem-option")
    if args.speed is not None:
        if "speed" not in cls.options:
            raise CamberError(f"--speed: problem '{cls.name}' has no option 'speed' (its options: "
                              f"{', '.join(cls.options) or 'none'})")
        options.setdefault("speed", args.speed)
    prob = cls(**options)
    out = Path(args.out)
    _outputs_free(out, ["summary.txt", "metrics.json"], args.force)
    cm, hit, params = _compiled_with_overrides(args)
    prob.check(cm)
    _progress(f"solving '{prob.name}' on {cm.name}")
    result = prob.solve(cm, params, progress=_progress)
    _outputs_free(out, result.files(), args.force)
    files = result.save(out, force=args.force)
    print(f"model {cm.name} ({'cached' if hit else 'compiled now'}), problem '{prob.name}': {prob.description}")
    print(result.summary())
    print("wrote " + ", ".join(str(f) for f in files))
    return 0


def cmd_identify(args) -> int:
    from camber.identification import identification_class
    from camber.models import model_names
    from camber.symbolic.errors import one_of

    cls = identification_class(args.problem)
    options = _maneuver_options(getattr(args, "problem_option", None), "--problem-option")
    ident = cls(**options)
    data = [Path(d) for d in args.data]
    for d in data:
        if not d.is_file():
            raise CamberError(f"--data: {d}: no such file")
    cm, params = None, None
    if args.model is not None:
        if args.model not in model_names():
            raise one_of("model", args.model, model_names())
        cm, hit, vector = _compiled_with_overrides(args)
        params = dict(zip(cm.parameter_names, (float(v) for v in vector)))
    elif cls.needs_model:
        raise CamberError(f"identification '{cls.name}' needs --model (camber models lists them)")
    out = Path(args.out)
    _outputs_free(out, ["summary.txt", "metrics.json", "estimates.csv"], args.force)
    _progress(f"identifying '{ident.name}'" + (f" on {cm.name}" if cm is not None else ""))
    result = ident.run(data, cm, params, progress=_progress)
    _outputs_free(out, result.files(), args.force)
    files = result.save(out, force=args.force)
    print(f"identification '{ident.name}': {ident.description}")
    print(result.summary())
    print("wrote " + ", ".join(str(f) for f in files))
    return 0


def cmd_stability(args) -> int:
    from camber.codegen.integrators import stability
    from camber.models import compiled, model_names
    from camber.symbolic.errors import one_of

    if args.model not in model_names():
        raise one_of("model", args.model, model_names())
    from camber.maneuvers import initial_state

    _positive("--speed", args.speed)
    cm, hit = compiled(args.model, args.params, method=args.method, **_model_kwargs(args),
                       progress=lambda: _progress(f"model {args.model}: deriving and compiling (cached for the next run)"))
    p = cm.parameter_vector(_overrides(args.set))
    moving = cm.interface.has("state", "longitudinal_speed")
    x = initial_state(cm, args.speed, p)
    rep = stability(cm, x, None, p)
    where = f"straight running at {args.speed:g} m/s" if moving else "static equilibrium"
    print(f"model {cm.name}: linearised at {where} "
          f"({', '.join(f'{n} = {v:.6g}' for n, v in zip(cm.state_names, x))})")
    print(f"{'mode':<6}{'eigenvalue [1/s]':>28}{'frequency [Hz]':>16}{'damping [-]':>13}  mostly")
    for i, m in enumerate(rep.modes, 1):
        lam = m.eigenvalue
        ev = f"{lam.real:.6g}" + (f" +/- {abs(lam.imag):.6g}j" if abs(lam.imag) > 0 else "")
        motion = getattr(m, "motion", "") or ""
        print(f"{i:<6}{ev:>28}{m.frequency:>16.6g}{m.damping:>13.4g}  {m.state}"
              + (f" ({motion})" if motion and motion != m.state else ""))
    print("largest stable step per integrator (linear stability at this state):")
    print(rep.table())
    return 0


def cmd_maneuvers(args) -> int:
    from camber.maneuvers import maneuver_class, maneuver_names

    for name in maneuver_names():
        cls = maneuver_class(name)
        head = f"{name:<24}{cls.description}" + (f" [{cls.standard}]" if cls.standard else "")
        print(head)
        needs = "; ".join(n.text() for n in cls.needs) or "none"
        print(f"{'':<24}needs: {needs}")
        opts = ", ".join(f"{k}={'' if o.default is None else o.default}" + (f" {o.unit}" if o.unit else "")
                         for k, o in cls.options.items())
        print(f"{'':<24}options: {opts or 'none'}")
    print("set an option with --maneuver-option NAME=VALUE (SI units); --speed, --duration, --dt, --integrator "
          "and --output-every set the options of those names")
    return 0


def cmd_tire_eval(args) -> int:
    import numpy as np

    from camber.codegen.files import check_writable
    from camber.io.table import read_table, write_table
    from camber.tyres import tyre

    check_writable(args.output, args.force)
    turn_slip = getattr(args, "turn_slip", False)
    t = tyre(args.file, combined=not args.pure, limits=args.limits, mount=args.mount, turn_slip=turn_slip,
             strict=args.strict)
    grid = read_table(args.input, required=("Fz", "kappa", "alpha"), optional=("gamma", "vx", "p", "phit"))
    if "phit" in grid and not turn_slip and np.any(grid["phit"] != 0):
        raise CamberError(f"{args.input}: column 'phit' has non-zero turn slip but the tyre is built "
                          f"without it; add --turn-slip (Magic Formula 6.1/6.2)")
    if grid.dropped:
        print(grid.report(), file=sys.stderr)
    n = len(grid)
    col = lambda name: grid[name] if name in grid else None
    import warnings

    from camber.codegen.tyre_inputs import warn_inputs
    from camber.symbolic.errors import CamberWarning
    warn_inputs(grid["Fz"], col("gamma"), where=str(args.input), lines=grid.lines, stacklevel=2)
    with warnings.catch_warnings():   # said above, with the file and its line numbers
        warnings.simplefilter("ignore", CamberWarning)
        res = t.forces(grid["Fz"], grid["kappa"], grid["alpha"], col("gamma"), col("vx"), col("p"), col("phit"))
    columns = {"Fz": grid["Fz"], "kappa": grid["kappa"], "alpha": grid["alpha"],
               "gamma": col("gamma") if "gamma" in grid else np.zeros(n),
               "vx": col("vx") if "vx" in grid else np.full(n, t.defaults["vx"])}
    if "p" in grid:
        columns["p"] = grid["p"]
    columns.update(res)
    try:
        write_table(args.output, columns, force=args.force)
    except OSError as exc:
        raise write_error(exc, args.output) from None
    print(f"{args.output}: {n} points, columns {', '.join(columns)} (SI, ISO-W)")
    return 0


def cmd_tire_plot(args) -> int:
    from camber.tyre_plots import FILES, plot_tyre
    from camber.tyres import tyre

    out = Path(args.out)
    _outputs_free(out, FILES, args.force)
    t = tyre(args.file, combined=not args.pure, limits=args.limits, mount=args.mount, strict=args.strict)
    with output_directory(out, FILES, args.force) as work:
        written = plot_tyre(t, work, force=True, title=Path(args.file).name)
    for path in written:
        print(f"wrote {out / Path(path).name}")
    return 0


def cmd_fit(args) -> int:
    from camber.fitting import fit

    fixed = {k: v for k, v in (("FNOMIN", args.fnomin), ("UNLOADED_RADIUS", args.r0), ("LONGVL", args.longvl),
                                ("NOMPRES", args.nompres)) if v is not None}
    _progress(f"fitting {args.model} ({args.mode}) to {args.data}")
    result = fit(args.data, model=args.model, mode=args.mode, start=args.start, out=args.out, report=args.report,
                 fixed=fixed or None, force=args.force, solver=args.solver, loss=args.loss,
                 progress=lambda line: _progress(line.strip()), **({"verbose": False} if args.quiet else {}))
    print(result.summary())
    print(f"wrote {args.out}" + (f" and {Path(args.report) / 'report.md'}" if args.report else ""))
    return 0


def cmd_export(args) -> int:
    import numpy as np

    from camber.codegen.export import export_c
    from camber.maneuvers import MANEUVERS, initial_state, maneuver_inputs
    from camber.models import compiled, model_names
    from camber.symbolic.errors import one_of

    if args.model.lower().endswith(".tir"):          # a tyre file alone: its force and moment function
        from camber.codegen.export import export_tyre_c
        from camber.tyres import tyre as load_tyre

        out = Path(args.out)
        names = ["tyre.c", "tyre.h", "tyre_model.h", "tyre_model.c", "main.c", "Makefile", "CMakeLists.txt",
                 "README.md"]
        _outputs_free(out, names, args.force)
        tyre = load_tyre(args.model)
        with output_directory(out, names, args.force) as work:
            files = export_tyre_c(tyre, work, bake_parameters=args.bake_parameters, force=True)
        for f in files:
            print(f"wrote {out / Path(f).name}")
        print(f"build: make -C {args.out}; run: (cd {args.out} && ./tyre_eval > tyre.csv)")
        return 0
    if args.model not in model_names():
        raise one_of("model", args.model, model_names() + ["<file>.tir"])
    if args.maneuver not in MANEUVERS:
        raise one_of("manoeuvre", args.maneuver, MANEUVERS)
    _positive("--dt", args.dt)
    _positive("--duration", args.duration)
    _positive("--steps", args.steps, integer=True)
    out = Path(args.out)
    if args.fmu:
        return _export_fmu(args, out)
    names = [f"{args.model}{ext}" for ext in (".c", ".h", "_model.h", "_model.c")] + [
        "main.c", "Makefile", "CMakeLists.txt", "README.md", "maneuver_inputs.csv"]
    _outputs_free(out, names, args.force)
    from camber.models import MODELS

    takes_tyres = MODELS[canonical_name(args.model, MODELS)].takes_tyres
    kwargs = _model_kwargs(args)
    if not takes_tyres:      # --tire on a model without tyres: export the tyre function alongside
        kwargs.pop("tire", None)
    cm, hit = compiled(args.model, args.params, **kwargs,
                       progress=lambda: _progress(f"model {args.model}: deriving and compiling (cached for the next run)"))
    if hit:
        _progress(f"model {args.model}: loaded from the cache")
    tyre = None
    if args.tire:
        from camber.tyres import tyre as load_tyre

        tyre = load_tyre(args.tire)
    inputs, duration = maneuver_inputs(cm, args.maneuver, args.speed, args.duration)
    x0 = initial_state(cm, args.speed)
    n_steps = max(1, int(round(duration / args.dt)))
    if n_steps > 10**7:
        raise CamberError(f"--duration {duration:g} / --dt {args.dt:g}: {n_steps:,} samples of example inputs "
                          "(maneuver_inputs.csv) is too many; at most 10,000,000")
    t = np.linspace(0.0, duration, n_steps + 1)
    U = np.vstack([np.asarray(inputs[n](t), float) if n in inputs else np.zeros(t.size) for n in cm.input_names])
    _progress(f"generating C for {args.model}" + (f" with tyre {args.tire}" if args.tire else ""))
    with output_directory(out, names, args.force) as work:
        files = export_c(cm, work, steps=args.steps, bake_parameters=args.bake_parameters, tyre=tyre,
                         inputs=U, t=t, x0=x0, force=True)
    for f in files:
        print(f"wrote {out / Path(f).name}")
    print(f"build: make -C {args.out}; run: (cd {args.out} && ./{cm.name}_sim maneuver_inputs.csv)")
    return 0


def _export_fmu(args, out: Path) -> int:
    """``camber export MODEL --fmu``: an FMI 3.0 model-exchange FMU, states starting at the
    manoeuvre's initial state at ``--speed``."""
    from camber.codegen.fmu import export_fmu
    from camber.maneuvers import initial_state
    from camber.models import MODELS, compiled

    if args.bake_parameters:
        raise CamberError("--bake-parameters: an FMU keeps its parameters tunable (start values = the parameter set); "
                          "drop the option")
    kwargs = _model_kwargs(args)
    if not MODELS[canonical_name(args.model, MODELS)].takes_tyres and args.tire:
        raise CamberError(f"--tire: model {args.model} has no tyres; an FMU holds the model alone")
    cm, hit = compiled(args.model, args.params, **kwargs,
                       progress=lambda: _progress(f"model {args.model}: deriving and compiling (cached for the next run)"))
    if hit:
        _progress(f"model {args.model}: loaded from the cache")
    _progress(f"generating and compiling the FMU of {args.model}")
    path = export_fmu(cm, out, force=args.force, x0=initial_state(cm, args.speed))
    print(f"wrote {path}")
    print(f"check: python -c \"import fmpy; fmpy.dump('{path}')\" (fmpy: pip install fmpy)")
    return 0


def _mm_range(values, option: str) -> tuple[float, float] | None:
    """``['-50', '80']`` (mm) -> ``(-0.05, 0.08)`` (m), with a one-line error for a bad range."""
    if values is None:
        return None
    try:
        lo, hi = (float(v) for v in values)
    except ValueError:
        raise CamberError(f"{option} {' '.join(values)}: expected two numbers MIN MAX in mm, e.g. {option} -60 60") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo >= hi:
        raise CamberError(f"{option} {lo:g} {hi:g}: the range must be increasing (MIN < MAX, mm)")
    return lo / 1e3, hi / 1e3


def _kin_display(unit: str) -> tuple[str, float]:
    from camber.kinematics import _DISPLAY
    return _DISPLAY[unit]


def cmd_kinematics(args) -> int:
    from camber.kinematics import (ANALYSES, KinematicSuspension, bundled_geometry, hardpoint_sensitivity,
                                   load_geometry, opposite_travel, parallel_travel, steer_sweep, suspension_derivatives,
                                   write_derivative_table)
    from camber.kinematics_plots import (derivative_table_text, figure_files, plot_curves, plot_derivative_table,
                                         summary_table)
    from camber.symbolic.errors import one_of
    from camber.symbolic.kinematics.derivatives import SuspensionDerivatives

    # validate everything before any work
    analysis = args.analysis
    if analysis not in ANALYSES:
        raise one_of("analysis", analysis, ANALYSES, sort=False)
    travel, rack = _mm_range(args.travel, "--travel"), _mm_range(args.rack, "--rack")
    if travel is not None and analysis not in ("parallel-travel", "opposite-travel"):
        raise CamberError(f"--travel applies to --analysis parallel-travel and opposite-travel, not {analysis}")
    if rack is not None and analysis != "steer":
        raise CamberError(f"--rack applies to --analysis steer, not {analysis}")
    if args.points is not None and analysis in ("derivatives", "sensitivity"):
        raise CamberError(f"--points applies to the sweeps (parallel-travel, opposite-travel, steer), not {analysis}")
    for opt in ("bounce", "roll", "pitch"):
        if getattr(args, opt) is not None and analysis != "derivatives":
            raise CamberError(f"--{opt} applies to --analysis derivatives, not {analysis}")
        if getattr(args, opt) is not None and not math.isfinite(getattr(args, opt)):
            raise CamberError(f"--{opt} must be a finite number")
    if args.at is not None and (analysis != "sensitivity" or not math.isfinite(args.at)):
        raise CamberError(f"--at applies to --analysis sensitivity (a finite wheel travel in mm), not {analysis}")
    if args.points is not None and args.points < 3:
        raise CamberError(f"--points {args.points}: at least 3 points are needed")
    if args.axle is not None and args.axle not in ("front", "rear"):
        raise one_of("axle", args.axle, ("front", "rear"), sort=False)
    geometry = load_geometry(bundled_geometry(args.geometry))
    label = geometry.label
    if args.axle is not None and args.axle not in geometry.axles:
        raise CamberError(f"{label}: no [{args.axle}] axle in the file (it has: {', '.join(geometry.axles)})")
    axles = [args.axle] if args.axle else list(geometry.axles)
    if analysis == "steer":
        steered = [a for a in axles if geometry.axle(a).left.steered]
        if not steered:
            which = f"the {args.axle} axle is not steered" if args.axle else "no axle is steered"
            raise CamberError(f"{label}: {which}; the steer analysis needs steered = true in "
                              f"[{args.axle or 'front'}] (and a tie rod or toe link)")
        axles = steered
    if analysis == "derivatives":
        geometry.require_cg("the suspension derivatives (the body modes turn about it)")
        names = ["suspension_derivatives.csv", "suspension_derivatives_sae_in.csv", "suspension_derivatives.png"]
    elif analysis == "sensitivity":
        names = [f"sensitivity_{a}.csv" for a in axles]
    else:
        names = [n for a in axles for n in [f"{analysis}_{a}.csv"] + figure_files(analysis, a)]
    out = Path(args.out)
    _outputs_free(out, names, args.force)

    suspension = KinematicSuspension(geometry)
    for a in axles:
        wheels = [c.label for c in geometry.axle(a).corners]
        _progress(f"{label}: compiling the kinematics of {', '.join(wheels)} ({a} axle)")
        suspension.axle_corners(a)
    t0 = time.perf_counter()
    if analysis == "sensitivity":
        at = (args.at or 0.0) * 1e-3
        results = [hardpoint_sensitivity(suspension, a, travel=at) for a in axles]
        with output_directory(out, names, args.force) as work:
            written = [r.to_csv(work / f"sensitivity_{a}.csv", force=True) for r, a in zip(results, axles)]
        written = [out / Path(w).name for w in written]
        for r in results:
            print(f"hardpoint sensitivity of {r.corner} at travel {at * 1e3:+g} mm ({r.source}); largest effects, "
                  f"per mm of hardpoint motion:")
            for q in r.values:
                unit, k = _kin_display(r.units[q])
                top = ", ".join(f"{c} {v * k * 1e-3:+.4g}" for c, v in r.largest(q, 3))
                print(f"  {q:20s} [{unit or '-'}/mm]  {top}")
        print(f"wrote {', '.join(str(p) for p in written)}")
        return 0
    if analysis == "derivatives":
        op = {"bounce": (args.bounce or 0.0) * 1e-3, "roll": math.radians(args.roll or 0.0),
              "pitch": math.radians(args.pitch or 0.0)}
        table = suspension_derivatives(suspension, **op)
        if args.axle:
            keep = {c.label for c in geometry.axle(args.axle).corners}
            mine = keep | {args.axle}
            table = SuspensionDerivatives({w: e for w, e in table.values.items() if w in keep}, source=table.source,
                                          operating_point=table.operating_point, track=table.track,
                                          wheelbase=table.wheelbase,
                                          contact={w: c for w, c in table.contact.items() if w in keep},
                                          design={k: v for k, v in table.design.items() if k in mine},
                                          design_values={k: v for k, v in table.design_values.items() if k in mine})
        _progress(f"derivatives of {', '.join(table.wheels)} in {time.perf_counter() - t0:.2f} s")
        with output_directory(out, names, args.force) as work:
            written = [write_derivative_table(table, work / names[0], force=True),
                       write_derivative_table(table, work / names[1], force=True, axes="SAE", length_unit="in"),
                       plot_derivative_table(table, work / names[2], force=True)]
        written = [out / Path(w).name for w in written]
        print(derivative_table_text(table))
        print(f"wrote {', '.join(str(p) for p in written)} (SAE axes, inches: {names[1]})")
        return 0

    n = {} if args.points is None else {"n": args.points}
    run = {"parallel-travel": lambda a: parallel_travel(suspension, a, travel, **n),
           "opposite-travel": lambda a: opposite_travel(suspension, a, travel, **n),
           "steer": lambda a: steer_sweep(suspension, a, rack, **n)}[analysis]
    results = []
    for a in axles:                                   # every sweep first: a failure writes nothing
        _progress(f"{analysis}, {a} axle: solving the closure along the sweep")
        results.append(run(a))
    with output_directory(out, names, args.force) as work:
        written = []
        for curves in results:
            written.append(curves.to_csv(work / f"{analysis}_{curves.axle}.csv", force=True))
            written += plot_curves(curves, work, force=True, geometry=geometry)
    written = [out / Path(w).name for w in written]
    for curves in results:
        print(summary_table(curves))
    print(f"wrote {len(written)} files in {out}: {', '.join(p.name for p in written)}")
    return 0


def cmd_sweep(args) -> int:
    from camber.studies import run_study

    if args.workers is not None:
        _positive("--workers", args.workers, integer=True)
    result = run_study(args.study, args.out, scheduler=args.scheduler, workers=args.workers, quiet=args.quiet,
                       force=args.force)
    print(f"wrote {Path(args.out) / 'summary.csv'} ({len(result)} cases, {len(result.errors)} failed)")
    return 0


def cmd_demo(args) -> int:
    from camber.demo import run_demo

    run_demo(Path(args.out), force=args.force, progress=_progress)
    return 0


def build_parser() -> argparse.ArgumentParser:
    from camber.maneuvers import maneuver_names
    from camber.problems import problem_names

    p = _Parser(prog="camber", description="Ground-vehicle dynamics: derive, compile, simulate.")
    p.add_argument("--version", action="version", version=f"camber {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    s = sub.add_parser("models", help="list the bundled models and their degrees of freedom")
    s.set_defaults(func=cmd_models)

    s = sub.add_parser("derive", help="derive a model's equations and print them")
    s.add_argument("model")
    s.add_argument("--method", help="lagrange or newton-euler (default: the model's own)")
    s.add_argument("--params", help="parameter set (TOML) replacing the bundled one")
    _add_model_arguments(s)
    s.add_argument("--latex", help="also write the equations as LaTeX to this file")
    s.add_argument("--force", action="store_true", help="overwrite existing output")
    s.set_defaults(func=cmd_derive)

    s = sub.add_parser("simulate", help="simulate a manoeuvre; write CSV, PNG and a summary")
    s.add_argument("model")
    s.add_argument("--maneuver", required=True, help="one of: " + ", ".join(maneuver_names()) + " (camber maneuvers)")
    s.add_argument("--maneuver-option", action="append", default=[], metavar="NAME=VALUE",
                   help="set one option of the manoeuvre (SI), e.g. --maneuver-option radius=100; repeatable")
    s.add_argument("--speed", type=float, help="forward speed [m/s] (default: the manoeuvre's, e.g. 10 for road inputs)")
    s.add_argument("--duration", type=float, help="simulated time [s] (default: the manoeuvre's)")
    s.add_argument("--dt", type=float, help="output sample and integration step [s] (default: the manoeuvre's, 0.001)")
    s.add_argument("--params", help="parameter set (TOML) replacing the bundled one")
    s.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override one parameter (SI value), e.g. --set k_s=30000; repeatable")
    s.add_argument("--method", help="equation formulation: lagrange or newton-euler (default: the model's own)")
    _add_model_arguments(s)
    s.add_argument("--integrator", help="rk4 (default), semi-implicit, euler or cvodes")
    s.add_argument("--output-every", type=int, metavar="N",
                   help="keep every N-th step in the output (decimation for long runs; default 1)")
    s.add_argument("--out", required=True, help="output directory")
    s.add_argument("--force", action="store_true", help="overwrite existing output")
    s.set_defaults(func=cmd_simulate)

    s = sub.add_parser("stability", help="modes at static equilibrium and the largest stable step per integrator")
    s.add_argument("model")
    s.add_argument("--params", help="parameter set (TOML) replacing the bundled one")
    s.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override one parameter (SI value); repeatable")
    s.add_argument("--method", help="equation formulation: lagrange or newton-euler (default: the model's own)")
    _add_model_arguments(s)
    s.add_argument("--speed", type=float, default=20.0,
                   help="forward speed [m/s] of the straight-running operating point of a moving vehicle (default 20)")
    s.set_defaults(func=cmd_stability)

    s = sub.add_parser("maneuvers", help="list the manoeuvres and the input roles each needs")
    s.set_defaults(func=cmd_maneuvers)

    s = sub.add_parser("problems", help="list the optimal-control problems, the roles each needs and its options")
    s.set_defaults(func=cmd_problems)

    s = sub.add_parser("optimize", help="solve an optimal-control problem on a model; write trajectory, replay, metrics, plots")
    s.add_argument("problem", help="one of: " + ", ".join(problem_names()) + " (camber problems)")
    s.add_argument("--model", required=True, help="the model the problem is posed on (camber models)")
    s.add_argument("--problem-option", action="append", default=[], metavar="NAME=VALUE",
                   help="set one option of the problem (SI), e.g. --problem-option standard=iso3888-2; repeatable")
    s.add_argument("--speed", type=float, help="the problem's speed [m/s] (default: the problem's own)")
    _add_parameter_arguments(s)
    s.set_defaults(func=cmd_optimize)

    from camber.identification import identification_names

    s = sub.add_parser("identify", help="identify parameters from measurements; write estimates, metrics, plots")
    s.add_argument("problem", help="one of: " + ", ".join(identification_names()))
    s.add_argument("--data", action="append", default=[], metavar="FILE.csv",
                   help="measured data (a run or a sweep per file); repeatable (suspension-inertial: rig loads, "
                        "the first file identifies and the others validate; none: camber's virtual rig)")
    s.add_argument("--model", help="the model whose parameters are identified (vehicle-handling)")
    s.add_argument("--problem-option", action="append", default=[], metavar="NAME=VALUE",
                   help="set one option, e.g. --problem-option estimate=C_f,C_r; repeatable")
    _add_parameter_arguments(s)
    s.set_defaults(func=cmd_identify)

    tire = sub.add_parser("tire", help="tyre models: evaluate a .tir file on a grid, or plot it")
    tsub = tire.add_subparsers(dest="tire_command", metavar="SUBCOMMAND", parser_class=_Parser)
    for name, helptext in (("eval", "evaluate on the points of a CSV grid"), ("plot", "standard tyre plots (PNG)")):
        t = tsub.add_parser(name, help=helptext)
        t.add_argument("file", help=".tir file (bundled ones by name) or a classic model name")
        if name == "eval":
            t.add_argument("--input", required=True,
                           help="CSV grid: Fz, kappa, alpha, [gamma, vx, p] (SI, or unit suffixes e.g. alpha_deg)")
            t.add_argument("--output", required=True, help="CSV to write: the inputs and Fx, Fy, Mx, My, Mz")
            t.add_argument("--turn-slip", action="store_true",
                           help="MF 6.1/6.2 steady-state turn slip; the grid's phit column [1/m] is used")
        else:
            t.add_argument("--out", required=True, help="output directory")
        t.add_argument("--pure", action="store_true", help="pure slip instead of combined")
        t.add_argument("--limits", action="store_true", help="clip inputs to the file's ranges")
        t.add_argument("--mount", choices=("left", "right"), help="side the tyre is mounted on (mirrors if needed)")
        t.add_argument("--strict", action="store_true",
                       help="a coefficient of the file's version that the model uses but the file lacks is an error")
        t.add_argument("--force", action="store_true", help="overwrite existing output")
        t.set_defaults(func=cmd_tire_eval if name == "eval" else cmd_tire_plot)
    tire.set_defaults(func=lambda a: (tire.print_help(), 0)[1])

    s = sub.add_parser("export", help="write self-contained C code (model, integrators, example, Makefile), or an FMU")
    s.add_argument("model", help="a model name, or a .tir file to export the tyre function alone")
    s.add_argument("--out", required=True, help="output directory")
    _add_model_arguments(s, tire_help="the model's tyre of every axle (a .tir file or classic name; models with "
                         "tyres), also exported as a tyre function; for a model without tyres, the .tir whose "
                         "tyre function is exported alongside")
    s.add_argument("--bake-parameters", action="store_true", help="fold the parameter values in as constants")
    s.add_argument("--params", help="parameter set (TOML) replacing the bundled one")
    s.add_argument("--maneuver", default="bump", help="inputs sampled for the example main.c (default bump)")
    s.add_argument("--speed", type=float, default=10.0, help="speed of the example manoeuvre [m/s]")
    s.add_argument("--duration", type=float, help="duration of the example manoeuvre [s]")
    s.add_argument("--dt", type=float, default=1e-3, help="sample step of the example inputs [s]")
    s.add_argument("--steps", type=int, default=1000, help="steps of the exported N-step simulation")
    s.add_argument("--fmu", action="store_true", help="write an FMI 3.0 model-exchange FMU (DIR/MODEL.fmu) instead "
                   "of C; states start at the initial state at --speed")
    s.add_argument("--force", action="store_true", help="overwrite existing output")
    s.set_defaults(func=cmd_export)

    from camber.fitting import MODELS as FIT_MODELS
    from camber.ocp.fitting import MODES

    s = sub.add_parser("fit", help="fit tyre coefficients to measured data; write .tir (or .toml) and a report")
    s.add_argument("data", help="CSV (Fz, kappa, alpha, [gamma, vx, p] and measured Fx, Fy, Mz, Mx, My; unit suffixes "
                   "allowed), TYDEX .tdx, or FSAE TTC .dat/.mat (SAE signs converted)")
    s.add_argument("--model", required=True, help="one of: " + ", ".join(FIT_MODELS))
    s.add_argument("--mode", default="all", help="Magic Formula stages: " + ", ".join(MODES) + " (default all)")
    s.add_argument("--start", help="start .tir (default: bundled pacejka_book_defaults.tir; then give --fnomin etc.)")
    s.add_argument("--out", required=True, help="fitted set to write (.tir for MF, .toml for classic models)")
    s.add_argument("--report", help="directory for figures and report.md")
    s.add_argument("--fnomin", type=float, help="nominal load FNOMIN [N] (fixed, not fitted)")
    s.add_argument("--r0", type=float, help="unloaded radius UNLOADED_RADIUS [m] (fixed)")
    s.add_argument("--longvl", type=float, help="reference speed LONGVL [m/s] (fixed)")
    s.add_argument("--nompres", type=float, help="nominal pressure NOMPRES [Pa] (fixed)")
    s.add_argument("--solver", default="lm", choices=("lm", "ipopt"), help="Levenberg-Marquardt (default) or IPOPT")
    s.add_argument("--loss", default="linear", choices=("linear", "huber"), help="least squares or Huber (robust)")
    s.add_argument("--quiet", action="store_true", help="no progress lines (per stage, per iteration) on stderr")
    s.add_argument("--force", action="store_true", help="overwrite existing output")
    s.set_defaults(func=cmd_fit)

    s = sub.add_parser("kinematics", help="suspension kinematics of a geometry file: sweeps or derivatives; CSV, PNG")
    s.add_argument("geometry", help="geometry TOML file, or the name of a bundled one")
    s.add_argument("--analysis", required=True,
                   help="parallel-travel, opposite-travel, steer, derivatives (Maalej's suspension derivatives) "
                        "or sensitivity (of camber gain, bump steer, ... to every hardpoint)")
    s.add_argument("--out", required=True, help="output directory")
    s.add_argument("--axle", help="front or rear (default: every axle in the file; steer: every steered axle)")
    s.add_argument("--travel", nargs=2, metavar=("MIN", "MAX"),
                   help="wheel travel range [mm], bump positive (default -80 80; opposite travel -60 60)")
    s.add_argument("--rack", nargs=2, metavar=("MIN", "MAX"), help="rack travel range [mm], to the left positive "
                   "(default -60 60)")
    s.add_argument("--points", type=int, help="points along the sweep (default 41)")
    s.add_argument("--bounce", type=float, help="derivatives: body heave from design [mm], up positive (default 0)")
    s.add_argument("--roll", type=float, help="derivatives: body roll [deg], left side up positive (default 0)")
    s.add_argument("--pitch", type=float, help="derivatives: body pitch [deg], nose down positive (default 0)")
    s.add_argument("--at", type=float, metavar="MM",
                   help="sensitivity: wheel travel [mm] at which to differentiate (default 0, design)")
    s.add_argument("--force", action="store_true", help="overwrite existing output")
    s.set_defaults(func=cmd_kinematics)

    s = sub.add_parser("sweep", help="a batch or Dask parameter study from a study file; summary table and plots")
    s.add_argument("study", help="study file (TOML: model, manoeuvre, parameter ranges, metrics, sampling), or the "
                   "name of a bundled one (quarter_car_ride)")
    s.add_argument("--out", required=True, help="output directory (rerun into it to resume an interrupted study)")
    s.add_argument("--scheduler", help="Dask scheduler address, e.g. tcp://host:8786 (default $CAMBER_DASK_SCHEDULER, "
                   "else the file's [run] backend)")
    s.add_argument("--workers", type=int, help="workers of the local Dask cluster (overrides the file's [run] workers)")
    s.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    s.add_argument("--force", action="store_true", help="replace a finished study's outputs")
    s.set_defaults(func=cmd_sweep)

    s = sub.add_parser("demo", help="the main job on bundled defaults; writes DIR/report.md")
    s.add_argument("--out", default="camber-demo", help="output directory (default camber-demo/)")
    s.add_argument("--force", action="store_true", help="overwrite existing output")
    s.set_defaults(func=cmd_demo)
    for command in sub.choices.values():               # --quiet on every command
        if "--quiet" not in command._option_string_actions:
            command.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    return p


class _Parser(argparse.ArgumentParser):
    """argparse with camber's one-line errors (``camber: error: ...``, status 2)."""

    def error(self, message):  # noqa: D401 - argparse's interface
        print(f"camber: error: {self.prog.split(' ', 1)[-1] + ': ' if ' ' in self.prog else ''}{message} "
              f"(see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def _option_names(parser: argparse.ArgumentParser) -> dict:
    """dest -> how the user typed it (``'--dt'``, ``'MODEL'``), over every sub-parser."""
    names = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sp in action.choices.values():
                names.update(_option_names(sp))
        elif action.option_strings:
            names.setdefault(action.dest, max(action.option_strings, key=len))
    return names


def _check_numbers(args, names: dict) -> None:
    """Every numeric option must be finite (``--dt nan``, ``--speed inf`` are refused by name)."""
    for dest, value in vars(args).items():
        values = value if isinstance(value, list) else [value]
        for v in values:
            if isinstance(v, float) and not math.isfinite(v):
                raise CamberError(f"{names.get(dest, dest)} {v}: must be a finite number")


def _canonical_names(args) -> None:
    """Accept hyphens for underscores and the reverse in every typed name."""
    from camber.maneuvers import REGISTRY

    if getattr(args, "maneuver", None) is not None:
        args.maneuver = canonical_name(args.maneuver, REGISTRY)
    if getattr(args, "integrator", None) is not None:
        from camber.codegen.integrators import METHODS

        args.integrator = canonical_name(args.integrator, METHODS)
    if getattr(args, "method", None) is not None:
        from camber.symbolic.mechanics import METHODS as FORMULATIONS

        args.method = canonical_name(args.method, FORMULATIONS)
    if getattr(args, "analysis", None) is not None:
        from camber.kinematics import ANALYSES

        args.analysis = canonical_name(args.analysis, ANALYSES)
    if getattr(args, "problem", None) is not None:
        from camber.problems import PROBLEMS

        args.problem = canonical_name(args.problem, PROBLEMS)
    if getattr(args, "command", None) in ("derive", "simulate", "export", "stability", "optimize") and args.model:
        from camber.models import model_names

        args.model = canonical_name(args.model, model_names())
    if getattr(args, "command", None) == "kinematics" and not Path(args.geometry).exists():
        from camber.kinematics import bundled_geometries

        args.geometry = canonical_name(args.geometry, bundled_geometries())
    if getattr(args, "command", None) == "tire" and getattr(args, "file", None) and not Path(args.file).exists():
        from camber.tyres import bundled_tyre_files, classic_names

        args.file = canonical_name(args.file, classic_names() + bundled_tyre_files())


def _is_interrupt(exc: BaseException) -> bool:
    """Whether ``exc`` is Ctrl-C in disguise: CasADi turns it inside its C++ code into a RuntimeError
    that says so, and a C extension that returns while the signal handler's KeyboardInterrupt is
    pending makes Python raise a SystemError caused by it (any exception whose cause or context
    chain holds a KeyboardInterrupt counts)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        if isinstance(exc, KeyboardInterrupt) or (isinstance(exc, RuntimeError) and "KeyboardInterrupt" in str(exc)):
            return True
        exc = exc.__cause__ or exc.__context__
    return False


def _on_sigint(signum, frame):
    """Ctrl-C: remember it (see :data:`camber.outputs.INTERRUPTED`), then Python's own behaviour."""
    from camber.outputs import INTERRUPTED

    INTERRUPTED.set()
    raise KeyboardInterrupt


def main(argv=None) -> int:
    """Run the command line; returns the exit status (0, 2 on bad input, 130 on Ctrl-C)."""
    import signal
    import threading

    from camber.outputs import INTERRUPTED

    INTERRUPTED.clear()
    previous_handler = None
    if threading.current_thread() is threading.main_thread() and \
            signal.getsignal(signal.SIGINT) is signal.default_int_handler:     # an ignored Ctrl-C stays ignored
        previous_handler = signal.signal(signal.SIGINT, _on_sigint)
    try:
        code = _main(argv)
        if INTERRUPTED.is_set() and code != EXIT_INTERRUPTED:      # the interrupt was swallowed on the way
            print("camber: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        return code
    finally:
        if previous_handler is not None:
            signal.signal(signal.SIGINT, previous_handler)


def _main(argv=None) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return 0
        global _QUIET
        _QUIET = bool(getattr(args, "quiet", False))
        import warnings

        from camber.symbolic.errors import CamberWarning

        def show(message, category, *_args, **_kwargs):
            print(f"[camber] warning: {message}", file=sys.stderr)

        try:
            _check_numbers(args, _option_names(parser))
            _canonical_names(args)
            with warnings.catch_warnings():
                warnings.simplefilter("always", CamberWarning)
                previous, warnings.showwarning = warnings.showwarning, show
                try:
                    return args.func(args)
                finally:
                    warnings.showwarning = previous
        except CamberError as exc:
            print(f"camber: error: {exc}", file=sys.stderr)
            return 2
        except OSError as exc:          # one path for every command: the target named, not a temporary
            print(f"camber: error: {describe_os_error(exc)}", file=sys.stderr)
            return 2
        except Exception as exc:        # noqa: BLE001 - only to recognise Ctrl-C in disguise, else re-raised
            if _is_interrupt(exc):
                raise KeyboardInterrupt from None
            raise
    except KeyboardInterrupt:
        print("camber: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
