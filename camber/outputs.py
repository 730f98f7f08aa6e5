"""Output directories that appear whole or not at all.

Every command that writes several files (``simulate``, ``export``, ``kinematics``, ``tire plot``,
``demo``, the fit report) writes them into a temporary sibling directory ``DIR.tmp-XXXXXX`` and
moves them into ``DIR`` only when all of them are written.  An error or Ctrl-C on the way removes
the temporary directory, so ``DIR`` is left exactly as it was: no half-written output set, and
the next run does not need ``--force``.  With ``force`` the old entries of the same names are
replaced at the end; other files in ``DIR`` are never touched.

:func:`describe_os_error` turns an :class:`OSError` into the one-line message every command uses
(``cannot write DIR/FILE: Permission denied``), naming the file the user asked for rather than
a temporary file.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import tempfile
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable, Iterator

from camber.symbolic.errors import CamberError

__all__ = ["output_directory", "describe_os_error", "write_error", "check_outputs_free"]

_ATOMIC_TMP = re.compile(r"^\.(?P<name>.+)\.[^.]+\.tmp$")      # codegen.files.atomic_write's temporary names


def _target_name(filename: str | os.PathLike, tmp: Path | None = None, target: Path | None = None) -> str:
    """The path the user asked for behind ``filename``: the temporary directory replaced by the
    target, and an atomic writer's ``.NAME.XXXX.tmp`` replaced by ``NAME``."""
    p = Path(os.fsdecode(filename))
    if tmp is not None and target is not None:
        try:
            p = target / p.relative_to(tmp)
        except ValueError:
            pass
    m = _ATOMIC_TMP.match(p.name)
    if m:
        p = p.with_name(m.group("name"))
    return str(p)


def describe_os_error(exc: OSError, tmp: Path | None = None, target: Path | None = None) -> str:
    """One line for a failed write: ``cannot write PATH: REASON``.

    PATH is the file the user asked for (a temporary directory ``tmp`` is mapped back to ``target``,
    an atomic writer's ``.NAME.XXXX.tmp`` to ``NAME``); a failure outside ``tmp`` names ``target``.
    When a parent of the path is a regular file the reason says so.
    """
    if target is not None and tmp is None:
        name = str(target)
    elif exc.filename is not None:
        name = _target_name(exc.filename, tmp, target)
    else:
        name = str(target) if target is not None else "output"
    reason = exc.strerror or str(exc)
    if isinstance(exc, (FileExistsError, NotADirectoryError)):
        for parent in Path(name).parents:
            if parent.exists() or parent.is_symlink():
                if not parent.is_dir():
                    reason = f"{parent} is not a directory"
                break
    return f"cannot write {name}: {reason}"


def write_error(exc: OSError, target: str | Path) -> CamberError:
    """The CamberError for a failed write of the single file ``target``."""
    return CamberError(describe_os_error(exc, None, Path(target)))


def check_outputs_free(out: str | Path, names: Iterable[str], force: bool) -> None:
    """Refuse (CamberError naming the first clash) to overwrite any of ``names`` in ``out`` unless
    ``force``; also refuse when ``out`` exists and is not a directory."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise CamberError(f"{out}: exists and is not a directory")
    # fail before any slow work when the directory cannot be created at all
    ancestor = out.absolute()
    while not (ancestor.exists() or ancestor.is_symlink()) and ancestor != ancestor.parent:
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        shown = out.parent if ancestor == out.absolute().parent else ancestor
        for parent in out.parents:                 # name it as the user typed it where possible
            if parent.absolute() == ancestor:
                shown = parent
                break
        raise CamberError(f"cannot write {out}: {shown} is not a directory")
    writable = ancestor if ancestor != out.absolute() else ancestor.parent
    if not os.access(writable, os.W_OK | os.X_OK) and not (out.is_dir() and os.access(out, os.W_OK | os.X_OK)):
        raise CamberError(f"cannot write {out}: Permission denied")
    clash = [n for n in names if (out / n).exists() or (out / n).is_symlink()]
    if clash and not force:
        raise CamberError(f"{out / clash[0]}: exists; use --force to overwrite")


#: set when the command line's Ctrl-C handler ran (:func:`camber.cli.main`): whatever swallowed the
#: KeyboardInterrupt (a library converting it into another exception and a caller carrying on),
#: no output is committed after it and the command still ends as interrupted
INTERRUPTED = threading.Event()


@contextmanager
def _sigint_deferred():
    """Hold Ctrl-C while the finished outputs are moved into place (a few renames), then deliver it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received = []
    try:
        previous = signal.signal(signal.SIGINT, lambda *a: received.append(a))
    except (ValueError, OSError):  # pragma: no cover - no signal support
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
        if received:
            raise KeyboardInterrupt


def _remove(path: Path) -> None:
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    elif path.exists() or path.is_symlink():
        path.unlink()


@contextmanager
def output_directory(path: str | Path, names: Iterable[str] = (), force: bool = False) -> Iterator[Path]:
    """Write a set of outputs into ``path`` whole or not at all.

    Parameters
    ----------
    path : str or Path
        The output directory the user named (created if missing, with its parents).
    names : iterable of str
        Entries (files or sub-directories) the caller will write; checked against ``path`` before
        anything is done, so a clash fails fast.
    force : bool
        Replace existing entries of those names (only at the end, after everything is written).

    Yields
    ------
    Path
        A fresh temporary directory to write into (a sibling ``DIR.tmp-XXXXXX``; inside ``DIR``
        when its parent is not writable).  On normal exit its entries are moved into ``path``;
        on an exception, including KeyboardInterrupt, it is deleted and ``path`` is unchanged.
        An :class:`OSError` while writing becomes a :class:`CamberError` naming the target file.
    """
    target = Path(path)
    check_outputs_free(target, names, force)
    created: list[Path] = []                  # parents this call created (removed again on failure)
    for parent in reversed(target.absolute().parents):
        if not parent.exists():
            try:
                parent.mkdir()
            except OSError as exc:
                _cleanup_parents(created)
                raise CamberError(describe_os_error(exc, None, target)) from None
            created.append(parent)
    try:
        tmp = Path(tempfile.mkdtemp(dir=target.parent, prefix=f"{target.name}.tmp-"))
    except OSError as exc:
        if not target.is_dir():
            _cleanup_parents(created)
            raise CamberError(describe_os_error(exc, None, target)) from None
        try:
            tmp = Path(tempfile.mkdtemp(dir=target, prefix=".camber-tmp-"))
        except OSError as exc2:
            raise CamberError(describe_os_error(exc2, None, target)) from None
    os.chmod(tmp, 0o777 & ~_umask())   # mkdtemp makes 0700; the output gets the usual permissions
    try:
        try:
            yield tmp
        except OSError as exc:
            raise CamberError(describe_os_error(exc, tmp, target)) from None
        if INTERRUPTED.is_set():            # Ctrl-C came and was lost on the way: do not commit
            raise KeyboardInterrupt
        with _sigint_deferred():
            _commit(tmp, target, force)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        _cleanup_parents(created)
        raise


def _commit(tmp: Path, target: Path, force: bool) -> None:
    """Move the entries of ``tmp`` into ``target`` (a plain rename when ``target`` does not exist)."""
    if not target.exists():
        try:
            os.rename(tmp, target)
            return
        except OSError:
            if not target.is_dir():
                raise
    entries = [e for e in tmp.iterdir()]
    clash = [e.name for e in entries if (target / e.name).exists()]
    if clash and not force:     # appeared while we were working
        raise CamberError(f"{target / clash[0]}: exists; use --force to overwrite")
    trash = Path(tempfile.mkdtemp(dir=tmp, prefix=".old-")) if clash else None
    try:
        for e in entries:
            dest = target / e.name
            if dest.exists() or dest.is_symlink():
                if dest.is_dir() and not dest.is_symlink():
                    os.rename(dest, trash / e.name)       # move the old one aside, then the new one in
                else:
                    _remove(dest) if e.is_dir() else None
            os.replace(e, dest)
    except OSError as exc:
        raise CamberError(describe_os_error(exc, tmp, target)) from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _cleanup_parents(created: list[Path]) -> None:
    for parent in reversed(created):
        try:
            parent.rmdir()
        except OSError:
            break


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
