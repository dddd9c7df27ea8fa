"""Regenerate the malformed-file corpus of tests/data/bad/ from fresh seed files.

    python tests/fuzz/make_corpus.py

Each file is a valid file written by wirecal (see conftest.Seeds) with ONE defect; the table
in tests/data/bad/README.md says what the defect is and which outcome is right. The files
are committed, so the corpus does not change when the simulator does; rerun this only to add
a defect class (and add its README row).
"""

from __future__ import annotations

import re
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
BAD = HERE.parent / "data" / "bad"
sys.path.insert(0, str(HERE))

from fuzz_mutate import Csv  # noqa: E402

from conftest import Seeds  # noqa: E402


def csv_variant(seed: Path, fn) -> str:
    csv = Csv(seed.read_text())
    fn(csv)
    return csv.text()


def set_col(csv: Csv, name: str, fn, rows=None) -> None:
    k = csv.header.index(name)
    for i, r in enumerate(csv.rows):
        if rows is None or i in rows:
            r[k] = repr(fn(float(r[k])))


def first_rows(n):
    def fn(csv: Csv) -> None:
        del csv.rows[n:]

    return fn


def main() -> None:
    seeds = Seeds(Path(tempfile.mkdtemp(prefix="corpus-seeds-")))
    out = {}
    tr, w3 = seeds.tracker, seeds.wire3

    def tracker(name, fn):
        out[f"csv/{name}"] = csv_variant(tr, fn)

    def wire(name, fn):
        out[f"csv/{name}"] = csv_variant(w3, fn)

    def xyz(f):
        def fn(csv):
            for c in "xyz":
                set_col(csv, c, f)

        return fn

    def qs(f):
        def fn(csv):
            for c in ("q1", "q2", "q3", "q4"):
                set_col(csv, c, f)

        return fn

    tracker("units-metres-declared-mm.csv", xyz(lambda v: v / 1000))
    tracker(
        "units-mm-declared-m.csv",
        lambda c: setattr(c, "comments", ["# length_unit: m, angle_unit: deg"]),
    )
    tracker("angles-radians-declared-deg.csv", qs(lambda v: v * 0.017453292519943295))
    tracker(
        "angles-degrees-declared-rad.csv",
        lambda c: setattr(c, "comments", ["# length_unit: mm, angle_unit: rad"]),
    )
    tracker("units-not-declared.csv", lambda c: setattr(c, "comments", []))
    tracker(
        "units-conflicting-declarations.csv",
        lambda c: c.comments.append("# length_unit: m, angle_unit: deg"),
    )
    tracker(
        "units-unknown-inch.csv",
        lambda c: setattr(c, "comments", ["# length_unit: inch, angle_unit: deg"]),
    )

    def dup_point(csv):
        p = csv.header.index("point")
        row = list(csv.rows[3])
        row[p] = csv.rows[2][p]
        csv.rows[3] = row

    tracker("duplicate-point-id-different-axes.csv", dup_point)
    tracker("axis-out-of-limits.csv", lambda c: set_col(c, "q1", lambda v: 171.0, rows={4}))
    tracker("point-1000x-one-row.csv", lambda c: set_col(c, "x", lambda v: v * 1000, rows={6}))
    tracker("axis-sign-flipped-one-row.csv", lambda c: set_col(c, "q1", lambda v: -v, rows={0}))
    tracker("axis-column-sign-flipped.csv", lambda c: set_col(c, "q2", lambda v: -v))
    tracker("cell-minus-1e308.csv", lambda c: c.rows[7].__setitem__(c.header.index("x"), "-1e308"))
    tracker("nan-cell.csv", lambda c: c.rows[5].__setitem__(c.header.index("y"), "nan"))
    tracker("inf-cell.csv", lambda c: c.rows[5].__setitem__(c.header.index("z"), "inf"))
    tracker("huge-number-400-digits.csv", lambda c: c.rows[2].__setitem__(0, "9" * 400))
    tracker("overflow-1e400.csv", lambda c: c.rows[2].__setitem__(4, "1e400"))
    tracker("empty-axis-cell.csv", lambda c: c.rows[7].__setitem__(1, ""))
    tracker("text-cell.csv", lambda c: c.rows[7].__setitem__(2, "12.5deg"))
    tracker("header-only.csv", first_rows(0))
    tracker("ragged-row.csv", lambda c: c.rows.__setitem__(4, c.rows[4][:-2]))

    def drop_q3(csv):
        k = csv.header.index("q3")
        del csv.header[k]
        for r in csv.rows:
            del r[k]

    tracker("missing-axis-column.csv", drop_q3)

    def dup_col(csv):
        k = csv.header.index("x")
        csv.header.append("x")
        for r in csv.rows:
            r.append(repr(float(r[k]) + 25.0))

    tracker("duplicate-column-different-values.csv", dup_col)

    def extra_cols(csv):
        csv.header[0:0] = ["step_order"]
        csv.header += ["x_dif", "temperature_room"]
        for i, r in enumerate(csv.rows):
            r[0:0] = [str(i + 1)]
            r += ["0.0", "21.5"]

    tracker("ok-extra-columns.csv", extra_cols)

    def semicolons(csv):
        csv.header = [";".join(csv.header)]
        csv.rows = [[";".join(r)] for r in csv.rows]

    tracker("ok-semicolon-separated.csv", semicolons)
    text = tr.read_text()
    out["csv/ok-crlf.csv"] = text.replace("\n", "\r\n").encode()
    out["csv/ok-utf8-bom.csv"] = b"\xef\xbb\xbf" + text.encode()
    out["csv/utf16.csv"] = text.encode("utf-16")
    out["csv/latin1-degree-sign.csv"] = ("# room at 21 °C\n" + text).encode("latin-1")
    b = text.encode()
    out["csv/nul-bytes.csv"] = b[: len(b) // 2] + b"\x00" * 4 + b[len(b) // 2 :]
    out["csv/empty.csv"] = b""
    out["csv/binary-garbage.csv"] = bytes(range(256)) * 4

    wire("wire-reading-9000mm.csv", lambda c: set_col(c, "w2", lambda v: 9000.0, rows={3}))
    wire("wire-reading-negative.csv", lambda c: set_col(c, "w1", lambda v: -v, rows={5}))

    def misspell_w3(csv):
        csv.header[csv.header.index("w3")] = "w_3"

    wire("wire-column-misspelled.csv", misspell_w3)

    def wire_only(csv):
        keep = [csv.header.index(c) for c in ("w1", "w2", "w3", "point")]
        csv.header = [csv.header[k] for k in keep]
        csv.rows = [[r[k] for k in keep] for r in csv.rows]

    wire("ok-wire-only-columns.csv", wire_only)
    wire(
        "wire-only-no-units.csv",
        lambda c: (wire_only(c), setattr(c, "comments", [])),
    )
    wire("wire-readings-in-metres-declared-mm.csv", lambda c: [
        set_col(c, w, lambda v: v / 1000) for w in ("w1", "w2", "w3")
    ])  # fmt: skip

    tg = seeds.targets.read_text()
    out["csv/targets-units-not-declared.csv"] = "\n".join(tg.splitlines()[1:]) + "\n"
    out["csv/targets-metres-declared-mm.csv"] = csv_variant(seeds.targets, xyz(lambda v: v / 1000))
    out["csv/targets-unreachable.csv"] = csv_variant(
        seeds.targets, lambda c: set_col(c, "x", lambda v: 1e5, rows={1})
    )

    # --- robot YAML (UR5 from the library, one defect each)
    ur5 = seeds.robot_ur5.read_text()

    def robot(name, text):
        out[f"robot/{name}"] = text

    robot("duplicate-key-a.yaml", ur5.replace("a: -425.0,", "a: -425.0, a: -999,"))
    robot(
        "unknown-key-limts.yaml",
        ur5.replace("- {name: q3, limits: [-360, 360]}", "- {name: q3, limts: [-360, 360]}"),
    )
    robot("unknown-top-level-key.yaml", ur5 + "tolerence: {length: 5}\n")
    robot("missing-joints.yaml", re.sub(r"(?ms)^joints:.*?(?=^axes:)", "", ur5))
    robot("joint-value-text.yaml", ur5.replace("a: -392.25", "a: 392.25mm"))
    robot("limits-reversed.yaml", ur5.replace("{name: q2, limits: [-360, 360]}",
                                              "{name: q2, limits: [360, -360]}"))  # fmt: skip
    robot("nan-value.yaml", ur5.replace("d: 94.65", "d: .nan"))
    robot("int-400-digits.yaml", ur5.replace("d: 82.3", "d: " + "9" * 400))
    robot("length-unit-unknown.yaml", ur5.replace("length_unit: mm", "length_unit: furlong"))
    robot("root-is-a-list.yaml", "- name: ur5\n- joints: []\n")
    robot("syntax-error.yaml", ur5.replace("- {name: q4, limits: [-360, 360]}", "- {name: q4, ["))
    laughs = ['&a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for d in range(1, 10):
        laughs.append(f"&a{d} [" + ", ".join([f"*a{d - 1}"] * 9) + "]")
    # the bomb sits in a key the reader accepts (notes), so only expansion can find it
    bomb = "notes: [" + ", ".join(laughs) + "]\n"
    robot("alias-bomb.yaml", re.sub(r"(?m)^notes: >-\n(?:  .*\n)+", lambda m: bomb, ur5))
    robot("deep-nesting.yaml", ur5 + "deep: " + "[" * 20000 + "]" * 20000 + "\n")
    out["robot/utf16.yaml"] = ur5.encode("utf-16")

    # --- rig YAML (paper-3wire)
    rig = seeds.rig_3wire.read_text()

    def rigf(name, text):
        out[f"rig/{name}"] = text

    rigf("duplicate-wire-name.yaml", rig.replace("- name: w2", "- name: w1"))
    rigf("range-reversed.yaml", rig.replace("range: [0.0, 5000.0]", "range: [5000.0, 0.0]"))
    rigf("unknown-wire-key.yaml", rig.replace("  pulley_radius: 15.0", "  puley_radius: 15.0", 1))
    rigf("side-invalid.yaml", rig.replace("side: +z", "side: up"))
    rigf(
        "anchor-two-values.yaml",
        rig.replace("anchor: [-1000.0, 0.0, 0.0]", "anchor: [-1000.0, 0.0]"),
    )
    rigf("axis-zero-vector.yaml", rig.replace("axis: [-1.0, 0.0, 0.0]", "axis: [0.0, 0.0, 0.0]"))
    rigf(
        "duplicate-key-placement.yaml",
        rig.replace("side: +z", "placement: [0, 0, 0, 0, 0, 0]\nside: +z"),
    )

    # --- result JSON (for report)
    res = seeds.result.read_text().replace(f"{seeds.folder}/", "")
    out["result/truncated.json"] = res[: len(res) // 2]
    out["result/wrong-format.json"] = res.replace('"wirecal-result/1"', '"wirecal-result/99"', 1)
    nan = re.sub(r'"value": [-0-9.e]+', '"value": NaN', res, count=1)
    out["result/nan-in-parameters.json"] = nan
    out["result/not-an-object.json"] = "[1, 2, 3]\n"

    for rel, data in out.items():
        path = BAD / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data if isinstance(data, bytes) else data.encode())
    print(f"wrote {len(out)} files under {BAD}")


if __name__ == "__main__":
    main()
