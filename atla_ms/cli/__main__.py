"""``python -m atla_ms.cli``: the ``atla-ms`` command."""

import sys

from atla_ms.cli import main

sys.exit(main())
