"""An optimal-control problem on a compiled vehicle model, written as its mathematics.

    minimize    J = phi(x(t0), x(tf), T) + integral_t0^tf L(x, u, t) dt
    subject to  x' = f(x, u, p)                    (the compiled model's ``rhs``)
                g(x, u, t) in [g_lo, g_hi]         (path constraints, at every grid point)
                r(x(t0), x(tf), T) in [r_lo, r_hi] (boundary constraints)
                (c(t_k+1) - c(t_k)) / h bounded    (rates of controls, per interval)

The problem (:class:`OptimalControl`) knows what is asked, never how it is transcribed: a method
object (:class:`~camber.ocp.synthesis.transcription.MultipleShooting`,
:class:`~camber.ocp.synthesis.transcription.Collocation`) turns it into an NLP, as rockit keeps
``Stage`` apart from its ``SamplingMethod``.

Everything the user writes is a :class:`Signal`: a CasADi SX expression in the model's states x,
all its inputs u, time t, the horizon T, the model parameters p and the problem's own parameters,
with arithmetic, NumPy ufuncs (``np.sqrt(s)``, ``np.hypot(a, b)``) and comparisons.  What a signal
is follows from what it depends on:

* a *path* signal depends on x, u or t: constrained at every grid point;
* ``at_t0(s)`` / ``at_tf(s)`` replace x, u, t by their values at the ends: a *boundary* signal
  (as are ``ocp.T``, parameters and ``integral(s)``), constrained once;
* ``rate(s)`` = (s(t_k+1) - s(t_k)) / h is an *interval* signal, one value per interval.

Controls are inputs of the model made decision variables, **piecewise linear** on the grid (one
value per node); every other input is fixed (0 by default) by :meth:`OptimalControl.fix`.  Units
are SI; the model's axes and signs (ISO 8855, ISO-W) apply to its states, inputs and outputs.
"""

from __future__ import annotations

import numbers
import time
from typing import Any, Mapping

import casadi as ca
import numpy as np

from camber.codegen.compiled import CompiledModel
from camber.symbolic.errors import CamberError, one_of

from .signals import Constraint, FreeTime, Signal, _as_sx, _Item, _num, _Space

#: how the NLP's derivatives are made (OptimalControl.solver)
DERIVATIVES = ("casadi", "structured", "native")

__all__ = ["OptimalControl", "FreeTime", "Signal", "Constraint"]


class OptimalControl:
    """An optimal-control problem on a compiled model (see the module docstring).

    Parameters
    ----------
    cm : CompiledModel
        The model; its ``rhs(x, u, p)`` is the dynamics.  A native model is used through its
        CasADi VM twin (``cm.vm``), whose SX graph the NLP is built from.
    T : float or FreeTime
        Horizon [s]: fixed, or free with a guess.
    params : dict or array_like, optional
        Model parameter overrides ``{name: SI value}`` or a full vector.
    fold_parameters : bool
        True: the model parameters are folded into the NLP as numbers, so CasADi simplifies them
        away (a cheaper Hessian: the lane-change benchmark's solve ~1.4x faster); :meth:`set_value`
        then refuses a model parameter.  False (default): they are NLP parameters, changed with
        ``set_value(name, value)`` without rebuilding.  Fold when they stay fixed between solves.  Problem parameters (:meth:`parameter`) and fixed inputs are NLP
        parameters either way.
    t0 : float
        Start time [s] of the horizon (time-varying signals see t = t0 ... t0 + T).

    Examples
    --------
    >>> ocp = OptimalControl(cm, T=FreeTime(4.0))
    >>> delta = ocp.control(role="steer_angle", axle="front")
    >>> ocp.subject_to(ocp.bounded(-0.1, delta, 0.1), label="steer limit")
    >>> ocp.subject_to(ocp.at_tf(ocp.state(role="position_y")) == 3.5)
    >>> ocp.minimize(ocp.T)
    >>> sol = ocp.solve()
    """

    def __init__(self, cm: CompiledModel, T: float | FreeTime = 1.0, params=None, t0: float = 0.0,
                 fold_parameters: bool = False):
        if not isinstance(cm, CompiledModel) and not all(hasattr(cm, a) for a in ("rhs", "state_names", "input_names")):
            raise CamberError(f"OptimalControl: expected a CompiledModel, got a {type(cm).__name__}")
        self.cm = cm
        self.model = cm.vm if getattr(cm, "vm", None) is not None else cm   # the SX twin of a native model
        if not self.model.rhs.is_a("SXFunction"):
            raise CamberError(f"model '{cm.name}': its rhs is not an SX Function; optimal control needs the "
                              "CasADi graph (compile it without native code)")
        self.space = _Space(self.model)
        if isinstance(T, FreeTime):
            self.free_time, self.T_guess = True, float(T.guess)
        else:
            if not (isinstance(T, numbers.Real) and np.isfinite(T) and T > 0):
                raise CamberError(f"T: the horizon must be a positive number of seconds or FreeTime(guess), got {T!r}")
            self.free_time, self.T_guess = False, float(T)
        self.t0 = float(t0)
        self.p_value = cm.parameter_vector(params)
        self.fold_parameters = bool(fold_parameters)
        self.controls: list[str] = []            # input names made decision variables, in order
        self.fixed: dict[str, Any] = {}          # input name -> constant or array on the grid
        self.state_scale: dict[str, float] = {}
        self.control_scale: dict[str, float] = {}
        self.items: list[_Item] = []
        self.objective: Signal | None = None
        self.q_values: list[np.ndarray] = []
        self.q_names: list[str] = []
        self.guesses: list[tuple] = []           # ('signal', name, kind, values) or ('from', source)
        self.transcription = None
        self.solver_name, self.solver_options, self.expand = "ipopt", {}, False
        self.derivatives, self.threads = "structured", None
        self._built = None                       # (key, transcript) of the last build

    # --- declarations -------------------------------------------------------------------------------
    def _changed(self) -> None:
        self._built = None

    def state(self, name: str | None = None, *, role: str | None = None, wheel: str | None = None,
              axle: str | None = None, component: str | None = None, scale: float | None = None) -> Signal:
        """A state as a signal, by name or by role (``wheel``/``axle``/``component`` as
        :meth:`CompiledModel.find`).

        Parameters
        ----------
        scale : float, optional
            Typical magnitude in the state's SI unit: the NLP's variable is the state divided by it.
        """
        name = self._name("state", name, role, wheel, axle, component, self.model.state_names)
        if scale is not None:
            self.state_scale[name] = _positive(scale, f"state '{name}': scale")
            self._changed()
        i = self.model.state_names.index(name)
        return Signal(self.space, self.space.x[i], name)

    def control(self, name: str | None = None, *, role: str | None = None, wheel: str | None = None,
                axle: str | None = None, component: str | None = None, scale: float | None = None) -> Signal:
        """Make an input of the model a decision variable, piecewise linear on the grid (its values
        at the N+1 nodes, linear in between, as ``simulate`` interpolates array inputs).

        Parameters
        ----------
        name : str, optional
            The input's name; or give its ``role`` (and ``wheel``/``axle``/``component``).
        scale : float, optional
            Typical magnitude [SI unit of the input]; the NLP's variable is the input divided by it.
        """
        name = self._name("input", name, role, wheel, axle, component, self.model.input_names)
        if name in self.fixed:
            raise CamberError(f"input '{name}' is fixed (ocp.fix); it cannot also be a control")
        if name not in self.controls:
            self.controls.append(name)
            self._changed()
        if scale is not None:
            self.control_scale[name] = _positive(scale, f"control '{name}': scale")
            self._changed()
        return Signal(self.space, self.space.u[self.model.input_names.index(name)], name)

    def fix(self, name: str, value=0.0) -> None:
        """Fix an input that is not a control: a constant [SI] or an array of N+1 values on the
        control grid (linear in between).  Inputs neither fixed nor controls are 0.
        Values are NLP parameters: changing them does not rebuild the NLP."""
        if isinstance(name, Signal):
            name = name.name
        if name not in self.model.input_names:
            raise one_of("input", name, self.model.input_names, context=f"model '{self.cm.name}'", sort=False)
        if name in self.controls:
            raise CamberError(f"input '{name}' is a control; it cannot also be fixed")
        arr = np.asarray(value, float)
        if not np.all(np.isfinite(arr)) or arr.ndim > 1:
            raise CamberError(f"fix '{name}': expected a finite constant or a 1-D array on the grid")
        self.fixed[name] = float(arr) if arr.ndim == 0 else arr.copy()

    def input(self, name: str | None = None, *, role: str | None = None, wheel: str | None = None,
              axle: str | None = None, component: str | None = None) -> Signal:
        """An input (control or fixed) as a signal, by name or role."""
        name = self._name("input", name, role, wheel, axle, component, self.model.input_names)
        return Signal(self.space, self.space.u[self.model.input_names.index(name)], name)

    def output(self, name: str | None = None, *, role: str | None = None, wheel: str | None = None,
               axle: str | None = None, component: str | None = None) -> Signal:
        """A model output (``cm.outputs``) as a signal of x, u and p, by name or role."""
        name = self._name("output", name, role, wheel, axle, component, self.model.output_names)
        y = self.model.outputs(self.space.x, self.space.u, self.space.p)
        return Signal(self.space, y[self.model.output_names.index(name)], name)

    def parameter(self, name: str, value) -> Signal:
        """A problem parameter (an NLP parameter: set it again with :meth:`set_value` without
        rebuilding), e.g. the initial state of a receding-horizon controller."""
        arr = np.atleast_1d(np.asarray(value, float)).ravel()
        if name in self.q_names:
            raise CamberError(f"parameter '{name}' is already defined")
        sym = ca.SX.sym(name, arr.size)
        self.space.q.append(sym)
        self.q_names.append(name)
        self.q_values.append(arr)
        self._changed()
        return Signal(self.space, sym, name)

    def set_value(self, parameter: Signal | str, value) -> None:
        """New value of a :meth:`parameter` (or of a fixed input, or of a model parameter when
        they are not folded, by name) for the next solve."""
        key = parameter.name if isinstance(parameter, Signal) else parameter
        if key in self.q_names:
            i = self.q_names.index(key)
            arr = np.atleast_1d(np.asarray(value, float)).ravel()
            if arr.size != self.q_values[i].size:
                raise CamberError(f"parameter '{key}': expected {self.q_values[i].size} values, got {arr.size}")
            self.q_values[i] = arr
        elif key in self.fixed:
            self.fix(key, value)
        elif key in self.model.parameter_names:
            if self.fold_parameters:
                raise CamberError(f"model parameter '{key}' is folded into the NLP as a constant; pose the problem "
                                  "with OptimalControl(..., fold_parameters=False) to change it between solves")
            arr = np.atleast_1d(np.asarray(value, float)).ravel()
            if arr.size != 1 or not np.isfinite(arr[0]):
                raise CamberError(f"model parameter '{key}': expected one finite value, got {value!r}")
            self.p_value = np.array(self.p_value, float)
            self.p_value[self.model.parameter_names.index(key)] = arr[0]
        else:
            raise one_of("parameter", key, self.q_names + list(self.fixed) + list(self.model.parameter_names),
                         sort=False)

    def signal(self, expr: ca.SX, name: str = "") -> Signal:
        """Wrap an SX expression of this problem's symbols (``ocp.x.expr``, ...) as a signal."""
        return Signal(self.space, _as_sx(expr), name)

    @property
    def x(self) -> Signal:
        """The full state vector (``cm.state_names`` order)."""
        return Signal(self.space, self.space.x, "x")

    @property
    def u(self) -> Signal:
        """The full input vector (``cm.input_names`` order): controls and fixed inputs."""
        return Signal(self.space, self.space.u, "u")

    @property
    def t(self) -> Signal:
        """Time [s]."""
        return Signal(self.space, self.space.t, "t")

    @property
    def T(self) -> Signal:
        """The horizon [s] (a decision variable with FreeTime)."""
        return Signal(self.space, self.space.T, "T")

    def model_parameter(self, name: str) -> Signal:
        """A model parameter as a (constant) signal."""
        if name not in self.model.parameter_names:
            raise one_of("parameter", name, self.model.parameter_names, context=f"model '{self.cm.name}'", sort=False)
        return Signal(self.space, self.space.p[self.model.parameter_names.index(name)], name)

    # --- operators on signals ------------------------------------------------------------------------
    def _signal(self, s, what: str) -> Signal:
        if isinstance(s, Signal):
            if s.space is not self.space:
                raise CamberError(f"{what}: signal '{s.name}' belongs to another optimal-control problem")
            return s
        return Signal(self.space, _as_sx(s, what))

    def at_t0(self, s) -> Signal:
        """The value of a signal at the start t0 (a boundary signal)."""
        s = self._signal(s, "at_t0")
        return self._at(s, self.space.x0, self.space.u0, self.t0, "t0")

    def at_tf(self, s) -> Signal:
        """The value of a signal at the end t0 + T (a boundary signal)."""
        s = self._signal(s, "at_tf")
        return self._at(s, self.space.xf, self.space.uf, self.t0 + self.space.T, "tf")

    def _at(self, s: Signal, x, u, t, where: str) -> Signal:
        if s.kind == "interval":
            raise CamberError(f"at_{where}: signal '{s.name}' is a rate (one value per interval), not a value at a time")
        S = self.space
        e = ca.substitute(s.expr, ca.vertcat(S.x, S.u, S.t), ca.vertcat(x, u, t))
        return Signal(S, e, f"{s.name}({where})")

    def integral(self, s) -> Signal:
        """integral_t0^tf s dt: trapezoid on the grid (shooting) or the collocation quadrature."""
        s = self._signal(s, "integral")
        if s.expr.numel() != 1:
            raise CamberError(f"integral: signal '{s.name}' must be a scalar (it has {s.expr.numel()} entries)")
        if s.kind == "interval":
            raise CamberError(f"integral: signal '{s.name}' is a rate (one value per interval); integrate a value")
        if ca.depends_on(s.expr, self.space.I) if self.space.integrals else False:
            raise CamberError(f"integral: signal '{s.name}' contains an integral")
        sym = ca.SX.sym(f"integral({s.name})")
        self.space.integrals.append(sym)
        self.space.integrands.append(s.expr)
        self._changed()
        return Signal(self.space, sym, f"integral({s.name})")

    def rate(self, s) -> Signal:
        """(s(t_k+1) - s(t_k)) / h on every interval: for a control, its slope (controls are
        piecewise linear), so ``ocp.rate(delta) <= 0.5`` bounds the steer rate [unit/s]."""
        s = self._signal(s, "rate")
        if s.kind != "path":
            raise CamberError(f"rate: signal '{s.name}' does not vary along the horizon")
        S = self.space
        en = ca.substitute(s.expr, ca.vertcat(S.x, S.u, S.t), ca.vertcat(S.xn, S.un, S.tn))
        return Signal(S, (en - s.expr) / (S.tn - S.t), f"rate({s.name})")

    def bounded(self, lo, s, hi) -> Constraint:
        """``lo <= s <= hi`` as one constraint (a chained comparison cannot be one in Python)."""
        s = self._signal(s, "bounded")
        return Constraint(s, np.asarray(lo, float), np.asarray(hi, float), f"{_num(lo)} <= {s.name} <= {_num(hi)}")

    # --- what is asked -------------------------------------------------------------------------------
    def subject_to(self, constraint: Constraint, label: str | None = None) -> None:
        """Add a constraint: a path constraint at every grid point when it depends on x, u or t,
        once per interval for a rate, once for a boundary constraint (at_t0/at_tf, T, integrals).

        Parameters
        ----------
        label : str, optional
            Its name in failure reports (default: the constraint as written).
        """
        if isinstance(constraint, (bool, np.bool_)):
            raise CamberError("subject_to: got a bool, not a constraint (compare a signal, e.g. ocp.T >= 1)")
        if not isinstance(constraint, Constraint):
            raise CamberError(f"subject_to: expected a constraint (a comparison of signals), got a "
                              f"{type(constraint).__name__}")
        if constraint.signal.space is not self.space:
            raise CamberError(f"subject_to: constraint '{constraint.text}' belongs to another optimal-control problem")
        if np.any(constraint.lo > constraint.hi):
            raise CamberError(f"subject_to: constraint '{label or constraint.text}' has a lower bound above its upper bound")
        self.items.append(_Item(constraint, label or constraint.text, constraint.signal.kind))
        self._changed()

    def minimize(self, objective) -> None:
        """Set the objective: a scalar boundary signal (``ocp.T``, ``ocp.at_tf(...)``,
        ``ocp.integral(...)`` and sums or products of those)."""
        s = self._signal(objective, "minimize")
        if s.expr.numel() != 1:
            raise CamberError(f"minimize: the objective must be a scalar ('{s.name}' has {s.expr.numel()} entries)")
        if s.kind != "point":
            raise CamberError(f"minimize: '{s.name}' varies along the horizon; minimise ocp.integral(...) or "
                              "ocp.at_tf(...) of it")
        self.objective = s
        self._changed()

    def method(self, transcription) -> None:
        """How to transcribe: ``MultipleShooting(N, substeps)`` or ``Collocation(N, degree, scheme)``."""
        from .transcription import Transcription

        if not isinstance(transcription, Transcription):
            raise CamberError(f"method: expected MultipleShooting(...) or Collocation(...), got "
                              f"{type(transcription).__name__}")
        self.transcription = transcription.copy()
        self._changed()

    def solver(self, name: str = "ipopt", options: Mapping | None = None, expand: bool = False,
               derivatives: str | None = None, threads: int | None = None) -> None:
        """The NLP solver and its options (CasADi nlpsol; IPOPT options as ``'ipopt.max_iter'``).

        Parameters
        ----------
        expand : bool
            Expand the NLP's MX graph to SX before solving (faster evaluation, slower build).
        derivatives : {'structured', 'native', 'casadi'}, optional
            How the constraint Jacobian and the Lagrangian Hessian are made
            (:mod:`camber.ocp.synthesis.derivatives`); None keeps the current choice (at first
            ``'structured'``): assembled from one interval's and one node's exact derivatives,
            mapped over the grid with threads (``'structured'``); the same with those per-instance
            functions compiled to native code and cached (``'native'``, needs a C compiler: the
            first build of a model and grid compiles for seconds to a minute, later builds load
            the cached library); CasADi's own derivatives of the whole NLP (``'casadi'``).
        threads : int, optional
            Threads of the structured evaluations (default: the machine's cores; None keeps the
            current choice).
        """
        if name != "ipopt":
            raise one_of("solver", name, ("ipopt",))
        if derivatives is not None and derivatives not in DERIVATIVES:
            raise one_of("derivatives", derivatives, DERIVATIVES, sort=False)
        if threads is not None and (isinstance(threads, bool) or not (isinstance(threads, (int, np.integer))
                                                                      and threads >= 1)):
            raise CamberError(f"threads: expected a positive integer, got {threads!r}")
        self.solver_name, self.solver_options, self.expand = name, dict(options or {}), bool(expand)
        if derivatives is not None:
            self.derivatives = derivatives
        if threads is not None:
            self.threads = int(threads)
        self._changed()

    # --- initial guess -------------------------------------------------------------------------------
    def set_initial(self, s: Signal, values) -> None:
        """Initial guess of a state or a control: a constant, an array of N+1 values on the grid,
        or a function of time f(t) [s] called on the grid times."""
        s = self._signal(s, "set_initial")
        S = self.space
        e = s.expr
        if e.numel() == 1 and e.is_symbolic():
            name = e.name()
            if name in self.model.state_names:
                self.guesses.append(("state", name, values))
                return
            if name in self.controls:
                self.guesses.append(("control", name, values))
                return
        if e.numel() == S.x.numel() and ca.is_equal(e, S.x):
            for i, n in enumerate(self.model.state_names):
                v = np.asarray(values, float)
                self.guesses.append(("state", n, v[i] if v.ndim and v.shape[0] == S.x.numel() else v))
            return
        raise CamberError(f"set_initial: '{s.name}' is neither a state nor a control (controls: "
                          f"{', '.join(self.controls) or 'none'})")

    def set_initial_from(self, source) -> None:
        """Initial guess of every state and control from a simulation result (by name, resampled
        onto the grid in absolute time) or from a solution (a warm start: resampled in normalised
        time, its T taken as the guess of a free T, and its multipliers used when the NLP has the
        same structure)."""
        if not (hasattr(source, "t") and (hasattr(source, "data") or hasattr(source, "states"))):
            raise CamberError(f"set_initial_from: expected a SimulationResult or a solution, got {type(source).__name__}")
        self.guesses.append(("from", None, source))

    def clear_initial(self) -> None:
        """Forget every initial guess given so far: the next solve starts from the defaults (states
        fixed at t0 held there, the others and the controls 0, clipped to their bounds) or from
        what is given after this call.  A receding-horizon loop calls it before giving each solve
        its warm start (the guesses would otherwise accumulate)."""
        self.guesses.clear()

    # --- solve ---------------------------------------------------------------------------------------
    def build(self):
        """Transcribe the problem into an NLP (cached until the problem changes); returns the transcript."""
        from .transcription import MultipleShooting

        if self.objective is None:
            raise CamberError("optimal control: no objective (call ocp.minimize(...))")
        if self.transcription is None:
            self.transcription = MultipleShooting()
        if self._built is not None and self._built.p_folded is not None and \
                not np.array_equal(self._built.p_folded, np.asarray(self.p_value, float).ravel()):
            self._built = None                   # folded model parameters edited in place: rebuild
        if self._built is None:
            t = time.perf_counter()
            tr = self.transcription.transcribe(self)
            tr.build_time = time.perf_counter() - t
            self._built = tr
        return self._built

    def solve(self):
        """Solve; returns a :class:`~camber.ocp.synthesis.solution.Solution`.

        Raises
        ------
        SolveFailed
            When the solver does not succeed: the message names its status and the most violated
            constraint (label, time, violation); ``.last`` holds the last iterate.
        """
        tr = self.build()
        return tr.solve(self)

    # --- helpers -------------------------------------------------------------------------------------
    def _name(self, kind, name, role, wheel, axle, component, names) -> str:
        if name is not None and role is not None:
            raise CamberError(f"{kind}: give a name or a role, not both ('{name}', role '{role}')")
        if name is None:
            if role is None:
                raise CamberError(f"{kind}: give its name or its role")
            return self.model.find(kind, role, wheel=wheel, axle=axle, component=component)
        if name not in names:
            raise one_of(kind, name, names, context=f"model '{self.cm.name}'", sort=False)
        return name


def _positive(v, what: str) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise CamberError(f"{what}: expected a positive number, got {v!r}") from None
    if not (np.isfinite(f) and f > 0):
        raise CamberError(f"{what}: expected a positive number, got {v!r}")
    return f
