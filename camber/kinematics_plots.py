"""Figures and design-value tables of suspension kinematics curves (:mod:`camber.kinematics`).

:func:`plot_curves` draws the figures a suspension design tool shows for a sweep, one PNG per
group of quantities (camber and toe, caster and KPI, scrub radius and trail, track and wheelbase
change, roll centre, motion ratios and wheel rate, anti-dive/squat, steer angles and Ackermann).

Conventions of the figures
--------------------------
* The sweep variable is on the **horizontal** axis of every panel, in display units: wheel travel
  in mm (bump +) for parallel travel, body roll angle in deg (left side up +) for opposite travel,
  rack travel in mm (to the left +) for the steering sweep.  ``sweep_axis="y"`` puts it on the
  vertical axis instead, in every panel of every figure (the "bump camber curve" layout with
  travel up the page).
* Per-wheel quantities show both wheels of the axle: left wheel solid, right wheel dashed.
* Every axis label carries the unit and the sign convention, e.g. ``camber [deg] (top out +)``,
  ``toe [deg] (toe-in +)``; the conventions are those of :mod:`camber.kinematics` (ISO 8855).
* The design position is marked by thin lines through zero of the sweep variable.

Figures are :class:`matplotlib.figure.Figure` objects in the shared style of :mod:`camber.plot_style`
(no pyplot; the matplotlib backend is never touched); :func:`curve_figures` returns them.
Files are written atomically (a temporary file in the same directory, then ``os.replace``) and
never replace an existing file unless ``force``; every name is checked before the first is written.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from camber import plot_style as ps
from camber.codegen.files import check_writable
from camber.kinematics import KinematicsCurves
from camber.symbolic.errors import CamberError
from camber.symbolic.kinematics.derivatives import SuspensionDerivatives
from camber.symbolic.kinematics.geometry import WHEELS

__all__ = ["plot_curves", "curve_figures", "figure_files", "plot_derivative_table", "derivative_table_figure", "summary_table", "derivative_table_text",
           "GROUPS", "LABELS", "ACKERMANN_MIN_STEER_DEG"]

#: Axis label (with the sign convention) of each quantity; units are added from the curves.
LABELS = {
    "travel": "wheel travel (bump +)",
    "roll_angle": "body roll angle (left side up +)",
    "rack": "rack travel (to the left +)",
    "camber": "camber (top out +)",
    "camber_ground": "camber to ground (top out +)",
    "toe": "toe (toe-in +)",
    "steer": "steer angle (to the left +)",
    "camber_gain": "camber gain d camber/d travel",
    "bump_steer": "bump steer d toe/d travel (toe-in +)",
    "caster": "caster (top rearward +)",
    "kpi": "KPI (top inward +)",
    "scrub_radius": "scrub radius (axis inboard of contact +)",
    "trail": "mechanical trail (axis ahead of contact +)",
    "half_track_change": "half-track change (outward +)",
    "track_change": "track change (wider +)",
    "wheelbase_change": "contact-point x change (forward +)",
    "roll_centre_height": "roll-centre height (above ground +)",
    "roll_centre_y": "roll-centre lateral position (left +)",
    "spring_motion_ratio": "spring motion ratio (compression/travel)",
    "damper_motion_ratio": "damper motion ratio (compression/travel)",
    "wheel_rate": "wheel rate",
    "anti_dive": "anti-dive",
    "anti_lift_braking": "anti-lift in braking",
    "anti_squat": "anti-squat",
    "anti_lift_traction": "anti-lift in traction",
    "ackermann": "Ackermann (100 = ideal, 0 = parallel)",
    "rack_gain": "rack gain d steer/d rack",
}

#: Axis labels of panels showing several quantities (of one unit); the legend names each curve.
_PANEL_LABELS = {
    ("half_track_change", "track_change"): "track, half-track change (wider +)",
    ("spring_motion_ratio", "damper_motion_ratio"): "motion ratio (compression/travel)",
    ("anti_dive", "anti_lift_braking"): "braking: anti-dive / anti-lift",
    ("anti_squat", "anti_lift_traction"): "traction: anti-squat / anti-lift",
}

#: Ackermann percentages are drawn where the inner wheel steers at least this much (deg): close to
#: straight ahead the ratio divides two small differences and static toe dominates it.
ACKERMANN_MIN_STEER_DEG = 3.0

#: Figure groups: (file key, title, panels); a panel is the tuple of quantities drawn on it.
#: A panel whose quantities are absent from the curves is left out, a figure without panels too.
_TRAVEL_GROUPS = (
    ("camber_toe", "camber and toe", (("camber",), ("camber_ground",), ("toe",))),
    ("gains", "camber gain and bump steer", (("camber_gain",), ("bump_steer",))),
    ("caster_kpi", "caster and KPI", (("caster",), ("kpi",))),
    ("scrub_trail", "scrub radius and trail", (("scrub_radius",), ("trail",))),
    ("track_wheelbase", "track and wheelbase change",
     (("half_track_change", "track_change"), ("wheelbase_change",))),
    ("roll_centre", "roll centre", (("roll_centre_height",), ("roll_centre_y",))),
    ("motion_ratio", "motion ratios and wheel rate",
     (("spring_motion_ratio", "damper_motion_ratio"), ("wheel_rate",))),
    ("anti", "anti-dive/lift/squat", (("anti_dive", "anti_lift_braking"), ("anti_squat", "anti_lift_traction"))),
)
_STEER_GROUPS = (
    ("steer", "steer angles and Ackermann", (("steer",), ("_outer_inner",), ("ackermann",), ("rack_gain",))),
    ("camber_toe", "camber and toe", (("camber",), ("toe",))),
    ("caster_kpi", "caster and KPI", (("caster",), ("kpi",))),
    ("scrub_trail", "scrub radius and trail", (("scrub_radius",), ("trail",))),
)
GROUPS = {
    "parallel-travel": tuple(g for g in _TRAVEL_GROUPS if g[0] != "roll_centre")
    + (("roll_centre", "roll-centre height", (("roll_centre_height",),)),),
    "opposite-travel": tuple(g for g in _TRAVEL_GROUPS if g[0] != "anti"),
    "steer": _STEER_GROUPS,
}


def _prefix(analysis: str, axle: str, prefix: str | None) -> str:
    return f"{analysis}_{axle}" if prefix is None else prefix


def figure_files(analysis: str, axle: str, prefix: str | None = None) -> list[str]:
    """Every file name :func:`plot_curves` may write for ``analysis`` on ``axle``.

    Which of them are written depends on the geometry (no spring, no anti-dive data, ...); this
    is the list to check for clashes before any work is done.
    """
    if analysis not in GROUPS:
        raise CamberError(f"no figures for analysis '{analysis}'; valid: {', '.join(GROUPS)}")
    p = _prefix(analysis, axle, prefix)
    return [f"{p}_{key}.png" for key, _, _ in GROUPS[analysis]]


def _wheels(curves: KinematicsCurves) -> tuple[str, str]:
    labels = [w for w in WHEELS if f"camber_{w}" in curves.columns]
    if len(labels) != 2:
        raise CamberError(f"{curves.analysis}: expected the two wheels of one axle, found {', '.join(labels) or 'none'}")
    return labels[0], labels[1]


def _series(curves: KinematicsCurves, name: str, wheels) -> list[tuple[str, str]]:
    """``(column, legend label)`` of a quantity: the two wheels, or the axle column."""
    if name in curves.columns:
        return [(name, "axle")]
    return [(f"{name}_{w}", f"{w} ({'left' if w[1] == 'L' else 'right'})")
            for w in wheels if f"{name}_{w}" in curves.columns]


def _axis_label(curves: KinematicsCurves, name: str, column: str) -> str:
    unit = {"pct": "%", "": "-"}.get(*(curves.display(column)[1],) * 2)
    return f"{LABELS.get(name, name)} [{unit}]"


def _sweep(curves: KinematicsCurves) -> tuple[np.ndarray, str]:
    x, unit = curves.display(curves.x)
    base = "travel" if curves.x.startswith("travel_") else curves.x
    return x, f"{LABELS.get(base, base)} [{unit}]"


def _finite(*arrays) -> bool:
    return any(np.isfinite(a).any() for a in arrays)


def _panels(curves: KinematicsCurves, panels, wheels) -> list[tuple]:
    out = []
    for quantities in panels:
        if quantities == ("_outer_inner",):
            if all(f"steer_{w}" in curves.columns for w in wheels):
                out.append(quantities)
            continue
        present = tuple(q for q in quantities if any(_finite(curves.columns[c]) for c, _ in _series(curves, q, wheels)))
        if present:
            out.append(present)
    return out


def _outer_inner(ax, curves: KinematicsCurves, wheels, ideal_ratio: float | None) -> None:
    """Outer against inner wheel steer angle for left and right turns, with parallel and ideal steer."""
    left, right = (np.degrees(curves.columns[f"steer_{w}"]) for w in wheels)
    turn_left = left > 0
    for mask, inner, outer, style, label in ((turn_left, left, right, "-", "left turn"),
                                             (~turn_left, -right, -left, "--", "right turn")):
        if mask.any():
            order = np.argsort(inner[mask])
            ax.plot(inner[mask][order], outer[mask][order], style, color="C0", label=label)
    top = max(1.0, float(np.nanmax(np.abs(np.concatenate([left, right])))))
    d = np.linspace(0.0, top, 100)
    ax.plot(d, d, ":", color="0.5", lw=1, label="parallel steer")
    if ideal_ratio is not None:
        with np.errstate(divide="ignore", invalid="ignore"):
            ideal = np.degrees(np.arctan(1.0 / (1.0 / np.tan(np.radians(d[1:])) + ideal_ratio)))
        ax.plot(d[1:], ideal, "-.", color="k", lw=1, label="ideal Ackermann")
    ax.set(xlabel="inner wheel steer [deg]", ylabel="outer wheel steer [deg]")


def curve_figures(curves: KinematicsCurves, sweep_axis: str = "x", geometry=None) -> dict:
    """The figures of a kinematics sweep as :class:`matplotlib.figure.Figure` objects, by group.

    Parameters
    ----------
    curves : KinematicsCurves
        From :func:`~camber.kinematics.parallel_travel`, :func:`~camber.kinematics.opposite_travel`
        or :func:`~camber.kinematics.steer_sweep`.
    sweep_axis : {"x", "y"}
        Axis of the sweep variable in every panel (default horizontal).
    geometry : VehicleGeometry, optional
        With both axles, the steering figure also shows the ideal Ackermann curve.

    Returns
    -------
    dict of str to matplotlib.figure.Figure
        Keyed by the group key of :data:`GROUPS` (``"camber_toe"``, ``"caster_kpi"``, ...), in
        :data:`GROUPS` order; groups without data are left out.  Line data are in the display units
        of :meth:`KinematicsCurves.display` (mm, deg), per-wheel lines labelled ``"FL (left)"``,
        ``"FR (right)"``.
    """
    if curves.analysis not in GROUPS:
        raise CamberError(f"plot_curves: no figures for analysis '{curves.analysis}'; valid: {', '.join(GROUPS)}")
    if sweep_axis not in ("x", "y"):
        raise CamberError(f"plot_curves: sweep_axis must be 'x' or 'y', got {sweep_axis!r}")
    wheels = _wheels(curves)
    ideal_ratio = None
    if geometry is not None and {"front", "rear"} <= set(geometry.axles):
        ideal_ratio = geometry.track(curves.axle) / geometry.wheelbase
    x, xlabel = _sweep(curves)
    name = curves.source.split(" (")[0] or "geometry"
    figures = {}
    with ps.style():
        for key, title, panels in GROUPS[curves.analysis]:
            present = _panels(curves, panels, wheels)
            if not present:
                continue
            cols = len(present) if len(present) <= 3 else (len(present) + 1) // 2
            rows = (len(present) + cols - 1) // cols
            fig = ps.new_figure(cols, rows, width=4.6 * cols, height=3.9 * rows + 0.3)
            axes = fig.subplots(rows, cols, squeeze=False).ravel()
            for ax in axes[len(present):]:
                ax.set_visible(False)
            for ax, quantities in zip(axes, present):
                if quantities == ("_outer_inner",):
                    _outer_inner(ax, curves, wheels, ideal_ratio)
                else:
                    _draw(ax, curves, x, xlabel, quantities, wheels, sweep_axis)
                ax.legend()
            heading = f"{name}: {curves.analysis}, {curves.axle} axle: {title}"
            fig.suptitle(heading if cols > 1 else heading.replace(": " + title, ":\n" + title),
                         fontsize=12 if cols > 1 else 10)
            figures[key] = fig
    return figures


def plot_curves(curves: KinematicsCurves, out_dir: str | Path, force: bool = False, prefix: str | None = None,
                sweep_axis: str = "x", geometry=None, dpi: int = ps.DPI) -> list[Path]:
    """Write the figures of a kinematics sweep (:func:`curve_figures`) as PNG files into ``out_dir``.

    Parameters
    ----------
    curves : KinematicsCurves
        From :func:`~camber.kinematics.parallel_travel`, :func:`~camber.kinematics.opposite_travel`
        or :func:`~camber.kinematics.steer_sweep`.
    out_dir : str or Path
        Directory (created if needed).
    force : bool
        Replace existing files; otherwise an existing file is an error, raised before any is written.
    prefix : str, optional
        File-name prefix; default ``"<analysis>_<axle>"``, giving e.g.
        ``parallel-travel_front_camber_toe.png``.
    sweep_axis : {"x", "y"}
        Axis of the sweep variable in every panel (default horizontal).
    geometry : VehicleGeometry, optional
        With both axles, the steering figure also shows the ideal Ackermann curve.
    dpi : int
        Resolution of the PNG files [dots per inch].

    Returns
    -------
    list of Path
        The files written, in :data:`GROUPS` order.
    """
    if curves.analysis not in GROUPS:
        raise CamberError(f"plot_curves: no figures for analysis '{curves.analysis}'; valid: {', '.join(GROUPS)}")
    if sweep_axis not in ("x", "y"):
        raise CamberError(f"plot_curves: sweep_axis must be 'x' or 'y', got {sweep_axis!r}")
    out = Path(out_dir)
    wheels = _wheels(curves)
    p = _prefix(curves.analysis, curves.axle, prefix)
    keys = [key for key, _, panels in GROUPS[curves.analysis] if _panels(curves, panels, wheels)]
    for key in keys:                                         # refuse before writing anything
        check_writable(out / f"{p}_{key}.png", force)
    figures = curve_figures(curves, sweep_axis=sweep_axis, geometry=geometry)
    out.mkdir(parents=True, exist_ok=True)
    return [ps.save_png(figures[key], out / f"{p}_{key}.png", force=force, dpi=dpi) for key in keys]


def _draw(ax, curves, x, xlabel, quantities, wheels, sweep_axis) -> None:
    ylabels = []
    colour = 0
    for q in quantities:
        for column, label in _series(curves, q, wheels):
            y, _ = curves.display(column)
            if q == "ackermann":                           # ill-conditioned near straight ahead
                left, right = (curves.columns[f"steer_{w}"] for w in wheels)
                inner = np.where(left > 0, left, -right)
                y = np.where(np.abs(inner) >= math.radians(ACKERMANN_MIN_STEER_DEG), y, np.nan)
            style = "--" if label.endswith("(right)") else "-"
            legend = label if len(quantities) == 1 else f"{LABELS.get(q, q).split(' (')[0]}, {label}"
            c = f"C{colour}"
            colour += 1
            if sweep_axis == "x":
                ax.plot(x, y, style, color=c, label=legend)
            else:
                ax.plot(y, x, style, color=c, label=legend)
        ylabels.append(_axis_label(curves, q, _series(curves, q, wheels)[0][0]))
    ylabel = ylabels[0]
    if len(quantities) > 1:
        unit = ylabels[0].rsplit(" [", 1)[1]
        ylabel = f"{_PANEL_LABELS.get(quantities, ' / '.join(quantities))} [{unit}"
    if sweep_axis == "x":
        ax.axvline(0.0, color="0.6", lw=0.7)
        ax.set(xlabel=xlabel, ylabel=ylabel)
    else:
        ax.axhline(0.0, color="0.6", lw=0.7)
        ax.set(xlabel=ylabel, ylabel=xlabel)


# ------------------------------------------------------------------------------ design-value tables

_DEG = 180 / math.pi
#: Rows of :func:`summary_table`: (label, column base, factor from SI, unit, analyses).
_SUMMARY_ROWS = (
    ("camber", "camber", _DEG, "deg", "pos"),
    ("toe (in +)", "toe", _DEG, "deg", "pos"),
    ("camber gain", "camber_gain", _DEG / 1e3, "deg/mm", "p"),
    ("bump steer (toe-in +)", "bump_steer", _DEG, "deg/m", "p"),
    ("caster", "caster", _DEG, "deg", "ps"),
    ("KPI", "kpi", _DEG, "deg", "ps"),
    ("scrub radius", "scrub_radius", 1e3, "mm", "ps"),
    ("mechanical trail", "trail", 1e3, "mm", "ps"),
    ("spring motion ratio", "spring_motion_ratio", 1.0, "-", "p"),
    ("damper motion ratio", "damper_motion_ratio", 1.0, "-", "p"),
    ("wheel rate", "wheel_rate", 1e-3, "N/mm", "p"),
    ("anti-dive", "anti_dive", 100.0, "%", "p"),
    ("anti-lift (braking)", "anti_lift_braking", 100.0, "%", "p"),
    ("anti-squat", "anti_squat", 100.0, "%", "p"),
    ("anti-lift (traction)", "anti_lift_traction", 100.0, "%", "p"),
    ("rack gain (steer per rack)", "rack_gain", _DEG / 1e3, "deg/mm", "s"),
    ("roll-centre height", "roll_centre_height", 1e3, "mm", "po"),
)


def _design_index(curves: KinematicsCurves) -> int:
    return int(np.argmin(np.abs(curves.columns[curves.x])))


def _slope(curves: KinematicsCurves, column: str) -> float:
    """d column / d sweep variable at the design point (central difference on the sweep), SI."""
    x, y = curves.columns[curves.x], curves.columns[column]
    i = _design_index(curves)
    lo, hi = max(i - 1, 0), min(i + 1, len(x) - 1)
    return float((y[hi] - y[lo]) / (x[hi] - x[lo]))


def summary_table(curves: KinematicsCurves) -> str:
    """The design-position numbers a designer quotes, one row per quantity, a column per wheel.

    Values at the design position (zero travel / roll / rack, the sweep point closest to it).
    Parallel travel: camber, toe, camber gain, bump steer, steering-axis geometry, motion ratios,
    wheel rate, anti-dive/squat, roll-centre height.  Opposite travel: camber, toe, roll camber
    (d camber to ground / d roll), roll steer (d toe / d roll), roll-centre height and lateral
    migration per degree of roll.  Steering sweep: steering-axis geometry, steer ratio, steer
    angles and Ackermann at the ends of the rack travel.  Slopes in the opposite-travel rows are
    central differences on the sweep.
    """
    wheels = _wheels(curves)
    key = {"parallel-travel": "p", "opposite-travel": "o", "steer": "s"}[curves.analysis]
    cols = curves.columns
    i0 = _design_index(curves)
    x0, xunit = curves.display(curves.x)
    lines = [f"{curves.analysis}, {curves.axle} axle ({curves.source}): "
             f"design position ({curves.x} = {x0[i0] + 0.0:g} {xunit})",
             f"  {'':<28}{'unit':<9}{wheels[0]:>11}{wheels[1]:>11}"]

    def row(label, unit, values):
        cells = "".join(f"{'' if v is None or not math.isfinite(v) else f'{v + 0.0:.4g}':>11}" for v in values)
        lines.append(f"  {label:<28}{unit:<9}{cells}")

    for label, base, factor, unit, where in _SUMMARY_ROWS:
        if key not in where:
            continue
        if base in cols:
            row(label, unit, [float(cols[base][i0]) * factor, None])
        elif any(f"{base}_{w}" in cols for w in wheels):
            row(label, unit, [float(cols[f"{base}_{w}"][i0]) * factor if f"{base}_{w}" in cols else None
                              for w in wheels])
    if key == "o":
        row("roll camber (to ground)", "deg/deg", [_slope(curves, f"camber_ground_{w}") for w in wheels])
        row("roll steer (toe-in +)", "deg/deg", [_slope(curves, f"toe_{w}") for w in wheels])
        row("roll-centre y migration", "mm/deg", [_slope(curves, "roll_centre_y") * 1e3 / _DEG, None])
    if key == "s":
        r = cols["rack"]
        for i in (int(np.argmin(r)), int(np.argmax(r))):
            row(f"steer at rack {r[i] * 1e3:+.0f} mm", "deg", [float(cols[f"steer_{w}"][i]) * _DEG for w in wheels])
            if "ackermann" in cols:
                row(f"Ackermann at rack {r[i] * 1e3:+.0f} mm", "%", [100 * float(cols["ackermann"][i]), None])
    return "\n".join(lines)


def derivative_table_text(table: SuspensionDerivatives) -> str:
    """The derivative table as text: one row per derivative, SI units, ISO 8855 axes."""
    wheels = table.wheels
    lines = [f"suspension derivatives ({table.source}), SI, ISO 8855 axes",
             f"  {'derivative':<18}{'unit':<8}" + "".join(f"{w:>13}" for w in wheels)]
    for name, unit, vals in table.rows():
        lines.append(f"  {name:<18}{unit or '-':<8}"
                     + "".join(f"{'' if math.isnan(vals[w]) else f'{vals[w] + 0.0:.5g}':>13}" for w in wheels))
    return "\n".join(lines)


def derivative_table_figure(table: SuspensionDerivatives):
    """A heat map of a derivative table as a :class:`matplotlib.figure.Figure` (see :func:`plot_derivative_table`).

    Parameters
    ----------
    table : SuspensionDerivatives
        From :func:`camber.kinematics.suspension_derivatives`.
    """
    rows = table.rows()
    if not rows:
        raise CamberError(f"{table.source}: the derivative table is empty")
    wheels = table.wheels
    values = np.array([[vals[w] for w in wheels] for _, _, vals in rows])
    scale = np.nanmax(np.abs(values), axis=1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(scale > 1e-12, values / scale, 0.0)
    with ps.style():
        fig = ps.new_figure(width=1.3 * len(wheels) + 2.6, height=0.28 * len(rows) + 1.2)
        ax = fig.subplots()
        ax.grid(False)
        ax.imshow(rel, cmap="coolwarm", vmin=-1, vmax=1, aspect="auto")
        for i in range(len(rows)):
            for j in range(len(wheels)):
                if math.isfinite(values[i, j]):
                    ax.text(j, i, f"{values[i, j]:.3g}", ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(wheels)), wheels)
        ax.set_yticks(range(len(rows)), [f"{n} [{u or '-'}]" for n, u, _ in rows], fontsize=7)
        ax.xaxis.tick_top()
        ax.set_title("suspension derivatives (SI, ISO 8855)", fontsize=9)
    return fig


def plot_derivative_table(table: SuspensionDerivatives, path: str | Path, force: bool = False,
                          dpi: int = ps.DPI) -> Path:
    """A heat map of a derivative table: rows d quantity / d mode, columns wheels (SI values written in).

    The colour of a cell is its value relative to the largest magnitude in its row (the rows
    have different units), blue negative, red positive.
    """
    path = check_writable(path, force)
    return ps.save_png(derivative_table_figure(table), path, force=force, dpi=dpi)
