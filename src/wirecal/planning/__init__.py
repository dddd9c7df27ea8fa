"""Planning: candidate poses, observability indices, pose selection, sensitivity maps."""

from __future__ import annotations

__all__: list[str] = []
