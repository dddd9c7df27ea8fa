"""The in-memory Dataset: validation, subsets, splits, and averaging of repeated readings."""

from __future__ import annotations

import numpy as np
import pytest

from wirecal._errors import DataError
from wirecal.measurement import Dataset


def small() -> Dataset:
    # three poses: id 5 read twice, id 2 read three times, id 9 once
    q = np.array([[0.1, 0.2], [0.3, 0.4], [0.1, 0.2], [0.3, 0.6], [0.3, 0.5], [1.0, 1.0]])
    readings = np.array(
        [[1.0, np.nan], [2.0, 3.0], [1.2, np.nan], [2.2, 3.3], [2.4, np.nan], [9.0, 9.0]]
    )
    return Dataset(
        q=q,
        readings=readings,
        wire_names=("a", "b"),
        point_ids=np.array([5, 2, 5, 2, 2, 9]),
        split=np.array(
            ["calibration", "validation", "calibration", "validation", "validation", ""]
        ),
        rows=np.arange(10, 16),
        file="f.csv",
    )


def test_defaults_give_each_row_its_own_id_and_no_split():
    d = Dataset(q=np.zeros((3, 2)), points=np.ones((3, 3)))
    assert d.point_ids.tolist() == [0, 1, 2]
    assert d.split.tolist() == ["", "", ""]
    assert d.rows.tolist() == [1, 2, 3]
    assert d.counts.tolist() == [1, 1, 1]
    assert d.axis_names == ("q1", "q2")
    assert (d.n_rows, d.n_axes, d.n_wires, len(d)) == (3, 2, 0, 3)


def test_default_wire_names_follow_the_reading_columns():
    d = Dataset(q=np.zeros((1, 1)), readings=np.ones((1, 3)))
    assert d.wire_names == ("w1", "w2", "w3")


def test_arrays_are_read_only_copies():
    q = np.zeros((2, 2))
    d = Dataset(q=q, points=np.zeros((2, 3)))
    q[0, 0] = 1.0
    assert d.q[0, 0] == 0.0
    with pytest.raises(ValueError, match="read-only"):
        d.q[0, 0] = 2.0


def test_inconsistent_shapes_are_rejected():
    with pytest.raises(DataError, match=r"q must have shape \(n_rows, n_axes\)"):
        Dataset(q=np.zeros(3))
    with pytest.raises(DataError, match=r"points must have shape \(2, 3\), got \(2, 2\)"):
        Dataset(q=np.zeros((2, 1)), points=np.zeros((2, 2)))
    with pytest.raises(DataError, match=r"readings must have shape \(2, n_wires\)"):
        Dataset(q=np.zeros((2, 1)), readings=np.zeros((3, 1)))
    with pytest.raises(DataError, match=r"2 reading columns but 1 wire names"):
        Dataset(q=np.zeros((2, 1)), readings=np.zeros((2, 2)), wire_names=("a",))
    with pytest.raises(DataError, match=r"wire names \('a',\) given without readings"):
        Dataset(q=np.zeros((2, 1)), wire_names=("a",))
    with pytest.raises(DataError, match=r"2 axis columns but axis names \('q1',\)"):
        Dataset(q=np.zeros((2, 2)), axis_names=("q1",))
    with pytest.raises(DataError, match=r"point_ids must have shape \(2,\)"):
        Dataset(q=np.zeros((2, 1)), point_ids=[1, 2, 3])
    with pytest.raises(DataError, match=r"rows must have shape \(2,\)"):
        Dataset(q=np.zeros((2, 1)), rows=[1])


def test_non_finite_axis_values_and_bad_split_marks_are_rejected():
    with pytest.raises(DataError, match="q must be finite"):
        Dataset(q=np.array([[np.nan]]))
    with pytest.raises(DataError, match=r"split must be .* got 'test'"):
        Dataset(q=np.zeros((1, 1)), split=["test"])


def test_select_takes_masks_and_indices():
    d = small()
    by_mask = d.select(d.point_ids == 2)
    assert by_mask.rows.tolist() == [11, 13, 14]
    by_index = d.select([5, 0])
    assert by_index.rows.tolist() == [15, 10]
    np.testing.assert_allclose(by_index.q, [[1.0, 1.0], [0.1, 0.2]], atol=0)
    assert by_index.wire_names == ("a", "b")
    assert by_index.file == "f.csv"


def test_select_rejects_masks_of_the_wrong_size_and_type():
    d = small()
    with pytest.raises(DataError, match=r"boolean mask must have shape \(6,\), got \(2,\)"):
        d.select(np.array([True, False]))
    with pytest.raises(DataError, match="expected a boolean mask or integer indices"):
        d.select(np.array([0.5]))


def test_calibration_includes_unmarked_rows_unless_asked_not_to():
    d = small()
    assert d.calibration().rows.tolist() == [10, 12, 15]
    assert d.calibration(include_unmarked=False).rows.tolist() == [10, 12]
    assert d.validation().rows.tolist() == [11, 13, 14]


def test_averaged_gives_one_row_per_point_in_order_of_first_appearance():
    a = small().averaged()
    assert a.point_ids.tolist() == [5, 2, 9]
    assert a.counts.tolist() == [2, 3, 1]
    assert a.rows.tolist() == [10, 11, 15]
    assert a.split.tolist() == ["calibration", "validation", ""]
    # by hand: means of the rows of each id; wire b of id 5 never measured
    np.testing.assert_allclose(a.q, [[0.1, 0.2], [0.3, 0.5], [1.0, 1.0]], atol=1e-15)
    np.testing.assert_allclose(a.readings, [[1.1, np.nan], [2.2, 3.15], [9.0, 9.0]], atol=1e-15)


def test_averaging_averaged_data_weights_by_counts():
    d = Dataset(q=np.array([[0.0], [3.0], [6.0]]), points=np.zeros((3, 3)), point_ids=[1, 1, 2])
    once = d.averaged()
    relabelled = Dataset(q=once.q, points=once.points, point_ids=[7, 7], counts=once.counts)
    merged = relabelled.averaged()
    # (0 + 3 + 6) / 3 = 3, not (1.5 + 6) / 2
    np.testing.assert_allclose(merged.q, [[3.0]], atol=1e-15)
    assert merged.counts.tolist() == [3]


def test_averaged_rejects_a_point_marked_both_ways():
    d = Dataset(
        q=np.zeros((2, 1)),
        points=np.zeros((2, 3)),
        point_ids=["p", "p"],
        split=["calibration", "validation"],
        rows=[4, 9],
        file="m.csv",
    )
    with pytest.raises(
        DataError,
        match=r"m\.csv: line 9: point 'p' is marked 'validation' but its line 4 is marked 'cal",
    ):
        d.averaged()


def test_random_split_keeps_repeated_readings_together_and_is_reproducible():
    ids = np.repeat(np.arange(20), 3)
    d = Dataset(q=np.zeros((60, 1)), points=np.zeros((60, 3)), point_ids=ids)
    s1 = d.with_random_split(0.25, rng=np.random.default_rng(3))
    s2 = d.with_random_split(0.25, rng=np.random.default_rng(3))
    assert s1.split.tolist() == s2.split.tolist()
    val_ids = np.unique(s1.point_ids[s1.split == "validation"])
    assert len(val_ids) == 5  # round(0.25 * 20)
    cal_ids = np.unique(s1.point_ids[s1.split == "calibration"])
    assert set(val_ids).isdisjoint(cal_ids)
    assert len(cal_ids) == 15


def test_random_split_rejects_fractions_outside_zero_one():
    d = Dataset(q=np.zeros((2, 1)), points=np.zeros((2, 3)))
    with pytest.raises(DataError, match=r"validation_fraction must be in \[0, 1\], got 1.5"):
        d.with_random_split(1.5, rng=np.random.default_rng(0))
