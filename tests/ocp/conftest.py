"""Shared small models of the optimal-control tests: closed-form problems need no vehicle."""

import pytest
import sympy as sp

from camber.codegen.compiled import compile_model
from camber.symbolic import Model
from camber.symbolic.interface import Interface, Port
from camber.symbolic.parameters import ParameterSet


@pytest.fixture(scope="session")
def point_mass():
    """x' = v, v' = a."""
    x, v, a = sp.symbols("x v a", real=True)
    iface = Interface(states={"x": Port("position_x"), "v": Port("longitudinal_speed")},
                      inputs={"a": Port("other", unit="m/s^2", description="acceleration")},
                      outputs={"acc": Port("longitudinal_acceleration")})
    return compile_model(Model("point_mass", [x], [v], sp.Matrix([v]), sp.Matrix([[1.0]]), sp.Matrix([a]), [a],
                               ParameterSet("none", []), {"acc": a}, {}, "newton-euler", interface=iface))


@pytest.fixture(scope="session")
def polar_mass():
    """A planar point mass in polar coordinates (r, theta): Lagrange's equations with M = diag(1, r^2),
    r'' = r theta'^2 + a_r, r^2 theta'' = -2 r r' theta' + r a_t (a_r radial, a_t tangential);
    nonlinear dynamics, nonzero Hessians."""
    r, th, vr, w, ar, at = sp.symbols("r theta v_r omega a_r a_t", real=True)
    iface = Interface(states={"theta": Port("heading")},
                      inputs={"a_r": Port("other", unit="m/s^2", description="radial acceleration"),
                              "a_t": Port("other", unit="m/s^2", description="tangential acceleration")}, outputs={})
    return compile_model(Model("polar_mass", [r, th], [vr, w], sp.Matrix([vr, w]), sp.diag(1, r ** 2),
                               sp.Matrix([r * w ** 2 + ar, -2 * r * vr * w + r * at]), [ar, at],
                               ParameterSet("none", []), {}, {}, "lagrange", interface=iface))
