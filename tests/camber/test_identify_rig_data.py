"""``camber identify suspension-inertial`` with rig data files (``--data``, repeatable).

The virtual rig run writes the data it used (``rig_data.csv``, ``validation_<k>.csv``); those files
fed back through ``--data`` are identified without a truth, and the truth the virtual rig used is
checked here from outside: estimates within 3 sigma, the noise level recovered, the same base count.
"""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import camber
from camber.cli import main

SAMPLES = 240
NOISE = 0.01


def run(capsys, *argv):
    """(exit code, stdout, the error lines of stderr: progress lines start with '[camber]')."""
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, "\n".join(line for line in err.splitlines() if not line.startswith("[camber]")) + "\n"


@pytest.fixture(scope="module")
def virtual_dir(tmp_path_factory):
    """The virtual rig through the command line; its output folder (metrics, estimates, data files)."""
    out = tmp_path_factory.mktemp("virtual") / "v"
    code = main(["identify", "suspension-inertial", "--problem-option", f"samples={SAMPLES}", "--problem-option",
                 f"noise={NOISE}", "--out", str(out)])
    assert code == 0
    return out


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def test_virtual_run_writes_its_data_in_the_documented_layout(virtual_dir):
    for name in ("rig_data.csv", "validation_1.csv", "validation_2.csv", "estimates.csv", "report.txt",
                 "metrics.json"):
        assert (virtual_dir / name).is_file(), name
    text = (virtual_dir / "rig_data.csv").read_text()
    assert "fundamental frequency" in text and "virtual rig" in text
    rows = _rows(virtual_dir / "rig_data.csv")
    assert len(rows) == SAMPLES
    assert list(rows[0]) == ["t", "z_FL", "z_FR", "beta2_FL", "beta2_FR", "Fz_FL", "Fz_FR", "T_FL", "T_FR"]
    assert len(_rows(virtual_dir / "validation_1.csv")) == SAMPLES // 2
    metrics = json.loads((virtual_dir / "metrics.json").read_text())
    assert "paper_conclusion_holds" in json.dumps(metrics)


def test_cli_identifies_from_the_files(capsys, virtual_dir, tmp_path):
    out = tmp_path / "m"
    code, stdout, err = run(capsys, "identify", "suspension-inertial", "--data", str(virtual_dir / "rig_data.csv"),
                            "--data", str(virtual_dir / "validation_1.csv"), "--out", str(out))
    assert code == 0, err
    metrics = json.loads((out / "metrics.json").read_text())
    flat = json.dumps(metrics)
    vmetrics = json.dumps(json.loads((virtual_dir / "metrics.json").read_text()))
    # the noise level the virtual rig used, estimated from the fit residual (no truth in the run)
    assert '"noise_estimated"' in flat and "paper_conclusion_holds" not in flat
    est = _rows(out / "estimates.csv")
    assert set(est[0]) == {"method", "base_parameter", "value", "std"}
    assert {r["method"] for r in est} == {"svd", "elimination+svd"}
    n_svd = sum(r["method"] == "svd" for r in est)
    n_virtual = sum(r["method"] == "svd" for r in _rows(virtual_dir / "estimates.csv"))
    assert n_svd == n_virtual
    report = (out / "report.txt").read_text()
    assert "measured data (no truth)" in report and "validation_1.csv" in report
    assert "identification_error" not in flat and vmetrics != flat
    # refuses to overwrite
    code, _, err = run(capsys, "identify", "suspension-inertial", "--data", str(virtual_dir / "rig_data.csv"),
                       "--out", str(out))
    assert code != 0 and err.count("\n") == 1


def test_python_front_door_recovers_the_truth(virtual_dir):
    """camber.identify on the files: the truth the virtual rig used, within 3 sigma; the noise level."""
    from camber.identification.suspension import _rig

    res = camber.identify("suspension-inertial", [virtual_dir / "rig_data.csv", virtual_dir / "validation_2.csv"])
    ident = res.identification
    assert not ident.has_truth
    assert res["noise_estimated"] == pytest.approx(NOISE, rel=0.15)
    assert res["validation_sets"] == 1
    m1 = ident.method("svd", noisy=True)
    ref = m1.base.values(_rig().phi_true)
    z = np.abs(m1.estimate.values - ref) / m1.estimate.std
    assert np.mean(z <= 3.0) >= 0.95
    # the reduced model predicts the validation files at the noise level
    m2 = ident.method("elimination+svd", noisy=True)
    assert all(c.rms == pytest.approx(NOISE, rel=0.35) for c in m2.validation)
    assert any("Fourier fit" in n for n in res.notes)


def test_bad_data_files_one_line_errors(capsys, virtual_dir, tmp_path):
    lines = (virtual_dir / "rig_data.csv").read_text().splitlines()
    h = next(i for i, ln in enumerate(lines) if not ln.startswith("#"))

    def write(name, lines_):
        p = tmp_path / name
        p.write_text("\n".join(lines_) + "\n")
        return p

    missing = list(lines)
    missing[h] = missing[h].replace(",T_FR", ",T_XX")
    p = write("missing.csv", missing)
    code, _, err = run(capsys, "identify", "suspension-inertial", "--data", str(p), "--out", str(tmp_path / "o1"))
    assert code == 2 and err.count("\n") == 1
    assert str(p) in err and "'T_FR'" in err and "virtual rig" in err

    nan = list(lines)
    cells = nan[h + 4].split(",")
    cells[5] = "nan"
    nan[h + 4] = ",".join(cells)
    p = write("nan.csv", nan)
    code, _, err = run(capsys, "identify", "suspension-inertial", "--data", str(p), "--out", str(tmp_path / "o2"))
    assert code == 2 and err.count("\n") == 1
    assert f"line {h + 5}" in err and "'Fz_FL'" in err

    unit = list(lines)
    unit[h] = unit[h].replace(",z_FL,", ",z_FL_furlong,")
    p = write("unit.csv", unit)
    code, _, err = run(capsys, "identify", "suspension-inertial", "--data", str(p), "--out", str(tmp_path / "o3"))
    assert code == 2 and err.count("\n") == 1 and "unknown unit suffix 'furlong'" in err

    code, _, err = run(capsys, "identify", "suspension-inertial", "--data", str(virtual_dir / "rig_data.csv"),
                       "--problem-option", "sigma=1,2", "--out", str(tmp_path / "o4"))
    assert code == 2 and "option 'sigma'" in err and err.count("\n") == 1
