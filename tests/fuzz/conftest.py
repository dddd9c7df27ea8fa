"""Fuzz suite configuration: hypothesis budgets and the valid seed files, made by wirecal itself.

Budgets (``WIRECAL_FUZZ``): ``short`` (default, part of every test run, whole suite < 60 s on
two cores) and ``long`` (``WIRECAL_FUZZ=long python -m pytest tests/fuzz``; see README.md).
"""

from __future__ import annotations

import os
import shutil
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from fuzz_cases import PROFILE
from fuzz_harness import outcomes, run_inprocess, runs
from hypothesis import HealthCheck, Phase, settings

_SUPPRESS = [
    HealthCheck.too_slow,
    HealthCheck.data_too_large,
    HealthCheck.filter_too_much,
    HealthCheck.differing_executors,
]
# short: no shrinking (each variant is 1-3 named edits already), so a failing case costs at
# most its 4 runs; long: hypothesis shrinks every failure to a minimal variant
settings.register_profile(
    "short",
    max_examples=4,
    deadline=None,
    suppress_health_check=_SUPPRESS,
    print_blob=True,
    phases=[Phase.explicit, Phase.reuse, Phase.generate],
)
settings.register_profile(
    "long",
    max_examples=int(os.environ.get("WIRECAL_FUZZ_EXAMPLES", "100")),
    deadline=None,
    suppress_health_check=_SUPPRESS,
    print_blob=True,
)
settings.load_profile(PROFILE)

#: Seed of the simulated campaigns: chosen so that every wire row locates on the seed file.
SIM_SEED = "4"


def pytest_collection_modifyitems(items):
    for item in items:
        if "tests/fuzz" in str(item.fspath).replace(os.sep, "/"):
            item.add_marker(pytest.mark.fuzz)


_REPORTED: dict[str, int] = {}


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """The command runs since the last test's report (its set-up, including the session's
    seed files, its body and its tear-down) travel with the tear-down report, so that the
    summary counts the runs of every worker (tests/conftest.py adds them up and prints the
    ``fuzz (… budget): N command runs checked`` line)."""
    outcome = yield
    if call.when != "teardown":
        return
    now = {"runs": runs(), **outcomes()}
    delta = {k: v - _REPORTED.get(k, 0) for k, v in now.items() if v != _REPORTED.get(k, 0)}
    _REPORTED.update(now)
    if delta:
        outcome.get_result().user_properties.append(("fuzz_runs", {"profile": PROFILE, **delta}))


def _library_file(name: str, folder: Path) -> Path:
    dest = folder / name.split("-", 1)[1]
    with resources.as_file(resources.files("wirecal.library") / name) as src:
        shutil.copyfile(src, dest)
    return dest


def _tool(argv: list[str]) -> None:
    outcome = run_inprocess(argv)
    if outcome.code != 0 or outcome.exception is not None:
        raise RuntimeError(f"seed command failed: {argv}: {outcome.err}{outcome.trace}")


class Seeds:
    """Paths of the valid seed files (never mutated in place: tests copy them)."""

    def __init__(self, folder: Path):
        self.folder = folder
        f = folder.joinpath
        self.robot_se4300 = _library_file("robot-se4300.yaml", folder)
        self.robot_ur5 = _library_file("robot-ur5.yaml", folder)
        self.rig_3wire = _library_file("rig-paper-3wire.yaml", folder)
        self.rig_1d = _library_file("rig-paper-1d.yaml", folder)
        self.rig_multiplexed = _library_file("rig-paper-multiplexed.yaml", folder)
        sim = ["simulate", "--seed", SIM_SEED]
        self.tracker = f("tracker-se4300.csv")
        _tool([*sim, "--robot", "se4300", "--tracker", "-n", "12", "--validation", "4",
               "-o", str(self.tracker)])  # fmt: skip
        self.wire3 = f("wire-3wire.csv")
        _tool([*sim, "--robot", "se4300", "--rig", "paper-3wire", "-n", "12", "--validation",
               "4", "-o", str(self.wire3)])  # fmt: skip
        self.wire_multiplexed = f("wire-multiplexed.csv")
        _tool([*sim, "--robot", "se4300", "--rig", "paper-multiplexed", "-n", "12",
               "-o", str(self.wire_multiplexed)])  # fmt: skip
        self.wire1d = f("wire-1d.csv")
        _tool([*sim, "--robot", "se4300", "--rig", "paper-1d", "-n", "20",
               "-o", str(self.wire1d)])  # fmt: skip
        self.tracker_ur5 = f("tracker-ur5.csv")
        _tool([*sim, "--robot", "ur5", "--tracker", "-n", "15", "-o", str(self.tracker_ur5)])
        # the ISO cube program (wirecal cube searches 4000 samples for ~30 s; the same search,
        # smaller, through the library; the cube command itself is fuzzed in the long budget)
        from wirecal.evaluation import cycle_program, iso_cube
        from wirecal.io import load_robot, write_measurements
        from wirecal.measurement import Dataset

        se4300 = load_robot("se4300")
        found = iso_cube(
            se4300, n_samples=400, n_centres=6, n_starts=1, n_refine=2,
            rng=np.random.default_rng(0),
        )  # fmt: skip
        program = cycle_program(found, 3)
        self.cube = f("cube-se4300.csv")
        write_measurements(
            self.cube, Dataset(q=program.q, point_ids=np.array(program.names)[program.pose]), se4300
        )
        self.cube_measured = f("cube-measured.csv")
        _tool([*sim, "--robot", "se4300", "--tracker", "--poses", str(self.cube),
               "-o", str(self.cube_measured)])  # fmt: skip
        fk_out = f("fk-se4300.csv")
        _tool(["fk", "se4300", str(self.tracker), "-o", str(fk_out)])
        lines = [ln for ln in fk_out.read_text().splitlines() if ln]
        body = [ln for ln in lines if not ln.startswith("#")]
        keep = [body[0].split(",").index(c) for c in ("x", "y", "z")]
        self.targets = f("targets-se4300.csv")
        self.targets.write_text(
            "# length_unit: mm, angle_unit: deg\n"
            + "\n".join(",".join(ln.split(",")[k] for k in keep) for ln in body)
            + "\n"
        )
        self.calibrated = f("calibrated-se4300.yaml")
        self.result = f("result-se4300.json")
        _tool(["calibrate", "se4300", str(self.tracker), "-o", str(self.calibrated),
               "--json", str(self.result)])  # fmt: skip


@pytest.fixture(scope="session")
def seeds(tmp_path_factory) -> Seeds:
    return Seeds(tmp_path_factory.mktemp("fuzz-seeds"))
