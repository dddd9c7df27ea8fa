"""Plain-text tables and panels laid out the way rich lays them out (issue 17.1).

``wirecal robots`` and ``wirecal --help`` print without importing typer or rich when the
output is not a terminal: importing them costs more than the whole command (~0.15 s of
CPU for rich alone). This module reproduces, for exactly the layouts those two commands
use, rich's word wrapping (``rich._wrap.divide_line``), column widths
(``Table._calculate_column_widths``: measure, collapse, expand with ratios), cell padding,
boxes and panel titles. It handles only text whose every character is one cell wide and
that rich would print as written (no markup, emoji codes or control characters):
:func:`printable` says so, and the caller falls back to rich otherwise. The tests compare
its output with rich's and typer's byte for byte, so the two cannot drift apart.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Sequence

_WORD = re.compile(r"\s*\S+\s*")
_TRAILING_SPACE = re.compile(r"\s*$")
#: What rich would read as an emoji code (``:name:``) or as console markup.
_SPECIAL = re.compile(r":\S*?:|\[|\\")

#: rich.box.HEAVY_HEAD and rich.box.ROUNDED, the rows used here.
HEAVY_HEAD = {"top": "┏━┳┓", "head": "┃┃┃", "head_row": "┡━╇┩", "body": "│││", "bottom": "└─┴┘"}
ROUNDED = {"top": "╭─╮", "side": "│", "bottom": "╰─╯"}


def printable(text: str, *, markup: bool = False) -> bool:
    """Whether rich prints ``text`` as written, one cell per character (what this module
    can lay out); ``markup``: the text is also read as console markup (typer's helps)."""
    for c in text:
        o = ord(c)
        if o < 0x20 or 0x7F <= o < 0xA0:
            return False  # control characters: newlines, tabs, escapes
        if o >= 0x300 and not (0x2000 <= o < 0x2190 or 0x2200 <= o < 0x2300):
            return False  # wide, combining or other scripts: rich's cell table decides
    if ":" in text and re.search(r":\S*?:", text):
        return False
    return not (markup and _SPECIAL.search(text))


def wrap(text: str, width: int, overflow: str = "fold", no_wrap: bool = False) -> list[str]:
    """``text`` (one line) wrapped as rich's ``Text.wrap`` does, each line padded to
    ``width``."""
    return [p.ljust(width) for _, p in pieces(text, width, overflow, no_wrap)]


def pieces(text: str, width: int, overflow: str = "fold", no_wrap: bool = False):
    """The lines of ``text`` wrapped as rich's ``Text.wrap`` does, unpadded, each with the
    offset in ``text`` it starts at (``(offset, line)``)."""
    if no_wrap:
        bounds = [0, len(text)]
    else:
        bounds = [0, *_divide_line(text, width, fold=overflow == "fold"), len(text)]
    out = []
    for a, b in itertools.pairwise(bounds):
        p = text[a:b] if no_wrap else _rstrip_end(text[a:b], width)
        if len(p) > width:
            p = p[: width - 1] + "…" if overflow == "ellipsis" else p[:width]
        out.append((a, p))
    return out


def _rstrip_end(text: str, width: int) -> str:
    excess = len(text) - width
    if excess > 0:
        spaces = len(_TRAILING_SPACE.search(text).group(0))  # type: ignore[union-attr]
        text = text[: len(text) - min(spaces, excess)]
    return text


def _divide_line(text: str, width: int, fold: bool) -> list[int]:
    breaks: list[int] = []
    offset = 0
    for m in _WORD.finditer(text):
        start, word = m.start(), m.group(0)
        length = len(word.rstrip())
        if width - offset >= length:
            offset += len(word)
        elif length > width:
            if fold:
                chunks = [word[i : i + width] for i in range(0, len(word), width)]
                for k, chunk in enumerate(chunks):
                    if start:
                        breaks.append(start)
                    if k == len(chunks) - 1:
                        offset = len(chunk)
                    else:
                        start += len(chunk)
            else:
                if start:
                    breaks.append(start)
                offset = len(word)
        elif offset and start:
            breaks.append(start)
            offset = len(word)
    return breaks


class Unmeasured(str):
    """A cell rich cannot measure in advance (typer puts an option's help in a
    ``Columns``): it claims the whole width until the columns collapse; drawn as text."""


class Column:
    """A table column as rich's ``Column``: fixed ``width``, ``ratio``, wrapping."""

    def __init__(
        self,
        header: str = "",
        *,
        width: int | None = None,
        ratio: int | None = None,
        no_wrap: bool = False,
        overflow: str = "ellipsis",
    ) -> None:
        self.header, self.width, self.ratio = header, width, ratio
        self.no_wrap, self.overflow = no_wrap, overflow


class Table:
    """A table of plain-text cells with rich's ``Table`` layout (padding ``(0, 1)``)."""

    def __init__(
        self,
        columns: Sequence[Column],
        rows: Sequence[Sequence[str]],
        *,
        box: dict[str, str] | None = None,
        show_header: bool = True,
        pad_edge: bool = True,
        expand: bool = False,
        title: str | None = None,
    ) -> None:
        self.columns, self.rows, self.box = columns, rows, box
        self.show_header, self.pad_edge, self.expand, self.title = (
            show_header,
            pad_edge,
            expand,
            title,
        )

    def _pads(self, i: int) -> tuple[int, int]:
        left = right = 1
        if not self.pad_edge:
            left = 0 if i == 0 else left
            right = 0 if i == len(self.columns) - 1 else right
        return left, right

    def _cells(self, i: int) -> list[str]:
        head = [self.columns[i].header] if self.show_header else []
        return head + [row[i] for row in self.rows]

    @property
    def extra_width(self) -> int:
        return 2 + len(self.columns) - 1 if self.box else 0

    def _measure(self, i: int, max_width: int) -> tuple[int, int]:
        """rich's ``Table._measure_column`` for cells of text in padding."""
        if max_width < 1:
            return 0, 0
        pad = sum(self._pads(i))
        column = self.columns[i]
        if column.width is not None:
            w = min(column.width + pad, max_width)
            return w, w
        lows, highs = [], []
        for cell in self._cells(i):
            if max_width - pad < 1:
                lo, hi = max_width, max_width
            elif isinstance(cell, Unmeasured):
                lo, hi = 0, max_width
            else:
                lo, hi = _text_measure(cell, max_width)
                lo, hi = min(lo + pad, max_width), min(hi + pad, max_width)
            lo, hi = _limit(_normalize(lo, hi), max_width)
            lo, hi = (0, 0) if hi < 1 else _normalize(lo, hi)
            lows.append(lo)
            highs.append(hi)
        return _limit((max(lows) if lows else 1, max(highs) if highs else max_width), max_width)

    def widths(self, max_width: int) -> list[int]:
        """rich's ``Table._calculate_column_widths`` (``max_width`` without the borders)."""
        n = len(self.columns)
        ranges = [self._measure(i, max_width) for i in range(n)]
        widths = [hi or 1 for _, hi in ranges]
        if self.expand:
            flexible = [c.ratio is not None for c in self.columns]
            ratios = [c.ratio or 0 for c, f in zip(self.columns, flexible, strict=True) if f]
            if any(ratios):
                fixed = [0 if f else hi for (_, hi), f in zip(ranges, flexible, strict=True)]
                minimum = [
                    (c.width or 1) + sum(self._pads(i))
                    for i, c in enumerate(self.columns)
                    if flexible[i]
                ]
                flex = iter(_ratio_distribute(max_width - sum(fixed), ratios, minimum))
                for i in range(n):
                    if flexible[i]:
                        widths[i] = fixed[i] + next(flex)
        total = sum(widths)
        if total > max_width:
            wrapable = [c.width is None and not c.no_wrap for c in self.columns]
            widths = _collapse(widths, wrapable, max_width)
            total = sum(widths)
            if total > max_width:
                widths = _ratio_reduce(total - max_width, [1] * n, widths, widths)
                total = sum(widths)
            widths = [self._measure(i, w)[1] or 0 for i, w in enumerate(widths)]
        if total < max_width and self.expand:
            pads = _ratio_distribute(max_width - total, widths)
            widths = [w + p for w, p in zip(widths, pads, strict=True)]
        return widths

    def render(self, max_width: int, styled: bool = False) -> list[str]:
        """The table's lines (title first) at most ``max_width`` cells wide; ``styled``:
        with rich's default table styles as ANSI codes (title italic, header bold), as
        rich writes them to a terminal, each segment on its own."""
        widths = self.widths(max_width - self.extra_width)
        table_width = sum(widths) + self.extra_width
        title = _sgr(ITALIC if styled else "")
        out = [title(line) for line in wrap(self.title, table_width)] if self.title else []
        box = self.box
        if box:
            out.append(box["top"][0] + box["top"][2].join(box["top"][1] * w for w in widths))
            out[-1] += box["top"][3]
        rows = ([[c.header for c in self.columns]] if self.show_header else []) + [
            [str(c) for c in r] for r in self.rows
        ]
        for k, row in enumerate(rows):
            header = self.show_header and k == 0
            style = _sgr(BOLD if styled and header else "")
            cells = []
            for i, (text, w) in enumerate(zip(row, widths, strict=True)):
                left, right = self._pads(i)
                column = self.columns[i]
                inner = wrap(text, w - left - right, column.overflow, column.no_wrap)
                cells.append([style(" " * left) + style(x) + style(" " * right) for x in inner])
            height = max(len(c) for c in cells)
            for c, w in zip(cells, widths, strict=True):
                blank = [style(" " * w)] * (height - len(c))
                c[:] = blank + c if header else c + blank
            edge = box["head"] if box and header else box["body"] if box else None
            for line in range(height):
                parts = [c[line] for c in cells]
                out.append(edge[0] + edge[1].join(parts) + edge[2] if edge else "".join(parts))
            if box and header:
                h = box["head_row"]
                out.append(h[0] + h[2].join(h[1] * w for w in widths) + h[3])
        if box:
            b = box["bottom"]
            out.append(b[0] + b[2].join(b[1] * w for w in widths) + b[3])
        return out


#: SGR parameters of rich's default ``table.title`` and ``table.header`` styles.
ITALIC, BOLD = "3", "1"


def _sgr(code: str):
    """A segment of text as rich writes it with a style of SGR ``code`` (none: as is)."""
    if not code:
        return lambda text: text
    return lambda text: f"\x1b[{code}m{text}\x1b[0m" if text else ""


def panel(title: str, table: Table, width: int) -> list[str]:
    """A rich ``Panel`` (rounded box, padding ``(0, 1)``, title on the left, expanded to
    ``width``) around ``table``."""
    inner = width - 4
    body = [line.ljust(inner)[:inner] for line in table.render(inner)]
    label = f" {title} "[: width - 4]
    top = ROUNDED["top"][0] + "─" + label.ljust(width - 4, "─") + "─" + ROUNDED["top"][2]
    side = ROUNDED["side"]
    bottom = ROUNDED["bottom"][0] + ROUNDED["bottom"][1] * (width - 2) + ROUNDED["bottom"][2]
    return [top, *(f"{side} {line} {side}" for line in body), bottom]


def padded(text: str, width: int, top: int, bottom: int) -> list[str]:
    """``text`` wrapped in rich's ``Padding`` of one cell left and right, ``top`` and
    ``bottom`` blank lines, ``width`` cells wide."""
    lines = [f" {line} " for line in wrap(text, width - 2)]
    return [" " * width] * top + lines + [" " * width] * bottom


def _text_measure(text: str, max_width: int) -> tuple[int, int]:
    lines = text.splitlines()
    hi = max((len(line) for line in lines), default=0)
    words = text.split()
    lo = max((len(w) for w in words), default=hi)
    lo, hi = _limit(_normalize(lo, hi), max_width)
    return (0, 0) if hi < 1 else _normalize(lo, hi)


def _normalize(lo: int, hi: int) -> tuple[int, int]:
    lo = min(max(0, lo), hi)
    return max(0, lo), max(0, max(lo, hi))


def _limit(m: tuple[int, int], width: int) -> tuple[int, int]:
    return min(m[0], width), min(m[1], width)


def _collapse(widths: list[int], wrapable: list[bool], max_width: int) -> list[int]:
    total = sum(widths)
    excess = total - max_width
    if any(wrapable):
        while total and excess > 0:
            top = max(w for w, a in zip(widths, wrapable, strict=True) if a)
            second = max(w if a and w != top else 0 for w, a in zip(widths, wrapable, strict=True))
            ratios = [1 if (w == top and a) else 0 for w, a in zip(widths, wrapable, strict=True)]
            if not any(ratios) or not top - second:
                break
            most = [min(excess, top - second)] * len(widths)
            widths = _ratio_reduce(excess, ratios, most, widths)
            total = sum(widths)
            excess = total - max_width
    return widths


def _ratio_reduce(total: int, ratios: list[int], maximums: list[int], values: list[int]):
    ratios = [r if m else 0 for r, m in zip(ratios, maximums, strict=True)]
    total_ratio = sum(ratios)
    if not total_ratio:
        return values[:]
    remaining = total
    out = []
    for r, m, v in zip(ratios, maximums, values, strict=True):
        if r and total_ratio > 0:
            given = min(m, round(r * remaining / total_ratio))
            out.append(v - given)
            remaining -= given
            total_ratio -= r
        else:
            out.append(v)
    return out


def _ratio_distribute(total: int, ratios: list[int], minimums: list[int] | None = None):
    if minimums:
        ratios = [r if m else 0 for r, m in zip(ratios, minimums, strict=True)]
    total_ratio = sum(ratios)
    remaining = total
    out = []
    for r, m in zip(ratios, minimums or [0] * len(ratios), strict=True):
        if total_ratio > 0:  # rich rounds the float quotient up: math.ceil, as -(-x // 1)
            given = max(m, int(-(-(r * remaining / total_ratio) // 1)))
        else:
            given = remaining
        out.append(given)
        total_ratio -= r
        remaining -= given
    return out
