"""``wirecal --help`` on a terminal without rich (issue 17.1): the layout of
:mod:`wirecal.cli._plain` with the styles typer's help gives it, written as rich writes
them (one SGR sequence per segment, segments split where rich splits them: at every
highlighted span's ends, between a text and its padding). Styles: bold, dim and the
standard colours only, which rich writes the same for every colour system; ``NO_COLOR``
drops the colours and keeps the rest, as rich does. The tests compare it with typer's
output byte for byte.
"""

from __future__ import annotations

import itertools
import re

from wirecal.cli._plain import Table, pieces

#: A style: (SGR attribute codes, colour code or "").
Style = tuple[frozenset[str], str]
NONE: Style = (frozenset(), "")
BOLD: Style = (frozenset("1"), "")
DIM: Style = (frozenset("2"), "")
BOLD_CYAN: Style = (frozenset("1"), "36")
#: typer's highlighting of option names in help texts, and its theme for them.
_HIGHLIGHTS = [
    (re.compile(r"(^|\W)(?P<switch>\-\w+)(?![a-zA-Z0-9])"), (frozenset("1"), "32")),
    (re.compile(r"(^|\W)(?P<option>\-\-[\w\-]+)(?![a-zA-Z0-9])"), BOLD_CYAN),
    (re.compile(r"(?P<types>\<[^\>]+\>)"), (frozenset("1"), "33")),
    (re.compile(r"(?P<usage>Usage: )"), (frozenset(), "33")),
]

Span = tuple[int, int, Style]
Segment = tuple[str, Style]


def spans(text: str) -> list[Span]:
    """The highlighted spans of ``text`` in rich's order (pattern by pattern)."""
    out = []
    for pattern, style in _HIGHLIGHTS:
        for m in pattern.finditer(text):
            for name in m.groupdict():
                a, b = m.span(name)
                if a > -1 and b > a:
                    out.append((a, b, style))
    return out


def _combine(*styles: Style) -> Style:
    attrs: frozenset[str] = frozenset()
    colour = ""
    for a, c in styles:
        attrs |= a
        colour = c or colour
    return attrs, colour


def runs(
    text: str, found: list[Span], start: int, line: str, outer: Style, pad: int = 0
) -> list[Segment]:
    """The segments rich renders for ``line`` (from ``text[start:]``; a final ``…`` in
    place of the character there) and ``pad`` spaces of its own: split at every span's
    ends, each span's style over the ones before it, ``outer`` under all."""
    end = start + len(line)
    clipped = [(max(a, start), min(b, end), st) for a, b, st in found if a < end and b > start]
    cuts = {start, end + pad, *(x for a, b, _ in clipped for x in (a, b))}
    body = line + " " * pad
    out = []
    for a, b in itertools.pairwise(sorted(cuts)):
        covering = [st for sa, sb, st in clipped if sa <= a < sb]
        out.append((body[a - start : b - start], _combine(outer, *covering)))
    return out


def render(segments: list[Segment], no_color: bool) -> str:
    """The segments as rich writes them: each styled one in its own SGR sequence."""
    parts = []
    for text, (attrs, colour) in segments:
        codes = sorted(attrs) + ([colour] if colour and not no_color else [])
        parts.append(f"\x1b[{';'.join(codes)}m{text}\x1b[0m" if codes and text else text)
    return "".join(parts)


def padded_text(text: str, width: int, top: int, bottom: int, outer: Style) -> list[list[Segment]]:
    """rich's ``Padding`` (1 left and right, ``top``/``bottom`` blank lines) of a text
    with its highlights, ``outer`` over every segment (``console.print(style=…)``)."""
    found = spans(text)
    blank = [[(" " * width, outer)]] if width else []
    lines = []
    for start, line in pieces(text, width - 2):
        pad = width - 2 - len(line)
        segs = [(" ", outer), *runs(text, found, start, line, outer)]
        segs += [(" " * pad, outer)] if pad else []
        lines.append([*segs, (" ", outer)])
    return blank * top + lines + blank * bottom


def table_lines(table: Table, width: int, styles: list[Style]) -> list[list[Segment]]:
    """A box-less table (typer's option and command grids), ``styles`` per column (the
    column's style over its cells, padding included), texts highlighted."""
    widths = table.widths(width)
    out = []
    for row in table.rows:
        cells = []
        for i, (text, w) in enumerate(zip(row, widths, strict=True)):
            left, right = table._pads(i)
            column, style = table.columns[i], styles[i]
            found = spans(text)
            inner = w - left - right
            lines = []
            for start, line in pieces(text, inner, column.overflow, column.no_wrap):
                segs = [(" " * left, style)] if left else []
                # justify left: the padding is the text's own (one segment with its end)
                segs += runs(text, found, start, line, style, inner - len(line))
                lines.append(segs + ([(" " * right, style)] if right else []))
            cells.append(lines)
        height = max(len(c) for c in cells)
        for c, w, style in zip(cells, widths, styles, strict=True):
            c += [[(" " * w, style)]] * (height - len(c))
        out += [[seg for c in cells for seg in c[k]] for k in range(height)]
    return out


def panel(title: str, body: list[list[Segment]], width: int) -> list[list[Segment]]:
    """rich's rounded ``Panel`` (dim border, title on the left) around ``body``."""
    label = f" {title} "[: width - 4]
    fill = width - 4 - len(label)
    top = [("╭─", DIM), (label, DIM), *([("─" * fill, DIM)] if fill else []), ("─╮", DIM)]
    rows = [[("│", DIM), (" ", NONE), *line, (" ", NONE), ("│", DIM)] for line in body]
    return [top, *rows, [("╰" + "─" * (width - 2) + "╯", DIM)]]
