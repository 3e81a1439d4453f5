"""Procedural colour textures for the twin's room: painted walls with posters, a tiled floor.

Every texture is a BGR ``uint8`` image drawn with OpenCV from an explicit
:class:`numpy.random.Generator`, so a seed gives the same room every time.  They are
made for feature trackers: posters, tile joints and speckles give ORB corners
everywhere, at every scale of a 640×480 view from 1–6 m.  A light blur (σ ≈ 0.8 texel)
keeps the bilinear look-up of the renderer from aliasing at a distance.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["wall_texture", "floor_texture", "ceiling_texture", "furniture_texture"]

_LETTERS = np.array(list("ABCDEFGHJKLMNPRSTUVWXYZ0123456789"))


def _mottled(rng: np.random.Generator, h_px: int, w_px: int, base_bgr: np.ndarray,
             amplitude: float, cell_px: int) -> np.ndarray:
    """A base colour with smooth low-frequency variation, float ``(h, w, 3)``."""
    small = rng.standard_normal((max(h_px // cell_px, 2), max(w_px // cell_px, 2), 1))
    smooth = cv2.resize(small, (w_px, h_px), interpolation=cv2.INTER_CUBIC)[..., None]
    return np.asarray(base_bgr, float) + amplitude * smooth


def _colour(rng: np.random.Generator, lo: int = 20, hi: int = 235) -> tuple[int, int, int]:
    return tuple(int(c) for c in rng.integers(lo, hi, 3))


def _picture(rng: np.random.Generator, h_px: int, w_px: int) -> np.ndarray:
    """A poster: a coloured ground with random shapes and a line of letters."""
    img = np.empty((h_px, w_px, 3), np.uint8)
    img[:] = _colour(rng, 60, 250)
    size = min(h_px, w_px)
    for _ in range(int(rng.integers(8, 18))):
        kind = rng.integers(0, 4)
        c = _colour(rng)
        x, y = int(rng.integers(0, w_px)), int(rng.integers(0, h_px))
        s = int(rng.integers(max(size // 12, 2), max(size // 3, 3)))
        if kind == 0:
            cv2.rectangle(img, (x, y), (x + s, y + int(s * rng.uniform(0.4, 1.6))), c, -1)
        elif kind == 1:
            cv2.circle(img, (x, y), s // 2, c, -1, cv2.LINE_AA)
        elif kind == 2:
            pts = rng.integers(0, [w_px, h_px], (3, 2)).astype(np.int32)
            cv2.fillPoly(img, [pts], c, cv2.LINE_AA)
        else:
            cv2.line(img, (x, y), (int(rng.integers(0, w_px)), int(rng.integers(0, h_px))), c,
                     max(size // 40, 1), cv2.LINE_AA)
    text = "".join(rng.choice(_LETTERS, int(rng.integers(3, 7))))
    scale = max(w_px / (28.0 * len(text)), 0.3)
    cv2.putText(img, text, (max(w_px // 12, 1), h_px - max(h_px // 10, 2)),
                cv2.FONT_HERSHEY_SIMPLEX, scale, _colour(rng, 0, 80),
                max(int(scale * 2), 1), cv2.LINE_AA)
    border = max(size // 25, 2)
    cv2.rectangle(img, (0, 0), (w_px - 1, h_px - 1), _colour(rng, 0, 90), border)
    return img


def _finish(img: np.ndarray) -> np.ndarray:
    out = cv2.GaussianBlur(np.clip(img, 0, 255).astype(np.uint8), (0, 0), 0.8)
    out.setflags(write=False)
    return out


def wall_texture(rng: np.random.Generator, w_px: int, h_px: int, px_per_m: float,
                 base_bgr: tuple[int, int, int]) -> np.ndarray:
    """A painted wall: mottled paint, a skirting board, posters, switches and marks.

    Parameters
    ----------
    rng
        Source of every random choice.
    w_px, h_px
        Texture size; row 0 is the top of the wall (the ceiling edge).
    px_per_m
        Texels per metre (sizes of the drawn items are in metres).
    base_bgr
        Paint colour.

    Returns
    -------
    numpy.ndarray
        ``(h_px, w_px, 3)`` ``uint8`` BGR, read-only.
    """
    img = _mottled(rng, h_px, w_px, np.asarray(base_bgr), 12.0, max(int(0.3 * px_per_m), 2))
    m = px_per_m
    # speckle of small marks (fine-scale corners everywhere)
    n_marks = int(w_px * h_px / (0.04 * m * m))
    xs, ys = rng.integers(0, w_px, n_marks), rng.integers(0, h_px, n_marks)
    shade = rng.uniform(-70, 70, n_marks)
    rad = rng.integers(1, max(int(0.012 * m), 2), n_marks)
    for x, y, s, r in zip(xs, ys, shade, rad, strict=True):
        cv2.circle(img, (int(x), int(y)), int(r), tuple(float(v + s) for v in base_bgr), -1)
    # skirting board, 10 cm
    skirt = int(0.10 * m)
    img[h_px - skirt:] = np.asarray(_colour(rng, 30, 200), float)
    # posters, frames and shelves at 0.6–2.1 m above the floor
    height_m = h_px / m
    for _ in range(int(w_px / m * 1.6) + 2):
        pw, ph = rng.uniform(0.25, 1.0), rng.uniform(0.25, 0.9)
        x0 = rng.uniform(0, max(w_px / m - pw, 0.01))
        z_hi = height_m - 0.15
        z_top = rng.uniform(min(0.6 + ph, z_hi), z_hi)
        r0, c0 = int((height_m - z_top) * m), int(x0 * m)
        hh, ww = int(ph * m), int(pw * m)
        r1, c1 = min(r0 + hh, h_px - skirt), min(c0 + ww, w_px)
        if r1 - r0 > 4 and c1 - c0 > 4:
            img[r0:r1, c0:c1] = _picture(rng, r1 - r0, c1 - c0)
    # low objects against the wall (baskets, boxes, plants) between the skirting and 0.6 m
    for _ in range(int(w_px / m * 1.2) + 1):
        pw, ph = rng.uniform(0.15, 0.6), rng.uniform(0.15, 0.45)
        c0 = int(rng.uniform(0, max(w_px / m - pw, 0.01)) * m)
        r1 = h_px - skirt - int(rng.uniform(0.0, 0.1) * m)
        r0 = max(r1 - int(ph * m), 0)
        c1 = min(c0 + int(pw * m), w_px)
        if r1 - r0 > 4 and c1 - c0 > 4:
            img[r0:r1, c0:c1] = _picture(rng, r1 - r0, c1 - c0)
    # light switches and sockets
    for _ in range(int(w_px / m) + 1):
        c0 = int(rng.uniform(0.1, max(w_px / m - 0.2, 0.11)) * m)
        r0 = int((height_m - rng.choice([0.3, 1.1])) * m)
        s = int(0.08 * m)
        cv2.rectangle(img, (c0, r0), (c0 + s, r0 + s), (235, 235, 235), -1)
        cv2.rectangle(img, (c0 + s // 3, r0 + s // 4), (c0 + 2 * s // 3, r0 + 3 * s // 4),
                      (90, 90, 90), -1)
    return _finish(img)


def floor_texture(rng: np.random.Generator, w_px: int, h_px: int, px_per_m: float,
                  tile_m: float = 0.4) -> np.ndarray:
    """A tiled floor: tiles of varied tone with grains, dark joints and a patterned rug.

    Parameters
    ----------
    rng
        Source of every random choice.
    w_px, h_px
        Texture size.
    px_per_m
        Texels per metre.
    tile_m
        Tile edge length.

    Returns
    -------
    numpy.ndarray
        ``(h_px, w_px, 3)`` ``uint8`` BGR, read-only.
    """
    m = px_per_m
    base = np.asarray(_colour(rng, 110, 190), float)
    img = _mottled(rng, h_px, w_px, base, 8.0, max(int(0.5 * m), 2))
    t = max(int(round(tile_m * m)), 4)
    for r0 in range(0, h_px, t):
        for c0 in range(0, w_px, t):
            img[r0:r0 + t, c0:c0 + t] += rng.uniform(-30, 30)
    # grains: small dark and light dots, some elongated
    n = int(w_px * h_px / (0.02 * m * m))
    canvas = img
    xs, ys = rng.integers(0, w_px, n), rng.integers(0, h_px, n)
    dv = rng.uniform(-90, 70, n)
    rad = rng.integers(1, max(int(0.01 * m), 2), n)
    for x, y, d, r in zip(xs, ys, dv, rad, strict=True):
        cv2.circle(canvas, (int(x), int(y)), int(r), tuple(float(b + d) for b in base), -1)
    joint = max(int(0.006 * m), 1)
    dark = tuple(float(v) for v in base * 0.35)
    for r0 in range(0, h_px, t):
        cv2.line(canvas, (0, r0), (w_px - 1, r0), dark, joint)
    for c0 in range(0, w_px, t):
        cv2.line(canvas, (c0, 0), (c0, h_px - 1), dark, joint)
    # a rug with a pattern of its own
    rw, rh = int(rng.uniform(1.2, 2.0) * m), int(rng.uniform(0.8, 1.4) * m)
    r0, c0 = int(rng.uniform(0.1, 0.5) * h_px), int(rng.uniform(0.1, 0.5) * w_px)
    rug = _picture(rng, min(rh, h_px - r0), min(rw, w_px - c0)).astype(float)
    canvas[r0:r0 + rug.shape[0], c0:c0 + rug.shape[1]] = rug
    return _finish(canvas)


def ceiling_texture(rng: np.random.Generator, w_px: int, h_px: int,
                    px_per_m: float) -> np.ndarray:
    """An off-white ceiling with light panels and a few vents, ``(h_px, w_px, 3)`` uint8."""
    m = px_per_m
    img = _mottled(rng, h_px, w_px, np.array([225.0, 228.0, 230.0]), 6.0,
                   max(int(0.5 * m), 2))
    for _ in range(6):
        c0 = int(rng.uniform(0, max(w_px - 0.6 * m, 1)))
        r0 = int(rng.uniform(0, max(h_px - 0.6 * m, 1)))
        s = int(0.6 * m)
        cv2.rectangle(img, (c0, r0), (c0 + s, r0 + s), (250, 250, 250), -1)
        cv2.rectangle(img, (c0, r0), (c0 + s, r0 + s), (150, 150, 150), max(int(0.02 * m), 1))
    return _finish(img)


def furniture_texture(rng: np.random.Generator, w_px: int, h_px: int,
                      px_per_m: float) -> np.ndarray:
    """Wood-like grain with a few labels and knobs, ``(h_px, w_px, 3)`` uint8."""
    m = px_per_m
    base = np.asarray(_colour(rng, 40, 160), float)
    img = _mottled(rng, h_px, w_px, base, 10.0, max(int(0.1 * m), 2))
    for _ in range(int(h_px / (0.02 * m)) + 1):
        r = int(rng.integers(0, h_px))
        cv2.line(img, (0, r), (w_px - 1, r + int(rng.integers(-5, 6))),
                 tuple(float(v) for v in base + rng.uniform(-40, 40)), 1, cv2.LINE_AA)
    for _ in range(int(w_px * h_px / (0.05 * m * m)) + 2):
        c0, r0 = int(rng.integers(0, w_px)), int(rng.integers(0, h_px))
        s = int(rng.uniform(0.03, 0.15) * m) + 2
        if rng.random() < 0.5:
            cv2.circle(img, (c0, r0), s // 3 + 1, _colour(rng), -1, cv2.LINE_AA)
        else:
            cv2.rectangle(img, (c0, r0), (c0 + s, r0 + s // 2), _colour(rng), -1)
    return _finish(img)
