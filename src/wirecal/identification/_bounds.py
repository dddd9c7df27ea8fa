"""Bounds of the full parameter vector for :func:`wirecal.identification.calibrate`."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.identification._models import ResidualModel

Array = NDArray[np.float64]


def parameter_bounds(
    model: ResidualModel,
    bounds: tuple[ArrayLike, ArrayLike] | None,
    mask: NDArray[np.bool_],
    x0: Array,
) -> tuple[Array, Array]:
    """Lower and upper bound of every parameter (±inf without ``bounds``); DataError when a
    free parameter's bounds are not ordered or its nominal value lies outside them."""
    if bounds is None:
        return np.full(x0.shape, -np.inf), np.full(x0.shape, np.inf)
    try:
        lo, hi = (np.asarray(b, dtype=float) for b in bounds)
    except (TypeError, ValueError):
        raise DataError(
            "bounds: expected (lower, upper), each a number or one per parameter"
        ) from None
    for name, b in (("lower", lo), ("upper", hi)):
        if b.shape not in ((), x0.shape):
            raise DataError(
                f"bounds: {name} bound must be a number or {x0.size} values (one per "
                f"parameter of the {model.name} model), got shape {b.shape}"
            )
    lo, hi = np.broadcast_to(lo, x0.shape).copy(), np.broadcast_to(hi, x0.shape).copy()
    bad = np.flatnonzero(mask & ~(lo < hi))  # also catches NaN
    if bad.size:
        raise DataError(
            f"bounds: {model.layout.names[bad[0]]} needs lower < upper, got "
            f"[{lo[bad[0]]}, {hi[bad[0]]}]"
        )
    outside = np.flatnonzero(mask & ((x0 < lo) | (x0 > hi)))
    if outside.size:
        raise DataError(
            f"bounds: the nominal value of {model.layout.names[outside[0]]} lies outside its bounds"
        )
    return lo, hi
