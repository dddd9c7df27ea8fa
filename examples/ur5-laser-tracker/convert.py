"""Convert the UR5 laser-tracker data of P. Jacobi (2025) into wirecal's measurement format.

Run from anywhere::

    python examples/ur5-laser-tracker/convert.py            # writes next to this script
    python examples/ur5-laser-tracker/convert.py --out DIR

Input (this folder, unchanged copies of the source, see README.md):
``3D_UR5_uncalibrated_grid_cleaned.csv`` and ``3D_UR5_uncalibrated_random_cleaned.csv`` with
columns ``step_order, x_t, y_t, z_t, x_dif, y_dif, z_dif, joint_1 … joint_6`` (mm, degrees).

Output: ``ur5_grid.csv`` and ``ur5_random.csv`` (``# length_unit: mm, angle_unit: deg``) with

* ``q1 … q6`` = ``joint_1 … joint_6`` [deg], the axis names of ``robot.yaml`` (and of the
  built-in ``ur5``);
* ``x, y, z`` = measured TCP position = target − dif [mm], in the robot base frame (the
  source's column name "dif" = target minus measured; the source does not state the sign);
* ``point`` = ``step_order``;
* ``split``: grid rows with an even ``step_order`` are ``calibration``, odd ones
  ``validation`` (every other pose of the grid, so both halves cover the whole workspace);
  every random row is ``validation`` (the source's test set).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from wirecal.io import Dataset, load_robot, write_measurements

HERE = Path(__file__).resolve().parent
SOURCES = {
    "ur5_grid.csv": "3D_UR5_uncalibrated_grid_cleaned.csv",
    "ur5_random.csv": "3D_UR5_uncalibrated_random_cleaned.csv",
}
JOINTS = [f"joint_{k}" for k in range(1, 7)]


def read_source(path: Path) -> dict[str, np.ndarray]:
    """The columns of one source file as float arrays (mm, degrees)."""
    with path.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    return {key: np.array([float(r[key]) for r in rows]) for key in rows[0]}


def to_dataset(columns: dict[str, np.ndarray], kind: str, axis_names: tuple[str, ...]) -> Dataset:
    """The source columns as a wirecal :class:`Dataset` (SI units)."""
    step = columns["step_order"].astype(np.int64)
    target_mm = np.stack([columns["x_t"], columns["y_t"], columns["z_t"]], axis=1)
    dif_mm = np.stack([columns["x_dif"], columns["y_dif"], columns["z_dif"]], axis=1)
    measured_mm = target_mm - dif_mm
    if kind == "grid":
        split = np.where(step % 2 == 0, "calibration", "validation")
    else:
        split = np.full(len(step), "validation")
    return Dataset(
        q=np.radians(np.stack([columns[j] for j in JOINTS], axis=1)),
        points=measured_mm * 1e-3,
        point_ids=step,
        split=split,
        axis_names=axis_names,
    )


def convert(out_dir: Path = HERE, source_dir: Path = HERE) -> list[Path]:
    """Write ``ur5_grid.csv`` and ``ur5_random.csv`` into ``out_dir``; return their paths."""
    robot = load_robot(HERE / "robot.yaml")
    written = []
    for name, source in SOURCES.items():
        kind = "grid" if "grid" in source else "random"
        dataset = to_dataset(read_source(source_dir / source), kind, robot.axis_names)
        write_measurements(out_dir / name, dataset, robot, length_unit="mm", angle_unit="deg")
        written.append(out_dir / name)
    return written


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=HERE, help="output folder (default: here)")
    args = parser.parse_args()
    for path in convert(args.out):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
