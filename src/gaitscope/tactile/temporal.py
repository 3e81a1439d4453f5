"""Temporal fusion of one camera with the pressure walkway (seed 000 §2.1.1, Figs. 3, 5, 7).

The camera and the walkway run on their own clocks (seed 000: f_c = 30 Hz, f_w = 50 Hz)
and start at different moments.  Seed 000 ties them through one event seen by both:

- **Vision** (Fig. 3): the distance between the feet, "the number of pixels from the
  toes of the front foot to the heel of the other foot", per frame.  Its frame-to-frame
  difference (Fig. 5, present − previous) has *positive zero points* N_i, "the critical
  frames from increase to decrease", where the feet are widest apart.
- **Touch** (Fig. 6): the moments t_j at which left and right loads are equal
  (:func:`gaitscope.tactile.footprints.equal_load_moments`); the seed takes them as the
  moments of widest feet "within the allowable range of error".

Matching function (seed 000 eq. (1), assumption)
    Eq. (1) is lost from the OCR'd text; what survives says that n is "the number of
    characteristic moments", that ``T_i = T1 + (N_i − N1)/f_c`` is the moment of each
    positive zero point, and that T1 is where f(T1) is smallest, i.e. where "the errors
    of the corresponding characteristic time points" are smallest.  We read it as the
    sum of absolute errors, ``f(T1) = Σ_i |T_i − t_i|`` (``match="order"``: the i-th
    camera moment with the i-th walkway moment; an L1 sum matches "errors" and keeps
    one bad moment from dominating).  Its minimiser is the median of ``t_i − (N_i −
    N1)/f_c``; f is piecewise linear, so we evaluate it at every breakpoint and keep
    the smallest: exact, no iterations.

Generalisation (``match="nearest"``, the default)
    The camera usually sees more (or fewer) widest-feet moments than the walkway
    records, and either may miss one.  Each camera moment is then matched to the
    nearest walkway moment and its error capped at ``max_residual_s`` (a trimmed L1
    sum: an unmatched moment costs the cap, whatever T1).  Breakpoints of the capped
    sum are still ``t_j − (N_i − N1)/f_c`` (the other kinks are concave), so the same
    exhaustive evaluation is exact.  Ties (equal cost) go to the T1 with the most
    moments within the cap; where the minimum is flat (an even number of moments) its
    middle is taken, as the median of an even sample is.  Gait is
    periodic, so the two sets must cover the same steps: ``roi_x_px`` keeps only
    camera moments whose feet lie within an image column range (e.g. that of the
    walkway's sensing area, projected), and ``t1_bounds_s`` limits the search.

Bias (measured on the twin, ``walkway_lab`` seeds 0–5)
    The feet are widest apart at the leading foot's heel strike, the start of double
    support, while the loads are equal in its middle: the widest feet come 45–55 ms
    before t_j.  The peak of d is also sharp and lopsided (the front foot stops dead at
    heel strike), so the sub-frame zero point falls 7–13 ms late at 30 fps and 2–8 ms
    late at 60 fps.  Net, with ``lead_s = 0`` (the seed's assumption) the offset comes
    out 31–40 ms late at 30 fps and 36–45 ms at 60 fps from exact keypoints;
    ``lead_s = 0.04`` brings it within 1–9 ms.  Low-passing noisy detections at 3 Hz
    moves the peak again (net −4…+18 ms with ``lead_s = 0``), so a lead must be
    calibrated with the processing it is used with.

Refinement from stance intervals (beyond the paper, ``steps=``)
    The coarse T1 (which settles the step) is refined by a second event both sensors
    see directly, each foot's stance, which also carries its side: see
    :mod:`gaitscope.tactile.stance`.  The coarse attributes ``cost_s_``, ``pairs_``
    and ``residual_s_`` stay those of the paper's moments.

Sub-frame moments
    The difference ``D_k = d_k − d_{k−1}`` belongs to the middle of frames k−1 and k;
    a positive zero point between ``D_k > 0`` and ``D_{k+1} ≤ 0`` is placed by linear
    interpolation at ``N = k − ½ + D_k / (D_k − D_{k+1})`` (exact for a parabolic peak
    of d).  Optionally d is low-passed first (``cutoff_hz``, zero-phase Butterworth)
    and peaks under ``min_prominence_px`` are ignored, for noisy detections.
"""

from __future__ import annotations

import numpy as np

from gaitscope.data import Keypoints2D
from gaitscope.errors import InvalidInput
from gaitscope.filters import lowpass
from gaitscope.tactile._signal import bridge_gaps, camera_xy
from gaitscope.tactile.stance import refine_offset

__all__ = ["TemporalFusion", "feet_distance_px", "widest_feet_frames", "matching_cost"]

_SOURCE = "TemporalFusion"


def feet_distance_px(keypoints: Keypoints2D, *, camera: int = 0, toe: str = "toe",
                     heel: str = "heel", direction: float | None = None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """Pixels from the front foot's toe to the other foot's heel (seed 000 Fig. 3).

    Parameters
    ----------
    keypoints
        2D keypoints with ``{toe}_l/_r`` and ``{heel}_l/_r`` (BODY_25's big toes and
        heels), ``xy (cameras, frames, points, 2)``.
    camera
        Which camera.
    toe, heel
        Keypoint base names.
    direction
        +1 if the walker crosses the image towards +x, −1 towards −x; ``None``: from
        the heels' mean drift.

    Returns
    -------
    distance, span_x
        ``(frames,)`` distance in pixels and ``(frames, 2, 2)`` the image-x extent
        ``(min, max)`` of the heel–toe segment of the front and the rear foot; NaN
        where a point is missing.
    """
    xy = camera_xy(keypoints, camera, _SOURCE)
    toes = np.stack([xy[:, keypoints.index(f"{toe}_{s}")] for s in "lr"], axis=1)
    heels = np.stack([xy[:, keypoints.index(f"{heel}_{s}")] for s in "lr"], axis=1)
    if direction is None:
        hx = heels[..., 0].mean(axis=1)
        ok = np.flatnonzero(np.isfinite(hx))
        if len(ok) < 2:
            raise InvalidInput("the heels are missing in almost every frame", source=_SOURCE,
                               field="keypoints")
        direction = 1.0 if hx[ok[-1]] >= hx[ok[0]] else -1.0
    front = np.where(direction * toes[:, 0, 0] >= direction * toes[:, 1, 0], 0, 1)
    idx = np.arange(len(xy))
    tip, rear = toes[idx, front], heels[idx, 1 - front]
    dist = np.linalg.norm(tip - rear, axis=-1)
    feet = np.stack([np.stack([toes[idx, f, 0], heels[idx, f, 0]], axis=-1)
                     for f in (front, 1 - front)], axis=1)                # (frames, 2, 2)
    span = np.stack([feet.min(axis=-1), feet.max(axis=-1)], axis=-1)
    return dist, np.where(np.isfinite(dist)[:, None, None], span, np.nan)


def widest_feet_frames(distance_px: np.ndarray, *, rate_hz: float | None = None,
                       cutoff_hz: float | None = None, min_prominence_px: float = 0.0,
                       max_gap_frames: int = 5) -> np.ndarray:
    """Positive zero points N_i of the feet distance's difference (seed 000 Fig. 5).

    Parameters
    ----------
    distance_px
        ``(frames,)`` feet distance; NaN gaps up to ``max_gap_frames`` are bridged
        linearly, longer ones break the signal.
    rate_hz, cutoff_hz
        Optional zero-phase 2nd-order Butterworth low-pass before differencing.
    min_prominence_px
        Peaks of d less prominent than this are not moments.

    Returns
    -------
    np.ndarray
        ``(k,)`` sub-frame indices (frame 0 = the first sample), increasing.
    """
    d = np.asarray(distance_px, float)
    if d.ndim != 1:
        raise InvalidInput(f"expected (frames,), got shape {d.shape}", source=_SOURCE,
                           field="distance_px")
    d = bridge_gaps(d, max_gap_frames)
    if cutoff_hz is not None:
        if rate_hz is None or not 0 < cutoff_hz < rate_hz / 2:
            raise InvalidInput(f"need 0 < cutoff_hz < rate_hz / 2, got {cutoff_hz!r}, "
                               f"{rate_hz!r}", source=_SOURCE, field="cutoff_hz")
        d = lowpass(d, rate_hz, cutoff_hz)
    diff = np.diff(d)                         # D_k at index k − 1, time k − ½
    a, b = diff[:-1], diff[1:]
    k = np.flatnonzero((a > 0) & (b <= 0))    # D_{k+1} > 0 ≥ D_{k+2}: peak at frame k + 1
    n = k + 0.5 + a[k] / (a[k] - b[k])
    if min_prominence_px > 0 and len(k):
        filled = np.where(np.isfinite(d), d, -np.inf)
        from scipy.signal import find_peaks  # slow to import: on use

        peaks, _ = find_peaks(filled, prominence=min_prominence_px)
        keep = np.isin(k + 1, peaks)
        n = n[keep]
    return n


def matching_cost(t1_s: np.ndarray | float, frames: np.ndarray, rate_hz: float,
                  equal_load_s: np.ndarray, *, match: str = "nearest",
                  max_residual_s: float = np.inf) -> np.ndarray:
    """The matching function f(T1) (seed 000 eq. (1), module notes).

    Parameters
    ----------
    t1_s
        Candidate walkway times of camera moment N_1, scalar or ``(m,)``.
    frames
        Camera moments N_i (sub-frame indices), ``(n,)``.
    rate_hz
        Camera frame rate f_c.
    equal_load_s
        Walkway moments t_j, ``(k,)``.
    match, max_residual_s
        ``"order"`` pairs N_i with t_i (needs n ≤ k); ``"nearest"`` the nearest t_j.
        Each error is capped at ``max_residual_s``.

    Returns
    -------
    np.ndarray
        f at each candidate, shape of ``t1_s``, seconds.
    """
    return _residuals(np.asarray(t1_s, float), np.asarray(frames, float), rate_hz,
                      np.asarray(equal_load_s, float), match)[0].clip(max=max_residual_s
                                                                     ).sum(axis=-1)


def _residuals(t1: np.ndarray, frames: np.ndarray, rate: float, t: np.ndarray, match: str
               ) -> tuple[np.ndarray, np.ndarray]:
    """|T_i − t_match(i)| ``(..., n)`` and the matched walkway index ``(..., n)``."""
    T = t1[..., None] + (frames - frames[0]) / rate
    if match == "order":
        if len(frames) > len(t):
            raise InvalidInput(f"{len(frames)} camera moments but {len(t)} walkway moments: "
                               "use match='nearest'", source=_SOURCE, field="match")
        j = np.broadcast_to(np.arange(len(frames)), T.shape)
        return np.abs(T - t[: len(frames)]), j
    if match != "nearest":
        raise InvalidInput(f"expected 'order' or 'nearest', got {match!r}", source=_SOURCE,
                           field="match")
    err = np.abs(T[..., None] - t)
    j = err.argmin(axis=-1)
    return np.take_along_axis(err, j[..., None], axis=-1)[..., 0], j


class TemporalFusion:
    """Put camera frames on the walkway's timeline (seed 000 §2.1.1).

    Parameters
    ----------
    match
        ``"nearest"`` (default, generalisation) or ``"order"`` (seed's pairing).
    max_residual_s
        Cap on each moment's error in f(T1) (trimmed L1); ``inf`` = plain sum.
    cutoff_hz, min_prominence_px
        Smoothing and peak selection of the feet distance (see
        :func:`widest_feet_frames`); ``None`` / 0 = the seed's raw difference.
    t1_bounds_s
        Optional ``(lo, hi)`` search interval for T1.
    speed_fraction, stance_cutoff_hz, refine_window_s, max_stance_error_s
        The stance refinement (:mod:`gaitscope.tactile.stance`; used when :meth:`fit`
        gets ``steps``):
        stillness threshold, optional low-pass of the pixel tracks, how far (s) a
        camera stance midpoint may lie from its walkway step on the coarse clock, and
        how much its duration may differ from the walkway's (noisy tracks break or
        stretch stillness; such a stance is not used).
    lead_s
        How long the widest feet precede equal loads: the camera moment N_i is matched
        with ``t_j − lead_s``.  0 is the seed's assumption (module notes, Bias).

    Attributes
    ----------
    distance_px_
        Feet distance per camera frame, ``(frames,)``.
    frames_
        Camera moments N_i kept, sub-frame indices ``(n,)``.
    t1_s_
        Walkway time of camera moment N_1 (T1).
    offset_s_
        Walkway time of camera frame 0.
    cost_s_
        f(T1) at the minimum.
    pairs_
        ``(m, 2)`` indices ``(i into frames_, j into equal_load_s)`` of the matches within
        ``max_residual_s``.
    residual_s_
        Signed ``T_i − t_j`` of those pairs, ``(m,)``.
    offset_coarse_s_
        The offset from the paper's moments alone (before the stance refinement).
    stance_residual_s_
        Signed midpoint differences (walkway − camera, on the final clock) of the
        stance pairs used by the refinement, ``(p,)``; empty without ``steps`` or when
        no stance agreed (the coarse clock then stays).
    step_shift_
        Whole steps by which the stances moved the coarse clock (0: it was right).
    """

    def __init__(self, *, match: str = "nearest", max_residual_s: float = 0.1,
                 cutoff_hz: float | None = None, min_prominence_px: float = 0.0,
                 t1_bounds_s: tuple[float, float] | None = None, lead_s: float = 0.0,
                 speed_fraction: float = 0.05, stance_cutoff_hz: float | None = None,
                 refine_window_s: float = 0.15, max_stance_error_s: float = 0.06) -> None:
        self.max_stance_error_s = max_stance_error_s
        self.match = match
        self.speed_fraction = speed_fraction
        self.stance_cutoff_hz = stance_cutoff_hz
        self.refine_window_s = refine_window_s
        self.max_residual_s = max_residual_s
        self.cutoff_hz = cutoff_hz
        self.min_prominence_px = min_prominence_px
        self.t1_bounds_s = t1_bounds_s
        self.lead_s = lead_s

    def fit(self, keypoints: Keypoints2D | np.ndarray, equal_load_s: np.ndarray, *,
            rate_hz: float | None = None, roi_x_px: tuple[float, float] | None = None,
            steps: list[tuple[str, float, float]] | None = None) -> TemporalFusion:
        """Find T1 from camera data and the walkway's equal-load moments.

        Parameters
        ----------
        keypoints
            One camera's :class:`~gaitscope.data.Keypoints2D` (its ``t0_s`` is not
            used: the camera clock is unknown), or the feet distance ``(frames,)``.
        equal_load_s
            Walkway moments t_j, ``(k,)`` seconds.
        rate_hz
            Camera rate f_c (default: the keypoints' rate; required for an array).
        roi_x_px
            Keep only moments where both feet (their heel–toe segments) overlap this
            image column range, e.g. that of the walkway's sensing area, so that the
            camera counts the double supports the walkway can see.
        steps
            Optional walkway stance intervals ``(side, contact, lift-off time)`` of
            steps wholly on the sensing area: refine the offset by the feet's stance
            (module notes).  Needs keypoints.

        Returns
        -------
        TemporalFusion
            ``self``.
        """
        t = np.sort(np.asarray(equal_load_s, float).ravel())
        t = t[np.isfinite(t)] - float(self.lead_s)
        if isinstance(keypoints, Keypoints2D):
            rate = keypoints.rate_hz if rate_hz is None else rate_hz
            dist, span = feet_distance_px(keypoints)
        else:
            dist = np.asarray(keypoints, float)
            rate = rate_hz
            if roi_x_px is not None:
                raise InvalidInput("roi_x_px needs keypoints, not a distance array",
                                   source=_SOURCE, field="roi_x_px")
        if rate is None or not (np.isfinite(rate) and rate > 0):
            raise InvalidInput(f"need a camera rate > 0, got {rate!r}", source=_SOURCE,
                               field="rate_hz")
        frames = widest_feet_frames(dist, rate_hz=rate, cutoff_hz=self.cutoff_hz,
                                    min_prominence_px=self.min_prominence_px)
        if roi_x_px is not None and len(frames):
            lo, hi = sorted(roi_x_px)
            k = np.clip(np.round(frames).astype(int), 0, len(dist) - 1)
            overlap = (span[k, :, 1] >= lo) & (span[k, :, 0] <= hi)   # each foot on it
            frames = frames[overlap.all(axis=1)]
        if len(frames) == 0 or len(t) == 0:
            raise InvalidInput(f"{len(frames)} camera and {len(t)} walkway moments: need "
                               "at least one of each", source=_SOURCE, field="equal_load_s")
        self.distance_px_, self.frames_, self.rate_hz_ = dist, frames, float(rate)
        dt = (frames - frames[0]) / rate
        cand = np.unique((t[None, :] - dt[:, None]).ravel())             # breakpoints
        if self.t1_bounds_s is not None:
            lo, hi = sorted(self.t1_bounds_s)
            cand = np.unique(np.r_[cand[(cand >= lo) & (cand <= hi)], lo, hi])
        err, j = _residuals(cand, frames, rate, t, self.match)
        cap = float(self.max_residual_s)
        cost = err.clip(max=cap).sum(axis=1)
        inliers = (err < cap).sum(axis=1)
        best = np.lexsort((err.sum(axis=1), -inliers, np.round(cost, 12)))[0]
        same = (np.abs(cost - cost[best]) < 1e-12) & (inliers == inliers[best])
        lo = hi = best                                      # cand is sorted: grow the run
        while lo > 0 and same[lo - 1]:
            lo -= 1
        while hi < len(cand) - 1 and same[hi + 1]:
            hi += 1
        mid = 0.5 * (cand[lo] + cand[hi])                   # a flat minimum: its middle
        e_mid, j_mid = _residuals(np.array([mid]), frames, rate, t, self.match)
        if abs(e_mid.clip(max=cap).sum() - cost[best]) < 1e-12:
            cand, err, j, cost, best = np.array([mid]), e_mid, j_mid, np.array([cost[best]]), 0
        self.t1_s_ = float(cand[best])
        self.offset_s_ = self.t1_s_ - frames[0] / rate
        self.cost_s_ = float(cost[best])
        ok = np.flatnonzero(err[best] < cap)
        self.pairs_ = np.stack([ok, j[best][ok]], axis=1)
        self.residual_s_ = self.t1_s_ + dt[ok] - t[j[best][ok]]
        self.equal_load_s_ = t + float(self.lead_s)
        self.offset_coarse_s_ = self.offset_s_
        self.stance_residual_s_ = np.zeros(0)
        self.step_shift_ = 0
        if steps is not None:
            if not isinstance(keypoints, Keypoints2D):
                raise InvalidInput("steps need keypoints, not a distance array",
                                   source=_SOURCE, field="steps")
            self._refine(keypoints, steps)
        return self

    def _refine(self, keypoints: Keypoints2D, steps) -> None:
        """The stance refinement of the coarse clock (:func:`refine_offset`)."""
        found = refine_offset(self.offset_s_, keypoints, steps,
                              speed_fraction=self.speed_fraction,
                              cutoff_hz=self.stance_cutoff_hz,
                              window_s=self.refine_window_s,
                              max_stance_error_s=self.max_stance_error_s,
                              bounds_s=None if self.t1_bounds_s is None else
                              tuple(v - self.frames_[0] / self.rate_hz_
                                    for v in sorted(self.t1_bounds_s)))
        if found is not None:
            self.offset_s_, self.step_shift_, self.stance_residual_s_ = found
            self.t1_s_ = self.offset_s_ + self.frames_[0] / self.rate_hz_

    def camera_to_walkway_s(self, frames: np.ndarray | float) -> np.ndarray:
        """Walkway time of camera frame indices ``frames`` (any shape, sub-frame ok)."""
        return self.offset_s_ + np.asarray(frames, float) / self.rate_hz_
