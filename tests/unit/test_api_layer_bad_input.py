"""Issue 11.2: every call of the Python API (``wirecal.api``, re-exported as ``wirecal.*``)
refuses bad arguments with a WirecalError naming the problem in one line — never a raw
TypeError/AttributeError, never a NaN in what it returns. Same probe as
test_api_bad_input.py (api_probe.py): a valid call, then each argument replaced by its bad
variants (NaN, inf, wrong shape, a string, None, an empty array, a number for an object …).
"""

from __future__ import annotations

import json
import warnings
from functools import cache
from pathlib import Path

import numpy as np
import pytest
from api_probe import Case, has_nan

import wirecal
from wirecal import api
from wirecal._errors import WirecalError


@cache
def robot():
    return api.load_robot("se4300")


@cache
def rig():
    return api.load_system("paper-3wire")


@cache
def tracker_sim():
    return api.simulate(robot(), None, n=20, n_validation=6, repeats=2, seed=4)


@cache
def wire_sim():
    return api.simulate(robot(), rig(), n=25, n_validation=4, seed=5)


@cache
def calibration():
    return api.calibrate(robot(), tracker_sim())


@cache
def tmp() -> Path:
    import tempfile

    return Path(tempfile.mkdtemp(prefix="wirecal-api-probe-"))


@cache
def csv_file() -> str:
    path = tmp() / "data.csv"
    wire_sim().save(path)
    return str(path)


@cache
def evaluation_dict() -> dict:
    return api.evaluate(calibration(), tracker_sim()).result_dict()


def _targets() -> np.ndarray:
    return np.array([[2.0, 0.3, 0.6], [1.8, -0.4, 0.9]])


CASES = [
    Case("load_robot", api.load_robot, lambda: {"robot": "se4300"}, {"robot": "object"}),
    Case("load_system", api.load_system, lambda: {"system": "paper-3wire"}, {"system": "object"}),
    Case(
        "read_data",
        api.read_data,
        lambda: {"path": csv_file(), "robot": robot(), "system": rig()},
        {"path": "object", "robot": "object", "system": "object?"},
    ),
    Case(
        "plan",
        lambda robot, system, n, sigma: api.plan(
            robot, system, n, sigma=sigma, n_candidates=60, n_validation=20, seed=1
        ),
        lambda: {"robot": robot(), "system": rig(), "n": 20, "sigma": 5e-5},
        {"robot": "object", "system": "object?", "n": "int", "sigma": "scalar?"},
    ),
    Case(
        "simulate",
        lambda robot, system, poses, sigma, repeatability, repeats, seed: api.simulate(
            robot,
            system,
            poses,
            sigma=sigma,
            repeatability=repeatability,
            repeats=repeats,
            seed=seed,
        ),
        lambda: {
            "robot": robot(),
            "system": rig(),
            "poses": wire_sim().data.q[:4],
            "sigma": 5e-5,
            "repeatability": 1e-5,
            "repeats": 2,
            "seed": 3,
        },
        {
            "robot": "object",
            "system": "object?",
            "poses": "array?",
            "sigma": "scalar?",
            "repeatability": "scalar",
            "repeats": "int",
            "seed": "int",
        },
        skip={"poses": ("empty",)},  # an empty pose array is refused too, see below
    ),
    Case(
        "calibrate",
        lambda robot, data, system, model, sigma: api.calibrate(
            robot, data, system, model=model, sigma=sigma
        ),
        lambda: {
            "robot": robot(),
            "data": tracker_sim(),
            "system": None,
            "model": "position",
            "sigma": 1.5e-5,
        },
        {
            "robot": "object",
            "data": "object",
            "system": "object?",
            "model": "object",
            "sigma": "scalar?",
        },
    ),
    Case(
        "evaluate",
        lambda robot, data, after, registration: api.evaluate(
            robot, data, after=after, registration=registration
        ),
        lambda: {
            "robot": robot(),
            "data": tracker_sim(),
            "after": calibration(),
            "registration": "none",
        },
        {"robot": "object", "data": "object", "after": "object?", "registration": "object"},
    ),
    Case(
        "compensate",
        lambda calibrated, targets, nominal, max_correction: api.compensate(
            calibrated, targets, nominal=nominal, max_correction=max_correction
        ),
        lambda: {
            "calibrated": calibration(),
            "targets": _targets(),
            "nominal": robot(),
            "max_correction": 0.01,
        },
        {
            "calibrated": "object",
            "targets": "array",
            "nominal": "object?",
            "max_correction": "scalar",
        },
        skip={"max_correction": ("inf",)},  # inf: no limit, documented
    ),
    Case(
        "html_report",
        lambda results, path: api.html_report(results, path),
        lambda: {"results": evaluation_dict(), "path": str(tmp() / "report.html")},
        {"results": "object", "path": "object"},
        skip={"path": ("string",)},  # any string is a valid file name
    ),
]
BAD = [
    pytest.param(c, arg, label, value, id=f"{c.name}-{arg}-{label}")
    for c in CASES
    for arg, label, value in c.bad_calls()
]


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_the_valid_call_works_and_its_dict_is_finite_json(case):
    result = case.call(**case.valid())
    if isinstance(result, api.Calibration):
        # std is NaN outside the identifiable set by contract; what a person reads is finite
        values = [v for p in result.parameters() for v in (p["identified"], p["std"])]
        assert np.all(np.isfinite(values))
        assert np.all(np.isfinite([v for _, b, a in result.before_after() for v in (b, a)]))
    else:
        assert not has_nan(result)
    if hasattr(result, "to_dict"):
        json.dumps(result.to_dict(), allow_nan=False)
        assert "\n" in repr(result) or len(repr(result)) < 300  # a summary, not a dump
        assert "=" not in repr(result).split(":", 1)[0]  # not "Calibration(nominal=…"


@pytest.mark.parametrize(("case", "arg", "label", "value"), BAD)
def test_a_bad_argument_is_refused_with_a_one_line_wirecal_error(case, arg, label, value):
    kwargs = {**case.valid(), arg: value}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            result = case.call(**kwargs)
        except WirecalError as exc:
            assert isinstance(exc, ValueError)
            assert "\n" not in str(exc)
            return
        except Exception as exc:
            pytest.fail(f"raised {type(exc).__name__}: {exc}")
    pytest.fail(f"accepted {label} for {arg}" + (" and returned NaN" if has_nan(result) else ""))


@pytest.mark.parametrize(
    "call",
    [
        lambda: api.simulate(robot(), rig(), np.zeros((0, 4))),
        lambda: api.calibrate(robot(), tracker_sim(), unknown_option=1),
        lambda: api.calibrate(robot(), tracker_sim(), model="wire"),  # no rig, no readings
        lambda: api.evaluate(robot(), wire_sim().data),  # readings, no rig to locate them
        lambda: api.evaluate(robot(), tracker_sim(), registration="identified"),
        lambda: api.compensate(robot(), _targets()),  # a robot without its nominal
        lambda: api.plan(robot(), None, 20, model="wire"),
        lambda: api.html_report([], "x.html"),
    ],
    ids=[
        "empty-poses",
        "unknown-option",
        "wire-model-without-rig",
        "readings-without-rig",
        "identified-without-calibration",
        "compensate-without-nominal",
        "plan-wire-without-rig",
        "report-of-nothing",
    ],
)
def test_inconsistent_calls_are_refused_with_a_reason(call):
    with pytest.raises(WirecalError) as info:
        call()
    assert "\n" not in str(info.value) and len(str(info.value)) > 10


def test_every_call_of_the_api_is_probed():
    probed = {c.name for c in CASES}
    for name in api.__all__:
        obj = getattr(api, name)
        if isinstance(obj, type):  # result types: outputs, built by the calls
            continue
        if name == "load_rig":
            assert obj is api.load_system
            continue
        assert name in probed, f"wirecal.api.{name} has no bad-input case"
    assert set(api.__all__) <= set(wirecal.__all__) | {"ModelAccuracy"}
