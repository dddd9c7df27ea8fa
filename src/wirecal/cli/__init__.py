"""Command line: the ``wirecal`` typer app.

Thin by design: parse arguments, load through :mod:`wirecal.io`, call the public API, write
through :mod:`wirecal.io` / :mod:`wirecal.report`, print a short summary. Every user mistake
ends as one line on stderr and exit code 2 (see :func:`wirecal.cli._app.main`).

Commands live in modules named ``_cmd_*.py`` in this package; each registers itself on
:data:`wirecal.cli._app.app` when imported, and :func:`main` imports them all.
"""

from __future__ import annotations

from wirecal.cli._app import app, main

__all__ = ["app", "main"]
