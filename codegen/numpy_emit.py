"""NumPy code from a CasADi SX Function: its instruction list, vectorised over data points.

CasADi builds exact derivatives (forward/reverse AD on the SX graph) in milliseconds, but its
virtual machine evaluates one point at a time, and moving long arrays between NumPy and CasADi
matrices is slow.  :func:`numpy_function` walks a Function's algorithm once and writes an
equivalent Python function in which every work variable is a NumPy array over N points, so a
residual and its Jacobian over 10^4-10^5 measurements cost a few hundred vectorised NumPy
operations and never cross the Python/CasADi boundary.

The emitted function takes, for each CasADi input, either an array of shape (n_in, N) (one column
per point) or a vector of length n_in (shared by all points, e.g. coefficients), and returns a
list of dense arrays of shape (n_out, N) — one per CasADi output.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from camber.symbolic.errors import CamberError

__all__ = ["numpy_function", "UNARY", "BINARY", "NAMES"]

#: NumPy templates of CasADi's unary operations, by operation name
UNARY = {
    "OP_ASSIGN": "{0}", "OP_NEG": "-{0}", "OP_EXP": "np.exp({0})", "OP_LOG": "np.log({0})",
    "OP_SQRT": "np.sqrt({0})", "OP_SQ": "{0}*{0}", "OP_TWICE": "2.0*{0}", "OP_SIN": "np.sin({0})",
    "OP_COS": "np.cos({0})", "OP_TAN": "np.tan({0})", "OP_ASIN": "np.arcsin({0})", "OP_ACOS": "np.arccos({0})",
    "OP_ATAN": "np.arctan({0})", "OP_NOT": "np.logical_not({0})", "OP_FLOOR": "np.floor({0})",
    "OP_CEIL": "np.ceil({0})", "OP_FABS": "np.abs({0})", "OP_SIGN": "np.sign({0})", "OP_INV": "1.0/{0}",
    "OP_SINH": "np.sinh({0})", "OP_COSH": "np.cosh({0})", "OP_TANH": "np.tanh({0})",
    "OP_ASINH": "np.arcsinh({0})", "OP_ACOSH": "np.arccosh({0})", "OP_ATANH": "np.arctanh({0})",
    "OP_LOG1P": "np.log1p({0})", "OP_EXPM1": "np.expm1({0})",
}
#: NumPy templates of CasADi's binary operations, by operation name
BINARY = {
    "OP_ADD": "{0} + {1}", "OP_SUB": "{0} - {1}", "OP_MUL": "{0}*{1}", "OP_DIV": "{0}/{1}",
    "OP_POW": "np.power({0}, {1})", "OP_CONSTPOW": "np.power({0}, {1})", "OP_LT": "({0} < {1})",
    "OP_LE": "({0} <= {1})", "OP_EQ": "({0} == {1})", "OP_NE": "({0} != {1})",
    "OP_AND": "np.logical_and({0}, {1})", "OP_OR": "np.logical_or({0}, {1})", "OP_FMIN": "np.minimum({0}, {1})",
    "OP_FMAX": "np.maximum({0}, {1})", "OP_FMOD": "np.fmod({0}, {1})", "OP_ATAN2": "np.arctan2({0}, {1})",
    "OP_COPYSIGN": "np.copysign({0}, {1})", "OP_HYPOT": "np.hypot({0}, {1})",
    "OP_IF_ELSE_ZERO": "np.where({0}, {1}, 0.0)",
}
#: CasADi operation code -> name (``OP_ADD`` ...)
NAMES = {getattr(ca, n): n for n in dir(ca) if n.startswith("OP_")}
_UNARY, _BINARY, _NAMES = UNARY, BINARY, NAMES   # the former private names


def numpy_function(f: ca.Function):
    """A vectorised NumPy version of SX Function ``f`` (see the module docstring).

    Raises
    ------
    CamberError
        If ``f`` is not an SX function or uses an operation without a NumPy equivalent.
    """
    if not f.is_a("SXFunction"):
        f = f.expand()
    shapes = [(f.size1_out(i), f.size2_out(i)) for i in range(f.n_out())]
    lines = [f"def {f.name()}_numpy(*args):",
             "    x = [np.asarray(a, float) for a in args]",
             "    x = [a.reshape(-1, 1) if a.ndim == 1 else a for a in x]",
             "    n = max(a.shape[1] for a in x)"]
    for i, (r, c) in enumerate(shapes):
        lines.append(f"    out{i} = np.zeros(({r * c}, n))")
    outputs_sparsity = [f.sparsity_out(i) for i in range(f.n_out())]
    dense_index = []
    for sp_ in outputs_sparsity:
        rows, cols = sp_.get_triplet()
        dense_index.append([int(cc) * sp_.size1() + int(rr) for rr, cc in zip(rows, cols)])
    for k in range(f.n_instructions()):
        op = _NAMES.get(f.instruction_id(k), str(f.instruction_id(k)))
        ins, outs = f.instruction_input(k), f.instruction_output(k)
        if op == "OP_INPUT":
            lines.append(f"    w{outs[0]} = x[{ins[0]}][{ins[1]}]")
        elif op == "OP_OUTPUT":
            lines.append(f"    out{outs[0]}[{dense_index[outs[0]][outs[1]]}] = w{ins[0]}")
        elif op == "OP_CONST":
            lines.append(f"    w{outs[0]} = {float(f.instruction_constant(k))!r}")
        elif op in _UNARY:
            lines.append(f"    w{outs[0]} = " + _UNARY[op].format(*(f"w{i}" for i in ins)))
        elif op in _BINARY:
            lines.append(f"    w{outs[0]} = " + _BINARY[op].format(*(f"w{i}" for i in ins)))
        else:
            raise CamberError(f"numpy_function: CasADi operation {op} of '{f.name()}' has no NumPy form")
    lines.append("    return [" + ", ".join(f"out{i}" for i in range(f.n_out())) + "]")
    namespace = {"np": np}
    source = "\n".join(lines)
    with np.errstate(all="ignore"):
        exec(compile(source, f"<numpy:{f.name()}>", "exec"), namespace)
    fn = namespace[f"{f.name()}_numpy"]
    fn.source = source
    return fn
