"""Synchronising unsynchronised cameras: the dropped object, then the gait itself.

Seed 002 §5.1.4: "the subject was given an object hanging from a string to drop before
he starts walking", and corresponding images were matched "starting from the image
indicating the hand held object falling".  :class:`DropSync` finds that instant in each
camera with sub-frame precision by fitting the free-fall parabola to the ball's image
track; :func:`refine_offsets` then polishes the offsets by cross-correlating the 2D
speeds of the tracked markers; :func:`resample_to_common` puts every camera on camera
0's clock.

Clock convention: ``offsets_s[c]`` is the start of camera ``c``'s clock read on camera
0's clock, so a sample taken at local time ``τ`` by camera ``c`` happened at time
``τ + offsets_s[c]`` for camera 0 (``offsets_s[0] = 0``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gaitscope.data import Keypoints2D
from gaitscope.data.timeseries import resample_linear
from gaitscope.data.validate import positive_finite
from gaitscope.errors import InvalidInput
from gaitscope.filters import mask_groups, true_runs

__all__ = ["DropSync", "refine_offsets", "resample_to_common"]

_MIN_TRACK_FRAMES = 8
_MIN_STEP = 0.01  # late in the fall a frame moves more than this fraction of it
_MIN_REBOUND = 0.03  # a rebound must rise this fraction of the fall to be fitted


# -- input checks ------------------------------------------------------------------------
def _check_keypoints(keypoints: object, owner: str) -> Keypoints2D:
    if not isinstance(keypoints, Keypoints2D):
        raise InvalidInput(f"expected Keypoints2D, got {type(keypoints).__name__}",
                           source=owner, field="keypoints")
    return keypoints


def _check_rates(keypoints: Keypoints2D, rate_hz: float | Sequence[float], owner: str) -> float:
    """One rate per camera (or one for all); each must equal ``keypoints.rate_hz``."""
    rates = np.atleast_1d(np.asarray(rate_hz, dtype=float))
    if rates.ndim != 1 or rates.size not in (1, keypoints.n_cameras):
        raise InvalidInput(f"expected one rate or {keypoints.n_cameras} (one per camera), "
                           f"got {np.asarray(rate_hz).tolist()}", source=owner, field="rate_hz")
    rates = np.broadcast_to(rates, (keypoints.n_cameras,))
    for name, rate in zip(keypoints.camera_names, rates, strict=True):
        positive_finite(rate, f"camera {name!r}", "rate_hz")
        if abs(rate - keypoints.rate_hz) > 1e-9 * keypoints.rate_hz:
            raise InvalidInput(f"rate {rate:g} Hz does not match the tracks' "
                               f"{keypoints.rate_hz:g} Hz (all cameras must share one rate)",
                               source=f"camera {name!r}", field="rate_hz")
    return float(keypoints.rate_hz)


def _check_offsets(keypoints: Keypoints2D, offsets_s: object, owner: str) -> np.ndarray:
    off = np.asarray(offsets_s, dtype=float).reshape(-1)
    if off.shape != (keypoints.n_cameras,):
        raise InvalidInput(f"expected {keypoints.n_cameras} offsets (one per camera), got "
                           f"{off.size}", source=owner, field="offsets_s")
    for name, value in zip(keypoints.camera_names, off, strict=True):
        if not np.isfinite(value):
            raise InvalidInput(f"offset must be finite, got {value!r}",
                               source=f"camera {name!r}", field="offsets_s")
    return off


# -- the dropped object ------------------------------------------------------------------
class DropSync:
    """Camera offsets from the instant a hand-held object is released (seed 002 §5.1.4).

    While held, the object's image is still; once released it falls freely, so its
    image height follows ``v(t) = v0 + a·τ²`` with ``τ = max(t − t_release, 0)`` (``a`` is
    gravity projected into the image: the fall is vertical, at constant depth).  The
    release is found to sub-frame precision by least squares over the held phase and the
    fall up to the frame before the lowest point.  Where the object is seen to rebound,
    the fit is extended through the first impact and hop (same ``a``, rebound speed
    free), which also times the impact, a second, sharper event common to all cameras.
    Each camera's offset is the best linear unbiased combination of the release and
    impact differences, weighted by the fits' covariances.

    Parameters
    ----------
    point
        Name of the tracked object's keypoint; default the first keypoint.
    hold_window_s
        At most this much of the held phase before the fall is used.
    min_fall_px
        The image displacement that counts as a fall; smaller motions raise
        :class:`InvalidInput`.

    Attributes
    ----------
    release_s_ : numpy.ndarray
        ``(cameras,)``: release time on each camera's own clock, seconds.
    impact_s_ : numpy.ndarray
        ``(cameras,)``: first floor contact on each camera's own clock (NaN where no
        rebound is seen).
    offsets_s_ : numpy.ndarray
        ``(cameras,)``: start of each camera's clock on camera 0's clock, seconds
        (``offsets_s_[0] = 0``).
    residual_px_ : numpy.ndarray
        ``(cameras,)``: RMS residual of the fit (hold, fall and, where seen, the first
        rebound), pixels.
    """

    def __init__(self, *, point: str | None = None, hold_window_s: float = 0.4,
                 min_fall_px: float = 10.0) -> None:
        self.point = point
        self.hold_window_s = hold_window_s
        self.min_fall_px = min_fall_px

    def fit(self, drop_tracks: Keypoints2D, rate_hz: float | Sequence[float]) -> DropSync:
        """Find the release in every camera.

        Parameters
        ----------
        drop_tracks
            The object's pixels, ``xy`` of shape ``(cameras, frames, points, 2)``; frame
            ``k`` of every camera at its local time ``t0_s + k / rate_hz``.
        rate_hz
            Frame rate, one for all cameras or one per camera; must match the tracks.

        Returns
        -------
        DropSync
            ``self``, with ``release_s_``, ``impact_s_``, ``offsets_s_`` and
            ``residual_px_``.
        """
        owner = "DropSync.fit"
        kp = _check_keypoints(drop_tracks, owner)
        rate = _check_rates(kp, rate_hz, owner)
        hold_s = positive_finite(self.hold_window_s, "DropSync", "hold_window_s")
        min_fall = positive_finite(self.min_fall_px, "DropSync", "min_fall_px")
        p = 0 if self.point is None else kp.index(self.point)
        events, covs, rms = [], [], []
        for c, name in enumerate(kp.camera_names):
            e, cov, r = _drop_events(kp.xy[c, :, p], kp.t0_s, rate, hold_s, min_fall,
                                     f"camera {name!r}")
            events.append(e)
            covs.append(cov)
            rms.append(r)
        events = np.array(events)
        self.release_s_ = events[:, 0]
        self.impact_s_ = events[:, 1]
        self.offsets_s_ = np.array([_combine(events[0] - events[c], covs[0] + covs[c])
                                    for c in range(kp.n_cameras)])
        self.residual_px_ = np.array(rms)
        return self


def _combine(diff: np.ndarray, cov: np.ndarray) -> float:
    """Best linear unbiased estimate of one shift measured twice, ``diff (2,)`` ± ``cov``."""
    if not np.isfinite(diff[1]) or not np.isfinite(cov).all():
        return float(diff[0])
    w = np.linalg.solve(cov + 1e-18 * np.eye(2), np.ones(2))
    return float(w @ diff / w.sum())


def _drop_events(xy: np.ndarray, t0_s: float, rate_hz: float, hold_s: float,
                 min_fall_px: float, source: str) -> tuple[np.ndarray, np.ndarray, float]:
    """Release and first-impact times (local clock) of one camera's track ``(frames, 2)``.

    Returns the times ``(2,)`` (impact NaN when no rebound is seen), their covariance
    ``(2, 2)`` from the fit's Jacobian, and the RMS residual in pixels.
    """
    from scipy.optimize import least_squares  # slow to import: on use

    valid = np.isfinite(xy).all(axis=1)
    if valid.sum() < _MIN_TRACK_FRAMES:
        raise InvalidInput(f"the object's track has {int(valid.sum())} valid frames, need at "
                           f"least {_MIN_TRACK_FRAMES}", source=source, field="drop_tracks")
    frames = np.flatnonzero(valid)
    v = xy[frames, 1]                                    # image y grows downwards
    drop = v - v[0]
    if drop.max() < min_fall_px:
        raise InvalidInput(f"the object never falls (largest downward motion "
                           f"{drop.max():.1f} px < {min_fall_px:g} px)", source=source,
                           field="drop_tracks")
    late = int(np.argmax(drop >= 0.8 * drop.max()))      # well into the first fall
    onset = int(np.argmax(drop >= 0.1 * drop.max()))
    peak = late
    while peak + 1 < len(v) and v[peak + 1] - v[peak] > _MIN_STEP * drop.max():
        peak += 1                                        # the last falling step: impact
    start = max(0, onset - int(np.ceil(hold_s * rate_hz)))
    if peak - 1 - onset < 3 or onset - start < 3:
        raise InvalidInput("too few frames before or during the fall to fit it",
                           source=source, field="drop_tracks")
    t = t0_s + frames / rate_hz
    # 1) release alone: the hold and the fall up to the frame before the lowest one
    fall = slice(start, peak)
    tr, p0, a = _release_fit(t[fall], v[fall], t0_s + frames[late] / rate_hz, rate_hz)
    # 2) jointly with the first rebound, if one is seen: hold, fall, impact, hop
    apex = peak + 1
    while apex + 1 < len(v) and v[apex + 1] < v[apex]:
        apex += 1                                        # top of the first hop
    hop_end = apex
    while hop_end + 1 < len(v) and v[hop_end + 1] > v[hop_end]:
        hop_end += 1                                     # may hold the second impact
    hop = slice(start, hop_end)
    if hop_end - peak < 4 or v[peak] - v[apex] < _MIN_REBOUND * drop.max():
        tau = t[fall] - tr
        resid = v[fall] - (p0 + a * np.clip(tau, 0, None) ** 2)
        sigma2 = float(resid @ resid) / max(resid.size - 3, 1)
        J = np.stack([np.ones_like(tau), np.clip(tau, 0, None) ** 2,
                      -2 * a * np.clip(tau, 0, None)], axis=1)
        var = sigma2 * np.linalg.pinv(J.T @ J)[2, 2]
        return (np.array([tr, np.nan]), np.array([[var, 0.0], [0.0, np.inf]]),
                float(np.sqrt(np.mean(resid ** 2))))
    ti0 = t[peak] - 0.5 / rate_hz
    up0 = max((v[peak] - v[peak + 1]) * rate_hz, 1.0)
    sol = least_squares(_bounce_residual, [p0, a, tr, ti0, up0], args=(t[hop], v[hop]),
                        x_scale=[1.0, abs(a), 1 / rate_hz, 1 / rate_hz, up0])
    resid = sol.fun
    sigma2 = float(resid @ resid) / max(resid.size - 5, 1)
    cov = sigma2 * np.linalg.pinv(sol.jac.T @ sol.jac)[2:4, 2:4]
    return sol.x[2:4].copy(), cov, float(np.sqrt(np.mean(resid ** 2)))


def _release_fit(t: np.ndarray, v: np.ndarray, t_late: float,
                 rate_hz: float) -> tuple[float, float, float]:
    """Fit ``v = p0 + a·max(t − t_release, 0)²``; returns ``(t_release, p0, a)``."""
    from scipy.optimize import minimize_scalar  # slow to import: on use

    def cost(tr: float) -> float:
        return _fall_fit(t, v, tr)[0]

    step = 0.1 / rate_hz
    grid = np.arange(t[0], t_late, step)
    costs = np.array([cost(tr) for tr in grid])
    best = float(grid[np.argmin(costs)])
    res = minimize_scalar(cost, bounds=(best - step, best + step), method="bounded",
                          options={"xatol": 1e-7})
    tr = float(res.x) if res.fun <= costs.min() else best
    p0, a = _fall_fit(t, v, tr)[1]
    return tr, float(p0), float(a)


def _fall_fit(t: np.ndarray, v: np.ndarray, tr: float) -> tuple[float, np.ndarray]:
    """Least-squares fit of ``p0 + a τ²``; returns (sum of squares, ``(p0, a)``)."""
    tau2 = np.clip(t - tr, 0.0, None) ** 2
    A = np.stack([np.ones_like(tau2), tau2], axis=1)
    coef, *_ = np.linalg.lstsq(A, v, rcond=None)
    return float(((A @ coef - v) ** 2).sum()), coef


def _bounce_residual(theta: np.ndarray, t: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Hold, free fall from ``tr``, impact at ``ti``, rebound at ``up`` px/s; same ``a``."""
    p0, a, tr, ti, up = theta
    fall = p0 + a * np.clip(t - tr, 0.0, None) ** 2
    vi = p0 + a * max(ti - tr, 0.0) ** 2
    s = t - ti
    return np.where(s < 0, fall, vi - up * s + a * s ** 2) - v


# -- speed cross-correlation -------------------------------------------------------------
def _speed(xy: np.ndarray, rate_hz: float) -> np.ndarray:
    """2D speed by central differences, ``(frames, points, 2)`` → ``(frames, points)``, px/s."""
    s = np.full(xy.shape[:2], np.nan)
    if xy.shape[0] >= 3:
        s[1:-1] = np.linalg.norm(xy[2:] - xy[:-2], axis=-1) * rate_hz / 2
    return s


def _interp_cubic(values: np.ndarray, new_x: np.ndarray) -> np.ndarray:
    """Cubic interpolation of ``values (n, m)`` sampled at ``0..n−1`` onto ``new_x (k,)``.

    NaN-aware: a new sample is NaN unless the four samples around it are all valid.
    """
    from scipy.interpolate import CubicSpline  # slow to import: on use

    n, m = values.shape
    out = np.full((new_x.size, m), np.nan)
    base = np.floor(new_x).astype(int)
    inside = (new_x >= 1) & (new_x <= n - 2)
    idx = np.clip(base[:, None] + np.arange(-1, 3), 0, n - 1)
    valid = np.isfinite(values)
    x = np.arange(n)
    for j in range(m):
        ok = valid[:, j]
        if ok.sum() < 4:
            continue
        filled = np.interp(x, x[ok], values[ok, j])
        keep = inside & ok[idx].all(axis=1)
        if keep.any():
            out[keep, j] = CubicSpline(x, filled)(new_x[keep])
    return out


def _correlation(ref: np.ndarray, other: np.ndarray, min_samples: int) -> float:
    """Normalised cross-correlation of per-point demeaned signals ``(n, m)``, NaN-aware.

    Points with larger speed variations (the feet) weigh more: they time best.
    """
    ok = np.isfinite(ref) & np.isfinite(other)
    n = ok.sum(axis=0)
    use = n >= min_samples
    if not use.any():
        return np.nan
    a = np.where(ok, ref, 0.0)[:, use]
    b = np.where(ok, other, 0.0)[:, use]
    ok, n = ok[:, use], n[use]
    a = np.where(ok, a - a.sum(0) / n, 0.0)
    b = np.where(ok, b - b.sum(0) / n, 0.0)
    den = np.sqrt((a * a).sum() * (b * b).sum())
    return float((a * b).sum() / den) if den > 0 else np.nan


def refine_offsets(keypoints: Keypoints2D, rate_hz: float | Sequence[float],
                   offsets_s: Sequence[float] | np.ndarray, *, search_s: float = 0.06,
                   upsample: int = 10, min_samples: int = 20) -> np.ndarray:
    """Refine camera offsets to sub-frame precision from the markers' 2D speeds.

    The speed of every tracked point (central differences, px/s) is computed in every
    camera.  For camera ``c`` the offset is varied over ``offsets_s[c] ± search_s`` in
    steps of ``1 / (upsample · rate_hz)``; its speeds are interpolated (cubic, NaN-aware)
    at camera 0's sample times and correlated with camera 0's (normalised
    cross-correlation of the per-point demeaned speeds over all common samples, so the
    fast-moving feet weigh most).  The peak is located by a parabola through
    the best step and its neighbours.  Speeds, unlike positions, look alike from every
    viewpoint up to a scale, which the correlation ignores.

    Parameters
    ----------
    keypoints
        ``xy`` of shape ``(cameras, frames, points, 2)``, each camera on its own clock.
    rate_hz
        Frame rate, one for all cameras or one per camera; must match ``keypoints``.
    offsets_s
        ``(cameras,)``: initial offsets (e.g. :attr:`DropSync.offsets_s_`), seconds.
    search_s
        Half-width of the search around each initial offset, seconds.
    upsample
        Lag steps per frame.
    min_samples
        Points with fewer common valid samples are left out of the correlation.

    Returns
    -------
    numpy.ndarray
        ``(cameras,)``: refined offsets; camera 0 keeps its given value.
    """
    owner = "refine_offsets"
    kp = _check_keypoints(keypoints, owner)
    rate = _check_rates(kp, rate_hz, owner)
    off = _check_offsets(kp, offsets_s, owner)
    search = positive_finite(search_s, owner, "search_s")
    up = int(positive_finite(upsample, owner, "upsample"))
    if up != upsample:
        raise InvalidInput(f"expected a whole number ≥ 1, got {upsample!r}", source=owner,
                           field="upsample")
    speeds = [_speed(kp.xy[c], rate) for c in range(kp.n_cameras)]
    ref = speeds[0]
    for c, name in enumerate(kp.camera_names):
        if not np.isfinite(speeds[c]).any():
            raise InvalidInput("no point is tracked in two neighbouring frames",
                               source=f"camera {name!r}", field="keypoints")
    out = off.copy()
    frames0 = np.arange(kp.n_frames)
    step = 1.0 / (up * rate)
    lags = np.arange(-np.ceil(search / step), np.ceil(search / step) + 1) * step
    for c in range(1, kp.n_cameras):
        rel = off[c] - off[0]
        # camera-0 frame k is camera c's fractional frame k − (offset · rate)
        scores = np.array([_correlation(ref, _interp_cubic(speeds[c], frames0 - (rel + d) * rate),
                                        min_samples) for d in lags])
        if not np.isfinite(scores).any():
            raise InvalidInput("no common samples with camera 0 within the search range",
                               source=f"camera {kp.camera_names[c]!r}", field="offsets_s")
        i = int(np.nanargmax(scores))
        frac = 0.0
        if 0 < i < len(lags) - 1 and np.isfinite(scores[i - 1:i + 2]).all():
            y0, y1, y2 = scores[i - 1:i + 2]
            den = y0 - 2 * y1 + y2
            frac = 0.5 * (y0 - y2) / den if den < 0 else 0.0
        out[c] = off[0] + rel + lags[i] + frac * step
    return out


# -- one time base -----------------------------------------------------------------------
def _resample_cubic(values: np.ndarray, times_s: np.ndarray, new_times_s: np.ndarray
                    ) -> np.ndarray:
    """Interpolate ``values (n, ...)`` sampled at ``times_s`` onto ``new_times_s`` by cubic
    splines through each run of valid samples (time axis first).

    Gaps are not bridged: a new time inside a run of at least 4 valid samples gets the
    run's not-a-knot cubic spline (error of order h⁴ times the fourth derivative,
    against linear interpolation's h² f''/8); runs of 2–3 samples are interpolated
    linearly, single samples kept only at their own time; anything else is NaN.
    Columns sharing a NaN pattern are solved together.
    """
    from scipy.interpolate import CubicSpline  # slow to import: on use

    v = np.asarray(values, dtype=float)
    t = np.asarray(times_s, dtype=float)
    tn = np.asarray(new_times_s, dtype=float)
    flat = v.reshape(v.shape[0], -1)
    out = np.full((tn.shape[0], flat.shape[1]), np.nan)
    eps = 1e-9 * (t[-1] - t[0]) if t.shape[0] > 1 else 0.0
    for cols, mask in mask_groups(np.isfinite(flat)):
        for a, b in zip(*true_runs(mask), strict=True):
            inside = (tn >= t[a] - eps) & (tn <= t[b - 1] + eps)
            if not inside.any():
                continue
            x = np.clip(tn[inside], t[a], t[b - 1])
            seg = flat[a:b][:, cols]
            if b - a == 1:
                out[np.ix_(inside, cols)] = seg[0]
            elif b - a < 4:
                out[np.ix_(inside, cols)] = resample_linear(seg, t[a:b], x)
            else:
                out[np.ix_(inside, cols)] = CubicSpline(t[a:b], seg)(x)
    # a new time on a sample keeps that sample exactly (no spline rounding)
    if t.shape[0]:
        k = np.clip(np.searchsorted(t, tn), 0, t.shape[0] - 1)
        k = np.where((k > 0) & (np.abs(t[k - 1] - tn) < np.abs(t[k] - tn)), k - 1, k)
        on = np.abs(t[k] - tn) <= eps
        out[on] = np.where(np.isfinite(flat[k[on]]), flat[k[on]], out[on])
    return out.reshape((tn.shape[0],) + v.shape[1:])


def resample_to_common(keypoints: Keypoints2D, offsets_s: Sequence[float] | np.ndarray,
                       rate_hz: float | Sequence[float], *,
                       target_rate_hz: float | None = None, method: str = "cubic"
                       ) -> Keypoints2D:
    """Put every camera on camera 0's clock by interpolation (NaN not bridged).

    The common samples are at ``t0_s + j / target_rate_hz`` on camera 0's clock (so
    camera 0's own frames are kept exactly when the rate is unchanged), spanning from the
    earliest to the latest time any camera recorded; outside a camera's recording its
    samples are NaN.

    Parameters
    ----------
    keypoints
        ``xy`` of shape ``(cameras, frames, points, 2)``, each camera on its own clock.
    offsets_s
        ``(cameras,)``: start of each camera's clock on camera 0's clock, seconds.
    rate_hz
        Frame rate, one for all cameras or one per camera; must match ``keypoints``.
    target_rate_hz
        Rate of the common time base; default ``rate_hz``.
    method
        ``"cubic"``: splines through each run of valid samples (runs of 2–3 samples
        linearly); ``"linear"``.  At 50 Hz, linear interpolation of a foot marker's
        track errs by up to ~1 px around heel strike and toe off (``h² f''/8``), which
        a narrow stereo baseline turns into centimetres of depth; cubic splines remove
        nearly all of it (``bench/stereo_twin.py``).  Confidences are always linear.

    Returns
    -------
    Keypoints2D
        ``(cameras, frames', points, 2)`` at ``target_rate_hz`` with ``t0_s`` the first
        common sample time (camera 0's clock); confidences are interpolated likewise.
    """
    owner = "resample_to_common"
    kp = _check_keypoints(keypoints, owner)
    rate = _check_rates(kp, rate_hz, owner)
    off = _check_offsets(kp, offsets_s, owner)
    off = off - off[0]
    if kp.n_frames == 0:
        raise InvalidInput("no frames to resample", source=owner, field="keypoints")
    target = rate if target_rate_hz is None else positive_finite(target_rate_hz, owner,
                                                                  "target_rate_hz")
    local = kp.t0_s + np.arange(kp.n_frames) / rate
    start, stop = local[0] + off.min(), local[-1] + off.max()
    j0 = int(np.ceil((start - kp.t0_s) * target - 1e-9))
    j1 = int(np.floor((stop - kp.t0_s) * target + 1e-9))
    common = kp.t0_s + np.arange(j0, j1 + 1) / target
    if method not in ("cubic", "linear"):
        raise InvalidInput(f"expected 'cubic' or 'linear', got {method!r}", source=owner,
                           field="method")
    interp = _resample_cubic if method == "cubic" else resample_linear
    xy = np.stack([interp(kp.xy[c], local + off[c], common) for c in range(kp.n_cameras)])
    conf = np.stack([resample_linear(kp.confidence[c], local + off[c], common)
                     for c in range(kp.n_cameras)])
    return Keypoints2D(xy, conf, kp.names, target, kp.camera_names, float(common[0]))
