"""The command line as a careless or hostile user meets it: names typed either way, non-finite and
non-positive numbers, unwritable outputs, Ctrl-C, huge requests, unstable steps, and the
whole-or-nothing output directories behind every command that writes several files."""

from __future__ import annotations

import contextlib
import errno
import io
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from camber.cli import main
from camber.outputs import output_directory
from camber.symbolic.errors import CamberError

CAMBER = [sys.executable, "-m", "camber.cli"]


def run(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exc:          # argparse's own errors (one line too, status 2)
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def one_error_line(err: str) -> str:
    """The error lines of stderr (progress and warnings aside): exactly one, no traceback."""
    assert "Traceback" not in err
    lines = [line for line in err.splitlines() if not line.startswith("[camber]")]
    assert len(lines) == 1, err
    assert lines[0].startswith("camber: error: ")
    return lines[0]


def read_csv(path):
    with open(path) as fh:
        header = fh.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, comments="#")


# --------------------------------------------------------------------------------------------
# names with hyphens or underscores
# --------------------------------------------------------------------------------------------

def test_hyphenated_and_underscored_names_give_identical_runs(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    code, _, err = run("simulate", "quarter_car", "--maneuver", "random-road", "--integrator", "semi-implicit",
                       "--method", "newton-euler", "--duration", "0.3", "--out", a)
    assert code == 0, err
    code, _, err = run("simulate", "quarter-car", "--maneuver", "random_road", "--integrator", "semi_implicit",
                       "--method", "newton_euler", "--duration", "0.3", "--out", b)
    assert code == 0, err
    assert (a / "simulation.csv").read_bytes() == (b / "simulation.csv").read_bytes()
    assert "manoeuvre 'random-road'" in (b / "summary.txt").read_text()


@pytest.mark.parametrize("argv", [
    ["derive", "quarter-car"], ["derive", "half-car", "--method", "newton_euler"], ["stability", "half-car"],
])
def test_hyphenated_model_names_elsewhere(argv):
    code, out, err = run(*argv)
    assert code == 0, err
    assert "half_car" in out or "quarter_car" in out


def test_hyphenated_analysis_and_geometry_names(tmp_path):
    code, out, err = run("kinematics", "maalej-2d", "--analysis", "parallel_travel", "--points", "5",
                         "--out", tmp_path / "k")
    assert code == 0, err
    assert (tmp_path / "k" / "parallel-travel_front.csv").exists()


def test_python_api_accepts_hyphens_too():
    import camber
    from camber.maneuvers import maneuver_inputs

    cm, _ = camber.compiled("quarter-car")
    assert cm.name == "quarter_car"
    assert camber.model("quarter-car", method="newton_euler").name == "quarter_car"
    inputs, T = maneuver_inputs(cm, "random_road", 10.0)
    assert T == 10.0 and set(inputs) == {"z_r"}


# --------------------------------------------------------------------------------------------
# numbers
# --------------------------------------------------------------------------------------------

@pytest.mark.parametrize("argv, needle", [
    (["simulate", "quarter_car", "--maneuver", "bump", "--dt", "nan"], "--dt nan: must be a finite number"),
    (["simulate", "quarter_car", "--maneuver", "bump", "--speed", "inf"], "--speed inf: must be a finite number"),
    (["simulate", "quarter_car", "--maneuver", "bump", "--duration=-inf"], "--duration -inf: must be a finite"),
    (["simulate", "quarter_car", "--maneuver", "bump", "--dt", "0"], "--dt 0: must be a positive number"),
    (["simulate", "quarter_car", "--maneuver", "bump", "--dt", "-0.001"], "--dt -0.001: must be a positive"),
    (["simulate", "quarter_car", "--maneuver", "bump", "--duration", "0"], "--duration 0: must be a positive"),
    (["simulate", "quarter_car", "--maneuver", "bump", "--output-every", "0"], "--output-every 0: must be a positive integer"),
    (["simulate", "quarter_car", "--maneuver", "bump", "--set", "k_s=nan"], "k_s"),
    (["simulate", "quarter_car", "--maneuver", "bump", "--dt", "abc"], "argument --dt: invalid float value: 'abc'"),
    (["simulate", "quarter_car", "--maneuver", "bump", "--out"], "argument --out: expected one argument"),
    (["export", "quarter_car", "--dt", "nan"], "--dt nan: must be a finite number"),
    (["export", "quarter_car", "--steps", "0"], "--steps 0: must be a positive integer"),
    (["kinematics", "sedan", "--analysis", "derivatives", "--roll", "inf"], "--roll inf: must be a finite number"),
    (["fit", "x.csv", "--model", "mf61", "--fnomin", "nan"], "--fnomin nan: must be a finite number"),
])
def test_bad_numbers_are_one_line_errors(tmp_path, monkeypatch, argv, needle):
    monkeypatch.chdir(tmp_path)
    if "--out" not in argv:
        argv = argv + ["--out", str(tmp_path / "o")]
    code, _, err = run(*argv)
    assert code == 2
    assert needle in one_error_line(err)
    assert not (tmp_path / "o").exists()


def test_argparse_errors_are_one_line():
    proc = subprocess.run(CAMBER + ["simulate", "quarter_car"], capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == ["camber: error: simulate: the following arguments are required: --maneuver, "
                                        "--out (see camber simulate --help)"]


# --------------------------------------------------------------------------------------------
# unwritable outputs: one error path for every command, naming the target
# --------------------------------------------------------------------------------------------

@pytest.fixture
def blocked(tmp_path):
    """A path under a regular file: nothing can be created there, even by root (ENOTDIR)."""
    afile = tmp_path / "afile"
    afile.write_text("not a directory\n")
    return afile


@pytest.mark.parametrize("argv, target", [
    (["simulate", "quarter_car", "--maneuver", "bump", "--duration", "0.1", "--out", "{b}/sim"], "{b}/sim"),
    (["tire", "eval", "mf61_example.tir", "--input", "{grid}", "--output", "{b}/out.csv"], "{b}/out.csv"),
    (["tire", "plot", "mf52_example.tir", "--out", "{b}/plots"], "{b}/plots"),
    (["export", "quarter_car", "--duration", "0.1", "--out", "{b}/c"], "{b}/c"),
    (["export", "mf61_example.tir", "--out", "{b}/tyre_c"], "{b}/tyre_c"),
    (["kinematics", "maalej_2d", "--analysis", "parallel-travel", "--points", "5", "--out", "{b}/k"], "{b}/k"),
    (["derive", "quarter_car", "--latex", "{b}/qc.tex"], "{b}/qc.tex"),
    (["simulate", "single_track", "--option", "tyre_model=linear", "--maneuver", "sine-with-dwell",
      "--maneuver-option", "directions=left-right", "--maneuver-option", "max_amplitude=0.5", "--out", "{b}/swd"],
     "{b}/swd"),
    (["optimize", "tracking", "--model", "single_track", "--option", "tyre_model=linear", "--out", "{b}/opt"],
     "{b}/opt"),
])
def test_unwritable_output_is_one_line_naming_the_target(tmp_path, blocked, argv, target):
    grid = tmp_path / "grid.csv"
    grid.write_text("Fz,kappa,alpha\n4000,0,0.02\n")
    argv = [a.format(b=blocked, grid=grid) for a in argv]
    code, _, err = run(*argv)
    assert code == 2
    line = one_error_line(err)
    assert line == f"camber: error: cannot write {target.format(b=blocked)}: {blocked} is not a directory"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "grid.csv"]     # no temporary left


@pytest.mark.may_skip
@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_read_only_directory_says_permission_denied(tmp_path):  # pragma: no cover - runs as non-root only
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        code, _, err = run("simulate", "quarter_car", "--maneuver", "bump", "--duration", "0.1", "--out", ro / "sim")
        assert code == 2 and one_error_line(err) == f"camber: error: cannot write {ro / 'sim'}: Permission denied"
    finally:
        ro.chmod(0o755)


def test_os_error_while_writing_names_the_file_not_the_temporary(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(CamberError) as e:
        with output_directory(out, ["simulation.csv"]) as work:
            raise OSError(errno.ENOSPC, "No space left on device", str(work / ".simulation.csv.k2j3.tmp"))
    assert str(e.value) == f"cannot write {out / 'simulation.csv'}: No space left on device"
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------------------------
# whole or nothing
# --------------------------------------------------------------------------------------------

def test_output_directory_appears_whole_or_not_at_all(tmp_path):
    out = tmp_path / "deep" / "er" / "out"
    with pytest.raises(RuntimeError):
        with output_directory(out, ["a.txt", "b.txt"]) as work:
            (work / "a.txt").write_text("1")
            assert not out.exists()                               # nothing visible while writing
            raise RuntimeError("half way")
    assert list(tmp_path.iterdir()) == []                          # parents it created are gone too
    with output_directory(out, ["a.txt", "b.txt"]) as work:
        (work / "a.txt").write_text("1")
        (work / "b.txt").write_text("2")
    assert sorted(p.name for p in out.iterdir()) == ["a.txt", "b.txt"]
    assert sorted(p.name for p in out.parent.iterdir()) == ["out"]


def test_force_replaces_old_outputs_only_at_the_end_and_keeps_other_files(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "a.txt").write_text("old")
    (out / "sub").mkdir()
    (out / "sub" / "old.png").write_text("old")
    (out / "mine.txt").write_text("the user's")
    with pytest.raises(CamberError, match=r"a.txt: exists; use --force"):
        with output_directory(out, ["a.txt", "sub"]):
            pass
    with pytest.raises(KeyboardInterrupt):
        with output_directory(out, ["a.txt", "sub"], force=True) as work:
            (work / "a.txt").write_text("new")
            raise KeyboardInterrupt
    assert (out / "a.txt").read_text() == "old" and (out / "sub" / "old.png").exists()
    with output_directory(out, ["a.txt", "sub"], force=True) as work:
        (work / "a.txt").write_text("new")
        (work / "sub").mkdir()
        (work / "sub" / "new.png").write_text("new")
    assert (out / "a.txt").read_text() == "new"
    assert sorted(p.name for p in (out / "sub").iterdir()) == ["new.png"]
    assert (out / "mine.txt").read_text() == "the user's"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_a_failed_simulation_leaves_no_output_and_the_rerun_needs_no_force(tmp_path, monkeypatch):
    import camber.codegen.simulate as simmod

    out = tmp_path / "sim"
    real = simmod.SimulationResult.plot

    def broken(self, *a, **k):          # the CSV and summary are written, then the plot fails
        raise KeyboardInterrupt

    monkeypatch.setattr(simmod.SimulationResult, "plot", broken)
    code, _, err = run("simulate", "quarter_car", "--maneuver", "bump", "--duration", "0.2", "--out", out)
    assert code == 130 and err.strip().splitlines()[-1] == "camber: interrupted"
    assert list(tmp_path.iterdir()) == []
    monkeypatch.setattr(simmod.SimulationResult, "plot", real)
    code, _, err = run("simulate", "quarter_car", "--maneuver", "bump", "--duration", "0.2", "--out", out)
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["acceleration_psd.png", "body_acceleration.png", "corners.png",
                                                     "metrics.json", "simulation.csv", "simulation.png", "summary.txt"]


# --------------------------------------------------------------------------------------------
# Ctrl-C
# --------------------------------------------------------------------------------------------

def test_interrupt_in_process_is_one_line_and_status_130(monkeypatch):
    import camber.cli as cli

    def interrupted(args):
        raise KeyboardInterrupt

    def casadi_interrupted(args):     # what CasADi raises when Ctrl-C arrives inside its C++ code
        raise RuntimeError(".../casadi/core/function.cpp: Error in Function::call: KeyboardInterrupt")

    def pending_interrupt(args):      # a C call that returned while the KeyboardInterrupt was pending
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("<built-in function call> returned a result with an exception set") from exc

    for fake in (interrupted, casadi_interrupted, pending_interrupt):
        monkeypatch.setattr(cli, "cmd_models", fake)
        code, out, err = run("models")
        assert code == 130 and err == "camber: interrupted\n" and out == ""

    def plain_error(args):            # an ordinary bug is not mistaken for Ctrl-C
        raise SystemError("a real bug")

    monkeypatch.setattr(cli, "cmd_models", plain_error)
    with pytest.raises(SystemError, match="a real bug"):
        run("models")


def test_sigint_during_demo_exits_130_with_one_line_and_no_partial_output(tmp_path):
    out = tmp_path / "demo"
    env = dict(os.environ)
    # Ctrl-C as in a terminal: the child starts with SIGINT at its default, also when this suite runs
    # as a background job (where the shell ignores SIGINT and children inherit that, so Python would
    # ignore it too, as camber rightly does)
    proc = subprocess.Popen(CAMBER + ["demo", "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env=env, cwd=tmp_path,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        partial = []
        while time.monotonic() < deadline and proc.poll() is None:      # wait until files are half written
            partial = [p for d in tmp_path.glob("demo.tmp-*") for p in d.iterdir()]
            if len(partial) >= 2:
                break
            time.sleep(0.1)
        assert len(partial) >= 2, "the demo wrote nothing to interrupt"
        sent = time.monotonic() - (deadline - 120)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, (f"SIGINT sent {sent:.1f} s after the start, with {len(partial)} files "
                                    f"written ({sorted(p.name for p in partial)}); stderr: {stderr[-3000:]}")
    assert "Traceback" not in stderr
    errors = [line for line in stderr.splitlines() if not line.startswith("[camber]")]
    assert errors == ["camber: interrupted"]
    assert list(tmp_path.iterdir()) == []                           # no demo/, no demo.tmp-*


# --------------------------------------------------------------------------------------------
# the compile cache message
# --------------------------------------------------------------------------------------------

def test_deriving_message_only_on_a_cache_miss(tmp_path, monkeypatch):
    monkeypatch.setenv("CAMBER_CACHE_DIR", str(tmp_path / "cache"))
    argv = ["simulate", "quarter_car", "--maneuver", "bench-step", "--duration", "0.05"]
    code, _, err = run(*argv, "--out", tmp_path / "a")
    assert code == 0 and "deriving and compiling" in err and "loaded from the cache" not in err
    assert "(compiled now)" in (tmp_path / "a" / "summary.txt").read_text()
    code, _, err = run(*argv, "--out", tmp_path / "b")
    assert code == 0 and "deriving and compiling" not in err and "loaded from the cache" in err
    assert "(cached)" in (tmp_path / "b" / "summary.txt").read_text()


# --------------------------------------------------------------------------------------------
# huge requests, unstable and coarse steps
# --------------------------------------------------------------------------------------------

def test_a_million_seconds_is_refused_before_any_work(tmp_path):
    code, _, err = run("simulate", "quarter_car", "--maneuver", "bump", "--duration", "1e6", "--out", tmp_path / "o")
    assert code == 2
    assert "simulated in" not in err   # refused before integrating
    line = one_error_line(err)
    assert "1,000,000,001 samples" in line and "GiB of memory" in line and "--output-every" in line
    assert not (tmp_path / "o").exists()


def test_output_every_keeps_every_nth_step(tmp_path):
    code, _, err = run("simulate", "quarter_car", "--maneuver", "bump", "--duration", "1", "--out", tmp_path / "a")
    assert code == 0, err
    code, _, err = run("simulate", "quarter_car", "--maneuver", "bump", "--duration", "1", "--output-every", "10",
                       "--out", tmp_path / "b")
    assert code == 0, err
    ha, a = read_csv(tmp_path / "a" / "simulation.csv")
    hb, b = read_csv(tmp_path / "b" / "simulation.csv")
    assert ha == hb and b.shape == (101, a.shape[1])
    np.testing.assert_allclose(b, a[::10], rtol=1e-12, atol=1e-12)   # the same RK4 steps, decimated


@pytest.mark.parametrize("integrator, stable", [("rk4", "0.03589 s"), ("euler", "0.0122 s")])
def test_unstable_step_is_an_error_naming_a_stable_step(tmp_path, integrator, stable):
    """The issue: --dt 0.05 gave 9e9 N (RK4) and 6e12 N (Euler) with exit status 0."""
    code, _, err = run("simulate", "quarter_car", "--maneuver", "bump", "--dt", "0.05", "--integrator", integrator,
                       "--out", tmp_path / "o")
    assert code == 2
    line = one_error_line(err)
    assert f"with '{integrator}' would diverge" in line and f"largest stable {integrator} step" in line
    assert stable in line and "mode 11.8 Hz" in line
    assert "[camber] warning: input 'z_r'" in err and "covered by only 4 steps of 0.05 s" in err
    assert not (tmp_path / "o").exists()


def test_a_step_over_the_bump_warns_even_when_stable(tmp_path):
    """--dt 1 steps over the 0.2 s bump: with the (A-stable) semi-implicit method it runs, but warns."""
    code, _, err = run("simulate", "quarter_car", "--maneuver", "bump", "--dt", "1", "--integrator", "semi-implicit",
                       "--out", tmp_path / "o")
    assert code == 0
    assert "[camber] warning: input 'z_r'" in err and "lasts 0.2 s, covered by only 0.2 steps of 1 s" in err
    h, data = read_csv(tmp_path / "o" / "simulation.csv")
    assert np.all(data[:, h.index("road_height")] == 0.0)            # the road it saw: no bump at all


# --------------------------------------------------------------------------------------------
# camber stability, camber maneuvers
# --------------------------------------------------------------------------------------------

def test_stability_command_matches_numpy(capsys):
    import camber

    code, out, err = run("stability", "quarter_car")
    assert code == 0, err
    cm, _ = camber.compiled("quarter_car")
    A, _ = cm.linearize(cm.static_equilibrium())
    lam = np.linalg.eigvals(A)
    freqs = sorted(np.abs(lam[lam.imag > 0]) / (2 * np.pi))[::-1]
    # columns: mode, eigenvalue (1 or 3 words), frequency, damping, state, (motion)
    rows = [line.split() for line in out.splitlines() if line[:1].isdigit()]
    rows = [r[:-1] if r[-1].startswith("(") else r for r in rows]
    assert [float(r[-3]) for r in rows] == pytest.approx(freqs, rel=1e-5)       # 11.754, 1.394 Hz
    zeta = -lam.real / np.abs(lam)
    # explicit Euler: h = min 2 zeta / omega (Maalej Eq. 5.21)
    euler = next(line for line in out.splitlines() if line.strip().startswith("euler"))
    assert float(euler.split()[1]) == pytest.approx(np.min(2 * zeta / np.abs(lam)), rel=1e-3)
    assert "rk4           0.03589 s" in out and "cvodes        adaptive" in out
    assert "semi-implicit unconditionally stable" in out


def test_stability_respects_set(capsys):
    code, soft, _ = run("stability", "quarter_car")
    code2, stiff, _ = run("stability", "quarter_car", "--set", "k_t=900000")
    assert code == code2 == 0
    rk4 = lambda text: float(next(l for l in text.splitlines() if l.strip().startswith("rk4")).split()[1])  # noqa: E731
    # a four times stiffer tyre raises the wheel-hop frequency by about 2: the stable step roughly halves
    assert 0.4 < rk4(stiff) / rk4(soft) < 0.6


def test_maneuvers_lists_every_manoeuvre_and_its_roles():
    from camber.maneuvers import MANEUVERS

    code, out, _ = run("maneuvers")
    assert code == 0
    from camber.maneuvers import maneuver_class, maneuver_names

    lines = out.splitlines()
    heads = {line.split()[0]: i for i, line in enumerate(lines) if line and not line.startswith(" ")}
    assert set(maneuver_names()) <= set(heads)
    for name in maneuver_names():
        cls, i = maneuver_class(name), heads[name]
        assert cls.description in lines[i]
        assert lines[i + 1].strip().startswith("needs: ") and lines[i + 2].strip().startswith("options: ")
        for key in cls.options:
            assert f"{key}=" in lines[i + 2], (name, key)
    assert "road_height" in lines[heads["bump"] + 1] and "wheel_force" in lines[heads["bench"] + 1]
    assert "position_x" in lines[heads["iso3888-1"] + 1]


def test_interrupted_fit_report_leaves_no_half_report(tmp_path, monkeypatch):
    """The issue: Ctrl-C left a fit report with some plots and no report.md, and the rerun then
    refused without --force.  The fitted .tir is written first (by design); the report is whole or absent."""
    import camber.fit_report as fr
    from camber.fitting import fit
    from camber.io.tyre_data import synthetic_data

    data = synthetic_data("mf61_example.tir", mode="fy0", loads=(1.0,), cambers_deg=(0.0,),
                          alpha_deg=tuple(np.linspace(-10, 10, 11)), noise=0.0)
    real = fr.atomic_write

    def interrupted(path, *a, **k):
        if Path(path).name == "report.md":           # the figures are written, then Ctrl-C
            raise KeyboardInterrupt
        return real(path, *a, **k)

    monkeypatch.setattr(fr, "atomic_write", interrupted)
    with pytest.raises(KeyboardInterrupt):
        fit(data, "mf61", "fy0", start="mf61_example.tir", out=tmp_path / "fitted.tir", report=tmp_path / "report")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fitted.tir"]
    monkeypatch.setattr(fr, "atomic_write", real)
    fit(data, "mf61", "fy0", start="mf61_example.tir", out=tmp_path / "fitted2.tir", report=tmp_path / "report")
    assert sorted(p.name for p in (tmp_path / "report").iterdir()) == ["fit_fy0.png", "report.md"]


def test_a_swallowed_ctrl_c_still_ends_the_command_as_interrupted_and_commits_nothing(tmp_path):
    """A library that turns the KeyboardInterrupt into something its caller ignores (CasADi wraps one
    raised in a Python callback into a RuntimeError) must not make Ctrl-C a no-op: the command's
    outputs are not committed and it exits 130.  Run in a child process with SIGINT at its default
    (a signal sent to a pytest-xdist worker would interrupt the worker)."""
    out = tmp_path / "o"
    script = f"""
import os, signal, sys, time
import camber.cli as cli
from camber.outputs import output_directory

def swallowing(args):
    with output_directory({str(out)!r}, ["a.txt"], False) as work:
        (work / "a.txt").write_text("half")
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(2.0)
        except KeyboardInterrupt:
            pass                          # what a careless library might do
    return 0

cli.cmd_models = swallowing
code = cli.main(["models"])
assert signal.getsignal(signal.SIGINT) is signal.default_int_handler, "handler not restored"
sys.exit(code)
"""
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, cwd=tmp_path,
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert proc.returncode == 130, proc.stderr[-2000:]
    assert proc.stderr.strip().splitlines() == ["camber: interrupted"]
    assert not out.exists() and list(tmp_path.iterdir()) == []
