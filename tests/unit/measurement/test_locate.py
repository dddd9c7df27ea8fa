"""Locate: exact recovery through the pulley wrap over the SE4300 workspace, the error of
ignoring the pulley, Monte-Carlo covariance, S14 least squares, and every bad input.

Rig placement used here (and in the built-in rig files): the rig lies on the floor in front
of the SE4300, origin at (1.6, 0, −1.3) m in the base frame, z up, points on its +z side.
The grid covers the workspace in front of the robot: radius 0.6–2.6 m from the base axis,
waist angle −60°…60°, z −0.8…1.2 m.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from wirecal._errors import DataError
from wirecal.measurement import (
    locate,
    point_covariance,
    rig_1d,
    rig_3wire,
    rig_multiplexed,
    rig_nwire,
    rig_readings,
)

R = 0.015
PLACEMENT = (1.6, 0.0, -1.3, 0.0, 0.0, 0.0)


def _workspace_grid() -> np.ndarray:
    rad, ang, z = np.meshgrid(
        np.linspace(0.6, 2.6, 6), np.radians(np.linspace(-60, 60, 7)), np.linspace(-0.8, 1.2, 6)
    )
    return np.stack([rad * np.cos(ang), rad * np.sin(ang), z], axis=-1).reshape(-1, 3)


RIGS = {
    "S1 3-wire": rig_3wire(1.0, R, rig2base=PLACEMENT),
    "S3 multiplexed": rig_multiplexed(0.6, R, rig2base=PLACEMENT),
}


def _without_pulleys(rig):
    """The same wires (anchors, axes, offsets) with the pulleys ignored (r = 0)."""
    return replace(rig, wires=tuple(replace(w, radius=0.0) for w in rig.wires))


@pytest.mark.parametrize("name", list(RIGS))
def test_locate_recovers_workspace_points_through_pulley_wrap(name):
    rig = RIGS[name]
    points = _workspace_grid()
    result = locate(rig, rig_readings(rig, points))
    assert np.all(result.status == "ok")
    np.testing.assert_allclose(result.points, points, rtol=0, atol=1e-9)  # m
    np.testing.assert_allclose(result.residual, 0.0, atol=1e-12)  # m
    np.testing.assert_allclose(result.points_in_rig, rig.to_rig(points), atol=1e-9)  # m


@pytest.mark.parametrize("name", list(RIGS))
def test_ignoring_the_pulley_misplaces_points_by_millimetres(name):
    rig = RIGS[name]
    points = _workspace_grid()
    result = locate(_without_pulleys(rig), rig_readings(rig, points))
    err_mm = np.linalg.norm(result.points - points, axis=1) * 1e3
    print(
        f"\n{name}, r = 15 mm ignored in locate: position error median {np.median(err_mm):.1f} mm,"
        f" mean {err_mm.mean():.1f} mm, min {err_mm.min():.1f} mm, max {err_mm.max():.1f} mm"
        f" over {len(points)} workspace points"
    )
    assert np.all(result.ok)
    assert err_mm.min() > 1.0 and np.median(err_mm) > 5.0


def test_monte_carlo_scatter_matches_the_predicted_covariance():
    rng = np.random.default_rng(20170943)
    rig = rig_3wire(1.0, R, rig2base=PLACEMENT)
    sigma = 1e-4  # 0.1 mm per wire
    points = np.array([[1.2, 0.0, 0.2], [2.0, 0.8, 0.8], [1.0, -1.0, -0.4]])
    predicted = point_covariance(rig, points, sigma)
    exact = rig_readings(rig, points)
    n_draws = 2000
    noisy = exact[:, None, :] + sigma * rng.normal(size=(3, n_draws, 3))
    located = locate(rig, noisy.reshape(-1, 3))
    assert np.all(located.ok)
    scatter = located.points.reshape(3, n_draws, 3)
    for i in range(3):
        var = np.var(scatter[i], axis=0, ddof=1)
        np.testing.assert_allclose(var, np.diag(predicted[i]), rtol=0.10)  # m², within 10 %


def test_four_wire_rig_solves_in_least_squares_and_tolerates_a_missing_reading():
    rng = np.random.default_rng(11)
    anchors = [[-1.0, 0.0, 0.0], [0.5, -0.9, 0.0], [0.5, 0.9, 0.0], [0.0, 0.0, 0.3]]
    axes = [[-1.0, 0.0, 0.0], [0.5, -0.9, 0.0], [0.5, 0.9, 0.0], [1.0, 0.0, 0.0]]
    rig = rig_nwire(anchors, axes, R, rig2base=PLACEMENT, name="s14")
    points = _workspace_grid()
    readings = rig_readings(rig, points)
    exact = locate(rig, readings)
    np.testing.assert_allclose(exact.points, points, atol=1e-9)  # m
    readings[::3, 3] = np.nan  # wire 4 not measured on every third row
    partial = locate(rig, readings)
    np.testing.assert_allclose(partial.points, points, atol=1e-9)  # m
    assert np.all(partial.n_readings[::3] == 3) and np.all(partial.n_readings[1::3] == 4)
    noisy = rig_readings(rig, points) + 1e-4 * rng.normal(size=readings.shape)
    assert np.all(locate(rig, noisy).residual > 0)  # over-determined: nonzero residual


def test_rows_with_fewer_than_three_readings_are_reported_not_guessed():
    rig = rig_3wire(1.0, R, rig2base=PLACEMENT)
    readings = rig_readings(rig, _workspace_grid()[:3])
    readings[1, 2] = np.nan
    result = locate(rig, readings)
    assert result.status.tolist() == ["ok", "too_few_readings", "ok"]
    assert np.all(np.isnan(result.points[1]))


def test_declared_side_selects_the_mirror_solution():
    up = rig_3wire(1.0, R, side="+z")
    down = rig_3wire(1.0, R, side="-z")
    p = np.array([[0.2, 0.3, 0.9]])
    readings = rig_readings(up, p)
    np.testing.assert_allclose(locate(up, readings).points, p, atol=1e-9)  # m
    np.testing.assert_allclose(
        locate(down, readings).points, p * np.array([1, 1, -1]), atol=1e-9
    )  # m


def test_a_solve_stopped_early_is_flagged_and_returns_no_point():
    rig = rig_3wire(1.0, R, rig2base=PLACEMENT)
    result = locate(rig, rig_readings(rig, _workspace_grid()[:4]), max_iterations=1)
    assert np.all(result.status == "not_converged")
    assert np.all(np.isnan(result.points))


def test_conditioning_figure_is_the_noise_gain_of_the_solve():
    rig = rig_3wire(1.0, R, rig2base=PLACEMENT)
    points = _workspace_grid()[:10]
    result = locate(rig, rig_readings(rig, points))
    cov = point_covariance(rig, points, 1.0)
    np.testing.assert_allclose(result.dilution, np.sqrt(np.trace(cov, axis1=1, axis2=2)), rtol=1e-9)
    assert np.all(result.condition >= 1.0)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (-0.2, r"row 1, wire 'w2': reading -200.000 mm is below the wire's offset 0.000 mm"),
        (np.inf, r"row 1, wire 'w2': reading is inf"),
        (7.0, r"row 1: readings of wires 'w2' and 'w\d' differ by .* no point can produce them"),
    ],
)
def test_readings_no_point_can_produce_are_errors_naming_row_and_wire(value, message):
    rig = rig_3wire(1.0, R, reading_range=(-1.0, 10.0))
    readings = np.array([[1.5, 1.5, 1.5], [1.5, value, 1.5]])
    with pytest.raises(DataError, match=message):
        locate(rig, readings)


def test_reading_beyond_the_sensor_range_is_an_error():
    rig = rig_3wire(1.0, R, reading_range=(0.0, 5.0))
    with pytest.raises(DataError, match=r"data.csv: row 7, wire 'w3': reading 5200.000 mm outside"):
        locate(rig, np.array([[1.5, 1.5, 5.2]]), rows=[7], source="data.csv")


def test_collinear_wires_are_an_error_naming_the_row_and_wires():
    rig = rig_nwire([[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]] * 3, R)
    with pytest.raises(DataError, match=r"row 0: wires 'w1', 'w2', 'w3' have collinear anchors"):
        locate(rig, np.array([[1.0, 1.0, 1.0]]))


def test_single_wire_rig_cannot_locate_and_shapes_are_checked():
    with pytest.raises(DataError, match=r"rig 'paper-1d' has 1 wire\(s\)"):
        locate(rig_1d(), np.ones((2, 1)))
    with pytest.raises(
        DataError, match=r"expected shape \(n_rows, 3\) .*\(w1, w2, w3\), got \(2, 2\)"
    ):
        locate(rig_3wire(1.0, R), np.ones((2, 2)))


def test_point_covariance_rejects_bad_sigma():
    with pytest.raises(DataError, match=r"sigma: expected positive finite values"):
        point_covariance(rig_3wire(1.0, R), np.array([[0.0, 0.0, 1.0]]), 0.0)


# --- issue 13.5: every reachable point on the declared side, and why not where not --------


def _reachable_se4300_points(rig, n: int, seed: int) -> np.ndarray:
    """TCP positions of the SE4300 at random axis values within its limits that ``rig`` can
    measure (rig_measurable: no pulley contains them, readings 50 mm inside the stroke, at
    least 100 mm on the declared side) [m, base frame]."""
    from wirecal.io import load_robot
    from wirecal.kinematics import tcp_positions
    from wirecal.measurement import rig_measurable
    from wirecal.simulation import random_poses

    robot = load_robot("se4300")
    p = tcp_positions(robot, random_poses(robot, 2 * n, np.random.default_rng(seed)))
    p = p[rig_measurable(rig, p)]
    assert len(p) >= n
    return p[:n]


@pytest.mark.parametrize("name", ["paper-3wire", "paper-multiplexed"])
def test_every_reachable_point_is_located_on_the_declared_side(name):
    from wirecal.io import load_rig

    rig = load_rig(name)
    points = _reachable_se4300_points(rig, 20_000, seed=13)
    result = locate(rig, rig_readings(rig, points))
    assert np.all(result.status == "ok"), dict(
        zip(*np.unique(result.status, return_counts=True), strict=True)
    )
    assert np.all(result.reason == "")
    assert np.all(result.points_in_rig[:, 2] * rig.side > 0)
    err = np.linalg.norm(result.points - points, axis=1)
    assert err.max() < 1e-9  # m


def test_rows_that_cannot_be_located_say_why():
    rig = rig_3wire(1.0, R, rig2base=PLACEMENT)
    readings = rig_readings(rig, _workspace_grid()[:2])
    readings[1, 0] = np.nan
    result = locate(rig, readings, max_iterations=1)
    assert result.status.tolist() == ["not_converged", "too_few_readings"]
    assert result.reason[0].startswith("the solve did not converge in 1 iterations")
    assert result.reason[1] == "2 reading(s); at least 3 are needed to locate a point"
    # the same readings on a rig that declares the other side of a non-mirror-symmetric
    # rig (a 4th wire above the plane): only points on the +z side fit them
    anchors = [[-1.0, 0.0, 0.0], [0.5, -0.9, 0.0], [0.5, 0.9, 0.0], [0.0, 0.0, 0.3]]
    axes = [[-1.0, 0.0, 0.0], [0.5, -0.9, 0.0], [0.5, 0.9, 0.0], [1.0, 0.0, 0.0]]
    up = rig_nwire(anchors, axes, R, side="+z")
    down = rig_nwire(anchors, axes, R, side="-z")
    q = np.array([[0.2, 0.1, 0.8]])
    off = locate(down, rig_readings(up, q))
    assert off.status.tolist() == ["off_side"]
    assert np.all(np.isnan(off.points))
    assert off.reason[0].startswith("the readings fit only points on the other side")
    assert "z = 800.000 mm" in off.reason[0] and "declares side -z" in off.reason[0]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"rig": "paper-3wire"}, r"rig: expected a WireRig, got str"),
        ({"readings": [["a", "b", "c"]]}, r"readings: expected numbers \[m\]"),
        ({"readings": [[True, False, True]]}, r"readings: expected numbers \[m\]"),
        ({"max_iterations": 2.5}, r"max_iterations: expected an integer"),
        ({"max_iterations": 0}, r"max_iterations: expected >= 1"),
        ({"xtol": float("nan")}, r"xtol: expected a positive finite number"),
        ({"xtol": "1e-9"}, r"xtol: expected a positive finite number"),
        ({"rows": [1, 2, 3]}, r"rows: expected 1 row labels"),
        ({"source": 5}, r"source: expected a file name"),
    ],
)
def test_bad_arguments_are_wirecal_errors(kwargs, message):
    rig = rig_3wire(1.0, R)
    args = {"rig": rig, "readings": rig_readings(rig, np.array([[0.2, 0.3, 0.9]]))} | kwargs
    with pytest.raises(DataError, match=message):
        locate(args.pop("rig"), args.pop("readings"), **args)


def test_two_fitting_points_on_the_declared_side_are_ambiguous_not_guessed():
    # 15 mm above the 3-wire rig's plane, 160 mm from wire w3's pulley: the wrap folds the
    # readings, and a second point 35 mm above the plane produces the same three readings
    from wirecal.io import load_rig

    rig = load_rig("paper-3wire")
    true = np.array([[0.41071021, 0.72936101, 0.01541182], [0.41, 0.73, 0.3]])  # rig frame
    readings = rig_readings(rig, rig.to_base(true))
    result = locate(rig, readings)
    assert result.status.tolist() == ["ambiguous", "ok"]
    assert np.all(np.isnan(result.points[0]))
    assert "(410.710, 729.361, 15.412)" in result.reason[0]  # the true point [mm] …
    assert "(410.534, 729.057, 34.636)" in result.reason[0]  # … and the other one
    # the other point really reproduces the readings (checked with the forward model)
    other = np.array([[0.410534, 0.729057, 0.034636]])
    np.testing.assert_allclose(rig_readings(rig, rig.to_base(other)), readings[:1], atol=2e-6)
