"""Typed access to the blocks of a result mapping: a block of the wrong type is a
:class:`DataError` naming the result and the field."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wirecal._errors import DataError


def block(data: Mapping[str, Any], key: str, where: str) -> Mapping[str, Any] | None:
    """``data[key]`` as a mapping; ``None`` when absent."""
    value = data.get(key)
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise DataError(f"{where}: field '{key}': expected a mapping, got {type(value).__name__}")
    return value


def series(blk: Mapping[str, Any] | None, key: str, where: str) -> NDArray[np.float64] | None:
    """A list of numbers (``None`` = NaN) from ``blk[key]``; ``None`` when absent."""
    if blk is None or blk.get(key) is None:
        return None
    value = blk[key]
    if not isinstance(value, list) or not all(
        v is None or (isinstance(v, int | float) and not isinstance(v, bool)) for v in value
    ):
        raise DataError(f"{where}: field '{key}': expected a list of numbers")
    return np.array([np.nan if v is None else v for v in value], dtype=float)


def mean(values: NDArray[np.float64] | None) -> float | None:
    if values is None or not np.any(np.isfinite(values)):
        return None
    return float(np.nanmean(values))


def is_evaluation(data: Mapping[str, Any]) -> bool:
    """An evaluation-only result (``wirecal evaluate``): no identification in it."""
    return data.get("kind") == "evaluation" or data.get("model") == "evaluation"
