"""Run the glintview command line in a subprocess (its own GL context), as a user would."""

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def glintview(*args, cwd=None, timeout=120):
    return subprocess.run([sys.executable, "-m", "glintview", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd or REPO, timeout=timeout)
