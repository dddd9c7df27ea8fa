"""The paper's sensitivity coefficient (S7): how strongly the wire's measurement error reacts
to small position perturbations of the target.

The paper (Fig. 6) perturbs each workspace point by 10 Monte-Carlo samples in a 10 mm
sphere and reports a "comprehensive sensitivity coefficient of the wire measurement error to
the position perturbation" without writing out the formula. wirecal's definition
(justified in ``docs/sensitivity.md``):

* measurement error of the single-wire system at a target P: the part of the reading that a
  straight-line model ``|P − O|`` (the paper's eq. (7)) does not explain, i.e. the pulley
  wrap error ``e(P) = (l(P) − offset)/scale − |P − A|`` — the error the paper's 1D section
  calls "caused by the pulley wrap, changing with the target position";
* for K samples ``P_k`` in the sphere around P, the coefficient is the RMS change of that
  error per RMS position change::

      S(P) = √(Σ_k (e(P_k) − e(P))²) / √(Σ_k |P_k − P|²)

  dimensionless (mm of wire error per mm of perturbation). It is what turns robot
  repeatability into wire-measurement error that the straight-line model cannot absorb,
  which is why the paper selects calibration points where it is small. For isotropic
  perturbations ``E[S²] → |∇e(P)|² / 3`` as K grows: the Monte-Carlo value estimates a
  property of the point (the gradient of the wrap error), not of the draw.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal.geometry import check_instance, check_int, check_points, check_scalar
from wirecal.measurement import Wire, WireRig, evaluate_wires, points_in_sphere, wire_reading

Array = NDArray[np.float64]


def wrap_error(wire: Wire, points: ArrayLike) -> Array:
    """``e(P) = (l(P) − offset)/scale − |P − A|`` [m] for targets in the wire's frame, (n,).

    Raises :class:`~wirecal.DataError` for a target inside the pulley.
    """
    check_instance(wire, Wire, "wire")
    p = check_points(points, min_points=0)
    straight = np.linalg.norm(p - np.asarray(wire.anchor), axis=-1)
    return (wire_reading(wire, p) - wire.offset) / wire.scale - straight


def _wrap_errors(rig: WireRig, points_in_rig: Array) -> Array:
    """Wrap error of every wire of ``rig``, shape (n, k) [m]; NaN inside a pulley."""
    anchors, axes, radii, _, _ = rig.arrays()
    ev = evaluate_wires(
        points_in_rig, anchors, axes, radii, np.zeros(len(radii)), np.ones(len(radii))
    )
    straight = np.linalg.norm(points_in_rig[:, None, :] - anchors[None], axis=-1)
    return np.where(ev.inside, np.nan, ev.raw - straight)


def _perturbation(radius: float, n_samples: int) -> tuple[float, int]:
    """The perturbation sphere radius (> 0 m) and the number of samples (>= 1), checked."""
    radius = check_scalar(radius, "radius (perturbation sphere)", unit="m", lo=0.0, lo_open=True)
    return radius, check_int(n_samples, "n_samples", lo=1)


def _coefficient(e0: Array, ek: Array, p: Array, samples: Array) -> Array:
    """S from the errors at the targets (n, k) and at the samples (n, K, k)."""
    num = np.sqrt(np.sum((ek - e0[:, None, :]) ** 2, axis=1))  # (n, k)
    den = np.sqrt(np.sum((samples - p[:, None, :]) ** 2, axis=(1, 2)))  # (n,)
    with np.errstate(invalid="ignore", divide="ignore"):
        return num / den[:, None]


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
    wire : Wire
    points : array_like, shape (n, 3) — targets in the wire's (rig) frame [m]
    radius : float — perturbation sphere radius [m] (the paper: 10 mm)
    n_samples : int — Monte-Carlo samples per target (the paper: 10)
    rng : numpy.random.Generator or None

    Returns
    -------
    ndarray, shape (n,) — dimensionless

    Raises
    ------
    DataError
        For points not of shape (n, 3), or a target or sample inside the pulley.
    """
    check_instance(wire, Wire, "wire")
    p = check_points(points, min_points=0)
    radius, n_samples = _perturbation(radius, n_samples)
    samples = points_in_sphere(p, radius, n_samples, rng)  # (n, K, 3)
    e0 = wrap_error(wire, p)
    ek = wrap_error(wire, samples.reshape(-1, 3)).reshape(p.shape[0], n_samples)
    return _coefficient(e0[:, None], ek[..., None], p, samples)[:, 0]


def rig_sensitivity(
    rig: WireRig,
    tcp_in_base: ArrayLike,
    *,
    radius: float = 0.010,
    n_samples: int = 10,
    rng: np.random.Generator | None = None,
) -> Array:
    """S(P) of every wire of ``rig`` at TCP positions, without raising.

    The same samples serve all wires (the robot is perturbed once, every wire sees it).

    Parameters
    ----------
    rig : WireRig
    tcp_in_base : array_like, shape (n, 3) — targets in the base frame [m]
    radius : float — perturbation sphere radius [m]
    n_samples : int — Monte-Carlo samples per target
    rng : numpy.random.Generator or None

    Returns
    -------
    ndarray, shape (n, n_wires) — dimensionless; NaN where the target or a sample lies
    inside a pulley (no wire path reaches it).
    """
    check_instance(rig, WireRig, "rig")
    p = rig.to_rig(check_points(tcp_in_base, "tcp_in_base", min_points=0))
    radius, n_samples = _perturbation(radius, n_samples)
    samples = points_in_sphere(p, radius, n_samples, rng)
    e0 = _wrap_errors(rig, p)
    ek = _wrap_errors(rig, samples.reshape(-1, 3)).reshape(p.shape[0], n_samples, rig.n_wires)
    return _coefficient(e0, ek, p, samples)
