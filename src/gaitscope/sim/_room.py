"""The twin's room: an axis-aligned box of walls, floor and ceiling, with furniture boxes.

Seed 001, §IV.A: subjects walked the diagonal of a 2 m × 3 m area in a lab.  The room
here is ~6 m × 5 m around that area, floor at ``z = 0``, lab axes (x forward, y left,
z up), every surface textured (see :mod:`gaitscope.sim._textures`) so that a
feature-based SLAM (seed 001, §II.B: ORB-SLAM with a pre-built map) can track a camera
in it.  Rays are intersected analytically: the camera is inside the room, so a ray
leaves it through the nearest of the three walls it points at (one division per
axis); furniture boxes use the slab test.

Surface ``k`` of a room has an outward normal (towards the inside of the room, or out
of a box), an in-plane frame ``(p0, e_u, e_v)`` and a texture in one atlas image, so
that the colour of every pixel is one bilinear :func:`cv2.remap` look-up.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from gaitscope.errors import InvalidInput
from gaitscope.sim import _textures as tex

__all__ = ["Room", "make_room"]

_WALL_PAINTS = ((200, 215, 225), (180, 200, 205), (215, 205, 190), (190, 210, 200))


@dataclass(frozen=True, eq=False)
class Room:
    """A textured room: interior bounds, furniture boxes and the texture atlas.

    Build one with :func:`make_room`.

    Attributes
    ----------
    lo_m, hi_m
        Interior bounds ``(3,)``: ``(x_min, y_min, 0)`` and ``(x_max, y_max, height)``.
    boxes_m
        Furniture ``(B, 2, 3)``: the low and high corner of each axis-aligned box.
    normals, p0, e_u, e_v
        Per surface ``(S, 3)``: normal, texture origin and texture axes (unit vectors);
        surfaces ``0–5`` are the walls at x_min, x_max, y_min, y_max, the floor and the
        ceiling; box ``i`` has surfaces ``6 + 6 i + 2 k + (0 low face, 1 high face)``.
    px_per_m
        Texels per metre of each surface ``(S,)``.
    offset_px, size_px
        Where each texture sits in the atlas (column, row) and its (width, height),
        ``(S, 2)``.
    atlas
        All textures, ``(rows, cols, 3)`` ``uint8`` BGR.
    light_m
        A point light ``(3,)`` used for Lambertian shading.
    """

    lo_m: np.ndarray
    hi_m: np.ndarray
    boxes_m: np.ndarray
    normals: np.ndarray
    p0: np.ndarray
    e_u: np.ndarray
    e_v: np.ndarray
    px_per_m: np.ndarray
    offset_px: np.ndarray
    size_px: np.ndarray
    atlas: np.ndarray
    light_m: np.ndarray

    @property
    def n_surfaces(self) -> int:
        return self.normals.shape[0]

    def contains(self, point_m: np.ndarray) -> bool:
        """Whether ``point_m (3,)`` is strictly inside the walls, floor and ceiling."""
        p = np.asarray(point_m, float)
        return bool(np.all(p > self.lo_m) and np.all(p < self.hi_m))

    def cast(self, origin_m: np.ndarray, dirs: np.ndarray,
             windows: Sequence[tuple[int, int, int, int] | None] | None = None
             ) -> tuple[np.ndarray, np.ndarray]:
        """Nearest room surface along each ray.

        Parameters
        ----------
        origin_m
            Ray origin ``(3,)``, inside the room.
        dirs
            Unit directions, component first: ``(3, H, W)``.
        windows
            Per furniture box, the image window ``(r0, r1, c0, c1)`` outside which no
            ray can hit it (``None``: it is out of view); default: the whole image.

        Returns
        -------
        t_m, surface
            Distance to the hit ``(H, W)`` in metres and the surface index ``(H, W)``.
            A camera inside a furniture box does not see that box.
        """
        o = np.asarray(origin_m, float)
        if not self.contains(o):
            raise InvalidInput(f"the camera centre {np.round(o, 3).tolist()} is outside the "
                               f"room {self.lo_m.tolist()}–{self.hi_m.tolist()}",
                               source="sim.rgbd", field="pose")
        t = np.full(dirs.shape[1:], np.inf)
        surface = np.zeros(dirs.shape[1:], np.intp)
        with np.errstate(divide="ignore", invalid="ignore"):
            for k in range(3):
                pos = dirs[k] > 0
                tk = (np.where(pos, self.hi_m[k], self.lo_m[k]) - o[k]) / dirs[k]
                tk[dirs[k] == 0] = np.inf                  # parallel to both walls
                nearer = tk < t
                t[nearer] = tk[nearer]
                surface[nearer] = 2 * k + pos[nearer]
        full = (0, t.shape[0], 0, t.shape[1])
        for i, (lo, hi) in enumerate(self.boxes_m):
            win = full if windows is None else windows[i]
            if win is not None:
                r0, r1, c0, c1 = win
                _box_hits(o, dirs[:, r0:r1, c0:c1], lo, hi, 6 + 6 * i, t[r0:r1, c0:c1],
                          surface[r0:r1, c0:c1])
        return t, surface

    def _axes(self, vectors: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Axis index and sign of axis-aligned unit vectors ``(S, 3)``."""
        axis = np.argmax(np.abs(vectors), axis=1)
        return axis, vectors[np.arange(len(axis)), axis]

    def sample(self, points_m: np.ndarray, surface: np.ndarray) -> np.ndarray:
        """Shaded colour of room points, ``(H, W, 3)`` ``uint8`` BGR.

        Parameters
        ----------
        points_m
            Points on the surfaces, component first ``(3, H, W)``.
        surface
            Their surface indices ``(H, W)``.
        """
        iu, su = self._axes(self.e_u)
        iv, sv = self._axes(self.e_v)
        n_axis, n_sign = self._axes(self.normals)
        rows = np.arange(self.n_surfaces)
        scale_u, scale_v = su * self.px_per_m, sv * self.px_per_m
        u = (np.choose(iu[surface], points_m) - self.p0[rows, iu][surface]) * scale_u[surface]
        v = (np.choose(iv[surface], points_m) - self.p0[rows, iv][surface]) * scale_v[surface]
        u = np.clip(u, 0, (self.size_px[:, 0] - 1)[surface]) + self.offset_px[:, 0][surface]
        v = np.clip(v, 0, (self.size_px[:, 1] - 1)[surface]) + self.offset_px[:, 1][surface]
        colour = cv2.remap(self.atlas, u.astype(np.float32), v.astype(np.float32),
                           cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        to_light = self.light_m[:, None, None] - points_m
        lambert = np.choose(n_axis[surface], to_light) * n_sign[surface]
        lambert /= np.sqrt(np.einsum("k...,k...->...", to_light, to_light))
        shade = (0.6 + 0.4 * np.clip(lambert, 0.0, 1.0)).astype(np.float32)
        return (colour * shade[..., None]).astype(np.uint8)

    def cos_incidence(self, dirs: np.ndarray, surface: np.ndarray) -> np.ndarray:
        """``|cos|`` of the angle between each ray ``(3, H, W)`` and its surface's normal."""
        n_axis, _ = self._axes(self.normals)
        return np.abs(np.choose(n_axis[surface], dirs))


def _box_hits(o: np.ndarray, dirs: np.ndarray, lo: np.ndarray, hi: np.ndarray, first: int,
              t: np.ndarray, surface: np.ndarray) -> None:
    """Slab test of one box against rays ``(3, h, w)``; updates ``t`` and ``surface`` in place."""
    t_in = np.full(t.shape, -np.inf)
    t_out = np.full(t.shape, np.inf)
    face = np.zeros(t.shape, np.intp)
    with np.errstate(divide="ignore", invalid="ignore"):
        for k in range(3):
            a = (lo[k] - o[k]) / dirs[k]
            b = (hi[k] - o[k]) / dirs[k]
            near, far = np.fmin(a, b), np.fmax(a, b)
            later = near > t_in
            t_in = np.where(later, near, t_in)
            face = np.where(later, 2 * k + (dirs[k] < 0), face)
            t_out = np.fmin(t_out, far)
    hit = (t_in <= t_out) & (t_in > 0) & (t_in < t)
    t[hit] = t_in[hit]
    surface[hit] = first + face[hit]


def _face_frame(normal: np.ndarray, plane_m: float, lo: np.ndarray, hi: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float, float]:
    """Texture frame ``(p0, e_u, e_v, width_m, height_m)`` of an axis-aligned face.

    ``normal`` points to where the face is seen from; the face lies in the plane
    ``x_k = plane_m`` (``k`` the normal's axis) and spans ``lo``–``hi`` on the other axes.
    Vertical faces read like a picture seen from the front (``e_u`` to the viewer's
    right, ``e_v`` down); horizontal faces have ``e_u = +x``.
    """
    k = int(np.argmax(np.abs(normal)))
    if k == 2:
        e_u = np.array([1.0, 0.0, 0.0])
        e_v = np.array([0.0, -np.sign(normal[2]), 0.0])
    else:
        e_u = np.cross(-normal, [0.0, 0.0, 1.0])
        e_v = np.array([0.0, 0.0, -1.0])
    p0 = np.where(e_u + e_v > 0, lo, hi).astype(float)
    p0[k] = plane_m
    w_m = float(np.dot(hi - lo, np.abs(e_u)))
    h_m = float(np.dot(hi - lo, np.abs(e_v)))
    return p0, e_u, e_v, w_m, h_m


def make_room(*, size_m: Sequence[float] = (6.0, 5.0), height_m: float = 2.6,
              center_m: Sequence[float] = (0.0, 0.0), furniture: bool = True,
              px_per_m: float = 200.0, seed: int = 0) -> Room:
    """Build the textured room around the walking area (seed 001, §IV.A).

    Parameters
    ----------
    size_m
        Interior length along x and width along y, metres.
    height_m
        Floor-to-ceiling height.
    center_m
        Room centre ``(x, y)`` in the lab frame (put it on the walking area's centre).
    furniture
        Add low cabinets along the two x-parallel walls (in their middle 3 m, 0.45 m
        deep), which leave the corners free for a robot following a diagonal walk.
    px_per_m
        Texture resolution of walls, floor and furniture (the ceiling gets a third).
    seed
        Seed of every texture and of the furniture sizes: equal seeds, equal rooms.

    Returns
    -------
    Room
        Cached: equal arguments return the same (read-only) object.  Building one
        takes ~0.3 s and ~15 MB (the texture atlas) at 200 px/m.
    """
    try:
        length, width = (float(v) for v in size_m)
        cx, cy = (float(v) for v in center_m)
        height, density = float(height_m), float(px_per_m)
    except (TypeError, ValueError):
        raise InvalidInput(f"expected numbers, got size_m={size_m!r}, center_m={center_m!r}, "
                           f"height_m={height_m!r}, px_per_m={px_per_m!r}",
                           source="make_room", field="size_m") from None
    if not (length > 1 and width > 1 and height > 1 and 0 < density * max(length, width) < 30000):
        raise InvalidInput(f"need a room over 1 m × 1 m × 1 m and under 30000 texels a side, got "
                           f"{length} × {width} × {height} m at {density} px/m",
                           source="make_room", field="size_m")
    return _make_room(length, width, height, cx, cy, bool(furniture), density, int(seed))


@functools.lru_cache(maxsize=4)
def _make_room(length: float, width: float, height_m: float, cx: float, cy: float,
               furniture: bool, px_per_m: float, seed: int) -> Room:
    rng = np.random.default_rng(seed)
    lo = np.array([cx - length / 2, cy - width / 2, 0.0])
    hi = np.array([cx + length / 2, cy + width / 2, float(height_m)])
    boxes = []
    if furniture:
        for side in (-1, 1):
            wall_y = lo[1] if side < 0 else hi[1]
            x0 = cx + rng.uniform(-1.6, -1.2)
            for x_a, x_b in ((x0, cx - 0.05), (cx + 0.05, cx + rng.uniform(1.2, 1.6))):
                depth, h = rng.uniform(0.35, 0.45), rng.uniform(0.45, 0.9)
                y_a, y_b = sorted((wall_y, wall_y - side * min(depth, width / 4)))
                x_a, x_b = max(x_a, lo[0] + 0.05), min(x_b, hi[0] - 0.05)
                boxes.append([[x_a, y_a, 0.0], [x_b, y_b, min(h, height_m / 2)]])
    boxes_m = np.array(boxes, float).reshape(-1, 2, 3)

    normals, frames, textures, dens = [], [], [], []
    eye = np.eye(3)
    for k in range(3):                       # room: normals point into the room
        for high in (0, 1):
            normals.append(-eye[k] if high else eye[k])
    for _ in boxes_m:                        # boxes: normals point out of the box
        for k in range(3):
            for high in (0, 1):
                normals.append(eye[k] if high else -eye[k])
    for s, n in enumerate(normals):
        k = int(np.argmax(np.abs(n)))
        if s < 6:   # a wall faces into the room: the one at lo[k] has normal +e_k
            frames.append(_face_frame(n, lo[k] if n[k] > 0 else hi[k], lo, hi))
        else:       # a box face faces out of the box: the one at hi[k] has normal +e_k
            b = boxes_m[(s - 6) // 6]
            frames.append(_face_frame(n, b[1][k] if n[k] > 0 else b[0][k], b[0], b[1]))
    for s, (_, _, _, w_m, h_m) in enumerate(frames):
        d = px_per_m / 3 if s == 5 else px_per_m
        w_px, h_px = int(np.ceil(w_m * d)) + 1, int(np.ceil(h_m * d)) + 1
        if s < 4:
            img = tex.wall_texture(rng, w_px, h_px, d, _WALL_PAINTS[s])
        elif s == 4:
            img = tex.floor_texture(rng, w_px, h_px, d)
        elif s == 5:
            img = tex.ceiling_texture(rng, w_px, h_px, d)
        else:
            img = tex.furniture_texture(rng, w_px, h_px, d)
        textures.append(img)
        dens.append(d)
    atlas, offsets = _pack(textures)
    light = np.array([cx, cy, hi[2] - 0.3])

    def ro(a: np.ndarray) -> np.ndarray:
        a = np.ascontiguousarray(a)
        a.setflags(write=False)
        return a

    return Room(
        lo_m=ro(lo), hi_m=ro(hi), boxes_m=ro(boxes_m), normals=ro(np.array(normals, float)),
        p0=ro(np.array([f[0] for f in frames])), e_u=ro(np.array([f[1] for f in frames])),
        e_v=ro(np.array([f[2] for f in frames])), px_per_m=ro(np.array(dens)),
        offset_px=ro(offsets), size_px=ro(np.array([[t.shape[1], t.shape[0]] for t in textures],
                                                  float)),
        atlas=ro(atlas), light_m=ro(light),
    )


def _pack(textures: list[np.ndarray], max_width: int = 2400, pad: int = 2
          ) -> tuple[np.ndarray, np.ndarray]:
    """Shelf-pack textures into one atlas; returns it and each (column, row) offset."""
    order = sorted(range(len(textures)), key=lambda i: -textures[i].shape[0])
    offsets = np.zeros((len(textures), 2))
    x = y = shelf = 0
    for i in order:
        h, w = textures[i].shape[:2]
        if x + w + 2 * pad > max_width and x > 0:
            x, y, shelf = 0, y + shelf, 0
        offsets[i] = (x + pad, y + pad)
        x += w + 2 * pad
        shelf = max(shelf, h + 2 * pad)
    width = int(max(offsets[i, 0] + t.shape[1] for i, t in enumerate(textures))) + pad
    atlas = np.zeros((y + shelf, width, 3), np.uint8)
    for i, t in enumerate(textures):
        c, r = int(offsets[i, 0]), int(offsets[i, 1])
        atlas[r - pad:r + t.shape[0] + pad, c - pad:c + t.shape[1] + pad] = cv2.copyMakeBorder(
            t, pad, pad, pad, pad, cv2.BORDER_REPLICATE)
    return atlas, offsets
