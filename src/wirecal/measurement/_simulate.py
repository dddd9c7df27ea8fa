"""Simulated readings of any measurement system: systematic errors, repeatability, noise.

The paper's S8 scenario: the robot repeats each calibration point within a 1 mm sphere and
every reading is the mean of 5; wires of one multiplexed sensor (S3) are read on separate
visits of the pose, so each routing sees its own repeatability draw.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.geometry import check_array, check_instance, check_int, check_points, check_scalar
from wirecal.measurement._noise import WireNoise, add_reading_noise, points_in_sphere
from wirecal.measurement._rig import WireRig, rig_readings
from wirecal.measurement._system import MeasurementSystem, check_system

Array = NDArray[np.float64]


def rig_with_errors(
    rig: MeasurementSystem,
    *,
    offset: ArrayLike = 0.0,
    scale: ArrayLike = 0.0,
    radius: ArrayLike = 0.0,
) -> MeasurementSystem:
    """The "true" system: per-reading offset errors [m], relative scale errors, and for a
    wire rig pulley-radius errors [m].

    ``scale`` is relative: a true scale of ``nominal · (1 + scale)``. A system other than a
    wire rig takes them on its parameters ``<reading>.offset`` and ``<reading>.scale``.
    """
    check_system(rig, "rig")
    k = rig.n_readings
    per_wire = []
    for v, what, unit in ((offset, "offset", "m"), (scale, "scale", ""), (radius, "radius", "m")):
        arr = check_array(v, what, unit=unit)
        if arr.shape not in ((), (1,), (k,)):
            raise DataError(f"{what}: expected one value or {k} (one per reading), got {arr.shape}")
        per_wire.append(np.broadcast_to(arr, (k,)))
    o, s, r = per_wire
    if not isinstance(rig, WireRig):
        return _reading_errors(rig, o, s, r)
    wires = tuple(
        replace(w, offset=w.offset + o[i], scale=w.scale * (1.0 + s[i]), radius=w.radius + r[i])
        for i, w in enumerate(rig.wires)
    )
    return replace(rig, wires=wires)


def _reading_errors(system: MeasurementSystem, o: Array, s: Array, r: Array):
    if np.any(r != 0):
        raise DataError(f"system {system.name!r} ({system.kind}) has no pulley radius")
    names = list(system.parameter_names)
    x = system.parameter_values()
    for i, reading in enumerate(system.reading_names):
        for value, field in ((o[i], "offset"), (s[i], "scale")):
            if value == 0:
                continue
            key = f"{reading}.{field}"
            if key not in names:
                raise DataError(f"system {system.name!r} ({system.kind}) has no {key}")
            k = names.index(key)
            x[k] = x[k] + value if field == "offset" else x[k] * (1.0 + value)
    return system.with_parameters(x)


def draw_rig_errors(
    rig: MeasurementSystem,
    *,
    offset_sigma: float = 0.0,
    scale_sigma: float = 0.0,
    radius_sigma: float = 0.0,
    rng: np.random.Generator | None = None,
) -> MeasurementSystem:
    """A true system with Gaussian per-reading offset [m], relative scale and (wire rigs)
    radius [m] errors (:func:`rig_with_errors`)."""
    check_system(rig, "rig")
    offset_sigma = check_scalar(offset_sigma, "offset_sigma", unit="m", lo=0.0)
    scale_sigma = check_scalar(scale_sigma, "scale_sigma", lo=0.0)
    radius_sigma = check_scalar(radius_sigma, "radius_sigma", unit="m", lo=0.0)
    gen = np.random.default_rng() if rng is None else rng
    k = rig.n_readings
    offset = gen.normal(size=k) * offset_sigma
    scale = gen.normal(size=k) * scale_sigma
    dr = gen.normal(size=k) * radius_sigma
    if not isinstance(rig, WireRig):  # a radius error there is refused by rig_with_errors
        return rig_with_errors(rig, offset=offset, scale=scale, radius=dr)
    return rig_with_errors(
        rig,
        offset=offset,
        scale=scale,
        radius=np.maximum(dr, -np.array([w.radius for w in rig.wires])),
    )


def simulate_readings(
    rig: MeasurementSystem,
    tcp_in_base: ArrayLike,
    *,
    noise: WireNoise | None = None,
    repeatability: float = 0.0,
    n_repeats: int = 1,
    rng: np.random.Generator | None = None,
) -> Array:
    """Simulated readings of ``rig`` at commanded TCP positions, averaged over repeats.

    Parameters
    ----------
    rig : MeasurementSystem — the true system (see :func:`rig_with_errors`)
    tcp_in_base : array_like, shape (n_points, 3) — commanded TCP positions [m]
    noise : WireNoise, optional — default ``rig.noise`` (none if that is None)
    repeatability : float — radius ρ of the sphere the attained TCP lies in [m]
    n_repeats : int — readings averaged per wire (the paper: 5)
    rng : numpy.random.Generator or None

    Returns
    -------
    ndarray, shape (n_points, n_readings) — mean readings [m]
    """
    check_system(rig, "rig")
    p = check_points(tcp_in_base, "tcp_in_base", min_points=0)
    repeatability = check_scalar(repeatability, "repeatability", unit="m", lo=0.0)
    n_repeats = check_int(n_repeats, "n_repeats", lo=1)
    if noise is not None:
        check_instance(noise, WireNoise, "noise")
    gen = np.random.default_rng() if rng is None else rng
    noise = rig.noise if noise is None else noise
    occasions = np.asarray(rig.occasions)
    n_occ = int(occasions.max()) + 1
    total = np.zeros((p.shape[0], rig.n_readings))
    for _ in range(n_repeats):  # a handful of repeats; each is vectorised over points
        attained = points_in_sphere(p, repeatability, n_occ, gen)  # (n, n_occ, 3)
        exact = np.empty_like(total)
        for occ in range(n_occ):
            cols = occasions == occ
            exact[:, cols] = rig_readings(rig, attained[:, occ])[:, cols]
        total += exact if noise is None else add_reading_noise(exact, noise, gen)
    return total / n_repeats
