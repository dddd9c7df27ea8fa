"""Forward kinematics and analytic Jacobians, vectorised over poses.

Every function takes the robot, axis values ``q`` of shape ``(n_poses, n_axes)`` [rad or m]
and, optionally, a parameter vector ``params`` in :func:`robot_parameter_names` order (the
robot's own values when omitted), so identification can evaluate a perturbed model without
building a new :class:`RobotModel`. The only Python loop is over the joints of the chain.

Jacobian columns (DESIGN.md section 4), with p the TCP in the world frame:

* standard DH joint i (``Rz(θ) Tz(d) Tx(a) Rx(α) Ry(β)``): ∂p/∂θ = z_{i-1} × (p − o_{i-1}),
  ∂p/∂d = z_{i-1}, ∂p/∂a = x' (the x axis after Rz(θ)), ∂p/∂α = x' × (p − o_i),
  ∂p/∂β = y_i × (p − o_i);
* modified DH joint i (``Rx(α) Tx(a) Ry(β) Rz(θ) Tz(d)``): ∂p/∂α = x_{i-1} × (p − o_{i-1}),
  ∂p/∂a = x_{i-1}, ∂p/∂β = y' × (p − o'), with y' = R_{i-1} Rx(α) e_y and
  o' = o_{i-1} + a x_{i-1}, ∂p/∂θ = z_i × (p − o_i), ∂p/∂d = z_i;
* base ``Trans(t) Rz Ry Rx``: ∂p/∂t = I, ∂p/∂rz = e_z × (p − t),
  ∂p/∂ry = (Rz e_y) × (p − t), ∂p/∂rx = (Rz Ry e_x) × (p − t);
* tool point t in the flange frame: ∂p/∂t = R_flange;
* joint error terms (``j2.scale`` …, :mod:`wirecal.kinematics._terms`): the chain rule
  through the per-pose theta, d or a they change.

Every function also takes ``covariates={name: (n_poses,) array}`` (keyword; SI: ``payload``
[kg], ``temperature`` [K, ΔT from the reference], ``time`` [s]) for the terms that use them;
none given is zero per pose; a robot without terms ignores them (after checking them).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal.geometry import check_instance, rot_y, rot_z

# FK's own rotations use the unchecked core: its angles are the model's or the parameter
# vector's, checked once by _unpack, and the per-call checks would cost ~20 % of a one-pose FK.
from wirecal.geometry._se3 import _axis_rotation
from wirecal.kinematics import _fk_small
from wirecal.kinematics._model import JOINT_FIELDS, RobotModel
from wirecal.kinematics._params import checked_vector
from wirecal.kinematics._term_columns import (
    term_axis_columns,
    term_geometry_columns,
    term_parameter_columns,
)
from wirecal.kinematics._terms import (
    TermEffect,
    apply_effects,
    check_covariates,
    length_effects,
    term_effects,
)
from wirecal.kinematics._urdf_chain import urdf_axis_jacobian, urdf_chain, urdf_parameter_jacobian

Array = NDArray[np.float64]
_NF = len(JOINT_FIELDS)


@dataclass(frozen=True)
class _Params:
    a: Array
    d: Array
    alpha: Array
    theta: Array
    beta: Array
    base: Array
    tool: Array
    terms: Array = field(default_factory=lambda: np.zeros(0))  # joint terms, robot.terms order
    geometry: Array = field(default_factory=lambda: np.zeros(0))  # the vector without terms


def _unpack(robot: RobotModel, params: ArrayLike | None) -> _Params:
    n = robot.n_joints
    v = checked_vector(robot, params)  # the one size / finiteness check (._params)
    j = v[: _NF * n].reshape(n, _NF)
    m = _NF * n
    return _Params(
        j[:, 0], j[:, 1], j[:, 2], j[:, 3], j[:, 4], v[m : m + 6], v[m + 6 : m + 9], v[m + 9 :],
        v[: m + 9],
    )  # fmt: skip


@dataclass(frozen=True)
class _Chain:
    """World-frame quantities of one FK evaluation (all shapes lead with n_poses)."""

    rotations: Array  # (n, n_joints + 1, 3, 3): frame 0 (= base) … frame n (= flange)
    origins: Array  # (n, n_joints + 1, 3)
    aux_axis: Array  # (n, n_joints, 3): DH x' after Rz(θ); MDH y' after Rx(α)
    aux_origin: Array  # (n, n_joints, 3): MDH o' = o_{i-1} + a x_{i-1}; DH unused (= o_i)
    tcp: Array  # (n, 3)
    params: _Params
    effects: tuple[TermEffect, ...] = ()  # of the robot's joint terms (none: geometric only)


def _chain(
    robot: RobotModel,
    q: ArrayLike,
    params: ArrayLike | None,
    checked: bool = False,
    covariates: object = None,
    derivatives: bool = True,
) -> _Chain:
    if checked:  # robot, q and covariates checked by the caller (_blocked)
        qa = np.asarray(q)
        cov = covariates if isinstance(covariates, dict) else {}
    else:
        check_instance(robot, RobotModel, "robot")
        qa = robot.check_axes(q)
        cov = check_covariates(covariates, qa.shape[0])
    if robot.convention == "urdf":  # the exact URDF joint-origin convention
        return _Chain(*urdf_chain(robot, qa, params, True, cov, derivatives))
    p = _unpack(robot, params)
    n_poses, nj = qa.shape[0], robot.n_joints
    joint_var = qa @ robot.coupling_matrix.T  # (n, nj)
    prismatic = np.array([jt.kind == "prismatic" for jt in robot.joints])
    theta = p.theta[None, :] + np.where(prismatic, 0.0, joint_var)
    dist = p.d[None, :] + np.where(prismatic, joint_var, 0.0)
    effects: tuple[TermEffect, ...] = ()
    a_pose = None  # per-pose link lengths (nj, n) when a term changes them
    if robot.terms:
        effects = tuple(term_effects(robot, qa, joint_var, p.terms, cov, p.geometry, derivatives))
        theta, dist = apply_effects(list(effects), theta, dist)
        a_pose = length_effects(list(effects), p.a, n_poses)

    # The recursion runs on pose-last arrays (rc[i, row, col, pose]): every operation is
    # then on contiguous runs of n poses and each rotation product is one small BLAS call.
    # A pose-first layout runs numpy's inner loops along the 3 components and a stacked
    # (n, 3, 3) matmul costs ~0.3 µs per pose and joint: FK was several times slower.
    # The chain hands out pose-first views of the same memory.
    rc = np.empty((nj + 1, 3, 3, n_poses))
    oc = np.empty((nj + 1, 3, n_poses))
    axc = np.empty((nj, 3, n_poses))
    aoc = np.empty((nj, 3, n_poses))
    base_rot = _axis_rotation(p.base[5], 2) @ _axis_rotation(p.base[4], 1)
    rc[0] = (base_rot @ _axis_rotation(p.base[3], 0))[:, :, None]
    oc[0] = p.base[:3, None]
    mdh = robot.convention == "mdh"
    consts = _axis_rotation(p.alpha, 0) @ _axis_rotation(p.beta, 1)  # K_i = Rx(α_i) Ry(β_i)
    cos_t, sin_t, dist_t = np.cos(theta.T), np.sin(theta.T), dist.T  # (nj, n)
    cols = np.empty((3, 3, n_poses))  # three column vectors [which, row, pose]
    for i in range(nj):
        r_prev, o_prev = rc[i], oc[i]
        c, s = cos_t[i], sin_t[i]
        k = consts[i]
        if not mdh:
            # R_prev Rz(θ) K: the columns x', y', z_{i-1} of R_prev Rz(θ) combined by K's rows
            np.multiply(c, r_prev[:, 0], out=cols[0])
            cols[0] += s * r_prev[:, 1]
            np.multiply(c, r_prev[:, 1], out=cols[1])
            cols[1] -= s * r_prev[:, 0]
            cols[2] = r_prev[:, 2]
            rc[i + 1] = (k.T @ cols.reshape(3, -1)).reshape(3, 3, n_poses).transpose(1, 0, 2)
            a_i = p.a[i] if a_pose is None else a_pose[i]
            oc[i + 1] = o_prev + a_i * cols[0] + dist_t[i] * cols[2]
            axc[i] = cols[0]
            aoc[i] = oc[i + 1]
        else:
            # R_prev K Rz(θ): the columns of R_prev K, the first two turned by θ
            rk = (k.T @ r_prev.transpose(1, 0, 2).reshape(3, -1)).reshape(3, 3, n_poses)
            r_new = rc[i + 1]
            np.multiply(c, rk[0], out=r_new[:, 0])
            r_new[:, 0] += s * rk[1]
            np.multiply(c, rk[1], out=r_new[:, 1])
            r_new[:, 1] -= s * rk[0]
            r_new[:, 2] = rk[2]
            o_mid = o_prev + (p.a[i] if a_pose is None else a_pose[i]) * r_prev[:, 0]
            oc[i + 1] = o_mid + dist_t[i] * r_new[:, 2]
            ca, sa = np.cos(p.alpha[i]), np.sin(p.alpha[i])
            axc[i] = ca * r_prev[:, 1] + sa * r_prev[:, 2]
            aoc[i] = o_mid
    tcp = (oc[-1] + p.tool @ rc[-1]).T  # rc[-1][row] is (col, pose): Σ_col tool·R
    rots, origins = rc.transpose(3, 0, 1, 2), oc.transpose(2, 0, 1)
    aux_axis, aux_origin = axc.transpose(2, 0, 1), aoc.transpose(2, 0, 1)
    return _Chain(rots, origins, aux_axis, aux_origin, tcp, p, effects)


def joint_frames(
    robot: RobotModel,
    q: ArrayLike,
    params: ArrayLike | None = None,
    *,
    covariates: object = None,
) -> Array:
    """Every joint frame in the world frame, shape (n_poses, n_joints + 1, 4, 4) [m].

    Index 0 is the base frame (``base2world``), index ``n_joints`` the flange.
    """
    ch = _chain(robot, q, params, covariates=covariates, derivatives=False)
    out = np.zeros((*ch.rotations.shape[:2], 4, 4))
    out[..., :3, :3] = ch.rotations
    out[..., :3, 3] = ch.origins
    out[..., 3, 3] = 1.0
    return out


#: Poses evaluated per block by the pose-only functions: one block's joint frames stay in
#: cache (4096 measured best on a 2-core Xeon: 10⁶ poses 4–5× faster than one pass, which
#: streams ~0.5 GB of joint frames through memory per joint).
BLOCK = 4096


def _blocked(
    fn, robot: RobotModel, q: ArrayLike, params: ArrayLike | None, covariates: object
) -> Array:
    check_instance(robot, RobotModel, "robot")
    qa = robot.check_axes(q)
    cov = check_covariates(covariates, qa.shape[0])
    if qa.shape[0] <= BLOCK:
        return fn(robot, qa, params, cov)
    return np.concatenate(
        [
            fn(robot, qa[k : k + BLOCK], params, {n: v[k : k + BLOCK] for n, v in cov.items()})
            for k in range(0, qa.shape[0], BLOCK)
        ]
    )


def _pose_only(fn, small, robot, q, params, covariates) -> Array:
    """``small(robot, q)`` for one or a few poses of a geometric model without a given
    parameter vector or covariates (:mod:`._fk_small`, None when it does not apply), else
    ``fn`` through :func:`_blocked`."""
    if params is None and covariates is None and isinstance(robot, RobotModel):
        if (fast := small(robot, q)) is not None:
            return fast
    return _blocked(fn, robot, q, params, covariates)


def _homogeneous(rotations: Array, origins: Array) -> Array:
    """(n, 4, 4) transforms from (n, 3, 3) rotations and (n, 3) origins."""
    out = np.zeros((origins.shape[0], 4, 4))
    out[:, :3, :3] = rotations
    out[:, :3, 3] = origins
    out[:, 3, 3] = 1.0
    return out


def flange_poses(
    robot: RobotModel,
    q: ArrayLike,
    params: ArrayLike | None = None,
    *,
    covariates: object = None,
) -> Array:
    """``flange2world`` per pose, shape (n_poses, 4, 4) [m]."""
    return _pose_only(_flange_poses, _fk_small.small_flange_poses, robot, q, params, covariates)


def _flange_poses(robot: RobotModel, q: Array, params: ArrayLike | None, cov: dict) -> Array:
    ch = _chain(robot, q, params, checked=True, covariates=cov, derivatives=False)
    return _homogeneous(ch.rotations[:, -1], ch.origins[:, -1])


def tcp_poses(
    robot: RobotModel,
    q: ArrayLike,
    params: ArrayLike | None = None,
    *,
    covariates: object = None,
) -> Array:
    """``tool2world`` per pose (flange orientation at the TCP), shape (n_poses, 4, 4) [m]."""
    return _pose_only(_tcp_poses, _fk_small.small_tcp_poses, robot, q, params, covariates)


def _tcp_poses(robot: RobotModel, q: Array, params: ArrayLike | None, cov: dict) -> Array:
    ch = _chain(robot, q, params, checked=True, covariates=cov, derivatives=False)
    return _homogeneous(ch.rotations[:, -1], ch.tcp)


def tcp_positions(
    robot: RobotModel,
    q: ArrayLike,
    params: ArrayLike | None = None,
    *,
    covariates: object = None,
) -> Array:
    """TCP positions in the world frame, shape (n_poses, 3) [m]."""
    return _pose_only(_tcp_positions, _fk_small.small_tcp_positions, robot, q, params, covariates)


def _tcp_positions(robot: RobotModel, q: Array, params: ArrayLike | None, cov: dict) -> Array:
    return np.ascontiguousarray(
        _chain(robot, q, params, checked=True, covariates=cov, derivatives=False).tcp
    )


def _cross_into(out: Array, a: Array, b: Array) -> None:
    """``out[:] = a × b`` for (n, 3) arrays; np.cross's general machinery (axis moves,
    broadcasting, a new array) costs more than the arithmetic on a block of poses."""
    np.multiply(a[:, 1], b[:, 2], out=out[:, 0])
    out[:, 0] -= a[:, 2] * b[:, 1]
    np.multiply(a[:, 2], b[:, 0], out=out[:, 1])
    out[:, 1] -= a[:, 0] * b[:, 2]
    np.multiply(a[:, 0], b[:, 1], out=out[:, 2])
    out[:, 2] -= a[:, 1] * b[:, 0]


def _joint_columns(
    robot: RobotModel, ch: _Chain, lin: Array | None = None, ang: Array | None = None
) -> tuple[Array, Array]:
    """Linear and angular columns per joint field, each (n, 3, n_joints, 5), written into
    ``lin`` / ``ang`` when given (zero-filled, ideally pose-last views as in _chain)."""
    p_tcp = ch.tcp
    n, nj = p_tcp.shape[0], robot.n_joints
    # pose-last storage behind pose-first views, as in _chain (contiguous runs of poses)
    if lin is None:
        lin = np.zeros((3, nj, _NF, n)).transpose(3, 0, 1, 2)
    if ang is None:
        ang = np.zeros((3, nj, _NF, n)).transpose(3, 0, 1, 2)
    ia, id_, ial, ith, ibe = range(_NF)
    for i in range(nj):
        r_prev, o_prev = ch.rotations[:, i], ch.origins[:, i]
        o_i, r_i = ch.origins[:, i + 1], ch.rotations[:, i + 1]
        if robot.convention == "dh":
            z_prev, x_int, y_i = r_prev[:, :, 2], ch.aux_axis[:, i], r_i[:, :, 1]
            _cross_into(lin[:, :, i, ith], z_prev, p_tcp - o_prev)
            lin[:, :, i, id_] = z_prev
            lin[:, :, i, ia] = x_int
            _cross_into(lin[:, :, i, ial], x_int, p_tcp - o_i)
            _cross_into(lin[:, :, i, ibe], y_i, p_tcp - o_i)
            ang[:, :, i, ith] = z_prev
            ang[:, :, i, ial] = x_int
            ang[:, :, i, ibe] = y_i
        else:
            x_prev, y_mid, z_i = r_prev[:, :, 0], ch.aux_axis[:, i], r_i[:, :, 2]
            _cross_into(lin[:, :, i, ial], x_prev, p_tcp - o_prev)
            lin[:, :, i, ia] = x_prev
            _cross_into(lin[:, :, i, ibe], y_mid, p_tcp - ch.aux_origin[:, i])
            _cross_into(lin[:, :, i, ith], z_i, p_tcp - o_i)
            lin[:, :, i, id_] = z_i
            ang[:, :, i, ial] = x_prev
            ang[:, :, i, ibe] = y_mid
            ang[:, :, i, ith] = z_i
    return lin, ang


def parameter_jacobian(
    robot: RobotModel,
    q: ArrayLike,
    params: ArrayLike | None = None,
    *,
    orientation: bool = False,
    covariates: object = None,
) -> Array:
    """∂(TCP position)/∂(parameters), shape (n_poses, 3, n_params) [m/m, m/rad].

    With ``orientation=True`` the result is (n_poses, 6, n_params): rows 3–5 are the
    flange's small-rotation vector (angular velocity) per unit parameter change.
    Columns follow :func:`robot_parameter_names`.
    """
    if getattr(robot, "convention", None) == "urdf":
        return urdf_parameter_jacobian(
            robot, q, params, orientation=orientation, covariates=covariates
        )
    ch = _chain(robot, q, params, covariates=covariates)
    n, nj = ch.tcp.shape[0], robot.n_joints
    rows = 6 if orientation else 3
    m = _NF * nj
    # pose-last like the chain, the joint columns written in place (views of jac_pl)
    jac_pl = np.zeros((rows, m + 9 + len(robot.terms), n))
    jac = jac_pl.transpose(2, 0, 1)
    lin = jac_pl[:3, :m].reshape(3, nj, _NF, n).transpose(3, 0, 1, 2)
    ang = jac_pl[3:, :m].reshape(3, nj, _NF, n).transpose(3, 0, 1, 2) if orientation else None
    _joint_columns(robot, ch, lin, ang)
    b = ch.params.base
    t = b[:3]
    jac[:, :3, m : m + 3] = np.eye(3)
    ez = np.array([0.0, 0.0, 1.0])
    rz = rot_z(b[5])
    ey_rot = rz @ np.array([0.0, 1.0, 0.0])
    ex_rot = rz @ rot_y(b[4]) @ np.array([1.0, 0.0, 0.0])
    rel = ch.tcp - t
    for k, axis in enumerate((ex_rot, ey_rot, ez)):  # rx, ry, rz
        _cross_into(jac[:, :3, m + 3 + k], np.broadcast_to(axis, rel.shape), rel)
        if orientation:
            jac[:, 3:, m + 3 + k] = axis
    jac[:, :3, m + 6 : m + 9] = ch.rotations[:, -1]
    if ch.effects:
        jac[:, :, m + 9 :] = term_parameter_columns(
            robot.convention, ch.rotations, ch.origins, ch.tcp, list(ch.effects),
            len(robot.terms), orientation, ch.aux_axis,
        )  # fmt: skip
        geo = term_geometry_columns(
            robot.convention, ch.rotations, ch.origins, ch.tcp, list(ch.effects), m + 9,
            orientation, ch.aux_axis,
        )  # fmt: skip
        if geo is not None:
            jac[:, :, : m + 9] += geo
    return jac


def axis_jacobian(
    robot: RobotModel,
    q: ArrayLike,
    params: ArrayLike | None = None,
    *,
    orientation: bool = False,
    covariates: object = None,
) -> Array:
    """∂(TCP position)/∂(axes), shape (n_poses, 3, n_axes); with ``orientation=True``
    (n_poses, 6, n_axes), rows 3–5 the flange angular velocity per unit axis rate."""
    if getattr(robot, "convention", None) == "urdf":
        return urdf_axis_jacobian(robot, q, params, orientation=orientation, covariates=covariates)
    if params is None and covariates is None and isinstance(robot, RobotModel):
        if (fast := _fk_small.small_axis_jacobian(robot, q, orientation)) is not None:
            return fast  # one or a few poses
    ch = _chain(robot, q, params, covariates=covariates)
    lin, ang = _joint_columns(robot, ch)
    prismatic = np.array([jt.kind == "prismatic" for jt in robot.joints])
    field = np.where(prismatic, 1, 3)  # d for prismatic, theta for revolute
    idx = np.arange(robot.n_joints)
    per_joint_lin = lin[:, :, idx, field]  # (n, 3, nj)
    c = robot.coupling_matrix  # (nj, na)
    out = per_joint_lin @ c
    if orientation:
        per_joint_ang = ang[:, :, idx, field]
        out = np.concatenate([out, per_joint_ang @ c], axis=1)
    if ch.effects:
        out = out + term_axis_columns(
            robot.convention, ch.rotations, ch.origins, ch.tcp, list(ch.effects),
            robot.n_axes, orientation, ch.aux_axis,
        )  # fmt: skip
    return out
