"""Benchmark: MF 6.1 combined slip, camber vs hand-written code, in one process.

(a) bulk: 10^5 points through camber's fastest array path (``CompiledTyre.forces``: NumPy
    generated from the symbolic model with the coefficients folded in) vs a straightforward
    hand-written NumPy implementation of the same equations (``mf61_reference.py``).  Both return
    Fx, Fy, Mx, My, Mz.  For information, the CasADi route (``function.map``) is timed with the
    NumPy -> DM conversion included, since that is what a user's call costs.
(b) latency: one call of the compiled CasADi tyre function from Python (coefficients fixed), vs
    one call of the plain-Python scalar implementation (``math``).  Also shown: the cost per
    evaluation inside a CasADi graph (how a simulator's right-hand side uses it), from a mapped
    call of 1000 points.

    python benchmarks/bench_tire.py [--points N] [--file mf61_example.tir]

Ends with one JSON line; ``ratio`` = hand-written NumPy time / camber time (bulk),
``latency_ratio`` = plain-Python call / CasADi call.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import casadi as ca
import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from mf61_reference import ARRAY, SCALAR, Coefficients, mf61  # noqa: E402

from camber.io.tir import read_tir  # noqa: E402
from camber.tyres import _resolve, tyre  # noqa: E402


def best_of(fn, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=100_000)
    ap.add_argument("--file", default="mf61_example.tir")
    args = ap.parse_args(argv)

    t0 = time.perf_counter()
    tir = read_tir(_resolve(args.file))
    t = tyre(args.file)
    t_build = time.perf_counter() - t0
    c = Coefficients(tir.values_si())
    rng = np.random.default_rng(0)
    n = args.points
    Fz = rng.uniform(0.3, 1.5, n) * c["FNOMIN"]
    kappa = rng.uniform(-0.3, 0.3, n)
    alpha = rng.uniform(-0.3, 0.3, n)
    gamma = rng.uniform(-0.08, 0.08, n)
    vx = rng.uniform(5.0, 40.0, n)
    p = rng.uniform(0.8, 1.2, n) * c["NOMPRES"]

    # (a) bulk --------------------------------------------------------------------------------
    t0 = time.perf_counter()
    t.forces(Fz[:10], kappa[:10], alpha[:10], gamma[:10], vx[:10], p[:10])   # generate the NumPy code
    t_codegen = time.perf_counter() - t0
    camber_s = best_of(lambda: t.forces(Fz, kappa, alpha, gamma, vx, p))
    baseline_s = best_of(lambda: mf61(c, Fz, kappa, alpha, gamma, vx, p, xp=ARRAY))
    ours = t.forces(Fz, kappa, alpha, gamma, vx, p)
    ref = dict(zip(("Fx", "Fy", "Mx", "My", "Mz"), mf61(c, Fz, kappa, alpha, gamma, vx, p, xp=ARRAY)))
    err = max(float(np.max(np.abs(ours[k] - ref[k])) / np.max(np.abs(ref[k]))) for k in ref)

    f = t.function_with_parameters()
    U = np.vstack([Fz, kappa, alpha, gamma, vx, p, np.zeros(n)])
    fmap = f.map(n, "serial")
    t0 = time.perf_counter()
    fmap(U)
    casadi_s = min(time.perf_counter() - t0, best_of(lambda: np.array(fmap(U)), 2))
    t_conv = best_of(lambda: ca.DM(U), 3)

    # (b) latency -----------------------------------------------------------------------------
    u0 = [float(Fz[0]), float(kappa[0]), float(alpha[0]), float(gamma[0]), float(vx[0]), float(p[0]), 0.0]
    u0_dm = ca.DM(u0)
    reps = 20000
    call_s = best_of(lambda: [f(u0_dm) for _ in range(reps)], 3) / reps
    py_s = best_of(lambda: [mf61(c, *u0[:6], xp=SCALAR) for _ in range(reps // 4)], 3) / (reps // 4)
    m1000 = f.map(1000)
    U1000 = ca.DM(U[:, :1000])
    graph_s = best_of(lambda: m1000(U1000), 5) / 1000
    scal = mf61(c, *u0[:6], xp=SCALAR)
    cas = np.array(f(u0_dm)).ravel()[:5]
    lat_err = float(np.max(np.abs(np.array(scal) - cas) / (np.abs(np.array(scal)) + 1e-9)))

    ratio = baseline_s / camber_s
    latency_ratio = py_s / call_s
    print(f"MF 6.1 combined slip, {args.file} ({t.model.options.get('version')}), {n} points")
    print(f"  build: read .tir + symbolic model {t_build:.3f} s; NumPy code generation {t_codegen:.3f} s (once per tyre)")
    print(f"  {'(a) bulk, all of Fx Fy Mx My Mz':<52}{'time [s]':>10}{'per point':>12}")
    print(f"  {'camber forces() (NumPy from the symbolic model)':<52}{camber_s:>10.4f}{camber_s / n * 1e9:>10.0f} ns")
    print(f"  {'hand-written NumPy (baseline)':<52}{baseline_s:>10.4f}{baseline_s / n * 1e9:>10.0f} ns")
    print(f"  {'CasADi map incl. NumPy->DM conversion':<52}{casadi_s:>10.4f}{casadi_s / n * 1e9:>10.0f} ns"
          f"   (conversion alone {t_conv:.4f} s)")
    print(f"  ratio (baseline / camber) = {ratio:.2f}; max relative difference {err:.1e}")
    print(f"  {'(b) latency, one point':<52}{'time':>10}")
    print(f"  {'CasADi tyre Function call from Python':<52}{call_s * 1e6:>8.2f} us")
    print(f"  {'plain-Python scalar implementation (math)':<52}{py_s * 1e6:>8.2f} us")
    print(f"  {'inside a CasADi graph (mapped, per evaluation)':<52}{graph_s * 1e6:>8.3f} us")
    print(f"  latency_ratio (Python / CasADi call) = {latency_ratio:.1f}; in-graph speed-up {py_s / graph_s:.0f}x; "
          f"max relative difference {lat_err:.1e}")
    print(json.dumps({"benchmark": "tire_mf61_combined", "points": n, "camber_s": round(camber_s, 5),
                      "baseline_s": round(baseline_s, 5), "ratio": round(ratio, 3),
                      "casadi_map_s": round(casadi_s, 5), "latency_camber_us": round(call_s * 1e6, 3),
                      "latency_baseline_us": round(py_s * 1e6, 3), "latency_ratio": round(latency_ratio, 2),
                      "in_graph_us": round(graph_s * 1e6, 4), "in_graph_ratio": round(py_s / graph_s, 1), "max_rel_diff": err}))


if __name__ == "__main__":
    main()
