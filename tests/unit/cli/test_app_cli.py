"""Top-level behaviour of the ``wirecal`` program (issue 13.1 and 13.6): ``--version``,
boolean options shown as flags in every command's help, ``wirecal rigs``, ``wirecal show
RIG``, and SIGTERM ending a run like Ctrl-C does."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap

import pytest

import wirecal
from wirecal.cli._app import build_command, main
from wirecal.io import builtin_rig_names, load_rig


def test_version_prints_the_package_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.strip() == f"wirecal {wirecal.__version__}"


def _commands():
    return sorted(build_command().commands)


@pytest.mark.parametrize("command", _commands())
def test_help_shows_boolean_options_as_flags(command, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")
    assert main([command, "--help"]) == 0
    out = capsys.readouterr().out
    assert "--help" in out
    assert "<bool>" not in out
    # every flag of the command is listed without a value type after it
    cmd = build_command().commands[command]
    for p in cmd.params:
        if getattr(p, "is_flag", False):
            line = next(x for x in out.splitlines() if p.opts[0] in x)
            assert not re.search(re.escape(p.opts[0]) + r"\s+<", line), line


def test_top_level_help_shows_version_as_a_flag(capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    assert "--version" in out and "<bool>" not in out


def test_rigs_lists_every_built_in_rig_with_its_wires_and_range(capsys):
    assert main(["rigs"]) == 0
    out = capsys.readouterr().out
    for name in builtin_rig_names():
        rig = load_rig(name)
        row = next(line for line in out.splitlines() if f" {name} " in line)
        assert f"{rig.n_readings} ({', '.join(rig.reading_names)})" in row
        assert f" {rig.kind} " in row
        lo, hi = rig.reading_range
        assert f"{lo * 1e3:g} … {hi * 1e3:g}" in row  # mm
    assert "pulley radius [mm]" in out and "range [mm]" in out


@pytest.mark.parametrize("spec", ["paper-multiplexed", "file"])
def test_show_accepts_a_rig_name_or_rig_file(spec, capsys, tmp_path):
    from importlib import resources

    if spec == "file":
        src = resources.files("wirecal.library") / "rig-paper-multiplexed.yaml"
        path = tmp_path / "my-rig.yaml"
        path.write_text(src.read_text(encoding="utf-8"), encoding="utf-8")
        spec = str(path)
    assert main(["show", spec]) == 0
    out = capsys.readouterr().out
    assert "placement (rig2base, x y z [mm], rx ry rz [deg]" in out
    assert "[1600, 0, -1300, 0, 0, 0]" in out  # the file's placement, mm
    assert "sensor range (stroke) of a reading [mm]: 0 … 5000" in out
    assert "side: +z" in out
    # wire w12: anchor (300, −519.615) mm, pulley radius 15 mm, offset 1039.586 mm
    row = next(line for line in out.splitlines() if " w12 " in line)
    assert "300, -519.615, 0" in row and " 15 " in row and "1039.586" in row
    assert "noise [mm]: sigma 0; linearity 0.5; resolution 0" in out


def test_show_still_shows_robots(capsys):
    assert main(["show", "se4300"]) == 0
    assert "standard DH" in capsys.readouterr().out


_SLOW_WRITER = textwrap.dedent(
    """
    import os, signal, sys, time
    from wirecal.cli._app import app, main
    from wirecal.io import atomic_files, atomic_open

    @app.command("slow-write")
    def slow_write(path: str, other: str) -> None:
        with atomic_files() as stage:
            stage(other).write_text("complete")
            with atomic_open(path) as fh:
                fh.write("partial")
                fh.flush()
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(30)

    sys.exit(main(["slow-write", sys.argv[1], sys.argv[2]]))
    """
)


def test_sigterm_removes_temporary_files_and_writes_nothing(tmp_path):
    script = tmp_path / "slow.py"
    script.write_text(_SLOW_WRITER)
    out = tmp_path / "out" / "result.csv"
    out.parent.mkdir()
    other = out.parent / "other.yaml"
    proc = subprocess.run(
        [sys.executable, str(script), str(out), str(other)],
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
    )
    assert proc.returncode == 143, proc.stderr
    assert proc.stderr.strip().count("\n") == 0
    assert proc.stderr.startswith("terminated (SIGTERM)")
    assert list(out.parent.iterdir()) == []  # no target, no temporary file
