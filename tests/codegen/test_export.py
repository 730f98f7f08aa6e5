"""C export (``camber.codegen.export``) and native compilation (``compile_shared``).

* Every function in the generated ``<name>.c`` agrees with the in-process CasADi Function it was
  generated from, on 1000 random points, to 1e-12 relative (quarter and half car, tyre, with and
  without baked parameters): the file is compiled with the system compiler and loaded back with
  ``casadi.external``.
* The exported project builds with ``make``; its example reproduces ``camber.simulate`` (RK4,
  bump at 10 m/s) to 1e-12 on every state, and its one-call C wrappers (``<name>_eval_*``, called
  through ctypes) agree with CasADi.
* Exports are byte-identical; existing files are never replaced without ``force``; bad C names
  are refused; the convenience header's index constants and default arrays match the model.
* ``compile_shared`` gives the VM's values and simulations, caches its library, and reports a
  missing compiler clearly.
* ``bake_parameters`` removes the ``p`` argument without changing any value.
"""

from __future__ import annotations

import ctypes
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import camber
from camber.codegen.export import compile_shared, export_c, export_functions, find_compiler
from camber.symbolic.errors import CamberError

N_RANDOM = 1000
RTOL = 1e-12
MODELS = ("quarter_car", "half_car")
CC = shutil.which("gcc") or shutil.which("cc")
#: cmake comes with the test extra (PyPI's ``cmake``), installed next to this interpreter
CMAKE = shutil.which("cmake", path=os.pathsep.join([str(Path(sys.executable).parent), os.environ.get("PATH", "")]))


def _require(what: str, found) -> None:
    """A test that needs a tool fails, loudly and with the remedy, where the tool is missing (never skips)."""
    if not found:
        pytest.fail(f"{what} not found: the C-export tests need it (README: a C compiler and make; cmake comes "
                    "with the test extra, pip install -e '.[test]')", pytrace=False)


@pytest.fixture
def c_compiler():
    _require("a C compiler (gcc/cc on PATH)", CC)
    return CC


@pytest.fixture
def make_and_cc(c_compiler):
    _require("make", shutil.which("make"))


needs_cc = pytest.mark.usefixtures("c_compiler")
needs_make = pytest.mark.usefixtures("make_and_cc")


# --- fixtures and helpers -----------------------------------------------------------------------

@pytest.fixture(scope="module")
def models():
    return {name: camber.compiled(name)[0] for name in MODELS}


@pytest.fixture(scope="module")
def tyre():
    return camber.tyre("mf61_example.tir")


def _bump(cm, dt=1e-3):
    """The bump at 10 m/s sampled at a uniform t: (t, U n_inputs x len(t))."""
    inputs, duration = camber.maneuver_inputs(cm, "bump", 10.0)
    t = np.linspace(0.0, duration, int(round(duration / dt)) + 1)
    U = np.vstack([np.asarray(inputs[n](t), float) * np.ones(t.size) if n in inputs else np.zeros(t.size)
                   for n in cm.input_names])
    return t, U


def _random_arg(fn, i, cm, tyre, rng, n):
    """n random values of input i of fn, stacked horizontally (as Function.map expects)."""
    name, shape = fn.name_in(i), fn.size_in(i)
    is_tyre = fn.name().endswith("_tyre")
    if is_tyre and name == "u":      # Fz, kappa, alpha, gamma, vx, p, phit
        lo = np.array([500.0, -0.3, -0.25, -0.1, 3.0, 1.6e5, -0.05])
        hi = np.array([8000.0, 0.3, 0.25, 0.1, 40.0, 2.8e5, 0.05])
        return lo[:, None] + (hi - lo)[:, None] * rng.random((7, n))
    if is_tyre and name == "p":
        return tyre.parameter_values[:, None] * (1 + 0.01 * rng.uniform(-1, 1, (shape[0], n)))
    if name in ("x", "x0"):
        x_eq = cm.static_equilibrium()
        scale = np.where(np.arange(cm.n_states) < cm.n_coordinates, 0.02, 0.5)
        return x_eq[:, None] + scale[:, None] * rng.standard_normal((cm.n_states, n))
    if name in ("u", "u0", "um", "u1", "U"):
        scale = np.array([200.0 if cm.units.get(u) == "N" else 0.02 for u in cm.input_names])
        return scale[:, None] * rng.standard_normal((shape[0], shape[1] * n))
    if name == "p":
        return cm.defaults[:, None] * (1 + 0.1 * rng.uniform(-1, 1, (cm.n_params, n)))
    if name == "h":
        return rng.uniform(1e-4, 2e-3, (1, n))
    raise AssertionError(f"unexpected input {name!r} of {fn.name()}")


def _assert_close(got, ref, n, rtol=RTOL, what=""):
    """Element-wise |got - ref| <= rtol * max(|ref|, that entry's largest |ref| over the n samples)."""
    got, ref = np.asarray(got, float), np.asarray(ref, float)
    assert got.shape == ref.shape, what
    assert np.all(np.isfinite(ref)), f"{what}: reference not finite (bad test inputs)"
    r, cn = ref.shape
    g3, r3 = got.reshape(r, n, cn // n), ref.reshape(r, n, cn // n)
    scale = np.max(np.abs(r3), axis=1, keepdims=True)
    tol = rtol * np.maximum(np.abs(r3), scale)
    err = np.abs(g3 - r3)
    ratio = np.where(tol > 0, err / np.where(tol > 0, tol, 1.0), np.where(err > 0, np.inf, 0.0))
    worst = float(np.max(ratio))
    assert np.all(err <= tol), f"{what}: worst error {worst:.3g} x tolerance (rtol {rtol})"


def _compare_on_random(ref_fn, other_fn, cm, tyre, rng, n=N_RANDOM):
    """ref_fn and other_fn agree on n random points (evaluated with Function.map)."""
    args = [ca.DM(_random_arg(ref_fn, i, cm, tyre, rng, n)) for i in range(ref_fn.n_in())]
    ref = ref_fn.map(n)(*args)
    got = other_fn.map(n)(*args)
    ref, got = (ref, got) if isinstance(ref, (list, tuple)) else ([ref], [got])
    for k, (g, r) in enumerate(zip(got, ref)):
        _assert_close(g.full(), r.full(), n, what=f"{ref_fn.name()} output {ref_fn.name_out(k)}")


def _shared_lib(c_file: Path, out: Path) -> Path:
    proc = subprocess.run([CC, "-O2", "-fPIC", "-shared", "-o", str(out), str(c_file), "-lm"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return out


# --- generated C == CasADi, function by function ------------------------------------------------

@needs_cc
@pytest.mark.parametrize("bake", [False, True], ids=["runtime-p", "baked-p"])
@pytest.mark.parametrize("model", MODELS)
def test_generated_c_matches_casadi_on_random_points(models, tyre, tmp_path, model, bake):
    """Each function of <name>.c (gcc -O2 -fPIC -shared, loaded with casadi.external) equals the
    in-process Function of the same name on 1000 random points.  ``<name>_simulate`` is exported
    with 100 steps here (1000 random 1000-step trajectories are 8M numbers for the half car); the
    default 1000 steps are checked in test_c_wrappers_match_casadi.  The tyre goes with the quarter
    car only (compile time)."""
    cm = models[model]
    ty = tyre if model == "quarter_car" else None
    export_c(cm, tmp_path / "out", bake_parameters=bake, tyre=ty, steps=100)
    so = _shared_lib(tmp_path / "out" / f"{model}.c", tmp_path / f"lib{model}_test.so")
    fns = export_functions(cm, model, bake_parameters=bake, tyre=ty, steps=100)
    expected = {f"{model}_{k}" for k in ("rhs", "jac_x", "jac_u", "outputs", "rk4_step", "semi_implicit_step",
                                         "simulate")} | ({f"{model}_tyre"} if ty else set())
    assert {f.name() for f in fns} == expected
    rng = np.random.default_rng(20240 + 2 * MODELS.index(model) + bake)
    for f in fns:
        ext = ca.external(f.name(), str(so))
        assert ext.name_in() == f.name_in() and ext.name_out() == f.name_out(), f.name()
        assert [ext.size_in(i) for i in range(ext.n_in())] == [f.size_in(i) for i in range(f.n_in())]
        _compare_on_random(f, ext, cm, tyre, rng)


# --- the exported project: make, the example, the C wrappers ------------------------------------

@pytest.fixture(scope="module")
def built(models, tyre, tmp_path_factory):
    """Exported and ``make``-built projects, keyed by (model, bake)."""
    cache = {}

    def build(model, bake):
        if (model, bake) not in cache:
            cm = models[model]
            t, U = _bump(cm)
            out = tmp_path_factory.mktemp(f"{model}_{'baked' if bake else 'p'}")
            export_c(cm, out, bake_parameters=bake, tyre=tyre if model == "quarter_car" else None, inputs=U, t=t)
            proc = subprocess.run(["make", "-j2"], cwd=out, capture_output=True, text=True)
            assert proc.returncode == 0, proc.stdout + proc.stderr
            cache[model, bake] = (out, t, U)
        return cache[model, bake]

    return build


@needs_make
@pytest.mark.parametrize("model,bake", [("quarter_car", False), ("half_car", False), ("quarter_car", True)])
def test_make_and_example_match_simulate(models, built, model, bake):
    cm = models[model]
    out, t, U = built(model, bake)
    assert (out / f"{model}_sim").exists() and (out / f"lib{model}.so").exists()
    proc = subprocess.run([f"./{model}_sim", "maneuver_inputs.csv"], cwd=out, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].split(",") == ["t", *cm.state_names]
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    assert data.shape == (t.size, 1 + cm.n_states)
    res = camber.simulate(cm, t, inputs={n: U[i] for i, n in enumerate(cm.input_names)}, method="rk4")
    np.testing.assert_array_equal(data[:, 0], t)
    for i, s in enumerate(cm.state_names):
        np.testing.assert_allclose(data[:, 1 + i], res[s], rtol=0, atol=1e-12, err_msg=s)
    assert np.ptp(res[cm.state_names[0]]) > 1e-3    # the bump actually moved the body


def _dptr(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


@needs_make
@pytest.mark.parametrize("bake", [False, True], ids=["runtime-p", "baked-p"])
def test_c_wrappers_match_casadi(models, tyre, built, bake):
    """``<name>_eval_*`` from ``<name>_model.c`` (the documented API) give the CasADi values."""
    model = "quarter_car"
    cm = models[model]
    out, _, _ = built(model, bake)
    lib = ctypes.CDLL(str(out / f"lib{model}.so"))
    fns = {f.name()[len(model) + 1:]: f for f in export_functions(cm, model, bake_parameters=bake, tyre=tyre)}
    ref = {f.name()[len(model) + 1:]: f for f in export_functions(cm, model, tyre=tyre)}   # with p
    rng = np.random.default_rng(77 + bake)
    D, P = ctypes.POINTER(ctypes.c_double), ctypes.c_double
    nx, nu, steps = cm.n_states, cm.n_inputs, 1000
    for _ in range(30):
        x = cm.static_equilibrium() + rng.normal(0, 0.02, nx)
        u0, um, u1 = (rng.normal(0, 0.02, nu) for _ in range(3))
        p = cm.defaults.copy() if bake else cm.defaults * (1 + 0.1 * rng.uniform(-1, 1, cm.n_params))
        pp = None if bake else _dptr(p)
        h = float(rng.uniform(1e-4, 1e-3))
        for key, size in (("rhs", (nx, 1)), ("jac_x", (nx, nx)), ("jac_u", (nx, nu)),
                          ("outputs", (len(cm.output_names), 1))):
            fn = getattr(lib, f"{model}_eval_{key}")
            fn.argtypes, fn.restype = [D, D, D, D], ctypes.c_int
            buf = np.zeros(size[0] * size[1])
            assert fn(_dptr(x), _dptr(u0), pp, _dptr(buf)) == 0
            expect = np.array(ref[key](x, u0, p)).reshape(size)
            np.testing.assert_allclose(buf.reshape(size, order="F"), expect, rtol=RTOL, atol=1e-300, err_msg=key)
        for key in ("rk4_step", "semi_implicit_step"):
            fn = getattr(lib, f"{model}_eval_{key}")
            fn.argtypes, fn.restype = [D, D, D, D, D, P, D], ctypes.c_int
            buf = np.zeros(nx)
            assert fn(_dptr(x), _dptr(u0), _dptr(um), _dptr(u1), pp, h, _dptr(buf)) == 0
            expect = np.array(ref[key](x, u0, um, u1, p, h)).ravel()
            np.testing.assert_allclose(buf, expect, rtol=RTOL, atol=RTOL * np.max(np.abs(expect)), err_msg=key)
        uin = np.array([rng.uniform(1000, 6000), rng.uniform(-0.2, 0.2), rng.uniform(-0.2, 0.2),
                        rng.uniform(-0.05, 0.05), rng.uniform(5, 30), 2.2e5, 0.0])
        fn = lib[f"{model}_eval_tyre"]
        fn.argtypes, fn.restype = [D, D, D], ctypes.c_int
        buf = np.zeros(len(tyre.output_names))
        tp = tyre.parameter_values
        assert fn(_dptr(uin), None if bake else _dptr(tp), _dptr(buf)) == 0
        expect = np.array(ref["tyre"](uin, tp)).ravel()
        np.testing.assert_allclose(buf, expect, rtol=RTOL, atol=RTOL * np.max(np.abs(expect)), err_msg="tyre")
    # N-step simulation: U is NU x (STEPS+1), column-major
    x0 = cm.static_equilibrium()
    U = np.ascontiguousarray(rng.normal(0, 0.01, (steps + 1, nu)))      # row k = column k of NU x (STEPS+1)
    X = np.zeros((steps + 1) * nx)
    fn = lib[f"{model}_eval_simulate"]
    fn.argtypes, fn.restype = [D, D, D, P, D], ctypes.c_int
    assert fn(_dptr(x0), _dptr(U), None if bake else _dptr(cm.defaults), 1e-3, _dptr(X)) == 0
    expect = np.array(fns["simulate"](*([x0, U.T] + ([] if bake else [cm.defaults]) + [1e-3])))
    np.testing.assert_allclose(X.reshape(nx, steps + 1, order="F"), expect, rtol=0, atol=1e-12)


# --- files: determinism, overwrite protection, names, the convenience header --------------------

def _tree(d: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(d.iterdir()) if p.is_file()}


@pytest.mark.parametrize("bake", [False, True], ids=["runtime-p", "baked-p"])
def test_export_twice_is_byte_identical(models, tyre, tmp_path, bake):
    cm = models["half_car"]
    t, U = _bump(cm)
    a = export_c(cm, tmp_path / "a", bake_parameters=bake, tyre=tyre, inputs=U, t=t)
    export_c(cm, tmp_path / "b", bake_parameters=bake, tyre=tyre, inputs=U, t=t)
    first = _tree(tmp_path / "a")
    assert set(first) == {p.name for p in a} == {"half_car.c", "half_car.h", "half_car_model.h", "half_car_model.c",
                                                  "main.c", "Makefile", "CMakeLists.txt", "README.md",
                                                  "maneuver_inputs.csv"}
    assert _tree(tmp_path / "b") == first
    export_c(cm, tmp_path / "a", bake_parameters=bake, tyre=tyre, inputs=U, t=t, force=True)   # same dir again
    assert _tree(tmp_path / "a") == first
    assert str(tmp_path) not in "".join(v.decode() for v in first.values())   # no paths baked in


def test_refuses_to_overwrite_without_force(models, tmp_path):
    cm = models["quarter_car"]
    out = tmp_path / "out"
    out.mkdir()
    (out / "Makefile").write_text("my own makefile\n")
    with pytest.raises(CamberError, match=re.escape(str(out / "Makefile"))):
        export_c(cm, out)
    assert _tree(out) == {"Makefile": b"my own makefile\n"}   # nothing written, nothing replaced
    export_c(cm, out, force=True)
    assert "my own" not in (out / "Makefile").read_text()
    before = _tree(out)
    with pytest.raises(CamberError, match=r"quarter_car\.c.*exists"):
        export_c(cm, out)
    assert _tree(out) == before


@pytest.mark.parametrize("bad", ["1car", "my-car", "quarter car", "car.v2", "a/b"])
def test_bad_c_name_raises(models, tmp_path, bad):
    with pytest.raises(CamberError, match="identifier"):
        export_c(models["quarter_car"], tmp_path / "out", name=bad)
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


@needs_make
def test_name_main_is_refused_or_builds(models, tmp_path):
    out = tmp_path / "out"
    try:
        export_c(models["quarter_car"], out, name="main")
    except CamberError:
        return
    proc = subprocess.run(["make"], cwd=out, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]


_BAD_SAMPLES = {
    "too-few-input-rows": (np.zeros((1, 11)), np.linspace(0.0, 1.0, 11)),
    "too-few-samples": (np.zeros((2, 5)), np.linspace(0.0, 1.0, 11)),
    "non-uniform-t": (np.zeros((2, 4)), np.array([0.0, 0.1, 0.3, 0.35])),
}


@pytest.mark.parametrize("case", list(_BAD_SAMPLES))
def test_bad_example_inputs_raise(models, tmp_path, case):
    U, t = _BAD_SAMPLES[case]
    with pytest.raises(CamberError):
        export_c(models["quarter_car"], tmp_path / "out", inputs=U, t=t)


@needs_make
def test_cmake_build_gives_the_same_example(built, tmp_path):
    _require("cmake", CMAKE)
    out, _, _ = built("quarter_car", False)
    src = tmp_path / "src"
    shutil.copytree(out, src, ignore=shutil.ignore_patterns("quarter_car_sim", "*.so", "*.o"))
    for cmd in ([CMAKE, "-S", str(src), "-B", str(tmp_path / "build")], [CMAKE, "--build", str(tmp_path / "build")]):
        proc = subprocess.run(cmd, capture_output=True, text=True)
        assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    run = [subprocess.run([exe, "maneuver_inputs.csv"], cwd=out, capture_output=True, text=True, check=True).stdout
           for exe in (str(out / "quarter_car_sim"), str(tmp_path / "build" / "quarter_car_sim"))]
    assert run[0] == run[1] and len(run[0].splitlines()) > 100


def _defines(text: str) -> dict:
    out = {}
    for m in re.finditer(r"^#define\s+(\w+)\s+(\S+)", text, re.M):
        assert m.group(1) not in out, f"{m.group(1)} defined twice"
        out[m.group(1)] = m.group(2)
    return out


def _c_array(text: str, name: str) -> np.ndarray:
    m = re.search(rf"const double {name}\[(\d+)\]\s*=\s*\{{([^}}]*)\}};", text)
    assert m, f"{name} not found"
    vals = np.array([float(v) for v in m.group(2).split(",")])
    assert vals.size == int(m.group(1))
    return vals


@pytest.mark.parametrize("model", MODELS)
def test_header_constants_and_default_arrays(models, tyre, tmp_path, model):
    cm = models[model]
    export_c(cm, tmp_path, tyre=tyre)
    N = model.upper()
    header = (tmp_path / f"{model}_model.h").read_text()
    source = (tmp_path / f"{model}_model.c").read_text()
    d = _defines(header)
    assert d[f"{N}_NX"] == str(cm.n_states) and d[f"{N}_NU"] == str(cm.n_inputs)
    assert d[f"{N}_NP"] == str(cm.n_params) and d[f"{N}_NY"] == str(len(cm.output_names))
    for kind, names in (("X", cm.state_names), ("U", cm.input_names), ("P", cm.parameter_names),
                        ("Y", cm.output_names)):
        for i, n in enumerate(names):
            ident = re.sub(r"\W", "_", n).upper()
            assert d.get(f"{N}_{kind}_{ident}") == str(i), f"{N}_{kind}_{ident} for {n!r}"
        assert len([k for k in d if k.startswith(f"{N}_{kind}_")]) == len(names)
    np.testing.assert_array_equal(_c_array(source, f"{model}_default_parameters"), cm.defaults)
    np.testing.assert_array_equal(_c_array(source, f"{model}_x0"), cm.static_equilibrium())
    np.testing.assert_array_equal(_c_array(source, f"{model}_tyre_parameters"), tyre.parameter_values)
    for decl in (f"{model}_default_parameters[{cm.n_params}]", f"{model}_x0[{cm.n_states}]",
                 f"int {model}_eval_rhs(", f"int {model}_eval_simulate(", f"int {model}_eval_tyre("):
        assert decl in header, decl
    gen_h = (tmp_path / f"{model}.h").read_text()
    for k in ("rhs", "jac_x", "jac_u", "outputs", "rk4_step", "semi_implicit_step", "simulate", "tyre"):
        assert re.search(rf"\bint {model}_{k}\(", gen_h), f"{model}_{k} not declared in {model}.h"


# --- bake_parameters ----------------------------------------------------------------------------

@pytest.mark.parametrize("model", MODELS)
def test_baked_functions_have_no_p_and_equal_defaults(models, tyre, model):
    cm = models[model]
    runtime = export_functions(cm, model, tyre=tyre)
    baked = export_functions(cm, model, tyre=tyre, bake_parameters=True)
    assert [f.name() for f in baked] == [f.name() for f in runtime]
    rng = np.random.default_rng(99 + MODELS.index(model))
    n = 200
    for fr, fb in zip(runtime, baked):
        assert "p" in fr.name_in()
        assert "p" not in fb.name_in() and fb.n_in() == fr.n_in() - 1, fb
        assert fb.name_in() == [s for s in fr.name_in() if s != "p"]
        args = [_random_arg(fr, i, cm, tyre, rng, n) for i in range(fr.n_in())]
        ip = fr.name_in().index("p")
        p_def = tyre.parameter_values if fr.name().endswith("_tyre") else cm.defaults
        args[ip] = np.tile(p_def[:, None], (1, n))
        ref = fr.map(n)(*args)
        got = fb.map(n)(*(args[:ip] + args[ip + 1:]))
        _assert_close(np.array(got), np.array(ref), n, what=fb.name())


# --- compile_shared -----------------------------------------------------------------------------

@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("CAMBER_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


@needs_cc
@pytest.mark.parametrize("model", MODELS)
def test_compile_shared_matches_vm(models, fresh_cache, model):
    cm = models[model]
    native = compile_shared(cm)
    lib = Path(native.info["native"])
    assert lib.exists() and fresh_cache in lib.parents
    for attr in ("name", "state_names", "input_names", "parameter_names", "output_names", "n_coordinates"):
        assert getattr(native, attr) == getattr(cm, attr), attr
    np.testing.assert_array_equal(native.defaults, cm.defaults)
    assert not native.rhs.is_a("SXFunction")    # really native code
    rng = np.random.default_rng(4242 + MODELS.index(model))
    for key in ("rhs", "jac_x", "jac_u", "outputs"):
        _compare_on_random(getattr(cm, key), getattr(native, key), cm, None, rng)
    # simulation, both fixed-step methods
    t, U = _bump(cm)
    inputs = {n: U[i] for i, n in enumerate(cm.input_names)}
    for method in ("rk4", "semi-implicit"):
        a = camber.simulate(cm, t, inputs=inputs, method=method)
        b = camber.simulate(native, t, inputs=inputs, method=method)
        for s in cm.state_names + cm.output_names:
            np.testing.assert_allclose(b[s], a[s], rtol=0, atol=1e-12 * max(1.0, np.max(np.abs(a[s]))),
                                       err_msg=f"{method} {s}")
    # second call: the cached library, no rebuild
    mtime = lib.stat().st_mtime_ns
    listing = sorted(p.name for p in lib.parent.iterdir())
    again = compile_shared(cm)             # how much faster this is: benchmarks/bench_compile_cache.py
    assert again.info["native"] == str(lib)
    assert lib.stat().st_mtime_ns == mtime and sorted(p.name for p in lib.parent.iterdir()) == listing
    x = cm.static_equilibrium()
    np.testing.assert_array_equal(np.array(again.rhs(x, np.zeros(cm.n_inputs), cm.defaults)),
                                  np.array(native.rhs(x, np.zeros(cm.n_inputs), cm.defaults)))


def test_missing_compiler_is_a_clear_error(models, tmp_path, monkeypatch, fresh_cache):
    empty = tmp_path / "empty-bin"
    empty.mkdir()
    monkeypatch.setenv("PATH", str(empty))
    monkeypatch.delenv("CC", raising=False)
    with pytest.raises(CamberError, match=r"(?i)no C compiler.*(CC|gcc|clang)"):
        find_compiler()
    with pytest.raises(CamberError, match=r"(?i)compiler"):
        compile_shared(models["quarter_car"])
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    with pytest.raises(CamberError, match=r"(?i)compiler"):
        find_compiler()


@needs_cc
def test_find_compiler_prefers_cc_env(monkeypatch):
    monkeypatch.setenv("CC", CC)
    assert find_compiler() == CC


# --- command line -------------------------------------------------------------------------------

def test_cli_export(models, tyre, tmp_path, capsys):
    from camber.cli import main

    cm = models["quarter_car"]
    out = tmp_path / "exp"
    assert main(["export", "quarter_car", "--out", str(out)]) == 0
    assert (out / "quarter_car.c").exists() and (out / "Makefile").exists()
    t, U = _bump(cm)
    csv = np.loadtxt(out / "maneuver_inputs.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(csv[:, 0], t)
    np.testing.assert_array_equal(csv[:, 1:].T, U)
    first = _tree(out)
    capsys.readouterr()
    assert main(["export", "quarter_car", "--out", str(out)]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if not line.startswith("[camber]")]
    assert len(err) == 1 and str(out / "quarter_car.c") in err[0] and "exists" in err[0], err
    assert _tree(out) == first
    # same bytes as the Python API with the same inputs
    export_c(cm, tmp_path / "api", inputs=U, t=t)
    assert _tree(tmp_path / "api") == first
    assert main(["export", "quarter_car", "--out", str(out), "--tire", "mf61_example.tir", "--bake-parameters",
                 "--force"]) == 0
    assert _tree(out) != first
    export_c(cm, tmp_path / "api2", inputs=U, t=t, tyre=tyre, bake_parameters=True)
    assert _tree(tmp_path / "api2") == _tree(out)
    capsys.readouterr()
    assert main(["export", "no_such_model", "--out", str(tmp_path / "x")]) == 2
    assert "no_such_model" in capsys.readouterr().err
