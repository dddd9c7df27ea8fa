"""Many-point error statistics, as in the paper's Tables 1 and 4.

For a set of errors ``e_1 … e_n`` (non-negative lengths) the statistics are
``max``, ``mean = (1/n) Σ e_i``, ``std = sqrt(Σ (e_i − mean)² / (n − 1))`` (the *sample*
standard deviation, ddof = 1, as ISO 9283's S_l), ``rms = sqrt((1/n) Σ e_i²)`` and the 95th
percentile (linear interpolation between order statistics, numpy's default, Hyndman–Fan
type 7).

* position error of point i: ``|p_measured,i − p_model,i|``;
* distance error of a pair (i, k): ``|L_m − L|`` with ``L_m = |p_measured,i − p_measured,k|``
  and ``L = |p_model,i − p_model,k|`` (paper eq. (4): ΔL = L_m − L; the statistics are of
  ``|ΔL|`` so that the mean is not cancelled by signs). Pairs are consecutive points
  (i, i + 1), as in the paper, or all pairs i < k.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.geometry import check_array, check_int

Array = NDArray[np.float64]
Pairs = Literal["consecutive", "all"]


@dataclass(frozen=True)
class ErrorStats:
    """Statistics of a set of errors [m]; ``std`` is the sample standard deviation (n − 1).

    Attributes
    ----------
    max, mean, std, rms, p95 : float [m]
    n : int — number of errors
    """

    max: float
    mean: float
    std: float
    rms: float
    p95: float
    n: int

    def as_mm_dict(self) -> dict[str, float | int]:
        """The statistics in millimetres for reports and JSON: ``{"max_mm": …, "n": …}``."""
        return {
            "max_mm": self.max * 1e3,
            "mean_mm": self.mean * 1e3,
            "std_mm": self.std * 1e3,
            "rms_mm": self.rms * 1e3,
            "p95_mm": self.p95 * 1e3,
            "n": self.n,
        }


def error_stats(errors: ArrayLike) -> ErrorStats:
    """Statistics of a 1-D set of errors.

    Parameters
    ----------
    errors : array_like, shape (n,), n >= 2 [m]

    Raises
    ------
    DataError
        Not numbers, not 1-D, fewer than 2 values (the sample std needs two), or
        non-finite values.
    """
    e = check_array(errors, "errors", ("n",))
    if e.size < 2:
        raise DataError(f"errors: need at least 2 values for the sample std, got {e.size}")
    return ErrorStats(
        max=float(e.max()),
        mean=float(e.mean()),
        std=float(e.std(ddof=1)),
        rms=float(np.sqrt(np.mean(e**2))),
        p95=float(np.percentile(e, 95.0)),
        n=int(e.size),
    )


def _pair_points(model: ArrayLike, measured: ArrayLike) -> tuple[Array, Array]:
    m = check_array(model, "model", ("n_points", 3))
    p = check_array(measured, "measured", ("n_points", 3))
    if m.shape != p.shape:
        raise DataError(f"model and measured must have the same shape, got {m.shape} and {p.shape}")
    return m, p


def position_errors(model: ArrayLike, measured: ArrayLike) -> Array:
    """``|measured_i − model_i|``, shape (n_points,) [m]; both (n_points, 3) in one frame."""
    m, p = _pair_points(model, measured)
    return np.linalg.norm(p - m, axis=1)


def pair_indices(n_points: int, pairs: Pairs = "consecutive") -> tuple[NDArray, NDArray]:
    """Index arrays (i, k) of the point pairs: ``(j, j + 1)`` or all ``i < k``."""
    n_points = check_int(n_points, "n_points", lo=0)
    _check_pairs(pairs)
    if pairs == "consecutive":
        i = np.arange(n_points - 1)
        return i, i + 1
    if pairs == "all":
        i, k = np.triu_indices(n_points, k=1)
        return i, k
    return i, i  # unreachable: _check_pairs refused every other value


def _check_pairs(pairs: object) -> Pairs:
    if isinstance(pairs, str):
        if pairs == "consecutive":
            return "consecutive"
        if pairs == "all":
            return "all"
    raise DataError(f"pairs: expected 'consecutive' or 'all', got {pairs!r}")


def distance_errors(model: ArrayLike, measured: ArrayLike, pairs: Pairs = "consecutive") -> Array:
    """Signed distance errors ``ΔL = L_m − L`` per pair, shape (n_pairs,) [m].

    Parameters
    ----------
    model : array_like, shape (n_points, 3) — model (FK) positions [m]
    measured : array_like, shape (n_points, 3) — measured positions, any frame [m]
    pairs : {"consecutive", "all"}
    """
    _check_pairs(pairs)
    m, p = _pair_points(model, measured)
    i, k = pair_indices(m.shape[0], pairs)
    return np.linalg.norm(p[i] - p[k], axis=1) - np.linalg.norm(m[i] - m[k], axis=1)


def position_error_stats(model: ArrayLike, measured: ArrayLike) -> ErrorStats:
    """:class:`ErrorStats` of the position errors ``|measured_i − model_i|`` [m]."""
    return error_stats(position_errors(model, measured))


def distance_error_stats(
    model: ArrayLike, measured: ArrayLike, pairs: Pairs = "consecutive"
) -> ErrorStats:
    """:class:`ErrorStats` of the absolute distance errors ``|L_m − L|`` [m]."""
    return error_stats(np.abs(distance_errors(model, measured, pairs)))


__all__ = [
    "ErrorStats",
    "distance_error_stats",
    "distance_errors",
    "error_stats",
    "pair_indices",
    "position_error_stats",
    "position_errors",
]
