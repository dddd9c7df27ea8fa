"""The robot file's ``error_terms`` key (issue 11 item 3): joint error terms enabled from a
file, written back with their values by a calibrated robot, and refused with a one-line
error naming the file, line and field when wrong."""

from __future__ import annotations

import pytest

from wirecal._errors import FileFormatError
from wirecal.io import dump_robot, load_robot

HEAD = """name: two-link
convention: dh
length_unit: mm
angle_unit: deg
joints:
  - {name: shoulder, a: 400, d: 0, alpha: 0, theta: 0}
  - {name: elbow, a: 300, d: 0, alpha: 0, theta: 0}
"""


def _write(tmp_path, text: str):
    path = tmp_path / "robot.yaml"
    path.write_text(HEAD + text)
    return path


def test_terms_from_a_file_by_chain_position_or_joint_name(tmp_path) -> None:
    robot = load_robot(_write(tmp_path, "error_terms:\n  j1: [scale]\n  elbow: {scale: 2.5e-4}\n"))
    assert robot.terms == (("j1.scale", 0.0), ("j2.scale", 2.5e-4))  # dimensionless: as written


def test_a_calibrated_robot_file_keeps_the_identified_terms(tmp_path) -> None:
    robot = load_robot(_write(tmp_path, "")).with_terms({"j2": {"scale": {"scale": -1.25e-4}}})
    text = dump_robot(robot)
    assert "error_terms:" in text
    path = tmp_path / "again.yaml"
    path.write_text(text)
    again = load_robot(path)
    assert again.terms == (("j2.scale", -1.25e-4),)
    assert again == robot
    # a file in metres and radians writes the same dimensionless value
    assert "-0.000125" in dump_robot(robot, "m", "rad")


def test_tolerances_may_name_a_term_parameter(tmp_path) -> None:
    text = "error_terms: {j2: [scale]}\ntolerances: {j2.scale: 0.0002, j2.a: 2}\n"
    robot = load_robot(_write(tmp_path, text))
    assert dict(robot.tolerances) == {"j2.scale": 2e-4, "j2.a": 2e-3}  # scale SI, a in mm
    path = tmp_path / "again.yaml"
    path.write_text(dump_robot(robot))
    assert dict(load_robot(path).tolerances) == dict(robot.tolerances)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "error_terms:\n  j3: [scale]\n",
            r"line 9, column 3: field 'error_terms'.*unknown joint 'j3'",
        ),
        ("error_terms:\n  j2: [gear]\n", r"field 'error_terms'.*unknown term 'gear'; known: scale"),
        (
            "error_terms:\n  j2: {scale: big}\n",
            r"term 'scale' takes a number or values for \['scale'\], got 'big'",
        ),
        ("error_terms: [scale]\n", r"field 'error_terms'.*expected a mapping"),
    ],
)
def test_bad_error_terms_are_one_line_errors(tmp_path, text: str, message: str) -> None:
    path = _write(tmp_path, text)
    with pytest.raises(FileFormatError, match=message) as info:
        load_robot(path)
    assert "\n" not in str(info.value) and str(path) in str(info.value)


@pytest.mark.parametrize("value", ["5.0", "-1.0", "0.2"])
def test_an_implausible_scale_is_refused_with_file_and_key(tmp_path, value: str) -> None:
    # found by the review: scale 5 (or -1, which freezes the joint) was accepted
    path = _write(tmp_path, f"error_terms:\n  j2: {{scale: {value}}}\n")
    with pytest.raises(FileFormatError, match=r"field 'error_terms'.*not a plausible scale"):
        load_robot(path)
    assert load_robot(_write(tmp_path, "error_terms:\n  j2: {scale: 0.01}\n")).terms == (
        ("j2.scale", 0.01),
    )
