"""The console entry point (``wirecal.cli:main``) and what it needs before typer.

Start-up (issue 17.1): importing typer and click costs ~0.2 s of CPU, more than the light
commands themselves. So :func:`main` answers ``wirecal --version``, ``wirecal robots`` and
``wirecal --help`` (also ``wirecal`` alone: the help, exit code 2) without them. rich
prints the listing (:mod:`wirecal.cli._robots_list`, the same table the typer command
prints) and the help (:mod:`wirecal.cli._help_rich`, built from the renderables typer's
help uses, so rich decides width, colours and terminal as it does for typer); the help's
command list and one-line helps come from the same source scan the typer app lists them
from (:func:`command_index`). Everything else goes to the typer app
(:func:`wirecal.cli._app.run`). The tests compare the outputs with typer's.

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


def _guarded(run: Callable[[], int]) -> int:
    """The error boundary of the light path (as :func:`wirecal.cli._app.run`'s)."""
    try:
        with sigterm_unwinds():
            return run()
    except WirecalError as exc:
        print(f"error: {cli_message(str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:
        raise  # the reader went away (``| head``): :func:`main` ends quietly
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
            show_robots()
            return 0

        return _guarded(robots)
    if args in ([], ["--help"]):
        if not _help_rich():
            return None
        # then click echoes its own (empty) help text: a newline, on stderr when no
        # command was given ("no args is help", exit code 2)
        (sys.stdout if args else sys.stderr).write("\n")
        return 0 if args else EXIT_USAGE
    return None


def _help_rich() -> bool:
    """The help printed by rich as typer prints it; ``False``: not printed (no rich, or a
    help :func:`wirecal.cli._help_rich.print_help` does not build: typer prints it)."""
    try:
        from wirecal.cli._help_rich import print_help
    except ImportError:  # no rich: typer's (click's) plain help
        return False
    rows = [(name, short_help(text)) for name, (_, text) in command_index().items()]
    options = [("--version", VERSION_HELP), ("--help", HELP_HELP)]
    return print_help(APP_HELP, USAGE, options, rows)


def main(argv: list[str] | None = None) -> int:
    """Console entry point: the light commands without typer, the rest through the typer
    app, every :class:`WirecalError` ending as one line on stderr and exit code 2."""
    args = sys.argv[1:] if argv is None else list(argv)
    try:
        done = _light(args)
    except BrokenPipeError:
        # the reader closed the pipe (``wirecal --help | head -1``): no traceback; stdout
        # goes to devnull so that the interpreter's final flush does not fail again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    if done is not None:
        return done
    from wirecal.cli._app import run

    return run(args)
