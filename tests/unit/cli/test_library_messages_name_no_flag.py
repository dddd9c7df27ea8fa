"""Issue 11.4: library messages name no command-line flag. A library message names an option
as the Python keyword (``allow_out_of_limits=True``, ``length_unit=…``); the CLI's error
boundary shows it as the flag."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import numpy as np
import pytest

import wirecal
from wirecal._errors import DataError
from wirecal.cli._app import _FLAG_OF_KEYWORD, cli_message, main
from wirecal.io import load_robot, read_axes

SRC = Path(wirecal.__file__).parent
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z-]+")
KEYWORD = re.compile(r"\b([a-z_]+)=(?:True\b|…)")


def _raised_texts(path: Path) -> list[tuple[int, str]]:
    """The string pieces of every ``raise`` and ``warn(...)`` statement in ``path``."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        is_warn = isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "warn"
        if isinstance(node, ast.Raise) or is_warn:
            for sub in ast.walk(node):
                if isinstance(sub, ast.Constant) and isinstance(sub.value, str):
                    out.append((sub.lineno, sub.value))
    return out


LIBRARY = sorted(p for p in SRC.rglob("*.py") if "cli" not in p.relative_to(SRC).parts)


def test_no_library_message_names_a_flag():
    found = [
        f"{p.relative_to(SRC)}:{line}: {text!r}"
        for p in LIBRARY
        for line, text in _raised_texts(p)
        if FLAG.search(text)
    ]
    assert found == []


def test_every_keyword_a_library_message_names_has_its_flag():
    named = {m for p in LIBRARY for _, text in _raised_texts(p) for m in KEYWORD.findall(text)}
    assert named and named <= set(_FLAG_OF_KEYWORD), named - set(_FLAG_OF_KEYWORD)


def test_cli_message_shows_keywords_as_flags_and_leaves_the_rest():
    assert cli_message(
        "x.csv: line 3: out of limits (pass allow_out_of_limits=True for\ndeliberate use)"
    ) == ("x.csv: line 3: out of limits (pass --allow-out-of-limits for deliberate use)")
    assert cli_message("give the unit (length_unit=… or angle_unit=…)") == (
        "give the unit (--length-unit or --angle-unit)"
    )
    # a field of a file is no keyword: unchanged
    text = "the file declares length_unit 'mm', but length_unit='m' was given"
    assert cli_message(text) == text


def test_python_caller_reads_the_keyword_and_the_cli_user_the_flag(tmp_path, capsys):
    axes = tmp_path / "axes.csv"
    axes.write_text("# angle_unit: deg\nq1,q2,q3,q4\n0,0,0,0\n720,0,0,0\n", encoding="utf-8")
    robot = load_robot("se4300")
    with pytest.raises(DataError, match=r"\(pass allow_out_of_limits=True for deliberate use\)"):
        read_axes(axes, robot)
    assert read_axes(axes, robot, allow_out_of_limits=True).q[1, 0] == pytest.approx(4 * np.pi)
    out = tmp_path / "poses.csv"
    assert main(["fk", "se4300", str(axes), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "(pass --allow-out-of-limits for deliberate use)" in err and "=True" not in err
    assert not out.exists()
