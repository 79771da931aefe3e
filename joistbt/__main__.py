"""``python -m joistbt`` is the ``joistbt`` command."""

import sys

from joistbt.cli import main

sys.exit(main())
