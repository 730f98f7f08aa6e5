"""Every tutorial notebook runs top to bottom (code cells executed in order in one namespace).

matplotlib's backend is Agg for the whole suite (tests/conftest.py).
"""

import json
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("*.ipynb"))


def test_there_are_notebooks():
    assert NOTEBOOKS, "no notebooks found"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_runs(path, tmp_path, monkeypatch):
    nb = json.loads(path.read_text())
    assert nb["nbformat"] == 4
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "__main__"}
    cells = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert cells
    for i, cell in enumerate(cells):
        source = "".join(cell["source"])
        code = compile(source, f"{path.name}[cell {i}]", "exec")
        exec(code, namespace)
    import matplotlib.pyplot as plt

    plt.close("all")
    # the notebook's own checks ran (it asserts its closed-form comparisons)
    assert namespace.get("CHECKED") is True
