"""What decides whether a result can be trusted, in words: the solver's stopping reason, the
plausibility block (parameters beyond their tolerance, with the likely cause) and the
flags of the parameter table.

The ``plausibility`` block of a result (``wirecal-result/1``, mm and degrees)::

    plausibility: {ok: bool, summary: str,
                   flags: [{name, unit, change, tolerance, std, cause, text}]}

Older results have no such block; their sections render as before.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from wirecal._errors import DataError
from wirecal.report._html import badge, esc, table

#: The solver's stopping reasons (scipy.optimize.least_squares and MINPACK wording) in the
#: words of a calibration report; matched by the key the message contains.
_STOP_REASONS = (
    ("`ftol` and `xtol`", "converged: the cost and the parameters stopped changing"),
    ("ftol", "converged: the cost stopped changing"),
    ("relative reductions", "converged: the cost stopped changing"),
    ("xtol", "converged: the parameter step became negligible"),
    ("relative error between two consecutive", "converged: the parameter step became negligible"),
    ("gtol", "converged: the gradient vanished"),
    ("cosine of the angle", "converged: the gradient vanished"),
    ("maximum number of function evaluations", "stopped at the function-evaluation limit"),
    ("number of calls", "stopped at the function-evaluation limit"),
)


def solver_text(message: Any, success: Any) -> str | None:
    """The solver's stopping reason in plain words (no solver jargon), or ``None``."""
    if message is None or message == "":
        return None
    text = str(message)
    for key, words in _STOP_REASONS:
        if key in text:
            if success is False and words.startswith("converged"):
                return "stopped before convergence"
            return words
    # an unknown wording: without the solver's option names in backquotes
    plain = " ".join(text.replace("`", "").split())
    return ("stopped: " if success is False else "") + plain


def _flags_of(block: Mapping[str, Any], where: str) -> list[Mapping[str, Any]]:
    flags = block.get("flags") or []
    if not isinstance(flags, list) or not all(isinstance(f, Mapping) for f in flags):
        raise DataError(f"{where}: field 'plausibility.flags': expected a list of mappings")
    return flags


def plausibility_section(data: Mapping[str, Any], where: str) -> str:
    """The plausibility verdict: a red box naming every flagged parameter with its change,
    tolerance, standard deviation, likely cause and explanation; a one-line green note when
    every change is within its tolerance; nothing for results without the block."""
    block = data.get("plausibility")
    if block is None:
        return ""
    if not isinstance(block, Mapping):
        raise DataError(f"{where}: field 'plausibility': expected a mapping")
    flags = _flags_of(block, where)
    summary = block.get("summary")
    if block.get("ok") is True and not flags:
        text = summary or "every identified change is within its tolerance"
        return f'<div class="okbox"><p>{badge("plausible", "ok")} {esc(text)}</p></div>'
    n = len(flags)
    head = (
        f"Implausible result: {n} parameter{'s' if n != 1 else ''} beyond tolerance"
        if n
        else "Implausible result"
    )
    out = f'<div class="alert" id="plausibility"><h3>⚠ {esc(head)}</h3>'
    if summary:
        out += f'<p class="key">{esc(summary)}</p>'
    if flags:
        rows = [
            [
                f.get("name"),
                f.get("unit"),
                f.get("change"),
                f.get("tolerance"),
                f.get("std"),
                f.get("cause"),
                f.get("text"),
            ]
            for f in flags
        ]
        out += table(
            ["parameter", "unit", "change", "tolerance", "std", "likely cause", "why"],
            rows,
            digits=3,
            cls="flags",
        )
    out += (
        '<p class="note">Do not drive a robot with these values before the cause is '
        "removed (frame or tool left free, data, or model).</p></div>"
    )
    return out


def parameter_flag(p: Mapping[str, Any]) -> tuple[str, str]:
    """(HTML of the flag cell, row class) of one parameter entry: beyond tolerance, or its
    standard deviation beyond tolerance (poorly determined), or nothing."""
    if p.get("exceeds_tolerance") is True:
        return badge("beyond tolerance", "bad"), "flag"
    if p.get("std_exceeds_tolerance") is True:
        return badge("std beyond tolerance", "fixed"), ""
    return "", ""


def overview_flag(data: Mapping[str, Any]) -> str | None:
    """The overview cell of a result's plausibility: "ok", "N flagged", or ``None``."""
    block = data.get("plausibility")
    if not isinstance(block, Mapping):
        return None
    flags = block.get("flags") or []
    n = len(flags) if isinstance(flags, list) else 0
    if block.get("ok") is True and n == 0:
        return "ok"
    return f"{n} flagged" if n else "flagged"
