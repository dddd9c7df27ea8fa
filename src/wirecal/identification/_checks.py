"""Checks of :func:`wirecal.identification.calibrate`'s arguments, and the free set."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from numpy.typing import NDArray

from wirecal._errors import DataError
from wirecal.identification._identifiability import parameter_class
from wirecal.identification._models import ResidualModel

METHODS = ("trf", "lm")
LOSSES = ("linear", "soft_l1", "huber", "cauchy")


def check_model(model: object) -> ResidualModel:
    if not isinstance(model, ResidualModel):
        raise DataError(f"model: expected a residual model, got {type(model).__name__}")
    return model


def _patterns(value: object, what: str) -> str | list[str] | None:
    if value is None or isinstance(value, str):
        return value
    try:
        items = list(value)  # type: ignore[call-overload]
    except TypeError:
        raise DataError(
            f"{what}: expected glob patterns (str or list of str), got {value!r}"
        ) from None
    if not all(isinstance(p, str) for p in items):
        raise DataError(f"{what}: expected glob patterns (str or list of str), got {value!r}")
    return items


def free_mask(
    model: ResidualModel,
    free: str | Iterable[str] | None = None,
    fix: str | Iterable[str] | None = None,
    *,
    tcp_only: bool = False,
) -> NDArray[np.bool_]:
    """The free parameters of ``model``: its default set (less its default fix) or ``free``,
    less ``fix``; glob patterns.

    ``tcp_only``: of the default set only the tool and the measurement frame and
    instrument (and the base when it is measured) — the robot's joints stay as given, as in
    a controller's TCP routine. Raises DataError when nothing is left free.
    """
    model = check_model(model)
    free = _patterns(free, "free")
    fix = _patterns(fix, "fix")
    if not isinstance(tcp_only, bool | np.bool_):
        raise DataError(f"tcp_only: expected True or False, got {tcp_only!r}")
    if tcp_only and free is not None:
        raise DataError("tcp_only frees the tool and the frame: give it or a free list, not both")
    if free is None:
        mask = model.layout.mask(free=model.default_free)
        if model.default_fix:
            mask &= ~model.layout.select(model.default_fix)
    else:
        mask = model.layout.mask(free=free)
    if tcp_only:
        mask &= np.array([parameter_class(n) != "joint" for n in model.layout.names])
    if fix is not None:
        mask &= ~model.layout.select(fix)
    if not mask.any():
        raise DataError(f"{model.name} model: no free parameters (check the free and fix lists)")
    return mask


def _positive(name: str, value: object, *, integer: bool = False) -> None:
    ok_type = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    if isinstance(value, bool) or not isinstance(value, ok_type):
        raise DataError(f"{name}: expected a {'whole ' if integer else ''}number, got {value!r}")
    if not (math.isfinite(float(value)) and value > 0):
        raise DataError(f"{name}: expected a finite number > 0, got {value!r}")


def check_options(
    *,
    method: object,
    loss: object,
    bounds: object,
    f_scale: object,
    max_nfev: object,
    outlier_k: object,
    tol: object,
    rtol: object,
) -> None:
    """DataError naming the first option of ``calibrate`` that is not valid."""
    if not isinstance(method, str) or method not in METHODS:
        raise DataError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if not isinstance(loss, str) or loss not in LOSSES:
        raise DataError(f"loss must be one of {', '.join(LOSSES)}, got {loss!r}")
    if bounds is not None and method == "lm":
        raise DataError("bounds need method 'trf' (Levenberg–Marquardt takes none)")
    if f_scale is not None:
        _positive("f_scale [m]", f_scale)
    if max_nfev is not None:
        _positive("max_nfev", max_nfev, integer=True)
    for name, value in (("outlier_k", outlier_k), ("tol", tol), ("rtol", rtol)):
        _positive(name, value)
