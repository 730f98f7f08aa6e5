#!/usr/bin/env python
"""Benchmark: camber's compiled RK4 simulation against a NumPy right-hand side in SciPy.

For the quarter car and the half car this measures

* derivation time: ``camber.symbolic.vehicles.build(name)`` (SymPy, first build in the process);
* compile time: ``camber.codegen.compiled.compile_model(model)`` called directly (no disk cache);
* simulated seconds per wall-clock second on an ISO 8608 class-C random road at 20 m/s (the half
  car's rear wheel sees the front profile delayed by the wheelbase (a + b) / v) for

  - camber: ``simulate(cm, t, inputs, method='rk4')`` at a fixed step h (default 1 ms, 30 s);
    median of three calls after a warm-up call.  The warm-up (first call on the compiled model)
    is reported on its own line: it also builds the ``mapaccum`` trajectory Function for this
    number of steps, which ``simulate`` may keep for later calls.  The parts (building that
    Function, the integration call itself) are also timed on their own;
  - baseline: ``scipy.integrate.solve_ivp`` (RK45) on the right-hand side a capable user writes
    from the same symbolic model: ``sympy.lambdify`` of M and f (``modules='numpy', cse=True``),
    ``numpy.linalg.solve(M, f)`` per call, the same road ``TimeInput`` evaluated per call;
  - an apples-to-apples fixed-step RK4 loop in Python/NumPy on the same right-hand side, with the
    same input sampling as camber (start, middle and end of each step), over the first
    ``--rk4-seconds`` of the horizon (a fixed step costs the same wherever it is taken, so its
    rate extrapolates; its states must agree with camber's to rounding).

Accuracy: both runs start from the same static equilibrium and are compared on the body
displacement against a reference, camber's RK4 with h/8 (converged to ~1e-13 m here).  The
default ``rtol = 1e-6`` (atol = rtol/100) leaves solve_ivp somewhat *less* accurate than camber's
1 ms RK4 (the table shows both errors), so the reported ratio errs in the baseline's favour;
matching camber's error needs about rtol = 1e-7, which roughly doubles the baseline time.

Derivation and compile times are reported separately and are not part of the simulation times.
Ends with one line of JSON (see /work/shared/DESIGN.md, "Benchmarks").

Usage::

    python benchmarks/bench_simulate.py            # 30 s horizon, about a minute on 2 cores
    python benchmarks/bench_simulate.py --quick    # 10 s horizon, about 20 s
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import sys
import tempfile
import time

_OWN_CACHE = None
if not os.environ.get("CAMBER_CACHE_DIR"):
    _OWN_CACHE = tempfile.mkdtemp(prefix="camber-bench-cache-")
    os.environ["CAMBER_CACHE_DIR"] = _OWN_CACHE

import numpy as np  # noqa: E402
import sympy as sp  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from camber.codegen import road  # noqa: E402
from camber.codegen.compiled import compile_model  # noqa: E402
from camber.codegen.integrators import trajectory_function  # noqa: E402
from camber.codegen.simulate import simulate  # noqa: E402
from camber.symbolic.vehicles import build  # noqa: E402

MODELS = ("quarter_car", "half_car")
SPEED = 20.0          # [m/s]
ROAD_CLASS = "C"
ROAD_SEED = 1


def road_inputs(model, profile, v):
    """{input name: TimeInput} for the road inputs of ``model`` (other inputs stay zero)."""
    if model.name == "quarter_car":
        return {"z_r": profile.at_speed(v)}
    if model.name == "half_car":
        p = dict(zip(model.parameter_names, model.parameter_values()))
        wheelbase = p["a"] + p["b"]
        return {"z_rf": profile.at_speed(v), "z_rr": profile.at_speed(v, offset=-wheelbase)}
    raise ValueError(model.name)


def numpy_rhs(model, inputs):
    """The baseline right-hand side: lambdified M, f (and q') with a NumPy solve per call.

    Returns ``(rhs_t, rhs_w)``: ``rhs_t(t, x)`` evaluates the road itself (for solve_ivp) and
    ``rhs_w(x, w)`` takes the input vector (for the fixed-step loop).
    """
    args = model.states + model.inputs + model.parameter_symbols
    M_fn = sp.lambdify(args, model.mass_matrix, modules="numpy", cse=True)
    f_fn = sp.lambdify(args, model.forcing, modules="numpy", cse=True)
    p = [float(v) for v in model.parameter_values()]
    nq = len(model.coordinates)
    identity_kinematics = list(model.kinematics) == list(model.speeds)
    q_fn = None if identity_kinematics else sp.lambdify(args, model.kinematics, modules="numpy", cse=True)
    zero = lambda t: 0.0  # noqa: E731
    fns = [inputs.get(n, zero) for n in model.input_names]

    def rhs_w(x, w):
        a = (*x, *w, *p)
        acc = np.linalg.solve(M_fn(*a), f_fn(*a)).ravel()
        qdot = x[nq:] if identity_kinematics else np.asarray(q_fn(*a), float).ravel()
        return np.concatenate([qdot, acc])

    def rhs_t(t, x):
        return rhs_w(x, [float(fn(t)) for fn in fns])

    return rhs_t, rhs_w


def input_matrix(model, inputs, times):
    out = np.zeros((len(model.inputs), times.size))
    for i, n in enumerate(model.input_names):
        if n in inputs:
            out[i] = inputs[n](times)
    return out


def rk4_loop(rhs_w, x0, h, n, W0, Wm, W1):
    """Classical RK4 in Python/NumPy, inputs at start, middle and end of each step."""
    X = np.empty((n + 1, x0.size))
    X[0] = x = np.asarray(x0, float)
    for k in range(n):
        um = Wm[:, k]
        k1 = rhs_w(x, W0[:, k])
        k2 = rhs_w(x + h / 2 * k1, um)
        k3 = rhs_w(x + h / 2 * k2, um)
        k4 = rhs_w(x + h * k3, W1[:, k])
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        X[k + 1] = x
    return X


def bench_model(name, horizon, h, rtol, rk4_seconds, profile, log):
    row = {"model": name}
    t0 = time.perf_counter()
    model = build(name)
    row["derive_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    cm = compile_model(model)
    row["compile_s"] = time.perf_counter() - t0
    row["n_states"] = cm.n_states
    row["rhs_instructions"] = cm.info.get("rhs_instructions")

    inputs = road_inputs(model, profile, SPEED)
    n = int(round(horizon / h))
    t = h * np.arange(n + 1)
    w0 = input_matrix(model, inputs, np.array([0.0]))[:, 0]
    x0 = cm.static_equilibrium(w0)
    body = cm.state_names[0]

    # --- camber ----------------------------------------------------------------------------------
    log(f"  {name}: camber rk4 ...")
    t1 = time.perf_counter()
    simulate(cm, t, inputs, x0=x0, method="rk4")                     # warm-up (reported apart)
    row["camber_first_s"] = time.perf_counter() - t1
    times, res = [], None
    for _ in range(3):
        t1 = time.perf_counter()
        res = simulate(cm, t, inputs, x0=x0, method="rk4")
        times.append(time.perf_counter() - t1)
    row["camber_s"] = statistics.median(times)
    z_cam = res[body]

    # its parts: the mapaccum trajectory Function (rebuilt by every simulate call) and the call
    t1 = time.perf_counter()
    traj = trajectory_function(cm, "rk4", n)
    row["camber_build_traj_s"] = time.perf_counter() - t1
    W0 = input_matrix(model, inputs, t[:-1])
    Wm = input_matrix(model, inputs, t[:-1] + h / 2)
    W1 = input_matrix(model, inputs, t[1:])
    p = cm.parameter_vector()
    traj(x0, W0, Wm, W1, p, h)
    t1 = time.perf_counter()
    traj(x0, W0, Wm, W1, p, h)
    row["camber_integrate_s"] = time.perf_counter() - t1

    # reference: camber RK4 at h/8
    ref = simulate(cm, t, inputs, x0=x0, method="rk4", substeps=8)[body]
    row["camber_err"] = float(np.max(np.abs(z_cam - ref)))
    row["body_std"] = float(np.std(ref))

    # --- baseline: solve_ivp RK45 on the lambdified NumPy right-hand side -----------------------
    rhs_t, rhs_w = numpy_rhs(model, inputs)
    atol = rtol * 1e-2
    solve_ivp(rhs_t, (0.0, 0.05), x0, method="RK45", rtol=rtol, atol=atol)  # warm-up (excluded)
    log(f"  {name}: solve_ivp RK45 rtol={rtol:g} ...")
    t1 = time.perf_counter()
    sol = solve_ivp(rhs_t, (0.0, t[-1]), x0, method="RK45", rtol=rtol, atol=atol, t_eval=t)
    row["baseline_s"] = time.perf_counter() - t1
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed on {name}: {sol.message}")
    row["baseline_nfev"] = int(sol.nfev)
    row["baseline_err"] = float(np.max(np.abs(sol.y[0] - ref)))
    row["baseline_vs_camber"] = float(np.max(np.abs(sol.y[0] - z_cam)))

    # --- fixed-step RK4 loop in Python/NumPy over the first rk4_seconds -------------------------
    m = min(n, int(round(rk4_seconds / h)))
    log(f"  {name}: NumPy RK4 loop over {m * h:g} s ...")
    rk4_loop(rhs_w, x0, h, min(m, 50), W0, Wm, W1)                    # warm-up (excluded)
    t1 = time.perf_counter()
    X = rk4_loop(rhs_w, x0, h, m, W0, Wm, W1)
    row["rk4_loop_s"] = time.perf_counter() - t1
    row["rk4_loop_sim"] = m * h
    row["rk4_loop_vs_camber"] = float(np.max(np.abs(X[:, 0] - z_cam[: m + 1])))

    sim = t[-1]
    row["camber_sim_s_per_s"] = sim / row["camber_s"]
    row["camber_integrate_sim_s_per_s"] = sim / row["camber_integrate_s"]
    row["baseline_sim_s_per_s"] = sim / row["baseline_s"]
    row["rk4_loop_sim_s_per_s"] = row["rk4_loop_sim"] / row["rk4_loop_s"]
    row["ratio"] = row["baseline_s"] / row["camber_s"]
    row["ratio_first"] = row["baseline_s"] / row["camber_first_s"]
    row["rk4_loop_ratio"] = row["camber_sim_s_per_s"] / row["rk4_loop_sim_s_per_s"]
    return row


def print_table(r, horizon, h, rtol, profile):
    def line(label, wall, rate, speedup, err):
        print(f"  {label:<44}{wall:>10}{rate:>12}{speedup:>10}{err:>14}")

    print()
    print(f"{r['model']}: {r['n_states']} states, {horizon:g} s at {SPEED:g} m/s on ISO 8608 class "
          f"{ROAD_CLASS} (seed {ROAD_SEED}), rk4 h = {h * 1e3:g} ms; rhs {r['rhs_instructions']} "
          f"CasADi instructions")
    print(f"  {'derivation: build(' + repr(r['model']) + ')':<44}{r['derive_s']:>10.3f} s")
    print(f"  {'compile: compile_model (no disk cache)':<44}{r['compile_s']:>10.3f} s")
    print(f"  body displacement std {r['body_std'] * 1e3:.2f} mm; errors are max |z - z_ref| "
          f"against camber rk4 at h/8")
    line("", "wall [s]", "sim s/s", "camber x", "max err [m]")
    line("camber simulate(method='rk4')", f"{r['camber_s']:.3f}", f"{r['camber_sim_s_per_s']:.0f}",
         "1.0", f"{r['camber_err']:.1e}")
    line("camber simulate, first call on this model", f"{r['camber_first_s']:.3f}",
         f"{horizon / r['camber_first_s']:.0f}", f"{r['ratio_first']:.0f}", "")
    line("  part: build mapaccum trajectory Function", f"{r['camber_build_traj_s']:.3f}", "", "", "")
    line("  part: integration call alone", f"{r['camber_integrate_s']:.3f}",
         f"{r['camber_integrate_sim_s_per_s']:.0f}", "", "")
    line(f"scipy solve_ivp RK45 rtol={rtol:g} ({r['baseline_nfev']} fev)", f"{r['baseline_s']:.2f}",
         f"{r['baseline_sim_s_per_s']:.2f}", f"{r['ratio']:.0f}", f"{r['baseline_err']:.1e}")
    line(f"Python/NumPy RK4 loop, first {r['rk4_loop_sim']:g} s", f"{r['rk4_loop_s']:.2f}",
         f"{r['rk4_loop_sim_s_per_s']:.2f}", f"{r['rk4_loop_ratio']:.0f}", "= camber")
    print(f"  max |solve_ivp - camber| = {r['baseline_vs_camber']:.1e} m; "
          f"max |NumPy RK4 - camber| = {r['rk4_loop_vs_camber']:.1e} m")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="10 s horizon, 2 s RK4 loop")
    ap.add_argument("--horizon", type=float, help="simulated seconds (default 30, --quick 10)")
    ap.add_argument("--step", type=float, default=1e-3, help="camber/RK4 step h [s] (default 1e-3)")
    ap.add_argument("--rtol", type=float, default=1e-6, help="solve_ivp rtol (atol = rtol/100)")
    ap.add_argument("--rk4-seconds", type=float, help="horizon of the Python RK4 loop (default 10, --quick 2)")
    args = ap.parse_args(argv)
    horizon = args.horizon or (10.0 if args.quick else 30.0)
    rk4_seconds = args.rk4_seconds or (2.0 if args.quick else 10.0)
    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731

    start = time.perf_counter()
    length = max(500.0, SPEED * horizon + 10.0)
    profile = road.iso8608(ROAD_CLASS, length=length, seed=ROAD_SEED)
    rows = {}
    try:
        for name in MODELS:
            rows[name] = bench_model(name, horizon, args.step, args.rtol, rk4_seconds, profile, log)
    finally:
        if _OWN_CACHE:
            shutil.rmtree(_OWN_CACHE, ignore_errors=True)
    print("bench_simulate: camber vs scipy solve_ivp on lambdified NumPy M, f "
          "(derivation and compile reported separately; headline times exclude warm-ups, "
          "camber median of 3)")
    for name in MODELS:
        print_table(rows[name], horizon, args.step, args.rtol, profile)
    total = time.perf_counter() - start
    print(f"\ntotal benchmark wall time {total:.1f} s")

    half = rows["half_car"]
    out = {"benchmark": "simulate", "camber_s": round(half["camber_s"], 4),
           "camber_first_call_s": round(half["camber_first_s"], 4),
           "baseline_s": round(half["baseline_s"], 3), "ratio": round(half["ratio"], 1),
           "derive_s": round(half["derive_s"], 4), "compile_s": round(half["compile_s"], 4),
           "camber_sim_s_per_s": round(half["camber_sim_s_per_s"], 1),
           "baseline_sim_s_per_s": round(half["baseline_sim_s_per_s"], 3),
           "horizon_s": horizon, "step_s": args.step, "rtol": args.rtol}
    for name, r in rows.items():
        out.update({f"{name}_ratio": round(r["ratio"], 1),
                    f"{name}_derive_s": round(r["derive_s"], 4),
                    f"{name}_compile_s": round(r["compile_s"], 4),
                    f"{name}_camber_s": round(r["camber_s"], 4),
                    f"{name}_camber_first_call_s": round(r["camber_first_s"], 4),
                    f"{name}_ratio_first_call": round(r["ratio_first"], 1),
                    f"{name}_baseline_s": round(r["baseline_s"], 3),
                    f"{name}_camber_sim_s_per_s": round(r["camber_sim_s_per_s"], 1),
                    f"{name}_baseline_sim_s_per_s": round(r["baseline_sim_s_per_s"], 3),
                    f"{name}_rk4_loop_ratio": round(r["rk4_loop_ratio"], 1),
                    f"{name}_camber_err": float(f"{r['camber_err']:.3g}"),
                    f"{name}_baseline_err": float(f"{r['baseline_err']:.3g}"),
                    f"{name}_baseline_vs_camber": float(f"{r['baseline_vs_camber']:.3g}")})
    print(json.dumps(out))


if __name__ == "__main__":
    main()
