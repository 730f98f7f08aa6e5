"""camber.symbolic.kinematics: suspension geometry, closure constraints and suspension derivatives.

SymPy only (never imports CasADi).

* :mod:`.topology` - suspension types: hardpoint names, links, joints, steering axis.
* :mod:`.geometry` - geometry TOML files (hardpoints, ISO 8855 axes, units, left/right).
* :mod:`.closure` - the loop-closure equations of a corner and their implicit-function form.
* :mod:`.derivatives` - Maalej's suspension-derivative tables (ISO and SAE forms, symbols).
* :mod:`.maalej` - Maalej's closed-form 2-D and 3-D SLA derivative formulas (Eqs. 3.23-3.69).
"""

from .closure import MODES, POSE_PARAMETERS, KinematicCorner, design_contact_point, design_spin_axis
from .derivatives import QUANTITIES, SuspensionDerivatives
from .geometry import WHEELS, AxleGeometry, CornerGeometry, VehicleGeometry, geometry_from_dict, load_geometry
from .topology import SUSPENSION_TYPES, SuspensionType

__all__ = ["MODES", "POSE_PARAMETERS", "KinematicCorner", "design_contact_point", "design_spin_axis", "QUANTITIES",
           "SuspensionDerivatives", "WHEELS", "AxleGeometry", "CornerGeometry", "VehicleGeometry",
           "geometry_from_dict", "load_geometry", "SUSPENSION_TYPES", "SuspensionType"]
