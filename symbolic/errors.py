"""camber's error type.

Every error camber raises on bad user input is a :class:`CamberError` whose message is one line
naming the file, line, key or parameter at fault.  It lives in the lowest layer so that
``camber.symbolic``, ``camber.codegen`` and ``camber.ocp`` can all raise it; ``camber.errors``
re-exports it.
"""

from __future__ import annotations


def canonical_name(value, valid):
    """``value`` spelled as the entry of ``valid`` it names, hyphens and underscores being the same
    (``'quarter-car'`` -> ``'quarter_car'``, ``'random_road'`` -> ``'random-road'``); unchanged when
    none matches (the caller reports it with :func:`one_of`) or when it is not a string."""
    if not isinstance(value, str) or value in valid:
        return value
    key = value.replace("_", "-")
    for v in valid:
        if v.replace("_", "-") == key:
            return v
    return value


class CamberError(ValueError):
    """Bad input to camber: the message names what was wrong and where."""


def one_of(kind: str, name: str, valid, context: str = "", sort: bool = True) -> CamberError:
    """Return a CamberError for an unknown *name* of some *kind*, listing the *valid* ones.

    ``one_of("parameter", "k_x", names, context="model 'quarter_car'")`` reads
    "model 'quarter_car': unknown parameter 'k_x'; valid: m_s, m_u, ...".
    """
    valid = sorted(valid) if sort else list(valid)
    prefix = f"{context}: " if context else ""
    return CamberError(f"{prefix}unknown {kind} '{name}'; valid: {', '.join(valid)}")


class CamberWarning(UserWarning):
    """A result camber computed but that the user should look at (e.g. a mechanism near lock-up)."""
