"""`python -m jitterlab` is the `jitterlab` command."""

import sys

from jitterlab.cli import main

sys.exit(main())
