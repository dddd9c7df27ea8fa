import sys

from wirecal.cli._boot import main

sys.exit(main())
