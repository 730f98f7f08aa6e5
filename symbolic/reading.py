"""Reading a user's text and TOML files with one-line errors that name the file."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from .errors import CamberError

__all__ = ["read_text", "read_toml", "toml_number", "toml_quantity"]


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


def toml_number(value: Any, where: str) -> float:
    """A finite number from a TOML value (not a boolean); one-line CamberError naming ``where``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CamberError(f"{where} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise CamberError(f"{where} must be finite")
    return value


def toml_quantity(value: Any, si_unit: str, where: str) -> float:
    """A bare SI number or ``{ value = ..., unit = "..." }``, converted to ``si_unit``."""
    from .units import dimension, to_si

    if isinstance(value, dict):
        if set(value) - {"value", "unit"} or "value" not in value:
            raise CamberError(f"{where} must be a number or {{ value = ..., unit = \"...\" }}")
        number = toml_number(value["value"], where)
        unit = value.get("unit", si_unit)
        if not isinstance(unit, str):
            raise CamberError(f"{where} unit must be a string")
        if dimension(unit, where=where) != dimension(si_unit):
            raise CamberError(f"{where}: unit '{unit}' is not a {dimension(si_unit)} unit")
        return to_si(number, unit, where=where)[0]
    return toml_number(value, where)
