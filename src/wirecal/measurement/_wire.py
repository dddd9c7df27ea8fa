"""One draw wire over a swivelling pulley: reading and analytic gradients (DESIGN.md §4).

Geometry
--------
The wire arrives at the pulley along a fixed swivel axis through the reference point ``A``
(the lower tangent point of wire and pulley, the measurement reference) with unit direction
``u`` (the direction the wire travels). The pulley turns about that axis so that its plane
contains the target ``P``. In that plane, with ``d = P − A``::

    s = d·u                     t = |d − s u| ≥ 0         e = (d − s u) / t
    centre C = A + r e          (distance r from A, perpendicular to u, toward P)
    h = t − r                   D = √(s² + h²) = |P − C|
    ψ = atan2(h, s)             φ = ψ + asin(r / D)  in [0, 2π)   (wrap angle)
    l = offset + scale · (r φ + √(D² − r²))

``r φ`` is the arc wrapped on the pulley, ``√(D² − r²)`` the free tangent from the leaving
point B to P. With r = 0 the reading is ``offset + scale·|P − A|``. On the axis in front of
the pulley (t = 0, s > 0) the wire does not wrap (φ = 0) and the reading is the distance s.
Exactly above the pulley centre (s = 0) φ = π/2 + asin(r/D).

Gradients
---------
With ``(cos φ, sin φ) = ((L s − r h)/D², (r s + L h)/D²)``, ``L = √(D² − r²)``, the raw
length satisfies ``∂l/∂s = cos φ`` and ``∂l/∂h = sin φ`` (the arc and tangent terms combine),
so the gradient with respect to the target is the unit wire direction at P::

    ∂l/∂P = scale · (cos φ u + sin φ e)
    ∂l/∂A = −∂l/∂P,  ∂l/∂offset = 1,  ∂l/∂scale = r φ + L,
    ∂l/∂r = scale · (φ − sin φ)                 (A fixed, the centre moves)
    ∂l/∂u · δu = scale · (t cos φ − s sin φ) e·δu    (δu ⊥ u)

The axis is parametrised by azimuth and elevation in the rig frame,
``u = (cos el cos az, cos el sin az, sin el)``; at el = ±90° the azimuth has no effect and its
gradient is zero. None of the gradients divide by L or t, so they stay finite on the pulley
rim (D = r) and on the axis.

On-axis targets (t = 0): the pulley plane is undefined. We take ``e`` as the unit vector
perpendicular to u closest to the rig's +z axis (or +x when u is nearly vertical). In front
of the pulley (s > 0) sin φ = 0 there, so the reading and every gradient are independent of
that choice and the reading is smooth. Behind the pulley on its axis (s < 0) the reading has
a cone singularity; the gradient returned is the one-sided gradient for that plane (finite).

Equivalence with the paper (Luo et al. 2017, eq. (1)–(2))
---------------------------------------------------------
The paper's 3-wire system puts wire 1 at ``A = (−a, 0, 0)`` with the swivel axis on the line
OA, the wire travelling outward (u = (−1, 0, 0)) and R the pulley centre in the plane OAP at
distance r from A. It writes ``l = l_PB + r (2π − α − β − δ)`` with ``l_PB = √(l_PR² − r²)``,
``α = ∠A R O = atan(a/r)``, ``δ = ∠B R P = acos(r/l_PR)``, ``β = ∠O R P`` from the law of
cosines in triangle ORP, ``l_PR² = l_PO² + l_OR² − 2 l_PO l_OR cos θ``,
``θ = ∠ROP = acos(−X/l_OP) − atan(r/a)`` and ``l_OR = √(a² + r²)``. The angles
α, β, δ are consecutive around R from RA to RB, so the arc from A to B on the other side is
2π − α − β − δ = φ, and l_PR = D: the two formulas agree. The printed β has a typo: its last
numerator term must be ``l_OP² = X² + Y² + Z²``, not ``√(X² + Y² + Z²)``, i.e.
``β = acos((l_PR² + a² + r² − l_OP²) / (2 l_PR √(a² + r²)))``. The unit tests implement the
paper's formula (with β corrected) and compare it to :func:`wire_reading` over a grid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError, ModelError
from wirecal.geometry import (
    check_array,
    check_instance,
    check_points,
    check_scalar,
    check_vector,
)

Array = NDArray[np.float64]

#: Order of a wire's own parameters in Jacobians and parameter names (``w1.anchor.x`` …).
WIRE_FIELDS: tuple[str, ...] = (
    "anchor.x",
    "anchor.y",
    "anchor.z",
    "offset",
    "scale",
    "axis.az",
    "axis.el",
    "radius",
)

# Wrap angles this far below 0 are rounding at the tangent line in front of the pulley, where
# the exact wrap is 0; truly negative ψ + asin(r/D) means the wire wraps past π (add 2π).
_WRAP_ROUNDING = 1e-9


def axis_from_angles(az: ArrayLike, el: ArrayLike) -> Array:
    """Unit axis ``(cos el cos az, cos el sin az, sin el)``, shape ``az.shape + (3,)`` [rad]."""
    az_, el_ = check_array(az, "az", unit="rad"), check_array(el, "el", unit="rad")
    try:
        np.broadcast_shapes(az_.shape, el_.shape)
    except ValueError:
        raise DataError(f"az {az_.shape} and el {el_.shape}: shapes do not broadcast") from None
    ce = np.cos(el_)
    return np.stack([ce * np.cos(az_), ce * np.sin(az_), np.sin(el_)], axis=-1)


def angles_from_axis(axis: ArrayLike) -> tuple[Array, Array]:
    """Azimuth and elevation [rad] of unit axes ``(..., 3)`` (inverse of axis_from_angles)."""
    u = check_array(axis, "axis")
    if u.ndim < 1 or u.shape[-1] != 3:
        raise DataError(f"axis: expected unit vectors of shape (..., 3), got shape {u.shape}")
    return np.arctan2(u[..., 1], u[..., 0]), np.arcsin(np.clip(u[..., 2], -1.0, 1.0))


@dataclass(frozen=True)
class Wire:
    """One wire over a swivelling pulley, in the rig frame (SI units).

    Attributes
    ----------
    name : str
        Wire (routing) name, used in parameter names (``w1.offset``) and CSV columns.
    anchor : tuple of 3 float
        Reference point A, the lower tangent point on the swivel axis [m, rig frame].
    axis : tuple of 3 float
        Direction the wire travels along the swivel axis; normalised on construction.
    radius : float
        Pulley radius r [m]; 0 means an ideal eyelet at A.
    offset : float
        Reading with the wire end at A [m].
    scale : float
        Reading per metre of wire (1 for a perfect sensor).
    sensor : str
        Physical sensor carrying this routing; routings of one sensor (S3) are read one at a
        time. Defaults to ``name``.
    """

    name: str
    anchor: tuple[float, float, float]
    axis: tuple[float, float, float]
    radius: float = 0.0
    offset: float = 0.0
    scale: float = 1.0
    sensor: str = ""

    def __post_init__(self) -> None:
        label = f"wire {self.name!r}"
        anchor = check_vector(self.anchor, f"{label}: anchor", 3, unit="m", error=ModelError)
        axis = check_vector(self.axis, f"{label}: axis", 3, error=ModelError)
        norm = float(np.linalg.norm(axis))
        if norm < 1e-12:
            raise ModelError(f"wire {self.name!r}: axis has zero length, got {axis.tolist()}")
        for field in ("radius", "offset", "scale"):
            value = check_scalar(getattr(self, field), f"{label}: {field}", error=ModelError)
            object.__setattr__(self, field, value)
        if self.radius < 0:
            raise ModelError(f"wire {self.name!r}: radius must be >= 0 m, got {self.radius}")
        if self.scale <= 0:
            raise ModelError(f"wire {self.name!r}: scale must be > 0, got {self.scale}")
        object.__setattr__(self, "anchor", tuple(float(v) for v in anchor))
        object.__setattr__(self, "axis", tuple(float(v) for v in axis / norm))
        for field in ("radius", "offset", "scale"):
            object.__setattr__(self, field, float(getattr(self, field)))
        object.__setattr__(self, "sensor", str(self.sensor or self.name))

    @property
    def az(self) -> float:
        """Azimuth of the axis in the rig frame [rad]."""
        return float(angles_from_axis(self.axis)[0])

    @property
    def el(self) -> float:
        """Elevation of the axis in the rig frame [rad]."""
        return float(angles_from_axis(self.axis)[1])

    def parameter_values(self) -> Array:
        """Values in the order of :data:`WIRE_FIELDS` (SI), shape (8,)."""
        return np.array([*self.anchor, self.offset, self.scale, self.az, self.el, self.radius])

    def with_parameters(self, values: ArrayLike) -> Wire:
        """A copy with the 8 parameters of :data:`WIRE_FIELDS` replaced."""
        v = check_vector(values, f"wire {self.name!r}: parameter values", len(WIRE_FIELDS))
        return self._with_finite(v)

    def _with_finite(self, v: Array) -> Wire:
        """:meth:`with_parameters` of 8 finite values (checked by the caller): the fields
        exactly as ``__post_init__`` sets them, its checks of the fields that do not
        change (name, sensor) not run again. A fit builds the rig at every evaluation."""
        axis = axis_from_angles(v[5], v[6])
        norm = float(np.linalg.norm(axis))
        radius, scale = float(v[7]), float(v[4])
        if norm < 1e-12:
            raise ModelError(f"wire {self.name!r}: axis has zero length, got {axis.tolist()}")
        if radius < 0:
            raise ModelError(f"wire {self.name!r}: radius must be >= 0 m, got {radius}")
        if scale <= 0:
            raise ModelError(f"wire {self.name!r}: scale must be > 0, got {scale}")
        new = object.__new__(type(self))
        new.__dict__.update(
            self.__dict__,
            anchor=tuple(float(x) for x in v[:3]),
            axis=tuple(float(x) for x in axis / norm),
            radius=radius,
            offset=float(v[3]),
            scale=scale,
        )
        return new


class WireEval(NamedTuple):
    """Raw evaluation of k wires at n points (all arrays ``(n, k, …)``, SI)."""

    reading: Array  # (n, k) [m]
    direction: Array  # (n, k, 3) unit wire direction at P = ∂raw/∂P
    raw: Array  # (n, k) r φ + L [m]
    wrap: Array  # (n, k) φ [rad]
    s: Array  # (n, k)
    t: Array  # (n, k)
    e: Array  # (n, k, 3)
    inside: NDArray[np.bool_]  # (n, k) target inside the pulley (D < r) or at A when r = 0


def _perpendicular_default(u: Array) -> Array:
    """Unit vectors ⊥ u nearest to +z (or +x for nearly vertical u), shape like u."""
    ref = np.where(np.abs(u[..., 2:3]) < 0.9, [0.0, 0.0, 1.0], [1.0, 0.0, 0.0])
    v = ref - np.sum(ref * u, axis=-1, keepdims=True) * u
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def evaluate_wires(
    points: ArrayLike,
    anchors: ArrayLike,
    axes: ArrayLike,
    radii: ArrayLike,
    offsets: ArrayLike,
    scales: ArrayLike,
) -> WireEval:
    """Evaluate k wires at n points without raising (vectorised core).

    Parameters
    ----------
    points : array_like, shape (n, 3) — targets in the rig frame [m]
    anchors, axes : array_like, shape (k, 3) — reference points [m] and unit axes
    radii, offsets, scales : array_like, shape (k,)

    Returns
    -------
    WireEval
        Targets inside a pulley are flagged in ``inside`` (their tangent length is clipped
        to 0 so that solvers can step out again).

    Raises
    ------
    DataError
        Arguments of the wrong type or shape, or not finite (checked in O(n k)).
    """
    pts = check_points(points, min_points=0)
    a = check_array(anchors, "anchors", ("k", 3), unit="m")
    k = a.shape[0]
    u = check_array(axes, "axes", (k, 3))
    r = check_array(radii, "radii", (k,), unit="m")
    off = check_array(offsets, "offsets", (k,), unit="m")
    sc = check_array(scales, "scales", (k,))
    return wires_at(pts, a, u, r, off, sc)


def wires_at(pts: Array, a: Array, u: Array, r: Array, off: Array, sc: Array) -> WireEval:
    """:func:`evaluate_wires` of float arrays known to be finite and of the right shapes
    (a rig's own, at checked points): the arithmetic without the argument checks."""
    p, a, u, r = pts[:, None, :], a[None], u[None], r[None]
    d = p - a
    s = np.sum(d * u, axis=-1)
    w = d - s[..., None] * u
    t = np.linalg.norm(w, axis=-1)
    on_axis = t <= 0.0
    e = w  # the default direction only where a point lies on a pulley's axis
    if on_axis.any():
        e = np.where(on_axis[..., None], _perpendicular_default(np.broadcast_to(u, w.shape)), w)
    e = e / np.where(on_axis, 1.0, t)[..., None]
    h = t - r
    dist = np.hypot(s, h)
    inside = (dist < r) | (dist <= 0.0)
    safe = np.where(dist > 0.0, dist, 1.0)
    tangent = np.sqrt(np.maximum(dist**2 - r**2, 0.0))
    wrap = np.arctan2(h, s) + np.arcsin(np.clip(r / safe, 0.0, 1.0))
    wrap = np.where(wrap < -_WRAP_ROUNDING, wrap + 2.0 * np.pi, np.maximum(wrap, 0.0))
    raw = r * wrap + tangent
    cos_phi = (tangent * s - r * h) / safe**2
    sin_phi = (r * s + tangent * h) / safe**2
    direction = cos_phi[..., None] * u + sin_phi[..., None] * e
    reading = off[None] + sc[None] * raw
    return WireEval(reading, direction, raw, wrap, s, t, e, inside)


def wire_parameter_gradients(ev: WireEval, axes: ArrayLike, scales: ArrayLike) -> Array:
    """∂reading/∂(wire parameters) in the order of :data:`WIRE_FIELDS`, shape (n, k, 8)."""
    u = np.asarray(axes, dtype=float)
    sc = np.asarray(scales, dtype=float)[None]
    az, el = angles_from_axis(u)
    du_daz = np.stack([-np.cos(el) * np.sin(az), np.cos(el) * np.cos(az), 0.0 * az], axis=-1)
    du_del = np.stack([-np.sin(el) * np.cos(az), -np.sin(el) * np.sin(az), np.cos(el)], axis=-1)
    sin_phi = np.sum(ev.direction * ev.e, axis=-1)
    cos_phi = np.sum(ev.direction * u[None], axis=-1)
    lever = ev.t * cos_phi - ev.s * sin_phi
    out = np.empty((*ev.reading.shape, len(WIRE_FIELDS)))
    out[..., 0:3] = -sc[..., None] * ev.direction
    out[..., 3] = 1.0
    out[..., 4] = ev.raw
    out[..., 5] = sc * lever * np.sum(ev.e * du_daz[None], axis=-1)
    out[..., 6] = sc * lever * np.sum(ev.e * du_del[None], axis=-1)
    out[..., 7] = sc * (ev.wrap - sin_phi)
    return out


def _single(wire: Wire, points: ArrayLike) -> tuple[Array, WireEval]:
    check_instance(wire, Wire, "wire")
    p = check_points(points)
    ev = evaluate_wires(p, [wire.anchor], [wire.axis], [wire.radius], [wire.offset], [wire.scale])
    if np.any(ev.inside):
        i = int(np.flatnonzero(ev.inside[:, 0])[0])
        raise DataError(
            f"point {i}: inside the pulley of wire {wire.name!r} (no wire path reaches it)"
        )
    return p, ev


def wire_reading(wire: Wire, points: ArrayLike) -> Array:
    """Readings of one wire at targets in the rig frame.

    Parameters
    ----------
    wire : Wire
    points : array_like, shape (n_points, 3) — targets in the rig frame [m]

    Returns
    -------
    ndarray, shape (n_points,) — readings [m]
    """
    return _single(wire, points)[1].reading[:, 0]


def wire_gradients(wire: Wire, points: ArrayLike) -> tuple[Array, Array, Array]:
    """Readings and analytic gradients of one wire.

    Returns
    -------
    reading : ndarray, shape (n_points,) [m]
    d_point : ndarray, shape (n_points, 3) — ∂reading/∂P (rig frame)
    d_wire : ndarray, shape (n_points, 8) — ∂reading/∂(parameters in :data:`WIRE_FIELDS`)
    """
    _, ev = _single(wire, points)
    grads = wire_parameter_gradients(ev, [wire.axis], [wire.scale])
    return ev.reading[:, 0], wire.scale * ev.direction[:, 0], grads[:, 0]
