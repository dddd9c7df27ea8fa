"""Report: matplotlib figures and a self-contained HTML report of calibration results.

Input are the result mappings of :func:`wirecal.io.result_to_dict` /
:func:`wirecal.io.load_result_json` (``wirecal-result/1``, mm and degrees) and of
``wirecal evaluate --json``. The HTML embeds its figures as base64 palette PNG (or SVG where
smaller) and references no external resource.

Matplotlib is imported lazily inside the figure functions (Agg canvas, no ``pyplot``), so
importing :mod:`wirecal.report` stays cheap.
"""

from __future__ import annotations

from wirecal.report._figures import (
    correlation_figure,
    figure_axes_text,
    figure_to_data_uri,
    residual_histogram_figure,
    setup_figure,
    validation_figure,
)
from wirecal.report._report import render_report, write_report
from wirecal.report._sensitivity_figure import sensitivity_figure
from wirecal.report._setup import (
    SetupGeometry,
    drawn_pose_indices,
    rig_anchors_in_base,
    setup_geometry,
)

__all__ = [
    "SetupGeometry",
    "correlation_figure",
    "drawn_pose_indices",
    "figure_axes_text",
    "figure_to_data_uri",
    "render_report",
    "residual_histogram_figure",
    "rig_anchors_in_base",
    "sensitivity_figure",
    "setup_figure",
    "setup_geometry",
    "validation_figure",
    "write_report",
]
