"""Transcriptions: how an :class:`~camber.ocp.synthesis.problem.OptimalControl` becomes an NLP.

Both methods use a uniform grid t_k = t0 + k h, h = T/N (T a decision variable with FreeTime: time
scaling is implicit), states at the N+1 nodes and controls **piecewise linear**: their values at
the nodes, linear in between.  Path constraints hold at the nodes, rates on each interval,
boundary constraints once.

* :class:`MultipleShooting` (Bock and Plitt 1984): on each interval ``substeps`` classical RK4
  steps with the inputs at each step's start, middle and end by linear interpolation, exactly as
  :func:`camber.codegen.simulate.simulate` integrates array inputs, so a replay reproduces the
  trajectory to round-off.  One interval is one CasADi Function ``F(x, u0, u1, p, h)``, lifted over
  the horizon with ``F.map(N)`` (as CasADi's ``direct_multiple_shooting.py`` builds one step and
  lifts it); continuity ``x_k+1 = F(x_k, ...)`` closes the gaps.  Integrals: trapezoid on the nodes.
* :class:`Collocation`: on each interval a polynomial of degree ``degree`` through x_k and the
  states at the collocation points tau_j (Gauss-Legendre or Radau IIA, ``casadi.collocation_points``),
  with x' = f at every tau_j and continuity at the interval's end (CasADi's ``direct_collocation.py``
  scheme).  Integrals: the Gauss / Radau quadrature on the collocation points.

The decision vector is ordered node by node (``[T, x_0, u_0, (x_c0), x_1, u_1, ...]``, each
variable divided by its scale) so that the constraint Jacobian is block-banded.  Fixed inputs and
problem parameters are NLP parameters: changing them does not rebuild the NLP.  The model parameters
are folded into the graph as numbers (``OptimalControl(..., fold_parameters=True)``:
CasADi then simplifies them away, a cheaper Hessian) or kept as NLP parameters (the default); their
slots stay in the NLP parameter vector either way (unused when folded).
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from camber.codegen.integrators import step_function

from .derivatives import Instances
from camber.symbolic.errors import CamberError, one_of

__all__ = ["Transcription", "MultipleShooting", "Collocation", "Transcript", "COLLOCATION_SCHEMES"]

COLLOCATION_SCHEMES = ("radau", "legendre")

#: IPOPT options camber sets unless the user gives them
DEFAULT_SOLVER_OPTIONS = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"}


class Transcription:
    """A transcription method (copied when given to ``ocp.method``, so one can configure many)."""

    name = "transcription"

    def __init__(self, N: int):
        if not (isinstance(N, (int, np.integer)) and N >= 1):
            raise CamberError(f"{type(self).__name__}: N (the number of intervals) must be a positive integer, got {N!r}")
        self.N = int(N)

    def copy(self) -> "Transcription":
        return copy.deepcopy(self)

    def describe(self) -> str:
        return f"{self.name} N={self.N}"

    # --- what subclasses provide -------------------------------------------------------------------
    def n_extra(self, nx: int) -> int:
        """Variables per interval beyond the node's states and controls."""
        return 0

    def dynamics(self, ctx: "_Context") -> list:
        raise NotImplementedError

    def integrals(self, ctx: "_Context") -> ca.MX:
        raise NotImplementedError

    def extra_guess(self, ctx, Xg: np.ndarray) -> np.ndarray:
        return np.zeros((ctx.nx, 0))

    def replay_substeps(self) -> int:
        raise NotImplementedError

    def transcribe(self, ocp) -> "Transcript":
        """Build the NLP of ``ocp`` (see the module docstring)."""
        return Transcript(ocp, self)


class MultipleShooting(Transcription):
    """Direct multiple shooting with ``substeps`` RK4 steps per interval (piecewise-linear controls).

    Parameters
    ----------
    N : int
        Control intervals.
    substeps : int
        RK4 steps per interval (``simulate(..., substeps=substeps)`` on the node times replays them).
    """

    name = "multiple shooting"

    def __init__(self, N: int = 40, substeps: int = 4):
        super().__init__(N)
        if not (isinstance(substeps, (int, np.integer)) and substeps >= 1):
            raise CamberError(f"MultipleShooting: substeps must be a positive integer, got {substeps!r}")
        self.substeps = int(substeps)

    def describe(self) -> str:
        return f"multiple shooting N={self.N}, {self.substeps} RK4 substeps"

    def interval_function(self, model, p_value=None) -> ca.Function:
        """``F(x, u0, u1, p, h) -> (xf, X)``: ``substeps`` RK4 steps over one interval of length h
        with the inputs linear from u0 to u1 (each step sees them at its start, middle and end).
        With ``p_value`` the model parameters are those numbers, folded into the graph (p unused)."""
        step = step_function(model, "rk4")
        x = ca.SX.sym("x", model.n_states)
        u0, u1 = ca.SX.sym("u0", model.n_inputs), ca.SX.sym("u1", model.n_inputs)
        p, h = ca.SX.sym("p", model.n_params), ca.SX.sym("h")
        pv = p if p_value is None else ca.SX(ca.DM(np.asarray(p_value, float)))
        M = self.substeps
        xs, xk = [], x
        for j in range(M):
            ua, um, ub = (u0 + (u1 - u0) * (s / M) for s in (j, j + 0.5, j + 1))
            xk = step(xk, ua, um, ub, pv, h / M)
            xs.append(xk)
        return ca.Function("shooting_interval", [x, u0, u1, p, h], [xk, ca.horzcat(*xs)],
                           ["x", "u0", "u1", "p", "h"], ["xf", "X"])

    def dynamics(self, ctx):
        F1 = self.interval_function(ctx.model, ctx.p_folded)
        F = F1.map(ctx.N)
        args = [ctx.X[:, :-1], ctx.U[:, :-1], ctx.U[:, 1:], ctx.p, ctx.h]
        ctx.integrator_states = F(*args)[1]                              # nx x (N M)
        M = self.substeps
        ctx.integrator_fractions = np.array([(k + (j + 1) / M) / ctx.N for k in range(ctx.N) for j in range(M)])
        # the gap of one interval, in units of each state's scale: (F(x_k, ...) - x_k+1) / s_x
        x1 = ca.SX.sym("x1", ctx.nx)
        sym = F1.sx_in()
        gap1 = ca.Function("shooting_gap", sym + [x1], [(F1.call(sym)[0] - x1) / ca.DM(ctx.sx)],
                           F1.name_in() + ["x1"], ["gap"])
        inst = Instances(gap1, args + [ctx.X[:, 1:]], ctx.N)
        gap = inst.evaluate()
        fr = np.tile(np.arange(1, ctx.N + 1) / ctx.N, (ctx.nx, 1))
        labels = np.array([[f"dynamics of '{n}'" for _ in range(ctx.N)] for n in ctx.model.state_names])
        return [Block(gap, np.zeros(gap.numel()), np.zeros(gap.numel()), labels.ravel(order="F"),
                      fr.ravel(order="F"), np.repeat(ctx.sx[:, None], ctx.N, 1).ravel(order="F"), inst)]

    def integrals(self, ctx):
        L = ctx.integrand_on(ctx.X, ctx.U, ctx.tgrid)                    # nI x (N+1)
        return ctx.h * (ca.sum2(L) - (L[:, 0] + L[:, -1]) / 2)            # trapezoid

    def replay_substeps(self) -> int:
        return self.substeps


class Collocation(Transcription):
    """Direct collocation: a polynomial of ``degree`` per interval, collocated at Gauss-Legendre
    (``scheme='legendre'``) or Radau IIA (``'radau'``) points; controls piecewise linear.

    Parameters
    ----------
    N : int
        Intervals.
    degree : int
        Collocation points per interval (1 to 9).
    scheme : {'radau', 'legendre'}
    """

    name = "collocation"

    def __init__(self, N: int = 40, degree: int = 3, scheme: str = "radau"):
        super().__init__(N)
        if not (isinstance(degree, (int, np.integer)) and 1 <= degree <= 9):
            raise CamberError(f"Collocation: degree must be an integer from 1 to 9, got {degree!r}")
        if scheme not in COLLOCATION_SCHEMES:
            raise one_of("collocation scheme", scheme, COLLOCATION_SCHEMES, sort=False)
        self.degree, self.scheme = int(degree), scheme
        self.tau = np.array(ca.collocation_points(self.degree, scheme), float)
        self.C, self.D, self.B = _collocation_coefficients(self.tau)

    def describe(self) -> str:
        return f"collocation N={self.N}, degree {self.degree} {self.scheme}"

    def n_extra(self, nx: int) -> int:
        return nx * self.degree

    def interval_function(self, model, p_value=None) -> ca.Function:
        """``F(x, Xc, u0, u1, p, h) -> (eq, xf)``: the collocation equations h f(x_j, u(tau_j)) =
        x'(tau_j) of one interval (nx x degree) and the polynomial's value at its end.  With
        ``p_value`` the model parameters are those numbers, folded into the graph (p unused)."""
        d, C, D = self.degree, self.C, self.D
        x = ca.SX.sym("x", model.n_states)
        Xc = ca.SX.sym("Xc", model.n_states, d)
        u0, u1 = ca.SX.sym("u0", model.n_inputs), ca.SX.sym("u1", model.n_inputs)
        p, h = ca.SX.sym("p", model.n_params), ca.SX.sym("h")
        pv = p if p_value is None else ca.SX(ca.DM(np.asarray(p_value, float)))
        pts = [x] + [Xc[:, j] for j in range(d)]
        eqs = []
        for j in range(1, d + 1):
            xp = sum(C[r, j] * pts[r] for r in range(d + 1))             # h x'(tau_j) of the polynomial
            eqs.append(h * model.rhs(pts[j], u0 + self.tau[j - 1] * (u1 - u0), pv) - xp)
        xf = sum(D[r] * pts[r] for r in range(d + 1))
        return ca.Function("collocation_interval", [x, Xc, u0, u1, p, h], [ca.horzcat(*eqs), xf],
                           ["x", "Xc", "u0", "u1", "p", "h"], ["eq", "xf"])

    def _points(self, ctx):
        """Inputs and times at the collocation points, interval-major (column k d + j)."""
        d, N = self.degree, ctx.N
        idx = [k for k in range(N) for _ in range(d)]
        tau = ca.DM(np.tile(self.tau, N)).T
        Ua, Ub = ctx.U[:, idx], ctx.U[:, [k + 1 for k in idx]]
        Upts = Ua + (Ub - Ua) * ca.repmat(tau, ctx.nu, 1)
        tpts = ctx.t0 + ctx.h * (ca.DM(np.repeat(np.arange(N), d)).T + tau)
        return Upts, tpts

    def dynamics(self, ctx):
        d, N = self.degree, ctx.N
        F1 = self.interval_function(ctx.model, ctx.p_folded)
        args = [ctx.X[:, :-1], ctx.extra, ctx.U[:, :-1], ctx.U[:, 1:], ctx.p, ctx.h]
        ctx.integrator_states = ctx.extra
        ctx.integrator_fractions = np.array([(k + t) / N for k in range(N) for t in self.tau])
        sxc = np.repeat(ctx.sx[:, None], N * d, 1)
        # one interval's residuals: x' over the state's scale, and the continuity gap
        sym = F1.sx_in()
        eq1, xf1 = F1.call(sym)
        x1 = ca.SX.sym("x1", ctx.nx)
        h1 = sym[5]
        eq_f = ca.Function("collocation_residual", sym, [eq1 / (h1 * ca.DM(np.repeat(ctx.sx[:, None], d, 1)))],
                           F1.name_in(), ["eq"])
        gap_f = ca.Function("continuity_gap", sym + [x1], [(xf1 - x1) / ca.DM(ctx.sx)], F1.name_in() + ["x1"], ["gap"])
        inst_c = Instances(eq_f, args, N)
        inst_g = Instances(gap_f, args + [ctx.X[:, 1:]], N)
        eqs = ca.reshape(inst_c.evaluate(), ctx.nx, N * d)
        gap = ca.reshape(inst_g.evaluate(), ctx.nx, N)
        names = ctx.model.state_names
        lab_c = np.array([[f"collocation of '{n}'" for _ in range(N * d)] for n in names]).ravel(order="F")
        lab_g = np.array([[f"continuity of '{n}'" for _ in range(N)] for n in names]).ravel(order="F")
        fr_c = np.tile(ctx.integrator_fractions, (ctx.nx, 1)).ravel(order="F")
        fr_g = np.tile(np.arange(1, N + 1) / N, (ctx.nx, 1)).ravel(order="F")
        return [Block(ca.vec(eqs), np.zeros(eqs.numel()), np.zeros(eqs.numel()), lab_c, fr_c, sxc.ravel(order="F"),
                      inst_c),
                Block(ca.vec(gap), np.zeros(gap.numel()), np.zeros(gap.numel()), lab_g, fr_g,
                      np.repeat(ctx.sx[:, None], N, 1).ravel(order="F"), inst_g)]

    def integrals(self, ctx):
        Upts, tpts = self._points(ctx)
        L = ctx.integrand_on(ctx.extra, Upts, tpts)                      # nI x (N d)
        w = _quadrature_weights(self.tau)
        return ctx.h * ca.mtimes(L, ca.DM(np.tile(w, ctx.N)))

    def extra_guess(self, ctx, Xg: np.ndarray) -> np.ndarray:
        s = np.arange(ctx.N + 1) / ctx.N
        fr = np.array([(k + t) / ctx.N for k in range(ctx.N) for t in self.tau])
        return np.vstack([np.interp(fr, s, row) for row in Xg]) if Xg.size else np.zeros((0, fr.size))

    def replay_substeps(self) -> int:
        return max(4, self.degree + 1)


def _collocation_coefficients(tau: np.ndarray):
    """C (d+1 x d+1): C[r, j] = l_r'(tau_j); D: l_r(1); B: integral of l_r over [0, 1], for the
    Lagrange basis l_r on (0, tau_1 ... tau_d) (CasADi's direct_collocation.py)."""
    pts = np.concatenate([[0.0], tau])
    d = tau.size
    C, D, B = np.zeros((d + 1, d + 1)), np.zeros(d + 1), np.zeros(d + 1)
    for r in range(d + 1):
        poly = np.poly1d([1.0])
        for m in range(d + 1):
            if m != r:
                poly *= np.poly1d([1.0, -pts[m]]) / (pts[r] - pts[m])
        D[r] = poly(1.0)
        dp = np.polyder(poly)
        C[r] = [dp(t) for t in pts]
        B[r] = np.polyint(poly)(1.0)
    return C, D, B


def _quadrature_weights(tau: np.ndarray) -> np.ndarray:
    """Weights of the interpolatory quadrature on the collocation points alone over [0, 1] (the
    Gauss-Legendre / Radau rule: exact to degree 2d-1 / 2d-2)."""
    w = np.zeros(tau.size)
    for j in range(tau.size):
        poly = np.poly1d([1.0])
        for m in range(tau.size):
            if m != j:
                poly *= np.poly1d([1.0, -tau[m]]) / (tau[j] - tau[m])
        w[j] = np.polyint(poly)(1.0)
    return w


# ------------------------------------------------------------------------------------------------
# the NLP
# ------------------------------------------------------------------------------------------------

@dataclass
class Block:
    """A group of NLP constraints ``lo <= g <= hi`` with, per entry, its label, its time as a
    fraction of the horizon (nan: none) and the scale its value is in (violations are reported
    multiplied by it, in SI units)."""

    g: ca.MX
    lo: np.ndarray
    hi: np.ndarray
    labels: np.ndarray
    fractions: np.ndarray
    scale: np.ndarray
    #: the block as one function repeated over the grid (g == instances.evaluate()), for the
    #: structured derivatives of :mod:`camber.ocp.synthesis.derivatives`; None: a plain expression
    instances: object = None


class _Context:
    """The MX symbols of one transcription: grid values of the states (X), all inputs (U), time,
    h, parameters, and helpers to evaluate the problem's expressions on them."""

    def __init__(self, ocp, method: Transcription):
        S, m = ocp.space, ocp.model
        self.ocp, self.space, self.model, self.method = ocp, S, m, method
        self.N = N = method.N
        self.nx, self.nu = nx, nu = m.n_states, m.n_inputs
        self.controls = list(ocp.controls)
        self.fixed = [n for n in m.input_names if n not in ocp.controls]
        self.ci = [m.input_names.index(n) for n in self.controls]
        self.fi = [m.input_names.index(n) for n in self.fixed]
        self.nc, self.nf = nc, nf = len(self.ci), len(self.fi)
        self.sx = np.array([ocp.state_scale.get(n, 1.0) for n in m.state_names])
        self.su = np.array([ocp.control_scale.get(n, 1.0) for n in self.controls])
        self.sx_grid = ca.DM(np.repeat(self.sx[:, None], N + 1, 1))
        self.t0 = ocp.t0
        ne = method.n_extra(nx)
        # --- decision vector layout: [T, (x_k, u_k, extra_k) for k < N, x_N, u_N] (block-banded Jacobian)
        off = 1 if ocp.free_time else 0
        stage = nx + nc + ne
        base = off + stage * np.arange(N + 1)
        self.Xi = base[None, :] + np.arange(nx)[:, None]
        self.Ui = base[None, :] + nx + np.arange(nc)[:, None]
        # extra (collocation) variables: ne x N, entry (j nx + i, k) = state i at point j of interval k
        self.Ei = np.stack([base[:N] + nx + nc + e for e in range(ne)]) if ne else np.zeros((0, N), int)
        self.nw = off + stage * N + nx + nc
        self.Ti = 0 if ocp.free_time else None
        W = self.W = ca.MX.sym("w", self.nw)
        take = lambda idx: ca.reshape(W[idx.ravel(order="F").tolist()], idx.shape[0], idx.shape[1]) \
            if idx.size else ca.MX(idx.shape[0], idx.shape[1])
        self.X = take(self.Xi) * self.sx_grid
        Uc = take(self.Ui) * ca.DM(np.repeat(self.su[:, None], N + 1, 1)) if nc else ca.MX(0, N + 1)
        if ne:   # collocation states: nx x (N d), interval-major
            d = ne // nx
            self.Ci = np.hstack([self.Ei[j * nx:(j + 1) * nx, k:k + 1] for k in range(N) for j in range(d)])
            self.extra = take(self.Ci) * ca.DM(np.repeat(self.sx[:, None], N * d, 1))   # column k d + j
        else:
            self.extra = ca.MX(nx, 0)
            self.Ci = np.zeros((nx, 0), int)
        # --- NLP parameters: model parameters, problem parameters, fixed inputs on the grid
        self.npar, self.nq = m.n_params, S.Q.numel()
        P = self.P = ca.MX.sym("P", self.npar + self.nq + nf * (N + 1))
        self.p = P[:self.npar]
        # folded: the model parameters as numbers in every SX graph (P's slots for them unused)
        self.p_folded = np.array(ocp.p_value, float).ravel() if getattr(ocp, "fold_parameters", False) else None
        self.q = P[self.npar:self.npar + self.nq]
        Fx = ca.reshape(P[self.npar + self.nq:], nf, N + 1) if nf else ca.MX(0, N + 1)
        Sc = ca.DM(nu, nc)
        for j, i in enumerate(self.ci):
            Sc[i, j] = 1.0
        Sf = ca.DM(nu, nf)
        for j, i in enumerate(self.fi):
            Sf[i, j] = 1.0
        self.U = (ca.mtimes(Sc, Uc) if nc else ca.MX(nu, N + 1)) + (ca.mtimes(Sf, Fx) if nf else 0)
        if nu == 0:
            self.U = ca.MX(0, N + 1)
        self.T_scale = ocp.T_guess
        self.T = W[0] * self.T_scale if ocp.free_time else ca.MX(ocp.T_guess)
        self.h = self.T / N
        self.tgrid = self.t0 + self.h * ca.DM(np.arange(N + 1)).T
        self.integrator_states = ca.MX(nx, 0)
        self.integrator_fractions = np.zeros(0)

    def boundary(self, I) -> list:
        return [self.T, self.p, self.q, self.X[:, 0], self.U[:, 0], self.X[:, -1], self.U[:, -1], I]

    def fold(self, e: ca.SX) -> ca.SX:
        """``e`` with the model parameters replaced by their values when they are folded."""
        if self.p_folded is None or not self.npar or not ca.depends_on(e, self.space.p):
            return e
        return ca.substitute(e, self.space.p, ca.SX(ca.DM(self.p_folded)))

    def integrand_on(self, X, U, t) -> ca.MX:
        """The integrands (nI x columns) at the columns of X, U, t."""
        S = self.space
        args = [S.x, S.u, S.t, S.T, S.p, S.Q, S.x0, S.u0, S.xf, S.uf]
        L = ca.Function("integrands", args, [self.fold(ca.vertcat(*S.integrands))])
        n = X.size2()
        return L.map(n)(X, U, t, *self.boundary(None)[:-1])


class Transcript:
    """The NLP of one problem under one method, ready to solve repeatedly (NLP parameters,
    initial guesses and warm starts change without rebuilding).

    Attributes
    ----------
    method : Transcription
    nw, ng : int
        Numbers of NLP variables and constraints.
    build_time : float
        Seconds to build the NLP graph and the solver.
    """

    def __init__(self, ocp, method: Transcription):
        t_start = time.perf_counter()
        self.method = method
        ctx = self.ctx = _Context(ocp, method)
        S, N = ocp.space, ctx.N
        lbw, ubw = np.full(ctx.nw, -np.inf), np.full(ctx.nw, np.inf)
        wscale = np.ones(ctx.nw)
        wscale[ctx.Xi] = ctx.sx[:, None]
        if ctx.nc:
            wscale[ctx.Ui] = ctx.su[:, None]
        if ctx.Ci.size:
            wscale[ctx.Ci] = np.repeat(ctx.sx[:, None], ctx.Ci.shape[1], 1)
        wlabel = np.array([""] * ctx.nw, dtype=object)
        wfrac = np.full(ctx.nw, np.nan)
        wfrac[ctx.Xi] = np.arange(N + 1)[None, :] / N
        if ctx.nc:
            wfrac[ctx.Ui] = np.arange(N + 1)[None, :] / N
        if ocp.free_time:
            lbw[0], wscale[0] = 0.0, ctx.T_scale          # T > 0 (IPOPT keeps it strictly inside)
        # --- integrals, then every user expression as a function of the grid
        I = method.integrals(ctx) if S.integrals else ca.MX(0, 1)
        bargs = ctx.boundary(I)
        blocks = method.dynamics(ctx)
        pt_syms = S.point_symbols()
        for item in ocp.items:
            c = item.constraint
            if self._as_bounds(ctx, item, lbw, ubw, wlabel):
                continue
            e = ctx.fold(c.signal.expr)
            n = e.numel()
            if item.kind == "path":
                inst = Instances(ca.Function("path", S.path_symbols(), [e]), [ctx.X, ctx.U, ctx.tgrid, *bargs], N + 1)
                fr = np.tile(np.arange(N + 1) / N, (n, 1)).ravel(order="F")
                blocks.append(Block(inst.evaluate(), np.tile(c.lo, N + 1), np.tile(c.hi, N + 1),
                                    np.full(n * (N + 1), item.label, dtype=object), fr, np.ones(n * (N + 1)), inst))
            elif item.kind == "interval":
                inst = Instances(ca.Function("interval", S.interval_symbols(), [e]),
                                 [ctx.X[:, :-1], ctx.U[:, :-1], ctx.tgrid[:, :-1], ctx.X[:, 1:], ctx.U[:, 1:],
                                  ctx.tgrid[:, 1:], *bargs], N)
                fr = np.tile(np.arange(N) / N, (n, 1)).ravel(order="F")
                blocks.append(Block(inst.evaluate(), np.tile(c.lo, N), np.tile(c.hi, N),
                                    np.full(n * N, item.label, dtype=object), fr, np.ones(n * N), inst))
            else:
                G = ca.Function("point", pt_syms, [e])(*bargs)
                blocks.append(Block(G, c.lo, c.hi, np.full(n, item.label, dtype=object), np.full(n, _point_fraction(S, e)),
                                    np.ones(n)))
        self.blocks = blocks
        self.lbw, self.ubw, self.wscale, self.wlabel, self.wfrac = lbw, ubw, wscale, wlabel, wfrac
        g = ca.vertcat(*[b.g for b in blocks])
        self.lbg = np.concatenate([b.lo for b in blocks])
        self.ubg = np.concatenate([b.hi for b in blocks])
        self.glabel = np.concatenate([b.labels for b in blocks]).astype(object)
        self.gfrac = np.concatenate([b.fractions for b in blocks])
        self.gscale = np.concatenate([b.scale for b in blocks])
        J = ca.Function("objective", pt_syms, [ctx.fold(ocp.objective.expr)])(*bargs)
        self.nw, self.ng = ctx.nw, int(g.numel())
        opts = dict(DEFAULT_SOLVER_OPTIONS)
        opts.update(ocp.solver_options)
        opts["expand"] = ocp.expand
        self.nlp = {"x": ctx.W, "p": ctx.P, "f": J, "g": g}
        self.derivatives = None
        self.derivatives_kind = getattr(ocp, "derivatives", "casadi")
        if self.derivatives_kind != "casadi":
            from .derivatives import structured_derivatives

            nested = opts.get("ipopt", {}) if isinstance(opts.get("ipopt"), dict) else {}
            quasi_newton = str(opts.get("ipopt.hessian_approximation",
                                        nested.get("hessian_approximation", "exact"))) == "limited-memory"
            self.derivatives = structured_derivatives(ctx.W, ctx.P, blocks, J, hessian=not quasi_newton,
                                                      native=ocp.derivatives == "native", threads=ocp.threads)
            opts["jac_g"] = self.derivatives.jac_g
            if self.derivatives.hess_lag is not None:
                opts["hess_lag"] = self.derivatives.hess_lag
        self.options = opts
        try:
            self.solver = ca.nlpsol("ocp", ocp.solver_name, self.nlp, opts)
        except RuntimeError as exc:
            raise CamberError(f"solver options: {str(exc).strip().splitlines()[-1]}") from None
        self._warm_solver = None
        # what a solution reads back: grid values, integrals, the integrator grid
        self.extract = ca.Function("extract", [ctx.W, ctx.P],
                                   [ctx.X, ctx.U, ctx.T, I, ctx.integrator_states, J],
                                   ["w", "P"], ["X", "U", "T", "I", "Xi", "J"])
        self.p_folded = ctx.p_folded
        self.layout = (method.describe(), tuple(ctx.model.state_names), tuple(ctx.controls), ocp.free_time, ctx.nw)
        self.structure = self.layout + (self.ng, hash(tuple(self.glabel)))
        self.build_time = time.perf_counter() - t_start

    # --- simple bounds ------------------------------------------------------------------------------
    def _as_bounds(self, ctx, item, lbw, ubw, wlabel) -> bool:
        """Turn a constraint on bare decision variables (a state or control at every node, its
        value at t0 or tf, a free T) into bounds on the NLP variables.  False if it is not one."""
        S, c = ctx.space, item.constraint
        e = c.signal.expr
        targets = []
        for i in range(e.numel()):
            ei = e[i]
            if not ei.is_symbolic():
                return False
            idx = self._variable_of(ctx, ei, item.kind)
            if idx is None:
                return False
            targets.append(idx)
        for i, idx in enumerate(targets):
            s = self.wscale_of(ctx, idx)
            lo, hi = c.lo[i] / s, c.hi[i] / s
            lbw[idx] = np.maximum(lbw[idx], lo)
            ubw[idx] = np.minimum(ubw[idx], hi)
            wlabel[idx] = item.label
        return True

    @staticmethod
    def wscale_of(ctx, idx) -> float:
        idx = np.atleast_1d(idx)
        if ctx.Ti is not None and idx[0] == ctx.Ti:
            return ctx.T_scale
        hit = np.argwhere(ctx.Xi == idx[0])
        if hit.size:
            return float(ctx.sx[hit[0, 0]])
        hit = np.argwhere(ctx.Ui == idx[0])
        return float(ctx.su[hit[0, 0]])

    @staticmethod
    def _variable_of(ctx, e: ca.SX, kind: str):
        S = ctx.space
        pairs = {"path": [(S.x, ctx.Xi, None), (S.u, None, None)],
                 "point": [(S.x0, ctx.Xi, 0), (S.xf, ctx.Xi, -1), (S.u0, None, 0), (S.uf, None, -1)]}.get(kind, [])
        for sym, grid, col in pairs:
            for i in range(sym.numel()):
                if ca.is_equal(e, sym[i]):
                    if grid is None:   # an input: a bound only for a control
                        name = ctx.model.input_names[i]
                        if name not in ctx.controls:
                            return None
                        row = ctx.Ui[ctx.controls.index(name)]
                    else:
                        row = grid[i]
                    return row if col is None else np.array([row[col]])
        if kind == "point" and ctx.Ti is not None and ca.is_equal(e, S.T):
            return np.array([ctx.Ti])
        return None

    # --- solve --------------------------------------------------------------------------------------
    def parameter_values(self, ocp) -> np.ndarray:
        ctx = self.ctx
        cols = [np.asarray(ocp.p_value, float)] + [np.asarray(v, float) for v in ocp.q_values]
        F = np.zeros((ctx.nf, ctx.N + 1))
        for j, name in enumerate(ctx.fixed):
            v = ocp.fixed.get(name, 0.0)
            if np.ndim(v) == 0:
                F[j] = float(v)
            else:
                if np.size(v) != ctx.N + 1:
                    raise CamberError(f"fix '{name}': {np.size(v)} values for the {ctx.N + 1} grid points of "
                                      f"{self.method.describe()}")
                F[j] = v
        cols.append(F.ravel(order="F"))
        return np.concatenate(cols)

    def initial_guess(self, ocp):
        """(w0, lam_x0, lam_g0, T guess): defaults, then every set_initial / set_initial_from in order."""
        from .solution import Solution

        ctx, N = self.ctx, self.ctx.N
        names = ctx.model.state_names
        T = ocp.T_guess
        lb, ub = self.lbw, self.ubw
        fixed0 = lambda i: lb[ctx.Xi[i, 0]] == ub[ctx.Xi[i, 0]]
        Xg = np.array([np.full(N + 1, lb[ctx.Xi[i, 0]] * ctx.sx[i]) if fixed0(i) else np.zeros(N + 1)
                       for i in range(ctx.nx)]).reshape(ctx.nx, N + 1)
        Ug = np.zeros((ctx.nc, N + 1))
        raw = lam_x = lam_g = None
        for kind, name, values in ocp.guesses:
            if kind == "from":
                src = values
                if isinstance(src, Solution):
                    if ocp.free_time:
                        T = src.T
                    s = (src.t - src.t[0]) / max(src.t[-1] - src.t[0], 1e-300)
                    sg = np.arange(N + 1) / N
                    for i, n in enumerate(names):
                        Xg[i] = np.interp(sg, s, src.states[n])
                    for j, n in enumerate(ctx.controls):
                        if n in src.inputs:
                            Ug[j] = np.interp(sg, s, src.inputs[n])
                    if src.layout == self.layout:
                        raw = src.w.copy()
                        if src.structure == self.structure:
                            lam_x, lam_g = src.lam_x.copy(), src.lam_g.copy()
                    else:
                        raw = lam_x = lam_g = None
                else:
                    tg = ctx.t0 + T * np.arange(N + 1) / N
                    for i, n in enumerate(names):
                        if n in src.data:
                            Xg[i] = np.interp(tg, src.t, src.data[n])
                    for j, n in enumerate(ctx.controls):
                        if n in src.data:
                            Ug[j] = np.interp(tg, src.t, src.data[n])
                    raw = lam_x = lam_g = None
                continue
            tg = ctx.t0 + T * np.arange(N + 1) / N
            row = _guess_values(values, tg, f"set_initial '{name}'")
            if kind == "state":
                Xg[names.index(name)] = row
            else:
                Ug[ctx.controls.index(name)] = row
            raw = lam_x = lam_g = None
        if raw is not None:
            return raw, lam_x, lam_g
        w0 = np.zeros(ctx.nw)
        w0[ctx.Xi] = Xg / ctx.sx[:, None]
        if ctx.nc:
            w0[ctx.Ui] = Ug / ctx.su[:, None]
        if ctx.Ci.size:
            w0[ctx.Ci] = self.method.extra_guess(ctx, Xg) / ctx.sx[:, None]
        if ocp.free_time:
            w0[0] = T / ctx.T_scale
        lo = np.where(np.isfinite(lb), lb, -np.inf)
        hi = np.where(np.isfinite(ub), ub, np.inf)
        return np.clip(w0, lo, hi), None, None

    def solve(self, ocp):
        from .solution import Solution, SolveFailed

        w0, lam_x, lam_g = self.initial_guess(ocp)
        P = self.parameter_values(ocp)
        args = dict(x0=w0, p=P, lbx=self.lbw, ubx=self.ubw, lbg=self.lbg, ubg=self.ubg)
        solver = self.solver
        if lam_x is not None:
            args.update(lam_x0=lam_x, lam_g0=lam_g)
            solver = self.warm_solver()
        t = time.perf_counter()
        r = solver(**args)
        solve_time = time.perf_counter() - t
        st = solver.stats()
        stats = {"status": st.get("return_status", "unknown"), "success": bool(st.get("success", False)),
                 "iterations": int(st.get("iter_count", -1)), "solve_time": solve_time,
                 "build_time": self.build_time, "objective": float(r["f"]), "n_variables": self.nw,
                 "n_constraints": self.ng, "method": self.method.describe(),
                 "warm_start": lam_x is not None,
                 "derivatives": self.derivatives_kind,
                 "compile_time": 0.0 if self.derivatives is None else self.derivatives.compile_time}
        sol = Solution(ocp, self, np.array(r["x"]).ravel(), P, np.array(r["lam_x"]).ravel(),
                       np.array(r["lam_g"]).ravel(), np.array(r["g"]).ravel(), stats)
        if not stats["success"]:
            raise SolveFailed(sol.failure_message(), sol)
        return sol

    def warm_solver(self):
        """The same NLP with IPOPT told to start from the given multipliers (built once, on demand)."""
        if self._warm_solver is None:
            opts = dict(self.options)
            for k, v in (("ipopt.warm_start_init_point", "yes"), ("ipopt.warm_start_bound_push", 1e-9),
                         ("ipopt.warm_start_bound_frac", 1e-9), ("ipopt.warm_start_slack_bound_frac", 1e-9),
                         ("ipopt.warm_start_slack_bound_push", 1e-9), ("ipopt.warm_start_mult_bound_push", 1e-9),
                         ("ipopt.mu_init", 1e-6)):
                opts.setdefault(k, v)
            self._warm_solver = ca.nlpsol("ocp_warm", "ipopt", self.nlp, opts)
        return self._warm_solver


def _point_fraction(S, e) -> float:
    """0 for a constraint at t0 only, 1 at tf only, nan otherwise (T, both ends, integrals)."""
    at0 = any(ca.depends_on(e, s) for s in (S.x0, S.u0) if s.numel())
    atf = any(ca.depends_on(e, s) for s in (S.xf, S.uf) if s.numel())
    return 0.0 if at0 and not atf else 1.0 if atf and not at0 else math.nan


def _guess_values(values, tg: np.ndarray, what: str) -> np.ndarray:
    if callable(values):
        arr = np.asarray(values(tg), float)
        arr = np.full(tg.size, float(arr)) if arr.ndim == 0 else arr
    else:
        arr = np.asarray(values, float)
        if arr.ndim == 0:
            arr = np.full(tg.size, float(arr))
    if arr.shape != tg.shape or not np.all(np.isfinite(arr)):
        raise CamberError(f"{what}: expected a constant, a function of t or {tg.size} finite values on the grid, "
                          f"got shape {arr.shape}")
    return arr
