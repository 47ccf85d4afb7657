"""``python -m tgaco_jax.cli``: the same as the ``tgaco`` console script."""

import sys

from . import main

sys.exit(main())
