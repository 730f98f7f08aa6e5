"""`camber sweep STUDY.toml --out DIR`: the command line runs the study file, writes the summary table
before the plots, resumes from its chunks, refuses to overwrite, and gives one-line errors."""

from __future__ import annotations

import contextlib
import csv
import io

import numpy as np

import camber
from camber.cli import main

STUDY = """
[model]
name = "quarter_car"

[maneuver]
name = "bump"
options = { speed = 10.0, duration = 0.8 }

[parameters]
k_s = [18000.0, 30000.0]
c_s = [2000.0, 3500.0]

[sampling]
mode = "grid"

[metrics]
names = ["weighted_rms_z", "dynamic_load_coefficient_FL"]

[run]
backend = "local"
chunk_size = 2
"""


def run(*argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main([str(a) for a in argv])
    return code, out.getvalue(), err.getvalue()


def test_sweep_cli_runs_the_study_and_equals_the_manoeuvre_case_by_case(tmp_path):
    study = tmp_path / "ride.toml"
    study.write_text(STUDY)
    out = tmp_path / "ride"
    code, stdout, err = run("sweep", study, "--out", out)
    assert code == 0, err
    assert "4 cases, 0 failed" in stdout
    for name in ("summary.csv", "tornado.png", "scatter_matrix.png", "study.json"):
        assert (out / name).is_file(), name
    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert len(rows) == 4
    cm, _ = camber.compiled("quarter_car")
    for row in rows:
        params = {"k_s": float(row["k_s"]), "c_s": float(row["c_s"])}
        own = camber.maneuver("bump", speed=10.0, duration=0.8).run(cm, params=params)
        for metric in ("weighted_rms_z", "dynamic_load_coefficient_FL"):
            np.testing.assert_allclose(float(row[metric]), own.metrics[metric], rtol=1e-10)
    # a finished study is not silently replaced; --force reruns it
    code, _, err = run("sweep", study, "--out", out)
    assert code == 2 and err.count("\n") == 1 and "--force" in err, err
    assert run("sweep", study, "--out", out, "--force", "--quiet")[0] == 0


def test_sweep_cli_bad_study_files_are_one_line_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(STUDY.replace("[sampling]", "[samplng]"))
    code, _, err = run("sweep", bad, "--out", tmp_path / "o")
    assert code == 2 and "bad.toml" in err and "samplng" in err and err.count("\n") == 1, err
    code, _, err = run("sweep", tmp_path / "missing.toml", "--out", tmp_path / "o2")
    assert code == 2 and "missing.toml" in err and err.count("\n") == 1, err
    code, _, err = run("sweep", bad, "--out", tmp_path / "o3", "--workers", "0")
    assert code == 2 and "--workers" in err, err
