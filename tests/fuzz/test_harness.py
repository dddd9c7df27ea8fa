"""The runners of the fuzz harness report what a user would see, whichever runs the command.

``run_forked`` stands in for the console script in the short budget: it must give the same
answer as the in-process run on a healthy command, and turn what would kill a real process
(a fatal signal, memory exhaustion, a hang) into a violation instead of taking the test
session down or passing silently.
"""

from __future__ import annotations

import os
import signal
import time

import fuzz_harness
import pytest
from fuzz_harness import Violation, check, digest, run_forked, run_inprocess


def test_forked_and_in_process_runs_agree_on_a_valid_and_a_bad_command(tmp_path):
    robot = tmp_path / "robot.yaml"
    robot.write_text("name: [unclosed\n")
    for argv in (["show", "se4300"], ["show", str(robot)]):
        forked, here = run_forked(argv), run_inprocess(argv)
        assert (forked.code, forked.out, forked.err) == (here.code, here.out, here.err)
    assert forked.code == 2 and forked.err.startswith("error:")


def _checked(outcome, tmp_path):
    out = tmp_path / "out"
    out.mkdir(exist_ok=True)
    check(outcome, out_dir=out, outputs=[], in_dir=out, before=digest(out))


def test_a_child_killed_by_a_signal_is_a_crash(monkeypatch, tmp_path):
    monkeypatch.setattr(fuzz_harness, "main", lambda argv: os.kill(os.getpid(), signal.SIGSEGV))
    outcome = run_forked(["show", "se4300"])
    assert outcome.code is None and "signal 11" in outcome.trace
    with pytest.raises(Violation, match=r"^crash: the process died: killed by signal 11"):
        _checked(outcome, tmp_path)


def test_memory_beyond_the_limit_is_refused_in_the_child_only(monkeypatch, tmp_path):
    # 4 GB more than the test process maps: refused by the child's address-space limit
    monkeypatch.setattr(fuzz_harness, "main", lambda argv: len(bytearray(4 << 30)))
    outcome = run_forked(["show", "se4300"], memory_mb=200)
    assert type(outcome.exception).__name__ == "MemoryError"
    with pytest.raises(Violation, match=r"^traceback MemoryError"):
        _checked(outcome, tmp_path)


def test_a_hang_is_reported_within_the_cpu_limit(monkeypatch, tmp_path):
    def spin(argv):
        while True:
            pass

    monkeypatch.setattr(fuzz_harness, "main", spin)
    start = time.monotonic()
    outcome = run_forked(["show", "se4300"], timeout_s=0.5)
    assert time.monotonic() - start < 0.5 * fuzz_harness.WALL_FACTOR + 1
    with pytest.raises(Violation, match=r"^hang: no answer within 0\.5 s of CPU time"):
        _checked(outcome, tmp_path)
