"""Run every benchmark in bench/ in turn (``make bench``)."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SCRIPTS = ("io_speed.py", "pig_vs_vicon.py", "events_vs_vicon.py", "analysis_twin.py",
           "twin.py", "stereo_twin.py", "triangulation_speed.py", "fuzz_long.py")

if __name__ == "__main__":
    status = 0
    for script in SCRIPTS:
        print(f"\n=== {script} ===", flush=True)
        sys.argv = [script]
        try:
            runpy.run_path(str(HERE / script), run_name="__main__")
        except SystemExit as exc:
            status = status or int(exc.code or 0)
    sys.exit(status)
