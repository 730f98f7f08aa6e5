"""Tyre test data as the fitter sees it: SI arrays of the standard inputs and measured outputs.

Readers (``camber.io.tyre_data``, ``camber.io.tydex``, ``camber.io.ttc``) build a :class:`TyreData`
from CSV, TYDEX and FSAE TTC files or a pandas DataFrame; the fitter only needs these arrays.  Conventions as everywhere in camber: SI, TNO ISO-W axes and signs
(``camber.symbolic.tyres.base``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from camber.symbolic.errors import CamberError

__all__ = ["TyreData", "INPUTS", "CHANNELS"]

#: standard inputs (SI): vertical load [N], slip [-], slip angle [rad], inclination [rad],
#: speed [m/s], pressure [Pa], turn slip [1/m]
INPUTS = ("Fz", "kappa", "alpha", "gamma", "vx", "p", "phit")
#: measured channels (SI, ISO-W): forces [N], moments [N m]
CHANNELS = ("Fx", "Fy", "Mx", "My", "Mz")


@dataclass
class TyreData:
    """Measured tyre data.

    Parameters
    ----------
    inputs : dict of numpy.ndarray
        At least ``Fz``, ``kappa``, ``alpha``; missing ``gamma``, ``phit`` are zero, missing
        ``vx`` and ``p`` are filled by the fitter from the tyre's LONGVL and NOMPRES.
    outputs : dict of numpy.ndarray
        Measured channels among :data:`CHANNELS`.
    lines : numpy.ndarray, optional
        Source line number of each point (for messages).
    source : str
        Where the data came from.
    """

    inputs: dict
    outputs: dict
    lines: np.ndarray | None = None
    source: str = ""
    notes: list = field(default_factory=list)

    def __post_init__(self):
        self.inputs = {k: np.asarray(v, float).ravel() for k, v in self.inputs.items()}
        self.outputs = {k: np.asarray(v, float).ravel() for k, v in self.outputs.items()}
        for k in ("Fz", "kappa", "alpha"):
            if k not in self.inputs:
                raise CamberError(f"{self.source or 'tyre data'}: missing input column '{k}'")
        n = len(self.inputs["Fz"])
        for k, v in {**self.inputs, **self.outputs}.items():
            if v.size != n:
                raise CamberError(f"{self.source or 'tyre data'}: column '{k}' has {v.size} values, Fz has {n}")
        unknown = [k for k in self.inputs if k not in INPUTS] + [k for k in self.outputs if k not in CHANNELS]
        if unknown:
            raise CamberError(f"{self.source or 'tyre data'}: unknown column(s) {', '.join(unknown)}; "
                              f"inputs: {', '.join(INPUTS)}; channels: {', '.join(CHANNELS)}")
        if self.lines is None:
            self.lines = np.arange(2, n + 2)

    def __len__(self) -> int:
        return len(self.inputs["Fz"])

    def column(self, name: str, default: float = 0.0) -> np.ndarray:
        """An input column, or ``default`` everywhere if the data has none."""
        v = self.inputs.get(name)
        return np.full(len(self), float(default)) if v is None else v

    def select(self, mask: np.ndarray) -> "TyreData":
        """The points where ``mask`` is true."""
        mask = np.asarray(mask, bool)
        return TyreData({k: v[mask] for k, v in self.inputs.items()}, {k: v[mask] for k, v in self.outputs.items()},
                        self.lines[mask], self.source, list(self.notes))

    def to_frame(self) -> "pandas.DataFrame":  # noqa: F821 (pandas is imported lazily)
        """The data as a pandas DataFrame with camber's CSV column names (bare names, SI, ISO-W).

        Columns: the inputs present in :data:`INPUTS` order, then the channels in :data:`CHANNELS`
        order; the index is the source line of each point (named ``line``); ``attrs`` holds
        ``source`` and ``notes``.  ``camber.io.tyre_data.read_tyre_data(frame)`` (and
        ``camber.fit(frame, ...)``) read it back to the same values.

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        CamberError
            If pandas is not installed.
        """
        try:
            import pandas as pd
        except ImportError:
            raise CamberError("TyreData.to_frame needs pandas: pip install 'camber[pandas]'") from None
        cols = {k: self.inputs[k] for k in INPUTS if k in self.inputs}
        cols.update({c: self.outputs[c] for c in CHANNELS if c in self.outputs})
        frame = pd.DataFrame(cols, index=pd.Index(np.asarray(self.lines), name="line"))
        frame.attrs["source"] = self.source
        frame.attrs["notes"] = list(self.notes)
        return frame

    def input_matrix(self, vx: float, p: float) -> np.ndarray:
        """7 x N matrix of the standard inputs, filling vx and p where the data has none."""
        defaults = {"gamma": 0.0, "vx": vx, "p": p, "phit": 0.0}
        return np.vstack([self.column(k, defaults.get(k, 0.0)) for k in INPUTS])
