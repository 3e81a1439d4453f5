"""BiLSTMClassifier: learns time order, votes over cycles, reproducible from its seed."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.classify.bilstm import BiLSTMClassifier
from gaitscope.classify.features import stack_cycles
from gaitscope.errors import InvalidInput

TINY = {"hidden_size": 8, "n_epochs": 12, "batch_size": 8, "learning_rate": 0.02,
        "lr_drop_period": 8, "random_state": 0}


def _ramps(rng, n_per_class, k=3):
    """Class "up": every angle rises through the cycle; "down": the same values falling.

    Both classes have identical value distributions (histograms), so only the order
    of the frames tells them apart."""
    samples, y = [], []
    for label in ("up", "down"):
        for _ in range(n_per_class):
            cycles = []
            for _ in range(int(rng.integers(2, 4))):
                t = np.linspace(-1, 1, int(rng.integers(15, 25)))[:, None]
                c = t + rng.normal(0, 0.05, (len(t), k))
                cycles.append(c if label == "up" else c[::-1].copy())
            samples.append(cycles)
            y.append(label)
    return stack_cycles(samples), np.array(y)


def test_learns_the_order_of_frames():
    rng = np.random.default_rng(0)
    X, y = _ramps(rng, 12)
    Xt, yt = _ramps(rng, 6)
    m = BiLSTMClassifier(**TINY).fit(X, y)
    assert list(m.classes_) == ["down", "up"]
    assert m.loss_curve_[-1] < 0.5 * m.loss_curve_[0]
    assert np.mean(m.predict(Xt) == yt) == 1.0
    p = m.predict_proba(Xt)
    np.testing.assert_allclose(p.sum(axis=1), 1.0, atol=1e-6)


def test_prediction_is_the_majority_vote_of_cycles():
    rng = np.random.default_rng(1)
    X, y = _ramps(rng, 6)
    m = BiLSTMClassifier(**{**TINY, "n_epochs": 2}).fit(X, y)  # half-trained: mixed votes
    p, owner = m.cycle_proba(X)
    pred = m.predict(X)
    for i in range(len(X)):
        votes = np.bincount(p[owner == i].argmax(axis=1), minlength=2)
        winners = np.flatnonzero(votes == votes.max())
        best = winners[np.argmax(p[owner == i][:, winners].sum(axis=0))]
        assert pred[i] == m.classes_[best]


def test_same_seed_same_network():
    rng = np.random.default_rng(2)
    X, y = _ramps(rng, 4)
    a = BiLSTMClassifier(**{**TINY, "n_epochs": 3}).fit(X, y)
    b = BiLSTMClassifier(**{**TINY, "n_epochs": 3}).fit(X, y)
    assert a.loss_curve_ == b.loss_curve_
    np.testing.assert_array_equal(a.predict_proba(X), b.predict_proba(X))


def test_defaults_are_the_papers_and_inputs_are_checked():
    p = BiLSTMClassifier().get_params()
    assert (p["hidden_size"], p["n_epochs"], p["batch_size"], p["learning_rate"],
            p["lr_drop_period"], p["lr_drop_factor"]) == (512, 100, 16, 1e-3, 20, 0.1)
    with pytest.raises(InvalidInput, match="no gait cycle"):
        BiLSTMClassifier(**TINY).fit(np.full((2, 5, 3), np.nan), ["a", "b"])
    with pytest.raises(InvalidInput, match="hidden_size"):
        BiLSTMClassifier(hidden_size=0).fit(np.zeros((2, 5, 3)), ["a", "b"])
    with pytest.raises(InvalidInput, match="not fitted"):
        BiLSTMClassifier().predict(np.zeros((1, 5, 3)))
