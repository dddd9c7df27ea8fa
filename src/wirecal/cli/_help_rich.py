"""``wirecal --help`` (and ``wirecal`` alone) printed by rich without typer (issue 17.1).

Built from the same rich renderables, styles and highlighting patterns typer's help uses
(``typer.rich_utils.rich_format_help`` for a group with options and commands), with the
console options typer reads from the environment, so rich lays it out, colours and wraps
it as it does typer's help, on a terminal or not; the command list and one-line helps come
from the source index, as the typer app lists them. rich is ~0.15 s of CPU to import,
typer's help ~0.4 s. The tests compare the two outputs (captured, on a terminal, forced
colour, markup in a help).
"""

from __future__ import annotations

import os
from typing import Any

from rich.console import Console, Group
from rich.highlighter import RegexHighlighter
from rich.theme import Theme

#: The styles typer's help console declares for its highlighting.
_THEME = {
    "option": "bold cyan",
    "switch": "bold green",
    "negative_option": "bold magenta",
    "negative_switch": "bold red",
    "types": "bold yellow",
    "types_sep": "dim",
    "usage": "yellow",
}


class OptionHighlighter(RegexHighlighter):
    """Options, switches, ``<types>`` and ``Usage:`` as typer's help highlights them."""

    highlights = [  # noqa: RUF012 (rich reads the class attribute)
        r"(^|\W)(?P<switch>\-\w+)(?![a-zA-Z0-9])",
        r"(^|\W)(?P<option>\-\-[\w\-]+)(?![a-zA-Z0-9])",
        r"(?P<types>\<[^\>]+\>)",
        r"(?P<usage>Usage: )",
    ]


def _console(highlighter: OptionHighlighter) -> Console:
    """The console typer's help prints to, with the variables typer reads."""
    width = os.environ.get("TERMINAL_WIDTH")
    forcing = ("GITHUB_ACTIONS", "FORCE_COLOR", "PY_COLORS")
    force = True if any(os.environ.get(v) for v in forcing) else None
    if os.environ.get("_TYPER_FORCE_DISABLE_TERMINAL"):
        force = False
    return Console(
        theme=Theme(_THEME),
        highlighter=highlighter,
        color_system="auto",
        force_terminal=force,
        width=int(width) if width else None,
    )


def _text(text: str, highlighter: OptionHighlighter):
    from rich.text import Text

    if "\033[" in text:
        return highlighter(Text.from_ansi(text, style=""))
    return highlighter(Text.from_markup(text, style=""))


def print_help(app_help: str, usage: str, options: list[tuple[str, str]],
               commands: list[tuple[str, str]]) -> bool:  # fmt: skip
    """Print the help of the top-level group; ``False`` (nothing printed) for a help this
    does not reproduce (more than one paragraph)."""
    texts = [app_help, *(t for _, t in options), *(t for _, t in commands)]
    if "\n\n" in app_help.strip() or any("\f" in t or "\b" in t for t in texts):
        return False
    from rich.align import Align
    from rich.columns import Columns
    from rich.padding import Padding
    from rich.panel import Panel
    from rich.table import Table
    from rich.text import Text

    highlighter = OptionHighlighter()
    console = _console(highlighter)
    console.print(Padding(highlighter(usage), 1), style="bold")
    first = app_help.replace("\n", " ").strip()
    help_text = Group(_text(first, highlighter))
    console.print(Padding(Align(help_text, pad=False), (0, 1, 1, 1)))
    grid: dict[str, Any] = {"show_lines": False, "leading": 0, "box": None}
    grid |= {"border_style": None, "row_styles": None, "pad_edge": False, "padding": (0, 1)}
    table = Table(highlight=True, show_header=False, expand=True, **grid)
    for name, text in options:
        table.add_row(
            highlighter(name),
            highlighter(""),
            Text(""),
            Text(""),
            Text(style="bold yellow", overflow="fold"),
            Columns([_text(text, highlighter)]),
        )
    console.print(Panel(table, border_style="dim", title="Options", title_align="left"))
    table = Table(highlight=False, show_header=False, expand=True, **grid)
    table.add_column(style="bold cyan", no_wrap=True, width=max(len(n) for n, _ in commands))
    table.add_column("Description", justify="left", no_wrap=False, ratio=10)
    for name, text in commands:
        table.add_row(Text(name), _text(text.strip(), highlighter))
    console.print(Panel(table, border_style="dim", title="Commands", title_align="left"))
    return True
