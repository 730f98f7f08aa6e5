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


def test_export_tyre_alone_matches_python(tmp_path, capsys):
    import camber

    for bake in (False, True):
        out = tmp_path / f"tyre_{bake}"
        argv = ["export", "mf61_example.tir", "--out", str(out)] + (["--bake-parameters"] if bake else [])
        assert main(argv) == 0
        subprocess.run(["make", "-s", "-C", str(out)], check=True, capture_output=True)
        run = subprocess.run(["./tyre_eval", "5000"], cwd=out, capture_output=True, text=True, check=True)
        header = run.stdout.splitlines()[0].split(",")
        data = np.loadtxt(run.stdout.splitlines()[1:], delimiter=",")
        t = camber.tyre("mf61_example.tir")
        ref = t.forces(data[:, 0], data[:, 1], data[:, 2], data[:, 3], data[:, 4], data[:, 5], outputs=t.output_names)
        for name in ("Fx", "Fy", "Mx", "My", "Mz", "Kya"):
            col = header.index(name)
            assert np.allclose(data[:, col], ref[name], rtol=1e-12, atol=1e-9), name
    capsys.readouterr()


def test_export_fmu_cli_writes_a_valid_fmu_with_the_start_state(tmp_path, capsys):
    """`camber export MODEL --fmu`: a valid FMI 3.0 FMU whose state start values are the initial state
    at --speed and whose parameter start values are the parameter set's."""
    import xml.etree.ElementTree as ET
    import zipfile

    from fmpy.validation import validate_fmu

    import camber
    from camber.maneuvers import initial_state

    out = tmp_path / "fmu"
    assert main(["export", "single_track", "--option", "tyre_model=linear", "--fmu", "--speed", "15", "--out", str(out)]) == 0
    path = out / "single_track.fmu"
    assert f"wrote {path}" in capsys.readouterr().out
    assert validate_fmu(str(path)) == []
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    assert root.get("fmiVersion") == "3.0"
    starts = {v.get("name"): v.get("start") for v in root.find("ModelVariables")}
    cm, _ = camber.compiled("single_track", tyre_model="linear")
    x0 = initial_state(cm, 15.0)
    for name, value in zip(cm.state_names, x0):
        assert float(starts[name]) == float(value), name
    for name, value in zip(cm.parameter_names, cm.defaults):
        assert float(starts[name]) == float(value), name
    assert main(["export", "single_track", "--option", "tyre_model=linear", "--fmu", "--out", str(out)]) == 2
    assert "exists; use --force" in capsys.readouterr().err
    assert main(["export", "quarter_car", "--fmu", "--bake-parameters", "--out", str(tmp_path / "b")]) == 2
    assert "tunable" in capsys.readouterr().err
