"""Every command that reads a file, with the seed it reads and how to call it on a variant.

A case names the seed file that is replaced by the mutated one (``role``), the file name
the variant gets, and ``argv(bad, out, seeds) -> (argv, outputs)``: ``bad`` is the variant's
path, ``out`` an empty folder for the outputs the command may write.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

#: Budget: WIRECAL_FUZZ=short (default) or long.
PROFILE = os.environ.get("WIRECAL_FUZZ", "short")


@dataclass(frozen=True)
class Case:
    name: str
    role: str  # attribute of Seeds that the variant replaces
    kind: str  # csv | yaml | json
    argv: Callable  # (bad: Path, out: Path, seeds) -> (list[str], list[Path])
    unit_flags: str = ""  # the unit flags the command takes: '', 'angle' or 'both'
    weight: float = 1.0  # share of the budget
    long_only: bool = False


def _s(*parts) -> list[str]:
    return [str(p) for p in parts]


def _cal(robot, data, out, *extra):
    o, j = out / "cal.yaml", out / "res.json"
    return _s("calibrate", robot, data, *extra, "-o", o, "--json", j), [o, j]


def _fk(robot, data, out):
    o = out / "poses.csv"
    return _s("fk", robot, data, "-o", o), [o]


def _sim_poses(robot, poses, out, *extra):
    o = out / "sim.csv"
    return _s("simulate", "--robot", robot, *extra, "--poses", poses, "-o", o), [o]


def _sim(robot, out, *extra):
    o = out / "sim.csv"
    return _s("simulate", "--robot", robot, *extra, "-n", 10, "-o", o), [o]


def _locate(rig, data, out, *extra):
    o = out / "located.csv"
    return _s("locate", rig, data, *extra, "-o", o), [o]


def _evaluate(robot, data, out, *extra):
    j = out / "eval.json"
    return _s("evaluate", robot, data, *extra, "--json", j), [j]


def _compensate(targets, nominal, calibrated, out):
    o = out / "corrected.csv"
    return _s("compensate", targets, "--nominal", nominal, "--calibrated", calibrated, "-o", o), [o]


def _plan(robot, out, *extra):
    o = out / "plan.csv"
    argv = _s("plan", robot, *extra, "-n", 8, "--candidates", 120, "--validation", 20, "-o", o)
    return argv, [o]


CASES = [
    # --- measurement and axis CSVs
    Case("fk-se4300", "tracker", "csv", lambda b, o, s: _fk("se4300", b, o), "angle"),
    Case("fk-ur5", "tracker_ur5", "csv", lambda b, o, s: _fk("ur5", b, o), "angle"),
    Case("calibrate-position-tracker", "tracker", "csv",
         lambda b, o, s: _cal("se4300", b, o), "both"),
    Case("calibrate-distance-tracker", "tracker", "csv",
         lambda b, o, s: _cal("se4300", b, o, "-m", "distance"), "both"),
    Case("calibrate-ur5-tracker", "tracker_ur5", "csv", lambda b, o, s: _cal("ur5", b, o), "both"),
    Case("calibrate-wire-3wire", "wire3", "csv",
         lambda b, o, s: _cal("se4300", b, o, "-m", "wire", "--rig", "paper-3wire"), "both"),
    Case("calibrate-position-3wire", "wire3", "csv",
         lambda b, o, s: _cal("se4300", b, o, "-m", "position", "--rig", "paper-3wire"), "both"),
    Case("calibrate-point-distance-3wire", "wire3", "csv",
         lambda b, o, s: _cal("se4300", b, o, "-m", "point-distance", "--rig", "paper-3wire"),
         "both"),
    Case("calibrate-wire-multiplexed", "wire_multiplexed", "csv",
         lambda b, o, s: _cal("se4300", b, o, "-m", "wire", "--rig", "paper-multiplexed"), "both"),
    Case("calibrate-wire-1d", "wire1d", "csv",
         lambda b, o, s: _cal("se4300", b, o, "-m", "wire", "--rig", "paper-1d"), "both"),
    Case("locate-3wire", "wire3", "csv", lambda b, o, s: _locate("paper-3wire", b, o), "both"),
    Case("locate-3wire-base", "wire3", "csv",
         lambda b, o, s: _locate("paper-3wire", b, o, "--robot", "se4300", "--frame", "base"),
         "both"),
    Case("locate-multiplexed", "wire_multiplexed", "csv",
         lambda b, o, s: _locate("paper-multiplexed", b, o), "both"),
    Case("evaluate-tracker", "tracker", "csv",
         lambda b, o, s: _evaluate("se4300", b, o, "--robot-after", s.calibrated), "both"),
    Case("evaluate-best-fit", "tracker", "csv",
         lambda b, o, s: _evaluate("se4300", b, o, "--registration", "best-fit"), "both"),
    Case("evaluate-wire", "wire3", "csv",
         lambda b, o, s: _evaluate("se4300", b, o, "--rig", "paper-3wire"), "both"),
    Case("evaluate-cube-cycles", "cube_measured", "csv",
         lambda b, o, s: _evaluate("se4300", b, o), "both"),
    Case("simulate-poses-tracker", "tracker", "csv",
         lambda b, o, s: _sim_poses("se4300", b, o, "--tracker")),
    Case("simulate-poses-cube", "cube", "csv",
         lambda b, o, s: _sim_poses("se4300", b, o, "--rig", "paper-3wire")),
    Case("simulate-poses-ur5", "tracker_ur5", "csv",
         lambda b, o, s: _sim_poses("ur5", b, o, "--tracker")),
    Case("compensate-targets", "targets", "csv",
         lambda b, o, s: _compensate(b, "se4300", s.calibrated, o)),
    # --- robot YAML
    Case("show-robot", "robot_se4300", "yaml", lambda b, o, s: (_s("show", b), [])),
    Case("show-robot-ur5", "robot_ur5", "yaml", lambda b, o, s: (_s("show", b), [])),
    Case("fk-robot", "robot_se4300", "yaml", lambda b, o, s: _fk(b, s.tracker, o)),
    Case("calibrate-robot", "robot_se4300", "yaml", lambda b, o, s: _cal(b, s.tracker, o)),
    Case("calibrate-robot-ur5", "robot_ur5", "yaml", lambda b, o, s: _cal(b, s.tracker_ur5, o)),
    Case("calibrate-wire-robot", "robot_se4300", "yaml",
         lambda b, o, s: _cal(b, s.wire3, o, "-m", "wire", "--rig", "paper-3wire")),
    Case("simulate-robot", "robot_se4300", "yaml", lambda b, o, s: _sim(b, o, "--tracker")),
    Case("evaluate-robot", "robot_se4300", "yaml",
         lambda b, o, s: _evaluate(b, s.tracker, o, "--robot-after", s.calibrated)),
    Case("compensate-nominal", "robot_se4300", "yaml",
         lambda b, o, s: _compensate(s.targets, b, s.calibrated, o)),
    Case("plan-robot", "robot_se4300", "yaml",
         lambda b, o, s: _plan(b, o, "--rig", "paper-3wire"), weight=0.5),
    Case("cube-robot", "robot_se4300", "yaml",
         lambda b, o, s: (_s("cube", b, "--cycles", 2, "-o", o / "cube.csv"), [o / "cube.csv"]),
         weight=0.05, long_only=True),
    # --- calibrated robot YAML (written by calibrate, read back)
    Case("compensate-calibrated", "calibrated", "yaml",
         lambda b, o, s: _compensate(s.targets, "se4300", b, o)),
    Case("evaluate-robot-after", "calibrated", "yaml",
         lambda b, o, s: _evaluate("se4300", s.tracker, o, "--robot-after", b)),
    # --- rig YAML
    Case("locate-rig", "rig_3wire", "yaml", lambda b, o, s: _locate(b, s.wire3, o)),
    Case("calibrate-wire-rig", "rig_3wire", "yaml",
         lambda b, o, s: _cal("se4300", s.wire3, o, "-m", "wire", "--rig", b)),
    Case("calibrate-wire-rig-multiplexed", "rig_multiplexed", "yaml",
         lambda b, o, s: _cal("se4300", s.wire_multiplexed, o, "-m", "wire", "--rig", b)),
    Case("simulate-rig", "rig_3wire", "yaml", lambda b, o, s: _sim("se4300", o, "--rig", b)),
    Case("evaluate-rig", "rig_3wire", "yaml",
         lambda b, o, s: _evaluate("se4300", s.wire3, o, "--rig", b)),
    Case("plan-rig", "rig_3wire", "yaml", lambda b, o, s: _plan("se4300", o, "--rig", b),
         weight=0.5),
    # --- result JSON
    Case("report-result", "result", "json",
         lambda b, o, s: (_s("report", b, "-o", o / "report.html"), [o / "report.html"]),
         weight=0.2),
]  # fmt: skip

#: The fast loop's slice (``pytest -m "not slow"``): one case per command and file kind, the
#: others are marked ``slow`` (tests/fuzz/conftest.py); the default run has them all.
FAST = {
    "fk-se4300",
    "calibrate-position-tracker",
    "calibrate-wire-3wire",
    "locate-3wire",
    "evaluate-tracker",
    "simulate-poses-tracker",
    "compensate-targets",
    "show-robot",
    "calibrate-robot",
    "plan-robot",
    "compensate-calibrated",
    "locate-rig",
    "report-result",
}

UNIT_FLAGS = {
    "": [[]],
    "angle": [[], ["--angle-unit", "rad"], ["--angle-unit", "deg"], ["--angle-unit", "gon"]],
    "both": [
        [],
        ["--length-unit", "m"],
        ["--length-unit", "mm"],
        ["--angle-unit", "rad"],
        ["--angle-unit", "deg"],
        ["--length-unit", "furlong"],
    ],
}


def seed_path(seeds, role: str) -> Path:
    return getattr(seeds, role)
