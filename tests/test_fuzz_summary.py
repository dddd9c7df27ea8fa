"""The fuzz suite's closing line ("fuzz (short budget): N command runs checked …") counts the
command runs of every worker (issue 17), not only the controller's (none)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: two commands, each run forked and in-process: ``show se4300`` (exit 0) and ``show`` of a
#: robot file that is not YAML (exit 2)
TARGET = (
    "tests/fuzz/test_harness.py::test_forked_and_in_process_runs_agree_on_a_valid_and_a_bad_command"
)

pytestmark = pytest.mark.slow  # a pytest run on two workers with their start-up (~8 s CPU)


def _summary(*args: str) -> str:
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", *args, TARGET],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env=dict(os.environ, WIRECAL_FUZZ="short"),
        check=False,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    return "\n".join(ln for ln in proc.stdout.splitlines() if ln.startswith("fuzz ("))


def test_the_fuzz_summary_counts_the_runs_of_the_workers():
    expected = (
        "fuzz (short budget): 4 command runs checked against the contract (exit 0: 2, exit 2: 2)"
    )
    # on two workers (in one process the same hooks add up the same reports)
    assert _summary("-n", "2") == expected
