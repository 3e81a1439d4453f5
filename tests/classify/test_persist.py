"""Saving and loading trained recognisers: identical predictions, clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.classify.bilstm import BiLSTMClassifier
from gaitscope.classify.features import stack_cycles
from gaitscope.classify.persist import load_model, save_model
from gaitscope.classify.svm import HistogramSVC
from gaitscope.errors import InvalidInput


def _data(seed=0):
    rng = np.random.default_rng(seed)
    samples = [[rng.normal(off, 0.1, (12, 3)), rng.normal(off, 0.1, (10, 3))]
               for off in np.repeat([0.0, 1.0], 5)]
    return stack_cycles(samples), np.repeat(["a", "b"], 5)


def test_svm_round_trip(tmp_path):
    X, y = _data()
    m = HistogramSVC().fit(X, y)
    path = save_model(m, tmp_path / "m" / "svm.joblib", meta={"method": "svm"})
    assert [p.name for p in path.parent.iterdir()] == ["svm.joblib"]  # no temporary left
    back, meta = load_model(path)
    assert meta == {"method": "svm"}
    np.testing.assert_array_equal(back.decision_function(X), m.decision_function(X))


def test_bilstm_round_trip(tmp_path):
    X, y = _data(1)
    m = BiLSTMClassifier(hidden_size=4, n_epochs=2, random_state=0).fit(X, y)
    back, _ = load_model(save_model(m, tmp_path / "net.joblib"))
    assert isinstance(back, BiLSTMClassifier) and back.get_params() == m.get_params()
    np.testing.assert_allclose(back.predict_proba(X), m.predict_proba(X), atol=1e-7)


def test_corrupt_or_missing_files_name_the_file(tmp_path):
    bad = tmp_path / "broken.joblib"
    bad.write_bytes(b"\x80\x04not a pickle at all")
    with pytest.raises(InvalidInput, match="broken.joblib"):
        load_model(bad)
    with pytest.raises(InvalidInput, match="absent.joblib.*does not exist"):
        load_model(tmp_path / "absent.joblib")
    X, y = _data()
    good = save_model(HistogramSVC().fit(X, y), tmp_path / "good.joblib")
    (tmp_path / "cut.joblib").write_bytes(good.read_bytes()[:100])
    with pytest.raises(InvalidInput, match="cut.joblib"):
        load_model(tmp_path / "cut.joblib")
    with pytest.raises(InvalidInput, match="not fitted"):
        save_model(HistogramSVC(), tmp_path / "x.joblib")
