"""wirecal: kinematic calibration of industrial robots with draw-wire sensors and trackers.

The package is layered (DESIGN.md section 2); each layer imports only layers below it:
``cli > report > io > simulation > planning > evaluation > identification > measurement >
kinematics > geometry``. Units are SI inside (metres, radians); mm and degrees exist only at
the edges (files, CLI flags, reports).
"""

from __future__ import annotations

from wirecal._errors import (
    DataError,
    FileFormatError,
    ModelError,
    WirecalError,
)

__version__ = "0.1.0"

__all__ = [
    "DataError",
    "FileFormatError",
    "ModelError",
    "WirecalError",
    "__version__",
]
