"""Benchmark: MF 6.1 pure lateral force (Fy0) coefficient fit, camber vs SciPy, in one process.

Data: generated with the hand-written MF 6.1 of ``mf61_reference.py`` from ``mf61_example.tir``
(the truth) at loads (0.5, 1.0, 1.5) x FNOMIN, cambers (0, 2, 4) deg, alpha uniformly spaced over
+-12 deg, kappa = 0, vx = LONGVL, p = NOMPRES, with 1 % Gaussian noise on Fy (sigma = 0.01 |Fy|,
seeded); once at about 2*10^3 points and once at about 5*10^4 points (test-rig scale).
Start: the truth with PCY1 PDY1 PDY2 PKY1 PKY2 PKY4 PEY1 PEY2 PHY1 PVY1 multiplied by 1.2.

camber: ``fit_tyre(data, 'mf61', 'fy0', start=start)`` (Levenberg-Marquardt on exact Jacobians,
tolerance 1e-10).  First call: timed in a fresh Python process (a subprocess of this script, data
built before the clock starts), twice: with an empty disk cache (SymPy model, CasADi residual and
AD, staged NumPy code all built) and again with the cache that run filled (a repeated command).
A third fresh process uses a cache filled by a fit with another start file (every value other than 0
and 1 scaled by 1.03, i.e. another tyre with the same .tir keys): the generated code depends only on
the keys and the zero/one/sign pattern of the values, so it is reused.
Warm: the best of repeated calls in this process (also with the chunks on os.cpu_count() threads,
``residuals.THREADS = True``, for information).  ``solver='ipopt'`` (IPOPT on the same NumPy
residual/Jacobian through callbacks, Gauss-Newton Hessian) is timed warm at 5*10^4 points.

Baselines: ``scipy.optimize.least_squares(method='lm')`` (MINPACK) with ``x_scale='jac'`` and
ftol = xtol = gtol = 1e-10, fitting exactly the coefficients camber fits (``stage.fitted``):
(1) the reference: finite-difference Jacobian on a hand-written vectorised NumPy Fy0 (below);
(2) the same optimiser given camber's exact residual and Jacobian (``ModelResidual.evaluate``), which
separates the optimiser from the derivatives.  Each time is the whole least_squares call.
``method='trf'`` is available for information (``--trf``).

    python benchmarks/bench_fit.py [--points 50000] [--points-small 2000] [--trf] [--no-ipopt]

Ends with one JSON line; ``ratio`` = baseline_s / camber_s (first call in a fresh process, empty
cache) at the large size; ``ratio_warm``, ``ratio_cached_first`` and the small-size ratios likewise.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

_TMP_CACHE = None
if "CAMBER_CACHE_DIR" not in os.environ:
    _TMP_CACHE = tempfile.mkdtemp(prefix="camber_bench_fit_")
    os.environ["CAMBER_CACHE_DIR"] = _TMP_CACHE

import sympy  # noqa: E402
from scipy.optimize import least_squares  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from mf61_reference import ARRAY, Coefficients, mf61  # noqa: E402

import camber.ocp.fitting.fit as fit_module  # noqa: E402
import camber.ocp.fitting.residuals as residuals_module  # noqa: E402
from camber.io.tir import read_tir  # noqa: E402
from camber.ocp.fitting import TyreData, fit_tyre  # noqa: E402
from camber.ocp.fitting.residuals import ModelResidual  # noqa: E402
from camber.tyres import _resolve  # noqa: E402

PERTURBED = ("PCY1", "PDY1", "PDY2", "PKY1", "PKY2", "PKY4", "PEY1", "PEY2", "PHY1", "PVY1")
LOADS = (0.5, 1.0, 1.5)      # x FNOMIN
CAMBERS = (0.0, 2.0, 4.0)    # deg
ALPHA_MAX = 12.0             # deg
TOL = 1e-10


# --- the baseline model: MF 6.1 Fy0, hand-written, vectorised NumPy ---------------------------------
def fy0(c, Fz, alpha, gamma, p):
    """MF 6.1 pure lateral force Fy0 (Pacejka 2012, 4.E19-4.E30) as in
    ``camber.symbolic.tyres.magic_formula.equations.fy0``: signed epsilons in By and Kya', whole SHy
    and SVy scaled by the low-speed factor, which is 1 here (|vx| > VXLOW); no limits, A_mu = 1."""
    eps = 1e-6
    Fz0p = c["FNOMIN"] * c["LFZO"]
    dfz = (Fz - Fz0p) / Fz0p
    dpi = (p - c["NOMPRES"]) / c["NOMPRES"]
    g = gamma
    g2 = g * g
    Cy = c["PCY1"] * c["LCY"]
    muy = ((c["PDY1"] + c["PDY2"] * dfz) * (1 + c["PPY3"] * dpi + c["PPY4"] * dpi**2)
           * (1 - c["PDY3"] * g2) * c["LMUY"])
    Dy = muy * Fz
    Kya = (c["PKY1"] * Fz0p * (1 + c["PPY1"] * dpi) * (1 - c["PKY3"] * np.abs(g))
           * np.sin(c["PKY4"] * np.arctan((Fz / Fz0p) / ((c["PKY2"] + c["PKY5"] * g2) * (1 + c["PPY2"] * dpi))))
           * c["LKY"])
    SVyg = Fz * (c["PVY3"] + c["PVY4"] * dfz) * g * c["LKYC"] * c["LMUY"]
    SVy = Fz * (c["PVY1"] + c["PVY2"] * dfz) * c["LVY"] * c["LMUY"] + SVyg
    Kyg0 = Fz * (c["PKY6"] + c["PKY7"] * dfz) * (1 + c["PPY5"] * dpi) * c["LKYC"]
    Kya_p = Kya + eps * np.where(Kya >= 0, 1.0, -1.0)
    SHy = (c["PHY1"] + c["PHY2"] * dfz) * c["LHY"] + (Kyg0 * g - SVyg) / Kya_p
    ay = alpha + SHy
    Ey = (c["PEY1"] + c["PEY2"] * dfz) * (1 + c["PEY5"] * g2 - (c["PEY3"] + c["PEY4"] * g) * np.sign(ay)) * c["LEY"]
    By = Kya / (Cy * Dy + eps * np.where(Dy >= 0, 1.0, -1.0))
    Bx = By * ay
    return Dy * np.sin(Cy * np.arctan(Bx - Ey * (Bx - np.arctan(Bx)))) + SVy


def make_data(truth: Coefficients, points: int, seed: int = 0):
    """Load x camber x alpha grid (kappa = 0) with Fy from mf61_reference plus 1 % noise."""
    n_alpha = -(-points // (len(LOADS) * len(CAMBERS)))
    alpha = np.radians(np.linspace(-ALPHA_MAX, ALPHA_MAX, n_alpha))
    Fz, gamma, alpha = (np.ravel(a) for a in np.meshgrid(np.array(LOADS) * truth["FNOMIN"], np.radians(CAMBERS),
                                                         alpha, indexing="ij"))
    n = Fz.size
    kappa = np.zeros(n)
    vx = np.full(n, truth["LONGVL"])
    p = np.full(n, truth["NOMPRES"])
    Fy_true = mf61(truth, Fz, kappa, alpha, gamma, vx, p, xp=ARRAY)[1]
    Fy = Fy_true + 0.01 * np.abs(Fy_true) * np.random.default_rng(seed).standard_normal(n)
    data = TyreData({"Fz": Fz, "kappa": kappa, "alpha": alpha, "gamma": gamma, "vx": vx, "p": p}, {"Fy": Fy},
                    source=f"mf61_example.tir, {n} points")
    return data, Fy_true


def camber_fit(data, start, solver="lm", fresh=False):
    if fresh:
        sympy.core.cache.clear_cache()
    t0 = time.perf_counter()
    res = fit_tyre(data, "mf61", "fy0", start=start, solver=solver, verbose=False)
    return time.perf_counter() - t0, res


def scipy_fit(data, start, names, method="lm", bounds=None):
    """The whole least_squares call; counts every Fy0 evaluation (finite differences included)."""
    c = Coefficients(start)
    Fz, alpha, gamma, p = (data.inputs[k] for k in ("Fz", "alpha", "gamma", "p"))
    y = data.outputs["Fy"]
    calls = [0]

    def residual(x):
        calls[0] += 1
        c.update(zip(names, x.tolist()))
        return fy0(c, Fz, alpha, gamma, p) - y

    x0 = np.array([start[k] for k in names])
    kw = dict(method=method, x_scale="jac", ftol=TOL, xtol=TOL, gtol=TOL)
    if method != "lm" and bounds is not None:
        kw["bounds"] = bounds
    t0 = time.perf_counter()
    sol = least_squares(residual, x0, **kw)
    seconds = time.perf_counter() - t0
    rmse = float(np.sqrt(np.mean(sol.fun ** 2)))
    return seconds, sol, rmse, calls[0]


def scipy_exact(data, start, result, truth_values):
    """least_squares(method='lm') with camber's residual and exact Jacobian (staged NumPy)."""
    from camber.symbolic.tyres import magic_formula

    st = result.stage("fy0")
    values = dict(result.values)
    values.update({k: start[k] for k in st.fitted})
    model = magic_formula(values, "mf61", combined=False, name="mf61", where="bench", forces_only=True)
    res = ModelResidual(model, "Fy0", st.fitted, values)
    U = data.input_matrix(values["LONGVL"], values["NOMPRES"])
    y = data.outputs["Fy"]
    x0 = np.array([start[k] for k in st.fitted])
    calls = [0, 0]

    def fun(x):
        calls[0] += 1
        return res.evaluate(U, x, jacobian=False) - y

    def jac(x):
        calls[1] += 1
        return res.evaluate(U, x)[1]

    t0 = time.perf_counter()
    sol = least_squares(fun, x0, jac=jac, method="lm", x_scale="jac", ftol=TOL, xtol=TOL, gtol=TOL)
    seconds = time.perf_counter() - t0
    return seconds, sol, float(np.sqrt(np.mean(sol.fun ** 2))), calls


def first_call_subprocess(points: int, cache: str, solver: str = "lm", other: bool = False) -> dict:
    """Time the first fit_tyre call of a fresh Python process (imports and data outside the clock);
    ``other``: with another start file (every value other than 0 and 1 x 1.03, as a different tyre
    of the same .tir layout), to fill the cache that a later call then uses."""
    import subprocess

    env = dict(os.environ, CAMBER_CACHE_DIR=cache)
    out = subprocess.run([sys.executable, __file__, "--first-call", str(points), "--solver", solver]
                         + (["--other"] if other else []),
                         capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _first_call_child(points: int, solver: str, other: bool = False) -> None:
    truth = Coefficients(read_tir(_resolve("mf61_example.tir")).values_si())
    start = dict(truth)
    for k in PERTURBED:
        start[k] = 1.2 * truth[k]
    if other:
        start = {k: v if v in (0.0, 1.0) else 1.03 * v for k, v in start.items()}
    data, _ = make_data(truth, points, seed=0 if points > 10_000 else 1)
    t0 = time.perf_counter()
    res = fit_tyre(data, "mf61", "fy0", start=start, solver=solver, verbose=False)
    seconds = time.perf_counter() - t0
    st = res.stage("fy0")
    print(json.dumps({"seconds": seconds, "rmse": st.rmse, "iterations": st.iterations,
                      "evaluations": st.evaluations, "jacobian_evaluations": st.jacobian_evaluations}))


def rmse_numpy(data, values, names, start):
    c = Coefficients(start)
    c.update({k: values[k] for k in names})
    r = fy0(c, *(data.inputs[k] for k in ("Fz", "alpha", "gamma", "p"))) - data.outputs["Fy"]
    return float(np.sqrt(np.mean(r ** 2)))


def phase_profile(data, start):
    """One warm camber call with perf_counter around the phases of fit_tyre (wrappers installed in
    this process only, removed afterwards)."""
    times: dict = {}
    state = {"in_lm": False}

    def timed(name, fn):
        def wrapper(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                times[name] = times.get(name, 0.0) + time.perf_counter() - t0
                times[name + "#"] = times.get(name + "#", 0) + 1
        return wrapper

    originals = {n: getattr(fit_module, n) for n in ("magic_formula", "ModelResidual", "determined_from_gram",
                                                     "solve_least_squares", "confidence_intervals_gram",
                                                     "group_errors")}
    orig_eval = ModelResidual.evaluate
    orig_normal = ModelResidual.normal
    lm = originals["solve_least_squares"]

    def lm_wrapped(*a, **k):
        state["in_lm"] = True
        try:
            return lm(*a, **k)
        finally:
            state["in_lm"] = False

    def eval_wrapped(self, *a, **k):
        key = "evaluate in LM" if state["in_lm"] else "evaluate outside LM"
        return timed(key, orig_eval)(self, *a, **k)

    try:
        for n, f in originals.items():
            setattr(fit_module, n, timed(n, lm_wrapped if n == "solve_least_squares" else f))
        ModelResidual.evaluate = eval_wrapped
        ModelResidual.normal = lambda self, *a, **k: timed(
            "normal in LM" if state["in_lm"] else "normal outside LM", orig_normal)(self, *a, **k)
        seconds, res = camber_fit(data, start)
    finally:
        for n, f in originals.items():
            setattr(fit_module, n, f)
        ModelResidual.evaluate = orig_eval
        ModelResidual.normal = orig_normal
    return seconds, times, res


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=50_000)
    ap.add_argument("--points-small", type=int, default=2_000)
    ap.add_argument("--file", default="mf61_example.tir")
    ap.add_argument("--trf", action="store_true", help="also run method='trf' (informational; about 20 s per size)")
    ap.add_argument("--no-ipopt", action="store_true", help="skip solver='ipopt'")
    ap.add_argument("--first-call", type=int, help=argparse.SUPPRESS)     # child process: time one first call
    ap.add_argument("--solver", default="lm", help=argparse.SUPPRESS)
    ap.add_argument("--other", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.first_call:
        _first_call_child(args.first_call, args.solver, args.other)
        return

    truth = Coefficients(read_tir(_resolve(args.file)).values_si())
    assert truth["LONGVL"] > truth["VXLOW"], "the baseline Fy0 assumes vx > VXLOW"
    start = dict(truth)
    for k in PERTURBED:
        start[k] = 1.2 * truth[k]
    large, Fy_large = make_data(truth, args.points, seed=0)
    small, _ = make_data(truth, args.points_small, seed=1)
    model_diff = float(np.max(np.abs(fy0(truth, *(large.inputs[k] for k in ("Fz", "alpha", "gamma", "p")))
                                     - Fy_large)))

    # camber, first call in fresh processes: empty cache, then the cache that run filled
    fresh_cache = tempfile.mkdtemp(prefix="camber_bench_fit_first_")
    try:
        first = {label: first_call_subprocess(n, fresh_cache) for label, n in (("large", args.points),)}
        first_cached = {"large": first_call_subprocess(args.points, fresh_cache)}
        small_cache = tempfile.mkdtemp(prefix="camber_bench_fit_first_small_")
        try:
            first["small"] = first_call_subprocess(args.points_small, small_cache)
            first_cached["small"] = first_call_subprocess(args.points_small, small_cache)
        finally:
            shutil.rmtree(small_cache, ignore_errors=True)
    finally:
        shutil.rmtree(fresh_cache, ignore_errors=True)
    # a cache filled by a fit of another tyre (same .tir keys, other values): the generated code is reused
    first_other = {}
    for label, n in (("large", args.points), ("small", args.points_small)):
        other_cache = tempfile.mkdtemp(prefix="camber_bench_fit_other_")
        try:
            first_call_subprocess(n, other_cache, other=True)
            first_other[label] = first_call_subprocess(n, other_cache)
        finally:
            shutil.rmtree(other_cache, ignore_errors=True)

    # camber warm, in this process
    _, r_large = camber_fit(large, start)
    cam_warm = min(camber_fit(large, start)[0] for _ in range(3))
    residuals_module.THREADS = True      # informational: the chunks on os.cpu_count() threads
    try:
        camber_fit(large, start)
        cam_threads = min(camber_fit(large, start)[0] for _ in range(3))
    finally:
        residuals_module.THREADS = False
    _, r_small = camber_fit(small, start)
    cam_small_warm = min(camber_fit(small, start)[0] for _ in range(5))
    s_large, s_small = r_large.stage("fy0"), r_small.stage("fy0")
    names = list(s_large.fitted)
    if list(s_small.fitted) != names:
        print(f"  note: small set fits {s_small.fitted}")
    ipopt_s, r_ipopt = (None, None)
    if not args.no_ipopt:
        camber_fit(large, start, solver="ipopt")
        ipopt_s, r_ipopt = min((camber_fit(large, start, solver="ipopt") for _ in range(2)), key=lambda t: t[0])

    # baselines
    def bounds_for(nm):
        lo = np.array([fit_module.BOUNDS.get(k, (-np.inf, np.inf))[0] for k in nm])
        hi = np.array([fit_module.BOUNDS.get(k, (-np.inf, np.inf))[1] for k in nm])
        return lo, hi

    runs = [scipy_fit(large, start, names) for _ in range(2)]
    base_s = min(r[0] for r in runs)
    _, b_sol, b_rmse, b_calls = runs[0]
    small_runs = [scipy_fit(small, start, list(s_small.fitted)) for _ in range(3)]
    base_small_s = min(r[0] for r in small_runs)
    _, bs_sol, bs_rmse, bs_calls = small_runs[0]
    ex_runs = [scipy_exact(large, start, r_large, truth) for _ in range(2)]
    ex_s = min(r[0] for r in ex_runs)
    _, ex_sol, ex_rmse, ex_calls = ex_runs[0]
    ex_small_runs = [scipy_exact(small, start, r_small, truth) for _ in range(3)]
    ex_small_s = min(r[0] for r in ex_small_runs)
    _, exs_sol, exs_rmse, exs_calls = ex_small_runs[0]
    trf = {}
    if args.trf:
        for label, d, nm in (("small", small, list(s_small.fitted)), ("large", large, names)):
            trf[label] = scipy_fit(d, start, nm, method="trf", bounds=bounds_for(nm))

    prof_s, phases, _ = phase_profile(large, start)

    # --- report -------------------------------------------------------------------------------------
    nL, nS, k = len(large), len(small), len(names)
    print(f"MF 6.1 Fy0 fit, {args.file}: loads {LOADS} x FNOMIN, cambers {CAMBERS} deg, alpha +-{ALPHA_MAX:g} deg, "
          f"kappa = 0, 1 % noise; start = truth with {len(PERTURBED)} coefficients x 1.2")
    print(f"  {k} coefficients fitted (camber's stage.fitted; held as undetermined: {', '.join(s_large.held) or '-'})")
    print(f"  baseline Fy0 vs mf61_reference at the truth: max |difference| {model_diff:.1e} N")
    hdr = f"  {'':<70}{'points':>8}{'time [s]':>10}{'RMSE [N]':>14}{'iter':>6}{'evals (f+J)':>13}"
    print(hdr)
    fl, fcl, fs, fcs = first["large"], first_cached["large"], first["small"], first_cached["small"]
    fol, fos = first_other["large"], first_other["small"]
    rows = [
        ("camber lm, first call, fresh process, empty cache", nL, fl["seconds"], fl["rmse"], fl["iterations"],
         f"{fl['evaluations']}+{fl['jacobian_evaluations']}"),
        ("camber lm, first call, fresh process, cached code", nL, fcl["seconds"], fcl["rmse"], fcl["iterations"],
         f"{fcl['evaluations']}+{fcl['jacobian_evaluations']}"),
        ("camber lm, first call, fresh process, code cached by another tyre", nL, fol["seconds"], fol["rmse"],
         fol["iterations"], f"{fol['evaluations']}+{fol['jacobian_evaluations']}"),
        ("camber lm, warm", nL, cam_warm, s_large.rmse, s_large.iterations,
         f"{s_large.evaluations}+{s_large.jacobian_evaluations}"),
        (f"camber lm, warm, chunks on {os.cpu_count()} threads (THREADS = True)", nL, cam_threads, s_large.rmse,
         s_large.iterations, f"{s_large.evaluations}+{s_large.jacobian_evaluations}"),
    ]
    if r_ipopt is not None:
        si = r_ipopt.stage("fy0")
        rows.append(("camber ipopt (NumPy callbacks, Gauss-Newton), warm", nL, ipopt_s, si.rmse, si.iterations,
                     f"{si.evaluations}+{si.jacobian_evaluations}"))
    rows.append(("SciPy lm, FD Jacobian, NumPy Fy0 (baseline)", nL, base_s, b_rmse, b_sol.nfev, f"{b_calls}+0"))
    rows.append(("SciPy lm, camber's exact Jacobian", nL, ex_s, ex_rmse, ex_sol.nfev, f"{ex_calls[0]}+{ex_calls[1]}"))
    if "large" in trf:
        t_s, t_sol, t_rmse, t_calls = trf["large"]
        rows.append(("SciPy trf, FD Jacobian (info)", nL, t_s, t_rmse, t_sol.nfev, f"{t_calls}+0"))
    rows += [
        ("camber lm, first call, fresh process, empty cache", nS, fs["seconds"], fs["rmse"], fs["iterations"],
         f"{fs['evaluations']}+{fs['jacobian_evaluations']}"),
        ("camber lm, first call, fresh process, cached code", nS, fcs["seconds"], fcs["rmse"], fcs["iterations"],
         f"{fcs['evaluations']}+{fcs['jacobian_evaluations']}"),
        ("camber lm, first call, fresh process, code cached by another tyre", nS, fos["seconds"], fos["rmse"],
         fos["iterations"], f"{fos['evaluations']}+{fos['jacobian_evaluations']}"),
        ("camber lm, warm", nS, cam_small_warm, s_small.rmse, s_small.iterations,
         f"{s_small.evaluations}+{s_small.jacobian_evaluations}"),
        ("SciPy lm, FD Jacobian, NumPy Fy0 (baseline)", nS, base_small_s, bs_rmse, bs_sol.nfev, f"{bs_calls}+0"),
        ("SciPy lm, camber's exact Jacobian", nS, ex_small_s, exs_rmse, exs_sol.nfev,
         f"{exs_calls[0]}+{exs_calls[1]}"),
    ]
    if "small" in trf:
        t_s, t_sol, t_rmse, t_calls = trf["small"]
        rows.append(("SciPy trf, FD Jacobian (info)", nS, t_s, t_rmse, t_sol.nfev, f"{t_calls}+0"))
    for label, n, t, rm, it, ev in rows:
        print(f"  {label:<70}{n:>8}{t:>10.3f}{rm:>14.6f}{it:>6}{ev:>13}")
    print(f"  ('evals (f+J)': residual evaluations + Jacobian evaluations; SciPy FD: residual evaluations incl. the "
          f"{k} per finite-difference Jacobian; 'iter' for SciPy = nfev as least_squares reports it)")
    ratio = base_s / fl["seconds"]
    ratio_small = base_small_s / fs["seconds"]
    ratios = {
        "first call, fresh process, empty cache": (ratio, ratio_small),
        "first call, fresh process, cached code": (base_s / fcl["seconds"], base_small_s / fcs["seconds"]),
        "first call, fresh process, code cached by another tyre": (base_s / fol["seconds"],
                                                                   base_small_s / fos["seconds"]),
        "warm": (base_s / cam_warm, base_small_s / cam_small_warm),
    }
    for label, (a, b) in ratios.items():
        print(f"  ratio SciPy FD baseline / camber lm, {label}: {a:.2f} at {nL} points, {b:.2f} at {nS} points")
    print(f"  ratio SciPy with camber's exact Jacobian / camber lm warm: {ex_s / cam_warm:.2f} at {nL}, "
          f"{ex_small_s / cam_small_warm:.2f} at {nS}")
    if ipopt_s is not None:
        print(f"  camber ipopt / camber lm (warm, {nL} points): {ipopt_s / cam_warm:.2f} x the LM time")
    ok = s_large.rmse <= b_rmse * (1 + 1e-12) and s_small.rmse <= bs_rmse * (1 + 1e-12)
    print(f"  RMSE camber - baseline: {s_large.rmse - b_rmse:+.2e} N ({nL}), {s_small.rmse - bs_rmse:+.2e} N ({nS}); "
          f"camber {'<=' if ok else 'NOT <='} baseline; camber - SciPy exact-J: {s_large.rmse - ex_rmse:+.2e} N; "
          f"camber's values through the NumPy Fy0: {rmse_numpy(large, r_large.values, names, start):.6f} N")
    print(f"  phases of one more warm camber call at {nL} points ({prof_s:.3f} s with the timers):")
    labels = [("magic_formula", "symbolic MF 6.1 model (SymPy)"),
              ("ModelResidual", "ModelResidual construction (cache lookup or SymPy->CasADi->NumPy)"),
              ("evaluate outside LM", "residual evaluations outside LM"),
              ("normal outside LM", "J^T J, J^T r outside LM (start; identifiability)"),
              ("determined_from_gram", "determined coefficients (pivoted Cholesky of J^T J)"),
              ("solve_least_squares", "levenberg_marquardt (total)"),
              ("evaluate in LM", "  of which residual evaluations"),
              ("normal in LM", "  of which J^T J, J^T r (Jacobian chunks, never the whole J)"),
              ("confidence_intervals_gram", "confidence intervals (from J^T J)"), ("group_errors", "group_errors")]
    accounted = 0.0
    for key, text in labels:
        t = phases.get(key, 0.0)
        if key not in ("evaluate in LM", "normal in LM"):
            accounted += t
        print(f"    {text:<66}{t:>8.3f} s  x{phases.get(key + '#', 0)}")
    print(f"    {'rest of fit_tyre (data selection, bookkeeping)':<66}{prof_s - accounted:>8.3f} s")

    out = {"benchmark": "fit_fy0", "points": nL, "camber_s": round(fl["seconds"], 4), "baseline_s": round(base_s, 4),
           "ratio": round(ratio, 3), "camber_rmse": round(s_large.rmse, 6), "baseline_rmse": round(b_rmse, 6),
           "camber_cached_first_s": round(fcl["seconds"], 4),
           "ratio_cached_first": round(base_s / fcl["seconds"], 3),
           "camber_other_tyre_first_s": round(fol["seconds"], 4),
           "ratio_other_tyre_first": round(base_s / fol["seconds"], 3),
           "camber_small_other_tyre_first_s": round(fos["seconds"], 4),
           "ratio_small_other_tyre_first": round(base_small_s / fos["seconds"], 3),
           "camber_warm_s": round(cam_warm, 4), "ratio_warm": round(base_s / cam_warm, 3),
           "camber_warm_threads_s": round(cam_threads, 4), "ratio_warm_threads": round(base_s / cam_threads, 3),
           "scipy_exact_jacobian_s": round(ex_s, 4), "ratio_scipy_exact_vs_warm": round(ex_s / cam_warm, 3),
           "camber_ipopt_s": None if ipopt_s is None else round(ipopt_s, 4),
           "ipopt_over_lm": None if ipopt_s is None else round(ipopt_s / cam_warm, 3),
           "points_small": nS, "camber_small_s": round(fs["seconds"], 4),
           "baseline_small_s": round(base_small_s, 4), "ratio_small": round(ratio_small, 3),
           "camber_small_cached_first_s": round(fcs["seconds"], 4), "camber_small_warm_s": round(cam_small_warm, 4),
           "ratio_small_warm": round(base_small_s / cam_small_warm, 3),
           "scipy_exact_jacobian_small_s": round(ex_small_s, 4),
           "camber_small_rmse": round(s_small.rmse, 6), "baseline_small_rmse": round(bs_rmse, 6),
           "coefficients": k, "camber_iterations": s_large.iterations,
           "camber_jacobian_evaluations": s_large.jacobian_evaluations, "baseline_fy0_evals": b_calls}
    print(json.dumps(out))


if __name__ == "__main__":
    try:
        main()
    finally:
        if _TMP_CACHE is not None:
            shutil.rmtree(_TMP_CACHE, ignore_errors=True)
