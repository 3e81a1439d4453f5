"""A crafted pickle given as a model runs nothing, unless ``--trust-pickle`` says so."""

from __future__ import annotations

import json
import os

import joblib
import numpy as np
import pytest

from gaitscope.classify.dataset import GaitDataset
from gaitscope.classify.features import stack_cycles
from gaitscope.classify.persist import load_model
from gaitscope.classify.svm import HistogramSVC
from gaitscope.errors import InvalidInput
from gaitscope.pipelines.analyze import analyze_trial, write_analysis
from gaitscope.sim import walk
from tests.cli.test_app import run


class _Mkdir:
    """Unpickles by creating the folder ``path``: the harmless side effect of a payload."""

    def __init__(self, path) -> None:
        self.path = str(path)

    def __reduce__(self):
        return (os.mkdir, (self.path,))


@pytest.fixture(scope="module")
def features(tmp_path_factory):
    """Six samples of 30 angle series (two patterns) as a feature file, and an SVM of them."""
    rng = np.random.default_rng(3)
    angles = stack_cycles([[rng.normal(off, 0.3, (20, 30))] for off in np.repeat([0, 1], 3)])
    y = np.repeat(["normal", "drop_foot"], 3)
    ds = GaitDataset(angles, angles[:, :, :7], np.zeros((6, 3)), y, np.array(["S1"] * 6),
                     np.array([f"t{k}" for k in range(6)]))
    model = HistogramSVC().fit(angles, y)
    return ds.save(tmp_path_factory.mktemp("ds") / "ds.npz"), model


@pytest.fixture(scope="module")
def result_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("result") / "walk"
    write_analysis(analyze_trial(walk(duration_s=2.5)), out)
    return out


def _crafted(tmp_path, model):
    """An old-style (joblib) model file whose opening creates ``tmp_path / "ran"``."""
    marker = tmp_path / "ran"
    payload = {"format": "gaitscope-classifier", "version": 1, "kind": "sklearn",
               "estimator": model, "meta": {"method": "svm", "x": _Mkdir(marker)}}
    path = tmp_path / "old.joblib"
    joblib.dump(payload, path)
    return path, marker


def test_the_library_refuses_a_pickle_and_runs_nothing(features, tmp_path):
    _, model = features
    path, marker = _crafted(tmp_path, model)
    with pytest.raises(InvalidInput, match="old.joblib: format: .*pickle.*--trust-pickle"):
        load_model(path)
    assert not marker.exists()
    back, meta = load_model(path, trust_pickle=True)
    assert marker.is_dir() and meta["method"] == "svm"         # the flag is what let it run
    X = np.zeros((1, 21, 30))
    X[0, :20] = 0.5
    np.testing.assert_array_equal(back.decision_function(X), model.decision_function(X))


def test_classify_predict_refuses_a_pickle_unless_trusted(features, tmp_path, capsys):
    data, model = features
    path, marker = _crafted(tmp_path, model)
    out = tmp_path / "p.json"
    code, _, err = run(["classify", "predict", str(path), str(data), "--out", str(out)], capsys)
    assert code == 2 and "old.joblib" in err and len(err.strip().splitlines()) == 1
    assert not marker.exists() and not out.exists()
    code, _, err = run(["classify", "predict", str(path), str(data), "--out", str(out),
                        "--trust-pickle"], capsys)
    assert code in (0, None), err
    assert "a pickle can run any code; only for files you made yourself" in err
    assert marker.is_dir()
    got = json.loads(out.read_text())
    assert got["accuracy_pct"] == 100.0 and len(got["predictions"]) == 6   # training set


def test_report_refuses_a_pickle_unless_trusted(features, result_dir, tmp_path, capsys):
    _, model = features
    path, marker = _crafted(tmp_path, model)
    html = tmp_path / "r.html"
    code, _, err = run(["report", str(result_dir), "--model", str(path), "--out", str(html)],
                       capsys)
    assert code == 2 and "old.joblib" in err and len(err.strip().splitlines()) == 1
    assert not marker.exists() and not html.exists()
    code, _, err = run(["report", str(result_dir), "--model", str(path), "--out", str(html),
                        "--trust-pickle"], capsys)
    assert code in (0, None), err
    assert marker.is_dir() and html.is_file() and "only for files you made yourself" in err


def test_train_writes_a_data_file_predict_reads(features, tmp_path, capsys):
    data, model = features
    out = tmp_path / "m.gsmodel"
    code, _, err = run(["classify", "train", str(data), "--out", str(out)], capsys)
    assert code in (0, None), err
    back, meta = load_model(out)
    assert meta["method"] == "svm" and meta["n_train"] == 6
    ds = GaitDataset.load(data)
    np.testing.assert_array_equal(back.decision_function(ds.angles),
                                  model.decision_function(ds.angles))
