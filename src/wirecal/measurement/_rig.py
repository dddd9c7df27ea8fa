"""Wire rigs: sets of wires in a rig frame placed in the robot base frame (S1, S2, S3, S14).

A :class:`WireRig` holds its wires in the rig frame and the placement ``rig2base`` as a
6-vector ``[x, y, z, rx, ry, rz]`` (``Trans·Rz·Ry·Rx``, metres and radians). Parameter names
follow DESIGN.md §3: ``rig.x … rig.rz``, then for every wire ``<wire>.anchor.x/y/z``,
``<wire>.offset``, ``<wire>.scale``, ``<wire>.axis.az``, ``<wire>.axis.el``, ``<wire>.radius``.

:func:`rig_readings` and :func:`rig_jacobians` are vectorised over points and wires: readings
``(n_points, n_wires)``, ∂reading/∂TCP in the base frame ``(n_points, n_wires, 3)``,
∂reading/∂rig parameters ``(n_points, n_wires, n_rig_params)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError, ModelError
from wirecal.geometry import (
    check_array,
    check_instance,
    check_points,
    check_scalar,
    check_vector,
    matrix_from_euler_zyx,
    rot_y,
    rot_z,
)
from wirecal.measurement._noise import WireNoise
from wirecal.measurement._system import JacobianParts, MeasurementSystem, check_system
from wirecal.measurement._wire import (
    WIRE_FIELDS,
    Wire,
    evaluate_wires,
    wire_parameter_gradients,
    wires_at,
)

Array = NDArray[np.float64]

#: Names of the placement parameters of a rig (rig2base).
RIG_FIELDS: tuple[str, ...] = ("x", "y", "z", "rx", "ry", "rz")


def _side_value(side: int | str) -> int:
    if side in (1, "+z", "+1", "z"):
        return 1
    if side in (-1, "-z", "-1"):
        return -1
    raise ModelError(f"rig side: expected '+z' or '-z', got {side!r}")


@dataclass(frozen=True)
class WireRig(JacobianParts):
    """A draw-wire measurement rig (SI units); a :class:`MeasurementSystem` of kind
    ``wire-rig`` whose readings are the wires' (``reading_names`` = ``wire_names``).

    Attributes
    ----------
    name : str
    wires : tuple of Wire — in the rig frame
    rig2base : tuple of 6 float — placement [x, y, z, rx, ry, rz] [m, rad]
    side : int — +1 or −1: located points lie on this side of the rig's xy-plane
    reading_range : tuple of 2 float — sensor stroke [min, max] of a reading [m]
        (``range`` in rig files)
    noise : WireNoise or None — reading noise, for simulation and weighting
    """

    kind: ClassVar[str] = "wire-rig"

    name: str
    wires: tuple[Wire, ...]
    rig2base: tuple[float, ...] = (0.0,) * 6
    side: int = 1
    reading_range: tuple[float, float] = (0.0, math.inf)
    noise: WireNoise | None = None

    def __post_init__(self) -> None:
        if isinstance(self.wires, (str, bytes)) or not isinstance(self.wires, Sequence):
            raise ModelError(f"rig {self.name!r}: wires: expected a sequence of Wire")
        wires = tuple(self.wires)
        if not wires:
            raise ModelError(f"rig {self.name!r}: expected at least one wire")
        for i, w in enumerate(wires):
            if not isinstance(w, Wire):
                raise ModelError(f"rig {self.name!r}: wires[{i}]: expected a Wire, got {w!r:.40}")
        if self.noise is not None and not isinstance(self.noise, WireNoise):
            raise ModelError(f"rig {self.name!r}: noise: expected a WireNoise or None")
        names = [w.name for w in wires]
        if len(set(names)) != len(names):
            raise ModelError(f"rig {self.name!r}: wire names must be unique, got {names}")
        placement = check_vector(
            self.rig2base,
            f"rig {self.name!r}: rig2base [x, y, z, rx, ry, rz]",
            6,
            unit="m, rad",
            error=ModelError,
        )
        lo, hi = check_array(
            self.reading_range,
            f"rig {self.name!r}: reading range",
            (2,),
            unit="m",
            allow_inf=True,
            error=ModelError,
        ).tolist()
        if not lo < hi:
            raise ModelError(f"rig {self.name!r}: reading range must be [min, max] with min < max")
        object.__setattr__(self, "wires", wires)
        object.__setattr__(self, "rig2base", tuple(placement.tolist()))
        object.__setattr__(self, "side", _side_value(self.side))
        object.__setattr__(self, "reading_range", (lo, hi))

    @property
    def n_wires(self) -> int:
        return len(self.wires)

    @property
    def wire_names(self) -> tuple[str, ...]:
        return tuple(w.name for w in self.wires)

    @property
    def reading_names(self) -> tuple[str, ...]:
        return self.wire_names

    @property
    def n_readings(self) -> int:
        return len(self.wires)

    @property
    def default_free(self) -> tuple[str, ...]:
        """The placement and every wire's offset."""
        return ("rig.*", *(f"{w.name}.offset" for w in self.wires))

    @property
    def frame_names(self) -> tuple[str, ...]:
        return tuple(f"rig.{f}" for f in RIG_FIELDS)

    def readings(self, points_in_base: ArrayLike) -> Array:
        """Readings of every wire, shape (n, n_wires) [m] (:func:`rig_readings`)."""
        return _evaluate(self, points_in_base)[0].reading

    def jacobians(self, points_in_base: ArrayLike) -> tuple[Array, Array, Array]:
        """Readings and Jacobians wrt the TCP and the rig parameters (:func:`rig_jacobians`)."""
        return _jacobians(self, points_in_base)

    def measurable(
        self, points_in_base: ArrayLike, *, margin: float = 0.05, min_height: float = 0.1
    ) -> NDArray[np.bool_]:
        """Which TCP positions the rig can measure (:func:`rig_measurable`)."""
        return _measurable(self, points_in_base, margin, min_height)

    @property
    def occasions(self) -> tuple[int, ...]:
        """Reading occasion of each wire: its index among the routings of its sensor.

        Wires sharing a sensor (S3) are read one at a time, so the robot revisits the pose
        for each; wires with the same occasion see the same physical robot position.
        """
        seen: dict[str, int] = {}
        out = []
        for w in self.wires:
            out.append(seen.get(w.sensor, 0))
            seen[w.sensor] = out[-1] + 1
        return tuple(out)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """``rig.x … rig.rz`` then ``<wire>.<field>`` for every field of WIRE_FIELDS."""
        names = [f"rig.{f}" for f in RIG_FIELDS]
        for w in self.wires:
            names.extend(f"{w.name}.{f}" for f in WIRE_FIELDS)
        return tuple(names)

    def parameter_values(self) -> Array:
        """Parameter vector in the order of :attr:`parameter_names` (SI)."""
        return np.concatenate([self.rig2base, *(w.parameter_values() for w in self.wires)])

    def with_parameters(self, values: ArrayLike) -> WireRig:
        """A new rig with every parameter replaced (order of :attr:`parameter_names`)."""
        n = len(self.parameter_names)
        v = check_vector(values, f"rig {self.name!r}: parameter values", n)
        k = len(WIRE_FIELDS)
        wires = tuple(
            w._with_finite(v[6 + i * k : 6 + (i + 1) * k]) for i, w in enumerate(self.wires)
        )
        # the fields as __post_init__ sets them; what it checks besides is unchanged
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__, rig2base=tuple(v[:6].tolist()), wires=wires)
        return new

    def rotation(self) -> Array:
        """Rotation of rig2base, shape (3, 3)."""
        return matrix_from_euler_zyx(*self.rig2base[3:])

    def arrays(self) -> tuple[Array, Array, Array, Array, Array]:
        """Stacked anchors (k, 3), axes (k, 3), radii, offsets, scales (k,) in the rig frame."""
        w = self.wires
        return (
            np.array([x.anchor for x in w]),
            np.array([x.axis for x in w]),
            np.array([x.radius for x in w]),
            np.array([x.offset for x in w]),
            np.array([x.scale for x in w]),
        )

    def to_rig(self, points_in_base: ArrayLike) -> Array:
        """Points from the base frame to the rig frame, (n, 3) [m]."""
        p = _points(points_in_base)
        return (p - np.asarray(self.rig2base[:3])) @ self.rotation()

    def to_base(self, points_in_rig: ArrayLike) -> Array:
        """Points from the rig frame to the base frame, (n, 3) [m]."""
        return _points(points_in_rig) @ self.rotation().T + np.asarray(self.rig2base[:3])


def _points(points: ArrayLike, name: str = "points") -> Array:
    return check_points(points, name, min_points=0)


def _evaluate(rig: WireRig, tcp_in_base: ArrayLike):
    ev, axes, scales, _, _ = _evaluated(rig, tcp_in_base)
    return ev, axes, scales


def _evaluated(rig: WireRig, tcp_in_base: ArrayLike):
    """The wires at the checked points, and those points and the rig's rotation (once:
    a fit evaluates a new rig at every step)."""
    check_instance(rig, WireRig, "rig")
    p = _points(tcp_in_base, "tcp_in_base")
    rot = rig.rotation()
    p_rig = (p - np.asarray(rig.rig2base[:3])) @ rot  # rig.to_rig(p)
    anchors, axes, radii, offsets, scales = rig.arrays()  # a checked rig's: finite
    ev = wires_at(p_rig, anchors, axes, radii, offsets, scales)
    if np.any(ev.inside):
        i, k = (int(v[0]) for v in np.nonzero(ev.inside))
        raise DataError(
            f"point {i}: inside the pulley of wire {rig.wires[k].name!r} "
            "(or at its anchor): no wire path reaches it"
        )
    return ev, axes, scales, p, rot


def rig_readings(rig: MeasurementSystem, tcp_in_base: ArrayLike) -> Array:
    """Readings of a measurement system (every wire of a rig) at TCP positions.

    Parameters
    ----------
    rig : MeasurementSystem — a WireRig, a BallBar, a PointSystem …
    tcp_in_base : array_like, shape (n_points, 3) — targets in the base frame [m]

    Returns
    -------
    ndarray, shape (n_points, n_readings) — readings [m]
    """
    return check_system(rig, "rig").readings(tcp_in_base)


def rig_measurable(
    rig: MeasurementSystem,
    tcp_in_base: ArrayLike,
    *,
    margin: float = 0.05,
    min_height: float = 0.1,
) -> NDArray[np.bool_]:
    """Which TCP positions a measurement system can measure, shape (n_points,).

    For a wire rig a point is measurable when no pulley contains it, every wire's reading
    lies inside ``reading_range`` shrunk by ``margin`` [m] at both ends, and — for rigs that
    locate points (three or more wires) — it lies at least ``min_height`` [m] on the declared
    side of the rig's xy-plane. Other systems apply their own rule (``system.measurable``).
    """
    return check_system(rig, "rig").measurable(tcp_in_base, margin=margin, min_height=min_height)


def _measurable(rig: WireRig, tcp_in_base: ArrayLike, margin: float, min_height: float):
    p = _points(tcp_in_base, "tcp_in_base")
    margin = check_scalar(margin, "margin", unit="m")
    min_height = check_scalar(min_height, "min_height", unit="m")
    p_rig = rig.to_rig(p)
    anchors, axes, radii, offsets, scales = rig.arrays()
    ev = evaluate_wires(p_rig, anchors, axes, radii, offsets, scales)
    lo, hi = rig.reading_range
    ok = ~np.any(ev.inside, axis=1)
    ok &= np.all((ev.reading > lo + margin) & (ev.reading < hi - margin), axis=1)
    if rig.n_wires >= 3:
        ok &= p_rig[:, 2] * rig.side > min_height
    return ok


def rig_jacobians(rig: MeasurementSystem, tcp_in_base: ArrayLike) -> tuple[Array, Array, Array]:
    """Readings and analytic Jacobians wrt the TCP (base frame) and the system parameters.

    Returns
    -------
    readings : ndarray, shape (n_points, n_readings) [m]
    d_point : ndarray, shape (n_points, n_readings, 3) — ∂reading/∂TCP in the base frame
    d_params : ndarray, shape (n_points, n_readings, n_params) — columns in the order of
        ``rig.parameter_names``; for a wire rig each wire depends only on ``rig.*`` and its
        own block.
    """
    return check_system(rig, "rig").jacobians(tcp_in_base)


def _jacobians(rig: WireRig, tcp_in_base: ArrayLike) -> tuple[Array, Array, Array]:
    ev, axes, scales, points, rot = _evaluated(rig, tcp_in_base)
    g_rig = scales[None, :, None] * ev.direction
    g_base = g_rig @ rot.T
    n, k = ev.reading.shape
    nf = len(WIRE_FIELDS)
    d_params = np.zeros((n, k, 6 + k * nf))
    d_params[..., 0:3] = -g_base
    # rig2base = Trans·Rz·Ry·Rx: rotating by dθ about ω (base frame) moves the rig frame,
    # so ∂l/∂θ = −g·(ω × (P − t)) with ω_rx = Rz Ry x̂, ω_ry = Rz ŷ, ω_rz = ẑ
    rx, ry, rz = rig.rig2base[3:]
    del rx
    omegas = np.stack(
        [
            rot_z(rz) @ rot_y(ry) @ np.array([1.0, 0.0, 0.0]),
            rot_z(rz) @ np.array([0.0, 1.0, 0.0]),
            np.array([0.0, 0.0, 1.0]),
        ]
    )
    lever = points - np.asarray(rig.rig2base[:3])
    # omegas × lever, (n, 3, 3): np.cross's arithmetic without its axis handling
    w, v = omegas[None, :, :], lever[:, None, :]
    cross = np.empty((lever.shape[0], 3, 3))
    for c, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):
        cross[..., c] = w[..., i] * v[..., j] - w[..., j] * v[..., i]
    d_params[..., 3:6] = -np.einsum("nkj,naj->nka", g_base, cross)
    grads = wire_parameter_gradients(ev, axes, scales)
    for i in range(k):  # loop over wires (a handful), not over points
        d_params[:, i, 6 + i * nf : 6 + (i + 1) * nf] = grads[:, i]
    return ev.reading, g_base, d_params
