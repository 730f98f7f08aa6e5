"""Structured NLP derivatives: the constraint Jacobian and the Lagrangian Hessian of a transcribed
optimal-control problem assembled from per-interval and per-node blocks, optionally as native code.

A transcription's constraints are mostly one small function repeated over the grid: the shooting
gap of interval k depends only on (x_k, u_k, u_k+1, x_k+1, T), a path constraint at node k only on
(x_k, u_k, t_k).  CasADi's generic derivatives of the whole NLP treat it as one graph and pay for
it with a large expanded Hessian (millions of instructions evaluated in CasADi's virtual machine).
Here each repeated block

    g_b = vec( [phi_b(a_b,0), ..., phi_b(a_b,n-1)] ),      a_b,k = A_b,k w + c_b,k   (linear in w)

gets the exact Jacobian and Hessian of ONE instance, with respect to only the entries of its
arguments that depend on the decision vector w and that phi_b uses:

    J_k = d phi_b / d d_k,        H_k = d^2 (lambda_k' phi_b) / d d_k^2

(SX, so CasADi's common-subexpression graph of one interval), mapped over the n instances
(``Function.map`` with threads), and assembled with the constant selection matrices A_b
(d_k = A_b,k w):

    jac_g = [ blkdiag(J_k) A_b ; ... ],       hess_lag = triu( sum_b A_b' blkdiag(H_k) A_b + H_rest ).

Whatever is not such a block (point constraints, the objective with its integrals) is
differentiated by CasADi as before (``H_rest``; expanded to SX).  With ``native=True`` the
per-instance Jacobian and Hessian functions are generated as C, compiled with the system compiler
and loaded back (:mod:`camber.codegen.native`; cached by a hash of the code, so the second build of
the same model and grid compiles nothing).  The result is the same NLP, the same derivatives to
round-off (tested against CasADi's own ``nlp_jac_g`` and ``nlp_hess_l``), evaluated faster.

The functions are handed to ``casadi.nlpsol`` as its ``jac_g`` and ``hess_lag`` options.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from camber.symbolic.errors import CamberError

__all__ = ["Instances", "StructuredDerivatives", "structured_derivatives", "NATIVE_FLAGS", "NATIVE_LIMIT"]

#: compiler flags of the per-instance derivative code (-O1: as fast as -O2 on this straight-line
#: code, half the compile time; measured on the single track's interval Hessian, 3.3 MB of C)
NATIVE_FLAGS = "-O1"
#: per-instance functions larger than this many instructions stay in CasADi's VM (their C would
#: take minutes to compile); reported in ``StructuredDerivatives.vm_functions``
NATIVE_LIMIT = 1_500_000


@dataclass
class Instances:
    """One constraint block as a repeated function: ``g = vec(fn.map(n)(*args))``.

    Attributes
    ----------
    fn : casadi.Function
        The per-instance function (SX), one output: the instance's constraint rows.
    args : list of casadi.MX
        Its inputs over the grid: input j with ``n`` times its columns (mapped) or its own shape
        (the same for every instance).
    n : int
        Instances.
    """

    fn: ca.Function
    args: list
    n: int

    def evaluate(self) -> ca.MX:
        return ca.vec(self.fn.map(self.n)(*self.args))


@dataclass
class StructuredDerivatives:
    """The NLP's ``jac_g`` and ``hess_lag`` Functions and how they were made.

    Attributes
    ----------
    jac_g : casadi.Function          ``(x, p) -> (g, jac_g_x)``
    hess_lag : casadi.Function or None   ``(x, p, lam_f, lam_g) -> triu(H)`` (None when not asked)
    structured : list of str          the blocks assembled from instances ('name x n')
    rest : int                        constraint rows differentiated by CasADi as a whole
    native : list of str              per-instance functions running native code
    vm_functions : list of str        per-instance functions left in the VM (too large to compile)
    compile_time : float              [s] generating and compiling C (0 from the cache)
    build_time : float                [s] all of it
    """

    jac_g: ca.Function
    hess_lag: ca.Function | None
    structured: list = field(default_factory=list)
    rest: int = 0
    native: list = field(default_factory=list)
    vm_functions: list = field(default_factory=list)
    compile_time: float = 0.0
    build_time: float = 0.0


def _entries_used(inst: Instances, W: ca.MX, j: int, used_by_fn: np.ndarray) -> np.ndarray:
    """Entries (column-major, of one instance's input j) that depend on W in some instance and
    that the function uses."""
    arg = inst.args[j]
    size = inst.fn.numel_in(j)
    if size == 0 or not used_by_fn.any() or not ca.depends_on(arg, W):
        return np.zeros(0, int)
    sp = ca.jacobian_sparsity(ca.vec(arg), W)
    rows = np.zeros(arg.numel(), bool)
    rows[np.unique(np.array(sp.get_triplet()[0], int))] = True
    per = rows.reshape(-1, size).any(axis=0) if arg.numel() != size else rows
    return np.flatnonzero(per & used_by_fn)


def _block_pieces(inst: Instances, W: ca.MX, name: str):
    """The instance's differentiated entries d, its Jacobian and Hessian functions, and the
    stacked MX expression of every instance's d (for the selection matrix)."""
    fn = inst.fn
    syms = fn.sx_in()
    out = ca.vec(fn.call(syms)[0])
    sel, d_parts = [], []
    for j, s in enumerate(syms):
        vs = ca.vec(s)
        used = np.zeros(vs.numel(), bool)
        if vs.numel():
            used[np.unique(np.array(ca.jacobian_sparsity(out, vs).get_triplet()[1], int))] = True
        e = _entries_used(inst, W, j, used)
        sel.append(e)
        if e.size:
            d_parts.append(vs[e.tolist()])
    if not d_parts:
        return None
    d = ca.vertcat(*d_parts)
    lam = ca.SX.sym("lam", out.numel())
    H = ca.hessian(ca.dot(lam, out), d)[0]
    Jf = ca.Function(f"{name}_jac", syms, [ca.jacobian(out, d)])
    Hf = ca.Function(f"{name}_hess", syms + [lam], [H])
    # every instance's d as MX of W: instance-major, then input by input
    D = []
    for k in range(inst.n):
        for j, e in enumerate(sel):
            if not e.size:
                continue
            a = ca.vec(inst.args[j])
            size = fn.numel_in(j)
            off = k * size if inst.args[j].numel() != size else 0
            D.append(a[(off + e).tolist()])
    return d.numel(), Jf, Hf, ca.vertcat(*D)


def _selection(D: ca.MX, W: ca.MX, P: ca.MX) -> ca.DM | None:
    """dD/dW as a constant sparse matrix, or None when D is not linear in W (or mixes in P)."""
    JD = ca.jacobian(D, W)
    if ca.depends_on(JD, ca.vertcat(W, P)):
        return None
    return ca.Function("selection", [W, P], [JD])(np.zeros(W.numel()), np.zeros(P.numel()))


def _compiled(functions: list[ca.Function], native: bool, flags: str):
    """(functions, native names, vm names, compile seconds): the small enough ones as native code
    from one cached library."""
    if not native:
        return functions, [], [f.name() for f in functions], 0.0
    from camber.codegen.native import compile_functions

    small = [f for f in functions if f.n_instructions() <= NATIVE_LIMIT]
    t = time.perf_counter()
    loaded = dict(zip([f.name() for f in small], compile_functions(small, flags))) if small else {}
    dt = time.perf_counter() - t
    return ([loaded.get(f.name(), f) for f in functions], sorted(loaded),
            [f.name() for f in functions if f.name() not in loaded], dt)


def _try_expand(f: ca.Function) -> ca.Function:
    try:
        return f.expand()
    except RuntimeError:
        return f


def _same_args(a: Instances, b: Instances) -> bool:
    if a.n != b.n or len(a.args) != len(b.args):
        return False
    for j, (x, y) in enumerate(zip(a.args, b.args)):
        if a.fn.size_in(j) != b.fn.size_in(j) or x.shape != y.shape:
            return False
        if x is not y and not ca.is_equal(x, y, 3):
            return False
    return True


def _groups(blocks: list) -> tuple[list, list]:
    """Blocks with instances over the same arguments, merged: [(Instances, [(global offset,
    rows per instance)])], and the plain blocks' (offset, rows)."""
    groups, plain, offset = [], [], 0
    for b in blocks:
        nb = int(b.g.numel())
        inst = getattr(b, "instances", None)
        if inst is None or not nb:
            if nb:
                plain.append((offset, nb, b.g))
        else:
            for g in groups:
                if _same_args(g[0][0], inst):
                    g.append((inst, offset, nb // inst.n, b.g))
                    break
            else:
                groups.append([(inst, offset, nb // inst.n, b.g)])
        offset += nb
    merged = []
    for g in groups:
        if len(g) == 1:
            merged.append((g[0][0], [(g[0][1], g[0][2], g[0][3])]))
            continue
        first = g[0][0]
        syms = first.fn.sx_in()
        out = ca.vertcat(*[ca.vec(inst.fn.call(syms)[0]) for inst, _, _, _ in g])
        fn = ca.Function("_".join(dict.fromkeys(inst.fn.name() for inst, _, _, _ in g)), syms, [out],
                         first.fn.name_in(), ["g"])
        merged.append((Instances(fn, first.args, first.n), [(off, m, e) for _, off, m, e in g]))
    return merged, plain


def _global_rows(n: int, members: list) -> np.ndarray:
    """Rows of g of a merged group, in the merged (instance-major) order."""
    M = sum(m for _, m, _ in members)
    rows = np.empty(n * M, int)
    c = 0
    for off, m, _ in members:
        for k in range(n):
            rows[k * M + c:k * M + c + m] = off + k * m + np.arange(m)
        c += m
    return rows


def structured_derivatives(W: ca.MX, P: ca.MX, blocks: list, f: ca.MX, *, hessian: bool = True,
                           native: bool = False, threads: int | None = None,
                           flags: str = NATIVE_FLAGS) -> StructuredDerivatives:
    """Build the NLP's constraint Jacobian and Lagrangian Hessian from its blocks (module docstring).

    Blocks over the same arguments (every path constraint, every rate constraint) are merged into
    one per-instance function first, so that the assembly is a handful of operations.

    Parameters
    ----------
    W, P : casadi.MX
        The NLP's decision vector and parameter vector.
    blocks : list
        The transcription's constraint blocks, in the order of g; a block with an ``instances``
        attribute (:class:`Instances`) is assembled from its instances, the others are
        differentiated by CasADi.
    f : casadi.MX
        The objective.
    hessian : bool
        Also build ``hess_lag`` (not needed with a quasi-Newton Hessian).
    native : bool
        Compile the per-instance functions to native code (needs a C compiler).
    threads : int, optional
        Threads of the mapped evaluations (default: the machine's cores).

    Returns
    -------
    StructuredDerivatives
    """
    t_start = time.perf_counter()
    threads = max(1, int(threads or os.cpu_count() or 1))
    nw = W.numel()
    ng = int(sum(b.g.numel() for b in blocks))
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", ng)
    merged, plain = _groups(blocks)
    pieces = []

    def structure(inst, members, name) -> bool:
        built = _block_pieces(inst, W, name[:60])
        A = _selection(built[3], W, P) if built is not None else None
        if A is not None:
            pieces.append((inst, built[0], built[1], built[2], A, _global_rows(inst.n, members)))
        return A is not None

    for gi, (inst, members) in enumerate(merged):
        if structure(inst, members, f"group{gi}_{inst.fn.name()}"):
            continue
        # a merged group with one member not linear in w: the members one by one
        for mi, member in enumerate(members if len(members) > 1 else []):
            single = next(b.instances for b in blocks if b.g is member[2])
            if structure(single, [member], f"group{gi}_{mi}_{single.fn.name()}"):
                continue
            plain.append((member[0], member[1] * inst.n, member[2]))
        if len(members) == 1:
            plain.append((members[0][0], members[0][1] * inst.n, members[0][2]))
    plain.sort(key=lambda r: r[0])
    rest_rows = np.concatenate([np.arange(o, o + m) for o, m, _ in plain]).astype(int) if plain else np.zeros(0, int)
    funcs = [p[2] for p in pieces] + ([p[3] for p in pieces] if hessian else [])
    loaded, native_names, vm_names, t_compile = _compiled(funcs, native, flags)
    by_name = {fn.name(): fn for fn in loaded}
    g = ca.vertcat(*[b.g for b in blocks])
    # --- the rest, as CasADi differentiates it (expanded to SX)
    g_rest = ca.vertcat(*[e for _, _, e in plain]) if plain else ca.MX(0, 1)
    lam_rest = ca.MX.sym("lam_rest", int(rest_rows.size))
    mode = "thread" if threads > 1 else "serial"
    parts, part_rows = [], []
    if rest_rows.size:
        J_rest_f = _try_expand(ca.Function("rest_jac", [W, P], [ca.jacobian(g_rest, W)]))
        parts.append(J_rest_f(W, P))
        part_rows.append(rest_rows)
    H = ca.MX(nw, nw)
    for inst, nd, Jf, Hf, A, rows in pieces:
        n = inst.n
        Jm = by_name[Jf.name()].map(n, mode, threads) if n > 1 else by_name[Jf.name()]
        Jall = Jm(*inst.args)
        Jbd = ca.diagcat(*ca.horzsplit(Jall, nd)) if n > 1 else Jall
        parts.append(ca.mtimes(Jbd, ca.MX(A)))
        part_rows.append(rows)
        if hessian:
            Hm = by_name[Hf.name()].map(n, mode, threads) if n > 1 else by_name[Hf.name()]
            lam_b = ca.reshape(lam_g[rows.tolist()], rows.size // n, n)
            Hall = Hm(*inst.args, lam_b)
            Hbd = ca.diagcat(*ca.horzsplit(Hall, nd)) if n > 1 else Hall
            H = H + ca.mtimes(ca.MX(A.T), ca.mtimes(Hbd, ca.MX(A)))
    if parts:
        order = np.argsort(np.concatenate(part_rows), kind="stable")
        jac = ca.vertcat(*parts)[order.tolist(), :]
    else:
        jac = ca.MX(0, nw)
    jac_g = ca.Function("nlp_jac_g", [W, P], [g, jac], ["x", "p"], ["g", "jac_g_x"])
    hess_lag = None
    if hessian:
        L_rest = lam_f * f + (ca.dot(lam_rest, g_rest) if rest_rows.size else 0)
        H_rest_f = _try_expand(ca.Function("rest_hess", [W, P, lam_f, lam_rest], [ca.hessian(L_rest, W)[0]]))
        lam_r = lam_g[rest_rows.tolist()] if rest_rows.size else ca.MX(0, 1)
        H = H + H_rest_f(W, P, lam_f, lam_r)
        hess_lag = ca.Function("nlp_hess_l", [W, P, lam_f, lam_g], [ca.triu(H)],
                               ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
    structured = [f"{p[0].fn.name()} x {p[0].n}" for p in pieces]
    return StructuredDerivatives(jac_g, hess_lag, structured, int(rest_rows.size), native_names, vm_names,
                                 t_compile, time.perf_counter() - t_start)


def check_derivatives(solver: ca.Function, sd: StructuredDerivatives, w: np.ndarray, p: np.ndarray,
                      lam_f: float, lam_g: np.ndarray) -> tuple[float, float]:
    """Largest relative differences of ``sd``'s Jacobian and Hessian from CasADi's own (``solver``
    built without them) at one point: (jacobian, hessian)."""
    def rel(a, b):
        a, b = np.array(ca.DM(a).full()), np.array(ca.DM(b).full())
        return float(np.max(np.abs(a - b)) / max(1.0, np.max(np.abs(b))))

    Jc = solver.get_function("nlp_jac_g")(w, p)
    Jc = Jc[1] if isinstance(Jc, (list, tuple)) else Jc
    Js = sd.jac_g(w, p)[1]
    out = [rel(Js, Jc)]
    if sd.hess_lag is not None:
        Hc = solver.get_function("nlp_hess_l")(w, p, lam_f, lam_g)
        out.append(rel(sd.hess_lag(w, p, lam_f, lam_g), ca.triu(Hc)))
    else:
        out.append(0.0)
    return out[0], out[1]
