"""A tour of the Python API, cell by cell as in a notebook (docs/python-api.md).

    python examples/notebook_tour.py [OUTPUT_DIR]      # default: ./wirecal-tour

The SE4300 palletizer of the paper with its 3-wire rig: plan the poses, simulate the
campaign on a robot with unknown DH errors, calibrate from the raw wire readings, evaluate
(ISO 9283) on poses the fit never saw, compensate targets, write the HTML report. Every
value the calls take and return is SI (m, rad); the printed summaries are in mm and deg.
Runs in about 10 s.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import wirecal

out = Path(sys.argv[1] if len(sys.argv) > 1 else "wirecal-tour")
out.mkdir(parents=True, exist_ok=True)

# %% 1. load: built-in names, file paths or objects
robot = wirecal.load_robot("se4300")
rig = wirecal.load_system("paper-3wire")

# %% 2. plan 30 poses the rig can measure, chosen for the wire model (D-optimal, O1)
plan = wirecal.plan(robot, rig, 30, n_candidates=400, n_validation=100, sigma=0.05e-3, seed=1)
print(plan, end="\n\n")
plan.save(out / "poses.csv")  # axis values in deg, to teach

# %% 3. simulate the campaign: a true robot with DH errors (σ 0.5 mm, 0.05°), wire noise
#       0.05 mm, and 10 extra validation poses the fit will not see
sim = wirecal.simulate(robot, rig, plan, n_validation=10, sigma=0.05e-3, seed=2)
print(sim, end="\n\n")
sim.save(out / "data.csv", truth=out / "truth.yaml")

# %% 4. calibrate from the raw readings (the CSV would do as well: wirecal.calibrate(robot,
#       out / "data.csv", rig, model="wire"))
cal = wirecal.calibrate(robot, sim, model="wire", sigma=0.05e-3)  # the stated reading noise
print(cal, end="\n\n")
print(cal.parameter_table(), end="\n\n")
cal.save(robot=out / "calibrated.yaml", json_file=out / "result.json")

# %% 5. evaluate: ISO 9283 on 5 validation poses × 10 cycles, the robot within its 0.05 mm
#       repeatability, located through the rig in the frame the calibration identified (RP
#       here is mostly the rig's noise on a located point, not the robot's repeatability)
test_poses = sim.data.validation().q[:5]
iso = wirecal.simulate(
    robot,
    rig,
    test_poses,
    truth=sim.truth,
    repeats=10,
    repeatability=0.05e-3,
    sigma=0.05e-3,
    seed=3,
)
ev = wirecal.evaluate(cal, iso, registration="identified")
print(ev, end="\n\n")

# %% 6. compensate: corrected axis values for targets in the base frame (here the nominal
#       TCP of the test poses), and the filtered targets for a Cartesian controller
targets = np.array([[2.0, 0.3, 0.6], [1.8, -0.4, 0.9], [2.2, 0.0, 0.4]])  # m
comp = wirecal.compensate(cal, targets)
print(comp, end="\n\n")

# %% 7. report: one self-contained HTML page
page = wirecal.html_report([cal, ev], out / "report.html", title="wirecal notebook tour")
print(f"wrote {page}", end="\n\n")

# %% the before/after table (mm)
stats = {label: (b, a) for label, b, a in cal.before_after()}
val_rms = stats["validation position error rms [mm]"]
rows = [
    ("calibration wire reading RMS", *stats["calibration wire reading residual RMS [mm]"]),
    ("validation TCP position error RMS", *val_rms),
    ("ISO 9283 TCP error RMS", ev.before.stats.rms * 1e3, ev.after.stats.rms * 1e3),
    ("ISO 9283 AP_P max", ev.before.ap_p.max() * 1e3, ev.after.ap_p.max() * 1e3),
]
print("before / after [mm]")
print(f"{'quantity':36} {'before':>9} {'after':>9}")
for label, before, after in rows:
    print(f"{label:36} {before:9.4f} {after:9.4f}")
