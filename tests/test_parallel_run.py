"""The suite runs on one worker per core (issue 17, the full run ≤ 150 s): pytest-xdist from
``addopts``, ``tests/conftest.py`` grouping a file's tests on one worker, and the fast loop's
budget line and ``WIRECAL_CPU_LOG`` the same with workers as without (README "Testing")."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TARGET = "tests/unit/geometry"  # a directory: ``-n auto`` starts the workers

pytestmark = pytest.mark.slow  # each case is a pytest run with its start-up (3-10 s CPU)


def _run(tmp_path, *args: str) -> tuple[str, list[str], set[str]]:
    """``(output, ids in the CPU log, ids in its .partial)`` of a fast loop over TARGET."""
    log = tmp_path / "cpu.tsv"
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-m", "not slow", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=dict(os.environ, WIRECAL_CPU_LOG=str(log)),
        check=False,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    rows = log.read_text(encoding="utf-8").splitlines()
    ids = [r.split("\t")[1] for r in rows[: next(i for i, r in enumerate(rows) if r[0] == "#")]]
    partial = {r.split("\t")[1] for r in (tmp_path / "cpu.tsv.partial").read_text().splitlines()}
    return proc.stdout, ids, partial


def _budget_count(out: str) -> int:
    line = next(ln for ln in out.splitlines() if ln.startswith("fast loop:"))
    return int(re.match(r"fast loop: (\d+) tests", line).group(1))


def test_workers_report_every_test_to_the_budget_line_and_the_cpu_log(tmp_path):
    out, ids, partial = _run(tmp_path, "-n", "2", TARGET)
    assert "bringing up nodes" in out  # two workers ran the tests
    n = _budget_count(out)
    passed = int(re.search(r"(\d+) passed", out).group(1))
    # every test once: counted in the line, listed in the log and its .partial
    assert n == passed == len(ids) == len(set(ids)) == len(partial)
    assert set(ids) == partial and all(i.startswith(TARGET + "/") for i in ids)
    # ... and the same tests as a run in one process
    (tmp_path / "one").mkdir()
    out1, ids1, _ = _run(tmp_path / "one", "-n", "0", TARGET)
    assert "bringing up nodes" not in out1 and set(ids1) == set(ids)


def test_without_xdist_the_run_is_in_one_process(tmp_path):
    out, ids, _ = _run(tmp_path, "-p", "no:xdist", TARGET)
    assert "bringing up nodes" not in out and _budget_count(out) == len(ids) > 0


def test_naming_a_file_runs_it_without_workers(tmp_path):
    out, ids, _ = _run(tmp_path, TARGET + "/test_se3.py")
    assert "bringing up nodes" not in out and _budget_count(out) == len(ids) > 0
