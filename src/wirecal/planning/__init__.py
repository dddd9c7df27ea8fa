"""Planning: candidate poses, observability indices, pose selection, sensitivity maps."""

from __future__ import annotations

from wirecal.planning._sensitivity import sensitivity_coefficient, wrap_error

__all__ = ["sensitivity_coefficient", "wrap_error"]
