"""Saving and loading trained recognisers: one file each, written atomically.

The file is a joblib pickle of a small dict ``{"format": "gaitscope-classifier",
"version": 1, "kind": ..., "meta": {...}, ...}``:

- ``kind = "sklearn"`` (:class:`~gaitscope.classify.svm.HistogramSVC`,
  :class:`~gaitscope.classify.baselines.StepSVC`, any scikit-learn estimator): the
  fitted estimator itself, under ``"estimator"``;
- ``kind = "bilstm"`` (:class:`~gaitscope.classify.bilstm.BiLSTMClassifier`): its
  ``get_params()``, ``classes_``, ``mean_``, ``scale_``, ``loss_curve_`` and the
  network's ``state_dict`` as NumPy arrays — no PyTorch object is pickled, so the file
  loads with any PyTorch version.

Only load files you trust: unpickling runs code.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import joblib
import numpy as np

from gaitscope.errors import InvalidInput

__all__ = ["save_model", "load_model"]

_FORMAT = "gaitscope-classifier"


def _bilstm_state(model) -> dict[str, Any]:
    return {"kind": "bilstm", "params": model.get_params(), "classes": model.classes_,
            "n_features_in": model.n_features_in_, "mean": model.mean_, "scale": model.scale_,
            "loss_curve": list(model.loss_curve_),
            "state_dict": {k: v.detach().cpu().numpy() for k, v in model.net_.state_dict().items()}}


def save_model(model, path: str | os.PathLike[str], *, meta: dict | None = None) -> Path:
    """Write a fitted recogniser to ``path`` (one file, atomic).

    Parameters
    ----------
    model
        A fitted estimator (``classes_`` set).
    path
        Destination; its folder is created.
    meta
        JSON-like information stored beside it (method, features, training set …).

    Returns
    -------
    pathlib.Path
    """
    from gaitscope.classify.bilstm import BiLSTMClassifier

    if not hasattr(model, "classes_"):
        raise InvalidInput("the model is not fitted", source="save_model", field="model")
    if isinstance(model, BiLSTMClassifier):
        payload = _bilstm_state(model)
    else:
        payload = {"kind": "sklearn", "estimator": model}
    payload.update({"format": _FORMAT, "version": 1, "meta": dict(meta or {})})
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".part")
    os.close(fd)
    try:
        joblib.dump(payload, tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def load_model(path: str | os.PathLike[str]) -> tuple[Any, dict]:
    """Read a file written by :func:`save_model`.

    Returns
    -------
    model, meta
        The fitted estimator and the stored ``meta``.

    Raises
    ------
    InvalidInput
        Naming the file, when it is missing, truncated, corrupt or not such a file.
    """
    path = Path(path)
    if not path.is_file():
        raise InvalidInput("model file does not exist", source=path)
    try:
        payload = joblib.load(path)
    except Exception as e:  # joblib/pickle raise many types on a corrupt file
        raise InvalidInput(f"cannot read the model file ({type(e).__name__}: {e})",
                           source=path) from None
    if not isinstance(payload, dict) or payload.get("format") != _FORMAT:
        raise InvalidInput("not a gaitscope classifier file", source=path, field="format")
    kind = payload.get("kind")
    try:
        if kind == "sklearn":
            model = payload["estimator"]
        elif kind == "bilstm":
            model = _bilstm_from(payload)
        else:
            raise InvalidInput(f"unknown model kind {kind!r}", source=path, field="kind")
    except (KeyError, TypeError, ValueError, RuntimeError) as e:
        raise InvalidInput(f"incomplete model file ({type(e).__name__}: {e})", source=path,
                           field=str(kind)) from None
    return model, dict(payload.get("meta", {}))


def _bilstm_from(payload: dict):
    import torch

    from gaitscope.classify._bilstm_net import BiLSTMNet
    from gaitscope.classify.bilstm import BiLSTMClassifier

    model = BiLSTMClassifier(**payload["params"])
    model.classes_ = np.asarray(payload["classes"])
    model.n_features_in_ = int(payload["n_features_in"])
    model.mean_ = np.asarray(payload["mean"])
    model.scale_ = np.asarray(payload["scale"])
    model.loss_curve_ = list(payload["loss_curve"])
    net = BiLSTMNet(model.n_features_in_, int(model.hidden_size), len(model.classes_))
    net.load_state_dict({k: torch.as_tensor(v) for k, v in payload["state_dict"].items()})
    net.to(model.device)
    net.eval()
    model.net_ = net
    return model
