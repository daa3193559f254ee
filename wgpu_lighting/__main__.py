"""``python -m wgpu_lighting``: the same command as ``wgpu-lighting``."""

import sys

from .apps.cli import main

if __name__ == "__main__":
    sys.exit(main())
