"""The hand-written bad YAML files of ``tests/data/bad/yaml/`` (issue 13.2, 13.3): each is
refused by its loader with one line that starts with the file, names the line and column of
the fault, and says what is wrong; the CLI turns that into exit 2 without a traceback.

The expected position is not written down as numbers: it is found in the file itself, as the
place of a ``needle`` (the offending text), so the test checks the reader against the file.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from wirecal._errors import FileFormatError
from wirecal.cli import main
from wirecal.io import load_column_mapping, load_rig, load_robot

BAD = Path(__file__).resolve().parents[2] / "data" / "bad" / "yaml"

# file: (needle, which occurrence (0 first, -1 last), check the column too, message pattern)
CASES: dict[str, tuple[str, int, bool, str]] = {
    # 13.2: duplicate keys, unknown keys at every level, units
    "robot-duplicate-key.yaml": ("a: -999", 0, True, r"duplicate key 'a' \(-999 here, -425\.0"),
    "robot-two-length-units.yaml": (
        "length_unit",
        -1,
        True,
        r"duplicate key 'length_unit' \(m here, mm",
    ),
    "robot-typo-limts.yaml": ("limts", 0, True, r"'axes\[2\]\.limts'.*did you mean 'limits'"),
    "robot-typo-alhpa.yaml": ("alhpa", 0, True, r"'joints\[4\]\.alhpa'.*did you mean 'alpha'"),
    "robot-unknown-top-key.yaml": ("tcp", 0, True, r"unknown field 'tcp'; expected one of name,"),
    "robot-coupling-unknown-axis.yaml": ("q7", 0, True, r"unknown axis 'q7'; expected one of q1"),
    "robot-unknown-unit.yaml": ("millimetres", 0, True, r"expected 'mm' or 'm'.*\(write 'mm'\)"),
    "robot-unknown-unit-inch.yaml": ("inch", 0, True, r"got 'inch'; .*convert"),
    "robot-check-units-not-bool.yaml": ("maybe", 0, True, r"expected true or false"),
    "robot-metres-under-mm.yaml": (
        "joints",
        0,
        True,
        r"look like metres \(largest \|a\|, \|d\| is 0\.425\), but the file declares "
        r"length_unit: mm; .*'check_units: false'",
    ),
    "robot-mm-under-m.yaml": ("joints", 0, True, r"look like millimetres.*length_unit: m;"),
    "robot-radians-under-deg.yaml": ("joints", 0, True, r"alpha values look like radians"),
    "robot-degrees-under-rad.yaml": ("joints", 0, True, r"look like degrees.*is 90\)"),
    "robot-limits-radians-under-deg.yaml": ("axes", 0, True, r"limits look like radians"),
    "rig-typo-pulley-radus.yaml": ("pulley_radus", 0, True, r"did you mean 'pulley_radius'"),
    "rig-typo-noise-sgima.yaml": ("sgima", 0, True, r"'noise\.sgima'.*did you mean 'sigma'"),
    "rig-duplicate-key.yaml": ("anchor: [-1200", 0, True, r"duplicate key 'anchor'"),
    "rig-metres-under-mm.yaml": ("wires", 0, True, r"look like metres"),
    "rig-mm-under-m.yaml": ("wires", 0, True, r"look like millimetres.*5000"),
    "columns-duplicate-key.yaml": ("q1", -1, True, r"duplicate key 'q1'"),
    # 13.3: hostile or huge
    "robot-billion-laughs.yaml": ("l4:", 0, False, r"expands to more than 20000 values"),
    "rig-billion-laughs.yaml": ("l4:", 0, False, r"expands to more than 20000 values"),
    "robot-recursive-alias.yaml": ("*loop", 0, True, r"alias \*loop refers to a list"),
    "robot-deep-nesting.yaml": ("[" * 69 + "]", 0, True, r"nesting deeper than 32 levels"),
    "robot-huge-integer.yaml": ("-4444", 0, True, r"integer of 400 digits"),
    "columns-huge-integer.yaml": ("7777", 0, True, r"integer of 400 digits"),
    "robot-huge-float.yaml": ("1e400", 0, True, r"1e400 is too large for a float"),
    "robot-leading-zero.yaml": ("-0425", 0, True, r"leading zero.*octal"),
    "robot-binary-tag.yaml": ("!!binary", 0, True, r"tag !!binary is not read"),
    "robot-python-tag.yaml": ("!!python", 0, True, r"tag !!python/object/apply:os\.system"),
    "robot-latin1.yaml": ("\xe9", 0, True, r"not UTF-8 text \(byte 0xe9\)"),
    "robot-nul-byte.yaml": ("\0", 0, True, r"a NUL byte is not allowed"),
}


def _loader(name: str):
    if name.startswith("robot-"):
        return load_robot
    if name.startswith("rig-"):
        return load_rig
    return load_column_mapping


def _position(path: Path, needle: str, which: int) -> tuple[int, int]:
    text = path.read_bytes().decode("latin-1")  # byte-for-char: ASCII files plus one Latin-1
    starts = [  # not in the comment lines that say what is wrong
        m.start()
        for m in re.finditer(re.escape(needle), text)
        if not text[text.rfind("\n", 0, m.start()) + 1 :].startswith("#")
    ]
    assert starts, f"{needle!r} not in {path.name}"
    at = starts[which]
    line = text.count("\n", 0, at) + 1
    return line, at - (text.rfind("\n", 0, at) + 1) + 1


def test_every_file_of_the_corpus_has_a_case() -> None:
    assert sorted(p.name for p in BAD.glob("*.yaml")) == sorted(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_bad_file_is_refused_with_file_line_and_column(name: str) -> None:
    needle, which, with_column, pattern = CASES[name]
    path = BAD / name
    line, column = _position(path, needle, which)
    with pytest.raises(FileFormatError) as info:
        _loader(name)(path)
    message = str(info.value)
    assert "\n" not in message
    where = f"line {line}, column {column}:" if with_column else f"line {line}, column "
    assert message.startswith(f"{path}: {where}"), message
    assert re.search(pattern, message), message


@pytest.mark.parametrize(
    "name",
    [
        "robot-duplicate-key.yaml",
        "robot-typo-limts.yaml",
        "robot-billion-laughs.yaml",
        "robot-metres-under-mm.yaml",
        "robot-latin1.yaml",
    ],
)
def test_cli_refuses_the_robot_file_with_exit_2_and_one_line(name: str, capsys) -> None:
    path = BAD / name
    assert main(["show", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: line ") and err.count("\n") == 1
    assert "Traceback" not in err


@pytest.mark.parametrize("name", ["rig-typo-pulley-radus.yaml", "rig-billion-laughs.yaml"])
def test_cli_refuses_the_rig_file_with_exit_2_and_one_line(name: str, tmp_path, capsys) -> None:
    data = tmp_path / "data.csv"
    data.write_text("# length_unit: mm, angle_unit: deg\nq1,q2,q3,q4,w1,w2,w3\n0,0,0,0,1,1,1\n")
    path = BAD / name
    assert main(["calibrate", "se4300", str(data), "--model", "wire", "--rig", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: line ") and err.count("\n") == 1
