"""python -m rodbreak: the rodbreak command."""

import sys

from .cli import main

sys.exit(main())
