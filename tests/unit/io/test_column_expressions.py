"""``--columns`` expressions (issue 13.1): names and simple arithmetic of columns, parsed by
wirecal's own parser (never ``eval``), evaluated on the file's columns; the expected values
are the same arithmetic written out here in Python."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wirecal._errors import DataError, FileFormatError
from wirecal.io import (
    load_column_mapping,
    parse_column_mapping,
    parse_expression,
    read_measurements,
)


def columns(**cols):
    return lambda name: np.asarray(cols[name], dtype=float)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("a - b", 10.0 - 4.0),
        ("a-b*2", 10.0 - 4.0 * 2),  # * before -
        ("(a - b) * 2", (10.0 - 4.0) * 2),
        ("-a + b", -10.0 + 4.0),
        ("--a", 10.0),
        ("a / b / 2", 10.0 / 4.0 / 2),  # left to right
        ("a - b - 1", 10.0 - 4.0 - 1),
        ("a % 3", 10.0 % 3),
        ("-a % 3", -10.0 % 3),  # as Python: the sign of the divisor
        ("a * 1e-3 + .5", 10.0 * 1e-3 + 0.5),
        ("`odd name (mm)` + 1", 7.0 + 1),
        ('"odd name (mm)" * a', 7.0 * 10.0),
        ("2 * (a + (b - 1) * 3)", 2 * (10.0 + (4.0 - 1) * 3)),
    ],
)
def test_expressions_follow_the_usual_precedence(text, expected):
    e = parse_expression(text)
    got = e.evaluate(columns(a=[10.0], b=[4.0], **{"odd name (mm)": [7.0]}))
    assert got.tolist() == [expected]


@pytest.mark.parametrize(
    "text",
    [
        "a -",
        "(a - b",
        "a b",
        "a ** 2",
        "__import__('os').system('true')",
        "a; b",
        "",
        "1 +* 2",
        "a)",
        "``",
    ],
)
def test_anything_else_is_a_one_line_error_and_never_run(text):
    with pytest.raises(DataError) as info:
        parse_expression(text, "--columns: x")
    assert "\n" not in str(info.value) and str(info.value).startswith("--columns: x: ")


def test_deep_nesting_is_refused_without_a_recursion_error():
    with pytest.raises(DataError, match="nested deeper"):
        parse_expression("(" * 200 + "a" + ")" * 200)
    with pytest.raises(DataError, match="nested deeper"):
        parse_expression("-" * 200 + "a")


def test_a_mapping_keeps_commas_inside_quotes_and_checks_each_expression():
    m = parse_column_mapping('q1=joint_1, x=x_t - x_dif, y="y, measured" * 2')
    assert m == {"q1": "joint_1", "x": "x_t - x_dif", "y": '"y, measured" * 2'}
    with pytest.raises(DataError, match=r"^columns: z: unexpected end"):
        parse_column_mapping("z=z_t -")


def write(tmp_path: Path, text: str, name: str = "m.csv") -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


TRACKER = (
    "# length_unit: mm, angle_unit: deg\n"
    "step,j1,j2,x_t,x_dif,y_t,y_dif,z_t,z_dif,note\n"
    "0,10,20,1000,1.5,200,-0.5,300,0.25,a\n"
    "1,11,21,1001,2.5,201,0.5,301,-0.25,b\n"
    "2,12,22,1002,-1.5,202,0,302,0,c\n"
)
MAPPING = "q1=j1,q2=j2,x=x_t-x_dif,y=y_t-y_dif,z=z_t-z_dif,point=step,validation=step % 2"


def test_a_real_file_reads_with_expressions_and_lists_the_unused_columns(tmp_path):
    path = write(tmp_path, TRACKER)
    d = read_measurements(path, ["q1", "q2"], columns=parse_column_mapping(MAPPING))
    measured_mm = np.array(
        [
            [1000 - 1.5, 200 + 0.5, 300 - 0.25],
            [1001 - 2.5, 201 - 0.5, 301 + 0.25],
            [1002 + 1.5, 202 - 0.0, 302 - 0.0],
        ]
    )
    np.testing.assert_allclose(d.points, measured_mm / 1000, rtol=1e-15)
    assert d.point_ids.tolist() == [0, 1, 2]
    assert d.split.tolist() == ["calibration", "validation", "calibration"]
    assert d.ignored_columns == ("note",)
    assert d.rows.tolist() == [3, 4, 5]


def test_the_same_mapping_from_a_yaml_file(tmp_path):
    path = write(tmp_path, TRACKER)
    yaml_text = "".join(f"{k}: '{v}'\n" for k, v in parse_column_mapping(MAPPING).items())
    spec = write(tmp_path, yaml_text, "cols.yaml")
    a = read_measurements(path, ["q1", "q2"], columns=load_column_mapping(spec))
    b = read_measurements(path, ["q1", "q2"], columns=parse_column_mapping(MAPPING))
    np.testing.assert_array_equal(a.points, b.points)
    assert a.split.tolist() == b.split.tolist()


def test_a_bad_expression_in_a_yaml_mapping_names_the_file_and_field(tmp_path):
    spec = write(tmp_path, "x: x_t -\n", "cols.yaml")
    with pytest.raises(FileFormatError, match=r"cols\.yaml: field 'x': unexpected end"):
        load_column_mapping(spec)


def test_an_operand_missing_from_the_file_names_it(tmp_path):
    path = write(tmp_path, TRACKER)
    with pytest.raises(
        FileFormatError, match=r"line 2 \(header\): column 'x_meas' \(mapped to 'x'\) is not in"
    ):
        read_measurements(path, ["j1", "j2"], columns={"x": "x_t - x_meas"})


def test_an_expression_that_divides_by_zero_names_the_line(tmp_path):
    path = write(tmp_path, TRACKER)
    cols = {"q1": "j1", "q2": "j2", "x": "x_t / y_dif", "y": "y_t", "z": "z_t"}
    with pytest.raises(
        FileFormatError, match=r"m\.csv: line 5: column 'x_t / y_dif' \(for 'x'\): the expression"
    ):
        read_measurements(path, ["q1", "q2"], columns=cols)


def test_validation_and_a_split_column_together_are_refused(tmp_path):
    path = write(tmp_path, "# length_unit: mm, angle_unit: deg\nq1,x,y,z,split\n1,2,3,4,\n")
    with pytest.raises(FileFormatError, match=r"give either a 'split' column or a 'validation'"):
        read_measurements(path, ["q1"], columns={"validation": "q1 - 1"})


@pytest.mark.parametrize("constant", ["5", "1e400", "-(2*3)"])
def test_a_mapping_to_a_constant_is_refused(tmp_path, constant):
    # found by review: x=1e400 raised IndexError (traceback), x=5 was read as a column of 5s
    from wirecal.io import load_robot, read_measurements

    f = tmp_path / "c.csv"
    f.write_text(
        "# length_unit: mm, angle_unit: deg\nq1,q2,q3,q4,x_t,y,z\n"
        "0,0,0,0,1400,0,90\n10,5,5,0,1390,240,95\n",
        encoding="utf-8",
    )
    with pytest.raises(DataError, match="names no column of the file"):
        read_measurements(f, load_robot("se4300"), columns={"x": constant})
