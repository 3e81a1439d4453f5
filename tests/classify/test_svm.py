"""HistogramSVC: the estimator API and recognition of histogram-separable sequences."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import clone

from gaitscope.classify.features import stack_cycles
from gaitscope.classify.svm import HistogramSVC
from gaitscope.errors import InvalidInput


def _sequences(rng, offsets, n_per_class, k=4):
    samples, y = [], []
    for label, off in offsets.items():
        for _ in range(n_per_class):
            t = np.linspace(0, 1, int(rng.integers(25, 40)))[:, None]
            cyc = off + 0.3 * np.sin(2 * np.pi * t + rng.uniform(0, 0.3, k)) + \
                rng.normal(0, 0.02, (len(t), k))
            samples.append([cyc, cyc[::-1].copy()])
            y.append(label)
    return stack_cycles(samples), np.array(y)


def test_params_are_stored_not_used_in_init():
    m = HistogramSVC(n_bins=20, gamma=3.0)
    assert m.get_params() == {"n_bins": 20, "gamma": 3.0, "C": 1.0, "scaling": "l2"}
    assert not hasattr(m, "classes_")
    assert clone(m).get_params() == m.get_params()


def test_recognises_angle_offsets_exactly():
    rng = np.random.default_rng(1)
    X, y = _sequences(rng, {"normal": 0.2, "in_toeing": 0.9, "drop_foot": -0.6}, 10)
    Xt, yt = _sequences(rng, {"normal": 0.2, "in_toeing": 0.9, "drop_foot": -0.6}, 5)
    m = HistogramSVC().fit(X, y)
    assert list(m.classes_) == ["drop_foot", "in_toeing", "normal"]
    assert np.mean(m.predict(Xt) == yt) == 1.0
    assert m.decision_function(Xt).shape == (15, 3)  # one-against-one: 3 · 2 / 2 pairs


def test_l2_scaling_gives_unit_vectors():
    rng = np.random.default_rng(2)
    X, y = _sequences(rng, {"a": 0.0, "b": 1.0}, 4)
    m = HistogramSVC().fit(X, y)
    Z = m.pipeline_[:-1].transform(X)
    np.testing.assert_allclose(np.linalg.norm(Z, axis=1), 1.0, atol=1e-12)
    assert Z.shape == (8, 4 * 37)


def test_time_order_is_invisible_to_histograms():
    # a sequence and its reverse have identical histograms: identical decision values
    rng = np.random.default_rng(3)
    X, y = _sequences(rng, {"a": 0.0, "b": 1.0}, 6)
    m = HistogramSVC().fit(X, y)
    np.testing.assert_array_equal(m.decision_function(X), m.decision_function(X[:, ::-1]))


def test_bad_scaling_and_lengths_raise():
    X = np.zeros((2, 5, 3))
    with pytest.raises(InvalidInput, match="scaling"):
        HistogramSVC(scaling="minmax").fit(X, ["a", "b"])
    with pytest.raises(InvalidInput, match="y has 3"):
        HistogramSVC().fit(X, ["a", "b", "c"])
