"""The console entry point (``wirecal.cli:main``) and what it needs before typer.

Start-up (issue 17.1): importing typer, click and rich costs ~0.3 s of CPU, more than the
light commands themselves. So :func:`main` answers ``wirecal --version``, ``wirecal
robots`` and ``wirecal --help`` (also ``wirecal`` alone: the help, exit code 2) without
them: the listing and the help are laid out by :mod:`wirecal.cli._plain` exactly as rich
lays them out, and on a terminal styled as rich styles them
(:mod:`wirecal.cli._plain_ansi`); the help's command list and one-line helps come from the
same source scan the typer app lists them from (:func:`command_index`). Where those rules
do not hold (a variable forcing colour or a width, markup in a help, Windows, a dumb
terminal …) rich prints (:mod:`wirecal.cli._help_rich`, still without typer). Everything
else goes to the typer app (:func:`wirecal.cli._app.run`). The tests compare the outputs
with typer's and rich's byte for byte.

Also here, for both paths: the error boundary's message form (:func:`cli_message`), the
exit codes, and SIGTERM ending a run like Ctrl-C does.
"""

from __future__ import annotations

import os
import re
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager

from wirecal._errors import WirecalError

#: The app's help (its first paragraph is what ``wirecal --help`` shows).
APP_HELP = "Kinematic calibration of industrial robots with draw-wire sensors and laser trackers."
#: Help of ``--version`` and (click's) of ``--help``.
VERSION_HELP = "Print the version and exit."
HELP_HELP = "Show this message and exit."
USAGE = "Usage: wirecal [OPTIONS] COMMAND [ARGS]..."

#: Exit code for a user mistake (bad file, bad argument).
EXIT_USAGE = 2
#: Exit code of a run ended by SIGTERM (128 + signal number, as a shell reports it).
EXIT_TERMINATED = 128 + int(signal.SIGTERM)

#: Variables that make rich style its output another way than a non-terminal gets it;
#: with any of them set, rich prints (:func:`plain_output`).
_RICH_VARIABLES = ("FORCE_COLOR", "TTY_COMPATIBLE", "JUPYTER_COLUMNS")
#: The same for typer's help: it forces a terminal or sets the width from these.
_TYPER_VARIABLES = (
    "PY_COLORS",
    "GITHUB_ACTIONS",
    "_TYPER_FORCE_DISABLE_TERMINAL",
    "TERMINAL_WIDTH",
)


class Terminated(BaseException):
    """Raised in the main thread on SIGTERM; unwinds like KeyboardInterrupt so that atomic
    writers remove their temporary files."""


def command_name(function_name: str) -> str:
    """The command name typer gives a function (``design_rig`` -> ``design-rig``)."""
    return function_name.lower().replace("_", "-")


def short_help(text: str) -> str:
    """A command's one-line help in the command list: its first paragraph on one line."""
    return " ".join(text.split("\n\n")[0].split())


def _command_modules() -> list[str]:
    """The command modules ``_cmd_*.py`` of this package, sorted by name."""
    folder = os.path.dirname(__file__)
    return sorted(n[:-3] for n in os.listdir(folder) if n.startswith("_cmd_") and n.endswith(".py"))


def cleandoc(text: str) -> str:
    """A docstring as :func:`inspect.cleandoc` cleans it (tabs expanded, the first line's
    leading space and the other lines' common indentation removed, blank lines at either
    end dropped), without importing :mod:`inspect` (~15 ms)."""
    lines = text.expandtabs().split("\n")
    indents = [len(line) - len(line.lstrip()) for line in lines[1:] if line.lstrip()]
    margin = min(indents, default=0)
    lines = [lines[0].lstrip(), *(line[margin:] for line in lines[1:])]
    while lines and not lines[-1]:
        lines.pop()
    while lines and not lines[0]:
        lines.pop(0)
    return "\n".join(lines)


#: ``@app.command()`` / ``@app.command("name")`` (other decorators may follow) and the
#: name of the function it decorates.
_COMMAND_RE = re.compile(
    r"^@app\.command\(\s*(?:name\s*=\s*)?(?:\"([^\"]*)\"|'([^']*)')?[^)]*\)[ \t]*\n"
    r"(?:@[^\n]*\n)*def\s+(\w+)\s*\(",
    re.M,
)
_DOC_RE = re.compile(r'"""(.*?)"""', re.S)
_INDEX: dict[str, tuple[str, str]] = {}


def command_index() -> dict[str, tuple[str, str]]:
    """Command name -> (module, help text), in module order, from the sources alone.

    A module whose commands the scan cannot see (registered another way) is imported, so
    every command is listed either way.
    """
    if _INDEX:
        return _INDEX
    folder = os.path.dirname(__file__)
    for module in _command_modules():
        with open(os.path.join(folder, f"{module}.py"), encoding="utf-8") as file:
            text = file.read()
        found = False
        for m in _COMMAND_RE.finditer(text):
            name = m.group(1) or m.group(2) or command_name(m.group(3))
            doc = _DOC_RE.search(text, m.end())
            _INDEX[name] = (module, cleandoc(doc.group(1)) if doc else "")
            found = True
        if not found:  # not a decorated command: import it and read what it registered
            import importlib
            import inspect

            from wirecal.cli._app import app

            before = len(app.registered_commands)
            importlib.import_module(f"wirecal.cli.{module}")
            for info in app.registered_commands[before:]:
                assert info.callback is not None
                name = info.name or command_name(info.callback.__name__)
                _INDEX[name] = (module, inspect.getdoc(info.callback) or "")
    return _INDEX


#: Library messages name an option as the keyword argument of the Python call
#: (``allow_out_of_limits=True``, ``length_unit=…``); on the command line the same option is
#: a flag. Keyword -> flag, for every keyword a library message names.
_FLAG_OF_KEYWORD = {
    "allow_out_of_limits": "--allow-out-of-limits",
    "length_unit": "--length-unit",
    "angle_unit": "--angle-unit",
    "time_unit": "--time-unit",
    "rig": "--rig",
    "force": "--force",
    "robot_arrive": "--robot-log",
}
_KEYWORD = re.compile(r"\b(" + "|".join(_FLAG_OF_KEYWORD) + r")=(?:True\b|…)")


def cli_message(message: str) -> str:
    """A library error message as the command line shows it: one line, options as flags
    (``pass allow_out_of_limits=True`` -> ``pass --allow-out-of-limits``)."""
    text = " ".join(message.split())
    return _KEYWORD.sub(lambda m: _FLAG_OF_KEYWORD[m.group(1)], text)


def _on_sigterm(signum, frame) -> None:
    del signum, frame
    raise Terminated()


@contextmanager
def sigterm_unwinds() -> Iterator[None]:
    """While the command runs, SIGTERM raises :class:`Terminated` (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def plain_output(stream, typer_help: bool = False) -> bool:
    """Whether rich would print to ``stream`` as plain text (at the width
    :func:`terminal_width` reads, for ``typer_help``): not a terminal, a UTF-8 encoding,
    no variable forcing a terminal, colour or (typer's) a width."""
    names = _RICH_VARIABLES + (_TYPER_VARIABLES if typer_help else ())
    if any(v in os.environ for v in names):
        return False
    return output_kind(stream) == "plain"


def output_kind(stream) -> str | None:
    """How a rich console (no options forcing anything) prints to ``stream``: ``"plain"``
    (no terminal: no styles), ``"styled"`` (a terminal: styles as ANSI codes), or
    ``None`` where this does not follow rich's rules (Windows, Jupyter, IDLE, a dumb
    terminal, not UTF-8: rich itself must print)."""
    import builtins

    if sys.platform == "win32" or hasattr(builtins, "get_ipython"):
        return None
    if "JUPYTER_COLUMNS" in os.environ or getattr(sys.stdin, "__module__", "").startswith(
        "idlelib"
    ):
        return None
    encoding = (getattr(stream, "encoding", "utf-8") or "utf-8").lower()
    if not encoding.startswith("utf"):
        return None
    compatible, force = os.environ.get("TTY_COMPATIBLE", ""), os.environ.get("FORCE_COLOR")
    if compatible in ("0", "1"):
        terminal = compatible == "1"
    elif force is not None:
        terminal = force != ""
    else:
        isatty = getattr(stream, "isatty", None)
        try:
            terminal = isatty is not None and bool(isatty())
        except ValueError:  # a closed stream: rich says no terminal
            terminal = False
    if not terminal:
        return "plain"
    if os.environ.get("TERM", "").lower() in ("dumb", "unknown"):
        return None  # rich prints a dumb terminal 80 wide whatever width it was given
    return "styled"


def terminal_width() -> int:
    """The width rich gives a console that is not a terminal: the first of stdin, stdout,
    stderr that is a terminal, ``COLUMNS`` over it, else 80."""
    width = None
    for fd in (0, 1, 2):
        try:
            width = os.get_terminal_size(fd).columns
        except (AttributeError, ValueError, OSError):
            continue
        break
    columns = os.environ.get("COLUMNS")
    if columns is not None and columns.isdigit():
        width = int(columns)
    return width or 80


def help_lines(width: int, styled: bool = False) -> list[str] | None:
    """``wirecal --help`` as typer prints it, ``width`` cells wide, without a terminal or
    (``styled``) on one, or ``None`` when a help text needs rich (markup, wide
    characters)."""
    from wirecal.cli._plain import Column, Table, Unmeasured, padded, panel, printable

    rows = [(name, short_help(text)) for name, (_, text) in command_index().items()]
    first = APP_HELP.split("\n\n")[0].replace("\n", " ").strip()
    texts = [first, VERSION_HELP, HELP_HELP, *(t for row in rows for t in row)]  # markup
    if width < 20 or not printable(USAGE) or not all(printable(t, markup=True) for t in texts):
        return None
    options = Table(
        [Column() for _ in range(6)],
        [
            ["--version", "", "", "", "", Unmeasured(VERSION_HELP)],
            ["--help", "", "", "", "", Unmeasured(HELP_HELP)],
        ],
        show_header=False,
        pad_edge=False,
        expand=True,
    )
    commands = Table(
        [Column(width=max(len(n) for n, _ in rows), no_wrap=True), Column(ratio=10)],
        rows,
        show_header=False,
        pad_edge=False,
        expand=True,
    )
    if not styled:
        return [
            *padded(USAGE, width, 1, 1),
            *padded(first, width, 0, 1),
            *panel("Options", options, width),
            *panel("Commands", commands, width),
        ]
    from wirecal.cli._plain_ansi import BOLD, BOLD_CYAN, NONE, padded_text, render, table_lines
    from wirecal.cli._plain_ansi import panel as styled_panel

    segments = [
        *padded_text(USAGE, width, 1, 1, BOLD),
        *padded_text(first, width, 0, 1, NONE),
        *styled_panel("Options", table_lines(options, width - 4, [NONE] * 6), width),
        *styled_panel("Commands", table_lines(commands, width - 4, [BOLD_CYAN, NONE]), width),
    ]
    no_color = os.environ.get("NO_COLOR", "") != ""
    return [render(line, no_color) for line in segments]


def _guarded(run: Callable[[], int]) -> int:
    """The error boundary of the light path (as :func:`wirecal.cli._app.run`'s)."""
    try:
        with sigterm_unwinds():
            return run()
    except WirecalError as exc:
        print(f"error: {cli_message(str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    except (OSError, UnicodeDecodeError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except Terminated:
        print("terminated (SIGTERM); no output file was left half-written", file=sys.stderr)
        return EXIT_TERMINATED


def _light(args: list[str]) -> int | None:
    """Run ``args`` without typer if it is a light command; ``None``: use typer."""
    if args == ["--version"]:
        from wirecal import __version__

        print(f"wirecal {__version__}")
        return 0
    if args == ["robots"]:
        from wirecal.cli._robots_list import show_robots

        def robots() -> int:
            show_robots(output_kind(sys.stdout))
            return 0

        return _guarded(robots)
    if args in ([], ["--help"]):
        kind = output_kind(sys.stdout)
        if any(v in os.environ for v in _RICH_VARIABLES + _TYPER_VARIABLES):
            kind = None  # forced styles or width: rich decides
        lines = help_lines(terminal_width(), kind == "styled") if kind else None
        if lines is not None:
            sys.stdout.write("\n".join(lines) + "\n")
        elif not _help_rich():
            return None
        # then click echoes its own (empty) help text: a newline, on stderr when no
        # command was given ("no args is help", exit code 2)
        (sys.stdout if args else sys.stderr).write("\n")
        return 0 if args else EXIT_USAGE
    return None


def _help_rich() -> bool:
    """The help printed by rich as typer prints it (a terminal); ``False``: not printed."""
    try:
        from wirecal.cli._help_rich import print_help
    except ImportError:  # no rich: typer's plain help
        return False
    rows = [(name, short_help(text)) for name, (_, text) in command_index().items()]
    options = [("--version", VERSION_HELP), ("--help", HELP_HELP)]
    return print_help(APP_HELP, USAGE, options, rows)


def main(argv: list[str] | None = None) -> int:
    """Console entry point: the light commands without typer, the rest through the typer
    app, every :class:`WirecalError` ending as one line on stderr and exit code 2."""
    args = sys.argv[1:] if argv is None else list(argv)
    done = _light(args)
    if done is not None:
        return done
    from wirecal.cli._app import run

    return run(args)
