"""The fit report: data against the fitted model per load and camber, and a summary table.

Figures are drawn on :class:`matplotlib.figure.Figure` objects with the shared style of
:mod:`camber.plot_style` (no pyplot; the matplotlib backend is never touched).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from camber import plot_style as ps
from camber.codegen.files import atomic_write
from camber.ocp.fitting import FitResult, TyreData

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["write_report", "stage_figure"]

_SLIP = {"pure_x": "kappa", "pure_y": "alpha", "with_alpha": "kappa", "with_kappa": "kappa", "all": "alpha"}


def _model_values(result: FitResult, data: TyreData, stage) -> np.ndarray:
    """The fitted model's stage output at the data points (Magic Formula or classic)."""
    from camber.codegen.tyres import compile_tyre
    from camber.symbolic.tyres import magic_formula

    if result.model in ("mf52", "mf61", "mf62"):
        model = magic_formula(result.values, result.model, combined=True)
    else:
        from camber.symbolic.tyres.classic import build_classic
        from camber.symbolic.parameters import Parameter, ParameterSet

        base = build_classic(result.model)
        model = build_classic(result.model, ParameterSet(result.model, [
            Parameter(k, float(result.values.get(k, base.parameters[k].value)), base.parameters[k].unit)
            for k in base.parameters]))
    t = compile_tyre(model)
    U = data.input_matrix(result.values.get("LONGVL", 10.0), result.values.get("NOMPRES", 0.0) or 0.0)
    return t.forces(*U[:6], outputs=(stage.output,))[stage.output]


def stage_figure(result: FitResult, data: TyreData, stage_result) -> Figure:
    """Data against the fitted model for one stage of a fit, as a :class:`matplotlib.figure.Figure`.

    One panel per camber (up to 6), one colour per load (up to 8): the measured points as dots and
    the fitted model at the same inputs as a line, against the stage's slip quantity.  Display units
    of :mod:`camber.plot_style`: slip angle in deg, forces in kN, moments in N m.

    Parameters
    ----------
    result : FitResult
        From :func:`camber.fit`.
    data : TyreData
        The data that were fitted.
    stage_result : StageResult
        One of ``result.stages``.

    Returns
    -------
    matplotlib.figure.Figure
        Per panel, for each load: the data line (``marker="."``, no line) then the model line, both
        sorted by slip.
    """
    from camber.ocp.fitting.stages import MF_STAGES

    s = stage_result
    stage = MF_STAGES.get(s.name)
    points = stage.points if stage is not None else "all"
    mask = (stage.select(data.inputs) if stage is not None else np.ones(len(data), bool)) & \
        np.isfinite(data.outputs.get(s.channel, np.full(len(data), np.nan)))
    sub = data.select(mask)
    model = _model_values(result, sub, stage or s)
    slip = _SLIP[points]
    x = sub.inputs[slip]
    xs = ps.to_display(x, "angle") if slip == "alpha" else x
    kind = "force" if s.channel.startswith("F") else "moment"
    g = np.round(ps.to_display(sub.column("gamma"), "angle"), 1)
    fz = sub.inputs["Fz"]
    cambers = sorted(set(g.tolist()))[:6]
    loads = sorted(set(np.round(fz, -1).tolist()))[:8]
    with ps.style():
        fig = ps.new_figure(len(cambers), 1, width=4.2 * len(cambers), height=3.6)
        axes = fig.subplots(1, len(cambers), squeeze=False, sharey=True)
        for ax, cam in zip(axes[0], cambers):
            for i, load in enumerate(loads):
                m = (g == cam) & (np.round(fz, -1) == load)
                if not m.any():
                    continue
                order = np.argsort(xs[m])
                ax.plot(xs[m][order], ps.to_display(sub.outputs[s.channel][m][order], kind), ".", ms=2,
                        color=f"C{i}", alpha=0.5)
                ax.plot(xs[m][order], ps.to_display(model[m][order], kind), "-", color=f"C{i}", lw=1,
                        label=f"Fz {ps.to_display(load, 'force'):.2f} kN")
            ax.set(title=f"gamma {cam:g} deg",
                   xlabel=ps.axis_label(slip, "angle") if slip == "alpha" else f"{slip} [-]")
        axes[0, 0].set_ylabel(ps.axis_label(s.channel, kind))
        axes[0, -1].legend()
        fig.suptitle(f"{result.model} stage {s.name}: {s.channel}, RMSE {s.rmse:.3g} "
                     f"{'N' if kind == 'force' else 'N m'}")
    return fig


def write_report(result: FitResult, data: TyreData, out, force: bool = False, written=None) -> Path:
    """Write ``out/report.md`` and one PNG per stage (:func:`stage_figure`).

    Parameters
    ----------
    result : FitResult
        From :func:`camber.fit`.
    data : TyreData
        The data that were fitted.
    out : str or Path
        Directory (created if needed).
    force : bool
        Replace an existing ``report.md``.
    written : str or Path, optional
        The fitted file already written, named in the report.

    Returns
    -------
    Path
        ``out/report.md``.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lines = [f"# Fit report: {result.model}", "",
             f"Data: {data.source or 'in memory'} ({len(data)} points). Solver {result.solver}, "
             f"{result.seconds:.2f} s in all." + (f" Fitted set written to `{written}`." if written else ""), "",
             result.table(), ""]
    lines += [f"- note: {n}" for n in result.notes]
    for s in result.stages:
        png = ps.save_png(stage_figure(result, data, s), out / f"fit_{s.name}.png", force=True, dpi=90)
        lines += ["", f"## Stage {s.name}: {s.channel}", "", s.line(), "", f"![{s.name}]({png.name})", "",
                  "| Fz [N] | gamma [deg] | points | RMSE |", "|---|---|---|---|"]
        lines += [f"| {gr['Fz']:.0f} | {np.degrees(gr['gamma']):.1f} | {gr['n']} | {gr['rmse']:.4g} |" for gr in s.groups]
        lines += ["", "| coefficient | start | fitted | 95 % CI (+/-) |", "|---|---|---|---|"]
        lines += [f"| {k} | {s.start[k]:.6g} | {v:.6g} | {s.ci[k]:.3g} |" for k, v in s.values.items()]
        if s.held:
            lines += ["", f"Not determined by these data (kept at their start values): {', '.join(s.held)}."]
    report = out / "report.md"
    with atomic_write(report, "w", force=True) as fh:
        fh.write("\n".join(lines) + "\n")
    return report
