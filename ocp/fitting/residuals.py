"""Residuals of a tyre model against data, with exact Jacobians, evaluated as NumPy arrays.

The model expression of one output (e.g. MF ``Fy0``) is translated to CasADi SX with the fitted
coefficients as symbols and every other coefficient folded in as a number; CasADi's AD gives the
Jacobian with respect to the fitted coefficients; :mod:`.emit` turns value and Jacobian into
staged, vectorised NumPy code (data-only terms computed once per data set, coefficient-only terms
once per call, the Jacobian part reusing the value part's intermediates).  Data stay NumPy arrays
(passed as inputs, never baked in as constants) and are evaluated in cache-sized chunks.  The
generated code is cached on disk (``$CAMBER_CACHE_DIR/residual``) keyed by the model, the fixed
coefficient values and camber's source, so a repeated fit skips SymPy and CasADi altogether; each
entry stores the SHA-256 of its code, which is checked before the code is executed (a mismatch is
treated as a corrupt entry and rebuilt).
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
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

__all__ = ["ModelResidual", "CHUNK", "fit_cache_key"]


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


def _entry(key: str, output: str, fitted: list) -> Path:
    from camber.codegen.cache import cache_dir

    digest = hashlib.sha256(f"{key}|{output}|{fitted}".encode()).hexdigest()[:32]
    return cache_dir() / "residual" / f"{digest}.json"


def _store(path: Path, payload: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        json.dump(payload, fh)
    os.replace(tmp, path)


def _digest(source: str) -> str:
    return hashlib.sha256(source.encode()).hexdigest()


def _read_entry(path: Path) -> str | None:
    """The staged source of a cache entry if its SHA-256 matches, else None."""
    try:
        payload = json.loads(path.read_text())
        source = payload["staged"]
        if isinstance(source, str) and payload.get("sha256") == _digest(source):
            return source
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return None

CHUNK = 8192   # points per NumPy evaluation (measured on 5*10^4 points: 8192 about 13 % faster than 4096)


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
        if self.cache_key is not None:
            entry = _entry(self.cache_key, self.output, self.fitted)
            source = _read_entry(entry) if entry.exists() else None
            if source is not None:
                try:
                    self._namespace = load_staged(source)
                    self.cache_hit = True
                    return
                except Exception:  # an entry that does not run: rebuild it
                    pass
        self._build()
        if self.cache_key is not None:
            _store(_entry(self.cache_key, self.output, self.fitted),
                   {"staged": self._source, "sha256": _digest(self._source)})

    @property
    def function(self) -> ca.Function:
        """The CasADi Function (u, theta) -> (y, J) (built on demand after a cache hit)."""
        if self._function is None:
            self._build()
        return self._function

    def subset(self, fitted: Sequence[str], cache_key: str | None = None) -> "ModelResidual":
        """The residual with only ``fitted`` free (the others at ``values``), derived from this one's
        CasADi graph when it has one (no second SymPy translation)."""
        graph = getattr(self, "_graph", None)
        return ModelResidual(self.model, self.output, fitted, self.values, cache_key=cache_key, graph=graph)

    def _build(self) -> None:
        if self.graph is not None:
            u, th_full, y_full, names = self.graph
            th = ca.SX.sym("theta", len(self.fitted))
            values = ca.vertcat(*[th[self.fitted.index(n)] if n in self.fitted else float(self.values[n])
                                  for n in names])
            y = ca.substitute(y_full, th_full, values)
            self._finish(u, th, y)
            return
        if callable(self.model) and not isinstance(self.model, TyreModel):
            self.model = self.model()
        missing = [k for k in self.fitted if k not in self.model.parameters]
        if missing:
            raise CamberError(f"model '{self.model.name}' has no coefficient {', '.join(missing)} "
                              f"in its '{self.output}' equations")
        u = ca.SX.sym("u", len(STANDARD_INPUTS))
        th = ca.SX.sym("theta", len(self.fitted))
        symbols = {s: u[i] for i, s in enumerate(STANDARD_INPUTS)}
        for name in self.model.parameters:
            sym = sp.Symbol(name, real=True)
            symbols[sym] = th[self.fitted.index(name)] if name in self.fitted else ca.SX(float(self.values[name]))
        (y,) = to_casadi([self.model.expression(self.output)], symbols)
        self._graph = (u, th, y, list(self.fitted))
        self._finish(u, th, y)

    def _finish(self, u, th, y) -> None:
        self._function = ca.Function(f"residual_{self.output}", [u, th], [y, ca.densify(ca.jacobian(y, th))],
                                     ["u", "theta"], ["y", "J"])
        self._source = staged_source(self._function)
        self._namespace = load_staged(self._source)

    def bind(self, U: np.ndarray) -> StagedResidual:
        """The residual on one 7 x N input matrix (data-only terms computed now, once)."""
        if self._bound is None or self._bound[0] is not U:
            self._bound = (U, StagedResidual(self._namespace, U, CHUNK))
        return self._bound[1]

    def evaluate(self, U: np.ndarray, theta: np.ndarray, jacobian: bool = True):
        """y (N,) and J (N, n_theta) at the 7 x N input matrix U (the bound data are reused while
        U is the same array object)."""
        b = self.bind(U)
        if jacobian:
            J = b.jacobian(theta)          # the value part only if not just run at this theta
            return b.last_value.copy(), J
        return b.value(theta).copy()
