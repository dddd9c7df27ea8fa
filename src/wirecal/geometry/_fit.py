"""Least-squares fits of lines, planes and circles to 3D points.

Each fit takes points of shape ``(n_points, 3)`` in one frame (any length unit; SI metres
in wirecal) and returns a frozen result with the fitted elements expressed in that same
frame, the per-point residuals and their RMS. Degenerate data (all points equal, collinear
points for a plane or circle) raise :class:`~wirecal._errors.DataError` rather than
returning an arbitrary answer.

Methods
-------
* line: centroid plus the first right singular vector of the centred points (total least
  squares: minimises the sum of squared orthogonal distances);
* plane: centroid plus the last right singular vector (total least squares);
* circle in 3D: plane fit, then in that plane the algebraic (Kåsa) fit
  ``x² + y² = 2 a x + 2 b y + c`` as the start of a Gauss–Newton geometric fit that
  minimises ``Σ (|p_i − m| − R)²``. The two stages decouple to first order for isotropic
  noise (out-of-plane noise moves only the plane, in-plane noise only the circle).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.geometry._checks import check_int, check_points, check_scalar

Array = NDArray[np.float64]

#: Relative singular-value threshold below which point sets count as degenerate.
DEGENERACY_TOL = 1e-9


@dataclass(frozen=True)
class LineFit:
    """A fitted 3D line ``point + s * direction``.

    Attributes
    ----------
    point : ndarray, shape (3,) — centroid of the points, on the line
    direction : ndarray, shape (3,) — unit direction (sign: larger projection of the last
        point than of the first)
    residuals : ndarray, shape (n_points,) — orthogonal distance of each point to the line
    rms : float — root mean square of ``residuals``
    """

    point: Array
    direction: Array
    residuals: Array
    rms: float


@dataclass(frozen=True)
class PlaneFit:
    """A fitted plane ``{x : (x − point) · normal = 0}``.

    Attributes
    ----------
    point : ndarray, shape (3,) — centroid of the points, on the plane
    normal : ndarray, shape (3,) — unit normal (sign: right-handed with the first two
        principal directions, i.e. arbitrary but deterministic)
    residuals : ndarray, shape (n_points,) — signed distance ``(p − point) · normal``
    rms : float
    """

    point: Array
    normal: Array
    residuals: Array
    rms: float


@dataclass(frozen=True)
class CircleFit:
    """A fitted circle in 3D.

    Attributes
    ----------
    centre : ndarray, shape (3,)
    normal : ndarray, shape (3,) — unit normal of the circle's plane; oriented so that the
        points, in the order given, turn counter-clockwise about it (right-hand rule)
    radius : float
    residuals : ndarray, shape (n_points,) — distance of each point to the circle
        ``sqrt(h² + (ρ − R)²)`` with h the out-of-plane offset and ρ the in-plane radius
    radial_residuals : ndarray, shape (n_points,) — in-plane ``ρ − R`` (signed)
    plane_residuals : ndarray, shape (n_points,) — out-of-plane ``h`` (signed)
    rms : float — RMS of ``residuals``
    iterations : int — Gauss–Newton iterations of the geometric stage
    """

    centre: Array
    normal: Array
    radius: float
    residuals: Array
    radial_residuals: Array
    plane_residuals: Array
    rms: float
    iterations: int


def _rms(r: Array) -> float:
    return float(np.sqrt(np.mean(r**2)))


def _principal_axes(p: Array, name: str) -> tuple[Array, Array, Array]:
    centroid = p.mean(axis=0)
    _, s, vt = np.linalg.svd(p - centroid, full_matrices=False)
    if s[0] <= 0.0 or s[0] <= DEGENERACY_TOL * max(1.0, float(np.abs(p).max())):
        raise DataError(f"{name}: all {len(p)} points coincide; a fit needs distinct points")
    return centroid, s, vt


def fit_line(points: ArrayLike) -> LineFit:
    """Total-least-squares line through points.

    Parameters
    ----------
    points : array_like, shape (n_points, 3), n_points >= 2 — in any frame [m]

    Returns
    -------
    LineFit
        In the frame of ``points``.
    """
    p = check_points(points, "points", 2)
    centroid, _, vt = _principal_axes(p, "points")
    direction = vt[0]
    if (p[-1] - p[0]) @ direction < 0:
        direction = -direction
    rel = p - centroid
    perp = rel - np.outer(rel @ direction, direction)
    res = np.linalg.norm(perp, axis=1)
    return LineFit(centroid, direction, res, _rms(res))


def fit_plane(points: ArrayLike) -> PlaneFit:
    """Total-least-squares plane through points.

    Parameters
    ----------
    points : array_like, shape (n_points, 3), n_points >= 3 — in any frame [m]

    Raises
    ------
    DataError
        Fewer than 3 points, coincident or collinear points.
    """
    p = check_points(points, "points", 3)
    centroid, s, vt = _principal_axes(p, "points")
    if s[1] <= DEGENERACY_TOL * s[0]:
        raise DataError(
            f"points: the {len(p)} points are collinear (singular values {s[0]:.3g}, "
            f"{s[1]:.3g}); a plane needs points spread in two directions"
        )
    normal = np.cross(vt[0], vt[1])
    res = (p - centroid) @ normal
    return PlaneFit(centroid, normal, res, _rms(res))


def fit_circle(points: ArrayLike, *, max_iter: int = 50, tol: float = 1e-13) -> CircleFit:
    """Circle through 3D points: plane fit, then algebraic + geometric fit in the plane.

    Parameters
    ----------
    points : array_like, shape (n_points, 3), n_points >= 3
        Points on (or near) a circle, e.g. a tool point while one robot axis turns [m].
    max_iter : int
        Maximum Gauss–Newton iterations of the geometric stage.
    tol : float
        Stop when the Gauss–Newton step is below ``tol`` times the radius.

    Returns
    -------
    CircleFit
        In the frame of ``points``; the normal follows the right-hand rule with the order of
        the points (so a sweep with increasing axis angle gives the axis direction).

    Raises
    ------
    DataError
        Fewer than 3 points, coincident or collinear points.
    """
    p = check_points(points, "points", 3)
    max_iter = check_int(max_iter, "max_iter", lo=1)
    tol = check_scalar(tol, "tol", lo=0.0)
    plane = fit_plane(p)
    centroid, normal = plane.point, plane.normal
    # In-plane orthonormal basis (u, v) with u × v = normal.
    u = p[np.argmax(np.linalg.norm(p - centroid, axis=1))] - centroid
    u = u - (u @ normal) * normal
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    rel = p - centroid
    x, y = rel @ u, rel @ v
    # Kåsa: x² + y² = 2 a x + 2 b y + c, linear in (a, b, c).
    design = np.column_stack([2 * x, 2 * y, np.ones_like(x)])
    sol, *_ = np.linalg.lstsq(design, x**2 + y**2, rcond=None)
    a, b = sol[0], sol[1]
    radius = float(np.sqrt(max(sol[2] + a**2 + b**2, 0.0)))
    scale = float(np.sqrt(np.mean(x**2 + y**2)))
    if not np.isfinite(radius) or radius > 1e6 * scale:
        raise DataError(
            f"points: the {len(p)} points lie on a line within noise; no circle can be fitted"
        )
    it = 0
    for _ in range(max_iter):
        it += 1
        dx, dy = x - a, y - b
        rho = np.hypot(dx, dy)
        if np.any(rho == 0.0):
            raise DataError("points: a point lies at the circle centre; the fit is degenerate")
        r = rho - radius
        jac = np.column_stack([-dx / rho, -dy / rho, -np.ones_like(rho)])
        step, *_ = np.linalg.lstsq(jac, -r, rcond=None)
        a, b, radius = a + step[0], b + step[1], radius + step[2]
        if np.linalg.norm(step) <= tol * max(abs(radius), scale):
            break
    centre = centroid + a * u + b * v
    dx, dy = x - a, y - b
    radial = np.hypot(dx, dy) - radius
    h = plane.residuals
    # Orient the normal with the turning sense of the points in the given order.
    turn = np.sum(dx[:-1] * dy[1:] - dy[:-1] * dx[1:])
    if turn < 0:
        normal, h = -normal, -h
    res = np.hypot(h, radial)
    return CircleFit(centre, normal, float(radius), res, radial, h, _rms(res), it)


__all__ = [
    "DEGENERACY_TOL",
    "CircleFit",
    "LineFit",
    "PlaneFit",
    "fit_circle",
    "fit_line",
    "fit_plane",
]
