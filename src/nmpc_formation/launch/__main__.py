"""``python -m nmpc_formation.launch [OPTIONS]``: the launcher of scripts/run_formation.sh (``run.main``)."""

from __future__ import annotations

import sys

from .run import main

if __name__ == "__main__":
    sys.exit(main())
