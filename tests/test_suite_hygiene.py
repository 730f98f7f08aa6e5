"""The test suite's own rules (tests/conftest.py) hold, and the packaging metadata agrees with the package.

* A test or module that skips itself is a failure naming the reason and the remedy (unless
  ``CAMBER_ALLOW_SKIPS=1``).
* Under ``CI=true`` Hypothesis is derandomised (the same examples every run, no database).
* No test measures wall-clock time (speed belongs to ``benchmarks/``) and ``camber demo`` is run
  only by the session fixture.
* pyproject.toml: SPDX licence with camber's LICENSE, one version (dynamic from
  ``camber.__version__``, also what ``camber --version`` prints), every data folder declared, the
  test extra carries cmake.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent


def _env(**extra) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("CI", "CAMBER_ALLOW_SKIPS", "HYPOTHESIS_PROFILE")}
    env.update(extra)
    return env


@pytest.fixture
def skipping_suite(tmp_path):
    """A tiny suite with camber's conftest: one passing test, one skipping test, one skipping module."""
    shutil.copy(TESTS / "conftest.py", tmp_path / "conftest.py")
    (tmp_path / "test_a.py").write_text("import pytest\n\ndef test_ok():\n    assert True\n\n"
                                        "def test_skips():\n    pytest.skip('no frobnicator')\n")
    (tmp_path / "test_b.py").write_text("import pytest\npytest.importorskip('no_such_module_xyz')\n\n"
                                        "def test_never():\n    pass\n")
    return tmp_path


def _pytest(path: Path, env: dict) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", str(path)],
                          capture_output=True, text=True, cwd=path if path.is_dir() else path.parent, env=env,
                          timeout=300)


def test_a_skipping_test_fails_loudly(skipping_suite):
    run = _pytest(skipping_suite / "test_a.py", _env())
    assert run.returncode == 1, run.stdout[-3000:]
    assert "test_skips skipped itself (no frobnicator)" in run.stdout
    assert "pip install -e '.[test]'" in run.stdout
    assert re.search(r"\b1 failed, 1 passed\b", run.stdout)


def test_a_module_skipping_at_import_stops_the_run_loudly(skipping_suite):
    run = _pytest(skipping_suite / "test_b.py", _env())
    assert run.returncode != 0, run.stdout[-3000:]
    assert "test_b.py skipped itself at import" in run.stdout and "no_such_module_xyz" in run.stdout


def test_skips_can_be_allowed_explicitly(skipping_suite):
    run = _pytest(skipping_suite, _env(CAMBER_ALLOW_SKIPS="1"))
    assert run.returncode == 0, run.stdout[-3000:]
    assert re.search(r"1 passed, 2 skipped", run.stdout)


@pytest.mark.parametrize("ci, derandomized", [("true", True), ("1", True), (None, False), ("false", False)])
def test_hypothesis_is_derandomised_under_ci(ci, derandomized):
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import conftest; from hypothesis import settings; "
            "print(settings.default.derandomize, settings.default.database, conftest.HYPOTHESIS_PROFILE)")
    env = _env() if ci is None else _env(CI=ci)
    out = subprocess.run([sys.executable, "-c", code, str(TESTS)], capture_output=True, text=True, env=env,
                         check=True).stdout.split()
    assert out[0] == str(derandomized) and out[-1] == ("ci" if derandomized else "dev")
    if derandomized:
        assert out[1] == "None"                      # no example database on CI


def _test_sources():
    return [p for p in TESTS.rglob("*.py") if p.name != Path(__file__).name]


#: known offenders, to be removed (each reported to the lead); a new one fails the test
KNOWN_TIMINGS: dict[str, str] = {}


def test_no_test_asserts_on_wall_clock_time():
    """Wall-clock measurements (perf_counter, process_time, timeit, time.time() differences) belong in
    benchmarks/; ``time.monotonic`` stays allowed for polling deadlines, ``time.time()`` for file stamps."""
    pattern = re.compile(r"\b(perf_counter|process_time)\(|\btimeit\b|\btime\.time\(\)\s*-")
    offenders = {str(p.relative_to(ROOT)) for p in _test_sources() if pattern.search(p.read_text())}
    assert not offenders - set(KNOWN_TIMINGS), f"timings belong in benchmarks/, not tests: {sorted(offenders)}"


def test_a_skipping_test_marked_may_skip_stays_a_skip(tmp_path):
    shutil.copy(TESTS / "conftest.py", tmp_path / "conftest.py")
    (tmp_path / "test_c.py").write_text("import pytest\n\n@pytest.mark.may_skip\n"
                                        "@pytest.mark.skipif(True, reason='needs a non-root user')\n"
                                        "def test_perm():\n    pass\n")
    run = _pytest(tmp_path, _env())
    assert run.returncode == 0, run.stdout[-3000:]
    assert "1 skipped" in run.stdout and "needs a non-root user" in run.stdout


def test_the_demo_runs_only_in_the_session_fixture():
    calls = {str(p.relative_to(ROOT)): len(re.findall(r"""main\(\[\s*["']demo["']""", p.read_text()))
             for p in _test_sources()}
    assert calls["tests/conftest.py"] == 1
    # other calls only for the refusal / --force checks, never a second full run (see test_demo.py)
    assert sum(calls.values()) - calls["tests/conftest.py"] <= 2
    assert "run_demo(" not in "".join(p.read_text() for p in _test_sources() if p.name != "conftest.py")


# --- packaging -----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def pyproject():
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_spdx_licence_and_licence_files(pyproject):
    project = pyproject["project"]
    assert project["license"] == "MIT AND BSD-3-Clause AND BSD-2-Clause"     # SPDX expression, not the deprecated table
    assert pyproject["build-system"]["requires"] == ["setuptools>=77"]
    assert "LICENSE" in project["license-files"]
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License") and "Copyright (c) 2026 the camber developers" in text
    for pattern in project["license-files"]:
        assert list(ROOT.glob(pattern)), pattern


def test_one_version_number(pyproject):
    import camber

    assert "version" not in pyproject["project"] and "version" in pyproject["project"]["dynamic"]
    assert pyproject["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "camber.__version__"}
    run = subprocess.run([sys.executable, "-m", "camber.cli", "--version"], capture_output=True, text=True, check=True)
    assert run.stdout.strip() == f"camber {camber.__version__}"
    assert re.fullmatch(r"\d+\.\d+\.\d+", camber.__version__)


def test_every_package_and_data_folder_is_declared(pyproject):
    tool = pyproject["tool"]["setuptools"]
    declared = set(tool["packages"])
    dirs = tool["package-dir"]
    found = set()
    for package, folder in dirs.items():
        base = ROOT / folder
        for d in [base, *[p for p in base.rglob("*") if p.is_dir()]]:
            if d.name == "__pycache__" or not any(f.is_file() and f.suffix != ".pyc" for f in d.iterdir()):
                continue
            name = ".".join([package, *d.relative_to(base).parts])
            if any(name == other or name.startswith(other + ".") for other in dirs if other != package
                   and other.startswith(package + ".")):
                continue                              # mapped to its own folder (camber.symbolic -> symbolic/)
            found.add(name)
    assert found <= declared, f"not in [tool.setuptools] packages: {sorted(found - declared)}"
    data = tool["package-data"]
    for package in (p for p in declared if p.startswith("camber.data.")):
        folder = ROOT / "camber" / Path(*package.split(".")[1:])
        files = {f.name for f in folder.iterdir() if f.is_file() and not f.name.startswith(".")}
        covered = {f for f in files for pat in data.get(package, []) if Path(f).match(pat)}
        assert files == covered, f"{package}: files not in package-data: {sorted(files - covered)}"


def test_the_test_extra_has_what_the_tests_need(pyproject):
    extra = " ".join(pyproject["project"]["optional-dependencies"]["test"])
    for name in ("pytest", "hypothesis", "scipy", "cmake"):
        assert re.search(rf"\b{name}\b", extra), name
