"""Per-fit cost against an earlier revision, side by side in one process.

The earlier revision's ``src/wirecal`` is exported with ``git archive`` into a temporary
directory as the package ``wirecal_ref`` (its imports rewritten), so both versions run in
the same interpreter, interleaved call by call: the machine's load hits both alike and the
ratio of each pair of CPU times is a fair speed-up on a shared machine. Every pair of
results is compared bit for bit (parameters and standard deviations of each fit, every row
value of each study seed).

* the five models of ``bench_identification`` (SE4300, 50 poses, σ = 0.05 mm), ``--repeats``
  interleaved pairs each;
* ``--study-seeds`` seeds of ``wirecal study`` (the paper's scenario, 5 systems, its default
  noise: σ 0.05 mm, 1 mm repeatability, 5 repeats), seed by seed interleaved.

Usage: ``python benchmarks/fit_speed_compare.py --ref main`` (BLAS threads 1 as in run.py).
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import subprocess
import sys
import tarfile
import tempfile
import time
from io import BytesIO
from pathlib import Path

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))
REF = "wirecal_ref"


def export_reference(rev: str, into: Path) -> None:
    """``src/wirecal`` of ``rev`` as the package ``wirecal_ref`` under ``into``."""
    blob = subprocess.run(
        ["git", "-C", str(ROOT), "archive", "--format=tar", rev, "src/wirecal"],
        check=True,
        capture_output=True,
    ).stdout
    with tarfile.open(fileobj=BytesIO(blob)) as tar:
        tar.extractall(into, filter="data")
    pkg = into / REF
    (into / "src" / "wirecal").rename(pkg)
    for path in pkg.rglob("*.py"):
        text = path.read_text()
        text = re.sub(r"\bwirecal\.", f"{REF}.", text)
        text = re.sub(r"^(\s*)import wirecal\b", rf"\1import {REF}", text, flags=re.M)
        text = text.replace("from wirecal import", f"from {REF} import")
        text = text.replace('"wirecal"', f'"{REF}"')
        path.write_text(text)


def _models(pkg: str, scn, n: int):
    from bench_identification import ROUGH, SIGMA

    ident = importlib.import_module(f"{pkg}.identification")
    io = importlib.import_module(f"{pkg}.io")
    sim = importlib.import_module(f"{pkg}.simulation")
    nom, rigs, q = io.load_robot("se4300"), sim.paper_rigs(), scn.q[:n]
    pts = scn.tracker[:n]
    return ident.calibrate, {
        "position": ident.PositionModel.build(nom, q, pts, ROUGH, sigma=SIGMA),
        "distance": ident.build_model("distance", nom, q, points=pts, sigma=SIGMA),
        "distance-all": ident.build_model("distance-all", nom, q, points=pts, sigma=SIGMA),
        "point-distance": ident.build_model(
            "point-distance", nom, q, readings=scn.one_d[:n], rig=rigs["paper-1d"]
        ),
        "wire": ident.build_model("wire", nom, q, readings=scn.three[:n], rig=rigs["paper-3wire"]),
    }


def compare_fits(repeats: int, n: int = 50) -> None:
    from bench_identification import Scenario

    scn = Scenario(200)
    cal_ref, ref = _models(REF, scn, n)
    cal_new, new = _models("wirecal", scn, n)
    print(f"identification of {n} poses (CPU time per fit, median of {repeats} pairs)")
    for kind in ref:
        a, b = cal_ref(ref[kind]), cal_new(new[kind])
        same = np.array_equal(a.x, b.x, equal_nan=True) and np.array_equal(
            a.std, b.std, equal_nan=True
        )
        t_ref, t_new = [], []
        for _ in range(repeats):
            t = time.process_time()
            cal_ref(ref[kind])
            t_ref.append(time.process_time() - t)
            t = time.process_time()
            cal_new(new[kind])
            t_new.append(time.process_time() - t)
        ratio = np.median(np.array(t_ref) / np.array(t_new))
        print(
            f"  {kind:15s} ref {np.median(t_ref) * 1e3:6.1f} ms   now {np.median(t_new) * 1e3:6.1f}"
            f" ms   speed-up {ratio:.2f}x   x, std {'identical' if same else 'DIFFER'}"
        )


def _study(pkg: str):
    io = importlib.import_module(f"{pkg}.io")
    sim = importlib.import_module(f"{pkg}.simulation")
    meas = importlib.import_module(f"{pkg}.measurement")
    rigs = {k: io.load_rig(k) for k in ("paper-1d", "paper-multiplexed", "paper-3wire")}
    scn = sim.paper_scenario(
        io.load_robot("se4300"),
        seed=0,
        noise=meas.WireNoise(sigma=0.05e-3),
        repeatability=1e-3,
        repeats=5,
        rigs=rigs,
    )
    return sim.study, scn


def compare_study(seeds: int) -> None:
    (st_ref, scn_ref), (st_new, scn_new) = _study(REF), _study("wirecal")
    fields = ("achieved", "predicted", "achieved_registered", "predicted_registered")
    t_ref = t_new = 0.0
    ratios, same = [], True
    for seed in range(1000, 1000 + seeds):
        t = time.process_time()
        a = st_ref(scn_ref, [seed])
        d_ref = time.process_time() - t
        t = time.process_time()
        b = st_new(scn_new, [seed])
        d_new = time.process_time() - t
        t_ref, t_new = t_ref + d_ref, t_new + d_new
        ratios.append(d_ref / d_new)
        same &= all(
            np.array_equal(getattr(x, f), getattr(y, f), equal_nan=True)
            for x, y in zip(a, b, strict=True)
            for f in (*fields, "chi2_ratio")
        )
    print(
        f"study, {seeds} seeds (5 systems): ref {t_ref / seeds * 1e3:.0f} ms/seed, now "
        f"{t_new / seeds * 1e3:.0f} ms/seed CPU; speed-up {t_ref / t_new:.2f}x (per-seed "
        f"median {np.median(ratios):.2f}x); rows "
        f"{'identical' if same else 'DIFFER'}"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ref", default="main", help="git revision to compare with")
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--study-seeds", type=int, default=8)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        export_reference(args.ref, Path(tmp))
        sys.path.insert(0, tmp)
        print(f"reference {args.ref}; load average {os.getloadavg()}", flush=True)
        compare_fits(args.repeats)
        if args.study_seeds:
            compare_study(args.study_seeds)
        print(f"load average {os.getloadavg()}")


if __name__ == "__main__":
    main()
