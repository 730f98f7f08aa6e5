"""NumPy-only Butterworth design and zero-phase filtering (camber.maneuvers.filters) against SciPy,
which the test environment has but a core install of camber does not."""

import ast
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from camber.maneuvers import filters
from camber.maneuvers.filters import butter_lowpass_sos, padlen, sosfilt_zi, sosfiltfilt
from camber.symbolic.errors import CamberError

signal = pytest.importorskip("scipy.signal")

FS = 1000.0                                   # [Hz], the sine-with-dwell default dt = 1 ms
CUTOFFS = (0.3, 6.0, 10.0, 57.0, 250.0, 480.0)  # [Hz]
ORDERS = range(1, 9)


def response(sos, f, fs):
    """Complex frequency response of the cascade at frequencies f [Hz] (NumPy, not SciPy)."""
    zinv = np.exp(-2j * np.pi * np.asarray(f, float) / fs)
    h = np.ones_like(zinv)
    for b0, b1, b2, a0, a1, a2 in sos:
        h *= (b0 + b1 * zinv + b2 * zinv**2) / (a0 + a1 * zinv + a2 * zinv**2)
    return h


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("cutoff", CUTOFFS)
def test_sections_equal_scipy(order, cutoff):
    """Same sections, in the same order and pairing, as scipy.signal.butter(..., output='sos')."""
    ours = butter_lowpass_sos(order, cutoff, FS)
    ref = signal.butter(order, cutoff / (FS / 2), output="sos")
    assert ours.shape == ref.shape == ((order + 1) // 2, 6)
    np.testing.assert_allclose(ours, ref, rtol=0, atol=1e-12)
    # the gain (first numerator, as small as 1e-20 here) relative, not only absolute
    np.testing.assert_allclose(ours[0, :3], ref[0, :3], rtol=1e-12, atol=0)
    f = np.linspace(0, FS / 2, 257)
    np.testing.assert_allclose(response(ours, f, FS), response(ref, f, FS), rtol=0, atol=1e-12)


@pytest.mark.parametrize("fs", (50.0, 200.0, 1e4))
def test_sections_other_sampling_rates(fs):
    for order in ORDERS:
        for frac in (0.01, 0.2, 0.45):
            ref = signal.butter(order, frac * fs / (fs / 2), output="sos")
            np.testing.assert_allclose(butter_lowpass_sos(order, frac * fs, fs), ref, rtol=0, atol=1e-12)


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("cutoff", (0.3, 6.0, 57.0, 480.0))
def test_minus_3db_at_cutoff(order, cutoff):
    """|H| = 1/sqrt(2) at the cutoff, 1 at DC, 0 at Nyquist; forward-backward squares it (-6 dB)."""
    sos = butter_lowpass_sos(order, cutoff, FS)
    h = response(sos, [0.0, cutoff, FS / 2], FS)
    assert abs(h[0]) == pytest.approx(1.0, abs=1e-9)
    assert 20 * np.log10(abs(h[1])) == pytest.approx(-10 * np.log10(2), abs=1e-8)
    assert abs(h[2]) < 1e-9
    # monotone magnitude: below the cutoff above -3 dB, beyond it below
    assert abs(response(sos, [0.9 * cutoff], FS)[0]) > 1 / math.sqrt(2)
    assert abs(response(sos, [min(1.1 * cutoff, 0.499 * FS)], FS)[0]) < 1 / math.sqrt(2)


def _signals(n, rng):
    t = np.arange(n) / FS
    return {
        "random walk": rng.standard_normal(n).cumsum(),
        "noise + offset": 3.0 + rng.standard_normal(n),
        "step": np.where(t > t[n // 2], 2.5, -1.0),
        "chirp": np.sin(2 * np.pi * (1 + 40 * t) * t) + 0.2 * t,
    }


@pytest.mark.parametrize("order", ORDERS)
@pytest.mark.parametrize("n", (41, 60, 500, 4001))
def test_filtered_output_equals_scipy(order, n):
    rng = np.random.default_rng(order * 100 + n)
    for cutoff in CUTOFFS:
        ours = butter_lowpass_sos(order, cutoff, FS)
        ref = signal.butter(order, cutoff / (FS / 2), output="sos")
        assert padlen(ours) == 3 * (2 * len(ref) + 1 - min((ref[:, 2] == 0).sum(), (ref[:, 5] == 0).sum()))
        if n <= padlen(ours):
            with pytest.raises(ValueError):
                signal.sosfiltfilt(ref, np.zeros(n))
            with pytest.raises(CamberError, match="needs more than"):
                sosfiltfilt(ours, np.zeros(n))
            continue
        for name, x in _signals(n, rng).items():
            y = sosfiltfilt(ours, x)
            assert y.shape == x.shape
            np.testing.assert_allclose(y, signal.sosfiltfilt(ref, x), rtol=0, atol=1e-10, err_msg=name)


def test_initial_conditions_equal_scipy():
    for order in ORDERS:
        for cutoff in (0.3, 57.0, 480.0):
            sos = butter_lowpass_sos(order, cutoff, FS)
            np.testing.assert_allclose(sosfilt_zi(sos), signal.sosfilt_zi(sos), rtol=0, atol=1e-10)
            x = np.random.default_rng(order).standard_normal(300)
            zi = signal.sosfilt_zi(sos) * 0.7
            y, zf = filters.sosfilt(sos, x, zi)
            y_ref, zf_ref = signal.sosfilt(sos, x, zi=zi)
            np.testing.assert_allclose(y, y_ref, rtol=0, atol=1e-10)
            np.testing.assert_allclose(zf, zf_ref, rtol=0, atol=1e-10)


def test_padlen_at_the_boundary():
    """One sample more than padlen filters (as SciPy does); padlen itself is refused (SciPy raises)."""
    sos = butter_lowpass_sos(6, 10.0, FS)
    edge = padlen(sos)
    assert edge == 21 == 3 * (2 * 3 + 1)
    x = np.linspace(0.0, 1.0, edge + 1) ** 2
    np.testing.assert_allclose(sosfiltfilt(sos, x), signal.sosfiltfilt(sos, x), rtol=0, atol=1e-10)
    with pytest.raises(ValueError):
        signal.sosfiltfilt(sos, x[:-1])
    with pytest.raises(CamberError):
        sosfiltfilt(sos, x[:-1])


@pytest.mark.parametrize("order", (1, 2, 5, 6, 8))
def test_zero_phase(order):
    """A sine at half the cutoff comes out unshifted: peaks and zero crossings in place, gain |H|^2."""
    cutoff = 10.0
    f = 0.5 * cutoff
    t = np.arange(0, 4.0, 1 / FS)
    x = np.sin(2 * np.pi * f * t)
    y = sosfiltfilt(butter_lowpass_sos(order, cutoff, FS), x)
    gain = abs(response(butter_lowpass_sos(order, cutoff, FS), [f], FS)[0]) ** 2
    ratio = math.tan(math.pi * f / FS) / math.tan(math.pi * cutoff / FS)     # prewarped frequency ratio
    assert gain == pytest.approx(1 / (1 + ratio ** (2 * order)), rel=1e-9)    # |H|^2 of a digital Butterworth
    inner = (t > 1.0) & (t < 3.0)                                            # away from the end effects
    np.testing.assert_allclose(y[inner], gain * x[inner], rtol=0, atol=1e-3)
    # phase by projection on sine and cosine: no lag
    s, c = np.sin(2 * np.pi * f * t[inner]), np.cos(2 * np.pi * f * t[inner])
    phase = math.atan2(float(y[inner] @ c), float(y[inner] @ s))
    assert abs(phase) < 1e-4
    # a single forward pass of the same filter does lag
    fwd = filters.sosfilt(butter_lowpass_sos(order, cutoff, FS), x)
    lag = math.atan2(float(fwd[inner] @ c), float(fwd[inner] @ s))
    assert lag < -0.05


def test_bad_input_raises_one_line_camber_error():
    cases = [
        lambda: butter_lowpass_sos(6, 500.0, FS),    # at Nyquist
        lambda: butter_lowpass_sos(6, 600.0, FS),    # above
        lambda: butter_lowpass_sos(6, 0.0, FS),
        lambda: butter_lowpass_sos(6, -1.0, FS),
        lambda: butter_lowpass_sos(0, 10.0, FS),
        lambda: butter_lowpass_sos(-2, 10.0, FS),
        lambda: butter_lowpass_sos(2.5, 10.0, FS),
        lambda: butter_lowpass_sos(6, 10.0, 0.0),
        lambda: butter_lowpass_sos(6, float("nan"), FS),
        lambda: sosfiltfilt(butter_lowpass_sos(6, 10.0, FS), np.zeros(21)),
        lambda: sosfiltfilt(butter_lowpass_sos(6, 10.0, FS), np.zeros((2, 100))),
        lambda: sosfiltfilt(np.ones((2, 5)), np.zeros(100)),
        lambda: sosfiltfilt(np.array([[1.0, 0, 0, 2.0, 0, 0]]), np.zeros(100)),
    ]
    for case in cases:
        with pytest.raises(CamberError) as err:
            case()
        assert "\n" not in str(err.value) and str(err.value).startswith("filters: ")
    # SciPy refuses the same designs
    for wn in (1.0, 1.2, 0.0):
        with pytest.raises(ValueError):
            signal.butter(6, wn, output="sos")


SWD = Path(__file__).resolve().parents[2] / "camber" / "maneuvers" / "sine_with_dwell.py"


def test_sine_with_dwell_does_not_import_scipy():
    tree = ast.parse(SWD.read_text())
    imported = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            imported.append("." * node.level + (node.module or ""))
        elif isinstance(node, ast.Call) and getattr(node.func, "id", getattr(node.func, "attr", "")) in (
                "__import__", "import_module"):
            imported += [a.value for a in node.args if isinstance(a, ast.Constant)]
    assert imported, "the parse found no imports at all"
    assert not [m for m in imported if m.split(".")[0] == "scipy"], imported
    assert ".filters" in imported


def test_phaseless_butterworth_without_scipy(monkeypatch):
    """The S7.11 filter runs with SciPy unimportable and gives what the SciPy version gave."""
    from camber.maneuvers.sine_with_dwell import phaseless_butterworth

    dt, cutoff = 1e-3, 6.0
    t = np.arange(0, 3.0, dt)
    x = np.sin(2 * np.pi * 0.7 * t) + 0.05 * np.random.default_rng(3).standard_normal(t.size)
    ref = signal.sosfiltfilt(signal.butter(6, cutoff / (0.5 / dt), output="sos"), x)
    short = x[:21]
    for name in [m for m in sys.modules if m == "scipy" or m.startswith("scipy.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "scipy", None)     # `import scipy...` now raises ImportError
    with pytest.raises(ImportError):
        import scipy.signal  # noqa: F401
    y = phaseless_butterworth(x, dt, cutoff)
    np.testing.assert_allclose(y, ref, rtol=0, atol=1e-10)
    np.testing.assert_array_equal(phaseless_butterworth(short, dt, cutoff), short)   # the short-signal branch
    with pytest.raises(CamberError, match="Nyquist"):
        phaseless_butterworth(x, dt, 500.0)
