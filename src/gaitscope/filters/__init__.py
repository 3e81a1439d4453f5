"""Signal filters for trajectories: zero-lag Butterworth, gap filling, Kalman + RTS smoothing.

- :func:`lowpass`: zero-lag (forward-backward) Butterworth low-pass of an array, designed
  at the cutoff itself, NaN-aware (each finite run on its own);
- :func:`butterworth`: the biomechanics form on top of it (zero-lag order, Winter's
  cutoff correction, :class:`~gaitscope.data.Motion` / :class:`~gaitscope.data.Angles`
  kept);
- :func:`fill_gaps`: spline filling of short interior gaps, with a mask of what was
  filled;
- :class:`KalmanSmoother`: per-point constant-velocity Kalman filter that predicts
  through missing detections (seed 001 §II.A), a Rauch–Tung–Striebel smoother, and a
  frame-by-frame online form;
- :func:`true_runs` and :func:`mask_groups`: the runs of ``True`` in a 1-D mask, and the
  columns of a ``(time, columns)`` mask grouped by pattern (the helpers the filters
  share with the stages that work run by run).
"""

from gaitscope.filters._butterworth import butterworth, corrected_cutoff_hz, lowpass
from gaitscope.filters._common import mask_groups, true_runs
from gaitscope.filters._gaps import GapFill, fill_gaps
from gaitscope.filters._kalman import KalmanSmoother

__all__ = ["GapFill", "KalmanSmoother", "butterworth", "corrected_cutoff_hz", "fill_gaps",
           "lowpass", "mask_groups", "true_runs"]
