"""``python -m kds``: the command line."""

import sys

from kds.cli import main

sys.exit(main())
