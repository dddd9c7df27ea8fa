"""Measurement: draw wire over a swivelling pulley, wire rigs (1D, 3-wire, multiplexed,
N-wire), laser tracker, locate (readings to points), and noise models for simulation.

SI units throughout (metres, radians); points are batch-first ``(n_points, 3)``, readings
``(n_points, n_wires)``.
"""

from __future__ import annotations

from wirecal.measurement._dataset import SPLITS, Dataset
from wirecal.measurement._locate import STATUSES, LocateResult, locate, point_covariance
from wirecal.measurement._noise import WireNoise, add_reading_noise, points_in_sphere, quantise
from wirecal.measurement._rig import (
    RIG_FIELDS,
    WireRig,
    rig_1d,
    rig_3wire,
    rig_jacobians,
    rig_measurable,
    rig_multiplexed,
    rig_nwire,
    rig_readings,
)
from wirecal.measurement._simulate import draw_rig_errors, rig_with_errors, simulate_readings
from wirecal.measurement._tracker import PointSystem, laser_tracker, rig_point_system
from wirecal.measurement._wire import (
    WIRE_FIELDS,
    Wire,
    angles_from_axis,
    axis_from_angles,
    evaluate_wires,
    wire_gradients,
    wire_reading,
)

__all__ = [
    "RIG_FIELDS",
    "SPLITS",
    "STATUSES",
    "WIRE_FIELDS",
    "Dataset",
    "LocateResult",
    "PointSystem",
    "Wire",
    "WireNoise",
    "WireRig",
    "add_reading_noise",
    "angles_from_axis",
    "axis_from_angles",
    "draw_rig_errors",
    "evaluate_wires",
    "laser_tracker",
    "locate",
    "point_covariance",
    "points_in_sphere",
    "quantise",
    "rig_1d",
    "rig_3wire",
    "rig_jacobians",
    "rig_measurable",
    "rig_multiplexed",
    "rig_nwire",
    "rig_point_system",
    "rig_readings",
    "rig_with_errors",
    "simulate_readings",
    "wire_gradients",
    "wire_reading",
]
