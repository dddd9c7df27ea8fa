"""The per-fit shortcuts of the wire models return exactly what the evaluations they replace
return, and do save those evaluations.

* ``WireModel`` remembers the TCP positions and the instrument of the last point it was
  asked (the Jacobian follows the residuals at each accepted step of trf), and its whole
  Jacobian at the start (the identifiability analysis'), where the fit's first step asks for
  its columns. Every value is compared bit for bit with a freshly built model (no memory)
  along a sequence of points that revisits earlier ones, in both orders (residuals first,
  Jacobian first).
* The "before" registration fits only instrument columns with the nominal robot: the
  robot's parameter Jacobian is not evaluated for them, and FK runs once for the whole fit.
  The counts are derived from what trf asks (``nfev`` residual evaluations, each at a new
  point; the Jacobian at points already evaluated) and checked by counting the calls.
* ``WireRig.with_parameters`` builds the rig without the constructor's checks of the fields
  it does not change: the result equals the rig the public constructor builds from the same
  values, field by field, and the physical checks (radius ≥ 0, scale > 0) still refuse.
* ``wires_at`` (the arithmetic of ``evaluate_wires`` without its argument checks) gives the
  same evaluation, including the on-axis case whose default direction is now built only
  when a point is on an axis.
"""

from __future__ import annotations

import numpy as np
import pytest
from ident_cases import random_poses, robot_cases

import wirecal.identification._residual as residual_mod
import wirecal.identification._solve as solve
import wirecal.identification._wire_models as wire_models
from wirecal._errors import DataError, ModelError
from wirecal.identification import build_model, calibrate
from wirecal.kinematics import tcp_positions
from wirecal.measurement import Wire, WireRig, evaluate_wires, rig_readings
from wirecal.measurement._wire import axis_from_angles, wires_at
from wirecal.simulation import paper_rigs

SE4300 = {c.name: c for c in robot_cases()}["se4300"]
N_POSES = 20


def _models(kind: str, seed: int = 7):
    """Two identical models of ``kind`` on the same noisy data (the second stays fresh)."""
    rng = np.random.default_rng(seed)
    rig_name = {"wire": "paper-multiplexed", "point-distance": "paper-1d"}[kind]
    rig = paper_rigs()[rig_name]
    q = random_poses(SE4300.q_limits, N_POSES, rng)
    readings = rig_readings(rig, tcp_positions(SE4300.truth, q))
    readings += rng.normal(scale=0.05e-3, size=readings.shape)  # [m]
    if kind == "wire":  # routings not taken at some poses, and the GLS whiteners
        readings[rng.random(readings.shape) < 0.2] = np.nan
        kw = {"reading_sigma": 0.05e-3, "point_variance": (0.5e-3) ** 2 / 5}
    else:
        kw = {}
    build = lambda: build_model(kind, SE4300.nominal, q, readings=readings, rig=rig, **kw)  # noqa: E731
    return build, rng


def _points(model, rng, n=3):
    """The start and ``n`` points around it (1 mm / 1 mrad on every parameter)."""
    return [model.x0] + [model.x0 + rng.normal(scale=1e-3, size=model.x0.shape) for _ in range(n)]


@pytest.mark.parametrize("kind", ["wire", "point-distance"])
@pytest.mark.parametrize("jacobian_first", [False, True])
def test_remembered_values_equal_a_fresh_models(kind, jacobian_first):
    build, rng = _models(kind)
    model = build()
    pts = _points(model, rng, 2)
    n = model.n_robot
    rig_cols = np.arange(n, len(model.layout))
    some = np.array([0, 3, n + 1, n + 2])
    for x in [*pts, pts[1], pts[0]]:  # revisits: the memory must follow the point
        calls = [
            ("residuals", lambda m, x=x: m.residuals(x)),
            ("jacobian", lambda m, x=x: m.jacobian(x)),
            ("some columns", lambda m, x=x: m.jacobian_columns(x, some)),
            ("instrument columns", lambda m, x=x: m.jacobian_columns(x, rig_cols)),
            ("predicted", lambda m, x=x: m.predicted(x)),
        ]
        if jacobian_first:
            calls = calls[1:] + calls[:1]
        for what, f in calls:
            got, want = f(model), f(build())
            assert np.array_equal(got, want), f"{kind}: {what} differs from a fresh model's"


@pytest.mark.parametrize("kind", ["wire", "point-distance"])
def test_returned_arrays_are_the_callers_own(kind):
    build, _ = _models(kind)
    model = build()
    x = model.x0
    j = model.jacobian(x)  # kept for the next request at x0
    want = j.copy()
    j[:] = 0.0  # a caller writing into its array
    assert np.array_equal(model.jacobian(x), want)
    cols = np.arange(model.n_robot, len(model.layout))
    jc = model.jacobian_columns(x, cols)
    jc[:] = 0.0
    assert np.array_equal(model.jacobian_columns(x, cols), want[:, cols])
    r = model.residuals(x)
    r[:] = 0.0
    assert np.array_equal(model.residuals(x), build().residuals(x))


def test_instrument_columns_need_no_robot_jacobian(monkeypatch):
    build, rng = _models("wire")
    model = build()
    x = _points(model, rng)[1]
    cols = np.arange(model.n_robot, len(model.layout))
    want = build().jacobian(x)[:, cols]

    def refuse(*args, **kwargs):
        raise AssertionError("the robot's parameter Jacobian was evaluated")

    monkeypatch.setattr(wire_models, "parameter_jacobian", refuse)
    assert np.array_equal(model.jacobian_columns(x, cols), want)


@pytest.mark.parametrize("kind", ["wire", "point-distance"])
def test_fk_runs_once_per_new_point_and_once_for_the_before_registration(kind, monkeypatch):
    build, _ = _models(kind)
    model = build()
    fk, jac = [], []
    # the models' FK goes through the shared memo of ResidualModel (_residual._tcp)
    real_fk, real_jac = residual_mod.tcp_positions, wire_models.parameter_jacobian
    monkeypatch.setattr(
        residual_mod, "tcp_positions", lambda *a, **k: fk.append(1) or real_fk(*a, **k)
    )
    monkeypatch.setattr(
        wire_models, "parameter_jacobian", lambda *a, **k: jac.append(1) or real_jac(*a, **k)
    )
    before_fk = []
    real_before = solve._before

    def before(*args, **kwargs):
        n0, j0 = len(fk), len(jac)
        out = real_before(*args, **kwargs)
        before_fk.append((len(fk) - n0, len(jac) - j0))
        return out

    monkeypatch.setattr(solve, "_before", before)
    res = calibrate(model)
    assert res.success
    # the before registration: the nominal robot's FK once, no robot Jacobian at all
    assert before_fk == [(1, 0)]
    # the structural Jacobian at the start: 1 FK (the fit's first residuals there reuse it)
    # and 1 robot Jacobian; then one FK per new point of the fit (nfev evaluations, the
    # first at the start) and one robot Jacobian per accepted point after the start
    main_fk = len(fk) - 1
    assert main_fk <= res.nfev, (len(fk), res.nfev)
    assert len(jac) <= 1 + res.nfev


def test_rig_with_parameters_equals_the_constructors_rig():
    rng = np.random.default_rng(3)
    for name, rig in paper_rigs().items():
        v = rig.parameter_values() + rng.normal(scale=1e-3, size=len(rig.parameter_names))
        fast = rig.with_parameters(v)
        k = 8  # WIRE_FIELDS: anchor x y z, offset, scale, az, el, radius
        wires = tuple(
            Wire(
                w.name,
                anchor=tuple(v[6 + i * k : 9 + i * k]),
                axis=tuple(axis_from_angles(v[11 + i * k], v[12 + i * k])),
                radius=v[13 + i * k],
                offset=v[9 + i * k],
                scale=v[10 + i * k],
                sensor=w.sensor,
            )
            for i, w in enumerate(rig.wires)
        )
        ref = WireRig(
            rig.name,
            wires,
            rig2base=tuple(v[:6]),
            side=rig.side,
            reading_range=rig.reading_range,
            noise=rig.noise,
        )
        assert fast == ref, name
        assert type(fast) is WireRig and all(type(w) is Wire for w in fast.wires)
        assert np.array_equal(fast.parameter_values(), ref.parameter_values())


def test_rig_with_parameters_still_refuses_unphysical_values():
    rig = paper_rigs()["paper-3wire"]
    names = rig.parameter_names
    for field, value, text in (
        ("w2.radius", -1e-3, "radius must be >= 0 m"),
        ("w1.scale", 0.0, "scale must be > 0"),
    ):
        v = rig.parameter_values()
        v[names.index(field)] = value
        with pytest.raises(ModelError, match=text):
            rig.with_parameters(v)
    v = rig.parameter_values()
    v[0] = np.nan
    with pytest.raises(DataError, match="parameter values"):
        rig.with_parameters(v)


def test_wires_at_is_evaluate_wires_also_on_a_pulley_axis():
    rig = paper_rigs()["paper-3wire"]
    rng = np.random.default_rng(11)
    pts = rng.uniform(-1.0, 1.0, size=(20, 3)) + np.array([0.0, 0.0, 1.5])  # [m]
    cases = [(pts, *rig.arrays())]
    # a vertical swivel axis through the origin and a point exactly on it (w = 0, t = 0)
    on_axis = np.vstack([pts[:3], [[0.0, 0.0, 0.7]]])
    cases.append((on_axis, np.zeros((1, 3)), [[0.0, 0.0, 1.0]], [0.015], [0.0], [1.0]))
    for args in cases:
        a = evaluate_wires(*args)
        b = wires_at(*(np.asarray(v, dtype=float) for v in args))
        for field in a._fields:
            assert np.array_equal(getattr(a, field), getattr(b, field)), field
    e = a.e[3, 0]  # the default direction there: a unit vector across the axis (+x)
    assert np.array_equal(e, [1.0, 0.0, 0.0])
