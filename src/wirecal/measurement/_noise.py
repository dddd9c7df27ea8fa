"""Reading-noise and robot-repeatability models for simulation (the paper's S8 scenario).

Every stochastic function takes an explicit ``rng: numpy.random.Generator | None``
(``None`` means a fresh unseeded generator); same seed, same output. SI units.

* :class:`WireNoise` — per-wire Gaussian σ, uniform linearity error ±a, resolution
  (quantisation step). The paper's sensor (SICK BCG13) has a linearity of 0.5 mm.
* :func:`points_in_sphere` — robot repeatability: a target drawn uniformly in a sphere of
  radius ρ around the commanded point (the paper: ρ = 1 mm, 5 repeated readings averaged).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError, ModelError
from wirecal.geometry import (
    as_float_array,
    check_array,
    check_instance,
    check_int,
    check_points,
    check_scalar,
)

Array = NDArray[np.float64]


def _per_wire(value: float | tuple[float, ...], n_wires: int, what: str) -> Array:
    v = np.atleast_1d(as_float_array(value, what, f"one value or {n_wires} (one per wire)"))
    if v.shape == (1,):
        v = np.full(n_wires, v[0])
    if v.shape != (n_wires,):
        raise DataError(f"{what}: expected one value or {n_wires} (one per wire), got {v.size}")
    return v


@dataclass(frozen=True)
class WireNoise:
    """Random reading errors of a wire sensor [m]; scalars apply to every wire.

    Attributes
    ----------
    sigma : float or tuple of float
        Standard deviation of Gaussian noise per reading [m].
    linearity : float or tuple of float
        Half-width a of a uniform error in [−a, a] per reading [m] (datasheet linearity).
    resolution : float
        Quantisation step of the reading [m]; 0 for none.
    """

    sigma: float | tuple[float, ...] = 0.0
    linearity: float | tuple[float, ...] = 0.0
    resolution: float = 0.0

    def __post_init__(self) -> None:
        for field in ("sigma", "linearity"):
            raw = getattr(self, field)
            what = "one value or one per wire [m]"
            values = np.atleast_1d(as_float_array(raw, f"noise {field}", what, ModelError))
            if values.ndim != 1 or not np.all(np.isfinite(values)) or np.any(values < 0):
                raise ModelError(f"noise {field}: expected finite values >= 0 m, got {raw!r}")
            object.__setattr__(
                self, field, float(values[0]) if np.ndim(raw) == 0 else tuple(values.tolist())
            )
        resolution = check_scalar(
            self.resolution, "noise resolution", unit="m", lo=0.0, error=ModelError
        )
        object.__setattr__(self, "resolution", resolution)

    def sigma_per_wire(self, n_wires: int) -> Array:
        """σ of each wire including the linearity term (uniform ±a has σ = a/√3) [m]."""
        s = _per_wire(self.sigma, n_wires, "noise sigma")
        a = _per_wire(self.linearity, n_wires, "noise linearity")
        q = self.resolution / math.sqrt(12.0)
        return np.sqrt(s**2 + a**2 / 3.0 + q**2)


def quantise(readings: ArrayLike, resolution: float) -> Array:
    """Round readings to the sensor resolution [m]; NaN (not measured) stays NaN."""
    x = check_array(readings, "readings", unit="m", allow_nan=True)
    resolution = check_scalar(resolution, "resolution", unit="m", lo=0.0)
    if resolution <= 0:
        return x.copy()
    return np.round(x / resolution) * resolution


def add_reading_noise(
    readings: ArrayLike, noise: WireNoise, rng: np.random.Generator | None = None
) -> Array:
    """Readings with Gaussian, linearity and quantisation errors added.

    Parameters
    ----------
    readings : array_like, shape (n_points, n_wires) — exact readings [m]; NaN = not measured
    noise : WireNoise
    rng : numpy.random.Generator or None

    Returns
    -------
    ndarray, shape (n_points, n_wires) [m]
    """
    check_instance(noise, WireNoise, "noise")
    x = check_array(readings, "readings", ("n_points", "n_wires"), unit="m", allow_nan=True)
    gen = np.random.default_rng() if rng is None else rng
    sigma = _per_wire(noise.sigma, x.shape[1], "noise sigma")
    lin = _per_wire(noise.linearity, x.shape[1], "noise linearity")
    noisy = x + gen.normal(size=x.shape) * sigma + gen.uniform(-1.0, 1.0, size=x.shape) * lin
    return quantise(noisy, noise.resolution)


def points_in_sphere(
    centres: ArrayLike,
    radius: float,
    n_samples: int = 1,
    rng: np.random.Generator | None = None,
) -> Array:
    """Points drawn uniformly in spheres around ``centres`` (robot repeatability).

    Parameters
    ----------
    centres : array_like, shape (n_points, 3) [m]
    radius : float — sphere radius ρ [m]
    n_samples : int — draws per centre
    rng : numpy.random.Generator or None

    Returns
    -------
    ndarray, shape (n_points, n_samples, 3) [m]
    """
    c = check_points(centres, "centres", min_points=0)
    radius = check_scalar(radius, "radius", unit="m", lo=0.0)
    n_samples = check_int(n_samples, "n_samples", lo=1)
    gen = np.random.default_rng() if rng is None else rng
    direction = gen.normal(size=(c.shape[0], n_samples, 3))
    direction /= np.linalg.norm(direction, axis=-1, keepdims=True)
    # the radius of a uniform point in a ball has density ∝ ρ², i.e. ρ = R·U^(1/3)
    rho = radius * gen.uniform(size=(c.shape[0], n_samples, 1)) ** (1.0 / 3.0)
    return c[:, None, :] + rho * direction
