"""Checks of numeric command-line options: one line naming the option, before any work.

A count outside its range (``-n -3``, ``-n 1000000000``), a negative seed, a NaN or infinite
value, each is a usage error (exit 2), never a traceback or a run that exhausts memory.
"""

from __future__ import annotations

import math

from wirecal._errors import DataError

#: Seeds accepted by numpy's generators: integers in [0, 2**63).
MAX_SEED = 2**63 - 1


def check_count(value: int, option: str, minimum: int = 1, maximum: int = 1_000_000) -> int:
    """An integer count within ``[minimum, maximum]``."""
    if value < minimum:
        raise DataError(f"{option}: expected >= {minimum}, got {value}")
    if value > maximum:
        raise DataError(f"{option}: expected <= {maximum:,}, got {value:,}")
    return value


def check_seed(value: int, option: str = "--seed") -> int:
    """A seed of numpy's random generator: an integer >= 0."""
    if not 0 <= value <= MAX_SEED:
        raise DataError(f"{option}: expected an integer >= 0 (a random seed), got {value}")
    return value


def check_number(
    value: float,
    option: str,
    unit: str = "",
    *,
    minimum: float = 0.0,
    inclusive: bool = True,
) -> float:
    """A finite number >= ``minimum`` (> when not ``inclusive``)."""
    ok = math.isfinite(value) and (value >= minimum if inclusive else value > minimum)
    if not ok:
        rel = ">=" if inclusive else ">"
        suffix = f" {unit}" if unit else ""
        raise DataError(
            f"{option}: expected {rel} {minimum:g}{suffix} (a finite number), got {value}"
        )
    return value


__all__ = ["MAX_SEED", "check_count", "check_number", "check_seed"]
