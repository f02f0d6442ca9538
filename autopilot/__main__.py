"""`python -m autopilot` = the `autopilot` command."""
import sys

from autopilot.cli import main

sys.exit(main())
