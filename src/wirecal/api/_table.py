"""Plain-text tables for the ``repr`` of API results (what a notebook cell shows) and for
``summary()``: numbers in mm and degrees, the unit in the row label."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

MM_PER_M = 1e3
DEG_PER_RAD = 180.0 / math.pi


def num(value: Any, digits: int = 4) -> str:
    """A number with ``digits`` significant digits; ``—`` for None/NaN."""
    if value is None:
        return "—"
    v = float(value)
    if not math.isfinite(v):
        return "—" if math.isnan(v) else str(v)
    return f"{v:.{digits}g}"


def text_table(columns: Sequence[str], rows: Sequence[Sequence[Any]], title: str = "") -> str:
    """Columns padded to their widest cell; the first column left-aligned, the rest right."""
    cells = [[str(c) for c in columns], *[[str(c) for c in r] for r in rows]]
    widths = [max(len(r[k]) for r in cells) for k in range(len(columns))]

    def line(r: list[str]) -> str:
        parts = [r[0].ljust(widths[0])] + [
            c.rjust(w) for c, w in zip(r[1:], widths[1:], strict=True)
        ]
        return "  ".join(parts).rstrip()

    out = [title] if title else []
    out.append(line(cells[0]))
    out.append("  ".join("-" * w for w in widths))
    out.extend(line(r) for r in cells[1:])
    return "\n".join(out)


def unit_factor(unit: str) -> float:
    """SI value × factor = value in ``unit`` (``mm``, ``deg``, ``1``)."""
    return {"mm": MM_PER_M, "deg": DEG_PER_RAD}.get(unit, 1.0)
