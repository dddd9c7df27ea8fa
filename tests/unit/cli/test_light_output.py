"""The light start (issue 17.1) prints what typer and rich print, byte for byte.

``wirecal --help``, ``wirecal`` alone and ``wirecal robots`` are laid out by
``wirecal.cli._plain`` without importing typer or rich when the output is plain text; here
each is compared with the typer app's / rich's own output for the same input (widths 20 …
300), so the command list, the one-line helps, the options and the layout cannot drift. The
layout functions are also compared with rich on tables built for the test (collapse, fold,
ellipsis, fixed and ratio columns), and the cases the light path must leave to rich are
checked to go there.
"""

from __future__ import annotations

import io

import pytest
from rich import box
from rich.console import Console
from rich.panel import Panel
from rich.table import Table as RichTable

from wirecal import __version__
from wirecal.cli import _boot
from wirecal.cli._app import app, build_command, run
from wirecal.cli._plain import HEAVY_HEAD, Column, Table, panel, printable
from wirecal.cli._robots_list import print_rich, robot_rows, show_robots

#: Widths at which each of the help's parts wraps differently (20: the narrowest the light
#: path takes; 300: nothing wraps).
WIDTHS = [20, 31, 47, 64, 80, 97, 133, 300]


@pytest.fixture
def plain_env(monkeypatch):
    """No variable that styles rich's output or sets its width."""
    for name in _boot._RICH_VARIABLES + _boot._TYPER_VARIABLES:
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
    assert _boot.help_lines(width) is not None  # the light path answers at this width
    light = _light(capsys, ["--help"])
    typer_run = _outputs(capsys, run, ["--help"])
    assert light == typer_run
    assert light[0] == 0 and "Commands" in light[1]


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


def test_robots_equals_rich(plain_env, capsys):
    rows = robot_rows()
    show_robots("plain")
    light = capsys.readouterr().out
    print_rich(rows)
    assert light == capsys.readouterr().out
    # through the entry point, and the typer command, the same listing
    assert _light(capsys, ["robots"]) == (0, light, "")
    assert _outputs(capsys, run, ["robots"]) == (0, light, "")
    assert {r[0] for r in rows} >= {"ur5", "se4300"}


@pytest.mark.parametrize(
    "colours", [{"TERM": "xterm"}, {"COLORTERM": "truecolor"}, {"NO_COLOR": "1"}]
)
def test_robots_on_a_terminal_equals_rich(colours, plain_env, capsys):
    """On a terminal: title italic, header bold, as rich writes them (each segment)."""
    for name in ("TERM", "COLORTERM", "NO_COLOR"):
        plain_env.delenv(name, raising=False)
    for name, value in colours.items():
        plain_env.setenv(name, value)
    plain_env.setenv("FORCE_COLOR", "1")
    assert _boot.output_kind(io.StringIO()) == "styled"
    rows = robot_rows()
    show_robots("styled")
    light = capsys.readouterr().out
    print_rich(rows)
    assert light == capsys.readouterr().out
    assert light.startswith("\x1b[3mbuilt-in robots")
    assert _light(capsys, ["robots"]) == (0, light, "")


def _rich_text(renderable, width: int, terminal: bool = False) -> str:
    buf = io.StringIO()
    system = "standard" if terminal else None
    console = Console(
        file=buf,
        width=width,
        highlight=False,
        markup=False,
        force_terminal=terminal,
        color_system=system,
    )
    console.print(renderable)
    return buf.getvalue()


LONG = "a-very-long-unbreakable-word-that-does-not-fit-anywhere-in-a-narrow-column"
ROWS = [
    ("ur5", "dh", "6 (q1, q2, q3, q4, q5, q6)", "Universal Robots, DH parameters " * 3),
    ("x", "", "1 (q1)", LONG),
    ("a name that is long", "mdh", "", "short"),
    ("p", "urdf", "2 (q1, q2)", ""),
]


@pytest.mark.parametrize("styled", [False, True])
@pytest.mark.parametrize("width", [30, 45, 60, 80, 120, 200])
@pytest.mark.parametrize("rows", [ROWS, ROWS[1:2], ROWS[3:]])
def test_boxed_table_equals_rich(width, rows, styled):
    """The robots layout (heavy head box, title, fold) on rows made to collapse, fold a
    long word (a header too), leave cells empty, or fit without collapsing; plain and as
    on a terminal."""
    headers = ("name", "convention", "axes", "source")
    ours = Table([Column(h, overflow="fold") for h in headers], rows, box=HEAVY_HEAD, title="t")
    theirs = RichTable(title="t", title_justify="left", box=box.HEAVY_HEAD)
    for h in headers:
        theirs.add_column(h, overflow="fold")
    for r in rows:
        theirs.add_row(*r)
    assert "\n".join(ours.render(width, styled)) + "\n" == _rich_text(theirs, width, styled)


@pytest.mark.parametrize("width", [24, 40, 66, 100])
def test_command_panel_equals_rich(width):
    """typer's command panel: a fixed no-wrap first column and a ratio column, expanded,
    inside a rounded panel; helps that wrap, a word longer than the column (ellipsis)."""
    rows = [("go", "Short help."), ("design-rig", "Longer help " * 9), ("x", LONG)]
    ours = Table(
        [Column(width=10, no_wrap=True), Column(ratio=10)],
        rows,
        show_header=False,
        pad_edge=False,
        expand=True,
    )
    theirs = RichTable(show_header=False, expand=True, box=None, pad_edge=False)
    theirs.add_column(no_wrap=True, width=10)
    theirs.add_column(justify="left", no_wrap=False, ratio=10)
    for r in rows:
        theirs.add_row(*r)
    rich_panel = Panel(theirs, title="Commands", title_align="left")
    assert "\n".join(panel("Commands", ours, width)) + "\n" == _rich_text(rich_panel, width)


def test_what_the_light_path_leaves_to_rich(plain_env, capsys):
    """Markup, emoji codes, control and wide characters are rich's to print; so is a
    terminal, a forced colour and a non-UTF-8 stream."""
    assert printable("P1 … P5, Trans·Rz·Ry·Rx, -> DATA.csv")
    for text in ("widths [mm]", "a :smile: face", "tab\there", "wide 表", "e\u0301"):
        assert not printable(text, markup=True), text
    assert printable("widths [mm]") and not printable("a :smile: face")

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    class Latin1(io.StringIO):
        encoding = "latin-1"

    assert _boot.plain_output(io.StringIO())
    assert not _boot.plain_output(Tty()) and not _boot.plain_output(Latin1())
    plain_env.setenv("TERM", "xterm")
    assert _boot.output_kind(Tty()) == "styled" and _boot.output_kind(Latin1()) is None
    plain_env.setenv("TERM", "dumb")  # rich prints it 80 wide whatever it was given
    assert _boot.output_kind(Tty()) is None and _boot.output_kind(io.StringIO()) == "plain"
    plain_env.setenv("TTY_COMPATIBLE", "0")
    assert _boot.output_kind(Tty()) == "plain"
    plain_env.delenv("TTY_COMPATIBLE")
    plain_env.setenv("GITHUB_ACTIONS", "true")  # typer forces a terminal for its help
    assert _boot.plain_output(io.StringIO()) and not _boot.plain_output(io.StringIO(), True)
    plain_env.setenv("FORCE_COLOR", "1")
    assert not _boot.plain_output(io.StringIO())


def test_a_help_with_markup_goes_to_rich(lazy_app, capsys):
    """A command whose help rich would read as markup: the plain layout declines, rich
    prints it (still without typer), and the output is typer's (the bracket text is
    markup there, so it is not shown as written)."""
    lazy_app.setenv("COLUMNS", "80")
    index = _boot.command_index()
    lazy_app.setitem(index, "zz-fake", ("_cmd_robots", "Widths in [bold]mm[/bold]."))
    assert _boot.help_lines(80) is None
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


@pytest.mark.parametrize(
    ("width", "colours"),
    [
        (20, {"TERM": "xterm"}),
        (59, {"TERM": "xterm"}),
        (133, {"TERM": "xterm"}),
        (80, {"TERM": "xterm-256color"}),
        (80, {"COLORTERM": "truecolor"}),
        (80, {"NO_COLOR": "1"}),
        (47, {"NO_COLOR": "1"}),
    ],
)
def test_styled_help_equals_typers(width, colours, terminal, capsys):
    """On a terminal the entry point writes the help's styles itself (no rich): the same
    bytes as typer's help on that terminal, for each colour system and with NO_COLOR."""
    terminal.setenv("COLUMNS", str(width))
    for name in ("TERM", "COLORTERM", "NO_COLOR"):
        terminal.delenv(name, raising=False)
    for name, value in colours.items():
        terminal.setenv(name, value)
    lines = _boot.help_lines(width, styled=True)
    assert lines is not None
    rc, out, _ = _outputs(capsys, run, ["--help"])
    assert rc == 0 and "\n".join(lines) + "\n\n" == out
    assert ("\x1b[1;36m" in out) == ("NO_COLOR" not in colours) and "\x1b[2m" in out


def test_the_entry_point_styles_the_help_on_a_terminal(lazy_app, capsys):
    """A terminal (stdout a tty) gets the styled help from the entry point itself."""

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    lazy_app.setenv("COLUMNS", "90")
    lazy_app.setenv("TERM", "xterm-256color")
    lazy_app.delenv("NO_COLOR", raising=False)
    tty = Tty()
    lazy_app.setattr("sys.stdout", tty)
    assert _boot._light(["--help"]) == 0
    assert tty.getvalue() == "\n".join(_boot.help_lines(90, styled=True) or []) + "\n\n"
