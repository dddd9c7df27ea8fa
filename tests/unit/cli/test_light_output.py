"""The light start (issue 17.1) prints what the typer app prints.

``wirecal --help``, ``wirecal`` alone and ``wirecal robots`` are printed by rich without
importing typer (``wirecal.cli._help_rich`` builds the help from the renderables typer's
help uses; the listing is the table the typer command prints); here each is compared with
the typer app's own output for the same input (widths 20 … 300, a terminal, forced colour,
markup in a help), so the command list, the one-line helps, the options and the layout
cannot drift. Both are rendered by rich, so a newer rich changes both alike.
"""

from __future__ import annotations

import io

import pytest

from wirecal import __version__
from wirecal.cli import _boot
from wirecal.cli._app import app, build_command, run
from wirecal.io import builtin_robot_names, load_robot

#: Widths at which each of the help's parts wraps differently (20: narrow; 300: nothing
#: wraps).
WIDTHS = [20, 31, 47, 64, 80, 97, 133, 300]
#: Variables that make rich or typer style the output, or set its width, another way than
#: the test asks for.
STYLING = (
    "FORCE_COLOR",
    "TTY_COMPATIBLE",
    "JUPYTER_COLUMNS",
    "PY_COLORS",
    "GITHUB_ACTIONS",
    "_TYPER_FORCE_DISABLE_TERMINAL",
    "TERMINAL_WIDTH",
)


@pytest.fixture
def plain_env(monkeypatch):
    """No variable that styles rich's output or sets its width."""
    for name in STYLING:
        monkeypatch.delenv(name, raising=False)
    return monkeypatch


@pytest.fixture
def lazy_app(plain_env):
    """The typer app as a fresh process has it when it formats the help: no command module
    imported yet (other tests in this process import them)."""
    import typer.rich_utils

    plain_env.setattr(app, "registered_commands", [])
    # what typer read from the variables when it was imported (CI sets GITHUB_ACTIONS)
    plain_env.setattr(typer.rich_utils, "FORCE_TERMINAL", None)
    plain_env.setattr(typer.rich_utils, "MAX_WIDTH", None)
    return plain_env


def _outputs(capsys, call, args):
    rc = call(list(args))
    out = capsys.readouterr()
    return rc, out.out, out.err


def _light(capsys, args):
    """``_boot.main(args)`` answering without the typer app (a call to it fails)."""

    def no_typer(argv):
        raise AssertionError(f"the light path handed {argv} to the typer app")

    with pytest.MonkeyPatch.context() as m:
        m.setattr("wirecal.cli._app.run", no_typer)
        return _outputs(capsys, _boot.main, args)


@pytest.mark.parametrize("width", WIDTHS)
def test_help_equals_typer_help(width, lazy_app, capsys):
    lazy_app.setenv("COLUMNS", str(width))
    light = _light(capsys, ["--help"])
    typer_run = _outputs(capsys, run, ["--help"])
    assert light == typer_run
    assert light[0] == 0 and "Commands" in light[1]
    assert max(len(line) for line in light[1].splitlines()) == width


def test_no_command_equals_typer(lazy_app, capsys):
    """``wirecal`` alone: the help on stdout, click's newline on stderr, exit code 2."""
    lazy_app.setenv("COLUMNS", "80")
    light = _light(capsys, [])
    assert light == _outputs(capsys, run, [])
    assert light[0] == 2 and light[2] == "\n"


def test_version_equals_typer(plain_env, capsys):
    light = _light(capsys, ["--version"])
    assert light == _outputs(capsys, run, ["--version"]) == (0, f"wirecal {__version__}\n", "")


def test_command_list_and_one_line_helps_equal_typers(lazy_app):
    """What the light help lists (names in order, one-line helps) is what the typer group
    lists when it formats its help: the same source scan, the same shortening."""
    group = build_command(lazy=True)
    ctx = group.make_context("wirecal", ["--version"], resilient_parsing=True)
    group._listing = True  # as while formatting the group's help: no module imported
    try:
        listed = [(n, group.get_command(ctx, n).short_help) for n in group.list_commands(ctx)]
    finally:
        group._listing = False
    light = [(n, _boot.short_help(t)) for n, (_, t) in _boot.command_index().items()]
    assert light == listed
    assert len(light) >= 20 and all(h and "\n" not in h for _, h in light)


def test_robots_equals_the_typer_command(plain_env, capsys):
    """The listing through the entry point is the typer command's, one row per built-in
    robot with its axis count as the model has it."""
    light = _light(capsys, ["robots"])
    assert light == _outputs(capsys, run, ["robots"])
    assert light[0] == 0 and light[2] == "" and light[1].startswith("built-in robots")
    lines = light[1].splitlines()
    for name in builtin_robot_names():
        row = [line for line in lines if line.startswith(f"│ {name} ")]
        assert len(row) == 1, name
        assert f"│ {len(load_robot(name).axis_names)} (" in row[0], name


@pytest.mark.parametrize(
    "colours", [{"TERM": "xterm"}, {"COLORTERM": "truecolor"}, {"NO_COLOR": "1"}]
)
def test_robots_on_a_terminal_equals_the_typer_command(colours, plain_env, capsys):
    """On a terminal: title italic, header bold, as the typer command prints it."""
    for name in ("TERM", "COLORTERM", "NO_COLOR"):
        plain_env.delenv(name, raising=False)
    for name, value in colours.items():
        plain_env.setenv(name, value)
    plain_env.setenv("FORCE_COLOR", "1")
    light = _light(capsys, ["robots"])
    assert light == _outputs(capsys, run, ["robots"])
    assert light[1].startswith("\x1b[3mbuilt-in robots")


def test_a_help_with_markup_equals_typers(lazy_app, capsys):
    """A command whose help rich reads as markup: the light help shows it as typer's does
    (the bracket text is markup there, so it is not shown as written)."""
    lazy_app.setenv("COLUMNS", "80")
    index = _boot.command_index()
    lazy_app.setitem(index, "zz-fake", ("_cmd_robots", "Widths in [bold]mm[/bold]."))
    light = _light(capsys, ["--help"])
    assert light == _outputs(capsys, run, ["--help"])
    assert "zz-fake" in light[1] and "Widths in mm." in light[1]


@pytest.fixture
def terminal(lazy_app):
    """A terminal as rich and typer see it when colour is forced (FORCE_COLOR)."""
    import typer.rich_utils

    lazy_app.setenv("FORCE_COLOR", "1")
    lazy_app.setattr(typer.rich_utils, "FORCE_TERMINAL", True)  # typer reads it at import
    return lazy_app


@pytest.mark.parametrize(
    ("width", "colours"), [(80, {"TERM": "xterm-256color"}), (40, {"NO_COLOR": "1"})]
)
def test_help_on_a_terminal_equals_typers(width, colours, terminal, capsys):
    """On a terminal the help is rich's, styled, without typer: the same bytes, colours
    included, for each colour system rich picks from the environment."""
    terminal.setenv("COLUMNS", str(width))
    for name in ("TERM", "COLORTERM", "NO_COLOR"):
        terminal.delenv(name, raising=False)
    for name, value in colours.items():
        terminal.setenv(name, value)
    light = _light(capsys, ["--help"])
    assert light == _outputs(capsys, run, ["--help"])
    assert "\x1b[" in light[1] and "Commands" in light[1]
    assert _light(capsys, []) == _outputs(capsys, run, [])


def test_a_help_with_markup_on_a_terminal_equals_typers(terminal, capsys):
    terminal.setenv("COLUMNS", "90")
    index = _boot.command_index()
    terminal.setitem(index, "zz-fake", ("_cmd_robots", "Widths in [bold]mm[/bold], :smile:."))
    light = _light(capsys, ["--help"])
    assert light == _outputs(capsys, run, ["--help"])
    assert "zz-fake" in light[1]


def test_a_terminal_gets_typers_styled_help(lazy_app, capsys):
    """stdout a terminal (no variable forcing it): the styled help, as typer's."""

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    lazy_app.setenv("COLUMNS", "90")
    lazy_app.setenv("TERM", "xterm-256color")
    lazy_app.delenv("NO_COLOR", raising=False)
    outputs = []
    for call in (_boot.main, run):
        tty = Tty()
        with pytest.MonkeyPatch.context() as m:
            m.setattr("sys.stdout", tty)
            assert call(["--help"]) == 0
        outputs.append(tty.getvalue())
    assert outputs[0] == outputs[1]
    assert "\x1b[1;36m" in outputs[0] and "design-rig" in outputs[0]
