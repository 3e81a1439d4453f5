"""Read/write speed of gaitscope's file formats against peers measured in the same run.

Peers:
- C3D: ezc3d read directly (the native reader gaitscope wraps; the ratio is the cost
  of gaitscope's header check, process isolation and conversion to containers) and
  the pure-Python ``c3d`` package (as used by several gait tools), when installed.
- TRC: ``pandas.read_csv`` with the header skipped, the way Pose2Sim reads TRC files,
  when pandas is installed.

Run: ``.venv/bin/python bench/io_speed.py`` (``pip install pandas c3d`` for the peers).
Prints median times over repeats and the ratio peer / gaitscope (> 1: gaitscope faster).
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from gaitscope import io
from gaitscope.sim import walk

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "data"


def timed(fn, repeats: int = 7) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def row(name: str, ours: float, peer: float | None, peer_name: str) -> None:
    if peer is None:
        print(f"{name:<44} gaitscope {ours * 1e3:8.1f} ms   ({peer_name}: not installed)")
    else:
        print(f"{name:<44} gaitscope {ours * 1e3:8.1f} ms   {peer_name} {peer * 1e3:8.1f} ms"
              f"   ratio {peer / ours:5.2f}")


def c3d_peers(path: Path) -> None:
    import ezc3d

    ours = timed(lambda: io.read(path))
    ours_inproc = timed(lambda: io.read(path, isolate=False))
    raw = timed(lambda: ezc3d.c3d(str(path)))
    row(f"read C3D {path.name}", ours, raw, "ezc3d raw")
    row(f"read C3D {path.name} (isolate=False)", ours_inproc, raw, "ezc3d raw")
    try:
        import c3d as pyc3d
    except ImportError:
        row(f"read C3D {path.name}", ours, None, "c3d pkg")
        return

    def read_pyc3d():
        with open(path, "rb") as f:
            r = pyc3d.Reader(f)
            np.array([p for _, p, _ in r.read_frames()])
    try:
        row(f"read C3D {path.name}", ours, timed(read_pyc3d, 3), "c3d pkg")
    except Exception as exc:  # the c3d package fails on some real files
        print(f"{'read C3D ' + path.name:<44} c3d pkg failed: {type(exc).__name__}: {exc}")


def trc_peer(path: Path) -> None:
    ours = timed(lambda: io.read(path))
    try:
        import pandas as pd
    except ImportError:
        row(f"read TRC {path.name}", ours, None, "pandas")
        return
    peer = timed(lambda: pd.read_csv(path, sep="\t", skiprows=4, header=None).to_numpy())
    row(f"read TRC {path.name}", ours, peer, "pandas (Pose2Sim)")


def main() -> int:
    print(f"gaitscope io speed (python {sys.version.split()[0]})")
    with tempfile.TemporaryDirectory() as tmp:
        # 10 001 frames × 23 points; a C3D EVENT group holds at most 255 events
        long = walk(duration_s=100.0, rate_hz=100.0).replace(events=None)
        for ext in ("c3d", "trc", "csv"):
            p = Path(tmp) / f"long.{ext}"
            obj = long if ext == "c3d" else long.motion
            w = timed(lambda p=p, obj=obj: io.write(p, obj), 3)
            r = timed(lambda p=p: io.read(p), 3)
            print(f"{'synthetic 10k frames × 23 pts ' + ext:<44} write {w * 1e3:8.1f} ms   "
                  f"read {r * 1e3:8.1f} ms   ({p.stat().st_size / 1e6:.1f} MB)")
        c3d_peers(Path(tmp) / "long.c3d")
        trc_peer(Path(tmp) / "long.trc")
    if SHARED.is_dir():
        for p in sorted((SHARED / "c3d").rglob("*.c3d")):
            c3d_peers(p)
        for p in sorted((SHARED / "opensim").glob("*.trc")):
            trc_peer(p)
    else:
        print(f"(real files not found at {SHARED}; synthetic only)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
