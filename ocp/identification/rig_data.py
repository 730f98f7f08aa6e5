"""Rig data files of the seed 004 suspension identification: write, read, derive the rates.

One CSV file per rig run (the identification set or a validation set), one row per sample, ``#``
lines are comments (provenance), the first other line is the header.  Columns (SI when bare; a unit
suffix as in every camber CSV, ``z_FL_mm``, ``Fz_FL_kN``, ``T_FL_Nm``, ``t_ms``, is converted):

=============================  ==========  ==================================================
column                         SI unit     meaning
=============================  ==========  ==================================================
``t``                          s           time, strictly increasing
``z_FL``, ``z_FR``             m           wheel-centre height (global z, ISO 8855 up; the geometry
                                           file's frame, ``z_b4``, ``z_b16``)
``beta2_FL``, ``beta2_FR``     -           the wheel's second Euler parameter (spin: sin(theta/2) e_y)
``Fz_FL``, ``Fz_FR``           N           vertical rig force at the wheel centre (global z, up)
``T_FL``, ``T_FR``             N m         rig torque about the wheel's spin axis (on the wheel)
``zd_FL``, ``zd_FR``           m/s         optional: rates of z
``beta2d_FL``, ``beta2d_FR``   1/s         optional: rates of beta2
``zdd_FL``, ``zdd_FR``         m/s^2       optional: accelerations of z
``beta2dd_FL``, ``beta2dd_FR`` 1/s^2       optional: accelerations of beta2
=============================  ==========  ==================================================

Wheel order FL, FR (the front axle; :data:`~camber.ocp.identification.suspension.INDEPENDENT` and
:data:`~camber.ocp.identification.suspension.EQUATIONS` in that order).  The rates and the
accelerations are each all given or all absent.  When absent they are derived from the positions:

* **Fourier fit (the default when the fundamental frequency is known)**: the excitation of
  section 2.7 is periodic, q(t) = q0 + sum_l [a_l / (l w_f) sin(l w_f t) - b_l / (l w_f) cos(l w_f t)]
  (Swevers), so a linear least-squares fit of the positions on that basis, L harmonics of w_f, gives
  q' and q'' analytically; exact (to round-off) for positions that are such a series, a low-pass
  filter for measured ones.  w_f and L come from the arguments, else from a comment line
  ``# excitation: periodic (Fourier), fundamental frequency W rad/s, L harmonics`` (which
  :func:`rig_data_csv` writes), L defaults to :data:`DEFAULT_HARMONICS`.
* **Finite differences (fallback without a frequency)**: ``numpy.gradient`` (second order, also at
  the ends: ``edge_order=2``) of the positions, and of those rates for the accelerations; error
  O(h^2) in the sample spacing h.

A missing column, a row with a missing or non-numeric value (NaN), time not increasing, an unknown
unit suffix or one of the wrong dimension is a one-line :class:`CamberError` naming the file, the
column and (for a bad row) the line.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from camber.symbolic.errors import CamberError

from .excitation import FourierTrajectory, fourier_basis
from .suspension import EQUATIONS, INDEPENDENT, RigMeasurement, SuspensionRig

__all__ = ["POSITIONS", "RATES", "ACCELERATIONS", "LOADS", "COLUMN_UNITS", "DEFAULT_HARMONICS", "RigData",
           "rig_data_csv", "write_rig_data", "read_rig_data", "simulate_rig_data", "fourier_rates",
           "gradient_rates"]

#: Position columns, in the order of :data:`~camber.ocp.identification.suspension.INDEPENDENT`.
POSITIONS = ("z_FL", "z_FR", "beta2_FL", "beta2_FR")
#: Optional rate columns [m/s, m/s, 1/s, 1/s].
RATES = ("zd_FL", "zd_FR", "beta2d_FL", "beta2d_FR")
#: Optional acceleration columns [m/s^2, m/s^2, 1/s^2, 1/s^2].
ACCELERATIONS = ("zdd_FL", "zdd_FR", "beta2dd_FL", "beta2dd_FR")
#: Load columns, the identification equations (:data:`~camber.ocp.identification.suspension.EQUATIONS`).
LOADS = EQUATIONS
#: SI unit (as :func:`camber.symbolic.units.dimension` spells it) of every column; '' dimensionless.
COLUMN_UNITS = {"t": "s", **dict.fromkeys(POSITIONS[:2], "m"), **dict.fromkeys(POSITIONS[2:], ""),
                **dict.fromkeys(RATES[:2], "m/s"), **dict.fromkeys(RATES[2:], "Hz"),
                **dict.fromkeys(ACCELERATIONS[:2], "m/s^2"), **dict.fromkeys(ACCELERATIONS[2:], "1/s^2"),
                **dict.fromkeys(LOADS[:2], "N"), **dict.fromkeys(LOADS[2:], "N*m")}
_ALIASES = {"N*m": ("Nm",), "m/s": ("mps", "kmh"), "": ("pct",)}
_SHOWN = {"s": "s", "m": "m", "": "-", "m/s": "m/s", "Hz": "1/s", "m/s^2": "m/s^2", "1/s^2": "1/s^2", "N": "N",
          "N*m": "N m"}
#: Harmonics of the Fourier fit when a frequency is known but no harmonic count.
DEFAULT_HARMONICS = 5
_EXCITATION = "excitation: periodic (Fourier), fundamental frequency {w!r} rad/s, {L} harmonics"
_EXCITATION_RE = re.compile(r"fundamental frequency\s+([-+0-9.eE]+)\s*rad/s,\s*(\d+)\s+harmonics")
assert tuple(c.replace("_FL", "_b4").replace("_FR", "_b16") for c in POSITIONS) == INDEPENDENT


@dataclass(frozen=True)
class RigData:
    """One rig data file read into SI (:func:`read_rig_data`).

    Attributes
    ----------
    path : Path
        The file.
    t : numpy.ndarray, shape (N,)
        Times [s].
    q_ind, qd_ind, qdd_ind : numpy.ndarray, shape (N, 4)
        Positions [m, m, -, -], rates [m/s, m/s, 1/s, 1/s] and accelerations [m/s^2, m/s^2, 1/s^2,
        1/s^2] of ``z_FL, z_FR, beta2_FL, beta2_FR``.
    tau : numpy.ndarray, shape (N, 4)
        Loads ``Fz_FL, Fz_FR`` [N], ``T_FL, T_FR`` [N m].
    rates, accelerations : str
        Where each came from: ``'file'``, ``'fourier'`` (fit of the positions) or ``'gradient'``
        (finite differences).
    frequency : float or None
        Fundamental frequency of the Fourier fit [rad/s] (None when not used).
    n_harmonics : int or None
        Harmonics of the Fourier fit.
    position_residual : numpy.ndarray or None, shape (4,)
        RMS of the positions minus the Fourier fit [m, m, -, -] (round-off for periodic data; a
        large value means the positions are not periodic at ``frequency``).
    units : dict
        The unit suffix each column was given in (None: SI).
    comments : tuple of str
        The file's ``#`` lines (without the ``#``).
    """

    path: Path
    t: np.ndarray
    q_ind: np.ndarray
    qd_ind: np.ndarray
    qdd_ind: np.ndarray
    tau: np.ndarray
    rates: str
    accelerations: str
    frequency: float | None = None
    n_harmonics: int | None = None
    position_residual: np.ndarray | None = None
    units: dict = field(default_factory=dict)
    comments: tuple = ()

    @property
    def name(self) -> str:
        """The file name (for reports)."""
        return self.path.name

    @property
    def samples(self) -> int:
        """Number of samples N."""
        return int(self.t.size)

    def measurement(self) -> RigMeasurement:
        """As a :class:`~camber.ocp.identification.suspension.RigMeasurement` (no truth)."""
        return RigMeasurement(self.q_ind, self.qd_ind, self.qdd_ind, self.tau, t=self.t, name=self.name)


# ------------------------------------------------------------------------------------ rates
def fourier_rates(t, q, frequency: float, n_harmonics: int, *, where: str = "positions"):
    """Rates and accelerations of periodic positions by a least-squares Fourier fit.

    Fits q(t) = Bq(t) c with the basis of :func:`~camber.ocp.identification.excitation.fourier_basis`
    (offset and L harmonics of w_f; Swevers' parametrisation) per column, then q' = Bqd c and
    q'' = Bqdd c.  Exact to round-off when q is such a series.

    Parameters
    ----------
    t : array_like, shape (N,)
        Times [s].
    q : array_like, shape (N, n)
        Positions (any unit u).
    frequency : float
        Fundamental frequency w_f [rad/s], > 0.
    n_harmonics : int
        Harmonics L >= 1, with 2 L + 1 <= N and L w_f below the Nyquist frequency pi / max(dt).
    where : str
        Prefix of error messages (the file).

    Returns
    -------
    qd : numpy.ndarray, shape (N, n)
        Rates [u/s].
    qdd : numpy.ndarray, shape (N, n)
        Accelerations [u/s^2].
    residual : numpy.ndarray, shape (n,)
        RMS of q - Bq c per column [u].
    """
    t = np.asarray(t, dtype=float).ravel()
    q = np.asarray(q, dtype=float).reshape(t.size, -1)
    w, L = float(frequency), int(n_harmonics)
    if not (np.isfinite(w) and w > 0):
        raise CamberError(f"{where}: the Fourier fit needs a fundamental frequency > 0 rad/s, got {frequency!r}")
    if L < 1 or 2 * L + 1 > t.size:
        raise CamberError(f"{where}: a Fourier fit with {L} harmonics needs at least {2 * L + 1} samples "
                          f"(got {t.size}) and L >= 1")
    dt = float(np.max(np.diff(t))) if t.size > 1 else np.inf
    if L * w * dt >= np.pi:
        raise CamberError(f"{where}: harmonic {L} of {w:.6g} rad/s is above the Nyquist frequency "
                          f"{np.pi / dt:.6g} rad/s of the samples; give fewer harmonics")
    Bq, Bqd, Bqdd = fourier_basis(t, w, L)
    c, _, rank, _ = np.linalg.lstsq(Bq, q, rcond=None)
    if rank < Bq.shape[1]:
        raise CamberError(f"{where}: the samples do not determine {L} harmonics of {w:.6g} rad/s (rank {rank} < "
                          f"{Bq.shape[1]}); the time span should cover a period {2 * np.pi / w:.6g} s")
    residual = np.sqrt(np.mean((q - Bq @ c) ** 2, axis=0))
    return Bqd @ c, Bqdd @ c, residual


def gradient_rates(t, q) -> tuple[np.ndarray, np.ndarray]:
    """Rates and accelerations by second-order finite differences (``numpy.gradient``, ``edge_order=2``).

    q' = gradient(q, t) and q'' = gradient(q', t): central differences inside, one-sided second-order
    ones at the ends, for any (increasing) spacing; error O(h^2).

    Parameters
    ----------
    t : array_like, shape (N,)
        Times [s], strictly increasing, N >= 3.
    q : array_like, shape (N, n)
        Positions (unit u).

    Returns
    -------
    qd, qdd : numpy.ndarray, shape (N, n)
        [u/s] and [u/s^2].
    """
    t = np.asarray(t, dtype=float).ravel()
    q = np.asarray(q, dtype=float).reshape(t.size, -1)
    if t.size < 3:
        raise CamberError(f"gradient_rates: need at least 3 samples, got {t.size}")
    qd = np.gradient(q, t, axis=0, edge_order=2)
    return qd, np.gradient(qd, t, axis=0, edge_order=2)


# ------------------------------------------------------------------------------------ write
def simulate_rig_data(rig: SuspensionRig, trajectory: FourierTrajectory, samples: int, *, noise: float = 0.0,
                      seed=0, name: str = "rig_data") -> RigMeasurement:
    """Virtual rig data: the motion of a trajectory and the loads of the forward model, with noise.

    The loads come from :meth:`~camber.ocp.identification.suspension.SuspensionRig.forward_loads`
    (Lagrange-multiplier inverse dynamics, independent of the regressor) at ``samples`` equally
    spaced times over one period; Gaussian noise of sigma_e = ``noise`` x RMS of channel e is added
    to the loads (the convention of :func:`~camber.ocp.identification.suspension.seed004_identification`).

    Parameters
    ----------
    rig : SuspensionRig
    trajectory : FourierTrajectory
        Of the 4 independent coordinates [m, m, -, -].
    samples : int
        Samples over one period (>= 3).
    noise : float
        Relative noise level (>= 0).
    seed : int or numpy.random.Generator
        Seed of the noise.
    name : str
        Name of the run.

    Returns
    -------
    RigMeasurement
        With the noisy loads in ``tau`` and the noise-free ones in ``tau_true``.
    """
    if int(samples) < 3:
        raise CamberError(f"samples: need at least 3, got {samples}")
    if not (np.isfinite(noise) and noise >= 0):
        raise CamberError(f"noise: must be a relative level >= 0, got {noise!r}")
    t = trajectory.times(int(samples))
    q_ind, qd_ind, qdd_ind = trajectory(t)
    tau = rig.forward_loads(*rig.states(q_ind, qd_ind, qdd_ind))
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    sigma = noise * np.sqrt(np.mean(tau ** 2, axis=0))
    noisy = tau + sigma[None, :] * rng.standard_normal(tau.shape) if noise > 0 else tau.copy()
    return RigMeasurement(q_ind, qd_ind, qdd_ind, noisy, t=t, tau_true=tau, name=name)


def _columns(m, rates: bool) -> tuple[list[str], np.ndarray]:
    t = getattr(m, "t", None)
    if t is None:
        raise CamberError(f"{getattr(m, 'name', 'measurement')}: no times t; a rig data file needs them")
    parts = [np.asarray(t, float).reshape(-1, 1), np.asarray(m.q_ind, float), np.asarray(m.tau, float)]
    names = ["t", *POSITIONS, *LOADS]
    if rates:
        parts += [np.asarray(m.qd_ind, float), np.asarray(m.qdd_ind, float)]
        names += [*RATES, *ACCELERATIONS]
    n = parts[0].shape[0]
    if any(p.shape != (n, p.shape[1]) for p in parts) or any(p.shape[1] != 4 for p in parts[1:]):
        raise CamberError("rig_data_csv: t (N,), positions, loads (and rates) (N, 4) of one N expected, got "
                          + ", ".join(str(p.shape) for p in parts))
    return names, np.hstack(parts)


def rig_data_csv(measurement, *, rates: bool = False, frequency: float | None = None,
                 n_harmonics: int | None = None, comments: Sequence[str] = ()) -> str:
    """A rig run as CSV text in the layout of the module docstring (SI, bare names, full precision).

    Parameters
    ----------
    measurement : RigMeasurement or RigData
        The run (``t`` needed).
    rates : bool
        Also write the rate and acceleration columns (otherwise the reader derives them).
    frequency : float, optional
        Fundamental frequency of a periodic excitation [rad/s]: written as the comment line the reader
        takes for its Fourier fit (with ``n_harmonics``).
    n_harmonics : int, optional
        Harmonics of the excitation (with ``frequency``).
    comments : sequence of str
        Provenance, written as ``#`` lines before the header.

    Returns
    -------
    str
    """
    from camber.codegen.files import csv_text

    names, arr = _columns(measurement, rates)
    lines = list(comments)
    lines.append("columns: t [s]; z_FL, z_FR [m] wheel-centre height (global z, up); beta2_FL, beta2_FR [-] wheel "
                 "Euler parameter; Fz_FL, Fz_FR [N] vertical rig force at the wheel centre (up); T_FL, T_FR [N m] "
                 "rig torque about the spin axis" + ("; zd, beta2d [m/s, 1/s] rates; zdd, beta2dd [m/s^2, 1/s^2] "
                                                      "accelerations" if rates else ""))
    if frequency is not None:
        if n_harmonics is None:
            raise CamberError("rig_data_csv: n_harmonics is needed with frequency")
        lines.append(_EXCITATION.format(w=float(frequency), L=int(n_harmonics)))
    return csv_text(names, arr, comments=lines)


def write_rig_data(path: str | Path, measurement, *, rates: bool = False, frequency: float | None = None,
                   n_harmonics: int | None = None, comments: Sequence[str] = (), force: bool = False) -> Path:
    """Write :func:`rig_data_csv` to ``path`` atomically (refuses to overwrite without ``force``).

    Parameters
    ----------
    path : str or Path
    measurement, rates, frequency, n_harmonics, comments
        As :func:`rig_data_csv`.
    force : bool
        Replace an existing file.

    Returns
    -------
    Path
    """
    from camber.codegen.files import atomic_write

    text = rig_data_csv(measurement, rates=rates, frequency=frequency, n_harmonics=n_harmonics,
                        comments=comments)
    with atomic_write(path, force=force) as f:
        f.write(text)
    return Path(path)


# ------------------------------------------------------------------------------------- read
def _unit_problem(path: Path, head: int, header: str, name: str) -> CamberError:
    """The error for column ``header`` whose suffix after ``name_`` is not a unit of ``name``."""
    from camber.symbolic.units import dimension, units_of

    suffix = header[len(name) + 1:]
    si = COLUMN_UNITS[name]
    units = (list(units_of(si)) if "^" not in si else []) + list(_ALIASES.get(si, ()))
    accepted = (f"accepted suffixes: {', '.join(units)} (or the bare name, SI)" if units else
                "give it dimensionless (the bare name, or _pct)" if si == "" else "give it in SI (the bare name)")
    what = "dimensionless" if si == "" else f"in {_SHOWN[si]}"
    try:
        got = dimension(suffix.replace("_per_", "/"))
    except CamberError:
        return CamberError(f"{path}:{head}: column '{header}': unknown unit suffix '{suffix}' ({name} is {what}); "
                           f"{accepted}")
    return CamberError(f"{path}:{head}: column '{header}': '{suffix}' is a unit of {_SHOWN.get(got, got)}, but "
                       f"{name} is {what}; {accepted}")


def _check_units(path: Path, head: int, headers: list[str], table) -> None:
    from camber.io.table import split_unit
    from camber.symbolic.units import dimension

    for h in headers:
        name, unit = split_unit(h)
        if name in COLUMN_UNITS:
            si = COLUMN_UNITS[name]
            if si == "":
                ok = unit in (None, "pct")
            else:
                ok = unit is None or (unit != "pct" and dimension(unit) == si)
            if not ok:
                raise _unit_problem(path, head, h.strip(), name)
            continue
        for known in COLUMN_UNITS:                       # 'z_FL_furlong': a rig column with a bad suffix
            if h.strip().startswith(known + "_"):
                raise _unit_problem(path, head, h.strip(), known)


def _bad_row(path: Path, table, hint: str) -> CamberError:
    from camber.io.table import read_rows

    _, names, rows = read_rows(path)
    line = table.dropped[0]
    cells = next(c for n, c in rows if n == line)

    def ok(cell: str) -> bool:
        try:
            return bool(np.isfinite(float(cell)))
        except ValueError:
            return False

    bad = next((names[i] for i, c in enumerate(cells[:len(names)]) if not ok(c)),
               names[min(len(cells), len(names) - 1)])
    return CamberError(f"{path}: line {line}: column '{bad.strip()}' has a missing or non-numeric value "
                       f"({len(table.dropped)} such row(s); a rig time history needs every sample){hint}")


def _comment_lines(path: Path) -> tuple[str, ...]:
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise CamberError(f"{path}: cannot read: {exc}") from None
    return tuple(line.lstrip()[1:].strip() for line in text.splitlines() if line.lstrip().startswith("#"))


def _group(path: Path, head: int, table, names: Sequence[str], what: str, found: str, hint: str):
    present = [n for n in names if n in table]
    if not present:
        return None
    if len(present) < len(names):
        missing = [n for n in names if n not in table]
        raise CamberError(f"{path}:{head}: missing column{'s' if len(missing) > 1 else ''} "
                          f"{', '.join(repr(m) for m in missing)} ({what} are all given or all derived); "
                          f"found: {found}{hint}")
    return np.column_stack([np.asarray(table[n], float) for n in names])


def read_rig_data(path: str | Path, *, frequency: float | None = None, n_harmonics: int | None = None,
                  hint: str = "") -> RigData:
    """Read a rig data file (layout in the module docstring) into SI, deriving absent rates.

    Rates and accelerations absent from the file are derived from the positions: by the Fourier
    fit (:func:`fourier_rates`) when a fundamental frequency is known (``frequency``, else the file's
    ``# excitation ... fundamental frequency W rad/s, L harmonics`` comment), else by second-order
    finite differences (:func:`gradient_rates`; accelerations from the rates, given or derived).

    Parameters
    ----------
    path : str or Path
        The CSV file.
    frequency : float, optional
        Fundamental frequency of the periodic excitation [rad/s] (overrides the file's comment).
    n_harmonics : int, optional
        Harmonics of the Fourier fit (default: the file's comment, else :data:`DEFAULT_HARMONICS`).
    hint : str
        Appended to the missing-column and bad-row messages (the front door's advice).

    Returns
    -------
    RigData

    Raises
    ------
    CamberError
        One line naming the file (and line, column): no such file, a missing column, a row with a
        missing or non-numeric value, time not strictly increasing, an unknown unit suffix or one of
        the wrong dimension (``z_FL_s``, ``T_FL_kN``), a partial set of rate columns, a Fourier fit the
        samples cannot support.
    """
    from camber.io.table import read_rows, read_table

    path = Path(path)
    if not path.is_file():
        raise CamberError(f"{path}: no such file")
    head, headers, _ = read_rows(path)
    table = read_table(path)
    _check_units(path, head, headers, table)
    found = ", ".join(h.strip() for h in headers)
    missing = [c for c in ("t", *POSITIONS, *LOADS) if c not in table]
    if missing:
        raise CamberError(f"{path}:{head}: missing column{'s' if len(missing) > 1 else ''} "
                          f"{', '.join(repr(m) for m in missing)}; found: {found}{hint}")
    if table.dropped:
        raise _bad_row(path, table, hint)
    t = np.asarray(table["t"], float)
    if t.size < 3:
        raise CamberError(f"{path}: need at least 3 samples, got {t.size}")
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.argmax(steps <= 0)) + 1
        raise CamberError(f"{path}: line {int(table.lines[i])}: column 't' must increase strictly "
                          f"({float(t[i - 1])!r} s, then {float(t[i])!r} s)")
    q = np.column_stack([np.asarray(table[c], float) for c in POSITIONS])
    tau = np.column_stack([np.asarray(table[c], float) for c in LOADS])
    qd = _group(path, head, table, RATES, "the rates", found, hint)
    qdd = _group(path, head, table, ACCELERATIONS, "the accelerations", found, hint)
    comments = _comment_lines(path)
    w, L = frequency, n_harmonics
    if w is None:
        for c in comments:
            m = _EXCITATION_RE.search(c)
            if m:
                w, L = float(m.group(1)), (int(m.group(2)) if L is None else L)
                break
    rates_src = acc_src = "file"
    residual = None
    if qd is None or qdd is None:
        if w is not None:
            L = DEFAULT_HARMONICS if L is None else int(L)
            fqd, fqdd, residual = fourier_rates(t, q, w, L, where=str(path))
            rates_src = "fourier" if qd is None else "file"
            acc_src = "fourier" if qdd is None else "file"
            qd = fqd if qd is None else qd
            qdd = fqdd if qdd is None else qdd
        else:
            if qd is None:
                qd, gqdd = gradient_rates(t, q)
                rates_src = "gradient"
            else:
                gqdd = gradient_rates(t, qd)[0]
            if qdd is None:
                qdd, acc_src = gqdd, "gradient"
    used_fourier = "fourier" in (rates_src, acc_src)
    return RigData(path=path, t=t, q_ind=q, qd_ind=qd, qdd_ind=qdd, tau=tau, rates=rates_src,
                   accelerations=acc_src, frequency=float(w) if used_fourier else None,
                   n_harmonics=int(L) if used_fourier else None, position_residual=residual,
                   units=dict(table.units), comments=comments)
