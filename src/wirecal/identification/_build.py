"""One front door from measured arrays to a residual model, by model name.

``position``/``distance``/``distance-all`` take measured points (tracker points, or wire
readings located through the rig first); ``point-distance`` and ``wire`` take raw readings
and the rig.
"""

from __future__ import annotations

from numpy.typing import ArrayLike

from wirecal._errors import DataError
from wirecal.identification._models import DistanceModel, PositionModel, ResidualModel
from wirecal.identification._wire_models import WireModel, point_distance_model
from wirecal.kinematics import RobotModel
from wirecal.measurement import WireRig

MODEL_KINDS = ("position", "distance", "distance-all", "point-distance", "wire")


def build_model(
    kind: str,
    robot: RobotModel,
    q: ArrayLike,
    *,
    points: ArrayLike | None = None,
    readings: ArrayLike | None = None,
    rig: WireRig | None = None,
    sigma: float | None = None,
    point_covariance: ArrayLike | None = None,
    reading_sigma: float | ArrayLike | None = None,
    point_variance: float = 0.0,
) -> ResidualModel:
    """The residual model ``kind`` on the given data.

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
    """
    if kind not in MODEL_KINDS:
        raise DataError(f"model must be one of {', '.join(MODEL_KINDS)}, got {kind!r}")
    if kind in ("position", "distance", "distance-all"):
        if points is None:
            raise DataError(
                f"model {kind!r} needs measured points (x, y, z), or readings and a rig "
                "to locate them"
            )
        if kind == "position":
            frame = rig.rig2base if rig is not None else None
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
