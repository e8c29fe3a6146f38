"""``python -m qnav``: the same as the ``qnav`` command."""

import sys

from qnav.cli.main import main

sys.exit(main())
