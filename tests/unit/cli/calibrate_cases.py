"""Simulated measurement files for the ``wirecal calibrate`` tests: the SE4300 with the paper's
Table 2 errors measured by a laser tracker and by the paper's wire rigs, written with
:func:`wirecal.io.write_measurements`. SI inside, mm/deg in the files."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wirecal.io import load_rig, load_robot, write_measurements
from wirecal.kinematics import tcp_positions
from wirecal.measurement import Dataset, WireNoise
from wirecal.simulation import (
    paper_scenario,
    paper_true_se4300,
    simulate_tracker_data,
    simulate_wire_data,
)

MM = 1e-3  # [m]
#: Tracker placement with no rz and no z: those two are not identifiable (they trade with
#: j1.theta and j1.d), so with them at 0 the identified base frame is the true one.
TRACKER2BASE = (0.8, -0.5, 0.0, 0.02, -0.03, 0.0)
TRACKER_SIGMA = 0.02 * MM  # [m]
WIRE_SIGMA = 0.02 * MM  # [m]


def nominal():
    return load_robot("se4300")


def truth():
    return paper_true_se4300(nominal())


_SCENARIO = None


def scenario():
    """The paper's pose rule (poses every rig of the paper reaches), 40 + 30 poses."""
    global _SCENARIO
    if _SCENARIO is None:
        _SCENARIO = paper_scenario(nominal(), seed=3, n_cal=40, n_val=30)
    return _SCENARIO


def tracker_dataset(n_cal: int | None = None, seed: int = 1) -> Dataset:
    scn = scenario()
    q_cal = scn.q_cal if n_cal is None else scn.q_cal[:n_cal]
    sim = simulate_tracker_data(
        truth(),
        q_cal,
        scn.q_val,
        tracker2base=TRACKER2BASE,
        sigma=TRACKER_SIGMA,
        rng=np.random.default_rng(seed),
    )
    return Dataset(
        q=sim.q,
        points=sim.points,
        point_ids=sim.point_ids,
        split=sim.split,
        axis_names=nominal().axis_names,
    )


def wire_dataset(rig_name: str, seed: int = 2) -> Dataset:
    scn = scenario()
    rig = load_rig(rig_name)  # the built-in file the CLI reads
    sim = simulate_wire_data(
        truth(),
        rig,
        scn.q_cal,
        scn.q_val,
        noise=WireNoise(sigma=WIRE_SIGMA),
        rng=np.random.default_rng(seed),
    )
    return Dataset(
        q=sim.q,
        readings=sim.readings,
        wire_names=sim.wire_names,
        point_ids=sim.point_ids,
        split=sim.split,
        axis_names=nominal().axis_names,
    )


def write(path: Path, dataset: Dataset, **kw) -> Path:
    write_measurements(path, dataset, nominal(), **kw)
    return path


def new_poses(n: int = 100, seed: int = 9) -> np.ndarray:
    """Axis values inside the SE4300 limits [rad], shape (n, 4)."""
    lim = nominal().limits
    return np.random.default_rng(seed).uniform(lim[:, 0], lim[:, 1], (n, lim.shape[0]))


def tcp_error_after_rigid_fit(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|R a + t − b| per point after the least-squares rigid motion (Kabsch, SVD) [m]."""
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    u, _, vt = np.linalg.svd((a - ca).T @ (b - cb))
    sign = np.sign(np.linalg.det(vt.T @ u.T))
    r = vt.T @ np.diag([1.0, 1.0, sign]) @ u.T
    return np.linalg.norm((a - ca) @ r.T + cb - b, axis=1)


def tcp(robot, q):
    return tcp_positions(robot, q)
