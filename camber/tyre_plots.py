"""Standard tyre plots: Fy-alpha (loads, cambers), Fx-kappa, Mz-alpha, combined-slip envelope.

Each figure is drawn from :meth:`CompiledTyre.forces` on whole arrays; angles are shown in
degrees, forces in N, moments in N m (ISO-W signs).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from camber.codegen.files import atomic_write
from camber.codegen.tyres import CompiledTyre

__all__ = ["plot_tyre", "nominal_load"]

FILES = ("tyre_fy_alpha.png", "tyre_fx_kappa.png", "tyre_mz_alpha.png", "tyre_combined.png")


def nominal_load(tyre: CompiledTyre) -> float:
    """FNOMIN for a Magic Formula tyre, else the model's own nominal load, else 4000 N."""
    prm = tyre.model.parameters
    if "FNOMIN" in prm:
        return prm["FNOMIN"].value
    return float(tyre.model.options.get("nominal_load", 4000.0))


def _save(fig, path: Path, force: bool) -> None:
    import matplotlib.pyplot as plt

    with atomic_write(path, "wb", force=force) as fh:
        fig.savefig(fh, format="png", dpi=100)
    plt.close(fig)


def plot_tyre(tyre: CompiledTyre, out: str | Path, force: bool = False, title: str = "") -> list[Path]:
    """Write the four standard figures into directory ``out``; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    title = title or tyre.name
    F0 = nominal_load(tyre)
    loads = [0.5 * F0, F0, 1.5 * F0]
    a = np.radians(np.linspace(-15, 15, 301))
    k = np.linspace(-0.3, 0.3, 301)
    paths = []

    fig, ax = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for Fz in loads:
        ax[0].plot(np.degrees(a), tyre.forces(Fz, 0.0, a)["Fy"], label=f"Fz = {Fz:.0f} N")
    for g in (-4.0, 0.0, 4.0):
        ax[1].plot(np.degrees(a), tyre.forces(F0, 0.0, a, gamma=np.radians(g))["Fy"], label=f"gamma = {g:g} deg")
    for axis, t in zip(ax, ("loads, zero camber", f"cambers, Fz = {F0:.0f} N")):
        axis.set(xlabel="slip angle alpha [deg]", title=t)
        axis.grid(alpha=0.3)
        axis.legend(fontsize=8)
    ax[0].set_ylabel("Fy [N]")
    fig.suptitle(f"{title}: lateral force, pure slip")
    fig.tight_layout()
    paths.append(out / FILES[0])
    _save(fig, paths[-1], force)

    sweeps = ((k, k, lambda Fz: tyre.forces(Fz, k, 0.0)["Fx"], "longitudinal slip kappa [-]", "Fx [N]",
               "longitudinal force", FILES[1]),
              (a, np.degrees(a), lambda Fz: tyre.forces(Fz, 0.0, a)["Mz"], "slip angle alpha [deg]", "Mz [N m]",
               "aligning moment", FILES[2]))
    for _, x_plot, value, xlabel, ylabel, what, fname in sweeps:   # one panel, one curve per load
        fig, ax = plt.subplots(figsize=(6, 4))
        for Fz in loads:
            ax.plot(x_plot, value(Fz), label=f"Fz = {Fz:.0f} N")
        ax.set(xlabel=xlabel, ylabel=ylabel, title=f"{title}: {what}, pure slip")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        paths.append(out / fname)
        _save(fig, paths[-1], force)

    fig, ax = plt.subplots(figsize=(6, 5))
    kk = np.linspace(-0.5, 0.5, 401)
    for deg in (1, 2, 4, 8, 12):
        r = tyre.forces(F0, kk, np.radians(deg))
        ax.plot(r["Fx"], r["Fy"], label=f"alpha = {deg} deg, kappa -0.5..0.5")
    pure_x = np.abs(tyre.forces(F0, k, 0.0)["Fx"]).max()
    pure_y = np.abs(tyre.forces(F0, 0.0, a)["Fy"]).max()
    th = np.linspace(0, 2 * np.pi, 200)
    ax.plot(pure_x * np.cos(th), pure_y * np.sin(th), "k--", lw=0.8, label="friction ellipse of pure-slip peaks")
    ax.set(xlabel="Fx [N]", ylabel="Fy [N]", title=f"{title}: combined slip at Fz = {F0:.0f} N")
    ax.axis("equal")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    paths.append(out / FILES[3])
    _save(fig, paths[-1], force)
    return paths
