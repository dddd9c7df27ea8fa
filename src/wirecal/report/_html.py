"""HTML building blocks: escaping, number formatting, tables and the page style.

Every string that comes from data goes through :func:`esc`; the page uses no external
resource (no web fonts, scripts or style sheets), so it opens offline.
"""

from __future__ import annotations

import html
import math
from collections.abc import Mapping, Sequence
from typing import Any

CSS = """
:root { --ink:#30343f; --muted:#6b7280; --line:#e3e5ea; --head:#f0f2f5; --accent:#00798c; }
* { box-sizing: border-box; }
body { margin:0; background:#eef0f3; color:var(--ink);
  font: 14px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial,
  sans-serif; }
main { max-width:1180px; margin:0 auto; padding:28px 36px 48px; background:#fff;
  min-height:100vh; }
h1 { font-size:24px; margin:0 0 4px; }
h2 { font-size:19px; margin:36px 0 8px; padding-top:12px; border-top:3px solid var(--accent); }
h3 { font-size:15px; margin:22px 0 6px; color:#1f2430; }
p.sub, p.note, .muted { color:var(--muted); }
p.note { font-size:13px; margin:4px 0 10px; }
nav ul { margin:6px 0 0; padding-left:20px; }
table { border-collapse:collapse; font-size:13px; margin:6px 0 14px; }
th, td { padding:4px 10px; border-bottom:1px solid var(--line); vertical-align:top; }
td { overflow-wrap:break-word; }
th { background:var(--head); text-align:left; font-weight:600; }
th.num { text-align:right; }
td.num { text-align:right; font-variant-numeric:tabular-nums; white-space:nowrap; }
tbody tr:nth-child(even) td { background:#fafbfc; }
table.facts th { background:none; color:var(--muted); font-weight:500; }
.wrap { overflow-x:auto; }
.cols { display:flex; flex-wrap:wrap; gap:10px 36px; align-items:flex-start; }
figure { margin:10px 0 18px; }
figure img { display:block; max-width:100%; height:auto; border:1px solid var(--line);
  border-radius:4px; }
figcaption { font-size:12px; color:var(--muted); margin-top:4px; }
.badge { display:inline-block; padding:0 7px; border-radius:9px; font-size:12px; }
.ok, .identified { background:#e1f3ec; color:#17694a; }
.bad { background:#fbe4e6; color:#a0192b; }
.fixed { background:#fdf1d8; color:#8a5a00; }
.notfree { background:#eceef2; color:#5b6170; }
ul.notes { margin:4px 0 12px; padding-left:20px; }
.alert { border:2px solid #a0192b; background:#fdf2f3; border-radius:6px; padding:8px 16px;
  margin:12px 0 16px; }
.alert h3 { color:#a0192b; margin-top:6px; }
.okbox { border:1px solid #9fd3bf; background:#f3fbf7; border-radius:6px; padding:4px 16px;
  margin:12px 0 16px; }
tbody tr.flag td { background:#fbe4e6; }
p.key { font-weight:600; }
code { font: 12px ui-monospace, SFMono-Regular, Menlo, Consolas, monospace; }
footer { margin-top:40px; font-size:12px; color:var(--muted); }
"""


def esc(value: Any) -> str:
    """HTML-escaped text of ``value`` (quotes included, safe in attributes)."""
    return html.escape(str(value), quote=True)


def is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def fmt(value: Any, digits: int = 3) -> str:
    """Escaped text of a table cell: numbers with ``digits`` decimals (scientific for very
    small or large magnitudes), ``None``/NaN as a dash, booleans as yes/no."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            return "—"
        a = abs(value)
        if a == 0.0:
            return f"{0.0:.{digits}f}"  # no "-0.000"
        if a < 10.0 ** (-digits) or a >= 1e7:
            return f"{value:.{max(digits - 1, 2)}e}"
        return f"{value:.{digits}f}"
    if isinstance(value, list | tuple):
        return esc(", ".join(fmt_plain(v, digits) for v in value))
    return esc(value)


def fmt_plain(value: Any, digits: int = 3) -> str:
    """Like :func:`fmt` but unescaped (for joining before escaping)."""
    if isinstance(value, str):
        return value
    return html.unescape(fmt(value, digits))


def table(
    headers: Sequence[str],
    rows: Sequence[Sequence[Any]],
    *,
    digits: int | Sequence[int] = 3,
    cls: str = "",
    raw_cols: Sequence[int] = (),
    row_digits: Sequence[int] | None = None,
    row_classes: Sequence[str] | None = None,
) -> str:
    """An HTML table; numeric cells right-aligned.

    ``digits`` is one precision or one per column; ``row_digits`` (one per row) overrides it
    for the numeric cells of a row (parameters in mm and in degrees). ``raw_cols`` are
    columns whose cells are already HTML (badges); every other cell is formatted with
    :func:`fmt` (which escapes). ``row_classes`` (one per row, "" for none) marks rows, e.g.
    ``"flag"`` for a parameter beyond its tolerance.
    """
    ndig = [digits] * len(headers) if isinstance(digits, int) else list(digits)
    numeric = [
        any(is_number(r[c]) for r in rows if c < len(r)) and c not in raw_cols
        for c in range(len(headers))
    ]
    head = "".join(
        f'<th class="num">{esc(h)}</th>' if numeric[c] else f"<th>{esc(h)}</th>"
        for c, h in enumerate(headers)
    )
    body = []
    for k, r in enumerate(rows):
        cells = []
        for c in range(len(headers)):
            v = r[c] if c < len(r) else None
            d = row_digits[k] if row_digits is not None else ndig[c]
            text = v if c in raw_cols else fmt(v, d)
            cells.append(f'<td class="num">{text}</td>' if numeric[c] else f"<td>{text}</td>")
        rc = row_classes[k] if row_classes is not None else ""
        body.append((f'<tr class="{esc(rc)}">' if rc else "<tr>") + "".join(cells) + "</tr>")
    attr = f' class="{esc(cls)}"' if cls else ""
    return (
        f'<div class="wrap"><table{attr}><thead><tr>{head}</tr></thead>'
        f"<tbody>{''.join(body)}</tbody></table></div>"
    )


def facts(pairs: Sequence[tuple[str, Any]], digits: int = 4) -> str:
    """A two-column key/value table (keys escaped, values through :func:`fmt`)."""
    rows = "".join(
        f'<tr><th>{esc(k)}</th><td class="{"num" if is_number(v) else ""}">'
        f"{fmt(v, digits)}</td></tr>"
        for k, v in pairs
    )
    return f'<table class="facts"><tbody>{rows}</tbody></table>'


def mapping_table(data: Mapping[str, Any], digits: int = 3) -> str:
    """A statistics mapping as a table: ``{row: {col: value}}`` as a grid, a flat mapping as
    key/value rows."""
    if data and all(isinstance(v, Mapping) for v in data.values()):
        cols: list[str] = []
        for v in data.values():
            cols += [str(k) for k in v if str(k) not in cols]
        rows = [[str(k), *(v.get(c) for c in cols)] for k, v in data.items()]
        return table(["", *cols], rows, digits=digits)
    return facts([(str(k), v) for k, v in data.items()], digits)


def records_table(records: Sequence[Mapping[str, Any]], digits: int = 3) -> str:
    """Rows of dicts as one table; columns are the union of the keys in first-seen order."""
    cols: list[str] = []
    for rec in records:
        cols += [str(k) for k in rec if str(k) not in cols]
    rows = [[rec.get(c) for c in cols] for rec in records]
    return table(cols, rows, digits=digits)


def badge(text: str, cls: str) -> str:
    return f'<span class="badge {esc(cls)}">{esc(text)}</span>'


def img(uri: str, alt: str, caption: str = "") -> str:
    cap = f"<figcaption>{esc(caption)}</figcaption>" if caption else ""
    return f'<figure><img src="{esc(uri)}" alt="{esc(alt)}">{cap}</figure>'


def page(title: str, body: str, footer: str) -> str:
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{esc(title)}</title><style>{CSS}</style></head>"
        f"<body><main>{body}<footer>{esc(footer)}</footer></main></body></html>\n"
    )
