"""Depth-frame filtering before back-projection (seed 001, §II.A).

Seed 001 cleans each raw depth frame in three steps before it reads the depth of a
joint: "the holes in the raw depth images are first filled.  Subsequently, the
bilateral filter in the spatial domain and the moving average filter in the temporal
domain are adopted, respectively."  This module implements the three steps on depth
in float metres with NaN for missing pixels (as :func:`gaitscope.io.depth.read_depth_png`
and :func:`gaitscope.io.depth.decode_depth_rgb8` give it):

- :func:`fill_holes` fills *small* holes only (closing of the valid mask decides which),
  with the farthest valid neighbour (grey dilation: depth shadows belong to the
  background) or with OpenCV's inpainting; large holes stay NaN.
- :func:`bilateral_depth` runs ``cv2.bilateralFilter`` on float32 metres with the holes
  given a value far beyond every valid depth, so that their range weight is zero and
  they never bleed into their neighbours; holes stay NaN.
- :class:`DepthFilter` chains both with a temporal moving average over the last ``k``
  frames (a ring buffer, for streaming); :func:`filter_depth` runs it over a batch.

The moving average only averages samples within ``max_step_m`` of the current frame's
value (a range gate), so a moving limb is not smeared over the background behind it,
and it ignores invalid samples.  With ``max_step_m=None`` it is the plain moving
average of the seed.
"""

from __future__ import annotations

import cv2
import numpy as np

from gaitscope.errors import InvalidInput

__all__ = ["fill_holes", "bilateral_depth", "DepthFilter", "filter_depth"]

_OWNER = "rgbd.depth"
#: Value given to invalid pixels in the temporal ring buffer: never within a gate.
_INVALID = np.float32(-1.0e6)


def _frame(depth_m: np.ndarray, where: str, field: str = "depth_m") -> np.ndarray:
    """Validate one depth frame ``(H, W)`` and return it as float32 (a copy if converted)."""
    try:
        d = np.asarray(depth_m, dtype=np.float32)
    except (TypeError, ValueError):
        raise InvalidInput(f"cannot be read as float32 metres: {type(depth_m).__name__}",
                           source=where, field=field) from None
    if d.ndim != 2 or 0 in d.shape:
        raise InvalidInput(f"expected a non-empty (H, W) depth frame, got shape {d.shape}",
                           source=where, field=field)
    return d


def _odd_size(value: int, where: str, field: str, *, minimum: int = 1) -> int:
    if not isinstance(value, int | np.integer) or value < minimum:
        raise InvalidInput(f"expected an integer ≥ {minimum}, got {value!r}", source=where,
                           field=field)
    return int(value)


def _positive(value: float, where: str, field: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidInput(f"expected a number, got {value!r}", source=where,
                           field=field) from None
    if not np.isfinite(v) or v <= 0:
        raise InvalidInput(f"expected a finite number > 0, got {v!r}", source=where, field=field)
    return v


def fill_holes(depth_m: np.ndarray, /, *, max_hole_px: int = 5, method: str = "far"
               ) -> np.ndarray:
    """Fill the small holes of a depth frame; large holes stay NaN.

    A hole pixel is *small* when a morphological closing of the valid mask with a
    ``max_hole_px`` × ``max_hole_px`` square covers it, i.e. the hole is narrower than
    about ``max_hole_px`` pixels.  Valid pixels are never changed.

    Parameters
    ----------
    depth_m
        Depth frame ``(H, W)``, metres, NaN where invalid.
    max_hole_px
        Width of the widest hole filled, pixels, ≥ 1 (1 fills nothing).
    method
        ``"far"``: the farthest valid pixel within ``max_hole_px // 2`` (grey dilation;
        holes at a silhouette are usually the background's shadow, so this never makes
        the nearer surface grow).  ``"inpaint"``: ``cv2.inpaint`` (Navier–Stokes),
        smoother inside surfaces but it blends depths across a silhouette.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` float32 metres, NaN where a hole was too large.
    """
    where = f"{_OWNER}.fill_holes"
    d = _frame(depth_m, where)
    size = _odd_size(max_hole_px, where, "max_hole_px")
    if method not in ("far", "inpaint"):
        raise InvalidInput(f"expected 'far' or 'inpaint', got {method!r}", source=where,
                           field="method")
    out = d.copy()
    zeroed = cv2.patchNaNs(d.copy(), 0.0)             # 0 < every valid depth
    valid = (zeroed > 0).view(np.uint8)
    if size < 2 or valid.all():
        return out
    kernel = np.ones((size, size), np.uint8)
    # closed ⊂ dilated valid mask: every small-hole pixel has a valid pixel in its window
    small = cv2.subtract(cv2.morphologyEx(valid, cv2.MORPH_CLOSE, kernel), valid)
    if method == "far":
        fill = cv2.dilate(zeroed, kernel)
    else:
        # Navier–Stokes: OpenCV's Telea variant mis-fills some float32 pixels (5.x)
        fill = cv2.inpaint(zeroed, 1 - valid, max(size / 2.0, 1.0), cv2.INPAINT_NS)
    cv2.copyTo(fill, small, out)
    return out


def bilateral_depth(depth_m: np.ndarray, /, *, diameter_px: int = 5,
                    sigma_color_m: float = 0.03, sigma_space_px: float = 2.0) -> np.ndarray:
    """Edge-preserving spatial smoothing of a depth frame (``cv2.bilateralFilter``).

    Each valid pixel becomes the average of its neighbours within ``diameter_px``,
    weighted by ``exp(-d²/2σ_s²) exp(-Δz²/2σ_c²)``.  Invalid pixels are given a value
    ``20 σ_c`` beyond the farthest valid depth before filtering, so their weight is
    ``exp(-200) = 0`` for every valid neighbour (no bleeding of holes), and are NaN again
    afterwards.

    Parameters
    ----------
    depth_m
        Depth frame ``(H, W)``, metres, NaN where invalid.
    diameter_px
        Neighbourhood diameter, pixels (OpenCV's ``d``), ≥ 1.
    sigma_color_m
        Range standard deviation ``σ_c``, metres: depth steps much larger than it
        (silhouettes, one leg in front of the other) are preserved.
    sigma_space_px
        Spatial standard deviation ``σ_s``, pixels.

    Returns
    -------
    numpy.ndarray
        ``(H, W)`` float32 metres, NaN where the input was.
    """
    where = f"{_OWNER}.bilateral_depth"
    d = _frame(depth_m, where)
    diameter = _odd_size(diameter_px, where, "diameter_px")
    sc = _positive(sigma_color_m, where, "sigma_color_m")
    ss = _positive(sigma_space_px, where, "sigma_space_px")
    far = float(np.fmax.reduce(d, axis=None))          # NaN only when every pixel is
    if np.isnan(far):
        return d.copy()
    # OpenCV tabulates the range weight over [min, max] of the image in 4096 bins, so the
    # fill value must not stretch that range much: 20 σ_c beyond the farthest depth.
    far += 20.0 * sc
    out = cv2.bilateralFilter(cv2.patchNaNs(d.copy(), far), diameter, sc, ss)
    out += d * np.float32(0.0)                         # NaN again where d is NaN
    return out


class DepthFilter:
    """Seed 001's depth cleaning for streaming: hole filling, bilateral, moving average.

    ``apply`` takes one raw frame after the other and returns the filtered frame;
    it keeps the last ``window_frames`` spatially filtered frames in a ring buffer.
    The temporal step averages, at each pixel, the valid buffered samples within
    ``max_step_m`` of the current one (the current sample included); where the current
    frame is invalid the output is NaN.

    Parameters
    ----------
    max_hole_px
        See :func:`fill_holes` (1: no hole filling).
    fill_method
        See :func:`fill_holes`.
    diameter_px, sigma_color_m, sigma_space_px
        See :func:`bilateral_depth`; ``diameter_px=None`` skips the bilateral filter.
    window_frames
        Length ``k`` of the temporal moving average, ≥ 1 (1: none).
    max_step_m
        Range gate of the moving average, metres; ``None``: the plain average of the
        valid samples of the last ``k`` frames (the seed; smears moving edges).

    Attributes
    ----------
    n_frames_ : int
        Frames seen since the last :meth:`reset`.

    Examples
    --------
    >>> f = DepthFilter(window_frames=3)
    >>> out = [f.apply(np.full((4, 4), z)) for z in (1.0, 1.01, 1.02)]
    >>> round(float(out[-1][0, 0]), 3)
    1.01
    """

    def __init__(self, *, max_hole_px: int = 5, fill_method: str = "far",
                 diameter_px: int | None = 5, sigma_color_m: float = 0.03,
                 sigma_space_px: float = 2.0, window_frames: int = 5,
                 max_step_m: float | None = 0.05) -> None:
        self.max_hole_px = max_hole_px
        self.fill_method = fill_method
        self.diameter_px = diameter_px
        self.sigma_color_m = sigma_color_m
        self.sigma_space_px = sigma_space_px
        self.window_frames = window_frames
        self.max_step_m = max_step_m

    def reset(self) -> DepthFilter:
        """Empty the ring buffer; returns self."""
        where = f"{_OWNER}.DepthFilter"
        self._k = _odd_size(self.window_frames, where, "window_frames")
        self._gate = (None if self.max_step_m is None
                      else _positive(self.max_step_m, where, "max_step_m"))
        self._buffer: np.ndarray | None = None
        self._valid: np.ndarray | None = None
        self.n_frames_ = 0
        return self

    def apply(self, depth_m: np.ndarray, *,
              roi: tuple[int, int, int, int] | None = None) -> np.ndarray:
        """Filter the next frame of the stream.

        Parameters
        ----------
        depth_m
            Raw depth ``(H, W)``, metres, NaN where invalid; every frame the same size.
        roi
            Optional region of interest ``(x0, y0, x1, y1)``, pixels, end-exclusive (e.g.
            the 2D keypoints' bounding box): only it is filtered (a margin of the kernel
            sizes is added so its border sees the same neighbours), the rest of the frame
            is returned raw (and buffered raw: a later region reaching there averages
            those raw samples).  Cuts the cost in proportion to the area.

        Returns
        -------
        numpy.ndarray
            Filtered depth ``(H, W)``, float32 metres, NaN where invalid.
        """
        if not hasattr(self, "_k"):
            self.reset()
        where = f"{_OWNER}.DepthFilter.apply"
        raw = _frame(depth_m, where)
        if self._buffer is not None and self._buffer.shape[1:] != raw.shape:
            raise InvalidInput(f"expected a {self._buffer.shape[1:]} frame like the previous "
                               f"ones, got {raw.shape}", source=where, field="depth_m")
        rows, cols = self._region(raw.shape, roi, where)
        d = raw[rows, cols]
        if self.max_hole_px != 1:
            d = fill_holes(d, max_hole_px=self.max_hole_px, method=self.fill_method)
        if self.diameter_px is not None:
            d = bilateral_depth(d, diameter_px=self.diameter_px,
                                sigma_color_m=self.sigma_color_m,
                                sigma_space_px=self.sigma_space_px)
        out = raw.copy()
        out[rows, cols] = d
        self.n_frames_ += 1
        if self._k == 1:
            return out
        if self._buffer is None:
            self._buffer = np.full((self._k, *raw.shape), _INVALID, np.float32)
            self._valid = np.zeros((self._k, *raw.shape), np.float32)  # ungated weights
        slot = (self.n_frames_ - 1) % self._k
        np.copyto(self._buffer[slot], out)
        cv2.patchNaNs(self._buffer[slot], float(_INVALID))
        if self._gate is None:
            np.greater(self._buffer[slot], _INVALID, out=self._valid[slot])
        n = min(self.n_frames_, self._k)
        avg = self._average(slot, n, rows, cols)
        avg += d * np.float32(0.0)                     # NaN where the current frame is
        out[rows, cols] = avg
        return out

    def _region(self, shape: tuple[int, int], roi: tuple[int, int, int, int] | None,
                where: str) -> tuple[slice, slice]:
        """Row and column slices of ``roi`` grown by the kernels' reach, clipped."""
        h, w = shape
        if roi is None:
            return slice(0, h), slice(0, w)
        try:
            x0, y0, x1, y1 = (int(np.floor(v)) for v in roi)
        except (TypeError, ValueError):
            raise InvalidInput(f"expected (x0, y0, x1, y1) pixels, got {roi!r}", source=where,
                               field="roi") from None
        m = self.max_hole_px + (self.diameter_px or 0)
        x0, y0, x1, y1 = max(x0 - m, 0), max(y0 - m, 0), min(x1 + m, w), min(y1 + m, h)
        if x1 <= x0 or y1 <= y0:
            raise InvalidInput(f"region {roi!r} lies outside the {w}×{h} frame",
                               source=where, field="roi")
        return slice(y0, y1), slice(x0, x1)

    def _average(self, slot: int, n: int, rows: slice, cols: slice) -> np.ndarray:
        """Gated mean over the first ``n`` buffer slots inside the region (OpenCV ops)."""
        current = np.ascontiguousarray(self._buffer[slot, rows, cols])
        total = np.zeros_like(current)
        count = np.zeros_like(current)
        diff = np.empty_like(current)
        weight = np.empty_like(current)
        for i in range(n):
            sample = np.ascontiguousarray(self._buffer[i, rows, cols])
            if self._gate is None:
                weight = np.ascontiguousarray(self._valid[i, rows, cols])
            else:  # invalid samples hold -1e6: never within the gate
                cv2.absdiff(sample, current, diff)
                cv2.threshold(diff, self._gate, 1.0, cv2.THRESH_BINARY_INV, weight)
            cv2.accumulateProduct(sample, weight, total)
            cv2.accumulate(weight, count)
        return cv2.divide(total, count)


def filter_depth(frames_m: np.ndarray, /, **params: object) -> np.ndarray:
    """Run a fresh :class:`DepthFilter` over a batch of frames.

    Parameters
    ----------
    frames_m
        Raw depth ``(frames, H, W)``, metres, NaN where invalid.
    **params
        Parameters of :class:`DepthFilter` (keyword-only).

    Returns
    -------
    numpy.ndarray
        ``(frames, H, W)`` float32 metres, NaN where invalid.
    """
    a = np.asarray(frames_m)
    if a.ndim != 3:
        raise InvalidInput(f"expected (frames, H, W), got shape {a.shape}",
                           source=f"{_OWNER}.filter_depth", field="frames_m")
    f = DepthFilter(**params).reset()
    out = np.empty(a.shape, np.float32)
    for i in range(a.shape[0]):
        out[i] = f.apply(a[i])
    return out
