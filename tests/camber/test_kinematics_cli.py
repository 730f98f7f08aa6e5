"""`camber kinematics`: outputs of each analysis, values against the API, --force, one-line errors."""

import contextlib
import io
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from camber.cli import main
from camber.io.table import read_table, split_unit
from camber.kinematics import (KinematicSuspension, opposite_travel, parallel_travel, read_derivative_table,
                               steer_sweep, suspension_derivatives)
from camber.kinematics_plots import figure_files, plot_curves, plot_derivative_table, summary_table
from camber.symbolic.errors import CamberError

# A two-axle geometry: front double wishbone (the sample dw.toml, with static camber/toe and a
# spring rate added), rear five-link.  Illustrative numbers, written for these tests.
VEHICLE = """
[geometry]
name = "two_axle_test"
source = "illustrative test geometry, not measured"
length_unit = "mm"
"""
CG = """
[vehicle]
cg = [-1300, 0, 550]
brake_front_fraction = 0.65
drive_front_fraction = 0.0
"""
FRONT = """
[front]
type = "double_wishbone"
wheel_radius = 310
camber_deg = -0.5
toe_deg = 0.1
%s
spring_rate = { value = 30.0, unit = "N/mm" }
spring_preload = { value = 3800.0, unit = "N" }
[front.hardpoints]
lower_front = [200, 350, 150]
lower_rear = [-200, 350, 170]
lower_outer = [0, 720, 140]
upper_front = [150, 450, 520]
upper_rear = [-150, 450, 530]
upper_outer = [-10, 660, 540]
tie_rod_inner = [-120, 330, 200]
tie_rod_outer = [-130, 700, 190]
wheel_centre = [0, 780, 310]
spring_lower = [0, 600, 170]
spring_upper = [0, 560, 600]
"""
REAR = """
[rear]
type = "multilink"
wheel_radius = 310
camber_deg = -1.0
toe_deg = 0.2
[rear.hardpoints]
upper_front_inner = [-2600, 450, 500]
upper_front_outer = [-2670, 680, 520]
upper_rear_inner = [-2850, 460, 490]
upper_rear_outer = [-2740, 680, 520]
lower_front_inner = [-2450, 350, 180]
lower_front_outer = [-2660, 730, 130]
lower_rear_inner = [-2900, 380, 170]
lower_rear_outer = [-2740, 730, 130]
toe_link_inner = [-2950, 400, 220]
toe_link_outer = [-2860, 720, 200]
wheel_centre = [-2700, 780, 310]
spring_lower = [-2700, 650, 200]
spring_upper = [-2700, 600, 600]
"""
N = 11          # sweep points: enough for the curves, quick


def run(*argv):
    """``camber.cli.main`` with stdout and stderr captured: (exit code, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def one_line_error(code, err, needle):
    """A failure is exit status 2 and one line ``camber: error: ...`` (after any progress lines)."""
    lines = [l for l in err.splitlines() if not l.startswith("[camber] ")]
    assert code == 2, err
    assert len(lines) == 1 and lines[0].startswith("camber: error: "), err
    assert "Traceback" not in err
    assert needle in lines[0], lines[0]


@pytest.fixture(scope="module")
def geometry_files(tmp_path_factory):
    d = tmp_path_factory.mktemp("geometry")
    files = {"two": VEHICLE + CG + FRONT % "" + REAR,
             "no_cg": VEHICLE + FRONT % "" + REAR,
             "unsteered": VEHICLE + CG + FRONT % "steered = false" + REAR}
    for name, text in files.items():
        (d / f"{name}.toml").write_text(text)
    return {name: d / f"{name}.toml" for name in files}


@pytest.fixture(scope="module")
def suspension(geometry_files):
    """The API side, compiled once for the comparisons."""
    return KinematicSuspension(geometry_files["two"])


@pytest.fixture(scope="module")
def runs(geometry_files, tmp_path_factory):
    """Each analysis run once through the CLI (parallel travel on both axles, the others on one)."""
    geom = geometry_files["two"]
    argv = {"parallel-travel": ["--points", N],
            "opposite-travel": ["--points", N, "--axle", "front", "--travel", -50, 40],
            "steer": ["--points", N, "--rack", -50, 50],
            "derivatives": []}
    out = {}
    for analysis, extra in argv.items():
        d = tmp_path_factory.mktemp(analysis)
        out[analysis] = (*run("kinematics", geom, "--analysis", analysis, "--out", d, *extra), d)
    return out


def api_curves(suspension, analysis, axle):
    if analysis == "parallel-travel":
        return parallel_travel(suspension, axle, n=N)
    if analysis == "opposite-travel":
        return opposite_travel(suspension, axle, travel=(-0.05, 0.04), n=N)
    return steer_sweep(suspension, axle, rack=(-0.05, 0.05), n=N)


SWEEPS = {"parallel-travel": ["front", "rear"], "opposite-travel": ["front"], "steer": ["front"]}


@pytest.mark.parametrize("analysis", SWEEPS)
def test_sweep_writes_csv_and_figures(runs, analysis):
    code, stdout, err, d = runs[analysis]
    assert code == 0, err
    assert "[camber]" in err                                      # progress on stderr
    written = sorted(p.name for p in d.iterdir())
    expected_csv = [f"{analysis}_{axle}.csv" for axle in SWEEPS[analysis]]
    assert [n for n in written if n.endswith(".csv")] == sorted(expected_csv)
    pngs = [n for n in written if n.endswith(".png")]
    possible = {n for axle in SWEEPS[analysis] for n in figure_files(analysis, axle)}
    assert set(pngs) <= possible and len(pngs) >= 4 * len(SWEEPS[analysis])
    for n in pngs:
        assert (d / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not [n for n in written if n.startswith(".")]             # no temporary files left
    key = {"parallel-travel": "camber_toe", "opposite-travel": "roll_centre", "steer": "steer"}[analysis]
    assert f"{analysis}_front_{key}.png" in pngs
    if analysis == "parallel-travel":
        assert "parallel-travel_front_anti.png" in pngs and "parallel-travel_rear_motion_ratio.png" in pngs


@pytest.mark.parametrize("analysis", SWEEPS)
def test_sweep_csv_values_equal_the_api(runs, suspension, analysis):
    _, _, _, d = runs[analysis]
    for axle in SWEEPS[analysis]:
        path = d / f"{analysis}_{axle}.csv"
        curves = api_curves(suspension, analysis, axle)
        header = path.read_text().splitlines()[1].split(",")
        assert header == [curves.header(n) for n in curves.columns]
        left = "FL" if axle == "front" else "RL"
        for h in (f"camber_{left}_deg", f"toe_{left}_deg", f"caster_{left}_deg", "roll_centre_height_mm",
                  "track_change_mm", f"camber_gain_{left}_deg_per_m"):
            assert h in header
        for name, h in zip(curves.columns, header):                  # every column with a unit has a suffix
            if curves.units[name]:
                assert h != name and h.startswith(name + "_"), h
        table = read_table(path)
        rows = table.lines - 3                                       # line 1 comment, line 2 header
        finite = np.all([np.isfinite(v) for v in curves.columns.values()], axis=0)
        assert list(rows) == list(np.flatnonzero(finite))            # only rows with nan are left out
        checked = 0
        for name in curves.columns:
            bare, unit = split_unit(curves.header(name))
            assert bare == name, curves.header(name)
            expected = curves.columns[name][rows]                    # SI: % columns are fractions, as read_table reads pct
            np.testing.assert_allclose(table[name], expected, rtol=1e-9, atol=0, err_msg=name)
            checked += 1
        assert checked == len(curves.columns)


def test_compound_unit_columns_round_trip(runs, suspension):
    _, _, _, d = runs["parallel-travel"]
    table = read_table(d / "parallel-travel_front.csv")
    curves = api_curves(suspension, "parallel-travel", "front")
    np.testing.assert_allclose(table["camber_gain_FL"], curves["camber_gain_FL"], rtol=1e-9)
    np.testing.assert_allclose(table["wheel_rate_FL"], curves["wheel_rate_FL"], rtol=1e-9)


def _summary_value(stdout, label):
    """The numbers at the end of the summary row starting with ``label``."""
    for line in stdout.splitlines():
        if line.strip().startswith(label):
            values = []
            for token in reversed(line.split()):
                try:
                    values.insert(0, float(token))
                except ValueError:
                    return values
    raise AssertionError(f"no '{label}' row in\n{stdout}")


def test_sweep_summaries_quote_design_values(runs, suspension):
    stdout = runs["parallel-travel"][1]
    assert "parallel-travel, front axle" in stdout and "parallel-travel, rear axle" in stdout
    curves = api_curves(suspension, "parallel-travel", "front")
    i0 = N // 2
    gain = _summary_value(stdout, "camber gain")[0]
    assert math.isclose(gain, math.degrees(curves["camber_gain_FL"][i0]) / 1e3, rel_tol=1e-3)
    rch = _summary_value(stdout, "roll-centre height")[0]
    assert math.isclose(rch, curves["roll_centre_height"][i0] * 1e3, rel_tol=1e-3)
    for label in ("bump steer", "KPI", "caster", "scrub radius", "mechanical trail", "spring motion ratio",
                  "wheel rate", "anti-dive", "anti-squat"):
        assert label in stdout
    assert "roll camber" in runs["opposite-travel"][1] and "roll-centre y migration" in runs["opposite-travel"][1]
    steer_out = runs["steer"][1]
    assert "rack gain" in steer_out and "Ackermann at rack +50 mm" in steer_out


def test_derivatives_write_iso_and_sae_tables(runs, suspension):
    code, stdout, err, d = runs["derivatives"]
    assert code == 0, err
    assert sorted(p.name for p in d.iterdir()) == ["suspension_derivatives.csv", "suspension_derivatives.png",
                                                    "suspension_derivatives_sae_in.csv"]
    api = suspension_derivatives(suspension)
    iso = read_derivative_table(d / "suspension_derivatives.csv")
    sae_file = d / "suspension_derivatives_sae_in.csv"
    assert sae_file.read_text().startswith("# axes: SAE") and "dy/droll,in/rad" in sae_file.read_text()
    sae = read_derivative_table(sae_file)                           # back to SI, ISO axes
    assert iso.wheels == sae.wheels == ["FL", "FR", "RL", "RR"]
    for name, unit, vals in api.rows():
        q, m = name[1:].split("/d")
        for w, v in vals.items():
            for table in (iso, sae):                                  # the files hold 8 significant digits
                assert math.isclose(table.get(q, m, w), v, rel_tol=1e-7, abs_tol=1e-12), (name, w)
    # SAE: y and z flip, so dy/droll changes sign and Maalej's d camber/d roll stays about +1
    assert math.isclose(api.to_sae("in")["FL"][("y", "roll")], -api.get("y", "roll", "FL") / 0.0254, rel_tol=1e-12)
    assert "dcamber/droll" in stdout and "FL" in stdout.splitlines()[1]


def test_force_refuses_before_any_work_and_leaves_outputs(geometry_files, tmp_path):
    geom, d = geometry_files["two"], tmp_path / "out"
    argv = ("kinematics", geom, "--analysis", "steer", "--points", 5, "--out", d)
    code, _, err = run(*argv)
    assert code == 0, err
    before = {p.name: p.read_bytes() for p in d.iterdir()}
    code, _, err = run(*argv)
    one_line_error(code, err, "exists; use --force")
    assert str(d / "steer_front.csv") in err
    assert "[camber]" not in err                                     # refused before compiling anything
    assert {p.name: p.read_bytes() for p in d.iterdir()} == before
    # one clashing figure is enough to refuse; nothing else is (re)written
    for p in d.iterdir():
        if p.name != "steer_front_caster_kpi.png":
            p.unlink()
    code, _, err = run(*argv)
    one_line_error(code, err, "steer_front_caster_kpi.png: exists")
    assert [p.name for p in d.iterdir()] == ["steer_front_caster_kpi.png"]
    code, _, err = run(*argv, "--force")
    assert code == 0, err
    assert sorted(p.name for p in d.iterdir()) == sorted(before)


def test_installed_entry_point(geometry_files, tmp_path):
    exe = Path(sys.executable).parent / "camber"
    d = tmp_path / "deriv"
    argv = [str(exe), "kinematics", str(geometry_files["two"]), "--analysis", "derivatives", "--axle", "front",
            "--out", str(d)]
    res = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    iso = read_derivative_table(d / "suspension_derivatives.csv")
    assert iso.wheels == ["FL", "FR"] and (d / "suspension_derivatives_sae_in.csv").exists()
    res = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    one_line_error(res.returncode, res.stderr, "suspension_derivatives.csv: exists")


@pytest.mark.parametrize("args, needle", [
    (["missing.toml", "--analysis", "steer"], "missing.toml: no such geometry file"),
    (["{two}", "--analysis", "bump"], "unknown analysis 'bump'; valid: parallel-travel, opposite-travel, steer"),
    (["{two}", "--analysis", "parallel-travel", "--travel", "50", "-50"], "--travel 50 -50: the range must be increasing"),
    (["{two}", "--analysis", "parallel-travel", "--travel", "-50", "x"], "--travel -50 x: expected two numbers"),
    (["{two}", "--analysis", "parallel-travel", "--rack", "-5", "5"], "--rack applies to --analysis steer"),
    (["{two}", "--analysis", "steer", "--travel", "-5", "5"], "--travel applies to --analysis parallel-travel"),
    (["{two}", "--analysis", "parallel-travel", "--points", "2"], "--points 2: at least 3"),
    (["{two}", "--analysis", "parallel-travel", "--axle", "middle"], "unknown axle 'middle'; valid: front, rear"),
    (["{two}", "--analysis", "steer", "--axle", "rear"], "two.toml: the rear axle is not steered"),
    (["{unsteered}", "--analysis", "steer"], "unsteered.toml: no axle is steered; the steer analysis needs steered = true"),
    (["{no_cg}", "--analysis", "derivatives"], "no_cg.toml: [vehicle] cg is needed for the suspension derivatives"),
    (["{two}", "--analysis", "parallel-travel", "--axle", "front", "--travel", "-500", "500"],
     "cannot reach travel"),
    (["{two}", "--analysis", "steer", "--roll", "2"], "--roll applies to --analysis derivatives, not steer"),
    (["{two}", "--analysis", "derivatives", "--at", "10"], "--at applies to --analysis sensitivity"),
    (["{two}", "--analysis", "sensitivity", "--points", "5"], "--points applies to the sweeps"),
])
def test_bad_input_is_one_line(geometry_files, tmp_path, args, needle):
    d = tmp_path / "out"
    argv = [a.format(**{k: str(v) for k, v in geometry_files.items()}) for a in args]
    code, stdout, err = run("kinematics", *argv, "--out", d)
    one_line_error(code, err, needle)
    assert not d.exists() or not any(d.iterdir())                    # nothing written


def test_axle_missing_from_the_file(tmp_path):
    f = tmp_path / "front_only.toml"
    f.write_text(VEHICLE + CG + FRONT % "")
    code, _, err = run("kinematics", f, "--analysis", "opposite-travel", "--axle", "rear", "--out", tmp_path / "o")
    one_line_error(code, err, "front_only.toml: no [rear] axle in the file (it has: front)")


def test_plot_curves_api(suspension, tmp_path):
    curves = api_curves(suspension, "steer", "front")
    paths = plot_curves(curves, tmp_path, prefix="st", sweep_axis="y", geometry=suspension.geometry)
    assert [p.name for p in paths] == ["st_steer.png", "st_camber_toe.png", "st_caster_kpi.png", "st_scrub_trail.png"]
    with pytest.raises(CamberError, match="st_steer.png: exists"):
        plot_curves(curves, tmp_path, prefix="st")
    assert plot_curves(curves, tmp_path, prefix="st", force=True) == paths
    assert "rack gain" in summary_table(curves)
    table = suspension_derivatives(suspension)
    assert plot_derivative_table(table, tmp_path / "d.png").read_bytes()[:4] == b"\x89PNG"


def test_derivatives_at_an_operating_point(geometry_files, suspension, tmp_path):
    """--bounce [mm] --roll [deg] --pitch [deg] give the table at that body pose (SI in the file)."""
    code, stdout, err = run("kinematics", geometry_files["two"], "--analysis", "derivatives", "--out", tmp_path,
                            "--bounce", -20, "--roll", 2.5, "--pitch", -1)
    assert code == 0, err
    table = read_derivative_table(tmp_path / "suspension_derivatives.csv")
    api = suspension_derivatives(suspension, bounce=-0.02, roll=math.radians(2.5), pitch=math.radians(-1))
    design = suspension_derivatives(suspension)
    for name, unit, vals in api.rows():
        q, m = name[1:].split("/d")
        for w, v in vals.items():
            assert math.isclose(table.get(q, m, w), v, rel_tol=1e-7, abs_tol=1e-12), (name, w)
    # rolled, the table is no longer left/right symmetric
    assert not math.isclose(api.get("camber", "bounce", "FL"), -api.get("camber", "bounce", "FR"), rel_tol=1e-3)
    assert math.isclose(design.get("camber", "bounce", "FL"), -design.get("camber", "bounce", "FR"), rel_tol=1e-9)


def test_sensitivity_writes_a_table_per_axle(geometry_files, suspension, tmp_path):
    code, stdout, err = run("kinematics", geometry_files["two"], "--analysis", "sensitivity", "--out", tmp_path,
                            "--at", 30)
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["sensitivity_front.csv", "sensitivity_rear.csv"]
    from camber.kinematics import hardpoint_sensitivity
    api = hardpoint_sensitivity(suspension, "front", travel=0.03)
    lines = (tmp_path / "sensitivity_front.csv").read_text().splitlines()
    header = lines[1].split(",")
    assert header[0] == "coordinate" and "bump_steer [deg/m per mm]" in header
    col = header.index("bump_steer [deg/m per mm]")
    rows = {l.split(",")[0]: float(l.split(",")[col]) for l in lines[2:]}
    assert set(rows) == set(api.coordinates)
    i = api.coordinates.index("tie_rod_outer_z")
    assert math.isclose(rows["tie_rod_outer_z"], api.values["bump_steer"][i] * 180 / math.pi * 1e-3, rel_tol=1e-7)
    assert "bump_steer" in stdout and "tie_rod" in stdout
