"""What ``calibrate`` needs of the all-pairs distance rows without their list (issue 17.3).

The distance-all model has m = n(n−1)/2 rows: 5·10⁷ at 10⁴ poses, 400 MB per vector. The
fit runs on their sums (``_pairs_normal``); everything else a calibration reports is a pass
over the same upper triangle i < j, a block of rows i at a time (``_pairs_normal._blocks``),
here:

* :func:`pair_build_pass` — what building the model checks and derives: the first pair of
  measured points at the same point, and the mean distance variance of weighted points
  (the scale of the weights);
* :func:`pair_residual_pass` — residual statistics at one or more parameter points in one
  pass over the measured distances: SSR, max |r|, the sums of r² by the pose a row is
  counted under (the later pose j, as ``row_pose`` of the dense model), by every pose a row
  involves, the largest |r| per pose, and the worst pairs (:class:`PairResiduals`);
* :func:`flag_outlier_poses_pairs` — the dense rule of ``flag_outlier_poses`` on the
  implicit rows: σ from the median absolute deviation of all raw residuals (exact order
  statistics by histogram passes), then the worst pose by the RMS of its live pairs, its
  pairs set aside (one row of the triangle, O(n)), until none exceeds k σ.

Row k of the dense model is pair (i, j), row-major i < j (``_pairs_normal._offset``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.distance import cdist

from wirecal.identification._pairs_normal import _blocks

Array = NDArray[np.float64]

#: Up to this many pairs (1,000 poses: 499,500) the residual list is formed and returned
#: (``CalibrationResult.residuals``), the robust fit runs on the rows, and the model keeps
#: its measured distances; above it only the statistics of this module are returned.
DENSE_PAIRS = 500_000

#: Worst pairs (by |r|) a summary keeps.
WORST = 10


@dataclass(frozen=True)
class PairResiduals:
    """Statistics of the all-pairs residuals r = w (d̃ − d) [m] at one parameter point.

    ``per_pose_ssr`` sums r² by the later pose j of each pair (the dense model's
    ``row_pose``; ``per_pose_count`` = j); ``involved_ssr``/``involved_count``/
    ``involved_max`` over every pair a pose belongs to; ``worst`` (K, 2) 0-based pose
    pairs (i < j) of the largest |r|, ``worst_residual`` their r, largest |r| first.
    """

    n_pairs: int
    ssr: float
    max_abs: float
    per_pose_ssr: Array
    per_pose_count: NDArray[np.intp]
    involved_ssr: Array
    involved_count: NDArray[np.intp]
    involved_max: Array
    worst: NDArray[np.intp]
    worst_residual: Array

    @property
    def rms(self) -> float:
        return float(np.sqrt(self.ssr / self.n_pairs)) if self.n_pairs else float("nan")

    @property
    def per_pose_rms(self) -> Array:
        """RMS per pose as the dense model's ``ResidualStats`` (by the later pose j)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.asarray(np.sqrt(self.per_pose_ssr / self.per_pose_count))

    @property
    def involved_rms(self) -> Array:
        """RMS per pose over every pair it belongs to."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.asarray(np.sqrt(self.involved_ssr / self.involved_count))


def _mask(i0: int, i1: int, n: int) -> NDArray[np.bool_]:
    """True where column j (of i0…n−1) lies above row i (of i0…i1−1)."""
    return np.arange(i0, n)[None, :] > np.arange(i0, i1)[:, None]


def _isotropic(cov: Array | None) -> Array | None:
    """c_i when every covariance is exactly c_i I (a tracker's iid coordinates), else None."""
    if cov is None:
        return None
    c = cov[:, 0, 0]
    if np.array_equal(cov, c[:, None, None] * np.eye(3)):
        return np.ascontiguousarray(c)
    return None


def _variance(
    mt: Array, cov: Array, i0: int, i1: int, iso: Array | None = None
) -> tuple[Array, Array]:
    """ũᵀ(C_i + C_j)ũ of the block's pairs (ũ of the measured points; the pairs below the
    diagonal are not masked here) and the measured distances, (B, n − i0). ``iso``: c_i of
    covariances c_i I (then c_i + c_j, |ũ| = 1)."""
    if iso is not None:
        return iso[i0:i1, None] + iso[None, i0:], cdist(mt.T[i0:i1], mt.T[i0:])
    diff = [mt[a][None, i0:] - mt[a][i0:i1, None] for a in range(3)]
    d2 = diff[0] * diff[0] + diff[1] * diff[1] + diff[2] * diff[2]
    dist = np.sqrt(d2)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = [c / dist for c in diff]
    var = np.zeros_like(dist)
    for a in range(3):
        for c in range(a, 3):
            s = cov[i0:i1, a, c][:, None] + cov[i0:, a, c][None, :]
            term = u[a] * u[c] * s
            var += term if a == c else 2.0 * term
    return var, dist


def pair_build_pass(points: Array, cov: Array | None) -> tuple[tuple[int, int] | None, float]:
    """The first pair (row-major) of measured points closer than 1 nm (None: none), and the
    mean of ũᵀ(C_i + C_j)ũ over all pairs [m²] (nan without ``cov``)."""
    n = points.shape[0]
    mt = np.ascontiguousarray(points.T)
    total = 0.0
    iso = _isotropic(cov)
    for i0, i1 in _blocks(n):
        keep = _mask(i0, i1, n)
        if cov is None:
            dist = cdist(points[i0:i1], points[i0:])
        else:
            var, dist = _variance(mt, cov, i0, i1, iso)
        close = keep & (dist < 1e-9)
        if close.any():
            b, j = np.unravel_index(int(np.flatnonzero(close)[0]), close.shape)
            return (i0 + int(b), i0 + int(j)), float("nan")
        if cov is not None:
            total += float(var[keep].sum())
    m = n * (n - 1) // 2
    return None, (total / m if cov is not None and m else float("nan"))


def _weights(
    mt: Array, cov: Array | None, i0: int, i1: int, iso: Array | None = None
) -> tuple[Array | None, Array]:
    """w = 1/√(ũᵀ(C_i + C_j)ũ) (None unweighted) and the measured distances of a block."""
    if cov is None:
        pts = mt.T
        return None, cdist(pts[i0:i1], pts[i0:])
    var, dist = _variance(mt, cov, i0, i1, iso)
    with np.errstate(invalid="ignore", divide="ignore"):
        return 1.0 / np.sqrt(var), dist


class _Acc:
    """Running statistics of one parameter point over the blocks."""

    def __init__(self, n: int, worst: int) -> None:
        self.ssr, self.max_abs, self.k = 0.0, 0.0, worst
        self.by_j = np.zeros(n)
        self.inv = np.zeros(n)
        self.inv_max = np.zeros(n)
        self.top_abs = np.zeros(0)
        self.top_r = np.zeros(0)
        self.top_ij = np.zeros((0, 2), dtype=np.intp)

    def add(self, r: Array, keep: Array, i0: int, i1: int) -> None:
        """One block's residuals r (B, n − i0), ``keep`` 1.0 on its pairs, 0.0 elsewhere
        (r is overwritten)."""
        r *= keep
        a = np.abs(r)
        r2 = a * a
        col, row = r2.sum(axis=0), r2.sum(axis=1)
        self.ssr += float(row.sum())
        self.by_j[i0:] += col
        self.inv[i0:] += col
        self.inv[i0:i1] += row
        row_max = a.max(axis=1)
        self.inv_max[i0:] = np.maximum(self.inv_max[i0:], a.max(axis=0))
        self.inv_max[i0:i1] = np.maximum(self.inv_max[i0:i1], row_max)
        self.max_abs = max(self.max_abs, float(row_max.max(initial=0.0)))
        # the worst pairs: only values above the k-th largest so far can enter
        flat = a.ravel()
        floor = self.top_abs[-1] if self.top_abs.size == self.k else -1.0
        idx = np.flatnonzero(flat > floor)
        idx = idx[keep.ravel()[idx] > 0]
        if idx.size > self.k:
            idx = idx[np.argpartition(flat[idx], idx.size - self.k)[idx.size - self.k :]]
        if not idx.size:
            return
        b, j = np.unravel_index(idx, a.shape)
        self.top_abs = np.concatenate([self.top_abs, flat[idx]])
        self.top_r = np.concatenate([self.top_r, r.ravel()[idx]])
        self.top_ij = np.concatenate([self.top_ij, np.stack([b + i0, j + i0], axis=1)])
        order = np.argsort(-self.top_abs, kind="stable")[: self.k]
        self.top_abs, self.top_r, self.top_ij = (
            self.top_abs[order],
            self.top_r[order],
            self.top_ij[order],
        )

    def result(self, n: int) -> PairResiduals:
        j = np.arange(n, dtype=np.intp)
        return PairResiduals(
            n_pairs=n * (n - 1) // 2,
            ssr=self.ssr,
            max_abs=self.max_abs,
            per_pose_ssr=self.by_j,
            per_pose_count=j,
            involved_ssr=self.inv,
            involved_count=np.full(n, n - 1, dtype=np.intp),
            involved_max=self.inv_max,
            worst=self.top_ij.astype(np.intp),
            worst_residual=self.top_r,
        )


def pair_residual_pass(
    model_points: list[Array],
    measured_points: Array,
    point_cov: Array | None = None,
    worst: int = WORST,
    rows_out: Array | None = None,
) -> list[PairResiduals]:
    """:class:`PairResiduals` of r = w (|P̃_j − P̃_i| − |P_j − P_i|) for each point set of
    ``model_points`` (n, 3) [m], in one pass over the pairs of ``measured_points`` P̃;
    ``point_cov`` the points' covariances divided by the mean distance variance (the
    weights w, as the fit's; None: w = 1). ``rows_out`` (m,), when given, receives the
    residual rows of the last point set (row-major i < j, the dense model's order)."""
    n = measured_points.shape[0]
    mt = np.ascontiguousarray(np.asarray(measured_points, dtype=float).T)
    accs = [_Acc(n, worst) for _ in model_points]
    iso = _isotropic(point_cov)
    at = 0
    for i0, i1 in _blocks(n):
        mask = _mask(i0, i1, n)
        keep = mask.astype(float)
        w, dist_m = _weights(mt, point_cov, i0, i1, iso)
        if w is not None:  # 0 instead of nan below the diagonal, so that r·keep is 0 there
            w = np.where(keep > 0, w, 0.0)
        for acc, p in zip(accs, model_points, strict=True):
            r = cdist(p[i0:i1], p[i0:])
            np.subtract(dist_m, r, out=r)
            if w is not None:
                r *= w
            acc.add(r, keep, i0, i1)
        if rows_out is not None:
            rows = r[mask]
            rows_out[at : at + rows.size] = rows
            at += rows.size
    return [acc.result(n) for acc in accs]


def _raw_blocks(model_points: Array, measured_points: Array):
    """Raw residuals d̃ − d of the pairs, a block at a time (1-d arrays, row-major)."""
    n = measured_points.shape[0]
    for i0, i1 in _blocks(n):
        keep = _mask(i0, i1, n)
        r = cdist(measured_points[i0:i1], measured_points[i0:])
        r -= cdist(model_points[i0:i1], model_points[i0:])
        yield r[keep]


#: Values an order-statistics pass may hold in memory at once.
_COLLECT = 1_000_000


def _order_statistic(blocks, rank: int) -> float:
    """The value of 0-based ``rank`` in sorted order of the values ``blocks()`` yields (a
    callable giving a fresh iterator of 1-d arrays), exact without holding them all: a
    histogram pass over [lo, hi] narrows the rank to one bin (bins are monotone in the
    value, so a bin's values are exactly those in [its min, its max]) until the values
    left fit in memory, then a partition."""
    lo = min(float(b.min(initial=np.inf)) for b in blocks())
    hi = max(float(b.max(initial=-np.inf)) for b in blocks())
    bins = 65536
    while hi > lo:
        width = (hi - lo) / bins
        counts = np.zeros(bins, dtype=np.int64)
        for b in blocks():
            v = b[(b >= lo) & (b <= hi)]
            counts += np.bincount(_bin(v, lo, width, bins), minlength=bins)
        if counts.sum() <= _COLLECT:
            vals = np.concatenate([b[(b >= lo) & (b <= hi)] for b in blocks()])
            return float(np.partition(vals, rank)[rank])
        cum = np.cumsum(counts)
        k = int(np.searchsorted(cum, rank, side="right"))
        rank -= int(cum[k - 1]) if k else 0
        new_lo, new_hi = np.inf, -np.inf
        for b in blocks():
            v = b[(b >= lo) & (b <= hi)]
            v = v[_bin(v, lo, width, bins) == k]
            new_lo, new_hi = (
                min(new_lo, float(v.min(initial=np.inf))),
                max(new_hi, float(v.max(initial=-np.inf))),
            )
        lo, hi = new_lo, new_hi
    return lo


def _bin(v: Array, lo: float, width: float, bins: int) -> NDArray[np.int64]:
    return np.clip(((v - lo) / width).astype(np.int64), 0, bins - 1)


def _median(blocks, m: int) -> float:
    """``np.median`` of the m values ``blocks()`` yields."""
    if m % 2:
        return _order_statistic(blocks, m // 2)
    return 0.5 * (_order_statistic(blocks, m // 2 - 1) + _order_statistic(blocks, m // 2))


def flag_outlier_poses_pairs(
    model_points: Array, measured_points: Array, k: float
) -> NDArray[np.intp]:
    """``flag_outlier_poses`` of the all-pairs distance model on its implicit rows (module
    docstring): model points at the robust fit's parameters, the measured points, k σ."""
    n = measured_points.shape[0]
    m = n * (n - 1) // 2
    p, pm = np.asarray(model_points, dtype=float), np.asarray(measured_points, dtype=float)

    def raw():
        return _raw_blocks(p, pm)

    med = _median(raw, m)

    def dev():
        return (np.abs(b - med) for b in _raw_blocks(p, pm))

    sig = max(1.4826 * _median(dev, m), 1e-15)
    sq = np.zeros(n)
    for i0, i1 in _blocks(n):
        keep = _mask(i0, i1, n)
        r = cdist(pm[i0:i1], pm[i0:]) - cdist(p[i0:i1], p[i0:])
        r2 = np.where(keep, r * r, 0.0)
        sq[i0:] += r2.sum(axis=0)
        sq[i0:i1] += r2.sum(axis=1)
    cnt = np.full(n, n - 1, dtype=float)
    alive = np.ones(n, dtype=bool)
    flagged: list[int] = []
    while alive.any() and len(flagged) < n:
        stat = np.sqrt(np.divide(sq, cnt, out=np.zeros_like(sq), where=cnt > 0))
        worst = int(np.argmax(stat))
        if stat[worst] <= k * sig:
            break
        flagged.append(worst)
        # the pairs of `worst` with the poses still alive leave every sum
        row = cdist(pm[worst : worst + 1], pm)[0] - cdist(p[worst : worst + 1], p)[0]
        others = alive.copy()
        others[worst] = False
        sq[others] = np.maximum(sq[others] - row[others] ** 2, 0.0)
        cnt[others] -= 1
        sq[worst], cnt[worst] = 0.0, 0.0
        alive[worst] = False
    return np.array(sorted(flagged), dtype=np.intp)
