"""`camber export`: writes the C project, refuses to overwrite, one-line errors."""

import subprocess

import numpy as np

from camber.cli import main


def test_export_cli_builds_and_matches_simulate(tmp_path, capsys):
    out = tmp_path / "qc"
    assert main(["export", "quarter_car", "--out", str(out), "--maneuver", "bump", "--duration", "1.5"]) == 0
    names = sorted(p.name for p in out.iterdir())
    for f in ("quarter_car.c", "quarter_car.h", "quarter_car_model.h", "quarter_car_model.c", "main.c", "Makefile",
              "CMakeLists.txt", "README.md", "maneuver_inputs.csv"):
        assert f in names
    subprocess.run(["make", "-s", "-C", str(out)], check=True, capture_output=True)
    run = subprocess.run(["./quarter_car_sim", "maneuver_inputs.csv"], cwd=out, capture_output=True, text=True, check=True)
    X = np.loadtxt(run.stdout.splitlines()[1:], delimiter=",")
    import camber

    cm, _ = camber.compiled("quarter_car")
    U = np.loadtxt(out / "maneuver_inputs.csv", delimiter=",", skiprows=1)
    res = camber.simulate(cm, U[:, 0], dict(zip(cm.input_names, U[:, 1:].T)))
    assert np.isclose(U[:, 1].max(), 0.08)                      # the bump is in the sampled inputs
    for i, s in enumerate(cm.state_names):
        assert np.max(np.abs(X[:, 1 + i] - res[s])) < 1e-12
    capsys.readouterr()
    assert main(["export", "quarter_car", "--out", str(out)]) == 2
    assert "exists; use --force" in capsys.readouterr().err
    assert main(["export", "quarter_car", "--out", str(out), "--force"]) == 0


def test_export_cli_bad_names(tmp_path, capsys):
    assert main(["export", "bicycle", "--out", str(tmp_path / "x")]) == 2
    assert "unknown model 'bicycle'" in capsys.readouterr().err
    assert main(["export", "quarter_car", "--out", str(tmp_path / "y"), "--tire", "nope.tir"]) == 2
    assert "nope.tir" in capsys.readouterr().err
