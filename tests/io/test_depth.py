"""Depth PNG16 reading/writing and the seed-001 8-bit 3-channel depth encoding."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gaitscope.errors import InvalidInput
from gaitscope.io.depth import (
    decode_depth_rgb8,
    encode_depth_rgb8,
    read_depth_png,
    read_depth_raw,
    write_depth_png,
)
from tests.conftest import shared_file
from tests.fuzz import fuzz_settings, mutated, only_invalid_input

TUM = ("rgbd", "tum_fr1_rpy", "depth")
UVA = ("rgbd", "uva_person_turning", "data")


def _tum_files() -> list[Path]:
    return sorted(shared_file(*TUM).glob("*.png"))


def _uva_files() -> list[Path]:
    return sorted(shared_file(*UVA).glob("*_depth.png"))


def _synthetic_png(tmp: Path, h: int = 12, w: int = 16) -> bytes:
    raw = (np.arange(h * w, dtype=np.uint32).reshape(h, w) * 97 % 65536).astype(np.uint16)
    raw[0, :3] = 0
    ok, buf = cv2.imencode(".png", raw)
    assert ok
    return buf.tobytes()


# ------------------------------------------------------------------ real recordings


@pytest.mark.parametrize(("files", "scale", "lo_m", "hi_m"), [
    (_tum_files, 5000.0, 0.3, 10.0),
    (_uva_files, 1000.0, 0.3, 10.0),
])
def test_real_depth_matches_raw_opencv_read(files, scale, lo_m, hi_m):
    paths = files()
    assert len(paths) == 50
    for p in paths[::7]:
        truth = cv2.imread(str(p), cv2.IMREAD_UNCHANGED)
        raw = read_depth_raw(p)
        assert raw.dtype == np.uint16 and raw.shape == (480, 640)
        np.testing.assert_array_equal(raw, truth)
        depth = read_depth_png(p, scale=scale)
        assert depth.dtype == np.float64 and depth.shape == (480, 640)
        # NaN exactly where the sensor stored 0
        np.testing.assert_array_equal(np.isnan(depth), truth == 0)
        valid = depth[~np.isnan(depth)]
        assert lo_m < valid.min() and valid.max() < hi_m
        np.testing.assert_allclose(valid, truth[truth > 0] / scale, rtol=0, atol=1e-12)


def test_tum_invalid_fraction_is_about_22_percent():
    fractions = [np.isnan(read_depth_png(p, scale=5000)).mean() for p in _tum_files()[:5]]
    # README: ~22 % of pixels invalid; first frame measured 0.2178
    assert fractions[0] == pytest.approx(0.2178, abs=1e-3)
    assert all(0.1 < f < 0.35 for f in fractions)


@pytest.mark.parametrize(("files", "scale"), [(_tum_files, 5000.0), (_uva_files, 1000.0)])
def test_png16_round_trip_is_exact(tmp_path, files, scale):
    for p in files()[::10]:
        out = tmp_path / "d.png"
        write_depth_png(out, read_depth_png(p, scale=scale), scale=scale)
        np.testing.assert_array_equal(read_depth_raw(out), read_depth_raw(p))


@pytest.mark.parametrize("files", [_tum_files, _uva_files])
def test_rgb8_round_trip_on_real_frames_through_png(tmp_path, files):
    for p in files()[::10]:
        raw = read_depth_raw(p)
        enc = encode_depth_rgb8(raw)
        assert enc.shape == (480, 640, 3) and enc.dtype == np.uint8
        np.testing.assert_array_equal(decode_depth_rgb8(enc), raw)
        out = tmp_path / "enc.png"
        assert cv2.imwrite(str(out), enc)
        back = cv2.imread(str(out), cv2.IMREAD_UNCHANGED)
        np.testing.assert_array_equal(decode_depth_rgb8(back), raw)


# ------------------------------------------------------------------ encoding


def test_rgb8_round_trip_exact_for_all_65536_values(tmp_path):
    v = np.arange(65536, dtype=np.uint16).reshape(256, 256)
    enc = encode_depth_rgb8(v)
    np.testing.assert_array_equal(enc[..., 0], v >> 8)
    np.testing.assert_array_equal(enc[..., 1], v & 0xFF)
    np.testing.assert_array_equal(decode_depth_rgb8(enc), v)
    out = tmp_path / "all.png"
    assert cv2.imwrite(str(out), enc)
    np.testing.assert_array_equal(decode_depth_rgb8(cv2.imread(str(out), cv2.IMREAD_UNCHANGED)), v)


def test_rgb8_invalid_depth_is_black_and_check_byte_is_crc8():
    enc = encode_depth_rgb8(np.array([[0, 0x0100, 0x0001]], dtype=np.uint16))
    assert enc[0, 0].tolist() == [0, 0, 0]
    # CRC-8/ATM (poly 0x07, init 0) of bytes (0x01, 0x00) is 0x15 and of (0x00, 0x01) 0x07
    assert enc[0, 1, 2] == 0x15 and enc[0, 2, 2] == 0x07


@pytest.mark.parametrize("channel", [0, 1, 2])
def test_rgb8_check_byte_detects_every_single_channel_corruption(channel):
    rng = np.random.default_rng(channel)
    v = np.arange(65536, dtype=np.uint16).reshape(256, 256)
    enc = encode_depth_rgb8(v)
    enc[..., channel] ^= rng.integers(1, 256, size=v.shape, dtype=np.uint8)
    with pytest.raises(InvalidInput, match="65536 of 65536 pixels fail the check byte"):
        decode_depth_rgb8(enc)
    assert not decode_depth_rgb8(enc, strict=False).any()


def test_rgb8_lossy_jpeg_is_detected_not_silently_decoded():
    rng = np.random.default_rng(1)
    raw = rng.integers(500, 5000, size=(48, 64), dtype=np.uint16)
    ok, buf = cv2.imencode(".jpg", encode_depth_rgb8(raw), [cv2.IMWRITE_JPEG_QUALITY, 90])
    back = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    with pytest.raises(InvalidInput, match="check byte"):
        decode_depth_rgb8(back)
    # 8 check bits cannot catch everything: a pixel whose three channels all change
    # passes by chance with probability 1/256, so ~0.4 % of the damaged pixels slip by
    lenient = decode_depth_rgb8(back, strict=False)
    damaged = lenient != raw
    assert (lenient[damaged] == 0).mean() > 0.98


def test_rgb8_rejects_bad_inputs():
    with pytest.raises(InvalidInput, match="dtype float64"):
        encode_depth_rgb8(np.zeros((2, 2)))
    with pytest.raises(InvalidInput, match=r"\[0, 65535\]"):
        encode_depth_rgb8(np.array([[70000]]))
    np.testing.assert_array_equal(decode_depth_rgb8(encode_depth_rgb8(np.array([[7, 9]]))),
                                  [[7, 9]])
    with pytest.raises(InvalidInput, match=r"\(H, W, 3\) uint8"):
        decode_depth_rgb8(np.zeros((2, 2, 4), np.uint8))
    with pytest.raises(InvalidInput, match=r"\(H, W, 3\) uint8"):
        decode_depth_rgb8(np.zeros((2, 2, 3), np.uint16))


# ------------------------------------------------------------------ PNG16 errors


def test_png_that_is_not_16_bit_single_channel_says_what_it_found(tmp_path):
    p = tmp_path / "color.png"
    assert cv2.imwrite(str(p), np.zeros((5, 7, 3), np.uint8))
    with pytest.raises(InvalidInput, match="found a 8-bit 3-channel image of 7×5") as e:
        read_depth_raw(p)
    assert str(p) in str(e.value)
    p8 = tmp_path / "gray8.png"
    assert cv2.imwrite(str(p8), np.zeros((5, 7), np.uint8))
    with pytest.raises(InvalidInput, match="8-bit 1-channel"):
        read_depth_png(p8)


def test_not_a_png_and_missing_file(tmp_path):
    p = tmp_path / "depth.png"
    ok, buf = cv2.imencode(".tiff", np.zeros((4, 4), np.uint16))
    p.write_bytes(buf.tobytes())
    with pytest.raises(InvalidInput, match="not a PNG"):
        read_depth_raw(p)
    with pytest.raises(InvalidInput, match="does not exist"):
        read_depth_raw(tmp_path / "nope.png")
    truncated = tmp_path / "cut.png"
    truncated.write_bytes(_synthetic_png(tmp_path)[:60])
    with pytest.raises(InvalidInput, match="corrupt or truncated") as e:
        read_depth_raw(truncated)
    assert str(truncated) in str(e.value)


def test_write_depth_png_values_and_scale(tmp_path):
    d = np.array([[np.nan, 0.5, 1.2345], [65.534, 0.0, 3.0]])
    p = tmp_path / "d.png"
    write_depth_png(p, d)
    np.testing.assert_array_equal(read_depth_raw(p), [[0, 500, 1234], [65534, 0, 3000]])
    back = read_depth_png(p)
    assert np.isnan(back[0, 0]) and np.isnan(back[1, 1]) and back[1, 0] == 65.534
    assert back[0, 2] == pytest.approx(1.234, abs=1e-12)
    write_depth_png(p, np.full((2, 2), 2.0), scale=5000)
    np.testing.assert_array_equal(read_depth_raw(p), np.full((2, 2), 10000))


@pytest.mark.parametrize(("depth", "match"), [
    (np.array([[65.535]]), "outside"),            # 65535: "no measurement"
    (np.array([[-0.01]]), "outside"),
    (np.array([[np.inf]]), "infinite"),
    (np.zeros((2, 2, 2)), "shape"),
    (np.zeros((0, 3)), "shape"),
])
def test_write_depth_png_rejects_without_writing(tmp_path, depth, match):
    p = tmp_path / "d.png"
    with pytest.raises(InvalidInput, match=match):
        write_depth_png(p, depth)
    assert list(tmp_path.iterdir()) == []


def test_bad_scale_is_rejected(tmp_path):
    with pytest.raises(InvalidInput, match="scale"):
        read_depth_png(tmp_path / "x.png", scale=0)
    with pytest.raises(InvalidInput, match="scale"):
        write_depth_png(tmp_path / "x.png", np.ones((2, 2)), scale=float("nan"))


# ------------------------------------------------------------------ robustness


@fuzz_settings
@given(data=st.data())
def test_fuzz_mutated_png_only_invalid_input(tmp_path, data):
    valid = _synthetic_png(tmp_path)
    only_invalid_input(read_depth_png, data.draw(mutated(valid)), ".png")


@fuzz_settings
@given(blob=st.binary(max_size=512), signed=st.booleans())
def test_fuzz_random_bytes_only_invalid_input(blob, signed):
    only_invalid_input(read_depth_raw, (b"\x89PNG\r\n\x1a\n" if signed else b"") + blob, ".png")


def test_opencv_png_decoder_survives_garbage_in_a_subprocess(tmp_path):
    """A native crash must not be possible: decode 400 damaged PNGs in a child process."""
    valid = tmp_path / "valid.png"
    valid.write_bytes(_synthetic_png(tmp_path, 40, 50))
    script = textwrap.dedent(f"""
        import numpy as np
        from pathlib import Path
        from gaitscope.errors import InvalidInput
        from gaitscope.io.depth import read_depth_raw
        rng = np.random.default_rng(0)
        good = np.frombuffer(Path({str(valid)!r}).read_bytes(), np.uint8)
        out = Path({str(tmp_path)!r}) / "bad.png"
        n_err = 0
        for i in range(400):
            b = good.copy()
            idx = rng.integers(0, b.size, size=rng.integers(1, 20))
            b[idx] = rng.integers(0, 256, size=idx.size)
            if i % 4 == 0:
                b = b[: rng.integers(8, b.size)]
            out.write_bytes(b.tobytes())
            try:
                read_depth_raw(out)
            except InvalidInput:
                n_err += 1
        print("done", n_err)
    """)
    res = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=120, cwd=Path(__file__).resolve().parents[2])
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.startswith("done")
    assert int(res.stdout.split()[1]) > 100  # most damaged files are rejected


def test_a_tum_frame_read_at_the_millimetre_scale_is_questioned():
    """TUM stores 5000 units per metre: read as millimetres its far wall lies at 16.6 m,
    beyond any RGB-D camera, and the summary asks for the scale; at 5000 it does not."""
    from gaitscope.summary import summarize

    path = _tum_files()[0]
    rows = dict(summarize(read_depth_png(path)))
    assert "depth scale" in rows.get("check", "")
    rows = dict(summarize(read_depth_png(path, scale=5000.0)))
    assert "check" not in rows and rows["depth"].startswith("0.730")


def test_kinect_invalid_code_65535_is_no_measurement(tmp_path):
    """Kinect drivers write 65535 where there is no depth: not a wall at 65.5 m."""
    import cv2

    raw = np.array([[0, 1000, 65535], [2500, 65535, 65534]], np.uint16)
    cv2.imwrite(str(tmp_path / "k.png"), raw)
    d = read_depth_png(tmp_path / "k.png")
    assert np.isnan(d[[0, 0, 1], [0, 2, 1]]).all()
    np.testing.assert_allclose(d[[0, 1, 1], [1, 0, 2]], [1.0, 2.5, 65.534])
