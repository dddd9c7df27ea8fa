"""Matplotlib figures of a calibration report, embedded in HTML as base64 PNG.

Matplotlib is imported inside the functions, and only through the object-oriented API with
the Agg canvas (never ``pyplot``), so importing :mod:`wirecal.report` stays cheap and the
user's interactive backend is left alone. Every value drawn is in mm (or degrees), as in the
result JSON.
"""

from __future__ import annotations

import base64
import io
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wirecal.report._setup import SetupGeometry

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

Array = NDArray[np.float64]

BEFORE = "#d1495b"
AFTER = "#00798c"
INK = "#30343f"
GRID = "#d9dce3"
ROBOT_COLOURS = ("#3d5a80", "#ee6c4d", "#6a994e", "#8e7dbe", "#c9a227", "#5e6472")


def _figure(width_in: float, height_in: float) -> Figure:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width_in, height_in), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _style(ax) -> None:
    ax.grid(True, color=GRID, linewidth=0.6)
    ax.set_axisbelow(True)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    ax.tick_params(which="both", labelsize=8, colors=INK)


def _floats(values: ArrayLike | Iterable[float | None] | None) -> Array:
    """A flat float array with ``None`` (JSON null for NaN) as NaN; empty for ``None``."""
    if values is None:
        return np.zeros(0)
    cells = np.asarray(values, dtype=object).ravel().tolist()
    return np.array([np.nan if v is None else v for v in cells], dtype=np.float64)


def _png_bytes(fig: Figure, dpi: int) -> bytes:
    """PNG of ``fig`` on an adaptive palette (no dithering): the figures are flat colours and
    anti-aliased lines, which 128 colours keep, at a third of the size of true colour."""
    from PIL import Image

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    buf.seek(0)
    with Image.open(buf) as im:
        rgb = im.convert("RGB")
    pal = rgb.quantize(colors=128, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    out = io.BytesIO()
    pal.save(out, format="png", optimize=True)
    return out.getvalue()


def _svg_bytes(fig: Figure) -> bytes:
    """SVG of ``fig`` without date and with ids from a fixed salt (same input, same bytes)."""
    import matplotlib

    buf = io.BytesIO()
    with matplotlib.rc_context({"svg.hashsalt": "wirecal", "svg.fonttype": "path"}):
        fig.savefig(buf, format="svg", metadata={"Date": None, "Creator": None})
    return buf.getvalue()


def figure_to_data_uri(fig: Figure, dpi: int = 100) -> str:
    """``data:`` URI of ``fig``: a palette PNG, or an SVG where that is smaller (line plots
    with few points). No metadata with dates, so identical input gives identical bytes."""
    candidates = [("image/png", _png_bytes(fig, dpi)), ("image/svg+xml", _svg_bytes(fig))]
    mime, data = min(candidates, key=lambda c: len(c[1]))
    return f"data:{mime};base64," + base64.b64encode(data).decode("ascii")


def figure_axes_text(fig: Figure) -> str:
    """The axis labels of ``fig`` as text ("y label against x label; …"), for the image's
    alt text: what each plotted axis is stays readable (and checkable) in the HTML."""
    parts = []
    for ax in fig.axes:
        y, x = ax.get_ylabel(), ax.get_xlabel()
        if y and x:
            parts.append(f"{y} against {x}")
    return "; ".join(parts)


def _legend_below(ax, n_items: int) -> None:
    """The legend under the axes, outside the data area, so it never covers a point."""
    ax.legend(
        fontsize=8,
        frameon=False,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.2),
        ncol=max(1, min(n_items, 3)),
        borderaxespad=0.0,
    )


def _error_panel(ax, before: Array, after: Array, what: str, xlabel: str) -> None:
    idx = np.arange(1, max(before.size, after.size) + 1)
    n_items = 0
    for values, colour, label, marker in (
        (before, BEFORE, "before", "o"),
        (after, AFTER, "after", "s"),
    ):
        if values.size == 0:
            continue
        mean = float(np.nanmean(values)) if np.any(np.isfinite(values)) else np.nan
        # zero cannot be drawn on the log axis: a gap there (the mean keeps it)
        shown = np.where(values > 0, values, np.nan)
        ax.plot(
            idx[: values.size],
            shown,
            color=colour,
            marker=marker,
            markersize=3.5,
            linewidth=1.0,
            label=f"{label} (mean {mean:.3g} mm)",
        )
        n_items += 1
        if np.isfinite(mean) and mean > 0:
            ax.axhline(mean, color=colour, linewidth=0.8, linestyle="--", alpha=0.7)
    finite = np.concatenate([before, after])
    finite = finite[np.isfinite(finite)]
    # one scale for every error-per-point panel: calibration shrinks errors 10–100 times,
    # and a log axis keeps "after" readable next to "before"
    from matplotlib.ticker import FuncFormatter, MaxNLocator, NullFormatter

    positive = finite[finite > 0]
    if positive.size:
        ax.set_yscale("log")
        # plain numbers (0.1, 2, 6) on the log axis, not powers of ten; the 2 and 5 ticks
        # between the decades are labelled only when the data span less than two decades
        ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        few = np.log10(positive.max() / positive.min()) < 1.7
        two_five = FuncFormatter(lambda v, _: f"{v:g}" if f"{v:.0e}"[0] in "25" else "")
        ax.yaxis.set_minor_formatter(two_five if few else NullFormatter())

    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel(xlabel, fontsize=9, color=INK)
    ax.set_ylabel(f"{what} [mm]", fontsize=9, color=INK)
    ax.set_title(what, fontsize=10, color=INK)
    if n_items:
        _legend_below(ax, n_items)
    _style(ax)


def validation_figure(
    before_mm: ArrayLike,
    after_mm: ArrayLike,
    distance_before_mm: ArrayLike | None = None,
    distance_after_mm: ArrayLike | None = None,
    *,
    position_label: str = "position error",
    xlabel: str = "validation point",
) -> Figure:
    """Error per point before and after calibration (the paper's Fig. 8).

    Parameters
    ----------
    before_mm, after_mm : array_like, shape (n_points,)
        Position error per point [mm]; ``None`` entries are gaps.
    distance_before_mm, distance_after_mm : array_like, shape (n_pairs,), optional
        Distance error per point pair [mm]; a second panel when given.
    """
    pb, pa = _floats(before_mm), _floats(after_mm)
    db, da = _floats(distance_before_mm), _floats(distance_after_mm)
    panels = [(pb, pa, position_label, xlabel)] if pb.size or pa.size else []
    if db.size or da.size:
        panels.append((np.abs(db), np.abs(da), "distance error", "point pair"))
    fig = _figure(5.2 * max(len(panels), 1), 3.6)
    axes = fig.subplots(1, max(len(panels), 1), squeeze=False)[0]
    for ax, (b, a, what, xl) in zip(axes, panels, strict=False):
        _error_panel(ax, b, a, what, xl)
    return fig


def residual_histogram_figure(
    residuals_mm: ArrayLike,
    stated_sigma_mm: float | None = None,
    sigma_hat_mm: float | None = None,
) -> Figure:
    """Histogram of the residuals after calibration, with the normal densities of the stated
    noise and of σ̂ scaled to the counts.

    Parameters
    ----------
    residuals_mm : array_like, shape (m,)
        Residuals after calibration [mm].
    stated_sigma_mm, sigma_hat_mm : float, optional
        Stated measurement noise and the a-posteriori σ̂ [mm].
    """
    r = _floats(residuals_mm)
    r = r[np.isfinite(r)]
    fig = _figure(5.2, 3.6)
    ax = fig.subplots()
    if r.size:
        bins = int(np.clip(np.sqrt(r.size) * 1.5, 8, 60))
        _, edges, _ = ax.hist(r, bins=bins, color=AFTER, alpha=0.75, edgecolor="white")
        width = edges[1] - edges[0]
        span = max(np.abs(edges).max(), 3 * (stated_sigma_mm or 0.0))
        x = np.linspace(-span, span, 300)
        for sigma, colour, label in (
            (stated_sigma_mm, BEFORE, "stated σ"),
            (sigma_hat_mm, INK, "σ̂"),
        ):
            if sigma and np.isfinite(sigma) and sigma > 0:
                pdf = np.exp(-0.5 * (x / sigma) ** 2) / (sigma * np.sqrt(2 * np.pi))
                ax.plot(
                    x,
                    pdf * r.size * width,
                    color=colour,
                    linewidth=1.2,
                    label=f"{label} = {sigma:.3g} mm",
                )
        handles = ax.get_legend_handles_labels()[0]
        if handles:
            _legend_below(ax, len(handles))
    ax.set_xlabel("residual after calibration [mm]", fontsize=9, color=INK)
    ax.set_ylabel("count", fontsize=9, color=INK)
    ax.set_title(f"residuals (m = {r.size})", fontsize=10, color=INK)
    _style(ax)
    return fig


def correlation_figure(names: Sequence[str], matrix: Sequence[Sequence[float | None]]) -> Figure:
    """Heat map of the correlation matrix of the identified parameters.

    Parameters
    ----------
    names : sequence of str, length k
    matrix : array_like, shape (k, k)
        Correlation coefficients in [−1, 1]; ``None`` entries are drawn blank.
    """
    corr = np.array([_floats(row) for row in matrix], dtype=np.float64).reshape(len(names), -1)
    k = len(names)
    size = float(np.clip(2.0 + 0.22 * k, 3.5, 7.5))
    fig = _figure(size + 1.0, size)
    ax = fig.subplots()
    im = ax.imshow(corr, cmap="RdBu_r", vmin=-1.0, vmax=1.0, interpolation="nearest")
    font = float(np.clip(10 - 0.15 * k, 5, 8))
    ax.set_xticks(np.arange(k), labels=list(names), rotation=90, fontsize=font)
    ax.set_yticks(np.arange(k), labels=list(names), fontsize=font)
    if k <= 14:
        for i in range(k):
            for j in range(k):
                if np.isfinite(corr[i, j]):
                    ax.text(
                        j,
                        i,
                        f"{corr[i, j]:.2f}",
                        ha="center",
                        va="center",
                        fontsize=font - 1,
                        color="white" if abs(corr[i, j]) > 0.6 else INK,
                    )
    cbar = fig.colorbar(im, ax=ax, shrink=0.8)
    cbar.ax.tick_params(labelsize=8)
    ax.set_title("parameter correlation", fontsize=10, color=INK)
    return fig


def setup_figure(geometry: SetupGeometry) -> Figure:
    """The measurement set-up: robot polylines at the drawn poses, all calibration TCP points,
    and the rig's anchors with the wires to the drawn TCPs, or the tracker (no wires);
    3D view and plan view (x–y).

    Parameters
    ----------
    geometry : SetupGeometry
        Coordinates in the robot's world frame [mm].
    """
    fig = _figure(11.0, 5.2)
    # a spacer column: constrained layout does not see the 3D axis labels
    grid = fig.add_gridspec(1, 3, width_ratios=(1.25, 0.1, 1.0))
    ax3 = fig.add_subplot(grid[0, 0], projection="3d")
    ax2 = fig.add_subplot(grid[0, 2])
    g = geometry
    tcp_drawn = g.tcp[g.drawn]
    for ax, dims in ((ax3, (0, 1, 2)), (ax2, (0, 1))):

        def pts(a: Array, dims: tuple[int, ...] = dims) -> list[Array]:
            return [a[..., d] for d in dims]

        def scatter(a: Array, ax: Any = ax, **style: Any) -> None:
            ax.scatter(*pts(a), **style)  # x, y (2D) or x, y, z (3D)

        scatter(g.tcp, s=6, color="#9aa0a6", label="calibration TCPs")
        for n, chain in enumerate(g.chains):
            colour = ROBOT_COLOURS[n % len(ROBOT_COLOURS)]
            ax.plot(
                *pts(chain),
                color=colour,
                linewidth=2.0,
                marker="o",
                markersize=3,
                label=f"pose {g.drawn[n] + 1}",
            )
        if g.anchors.size:
            scatter(g.anchors, s=40, marker="^", color=BEFORE, label="wire anchors")
            for a in g.anchors:
                for t in tcp_drawn:
                    seg = np.stack([a, t])
                    ax.plot(*pts(seg), color=BEFORE, linewidth=0.7, linestyle="--", alpha=0.6)
        if g.tracker is not None:
            scatter(
                g.tracker[None, :],
                s=60,
                marker="D",
                color=BEFORE,
                label="tracker (measurement frame)",
            )
        if g.rig_origin is not None:
            scatter(
                g.rig_origin[None, :],
                s=30,
                marker="x",
                color=INK,
                label=f"rig {g.rig_name}".strip(),
            )
    extra = [g.tracker[None, :]] if g.tracker is not None else []
    everything = np.concatenate([g.chains.reshape(-1, 3), g.tcp, g.anchors.reshape(-1, 3), *extra])
    lo, hi = everything.min(axis=0), everything.max(axis=0)
    half = 0.5 * float(np.max(hi - lo)) or 1.0
    mid = 0.5 * (lo + hi)
    ax3.set_xlim(mid[0] - half, mid[0] + half)
    ax3.set_ylim(mid[1] - half, mid[1] + half)
    ax3.set_zlim(mid[2] - half, mid[2] + half)
    ax3.set_box_aspect((1, 1, 1))
    ax3.view_init(elev=22, azim=-58)
    for label, setter in (
        ("x [mm]", ax3.set_xlabel),
        ("y [mm]", ax3.set_ylabel),
        ("z [mm]", ax3.set_zlabel),
    ):
        setter(label, fontsize=8, labelpad=6)
    ax3.tick_params(labelsize=7, pad=1)
    ax3.set_title("3D view", fontsize=10, color=INK)
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.set_xlabel("x [mm]", fontsize=9, color=INK)
    ax2.set_ylabel("y [mm]", fontsize=9, color=INK)
    ax2.set_title("plan view (x–y)", fontsize=10, color=INK)
    _style(ax2)
    ax2.legend(fontsize=7, frameon=False, loc="center left", bbox_to_anchor=(1.02, 0.5))
    return fig
