"""Reading measurement CSV files: formats, units, mappings, and every error path."""

from __future__ import annotations

import math
import re
import time
from pathlib import Path

import numpy as np
import pytest

from wirecal._errors import DataError, FileFormatError
from wirecal.io import load_column_mapping, parse_column_mapping
from wirecal.io import read_measurements as _read_measurements
from wirecal.kinematics import Axis, Joint, RobotModel

AXES = ["q1", "q2"]
DEG = math.pi / 180.0


def read_measurements(path, *args, **kwargs):
    """The reader, told mm and degrees where a file of these tests declares no units (a
    file must declare them or the caller must give them; that rule is tested below)."""
    p = Path(path)
    text = p.read_text(encoding="utf-8-sig", errors="replace") if p.is_file() else ""
    if "length_unit" not in text:
        kwargs.setdefault("length_unit", "mm")
    if "angle_unit" not in text:
        kwargs.setdefault("angle_unit", "deg")
    return _read_measurements(path, *args, **kwargs)


def test_a_file_without_declared_units_is_refused_unless_the_caller_gives_them(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z\n1,2,3,4,5\n")
    both = r"line 1: units not declared: length_unit \(for x, y, z\) and angle_unit \(for q1, q2\)"
    with pytest.raises(FileFormatError, match=err(path, both)):
        _read_measurements(path, AXES)
    only_angle = r"line 1: units not declared: angle_unit "
    with pytest.raises(FileFormatError, match=err(path, only_angle)):
        _read_measurements(path, AXES, length_unit="mm")
    d = _read_measurements(path, AXES, length_unit="m", angle_unit="rad")
    np.testing.assert_allclose(d.points, [[3.0, 4.0, 5.0]], atol=0)  # [m]


def write(tmp_path: Path, text: str, name: str = "m.csv") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def err(path: Path, rest: str) -> str:
    """A match pattern: the file name, then ``rest`` (a regex)."""
    return re.escape(str(path)) + ": " + rest


# -- the normal cases --------------------------------------------------------------------
def test_points_file_is_converted_from_mm_and_degrees_to_si(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z\n90,-45,1200.5,-3,800\n0,30.5,1,2,3\n")
    d = read_measurements(path, AXES)
    np.testing.assert_allclose(d.q, [[math.pi / 2, -math.pi / 4], [0, 30.5 * DEG]], atol=1e-15)
    np.testing.assert_allclose(d.points, [[1.2005, -0.003, 0.8], [0.001, 0.002, 0.003]], atol=1e-15)
    assert d.readings is None
    assert d.axis_names == ("q1", "q2")
    assert d.point_ids.tolist() == [0, 1]
    assert d.split.tolist() == ["", ""]
    assert d.rows.tolist() == [2, 3]
    assert d.file == str(path)


def test_wire_readings_keep_rig_order_and_empty_cells_are_nan(tmp_path):
    path = write(tmp_path, "q1,q2,w2,w3,w1\n1,2,1500,,\n3,4,,,2000.25\n")
    d = read_measurements(path, AXES, ["w1", "w2", "w3"])
    assert d.wire_names == ("w1", "w2", "w3")
    # w3 has an empty column: never measured
    expected = np.array([[np.nan, 1.5, np.nan], [2.00025, np.nan, np.nan]])
    np.testing.assert_allclose(d.readings, expected, atol=1e-15)
    assert d.points is None


def test_nan_text_in_a_wire_column_means_not_measured(tmp_path):
    path = write(tmp_path, "q1,q2,w1\n1,2,nan\n3,4,5\n")
    d = read_measurements(path, AXES, ["w1"])
    np.testing.assert_allclose(d.readings, [[np.nan], [0.005]], atol=1e-15)


def test_points_and_readings_may_be_in_one_file(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z,w1\n1,2,3,4,5,6\n")
    d = read_measurements(path, AXES, ["w1"])
    np.testing.assert_allclose(d.points, [[0.003, 0.004, 0.005]], atol=1e-15)
    np.testing.assert_allclose(d.readings, [[0.006]], atol=1e-15)


def test_semicolons_and_decimal_commas_are_read(tmp_path):
    path = write(tmp_path, "q1;q2;x;y;z\n10,5;-2,25;1000,5;0;1e3\n")
    d = read_measurements(path, AXES, decimal=",")
    np.testing.assert_allclose(d.q, [[10.5 * DEG, -2.25 * DEG]], atol=1e-15)
    np.testing.assert_allclose(d.points, [[1.0005, 0.0, 1.0]], atol=1e-15)


def test_semicolon_separator_is_detected_with_decimal_points(tmp_path):
    path = write(tmp_path, "q1;q2;x;y;z\n1.5;2;3;4;5\n")
    d = read_measurements(path, AXES)
    np.testing.assert_allclose(d.q[0, 0], 1.5 * DEG, atol=1e-15)


def test_tab_separator_is_detected(tmp_path):
    path = write(tmp_path, "q1\tq2\tx\ty\tz\n1\t2\t3\t4\t5\n")
    d = read_measurements(path, AXES)
    np.testing.assert_allclose(d.points, [[0.003, 0.004, 0.005]], atol=1e-15)


def test_units_declared_in_a_comment_line_are_used(tmp_path):
    path = write(tmp_path, "# length_unit: m, angle_unit: rad\nq1,q2,x,y,z\n0.5,1,2,3,4\n")
    d = read_measurements(path, AXES)
    np.testing.assert_allclose(d.q, [[0.5, 1.0]], atol=0)
    np.testing.assert_allclose(d.points, [[2.0, 3.0, 4.0]], atol=0)
    assert d.rows.tolist() == [3]


def test_unit_arguments_apply_when_the_file_declares_none(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z\n0.5,1,2,3,4\n")
    d = read_measurements(path, AXES, length_unit="m", angle_unit="rad")
    np.testing.assert_allclose(d.points, [[2.0, 3.0, 4.0]], atol=0)
    np.testing.assert_allclose(d.q, [[0.5, 1.0]], atol=0)


def test_prismatic_axis_column_is_in_mm_and_revolute_in_degrees(tmp_path):
    joints = (Joint("j1", 0, 0, 0, 0), Joint("j2", 0, 0, 0, 0, kind="prismatic"))
    robot = RobotModel("rp", "dh", joints, axes=(Axis("turn"), Axis("lift")))
    path = write(tmp_path, "turn,lift,x,y,z\n180,250,0,0,0\n")
    d = read_measurements(path, robot)
    np.testing.assert_allclose(d.q, [[math.pi, 0.25]], atol=1e-15)


def test_point_ids_are_integers_when_every_id_is_an_integer(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z,point\n1,2,3,4,5,7\n1,2,3,4,5, 7\n1,2,3,4,5,8\n")
    d = read_measurements(path, AXES)
    assert d.point_ids.dtype.kind == "i"
    assert d.point_ids.tolist() == [7, 7, 8]


def test_point_ids_stay_text_otherwise(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z,point\n1,2,3,4,5,P1\n1,2,3,4,5,2\n")
    d = read_measurements(path, AXES)
    assert d.point_ids.tolist() == ["P1", "2"]


def test_split_marks_are_case_insensitive_and_may_be_empty(tmp_path):
    path = write(
        tmp_path, "q1,q2,x,y,z,split\n1,2,3,4,5,Calibration\n1,2,3,4,5,\n1,2,3,4,5,VALIDATION\n"
    )
    d = read_measurements(path, AXES)
    assert d.split.tolist() == ["calibration", "", "validation"]


def test_rows_are_line_numbers_past_comments_and_blank_lines(tmp_path):
    text = "# a comment\n\nq1,q2,x,y,z\n1,2,3,4,5\n\n# skipped\n,,,,\n6,7,8,9,10\n"
    d = read_measurements(write(tmp_path, text), AXES)
    assert d.rows.tolist() == [4, 8]
    np.testing.assert_allclose(d.q[1], [6 * DEG, 7 * DEG], atol=1e-15)


def test_quoted_cells_and_a_byte_order_mark_are_read(tmp_path):
    path = tmp_path / "m.csv"
    path.write_text('\ufeff"q1","q2",x,y,z,point\n1,2,3,4,"5","a,b"\n', encoding="utf-8")
    d = read_measurements(path, AXES)
    np.testing.assert_allclose(d.points, [[0.003, 0.004, 0.005]], atol=1e-15)
    assert d.point_ids.tolist() == ["a,b"]


def test_column_mapping_renames_file_columns(tmp_path):
    path = write(tmp_path, "shoulder,elbow,mx,my,mz,pose,use\n1,2,3,4,5,9,validation\n")
    columns = {"q1": "shoulder", "q2": "elbow", "x": "mx", "y": "my", "z": "mz"}
    columns.update(point="pose", split="use")
    d = read_measurements(path, AXES, columns=columns)
    np.testing.assert_allclose(d.q, [[1 * DEG, 2 * DEG]], atol=1e-15)
    np.testing.assert_allclose(d.points, [[0.003, 0.004, 0.005]], atol=1e-15)
    assert d.point_ids.tolist() == [9]
    assert d.split.tolist() == ["validation"]


def test_ignored_columns_are_skipped(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z,time\n1,2,3,4,5,12:00\n")
    d = read_measurements(path, AXES, ignore_columns=["time"])
    assert d.n_rows == 1


def test_a_hundred_thousand_rows_read_quickly(tmp_path):
    rng = np.random.default_rng(1)
    values = rng.normal(size=(100_000, 5)) * 100
    path = tmp_path / "big.csv"
    np.savetxt(path, values, delimiter=",", header="q1,q2,x,y,z", comments="")
    start = time.perf_counter()
    d = read_measurements(path, AXES)
    elapsed = time.perf_counter() - start
    np.testing.assert_allclose(d.points, values[:, 2:] * 1e-3, rtol=1e-15, atol=0)
    assert elapsed < 5.0  # about 0.3 s on a slow 2-core machine; 5 s guards against O(n^2)


# -- errors: one line naming file, row and column ----------------------------------------
def test_missing_file_is_reported(tmp_path):
    path = tmp_path / "nope.csv"
    with pytest.raises(FileFormatError, match=err(path, "file not found")):
        read_measurements(path, AXES)


def test_empty_file_is_reported(tmp_path):
    path = write(tmp_path, "# only a comment\n\n")
    with pytest.raises(FileFormatError, match=err(path, "empty file")):
        read_measurements(path, AXES)


def test_header_without_rows_is_reported(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z\n")
    with pytest.raises(FileFormatError, match=err(path, r"line 1 \(header\): no data rows")):
        read_measurements(path, AXES)


def test_missing_axis_column_is_named(tmp_path):
    path = write(tmp_path, "q1,x,y,z\n1,2,3,4\n")
    with pytest.raises(
        FileFormatError, match=err(path, r"line 1 \(header\): missing axis column 'q2'")
    ):
        read_measurements(path, AXES)


def test_missing_mapped_axis_column_names_both_names(tmp_path):
    path = write(tmp_path, "q1,x,y,z\n1,2,3,4\n")
    with pytest.raises(
        FileFormatError,
        match=err(path, r"line 1 \(header\): column 'elbow' \(mapped to 'q2'\) is not in the file"),
    ):
        read_measurements(path, AXES, columns={"q2": "elbow"})


def test_non_numeric_axis_cell_names_row_and_column(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z\n1,2,3,4,5\n1,abc,3,4,5\n")
    with pytest.raises(
        FileFormatError,
        match=err(path, r"line 3, column 'q2': expected a number \(axis value\), got 'abc'"),
    ):
        read_measurements(path, AXES)


def test_empty_axis_cell_is_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z\n1,2,3,4,5\n1,,3,4,5\n")
    with pytest.raises(FileFormatError, match=err(path, r"line 3, column 'q2': .*empty cell")):
        read_measurements(path, AXES)


def test_nan_in_an_axis_column_is_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z\n1,2,3,4,5\nnan,2,3,4,5\n")
    with pytest.raises(
        FileFormatError, match=err(path, r"line 3, column 'q1': expected a number \(NaN")
    ):
        read_measurements(path, AXES)


def test_infinite_wire_reading_is_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,w1\n1,2,inf\n")
    with pytest.raises(
        FileFormatError, match=err(path, r"line 2, column 'w1': expected a finite number")
    ):
        read_measurements(path, AXES, ["w1"])


def test_non_numeric_wire_reading_is_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,w1\n1,2,12mm\n")
    with pytest.raises(FileFormatError, match=err(path, r"line 2, column 'w1': .*got '12mm'")):
        read_measurements(path, AXES, ["w1"])


def test_empty_point_coordinate_is_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z\n1,2,3,4,\n")
    with pytest.raises(FileFormatError, match=err(path, r"line 2, column 'z': .*empty cell")):
        read_measurements(path, AXES)


def test_bad_cell_in_a_quoted_file_is_named(tmp_path):
    path = write(tmp_path, 'q1,q2,x,y,z,point\n1,2,3,4,5,"a"\n1,2,3,"x4",5,"b"\n')
    with pytest.raises(FileFormatError, match=err(path, r"line 3, column 'y': .*got 'x4'")):
        read_measurements(path, AXES)


def test_a_misspelled_wire_column_is_an_error_naming_the_close_match(tmp_path):
    # issue 13.5: a misspelled or missing wire column is an error, not an extra column
    path = write(tmp_path, "q1,q2,w1,W2\n1,2,3,4\n")
    with pytest.raises(
        FileFormatError,
        match=err(path, r"line 1 \(header\): missing wire column 'w2' \(is 'W2' meant\?\); rig"),
    ):
        read_measurements(path, AXES, ["w1", "w2"])


def test_unknown_columns_are_ignored_and_listed(tmp_path):
    # issue 13.1: real files carry more columns than wirecal reads
    path = write(tmp_path, "q1,step,q2,x,y,z,temp\n1,0,2,3,4,5,20\n")
    d = read_measurements(path, AXES)
    assert d.ignored_columns == ("step", "temp")
    np.testing.assert_allclose(d.points, [[0.003, 0.004, 0.005]], atol=1e-15)


def test_file_with_neither_points_nor_readings_is_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,point\n1,2,3\n")
    with pytest.raises(
        FileFormatError,
        match=err(path, r"line 1 \(header\): no measurement columns; expected x, y, z or wire"),
    ):
        read_measurements(path, AXES, ["w1"])


def test_incomplete_point_columns_are_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,x,y\n1,2,3,4\n")
    with pytest.raises(FileFormatError, match=err(path, r"line 1 \(header\): .*missing z")):
        read_measurements(path, AXES)


def test_unknown_split_value_is_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z,split\n1,2,3,4,5,calibration\n1,2,3,4,5,test\n")
    with pytest.raises(
        FileFormatError,
        match=err(
            path,
            r"line 3, column 'split': expected 'calibration', 'validation' or empty, got 'test'",
        ),
    ):
        read_measurements(path, AXES)


def test_empty_point_id_is_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z,point\n1,2,3,4,5,a\n1,2,3,4,5,\n")
    with pytest.raises(FileFormatError, match=err(path, r"line 3, column 'point': empty point id")):
        read_measurements(path, AXES)


def test_row_with_too_few_cells_is_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z\n1,2,3,4,5\n1,2,3,4\n")
    with pytest.raises(FileFormatError, match=err(path, r"line 3: expected 5 cells .* got 4")):
        read_measurements(path, AXES)


def test_duplicate_column_is_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z,q1\n1,2,3,4,5,6\n")
    with pytest.raises(
        FileFormatError, match=err(path, r"line 1 \(header\): column 'q1' appears twice")
    ):
        read_measurements(path, AXES)


def test_unnamed_column_is_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,,x,y,z\n1,2,0,3,4,5\n")
    no_name = r"line 1 \(header\): column 3 has no name"
    with pytest.raises(FileFormatError, match=err(path, no_name)):
        read_measurements(path, AXES)


def test_decimal_commas_with_comma_separators_are_rejected(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z\n1,2,3,4,5\n")
    with pytest.raises(
        FileFormatError, match=err(path, r"line 1 \(header\): decimal commas need ';'")
    ):
        read_measurements(path, AXES, decimal=",")


def test_decimal_point_in_a_decimal_comma_file_is_an_error(tmp_path):
    path = write(tmp_path, "q1;q2;x;y;z\n1,5;2;3;4;5\n1;2.5;3;4;5\n")
    with pytest.raises(
        FileFormatError,
        match=err(path, r"line 3, column 'q2': expected a number with a decimal comma"),
    ):
        read_measurements(path, AXES, decimal=",")


def test_non_numeric_cell_in_a_decimal_comma_file_is_shown_as_written(tmp_path):
    path = write(tmp_path, "q1;q2;x;y;z\n1,5;2;3;4;5,x\n")
    with pytest.raises(FileFormatError, match=err(path, r"line 2, column 'z': .*got '5,x'")):
        read_measurements(path, AXES, decimal=",")


def test_unit_argument_contradicting_the_file_is_an_error(tmp_path):
    path = write(tmp_path, "# angle_unit: rad\nq1,q2,x,y,z\n1,2,3,4,5\n")
    with pytest.raises(
        FileFormatError, match=err(path, r"line 1: the file declares angle_unit 'rad'")
    ):
        read_measurements(path, AXES, angle_unit="deg")


def test_unknown_declared_unit_is_an_error(tmp_path):
    path = write(tmp_path, "# length_unit: inch\nq1,q2,x,y,z\n1,2,3,4,5\n")
    with pytest.raises(
        FileFormatError, match=err(path, r"line 1: length_unit: expected 'mm' or 'm', got 'inch'")
    ):
        read_measurements(path, AXES)


def test_mapped_column_absent_from_the_file_is_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z\n1,2,3,4,5\n")
    with pytest.raises(
        FileFormatError,
        match=err(
            path, r"line 1 \(header\): column 'pose' \(mapped to 'point'\) is not in the file"
        ),
    ):
        read_measurements(path, AXES, columns={"point": "pose"})


def test_mapping_of_an_unknown_canonical_name_is_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z\n1,2,3,4,5\n")
    with pytest.raises(DataError, match=r"columns: 'q7' is not a column wirecal reads"):
        read_measurements(path, AXES, columns={"q7": "a"})


def test_robot_given_as_a_name_is_an_error(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z\n1,2,3,4,5\n")
    with pytest.raises(DataError, match=r"robot: expected a RobotModel or a list of axis names"):
        read_measurements(path, "ur5")


def test_bad_separator_and_decimal_arguments_are_errors(tmp_path):
    path = write(tmp_path, "q1,q2,x,y,z\n1,2,3,4,5\n")
    with pytest.raises(DataError, match=r"decimal: expected '\.' or ','"):
        read_measurements(path, AXES, decimal=";")
    with pytest.raises(DataError, match=r"sep: expected one character"):
        read_measurements(path, AXES, sep=",", decimal=",")


# -- column mappings for the CLI ---------------------------------------------------------
def test_column_mapping_text_is_parsed():
    assert parse_column_mapping(" q1 = shoulder_pan_joint, x=mx ,") == {
        "q1": "shoulder_pan_joint",
        "x": "mx",
    }


def test_column_mapping_text_errors_are_one_line():
    with pytest.raises(DataError, match=r"^columns: expected canonical=column pairs .* got 'q1'"):
        parse_column_mapping("q1")
    with pytest.raises(DataError, match=r"^columns: 'q1' is mapped twice"):
        parse_column_mapping("q1=a,q1=b")
    with pytest.raises(DataError, match=r"^columns: column 'a' is mapped to both 'q1' and 'q2'"):
        parse_column_mapping("q1=a,q2=a")


def test_column_mapping_is_loaded_from_yaml(tmp_path):
    path = write(tmp_path, "q1: shoulder_pan_joint\nx: measurement_x\nq2: 7\n", "cols.yaml")
    assert load_column_mapping(path) == {
        "q1": "shoulder_pan_joint",
        "x": "measurement_x",
        "q2": "7",
    }
    assert load_column_mapping("q1=a") == {"q1": "a"}


def test_column_mapping_yaml_errors_name_the_file(tmp_path):
    path = write(tmp_path, "- q1\n", "cols.yaml")
    with pytest.raises(FileFormatError, match=err(path, "expected a mapping")):
        load_column_mapping(path)
    path = write(tmp_path, "q1: [a]\n", "cols2.yml")
    with pytest.raises(FileFormatError, match=err(path, r"field 'q1': expected a column name")):
        load_column_mapping(path)
    with pytest.raises(FileFormatError, match="file not found"):
        load_column_mapping(tmp_path / "missing.yaml")


def test_messages_name_the_file_line_counting_comments_blank_rows_and_the_header(tmp_path):
    # issue 13.7: line 1 and 2 comments, line 3 blank, line 4 header, line 5 data,
    # line 6 a comment row, line 7 blank, line 8 the bad cell
    text = "# length_unit: mm\n# angle_unit: deg\n\nq1,q2,x,y,z\n1,2,3,4,5\n# note\n\n1,abc,3,4,5\n"
    path = write(tmp_path, text)
    with pytest.raises(FileFormatError, match=err(path, r"line 8, column 'q2': expected a number")):
        read_measurements(path, AXES)
    good = write(tmp_path, text.replace("abc", "2"), "good.csv")
    assert read_measurements(good, AXES).rows.tolist() == [5, 8]
    header = write(tmp_path, "# length_unit: mm\n\nq1,q1,x,y,z\n1,2,3,4,5\n", "dup.csv")
    with pytest.raises(FileFormatError, match=err(header, r"line 3 \(header\): column 'q1'")):
        read_measurements(header, AXES)


def test_a_wire_only_file_needs_no_angle_unit_and_averages(tmp_path):
    # issue 13.1: locate on a wire-only file asked for an angle unit, then crashed
    path = write(tmp_path, "# length_unit: mm\nw1,w2,point\n1000,2000,a\n1002,2002,a\n")
    d = _read_measurements(path, [], ["w1", "w2"])
    merged = d.averaged()
    assert merged.q.shape == (1, 0)
    np.testing.assert_allclose(merged.readings, [[1.001, 2.001]], rtol=1e-15)
