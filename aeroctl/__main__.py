"""``python -m aeroctl`` runs the command line."""

import sys

from aeroctl.cli import main

sys.exit(main())
