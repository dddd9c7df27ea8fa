"""Identification: residual models (position, distance, point-distance, wire),
identifiability analysis, the least-squares solve, covariance and the calibration result.

All values SI (metres, radians); see DESIGN.md section 4.
"""

from __future__ import annotations

from wirecal.identification._identifiability import (
    FixedParameter,
    Identifiability,
    analyse_identifiability,
    parameter_units,
)
from wirecal.identification._models import (
    DH_PATTERNS,
    DistanceModel,
    PositionModel,
    ResidualModel,
    distance_pairs,
)
from wirecal.identification._solve import (
    LOSSES,
    METHODS,
    CalibrationResult,
    ResidualStats,
    calibrate,
)

__all__ = [
    "DH_PATTERNS",
    "LOSSES",
    "METHODS",
    "CalibrationResult",
    "DistanceModel",
    "FixedParameter",
    "Identifiability",
    "PositionModel",
    "ResidualModel",
    "ResidualStats",
    "analyse_identifiability",
    "calibrate",
    "distance_pairs",
    "parameter_units",
]
