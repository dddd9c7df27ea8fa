"""Large inputs (issue 13.9): wall time and peak memory of ``wirecal calibrate`` on a
200,000-row laser-tracker file, as a user runs it.

Usage::

    python benchmarks/bench_large.py                       # 200,000 rows, writes results.md
    python benchmarks/bench_large.py --rows 20000 --output /tmp/large.md
    python benchmarks/bench_large.py --threads env         # BLAS threads as the shell sets

The data are made by ``wirecal simulate --robot ur5 --tracker -n ROWS --seed 1`` (not timed);
then ``wirecal calibrate ur5 big.csv --model position --json r.json -o cal.yaml`` runs as a
child process, ``repeats`` times. Wall time is ``time.perf_counter`` around the child; peak
memory is the child's maximum resident set size and CPU its user + system time, both from
``os.wait4`` (the rusage of that one child — ``getrusage(RUSAGE_CHILDREN)`` would also count
the simulate run). The section "Large inputs" of the output file is replaced (or appended).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

from _common import Section, machine_facts

TITLE = "6. Large inputs: `wirecal calibrate` on 200,000 tracker rows (issue 13.9)"
GOAL_WALL_S = 20.0
GOAL_PEAK_MIB = 1024.0
#: The same command before the 13.9 work (main at bafd831, 2026-12-16 19:19 UTC, load
#: average 1.2, /usr/bin/time -v), kept in the section for comparison.
BASELINE = "before the 13.9 work (bafd831): 44.5 s wall, 43.2 s CPU, 1508 MiB peak RSS"


def _wirecal() -> list[str]:
    exe = shutil.which("wirecal", path=str(Path(sys.executable).parent))
    if exe is None:
        raise SystemExit("error: the wirecal command is not installed next to this python")
    return [exe]


def _child(cmd: list[str], cwd: Path, env: dict[str, str]) -> tuple[float, float, float]:
    """Wall time [s], CPU time [s] and peak RSS [MiB] of one run of ``cmd``."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"error: {' '.join(cmd)} exited with {proc.returncode}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0  # kB on Linux -> MiB


def run(rows: int, repeats: int, env: dict[str, str], workdir: Path) -> Section:
    wirecal = _wirecal()
    data = workdir / "big.csv"
    t_start = time.perf_counter()
    simulate = ["simulate", "--robot", "ur5", "--tracker", "-n", str(rows), "--seed", "1"]
    subprocess.run(
        [*wirecal, *simulate, "-o", str(data)],
        check=True,
        env=env,
        stdout=subprocess.DEVNULL,
    )
    cmd = [*wirecal, "calibrate", "ur5", "big.csv", "--model", "position"]
    cmd += ["--json", "r.json", "-o", "cal.yaml"]
    sec = Section(
        "large",
        TITLE.replace("200,000", f"{rows:,}"),
        ["run", "wall [s]", "CPU user+sys [s]", "peak RSS [MiB]", "result JSON [kB]"],
    )
    walls, peaks, cpus = [], [], []
    for k in range(repeats):
        wall, cpu, peak = _child(cmd, workdir, env)
        size = (workdir / "r.json").stat().st_size / 1024.0
        sec.add(k + 1, f"{wall:.1f}", f"{cpu:.1f}", f"{peak:.0f}", f"{size:.0f}")
        walls.append(wall)
        peaks.append(peak)
        cpus.append(cpu)
    best_wall, worst_peak = min(walls), max(peaks)
    sec.goals.append(
        (f"wall time ≤ {GOAL_WALL_S:.0f} s: best of {repeats} {best_wall:.1f} s", best_wall <= 20)
    )
    sec.goals.append((f"peak memory ≤ 1 GiB: {worst_peak:.0f} MiB", worst_peak <= GOAL_PEAK_MIB))
    facts = dict(machine_facts(env.get("OPENBLAS_NUM_THREADS", "unset (library default)")))
    sec.notes.append(
        f"command: `{' '.join(['wirecal', *cmd[1:]])}` on `wirecal simulate --robot ur5 "
        f"--tracker -n {rows} --seed 1` data ({data.stat().st_size / 1e6:.0f} MB CSV)"
    )
    sec.notes.append(
        f"{facts['date']}, {facts['cores']} cores, load average at start "
        f"{facts['load average at start (1, 5, 15 min)']}, BLAS threads "
        f"{facts['BLAS threads (OPENBLAS/OMP/MKL_NUM_THREADS)']}: the machine is shared, so "
        "wall time depends on the load; CPU time is the steadier number"
    )
    k_best = walls.index(best_wall)
    if best_wall > 1.5 * cpus[k_best]:
        sec.notes.append(
            f"the best run's wall time is {best_wall / cpus[k_best]:.1f}× its CPU time: the "
            "child waited for a core; with a core to itself (one BLAS thread) the wall time "
            "is about the CPU time"
        )
    if rows == 200_000:
        sec.notes.append(BASELINE)
    sec.notes.append(
        "peak RSS and CPU time from os.wait4 (the calibrate child alone); per-pose details "
        "are left out of the JSON above 2000 poses (`--json-detail` puts them in)"
    )
    sec.seconds = time.perf_counter() - t_start
    return sec


def _write(section: Section, output: Path) -> None:
    text = "# wirecal benchmark results\n"
    if output.exists():
        text = output.read_text(encoding="utf-8")
    lines = text.splitlines(keepends=True)
    start = next((i for i, ln in enumerate(lines) if ln.startswith("## 6. Large inputs")), None)
    block = section.markdown() + "\n"
    if start is None:
        new = text.rstrip("\n") + "\n\n" + block
    else:
        end = next(
            (i for i in range(start + 1, len(lines)) if lines[i].startswith("## ")), len(lines)
        )
        new = "".join(lines[:start]) + block + "".join(lines[end:])
    output.write_text(new, encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--rows", type=int, default=200_000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument(
        "--threads",
        default="1",
        help="BLAS threads of the child (default 1, as benchmarks/run.py); 'env' keeps "
        "the environment's setting",
    )
    p.add_argument("--output", default=str(Path(__file__).with_name("results.md")))
    p.add_argument("--keep", default=None, help="directory for the data (default: temporary)")
    args = p.parse_args(argv)
    env = dict(os.environ)
    if args.threads != "env":
        for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            env[var] = args.threads
    if args.keep:
        workdir = Path(args.keep)
        workdir.mkdir(parents=True, exist_ok=True)
        section = run(args.rows, args.repeats, env, workdir)
    else:
        with tempfile.TemporaryDirectory(prefix="wirecal-large-") as tmp:
            section = run(args.rows, args.repeats, env, Path(tmp))
    print(section.console())
    _write(section, Path(args.output))
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
