"""Model selection never overfits (issue 16, must-show of item 3): over 50 seeds of three
simulated truths — geometric errors only; + joint compliance; + first-order angle harmonics
— on a UR10 and on the SE4300 palletizer, ``select_terms`` picks the true term set in at
least 90 % of the seeds, and never a set whose validation error (poses it never saw) is more
than 5 % worse than the geometric fit's.

Each seed: the robot with DH errors drawn at 0.3 mm / 0.03°, the truth's terms drawn at
random (harmonics 0.01° per coefficient; compliance 1–3 µrad/(N·m) per loaded joint, the
payload 0, 5 or 10 kg per row), 100 calibration and 50 validation poses measured by a tracker
with 20 µm per coordinate; the default candidates: scale, harmonics:1, harmonics:2, and
compliance where a gravity load is known (the compliance truth's payload rows; without a
load its torques are zero).

**The true term set** of a seed is the truth's term parameters less those the data cannot
determine, decided without the selection: the same poses measured *noise-free* (the same
payload rows), fitted once with exactly the truth's terms enabled, the standard deviations
taken at the stated σ; a term parameter that this fit leaves weakly determined by the
plausibility rule (std above its tolerance, or in a weak direction of the identifiability
analysis with its true value within 3 std) is not part of the true set, with its term
group on that joint (:func:`_determined`). For the compliance
truth that removes the wrist compliances (a UR10's j4, j5: the payload at the TCP puts
little torque on them), leaving ``j2:compliance,j3:compliance``; the geometric and harmonics
truths keep all their terms. A seed is a hit when the chosen spec enables every one of
those term parameters and none that the truth does not have: a borderline term of the truth
(the SE4300's passive-joint j4 compliance, its true value 2–3 of its standard deviations)
that the noisy data happen to determine may be kept, a term outside the truth may not.
Measured with ``WIRECAL_SELECTION_SEEDS=50`` (2026-12-17; the harmonics truths in two runs
of 20 + 30 seeds): hits UR10 geometric 50/50, compliance 50/50 (48/50 exactly the
determined set, 2 kept j4 as well), harmonics 47/50; SE4300 geometric 50/50, harmonics
48/50; SE4300 compliance measured on 20 seeds only (19/20; 15/20 exactly the determined
set, 4 kept j4 as well, 1 added ``scale``); the worst validation ratio to the geometric
fit 1.00.

**How many seeds, and the rule for that count.** A seed's miss is a Bernoulli draw; the
misses of N seeds are binomial. The claim (≥ 90 % true sets) is measured at full power:
``WIRECAL_STUDY=full`` runs 20 seeds per truth and robot (``WIRECAL_SELECTION_SEEDS=N`` sets
another count, 50 for the table above), and a case passes with at most ⌊N/10⌋ misses
(18 of 20; 45 of 50). The default run (4 seeds per case, seeds 0-3, ~1/5 of the CPU) checks
the same rule with one miss allowed per case (``max(1, ⌊N/10⌋)``). What that count can and
cannot show: at the worst miss rate measured above (3/50 = 6 %) a correct selection fails a
case with probability P(≥ 2 of 4) = 1 − 0.94⁴ − 4·0.06·0.94³ = 2.0 % (11 % for the six cases
together; at the pooled rate, 6 misses in 300 seeds, 0.23 % and 1.4 %; the seed set is
fixed, so a failure is reproducible, and the full run decides); a
selection that systematically misses a truth (the failure issue 16 fixed: 3 of 3 seeds chose
geometric for a compliance truth) fails it: P(≤ 1 miss of 4) is 5 % at a 75 % miss rate,
0 at 100 %. The 90 % itself is not resolved by 4 seeds (a 90 % selection passes a case with
P(≤ 1 of 4 | 0.1) = 95 %): that is the full run's job. The validation check (no chosen set
more than 5 % worse than the geometric fit on poses it never saw) is applied to every seed
at either count.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
from study_size import seeds

#: seeds per truth and robot: 4 in the default run, 20 with WIRECAL_STUDY=full (module
#: docstring); WIRECAL_SELECTION_SEEDS=N sets another count (50: the measured table)
N_SEEDS = int(os.environ.get("WIRECAL_SELECTION_SEEDS", "") or seeds(4, 20))
#: misses a case may have: ⌊N/10⌋ (the 90 % of the claim), at least one (module docstring)
MISSES_ALLOWED = max(1, N_SEEDS // 10)
SIGMA = 20e-6  # [m] per coordinate
DEG = math.pi / 180
PAYLOAD_KG = 10.0
TRUTHS = {"geometric": "", "compliance": "compliance", "harmonics": "harmonics:1"}
ROBOTS = ("ur10", "se4300")


def _truth(robot: str, kind: str, seed: int):
    """``(nominal, data, true term parameter names)`` of one seed (module docstring)."""
    from wirecal.io import load_robot
    from wirecal.kinematics import tcp_positions
    from wirecal.measurement import Dataset
    from wirecal.pipeline import term_spec_parameters
    from wirecal.simulation import draw_errors, random_poses, robot_with_errors

    nominal = load_robot(robot)
    rng = np.random.default_rng(seed)
    true = robot_with_errors(nominal, draw_errors(nominal, 0.3e-3, 0.03 * DEG, rng))
    names = list(term_spec_parameters(nominal, TRUTHS[kind]))
    cov = None
    if kind == "harmonics":
        values = rng.normal(0.0, 0.01 * DEG, len(names))
    else:  # compliance on every joint gravity loads, 2 ± 1 µrad/(N·m)
        values = rng.uniform(1e-6, 3e-6, len(names))
    true = true.replace(terms=tuple(zip(names, values.tolist(), strict=True)))
    q = random_poses(nominal, 150, rng)
    if kind == "compliance":  # τ from the payload at the TCP (the lumped model: the robot
        # file states no link masses), the payload logged per row: 0, 5 or 10 kg
        cov = {"payload": rng.choice([0.0, PAYLOAD_KG / 2, PAYLOAD_KG], len(q))}
    exact = tcp_positions(true, q, covariates=cov)
    points = exact + rng.normal(0.0, SIGMA, exact.shape)
    split = np.array(["calibration"] * 100 + ["validation"] * 50)
    data = Dataset(q=q, points=points, split=split, covariates=cov)
    free = Dataset(q=q, points=exact, split=split, covariates=cov)
    return nominal, data, _determined(nominal, free, names), set(names)


def _determined(nominal, free, names) -> set[str]:
    """The term parameters ``names`` that the data of these poses determine: a noise-free
    fit with them enabled, its standard deviations taken at the stated σ (the fit's own
    ones scale with its residual, zero here: divided by sqrt(χ²/dof)); a parameter is
    undetermined when that std exceeds its tolerance, or when it lies in a weak direction
    of the identifiability analysis with its true value within 3 of those stds (the
    plausibility rule, applied to the truth) and the joint test of its group (d² of the true
    values with the group's covariance block at σ) does not determine the group either, or
    when the identifiability analysis does not identify it (j6's terms with the TCP on j6's
    axis: they move nothing); it is removed with its term group (the selection's own rule,
    :mod:`wirecal.pipeline._selection_fix`, applied to the truth)."""
    from wirecal.kinematics import split_term_name
    from wirecal.pipeline import CalibrationOptions, run_calibration

    if not names:
        return set()
    model = nominal.replace(terms=tuple((n, 0.0) for n in names))
    run = run_calibration(model, free, None, CalibrationOptions(sigma=SIGMA, validate=False))
    r = run.result
    scale = math.sqrt(r.chi2["ratio"])
    assert 0 < scale < 0.05  # noise-free: the residual far below the noise (round-off, or
    # the SE4300 parallelogram, which its DH errors leave 0.1 µm off the nominal model)
    weak_dirs = {n for w in r.identifiability.weak for n in w.components}

    def group(name: str) -> tuple[int, str]:
        joint, term, _ = split_term_name(name)
        return joint, term.name

    from scipy.stats import chi2

    from wirecal.pipeline._selection_fix import GROUP_TEST_LEVEL, group_test

    ident = r.identifiability.identifiable
    fixed = {group(n) for n in names if not ident[r.layout.index(n)]}
    for n in names:
        k = r.layout.index(n)
        std = r.std[k] / scale
        value = r.x[k] - r.model.x0[k]
        if std > r.tolerances[k]:
            fixed.add(group(n))
        elif n in weak_dirs and abs(value) <= 3 * std and group(n) not in fixed:
            members = [m for m in names if group(m) == group(n)]
            d2 = group_test(r, members)[0] * scale**2  # the covariance at σ, not at the fit's
            if d2 <= chi2.isf(GROUP_TEST_LEVEL, len(members)):
                fixed.add(group(n))
    return {n for n in names if group(n) not in fixed}


def _study(robot: str, kind: str, seeds: range) -> list[dict]:
    from wirecal.pipeline import CalibrationOptions, run_calibration, select_terms
    from wirecal.pipeline import term_spec_parameters as params

    opts = CalibrationOptions(sigma=SIGMA)
    out = []
    for seed in seeds:
        nominal, data, want, truth = _truth(robot, kind, seed)
        # the default candidates: scale, harmonics:1, harmonics:2, and compliance where a
        # gravity load is known (the compliance truth's payload rows)
        sel = select_terms(nominal, data, None, opts)

        def val_rms(spec: str, nominal=nominal, data=data) -> float:
            o = CalibrationOptions(sigma=SIGMA, terms=spec or None)
            run = run_calibration(nominal, data, None, o)
            return run.validation["stats"]["position_after"]["rms_mm"]

        geo = val_rms("")
        out.append(
            {
                "seed": seed,
                "chosen": sel.chosen,
                # every term the data determine, and none the truth does not have
                "hit": want <= set(params(nominal, sel.chosen)) <= truth,
                "exact": set(params(nominal, sel.chosen)) == want,
                "true": sorted(want),
                "val_geometric_mm": geo,
                "val_chosen_mm": geo if not sel.chosen else val_rms(sel.chosen),
            }
        )
    return out


@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("kind", list(TRUTHS))
def test_selection_picks_the_true_terms_and_never_overfits(robot, kind):
    rows = _study(robot, kind, range(N_SEEDS))
    assert len(rows) == N_SEEDS
    hits = sum(r["hit"] for r in rows)
    picked = sorted({r["chosen"] or "geometric" for r in rows})
    print(f"{robot} {kind}: {hits}/{N_SEEDS} true term sets; chosen {picked}")
    assert N_SEEDS - hits <= MISSES_ALLOWED, (robot, kind, hits, picked)
    worst = max(r["val_chosen_mm"] / r["val_geometric_mm"] for r in rows)
    assert worst <= 1.05, (robot, kind, worst)
