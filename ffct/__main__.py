"""``python -m ffct``: the ``ffct`` command (see :mod:`ffct.cli`)."""

import sys

from ffct.cli import main

if __name__ == "__main__":
    sys.exit(main())
