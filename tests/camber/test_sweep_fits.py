"""Tyre fits over many files as a study (camber.studies.fits): the study's metrics and fitted .tir
files equal camber.fit file by file, the RMSE equals an independent evaluation of the written .tir,
a corrupt or non-converging file is a failed case naming the file, threads and a 2-worker Dask
LocalCluster equal the local loop, resume skips finished chunks, and a study file with a glob runs
from another working directory."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

import camber
from camber.io.tyre_data import read_tyre_data, synthetic_data, write_tyre_data
from camber.studies import run_study, sweep
from camber.studies.fits import Fits
from camber.symbolic.errors import CamberError

SEEDS = (0, 1, 2)
FIT = dict(model="mf61", mode="fy0", start="mf61_example.tir")


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """Three synthetic Fy0 files (300 points each, noise seeds 0, 1, 2; truth mf61_example) and the
    reference: camber.fit on each, its .tir written by camber.fit(..., out=...)."""
    root = tmp_path_factory.mktemp("fits")
    (root / "data").mkdir()
    files, refs, tirs = [], [], []
    for s in SEEDS:
        d = synthetic_data("mf61_example.tir", loads=(0.5, 1.0, 1.5), cambers_deg=(0.0, 3.0),
                           alpha_deg=tuple(np.linspace(-12.0, 12.0, 50)), noise=0.01, seed=s, mode="fy0")
        f = write_tyre_data(root / "data" / f"run{s}.csv", d)
        tir = root / f"ref_run{s}.tir"
        refs.append(camber.fit(str(f), out=str(tir), verbose=False, **FIT))
        files.append(f)
        tirs.append(tir)
    return {"root": root, "files": files, "refs": refs, "tirs": tirs}


@pytest.fixture(scope="module")
def local(data, tmp_path_factory):
    out = tmp_path_factory.mktemp("local_out")
    job = Fits([str(f) for f in data["files"]], coefficients=["PDY1", "PKY1"], **FIT)
    return sweep(None, job, out=out), out


def _rel(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b)) / np.abs(np.asarray(b))))


def test_metrics_equal_camber_fit_file_by_file(data, local):
    res, _ = local
    assert len(res) == 3 and not res.errors and res.cases.names == []
    assert [Path(f) for f in res.text["file"]] == [Path(f).resolve() for f in data["files"]]
    ref = data["refs"]
    assert _rel(res.metrics["fy0.Fy.rmse"], [r.stage("fy0").rmse for r in ref]) < 1e-10
    assert _rel(res.metrics["fy0.Fy.nrmse"], [r.stage("fy0").nrmse for r in ref]) < 1e-10
    assert np.array_equal(res.metrics["fy0.iterations"], [r.stage("fy0").iterations for r in ref])
    assert np.array_equal(res.metrics["fy0.points"], [300.0] * 3)
    assert np.all(res.metrics["fy0.success"] == 1.0)
    for c in ("PDY1", "PKY1"):
        assert _rel(res.metrics[c], [r.values[c] for r in ref]) < 1e-10
    # different noise, different fits: the cases are not one file repeated
    assert len(set(np.round(res.metrics["PKY1"], 9))) == 3
    assert list(res.text["fy0.status"]) == [r.stage("fy0").status for r in ref]
    assert res.units["fy0.Fy.rmse"] == "N" and res.units["fy0.seconds"] == "s"
    assert np.all(res.metrics["seconds"] > 0) and np.all(res.metrics["seconds"] >= res.metrics["fy0.seconds"])


def test_written_tir_equal_camber_fit_out_and_reproduce_the_rmse(data, local):
    res, out = local
    assert sorted(p.name for p in (out / "fits").iterdir()) == ["run0.tir", "run1.tir", "run2.tir"]
    for f, tir in zip(data["files"], data["tirs"]):
        assert (out / "fits" / f"{Path(f).stem}.tir").read_bytes() == tir.read_bytes()
    # independent path: the written .tir compiled by camber.tyre, evaluated on the file's points
    d = read_tyre_data(data["files"][1])
    ty = camber.tyre(out / "fits" / "run1.tir", combined=False)
    fy = ty.forces(*(d.inputs[k] for k in ("Fz", "kappa", "alpha", "gamma", "vx", "p")))["Fy"]
    rmse = np.sqrt(np.mean((fy - d.outputs["Fy"]) ** 2))
    assert abs(rmse - res.metrics["fy0.Fy.rmse"][1]) < 1e-9 * rmse
    assert abs(rmse / np.ptp(d.outputs["Fy"]) - res.metrics["fy0.Fy.nrmse"][1]) < 1e-12
    # noise 1 % of the peak: the fit's error sits near the noise level (truth fits the data to it)
    assert 0.5 * 0.01 * np.max(np.abs(d.outputs["Fy"])) < rmse < 1.5 * 0.01 * np.max(np.abs(d.outputs["Fy"]))


def test_corrupt_missing_and_unconverged_files_fail_alone(data, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("Fz,alpha,bogus\n4000,0.1,3\n")
    gone = tmp_path / "gone.csv"
    files = [data["files"][0], bad, gone, data["files"][2]]
    res = sweep(None, Fits([str(f) for f in files], **FIT), out=tmp_path / "out")
    assert sorted(res.errors) == [1, 2]
    assert "bad.csv" in res.errors[1] and "kappa" in res.errors[1] and "\n" not in res.errors[1]
    assert "gone.csv" in res.errors[2]
    assert np.isnan(res.metrics["fy0.Fy.rmse"][[1, 2]]).all()
    ok = [data["refs"][0].stage("fy0").rmse, data["refs"][2].stage("fy0").rmse]
    assert _rel(res.metrics["fy0.Fy.rmse"][[0, 3]], ok) < 1e-10
    assert sorted(p.name for p in (tmp_path / "out" / "fits").iterdir()) == ["run0.tir", "run2.tir"]
    assert [f["file"] for f in res.failed()] == [str(bad), str(gone)]
    # one iteration from the truth does not meet the tolerances: with require_convergence a failed
    # case, no .tir written
    one = sweep(None, Fits([str(data["files"][0])], max_iter=1, require_convergence=True, **FIT), out=tmp_path / "one")
    assert "run0.csv" in one.errors[0] and "did not converge" in one.errors[0]
    assert not any((tmp_path / "one" / "fits").iterdir())
    # ... by default it is kept: written as camber.fit writes it, flagged by success = 0
    kept = sweep(None, Fits([str(data["files"][0])], max_iter=1, **FIT), out=tmp_path / "kept")
    ref = camber.fit(str(data["files"][0]), max_iter=1, verbose=False, out=str(tmp_path / "ref1.tir"), **FIT)
    assert not kept.errors and kept.metrics["fy0.success"][0] == 0.0 and kept.metrics["fy0.iterations"][0] == 1
    assert kept.text["fy0.status"][0] == ref.stage("fy0").status
    assert abs(kept.metrics["fy0.Fy.rmse"][0] - ref.stage("fy0").rmse) < 1e-10 * ref.stage("fy0").rmse
    assert (tmp_path / "kept" / "fits" / "run0.tir").read_bytes() == (tmp_path / "ref1.tir").read_bytes()


def test_threads_equal_the_loop(data, local):
    res = sweep(None, Fits([str(f) for f in data["files"]], coefficients=["PDY1", "PKY1"], **FIT), threads=3)
    for k in ("fy0.Fy.rmse", "fy0.iterations", "PDY1", "PKY1"):
        assert np.array_equal(res.metrics[k], local[0].metrics[k])


def test_resume_skips_finished_chunks(data, tmp_path):
    job = Fits([str(f) for f in data["files"]], **FIT)
    first = sweep(None, job, out=tmp_path, chunk_size=1)
    assert first.stats["chunks"] == 3 and first.stats["chunks_run"] == 3
    (tmp_path / "chunks" / "chunk_00001.json").unlink()
    (tmp_path / "fits" / "run1.tir").unlink()
    again = sweep(None, job, out=tmp_path, chunk_size=1)
    assert again.stats["chunks_run"] == 1 and again.stats["chunks_skipped"] == 2
    assert np.array_equal(again.metrics["fy0.Fy.rmse"], first.metrics["fy0.Fy.rmse"])
    assert list(again.text["file"]) == list(first.text["file"])          # read back from the chunk files
    assert (tmp_path / "fits" / "run1.tir").read_bytes() == data["tirs"][1].read_bytes()
    # another fit (a different mode) into the same directory is another study
    with pytest.raises(CamberError, match="different study"):
        sweep(None, Fits([str(f) for f in data["files"]], model="mf61", mode="fy0", start="mf61_example.tir",
                         max_iter=50), out=tmp_path, chunk_size=1)


def test_dask_equals_local(data, local):
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                       worker_dashboard_address=None, silence_logs=40)
    try:
        with distributed.Client(cluster) as client:
            res = sweep(None, Fits([str(f) for f in data["files"]], coefficients=["PDY1", "PKY1"], **FIT),
                        backend="dask", scheduler=client, chunk_size=1)
    finally:
        cluster.close()
    assert res.stats["chunks_run"] == 3 and res.stats["workers"] == 2 and not res.errors
    for k in ("fy0.Fy.rmse", "fy0.Fy.nrmse", "fy0.iterations", "PDY1", "PKY1"):
        np.testing.assert_allclose(res.metrics[k], local[0].metrics[k], rtol=1e-12, atol=0)
    assert list(res.text["file"]) == list(local[0].text["file"])


def test_study_file_with_a_glob(data, tmp_path, monkeypatch):
    study = tmp_path / "study"
    shutil.copytree(data["root"] / "data", study / "rig")
    (study / "fit.toml").write_text('[fit]\nfiles = ["rig/run*.csv"]\nmodel = "mf61"\nmode = "fy0"\n'
                                    'start = "mf61_example.tir"\ncoefficients = ["PDY1"]\n\n[run]\nbackend = "local"\n')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)                  # the glob is relative to the study file, not the cwd
    res = run_study(study / "fit.toml", tmp_path / "out", quiet=True)
    assert [Path(f).name for f in res.text["file"]] == ["run0.csv", "run1.csv", "run2.csv"]
    assert _rel(res.metrics["fy0.Fy.rmse"], [r.stage("fy0").rmse for r in data["refs"]]) < 1e-10
    summary = (tmp_path / "out" / "summary.csv").read_text().splitlines()
    assert summary[0].startswith("case,file,fy0.Fy.rmse") and len(summary) == 4
    assert abs(float(summary[2].split(",")[2]) - data["refs"][1].stage("fy0").rmse) < 1e-9
    assert (tmp_path / "out" / "fits" / "run2.tir").read_bytes() == data["tirs"][2].read_bytes()
    assert not (tmp_path / "out" / "tornado.png").exists()          # no parameters, no sensitivity plots


@pytest.mark.parametrize("toml, match", [
    ('[fit]\nfiles = ["nothing/*.csv"]\n', r"fit.toml: \[fit\] files: fits: pattern 'nothing/\*.csv' matches no file"),
    ('[fit]\nfiles = ["a.csv"]\n[parameters]\nk = [1.0]\n', r"a \[fit\] study .* takes no \[parameters\]"),
    ('[fit]\nfile = ["a.csv"]\n', r"fit.toml: \[fit\]: unknown key 'file'"),
    ('[fit]\nfiles = ["a.csv"]\nmodel = "mf99"\n', r"fit.toml: \[fit\] unknown fit model 'mf99'"),
    ('[fit]\nmodel = "mf61"\n', r"\[fit\] files: missing"),
])
def test_study_file_errors_are_one_line(tmp_path, toml, match):
    (tmp_path / "fit.toml").write_text(toml)
    with pytest.raises(CamberError, match=match) as info:
        run_study(tmp_path / "fit.toml", tmp_path / "out", quiet=True)
    assert "\n" not in str(info.value)


def test_python_errors(data, tmp_path):
    with pytest.raises(CamberError, match="one case per data file; give no parameters"):
        sweep(None, Fits([str(data["files"][0])], **FIT), {"k": [1.0]})
    with pytest.raises(CamberError, match="unknown fit solver 'newton'"):
        sweep(None, Fits([str(data["files"][0])], solver="newton", **{k: v for k, v in FIT.items()}))
    twin = tmp_path / "run0.csv"
    shutil.copy(data["files"][0], twin)
    with pytest.raises(CamberError, match=r"would both be fitted to fits/run0.tir"):
        sweep(None, Fits([str(data["files"][0]), str(twin)], **FIT))
