"""``python -m gcs_planner`` runs the command line."""

import sys

from .cli import console_main

sys.exit(console_main())
