import sys

from pathfinder.cli import entry

sys.exit(entry())
