"""camber's error type.

Every error camber raises on bad user input is a :class:`CamberError` whose message is one line
naming the file, line, key or parameter at fault.  It lives in the lowest layer so that
``camber.symbolic``, ``camber.codegen`` and ``camber.ocp`` can all raise it; ``camber.errors``
re-exports it.
"""

from __future__ import annotations


class CamberError(ValueError):
    """Bad input to camber: the message names what was wrong and where."""


def one_of(kind: str, name: str, valid) -> CamberError:
    """Return a CamberError for an unknown *name* of some *kind*, listing the *valid* ones."""
    valid = sorted(valid)
    return CamberError(f"unknown {kind} '{name}'; valid: {', '.join(valid)}")
