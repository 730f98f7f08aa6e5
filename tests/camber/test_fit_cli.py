"""`camber fit`: data CSV in, fitted .tir and report out; bad input ends with exit status 2 and one
line on stderr.

Magic Formula fits start from a perturbed copy of the generating .tir (ten main coefficients off
by 10-25 %) and are checked against the generating values; the classic models are fitted on the
1988 measured data (Maalej, Appendix A) and checked against numbers read off the data directly
(secant cornering stiffness at 2 deg, peak force) and an RMSE bound.
"""

from __future__ import annotations

import numpy as np
import pytest

from camber.cli import main
from camber.io.table import write_table
from camber.io.tir import read_tir
from camber.tyres import _resolve, tyre

FNOMIN = 6752.0    # mf61_example.tir


LBF = 4.4482216152605
FACTORS = {"PCY1": 1.1, "PDY1": 0.9, "PDY2": 1.2, "PKY1": 1.2, "PKY2": 0.85, "PKY4": 1.1, "PEY1": 1.25,
           "PEY2": 0.8, "PHY1": 1.2, "PVY1": 1.2}


def perturbed_tir(tmp_path, name="mf61_example.tir"):
    """A copy of a bundled .tir with the FACTORS applied (file units; these keys are dimensionless)."""
    tir = read_tir(_resolve(name))
    for k, f in FACTORS.items():
        if k in tir and tir[k] != 0:
            tir.set(k, float(tir[k]) * f)
    path = tmp_path / f"start_{name}"
    tir.write(path)
    return path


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
    start = perturbed_tir(tmp_path)
    code, stdout, err = run(capsys, "fit", data_csv, "--model", "mf61", "--mode", "fy0",
                            "--start", start, "--out", out, "--report", rep)
    assert code == 0, err
    assert "[camber] fitting mf61 (fy0)" in err
    progress = [ln for ln in err.splitlines() if ln.startswith("[camber] fy0 Fy:")]
    assert len(progress) == 1 and "RMSE" in progress[0] and "coefficients fitted" in progress[0]
    assert "fit of mf61 with lm" in stdout and f"wrote {out}" in stdout and "report.md" in stdout
    fitted = read_tir(out)
    template = read_tir(_resolve("mf61_example.tir"))      # the generating file
    started = read_tir(start)
    assert fitted["FITTYP"] == 61 and fitted["FNOMIN"] == FNOMIN
    for k, tol in (("PDY1", 0.01), ("PCY1", 0.02), ("PKY1", 0.03)):   # from 10-20 % off, to within the noise
        assert fitted[k] == pytest.approx(template[k], rel=tol), k
        assert abs(started[k] / template[k] - 1) > 0.09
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
    start = perturbed_tir(tmp_path)
    template = read_tir(_resolve("mf61_example.tir"))
    fitted = {}
    for solver, loss in (("lm", "linear"), ("ipopt", "linear"), ("lm", "huber"), ("ipopt", "huber")):
        out = tmp_path / f"{solver}_{loss}.tir"
        code, stdout, err = run(capsys, "fit", data_csv, "--model", "mf61", "--mode", "fy0", "--start", start,
                                "--out", out, "--solver", solver, "--loss", loss)
        assert code == 0, err
        assert f"fit of mf61 with {solver}" in stdout
        fitted[solver, loss] = read_tir(out)
        assert fitted[solver, loss]["PDY1"] == pytest.approx(template["PDY1"], rel=0.01)
    # the two solvers find the same least-squares optimum; Huber is a different problem
    # (LM re-estimates the Huber threshold at every step, IPOPT fixes it after a least-squares pass)
    for k, tol in (("PDY1", 0.005), ("PKY1", 0.02), ("PEY1", 0.05)):
        assert fitted["ipopt", "linear"][k] == pytest.approx(fitted["lm", "linear"][k], rel=1e-5), k
        assert fitted["ipopt", "huber"][k] == pytest.approx(fitted["lm", "huber"][k], rel=tol), k
    assert fitted["lm", "huber"]["PDY1"] != fitted["lm", "linear"]["PDY1"]
    assert fitted["ipopt", "huber"]["PDY1"] != fitted["ipopt", "linear"]["PDY1"]


@pytest.mark.parametrize("name, version", [("mf52_example.tir", 6), ("mf62_example.tir", 62)])
def test_fit_other_magic_formula_versions(capsys, tmp_path, name, version):
    t = tyre(name)
    fnomin = read_tir(_resolve(name)).values_si()["FNOMIN"]
    fz, a = np.meshgrid(fnomin * np.array([0.6, 1.0, 1.4]), np.linspace(-12, 12, 25), indexing="ij")
    fz, a = fz.ravel(), a.ravel()
    fy = t.forces(fz, 0.0, np.radians(a), 0.0, outputs=("Fy",))["Fy"]
    path = tmp_path / "d.csv"
    write_table(path, {"Fz": fz, "kappa": np.zeros_like(fz), "alpha_deg": a, "Fy": fy})
    out = tmp_path / "f.tir"
    model = {6: "mf52", 62: "mf62"}[version]
    code, stdout, err = run(capsys, "fit", path, "--model", model, "--mode", "fy0", "--start",
                            perturbed_tir(tmp_path, name), "--out", out)
    assert code == 0, err
    fitted, template = read_tir(out), read_tir(_resolve(name))
    assert fitted["FITTYP"] == version
    for k in ("PDY1", "PKY1"):
        assert fitted[k] == pytest.approx(template[k], rel=1e-3), k   # exact data: recovered


@pytest.fixture(scope="module")
def maalej_csv(tmp_path_factory):
    """The 1988 measured data (Maalej, Appendix A) as camber CSV files (SI, ISO-W)."""
    from camber.io.tyre_data import maalej1988_data, write_tyre_data

    folder = tmp_path_factory.mktemp("maalej")
    d = maalej1988_data()
    for key in ("fy_vs_slip", "fx_vs_slip"):
        write_tyre_data(folder / f"{key}.csv", d[key])
    return folder, d


def _classic_model(name, path):
    from camber.codegen.tyres import compile_tyre
    from camber.symbolic.parameters import load_parameter_set
    from camber.symbolic.tyres.classic import build_classic

    return compile_tyre(build_classic(name, load_parameter_set(path)))


@pytest.mark.parametrize("model, name, rmse_max, stiffness_tol, peak_tol", [
    ("pacejka87", "pacejka87_fy", 0.02, 0.10, 0.03),
    ("segel", "segel", 0.025, None, 0.03),
    ("polynomial", "polynomial_fy", 0.02, None, 0.03),
    ("dugoff", "dugoff", 0.05, 0.10, 0.06),
])
def test_classic_fits_on_the_1988_measured_data(capsys, tmp_path, maalej_csv, model, name, rmse_max,
                                                stiffness_tol, peak_tol):
    folder, d = maalej_csv
    out = tmp_path / f"{model}.toml"
    code, stdout, err = run(capsys, "fit", folder / "fy_vs_slip.csv", "--model", model, "--out", out)
    assert code == 0, err
    assert "Traceback" not in err and f"wrote {out}" in stdout
    t = _classic_model(name, out)
    fy = d["fy_vs_slip"]
    pure = fy.select(fy.inputs["kappa"] == 0)           # 5 points, alpha 2..16 deg, 800 lbf
    peak_measured = float(np.max(np.abs(pure.outputs["Fy"])))
    # the points the model was fitted to: s = 0 for the pure-slip models, every point for Dugoff
    used = fy if model == "dugoff" else pure
    y = t.forces(used.inputs["Fz"], used.inputs["kappa"], used.inputs["alpha"], vx=used.inputs["vx"],
                 outputs=("Fy",))["Fy"]
    rmse = float(np.sqrt(np.mean((y - used.outputs["Fy"]) ** 2)))
    assert rmse < rmse_max * float(np.ptp(used.outputs["Fy"])), rmse
    # read off the data: peak |Fy| at s = 0 and the secant cornering stiffness of the 2 deg point
    a = np.radians(np.linspace(0.25, 16, 64))
    n = a.size
    curve = t.forces(np.full(n, 800 * LBF), np.zeros(n), a, vx=np.full(n, pure.inputs["vx"][0]), outputs=("Fy",))["Fy"]
    assert float(np.max(np.abs(curve))) == pytest.approx(peak_measured, rel=peak_tol)
    if stiffness_tol is not None:
        secant = abs(pure.outputs["Fy"][0]) / pure.inputs["alpha"][0]       # [N/rad]
        assert abs(curve[0]) / a[0] == pytest.approx(secant, rel=stiffness_tol)


def test_dugoff_fit_on_the_1988_braking_data(capsys, tmp_path, maalej_csv):
    folder, d = maalej_csv
    out = tmp_path / "dugoff_fx.toml"
    code, stdout, err = run(capsys, "fit", folder / "fx_vs_slip.csv", "--model", "dugoff", "--out", out)
    assert code == 0, err
    fx = d["fx_vs_slip"]
    t = _classic_model("dugoff", out)
    y = t.forces(fx.inputs["Fz"], fx.inputs["kappa"], fx.inputs["alpha"], vx=fx.inputs["vx"], outputs=("Fx",))["Fx"]
    rmse = float(np.sqrt(np.mean((y - fx.outputs["Fx"]) ** 2)))
    start = _classic_model_default("dugoff", fx)
    assert rmse < 0.08 * float(np.ptp(fx.outputs["Fx"])) and rmse < 0.5 * start
    # braking: the force opposes the slip, and the largest |Fx| of the model is near the measured one
    assert np.all(y[fx.inputs["kappa"] < -0.01] < 0)
    assert float(np.max(np.abs(y))) == pytest.approx(float(np.max(np.abs(fx.outputs["Fx"]))), rel=0.1)


def _classic_model_default(name, data):
    """RMSE of the bundled (start) set on the data's channel."""
    from camber.codegen.tyres import compile_tyre
    from camber.symbolic.tyres.classic import build_classic

    ch = next(iter(data.outputs))
    y = compile_tyre(build_classic(name)).forces(data.inputs["Fz"], data.inputs["kappa"], data.inputs["alpha"],
                                                 vx=data.inputs["vx"], outputs=(ch,))[ch]
    return float(np.sqrt(np.mean((y - data.outputs[ch]) ** 2)))


def test_polynomial_refuses_solver_options_that_do_not_apply(capsys, tmp_path, maalej_csv):
    folder, _ = maalej_csv
    out = tmp_path / "p.toml"
    code, _, err = run(capsys, "fit", folder / "fy_vs_slip.csv", "--model", "polynomial", "--out", out,
                       "--loss", "huber")
    assert code == 2
    line = error_line(err)
    assert "polynomial" in line and "loss='huber'" in line and "does not apply" in line
    assert not out.exists()


def test_camber_fit_api_with_weights_matches_fit_tyre(tmp_path, data_csv, lateral_columns):
    from camber.fitting import fit
    from camber.io.tyre_data import read_tyre_data
    from camber.ocp.fitting import fit_tyre

    start = perturbed_tir(tmp_path)
    d = read_tyre_data(data_csv)
    w = np.where(np.abs(d.inputs["alpha"]) > np.radians(5), 3.0, 1.0)
    a = fit(data_csv, model="mf61", mode="fy0", start=start, weights={"Fy": w}, verbose=False)
    b = fit_tyre(d, "mf61", "fy0", start=read_tir(start).values_si(), weights={"Fy": w}, verbose=False)
    c = fit(data_csv, model="mf61", mode="fy0", start=start, verbose=False)
    for k in a.stage("fy0").fitted:
        assert a.values[k] == pytest.approx(b.values[k], rel=1e-10), k
    assert any(abs(a.values[k] - c.values[k]) > 1e-3 * abs(c.values[k]) for k in ("PDY1", "PKY1", "PEY1"))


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
