"""The interfaces users expect (issue 15): python-control state spaces, Jupyter views, pandas frames.

* python-control: ``state_space`` of the symbolic and the compiled quarter car has the A, B of
  ``linearize``, C and D that agree between the two independent paths (SymPy Jacobians with
  u' = M^-1 f chained in, CasADi's Jacobian of the compiled outputs) and with finite differences,
  the model's names, and a frequency response equal to the 2-DOF quarter car's closed-form
  transmissibilities (derived below by hand).
* Both ``state_space`` defaults linearise at the static equilibrium: the symbolic and the compiled
  quarter car give the same A, B, C, D with no arguments, with the tyre stiff (the wheel-hop row
  of A holds -(k_s + k_t)/m_u, not the slack tyre's -k_s/m_u of the zero state).
* Jupyter: the HTML tables parse (html.parser) with one row per parameter / stage / coefficient /
  derivative / metric, and the printed numbers are the objects' values; the LaTeX of a model holds
  its coordinates and one row per equation, and stays bounded for a big model.
* pandas: every frame equals the object's arrays and the CSV (or JSON) the object writes, read back
  with pandas ("the DataFrame paths equal the CSV paths").
* A missing optional package is a one-line CamberError naming the extra.
"""

from __future__ import annotations

import json
import math
import sys
from html.parser import HTMLParser

import control
import numpy as np
import pandas as pd
import pytest
import sympy as sp

import camber
from camber.kinematics import maalej_derivative_table, write_derivative_table
from camber.ocp.fitting.result import FitResult, StageResult
from camber.symbolic import Model
from camber.symbolic.errors import CamberError
from camber.symbolic.interface import Interface, Port
from camber.symbolic.model import LATEX_ROW_CHARS, LATEX_ROWS
from camber.symbolic.parameters import Parameter, ParameterSet


FREQUENCIES_HZ = np.array([0.3, 1.2, 3.0, 9.5, 25.0])


# ------------------------------------------------------------------------------------------
# fixtures
# ------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def quarter():
    """(symbolic model, compiled model, static equilibrium state)."""
    model = camber.model("quarter_car")
    cm, _ = camber.compiled("quarter_car")
    return model, cm, cm.static_equilibrium()


@pytest.fixture(scope="module")
def systems(quarter):
    model, cm, x0 = quarter
    return model.state_space(x0), cm.state_space()


class Tables(HTMLParser):
    """Every <table> of an HTML string: caption, header cells, body rows (cell texts)."""

    def __init__(self, text: str):
        super().__init__()
        self.tables: list[dict] = []
        self._cell: list[str] | None = None
        self._row: list[str] | None = None
        self._in_caption = False
        self.feed(text)
        self.close()

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self.tables.append({"caption": "", "header": [], "rows": []})
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th"):
            self._cell = []
        elif tag == "caption":
            self._in_caption = True

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self._row.append(("th" if tag == "th" else "td", "".join(self._cell)))
            self._cell = None
        elif tag == "tr":
            t = self.tables[-1]
            if all(kind == "th" for kind, _ in self._row):
                t["header"] = [c for _, c in self._row]
            else:
                t["rows"].append([c for _, c in self._row])
            self._row = None
        elif tag == "caption":
            self._in_caption = False

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)
        elif self._in_caption:
            self.tables[-1]["caption"] += data


def close(text: str, value: float, digits: int = 7) -> bool:
    """The printed ``text`` is ``value`` to the ``digits`` significant digits it was printed with."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return text in ("", "nan")
    return abs(float(text) - value) <= 0.51 * 10 ** (math.floor(math.log10(abs(value))) - digits + 1) if value else float(text) == 0


# ------------------------------------------------------------------------------------------
# python-control
# ------------------------------------------------------------------------------------------

def test_state_space_has_the_linearisation_and_the_model_names(quarter, systems):
    model, cm, x0 = quarter
    for sys_, (A, B) in zip(systems, (model.linearize(x0), cm.linearize(x0))):
        assert isinstance(sys_, control.StateSpace)
        np.testing.assert_array_equal(sys_.A, A)
        np.testing.assert_array_equal(sys_.B, B)
        assert sys_.state_labels == model.state_names == ["z_s", "z_u", "zdot_s", "zdot_u"]
        assert sys_.input_labels == model.input_names == ["z_r", "F_a"]
        assert sys_.output_labels == model.output_names
        assert sys_.name == "quarter_car"


def test_symbolic_and_compiled_output_matrices_agree_and_match_finite_differences(quarter, systems):
    model, cm, x0 = quarter
    sym, comp = systems
    np.testing.assert_allclose(sym.C, comp.C, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(sym.D, comp.D, rtol=1e-12, atol=1e-9)
    # central differences of the compiled outputs (tyre in contact at x0: smooth there)
    u0 = np.zeros(cm.n_inputs)
    y = lambda x, u: cm.evaluate("outputs", x, u)
    h = 1e-6
    C_fd = np.column_stack([(y(x0 + h * e, u0) - y(x0 - h * e, u0)) / (2 * h) for e in np.eye(cm.n_states)])
    D_fd = np.column_stack([(y(x0, u0 + h * e) - y(x0, u0 - h * e)) / (2 * h) for e in np.eye(cm.n_inputs)])
    np.testing.assert_allclose(comp.C, C_fd, rtol=1e-6, atol=1e-3)
    np.testing.assert_allclose(comp.D, D_fd, rtol=1e-6, atol=1e-3)
    # body acceleration is zddot_s = M^-1 f: its row of C is A's zdot_s row (the chain rule through u')
    i = model.output_names.index("body_acceleration")
    np.testing.assert_allclose(sym.C[i], sym.A[2], rtol=1e-13)


def transmissibilities(s, m_s, m_u, k_s, c_s, k_t):
    """The linear 2-DOF quarter car, derived by hand (Laplace, zero initial deviations):

        m_s s^2 Zs = P (Zu - Zs),                      P = c_s s + k_s
        m_u s^2 Zu = -P (Zu - Zs) + k_t (Zr - Zu) + Fa

    Eliminating Zu = Zs (m_s s^2 + P) / P from the first equation gives, with
    Delta = (m_s s^2 + P)(m_u s^2 + P + k_t) - P^2,

        Zs/Zr = k_t P / Delta,      Zs/Fa = P / Delta,     Zu/(.) = Zs/(.) (m_s s^2 + P) / P.
    """
    P = c_s * s + k_s
    delta = (m_s * s**2 + P) * (m_u * s**2 + P + k_t) - P**2
    zs_zr, zs_fa = k_t * P / delta, P / delta
    wheel = (m_s * s**2 + P) / P
    return {("body_acceleration", "z_r"): s**2 * zs_zr, ("body_acceleration", "F_a"): s**2 * zs_fa,
            ("z_s", "z_r"): zs_zr, ("z_u", "z_r"): wheel * zs_zr, ("z_u", "F_a"): wheel * zs_fa,
            ("suspension_deflection", "z_r"): (wheel - 1) * zs_zr, ("tyre_load", "z_r"): k_t * (1 - wheel * zs_zr)}


def test_quarter_car_frequency_response_equals_the_closed_form(quarter):
    model, cm, x0 = quarter
    p = model.parameters.as_floats()
    outputs = ["body_acceleration", "z_s", "z_u", "suspension_deflection", "tyre_load"]
    omega = 2 * np.pi * FREQUENCIES_HZ
    truth = transmissibilities(1j * omega, p["m_s"], p["m_u"], p["k_s"], p["c_s"], p["k_t"])
    for sys_ in (model.state_space(x0, outputs=outputs), cm.state_space(outputs=outputs)):
        assert sys_.output_labels == outputs
        fr = control.frequency_response(sys_, omega)
        H = np.asarray(fr.complex)                              # (outputs, inputs, frequencies)
        for (out, inp), want in truth.items():
            got = H[outputs.index(out), sys_.input_labels.index(inp)]
            np.testing.assert_allclose(got, want, rtol=1e-9, err_msg=f"{out}/{inp}")
            at = sys_(1j * omega[1])[outputs.index(out), sys_.input_labels.index(inp)]   # evaluating the TF
            np.testing.assert_allclose(at, want[1], rtol=1e-9)
    # the body mode of the closed form is where python-control puts a pole
    poles = cm.state_space().poles()
    body = min(abs(poles))
    assert 0.8 < body / (2 * np.pi) < 1.8                        # ~1.3 Hz body bounce of a 320 kg corner


def test_default_operating_point_is_the_static_equilibrium_on_both(quarter, systems):
    model, cm, x0 = quarter
    sym, comp = model.state_space(), cm.state_space()
    for name in "ABCD":
        np.testing.assert_allclose(getattr(sym, name), getattr(comp, name), rtol=1e-12, atol=1e-9, err_msg=name)
        np.testing.assert_array_equal(getattr(sym, name), getattr(systems[0], name), err_msg=name)   # = at x0
    p = model.parameters.as_floats()
    iu, ju = model.state_names.index("zdot_u"), model.state_names.index("z_u")
    assert sym.A[iu, ju] == pytest.approx(-(p["k_s"] + p["k_t"]) / p["m_u"], rel=1e-12)
    # the zero state (tyre just touching, slack) is another system: only asked for explicitly
    assert model.state_space(np.zeros(4)).A[iu, ju] == pytest.approx(-p["k_s"] / p["m_u"], rel=1e-12)
    with pytest.raises(CamberError, match=r"x must be a state vector or 'equilibrium' \(the default\), got None"):
        model.state_space(None)


def test_state_space_refuses_unknown_names_and_bad_points(quarter):
    model, cm, _ = quarter
    with pytest.raises(CamberError, match=r"unknown output or state 'z_x'; valid: body_acceleration") as e:
        cm.state_space(outputs=["z_x"])
    assert "\n" not in str(e.value)
    with pytest.raises(CamberError, match="unknown output or state 'nope'"):
        model.state_space(outputs="nope")
    with pytest.raises(CamberError, match="x has 3 values for 4 states"):
        cm.state_space(np.zeros(3))
    with pytest.raises(CamberError, match="'equilibrium'"):
        cm.state_space("rest")


def test_a_model_without_outputs_gives_its_states():
    m, k, c = 2.0, 50.0, 0.4
    x, v, F = sp.symbols("x v F", real=True)
    iface = Interface(states={"x": Port("other", unit="m")}, inputs={"F": Port("other", unit="N", description="force")},
                      outputs={})
    model = Model("oscillator", [x], [v], sp.Matrix([v]), sp.Matrix([[m]]), sp.Matrix([F - k * x - c * v]), [F],
                  ParameterSet("none", []), {}, {}, "newton-euler", interface=iface)
    sys_ = model.state_space()
    assert sys_.output_labels == ["x", "v"]
    np.testing.assert_array_equal(sys_.C, np.eye(2))
    w = 3.0
    assert np.isclose(sys_(1j * w)[0, 0], 1 / (k - m * w**2 + 1j * c * w), rtol=1e-12)   # X/F of m x'' + c x' + k x = F


def test_missing_control_is_a_one_line_error(quarter, monkeypatch):
    _, cm, _ = quarter
    monkeypatch.setitem(sys.modules, "control", None)
    with pytest.raises(CamberError) as e:
        cm.state_space()
    assert "pip install 'camber[control]'" in str(e.value) and "\n" not in str(e.value)


# ------------------------------------------------------------------------------------------
# Jupyter
# ------------------------------------------------------------------------------------------

def _balanced(tex: str) -> bool:
    depth = 0
    for ch in tex.replace("\\{", "").replace("\\}", ""):
        depth += {"{": 1, "}": -1}.get(ch, 0)
        if depth < 0:
            return False
    return depth == 0 and tex.count("\\left") == tex.count("\\right")


def test_model_latex_renders_the_equations(quarter):
    model, _, _ = quarter
    tex = model._repr_latex_()
    assert tex.startswith("$$\\begin{aligned}") and tex.endswith("\\end{aligned}$$")
    assert _balanced(tex)
    assert tex.count("&=") == len(model.coordinates) + model.degrees_of_freedom + len(model.auxiliary)
    for q in model.coordinates + model.speeds:
        assert sp.latex(q) in tex                                  # z_{s}, \dot{z}_{s} ...
    assert sp.latex(model.accelerations[0]) in tex                 # \ddot{z}_{s}: M u' = f
    assert "quarter\\_car" in tex and "2 degrees of freedom" in tex


def test_model_latex_is_bounded_for_a_big_model():
    n = 40
    qs = sp.symbols(f"q0:{n}", real=True)
    us = sp.symbols(f"u0:{n}", real=True)
    k = sp.Symbol("k", real=True)
    huge = sum(sp.sin(i * qs[0] + qs[i % n]) ** 2 for i in range(1, 300))       # > LATEX_NODES nodes
    forcing = sp.Matrix([-k * (qs[i] - (qs[i - 1] if i else 0)) + (huge if i == 0 else 0) for i in range(n)])
    model = Model("chain", qs, us, sp.Matrix(us), sp.eye(n), forcing, [], ParameterSet("p", [Parameter("k", 1.0, "N/m")]),
                  {}, {}, "lagrange", interface=Interface(states={}, inputs={}, outputs={}))
    tex = model._repr_latex_()
    assert tex.count("&=") <= LATEX_ROWS
    assert len(tex) < LATEX_ROWS * LATEX_ROW_CHARS
    assert "\\left[\\ldots\\right]_{" in tex and "of 80 rows shown" in tex and "\\vdots" in tex
    assert _balanced(tex)
    assert sp.latex(model.accelerations[0]) in tex and sp.latex(qs[1]) in tex   # first rows of each block
    assert sp.latex(model.accelerations[-1]) not in tex                            # the last dynamics row is cut


def test_parameter_set_html_lists_every_parameter(quarter):
    pset = quarter[0].parameters
    (t,) = Tables(pset._repr_html_()).tables
    assert t["header"] == ["name", "value", "unit", "description", "source"]
    assert len(t["rows"]) == len(pset)
    for row, name in zip(t["rows"], pset):
        p = pset[name]
        assert row[0] == name and close(row[1], p.value)
        assert row[2] == (p.unit or "-") and row[3] == p.description and row[4] == p.source
    assert "quarter_car" in t["caption"]


def _stage(name, fitted, held, values, start, ci, rmse):
    return StageResult(name, "Fy", name.capitalize(), fitted, held, values, start, ci, n_points=369, rmse=rmse,
                       nrmse=rmse / 9000.0, rmse_start=5 * rmse, iterations=7, evaluations=9, status="converged",
                       success=True, seconds=0.12)


def test_fit_result_html_has_stages_and_coefficients():
    s1 = _stage("fy0", ["PCY1", "PDY1"], ["PVY2"], {"PCY1": 1.3012345678, "PDY1": -0.987654321},
                {"PCY1": 1.4, "PDY1": -0.9, "PVY2": 0.01}, {"PCY1": 0.0123, "PDY1": 0.00456}, 21.5)
    s2 = _stage("mz0", ["QBZ1"], [], {"QBZ1": 10.123456789}, {"QBZ1": 9.0}, {"QBZ1": 0.5}, 1.25)
    result = FitResult("mf61", {"PCY1": 1.3012345678, "PDY1": -0.987654321, "PVY2": 0.01, "QBZ1": 10.123456789},
                       [s1, s2], "lm", 0.3, notes=["no camber data"])
    html = result._repr_html_()
    stages, coeffs = Tables(html).tables
    assert [r[0] for r in stages["rows"]] == ["fy0", "mz0"]
    for row, s in zip(stages["rows"], result.stages):
        assert int(row[2]) == s.n_points and int(row[3]) == len(s.fitted)
        assert close(row[4], s.rmse) and close(row[5], 100 * s.nrmse) and close(row[6], s.rmse_start)
    assert len(coeffs["rows"]) == 4
    for row in coeffs["rows"]:
        name, stage = row[0], result.stage(row[1])
        assert close(row[2], result.values[name]) and close(row[3], stage.start[name])
        if name in stage.fitted:
            assert close(row[4], stage.ci[name]) and row[5] == "fitted"
        else:
            assert row[4] == "" and row[5].startswith("held")
    assert "no camber data" in html and "mf61" in stages["caption"]


def test_derivative_table_html_matches_the_table():
    table = maalej_derivative_table("6.1")
    (t,) = Tables(table._repr_html_()).tables
    assert t["header"] == ["derivative", "unit", *table.wheels]
    rows = table.rows()
    assert len(t["rows"]) == len(rows)
    for cells, (name, unit, vals) in zip(t["rows"], rows):
        assert cells[0] == name and cells[1] == (unit or "-")
        for cell, w in zip(cells[2:], table.wheels):
            assert close(cell, vals[w])


# ------------------------------------------------------------------------------------------
# pandas
# ------------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def simulation(quarter):
    _, cm, _ = quarter
    t = np.linspace(0.0, 1.0, 201)
    return camber.simulate(cm, t, {"F_a": lambda t: 800.0 * np.sin(2 * np.pi * 2.0 * t)})


def test_simulation_frame_equals_the_arrays_and_the_csv(simulation, tmp_path):
    df = simulation.to_frame()
    assert df.index.name == "t"
    np.testing.assert_array_equal(df.index.to_numpy(), simulation.t)
    assert list(df.columns) == simulation.names
    for n in simulation.names:
        np.testing.assert_array_equal(df[n].to_numpy(), simulation[n])
    assert df.attrs["units"]["t"] == "s" and df.attrs["units"]["body_acceleration"] == "m/s^2"
    assert df.attrs["units"]["F_a"] == "N" and df.attrs["groups"]["inputs"] == ["z_r", "F_a"]
    simulation.to_csv(tmp_path / "sim.csv")
    csv = pd.read_csv(tmp_path / "sim.csv", comment="#").set_index("t")
    pd.testing.assert_frame_equal(df, csv, check_exact=True)       # repr floats: the same doubles


def test_kinematics_frames_equal_the_columns_and_the_csv(tmp_path):
    curves = camber.parallel_travel("sedan")
    df = curves.to_frame()
    assert df.index.name == curves.x
    np.testing.assert_array_equal(df.index.to_numpy(), curves[curves.x])
    assert set(df.columns) == set(curves.columns) - {curves.x}
    for n in df.columns:
        np.testing.assert_array_equal(df[n].to_numpy(), curves[n])
    assert df.attrs["units"]["camber_FL"] == "rad"
    curves.to_csv(tmp_path / "travel.csv")
    csv = pd.read_csv(tmp_path / "travel.csv", comment="#")
    shown = curves.to_frame(display=True).reset_index()
    assert list(shown.columns) == list(csv.columns)               # camber_FL_deg ... as the CSV names them
    np.testing.assert_allclose(shown.to_numpy(float), csv.to_numpy(float), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(shown["camber_FL_deg"], np.degrees(curves["camber_FL"]), rtol=1e-12)


def test_derivative_frame_equals_the_table_and_its_csv(tmp_path):
    table = maalej_derivative_table("6.2")
    df = table.to_frame()
    rows = table.rows()
    assert list(df.index) == [n for n, _, _ in rows] and list(df.columns) == ["unit", *table.wheels]
    for name, unit, vals in rows:
        assert df.loc[name, "unit"] == unit == df.attrs["units"][name]
        for w in table.wheels:
            v = df.loc[name, w]
            assert (math.isnan(v) and math.isnan(vals[w])) or v == vals[w]
    write_derivative_table(table, tmp_path / "d.csv")                 # ISO, metres: SI as written
    csv = pd.read_csv(tmp_path / "d.csv", comment="#").set_index("derivative")
    np.testing.assert_allclose(df[table.wheels].to_numpy(float), csv[table.wheels].to_numpy(float), rtol=1e-7)
    assert df.attrs["axes"] == "ISO" and df.attrs["source"] == table.source


@pytest.fixture(scope="module")
def bench_sweep(quarter):
    _, cm, _ = quarter
    return camber.maneuver("bench-sweep", duration=4.0, sweep_time=3.0).run(cm)


def test_maneuver_frames_equal_the_metrics_and_the_saved_files(bench_sweep, tmp_path):
    res = bench_sweep
    df = res.to_frame()
    scalars = {k: v for k, v in res.metrics.items() if not isinstance(v, (dict, list))}
    assert list(df.index) == list(res.scalar_metrics()) and set(scalars) <= set(df.index)
    for k, v in scalars.items():
        assert df.loc[k, "value"] == v and df.loc[k, "unit"] == res.units.get(k, "")
    paths = res.save(tmp_path / "out")
    saved = json.loads((tmp_path / "out" / "metrics.json").read_text())["metrics"]
    for k in df.index:
        want = saved
        for part in k.split("."):
            want = want[part]
        assert df.loc[k, "value"] == want or (math.isnan(want) and math.isnan(df.loc[k, "value"]))
    (name,) = res.tables                                                   # 'frf'
    frame = res.to_frame(name)
    csv = pd.read_csv(tmp_path / "out" / f"{name}.csv", comment="#")
    assert list(frame.columns) == list(csv.columns) == list(res.tables[name])
    np.testing.assert_array_equal(frame.to_numpy(float), csv.to_numpy(float))
    assert tmp_path / "out" / f"{name}.csv" in paths
    with pytest.raises(CamberError, match="unknown table 'x'; valid: frf"):
        res.to_frame("x")


def test_maneuver_html_lists_every_scalar_metric(bench_sweep):
    res = bench_sweep
    (t,) = Tables(res._repr_html_()).tables
    metrics = res.scalar_metrics()
    assert t["header"] == ["metric", "value", "unit"] and len(t["rows"]) == len(metrics)
    for (name, value, unit), (k, v) in zip(t["rows"], metrics.items()):
        assert name == k and unit == res.units.get(k, "")
        assert close(value, v) if isinstance(v, float) else value == str(v)
    assert t["caption"].startswith("bench-sweep on quarter_car")


def test_scalar_metrics_flatten_nested_dicts():
    from camber.maneuvers.base import ManeuverResult

    res = ManeuverResult("m", "quarter_car", {}, metrics={"a": 1.5, "peak": {"FL": 2.0, "FR": {"x": 3}},
                                                          "trace": [1, 2], "ok": True},
                         units={"a": "m", "peak": "N"})
    assert res.scalar_metrics() == {"a": 1.5, "peak.FL": 2.0, "peak.FR.x": 3, "ok": True}
    df = res.to_frame()
    assert df.loc["peak.FL", "unit"] == "N" and df.loc["ok", "value"] is True and df["value"].dtype == object


def test_missing_pandas_is_a_one_line_error(simulation, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    for call in (simulation.to_frame, maalej_derivative_table("6.1").to_frame):
        with pytest.raises(CamberError) as e:
            call()
        assert "pip install 'camber[pandas]'" in str(e.value) and "\n" not in str(e.value)
        assert "to_frame" in str(e.value)
