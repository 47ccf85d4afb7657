"""``python -m tgaco_jax.tune --config FILE [--out DIR] ...``: the same as ``tgaco tune``."""

import sys

from tgaco_jax.cli import main

if __name__ == "__main__":
    sys.exit(main(["tune", *sys.argv[1:]]))
