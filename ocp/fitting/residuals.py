"""Residuals of a tyre model against data, with exact Jacobians, evaluated as NumPy arrays.

The model expression of one output (e.g. MF ``Fy0``) is translated to CasADi SX with the fitted
coefficients as symbols, the other coefficients as a second input vector (``fixed_names``; only
values 0 and 1 are built in as constants, which CasADi folds away); CasADi's AD gives the
Jacobian with respect to the fitted coefficients; :mod:`.emit` turns value and Jacobian into
staged, vectorised NumPy code (data-only terms computed once per data set, coefficient-only terms
once per call, the Jacobian part reusing the value part's intermediates).  Data stay NumPy arrays
(passed as inputs, never baked in as constants) and are evaluated in cache-sized chunks; a fit
needs only J^T J and J^T r, summed chunk by chunk (:meth:`ModelResidual.normal`), so the N x n
Jacobian is formed only on request.  The generated code is cached on disk
(``$CAMBER_CACHE_DIR/residual``) keyed by the model's structure (its keys and the zero/one/sign
pattern of the fixed values, :func:`value_pattern`), the output, the fitted names and camber's
source, so a repeated fit, and a fit of another tyre with the same .tir keys, skips SymPy and
CasADi altogether; each entry stores the SHA-256 of its code, which is checked before the code is
executed (a mismatch is treated as a corrupt entry and rebuilt).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Callable, Mapping, Sequence

import casadi as ca
import numpy as np
import sympy as sp

from camber.codegen.translate import to_casadi
from camber.symbolic.errors import CamberError
from camber.symbolic.tyres.base import STANDARD_INPUTS, TyreModel

from .emit import StagedResidual, load_staged, staged_source

__all__ = ["ModelResidual", "CHUNK", "THREADS", "fit_cache_key", "value_pattern"]


def fit_cache_key(*parts) -> str:
    """A key for generated residual code: the parts (model version, options, fixed values ...), the
    source of camber's symbolic, codegen and fitting code, and the CasADi version."""
    h = hashlib.sha256(repr(parts).encode())
    h.update(_source_digest().encode())
    return h.hexdigest()


@lru_cache(maxsize=1)
def _source_digest() -> str:
    import camber.codegen as codegen
    import camber.symbolic as symbolic

    h = hashlib.sha256(ca.__version__.encode())
    for pkg in (symbolic, codegen):
        for f in sorted(Path(pkg.__file__).parent.rglob("*.py")):
            h.update(f.read_bytes())
    h.update(Path(__file__).read_bytes())
    h.update((Path(__file__).parent / "emit.py").read_bytes())
    return h.hexdigest()


def _ident(key: str, output: str, fitted: list) -> str:
    return f"{key}|{output}|{list(fitted)}"


def _store(key: str, output: str, fitted: list, source: str, fixed: list, folded: dict) -> None:
    """Store generated residual code as a signed cache entry (:func:`camber.codegen.cache.store_verified`)."""
    from camber.codegen.cache import store_verified

    try:
        store_verified("residual", _ident(key, output, fitted), {"staged.py": source.encode("utf-8")},
                       info={"fixed": list(fixed), "folded": dict(folded)})
    except OSError:   # best effort: a read-only cache just rebuilds next time
        pass


def _read_entry(key: str, output: str, fitted: list) -> tuple[str, list, dict] | None:
    """(staged source, names of its fixed inputs, {name: value} of the values built in as
    constants) of a verified cache entry (signed manifest, content hashes), else None.  An entry
    that fails verification is reported, deleted and rebuilt: its code is never executed."""
    from camber.codegen.cache import load_verified

    found = load_verified("residual", _ident(key, output, fitted))
    if found is None:
        return None
    files, info = found
    try:
        source, fixed, folded = files["staged.py"].decode("utf-8"), info["fixed"], info["folded"]
    except (KeyError, UnicodeDecodeError, TypeError):
        return None
    if isinstance(fixed, list) and all(isinstance(k, str) for k in fixed) and isinstance(folded, dict):
        return source, fixed, folded
    return None


def value_pattern(v: float) -> str:
    """What of a fixed coefficient's value the generated code depends on: '0' and '1' (kept as
    constants, CasADi folds them away) or the sign of any other value ('+', '-'; an input)."""
    try:
        v = float(v)
    except (TypeError, ValueError):
        return repr(v)
    if v == 0.0 or v == 1.0:
        return repr(v)
    return "+" if v > 0 else ("-" if v < 0 else "nan")


def is_folded(v: float) -> bool:
    """A fixed value built into the generated code as a constant (0 and 1), not passed as input."""
    return float(v) in (0.0, 1.0)

def in_cache(cache_key: str | None, output: str, fitted: Sequence[str]) -> bool:
    """Whether the disk cache holds a valid entry (SHA-256 checked) of generated residual code for
    this key, output and fitted list."""
    if cache_key is None:
        return False
    return _read_entry(cache_key, output, list(fitted)) is not None


CHUNK = 8192   # points per NumPy evaluation (measured on 5*10^4 points: 8192 about 13 % faster than 4096)
THREADS = False   # chunks on os.cpu_count() threads: measured no faster on a loaded 2-core machine


@dataclass
class ModelResidual:
    """y(u, theta) and dy/dtheta of one model output, for the fitted coefficient names.

    Parameters
    ----------
    model : TyreModel
    output : str
        e.g. ``'Fy0'``, ``'Fx'``, ``'Mz'``.
    fitted : sequence of str
        Coefficients to fit (the others keep ``values``).
    values : mapping
        Value of every coefficient (SI): the start for fitted ones, fixed for the rest.
    """

    model: TyreModel | Callable[[], TyreModel]
    output: str
    fitted: Sequence[str]
    values: Mapping[str, float]
    cache_key: str | None = None
    graph: tuple | None = None   # (u, theta, y, names) of a residual this one is a subset of

    def __post_init__(self):
        self.fitted = list(self.fitted)
        self._function = None
        self._bound = None
        self.cache_hit = False
        self.fixed_names: list[str] = []
        self._folded: dict = {}      # fixed coefficients built in as constants (0 or 1)
        if self.cache_key is not None:
            found = _read_entry(self.cache_key, self.output, self.fitted)
            # the code fits these values: the fixed inputs are given, the built-in constants equal
            if found is not None and all(k in self.values and not is_folded(self.values[k]) for k in found[1]) \
                    and all(k in self.values and float(self.values[k]) == v for k, v in found[2].items()):
                try:
                    self._namespace = load_staged(found[0])
                    self.fixed_names = list(found[1])
                    if self._namespace.get("N_FIXED") == len(self.fixed_names):
                        self.cache_hit = True
                        return
                except Exception:  # an entry that does not run: rebuild it
                    pass
        self._build()
        if self.cache_key is not None:
            _store(self.cache_key, self.output, self.fitted, self._source, self.fixed_names, self._folded)

    @property
    def function(self) -> ca.Function:
        """The CasADi Function (u, theta) -> (y, J), fixed coefficients at ``values`` (built on
        demand after a cache hit)."""
        if self._function is None:
            self._build()
        return self._function

    @property
    def fixed_values(self) -> np.ndarray:
        """Values (SI) of the fixed coefficients the generated code takes as inputs (``fixed_names``)."""
        return np.array([float(self.values[k]) for k in self.fixed_names])

    @property
    def has_graph(self) -> bool:
        """Whether this residual's CasADi graph was built in this process (then :meth:`subset` needs
        no SymPy)."""
        return getattr(self, "_graph", None) is not None

    in_cache = staticmethod(lambda cache_key, output, fitted: in_cache(cache_key, output, fitted))

    def subset(self, fitted: Sequence[str], cache_key: str | None = None) -> "ModelResidual":
        """The residual with only ``fitted`` free (the others at ``values``), derived from this one's
        CasADi graph when it has one (no second SymPy translation)."""
        graph = getattr(self, "_graph", None)
        return ModelResidual(self.model, self.output, fitted, self.values, cache_key=cache_key, graph=graph)

    def _build(self) -> None:
        if self.graph is not None:
            u, th_full, p_full, y_full, names, fixed_full, self._folded_parent = self.graph
            self.fixed_names = sorted(set(fixed_full) | {n for n in names if n not in self.fitted
                                                         and not is_folded(self.values[n])})
            self._folded = {**self._folded_parent,
                            **{n: float(self.values[n]) for n in names if n not in self.fitted
                               and is_folded(self.values[n])}}
            th = ca.SX.sym("theta", len(self.fitted))
            p = ca.SX.sym("fixed", len(self.fixed_names))

            def term(n):
                if n in self.fitted:
                    return th[self.fitted.index(n)]
                return float(self.values[n]) if is_folded(self.values[n]) else p[self.fixed_names.index(n)]

            old = ca.vertcat(th_full, p_full)
            new = ca.vertcat(*([term(n) for n in names] + [p[self.fixed_names.index(n)] for n in fixed_full]))
            y = ca.substitute(y_full, old, new) if old.numel() else y_full
            self._finish(u, th, p, y)
            return
        if callable(self.model) and not isinstance(self.model, TyreModel):
            self.model = self.model()
        missing = [k for k in self.fitted if k not in self.model.parameters]
        if missing:
            raise CamberError(f"model '{self.model.name}' has no coefficient {', '.join(missing)} "
                              f"in its '{self.output}' equations")
        u = ca.SX.sym("u", len(STANDARD_INPUTS))
        th = ca.SX.sym("theta", len(self.fitted))
        # fixed values other than 0 and 1 are inputs: the code depends only on value_pattern()
        self.fixed_names = sorted(n for n in self.model.parameters
                                  if n not in self.fitted and not is_folded(self.values[n]))
        self._folded = {n: float(self.values[n]) for n in self.model.parameters
                        if n not in self.fitted and is_folded(self.values[n])}
        p = ca.SX.sym("fixed", len(self.fixed_names))
        symbols = {s: u[i] for i, s in enumerate(STANDARD_INPUTS)}
        for name in self.model.parameters:
            sym = sp.Symbol(name, real=True)
            if name in self.fitted:
                symbols[sym] = th[self.fitted.index(name)]
            elif name in self.fixed_names:
                symbols[sym] = p[self.fixed_names.index(name)]
            else:
                symbols[sym] = ca.SX(float(self.values[name]))
        (y,) = to_casadi([self.model.expression(self.output)], symbols)
        self._graph = (u, th, p, y, list(self.fitted), list(self.fixed_names), dict(self._folded))
        self._finish(u, th, p, y)

    def _finish(self, u, th, p, y) -> None:
        fp = ca.Function(f"residual_{self.output}", [u, th, p], [y, ca.densify(ca.jacobian(y, th))],
                         ["u", "theta", "fixed"], ["y", "J"])
        y_v, J_v = fp(u, th, ca.DM(self.fixed_values))
        self._function = ca.Function(f"residual_{self.output}", [u, th], [y_v, J_v], ["u", "theta"], ["y", "J"])
        self._source = staged_source(fp)
        self._namespace = load_staged(self._source)

    def bind(self, U: np.ndarray) -> StagedResidual:
        """The residual on one 7 x N input matrix (data-only terms computed now, once)."""
        if self._bound is None or self._bound[0] is not U:
            self._bound = (U, StagedResidual(self._namespace, U, CHUNK, THREADS, self.fixed_values))
        return self._bound[1]

    def evaluate(self, U: np.ndarray, theta: np.ndarray, jacobian: bool = True):
        """y (N,) and J (N, n_theta) at the 7 x N input matrix U (the bound data are reused while
        U is the same array object)."""
        b = self.bind(U)
        if jacobian:
            J = b.jacobian(theta)          # the value part only if not just run at this theta
            return b.last_value.copy(), J
        return b.value(theta).copy()

    def normal(self, U: np.ndarray, theta: np.ndarray, r: np.ndarray, rw: np.ndarray | None = None):
        """(W J)^T (W J) and (W J)^T (W r) at ``theta`` without forming J (N x n).

        Parameters
        ----------
        U : numpy.ndarray
            Inputs (7, N), the same array object as in :meth:`evaluate` to reuse the bound data.
        theta : numpy.ndarray
            Fitted coefficients (n,) (SI).
        r : numpy.ndarray
            Residual (N,) at ``theta``, model minus measured, in the output's unit.
        rw : numpy.ndarray, optional
            Per-point weights (N,).

        Returns
        -------
        A : numpy.ndarray
            (n, n).
        g : numpy.ndarray
            (n,).
        """
        return self.bind(U).normal(theta, r, rw)
