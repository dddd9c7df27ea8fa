"""Identification: residual models (position, distance, point-distance, wire),
identifiability analysis, the least-squares solve, covariance and the calibration result.

All values SI (metres, radians); see DESIGN.md section 4.
"""

from __future__ import annotations

from wirecal.identification._build import MODEL_KINDS, build_model
from wirecal.identification._identifiability import (
    FixedParameter,
    Identifiability,
    WeakDirection,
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
    free_mask,
)
from wirecal.identification._wire_models import WireModel, point_distance_model

__all__ = [
    "DH_PATTERNS",
    "LOSSES",
    "METHODS",
    "MODEL_KINDS",
    "CalibrationResult",
    "DistanceModel",
    "FixedParameter",
    "Identifiability",
    "PositionModel",
    "ResidualModel",
    "ResidualStats",
    "WeakDirection",
    "WireModel",
    "analyse_identifiability",
    "build_model",
    "calibrate",
    "distance_pairs",
    "free_mask",
    "parameter_units",
    "point_distance_model",
]
