"""Compile once: compiled models cached on disk, keyed by a hash of their expressions.

The cache directory is ``$CAMBER_CACHE_DIR`` if set, else ``~/.cache/camber``.  Entries are
written to a temporary directory and renamed into place, so a crash never leaves a half-written
entry; a corrupt entry is ignored and rebuilt.

* :func:`compiled_for` caches by the symbolic model's :meth:`~Model.fingerprint` (translation and
  Function building are skipped on a hit);
* :func:`cached` caches by any key the caller computes *before* deriving (the front door uses a
  hash of the model description and camber's source, so derivation is skipped too).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable

import casadi as ca

from camber.symbolic.model import Model

from .compiled import CompiledModel, compile_model

__all__ = ["cache_dir", "cached", "compiled_for", "clear_cache"]

_FORMAT = "1"


def cache_dir() -> Path:
    """The cache directory (created on first use)."""
    return Path(os.environ.get("CAMBER_CACHE_DIR") or Path.home() / ".cache" / "camber")


def _entry(kind: str, key: str) -> Path:
    digest = hashlib.sha256(f"{_FORMAT}|{ca.__version__}|{kind}|{key}".encode()).hexdigest()[:32]
    return cache_dir() / kind / digest


def cached(kind: str, key: str, build: Callable[[], CompiledModel]) -> tuple[CompiledModel, bool]:
    """Return ``(compiled model, hit)`` for ``key``, building and storing it on a miss."""
    entry = _entry(kind, key)
    if (entry / "meta.json").exists():
        try:
            return CompiledModel.load(entry), True
        except Exception:  # corrupt or from an incompatible version: rebuild
            shutil.rmtree(entry, ignore_errors=True)
    cm = build()
    entry.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=entry.parent, prefix=".tmp-"))
    try:
        cm.save(tmp)
        os.replace(tmp, entry)
    except OSError:  # another process won the race, or the entry appeared meanwhile
        shutil.rmtree(tmp, ignore_errors=True)
    return cm, False


def compiled_for(model: Model) -> CompiledModel:
    """Compile ``model``, or load it from the cache if these expressions were compiled before."""
    return cached("expr", model.fingerprint(), lambda: compile_model(model))[0]


def clear_cache() -> None:
    """Delete every cached entry."""
    shutil.rmtree(cache_dir(), ignore_errors=True)
