"""The fast loop (``python -m pytest -m "not slow"``, README "Testing") leaves out what is slow
and keeps a slice of every directory; the full run keeps everything (issue 11, item 6)."""

from __future__ import annotations

import functools
import importlib.util
import os
import re
import subprocess
import sys
import tempfile
from collections import Counter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


#: A plugin for the collecting subprocess: one line per collected test, "slow" or "fast" by
#: the marker the fast loop deselects on (``-m "not slow"`` matches the marker names).
_PROBE = """
def pytest_collection_finish(session):
    for item in session.items:
        slow = any(m.name == "slow" for m in item.iter_markers())
        print(("SLOW " if slow else "FAST ") + item.nodeid)
"""


@functools.cache
def _collected_marked() -> tuple[tuple[str, bool], ...]:
    """Every test of the full run with whether it is marked slow: one collection of the
    suite serves both the full run and the fast loop (the fast loop is the full run's tests
    without the ``slow`` marker)."""
    with tempfile.TemporaryDirectory() as probe_dir:
        Path(probe_dir, "wirecal_slow_probe.py").write_text(_PROBE, encoding="utf-8")
        path = os.pathsep.join(p for p in (probe_dir, os.environ.get("PYTHONPATH", "")) if p)
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "pytest",
                "--collect-only",
                "-q",
                "-o",
                "addopts=",
                "-p",
                "no:cacheprovider",
                "-p",
                "wirecal_slow_probe",
            ],
            cwd=ROOT,
            capture_output=True,
            text=True,
            env=dict(os.environ, WIRECAL_FUZZ="short", PYTHONPATH=path),
            check=False,
        )
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    marked = [ln.split(" ", 1) for ln in proc.stdout.splitlines() if ln[:5] in ("SLOW ", "FAST ")]
    listed = [
        ln for ln in proc.stdout.splitlines() if "::" in ln and ln[:5] not in ("SLOW ", "FAST ")
    ]
    assert [i for _, i in marked] == listed  # the probe saw what pytest collected
    return tuple((i, tag == "SLOW") for tag, i in marked)


def _collected(*args: str) -> list[str]:
    """The test ids of the full run (no argument) or of the fast loop (``-m "not slow"``)."""
    assert args in ((), ("-m", "not slow"))
    return [i for i, slow in _collected_marked() if not (args and slow)]


@pytest.mark.slow  # collects the whole suite once (~20 s CPU)
def test_the_fast_loop_is_a_slice_of_the_full_run():
    full, fast = _collected(), _collected("-m", "not slow")
    assert set(fast) < set(full)

    def top(ids):
        return Counter(re.match(r"tests/(\w+)", i).group(1) for i in ids)

    # nothing of tests/integration (Monte-Carlo, end-to-end scenarios) in the fast loop;
    # every other directory keeps tests there, the fuzz suite a slice of each of its files
    assert "integration" in top(full) and "integration" not in top(fast)
    assert {"unit", "fuzz"} <= set(top(fast))
    fuzz_files = {i.split("::")[0] for i in full if i.startswith("tests/fuzz/")}
    assert fuzz_files == {i.split("::")[0] for i in fast if i.startswith("tests/fuzz/")}
    # the Monte-Carlo studies are integration tests
    assert not [i for i in fast if "statistics" in i.split("::")[0]]


@pytest.mark.slow
def test_every_entry_of_the_slow_list_names_a_test():
    spec = importlib.util.spec_from_file_location("_tests_conftest", ROOT / "tests" / "conftest.py")
    conf = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(conf)
    full = _collected()
    listed_slow, slow_entries = conf.listed_slow, conf.slow_entries
    stale = [e for e in slow_entries() if not any(listed_slow(i, [e]) for i in full)]
    assert not stale, f"tests/slow_tests.txt names no test any more: {stale}"


@pytest.mark.slow  # a pytest run of one small file (~3 s CPU with the start-up)
def test_the_fast_loop_states_its_budget_and_the_cpu_log_lists_every_test(tmp_path):
    spec = importlib.util.spec_from_file_location("_tests_conftest", ROOT / "tests" / "conftest.py")
    conf = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(conf)
    assert conf.FAST_BUDGET_S == 60.0  # issue 17: the fast loop within 60 s of CPU
    log = tmp_path / "cpu.tsv"
    target = "tests/unit/geometry/test_se3.py"
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-m", "not slow", target],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=dict(os.environ, WIRECAL_CPU_LOG=str(log)),
        check=False,
    )
    assert proc.returncode == 0, proc.stdout[-2000:]
    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("fast loop:"))
    n, cpu = re.match(
        r"fast loop: (\d+) tests, ([\d.]+) s of CPU in the tests \((within|OVER) "
        r"its 60 s budget\)",
        line,
    ).group(1, 2)
    rows = log.read_text(encoding="utf-8").splitlines()
    per_test = [r.split("\t") for r in rows[: rows.index(next(r for r in rows if r[0] == "#"))]]
    assert len(per_test) == int(n) and all(i.startswith(target + "::") for _, i in per_test)
    times = [float(t) for t, _ in per_test]
    assert times == sorted(times, reverse=True)
    assert abs(sum(times) - float(cpu)) < 0.05 + 1e-3 * len(times)
    total, name = rows[-1].split("\t")  # the per-file section: one file, its total
    assert name == target and abs(float(total) - sum(times)) < 1e-3 * (len(times) + 1)
    assert (tmp_path / "cpu.tsv.partial").exists()
