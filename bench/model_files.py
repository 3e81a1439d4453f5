"""Model files: size and opening time of gaitscope's data-only format against a pickle.

Run from the repository root::

    PYTHONPATH=src .venv/bin/python bench/model_files.py [--hidden 512] [--repeats 5]

Fits seed 001's SVM (angle histograms, γ = 10) and a BiLSTM (``--hidden`` units, one
epoch) on 48 random samples of 30 angle series (six classes), writes each with
:func:`gaitscope.classify.persist.save_model` (``.gsmodel``: arrays, JSON header,
SHA-256) and as a joblib pickle of the fitted estimator (how earlier versions stored
it), and prints both sizes and the mean time to open each (``load_model``, which
checks the members, the version and the checksum and rebuilds a fresh ``SVC`` or
network; ``joblib.load``), with our ratio, in the same run.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import joblib
import numpy as np

from gaitscope.classify.bilstm import BiLSTMClassifier
from gaitscope.classify.features import stack_cycles
from gaitscope.classify.persist import load_model, save_model
from gaitscope.classify.svm import HistogramSVC


def _mean_s(fn, repeats: int) -> float:
    fn()                                                 # warm: imports, file cache
    t = time.perf_counter()
    for _ in range(repeats):
        fn()
    return (time.perf_counter() - t) / repeats


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--hidden", type=int, default=512, help="BiLSTM units (seed: 512)")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    rng = np.random.default_rng(0)
    X = stack_cycles([[rng.normal(o, 0.3, (60, 30))] for o in np.repeat(np.arange(6) / 3, 8)])
    y = np.repeat([f"p{k}" for k in range(6)], 8)
    models = {"svm": HistogramSVC().fit(X, y),
              f"bilstm h={args.hidden}": BiLSTMClassifier(hidden_size=args.hidden, n_epochs=1,
                                                          random_state=0).fit(X, y)}
    with tempfile.TemporaryDirectory() as tmp:
        for name, m in models.items():
            ours = save_model(m, Path(tmp) / f"{name}.gsmodel")
            peer = Path(tmp) / f"{name}.joblib"
            joblib.dump(m, peer)
            t_ours = _mean_s(lambda p=ours: load_model(p), args.repeats)
            t_peer = _mean_s(lambda p=peer: joblib.load(p), args.repeats)
            print(f"{name:>14}: .gsmodel {ours.stat().st_size / 1e3:8.0f} kB, opens in "
                  f"{1e3 * t_ours:6.1f} ms | pickle {peer.stat().st_size / 1e3:8.0f} kB, "
                  f"{1e3 * t_peer:6.1f} ms | time ratio {t_ours / t_peer:.2f}")


if __name__ == "__main__":
    main()
