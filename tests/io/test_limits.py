"""Files that declare more than a laboratory ever records are refused from their headers,
in milliseconds and without the memory they declare."""

from __future__ import annotations

import json
import resource
import struct
import time
import zlib

import numpy as np
import pytest

from gaitscope import io
from gaitscope.errors import InvalidInput
from gaitscope.io import limits


def _png(width: int, height: int) -> bytes:
    """A PNG header declaring ``width × height`` 16-bit grey pixels, then a tiny IDAT."""
    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(
            ">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", width, height, 16, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
            + chunk(b"IDAT", zlib.compress(b"\x00" * 1000)) + chunk(b"IEND", b""))


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def test_a_png_declaring_20000_by_20000_pixels_is_refused_from_its_header(tmp_path):
    path = tmp_path / "0001.png"
    path.write_bytes(_png(20000, 20000))
    before, t0 = _peak_mb(), time.perf_counter()
    with pytest.raises(InvalidInput, match="declares 20000 × 20000 pixels") as e:
        io.read_depth_png(path)
    assert e.value.source == str(path)
    assert time.perf_counter() - t0 < 2.0 and _peak_mb() - before < 100
    with pytest.raises(InvalidInput, match="20000 × 20000"):
        io.read_frames(tmp_path, gray=True)


def test_an_archive_declaring_a_huge_array_is_refused_from_its_header(tmp_path):
    """A valid ``.npy`` header for (4, 10⁶, 500, 2) float64 (32 GB) and no data."""
    import zipfile

    header = {"descr": "<f8", "fortran_order": False, "shape": (4, 1_000_000, 500, 2)}
    buf = np.lib.format.magic(1, 0)
    text = repr(header).encode("latin1")
    text += b" " * (63 - (len(buf) + 2 + len(text)) % 64) + b"\n"
    path = tmp_path / "tracks.npz"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("xy.npy", buf + struct.pack("<H", len(text)) + text + b"\0" * 64)
    before = _peak_mb()
    with pytest.raises(InvalidInput, match=r"declares a 4 × 1000000 × 500 × 2 array") as e:
        io.read_tracks(path)
    assert e.value.field == "xy" and _peak_mb() - before < 100


def test_a_frame_listing_a_thousand_people_is_refused(tmp_path, monkeypatch):
    folder = tmp_path / "cam0"
    folder.mkdir()
    person = {"person_id": [-1], "pose_keypoints_2d": [0.0] * 75}
    (folder / "f_000000000000_keypoints.json").write_text(
        json.dumps({"version": 1.3, "people": [person] * 1000}))
    with pytest.raises(InvalidInput, match="lists 1000 people"):
        io.read_openpose(folder, rate_hz=30.0)
    monkeypatch.setattr(limits, "MAX_PEOPLE_PER_FRAME", 2000)     # the limit is a setting
    assert io.read_openpose(folder, rate_hz=30.0, model="BODY_25").n_frames == 1


def test_a_twin_cohort_of_ten_million_is_refused_before_any_job():
    from gaitscope.batch.jobs import twin_jobs

    with pytest.raises(InvalidInput, match=r"10000000 subjects .* \(at most 100000 trials"):
        twin_jobs(10_000_000)
    assert len(twin_jobs(3)) == 3


def test_a_depth_frame_of_another_size_names_the_frame(tmp_path):
    import cv2

    for sub in ("rgb", "depth"):
        (tmp_path / sub).mkdir()
    for k in range(3):
        cv2.imwrite(str(tmp_path / "rgb" / f"{k:04d}.png"), np.zeros((48, 64, 3), np.uint8))
        shape = (48, 64) if k != 1 else (40, 50)
        io.write_depth_png(tmp_path / "depth" / f"{k:04d}.png", np.ones(shape))
    with pytest.raises(InvalidInput, match="is 50×40, the colour frames 64×48") as e:
        io.read_rgbd_frames(tmp_path / "rgb", tmp_path / "depth")
    assert e.value.source.endswith("0001.png")
