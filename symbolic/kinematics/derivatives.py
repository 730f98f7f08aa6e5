"""Suspension-derivative tables (Maalej 1988, §3.3 and Tables 6.1, 6.2, 6.4).

A *suspension derivative* is the quasi-static rate of change of a wheel coordinate with respect
to a body mode.  :class:`SuspensionDerivatives` holds them for the wheels of a vehicle:

========== ======================================================================= ======
quantity   meaning                                                                  unit
========== ======================================================================= ======
``x``      fore-aft position of the contact point, ground frame (Maalej x_i)          m
``y``      lateral position of the contact point ("scrub"), ground frame (y_i)        m
``z``      wheel-centre height relative to the body: the suspension travel            m
``camber`` the wheel's rotation about the vehicle x axis (Maalej phi_i), ground frame rad
``steer``  the wheel's rotation about the vertical axis (Maalej delta_i), ground frame rad
``spring`` spring length (Maalej l_i)                                                  m
``damper`` damper length                                                               m
========== ======================================================================= ======

``camber`` and ``steer`` here are *rotations* in the axis sense, the same on both sides (so
d camber/d roll is about +1 on every wheel), as in Maalej's tables; the design-report camber (top
outward positive) of the travel analyses is side-signed instead.  Measured data with side-signed
angles must be converted before :func:`camber.kinematics.fit_derivatives` (right wheels: camber
rotation = +camber, left wheels: -camber; steer rotation = -toe on the left, +toe on the right).

x, y, camber and steer are **ground-frame** quantities: they include the rigid motion of the
wheel with the body (d steer/d yaw = 1, d x/d yaw = -y'), which is what Maalej's contact-point
velocities (Eqs. 4.46-4.47) need.  For the slip angle (Eq. 4.50) use the steer and camber
relative to the body, :meth:`SuspensionDerivatives.relative_to_body`, and never multiply the
yaw column by an accumulated yaw angle.  At an operating point away from design the modes are
increments of the body pose (bounce, and roll/pitch/yaw Euler angles about axes through the CG
parallel to the ground axes); at the design attitude these are the body rates' directions.  In SAE
axes (:meth:`to_sae`) ``z`` points down, so d z/d bounce stays about -1 (both flip).

Modes (ISO 8855, about the sprung-mass CG): ``bounce`` (m, up), ``roll``, ``pitch``, ``yaw``
(rad, right-hand about x forward, y left, z up).  Values are SI in ISO axes; :meth:`to_sae`
and :meth:`from_sae` convert to and from the SAE J670 axes (x forward, y right, z down) and
inches that Maalej's tables use.  Wheels are FL, FR, RL, RR.

For the vehicle models, :meth:`SuspensionDerivatives.symbols` gives one SymPy symbol per entry
(``dy_droll_FL``) and :meth:`parameter_set` their values, so a model can use the derivatives as
parameters (Maalej computes them once, in ACSL's INITIAL section).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import sympy

from camber.symbolic.errors import CamberError, one_of
from camber.symbolic.kinematics.geometry import WHEELS
from camber.symbolic.parameters import Parameter, ParameterSet, html_table, optional_module
from camber.symbolic.units import conversion_factor, dimension

__all__ = ["SuspensionDerivatives", "QUANTITIES", "MODES", "QUANTITY_UNITS", "MODE_UNITS"]

QUANTITIES = ("x", "y", "z", "camber", "steer", "spring", "damper")
MODES = ("bounce", "roll", "pitch", "yaw")
QUANTITY_UNITS = {"x": "m", "y": "m", "z": "m", "camber": "rad", "steer": "rad", "spring": "m", "damper": "m"}
MODE_UNITS = {"bounce": "m", "roll": "rad", "pitch": "rad", "yaw": "rad"}
#: Sign of each quantity and mode in SAE J670 axes relative to ISO 8855 (y and z flip).
_SAE_Q = {"x": 1, "y": -1, "z": -1, "camber": 1, "steer": -1, "spring": 1, "damper": 1}
_SAE_M = {"bounce": -1, "roll": 1, "pitch": -1, "yaw": -1}
_DESCRIPTION = {
    "x": "fore-aft contact-point position", "y": "lateral contact-point position (scrub)",
    "z": "wheel travel relative to the body", "camber": "camber rotation about x",
    "steer": "steer rotation about z", "spring": "spring length", "damper": "damper length"}


def derivative_unit(quantity: str, mode: str) -> str:
    """SI unit of d quantity / d mode, e.g. ``"m/rad"``; ``""`` for m/m and rad/rad."""
    q, m = QUANTITY_UNITS[quantity], MODE_UNITS[mode]
    return "" if q == m else f"{q}/{m}"


@dataclass
class SuspensionDerivatives:
    """A table of suspension derivatives, SI and ISO 8855 axes.

    Attributes
    ----------
    values : dict
        ``values[wheel][(quantity, mode)]`` in SI (see :func:`derivative_unit`); a missing entry
        is absent (a measured table may cover only some).
    source : str
        Where the numbers come from (a geometry file and operating point, or a measurement).
    operating_point : dict
        Body pose the table was computed at (``bounce`` m, ``roll``/``pitch`` rad), if computed.
    track, wheelbase : dict / float or None
        Design track per axle and wheelbase (m), if known.
    contact : dict of str to (float, float, float)
        Contact point of each wheel relative to the CG (m, ground frame), if computed.
    relative : bool
        True for a table from :meth:`relative_to_body` (the body's own motion removed).
    design : dict
        Derivatives of the kinematic design quantities, computed tables only:
        ``design[wheel][(quantity, mode)]`` for the corner outputs (``caster``, ``kpi``,
        ``scrub_radius``, ``trail``, ``ic_y``, ``ic_z``, ``svic_x``, ``svic_z``, anti-pitch
        fractions, ``camber``, ``toe`` as in the design report: side-signed, relative to the body)
        and ``design[axle][(quantity, mode)]`` (``"front"``/``"rear"``) for ``roll_centre_height``
        and ``roll_centre_y``; SI per unit of the mode.  :meth:`design_derivative` reads them.
    design_values : dict
        The same quantities' values at the operating point, ``design_values[wheel or axle][quantity]``.
    """

    values: dict[str, dict[tuple[str, str], float]]
    source: str = ""
    operating_point: dict[str, float] = field(default_factory=dict)
    track: dict[str, float] = field(default_factory=dict)
    wheelbase: float | None = None
    contact: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    relative: bool = False
    design: dict[str, dict[tuple[str, str], float]] = field(default_factory=dict)
    design_values: dict[str, dict[str, float]] = field(default_factory=dict)

    def design_derivative(self, quantity: str, mode: str, where: str) -> float:
        """d(design quantity)/d(mode) of a wheel (``"FL"``) or an axle (``"front"``, roll centre), SI.

        Raises
        ------
        CamberError
            Naming the valid wheels/axles or quantities when the table has no such entry.
        """
        if where not in self.design:
            raise one_of("wheel or axle", where, self.design, context=f"{self.source} (design derivatives)",
                         sort=False)
        if mode not in MODES:
            raise one_of("mode", mode, MODES, context=self.source, sort=False)
        entries = self.design[where]
        if (quantity, mode) not in entries:
            raise one_of("design quantity", quantity, sorted({q for q, _ in entries}), context=f"{self.source} {where}")
        return entries[(quantity, mode)]

    def __post_init__(self) -> None:
        for wheel, entries in self.values.items():
            if wheel not in WHEELS:
                raise one_of("wheel", wheel, WHEELS, context=self.source or "suspension derivatives", sort=False)
            for (q, m), v in entries.items():
                if q not in QUANTITIES:
                    raise one_of("quantity", q, QUANTITIES, context=self.source, sort=False)
                if m not in MODES:
                    raise one_of("mode", m, MODES, context=self.source, sort=False)
                if not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise CamberError(f"{self.source}: d{q}/d{m} {wheel} must be a finite number, got {v!r}")

    @property
    def wheels(self) -> list[str]:
        """Wheels present, in FL, FR, RL, RR order."""
        return [w for w in WHEELS if w in self.values]

    @property
    def quantities(self) -> list[str]:
        """Quantities present on any wheel, in :data:`QUANTITIES` order."""
        present = {q for e in self.values.values() for q, _ in e}
        return [q for q in QUANTITIES if q in present]

    def get(self, quantity: str, mode: str, wheel: str) -> float:
        """One derivative (SI), or ``nan`` where the table has no value."""
        if wheel not in self.values:
            raise one_of("wheel", wheel, self.wheels, context=self.source, sort=False)
        return self.values[wheel].get((quantity, mode), math.nan)

    def rows(self) -> list[tuple[str, str, dict[str, float]]]:
        """``(name, SI unit, {wheel: value})`` per derivative, quantities then modes in order."""
        out = []
        for q in self.quantities:
            for m in MODES:
                vals = {w: self.get(q, m, w) for w in self.wheels}
                if any(not math.isnan(v) for v in vals.values()):
                    out.append((f"d{q}/d{m}", derivative_unit(q, m), vals))
        return out

    def to_frame(self):
        """The table as a pandas DataFrame: one row per derivative (:meth:`rows`), the columns
        ``unit`` then the wheels (FL, FR, RL, RR order), SI and ISO 8855 axes.

        The index is named ``derivative`` (``"dcamber/droll"``), ``nan`` marks a missing value, and
        ``df.attrs`` holds ``units`` (``{derivative: SI unit}``), ``source``, ``axes`` (``"ISO"``) and
        ``relative`` (see :meth:`relative_to_body`).  Needs pandas (``pip install 'camber[pandas]'``).

        Returns
        -------
        pandas.DataFrame
        """
        pd = optional_module("pandas", "SuspensionDerivatives.to_frame")
        rows = self.rows()
        df = pd.DataFrame({"unit": [u for _, u, _ in rows],
                           **{w: [vals[w] for _, _, vals in rows] for w in self.wheels}},
                          index=pd.Index([n for n, _, _ in rows], name="derivative"))
        df.attrs.update(units={n: u for n, u, _ in rows}, source=self.source, axes="ISO", relative=self.relative)
        return df

    def _repr_html_(self) -> str:
        """Jupyter's view: one row per derivative (name, SI unit, a value per wheel), ISO 8855 axes."""
        rows = ([n, u or "-", *(vals[w] for w in self.wheels)] for n, u, vals in self.rows())
        what = "relative to the body" if self.relative else "ground frame"
        return html_table(["derivative", "unit", *self.wheels], rows,
                          caption=f"suspension derivatives ({what}, SI, ISO 8855): {self.source}")

    def relative_to_body(self) -> SuspensionDerivatives:
        """The suspension's own part: the body's rigid motion at each contact point removed.

        The table's x, y, camber and steer are ground-frame quantities: they include the motion
        the wheel would have if it were bolted to the body (d steer/d yaw = 1, d x/d yaw = -y', d
        camber/d roll ~ 1, ...), which is what the contact-point velocities of Maalej's Eqs.
        4.46-4.47 need.  A slip angle (Eq. 4.50) needs the steer and camber *relative to the
        body* instead: this table subtracts, for each mode, the motion of the body point at the
        contact point (bounce (0, 0, 1); roll e_x x r; pitch e_y x r; yaw e_z x r, r the contact
        point relative to the CG) from x and y, the body's roll from camber and its yaw from
        steer.  z, spring and damper are relative to the body already.  Needs :attr:`contact`.
        """
        if self.relative:
            return self
        missing = [w for w in self.wheels if w not in self.contact]
        if missing:
            raise CamberError(f"{self.source}: relative_to_body needs the contact points of {', '.join(missing)} "
                              f"(a computed table has them; a measured one does not)")
        values = {}
        for w in self.wheels:
            rx, ry, rz = self.contact[w]
            rigid = {"bounce": (0.0, 0.0), "roll": (0.0, -rz), "pitch": (rz, 0.0), "yaw": (-ry, rx)}
            out = {}
            for (q, m), v in self.values[w].items():
                if q == "x":
                    v -= rigid[m][0]
                elif q == "y":
                    v -= rigid[m][1]
                elif q == "camber" and m == "roll" or q == "steer" and m == "yaw":
                    v -= 1.0
                out[(q, m)] = v
            values[w] = out
        return SuspensionDerivatives(values, source=f"{self.source}, relative to the body",
                                     operating_point=dict(self.operating_point), track=dict(self.track),
                                     wheelbase=self.wheelbase, contact=dict(self.contact), relative=True,
                                     design=self.design, design_values=self.design_values)

    def merged(self, other: SuspensionDerivatives) -> SuspensionDerivatives:
        """This table with ``other``'s entries added (e.g. a bounce test and a roll test); ``other`` wins on overlap."""
        if self.relative != other.relative:
            raise CamberError(f"cannot merge a body-relative table with a ground-frame one ({self.source}; {other.source})")
        values = {w: dict(e) for w, e in self.values.items()}
        for w, e in other.values.items():
            values.setdefault(w, {}).update(e)
        source = " + ".join(s for s in (self.source, other.source) if s)
        return SuspensionDerivatives(values, source=source, operating_point={**self.operating_point, **other.operating_point},
                                     track=self.track or other.track, wheelbase=self.wheelbase or other.wheelbase,
                                     contact={**other.contact, **self.contact}, relative=self.relative)

    # ------------------------------------------------------------------- SAE / Maalej form
    def to_sae(self, length_unit: str = "in") -> dict[str, dict[tuple[str, str], float]]:
        """The values in SAE J670 axes (y right, z down) with lengths in ``length_unit``.

        This is the form of Maalej's Tables 6.1, 6.2 and 6.4 (inches, radians).
        """
        scale = 1.0 / conversion_factor(length_unit)
        out = {}
        for wheel, entries in self.values.items():
            out[wheel] = {}
            for (q, m), v in entries.items():
                f = (scale if QUANTITY_UNITS[q] == "m" else 1.0) / (scale if MODE_UNITS[m] == "m" else 1.0)
                out[wheel][(q, m)] = _SAE_Q[q] * _SAE_M[m] * v * f
        return out

    @classmethod
    def from_sae(cls, values: Mapping[str, Mapping[tuple[str, str], float]], length_unit: str = "in",
                 source: str = "", **kwargs) -> SuspensionDerivatives:
        """Build a table from SAE-axis values with lengths in ``length_unit`` (the inverse of :meth:`to_sae`)."""
        scale = conversion_factor(length_unit)
        out = {}
        for wheel, entries in values.items():
            out[wheel] = {}
            for (q, m), v in entries.items():
                if q not in QUANTITIES or m not in MODES:
                    raise CamberError(f"{source}: unknown derivative d{q}/d{m}")
                f = (scale if QUANTITY_UNITS[q] == "m" else 1.0) / (scale if MODE_UNITS[m] == "m" else 1.0)
                out[wheel][(q, m)] = _SAE_Q[q] * _SAE_M[m] * float(v) * f
        return cls(out, source=source, **kwargs)

    @classmethod
    def from_rows(cls, rows, source: str = "", axes: str = "ISO", **kwargs) -> SuspensionDerivatives:
        """Build a table from ``(name, unit, {wheel: value})`` rows such as a CSV file holds.

        Parameters
        ----------
        rows : iterable of (str, str, dict)
            ``name`` is ``"d<quantity>/d<mode>"`` (e.g. ``"dy/droll"``); ``unit`` any unit of
            the right dimension (``"in/rad"``, ``"deg/mm"``, ``""``); values by wheel label,
            ``nan`` for none.
        axes : {"ISO", "SAE"}
            The axes the values are in (SAE: y right, z down; converted to ISO).
        """
        if axes not in ("ISO", "SAE"):
            raise CamberError(f"{source}: axes must be ISO or SAE, got {axes!r}")
        out: dict[str, dict] = {}
        for name, unit, vals in rows:
            q, m = _parse_name(name, source)
            si = derivative_unit(q, m)
            where = f"{source}: {name}"
            try:
                ok = dimension(unit or "1", where=where) == dimension(si or "1")
            except CamberError:
                raise
            if not ok:
                raise CamberError(f"{where}: unit '{unit}' does not fit d{q}/d{m} (expected {si or 'dimensionless'})")
            factor = conversion_factor(unit or "1", where=where)
            sign = _SAE_Q[q] * _SAE_M[m] if axes == "SAE" else 1
            for wheel, v in vals.items():
                if not math.isnan(v):
                    out.setdefault(wheel, {})[(q, m)] = sign * v * factor
        return cls(out, source=source, **kwargs)

    # ------------------------------------------------------------------------- symbolic
    @staticmethod
    def symbol(quantity: str, mode: str, wheel: str) -> sympy.Symbol:
        """The SymPy symbol of one derivative: ``dy_droll_FL``."""
        return sympy.Symbol(f"d{quantity}_d{mode}_{wheel}", real=True)

    def symbols(self, wheel: str) -> sympy.Matrix:
        """The derivatives of one wheel as a matrix of symbols, rows :attr:`quantities`, columns :data:`MODES`.

        With ``J = table.symbols("FL")`` the linearised corner kinematics are ``J * [dz, dphi,
        dtheta, dpsi]^T`` (Maalej Eqs. 4.46-4.49 use these rows times the body velocities).
        """
        return sympy.Matrix([[self.symbol(q, m, wheel) for m in MODES] for q in self.quantities])

    def parameter_set(self, name: str = "suspension_derivatives") -> ParameterSet:
        """The table's values as a :class:`ParameterSet` for the symbols of :meth:`symbols`."""
        params = []
        for wheel in self.wheels:
            for (q, m), v in self.values[wheel].items():
                params.append(Parameter(self.symbol(q, m, wheel).name, v, derivative_unit(q, m),
                                        description=f"d({_DESCRIPTION[q]})/d{m}, {wheel}", source=self.source))
        return ParameterSet(name, params, source=self.source)


def _parse_name(name: str, source: str) -> tuple[str, str]:
    text = name.strip().replace(" ", "")
    if text.startswith("d") and "/d" in text:
        q, m = text[1:].split("/d", 1)
        if q in QUANTITIES and m in MODES:
            return q, m
    raise CamberError(f"{source}: derivative '{name}' must read d<quantity>/d<mode> with quantity one of "
                      f"{', '.join(QUANTITIES)} and mode one of {', '.join(MODES)}")
