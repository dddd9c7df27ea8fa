"""The noise model of a run and the weighting it gives each residual model (SI units).

Noise of one raw measurement: a per-wire reading σ (the options' ``sigma``, else the rig's
``noise``) or a per-coordinate point σ (the options' ``sigma``, else a point system's), and
the robot's repeatability sphere ρ (each visit attains the pose uniformly in the ball:
variance ρ²/5 per axis). A pose averaged over k readings has 1/k of that variance.

* distance models: the covariance of each located point — sensor noise through the wire
  Jacobian; the repeatability moves the point every wire of one visit sees alike (adds
  (ρ²/5) I) or, for routings read on separate visits, adds ρ²/5 to each reading;
* reading models (``wire``, ``point-distance``): per-pose correlated readings (per-wire σ,
  plus the displacement every wire of one visit sees), :class:`WireModel`'s whitening;
* ``position``: iid coordinates, nothing to weight; the noise states σ for the χ² test.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wirecal._errors import DataError
from wirecal.identification import ModelKind
from wirecal.measurement import MeasurementSystem, WireRig, point_covariance

Array = NDArray[np.float64]


@dataclass(frozen=True)
class NoiseModel:
    """Noise of one raw measurement (SI).

    ``reading_sigma`` per wire [m] (None: unknown), ``point_sigma`` per coordinate [m]
    (None: unknown), ``repeatability`` ρ [m], ``source`` says where σ came from.
    """

    reading_sigma: Array | None = None
    point_sigma: float | None = None
    repeatability: float = 0.0
    source: str = ""

    @property
    def known(self) -> bool:
        return (
            self.reading_sigma is not None
            or self.point_sigma is not None
            or (self.repeatability > 0)
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "reading_sigma_m": None
            if self.reading_sigma is None
            else [float(v) for v in self.reading_sigma],
            "point_sigma_m": self.point_sigma,
            "repeatability_m": self.repeatability,
            "source": self.source,
        }


def noise_model(sigma, repeatability: float, system, data_kind: str) -> NoiseModel:
    """The run's :class:`NoiseModel` from the options' ``sigma``/``repeatability`` and the
    measurement system's own noise. ``data_kind``: 'readings' or 'points' (measured)."""
    rig = system if isinstance(system, MeasurementSystem) else None
    if data_kind == "readings":
        if rig is None:
            return NoiseModel(repeatability=repeatability)
        if sigma is not None:
            s = np.atleast_1d(np.asarray(sigma, dtype=float))
            if s.size == 1:
                s = np.full(rig.n_readings, s[0])
            if s.shape != (rig.n_readings,):
                raise DataError(
                    f"sigma: expected one value or {rig.n_readings} (one per reading of rig "
                    f"{rig.name!r}), got {s.size}"
                )
            return NoiseModel(reading_sigma=s, repeatability=repeatability, source="options")
        if rig.noise is not None:
            return NoiseModel(
                reading_sigma=rig.noise.sigma_per_wire(rig.n_readings),
                repeatability=repeatability,
                source=f"rig {rig.name!r} noise",
            )
        return NoiseModel(repeatability=repeatability)
    if sigma is not None:
        if np.ndim(sigma) != 0:
            raise DataError("sigma: measured points take one σ per coordinate, got several")
        return NoiseModel(point_sigma=float(sigma), repeatability=repeatability, source="options")
    own = getattr(system, "sigma", None)
    if isinstance(own, float) and own > 0:
        return NoiseModel(point_sigma=own, repeatability=repeatability, source="system")
    return NoiseModel(repeatability=repeatability)


@dataclass(frozen=True)
class Weighting:
    """What the noise model gives :func:`wirecal.identification.build_model`.

    ``kwargs``: sigma / point_covariance / reading_sigma / point_variance; ``weighted``:
    generalised least squares in effect; ``note``: why not, where that matters.
    """

    kwargs: dict[str, Any] = field(default_factory=dict)
    weighted: bool = False
    note: str = ""

    def description(self) -> str:
        if self.weighted:
            return "generalised least squares with the stated noise model"
        return "unweighted least squares" + (f" ({self.note})" if self.note else "")


def _one_count(counts: NDArray[np.int64]) -> int | None:
    values = np.unique(counts)
    return int(values[0]) if values.size == 1 else None


def located_covariance(
    rig: WireRig,
    points_in_base: Array,
    sigma: Array,
    repeatability: float,
    k: NDArray[np.int64],
) -> Array | None:
    """Covariance of located points (n, 3, 3) [m²] (module docstring); ``k`` readings
    averaged per pose (n,). None when noise-free."""
    ball = repeatability**2 / 5.0
    if not np.any(sigma > 0) and ball == 0:
        return None  # noise-free: nothing to weight by
    out = np.empty((len(points_in_base), 3, 3))
    for kk in np.unique(k):
        rows = k == kk
        pts = points_in_base[rows]
        if len(set(rig.occasions)) == 1:
            common = (ball / kk) * np.eye(3)
            if not np.all(sigma > 0):  # a perfect sensor: only the common displacement
                out[rows] = np.broadcast_to(common, (len(pts), 3, 3))
            else:
                out[rows] = point_covariance(rig, pts, sigma / np.sqrt(kk)) + common
        else:
            out[rows] = point_covariance(rig, pts, np.sqrt((sigma**2 + ball) / kk))
    return out


def weighting_for(
    kind: ModelKind,
    mode: str,
    noise: NoiseModel,
    system,
    counts: NDArray[np.int64],
    located_in_base: Array | None,
) -> Weighting:
    """The build arguments of ``kind`` under weighting ``mode`` ('auto', 'gls', 'none')."""
    k = _one_count(counts)
    ball = noise.repeatability**2 / 5.0
    if kind.data == "readings":
        sensor = noise.reading_sigma
        n = system.n_readings if isinstance(system, MeasurementSystem) else 0
        s = np.zeros(n) if sensor is None else sensor
        kw: dict[str, Any] = {}
        if k is not None and (sensor is not None or ball > 0):
            # stated noise of a pose's averaged reading, for the χ² test
            sigma = float(np.sqrt(np.mean(s**2) + ball) / np.sqrt(k))
            kw["sigma"] = sigma if sigma > 0 else None
        if mode == "none":
            return Weighting(kw, note="weighting none")
        if not noise.known:
            if mode == "gls":
                raise DataError(_NO_NOISE)
            return Weighting(kw, note="no noise stated")
        if k is None:
            if mode == "gls":
                raise DataError(_UNEVEN)
            return Weighting(kw, note="poses average different numbers of readings")
        if not (kw.get("sigma") is not None or noise.repeatability > 0):
            return Weighting(kw, note="noise-free")
        kw["reading_sigma"] = s / np.sqrt(k)
        kw["point_variance"] = ball / k
        return Weighting(kw, weighted=True)
    # measured or located points
    if located_in_base is None:  # measured points (tracker): iid coordinates
        kw = {}
        if noise.point_sigma is not None or ball > 0:
            if k is None:
                if mode == "gls":
                    raise DataError(_UNEVEN)
                return Weighting(kw, note="poses average different numbers of readings")
            ps = noise.point_sigma or 0.0
            kw["sigma"] = float(np.sqrt(ps**2 + ball) / np.sqrt(k))
        elif mode == "gls":
            raise DataError(_NO_NOISE)
        if mode == "none":
            note = "weighting none"
        elif kw:
            note = "iid coordinates: equal weights are the generalised ones"
        else:
            note = "no noise stated"
        return Weighting(kw, weighted=False, note=note)
    if kind.name != "distance" and mode == "gls":
        raise DataError(
            f"weighting: model {kind.name!r} takes no covariances of located points; the "
            "'distance' and 'wire' models weigh them"
        )
    if kind.name != "distance" or mode == "none":
        note = "weighting none" if mode == "none" else f"model {kind.name!r} takes no covariances"
        return Weighting({}, note=note)
    if not noise.known or (noise.reading_sigma is None and ball == 0):
        if mode == "gls":
            raise DataError(_NO_NOISE)
        return Weighting({}, note="no noise stated")
    sensor = noise.reading_sigma if noise.reading_sigma is not None else np.zeros(system.n_wires)
    cov = located_covariance(system, located_in_base, sensor, noise.repeatability, counts)
    if cov is None:
        return Weighting({}, note="noise-free")
    return Weighting({"point_covariance": cov}, weighted=True)


_NO_NOISE = (
    "weighting: generalised least squares need the measurement noise: a reading or point σ "
    "(sigma, or the rig file's noise) or the robot's repeatability"
)
_UNEVEN = (
    "weighting: the poses average different numbers of readings; weigh the repeated "
    "readings one by one (repeats 'weight') or use no weighting"
)
