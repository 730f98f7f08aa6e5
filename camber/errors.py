"""Re-export of camber's error type (defined in :mod:`camber.symbolic.errors`)."""

from camber.symbolic.errors import CamberError, one_of

__all__ = ["CamberError", "one_of"]
