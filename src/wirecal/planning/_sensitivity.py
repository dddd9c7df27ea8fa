"""The paper's sensitivity analysis (S7): how strongly the wire's measurement error reacts to
small position perturbations of the target.

The paper (Fig. 6) perturbs each workspace point by 10 Monte-Carlo samples in a 10 mm
sphere and reports a "comprehensive sensitivity coefficient of the wire measurement error to
the position perturbation" without writing out the formula. wirecal's definition:

* measurement error of the single-wire system at a target P: the part of the reading that a
  straight-line model ``|P − O|`` (the paper's eq. (7)) does not explain, i.e. the pulley
  wrap error ``e(P) = l(P) − offset − |P − A|``;
* for K samples ``P_k`` in the sphere around P, the coefficient is the RMS change of that
  error per RMS position change::

      S(P) = √(Σ_k (e(P_k) − e(P))²) / √(Σ_k |P_k − P|²)

  dimensionless (mm of wire error per mm of perturbation). It is what turns robot
  repeatability into wire-measurement error, which is why the paper selects calibration
  points where it is small.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.measurement import Wire, points_in_sphere, wire_reading

Array = NDArray[np.float64]


def wrap_error(wire: Wire, points: ArrayLike) -> Array:
    """``e(P) = l(P) − offset − |P − A|`` [m] for targets in the wire's frame, shape (n,)."""
    p = np.asarray(points, dtype=float)
    straight = np.linalg.norm(p - np.asarray(wire.anchor), axis=-1)
    return (wire_reading(wire, p) - wire.offset) / wire.scale - straight


def sensitivity_coefficient(
    wire: Wire,
    points: ArrayLike,
    *,
    radius: float = 0.010,
    n_samples: int = 10,
    rng: np.random.Generator | None = None,
) -> Array:
    """The comprehensive sensitivity coefficient S(P) at each target (module docstring).

    Parameters
    ----------
    points : array_like, shape (n, 3) — targets in the wire's (rig) frame [m]
    radius : float — perturbation sphere radius [m] (the paper: 10 mm)
    n_samples : int — Monte-Carlo samples per target (the paper: 10)

    Returns
    -------
    ndarray, shape (n,) — dimensionless
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3:
        raise DataError(f"points: expected shape (n, 3), got {p.shape}")
    samples = points_in_sphere(p, radius, n_samples, rng)  # (n, K, 3)
    e0 = wrap_error(wire, p)
    ek = wrap_error(wire, samples.reshape(-1, 3)).reshape(p.shape[0], n_samples)
    num = np.sqrt(np.sum((ek - e0[:, None]) ** 2, axis=1))
    den = np.sqrt(np.sum(np.sum((samples - p[:, None, :]) ** 2, axis=-1), axis=1))
    return num / den
