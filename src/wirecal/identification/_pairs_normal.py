"""The all-pairs distance model without its n(n−1)/2 Jacobian rows (issue 17.3).

With the distances of all pairs of n points the dense Jacobian has n(n−1)/2 rows: 5·10⁷ ×
~25 at 10⁴ poses (10 GB). Everything the solve needs is a sum over pairs, streamed here a
block of pairs at a time (a few rows i of the upper triangle i < j, sized to stay in cache).

Derivation. Pair (i, j), i < j: model points P_i, P_j with the unit vector u = (P_j − P_i)/d,
d = |P_j − P_i|, measured distance d̃ = |P̃_j − P̃_i|, weight w (1 unweighted). The row is
``r = w (d̃ − d)`` and, J_i = ∂P_i/∂x (3, k) the points' parameter Jacobian,
``∂r/∂x = −w uᵀ (J_j − J_i)``. Hence, with B_ij = w² u uᵀ (symmetric 3 × 3, the same
for (j, i) since u only changes sign):

* ``N = JᵀJ = Σ_{i<j} (J_j − J_i)ᵀ B_ij (J_j − J_i)
  = Σ_i J_iᵀ A_i J_i − (X + Xᵀ)`` with ``A_i = Σ_{j≠i} B_ij`` (per point, 3 × 3) and
  ``X = Σ_{i<j} J_iᵀ B_ij J_j``. For a block of rows i, ``Σ_j B_ij J_j`` is one
  (3B × 3n)·(3n × k) product of the stacked B_ij with the stacked J_j, so X costs one
  matrix product per block and no pair row of length k is ever formed;
* ``g = Jᵀr = Σ_i J_iᵀ F_i`` with ``F_i = Σ_{j≠i} w² (d̃ − d) u_ij`` (u_ij from i to j:
  the pair adds +w²e u to F_i and −w²e u to F_j);
* ``SSR = Σ_{i<j} w² (d̃ − d)²``;
* the covariance of correlated distances needs the noise map's transpose applied to J:
  with D the pair map (row of (i, j): +u at j, −u at i), J = −W D J_p, the rows' noise
  ``W D L ε`` (L = blockdiag of the points' error factors), so ``(W D L)ᵀ J = −Lᵀ H`` with
  ``H = Dᵀ W² D J_p``, row block i: ``H_i = A_i J_i − Σ_{j≠i} B_ij J_j`` (the same
  products plus their transposes), and ``|W D L|²_F = Σ_{i<j} w² uᵀ (C_i + C_j) u``,
  C = L Lᵀ (2 Σ w² unweighted).

Weights: with point covariances C_i (divided by their mean distance variance, the model's
``noise_factors`` F_i, C = F Fᵀ) a distance has variance ``ũᵀ (C_i + C_j) ũ`` (ũ of the
measured points) and weight w² = 1 / that, computed here per block instead of stored.

The identifiability analysis needs more than N: forming N squares the condition number
(a null direction of J shows an eigenvalue of ε·λ₁, a singular value of √ε·σ₁, not ε·σ₁).
:func:`pair_gram_factor` therefore takes the eigenvectors V₀ of N with eigenvalues below
``REFINE`` · λ₁ (every null and weak direction) and recomputes their Gram matrix
``(J V₀)ᵀ (J V₀)`` directly from the pairs (rows ``−w uᵀ (δ_j − δ_i)``, δ = J_p V₀: an
exact null direction gives rows of rounding size, as in the dense rows). The factor
``[Λ₁^½ V₁ᵀ; L₀ᵀ V₀ᵀ]`` (L₀ L₀ᵀ the recomputed Gram) then stands in for J. N is
scaled by the analysis' units (1 mm ↔ 1 mrad) for this, so REFINE = 10⁻⁶ of the largest
eigenvalue is a singular value of 10⁻³ of the largest: every direction the analysis
reports weak (below 10⁻³) or dependent (below rtol = 10⁻⁸ on the pivoted-QR diagonal) is
computed from the pairs, and the directions from N's eigenvalues are ≥ 10⁻⁶ λ₁, where N's
rounding (ε λ₁) is ≤ 10⁻¹⁰ of them. The analysis then applies its rank rule unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from wirecal.identification._pairs_kernel import SYM, fast_path_note, kernel
from wirecal.identification._pairs_tiles import noise_norms, tile_sums

Array = NDArray[np.float64]

#: Pairs per block of :func:`_blocks` (the row blocks of the passes that take whole rows).
PAIRS_PER_BLOCK = 49152

#: Tile side of the sums: a tile's B blocks (3T × 3T) are 1.2 MB, the size of the core's
#: cache, and its product with the Jacobian (3T × k) runs near BLAS's peak.
TILE = 128

#: From this many pairs (2,000 poses) on the compiled kernel is used when numba is installed:
#: below it numba's import and the kernel's load (0.3–0.9 s CPU once per process) cost more
#: than the kernel saves (1,000 poses: 0.38 s against 0.46 s in numpy, measured).
COMPILED_FROM = 2_000_000

#: Eigenvalues of the (diagonally scaled) N below this fraction of the largest are
#: recomputed from the pairs in the identifiability factor: singular values below 10⁻³ of
#: the largest, every direction the analysis calls weak or dependent.
REFINE = 1e-6


@dataclass(frozen=True)
class NormalEquations:
    """``JᵀJ`` (k, k), ``Jᵀr`` (k,), ``rᵀr`` and the number of rows m of a model's
    Jacobian columns; with ``noise`` also the noise map's transpose applied to J (3n, k)
    and the map's squared Frobenius norm (see :func:`wirecal.identification.fit_covariance`).
    ``normal`` is None when only the gradient was asked for."""

    normal: Array | None
    gradient: Array
    ssr: float
    rows: int
    noise_t_jac: Array | None = None
    noise_frob2: float = 0.0
    noise_s2: float = 0.0  # |S|²_F, S = (WDL)ᵀ(WDL), for the χ² test's tr Q² (``_chi2``)
    noise_lmax: float = 0.0  # an upper bound on S's largest eigenvalue (``noise_norms``)
    ssr_floor: float = 0.0  # the SSR's rounding, 2ε √(SSR Σ w²d²)


def _blocks(n: int):
    """Row ranges [i0, i1) of the upper triangle, each ~PAIRS_PER_BLOCK pairs."""
    i0 = 0
    while i0 < n - 1:
        step = max(1, PAIRS_PER_BLOCK // max(n - i0, 1))
        i1 = min(i0 + step, n - 1)
        yield i0, i1
        i0 = i1


def _upper(i0: int, i1: int, n: int) -> Array:
    """1.0 where column j (of i0…n−1) lies above row i (of i0…i1−1), else 0, (B, n − i0)."""
    return (np.arange(i0, n)[None, :] > np.arange(i0, i1)[:, None]).astype(float)


def _unit(pt: Array, i0: int, i1: int, keep: Array) -> tuple[list[Array], Array]:
    """Unit vectors i → j as three (B, n − i0) coordinate arrays and the distances, from
    rows i0…i1−1 to the points i0…n−1 (``pt`` the points as (3, n)); 0 outside the upper
    triangle. Coordinates apart: a (…, 3) innermost axis is 3–5× slower in numpy."""
    diff = [pt[a][None, i0:] - pt[a][i0:i1, None] for a in range(3)]
    d2 = diff[0] * diff[0]
    d2 += diff[1] * diff[1]
    d2 += diff[2] * diff[2]
    dist = np.sqrt(d2)
    inv = np.divide(keep, dist, out=np.zeros_like(dist), where=dist > 0)
    for c in diff:
        c *= inv
    dist *= keep
    return diff, dist


def _offset(i: int, n: int) -> int:
    """Index of pair (i, i + 1) in the row-major list of pairs i < j."""
    return i * (n - 1) - i * (i - 1) // 2


def _weights2(
    measured_t: Array,
    cov: Array | None,
    i0: int,
    i1: int,
    keep: Array,
    stored: tuple[Array, Array | None] | None = None,
) -> tuple[Array, Array]:
    """Squared weights w² (B, n − i0) and measured distances of the block's pairs; from
    ``stored`` (the measured distances and w² of all pairs, row-major i < j) when given."""
    if stored is not None:
        n = measured_t.shape[1]
        sl = slice(_offset(i0, n), _offset(i1, n))
        mask = keep > 0
        dist_m = np.zeros_like(keep)
        dist_m[mask] = stored[0][sl]
        if stored[1] is None:
            return keep, dist_m
        w2 = np.zeros_like(keep)
        w2[mask] = stored[1][sl]
        return w2, dist_m
    um, dist_m = _unit(measured_t, i0, i1, keep)
    if cov is None:
        return keep, dist_m
    var = np.zeros_like(keep)
    for a in range(3):
        for c in range(3):
            var += um[a] * um[c] * (cov[i0:i1, a, c][:, None] + cov[i0:, a, c][None, :])
    return np.divide(keep, var, out=np.zeros_like(var), where=keep > 0), dist_m


def pair_normal_equations(
    model_points: Array,
    point_jacobian: Array | None,
    measured_points: Array,
    point_cov: Array | None = None,
    *,
    level: str = "normal",
    stored: tuple[Array, Array | None] | None = None,
) -> NormalEquations:
    """Sums over all pairs i < j of the residuals ``w_ij (|P̃_j − P̃_i| − |P_j − P_i|)``.

    ``model_points`` P and ``measured_points`` P̃ (n, 3) [m], ``point_jacobian`` ∂P/∂x
    (n, 3, k) (None for ``level="cost"``), ``point_cov`` the points' covariances divided
    by the mean distance variance (n, 3, 3) (None: unweighted, and the points' noise
    isotropic). ``level``: ``"cost"`` (SSR only), ``"gradient"`` (SSR and Jᵀr),
    ``"normal"`` (also JᵀJ) or ``"noise"`` (also the noise map's products). ``stored``:
    the measured distances and squared weights (None: 1) of all pairs in row-major i < j
    order, when the caller holds them (else computed per block from the points).

    With numba installed and from ``COMPILED_FROM`` pairs on, the pairs are visited a tile
    of TILE × TILE at a time by the compiled kernel (``_pairs_tiles``, ``_pairs_kernel``),
    the tile's B blocks times the points' Jacobian one BLAS product per tile (two for
    ``"noise"``); else in numpy, a block of rows at a time (``_row_sums``). Both give the
    same sums to rounding.
    """
    n = model_points.shape[0]
    k = 0 if point_jacobian is None else point_jacobian.shape[2]
    rows = n * (n - 1) // 2
    lv = _LEVELS.index(level)
    pt = np.ascontiguousarray(np.asarray(model_points, dtype=float).T)
    mt = np.ascontiguousarray(np.asarray(measured_points, dtype=float).T)
    # the points' Jacobian per coordinate, (3, n, k): J_j's row a for every j at once, its
    # rigid-motion part removed (the pairs do not see it: the same sums in exact
    # arithmetic, without the cancellation of Σ J_iᵀA_iJ_i − 2X when the points' Jacobians
    # are nearly alike, e.g. poses close together)
    jt = None
    if point_jacobian is not None:
        jt = np.ascontiguousarray(_off_rigid(pt.T, point_jacobian).transpose(1, 0, 2))
    if jt is None:
        lv = 0
    # N and the noise products through a basis of the Jacobian's column space: J_p = Q Wᵀ,
    # Q (3n, r) with r = rank ≤ k (a free set with dependent columns, 23 with rank 11 for
    # the SE4300's distances): the products per block cost r columns instead of k
    jq, w_t = jt, None
    if jt is not None and lv >= 2:
        jq, w_t = _column_basis(jt)
    compiled = pair_kernel(rows)
    if compiled is not None:
        acc, force, a_diag, cross, h_off = tile_sums(
            compiled, pt, mt, point_cov, stored, jq, lv, max(1, min(TILE, n))
        )
    else:
        acc, force, a_diag, cross, h_off = _row_sums(pt, mt, point_cov, stored, jq, lv)
    ssr, size2 = float(acc[0]), float(acc[1])
    floor = 2.0 * np.finfo(float).eps * float(np.sqrt(max(ssr, 0.0) * size2))
    if jt is None:
        return NormalEquations(None, np.zeros(0), ssr, rows, ssr_floor=floor)
    # g = Jᵀr with ∂r/∂x = −w uᵀ(J_j − J_i): the pair adds w²e uᵀ J_i − w²e uᵀ J_j
    gradient = np.einsum("cnk,cn->k", jt, force)
    if lv < 2:
        return NormalEquations(None, gradient, ssr, rows, ssr_floor=floor)
    assert jq is not None and a_diag is not None
    aj = np.einsum("acn,cnk->ank", a_diag, jq)  # A_i J_i, (3, n, kq)
    diag = np.einsum("ank,anl->kl", jq, aj)
    normal = diag - cross - cross.T
    if w_t is not None:
        normal = w_t.T @ normal @ w_t
    normal = 0.5 * (normal + normal.T)
    if h_off is None:
        return NormalEquations(normal, gradient, ssr, rows, ssr_floor=floor)
    h = (aj - h_off).transpose(1, 0, 2)  # (n, 3, kq) rows of Dᵀ W² D J_p
    if w_t is not None:
        h = h @ w_t
    # |W D L|²_F = Σ_{i<j} w² uᵀ(C_i + C_j)u = Σ_i C_i : A_i (u of the model points)
    s2, lmax = noise_norms(a_diag, point_cov, float(acc[2]))
    if point_cov is None:
        frob2 = float(np.einsum("ccn->", a_diag))
        nt = -h
    else:
        frob2 = float(np.einsum("ncd,cdn->", point_cov, a_diag))
        factors = np.linalg.cholesky(point_cov)
        nt = -np.einsum("nca,nck->nak", factors, h)
    return NormalEquations(
        normal, gradient, ssr, rows, nt.reshape(3 * n, k), frob2, s2, lmax, floor
    )


def _row_sums(
    pt: Array,
    mt: Array,
    point_cov: Array | None,
    stored: tuple[Array, Array | None] | None,
    jt: Array | None,
    lv: int,
) -> tuple[Array, Array, Array | None, Array, Array | None]:
    """The sums in numpy, a block of rows of the triangle at a time (``_blocks``): SSR,
    Σ w²d̃², Σ w⁴(uᵀC_iu)(uᵀC_ju) (3,), the forces F (3, n), A (3, 3, n), X (k, k), the
    transposed products Σ_j B_ij J_j over both sides (3, n, k) (None below their level)."""
    n = pt.shape[1]
    k = 0 if jt is None else jt.shape[2]
    want_n = lv >= 2
    acc = np.zeros(3)
    force = np.zeros((3, n))
    a_diag = np.zeros((3, 3, n)) if want_n else None
    cross = np.zeros((k, k))
    h_off = np.zeros((3, n, k)) if lv == 3 else None
    for i0, i1 in _blocks(n):
        keep = _upper(i0, i1, n)
        w2, dist_m = _weights2(mt, point_cov, i0, i1, keep, stored)
        acc[1] += float(np.einsum("bj,bj,bj->", w2, dist_m, dist_m))
        if lv == 0:
            d2 = np.zeros_like(keep)
            for a in range(3):
                c = pt[a][None, i0:] - pt[a][i0:i1, None]
                d2 += c * c
            e = dist_m - np.sqrt(d2) * keep
            acc[0] += float(np.einsum("bj,bj,bj->", w2, e, e))
            continue
        u, dist = _unit(pt, i0, i1, keep)
        e = dist_m - dist
        w2e = w2 * e
        acc[0] += float(np.einsum("bj,bj->", w2e, e))
        for a in range(3):
            fb = w2e * u[a]
            force[a, i0:i1] += fb.sum(axis=1)
            force[a, i0:] -= fb.sum(axis=0)
        if not want_n:
            continue
        assert jt is not None and a_diag is not None
        # B_ij[a, c] = w² u_a u_c per pair; X += Σ_b J_bᵀ Σ_j B_bj J_j, row by row of B
        off = np.zeros((3, i1 - i0, k))
        for a, c in SYM:
            bac = w2 * u[a] * u[c]
            rs, cs = bac.sum(axis=1), bac.sum(axis=0)
            a_diag[a, c, i0:i1] += rs
            a_diag[a, c, i0:] += cs
            off[a] += bac @ jt[c, i0:]
            if a != c:
                a_diag[c, a, i0:i1] += rs
                a_diag[c, a, i0:] += cs
                off[c] += bac @ jt[a, i0:]
            if h_off is not None:  # the transposed products: Σ_b B_bj J_b for each j
                h_off[c, i0:] += bac.T @ jt[a, i0:i1]
                if a != c:
                    h_off[a, i0:] += bac.T @ jt[c, i0:i1]
        for a in range(3):
            cross += jt[a, i0:i1].T @ off[a]
        if h_off is not None:
            h_off[:, i0:i1] += off
            ci, cj = np.ones_like(keep), np.ones_like(keep)
            if point_cov is not None:  # uᵀC_iu and uᵀC_ju per pair
                ci = np.sum([u[a] * u[c] * point_cov[i0:i1, a, c][:, None] for a, c in _ALL], 0)
                cj = np.sum([u[a] * u[c] * point_cov[i0:, a, c][None, :] for a, c in _ALL], 0)
            acc[2] += float(np.einsum("bj,bj,bj,bj->", w2, w2, ci, cj))
    return acc, force, a_diag, cross, h_off


_ALL = tuple((a, c) for a in range(3) for c in range(3))

#: Columns of the (column-normalised) point Jacobian below this singular value, relative
#: to the largest, are dependent to rounding and left out of the tiles' products.
RANK_TOL = 1e-12


def _column_basis(jt: Array) -> tuple[Array, Array | None]:
    """``jt`` (3, n, k) as Q (3, n, r) and Wᵀ (r, k) with jt = Q Wᵀ to ``RANK_TOL`` of its
    normalised columns, r its rank; (jt, None) when it has full column rank."""
    k = jt.shape[2]
    flat = jt.reshape(-1, k)
    norms = np.linalg.norm(flat, axis=0)
    norms[norms == 0] = 1.0
    scaled = flat / norms
    _, s, vt = np.linalg.svd(scaled, full_matrices=False)
    r = int(np.sum(s > RANK_TOL * s[0])) if s.size and s[0] > 0 else 0
    if r == 0 or r >= k:
        return jt, None
    v = vt[:r].T  # (k, r)
    q = np.ascontiguousarray((scaled @ v).reshape(jt.shape[0], jt.shape[1], r))
    return q, v.T * norms[None, :]


def pair_kernel(rows: int):
    """The compiled tile kernel for ``rows`` pairs from ``COMPILED_FROM`` pairs on when
    numba is installed (below it numba's import costs more than it saves); None: numpy."""
    if rows >= COMPILED_FROM:
        fn, on = kernel()
        return fn if on else None
    return None


_LEVELS = ("cost", "gradient", "normal", "noise")


def pair_sums_memo(
    holder: object, x: Array, cols: NDArray[np.intp], level: str
) -> NormalEquations | None:
    """The sums ``holder`` kept (``_pair_sums_memo``: x's bytes, columns, sums) sliced to
    ``cols`` when they were computed at the same x for a superset of ``cols`` at a level
    at least ``level``; else None."""
    memo = getattr(holder, "_pair_sums_memo", None)
    if memo is None or memo[0] != np.asarray(x, dtype=float).tobytes():
        return None
    have, eq = memo[1], memo[2]
    if _LEVELS.index(level) > (3 if eq.noise_t_jac is not None else 2):
        return None
    pos = np.searchsorted(have, cols)
    if np.any(pos >= have.size) or not np.array_equal(have[np.minimum(pos, have.size - 1)], cols):
        return None
    nt = None
    if level == "noise" and eq.noise_t_jac is not None:
        nt = eq.noise_t_jac[:, pos]
    return NormalEquations(
        eq.normal[np.ix_(pos, pos)],
        eq.gradient[pos],
        eq.ssr,
        eq.rows,
        nt,
        eq.noise_frob2,
        eq.noise_s2,
        eq.noise_lmax,
        eq.ssr_floor,
    )


def pair_direction_gram(
    model_points: Array,
    measured_points: Array,
    displacement: Array,
    point_cov: Array | None = None,
    stored: tuple[Array, Array | None] | None = None,
) -> Array:
    """``(J V)ᵀ (J V)`` (c, c) of the all-pairs rows for the parameter directions V, from
    ``displacement`` δ = J_p V (n, 3, c): rows ``−w uᵀ (δ_j − δ_i)`` a block at a time."""
    n, c = displacement.shape[0], displacement.shape[2]
    pt = np.ascontiguousarray(np.asarray(model_points, dtype=float).T)
    mt = np.ascontiguousarray(np.asarray(measured_points, dtype=float).T)
    dt = np.ascontiguousarray(displacement.transpose(1, 2, 0))  # (3, c, n)
    gram = np.zeros((c, c))
    for i0, i1 in _blocks(n):
        keep = _upper(i0, i1, n)
        u, _ = _unit(pt, i0, i1, keep)
        w2, _ = _weights2(mt, point_cov, i0, i1, keep, stored)
        w = np.sqrt(w2)
        for v in range(c):
            row = np.zeros_like(keep)
            for a in range(3):  # uᵀ δ_j − uᵀ δ_i
                row += u[a] * (dt[a, v, i0:][None, :] - dt[a, v, i0:i1][:, None])
            row *= w
            rows_v = row.ravel()
            if v == 0:
                flat = np.empty((c, rows_v.size))
            flat[v] = rows_v
        gram += flat @ flat.T
    return 0.5 * (gram + gram.T)


#: A low direction whose displacement field, rigid motions removed, is below this fraction
#: of the (unit-scaled) point Jacobian's norm is a null direction of the pair rows.
RIGID_TOL = 1e-12


def _rigid_fields(points: Array) -> Array:
    """The 6 infinitesimal rigid motions of the points, (3n, 6): translations along x, y,
    z and rotations e_a × p_i."""
    n = points.shape[0]
    out = np.zeros((n, 3, 6))
    out[:, :, :3] = np.eye(3)
    for a in range(3):
        out[:, :, 3 + a] = np.cross(np.eye(3)[a], points)
    return out.reshape(3 * n, 6)


def _off_rigid(points: Array, field: Array) -> Array:
    """``field`` (n, 3, c) with its least-squares rigid-motion part removed (per column)."""
    n, c = field.shape[0], field.shape[2]
    flat = field.reshape(3 * n, c)
    q, _ = np.linalg.qr(_rigid_fields(points))
    return (flat - q @ (q.T @ flat)).reshape(n, 3, c)


def pair_gram_factor(
    model_points: Array,
    point_jacobian: Array,
    measured_points: Array,
    point_cov: Array | None = None,
    scale: Array | None = None,
    normal: Array | None = None,
    stored: tuple[Array, Array | None] | None = None,
) -> Array:
    """A (k, k) factor R with ``RᵀR = JᵀJ`` of the all-pairs rows for the identifiability
    analysis, whose null and weak directions are as accurate as the rows' own (see the
    module docstring): the eigen-decomposition of N with its columns scaled by ``scale``
    (the analysis' units, 1 mm ↔ 1 mrad; None: 1), the directions below ``REFINE`` of the
    largest eigenvalue recomputed from the pairs. ``normal``: N when already computed;
    ``stored`` as in :func:`pair_normal_equations`."""
    if normal is None:
        normal = pair_normal_equations(
            model_points, point_jacobian, measured_points, point_cov, stored=stored
        ).normal
    assert normal is not None
    k = normal.shape[0]
    d = np.ones(k) if scale is None else np.asarray(scale, dtype=float)
    lam, v = np.linalg.eigh(normal * np.outer(d, d))
    top = lam[-1] if lam.size and lam[-1] > 0 else 1.0
    low = lam < REFINE * top
    factor = np.zeros((k, k))
    big = ~low
    factor[big] = np.sqrt(lam[big])[:, None] * v[:, big].T
    if np.any(low):
        v0 = v[:, low] * d[:, None]  # the directions in the unscaled parameters
        delta = np.einsum("nck,kv->ncv", point_jacobian, v0)
        # the pairs do not see a rigid motion of the points (D annihilates it exactly): a
        # direction whose displacement is one to rounding is a null direction of J, no
        # pass over the pairs needed; the others (weak, or flexes of a degenerate point
        # set) get their Gram matrix from the pairs
        n, c = delta.shape[0], delta.shape[2]
        flat = delta.reshape(3 * n, c)
        perp = _off_rigid(model_points, delta).reshape(3 * n, c)
        _, sv, zt = np.linalg.svd(perp, full_matrices=False)
        size = float(np.linalg.norm(point_jacobian * d))  # ‖J_p‖_F in the scaled parameters
        seen = sv > RIGID_TOL * size
        if np.any(seen):
            z = zt[seen].T  # (c, c_seen) combinations of the low directions
            g0 = pair_direction_gram(
                model_points, measured_points, (flat @ z).reshape(n, 3, -1), point_cov, stored
            )
            w, y = np.linalg.eigh(g0)
            combo = v[:, low] @ z @ y  # (k, c_seen) in the scaled parameters
            rows_low = np.sqrt(np.clip(w, 0.0, None))[:, None] * combo.T
            factor[np.flatnonzero(low)[: rows_low.shape[0]]] = rows_low
    return factor / d[None, :]


def pair_sums_note(model_name: str, n_poses: int) -> str | None:
    """A note for a distance-all calibration whose sums will run without the compiled
    kernel (numba absent or turned off) at a size where it matters; None otherwise."""
    if model_name != "distance-all" or n_poses * (n_poses - 1) // 2 < COMPILED_FROM:
        return None
    return fast_path_note()
