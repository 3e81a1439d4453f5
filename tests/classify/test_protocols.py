"""Protocol folds (structure) and accuracies of estimators whose accuracy is known."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.dummy import DummyClassifier

from gaitscope.classify.protocols import evaluate, protocol_folds
from gaitscope.errors import InvalidInput

LABELS = ("normal", "in_toeing", "out_toeing", "drop_foot", "supination", "pronation")


def _design(n_subjects=16, repeats=8):
    y = np.tile(np.repeat(LABELS, repeats), n_subjects)
    subjects = np.repeat([f"S{i:02d}" for i in range(n_subjects)], len(LABELS) * repeats)
    return y, subjects


class _ReadsLabel(ClassifierMixin, BaseEstimator):
    """Predicts the label encoded in column 0 (an oracle): accuracy exactly 1."""

    def fit(self, X, y):
        self.classes_ = np.unique(y)
        return self

    def predict(self, X):
        return np.asarray(LABELS)[X[:, 0].astype(int)]


def test_loso_and_cross_folds():
    y, s = _design()
    loso = list(protocol_folds("loso", y, s))
    assert len(loso) == 16
    for f in loso:
        assert len(np.unique(s[f.test])) == 1 and s[f.test][0] not in s[f.train]
        assert len(f.train) == 15 * 48 and len(f.test) == 48
    cross = list(protocol_folds("cross", y, s, n_repeats=50, rng=np.random.default_rng(0)))
    assert len(cross) == 50
    for f in cross:
        assert len(np.unique(s[f.train])) == 8 and len(np.unique(s[f.test])) == 8
        assert not set(s[f.train]) & set(s[f.test])
    assert len({tuple(np.unique(s[f.train])) for f in cross}) > 40  # different splits


def test_intra_folds_split_each_pattern_in_halves():
    y, s = _design()
    folds = list(protocol_folds("intra", y, s, n_repeats=2, rng=np.random.default_rng(0)))
    assert len(folds) == 2 * 16
    for f in folds:
        assert len(np.unique(s[np.r_[f.train, f.test]])) == 1
        assert not set(f.train) & set(f.test)
        for label in LABELS:
            assert np.sum(y[f.train] == label) == 4 and np.sum(y[f.test] == label) == 4


def test_known_accuracies():
    y, s = _design(n_subjects=4, repeats=2)
    X = np.array([LABELS.index(v) for v in y], dtype=float)[:, None]
    for p in ("intra", "loso", "cross"):
        r = evaluate(_ReadsLabel(), X, y, s, p, n_repeats=3)
        assert r.mean == 1.0 and r.sd == 0.0
        assert np.array_equal(r.confusion, np.diag(np.diag(r.confusion)))
    # a constant predictor on balanced classes: exactly one in six right, every run
    r = evaluate(DummyClassifier(strategy="constant", constant="normal"), X, y, s, "loso")
    np.testing.assert_allclose(r.accuracies, 1 / 6, atol=1e-15)
    assert r.confusion[:, list(r.classes).index("normal")].sum() == len(y)


def test_bad_protocol_and_missing_rng():
    y, s = _design(2, 2)
    with pytest.raises(InvalidInput, match="protocol"):
        list(protocol_folds("kfold", y, s))
    with pytest.raises(InvalidInput, match="rng"):
        list(protocol_folds("cross", y, s))


def test_dask_cluster_gives_the_serial_result():
    distributed = pytest.importorskip("distributed")
    y, s = _design(n_subjects=3, repeats=2)
    rng = np.random.default_rng(0)
    X = np.array([LABELS.index(v) for v in y], float)[:, None] + rng.normal(0, 2, (len(y), 1))
    from sklearn.neighbors import KNeighborsClassifier

    serial = evaluate(KNeighborsClassifier(3), X, y, s, "cross", n_repeats=4, seed=5)
    with distributed.Client(n_workers=1, threads_per_worker=1, processes=False,
                            dashboard_address=":0") as client:
        done = []
        dist = evaluate(KNeighborsClassifier(3), X, y, s, "cross", n_repeats=4, seed=5,
                        client=client, on_fold=lambda k, n: done.append((k, n)))
    np.testing.assert_array_equal(dist.accuracies, serial.accuracies)
    np.testing.assert_array_equal(dist.confusion, serial.confusion)
    assert done == [(k, 4) for k in range(1, 5)]
