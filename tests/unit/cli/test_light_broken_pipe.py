"""``wirecal --help | head -1``: the reader closing the pipe ends the light path quietly
(exit 1, nothing on stderr), as the typer path does, never with a traceback."""

from __future__ import annotations

import os
import subprocess
import sys


def test_help_into_a_closed_pipe_ends_without_a_traceback():
    r, w = os.pipe()
    os.close(r)  # the reader is gone before the first write: EPIPE at once
    try:
        proc = subprocess.run(
            [sys.executable, "-m", "wirecal", "--help"],
            stdout=w,
            stderr=subprocess.PIPE,
            text=True,
            timeout=60,
        )
    finally:
        os.close(w)
    assert "Traceback" not in proc.stderr and proc.stderr == ""
    assert proc.returncode == 1
