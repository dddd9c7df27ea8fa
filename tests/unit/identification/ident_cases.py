"""Shared cases of the identification tests: robots with a known true error model, random
poses, exact measurements, model builders and an independent rigid (Kabsch) fit.

Nothing here calls the identification layer for an expected value. Truth data come from the
kinematics layer's forward kinematics (tested on its own against a textbook DH product in
``tests/unit/kinematics``); what the identification must recover is derived by hand in the
tests. SI units throughout (m, rad); mm and degrees only where a name says so.

The model builders are the parametrisation point of the contracts: a new residual model
(``point-distance``, ``wire``) is added by appending one :class:`ModelCase` to
:data:`MODEL_CASES`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from wirecal.geometry import transform_from_pose
from wirecal.identification import DistanceModel, PositionModel, ResidualModel
from wirecal.io import load_robot
from wirecal.kinematics import Axis, Joint, RobotModel, robot_layout, tcp_positions

MM = 1e-3  # [m]
DEG = np.pi / 180.0  # [rad]

# -- robots and their true error models --------------------------------------------------------

#: Luo et al. (2017) Table 2, column "simulated error model" (模拟误差模型) [mm, deg]. The
#: nominal values are Table 3, in ``library/robot-se4300.yaml``: a = [390, 1220, 1300, 225, 0],
#: d = [0, 0, 0, 0, -160], alpha = [-90, 0, 0, 90, 0], theta = [0, -90, 138, -48, 0].
SE4300_TABLE2_A_MM = (392.0, 1218.0, 1303.0, 220.0, 0.0)
SE4300_TABLE2_D_MM = (0.0, 0.0, 0.0, 0.0, -158.0)
SE4300_TABLE2_ALPHA_DEG = (-90.0, 0.0, 0.0, 90.0, 0.0)
SE4300_TABLE2_THETA_DEG = (0.0, -90.0, 138.0, -48.0, 0.0)

#: UR5 free set with Hayati's beta replacing d where consecutive axes are parallel (j2, j3, j4
#: turn about parallel axes: d3 and d4 are replaced by beta2 and beta3, DESIGN.md section 4).
UR5_HAYATI_FREE = (
    "j*.a",
    "j*.alpha",
    "j*.theta",
    "j1.d",
    "j2.d",
    "j5.d",
    "j6.d",
    "j2.beta",
    "j3.beta",
)

#: UR5 parameters given a true error. Left at nominal, with the reason:
#: j3.d, j4.d — not in the Hayati set (replaced by beta);
#: j5.alpha, j5.theta — with a5 = a6 = 0 and the TCP on axis 6 they act like j5.d and j5.a
#:   (alone, exactly: d5, a5 and d6 absorb them), but together with a true a6 ≠ 0 they tilt
#:   or turn the circle a6 draws about axis 6, which nothing in the base set chosen at
#:   nominal can do (residual ≈ 6e-9 m for 1 mm / 1 mrad; 1.3e-7 m with every error);
#: j6.theta — with a6 = 0 its column is zero at nominal, but a true a6 ≠ 0 makes it act
#:   (a6·δ ≈ 1e-6 m): also not representable once fixed.
#: j6.alpha does get an error: the TCP is the origin of frame 6, so it has no effect at all.
UR5_TRUE_ERROR_PARAMS = (
    *(f"j{i}.a" for i in range(1, 7)),
    *(f"j{i}.alpha" for i in (1, 2, 3, 4, 6)),
    *(f"j{i}.theta" for i in (1, 2, 3, 4)),
    "j1.d",
    "j2.d",
    "j5.d",
    "j6.d",
    "j2.beta",
    "j3.beta",
)

DH_ALL = ("j*.a", "j*.d", "j*.alpha", "j*.theta")


def se4300() -> RobotModel:
    return load_robot("se4300")


def se4300_truth() -> RobotModel:
    """The SE4300 with Table 2's simulated error model (only a and d5 differ from Table 3)."""
    nominal = se4300()
    joints = tuple(
        Joint(j.name, a * MM, d * MM, al * DEG, th * DEG)
        for j, a, d, al, th in zip(
            nominal.joints,
            SE4300_TABLE2_A_MM,
            SE4300_TABLE2_D_MM,
            SE4300_TABLE2_ALPHA_DEG,
            SE4300_TABLE2_THETA_DEG,
            strict=True,
        )
    )
    return nominal.replace(joints=joints)


def ur5() -> RobotModel:
    return load_robot("ur5")


def generic_6r() -> RobotModel:
    """A 6R arm without parallel consecutive axes and with a5, a6 ≠ 0 (standard DH, SI).

    No joint of it is degenerate for position data, so the classical count of independent
    parameters applies unchanged (see ``test_identifiability_counts.py``).
    """
    a = (0.15, 0.60, 0.12, 0.05, 0.08, 0.03)
    d = (0.40, 0.05, -0.03, 0.50, 0.10, 0.09)
    alpha = (90.0, 20.0, 80.0, -90.0, 70.0, 0.0)
    theta = (0.0, 10.0, -20.0, 30.0, 0.0, 15.0)
    joints = tuple(Joint(f"g{i + 1}", a[i], d[i], alpha[i] * DEG, theta[i] * DEG) for i in range(6))
    axes = tuple(Axis(f"q{i + 1}", (-170 * DEG, 170 * DEG)) for i in range(6))
    return RobotModel("generic-6r", "dh", joints, axes)


def perturbed(
    robot: RobotModel, patterns, rng: np.random.Generator, length_m=1e-3, angle_rad=1e-3
) -> RobotModel:
    """``robot`` with N(0, 1 mm) / N(0, 1 mrad) errors on the parameters ``patterns`` match."""
    layout = robot_layout(robot)
    mask = layout.select(patterns)
    step = np.where(layout.is_angle(), angle_rad, length_m)
    x = robot.parameter_vector()
    x[mask] += rng.normal(size=int(mask.sum())) * step[mask]
    return robot.with_parameter_vector(x)


@dataclass(frozen=True)
class RobotCase:
    """A nominal robot, its truth, the free set and joint ranges for random poses."""

    name: str
    nominal: RobotModel
    truth: RobotModel
    free: tuple[str, ...]
    q_limits: np.ndarray  # (n_axes, 2) [rad]


def robot_cases(seed: int = 7) -> list[RobotCase]:
    rng = np.random.default_rng(seed)
    ur = ur5()
    gen = generic_6r()
    ur_limits = np.tile([-np.pi, np.pi], (6, 1))  # the whole turn (UR5 limits are ±2π)
    return [
        RobotCase("se4300", se4300(), se4300_truth(), DH_ALL, se4300().limits),
        RobotCase(
            "ur5-hayati", ur, perturbed(ur, UR5_TRUE_ERROR_PARAMS, rng), UR5_HAYATI_FREE, ur_limits
        ),
        RobotCase("generic-6r", gen, perturbed(gen, DH_ALL, rng), DH_ALL, gen.limits),
    ]


def random_poses(limits: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """Uniform axis values within ``limits`` (n_axes, 2), shape (n, n_axes) [rad]."""
    return rng.uniform(limits[:, 0], limits[:, 1], size=(n, limits.shape[0]))


def random_frame(rng: np.random.Generator) -> np.ndarray:
    """A tracker placement rig2base [x, y, z, rx, ry, rz] far from the identity [m, rad]."""
    return np.concatenate(
        [rng.uniform(-2.0, 2.0, 3), rng.uniform(-0.4, 0.4, 2), rng.uniform(-np.pi, np.pi, 1)]
    )


def to_frame(points_in_base: np.ndarray, rig2base: np.ndarray) -> np.ndarray:
    """Points in the base frame expressed in the frame ``rig2base`` places (n, 3) [m]."""
    t = transform_from_pose(rig2base)
    return (points_in_base - t[:3, 3]) @ t[:3, :3]


def from_frame(points_in_rig: np.ndarray, rig2base: np.ndarray) -> np.ndarray:
    t = transform_from_pose(rig2base)
    return points_in_rig @ t[:3, :3].T + t[:3, 3]


def kabsch(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Best rotation R and translation t with ``b ≈ a @ R.T + t`` (least squares, SVD)."""
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    h = (a - ca).T @ (b - cb)
    u, _, vt = np.linalg.svd(h)
    sign = np.sign(np.linalg.det(vt.T @ u.T))
    r = vt.T @ np.diag([1.0, 1.0, sign]) @ u.T
    return r, cb - ca @ r.T


# -- model builders: the contracts run over this list ------------------------------------------


@dataclass(frozen=True)
class Measured:
    """A built model with what a test needs to judge it."""

    model: ResidualModel
    free: tuple[str, ...]
    fix: tuple[str, ...] | None
    rig2base_true: np.ndarray | None  # the measurement frame, when the model has one
    sees_frame: bool  # False: the model is invariant to a rigid motion of all TCPs


@dataclass(frozen=True)
class ModelCase:
    """How to build one residual model from exact measurements of a true robot."""

    name: str
    build: Callable[[RobotCase, np.ndarray, np.random.Generator], Measured]


def _position(frame_free: bool) -> Callable[[RobotCase, np.ndarray, np.random.Generator], Measured]:
    def build(case: RobotCase, q: np.ndarray, rng: np.random.Generator) -> Measured:
        rig2base = random_frame(rng)
        points = to_frame(tcp_positions(case.truth, q), rig2base)
        if frame_free:
            # Start 5/-4/+3 mm and 2/-1 mrad off, rz exact: rig.z trades with j1.d exactly
            # (a translation along z0), so its +3 mm offset reappears in j1.d; an rz offset
            # would rotate rig.x/rig.y, which the linear combinations describe only to first
            # order.
            start = rig2base + np.array([5e-3, -4e-3, 3e-3, 2e-3, -1e-3, 0.0])
            model = PositionModel.build(case.nominal, q, points, rig2base=start)
            return Measured(model, (*case.free, "rig.*"), None, rig2base, True)
        model = PositionModel.build(case.nominal, q, points, rig2base=rig2base)
        return Measured(model, case.free, None, rig2base, True)

    return build


def _distance(pairs: str) -> Callable[[RobotCase, np.ndarray, np.random.Generator], Measured]:
    def build(case: RobotCase, q: np.ndarray, rng: np.random.Generator) -> Measured:
        # distances do not depend on the frame: measure in an arbitrary one
        points = to_frame(tcp_positions(case.truth, q), random_frame(rng))
        model = DistanceModel.build(case.nominal, q, points, pairs=pairs)
        return Measured(model, case.free, None, None, False)

    return build


MODEL_CASES: list[ModelCase] = [
    ModelCase("position-frame-known", _position(frame_free=False)),
    ModelCase("position-frame-free", _position(frame_free=True)),
    ModelCase("distance", _distance("consecutive")),
    ModelCase("distance-all", _distance("all")),
]


# -- wire rigs and true instruments for the wire and point-distance models ----------------------
#
# Appended for ``test_wire_models*.py``. The wire models' layouts end with the whole rig
# parameter vector (placement, then 8 fields per wire), so they do not fit the frame-only
# ``Measured`` above; their truths are (robot, rig) pairs instead.


def ur5_rigs():
    """Rigs placed for the UR5 (reach ≈ 0.85 m) [m, rad]: the 1D wire 1.2 m in front of the
    base, the 3-wire and multiplexed rigs 1.2 m below it, turned by 0.3 rad."""
    from wirecal.measurement import rig_1d, rig_3wire, rig_multiplexed

    floor = (0.2, 0.1, -1.2, 0.0, 0.0, 0.3)
    return {
        "paper-1d": rig_1d((1.2, 0.3, 0.2), radius=0.015),
        "paper-multiplexed": rig_multiplexed(0.5, 0.015, rig2base=floor),
        "paper-3wire": rig_3wire(0.5, 0.015, rig2base=floor),
    }


def rig_truth(rig, patterns, rng: np.random.Generator, length_m=1e-3, angle_rad=1e-3):
    """``rig`` with N(0, 1 mm) / N(0, 1 mrad) errors on the rig parameters ``patterns``
    match (names as ``rig.parameter_names``; scale errors are 1e-3 relative)."""
    from wirecal.kinematics import ParameterLayout

    layout = ParameterLayout(rig.parameter_names)
    mask = layout.select(patterns)
    step = np.where(layout.is_angle(), angle_rad, length_m)
    x = rig.parameter_values()
    x[mask] += rng.normal(size=int(mask.sum())) * step[mask]
    return rig.with_parameters(x)
