"""Identification: residual models (position, distance, point-distance, wire),
identifiability analysis, the least-squares solve, covariance, the calibration result and
its plausibility against per-parameter tolerances.

All values SI (metres, radians); see DESIGN.md section 4.
"""

from __future__ import annotations

from wirecal.identification._build import (
    MODEL_KINDS,
    MODEL_REGISTRY,
    ModelKind,
    build_model,
    model_kind,
)
from wirecal.identification._chi2 import chi2_line, chi2_test
from wirecal.identification._covariance import parameter_covariance
from wirecal.identification._identifiability import (
    FixedParameter,
    Identifiability,
    WeakDirection,
    analyse_identifiability,
    parameter_class,
    parameter_priority,
    parameter_units,
)
from wirecal.identification._models import (
    BASE_MODES,
    DH_PATTERNS,
    TOOL_PATTERNS,
    DistanceModel,
    PositionModel,
    ResidualModel,
    distance_pairs,
)
from wirecal.identification._plausibility import (
    CAUSES,
    DEFAULT_ANGLE_TOLERANCE_RAD,
    DEFAULT_LENGTH_TOLERANCE_M,
    DEFAULT_SCALE_TOLERANCE,
    NONNEGATIVE_TERMS,
    Plausibility,
    PlausibilityFlag,
    default_tolerance,
    expand_tolerances,
    nonnegative_term,
    plausibility,
)
from wirecal.identification._pose_model import PROBE_NAMES, PoseModel
from wirecal.identification._result import CalibrationResult, ResidualStats
from wirecal.identification._solve import LOSSES, METHODS, calibrate, free_mask
from wirecal.identification._wire_models import WireModel, point_distance_model

__all__ = [
    "BASE_MODES",
    "CAUSES",
    "DEFAULT_ANGLE_TOLERANCE_RAD",
    "DEFAULT_LENGTH_TOLERANCE_M",
    "DEFAULT_SCALE_TOLERANCE",
    "DH_PATTERNS",
    "LOSSES",
    "METHODS",
    "MODEL_KINDS",
    "MODEL_REGISTRY",
    "NONNEGATIVE_TERMS",
    "PROBE_NAMES",
    "TOOL_PATTERNS",
    "CalibrationResult",
    "DistanceModel",
    "FixedParameter",
    "Identifiability",
    "ModelKind",
    "Plausibility",
    "PlausibilityFlag",
    "PoseModel",
    "PositionModel",
    "ResidualModel",
    "ResidualStats",
    "WeakDirection",
    "WireModel",
    "analyse_identifiability",
    "build_model",
    "calibrate",
    "chi2_line",
    "chi2_test",
    "default_tolerance",
    "distance_pairs",
    "expand_tolerances",
    "free_mask",
    "model_kind",
    "nonnegative_term",
    "parameter_class",
    "parameter_covariance",
    "parameter_priority",
    "parameter_units",
    "plausibility",
    "point_distance_model",
]
