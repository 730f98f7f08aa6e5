"""The core install is casadi, sympy, numpy and matplotlib: the package needs nothing else to import.

scipy, pandas, dask, xarray, fmpy and python-control are optional extras (``pyproject.toml``); the
benchmarks' baselines and the test tools are not the package's at all.  Two checks:

* statically, no module of the package imports an optional package at module level (class bodies
  and ``if``/``try`` blocks at module level count), and every lazy import (inside a function) is of a
  package that an optional extra of ``pyproject.toml`` installs;
* dynamically, in a fresh interpreter where every optional package is made unimportable, every
  module of the package imports.  (That a feature needing an extra then fails with a one-line error
  naming the ``pip install`` to run is checked by each feature's own tests.)
"""

import ast
import subprocess
import sys
import textwrap
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("camber", "symbolic", "codegen", "ocp")
CORE = {"casadi", "sympy", "numpy", "matplotlib"}
#: what the extras bring (import names), and what must never be imported by the package
OPTIONAL = {"scipy", "pandas", "dask", "distributed", "xarray", "fmpy", "control"}
NEVER = {"rockit", "commonroad", "hypothesis", "pytest"}
#: import name -> distribution name where they differ
DISTRIBUTION = {"distributed": "dask"}


def _imports(path: Path) -> tuple[set[str], set[str]]:
    """(module-level imports, imports inside functions) of one file, as top-level package names."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    module_level, lazy = set(), set()

    def names(node):
        if isinstance(node, ast.Import):
            return {a.name.split(".")[0] for a in node.names}
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            return {node.module.split(".")[0]}
        return set()

    def visit(node, in_function):
        for child in ast.iter_child_nodes(node):
            found = names(child)
            (lazy if in_function else module_level).update(found)
            visit(child, in_function or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)))

    visit(tree, False)
    return module_level, lazy


def _extras() -> set[str]:
    """Distribution names the optional extras (not 'test' or 'bench') install."""
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    out = set()
    for extra, reqs in data["project"]["optional-dependencies"].items():
        if extra in ("test", "bench"):
            continue
        for r in reqs:
            name = r.split("[")[0]
            for sep in "<>=!~ ;":
                name = name.split(sep)[0]
            out.add(name.strip().lower())
    return out


def _package_files():
    for pkg in PACKAGES:
        yield from (ROOT / pkg).rglob("*.py")


def test_optional_packages_are_imported_lazily_and_declared():
    extras = _extras()
    offenders = {}
    for path in _package_files():
        top, lazy = _imports(path)
        bad = sorted((top & (OPTIONAL | NEVER)) | (lazy & NEVER)
                     | {m for m in lazy & OPTIONAL if DISTRIBUTION.get(m, m) not in extras})
        if bad:
            offenders[str(path.relative_to(ROOT))] = bad
    assert not offenders, (f"imports beyond the core {sorted(CORE)} at module level, never allowed, or not in an "
                           f"optional extra of pyproject.toml: {offenders}")


def test_every_module_imports_without_the_optional_packages():
    modules = []
    for pkg, name in (("camber", "camber"), ("symbolic", "camber.symbolic"), ("codegen", "camber.codegen"),
                      ("ocp", "camber.ocp")):
        for path in sorted((ROOT / pkg).rglob("*.py")):
            rel = path.relative_to(ROOT / pkg).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            if "data" in parts:
                continue
            modules.append(".".join([name, *parts]))
    code = textwrap.dedent(f"""
        import importlib, sys
        for m in {sorted(OPTIONAL)!r}:
            sys.modules[m] = None          # "import m" now raises ImportError
        failed = []
        for name in {modules!r}:
            try:
                importlib.import_module(name)
            except Exception as e:
                failed.append(f"{{name}}: {{type(e).__name__}}: {{e}}")
        print("\\n".join(failed))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600, cwd=ROOT)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip() == "", out.stdout
    assert len(modules) > 100
