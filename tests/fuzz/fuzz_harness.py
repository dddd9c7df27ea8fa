"""Run one wirecal command on one (possibly malformed) input and check the contract of issue 13.

The contract, for every command that reads a file:

* exit 0 with a sane result: every requested output exists, declares its units and holds
  finite numbers only; a calibration moved no parameter by more than 50 mm / 5 deg unless
  the result flags it (``plausibility.ok`` false or ``exceeds_tolerance``);
* or exit 2 with exactly one line on stderr, starting ``error:``, and nothing written
  (no output file, no temporary file);
* never an exception escaping ``wirecal.cli.main`` (the user would see a traceback), never
  another exit code, never a changed input file.

Three runners, from cheapest to most real:

* :func:`run_inprocess`: :func:`wirecal.cli.main` in the test process (milliseconds of
  overhead; most cases);
* :func:`run_forked`: the same call in a forked copy of the test process, bounded in memory
  and time, so that an input that exhausts memory or overflows the C stack kills the copy,
  not the test run (about 10 ms of overhead instead of the ~2 s CPU a fresh interpreter
  spends importing numpy/scipy);
* :func:`run_subprocess`: the real console script (``python -m wirecal.cli``) in a fresh
  interpreter, for the few cases that prove what only the real entry point does (the exit
  code the shell sees, a fresh interpreter's warning filters and streams).
"""

from __future__ import annotations

import contextlib
import faulthandler
import hashlib
import io
import json
import math
import os
import pickle
import re
import resource
import shutil
import signal
import subprocess
import sys
import time
import traceback
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from wirecal.cli import main

#: CPU seconds one in-process command may take before it counts as a hang (CPU time, not
#: wall time, so that a loaded machine does not make a slow run look hung).
TIME_LIMIT_S = float(os.environ.get("WIRECAL_FUZZ_TIME_LIMIT", "60"))
#: Wall-clock backstop for a child process (forked or console script), whose own limit is
#: CPU time too: on a machine shared by many jobs a healthy run can take 5x its CPU time.
WALL_FACTOR = 10
#: Largest change of an identified parameter that passes without a plausibility flag.
MAX_CHANGE = {"mm": 50.0, "deg": 5.0, "1": 0.05}

_RUNS = {"n": 0}
_CODES: dict[str, int] = {}


def runs() -> int:
    """Number of command runs checked in this process (reported at the end of the session)."""
    return _RUNS["n"]


def outcomes() -> dict[str, int]:
    """How the runs ended: ``{"exit 0": n, "exit 2": n, "exception": n, ...}``."""
    return dict(sorted(_CODES.items()))


def _count(outcome: Outcome) -> Outcome:
    key = "exception" if outcome.exception is not None else f"exit {outcome.code}"
    _CODES[key] = _CODES.get(key, 0) + 1
    log = os.environ.get("WIRECAL_FUZZ_LOG")
    if log and _RUNS["n"] % 25 == 0:  # progress of a long run, readable while it runs
        Path(log + ".count").write_text(json.dumps({"runs": _RUNS["n"], **outcomes()}))
    return outcome


class Violation(AssertionError):
    """A broken contract; ``kind`` names which one."""

    def __init__(self, kind: str, detail: str):
        super().__init__(f"{kind}: {detail}")
        self.kind = kind


class _Timeout(BaseException):
    pass


class _Crash(BaseException):
    """The forked copy died without answering (a signal, or a hard exit)."""


@dataclass
class Outcome:
    argv: list[str]
    code: int | None
    out: str
    err: str
    exception: BaseException | None = None
    trace: str = ""
    outputs: dict[str, Path] = field(default_factory=dict)


def digest(folder: Path) -> dict[str, str]:
    """``{relative path: sha256}`` of every file under ``folder``."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def _alarm(signum, frame):  # pragma: no cover - only on a hang
    raise _Timeout()


def run_inprocess(
    argv: Sequence[str], *, count: bool = True, cpu_s: float = TIME_LIMIT_S
) -> Outcome:
    """``wirecal.cli.main(argv)`` with stdout/stderr captured; exceptions are caught and kept."""
    if count:
        _RUNS["n"] += 1
    out, err = io.StringIO(), io.StringIO()
    code: int | None = None
    exc: BaseException | None = None
    trace = ""
    old = signal.signal(signal.SIGVTALRM, _alarm)
    signal.setitimer(signal.ITIMER_VIRTUAL, cpu_s)
    try:
        with (
            warnings.catch_warnings(record=True) as caught,
            contextlib.redirect_stdout(out),
            contextlib.redirect_stderr(err),
        ):
            warnings.simplefilter("always")
            try:
                code = main(list(argv))
            except SystemExit as e:  # typer/click may still exit on their own
                code = e.code if isinstance(e.code, int) else (0 if e.code is None else 1)
            except _Timeout as e:
                exc, trace = e, f"no answer within {cpu_s:g} s of CPU time"
            except Exception as e:  # the user would see a traceback
                exc, trace = e, traceback.format_exc()
            except RecursionError as e:  # pragma: no cover - subclass of Exception anyway
                exc, trace = e, traceback.format_exc()
    finally:
        signal.setitimer(signal.ITIMER_VIRTUAL, 0)
        signal.signal(signal.SIGVTALRM, old)
    # a warning reaches the user's terminal as a line on stderr
    err_text = err.getvalue() + "".join(
        warnings.formatwarning(w.message, w.category, w.filename, w.lineno) for w in caught
    )
    outcome = Outcome(list(argv), code, out.getvalue(), err_text, exc, trace)
    return _count(outcome) if count else outcome


def _vm_size_bytes() -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmSize:"):
            return int(line.split()[1]) * 1024
    return 0  # pragma: no cover - not Linux


def _child(
    argv: list[str], memory_mb: int, cpu_s: float, write_fd: int
) -> None:  # pragma: no cover
    """In the forked copy: bound memory, run the command in-process, send the outcome back."""
    try:
        # a crash is reported by the parent (the signal); pytest's dump of every thread's
        # stack would only bury that line
        faulthandler.disable()
        # the copy already maps what the test process mapped: the limit is on top of that
        lim = _vm_size_bytes() + memory_mb * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (lim, lim))
        outcome = run_inprocess(argv, count=False, cpu_s=cpu_s)
        try:
            exc = pickle.dumps(outcome.exception)
        except Exception:
            exc = pickle.dumps(RuntimeError(repr(outcome.exception)))
        payload = pickle.dumps((outcome.code, outcome.out, outcome.err, exc, outcome.trace))
        with os.fdopen(write_fd, "wb") as fh:
            fh.write(payload)
    finally:
        os._exit(0)


def run_forked(argv: Sequence[str], *, memory_mb: int = 1000, timeout_s: float = 30) -> Outcome:
    """:func:`run_inprocess` in a forked copy of this process, bounded in memory and time.

    ``timeout_s`` is CPU time (as in :func:`run_inprocess`), with a wall-clock backstop of
    ``WALL_FACTOR`` times that. A copy killed by a signal (stack overflow, the memory limit
    hit inside C code) or silent is reported as a crash (``code`` None, the reason in
    ``trace``), as a user would see it.
    """
    _RUNS["n"] += 1
    argv = list(argv)
    read_fd, write_fd = os.pipe()
    with warnings.catch_warnings():
        # numpy's BLAS threads make the process multi-threaded; the child only runs the
        # command and leaves with os._exit, and OpenBLAS quiesces its pool at fork
        warnings.simplefilter("ignore", DeprecationWarning)
        pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        os.close(read_fd)
        _child(argv, memory_mb, timeout_s, write_fd)
    os.close(write_fd)
    chunks: list[bytes] = []
    deadline = time.monotonic() + WALL_FACTOR * timeout_s
    os.set_blocking(read_fd, False)
    status = None
    try:
        while True:
            try:
                chunk = os.read(read_fd, 1 << 16)
                if chunk:
                    chunks.append(chunk)
                    continue
                if chunk == b"":
                    break  # the child closed its end
            except BlockingIOError:
                pass
            done, st = os.waitpid(pid, os.WNOHANG)
            if done:
                status = st
                # drain whatever it wrote before exiting
                with contextlib.suppress(BlockingIOError):
                    while chunk := os.read(read_fd, 1 << 16):
                        chunks.append(chunk)
                break
            if time.monotonic() > deadline:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                return _count(
                    Outcome(
                        argv,
                        None,
                        "",
                        "",
                        _Timeout(),
                        f"no answer within {WALL_FACTOR * timeout_s:g} s",
                    )
                )
            time.sleep(0.005)
    finally:
        os.close(read_fd)
    if status is None:
        _, status = os.waitpid(pid, 0)
    if not chunks:
        why = (
            f"killed by signal {os.WTERMSIG(status)}"
            if os.WIFSIGNALED(status)
            else f"exited {os.waitstatus_to_exitcode(status)} without an answer"
        )
        return _count(Outcome(argv, None, "", "", _Crash(why), f"the process died: {why}"))
    code, out, err, exc, trace = pickle.loads(b"".join(chunks))
    return _count(Outcome(argv, code, out, err, pickle.loads(exc), trace))


def run_subprocess(argv: Sequence[str], *, memory_mb: int = 1000, timeout_s: float = 30) -> Outcome:
    """The console script in a child process, bounded in memory and time.

    ``timeout_s`` is CPU time (the child's RLIMIT_CPU), with a wall-clock backstop of
    ``WALL_FACTOR`` times that, so that a loaded machine does not make a slow run look hung.
    """
    _RUNS["n"] += 1

    def limits() -> None:  # pragma: no cover - runs in the child
        lim = memory_mb * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (lim, lim))
        cpu = math.ceil(timeout_s)
        resource.setrlimit(resource.RLIMIT_CPU, (cpu, cpu + 5))
        os.nice(5)

    env = dict(os.environ, PYTHONFAULTHANDLER="1", COLUMNS="100", OPENBLAS_NUM_THREADS="1")
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "wirecal.cli", *argv],
            capture_output=True,
            text=True,
            errors="replace",
            timeout=WALL_FACTOR * timeout_s,
            preexec_fn=limits,
            env=env,
        )
    except subprocess.TimeoutExpired as e:
        return Outcome(list(argv), None, "", "", _Timeout(), f"no answer within {e.timeout} s")
    if proc.returncode == -signal.SIGXCPU:
        why = f"no answer within {timeout_s:g} s of CPU time"
        return _count(Outcome(list(argv), None, proc.stdout, proc.stderr, _Timeout(), why))
    return _count(Outcome(list(argv), proc.returncode, proc.stdout, proc.stderr))


# ---------------------------------------------------------------------------------------------
# sanity of what a successful run wrote


_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$|^[+-]?(nan|inf|infinity)$", re.I)
_UNITS = re.compile(r"^\ufeff?#.*\b(length_unit|angle_unit)\s*:", re.I)
_TEXT_COLUMNS = {"point", "split", "status", "pose", "name"}
_BAD_TOKEN = re.compile(r"(?<![\w.])[+-]?nan(?![\w])", re.I)


def _finite_tree(obj, where: str) -> None:
    # NaN is never a result; inf only as an open axis limit
    if isinstance(obj, float) and (math.isnan(obj) or (math.isinf(obj) and "limits" not in where)):
        raise Violation("non-finite output", f"{where}: {obj}")
    if isinstance(obj, dict):
        for k, v in obj.items():
            _finite_tree(v, f"{where}.{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            _finite_tree(v, f"{where}[{i}]")


def check_csv_output(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    # values first: a NaN is the graver defect and must not hide behind a missing declaration
    header: list[str] | None = None
    for n, line in enumerate(lines, 1):
        if line.startswith("#"):
            continue
        cells = [c.strip() for c in re.split(r"[,;]", line)]
        if header is None:
            header = cells
            continue
        for name, c in zip(header, cells, strict=False):
            if name in _TEXT_COLUMNS:  # ids copied from the input, e.g. point '1e400'
                continue
            if _NUMBER.match(c) and not math.isfinite(float(c)):
                raise Violation("non-finite output", f"{path.name}: line {n}, {name}: {c!r}")
    if not lines or not _UNITS.match(lines[0]):
        raise Violation("output without units", f"{path.name}: first line {lines[:1]!r}")


def check_yaml_output(path: Path) -> dict:
    data = yaml.safe_load(path.read_text(encoding="utf-8"))
    if not isinstance(data, dict) or "length_unit" not in data or "angle_unit" not in data:
        raise Violation("output without units", f"{path.name}: no length_unit/angle_unit")
    _finite_tree(data, path.name)
    return data


def check_json_output(path: Path) -> dict:
    def refuse(token):
        raise Violation("non-finite output", f"{path.name}: {token} in JSON")

    data = json.loads(path.read_text(encoding="utf-8"), parse_constant=refuse)
    if not isinstance(data, dict) or "length_unit" not in data:
        raise Violation("output without units", f"{path.name}: no length_unit")
    return data


def check_html_output(path: Path) -> None:
    text = path.read_text(encoding="utf-8")
    if "</html>" not in text.lower():
        raise Violation("partial output", f"{path.name}: HTML not closed")


def check_calibration(result: dict) -> None:
    """No identified robot or sensor parameter moved more than MAX_CHANGE unless flagged.

    The instrument frame (``rig.*``) is exempt: a tracker or rig may stand anywhere.
    """
    plaus = result.get("plausibility")
    if isinstance(plaus, dict) and plaus.get("ok") is False:
        return
    for p in result.get("parameters", []):
        if p.get("status") != "identified" or p.get("exceeds_tolerance"):
            continue
        if str(p.get("name", "")).startswith("rig."):
            continue  # the instrument's frame: wherever the tracker or rig stands, not an error
        limit = MAX_CHANGE.get(p.get("unit"))
        change = p.get("error")
        if limit is not None and isinstance(change, (int, float)) and abs(change) > limit:
            raise Violation(
                "implausible calibration unflagged",
                f"{p['name']} moved {change:.4g} {p['unit']} (> {limit:g}), exit 0, no flag",
            )


def check_output(path: Path) -> None:
    suffix = path.suffix.lower()
    if suffix == ".csv":
        check_csv_output(path)
    elif suffix in (".yaml", ".yml"):
        check_yaml_output(path)
    elif suffix == ".json":
        data = check_json_output(path)
        if "parameters" in data and "calibrated_robot" in data:
            check_calibration(data)
    elif suffix == ".html":
        check_html_output(path)


# ---------------------------------------------------------------------------------------------
# the contract


def check(
    outcome: Outcome,
    *,
    out_dir: Path,
    outputs: Sequence[Path],
    in_dir: Path,
    before: dict[str, str],
    allow_codes: Sequence[int] = (),
) -> None:
    """Raise :class:`Violation` (one ``raise`` line per kind) if the run broke the contract."""
    if outcome.exception is not None:
        if isinstance(outcome.exception, _Timeout):
            raise Violation("hang", outcome.trace)
        if isinstance(outcome.exception, _Crash):
            raise Violation("crash", outcome.trace)
        last = outcome.trace.strip().splitlines()[-1] if outcome.trace else ""
        raise Violation(f"traceback {type(outcome.exception).__name__}", f"{last}\n{outcome.trace}")
    if outcome.code is None:
        raise Violation("hang", outcome.trace)
    if "Traceback (most recent call last)" in outcome.err or "Fatal Python error" in outcome.err:
        last = [ln for ln in outcome.err.splitlines() if ln.strip()][-1]
        raise Violation(f"traceback {last.split(':')[0]}", f"{last}\n{outcome.err[-2000:]}")
    if digest(in_dir) != before:
        raise Violation("input changed", f"files under {in_dir} changed or appeared")
    left = sorted(p.name for p in out_dir.iterdir())
    if outcome.code == 2:
        err = outcome.err.strip("\n")
        if not err.startswith("error:") or "\n" in err:
            raise Violation("error not one line", repr(outcome.err[:600]))
        if left:
            raise Violation("partial output", f"exit 2 but left {left}")
        return
    if outcome.code in allow_codes:
        return
    if outcome.code != 0:
        raise Violation(f"exit {outcome.code}", repr(outcome.err[:600]))
    expected = {p.name for p in outputs}
    extra = [n for n in left if n not in expected]
    if extra:
        raise Violation("stray file", f"exit 0 left {extra}")
    missing = [p.name for p in outputs if not p.exists()]
    if missing:
        raise Violation("missing output", f"exit 0 but {missing} not written")
    for p in outputs:
        check_output(p)
    if _BAD_TOKEN.search(outcome.out):
        line = next(ln for ln in outcome.out.splitlines() if _BAD_TOKEN.search(ln))
        raise Violation("non-finite output", f"stdout: {line.strip()!r}")


def record(violation: Violation, case: str, description: str, files: Sequence[Path], argv) -> None:
    """Append a finding to $WIRECAL_FUZZ_LOG (JSON lines) and keep its input files beside it."""
    log = os.environ.get("WIRECAL_FUZZ_LOG")
    if not log:
        return
    folder = Path(log).with_suffix("")
    folder.mkdir(parents=True, exist_ok=True)
    key = hashlib.sha256(f"{case}|{description}".encode()).hexdigest()[:10]
    kept = []
    for f in files:
        if f.exists():
            dest = folder / f"{case}-{key}-{f.name}"
            shutil.copyfile(f, dest)
            kept.append(str(dest))
    entry = {
        "case": case,
        "kind": violation.kind,
        "mutation": description,
        "detail": str(violation)[:1500],
        "argv": [str(a) for a in argv],
        "kept": kept,
    }
    with open(log, "a", encoding="utf-8") as fh:
        fh.write(json.dumps(entry) + "\n")
