"""Report: matplotlib figures and self-contained HTML/Markdown reports.

Matplotlib is imported lazily inside the functions, so importing wirecal stays fast.
"""

from __future__ import annotations

__all__: list[str] = []
