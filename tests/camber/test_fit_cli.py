"""`camber fit`: data CSV in, fitted .tir and report out; bad input ends with exit status 2 and one
line on stderr."""

from __future__ import annotations

import numpy as np
import pytest

from camber.cli import main
from camber.io.table import write_table
from camber.io.tir import read_tir
from camber.tyres import _resolve, tyre

FNOMIN = 6752.0    # mf61_example.tir


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def error_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("camber: error:")]
    assert len(errors) == 1, err
    assert lines[-1] == errors[0]
    return errors[0]


@pytest.fixture(scope="module")
def lateral_columns():
    """Pure lateral sweeps of mf61_example.tir, 3 loads x 3 cambers x 31 slip angles, 1 % noise;
    slip and camber angles in degrees (unit suffixes), forces SI."""
    t = tyre("mf61_example.tir")
    fz, g, a = np.meshgrid(FNOMIN * np.array([0.5, 1.0, 1.5]), [-3.0, 0.0, 3.0], np.linspace(-12, 12, 31),
                           indexing="ij")
    fz, g, a = fz.ravel(), g.ravel(), a.ravel()
    f = t.forces(fz, 0.0, np.radians(a), np.radians(g), outputs=("Fy", "Mz"))
    rng = np.random.default_rng(11)
    fy = f["Fy"] + 0.01 * np.std(f["Fy"]) * rng.standard_normal(fz.size)
    mz = f["Mz"] + 0.01 * np.std(f["Mz"]) * rng.standard_normal(fz.size)
    return {"Fz": fz, "kappa": np.zeros_like(fz), "alpha_deg": a, "gamma_deg": g, "Fy": fy, "Mz": mz}


@pytest.fixture
def data_csv(tmp_path, lateral_columns):
    path = tmp_path / "data.csv"
    write_table(path, {k: v for k, v in lateral_columns.items() if k != "Mz"})
    return path


def test_fit_end_to_end(capsys, tmp_path, data_csv):
    out, rep = tmp_path / "f.tir", tmp_path / "rep"
    code, stdout, err = run(capsys, "fit", data_csv, "--model", "mf61", "--mode", "fy0",
                            "--start", "mf61_example.tir", "--out", out, "--report", rep)
    assert code == 0, err
    assert "[camber] fitting mf61 (fy0)" in err
    progress = [ln for ln in err.splitlines() if ln.startswith("[camber] fy0 Fy:")]
    assert len(progress) == 1 and "RMSE" in progress[0] and "coefficients fitted" in progress[0]
    assert "fit of mf61 with lm" in stdout and f"wrote {out}" in stdout and "report.md" in stdout
    fitted = read_tir(out)
    template = read_tir(_resolve("mf61_example.tir"))
    assert fitted["FITTYP"] == 61 and fitted["FNOMIN"] == FNOMIN
    assert fitted["PDY1"] == pytest.approx(template["PDY1"], rel=0.02)
    assert fitted["PDY1"] != template["PDY1"]
    assert fitted["QSX1"] == template["QSX1"]        # not in the stage: untouched
    md = (rep / "report.md").read_text()
    assert "# Fit report: mf61" in md and "| fy0 | Fy |" in md and "data.csv" in md
    png = rep / "fit_fy0.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(p.name for p in rep.iterdir()) == ["fit_fy0.png", "report.md"]


def test_fit_reports_progress_per_stage_and_skipped_stages(capsys, tmp_path, lateral_columns):
    path = tmp_path / "lat.csv"
    write_table(path, lateral_columns)
    out = tmp_path / "f.tir"
    code, stdout, err = run(capsys, "fit", path, "--model", "mf61", "--mode", "all", "--start", "mf61_example.tir",
                            "--out", out)
    assert code == 0, err
    stages = [ln.split()[1] for ln in err.splitlines() if ln.startswith("[camber] ") and " points, " in ln]
    assert stages == ["fy0", "mz0"]
    assert "note: stage fx0 skipped: no Fx measured" in stdout
    assert "note: stage mx skipped: no Mx measured" in stdout
    assert "stage fy skipped" in stdout and "combined" in stdout
    assert read_tir(out)["QDZ1"] != read_tir(_resolve("mf61_example.tir"))["QDZ1"]
    assert not (tmp_path / "report.md").exists()


def test_fit_solver_and_loss_options(capsys, tmp_path, data_csv):
    out = tmp_path / "f.tir"
    code, stdout, err = run(capsys, "fit", data_csv, "--model", "mf61", "--mode", "fy0", "--start",
                            "mf61_example.tir", "--out", out, "--solver", "ipopt", "--loss", "linear")
    assert code == 0, err
    assert "fit of mf61 with ipopt" in stdout
    code, stdout, err = run(capsys, "fit", data_csv, "--model", "mf61", "--mode", "fy0", "--start",
                            "mf61_example.tir", "--out", tmp_path / "h.tir", "--loss", "huber")
    assert code == 0, err
    huber, ipopt = read_tir(tmp_path / "h.tir"), read_tir(out)
    assert huber["PDY1"] == pytest.approx(ipopt["PDY1"], rel=0.01) and huber["PDY1"] != ipopt["PDY1"]


def test_fit_refuses_to_overwrite_without_force(capsys, tmp_path, data_csv):
    out = tmp_path / "f.tir"
    out.write_text("precious\n")
    args = ["fit", data_csv, "--model", "mf61", "--mode", "fy0", "--start", "mf61_example.tir", "--out", out]
    code, _, err = run(capsys, *args)
    assert code == 2
    line = error_line(err)
    assert str(out) in line and "exists" in line and "--force" in line
    assert out.read_text() == "precious\n"
    code, _, err = run(capsys, *args, "--force")
    assert code == 0, err
    assert read_tir(out)["FITTYP"] == 61


def test_fit_from_the_defaults_needs_the_fixed_quantities(capsys, tmp_path, data_csv):
    out = tmp_path / "f.tir"
    code, _, err = run(capsys, "fit", data_csv, "--model", "mf61", "--mode", "fy0", "--out", out,
                       "--fnomin", FNOMIN)
    assert code == 2
    line = error_line(err)
    assert "UNLOADED_RADIUS" in line and "LONGVL" in line and "NOMPRES" in line and "--r0" in line
    assert not out.exists()
    code, stdout, err = run(capsys, "fit", data_csv, "--model", "mf61", "--mode", "fy0", "--out", out,
                            "--fnomin", FNOMIN, "--r0", 0.3936, "--longvl", 16.6, "--nompres", 260000)
    assert code == 0, err
    fitted = read_tir(out)
    assert fitted["FNOMIN"] == FNOMIN and fitted["UNLOADED_RADIUS"] == 0.3936
    assert fitted["LONGVL"] == 16.6 and fitted.values_si()["NOMPRES"] == 260000.0
    assert fitted["FITTYP"] == 61


@pytest.mark.parametrize("text, needles", [
    ("Fz,alpha,Fy\n4000,0.01,-100\n", ["bad.csv", "missing column 'kappa'", "found: Fz, alpha, Fy"]),
    ("Fz,kappa,alpha,Fy\n4000,0,0.01,\n4000,0,0.02,\n", ["bad.csv", "'Fy'", "no numeric value"]),
    ("Fz,kappa,alpha,gamma\n4000,0,0.01,0\n", ["bad.csv", "no measured channel"]),
    ("Fz,kappa,alpha_furlong,Fy\n4000,0,0.01,-100\n", ["bad.csv", "furlong"]),
])
def test_fit_bad_data(capsys, tmp_path, text, needles):
    bad = tmp_path / "bad.csv"
    bad.write_text(text)
    out = tmp_path / "f.tir"
    code, stdout, err = run(capsys, "fit", bad, "--model", "mf61", "--mode", "fy0", "--start", "mf61_example.tir",
                            "--out", out)
    assert code == 2
    line = error_line(err)
    for n in needles:
        assert n in line, line
    assert not out.exists() and "Traceback" not in err


def test_fit_missing_data_file(capsys, tmp_path):
    code, _, err = run(capsys, "fit", tmp_path / "nothing.csv", "--model", "mf61", "--start", "mf61_example.tir",
                       "--out", tmp_path / "f.tir")
    assert code == 2 and "nothing.csv" in error_line(err)


@pytest.mark.parametrize("option, value, needle", [
    ("--model", "mf99", "mf99"),
    ("--mode", "fz0", "fz0"),
])
def test_fit_unknown_model_or_mode(capsys, tmp_path, data_csv, option, value, needle):
    args = {"--model": "mf61", "--mode": "fy0", option: value}
    out = tmp_path / "f.tir"
    code, _, err = run(capsys, "fit", data_csv, "--model", args["--model"], "--mode", args["--mode"],
                       "--start", "mf61_example.tir", "--out", out)
    assert code == 2
    line = error_line(err)
    assert needle in line and ("mf61" in line or "fy0" in line)
    assert not out.exists()


def test_fit_unknown_start_file(capsys, tmp_path, data_csv):
    code, _, err = run(capsys, "fit", data_csv, "--model", "mf61", "--mode", "fy0", "--start", tmp_path / "no.tir",
                       "--out", tmp_path / "f.tir")
    assert code == 2 and "no.tir" in error_line(err)


def test_fit_help_lists_models_and_modes(capsys):
    with pytest.raises(SystemExit) as e:
        main(["fit", "--help"])
    assert e.value.code == 0
    text = capsys.readouterr().out
    for word in ("mf52", "mf61", "mf62", "fx0", "fy0", "combined", "all", "--fnomin", "--solver", "--force"):
        assert word in text
