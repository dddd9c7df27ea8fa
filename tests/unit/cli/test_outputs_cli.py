"""Issue 13.6: an output never overwrites an input or another output; several outputs of one
run are written all or none; errors name the target, not a temporary file."""

from __future__ import annotations

import os

import pytest

from wirecal._errors import DataError, FileFormatError
from wirecal.cli._app import main
from wirecal.cli._outputs import check_outputs
from wirecal.io import atomic_files, atomic_write_many


def _error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: "), err
    return err


@pytest.fixture
def poses_csv(tmp_path):
    # any axes file does (a few simulated poses: `wirecal cube` searches for ~10 s of CPU)
    path = tmp_path / "poses.csv"
    assert main(["simulate", "--robot", "se4300", "--tracker", "-n", "4", "-o", str(path)]) == 0
    return path


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["simulate", "--tracker", "--poses", "{poses}", "-o", "{poses}"],
            "-o {poses}: is the input file --poses",
        ),
        (
            "simulate --tracker --poses {poses} -o {tmp}/d.csv --truth-out {poses}".split(),
            "--truth-out {poses}: is the input file --poses",
        ),
        (["fk", "se4300", "{poses}", "-o", "{poses}"], "-o {poses}: is the input file AXES.csv"),
        (
            ["plan", "se4300", "--rig", "{rig}", "-o", "{rig}"],
            "-o {rig}: is the input file --rig",
        ),
    ],
)
def test_an_output_equal_to_an_input_is_refused_and_the_input_kept(
    args, message, poses_csv, tmp_path, capsys
):
    from importlib import resources

    rig = tmp_path / "rig.yaml"
    rig.write_text((resources.files("wirecal.library") / "rig-paper-3wire.yaml").read_text())
    kept = {p: p.read_bytes() for p in (poses_csv, rig)}
    argv = [a.format(poses=poses_csv, tmp=tmp_path, rig=rig) for a in args]
    assert main(argv) == 2
    assert message.format(poses=poses_csv, rig=rig) in _error(capsys)
    assert {p: p.read_bytes() for p in kept} == kept
    assert not (tmp_path / "d.csv").exists()


def test_the_same_file_through_another_name_is_the_input_too(poses_csv, tmp_path, capsys):
    link = tmp_path / "link.csv"
    os.link(poses_csv, link)  # a hard link: another path, the same file
    before = poses_csv.read_bytes()
    argv = ["simulate", "--tracker", "--poses", str(poses_csv), "-o", str(link)]
    assert main(argv) == 2
    assert f"-o {link}: is the input file --poses ({poses_csv})" in _error(capsys)
    assert poses_csv.read_bytes() == before


def test_two_outputs_on_one_path_are_refused(tmp_path, capsys):
    out = tmp_path / "d.csv"
    argv = ["simulate", "--tracker", "-n", "5", "-o", str(out), "--truth-out", str(out)]
    assert main(argv) == 2
    assert f"--truth-out {out}: is also the output of -o" in _error(capsys)
    assert not out.exists()


def test_sensitivity_outputs_may_not_coincide(tmp_path, capsys):
    out = tmp_path / "map"
    assert main(["sensitivity", "-o", str(out), "--csv", str(out)]) == 2
    assert "is also the output of -o" in _error(capsys)


def test_check_outputs_names_missing_folders_and_folders():
    with pytest.raises(DataError, match=r"-o nowhere/x.csv: folder nowhere does not exist"):
        check_outputs({"-o": "nowhere/x.csv"})
    with pytest.raises(DataError, match=r"--json \.: is a folder"):
        check_outputs({"--json": "."})
    check_outputs({"-o": None, "--json": "x.json"}, {"ROBOT": "se4300"})  # built-in: no file


def test_atomic_write_many_writes_all_or_none(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.yaml"
    atomic_write_many({a: "one\n", b: b"two\n"})
    assert a.read_text() == "one\n" and b.read_bytes() == b"two\n"
    with pytest.raises(FileFormatError, match=r"expected text or bytes"):
        atomic_write_many({a: "new\n", b: 3})  # the second cannot be written
    assert a.read_text() == "one\n"  # the first is not replaced either
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.yaml"]  # no temporaries


def test_a_failing_writer_leaves_no_file_and_the_error_names_the_target(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.yaml"
    with pytest.raises(FileFormatError) as info, atomic_files() as stage:
        stage(a).write_text("complete")
        tmp = stage(b)
        raise FileFormatError(f"{tmp}: cannot write (disk full)")
    assert str(info.value) == f"{b}: cannot write (disk full)"
    assert list(tmp_path.iterdir()) == []


def test_interrupt_inside_a_transaction_removes_every_temporary(tmp_path):
    a = tmp_path / "a.csv"
    with pytest.raises(KeyboardInterrupt), atomic_files() as stage:
        stage(a).write_text("complete")
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []


def test_simulate_writes_its_three_files_together(tmp_path):
    out, truth, rig = tmp_path / "d.csv", tmp_path / "t.yaml", tmp_path / "r.yaml"
    argv = ["simulate", "--rig", "paper-3wire", "-n", "5", "--offset-error", "0.1"]
    argv += ["-o", str(out), "--truth-out", str(truth), "--rig-truth-out", str(rig)]
    assert main(argv) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.csv", "r.yaml", "t.yaml"]
