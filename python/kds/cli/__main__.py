"""``python -m kds.cli``: the same command line as ``python -m kds``."""

import sys

from kds.cli import main

if __name__ == "__main__":  # not when a tool (Sphinx, pydoc) imports the module
    sys.exit(main())
