"""Every file of the malformed corpus (tests/data/bad/) through the commands it applies to.

The table in tests/data/bad/README.md is the manifest: file, defect, commands, right outcome.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
from fuzz_cases import CASES, PROFILE
from fuzz_harness import check, digest, run_forked, run_inprocess, run_subprocess

BAD = Path(__file__).resolve().parent.parent / "data" / "bad"
BY_NAME = {c.name: c for c in CASES}


def manifest() -> list[dict]:
    rows = []
    for line in (BAD / "README.md").read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        if len(cells) != 5 or cells[0] in ("file", "---") or set(cells[0]) <= {"-"}:
            continue
        file, defect, commands, outcome, run = cells
        rows.append(
            {
                "file": file,
                "defect": defect,
                "commands": [c.strip() for c in commands.split(",")],
                "codes": {int(x) for x in outcome.replace("\\", "").split("|")},
                "subprocess": run == "sub",
            }
        )
    return rows


ROWS = manifest()
#: short budget: each file through its first command; long: through every command of its row
PAIRS = [
    (row, name)
    for row in ROWS
    for name in (row["commands"] if PROFILE == "long" else row["commands"][:1])
]


def test_manifest_matches_the_files():
    """Every corpus file has a row, every row a file, every command a case of the right kind."""
    listed = {row["file"] for row in ROWS}
    present = {
        str(p.relative_to(BAD))
        for p in BAD.rglob("*")
        if p.is_file() and p.name != "README.md" and p.parent.name != "yaml"
    }
    assert listed == present
    for row in ROWS:
        kind = {"csv": "csv", "robot": "yaml", "rig": "yaml", "result": "json"}[
            row["file"].split("/")[0]
        ]
        for name in row["commands"]:
            assert BY_NAME[name].kind == kind, (row["file"], name)


def run_corpus_file(path: Path, case, seeds, tmp_path: Path, *, subprocess: bool, codes):
    in_dir, out_dir = tmp_path / "in", tmp_path / "out"
    in_dir.mkdir()
    out_dir.mkdir()
    # the seed's file name, so the command sees the extension it expects
    bad = in_dir / path.name
    shutil.copyfile(path, bad)
    argv, outputs = case.argv(bad, out_dir, seeds)
    before = digest(in_dir)
    # a file that attacks memory or the stack runs in a child: a forked copy of this process
    # in the short budget (milliseconds), the real console script in the long one (~2 s each)
    isolated = run_subprocess if PROFILE == "long" else run_forked
    outcome = isolated(argv) if subprocess else run_inprocess(argv)
    check(outcome, out_dir=out_dir, outputs=outputs, in_dir=in_dir, before=before)
    assert outcome.code in codes, (
        f"{path.name} through {case.name}: exit {outcome.code}, the right outcome is "
        f"{sorted(codes)}; stderr {outcome.err.strip()[:300]!r}; stdout tail "
        f"{outcome.out.strip()[-300:]!r}"
    )


#: never in the fast loop: calibrate runs its solver to the evaluation limit (~8 s CPU)
#: before it refuses the result
SLOW_FILES = {"csv/point-1000x-one-row.csv"}


def _fast_files() -> set[str]:
    """The fast loop's slice of the corpus: the first file of each folder with each outcome
    (csv/robot/rig/result × refused/read/either), and every file run in a child process."""
    first: dict[tuple, str] = {}
    for row in ROWS:
        key = (row["file"].split("/")[0], frozenset(row["codes"]))
        if row["file"] not in SLOW_FILES:
            first.setdefault(key, row["file"])
    return set(first.values()) | {r["file"] for r in ROWS if r["subprocess"]}


FAST_FILES = _fast_files()


@pytest.mark.parametrize(
    ("row", "name"),
    [
        pytest.param(
            r, n, id=f"{r['file']}::{n}",
            marks=() if r["file"] in FAST_FILES else pytest.mark.slow,
        )
        for r, n in PAIRS
    ],
)  # fmt: skip
def test_corpus_file(row, name, seeds, tmp_path):
    run_corpus_file(
        BAD / row["file"],
        BY_NAME[name],
        seeds,
        tmp_path,
        subprocess=row["subprocess"],
        codes=row["codes"],
    )


YAML_SLICE = sorted((BAD / "yaml").glob("*")) if (BAD / "yaml").is_dir() else []


@pytest.mark.slow  # tests/unit/io/test_yaml_bad_files.py reads the same files in the fast loop
@pytest.mark.parametrize("name", ["show-robot", "locate-rig"])
@pytest.mark.parametrize("path", YAML_SLICE, ids=[p.name for p in YAML_SLICE])
def test_yaml_slice_corpus(path, name, seeds, tmp_path):
    """Hostile YAML files of the YAML slice, read as a robot and as a rig: the contract only."""
    run_corpus_file(path, BY_NAME[name], seeds, tmp_path, subprocess=True, codes={0, 2})
