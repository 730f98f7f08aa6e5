"""Tests for camber.codegen.road: road profiles, ISO 8608 roads, PSD estimation, bench forces."""

from __future__ import annotations

import numpy as np
import pytest

from camber.codegen import road
from camber.codegen.road import (
    ROAD_CLASSES,
    RoadProfile,
    TimeInput,
    bench_force,
    bump,
    iso8608,
    road_psd,
    sine,
    step,
)
from camber.symbolic.errors import CamberError


def central_fd(f, x, d=1e-6):
    return (f(x + d) - f(x - d)) / (2 * d)


# ------------------------------------------------------------------ deterministic profiles


def test_bump_peak_at_middle_and_zero_outside():
    b = bump(height=0.08, length=2.0, start=5.0)
    assert float(b.height(6.0)) == pytest.approx(0.08, rel=1e-12)
    x = np.linspace(5.0, 7.0, 2001)
    assert np.max(b.height(x)) == pytest.approx(0.08, rel=1e-9)
    assert x[np.argmax(b.height(x))] == pytest.approx(6.0, abs=1e-3)
    outside = np.r_[np.linspace(-10, 4.999, 50), np.linspace(7.001, 30, 50)]
    assert np.all(b.height(outside) == 0.0)
    assert np.all(b.slope(outside) == 0.0)
    assert float(b(5.5)) == pytest.approx(0.04)  # quarter point, callable alias
    assert b.height(x).shape == x.shape and b.height(6.0).shape == ()


@pytest.mark.parametrize(
    "profile",
    [bump(0.08, 2.0, 5.0), bump(-0.05, 0.7, 1.0), sine(0.02, 5.0, 0.0), sine(0.01, 1.3, 2.0),
     step(0.05, 5.0, ramp_length=0.4)],
    ids=lambda p: p.name,
)
def test_slope_matches_central_difference(profile):
    # avoid the kinks (where the one-sided slopes differ) by sampling off a fine grid
    x = np.linspace(-1.0, 12.0, 1301) + 1.234e-3
    np.testing.assert_allclose(profile.slope(x), central_fd(profile.height, x), atol=1e-6)
    assert np.max(np.abs(profile.slope(x))) > 1e-3  # not trivially zero


def test_base_class_slope_fallback_is_finite_difference():
    class Parabola(RoadProfile):
        def height(self, x):
            return 0.01 * np.asarray(x, float) ** 2

    p = Parabola("parabola")
    np.testing.assert_allclose(p.slope([0.0, 1.0, -3.0]), [0.0, 0.02, -0.06], atol=1e-7)
    with pytest.raises(NotImplementedError):
        RoadProfile().height(1.0)


def test_sharp_step():
    s = step(height=0.05, start=5.0)
    assert np.all(s.height([-3.0, 0.0, 4.999]) == 0.0)
    assert np.all(s.height([5.0, 5.001, 100.0]) == 0.05)
    assert np.all(s.slope([0.0, 4.9, 5.1, 50.0]) == 0.0)


def test_ramped_step_is_smooth_and_reaches_height():
    s = step(height=-0.1, start=2.0, ramp_length=0.5)
    assert float(s.height(2.0)) == 0.0
    assert float(s.height(2.25)) == pytest.approx(-0.05)
    assert float(s.height(2.5)) == pytest.approx(-0.1)
    assert float(s.height(9.0)) == pytest.approx(-0.1)
    # peak slope of a half-cosine ramp: pi H / (2 Lr), in the middle; zero at both ends
    assert float(s.slope(2.25)) == pytest.approx(-0.1 * np.pi / 1.0)
    assert float(s.slope(2.0)) == 0.0 and float(s.slope(2.5)) == pytest.approx(0.0, abs=1e-15)


def test_sine_period_amplitude_and_start():
    s = sine(amplitude=0.02, wavelength=5.0, start=1.0)
    x = np.linspace(1.0, 20.0, 777)
    np.testing.assert_allclose(s.height(x + 5.0), s.height(x), atol=1e-14)
    # not periodic with a wrong period
    assert np.max(np.abs(s.height(x + 4.0) - s.height(x))) > 1e-3
    assert float(s.height(1.0 + 1.25)) == pytest.approx(0.02)  # quarter wavelength -> crest
    assert float(s.height(1.0 + 3.75)) == pytest.approx(-0.02)
    assert np.all(s.height(np.linspace(-5.0, 0.99, 20)) == 0.0)


# ------------------------------------------------------------------ at_speed


@pytest.mark.parametrize("profile", [bump(), sine(0.03, 4.0), step(0.05, 5.0, 0.3),
                                     iso8608("C", length=100.0, seed=3)], ids=lambda p: p.name)
@pytest.mark.parametrize("speed,offset", [(10.0, 0.0), (2.5, -3.0), (25.0, 1.7)])
def test_at_speed_maps_time_to_distance(profile, speed, offset):
    z = profile.at_speed(speed, offset)
    assert isinstance(z, TimeInput) and isinstance(z.name, str) and z.name
    t = np.linspace(0.0, 3.0, 301) + 1e-4
    np.testing.assert_array_equal(z(t), profile.height(offset + speed * t))
    np.testing.assert_allclose(z.derivative(t), speed * profile.slope(offset + speed * t))
    assert z(0.3).shape == ()


def test_at_speed_derivative_is_time_derivative():
    z = bump(0.08, 2.0, 5.0).at_speed(10.0, offset=0.0)
    t = np.linspace(0.45, 0.75, 50)  # bump crossed between 0.5 s and 0.7 s
    np.testing.assert_allclose(z.derivative(t), central_fd(z, t, 1e-7), atol=1e-5)
    # at the crest (x = 6 m, t = 0.6 s) the height equals the bump height
    assert float(z(0.6)) == pytest.approx(0.08)


# ------------------------------------------------------------------ ISO 8608


@pytest.fixture(scope="module")
def long_c_road():
    return iso8608("C", length=2000.0, dx=0.05, seed=1)


def test_iso8608_psd_matches_class(long_c_road):
    r = long_c_road
    n, gd = road_psd(r.x, r.h, nperseg=4096)
    sel = (n >= 0.03) & (n <= 2.5)
    target = ROAD_CLASSES["C"] * (n[sel] / 0.1) ** -2.0
    ratio = gd[sel] / target
    # averaged over the band (geometric mean of the ratio) and per decade
    assert 1 / 1.5 < np.exp(np.mean(np.log(ratio))) < 1.5
    for lo, hi in [(0.03, 0.3), (0.3, 2.5)]:
        dec = (n[sel] >= lo) & (n[sel] < hi)
        assert 1 / 1.5 < np.exp(np.mean(np.log(ratio[dec]))) < 1.5
    # nothing outside the generated band
    assert np.all(gd[n > 4.0] < 1e-6 * ROAD_CLASSES["C"] * (4.0 / 0.1) ** -2.0)


def test_iso8608_variance_matches_integral_of_psd(long_c_road):
    r = long_c_road
    n1, n2 = r.band
    var_theory = ROAD_CLASSES["C"] * 0.1**2 * (1 / n1 - 1 / n2)
    assert np.var(r.h[:-1]) == pytest.approx(var_theory, rel=0.03)
    assert abs(np.mean(r.h[:-1])) < 1e-12


def test_iso8608_classes_scale_by_four_in_psd():
    roads = {c: iso8608(c, length=400.0, seed=5) for c in "ABCDEFGH"}
    rms = {c: np.std(r.h) for c, r in roads.items()}
    classes = list(roads)
    for lo, hi in zip(classes, classes[1:]):
        assert rms[hi] / rms[lo] == pytest.approx(2.0, rel=1e-9)
        _, g_lo = road_psd(roads[lo].x, roads[lo].h)
        _, g_hi = road_psd(roads[hi].x, roads[hi].h)
        assert np.sum(g_hi) / np.sum(g_lo) == pytest.approx(4.0, rel=1e-9)
    assert list(ROAD_CLASSES) == classes
    assert ROAD_CLASSES["C"] == 256e-6


def test_iso8608_deterministic_per_seed():
    a = iso8608("D", length=200.0, seed=7)
    b = iso8608("D", length=200.0, seed=7)
    c = iso8608("D", length=200.0, seed=8)
    np.testing.assert_array_equal(a.h, b.h)
    np.testing.assert_array_equal(a.x, b.x)
    assert np.max(np.abs(a.h - c.h)) > 1e-3
    assert iso8608("d", length=200.0, seed=7).road_class == "D"


def test_iso8608_interpolation_grid_and_periodicity():
    r = iso8608("C", length=50.0, dx=0.1, seed=2, band=(0.02, 2.83))
    assert r.x[0] == 0.0 and r.x[-1] == 50.0 and r.x.size == 501
    np.testing.assert_allclose(np.diff(r.x), 0.1)
    # samples are hit exactly; midpoints are linear interpolations
    np.testing.assert_allclose(r.height(r.x), r.h, atol=1e-15)
    mid = 0.5 * (r.x[:-1] + r.x[1:])
    np.testing.assert_allclose(r.height(mid), 0.5 * (r.h[:-1] + r.h[1:]), atol=1e-15)
    # slope is the finite difference of the samples (the interpolant's derivative)
    np.testing.assert_allclose(r.slope(mid), np.diff(r.h) / 0.1, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(r.slope(mid), central_fd(r.height, mid, 1e-5), rtol=1e-5, atol=1e-9)
    # periodic continuation with the road length
    q = np.linspace(0.0, 50.0, 333)
    np.testing.assert_allclose(r.height(q + 50.0), r.height(q), atol=1e-12)
    np.testing.assert_allclose(r.height(q - 100.0), r.height(q), atol=1e-12)


# ------------------------------------------------------------------ road_psd


def test_road_psd_recovers_sine_power():
    dx, N, nper = 0.05, 16384, 1024
    x = np.arange(N) * dx
    n_sig = 40 / (nper * dx)  # exactly on a frequency bin: 0.78125 cycles/m
    amp = 0.01
    n, gd = road_psd(x, amp * np.sin(2 * np.pi * n_sig * x + 0.3), nperseg=nper)
    dn = n[1] - n[0]
    assert dn == pytest.approx(1 / (nper * dx))
    k = int(np.argmax(gd))
    assert n[k] == pytest.approx(n_sig)
    # Hann spreads a line over 3 bins; the integrated power is the variance A^2/2
    assert np.sum(gd[k - 2:k + 3]) * dn == pytest.approx(amp**2 / 2, rel=0.01)
    assert np.sum(gd) * dn == pytest.approx(amp**2 / 2, rel=0.01)


def test_road_psd_matches_scipy_welch():
    from scipy import signal
    rng = np.random.default_rng(0)
    h = np.cumsum(rng.standard_normal(5000)) * 1e-3
    x = np.arange(h.size) * 0.1
    for nper in (256, 1001):
        n, gd = road_psd(x, h, nperseg=nper)
        n_ref, gd_ref = signal.welch(h, fs=10.0, nperseg=nper)
        np.testing.assert_allclose(n, n_ref)
        np.testing.assert_allclose(gd, gd_ref, rtol=1e-10, atol=1e-20)


# ------------------------------------------------------------------ bench forces


def test_bench_force_sine_and_step():
    f = bench_force(1000.0, 2.0, "sine", start=0.5)
    t = np.linspace(0.5, 3.5, 601)
    np.testing.assert_allclose(f(t + 0.5), f(t), atol=1e-9)  # 2 Hz -> 0.5 s period
    assert float(f(0.5 + 0.125)) == pytest.approx(1000.0)
    assert np.all(f(np.linspace(-1.0, 0.499, 20)) == 0.0)
    tt = np.linspace(0.51, 3.0, 100)
    np.testing.assert_allclose(f.derivative(tt), central_fd(f, tt, 1e-7), rtol=1e-5, atol=1e-2)

    s = bench_force(-250.0, kind="step", start=1.0)
    np.testing.assert_array_equal(s([0.0, 0.99, 1.0, 5.0]), [0.0, 0.0, -250.0, -250.0])
    np.testing.assert_array_equal(s.derivative([0.0, 2.0]), [0.0, 0.0])


def test_bench_force_sweep_is_linear_chirp():
    f = bench_force(500.0, 10.0, "sweep", start=0.5)
    t = np.linspace(0.0, 14.0, 140001)
    y = f(t)
    assert np.all(y[t < 0.5] == 0.0)
    assert np.max(np.abs(y)) == pytest.approx(500.0, rel=1e-3)
    tt = np.linspace(0.6, 13.9, 300)
    np.testing.assert_allclose(f.derivative(tt), central_fd(f, tt, 1e-7), rtol=1e-4, atol=0.5)
    # instantaneous frequency from zero-crossing spacing: 0.5 Hz at start, 10 Hz after 10 s
    up = t[1:][(y[:-1] < 0) & (y[1:] >= 0)]
    period = np.diff(up)
    mid = (up[:-1] + up[1:]) / 2
    # for a linear chirp, 1/period equals the instantaneous frequency at mid-period
    sweep = mid < 10.3
    np.testing.assert_allclose(1 / period[sweep], 0.5 + 0.95 * (mid[sweep] - 0.5), rtol=0.01)
    # first half cycle: phase pi reached when 0.5 tau + 0.475 tau^2 = 1/2
    down = t[1:][(y[:-1] > 0) & (y[1:] <= 0)][0]
    assert down - 0.5 == pytest.approx((-0.5 + np.sqrt(0.25 + 0.95)) / 0.95, abs=2e-4)
    np.testing.assert_allclose(1 / period[mid > 10.7], 10.0, rtol=0.01)


# ------------------------------------------------------------------ bad arguments


@pytest.mark.parametrize(
    "call,word",
    [
        (lambda: iso8608("Z"), "road_class"),
        (lambda: iso8608(3), "road_class"),
        (lambda: iso8608("C", length=-5.0), "length"),
        (lambda: iso8608("C", dx=0.0), "dx"),
        (lambda: iso8608("C", seed=-1), "seed"),
        (lambda: iso8608("C", waviness=float("nan")), "waviness"),
        (lambda: iso8608("C", n0=0.0), "n0"),
        (lambda: iso8608("C", band=(2.0, 1.0)), "band"),
        (lambda: iso8608("C", length=50.0), "band[0]"),  # 0.011 < 1/50
        (lambda: iso8608("C", dx=0.5), "band[1]"),  # 2.83 > Nyquist 1.0
        (lambda: iso8608("C", band=(0.0021, 0.0029)), "band"),  # no grid line inside
        (lambda: bump(length=0.0), "length"),
        (lambda: bump(height="tall"), "height"),
        (lambda: sine(wavelength=-1.0), "wavelength"),
        (lambda: sine(amplitude=float("inf")), "amplitude"),
        (lambda: step(ramp_length=-0.1), "ramp_length"),
        (lambda: step(start=None), "start"),
        (lambda: bench_force(kind="square"), "kind"),
        (lambda: bench_force(frequency=0.0), "frequency"),
        (lambda: bench_force(amplitude=float("nan")), "amplitude"),
        (lambda: bump().at_speed(float("nan")), "speed"),
        (lambda: road_psd([0.0, 1.0, 3.0], [0.0, 1.0, 0.0]), "uniformly"),
        (lambda: road_psd(np.arange(10.0), np.zeros(9)), "h"),
        (lambda: road_psd(np.arange(10.0), np.zeros(10), nperseg=1), "nperseg"),
    ],
)
def test_bad_arguments_raise_camber_error_naming_parameter(call, word):
    with pytest.raises(CamberError) as err:
        call()
    msg = str(err.value)
    assert word in msg
    assert "\n" not in msg


def test_error_messages_list_valid_values():
    with pytest.raises(CamberError, match="A, B, C, D, E, F, G, H"):
        iso8608("I")
    with pytest.raises(CamberError, match="sine, step, sweep"):
        bench_force(kind="chirp")
    with pytest.raises(CamberError, match="> 0"):
        sine(wavelength=-1.0)


def test_module_is_numpy_only():
    import sys

    src = open(road.__file__).read()
    for banned in ("import casadi", "import sympy", "import scipy", "from scipy", "from sympy"):
        assert banned not in src
    assert "numpy" in sys.modules
