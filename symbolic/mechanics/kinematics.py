"""Time derivatives by the chain rule, on plain SymPy symbols.

camber writes every coordinate ``q`` as a plain real :class:`sympy.Symbol` (not a function of
time) and gives it a rate symbol ``dot(q)``; a second application gives the acceleration symbol.
A total time derivative is then the chain rule over those pairs,

    d/dt f(q, q') = (df/dq) q' + (df/dq') q'',

which is what Lagrange's equations and the accelerations of points need, without the
``Derivative`` objects (and their cost) of :func:`sympy.physics.vector.dynamicsymbols`.

Naming follows SymPy's printing modifiers, so ``dot(Symbol('z_s'))`` is ``zdot_s`` and prints in
LaTeX as :math:`\\dot{z}_{s}`; ``dot(Symbol('theta'))`` is ``thetadot``.
"""

from __future__ import annotations

from typing import Iterable, Sequence

import sympy as sp

__all__ = ["dot", "time_derivative", "skew", "cross", "jacobian"]

_RATE: dict[sp.Symbol, sp.Symbol] = {}


def dot(symbol: sp.Symbol) -> sp.Symbol:
    """Return the rate symbol d(symbol)/dt (same every call).

    Parameters
    ----------
    symbol : sympy.Symbol
        A coordinate, speed or input.

    Returns
    -------
    sympy.Symbol
        A real symbol named with SymPy's ``dot``/``ddot`` modifier before the first subscript.
    """
    if symbol in _RATE:
        return _RATE[symbol]
    name = symbol.name
    head, sep, tail = name.partition("_")
    if head.endswith("ddot"):
        raise ValueError(f"no third derivative symbol for '{name}'")
    if head.endswith("dot") and not head.endswith("ddot"):
        new_head = head[: -len("dot")] + "ddot"
    else:
        new_head = head + "dot"
    rate = sp.Symbol(new_head + sep + tail, real=True)
    _RATE[symbol] = rate
    return rate


def time_derivative(expr, pairs: Iterable[tuple[sp.Symbol, sp.Expr]]):
    """Total time derivative of ``expr`` by the chain rule.

    Parameters
    ----------
    expr : sympy expression or Matrix
    pairs : iterable of (symbol, rate)
        Each symbol the expression depends on in time with its rate expression, e.g.
        ``[(q, dot(q)), (dot(q), dot(dot(q)))]`` or, with kinematic equations, ``(q, N u)``.

    Returns
    -------
    same type as ``expr``
    """
    expr = sp.sympify(expr)
    result = sp.S.Zero if not isinstance(expr, sp.MatrixBase) else sp.zeros(*expr.shape)
    for symbol, rate in pairs:
        if rate == 0:
            continue
        d = expr.diff(symbol)
        result = result + d * rate
    return result


def skew(v: sp.Matrix) -> sp.Matrix:
    """Skew-symmetric matrix with ``skew(a) @ b == a x b``."""
    return sp.Matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def cross(a: sp.Matrix, b: sp.Matrix) -> sp.Matrix:
    """Cross product of two 3-vectors given in the same frame's coordinates."""
    return sp.Matrix([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def jacobian(vec: sp.Matrix, symbols: Sequence[sp.Symbol]) -> sp.Matrix:
    """Jacobian d(vec)/d(symbols), rows = elements of vec."""
    return sp.Matrix(vec).jacobian(list(symbols))
