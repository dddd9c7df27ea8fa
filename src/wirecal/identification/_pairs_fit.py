"""``least_squares`` on a model's pair sums instead of its rows (the all-pairs distance
model, ``_pairs_normal``; issue 17.3).

The solver sees a residual vector r̃ (k + 1) and a Jacobian J̃ (k + 1, k) that stand for
the m pair rows: ``|r̃|² = SSR``, ``J̃ᵀr̃ = g = Jᵀr`` and ``J̃ᵀJ̃ = N``. Its quadratic model
``½|r̃ + J̃δ|² = ½SSR + gᵀδ + ½δᵀNδ`` is then the rows' own, and so are its steps.

Cost. N is a (3t × 3t)·(3t × k) product per tile of pairs; SSR and g are one element-
wise pass over the pairs (g adds the points' Jacobian, O(nk)). So:

* r̃(x) = (0, …, 0, √SSR(x)): one pass over the pairs that also gives the gradient (the
  force sums add little to the distances' cost), kept for ``jac`` at the same point, so
  an accepted point costs one pass; a trial point far (``REFRESH``) from N's point gets N
  in that pass too;
* J̃(x) = H [I; 0] R, with RᵀR = N_ref and H the Householder reflection that maps
  e_{k+1} to c = (b, √(1 − |b|²)), b = R⁻ᵀ g(x) / √SSR(x): then J̃ᵀr̃ = Rᵀ b √SSR = g(x).
  |b| ≤ 1 holds when N_ref is N(x) (bᵀb·SSR = gᵀN⁺g is the part of SSR the columns can
  remove); N_ref is N at the last point where it was evaluated and is evaluated again at
  x when x has moved more than ``REFRESH`` (in the parameters' scaling units, 10 mm / 10
  mrad) from there, or when |b| > 1. N changes by ~10⁻³ of itself per millimetre, so the
  steps are Gauss–Newton steps with an N accurate to ~10⁻² or better: the same minimum
  (the gradient is exact), a step or two more than with a fresh N, each one pass, where
  an N is several (10⁴ poses: 4 gradient passes against an N and 2 of them before);
* at the solution N is evaluated once more (with the noise map's products) for the
  covariance: the returned ``jac`` is a factor of N there;
* trf stops (status 2, its ``ftol``) as soon as the Gauss–Newton decrease still possible
  from an accepted point, gᵀN⁻¹g, is below ftol of the SSR or 10× the SSR's rounding
  (2ε √(SSR Σw²d²): each residual is a difference of distances ~1 m), and two Gauss–Newton
  steps with fresh gradients finish the fit, the second on the N and g of the final pass
  (the covariance's N is then that of the point one step of ≪ ftol before the result).
  On the rows trf finds this out by trial steps that the cost's rounding rejects one
  after another (8 of 11 evaluations of a 1,000-pose fit) and stops where it is, short of
  those last steps.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.optimize
from numpy.typing import NDArray

Array = NDArray[np.float64]


def _noise_gram(model, x: Array) -> Callable[[Array], float]:
    """``H ↦ |G H|²_F`` for the all-pairs noise map G = W D L at ``x`` and H (3n, c) in
    the points' error coordinates: the trace of the pair rows' Gram matrix of the point
    displacements δ_i = L_i H_i, one normal-equations pass over the pairs."""
    from wirecal.identification._pairs_normal import pair_normal_equations

    f = model.noise_factors
    cov = None if f is None else f @ np.swapaxes(f, 1, 2)

    def gram(h: Array) -> float:
        p = model.model_points(x)
        hp = h.reshape(p.shape[0], 3, -1)
        delta = hp if cov is None else np.einsum("nac,nck->nak", np.linalg.cholesky(cov), hp)
        eq = pair_normal_equations(p, delta, model.points, cov, level="normal")
        assert eq.normal is not None
        return float(np.trace(eq.normal))

    return gram


#: Distance (max over parameters, in x_scale units: 10 mm / 10 mrad) from N's point beyond
#: which it is evaluated again.
REFRESH = 10.0

#: Up to this many pairs (2,000 poses) tr Q² of the χ² test is exact, one more pass over
#: the pairs (``_noise_gram``); above it that pass (18 s CPU of 70 at 10⁴ poses, measured)
#: is replaced by a bound whose error in ν is below 3/ν relative (``fit_covariance``).
EXACT_GRAM_PAIRS = 2_000_000


def _factor(normal: Array, scale: Array) -> tuple[Array, Array, Array]:
    """N = D V Λ Vᵀ D with D = 1/scale (the parameters' units): √Λ (clipped at 0), V, D."""
    d = 1.0 / scale
    lam, v = np.linalg.eigh(normal / np.outer(d, d))
    return np.sqrt(np.clip(lam, 0.0, None)), v, d


def reduced_rows(normal: Array, gradient: Array, ssr: float, scale: Array) -> tuple[Array, Array]:
    """Residuals r̃ (k + 1,) and Jacobian J̃ (k + 1, k) with ``J̃ᵀJ̃ = N``, ``J̃ᵀr̃ = g`` and
    ``|r̃|² = SSR``, r̃ = √SSR e_{k+1} (see the module docstring); |b| is clipped at 1."""
    root, v, d = _factor(normal, scale)
    k = gradient.size
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(root > 0, (v.T @ (gradient / d)) / root, 0.0)
    r_fac = (root[:, None] * v.T) * d[None, :]  # RᵀR = N
    f = np.zeros(k + 1)
    f[-1] = np.sqrt(max(ssr, 0.0))
    b = a / f[-1] if f[-1] > 0 else np.zeros(k)
    nb = float(np.linalg.norm(b))
    if nb > 1.0:
        b /= nb
    c = np.append(b, np.sqrt(max(1.0 - float(b @ b), 0.0)))
    w = c.copy()
    w[-1] -= 1.0  # c − e_{k+1}
    q = np.eye(k + 1)[:, :k]
    ww = float(w @ w)
    if ww > 0:
        q = q - np.outer(w, (2.0 / ww) * w[:k])  # (I − 2wwᵀ/wᵀw)[:, :k]
    return f, q @ r_fac


def _consistent(normal: Array, gradient: Array, ssr: float, scale: Array) -> bool:
    """|b| ≤ 1 (to rounding): gᵀN⁺g ≤ SSR."""
    root, v, d = _factor(normal, scale)
    with np.errstate(divide="ignore", invalid="ignore"):
        a = np.where(root > 0, (v.T @ (gradient / d)) / root, 0.0)
    return float(a @ a) <= ssr * (1.0 + 1e-9) + 1e-300


def _solve(normal: Array, gradient: Array, scale: Array) -> Array:
    """N⁺ g, on N scaled by the parameters' units."""
    root, v, d = _factor(normal, scale)
    lam = root**2
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(lam > 1e-14 * lam.max(initial=0.0), 1.0 / lam, 0.0)
    return (v @ (inv * (v.T @ (gradient / d)))) / d


def _gn_step(z: Array, normal: Array, gradient: Array, scale: Array, kw: dict) -> Array:
    """The Gauss–Newton step −N⁺g from ``z``, kept only inside the bounds."""
    lo, hi = kw.get("bounds", (-np.inf, np.inf))
    new = z - _solve(normal, gradient, scale)
    return new if np.all(new >= lo) and np.all(new <= hi) else z


def _polish(sums_at, z: Array, ref: dict, scale: Array, kw: dict) -> Array:
    """The first of two Gauss–Newton steps −N⁺g that finish the fit, from the last
    accepted point (its gradient already computed, N of ``ref``): what is left of the
    decrease is below the cost's rounding, where trf's trial steps cannot tell better from
    worse. The second comes with N and g at the solution (``fit_pair_sums``)."""
    return _gn_step(z, ref["normal"], sums_at(z).gradient, scale, kw)


def fit_pair_sums(
    model,
    cols: NDArray[np.intp],
    full: Callable[[Array], Array],
    start: Array,
    x_scale: Array,
    ls_kwargs: dict,
    method: str,
    first_normal=None,
) -> scipy.optimize.OptimizeResult:
    """``least_squares`` over ``start[cols]`` on ``model.normal_equations`` (the rows are
    never formed). ``x_scale`` of the columns; ``ls_kwargs`` the other keyword arguments
    of ``least_squares``; ``first_normal`` N at ``start`` when already computed.

    The result's ``fun`` is empty (the rows are not formed; ``ssr`` their SSR), ``jac`` a
    (k + 1, k) factor of JᵀJ there, ``noise_products`` the noise map's transpose applied to
    J with the map's squared norm (for the covariance), |GᵀG|²_F, ``H ↦ |G H|²_F`` (None
    above ``EXACT_GRAM_PAIRS``) and a bound on GᵀG's largest eigenvalue (for the χ² test's
    tr Q², ``_chi2``, ``fit_covariance``; G the noise map), ``n_normal`` the number of N
    evaluations."""
    scale = np.asarray(x_scale, dtype=float)
    ref: dict = {"z": None, "normal": None, "count": 0}
    sums: dict = {}  # the sums at the last point: a trial point's gradient comes with its SSR

    def sums_at(z: Array, level: str = "gradient"):
        key = z.tobytes()
        if key not in sums or (level == "normal" and sums[key].normal is None):
            sums.clear()
            sums[key] = model.normal_equations(full(z), cols, level=level)
        return sums[key]

    def far(z: Array) -> bool:
        return ref["z"] is None or np.max(np.abs(z - ref["z"]) / scale, initial=0.0) > REFRESH

    def ssr_at(z: Array) -> float:
        # a point the solver accepts far from N's gets N there (``jac``): computed with its
        # SSR in one pass (a rejected one costs that pass, the rare case)
        return sums_at(z, "normal" if far(z) else "gradient").ssr

    def refresh(z: Array):
        eq = sums_at(z, "normal")
        ref.update(z=z.copy(), normal=eq.normal, count=ref["count"] + 1)
        return eq

    if first_normal is not None:
        ref.update(z=np.asarray(start[cols], dtype=float).copy(), normal=first_normal)

    def fun(z: Array) -> Array:
        f = np.zeros(cols.size + 1)
        f[-1] = np.sqrt(max(ssr_at(np.asarray(z, dtype=float)), 0.0))
        return f

    def jac(z: Array, *_args) -> Array:
        z = np.asarray(z, dtype=float)
        if far(z):
            eq = refresh(z)
        else:
            eq = sums_at(z)
            if not _consistent(ref["normal"], eq.gradient, eq.ssr, scale):
                eq = refresh(z)
        decrease = float(eq.gradient @ _solve(ref["normal"], eq.gradient, scale))
        left.update(decrease=decrease, limit=max(ftol * eq.ssr, 10.0 * eq.ssr_floor))
        return reduced_rows(ref["normal"], eq.gradient, eq.ssr, scale)[1]

    left: dict = {"decrease": np.inf, "limit": 0.0}
    ftol = float(ls_kwargs.get("ftol", 1e-8))

    def callback(_result) -> None:
        if left["decrease"] < left["limit"]:
            left["stopped"] = True
            raise StopIteration

    kw = dict(ls_kwargs)
    if method == "trf":
        kw["callback"] = callback
    sol = scipy.optimize.least_squares(
        fun, start[cols], jac=jac, method=method, x_scale=scale, **kw
    )
    if left.get("stopped"):
        sol.x = _polish(sums_at, np.asarray(sol.x, dtype=float), ref, scale, kw)
        sol.status, sol.success = 2, True
        sol.message = (
            "`ftol` termination condition is satisfied (the Gauss–Newton decrease left "
            "is below ftol of the cost)"
        )
    x = full(sol.x)
    eq = model.normal_equations(x, cols, level="noise")
    if left.get("stopped"):  # the second step, on the exact N there (N, noise: at x)
        sol.x = _gn_step(np.asarray(sol.x, dtype=float), eq.normal, eq.gradient, scale, kw)
        x = full(sol.x)

    sol.jac = reduced_rows(eq.normal, eq.gradient, eq.ssr, scale)[1]
    sol.fun = np.zeros(0)  # the m rows are not formed: calibrate's passes (_pairs_stats)
    sol.ssr = eq.ssr
    gram = _noise_gram(model, x) if eq.rows <= EXACT_GRAM_PAIRS else None
    sol.noise_products = (eq.noise_t_jac, eq.noise_frob2, eq.noise_s2, gram, eq.noise_lmax)
    sol.n_normal = ref["count"] + 1
    return sol
