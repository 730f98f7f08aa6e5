"""``suspension-derivatives``: Maalej's suspension derivatives from SPMD-style rig sweeps (§6.5).

The mathematics is in :mod:`camber.ocp.identification.rig` (weighted polynomial fits of every
measured column against the mode variable; the slope at the design point with its standard
deviation and 95 % interval).  This front end reads the bounce / roll sweep files, writes the
derivative table in the format Model B reads (``suspension_derivatives.csv``: ``camber
simulate maalej_b --option derivatives=...`` and :func:`camber.kinematics.read_derivative_table`
take it), the estimates with their uncertainties (``estimates.csv``) and one residual figure per
sweep.  SI units, ISO 8855 axes (camber and steer as rotations about +x and +z of the ground).
"""

from __future__ import annotations

import numpy as np

from camber.maneuvers.base import ManeuverResult
from camber.ocp.identification.rig import identify_derivatives

from . import Identification, Option
from ._common import data_items, rows_csv

__all__ = ["SuspensionDerivativesFromRig"]


class SuspensionDerivativesFromRig(Identification):
    """Suspension derivatives with confidence intervals from rig sweeps (module docstring).

    Metrics: ``derivatives`` (how many), ``worst_relative_std`` (largest std / |value| over the
    derivatives larger than 1e-9), ``worst_r2``; tables ``estimates.csv`` (one row per derivative
    and wheel: value, std, 95 % interval, fit degree, R^2, residual RMS, sigma, the column and file)
    and ``suspension_derivatives.csv`` (the table Model B reads).
    """

    name = "suspension-derivatives"
    description = ("suspension derivatives (Maalej 6.5) with confidence intervals from SPMD-style bounce and roll "
                   "sweeps, written as the derivative table Model B reads")
    source = "Maalej 1988, section 6.5 (derivatives by statistical analysis of SPMD data)"
    options = {
        "degree": Option("2", "", "polynomial degree of each fit, or 'auto' (least AICc per column)"),
        "sigma": Option(None, "SI", "known 1-sigma measurement noise of every column (default: estimated per column "
                                    "from its residuals)"),
        "side_signed": Option(False, "", "camber_XX is side-signed camber (top outward +) and toe_XX toe-in"),
        "source": Option("", "", "provenance recorded in the table"),
    }

    def run(self, data, cm=None, params=None, progress=None) -> ManeuverResult:
        """Fit the sweeps in ``data`` (CSV paths or ``{mode: path or mapping}``)."""
        from camber.kinematics import write_derivative_table

        items = data_items(data, f"identification '{self.name}'")
        sweeps = items[0] if len(items) == 1 and isinstance(items[0], dict) else items
        degree = self.degree if str(self.degree) == "auto" else int(float(self.degree))
        if progress is not None:
            progress(f"fitting {len(sweeps)} sweep(s)")
        res = identify_derivatives(sweeps, degree=degree, sigma=self.sigma, source=self.source,
                                   side_signed=bool(self.side_signed))
        rows = res.rows()
        values = [r for r in rows if abs(r["value"]) > 1e-9]
        worst = max((r["std"] / abs(r["value"]) for r in values), default=float("nan"))
        r2 = [r["r2"] for r in rows if np.isfinite(r["r2"])]
        metrics = {"derivatives": len(rows), "worst_relative_std": float(worst),
                   "worst_r2": float(min(r2)) if r2 else float("nan")}
        units = {"derivatives": "", "worst_relative_std": "", "worst_r2": ""}
        import tempfile
        from pathlib import Path

        with tempfile.TemporaryDirectory() as tmp:
            table_text = write_derivative_table(res.table, Path(tmp) / "t.csv").read_text()
        result = self.result("rig", metrics=metrics, units=units,
                             documents={"estimates.csv": rows_csv(rows), "suspension_derivatives.csv": table_text})
        result.notes.append("suspension_derivatives.csv is the table Model B reads (read_derivative_table)")
        result.identification = res
        for mode in sorted({f.mode for f in res.fits.values()}):
            result.figures.append((f"residuals_{mode}", lambda m=mode: _residual_figure(res, m)))
        return result


def _residual_figure(res, mode: str):
    """Residuals of every fit of one sweep against the mode variable, one panel per quantity."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from camber.symbolic.kinematics.derivatives import QUANTITY_UNITS

    fits = [f for f in res.fits.values() if f.mode == mode]
    quantities = sorted({f.quantity for f in fits})
    fig, axes = plt.subplots(len(quantities), 1, figsize=(7, 1.8 * len(quantities) + 0.6), sharex=True, squeeze=False)
    for ax, q in zip(axes[:, 0], quantities):
        for f in (f for f in fits if f.quantity == q):
            ax.plot(f.x, f.residuals, ".", ms=3, label=f"{f.wheel} (deg {f.degree})")
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_ylabel(f"{q} residual\n[{QUANTITY_UNITS.get(q, 'SI')}]", fontsize=8)
        ax.legend(fontsize=7, ncol=4, loc="upper right")
    axes[-1, 0].set_xlabel(f"{mode} [SI]")
    fig.suptitle(f"rig sweep '{mode}': fit residuals")
    fig.tight_layout()
    return fig
