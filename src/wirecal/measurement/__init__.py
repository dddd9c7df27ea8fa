"""Measurement: draw wire over a swivelling pulley, wire rigs (1D, 3-wire, multiplexed,
N-wire), laser tracker, locate (readings to points), and noise models for simulation."""

from __future__ import annotations

__all__: list[str] = []
