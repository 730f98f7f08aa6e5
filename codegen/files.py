"""Atomic file writes: nothing the user owns is half-written or silently replaced.

Every file camber writes goes through :func:`atomic_write` (and every CSV through
:func:`write_csv`), so all of them follow one set of rules:

* text is **UTF-8** (what every camber reader decodes), whatever the locale says;
* line endings are **LF** on every platform (``newline=""``: no translation on Windows; the CSV
  writer is told ``lineterminator="\\n"``);
* the data go to a temporary file in the target's directory, are flushed and ``fsync``'ed, and
  only then is the file renamed over the target (``os.replace``), and the directory entry synced
  where the platform allows it: a crash or a full disk leaves the old file or the new one, never
  a mixture;
* an existing file is replaced only with ``force``.
"""

from __future__ import annotations

import csv
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Iterable, Iterator, Sequence

from camber.symbolic.errors import CamberError

__all__ = ["atomic_write", "check_writable", "write_csv", "format_cell", "jsonable"]


def check_writable(path: str | Path, force: bool = False) -> Path:
    """Refuse to replace an existing file unless ``force``; return the path.

    Parameters
    ----------
    path : str or Path
        The file to be written.
    force : bool
        Allow replacing an existing file.

    Returns
    -------
    Path

    Raises
    ------
    CamberError
        ``"<path>: exists; use --force (or force=True) to overwrite"``.
    """
    path = Path(path)
    if path.exists() and not force:
        raise CamberError(f"{path}: exists; use --force (or force=True) to overwrite")
    return path


def _sync_directory(folder: Path) -> None:
    """fsync a directory so a rename in it survives a crash (POSIX; a no-op where unsupported)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextmanager
def atomic_write(path: str | Path, mode: str = "w", force: bool = False) -> Iterator[IO]:
    """Open a temporary file next to ``path``; on success sync it and rename it over ``path``.

    Parameters
    ----------
    path : str or Path
        The file to write.
    mode : {'w', 'wb'}
        Text (UTF-8, LF line endings as written: ``newline=""``) or binary.
    force : bool
        Replace an existing file.

    Yields
    ------
    file object
        Write to it; the target appears (complete) when the ``with`` block ends without an
        exception, and is left untouched otherwise.

    Raises
    ------
    CamberError
        If ``path`` exists and ``force`` is false.
    """
    path = check_writable(path, force)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)   # mkstemp makes 0600; written files get the usual permissions
    try:
        if "b" in mode:
            fh = os.fdopen(fd, mode)
        else:
            fh = os.fdopen(fd, mode, encoding="utf-8", newline="")
        with fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        _sync_directory(path.parent)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def format_cell(value: object) -> str:
    """A CSV cell: floats with full precision (``repr``, reads back exactly), others ``str``."""
    if isinstance(value, float):          # also numpy.float64, whose repr is not a number in NumPy 2
        return repr(float(value))
    return str(value)


def write_csv(path: str | Path, header: Sequence[str], rows: Iterable[Sequence[object]], *,
              comments: Sequence[str] = (), force: bool = False) -> Path:
    """Write a CSV file the one way camber writes CSV: UTF-8, LF, atomic.

    Parameters
    ----------
    path : str or Path
        The file to write.
    header : sequence of str
        Column names (the first non-comment line).
    rows : iterable of sequences
        The data rows; floats are written with ``repr`` (shortest text that reads back to the
        same double), everything else with ``str``.  A NumPy 2-D float array is fine.
    comments : sequence of str
        Lines written first, each as ``# <text>`` (line breaks inside a comment become spaces).
    force : bool
        Replace an existing file.

    Returns
    -------
    Path
        The path written.

    Raises
    ------
    CamberError
        If ``path`` exists and ``force`` is false.
    """
    path = Path(path)
    with atomic_write(path, "w", force=force) as fh:
        fh.write(csv_text(header, rows, comments=comments))
    return path


def csv_text(header: Sequence[str], rows: Iterable[Sequence[object]], *, comments: Sequence[str] = ()) -> str:
    """The text :func:`write_csv` writes (for a file written later, e.g. a result's document)."""
    import io

    fh = io.StringIO()
    for text in comments:
        fh.write("# " + " ".join(str(text).split()) + "\n")
    w = csv.writer(fh, lineterminator="\n")
    w.writerow(list(header))
    tolist = getattr(rows, "tolist", None)
    for row in (tolist() if tolist is not None else rows):
        w.writerow([format_cell(v) for v in row])
    return fh.getvalue()


def jsonable(value):
    """``value`` with NumPy scalars and arrays turned into Python numbers and lists, tuples into lists
    and mapping keys into text, so :func:`json.dumps` takes it (NaN stays NaN)."""
    import numpy as np

    if isinstance(value, dict):
        return {str(k): jsonable(x) for k, x in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(x) for x in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return float(value)
    return value
