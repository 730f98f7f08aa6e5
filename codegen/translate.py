"""Exact translation of SymPy expressions into CasADi SX graphs.

The symbolic layer derives equations of motion with SymPy; this module turns them into CasADi
``SX`` expressions that :mod:`casadi` can differentiate, compile and export.  The translation is
exact: every SymPy node maps to the CasADi operation with the same meaning and the same operand
order; nothing is simplified or approximated.  The one rearrangement is the one SymPy's printers
make too: the negative powers in a product are collected into a single division, ``x*y/z**2``.

Notes
-----
* The tree is walked iteratively (deep sums do not hit the recursion limit) with a memo keyed on
  the SymPy sub-expression, so a shared sub-tree is translated once and becomes one CasADi node.
* With ``cse=True`` a joint :func:`sympy.cse` over all expressions runs first, which also shares
  sub-sums and sub-products that the memo cannot see (``a + b + c`` versus ``a + b + d``).
* Numbers become float constants; ``pi`` and ``E`` their float values; ``oo`` is ``casadi.inf``.
  ``nan``, ``zoo``, ``I``, undefined functions, unsupported functions and symbols missing from
  *symbols* raise :class:`~camber.symbolic.errors.CamberError` with a one-line message.
* ``Piecewise`` becomes nested ``if_else`` (first true condition wins; NaN if none holds and there
  is no ``True`` default), ``Mod`` is SymPy's floor-mod (the sign of the divisor, as Python's
  ``%``), ``Heaviside(x, H0)`` honours ``H0`` (SymPy's default ``1/2``).
"""

from __future__ import annotations

import functools

import casadi
import sympy
from sympy.core.function import AppliedUndef

from camber.symbolic.errors import CamberError

__all__ = ["to_casadi", "count_operations", "count_operations_cse"]

_NAN = float("nan")


def _heaviside(x, h0):  # SymPy always stores H0 (default 1/2) as the second argument
    return casadi.if_else(x > 0, 1, casadi.if_else(x == 0, h0, 0))


def _floor_mod(a, b):
    r = casadi.fmod(a, b)  # has the sign of a: shift by b when the signs differ, as Python's %;
    shift = casadi.logic_and(r != 0, (r < 0) != (b < 0))  # the result has b's sign, even at 0
    return casadi.copysign(casadi.if_else(shift, r + b, r), b)


def _fold(op):
    return lambda *args: functools.reduce(op, args)


_FUNCTIONS = {
    sympy.exp: casadi.exp, sympy.log: casadi.log,
    sympy.sin: casadi.sin, sympy.cos: casadi.cos, sympy.tan: casadi.tan,
    sympy.asin: casadi.asin, sympy.acos: casadi.acos, sympy.atan: casadi.atan,
    sympy.atan2: casadi.atan2,
    sympy.sinh: casadi.sinh, sympy.cosh: casadi.cosh, sympy.tanh: casadi.tanh,
    sympy.asinh: casadi.asinh, sympy.acosh: casadi.acosh, sympy.atanh: casadi.atanh,
    sympy.Abs: casadi.fabs, sympy.sign: casadi.sign,
    sympy.Min: _fold(casadi.fmin), sympy.Max: _fold(casadi.fmax),
    sympy.Heaviside: _heaviside, sympy.floor: casadi.floor, sympy.ceiling: casadi.ceil,
    sympy.Mod: _floor_mod, sympy.erf: casadi.erf,
}
_LOGIC = {
    sympy.Add: _fold(lambda a, b: a + b),
    sympy.Eq: casadi.eq, sympy.Ne: casadi.ne, sympy.Lt: casadi.lt,
    sympy.Le: casadi.le, sympy.Gt: casadi.gt, sympy.Ge: casadi.ge,
    sympy.And: _fold(casadi.logic_and), sympy.Or: _fold(casadi.logic_or),
    sympy.Not: casadi.logic_not, sympy.Xor: _fold(casadi.ne),
    sympy.ITE: casadi.if_else, sympy.Implies: lambda a, b: casadi.logic_or(casadi.logic_not(a), b),
}
_HANDLERS = {**_FUNCTIONS, **_LOGIC}
_SUPPORTED = ", ".join(
    sorted([f.__name__ for f in _FUNCTIONS] + ["Piecewise", "sqrt"], key=str.lower))


def _unsupported(expr) -> CamberError:
    if isinstance(expr, AppliedUndef):
        name, kind = expr.func.__name__, "undefined function"
    else:
        name, kind = type(expr).__name__, "function"
    return CamberError(
        f"cannot translate {kind} '{name}' to CasADi: supported functions are {_SUPPORTED}")


def _is_denominator(factor) -> bool:
    """True for a factor ``b**-n`` (numeric negative exponent): it goes below the fraction bar."""
    return factor.is_Pow and factor.exp.is_Number and factor.exp.is_negative


def _children(expr):
    if isinstance(expr, sympy.Piecewise):
        return [part for pair in expr.args for part in pair]
    if expr.is_Mul:
        return [f.base if _is_denominator(f) else f for f in expr.args]
    if expr.is_Atom:
        return ()
    if expr.is_Pow or type(expr) in _HANDLERS:
        return expr.args
    raise _unsupported(expr)


def _power(base, exponent, exponent_sx):
    """``base**exponent`` with the cheapest exact CasADi operation for a numeric exponent."""
    if exponent == 1:
        return base
    if exponent == 2:
        return base * base
    if exponent == -1:
        return 1 / base
    if exponent == sympy.S.Half:
        return casadi.sqrt(base)
    if exponent == -sympy.S.Half:
        return 1 / casadi.sqrt(base)
    if exponent.is_Integer:
        return casadi.constpow(base, int(exponent))
    if exponent.is_Number:
        return casadi.constpow(base, _number(exponent))
    return casadi.power(base, exponent_sx)


def _number(expr) -> float:
    if expr is sympy.S.NaN or expr is sympy.S.ComplexInfinity:
        raise CamberError(f"cannot translate '{expr}' to CasADi: the expression is undefined there")
    if expr.is_infinite:
        return casadi.inf if expr.is_extended_positive else -casadi.inf
    if expr.is_Rational:
        return expr.p / expr.q  # correctly rounded integer true division
    return float(expr)


def _node(expr, memo, symbols):
    """Translate one node whose children are already in *memo*."""
    if expr.is_Symbol:
        if expr not in symbols:
            raise CamberError(
                f"expression uses symbol '{expr}' that is not a model state, input or parameter")
        return casadi.SX(symbols[expr])
    if expr.is_Number or isinstance(expr, sympy.NumberSymbol):
        return casadi.SX(_number(expr))
    if expr is sympy.true or expr is sympy.false:
        return casadi.SX(1.0 if expr is sympy.true else 0.0)
    if expr.is_Mul:
        num, den = casadi.SX(1.0), None
        for f in expr.args:
            if _is_denominator(f):
                term = _power(memo[f.base], -f.exp, None)
                den = term if den is None else den * term
            else:
                num = memo[f] if num.is_one() else num * memo[f]
        return num if den is None else num / den
    if expr.is_Pow:
        return _power(memo[expr.base], expr.exp, memo[expr.exp])
    if isinstance(expr, sympy.Piecewise):
        out = casadi.SX(_NAN)
        for value, cond in reversed(expr.args):
            out = (memo[value] if cond is sympy.true
                   else casadi.if_else(memo[cond], memo[value], out))
        return out
    if type(expr) in _HANDLERS:
        return _HANDLERS[type(expr)](*(memo[a] for a in expr.args))
    raise _unsupported(expr)


def _translate(root, memo, symbols):
    stack = [root]
    while stack:
        expr = stack[-1]
        if expr in memo:
            stack.pop()
            continue
        pending = [c for c in _children(expr) if c not in memo]
        if pending:
            stack.extend(pending)
            continue
        memo[stack.pop()] = _node(expr, memo, symbols)
    return memo[root]


def _as_list(exprs) -> list:
    if isinstance(exprs, (sympy.Basic, sympy.MatrixBase)) or not hasattr(exprs, "__iter__"):
        exprs = [exprs]
    return [e if isinstance(e, sympy.MatrixBase) else sympy.sympify(e) for e in exprs]


def _elements(exprs):
    for e in exprs:
        yield from (e if isinstance(e, sympy.MatrixBase) else [e])


def to_casadi(exprs, symbols: dict, *, cse: bool = True) -> list[casadi.SX]:
    """Translate SymPy expressions into CasADi SX.

    Parameters
    ----------
    exprs : list of sympy.Expr or sympy.Matrix
        The expressions (a single expression or Matrix is accepted too).
    symbols : dict
        Maps every ``sympy.Symbol`` in *exprs* to a scalar ``casadi.SX`` (e.g. an element of a
        state vector).
    cse : bool, optional
        Apply a joint :func:`sympy.cse` (``order='none'``) first; every replacement is translated
        once and reused.  Default True.

    Returns
    -------
    list of casadi.SX
        One per input, in order; a Matrix gives an SX of the same shape.

    Raises
    ------
    CamberError
        For an unsupported or undefined function, ``nan``/``zoo``, or a symbol not in *symbols*.
    """
    exprs = _as_list(exprs)
    for sym, value in symbols.items():
        if not (isinstance(value, casadi.SX) and value.shape == (1, 1)):
            raise CamberError(f"symbol '{sym}' must map to a scalar casadi.SX, got {value!r}")
    memo: dict = {}
    if cse:
        replacements, exprs = sympy.cse(
            exprs, symbols=sympy.numbered_symbols("_cse", cls=sympy.Dummy), order="none")
        for sym, rhs in replacements:
            memo[sym] = _translate(rhs, memo, symbols)
    out = []
    for e in exprs:
        if not isinstance(e, sympy.MatrixBase):
            out.append(_translate(e, memo, symbols))
        elif 0 in e.shape:
            out.append(casadi.SX(*e.shape))
        else:
            out.append(casadi.vertcat(*[casadi.horzcat(*[_translate(v, memo, symbols) for v in row])
                                        for row in e.tolist()]))
    return out


def count_operations(exprs) -> int:
    """Count the arithmetic and function operations in SymPy expressions.

    Parameters
    ----------
    exprs : list of sympy.Expr or sympy.Matrix
        The expressions; Matrix elements are counted individually.

    Returns
    -------
    int
        Sum of ``sympy.count_ops(e, visual=False)`` over all (element) expressions.
    """
    return sum(int(sympy.count_ops(e, visual=False)) for e in _elements(_as_list(exprs)))


def count_operations_cse(exprs) -> int:
    """Count operations after a joint common-subexpression elimination.

    Parameters
    ----------
    exprs : list of sympy.Expr or sympy.Matrix
        The expressions, eliminated jointly with ``sympy.cse(..., order='none')``.

    Returns
    -------
    int
        Operations in the replacement right-hand sides plus those in the reduced expressions.
    """
    replacements, reduced = sympy.cse(_as_list(exprs), order="none")
    return count_operations([rhs for _, rhs in replacements]) + count_operations(reduced)
