"""``python -m wirecal``: the command line (as the ``wirecal`` console script)."""

import sys

from wirecal.cli._boot import main

sys.exit(main())
