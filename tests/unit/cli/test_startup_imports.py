"""Start-up of the light commands (issue 17.1): ``wirecal robots``, ``wirecal --help``,
``wirecal --version`` and ``wirecal`` alone import neither numpy nor scipy, matplotlib,
the library's layers, yaml, nor typer or click (rich prints their output;
``test_light_output.py`` checks it equals typer's); the
console script's import path ``wirecal.cli:main`` (pyproject) and ``python -m wirecal`` are
that light path; commands load lazily, and the listing read from the files equals the one
built from the models."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from wirecal.cli._app import build_command, command_index
from wirecal.io import builtin_robot_names, load_robot
from wirecal.library import robot_summary

#: Modules a light command must not import (prefixes).
HEAVY = (
    "numpy",
    "scipy",
    "matplotlib",
    "wirecal.io",
    "wirecal.kinematics",
    "wirecal.identification",
    "wirecal.planning",
    "wirecal.report",
    "wirecal.api",
    "wirecal.simulation",
    # typer >= 0.29 imports pydantic for its option adapters (pyproject caps typer for that)
    "pydantic",
    # the light path prints through rich without the command-line framework (~0.2 s of
    # imports more)
    "typer",
    "click",
    # the built-in robot files are read by a line reader (YAML only for other forms)
    "yaml",
    "wirecal.library",
    "wirecal.cli._app",
    "wirecal.cli._cmd_",
)
ROOT = Path(__file__).parents[3]


def _entry_point() -> tuple[str, str]:
    """The console script's module and function, as pyproject declares them."""
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    scripts = text.split("[project.scripts]", 1)[1]
    m = re.search(r'^wirecal\s*=\s*"([\w.]+):(\w+)"', scripts, re.M)
    assert m is not None, "pyproject declares no wirecal console script"
    return m.group(1), m.group(2)


def _modules_after(args: list[str], tmp_path) -> tuple[int, list[str]]:
    module, function = _entry_point()
    code = textwrap.dedent(
        f"""
        import contextlib, io, json, sys
        from {module} import {function} as main
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            rc = main({args!r})
        print(json.dumps([rc, sorted(sys.modules)]))
        """
    )
    env = _plain_env()
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        check=True,
        env=env,
    ).stdout
    rc, mods = json.loads(out.strip().splitlines()[-1])
    return rc, mods


def _plain_env() -> dict[str, str]:
    """The environment without the variables that make rich or typer style the output."""
    from tests.unit.cli.test_light_output import STYLING

    return {k: v for k, v in os.environ.items() if k not in STYLING}


def _heavy(mods: list[str]) -> list[str]:
    return [m for m in mods if any(m == h or m.startswith(h + ".") for h in HEAVY)]


@pytest.mark.parametrize(
    ("args", "code"), [(["robots"], 0), (["--help"], 0), (["--version"], 0), ([], 2)]
)
def test_light_command_imports_nothing_heavy(args, code, tmp_path):
    """Through the console script's own import path; no command module is imported."""
    rc, mods = _modules_after(args, tmp_path)
    assert rc == code
    assert _heavy(mods) == []


def test_python_m_wirecal_is_the_light_path(tmp_path):
    """``python -m wirecal robots`` runs the same entry point: the listing, nothing heavy."""
    code = (
        "import runpy, sys, json, contextlib, io\n"
        "sys.argv = ['wirecal', 'robots']\n"
        "buf = io.StringIO()\n"
        "try:\n"
        "    with contextlib.redirect_stdout(buf):\n"
        "        runpy.run_module('wirecal', run_name='__main__', alter_sys=True)\n"
        "except SystemExit as e:\n"
        "    rc = e.code\n"
        "print(json.dumps([rc, buf.getvalue(), sorted(sys.modules)]))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        check=True,
        env=_plain_env(),
    ).stdout
    rc, text, mods = json.loads(out.strip().splitlines()[-1])
    assert rc == 0
    assert text.startswith("built-in robots") and "ur5" in text
    assert _heavy(mods) == []


@pytest.mark.parametrize("args", [["robots"], ["--help"]])
def test_a_terminal_skips_typer(args, tmp_path):
    """A terminal gets the styled table and help from rich, without typer, click or the
    command modules."""
    code = textwrap.dedent(
        f"""
        import io, json, sys
        class Tty(io.StringIO):
            def isatty(self):
                return True
        sys.stdout = out = Tty()
        from wirecal.cli import main
        rc = main({args!r})
        text = out.getvalue()
        sys.stdout = sys.__stdout__
        print(json.dumps([rc, text, sorted(sys.modules)]))
        """
    )
    env = {k: v for k, v in os.environ.items() if k not in ("NO_COLOR", "FORCE_COLOR")}
    env["TERM"] = "xterm-256color"  # a colour terminal, whatever runs the tests
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        check=True,
        env=env,
    ).stdout
    rc, text, mods = json.loads(out.strip().splitlines()[-1])
    assert rc == 0 and ("ur5" if args == ["robots"] else "design-rig") in text
    assert "\x1b[" in text  # styled: the terminal path, not the plain one
    assert _heavy(mods) == []  # styled by rich alone


def test_a_heavy_command_still_loads_what_it_needs(tmp_path):
    rc, mods = _modules_after(["calibrate", "--help"], tmp_path)
    assert rc == 0
    assert "wirecal.cli._cmd_calibrate" in mods and "numpy" in mods


def test_robot_listing_from_the_files_equals_the_models():
    for name in builtin_robot_names():
        s, robot = robot_summary(name), load_robot(name)
        assert s is not None, name  # every built-in states its axes explicitly
        assert (s.name, s.convention, s.axis_names, s.source) == (
            robot.name,
            robot.convention,
            robot.axis_names,
            robot.source,
        )
    assert robot_summary("no-such-robot") is None


def test_command_index_equals_the_registered_commands():
    """The source scan finds every command with the help typer shows (from the function)."""
    index = command_index()
    commands = build_command().commands
    assert sorted(index) == sorted(commands)
    for name, cmd in commands.items():
        assert index[name][1] == cmd.help, name
        assert index[name][0] == cmd.callback.__module__.rsplit(".", 1)[-1], name
