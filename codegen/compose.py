"""Compose a compiled model with a controller into a new model's functions.

A closed loop (a driver, a state-feedback controller) is the plant's CasADi functions evaluated at
the plant's state, the inputs the controller produces and the plant's parameters, with the
controller's own states appended.  :func:`composed_functions` builds the nine functions a
:class:`~camber.codegen.compiled.CompiledModel` carries from those expressions, once for every
closed loop (:func:`camber.codegen.driver.close_loop`, :func:`camber.ocp.problems.suspension.feedback_loop`).
"""

from __future__ import annotations

from typing import Callable

import casadi as ca

from .compiled import CompiledModel

__all__ = ["composed_functions"]


def composed_functions(plant: CompiledModel, x, u, p, *, plant_state, plant_inputs, plant_params,
                       extra_rates, extra_outputs=None,
                       select_inputs: Callable | None = None) -> dict[str, ca.Function]:
    """The functions ``rhs, jac_x, jac_u, outputs, mass_matrix, forcing, contact_forcing,
    input_positions, input_ratios`` of the closed loop.

    Parameters
    ----------
    plant : CompiledModel
        The plant (its in-process functions).
    x, u, p : casadi.SX
        The closed loop's state, input and parameter symbols.
    plant_state, plant_inputs, plant_params : casadi.SX
        The plant's state, full input vector and parameters as expressions of x, u, p.
    extra_rates : casadi.SX
        The time derivatives of the closed loop's own states (appended after the plant's).
    extra_outputs : casadi.SX, optional
        Outputs appended after the plant's.
    select_inputs : callable, optional
        ``(plant vector over its inputs, value for a new input) -> vector over the closed loop's
        inputs``, for the per-input positions (default value 0) and ratios (1); default: the closed
        loop has the plant's inputs.
    """
    f = plant.functions
    xp, uf, pp = plant_state, plant_inputs, plant_params
    zdot = extra_rates
    pick = select_inputs or (lambda vec, _value: vec)
    xdot = ca.vertcat(f["rhs"](xp, uf, pp), zdot)
    y = f["outputs"](xp, uf, pp)
    if extra_outputs is not None and extra_outputs.numel():
        y = ca.vertcat(y, extra_outputs)
    io = (["x", "u", "p"],)
    return {
        "rhs": ca.Function("rhs", [x, u, p], [xdot], *io, ["xdot"]),
        "jac_x": ca.Function("jac_x", [x, u, p], [ca.jacobian(xdot, x)], *io, ["A"]),
        "jac_u": ca.Function("jac_u", [x, u, p], [ca.jacobian(xdot, u)], *io, ["B"]),
        "outputs": ca.Function("outputs", [x, u, p], [y], *io, ["y"]),
        "mass_matrix": ca.Function("mass_matrix", [x, u, p], [f["mass_matrix"](xp, uf, pp)], *io, ["M"]),
        "forcing": ca.Function("forcing", [x, u, p], [ca.vertcat(f["forcing"](xp, uf, pp), zdot)], *io, ["f"]),
        "contact_forcing": ca.Function("contact_forcing", [x, u, p],
                                       [ca.vertcat(f["contact_forcing"](xp, uf, pp), zdot)], *io, ["f"]),
        "input_positions": ca.Function("input_positions", [x, u, p],
                                       [pick(f["input_positions"](xp, uf, pp), 0.0)], *io, ["position"]),
        "input_ratios": ca.Function("input_ratios", [x, u, p],
                                    [pick(f["input_ratios"](xp, uf, pp), 1.0)], *io, ["ratio"]),
    }
