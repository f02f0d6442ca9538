"""`python -m simbridge` = the `simbridge` command."""
import sys

from simbridge.cli import main

sys.exit(main())
