"""The identification part of a report section: the parameter table (with tolerances and
flags where the result has them), the identifiability notes and figures, the residuals with
the χ² test and its interpretation, and the correlation of the identified parameters."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from wirecal._errors import DataError
from wirecal.report import _figures as figs
from wirecal.report._data import block, series
from wirecal.report._html import badge, esc, facts, fmt, img, table
from wirecal.report._trust import parameter_flag

_STATUS_CLASS = {"identified": "identified", "fixed": "fixed", "not free": "notfree"}
_PARAM_DIGITS = {"mm": 4, "deg": 5}


def residual_section(data: Mapping[str, Any], where: str) -> str:
    res = block(data, "residuals", where)
    if res is None:
        return ""
    r = series(res, "after_mm", f"{where} residuals")
    stated = res.get("stated_sigma_mm")
    sigma_hat = res.get("sigma_hat_mm")
    out = "<h3>Calibration residuals</h3><div class='cols'><div>"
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
    chi2 = block(res, "chi2", f"{where} residuals")
    if chi2:
        out += "<h3>χ² test against the stated noise</h3>"
        sentence = chi2.get("interpretation")
        if isinstance(sentence, str) and sentence:
            out += f'<p class="key">{esc(sentence)}</p>'
        out += facts(
            [
                ("SSR / σ²", chi2.get("statistic")),
                ("expected SSR / σ² (tr Q)", chi2.get("expected", chi2.get("dof"))),
                ("effective dof ν" if chi2.get("effective") else "dof", chi2.get("dof")),
                ("ratio (≈ 1 if consistent)", chi2.get("ratio")),
                ("p-value", chi2.get("p_value")),
            ]
        )
    outliers = data.get("outlier_poses") or []
    text = ", ".join(str(p) for p in outliers) if outliers else "none"
    # the JSON says how its outliers are numbered (file lines from calibrate; older files and
    # results without a file: 1-based pose numbers)
    numbering = data.get("outlier_numbering") or "pose numbers, 1-based"
    out += f"<p>Outlier poses ({esc(numbering)}; left out of the final fit): {esc(text)}</p>"
    out += _pairs_part(res) + "</div>"
    if r is not None and r.size:
        fig = figs.residual_histogram_figure(
            r,
            stated if isinstance(stated, int | float) else None,
            sigma_hat if isinstance(sigma_hat, int | float) else None,
        )
        alt = f"residual histogram: {figs.figure_axes_text(fig)}"
        out += "<div>" + img(figs.figure_to_data_uri(fig), alt) + "</div>"
    return out + "</div>"


def _pairs_part(res: Mapping[str, Any]) -> str:
    """The all-pairs distance model: how its pair residuals are summarised, and the worst
    pairs (the JSON's ``pairs_note`` and ``worst_pairs``); "" for the other models."""
    note = res.get("pairs_note")
    if not isinstance(note, str):
        return ""
    worst = res.get("worst_pairs")
    rows = []
    for w in worst if isinstance(worst, list) else []:
        poses = w.get("poses") if isinstance(w, Mapping) else None
        if isinstance(poses, list) and len(poses) == 2:
            rows.append([str(poses[0]), str(poses[1]), w.get("residual_mm")])
    out = f"<p>Pair residuals: {esc(note)}.</p>"
    numbering = res.get("worst_pairs_numbering")
    by_line = isinstance(numbering, str) and numbering.startswith("file line")
    heads = ["file line of pose i", "file line of pose j"] if by_line else ["pose i", "pose j"]
    if rows:
        out += table([*heads, "residual [mm]"], rows, digits=4)
    return out


def _parameter_table(params: list[Mapping[str, Any]]) -> str:
    """Identified and fixed parameters as a table; the ones not free (held at nominal by
    the model) as one line of names, so the table stays about what was estimated."""
    shown = [p for p in params if p.get("status") != "not free"]
    held = [str(p.get("name")) for p in params if p.get("status") == "not free"]
    with_true = any("true" in p for p in shown)
    with_tol = any("tolerance" in p for p in shown)
    with_flag = any(parameter_flag(p)[0] for p in shown)
    headers = ["name", "unit", "nominal", "identified", "change", "std"]
    headers += ["tolerance"] if with_tol else []
    headers += ["true", "identified − true"] if with_true else []
    headers.append("status")
    headers += ["plausibility"] if with_flag else []
    raw = [headers.index("status")] + ([len(headers) - 1] if with_flag else [])
    rows, digits, classes = [], [], []
    for p in shown:
        unit = str(p.get("unit", ""))
        status = str(p.get("status", ""))
        row = [p.get("name"), unit, p.get("nominal"), p.get("value"), p.get("error"), p.get("std")]
        if with_tol:
            row.append(p.get("tolerance"))
        if with_true:
            t, v = p.get("true"), p.get("value")
            diff = v - t if isinstance(t, int | float) and isinstance(v, int | float) else None
            row += [t, diff]
        row.append(badge(status, _STATUS_CLASS.get(status, "notfree")))
        flag, cls = parameter_flag(p)
        if with_flag:
            row.append(flag)
        rows.append(row)
        digits.append(_PARAM_DIGITS.get(unit, 6))
        classes.append(cls)
    out = ""
    if rows:
        out += table(headers, rows, raw_cols=raw, row_digits=digits, row_classes=classes)
    if held:
        out += (
            '<p class="note">Not free in this model (held at their nominal values): '
            f"{esc(', '.join(held))}.</p>"
        )
    return out


def parameter_section(data: Mapping[str, Any], where: str) -> str:
    """Parameters, identifiability notes and figures; empty when the result has neither."""
    params = data.get("parameters")
    ident = block(data, "identifiability", where) or {}
    out = ""
    if params is not None:
        if not isinstance(params, list) or not all(isinstance(p, Mapping) for p in params):
            raise DataError(f"{where}: field 'parameters': expected a list of mappings")
        if params:
            out += "<h3>Parameters</h3>" + _parameter_table(params)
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


def correlation_section(data: Mapping[str, Any], where: str) -> str:
    corr = block(data, "correlation", where)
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
        series({"row": row}, "row", f"{where} correlation.matrix")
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
