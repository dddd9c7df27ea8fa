"""The three panels of the paper's Fig. 7: the sensitivity coefficient against the map
coordinates l, β and z of eq. (8) (mm and degrees on the axes).

Matplotlib is imported lazily, object-oriented API on the Agg canvas (no ``pyplot``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from wirecal.planning import SensitivityMap

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

INK = "#30343f"
GRID = "#d9dce3"
POINTS = "#3d5a80"
BETA0 = "#ee6c4d"


def sensitivity_figure(smap: SensitivityMap, title: str | None = None) -> Figure:
    """Fig. 7 (a) S vs l, (b) S vs β, (c) S vs z; the β = 0 section highlighted.

    Parameters
    ----------
    smap : SensitivityMap — SI values; drawn in mm and degrees
    title : str, optional — figure title

    Returns
    -------
    matplotlib.figure.Figure — on an Agg canvas (``fig.savefig`` works without pyplot)
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12.0, 3.8), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 3, sharey=True)
    ok = np.isfinite(smap.coefficient)
    s = smap.coefficient * 1e3  # µm of wire error per mm of perturbation
    beta_deg = np.rad2deg(smap.beta)
    near0 = ok & (np.abs(np.rad2deg(smap.section)) < 1e-6)
    panels = (
        (smap.l * 1e3, "(a) radius l [mm]"),
        (beta_deg, "(b) angle β [deg]"),
        (smap.z * 1e3, "(c) height z [mm]"),
    )
    for ax, (x, label) in zip(axes, panels, strict=True):
        ax.scatter(x[ok & ~near0], s[ok & ~near0], s=2, c=POINTS, alpha=0.35, linewidths=0)
        ax.scatter(x[near0], s[near0], s=2, c=BETA0, alpha=0.6, linewidths=0, label="β = 0 section")
        ax.set_xlabel(label, color=INK)
        ax.grid(True, color=GRID, linewidth=0.6)
        ax.set_axisbelow(True)
        for side in ("top", "right"):
            ax.spines[side].set_visible(False)
        ax.tick_params(labelsize=8, colors=INK)
    axes[0].set_ylabel("sensitivity S [µm per mm]", color=INK)
    # S spans decades (it grows as 1/distance near the pulley at O): log scale
    axes[0].set_yscale("log")
    axes[1].set_xticks(np.arange(-160, 161, 40))
    # under the panels, outside every data area (the points fill the upper right too)
    fig.legend(
        *axes[0].get_legend_handles_labels(),
        loc="outside lower center",
        fontsize=8,
        markerscale=4,
        frameon=False,
    )
    fig.suptitle(
        title
        or f"Sensitivity of the wire measurement error ({smap.n} configurations × "
        f"{smap.n_samples} samples in a {smap.radius * 1e3:g} mm sphere)",
        fontsize=10,
        color=INK,
    )
    return fig
