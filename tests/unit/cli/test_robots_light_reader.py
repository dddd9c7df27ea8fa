"""The line reader behind the light ``wirecal robots`` (issue 17.1) reads what YAML reads,
or declines: every built-in file gives the library's own summary (its YAML reader), plain
files made for the test give what ``yaml.safe_load`` gives, and every form the reader does
not know (escapes, multi-line or repeated keys, merge keys, block-style axes, words YAML
reads as booleans) is left to the YAML reader. Also the docstring cleaning of the command
index against :func:`inspect.cleandoc`."""

from __future__ import annotations

import inspect
from pathlib import Path

import pytest
import yaml

from wirecal.cli._boot import _DOC_RE, _command_modules, cleandoc
from wirecal.cli._robots_list import _builtin_robot_files, read_summary, robot_rows
from wirecal.library import builtin_files, robot_summary


def _yaml_summary(text: str, name: str):
    """The four fields as YAML reads them (written here from the file format)."""
    data = yaml.safe_load(text)
    return (
        str(data.get("name", name)),
        data.get("convention", "dh"),
        tuple(a["name"] for a in data["axes"]),
        data.get("source", ""),
    )


def test_every_builtin_robot_reads_as_the_library_reads_it():
    files = _builtin_robot_files()
    assert list(files) == list(builtin_files("robot"))
    for name, path in files.items():
        light = read_summary(path.read_text(encoding="utf-8"), name)
        s = robot_summary(name)
        assert s is not None and light is not None, name  # the built-ins are plain
        assert light == (s.name, s.convention, s.axis_names, s.source), name


def test_rows_name_every_builtin_with_its_axes():
    rows = {r[0]: r for r in robot_rows()}
    assert rows["ur5"][1:3] == ("dh", "6 (q1, q2, q3, q4, q5, q6)")
    assert rows["se4300"][2].startswith("4 (")


PLAIN = """\
# a comment
name: my-arm   # trailing comment
convention: mdh
source: "Maker, data sheet (2020): a, b; c"
notes: >-
  name: not-this
  more text
joints:
  - {name: j1, a: 0, d: 100, alpha: 90, theta: 0}
axes:
  - {name: q1, limits: [-170, 170], speed: 100}
  # between items
  - {name: q2}
tool: [0, 0, 10]
"""


@pytest.mark.parametrize(
    "text",
    [
        PLAIN,
        PLAIN.replace("name: my-arm   # trailing comment\n", ""),  # the file's name
        PLAIN.replace('source: "Maker, data sheet (2020): a, b; c"\n', ""),
        PLAIN.replace("convention: mdh\n", ""),  # dh by default
        PLAIN.replace('"Maker, data sheet (2020): a, b; c"', "Maker"),
    ],
)
def test_plain_files_read_as_yaml_reads_them(text):
    assert read_summary(text, "file-name") == _yaml_summary(text, "file-name")


@pytest.mark.parametrize(
    ("old", "new"),
    [
        ('"Maker, data sheet (2020): a, b; c"', '"tab\\there"'),  # an escape
        ('"Maker, data sheet (2020): a, b; c"', '"two\nname: lines"'),  # a quoted line break
        ('"Maker, data sheet (2020): a, b; c"', "Maker, data sheet"),  # plain with spaces
        ('"Maker, data sheet (2020): a, b; c"', "'single'"),
        ("name: my-arm", "name: &a my-arm"),  # an anchor
        ("name: my-arm", "name: true"),  # YAML reads a boolean
        ("name: my-arm", "name: 42"),
        ("convention: mdh", "convention: Off"),
        ("convention: mdh", "convention:"),  # null
        ("tool: [0, 0, 10]", "name: twice"),  # a repeated key: YAML keeps the last
        ("tool: [0, 0, 10]", "<<: {name: merged}"),  # a merge key
        ("# a comment", "---"),  # a document marker
        ("  - {name: q2}", "  - {name: q2, name: q3}"),
        ("  - {name: q2}", "  - {speed: 1, name: q2}"),  # name not first
        ("  - {name: q2}", "  - name: q2"),  # block style
        ("  - {name: q2}", "  - {name: yes}"),
        (
            "axes:\n  - {name: q1, limits: [-170, 170], speed: 100}\n  # between items\n"
            "  - {name: q2}\n",
            "axes: []\n",
        ),
    ],
)
def test_other_forms_are_left_to_the_yaml_reader(old, new):
    assert old in PLAIN
    assert read_summary(PLAIN.replace(old, new), "file-name") is None


def test_cleandoc_equals_inspects():
    """On every docstring of the command modules as written, and a few made-up ones."""
    folder = Path(cleandoc.__code__.co_filename).parent
    docs = [
        doc
        for module in _command_modules()
        for doc in _DOC_RE.findall((folder / f"{module}.py").read_text(encoding="utf-8"))
    ]
    assert len(docs) > 40
    docs += [
        "",
        "\n\n  one\n",
        "first\n    second\n      third\n\n    fourth\n",
        "  lead\n\tTabbed\n\t  more\n",
        "x\n\n\n",
    ]
    for doc in docs:
        assert cleandoc(doc) == inspect.cleandoc(doc), doc
