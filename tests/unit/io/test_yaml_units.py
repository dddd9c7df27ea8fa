"""Units in robot and rig files (issue 13.2): unit names, two declarations that disagree,
and values implausible for the declared unit — refused with a hint, unless the file says
``check_units: false``; files wirecal writes from a model always read back."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from wirecal._errors import FileFormatError
from wirecal.io import dump_robot, load_rig, load_robot, robot_from_dict, save_rig, save_robot
from wirecal.kinematics import Axis, Joint, RobotModel
from wirecal.measurement import rig_nwire

# the UR5 of Universal Robots' DH table, in mm and degrees
UR5 = """\
name: ur5
convention: dh
length_unit: {lu}
angle_unit: {au}
{extra}joints:
  - {{name: base, a: 0, d: {d1}, alpha: {a90}, theta: 0}}
  - {{name: shoulder, a: {a2}, d: 0, alpha: 0, theta: 0}}
  - {{name: elbow, a: {a3}, d: 0, alpha: 0, theta: 0}}
  - {{name: wrist1, a: 0, d: {d4}, alpha: {a90}, theta: 0}}
  - {{name: wrist2, a: 0, d: {d5}, alpha: -{a90}, theta: 0}}
  - {{name: wrist3, a: 0, d: {d6}, alpha: 0, theta: 0}}
axes:
  - {{name: q1, limits: [-{lim}, {lim}]}}
  - {{name: q2}}
  - {{name: q3}}
  - {{name: q4}}
  - {{name: q5}}
  - {{name: q6}}
"""
MM = {"d1": 89.159, "a2": -425.0, "a3": -392.25, "d4": 109.15, "d5": 94.65, "d6": 82.3}
M = {k: v / 1000 for k, v in MM.items()}
DEG = {"a90": 90, "lim": 360}
RAD = {"a90": math.pi / 2, "lim": 2 * math.pi}


def _ur5(tmp_path: Path, lu: str, au: str, lengths: dict, angles: dict, extra: str = "") -> Path:
    path = tmp_path / "ur5.yaml"
    path.write_text(UR5.format(lu=lu, au=au, extra=extra, **lengths, **angles), encoding="utf-8")
    return path


@pytest.mark.parametrize(("lu", "lengths"), [("mm", MM), ("m", M)])
@pytest.mark.parametrize(("au", "angles"), [("deg", DEG), ("rad", RAD)])
def test_the_same_robot_in_any_declared_units_loads_to_the_same_model(
    tmp_path, lu, lengths, au, angles
):
    robot = load_robot(_ur5(tmp_path, lu, au, lengths, angles))
    assert robot.joints[1].a == pytest.approx(-0.425, abs=1e-12)  # m
    assert robot.joints[0].alpha == pytest.approx(math.pi / 2, abs=1e-12)  # rad
    assert robot.axes[0].limits == pytest.approx((-2 * math.pi, 2 * math.pi))


def test_metres_under_mm_is_refused_with_a_hint(tmp_path):
    path = _ur5(tmp_path, "mm", "deg", M, DEG)
    with pytest.raises(FileFormatError) as info:
        load_robot(path)
    message = str(info.value)
    assert message.startswith(f"{path}: line 5, column 1: field 'joints': the link lengths ")
    assert "look like metres (largest |a|, |d| is 0.425)" in message
    assert "declares length_unit: mm" in message and "check_units: false" in message


def test_mm_under_metres_is_refused(tmp_path):
    with pytest.raises(FileFormatError, match=r"look like millimetres \(largest .* is 425\)"):
        load_robot(_ur5(tmp_path, "m", "deg", MM, DEG))


def test_radians_under_deg_is_refused(tmp_path):
    with pytest.raises(FileFormatError, match=r"alpha values look like radians"):
        load_robot(_ur5(tmp_path, "mm", "deg", MM, RAD))


def test_degrees_under_rad_is_refused(tmp_path):
    with pytest.raises(FileFormatError, match=r"look like degrees \(largest .* is 90\)"):
        load_robot(_ur5(tmp_path, "mm", "rad", MM, DEG))


def test_axis_limits_in_radians_under_deg_are_refused(tmp_path):
    """Joint table right in degrees, but limits ±3.1416 (π): a robot whose every axis moves
    ±3° is not plausible."""
    path = _ur5(tmp_path, "mm", "deg", MM, {"a90": 90, "lim": 3.1416})
    with pytest.raises(FileFormatError, match=r"line 12, column 1: field 'axes': the axis limits"):
        load_robot(path)


def test_small_genuine_angles_under_deg_are_not_mistaken_for_radians(tmp_path):
    """Alphas of 2° and limits of ±170° are plausible degrees."""
    robot = load_robot(_ur5(tmp_path, "mm", "deg", MM, {"a90": 2, "lim": 170}))
    assert robot.joints[0].alpha == pytest.approx(math.radians(2))


def test_check_units_false_is_the_documented_override(tmp_path):
    path = _ur5(tmp_path, "mm", "deg", M, DEG, extra="check_units: false\n")
    assert load_robot(path).joints[1].a == pytest.approx(-0.000425)


def test_two_declarations_of_the_length_unit_are_refused(tmp_path):
    path = _ur5(tmp_path, "mm", "deg", MM, DEG, extra="length_unit: m\n")
    with pytest.raises(FileFormatError) as info:
        load_robot(path)
    assert str(info.value).startswith(
        f"{path}: line 5, column 1: duplicate key 'length_unit' (m here, mm first at line 3"
    )


@pytest.mark.parametrize(
    ("unit", "hint"),
    [
        ("millimetres", "(write 'mm')"),
        ("MM", "(write 'mm')"),
        ("Meter", "(write 'm')"),
        ("inch", "convert the file's values to mm"),
    ],
)
def test_unknown_length_unit_names_get_a_hint(tmp_path, unit, hint):
    path = _ur5(tmp_path, unit, "deg", MM, DEG)
    with pytest.raises(FileFormatError) as info:
        load_robot(path)
    message = str(info.value)
    assert message.startswith(f"{path}: line 3, column 14: field 'length_unit': expected 'mm'")
    assert hint in message


def test_unknown_angle_unit_gets_a_hint(tmp_path):
    with pytest.raises(FileFormatError, match=r"field 'angle_unit': .*'degrees' \(write 'deg'\)"):
        load_robot(_ur5(tmp_path, "mm", "degrees", MM, DEG))


def test_a_tiny_robot_written_by_wirecal_reads_back(tmp_path):
    """A model with 3 mm links is implausible in a hand-written mm file, but the writer knows
    its units are right: it marks the file ``check_units: false``."""
    tiny = RobotModel(
        name="tiny",
        convention="dh",
        joints=(Joint("j1", a=0.003, d=0.001, alpha=0.0, theta=0.0),),
        axes=(Axis("q1"),),
    )
    path = tmp_path / "tiny.yaml"
    save_robot(tiny, path)
    assert "check_units: false" in path.read_text()
    assert load_robot(path) == tiny
    ur5 = load_robot("ur5")
    assert "check_units" not in dump_robot(ur5)


def test_rig_in_metres_under_mm_is_refused_and_override_works(tmp_path):
    text = (
        "name: r\nlength_unit: mm\nangle_unit: deg\nplacement: [1.6, 0, -1.3, 0, 0, 0]\n"
        "range: [0, 5]\nwires:\n"
        "  - {name: w1, anchor: [-1, 0, 0], axis: [-1, 0, 0], pulley_radius: 0.015}\n"
    )
    path = tmp_path / "rig.yaml"
    path.write_text(text)
    with pytest.raises(FileFormatError, match=r"line 6, column 1: field 'wires': the lengths look"):
        load_rig(path)
    path.write_text(text + "check_units: false\n")
    assert load_rig(path).wires[0].anchor == pytest.approx((-0.001, 0.0, 0.0))


def test_rig_in_mm_under_metres_is_refused(tmp_path):
    path = tmp_path / "rig.yaml"
    path.write_text(
        "name: r\nlength_unit: m\nangle_unit: deg\nplacement: [1600, 0, -1300, 0, 0, 0]\n"
        "wires:\n  - {name: w1, anchor: [-1000, 0, 0], axis: [-1, 0, 0], pulley_radius: 15}\n"
    )
    with pytest.raises(FileFormatError, match=r"look like millimetres .* is 1600\)"):
        load_rig(path)


def test_rig_placement_angles_in_degrees_under_rad_are_refused(tmp_path):
    path = tmp_path / "rig.yaml"
    path.write_text(
        "name: r\nlength_unit: mm\nangle_unit: rad\nplacement: [1600, 0, -1300, 0, 0, 90]\n"
        "wires:\n  - {name: w1, anchor: [-1000, 0, 0], axis: [-1, 0, 0], pulley_radius: 15}\n"
    )
    with pytest.raises(FileFormatError, match=r"field 'placement': the placement angles look"):
        load_rig(path)


def test_a_small_rig_written_by_wirecal_reads_back(tmp_path):
    rig = rig_nwire([[0.002, 0, 0]], [[1.0, 0, 0]], [0.001], name="small")
    path = tmp_path / "small.yaml"
    save_rig(rig, path)
    back = load_rig(path)
    np.testing.assert_allclose(back.parameter_values(), rig.parameter_values(), atol=1e-15)


def test_plain_dict_robots_are_checked_too():
    data = {
        "length_unit": "mm",
        "angle_unit": "deg",
        "convention": "dh",
        "joints": [{"a": 0.4, "d": 0.1, "alpha": 90, "theta": 0}],
    }
    with pytest.raises(FileFormatError, match=r"^x\.yaml: field 'joints': the link lengths"):
        robot_from_dict(data, "x.yaml")
