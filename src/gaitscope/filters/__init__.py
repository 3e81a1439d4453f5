"""Signal filters for trajectories: zero-lag Butterworth, gap filling, Kalman + RTS smoothing.

- :func:`butterworth`: zero-lag low-pass, NaN-aware (each finite run on its own);
- :func:`fill_gaps`: spline filling of short interior gaps, with a mask of what was
  filled;
- :class:`KalmanSmoother`: per-point constant-velocity Kalman filter that predicts
  through missing detections (seed 001 §II.A), a Rauch–Tung–Striebel smoother, and a
  frame-by-frame online form.
"""

from gaitscope.filters._butterworth import butterworth, corrected_cutoff_hz
from gaitscope.filters._gaps import GapFill, fill_gaps
from gaitscope.filters._kalman import KalmanSmoother

__all__ = ["GapFill", "KalmanSmoother", "butterworth", "corrected_cutoff_hz", "fill_gaps"]
