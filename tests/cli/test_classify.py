"""`gaitscope classify train|evaluate|predict` on a folder of twin C3D trials."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from gaitscope.cli.classify import classify_app
from gaitscope.errors import InvalidInput
from gaitscope.pipelines.twin import write_cohort

runner = CliRunner()


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("cohort")
    write_cohort(out, 2, 2, seed=7, patterns=("normal", "out_toeing"))   # as `simulate`
    return out


def test_train_predict_evaluate(folder, tmp_path):
    model = tmp_path / "svm.gsmodel"
    r = runner.invoke(classify_app, ["train", str(folder), "--out", str(model)])
    assert r.exit_code == 0, r.output
    assert model.is_file()
    preds = tmp_path / "pred.json"
    r = runner.invoke(classify_app, ["predict", str(model), str(folder), "--out", str(preds)])
    assert r.exit_code == 0, r.output
    got = json.loads(preds.read_text())
    assert len(got["predictions"]) == 8
    # the training trials themselves: in-toe/out-toe by 14° of foot progression is easy
    assert got["accuracy_pct"] == 100.0
    res = tmp_path / "res.json"
    r = runner.invoke(classify_app, ["evaluate", str(folder), "--protocol", "loso",
                                     "--out", str(res)])
    assert r.exit_code == 0, r.output
    loso = json.loads(res.read_text())["protocols"]["loso"]
    assert len(loso["accuracies_pct"]) == 2 and loso["n_folds"] == 2
    assert sum(map(sum, loso["confusion"])) == 8


def test_errors_are_invalid_input(tmp_path):
    r = runner.invoke(classify_app, ["train", str(tmp_path / "nowhere")])
    assert isinstance(r.exception, InvalidInput) and "nowhere" in str(r.exception)
    (tmp_path / "m.gsmodel").write_text("garbage")
    r = runner.invoke(classify_app, ["predict", str(tmp_path / "m.gsmodel"), str(tmp_path)])
    assert isinstance(r.exception, InvalidInput) and "m.gsmodel" in str(r.exception)
    r = runner.invoke(classify_app, ["evaluate", str(tmp_path), "--protocol", "kfold"])
    assert isinstance(r.exception, InvalidInput)


def test_bilstm_train_and_predict(folder, tmp_path):
    model = tmp_path / "net.gsmodel"
    r = runner.invoke(classify_app, ["train", str(folder), "--method", "bilstm-11",
                                     "--hidden-size", "4", "--epochs", "2", "--out", str(model)])
    assert r.exit_code == 0, r.output
    r = runner.invoke(classify_app, ["predict", str(model), str(folder / "S01_normal_01.c3d"),
                                     "--out", str(tmp_path / "p.json")])
    assert r.exit_code == 0, r.output
    got = json.loads((tmp_path / "p.json").read_text())
    assert got["method"] == "bilstm-11" and len(got["predictions"]) == 1
    assert got["predictions"][0]["predicted"] in ("normal", "out_toeing")


def test_the_main_command_line_has_classify_and_one_line_errors(folder, tmp_path, capsys):
    from tests.cli.test_app import run

    code, out, err = run(["classify", "train", str(folder), "--out",
                          str(tmp_path / "m.gsmodel")], capsys)
    assert code in (0, None), err
    assert (tmp_path / "m.gsmodel").is_file()
    (tmp_path / "broken.gsmodel").write_bytes(b"not a model")
    code, _, err = run(["classify", "predict", str(tmp_path / "broken.gsmodel"), str(folder),
                        "--out", str(tmp_path / "p.json")], capsys)
    assert code == 2 and "broken.gsmodel" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "p.json").exists()
