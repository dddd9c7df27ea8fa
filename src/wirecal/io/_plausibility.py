"""Plausibility of measurement files (issue 13.2): well-formed values that cannot be right are
refused with a one-line reason naming the file, the line and the column.

* units: axis values whose range says radians under ``deg`` (or degrees under ``rad``);
  measured points or wire readings whose scale is ~1000× off what the robot's forward
  kinematics give under the declared length unit;
* axis values outside the robot's axis limits (unless the caller allows it);
* wire readings that are negative, outside the sensor's range, or unreachable at the pose
  (farther from the nominal model's reading than any placement error explains);
* rows that share a point id (repeated readings of one pose) but not their axis values.

Every check works on SI arrays (after the unit conversion); ``lines`` are the file lines of
the rows and ``label(k)`` names column ``k`` as the file does.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import NDArray

from wirecal._errors import DataError, FileFormatError

SCALE_LIMIT = 20.0  # a scale ratio beyond 20x (or below 1/20) is a unit mistake, not an error
SAMPLE = 2000  # rows used for the scale checks (evenly spread over the file)
MIN_SPAN = 0.02  # [m] pairs of poses closer than this by FK do not enter the scale check
READING_SLACK = 0.3  # [m] a reading this far from the nominal reading (or 20 % of it) ...
READING_SLACK_REL = 0.2  # ... cannot come from a rough rig placement: unreachable
DEFAULT_REPEAT_TOLERANCE = (math.radians(0.01), 1e-5)  # [rad], [m]

_UNIT_WORDS = {"mm": "millimetres", "m": "metres", "deg": "degrees", "rad": "radians"}


def _fail(file: str, line: int | str, column: str | None, message: str) -> FileFormatError:
    col = f", column {column}" if column else ""
    return FileFormatError(f"{file}: line {line}{col}: {message}")


def _sample(n: int) -> NDArray[np.int64]:
    return np.unique(np.linspace(0, n - 1, min(n, SAMPLE)).round().astype(np.int64))


def check_angle_units(
    file: str,
    raw: NDArray[np.float64],
    lines: NDArray[np.int64],
    labels: Sequence[str],
    unit: str,
    header_line: int,
    limits: NDArray[np.float64] | None = None,
    radians_check: bool = True,
) -> None:
    """``raw``: revolute axis values as in the file (n_rows, n_revolute), in ``unit``; with
    ``radians_check`` False only the "degrees under rad" direction is checked."""
    if raw.size == 0:
        return
    mag = np.abs(raw)
    if unit == "deg" and radians_check:
        spread = raw.max(axis=0) - raw.min(axis=0)
        # radians reach ±π, or up to ±2π on axes whose limits allow more than half a turn
        bound = math.pi
        if limits is not None:
            finite = np.where(np.isfinite(limits), np.abs(limits), 0.0).max()
            bound = max(math.pi, min(2 * math.pi, float(finite)))
        if mag.max() <= bound + 1e-9 and spread.max() >= 1.0:
            k = int(np.argmax(spread))
            raise _fail(
                file,
                f"{header_line} (header)",
                labels[k],
                f"the axis values all lie within ±{bound:.4g} (column range {spread[k]:.3g}): "
                "values look like radians; the file declares deg",
            )
    elif unit == "rad":
        allowed = np.full(raw.shape[1], 2 * math.pi)
        if limits is not None:
            finite = np.where(np.isfinite(limits), np.abs(limits), 0.0).max(axis=1)
            allowed = np.maximum(allowed, finite)
        over = mag > allowed + 1e-9
        if np.any(over):
            i, k = (int(v) for v in np.argwhere(over)[0])
            raise _fail(
                file,
                lines[i],
                labels[k],
                f"axis value {raw[i, k]:.6g} is more than a full turn: values look like "
                "degrees; the file declares rad",
            )


def check_limits(
    file: str,
    q: NDArray[np.float64],
    lines: NDArray[np.int64],
    labels: Sequence[str],
    limits: NDArray[np.float64],
    revolute: NDArray[np.bool_],
    robot_name: str,
) -> None:
    """Axis values (SI) inside the robot's limits (n_axes, 2) [rad or m]."""
    tol = 1e-9
    out = (q < limits[:, 0] - tol) | (q > limits[:, 1] + tol)
    if not np.any(out):
        return
    i, k = (int(v) for v in np.argwhere(out)[0])
    f, unit = (180.0 / math.pi, "deg") if revolute[k] else (1e3, "mm")
    lo, hi = limits[k] * f
    raise _fail(
        file,
        lines[i],
        labels[k],
        f"axis value {q[i, k] * f:.6g} {unit} is outside the limits [{lo:.6g}, {hi:.6g}] {unit} "
        f"of robot {robot_name!r} (pass allow_out_of_limits=True for deliberate use)",
    )


def check_repeats(
    file: str,
    q: NDArray[np.float64],
    point_ids: NDArray,
    lines: NDArray[np.int64],
    labels: Sequence[str],
    revolute: NDArray[np.bool_],
    tolerance: tuple[float, float],
) -> None:
    """Rows with one point id have the axis values of the first row of that id."""
    _, first, inverse = np.unique(point_ids, return_index=True, return_inverse=True)
    if first.size == len(point_ids):
        return
    ref = first[inverse.ravel()]
    tol = np.where(revolute, tolerance[0], tolerance[1])
    dq = np.abs(q - q[ref])
    bad = dq > tol
    if not np.any(bad):
        return
    i, k = (int(v) for v in np.argwhere(bad)[0])
    f, unit = (180.0 / math.pi, "deg") if revolute[k] else (1e3, "mm")
    raise _fail(
        file,
        lines[i],
        labels[k],
        f"point {point_ids[i].item()!r} repeats the pose of line {lines[ref[i]]}, but its axis "
        f"value differs by {dq[i, k] * f:.3g} {unit} (more than {tol[k] * f:.3g} {unit}); "
        "rows of one point id are repeated readings of one pose",
    )


def _look(ratio: float, unit: str) -> str:
    if ratio < 1 and unit == "mm":
        return "values look like metres; the file declares mm"
    if ratio > 1 and unit == "m":
        return "values look like millimetres; the file declares m"
    size = f"{ratio:.3g}× too large" if ratio > 1 else f"{1 / ratio:.3g}× too small"
    return f"values are {size} for {_UNIT_WORDS[unit]}, the unit the file declares"


def check_point_scale(
    file: str,
    points: NDArray[np.float64],
    fk: Callable[[NDArray[np.int64]], NDArray[np.float64]],
    header_line: int,
    labels: str,
    unit: str,
) -> None:
    """Distances between measured points against the same distances by nominal FK (frame
    free: a rigid motion does not change them)."""
    n = len(points)
    if n < 2:
        return
    s = _sample(n)
    f = fk(s)
    p = points[s]
    j = np.roll(np.arange(len(s)), len(s) // 2 or 1)
    df = np.linalg.norm(f - f[j], axis=1)
    dm = np.linalg.norm(p - p[j], axis=1)
    keep = df > MIN_SPAN
    if keep.sum() < 3:
        return
    ratio = float(np.median(dm[keep] / df[keep]))
    if ratio > SCALE_LIMIT or ratio < 1 / SCALE_LIMIT:
        raise _fail(
            file,
            f"{header_line} (header)",
            labels,
            f"the measured points are {ratio:.3g}× as far apart as the robot's forward "
            f"kinematics puts them: {_look(ratio, unit)}",
        )


#: [m] a measured point whose distances to the other points differ from the robot's own
#: (nominal FK, frame free) by more than this cannot be explained by kinematic errors, a
#: missing tool (< 0.5 m) or the measurement frame: a typo or a unit slip in that row.
ROW_DISTANCE_LIMIT = 1.0
_ROW_REFERENCES = 15  # rows every row is compared with (a bad one among them is outvoted)


def check_point_rows(
    file: str,
    points: NDArray[np.float64],
    tcp: NDArray[np.float64],
    lines: NDArray[np.int64],
    labels: str,
    unit: str,
) -> None:
    """Each measured point against the robot's reach: its distances to a few reference
    rows against the same distances by nominal FK ``tcp`` (n, 3) [m]. Distances do not
    depend on the measurement frame; the median over the references is not moved by one
    bad reference row."""
    n = len(points)
    if n < 3:
        return
    ref = np.unique(np.linspace(0, n - 1, min(n, _ROW_REFERENCES)).round().astype(np.int64))
    worst, worst_i, worst_d = 0.0, -1, 0.0
    for start in range(0, n, 65536):  # bounded memory on large files
        p, f = points[start : start + 65536], tcp[start : start + 65536]
        dm = np.linalg.norm(p[:, None, :] - points[ref][None, :, :], axis=2)
        df = np.linalg.norm(f[:, None, :] - tcp[ref][None, :, :], axis=2)
        gap = np.median(np.abs(dm - df), axis=1)
        i = int(np.argmax(gap))
        if gap[i] > worst:
            worst, worst_i, worst_d = float(gap[i]), start + i, float(np.median(df[i]))
    if worst > ROW_DISTANCE_LIMIT:
        scale = 1e3 if unit == "mm" else 1.0  # m to the file's unit
        raise _fail(
            file,
            int(lines[worst_i]),
            labels,
            f"the measured point is {worst * scale:.6g} {unit} off the distances to the other "
            f"points that the robot's kinematics allow (typically {worst_d * scale:.6g} {unit}): "
            "a typo or a unit slip in this row",
        )


def check_readings(
    file: str,
    readings: NDArray[np.float64],
    lines: NDArray[np.int64],
    labels: Sequence[str],
    unit: str,
    header_line: int,
    reading_range: tuple[float, float] | None = None,
    predicted: Callable[[NDArray[np.int64]], NDArray[np.float64] | None] | None = None,
    rig_name: str = "",
) -> None:
    """Wire readings [m]: not negative, inside the sensor range, on the scale of and close
    to the readings of the nominal robot and rig (``predicted(rows)``, (len(rows), n_wires))."""
    f = 1e3 if unit == "mm" else 1.0
    neg = readings < 0
    if np.any(neg):
        i, k = (int(v) for v in np.argwhere(neg)[0])
        raise _fail(
            file, lines[i], labels[k], f"wire reading {readings[i, k] * f:.6g} {unit} is negative"
        )
    pred = predicted(np.arange(len(readings))) if predicted is not None else None
    if pred is not None:
        s = _sample(len(readings))
        r, p = readings[s], pred[s]
        keep = np.isfinite(r) & (p > 0.05)
        if keep.sum() >= 3:
            ratio = float(np.median(r[keep] / p[keep]))
            if ratio > SCALE_LIMIT or ratio < 1 / SCALE_LIMIT:
                raise _fail(
                    file,
                    f"{header_line} (header)",
                    ", ".join(labels),
                    f"the wire readings are {ratio:.3g}× the readings of the nominal robot "
                    f"and rig: {_look(ratio, unit)}",
                )
    if reading_range is not None:
        lo, hi = reading_range
        tol = 1e-9 + 1e-9 * (abs(hi) if math.isfinite(hi) else 0.0)
        out = (readings < lo - tol) | (readings > hi + tol)
        if np.any(out):
            i, k = (int(v) for v in np.argwhere(out)[0])
            raise _fail(
                file,
                lines[i],
                labels[k],
                f"wire reading {readings[i, k] * f:.6g} {unit} is outside the sensor range "
                f"[{lo * f:.6g}, {hi * f:.6g}] {unit} of rig {rig_name!r}",
            )
    if pred is not None:
        with np.errstate(invalid="ignore"):
            far = np.abs(readings - pred) > np.maximum(READING_SLACK, READING_SLACK_REL * pred)
        if np.any(far):
            i, k = (int(v) for v in np.argwhere(far)[0])
            raise _fail(
                file,
                lines[i],
                labels[k],
                f"wire reading {readings[i, k] * f:.6g} {unit} cannot be reached at this pose: "
                f"the nominal robot and rig {rig_name!r} give {pred[i, k] * f:.6g} {unit}",
            )


PAIR_SLACK = 0.05  # [m] robot repeatability and pulley placement in the pair rule below


def check_reading_pairs(
    file: str,
    readings: NDArray[np.float64],
    lines: NDArray[np.int64],
    labels: Sequence[str],
    unit: str,
    rig,
) -> None:
    """Two wires read at one pose reach one point: the anchors of wires i and j cannot be
    farther apart than both wires together (tangent lengths, plus the pulleys' size):
    |a_i − a_j| ≤ L_i + L_j + 2 r_i + 2 r_j. Holds in every frame and needs no robot, so it
    also guards ``locate``; a whole file below it reads like metres declared as mm."""
    wires = getattr(rig, "wires", ())
    if len(wires) < 2 or len(wires) != readings.shape[1]:
        return
    f = 1e3 if unit == "mm" else 1.0
    raw = (readings - np.array([w.offset for w in wires])) / np.array([w.scale for w in wires])
    anchors = np.array([w.anchor for w in wires], dtype=float)
    radius = np.array([w.radius for w in wires], dtype=float)
    worst: tuple[float, int, int, int, float] | None = None
    for i in range(len(wires)):
        for j in range(i + 1, len(wires)):
            need = np.linalg.norm(anchors[i] - anchors[j]) - 2 * (radius[i] + radius[j])
            need -= PAIR_SLACK
            if need <= 0:
                continue
            with np.errstate(invalid="ignore"):
                short = raw[:, i] + raw[:, j] < need
            if np.any(short):
                row = int(np.argmax(short))
                share = float(np.mean(short[np.isfinite(raw[:, i] + raw[:, j])]))
                if worst is None or share > worst[0]:
                    worst = (share, row, i, j, need)
    if worst is None:
        return
    share, row, i, j, need = worst
    hint = ""
    if share > 0.5:
        total = raw[:, [i, j]].sum(axis=1)
        ratio = float(np.nanmedian(total) / need)
        hint = f"; the same in {share:.0%} of the rows: " + (
            _look(ratio, unit) if ratio < 1 / SCALE_LIMIT else "is it the right rig?"
        )
    raise _fail(
        file,
        lines[row],
        f"{labels[i]}, {labels[j]}",
        f"wire readings {readings[row, i] * f:.6g} and {readings[row, j] * f:.6g} {unit} "
        f"cannot both hold at one pose: the wires' pulleys of rig {rig.name!r} are "
        f"{(need + PAIR_SLACK) * f:.6g} {unit} apart (beyond the pulleys){hint}",
    )


def nominal_readings(robot, rig, q: NDArray[np.float64]):
    """``predicted(rows)`` for :func:`check_readings`: nominal readings at the rows' poses,
    or None where the nominal model cannot give them."""
    from wirecal.kinematics import tcp_positions
    from wirecal.measurement import rig_readings

    def predicted(rows: NDArray[np.int64]) -> NDArray[np.float64] | None:
        try:
            return rig_readings(rig, tcp_positions(robot, q[rows]))
        except DataError:
            return None

    return predicted
