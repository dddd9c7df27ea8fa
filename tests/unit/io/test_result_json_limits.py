"""Result JSON as ``wirecal report`` reads it (issue 13.3): size, depth, huge integers,
NaN/Infinity, overflowing floats, duplicate keys and undecodable bytes are one-line errors
naming file, line and column; a result written by wirecal reads back."""

from __future__ import annotations

import json
import time

import pytest

from wirecal._errors import FileFormatError
from wirecal.cli import main
from wirecal.io import _parse, load_result_json, save_result_json

HEAD = '{"format": "wirecal-result/1", '


def _write(tmp_path, text: str | bytes):
    path = tmp_path / "result.json"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def _refused(path, pattern: str) -> str:
    with pytest.raises(FileFormatError, match=pattern) as info:
        load_result_json(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and "\n" not in message
    return message


def test_a_result_written_by_wirecal_reads_back(tmp_path):
    data = {"format": "wirecal-result/1", "n_poses": 3, "x": [1.5, None], "nested": {"a": [{}]}}
    path = tmp_path / "r.json"
    save_result_json(path, data)
    assert load_result_json(path) == data


def test_bom_is_accepted(tmp_path):
    path = _write(tmp_path, (HEAD + '"n": 1}').encode("utf-8-sig"))
    assert load_result_json(path)["n"] == 1


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity"])
def test_nan_and_infinity_are_refused_where_they_stand(tmp_path, literal):
    path = _write(tmp_path, HEAD + '\n "note": "NaN in text is fine",\n "x": [1, ' + literal + "]}")
    _refused(path, rf"line 3, column 11: {literal} is not a JSON number")


def test_overflowing_float_is_refused(tmp_path):
    _refused(
        _write(tmp_path, HEAD + '"x": 1e400}'), r"line 1, column 37: number 1e400 is too large"
    )


def test_400_digit_integer_is_refused_quickly(tmp_path):
    path = _write(tmp_path, HEAD + '"x": ' + "7" * 400 + "}")
    start = time.perf_counter()
    _refused(path, r"line 1, column 37: integer of 400 digits")
    assert time.perf_counter() - start < 1.0


def test_5000_digit_integer_is_not_a_traceback(tmp_path):
    """Python's own int() limit (4300 digits) would raise a bare ValueError."""
    _refused(_write(tmp_path, HEAD + '"x": ' + "7" * 5000 + "}"), r"integer of 5000 digits")


def test_duplicate_key_is_refused(tmp_path):
    _refused(_write(tmp_path, HEAD + '"n": 1, "n": 2}'), r"duplicate key 'n'")


def test_depth_limit(tmp_path):
    ok = HEAD + '"x": ' + "[" * 31 + "]" * 31 + "}"  # object (1) + 31 lists = 32 levels
    x, lists = load_result_json(_write(tmp_path, ok))["x"], 1
    while x:
        x, lists = x[0], lists + 1
    assert lists == 31
    deep = HEAD + '"x": ' + "[" * 32 + "]" * 32 + "}"
    _refused(_write(tmp_path, deep), r"nesting deeper than 32 levels")


def test_very_deep_nesting_is_bounded(tmp_path):
    deep = HEAD + '"x": ' + "[" * 200_000 + "]" * 200_000 + "}"
    start = time.perf_counter()
    _refused(_write(tmp_path, deep), r"nesting deeper than 32 levels")
    assert time.perf_counter() - start < 5.0


def test_undecodable_bytes_name_line_and_column(tmp_path):
    path = _write(tmp_path, HEAD.encode() + b'\n"who": "Jos\xe9"}')
    _refused(path, r"line 2, column 12: not UTF-8 text \(byte 0xe9\)")


def test_size_cap(tmp_path, monkeypatch):
    monkeypatch.setattr(_parse, "MAX_JSON_BYTES", 100)
    path = _write(tmp_path, json.dumps({"format": "wirecal-result/1", "pad": "x" * 100}))
    _refused(path, r"file larger than 100 bytes")


def test_syntax_error_names_line_and_column(tmp_path):
    _refused(_write(tmp_path, HEAD + '\n "x": [1, 2,]}'), r"line 2, column 13: invalid JSON")


def test_report_refuses_nan_with_exit_2_and_one_line(tmp_path, capsys):
    path = _write(tmp_path, HEAD + '"x": NaN}')
    out = tmp_path / "report.html"
    assert main(["report", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: line 1, column 37: NaN") and err.count("\n") == 1
    assert not out.exists()
