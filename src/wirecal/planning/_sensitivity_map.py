"""The paper's sensitivity map (S7, Fig. 5–7): the sensitivity coefficient over the
workspace in waist sections, in the map coordinates of eq. (8), and the three findings.

Set-up (Luo et al. 2017, "灵敏度分析"): the SE4300, measurement origin O = (2000, 0, 0) mm,
swivel axis along x, pulley radius r = 15 mm; waist sections every 40° over −160°…160°
(9 sections); 10 701 configurations spread evenly within each section; 10 Monte-Carlo
points in a 10 mm sphere around each. 10 701 = 9 × 1189 = 9 × 41 × 29: wirecal's reading is
the regular (q2, q3) grid of 41 × 29 axis values over the axis limits in every section
(the SE4300 file's limits: q2 in 3.25° steps, q3 in 5° steps), q4 = 0 (it turns the flange
about the vertical and does not move the TCP).

Map coordinates (eq. (8)): ``x = l cos β, y = l sin β``: l is the horizontal distance of the
target from the base origin, β the angle in the xy plane between the target's position
vector and the swivel axis, z the height.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.stats
from numpy.typing import NDArray

from wirecal._errors import DataError
from wirecal.geometry import check_array, check_instance, check_int, check_points, check_vector
from wirecal.kinematics import RobotModel, tcp_positions
from wirecal.measurement import WireRig, rig_1d
from wirecal.planning._sensitivity import rig_sensitivity

Array = NDArray[np.float64]

#: The paper's waist sections [rad]: every 40° over −160°…160°.
PAPER_SECTIONS = np.deg2rad(np.arange(-160.0, 161.0, 40.0))
#: (q2, q3) grid per section giving the paper's 10 701 = 9 × 41 × 29 configurations.
PAPER_GRID = (41, 29)


def paper_sensitivity_rig(radius: float = 0.015) -> WireRig:
    """The single wire of the paper's sensitivity analysis: O = (2000, 0, 0) mm, swivel
    axis along x, r = 15 mm, the wire travelling along +x (from the robot's side out to the
    pulley at O, then back to the target), as the paper's Fig. 1 wires travel outward.

    The direction is fixed by the paper's own explanation of Fig. 7: "as l and z grow the
    pulley wrap angle decreases". With the wire arriving along −x (from beyond O) the wrap
    of a target between robot and O grows with l instead (docs/sensitivity.md).
    """
    return rig_1d((2.0, 0.0, 0.0), axis=(1.0, 0.0, 0.0), radius=radius, name="paper-sensitivity")


def section_grid(
    robot: RobotModel,
    sections: Array = PAPER_SECTIONS,
    grid: tuple[int, int] = PAPER_GRID,
) -> Array:
    """Configurations of the map: in every waist section a regular grid over axes 2 and 3.

    Parameters
    ----------
    robot : RobotModel — with at least 3 axes; axes 2 and 3 need finite limits
    sections : array_like, shape (n_sections,) — values of axis 1 [rad]
    grid : (int, int) — number of values of axis 2 and axis 3 (end points included)

    Returns
    -------
    ndarray, shape (n_sections · grid[0] · grid[1], n_axes) [rad]; further axes at 0 (or at
    the centre of their range when 0 is outside it). Section-major order.
    """
    check_instance(robot, RobotModel, "robot")
    if robot.n_axes < 3:
        raise DataError(f"robot {robot.name!r}: the section map needs >= 3 axes")
    lim = robot.limits
    if not np.all(np.isfinite(lim[1:3])):
        raise DataError(f"robot {robot.name!r}: axes 2 and 3 need finite limits for the map")
    g = check_array(grid, "grid (values of axis 2 and axis 3)", (2,))
    n2, n3 = (check_int(v, "grid (values per axis)", lo=2) for v in g)
    grid = (n2, n3)
    s = check_array(sections, "sections (axis-1 values)", ("n_sections",), unit="rad")
    if s.size == 0:
        raise DataError("sections (axis-1 values): expected at least one section, got none")
    a2 = np.linspace(lim[1, 0], lim[1, 1], grid[0])
    a3 = np.linspace(lim[2, 0], lim[2, 1], grid[1])
    g1, g2, g3 = np.meshgrid(s, a2, a3, indexing="ij")
    q = np.zeros((g1.size, robot.n_axes))
    for k in range(3, robot.n_axes):
        lo, hi = lim[k]
        q[:, k] = 0.0 if lo <= 0.0 <= hi else 0.5 * (lo + hi)
    q[:, 0], q[:, 1], q[:, 2] = g1.ravel(), g2.ravel(), g3.ravel()
    return q


def map_coordinates(tcp_in_base: Array, reference: Array) -> tuple[Array, Array, Array]:
    """Eq. (8): l = horizontal distance [m], β = angle in the xy plane from ``reference``
    (a horizontal direction, e.g. the swivel axis) to the target's position vector [rad],
    z [m]. Shapes (n,)."""
    p = check_points(tcp_in_base, "tcp_in_base", min_points=0)
    ref = check_vector(reference, "reference (horizontal direction)", 2)
    if np.hypot(*ref) == 0.0:
        raise DataError("reference (horizontal direction): expected a non-zero vector, got [0, 0]")
    l_ = np.hypot(p[:, 0], p[:, 1])
    beta = np.arctan2(p[:, 1], p[:, 0]) - np.arctan2(ref[1], ref[0])
    return l_, np.angle(np.exp(1j * beta)), p[:, 2]


def reference_direction(rig: WireRig) -> Array:
    """Horizontal direction of β = 0 for ``rig``: the swivel axis of its first wire
    projected into the base xy plane, oriented from the base origin toward the wire's
    reference point (for the paper, +x). Shape (2,)."""
    check_instance(rig, WireRig, "rig")
    anchor = rig.to_base(np.asarray(rig.wires[0].anchor)[None])[0]
    axis = rig.rotation() @ np.asarray(rig.wires[0].axis)
    d = axis[:2]
    if np.hypot(*d) < 1e-9:  # vertical swivel axis: toward the anchor instead
        d = anchor[:2]
    if np.hypot(*d) < 1e-9:
        return np.array([1.0, 0.0])
    d = d / np.hypot(*d)
    return -d if d @ anchor[:2] < 0 else d


@dataclass(frozen=True)
class SensitivityMap:
    """The coefficient over the map's configurations (SI units).

    Attributes
    ----------
    q : ndarray, shape (n, n_axes) — configurations [rad]
    tcp : ndarray, shape (n, 3) — TCP in the base frame [m]
    section : ndarray, shape (n,) — waist section (axis-1 value) of each configuration [rad]
    l, beta, z : ndarray, shape (n,) — map coordinates of eq. (8) [m, rad, m]
    coefficient : ndarray, shape (n,) — S, the largest over the rig's wires; NaN where the
        target or a sample lies inside a pulley
    radius : float — perturbation sphere radius [m]
    n_samples : int — Monte-Carlo samples per configuration
    """

    q: Array
    tcp: Array
    section: Array
    l: Array
    beta: Array
    z: Array
    coefficient: Array
    radius: float
    n_samples: int

    @property
    def n(self) -> int:
        return int(self.q.shape[0])


def sensitivity_map(
    robot: RobotModel,
    rig: WireRig,
    q: Array | None = None,
    *,
    radius: float = 0.010,
    n_samples: int = 10,
    rng: np.random.Generator | None = None,
) -> SensitivityMap:
    """The sensitivity map of ``rig`` over configurations ``q`` (default: the paper's
    10 701-configuration :func:`section_grid`). Vectorised: one FK call, one wire call."""
    check_instance(robot, RobotModel, "robot")
    check_instance(rig, WireRig, "rig")
    qa = section_grid(robot) if q is None else robot.check_axes(q, "q")
    tcp = tcp_positions(robot, qa)
    s = rig_sensitivity(rig, tcp, radius=radius, n_samples=n_samples, rng=rng)
    with np.errstate(invalid="ignore"):
        coefficient = np.max(s, axis=1)
    l_, beta, z = map_coordinates(tcp, reference_direction(rig))
    return SensitivityMap(qa, tcp, qa[:, 0].copy(), l_, beta, z, coefficient, radius, n_samples)


@dataclass(frozen=True)
class SensitivityFindings:
    """The statistics behind the paper's three findings (docs/sensitivity.md).

    Attributes
    ----------
    sections : ndarray, shape (n_sections,) — waist sections [rad]
    minimum, low_decile, median : ndarray, shape (n_sections,) — of S per section
    beta0_section : float — the section closest to β = 0 [rad]
    beta0_lowest : bool — that section holds the map's minimum and the lowest 10 % quantile
    rho_l, rho_z : float — Spearman rank correlation of S with l and with z inside the β = 0
        section
    rho_l_all, rho_z_all : float — the same over the whole map
    n_invalid : int — configurations without a coefficient (inside a pulley)
    """

    sections: Array
    minimum: Array
    low_decile: Array
    median: Array
    beta0_section: float
    beta0_lowest: bool
    rho_l: float
    rho_z: float
    rho_l_all: float
    rho_z_all: float
    n_invalid: int


def _spearman(a: Array, b: Array) -> float:
    return float(scipy.stats.spearmanr(a, b).statistic)


def sensitivity_findings(smap: SensitivityMap) -> SensitivityFindings:
    """Per-section statistics and rank correlations of a map (see :class:`SensitivityFindings`)."""
    check_instance(smap, SensitivityMap, "smap")
    ok = np.isfinite(smap.coefficient)
    if ok.sum() < 10:
        raise DataError(f"sensitivity map: only {ok.sum()} valid configurations")
    sections = np.unique(np.round(smap.section, 9))
    which = np.round(smap.section, 9)
    stats = np.array(
        [
            np.quantile(smap.coefficient[ok & (which == s)], [0.0, 0.1, 0.5])
            if np.any(ok & (which == s))
            else [np.nan] * 3
            for s in sections
        ]
    )
    # β of a section is the waist angle less the reference direction's azimuth; the section
    # whose targets have |β| smallest on average is "β = 0"
    mean_abs_beta = np.array([np.median(np.abs(smap.beta[which == s])) for s in sections])
    k0 = int(np.argmin(mean_abs_beta))
    beta0 = ok & (which == sections[k0])
    lowest = bool(np.nanargmin(stats[:, 0]) == k0 and np.nanargmin(stats[:, 1]) == k0)
    c = smap.coefficient
    return SensitivityFindings(
        sections=sections,
        minimum=stats[:, 0],
        low_decile=stats[:, 1],
        median=stats[:, 2],
        beta0_section=float(sections[k0]),
        beta0_lowest=lowest,
        rho_l=_spearman(smap.l[beta0], c[beta0]),
        rho_z=_spearman(smap.z[beta0], c[beta0]),
        rho_l_all=_spearman(smap.l[ok], c[ok]),
        rho_z_all=_spearman(smap.z[ok], c[ok]),
        n_invalid=int((~ok).sum()),
    )
