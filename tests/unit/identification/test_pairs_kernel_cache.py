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
