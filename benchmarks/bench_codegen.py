"""Benchmark: generated C vs CasADi's virtual machine vs SciPy, on the largest bundled model.

Simulated seconds per wall-clock second of the half car on an ISO 8608 class C road at 20 m/s,
RK4 at h = 1 ms:

(a) the shared library built from camber's generated C (``compile_shared``: the whole lifted
    trajectory is one native call);
(b) the same lifted trajectory in CasADi's virtual machine;
(c) SciPy ``solve_ivp`` (RK45, rtol 1e-6) on a NumPy right-hand side (lambdified M and f,
    ``numpy.linalg.solve`` per call), over a shorter horizon (its rate is per simulated second).

Only the integration call is timed for (a) and (b) (inputs prepared beforehand, the same for
both); code generation, compile time and the size of the generated code are reported
separately.  Ends with one JSON line; ``ratio`` = native rate / VM rate.

    python benchmarks/bench_codegen.py [--horizon 30]
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("CAMBER_CACHE_DIR", tempfile.mkdtemp(prefix="camber-bench-"))

import camber  # noqa: E402
from camber.codegen.export import compile_shared, export_c  # noqa: E402
from camber.codegen.integrators import trajectory_function  # noqa: E402


def best_of(fn, repeat=3):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--horizon", type=float, default=30.0)
    ap.add_argument("--scipy-horizon", type=float, default=3.0)
    args = ap.parse_args(argv)
    h = 1e-3
    n = int(round(args.horizon / h))
    cm, _ = camber.compiled("half_car")
    inputs, _ = camber.maneuver_inputs(cm, "random-road", 20.0, args.horizon)
    t = np.arange(n + 1) * h
    U = np.vstack([inputs[k](t) for k in cm.input_names])
    Umid = np.vstack([inputs[k](t[:-1] + h / 2) for k in cm.input_names])
    x0 = cm.static_equilibrium()
    p = cm.defaults

    t0 = time.perf_counter()
    native = compile_shared(cm)
    t_native_lib = time.perf_counter() - t0
    vm_traj = trajectory_function(cm, "rk4", n)
    t0 = time.perf_counter()
    nat_traj = trajectory_function(native, "rk4", n)     # generates C of the lifted trajectory and compiles it
    t_compile = time.perf_counter() - t0
    args_ = (x0, U[:, :-1], Umid, U[:, 1:], p, h)
    X_vm = np.array(vm_traj(*args_))
    X_nat = np.array(nat_traj(*args_))
    vm_s = best_of(lambda: vm_traj(*args_))
    nat_s = best_of(lambda: nat_traj(*args_))
    diff = float(np.max(np.abs(X_vm - X_nat)))

    # (c) SciPy on NumPy
    import sympy as sp
    from scipy.integrate import solve_ivp

    model = camber.model("half_car")
    args_sym = model.states + model.inputs + model.parameter_symbols
    Mf = sp.lambdify(args_sym, [model.mass_matrix, model.forcing], "numpy", cse=True)
    nq = len(model.coordinates)

    def rhs(tt, x):
        w = [inputs[k](tt) for k in cm.input_names]
        M, f = Mf(*x, *[float(v) for v in w], *p)
        return np.concatenate([x[nq:], np.linalg.solve(np.asarray(M, float), np.asarray(f, float).ravel())])

    t0 = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, args.scipy_horizon), x0, rtol=1e-6, atol=1e-8, t_eval=t[t <= args.scipy_horizon])
    scipy_s = time.perf_counter() - t0
    k = sol.y.shape[1]   # sol samples t[0..k-1]; X_vm column j is the state after step j + 1 (t[j + 1])
    scipy_err = float(np.max(np.abs(sol.y[0][1:] - X_vm[0, : k - 1])))

    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        files = export_c(cm, d, inputs=U[:, :1001], t=t[:1001])
        t_gen = time.perf_counter() - t0
        size = sum(Path(f).stat().st_size for f in files)
        lines = sum(Path(f).read_text().count("\n") for f in files if f.suffix in (".c", ".h"))
        import subprocess

        t0 = time.perf_counter()
        subprocess.run(["make", "-s", "-C", d], check=True, capture_output=True)
        t_make = time.perf_counter() - t0

    rate = lambda s, horizon: horizon / s
    r_nat, r_vm, r_sp = rate(nat_s, args.horizon), rate(vm_s, args.horizon), rate(scipy_s, args.scipy_horizon)
    print(f"half car ({cm.n_states} states), ISO 8608 class C at 20 m/s, RK4 h = {h:g} s, {args.horizon:g} s simulated")
    print(f"  {'':<52}{'wall [s]':>10}{'sim s / s':>12}")
    print(f"  {'(a) native: generated C of the lifted trajectory':<52}{nat_s:>10.4f}{r_nat:>12.0f}")
    print(f"  {'(b) CasADi virtual machine, same trajectory':<52}{vm_s:>10.4f}{r_vm:>12.0f}")
    print(f"  {'(c) SciPy solve_ivp RK45 on NumPy (' + format(args.scipy_horizon, 'g') + ' s simulated)':<52}{scipy_s:>10.4f}{r_sp:>12.1f}")
    print(f"  native vs VM: max |dX| = {diff:.1e}; SciPy vs camber body height: max |dz| = {scipy_err:.1e} m")
    print(f"  ratio native/VM = {r_nat / r_vm:.1f}; native/SciPy = {r_nat / r_sp:.0f}")
    print(f"  exported project: {len(files)} files, {size / 1024:.0f} KiB, {lines} lines of C; generated in {t_gen:.2f} s, "
          f"make in {t_make:.2f} s; model library {t_native_lib:.2f} s, trajectory library {t_compile:.2f} s (first build)")
    print(json.dumps({"benchmark": "codegen", "model": "half_car", "camber_s": round(nat_s, 5), "baseline_s": round(vm_s, 5),
                      "ratio": round(r_nat / r_vm, 2), "native_sim_s_per_s": round(r_nat, 1), "vm_sim_s_per_s": round(r_vm, 1),
                      "scipy_sim_s_per_s": round(r_sp, 2), "ratio_native_scipy": round(r_nat / r_sp, 1),
                      "code_kib": round(size / 1024, 1), "c_lines": lines, "make_s": round(t_make, 2),
                      "trajectory_compile_s": round(t_compile, 2), "max_abs_diff_native_vm": diff}))


if __name__ == "__main__":
    main()
