"""Entry point: `python -m gaitgap_view [--save OUT.rrd] [--recover] FILE.mcap ...` (started by `gaitgap view`)."""

import sys

from .convert import main

sys.exit(main(sys.argv[1:]))
