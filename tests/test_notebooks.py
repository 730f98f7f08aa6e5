"""The tutorial notebooks: they run, they are stored executed, and the executor that stores them works.

* Every notebook runs top to bottom here, in the test's own namespace (code cells executed in order),
  and sets ``CHECKED = True`` after its own assertions (closed forms, independent paths).
* Every stored notebook is executed and current: valid nbformat 4.5, each code cell has its
  ``execution_count`` (1, 2, ...), no stored error, at least one figure, PNGs without metadata
  chunks, and ``metadata.camber.sources_sha256`` equals the hash of its code cells now, so editing a
  notebook without ``make notebooks`` fails here, saying so.
* ``notebooks/execute.py`` (the executor behind ``make notebooks``) on a tiny synthetic notebook:
  streams (Python and file-descriptor level), figures (pyplot and bare ``Figure``), a final expression
  with ``_repr_html_``/``_repr_latex_``, a failing cell (one line, file untouched), reruns giving the
  same bytes.

matplotlib's backend is Agg for the whole suite (tests/conftest.py).  ``nbformat`` (for the official
schema) comes with the test extra (FMPy needs it); the executor itself does not use it.
"""

from __future__ import annotations

import base64
import importlib.util
import json
import struct
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOK_DIR = ROOT / "notebooks"
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))
EXPECTED = ["01_quarter_car", "02_tyres_and_fitting", "03_suspension_kinematics", "04_identification",
            "05_standard_tests"]
MAX_BYTES = 1_500_000
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _load_executor():
    spec = importlib.util.spec_from_file_location("camber_notebook_execute", NOTEBOOK_DIR / "execute.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module       # dataclasses look their module up while the file runs
    spec.loader.exec_module(module)
    return module


execute = _load_executor()


def png_chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    """``(type, body)`` of every chunk of a PNG file, checking the signature (independent of the executor)."""
    assert data.startswith(PNG_SIGNATURE), "not a PNG"
    out, pos = [], 8
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        out.append((data[pos + 4:pos + 8], data[pos + 8:pos + 8 + length]))
        pos += 12 + length
    assert out[0][0] == b"IHDR" and out[-1][0] == b"IEND"
    return out


def images(nb: dict) -> list[bytes]:
    return [base64.b64decode("".join(o["data"]["image/png"]))
            for c in nb["cells"] if c["cell_type"] == "code"
            for o in c["outputs"] if "image/png" in o.get("data", {})]


def text(value) -> str:
    return "".join(value) if isinstance(value, list) else value


# ------------------------------------------------------------------------------------------------
# the notebooks
# ------------------------------------------------------------------------------------------------
def test_the_notebooks_are_the_five_tutorials():
    assert [p.stem for p in NOTEBOOKS] == EXPECTED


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


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_stored_notebook_is_executed_and_current(path):
    import nbformat

    raw = path.read_text(encoding="utf-8")
    nb = json.loads(raw)
    nbformat.validate(nbformat.reads(raw, as_version=4))          # the official 4.x schema
    assert (nb["nbformat"], nb["nbformat_minor"]) == (4, 5)
    stored = nb.get("metadata", {}).get("camber", {}).get("sources_sha256")
    assert stored == execute.sources_sha256(nb), (
        f"notebooks/{path.name} changed since it was executed (or was never executed): run `make notebooks` "
        f"(python notebooks/execute.py notebooks/{path.name}) and commit the result")
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert [c["execution_count"] for c in code] == list(range(1, len(code) + 1)), \
        f"{path.name}: not every code cell is executed in order"
    kinds = [o["output_type"] for c in code for o in c["outputs"]]
    assert "error" not in kinds and "stream" in kinds
    pngs = images(nb)
    assert pngs, f"{path.name}: no figure stored"
    for png in pngs:
        chunks = {kind for kind, _ in png_chunks(png)}
        assert not chunks & {b"tEXt", b"zTXt", b"iTXt", b"tIME"}, f"{path.name}: a PNG keeps metadata {chunks}"
    assert path.stat().st_size < MAX_BYTES, f"{path.name}: {path.stat().st_size} bytes stored"


def test_quarter_car_road_and_bench_cell_asserts():
    """The ISO 8608 road and bench cell of notebook 01 checks its numbers (it has failed on a wrong class)."""
    nb = json.loads((NOTEBOOK_DIR / "01_quarter_car.ipynb").read_text())
    cell = next(text(c["source"]) for c in nb["cells"] if "iso8608" in text(c["source"]))
    assert cell.count("assert") >= 5
    for needle in ("128e-6", "512e-6", "F / p[\"k_t\"]", "np.fft.rfft"):
        assert needle in cell
    printed = "".join(text(o["text"]) for c in nb["cells"] if "iso8608" in text(c["source"])
                      for o in c["outputs"] if o["output_type"] == "stream")
    assert "fitted Gd(n0)" in printed and "steady rise" in printed


# ------------------------------------------------------------------------------------------------
# the executor on a tiny synthetic notebook
# ------------------------------------------------------------------------------------------------
CELLS = [
    ("markdown", "# tiny\n\nA notebook for the executor's tests."),
    ("code", "import os, subprocess, sys\n"
             "print('hello')\n"
             "sys.stderr.write('careful\\n')\n"
             "print('again')\n"
             "subprocess.run([sys.executable, '-c', 'print(\"from a subprocess\")'], check=True)\n"
             "open('scratch.txt', 'w').write('x')\n"
             "WHERE = os.getcwd()"),
    ("code", "import matplotlib.pyplot as plt\n"
             "from matplotlib.figure import Figure\n"
             "fig, ax = plt.subplots(figsize=(3, 2))\n"
             "ax.plot([0, 1, 2], [0, 1, 0], label='tent')\n"
             "bare = Figure(figsize=(2, 2))\n"
             "bare.add_subplot().bar([0, 1], [1, 2])\n"
             "temporary = Figure(figsize=(4, 4))\n"
             "temporary.add_subplot()\n"
             "del temporary\n"
             "ax.legend()"),
    ("code", "class Shown:\n"
             "    def __repr__(self):\n"
             "        return 'Shown()'\n"
             "    def _repr_html_(self):\n"
             "        return '<b>shown</b>'\n"
             "    def _repr_latex_(self):\n"
             "        return '$s_{hown}$'\n"
             "Shown()"),
    ("code", "Shown();"),
    ("code", "result = Figure(figsize=(2, 1))\nresult.add_subplot().plot([1, 2])\nresult"),
    ("code", "CHECKED = True\n6 * 7"),
]


def tiny_notebook(cells=CELLS) -> dict:
    return {"nbformat": 4, "nbformat_minor": 5, "metadata": {},
            "cells": [{"cell_type": kind, "metadata": {}, "source": src,
                       **({"execution_count": None, "outputs": []} if kind == "code" else {})}
                      for kind, src in cells]}


def write(path: Path, nb: dict) -> Path:
    path.write_text(json.dumps(nb))
    return path


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """The synthetic notebook stored once by ``store_notebook`` (read-only), and a second run's notebook."""
    d = tmp_path_factory.mktemp("tiny")
    path = write(d / "tiny.ipynb", tiny_notebook())
    run = execute.store_notebook(path)
    again = execute.execute_notebook(path)
    return path, json.loads(path.read_text()), run, again.notebook


def code_cells(nb):
    return [c for c in nb["cells"] if c["cell_type"] == "code"]


def test_executor_writes_valid_nbformat(tiny):
    import nbformat

    path, nb, run, _ = tiny
    nbformat.validate(nbformat.reads(path.read_text(), as_version=4))
    assert (nb["nbformat"], nb["nbformat_minor"]) == (4, 5)
    ids = [c["id"] for c in nb["cells"]]
    assert len(set(ids)) == len(ids) == len(CELLS)
    assert [c["execution_count"] for c in code_cells(nb)] == [1, 2, 3, 4, 5, 6]
    assert nb["cells"][0] == {"cell_type": "markdown", "id": ids[0], "metadata": {},
                              "source": ["# tiny\n", "\n", "A notebook for the executor's tests."]}
    assert nb["metadata"]["camber"]["sources_sha256"] == execute.sources_sha256(tiny_notebook())
    assert run.code_cells == 6 and run.figures == 3


def test_executor_captures_streams_in_order(tiny, tmp_path):
    path, nb, _, _ = tiny
    outs = code_cells(nb)[0]["outputs"]
    streams = [(o["name"], text(o["text"])) for o in outs if o["output_type"] == "stream"]
    # Python's writes in the order written, then what the subprocess wrote to file descriptor 1
    assert streams == [("stdout", "hello\n"), ("stderr", "careful\n"), ("stdout", "again\nfrom a subprocess\n")]
    # the last statement is an assignment: nothing to show; the cell ran in a temporary directory
    assert [o["output_type"] for o in outs] == ["stream"] * 3
    assert not (Path.cwd() / "scratch.txt").exists() and not (path.parent / "scratch.txt").exists()


def test_executor_stores_every_live_figure_once(tiny):
    _, nb, _, again = tiny
    outs = code_cells(nb)[1]["outputs"]
    shown = [o for o in outs if o["output_type"] == "display_data"]
    # the pyplot figure and the bare Figure kept in a variable; not the dropped one, not ax.legend()'s repr
    assert len(shown) == 2 and all(o["output_type"] != "execute_result" for o in outs)
    assert [text(o["data"]["text/plain"]) for o in shown] == ["<Figure size 300x200 with 1 Axes>",
                                                             "<Figure size 200x200 with 1 Axes>"]
    for o in shown:
        chunks = png_chunks(base64.b64decode(o["data"]["image/png"]))
        width, height = struct.unpack(">II", chunks[0][1][:8])
        assert 60 <= width <= 3 * execute.DPI and 60 <= height <= 3 * execute.DPI    # 90 dpi, tight box
        assert not {k for k, _ in chunks} & {b"tEXt", b"zTXt", b"iTXt", b"tIME"}
    # a second run gives the same bytes (figures included)
    assert images(nb) == images(again) and len(images(nb)) == 3


def test_executor_final_expression(tiny):
    _, nb, _, _ = tiny
    cells = code_cells(nb)
    (result,) = cells[2]["outputs"]
    assert result["output_type"] == "execute_result" and result["execution_count"] == 3
    assert {k: text(v) for k, v in result["data"].items()} == \
        {"text/plain": "Shown()", "text/html": "<b>shown</b>", "text/latex": "$s_{hown}$"}
    assert cells[3]["outputs"] == []                       # a trailing ';' hides the value
    (fig,) = cells[4]["outputs"]                           # a Figure as the value: shown once, as a PNG
    assert fig["output_type"] == "execute_result" and "image/png" in fig["data"]
    (answer,) = cells[5]["outputs"]
    assert text(answer["data"]["text/plain"]) == "42" and answer["execution_count"] == 6


def test_sources_hash_follows_code_only():
    nb = tiny_notebook()
    h = execute.sources_sha256(nb)
    as_lines = json.loads(json.dumps(nb))
    for c in as_lines["cells"]:
        c["source"] = c["source"].splitlines(keepends=True)
    assert execute.sources_sha256(as_lines) == h             # a list of lines is the same source
    nb["cells"][0]["source"] += "\nmore prose"
    assert execute.sources_sha256(nb) == h                   # markdown does not make outputs stale
    nb["cells"][-1]["source"] = "CHECKED = True\n6 * 8"
    assert execute.sources_sha256(nb) != h


def test_failing_cell_is_one_line_and_leaves_the_file(tmp_path, capsys):
    good = write(tmp_path / "good.ipynb", tiny_notebook([("code", "x = 1\nprint(x)")]))
    bad = write(tmp_path / "bad.ipynb", tiny_notebook([("markdown", "# bad"), ("code", "y = 2"),
                                                       ("code", "z = y\nz = z / 0\nprint(z)")]))
    later = write(tmp_path / "later.ipynb", tiny_notebook([("code", "print('never')")]))
    before = {p: p.read_bytes() for p in (bad, later)}
    assert execute.main([str(good), str(bad), str(later)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    assert err.startswith("error: bad.ipynb: cell 2 (id ") and "failed at line 2: ZeroDivisionError" in err
    assert all(p.read_bytes() == b for p, b in before.items())                 # untouched, the later one not run
    assert code_cells(json.loads(good.read_text()))[0]["outputs"][0]["text"] == ["1\n"]    # stored before it


def test_not_a_notebook_is_one_line(tmp_path, capsys):
    broken = tmp_path / "broken.ipynb"
    broken.write_text("{not json")
    assert execute.main([str(broken)]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "broken.ipynb" in err and "not a readable notebook" in err
    v3 = write(tmp_path / "old.ipynb", {"nbformat": 3, "worksheets": []})
    assert execute.main([str(v3)]) == 1
    assert "old.ipynb: not an nbformat 4 notebook" in capsys.readouterr().err


def test_command_line_as_make_notebooks_runs_it(tmp_path):
    path = write(tmp_path / "cli.ipynb", tiny_notebook([("code", "print('from the command line')")]))
    proc = subprocess.run([sys.executable, str(NOTEBOOK_DIR / "execute.py"), str(path)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("cli.ipynb: 1 code cells, 0 figures,")
    stored = json.loads(path.read_text())
    assert code_cells(stored)[0]["outputs"][0]["text"] == ["from the command line\n"]
