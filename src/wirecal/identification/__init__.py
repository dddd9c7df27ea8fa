"""Identification: residual models (position, distance, point-distance, wire),
identifiability analysis, the least-squares solve, covariance and the calibration result."""

from __future__ import annotations

__all__: list[str] = []
