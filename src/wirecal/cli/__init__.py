"""Command line: the ``wirecal`` typer app.

Thin by design: parse arguments, load through :mod:`wirecal.io`, call the public API, write
through :mod:`wirecal.io` / :mod:`wirecal.report`, print a short summary. Every user mistake
ends as one line on stderr and exit code 2 (see :func:`wirecal.cli._app.run`).

Commands live in modules named ``_cmd_*.py`` in this package; each registers itself on
:data:`wirecal.cli._app.app` when imported, and the app imports a command's module when the
command runs. :func:`main` (the console entry point) answers the light commands
(``--version``, ``robots``, ``--help``) without importing typer (issue 17.1); ``app`` is
imported on first use.
"""

from __future__ import annotations

from typing import Any

from wirecal.cli._boot import main

__all__ = ["app", "main"]


def __getattr__(name: str) -> Any:
    if name == "app":
        from wirecal.cli._app import app

        return app
    raise AttributeError(f"module 'wirecal.cli' has no attribute {name!r}")
