"""Digital Butterworth low-pass filtering with NumPy only.

Two functions stand in for ``scipy.signal.butter(order, Wn, output="sos")`` and
``scipy.signal.sosfiltfilt`` so that the manoeuvres' post-processing (for example the FMVSS 126
sine-with-dwell phaseless filter, S7.11) runs on a core install without SciPy:

* :func:`butter_lowpass_sos` designs the filter the way SciPy does: the analog Butterworth
  prototype, frequency prewarping, the bilinear transform and SciPy's ``'nearest'`` pairing of
  poles and zeros into second-order sections (same sections, same order, gain in the first).
* :func:`sosfiltfilt` runs it forward and backward with SciPy's default odd extension
  (``padtype='odd'``, ``padlen=None``) and steady-state initial conditions (``sosfilt_zi``).

Both follow SciPy's arithmetic step by step, so the results agree to rounding.
"""

from __future__ import annotations

import math

import numpy as np

from camber.symbolic.errors import CamberError

__all__ = ["butter_lowpass_sos", "sosfiltfilt", "sosfilt_zi", "sosfilt", "padlen"]


# ---------------------------------------------------------------------------------------------
# design


def _poly(roots: np.ndarray) -> np.ndarray:
    """Monic polynomial with the given roots (``np.poly``; real when the roots pair up as conjugates)."""
    roots = np.atleast_1d(np.asarray(roots))
    if roots.size == 0:
        return np.asarray(1.0)
    a = np.ones((1,), dtype=roots.dtype)
    for r in roots:
        a = np.convolve(a, np.array([1.0, -r], dtype=roots.dtype), mode="full")
    if np.iscomplexobj(a):
        c = np.asarray(roots, dtype=complex)
        if np.all(np.sort(c.imag) == np.sort(np.conj(c).imag)):
            a = a.real.copy()
    return a


def _section(z, p) -> np.ndarray:
    """One second-order section ``[b0, b1, b2, 1, a1, a2]`` from up to two zeros and two poles (unit gain)."""
    sos = np.zeros(6)
    b, a = np.atleast_1d(_poly(np.asarray(z))), np.atleast_1d(_poly(np.asarray(p)))
    sos[3 - len(b):3] = b
    sos[6 - len(a):6] = a
    return sos


def _cplxreal(z: np.ndarray, tol: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Split ``z`` into complex roots with positive imaginary part (one of each pair) and real roots."""
    if z.size == 0:
        return z, z
    if tol is None:
        tol = 100 * np.finfo((1.0 * z).dtype).eps
    z = z[np.lexsort((abs(z.imag), z.real))]
    real = abs(z.imag) <= tol * abs(z)
    zr = z[real].real
    if len(zr) == len(z):
        return np.array([]), zr
    z = z[~real]
    zp, zn = z[z.imag > 0], z[z.imag < 0]
    if len(zp) != len(zn):
        raise CamberError("filters: a complex root has no matching conjugate")
    same_real = np.diff(zp.real) <= tol * abs(zp[:-1])
    diffs = np.diff(np.concatenate(([0], same_real, [0])))
    for start, stop in zip(np.nonzero(diffs > 0)[0], np.nonzero(diffs < 0)[0] + 1):
        for chunk in (zp[start:stop], zn[start:stop]):
            chunk[...] = chunk[np.lexsort([abs(chunk.imag)])]
    if any(abs(zp - zn.conj()) > tol * abs(zn)):
        raise CamberError("filters: a complex root has no matching conjugate")
    return (zp + zn.conj()) / 2, zr


def _nearest(fro: np.ndarray, to, which: str) -> int:
    """Index into ``fro`` of the element nearest ``to`` among the real, complex or any elements."""
    order = np.argsort(np.abs(fro - to))
    if which == "any":
        return int(order[0])
    mask = np.isreal(fro[order])
    if which == "complex":
        mask = ~mask
    return int(order[np.nonzero(mask)[0][0]])


def _zpk2sos(z: np.ndarray, p: np.ndarray, k: float) -> np.ndarray:
    """Digital zeros, poles and gain to second-order sections, SciPy's ``zpk2sos(pairing='nearest')``."""
    p = np.concatenate((p, np.zeros(max(len(z) - len(p), 0))))
    z = np.concatenate((z, np.zeros(max(len(p) - len(z), 0))))
    n_sections = (max(len(p), len(z)) + 1) // 2
    if len(p) % 2 == 1:
        p, z = np.concatenate((p, [0.0])), np.concatenate((z, [0.0]))
    z = np.concatenate(_cplxreal(z))
    p = np.concatenate(_cplxreal(p))

    def worst(q):                                          # the pole closest to the unit circle
        return np.argmin(np.abs(1 - np.abs(q)))

    sos = np.zeros((n_sections, 6))
    for si in range(n_sections - 1, -1, -1):               # "worst" sections last
        i = worst(p)
        p1 = p[i]
        p = np.delete(p, i)
        if np.isreal(p1) and np.isreal(p).sum() == 0:      # the last real pole: first-order section
            j = _nearest(z, p1, "real")
            z1 = z[j]
            z = np.delete(z, j)
            sos[si] = _section([z1, 0], [p1, 0])
        elif (len(p) + 1 == len(z) and not np.isreal(p1)
              and np.isreal(p).sum() == 1 and np.isreal(z).sum() == 1):
            j = _nearest(z, p1, "complex")                  # keep the real zero for the real pole
            z1 = z[j]
            z = np.delete(z, j)
            sos[si] = _section([z1, z1.conj()], [p1, p1.conj()])
        else:
            if np.isreal(p1):
                real = np.flatnonzero(np.isreal(p))
                i2 = real[worst(p[real])]
                p2 = p[i2]
                p = np.delete(p, i2)
            else:
                p2 = p1.conj()
            if len(z) > 0:
                j = _nearest(z, p1, "any")
                z1 = z[j]
                z = np.delete(z, j)
                if not np.isreal(z1):
                    sos[si] = _section([z1, z1.conj()], [p1, p2])
                elif len(z) > 0:
                    j = _nearest(z, p1, "real")
                    z2 = z[j]
                    z = np.delete(z, j)
                    sos[si] = _section([z1, z2], [p1, p2])
                else:
                    sos[si] = _section([z1], [p1, p2])
            else:
                sos[si] = _section([], [p1, p2])
    sos[0][:3] *= k                                        # the gain goes in the first section
    return sos


def butter_lowpass_sos(order: int, cutoff: float, fs: float) -> np.ndarray:
    """Digital Butterworth low-pass filter as second-order sections.

    The analog prototype (poles on the unit circle) is scaled to the prewarped cutoff
    ``4 tan(pi Wn / 2)`` with ``Wn = cutoff / (fs / 2)``, mapped by the bilinear transform (all zeros
    at z = -1) and split into sections exactly as ``scipy.signal.butter(order, Wn, output="sos")``
    does: same sections in the same order, poles closest to the unit circle last, gain in the first.

    Parameters
    ----------
    order : int
        Filter order N >= 1 (the magnitude falls at 20 N dB per decade above the cutoff).
    cutoff : float
        -3 dB frequency [Hz], ``0 < cutoff < fs / 2``.
    fs : float
        Sampling frequency [Hz] (the reciprocal of the sample interval).

    Returns
    -------
    sos : ndarray, shape (ceil(N / 2), 6)
        Sections ``[b0, b1, b2, 1, a1, a2]``, each ``H(z) = (b0 + b1/z + b2/z^2) / (1 + a1/z + a2/z^2)``.

    Raises
    ------
    CamberError
        If the order is not a positive integer, or the cutoff does not lie in ``(0, fs / 2)``.
    """
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 1:
        raise CamberError(f"filters: Butterworth order must be an integer >= 1, not {order!r}")
    cutoff, fs = float(cutoff), float(fs)
    if not (math.isfinite(fs) and fs > 0):
        raise CamberError(f"filters: sampling frequency must be positive and finite, not {fs:g} Hz")
    wn = cutoff / (fs / 2)
    if not 0 < wn < 1:
        raise CamberError(f"filters: cutoff {cutoff:g} Hz must lie between 0 and the Nyquist frequency {fs / 2:g} Hz")
    n = int(order)
    m = np.arange(-n + 1, n, 2, dtype=np.float64)
    p = -np.exp(1j * np.pi * m / (2 * n))                  # analog prototype poles, cutoff 1 rad/s
    warped = 2 * 2.0 * np.tan(np.pi * wn / 2.0)            # prewarped cutoff for fs = 2 (normalised)
    p = warped * p
    k = 1.0 * warped ** n
    fs2 = 2.0 * 2.0
    p_z = (fs2 + p) / (fs2 - p)                            # bilinear transform
    z_z = -np.ones(n)                                      # the zeros at infinity go to Nyquist
    k_z = k * np.real(1.0 / np.prod(fs2 - p))
    return _zpk2sos(z_z, p_z, k_z)


# ---------------------------------------------------------------------------------------------
# filtering


def _check_sos(sos) -> np.ndarray:
    sos = np.atleast_2d(np.asarray(sos, dtype=float))
    if sos.ndim != 2 or sos.shape[1] != 6:
        raise CamberError(f"filters: sos must have shape (n_sections, 6), not {sos.shape}")
    if not np.all(sos[:, 3] == 1):
        raise CamberError("filters: sos[:, 3] (each section's a0) must be all ones")
    return sos


def padlen(sos) -> int:
    """Samples of odd extension at each end used by :func:`sosfiltfilt` (SciPy's default).

    ``3 * (2 * n_sections + 1 - min(#(b2 == 0), #(a2 == 0)))``; the signal must be longer than this.
    """
    sos = _check_sos(sos)
    ntaps = 2 * sos.shape[0] + 1 - min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum()))
    return 3 * ntaps


def sosfilt_zi(sos) -> np.ndarray:
    """Initial states for a unit-step steady state of the cascade (``scipy.signal.sosfilt_zi``).

    Parameters
    ----------
    sos : array_like, shape (n_sections, 6)
        Second-order sections with ``a0 = 1``.

    Returns
    -------
    zi : ndarray, shape (n_sections, 2)
        Transposed-direct-form-II states; scale by the first sample to start in steady state.
    """
    sos = _check_sos(sos)
    zi = np.empty((sos.shape[0], 2))
    scale = 1.0
    for s, (b0, b1, b2, _, a1, a2) in enumerate(sos):
        # steady state of one section: zi = A zi + B (lfilter_zi with the companion matrix of a)
        i_minus_a = np.eye(2) - np.array([[-a1, -a2], [1.0, 0.0]]).T
        zi[s] = scale * np.linalg.solve(i_minus_a, np.array([b1 - a1 * b0, b2 - a2 * b0]))
        scale *= (b0 + b1 + b2) / (1.0 + a1 + a2)          # DC gain of this section
    return zi


def sosfilt(sos, x, zi=None) -> tuple[np.ndarray, np.ndarray] | np.ndarray:
    """Run the cascade once over a 1-D signal (transposed direct form II, like ``scipy.signal.sosfilt``).

    Parameters
    ----------
    sos : array_like, shape (n_sections, 6)
        Second-order sections with ``a0 = 1``.
    x : array_like, shape (n,)
        Samples (any unit; the output has the same unit).
    zi : array_like, shape (n_sections, 2), optional
        Initial states; zero when omitted.

    Returns
    -------
    y : ndarray, shape (n,)
        The filtered samples; with ``zi`` given, ``(y, zf)`` with the final states.
    """
    sos = _check_sos(sos)
    y = np.array(x, dtype=float).ravel().tolist()
    states = np.zeros((sos.shape[0], 2)) if zi is None else np.array(zi, dtype=float).reshape(sos.shape[0], 2)
    zf = np.empty_like(states)
    for s in range(sos.shape[0]):
        b0, b1, b2, _, a1, a2 = (float(c) for c in sos[s])
        s0, s1 = float(states[s, 0]), float(states[s, 1])
        for i, xi in enumerate(y):
            yi = b0 * xi + s0
            s0 = b1 * xi - a1 * yi + s1
            s1 = b2 * xi - a2 * yi
            y[i] = yi
        zf[s] = s0, s1
    out = np.asarray(y, dtype=float)
    return out if zi is None else (out, zf)


def sosfiltfilt(sos, x) -> np.ndarray:
    """Zero-phase forward-backward filtering (``scipy.signal.sosfiltfilt`` with its defaults).

    The signal is extended at each end by :func:`padlen` samples of odd reflection about the end
    value, filtered forward from the steady state of its first sample (:func:`sosfilt_zi`), filtered
    backward from the steady state of the last output, and trimmed. The result has no phase lag and
    the squared magnitude response of ``sos`` (for a Butterworth design: -6 dB at the cutoff).

    Parameters
    ----------
    sos : array_like, shape (n_sections, 6)
        Second-order sections with ``a0 = 1``, e.g. from :func:`butter_lowpass_sos`.
    x : array_like, shape (n,)
        Samples on a uniform grid (any unit; the output has the same unit).

    Returns
    -------
    y : ndarray, shape (n,)
        The filtered samples.

    Raises
    ------
    CamberError
        If ``x`` is not 1-D or has no more than ``padlen(sos)`` samples (SciPy raises ValueError
        there too; callers that accept short signals check the length first).
    """
    sos = _check_sos(sos)
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise CamberError(f"filters: sosfiltfilt filters 1-D signals, not an array of shape {x.shape}")
    edge = padlen(sos)
    if x.size <= edge:
        raise CamberError(f"filters: the signal has {x.size} samples; forward-backward filtering needs more than {edge}")
    ext = np.concatenate((2 * x[0] - x[edge:0:-1], x, 2 * x[-1] - x[-2:-(edge + 2):-1]))
    zi = sosfilt_zi(sos)
    y, _ = sosfilt(sos, ext, zi * ext[0])
    y, _ = sosfilt(sos, y[::-1], zi * y[-1])
    return y[::-1][edge:-edge].copy()
