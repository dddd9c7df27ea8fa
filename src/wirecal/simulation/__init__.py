"""Simulation: virtual robot + rig + noise -> datasets; Monte-Carlo studies; the paper's
scenario (SE4300, Tables 1 and 2)."""

from __future__ import annotations

__all__: list[str] = []
