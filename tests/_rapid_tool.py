"""Whether the external RAPID checker runs here (`python -m rapidchecker`), for the tests
of the RAPID the planner writes (a test tool: never imported, run as a program)."""

import functools
import subprocess
import sys


@functools.cache
def rapidchecker_runs() -> bool:
    try:
        r = subprocess.run([sys.executable, "-m", "rapidchecker", "--help"],
                           capture_output=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0
