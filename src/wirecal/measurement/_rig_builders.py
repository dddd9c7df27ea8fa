"""Constructors of the paper's wire rigs (S1 3-wire, S2 single-wire, S3 multiplexed) and of
a rig of any number of wires (S14), all as :class:`~wirecal.measurement.WireRig` (SI units).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from wirecal._errors import ModelError
from wirecal.geometry import check_array, check_scalar, check_vector
from wirecal.measurement._noise import WireNoise
from wirecal.measurement._rig import WireRig
from wirecal.measurement._wire import Wire, evaluate_wires

# Unit vectors at 180°, 300° and 60° (wire 1 at −x as in the paper's Fig. 1), written exactly.
_TRIAD = np.array(
    [[-1.0, 0.0, 0.0], [0.5, -math.sqrt(3.0) / 2.0, 0.0], [0.5, math.sqrt(3.0) / 2.0, 0.0]]
)


def rig_nwire(
    anchors: ArrayLike,
    axes: ArrayLike,
    radius: float | Sequence[float],
    *,
    offsets: float | Sequence[float] = 0.0,
    scales: float | Sequence[float] = 1.0,
    names: Sequence[str] | None = None,
    sensors: Sequence[str] | None = None,
    rig2base: Sequence[float] = (0.0,) * 6,
    side: int | str = "+z",
    reading_range: tuple[float, float] = (0.0, math.inf),
    noise: WireNoise | None = None,
    name: str = "nwire",
) -> WireRig:
    """Rig of any number of wires (S14, CompuGauge-like; also the base of the others).

    Parameters
    ----------
    anchors : array_like, shape (k, 3) — reference points A in the rig frame [m]
    axes : array_like, shape (k, 3) — directions the wires travel along the swivel axes
    radius : float or sequence of k floats — pulley radii [m]
    offsets, scales : float or sequence of k floats
    names : sequence of str, default ``w1 … wk``
    sensors : sequence of str, default one sensor per wire
    """
    a = check_array(anchors, "anchors", ("k", 3), unit="m", error=ModelError)
    k = a.shape[0]
    u = check_array(axes, "axes", (k, 3), error=ModelError)

    def per(v: float | Sequence[float], what: str) -> list[float]:
        arr = check_array(v, what, error=ModelError)
        if arr.ndim == 0:
            arr = np.broadcast_to(arr, (k,))
        if arr.shape != (k,):
            raise ModelError(f"{what}: expected one value or {k} (one per wire), got {arr.shape}")
        return [float(x) for x in arr]

    if isinstance(names, str) or isinstance(sensors, str):
        raise ModelError(f"names and sensors: expected sequences of {k} names, not one string")
    names_ = list(names) if names is not None else [f"w{i + 1}" for i in range(k)]
    sensors_ = list(sensors) if sensors is not None else names_
    if len(names_) != k or len(sensors_) != k:
        raise ModelError(f"names and sensors: expected {k} each")
    wires = tuple(
        Wire(n, tuple(a[i]), tuple(u[i]), r, o, s, sn)
        for i, (n, sn, r, o, s) in enumerate(
            zip(
                names_,
                sensors_,
                per(radius, "radius"),
                per(offsets, "offsets"),
                per(scales, "scales"),
                strict=True,
            )
        )
    )
    placement = check_vector(rig2base, "rig2base [x, y, z, rx, ry, rz]", 6, unit="m, rad")
    return WireRig(name, wires, tuple(placement.tolist()), side, reading_range, noise)  # type: ignore[arg-type]


def rig_1d(
    origin: Sequence[float] = (2.0, 0.0, 0.0),
    axis: Sequence[float] = (-1.0, 0.0, 0.0),
    radius: float = 0.015,
    *,
    offset: float = 0.0,
    reading_range: tuple[float, float] = (0.0, math.inf),
    noise: WireNoise | None = None,
    name: str = "paper-1d",
) -> WireRig:
    """Single-wire 1D system (S2): reference point O in the base frame, one pulley.

    The paper (sensitivity analysis and S8) uses O = (2000, 0, 0) mm, r = 15 mm and the
    swivel axis along x; here the wire travels from O toward the robot (−x), so a target on
    the x axis between robot and O is read without wrap. The rig frame is O with the base
    orientation.
    """
    o = check_vector(origin, "origin", 3, unit="m", error=ModelError)
    check_scalar(radius, "radius", unit="m", lo=0.0, error=ModelError)
    return rig_nwire(
        [[0.0, 0.0, 0.0]],
        [axis],
        radius,
        offsets=offset,
        names=["w1"],
        rig2base=(*o.tolist(), 0.0, 0.0, 0.0),
        reading_range=reading_range,
        noise=noise,
        name=name,
    )


def rig_3wire(
    a: float,
    radius: float,
    *,
    offsets: float | Sequence[float] = 0.0,
    rig2base: Sequence[float] = (0.0,) * 6,
    side: int | str = "+z",
    reading_range: tuple[float, float] = (0.0, math.inf),
    noise: WireNoise | None = None,
    name: str = "paper-3wire",
) -> WireRig:
    """Three-wire 3D system (S1): anchors at 120° on a circle of radius ``a`` [m].

    As in the paper's Fig. 1, wire 1 is at A1 = (−a, 0, 0) and the anchors A2, A3 follow at
    +120° steps; each wire travels outward along the line O→Ai (the sensors sit near the
    centre), so the pulley plane contains O, Ai and the target, as in eq. (2).
    """
    a = check_scalar(
        a, "a (anchor circle radius)", unit="m", lo=0.0, lo_open=True, error=ModelError
    )
    radius = check_scalar(radius, "radius", unit="m", lo=0.0, error=ModelError)
    radial = _TRIAD.copy()
    return rig_nwire(
        a * radial,
        radial,
        radius,
        offsets=offsets,
        rig2base=rig2base,
        side=side,
        reading_range=reading_range,
        noise=noise,
        name=name,
    )


def rig_multiplexed(
    a: float,
    radius: float,
    *,
    offset: float = 0.0,
    rig2base: Sequence[float] = (0.0,) * 6,
    side: int | str = "+z",
    reading_range: tuple[float, float] = (0.0, math.inf),
    noise: WireNoise | None = None,
    name: str = "paper-multiplexed",
) -> WireRig:
    """Single-wire multiplexed 3D system (S3): one sensor, routings 1, 1+2, 1+3.

    Turning mechanisms at A1 = (−a, 0, 0) and A2, A3 at ±120° on the circle of radius
    ``a``. The wire enters mechanism 1 travelling inward (+x). For routing 1+2 it leaves
    pulley 1 toward A2; mechanism 2's swivel axis is that tangent line (the paper: "the
    axes of mechanisms 2 and 3 extended are tangent to the pulley of mechanism 1"), so each
    routing is one wire with reference point Ai and axis ui, and the fixed length from A1 to
    Ai joins its offset: offset_1i = offset + (r φ + L of pulley 1 toward Ai).
    """
    a = check_scalar(
        a, "a (anchor circle radius)", unit="m", lo=0.0, lo_open=True, error=ModelError
    )
    radius = check_scalar(radius, "radius", unit="m", lo=0.0, error=ModelError)
    offset = check_scalar(offset, "offset", unit="m", error=ModelError)
    radial = _TRIAD.copy()
    anchors = a * radial
    u1 = np.array([1.0, 0.0, 0.0])
    first = evaluate_wires(anchors[1:], anchors[:1], u1[None], [radius], [0.0], [1.0])
    axes = np.vstack([u1, first.direction[:, 0]])
    offsets = [offset, offset + first.raw[0, 0], offset + first.raw[1, 0]]
    return rig_nwire(
        anchors,
        axes,
        radius,
        offsets=offsets,
        names=["w1", "w12", "w13"],
        sensors=["s1", "s1", "s1"],
        rig2base=rig2base,
        side=side,
        reading_range=reading_range,
        noise=noise,
        name=name,
    )
