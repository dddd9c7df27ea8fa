"""Argument checks shared by every layer: numbers, arrays, points, rotations, transforms.

Each checker converts its argument to float64 (or int/float for scalars) and raises a
:class:`~wirecal._errors.DataError` (or the error class the caller passes, e.g.
:class:`~wirecal._errors.ModelError` for model fields) whose one-line message names the
argument, the expected shape and unit, and what came. The checks are vector operations,
O(size) with no Python loop over rows, so that they can guard hot paths such as FK.

Strings, None, booleans and arrays of objects that are not numbers are refused rather than
converted: ``"1.5"`` is a typo more often than a number.
"""

from __future__ import annotations

import numbers
from collections.abc import Sequence
from typing import Any, TypeVar, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError, WirecalError

Array = NDArray[np.float64]
_T = TypeVar("_T")
Shape = Sequence[int | str | None]

#: Tolerance of the rigidity checks on rotations and transforms (orthonormality, det = +1).
RIGID_TOL = 1e-6


_KIND = {"b": "booleans", "c": "complex numbers", "U": "text", "S": "bytes", "M": "dates"}


def _got(value: object) -> str:
    if value is None:
        return "None"
    if isinstance(value, (str, bytes)):
        text = value if isinstance(value, str) else value.decode("latin-1")
        return f"the string {text[:40]!r}"
    if isinstance(value, np.ndarray):
        return f"an array of {value.dtype} with shape {value.shape}"
    return f"a {type(value).__name__}"


def _unit(unit: str) -> str:
    return f" [{unit}]" if unit else ""


def _shape_text(shape: Shape) -> str:
    parts = ["n" if s is None else str(s) for s in shape]
    return "(" + ", ".join(parts) + ("," if len(parts) == 1 else "") + ")"


def as_float_array(
    value: ArrayLike, name: str, expected: str, error: type[WirecalError] = DataError
) -> Array:
    """``value`` as a float64 array; None, strings, booleans and non-numbers are refused."""
    if isinstance(value, np.ndarray) and value.dtype == np.float64:
        return value  # the fast path of hot loops
    if value is None or isinstance(value, (str, bytes)):
        raise error(f"{name}: expected {expected}, got {_got(value)}")
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        raise error(f"{name}: expected {expected}, got {_got(value)} of unequal rows") from None
    kind = arr.dtype.kind
    if kind == "f" or kind in "iu":
        return arr.astype(np.float64, copy=False)
    if kind == "O":
        # a list holding None or text (a missing or mistyped cell) is not silently NaN
        types = {type(v) for v in arr.ravel().tolist()}
        if all(issubclass(t, numbers.Real) and not issubclass(t, bool) for t in types):
            try:
                return arr.astype(np.float64)
            except (TypeError, ValueError, OverflowError):
                pass
        what = "values of type " + ", ".join(sorted(t.__name__ for t in types))
    else:
        what = _KIND.get(kind, f"{arr.dtype} values")
    raise error(f"{name}: expected {expected}, got {what} ({_got(value)})")


def check_finite(
    arr: Array,
    name: str,
    unit: str = "",
    *,
    allow_nan: bool = False,
    allow_inf: bool = False,
    error: type[WirecalError] = DataError,
) -> Array:
    """Refuse NaN (unless ``allow_nan``) and ±inf (unless ``allow_inf``); name the first
    bad entry (``row i`` for a batch of rows)."""
    if allow_nan and allow_inf:
        return arr
    if not allow_nan and np.isfinite(arr).all():
        return arr  # the fast path: no index search
    if allow_nan:
        bad = np.isinf(arr)
    elif allow_inf:
        bad = np.isnan(arr)
    else:
        bad = ~np.isfinite(arr)
    if not bad.any():
        return arr
    idx = np.unravel_index(int(np.flatnonzero(bad)[0]), arr.shape)
    if arr.ndim == 0:
        raise error(f"{name}: expected a finite number{_unit(unit)}, got {float(arr)}")
    if arr.ndim == 1:
        where = f"entry {idx[0]}"
        got = f"{float(arr[idx])}"
    else:
        where = f"row {idx[0]}"
        got = f"{np.asarray(arr[idx[0]]).tolist()}"
    raise error(f"{name}: {where} is not finite{_unit(unit)}: {got}")


def check_array(
    value: ArrayLike,
    name: str,
    shape: Shape | None = None,
    *,
    unit: str = "",
    allow_nan: bool = False,
    allow_inf: bool = False,
    error: type[WirecalError] = DataError,
) -> Array:
    """A finite float64 array of ``shape`` (``None`` entries: any size; ``None`` for the
    whole shape: any shape); string entries name a size in the message only (any size)."""
    want = "numbers" if shape is None else f"numbers of shape {_shape_text(shape)}"
    arr = as_float_array(value, name, want + _unit(unit), error)
    if shape is not None:
        ok = arr.ndim == len(shape) and all(
            not isinstance(s, int) or n == s for n, s in zip(arr.shape, shape, strict=False)
        )
        if not ok:
            raise error(
                f"{name}: expected shape {_shape_text(shape)}, got shape {arr.shape}"
                + (f" (values in {unit})" if unit else "")
            )
    return check_finite(arr, name, unit, allow_nan=allow_nan, allow_inf=allow_inf, error=error)


def check_vector(
    value: ArrayLike,
    name: str,
    size: int,
    *,
    unit: str = "",
    allow_inf: bool = False,
    error: type[WirecalError] = DataError,
) -> Array:
    """A finite vector of ``size`` numbers, shape (size,)."""
    return check_array(value, name, (size,), unit=unit, allow_inf=allow_inf, error=error)


def check_points(
    points: ArrayLike, name: str = "points", min_points: int = 1, *, unit: str = "m"
) -> Array:
    """Validate a point array and return it as float64 of shape (n_points, 3).

    Raises
    ------
    DataError
        Wrong type or shape, non-finite values (naming the first bad row), or fewer than
        ``min_points`` points.
    """
    p = check_array(points, name, ("n_points", 3), unit=unit)
    min_points = check_int(min_points, "min_points", lo=0)
    if p.shape[0] < min_points:
        raise DataError(f"{name}: need at least {min_points} points, got {p.shape[0]}")
    return p


def check_batch(
    value: ArrayLike,
    name: str,
    tail: tuple[int, ...],
    *,
    unit: str = "",
    n: int | None = None,
    error: type[WirecalError] = DataError,
) -> Array:
    """One item of shape ``tail`` or a batch ``(n, *tail)``; returned as a batch.

    With ``n`` given a single item is repeated ``n`` times and a batch must have n rows.
    """
    shape_text = _shape_text(tail) + " or " + _shape_text(("n", *tail))
    arr = as_float_array(value, name, f"numbers of shape {shape_text}{_unit(unit)}", error)
    if arr.shape == tail:
        arr = arr[None] if n is None else np.broadcast_to(arr, (n, *tail))
    if arr.ndim != len(tail) + 1 or arr.shape[1:] != tail or (n is not None and len(arr) != n):
        rows = "n" if n is None else str(n)
        raise error(
            f"{name}: expected shape {_shape_text(tail)} or {_shape_text((rows, *tail))}, "
            f"got shape {arr.shape}" + (f" (values in {unit})" if unit else "")
        )
    return check_finite(arr, name, unit, error=error)


def _rigid_rows(rot: Array, tol: float) -> NDArray[np.bool_]:
    """Per item of a (n, 3, 3) batch: orthonormal with det +1 (within ``tol``)."""
    gram = np.einsum("nji,njk->nik", rot, rot)
    ortho = np.all(np.abs(gram - np.eye(3)) <= tol, axis=(1, 2))
    return ortho & (np.linalg.det(rot) > 0.0)


def _square_stack(
    value: ArrayLike, name: str, size: int, batch: bool, what: str, plural: str
) -> Array:
    """A finite (size, size) matrix, or with ``batch`` a finite stack (..., size, size)."""
    expected = f"{size}x{size} {plural}, shape (..., {size}, {size})"
    if not batch:
        expected = f"a {size}x{size} {what}"
    m = as_float_array(value, name, expected)
    square = (size, size)
    if (m.shape != square) if not batch else (m.ndim < 2 or m.shape[-2:] != square):
        raise DataError(f"{name}: expected {expected}, got shape {m.shape}")
    return check_finite(m, name)


def _refuse_first(bad: NDArray[np.bool_], flat: Array, name: str, stacked: bool, what: str):
    """Raise for the first item where ``bad``, naming it in a stack."""
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        where = f" (item {i})" if stacked else ""
        raise DataError(f"{name}{where}: expected {what}, got {np.round(flat[i], 6).tolist()}")


def check_rotation(
    value: ArrayLike,
    name: str = "rotation",
    *,
    batch: bool = False,
    n: int | None = None,
    tol: float = RIGID_TOL,
) -> Array:
    """A proper rotation matrix (3, 3); with ``batch`` any stack of them (..., 3, 3); with
    ``n`` one matrix (repeated) or exactly (n, 3, 3), returned as (n, 3, 3)."""
    if n is not None:
        r = check_batch(value, name, (3, 3), n=n)
    else:
        r = _square_stack(value, name, 3, batch, "rotation matrix", "rotation matrices")
    flat = r.reshape(-1, 3, 3)
    what = f"a rotation matrix (orthonormal, det = +1 within {tol:g})"
    _refuse_first(~_rigid_rows(flat, tol), flat, name, r.ndim > 2, what)
    return r


def check_transform(
    value: ArrayLike, name: str = "transform", *, batch: bool = False, tol: float = RIGID_TOL
) -> Array:
    """A rigid homogeneous transform (4, 4) — rotation block orthonormal with det +1, last
    row (0, 0, 0, 1) — or with ``batch`` any stack of them, shape (..., 4, 4).

    A (3, 4) matrix, a scaled or sheared block or a projective last row is refused: a
    transform that is not rigid moves points to wrong places without any error later.
    """
    t = _square_stack(value, name, 4, batch, "transform", "transforms")
    flat = t.reshape(-1, 4, 4)
    last = np.all(np.abs(flat[:, 3] - [0.0, 0.0, 0.0, 1.0]) <= tol, axis=1)
    what = (
        f"a rigid 4x4 transform (rotation block orthonormal with det = +1 within {tol:g}, "
        "last row 0 0 0 1)"
    )
    _refuse_first(~(last & _rigid_rows(flat[:, :3, :3], tol)), flat, name, t.ndim > 2, what)
    return t


def check_scalar(
    value: object,
    name: str,
    *,
    unit: str = "",
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    allow_inf: bool = False,
    error: type[WirecalError] = DataError,
) -> float:
    """A finite real number (``allow_inf``: ±inf too) within ``[lo, hi]`` (``lo_open``:
    strictly above ``lo``)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.ndarray)):
        raise error(f"{name}: expected a number{_unit(unit)}, got {_got(value)}")
    arr = np.asarray(value)
    if arr.shape != () or arr.dtype.kind not in "iuf":
        raise error(f"{name}: expected one number{_unit(unit)}, got {_got(value)}")
    x = float(arr)
    if np.isnan(x) or (np.isinf(x) and not allow_inf):
        raise error(f"{name}: expected a finite number{_unit(unit)}, got {x}")
    below = lo is not None and (x <= lo if lo_open else x < lo)
    if below or (hi is not None and x > hi):
        low = "" if lo is None else (f"> {lo:g}" if lo_open else f">= {lo:g}")
        high = "" if hi is None else f"<= {hi:g}"
        bounds = " and ".join(b for b in (low, high) if b)
        raise error(f"{name}: expected a number {bounds}{_unit(unit)}, got {x:g}")
    return x


def check_int(
    value: object,
    name: str,
    *,
    lo: int | None = None,
    hi: int | None = None,
    error: type[WirecalError] = DataError,
) -> int:
    """A whole number (an integral float such as 5.0 is accepted) within ``[lo, hi]``."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (numbers.Real, np.ndarray)):
        raise error(f"{name}: expected a whole number, got {_got(value)}")
    arr = np.asarray(value)
    if arr.shape != () or arr.dtype.kind not in "iuf":
        raise error(f"{name}: expected one whole number, got {_got(value)}")
    x = float(arr)
    if not np.isfinite(x) or x != np.floor(x):
        raise error(f"{name}: expected a whole number, got {x:g}")
    if (lo is not None and x < lo) or (hi is not None and x > hi):
        bounds = " and ".join(
            b for b in ("" if lo is None else f">= {lo}", "" if hi is None else f"<= {hi}") if b
        )
        raise error(f"{name}: expected a whole number {bounds}, got {int(x)}")
    return int(x)


@overload
def check_instance(value: object, cls: type[_T], name: str) -> _T: ...
@overload
def check_instance(value: object, cls: tuple[type, ...], name: str) -> Any: ...
def check_instance(value: object, cls: type | tuple[type, ...], name: str) -> Any:
    """``value``, refused when it is not a ``cls`` (e.g. a robot name where a RobotModel is
    expected) with a message naming the argument and the expected type."""
    if not isinstance(value, cls):
        names = " or ".join(c.__name__ for c in (cls if isinstance(cls, tuple) else (cls,)))
        raise DataError(f"{name}: expected a {names}, got {_got(value)}")
    return value


__all__ = [
    "RIGID_TOL",
    "as_float_array",
    "check_array",
    "check_batch",
    "check_finite",
    "check_instance",
    "check_int",
    "check_points",
    "check_rotation",
    "check_scalar",
    "check_transform",
    "check_vector",
]
