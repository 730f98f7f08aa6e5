"""camber's generated MF 6.1 agrees with an independently hand-written implementation.

``benchmarks/mf61_reference.py`` writes the combined-slip equations out by hand (NumPy and
``math`` back ends); camber's NumPy (generated from SymPy) and CasADi paths must agree with it.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parents[2] / "benchmarks"))
from mf61_reference import SCALAR, Coefficients, mf61  # noqa: E402

from camber.io.tir import read_tir  # noqa: E402
from camber.tyres import _resolve, tyre  # noqa: E402

FILES = ["mf61_example.tir", "mf62_example.tir", "pacejka_book_defaults.tir"]


@pytest.fixture(scope="module", params=FILES)
def pair(request):
    return tyre(request.param), Coefficients(read_tir(_resolve(request.param)).values_si())


def grid(c, n=3000, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.uniform(0.2, 1.6, n) * c["FNOMIN"], rng.uniform(-0.4, 0.4, n), rng.uniform(-0.35, 0.35, n),
            rng.uniform(-0.1, 0.1, n), rng.uniform(-2.0, 40.0, n), rng.uniform(0.7, 1.3, n) * c["NOMPRES"]]


def test_numpy_path_matches_hand_written(pair):
    t, c = pair
    X = grid(c)
    ours = t.forces(*X)
    ref = mf61(c, *X)
    for name, r in zip(("Fx", "Fy", "Mx", "My", "Mz"), ref):
        scale = np.max(np.abs(r)) + 1e-12
        assert np.max(np.abs(ours[name] - r)) <= 1e-12 * scale, name


def test_casadi_scalar_path_matches_math_version(pair):
    t, c = pair
    f = t.function_with_parameters()
    for point in np.array(grid(c, n=25, seed=3)).T:
        ref = np.array(mf61(c, *map(float, point), xp=SCALAR))
        got = np.array(f([*point, 0.0])).ravel()[:5]
        assert np.allclose(got, ref, rtol=1e-12, atol=1e-9)
