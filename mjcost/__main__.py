"""``python -m mjcost`` runs the command-line interface."""

import sys

from mjcost.cli import main

sys.exit(main())
