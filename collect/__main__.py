"""`python -m collect` == the `collect` console script."""

import sys

from collect.cli import main

if __name__ == "__main__":
    sys.exit(main())
