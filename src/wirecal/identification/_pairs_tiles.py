"""The all-pairs sums of ``_pairs_normal`` a tile of pairs at a time with the compiled
element-wise kernel (``_pairs_kernel``) and one BLAS product per tile (issue 17.3).

Tile (I, J), I ≤ J, holds the pairs i < j with i in rows [I t, I t + t) and j in columns
[J t, J t + t). The kernel writes the tile's B blocks as one (3t, 3t) matrix (row a t + i,
column c t + j: B_ij[a, c]) and the Jacobian's rows of tile J are stacked alike (row c t + j:
J_j[c]), so ``Σ_j B_ij J_j`` for the tile's rows is one (3t × 3t)·(3t × k) product, and
the transposed sums ``Σ_i B_ij J_i`` of the noise level the product of its transpose.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from wirecal.identification._pairs_kernel import SYM

Array = NDArray[np.float64]


def tile_sums(
    kernel: Callable,
    pt: Array,
    mt: Array,
    point_cov: Array | None,
    stored: tuple[Array, Array | None] | None,
    jt: Array | None,
    lv: int,
    t: int,
) -> tuple[Array, Array, Array | None, Array, Array | None]:
    """:func:`_tile_sums` with BLAS on one thread: the ~10⁴ products of a 10⁴-pose pass are
    (3t × 3t)·(3t × k), too small for threads, and a threaded OpenBLAS spent 3.4× the CPU
    of one thread on them (review of issue 17: 50.9 s against 17.8 s for a 10⁴-pose
    ``wirecal calibrate``). threadpoolctl comes with the ``fast`` extra, as numba does."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # the kernel without the limit: the same sums
        return _tile_sums(kernel, pt, mt, point_cov, stored, jt, lv, t)
    with threadpool_limits(limits=1, user_api="blas"):
        return _tile_sums(kernel, pt, mt, point_cov, stored, jt, lv, t)


def _tile_sums(
    kernel: Callable,
    pt: Array,
    mt: Array,
    point_cov: Array | None,
    stored: tuple[Array, Array | None] | None,
    jt: Array | None,
    lv: int,
    t: int,
) -> tuple[Array, Array, Array | None, Array, Array | None]:
    """What ``_pairs_normal._row_sums`` gives — SSR, Σ w²d̃², Σ w⁴(uᵀC_iu)(uᵀC_ju) (3,),
    the forces (3, n),
    A (3, 3, n), X (k, k), the transposed products (3, n, k) — from tiles of ``t`` points
    (``lv``: 0 cost, 1 gradient, 2 normal, 3 noise; ``jt`` the Jacobian (3, n, k))."""
    n = pt.shape[1]
    cov6 = np.zeros((6, 0))
    if point_cov is not None:
        cov6 = np.ascontiguousarray(np.stack([point_cov[:, a, c] for a, c in SYM]))
    sd = sw = np.zeros(0)
    if stored is not None:
        sd = np.ascontiguousarray(stored[0], dtype=float)
        sw = np.zeros(0) if stored[1] is None else np.ascontiguousarray(stored[1], dtype=float)
    n_t = -(-n // t)
    acc = np.zeros(3)
    force = np.zeros((3, n))
    adiag = np.zeros((6, n))
    bt = np.zeros((3 * t, 3 * t))
    k = 0 if jt is None else jt.shape[2]
    cross = np.zeros((k, k))
    h_off = None
    if lv < 2:
        for ti in range(n_t):
            for tj in range(ti, n_t):
                kernel(pt, mt, cov6, sd, sw, ti * t, tj * t, t, lv, acc, force, adiag, bt)
        return acc, force, None, cross, None
    assert jt is not None
    pad = np.zeros((3, n_t * t, k))
    pad[:, :n] = jt
    j_st = np.ascontiguousarray(pad.reshape(3, n_t, t, k).transpose(1, 0, 2, 3))
    j_st = j_st.reshape(n_t, 3 * t, k)  # j_st[J][c t + l] = J_{J t + l}[c] (0 past n)
    h_st = np.zeros((n_t, 3 * t, k)) if lv == 3 else None
    off = np.zeros((3 * t, k))
    prod = np.zeros((3 * t, k))
    for ti in range(n_t):
        off[:] = 0.0  # Σ_j B_ij J_j for the tile's rows i
        for tj in range(ti, n_t):
            kernel(pt, mt, cov6, sd, sw, ti * t, tj * t, t, lv, acc, force, adiag, bt)
            np.matmul(bt, j_st[tj], out=prod)
            off += prod
            if h_st is not None:  # the transposed products: Σ_i B_ij J_i for each j
                np.matmul(bt.T, j_st[ti], out=prod)
                h_st[tj] += prod
        cross += j_st[ti].T @ off
        if h_st is not None:
            h_st[ti] += off
    a_diag = np.zeros((3, 3, n))
    for s, (a, c) in enumerate(SYM):
        a_diag[a, c] = a_diag[c, a] = adiag[s]
    if h_st is not None:
        h_off = h_st.reshape(n_t, 3, t, k).transpose(1, 0, 2, 3).reshape(3, n_t * t, k)[:, :n]
    return acc, force, a_diag, cross, h_off


def noise_norms(a_diag: Array, point_cov: Array | None, off4: float) -> tuple[float, float]:
    """|S|²_F and an upper bound on S's largest eigenvalue, S = (WDL)ᵀ(WDL) (3n × 3n) the
    all-pairs noise map's Gram matrix, for the χ² test's tr Q² (``_chi2``).

    S has blocks S_ii = L_iᵀA_iL_i and S_ij = −w² L_iᵀuuᵀL_j (C_i = L_iL_iᵀ, the identity
    unweighted), so |S|²_F = Σ_i tr((A_i C_i)²) + 2 Σ_{i<j} w⁴ (uᵀC_iu)(uᵀC_ju), the last
    sum ``off4`` from the pass. Block Gershgorin: λ_max(S) ≤ max_i (λ_max(S_ii) +
    Σ_j |S_ij|₂), |S_ij|₂ = w²√(uᵀC_iu uᵀC_ju) ≤ w² c_max (c_max the largest eigenvalue
    of any C_i) and Σ_j w² = tr A_i."""
    if point_cov is None:
        ac = a_diag
        c_max, s_ii = 1.0, np.linalg.eigvalsh(a_diag.transpose(2, 0, 1))[:, -1]
    else:
        ac = np.einsum("acn,ncd->adn", a_diag, point_cov)
        c_max = float(np.linalg.eigvalsh(point_cov)[:, -1].max(initial=0.0))
        f = np.linalg.cholesky(point_cov)
        blocks = np.einsum("nca,cdn,ndb->nab", f, a_diag, f)
        s_ii = np.linalg.eigvalsh(blocks)[:, -1]
    s2 = float(np.einsum("acn,can->", ac, ac) + 2.0 * off4)
    row = s_ii + c_max * np.einsum("ccn->n", a_diag)
    return s2, float(row.max(initial=0.0))
