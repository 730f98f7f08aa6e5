"""FMVSS 126 sine with dwell: the US electronic-stability-control test (49 CFR 571.126).

The procedure, as the rule defines it (paragraph numbers of 49 CFR 571.126 in brackets):

1. **Slowly increasing steer** (SIS) [S7.6]: at a constant 80 +- 2 km/h the handwheel angle grows
   at 13.5 deg/s until the lateral acceleration reaches about 0.5 g, once counterclockwise and once
   clockwise.  From each run the handwheel angle ``A`` that gives a steady lateral acceleration of
   0.3 g is found by linear regression [S7.6.1]; the absolute values are averaged and rounded to
   0.1 deg.  The rule names the method only ("utilizing linear regression"); the fit window
   0.1-0.375 g used here is NHTSA's laboratory test procedure's (TP-126) and :data:`SIS_FIT`.
2. **Sine with dwell** [S7.9]: a 0.7 Hz sine of handwheel angle with a 500 ms dwell at its second
   peak (Figure 1 of the rule), started with the vehicle coasting at 80 +- 2 km/h [S7.9.1], with
   amplitudes 1.5 A [S7.9.3], then + 0.5 A from run to run [S7.9.2] up to the final run, the greater
   of 6.5 A and 270 deg, or 300 deg where 6.5 A would exceed 300 deg [S7.9.4]; two series, the first
   half cycle counterclockwise (left, ``'left-right'``) and clockwise (``'right-left'``) [S7.9].
3. **Post-processing** [S7.11]: 12-pole phaseless Butterworth filters (handwheel angle 10 Hz, yaw
   rate and lateral acceleration 6 Hz) [S7.11.1-S7.11.3]; steering rate by differentiation and a
   0.1 s running average [S7.11.4]; channels zeroed over the 1.0 s "zeroing range" before the first
   instant the steering rate exceeds 75 deg/s for at least 200 ms [S7.11.5]; beginning of steer
   (BOS) where the handwheel angle first reaches 5 deg in the direction of the first half cycle
   [S7.11.6]; completion of steer (COS) where it returns to zero [S7.11.7]; the peak yaw rate
   ``psi_dot_peak``, the first local yaw-rate peak produced by the steering reversal, and the yaw
   rates 1.000 s and 1.750 s after COS by interpolation [S7.11.8]; lateral displacement by double
   integration of the lateral acceleration, velocity and displacement zeroed at BOS, read 1.07 s
   after BOS by interpolation [S5.3.2, S7.11.9].
4. **Criteria**: lateral stability, yaw rate 1.0 s after COS <= 35 % of ``psi_dot_peak`` [S5.2.1]
   and 1.75 s after COS <= 20 % [S5.2.2], in every run; responsiveness, lateral displacement 1.07 s
   after BOS >= 1.83 m (GVWR <= 3500 kg) or >= 1.52 m (GVWR > 3500 kg) in every run of amplitude
   5 A or more [S5.3.1].

A model with a ``handwheel_angle`` input is driven through it; a model with road-wheel steer only
gets the handwheel angle divided by the option ``steering_ratio`` (default 16).  Angles in rad and
+ counterclockwise/left (ISO 8855).  The rule's thresholds are signed in its own convention (BOS at
-5 deg for a counterclockwise first half cycle [S7.11.6], the rule taking clockwise handwheel angle as
positive); here every run is measured on ``direction x angle`` (``direction`` +1 for a counterclockwise
first half cycle), so ``direction x angle >= 5 deg`` is the same instant.  Speeds in m/s; lateral
acceleration the body-y acceleration of the model's reference point (its ``lateral_acceleration``
output: a kinematic acceleration, so the rule's roll and sensor-placement corrections [S7.11.3] are
not needed).  For every bundled model that reference point is the centre of gravity: the single
track's ``a_y = v_y' + v_x r`` at its centre of mass (the kinematic variant's without the steer-rate
term), Maalej model A's ``a_y`` at the sprung body's centre of mass, body axes.  Drive torques are zero while coasting; during SIS (the rule's constant speed) a
feed-forward drive force holds the speed where the model has drive torques (option ``sis_hold_speed``).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from camber.codegen import road
from camber.symbolic.errors import CamberError

from .base import Maneuver, ManeuverResult, Need, Option, signal
from .binding import scaled, steer_input_names, steer_inputs_for, steering_ratio, time_input, torque_inputs_for, wheel_loads

__all__ = ["SineWithDwell", "sine_with_dwell_angle", "amplitude_series", "final_amplitude", "sis_angle",
           "phaseless_butterworth", "steer_events", "sine_with_dwell_metrics", "lateral_displacement",
           "FREQUENCY", "DWELL", "SIS_RATE", "SIS_TARGET", "SIS_END", "SIS_FIT", "YAW_RATE_LIMITS",
           "DISPLACEMENT_LIMITS", "DISPLACEMENT_TIME", "RESPONSIVENESS_SCALAR"]

G = 9.80665
DEG = math.pi / 180.0

#: sine frequency [Hz] and dwell at the second peak [s] (S7.9, Figure 1)
FREQUENCY = 0.7
DWELL = 0.5
#: SIS handwheel rate [rad/s] (S7.6: 13.5 deg/s), target and end lateral accelerations [m/s^2]
SIS_RATE = 13.5 * DEG
SIS_TARGET = 0.3 * G                  # S7.6.1
SIS_END = 0.5 * G                     # S7.6 "approximately 0.5 g"
#: lateral-acceleration window of the SIS regression [m/s^2] (NHTSA TP-126; the rule: "linear regression")
SIS_FIT = (0.1 * G, 0.375 * G)
#: S7.9.3, S7.9.2: first scalar and step; S7.9.4: 270 deg and the 300 deg cap [rad]
SCALAR_START, SCALAR_STEP, SCALAR_END = 1.5, 0.5, 6.5
FINAL_MIN, FINAL_CAP = 270.0 * DEG, 300.0 * DEG
#: S5.2.1, S5.2.2: {seconds after COS: largest yaw-rate ratio}
YAW_RATE_LIMITS = {1.0: 0.35, 1.75: 0.20}
#: S5.3.1: lateral displacement [m] at 1.07 s after BOS, for GVWR <= 3500 kg and above
DISPLACEMENT_LIMITS = {"light": 1.83, "heavy": 1.52}
DISPLACEMENT_GVWR = 3500.0
DISPLACEMENT_TIME = 1.07
RESPONSIVENESS_SCALAR = 5.0
#: S7.11.1-S7.11.3: cutoff frequencies [Hz] of the 12-pole phaseless Butterworth filters
CUTOFF = {"handwheel": 10.0, "yaw_rate": 6.0, "lateral_acceleration": 6.0}
#: S7.11.4-S7.11.6: running-average window [s], rate threshold [rad/s] held for [s], zeroing range [s], BOS angle [rad]
MERGE_ANGLE = 1.0 * DEG           # a 0.5 A step closer than this to the final amplitude is left out
RATE_AVERAGE, RATE_THRESHOLD, RATE_HOLD, ZEROING_RANGE, BOS_ANGLE = 0.1, 75.0 * DEG, 0.2, 1.0, 5.0 * DEG
#: S7.6, S7.9.1: speed tolerance [m/s] (80 +- 2 km/h)
SPEED_TOLERANCE = 2.0 / 3.6
DIRECTIONS = {"left-right": 1, "right-left": -1}


# ---------------------------------------------------------------------------------------------
# the input


def sine_with_dwell_angle(amplitude: float, frequency: float = FREQUENCY, dwell: float = DWELL,
                          start: float = 0.0, direction: int = 1) -> road.TimeInput:
    """The sine-with-dwell handwheel angle of 49 CFR 571.126 S7.9, Figure 1.

    ``direction * amplitude * sin(2 pi f (t - start))`` up to the second peak (``t - start = 3/(4f)``),
    held at ``-direction * amplitude`` for ``dwell``, then the sine's last quarter to zero at the
    completion of steer ``start + 1/f + dwell``; zero before ``start`` and after.

    Parameters
    ----------
    amplitude : float
        Handwheel amplitude [rad] (> 0).
    frequency : float
        Sine frequency f [Hz] (the rule: 0.7).
    dwell : float
        Hold at the second peak [s] (the rule: 0.5).
    start : float
        Time the sine begins [s].
    direction : {1, -1}
        Sense of the first half cycle: +1 counterclockwise (left, + in ISO 8855), -1 clockwise.

    Returns
    -------
    TimeInput
        Handwheel angle [rad] and its analytic derivative [rad/s].
    """
    if not (math.isfinite(amplitude) and amplitude > 0):
        raise CamberError(f"sine with dwell: amplitude must be positive, got {amplitude}")
    if not (math.isfinite(frequency) and frequency > 0):
        raise CamberError(f"sine with dwell: frequency must be positive, got {frequency}")
    if not (math.isfinite(dwell) and dwell >= 0):
        raise CamberError(f"sine with dwell: dwell must be >= 0, got {dwell}")
    if direction not in (1, -1):
        raise CamberError(f"sine with dwell: direction must be 1 or -1, got {direction}")
    w, k = 2 * math.pi * frequency, direction * amplitude
    t_peak2 = start + 0.75 / frequency            # the second peak: the dwell begins
    t_cos = start + 1.0 / frequency + dwell       # completion of steer

    def phase(t):
        # the sine's own time: it stops during the dwell and resumes after it
        return np.where(t <= t_peak2, t - start, np.where(t <= t_peak2 + dwell, 0.75 / frequency, t - start - dwell))

    def value(t):
        t = np.asarray(t, float)
        on = (t >= start) & (t <= t_cos)
        return np.where(on, k * np.sin(w * phase(t)), 0.0)

    def derivative(t):
        t = np.asarray(t, float)
        moving = ((t >= start) & (t < t_peak2)) | ((t > t_peak2 + dwell) & (t <= t_cos))
        return np.where(moving, k * w * np.cos(w * phase(t)), 0.0)

    return road.TimeInput(value, derivative, f"sine with dwell {amplitude / DEG:.1f} deg at {frequency:g} Hz, "
                          f"dwell {dwell:g} s", shortest_period=1.0 / frequency)


def final_amplitude(A: float) -> float:
    """The final run's handwheel amplitude [rad] for SIS angle ``A`` [rad] (49 CFR 571.126 S7.9.4).

    The greater of 6.5 A and 270 deg, provided 6.5 A <= 300 deg; 300 deg when 6.5 A exceeds 300 deg.
    """
    if not (math.isfinite(A) and A > 0):
        raise CamberError(f"sine with dwell: the SIS angle A must be positive, got {A}")
    if SCALAR_END * A > FINAL_CAP:
        return FINAL_CAP
    return max(SCALAR_END * A, FINAL_MIN)


def amplitude_series(A: float, final: float | None = None, start: float = SCALAR_START,
                     step: float = SCALAR_STEP) -> list[tuple[float, float]]:
    """The runs of one sine-with-dwell series: ``[(scalar, amplitude [rad])]``.

    ``start`` A (S7.9.3: 1.5 A), then + ``step`` A from run to run (S7.9.2: 0.5 A) while below the
    final amplitude, then the final run itself (S7.9.4, :func:`final_amplitude`, or ``final``).  A step
    within :data:`MERGE_ANGLE` (1 deg) of the final amplitude is dropped: for 6.5 A just under 270 deg
    the series would otherwise end with two practically equal runs (e.g. 269.8 and 270 deg).

    Parameters
    ----------
    A : float
        SIS handwheel angle at 0.3 g [rad].
    final : float, optional
        Final amplitude [rad]; default the rule's.
    start, step : float
        First scalar and increment [-].
    """
    top = final_amplitude(A) if final is None else float(final)
    if not (math.isfinite(top) and top > 0):
        raise CamberError(f"sine with dwell: option 'max_amplitude' must be positive, got {final}")
    if not (step > 0 and start > 0):
        raise CamberError("sine with dwell: options 'scalar_start' and 'scalar_step' must be positive")
    runs, k = [], 0
    while (start + k * step) * A < top - MERGE_ANGLE:
        s = start + k * step
        runs.append((s, s * A))
        k += 1
    runs.append((top / A, top))
    return runs


# ---------------------------------------------------------------------------------------------
# post-processing (S7.11)


def phaseless_butterworth(x: np.ndarray, dt: float, cutoff: float) -> np.ndarray:
    """12-pole phaseless Butterworth low-pass (S7.11.1-S7.11.3): a 6th-order filter run forward and back.

    Parameters
    ----------
    x : array
        Samples on a uniform grid.
    dt : float
        Sample interval [s].
    cutoff : float
        Cutoff frequency [Hz] (must be below the Nyquist frequency ``0.5/dt``).
    """
    from .filters import butter_lowpass_sos, sosfiltfilt   # NumPy only: SciPy is not a core dependency

    x = np.asarray(x, float)
    nyquist = 0.5 / dt
    if not 0 < cutoff < nyquist:
        raise CamberError(f"sine with dwell: filter cutoff {cutoff} Hz must lie below the Nyquist frequency {nyquist:g} Hz")
    sos = butter_lowpass_sos(6, cutoff, 2 * nyquist)   # == scipy.signal.butter(6, cutoff / nyquist, output="sos")
    return sosfiltfilt(sos, x) if x.size > 3 * (2 * sos.shape[0] + 1) else x.copy()


def _crossing(t: np.ndarray, y: np.ndarray, level: float, after: int = 0) -> tuple[float, int]:
    """First time (interpolated) at or after index ``after`` where ``y`` reaches ``level`` from below."""
    idx = np.nonzero(y[after:] >= level)[0]
    if idx.size == 0:
        return math.nan, -1
    i = after + int(idx[0])
    if i == 0 or y[i - 1] >= level:
        return float(t[i]), i
    if y[i] == level and i >= 2 and y[i - 1] != y[i - 2]:
        # a signal that stops exactly at the level (the steer at COS): extrapolate the last slope
        tx = t[i - 1] + (level - y[i - 1]) * (t[i - 1] - t[i - 2]) / (y[i - 1] - y[i - 2])
        return float(min(max(tx, t[i - 1]), t[i])), i
    return float(t[i - 1] + (level - y[i - 1]) * (t[i] - t[i - 1]) / (y[i] - y[i - 1])), i


def steer_events(t, handwheel, direction: int) -> dict:
    """Zeroing range, beginning and completion of steer, and steering reversal of one run (S7.11.4-S7.11.7).

    Parameters
    ----------
    t : array
        Uniform sample times [s].
    handwheel : array
        Filtered handwheel angle [rad] (+ counterclockwise).
    direction : {1, -1}
        Sense of the first half cycle (+1 counterclockwise).

    Returns
    -------
    dict
        ``zeroing_end`` [s] (S7.11.5.1: first instant the 0.1 s running average of the steering rate
        exceeds 75 deg/s and stays above it for 200 ms; when no instant qualifies, as at small
        amplitudes in simulation, the first instant the steering moves), ``bos`` [s] (S7.11.6: the
        angle first reaches 5 deg in the first half cycle's direction), ``reversal`` [s] (the angle
        changes sign), ``cos`` [s] (S7.11.7: the angle returns to zero after the dwell); times
        interpolated.  NaN where an event is not found.
    """
    t = np.asarray(t, float)
    d = direction * np.asarray(handwheel, float)
    dt = float(t[1] - t[0])
    rate = np.gradient(d, dt)
    n_avg = max(1, int(round(RATE_AVERAGE / dt)))
    # S7.11.4: 0.1 s running average, centred (the record is post-processed, as the rule's
    # phaseless filters are).  Centred rather than trailing on purpose: the zeroing range
    # (S7.11.5) is the 1.0 s of rest before the steer, and a trailing average crosses 75 deg/s up
    # to 0.1 s late (75 ms for a rate step) - after BOS at the rule's rates (5 deg at 350 deg/s is
    # 14 ms) - so the zeroed mean would take in part of the steer; the centred one ends the range
    # at the steer's onset (25 ms early for a rate step, a zero-phase shift of the same average).
    rate = np.convolve(rate, np.ones(n_avg) / n_avg, mode="same")
    above = np.abs(rate) > RATE_THRESHOLD
    n_hold = max(1, int(round(RATE_HOLD / dt)))
    i_zero = -1
    starts = np.nonzero(above & ~np.concatenate(([False], above[:-1])))[0]
    for i in starts:                                                      # S7.11.5.1
        if i + n_hold <= above.size and np.all(above[i:i + n_hold]):
            i_zero = int(i)
            break
    i_peak1 = int(np.argmax(d))
    if i_zero < 0 or i_zero > i_peak1:
        moving = np.nonzero(np.abs(d - d[0]) > 1e-9 + 1e-6 * np.max(np.abs(d)))[0]
        i_zero = max(int(moving[0]) - 1, 0) if moving.size else 0
    bos, i_bos = _crossing(t, d, BOS_ANGLE, i_zero)                       # S7.11.6
    rev, i_rev = (math.nan, -1) if i_bos < 0 else _crossing(t, -d, 0.0, i_bos)
    if i_rev >= 0 and d[i_rev] == 0.0:
        # reversal: where the angle goes negative, not a touch of zero
        nz = np.nonzero(d[i_rev:] < 0)[0]
        rev, i_rev = (math.nan, -1) if nz.size == 0 else _crossing(t, -d, 1e-12 * np.max(np.abs(d)), i_rev)
    cos = math.nan
    if i_rev >= 0:
        i_neg = i_rev + int(np.argmin(d[i_rev:]))                         # the second peak (dwell)
        cos, _ = _crossing(t, d, 0.0, i_neg)                              # S7.11.7
    return {"zeroing_end": float(t[i_zero]), "bos": bos, "reversal": rev, "cos": cos,
            "zeroing_start": float(max(t[0], t[i_zero] - ZEROING_RANGE))}


def _interp(t, y, at: float) -> float:
    if not (math.isfinite(at) and t[0] <= at <= t[-1]):
        return math.nan
    return float(np.interp(at, t, y))


def lateral_displacement(t, lateral_acceleration, bos: float, at: float = DISPLACEMENT_TIME) -> float:
    """Lateral displacement [m] ``at`` seconds after BOS by double integration of the lateral acceleration.

    49 CFR 571.126 S5.3.2 and S7.11.9: lateral velocity by integrating the (filtered, zeroed)
    lateral acceleration, zeroed at BOS; displacement by integrating that velocity, zeroed at BOS;
    the value 1.07 s after BOS by interpolation.  Trapezoidal rule on the samples, the BOS value
    interpolated.

    Parameters
    ----------
    t : array
        Uniform sample times [s].
    lateral_acceleration : array
        Body-y acceleration of the model's reference point [m/s^2] (its ``lateral_acceleration``
        output: the centre of gravity for every bundled model, see the module docstring).
    bos : float
        Beginning of steer [s].
    at : float
        Time after BOS [s] (the rule: 1.07).
    """
    t = np.asarray(t, float)
    a = np.asarray(lateral_acceleration, float)
    end = bos + at
    if not (math.isfinite(bos) and t[0] <= bos and end <= t[-1]):
        return math.nan
    inside = (t > bos) & (t < end)
    tt = np.concatenate(([bos], t[inside], [end]))
    aa = np.interp(tt, t, a)
    h = np.diff(tt)
    v = np.concatenate(([0.0], np.cumsum(0.5 * (aa[1:] + aa[:-1]) * h)))
    y = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * h)))
    return float(y[-1])


def sine_with_dwell_metrics(t, handwheel, yaw_rate, lateral_acceleration, direction: int,
                            filtering: bool = True) -> dict:
    """The metrics of one sine-with-dwell run (49 CFR 571.126 S5.2, S5.3, S7.11).

    Parameters
    ----------
    t : array
        Uniform sample times [s].
    handwheel : array
        Handwheel angle [rad], + counterclockwise.
    yaw_rate : array
        Yaw rate [rad/s], + to the left.
    lateral_acceleration : array
        Body-y acceleration at the centre of gravity [m/s^2], + to the left.
    direction : {1, -1}
        Sense of the first half cycle (+1 counterclockwise, 'left-right').
    filtering : bool
        Apply the rule's filters (S7.11.1-S7.11.3) first; off for exact checks on synthetic signals.

    Returns
    -------
    dict
        ``bos``, ``cos``, ``reversal``, ``zeroing_end`` [s]; ``yaw_rate_peak`` [rad/s] (signed: the
        first local peak after the steering reversal, S7.11.8); ``yaw_rate_1_0`` and
        ``yaw_rate_1_75`` [rad/s] (signed, at COS + 1.000 s and + 1.750 s); ``yaw_rate_ratio_1_0``
        and ``yaw_rate_ratio_1_75`` [-] (yaw rate over ``yaw_rate_peak``: positive while the yaw
        continues in the sense of the peak); ``lateral_displacement`` [m] at BOS + 1.07 s, positive
        in the first half cycle's direction (S5.3.2, S7.11.9).
    """
    t = np.asarray(t, float)
    if direction not in (1, -1):
        raise CamberError(f"sine with dwell: direction must be 1 or -1, got {direction}")
    if t.size < 4:
        raise CamberError("sine with dwell: need at least 4 samples")
    dt = float(t[1] - t[0])
    hw, r, ay = (np.asarray(x, float) for x in (handwheel, yaw_rate, lateral_acceleration))
    if filtering:
        hw = phaseless_butterworth(hw, dt, CUTOFF["handwheel"])
        r = phaseless_butterworth(r, dt, CUTOFF["yaw_rate"])
        ay = phaseless_butterworth(ay, dt, CUTOFF["lateral_acceleration"])
    ev = steer_events(t, hw, direction)
    zr = (t >= ev["zeroing_start"]) & (t <= ev["zeroing_end"])            # S7.11.5.2 zeroing range
    if np.any(zr):
        hw, r, ay = hw - hw[zr].mean(), r - r[zr].mean(), ay - ay[zr].mean()
        ev.update({k: v for k, v in steer_events(t, hw, direction).items() if k not in ("zeroing_end", "zeroing_start")})
    peak, t_peak = math.nan, math.nan
    if math.isfinite(ev["reversal"]):                                     # S7.11.8
        i0 = int(np.searchsorted(t, ev["reversal"]))
        s = -direction * r[i0:]
        local = np.nonzero((s[1:-1] > 0) & (s[1:-1] >= s[:-2]) & (s[1:-1] > s[2:]))[0]
        j = int(local[0]) + 1 if local.size else int(np.argmax(s))
        peak, t_peak = float(r[i0 + j]), float(t[i0 + j])
    out = dict(ev)
    out["yaw_rate_peak"], out["yaw_rate_peak_time"] = peak, t_peak
    for after, key in ((1.0, "1_0"), (1.75, "1_75")):
        value = _interp(t, r, ev["cos"] + after)
        out[f"yaw_rate_{key}"] = value
        out[f"yaw_rate_ratio_{key}"] = value / peak if math.isfinite(peak) and peak != 0 else math.nan
    out["lateral_displacement"] = direction * lateral_displacement(t, ay, ev["bos"])
    return out


def sis_angle(handwheel, lateral_acceleration, direction: int = 1, target: float = SIS_TARGET,
              window: tuple = SIS_FIT) -> tuple[float, float, float]:
    """Handwheel angle [rad] of a slowly-increasing-steer run that gives ``target`` lateral acceleration.

    49 CFR 571.126 S7.6.1: linear regression of the lateral acceleration on the handwheel angle,
    here over the samples from the first time ``|a_y|`` reaches ``window[0]`` to the first time it
    reaches ``window[1]`` (0.1-0.375 g, NHTSA TP-126), evaluated at ``target`` (0.3 g).

    Parameters
    ----------
    handwheel : array
        Handwheel angle [rad] (+ counterclockwise).
    lateral_acceleration : array
        Lateral acceleration [m/s^2] (+ left).
    direction : {1, -1}
        +1 counterclockwise steer (positive angles and accelerations), -1 clockwise.
    target : float
        Lateral acceleration [m/s^2] whose angle is wanted.
    window : (float, float)
        Fit range of ``|a_y|`` [m/s^2].

    Returns
    -------
    (A, slope, intercept)
        A [rad] (positive), the fitted slope [m/s^2/rad] and intercept [m/s^2] of
        ``direction * a_y = slope * direction * angle + intercept``.
    """
    d = direction * np.asarray(handwheel, float)
    a = direction * np.asarray(lateral_acceleration, float)
    lo, hi = window
    reach = np.nonzero(a >= hi)[0]
    if reach.size == 0:
        raise CamberError(f"slowly increasing steer: the lateral acceleration never reached {hi / G:.3g} g "
                          f"(largest {np.max(a) / G:.3g} g); raise option 'sis_max_angle'")
    start = np.nonzero(a >= lo)[0][0]
    sel = slice(int(start), int(reach[0]) + 1)
    if reach[0] - start < 3:
        raise CamberError("slowly increasing steer: fewer than 3 samples in the regression window; reduce option 'dt'")
    slope, intercept = np.polyfit(d[sel], a[sel], 1)
    if slope <= 0:
        raise CamberError("slowly increasing steer: the lateral acceleration does not grow with the steer")
    return float((target - intercept) / slope), float(slope), float(intercept)


# ---------------------------------------------------------------------------------------------
# the manoeuvre


class SineWithDwell(Maneuver):
    """FMVSS 126 sine with dwell (49 CFR 571.126 S5.2, S5.3, S7.6, S7.9, S7.11): see the module docstring.

    Runs the slowly increasing steer to find A (unless ``sis_angle`` is given), then the series of
    sine-with-dwell runs; metrics per run (table ``runs``), the worst ratios and displacements, the
    verdicts ``passed_lateral_stability`` (S5.2), ``passed_responsiveness`` (S5.3) and ``passed``.
    """

    name = "sine-with-dwell"
    description = ("FMVSS 126 sine with dwell: SIS to 0.3 g for A, then 0.7 Hz sine with a 500 ms dwell from 1.5 A "
                   "in 0.5 A steps, coasting from 80 km/h; yaw-rate ratios at COS + 1.0/1.75 s, lateral "
                   "displacement at BOS + 1.07 s")
    standard = "49 CFR 571.126 (FMVSS No. 126) S5.2, S5.3, S7.6, S7.9, S7.11"
    options = {
        "speed": Option(80.0 / 3.6, "m/s", "entry speed, coasting (S7.9.1: 80 +- 2 km/h); also the SIS speed (S7.6)"),
        "directions": Option("both", "", "series to run: first half cycle counterclockwise (left-right), clockwise "
                             "(right-left) or both (S7.9)", choices=("both", "left-right", "right-left")),
        "sis_angle": Option(None, "rad", "handwheel angle A at 0.3 g; default: measured by the slowly increasing "
                            "steer (S7.6.1)"),
        "max_amplitude": Option(None, "rad", "handwheel amplitude of the final run; default the rule's: the greater "
                                "of 6.5 A and 270 deg, 300 deg if 6.5 A > 300 deg (S7.9.4)"),
        "scalar_start": Option(SCALAR_START, "", "first amplitude in units of A (S7.9.3: 1.5)"),
        "scalar_step": Option(SCALAR_STEP, "", "amplitude increment in units of A (S7.9.2: 0.5)"),
        "frequency": Option(FREQUENCY, "Hz", "sine frequency (S7.9: 0.7)"),
        "dwell": Option(DWELL, "s", "dwell at the second peak (S7.9: 0.5)"),
        "steering_ratio": Option(16.0, "", "handwheel / road-wheel angle for a model without a handwheel input "
                                 "(a model's own handwheel ratio is used otherwise)"),
        "gvwr": Option(None, "kg", "gross vehicle weight rating; selects the S5.3.1 displacement limit (1.83 m up "
                       "to 3500 kg, 1.52 m above); default a light vehicle (<= 3500 kg)"),
        "sis_rate": Option(SIS_RATE, "rad/s", "SIS handwheel rate (S7.6: 13.5 deg/s)"),
        "sis_max_angle": Option(2 * math.pi, "rad", "SIS stops here if 0.5 g is not reached first"),
        "sis_hold_speed": Option(True, "", "hold the SIS speed constant (S7.6) with a feed-forward drive force "
                                 "where the model has drive torques"),
        "steer_start": Option(1.0, "s", "time the steer begins (straight running before: the 1.0 s zeroing range "
                              "of S7.11.5.2)"),
        "filtering": Option(True, "", "apply the rule's 12-pole phaseless Butterworth filters (S7.11.1-S7.11.3)"),
        "dt": Option(1e-3, "s", "integration step and sample interval"),
        "integrator": Option("rk4", "", "integration method", choices=("rk4", "rk2", "semi-implicit", "euler", "cvodes")),
    }
    needs = (Need("input", ("handwheel_angle", "steer_angle"), axle="front", why="the steering-wheel input"),
             Need("output", ("lateral_acceleration",), why="the SIS regression and the lateral displacement"),
             Need("state", ("yaw_rate",), why="the yaw-rate ratios"),
             Need("state", ("longitudinal_speed",), why="the test is run from 80 km/h"))

    # -- helpers -------------------------------------------------------------------------------

    def _validate(self) -> None:
        for key in ("speed", "frequency", "steering_ratio", "sis_rate", "sis_max_angle", "dt", "scalar_start",
                    "scalar_step"):
            v = self.values[key]
            if not v > 0:
                raise CamberError(f"manoeuvre '{self.name}': option '{key}' must be positive, got {v}")
        for key in ("sis_angle", "max_amplitude", "gvwr"):
            v = self.values[key]
            if v is not None and not v > 0:
                raise CamberError(f"manoeuvre '{self.name}': option '{key}' must be positive, got {v}")
        if self.dwell < 0 or self.steer_start < 0:
            raise CamberError(f"manoeuvre '{self.name}': options 'dwell' and 'steer_start' must be >= 0")

    def handwheel_ratio(self, cm, params=None) -> float:
        """Handwheel / road-wheel ratio [-]: the model's handwheel ratio, else the option ``steering_ratio``."""
        _, hand = steer_input_names(cm)
        return steering_ratio(cm, params) if hand else float(self.steering_ratio)

    def _simulate(self, cm, inputs: dict, t0: float, t1: float, x0, p):
        from camber.codegen.simulate import simulate

        n = max(2, int(round((t1 - t0) / self.dt)))
        t = t0 + self.dt * np.arange(n + 1)
        return simulate(cm, t, inputs, x0=x0, params=p, method=self.integrator)

    def _steer(self, cm, handwheel: road.TimeInput, ratio: float, p) -> dict:
        return steer_inputs_for(cm, scaled(handwheel, 1.0 / ratio), p, what=f"manoeuvre '{self.name}'")

    def _sis(self, cm, p, x0, direction: int, ratio: float):
        """One SIS run (S7.6): the handwheel ramps at ``sis_rate`` from ``steer_start`` until |a_y| = 0.5 g."""
        from camber.codegen.simulate import SimulationResult

        t_s, rate = self.steer_start, direction * self.sis_rate
        ramp = time_input(lambda t: rate * np.maximum(np.asarray(t, float) - t_s, 0.0),
                          lambda t: np.where(np.asarray(t, float) > t_s, rate, 0.0), name="SIS ramp")
        inputs = self._steer(cm, ramp, ratio, p)
        t_max = t_s + self.sis_max_angle / self.sis_rate
        chunks, t0, x = [], 0.0, x0
        while True:                                   # simulate in chunks until 0.5 g (S7.6)
            t1 = min(t0 + 2.0, t_max)
            res = self._simulate(cm, inputs, t0, t1, x, p)
            chunks.append(res)
            ay = signal(res, cm, "lateral_acceleration")
            if np.max(direction * ay) >= SIS_END or t1 >= t_max - 1e-9:
                break
            x, t0 = np.array([res[n][-1] for n in cm.state_names]), float(res.t[-1])
        res = chunks[0] if len(chunks) == 1 else SimulationResult(
            np.concatenate([chunks[0].t] + [c.t[1:] for c in chunks[1:]]),
            {k: np.concatenate([chunks[0].data[k]] + [c.data[k][1:] for c in chunks[1:]]) for k in chunks[0].data},
            chunks[0].units, chunks[0].model, chunks[0].method, chunks[0].groups)
        res = _head(res, cm, direction)
        if self.sis_hold_speed and cm.interface.names("input", "drive_torque"):
            # constant speed (S7.6): a feed-forward drive force m (-dU/dt) of the coasting run
            U = signal(res, cm, "longitudinal_speed")
            mass = sum(wheel_loads(cm, self.speed, p)[n] for n in cm.interface.names("input", "drive_torque")) / G
            dUdt = np.gradient(U, res.t)
            n_avg = max(1, int(round(0.1 / self.dt)))
            force = np.maximum(-mass * np.convolve(dUdt, np.ones(n_avg) / n_avg, mode="same"), 0.0)
            tt = res.t
            drive = time_input(lambda t: np.interp(t, tt, force), name="SIS speed-hold drive force")
            inputs = dict(inputs, **torque_inputs_for(cm, "drive_torque", drive, self.speed, p))
            res = _head(self._simulate(cm, inputs, 0.0, float(res.t[-1]), x0, p), cm, direction)
        return res, ramp

    # -- run -----------------------------------------------------------------------------------

    def run(self, cm, params=None, progress: Callable[[str], None] | None = None) -> ManeuverResult:
        """Run SIS (unless ``sis_angle`` is given) and the sine-with-dwell series on ``cm``.

        Parameters
        ----------
        cm : CompiledModel
            A moving vehicle with a steering input, a yaw-rate state and a lateral-acceleration output.
        params : dict or array, optional
            Parameter overrides.
        progress : callable, optional
            Called with a line of text before each stage.
        """
        from .open_loop import initial_state

        self.check(cm)
        self._validate()
        say = progress or (lambda text: None)
        p = cm.parameter_vector(params)
        ratio = self.handwheel_ratio(cm, p)
        x0 = initial_state(cm, self.speed, p)
        runs, metrics, units, notes = {}, {}, {}, []
        dirs = [1, -1] if self.directions == "both" else [DIRECTIONS[self.directions]]
        sis = {}
        if self.sis_angle is None:
            for d in (1, -1):                                             # S7.6: both senses
                say(f"{self.name}: slowly increasing steer, {'counterclockwise' if d > 0 else 'clockwise'}")
                res, ramp = self._sis(cm, p, x0, d, ratio)
                key = "sis_left" if d > 0 else "sis_right"
                runs[key] = res
                hw = ramp(res.t)
                ay = signal(res, cm, "lateral_acceleration")
                if self.filtering:
                    ay = phaseless_butterworth(ay, self.dt, CUTOFF["lateral_acceleration"])
                A_d, slope, icpt = sis_angle(hw, ay, d)
                U = signal(res, cm, "longitudinal_speed")
                sis[key] = dict(A=A_d, slope=slope, intercept=icpt, hw=hw, ay=ay,
                                speed_range=(float(U.min()), float(U.max())))
            # S7.6.1: each A to 0.1 deg, their mean of absolute values rounded to 0.1 deg
            raw = float(np.mean([s["A"] for s in sis.values()]))
            A = round(float(np.mean([round(s["A"] / DEG, 1) for s in sis.values()])), 1) * DEG
            lo = min(s["speed_range"][0] for s in sis.values())
            hi = max(s["speed_range"][1] for s in sis.values())
            metrics.update({"sis_angle_left": sis["sis_left"]["A"], "sis_angle_right": sis["sis_right"]["A"],
                            "sis_angle_unrounded": raw, "sis_speed_min": lo, "sis_speed_max": hi})
            units.update({"sis_angle_left": "rad", "sis_angle_right": "rad", "sis_angle_unrounded": "rad",
                          "sis_speed_min": "m/s", "sis_speed_max": "m/s"})
            if hi - self.speed > SPEED_TOLERANCE or self.speed - lo > SPEED_TOLERANCE:
                notes.append(f"SIS speed {lo * 3.6:.1f}-{hi * 3.6:.1f} km/h leaves the rule's "
                             f"{self.speed * 3.6:.0f} +- 2 km/h (S7.6)")
        else:
            A = float(self.sis_angle)
        metrics["A"], units["A"] = A, "rad"
        series = amplitude_series(A, self.max_amplitude, self.scalar_start, self.scalar_step)
        limit = DISPLACEMENT_LIMITS["heavy" if (self.gvwr or 0) > DISPLACEMENT_GVWR else "light"]
        f, dwell, t_s = self.frequency, self.dwell, self.steer_start
        t_end = t_s + 1.0 / f + dwell + max(YAW_RATE_LIMITS) + 0.25
        rows, handwheels = [], {}
        for d in dirs:
            label = "left" if d > 0 else "right"
            for k, (scalar, amp) in enumerate(series):
                say(f"{self.name}: {label}-first run {k + 1}/{len(series)}, {scalar:.2f} A = {amp / DEG:.1f} deg")
                hwin = sine_with_dwell_angle(amp, f, dwell, t_s, d)
                res = self._simulate(cm, self._steer(cm, hwin, ratio, p), 0.0, t_end, x0, p)
                key = f"swd_{label}_{scalar:.2f}"
                runs[key], handwheels[key] = res, hwin
                m = sine_with_dwell_metrics(res.t, hwin(res.t), signal(res, cm, "yaw_rate"),
                                            signal(res, cm, "lateral_acceleration"), d, self.filtering)
                m["lateral_displacement_trajectory"] = d * self._path_offset(cm, res, m["bos"])
                m.update(direction=d, scalar=scalar, amplitude=amp, run=key)
                m["passed_1_0"] = bool(m["yaw_rate_ratio_1_0"] <= YAW_RATE_LIMITS[1.0])      # S5.2.1
                m["passed_1_75"] = bool(m["yaw_rate_ratio_1_75"] <= YAW_RATE_LIMITS[1.75])   # S5.2.2
                m["responsiveness_applies"] = bool(scalar >= RESPONSIVENESS_SCALAR - 1e-9)
                m["passed_displacement"] = bool(m["lateral_displacement"] >= limit) if m["responsiveness_applies"] else None
                m["speed_at_cos"] = _interp(res.t, signal(res, cm, "longitudinal_speed"), m["cos"])
                rows.append(m)
        stab = all(r["passed_1_0"] and r["passed_1_75"] for r in rows)
        resp_rows = [r for r in rows if r["responsiveness_applies"]]
        resp = all(r["passed_displacement"] for r in resp_rows) if resp_rows else None
        if not resp_rows:
            notes.append(f"no run reached {RESPONSIVENESS_SCALAR:g} A: responsiveness (S5.3.1) not assessed")
        passed = stab and resp is not False
        finite = [r for r in rows if math.isfinite(r["yaw_rate_ratio_1_0"])]
        metrics.update({
            "runs_count": len(rows),
            "max_yaw_rate_ratio_1_0": max((r["yaw_rate_ratio_1_0"] for r in finite), default=math.nan),
            "max_yaw_rate_ratio_1_75": max((r["yaw_rate_ratio_1_75"] for r in finite), default=math.nan),
            "min_lateral_displacement_5A": min((r["lateral_displacement"] for r in resp_rows), default=math.nan),
            "lateral_displacement_limit": limit,
            "passed_lateral_stability": stab, "passed_responsiveness": resp, "passed": passed,
            "runs": [{k: v for k, v in r.items()} for r in rows]})
        units.update({"runs_count": "", "max_yaw_rate_ratio_1_0": "1", "max_yaw_rate_ratio_1_75": "1",
                      "min_lateral_displacement_5A": "m", "lateral_displacement_limit": "m",
                      "passed_lateral_stability": "", "passed_responsiveness": "", "passed": ""})
        cols = ("direction", "scalar", "amplitude", "bos", "cos", "yaw_rate_peak", "yaw_rate_1_0", "yaw_rate_1_75",
                "yaw_rate_ratio_1_0", "yaw_rate_ratio_1_75", "lateral_displacement",
                "lateral_displacement_trajectory", "speed_at_cos")
        table = {c: [float(r[c]) for r in rows] for c in cols}
        table["passed_1_0"] = [float(r["passed_1_0"]) for r in rows]
        table["passed_1_75"] = [float(r["passed_1_75"]) for r in rows]
        table["passed_displacement"] = [math.nan if r["passed_displacement"] is None else float(r["passed_displacement"])
                                        for r in rows]
        tables = {"runs": table}
        figures = [("sine_with_dwell_histories", lambda: _draw_histories(cm, runs, rows, handwheels)),
                   ("yaw_rate_ratio", lambda: _draw_ratios(rows)),
                   ("lateral_displacement", lambda: _draw_displacement(rows, limit))]
        if sis:
            figures.append(("slowly_increasing_steer", lambda: _draw_sis(sis, A)))
        return self.result(cm, runs=runs, metrics=metrics, units=units, tables=tables, figures=figures,
                           passed=passed, notes=notes)

    @staticmethod
    def _path_offset(cm, res, bos: float) -> float:
        """Offset [m] of the reference point from its straight path at BOS, 1.07 s after BOS (the trajectory)."""
        from .base import has_signal

        if not (has_signal(cm, "state", "position_x") and has_signal(cm, "state", "position_y")
                and has_signal(cm, "state", "heading")) or not math.isfinite(bos):
            return math.nan
        t = res.t
        X, Y, psi = (signal(res, cm, r) for r in ("position_x", "position_y", "heading"))
        x0, y0, p0 = (_interp(t, v, bos) for v in (X, Y, psi))
        x1, y1 = (_interp(t, v, bos + DISPLACEMENT_TIME) for v in (X, Y))
        return float(-(x1 - x0) * math.sin(p0) + (y1 - y0) * math.cos(p0))


def _head(res, cm, direction: int):
    """``res`` up to the first sample where the lateral acceleration reaches 0.5 g (the SIS end, S7.6)."""
    from camber.codegen.simulate import SimulationResult

    reach = np.nonzero(direction * signal(res, cm, "lateral_acceleration") >= SIS_END)[0]
    if reach.size == 0:
        return res
    n = int(reach[0]) + 1
    return SimulationResult(res.t[:n], {k: v[:n] for k, v in res.data.items()}, res.units, res.model, res.method,
                            res.groups)


# ---------------------------------------------------------------------------------------------
# figures (matplotlib Figure, never pyplot)


def _draw_histories(cm, runs, rows, handwheels):
    from camber.plot_style import new_figure, style

    with style():
        fig = new_figure(1, 2, width=8.0, height=6.5)
        ax_s, ax_r = fig.subplots(2, 1, sharex=True)
        for r in rows:
            res = runs[r["run"]]
            t = res.t - r["bos"]
            yaw = np.degrees(signal(res, cm, "yaw_rate"))
            line, = ax_r.plot(t, yaw, lw=1.0, label=f"{r['scalar']:.1f} A {'L' if r['direction'] > 0 else 'R'}")
            ax_s.plot(t, np.degrees(handwheels[r["run"]](res.t)), lw=1.0, color=line.get_color())
            for key, mk in (("1_0", "o"), ("1_75", "s")):
                tc = r["cos"] + (1.0 if key == "1_0" else 1.75) - r["bos"]
                ax_r.plot([tc], [np.degrees(r[f"yaw_rate_{key}"])], mk, ms=4, color=line.get_color())
            ax_r.plot([r["yaw_rate_peak_time"] - r["bos"]], [np.degrees(r["yaw_rate_peak"])], "v", ms=4,
                      color=line.get_color())
        cos = float(np.nanmean([r["cos"] - r["bos"] for r in rows]))
        for ax in (ax_s, ax_r):
            for x, text in ((0.0, "BOS"), (cos, "COS"), (cos + 1.0, "COS+1.0 s"), (cos + 1.75, "COS+1.75 s")):
                ax.axvline(x, color="0.4", lw=0.8, ls="--")
                if ax is ax_s:
                    ax.text(x, 1.0, text, transform=ax.get_xaxis_transform(), fontsize=7, ha="center", va="bottom")
        ax_s.set_ylabel("handwheel angle [deg]")
        ax_r.set_ylabel("yaw rate [deg/s]")
        ax_r.set_xlabel("time after BOS [s]")
        if len(rows) <= 16:
            ax_r.legend(ncol=2, fontsize=6)
        fig.suptitle(f"{cm.name}: sine with dwell (o: COS+1.0 s, s: COS+1.75 s, v: peak)")
    return fig


def _draw_ratios(rows):
    from camber.plot_style import new_figure, style

    with style():
        fig = new_figure(1, 1)
        ax = fig.subplots()
        for d, mk in ((1, "o-"), (-1, "s--")):
            rr = [r for r in rows if r["direction"] == d]
            if not rr:
                continue
            s = [r["scalar"] for r in rr]
            tag = "left-right" if d > 0 else "right-left"
            ax.plot(s, [100 * r["yaw_rate_ratio_1_0"] for r in rr], mk, color="C0", label=f"COS+1.0 s, {tag}")
            ax.plot(s, [100 * r["yaw_rate_ratio_1_75"] for r in rr], mk, color="C1", label=f"COS+1.75 s, {tag}")
        ax.axhline(100 * YAW_RATE_LIMITS[1.0], color="C0", lw=0.8, ls=":", label="S5.2.1 limit 35 %")
        ax.axhline(100 * YAW_RATE_LIMITS[1.75], color="C1", lw=0.8, ls=":", label="S5.2.2 limit 20 %")
        ax.set_xlabel("steering amplitude / A [-]")
        ax.set_ylabel("yaw rate ratio [%]")
        ax.legend(fontsize=7)
        ax.set_title("lateral stability")
    return fig


def _draw_displacement(rows, limit):
    from camber.plot_style import new_figure, style

    with style():
        fig = new_figure(1, 1)
        ax = fig.subplots()
        for d, mk in ((1, "o-"), (-1, "s--")):
            rr = [r for r in rows if r["direction"] == d]
            if rr:
                ax.plot([r["scalar"] for r in rr], [r["lateral_displacement"] for r in rr], mk,
                        label="left-right" if d > 0 else "right-left")
        ax.axhline(limit, color="k", lw=0.8, ls=":", label=f"S5.3.1 limit {limit:g} m")
        ax.axvspan(RESPONSIVENESS_SCALAR, max([r["scalar"] for r in rows] + [RESPONSIVENESS_SCALAR]) + 0.25,
                   color="0.9", zorder=0, label="applies (>= 5 A)")
        ax.set_xlabel("steering amplitude / A [-]")
        ax.set_ylabel("lateral displacement at BOS + 1.07 s [m]")
        ax.legend(fontsize=7)
        ax.set_title("responsiveness")
    return fig


def _draw_sis(sis, A):
    from camber.plot_style import new_figure, style

    with style():
        fig = new_figure(1, 1)
        ax = fig.subplots()
        for key, s in sis.items():
            d = 1 if key == "sis_left" else -1
            line, = ax.plot(np.degrees(d * s["hw"]), d * s["ay"] / G, lw=1.0, label=key.replace("_", " "))
            x = np.linspace(0.0, s["A"] * 1.3, 5)
            ax.plot(np.degrees(x), (s["slope"] * x + s["intercept"]) / G, ":", color=line.get_color())
        ax.axhline(SIS_TARGET / G, color="0.4", lw=0.8, ls="--")
        ax.axvline(np.degrees(A), color="0.4", lw=0.8, ls="--", label=f"A = {np.degrees(A):.1f} deg")
        ax.set_xlabel("handwheel angle [deg]")
        ax.set_ylabel("lateral acceleration [g]")
        ax.legend(fontsize=7)
        ax.set_title("slowly increasing steer (S7.6)")
    return fig
