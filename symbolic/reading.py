"""Reading a user's text and TOML files with one-line errors that name the file."""

from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import CamberError

__all__ = ["read_text", "read_toml"]


def read_text(path, what: str = "file", encoding: str = "utf-8") -> str:
    """The text of ``path``; a one-line CamberError naming it when it is missing or unreadable.

    Parameters
    ----------
    what : str
        What the file is, for the message (``'no such geometry file'``).
    encoding : str
        ``'utf-8-sig'`` also accepts a byte-order mark (spreadsheet exports).
    """
    path = Path(path)
    try:
        return path.read_text(encoding=encoding)
    except FileNotFoundError:
        raise CamberError(f"{path}: no such {what}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise CamberError(f"{path}: cannot read: {exc}") from None


def read_toml(path, what: str = "file") -> dict:
    """The parsed TOML of ``path`` (one-line errors naming the file, and the parser's line and column)."""
    path = Path(path)
    try:
        return tomllib.loads(read_text(path, what))
    except tomllib.TOMLDecodeError as exc:
        raise CamberError(f"{path}: invalid TOML: {exc}") from None
