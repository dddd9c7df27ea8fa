"""One front door from measured arrays to a residual model, by model name.

``position``/``distance``/``distance-all`` take measured points (tracker points, or wire
readings located through the rig first); ``point-distance`` and ``wire`` take raw readings
and the rig.
"""

from __future__ import annotations

from numpy.typing import ArrayLike

from wirecal._errors import DataError
from wirecal.identification._models import (
    BASE_MODES,
    DistanceModel,
    PositionModel,
    ResidualModel,
)
from wirecal.identification._wire_models import WireModel, point_distance_model
from wirecal.kinematics import RobotModel
from wirecal.measurement import MeasurementSystem, WireRig, check_system

MODEL_KINDS = ("position", "distance", "distance-all", "point-distance", "wire")


def build_model(
    kind: str,
    robot: RobotModel,
    q: ArrayLike,
    *,
    points: ArrayLike | None = None,
    readings: ArrayLike | None = None,
    rig: MeasurementSystem | None = None,
    sigma: float | None = None,
    point_covariance: ArrayLike | None = None,
    reading_sigma: float | ArrayLike | None = None,
    point_variance: float = 0.0,
    base: str = "nominal",
) -> ResidualModel:
    """The residual model ``kind`` on the given data.

    Every model frees the DH quantities and the tool (``tool.*``) by default, plus its own
    instrument quantities (the measurement frame ``rig.*``, wire offsets, a single wire's
    anchor). Where a robot quantity trades with the frame, the frame's is identified.

    Parameters
    ----------
    points : array_like, shape (n_poses, 3), optional
        Measured points [m] in the measurement frame (for ``position`` it is the rig frame
        when ``rig`` is given, whose placement starts the ``rig.*`` parameters).
    readings : array_like, shape (n_poses, n_wires), optional
        Raw readings [m], NaN where not measured (``wire``, ``point-distance``).
    point_covariance : array_like, shape (n_poses, 3, 3), optional
        Covariance of the measured points [m²] (e.g. of located wire points); turns the
        ``distance`` model into generalised least squares.
    reading_sigma, point_variance : optional
        Reading noise per wire [m] and the TCP displacement variance per visit [m²]: the
        ``wire``/``point-distance`` models then weight each pose's correlated readings
        (:class:`WireModel`).
    base : {'nominal', 'measured'}
        ``nominal`` (default): the robot keeps its base and the measurement frame absorbs
        what trades with it. ``measured``: the frame stays as given (the tracker frame, the
        rig file's placement, the wire's anchor) and the robot's ``base.*`` is freed in its
        place, so the calibrated robot carries the measured base (not for the distance
        models, which do not see the frame).
    """
    if not isinstance(kind, str) or kind not in MODEL_KINDS:
        raise DataError(f"model must be one of {', '.join(MODEL_KINDS)}, got {kind!r}")
    if not isinstance(base, str) or base not in BASE_MODES:
        raise DataError(f"base must be one of {', '.join(BASE_MODES)}, got {base!r}")
    if not isinstance(robot, RobotModel):
        raise DataError(f"robot: expected a RobotModel, got {type(robot).__name__}")
    if rig is not None:
        check_system(rig, "rig")
    return _build(
        kind,
        robot,
        q,
        points=points,
        readings=readings,
        rig=rig,
        sigma=sigma,
        point_covariance=point_covariance,
        reading_sigma=reading_sigma,
        point_variance=point_variance,
    ).with_base(base)


def _build(
    kind, robot, q, *, points, readings, rig, sigma, point_covariance, reading_sigma, point_variance
) -> ResidualModel:
    if kind in ("position", "distance", "distance-all"):
        if points is None:
            raise DataError(
                f"model {kind!r} needs measured points (x, y, z), or readings and a rig "
                "to locate them"
            )
        if kind == "position":
            frame = rig.rig2base if isinstance(rig, WireRig) else None
            return PositionModel.build(robot, q, points, frame, sigma=sigma)
        pairs = "consecutive" if kind == "distance" else "all"
        return DistanceModel.build(
            robot, q, points, pairs, sigma=sigma, point_covariance=point_covariance
        )
    if rig is None or readings is None:
        raise DataError(f"model {kind!r} needs wire readings and the rig (--rig)")
    if kind == "point-distance":
        return point_distance_model(
            robot,
            q,
            readings,
            rig,
            sigma=sigma,
            reading_sigma=reading_sigma,
            point_variance=point_variance,
        )
    return WireModel.build(
        robot,
        q,
        readings,
        rig,
        sigma=sigma,
        reading_sigma=reading_sigma,
        point_variance=point_variance,
    )
