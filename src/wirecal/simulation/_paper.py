"""The paper's simulated calibration (S8, Tables 1 and 2) as a reproducible scenario.

Set-up (Luo et al. 2017, "仿真标定"): the SE4300 with the Table 2 "simulated error model" as
the true robot; the 1D system with O = (2000, 0, 0) mm, r = 15 mm, swivel axis along x; the
multiplexed and the 3-wire systems; 50 calibration points chosen inside the low-sensitivity
region of the workspace; robot repeatability a 1 mm sphere; 5 readings averaged.

What the paper leaves open, and wirecal's choice (all in :class:`PaperScenario`, all
overridable):

* placement of the 3-wire and multiplexed rigs: on the floor in front of the robot, rig
  origin (1600, 0, −1300) mm, anchors on a circle of radius a = 1000 mm (3-wire) and
  600 mm (multiplexed), r = 15 mm — the built-in rig files;
* sensor noise: Gaussian σ = 0.05 mm per reading (the paper states none);
* the low-sensitivity region: the waist section around β = 0 (|q1| ≤ 20°), candidates with a
  sensitivity coefficient of the 1D wire below the section's median (the paper: "l and z not
  too small", β small), and 50 drawn at random from those for coverage;
* validation: 50 further poses drawn the same way (never used for fitting).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from wirecal._errors import DataError
from wirecal.kinematics import RobotModel, tcp_positions
from wirecal.measurement import (
    WireNoise,
    WireRig,
    rig_1d,
    rig_3wire,
    rig_measurable,
    rig_multiplexed,
)
from wirecal.planning import Candidates, low_sensitivity_pool
from wirecal.simulation._checks import count_arg, noise_arg, number_arg, rig_arg, robot_arg
from wirecal.simulation._poses import random_poses
from wirecal.simulation._truth import paper_true_se4300

Array = NDArray[np.float64]

#: Systems of the paper and the identification model(s) each runs through.
PAPER_SYSTEMS = (
    ("S2 1D", "paper-1d", "point-distance"),
    ("S3 multiplexed", "paper-multiplexed", "distance"),
    ("S3 multiplexed", "paper-multiplexed", "wire"),
    ("S1 3-wire", "paper-3wire", "distance"),
    ("S1 3-wire", "paper-3wire", "wire"),
)

#: The paper's own treatment of the 1D system: eq. (7) models the reading as the straight
#: distance |P − P_o|, so the pulley wrap (up to r·(φ − sin φ), tens of mm) goes unmodelled.
#: Same data as "S2 1D"; the model's rig has r = 0.
PAPER_1D_STRAIGHT = ("S2 1D, wrap ignored", "paper-1d", "point-distance-straight")

#: What ``wirecal demo`` runs: the paper's systems with the straight-line 1D variant.
DEMO_SYSTEMS = (PAPER_SYSTEMS[0], PAPER_1D_STRAIGHT, *PAPER_SYSTEMS[1:])


@dataclass(frozen=True)
class PaperScenario:
    """Everything that defines the virtual experiment (SI units)."""

    nominal: RobotModel
    truth: RobotModel
    rigs: dict[str, WireRig]
    q_cal: Array
    q_val: Array
    noise: WireNoise = field(default_factory=lambda: WireNoise(sigma=0.05e-3))
    repeatability: float = 1e-3
    repeats: int = 5
    seed: int = 0
    #: generalised least squares with the scenario's noise model (False: the paper's
    #: unweighted sums of squares)
    weighted: bool = True

    @property
    def n_cal(self) -> int:
        return int(self.q_cal.shape[0])


def _rigs_arg(rigs) -> dict[str, WireRig]:
    if not isinstance(rigs, dict):
        raise DataError(f"rigs: expected a mapping of rig names to WireRig, got {rigs!r}")
    for name in ("paper-1d", "paper-multiplexed", "paper-3wire"):
        if name not in rigs:
            raise DataError(f"rigs: expected the scenario's rigs, {name!r} is missing")
        rig_arg(rigs[name], f"rigs[{name!r}]")
    return dict(rigs)


def paper_rigs(
    radius: float = 0.015, a_3wire: float = 1.0, a_multiplexed: float = 0.6
) -> dict[str, WireRig]:
    """The three rigs, as the built-in ``paper-1d``, ``paper-multiplexed`` and
    ``paper-3wire`` files describe them: 1D at O = (2000, 0, 0) mm; the multiplexed
    (a = 600 mm) and 3-wire (a = 1000 mm) rigs on the floor at (1600, 0, −1300) mm."""
    number_arg(radius, "radius", "m")
    for value, name in ((a_3wire, "a_3wire"), (a_multiplexed, "a_multiplexed")):
        if number_arg(value, name, "m") <= radius:
            raise DataError(
                f"{name}: expected a circle radius > the pulley radius [m], got {value}"
            )
    floor = (1.6, 0.0, -1.3, 0.0, 0.0, 0.0)
    stroke = (0.0, 5.0)
    return {
        "paper-1d": rig_1d((2.0, 0.0, 0.0), radius=radius, reading_range=stroke),
        "paper-multiplexed": rig_multiplexed(
            a_multiplexed, radius, rig2base=floor, reading_range=stroke
        ),
        "paper-3wire": rig_3wire(a_3wire, radius, rig2base=floor, reading_range=stroke),
    }


def _measurable(rigs: dict[str, WireRig], tcp: Array) -> NDArray[np.bool_]:
    """Poses every rig can measure (:func:`wirecal.measurement.rig_measurable`), kept 0.3 m
    clear of each rig's origin (the 1D pulley sits there)."""
    ok = np.ones(tcp.shape[0], dtype=bool)
    for rig in rigs.values():
        ok &= rig_measurable(rig, tcp, margin=0.1, min_height=0.2)
        ok &= np.linalg.norm(rig.to_rig(tcp), axis=1) > 0.3
    return ok


def low_sensitivity_poses(
    robot: RobotModel,
    rigs: dict[str, WireRig],
    n: int,
    rng: np.random.Generator,
    *,
    waist_half_width: float = np.deg2rad(20.0),
    n_candidates: int = 4000,
) -> Array:
    """The paper's rule (:func:`wirecal.planning.low_sensitivity_pool` on the 1D rig):
    poses in the waist section around β = 0 whose sensitivity coefficient is below the
    section's median, ``n`` of them drawn at random from candidates that every rig of the
    scenario can measure."""
    robot_arg(robot)
    _rigs_arg(rigs)
    count_arg(n, "n", 1)
    count_arg(n_candidates, "n_candidates", 1)
    number_arg(waist_half_width, "waist_half_width", "rad")
    if not isinstance(rng, np.random.Generator):
        raise DataError(f"rng: expected a numpy.random.Generator, got {type(rng).__name__}")
    ranges = np.array(robot.limits, dtype=float)
    ranges[0] = (-waist_half_width, waist_half_width)
    lim = robot.limits
    for k in range(1, robot.n_axes):  # stay inside 90 % of the other axes' ranges
        c, h = lim[k].mean(), 0.45 * (lim[k, 1] - lim[k, 0])
        ranges[k] = (c - h, c + h)
    ranges[-1] = (-np.pi / 2, np.pi / 2)  # flange rotation: irrelevant to position
    q = random_poses(robot, n_candidates, rng, ranges=ranges)
    tcp = tcp_positions(robot, q)
    keep = _measurable(rigs, tcp)
    candidates = Candidates(q[keep], tcp[keep], n_candidates)
    pool = np.flatnonzero(
        low_sensitivity_pool(candidates, rigs["paper-1d"], half_width=waist_half_width, rng=rng)
    )
    if pool.size < n:
        raise DataError(f"only {pool.size} low-sensitivity candidates for {n} poses")
    return candidates.q[rng.choice(pool, size=n, replace=False)]


def paper_scenario(
    nominal: RobotModel,
    *,
    seed: int = 0,
    n_cal: int = 50,
    n_val: int = 50,
    noise: WireNoise | None = None,
    repeatability: float = 1e-3,
    repeats: int = 5,
    radius: float = 0.015,
    rigs: dict[str, WireRig] | None = None,
) -> PaperScenario:
    """Build the scenario from the nominal SE4300 (deterministic in ``seed``).

    ``rigs`` (by the names of :data:`PAPER_SYSTEMS`) default to :func:`paper_rigs`.
    """
    robot_arg(nominal, "nominal")
    count_arg(seed, "seed")
    count_arg(n_cal, "n_cal", 1)
    count_arg(n_val, "n_val", 1)
    noise_arg(noise)
    number_arg(repeatability, "repeatability", "m")
    count_arg(repeats, "repeats", 1)
    rng = np.random.default_rng(seed)
    rigs = paper_rigs(radius) if rigs is None else _rigs_arg(rigs)
    q_cal = low_sensitivity_poses(nominal, rigs, n_cal, rng)
    q_val = low_sensitivity_poses(nominal, rigs, n_val, rng)
    scn = PaperScenario(
        nominal=nominal,
        truth=paper_true_se4300(nominal),
        rigs=rigs,
        q_cal=q_cal,
        q_val=q_val,
        repeatability=repeatability,
        repeats=repeats,
        seed=seed,
    )
    return scn if noise is None else replace(scn, noise=noise)
