"""The self-contained HTML calibration report (one page, one or more results).

Input: result mappings in the ``wirecal-result/1`` format (mm, deg) of
:func:`wirecal.io.result_to_dict` / :func:`wirecal.io.load_result_json` (calibrations) or of
``wirecal evaluate --json`` (``kind: evaluation``), optionally with a ``validation`` block
(see :mod:`wirecal.report._validation`), ``iso9283`` and ``registration`` blocks, a
``plausibility`` block (see :mod:`wirecal.report._trust`), a ``rig`` block (see
:mod:`wirecal.report._setup`) and a ``system`` string naming the section. Every block is
optional; a block of the wrong type is a :class:`DataError` naming the result and field.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

from wirecal._errors import DataError
from wirecal._version import __version__
from wirecal.io import atomic_write_text
from wirecal.report import _figures as figs
from wirecal.report._data import is_evaluation, mean, series
from wirecal.report._html import badge, esc, facts, img, page, records_table
from wirecal.report._parameters import correlation_section, parameter_section, residual_section
from wirecal.report._setup import setup_geometry
from wirecal.report._trust import overview_flag, plausibility_section, solver_text
from wirecal.report._validation import (
    errors_section,
    iso_section,
    registration_section,
    validation_quantity,
)


def _title_of(data: Mapping[str, Any], k: int) -> str:
    system = data.get("system")
    if system:
        return str(system)
    model = data.get("model", "result")
    dataset = data.get("dataset")
    return f"{k + 1}. {model}" + (f" — {dataset}" if dataset else "")


def _header(data: Mapping[str, Any]) -> str:
    if is_evaluation(data):
        raw = data.get("robots")
        robots: Mapping[str, Any] = raw if isinstance(raw, Mapping) else {}
        pairs = [
            ("kind", "evaluation only (no identification)"),
            ("robot before", robots.get("before")),
            ("robot after", robots.get("after")),
            ("dataset", data.get("dataset") or None),
            ("measured rows", data.get("n_poses")),
            ("units", f"{data.get('length_unit', 'mm')}, {data.get('angle_unit', 'deg')}"),
        ]
        return facts([(k, v) for k, v in pairs if v is not None])
    ok = data.get("success")
    status = badge("converged" if ok else "not converged", "ok" if ok else "bad")
    method = data.get("method")
    loss = data.get("loss")
    pairs = [
        ("model", data.get("model")),
        ("method", f"{method} (loss {loss})" if loss else method),
        ("solver", solver_text(data.get("message"), ok)),
        ("dataset", data.get("dataset") or None),
        ("poses", data.get("n_poses")),
        ("residuals", data.get("n_residuals")),
        ("function evaluations", data.get("nfev")),
        ("units", f"{data.get('length_unit', 'mm')}, {data.get('angle_unit', 'deg')}"),
    ]
    verdict = overview_flag(data)
    if verdict is not None and verdict != "ok":
        status += " " + badge(f"implausible: {verdict}", "bad")
    return f"<p>{status}</p>" + facts([(k, v) for k, v in pairs if v is not None])


def _setup_section(
    data: Mapping[str, Any], k: int, n_drawn: int, seen: dict[str, tuple[int, str]]
) -> str:
    """The set-up figure; a link instead when an earlier section drew the same one (same
    robot, poses and instrument), which keeps the page short and small."""
    where = f"results[{k}]"
    try:
        geometry = setup_geometry(data, n_drawn)
    except DataError as exc:
        raise DataError(f"{where}: {exc}") from None
    if geometry is None:
        return ""
    fig = figs.setup_figure(geometry)
    n_wires = len(geometry.wire_names)
    if n_wires:
        what = (
            f", rig {geometry.rig_name}, {n_wires} wire{'s' if n_wires != 1 else ''}; dashed "
            "lines run from each wire anchor to the drawn TCPs"
        )
    elif geometry.tracker is not None:
        what = "; the tracker at the origin of the measurement frame of the result (rig.x … z)"
    else:
        what = "; no instrument in this result"
    caption = (
        f"Nominal robot at {geometry.drawn.size} of {geometry.tcp.shape[0]} calibration poses "
        f"(world frame, mm){what}."
    )
    uri = figs.figure_to_data_uri(fig)
    if uri in seen:
        first, title = seen[uri]
        return (
            f'<h3>Measurement set-up</h3><p class="note">The same robot poses and instrument as '
            f'in <a href="#setup-{first + 1}">{esc(title)}</a>.</p>'
        )
    seen[uri] = (k, _title_of(data, k))
    alt = f"measurement set-up in 3D and in plan: {figs.figure_axes_text(fig)}"
    return f'<h3 id="setup-{k + 1}">Measurement set-up</h3>' + img(uri, alt, caption)


def _section(
    data: Mapping[str, Any], k: int, n_drawn: int, seen: dict[str, tuple[int, str]]
) -> str:
    where = f"results[{k}]"
    return (
        f'<section id="result-{k + 1}"><h2>{esc(_title_of(data, k))}</h2>'
        + _header(data)
        + plausibility_section(data, where)
        + errors_section(data, where)
        + iso_section(data, where)
        + registration_section(data, where)
        + residual_section(data, where)
        + parameter_section(data, where)
        + correlation_section(data, where)
        + _setup_section(data, k, n_drawn, seen)
        + "</section>"
    )


def _overview(results: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for k, d in enumerate(results):
        raw = d.get("residuals")
        res: Mapping[str, Any] = raw if isinstance(raw, Mapping) else {}
        val = d.get("validation") if isinstance(d.get("validation"), Mapping) else None
        row: dict[str, Any] = {
            "result": _title_of(d, k),
            "model": d.get("model"),
            "poses": d.get("n_poses"),
            "rank": (d.get("identifiability") or {}).get("rank"),
            "residual RMS before [mm]": res.get("before_rms_mm"),
            "residual RMS after [mm]": res.get("after_rms_mm"),
        }
        if any(isinstance(r.get("plausibility"), Mapping) for r in results):
            row["plausibility"] = overview_flag(d)
        if val is not None:
            where = f"results[{k}] validation"
            row["validation quantity"] = validation_quantity(val)
            row["validation mean before [mm]"] = mean(series(val, "per_pose_before_mm", where))
            row["validation mean after [mm]"] = mean(series(val, "per_pose_after_mm", where))
        rows.append(row)
    return rows


def render_report(
    results: Sequence[Mapping[str, Any]],
    title: str = "wirecal calibration report",
    summary_table: list[dict[str, Any]] | None = None,
    *,
    n_drawn_poses: int = 4,
    summary_note: str | None = None,
) -> str:
    """The HTML text of a self-contained report (figures embedded as base64 PNG).

    Parameters
    ----------
    results : sequence of mappings
        ``wirecal-result/1`` mappings (mm, deg), one section each.
    title : str
        Page title.
    summary_table : list of dict, optional
        Rows shown as one table on top (e.g. the Table 1 analogue: system, distance and
        position max/mean/std before/after [mm]); columns are the keys in first-seen order.
        Without it, a page with several results gets an overview table.
    summary_note : str, optional
        A sentence under the summary table that says what its columns are.
    n_drawn_poses : int
        Calibration poses drawn as robot polylines in each set-up figure.

    Raises
    ------
    DataError
        A block of the wrong type or shape (the message names ``results[k]`` and the field).
    """
    if isinstance(results, Mapping):
        results = [results]
    if not results:
        raise DataError("report: expected at least one result")
    for k, d in enumerate(results):
        if not isinstance(d, Mapping):
            raise DataError(f"results[{k}]: expected a result mapping, got {type(d).__name__}")
    if summary_table is not None and (
        not isinstance(summary_table, list)
        or not all(isinstance(r, Mapping) for r in summary_table)
    ):
        raise DataError("report: summary_table: expected a list of mappings")
    seen: dict[str, tuple[int, str]] = {}
    sections = [_section(d, k, n_drawn_poses, seen) for k, d in enumerate(results)]
    body = f"<h1>{esc(title)}</h1>"
    body += (
        f'<p class="sub">{len(results)} result{"s" if len(results) > 1 else ""}; '
        "lengths in mm, angles in degrees.</p>"
    )
    if summary_table is not None:
        body += "<h3>Summary</h3>" + records_table(summary_table, 3)
        if summary_note:
            body += f'<p class="note">{esc(summary_note)}</p>'
    elif len(results) > 1:
        body += "<h3>Overview</h3>" + records_table(_overview(results), 3)
    if len(results) > 1:
        links = "".join(
            f'<li><a href="#result-{k + 1}">{esc(_title_of(d, k))}</a></li>'
            for k, d in enumerate(results)
        )
        body += f"<nav><ul>{links}</ul></nav>"
    body += "".join(sections)
    return page(title, body, f"Generated by wirecal {__version__}.")


def write_report(
    path: str | os.PathLike[str],
    results: Sequence[Mapping[str, Any]],
    title: str = "wirecal calibration report",
    summary_table: list[dict[str, Any]] | None = None,
    *,
    n_drawn_poses: int = 4,
    summary_note: str | None = None,
) -> None:
    """Render the report (see :func:`render_report`) and write it atomically to ``path``."""
    text = render_report(
        results,
        title,
        summary_table,
        n_drawn_poses=n_drawn_poses,
        summary_note=summary_note,
    )
    atomic_write_text(path, text)
