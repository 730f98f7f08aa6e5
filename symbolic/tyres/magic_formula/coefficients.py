"""Magic Formula coefficients: which .tir keys each version uses, and their defaults.

A coefficient missing from a .tir file takes its default: 1 for the scaling factors
(``L*``), 0 for everything else, with the few physical exceptions below (e.g. a nominal pressure,
a nominal speed).  The builders read coefficients through :class:`Coefficients`, which hands
out one SymPy symbol per key and records which keys an expression uses, so a model's parameter
set holds exactly the coefficients its equations contain.
"""

from __future__ import annotations

from typing import Mapping

import sympy as sp

from ...errors import CamberError

__all__ = ["Coefficients", "REQUIRED_KEYS", "SCALING", "VERSIONS"]

VERSIONS = ("mf52", "mf61", "mf62")

#: scaling factors of MF 6.1/6.2 (Pacejka 2012, Table 4.4) and the MF 5.2 camber ones
SCALING = ("LFZO", "LCX", "LMUX", "LEX", "LKX", "LHX", "LVX", "LCY", "LMUY", "LEY", "LKY", "LKYC", "LKZC",
           "LHY", "LVY", "LTR", "LRES", "LXAL", "LYKA", "LVYKA", "LS", "LMX", "LVMX", "LMY", "LMP",
           "LMUV", "LGAX", "LGAY", "LGAZ", "LSGKP", "LSGAL", "LGYR")

#: keys without which no force can be computed
REQUIRED_KEYS = ("FNOMIN", "UNLOADED_RADIUS", "LONGVL")

_PHYSICAL_DEFAULTS = {"VXLOW": 1.0, "Q_RE0": 1.0}


class Coefficients:
    """Symbols for .tir keys, with the values (SI) that go with them.

    Parameters
    ----------
    values : mapping
        ``{KEY: value}`` from a .tir file, already in SI.
    where : str
        Named in error messages (e.g. the file name).
    """

    def __init__(self, values: Mapping[str, float], where: str = "<tyre>"):
        self.values = {k.upper(): float(v) for k, v in values.items() if isinstance(v, (int, float))}
        self.where = where
        self.limits = False   # set by the builder: clip inputs and curvature factors (E <= 1)
        self.used: dict[str, float] = {}
        missing = [k for k in REQUIRED_KEYS if k not in self.values]
        if missing:
            raise CamberError(f"{where}: missing required key{'s' if len(missing) > 1 else ''} "
                              f"{', '.join(repr(k) for k in missing)}")
        for key in ("FNOMIN", "UNLOADED_RADIUS", "LONGVL"):
            if not self.values[key] > 0:
                raise CamberError(f"{where}: key '{key}' must be positive, got {self.values[key]}")

    def default(self, key: str) -> float:
        if key in self.values:
            return self.values[key]
        if key in _PHYSICAL_DEFAULTS:
            return _PHYSICAL_DEFAULTS[key]
        if key == "NOMPRES":
            return self.values.get("INFLPRES", 0.0)
        return 1.0 if key in SCALING else 0.0

    def __getitem__(self, key: str) -> sp.Symbol:
        """The symbol of coefficient ``key`` (recorded as used)."""
        self.used.setdefault(key, self.default(key))
        return sp.Symbol(key, real=True)

    def __call__(self, *keys: str) -> list[sp.Symbol]:
        return [self[k] for k in keys]

    def value(self, key: str) -> float:
        """The numeric value of a key (for decisions made when the model is built, not in formulas)."""
        return self.default(key)
