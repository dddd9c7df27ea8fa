"""Writing measurement CSV files and point lists (the counterpart of
:mod:`wirecal.io._measurements`): atomic, full precision, with the unit comment line that
the reader requires (DESIGN.md section 5)."""

from __future__ import annotations

import os
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.io._common import angle_factor, atomic_open, length_factor
from wirecal.io._measurements import POINT_NAMES, _check_sep
from wirecal.kinematics import RobotModel
from wirecal.measurement import Dataset


def _format(values: NDArray[np.float64], decimal: str) -> list[list[str]]:
    """Columns of text, shape (n_columns, n_rows); NaN becomes an empty cell."""
    # repr is the shortest text that reads back to the same float
    columns = [["" if v != v else repr(v) for v in col] for col in values.T.tolist()]
    if decimal == ",":
        columns = [[c.replace(".", ",") for c in col] for col in columns]
    return columns


def _quote(cell: str, sep: str) -> str:
    if sep in cell or '"' in cell or "\n" in cell or cell != cell.strip():
        return '"' + cell.replace('"', '""') + '"'
    return cell


def _write_table(
    path: str | os.PathLike[str],
    comment: str,
    header: list[str],
    columns: list[list[str]],
    sep: str,
    decimal: str,
) -> None:
    _check_sep(sep, decimal)
    lines = [f"# {comment}", sep.join(_quote(h, sep) for h in header)]
    lines += [sep.join(row) for row in zip(*columns, strict=True)]
    with atomic_open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write("\n".join(lines) + "\n")


def write_measurements(
    path: str | os.PathLike[str],
    dataset: Dataset,
    robot: RobotModel | None = None,
    *,
    length_unit: str = "mm",
    angle_unit: str = "deg",
    sep: str = ",",
    decimal: str = ".",
) -> None:
    """Write ``dataset`` as a measurement CSV file (atomically) that
    :func:`read_measurements` reads back.

    The first line declares the units (``# length_unit: mm, angle_unit: deg``). Columns:
    the axes, then ``x, y, z`` if the dataset has points, the wires if it has readings (empty
    cell = NaN), ``point``, and ``split`` if any row is marked. Values are written with full
    precision.

    Parameters
    ----------
    robot : RobotModel, optional
        Tells which axes are prismatic (written in ``length_unit``); its axis names must be
        the dataset's. Without it every axis is written in ``angle_unit``.
    """
    lf, af = length_factor(length_unit), angle_factor(angle_unit)
    revolute = np.ones(dataset.n_axes, dtype=bool)
    if robot is not None:
        if robot.axis_names != dataset.axis_names:
            raise DataError(
                f"write_measurements: robot axes {robot.axis_names} differ from the dataset's "
                f"{dataset.axis_names}"
            )
        revolute = robot.revolute_axes
    header = list(dataset.axis_names)
    columns = _format(dataset.q / np.where(revolute, af, lf), decimal)
    if dataset.points is not None:
        header += list(POINT_NAMES)
        columns += _format(dataset.points / lf, decimal)
    if dataset.readings is not None:
        header += list(dataset.wire_names)
        columns += _format(dataset.readings / lf, decimal)
    header.append("point")
    columns.append([_quote(str(v), sep) for v in dataset.point_ids.tolist()])
    if np.any(dataset.split != ""):
        header.append("split")
        columns.append(dataset.split.tolist())
    _write_table(
        path, f"length_unit: {length_unit}, angle_unit: {angle_unit}", header, columns, sep, decimal
    )


def write_points(
    path: str | os.PathLike[str],
    points: ArrayLike,
    *,
    point_ids: ArrayLike | None = None,
    extra_columns: Mapping[str, ArrayLike] | None = None,
    length_unit: str = "mm",
    sep: str = ",",
    decimal: str = ".",
) -> None:
    """Write points (e.g. located TCP points) as ``point, x, y, z[, extra…]`` atomically.

    Parameters
    ----------
    points : array_like, shape (n_points, 3)
        Points [m], written in ``length_unit``.
    point_ids : array_like, shape (n_points,), optional
        Default ``0 … n_points − 1``.
    extra_columns : mapping of str to array_like, shape (n_points,), optional
        Further numeric columns, written as given (name them with their unit, e.g.
        ``residual_mm``).
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3:
        raise DataError(f"write_points: points must have shape (n_points, 3), got {pts.shape}")
    n = pts.shape[0]
    ids = np.arange(n) if point_ids is None else np.asarray(point_ids)
    if ids.shape != (n,):
        raise DataError(f"write_points: point_ids must have shape ({n},), got {ids.shape}")
    header = ["point", *POINT_NAMES]
    columns = [[_quote(str(v), sep) for v in ids.tolist()]]
    columns += _format(pts / length_factor(length_unit), decimal)
    for key, values in (extra_columns or {}).items():
        col = np.asarray(values, dtype=float)
        if col.shape != (n,):
            raise DataError(f"write_points: column {key!r} must have shape ({n},), got {col.shape}")
        header.append(str(key))
        columns += _format(col[:, None], decimal)
    _write_table(path, f"length_unit: {length_unit}", header, columns, sep, decimal)
