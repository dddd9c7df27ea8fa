"""The typer application object, command discovery and the error boundary."""

from __future__ import annotations

import importlib
import pkgutil
import sys

import typer

from wirecal._errors import WirecalError

app = typer.Typer(
    name="wirecal",
    help="Kinematic calibration of industrial robots with draw-wire sensors and laser trackers.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

#: Exit code for a user mistake (bad file, bad argument).
EXIT_USAGE = 2


def _load_commands() -> None:
    import wirecal.cli as pkg

    for info in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda m: m.name):
        if info.name.startswith("_cmd_"):
            importlib.import_module(f"wirecal.cli.{info.name}")


def fail(message: str) -> typer.Exit:
    """Print a one-line error on stderr and return the exit to raise."""
    typer.echo(f"error: {message}", err=True)
    return typer.Exit(EXIT_USAGE)


def main(argv: list[str] | None = None) -> int:
    """Console entry point: run the app, turning :class:`WirecalError` into exit code 2."""
    _load_commands()
    try:
        # standalone_mode=False hands typer.Exit codes back as the return value
        rv = app(args=argv, standalone_mode=False)
    except WirecalError as exc:
        typer.echo(f"error: {' '.join(str(exc).split())}", err=True)
        return EXIT_USAGE
    except (OSError, UnicodeDecodeError) as exc:
        typer.echo(f"error: {exc}", err=True)
        return EXIT_USAGE
    except typer.Exit as exc:
        return int(exc.exit_code or 0)
    except typer.Abort:
        typer.echo("aborted", err=True)
        return 1
    except Exception as exc:
        # Usage errors of the click that typer bundles (typer._click): recognised by their
        # interface, since that copy is not the public click package.
        if callable(getattr(exc, "show", None)) and hasattr(exc, "exit_code"):
            exc.show()
            return int(getattr(exc, "exit_code", EXIT_USAGE) or EXIT_USAGE)
        raise
    return rv if isinstance(rv, int) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
