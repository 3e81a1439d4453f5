"""Saving and loading trained recognisers: identical predictions, data only, clear errors."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from gaitscope.classify import persist
from gaitscope.classify.baselines import StepSVC
from gaitscope.classify.bilstm import BiLSTMClassifier
from gaitscope.classify.features import stack_cycles
from gaitscope.classify.persist import load_model, save_model
from gaitscope.classify.svm import HistogramSVC
from gaitscope.errors import InvalidInput


def _data(seed=0, k=3):
    rng = np.random.default_rng(seed)
    samples = [[rng.normal(off, 0.3, (12, k)), rng.normal(off, 0.3, (10, k))]
               for off in np.repeat([0.0, 0.5, 1.0], 4)]
    return stack_cycles(samples), np.repeat(["a", "b", "c"], 4)


def _members(path):
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def _rewrite(path, out, *, header=None, arrays=None, rehash=True):
    """A copy of model file ``path`` with its header and arrays edited, re-hashed or not."""
    m = _members(path)
    h = json.loads(m.pop("header").tobytes())
    sha = m.pop("sha256")
    if header:
        header(h)
    if arrays:
        arrays(m)
    text = json.dumps(h).encode()
    if rehash:
        sha = np.array(persist._digest(text, m))
    with open(out, "wb") as f:
        np.savez(f, header=np.frombuffer(text, np.uint8), sha256=sha, **m)
    return out


def _find(node, name):
    """The first value under key ``name`` in a JSON tree."""
    if isinstance(node, dict):
        if name in node:
            return node[name]
        node = list(node.values())
    if isinstance(node, list):
        for v in node:
            if (got := _find(v, name)) is not None:
                return got
    return None


@pytest.fixture(scope="module")
def svm_file(tmp_path_factory):
    X, y = _data()
    m = HistogramSVC(scaling="standard").fit(X, y)
    return m, save_model(m, tmp_path_factory.mktemp("m") / "svm.gsmodel",
                         meta={"method": "svm"})


@pytest.mark.parametrize("scaling", ["l2", "standard"])
def test_svm_round_trip_is_exact(tmp_path, scaling):
    X, y = _data()
    m = HistogramSVC(scaling=scaling).fit(X, y)
    path = save_model(m, tmp_path / "m" / "svm.gsmodel", meta={"method": "svm"})
    assert [p.name for p in path.parent.iterdir()] == ["svm.gsmodel"]  # no temporary left
    back, meta = load_model(path)
    assert meta == {"method": "svm"} and back.get_params() == m.get_params()
    svc, svc0 = back.pipeline_.named_steps["svc"], m.pipeline_.named_steps["svc"]
    assert svc is not svc0 and type(svc).__name__ == "SVC"
    np.testing.assert_array_equal(svc.support_vectors_, svc0.support_vectors_)
    Xt, _ = _data(5)                                     # unseen samples too
    for x in (X, Xt):
        np.testing.assert_array_equal(back.decision_function(x), m.decision_function(x))
        np.testing.assert_array_equal(back.predict(x), m.predict(x))


def test_step_svm_round_trip_is_exact(tmp_path):
    rng = np.random.default_rng(2)
    X = rng.normal(size=(12, 3)) + np.repeat([0.0, 1.0, 2.0], 4)[:, None]
    X[0, 2] = np.nan                                     # imputed by the training median
    y = np.repeat(["a", "b", "c"], 4)
    m = StepSVC().fit(X, y)
    back, _ = load_model(save_model(m, tmp_path / "steps.gsmodel"))
    np.testing.assert_array_equal(back.pipeline_.decision_function(X),
                                  m.pipeline_.decision_function(X))
    np.testing.assert_array_equal(back.predict(X), m.predict(X))


def test_bilstm_round_trip_is_exact(tmp_path):
    X, y = _data(1)
    m = BiLSTMClassifier(hidden_size=4, n_epochs=2, random_state=0).fit(X, y)
    back, _ = load_model(save_model(m, tmp_path / "net.gsmodel"))
    assert isinstance(back, BiLSTMClassifier) and back.get_params() == m.get_params()
    assert back.net_ is not m.net_ and back.loss_curve_ == m.loss_curve_
    np.testing.assert_array_equal(back.predict_proba(X), m.predict_proba(X))
    np.testing.assert_array_equal(back.predict(X), m.predict(X))


def test_the_file_is_plain_arrays_and_a_header(svm_file):
    _, path = svm_file
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
    m = _members(path)
    h = json.loads(m["header"].tobytes())
    assert names == {f"{k}.npy" for k in ["header", "sha256", *h["arrays"]]}
    assert (h["format"], h["format_version"], h["kind"]) == ("gaitscope-model", 1,
                                                             "HistogramSVC")
    assert h["classes"] == ["a", "b", "c"] and h["features"] == {"input": "angles",
                                                                 "n_features": 3}
    assert all(m[k].dtype != object for k in m)


def test_altered_or_newer_files_are_refused(svm_file, tmp_path):
    _, path = svm_file

    def bump(arrays):
        key = max(arrays, key=lambda k: arrays[k].size)
        arrays[key] = arrays[key].copy()
        arrays[key].flat[0] += 1e-9

    with pytest.raises(InvalidInput, match=r"tampered.gsmodel: sha256: .*altered"):
        load_model(_rewrite(path, tmp_path / "tampered.gsmodel", arrays=bump, rehash=False))
    with pytest.raises(InvalidInput, match=r"new.gsmodel: format_version: .*newer .*2"):
        load_model(_rewrite(path, tmp_path / "new.gsmodel",
                            header=lambda h: h.update(format_version=2)))
    with pytest.raises(InvalidInput, match=r"extra.gsmodel: arrays"):
        load_model(_rewrite(path, tmp_path / "extra.gsmodel",
                            arrays=lambda a: a.update(a999=np.zeros(3))))


def test_only_the_listed_classes_and_consistent_svms_are_rebuilt(svm_file, tmp_path):
    _, path = svm_file

    def rename(h):
        h["model"]["estimator"]["class"] = "Popen"

    with pytest.raises(InvalidInput, match=r"other.gsmodel: model: .*'Popen' is not one"):
        load_model(_rewrite(path, tmp_path / "other.gsmodel", header=rename))

    key = _find(json.loads(_members(path)["header"].tobytes()), "_n_support")["array"]
    # one more support vector counted than stored: libsvm would read past the array
    with pytest.raises(InvalidInput, match=r"counts.gsmodel: model.*disagree"):
        load_model(_rewrite(path, tmp_path / "counts.gsmodel",
                            arrays=lambda a: a.update({key: a[key] + np.int32(1)})))


def test_corrupt_or_missing_files_name_the_file(tmp_path):
    bad = tmp_path / "broken.gsmodel"
    bad.write_bytes(b"\x80\x04not a pickle at all")
    with pytest.raises(InvalidInput, match="broken.gsmodel: format: .*--trust-pickle"):
        load_model(bad)
    with pytest.raises(InvalidInput, match="absent.gsmodel.*does not exist"):
        load_model(tmp_path / "absent.gsmodel")
    X, y = _data()
    good = save_model(HistogramSVC().fit(X, y), tmp_path / "good.gsmodel")
    (tmp_path / "cut.gsmodel").write_bytes(good.read_bytes()[:100])
    with pytest.raises(InvalidInput, match="cut.gsmodel"):
        load_model(tmp_path / "cut.gsmodel")
    with zipfile.ZipFile(tmp_path / "zip.gsmodel", "w") as z:
        z.writestr("model.pkl", b"\x80\x04.")
    with pytest.raises(InvalidInput, match=r"zip.gsmodel: format: .*model.pkl"):
        load_model(tmp_path / "zip.gsmodel")
    with pytest.raises(InvalidInput, match="not fitted"):
        save_model(HistogramSVC(), tmp_path / "x.gsmodel")
