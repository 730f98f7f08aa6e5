"""MF 6.1 steady-state turn slip (``magic_formula(..., turn_slip=True)``; NOTE 17 in ``equations.py``).

Zero turn slip at zero camber reproduces the model without turn slip exactly; the zeta factors
(Pacejka 2012 §4.3.3) are checked by hand where one of them is alone; bad use raises a clear error.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from camber.codegen.tyres import compile_tyre
from camber.errors import CamberError
from camber.io.tir import read_tir
from camber.symbolic.tyres import magic_formula
from camber.symbolic.tyres.base import phit as PHIT
from camber.tyres import _resolve


@pytest.fixture(scope="module")
def tir():
    return read_tir(_resolve("mf61_example.tir"))


@pytest.fixture(scope="module")
def pair(tir):
    v = tir.values_si()
    return (magic_formula(v, "mf61", tyreside=tir.tyreside, where="mf61_example.tir"),
            magic_formula(v, "mf61", tyreside=tir.tyreside, turn_slip=True, where="mf61_example.tir"))


_COMPILED = {}


def numeric(model, name):
    """``f(Fz, kappa, alpha, gamma, vx, p, phit)``: the NumPy form generated (with CSE) from the model."""
    if id(model) not in _COMPILED:
        _COMPILED[id(model)] = (model, compile_tyre(model))
    t = _COMPILED[id(model)][1]
    return lambda *u: t.forces(*u, outputs=(name,))[name]


def test_inputs_and_options(pair):
    plain, ts = pair
    assert PHIT not in plain.inputs and ts.inputs[-1] == PHIT and ts.options["turn_slip"] is True
    assert PHIT in ts.outputs["Fy"].free_symbols and PHIT not in plain.outputs["Fy"].free_symbols


def test_zero_turn_slip_at_zero_camber_is_the_plain_model(pair, tir):
    """phit = 0 and gamma = 0 give phi = 0: every zeta is 1, zeta0 multiplies zero camber terms, SHyp = 0,
    Drp = Mzp90 = 0 and zeta7 = 1, so every output equals the model without turn slip."""
    plain, ts = pair
    v = tir.values_si()
    rng = np.random.default_rng(5)
    n = 200
    X = [rng.uniform(0.3, 1.5, n) * v["FNOMIN"], rng.uniform(-0.3, 0.3, n), rng.uniform(-0.3, 0.3, n),
         np.zeros(n), rng.uniform(2.0, 30.0, n), rng.uniform(0.8, 1.2, n) * v["NOMPRES"], np.zeros(n)]
    names = ("Fx", "Fy", "Mx", "My", "Mz", "Fx0", "Fy0", "Mz0", "Kya", "t")
    a, b = compile_tyre(ts).forces(*X, outputs=names), compile_tyre(plain).forces(*X, outputs=names)
    for o in names:
        np.testing.assert_allclose(a[o], b[o], rtol=1e-12, atol=1e-9, err_msg=o)
    # ... and turn slip does act
    X[6] = np.full(n, 0.2)
    assert np.max(np.abs(numeric(ts, "Fy")(*X) - numeric(plain, "Fy")(*X))) > 10.0


def test_zeta1_and_zeta3_by_hand(pair, tir):
    """gamma = 0, phi = phit: Fx0(kappa = -SHx) = SVx zeta1 (4.E18), zeta1 = cos(atan(Bxp R0 phi)),
    Bxp = PDXP1 (1 + PDXP2 dfz) cos(atan(PDXP3 kappa)) (4.105-106); Kya carries zeta3 =
    cos(atan(PKYP1 R0^2 phi^2)) (4.79)."""
    plain, ts = pair
    v = tir.values_si()
    Fz, phit, vx, p = 5000.0, 2.0, 15.0, v["NOMPRES"]
    dfz = Fz / v["FNOMIN"] - 1
    SHx = (v["PHX1"] + v["PHX2"] * dfz)
    R0, phi = v["UNLOADED_RADIUS"], phit
    zeta1 = math.cos(math.atan(v["PDXP1"] * (1 + v["PDXP2"] * dfz) * math.cos(math.atan(v["PDXP3"] * -SHx)) * R0 * phi))
    zeta3 = math.cos(math.atan(v["PKYP1"] * R0**2 * phi**2))
    assert zeta1 < 0.995 and zeta3 < 0.9999
    args = (Fz, -SHx, 0.0, 0.0, vx, p)
    assert numeric(ts, "Fx0")(*args, phit) == pytest.approx(zeta1 * numeric(plain, "Fx0")(*args, 0.0), rel=1e-11)
    assert numeric(ts, "Kya")(*args, phit) == pytest.approx(zeta3 * numeric(plain, "Kya")(*args, 0.0), rel=1e-12)


def test_camber_acts_through_the_spin(pair, tir):
    """With turn slip, camber enters through phi = (1 - eps_gamma) Omega sin(gamma)/Vc' (4.76, eps_gamma =
    PECP1 (1 + PECP2 dfz)) and zeta0 = 0: at alpha = 0 a cambered tyre still makes a lateral force, of the
    same sign as without turn slip (camber thrust), and the effect grows with camber."""
    plain, ts = pair
    v = tir.values_si()
    f_ts, f = numeric(ts, "Fy"), numeric(plain, "Fy")
    args = lambda g: (5000.0, 0.0, 0.0, g, 15.0, v["NOMPRES"])  # noqa: E731
    for g in (0.03, 0.06):
        a, b = f_ts(*args(g), 0.0), f(*args(g), 0.0)
        assert abs(a) > 50.0 and np.sign(a) == np.sign(b - f(*args(0.0), 0.0))
    assert abs(f_ts(*args(0.06), 0.0) - f_ts(*args(0.0), 0.0)) > abs(f_ts(*args(0.03), 0.0) - f_ts(*args(0.0), 0.0))


def test_mirrored_tyre_turns_the_other_way(tir):
    v = tir.values_si()
    right = magic_formula(v, "mf61", tyreside="right", turn_slip=True)
    left = magic_formula(v, "mf61", tyreside="right", mount="left", turn_slip=True)
    pt = (5000.0, 0.05, 0.04, 0.02, 15.0, v["NOMPRES"])
    for o, sign in (("Fy", -1), ("Mz", -1), ("Fx", 1)):
        a = numeric(left, o)(*pt[:2], *[-x for x in pt[2:4]], *pt[4:], 0.25)
        b = numeric(right, o)(*pt, -0.25)
        assert a == pytest.approx(sign * b, rel=1e-12), o


def test_turn_slip_errors(tir):
    v = tir.values_si()
    with pytest.raises(CamberError, match=r"f\.tir.*turn slip needs an MF 6\.1/6\.2"):
        magic_formula(read_tir(_resolve("mf52_example.tir")).values_si(), "mf52", turn_slip=True, where="f.tir")
    w = {k: x for k, x in v.items() if k not in ("PHYP1", "PHYP2")}
    with pytest.raises(CamberError, match=r"g\.tir.*'PHYP1', 'PHYP2'"):
        magic_formula(w, "mf61", turn_slip=True, where="g.tir")
