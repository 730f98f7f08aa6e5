"""Divergence, aliasing and memory guards of simulate(), and the stability limits they quote.

The stable steps come from the eigenvalues of the Jacobian and the stability polynomial of each
method; they are checked against independent NumPy computations (spectral radius of the one-step
matrix R(hA) found by bisection) and against simulations just inside and outside the limit.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import camber.codegen.simulate as simmod
from camber.codegen import road
from camber.codegen.compiled import compile_model
from camber.codegen.integrators import ray_stability_limit, stability
from camber.codegen.simulate import check_memory, memory_estimate, simulate
from camber.symbolic.errors import CamberError, CamberWarning
from camber.symbolic.vehicles import build

RK4 = (1.0, 1.0, 1 / 2, 1 / 6, 1 / 24)


@pytest.fixture(scope="module")
def qc():
    cm = compile_model(build("quarter_car"))
    x_eq = cm.static_equilibrium()
    A, _ = cm.linearize(x_eq)
    return cm, x_eq, A


def spectral_radius(A, h, poly):
    R = sum(c * np.linalg.matrix_power(h * A, k) for k, c in enumerate(poly))
    return np.max(np.abs(np.linalg.eigvals(R)))


def bisect_limit(A, poly, lo=1e-6, hi=1.0):
    """Largest h with rho(R(hA)) <= 1, by bisection on the matrix (no eigenvalue rays)."""
    assert spectral_radius(A, lo, poly) <= 1 < spectral_radius(A, hi, poly)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if spectral_radius(A, mid, poly) <= 1 else (lo, mid)
    return lo


# --------------------------------------------------------------------------------------------
# stability limits
# --------------------------------------------------------------------------------------------

def test_rk4_limit_on_the_real_axis_and_the_imaginary_axis():
    # R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24 is positive on the real axis, so RK4's interval ends where
    # R(z) = 1 again: the real root of 1 + z/2 + z^2/6 + z^3/24 ...
    z = [r.real for r in np.roots([1 / 24, 1 / 6, 1 / 2, 1]) if abs(r.imag) < 1e-12 and r.real < 0]
    assert np.isclose(ray_stability_limit("rk4", -1.0), -max(z), rtol=1e-12)
    assert np.isclose(ray_stability_limit("rk4", -1.0), 2.785293563405, rtol=1e-10)
    # ... and on the imaginary axis at |z| = 2 sqrt(2): |R(iy)|^2 = 1 - y^6/72 + y^8/576
    assert np.isclose(ray_stability_limit("rk4", 5j), 2 * np.sqrt(2) / 5, rtol=1e-10)
    # a zero eigenvalue, the semi-implicit and CVODES methods set no limit
    assert ray_stability_limit("rk4", 0.0) == np.inf
    assert ray_stability_limit("semi-implicit", -1e6) == np.inf == ray_stability_limit("cvodes", -1e6)


@pytest.mark.parametrize("lam", [-1.0, -3 + 4j, -0.1 + 10j, -50 + 1j])
def test_euler_limit_is_the_closed_form(lam):
    """|1 + h lambda| <= 1  <=>  h <= -2 Re(lambda) / |lambda|^2 (Maalej 1988, Eq. 5.21: 2 zeta / omega)."""
    assert np.isclose(ray_stability_limit("euler", lam), -2 * np.real(lam) / abs(lam) ** 2, rtol=1e-12)
    assert ray_stability_limit("euler", 7j) == 0.0          # an undamped mode: no stable Euler step


@pytest.mark.parametrize("method, poly", [("rk4", RK4), ("euler", (1.0, 1.0))])
def test_quarter_car_stable_step_equals_the_matrix_bisection(qc, method, poly):
    cm, x_eq, A = qc
    rep = stability(cm, x_eq)
    assert np.isclose(rep.step(method), bisect_limit(A, poly), rtol=1e-9)
    # the wheel-hop mode (11.75 Hz, digest §1.8) sets it, and the report says so
    h, mode = rep.limits[method]
    assert np.isclose(mode.frequency, 11.75, atol=0.01) and mode.state == "zdot_u"
    if method == "euler":
        lam = np.linalg.eigvals(A)
        zeta, omega = -lam.real / abs(lam), abs(lam)
        assert np.isclose(h, np.min(2 * zeta / omega), rtol=1e-12)


def test_semi_implicit_has_no_limit_and_an_accuracy_step(qc):
    cm, x_eq, A = qc
    rep = stability(cm, x_eq)
    assert rep.limits["semi-implicit"][0] == np.inf
    assert np.isclose(rep.accuracy, 0.2 / np.max(np.abs(np.linalg.eigvals(A))), rtol=1e-12)
    assert "unconditionally stable" in rep.describe("semi-implicit")


# --------------------------------------------------------------------------------------------
# divergence
# --------------------------------------------------------------------------------------------

def bump_inputs(speed=10.0):
    return {"z_r": road.bump().at_speed(speed)}


@pytest.mark.parametrize("method", ["rk4", "euler"])
def test_just_outside_the_stable_step_errors_just_inside_does_not(qc, method):
    cm, x_eq, _ = qc
    h = stability(cm, x_eq).step(method)
    T = 3.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CamberWarning)     # coarse steps also under-resolve the bump
        ok = simulate(cm, np.arange(int(T / (0.9 * h)) + 1) * 0.9 * h, bump_inputs(), method=method)
        assert np.max(np.abs(ok["z_s"] - x_eq[0])) < 0.2             # bounded: a 80 mm bump
        with pytest.raises(CamberError) as e:
            simulate(cm, np.arange(int(T / (1.1 * h)) + 1) * 1.1 * h, bump_inputs(), method=method)
    msg = str(e.value)
    assert f"with '{method}' would diverge: the step {1.1 * h:.4g} s exceeds the largest stable {method} " \
           f"step at the initial state, {h:.4g} s (mode 11.8 Hz" in msg
    # the growth factor quoted is the spectral radius of the one-step matrix R(1.1 h A)
    poly = RK4 if method == "rk4" else (1.0, 1.0)
    assert f"grows by {spectral_radius(qc[2], 1.1 * h, poly):.3g}x per step" in msg
    assert "semi-implicit" in msg and len(msg.splitlines()) == 1


def test_divergence_names_time_and_state(qc, monkeypatch):
    """At dt = 0.05 s RK4 blows up (the issue's 9e9 N suspension force).  With the up-front step check
    out of the way, the check on the states names the first sample beyond the bound and that state."""
    cm, x_eq, _ = qc
    t = np.arange(61) * 0.05
    monkeypatch.setattr(simmod, "_check_step", lambda *a: None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CamberWarning)
        free = simulate(cm, t, bump_inputs(), check=False)
        assert np.max(np.abs(free["suspension_force"])) > 1e8             # the symptom
        X = np.column_stack([free[s] for s in cm.state_names])
        bound = 1e3 * max(np.max(np.abs(x_eq)), 0.1)
        k = np.flatnonzero(np.any(np.abs(X - x_eq) > bound, axis=1))[0]
        i = np.flatnonzero(np.abs(X[k] - x_eq) > bound)[0]
        with pytest.raises(CamberError, match=rf"diverged at t = {t[k]:.6g} s: state '{cm.state_names[i]}'") as e:
            simulate(cm, t, bump_inputs())
    assert "largest stable rk4 step at the initial state is 0.03589 s" in str(e.value)


def test_semi_implicit_at_the_same_step_is_accepted(qc):
    cm, x_eq, _ = qc
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", CamberWarning)
        r = simulate(cm, np.arange(61) * 0.05, bump_inputs(), method="semi-implicit")
    assert np.max(np.abs(r["z_s"] - x_eq[0])) < 0.2


def test_hyphens_and_underscores_name_the_same_method(qc):
    cm, _, _ = qc
    t = np.linspace(0, 0.2, 21)
    a = simulate(cm, t, bump_inputs(), method="semi_implicit")
    b = simulate(cm, t, bump_inputs(), method="semi-implicit")
    np.testing.assert_array_equal(a["z_u"], b["z_u"])


# --------------------------------------------------------------------------------------------
# aliasing
# --------------------------------------------------------------------------------------------

def test_profiles_know_their_shortest_feature():
    assert road.bump(length=2.0).shortest_feature() == 2.0
    assert road.sine(wavelength=5.0).shortest_feature() == 5.0
    assert np.isclose(road.iso8608("C", length=200.0).shortest_feature(), 1 / 2.83)
    assert road.step().shortest_feature() is None                     # a step cannot be stepped over
    assert np.isclose(road.bump(length=2.0).at_speed(10.0).shortest_period, 0.2)
    assert np.isclose(road.bench_force(frequency=4.0).shortest_period, 0.25)
    assert road.bench_force(kind="step").shortest_period is None


def test_coarse_step_over_a_bump_warns(qc):
    """dt = 1 s steps over a 0.2 s bump entirely (the road input sampled is zero everywhere)."""
    cm, _, _ = qc
    t = np.arange(4) * 1.0
    with pytest.warns(CamberWarning, match=r"input 'z_r' .*lasts 0.2 s, covered by only 0.2 steps of 1 s"):
        r = simulate(cm, t, bump_inputs(), method="semi-implicit")
    assert np.all(r["z_r"] == 0.0)                                     # it really was missed
    with warnings.catch_warnings():
        warnings.simplefilter("error", CamberWarning)
        simulate(cm, np.arange(34) * 0.03, bump_inputs())              # 6.7 steps over the bump: quiet


# --------------------------------------------------------------------------------------------
# memory and chunking
# --------------------------------------------------------------------------------------------

def test_memory_estimate_counts_samples_and_refuses_beyond_the_limit(qc):
    cm, _, _ = qc
    per_sample = 8 * (2 * (cm.n_states + cm.n_inputs + len(cm.output_names)) + 1)
    a, b = memory_estimate(cm, 10, 11), memory_estimate(cm, 10, 1011)
    assert np.isclose(b - a, 1000 * per_sample)
    # 10^6 s at 1 ms: 10^9 samples of 13 signals, hundreds of GiB: refused before any work
    with pytest.raises(CamberError, match=r"1,000,000,001 samples .* GiB of memory.*--output-every"):
        check_memory(cm, 10**9, 10**9 + 1)
    with pytest.raises(CamberError, match="memory"):
        simulate(cm, np.linspace(0, 1, 1001), memory_limit=1e4)


def test_chunked_integration_equals_one_call(qc, monkeypatch):
    """Long horizons run in chunks (bounded memory); the states are the same steps, bit for bit
    up to the last digits, with and without decimation."""
    cm, _, _ = qc
    t = np.linspace(0.0, 1.0, 1001)
    whole = simulate(cm, t, bump_inputs())
    every = simulate(cm, t[::10], bump_inputs(), substeps=10)
    monkeypatch.setattr(simmod, "CHUNK_STEPS", 64)
    chunked = simulate(cm, t, bump_inputs())
    chunked_every = simulate(cm, t[::10], bump_inputs(), substeps=10)
    for n in whole.names:
        np.testing.assert_allclose(chunked[n], whole[n], rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(chunked_every[n], whole[n][::10], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(every[n], whole[n][::10], rtol=1e-12, atol=1e-12)


def test_long_runs_report_progress_per_chunk(qc, monkeypatch):
    cm, _, _ = qc
    monkeypatch.setattr(simmod, "CHUNK_STEPS", 100)
    seen = []
    simulate(cm, np.linspace(0.0, 0.35, 351), bump_inputs(), progress=lambda done, end: seen.append((done, end)))
    assert [round(d, 9) for d, _ in seen] == [0.1, 0.2, 0.3, 0.35] and all(e == 0.35 for _, e in seen)
