"""What every test directory shares: the ``slow`` marker by directory, and the fast loop's guard.

Two ways to run the suite (README, "Testing"):

* ``python -m pytest`` runs everything (the CI and the README's test command);
* ``python -m pytest -m "not slow"`` is the fast loop while editing.

``slow`` (declared in pyproject.toml) is set here on everything under ``tests/integration/``
(Monte-Carlo studies, the paper's scenarios end to end, real-data files) and on the tests
listed in ``tests/slow_tests.txt`` (measured over 0.10 s of CPU, the cut that fits the fast
loop in its budget; kept in one list rather than spread as decorators over files that other
work edits); the fuzz files mark the cases beyond
their fast slice themselves. At the end of a fast loop, tests that took more than
``FAST_LIMIT_S`` of CPU without the marker are listed, so that the loop stays fast as tests
are added; the loop's budget is ``FAST_BUDGET_S`` of CPU in the tests (issue 17: 60 s), and
the summary says when a loop went over it. ``WIRECAL_CPU_LOG=FILE`` (any run, fast or full)
writes every test's CPU seconds to FILE (``seconds<TAB>node id``, largest first) and the
total per file at its end (and each test's line to FILE.partial as it ends, so that an
interrupted run still tells): where a full run's time goes.

The runs are parallel (pytest-xdist, in the ``test`` extra): ``addopts`` in pyproject.toml
asks for ``--numprocesses=auto --dist=loadgroup --no-loadscope-reorder``, one worker per
core. ``auto`` means one process when the command names test files or test ids (a worker's
start-up costs more than one file's tests; a directory or the whole suite gets the workers),
and ``-n N`` / ``-n 0`` choose for themselves. The tests of one file run on one worker (the
module fixtures and ``functools.cache`` results a file's tests share are built once), except
the files in ``SPLIT_FILES``, whose tests are long and independent and go to any worker, and
``tests/fuzz/``, one group (its session fixture of seed files is built once). The files that
hold a slow test are handed out first, so that the long tests start early and the short ones
fill the workers at the end. The per-test CPU seconds travel with each test's report, so the
budget line and ``WIRECAL_CPU_LOG`` are the same with workers (the sum over the workers) as
without. Without pytest-xdist (``-p no:xdist``, or not installed) those options are accepted
and ignored: the run is in one process.

BLAS runs one thread per process in the tests (``OPENBLAS_NUM_THREADS`` etc. default to 1,
set here before numpy loads; the CLI tests' subprocesses inherit it): the matrices of the
tests are small, and on a shared 2-core machine OpenBLAS's spinning worker threads spent up
to 13× the CPU of a single-threaded product of the same matrix (DETMAX's 4500 × 20 product:
8.4 ms of CPU with the threads, 0.6 ms without, measured under load). Set one of them to
run the suite with threaded BLAS.
"""

from __future__ import annotations

import os
import resource
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import pytest  # noqa: E402

TESTS = Path(__file__).resolve().parent
SLOW_DIRS = ("integration",)
SLOW_LIST = TESTS / "slow_tests.txt"
#: CPU seconds above which a test belongs under ``slow`` (see the summary of a fast loop)
FAST_LIMIT_S = float(os.environ.get("WIRECAL_FAST_LIMIT", "1.0"))  # lower it to list more
#: CPU seconds the whole fast loop may spend in its tests (issue 17)
FAST_BUDGET_S = 60.0
#: where to write every test's CPU seconds (unset: nowhere)
CPU_LOG = os.environ.get("WIRECAL_CPU_LOG", "")

_CPU: dict[str, float] = {}
_START = pytest.StashKey[float]()
_STATE: dict[str, object] = {}
_FUZZ: dict[str, object] = {}  # the fuzz runs summed over the workers
#: files whose tests share nothing (no module fixture, no cached study) and each take long:
#: scheduled test by test over the workers (a file with a shared study stays on one worker,
#: or each worker would run the study again)
SPLIT_FILES = frozenset(
    {
        "tests/integration/test_selection_seeds.py",
        "tests/integration/test_term_covariance_mc.py",
    }
)


def _cpu_s() -> float:
    own = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def slow_entries() -> list[str]:
    """The entries of ``tests/slow_tests.txt``: files, tests or test ids (``#`` comments)."""
    lines = SLOW_LIST.read_text(encoding="utf-8").splitlines()
    return [e for e in (ln.split("#", 1)[0].strip() for ln in lines) if e]


def listed_slow(nodeid: str, entries) -> bool:
    """``nodeid`` is an entry, a parameter set of one, or a test of a listed file."""
    return any(nodeid == e or nodeid.startswith((e + "[", e + "::")) for e in entries)


def _prefixes(nodeid: str) -> set[str]:
    """``nodeid`` and its every prefix that ends before a ``[`` or a ``::``: the entries
    :func:`listed_slow` accepts for it, to look up in a set (4,700 ids × 470 entries)."""
    cuts = {len(nodeid)}
    for sep in ("[", "::"):
        k = nodeid.find(sep)
        while k >= 0:
            cuts.add(k)
            k = nodeid.find(sep, k + 1)
    return {nodeid[:k] for k in cuts}


def pytest_addoption(parser, pluginmanager):
    if pluginmanager.hasplugin("xdist"):
        return
    # addopts asks for workers; without pytest-xdist the run is in one process
    group = parser.getgroup("wirecal", "without pytest-xdist")
    ignored = "ignored: pytest-xdist is not loaded, the run is in one process"
    group.addoption("--numprocesses", dest="numprocesses", default=None, help=ignored)
    group.addoption("--dist", dest="dist", default="no", help=ignored)
    group.addoption("--no-loadscope-reorder", action="store_true", help=ignored)


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_auto_num_workers(config):
    """``-n auto``: one process when the command names test files or test ids (a worker's
    start-up costs more than a file's tests), else xdist's own count (one per core)."""
    if os.environ.get("PYTEST_XDIST_AUTO_NUM_WORKERS"):
        return None
    named = [a for a in config.args if not a.startswith("-")]
    if named and not any(Path(a.split("::", 1)[0]).is_dir() for a in named):
        return 0
    return None


def pytest_configure(config):
    _STATE["config"] = config


def _worker(config) -> bool:
    return hasattr(config, "workerinput")


def pytest_collection_modifyitems(config, items):
    entries = set(slow_entries())
    groups = config.pluginmanager.hasplugin("xdist")
    group_of: dict[str, str] = {}
    for item in items:
        try:
            rel = Path(item.path).resolve().relative_to(TESTS)
        except ValueError:  # a test outside tests/ (e.g. a path given on the command line)
            continue
        if rel.parts[0] in SLOW_DIRS or entries & _prefixes(item.nodeid):
            item.add_marker(pytest.mark.slow)
        # --dist loadgroup: a file's tests on one worker (module fixtures built once)
        name = "tests/" + rel.as_posix()
        if not groups:
            continue
        if rel.parts[0] == "fuzz":
            group_of[item.nodeid] = "tests/fuzz"
        elif name not in SPLIT_FILES:
            group_of[item.nodeid] = name
        if item.nodeid in group_of:
            item.add_marker(pytest.mark.xdist_group(group_of[item.nodeid]))
    if groups:  # the work units that hold a slow test first (in collection order), so
        # that the long ones start early and the short ones fill the workers at the end
        slow_units = {group_of.get(i.nodeid, i.nodeid) for i in items if "slow" in i.keywords}
        items.sort(key=lambda i: group_of.get(i.nodeid, i.nodeid) not in slow_units)


def _fast_loop(config) -> bool:
    return "not slow" in (config.getoption("markexpr", "") or "")


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    item.stash[_START] = _cpu_s()
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    if call.when == "teardown" and _START in item.stash:
        # the test's CPU so far (setup, call, teardown), carried by the report to the
        # controller when the test ran on a worker
        outcome.get_result().user_properties.append(("cpu_s", _cpu_s() - item.stash[_START]))


def pytest_runtest_logreport(report):
    config = _STATE.get("config")
    if report.when != "teardown" or config is None or _worker(config):
        return
    for k, v in report.user_properties:  # the fuzz suite's command runs (tests/fuzz/conftest.py)
        if k == "fuzz_runs":
            _FUZZ["profile"] = v["profile"]
            for key, n in v.items():
                if key != "profile":
                    _FUZZ[key] = _FUZZ.get(key, 0) + n
    cpu = next((v for k, v in report.user_properties if k == "cpu_s"), None)
    if cpu is None:
        return
    _CPU[report.nodeid] = float(cpu)
    if CPU_LOG:  # as the run goes, so that an interrupted run still tells
        with open(CPU_LOG + ".partial", "a", encoding="utf-8") as f:
            f.write(f"{float(cpu):.3f}\t{report.nodeid}\n")


def _write_cpu_log(path: str) -> None:
    per_file: dict[str, float] = {}
    for name, t in _CPU.items():
        per_file[name.split("::", 1)[0]] = per_file.get(name.split("::", 1)[0], 0.0) + t
    lines = [f"{t:.3f}\t{n}" for n, t in sorted(_CPU.items(), key=lambda kv: -kv[1])]
    lines.append(f"# per file (total {sum(_CPU.values()):.1f} s CPU in {len(_CPU)} tests)")
    lines += [f"{t:.3f}\t{f}" for f, t in sorted(per_file.items(), key=lambda kv: -kv[1])]
    Path(path).write_text("\n".join(lines) + "\n", encoding="utf-8")


def pytest_terminal_summary(terminalreporter, config):
    if _FUZZ.get("runs"):
        codes = ", ".join(
            f"{k}: {v}" for k, v in sorted(_FUZZ.items()) if k not in ("runs", "profile")
        )
        terminalreporter.write_line(
            f"fuzz ({_FUZZ['profile']} budget): {_FUZZ['runs']} command runs checked against "
            f"the contract ({codes})"
        )
    if not _CPU:
        return
    if CPU_LOG:
        _write_cpu_log(CPU_LOG)
        terminalreporter.write_line(f"CPU seconds per test written to {CPU_LOG}")
    if not _fast_loop(config):
        return
    total = sum(_CPU.values())
    over = sorted(((t, n) for n, t in _CPU.items() if t > FAST_LIMIT_S), reverse=True)
    budget = "within" if total <= FAST_BUDGET_S else "OVER"
    terminalreporter.write_line(
        f"fast loop: {len(_CPU)} tests, {total:.1f} s of CPU in the tests "
        f"({budget} its {FAST_BUDGET_S:g} s budget)"
    )
    for t, name in over:
        terminalreporter.write_line(
            f"  {t:5.1f} s CPU, not marked slow (over {FAST_LIMIT_S:g} s): {name}"
        )
