"""``python -m underactuated_os`` runs the ``uos`` command line."""

import sys

from .cli.main import main

sys.exit(main())
