"""``python -m mjcost`` runs the command-line interface."""

import sys

from mjcost.app.cli import main

sys.exit(main())
