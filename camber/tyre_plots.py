"""Standard tyre plots: Fy-alpha (loads, cambers), Fx-kappa, Mz-alpha, combined-slip envelope.

Each figure is drawn from :meth:`CompiledTyre.forces` on whole arrays, on a
:class:`matplotlib.figure.Figure` (no pyplot, the matplotlib backend is never touched), in the
display units of :mod:`camber.plot_style`: angles in deg, forces in kN, moments in N m, slip
ratio dimensionless; signs are ISO-W (positive alpha gives negative Fy).

:func:`tyre_figures` returns the figures (to show in a notebook or to restyle);
:func:`plot_tyre` writes them as PNG files.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from camber import plot_style as ps
from camber.codegen.files import check_writable
from camber.codegen.tyres import CompiledTyre

__all__ = ["plot_tyre", "tyre_figures", "nominal_load", "FIGURES", "FILES", "SWEEPS"]

#: Keys of :func:`tyre_figures`, in the order of :data:`FILES`.
FIGURES = ("fy_alpha", "fx_kappa", "mz_alpha", "combined")
#: File names :func:`plot_tyre` writes: ``tyre_<key>.png``.
FILES = tuple(f"tyre_{key}.png" for key in FIGURES)
#: The sweeps drawn (SI): slip angles [rad], longitudinal slips [-], load factors of the nominal
#: load [-], inclination angles [rad], the slip angles [rad] and slip range [-] of the combined plot.
SWEEPS = {
    "alpha": np.radians(np.linspace(-15.0, 15.0, 301)),
    "kappa": np.linspace(-0.3, 0.3, 301),
    "load_factors": (0.5, 1.0, 1.5),
    "gamma": np.radians((-4.0, 0.0, 4.0)),
    "combined_alpha": np.radians((1.0, 2.0, 4.0, 8.0, 12.0)),
    "combined_kappa": np.linspace(-0.5, 0.5, 401),
}


def nominal_load(tyre: CompiledTyre) -> float:
    """FNOMIN for a Magic Formula tyre, else the model's own nominal load, else 4000 N.

    Parameters
    ----------
    tyre : CompiledTyre

    Returns
    -------
    float
        Nominal vertical load [N].
    """
    prm = tyre.model.parameters
    if "FNOMIN" in prm:
        return prm["FNOMIN"].value
    return float(tyre.model.options.get("nominal_load", 4000.0))


def _legend_load(Fz: float) -> str:
    return f"Fz = {ps.to_display(Fz, 'force'):.2f} kN"


def tyre_figures(tyre: CompiledTyre, title: str = "") -> dict:
    """The four standard tyre figures as :class:`matplotlib.figure.Figure` objects.

    Parameters
    ----------
    tyre : CompiledTyre
        From :func:`camber.tyre`.
    title : str
        Shown in every figure's title (default the tyre's name).

    Returns
    -------
    dict of str to matplotlib.figure.Figure
        Keys :data:`FIGURES`: ``"fy_alpha"`` (two panels: Fy against alpha at 0.5, 1 and 1.5 times
        the nominal load, zero camber; and at camber -4, 0, 4 deg at the nominal load), ``"fx_kappa"``
        (Fx against kappa per load), ``"mz_alpha"`` (Mz against alpha per load), ``"combined"`` (Fy
        against Fx for kappa from -0.5 to 0.5 at slip angles 1, 2, 4, 8, 12 deg, nominal load, with the
        friction ellipse of the pure-slip peaks).  Line data are in display units: deg, kN, N m.
    """
    title = title or tyre.name
    F0 = nominal_load(tyre)
    loads = [f * F0 for f in SWEEPS["load_factors"]]
    a, k = SWEEPS["alpha"], SWEEPS["kappa"]
    a_deg = ps.to_display(a, "angle")
    kN = ps.unit("force")
    figures = {}
    with ps.style():
        fig = ps.new_figure(2, 1)
        ax = fig.subplots(1, 2, sharey=True)
        for Fz in loads:
            ax[0].plot(a_deg, ps.to_display(tyre.forces(Fz, 0.0, a)["Fy"], "force"), label=_legend_load(Fz))
        for g in SWEEPS["gamma"]:
            ax[1].plot(a_deg, ps.to_display(tyre.forces(F0, 0.0, a, gamma=g)["Fy"], "force"),
                       label=f"gamma = {ps.to_display(g, 'angle'):g} deg")
        for axis, t in zip(ax, ("loads, zero camber", f"cambers, {_legend_load(F0)}")):
            axis.set(xlabel=ps.axis_label("slip angle alpha", "angle"), title=t)
            axis.legend()
        ax[0].set_ylabel(f"Fy [{kN}]")
        fig.suptitle(f"{title}: lateral force, pure slip")
        figures["fy_alpha"] = fig

        for key, x_plot, value, xlabel, ylabel, what in (
                ("fx_kappa", k, lambda Fz: ps.to_display(tyre.forces(Fz, k, 0.0)["Fx"], "force"),
                 "longitudinal slip kappa [-]", f"Fx [{kN}]", "longitudinal force"),
                ("mz_alpha", a_deg, lambda Fz: ps.to_display(tyre.forces(Fz, 0.0, a)["Mz"], "moment"),
                 ps.axis_label("slip angle alpha", "angle"), f"Mz [{ps.unit('moment')}]", "aligning moment")):
            fig = ps.new_figure()
            ax = fig.subplots()
            for Fz in loads:
                ax.plot(x_plot, value(Fz), label=_legend_load(Fz))
            ax.set(xlabel=xlabel, ylabel=ylabel, title=f"{title}: {what}, pure slip")
            ax.legend()
            figures[key] = fig

        fig = ps.new_figure(height=1.25 * ps.PANEL_SIZE[1])
        ax = fig.subplots()
        kk = SWEEPS["combined_kappa"]
        for alpha in SWEEPS["combined_alpha"]:
            r = tyre.forces(F0, kk, alpha)
            ax.plot(ps.to_display(r["Fx"], "force"), ps.to_display(r["Fy"], "force"),
                    label=f"alpha = {ps.to_display(alpha, 'angle'):g} deg, kappa -0.5..0.5")
        pure_x = ps.to_display(np.abs(tyre.forces(F0, k, 0.0)["Fx"]).max(), "force")
        pure_y = ps.to_display(np.abs(tyre.forces(F0, 0.0, a)["Fy"]).max(), "force")
        th = np.linspace(0, 2 * np.pi, 200)
        ax.plot(pure_x * np.cos(th), pure_y * np.sin(th), "k--", lw=0.8, label="friction ellipse of pure-slip peaks")
        ax.set(xlabel=f"Fx [{kN}]", ylabel=f"Fy [{kN}]", title=f"{title}: combined slip at {_legend_load(F0)}")
        ax.axis("equal")
        ax.legend(loc="upper center")
        figures["combined"] = fig
    return figures


def plot_tyre(tyre: CompiledTyre, out: str | Path, force: bool = False, title: str = "") -> list[Path]:
    """Write the four standard figures of :func:`tyre_figures` as PNG files into directory ``out``.

    Parameters
    ----------
    tyre : CompiledTyre
        From :func:`camber.tyre`.
    out : str or Path
        Directory (created if needed).
    force : bool
        Replace existing files; otherwise an existing file is an error, raised before any is written.
    title : str
        Shown in every figure's title (default the tyre's name).

    Returns
    -------
    list of Path
        The files written, in :data:`FILES` order.
    """
    out = Path(out)
    paths = [out / name for name in FILES]
    for p in paths:                                     # refuse before writing anything
        check_writable(p, force)
    out.mkdir(parents=True, exist_ok=True)
    figures = tyre_figures(tyre, title)
    for key, path in zip(FIGURES, paths):
        ps.save_png(figures[key], path, force=force)
    return paths
