"""Fit stages of the Magic Formula, in the order MF-Tool uses (pure slip, combined slip, moments).

Each stage fits one measured channel with one model output over a subset of the data, using the
coefficients of one equation group; later stages start from (and keep) earlier results.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from camber.symbolic.errors import one_of

__all__ = ["Stage", "MF_STAGES", "MODES", "stages_for"]

PURE_TOL = np.radians(0.25)   # |alpha| below this counts as pure longitudinal slip [rad]
PURE_KAPPA = 0.0025           # |kappa| below this counts as pure lateral slip [-]


@dataclass(frozen=True)
class Stage:
    """One fit stage: channel measured, model output fitted, which points, which coefficients."""

    name: str
    channel: str
    output: str
    points: str          # 'pure_x' (alpha ~ 0), 'pure_y' (kappa ~ 0), 'with_alpha', 'with_kappa', 'all'
    coefficients: tuple

    def select(self, inputs: dict) -> np.ndarray:
        """The points the stage's equations are informed by.

        Pure stages take the pure sweeps.  The combined Fx weighting (Gxa) is informed by every
        point with a slip angle (any kappa, kappa = 0 included), the combined Fy weighting (Gyk,
        SVyk) and Mz by every point with longitudinal slip (any alpha, alpha = 0 included).
        """
        a = np.abs(inputs["alpha"])
        k = np.abs(inputs["kappa"])
        if self.points == "pure_x":
            return a < PURE_TOL
        if self.points == "pure_y":
            return k < PURE_KAPPA
        if self.points == "with_alpha":
            return a >= PURE_TOL
        if self.points == "with_kappa":
            return k >= PURE_KAPPA
        return np.ones_like(a, bool)


def _keys(prefix: str, numbers) -> tuple:
    return tuple(f"{prefix}{i}" for i in numbers)


MF_STAGES = {
    "fx0": Stage("fx0", "Fx", "Fx0", "pure_x",
                 ("PCX1",) + _keys("PDX", (1, 2, 3)) + _keys("PEX", (1, 2, 3, 4)) + _keys("PKX", (1, 2, 3))
                 + _keys("PHX", (1, 2)) + _keys("PVX", (1, 2)) + _keys("PPX", (1, 2, 3, 4))),
    "fy0": Stage("fy0", "Fy", "Fy0", "pure_y",
                 ("PCY1",) + _keys("PDY", (1, 2, 3)) + _keys("PEY", (1, 2, 3, 4, 5)) + _keys("PKY", range(1, 8))
                 + _keys("PHY", (1, 2, 3)) + _keys("PVY", (1, 2, 3, 4)) + _keys("PPY", range(1, 6))),
    # mz0 fits the full Mz at kappa = 0 (= Mz0 + s Fx, Fx from the shifts), SSZ held until stage mz
    "mz0": Stage("mz0", "Mz", "Mz", "pure_y",
                 _keys("QBZ", (1, 2, 3, 4, 5, 9, 10)) + ("QCZ1",) + _keys("QDZ", (1, 2, 3, 4, 6, 7, 8, 9, 10, 11))
                 + _keys("QEZ", (1, 2, 3, 4, 5)) + _keys("QHZ", (1, 2, 3, 4)) + _keys("PPZ", (1, 2))),
    "fx": Stage("fx", "Fx", "Fx", "with_alpha", _keys("RBX", (1, 2, 3)) + ("RCX1", "REX1", "REX2", "RHX1")),
    "fy": Stage("fy", "Fy", "Fy", "with_kappa",
                _keys("RBY", (1, 2, 3, 4)) + ("RCY1", "REY1", "REY2", "RHY1", "RHY2") + _keys("RVY", range(1, 7))),
    "mz": Stage("mz", "Mz", "Mz", "with_kappa", _keys("SSZ", (1, 2, 3, 4))),
    "mx": Stage("mx", "Mx", "Mx", "all", _keys("QSX", range(1, 15)) + ("PPMX1",)),
    "my": Stage("my", "My", "My", "all", _keys("QSY", range(1, 9))),
}

MODES = {
    "fx0": ("fx0",), "fy0": ("fy0",), "mz0": ("mz0",), "combined": ("fx", "fy", "mz"),
    "mx": ("mx",), "my": ("my",),
    "all": ("fx0", "fy0", "mz0", "fx", "fy", "mz", "mx", "my"),
}

#: default bounds of shape factors (others unbounded)
BOUNDS = {k: (0.05, 3.0) for k in ("PCX1", "PCY1", "QCZ1", "RCX1", "RCY1")}


def stages_for(mode: str | tuple) -> list[Stage]:
    """The stages of a mode name, or of a tuple of stage/mode names, in MF-Tool order."""
    names = [mode] if isinstance(mode, str) else list(mode)
    out = []
    for n in names:
        if n in MODES:
            out += [MF_STAGES[s] for s in MODES[n]]
        elif n in MF_STAGES:
            out.append(MF_STAGES[n])
        else:
            raise one_of("fit mode", n, list(MODES) + [s for s in MF_STAGES if s not in MODES])
    order = list(MF_STAGES)
    unique = {s.name: s for s in out}
    return sorted(unique.values(), key=lambda s: order.index(s.name))
