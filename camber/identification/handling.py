"""``vehicle-handling``: parameters of a compiled vehicle model from manoeuvre time histories.

The mathematics is in :mod:`camber.ocp.identification.estimation` (multiple-shooting estimation:
the states free at the shooting nodes, the model integrated between them by RK4 with the inputs
linear between samples, the measured signals' residuals divided by their noise sigma; standard
deviations from the Gauss-Newton covariance; an identifiability test on the rank of the
sensitivity, so an unidentifiable parameter is reported as such, never with a value).

Data: one CSV file per run (a step steer, a sine steer, a steady circle ...), all sharing the
parameters.  Columns: ``t`` [s]; the model's inputs by name (missing inputs are 0); the measured
signals by name (the model's states or outputs); SI, or a unit suffix as in every camber CSV
(``delta_f_deg``).  Every measured state's first sample
starts the guess of the initial state, which is estimated too.  A row with a missing or
non-numeric value is an error naming the file, line and column (a time history has no gaps).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from camber.maneuvers.base import ManeuverResult
from camber.symbolic.errors import CamberError, one_of

from . import Identification, Option
from ._common import data_items, rows_csv

__all__ = ["VehicleHandling", "read_run"]


def read_run(path, cm) -> dict:
    """One run for :func:`~camber.ocp.identification.estimation.estimate` from a CSV file (SI).

    Raises
    ------
    CamberError
        No ``t`` column, a missing or non-numeric value (file, line and column named), time not
        increasing.
    """
    from camber.io.table import read_rows, read_table

    path = Path(path)
    table = read_table(path, required=("t",))
    if table.dropped:
        _, names, rows = read_rows(path)
        line = table.dropped[0]
        cells = next(c for n, c in rows if n == line)
        col = next((names[i] for i, c in enumerate(cells) if not _number(c)), names[min(len(cells), len(names) - 1)])
        raise CamberError(f"{path}: line {line}: column '{col}' has a missing or non-numeric value "
                          f"({len(table.dropped)} such row(s); a time history needs every sample)")
    t = np.asarray(table["t"], float)
    if t.size < 3 or np.any(np.diff(t) <= 0):
        raise CamberError(f"{path}: column 't' must increase strictly over at least 3 samples")
    inputs = {n: np.asarray(table[n], float) for n in cm.input_names if n in table}
    signals = {n: np.asarray(v, float) for n, v in table.columns.items() if n != "t" and n not in inputs}
    x0 = {n: float(v[0]) for n, v in signals.items() if n in cm.state_names}
    return {"name": str(path), "t": t, "inputs": inputs, "measurements": signals, "x0": x0}


def _number(cell: str) -> bool:
    try:
        return np.isfinite(float(cell))
    except ValueError:
        return False


def _names(text, what: str) -> list[str]:
    if text is None or not str(text).strip():
        return []
    return [s.strip() for s in str(text).split(",") if s.strip()]


def _sigma(text, measured: list[str]):
    """``None`` (estimate), one number, or ``{signal: sigma}`` from 'r=0.001,a_y=0.05'."""
    if text is None or str(text).strip() in ("", "auto"):
        return None
    s = str(text)
    if "=" not in s:
        v = float(s)
        if not (np.isfinite(v) and v > 0):
            raise CamberError(f"option 'sigma': must be positive, got {s!r}")
        return v
    out = {}
    for part in _names(s, "sigma"):
        k, _, v = part.partition("=")
        k = k.strip()
        if k not in measured:
            raise one_of("option 'sigma': signal", k, measured, sort=False)
        try:
            out[k] = float(v)
        except ValueError:
            raise CamberError(f"option 'sigma': '{part}' is not NAME=NUMBER") from None
        if not (np.isfinite(out[k]) and out[k] > 0):
            raise CamberError(f"option 'sigma': {k} must be positive, got {v!r}")
    missing = [m for m in measured if m not in out]
    if missing:
        raise CamberError(f"option 'sigma': no sigma for {', '.join(missing)} (give every measured signal one, "
                          f"or one number for all, or 'auto')")
    return out


class VehicleHandling(Identification):
    """Model parameters from manoeuvre runs (module docstring).

    Metrics: ``rank`` (of the weighted sensitivity), ``parameters``, ``unidentifiable``,
    ``condition`` (largest / smallest singular value of the identified directions),
    ``normalised_residual_rms`` (about 1 when the fit and the sigmas are right), per signal
    ``residual_rms_<signal>``, ``iterations``, ``status``; ``estimates.csv`` (name, unit, value,
    std, 95 % interval, identifiable) and one ``fit_<run>.csv`` per run (the measured signals and
    the estimated states).
    """

    name = "vehicle-handling"
    description = ("model parameters (cornering stiffnesses, yaw inertia, CG height, roll stiffness, tyre scaling "
                   "factors ...) from manoeuvre time histories by multiple-shooting estimation")
    source = "issue 14; multiple-shooting parameter estimation (Bock 1983)"
    needs_model = True
    options = {
        "estimate": Option("", "", "the parameters to estimate, comma-separated (camber models lists a model's)"),
        "measured": Option("", "", "the measured signals fitted, comma-separated (default: every data column that "
                                   "is a state or an output of the model)"),
        "sigma": Option("auto", "SI", "noise sigma of the measured signals: one number, NAME=VALUE,... or 'auto' "
                                      "(estimated from a first fit's residuals)"),
        "substeps": Option(2, "", "RK4 steps per sample interval"),
        "intervals": Option(None, "", "shooting intervals per run (default: one per sample interval)"),
        "max_iter": Option(200, "", "IPOPT iteration limit"),
        "steady": Option(False, "", "fit every run as a steady state f(x, u, p) = 0 (steady circles: a run without "
                                    "transients cannot fix free initial states)"),
    }

    def run(self, data, cm=None, params=None, progress=None) -> ManeuverResult:
        """Estimate from the runs in ``data`` (CSV paths, or run dicts as ``estimate`` takes)."""
        from camber.ocp.identification.estimation import estimate

        if cm is None:
            raise CamberError(f"identification '{self.name}' needs a model (--model)")
        items = data_items(data, f"identification '{self.name}'")
        runs = [dict(r) if isinstance(r, dict) else read_run(r, cm) for r in items]
        names = _names(self.estimate, "estimate")
        if not names:
            raise CamberError(f"identification '{self.name}': option 'estimate' names no parameter (e.g. "
                              f"--problem-option estimate={','.join(cm.parameter_names[:2])})")
        measured = _names(self.measured, "measured")
        if not measured:
            known = set(cm.state_names) | set(cm.output_names)
            measured = [n for n in runs[0]["measurements"] if n in known]
            if not measured:
                raise CamberError(f"{runs[0]['name']}: no column is a state or output of model '{cm.name}' "
                                  f"(columns: {', '.join(runs[0]['measurements']) or 'none'})")
        for r in runs:
            for m in measured:
                if m not in r["measurements"]:
                    raise CamberError(f"{r['name']}: no column '{m}' (a measured signal)")
        kw = dict(substeps=int(self.substeps), N=None if self.intervals is None else int(self.intervals),
                  params=params, max_iter=int(self.max_iter), steady=bool(self.steady))
        sigma = _sigma(self.sigma, measured)
        notes = []
        if sigma is None:             # two passes: unit sigmas, then each signal's residual RMS
            if progress is not None:
                progress("first pass: the noise of each signal from its residuals")
            first = estimate(cm, runs, names, measured, 1.0, **kw)
            sigma = {m: max(float(first.residual_rms[m]), 1e-12) for m in measured}
            notes.append("sigma estimated from a first fit's residual RMS: " +
                         ", ".join(f"{m} {v:.3g}" for m, v in sigma.items()))
        if progress is not None:
            progress(f"estimating {', '.join(names)} from {len(runs)} run(s)")
        res = estimate(cm, runs, names, measured, sigma, **kw)
        rows = []
        for i, n in enumerate(res.names):
            lo, hi = res.interval[n] if res.identifiable[n] else (float("nan"), float("nan"))
            rows.append({"parameter": n, "unit": res.units[i], "value": res.values[n], "std": res.std[n],
                         "ci95_low": lo, "ci95_high": hi, "identifiable": bool(res.identifiable[n]),
                         "start": float(res.start[i])})
        sv = np.asarray(res.singular_values, float)
        ident = sv[:res.rank] if res.rank else sv[:0]
        metrics = {"parameters": len(names), "rank": int(res.rank),
                   "unidentifiable": [n for n in names if not res.identifiable[n]],
                   "condition": float(ident[0] / ident[-1]) if ident.size else float("nan"),
                   "normalised_residual_rms": float(res.residual_rms["normalised"]),
                   "iterations": int(res.iterations), "status": res.status}
        units = {k: "" for k in metrics}
        for m in measured:
            metrics[f"residual_rms_{m}"] = float(res.residual_rms[m])
            units[f"residual_rms_{m}"] = cm.units.get(m, "SI")
        for d in res.unidentifiable_directions():
            notes.append("unidentifiable from these data: " + ", ".join(f"{k} {v:+.3f}" for k, v in d.items()
                                                                        if abs(v) > 1e-3))
        docs = {"estimates.csv": rows_csv(rows)}
        for k, (r, states) in enumerate(zip(runs, res.states)):
            cols = {"t": r["t"], **{f"{m}_measured": r["measurements"][m] for m in measured},
                    **{f"{s}_estimated": v for s, v in states.items()}}
            stem = Path(str(r["name"])).stem or f"run{k}"
            docs[f"fit_{stem}.csv"] = rows_csv([{c: float(v[j]) for c, v in cols.items()} for j in range(len(r["t"]))],
                                               list(cols))
        result = self.result(cm.name, metrics=metrics, units=units, documents=docs, notes=notes,
                             passed=bool(res.success))
        result.estimation = res
        for r, states in zip(runs, res.states):
            shown = [m for m in measured if m in states]
            if shown:
                stem = Path(str(r["name"])).stem
                result.figures.append((f"fit_{stem}", lambda r=r, s=states, sh=shown: _fit_figure(r, s, sh)))
        return result


def _fit_figure(run: dict, states: dict, shown: list[str]):
    """Measured signals (dots) and the estimated trajectory (line) of one run."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(shown), 1, figsize=(7, 1.9 * len(shown) + 0.6), sharex=True, squeeze=False)
    for ax, m in zip(axes[:, 0], shown):
        ax.plot(run["t"], run["measurements"][m], ".", ms=2.5, color="0.55", label="measured")
        ax.plot(run["t"], states[m], "-", lw=1.2, label="estimated")
        ax.set_ylabel(m)
        ax.legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel("t [s]")
    fig.suptitle(f"{Path(str(run['name'])).name}: measured and estimated")
    fig.tight_layout()
    return fig
