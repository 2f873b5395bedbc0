"""``python -m cablelift`` is the ``cablelift`` command."""

import sys

from cablelift.cli import main

sys.exit(main())
