"""The comparison methods of seed 001, Table III: the features of its refs [7] and [11].

- **SVM-[7]**: an SVM on the quantitative gait features {step length, gait cycle
  time, gait symmetry measure} (:func:`step_features`; :class:`StepSVC`).
- **BiLSTM-[11]**: a BiLSTM on the seven joint angles {left hip, right hip, left knee,
  right knee, left ankle, right ankle, two feet} (seed 001 §IV.A lists them;
  :func:`seven_angles`).

Definitions of the seven angles (3D, from joint centres, degrees), our reading of
[11]'s names: hip angle = angle between the trunk's downward direction
(``neck → mid_hip``) and the thigh (``hip → knee``): 0 when the thigh hangs along the
trunk; knee angle = Table I's θ_knee (thigh–shank); ankle angle = Table I's θ_ankle
(shank–foot); two-feet angle = angle between the left and right foot vectors
(``heel → toe``) in the floor plane, signed positive when the toes point apart
(out-toeing widens it, in-toeing narrows it).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.impute import SimpleImputer
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC

from gaitscope.data.angles import Angles
from gaitscope.data.events import Events
from gaitscope.data.motion import Motion
from gaitscope.data.trial import Trial
from gaitscope.errors import InvalidInput
from gaitscope.gait.parameters import spatiotemporal, symmetry_index

__all__ = ["SEVEN_ANGLES", "STEP_FEATURES", "seven_angles", "step_features", "StepSVC"]

SEVEN_ANGLES = ("hip_angle_l", "hip_angle_r", "knee_angle_l", "knee_angle_r", "ankle_angle_l",
                "ankle_angle_r", "feet_angle")
"""Names of ref. [11]'s seven joint angles, in seed 001's order."""

STEP_FEATURES = ("step_length_m", "cycle_time_s", "step_length_symmetry_pct")
"""Ref. [7]'s three gait features as used here (mean over both sides; Robinson SI)."""


def _angle(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.arctan2(np.linalg.norm(np.cross(u, v), axis=-1), np.einsum("...j,...j", u, v))


def seven_angles(motion: Motion, *, floor_normal: Sequence[float] = (0.0, 0.0, 1.0)) -> Angles:
    """Ref. [11]'s seven joint angles per frame (definitions: module notes).

    Parameters
    ----------
    motion
        Joint centres ``(frames, points, 3)``, metres, with ``neck``, ``mid_hip`` and
        ``hip/knee/ankle/heel/toe`` of both sides.
    floor_normal
        Up normal of the floor ``(3,)`` in ``motion``'s frame.

    Returns
    -------
    Angles
        ``(frames, 7)`` degrees, columns :data:`SEVEN_ANGLES`; NaN where a point is
        missing.
    """
    need = ["neck", "mid_hip"] + [f"{p}_{s}" for p in ("hip", "knee", "ankle", "heel", "toe")
                                  for s in "lr"]
    missing = [n for n in need if n not in motion]
    if missing:
        raise InvalidInput(f"needs points {missing}", source="classify.baselines",
                           field="motion")
    n = np.asarray(floor_normal, dtype=float)
    n = n / np.linalg.norm(n)
    down = motion["mid_hip"] - motion["neck"]
    cols = {}
    for s in "lr":
        thigh = motion[f"knee_{s}"] - motion[f"hip_{s}"]
        shank = motion[f"ankle_{s}"] - motion[f"knee_{s}"]
        foot = motion[f"toe_{s}"] - motion[f"heel_{s}"]
        cols[f"hip_angle_{s}"] = _angle(down, thigh)
        cols[f"knee_angle_{s}"] = _angle(thigh, shank)
        cols[f"ankle_angle_{s}"] = _angle(shank, foot)
    fl = motion["toe_l"] - motion["heel_l"]
    fr = motion["toe_r"] - motion["heel_r"]
    fl = fl - np.outer(fl @ n, n)
    fr = fr - np.outer(fr @ n, n)
    # signed: positive when the right foot points right of the left foot (toes apart)
    cols["feet_angle"] = np.arctan2(np.cross(fr, fl) @ n, np.einsum("fj,fj->f", fl, fr))
    deg = np.degrees(np.column_stack([cols[k] for k in SEVEN_ANGLES]))
    return Angles(deg, SEVEN_ANGLES, motion.rate_hz, t0_s=motion.t0_s)


def step_features(trial: Trial, events: Events) -> np.ndarray:
    """Ref. [7]'s gait features of one trial: :data:`STEP_FEATURES`.

    Parameters
    ----------
    trial
        A Trial whose motion has heels, toes and a pelvis point
        (:func:`gaitscope.gait.parameters.spatiotemporal`).
    events
        Its heel strikes and toe offs.

    Returns
    -------
    numpy.ndarray
        ``(3,)``: mean step length (m), mean gait cycle (stride) time (s), symmetry
        index of the side means of step length (percent); NaN where not computable.
    """
    st = spatiotemporal(trial, events=events)
    step = [st.per_side[s]["step_length_m"][0] for s in "LR"]
    cycle = [st.per_side[s]["stride_time_s"][0] for s in "LR"]
    with np.errstate(invalid="ignore"):
        return np.array([np.nanmean(step) if np.isfinite(step).any() else np.nan,
                         np.nanmean(cycle) if np.isfinite(cycle).any() else np.nan,
                         symmetry_index(step[1], step[0])])


class StepSVC(ClassifierMixin, BaseEstimator):
    """SVM-[7]: RBF SVM (one-against-one) on :func:`step_features`.

    The features (metres, seconds, percent) are imputed (median of the training set,
    for a missing symmetry index) and standardised before the RBF kernel, so that
    ``gamma`` applies to unit-variance features.

    Parameters
    ----------
    gamma
        RBF kernel width ``γ`` of ``exp(−γ ‖x − x'‖²)`` on standardised features
        (``"scale"``: scikit-learn's ``1 / (n_features · Var)``).
    C
        Soft-margin penalty.

    Attributes
    ----------
    classes_ : numpy.ndarray
        Class labels.
    pipeline_ : sklearn.pipeline.Pipeline
        Imputer → scaler → SVC, fitted.
    """

    def __init__(self, gamma: float | str = "scale", C: float = 1.0) -> None:
        self.gamma = gamma
        self.C = C

    def fit(self, X: np.ndarray, y: np.ndarray) -> StepSVC:
        """Fit on ``X (n_samples, 3)`` and labels ``y (n_samples,)``; returns ``self``."""
        X = _table(X)
        self.pipeline_ = make_pipeline(SimpleImputer(strategy="median"), StandardScaler(),
                                       SVC(kernel="rbf", gamma=self.gamma, C=self.C,
                                           decision_function_shape="ovo"))
        self.pipeline_.fit(X, np.asarray(y))
        self.classes_ = self.pipeline_.classes_
        return self

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Labels ``(n_samples,)`` of ``X (n_samples, 3)``."""
        return self.pipeline_.predict(_table(X))


def _table(X: np.ndarray) -> np.ndarray:
    X = np.asarray(X, dtype=float)
    if X.ndim != 2:
        raise InvalidInput(f"expected (n_samples, n_features), got shape {X.shape}",
                           source="classify.baselines", field="X")
    return X
