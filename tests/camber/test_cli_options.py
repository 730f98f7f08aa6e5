"""The documented options of `camber tire eval/plot` and `camber export`, end to end, on values."""

from __future__ import annotations

import contextlib
import io
import subprocess

import numpy as np
import pytest

from camber.cli import main


def run(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def read(path):
    with open(path) as fh:
        header = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, comments="#", ndmin=2)
    return {h: data[:, i] for i, h in enumerate(header)}


@pytest.fixture(scope="module")
def grid(tmp_path_factory):
    """Loads, slips and cambers inside mf61_example.tir's ranges, mirror-symmetric in alpha and gamma,
    and two slip angles beyond ALPMAX (0.96 rad in the file)."""
    path = tmp_path_factory.mktemp("grid") / "grid.csv"
    rows = ["Fz,kappa,alpha,gamma,vx"]
    for Fz in (3000.0, 6000.0):
        for kappa in (-0.05, 0.0, 0.08):
            for alpha in (-0.15, -0.05, 0.0, 0.05, 0.15):
                for gamma in (-0.02, 0.02):
                    rows.append(f"{Fz},{kappa},{alpha},{gamma},20")
    rows += ["4000,0,0.96,0,20", "4000,0,1.5,0,20"]
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.fixture(scope="module")
def evals(grid, tmp_path_factory):
    base = tmp_path_factory.mktemp("evals")
    out = {}
    for name, extra in {"combined": [], "pure-limits": ["--pure", "--limits"], "left": ["--mount", "left"]}.items():
        code, _, err = run("tire", "eval", "mf61_example.tir", "--input", grid, "--output", base / f"{name}.csv", *extra)
        assert code == 0, err
        out[name] = read(base / f"{name}.csv")
    return out


def test_pure_slip_ignores_the_other_slip(evals):
    """Pure slip: Fx depends on kappa alone and Fy on alpha alone (no combined-slip weighting)."""
    p = evals["pure-limits"]
    for key, own in (("Fx", "kappa"), ("Fy", "alpha")):
        for Fz in (3000.0, 6000.0):
            for gamma in (-0.02, 0.02):
                for v in np.unique(p[own]):
                    sel = (p["Fz"] == Fz) & (p["gamma"] == gamma) & (p[own] == v)
                    if sel.any():
                        assert np.ptp(p[key][sel]) < 1e-9 * max(1.0, np.max(np.abs(p[key][sel])))
    c = evals["combined"]
    sel = (c["kappa"] == 0.08) & (c["Fz"] == 6000.0) & (c["gamma"] == 0.02)
    assert np.ptp(c["Fx"][sel]) > 10.0                            # combined: the slip angle reduces Fx


def test_limits_clip_the_slip_angle_to_alpmax(evals):
    """At zero longitudinal slip combined and pure Fy are the same function, so the unclipped value at
    1.5 rad comes from the combined run: with --limits 1.5 rad is evaluated at ALPMAX = 0.96 rad."""
    lim, free = evals["pure-limits"], evals["combined"]
    i96, i150 = (np.flatnonzero(np.isclose(free["alpha"], a))[0] for a in (0.96, 1.5))
    assert lim["Fy"][i96] == pytest.approx(free["Fy"][i96], rel=1e-10)       # inside the range: the same
    assert lim["Fy"][i150] == pytest.approx(lim["Fy"][i96], rel=1e-12)       # clipped
    assert free["Fy"][i150] != pytest.approx(free["Fy"][i96], rel=1e-6)      # and the clip matters


def test_mount_mirrors_a_right_hand_tyre(evals):
    """mf61_example.tir is TYRESIDE = RIGHT: mounted left it is the mirror image, evaluated at
    (-alpha, -gamma) with Fy, Mx, Mz negated."""
    right, left = evals["combined"], evals["left"]
    key = {(a, b, c, d): i for i, (a, b, c, d) in enumerate(zip(right["Fz"], right["kappa"], right["alpha"],
                                                                   right["gamma"]))}
    n = 0
    for i in range(left["Fz"].size):
        j = key.get((left["Fz"][i], left["kappa"][i], -left["alpha"][i] + 0.0, -left["gamma"][i] + 0.0))
        if j is None:
            continue
        n += 1
        for k, sign in (("Fx", 1), ("Fy", -1), ("Mx", -1), ("My", 1), ("Mz", -1)):
            assert left[k][i] == pytest.approx(sign * right[k][j], rel=1e-10, abs=1e-9), k
    assert n == 60
    assert not np.allclose(left["Fy"], right["Fy"])                 # the file is not symmetric


def test_tire_plot_pure_refuses_to_overwrite(tmp_path):
    out = tmp_path / "plots"
    assert run("tire", "plot", "mf61_example.tir", "--out", out, "--pure")[0] == 0
    assert sorted(p.name for p in out.iterdir()) == ["tyre_combined.png", "tyre_fx_kappa.png", "tyre_fy_alpha.png",
                                                     "tyre_mz_alpha.png"]
    code, _, err = run("tire", "plot", "mf61_example.tir", "--out", out, "--pure")
    assert code == 2 and "exists; use --force" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plots"]    # no temporary left behind


def test_export_options_reach_the_generated_code(tmp_path):
    out = tmp_path / "qc"
    code, stdout, err = run("export", "quarter-car", "--out", out, "--tire", "mf61_example.tir", "--bake-parameters",
                            "--steps", "250", "--maneuver", "bench-step", "--duration", "0.5", "--dt", "0.002")
    assert code == 0, err
    U = np.loadtxt(out / "maneuver_inputs.csv", delimiter=",", skiprows=1)
    assert U.shape == (251, 3) and np.allclose(np.diff(U[:, 0]), 0.002) and np.isclose(U[-1, 0], 0.5)
    assert np.all(U[U[:, 0] >= 0.5, 2] == 1000.0) and np.all(U[:, 1] == 0.0)      # F_a step, no road
    header = (out / "quarter_car.h").read_text()
    assert "quarter_car_simulate" in header and "quarter_car_tyre" in header
    assert "wrote " + str(out / "main.c") in stdout
    subprocess.run(["make", "-s", "-C", str(out)], check=True, capture_output=True)
    sim = subprocess.run(["./quarter_car_sim", "maneuver_inputs.csv"], cwd=out, capture_output=True, text=True,
                         check=True)
    X = np.loadtxt(sim.stdout.splitlines()[1:], delimiter=",")
    import camber

    cm, _ = camber.compiled("quarter_car")
    res = camber.simulate(cm, U[:, 0], dict(zip(cm.input_names, U[:, 1:].T)))
    for i, s in enumerate(cm.state_names):                           # baked parameters: the bundled values
        assert np.max(np.abs(X[:, 1 + i] - res[s])) < 1e-12


def test_tire_eval_turn_slip_uses_the_phit_column(tmp_path):
    """--turn-slip evaluates the MF 6.1 turn-slip model on the grid's phit column (compared with the
    Python model evaluated independently); without it a non-zero phit is refused, not ignored."""
    import numpy as np

    from camber.cli import main
    from camber.io.table import read_table
    from camber.tyres import tyre

    grid = tmp_path / "grid.csv"
    grid.write_text("Fz,kappa,alpha,gamma,phit\n4000,0,0.02,0,0\n4000,0,0.02,0,0.05\n4000,0.03,0,0,-0.1\n",
                    encoding="utf-8")
    assert main(["tire", "eval", "mf61_example.tir", "--input", str(grid), "--output", str(tmp_path / "a.csv")]) == 2
    assert not (tmp_path / "a.csv").exists()
    assert main(["tire", "eval", "mf61_example.tir", "--input", str(grid), "--output", str(tmp_path / "b.csv"),
                 "--turn-slip"]) == 0
    out = read_table(tmp_path / "b.csv")
    ref = tyre("mf61_example.tir", turn_slip=True).forces([4000.0] * 3, [0, 0, 0.03], [0.02, 0.02, 0], 0.0,
                                                          phit=[0, 0.05, -0.1])
    for k in ("Fx", "Fy", "Mz"):
        np.testing.assert_allclose(out[k], ref[k], rtol=1e-9, atol=1e-9)
    plain = tyre("mf61_example.tir").forces(4000.0, 0.0, 0.02, 0.0)
    assert abs(out["Fy"][0] - plain["Fy"]) < 1e-6 * abs(plain["Fy"])     # phit = 0: the plain model
    assert abs(out["Mz"][1] - out["Mz"][0]) > 1e-3 * abs(out["Mz"][0])   # turn slip changes Mz


def test_tire_strict_refuses_a_file_missing_coefficients(tmp_path):
    """The bundled Sedan PAC2002 file lacks MF 5.2 coefficients (combined slip, Mx, My): tire eval
    warns and evaluates by default, and with --strict stops with one line naming them."""
    import contextlib
    import io

    from camber.cli import main

    grid = tmp_path / "grid.csv"
    grid.write_text("Fz,kappa,alpha\n4000,0,0.02\n", encoding="utf-8")
    args = ["tire", "eval", "Sedan_Pac02Tire.tir", "--input", str(grid)]
    assert main(args + ["--output", str(tmp_path / "a.csv")]) == 0 and (tmp_path / "a.csv").exists()
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = main(args + ["--output", str(tmp_path / "b.csv"), "--strict"])
    assert code == 2 and not (tmp_path / "b.csv").exists()
    lines = [l for l in err.getvalue().splitlines() if l.startswith("camber: error")]
    assert len(lines) == 1 and "Sedan_Pac02Tire.tir" in lines[0] and "RBX1" in lines[0], err.getvalue()


def test_fit_quiet_silences_iteration_lines(tmp_path, monkeypatch):
    """camber fit --quiet: no per-iteration lines. The 2 s threshold is forced to 0, so the run
    without --quiet shows them."""
    import contextlib
    import io

    import camber.fitting
    from camber.cli import main
    from camber.io.tyre_data import synthetic_data, write_tyre_data

    original = camber.fitting.fit
    monkeypatch.setattr(camber.fitting, "fit", lambda *a, **k: original(*a, progress_after=0.0, **k))
    data = tmp_path / "rig.csv"
    write_tyre_data(data, synthetic_data("mf61_example.tir", mode="fy0", noise=0.01, seed=2))
    outs = {}
    for flag in ([], ["--quiet"]):
        err = io.StringIO()
        with contextlib.redirect_stderr(err):
            code = main(["fit", str(data), "--model", "mf61", "--mode", "fy0", "--start", "mf61_example.tir",
                         "--out", str(tmp_path / f"f{len(flag)}.tir")] + flag)
        assert code == 0, err.getvalue()
        outs[bool(flag)] = err.getvalue()
    import re

    per_iteration = re.compile(r"fy0 iteration \d+: cost ")
    assert per_iteration.search(outs[False]) and not per_iteration.search(outs[True])
    assert "[camber]" not in outs[True]                # --quiet: no progress lines at all on stderr
    assert "RMSE" in outs[False]                       # without it, the stage summaries show there too


def test_every_command_takes_quiet_and_it_silences_progress(tmp_path):
    """--quiet on every command; progress lines ([camber] ...) go to stderr without it, none with it,
    and the results are the same."""
    from camber.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    for name, command in sub.choices.items():
        assert "--quiet" in command._option_string_actions, name
    code, out, err = run("simulate", "quarter_car", "--maneuver", "bump", "--duration", "0.5",
                         "--out", tmp_path / "loud")
    assert code == 0 and "[camber]" in err
    code, out_q, err_q = run("simulate", "quarter_car", "--maneuver", "bump", "--duration", "0.5",
                             "--out", tmp_path / "quiet", "--quiet")
    assert code == 0 and "[camber]" not in err_q
    loud, quiet = read(tmp_path / "loud" / "simulation.csv"), read(tmp_path / "quiet" / "simulation.csv")
    for k in loud:
        np.testing.assert_array_equal(loud[k], quiet[k])
    # errors still show with --quiet
    code, _, err = run("simulate", "quarter_car", "--maneuver", "nope", "--out", tmp_path / "x", "--quiet")
    assert code == 2 and err.startswith("camber: error:")
