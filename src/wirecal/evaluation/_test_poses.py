"""ISO 9283 test poses: the cube in the workspace and the points P1 … P5 on its diagonal plane.

ISO 9283:1998 §6.8 (GB/T 12642-2013 the same): a cube of maximum volume, edges parallel to
the base frame, inside the part of the workspace most used; the test poses lie on one of its
diagonal planes, P1 at the cube centre and P2 … P5 on the diagonals of that plane at 10 % of
the diagonal length from the corners (§6.8.3). Poses are run in the order P1 → P5, cycle
after cycle (30 cycles for pose accuracy and repeatability, §7.2).

The diagonal plane used here contains the cube corners C1 = c + h(−1, −1, −1),
C2 = c + h(−1, +1, −1), C3 = c + h(+1, +1, +1), C4 = c + h(+1, −1, +1) (h = half edge): it holds
the y direction and rises along x. With the point P_k at 10 % of the space diagonal of length
√3·L from corner C: ``P = C + 0.1 (C_opposite − C) = C + 0.2 (c − C)``.

The search: sample the reachable workspace by forward kinematics of random axis values
within the limits, then try cubes around sampled centres, growing each by bisection on the
edge length, and accept a cube when all its check points (the 3 × 3 × 3 grid of corners,
edge midpoints, face centres and centre, or a finer grid, plus P2 … P5) are reached by
:func:`wirecal.kinematics.ik_numeric` within the axis limits, started from the nearest
workspace sample. The best cube is refined by a local search of its centre. The result is
the largest cube this search finds, not a certified maximum (the reachable set need not be
convex).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from wirecal._errors import DataError
from wirecal.evaluation._checks import as_robot
from wirecal.geometry import check_int, check_scalar
from wirecal.kinematics import RobotModel, axis_jacobian, ik_numeric, tcp_positions

Array = NDArray[np.float64]

# Corners of the diagonal plane (unit cube, half edge 1) and the 3 × 3 × 3 check grid.
_PLANE_CORNERS = np.array([[-1, -1, -1], [-1, 1, -1], [1, 1, 1], [1, -1, 1]], dtype=float)
POSE_NAMES: tuple[str, ...] = ("P1", "P2", "P3", "P4", "P5")


def _grid(n: int) -> Array:
    """n × n × n grid on the unit cube [−1, 1]³ (n = 3: corners, edge midpoints, face
    centres and centre), shape (n³, 3)."""
    g = np.linspace(-1.0, 1.0, n)
    return np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)


_CORNERS = _grid(2)
# Pattern-search moves of the cube centre: the 6 axis directions and the 8 diagonals.
_MOVES = np.vstack([np.eye(3), -np.eye(3), _CORNERS])


def iso_pose_offsets() -> Array:
    """P1 … P5 relative to the cube centre for half edge 1, shape (5, 3).

    ``P1 = 0``; ``P_{k+1} = 0.8 C_k`` for the plane corners C_k (10 % of the diagonal from
    the corner means 80 % of the way from the centre to the corner).
    """
    return np.vstack([np.zeros(3), 0.8 * _PLANE_CORNERS])


@dataclass(frozen=True)
class IsoCube:
    """The ISO 9283 cube and its test poses, in the robot base frame.

    Attributes
    ----------
    centre : ndarray, shape (3,) [m]
    edge : float — cube edge length L [m]
    corners : ndarray, shape (8, 3) — cube corners [m]
    plane_corners : ndarray, shape (4, 3) — C1 … C4 of the diagonal plane [m]
    positions : ndarray, shape (5, 3) — P1 … P5 [m]
    q : ndarray, shape (5, n_axes) — axis values reaching P1 … P5 [rad or m]
    names : tuple of str — ("P1", …, "P5")
    """

    centre: Array
    edge: float
    corners: Array
    plane_corners: Array
    positions: Array
    q: Array
    names: tuple[str, ...] = POSE_NAMES


@dataclass(frozen=True)
class CycleProgram:
    """Axis values for a robot program running P1 → P5 for n cycles.

    Attributes
    ----------
    q : ndarray, shape (n_cycles * 5, n_axes) — row ``5 j + k`` is pose k in cycle j
    pose : ndarray of int, shape (n_cycles * 5,) — 0 … 4 (P1 … P5)
    cycle : ndarray of int, shape (n_cycles * 5,) — 0 … n_cycles − 1
    names : tuple of str — pose names indexed by ``pose``
    """

    q: Array
    pose: NDArray[np.int_]
    cycle: NDArray[np.int_]
    names: tuple[str, ...]


def cycle_program(cube: IsoCube, n_cycles: int = 30) -> CycleProgram:
    """Repeat P1 … P5 of ``cube`` for ``n_cycles`` cycles (ISO 9283 §7.2: 30)."""
    if not isinstance(cube, IsoCube):
        raise DataError(f"cube: expected an IsoCube (from iso_cube), got {type(cube).__name__}")
    n_cycles = check_int(n_cycles, "n_cycles", lo=1)
    n = len(cube.names)
    return CycleProgram(
        np.tile(cube.q, (n_cycles, 1)),
        np.tile(np.arange(n), n_cycles),
        np.repeat(np.arange(n_cycles), n),
        cube.names,
    )


def _check_points_of(centres: Array, half: Array, offsets: Array) -> Array:
    """Check points of cubes, shape (n_cubes, n_offsets, 3)."""
    return centres[:, None, :] + half[:, None, None] * offsets[None]


class _Reach:
    """Reachability oracle: IK within limits, started from the nearest workspace sample."""

    def __init__(
        self,
        robot: RobotModel,
        q_samples: Array,
        p_samples: Array,
        tol: float,
        n_grid: int,
        free: NDArray[np.bool_],
    ):
        self.robot, self.q_samples, self.tol = robot, q_samples, tol
        self.free = free
        # Started from a nearby sample, a reachable target converges in a few steps; a
        # cap keeps unreachable ones from spending the full default budget.
        self.max_iter = 30
        self.tree = cKDTree(p_samples)
        self.offsets = np.vstack([_grid(n_grid), 0.8 * _PLANE_CORNERS])

    def solve(self, targets: Array) -> tuple[NDArray[np.bool_], Array]:
        flat = targets.reshape(-1, 3)
        _, idx = self.tree.query(flat)
        res = ik_numeric(
            self.robot, flat, q0=self.q_samples[idx], tol=self.tol, max_iter=self.max_iter
        )
        ok = res.success.reshape(targets.shape[:-1])
        q = res.q.copy()
        q[:, self.free] = self.q_samples[0, self.free]  # roundoff of the damped steps
        return ok, q.reshape((*targets.shape[:-1], self.robot.n_axes))

    def cubes_ok(self, centres: Array, half: Array) -> NDArray[np.bool_]:
        # Corners fail first on most cubes that are too large: check them alone, then the
        # remaining points only on the cubes whose corners pass.
        ok, _ = self.solve(_check_points_of(centres, half, _CORNERS))
        result = np.asarray(ok.all(axis=1), dtype=bool)
        if result.any():
            ok_rest, _ = self.solve(_check_points_of(centres[result], half[result], self.offsets))
            result[result] = ok_rest.all(axis=1)
        return result


def _grow(reach: _Reach, centres: Array, lo: Array, hi: Array, steps: int) -> Array:
    """Bisect the half edge of each cube between ``lo`` (feasible) and ``hi``."""
    lo, hi = lo.copy(), hi.copy()
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        ok = reach.cubes_ok(centres, mid)
        lo = np.where(ok, mid, lo)
        hi = np.where(ok, hi, mid)
    return lo


def iso_cube(
    robot: RobotModel,
    *,
    n_samples: int = 4000,
    n_centres: int = 48,
    n_starts: int = 3,
    n_refine: int = 16,
    n_grid: int = 3,
    rng: np.random.Generator | None = None,
    tol: float = 1e-9,
) -> IsoCube:
    """Largest axis-aligned cube found in the reachable workspace, with P1 … P5 and their axes.

    Parameters
    ----------
    robot : RobotModel
        Finite limits on every axis are required (they bound the workspace sample).
    n_samples : int
        Random axis configurations sampled within the limits for the workspace cloud.
    n_centres : int
        Candidate cube centres (random workspace samples) grown by bisection.
    n_starts : int
        The largest cubes of the first stage that are refined by local search.
    n_refine : int
        Rounds of local search that move a centre and grow the cube.
    n_grid : int
        Check points per cube edge (>= 2); the ``n_grid³`` grid plus P2 … P5 must all be
        reachable. 3 (corners, edge midpoints, face centres, centre) is the minimum ISO 9283
        asks for; more points guard against workspace holes between them.
    rng : numpy.random.Generator, optional
        Source of the random samples (``np.random.default_rng()`` when omitted).
    tol : float
        IK position tolerance [m].

    Returns
    -------
    IsoCube
        In the robot's world (base) frame; ``q`` from :func:`ik_numeric` within the limits.
        Axes that do not move the TCP are left at the middle of their limits.

    Raises
    ------
    DataError
        Arguments of the wrong type or range, infinite axis limits, or no cube could be
        placed in the sampled workspace.
    """
    robot = as_robot(robot, "robot")
    n_grid = check_int(n_grid, "n_grid (check points per edge, 2 = the corners)", lo=2)
    n_samples = check_int(n_samples, "n_samples", lo=1)
    n_centres = check_int(n_centres, "n_centres", lo=1)
    n_starts = check_int(n_starts, "n_starts", lo=1)
    n_refine = check_int(n_refine, "n_refine", lo=0)
    tol = check_scalar(tol, "tol", lo=0.0, lo_open=True)
    if rng is not None and not isinstance(rng, np.random.Generator):
        raise DataError(f"rng: expected a numpy.random.Generator, got {type(rng).__name__}")
    rng = np.random.default_rng() if rng is None else rng
    lim = robot.limits
    if not np.all(np.isfinite(lim)):
        bad = [robot.axis_names[k] for k in np.flatnonzero(~np.all(np.isfinite(lim), axis=1))]
        raise DataError(f"robot {robot.name!r}: axes {bad} need finite limits to sample")
    q_s = lim[:, 0] + (lim[:, 1] - lim[:, 0]) * rng.random((n_samples, robot.n_axes))
    # Axes that do not move the TCP (the SE4300 flange turn with the tool on its axis) stay
    # at the middle of their limits, so the program gets a definite value for them.
    free = np.all(np.abs(axis_jacobian(robot, q_s[:50])) < 1e-12, axis=(0, 1))
    q_s[:, free] = lim[free].mean(axis=1)
    p_s = tcp_positions(robot, q_s)
    reach = _Reach(robot, q_s, p_s, tol, n_grid, free)
    span = float(np.max(np.ptp(p_s, axis=0)))
    # Candidates: samples nearest to the cloud's centroid first, then random ones.
    d_centroid = np.linalg.norm(p_s - p_s.mean(axis=0), axis=1)
    pick = np.unique(
        np.concatenate(
            [np.argsort(d_centroid)[: n_centres // 2], rng.choice(n_samples, n_centres, False)]
        )
    )[:n_centres]
    centres = p_s[pick]
    zero = np.zeros(len(centres))
    half = _grow(reach, centres, zero, np.full(len(centres), 0.5 * span), 11)
    if not np.any(half > 0):
        raise DataError(f"robot {robot.name!r}: no cube fits the sampled workspace")
    # Local search from the best few: move the centre by a shrinking fraction of the half
    # edge, grow the moved cubes, keep the largest (a cube at its largest touches the
    # workspace boundary, so only a moved centre lets it grow further).
    results = []
    for k in np.argsort(half)[::-1][:n_starts]:
        c_best, h_best = centres[k], float(half[k])
        if h_best <= 0:
            continue
        step = 0.3 * h_best
        for _ in range(n_refine):
            dirs = np.vstack([_MOVES, rng.normal(size=(8, 3))])
            dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
            trial = c_best + step * dirs
            ok = reach.cubes_ok(trial, np.full(len(trial), h_best))
            if not ok.any():
                step *= 0.6
                continue
            trial = trial[ok]
            grown = _grow(
                reach, trial, np.full(len(trial), h_best), np.full(len(trial), 1.25 * h_best), 6
            )
            j = int(np.argmax(grown))
            if grown[j] > h_best * (1 + 1e-4):
                c_best, h_best = trial[j], float(grown[j])
            else:
                step *= 0.6
        results.append((h_best, c_best))
    h_best, c_best = max(results, key=lambda hc: hc[0])
    corners = c_best + h_best * _CORNERS
    positions = c_best + h_best * iso_pose_offsets()
    ok, q = reach.solve(positions[None])
    if not ok.all():  # pragma: no cover - the cube was accepted with these very points
        raise DataError(f"robot {robot.name!r}: IK failed on the accepted cube")
    return IsoCube(
        centre=c_best,
        edge=2.0 * h_best,
        corners=corners,
        plane_corners=c_best + h_best * _PLANE_CORNERS,
        positions=positions,
        q=q[0],
    )


__all__ = ["POSE_NAMES", "CycleProgram", "IsoCube", "cycle_program", "iso_cube", "iso_pose_offsets"]
