"""``wirecal cube``: the ISO 9283 P1 … P5 program that ``wirecal evaluate`` reads back."""

from __future__ import annotations

import functools

import numpy as np

import wirecal.evaluation
from wirecal.cli._app import main
from wirecal.io import load_robot
from wirecal.kinematics import tcp_positions


def test_the_cube_program_repeats_p1_to_p5_and_their_geometry_is_the_isos(
    tmp_path, capsys, monkeypatch
):
    # the program's form and the ISO geometry of P1 … P5 hold for any cube the search finds:
    # a tenth of its workspace sample (400 configurations, 6 centres; the command's own
    # 4000-sample search, ~14 s of CPU, runs in test_simulate_chain_cli.py's fixture)
    search = functools.partial(
        wirecal.evaluation.iso_cube, n_samples=400, n_centres=6, n_starts=1, n_refine=2
    )
    monkeypatch.setattr(wirecal.evaluation, "iso_cube", search)
    out = tmp_path / "poses.csv"
    assert main(["cube", "se4300", "-o", str(out), "--cycles", "3"]) == 0
    assert "wrote 15 rows (3 cycles × 5 poses)" in capsys.readouterr().out
    lines = out.read_text().splitlines()
    assert lines[:2] == ["# length_unit: mm, angle_unit: deg", "q1,q2,q3,q4,point"]
    cells = [ln.split(",") for ln in lines[2:]]
    assert [c[-1] for c in cells] == ["P1", "P2", "P3", "P4", "P5"] * 3
    q = np.radians(np.array([[float(v) for v in c[:4]] for c in cells]))
    np.testing.assert_array_equal(q[:5], q[5:10])  # every cycle the same program
    p = tcp_positions(load_robot("se4300"), q[:5])
    # By construction of the standard: P2 … P5 are 80 % of the way from the centre P1 to
    # the four corners of a diagonal plane, so P1 is their mean and all four are equally
    # far from it; the plane contains the y direction (P2 → P3 is along y).
    np.testing.assert_allclose(p[1:].mean(axis=0), p[0], atol=1e-7)  # m
    r = np.linalg.norm(p[1:] - p[0], axis=1)
    np.testing.assert_allclose(r, r[0], atol=1e-7)  # m
    np.testing.assert_allclose((p[2] - p[1])[[0, 2]], 0.0, atol=1e-7)  # m


def test_a_program_without_cycles_is_rejected(tmp_path, capsys):
    assert main(["cube", "se4300", "-o", str(tmp_path / "p.csv"), "--cycles", "0"]) == 2
    assert "--cycles: expected >= 1, got 0" in capsys.readouterr().err
