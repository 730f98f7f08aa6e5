"""The figures show the computed numbers, and drawing them leaves the user's matplotlib alone.

* Tyre figures (:func:`camber.tyre_plots.tyre_figures`): every line's data equal the tyre's forces
  recomputed here at the same inputs (NumPy path ``tyre.forces`` and, for one curve, the CasADi
  ``tyre.function``), in the display units of :mod:`camber.plot_style` (deg, kN, N m), with ISO-W
  signs (positive alpha, negative Fy).
* Fit report figures (:func:`camber.fit_report.stage_figure`): the dots are the data and the lines
  the fitted model, recomputed from the fitted ``.tir`` file written by :func:`camber.fit`.
* Kinematics figures (:func:`camber.kinematics_plots.curve_figures`): the lines are the sweep's
  columns in mm and deg.
* :func:`plot_tyre`, :func:`write_report`, :func:`plot_curves` and :func:`plot_derivative_table`
  keep ``matplotlib.get_backend()`` and create no pyplot figures; the plot modules never import
  pyplot or call ``matplotlib.use``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import matplotlib
import numpy as np
import pytest

import camber
from camber import plot_style as ps
from camber.fit_report import stage_figure, write_report
from camber.io.tir import read_tir
from camber.io.tyre_data import synthetic_data
from camber.kinematics import KinematicSuspension, parallel_travel, suspension_derivatives
from camber.kinematics_plots import curve_figures, plot_curves, plot_derivative_table
from camber.symbolic.errors import CamberError
from camber.tyre_plots import FIGURES, FILES, SWEEPS, plot_tyre, tyre_figures

PACKAGE = Path(camber.__file__).parent
PLOT_MODULES = ("tyre_plots.py", "fit_report.py", "kinematics_plots.py", "plot_style.py")
FNOMIN = 6752.0                                 # mf61_example.tir [VERTICAL] FNOMIN (camber/data/tires/README.md)


@pytest.fixture(scope="module")
def tyre():
    return camber.tyre("mf61_example.tir")


@pytest.fixture(scope="module")
def figures(tyre):
    return tyre_figures(tyre, title="mf61_example.tir")


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    """A small Fy0 fit (one camber, three loads), its data and the fitted .tir file."""
    out = tmp_path_factory.mktemp("fit")
    data = synthetic_data("mf61_example.tir", mode="fy0", cambers_deg=(0.0, 2.0), noise=0.01, seed=3,
                          alpha_deg=tuple(np.linspace(-10, 10, 21)))
    result = camber.fit(data, model="mf61", mode="fy0", start="mf61_example.tir", out=out / "fitted.tir")
    return result, data, out / "fitted.tir"


@pytest.fixture(scope="module")
def sedan_front():
    return parallel_travel(KinematicSuspension("sedan"), "front", n=9)


def _lines(ax):
    return [(np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float), line.get_label())
            for line in ax.get_lines()]


# --- tyre figures -------------------------------------------------------------------------------

def test_tyre_figures_are_figures_without_pyplot(figures):
    from matplotlib.figure import Figure
    import matplotlib.pyplot as plt

    assert list(figures) == list(FIGURES)
    assert all(isinstance(f, Figure) for f in figures.values())
    assert plt.get_fignums() == []              # not registered with pyplot: no leak in a notebook session


def test_fy_alpha_lines_equal_the_tyre_forces(tyre, figures):
    assert read_tir(Path(camber.__file__).parent / "data" / "tires" / "mf61_example.tir").values_si()["FNOMIN"] == FNOMIN
    loads_ax, camber_ax = figures["fy_alpha"].axes
    assert loads_ax.get_ylabel() == "Fy [kN]" and loads_ax.get_xlabel() == "slip angle alpha [deg]"
    lines = _lines(loads_ax)
    assert len(lines) == 3
    for (x, y, label), factor in zip(lines, (0.5, 1.0, 1.5)):
        Fz = factor * FNOMIN
        assert label == f"Fz = {Fz / 1000:.2f} kN"
        np.testing.assert_allclose(x, np.linspace(-15, 15, 301), rtol=0, atol=1e-12)
        np.testing.assert_allclose(y, tyre.forces(Fz, 0.0, np.radians(x))["Fy"] / 1000.0, rtol=1e-12, atol=1e-12)
        # ISO-W: positive slip angle, negative lateral force; odd-ish about the origin
        assert y[x > 2].max() < 0 < y[x < -2].min()
    lines = _lines(camber_ax)
    assert [lab for _, _, lab in lines] == ["gamma = -4 deg", "gamma = 0 deg", "gamma = 4 deg"]
    for (x, y, _), g in zip(lines, (-4.0, 0.0, 4.0)):
        np.testing.assert_allclose(y, tyre.forces(FNOMIN, 0.0, np.radians(x), gamma=np.radians(g))["Fy"] / 1000.0,
                                   rtol=1e-12, atol=1e-12)


def test_fy_curve_agrees_with_the_casadi_function(tyre, figures):
    """The plotted numbers against the independent CasADi path (same SymPy source, other code)."""
    x, y, _ = _lines(figures["fy_alpha"].axes[0])[1]           # nominal load
    pick = slice(0, None, 25)
    alpha = np.radians(x[pick])
    u = np.zeros((7, alpha.size))
    u[0], u[2], u[4], u[5] = FNOMIN, alpha, tyre.defaults["vx"], tyre.defaults["p"]
    y_casadi = np.array(tyre.function.map(alpha.size)(u, tyre.parameter_values))[tyre.output_names.index("Fy")]
    np.testing.assert_allclose(y[pick] * 1000.0, y_casadi, rtol=1e-9, atol=1e-6)


def test_fx_mz_and_combined_lines_equal_the_tyre_forces(tyre, figures):
    ax = figures["fx_kappa"].axes[0]
    assert ax.get_ylabel() == "Fx [kN]"
    for (x, y, _), factor in zip(_lines(ax), (0.5, 1.0, 1.5)):
        np.testing.assert_allclose(x, SWEEPS["kappa"])
        np.testing.assert_allclose(y, tyre.forces(factor * FNOMIN, x, 0.0)["Fx"] / 1000.0, rtol=1e-12, atol=1e-12)
        assert y[x > 0.02].min() > 0                              # driving slip, driving force
    ax = figures["mz_alpha"].axes[0]
    assert ax.get_ylabel() == "Mz [N m]"
    for (x, y, _), factor in zip(_lines(ax), (0.5, 1.0, 1.5)):
        np.testing.assert_allclose(y, tyre.forces(factor * FNOMIN, 0.0, np.radians(x))["Mz"], rtol=1e-12, atol=1e-9)
    ax = figures["combined"].axes[0]
    lines = _lines(ax)
    assert len(lines) == 6                                        # five slip angles and the ellipse
    for (x, y, label), deg in zip(lines, (1, 2, 4, 8, 12)):
        assert label.startswith(f"alpha = {deg} deg")
        r = tyre.forces(FNOMIN, np.linspace(-0.5, 0.5, 401), math.radians(deg))
        np.testing.assert_allclose(x, r["Fx"] / 1000.0, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(y, r["Fy"] / 1000.0, rtol=1e-12, atol=1e-12)
    ex, ey, _ = lines[5]
    peak_x = np.abs(tyre.forces(FNOMIN, np.linspace(-0.3, 0.3, 301), 0.0)["Fx"]).max() / 1000.0
    assert ex.max() == pytest.approx(peak_x, rel=1e-9)


def test_classic_tyre_figure_uses_its_nominal_load():
    t = camber.tyre("pacejka87_fy")
    figs = tyre_figures(t)
    F0 = float(t.model.options.get("nominal_load", 4000.0))
    (x, y, label) = _lines(figs["fy_alpha"].axes[0])[1]
    assert label == f"Fz = {F0 / 1000:.2f} kN"
    np.testing.assert_allclose(y, t.forces(F0, 0.0, np.radians(x))["Fy"] / 1000.0, rtol=1e-12, atol=1e-12)


def test_plot_tyre_refuses_before_writing_anything(tyre, tmp_path):
    (tmp_path / FILES[-1]).write_bytes(b"keep")
    with pytest.raises(CamberError, match="exists"):
        plot_tyre(tyre, tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [FILES[-1]]
    assert (tmp_path / FILES[-1]).read_bytes() == b"keep"


# --- fit report ---------------------------------------------------------------------------------

def test_fit_report_dots_are_the_data_and_lines_the_fitted_tir(fitted):
    result, data, tir = fitted
    stage = result.stage("fy0")
    fig = stage_figure(result, data, stage)
    reread = camber.tyre(str(tir))                               # the written file, read back independently
    gamma = np.round(np.degrees(data.column("gamma")), 1)
    assert [ax.get_title() for ax in fig.axes] == ["gamma 0 deg", "gamma 2 deg"]
    assert fig.axes[0].get_ylabel() == "Fy [kN]"
    n_points = 0
    for ax, cam in zip(fig.axes, (0.0, 2.0)):
        lines = _lines(ax)
        assert len(lines) == 2 * 3                               # data and model per load
        for (xd, yd, _), (xm, ym, label) in zip(lines[0::2], lines[1::2]):
            load = float(re.match(r"Fz ([\d.]+) kN", label).group(1)) * 1000.0
            sel = (gamma == cam) & (np.abs(data.inputs["Fz"] - load) < 10.0)
            order = np.argsort(data.inputs["alpha"][sel])
            np.testing.assert_allclose(xd, np.degrees(data.inputs["alpha"][sel][order]), rtol=1e-12)
            np.testing.assert_allclose(yd, data.outputs["Fy"][sel][order] / 1000.0, rtol=1e-12)
            np.testing.assert_array_equal(xm, xd)
            ref = reread.forces(data.inputs["Fz"][sel][order], data.inputs["kappa"][sel][order],
                                data.inputs["alpha"][sel][order], gamma=np.radians(cam))["Fy"]
            np.testing.assert_allclose(ym * 1000.0, ref, rtol=1e-6, atol=1e-3)
            n_points += sel.sum()
    assert n_points == len(data)
    # the residual the dots and lines show is the stage's RMSE
    assert stage.rmse == pytest.approx(float(re.search(r"RMSE ([\d.]+)", fig._suptitle.get_text()).group(1)), rel=5e-3)


# --- kinematics ---------------------------------------------------------------------------------

def test_kinematics_lines_are_the_sweep_in_mm_and_deg(sedan_front):
    figs = curve_figures(sedan_front)
    camber_ax = figs["camber_toe"].axes[0]
    assert "camber" in camber_ax.get_ylabel() and "[deg]" in camber_ax.get_ylabel()
    lines = {label: (x, y) for x, y, label in _lines(camber_ax)}
    travel_mm = 1e3 * sedan_front.columns[sedan_front.x]
    for wheel, side in (("FL", "left"), ("FR", "right")):
        x, y = lines[f"{wheel} ({side})"]
        np.testing.assert_allclose(x, travel_mm, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(y, np.degrees(sedan_front.columns[f"camber_{wheel}"]), rtol=1e-12, atol=1e-12)
    rc = figs["roll_centre"].axes[0]
    (x, y, _), = [ln for ln in _lines(rc) if ln[2] == "axle"]
    np.testing.assert_allclose(y, 1e3 * sedan_front.columns["roll_centre_height"], rtol=1e-12)


# --- backend and style --------------------------------------------------------------------------

def test_drawing_keeps_the_users_backend(tyre, fitted, sedan_front, tmp_path):
    import matplotlib.pyplot as plt

    result, data, _ = fitted
    before, font = matplotlib.get_backend(), matplotlib.rcParams["font.size"]
    try:
        matplotlib.use("svg")                       # stands in for a notebook's inline backend
        plot_tyre(tyre, tmp_path / "tyre")
        write_report(result, data, tmp_path / "report")
        plot_curves(sedan_front, tmp_path / "kin")
        plot_derivative_table(suspension_derivatives(KinematicSuspension("maalej_2d")), tmp_path / "d.png")
        assert matplotlib.get_backend() == "svg"
        assert plt.get_fignums() == []
    finally:
        matplotlib.use(before)
    for f in (*(tmp_path / "tyre" / n for n in FILES), tmp_path / "report" / "fit_fy0.png", tmp_path / "d.png"):
        assert f.read_bytes()[:4] == b"\x89PNG"
    assert matplotlib.rcParams["font.size"] == font                 # the style is applied, never left behind


@pytest.mark.parametrize("module", PLOT_MODULES)
def test_plot_modules_never_touch_the_backend(module):
    source = (PACKAGE / module).read_text()
    assert not re.search(r"matplotlib\.use\(|import matplotlib\.pyplot|from matplotlib import pyplot|\bplt\.",
                         source), module


def test_display_units_round_trip_and_errors():
    assert ps.axis_label("Fy", "force") == "Fy [kN]"
    assert float(ps.to_display(math.pi, "angle")) == pytest.approx(180.0)
    assert float(ps.to_display(0.0225, "length")) == pytest.approx(22.5)
    v = np.array([-6321.0, 0.0, 1.5])
    for q in ps.DISPLAY:
        np.testing.assert_allclose(ps.from_display(ps.to_display(v, q), q), v)
    with pytest.raises(CamberError, match="display quantity"):
        ps.to_display(1.0, "pressure_in_furlongs")
