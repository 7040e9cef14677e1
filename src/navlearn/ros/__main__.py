"""`python -m navlearn.ros navigate|sim ...`: the same as `navlearn ros navigate|sim ...`."""

import sys

from navlearn.cli.entry import main

raise SystemExit(main(["ros", *sys.argv[1:]]))
