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


def test_every_error_panel_has_the_same_log_scale_with_plain_number_labels():
    # a small improvement and a large one: one kind of plot, one scale
    for before, after in (([2.0, 3.0], [1.0, 1.5]), ([5.0, 7.0], [0.05, 0.02])):
        fig = validation_figure(before, after, [1.0, 2.0], [0.5, 0.4])
        assert [ax.get_yscale() for ax in fig.axes] == ["log", "log"]
        fig.canvas.draw()
        labels = [t.get_text() for t in fig.axes[0].get_yticklabels() if t.get_text()]
        assert labels and not any("10^" in t or "$" in t for t in labels)
    # a zero error cannot sit on a log axis: a gap, while the mean keeps it
    fig = validation_figure([2.0, 0.0], [1.0, 1.0])
    line = fig.axes[0].get_lines()[0]
    assert np.isnan(line.get_ydata()[1]) and line.get_label() == "before (mean 1 mm)"


def _overlaps(fig, ax) -> bool:
    fig.canvas.draw()
    legend = ax.get_legend().get_window_extent()
    return legend.overlaps(ax.get_window_extent())


def test_legends_sit_outside_the_data_area():
    fig = validation_figure([5.0, 7.0, 6.0], [0.05, 0.02, 0.03], [1.0, 2.0], [0.1, 0.2])
    for ax in fig.axes:
        assert not _overlaps(fig, ax)
    rng = np.random.default_rng(3)
    fig = residual_histogram_figure(rng.normal(0.0, 0.02, 200), 0.02, 0.021)
    assert not _overlaps(fig, fig.axes[0])


def test_figures_are_embedded_as_palette_png_or_svg_whichever_is_smaller():
    import base64
    import io

    from PIL import Image

    fig = validation_figure(np.linspace(1, 6, 50), np.linspace(0.1, 0.6, 50))
    uri = figure_to_data_uri(fig)
    mime, b64 = uri[5:].split(";base64,")
    data = base64.b64decode(b64)
    true_colour = io.BytesIO()
    fig.savefig(true_colour, format="png", dpi=100)
    svg = io.BytesIO()
    fig.savefig(svg, format="svg")
    assert len(data) < min(len(true_colour.getvalue()), len(svg.getvalue()))
    if mime == "image/png":
        assert Image.open(io.BytesIO(data)).mode == "P"  # a palette of at most 128 colours
    else:
        assert mime == "image/svg+xml"
    again = validation_figure(np.linspace(1, 6, 50), np.linspace(0.1, 0.6, 50))
    assert figure_to_data_uri(again) == uri  # same data, same bytes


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
    uri = figure_to_data_uri(fig)
    assert uri.startswith(("data:image/png;base64,iVBORw0KGgo", "data:image/svg"))


def test_setup_figure_of_a_tracker_draws_the_tracker_and_no_wire():
    chains = np.array([[[0, 0, 0], [1, 0, 0], [1, 0, 1]]], dtype=float)
    g = SetupGeometry(
        chains=chains,
        drawn=np.array([0]),
        tcp=chains[:, -1],
        anchors=np.zeros((0, 3)),
        wire_names=(),
        rig_origin=None,
        rig_name="",
        tracker=np.array([2000.0, 500.0, -300.0]),
    )
    fig = setup_figure(g)
    for ax in fig.axes:
        assert not [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
        (tracker,) = [c for c in ax.collections if c.get_label().startswith("tracker")]
    np.testing.assert_allclose(tracker.get_offsets(), [[2000.0, 500.0]], atol=0.0)  # [mm]


def test_sensitivity_figure_legend_covers_no_panel():
    from wirecal.planning import SensitivityMap
    from wirecal.report import sensitivity_figure

    rng = np.random.default_rng(4)
    n = 200
    section = np.where(np.arange(n) < 50, 0.0, rng.uniform(-1.0, 1.0, n))
    smap = SensitivityMap(
        q=np.zeros((n, 4)),
        tcp=np.zeros((n, 3)),
        section=section,
        l=rng.uniform(0.5, 2.0, n),
        beta=rng.uniform(-2.5, 2.5, n),
        z=rng.uniform(-0.5, 1.5, n),
        coefficient=rng.uniform(1e-3, 1.0, n),
        radius=0.05,
        n_samples=10,
    )
    fig = sensitivity_figure(smap)
    fig.canvas.draw()
    (legend,) = fig.legends
    box = legend.get_window_extent()
    assert [t.get_text() for t in legend.get_texts()] == ["β = 0 section"]
    assert not any(box.overlaps(ax.get_window_extent()) for ax in fig.axes)
    assert [ax.get_yscale() for ax in fig.axes] == ["log"] * 3  # one scale, shared
