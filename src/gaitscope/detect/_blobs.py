"""Bright marker blobs in grey images: segmentation and sub-pixel centroids.

Seed 002 §5.4 clicked every marker by hand and §7.3 item 2 asks for image
segmentation instead; this is that segmentation.  The local background (suit and
scene) is removed with a median filter much wider than a marker, the residual is
thresholded (Otsu on the residual when no threshold is given), connected components
are filtered by area and roundness, and each centre is the intensity-weighted
centroid of the background-subtracted residual over the component grown by one pixel,
so the anti-aliased rim contributes symmetrically.
"""

from __future__ import annotations

import numpy as np

from gaitscope.errors import InvalidInput

__all__ = ["BlobDetector"]

_SOURCE = "detect.BlobDetector"

_MIN_THRESHOLD_SD = 6.0
"""The automatic threshold is at least this many noise standard deviations."""


def _number(value: object, field: str, *, low: float = 0.0, open_low: bool = False,
            high: float = np.inf, source: str = _SOURCE) -> float:
    try:
        out = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInput(f"expected a number, got {value!r}", source=source,
                           field=field) from None
    if not (np.isfinite(out) and (out > low if open_low else out >= low) and out <= high):
        raise InvalidInput(f"must be finite and {'>' if open_low else '≥'} {low:g}"
                           + (f" and ≤ {high:g}" if np.isfinite(high) else "")
                           + f", got {out!r}", source=source, field=field)
    return out


def _image(image: object, field: str = "image") -> np.ndarray:
    arr = np.asarray(image)
    if arr.ndim != 2 or arr.shape[0] < 3 or arr.shape[1] < 3:
        raise InvalidInput(f"expected a grey image (height, width) of at least 3 × 3, "
                           f"got shape {arr.shape}", source=_SOURCE, field=field)
    if arr.dtype.kind not in "uif":
        raise InvalidInput(f"expected a numeric image, got dtype {arr.dtype}",
                           source=_SOURCE, field=field)
    if arr.dtype.kind == "f" and not np.isfinite(arr).all():
        raise InvalidInput("contains non-finite pixels", source=_SOURCE, field=field)
    return arr


class BlobDetector:
    """Find bright round markers in a grey image and locate them to sub-pixel accuracy.

    Parameters
    ----------
    threshold
        Grey-level threshold on the background-subtracted image; ``None`` chooses it
        per image by Otsu's method on the positive residual, but never below
        ``min_contrast_dn`` nor 6 noise standard deviations (noise from the median
        absolute deviation).
    min_area_px, max_area_px
        Accepted blob sizes, pixels above the threshold.
    min_circularity
        Accepted roundness, ``sqrt(λ_min / λ_max)`` of the blob's intensity-weighted
        second moments (1 for a disc, 0 for a line).
    min_contrast_dn
        Floor of the automatic threshold, grey levels above the local background: an
        image without markers (suit, background, noise) then gives no blob.
    background_px
        Side of the median filter estimating the local background (odd, ≥ 3); it must
        be well over a marker's diameter.

    Attributes
    ----------
    centroids_
        ``(n, 2)`` blob centres ``(x, y)`` in pixels, OpenCV convention (``(0, 0)`` the
        centre of the top-left pixel).
    areas_
        ``(n,)`` pixels above the threshold.
    circularity_
        ``(n,)`` roundness in ``[0, 1]``.
    intensity_
        ``(n,)`` summed background-subtracted grey levels.
    threshold_
        The threshold used (grey levels above the local background).
    """

    def __init__(self, threshold: float | None = None, *, min_area_px: float = 3.0,
                 max_area_px: float = 400.0, min_circularity: float = 0.6,
                 min_contrast_dn: float = 40.0, background_px: int = 15) -> None:
        self.threshold = threshold
        self.min_area_px = min_area_px
        self.max_area_px = max_area_px
        self.min_circularity = min_circularity
        self.min_contrast_dn = min_contrast_dn
        self.background_px = background_px

    def _params(self) -> tuple[float | None, float, float, float, float, int]:
        thr = None if self.threshold is None else _number(self.threshold, "threshold",
                                                          open_low=True)
        lo = _number(self.min_area_px, "min_area_px", low=1.0)
        hi = _number(self.max_area_px, "max_area_px", low=lo)
        circ = _number(self.min_circularity, "min_circularity", high=1.0)
        contrast = _number(self.min_contrast_dn, "min_contrast_dn")
        k = self.background_px
        if not isinstance(k, (int, np.integer)) or k < 3 or k % 2 == 0:
            raise InvalidInput(f"expected an odd whole number ≥ 3, got {k!r}", source=_SOURCE,
                               field="background_px")
        return thr, lo, hi, circ, contrast, int(k)

    def detect(self, image: np.ndarray) -> BlobDetector:
        """Detect the blobs of one image.

        Parameters
        ----------
        image
            ``(height, width)`` grey image, uint8 (or any numeric type, 0–255 scale).

        Returns
        -------
        BlobDetector
            ``self``, with ``centroids_``, ``areas_``, ``circularity_``,
            ``intensity_`` and ``threshold_`` set.
        """
        params = self._params()
        out = _detect(_image(image), *params)
        self.centroids_, self.areas_, self.circularity_, self.intensity_, self.threshold_ = out
        return self

    def detect_sequence(self, images: np.ndarray) -> list[np.ndarray]:
        """Blob centres of every image of a sequence.

        Parameters
        ----------
        images
            ``(frames, height, width)`` grey images.

        Returns
        -------
        list of numpy.ndarray
            One ``(n_i, 2)`` array of centres (pixels) per frame; also stored as
            ``centroids_seq_``.
        """
        arr = np.asarray(images)
        if arr.ndim != 3:
            raise InvalidInput(f"expected (frames, height, width), got shape {arr.shape}",
                               source=_SOURCE, field="images")
        params = self._params()
        seq = [_detect(_image(im, "images"), *params)[0] for im in arr]
        self.centroids_seq_ = seq
        return seq


def _detect(image: np.ndarray, threshold: float | None, min_area: float, max_area: float,
            min_circ: float, min_contrast: float, k: int
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, float]:
    import cv2

    if image.dtype == np.uint8:
        img8 = image
    else:
        img8 = np.clip(np.rint(image), 0, 255).astype(np.uint8)
    h, w = img8.shape
    background = _background(img8, k)
    residual = image.astype(np.float32) - background.astype(np.float32)
    thr = _auto_threshold(residual, min_contrast) if threshold is None else float(threshold)
    mask = (residual > thr).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    empty = np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros(0), thr
    if n <= 1:
        return empty
    area = stats[:, cv2.CC_STAT_AREA].astype(float)
    keep = (area >= min_area) & (area <= max_area)
    keep[0] = False
    # blobs touching the border are cut off: their centroid would be biased
    x0, y0 = stats[:, cv2.CC_STAT_LEFT], stats[:, cv2.CC_STAT_TOP]
    x1, y1 = x0 + stats[:, cv2.CC_STAT_WIDTH], y0 + stats[:, cv2.CC_STAT_HEIGHT]
    keep &= (x0 > 0) & (y0 > 0) & (x1 < w) & (y1 < h)
    if not keep.any():
        return empty
    lut = np.where(keep, np.arange(n), 0).astype(np.float32)
    grown = cv2.dilate(lut[labels], np.ones((3, 3), np.uint8)).astype(np.int64).ravel()
    sel = grown > 0
    lab = grown[sel]
    wgt = residual.ravel()[sel].astype(np.float64)
    yy, xx = np.divmod(np.flatnonzero(sel), w)
    s0 = np.bincount(lab, wgt, n)
    ok = keep & (s0 > 0)
    s0 = np.where(ok, s0, 1.0)
    cx = np.bincount(lab, wgt * xx, n) / s0
    cy = np.bincount(lab, wgt * yy, n) / s0
    dx, dy = xx - cx[lab], yy - cy[lab]
    mxx = np.bincount(lab, wgt * dx * dx, n) / s0
    myy = np.bincount(lab, wgt * dy * dy, n) / s0
    mxy = np.bincount(lab, wgt * dx * dy, n) / s0
    half_tr = (mxx + myy) / 2
    disc = np.sqrt(np.maximum(((mxx - myy) / 2) ** 2 + mxy ** 2, 0.0))
    lmax = half_tr + disc
    lmin = np.maximum(half_tr - disc, 0.0)
    circ = np.sqrt(np.divide(lmin, lmax, out=np.zeros(n), where=lmax > 0))
    ok &= circ >= min_circ
    return (np.column_stack([cx[ok], cy[ok]]), area[ok], circ[ok], s0[ok], thr)


def _background(img8: np.ndarray, k: int) -> np.ndarray:
    """Local background: a ``k × k`` median, taken on a 5-pixel-per-cell reduced image.

    The image is area-averaged by ``s = k // 5`` (a marker becomes one outlying cell),
    median-filtered over ``k / s`` cells and bilinearly enlarged back: the same support
    as a full ``k × k`` median at a tenth of the cost.
    """
    import cv2

    h, w = img8.shape
    s = max(1, k // 5)
    if s > 1 and h >= 3 * s and w >= 3 * s:
        small = cv2.resize(img8, (w // s, h // s), interpolation=cv2.INTER_AREA)
        ks = max(3, 2 * ((k // s) // 2) + 1)
        ks = min(ks, 2 * ((min(small.shape) - 1) // 2) + 1)
        med = cv2.medianBlur(small, ks) if ks >= 3 else small
        return cv2.resize(med, (w, h), interpolation=cv2.INTER_LINEAR)
    k = min(k, 2 * ((min(h, w) - 1) // 2) + 1)
    return cv2.medianBlur(img8, k)


def _auto_threshold(residual: np.ndarray, min_contrast: float) -> float:
    """Otsu's threshold of the positive residual, floored at ``min_contrast`` and 6 SDs."""
    import cv2

    mad = float(np.median(np.abs(residual[::3, ::3])))      # a subsample is plenty
    floor = max(_MIN_THRESHOLD_SD * 1.4826 * mad, min_contrast, 1.0)
    pos = residual[residual > floor / 2]
    if pos.size < 2:
        return floor
    top = float(pos.max())
    if top <= floor:
        return floor
    scaled = np.clip(np.rint(pos * (255.0 / top)), 0, 255).astype(np.uint8).reshape(-1, 1)
    otsu, _ = cv2.threshold(scaled, 0, 255, cv2.THRESH_BINARY | cv2.THRESH_OTSU)
    return max(float(otsu) * top / 255.0, floor)
