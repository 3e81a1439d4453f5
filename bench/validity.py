"""Numbers a clinician can stand behind: every real recording and every twin lab through
the command line, as a user runs them, and what gaitscope gives or withholds.

For each result it prints the gait check's verdict (overground, treadmill, no gait), the
walking speed and cadence (against the twin's truth where there is one), how many values
were withheld and why, and it fails when any value given lies outside its physiological
bounds (:data:`gaitscope.gait.validity.BOUNDS`) or when a normal twin walk loses one.

- real: every C3D and TRC trial in ``../shared/data`` (statics included: they must say
  "no gait"), the Plug-in-Gait walks with their static;
- twin: the analysis lab walking each of the six patterns, balancing on the spot and on a
  treadmill; the markerless and stereo labs walking, balancing and on a treadmill (each
  lab's session file, run as a user runs it); then every lab of the demo (stereo,
  markerless, RGB-D, walkway).

The twin's truth printed is the simulated walk's mean speed and cadence; a camera lab
sees part of the walk (two strides for the one-sided webcam pair), whose own strides
vary by a few percent around it — the demo (``gaitscope demo``) compares each lab with
the true strides it saw.  A walking subject may get no parameter only when no whole step
was in view (a one-sided pair on a treadmill: the far heel hidden at each strike).

Run: ``.venv/bin/python bench/validity.py [--quick]`` (``--quick``: no demo labs).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from gaitscope.gait.validity import BOUNDS
from gaitscope.pipelines.twin import simulate

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
CLI = [sys.executable, "-m", "gaitscope"]
PATTERNS = ("normal", "in_toeing", "out_toeing", "drop_foot", "supination", "pronation")
STATIC_OF = {"PiG_Motion-FlatFoot-Hole.c3d": "PiG_Calibration-FlatFoot-Hole.c3d",
             "PiG_Motion-FlatFoot-One.c3d": "PiG_Calibration-FlatFoot-Hole.c3d",
             "subject01_walk1.trc": "subject01_static.trc"}


def _run(args: list[str]) -> tuple[int, str]:
    p = subprocess.run(CLI + args, capture_output=True, text=True)
    return p.returncode, (p.stdout + p.stderr).strip()


def _bound_key(key: str) -> str | None:
    """``stride_time_s_L_mean`` → ``stride_time_s``; ``None`` for what has no bound."""
    for name in sorted(BOUNDS, key=len, reverse=True):
        if key == name or key.startswith(name + "_L_mean") or key.startswith(name + "_R_mean"):
            return name
    return None


def _check(doc: dict) -> tuple[list[str], list[str]]:
    """(values outside their bounds, withheld "key: reason")."""
    outside = []
    for key, value in (doc.get("parameters") or {}).items():
        name = _bound_key(key)
        if name is None or value is None or (isinstance(value, float) and math.isnan(value)):
            continue
        b = BOUNDS[name]
        if not b.low <= value <= b.high:
            outside.append(f"{key}={value:.3g} outside {b.low:g}–{b.high:g}")
    withheld = [f"{k}: {v}" for k, v in (doc.get("withheld") or {}).items()
                if not k.endswith("_sd")]
    return outside, withheld


def _fmt(x: float | None, spec: str) -> str:
    return "—" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def _row(name: str, doc: dict, truth: dict | None = None) -> tuple[str, list[str], list[str]]:
    outside, withheld = _check(doc)
    p = doc.get("parameters") or {}
    g = doc.get("gait_check") or {}
    speed, cadence = p.get("speed_m_s"), p.get("cadence_steps_min")
    t = ""
    if truth:
        ts, tc = truth.get("speed_m_s"), truth.get("cadence_steps_min")
        t = (f"  walk's mean {_fmt(ts, '.3f')} m/s {_fmt(tc, '.1f')} /min"
             + (f"  err {100 * (speed - ts) / ts:+.1f} % {100 * (cadence - tc) / tc:+.1f} %"
                if speed is not None and cadence is not None and ts and tc
                and not math.isnan(speed) and not math.isnan(cadence) else ""))
    line = (f"{name:<44} {g.get('mode', '?'):<10} speed {_fmt(speed, '.3f'):>6} m/s  cadence "
            f"{_fmt(cadence, '.1f'):>6}  withheld {len(withheld):>2}{t}")
    return line, outside, withheld


def real(work: Path) -> list[tuple[str, dict]]:
    out = []
    files = sorted(p for p in DATA.rglob("*") if p.suffix.lower() in (".c3d", ".trc"))
    for f in files:
        args = ["analyze", str(f), "--out", str(work / f.stem)]
        if f.name in STATIC_OF:
            args += ["--static", str(f.parent / STATIC_OF[f.name])]
        rc, text = _run(args)
        if rc != 0:
            out.append((f"{f.parent.name}/{f.name}", {"error": text.splitlines()[-1]}))
            continue
        out.append((f"{f.parent.name}/{f.name}",
                    json.loads((work / f.stem / "parameters.json").read_text())))
    return out


def twin(work: Path) -> list[tuple[str, dict, dict]]:
    out = []
    cases = [(p, "walk") for p in PATTERNS] + [("normal", "balance"), ("normal", "treadmill")]
    for pattern, activity in cases:
        name = f"{pattern}_{activity}"
        scene = work / f"scene_{name}"
        # what ``gaitscope simulate --scene analysis --activity …`` writes, with its truth
        rendered, _ = simulate("analysis", scene, pattern=pattern,
                               **({"activity": activity} if activity != "walk" else {}))
        truth = rendered.trial.meta
        rc, text = _run(["analyze", str(scene / "walk.c3d"), "--static",
                         str(scene / "static.c3d"), "--out", str(work / name)])
        doc = (json.loads((work / name / "parameters.json").read_text()) if rc == 0
               else {"error": text.splitlines()[-1]})
        out.append((f"twin analysis {name}", doc, _truth(truth, activity)))
    return out


def labs(work: Path) -> list[tuple[str, dict, dict]]:
    """The stereo and markerless labs, the subject walking, balancing and on a
    treadmill: ``simulate`` the lab, write its session (``run --example``), ``run`` it."""
    out = []
    for lab in ("markerless", "stereo"):
        for activity in ("walk", "balance", "treadmill"):
            name = f"twin {lab} {activity}"
            folder = work / f"{lab}_{activity}"
            rendered, _ = simulate(lab, folder,
                                   **({"activity": activity} if activity != "walk" else {}))
            rc, text = _run(["run", "--example", lab])
            (folder / "session.toml").write_text(text + "\n")
            rc, text = _run(["run", str(folder / "session.toml")])
            docs = sorted(folder.rglob("parameters.json"))
            if rc != 0 or not docs:
                out.append((name, {"error": text.splitlines()[-1]}, {}))
                continue
            out.append((name, json.loads(docs[0].read_text()),
                        _truth(rendered.trial.meta, activity)))
    return out


def _truth(meta: dict, activity: str) -> dict:
    if activity == "balance":
        return {}
    return {k: meta.get(k) for k in ("speed_m_s", "cadence_steps_min")}


def demo(work: Path) -> list[tuple[str, dict, dict]]:
    folder = work / "demo"
    rc, text = _run(["demo", "--out", str(folder)])
    if rc != 0:
        return [("demo", {"error": text.splitlines()[-1]}, {})]
    out = []
    for doc_path in sorted(folder.rglob("parameters.json")):
        if "twin" in doc_path.relative_to(folder).parts:
            continue
        out.append((f"demo {doc_path.parent.relative_to(folder)}",
                    json.loads(doc_path.read_text()), {}))
    return out


def main() -> int:
    quick = "--quick" in sys.argv
    t0 = time.perf_counter()
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        print("real recordings (../shared/data)")
        if not DATA.exists():
            print("  (absent)")
        for name, doc in real(work) if DATA.exists() else []:
            if "error" in doc:
                print(f"{name:<44} error: {doc['error']}")
                continue
            line, outside, withheld = _row(name, doc)
            print(line)
            for w in withheld:
                print(f"{'':6}withheld {w}")
            failures += [f"{name}: {o}" for o in outside]
        print("\ndigital twin")
        rows = twin(work) + labs(work) + ([] if quick else demo(work))
        for name, doc, truth in rows:
            if "error" in doc:
                print(f"{name:<44} error: {doc['error']}")
                failures.append(f"{name}: {doc['error']}")
                continue
            line, outside, withheld = _row(name, doc, truth)
            print(line)
            for w in withheld:
                print(f"{'':6}withheld {w}")
            failures += [f"{name}: {o}" for o in outside]
            mode = (doc.get("gait_check") or {}).get("mode")
            expected = ("none" if "balance" in name else
                        "treadmill" if "treadmill" in name else "overground")
            in_view = "in view" in str((doc.get("gait_check") or {}).get("reason"))
            if name.startswith("twin ") and mode != expected:
                if expected != "none" and mode == "none" and in_view:
                    print(f"{'':6}walking, but no whole step in view: everything withheld")
                else:
                    failures.append(f"{name}: gait check says {mode}, truth {expected}")
            if name.startswith("twin analysis") and expected != "none" and withheld:
                failures.append(f"{name}: a twin walk lost {len(withheld)} values")
    print(f"\n{time.perf_counter() - t0:.0f} s")
    for f in failures:
        print("FAIL", f)
    return 1 if failures else 0


if __name__ == "__main__":
    raise SystemExit(main())
