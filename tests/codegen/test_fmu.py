"""FMI 3.0 model-exchange FMU export (``camber.codegen.fmu``).

* fmpy's validator (XML schema, names, ModelStructure, start values, causality/variability, units)
  finds no problem in the FMUs of the quarter car and the single-track model (linear tyres).
* modelDescription.xml, parsed here with ElementTree (independently of fmpy): every state, input,
  parameter and output is a variable of the right causality with the model's SI unit and a
  description; parameter starts are the model's defaults, state starts the exported initial
  state; every unit is defined over base units with the exponents worked out by hand
  (N*s/m = kg s^-1 ...); each ``der(x)`` is the derivative of ``x``.
* The FMU's derivatives and outputs, evaluated through fmpy's FMI 3.0 API at random states,
  inputs and parameters (set as the tunable parameters they are), equal the compiled model's
  ``rhs`` and ``outputs`` to 1e-12 relative: the same equations.
* ``fmpy.simulate_fmu`` (its CVode, BDF) on step inputs in every input equals ``camber.simulate``
  (CVODES) on the same inputs, segment by segment, to 1e-6 of each state's range (see TOL_SIM).
* How fmpy 0.3.32 (model exchange) applies a continuous input between communication points, as
  export_fmu's docstring and docs/fmu.md state it: on a ramp in F_a, every input value the FMU's
  right-hand side is evaluated with is the ramp at a communication point at or before that time
  (held, not interpolated), and the trajectory is camber.simulate's with that staircase input,
  not with the ramp.
* Writing refuses to overwrite without ``force``, is byte-identical on a repeat (no timestamps,
  cached binary), keeps the sources only when asked, and bad input is one CamberError line.
"""

from __future__ import annotations

import ctypes
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

import camber
from camber.codegen.fmu import export_fmu, fmu_platform, unit_exponents
from camber.maneuvers import initial_state
from camber.symbolic.errors import CamberError

fmpy = pytest.importorskip("fmpy")
from fmpy.validation import validate_fmu  # noqa: E402

#: Both sides are variable-step BDF codes with error control: fmpy's CVode at rtol = 1e-9 with
#: atol = rtol x nominal (nominal 1 for every state here), camber's CVODES at rtol 1e-10, atol 1e-12.
#: Local errors of 1e-9 accumulated over a few hundred steps stay below 1e-6 of a state's range
#: (measured: 8e-8 quarter car, 2.3e-7 single track); an input applied one output interval (10 ms)
#: late already misses by 0.09 (single track) to 0.33 (quarter car) of the range.
TOL_SIM = 1e-6
FMPY_RTOL = 1e-9
RTOL_EVAL = 1e-12

STEPS = {   # model -> (change times [s], one row of input values per segment)
    "quarter_car": ([0.0, 0.3, 0.8, 1.4, 2.0], {"z_r": [0.0, 0.01, 0.01, -0.005], "F_a": [0.0, 0.0, 400.0, 150.0]}),
    "single_track": ([0.0, 0.5, 1.5, 2.5, 3.0], {"delta_f": [0.0, 0.02, 0.02, -0.01], "T_dr": [0.0, 300.0, 0.0, 0.0],
                                                  "T_bf": [0.0, 0.0, 0.0, 200.0]}),
}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """{model: (CompiledModel, fmu path, x0)} for the quarter car and the single track (linear tyres)."""
    out = tmp_path_factory.mktemp("fmu")
    qc, _ = camber.compiled("quarter_car")
    st, _ = camber.compiled("single_track", tyre_model="linear")
    x0_st = initial_state(st, 20.0)
    return {"quarter_car": (qc, export_fmu(qc, out, keep_sources=True), qc.static_equilibrium()),
            "single_track": (st, export_fmu(st, out, x0=x0_st), x0_st)}


def _description(path) -> ET.Element:
    with zipfile.ZipFile(path) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


@pytest.mark.parametrize("model", ["quarter_car", "single_track"])
def test_fmpy_validates(built, model):
    cm, path, _ = built[model]
    assert validate_fmu(str(path)) == []
    plat, ext = fmu_platform()
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
    assert {f"binaries/{plat}/{model}{ext}", "modelDescription.xml", f"sources/{model}.c",
            f"sources/{model}_wrap.c", "sources/buildDescription.xml"} <= names


@pytest.mark.parametrize("model", ["quarter_car", "single_track"])
def test_model_description_lists_named_variables(built, model):
    cm, path, x0 = built[model]
    root = _description(path)
    assert root.get("fmiVersion") == "3.0" and root.find("ModelExchange").get("modelIdentifier") == model
    var = {v.get("name"): v for v in root.find("ModelVariables")}
    byvr = {v.get("valueReference"): v.get("name") for v in var.values()}
    expected = [(n, "local", cm.units[n], x0[i]) for i, n in enumerate(cm.state_names)]
    expected += [(n, "input", cm.units[n], 0.0) for n in cm.input_names]
    expected += [(n, "parameter", u, v) for n, u, v in zip(cm.parameter_names, cm.parameter_units, cm.defaults)]
    expected += [(n, "output", cm.units[n], None) for n in cm.output_names]
    for name, causality, unit, start in expected:
        v = var[name]
        assert v.tag == "Float64" and v.get("causality", "local") == causality, name
        assert v.get("unit") == unit, name
        assert v.get("description"), name
        if start is not None:
            assert float(v.get("start")) == pytest.approx(start, rel=1e-15, abs=1e-300), name
    for n in cm.parameter_names:
        assert var[n].get("variability") == "tunable"
    for n in cm.state_names:   # der(x) declares x as the state it differentiates
        assert byvr[var[f"der({n})"].get("derivative")] == n
    assert not [n for n in var if n.startswith("__")]
    # every unit used is defined, with base-unit exponents worked out by hand for the ones below
    units = {u.get("name"): {k: int(e) for k, e in u.find("BaseUnit").attrib.items()}
             for u in root.find("UnitDefinitions")}
    assert {v.get("unit") for v in var.values() if v.get("unit")} <= set(units)
    by_hand = {"m": {"m": 1}, "m/s": {"m": 1, "s": -1}, "m/s^2": {"m": 1, "s": -2}, "N": {"kg": 1, "m": 1, "s": -2},
               "kg": {"kg": 1}, "N/m": {"kg": 1, "s": -2}, "N*s/m": {"kg": 1, "s": -1}, "rad": {"rad": 1},
               "rad/s": {"rad": 1, "s": -1}, "N*m": {"kg": 1, "m": 2, "s": -2}, "kg*m^2": {"kg": 1, "m": 2},
               "N/rad": {"kg": 1, "m": 1, "s": -2, "rad": -1}, "rad/s^2": {"rad": 1, "s": -2}}
    checked = [u for u in units if u in by_hand]
    assert len(checked) >= 5
    for u in checked:
        assert units[u] == by_hand[u], u


def _instance(path, name):
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Model

    md = read_model_description(str(path))
    fmu = FMU3Model(guid=md.guid, unzipDirectory=extract(str(path)), modelIdentifier=name, instanceName="check")
    return fmu, {v.name: v.valueReference for v in md.modelVariables}


@pytest.mark.parametrize("model", ["quarter_car", "single_track"])
def test_fmu_equations_equal_compiled_model(built, model):
    cm, path, x0 = built[model]
    fmu, vr = _instance(path, model)
    rng = np.random.default_rng(15)
    p = cm.defaults * rng.uniform(0.8, 1.25, cm.n_params)     # tunable parameters, set before initialisation
    fmu.instantiate()
    fmu.setFloat64([vr[n] for n in cm.parameter_names], list(p))
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.enterContinuousTimeMode()
    try:
        scale = np.maximum(np.abs(x0), 0.1)
        for _ in range(20):
            x = x0 + scale * rng.uniform(-0.5, 0.5, cm.n_states)
            u = rng.uniform(-0.02, 0.02, cm.n_inputs) * np.array([1e4 if cm.units[n] in ("N", "N*m") else 1.0
                                                                 for n in cm.input_names])
            fmu.setContinuousStates((ctypes.c_double * cm.n_states)(*x), cm.n_states)
            fmu.setFloat64([vr[n] for n in cm.input_names], list(u))
            dx = (ctypes.c_double * cm.n_states)()
            fmu.getContinuousStateDerivatives(dx, cm.n_states)
            want = cm.evaluate("rhs", x, u, p)
            np.testing.assert_allclose(np.array(dx), want, rtol=RTOL_EVAL, atol=RTOL_EVAL * np.max(np.abs(want)))
            y = np.array(fmu.getFloat64([vr[n] for n in cm.output_names]))
            want = cm.evaluate("outputs", x, u, p)
            np.testing.assert_allclose(y, want, rtol=RTOL_EVAL, atol=RTOL_EVAL * np.max(np.abs(want)))
    finally:
        fmu.terminate()
        fmu.freeInstance()


def _step_signal(cm, times, values):
    """fmpy's input table: each segment's constant values at its start and end (a repeated time is a step)."""
    rows = []
    for k in range(len(times) - 1):
        seg = [values.get(n, [0.0] * (len(times) - 1))[k] for n in cm.input_names]
        rows += [(times[k], *seg), (times[k + 1], *seg)]
    return np.array(rows, dtype=[("time", float)] + [(n, float) for n in cm.input_names])


@pytest.mark.parametrize("model", ["quarter_car", "single_track"])
def test_fmpy_simulation_matches_camber_simulate(built, model):
    cm, path, x0 = built[model]
    times, values = STEPS[model]
    res = fmpy.simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=times[-1], output_interval=0.01,
                            relative_tolerance=FMPY_RTOL, input=_step_signal(cm, times, values),
                            record_events=False, output=cm.state_names + cm.output_names)
    t = res["time"]
    assert t[0] == 0.0 and t[-1] == pytest.approx(times[-1])
    # camber: one CVODES run per constant-input segment, each starting where the previous ended
    ref = {n: np.full(t.size, np.nan) for n in cm.state_names + cm.output_names}
    x = np.asarray(x0, float)
    for k in range(len(times) - 1):
        a, b = times[k], times[k + 1]
        inside = (t > a + 1e-9) & (t < b - 1e-9)
        grid = np.concatenate([[a], t[inside], [b]])
        u = {n: values[n][k] for n in values}
        sim = camber.simulate(cm, grid, u, x0=x, method="cvodes")
        for n in ref:
            ref[n][inside] = sim[n][1:-1]
        for n in cm.state_names:   # states are continuous across the step: take them at the boundaries too
            ref[n][np.isclose(t, a)] = sim[n][0]
            ref[n][np.isclose(t, b)] = sim[n][-1]
        x = np.array([sim[n][-1] for n in cm.state_names])
    moved = 0
    for n in cm.state_names + cm.output_names:
        ok = np.isfinite(ref[n])
        assert ok.sum() >= t.size - len(times), n   # outputs jump at the steps: compared between them
        span = np.ptp(ref[n][ok])
        err = np.max(np.abs(res[n][ok] - ref[n][ok]))
        assert err <= TOL_SIM * max(span, 1e-3), f"{n}: max |fmpy - camber| = {err:.3g}, range {span:.3g}"
        moved += span > 1e-4
    assert moved >= 4        # the steps really excite the model


def test_fmpy_holds_inputs_between_communication_points(built, monkeypatch):
    """A ramp F_a = 1000 N/s * t on [0, 1] s with a 0.1 s output interval (the communication points)."""
    from fmpy import fmi3, read_model_description

    cm, path, x0 = built["quarter_car"]
    vr = {v.name: v.valueReference for v in read_model_description(str(path)).modelVariables}
    seen, now = [], [0.0]
    set_time, derivatives = fmi3.FMU3Model.setTime, fmi3.FMU3Model.getContinuousStateDerivatives

    def spy_time(self, t):
        now[0] = t
        return set_time(self, t)

    def spy_derivatives(self, *args):   # the input the right-hand side sees, at the time it sees it
        seen.append((now[0], self.getFloat64([vr["F_a"]])[0]))
        return derivatives(self, *args)

    monkeypatch.setattr(fmi3.FMU3Model, "setTime", spy_time)
    monkeypatch.setattr(fmi3.FMU3Model, "getContinuousStateDerivatives", spy_derivatives)
    rate, interval, stop = 1000.0, 0.1, 1.0
    ramp = np.array([(0.0, 0.0, 0.0), (stop, 0.0, rate * stop)], dtype=[("time", float), ("z_r", float), ("F_a", float)])
    res = fmpy.simulate_fmu(str(path), fmi_type="ModelExchange", stop_time=stop, output_interval=interval,
                            relative_tolerance=FMPY_RTOL, input=ramp, record_events=False, output=cm.state_names)
    monkeypatch.undo()
    t_rhs, u_rhs = np.array(seen).T
    points = np.arange(11) * interval
    k = np.argmin(np.abs(u_rhs[:, None] - rate * points[None, :]), axis=1)
    np.testing.assert_allclose(u_rhs, rate * points[k], rtol=0, atol=1e-9)    # always the ramp at a point ...
    assert np.all(t_rhs >= points[k] - 1e-12)                                  # ... reached already
    assert np.mean(np.abs(u_rhs - rate * t_rhs) > 1e-6) > 0.9                  # not the ramp at the RHS's time
    assert len(np.unique(k)) == 10                                             # a new value at each point
    # trajectories: camber.simulate with the staircase (one constant-input run per interval) vs the ramp
    t = res["time"]
    np.testing.assert_allclose(t, points, atol=1e-12)
    stairs = [np.asarray(x0, float)]
    for a, b in zip(t[:-1], t[1:]):
        run = camber.simulate(cm, np.array([a, b]), {"F_a": rate * a}, x0=stairs[-1], method="cvodes")
        stairs.append(np.array([run[n][-1] for n in cm.state_names]))
    stairs = np.array(stairs)
    linear = camber.simulate(cm, t, {"F_a": rate * t}, x0=x0, method="cvodes")
    for i, n in enumerate(cm.state_names):
        span = np.ptp(linear[n])
        to_stairs = np.max(np.abs(res[n] - stairs[:, i])) / span
        to_ramp = np.max(np.abs(res[n] - linear[n])) / span
        # measured: 2e-4 .. 0.026 of the range to the staircase (CVode switches at its internal
        # time, a little past the point), 0.07 .. 0.95 to the ramp
        assert to_stairs < 0.1 * to_ramp and to_ramp > 0.05, f"{n}: {to_stairs:.3g} vs {to_ramp:.3g}"


def test_refuses_overwrite_and_is_reproducible(built, tmp_path):
    cm, path, x0 = built["quarter_car"]
    with pytest.raises(CamberError, match="exists; use --force"):
        export_fmu(cm, path.parent)
    first = export_fmu(cm, tmp_path).read_bytes()
    again = export_fmu(cm, tmp_path, force=True).read_bytes()
    assert first == again == path.read_bytes()
    assert not (tmp_path / "quarter_car_sources").exists()
    kept = path.parent / "quarter_car_sources"
    assert {"quarter_car.c", "quarter_car_wrap.c", "modelDescription.xml", "fmi3Functions.h"} <= {
        f.name for f in kept.iterdir()}
    with zipfile.ZipFile(path) as z:   # the kept sources are the FMU's own
        assert (kept / "quarter_car.c").read_bytes() == z.read("sources/quarter_car.c")


def test_named_fmu_and_descriptions(built, tmp_path):
    cm, _, _ = built["quarter_car"]
    path = export_fmu(cm, tmp_path, name="qc_bench", descriptions={"k_s": "spring rate at the wheel"})
    assert path.name == "qc_bench.fmu" and validate_fmu(str(path)) == []
    var = {v.get("name"): v for v in _description(path).find("ModelVariables")}
    assert var["k_s"].get("description") == "spring rate at the wheel"
    assert var["m_s"].get("description") == "sprung (body) mass on this corner"   # from the bundled set


def test_bad_input_is_one_line(built, tmp_path):
    cm, _, _ = built["quarter_car"]
    for kwargs, match in (({"name": "bad-name"}, "not a C identifier"),
                          ({"x0": [0.0, 1.0]}, "x0 must be 4 finite states"),
                          ({"x0": [0.0, np.nan, 0.0, 0.0]}, "x0 must be 4 finite states"),
                          ({"descriptions": {"k_x": "?"}}, "unknown parameter 'k_x'")):
        with pytest.raises(CamberError, match=match) as info:
            export_fmu(cm, tmp_path, **kwargs)
        assert "\n" not in str(info.value)


def test_headers_found_first_where_asked(tmp_path, monkeypatch):
    from camber.codegen.fmu import _FMI_HEADERS, fmi3_include_dir

    shipped = fmi3_include_dir()
    for h in _FMI_HEADERS:
        (tmp_path / h).write_bytes((shipped / h).read_bytes())
    assert fmi3_include_dir([tmp_path]) == tmp_path
    monkeypatch.setenv("CAMBER_FMI3_INCLUDE", str(tmp_path))
    assert fmi3_include_dir() == tmp_path
    monkeypatch.setenv("CAMBER_FMI3_INCLUDE", str(tmp_path / "none"))
    assert fmi3_include_dir([tmp_path / "empty"]) == shipped   # neither holds them: the next place is used


def test_unit_exponents():
    assert unit_exponents("N*s/m") == {"kg": 1, "s": -1}
    assert unit_exponents("N*m/rad") == {"kg": 1, "m": 2, "s": -2, "rad": -1}
    assert unit_exponents("1") == {}
    with pytest.raises(CamberError, match="not SI"):
        unit_exponents("km/h", where="state 'v'")
    # the parser's own errors (unknown, ambiguous, not a string) are one-line CamberErrors naming where
    for unit, match in (("furlong", r"^state 'v': unknown unit 'furlong'; known: kg, m, s"),
                        ("N//m", r"^state 'v': ambiguous unit 'N//m'"),
                        (3, r"^state 'v': unit must be a string")):
        with pytest.raises(CamberError, match=match) as info:
            unit_exponents(unit, where="state 'v'")
        assert "\n" not in str(info.value)
