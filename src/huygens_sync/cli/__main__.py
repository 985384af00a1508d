"""``python -m huygens_sync.cli``."""

import sys

from . import main

sys.exit(main())
