"""`camber tire eval` and `camber tire plot`, and the CSV table reader they use."""

import csv

import numpy as np
import pytest

from camber.cli import main
from camber.io.table import read_table, split_unit
from camber.symbolic.errors import CamberError
from camber.tyres import tyre


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("header, expected", [
    ("alpha_deg", ("alpha", "deg")), ("Fz_lbf", ("Fz", "lbf")), ("p_psi", ("p", "psi")),
    ("vx_kmh", ("vx", "km/h")), ("v_mph", ("v", "mph")), ("Fz", ("Fz", None)), ("z_road", ("z_road", None)),
])
def test_unit_suffixes(header, expected):
    assert split_unit(header) == expected


def test_table_converts_units_and_reports_bad_rows(tmp_path):
    f = tmp_path / "grid.csv"
    f.write_text("Fz_lbf,alpha_deg,vx_kmh,p_psi\n1000,90,36,30\n1,2,,4\n500,x,1,1\n1000,-45,72,15\n")
    t = read_table(f, required=("Fz", "alpha"))
    assert np.allclose(t["Fz"], [4448.2216152605, 4448.2216152605])
    assert np.allclose(t["alpha"], [np.pi / 2, -np.pi / 4])
    assert np.allclose(t["vx"], [10.0, 20.0]) and np.allclose(t["p"], [206842.7187, 103421.3594])
    assert t.dropped == [3, 4] and list(t.lines) == [2, 5]
    assert "left out 2 row(s)" in t.report() and "lines 3, 4" in t.report()


@pytest.mark.parametrize("text, needle", [
    ("alpha,kappa\n1,2\n", "missing column 'Fz'; found: alpha, kappa"),
    ("Fz,alpha,alpha_deg,kappa\n1,2,3,4\n", "column 'alpha' given twice"),
    ("Fz,kappa,alpha\nx,y,z\n", "no usable rows"),
    ("", "no header row"),
])
def test_table_errors(tmp_path, text, needle):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(CamberError, match=needle) as e:
        read_table(f, required=("Fz", "kappa", "alpha"))
    assert "bad.csv" in str(e.value)


def test_tire_eval_matches_the_python_api(capsys, tmp_path):
    grid = tmp_path / "grid.csv"
    grid.write_text("Fz,kappa,alpha_deg,gamma_deg,vx\n4000,0,2,0,20\n4000,0.05,2,1,20\n6000,-0.1,-4,0,15\n")
    out = tmp_path / "out.csv"
    code, stdout, err = run(capsys, "tire", "eval", "mf61_example.tir", "--input", str(grid), "--output", str(out))
    assert code == 0, err
    with open(out) as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["Fz", "kappa", "alpha", "gamma", "vx", "Fx", "Fy", "Mx", "My", "Mz"]
    data = np.array(rows[1:], float)
    ref = tyre("mf61_example.tir").forces(data[:, 0], data[:, 1], data[:, 2], data[:, 3], data[:, 4])
    for i, k in enumerate(("Fx", "Fy", "Mx", "My", "Mz")):
        assert np.allclose(data[:, 5 + i], ref[k], rtol=1e-14, atol=1e-9)
    assert np.isclose(data[0, 2], np.radians(2))           # alpha_deg converted, written in SI
    assert data[0, 6] < 0 < data[2, 6]                     # ISO-W: positive alpha, negative Fy
    code, _, err = run(capsys, "tire", "eval", "mf61_example.tir", "--input", str(grid), "--output", str(out))
    assert code == 2 and "exists" in err


def test_tire_eval_errors_are_one_line(capsys, tmp_path):
    grid = tmp_path / "grid.csv"
    grid.write_text("Fz,alpha\n1,2\n")
    for argv, needle in [
        (["tire", "eval", "mf61_example.tir", "--input", str(grid), "--output", str(tmp_path / "o.csv")],
         "missing column 'kappa'"),
        (["tire", "eval", "missing.tir", "--input", str(grid), "--output", str(tmp_path / "o.csv")],
         "missing.tir: tyre file not found"),
        (["tire", "plot", "no_such_model", "--out", str(tmp_path / "p")], "unknown tyre model 'no_such_model'"),
    ]:
        code, _, err = run(capsys, *argv)
        assert code == 2 and needle in err and "Traceback" not in err
        assert len(err.strip().splitlines()) == 1


def test_tire_plot_writes_four_pngs(capsys, tmp_path):
    out = tmp_path / "plots"
    code, stdout, err = run(capsys, "tire", "plot", "mf52_example.tir", "--out", str(out))
    assert code == 0, err
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == ["tyre_combined.png", "tyre_fx_kappa.png", "tyre_fy_alpha.png", "tyre_mz_alpha.png"]
    assert all((out / p).read_bytes()[:4] == b"\x89PNG" for p in pngs)
    code, _, err = run(capsys, "tire", "plot", "mf52_example.tir", "--out", str(out))
    assert code == 2 and "exists; use --force" in err
