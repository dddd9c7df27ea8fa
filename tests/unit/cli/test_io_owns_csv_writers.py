"""Issue 11.4: io owns every file. The commands hand their results to io's writers; none
writes a CSV of its own (a file that wirecal writes starts with its unit declaration, and
only io writes that line)."""

from __future__ import annotations

import ast
from pathlib import Path

import wirecal.cli

CLI = Path(wirecal.cli.__file__).parent


def _string_literals(path: Path) -> list[tuple[int, str]]:
    """String constants of ``path`` that are not docstrings."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    docs = {
        id(node.body[0].value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Module | ast.FunctionDef | ast.ClassDef)
        and node.body
        and isinstance(node.body[0], ast.Expr)
        and isinstance(node.body[0].value, ast.Constant)
    }
    return [
        (node.lineno, node.value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs
    ]


def test_no_command_writes_a_unit_declaration_itself():
    found = [
        f"{p.name}:{line}"
        for p in sorted(CLI.glob("*.py"))
        for line, text in _string_literals(p)
        if text.lstrip().startswith("# length_unit")
    ]
    assert found == []


def test_the_writers_the_commands_use_are_io_functions():
    from wirecal import io

    for name in ("write_measurements", "write_poses", "write_compensated_targets"):
        assert callable(getattr(io, name))
    text = io.sensitivity_map_csv.__doc__ or ""
    assert "unit declaration" in text
