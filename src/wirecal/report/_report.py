"""The self-contained HTML calibration report (one page, one or more results).

Input: result mappings in the ``wirecal-result/1`` format (mm, deg) of
:func:`wirecal.io.result_to_dict` / :func:`wirecal.io.load_result_json`, optionally with a
``validation`` block (``per_pose_before_mm``, ``per_pose_after_mm``, ``distance_before_mm``,
``distance_after_mm``, ``stats``), a ``rig`` block (see :mod:`wirecal.report._setup`) and a
``system`` string naming the section. Every block is optional; a block of the wrong type is
a :class:`DataError` naming the result and field.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from wirecal import __version__
from wirecal._errors import DataError
from wirecal.io import atomic_write_text
from wirecal.report import _figures as figs
from wirecal.report._html import (
    badge,
    esc,
    facts,
    fmt,
    img,
    mapping_table,
    page,
    records_table,
    table,
)
from wirecal.report._setup import setup_geometry

_STATUS_CLASS = {"identified": "identified", "fixed": "fixed", "not free": "notfree"}
_PARAM_DIGITS = {"mm": 4, "deg": 5}


def _block(data: Mapping[str, Any], key: str, where: str) -> Mapping[str, Any] | None:
    value = data.get(key)
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise DataError(f"{where}: field '{key}': expected a mapping, got {type(value).__name__}")
    return value


def _series(block: Mapping[str, Any] | None, key: str, where: str) -> NDArray[np.float64] | None:
    """A list of numbers (``None`` = NaN) from ``block[key]``; ``None`` when absent."""
    if block is None or block.get(key) is None:
        return None
    value = block[key]
    if not isinstance(value, list) or not all(
        v is None or (isinstance(v, int | float) and not isinstance(v, bool)) for v in value
    ):
        raise DataError(f"{where}: field '{key}': expected a list of numbers")
    return np.array([np.nan if v is None else v for v in value], dtype=float)


def _title_of(data: Mapping[str, Any], k: int) -> str:
    system = data.get("system")
    if system:
        return str(system)
    model = data.get("model", "result")
    dataset = data.get("dataset")
    return f"{k + 1}. {model}" + (f" — {dataset}" if dataset else "")


def _mean(values: NDArray[np.float64] | None) -> float | None:
    if values is None or not np.any(np.isfinite(values)):
        return None
    return float(np.nanmean(values))


def _header(data: Mapping[str, Any]) -> str:
    ok = data.get("success")
    status = badge("converged" if ok else "not converged", "ok" if ok else "bad")
    method = data.get("method")
    loss = data.get("loss")
    pairs = [
        ("model", data.get("model")),
        ("method", f"{method} (loss {loss})" if loss else method),
        ("message", data.get("message")),
        ("dataset", data.get("dataset") or None),
        ("poses", data.get("n_poses")),
        ("residuals", data.get("n_residuals")),
        ("function evaluations", data.get("nfev")),
        ("units", f"{data.get('length_unit', 'mm')}, {data.get('angle_unit', 'deg')}"),
    ]
    return f"<p>{status}</p>" + facts([(k, v) for k, v in pairs if v is not None])


def _errors_section(data: Mapping[str, Any], where: str) -> str:
    val = _block(data, "validation", where)
    if val is not None:
        before = _series(val, "per_pose_before_mm", f"{where} validation")
        after = _series(val, "per_pose_after_mm", f"{where} validation")
        dist_b = _series(val, "distance_before_mm", f"{where} validation")
        dist_a = _series(val, "distance_after_mm", f"{where} validation")
        head = "<h3>Validation: error per point before and after calibration</h3>"
        caption = "Validation poses, not used in the fit (cf. Fig. 8 of Luo et al. 2017)."
        xlabel = "validation point"
        label = "position error"
    else:
        res = _block(data, "residuals", where)
        before = _series(res, "per_pose_before_mm", f"{where} residuals")
        after = _series(res, "per_pose_after_mm", f"{where} residuals")
        dist_b = dist_a = None
        head = "<h3>Calibration poses: residual per pose before and after</h3>"
        caption = (
            "No validation block in this result: RMS residual per calibration pose "
            "(these poses were used in the fit, so this is not an accuracy figure)."
        )
        xlabel = "calibration pose"
        label = "residual RMS"
    have = any(v is not None and v.size for v in (before, after, dist_b, dist_a))
    if not have:
        return head + '<p class="note">No per-point errors in this result.</p>'
    fig = figs.validation_figure(
        before if before is not None else [],
        after if after is not None else [],
        dist_b,
        dist_a,
        position_label=label,
        xlabel=xlabel,
    )
    out = head + img(figs.figure_to_data_uri(fig), "error per point before and after", caption)
    rows = []
    for what, b, a in ((label, before, after), ("distance error", dist_b, dist_a)):
        if b is None and a is None:
            continue
        for tag, v in (("before", b), ("after", a)):
            if v is not None and np.any(np.isfinite(v)):
                av = np.abs(v[np.isfinite(v)])
                sd = float(np.std(av, ddof=1)) if av.size > 1 else None
                rows.append([what, tag, av.size, float(av.max()), float(av.mean()), sd])
    if rows:
        out += table(["quantity", "", "n", "max [mm]", "mean [mm]", "std [mm]"], rows)
    stats = _block(val, "stats", f"{where} validation") if val is not None else None
    if stats:
        out += "<h3>Validation statistics</h3>" + mapping_table(stats, 4)
    return out


def _residual_section(data: Mapping[str, Any], where: str) -> str:
    res = _block(data, "residuals", where)
    if res is None:
        return ""
    r = _series(res, "after_mm", f"{where} residuals")
    stated = res.get("stated_sigma_mm")
    sigma_hat = res.get("sigma_hat_mm")
    out = "<h3>Residuals</h3><div class='cols'><div>"
    out += facts(
        [
            ("RMS before [mm]", res.get("before_rms_mm")),
            ("max |r| before [mm]", res.get("before_max_mm")),
            ("RMS after [mm]", res.get("after_rms_mm")),
            ("max |r| after [mm]", res.get("after_max_mm")),
            ("σ̂ [mm]", sigma_hat),
            ("stated σ [mm]", stated),
            ("degrees of freedom", res.get("dof")),
        ]
    )
    chi2 = _block(res, "chi2", f"{where} residuals")
    if chi2:
        out += "<h3>χ² test against the stated noise</h3>" + facts(
            [
                ("SSR / σ²", chi2.get("statistic")),
                ("dof", chi2.get("dof")),
                ("ratio (≈ 1 if consistent)", chi2.get("ratio")),
                ("p-value", chi2.get("p_value")),
            ]
        )
    outliers = data.get("outlier_poses") or []
    text = ", ".join(str(p) for p in outliers) if outliers else "none"
    out += f"<p>Outlier poses (1-based, left out of the final fit): {esc(text)}</p></div>"
    if r is not None and r.size:
        fig = figs.residual_histogram_figure(
            r,
            stated if isinstance(stated, int | float) else None,
            sigma_hat if isinstance(sigma_hat, int | float) else None,
        )
        out += "<div>" + img(figs.figure_to_data_uri(fig), "residual histogram") + "</div>"
    return out + "</div>"


def _parameter_section(data: Mapping[str, Any], where: str) -> str:
    params = data.get("parameters")
    ident = _block(data, "identifiability", where) or {}
    out = "<h3>Parameters</h3>"
    if params is not None:
        if not isinstance(params, list) or not all(isinstance(p, Mapping) for p in params):
            raise DataError(f"{where}: field 'parameters': expected a list of mappings")
        with_true = any("true" in p for p in params)
        headers = ["name", "unit", "nominal", "identified", "error", "std"]
        headers += ["true", "identified − true"] if with_true else []
        headers.append("status")
        rows, digits = [], []
        for p in params:
            unit = str(p.get("unit", ""))
            status = str(p.get("status", ""))
            row = [
                p.get("name"),
                unit,
                p.get("nominal"),
                p.get("value"),
                p.get("error"),
                p.get("std"),
            ]
            if with_true:
                t, v = p.get("true"), p.get("value")
                diff = v - t if isinstance(t, int | float) and isinstance(v, int | float) else None
                row += [t, diff]
            row.append(badge(status, _STATUS_CLASS.get(status, "notfree")))
            rows.append(row)
            digits.append(_PARAM_DIGITS.get(unit, 6))
        out += table(headers, rows, raw_cols=(len(headers) - 1,), row_digits=digits)
    fixed = ident.get("fixed") or []
    if fixed:
        notes = "".join(
            f"<li>{esc(f.get('text', f.get('name', '')))}</li>"
            for f in fixed
            if isinstance(f, Mapping)
        )
        out += f"<h3>Identifiability notes</h3><ul class='notes'>{notes}</ul>"
    if ident:
        sv = ident.get("singular_values_scaled") or []
        pairs = [
            ("rank", ident.get("rank")),
            ("rank tolerance (relative)", ident.get("rtol")),
            ("condition number (scaled)", ident.get("condition")),
            ("singular-value gap", ident.get("gap")),
            ("observability O1", data.get("observability_o1")),
        ]
        out += "<h3>Identifiability</h3>" + facts(pairs)
        if sv:
            out += (
                '<p class="note">Singular values of the scaled Jacobian (1 mm ↔ 1 mrad): '
                f"{fmt([float(v) for v in sv if v is not None], 4)}</p>"
            )
    return out


def _correlation_section(data: Mapping[str, Any], where: str) -> str:
    corr = _block(data, "correlation", where)
    if not corr:
        return ""
    names = corr.get("names") or []
    matrix = corr.get("matrix") or []
    if not isinstance(names, list) or not isinstance(matrix, list):
        raise DataError(f"{where}: field 'correlation': expected lists 'names' and 'matrix'")
    if not names:
        return ""
    if len(matrix) != len(names) or any(
        not isinstance(row, list) or len(row) != len(names) for row in matrix
    ):
        raise DataError(
            f"{where}: field 'correlation.matrix': expected {len(names)} × {len(names)}"
        )
    for row in matrix:
        _series({"row": row}, "row", f"{where} correlation.matrix")
    out = "<h3>Correlation of the identified parameters</h3>"
    fig = figs.correlation_figure([str(n) for n in names], matrix)
    out += img(figs.figure_to_data_uri(fig), "correlation matrix")
    pairs = corr.get("pairs_above_0.9")
    if pairs is None:
        m = np.array([[np.nan if v is None else v for v in row] for row in matrix])
        i, j = np.triu_indices(len(names), 1)
        hit = np.abs(m[i, j]) > 0.9
        pairs = [[names[a], names[b], float(m[a, b])] for a, b in zip(i[hit], j[hit], strict=True)]
    if pairs:
        out += "<p>Pairs with |r| &gt; 0.9:</p>" + table(
            ["parameter", "parameter", "r"], [list(p) for p in pairs], digits=4
        )
    else:
        out += '<p class="note">No pair of identified parameters has |r| &gt; 0.9.</p>'
    return out


def _setup_section(data: Mapping[str, Any], where: str, n_drawn: int) -> str:
    try:
        geometry = setup_geometry(data, n_drawn)
    except DataError as exc:
        raise DataError(f"{where}: {exc}") from None
    if geometry is None:
        return ""
    fig = figs.setup_figure(geometry)
    wires = f", {len(geometry.wire_names)} wires" if geometry.wire_names else ", no rig block"
    caption = (
        f"Nominal robot at {geometry.drawn.size} of {geometry.tcp.shape[0]} calibration poses "
        f"(world frame, mm){wires}; dashed lines run from each wire anchor to the drawn TCPs."
    )
    return "<h3>Measurement set-up</h3>" + img(
        figs.figure_to_data_uri(fig), "measurement set-up in 3D", caption
    )


def _section(data: Mapping[str, Any], k: int, n_drawn: int) -> str:
    where = f"results[{k}]"
    return (
        f'<section id="result-{k + 1}"><h2>{esc(_title_of(data, k))}</h2>'
        + _header(data)
        + _errors_section(data, where)
        + _residual_section(data, where)
        + _parameter_section(data, where)
        + _correlation_section(data, where)
        + _setup_section(data, where, n_drawn)
        + "</section>"
    )


def _overview(results: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for k, d in enumerate(results):
        res = d.get("residuals") if isinstance(d.get("residuals"), Mapping) else {}
        val = d.get("validation") if isinstance(d.get("validation"), Mapping) else None
        row: dict[str, Any] = {
            "result": _title_of(d, k),
            "model": d.get("model"),
            "poses": d.get("n_poses"),
            "rank": (d.get("identifiability") or {}).get("rank"),
            "residual RMS before [mm]": res.get("before_rms_mm"),
            "residual RMS after [mm]": res.get("after_rms_mm"),
        }
        if val is not None:
            where = f"results[{k}] validation"
            row["validation mean before [mm]"] = _mean(_series(val, "per_pose_before_mm", where))
            row["validation mean after [mm]"] = _mean(_series(val, "per_pose_after_mm", where))
        rows.append(row)
    return rows


def render_report(
    results: Sequence[Mapping[str, Any]],
    title: str = "wirecal calibration report",
    summary_table: list[dict[str, Any]] | None = None,
    *,
    n_drawn_poses: int = 4,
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
    sections = [_section(d, k, n_drawn_poses) for k, d in enumerate(results)]
    body = f"<h1>{esc(title)}</h1>"
    body += (
        f'<p class="sub">{len(results)} result{"s" if len(results) > 1 else ""}; '
        "lengths in mm, angles in degrees.</p>"
    )
    if summary_table is not None:
        body += "<h3>Summary</h3>" + records_table(summary_table, 3)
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
) -> None:
    """Render the report (see :func:`render_report`) and write it atomically to ``path``."""
    text = render_report(results, title, summary_table, n_drawn_poses=n_drawn_poses)
    atomic_write_text(path, text)
