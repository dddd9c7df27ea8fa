"""Evaluation: ISO 9283 / GB/T 12642 metrics, accuracy statistics, compensation of targets."""

from __future__ import annotations

__all__: list[str] = []
