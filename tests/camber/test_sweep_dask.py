"""camber.sweep on a 2-worker Dask LocalCluster: equals the local batch, survives a worker killed
mid-study (its chunks rerun elsewhere), resumes from the per-chunk files, finds the scheduler in
$CAMBER_DASK_SCHEDULER."""

from __future__ import annotations

import os
import signal
import threading
import time

import distributed
import numpy as np
import pytest

import camber
from camber.studies import SCHEDULER_ENV, Simulation, sweep


@pytest.fixture(scope="module")
def cm():
    return camber.compiled("quarter_car")[0]


@pytest.fixture(scope="module")
def cluster():
    c = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                 worker_dashboard_address=None, silence_logs=40)
    client = distributed.Client(c)
    yield c, client
    client.close()
    c.close()


PARAMS = {"k_s": {"uniform": [15e3, 40e3]}, "c_s": {"uniform": [1500.0, 4500.0]}}


def test_dask_equals_the_local_batch(cm, cluster):
    _, client = cluster
    kw = dict(mode="latin-hypercube", n=10, seed=7, options={"duration": 1.0})
    local = sweep(cm, "bump", PARAMS, **kw)
    remote = sweep(cm, "bump", PARAMS, backend="dask", scheduler=client, chunk_size=3, **kw)
    assert remote.stats["chunks"] == 4 and remote.stats["workers"] == 2 and not remote.errors
    assert remote.stats["mapped"] == 10
    assert set(local.metrics) == set(remote.metrics)
    for k in local.metrics:
        np.testing.assert_allclose(remote.metrics[k], local.metrics[k], rtol=1e-12, atol=1e-15)
    assert client.status == "running"          # the caller's client stays open


def test_a_killed_worker_has_its_chunks_rerun(cm, cluster):
    lc, client = cluster
    bump = camber.road.bump().at_speed(10.0)
    sim = Simulation(duration=2.0, dt=2.5e-4, inputs={"z_r": bump})
    spec = {"k_s": {"uniform": [15e3, 40e3], "n": 200}}
    local = sweep(cm, sim, spec, metrics=["rms:body_acceleration", "peak:tyre_load"], threads=1)
    box = {}

    def run():
        box["res"] = sweep(cm, sim, spec, metrics=["rms:body_acceleration", "peak:tyre_load"], backend="dask",
                           scheduler=client, chunk_size=20)

    th = threading.Thread(target=run)
    th.start()
    victim, held = None, []
    deadline = time.time() + 30
    while victim is None and time.time() < deadline:
        busy = {w: [str(t) for t in ts if "camber-chunk" in str(t)] for w, ts in client.processing().items()}
        busy = {w: ts for w, ts in busy.items() if ts}
        if busy:
            victim, held = next(iter(busy.items()))
        else:
            time.sleep(0.01)
    assert victim is not None, "no chunk ever started"
    nanny = next(n for n in lc.workers.values() if n.worker_address == victim)
    os.kill(nanny.process.process.pid, signal.SIGKILL)
    assert th.is_alive()                        # killed mid-study
    th.join(120)
    res = box["res"]
    assert not res.errors and res.stats["chunks_run"] == 10
    rerun = [int(key.rsplit("-", 1)[1].strip("')")) for key in held]
    # the chunks the victim held were run again by another worker (one may have finished just before the kill)
    assert rerun and any(res.stats["chunk_workers"][k] != victim for k in rerun)
    for k in local.metrics:
        np.testing.assert_allclose(res.metrics[k], local.metrics[k], rtol=1e-12, atol=0)
    client.wait_for_workers(2, timeout=60)     # the nanny restarted it


def test_dask_resume_skips_finished_chunks(cm, cluster, tmp_path):
    _, client = cluster
    sim = Simulation(duration=0.3, dt=1e-3, inputs="bump", speed=10.0)
    spec = {"c_s": {"uniform": [1500.0, 4500.0], "n": 9}}
    first = sweep(cm, sim, spec, backend="dask", scheduler=client, chunk_size=2, out=tmp_path)
    assert first.stats["chunks_run"] == 5
    for k in (1, 3):
        (tmp_path / "chunks" / f"chunk_{k:05d}.json").unlink()
    again = sweep(cm, sim, spec, backend="dask", scheduler=client, chunk_size=2, out=tmp_path)
    assert (again.stats["chunks_run"], again.stats["chunks_skipped"]) == (2, 3)
    for k in first.metrics:
        np.testing.assert_array_equal(again.metrics[k], first.metrics[k])


def test_scheduler_address_from_the_environment(cm, cluster, monkeypatch):
    lc, _ = cluster
    monkeypatch.setenv(SCHEDULER_ENV, lc.scheduler_address)
    res = sweep(cm, Simulation(duration=0.2, inputs="bump"), {"k_s": [2e4, 3e4, 4e4]}, backend="dask",
                chunk_size=1, metrics=["peak:body_acceleration"])
    assert res.stats["workers"] == 2 and res.stats["chunks_run"] == 3
    seen = set(res.stats["workers_seen"])
    assert seen <= set(lc.scheduler_info["workers"])
