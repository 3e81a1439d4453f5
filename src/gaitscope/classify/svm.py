"""Statistical features with an SVM classifier (seed 001 §III.C.1).

Angle histograms (:class:`~gaitscope.classify.features.AngleHistogram`, N_b = 37 bins
over [−π, π]) → scaling → RBF SVM with γ = 10, one-against-one (scikit-learn's
:class:`~sklearn.svm.SVC`, which is one-against-one internally).

**Scaling.**  Each angle's histogram is a relative frequency (sums to 1), so the raw
30 × 37 vector has ``‖x − x'‖² ∈ [0, 60]``; with γ = 10 nearly every kernel value
would be ~0 and the SVM would memorise.  The vector is therefore scaled to unit
Euclidean norm (``scaling="l2"``, scikit-learn's :class:`~sklearn.preprocessing.
Normalizer`), which bounds ``‖x − x'‖²`` by 2 (non-negative vectors) so that γ = 10
spans kernel values from 1 to e⁻²⁰ — the range in which seed 001's γ is a sensible
width.  ``scaling="none"`` keeps the raw frequencies; ``"standard"`` standardises
every bin (zero mean, unit variance over the training set).
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import Normalizer, StandardScaler
from sklearn.svm import SVC

from gaitscope.classify.features import AngleHistogram
from gaitscope.errors import InvalidInput

__all__ = ["HistogramSVC"]

_SCALINGS = ("l2", "none", "standard")


class HistogramSVC(ClassifierMixin, BaseEstimator):
    """Seed 001's SVM: angle histograms → scaling → RBF SVM, one-against-one.

    Parameters
    ----------
    n_bins
        Histogram bins per angle over ``[−π, π]`` (Table II: 37).
    gamma
        RBF kernel ``exp(−γ ‖x − x'‖²)`` width on the scaled features (Table II: 10).
    C
        Soft-margin penalty (not given by the seed: scikit-learn's default 1).
    scaling
        ``"l2"`` (default, module notes), ``"none"`` or ``"standard"``.

    Attributes
    ----------
    classes_ : numpy.ndarray
        Class labels, sorted.
    pipeline_ : sklearn.pipeline.Pipeline
        Histogram → scaling → SVC, fitted.

    Notes
    -----
    ``X`` is ``(n_samples, n_frames, K)`` radians, cycle-stacked
    (:mod:`gaitscope.classify.features`): NaN rows are not counted.
    """

    def __init__(self, n_bins: int = 37, gamma: float = 10.0, C: float = 1.0,
                 scaling: str = "l2") -> None:
        self.n_bins = n_bins
        self.gamma = gamma
        self.C = C
        self.scaling = scaling

    def _pipeline(self) -> Pipeline:
        if self.scaling not in _SCALINGS:
            raise InvalidInput(f"expected one of {_SCALINGS}, got {self.scaling!r}",
                               source="HistogramSVC", field="scaling")
        steps: list = [("histogram", AngleHistogram(self.n_bins))]
        if self.scaling == "l2":
            steps.append(("scale", Normalizer(norm="l2")))
        elif self.scaling == "standard":
            steps.append(("scale", StandardScaler()))
        steps.append(("svc", SVC(kernel="rbf", gamma=self.gamma, C=self.C,
                                 decision_function_shape="ovo")))
        return Pipeline(steps)

    def fit(self, X: np.ndarray, y: np.ndarray) -> HistogramSVC:
        """Fit on sequences ``X (n_samples, n_frames, K)`` and labels ``y (n_samples,)``.

        Returns
        -------
        HistogramSVC
            ``self``.
        """
        y = np.asarray(y)
        if len(y) != len(X):
            raise InvalidInput(f"X has {len(X)} samples, y has {len(y)}", source="HistogramSVC",
                               field="y")
        self.pipeline_ = self._pipeline().fit(np.asarray(X, dtype=float), y)
        self.classes_ = self.pipeline_.classes_
        return self

    def predict(self, X: np.ndarray) -> np.ndarray:
        """Labels ``(n_samples,)`` of sequences ``X (n_samples, n_frames, K)``."""
        return self.pipeline_.predict(np.asarray(X, dtype=float))

    def decision_function(self, X: np.ndarray) -> np.ndarray:
        """One-against-one decision values ``(n_samples, k (k − 1) / 2)``."""
        return self.pipeline_.decision_function(np.asarray(X, dtype=float))
