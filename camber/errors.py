"""Re-export of camber's error and warning types (defined in :mod:`camber.symbolic.errors`)."""

from camber.symbolic.errors import CamberError, CamberWarning, one_of

__all__ = ["CamberError", "CamberWarning", "one_of"]
