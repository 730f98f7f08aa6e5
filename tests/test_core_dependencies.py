"""The core install is casadi, sympy, numpy and matplotlib: the package imports nothing else.

scipy, pandas and the benchmarks' baselines are test or optional extras; a module of the package that
imports one of them would fail on a core install (``make demo`` installs only the core).  The check
reads the sources (every ``import``/``from`` statement, at any depth, lazy ones too).
"""

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("camber", "symbolic", "codegen", "ocp")
CORE = {"casadi", "sympy", "numpy", "matplotlib"}
#: modules of the standard library and camber itself are fine; these are what the extras bring
NOT_CORE = {"scipy", "pandas", "dask", "fmpy", "control", "rockit", "commonroad", "hypothesis", "pytest"}


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module.split(".")[0])
    return out


def test_the_package_imports_only_the_core_dependencies():
    offenders = {}
    for pkg in PACKAGES:
        for path in (ROOT / pkg).rglob("*.py"):
            bad = imported_modules(path) & NOT_CORE
            if bad:
                offenders[str(path.relative_to(ROOT))] = sorted(bad)
    assert not offenders, f"non-core imports in the package (core: {sorted(CORE)}): {offenders}"
