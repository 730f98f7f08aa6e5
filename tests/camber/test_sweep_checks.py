"""camber.sweep and study files refuse bad options before any case runs (one-line errors naming the
table and key), keep the units of resumed time histories, and size Dask chunks from the connected
cluster (a resumed study keeps its chunking whatever the workers)."""

from __future__ import annotations

import json

import distributed
import numpy as np
import pytest

import camber
from camber.studies import Kinematics, Simulation, load_study, run_study, sweep
from camber.studies.sweep import MIN_CHUNK, default_chunk_size
from camber.symbolic.errors import CamberError


@pytest.fixture(scope="module")
def cm():
    return camber.compiled("quarter_car")[0]


@pytest.fixture(scope="module")
def client():
    """A one-worker LocalCluster (the old default assumed two workers when none were given)."""
    c = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                                 worker_dashboard_address=None, silence_logs=40)
    cl = distributed.Client(c)
    yield cl
    cl.close()
    c.close()


SIM = Simulation(duration=0.2, dt=1e-3, inputs="bump", speed=10.0)

STUDY = """[model]
name = "quarter_car"

[simulation]
duration = 0.2
inputs = "bump"

[parameters]
k_s = [20000.0, 30000.0]

[sampling]
mode = "grid"

[metrics]
names = ["rms:body_acceleration"]

[run]
backend = "local"
"""


def _study(tmp_path, replace: dict | None = None, name: str = "s6.toml"):
    text = STUDY
    for old, new in (replace or {}).items():
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / name
    path.write_text(text)
    return path


def _one_line(exc) -> str:
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


# ------------------------------------------------------------------------------------------------
# 5: wrong value types, in a study file and in the Python API
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("old, new, text", [
    ('backend = "local"', 'backend = "local"\nchunk_size = "ten"',
     "[run] chunk_size: expected a positive integer, got 'ten'"),
    ('backend = "local"', 'backend = "local"\nchunk_size = 0', "[run] chunk_size: expected a positive integer, got 0"),
    ('backend = "local"', 'backend = "local"\nretries = "two"',
     "[run] retries: expected a non-negative integer, got 'two'"),
    ('backend = "local"', 'backend = "local"\nnative = "false"', "[run] native: expected true or false, got 'false'"),
    ('backend = "local"', 'backend = "local"\nhistories = "no"', "[run] histories: expected true or false, got 'no'"),
    ('backend = "local"', 'backend = "local"\nworkers = 2.5', "[run] workers: expected a positive integer, got 2.5"),
    ('mode = "grid"', 'mode = "grid"\nseed = "abc"', "[sampling] seed: expected an integer, got 'abc'"),
    ('duration = 0.2', 'duration = "long"', "[simulation] duration: expected a number, got 'long'"),
])
def test_study_values_of_the_wrong_type_are_one_line_errors(tmp_path, old, new, text):
    path = _study(tmp_path, {old: new})
    with pytest.raises(CamberError) as e:
        load_study(path)
    assert _one_line(e) == f"{path}: {text}"


def test_maneuver_options_must_be_a_table(tmp_path):
    path = tmp_path / "m.toml"
    path.write_text('[model]\nname = "quarter_car"\n[maneuver]\nname = "bump"\noptions = 5\n'
                    '[parameters]\nk_s = [20000.0]\n')
    with pytest.raises(CamberError) as e:
        load_study(path)
    assert _one_line(e) == f"{path}: [maneuver] options: expected a table, got 5"


@pytest.mark.parametrize("kw, text", [
    (dict(chunk_size="ten"), "sweep: chunk_size: expected a positive integer, got 'ten'"),
    (dict(retries="two"), "sweep: retries: expected a non-negative integer, got 'two'"),
    (dict(native="false"), "sweep: native: expected true or false, got 'false'"),
    (dict(histories="no"), "sweep: histories: expected true or false, got 'no'"),
    (dict(seed="abc", mode="monte-carlo", n=3), "sweep: seed: expected an integer, got 'abc'"),
    (dict(workers=0, backend="dask"), "sweep: workers: expected a positive integer, got 0"),
    (dict(metrics="rms:z_s"), "sweep: metrics: expected a list of metric names, got 'rms:z_s'"),
])
def test_sweep_refuses_values_of_the_wrong_type(cm, kw, text):
    with pytest.raises(CamberError) as e:
        sweep(cm, SIM, {"k_s": {"uniform": [2e4, 3e4]}} if "n" in kw else {"k_s": [2e4, 3e4]}, **kw)
    assert _one_line(e) == text


def test_maneuver_options_of_the_python_api(cm):
    with pytest.raises(CamberError) as e:
        sweep(cm, "bump", {"k_s": [2e4]}, options=5)
    assert _one_line(e) == "sweep: options: expected a table, got 5"


# ------------------------------------------------------------------------------------------------
# 6: each error blamed on its own table and key
# ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("old, new, text", [
    ('"rms:body_acceleration"', '"rms:nope"',
     "[metrics] names: unknown signal of metric 'rms:nope' 'nope'; valid: z_s"),
    ('"rms:body_acceleration"', '"median:z_s"', "[metrics] names: unknown statistic of metric 'median:z_s'"),
    ('k_s = [', 'k_x = [', "[parameters] k_x: model 'quarter_car': unknown parameter to sweep 'k_x'"),
    ('backend = "local"', 'backend = "slurm"', "[run] backend: unknown sweep backend 'slurm'; valid: local, dask"),
    ('mode = "grid"', 'mode = "monte-carlo"', "[sampling] n: sampling 'monte-carlo': give the number of cases"),
])
def test_study_errors_name_their_own_table_and_key(tmp_path, old, new, text):
    path = _study(tmp_path, {old: new})
    with pytest.raises(CamberError) as e:
        run_study(path, tmp_path / "out", quiet=True)
    assert _one_line(e).startswith(f"{path}: {text}")
    assert not (tmp_path / "out" / "chunks").exists()          # refused before any case ran


# ------------------------------------------------------------------------------------------------
# 7: bad metrics and analyses refused in sweep() before any task is submitted
# ------------------------------------------------------------------------------------------------

def _chunk_tasks(client) -> set:
    """The camber chunks ever submitted to the cluster (the scheduler's transition log keeps the
    tasks already forgotten)."""
    return {str(k) for k in client.run_on_scheduler(lambda dask_scheduler: [t[0] for t in dask_scheduler.transition_log])
            if str(k).startswith("camber-chunk")}


def test_a_bad_simulation_metric_on_dask_is_refused_before_submitting(cm, client):
    before = _chunk_tasks(client)
    with pytest.raises(CamberError) as e:
        sweep(cm, SIM, {"k_s": [2e4, 3e4]}, metrics=["rms:nope"], backend="dask", scheduler=client, chunk_size=1)
    msg = _one_line(e)
    assert msg.startswith("sweep: metrics: unknown signal of metric 'rms:nope'") and "body_acceleration" in msg
    assert _chunk_tasks(client) == before


def test_a_bad_maneuver_metric_on_dask_is_refused_before_submitting(cm, client):
    before = _chunk_tasks(client)
    own = camber.maneuver("bump", duration=0.3).run(cm).metrics
    with pytest.raises(CamberError) as e:
        sweep(cm, "bump", {"k_s": [2e4, 3e4]}, options={"duration": 0.3}, metrics=["weighted_rms_z", "nope"],
              backend="dask", scheduler=client, chunk_size=1)
    msg = _one_line(e)
    assert "unknown metric 'nope'" in msg
    assert all(k in msg for k in own if isinstance(own[k], float))     # the valid names are the manoeuvre's own
    assert _chunk_tasks(client) == before


def test_a_bad_kinematic_analysis_or_metric_is_refused_before_submitting(client):
    before = _chunk_tasks(client)
    hp = {"front.upper_outer.z": [0.30, 0.31]}
    with pytest.raises(CamberError) as e:
        sweep(None, Kinematics("sedan", analysis="camber-sweep"), hp, backend="dask", scheduler=client)
    assert _one_line(e) == ("sweep: analysis: unknown kinematic analysis 'camber-sweep'; valid: parallel-travel, "
                            "opposite-travel, steer")
    with pytest.raises(CamberError) as e:
        sweep(None, Kinematics("sedan", n=5), hp, metrics=["design:camber_FL", "design:nope"], backend="dask",
              scheduler=client)
    msg = _one_line(e)
    assert msg.startswith("sweep: metrics: kinematics metric 'design:nope'") and "camber_FL" in msg
    assert _chunk_tasks(client) == before


# ------------------------------------------------------------------------------------------------
# 10: resumed time histories keep their units
# ------------------------------------------------------------------------------------------------

def test_resumed_histories_keep_their_units(cm, tmp_path):
    spec = {"k_s": [2e4, 3e4, 4e4, 5e4]}
    first = sweep(cm, SIM, spec, histories=True, out=tmp_path, chunk_size=2)
    units = {n: v.attrs["units"] for n, v in first.to_xarray().data_vars.items()}
    assert units["body_acceleration"] == cm.units["body_acceleration"] and units["z_s"] == "m"
    again = sweep(cm, SIM, spec, histories=True, out=tmp_path, chunk_size=2)
    assert again.stats["chunks_skipped"] == 2 and again.stats["chunks_run"] == 0
    assert {n: v.attrs["units"] for n, v in again.to_xarray().data_vars.items()} == units
    # a chunk file written before the units were stored still resumes; the other chunk gives them
    path = tmp_path / "chunks" / "chunk_00000.json"
    body = json.loads(path.read_text())
    body.pop("history_units")
    path.write_text(json.dumps(body))
    old = sweep(cm, SIM, spec, histories=True, out=tmp_path, chunk_size=2)
    assert old.stats["chunks_skipped"] == 2
    assert {n: v.attrs["units"] for n, v in old.to_xarray().data_vars.items()} == units
    np.testing.assert_array_equal(old.histories["signals"]["z_s"], first.histories["signals"]["z_s"])


# ------------------------------------------------------------------------------------------------
# 11: Dask chunks sized from the cluster; a resume keeps the stored chunking
# ------------------------------------------------------------------------------------------------

def test_default_chunk_size_closed_forms():
    # four tasks per worker when the chunks are big enough
    assert default_chunk_size("simulation", 100_000, 100) == 250
    # no fewer cases per task than MIN_CHUNK (task overhead), but every worker gets a task
    assert default_chunk_size("simulation", 2000, 4) == MIN_CHUNK["simulation"]
    assert default_chunk_size("simulation", 2000, 100) == 20
    assert default_chunk_size("fits", 3, 8) == 1


def test_dask_chunks_follow_the_connected_workers_and_resume_with_other_workers(cm, client, tmp_path):
    N = 600
    spec = {"k_s": {"uniform": [15e3, 40e3], "n": N}}
    before = _chunk_tasks(client)
    res = sweep(cm, SIM, spec, metrics=["rms:body_acceleration"], backend="dask", scheduler=client, out=tmp_path)
    assert len(_chunk_tasks(client) - before) == 4              # four tasks for the one worker
    chunk = default_chunk_size("simulation", N, 1)
    assert res.stats["workers"] == 1 and chunk == 150
    assert res.stats["chunks"] == res.stats["chunks_run"] == 4 and not res.errors
    assert json.loads((tmp_path / "study.json").read_text())["chunk_size"] == chunk
    # run again elsewhere (here: locally, whose default is one chunk): the stored chunking is reused
    (tmp_path / "chunks" / "chunk_00002.json").unlink()
    again = sweep(cm, SIM, spec, metrics=["rms:body_acceleration"], threads=1, out=tmp_path)
    assert (again.stats["chunks"], again.stats["chunks_skipped"], again.stats["chunks_run"]) == (4, 3, 1)
    np.testing.assert_allclose(again.metrics["rms:body_acceleration"], res.metrics["rms:body_acceleration"],
                               rtol=1e-12, atol=0)
    # another chunk size given explicitly is refused (its chunks would not match the stored ones)
    with pytest.raises(CamberError) as e:
        sweep(cm, SIM, spec, metrics=["rms:body_acceleration"], out=tmp_path, chunk_size=100)
    assert "holds this study run in chunks of 150 cases, not 100" in _one_line(e)


# ------------------------------------------------------------------------------------------------
# 12: a manoeuvre's replayed run reuses the equilibrium its recorded run solved
# ------------------------------------------------------------------------------------------------

def test_maneuver_cases_solve_their_equilibrium_once(cm, monkeypatch):
    from camber.codegen.compiled import CompiledModel

    calls = []
    solve = CompiledModel.static_equilibrium

    def counted(self, u=None, p=None, tol=1e-10):
        calls.append(np.asarray(p, float).copy())
        return solve(self, u, p, tol)

    monkeypatch.setattr(CompiledModel, "static_equilibrium", counted)
    k_s = [16e3, 28e3, 40e3]
    res = sweep(cm, "bump", {"k_s": k_s}, options={"duration": 0.4})
    assert res.stats["mapped"] == 3 and not res.errors
    assert len(calls) == 3                     # record and replay used to solve it twice per case
    monkeypatch.setattr(CompiledModel, "static_equilibrium", solve)
    for i, k in enumerate(k_s):                # and the metrics are still the manoeuvre's own
        own = camber.maneuver("bump", duration=0.4).run(cm, params={"k_s": k}).metrics
        for name, v in own.items():
            if isinstance(v, float):
                assert res.metrics[name][i] == pytest.approx(v, rel=1e-12, abs=1e-15), name
