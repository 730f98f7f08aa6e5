"""The fit report: data against the fitted model per load and camber, and a summary table."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from camber.codegen.files import atomic_write
from camber.ocp.fitting import FitResult, TyreData

__all__ = ["write_report"]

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


def write_report(result: FitResult, data: TyreData, out, force: bool = False, written=None) -> Path:
    """Write ``out/report.md`` and one PNG per stage (data dots, fit lines, one panel per camber,
    one colour per load)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from camber.ocp.fitting.stages import MF_STAGES

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lines = [f"# Fit report: {result.model}", "",
             f"Data: {data.source or 'in memory'} ({len(data)} points). Solver {result.solver}, "
             f"{result.seconds:.2f} s in all." + (f" Fitted set written to `{written}`." if written else ""), "",
             result.table(), ""]
    lines += [f"- note: {n}" for n in result.notes]
    for s in result.stages:
        stage = MF_STAGES.get(s.name)
        points = stage.points if stage is not None else "all"
        mask = (stage.select(data.inputs) if stage is not None else np.ones(len(data), bool)) & \
            np.isfinite(data.outputs.get(s.channel, np.full(len(data), np.nan)))
        sub = data.select(mask)
        model = _model_values(result, sub, stage or s)
        slip = _SLIP[points]
        x = sub.inputs[slip]
        xs = np.degrees(x) if slip == "alpha" else x
        g = np.round(np.degrees(sub.column("gamma")), 1)
        fz = sub.inputs["Fz"]
        cambers = sorted(set(g.tolist()))[:6]
        fig, axes = plt.subplots(1, len(cambers), figsize=(4.2 * len(cambers), 3.6), squeeze=False, sharey=True)
        loads = sorted(set(np.round(fz, -1).tolist()))[:8]
        for ax, cam in zip(axes[0], cambers):
            for i, load in enumerate(loads):
                m = (g == cam) & (np.round(fz, -1) == load)
                if not m.any():
                    continue
                order = np.argsort(xs[m])
                ax.plot(xs[m][order], sub.outputs[s.channel][m][order], ".", ms=2, color=f"C{i}", alpha=0.5)
                ax.plot(xs[m][order], model[m][order], "-", color=f"C{i}", lw=1, label=f"Fz {load:.0f} N")
            ax.set(title=f"gamma {cam:g} deg", xlabel=f"{slip} [{'deg' if slip == 'alpha' else '-'}]")
            ax.grid(alpha=0.3)
        axes[0, 0].set_ylabel(f"{s.channel} [{'N' if s.channel.startswith('F') else 'N m'}]")
        axes[0, -1].legend(fontsize=7)
        fig.suptitle(f"{result.model} stage {s.name}: {s.channel}, RMSE {s.rmse:.3g}")
        fig.tight_layout()
        png = out / f"fit_{s.name}.png"
        with atomic_write(png, "wb", force=True) as fh:
            fig.savefig(fh, format="png", dpi=90)
        plt.close(fig)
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
