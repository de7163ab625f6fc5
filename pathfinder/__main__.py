import sys

from pathfinder.cli import main

sys.exit(main())
