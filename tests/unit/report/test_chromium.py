"""The report renders in headless Chromium (skipped where Chromium is not installed), and
its tables and figures fit a 1,280 px window without horizontal scrolling."""

from __future__ import annotations

import json
import re
import shutil
import subprocess

import matplotlib.image as mpimg
import numpy as np
import pytest
from report_cases import flagged_result, make_result

from wirecal.report import render_report, write_report

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")

#: Injected into a copy of the report (the report itself has no script): lists every
#: horizontal overflow of the page, of a table's box and of a figure.
PROBE = """<script>
(function () {
  const over = [], root = document.documentElement;
  const right = document.querySelector("main").getBoundingClientRect().right;
  if (root.scrollWidth > root.clientWidth) over.push("page " + root.scrollWidth);
  document.querySelectorAll(".wrap").forEach(function (w, i) {
    if (w.scrollWidth > w.clientWidth) over.push("table " + i + ": " + w.scrollWidth);
  });
  document.querySelectorAll("table, figure img").forEach(function (e, i) {
    if (e.getBoundingClientRect().right > right + 0.5) over.push(e.tagName + " " + i);
  });
  document.body.setAttribute("data-overflow", JSON.stringify(over));
})();
</script>"""


def _chromium(tmp_path, *args: str) -> subprocess.CompletedProcess:
    cmd = [
        CHROMIUM,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={tmp_path / 'profile'}",
        *args,
    ]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)


def _overflow(tmp_path, html: str, width: int) -> list[str]:
    probe = tmp_path / f"probe-{width}.html"
    probe.write_text(html.replace("</body>", PROBE + "</body>"), encoding="utf-8")
    dom = _chromium(tmp_path, f"--window-size={width},2000", "--dump-dom", probe.as_uri()).stdout
    m = re.search(r'data-overflow="([^"]*)"', dom)
    assert m, "the probe did not run"
    return json.loads(m.group(1).replace("&quot;", '"').replace("&gt;", ">"))


def _widest_page() -> str:
    """Every kind of table at once: an 11-column summary (the demo's), a flagged result
    with long explanations, an ISO 9283 table of 30 poses and a registration table."""
    flagged = flagged_result()
    flagged["plausibility"]["flags"][0]["text"] = " ".join(["a long explanation"] * 40)
    iso = make_result(seed=8, rig=False)
    ap = [round(0.1 * k, 3) for k in range(30)]
    iso["iso9283"] = {
        "poses": [f"P{k + 1}" for k in range(30)],
        "n_cycles": 30,
        "before": {f"ap_{c}_mm": ap for c in "pxyz"},
        "after": {f"ap_{c}_mm": ap for c in "pxyz"},
        "rp_mm": ap,
    }
    iso["registration"] = {
        m: {"method": "best-fit", "rms_mm": 0.1234, "meas2base_mm_deg": [1234.5] * 6}
        for m in ("before", "after")
    }
    summary = [
        {
            "system": "S2 1D, wrap ignored",
            "model": "point-distance-straight",
            **{f"column {k} [mm]": 1234.567 for k in range(9)},
        }
    ]
    return render_report([make_result(seed=7), flagged, iso], summary_table=summary)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed")
def test_tables_and_figures_fit_a_1280_px_window_without_horizontal_scrolling(tmp_path):
    html = _widest_page()
    assert _overflow(tmp_path, html, 1280) == []
    # the probe sees an overflow where there is one: the same page in a 600 px window
    assert _overflow(tmp_path, html, 600)


@pytest.mark.skipif(CHROMIUM is None, reason="chromium is not installed")
def test_report_renders_in_headless_chromium(tmp_path):
    report = tmp_path / "report.html"
    write_report(report, [make_result(seed=7)], title="render check")
    shot = tmp_path / "shot.png"
    _chromium(
        tmp_path, f"--screenshot={shot}", "--window-size=1280,2000", report.resolve().as_uri()
    )
    assert shot.is_file(), "chromium wrote no screenshot"
    pixels = mpimg.imread(shot)[..., :3]
    assert pixels.shape[:2] == (2000, 1280)
    # a blank (failed) page is one colour; the report has text, tables and figures
    assert float(np.std(pixels)) > 0.05
    dark = np.mean(np.all(pixels < 0.5, axis=-1))
    assert dark > 0.005  # text and plot lines
