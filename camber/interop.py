"""The interfaces users of this field expect: python-control, Jupyter and pandas.

camber's core install is casadi, sympy, numpy and matplotlib.  pandas and python-control are
optional (``pip install 'camber[pandas]'``, ``pip install 'camber[control]'``); they are imported
on first use, and a missing one is a one-line :class:`~camber.symbolic.errors.CamberError` naming
the package and the extra.  What uses them:

* **python-control**: ``Model.state_space(x='equilibrium', inputs, params, outputs)`` and
  ``CompiledModel.state_space(x='equilibrium', u, p, outputs)`` return a ``control.StateSpace``
  with named states, inputs and outputs (A, B as ``linearize``; C, D of the model's outputs from
  ``output_matrices``, accelerations included).
* **Jupyter**: ``Model._repr_latex_`` (the equations, bounded in size), ``_repr_html_`` on
  ``ParameterSet``, ``FitResult``, ``SuspensionDerivatives`` and ``ManeuverResult``.
* **pandas**: ``to_frame()`` on ``SimulationResult`` (time index), ``KinematicsCurves`` (SI, or
  the CSV's display units), ``SuspensionDerivatives`` (the derivative table) and
  ``ManeuverResult`` (the metrics, or one of its tables); units in ``df.attrs["units"]``.

The helpers live in :mod:`camber.symbolic.parameters` (the lowest layer, so that
``camber.symbolic``, ``camber.codegen`` and ``camber.ocp`` can use them) and are re-exported here.
"""

from __future__ import annotations

from types import ModuleType

from camber.symbolic.parameters import OPTIONAL_EXTRAS, format_value, html_table, optional_module

__all__ = ["OPTIONAL_EXTRAS", "optional_module", "pandas", "control", "html_table", "format_value"]


def pandas(purpose: str = "") -> ModuleType:
    """The ``pandas`` module, or a CamberError naming ``purpose`` and ``pip install 'camber[pandas]'``.

    Parameters
    ----------
    purpose : str, optional
        What needs it (e.g. ``"SimulationResult.to_frame"``), named in the error.
    """
    return optional_module("pandas", purpose)


def control(purpose: str = "") -> ModuleType:
    """The ``control`` module (python-control), or a CamberError naming ``purpose`` and
    ``pip install 'camber[control]'``.

    Parameters
    ----------
    purpose : str, optional
        What needs it (e.g. ``"Model.state_space"``), named in the error.
    """
    return optional_module("control", purpose)
