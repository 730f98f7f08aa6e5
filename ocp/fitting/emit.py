"""A residual and its Jacobian as staged, vectorised NumPy code (the fitter's hot path).

:func:`camber.codegen.numpy_emit.numpy_function` turns a CasADi function into one NumPy function
that recomputes everything at every call.  In a fit the data never change and the coefficients
are a handful of scalars, so the same instruction list is split here by what each value depends
on (after renaming CasADi's reused work slots to single assignments):

* ``data`` -- inputs only (e.g. dfz, |gamma|, the pressure increment, Jacobian columns of terms
  linear in a coefficient): computed once per data set by ``prepare`` and kept;
* ``theta`` -- coefficients only (e.g. C D products): computed once per call as scalars;
* ``value`` -- the rest needed by the model output y;
* ``jacobian`` -- the rest needed only by dy/dtheta.

``value(...)`` evaluates y and stores the intermediates the Jacobian part reads; ``jacobian(...)``
continues from them.  A trial point of Levenberg-Marquardt therefore costs the ``value`` part
alone, and the Jacobian at an accepted point costs only the ``jacobian`` part.

The emitted source is plain text (cached on disk with its SHA-256 by :mod:`.residuals`).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from camber.codegen.numpy_emit import BINARY as _BINARY, NAMES as _NAMES, UNARY as _UNARY
from camber.symbolic.errors import CamberError

__all__ = ["StagedResidual", "staged_source", "load_staged"]


def staged_source(f: ca.Function) -> str:
    """Source of the staged NumPy functions of ``f: (u, theta[, fixed]) -> (y (1x1), J (1 x n))``.

    A third input holds the fixed coefficients: values, not constants, so the code does not
    depend on them (terms of data and fixed values are computed once per data set, terms of
    fixed values and coefficients once per call).  Defines ``prepare(U, P)``,
    ``scalars(theta, P)``, ``value(D, U, S) -> (y, store)`` and ``jacobian(D, U, S, store)``
    plus the constants ``N_DATA``, ``N_STORE``, ``N_THETA``, ``N_FIXED`` and the
    Jacobian layout ``J_DATA`` (entries computed in ``prepare``), ``J_CONST``, ``J_THETA``,
    ``J_MIXED``.
    """
    if not f.is_a("SXFunction"):
        f = f.expand()
    n_theta = f.nnz_in(1)
    n_fixed = f.nnz_in(2) if f.n_in() > 2 else 0
    # --- single assignment ---------------------------------------------------------------------
    slot = {}                    # work slot -> current variable id
    expr = []                    # variable id -> (op, args(ids) or const/input index)
    kind = []                    # 'const', 'data', 'theta', 'mixed'
    outputs = {0: {}, 1: {}}     # output index -> {nonzero: variable id}
    jac_sp = f.sparsity_out(1)
    jac_rows, jac_cols = jac_sp.get_triplet()
    jac_dense = [int(c) * jac_sp.size1() + int(r) for r, c in zip(jac_rows, jac_cols)]

    def new(op, args, k):
        expr.append((op, args))
        kind.append(k)
        return len(expr) - 1

    def join(ids):
        ks = {kind[i] for i in ids}
        if "mixed" in ks or ("data" in ks and "theta" in ks):
            return "mixed"
        if "data" in ks:
            return "data"        # data and fixed values: computed once per data set
        if "theta" in ks:
            return "theta"
        if "fixed" in ks:
            return "fixed"       # fixed values only: once per data set and once per call
        return "theta"           # constants folded once per call

    for k in range(f.n_instructions()):
        op = _NAMES.get(f.instruction_id(k), str(f.instruction_id(k)))
        ins, outs = f.instruction_input(k), f.instruction_output(k)
        if op == "OP_INPUT":
            slot[outs[0]] = new("input", (int(ins[0]), int(ins[1])), ("data", "theta", "fixed")[int(ins[0])])
        elif op == "OP_OUTPUT":
            outputs[int(outs[0])][int(outs[1])] = slot[ins[0]]
        elif op == "OP_CONST":
            slot[outs[0]] = new("const", float(f.instruction_constant(k)), "const")
        elif op in _UNARY or op in _BINARY:
            args = tuple(slot[i] for i in ins)
            slot[outs[0]] = new(op, args, join(args))
        else:
            raise CamberError(f"staged residual: CasADi operation {op} of '{f.name()}' has no NumPy form")

    def ancestors(roots):
        seen, stack = set(), list(roots)
        while stack:
            v = stack.pop()
            if v in seen:
                continue
            seen.add(v)
            op, args = expr[v]
            if op not in ("input", "const"):
                stack.extend(args)
        return seen

    y_id = outputs[0][0]
    j_ids = outputs[1]
    need_y = ancestors([y_id])
    need_j = ancestors(list(j_ids.values()))
    value_nodes = sorted(v for v in need_y if kind[v] == "mixed")
    jac_nodes = sorted(v for v in need_j if kind[v] == "mixed" and v not in need_y)
    used_by = {}
    for v in range(len(expr)):
        op, args = expr[v]
        if op not in ("input", "const"):
            for a in args:
                used_by.setdefault(a, set()).add(v)

    # data-only values read by a mixed node, or Jacobian entries that are data-only
    mixed = set(value_nodes) | set(jac_nodes)
    data_needed = sorted(v for v in range(len(expr)) if kind[v] == "data"
                         and ((expr[v][0] != "input" and used_by.get(v, set()) & mixed)
                              or v in j_ids.values() or v == y_id))
    data_index = {v: i for i, v in enumerate(data_needed)}
    theta_needed = sorted(v for v in range(len(expr)) if kind[v] in ("theta", "fixed")
                          and (used_by.get(v, set()) & mixed or v in j_ids.values() or v == y_id))
    store = sorted(v for v in value_nodes if used_by.get(v, set()) & set(jac_nodes) or v in j_ids.values())
    store_index = {v: i for i, v in enumerate(store)}

    def ref(v, where):
        """How stage ``where`` reads variable v."""
        op, args = expr[v]
        k = kind[v]
        if op == "const":
            return repr(float(args))
        if op == "input" and args[0] == 0:
            return f"U[{args[1]}]"
        if k == "fixed" and where == "prepare":
            return f"f{v}"
        if k in ("theta", "fixed"):
            return f"S[{theta_needed.index(v)}]" if where != "theta" else f"t{v}"
        if k == "data":
            if where == "prepare":
                return f"d{v}" if op != "input" else f"U[{args[1]}]"
            return f"D[{data_index[v]}]"
        if where == "jacobian" and v in store_index:
            return f"store[{store_index[v]}]"
        return f"m{v}"

    def line(v, where, name):
        op, args = expr[v]
        if op == "input":
            return f"    {name} = {'theta' if args[0] == 1 else 'P'}[{args[1]}]"
        template = _UNARY.get(op) or _BINARY[op]
        return f"    {name} = " + template.format(*(ref(a, where) for a in args))

    src = ["import numpy as np", "", f"N_THETA = {n_theta}", f"N_FIXED = {n_fixed}"]
    # prepare: data-only nodes (all data nodes that are ancestors of needed ones)
    data_all = sorted(v for v in ancestors(data_needed) if kind[v] == "data" and expr[v][0] != "input")
    fixed_prep = sorted(v for v in ancestors(data_all) if kind[v] == "fixed")
    src += ["", "def prepare(U, P=None):", "    D = [None] * N_DATA"]
    for v in fixed_prep:
        src.append(line(v, "prepare", f"f{v}"))
    for v in data_all:
        src.append(line(v, "prepare", f"d{v}"))
        if v in data_index:
            src.append(f"    D[{data_index[v]}] = np.array(np.broadcast_to(d{v}, (U.shape[1],)))")
    src.append("    return D")
    # scalars: theta-only nodes
    theta_all = sorted(v for v in ancestors(theta_needed) if kind[v] in ("theta", "fixed"))
    src += ["", "def scalars(theta, P=None):"]
    for v in theta_all:
        src.append(line(v, "theta", f"t{v}"))
    src.append("    return [" + ", ".join(f"t{v}" for v in theta_needed) + "]")
    # value part
    src += ["", "def value(D, U, S):"]
    for v in value_nodes:
        src.append(line(v, "value", f"m{v}"))
    src.append(f"    return {ref(y_id, 'value')}, [" + ", ".join(f"m{v}" for v in store) + "]")
    # jacobian part: returns the mixed entries
    j_mixed = [(nz, v) for nz, v in sorted(j_ids.items()) if kind[v] == "mixed"]
    src += ["", "def jacobian(D, U, S, store):"]
    for v in jac_nodes:
        src.append(line(v, "jacobian", f"m{v}"))
    src.append("    return [" + ", ".join(ref(v, "jacobian") for _, v in j_mixed) + "]")
    cols = {nz: jac_dense[nz] // jac_sp.size1() for nz in j_ids}   # nonzero -> theta column
    src += ["", f"N_DATA = {len(data_needed)}", f"N_STORE = {len(store)}",
            f"Y_KIND = {kind[y_id]!r}",
            f"Y_REF = {ref(y_id, 'value')!r}",
            "J_DATA = " + repr([(cols[nz], data_index[v]) for nz, v in sorted(j_ids.items()) if kind[v] == "data"]),
            "J_CONST = " + repr([(cols[nz], float(expr[v][1])) for nz, v in sorted(j_ids.items())
                                 if kind[v] == "const"]),
            "J_THETA = " + repr([(cols[nz], theta_needed.index(v)) for nz, v in sorted(j_ids.items())
                                 if kind[v] in ("theta", "fixed")]),
            "J_MIXED = " + repr([cols[nz] for nz, _ in j_mixed])]
    return "\n".join(src) + "\n"


_POOL: list = []


def _pool():
    """The shared thread pool (``os.cpu_count()`` workers), or None on one core."""
    import os
    from concurrent.futures import ThreadPoolExecutor

    workers = os.cpu_count() or 1
    if workers < 2:
        return None
    if not _POOL:
        _POOL.append(ThreadPoolExecutor(max_workers=workers, thread_name_prefix="camber-fit"))
    return _POOL[0]


_LOADED: dict = {}     # sha256 of source -> namespace (compiling 300 lines costs ~10-20 ms)


def load_staged(source: str) -> dict:
    """Execute staged source; returns its namespace (with the source as ``SOURCE``).
    Namespaces are reused within the process (they hold only functions and constants), and the
    compiled code is kept in the disk cache (:func:`_compiled`)."""
    import hashlib

    key = hashlib.sha256(source.encode()).hexdigest()
    if key not in _LOADED:
        namespace: dict = {}
        with np.errstate(all="ignore"):
            exec(_compiled(source, key), namespace)
        namespace["SOURCE"] = source
        if len(_LOADED) > 256:
            _LOADED.clear()
        _LOADED[key] = namespace
    return _LOADED[key]


def _compiled(source: str, key: str):
    """Python's code object of ``source`` (whose SHA-256 is ``key``): compiling 300-600 lines costs
    10-30 ms, so the marshal data are kept in the disk cache for this Python version as a signed,
    hash-checked entry (:func:`camber.codegen.cache.store_verified`); an entry that fails the check
    is deleted and the source recompiled, so planted byte code is never executed.  The cache is best
    effort (a read-only or missing directory just compiles)."""
    import marshal
    import sys

    ident = f"{key}|{sys.implementation.cache_tag}"
    try:
        from camber.codegen.cache import load_verified

        found = load_verified("residual-code", ident)
        if found is not None and "code.bin" in found[0]:
            return marshal.loads(found[0]["code.bin"])
    except (OSError, ValueError, EOFError, TypeError):
        pass
    code = compile(source, "<staged residual>", "exec")
    try:
        from camber.codegen.cache import store_verified

        store_verified("residual-code", ident, {"code.bin": marshal.dumps(code)})
    except (OSError, ValueError):
        pass
    return code


def _fold_where(source: str, cond: str, value: bool) -> str:
    """Replace ``np.where(cond, X, 0.0)`` (X a plain name or reference) by X or 0.0."""
    import re

    pattern = re.compile(r"np\.where\(" + re.escape(cond) + r", ([A-Za-z_][A-Za-z0-9_]*(?:\[\d+\])?), 0\.0\)")
    return pattern.sub((lambda m: m.group(1)) if value else (lambda m: "0.0"), source)


class StagedResidual:
    """Evaluate staged code on one data set: ``value(theta)`` and ``jacobian(theta)``.

    Parameters
    ----------
    namespace : dict
        From :func:`load_staged`.
    U : numpy.ndarray
        Inputs (7, N).
    chunk : int
        Points per vectorised evaluation.
    fixed : numpy.ndarray, optional
        Values of the Function's third input (the fixed coefficients, SI), if it has one.
    threads : bool
        Evaluate the chunks on a pool of ``os.cpu_count()`` threads (NumPy releases the GIL in
        its ufuncs); the results do not depend on it.
    """

    def __init__(self, namespace: dict, U: np.ndarray, chunk: int = 4096, threads: bool = True,
                 fixed: np.ndarray | None = None):
        self.ns = namespace
        self.threads = threads
        self.P = np.zeros(0) if fixed is None else np.asarray(fixed, float).ravel()
        if self.P.size != namespace.get("N_FIXED", 0):
            raise CamberError(f"staged residual: {namespace.get('N_FIXED', 0)} fixed values expected, "
                              f"got {self.P.size}")
        self.U = np.ascontiguousarray(U, float)
        self.N = self.U.shape[1]
        self.chunk = chunk
        self.n_theta = namespace["N_THETA"]
        with np.errstate(all="ignore"):
            self.D = namespace["prepare"](self.U, self.P) if namespace["N_DATA"] else []
        self.D = [np.ascontiguousarray(np.broadcast_to(d, (self.N,))) for d in self.D]
        self.store: list = []
        # specialise on the data: a selection by a condition that holds (or fails) at every point
        # is the selected value (or zero), e.g. max(0, Fz) with every Fz > 0
        source = namespace.get("SOURCE")
        if source is not None:
            special = source
            for i, d in enumerate(self.D):
                if d.dtype == bool and (d.all() or not d.any()):
                    special = _fold_where(special, f"D[{i}]", bool(d.all()))
            if special != source:
                with np.errstate(all="ignore"):
                    self.ns = load_staged(special)
        self._theta = None
        self._y = None
        ns = self.ns
        covered = [c for c, _ in ns["J_DATA"]] + [c for c, _ in ns["J_CONST"]] + [c for c, _ in ns["J_THETA"]] \
            + list(ns["J_MIXED"])
        self._complete = sorted(covered) == list(range(self.n_theta))

    def _spans(self) -> list[tuple[int, int]]:
        return [(s, min(s + self.chunk, self.N)) for s in range(0, self.N, self.chunk)]

    def _map(self, fn, items: list) -> list:
        """``[fn(i) for i in items]``, on the thread pool when there is more than one item (NumPy
        releases the GIL inside its ufuncs, so chunks run concurrently)."""
        pool = _pool() if self.threads and len(items) > 1 else None
        if pool is None:
            return [fn(i) for i in items]
        return list(pool.map(fn, items))

    def value(self, theta: np.ndarray) -> np.ndarray:
        """y (N,) at ``theta``; keeps the intermediates for :meth:`jacobian` at the same theta."""
        theta = np.array(theta, float)
        ns = self.ns
        with np.errstate(all="ignore"):
            S = ns["scalars"](theta, self.P)
            y = np.empty(self.N)

            def run(span):
                s, e = span
                with np.errstate(all="ignore"):
                    y[s:e], kept = ns["value"]([d[s:e] for d in self.D], self.U[:, s:e], S)
                return kept

            self.store = self._map(run, self._spans())
        self._theta, self._y = theta, y
        return y

    @property
    def last_value(self) -> np.ndarray | None:
        """y of the last :meth:`value` call."""
        return self._y

    def _ensure_value(self, theta: np.ndarray) -> np.ndarray:
        theta = np.array(theta, float)
        if self._theta is None or not np.array_equal(theta, self._theta):
            self.value(theta)
        return theta

    def _fill(self, Jt: np.ndarray, S: list, c: int, s: int, e: int) -> None:
        """Rows of Jt (n_theta, e - s) = dy/dtheta of chunk c (points s:e)."""
        ns = self.ns
        for col, i in ns["J_DATA"]:
            Jt[col] = self.D[i][s:e]
        for col, v in ns["J_CONST"]:
            Jt[col] = v
        for col, i in ns["J_THETA"]:
            Jt[col] = S[i]
        cols = ns["J_MIXED"]
        if cols:
            with np.errstate(all="ignore"):
                out = ns["jacobian"]([d[s:e] for d in self.D], self.U[:, s:e], S, self.store[c])
            for col, v in zip(cols, out):
                Jt[col] = v

    def jacobian(self, theta: np.ndarray) -> np.ndarray:
        """dy/dtheta (N, n_theta) at ``theta`` (the value part is run first unless it was just
        run at this theta)."""
        theta = self._ensure_value(theta)
        # row per coefficient: contiguous writes; every entry is written when the layout covers all
        Jt = (np.empty if self._complete else np.zeros)((self.n_theta, self.N))
        with np.errstate(all="ignore"):
            S = self.ns["scalars"](theta, self.P)
        spans = self._spans()
        self._map(lambda c: self._fill(Jt[:, spans[c][0]:spans[c][1]], S, c, *spans[c]), list(range(len(spans))))
        return Jt.T

    def normal(self, theta: np.ndarray, r: np.ndarray, rw: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Normal equations of the weighted residual without forming the N x n Jacobian.

        Parameters
        ----------
        theta : numpy.ndarray
            Coefficients (n_theta,) (the value part is run first unless it was just run here).
        r : numpy.ndarray
            Residual (N,) at ``theta`` in the model output's units (e.g. y - measured).
        rw : numpy.ndarray, optional
            Per-point weights (N,) (default 1).

        Returns
        -------
        A, g : numpy.ndarray
            (W J)^T (W J) (n_theta, n_theta) and (W J)^T (W r) (n_theta,), W = diag(rw), summed
            chunk by chunk (each chunk's Jacobian block lives in cache-sized scratch only).
        """
        theta = self._ensure_value(theta)
        with np.errstate(all="ignore"):
            S = self.ns["scalars"](theta, self.P)
        spans = self._spans()
        n = self.n_theta
        r = np.asarray(r, float)

        def part(c):
            s, e = spans[c]
            Jt = (np.empty if self._complete else np.zeros)((n, e - s))
            self._fill(Jt, S, c, s, e)
            rc = r[s:e]
            if rw is not None:
                Jt *= rw[s:e]
                rc = rw[s:e] * rc
            return Jt @ Jt.T, Jt @ rc

        parts = self._map(part, list(range(len(spans))))
        A = np.zeros((n, n))
        g = np.zeros(n)
        for a_, g_ in parts:
            A += a_
            g += g_
        return A, g
