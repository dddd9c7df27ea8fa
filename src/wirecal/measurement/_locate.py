"""Locate: wire readings to points, batched over rows (DESIGN.md §4 "Locate").

Per row: a closed-form trilateration that ignores the pulleys (r = 0), corrected twice for
the pulley wrap, gives a start on the side of the rig's xy-plane the rig declares, and its
mirror image across that plane a second start. A batched Levenberg–Marquardt on the full
pulley model runs from both (one 3×3 solve per row, start and iteration, vectorised; rows
leave the batch as they converge). The solution kept is the best converged one on the
declared side; a row whose solves converged only on the other side is tried once more from
the reflections of those solutions. A row located within :data:`AMBIGUITY_HEIGHT` of the
plane is searched for a second solution on the declared side (starts at a quarter and four
times its height); where one fits as well, the row is ``ambiguous`` and keeps no point. Rows
with fewer than three readings are reported, not
guessed; with more than three the solve is least squares (S14). Readings no point can
produce are errors naming the row and the wire; a row that cannot be located keeps a NaN
point, a status and a sentence saying why (:attr:`LocateResult.reason`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Integral, Real

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.measurement._rig import WireRig, rig_jacobians
from wirecal.measurement._system import MeasurementSystem
from wirecal.measurement._wire import evaluate_wires

Array = NDArray[np.float64]

#: Status values of :attr:`LocateResult.status`.
STATUSES = ("ok", "too_few_readings", "not_converged", "off_side", "ambiguous")

#: Rows located closer than this to the rig's xy-plane [m] are searched for a second
#: solution on the declared side (close to the plane the pulley wrap can fold the readings
#: so that two points there produce the same readings).
AMBIGUITY_HEIGHT = 0.1

#: Distance from the rig's xy-plane [m] within which a solution counts as on either side:
#: there the two mirror solutions coincide to within the precision of the solve.
SIDE_TOLERANCE = 1e-9

# Damping beyond which a row's LM is stuck (no step lowers the cost any more).
_STUCK_DAMPING = 1e10


@dataclass(frozen=True)
class LocateResult:
    """Located points and per-row diagnostics (SI units).

    Attributes
    ----------
    points : ndarray, shape (n_rows, 3) — points in the base frame [m]; NaN unless ok
    points_in_rig : ndarray, shape (n_rows, 3) — the same points in the rig frame [m]
    residual : ndarray, shape (n_rows,) — RMS of reading residuals at the solution [m]
    condition : ndarray, shape (n_rows,) — condition number of ∂readings/∂point
    dilution : ndarray, shape (n_rows,) — √tr((JᵀJ)⁻¹): position error [m] per metre of
        reading noise (like a GPS PDOP)
    n_readings : ndarray of int, shape (n_rows,)
    iterations : ndarray of int, shape (n_rows,) — LM iterations of the solve kept
    status : ndarray of str, shape (n_rows,) — one of :data:`STATUSES`: ``ok``,
        ``too_few_readings``, ``not_converged``, ``off_side`` (the readings fit only points on
        the other side), ``ambiguous`` (two points on the declared side fit them)
    reason : ndarray of str, shape (n_rows,) — empty where ok, else one sentence saying why
        the row has no point
    """

    points: Array
    points_in_rig: Array
    residual: Array
    condition: Array
    dilution: Array
    n_readings: NDArray[np.int_]
    iterations: NDArray[np.int_]
    status: NDArray[np.str_]
    reason: NDArray[np.str_]

    @property
    def ok(self) -> NDArray[np.bool_]:
        """Rows located and converged on the declared side."""
        return self.status == "ok"


def _label(rows: Sequence[object] | None, i: int, source: str = "") -> str:
    row = f"row {rows[i] if rows is not None else i}"
    return f"{source}: {row}" if source else row


def _as_readings(rig: object, readings: ArrayLike) -> Array:
    if not isinstance(rig, WireRig):
        if isinstance(rig, MeasurementSystem):
            raise DataError(
                f"system {rig.name!r} ({rig.kind}, {rig.n_readings} reading(s) per pose) "
                "does not locate points: only a wire rig of three or more wires does"
            )
        raise DataError(f"rig: expected a WireRig, got {type(rig).__name__}")
    try:
        x = np.asarray(readings)
    except (ValueError, TypeError) as exc:  # ragged nested lists
        raise DataError(f"readings: expected an array of numbers [m] ({exc})") from None
    if x.dtype == bool or not (
        np.issubdtype(x.dtype, np.floating) or np.issubdtype(x.dtype, np.integer)
    ):
        raise DataError(f"readings: expected numbers [m], got an array of {x.dtype}")
    return x.astype(float)


def _check_options(n: int, rows, source, max_iterations, xtol) -> None:
    if rows is not None:
        if isinstance(rows, str | bytes) or not hasattr(rows, "__len__"):
            raise DataError(f"rows: expected a sequence of {n} row labels, got {rows!r}")
        if len(rows) != n:
            raise DataError(f"rows: expected {n} row labels (one per reading row), got {len(rows)}")
    if not isinstance(source, str):
        raise DataError(f"source: expected a file name (str), got {type(source).__name__}")
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, Integral):
        raise DataError(f"max_iterations: expected an integer, got {max_iterations!r}")
    if int(max_iterations) < 1:
        raise DataError(f"max_iterations: expected >= 1, got {max_iterations}")
    if isinstance(xtol, bool) or not isinstance(xtol, Real) or not (0 < float(xtol) < math.inf):
        raise DataError(f"xtol: expected a positive finite number [m], got {xtol!r}")


def _check_readings(rig: WireRig, x: Array, rows: Sequence[object] | None, source: str) -> Array:
    """Validate readings; return raw wire lengths (l − offset)/scale, NaN = not measured."""
    names = rig.wire_names
    if x.ndim != 2 or x.shape[1] != rig.n_wires:
        raise DataError(
            f"readings: expected shape (n_rows, {rig.n_wires}) with one column per wire "
            f"({', '.join(names)}), got {x.shape}"
        )
    anchors, _, radii, offsets, scales = rig.arrays()
    bad = np.isinf(x)
    if np.any(bad):
        i, k = (int(v[0]) for v in np.nonzero(bad))
        raise DataError(f"{_label(rows, i, source)}, wire {names[k]!r}: reading is {x[i, k]}")
    lo, hi = rig.reading_range
    out = (x < lo) | (x > hi)
    if np.any(out):
        i, k = (int(v[0]) for v in np.nonzero(out))
        raise DataError(
            f"{_label(rows, i, source)}, wire {names[k]!r}: reading {x[i, k] * 1e3:.3f} mm "
            f"outside the sensor range [{lo * 1e3:.3f}, {hi * 1e3:.3f}] mm"
        )
    raw = (x - offsets) / scales
    neg = raw < 0
    if np.any(neg):
        i, k = (int(v[0]) for v in np.nonzero(neg))
        raise DataError(
            f"{_label(rows, i, source)}, wire {names[k]!r}: reading {x[i, k] * 1e3:.3f} mm "
            f"is below the wire's offset {offsets[k] * 1e3:.3f} mm (negative wire length)"
        )
    # A wire path is at least the straight distance |P − A| and at most |P − A| + (2π + 1) r,
    # so two readings can differ by at most the anchor distance plus that slack.
    gap = np.linalg.norm(anchors[:, None] - anchors[None], axis=-1)
    slack = (2 * np.pi + 1) * radii
    for k in range(rig.n_wires):  # loop over wires (a handful), not rows
        diff = raw[:, k, None] - raw
        far = diff > gap[k] + slack[k] + 1e-9
        if np.any(far):
            i, j = (int(v[0]) for v in np.nonzero(far))
            raise DataError(
                f"{_label(rows, i, source)}: readings of wires {names[k]!r} and {names[j]!r} "
                f"differ by {diff[i, j] * 1e3:.3f} mm but their anchors are "
                f"{gap[k, j] * 1e3:.3f} mm apart: no point can produce them"
            )
    return raw


def _trilaterate(anchors: Array, raw: Array, side: int) -> Array:
    """Closed-form r = 0 start for rows sharing one set of wires.

    Subtracting the mean sphere equation |X − a_i|² = ρ_i² (anchors centred) leaves the
    linear system a_i·X = (|a_i|² − mean|a|² − ρ_i² + mean ρ²)/2 and |X|² = mean ρ² − mean|a|²;
    for coplanar anchors the linear part fixes X in the plane and the norm gives the
    distance from it, taken on the declared side.
    """
    c = anchors.mean(axis=0)
    a = anchors - c
    left, sv, vt = np.linalg.svd(a, full_matrices=True)
    rho2 = raw**2
    a2 = np.sum(a**2, axis=1)
    b = 0.5 * (a2 - a2.mean() - rho2 + rho2.mean(axis=1, keepdims=True))  # (n, m)
    coplanar = sv.size < 3 or sv[2] < 1e-3 * sv[0]
    n_use = 2 if coplanar else 3
    pinv = vt[:n_use].T @ np.diag(1.0 / sv[:n_use]) @ left[:, :n_use].T
    x = b @ pinv.T
    if coplanar:
        normal = vt[2]
        # the norm equation counts the in-plane part only through its projection
        inplane = x - np.outer(x @ normal, normal)
        lam2 = rho2.mean(axis=1) - a2.mean() - np.sum(inplane**2, axis=1)
        lam = np.sqrt(np.maximum(lam2, (1e-3 * sv[0]) ** 2))
        sign = 1.0 if normal[2] * side >= 0 else -1.0
        x = inplane + sign * lam[:, None] * normal
    return x + c


def _start(rig: WireRig, pat: NDArray[np.bool_], raw: Array) -> Array:
    """Closed-form start for rows reading the wires ``pat``, corrected for the pulley wrap:
    the wrap's excess over the straight distance at the current start is taken off the
    reading and the trilateration repeated (two passes)."""
    anchors, axes, radii, _, _ = rig.arrays()
    a, u, r = anchors[pat], axes[pat], radii[pat]
    x = _trilaterate(a, raw, rig.side)
    if not np.any(r > 0):
        return x
    zeros, ones = np.zeros(a.shape[0]), np.ones(a.shape[0])
    for _ in range(2):
        ev = evaluate_wires(x, a, u, r, zeros, ones)
        excess = ev.raw - np.linalg.norm(x[:, None] - a[None], axis=-1)
        x = _trilaterate(a, np.maximum(raw - excess, 0.0), rig.side)
    return x


def _solve(rig, p0, meas, mask, max_iterations, xtol):
    """Batched LM on the pulley model from the starts ``p0`` (m, 3) [rig frame].

    Returns the points, costs (sum of squared residuals), Jacobians (m, k, 3), a converged
    flag and the iterations, per start. A start has converged when its undamped Gauss–Newton
    step is below ``xtol`` (relative to 1 + |p|).
    """
    anchors, axes, radii, offsets, scales = rig.arrays()
    m = p0.shape[0]
    p = p0.copy()

    def evaluate(points, sel):
        ev = evaluate_wires(points, anchors, axes, radii, offsets, scales)
        res = (ev.reading - meas[sel]) * mask[sel]
        return res, scales[None, :, None] * ev.direction * mask[sel][..., None]

    res, jac = evaluate(p, np.arange(m))
    cost = np.sum(res**2, axis=1)
    damping = np.full(m, 1e-6)
    converged = np.zeros(m, dtype=bool)
    iterations = np.zeros(m, dtype=int)
    live = np.arange(m)
    eye = np.eye(3)
    for _ in range(max_iterations + 1):
        if live.size == 0:
            break
        jl, rl = jac[live], res[live]
        h = np.einsum("nki,nkj->nij", jl, jl)
        g = np.einsum("nki,nk->ni", jl, rl)
        diag = np.einsum("nii->ni", h)[..., None] * eye + 1e-30 * eye
        gn = np.linalg.solve(h + 1e-14 * diag, -g[..., None])[..., 0]
        scale = 1.0 + np.linalg.norm(p[live], axis=1)
        done = np.linalg.norm(gn, axis=1) <= xtol * scale
        if np.any(done):  # converged: polish with that last Gauss–Newton step if it helps
            fin = live[done]
            trial = p[fin] + gn[done]
            res_t, jac_t = evaluate(trial, fin)
            cost_t = np.sum(res_t**2, axis=1)
            better = cost_t < cost[fin]
            b = fin[better]
            p[b], res[b] = trial[better], res_t[better]
            jac[b], cost[b] = jac_t[better], cost_t[better]
            converged[fin] = True
        stuck = damping[live] > _STUCK_DAMPING
        keep = ~done & ~stuck & (iterations[live] < max_iterations)
        live, h, g, diag = live[keep], h[keep], g[keep], diag[keep]
        if live.size == 0:
            break
        step = np.linalg.solve(h + damping[live, None, None] * diag, -g[..., None])[..., 0]
        trial = p[live] + step
        res_t, jac_t = evaluate(trial, live)
        cost_t = np.sum(res_t**2, axis=1)
        accept = cost_t < cost[live]
        acc = live[accept]
        p[acc], res[acc], jac[acc], cost[acc] = (
            trial[accept],
            res_t[accept],
            jac_t[accept],
            cost_t[accept],
        )
        damping[live] = np.where(
            accept, np.maximum(damping[live] / 3.0, 1e-12), damping[live] * 4.0
        )
        iterations[live] += 1
    return p, cost, jac, converged, iterations


def _other_solution(rig, p_b, cost_b, ok, meas, mask, max_iterations, xtol) -> Array:
    """For rows located near the rig's plane: a second point on the declared side that fits
    the readings as well (NaN where none is found), searched from starts at a quarter and at
    four times the height of the solution."""
    out = np.full(p_b.shape, np.nan)
    near = np.flatnonzero(ok & (p_b[:, 2] * rig.side < AMBIGUITY_HEIGHT))
    if near.size == 0:
        return out
    starts = np.vstack([p_b[near] * [1.0, 1.0, 0.25], p_b[near] * [1.0, 1.0, 4.0]])
    who = np.concatenate([near, near])
    p2, c2, _, v2, _ = _solve(rig, starts, meas[who], mask[who], max_iterations, xtol)
    count = mask[who].sum(axis=1)
    floor = count * (1e-12) ** 2  # exact data: rounding-level costs count as equal
    fits = v2 & (p2[:, 2] * rig.side >= -SIDE_TOLERANCE)
    fits &= c2 <= np.maximum(cost_b[who], floor) * (1.0 + 1e-6) + floor
    fits &= np.linalg.norm(p2 - p_b[who], axis=1) > 1e-6
    out[who[fits]] = p2[fits]
    return out


def _mm(p: Array) -> str:
    return "(" + ", ".join(f"{v * 1e3:.3f}" for v in p) + ")"


def _reasons(status, count, z, residual, side, max_iterations, found, other) -> NDArray[np.str_]:
    declared = "+z" if side > 0 else "-z"
    out = np.full(status.shape, "", dtype=object)
    for i in np.flatnonzero(status != "ok"):  # rows that could not be located only
        if status[i] == "too_few_readings":
            out[i] = f"{count[i]} reading(s); at least 3 are needed to locate a point"
        elif status[i] == "ambiguous":
            out[i] = (
                f"two points on the declared side fit the readings equally well, {_mm(found[i])}"
                f" and {_mm(other[i])} mm in the rig frame (close to the rig's xy-plane the "
                "pulley wrap folds the readings); neither is kept"
            )
        elif status[i] == "off_side":
            out[i] = (
                "the readings fit only points on the other side of the rig's xy-plane "
                f"(z = {z[i] * 1e3:.3f} mm in the rig frame); the rig declares side {declared}"
            )
        else:
            out[i] = (
                f"the solve did not converge in {max_iterations} iterations from the "
                f"closed-form start or its mirror (residual {residual[i] * 1e3:.4g} mm)"
            )
    return out.astype(str)


def locate(
    rig: WireRig,
    readings: ArrayLike,
    *,
    rows: Sequence[object] | None = None,
    source: str = "",
    max_iterations: int = 100,
    xtol: float = 1e-12,
) -> LocateResult:
    """Points from wire readings, batched.

    Parameters
    ----------
    rig : WireRig — at least three wires with non-collinear anchors
    readings : array_like, shape (n_rows, n_wires) — readings [m]; NaN = not measured
    rows : sequence, optional — row labels used in error messages (e.g. CSV line numbers);
        default the row index
    source : str, optional — file name put in front of error messages
    max_iterations : int — LM iterations per row and start
    xtol : float — convergence when the Gauss–Newton step is below ``xtol`` (1 + |p|) [m]

    Returns
    -------
    LocateResult

    Raises
    ------
    DataError
        Readings no point can produce (below the offset, outside the range, infinite,
        differing by more than the anchor distance), a row whose wires have collinear
        anchors (the message names the row and the wire(s)), or arguments of the wrong
        type or value.
    """
    x = _as_readings(rig, readings)
    if rig.n_wires < 3:
        raise DataError(
            f"rig {rig.name!r} has {rig.n_wires} wire(s); locating points needs at least 3"
        )
    raw = _check_readings(rig, x, rows, source)
    n, k = x.shape
    _check_options(n, rows, source, max_iterations, xtol)
    anchors = rig.arrays()[0]
    measured = np.isfinite(x)
    count = measured.sum(axis=1)
    active = count >= 3
    start = np.full((n, 3), np.nan)
    patterns = np.unique(measured[active], axis=0) if np.any(active) else np.zeros((0, k), bool)
    for pat in patterns:  # loop over wire subsets (at most 2^k), not over rows
        sel = active & np.all(measured == pat, axis=1)
        sub = anchors[pat]
        sv = np.linalg.svd(sub - sub.mean(axis=0), compute_uv=False)
        if sv[1] < 1e-6 * max(sv[0], 1e-12):
            i = int(np.flatnonzero(sel)[0])
            wires = ", ".join(repr(rig.wire_names[j]) for j in np.flatnonzero(pat))
            raise DataError(
                f"{_label(rows, i, source)}: wires {wires} have collinear anchors; "
                "a point cannot be located from them"
            )
        start[sel] = _start(rig, pat, raw[np.ix_(sel, pat)])

    idx = np.flatnonzero(active)
    na = idx.size
    meas = np.where(measured[idx], x[idx], 0.0)
    mask = measured[idx].astype(float)
    mirror = np.array([1.0, 1.0, -1.0])
    # round 1: the closed-form start and its mirror, every active row
    p0 = np.vstack([start[idx], start[idx] * mirror])
    owner = np.concatenate([np.arange(na), np.arange(na)])
    p, cost, jac, conv, its = _solve(rig, p0, meas[owner], mask[owner], max_iterations, xtol)
    on_side = conv & (p[:, 2] * rig.side >= -SIDE_TOLERANCE)
    # round 2: rows with converged solutions on the wrong side only, from their reflections
    found = np.zeros(na, dtype=bool)
    np.logical_or.at(found, owner[on_side], True)
    retry = conv & ~on_side & ~found[owner]
    if np.any(retry):
        o2 = owner[retry]
        p2, c2, j2, v2, i2 = _solve(
            rig, p[retry] * mirror, meas[o2], mask[o2], max_iterations, xtol
        )
        p, cost, jac, conv, its = (
            np.vstack([p, p2]),
            np.concatenate([cost, c2]),
            np.concatenate([jac, j2]),
            np.concatenate([conv, v2]),
            np.concatenate([its, i2]),
        )
        owner = np.concatenate([owner, o2])
        on_side = np.concatenate([on_side, v2 & (p2[:, 2] * rig.side >= -SIDE_TOLERANCE)])

    # per row the best start: converged on the declared side, then converged, then any; ties
    # (mirror-symmetric rigs, exact data) go to the earlier start, the closed form
    rank = np.where(on_side, 0, np.where(conv, 1, 2))
    order = np.lexsort((np.arange(owner.size), cost, rank, owner))
    first = np.ones(order.size, dtype=bool)
    first[1:] = owner[order][1:] != owner[order][:-1]
    best = order[first]  # one per active row, in row order
    p_b, rank_b = p[best], rank[best]
    other = _other_solution(rig, p_b, cost[best], rank_b == 0, meas, mask, max_iterations, xtol)
    rank_b = np.where(np.isfinite(other[:, 0]), 3, rank_b)

    residual = np.full(n, np.nan)
    condition = np.full(n, np.nan)
    dilution = np.full(n, np.nan)
    residual[idx] = np.sqrt(cost[best] / count[idx])
    sv = np.linalg.svd(jac[best], compute_uv=False)
    with np.errstate(divide="ignore"):
        condition[idx] = sv[:, 0] / sv[:, -1]
        dilution[idx] = np.sqrt(np.sum(1.0 / sv**2, axis=1))
    status = np.full(n, "too_few_readings", dtype="<U16")
    status[idx] = np.array(["ok", "off_side", "not_converged", "ambiguous"])[rank_b]
    z = np.full(n, np.nan)
    z[idx] = p_b[:, 2]
    in_rig = np.full((n, 3), np.nan)
    ok_rows = idx[rank_b == 0]
    in_rig[ok_rows] = p_b[rank_b == 0]
    points = np.full((n, 3), np.nan)
    if ok_rows.size:
        points[ok_rows] = rig.to_base(in_rig[ok_rows])
    it = np.zeros(n, dtype=int)
    it[idx] = its[best]
    found = np.full((n, 3), np.nan)
    found[idx] = p_b
    second = np.full((n, 3), np.nan)
    second[idx] = other
    reason = _reasons(status, count, z, residual, rig.side, max_iterations, found, second)
    return LocateResult(points, in_rig, residual, condition, dilution, count, it, status, reason)


def point_covariance(
    rig: WireRig, tcp_in_base: ArrayLike, sigma: float | ArrayLike
) -> NDArray[np.float64]:
    """Covariance of located points predicted from the wire Jacobian (first order).

    ``C = (Jᵀ W J)⁻¹`` with J = ∂readings/∂point (base frame) and W = diag(1/σ_i²).

    Parameters
    ----------
    rig : WireRig
    tcp_in_base : array_like, shape (n_points, 3) [m]
    sigma : float or array_like, shape (n_wires,) — reading standard deviation [m]

    Returns
    -------
    ndarray, shape (n_points, 3, 3) [m²]
    """
    _, jac, _ = rig_jacobians(rig, tcp_in_base)
    s = np.broadcast_to(np.asarray(sigma, dtype=float), (rig.n_wires,))
    if not np.all(s > 0) or not np.all(np.isfinite(s)):
        raise DataError(f"sigma: expected positive finite values [m], got {s.tolist()}")
    wj = jac / s[None, :, None]
    info = np.einsum("nki,nkj->nij", wj, wj)
    if np.any(np.linalg.cond(info) > 1.0 / math.sqrt(np.finfo(float).eps) ** 2):
        raise DataError("point_covariance: the wires do not determine the point (singular)")
    return np.linalg.inv(info)
