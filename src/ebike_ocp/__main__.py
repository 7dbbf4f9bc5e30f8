"""python -m ebike_ocp: the command line."""

import sys

from ebike_ocp.cli import main

sys.exit(main())
