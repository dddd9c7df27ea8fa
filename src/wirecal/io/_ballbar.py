"""Ball-bar files (``kind: ballbar``): load and write the YAML form of a
:class:`~wirecal.measurement.BallBar`. Units are converted here; the model inside is SI.

A file::

    kind: ballbar
    name: ballbar
    length_unit: mm
    pivot: [1500, 0, 0]        # centre of the pivot ball in the robot base frame
    offset: 0                  # length error of the bar's zero setting (nominally 0)
    scale: 1                   # transducer scale (nominally 1)
    range: [500, 2000]         # telescoping stroke [min, max] of the bar length
    reading: bar               # the data column of the readings (and parameter prefix)
    noise: {sigma: 0.001, linearity: 0, resolution: 0}   # optional

A reading is the bar's length between the ball centres, ``offset + scale·|TCP − pivot|``;
its parameters are ``bar.pivot.x|y|z``, ``bar.offset``, ``bar.scale``. ``angle_unit`` may be
given (rig files carry one) but nothing in the file is an angle. Values implausible for the
declared length unit are refused unless the file says ``check_units: false``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from wirecal._errors import FileFormatError, ModelError
from wirecal.io._common import (
    Fields,
    Marks,
    declared_unit,
    from_si,
    length_factor,
    to_si,
)
from wirecal.measurement import BallBar, WireNoise

_KEYS = (
    "kind",
    "name",
    "length_unit",
    "angle_unit",
    "check_units",
    "pivot",
    "offset",
    "scale",
    "range",
    "reading",
    "noise",
    "source",
    "notes",
)
_NOISE_KEYS = ("sigma", "linearity", "resolution")
_OVERRIDE = "if they are meant, add 'check_units: false' to the file"


def ballbar_from_dict(data: Any, file: str = "<ballbar>", *, marks: Marks | None = None) -> BallBar:
    """Build a :class:`BallBar` from the parsed YAML mapping (units converted to SI)."""
    top = Fields(data, file, marks=marks)
    top.check_keys(_KEYS)
    lu = declared_unit(top, "length_unit", ("mm", "m"))
    if top.has("angle_unit"):
        declared_unit(top, "angle_unit", ("deg", "rad"))
    name = top.string("name", Path(file).stem)
    pivot = tuple(to_si(v, lu) for v in top.vector("pivot", 3))
    scale = top.number("scale", 1.0)
    if scale <= 0:
        raise top.error("scale", f"expected a scale > 0, got {scale}")
    lo, hi = top.vector("range", 2) if top.has("range") else (0.0, math.inf)
    if not lo < hi:
        raise top.error("range", f"expected [min, max] with min < max, got [{lo}, {hi}]")
    reading = top.string("reading", "bar")
    if not reading.isidentifier():
        raise top.error("reading", f"expected a column name like 'bar', got {reading!r}")
    noise = None
    if top.has("noise"):
        nf = top.sub("noise")
        nf.check_keys(_NOISE_KEYS, "noise field")
        try:
            noise = WireNoise(**{k: to_si(nf.number(k, 0.0), lu) for k in _NOISE_KEYS})
        except ModelError as exc:
            raise top.error("noise", str(exc)) from None
    reading_range = (to_si(lo, lu), to_si(hi, lu))
    if top.flag("check_units", True):
        problem = ballbar_unit_problem(pivot, reading_range, lu)
        if problem is not None:
            raise top.error(*problem, at_key=True)
    try:
        return BallBar(
            name=name,
            pivot=pivot,
            offset=to_si(top.number("offset", 0.0), lu),
            scale=scale,
            reading_range=reading_range,
            noise=noise,
            reading=reading,
        )
    except ModelError as exc:
        raise FileFormatError(f"{file}: {exc}") from None


def ballbar_unit_problem(
    pivot: tuple[float, ...], reading_range: tuple[float, float], lu: str
) -> tuple[str, str] | None:
    """(field, reason) when the lengths (SI) look like metres under ``mm`` (every pivot and
    range value below 20) or millimetres under ``m`` (one above 100); else None."""
    per = length_factor(lu)
    lengths = [abs(v) / per for v in (*pivot, *reading_range) if math.isfinite(v)]
    largest = max(lengths, default=0.0)
    if lu == "mm" and 0.0 < largest < 20.0:
        return (
            "pivot",
            f"the lengths look like metres (largest pivot or range value is {largest:g}), "
            f"but the file declares length_unit: mm; {_OVERRIDE}",
        )
    if lu == "m" and largest > 100.0:
        return (
            "pivot",
            f"the lengths look like millimetres (largest pivot or range value is "
            f"{largest:g}), but the file declares length_unit: m; {_OVERRIDE}",
        )
    return None


def ballbar_to_dict(bar: BallBar, length_unit: str = "mm", angle_unit: str = "deg") -> dict:
    """The YAML mapping of ``bar`` in the given length unit (full float precision)."""
    length_factor(length_unit)

    def lf(v: float) -> float:
        return float(from_si(v, length_unit))

    out: dict[str, Any] = {
        "kind": BallBar.kind,
        "name": bar.name,
        "length_unit": length_unit,
        "pivot": [lf(v) for v in bar.pivot],
        "offset": lf(bar.offset),
        "scale": float(bar.scale),
    }
    if ballbar_unit_problem(bar.pivot, bar.reading_range, length_unit):
        out["check_units"] = False  # written from a model: the units are right as declared
    lo, hi = bar.reading_range
    if lo != 0.0 or math.isfinite(hi):
        out["range"] = [lf(lo), lf(hi)]
    out["reading"] = bar.reading
    if bar.noise is not None:
        n = bar.noise

        def first(v: float | tuple[float, ...]) -> float:
            return float(v[0]) if isinstance(v, tuple) else float(v)

        out["noise"] = {
            "sigma": lf(first(n.sigma)),
            "linearity": lf(first(n.linearity)),
            "resolution": lf(n.resolution),
        }
    return out
