"""Row group "jobs" — the whole jobs of issue 17 (items 1–4), each beside what it replaced,
measured side by side in this run.

* start-up: ``wirecal robots`` and ``wirecal --help`` as child processes (start to exit)
  through the console script's import path (``wirecal.cli:main``: the light path, rich
  without typer), beside the same command through the typer app (``_app.run``: what every
  start ran before the light path), output captured (plain text) and on a terminal (a
  pty: styled); median of repeats, interleaved.
* FK and the axis Jacobian at batch 1 (UR5): wirecal's public call (the small-batch path)
  beside the general vectorised chain (the same call with the parameter vector given) and a
  plain numpy 4×4 product chain written for the benchmark, the stand-in for the peers'
  per-pose loops when roboticstoolbox-python / pybotics are not installed (section 1 has
  them when they are).
* distance-all: the fit on the normal equations beside the dense all-rows fit of before
  (the normal-equation hooks switched off), same data (section 3's SE4300 scenario).
* the 700-pose single-wire point-distance fit of a simulated IRB 120 with quantised data
  (joint angles rounded to 0.1°, readings to 0.01 mm, the workspace narrowed to make weak
  directions): trf with unit scaling (the default), trf with ``x_scale='jac'`` and
  Levenberg–Marquardt, with the validation error (RMS TCP error on 200 further poses).
"""

from __future__ import annotations

import dataclasses
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy.optimize
from _common import Section, fmt_ratio, fmt_time, measure_group

from wirecal.identification import DistanceModel, build_model, calibrate
from wirecal.io import load_rig, load_robot
from wirecal.kinematics import axis_jacobian, robot_parameter_names, tcp_poses, tcp_positions
from wirecal.simulation import random_poses, simulate_wire_data

START_GOAL_S = 0.3
DISTANCE_ALL_GOAL_S = 0.5
ILL_GOAL_S = 3.0
SOLVER_TEXT = {
    "trf": "trf, x_scale = the parameters' units (the default)",
    "trf jac": "trf, x_scale='jac'",
    "lm": "Levenberg–Marquardt (lm)",
}


def _child_time(code: str, cwd: str, tty: bool = False) -> tuple[float, float]:
    """Wall and CPU seconds (user + system) of one child process running ``code``; with
    ``tty`` its output goes to a pseudo-terminal (read and dropped here)."""
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).parents[1] / "src")}
    for name in ("FORCE_COLOR", "TTY_COMPATIBLE", "TERMINAL_WIDTH", "COLUMNS"):
        env.pop(name, None)  # the layout and styling a user's shell gives, not the runner's
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    reader = None
    if tty:
        import pty
        import threading

        master, slave = pty.openpty()

        def drain() -> None:
            try:
                while os.read(master, 65536):
                    pass
            except OSError:  # the child closed the terminal
                pass

        reader = threading.Thread(target=drain, daemon=True)
        reader.start()
    t = time.perf_counter()
    if tty:
        done = subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, check=False,
                              stdout=slave, stderr=subprocess.PIPE, text=True)  # fmt: skip
    else:
        done = subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, check=False,
                              capture_output=True, text=True)  # fmt: skip
    wall = time.perf_counter() - t
    if tty:
        os.close(slave)
        assert reader is not None
        reader.join(timeout=5)
        os.close(master)
    if done.returncode != 0:  # say why, instead of a bare CalledProcessError
        last = (done.stderr.strip().splitlines() or ["(no stderr)"])[-1]
        raise RuntimeError(f"child `python -c {code!r}` exited {done.returncode}: {last}")
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    return wall, cpu


def _startup(sec: Section, repeats: int) -> None:
    light = "import sys; from wirecal.cli import main; sys.exit(main({args!r}))"
    typer = "import sys; from wirecal.cli._app import run; sys.exit(run({args!r}))"
    with tempfile.TemporaryDirectory() as cwd:  # no folder named like a robot in the cwd
        for args in (["robots"], ["--help"]):
            kinds = ("light", "typer", "light tty", "typer tty", "python")
            per: dict[str, list[tuple[float, float]]] = {k: [] for k in kinds}
            for _ in range(repeats):  # interleaved, one child each per repeat
                for kind in kinds:
                    code = "pass" if kind == "python" else (light if "light" in kind else typer)
                    per[kind].append(_child_time(code.format(args=args), cwd, "tty" in kind))
            wall = {k: float(np.median([w for w, _ in v])) for k, v in per.items()}
            cpu = {k: float(np.median([c for _, c in v])) for k, v in per.items()}
            job = f"`wirecal {' '.join(args)}` start to exit"
            load, cores = os.getloadavg()[0], os.cpu_count() or 1
            for suffix, where in (("", "output captured"), (" tty", "on a terminal")):
                mine, before = per["light" + suffix], per["typer" + suffix]
                pairs = zip(before, mine, strict=True)
                ratio = float(np.median([b[0] / m[0] for b, m in pairs]))
                w, c = wall["light" + suffix], cpu["light" + suffix]
                # on a machine loaded past its cores the wall time is the queue's: there the
                # CPU time (what the process needs) decides, and the row says so
                met = "yes" if w <= START_GOAL_S else "no"
                if w > START_GOAL_S and c <= START_GOAL_S and load > cores:
                    met = f"by CPU (load {load:.1f} on {cores} cores)"
                sec.add(
                    f"{job}, {where} (wall; CPU {fmt_time(c)})",
                    fmt_time(w),
                    f"{fmt_time(wall['typer' + suffix])}, CPU {fmt_time(cpu['typer' + suffix])}"
                    " (through the typer app, as every start before the light path)",
                    fmt_ratio(ratio),
                    f"≤ {START_GOAL_S} s",
                    met,
                )
                text = (
                    f"{job} ({where}) ≤ {START_GOAL_S} s: {fmt_time(w)} wall, "
                    f"{fmt_time(c)} CPU, load {load:.1f} on {cores} cores"
                )
                sec.goals.append((text, met != "no"))
            sec.notes.append(
                f"{job}: a bare `python -c pass` takes {fmt_time(wall['python'])} wall, "
                f"{fmt_time(cpu['python'])} CPU here (interpreter start, the floor of any "
                "command); captured and on a terminal alike, the entry point prints through "
                "rich without typer or click (the help built from the renderables typer's "
                "help uses, tested equal to typer's output)"
            )


def _plain_chain(robot):
    """A plain numpy 4×4 product chain of standard DH (no base, no tool, no coupling): the
    per-pose loop a peer library runs, written for this benchmark."""
    dh = [(j.a, j.d, j.alpha, j.theta) for j in robot.joints]

    def fk(q):
        t = np.eye(4)
        for (a, d, al, th), x in zip(dh, q, strict=True):
            ct, st = math.cos(th + x), math.sin(th + x)
            ca, sa = math.cos(al), math.sin(al)
            t = t @ np.array(
                [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st],
                 [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]]
            )  # fmt: skip
        return t

    return fk


def _batch_one(sec: Section, repeats: int) -> None:
    from _peers import RTB, rtb_ets_fk, rtb_ets_jacob0, rtb_robot

    robot = load_robot("ur5")  # standard DH, no base, no tool, identity coupling
    q = random_poses(robot, 1, np.random.default_rng(3))
    q0 = q[0].copy()
    params = robot.parameter_vector()
    plain = _plain_chain(robot)
    err = float(np.abs(plain(q[0]) - tcp_poses(robot, q)[0]).max())
    sec.check(
        f"plain numpy chain equals wirecal's TCP pose (UR5): max |Δ| = {err:.1e}", err < 1e-12
    )
    fns = {
        "fast": lambda: tcp_poses(robot, q),
        "general": lambda: tcp_poses(robot, q, params),
        "plain": lambda: plain(q[0]),
        "jfast": lambda: axis_jacobian(robot, q, orientation=True),
        "jgeneral": lambda: axis_jacobian(robot, q, params, orientation=True),
    }
    if RTB is not None:
        bot = rtb_robot(robot)
        ets_fk, ets_jac = rtb_ets_fk(bot), rtb_ets_jacob0(bot)
        fns["ets"] = lambda: ets_fk(q0)
        fns["jets"] = lambda: ets_jac(q0)
        e_fk = float(np.abs(ets_fk(q0) - tcp_poses(robot, q)[0]).max())
        e_j = float(np.abs(ets_jac(q0) - axis_jacobian(robot, q, orientation=True)[0]).max())
        text = (
            "rtb ETS.eval / ETS.jacob0 (C) equal wirecal's TCP pose / axis Jacobian (UR5, "
            f"batch 1): max |Δ| = {e_fk:.1e}, {e_j:.1e}"
        )
        sec.check(text, max(e_fk, e_j) < 1e-12)
    g = measure_group(fns, repeats=repeats, min_time=0.05)
    t = {k: v.median for k, v in g.timings.items()}
    peer = "ets" if "ets" in fns else "plain"
    vs_peer = g.ratio(peer, "fast")
    peer_text = "rtb ETS.eval (C)" if peer == "ets" else "plain numpy chain (peer stand-in)"
    beside = f"{fmt_time(t[peer])} {peer_text}; {fmt_time(t['general'])} general path"
    if peer == "ets":
        beside += f"; {fmt_time(t['plain'])} plain numpy chain"
    sec.add(
        "FK at batch 1 (UR5 tcp_poses, 4×4)",
        fmt_time(t["fast"]),
        beside,
        f"{fmt_ratio(vs_peer)} vs {'rtb C' if peer == 'ets' else 'plain'}, "
        f"{fmt_ratio(g.ratio('general', 'fast'))} vs general",
        f"≥ the faster peer ({peer_text}): ≥ 1×",
        "yes" if vs_peer >= 1.0 else "no",
    )
    jpeer = "jets" if "jets" in fns else "jgeneral"
    j_vs = g.ratio(jpeer, "jfast")
    sec.add(
        "axis Jacobian at batch 1 (UR5, 6 × 6)",
        fmt_time(t["jfast"]),
        (f"{fmt_time(t['jets'])} rtb ETS.jacob0 (C); " if jpeer == "jets" else "")
        + f"{fmt_time(t['jgeneral'])} general path",
        f"{fmt_ratio(j_vs)} vs {'rtb C' if jpeer == 'jets' else 'general'}, "
        f"{fmt_ratio(g.ratio('jgeneral', 'jfast'))} vs general",
        "≥ the faster peer: ≥ 1×" if jpeer == "jets" else "—",
        ("yes" if j_vs >= 1.0 else "no") if jpeer == "jets" else "—",
    )
    sec.goals.append((f"FK at batch 1 not slower than the {peer_text}: {fmt_ratio(vs_peer)}",
                      vs_peer >= 1.0))  # fmt: skip
    if jpeer == "jets":
        sec.goals.append((f"axis Jacobian at batch 1 not slower than rtb ETS.jacob0 (C): "
                          f"{fmt_ratio(j_vs)}", j_vs >= 1.0))  # fmt: skip


def _distance_all(sec: Section, quick: bool) -> None:
    from bench_identification import Scenario

    sizes = [100, 300] if quick else [100, 300, 1000]
    sc = Scenario(max(sizes))
    for n in sizes:
        model = sc.model("distance-all", n)
        per: dict[str, list[float]] = {"new": [], "dense": []}
        results = {}
        for _ in range(1 if n >= 1000 else 3):
            for key in ("new", "dense"):
                if key == "dense":
                    has = DistanceModel.has_normal_equations
                    gram = DistanceModel.gram_factor
                    DistanceModel.has_normal_equations = property(lambda self: False)  # type: ignore[method-assign,assignment]
                    DistanceModel.gram_factor = lambda self, x, free: None  # type: ignore[method-assign,assignment]
                try:
                    t = time.perf_counter()
                    results[key] = calibrate(model)
                    per[key].append(time.perf_counter() - t)
                finally:
                    if key == "dense":
                        DistanceModel.has_normal_equations = has  # type: ignore[method-assign]
                        DistanceModel.gram_factor = gram  # type: ignore[method-assign]
        a, b = results["new"].covariance, results["dense"].covariance
        rel = float(np.max(np.abs(a - b) / np.sqrt(np.outer(np.diag(b), np.diag(b)))))
        sec.check(f"distance-all {n:,} poses: covariance equals the dense result, max "
                  f"|ΔC_ij|/(σ_i σ_j) = {rel:.1e}", rel < 1e-9)  # fmt: skip
        new, dense = float(np.median(per["new"])), float(np.median(per["dense"]))
        val = sc.validation_rms("distance-all", results["new"]) * 1e3
        goal = n == 1000
        sec.add(
            f"distance-all, {n:,} poses ({n * (n - 1) // 2:,} distances), validation {val:.4f} mm",
            fmt_time(new),
            f"{fmt_time(dense)} dense all-rows fit",
            fmt_ratio(float(np.median(np.array(per["dense"]) / np.array(per["new"])))),
            f"≤ {DISTANCE_ALL_GOAL_S} s" if goal else "—",
            ("yes" if new <= DISTANCE_ALL_GOAL_S else "no") if goal else "—",
        )
        if goal:
            sec.goals.append((f"distance-all at 1,000 poses ≤ {DISTANCE_ALL_GOAL_S} s: "
                              f"{fmt_time(new)}", new <= DISTANCE_ALL_GOAL_S))  # fmt: skip
    sec.notes.append(
        "distance-all at 10⁴ poses is measured by `benchmarks/scaling.py --part pairs "
        "--max-poses 10000` (the whole `calibrate` and the pair sums alone, weighted and "
        "unweighted, the compiled kernel's load stated), not here: the dense all-rows fit "
        "beside it would need the 5·10⁷ × k Jacobian"
    )


def _ill_case(n: int, seed: int, fraction: float):
    rng = np.random.default_rng(seed)
    nominal = load_robot("abb-irb120")
    rig = dataclasses.replace(load_rig("paper-1d"), rig2base=(1.2, 0.2, 0.3, 0.0, 0.0, 0.0),
                              noise=None)  # fmt: skip
    names = robot_parameter_names(nominal)
    err = np.array([
        rng.normal(0, 0.5e-3) if nm.startswith("j") and nm.endswith((".a", ".d"))
        else rng.normal(0, np.deg2rad(0.05)) if nm.endswith((".alpha", ".theta")) else 0.0
        for nm in names
    ])  # fmt: skip
    truth = nominal.with_parameter_vector(nominal.parameter_vector() + err)
    q = random_poses(nominal, n, rng, fraction=fraction)
    q_val = random_poses(nominal, 200, rng, fraction=fraction)
    readings = np.round(np.asarray(simulate_wire_data(truth, rig, q).readings) / 1e-5) * 1e-5
    step = np.deg2rad(0.1)
    model = build_model("point-distance", nominal, np.round(q / step) * step,
                        readings=readings, rig=rig)  # fmt: skip
    return model, truth, q_val


def _ill_conditioned(sec: Section, quick: bool) -> None:
    import wirecal.identification._fit as fit_module

    least_squares = scipy.optimize.least_squares
    scale = {"jac": False}

    def patched(*args, **kw):
        if scale["jac"]:
            kw["x_scale"] = "jac"
        return least_squares(*args, **kw)

    cases = [(0.8, 0), (0.15, 0), (0.15, 1)] if not quick else [(0.15, 0)]
    solvers = (("trf", "trf", False), ("trf jac", "trf", True), ("lm", "lm", False))
    repeats = 1 if quick else 3
    worst = 0.0
    spreads = []
    for fraction, seed in cases:
        model, truth, q_val = _ill_case(700, seed, fraction)
        true_val = tcp_positions(truth, q_val)
        times: dict[str, list[float]] = {k: [] for k, _, _ in solvers}
        results = {}
        for _ in range(repeats):  # interleaved: the load hits the three alike
            for label, method, jac in solvers:
                scale["jac"] = jac
                fit_module.scipy.optimize.least_squares = patched  # type: ignore[attr-defined]
                try:
                    t = time.perf_counter()
                    results[label] = calibrate(model, method=method)
                    times[label].append(time.perf_counter() - t)
                finally:
                    fit_module.scipy.optimize.least_squares = least_squares  # type: ignore[attr-defined]
        cells = {}
        for label, res in results.items():
            err = tcp_positions(res.robot, q_val) - true_val
            val = float(np.sqrt(np.mean(np.sum(err**2, axis=1)))) * 1e3
            cells[label] = (float(np.median(times[label])), val, res.nfev)
        ident = results["trf"].identifiability
        dt = cells["trf"][0]
        worst = max(worst, dt)
        fastest = min(cells, key=lambda k: cells[k][0])
        vals = [v[1] for v in cells.values()]
        best_val = min(vals)
        spreads.append(max(vals) / best_val - 1.0)
        base_t = np.array(times["trf"])
        ratios = {k: float(np.median(base_t / np.array(v))) for k, v in times.items()}
        for label, (t_s, val, nfev) in cells.items():
            default = label == "trf"
            sec.add(
                f"point-distance 700 poses, IRB 120, 1 wire, workspace fraction {fraction}, "
                f"seed {seed} (rank {ident.rank}, condition {ident.condition:.1e}, "
                f"{len(ident.weak)} weak directions): {SOLVER_TEXT[label]}",
                fmt_time(t_s) + (f" (median of {repeats})" if repeats > 1 else ""),
                f"validation {val:.4f} mm ({val / best_val:.3f}× the best of the three), "
                f"nfev {nfev}" + ("; the fastest of the three" if label == fastest else ""),
                fmt_ratio(ratios[label]),
                f"≤ {ILL_GOAL_S} s" if default else "—",
                ("yes" if t_s <= ILL_GOAL_S else "no") if default else "—",
            )
    text = (
        f"700-pose single-wire point-distance fit (quantised) ≤ {ILL_GOAL_S} s with the "
        f"default solver: slowest {fmt_time(worst)}"
    )
    sec.goals.append((text, worst <= ILL_GOAL_S))
    sec.notes.append(
        "ill-conditioned fit rows: one row per solver on the same data, the three run "
        "interleaved; 'speed-up' is the default's time over that solver's (median of the "
        "per-repeat ratios; above 1: faster than the default). The validation errors of the "
        f"three solvers differ by at most {100 * max(spreads):.2g} % per case; the ~30 s "
        "creep the issue reports on real data (not in shared/data) does not reproduce on "
        "this simulated case, so the default (trf, unit scaling) is kept"
    )


def run(quick: bool) -> Section:
    sec = Section(
        "jobs",
        "8. Whole jobs (issue 17): each beside what it replaced, measured side by side",
        ["job", "wirecal", "beside it (same run)", "speed-up", "goal", "met"],
    )
    repeats = 3 if quick else 7
    _startup(sec, repeats)
    _batch_one(sec, 5 if quick else 9)
    _distance_all(sec, quick)
    _ill_conditioned(sec, quick)
    return sec
