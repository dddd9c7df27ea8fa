"""Issue 11 (must show): ``wirecal demo`` and ``wirecal calibrate`` on the demo's own CSV
files give the same parameters and standard deviations, for every paper system.

The demo writes ``data-<rig>.csv`` and ``rig-<rig>[-straight].yaml`` (the rig each model
identifies with, carrying the sensor noise of the simulation); a user then runs
``wirecal calibrate se4300 data-<rig>.csv --model <m> --rig rig-<rig>.yaml
--repeatability 1`` (the demo's 1 mm repeatability sphere, which no file states). Before
the pipeline the two differed by far more than their noise (j2.d −0.035 mm against
−0.416 mm on the 3-wire system): the demo weighted by the noise model, the command could
not.
"""

from __future__ import annotations

import json

import pytest

from wirecal.cli import main
from wirecal.simulation import DEMO_SYSTEMS

#: (rig name, model as the demo names it) for every system the demo runs
CASES = [(rig, model) for _, rig, model in DEMO_SYSTEMS]
REL = 1e-9


@pytest.fixture(scope="module")
def demo_folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("demo")
    assert main(["demo", "-o", str(folder), "--no-report"]) == 0
    return folder


def _parameters(path):
    data = json.loads(path.read_text())
    return {p["name"]: p for p in data["parameters"]}, data


@pytest.mark.parametrize(("rig", "model"), CASES, ids=[f"{r}-{m}" for r, m in CASES])
def test_calibrate_on_the_demo_files_gives_the_demo_numbers(demo_folder, tmp_path, rig, model):
    kind = model.removesuffix("-straight")
    suffix = model.removeprefix(kind)
    out = tmp_path / "cli.json"
    args = ["calibrate", "se4300", str(demo_folder / f"data-{rig}.csv"), "--model", kind]
    args += ["--rig", str(demo_folder / f"rig-{rig}{suffix}.yaml"), "--repeatability", "1"]
    assert main([*args, "--json", str(out)]) == 0
    demo, demo_data = _parameters(demo_folder / f"result-{rig}-{model}.json")
    cli, cli_data = _parameters(out)
    assert demo_data["model"] == cli_data["model"] == kind
    assert set(cli) == set(demo)
    identified = [n for n, p in demo.items() if p["status"] == "identified"]
    assert len(identified) >= 8  # the DH quantities the data determine, tool, instrument
    for name in identified:
        for key in ("value", "std"):
            a, b = demo[name][key], cli[name][key]
            assert b == pytest.approx(a, rel=REL, abs=1e-12), (name, key)  # [mm, deg, 1]
    assert cli_data["weighting"] == demo_data["weighting"]
    assert "generalised least squares" in cli_data["weighting"]


def test_the_default_weighting_is_not_the_unweighted_fit(demo_folder, tmp_path):
    """The numbers above depend on the weighting: without it the same file gives another
    j2.d (the difference the issue reported), so the agreement is not trivial."""
    csv, rig = demo_folder / "data-paper-3wire.csv", demo_folder / "rig-paper-3wire.yaml"
    results = {}
    for weighting in ("auto", "none"):
        out = tmp_path / f"{weighting}.json"
        args = ["calibrate", "se4300", str(csv), "--model", "wire", "--rig", str(rig)]
        args += ["--repeatability", "1", "--weighting", weighting, "--json", str(out)]
        assert main(args) == 0
        results[weighting] = _parameters(out)[0]["j2.d"]
    auto, none = results["auto"], results["none"]
    # further apart than a hundredth of their standard deviation: a different estimator
    assert abs(auto["value"] - none["value"]) > 0.01 * auto["std"]
    assert auto["std"] != pytest.approx(none["std"], rel=1e-3)
