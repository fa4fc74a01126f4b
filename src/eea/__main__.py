"""``python -m eea``: the same as the ``eea`` command."""

import sys

from eea.cli import main

sys.exit(main())
