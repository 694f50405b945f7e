"""``python -m sailnmpc ...``: the ``sailnmpc`` command line (:func:`sailnmpc.cli.main`)."""

from __future__ import annotations

import sys

from sailnmpc.cli import main

if __name__ == "__main__":
    sys.exit(main())
