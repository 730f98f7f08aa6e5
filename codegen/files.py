"""Atomic file writes: nothing the user owns is half-written or silently replaced."""

from __future__ import annotations

import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

from camber.symbolic.errors import CamberError

__all__ = ["atomic_write", "check_writable"]


def check_writable(path: str | Path, force: bool = False) -> Path:
    """Refuse to replace an existing file unless ``force``; return the path."""
    path = Path(path)
    if path.exists() and not force:
        raise CamberError(f"{path}: exists; use --force (or force=True) to overwrite")
    return path


@contextmanager
def atomic_write(path: str | Path, mode: str = "w", force: bool = False):
    """Open a temporary file next to ``path``; on success rename it over ``path``.

    Raises CamberError if ``path`` exists and ``force`` is false.
    """
    path = check_writable(path, force)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)   # mkstemp makes 0600; written files get the usual permissions
    try:
        with os.fdopen(fd, mode) as fh:
            yield fh
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
