"""Every file-reading command on mutated variants of valid files: the contract of issue 13.

exit 0 and a sane result, or exit 2 and one ``error:`` line with nothing written; never a
traceback, never a partial output, never a changed input (see ``fuzz_harness``).
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import pytest
from fuzz_cases import CASES, FAST, PROFILE, UNIT_FLAGS, seed_path
from fuzz_harness import Violation, check, digest, record, run_inprocess
from fuzz_mutate import mutated_csv, mutated_json, mutated_yaml
from hypothesis import given, settings
from hypothesis import strategies as st

STRATEGY = {"csv": mutated_csv, "yaml": mutated_yaml, "json": mutated_json}
#: WIRECAL_FUZZ_SURVEY=1: log every violation (WIRECAL_FUZZ_LOG) and keep going, for a census
SURVEY = os.environ.get("WIRECAL_FUZZ_SURVEY") == "1"


def run_case(case, seeds, data: bytes, note: str, flags: list[str]) -> None:
    """Write the variant, run the command on it, check the contract."""
    work = Path(tempfile.mkdtemp(prefix=f"fuzz-{case.name}-"))
    try:
        in_dir, out_dir = work / "in", work / "out"
        in_dir.mkdir()
        out_dir.mkdir()
        bad = in_dir / seed_path(seeds, case.role).name
        bad.write_bytes(data)
        argv, outputs = case.argv(bad, out_dir, seeds)
        argv = [*argv, *flags]
        before = digest(in_dir)
        outcome = run_inprocess(argv)
        try:
            check(outcome, out_dir=out_dir, outputs=outputs, in_dir=in_dir, before=before)
        except Violation as v:
            record(v, case.name, f"{note}; flags {flags}", [bad], argv)
            if not SURVEY:
                raise
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _examples(case) -> int:
    return max(1, round(settings().max_examples * case.weight))


def _params(*, seed: bool):
    """The cases of the budget; outside the fast slice (``FAST``) marked ``slow``."""
    params = []
    for c in CASES:
        if c.long_only and PROFILE != "long":
            continue
        # the report's seed renders every figure (~5 s CPU); its mutations are refused early
        fast = c.name in FAST and not (seed and c.name == "report-result")
        params.append(pytest.param(c, id=c.name, marks=() if fast else pytest.mark.slow))
    return params


@pytest.mark.parametrize("case", _params(seed=True))
def test_seed_passes(case, seeds):
    """The unmodified seed honours the contract too (a baseline, not a mutation)."""
    data = seed_path(seeds, case.role).read_bytes()
    run_case(case, seeds, data, "seed as written", [])


@pytest.mark.parametrize("case", _params(seed=False))
def test_mutated_input(case, seeds):
    seed_text = seed_path(seeds, case.role).read_text(encoding="utf-8")
    strategy = STRATEGY[case.kind](seed_text)
    flag_choice = st.sampled_from(UNIT_FLAGS[case.unit_flags])

    @settings(max_examples=_examples(case))
    @given(variant=strategy, flags=flag_choice)
    def inner(variant, flags):
        data, note = variant
        run_case(case, seeds, data, note, flags)

    inner()
