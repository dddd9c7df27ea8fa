"""Test helpers for the kinematics tests: model variants, an independent DH product and
central finite differences.

Nothing here calls wirecal's forward kinematics for an expected value: ``dh_chain`` is a
plain numpy product of homogeneous matrices written from the textbook definitions.
"""

from __future__ import annotations

import numpy as np

from wirecal.io import builtin_robot_names, load_robot
from wirecal.kinematics import Axis, Joint, RobotModel, flange_poses, tcp_positions

# Relative-error floor of the Jacobian comparisons: 1 mm per metre or per radian [m/unit].
JACOBIAN_SCALE = 1e-3
# Central-difference step [m or rad].
FD_STEP = 1e-6


# -- independent homogeneous transforms (textbook definitions) -----------------------------
def hrot(axis: str, angle: float) -> np.ndarray:
    """4x4 rotation about a principal axis [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    t = np.eye(4)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    t[i, i], t[i, j], t[j, i], t[j, j] = c, -s, s, c
    return t


def htrans(x: float, y: float, z: float) -> np.ndarray:
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def dh_chain(table: list[tuple[float, float, float, float]], q: np.ndarray) -> np.ndarray:
    """Flange pose of a standard-DH arm, ``prod Rz(theta+q) Tz(d) Tx(a) Rx(alpha)``.

    ``table`` rows are ``(a, d, alpha, theta_offset)`` [m, rad]; ``q`` shape (n_axes,).
    """
    t = np.eye(4)
    for (a, d, alpha, theta), qi in zip(table, q, strict=True):
        t = t @ hrot("z", theta + qi) @ htrans(0, 0, d) @ htrans(a, 0, 0) @ hrot("x", alpha)
    return t


def reference_flange(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """Flange pose per DESIGN.md section 4, matrix by matrix (any convention, β, coupling,
    prismatic joints, base), shape (4, 4); ``q`` shape (n_axes,)."""
    b = robot.base
    t = htrans(*b[:3]) @ hrot("z", b[5]) @ hrot("y", b[4]) @ hrot("x", b[3])
    var = np.asarray(robot.coupling, dtype=float) @ q
    for jt, v in zip(robot.joints, var, strict=True):
        theta = jt.theta + (v if jt.kind == "revolute" else 0.0)
        d = jt.d + (v if jt.kind == "prismatic" else 0.0)
        if robot.convention == "dh":
            t = t @ hrot("z", theta) @ htrans(0, 0, d) @ htrans(jt.a, 0, 0)
            t = t @ hrot("x", jt.alpha) @ hrot("y", jt.beta)
        else:
            t = t @ hrot("x", jt.alpha) @ htrans(jt.a, 0, 0) @ hrot("y", jt.beta)
            t = t @ hrot("z", theta) @ htrans(0, 0, d)
    return t


def reference_tcp(robot: RobotModel, q: np.ndarray) -> np.ndarray:
    """TCP position [m] from :func:`reference_flange` and the tool point, shape (3,)."""
    return (reference_flange(robot, q) @ np.array([*robot.tool, 1.0]))[:3]


# -- model variants ------------------------------------------------------------------------
def random_variant(
    convention: str, rng: np.random.Generator, *, prismatic: int | None = None
) -> RobotModel:
    """A 6-joint arm with random a, d, alpha, theta, nonzero beta everywhere, a general base
    and a general tool; joint ``prismatic`` (0-based) is prismatic when given."""
    joints = []
    for i in range(6):
        joints.append(
            Joint(
                f"j{i + 1}",
                a=float(rng.uniform(-0.5, 0.5)),
                d=float(rng.uniform(-0.3, 0.3)),
                alpha=float(rng.uniform(-np.pi, np.pi)),
                theta=float(rng.uniform(-np.pi, np.pi)),
                beta=float(rng.uniform(-0.2, 0.2)),
                kind="prismatic" if i == prismatic else "revolute",
            )
        )
    axes = tuple(Axis(f"q{i + 1}", (-np.pi, np.pi)) for i in range(6))
    if prismatic is not None:
        axes = tuple(Axis(a.name, (-0.2, 0.4)) if k == prismatic else a for k, a in enumerate(axes))
    return RobotModel(
        name=f"{convention}-variant",
        convention=convention,  # type: ignore[arg-type]
        joints=tuple(joints),
        axes=axes,
        base=(0.3, -0.2, 0.5, 0.2, -0.4, 1.1),
        tool=(0.04, -0.03, 0.12),
    )


def builtin_robots() -> list[RobotModel]:
    return [load_robot(n) for n in builtin_robot_names()]


def random_axes(robot: RobotModel, n: int, rng: np.random.Generator) -> np.ndarray:
    """Uniform axis values inside the limits (±π where unlimited), shape (n, n_axes)."""
    lim = robot.limits.copy()
    lim[~np.isfinite(lim)] = np.sign(lim[~np.isfinite(lim)]) * np.pi
    return rng.uniform(lim[:, 0], lim[:, 1], size=(n, robot.n_axes))


# -- finite differences ----------------------------------------------------------------------
def _vee_rate(r_plus: np.ndarray, r_minus: np.ndarray, r0: np.ndarray, h: float) -> np.ndarray:
    """World angular velocity from dR/dx R^T (skew), shape (n, 3)."""
    w = (r_plus - r_minus) / (2 * h) @ np.swapaxes(r0, 1, 2)
    return np.stack([w[:, 2, 1], w[:, 0, 2], w[:, 1, 0]], axis=1)


def fd_parameter_jacobian(
    robot: RobotModel, q: np.ndarray, *, orientation: bool = False, h: float = FD_STEP
) -> np.ndarray:
    """Central differences of the TCP position (and flange rotation) w.r.t. every
    parameter, shape (n, 3 or 6, n_params)."""
    p0 = robot.parameter_vector()
    r0 = flange_poses(robot, q)[:, :3, :3]
    cols = []
    for k in range(p0.size):
        dp = np.zeros_like(p0)
        dp[k] = h
        lin = (tcp_positions(robot, q, p0 + dp) - tcp_positions(robot, q, p0 - dp)) / (2 * h)
        if orientation:
            rp = flange_poses(robot, q, p0 + dp)[:, :3, :3]
            rm = flange_poses(robot, q, p0 - dp)[:, :3, :3]
            lin = np.concatenate([lin, _vee_rate(rp, rm, r0, h)], axis=1)
        cols.append(lin)
    return np.stack(cols, axis=2)


def fd_axis_jacobian(
    robot: RobotModel, q: np.ndarray, *, orientation: bool = False, h: float = FD_STEP
) -> np.ndarray:
    """Central differences w.r.t. the axes, shape (n, 3 or 6, n_axes)."""
    r0 = flange_poses(robot, q)[:, :3, :3]
    cols = []
    for k in range(robot.n_axes):
        dq = np.zeros(robot.n_axes)
        dq[k] = h
        lin = (tcp_positions(robot, q + dq) - tcp_positions(robot, q - dq)) / (2 * h)
        if orientation:
            rp = flange_poses(robot, q + dq)[:, :3, :3]
            rm = flange_poses(robot, q - dq)[:, :3, :3]
            lin = np.concatenate([lin, _vee_rate(rp, rm, r0, h)], axis=1)
        cols.append(lin)
    return np.stack(cols, axis=2)


def max_relative_error(jac: np.ndarray, jac_fd: np.ndarray) -> float:
    """max |J − J_fd| / max(|J_fd|, JACOBIAN_SCALE), elementwise (dimensionless)."""
    return float(np.max(np.abs(jac - jac_fd) / np.maximum(np.abs(jac_fd), JACOBIAN_SCALE)))


# -- hypothesis strategies -------------------------------------------------------------------
def robot_strategy(max_joints: int = 7):
    """Hypothesis strategy of random serial robots: DH or MDH, 1..max_joints joints, β,
    prismatic joints, limits, coupling to fewer axes, base and tool [SI]."""
    from hypothesis import strategies as st

    length = st.floats(-2.0, 2.0, allow_nan=False, allow_subnormal=False)
    angle = st.floats(-np.pi, np.pi, allow_nan=False, allow_subnormal=False)

    @st.composite
    def build(draw):
        n = draw(st.integers(1, max_joints))
        joints = tuple(
            Joint(
                f"j{i + 1}",
                a=draw(length),
                d=draw(length),
                alpha=draw(angle),
                theta=draw(angle),
                beta=draw(st.one_of(st.just(0.0), angle)),
                kind=draw(st.sampled_from(["revolute", "revolute", "prismatic"])),
            )
            for i in range(n)
        )
        axes = []
        for i in range(n):
            lo = draw(st.one_of(st.just(-np.inf), angle))
            hi = draw(st.one_of(st.just(np.inf), st.floats(0.0, 4.0)))
            axes.append(Axis(f"q{i + 1}", (min(lo, hi), max(lo, hi))))
        coupling = np.eye(n)
        if n >= 3 and draw(st.booleans()):
            coupling[-1, :] = 0.0
            coupling[-1, 1] = coupling[-1, 2] = -1.0  # a passive joint as on the SE4300
        return RobotModel(
            name=draw(st.sampled_from(["arm", "test-robot", "r2"])),
            convention=draw(st.sampled_from(["dh", "mdh"])),
            joints=joints,
            axes=tuple(axes),
            coupling=tuple(map(tuple, coupling)),
            base=tuple(draw(length) for _ in range(3)) + tuple(draw(angle) for _ in range(3)),
            tool=tuple(draw(length) for _ in range(3)),
            source=draw(st.sampled_from(["", "a published table"])),
        )

    return build()
