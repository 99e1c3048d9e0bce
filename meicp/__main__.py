"""``python -m meicp``: the same command as ``meicp`` (for environments without the script)."""
import sys

from ._cli import main

sys.exit(main())
