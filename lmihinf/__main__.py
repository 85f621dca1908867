"""``python -m lmihinf`` is the ``lmihinf`` console script."""

import sys

from .cli import console_main

sys.exit(console_main())
