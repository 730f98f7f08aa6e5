"""Execute camber's tutorial notebooks and store them with their outputs (``make notebooks``).

Usage::

    python notebooks/execute.py [NOTEBOOK.ipynb ...]      # default: every notebooks/*.ipynb

Each notebook's code cells run in order in one fresh namespace (``__name__ == "__main__"``), with the
working directory in a temporary directory and matplotlib's Agg backend, in this Python process: no
Jupyter server, kernel, ``nbformat`` or ``nbclient`` is needed (the core install is casadi, sympy,
numpy and matplotlib).  The notebook is then rewritten, atomically, as nbformat 4.5 JSON with, per
code cell:

* ``execution_count`` (1, 2, ... in cell order);
* ``stream`` outputs: ``stdout`` and ``stderr`` as written from Python (in the order written), then
  whatever native code and subprocesses wrote to file descriptors 1 and 2 (the compiler, IPOPT),
  captured at the file-descriptor level as ipykernel does;
* an ``execute_result`` for a final bare expression that is not ``None`` (unless the cell ends with
  ``;``): ``text/plain`` (its ``repr``) plus ``text/html`` from ``_repr_html_`` and ``text/latex``
  from ``_repr_latex_`` when the object has them; a matplotlib Figure as ``image/png``; a matplotlib
  artist or a list of them (what ``ax.legend()`` or ``ax.set(...)`` return) is not shown, the figure
  it belongs to is;
* a ``display_data`` ``image/png`` for every matplotlib figure created in the cell and still alive at
  its end, in pyplot or not (camber draws on bare :class:`~matplotlib.figure.Figure` objects), saved
  at :data:`DPI` with ``bbox_inches="tight"`` and without PNG text or time chunks, so a rerun gives
  the same bytes where matplotlib draws the same pixels.  pyplot's figures are closed afterwards.

The notebook's metadata gets ``camber.sources_sha256`` (:func:`sources_sha256`, a hash of the code
cells' sources), so a notebook edited without rerunning is detectable (``tests/test_notebooks.py``).
Markdown cells are kept as they are; every cell gets an ``id`` if it has none.

A failing cell stops the run with one line on stderr naming the notebook, the cell and the line
(exit status 1); that notebook's file is left unchanged (notebooks stored before it stay stored).
"""

from __future__ import annotations

import argparse
import ast
import base64
import contextlib
import gc
import hashlib
import io
import json
import os
import re
import struct
import sys
import tempfile
import time
import traceback
import weakref
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

HERE = Path(__file__).resolve().parent

#: Resolution [dots per inch] of the stored figures (modest, so a notebook stays well under 1.5 MB).
DPI = 90
#: PNG chunks kept in stored figures: the critical ones and the pixel size; text and time chunks
#: (``tEXt``, ``zTXt``, ``iTXt``, ``tIME``) are dropped so that reruns give the same bytes.
PNG_KEEP = (b"IHDR", b"PLTE", b"IDAT", b"IEND", b"pHYs", b"tRNS", b"gAMA", b"sRGB", b"cHRM", b"iCCP")
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
_CELL_ID = re.compile(r"^[a-zA-Z0-9-_]{1,64}$")


class NotebookError(Exception):
    """A notebook that cannot be read or whose cell failed: the message is one line."""


def _camber_error(message: str) -> Exception:
    """camber's CamberError when camber is importable (it is, from a clone's venv), else NotebookError."""
    try:
        from camber.symbolic.errors import CamberError
    except ImportError:  # the executor itself needs nothing from camber
        return NotebookError(message)
    return CamberError(message)


# ------------------------------------------------------------------------------------------------
# reading, hashing, writing
# ------------------------------------------------------------------------------------------------
def _source(cell: dict) -> str:
    src = cell.get("source", "")
    return "".join(src) if isinstance(src, list) else str(src)


def sources_sha256(nb: dict) -> str:
    """SHA-256 (hex) of a notebook's code: the UTF-8 JSON list of its code cells' sources, in order.

    Markdown cells, outputs and metadata do not enter, so only a change that can change the outputs
    makes a stored notebook stale.

    Parameters
    ----------
    nb : dict
        A notebook as loaded from its JSON (``"cells"``, each with ``"cell_type"`` and ``"source"``;
        a source may be a string or a list of lines).

    Returns
    -------
    str
        64 hexadecimal digits.
    """
    code = [_source(c) for c in nb.get("cells", []) if c.get("cell_type") == "code"]
    return hashlib.sha256(json.dumps(code, ensure_ascii=False).encode("utf-8")).hexdigest()


def read_notebook(path: str | os.PathLike) -> dict:
    """Load a notebook's JSON and check that it is nbformat 4 with a list of cells.

    Parameters
    ----------
    path : str or path-like
        The ``.ipynb`` file.

    Returns
    -------
    dict
        The notebook.

    Raises
    ------
    CamberError
        One line naming the file when it is missing, not JSON or not an nbformat 4 notebook.
    """
    p = Path(path)
    try:
        nb = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise _camber_error(f"{p}: no such notebook") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise _camber_error(f"{p}: not a readable notebook JSON file ({str(exc).splitlines()[0]})") from None
    if not isinstance(nb, dict) or nb.get("nbformat") != 4 or not isinstance(nb.get("cells"), list):
        raise _camber_error(f"{p}: not an nbformat 4 notebook (needs \"nbformat\": 4 and a list of \"cells\")")
    for i, cell in enumerate(nb["cells"]):
        if not isinstance(cell, dict) or cell.get("cell_type") not in ("code", "markdown", "raw"):
            raise _camber_error(f"{p}: cell {i} has no valid \"cell_type\" (code, markdown or raw)")
    return nb


def _lines(text: str) -> list[str]:
    """A multi-line string as nbformat stores it on disk: a list of lines, each keeping its newline."""
    return text.splitlines(keepends=True)


def _write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same directory and ``os.replace``."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as fh:
            fh.write(text)
        with contextlib.suppress(OSError):
            os.chmod(tmp, path.stat().st_mode & 0o777 if path.exists() else 0o644)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def dumps(nb: dict) -> str:
    """The notebook as nbformat's own writer lays it out (``indent=1``, sorted keys, final newline)."""
    return json.dumps(nb, indent=1, sort_keys=True, ensure_ascii=False) + "\n"


# ------------------------------------------------------------------------------------------------
# figures
# ------------------------------------------------------------------------------------------------
def strip_png(data: bytes) -> bytes:
    """A PNG without its ancillary text and time chunks (see :data:`PNG_KEEP`).

    Parameters
    ----------
    data : bytes
        A PNG file.

    Returns
    -------
    bytes
        The same image; only the chunks named in :data:`PNG_KEEP` are kept, each with its CRC.
    """
    if not data.startswith(PNG_SIGNATURE):
        raise ValueError("not a PNG file")
    out, pos = [PNG_SIGNATURE], len(PNG_SIGNATURE)
    while pos + 8 <= len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        end = pos + 12 + length
        chunk = data[pos:end]
        if kind in PNG_KEEP:
            body = data[pos + 4:pos + 8 + length]
            if struct.unpack(">I", data[end - 4:end])[0] != zlib.crc32(body) & 0xFFFFFFFF:
                raise ValueError(f"PNG chunk {kind!r} has a bad CRC")
            out.append(chunk)
        pos = end
        if kind == b"IEND":
            break
    return b"".join(out)


def figure_png(fig: Any, dpi: int = DPI) -> bytes:
    """A matplotlib figure as stable PNG bytes: ``dpi``, tight bounding box, no metadata chunks.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure (pyplot-managed or not).
    dpi : int, optional
        Resolution [dots per inch], default :data:`DPI`.

    Returns
    -------
    bytes
        The PNG file.
    """
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight", metadata={"Software": None},
                facecolor="white")
    return strip_png(buf.getvalue())


def _png_output(fig: Any, output_type: str, count: int | None = None) -> dict:
    data = {"image/png": base64.b64encode(figure_png(fig)).decode("ascii") + "\n",
            "text/plain": _lines(_figure_text(fig))}
    out: dict = {"output_type": output_type, "data": data, "metadata": {}}
    if output_type == "execute_result":
        out["execution_count"] = count
    return out


def _figure_text(fig: Any) -> str:
    w, h = fig.get_size_inches() * fig.dpi
    return f"<Figure size {w:g}x{h:g} with {len(fig.axes)} Axes>"


class _FigureTracker:
    """Every matplotlib Figure created while active (weak references, in creation order)."""

    def __init__(self) -> None:
        self.created: list[weakref.ref] = []

    @contextlib.contextmanager
    def active(self) -> Iterator["_FigureTracker"]:
        from matplotlib.figure import Figure

        original = Figure.__init__
        tracker = self

        def init(fig, *args, **kwargs):
            original(fig, *args, **kwargs)
            tracker.created.append(weakref.ref(fig))

        Figure.__init__ = init
        try:
            yield self
        finally:
            Figure.__init__ = original

    def alive(self) -> list:
        seen, out = set(), []
        for ref in self.created:
            fig = ref()
            if fig is not None and id(fig) not in seen:
                seen.add(id(fig))
                out.append(fig)
        return out


def _is_artist(value: Any) -> bool:
    from matplotlib.artist import Artist

    if isinstance(value, Artist):
        return True
    return isinstance(value, (list, tuple)) and bool(value) and all(isinstance(v, Artist) for v in value)


# ------------------------------------------------------------------------------------------------
# capturing streams
# ------------------------------------------------------------------------------------------------
class _Streams:
    """stdout/stderr text in the order written, consecutive pieces of one stream merged."""

    def __init__(self) -> None:
        self.pieces: list[list[str]] = []

    def write(self, name: str, text: str) -> None:
        if not text:
            return
        if self.pieces and self.pieces[-1][0] == name:
            self.pieces[-1][1] += text
        else:
            self.pieces.append([name, text])

    def outputs(self) -> list[dict]:
        return [{"output_type": "stream", "name": n, "text": _lines(t)} for n, t in self.pieces if t]


class _Writer(io.TextIOBase):
    def __init__(self, streams: _Streams, name: str) -> None:
        self._streams, self._name = streams, name

    @property
    def encoding(self) -> str:  # a few libraries look at sys.stdout.encoding
        return "utf-8"

    def writable(self) -> bool:
        return True

    def write(self, text: str) -> int:
        self._streams.write(self._name, str(text))
        return len(text)

    def isatty(self) -> bool:
        return False


def _flush_c_stdio() -> None:
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):  # Windows, or no C library handle
        pass


@contextlib.contextmanager
def _captured(streams: _Streams, fds: bool = True) -> Iterator[None]:
    """Send Python's sys.stdout/sys.stderr to ``streams``; with ``fds``, also file descriptors 1, 2."""
    saved_fds: list[tuple[int, int, Any]] = []
    if fds:
        for fd in (1, 2):
            with contextlib.suppress(OSError, ValueError, AttributeError):
                (sys.__stdout__ if fd == 1 else sys.__stderr__).flush()
        _flush_c_stdio()
        for fd in (1, 2):
            try:
                keep = os.dup(fd)
            except OSError:
                continue
            sink = tempfile.TemporaryFile()
            os.dup2(sink.fileno(), fd)
            saved_fds.append((fd, keep, sink))
    try:
        with contextlib.redirect_stdout(_Writer(streams, "stdout")), \
                contextlib.redirect_stderr(_Writer(streams, "stderr")):
            yield
    finally:
        if saved_fds:
            _flush_c_stdio()
        for fd, keep, sink in saved_fds:
            os.dup2(keep, fd)
            os.close(keep)
            sink.seek(0)
            text = sink.read().decode("utf-8", errors="replace")
            sink.close()
            streams.write("stdout" if fd == 1 else "stderr", text)


# ------------------------------------------------------------------------------------------------
# running
# ------------------------------------------------------------------------------------------------
@dataclass
class Executed:
    """One executed notebook: the new notebook dict and what the run took."""

    path: Path
    notebook: dict
    seconds: float
    code_cells: int
    figures: int
    cell_seconds: list[float] = field(default_factory=list)


def _cell_ids(nb: dict, stem: str) -> None:
    """Give every cell a valid, unique ``id`` (kept where it has one)."""
    prefix = re.sub(r"[^a-zA-Z0-9]", "", stem.split("_")[0])[:8] or "cell"
    used: set[str] = set()
    for i, cell in enumerate(nb["cells"]):
        cid = cell.get("id")
        if not (isinstance(cid, str) and _CELL_ID.match(cid)) or cid in used:
            cid, k = f"c{prefix}-{i:02d}", 0
            while cid in used:
                k += 1
                cid = f"c{prefix}-{i:02d}-{k}"
        cell["id"] = cid
        used.add(cid)


def _failure_line(exc: BaseException, cell_name: str) -> str:
    """' at line N: ExcType: message' (N the line inside the cell where it failed), on one line."""
    line = None
    for frame in traceback.extract_tb(exc.__traceback__):
        if frame.filename == cell_name:
            line = frame.lineno
    if isinstance(exc, SyntaxError) and exc.filename == cell_name:
        line = exc.lineno
    text = " ".join(str(exc).split()) or "(no message)"
    where = f" at line {line}" if line is not None else ""
    return f"{where}: {type(exc).__name__}: {text}"


def _run_cell(source: str, name: str, namespace: dict) -> tuple[Any, bool]:
    """Execute ``source``; returns (value of a final bare expression or None, whether to show it)."""
    tree = ast.parse(source, filename=name)
    last = tree.body[-1] if tree.body else None
    show = isinstance(last, ast.Expr) and not source.rstrip().endswith(";")
    if isinstance(last, ast.Expr):
        body = ast.Module(body=tree.body[:-1], type_ignores=[])
        exec(compile(body, name, "exec"), namespace)
        return eval(compile(ast.Expression(last.value), name, "eval"), namespace), show
    exec(compile(tree, name, "exec"), namespace)
    return None, False


def _result_output(value: Any, count: int) -> dict | None:
    from matplotlib.figure import Figure

    if isinstance(value, Figure):
        return _png_output(value, "execute_result", count)
    if value is None or _is_artist(value):
        return None
    data: dict = {"text/plain": _lines(repr(value))}
    for method, mime in (("_repr_html_", "text/html"), ("_repr_latex_", "text/latex")):
        fn = getattr(value, method, None)
        if callable(fn):
            text = fn()
            if isinstance(text, str) and text:
                data[mime] = _lines(text)
    return {"output_type": "execute_result", "execution_count": count, "data": data, "metadata": {}}


def execute_notebook(path: str | os.PathLike, capture_fds: bool = True) -> Executed:
    """Run a notebook's code cells in order and return it with fresh outputs (the file is not written).

    Parameters
    ----------
    path : str or path-like
        The ``.ipynb`` file.
    capture_fds : bool, optional
        Also capture what native code and subprocesses write to file descriptors 1 and 2 (default).

    Returns
    -------
    Executed
        The executed notebook (``notebook``, with ``metadata.camber.sources_sha256``) and timings [s].

    Raises
    ------
    CamberError
        One line ``"NAME.ipynb: cell K (id ID) failed at line N: Type: message"`` when a cell raises
        (or the file is not a notebook).
    """
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    p = Path(path)
    nb = read_notebook(p)
    _cell_ids(nb, p.stem)
    namespace: dict = {"__name__": "__main__"}
    count, figures, times = 0, 0, []
    t_start = time.perf_counter()
    old_cwd = os.getcwd()
    plt.close("all")
    with tempfile.TemporaryDirectory(prefix="camber-notebook-") as work:
        os.chdir(work)
        try:
            for index, cell in enumerate(nb["cells"]):
                if cell["cell_type"] != "code":
                    cell.pop("outputs", None)
                    cell.pop("execution_count", None)
                    continue
                count += 1
                source = _source(cell)
                name = f"<{p.name} cell {index}>"
                streams, tracker = _Streams(), _FigureTracker()
                before = set(plt.get_fignums())
                tic = time.perf_counter()
                try:
                    # the result's repr and the figures' drawing run captured too (they may print)
                    with tracker.active(), _captured(streams, capture_fds):
                        value, show = _run_cell(source, name, namespace)
                        result = _result_output(value, count) if show else None
                        shown = value if result is not None else None
                        gc.collect()  # a figure dropped in the cell (kept only by its cycles) is gone
                        figs = [f for f in tracker.alive() if f is not shown]
                        figs += [f for n in plt.get_fignums() if n not in before
                                 for f in [plt.figure(n)] if f is not shown and all(f is not g for g in figs)]
                        displays = [_png_output(f, "display_data") for f in figs]
                except (Exception, SystemExit) as exc:
                    plt.close("all")
                    raise _camber_error(f"{p.name}: cell {index} (id {cell['id']}) failed"
                                        f"{_failure_line(exc, name)}") from None
                times.append(time.perf_counter() - tic)
                plt.close("all")
                figures += len(displays) + (1 if result is not None and "image/png" in result["data"] else 0)
                cell["execution_count"] = count
                cell["outputs"] = streams.outputs() + ([result] if result else []) + displays
                cell.setdefault("metadata", {})
        finally:
            os.chdir(old_cwd)
    for cell in nb["cells"]:
        cell["source"] = _lines(_source(cell))
        cell.setdefault("metadata", {})
    nb["nbformat"], nb["nbformat_minor"] = 4, 5
    meta = nb.setdefault("metadata", {})
    meta.setdefault("kernelspec", {"display_name": "Python 3", "language": "python", "name": "python3"})
    meta.setdefault("language_info", {"name": "python"})
    meta["camber"] = {"sources_sha256": sources_sha256(nb),
                      "executed_by": "notebooks/execute.py (make notebooks)"}
    return Executed(p, nb, time.perf_counter() - t_start, count, figures, times)


def store_notebook(path: str | os.PathLike, capture_fds: bool = True) -> Executed:
    """Execute a notebook and write it back with its outputs, atomically (unchanged if a cell fails).

    Parameters
    ----------
    path : str or path-like
        The ``.ipynb`` file.
    capture_fds : bool, optional
        As :func:`execute_notebook`.

    Returns
    -------
    Executed
        What :func:`execute_notebook` returned.
    """
    run = execute_notebook(path, capture_fds)
    _write_atomic(Path(path), dumps(run.notebook))
    return run


def main(argv: list[str] | None = None) -> int:
    """Command line: execute and store the notebooks given (default all of ``notebooks/``).

    Returns
    -------
    int
        0 when every notebook ran, 1 when a cell failed (one line on stderr), 2 on bad arguments.
    """
    parser = argparse.ArgumentParser(prog="python notebooks/execute.py",
                                     description="Execute notebooks and store them with their outputs.")
    parser.add_argument("notebooks", nargs="*", type=Path,
                        help="notebooks to execute (default: every notebooks/*.ipynb, in name order)")
    args = parser.parse_args(argv)
    paths = args.notebooks or sorted(HERE.glob("*.ipynb"))
    if not paths:
        print(f"error: no notebooks in {HERE}", file=sys.stderr)
        return 2
    for path in paths:
        try:
            run = store_notebook(path)
        except (NotebookError, ValueError) as exc:  # CamberError is a ValueError
            print(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
            return 1
        size = Path(path).stat().st_size
        print(f"{Path(path).name}: {run.code_cells} code cells, {run.figures} figures, "
              f"{run.seconds:.1f} s, {size / 1024:.0f} kB", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
