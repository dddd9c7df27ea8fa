"""Runs in a child process: what kills an interpreter, and the real console script.

In-process runs catch Python exceptions; a child process also catches what kills the
interpreter (stack overflow in a recursive parser, memory exhaustion, a fatal error). A
forked copy of the test process (``run_forked``) catches those at ~10 ms a run; the real
console script (``python -m wirecal.cli``, ``run_subprocess``, ~2 s CPU a run for the imports)
also shows what only the real entry point does (the exit code it hands to the shell, a fresh
interpreter's streams and warning filters). The short budget runs the cases marked ``REAL``
through the console script and the others forked; the long budget runs every case through the
console script.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

import pytest
from fuzz_cases import CASES, PROFILE, seed_path
from fuzz_harness import check, digest, run_forked, run_subprocess
from fuzz_mutate import mutated_csv, mutated_yaml
from hypothesis import given, settings

BY_NAME = {c.name: c for c in CASES}
#: through the real console script in the short budget too (the others run forked there):
#: the deepest nesting, refused with exit 2 by a fresh interpreter on its own C stack
REAL = {"flow-lists-100k"}


def _run(case, seeds, data: bytes, *, real: bool):
    work = Path(tempfile.mkdtemp(prefix=f"fuzz-sub-{case.name}-"))
    try:
        in_dir, out_dir = work / "in", work / "out"
        in_dir.mkdir()
        out_dir.mkdir()
        bad = in_dir / seed_path(seeds, case.role).name
        bad.write_bytes(data)
        argv, outputs = case.argv(bad, out_dir, seeds)
        before = digest(in_dir)
        runner = run_subprocess if real or PROFILE == "long" else run_forked
        outcome = runner(argv)
        check(outcome, out_dir=out_dir, outputs=outputs, in_dir=in_dir, before=before)
        return outcome
    finally:
        shutil.rmtree(work, ignore_errors=True)


@pytest.mark.slow  # a fresh interpreter: ~2.5 s CPU
def test_console_script_on_a_valid_file(seeds):
    """The entry point itself: exit 0 and a calibrated robot on the seed file."""
    outcome = _run(
        BY_NAME["calibrate-position-tracker"], seeds, seeds.tracker.read_bytes(), real=True
    )
    assert outcome.code == 0, outcome.err


@pytest.mark.parametrize(
    ("case", "payload"),
    [
        pytest.param(
            "show-robot",
            "deep: " + "[" * 100_000 + "]" * 100_000 + "\n",
            marks=pytest.mark.slow,  # the real console script (REAL): ~2.5 s CPU
        ),
        ("show-robot", "deep: " + "{a: " * 30_000 + "1" + "}" * 30_000 + "\n"),
        ("locate-rig", "deep: " + "- " * 20_000 + "1\n"),
    ],
    ids=["flow-lists-100k", "flow-maps-30k", "block-list-20k"],
)
def test_deep_nesting_does_not_kill_the_interpreter(case, payload, seeds, request):
    c = BY_NAME[case]
    text = seed_path(seeds, c.role).read_text() + payload
    _run(c, seeds, text.encode(), real=request.node.callspec.id in REAL)


@pytest.mark.parametrize(
    ("case", "data"),
    [
        ("calibrate-position-tracker", b"\x00" * 4096),
        ("fk-se4300", b"# length_unit: mm, angle_unit: deg\n" + b"q1," * 200_000 + b"q1\n1\n"),
        ("locate-3wire", b"\xff\xfe" + "w1,w2,w3\n1,2,3\n".encode("utf-16-le") * 3),
    ],
    ids=["nul-only", "200k-columns", "utf16-le-bom"],
)
def test_hostile_csv(case, data, seeds, request):
    _run(BY_NAME[case], seeds, data, real=request.node.callspec.id in REAL)


SUB_CASES = ["calibrate-wire-3wire", "show-robot", "locate-rig", "evaluate-tracker"]


@pytest.mark.parametrize("name", SUB_CASES)
def test_mutated_input_in_a_subprocess(name, seeds):
    case = BY_NAME[name]
    seed_text = seed_path(seeds, case.role).read_text()
    strategy = (mutated_csv if case.kind == "csv" else mutated_yaml)(seed_text)

    @settings(max_examples=1 if PROFILE == "short" else 15)
    @given(variant=strategy)
    def inner(variant):
        _run(case, seeds, variant[0], real=False)

    inner()
