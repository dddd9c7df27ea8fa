"""YAML files as wirecal reads them (issue 13.2, 13.3): duplicate and unknown keys, and
hostile or huge files refused in bounded memory and time, while ordinary YAML (anchors used
modestly, merge keys, free-form metadata, BOMs, ``.inf`` limits) keeps working."""

from __future__ import annotations

import math
import resource
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

import pytest

from wirecal._errors import FileFormatError
from wirecal.io import _parse, load_robot, read_yaml, read_yaml_marked, robot_from_dict, save_robot

BAD = Path(__file__).resolve().parents[2] / "data" / "bad" / "yaml"

ROBOT = """\
name: two-link
convention: dh
length_unit: mm
angle_unit: deg
joints:
  - {name: shoulder, a: 300, d: 0, alpha: 0, theta: 0}
  - {name: elbow, a: 250, d: 0, alpha: 0, theta: 0}
axes:
  - {name: q1, limits: [-170, 170]}
  - {name: q2, limits: [-120, 120]}
"""


@pytest.fixture(autouse=True, params=["libyaml", "python"])
def parser(request, monkeypatch):
    """Every test runs with libyaml's parser (when PyYAML has it) and the pure-Python one."""
    if request.param == "libyaml" and _parse._CParser is None:
        pytest.skip("PyYAML built without libyaml")
    monkeypatch.setattr(_parse, "FAST", request.param == "libyaml")
    return request.param


def _write(tmp_path: Path, text: str | bytes, name: str = "f.yaml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def _refused(path: Path, pattern: str) -> str:
    with pytest.raises(FileFormatError, match=pattern) as info:
        read_yaml(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and "\n" not in message
    return message


# -- 13.2 duplicate keys ------------------------------------------------------------------
def test_a_key_given_twice_in_one_mapping_is_refused_not_the_last_taken(tmp_path):
    path = _write(tmp_path, "joint:\n  a: -425\n  d: 0\n  a: -999\n")
    message = _refused(path, r"duplicate key 'a'")
    assert message.startswith(f"{path}: line 4, column 3: duplicate key 'a' (-999 here, -425 ")
    assert "first at line 2, column 3" in message


def test_the_same_key_in_two_mappings_is_fine(tmp_path):
    path = _write(tmp_path, "- {a: 1}\n- {a: 2}\n")
    assert read_yaml(path) == [{"a": 1}, {"a": 2}]


def test_keys_that_are_the_same_value_written_differently_are_duplicates(tmp_path):
    _refused(_write(tmp_path, "{'a': 1, a: 2}\n"), r"line 1, column 10: duplicate key 'a'")


def test_merge_keys_may_be_overridden_once(tmp_path):
    """``<<: *base`` then ``x: 3``: the explicit key overrides the merged one (not a
    duplicate); the same explicit key twice still is."""
    path = _write(tmp_path, "base: &b {x: 1, y: 2}\nder:\n  <<: *b\n  x: 3\n")
    assert read_yaml(path)["der"] == {"x": 3, "y": 2}
    _refused(_write(tmp_path, "der:\n  <<: {x: 1}\n  x: 3\n  x: 4\n"), r"line 4, column 3")


# -- 13.2 unknown keys --------------------------------------------------------------------
@pytest.mark.parametrize(
    ("old", "new", "field", "suggestion"),
    [
        ("{name: q2, limits:", "{name: q2, limts:", "axes[1].limts", "limits"),
        ("elbow, a: 250, d: 0,", "elbow, a: 250, dd: 0,", "joints[1].dd", "d"),
        ("convention: dh", "conventoin: dh", "conventoin", "convention"),
    ],
)
def test_unknown_key_at_any_level_names_key_place_and_the_closest_allowed(
    tmp_path, old, new, field, suggestion
):
    text = ROBOT.replace(old, new)
    path = _write(tmp_path, text)
    line = next(k for k, s in enumerate(text.splitlines(), 1) if new in s)
    column = text.splitlines()[line - 1].index(new.split(", ")[-1].split(":")[0].lstrip("{")) + 1
    with pytest.raises(FileFormatError) as info:
        load_robot(path)
    message = str(info.value)
    assert message.startswith(f"{path}: line {line}, column {column}: field '{field}': unknown")
    assert f"(did you mean '{suggestion}'?)" in message and "expected one of" in message


def test_free_form_metadata_keeps_any_keys_and_round_trips(tmp_path):
    """``notes``, ``assumed`` and ``identification`` (with the ``plausibility`` block a
    calibrated robot file carries) are free-form by design: not checked, kept as written."""
    robot = load_robot(_write(tmp_path, ROBOT))
    meta = {
        "notes": "any text",
        "assumed": {"whatever": [1, 2]},
        "identification": {
            "method": "position (trf, loss linear)",
            "plausibility": {
                "ok": False,
                "flags": [{"name": "j2.a", "unit": "mm", "change": 12.5, "tolerance": 5.0}],
                "summary": "one parameter moved more than its tolerance",
            },
        },
    }
    path = tmp_path / "calibrated.yaml"
    save_robot(robot.replace(metadata=meta), path)
    assert load_robot(path).metadata == meta


def test_dates_in_metadata_stay_text(tmp_path):
    """YAML 1.1 would make ``2026-12-16`` a date object, which no JSON result can hold."""
    robot = load_robot(_write(tmp_path, ROBOT + "notes: 2026-12-16\n"))
    assert robot.metadata["notes"] == "2026-12-16"


# -- numbers ------------------------------------------------------------------------------
def test_numbers_as_an_engineer_writes_them(tmp_path):
    path = _write(tmp_path, "a: 1e3\nb: -2.5E-3\nc: 0\nd: 1_000\ne: .5\nf: 0.0\ng: 0x10\n")
    assert read_yaml(path) == {
        "a": 1000.0,
        "b": -0.0025,
        "c": 0,
        "d": 1000,
        "e": 0.5,
        "f": 0.0,
        "g": 16,
    }


def test_infinite_axis_limit_written_as_inf_is_kept(tmp_path):
    text = ROBOT.replace("[-170, 170]", "[-.inf, 170]")
    assert load_robot(_write(tmp_path, text)).axes[0].limits == (-math.inf, 170 * math.pi / 180)


def test_integer_digits_limit(tmp_path):
    assert read_yaml(_write(tmp_path, f"a: {'9' * 20}\n")) == {"a": int("9" * 20)}
    _refused(_write(tmp_path, f"a: {'9' * 21}\n"), r"line 1, column 4: integer of 21 digits")


def test_a_400_digit_number_is_refused_quickly(tmp_path):
    start = time.perf_counter()
    _refused(_write(tmp_path, f"a: -{'4' * 400}\n"), "integer of 400 digits")
    _refused(_write(tmp_path, f"a: {'4' * 400}.5\n"), "more than 400 characters|too large")
    assert time.perf_counter() - start < 1.0


def test_float_overflow_is_refused(tmp_path):
    _refused(_write(tmp_path, "a: [1, -1e400]\n"), r"line 1, column 8: number -1e400 is too large")


def test_leading_zero_is_not_read_as_octal(tmp_path):
    """YAML 1.1 reads ``-0425`` as -277 (octal): refused instead of a wrong link length."""
    _refused(_write(tmp_path, "a: -0425\n"), r"leading zero .* write 425")


# -- 13.3 aliases, depth ------------------------------------------------------------------
def test_modest_anchors_and_aliases_still_work(tmp_path):
    text = ROBOT.replace("limits: [-170, 170]", "limits: &lim [-170, 170]").replace(
        "limits: [-120, 120]", "limits: *lim"
    )
    robot = load_robot(_write(tmp_path, text))
    assert robot.axes[1].limits == robot.axes[0].limits


def test_alias_budget_counts_the_expanded_document(tmp_path, monkeypatch):
    """Budget 50 values: a list of 10 scalars (11 nodes) used 4 times is 11 + 4·11 plus the
    mapping and its keys: over 50; used 3 times it fits."""
    monkeypatch.setattr(_parse, "MAX_NODES", 50)
    head = "a: &a [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n"
    fits = head + "b: [*a, *a, *a]\n"  # 1 map + 2 keys + 11 + (1 + 33) = 48
    assert len(read_yaml(_write(tmp_path, fits))["b"]) == 3
    over = head + "b: [*a, *a, *a, *a]\n"  # 59
    _refused(_write(tmp_path, over), r"line 2, column 17: the document expands to more than 50")


def test_depth_limit(tmp_path):
    ok = "[" * 32 + "]" * 32 + "\n"
    assert read_yaml(_write(tmp_path, ok)) is not None
    deep = "[" * 33 + "]" * 33 + "\n"
    _refused(_write(tmp_path, deep), r"line 1, column 33: nesting deeper than 32")


def test_depth_through_aliases_counts(tmp_path, monkeypatch):
    """Expanded, ``c`` is 9 levels deep: the root mapping (1), c's two lists (2, 3), b's
    two (4, 5), a's three (6, 7, 8), the scalar (9)."""
    text = "a: &a [[[1]]]\nb: &b [[*a]]\nc: [[*b]]\n"
    monkeypatch.setattr(_parse, "MAX_DEPTH", 9)
    assert read_yaml(_write(tmp_path, text))["c"] == [[[[[[[1]]]]]]]
    monkeypatch.setattr(_parse, "MAX_DEPTH", 8)
    _refused(_write(tmp_path, text), r"line 3, column 6: nesting deeper than 8")


def test_billion_laughs_is_refused_in_bounded_memory_and_time():
    """The corpus file expands to 10^10 strings: refused with under 20 MB and 2 s."""
    path = BAD / "robot-billion-laughs.yaml"
    assert path.stat().st_size < 2000
    tracemalloc.start()
    start = time.perf_counter()
    try:
        with pytest.raises(FileFormatError, match="expands to more than"):
            load_robot(path)
        elapsed = time.perf_counter() - start
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20e6 and elapsed < 2.0, (peak, elapsed)


def test_billion_laughs_in_calibrate_exits_2_under_a_memory_limit(tmp_path):
    """The command that went to 3.7 GB: run with its address space capped at 1 GB."""
    data = tmp_path / "data.csv"
    data.write_text("# length_unit: mm, angle_unit: deg\nq1,q2,q3,q4,q5,q6,x,y,z\n")
    robot = BAD / "robot-billion-laughs.yaml"
    code = "import sys; from wirecal.cli import main; sys.exit(main(sys.argv[1:]))"

    def cap() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))

    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", code, "calibrate", str(robot), str(data)],
        capture_output=True,
        text=True,
        timeout=120,
        preexec_fn=cap,
        env={"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"},
    )
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.startswith(f"error: {robot}: line ") and proc.stderr.count("\n") == 1
    assert "expands to more than" in proc.stderr
    assert time.perf_counter() - start < 60


def test_a_mebibyte_of_values_is_refused_at_the_node_budget_in_bounded_time(tmp_path):
    """1 MiB of one-number list items is 262 144 values; reading stops at the item one over
    the budget (item n, on line n, is the n-th value counted; the list counts when it ends)."""
    path = _write(tmp_path, "- 1\n" * (1 << 18))
    assert path.stat().st_size == 1 << 20
    start = time.perf_counter()
    _refused(path, rf"line {_parse.MAX_NODES + 1}, column 3: the document expands to more than")
    assert time.perf_counter() - start < 30.0


def test_recursive_alias_is_refused(tmp_path):
    _refused(_write(tmp_path, "a: &x {b: *x}\n"), r"line 1, column 11: alias \*x refers")


# -- 13.3 bytes, size ---------------------------------------------------------------------
@pytest.mark.parametrize("encoding", ["utf-8-sig", "utf-16", "utf-32"])
def test_byte_order_marks_are_accepted(tmp_path, encoding):
    path = _write(tmp_path, ROBOT.encode(encoding))
    assert load_robot(path).axis_names == ("q1", "q2")


def test_undecodable_bytes_name_line_and_column(tmp_path):
    path = _write(tmp_path, b"a: 1\nnotes: Jos\xe9\n")
    _refused(path, r"line 2, column 11: not UTF-8 text \(byte 0xe9\); save the file as UTF-8")


@pytest.mark.parametrize(
    ("char", "what"), [("\0", "a NUL byte"), ("\x07", "control character U\\+0007")]
)
def test_control_characters_are_refused(tmp_path, char, what):
    _refused(_write(tmp_path, f"a: 1\nb: x{char}y\n"), f"line 2, column 5: {what} is not allowed")


def test_file_size_cap(tmp_path, monkeypatch):
    monkeypatch.setattr(_parse, "MAX_YAML_BYTES", 1000)
    text = "notes: " + "x" * 1000 + "\n"
    _refused(_write(tmp_path, text), r"file larger than 1000 bytes")
    assert read_yaml(_write(tmp_path, "notes: " + "x" * 900 + "\n"))["notes"] == "x" * 900


def test_default_size_cap_is_one_mebibyte_and_reads_nothing_beyond(tmp_path):
    path = _write(tmp_path, b"a: 1\n" + b"#" * (2 << 20))
    _refused(path, r"file larger than 1 MiB")


def test_empty_file_and_syntax_error(tmp_path):
    with pytest.raises(FileFormatError, match=r"top level: expected a mapping, the file is empty"):
        load_robot(_write(tmp_path, "# only a comment\n"))
    _refused(_write(tmp_path, "a: [1, 2\nb: 3\n"), r"line 2, column 2: invalid YAML: while parsing")


def test_marks_give_positions_of_keys_and_values(tmp_path):
    path = _write(tmp_path, "top:\n  - {a: 1, b: [2, 3]}\n")
    data, marks = read_yaml_marked(path)
    assert data == {"top": [{"a": 1, "b": [2, 3]}]}
    assert marks[("top",)][:2] == (1, 1)
    assert marks[("top", 0, "b")] == (2, 12, 2, 15)
    assert marks[("top", 0, "b", 1)][2:] == (2, 19)


def test_robot_from_a_plain_dict_still_names_the_field(tmp_path):
    with pytest.raises(FileFormatError, match=r"^r\.yaml: field 'joints\[0\]\.alhpa': unknown"):
        robot_from_dict(
            {
                "length_unit": "mm",
                "angle_unit": "deg",
                "convention": "dh",
                "joints": [{"a": 100, "d": 0, "alhpa": 0, "theta": 0}],
            },
            "r.yaml",
        )
