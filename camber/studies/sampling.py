"""Sampling of study parameters: full-factorial grids, Monte Carlo and Latin hypercubes.

A study varies named model parameters (SI units, the model's own names: ``k_s`` [N/m], ``m_s``
[kg] ...).  Each is described by one *specification*:

* a list of values, ``[20e3, 25e3, 30e3]``: the grid's axis; Monte Carlo and the Latin
  hypercube draw from the list with equal probability (the hypercube stratifies the draw);
* ``{"uniform": [low, high]}``: uniform on [low, high]; a grid needs ``"n"`` points
  (``{"uniform": [low, high], "n": 5}``: ``linspace(low, high, 5)``);
* ``{"normal": [mean, std]}``: normal distribution (Monte Carlo and the hypercube only; a grid
  refuses it), optionally truncated with ``"min"`` / ``"max"`` (resampled, Monte Carlo; clipped
  quantiles, hypercube).

:func:`case_table` turns ``{name: spec}`` into a :class:`CaseTable` (one row per case).  The
Latin hypercube is camber's own (McKay, Beckman and Conover 1979): for n cases each variable's
[0, 1) range is cut into n equal strata, one point is drawn uniformly inside every stratum, and
the strata are permuted independently per variable; the points are then mapped through each
variable's inverse CDF.  Every draw comes from ``numpy.random.default_rng(seed)``, so a seed gives
the same cases on every machine.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from camber.symbolic.errors import CamberError, canonical_name, one_of

__all__ = ["MODES", "Distribution", "parse_distribution", "grid", "monte_carlo", "latin_hypercube", "case_table",
           "CaseTable", "normal_ppf"]

#: sampling modes (hyphens or underscores)
MODES = ("grid", "monte-carlo", "latin-hypercube")


@dataclass(frozen=True)
class Distribution:
    """One parameter's specification (see the module docstring).

    Attributes
    ----------
    kind : {'values', 'uniform', 'normal'}
    args : tuple of float
        The values (``'values'``), ``(low, high)`` or ``(mean, std)`` [SI].
    n : int or None
        Grid points of a ``'uniform'`` range.
    bounds : tuple of float
        ``(min, max)`` truncation of a normal (``-inf, inf`` when none).
    """

    kind: str
    args: tuple
    n: int | None = None
    bounds: tuple = (-math.inf, math.inf)

    def grid_values(self, name: str) -> np.ndarray:
        """The grid's axis for this parameter."""
        if self.kind == "values":
            return np.asarray(self.args, float)
        if self.kind == "uniform":
            if self.n is None:
                raise CamberError(f"parameter '{name}': a grid needs the number of points of the uniform range "
                                  f"(add n = ..., e.g. {{uniform = [{self.args[0]:g}, {self.args[1]:g}], n = 5}})")
            return np.linspace(self.args[0], self.args[1], self.n)
        raise CamberError(f"parameter '{name}': a grid cannot sample a normal distribution "
                          "(give a list of values or a uniform range with n points)")

    def ppf(self, q: np.ndarray) -> np.ndarray:
        """Inverse CDF: the values at probabilities ``q`` in [0, 1)."""
        q = np.asarray(q, float)
        if self.kind == "values":
            vals = np.asarray(self.args, float)
            return vals[np.minimum((q * vals.size).astype(int), vals.size - 1)]
        if self.kind == "uniform":
            lo, hi = self.args
            return lo + q * (hi - lo)
        mean, std = self.args
        lo, hi = self.bounds
        c_lo = _normal_cdf((lo - mean) / std) if math.isfinite(lo) else 0.0
        c_hi = _normal_cdf((hi - mean) / std) if math.isfinite(hi) else 1.0
        # truncation: map q into the CDF interval of [min, max]; keep strictly inside (0, 1)
        qq = np.clip(c_lo + q * (c_hi - c_lo), 1e-16, 1.0 - 1e-16)
        return mean + std * normal_ppf(qq)

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``n`` independent random values (Monte Carlo)."""
        if self.kind == "values":
            return np.asarray(self.args, float)[rng.integers(0, len(self.args), n)]
        if self.kind == "uniform":
            return rng.uniform(self.args[0], self.args[1], n)
        mean, std = self.args
        lo, hi = self.bounds
        out = rng.normal(mean, std, n)
        for _ in range(1000):            # truncation by rejection: redraw what falls outside
            bad = (out < lo) | (out > hi)
            if not bad.any():
                return out
            out[bad] = rng.normal(mean, std, int(bad.sum()))
        raise CamberError(f"normal({mean:g}, {std:g}) truncated to [{lo:g}, {hi:g}]: almost no probability inside")


def _normal_cdf(z: float) -> float:
    return 0.5 * math.erfc(-z / math.sqrt(2.0))


def normal_ppf(q) -> np.ndarray:
    """Inverse of the standard normal CDF at probabilities ``q`` in (0, 1).

    Acklam's rational approximation (relative error 1.15e-9) refined by one Halley step on
    ``Phi(z) - q`` with ``math.erfc``, which brings it to about 1e-15.  (SciPy's ``ndtri`` without
    SciPy: the core install has none.)
    """
    q = np.asarray(q, float)
    if np.any((q <= 0) | (q >= 1)) or not np.all(np.isfinite(q)):
        raise CamberError("normal_ppf: probabilities must lie strictly between 0 and 1")
    a = (-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02, 1.383577518672690e+02,
         -3.066479806614716e+01, 2.506628277459239e+00)
    b = (-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02, 6.680131188771972e+01,
         -1.328068155288572e+01)
    c = (-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00, -2.549732539343734e+00,
         4.374664141464968e+00, 2.938163982698783e+00)
    d = (7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00, 3.754408661907416e+00)
    lo = 0.02425
    z = np.empty_like(q)
    tail = np.minimum(q, 1 - q)
    t = tail < lo
    r = np.sqrt(-2 * np.log(tail[t]))
    zt = (((((c[0] * r + c[1]) * r + c[2]) * r + c[3]) * r + c[4]) * r + c[5]) / \
         ((((d[0] * r + d[1]) * r + d[2]) * r + d[3]) * r + 1)
    z[t] = np.where(q[t] < 0.5, zt, -zt)
    m = ~t
    s = q[m] - 0.5
    r2 = s * s
    z[m] = (((((a[0] * r2 + a[1]) * r2 + a[2]) * r2 + a[3]) * r2 + a[4]) * r2 + a[5]) * s / \
           (((((b[0] * r2 + b[1]) * r2 + b[2]) * r2 + b[3]) * r2 + b[4]) * r2 + 1)
    # one Halley step: e = Phi(z) - q, u = e sqrt(2 pi) exp(z^2/2), z -= u / (1 + z u / 2)
    erfc = np.frompyfunc(math.erfc, 1, 1)
    e = 0.5 * np.asarray(erfc(-z / math.sqrt(2.0)), float) - q
    u = e * math.sqrt(2 * math.pi) * np.exp(z * z / 2)
    return z - u / (1 + z * u / 2)


def _number(value, where: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise CamberError(f"{where}: expected a number, got {value!r}") from None
    if not math.isfinite(v):
        raise CamberError(f"{where}: expected a finite number, got {value!r}")
    return v


def _pair(value, where: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise CamberError(f"{where}: expected two numbers [a, b], got {value!r}")
    return _number(value[0], where), _number(value[1], where)


def parse_distribution(name: str, spec, context: str = "parameters") -> Distribution:
    """A :class:`Distribution` from a specification (list, ``{"uniform": ...}``, ``{"normal": ...}``).

    Parameters
    ----------
    name : str
        The parameter's name (for messages).
    spec : list or dict or Distribution
    context : str
        Where the specification came from (``"study.toml: [parameters]"``), prefixed to errors.

    Raises
    ------
    CamberError
        One line naming ``context`` and the parameter.
    """
    where = f"{context}: parameter '{name}'"
    if isinstance(spec, Distribution):
        return spec
    if isinstance(spec, np.ndarray):
        spec = spec.tolist()
    if isinstance(spec, (int, float)) and not isinstance(spec, bool):
        spec = [spec]
    if isinstance(spec, (list, tuple)):
        if not spec:
            raise CamberError(f"{where}: the list of values is empty")
        return Distribution("values", tuple(_number(v, where) for v in spec))
    if not isinstance(spec, Mapping):
        raise CamberError(f"{where}: expected a list of values, {{uniform = [low, high]}} or "
                          f"{{normal = [mean, std]}}, got {spec!r}")
    keys = set(spec)
    kinds = keys & {"uniform", "normal", "values"}
    if len(kinds) != 1:
        raise CamberError(f"{where}: give exactly one of 'uniform', 'normal' or 'values', got {sorted(keys)}")
    kind = kinds.pop()
    allowed = {"uniform": {"uniform", "n"}, "normal": {"normal", "min", "max"}, "values": {"values"}}[kind]
    for k in keys - allowed:
        raise one_of(f"key of a {kind} specification", k, sorted(allowed), context=where)
    if kind == "values":
        return parse_distribution(name, list(spec["values"]) if isinstance(spec["values"], (list, tuple)) else
                                  spec["values"], context)
    a, b = _pair(spec[kind], f"{where}: {kind}")
    if kind == "uniform":
        if not b > a:
            raise CamberError(f"{where}: uniform range needs low < high, got [{a:g}, {b:g}]")
        n = None
        if "n" in spec:
            nv = _number(spec["n"], f"{where}: n")
            if nv != int(nv) or nv < 1:
                raise CamberError(f"{where}: n must be a positive integer, got {spec['n']!r}")
            n = int(nv)
        return Distribution("uniform", (a, b), n)
    if not b > 0:
        raise CamberError(f"{where}: normal needs a positive standard deviation, got {b:g}")
    lo = _number(spec["min"], f"{where}: min") if "min" in spec else -math.inf
    hi = _number(spec["max"], f"{where}: max") if "max" in spec else math.inf
    if not hi > lo:
        raise CamberError(f"{where}: normal truncation needs min < max, got [{lo:g}, {hi:g}]")
    return Distribution("normal", (a, b), None, (lo, hi))


@dataclass
class CaseTable:
    """The cases of a study: one row per case, one column per parameter (SI).

    Attributes
    ----------
    names : list of str
        Parameter names (columns).
    values : numpy.ndarray
        ``n_cases x n_parameters`` values [SI].
    mode : str
        How they were sampled (``'grid'``, ``'monte-carlo'``, ``'latin-hypercube'``, ``'given'``).
    seed : int or None
    """

    names: list
    values: np.ndarray
    mode: str = "given"
    seed: int | None = None

    def __len__(self) -> int:
        return int(self.values.shape[0])

    def case(self, i: int) -> dict:
        """``{name: value}`` of case ``i``."""
        return {n: float(v) for n, v in zip(self.names, self.values[i])}

    def column(self, name: str) -> np.ndarray:
        if name not in self.names:
            raise one_of("study parameter", name, self.names, sort=False)
        return self.values[:, self.names.index(name)]


def _distributions(parameters: Mapping, context: str) -> dict[str, Distribution]:
    if not isinstance(parameters, Mapping) or not parameters:
        raise CamberError(f"{context}: give at least one parameter to vary, as {{name: values or distribution}}")
    return {str(k): parse_distribution(str(k), v, context) for k, v in parameters.items()}


def grid(parameters: Mapping, context: str = "parameters") -> CaseTable:
    """Full-factorial grid: every combination of every parameter's axis (the last varies fastest).

    Parameters
    ----------
    parameters : dict
        ``{name: list of values | {"uniform": [low, high], "n": k}}`` [SI].
    """
    dists = _distributions(parameters, context)
    axes = [d.grid_values(n) for n, d in dists.items()]
    values = np.array(list(itertools.product(*axes)), float).reshape(-1, len(axes))
    return CaseTable(list(dists), values, "grid")


def _count(n, mode: str) -> int:
    if n is None:
        raise CamberError(f"sampling '{mode}': give the number of cases (n = ...)")
    try:
        nv = float(n)
    except (TypeError, ValueError):
        raise CamberError(f"sampling '{mode}': the number of cases must be a positive integer, got {n!r}") from None
    if not math.isfinite(nv) or nv != int(nv) or nv < 1:
        raise CamberError(f"sampling '{mode}': the number of cases must be a positive integer, got {n!r}")
    return int(nv)


def monte_carlo(parameters: Mapping, n: int, seed: int | None = 0, context: str = "parameters") -> CaseTable:
    """``n`` independent random cases (each parameter drawn from its distribution; seeded).

    Parameters
    ----------
    parameters : dict
        ``{name: list | {"uniform": [low, high]} | {"normal": [mean, std]}}`` [SI].
    n : int
        Number of cases.
    seed : int, optional
        Seed of ``numpy.random.default_rng``; the parameters are drawn in the order given.
    """
    n = _count(n, "monte-carlo")
    dists = _distributions(parameters, context)
    rng = np.random.default_rng(seed)
    values = np.column_stack([d.draw(rng, n) for d in dists.values()])
    return CaseTable(list(dists), values, "monte-carlo", seed)


def latin_hypercube(parameters: Mapping, n: int, seed: int | None = 0, context: str = "parameters") -> CaseTable:
    """``n`` cases of a Latin hypercube (McKay et al. 1979): every parameter's probability range
    is cut into ``n`` equal strata and each stratum holds exactly one case.

    ``q_ij = (pi_j(i) + U_ij) / n`` with ``pi_j`` an independent random permutation of 0..n-1 per
    parameter and ``U_ij`` uniform on [0, 1); the value is the inverse CDF of ``q_ij``
    (:meth:`Distribution.ppf`).

    Parameters
    ----------
    parameters : dict
        As for :func:`monte_carlo`.
    n : int
    seed : int, optional
    """
    n = _count(n, "latin-hypercube")
    dists = _distributions(parameters, context)
    rng = np.random.default_rng(seed)
    cols = []
    for d in dists.values():
        q = (rng.permutation(n) + rng.uniform(0.0, 1.0, n)) / n
        cols.append(d.ppf(q))
    return CaseTable(list(dists), np.column_stack(cols), "latin-hypercube", seed)


def case_table(parameters, mode: str = "grid", n: int | None = None, seed: int | None = 0,
               context: str = "parameters") -> CaseTable:
    """The cases of a study.

    Parameters
    ----------
    parameters : dict or CaseTable
        ``{name: specification}`` (see the module docstring), or a ready table (returned as is).
    mode : {'grid', 'monte-carlo', 'latin-hypercube'}
        Hyphens or underscores.
    n : int, optional
        Number of cases (Monte Carlo and hypercube).
    seed : int, optional
    context : str
        Prefix of error messages (a study file's name and table).
    """
    if isinstance(parameters, CaseTable):
        return parameters
    mode = canonical_name(mode, MODES) if isinstance(mode, str) else mode
    if mode == "grid":
        if n is not None:
            raise CamberError(f"sampling 'grid': the number of cases follows from the axes; do not give n (got {n})")
        return grid(parameters, context)
    if mode == "monte-carlo":
        return monte_carlo(parameters, n, seed, context)
    if mode == "latin-hypercube":
        return latin_hypercube(parameters, n, seed, context)
    raise one_of("sampling mode", str(mode), MODES, sort=False)


def given_cases(names: Sequence[str], values) -> CaseTable:
    """A :class:`CaseTable` of explicit rows (``values``: n_cases x len(names), SI)."""
    arr = np.atleast_2d(np.asarray(values, float))
    if arr.shape[1] != len(names):
        raise CamberError(f"cases: {arr.shape[1]} columns for {len(names)} parameters ({', '.join(names)})")
    return CaseTable(list(names), arr, "given")
