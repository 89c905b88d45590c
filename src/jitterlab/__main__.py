"""``python -m jitterlab`` runs the command line."""

import sys

from jitterlab.cli import main

sys.exit(main())
