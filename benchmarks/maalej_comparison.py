"""Benchmark: Maalej's (1988) tyre-model comparison, redone on the bundled Appendix A data.

Maalej (section 3.2.4, Table 3.4, remark 4) ranks four lateral-force models by accuracy -- the
Pacejka 1987 sine model, the cubic polynomial, Segel and Dugoff -- and gives their CPU times.  His
lateral data (Firestone P195/70R14, three loads) are not printed; the only printed data are
Appendix A (after Segel: bias-ply tyre, 800 lbf, 28 psi, 20 mph), which this script fits:

* lateral force at zero longitudinal slip (s = 0): five points, alpha = 2, 4, 8, 12, 16 deg;
* longitudinal force at zero slip angle: ten points, s = 0 .. 0.225;
* combined slip (Dugoff only; the other three have no combined-slip form): all 40 Fx and 100 Fy
  points at alpha = 0..16 deg, s = 0..1, one coefficient vector for both channels.

Each model is fitted with camber (``fit_polynomial``: Maalej's two-stage linear least squares;
``fit_classic``: Levenberg-Marquardt on exact Jacobians).  The table gives the RMSE in lbf and N
per channel, the RMSE of the start values (for the sine and polynomial models: Table 3.3's
published constants, which are for a *different tyre*, evaluated at 800 lbf through the bundled
load laws), the wall time of each fit (model build, code generation and solve) and the time per
point of the fitted model through camber's NumPy path (``compile_tyre(model).forces``, 10^5
points, best of 5).

The lateral data are magnitudes at positive slip angles only; every model here is odd in the slip
angle at zero camber (with C_0 = S_h = S_v = 0), so the five points are mirrored to -alpha (ten
points; ``fit_tyre`` needs at least eight).  For an odd model this is exactly the least-squares
problem on the five points (every residual appears twice), and the RMSE is that of the five
measured points.  The polynomial is also fitted to the five one-sided points with its offset C_0
free (four coefficients on five points).

    python benchmarks/maalej_comparison.py [--data DIR] [--points N]

Prints a markdown table and ends with one JSON line (``camber_s``: total fitting time of the
sine model; ``baseline_s``: Maalej's reported sine CPU time 9.73 (unit not stated, read as s);
``ratio`` = baseline_s / camber_s; plus the RMSE of every row).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

if "CAMBER_CACHE_DIR" not in os.environ:
    _TMP = tempfile.mkdtemp(prefix="camber-bench-")
    os.environ["CAMBER_CACHE_DIR"] = _TMP
else:
    _TMP = None

from camber.codegen.tyres import compile_tyre  # noqa: E402
from camber.ocp.fitting import TyreData  # noqa: E402
from camber.ocp.fitting.classic import classic_start, fit_classic, fit_polynomial, fitted_classic  # noqa: E402
from camber.symbolic.parameters import Parameter, ParameterSet  # noqa: E402
from camber.symbolic.tyres.classic import build_classic  # noqa: E402

LBF = 0.45359237 * 9.80665          # N
MPH = 0.44704                        # m/s
FZ_LBF = 800.0                       # Appendix A normal load
SPEED = 20.0 * MPH                   # Appendix A speed
DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "maalej1988"


# ------------------------------------------------------------------------------------------
# data
# ------------------------------------------------------------------------------------------

def _read_csv(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        rows = [line for line in fh if not line.startswith("#")]
    return list(csv.DictReader(rows))


def appendix_a(data_dir: Path) -> tuple[TyreData, str]:
    """Appendix A as TyreData (SI, ISO-W): Fz = 800 lbf, kappa = -s, Fx = -|Fx|, Fy = -|Fy|
    (positive alpha), vx = 20 mph; a channel not measured at a point is NaN.

    Uses ``camber.io.tyre_data.maalej1988_data()`` when it exists, else reads the CSV files."""
    try:
        from camber.io.tyre_data import maalej1988_data   # written by another developer
    except ImportError:
        maalej1988_data = None
    if maalej1988_data is not None:
        parts = maalej1988_data()
        fx_d, fy_d = parts["fx_vs_slip"], parts["fy_vs_slip"]
        keys = [k for k in fx_d.inputs if k in fy_d.inputs]
        inputs = {k: np.concatenate([fx_d.inputs[k], fy_d.inputs[k]]) for k in keys}
        nan_x, nan_y = np.full(len(fy_d), np.nan), np.full(len(fx_d), np.nan)
        outputs = {"Fx": np.concatenate([fx_d.outputs["Fx"], nan_x]), "Fy": np.concatenate([nan_y, fy_d.outputs["Fy"]])}
        data = TyreData(inputs, outputs, np.concatenate([fx_d.lines, fy_d.lines]), "maalej1988_data()",
                        list(fx_d.notes) + list(fy_d.notes))
        if "vx" not in data.inputs:
            data.inputs["vx"] = np.full(len(data), SPEED)
        return data, "camber.io.tyre_data.maalej1988_data()"
    fz, kappa, alpha, fx, fy = [], [], [], [], []
    for row in _read_csv(data_dir / "fx_vs_slip.csv"):
        fz.append(FZ_LBF * LBF)
        kappa.append(-float(row["s"]))
        alpha.append(np.radians(float(row["alpha_deg"])))
        fx.append(-abs(float(row["Fx_lbf"])) * LBF)
        fy.append(np.nan)
    for row in _read_csv(data_dir / "fy_vs_slip.csv"):
        fz.append(FZ_LBF * LBF)
        kappa.append(-float(row["s"]))
        a = np.radians(float(row["alpha_deg"]))
        alpha.append(a)
        fx.append(np.nan)
        fy.append(-np.sign(a) * abs(float(row["Fy_lbf"])) * LBF)
    n = len(fz)
    data = TyreData({"Fz": fz, "kappa": kappa, "alpha": alpha, "vx": np.full(n, SPEED)},
                    {"Fx": fx, "Fy": fy}, source=str(data_dir))
    return data, f"CSV files in {data_dir}"


def subset(data: TyreData, mask, channel: str) -> TyreData:
    """The points of ``mask`` with ``channel`` measured, that channel only."""
    mask = np.asarray(mask, bool) & np.isfinite(data.outputs[channel])
    d = data.select(mask)
    return TyreData(d.inputs, {channel: d.outputs[channel]}, d.lines, d.source)


def mirrored(d: TyreData) -> TyreData:
    """The points and their images at -alpha with the lateral force reversed (odd models)."""
    inputs = {k: np.concatenate([v, -v if k == "alpha" else v]) for k, v in d.inputs.items()}
    outputs = {k: np.concatenate([v, -v]) for k, v in d.outputs.items()}
    return TyreData(inputs, outputs, np.concatenate([d.lines, d.lines]), d.source + " (mirrored)")


# ------------------------------------------------------------------------------------------
# evaluation
# ------------------------------------------------------------------------------------------

def rmse(model, d: TyreData, channel: str) -> float:
    """RMSE [N] of the model's ``channel`` over the points of ``d``."""
    c = compile_tyre(model)
    vx = d.inputs.get("vx")
    y = c.forces(d.inputs["Fz"], d.inputs["kappa"], d.inputs["alpha"], vx=vx, outputs=(channel,))[channel]
    return float(np.sqrt(np.mean((y - d.outputs[channel]) ** 2)))


def eval_time(model, channel: str, n: int) -> float:
    """Seconds per point of ``compile_tyre(model).forces`` for one channel (best of 5, n points)."""
    c = compile_tyre(model)
    rng = np.random.default_rng(1)
    fz = np.full(n, FZ_LBF * LBF) * rng.uniform(0.9, 1.1, n)
    alpha = np.radians(rng.uniform(-16, 16, n)) if channel == "Fy" else np.zeros(n)
    kappa = -rng.uniform(0, 0.225, n) if channel == "Fx" else np.zeros(n)
    vx = np.full(n, SPEED)
    c.forces(fz[:10], kappa[:10], alpha[:10], vx=vx[:10], outputs=(channel,))    # generate once
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        c.forces(fz, kappa, alpha, vx=vx, outputs=(channel,))
        best = min(best, time.perf_counter() - t0)
    return best / n


def sine_fy_start() -> dict:
    """A start for pacejka87_fy that is not Table 3.3 (SI values, the same at every node): peak
    D = -950 lbf (SAE sign; the largest force is 935 lbf), shape C = 1.3 (Pacejka's typical
    lateral value), slope B C D = -139.5 lbf/deg (279 lbf at 2 deg), E = 0."""
    from camber.symbolic.units import to_si
    out = {}
    for i in (1, 2, 3):
        out.update({f"D_y{i}": to_si(-950.0, "lbf")[0], f"C_y{i}": 1.3,
                    f"B_y{i}": to_si(139.5 / (1.3 * 950.0), "1/deg")[0], f"E_y{i}": 0.0})
    return out


def effective_sine(values: dict, axis: str, fz_lbf: float = FZ_LBF) -> dict:
    """B [1/deg or -], C, D [lbf], E of a pacejka87 set at one load: the quadratic through the three
    node values (the builder's load law), in source units."""
    nodes = np.array([values[f"Fz_{axis}{i}"] for i in (1, 2, 3)]) / LBF
    weights = []
    for i in range(3):
        w = 1.0
        for j in range(3):
            if j != i:
                w *= (fz_lbf - nodes[j]) / (nodes[i] - nodes[j])
        weights.append(w)
    scale = {"B": np.pi / 180 if axis != "x" else 1.0, "C": 1.0, "D": 1 / LBF, "E": 1.0}
    return {k: float(sum(w * values[f"{k}_{axis}{i}"] for w, i in zip(weights, (1, 2, 3)))) * scale[k]
            for k in "BCDE"}


def sine_fx_start() -> ParameterSet:
    """Start values of pacejka87_fx for Appendix A (Maalej prints none): the same at every node,
    peak D = 900 lbf (above the largest force 857 lbf), shape C = 1.5, slope B C D = 12480 lbf
    (312 lbf at s = 0.025), E = 0; nodes 462/995/1455 lbf as the lateral set."""
    values = {"Fz_x1": (462.0, "lbf"), "Fz_x2": (995.0, "lbf"), "Fz_x3": (1455.0, "lbf")}
    for i in (1, 2, 3):
        values.update({f"D_x{i}": (900.0, "lbf"), f"C_x{i}": (1.5, ""), f"B_x{i}": (12480.0 / 1350.0, ""),
                       f"E_x{i}": (0.0, "")})
    from camber.symbolic.units import to_si
    params = [Parameter(k, *to_si(v, u)) for k, (v, u) in values.items()]
    return ParameterSet("pacejka87_fx_start", params, source="benchmark start values (illustrative)")


# ------------------------------------------------------------------------------------------
# the fits
# ------------------------------------------------------------------------------------------

HOLD_Y = ("Fz_y1", "Fz_y2", "Fz_y3", "S_hy", "S_vy")   # node loads; no shifts at zero camber


class Table:
    """Rows of the comparison: (model, data, channel, points, coefficients, RMSE [N], start RMSE [N],
    start label, fit time [s], evaluation time [s/point], residual standard error [N])."""

    def __init__(self, points: int):
        self.rows, self.points = [], points

    def add(self, model_label, data_label, channel, d, model, n_coef, start_model, start_label, fit_s,
            n_free=None, timing=True):
        r = rmse(model, d, channel)
        r0 = rmse(start_model, d, channel) if start_model is not None else np.nan
        ev = eval_time(model, channel, self.points) if timing else np.nan
        p = n_coef if n_free is None else n_free
        dof = len(d) - p
        se = r * np.sqrt(len(d) / dof) if dof > 0 else np.nan
        self.rows.append(dict(model=model_label, data=data_label, channel=channel, n=len(d), p=n_coef, rmse=r,
                              start=r0, start_label=start_label, fit=fit_s, eval=ev, se=se))
        return r

    def markdown(self) -> str:
        def f(v, spec, scale=1.0):
            return "-" if v is None or not np.isfinite(v) else format(v * scale, spec)
        out = ["| model | data | channel | points | coefficients fitted | RMSE [lbf] | RMSE [N] | "
               "s = sqrt(SSR/(N-p)) [lbf] | start RMSE [lbf] (start) | fit time [ms] | evaluation [us/point] |",
               "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in self.rows:
            start = (f"{r['start'] / LBF:.1f} ({r['start_label']})" if np.isfinite(r["start"]) else r["start_label"])
            out.append(f"| {r['model']} | {r['data']} | {r['channel']} | {r['n']} | "
                       f"{'published' if r['p'] == 0 else r['p']} | {r['rmse'] / LBF:.1f} | {r['rmse']:.1f} | "
                       f"{f(r['se'], '.1f', 1 / LBF) if r['p'] else '-'} | {start} | {f(r['fit'], '.1f', 1e3)} | "
                       f"{f(r['eval'], '.3f', 1e6)} |")
        return "\n".join(out)


def lateral_fits(table: Table, lat0: TyreData, label: str, timing: bool = True) -> dict:
    """The four lateral models on the s = 0 points (published constants where they exist)."""
    lat0m = mirrored(lat0)
    out = {}
    published_sine, published_poly = build_classic("pacejka87_fy"), build_classic("polynomial_fy")
    out["sine_published"] = table.add("Pacejka 1987 (sine)", label, "Fy", lat0, published_sine, 0, None,
                                      "published constants (different tyre)", np.nan, timing=timing)
    t0 = time.perf_counter()
    res = fit_classic(lat0m, "pacejka87_fy", hold=HOLD_Y)
    t = time.perf_counter() - t0
    out["sine_fit_s"] = t
    out["sine_coef_table33"] = effective_sine(res.values, "y")
    out["sine"] = table.add("Pacejka 1987 (sine)", label, "Fy", lat0, fitted_classic(res), len(res.stages[0].fitted),
                            published_sine, "Table 3.3, different tyre", t, timing=timing)
    start_y = sine_fy_start()
    t0 = time.perf_counter()
    res = fit_classic(lat0m, "pacejka87_fy", start=start_y, hold=HOLD_Y)
    t = time.perf_counter() - t0
    out["sine_coef_typical"] = effective_sine(res.values, "y")
    out["sine_typical_start"] = table.add(
        "Pacejka 1987 (sine)", label, "Fy", lat0, fitted_classic(res, start=start_y), len(res.stages[0].fitted),
        build_classic("pacejka87_fy", classic_start("pacejka87_fy", start_y)), "typical: C = 1.3, E = 0", t,
        timing=timing)

    out["poly_published"] = table.add("polynomial (cubic)", label, "Fy", lat0, published_poly, 0, None,
                                      "published constants (different tyre)", np.nan, timing=timing)
    t0 = time.perf_counter()
    pset, rep = fit_polynomial(lat0m, "Fy")
    t = time.perf_counter() - t0
    out["poly_C"] = rep.C[0]
    out["poly"] = table.add("polynomial (cubic)", label, "Fy", lat0, build_classic("polynomial_fy", parameters=pset),
                            3, published_poly, "Table 3.3, different tyre; linear LS needs no start", t,
                            timing=timing)
    t0 = time.perf_counter()
    pset, rep = fit_polynomial(lat0, "Fy")
    t = time.perf_counter() - t0
    out["poly_offset_C"] = rep.C[0]
    out["poly_offset"] = table.add("polynomial, offset C_0 free", label + ", one-sided", "Fy", lat0,
                                   build_classic("polynomial_fy", parameters=pset), 4, published_poly,
                                   "Table 3.3, different tyre; linear LS needs no start", t, timing=timing)

    for name, title in (("segel", "Segel"), ("dugoff", "Dugoff")):
        t0 = time.perf_counter()
        res = fit_classic(lat0m, name)
        t = time.perf_counter() - t0
        out[name] = table.add(title, label, "Fy", lat0, fitted_classic(res), len(res.stages[0].fitted),
                              build_classic(name), "illustrative set", t, timing=timing)
    return out


def longitudinal_fits(table: Table, lon0: TyreData, comb: TyreData) -> dict:
    """Fx at alpha = 0 (sine, polynomial, Dugoff) and Dugoff's joint combined-slip fit."""
    out = {}
    start_fx = sine_fx_start()
    t0 = time.perf_counter()
    res = fit_classic(lon0, "pacejka87_fx", start=start_fx)
    t = time.perf_counter() - t0
    out["sine_fx_coef"] = effective_sine(res.values, "x")
    out["sine_fx"] = table.add("Pacejka 1987 (sine)", "Fx, alpha = 0", "Fx", lon0, fitted_classic(res, start=start_fx),
                               len(res.stages[0].fitted), build_classic("pacejka87_fx", start_fx),
                               "illustrative start", t)
    t0 = time.perf_counter()
    pset, rep = fit_polynomial(lon0, "Fx")
    t = time.perf_counter() - t0
    out["poly_fx_C"] = rep.C[0]
    out["poly_fx"] = table.add("polynomial (cubic)", "Fx, alpha = 0", "Fx", lon0,
                               build_classic("polynomial_fx", parameters=pset), 4, None, "linear LS: no start", t)
    t0 = time.perf_counter()
    res = fit_classic(lon0, "dugoff")
    t = time.perf_counter() - t0
    out["dugoff_fx"] = table.add("Dugoff", "Fx, alpha = 0", "Fx", lon0, fitted_classic(res), len(res.stages[0].fitted),
                                 build_classic("dugoff"), "illustrative set", t)
    t0 = time.perf_counter()
    res = fit_classic(comb, "dugoff", joint=True)
    t = time.perf_counter() - t0
    dug = fitted_classic(res)
    p = len(res.stages[0].fitted)
    for ch in ("Fx", "Fy"):
        d = subset(comb, np.ones(len(comb)), ch)
        out[f"dugoff_comb_{ch.lower()}"] = table.add(
            "Dugoff", "combined (all alpha, s), joint Fx + Fy", ch, d, dug, p, build_classic("dugoff"),
            "illustrative set", t if ch == "Fx" else np.nan, n_free=p * len(d) / len(comb))
    out["dugoff_comb_values"] = {k: res.values[k] for k in ("C_x", "C_y", "mu0", "eps")}
    return out


def relabel(lat0: TyreData, old_deg: float, new_deg: float) -> TyreData:
    """The s = 0 points with the row labelled ``old_deg`` read as ``new_deg``."""
    a = lat0.inputs["alpha"].copy()
    a[np.isclose(a, np.radians(old_deg))] = np.radians(new_deg)
    return TyreData({**lat0.inputs, "alpha": a}, lat0.outputs, lat0.lines, lat0.source)


# ------------------------------------------------------------------------------------------
# main
# ------------------------------------------------------------------------------------------

def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA, help="folder with fx_vs_slip.csv, fy_vs_slip.csv "
                    "(used only without camber.io.tyre_data)")
    ap.add_argument("--points", type=int, default=100_000, help="points for the evaluation timing")
    args = ap.parse_args(argv)

    data, origin = appendix_a(args.data)
    kap, alp = data.inputs["kappa"], data.inputs["alpha"]
    lat0 = subset(data, np.abs(kap) < 1e-9, "Fy")                 # 5 points
    lon0 = subset(data, np.abs(alp) < 1e-9, "Fx")                  # 10 points
    comb = data.select(np.isfinite(data.outputs["Fx"]) | np.isfinite(data.outputs["Fy"]))

    table = Table(args.points)
    lat = lateral_fits(table, lat0, "Fy, s = 0")
    lon = longitudinal_fits(table, lon0, comb)
    sens = Table(args.points)
    lat6 = lateral_fits(sens, relabel(lat0, 8.0, 6.0), "Fy, s = 0, 8 deg row read as 6 deg", timing=False)

    print(f"Maalej (1988) model comparison on Appendix A ({origin}); Fz = 800 lbf, 20 mph.\n")
    print(table.markdown())
    print("\nSensitivity: the lateral row labelled 8 deg read as 6 deg (OCR doubt):\n")
    print(sens.markdown())
    print("\nFitted models at 800 lbf (source units: SAE axes, lbf, deg; slip ratio s = -kappa):")
    for label, key in (("Table 3.3", "sine_coef_table33"), ("typical", "sine_coef_typical")):
        cf = lat[key]
        print(f"  sine Fy, start {label}: B = {cf['B']:.5g} /deg, C = {cf['C']:.5g}, D = {cf['D']:.5g} lbf, "
              f"E = {cf['E']:.5g} (B C D = {cf['B'] * cf['C'] * cf['D']:.1f} lbf/deg)")
    cf = lon["sine_fx_coef"]
    print(f"  sine Fx (braking): B = {cf['B']:.5g}, C = {cf['C']:.5g}, D = {cf['D']:.5g} lbf, E = {cf['E']:.5g}")
    print(f"  polynomial Fy (mirrored data): C_0..C_3 = {np.array2string(lat['poly_C'], precision=5)}")
    print(f"  polynomial Fy (one-sided, C_0 free): C_0..C_3 = {np.array2string(lat['poly_offset_C'], precision=5)}")
    print(f"  polynomial Fx (braking): A_x..D_x = {np.array2string(lon['poly_fx_C'], precision=5)}")
    v = lon["dugoff_comb_values"]
    print(f"  Dugoff, joint combined fit: C_x = {v['C_x']:.0f} N, C_y = {v['C_y']:.0f} N/rad, mu0 = {v['mu0']:.3f}, "
          f"eps = {v['eps']:.4f} s/m")

    def ranking(tab, source):
        """Each model's best fitted row (lowest RMSE; lowest s separately) on the s = 0 points."""
        rmse_best, se_best = {}, {}
        for r in tab.rows:
            if r["channel"] != "Fy" or r["p"] == 0 or "one-sided" in r["data"] or not r["data"].startswith("Fy, s = 0"):
                continue
            rmse_best[r["model"]] = min(rmse_best.get(r["model"], np.inf), r["rmse"])
            se_best[r["model"]] = min(se_best.get(r["model"], np.inf), r["se"])
        for what, best in (("RMSE", rmse_best), ("s = sqrt(SSR/(N-p))", se_best)):
            order = sorted(best, key=best.get)
            print(f"Ranking, {source}, by {what} [lbf]: "
                  + ", ".join(f"({i + 1}) {m} {best[m] / LBF:.1f}" for i, m in enumerate(order)))

    print()
    ranking(table, "Fy at s = 0")
    ranking(sens, "Fy at s = 0, 8 deg read as 6 deg")
    def rmses(d):
        return {k: round(v / LBF, 3) for k, v in d.items() if isinstance(v, float) and not k.endswith("_s")}

    record = {**rmses({**lat, **lon}), **{f"{k}_6deg": v for k, v in rmses(lat6).items()}}
    # No speed ratio: a 1988 CPU time on other hardware and data is no baseline for this run.
    summary = {"benchmark": "maalej_comparison", "camber_s": round(lat["sine_fit_s"], 4), "baseline_s": None,
               "ratio": None, "maalej_1988_sine_fit_cpu": 9.73,
               "baseline": "Maalej 1988 reported CPU time of the sine fit, 9.73 (unit not stated; 1988 "
                           "hardware, SAS NLIN, his three-load data): not a like-for-like baseline",
               "rmse_lbf": record}
    print(json.dumps(summary))
    if _TMP is not None:
        shutil.rmtree(_TMP, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
