"""Seed 004 rig data files: write -> read -> identify (camber.ocp.identification.rig_data and
identify_rig_measurements).

The checks are against independent paths: the analytic rates of the Fourier trajectory the data
were generated on, the virtual run's own estimates (the same equations reached from the file),
the truth used to generate the data and the noise level used to corrupt it, and the order of
convergence of the finite differences.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from camber.ocp.identification.excitation import FourierTrajectory
from camber.ocp.identification.rig_data import (ACCELERATIONS, LOADS, POSITIONS, RATES, fourier_rates,
                                                gradient_rates, read_rig_data, rig_data_csv, simulate_rig_data,
                                                write_rig_data)
from camber.ocp.identification.suspension import (RigMeasurement, build_rig, identify_rig_measurements,
                                                  rig_trajectory, seed004_identification)
from camber.symbolic.errors import CamberError

NOISE = 0.01
SAMPLES = 240


@pytest.fixture(scope="module")
def rig():
    return build_rig()


@pytest.fixture(scope="module")
def virtual(rig):
    """The virtual rig run (clean and noisy), the data it used kept in ``measurements``."""
    return seed004_identification(samples=SAMPLES, noise=NOISE, seed=0, rig=rig, optimize=False, null_samples=80,
                                  rank_draws=2)


def _files(virtual, folder, clean: bool) -> list:
    """The virtual run's data written as rig data files (identification first), with the excitation comment."""
    trajs = [virtual.trajectory, *virtual.validation_trajectories]
    paths = []
    for m, tr in zip(virtual.measurements, trajs):
        if clean:
            m = RigMeasurement(m.q_ind, m.qd_ind, m.qdd_ind, m.tau_true, t=m.t, name=m.name)
        p = folder / f"{m.name}.csv"
        write_rig_data(p, m, frequency=tr.frequency, n_harmonics=tr.n_harmonics, comments=["test data"])
        paths.append(p)
    return paths


@pytest.fixture(scope="module")
def clean_files(virtual, tmp_path_factory):
    return _files(virtual, tmp_path_factory.mktemp("clean"), clean=True)


@pytest.fixture(scope="module")
def noisy_files(virtual, tmp_path_factory):
    return _files(virtual, tmp_path_factory.mktemp("noisy"), clean=False)


@pytest.fixture(scope="module")
def from_clean(rig, clean_files):
    sets = [read_rig_data(p) for p in clean_files]
    return identify_rig_measurements(rig, sets[0], sets[1:], null_samples=80, rank_draws=2, seed=0)


@pytest.fixture(scope="module")
def from_noisy(rig, noisy_files):
    sets = [read_rig_data(p) for p in noisy_files]
    return identify_rig_measurements(rig, sets[0], sets[1:], null_samples=80, rank_draws=1, seed=0)


def _aligned(b, a, tol: float = 1e-9) -> np.ndarray:
    """b's base estimates with the sign of each SVD base parameter (a singular vector, defined up to
    sign) matched to a's; checks that the two base maps P are the same up to those signs."""
    dots = np.sum(b.base.P * a.base.P, axis=1) / (np.linalg.norm(b.base.P, axis=1) * np.linalg.norm(a.base.P, axis=1))
    assert np.all(np.abs(dots) > 1 - tol)
    return np.sign(dots) * b.estimate.values


def _trajectory(seed=0, L=3, w=2 * np.pi):
    rng = np.random.default_rng(seed)
    return FourierTrajectory(np.array([0.31, 0.29, 0.0, 0.0]), 0.05 * rng.standard_normal((4, L)),
                             0.05 * rng.standard_normal((4, L)), w)


# ----------------------------------------------------------------------------------- rates
def test_fourier_fit_rates_match_the_analytic_ones(virtual, clean_files):
    """The file holds positions only; the rates from the Fourier fit (frequency and harmonics from the
    comment line) equal the trajectory's analytic q', q''."""
    for path, tr in zip(clean_files, [virtual.trajectory, *virtual.validation_trajectories]):
        d = read_rig_data(path)
        assert (d.rates, d.accelerations, d.n_harmonics) == ("fourier", "fourier", tr.n_harmonics)
        assert d.frequency == tr.frequency
        _, qd, qdd = tr(d.t)
        assert np.max(np.abs(d.qd_ind - qd)) < 1e-9 * np.max(np.abs(qd))
        assert np.max(np.abs(d.qdd_ind - qdd)) < 1e-9 * np.max(np.abs(qdd))
        assert np.all(d.position_residual < 1e-12)
    # the positions and loads read back exactly (full-precision CSV)
    m = virtual.measurements[0]
    d = read_rig_data(clean_files[0])
    assert np.array_equal(d.q_ind, m.q_ind) and np.array_equal(d.tau, m.tau_true) and np.array_equal(d.t, m.t)


def test_fourier_fit_with_more_harmonics_and_explicit_frequency(tmp_path):
    """Without a comment line, the frequency given as an argument; extra harmonics fit zero amplitudes."""
    tr = _trajectory(L=3)
    t = tr.times(200)
    q, qd, qdd = tr(t)
    path = tmp_path / "nocomment.csv"
    write_rig_data(path, RigMeasurement(q, qd, qdd, np.ones((t.size, 4)), t=t))
    d = read_rig_data(path, frequency=tr.frequency, n_harmonics=7)
    assert d.rates == "fourier" and d.n_harmonics == 7
    assert np.max(np.abs(d.qd_ind - qd)) < 1e-9 * np.max(np.abs(qd))
    # positions that are not periodic at the frequency given leave a residual the reader reports
    _, _, res = fourier_rates(t, q, 1.3 * tr.frequency, 3)
    assert res.max() > 1e-4


def test_finite_difference_fallback_is_second_order(tmp_path):
    """No frequency: numpy.gradient (edge_order 2); halving the spacing divides the error by about 4."""
    tr = _trajectory(seed=2)
    errors = []
    for n in (200, 400):
        t = tr.times(n)
        q, qd, qdd = tr(t)
        path = tmp_path / f"fd{n}.csv"
        text = rig_data_csv(RigMeasurement(q, qd, qdd, np.ones((n, 4)), t=t))
        path.write_text(text)
        d = read_rig_data(path)
        assert (d.rates, d.accelerations, d.frequency) == ("gradient", "gradient", None)
        errors.append((np.max(np.abs(d.qd_ind - qd)) / np.max(np.abs(qd)),
                       np.max(np.abs(d.qdd_ind[2:-2] - qdd[2:-2])) / np.max(np.abs(qdd))))
    (e1, a1), (e2, a2) = errors
    assert e1 < 2e-3 and a1 < 5e-3
    assert 3.0 < e1 / e2 < 5.0 and 3.0 < a1 / a2 < 5.0
    # the same numbers as gradient_rates on the arrays
    qd_g, _ = gradient_rates(t, q)
    assert np.allclose(d.qd_ind, qd_g, rtol=0, atol=1e-14)


def test_rates_in_the_file_are_used(tmp_path):
    tr = _trajectory(seed=4)
    t = tr.times(50)
    q, qd, qdd = tr(t)
    path = tmp_path / "rates.csv"
    write_rig_data(path, RigMeasurement(q, qd, qdd, np.ones((50, 4)), t=t), rates=True)
    header = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")][0].split(",")
    assert header == ["t", *POSITIONS, *LOADS, *RATES, *ACCELERATIONS]
    d = read_rig_data(path)
    assert (d.rates, d.accelerations) == ("file", "file")
    assert np.array_equal(d.qd_ind, qd) and np.array_equal(d.qdd_ind, qdd)
    with pytest.raises(CamberError, match="exists"):
        write_rig_data(path, RigMeasurement(q, qd, qdd, np.ones((50, 4)), t=t))


def test_unit_suffixes_are_converted(tmp_path):
    """mm, kN, ms and Nm suffixes read back in SI."""
    tr = _trajectory(seed=5)
    t = tr.times(40)
    q, qd, qdd = tr(t)
    tau = np.column_stack([np.full(40, 1500.0), np.full(40, 1400.0), np.full(40, 20.0), np.full(40, -20.0)])
    rows = ["t_ms,z_FL_mm,z_FR_mm,beta2_FL,beta2_FR,Fz_FL_kN,Fz_FR_kN,T_FL_Nm,T_FR"]
    for k in range(40):
        rows.append(",".join(repr(float(v)) for v in (1e3 * t[k], 1e3 * q[k, 0], 1e3 * q[k, 1], q[k, 2], q[k, 3],
                                                      tau[k, 0] / 1e3, tau[k, 1] / 1e3, tau[k, 2], tau[k, 3])))
    path = tmp_path / "units.csv"
    path.write_text("\n".join(rows) + "\n")
    d = read_rig_data(path, frequency=tr.frequency, n_harmonics=3)
    assert np.allclose(d.t, t, rtol=1e-14, atol=1e-15) and np.allclose(d.q_ind, q, rtol=1e-14)
    assert np.allclose(d.tau, tau, rtol=1e-14)
    assert np.max(np.abs(d.qd_ind - qd)) < 1e-8 * np.max(np.abs(qd))


# ------------------------------------------------------------------------------ bad files
def _bad(tmp_path, name, mutate) -> str:
    tr = _trajectory(seed=6)
    t = tr.times(30)
    q, qd, qdd = tr(t)
    lines = rig_data_csv(RigMeasurement(q, qd, qdd, np.ones((30, 4)), t=t)).splitlines()
    mutate(lines, next(i for i, ln in enumerate(lines) if not ln.startswith("#")))
    path = tmp_path / f"{name}.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(CamberError) as err:
        read_rig_data(path)
    msg = str(err.value)
    assert "\n" not in msg and str(path) in msg
    return msg


def _rename(old, new):
    def mutate(lines, h):
        cols = lines[h].split(",")
        lines[h] = ",".join(new if c == old else c for c in cols)
    return mutate


def test_bad_files_get_one_line_errors(tmp_path):
    msg = _bad(tmp_path, "missing", _rename("T_FR", "T_RR"))
    assert "missing column 'T_FR'" in msg and "found:" in msg

    def nan_row(lines, h):
        cells = lines[h + 7].split(",")
        cells[3] = "nan"
        lines[h + 7] = ",".join(cells)
    msg = _bad(tmp_path, "nan", nan_row)
    # header on line h + 1 (1-based), the 7th data row is line h + 8
    assert "line " in msg and "column 'beta2_FL'" in msg and "missing or non-numeric" in msg
    n_comments = sum(1 for ln in rig_data_csv(RigMeasurement(*(np.zeros((3, 4)),) * 4, t=np.arange(3.0)))
                     .splitlines() if ln.startswith("#"))
    assert f"line {n_comments + 8}:" in msg

    def empty_cell(lines, h):
        cells = lines[h + 3].split(",")
        cells[6] = ""
        lines[h + 3] = ",".join(cells)
    assert "column 'Fz_FR'" in _bad(tmp_path, "empty", empty_cell)

    msg = _bad(tmp_path, "suffix", _rename("z_FL", "z_FL_furlong"))
    assert "unknown unit suffix 'furlong'" in msg and "z_FL" in msg and "mm" in msg
    msg = _bad(tmp_path, "dimension", _rename("T_FL", "T_FL_kN"))
    assert "'kN'" in msg and "T_FL" in msg and "N m" in msg
    msg = _bad(tmp_path, "dimension2", _rename("z_FR", "z_FR_s"))
    assert "'s'" in msg and "z_FR" in msg
    msg = _bad(tmp_path, "angle", _rename("beta2_FL", "beta2_FL_deg"))
    assert "dimensionless" in msg
    msg = _bad(tmp_path, "force", _rename("Fz_FL", "Fz_FL_min"))
    assert "Fz_FL_min" in msg and "force" in msg

    def backwards(lines, h):
        lines[h + 5], lines[h + 6] = lines[h + 6], lines[h + 5]
    assert "column 't' must increase strictly" in _bad(tmp_path, "time", backwards)

    def partial_rates(lines, h):
        lines[h] += ",zd_FL"
        for k in range(h + 1, len(lines)):
            lines[k] += ",0.0"
    msg = _bad(tmp_path, "partial", partial_rates)
    assert "missing columns 'zd_FR', 'beta2d_FL', 'beta2d_FR'" in msg and "all given or all derived" in msg


def test_bad_measurements(rig):
    z = np.zeros((80, 4))
    with pytest.raises(CamberError, match="at least 60 samples"):
        identify_rig_measurements(rig, (z[:10], z[:10], z[:10], z[:10] + 1))
    with pytest.raises(CamberError, match="different sample counts"):
        identify_rig_measurements(rig, (z, z, z[:70], z + 1))
    with pytest.raises(CamberError, match="tau: contains NaN"):
        bad = z + 1
        bad[3, 2] = np.nan
        identify_rig_measurements(rig, (z, z, z, bad))
    with pytest.raises(CamberError, match="load channel T_FL is zero"):
        tau = z + 1
        tau[:, 2] = 0
        identify_rig_measurements(rig, (z, z, z, tau))
    with pytest.raises(CamberError, match="noise_sigma"):
        identify_rig_measurements(rig, (z, z, z, z + 1), noise_sigma=(1.0, 2.0))


# --------------------------------------------------------------------------- identification
def test_simulated_loads_are_the_regressor_times_the_truth(rig):
    """simulate_rig_data (Lagrange-multiplier forward model) against D^-1 K phi_true, and its noise level."""
    tr = rig_trajectory(rig, seed=11)
    m = simulate_rig_data(rig, tr, 24, noise=0.05, seed=3)
    pred = rig.regressor_ind(m.q_ind, m.qd_ind, m.qdd_ind) @ rig.phi_true
    assert np.max(np.abs(pred - m.tau_true) / np.abs(m.tau_true).max(axis=0)) < 1e-10
    rel = (m.tau - m.tau_true) / np.sqrt(np.mean(m.tau_true ** 2, axis=0))
    assert np.std(rel) == pytest.approx(0.05, rel=0.25)


def test_noise_free_round_trip_equals_the_virtual_run(virtual, from_clean):
    """write -> read (rates from the Fourier fit) -> identify: the virtual run's clean estimates."""
    assert not from_clean.has_truth and from_clean.phi_true is None and from_clean.agreement is None
    assert from_clean.null == virtual.null and from_clean.rank_over_samples == virtual.rank_over_samples
    for method in ("svd", "elimination+svd"):
        a = virtual.method(method, noisy=False)
        b = from_clean.method(method, noisy=True)
        assert b.n_base == a.n_base and b.base.base_names == a.base.base_names
        assert np.linalg.norm(_aligned(b, a) - a.estimate.values) < 1e-8 * np.linalg.norm(a.estimate.values)
        # sign-free: the full parameter vectors W phi_b agree, and so do the standard deviations
        fa, fb = a.base.full(a.estimate.values), b.base.full(b.estimate.values)
        assert np.linalg.norm(fb - fa) < 1e-8 * np.linalg.norm(fa)
        assert b.estimate.std == pytest.approx(a.estimate.std, rel=1e-4)
        assert b.reference is None and b.identification_error is None and b.within_3_sigma is None
        assert b.validation_truth == []
        # cross-validation on the clean validation files = the virtual run's against the true loads
        for cb, ca in zip(b.validation, a.validation_truth):
            assert cb.relative_error == pytest.approx(ca.relative_error, rel=1e-6, abs=1e-12)
    # noise-free data: the "noise" is the rank truncation's residual, the virtual clean fit's
    clean = virtual.method("svd", noisy=False).estimate
    assert from_clean.noise == pytest.approx(np.sqrt(clean.residual_variance), rel=1e-4)
    assert from_clean.noise < 1e-5


def test_noisy_round_trip_recovers_the_truth_within_three_sigma(rig, virtual, from_noisy):
    """From the noisy files, no truth inside; the truth used to make the data, checked here."""
    m1 = from_noisy.method("svd", noisy=True)
    ref = m1.base.values(rig.phi_true)
    z = np.abs(m1.estimate.values - ref) / m1.estimate.std
    assert np.mean(z <= 3.0) >= 0.95
    # the estimated noise is the noise used (scaled equations), and per channel in SI
    assert from_noisy.noise == pytest.approx(NOISE, rel=0.15)
    assert from_noisy.sigma == pytest.approx(virtual.sigma, rel=0.25)
    # close to the virtual run's own noisy estimates (same data; the row scales differ by the noise's RMS)
    v1 = virtual.method("svd", noisy=True)
    assert m1.n_base == v1.n_base
    assert np.median(np.abs(_aligned(m1, v1, 1e-4) - v1.estimate.values) / v1.estimate.std) < 0.1
    # cross-validation on the measured validation files: noise plus model error, at the noise level
    m2 = from_noisy.method("elimination+svd", noisy=True)
    for c in m2.validation:
        assert c.rms == pytest.approx(NOISE, rel=0.35)


def test_report_without_truth(from_noisy):
    text = from_noisy.report()
    assert "measured data (no truth)" in text and "not assessed" in text and "rig_data.csv" in text
    assert from_noisy.paper_conclusion_holds is None
    data = json.loads(from_noisy.to_json())
    assert data["has_truth"] is False and data["paper_conclusion_holds"] is None
    assert data["sources"] == ["rig_data.csv", "validation_1.csv", "validation_2.csv"]
    assert all(r["identification_error"] is None and r["cv_relative_error"] is not None for r in data["methods"])


def test_without_validation_sets(rig, noisy_files):
    """One file: identification without cross-validation, reported as such."""
    res = identify_rig_measurements(rig, read_rig_data(noisy_files[0]), null_samples=80, rank_draws=1)
    assert all(r["cv_relative_error"] is None for r in res.rows())
    assert "no validation set" in res.report()
