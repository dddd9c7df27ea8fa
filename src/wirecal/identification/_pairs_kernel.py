"""The element-wise part of the all-pairs sums (``_pairs_normal``), one tile of pairs at a
time, compiled with numba (the optional ``fast`` extra; issue 17.3). Without numba the
sums run in numpy (``_pairs_normal._row_sums``, the same arithmetic by blocks of rows).

A tile is the pairs (i, j), i < j, with i in rows [i0, i0 + T) and j in columns
[j0, j0 + T) of the upper triangle; pairs outside the triangle (j ≤ i on a diagonal tile,
j ≥ n past the last point) contribute nothing. Per pair, d the model distance, d̃ the
measured one, u the unit vector i → j, w² the squared weight, e = d̃ − d:

* ``acc`` += (Σ w² e², Σ w² d̃²) — the SSR and the size its rounding is measured by;
* level ≥ 1: ``force[:, i]`` += w² e u, ``force[:, j]`` −= w² e u;
* level ≥ 2: ``adiag[s, i]`` and ``adiag[s, j]`` += w² u_a u_c for the six entries
  s = (a, c), a ≤ c, of B = w² u uᵀ; and the tile's B blocks are written to ``bt``
  (3T, 3T), ``bt[a T + i, c T + j] = B_ij[a, c]`` (0 outside the triangle), for the
  matrix products the caller does with BLAS.
* level 3: ``acc[2]`` += w⁴ (uᵀC_i u)(uᵀC_j u) (C the points' covariances, the identity
  unweighted) — the off-diagonal blocks' part of |DᵀW²D|²_F for the χ² test's tr Q²
  (``_chi2``).

Weights: ``cov6`` (6, n) the six entries of the points' covariances (scaled) gives
w² = 1 / (ũᵀ (C_i + C_j) ũ), ũ the measured unit vector (an empty (6, 0) array:
unweighted, w² = 1); ``stored_d`` / ``stored_w2`` the measured distances / squared weights
of all pairs in row-major order (empty: computed from the points).

The compiled kernel is used when numba imports (``kernel()``; ``WIRECAL_NUMBA=0`` turns
it off); it and the numpy path give the same sums to rounding (a test compares them to
1e-12). numba compiles once per machine (``cache=True``, ~2 s the first time). Its loop is
scalar: numba's strict floating point (``fastmath=False``) does not vectorise the per-row
sums, and a vectorised variant with the row sums done by BLAS measured no faster.
"""

from __future__ import annotations

import os
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

#: The six entries (a, c), a ≤ c, of a symmetric 3 × 3 matrix, in ``adiag``'s order.
SYM = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))

_COMPILED: list = []  # [kernel or None] once tried


def _offset(i: int, n: int) -> int:
    return i * (n - 1) - i * (i - 1) // 2


def _compile() -> Callable | None:
    """The numba kernel, or None when numba is absent or turned off."""
    if os.environ.get("WIRECAL_NUMBA", "1").strip() in ("0", "off", "no", "false"):
        return None
    try:
        from numba import njit
    except ImportError:
        return None

    def tile_numba(pt, mt, cov6, stored_d, stored_w2, i0, j0, t, level, acc, force, adiag, bt):
        n = pt.shape[1]
        weighted = cov6.shape[1] > 0
        have_d = stored_d.shape[0] > 0
        have_w = stored_w2.shape[0] > 0
        if level >= 2:
            bt[:, :] = 0.0
        ssr = 0.0
        size2 = 0.0
        off4 = 0.0
        for li in range(t):
            i = i0 + li
            if i >= n:
                break
            xi, yi, zi = pt[0, i], pt[1, i], pt[2, i]
            mxi, myi, mzi = mt[0, i], mt[1, i], mt[2, i]
            fx = 0.0
            fy = 0.0
            fz = 0.0
            a0 = 0.0
            a1 = 0.0
            a2 = 0.0
            a3 = 0.0
            a4 = 0.0
            a5 = 0.0
            base = i * (n - 1) - i * (i - 1) // 2 - i - 1
            lj0 = i + 1 - j0
            if lj0 < 0:
                lj0 = 0
            lj1 = n - j0
            if lj1 > t:
                lj1 = t
            for lj in range(lj0, lj1):
                j = j0 + lj
                dx = pt[0, j] - xi
                dy = pt[1, j] - yi
                dz = pt[2, j] - zi
                d = np.sqrt(dx * dx + dy * dy + dz * dz)
                if have_d:
                    dm = stored_d[base + j]
                    w2 = stored_w2[base + j] if have_w else 1.0
                else:
                    ex = mt[0, j] - mxi
                    ey = mt[1, j] - myi
                    ez = mt[2, j] - mzi
                    dm2 = ex * ex + ey * ey + ez * ez
                    dm = np.sqrt(dm2)
                    w2 = 1.0
                    if weighted:
                        quad = (
                            ex * ex * (cov6[0, i] + cov6[0, j])
                            + 2.0 * ex * ey * (cov6[1, i] + cov6[1, j])
                            + 2.0 * ex * ez * (cov6[2, i] + cov6[2, j])
                            + ey * ey * (cov6[3, i] + cov6[3, j])
                            + 2.0 * ey * ez * (cov6[4, i] + cov6[4, j])
                            + ez * ez * (cov6[5, i] + cov6[5, j])
                        )
                        w2 = dm2 / quad
                e = dm - d
                w2e = w2 * e
                ssr += w2e * e
                size2 += w2 * dm * dm
                if level < 1:
                    continue
                inv = 1.0 / d if d > 0.0 else 0.0
                ux = dx * inv
                uy = dy * inv
                uz = dz * inv
                gx = w2e * ux
                gy = w2e * uy
                gz = w2e * uz
                fx += gx
                fy += gy
                fz += gz
                force[0, j] -= gx
                force[1, j] -= gy
                force[2, j] -= gz
                if level < 2:
                    continue
                b00 = w2 * ux * ux
                b01 = w2 * ux * uy
                b02 = w2 * ux * uz
                b11 = w2 * uy * uy
                b12 = w2 * uy * uz
                b22 = w2 * uz * uz
                a0 += b00
                a1 += b01
                a2 += b02
                a3 += b11
                a4 += b12
                a5 += b22
                adiag[0, j] += b00
                adiag[1, j] += b01
                adiag[2, j] += b02
                adiag[3, j] += b11
                adiag[4, j] += b12
                adiag[5, j] += b22
                bt[li, lj] = b00
                bt[li, t + lj] = b01
                bt[li, 2 * t + lj] = b02
                bt[t + li, lj] = b01
                bt[t + li, t + lj] = b11
                bt[t + li, 2 * t + lj] = b12
                bt[2 * t + li, lj] = b02
                bt[2 * t + li, t + lj] = b12
                bt[2 * t + li, 2 * t + lj] = b22
                if level < 3:
                    continue
                ci = 1.0
                cj = 1.0
                if weighted:
                    ci = (
                        ux * ux * cov6[0, i]
                        + 2.0 * ux * uy * cov6[1, i]
                        + 2.0 * ux * uz * cov6[2, i]
                        + uy * uy * cov6[3, i]
                        + 2.0 * uy * uz * cov6[4, i]
                        + uz * uz * cov6[5, i]
                    )
                    cj = (
                        ux * ux * cov6[0, j]
                        + 2.0 * ux * uy * cov6[1, j]
                        + 2.0 * ux * uz * cov6[2, j]
                        + uy * uy * cov6[3, j]
                        + 2.0 * uy * uz * cov6[4, j]
                        + uz * uz * cov6[5, j]
                    )
                off4 += w2 * w2 * ci * cj
            if level >= 1:
                force[0, i] += fx
                force[1, i] += fy
                force[2, i] += fz
            if level >= 2:
                adiag[0, i] += a0
                adiag[1, i] += a1
                adiag[2, i] += a2
                adiag[3, i] += a3
                adiag[4, i] += a4
                adiag[5, i] += a5
        acc[0] += ssr
        acc[1] += size2
        if level >= 3:
            acc[2] += off4

    try:
        return njit(cache=True, fastmath=False, error_model="numpy", nogil=True)(tile_numba)
    except RuntimeError:
        # no writable place for numba's cache (a read-only install, no user cache
        # directory): compile in this process instead (~2 s once per process)
        return njit(cache=False, fastmath=False, error_model="numpy", nogil=True)(tile_numba)


def kernel() -> tuple[Callable | None, bool]:
    """The compiled tile kernel (None when numba is absent or turned off) and whether it
    is on; numba is imported and the kernel compiled once per process (from numba's
    cache after the first run on a machine)."""
    if not _COMPILED:
        _COMPILED.append(_compile())
    k = _COMPILED[0]
    return k, k is not None


def fast_path_note() -> str | None:
    """A one-line note when the compiled pair kernel is off (None when it is on)."""
    if kernel()[1]:
        return None
    return (
        "the compiled all-pairs kernel is off (numba not installed or WIRECAL_NUMBA=0): "
        "distance-all sums run in numpy, several times slower at 10^4 poses"
    )
