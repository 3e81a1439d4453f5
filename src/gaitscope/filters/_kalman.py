"""Per-point constant-velocity Kalman filter, RTS smoother and online tracker (seed 001)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from gaitscope.data.motion import Motion
from gaitscope.data.validate import positive_finite
from gaitscope.errors import InvalidInput

__all__ = ["KalmanSmoother"]

_OWNER = "filters.KalmanSmoother"
#: Prior variance of the velocity at a track's first measurement, (m/s)^2: effectively
#: diffuse (its pull on the estimates is of order R / (V0 dt^2) ~ 1e-7 after one step)
#: yet small enough that the covariance updates lose no meaningful precision.
_DIFFUSE_VELOCITY_VAR = 1e6


class KalmanSmoother:
    """Constant-velocity Kalman filter and Rauch–Tung–Striebel smoother per 3D point.

    Seed 001 §II.A: one Kalman filter per joint, state = 3D position and velocity, used
    to predict joints whose detection is lost and to smooth the trajectories.  Each
    axis of each point is an independent two-state filter ``x = (p, v)`` with

    - transition ``x_k = F x_{k-1} + w``, ``F = [[1, dt], [0, 1]]``;
    - white-noise acceleration of spectral density ``q`` (``process_noise``):
      ``Q = q [[dt³/3, dt²/2], [dt²/2, dt]]``;
    - measurement ``z = p + n``, ``n ~ N(0, σ² / confidence)``.

    Filtering and smoothing are vectorised over points and axes (the loop runs over
    frames only).  A NaN measurement (lost detection) is skipped: the filter predicts
    through it.  A track starts at the point's first measurement (position from it,
    velocity from a diffuse prior); before that, and more than ``max_predict_s`` after
    the last measurement, estimates are NaN (the state is still propagated).

    Parameters
    ----------
    process_noise
        Acceleration spectral density ``q``, m²/s³, ≥ 0: a scalar or one per point
        ``(points,)``.  Larger follows fast movement more closely; 0 fits a straight
        line at constant speed.
    measurement_noise_m
        Standard deviation ``σ`` of a measurement, metres, > 0: a scalar, per point
        ``(points,)`` or per point and axis ``(points, 3)`` (e.g. noisier depth).
    max_predict_s
        Longest prediction reported after the last measurement, seconds (``None``:
        unlimited).

    Attributes
    ----------
    filtered_, smoothed_ : Motion
        Forward (causal) and RTS-smoothed positions, ``(frames, points, 3)``.
    smoothed_velocity_ : numpy.ndarray
        Smoothed velocities, ``(frames, points, 3)``, m/s.
    filtered_cov_, smoothed_cov_ : numpy.ndarray
        Position covariances, ``(frames, points, 3, 3)``, m² (diagonal: the axes are
        independent); NaN where the estimate is.
    nis_ : numpy.ndarray
        Normalised innovation squared ``Σ_axes ν² / S`` per frame and point,
        ``(frames, points)``: χ² with 3 degrees of freedom when the model is right;
        NaN where the point was not measured on all three axes or its track had not
        started.
    state_, state_cov_ : numpy.ndarray
        Online state after the last frame: ``(points, 3, 2)`` (position, velocity) and
        ``(points, 3, 2, 2)``.
    last_nis_ : numpy.ndarray
        NIS of the last :meth:`update`, ``(points,)`` (for gating outliers online).

    Examples
    --------
    >>> m = Motion(np.linspace(0, 1, 31)[:, None, None] * np.ones((1, 1, 3)), ("a",), 30.0)
    >>> ks = KalmanSmoother(process_noise=0.0).smooth(m)
    >>> bool(np.allclose(ks.smoothed_.positions, m.positions))
    True

    Online, frame by frame:

    >>> tracker = KalmanSmoother().reset(n_points=1, rate_hz=30.0)
    >>> tracker.update(np.array([[0.0, 0.0, 1.0]])).shape
    (1, 3)
    """

    def __init__(self, process_noise: float | np.ndarray = 2.0,
                 measurement_noise_m: float | np.ndarray = 0.01, *,
                 max_predict_s: float | None = 0.5) -> None:
        self.process_noise = process_noise
        self.measurement_noise_m = measurement_noise_m
        self.max_predict_s = max_predict_s

    # -- online ----------------------------------------------------------------------
    def reset(self, n_points: int, rate_hz: float) -> KalmanSmoother:
        """Start online tracking of ``n_points`` points sampled at ``rate_hz``; returns self."""
        if not isinstance(n_points, int | np.integer) or n_points < 0:
            raise InvalidInput(f"expected an integer ≥ 0, got {n_points!r}", source=_OWNER,
                               field="n_points")
        dt = 1.0 / positive_finite(rate_hz, _OWNER, "rate_hz")
        q = self._broadcast(self.process_noise, (n_points,), "process_noise", zero_ok=True)
        sd = self._broadcast(self.measurement_noise_m, (n_points, 3), "measurement_noise_m")
        if self.max_predict_s is None:
            self._horizon_s = np.inf
        else:
            self._horizon_s = positive_finite(self.max_predict_s, _OWNER, "max_predict_s")
        self._n_points, self._dt, self._r = int(n_points), dt, sd**2
        self._F = np.array([[1.0, dt], [0.0, 1.0]])
        self._Q = q.reshape(-1, 1, 1, 1) * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
        self.state_ = np.zeros((n_points, 3, 2))
        self.state_cov_ = np.broadcast_to(np.eye(2), (n_points, 3, 2, 2)).copy()
        self._seen = np.zeros((n_points, 3), dtype=bool)
        self._since_s = np.full((n_points, 3), np.inf)
        self.n_updates_ = 0
        return self

    def update(self, measurement: np.ndarray, confidence: np.ndarray | None = None
               ) -> np.ndarray:
        """Advance one frame with a measurement; returns the filtered positions.

        Parameters
        ----------
        measurement
            Positions, shape ``(points, 3)``, metres; NaN where a point is lost.
        confidence
            Detection confidences in ``[0, 1]``, shape ``(points,)``; the measurement
            variance is ``σ² / confidence``, and 0 or NaN counts as lost.

        Returns
        -------
        numpy.ndarray
            Filtered positions ``(points, 3)``; NaN before a track starts and beyond
            ``max_predict_s`` of prediction.
        """
        if not hasattr(self, "_seen"):
            raise InvalidInput("call reset(n_points, rate_hz) before update()",
                               source=_OWNER, field="update")
        z = np.asarray(measurement, dtype=float)
        if z.shape != (self._n_points, 3):
            raise InvalidInput(f"expected shape ({self._n_points}, 3), got {z.shape}",
                               source=_OWNER, field="measurement")
        *_, self.last_nis_ = self._step(z, self._variance(confidence, (self._n_points,)))
        return self._report(self.state_[..., 0], self._valid())

    # -- batch -----------------------------------------------------------------------
    def smooth(self, motion: Motion, /, *, confidence: np.ndarray | None = None
               ) -> KalmanSmoother:
        """Filter forward and smooth backward (RTS) every point of ``motion``; returns self.

        Starts from :meth:`reset` and leaves the online state at the last frame, so
        :meth:`update` can carry on with the frames that follow.

        Parameters
        ----------
        motion
            Measured trajectories, ``(frames, points, 3)``, NaN where a detection is lost.
        confidence
            Optional detection confidences in ``[0, 1]``, shape ``(frames, points)``.
        """
        if not isinstance(motion, Motion):
            raise InvalidInput(f"expected a Motion, got {type(motion).__name__}",
                               source=_OWNER, field="motion")
        n, p = motion.n_frames, motion.n_points
        if confidence is not None:
            confidence = np.asarray(confidence, dtype=float)
            if confidence.shape != (n, p):
                raise InvalidInput(f"expected shape ({n}, {p}), got {confidence.shape}",
                                   source=_OWNER, field="confidence")
        self.reset(p, motion.rate_hz)
        x_p, P_p, x_f, P_f = (np.empty((n, p, 3, *s)) for s in ((2,), (2, 2), (2,), (2, 2)))
        valid = np.zeros((n, p, 3), dtype=bool)
        self.nis_ = np.full((n, p), np.nan)
        for k in range(n):
            r = self._variance(None if confidence is None else confidence[k], (p,))
            x_p[k], P_p[k], nis = self._step(motion.positions[k], r)
            self.nis_[k] = nis
            x_f[k], P_f[k], valid[k] = self.state_, self.state_cov_, self._valid()
        x_s, P_s = x_f.copy(), P_f.copy()
        inv_pred = _inv2(P_p)
        for k in range(n - 2, -1, -1):
            gain = P_f[k] @ self._F.T @ inv_pred[k + 1]
            x_s[k] += (gain @ (x_s[k + 1] - x_p[k + 1])[..., None])[..., 0]
            P_s[k] += gain @ (P_s[k + 1] - P_p[k + 1]) @ np.swapaxes(gain, -1, -2)
        self.filtered_ = replace(motion, positions=self._report(x_f[..., 0], valid))
        self.smoothed_ = replace(motion, positions=self._report(x_s[..., 0], valid))
        self.smoothed_velocity_ = self._report(x_s[..., 1], valid)
        self.filtered_cov_ = _diag3(self._report(P_f[..., 0, 0], valid))
        self.smoothed_cov_ = _diag3(self._report(P_s[..., 0, 0], valid))
        return self

    # -- internals -------------------------------------------------------------------
    def _step(self, z: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Predict (after the first frame) and update; returns the prediction and NIS."""
        x, P = self.state_, self.state_cov_
        if self.n_updates_:
            x = x @ self._F.T
            P = self._F @ P @ self._F.T + self._Q
            self._since_s = self._since_s + self._dt
        x_pred, P_pred = x, P
        measured = np.isfinite(z) & np.isfinite(r)
        z0 = np.where(measured, z, 0.0)
        r0 = np.where(measured, r, 1.0)
        s = P[..., 0, 0] + r0
        nu = z0 - x[..., 0]
        tracked = measured & self._seen
        gain = np.where(tracked[..., None], P[..., :, 0] / s[..., None], 0.0)
        x_new = x + gain * nu[..., None]
        P_new = P - gain[..., :, None] * P[..., None, 0, :]
        P_new = 0.5 * (P_new + np.swapaxes(P_new, -1, -2))
        start = measured & ~self._seen
        x_new[start] = np.stack([z0[start], np.zeros(start.sum())], axis=-1)
        P_new[start] = np.zeros((2, 2))
        P_new[start, 0, 0] = r0[start]
        P_new[start, 1, 1] = _DIFFUSE_VELOCITY_VAR
        P_new[~(self._seen | measured)] = np.eye(2)  # placeholder until the track starts
        self.state_, self.state_cov_ = x_new, P_new
        self._seen = self._seen | measured
        self._since_s = np.where(measured, 0.0, self._since_s)
        self.n_updates_ += 1
        terms = np.where(tracked, nu**2 / s, np.nan)
        nis = np.where(tracked.all(axis=-1), terms.sum(axis=-1, where=tracked), np.nan)
        return x_pred, P_pred, nis

    def _valid(self) -> np.ndarray:
        return self._seen & (self._since_s <= self._horizon_s + 1e-9)

    def _variance(self, confidence: np.ndarray | None, shape: tuple[int, ...]) -> np.ndarray:
        """Measurement variances ``(points, 3)``: σ² / confidence, NaN for 0 or NaN."""
        if confidence is None:
            return self._r
        c = np.asarray(confidence, dtype=float)
        if c.shape != shape:
            raise InvalidInput(f"expected shape {shape}, got {c.shape}", source=_OWNER,
                               field="confidence")
        if np.any((c < 0) | (c > 1)):  # NaN compares False: allowed, means lost
            raise InvalidInput("expected values in [0, 1] (NaN: lost)", source=_OWNER,
                               field="confidence")
        c = np.where(c > 0, c, np.nan)[:, None]
        with np.errstate(invalid="ignore"):
            return self._r / c

    def _broadcast(self, value: object, shape: tuple[int, ...], field: str, *,
                   zero_ok: bool = False) -> np.ndarray:
        try:
            arr = np.asarray(value, dtype=float)
            if arr.ndim == 1 and len(shape) == 2:  # one value per point, for all axes
                arr = arr[:, None]
            arr = np.broadcast_to(arr, shape).astype(float)
        except (TypeError, ValueError):
            raise InvalidInput(f"expected a number or an array broadcastable to {shape}, "
                               f"got {value!r}", source=_OWNER, field=field) from None
        bad = ~np.isfinite(arr) | (arr < 0 if zero_ok else arr <= 0)
        if bad.any():
            raise InvalidInput(f"expected finite values {'≥' if zero_ok else '>'} 0",
                               source=_OWNER, field=field)
        return arr

    @staticmethod
    def _report(values: np.ndarray, valid: np.ndarray) -> np.ndarray:
        return np.where(valid, values, np.nan)


def _inv2(m: np.ndarray) -> np.ndarray:
    """Inverse of symmetric 2×2 matrices, shape ``(..., 2, 2)``."""
    a, b, d = m[..., 0, 0], m[..., 0, 1], m[..., 1, 1]
    det = a * d - b * b
    return np.stack([np.stack([d, -b], -1), np.stack([-b, a], -1)], -2) / det[..., None, None]


def _diag3(var: np.ndarray) -> np.ndarray:
    """Diagonal 3×3 covariances from per-axis variances ``(..., 3)``."""
    out = np.zeros((*var.shape, 3))
    idx = np.arange(3)
    out[..., idx, idx] = var
    out[np.isnan(var).any(axis=-1)] = np.nan
    return out
