"""Batch and distributed studies: 10^4 quarter-car cases, camber batch vs a loop over simulate vs Dask.

The work: the quarter car (seed 001, bundled parameters) over the 80 mm (1 - cos) bump at 10 m/s
for 0.5 s, RK4 at h = 1 ms, from the static equilibrium of each case; k_s, c_s and m_s from a
Latin hypercube (seed 0); metrics rms and peak of every output.

* camber batch: ``camber.sweep(cm, Simulation(...), ...)``, every case in mapped calls (CasADi
  ``map`` with threads, the equilibria batched), in CasADi's VM and as generated C (``native``).
* baseline: a Python loop of ``camber.simulate`` per case, the same metrics from its result with
  NumPy.  Timed on a subset (``--loop-cases``, default 400) and extrapolated linearly to all cases
  (the loop's cost per case does not depend on the case); the subset's metrics are compared with
  the batch's.
* Dask: the same study on a 2-worker ``LocalCluster`` (one thread each), chunked four tasks per
  worker.  Parallel efficiency = (batch time with one thread) / (2 x cluster time), the cluster's
  start excluded; the task overhead is 1 - (time inside the tasks) / (workers x wall time).

Also the batch's cases per second at N/4, N/2 and N (linear scaling) and with 1 vs all threads.
Each timed path but the VM's runs the study twice and reports the second ("warm": the mapped
functions for the study's block sizes are built, and the C loaded, by the first; the first run's
time is printed too).  The machine's load average is printed: on shared cores the thread and
cluster figures say more about the neighbours than about camber.
Ends with one JSON line (``ratio`` = batch cases/s over loop cases/s).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time

import numpy as np


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=10_000)
    ap.add_argument("--loop-cases", type=int, default=400)
    ap.add_argument("--duration", type=float, default=0.5)
    ap.add_argument("--no-dask", action="store_true")
    args = ap.parse_args()

    own_cache = "CAMBER_CACHE_DIR" not in os.environ
    if own_cache:
        os.environ["CAMBER_CACHE_DIR"] = tempfile.mkdtemp(prefix="camber-bench-sweep-")
    try:
        run(args)
    finally:
        if own_cache:
            shutil.rmtree(os.environ["CAMBER_CACHE_DIR"], ignore_errors=True)


def run(args) -> None:
    import camber
    from camber.codegen.native import find_compiler
    from camber.studies import Simulation, sweep
    from camber.studies.batch import default_threads
    from camber.studies.tasks import default_metrics
    from camber.symbolic.errors import CamberError

    cm, _ = camber.compiled("quarter_car")
    bump = camber.road.bump().at_speed(10.0)
    sim = Simulation(duration=args.duration, dt=1e-3, inputs={"z_r": bump})
    params = {"k_s": {"uniform": [15e3, 40e3]}, "c_s": {"uniform": [1500.0, 4500.0]},
              "m_s": {"uniform": [280.0, 360.0]}}
    N = args.cases
    try:
        find_compiler()
        have_cc = True
    except CamberError:
        have_cc = False

    def batch(n, **kw):
        t0 = time.perf_counter()
        r = sweep(cm, sim, params, mode="latin-hypercube", n=n, seed=0, **kw)
        return time.perf_counter() - t0, r

    def warm(n, **kw):
        """(cold, warm) time of the same study run twice: the first run builds the mapped functions
        for its block sizes (and loads the C), the second reuses them."""
        cold, _ = batch(n, **kw)
        hot, r = batch(n, **kw)
        return cold, hot, r

    batch(64)
    _, t_vm, res = warm(N)
    t_vm1, _ = batch(N, threads=1)
    if have_cc:
        batch(64, native=True)                  # compiles the C (cached on disk)
        t_native_cold, t_native, res_native = warm(N, native=True)
        _, t_nat1, _ = warm(N, threads=1, native=True)
    else:
        t_native_cold = t_native = t_nat1 = float("nan")
    best, best_name = (t_native, "native") if have_cc and t_native < t_vm else (t_vm, "vm")
    scaling = {}
    for n in (N // 4, N // 2, N):
        _, tt, _ = warm(n, native=best_name == "native")
        scaling[n] = n / tt

    # baseline: a Python loop over camber.simulate
    metrics = default_metrics(cm)
    t = sim.times()
    m = min(args.loop_cases, N)
    camber.simulate(cm, t, {"z_r": bump}, params=res.cases.case(0))
    t0 = time.perf_counter()
    worst = 0.0
    for i in range(m):
        r = camber.simulate(cm, t, {"z_r": bump}, params=res.cases.case(i))
        vals = {}
        for name in metrics:
            stat, sig = name.split(":")
            v = r[sig]
            vals[name] = float(np.sqrt(np.mean(v * v)) if stat == "rms" else np.max(np.abs(v)))
        for name, v in vals.items():
            worst = max(worst, abs(v - res.metrics[name][i]) / max(1.0, abs(v)))
    t_loop_sub = time.perf_counter() - t0
    loop_rate = m / t_loop_sub
    t_loop = N / loop_rate

    dask = {}
    if not args.no_dask:
        try:
            import distributed
        except ImportError:
            distributed = None
        if distributed is not None:
            t0 = time.perf_counter()
            cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                               dashboard_address=None, worker_dashboard_address=None,
                                               silence_logs=40)
            client = distributed.Client(cluster)
            t_start = time.perf_counter() - t0
            try:
                kw = dict(backend="dask", scheduler=client, native=best_name == "native")
                t_dask_cold, t_dask, rd = warm(N, **kw)
                same = max(float(np.nanmax(np.abs(rd.metrics[k] - res.metrics[k])
                                           / np.maximum(1.0, np.abs(res.metrics[k])))) for k in res.metrics)
                t_one = t_nat1 if best_name == "native" else t_vm1
                dask = {"dask_s": t_dask, "dask_cold_s": t_dask_cold, "dask_cases_per_s": N / t_dask,
                        "cluster_start_s": t_start,
                        "parallel_efficiency": t_one / (2 * t_dask),
                        "task_overhead": 1.0 - rd.stats["task_seconds"] / (2 * t_dask),
                        "chunks": rd.stats["chunks"], "dask_max_rel_diff": same}
            finally:
                client.close()
                cluster.close()

    rows = [("camber batch, VM, %d threads (warm)" % default_threads(), t_vm), ("camber batch, VM, 1 thread", t_vm1)]
    if have_cc:
        rows += [("camber batch, C, %d threads (first run)" % default_threads(), t_native_cold),
                 ("camber batch, C, %d threads (warm)" % default_threads(), t_native),
                 ("camber batch, C, 1 thread (warm)", t_nat1)]
    rows += [(f"loop over camber.simulate (timed on {m}, extrapolated)", t_loop)]
    if dask:
        rows += [("Dask LocalCluster, 2 workers x 1 thread (first run)", dask["dask_cold_s"]),
                 ("Dask LocalCluster, 2 workers x 1 thread (warm)", dask["dask_s"])]
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{N} quarter-car cases, {sim.duration:g} s at 1 ms (RK4), bump at 10 m/s, equilibrium start; "
          f"{default_threads()} cores, load average {load:.1f} at the end")
    print(f"{'path':<58}{'time [s]':>10}{'cases/s':>12}")
    for name, tt in rows:
        print(f"{name:<58}{tt:>10.3f}{N / tt:>12.0f}")
    print("batch cases/s at " + ", ".join(f"N={n}: {v:.0f}" for n, v in scaling.items()) + " (linear scaling: flat)")
    print(f"loop vs batch metrics: max relative difference {worst:.2e}")
    if dask:
        print(f"Dask: cluster start {dask['cluster_start_s']:.1f} s (not timed), {dask['chunks']} chunks, parallel "
              f"efficiency {dask['parallel_efficiency']:.2f}, task overhead {100 * dask['task_overhead']:.1f} %, "
              f"max relative difference to the local batch {dask['dask_max_rel_diff']:.1e}")
    out = {"benchmark": "sweep", "cases": N, "camber_s": best, "camber_path": best_name, "baseline_s": t_loop,
           "ratio": t_loop / best, "batch_cases_per_s": N / best, "loop_cases_per_s": loop_rate,
           "vm_s": t_vm, "native_s": t_native, "vm_1thread_s": t_vm1, "native_1thread_s": t_nat1,
           "loop_cases_timed": m, "max_rel_diff_loop": worst,
           "scaling_cases_per_s": {str(k): v for k, v in scaling.items()}, "native_cold_s": t_native_cold,
           "load_average": load, **dask}
    def short(v):
        return (round(v, 6) if abs(v) >= 1e-3 else float(f"{v:.3g}")) if isinstance(v, float) and np.isfinite(v) else v

    print(json.dumps({k: short(v) for k, v in out.items()}))


if __name__ == "__main__":
    sys.exit(main())
