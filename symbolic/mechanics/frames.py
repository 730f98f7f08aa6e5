"""Reference frames: orientation and angular velocity.

A :class:`Frame` stores its direction-cosine matrix to its parent, ``C`` (a vector with
coordinates ``v_F`` in this frame has coordinates ``C @ v_F`` in the parent) and its angular
velocity relative to the parent, expressed in its own coordinates.  Both are SymPy expressions
in coordinates and their rates (see :mod:`camber.symbolic.mechanics.kinematics`).

Rotation sequences are body-fixed (intrinsic): ``'zyx'`` with angles ``(psi, theta, phi)`` is yaw
about z, then pitch about the new y, then roll about the new x, the ISO 8855 / SAE vehicle
sequence.  Angles in radians, right-handed about each axis.
"""

from __future__ import annotations

from typing import Sequence

import sympy as sp

from .kinematics import dot

__all__ = ["Frame", "rotation_matrix"]

_AXES = {"x": 0, "y": 1, "z": 2}


def rotation_matrix(axis: str, angle) -> sp.Matrix:
    """Direction cosines of a frame rotated by ``angle`` [rad] about ``axis`` of its parent.

    ``rotation_matrix('z', psi) @ v_child`` gives the parent coordinates.
    """
    c, s = sp.cos(angle), sp.sin(angle)
    if axis == "x":
        return sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == "y":
        return sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    if axis == "z":
        return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    raise ValueError(f"unknown rotation axis '{axis}'; valid: x, y, z")


class Frame:
    """A reference frame.

    Parameters
    ----------
    name : str
        Frame name, used in error messages and printing.
    parent : Frame, optional
        The frame this one is oriented in; ``None`` for the inertial (ground) frame.
    dcm : sympy.Matrix, optional
        3x3 direction cosines to the parent (``v_parent = dcm @ v_self``).
    omega : sympy.Matrix, optional
        Angular velocity relative to the parent [rad/s], in this frame's coordinates.

    Attributes
    ----------
    angles : tuple of sympy.Symbol
        The orientation coordinates this frame introduced (empty for fixed frames).
    kinematic_equations : dict
        ``{dot(angle): expression}`` for frames whose angular velocity was given as
        quasi-velocities (see :meth:`floating`); empty otherwise.
    """

    def __init__(self, name: str, parent: "Frame | None" = None, dcm=None, omega=None):
        self.name = name
        self.parent = parent
        self.dcm = sp.eye(3) if dcm is None else sp.Matrix(dcm)
        self.omega_relative = sp.zeros(3, 1) if omega is None else sp.Matrix(omega)
        self.angles: tuple = ()
        self.kinematic_equations: dict = {}

    def __repr__(self) -> str:
        return f"Frame({self.name!r})"

    # --- construction -------------------------------------------------------------------------
    def orient_body_fixed(self, name: str, angles: Sequence[sp.Symbol], sequence: str = "zyx") -> "Frame":
        """A child frame rotated by successive body-fixed rotations.

        Parameters
        ----------
        name : str
        angles : sequence of sympy.Symbol
            One angle [rad] per axis of ``sequence``; these become generalised coordinates whose
            rates are ``dot(angle)``.
        sequence : str
            Axes of the successive rotations, e.g. ``'zyx'`` (yaw, pitch, roll) or ``'y'``.

        Returns
        -------
        Frame
        """
        if len(sequence) != len(angles) or any(a not in _AXES for a in sequence):
            raise ValueError(f"frame '{name}': sequence '{sequence}' needs one angle per axis x/y/z")
        dcm = sp.eye(3)
        for axis, angle in zip(sequence, angles):
            dcm = dcm * rotation_matrix(axis, angle)
        # omega in the final frame: each rate about its own intermediate axis, carried forward.
        omega = sp.zeros(3, 1)
        for axis, angle in zip(sequence, angles):
            omega = rotation_matrix(axis, angle).T * omega
            e = sp.zeros(3, 1)
            e[_AXES[axis]] = dot(angle)
            omega = omega + e
        child = Frame(name, self, dcm, omega)
        child.angles = tuple(angles)
        return child

    def floating(self, name: str, angles: Sequence[sp.Symbol], rates: Sequence[sp.Symbol],
                 sequence: str = "zyx") -> "Frame":
        """A child frame whose angular velocity is given by body-axis quasi-velocities.

        The frame's angular velocity relative to ``self`` is ``(p, q, r) = rates`` in its own axes;
        the orientation is tracked by ``angles`` (yaw, pitch, roll for ``'zyx'``) through the
        kinematic equations ``angles' = E(angles)^-1 (p, q, r)``, stored in
        :attr:`kinematic_equations`.  This is the body-centred description of Maalej (1988),
        Ch. IV.

        Parameters
        ----------
        name : str
        angles : sequence of 3 sympy.Symbol
            Orientation angles [rad], body-fixed sequence ``sequence``.
        rates : sequence of 3 sympy.Symbol
            Body-axis angular velocity components (p, q, r) [rad/s].
        sequence : str
            Only ``'zyx'`` is supported for floating frames.
        """
        if sequence != "zyx" or len(angles) != 3 or len(rates) != 3:
            raise ValueError(f"frame '{name}': floating frames take three 'zyx' angles and three rates")
        child = self.orient_body_fixed(name, angles, sequence)
        psi, theta, phi = angles
        p, q, r = rates
        # E^-1 for yaw-pitch-roll: closed form (singular at theta = +-pi/2).
        child.kinematic_equations = {
            dot(phi): p + (q * sp.sin(phi) + r * sp.cos(phi)) * sp.tan(theta),
            dot(theta): q * sp.cos(phi) - r * sp.sin(phi),
            dot(psi): (q * sp.sin(phi) + r * sp.cos(phi)) / sp.cos(theta),
        }
        child.omega_relative = sp.Matrix(rates)
        return child

    # --- queries --------------------------------------------------------------------------------
    def ancestors(self) -> list["Frame"]:
        """This frame and its parents up to the root, nearest first."""
        chain, f = [], self
        while f is not None:
            chain.append(f)
            f = f.parent
        return chain

    @property
    def root(self) -> "Frame":
        return self.ancestors()[-1]

    @property
    def dcm_root(self) -> sp.Matrix:
        """Direction cosines to the root (inertial) frame: ``v_root = dcm_root @ v_self``."""
        dcm = sp.eye(3)
        for f in reversed(self.ancestors()[:-1]):
            dcm = dcm * f.dcm
        return dcm

    @property
    def omega(self) -> sp.Matrix:
        """Angular velocity relative to the root frame [rad/s], in this frame's coordinates."""
        if self.parent is None:
            return sp.zeros(3, 1)
        return self.dcm.T * self.parent.omega + self.omega_relative

    def express(self, vector: sp.Matrix, frame: "Frame") -> sp.Matrix:
        """Coordinates in this frame of ``vector`` given in ``frame``'s coordinates."""
        if frame is self:
            return sp.Matrix(vector)
        if frame.root is not self.root:
            raise ValueError(f"frames '{self.name}' and '{frame.name}' have no common root")
        return self.dcm_root.T * (frame.dcm_root * sp.Matrix(vector))
