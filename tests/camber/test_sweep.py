"""camber.sweep on one machine: sampling, the mapped batch against a loop over camber.simulate and
over the manoeuvre's own run, failures, histories, per-chunk files and resume, study files."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pytest

import camber
from camber.codegen.native import find_compiler
from camber.studies import Simulation, case_table, grid, latin_hypercube, monte_carlo, run_study, sweep
from camber.studies.sampling import normal_ppf
from camber.studies.tasks import default_metrics
from camber.symbolic.errors import CamberError


@pytest.fixture(scope="module")
def cm():
    return camber.compiled("quarter_car")[0]


@pytest.fixture(scope="module")
def bump():
    return camber.road.bump().at_speed(10.0)


# ------------------------------------------------------------------------------------------------
# sampling
# ------------------------------------------------------------------------------------------------

def test_grid_is_the_full_product_last_parameter_fastest():
    c = grid({"k_s": {"uniform": [1.0, 3.0], "n": 3}, "c_s": [10.0, 20.0]})
    assert c.names == ["k_s", "c_s"]
    np.testing.assert_array_equal(c.values, [[1, 10], [1, 20], [2, 10], [2, 20], [3, 10], [3, 20]])


def test_latin_hypercube_puts_one_case_in_every_stratum_and_is_seeded():
    n = 37
    c = latin_hypercube({"a": {"uniform": [2.0, 5.0]}, "b": {"uniform": [-1.0, 1.0]}}, n, seed=4)
    for k, (lo, hi) in enumerate([(2.0, 5.0), (-1.0, 1.0)]):
        strata = np.floor((c.values[:, k] - lo) / (hi - lo) * n).astype(int)
        assert sorted(strata) == list(range(n))
    again = latin_hypercube({"a": {"uniform": [2.0, 5.0]}, "b": {"uniform": [-1.0, 1.0]}}, n, seed=4)
    np.testing.assert_array_equal(c.values, again.values)
    other = latin_hypercube({"a": {"uniform": [2.0, 5.0]}, "b": {"uniform": [-1.0, 1.0]}}, n, seed=5)
    assert not np.array_equal(c.values, other.values)


def test_latin_hypercube_of_a_normal_has_its_quantiles():
    n = 400
    c = latin_hypercube({"m": {"normal": [320.0, 15.0]}}, n, seed=0)
    z = (np.sort(c.values[:, 0]) - 320.0) / 15.0
    # the k-th smallest lies in the k-th stratum of the normal CDF
    cdf = np.array([0.5 * math.erfc(-v / math.sqrt(2)) for v in z])
    assert np.all(np.floor(cdf * n).astype(int) == np.arange(n))


def test_normal_ppf_inverts_the_normal_cdf():
    q = np.concatenate([np.linspace(1e-9, 1e-3, 50), np.linspace(0.01, 0.99, 99), 1 - np.linspace(1e-9, 1e-3, 50)])
    z = normal_ppf(q)
    back = np.array([0.5 * math.erfc(-v / math.sqrt(2)) for v in z])
    np.testing.assert_allclose(back, q, rtol=1e-12, atol=0)


def test_monte_carlo_draws_the_distributions():
    c = monte_carlo({"m": {"normal": [320.0, 15.0], "min": 300.0}, "k": [1.0, 2.0, 3.0],
                     "u": {"uniform": [0.0, 2.0]}}, 20000, seed=1)
    m, k, u = c.values.T
    assert m.min() >= 300.0
    assert set(np.unique(k)) == {1.0, 2.0, 3.0}
    assert abs(np.mean(k == 2.0) - 1 / 3) < 4 * math.sqrt(2 / 9 / 20000)
    assert abs(u.mean() - 1.0) < 4 * (2 / math.sqrt(12)) / math.sqrt(20000)
    # truncated normal mean: mu + sigma phi(a) / (1 - Phi(a)), a = (300 - 320) / 15
    a = -20.0 / 15.0
    phi, Phi = math.exp(-a * a / 2) / math.sqrt(2 * math.pi), 0.5 * math.erfc(-a / math.sqrt(2))
    assert abs(m.mean() - (320 + 15 * phi / (1 - Phi))) < 0.3


@pytest.mark.parametrize("spec, mode, n, text", [
    ({"k_s": {"normal": [1.0, 0.1]}}, "grid", None, "a grid cannot sample a normal"),
    ({"k_s": {"uniform": [2.0, 1.0]}}, "monte-carlo", 5, "low < high"),
    ({"k_s": {"uniform": [1.0, 2.0]}}, "grid", None, "needs the number of points"),
    ({"k_s": {"uniform": [1.0, 2.0], "bins": 3}}, "monte-carlo", 5, "unknown key"),
    ({"k_s": [1.0]}, "sobol", 5, "unknown sampling mode"),
    ({"k_s": [1.0]}, "latin-hypercube", None, "give the number of cases"),
    ({}, "grid", None, "at least one parameter"),
])
def test_bad_sampling_is_one_line_error(spec, mode, n, text):
    with pytest.raises(CamberError) as e:
        case_table(spec, mode, n)
    assert text in str(e.value) and "\n" not in str(e.value)


# ------------------------------------------------------------------------------------------------
# the mapped batch equals a loop over camber.simulate
# ------------------------------------------------------------------------------------------------

PARAMS = {"k_s": {"uniform": [15e3, 40e3]}, "c_s": {"uniform": [1500.0, 4500.0]}, "m_s": {"normal": [320.0, 20.0]}}


@pytest.fixture(scope="module")
def sim_sweep(cm, bump):
    sim = Simulation(duration=0.8, dt=1e-3, inputs={"z_r": bump}, output_every=2)
    res = sweep(cm, sim, PARAMS, mode="latin-hypercube", n=12, seed=3, histories=True)
    return sim, res


def test_simulation_sweep_equals_a_loop_over_simulate(cm, bump, sim_sweep):
    sim, res = sim_sweep
    assert res.stats["mapped"] == 12 and res.stats["looped"] == 0 and not res.errors
    t = sim.times()
    h = res.histories["signals"]
    for i in range(len(res)):
        ref = camber.simulate(cm, t, {"z_r": bump}, params=res.cases.case(i), substeps=2)
        for name in ref.names:
            scale = max(1.0, float(np.max(np.abs(ref[name]))))
            assert np.max(np.abs(h[name][i] - ref[name])) <= 1e-10 * scale, name
        for metric in default_metrics(cm):
            stat, sig = metric.split(":")
            v = ref[sig]
            want = {"rms": np.sqrt(np.mean(v ** 2)), "peak": np.max(np.abs(v))}[stat]
            assert abs(res.metrics[metric][i] - want) <= 1e-10 * max(1.0, abs(want))


def test_histories_as_xarray_and_per_case_files(cm, sim_sweep, tmp_path):
    _, res = sim_sweep
    ds = res.to_xarray()
    assert ds.sizes["case"] == 12 and ds["body_acceleration"].attrs["units"] == "m/s^2"
    np.testing.assert_array_equal(ds["k_s"].values, res.cases.column("k_s"))
    paths = res.save_histories(tmp_path / "h")
    data = np.loadtxt(paths[3], delimiter=",", skiprows=1)
    np.testing.assert_array_equal(data[:, 1 + list(res.histories["signals"]).index("z_s")],
                                  res.histories["signals"]["z_s"][3])


def test_table_dataframe_equals_the_csv(sim_sweep, tmp_path):
    import pandas as pd
    _, res = sim_sweep
    df = res.table
    assert list(df.columns[:3]) == ["k_s", "c_s", "m_s"] and df.index.name == "case"
    res.to_csv(tmp_path / "s.csv")
    back = pd.read_csv(tmp_path / "s.csv", index_col="case", keep_default_na=False)
    for col in df.columns[:-1]:
        np.testing.assert_array_equal(back[col].to_numpy(float), df[col].to_numpy(float))


def test_cvodes_falls_back_to_the_per_case_loop(cm, bump):
    sim = Simulation(duration=0.3, dt=2e-3, inputs={"z_r": bump}, method="cvodes")
    res = sweep(cm, sim, {"k_s": [20e3, 30e3]}, metrics=["rms:body_acceleration", "final:z_s"])
    assert res.stats["mapped"] == 0 and res.stats["looped"] == 2
    for i, k in enumerate([20e3, 30e3]):
        ref = camber.simulate(cm, sim.times(), {"z_r": bump}, params={"k_s": k}, method="cvodes")
        assert res.metrics["final:z_s"][i] == ref["z_s"][-1]


def test_native_batch_equals_the_vm(cm, bump):
    find_compiler()                 # the generated C needs one (CamberError otherwise)
    sim = Simulation(duration=0.4, dt=1e-3, inputs={"z_r": bump})
    a = sweep(cm, sim, {"k_s": [18e3, 26e3, 34e3]}, native=True)
    b = sweep(cm, sim, {"k_s": [18e3, 26e3, 34e3]}, native=False)
    for k in a.metrics:
        np.testing.assert_allclose(a.metrics[k], b.metrics[k], rtol=1e-12, atol=1e-14)


def test_a_diverging_case_fails_alone_with_simulates_message(cm, bump):
    sim = Simulation(duration=0.2, dt=1e-3, inputs={"z_r": bump})
    res = sweep(cm, sim, {"k_t": [2.0e5, 1.0e9, 2.5e5]})
    assert list(res.errors) == [1]
    with pytest.raises(CamberError) as e:
        camber.simulate(cm, sim.times(), {"z_r": bump}, params={"k_t": 1.0e9})
    assert res.errors[1] == str(e.value)
    rms = res.metrics["rms:body_acceleration"]
    assert np.isnan(rms[1]) and np.isfinite(rms[[0, 2]]).all()
    assert res.failed() == [{"case": 1, "k_t": 1.0e9, "error": str(e.value)}]


# ------------------------------------------------------------------------------------------------
# manoeuvres: recorded, mapped, replayed
# ------------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def bump_sweep(cm):
    return sweep(cm, "bump", {"k_s": [16e3, 28e3, 40e3], "c_s": [1800.0, 3600.0]}, options={"duration": 1.2})


def test_maneuver_sweep_equals_the_maneuvers_own_runs(cm, bump_sweep):
    res = bump_sweep
    assert res.stats["mapped"] == 6 and res.stats["looped"] == 0 and not res.errors
    m = camber.maneuver("bump", duration=1.2)
    for i in range(len(res)):
        own = m.run(cm, params=res.cases.case(i)).metrics
        for k, v in own.items():
            if isinstance(v, (int, float)):
                assert abs(res.metrics[k][i] - v) <= 1e-10 * max(1.0, abs(v)), k


def test_maneuver_with_cvodes_runs_case_by_case(cm):
    res = sweep(cm, "bench-step", {"c_s": [2000.0, 3000.0]}, options={"duration": 1.0, "integrator": "cvodes",
                                                                         "dt": 2e-3},
                metrics=["settled_body_displacement", "body_overshoot"])
    assert res.stats["mapped"] == 0 and res.stats["looped"] == 2
    own = camber.maneuver("bench-step", duration=1.0, integrator="cvodes", dt=2e-3).run(cm, params={"c_s": 3000.0})
    assert res.metrics["body_overshoot"][1] == own.metrics["body_overshoot"]


def test_unknown_metric_and_parameter_are_one_line_errors(cm):
    with pytest.raises(CamberError, match="unknown parameter to sweep 'k_x'"):
        sweep(cm, "bump", {"k_x": [1.0]})
    with pytest.raises(CamberError, match="unknown metric 'nope'; valid: rms_body_acceleration"):
        sweep(cm, "bump", {"k_s": [2e4]}, options={"duration": 0.5}, metrics=["nope"])
    with pytest.raises(CamberError, match="unknown statistic"):
        sweep(cm, Simulation(duration=0.1), {"k_s": [2e4]}, metrics=["median:z_s"])


def test_missing_optional_package_names_the_extra(sim_sweep, monkeypatch):
    _, res = sim_sweep
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(CamberError, match=r"pip install 'camber\[studies\]'"):
        res.to_frame()


# ------------------------------------------------------------------------------------------------
# per-chunk files and resume (local backend)
# ------------------------------------------------------------------------------------------------

def test_resume_skips_finished_chunks(cm, bump, tmp_path):
    sim = Simulation(duration=0.3, dt=1e-3, inputs={"z_r": bump})
    spec = {"k_s": {"uniform": [15e3, 40e3], "n": 7}}
    first = sweep(cm, sim, spec, chunk_size=2, out=tmp_path)
    assert (first.stats["chunks"], first.stats["chunks_run"]) == (4, 4)
    assert sorted(p.name for p in (tmp_path / "chunks").iterdir()) == [f"chunk_0000{k}.json" for k in range(4)]
    again = sweep(cm, sim, spec, chunk_size=2, out=tmp_path)
    assert (again.stats["chunks_run"], again.stats["chunks_skipped"]) == (0, 4)
    (tmp_path / "chunks" / "chunk_00002.json").unlink()
    third = sweep(cm, sim, spec, chunk_size=2, out=tmp_path)
    assert (third.stats["chunks_run"], third.stats["chunks_skipped"]) == (1, 3)
    for k in first.metrics:
        np.testing.assert_array_equal(third.metrics[k], first.metrics[k])
    with pytest.raises(CamberError, match="holds a different study"):
        sweep(cm, sim, {"k_s": [1e4, 2e4]}, chunk_size=2, out=tmp_path)
    fresh = sweep(cm, sim, {"k_s": [1e4, 2e4]}, chunk_size=2, out=tmp_path, force=True)
    assert fresh.stats["chunks_run"] == 1


# ------------------------------------------------------------------------------------------------
# study files
# ------------------------------------------------------------------------------------------------

STUDY = {"model": {"name": "quarter-car"},
         "maneuver": {"name": "bump", "options": {"duration": 0.8}},
         "parameters": {"k_s": {"uniform": [15e3, 40e3]}, "c_s": [2000.0, 3000.0]},
         "sampling": {"mode": "monte-carlo", "n": 6, "seed": 2},
         "metrics": {"names": ["weighted_rms_z", "working_space_FL"]},
         "run": {"backend": "local", "chunk_size": 4}}


def test_run_study_writes_table_chunks_and_plots(cm, tmp_path, capsys):
    res = run_study(STUDY, tmp_path / "out")
    out = tmp_path / "out"
    assert {p.name for p in out.iterdir()} == {"summary.csv", "study.json", "chunks", "tornado.png",
                                               "scatter_matrix.png"}
    rows = np.genfromtxt(out / "summary.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    np.testing.assert_array_equal(rows["weighted_rms_z"], res.metrics["weighted_rms_z"])
    own = camber.maneuver("bump", duration=0.8).run(cm, params=res.cases.case(4))
    assert abs(rows["working_space_FL"][4] - own.metrics["working_space_FL"]) < 1e-12
    assert "6/6 cases done, 0 failed, 0 remaining" in capsys.readouterr().err
    assert json.loads((out / "study.json").read_text())["stats"]["chunks_run"] == 2
    with pytest.raises(CamberError, match="summary.csv: exists"):
        run_study(STUDY, out, quiet=True)
    run_study(STUDY, out, quiet=True, force=True)
    assert capsys.readouterr().err == ""


def test_bundled_study_file_loads(tmp_path):
    from importlib import resources

    from camber.studies.study import load_study

    path = resources.files("camber.data").joinpath("studies", "quarter_car_ride.toml")
    data, _ = load_study(path)
    assert data["model"]["name"] == "quarter_car" and data["sampling"]["n"] >= 2


@pytest.mark.parametrize("change, text", [
    (lambda s: s.update(extra={}), "study.toml: unknown table 'extra'"),
    (lambda s: s["sampling"].update(mode="sobol"), "study.toml: [sampling] mode: unknown sampling mode 'sobol'"),
    (lambda s: s["run"].update(cores=2), "study.toml: [run]: unknown key 'cores'"),
    (lambda s: s["parameters"].update(k_x=[1.0]), "unknown parameter to sweep 'k_x'"),
    (lambda s: s.pop("model"), "study.toml: missing table [model]"),
    (lambda s: s["maneuver"].update(name="bumpy"), "study.toml: [maneuver] options: unknown manoeuvre 'bumpy'"),
])
def test_bad_study_files_are_one_line_errors(tmp_path, change, text):
    import copy

    study = copy.deepcopy(STUDY)
    change(study)
    path = tmp_path / "study.toml"
    path.write_text(_toml(study))
    with pytest.raises(CamberError) as e:
        run_study(path, tmp_path / "o", quiet=True)
    msg = str(e.value).replace(str(tmp_path) + "/", "")
    assert text in msg and "\n" not in msg


def _toml(d: dict) -> str:
    def value(v):
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, str):
            return json.dumps(v)
        return repr(v)

    return "\n".join(f"[{t}]\n" + "\n".join(f"{k} = {value(v)}" for k, v in body.items()) + "\n"
                     for t, body in d.items())


# ------------------------------------------------------------------------------------------------
# kinematics over hardpoint variations
# ------------------------------------------------------------------------------------------------

def test_kinematics_sweep_agrees_with_the_hardpoint_sensitivities():
    from camber.kinematics import hardpoint_sensitivity
    from camber.studies import Kinematics

    d = 2e-4
    z0 = 0.540                      # sedan front upper_outer z [m]
    res = sweep(None, Kinematics("sedan", n=5, range=(-0.02, 0.02)), {"front.upper_outer.z": [z0 - d, z0, z0 + d]},
                metrics=["design:roll_centre_height", "design:kpi_FL", "range:camber_FL"])
    assert not res.errors and res.stats["looped"] == 3
    hs = hardpoint_sensitivity("sedan", "front", travel=0.0)
    i = hs.coordinates.index("upper_outer_z")
    for metric, quantity in (("design:roll_centre_height", "roll_centre_height"), ("design:kpi_FL", "kpi")):
        v = res.metrics[metric]
        central = (v[2] - v[0]) / (2 * d)                 # O(d^2) against the implicit-function derivative
        assert abs(central - hs.values[quantity][i]) <= 1e-5 * abs(hs.values[quantity][i]), metric
    assert res.units["design:roll_centre_height"] == "m"


def test_kinematics_study_file(tmp_path):
    study = {"kinematics": {"geometry": "sedan", "analysis": "parallel-travel", "n": 5, "range": [-0.02, 0.02]},
             "parameters": {"front.tie_rod_inner.z": [0.260, 0.265, 0.270]},
             "metrics": {"names": ["range:toe_FL", "design:camber_FL"]}, "run": {"backend": "local"}}
    res = run_study(study, tmp_path / "k", quiet=True)
    assert (tmp_path / "k" / "tornado.png").is_file() and res.metrics["range:toe_FL"].shape == (3,)
    assert np.ptp(res.metrics["range:toe_FL"]) > 0            # moving the tie rod changes the bump steer
    bad = dict(study, parameters={"front.tie_rod.z": [0.26]})
    with pytest.raises(CamberError, match="unknown hardpoint of the front axle 'tie_rod'"):
        run_study(bad, tmp_path / "k2", quiet=True)


def test_concurrent_chunks_of_one_worker_do_not_share_buffers():
    """Tasks of a multi-threaded Dask worker share the model: chunks run at the same time in two
    threads give exactly what each gives alone (an evaluation buffer per thread)."""
    import threading

    import camber
    from camber.studies import Simulation
    from camber.studies.tasks import ModelRef, run_chunk

    cm, _ = camber.compiled("quarter_car")
    sim = Simulation(duration=0.5, dt=1e-3, inputs={"z_r": camber.road.bump().at_speed(10.0)})
    spec = dict(simulation=sim, model=ModelRef(cm), metrics=["rms:body_acceleration"], histories=False,
                native=False, threads=1, base_params=cm.parameter_vector(None).tolist())
    ks = {0: np.linspace(15e3, 20e3, 40), 1: np.linspace(35e3, 40e3, 40)}

    def chunk(j):
        return run_chunk("simulation", spec, (np.arange(40), ["k_s"], ks[j][:, None])).metrics["rms:body_acceleration"]

    alone = {j: chunk(j) for j in ks}
    for _ in range(5):
        out = {}
        threads = [threading.Thread(target=lambda j=j: out.setdefault(j, chunk(j))) for j in ks]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        for j in ks:
            np.testing.assert_array_equal(out[j], alone[j])


def test_resume_never_reuses_chunks_of_other_inputs_and_a_failing_input_fails_its_case(tmp_path):
    """The study's fingerprint holds the inputs' values, not their names: the same study with
    another road into the same directory is refused (it would have resumed the old metrics); the
    same road resumes. A per-case inputs function that raises fails that case only."""
    import camber
    from camber.studies import Simulation, sweep
    from camber.symbolic.errors import CamberError

    cm, _ = camber.compiled("quarter_car")
    out = tmp_path / "study"

    def study(height, **kw):
        road = camber.road.bump(height=height).at_speed(10.0)
        return sweep(cm, Simulation(duration=0.6, dt=1e-3, inputs={"z_r": road}), {"k_s": [2e4, 3e4]},
                     metrics=["rms:body_acceleration"], out=out, chunk_size=1, **kw)

    first = study(0.05)
    again = study(0.05)
    assert again.stats["chunks_skipped"] == 2 and again.stats["chunks_run"] == 0
    np.testing.assert_array_equal(again.metrics["rms:body_acceleration"], first.metrics["rms:body_acceleration"])
    with pytest.raises(CamberError, match="holds a different study"):
        study(0.08)
    other = study(0.08, force=True)
    assert other.stats["chunks_run"] == 2
    assert np.all(other.metrics["rms:body_acceleration"] > 1.2 * first.metrics["rms:body_acceleration"])

    def inputs(model, p):
        if p[model.parameter_names.index("k_s")] > 25e3:
            raise ValueError("no road for this spring")
        return {"z_r": 0.01}

    res = sweep(cm, Simulation(duration=0.2, dt=1e-3, inputs=inputs), {"k_s": [2e4, 3e4]},
                metrics=["rms:body_acceleration"])
    assert res.errors == {1: "inputs: ValueError: no road for this spring"}
    assert np.isfinite(res.metrics["rms:body_acceleration"][0]) and np.isnan(res.metrics["rms:body_acceleration"][1])


def test_a_chunk_whose_task_failed_is_not_stored_so_a_resume_reruns_it(tmp_path, monkeypatch):
    """When a Dask task fails as a whole (after its retries) its cases are reported failed, but the
    chunk is not written: the next run into the directory runs it again."""
    import importlib

    import camber
    from camber.studies import Simulation, sweep
    from camber.studies.tasks import ChunkResult

    sw = importlib.import_module("camber.studies.sweep")      # the module (the package exports the function)

    cm, _ = camber.compiled("quarter_car")
    original = sw._run

    def flaky(kind, spec, chunks, client, on_result, retries):
        k, cases = chunks[0]
        idx = np.asarray(cases[0], int)
        on_result(k, ChunkResult(idx, {}, {}, {int(i): "task failed: worker lost" for i in idx}, None,
                                 {"mapped": 0, "looped": 0, "seconds": 0.0, "task_failed": True}))
        return original(kind, spec, chunks[1:], client, on_result, retries)

    sim = Simulation(duration=0.2, dt=1e-3, inputs={"z_r": 0.01})
    monkeypatch.setattr(sw, "_run", flaky)
    first = sweep(cm, sim, {"k_s": [2e4, 3e4]}, metrics=["rms:z_s"], out=tmp_path / "s", chunk_size=1)
    assert sorted(first.errors) == [0]
    monkeypatch.setattr(sw, "_run", original)
    second = sweep(cm, sim, {"k_s": [2e4, 3e4]}, metrics=["rms:z_s"], out=tmp_path / "s", chunk_size=1)
    assert second.stats["chunks_run"] == 1 and second.stats["chunks_skipped"] == 1 and not second.errors


def test_metrics_reduced_block_by_block_equal_the_whole_batch(monkeypatch):
    """Without histories the cases run in blocks whose time histories fit in RESULT_BYTES, each reduced
    to its metrics: the same metrics as one block holding every case."""
    import importlib

    import camber
    from camber.studies import Simulation, sweep

    tasks = importlib.import_module("camber.studies.tasks")
    cm, _ = camber.compiled("quarter_car")
    sim = Simulation(duration=0.3, dt=1e-3, inputs={"z_r": camber.road.bump().at_speed(10.0)})
    params = {"k_s": [1.5e4, 2.5e4, 3.5e4], "c_s": [2000.0, 3000.0, 4000.0]}
    whole = sweep(cm, sim, params, metrics=["rms:body_acceleration", "peak:tyre_load", "final:z_s"])
    calls = []
    original = tasks.batch_simulate
    monkeypatch.setattr(tasks, "batch_simulate", lambda *a, **k: calls.append(len(a[5])) or original(*a, **k))
    monkeypatch.setattr(tasks, "RESULT_BYTES", 1.0)              # one case per block
    blocks = sweep(cm, sim, params, metrics=["rms:body_acceleration", "peak:tyre_load", "final:z_s"])
    assert calls == [1] * 9 and blocks.stats["mapped"] == whole.stats["mapped"] == 9
    for name in whole.metrics:
        np.testing.assert_allclose(blocks.metrics[name], whole.metrics[name], rtol=1e-13)
