"""The distance model (paper eq. (4)–(5)): distances between consecutive calibration points
or all pairs of them, invariant to the measurement frame (so no transform is identified).

For all pairs (``distance-all``, m = n(n−1)/2 rows: 5·10⁷ at 10⁴ poses) nothing of length m
is stored: the pairs are implicit (row k is pair (i, j), row-major i < j), the measured
distances and weights are recomputed per block from the points, and the fit, the
identifiability, the residual statistics and the outlier flags are passes over blocks of
pairs (``_pairs_normal``, ``_pairs_stats``). ``pairs``, ``measured``, ``pair_weights``,
``residuals`` and ``jacobian`` still give the rows on demand for a small model (the dense
reference of the tests, planning).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse
from numpy.typing import ArrayLike, NDArray

from wirecal._errors import DataError
from wirecal.identification._identifiability import parameter_units
from wirecal.identification._pairs_normal import (
    NormalEquations,
    pair_gram_factor,
    pair_normal_equations,
    pair_sums_memo,
)
from wirecal.identification._pairs_stats import pair_build_pass
from wirecal.identification._residual import (
    DH_PATTERNS,
    TOOL_PATTERNS,
    Array,
    ResidualModel,
    _check_points,
    _check_q,
    _check_sigma,
)
from wirecal.kinematics import RobotModel, parameter_jacobian, robot_layout, tcp_positions

__all__ = ["DistanceModel", "distance_pairs"]


def _check_covariance(value: ArrayLike, n_poses: int, kind: str) -> Array:
    """Per-pose 3×3 covariances [m²], symmetric positive definite."""
    cov = np.asarray(value, dtype=float)
    if cov.shape != (n_poses, 3, 3) or not np.all(np.isfinite(cov)):
        raise DataError(f"{kind} model: point_covariance must have shape ({n_poses}, 3, 3)")
    cov = 0.5 * (cov + np.swapaxes(cov, 1, 2))
    eig = np.linalg.eigvalsh(cov)
    if np.any(eig[:, 0] <= 0):
        k = int(np.flatnonzero(eig[:, 0] <= 0)[0])
        raise DataError(f"{kind} model: point_covariance of pose {k + 1} is not positive definite")
    return cov


def distance_pairs(n_poses: int, kind: str) -> NDArray[np.intp]:
    """Index pairs (i, j): ``consecutive`` (i, i+1) as eq. (5), or ``all`` i < j."""
    if kind == "consecutive":
        i = np.arange(n_poses - 1)
        return np.stack([i, i + 1], axis=1)
    if kind == "all":
        i, j = np.triu_indices(n_poses, k=1)
        return np.stack([i, j], axis=1)
    raise DataError(f"distance pairs must be 'consecutive' or 'all', got {kind!r}")


@dataclass(frozen=True)
class DistanceModel(ResidualModel):
    """Paper eq. (4)–(5): ``L_m − L`` over pairs of calibration points.

    ``L_m = |P_m^j − P_m^i|`` from the measured points (any frame), ``L = |P^j − P^i|`` from
    the model; no frame transform is involved, so none is identified.

    With ``point_covariance`` the fit is generalised least squares. Consecutive pairs:
    located wire points have very different, anisotropic errors from pose to pose, and
    consecutive distances share a point, so ``Cov(L_i, L_{i+1}) = −u_iᵀ C_{i+1} u_{i+1}``;
    the residuals are whitened by the banded Cholesky factor of that tridiagonal covariance
    (scaled to its mean variance, so they stay in metres). All pairs (their covariance is
    singular): each distance weighted by its own variance, ``w = √(mean var / var)``, and
    the covariance of the estimate from how the points' errors reach the weighted residuals
    (``noise_map``). Without it the paper's unweighted sum of squares.

    All pairs store nothing of length n(n−1)/2 (module docstring): ``row_pose`` is empty
    there (row k is pair (i, j) row-major, counted under pose j), ``n_residuals`` counts the
    pairs.
    """

    points: Array = field(default_factory=lambda: np.zeros((0, 3)))
    #: consecutive pairs: the pairs and measured distances (n − 1); None for all pairs
    stored_pairs: NDArray[np.intp] | None = None
    stored_measured: Array | None = None
    chol_banded: Array | None = None  # lower Cholesky factor of Cov(L)/mean var, banded (2, m)
    point_covariance: Array | None = None  # (n_poses, 3, 3) [m²], for the GLS weights
    stated_sigma: float | None = None  # the sigma the user gave (None: derived)
    noise_factors: Array | None = None  # all pairs: Cholesky factor of cov / mean var per point
    pair_variance: float | None = None  # all pairs, weighted: the mean distance variance [m²]

    @classmethod
    def build(
        cls,
        robot: RobotModel,
        q: ArrayLike,
        points: ArrayLike,
        pairs: str = "consecutive",
        sigma: float | None = None,
        point_covariance: ArrayLike | None = None,
    ) -> DistanceModel:
        qa = _check_q(robot, q)
        pts = _check_points(points, qa.shape[0], "distance")
        if qa.shape[0] < 2:
            raise DataError("distance model: needs at least 2 poses")
        sigma = stated_sigma = _check_sigma(sigma)
        if pairs not in ("consecutive", "all"):
            distance_pairs(qa.shape[0], pairs)  # the refusal
        cov = None
        if point_covariance is not None:
            cov = _check_covariance(point_covariance, qa.shape[0], "distance")
        chol = factors = pair_var = None
        pr = measured = None
        if pairs == "consecutive":
            pr = distance_pairs(qa.shape[0], pairs)
            measured = np.linalg.norm(pts[pr[:, 1]] - pts[pr[:, 0]], axis=1)
            close = np.flatnonzero(measured < 1e-9)
            same = (int(pr[close[0], 0]), int(pr[close[0], 1])) if close.size else None
            row_pose = pr[:, 1].copy()
        else:
            # one pass over the pairs: the first pair at the same point, the mean variance
            same, pair_var = pair_build_pass(pts, cov)
            row_pose = np.zeros(0, dtype=np.intp)
        if same is not None:
            raise DataError(
                f"distance model: poses {same[0] + 1} and {same[1] + 1} are at the same point"
            )
        if cov is not None:
            if pairs == "consecutive":
                assert pr is not None
                chol, mean_var = _distance_cholesky(pts, pr, cov)
            else:
                assert pair_var is not None
                mean_var = pair_var
                factors = np.asarray(np.linalg.cholesky(cov / mean_var), dtype=np.float64)
            # the whitened residuals have this standard deviation if the covariances hold
            sigma = float(np.sqrt(mean_var)) if sigma is None else sigma
        return cls(
            robot=robot,
            layout=robot_layout(robot),
            x0=robot.parameter_vector(),
            q=qa,
            row_pose=row_pose,
            default_free=(*DH_PATTERNS, *TOOL_PATTERNS),
            name="distance" if pairs == "consecutive" else "distance-all",
            sigma=sigma,
            points=pts,
            stored_pairs=pr,
            stored_measured=measured,
            chol_banded=chol,
            point_covariance=cov,
            stated_sigma=stated_sigma,
            noise_factors=factors,
            pair_variance=pair_var if cov is not None else None,
        )

    @property
    def all_pairs(self) -> bool:
        return self.name == "distance-all"

    @property
    def n_residuals(self) -> int:
        n = self.n_poses
        return n * (n - 1) // 2 if self.all_pairs else int(self.row_pose.shape[0])

    @property
    def pairs(self) -> NDArray[np.intp]:
        """Index pairs (i, j) of the rows, (m, 2); formed on demand for all pairs."""
        if self.stored_pairs is not None:
            return self.stored_pairs
        return distance_pairs(self.n_poses, "all")

    @property
    def measured(self) -> Array:
        """Measured distances of the rows [m], (m,); formed on demand for all pairs."""
        if self.stored_measured is not None:
            return self.stored_measured
        pr = self.pairs
        return np.linalg.norm(self.points[pr[:, 1]] - self.points[pr[:, 0]], axis=1)

    @property
    def pair_weights(self) -> Array | None:
        """All pairs with point covariances: ``√(mean var / var)`` per distance, (m,),
        formed on demand; None otherwise."""
        if not self.all_pairs or self.point_covariance is None:
            return None
        assert self.pair_variance is not None
        return _distance_weights(self.points, self.pairs, self.point_covariance, self.pair_variance)

    def row_poses(self) -> NDArray[np.intp]:
        return self.pairs

    def raw_residuals(self, x: ArrayLike) -> Array:
        return self.measured - self._predicted(x)[1]

    def without_poses(self, drop: ArrayLike) -> DistanceModel:
        keep = ~np.asarray(drop, dtype=bool)
        cov = None if self.point_covariance is None else self.point_covariance[keep]
        model = self._same_options(
            DistanceModel.build(
                self.robot,
                self.q[keep],
                self.points[keep],
                "all" if self.all_pairs else "consecutive",
                sigma=self.stated_sigma,
                point_covariance=cov,
            )
        )
        return model.with_covariates(self.kept_covariates(keep))

    def _whiten(self, a: Array) -> Array:
        w = self.pair_weights
        if w is not None:
            return a * (w if a.ndim == 1 else w[:, None])
        if self.chol_banded is None:
            return a
        return scipy.linalg.solve_banded((1, 0), self.chol_banded, a)

    def _predicted(self, x: ArrayLike) -> tuple[Array, Array]:
        p = tcp_positions(self.robot, self.q, self.robot_part(x), covariates=self.covariates)
        pr = self.pairs
        diff = p[pr[:, 1]] - p[pr[:, 0]]
        return diff, np.sqrt(np.einsum("mc,mc->m", diff, diff))

    def residuals(self, x: ArrayLike) -> Array:
        return self._whiten(self.measured - self._predicted(x)[1])

    def jacobian(self, x: ArrayLike) -> Array:
        diff, length = self._predicted(x)
        jp = parameter_jacobian(self.robot, self.q, self.robot_part(x), covariates=self.covariates)
        # d|Pj − Pi| = uᵀ (Jj − Ji) = D · vec(J) with the sparse pair map D; the residual is
        # measured − model, hence the sign. D avoids copying J once per pair (all pairs).
        d = _pair_map(self.pairs, diff / length[:, None], self.n_poses)
        return -self._whiten(d @ jp.reshape(3 * self.n_poses, -1))

    @property
    def has_normal_equations(self) -> bool:
        """Whether the fit runs on :meth:`normal_equations` (all pairs) [``_fit``]."""
        return self.all_pairs

    def model_points(self, x: ArrayLike) -> Array:
        """The TCP positions of the poses at ``x`` [m], (n, 3)."""
        return tcp_positions(self.robot, self.q, self.robot_part(x), covariates=self.covariates)

    def normal_equations(
        self, x: ArrayLike, cols: NDArray[np.intp], *, level: str = "normal"
    ) -> NormalEquations | None:
        """All pairs: ``JᵀJ``, ``Jᵀr``, ``rᵀr`` of the Jacobian columns ``cols`` without
        the n(n−1)/2 rows (``_pairs_normal``; ``level`` as there); ``None`` for
        consecutive pairs. The last JᵀJ is kept: the same point and a subset of its
        columns (the fit's first step after the identifiability analysis) reuse it."""
        if not self.all_pairs:
            return None
        xv = self.robot_part(x)
        hit = pair_sums_memo(self, xv, cols, level)
        if hit is not None:
            return hit
        p = tcp_positions(self.robot, self.q, xv, covariates=self.covariates)
        jp = None
        if level != "cost":
            jac = parameter_jacobian(self.robot, self.q, xv, covariates=self.covariates)
            jp = jac[:, :, cols]
        cov = self._point_cov()
        # nothing stored: the measured distances and weights are recomputed per block (as
        # fast as reading them stored, measured at 1,000 poses)
        eq = pair_normal_equations(p, jp, self.points, cov, level=level)
        if eq.normal is not None:
            object.__setattr__(self, "_pair_sums_memo", (xv.tobytes(), np.array(cols), eq))
        return eq

    def gram_factor(self, x: ArrayLike, free: NDArray[np.bool_]) -> Array | None:
        """All pairs: the identifiability analysis' stand-in for the Jacobian, a factor
        of JᵀJ of its free columns whose null directions are as accurate as the rows'
        (``pair_gram_factor``; zeros elsewhere, as ``gram_equivalent``). ``None`` for
        consecutive pairs."""
        cols = np.flatnonzero(free)
        if not self.all_pairs or self.n_residuals <= 4 * max(cols.size, 1):
            return None
        xv = self.robot_part(x)
        eq = self.normal_equations(xv, cols)
        assert eq is not None
        p = tcp_positions(self.robot, self.q, xv, covariates=self.covariates)
        jac = parameter_jacobian(self.robot, self.q, xv, covariates=self.covariates)
        out = np.zeros((cols.size, len(self.layout)))
        units = parameter_units(self.layout)[cols]
        out[:, cols] = pair_gram_factor(
            p, jac[:, :, cols], self.points, self._point_cov(), units, eq.normal
        )
        return out

    def _stored(self) -> tuple[Array, Array | None]:
        """The measured distances and squared weights of all pairs, formed on demand (m,),
        in the ``stored`` form of ``pair_normal_equations`` (for comparisons: the model's
        own passes recompute them per block)."""
        w = self.pair_weights
        return self.measured, None if w is None else w * w

    def _point_cov(self) -> Array | None:
        """All pairs: the points' covariances / mean distance variance (None: unweighted)."""
        f = self.noise_factors
        return None if f is None else f @ np.swapaxes(f, 1, 2)

    def noise_map(self, x: ArrayLike) -> scipy.sparse.csr_array | None:
        """How point noise reaches the residuals: ``r ≈ D ε`` with ε the measured points'
        coordinate errors (iid, m × 3n sparse). ``None`` when the residuals are whitened
        (they are then independent by construction)."""
        if self.chol_banded is not None:
            return None
        diff, length = self._predicted(x)
        d = _pair_map(self.pairs, diff / length[:, None], self.n_poses)
        w = self.pair_weights
        if w is None or self.noise_factors is None:
            return d
        # weighted distances of points with correlated coordinate errors e_i = L_i ε_i
        blocks = scipy.sparse.block_diag(list(self.noise_factors), format="csr")
        return scipy.sparse.csr_array(scipy.sparse.diags(w) @ d @ blocks)


def _pair_map(pairs: NDArray[np.intp], u: Array, n_poses: int) -> scipy.sparse.csr_array:
    """Sparse (n_pairs, 3 n_poses) map of point displacements to pair distances:
    row k holds +u_k at point j and −u_k at point i of pair k = (i, j)."""
    m = pairs.shape[0]
    rows = np.repeat(np.arange(m), 6)
    cols = np.concatenate(
        [3 * pairs[:, 1:2] + np.arange(3), 3 * pairs[:, 0:1] + np.arange(3)], axis=1
    ).ravel()
    vals = np.concatenate([u, -u], axis=1).ravel()
    return scipy.sparse.csr_array((vals, (rows, cols)), shape=(m, 3 * n_poses))


def _distance_weights(points: Array, pairs: NDArray[np.intp], cov: Array, scale: float) -> Array:
    """All pairs: per-distance weights √(mean Var L / Var L_k), mean Var L = ``scale`` [m²]."""
    d = points[pairs[:, 1]] - points[pairs[:, 0]]
    u = d / np.linalg.norm(d, axis=1)[:, None]
    a, b = pairs[:, 0], pairs[:, 1]
    var = np.einsum("mi,mij,mj->m", u, cov[a] + cov[b], u)
    return np.asarray(np.sqrt(scale / var), dtype=np.float64)


def _distance_cholesky(points: Array, pairs: NDArray[np.intp], cov: Array) -> tuple[Array, float]:
    """Banded lower Cholesky factor of Cov(L) / mean(Var L) for consecutive pairs, and
    mean(Var L) [m²]."""
    d = points[pairs[:, 1]] - points[pairs[:, 0]]
    u = d / np.linalg.norm(d, axis=1)[:, None]
    a, b = pairs[:, 0], pairs[:, 1]
    var = np.einsum("mi,mij,mj->m", u, cov[a] + cov[b], u)
    off = -np.einsum("mi,mij,mj->m", u[:-1], cov[b[:-1]], u[1:])  # Cov(L_i, L_{i+1})
    scale = float(np.mean(var))
    banded = np.zeros((2, var.size))
    banded[0] = var / scale
    banded[1, :-1] = off / scale
    try:
        return scipy.linalg.cholesky_banded(banded, lower=True), scale
    except np.linalg.LinAlgError:
        raise DataError(
            "distance model: the distance covariance is not positive definite"
        ) from None
