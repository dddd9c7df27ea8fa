"""Scaling (issue 17.5/17.7): study time against workers, and fit time against poses per model.

Usage::

    python benchmarks/scaling.py                        # both parts, section in results.md
    python benchmarks/scaling.py --seeds 10 --max-poses 10000 --output /tmp/scaling.md
    python benchmarks/scaling.py --part workers

Workers: ``wirecal.simulation.study`` of the paper's scenario (5 systems) over ``--seeds``
seeds, serially (``jobs=1``, in this process), with joblib's loky backend on 2 processes,
and on a Dask ``distributed.LocalCluster`` of 2 worker processes (the cluster's start-up is
timed separately, not in the study time). The rows are checked equal to the serial ones.

Poses: one ``run_calibration`` (the pipeline ``wirecal calibrate`` runs) per model and pose
count on simulated data of the SE4300 (paper truth, 3-wire rig, σ = 0.05 mm; the laser
tracker for ``position``, the 1D rig for ``point-distance``), 10² … ``--max-poses`` poses;
``distance-all`` stops at 10³ here: its own part (``--part pairs``) measures it to 10⁴
poses. Single runs: it is a scaling picture, not a kernel timing. BLAS is limited to one
thread per process.

Pairs (issue 17.3): ``distance-all`` on simulated SE4300 tracker points (σ = 0.05 mm
unweighted, and weighted by anisotropic point covariances), 10², 10³, 10⁴ poses:
``calibrate`` of the model (the API call ``wirecal calibrate`` makes: no pair list is
stored, the result's per-pair residuals summarised above 10³ poses; the script runs BLAS
on one thread, and the library holds the tile products to one thread whatever the
environment says, so a user's threaded BLAS costs the same), and
the pair sums alone — the
identifiability factor and the fit streamed over blocks of pairs with no pair list
(the measured distances recomputed per block): CPU time, the number of JᵀJ and cost
evaluations, the sums' peak allocation (tracemalloc) and the TCP validation error on 200
new poses (after a rigid registration: distances do not fix the frame).

The section "Scaling" of the output file is replaced, or appended at the end.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from pathlib import Path

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import numpy as np  # noqa: E402

TITLE = "## Scaling: study time against workers, fit time against poses (issue 17.5, 17.7)"
MODELS = ("position", "wire", "point-distance", "distance", "distance-all")


def _study_rows(rows):
    return [
        (r.system, r.model, r.achieved.tolist(), r.predicted.tolist(), r.failures) for r in rows
    ]


def workers_part(seeds: int) -> list[str]:
    import distributed

    from wirecal.io import load_robot
    from wirecal.simulation import ParallelOptions, paper_scenario, study

    scn = paper_scenario(load_robot("se4300"), seed=0)
    seed_list = list(range(1000, 1000 + seeds))
    out = [
        f"Study: the paper's scenario (50 + 50 poses, 5 systems), {seeds} seeds.",
        "",
        "| run | workers | wall [s] | speed-up | rows equal to serial |",
        "|---|---|---|---|---|",
    ]
    t0 = time.perf_counter()
    ref = _study_rows(study(scn, seed_list))
    t_serial = time.perf_counter() - t0
    out.append(f"| serial (jobs=1) | 1 | {t_serial:.1f} | 1.00 | - |")
    # the workers start and import wirecal once, before the timed run (joblib keeps the
    # loky executor, Dask its workers): the start-up is a fixed cost, not a per-seed one
    t0 = time.perf_counter()
    study(scn, seed_list[:2], parallel=ParallelOptions(2, "loky"))
    t_warm = time.perf_counter() - t0
    t0 = time.perf_counter()
    loky = _study_rows(study(scn, seed_list, parallel=ParallelOptions(2, "loky")))
    t_loky = time.perf_counter() - t0
    out.append(
        f"| joblib loky (worker start-up + 2 seeds {t_warm:.1f} s before, not counted) | 2 | "
        f"{t_loky:.1f} | {t_serial / t_loky:.2f} | {loky == ref} |"
    )
    t0 = time.perf_counter()
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        dask_opts = ParallelOptions(2, "dask", scheduler=client)
        study(scn, seed_list[:2], parallel=dask_opts)
        t_start = time.perf_counter() - t0
        t0 = time.perf_counter()
        dask = _study_rows(study(scn, seed_list, parallel=dask_opts))
        t_dask = time.perf_counter() - t0
    out.append(
        f"| Dask LocalCluster, 2 processes (start-up + 2 seeds {t_start:.1f} s before, not "
        f"counted) | 2 | "
        f"{t_dask:.1f} | {t_serial / t_dask:.2f} | {dask == ref} |"
    )
    return out


def _fit_once(model: str, n: int) -> tuple[float, float]:
    from wirecal.io import load_rig, load_robot
    from wirecal.measurement import WireNoise
    from wirecal.pipeline import CalibrationOptions, run_calibration
    from wirecal.planning import candidate_poses
    from wirecal.simulation import paper_true_se4300, simulate_tracker_data, simulate_wire_data

    nominal = load_robot("se4300")
    truth = paper_true_se4300(nominal)
    rng = np.random.default_rng(n)
    if model == "position":
        q = candidate_poses(nominal, None, n, rng).q
        data = simulate_tracker_data(truth, q, sigma=0.05e-3, rng=rng)
        system = None
    else:
        system = load_rig("paper-1d" if model == "point-distance" else "paper-3wire")
        q = candidate_poses(nominal, system, n, rng, max_draws=50 * n + 10_000).q
        data = simulate_wire_data(truth, system, q, noise=WireNoise(sigma=0.05e-3), rng=rng)
    opts = CalibrationOptions(model=model)
    t0, c0 = time.perf_counter(), time.process_time()
    run = run_calibration(nominal, data, system, opts)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    if not run.result.success:
        raise SystemExit(f"error: {model} at {n} poses did not converge")
    return wall, cpu


def poses_part(max_poses: int) -> list[str]:
    sizes = [n for n in (100, 1_000, 10_000, 100_000) if n <= max_poses]
    out = [
        "Fit time of one `run_calibration`, CPU [s] (wall [s] in brackets; simulated SE4300 "
        "data, σ = 0.05 mm; CPU time is the steadier number on the shared machine):",
        "",
        "| model | " + " | ".join(f"{n:,} poses" for n in sizes) + " |",
        "|---|" + "---|" * len(sizes),
    ]
    for model in MODELS:
        cells = []
        for n in sizes:
            if model == "distance-all" and n > 1_000:
                cells.append("(section 1)")
                continue
            try:
                wall, cpu = _fit_once(model, n)
                cells.append(f"{cpu:.2f} ({wall:.1f})")
            except MemoryError:
                cells.append("out of memory")
            print(model, n, cells[-1], flush=True)
        out.append(f"| {model} | " + " | ".join(cells) + " |")
    return out


class _StreamedPairs:
    """The all-pairs distance sums with no pair list: what a model that does not store
    its n(n−1)/2 distances gives the fit (``fit_pair_sums``)."""

    def __init__(self, robot, q, points, cov=None):
        self.robot, self.q, self.points, self.cov = robot, q, points, cov
        self.n_robot = robot.parameter_vector().size
        # as DistanceModel: the points' error factors (the χ² test's tr Q², _noise_gram)
        self.noise_factors = None if cov is None else np.linalg.cholesky(cov)

    def model_points(self, x):
        from wirecal.kinematics import tcp_positions

        return tcp_positions(self.robot, self.q, np.asarray(x, dtype=float)[: self.n_robot])

    def normal_equations(self, x, cols, level="normal"):
        from wirecal.identification._pairs_normal import pair_normal_equations, pair_sums_memo
        from wirecal.kinematics import parameter_jacobian, tcp_positions

        xr = np.asarray(x, dtype=float)[: self.n_robot]
        hit = pair_sums_memo(self, xr, cols, level)  # as DistanceModel: the last JᵀJ kept
        if hit is not None:
            return hit
        p = tcp_positions(self.robot, self.q, xr)
        jp = None if level == "cost" else parameter_jacobian(self.robot, self.q, xr)[:, :, cols]
        eq = pair_normal_equations(p, jp, self.points, self.cov, level=level)
        if eq.normal is not None:
            self._pair_sums_memo = (xr.tobytes(), np.array(cols), eq)
        return eq

    def residuals(self, x):
        return np.zeros(0)  # the per-pair list is what this path leaves out


def _pairs_case(n: int, weighted: bool = False) -> tuple[list[str], str, float]:
    import resource
    import tracemalloc

    from wirecal.geometry import fit_rigid_transform
    from wirecal.identification import (
        DistanceModel,
        analyse_identifiability,
        calibrate,
        free_mask,
    )
    from wirecal.identification._fit import FitSettings
    from wirecal.identification._identifiability import parameter_units
    from wirecal.identification._pairs_fit import fit_pair_sums
    from wirecal.identification._pairs_normal import COMPILED_FROM, pair_gram_factor
    from wirecal.io import load_robot
    from wirecal.kinematics import parameter_jacobian, tcp_positions
    from wirecal.simulation import paper_true_se4300

    nominal = load_robot("se4300")
    truth = paper_true_se4300(nominal)
    rng = np.random.default_rng(n)
    lim = nominal.limits
    lo, hi = np.maximum(lim[:, 0], -2.5), np.minimum(lim[:, 1], 2.5)
    q = rng.uniform(lo, hi, (n, nominal.n_axes))
    cov = None
    if weighted:  # anisotropic point errors, σ 0.02–0.08 mm per axis, random orientation
        rot = np.linalg.qr(rng.normal(size=(n, 3, 3)))[0]
        var = rng.uniform(0.02e-3, 0.08e-3, (n, 3)) ** 2
        cov = np.einsum("nab,nb,ncb->nac", rot, var, rot)
        noise = np.einsum("nab,nb->na", rot, np.sqrt(var) * rng.normal(size=(n, 3)))
        points = tcp_positions(truth, q) + noise
    else:
        points = tcp_positions(truth, q) + rng.normal(0, 0.05e-3, (n, 3))
    q_val = rng.uniform(lo, hi, (200, nominal.n_axes))

    def validation_mm(robot_x):
        cal = nominal.with_parameter_vector(robot_x)
        fit = fit_rigid_transform(tcp_positions(cal, q_val), tcp_positions(truth, q_val))
        return float(np.sqrt(np.mean(np.asarray(fit.residuals) ** 2))) * 1e3

    full_cell = "—"
    if n <= 10_000:
        c0, t0 = time.process_time(), time.perf_counter()
        res = calibrate(
            DistanceModel.build(
                nominal, q, points, pairs="all", sigma=0.05e-3, point_covariance=cov
            )
        )
        cpu, wall = time.process_time() - c0, time.perf_counter() - t0
        full_cell = f"{cpu:.2f} ({wall:.1f}), nfev {res.nfev}, {validation_mm(res.x):.4f} mm"
    x0 = nominal.parameter_vector()
    small = DistanceModel.build(nominal, q[:3], points[:3], pairs="all")
    layout, free = small.layout, free_mask(small, None, None)
    units = parameter_units(layout)
    # the weights as DistanceModel's: covariances over a mean distance variance (here 2 × the
    # mean per-axis variance: a common factor, which changes neither x nor the covariance)
    pc = None if cov is None else cov / (2.0 * float(np.mean(np.einsum("naa->n", cov))) / 3.0)
    model = _StreamedPairs(nominal, q, points, pc)
    tracemalloc.start()
    c0, t0 = time.process_time(), time.perf_counter()
    cols_f = np.flatnonzero(free)
    eq = model.normal_equations(x0, cols_f)
    jp = parameter_jacobian(nominal, q, x0)[:, :, cols_f]
    factor = np.zeros((cols_f.size, len(layout)))
    factor[:, cols_f] = pair_gram_factor(
        tcp_positions(nominal, q, x0), jp, points, pc, units[cols_f], eq.normal
    )
    ident = analyse_identifiability(factor, layout, free)
    t_ident = time.process_time() - c0
    cols = np.flatnonzero(ident.identifiable)
    inf = np.full(x0.size, np.inf)
    st = FitSettings(units, -inf, inf, 1e-4, None, 1e-14)

    def full(z):
        x = x0.copy()
        x[cols] = z
        return x

    ls = {"ftol": st.tol, "xtol": st.tol, "gtol": st.tol, "bounds": (-inf[cols], inf[cols])}
    # the model keeps its last JᵀJ: the fit's first step reuses the identifiability's
    pos = np.searchsorted(cols_f, cols)
    first = eq.normal[np.ix_(pos, pos)]
    sol = fit_pair_sums(model, cols, full, x0, units[cols], ls, "trf", first_normal=first)
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    peak = tracemalloc.get_traced_memory()[1] / 1e6
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3
    val = validation_mm(full(sol.x))
    compiled = n * (n - 1) // 2 >= COMPILED_FROM and _kernel_state()[0]
    cell = (
        f"{cpu:.2f} ({wall:.1f}); identifiability {t_ident:.2f}; nfev {sol.nfev}, "
        f"JᵀJ {sol.n_normal + 1}; {'numba' if compiled else 'numpy'} kernel; "
        f"peak {peak:.0f} MB (process RSS {rss:.0f} MB); {val:.4f} mm"
    )
    kind = "weighted" if weighted else "unweighted"
    return [f"| {n:,} | {kind} | {n * (n - 1) // 2:,} | {full_cell} | {cell} |"], cell, cpu


_KERNEL: list = []


def _kernel_state() -> tuple[bool, float]:
    """Whether the compiled kernel is on, and the CPU time its first load took (numba's
    import and the kernel's compilation, or its load from numba's cache)."""
    if not _KERNEL:
        from wirecal.identification._pairs_kernel import kernel

        c0 = time.process_time()
        on = kernel()[1]
        _KERNEL.append((on, time.process_time() - c0))
    return _KERNEL[0]


#: Goals of issue 17.3 [s CPU]: the whole fit (identifiability and covariance included).
PAIRS_GOALS = {1_000: 0.5, 10_000: 10.0}


def pairs_part(max_poses: int) -> list[str]:
    from wirecal.identification._pairs_kernel import fast_path_note

    sizes = [n for n in (100, 1_000, 10_000) if n <= max_poses]
    on, t_load = _kernel_state()
    out = [
        "distance-all (issue 17.3), simulated SE4300 tracker points (unweighted: σ = 0.05 mm; "
        "weighted: anisotropic point covariances, 0.02–0.08 mm per axis): CPU [s] "
        "(wall [s]); nfev = cost evaluations of the solver, JᵀJ = normal-matrix passes "
        "(identifiability included); validation = TCP RMS on 200 new poses after a rigid "
        "registration; peak = the sums' Python allocations (tracemalloc):",
        "",
        (
            f"Compiled kernel: numba, loaded in {t_load:.2f} s CPU once per process (numba's "
            "import and the kernel from numba's cache; the first compilation on a machine "
            "takes ~2 s more), not in the rows below; used from 2·10⁶ pairs (2,000 poses) on."
            if on
            else f"Compiled kernel: off — {fast_path_note()}."
        ),
        "",
        "| poses | points | pairs | `calibrate` (the whole fit, as the CLI runs it) | "
        "pair sums alone, "
        "no pair list |",
        "|---|---|---|---|---|",
    ]
    goals = []
    for n in sizes:
        for weighted in (False, True):
            rows, cell, cpu = _pairs_case(n, weighted)
            print(n, weighted, cell, flush=True)
            out += rows
            if n in PAIRS_GOALS:
                goal = PAIRS_GOALS[n]
                kind = "weighted" if weighted else "unweighted"
                goals.append(
                    f"- goal: {n:,} poses {kind} ≤ {goal:g} s CPU (pair sums): {cpu:.2f} s — "
                    + ("met" if cpu <= goal else "not met")
                )
    out += ["", *goals]
    if max_poses >= 100_000:
        out.append(
            "- 10⁵ poses not run: 5·10⁹ pairs, ~100× the 10⁴ fit (every pass is linear in the "
            "pairs), far beyond the 2 minutes this row may take."
        )
    return out


def _write(path: Path, lines: list[str]) -> None:
    text = path.read_text() if path.exists() else ""
    section = TITLE + "\n\n" + "\n".join(lines) + "\n"
    pattern = re.compile(re.escape(TITLE) + r"\n.*?(?=\n## |\Z)", re.S)
    text = (
        pattern.sub(section.rstrip("\n"), text)
        if pattern.search(text)
        else (text.rstrip("\n") + "\n\n" + section)
    )
    path.write_text(text if text.endswith("\n") else text + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--max-poses", type=int, default=100_000)
    ap.add_argument("--part", choices=("all", "workers", "poses", "pairs"), default="all")
    ap.add_argument("--output", type=Path, default=Path(__file__).with_name("results.md"))
    args = ap.parse_args(argv)
    try:
        load = " ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        load = "unknown"
    lines = [
        f"- {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {os.cpu_count()} cores, "
        f"load average at start {load}, BLAS threads 1 per process; the machine is shared, "
        "so wall times depend on the load.",
        "",
    ]
    if args.part in ("all", "workers"):
        lines += [*workers_part(args.seeds), ""]
    if args.part in ("all", "poses"):
        lines += [*poses_part(args.max_poses), ""]
    if args.part in ("all", "pairs"):
        lines += [*pairs_part(args.max_poses), ""]
    lines.append("_command: `python benchmarks/scaling.py " + " ".join(sys.argv[1:]) + "`_")
    _write(args.output, lines)
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
