"""Benchmark: MF 6.1 pure lateral force (Fy0) coefficient fit, camber vs SciPy, in one process.

Data: generated with the hand-written MF 6.1 of ``mf61_reference.py`` from ``mf61_example.tir``
(the truth) at loads (0.5, 1.0, 1.5) x FNOMIN, cambers (0, 2, 4) deg, alpha uniformly spaced over
+-12 deg, kappa = 0, vx = LONGVL, p = NOMPRES, with 1 % Gaussian noise on Fy (sigma = 0.01 |Fy|,
seeded); once at about 2*10^3 points and once at about 5*10^4 points (test-rig scale).
Start: the truth with PCY1 PDY1 PDY2 PKY1 PKY2 PKY4 PEY1 PEY2 PHY1 PVY1 multiplied by 1.2.

camber: ``fit_tyre(data, 'mf61', 'fy0', start=start)`` (Levenberg-Marquardt on exact Jacobians,
tolerance 1e-10).  The first call is timed from a fresh state: it includes building the symbolic
model, the CasADi residual/Jacobian functions and their NumPy code, the identifiability check and
the iterations.  At 5*10^4 points it is the first camber model build of the process; for the small
set (and for IPOPT) SymPy's cache is cleared first, which reproduces a fresh process to within a
few per cent.  The second call (warm) is timed separately.  ``solver='ipopt'`` is timed at 5*10^4.

Baseline: ``scipy.optimize.least_squares(method='lm')`` (MINPACK; finite-difference Jacobian,
``x_scale='jac'``, ftol = xtol = gtol = 1e-10) on a hand-written vectorised NumPy Fy0 (below),
fitting exactly the coefficients camber fits (``stage.fitted``).  Its time is the whole
least_squares call.  ``method='trf'`` (same scaling and tolerances, camber's bound on PCY1) is
available for information (``--trf``); on this problem it stops early, at a higher RMSE, after about
20 s per size.

    python benchmarks/bench_fit.py [--points 50000] [--points-small 2000] [--trf] [--no-ipopt]

Ends with one JSON line; ``ratio`` = baseline_s / camber_s (first call) at the large size.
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
    res = fit_tyre(data, "mf61", "fy0", start=start, solver=solver)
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


def rmse_numpy(data, values, names, start):
    c = Coefficients(start)
    c.update({k: values[k] for k in names})
    r = fy0(c, *(data.inputs[k] for k in ("Fz", "alpha", "gamma", "p"))) - data.outputs["Fy"]
    return float(np.sqrt(np.mean(r ** 2)))


def phase_profile(data, start):
    """One fresh camber call with perf_counter around the phases of fit_tyre (wrappers installed in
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

    originals = {n: getattr(fit_module, n) for n in ("magic_formula", "ModelResidual", "determined_coefficients",
                                                     "levenberg_marquardt", "confidence_intervals", "group_errors")}
    orig_eval = ModelResidual.evaluate
    lm = originals["levenberg_marquardt"]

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
            setattr(fit_module, n, timed(n, lm_wrapped if n == "levenberg_marquardt" else f))
        ModelResidual.evaluate = eval_wrapped
        seconds, res = camber_fit(data, start, fresh=True)
    finally:
        for n, f in originals.items():
            setattr(fit_module, n, f)
        ModelResidual.evaluate = orig_eval
    return seconds, times, res


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=50_000)
    ap.add_argument("--points-small", type=int, default=2_000)
    ap.add_argument("--file", default="mf61_example.tir")
    ap.add_argument("--trf", action="store_true", help="also run method='trf' (informational; about 20 s per size)")
    ap.add_argument("--no-ipopt", action="store_true", help="skip solver='ipopt'")
    args = ap.parse_args(argv)

    truth = Coefficients(read_tir(_resolve(args.file)).values_si())
    assert truth["LONGVL"] > truth["VXLOW"], "the baseline Fy0 assumes vx > VXLOW"
    start = dict(truth)
    for k in PERTURBED:
        start[k] = 1.2 * truth[k]
    large, Fy_large = make_data(truth, args.points, seed=0)
    small, _ = make_data(truth, args.points_small, seed=1)
    model_diff = float(np.max(np.abs(fy0(truth, *(large.inputs[k] for k in ("Fz", "alpha", "gamma", "p")))
                                     - Fy_large)))

    # camber: first call at the large size is the first model build of the process
    cam_first, r_large = camber_fit(large, start)
    cam_warm = min(camber_fit(large, start)[0] for _ in range(2))
    cam_small_first, r_small = camber_fit(small, start, fresh=True)
    cam_small_warm = min(camber_fit(small, start)[0] for _ in range(3))
    s_large, s_small = r_large.stage("fy0"), r_small.stage("fy0")
    names = list(s_large.fitted)
    if list(s_small.fitted) != names:
        print(f"  note: small set fits {s_small.fitted}")
    ipopt_s, r_ipopt = (None, None) if args.no_ipopt else camber_fit(large, start, solver="ipopt", fresh=True)

    # baseline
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
    hdr = f"  {'':<50}{'points':>8}{'time [s]':>10}{'RMSE [N]':>14}{'iter':>6}{'Fy0 evals':>11}"
    print(hdr)
    rows = [
        ("camber fit_tyre lm, first call (incl. set-up)", nL, cam_first, s_large.rmse, s_large.iterations,
         f"{s_large.evaluations}+J"),
        ("camber fit_tyre lm, second call (warm)", nL, cam_warm, s_large.rmse, s_large.iterations,
         f"{s_large.evaluations}+J"),
    ]
    if r_ipopt is not None:
        si = r_ipopt.stage("fy0")
        rows.append(("camber fit_tyre ipopt, first call", nL, ipopt_s, si.rmse, si.iterations, f"{si.evaluations}"))
    rows.append(("SciPy least_squares lm, FD Jacobian (baseline)", nL, base_s, b_rmse, b_sol.nfev, f"{b_calls}"))
    if "large" in trf:
        t_s, t_sol, t_rmse, t_calls = trf["large"]
        rows.append(("SciPy least_squares trf, FD Jacobian (info)", nL, t_s, t_rmse, t_sol.nfev, f"{t_calls}"))
    rows += [
        ("camber fit_tyre lm, first call (incl. set-up)", nS, cam_small_first, s_small.rmse, s_small.iterations,
         f"{s_small.evaluations}+J"),
        ("camber fit_tyre lm, second call (warm)", nS, cam_small_warm, s_small.rmse, s_small.iterations,
         f"{s_small.evaluations}+J"),
        ("SciPy least_squares lm, FD Jacobian (baseline)", nS, base_small_s, bs_rmse, bs_sol.nfev, f"{bs_calls}"),
    ]
    if "small" in trf:
        t_s, t_sol, t_rmse, t_calls = trf["small"]
        rows.append(("SciPy least_squares trf, FD Jacobian (info)", nS, t_s, t_rmse, t_sol.nfev, f"{t_calls}"))
    for label, n, t, rm, it, ev in rows:
        print(f"  {label:<50}{n:>8}{t:>10.3f}{rm:>14.6f}{it:>6}{ev:>11}")
    print("  (camber 'Fy0 evals': value+exact-Jacobian evaluations; SciPy: residual evaluations incl. the "
          f"{k} per finite-difference Jacobian; 'iter' for SciPy = nfev as least_squares reports it)")
    ratio = base_s / cam_first
    ratio_small = base_small_s / cam_small_first
    ok = s_large.rmse <= b_rmse * (1 + 1e-12) and s_small.rmse <= bs_rmse * (1 + 1e-12)
    print(f"  ratio (baseline / camber first call): {ratio:.2f} at {nL} points, {ratio_small:.2f} at {nS} points; "
          f"warm: {base_s / cam_warm:.2f}, {base_small_s / cam_small_warm:.2f}")
    print(f"  RMSE camber - baseline: {s_large.rmse - b_rmse:+.2e} N ({nL}), {s_small.rmse - bs_rmse:+.2e} N ({nS}); "
          f"camber {'<=' if ok else 'NOT <='} baseline; camber's values through the NumPy Fy0: "
          f"{rmse_numpy(large, r_large.values, names, start):.6f} N")
    print(f"  phases of one more fresh camber call at {nL} points ({prof_s:.3f} s with the timers):")
    labels = [("magic_formula", "symbolic MF 6.1 model (SymPy)"),
              ("ModelResidual", "ModelResidual construction (SymPy->CasADi, AD, NumPy code)"),
              ("evaluate outside LM", "residual+Jacobian evaluations outside LM"),
              ("determined_coefficients", "determined_coefficients (Gram-Schmidt)"),
              ("levenberg_marquardt", "levenberg_marquardt (total)"),
              ("evaluate in LM", "  of which residual+Jacobian evaluations"),
              ("confidence_intervals", "confidence_intervals"), ("group_errors", "group_errors")]
    accounted = 0.0
    for key, text in labels:
        t = phases.get(key, 0.0)
        if key not in ("evaluate in LM",):
            accounted += t
        print(f"    {text:<62}{t:>8.3f} s  x{phases.get(key + '#', 0)}")
    print(f"    {'rest of fit_tyre (data selection, bookkeeping)':<62}{prof_s - accounted:>8.3f} s")

    out = {"benchmark": "fit_fy0", "points": nL, "camber_s": round(cam_first, 4), "baseline_s": round(base_s, 4),
           "ratio": round(ratio, 3), "camber_rmse": round(s_large.rmse, 6), "baseline_rmse": round(b_rmse, 6),
           "points_small": nS, "camber_small_s": round(cam_small_first, 4),
           "baseline_small_s": round(base_small_s, 4), "ratio_small": round(ratio_small, 3),
           "camber_ipopt_s": None if ipopt_s is None else round(ipopt_s, 4),
           "camber_warm_s": round(cam_warm, 4), "camber_small_warm_s": round(cam_small_warm, 4),
           "camber_small_rmse": round(s_small.rmse, 6), "baseline_small_rmse": round(bs_rmse, 6),
           "coefficients": k, "camber_iterations": s_large.iterations, "baseline_fy0_evals": b_calls}
    print(json.dumps(out))


if __name__ == "__main__":
    try:
        main()
    finally:
        if _TMP_CACHE is not None:
            shutil.rmtree(_TMP_CACHE, ignore_errors=True)
