"""``python -m sb3_fog``: the ``sb3-fog`` command line (:mod:`sb3_fog.experiments.cli`)."""

import sys

from sb3_fog.experiments.cli import main

if __name__ == "__main__":
    sys.exit(main())
