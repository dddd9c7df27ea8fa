"""The typer application object, command discovery and the error boundary.

Also what every command shares at the top level: ``--version``; boolean options shown as
flags in ``--help`` (``--tracker``, not ``--tracker <bool>``); SIGTERM ending the run like
Ctrl-C does (temporary files removed, nothing half-written).

Commands load lazily: the names and one-line helps come from a text scan of the
``_cmd_*.py`` sources (``@app.command(...)`` and the function's docstring,
:func:`wirecal.cli._boot.command_index`), and a command's module is imported only when
that command runs (or its own ``--help`` is shown); :func:`build_command` still loads every
command (tests, documentation). The console entry point :func:`main` is
:func:`wirecal.cli._boot.main`: it answers ``--version``, ``robots`` and ``--help`` without
importing this module (typer) where it can, and calls :func:`run` for the rest.
"""

from __future__ import annotations

import importlib
import sys
import warnings

import typer
import typer.core
import typer.main

from wirecal._errors import WirecalError
from wirecal.cli._boot import (
    _FLAG_OF_KEYWORD,  # noqa: F401 (what the tests check the library messages against)
    APP_HELP,
    EXIT_TERMINATED,
    EXIT_USAGE,
    VERSION_HELP,
    Terminated,
    _command_modules,
    cli_message,
    command_index,
    main,
    short_help,
    sigterm_unwinds,
)

__all__ = [
    "EXIT_TERMINATED",
    "EXIT_USAGE",
    "Terminated",
    "app",
    "build_command",
    "cli_message",
    "command_index",
    "main",
    "run",
]


class _LazyGroup(typer.core.TyperGroup):
    """The top-level group: commands listed from the source index, imported on use."""

    _listing = False  # True while the group's own help is formatted

    def list_commands(self, ctx) -> list[str]:
        names = list(self.commands)
        return names + [n for n in command_index() if n not in self.commands]

    def get_command(self, ctx, cmd_name: str):
        if cmd_name in self.commands:
            return self.commands[cmd_name]
        index = command_index()
        if self._listing and cmd_name in index:  # the one-line help only: no import
            text = index[cmd_name][1]
            short = short_help(text)  # on one line: rich keeps the source's breaks
            return typer.core.TyperCommand(cmd_name, help=text, short_help=short)
        modules = [index[cmd_name][0]] if cmd_name in index else _command_modules()
        for module in modules:
            importlib.import_module(f"wirecal.cli.{module}")
        self._add_registered()
        return self.commands.get(cmd_name)

    def _add_registered(self) -> None:
        for info in app.registered_commands:
            assert info.callback is not None
            name = info.name or typer.main.get_command_name(info.callback.__name__)
            if name not in self.commands:
                cmd = typer.main.get_command_from_info(
                    info,
                    pretty_exceptions_short=app.pretty_exceptions_short,
                    rich_markup_mode=app.rich_markup_mode,
                )
                _flags_as_flags(cmd)
                self.commands[name] = cmd

    def format_help(self, ctx, formatter) -> None:
        self._listing = True
        try:
            super().format_help(ctx, formatter)
        finally:
            self._listing = False


app = typer.Typer(
    cls=_LazyGroup,
    name="wirecal",
    help=APP_HELP,
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        from wirecal import __version__

        typer.echo(f"wirecal {__version__}")
        raise typer.Exit(0)


@app.callback()
def _top(
    version: bool = typer.Option(
        False, "--version", help=VERSION_HELP, is_eager=True, callback=_version
    ),
) -> None:
    del version


def _load_commands() -> None:
    for module in _command_modules():
        importlib.import_module(f"wirecal.cli.{module}")


def _flags_as_flags(command) -> None:
    """Boolean flags show no value type in ``--help`` (typer prints ``<bool>`` otherwise)."""

    stack = [command]
    while stack:
        cmd = stack.pop()
        stack.extend(getattr(cmd, "commands", {}).values())
        params = list(cmd.params)
        ctx = typer.Context(cmd)
        helper = cmd.get_help_option(ctx) if hasattr(cmd, "get_help_option") else None
        if helper is not None:
            params.append(helper)
        for p in params:
            if getattr(p, "is_flag", False) and not getattr(p, "count", False):
                p.metavar = ""


def build_command(*, lazy: bool = False):
    """The click command of the app, flags shown as flags; every command loaded, or with
    ``lazy=True`` each command loaded when it is used (what :func:`main` runs)."""
    if not lazy:
        _load_commands()
    command = typer.main.get_command(app)
    _flags_as_flags(command)
    return command


def run(argv: list[str] | None = None) -> int:
    """Run the typer app, turning :class:`WirecalError` into exit code 2 (the console
    entry point :func:`main` calls it for every command it does not answer itself)."""
    command = build_command(lazy=True)
    try:
        with sigterm_unwinds(), warnings.catch_warnings():
            # numpy's floating-point warnings (overflow on absurd cells …) are no message for
            # the user: stderr carries one "error:" line; results are checked on their own
            warnings.simplefilter("ignore", RuntimeWarning)
            # standalone_mode=False hands typer.Exit codes back as the return value
            rv = command.main(args=argv, prog_name="wirecal", standalone_mode=False)
    except WirecalError as exc:
        typer.echo(f"error: {cli_message(str(exc))}", err=True)
        return EXIT_USAGE
    except (OSError, UnicodeDecodeError) as exc:
        typer.echo(f"error: {exc}", err=True)
        return EXIT_USAGE
    except typer.Exit as exc:
        return int(exc.exit_code or 0)
    except typer.Abort:
        typer.echo("aborted", err=True)
        return 1
    except Terminated:
        typer.echo("terminated (SIGTERM); no output file was left half-written", err=True)
        return EXIT_TERMINATED
    except Exception as exc:
        # Usage errors of the click that typer bundles (typer._click): recognised by their
        # interface, since that copy is not the public click package.
        show = getattr(exc, "show", None)
        if callable(show) and hasattr(exc, "exit_code"):
            show()
            return int(getattr(exc, "exit_code", EXIT_USAGE) or EXIT_USAGE)
        raise
    return rv if isinstance(rv, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
