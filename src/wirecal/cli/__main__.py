import sys

from wirecal.cli._app import main

sys.exit(main())
