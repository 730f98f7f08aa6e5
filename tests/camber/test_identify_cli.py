"""``camber identify`` and ``camber.identify``: the front door of the identification layer.

The truths are those the data were generated with (camber's own simulation / kinematics), so the
checks are estimate-vs-truth within the reported sigma, files written, and one-line errors.
"""

import csv
import json

import numpy as np
import pytest

import camber
from camber.cli import main
from camber.identification._common import rows_csv
from camber.kinematics import KinematicSuspension, read_derivative_table, suspension_derivatives
from camber.ocp.identification.handling import add_noise, steer_runs
from camber.ocp.identification.rig import rig_sweep, write_rig_sweep

SIGMA = {"r": 0.002, "a_y": 0.05, "v_x": 0.01}


def run(capsys, *argv):
    """(exit code, stdout, the error lines of stderr: progress lines start with '[camber]')."""
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, "\n".join(line for line in err.splitlines() if not line.startswith("[camber]")) + "\n"


@pytest.fixture(scope="module")
def single_track():
    return camber.compiled("single_track", tyre_model="linear")[0]


@pytest.fixture(scope="module")
def runs_dir(single_track, tmp_path_factory):
    """A step steer and a sine steer at 80 km/h, noise of SIGMA, as CSV files (t, delta_f, r, a_y, v_x)."""
    d = tmp_path_factory.mktemp("runs")
    for r in add_noise(steer_runs(single_track), SIGMA, seed=1):
        cols = {"t": r["t"], **r["inputs"], **r["measurements"]}
        (d / f"{r['name']}.csv").write_text(rows_csv([{k: float(v[i]) for k, v in cols.items()}
                                                      for i in range(len(r["t"]))], list(cols)))
    return d


def test_vehicle_handling_from_the_command_line(capsys, runs_dir, tmp_path, single_track):
    out = tmp_path / "est"
    code, stdout, err = run(capsys, "identify", "vehicle-handling", "--data", str(runs_dir / "step.csv"),
                            "--data", str(runs_dir / "sine.csv"), "--model", "single_track", "--option",
                            "tyre_model=linear", "--problem-option", "estimate=C_f,C_r,I_z,R_w", "--out", str(out))
    assert code == 0, err
    rows = {r["parameter"]: r for r in csv.DictReader((out / "estimates.csv").open())}
    truth = dict(zip(single_track.parameter_names, single_track.defaults))
    for p in ("C_f", "C_r", "I_z"):
        assert rows[p]["identifiable"] == "True"
        assert abs(float(rows[p]["value"]) - truth[p]) < 3 * float(rows[p]["std"])
        assert float(rows[p]["ci95_low"]) < float(rows[p]["value"]) < float(rows[p]["ci95_high"])
    # no torque: the wheel radius does not affect the data, and is reported so, without a value
    assert rows["R_w"]["identifiable"] == "False" and rows["R_w"]["value"] == ""
    m = json.loads((out / "metrics.json").read_text())["metrics"]
    assert m["rank"] == 3 and m["unidentifiable"] == ["R_w"]
    assert 0.8 < m["normalised_residual_rms"] < 1.2          # the estimated sigmas fit the residuals
    assert {"fit_step.csv", "fit_sine.csv", "fit_step.png", "summary.txt"} <= {p.name for p in out.iterdir()}
    assert "unidentifiable from these data: R_w" in stdout


def test_given_sigmas_and_the_python_front_door(runs_dir, single_track):
    res = camber.identify("vehicle-handling", [runs_dir / "step.csv", runs_dir / "sine.csv"], model=single_track,
                          estimate="C_f,C_r", measured="r,a_y", sigma="r=0.002,a_y=0.05")
    est = res.estimation
    truth = dict(zip(single_track.parameter_names, single_track.defaults))
    for p in ("C_f", "C_r"):
        assert abs(est.values[p] - truth[p]) < 3 * est.std[p]
    assert res["rank"] == 2 and res.passed


def test_bad_data_are_one_line_errors_naming_file_line_and_column(capsys, runs_dir, tmp_path):
    text = (runs_dir / "step.csv").read_text().splitlines()
    cells = text[5].split(",")
    cells[2] = "nan"
    bad = tmp_path / "gap.csv"
    bad.write_text("\n".join(text[:5] + [",".join(cells)] + text[6:]) + "\n")
    code, _, err = run(capsys, "identify", "vehicle-handling", "--data", str(bad), "--model", "single_track",
                       "--option", "tyre_model=linear", "--problem-option", "estimate=C_f", "--out", str(tmp_path / "o"))
    assert code == 2 and f"{bad}: line 6: column 'r'" in err and err.count("\n") == 1
    code, _, err = run(capsys, "identify", "vehicle-handling", "--data", str(runs_dir / "step.csv"), "--model",
                       "single_track", "--option", "tyre_model=linear", "--problem-option", "estimate=C_f",
                       "--problem-option", "measured=r,beta", "--out", str(tmp_path / "o2"))
    assert code == 2 and "no column 'beta'" in err and "step.csv" in err
    code, _, err = run(capsys, "identify", "vehicle-handling", "--data", str(runs_dir / "step.csv"), "--model",
                       "single_track", "--option", "tyre_model=linear", "--problem-option", "estimate=C_q",
                       "--out", str(tmp_path / "o3"))
    assert code == 2 and "C_q" in err and err.count("\n") == 1
    code, _, err = run(capsys, "identify", "vehicle-handling", "--data", str(runs_dir / "step.csv"),
                       "--problem-option", "estimate=C_f", "--out", str(tmp_path / "o4"))
    assert code == 2 and "needs --model" in err


def test_suspension_derivatives_from_rig_files(capsys, tmp_path):
    s = KinematicSuspension("sedan")
    exact = suspension_derivatives(s)
    files = []
    for mode, values in (("bounce", np.linspace(-0.02, 0.02, 41)), ("roll", np.radians(np.linspace(-1.0, 1.0, 41)))):
        files.append(write_rig_sweep(rig_sweep(s, mode, values), tmp_path / f"{mode}.csv"))
    out = tmp_path / "der"
    code, _, err = run(capsys, "identify", "suspension-derivatives", "--data", str(files[0]), "--data", str(files[1]),
                       "--problem-option", "degree=6", "--out", str(out))
    assert code == 0, err
    table = read_derivative_table(out / "suspension_derivatives.csv")     # the file Model B reads
    for wheel in ("FL", "RR"):
        for q, m in (("camber", "bounce"), ("camber", "roll"), ("z", "bounce")):
            assert table.get(q, m, wheel) == pytest.approx(exact.get(q, m, wheel), rel=1e-6, abs=1e-9)
    rows = list(csv.DictReader((out / "estimates.csv").open()))
    assert rows and all(float(r["std"]) >= 0 for r in rows)
    assert (out / "residuals_bounce.png").stat().st_size > 0


def test_suspension_inertial_refuses_a_handling_run_and_bad_options(capsys, runs_dir, tmp_path):
    """A vehicle-handling run is not rig data: one line naming the file and the first missing column."""
    code, _, err = run(capsys, "identify", "suspension-inertial", "--data", str(runs_dir / "step.csv"),
                       "--out", str(tmp_path / "o"))
    assert code == 2 and "step.csv" in err and "z_FL" in err and err.count("\n") == 1, err
    code, _, err = run(capsys, "identify", "suspension-inertial", "--problem-option", "samples=10",
                       "--out", str(tmp_path / "o2"))
    assert code == 2 and "'samples' must be at least 50" in err
    for bad in ("samples=inf", "samples=nan", "noise=nan", "noise=inf"):
        code, _, err = run(capsys, "identify", "suspension-inertial", "--problem-option", bad,
                           "--out", str(tmp_path / "o4"))
        assert code == 2 and f"option '{bad.split('=')[0]}'" in err and err.count("\n") == 1, (bad, err)
    code, _, err = run(capsys, "identify", "suspension-inertial", "--problem-option", "noise_level=1",
                       "--out", str(tmp_path / "o3"))
    assert code == 2 and "identification 'suspension-inertial'" in err and "noise_level" in err


def test_steady_circles_through_the_front_door():
    """CG height and roll stiffnesses from two steady circles of the 14-DOF car, each fitted as an
    equilibrium (option steady): the truth the runs were simulated with, within 3 sigma."""
    from camber.ocp.identification.handling import ROLL_SIGMA, ROLL_TRUTH, circle_runs

    cm = camber.compiled("full_car_14dof")[0]
    runs = add_noise(circle_runs(cm, ROLL_TRUTH, measured=tuple(ROLL_SIGMA)), ROLL_SIGMA, seed=3)
    sigma = ",".join(f"{k}={v}" for k, v in ROLL_SIGMA.items())
    res = camber.identify("vehicle-handling", runs, model=cm, estimate="h_cg,K_sf,K_sr", sigma=sigma, steady=True,
                          substeps=5)
    est = res.estimation
    assert res["rank"] == 3 and res.passed
    for p in ("h_cg", "K_sf", "K_sr"):
        assert abs(est.values[p] - ROLL_TRUTH[p]) < 3 * est.std[p]
