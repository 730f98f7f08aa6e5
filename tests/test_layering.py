"""Data flows one way (DESIGN.md): symbolic never imports CasADi; lower layers never import higher ones."""

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parent.parent


def test_symbolic_does_not_load_casadi():
    code = ("import sys, camber.symbolic, camber.symbolic.vehicles as v; v.build('half_car');"
            "print('casadi' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def _imports(folder: str) -> set[str]:
    found = set()
    for f in (ROOT / folder).rglob("*.py"):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import):
                found |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                found.add(node.module)
    return found


def test_lower_layers_do_not_import_higher_ones():
    sym = _imports("symbolic")
    assert not any(m.startswith(("camber.codegen", "camber.ocp", "casadi")) for m in sym), sym
    assert not any(m.startswith("camber.") and not m.startswith("camber.symbolic") for m in sym)
    gen = _imports("codegen")
    assert not any(m.startswith("camber.ocp") for m in gen)
    assert not any(m.startswith("camber.") and not m.startswith(("camber.symbolic", "camber.codegen"))
                   for m in gen), gen
