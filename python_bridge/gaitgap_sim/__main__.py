"""Entry point: `python -m gaitgap_sim <segment name> <policy process pid>` (started by the gaitgap binary)."""

import sys

from .sim import main

if len(sys.argv) != 3 or not sys.argv[2].isdigit():
    print("usage: python -m gaitgap_sim SEGMENT_NAME PARENT_PID (started by `gaitgap`, not by hand)", file=sys.stderr)
    sys.exit(64)
sys.exit(main(sys.argv[1], int(sys.argv[2])))
