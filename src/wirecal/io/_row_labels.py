"""The pose ids and the calibration/validation split of a measurement file's rows (the
``point`` and ``split`` columns, or a ``validation=<expression>`` mapping)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from wirecal._errors import DataError
from wirecal.measurement import SPLITS

if TYPE_CHECKING:
    from wirecal.io._measurements import Columns

#: The mapping key that marks validation rows by an expression (``validation=step%2``).
VALIDATION = "validation"


def point_ids_of(cols: Columns, point_column: str, n: int) -> NDArray:
    """The point ids of the file's rows; without the column each row its own id 0 … n − 1
    (the :class:`Dataset` default)."""
    if not cols.has(point_column):
        return np.arange(n)
    table, e = cols.table, cols.exprs[point_column]
    if not e.is_column:
        v = cols.values([point_column], ["point id"], [False])[:, 0]
        return v.astype(np.int64) if np.all(v == np.round(v)) else v
    ints = table.integers(e.columns[0])
    if ints is not None:
        return ints
    ids = table.strings(e.columns[0])
    empty = ids == ""
    if np.any(empty):
        raise table.error("empty point id", int(np.argmax(empty)), e.columns[0])
    return ids


def split_of(cols: Columns, split_column: str, n: int) -> NDArray[np.str_]:
    """The split of the file's rows; without a split column every row unmarked ``''``
    (the :class:`Dataset` default)."""
    table = cols.table
    if cols.has(VALIDATION):
        if cols.has(split_column):
            raise table.error(
                f"give either a {split_column!r} column or a 'validation' expression, not both"
            )
        v = cols.values([VALIDATION], ["validation mark"], [False])[:, 0]
        return np.where(v != 0, "validation", "calibration")
    if not cols.has(split_column):
        return np.full(n, "", dtype="<U11")
    e = cols.exprs[split_column]
    if not e.is_column:
        raise DataError(
            f"columns: {split_column!r} must name a column; use 'validation=<expression>' to "
            "mark validation rows by an expression"
        )
    codes, bad = table.codes(e.columns[0], SPLITS)
    if bad is not None:
        got = table.cells(e.columns[0])[bad]
        raise table.error(
            f"expected 'calibration', 'validation' or empty, got {got!r}",
            bad,
            e.columns[0],
        )
    return np.asarray(SPLITS, dtype="<U11")[codes]
