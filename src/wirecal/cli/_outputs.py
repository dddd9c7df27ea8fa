"""Output paths of a command, checked before any work is done (issue 13.6).

One rule for every command: an output is never one of the command's input files (``calibrate
X.csv -o X.csv`` would replace the measurements with a robot file), two outputs of one run
are never the same file, and each output's folder exists. Writing several files all or
nothing is :func:`wirecal.io.atomic_files`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from wirecal._errors import DataError

PathLike = str | os.PathLike[str]


def _same_file(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
    except OSError:
        pass
    return os.path.realpath(a) == os.path.realpath(b)


def check_outputs(
    outputs: Mapping[str, PathLike | None],
    inputs: Mapping[str, PathLike | None] | None = None,
) -> None:
    """Refuse outputs that would overwrite an input, or each other, or have no folder.

    Parameters
    ----------
    outputs : mapping option -> path, e.g. ``{"-o": out, "--json": res}``; None = not given
    inputs : mapping name -> path or built-in name, e.g. ``{"DATA": data, "ROBOT": robot}``;
        a name that is no file (a built-in robot) never matches

    Raises
    ------
    DataError
        One line naming the option, the path and the input it would overwrite.
    """
    given = [(opt, Path(p)) for opt, p in outputs.items() if p is not None and str(p) != ""]
    for k, (opt, path) in enumerate(given):
        folder = path.parent if str(path.parent) else Path(".")
        if not folder.is_dir():
            raise DataError(f"{opt} {path}: folder {folder} does not exist")
        if path.is_dir():
            raise DataError(f"{opt} {path}: is a folder; expected a file name")
        for name, spec in (inputs or {}).items():
            if spec is None or str(spec) == "":
                continue
            src = Path(spec)
            if src.is_file() and _same_file(path, src):
                raise DataError(
                    f"{opt} {path}: is the input file {name} ({src}); writing it would destroy "
                    "the input — choose another output path"
                )
        for other_opt, other in given[:k]:
            if _same_file(path, other):
                raise DataError(
                    f"{opt} {path}: is also the output of {other_opt}; give each output its "
                    "own path"
                )


__all__ = ["check_outputs"]
