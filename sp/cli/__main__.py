"""``python -m sp.cli``: the ``sp`` command."""

import sys

from . import main

sys.exit(main())
