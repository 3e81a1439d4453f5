"""Seed 001, Tables III and IV on the twin: every method × protocol, next to the paper.

The twin cohort (16 subjects × 6 patterns × 8 repeats, :func:`gaitscope.sim.cohort.cohort`)
gives two feature sets: **GT** (true joints, true events) and **EST** (the markerless
multi-camera path of :func:`gaitscope.pipelines.twin.twin_est_motion`: detector model, 4 cameras,
triangulation, Butterworth; events by Zeni).  Features are cached in ``--cache``
(default ``$TMPDIR/gaitscope_classify``, never the repository) and so are finished
results, so an interrupted run resumes.

Rows as in the paper: SVM-GT, SVM-EST, SVM-[7], BiLSTM-GT, BiLSTM-EST, BiLSTM-[11]
(the baselines on EST features, as seed 001 §IV.A: "extracted from the lower limb pose
estimated by our system").

Configurations
--------------
default (reduced)
    SVM exactly as the paper (50 intra / 16 LOSO / 50 cross runs).  BiLSTM
    ``hidden_size=32, n_epochs=10, lr_drop_period=5`` (batch 16, lr 1e-3, ×0.1), with
    all 16 LOSO folds but ``--bilstm-repeats`` (3) intra and cross runs.  Measured:
    55 min with ``--workers 2`` on 2 CPU cores shared with other jobs (SVM rows ~1 min
    in all; one reduced BiLSTM LOSO fold 30 s; cohort + features ~100 s once).
``--full``
    The paper's BiLSTM (512 units, 100 epochs, drop every 20) and 50 runs everywhere.
    One forward + backward pass of 16 cycles × 36 frames takes 58 ms on this CPU
    (162 ms at 120 frames), a LOSO fold has ~240 batches per epoch: ~25 min per fold,
    ~7 h for LOSO alone per row and task, far more for 50 × 16 intra-subject folds;
    give ``--scheduler`` (a Dask cluster) or a GPU (``--device cuda``).

Usage: ``python bench/classify_twin.py [--workers 2] [--full] [--scheduler tcp://…]``.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from gaitscope.classify import (
    FOUR_CLASSES,
    GaitDataset,
    dask_client,
    evaluate,
    make_method,
    method_input,
)
from gaitscope.pipelines.twin import twin_datasets

PAPER = {  # seed 001, Table III (six classes) and Table IV (four classes), percent
    "six": {"SVM-GT": (89.86, 60.82, 54.36), "SVM-EST": (88.19, 60.21, 54.27),
            "SVM-[7]": (38.98, 30.64, 23.83), "BiLSTM-GT": (90.75, 61.55, 54.43),
            "BiLSTM-EST": (87.79, 60.67, 54.08), "BiLSTM-[11]": (68.54, 47.08, 36.86)},
    "four": {"SVM-GT": (99.31, 85.15, 76.77), "SVM-EST": (96.27, 84.55, 73.79),
             "SVM-[7]": (56.08, 39.01, 31.10), "BiLSTM-GT": (98.55, 88.90, 76.32),
             "BiLSTM-EST": (97.43, 87.44, 75.32), "BiLSTM-[11]": (73.99, 67.02, 59.81)},
}
ROWS = {"SVM-GT": ("svm", "gt"), "SVM-EST": ("svm", "est"), "SVM-[7]": ("svm-7", "est"),
        "BiLSTM-GT": ("bilstm", "gt"), "BiLSTM-EST": ("bilstm", "est"),
        "BiLSTM-[11]": ("bilstm-11", "est")}
PROTOCOLS = ("intra", "loso", "cross")


def _one_thread() -> None:  # run on each Dask worker: no oversubscription by PyTorch
    import torch

    torch.set_num_threads(1)


def datasets(cache: Path, seed: int) -> dict[str, GaitDataset]:
    gt_f, est_f = cache / f"twin_gt_seed{seed}.npz", cache / f"twin_est_seed{seed}.npz"
    if gt_f.exists() and est_f.exists():
        return {"gt": GaitDataset.load(gt_f), "est": GaitDataset.load(est_f)}
    t = time.perf_counter()
    gt, est = twin_datasets(16, repeats=8, seed=seed)
    print(f"cohort + GT/EST features: {time.perf_counter() - t:.0f} s (cached in {cache})")
    gt.save(gt_f)
    est.save(est_f)
    return {"gt": gt, "est": est}


def timings(data: dict[str, GaitDataset], bilstm: dict) -> dict[str, float]:
    gt = data["gt"]
    t = time.perf_counter()
    svm = make_method("svm").fit(gt.angles, gt.y)
    svm.predict(gt.angles)
    out = {"svm_train_test_768_s": time.perf_counter() - t}
    tr = gt.subjects != gt.subjects[0]
    t = time.perf_counter()
    net = make_method("bilstm", **bilstm, random_state=0).fit(gt.angles[tr], gt.y[tr])
    net.predict(gt.angles[~tr])
    out["bilstm_one_loso_fold_s"] = time.perf_counter() - t
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cache", type=Path,
                    default=Path(tempfile.gettempdir()) / "gaitscope_classify")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--full", action="store_true", help="the paper's BiLSTM and 50 runs")
    ap.add_argument("--bilstm-repeats", type=int, default=3)
    ap.add_argument("--workers", type=int, default=0, help="Dask LocalCluster workers")
    ap.add_argument("--scheduler", default=None, help="Dask scheduler address")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--rows", default=",".join(ROWS), help="comma-separated rows to run")
    args = ap.parse_args()
    args.cache.mkdir(parents=True, exist_ok=True)
    torch_threads = os.environ.get("GAITSCOPE_TORCH_THREADS")
    if torch_threads:
        import torch

        torch.set_num_threads(int(torch_threads))
    bilstm = {"hidden_size": 512, "n_epochs": 100, "lr_drop_period": 20} if args.full else \
        {"hidden_size": 32, "n_epochs": 10, "lr_drop_period": 5}
    bilstm["device"] = args.device
    tag = "full" if args.full else "reduced"
    data = datasets(args.cache, args.seed)
    print(f"GT: {data['gt'].source}\nEST: {data['est'].source}")
    print(f"samples: GT {len(data['gt'])}, EST {len(data['est'])} "
          f"(dropped {len(data['gt'].dropped)} / {len(data['est'].dropped)})")
    tfile = args.cache / f"timings_{tag}.json"
    if not tfile.exists():
        tfile.write_text(json.dumps(timings(data, bilstm)))
    tim = json.loads(tfile.read_text())
    print(f"SVM train + test on 768 samples: {tim['svm_train_test_768_s']:.2f} s (goal < 2 s); "
          f"one BiLSTM LOSO fold ({tag}, CPU): {tim['bilstm_one_loso_fold_s']:.1f} s")
    client = None
    if args.scheduler or args.workers:
        client = dask_client(args.scheduler, n_workers=args.workers or None)
        client.run(_one_thread)
    rfile = args.cache / f"results_{tag}_seed{args.seed}.json"
    results = json.loads(rfile.read_text()) if rfile.exists() else {}
    try:
        for task in ("six", "four"):
            for row in args.rows.split(","):
                method, src = ROWS[row]
                ds = data[src] if task == "six" else data[src].subset(list(FOUR_CLASSES))
                for p in PROTOCOLS:
                    key = f"{task}|{row}|{p}"
                    if key in results:
                        continue
                    is_net = method.startswith("bilstm")
                    reps = 50 if (args.full or not is_net) else args.bilstm_repeats
                    est = make_method(method, **(bilstm if is_net else {}),
                                      **({"random_state": args.seed} if is_net else {}))
                    r = evaluate(est, method_input(ds, method), ds.y, ds.subjects, p,
                                 n_repeats=reps, seed=args.seed, client=client)
                    results[key] = r.as_dict()
                    rfile.write_text(json.dumps(results))
                    print(f"  {key}: {100 * r.mean:.2f} ± {100 * r.sd:.2f} % "
                          f"({r.n_folds} folds, {r.time_s:.1f} s)", flush=True)
    finally:
        if client is not None:
            client.close()
    report(results, tag)


def report(results: dict, tag: str) -> None:
    for task, title in (("six", "Table III — six patterns"),
                        ("four", "Table IV — normal, in-toeing, out-toeing, drop foot")):
        print(f"\n{title} (twin, {tag}; paper in brackets), accuracy % mean ± SD [paper]")
        print(f"{'method':<13}" + "".join(f"{p:>28}" for p in ("intra-subject", "LOSO",
                                                                 "cross-subject")) + "   time")
        for row in ROWS:
            cells, total = [], 0.0
            for k, p in enumerate(PROTOCOLS):
                r = results.get(f"{task}|{row}|{p}")
                if r is None:
                    cells.append(f"{'—':>20} [{PAPER[task][row][k]:5.1f}]")
                    continue
                total += r["time_s"]
                cells.append(f"{r['accuracy_mean_pct']:6.1f} ± {r['accuracy_sd_pct']:4.1f} "
                             f"({len(r['accuracies_pct']):2d})  [{PAPER[task][row][k]:5.1f}]")
            print(f"{row:<13}" + "".join(f"{c:>28}" for c in cells) + f"  {total:5.0f} s")
    for key in ("six|SVM-GT|intra", "six|SVM-GT|loso", "six|BiLSTM-GT|loso", "six|SVM-EST|loso"):
        r = results.get(key)
        if r is None:
            continue
        conf = np.asarray(r["confusion"], float)
        rows = 100 * conf / conf.sum(axis=1, keepdims=True)
        print(f"\nconfusion {key} (rows: true, % of row; columns: predicted, same order)")
        for name, line in zip(r["classes"], rows, strict=True):
            print(f"  {name:<11}" + "".join(f"{v:6.1f}" for v in line))


if __name__ == "__main__":
    main()
