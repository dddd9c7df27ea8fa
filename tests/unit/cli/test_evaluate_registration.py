"""``wirecal evaluate --registration axis`` end to end: tracker data in an unknown frame,
sweeps of axis 1 and axis 2, the base frame recovered within the noise-predicted tolerance;
bad sweep files named row by row."""

from __future__ import annotations

import json

import numpy as np
import pytest

from wirecal.cli._app import main
from wirecal.evaluation import register_by_axes
from wirecal.geometry import transform_from_pose
from wirecal.io import load_robot, save_robot, write_measurements
from wirecal.kinematics import tcp_positions
from wirecal.measurement import Dataset
from wirecal.simulation import paper_true_se4300, random_poses

D2R = np.pi / 180
SIGMA = 50e-6  # m per coordinate
MEAS2BASE = transform_from_pose([1.2, -0.4, 0.3, 0.02, -0.01, 2.0])  # m, rad
Q_MID = np.array([10.0, 20.0, -40.0, 30.0]) * D2R
RANGES = [(-150.0, 150.0), (-40.0, 80.0)]  # deg, axis 1 and axis 2
N_SWEEP = 25


def _sweep_q():
    out = []
    for axis, (lo, hi) in enumerate(RANGES):
        q = np.tile(Q_MID, (N_SWEEP, 1))
        q[:, axis] = np.linspace(lo, hi, N_SWEEP) * D2R
        out.append(q)
    return out


def _to_meas(points):
    base2meas = np.linalg.inv(MEAS2BASE)
    return points @ base2meas[:3, :3].T + base2meas[:3, 3]


def _write_sweeps(path, robot, q1, q2, p1, p2):
    write_measurements(
        path,
        Dataset(
            q=np.vstack([q1, q2]), points=np.vstack([p1, p2]), point_ids=np.repeat([1, 2], N_SWEEP)
        ),
        robot,
    )
    text = path.read_text().replace(",point\n", ",sweep\n", 1)
    path.write_text(text)


def _pose_error(estimate):
    """(base-origin shift [m], small rotation [rad]) of ``estimate @ inv(truth)``."""
    d = estimate @ np.linalg.inv(MEAS2BASE)
    r = d[:3, :3]
    return np.r_[
        d[:3, 3], 0.5 * np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    ]


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("axis")
    rng = np.random.default_rng(11)
    nominal = load_robot("se4300")
    truth = paper_true_se4300(nominal)
    save_robot(truth, tmp / "true.yaml")
    q1, q2 = _sweep_q()
    c1, c2 = (_to_meas(tcp_positions(truth, q)) for q in (q1, q2))  # noise-free, meas frame
    p1 = c1 + SIGMA * rng.normal(size=c1.shape)
    p2 = c2 + SIGMA * rng.normal(size=c2.shape)
    _write_sweeps(tmp / "sweeps.csv", nominal, q1, q2, p1, p2)
    q_val = np.tile(random_poses(nominal, 5, rng), (10, 1))  # 5 poses × 10 cycles
    pts = _to_meas(tcp_positions(truth, q_val)) + SIGMA * rng.normal(size=(50, 3))
    write_measurements(
        tmp / "val.csv", Dataset(q=q_val, points=pts, point_ids=np.tile(np.arange(5), 10)), nominal
    )
    return tmp, truth, (q1, q2, c1, c2)


def _noise_predicted_tolerance(truth, q1, q2, c1, c2):
    # First-order propagation of the point noise through the registration: central
    # differences of the 6 pose errors with respect to all 2 · 25 · 3 measured coordinates,
    # C = σ² J Jᵀ; the tolerance is 4 standard deviations per component.
    x0 = np.concatenate([c1.ravel(), c2.ravel()])
    n1 = c1.size

    def f(x):
        reg = register_by_axes(truth, q1, x[:n1].reshape(-1, 3), q2, x[n1:].reshape(-1, 3))
        return _pose_error(reg.meas2base)

    np.testing.assert_allclose(f(x0), 0.0, atol=1e-9)  # noise-free: exact
    h = 1e-7
    jac = np.empty((6, x0.size))
    for k in range(x0.size):
        e = np.zeros_like(x0)
        e[k] = h
        jac[:, k] = (f(x0 + e) - f(x0 - e)) / (2 * h)
    return 4 * SIGMA * np.sqrt(np.diag(jac @ jac.T))


def test_axis_registration_recovers_the_base_frame_within_the_noise_predicted_tolerance(
    campaign, capsys
):
    tmp, truth, sweeps = campaign
    out = tmp / "ev.json"
    rc = main(
        [
            "evaluate",
            "se4300",
            str(tmp / "val.csv"),
            "--robot-after",
            str(tmp / "true.yaml"),
            "--registration",
            "axis",
            "--sweeps",
            str(tmp / "sweeps.csv"),
            "--json",
            str(out),
        ]
    )
    assert rc == 0, capsys.readouterr().err
    d = json.loads(out.read_text())
    pose = np.array(d["registration"]["after"]["meas2base_mm_deg"])
    estimate = transform_from_pose(np.r_[pose[:3] * 1e-3, np.radians(pose[3:])])
    error = _pose_error(estimate)
    tolerance = _noise_predicted_tolerance(truth, *sweeps)
    assert np.all(np.abs(error) <= tolerance), (error, tolerance)
    # the tolerance itself: below 0.15 mm at the base origin and 0.2 mrad
    assert tolerance[:3].max() < 0.15e-3 and tolerance[3:].max() < 0.2e-3
    # Registered through the true model, the true robot's points match its FK to the
    # tracker noise plus the registration error (≈ 0.1 mm at 2–3 m from the origin).
    assert d["validation"]["stats"]["position_after"]["rms_mm"] < 0.25
    # The nominal model misses by its geometric error (several mm); its own axis
    # registration inherits d5 (the q2 circle's centre is d1 + d5 high), so it is not the
    # true base either.
    assert d["validation"]["stats"]["position_before"]["mean_mm"] > 1.0
    np.testing.assert_allclose(d["registration"]["after"]["axis_angle_deg"], 90.0, atol=0.05)


def _bad_sweeps(tmp, mutate):
    nominal = load_robot("se4300")
    q1, q2 = _sweep_q()
    p1, p2 = (_to_meas(tcp_positions(nominal, q)) for q in (q1, q2))
    mutate(q1, q2)
    path = tmp / "bad_sweeps.csv"
    _write_sweeps(path, nominal, q1, q2, p1, p2)
    return path


def _evaluate_with(campaign, sweeps, capsys):
    tmp, _, _ = campaign
    out = tmp / "never.json"
    rc = main(
        [
            "evaluate",
            "se4300",
            str(tmp / "val.csv"),
            "--registration",
            "axis",
            "--sweeps",
            str(sweeps),
            "--json",
            str(out),
        ]
    )
    assert not out.exists()
    return rc, capsys.readouterr().err


def test_a_sweep_row_where_more_than_one_axis_moved_is_named(campaign, capsys):
    def mutate(q1, q2):
        q1[7, 2] += 0.01  # data row 8 of sweep 1: q3 moved as well

    rc, err = _evaluate_with(campaign, _bad_sweeps(campaign[0], mutate), capsys)
    assert rc == 2
    # line 1 declares the units, line 2 is the header: data row 8 is line 10
    assert (
        "bad_sweeps.csv: row 10: sweep 1 is of axis q1 alone, but q3 also moved from row 3" in err
    )


def test_a_sweep_value_other_than_1_or_2_is_named(campaign, capsys):
    tmp = campaign[0]
    path = _bad_sweeps(tmp, lambda q1, q2: None)
    lines = path.read_text().splitlines()
    lines[5] = lines[5].rsplit(",", 1)[0] + ",3"
    path.write_text("\n".join(lines) + "\n")
    rc, err = _evaluate_with(campaign, path, capsys)
    assert rc == 2 and "row 6, column 'sweep': expected 1 or 2, got 3" in err


def test_a_sweeps_file_without_the_sweep_column_is_rejected(campaign, capsys):
    tmp = campaign[0]
    path = tmp / "no_sweep.csv"
    path.write_text("q1,q2,q3,q4,x,y,z\n0,0,0,0,1,2,3\n")
    rc, err = _evaluate_with(campaign, path, capsys)
    assert rc == 2 and "missing column 'sweep'" in err


def test_a_sweep_with_too_few_rows_is_rejected(campaign, capsys):
    tmp = campaign[0]
    path = tmp / "short.csv"
    path.write_text(
        "# length_unit: mm, angle_unit: deg\n"
        "q1,q2,q3,q4,x,y,z,sweep\n0,0,0,0,1,2,3,1\n10,0,0,0,1,2,3,1\n"
    )
    rc, err = _evaluate_with(campaign, path, capsys)
    assert rc == 2 and "sweep 1 has 2 rows; a circle fit needs at least 3" in err
