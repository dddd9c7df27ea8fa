"""The HTML report of real calibration results: contents, self-containment, escaping,
determinism, atomic writing and the error paths."""

from __future__ import annotations

import base64
import copy
import io
import re
import subprocess
import sys

import matplotlib.image as mpimg
import numpy as np
import pytest
from report_cases import make_result, png_only_figures

from wirecal import DataError
from wirecal.report import render_report, write_report

IMG_SRC = re.compile(r'<img src="data:image/(?:png|svg\+xml);base64,([A-Za-z0-9+/=]+)"')


@pytest.fixture(scope="module")
def result() -> dict:
    return make_result(seed=7)


@pytest.fixture(scope="module")
def html(result) -> str:
    return render_report([result], title="SE4300 tracker calibration")


@pytest.fixture(scope="module")
def written(result, tmp_path_factory) -> tuple[str, list[str]]:
    """The page :func:`write_report` writes (it renders the same input afresh) and what the
    folder holds after it: one second rendering for the write and the determinism checks."""
    folder = tmp_path_factory.mktemp("written")
    out = folder / "report.html"
    write_report(out, [result], title="SE4300 tracker calibration")
    return out.read_text(encoding="utf-8"), sorted(p.name for p in folder.iterdir())


@pytest.fixture
def small_figures(monkeypatch) -> None:
    png_only_figures(monkeypatch)


def test_report_lists_every_parameter_with_its_status(result, html):
    held = [p["name"] for p in result["parameters"] if p["status"] == "not free"]
    for p in result["parameters"]:
        if p["status"] != "not free":
            assert f"<td>{p['name']}</td>" in html
    # the ones the model holds at nominal: one line of names, not a table row each
    assert held and f"(held at their nominal values): {', '.join(held)}." in html
    for name in held:
        assert f"<td>{name}</td>" not in html
    n_ident = sum(p["status"] == "identified" for p in result["parameters"])
    assert html.count('<span class="badge identified">identified</span>') == n_ident


def test_report_explains_every_parameter_it_could_not_identify(result, html):
    texts = [f["text"] for f in result["identifiability"]["fixed"]]
    # the SE4300 end link stays horizontal: a1 and a4 only as a sum (DESIGN.md section 1)
    assert any("j1.a + j4.a" in t for t in texts)
    for t in texts:
        assert f"<li>{t}</li>" in html
    assert f'<th>rank</th><td class="num">{result["identifiability"]["rank"]}</td>' in html


def test_report_embeds_four_png_figures_and_no_external_resource(html):
    figures = IMG_SRC.findall(html)
    # validation (Fig. 8), residual histogram, correlation, set-up
    assert len(figures) == 4
    for b64 in figures:
        data = base64.b64decode(b64)
        if data.startswith(b"<?xml"):
            assert b"<svg" in data and b"<path" in data
            continue
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        pixels = mpimg.imread(io.BytesIO(data), format="png")
        assert pixels.shape[0] > 200 and pixels.shape[1] > 300
        assert float(np.std(pixels[..., :3])) > 0.02  # not a blank image
    assert "http://" not in html and "https://" not in html
    assert "<script" not in html and "<link" not in html
    assert re.findall(r'src="(?!data:)', html) == []


def test_validation_table_gives_max_mean_std_of_the_errors(result, html):
    before = np.array(result["validation"]["per_pose_before_mm"])
    after = np.array(result["validation"]["per_pose_after_mm"])
    for tag, v in (("before", before), ("after", after)):
        row = (
            f'<td>position error</td><td>{tag}</td><td class="num">{v.size}</td>'
            f'<td class="num">{v.max():.3f}</td><td class="num">{v.mean():.3f}</td>'
            f'<td class="num">{np.std(v, ddof=1):.3f}</td>'
        )
        assert row in html
    # a 0.5 mm / 0.05° error model seen by a 20 µm tracker: far better after calibration
    assert after.mean() < 0.1 * before.mean()
    assert "<h3>Validation statistics</h3>" in html and '<th class="num">max [mm]</th>' in html
    # the statistics of the TCP errors are named for what they are
    assert "<td>position error (TCP)</td>" in html


def test_residual_block_shows_the_chi2_test_and_outliers(result, html):
    chi2 = result["residuals"]["chi2"]
    assert "χ² test against the stated noise" in html
    assert f'<td class="num">{chi2["ratio"]:.4f}</td>' in html
    assert "left out of the final fit): none" in html


def test_correlation_pairs_above_0_9_are_listed_or_the_absence_is_said(result, html):
    pairs = result["correlation"]["pairs_above_0.9"]
    if pairs:
        assert "Pairs with |r| &gt; 0.9" in html
        for a, b, r in pairs:
            assert f'<td>{a}</td><td>{b}</td><td class="num">{r:.4f}</td>' in html
    else:
        assert "No pair of identified parameters has |r| &gt; 0.9." in html


def test_correlation_pairs_are_found_from_the_matrix_when_the_list_is_missing(
    result, small_figures
):
    data = copy.deepcopy(result)
    data["correlation"] = {
        "names": ["p", "q", "s"],
        "matrix": [[1.0, 0.95, 0.1], [0.95, 1.0, -0.92], [0.1, -0.92, 1.0]],
    }
    html = render_report([data])
    assert '<td>p</td><td>q</td><td class="num">0.9500</td>' in html
    assert '<td>q</td><td>s</td><td class="num">-0.9200</td>' in html
    assert "<td>p</td><td>s</td>" not in html


def test_every_string_from_the_data_is_escaped(result, small_figures):
    data = copy.deepcopy(result)
    data["system"] = "<script>alert('x')</script>"
    data["dataset"] = 'a&b "quoted".csv'
    data["parameters"][0]["name"] = "<b>j1.a</b>"
    data["identifiability"]["fixed"][0]["text"] = "x < y & z"
    data["rig"]["name"] = "<i>rig</i>"
    html = render_report([data], title="T <&> 'q'", summary_table=[{"<th>": "<td>", "n": 1}])
    assert "<script" not in html and "<b>j1.a" not in html and "<i>rig" not in html
    assert "&lt;script&gt;alert(&#x27;x&#x27;)&lt;/script&gt;" in html
    assert "a&amp;b &quot;quoted&quot;.csv" in html
    assert "<td>&lt;b&gt;j1.a&lt;/b&gt;</td>" in html
    assert "<li>x &lt; y &amp; z</li>" in html
    assert "<title>T &lt;&amp;&gt; &#x27;q&#x27;</title>" in html
    assert "<th>&lt;th&gt;</th>" in html and "<td>&lt;td&gt;</td>" in html


def test_summary_table_is_rendered_on_top_with_right_aligned_numbers(result, small_figures):
    rows = [
        {"system": "3-wire", "position mean before [mm]": 3.1, "position mean after [mm]": 0.02},
        {"system": "1D", "position mean before [mm]": 3.1, "position mean after [mm]": None},
    ]
    html = render_report([result, result], summary_table=rows)
    top = html.index("<h3>Summary</h3>")
    assert top < html.index('<section id="result-1">') < html.index('<section id="result-2">')
    assert '<th class="num">position mean before [mm]</th>' in html
    assert '<td>3-wire</td><td class="num">3.100</td><td class="num">0.020</td>' in html
    assert '<td>1D</td><td class="num">3.100</td><td class="num">—</td>' in html
    assert "<h3>Overview</h3>" not in html


def test_several_results_without_a_summary_get_an_overview_and_links(result, small_figures):
    # the calibration of the next test (any second result shows the overview)
    plain = make_result(seed=9, validation=False, rig=False)
    plain["system"] = "second"
    html = render_report([result, plain])
    assert "<h3>Overview</h3>" in html
    assert '<a href="#result-1">3-wire rig (position model)</a>' in html
    assert '<a href="#result-2">second</a>' in html
    mean_before = np.mean(result["validation"]["per_pose_before_mm"])
    assert f'<td class="num">{mean_before:.3f}</td>' in html


def test_without_validation_the_calibration_residuals_per_pose_are_shown(small_figures):
    data = make_result(seed=9, validation=False, rig=False)
    html = render_report([data])
    assert "Calibration poses: residual per pose before and after" in html
    assert "No validation block in this result" in html
    assert "Validation statistics" not in html
    assert len(IMG_SRC.findall(html)) == 4  # per-pose residuals, histogram, correlation, set-up
    # a tracker result: the tracker is drawn at its identified frame, and no wire
    assert "the tracker at the origin of the measurement frame" in html
    assert "wire anchor" not in html


def test_same_input_gives_the_same_report_byte_for_byte(written, html):
    # write_report's page is a second, independent rendering of the same input (~5 s each)
    again, _ = written
    assert again == html


def test_write_report_writes_the_rendered_page(written, html):
    text, names = written
    assert text == html
    assert names == ["report.html"]  # and nothing beside it (no temporary file left)


def test_write_report_leaves_an_existing_file_alone_when_rendering_fails(tmp_path):
    out = tmp_path / "report.html"
    out.write_text("old", encoding="utf-8")
    with pytest.raises(DataError, match="expected at least one result"):
        write_report(out, [])
    assert out.read_text(encoding="utf-8") == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.html"]


def test_importing_the_report_layer_does_not_import_matplotlib():
    code = "import sys, wirecal.report; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (
            lambda d: d.update(validation=[1, 2]),
            r"results\[0\]: field 'validation': expected a mapping, got list",
        ),
        (
            lambda d: d["validation"].update(per_pose_before_mm=["a"]),
            r"results\[0\] validation: field 'per_pose_before_mm': expected a list of numbers",
        ),
        (
            lambda d: d.update(parameters={"j1.a": 1}),
            r"results\[0\]: field 'parameters': expected a list of mappings",
        ),
        (
            lambda d: d["correlation"].update(matrix=[[1.0]]),
            r"results\[0\]: field 'correlation.matrix': expected 17 × 17",
        ),
        (
            lambda d: d["rig"].update(placement=[0, 0]),
            r"results\[0\]: rig\.placement: expected 6 finite numbers",
        ),
        (
            lambda d: d["residuals"].update(after_mm="0.1"),
            r"results\[0\] residuals: field 'after_mm': expected a list of numbers",
        ),
    ],
)
def test_malformed_blocks_are_data_errors_naming_result_and_field(
    result, edit, match, small_figures
):
    data = copy.deepcopy(result)
    edit(data)
    with pytest.raises(DataError, match=match):
        render_report([data])


def test_bad_arguments_of_render_report_are_data_errors(result):
    with pytest.raises(DataError, match="report: expected at least one result"):
        render_report([])
    with pytest.raises(DataError, match=r"results\[1\]: expected a result mapping, got list"):
        render_report([result, [1, 2]])
    with pytest.raises(DataError, match="report: summary_table: expected a list of mappings"):
        render_report([result], summary_table=[1, 2])
