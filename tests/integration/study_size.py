"""How many seeds the Monte-Carlo must-shows of tests/integration run (README "Testing").

The default run sizes each seed count to the full run's budget (issue 17: the README's test
command ≤ 150 s on a quiet 2-core machine), with the acceptance rule derived for that count
in the test's docstring. ``WIRECAL_STUDY=full`` runs every must-show at its full power (the
counts the claims were measured with); the older per-test variable
``WIRECAL_SELECTION_SEEDS=N`` still sets the selection study's count.
"""

from __future__ import annotations

import os

#: ``WIRECAL_STUDY=full``: every Monte-Carlo must-show at its full seed count
FULL = os.environ.get("WIRECAL_STUDY", "").strip().lower() == "full"


def seeds(default: int, full: int) -> int:
    """The seed count of a must-show: ``full`` under ``WIRECAL_STUDY=full``, else ``default``."""
    return full if FULL else default
