"""Integrators built from a compiled model's right-hand side.

Fixed-step methods are one CasADi Function per step, ``step(x, u0, um, u1, p, h) -> x_next``
(inputs at the start, middle and end of the step), lifted over a whole horizon with
``mapaccum`` so no Python loop runs per step:

* ``'rk4'``: classical fourth-order Runge-Kutta;
* ``'euler'``: explicit (forward-difference) Euler, Maalej (1988) Eq. 5.6, stable only for
  h < 2 zeta / omega on a damped oscillator (Eq. 5.21);
* ``'semi-implicit'``: linearly implicit Euler, x+ = x + h (I - h A)^-1 f(x, u1) with A the exact
  Jacobian; it is backward Euler (Eq. 5.7) for linear systems, so unconditionally stable
  (Eq. 5.25), for stiff modes such as tyre relaxation;
* ``'cvodes'``: SUNDIALS CVODES (BDF, variable step) between output samples, inputs interpolated
  linearly within each interval.
"""

from __future__ import annotations

import casadi as ca

from camber.symbolic.errors import one_of

from .compiled import CompiledModel

__all__ = ["METHODS", "step_function", "trajectory_function"]

METHODS = ("rk4", "semi-implicit", "euler", "cvodes")


def _kind(cm: CompiledModel):
    """SX for in-process models; MX when the functions are native (``casadi.external``), which an
    SX graph cannot call."""
    return ca.SX if cm.rhs.is_a("SXFunction") else ca.MX


def _symbols(cm: CompiledModel):
    S = _kind(cm)
    x = S.sym("x", cm.n_states)
    u0, um, u1 = (S.sym(n, cm.n_inputs) for n in ("u0", "um", "u1"))
    p = S.sym("p", cm.n_params)
    h = S.sym("h")
    return x, u0, um, u1, p, h


def step_function(cm: CompiledModel, method: str = "rk4") -> ca.Function:
    """One fixed step: ``Function(method, [x, u0, um, u1, p, h], [x_next])``.

    Parameters
    ----------
    cm : CompiledModel
    method : {'rk4', 'euler', 'semi-implicit'}
    """
    x, u0, um, u1, p, h = _symbols(cm)
    f = cm.rhs
    if method == "rk4":
        k1 = f(x, u0, p)
        k2 = f(x + h / 2 * k1, um, p)
        k3 = f(x + h / 2 * k2, um, p)
        k4 = f(x + h * k3, u1, p)
        xn = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    elif method == "euler":
        xn = x + h * f(x, u0, p)
    elif method == "semi-implicit":
        A = cm.jac_x(x, u1, p)
        xn = x + ca.solve(_kind(cm).eye(cm.n_states) - h * A, h * f(x, u1, p))
    else:
        raise one_of("fixed-step method", method, ("rk4", "euler", "semi-implicit"))
    return ca.Function(method.replace("-", "_"), [x, u0, um, u1, p, h], [xn],
                       ["x", "u0", "um", "u1", "p", "h"], ["xf"])


def interval_function(cm: CompiledModel, rtol: float = 1e-10, atol: float = 1e-12) -> ca.Function:
    """CVODES over one interval of length h with inputs linear from u0 to u1.

    Time is scaled to tau in [0, 1] so h is an input: dx/dtau = h f(x, u0 + tau (u1 - u0), p).
    """
    x, u0, _, u1, p, h = _symbols(cm)
    tau = _kind(cm).sym("tau")
    ode = h * cm.rhs(x, u0 + tau * (u1 - u0), p)
    params = ca.vertcat(u0, u1, p, h)
    F = ca.integrator("cvodes_interval", "cvodes", {"x": x, "p": params, "t": tau, "ode": ode}, 0.0, 1.0,
                      {"reltol": rtol, "abstol": atol, "max_num_steps": 100000})
    out = F(x0=x, p=params)["xf"]
    return ca.Function("cvodes_step", [x, u0, u1, p, h], [out], ["x", "u0", "u1", "p", "h"], ["xf"])


def trajectory_function(cm: CompiledModel, method: str, n_steps: int, **options) -> ca.Function:
    """``Function(x0, U0, Um, U1, p, h) -> X`` with X the n_states x n_steps states after each step.

    U0, Um, U1 are n_inputs x n_steps (inputs at start, middle, end of each step); p and h are
    shared by all steps.  For ``'cvodes'`` Um is ignored.
    """
    if method not in METHODS:
        raise one_of("integration method", method, METHODS)
    if cm.vm is not None:   # a native model: lift the VM graph, then compile the whole trajectory to C
        traj = trajectory_function(cm.vm, method, n_steps, **options)
        if method == "cvodes":
            return traj
        from .export import compile_function

        return compile_function(ca.Function(f"{cm.name}_{method.replace('-', '_')}_trajectory_{n_steps}",
                                            traj.mx_in(), traj.call(traj.mx_in()), traj.name_in(), traj.name_out()))
    x, u0, um, u1, p, h = _symbols(cm)
    if method == "cvodes":
        one = interval_function(cm, **options)
        step = ca.Function("step", [x, u0, um, u1, p, h], [one(x, u0, u1, p, h)])
    else:
        step = step_function(cm, method)
    acc = step.mapaccum("trajectory", n_steps, [0], [0])
    X0 = ca.MX.sym("x0", cm.n_states)
    U0, Um, U1 = (ca.MX.sym(n, cm.n_inputs, n_steps) for n in ("U0", "Um", "U1"))
    P = ca.MX.sym("p", cm.n_params)
    H = ca.MX.sym("h")
    X = acc(X0, U0, Um, U1, ca.repmat(P, 1, n_steps), ca.repmat(H, 1, n_steps))
    return ca.Function("trajectory", [X0, U0, Um, U1, P, H], [X], ["x0", "U0", "Um", "U1", "p", "h"], ["X"])
