"""Locate: wire readings to points, batched over rows (DESIGN.md §4 "Locate").

Per row: a closed-form trilateration that ignores the pulleys (r = 0) gives the start, on
the side of the rig's xy-plane the rig declares; then a batched Levenberg–Marquardt on the
full pulley model, with one 3×3 solve per row and iteration (vectorised over rows). Rows
with fewer than three readings are reported, not guessed; with more than three the solve is
least squares (S14). Readings no point can produce are errors naming the row and the wire;
a row whose solve does not converge is flagged and its point left NaN.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.measurement._rig import WireRig, rig_jacobians
from wirecal.measurement._wire import evaluate_wires

Array = NDArray[np.float64]

#: Status values of :attr:`LocateResult.status`.
STATUSES = ("ok", "too_few_readings", "not_converged", "off_side")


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
    iterations : ndarray of int, shape (n_rows,)
    status : ndarray of str, shape (n_rows,) — one of :data:`STATUSES`
    """

    points: Array
    points_in_rig: Array
    residual: Array
    condition: Array
    dilution: Array
    n_readings: NDArray[np.int_]
    iterations: NDArray[np.int_]
    status: NDArray[np.str_]

    @property
    def ok(self) -> NDArray[np.bool_]:
        """Rows located and converged on the declared side."""
        return self.status == "ok"


def _label(rows: Sequence[object] | None, i: int, source: str = "") -> str:
    row = f"row {rows[i] if rows is not None else i}"
    return f"{source}: {row}" if source else row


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
    diff = raw[:, :, None] - raw[:, None, :]
    far = diff > gap[None] + slack[None, :, None] + 1e-9
    if np.any(far):
        i, k, j = (int(v[0]) for v in np.nonzero(far))
        raise DataError(
            f"{_label(rows, i, source)}: readings of wires {names[k]!r} and {names[j]!r} differ by "
            f"{diff[i, k, j] * 1e3:.3f} mm but their anchors are {gap[k, j] * 1e3:.3f} mm apart:"
            " no point can produce them"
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
    max_iterations : int — LM iterations per row
    xtol : float — convergence when the step is below ``xtol`` [m]

    Returns
    -------
    LocateResult

    Raises
    ------
    DataError
        Readings no point can produce (below the offset, outside the range, infinite,
        differing by more than the anchor distance), or a row whose wires have collinear
        anchors; the message names the row and the wire(s).
    """
    if rig.n_wires < 3:
        raise DataError(
            f"rig {rig.name!r} has {rig.n_wires} wire(s); locating points needs at least 3"
        )
    x = np.asarray(readings, dtype=float)
    raw = _check_readings(rig, x, rows, source)
    n, k = x.shape
    anchors, axes, radii, offsets, scales = rig.arrays()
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
        start[sel] = _trilaterate(sub, raw[np.ix_(sel, pat)], rig.side)

    idx = np.flatnonzero(active)
    p = start[idx]
    meas = np.where(measured[idx], x[idx], 0.0)
    mask = measured[idx].astype(float)

    def evaluate(points: Array) -> tuple[Array, Array]:
        ev = evaluate_wires(points, anchors, axes, radii, offsets, scales)
        res = (ev.reading - meas) * mask
        jac = scales[None, :, None] * ev.direction * mask[..., None]
        return res, jac

    res, jac = evaluate(p)
    cost = np.sum(res**2, axis=1)
    damping = np.full(idx.size, 1e-6)
    done = np.zeros(idx.size, dtype=bool)
    iterations = np.zeros(idx.size, dtype=int)
    for _ in range(max_iterations):
        if np.all(done):
            break
        h = np.einsum("nki,nkj->nij", jac, jac)
        g = np.einsum("nki,nk->ni", jac, res)
        diag = np.einsum("nii->ni", h) + 1e-12
        lhs = h + damping[:, None, None] * np.einsum("ni,ij->nij", diag, np.eye(3))
        step = -np.linalg.solve(lhs, g[..., None])[..., 0]
        step[done] = 0.0
        trial = p + step
        res_t, jac_t = evaluate(trial)
        cost_t = np.sum(res_t**2, axis=1)
        accept = (cost_t <= cost) & ~done
        p[accept], res[accept], jac[accept], cost[accept] = (
            trial[accept],
            res_t[accept],
            jac_t[accept],
            cost_t[accept],
        )
        damping = np.where(accept, np.maximum(damping / 3.0, 1e-12), damping * 4.0)
        iterations += ~done
        small = np.linalg.norm(step, axis=1) <= xtol * (1.0 + np.linalg.norm(p, axis=1))
        done |= small & (damping < 1e6)
    converged = done

    residual = np.full(n, np.nan)
    condition = np.full(n, np.nan)
    dilution = np.full(n, np.nan)
    residual[idx] = np.sqrt(cost / count[idx])
    sv = np.linalg.svd(jac, compute_uv=False)
    with np.errstate(divide="ignore"):
        condition[idx] = sv[:, 0] / sv[:, -1]
        dilution[idx] = np.sqrt(np.sum(1.0 / sv**2, axis=1))
    status = np.full(n, "too_few_readings", dtype="<U16")
    st = np.where(converged, "ok", "not_converged")
    st = np.where(converged & (p[:, 2] * rig.side < 0), "off_side", st)
    status[idx] = st
    in_rig = np.full((n, 3), np.nan)
    ok_rows = idx[st == "ok"]
    in_rig[ok_rows] = p[st == "ok"]
    points = np.full((n, 3), np.nan)
    if ok_rows.size:
        points[ok_rows] = rig.to_base(in_rig[ok_rows])
    it = np.zeros(n, dtype=int)
    it[idx] = iterations
    return LocateResult(points, in_rig, residual, condition, dilution, count, it, status)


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
