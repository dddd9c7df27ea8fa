"""The report's matplotlib figures draw the data they are given (mm)."""

from __future__ import annotations

import numpy as np

from wirecal.report import (
    SetupGeometry,
    correlation_figure,
    figure_to_data_uri,
    residual_histogram_figure,
    setup_figure,
    validation_figure,
)


def test_validation_figure_draws_before_and_after_per_point_and_a_distance_panel():
    before = [5.0, 7.0, None, 6.0]
    after = [0.05, 0.02, 0.03, 0.04]
    fig = validation_figure(before, after, [1.0, -2.0, 3.0], [0.01, 0.02, -0.03])
    pos, dist = fig.axes
    lines = [ln for ln in pos.get_lines() if ln.get_label().startswith(("before", "after"))]
    np.testing.assert_allclose(lines[0].get_ydata(), [5.0, 7.0, np.nan, 6.0], atol=0.0)  # [mm]
    np.testing.assert_allclose(lines[1].get_ydata(), after, atol=0.0)  # [mm]
    np.testing.assert_allclose(lines[0].get_xdata(), [1, 2, 3, 4], atol=0.0)
    # the mean ignores the gap: (5 + 7 + 6) / 3 = 6
    assert lines[0].get_label() == "before (mean 6 mm)"
    # errors shrink more than 30 times: a log axis keeps "after" readable
    assert pos.get_yscale() == "log"
    dist_lines = [ln for ln in dist.get_lines() if ln.get_label().startswith("before")]
    np.testing.assert_allclose(dist_lines[0].get_ydata(), [1.0, 2.0, 3.0], atol=0.0)  # |error|


def test_validation_figure_keeps_a_linear_axis_for_a_small_improvement():
    fig = validation_figure([2.0, 3.0], [1.0, 1.5])
    (ax,) = fig.axes
    assert ax.get_yscale() == "linear"


def test_histogram_counts_every_residual_and_draws_the_stated_sigma():
    rng = np.random.default_rng(3)
    r = rng.normal(0.0, 0.02, 500)
    fig = residual_histogram_figure(r, stated_sigma_mm=0.02, sigma_hat_mm=0.021)
    (ax,) = fig.axes
    assert sum(p.get_height() for p in ax.patches) == 500
    labels = [ln.get_label() for ln in ax.get_lines()]
    assert labels == ["stated σ = 0.02 mm", "σ̂ = 0.021 mm"]
    # the scaled normal density peaks at n·width/(σ√(2π))
    width = ax.patches[0].get_width()
    peak = max(ax.get_lines()[0].get_ydata())
    np.testing.assert_allclose(peak, 500 * width / (0.02 * np.sqrt(2 * np.pi)), rtol=1e-3)


def test_correlation_heat_map_shows_the_matrix_with_blank_nan_cells():
    fig = correlation_figure(["a", "b"], [[1.0, -0.5], [-0.5, None]])
    ax = fig.axes[0]
    shown = ax.get_images()[0].get_array()
    np.testing.assert_allclose(shown[0], [1.0, -0.5], atol=0.0)
    assert np.ma.getmaskarray(shown)[1, 1]  # NaN is masked, drawn blank
    assert [t.get_text() for t in ax.get_xticklabels()] == ["a", "b"]
    assert sorted(t.get_text() for t in ax.texts) == ["-0.50", "-0.50", "1.00"]


def test_setup_figure_draws_a_polyline_per_pose_and_a_wire_per_anchor_and_pose():
    chains = np.array(
        [[[0, 0, 0], [1, 0, 0], [1, 0, 1]], [[0, 0, 0], [0, 1, 0], [0, 1, 1]]], dtype=float
    )
    g = SetupGeometry(
        chains=chains,
        drawn=np.array([0, 1]),
        tcp=chains[:, -1],
        anchors=np.array([[2.0, 0.0, 0.0], [0.0, 2.0, 0.0], [2.0, 2.0, 0.0]]),
        wire_names=("w1", "w2", "w3"),
        rig_origin=np.zeros(3),
        rig_name="r",
    )
    fig = setup_figure(g)
    ax3, ax2 = fig.axes
    for ax in (ax3, ax2):
        robots = [ln for ln in ax.get_lines() if ln.get_label().startswith("pose")]
        wires = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
        assert len(robots) == 2 and len(wires) == 3 * 2
    np.testing.assert_allclose(ax2.get_lines()[0].get_xydata(), chains[0, :, :2], atol=0.0)
    assert figure_to_data_uri(fig).startswith("data:image/png;base64,iVBORw0KGgo")
