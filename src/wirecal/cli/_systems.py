"""Which measurement system a command needs: one line when ``--rig`` names another kind.

``load_rig`` returns any measurement system (a wire rig, a point system, a ball-bar); the
commands that locate points or model pulleys need a wire rig and say so before any work,
e.g. ``locate needs a wire rig of 3+ wires; 'ballbar' (ballbar) has one reading``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from wirecal._errors import DataError

if TYPE_CHECKING:
    from wirecal.measurement import MeasurementSystem, WireRig


def _count(n: int, what: str) -> str:
    return f"one {what}" if n == 1 else f"{n} {what}s"


def require_wire_rig(
    system: MeasurementSystem, need: str, min_wires: int = 1, purpose: str = ""
) -> WireRig:
    """``system`` when it is a wire rig of at least ``min_wires`` wires, else a
    :class:`DataError` ``"{need} needs a wire rig … {purpose}; 'name' (kind) has …"``.

    ``need`` says who needs it (``locate``, ``plan --criterion sensitivity``), ``purpose``
    what for (``to locate the readings of data.csv``).
    """
    from wirecal.measurement import WireRig  # lazy: the command modules load without numpy

    if isinstance(system, WireRig) and system.n_wires >= min_wires:
        return system
    what = "a wire rig" if min_wires <= 1 else f"a wire rig of {min_wires}+ wires"
    has = (
        _count(system.n_wires, "wire")
        if isinstance(system, WireRig)
        else _count(system.n_readings, "reading")
    )
    why = f" {purpose}" if purpose else ""
    raise DataError(f"{need} needs {what}{why}; {system.name!r} ({system.kind}) has {has}")


__all__ = ["require_wire_rig"]
