"""Rig YAML files: built-ins, round trip, and every loader error path."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from wirecal._errors import FileFormatError
from wirecal.io import builtin_rig_names, dump_rig, load_rig, rig_from_dict, save_rig
from wirecal.measurement import WireNoise, rig_1d, rig_3wire, rig_multiplexed, rig_nwire

PLACEMENT = (1.6, 0.0, -1.3, 0.0, 0.0, 0.0)


def _valid() -> dict:
    return {
        "name": "test",
        "length_unit": "mm",
        "angle_unit": "deg",
        "placement": [1000, 0, -500, 0, 0, 90],
        "side": "+z",
        "range": [0, 5000],
        "wires": [
            {"name": "w1", "anchor": [-1000, 0, 0], "axis": [-1, 0, 0], "pulley_radius": 15},
            {"name": "w2", "anchor": [500, -866, 0], "axis": [1, -1, 0], "pulley_radius": 15},
            {
                "name": "w3",
                "anchor": [500, 866, 0],
                "axis": [1, 1, 0],
                "pulley_radius": 15,
                "offset": 12.5,
                "scale": 1.001,
                "sensor": "s3",
            },
        ],
        "noise": {"sigma": 0.1, "linearity": [0.5, 0.5, 0.4], "resolution": 0.01},
    }


def _assert_same_rig(a, b):
    assert a.name == b.name and a.side == b.side and a.wire_names == b.wire_names
    np.testing.assert_allclose(a.parameter_values(), b.parameter_values(), atol=1e-12)
    np.testing.assert_allclose(a.reading_range, b.reading_range, atol=1e-12)  # m
    assert [w.sensor for w in a.wires] == [w.sensor for w in b.wires]


def test_file_values_are_converted_to_si():
    rig = rig_from_dict(_valid(), "test.yaml")
    np.testing.assert_allclose(rig.rig2base, [1.0, 0.0, -0.5, 0.0, 0.0, np.pi / 2], atol=1e-15)
    w3 = rig.wires[2]
    assert w3.radius == pytest.approx(0.015) and w3.offset == pytest.approx(0.0125)
    assert w3.scale == 1.001 and w3.sensor == "s3" and rig.wires[0].sensor == "w1"
    np.testing.assert_allclose(w3.axis, [2**-0.5, 2**-0.5, 0.0], atol=1e-15)
    assert rig.reading_range == (0.0, 5.0)
    assert rig.noise == WireNoise(sigma=1e-4, linearity=(5e-4, 5e-4, 4e-4), resolution=1e-5)


def test_builtin_rigs_load_by_name_and_match_the_constructors():
    assert builtin_rig_names() == ["ballbar", "paper-1d", "paper-3wire", "paper-multiplexed"]
    _assert_same_rig(load_rig("paper-1d"), rig_1d(reading_range=(0.0, 5.0)))
    _assert_same_rig(
        load_rig("paper-3wire"), rig_3wire(1.0, 0.015, rig2base=PLACEMENT, reading_range=(0, 5.0))
    )
    _assert_same_rig(
        load_rig("paper-multiplexed"),
        rig_multiplexed(0.6, 0.015, rig2base=PLACEMENT, reading_range=(0, 5.0)),
    )
    one_d = load_rig("paper-1d")
    assert one_d.rig2base[:3] == (2.0, 0.0, 0.0) and one_d.wires[0].radius == 0.015


@pytest.mark.parametrize("units", [("mm", "deg"), ("m", "rad")])
def test_rig_round_trips_through_a_file(tmp_path, units):
    rig = rig_nwire(
        [[-1.0, 0.0, 0.0], [0.5, -0.9, 0.1], [0.5, 0.9, 0.0], [0.0, 0.1, 0.3]],
        [[-1.0, 0.0, 0.0], [0.5, -0.8, 0.2], [0.4, 0.9, 0.0], [0.1, 0.2, 1.0]],
        [0.015, 0.02, 0.01, 0.0],
        offsets=[0.1, 0.0, -0.05, 0.2],
        scales=[1.0, 1.001, 0.999, 1.0],
        sensors=["a", "a", "b", "c"],
        rig2base=(1.0, 2.0, -0.5, 0.1, -0.2, 0.3),
        side="-z",
        reading_range=(0.1, 4.0),
        noise=WireNoise(sigma=(1e-4, 1e-4, 2e-4, 1e-4), linearity=5e-4, resolution=1e-5),
        name="four",
    )
    path = tmp_path / "four.yaml"
    save_rig(rig, path, *units)
    back = load_rig(path)
    _assert_same_rig(back, rig)
    np.testing.assert_allclose(back.noise.sigma, rig.noise.sigma, atol=1e-15)
    assert yaml.safe_load(dump_rig(rig, *units))["length_unit"] == units[0]


def _with(change):
    data = _valid()
    change(data)
    return data


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.pop("length_unit"), r"field 'length_unit': missing"),
        (lambda d: d.update(length_unit="inch"), r"length_unit'?: expected 'mm' or 'm'"),
        (lambda d: d.pop("angle_unit"), r"field 'angle_unit': missing"),
        (lambda d: d.update(colour="red"), r"field 'colour': unknown field"),
        (lambda d: d.update(placement=[0, 0, 0]), r"field 'placement': expected 6 numbers"),
        (lambda d: d.update(side="up"), r"field 'side': expected one of \+z, -z"),
        (lambda d: d.update(range=[5000, 0]), r"field 'range': expected \[min, max\]"),
        (lambda d: d.update(wires=[]), r"field 'wires': expected at least one wire"),
        (lambda d: d.pop("wires"), r"field 'wires': missing"),
        (
            lambda d: d["wires"][1].update(axis=[0, 0, 0]),
            r"'wires\[1\].axis': wire 'w2': axis has zero",
        ),
        (lambda d: d["wires"][0].pop("anchor"), r"field 'wires\[0\].anchor': missing"),
        (lambda d: d["wires"][0].pop("pulley_radius"), r"'wires\[0\].pulley_radius': missing"),
        (
            lambda d: d["wires"][0].update(pulley_radius=-1),
            r"'wires\[0\].pulley_radius': expected a radius >= 0",
        ),
        (lambda d: d["wires"][2].update(scale=0), r"'wires\[2\].scale': expected a scale > 0"),
        (
            lambda d: d["wires"][0].update(anchor=[0, "a", 0]),
            r"'wires\[0\].anchor\[1\]': expected a number",
        ),
        (lambda d: d["wires"][0].update(spool=3), r"'wires\[0\].spool': unknown wire field"),
        (lambda d: d["wires"][1].update(name="w1"), r"field 'wires': wire names must be unique"),
        (lambda d: d["noise"].update(drift=1), r"field 'noise.drift': unknown noise field"),
        (lambda d: d["noise"].update(sigma=-0.1), r"field 'noise': noise sigma: expected finite"),
        (
            lambda d: d["noise"].update(linearity=[0.5]),
            r"field 'noise.linearity': expected 3 numbers",
        ),
    ],
)
def test_loader_errors_name_the_file_and_field(change, message):
    with pytest.raises(FileFormatError, match=r"^rig.yaml: .*" + message):
        rig_from_dict(_with(change), "rig.yaml")


def test_top_level_must_be_a_mapping():
    with pytest.raises(FileFormatError, match=r"rig.yaml: top level: expected a mapping"):
        rig_from_dict([1, 2], "rig.yaml")


def test_missing_file_and_unknown_builtin_are_one_line_errors(tmp_path):
    with pytest.raises(FileFormatError, match=r"nope.yaml: file not found"):
        load_rig(tmp_path / "nope.yaml")
    with pytest.raises(
        FileFormatError, match=r"no built-in rig of that name \(built-in: ballbar, paper-1d"
    ):
        load_rig("paper-9wire")
