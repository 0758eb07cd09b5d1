"""``python -m stewart``: the command line (see :mod:`stewart.cli`)."""

import sys

from stewart.cli import main

sys.exit(main())
