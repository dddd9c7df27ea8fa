"""Names the API takes from layers that are being reorganised (one place to change)."""

from __future__ import annotations

from wirecal.measurement import Dataset

__all__ = ["Dataset"]
