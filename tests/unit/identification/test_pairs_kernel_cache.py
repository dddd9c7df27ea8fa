"""The compiled pair kernel without a writable numba cache (a read-only install): numba
raises RuntimeError ("no locator available") when ``cache=True`` cannot find a place for
its cache; the kernel is then compiled in the process instead of the fit failing."""

from __future__ import annotations

import pytest

from wirecal.identification import _pairs_kernel

numba = pytest.importorskip("numba")


def test_no_cache_location_compiles_without_cache(monkeypatch):
    calls = []

    def fake_njit(**options):
        calls.append(options.get("cache"))
        if options.get("cache"):
            raise RuntimeError("cannot cache function 'tile_numba': no locator available")
        return lambda fn: ("compiled", fn.__name__)

    monkeypatch.setattr(numba, "njit", fake_njit)
    monkeypatch.setattr(_pairs_kernel, "_COMPILED", [])
    monkeypatch.delenv("WIRECAL_NUMBA", raising=False)
    k, on = _pairs_kernel.kernel()
    assert on and k == ("compiled", "tile_numba")
    assert calls == [True, False]


def test_tile_sums_hold_blas_to_one_thread(monkeypatch):
    """The tile products are small: a threaded BLAS spent 3.4× the CPU on them."""
    threadpoolctl = pytest.importorskip("threadpoolctl")
    import numpy as np

    from wirecal.identification import _pairs_tiles

    seen = []

    class Limit:
        def __init__(self, limits=None, user_api=None):
            seen.append((limits, user_api))

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

    monkeypatch.setattr(threadpoolctl, "threadpool_limits", Limit)
    monkeypatch.setattr(_pairs_tiles, "_tile_sums", lambda *a: "sums")
    pts = np.zeros((3, 4))
    assert _pairs_tiles.tile_sums(None, pts, pts, None, None, None, 0, 2) == "sums"
    assert seen == [(1, "blas")]
