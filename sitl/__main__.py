"""`python -m sitl` = the `sitl` command."""
import sys

from sitl.launcher import main

sys.exit(main())
