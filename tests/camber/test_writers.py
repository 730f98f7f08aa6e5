"""One writer: every CSV and text file camber writes is UTF-8 with LF line endings, written to a
temporary file that is fsync'ed before it is renamed over the target."""

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from camber.codegen import files as files_mod
from camber.codegen.files import atomic_write, write_csv
from camber.io.table import read_table, write_table
from camber.io.tyre_data import read_tyre_data, write_tyre_data
from camber.ocp.fitting.data import TyreData
from camber.symbolic.errors import CamberError

ROOT = Path(__file__).resolve().parents[2]


def test_write_table_is_lf_utf8_and_reads_back_exactly(tmp_path):
    rng = np.random.default_rng(3)
    cols = {"Fz": rng.uniform(1e3, 8e3, 50), "alpha": rng.normal(0, 0.1, 50), "x_é": rng.normal(size=50)}
    f = tmp_path / "t.csv"
    write_table(f, cols)
    data = f.read_bytes()
    assert b"\r" not in data and data.count(b"\n") == 51 and data.startswith("Fz,alpha,x_é\n".encode("utf-8"))
    back = read_table(f)
    for k, v in cols.items():
        np.testing.assert_array_equal(back[k], v)            # repr: shortest text that reads back exactly


def test_simulation_csv_has_lf_line_endings(tmp_path):
    from camber.codegen.simulate import SimulationResult

    res = SimulationResult.__new__(SimulationResult)
    res.t = np.linspace(0, 1, 5)
    res.data = {"z_s": np.linspace(0, 0.1, 5)}
    res.model = "quarter_car"
    f = tmp_path / "sim.csv"
    res.to_csv(f)
    data = f.read_bytes()
    assert b"\r\n" not in data and data.splitlines()[0] == b"t,z_s"      # the csv module's CRLF is gone
    np.testing.assert_array_equal(read_table(f)["z_s"], res.data["z_s"])


def test_tyre_data_writer_comments_are_utf8(tmp_path):
    d = TyreData({"Fz": np.array([4000.0]), "kappa": np.array([0.0]), "alpha": np.array([0.01])},
                 {"Fy": np.array([-512.25])}, None, "rig Größe 3 (α sweep)", ["80 °C tread"])
    f = tmp_path / "d.csv"
    write_tyre_data(f, d)
    text = f.read_bytes().decode("utf-8")                     # raises if not UTF-8
    assert "# source: rig Größe 3 (α sweep)\n" in text and "# note: 80 °C tread\n" in text and "\r" not in text
    assert read_tyre_data(f).outputs["Fy"][0] == -512.25


def test_text_files_are_utf8_whatever_the_locale(tmp_path):
    # an ASCII locale (no UTF-8 coercion): the old writer raised UnicodeEncodeError or wrote the locale's bytes
    target = tmp_path / "out.txt"
    code = ("import sys; from camber.codegen.files import atomic_write\n"
            "with atomic_write(sys.argv[1]) as fh:\n    fh.write('camber 5\\u00b0 \\u03b1\\n')\n")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("LC_", "LANG", "PYTHONUTF8"))}
    env.update(LC_ALL="C", PYTHONCOERCECLOCALE="0", PYTHONUTF8="0")
    proc = subprocess.run([sys.executable, "-c", code, str(target)], env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert target.read_bytes() == "camber 5° α\n".encode("utf-8")


def test_atomic_write_fsyncs_before_the_rename(tmp_path, monkeypatch):
    events = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(files_mod.os, "fsync", lambda fd: (events.append("fsync"), real_fsync(fd))[1])
    monkeypatch.setattr(files_mod.os, "replace", lambda a, b: (events.append("replace"), real_replace(a, b))[1])
    f = tmp_path / "x.csv"
    write_csv(f, ["a"], [[1.0]])
    assert events[:2] == ["fsync", "replace"] and f.read_text(encoding="utf-8") == "a\n1.0\n"


def test_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    f = tmp_path / "keep.csv"
    f.write_text("old\n", encoding="utf-8")
    with pytest.raises(ZeroDivisionError):
        with atomic_write(f, force=True) as fh:
            fh.write("new")
            1 / 0
    assert f.read_text(encoding="utf-8") == "old\n" and [p.name for p in tmp_path.iterdir()] == ["keep.csv"]
    with pytest.raises(CamberError, match="keep.csv: exists; use --force"):
        write_csv(f, ["a"], [])


def test_numpy_scalars_are_written_as_numbers(tmp_path):
    f = tmp_path / "n.csv"
    write_csv(f, ["a", "b"], [(np.float64(0.1), np.int64(3))])
    assert f.read_text(encoding="utf-8") == "a,b\n0.1,3\n"            # not 'np.float64(0.1)'


def test_every_csv_in_the_package_goes_through_the_one_writer():
    offenders = []
    for folder in ("camber", "codegen", "ocp", "symbolic"):
        for path in (ROOT / folder).rglob("*.py"):
            if path == ROOT / "codegen" / "files.py":
                continue
            for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
                if re.search(r"csv\.writer\(|\.write_text\([^)]*\)(?!.*encoding)", line) and "encoding=" not in line:
                    offenders.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not offenders, "write CSV/text through camber.codegen.files (write_csv / atomic_write):\n" + "\n".join(offenders)
