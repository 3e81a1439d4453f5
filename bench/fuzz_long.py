"""The parsers' property-based robustness tests, run long.

The test suite draws 200 cases per parser; this runs the same tests with many more
(default 5000, or the first argument), so a rare crash has a chance to show.

Run: ``.venv/bin/python bench/fuzz_long.py [EXAMPLES]``
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    examples = sys.argv[1] if len(sys.argv) > 1 else "5000"
    env = dict(os.environ, GAITSCOPE_FUZZ_EXAMPLES=examples)
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "-k", "fuzz", str(ROOT / "tests" / "io")], env=env, cwd=ROOT)
    print(f"fuzz tests with {examples} examples each: exit {proc.returncode}, "
          f"{time.perf_counter() - t0:.0f} s")
    return proc.returncode


if __name__ == "__main__":
    sys.exit(main())
