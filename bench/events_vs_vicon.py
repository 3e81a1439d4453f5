"""Gait events of gaitscope's detectors against the events stored in Vicon C3D files.

Straight walks of ``../shared/data/c3d`` (the turning walk HC002D25 is reported
separately); events within 200 ms of a trial's ends are ignored.  Prints, per file
and detector, the median absolute error (ms) and mean signed error per kind and the
missed / false counts, then the pooled medians.  Then the truth under Vicon's events:
the force plates (vertical force above 20 N for more than 0.3 s: foot strike and foot
off of the foot on the plate, the side that of the nearest stored foot strike; a plate
whose contact starts more than 30 ms from the stored strike was stepped on partly and is
left out), against which both our refined detector and Vicon's stored events are
scored.  Also the twin (normal, drop foot, diagonal) against its truth.  Runs in a few
seconds.

    .venv/bin/python bench/events_vs_vicon.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from gaitscope.gait.events import OConnorEvents, ZeniEvents, match_events
from gaitscope.io.c3d import read_c3d
from gaitscope.sim import simulate_walk, walk

C3D = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "c3d"
STRAIGHT = ("btk/PiG_Motion-FlatFoot-Hole.c3d", "btk/PiG_Motion-FlatFoot-One.c3d",
            "biomechzoo/HC002D06.c3d", "gaitalytics/test_small.c3d")
TURNING = ("biomechzoo/HC002D25.c3d",)
DETECTORS = {
    "zeni (paper)": lambda: ZeniEvents(refine_heel_strike=False, refine_toe_off=False),
    # the refinement before the heel cues and step checks (foot-centre landing only)
    "zeni landing": lambda: ZeniEvents(heel_strike_cues=("landing",), check_steps=False),
    "zeni refined": lambda: ZeniEvents(),
    "oconnor": lambda: OConnorEvents(),
}


def _row(name: str, trial, det) -> dict:
    ev = det.detect(trial).events_
    m = trial.motion
    r = match_events(ev, trial.events, start_s=m.t0_s, end_s=m.t0_s + m.duration_s)
    hs, to = r.errors_s["heel_strike"], r.errors_s["toe_off"]
    print(f"  {name:<16} HS {r.median_abs_ms('heel_strike'):6.1f} ms (mean "
          f"{np.mean(hs) * 1e3 if len(hs) else np.nan:+6.1f})  TO "
          f"{r.median_abs_ms('toe_off'):6.1f} ms (mean "
          f"{np.mean(to) * 1e3 if len(to) else np.nan:+6.1f})  missed "
          f"{sum(r.missed.values())}  false {sum(r.false.values())}")
    return {"hs": hs, "to": to, "missed": sum(r.missed.values()), "false": sum(r.false.values())}


def plate_events(trial, threshold_n: float = 20.0, min_contact_s: float = 0.3
                 ) -> list[tuple[str, float, float]]:
    """``(side, foot strike s, foot off s)`` of each clean contact on a force plate."""
    a = trial.analog
    if a is None:
        return []
    stored = trial.events.select(kind="heel_strike")
    out = []
    for k, name in enumerate(a.names):
        if not name.lower().replace("force.", "").startswith("fz"):
            continue
        fz = np.asarray(a.values[:, k], float)
        load = np.abs(fz - np.median(fz[:20])) > threshold_n
        edges = np.flatnonzero(np.diff(load.astype(int))) + 1
        for on, off in zip(edges[:-1], edges[1:], strict=True):
            t_on, t_off = a.t0_s + on / a.rate_hz, a.t0_s + off / a.rate_hz
            if not load[on] or t_off - t_on < min_contact_s or not len(stored):
                continue
            i = int(np.argmin(np.abs(stored.time_s - t_on)))
            if abs(stored.time_s[i] - t_on) <= 0.03:
                out.append((str(stored.side[i]), t_on, t_off))
    return out


def _nearest_ms(times: np.ndarray, t: float) -> float:
    return float((times[np.argmin(np.abs(times - t))] - t) * 1e3) if len(times) else np.nan


def against_plates() -> None:
    """Refined Zeni and Vicon's stored events against the force plates."""
    print("against the force plates (signed error, ms; foot strike / foot off):")
    ours_all, vicon_all = [], []
    for rel in STRAIGHT + TURNING:
        path = C3D / rel
        if not path.exists():
            continue
        trial = read_c3d(path)
        ev = ZeniEvents().detect(trial).events_
        for side, on, off in plate_events(trial):
            ours = (_nearest_ms(ev.times(side=side, kind="heel_strike"), on),
                    _nearest_ms(ev.times(side=side, kind="toe_off"), off))
            vicon = (_nearest_ms(trial.events.times(side=side, kind="heel_strike"), on),
                     _nearest_ms(trial.events.times(side=side, kind="toe_off"), off))
            ours_all.append(ours)
            vicon_all.append(vicon)
            print(f"  {rel:<34} {side}  ours {ours[0]:+6.1f} / {ours[1]:+6.1f}   "
                  f"Vicon's {vicon[0]:+6.1f} / {vicon[1]:+6.1f}")
    for name, e in (("zeni refined", ours_all), ("Vicon's events", vicon_all)):
        if e:
            e = np.abs(np.array(e))
            print(f"  {name:<16} foot strike median {np.median(e[:, 0]):5.1f} max "
                  f"{e[:, 0].max():5.1f}   foot off median {np.median(e[:, 1]):5.1f} max "
                  f"{e[:, 1].max():5.1f}  (n = {len(e)})")


def main() -> None:
    pooled: dict[str, dict[str, list]] = {k: {"hs": [], "to": [], "missed": [], "false": []}
                                          for k in DETECTORS}
    for group, files in (("straight", STRAIGHT), ("turning", TURNING)):
        for rel in files:
            path = C3D / rel
            if not path.exists():
                print(f"{rel}: absent, skipped")
                continue
            trial = read_c3d(path)
            print(f"{rel} ({group}, {len(trial.events)} stored events)")
            for name, make in DETECTORS.items():
                r = _row(name, trial, make())
                if group == "straight":
                    for k in r:
                        pooled[name][k].append(r[k])
    print("pooled over the straight walks (median |error|, ms):")
    for name, p in pooled.items():
        if p["hs"]:
            hs, to = np.concatenate(p["hs"]), np.concatenate(p["to"])
            print(f"  {name:<16} HS {np.median(np.abs(hs)) * 1e3:5.1f}  TO "
                  f"{np.median(np.abs(to)) * 1e3:5.1f}  missed {sum(p['missed'])}  "
                  f"false {sum(p['false'])}  (n = {len(hs)} + {len(to)})")
    peer = pooled["zeni (paper)"]
    if peer["hs"]:
        ref_hs = np.median(np.abs(np.concatenate(peer["hs"])))
        ref_to = np.median(np.abs(np.concatenate(peer["to"])))
        for name, p in pooled.items():
            hs, to = np.concatenate(p["hs"]), np.concatenate(p["to"])
            r_hs = np.median(np.abs(hs)) / ref_hs
            r_to = np.median(np.abs(to)) / ref_to
            print(f"  ratio to the paper's Zeni: {name:<16} HS {r_hs:4.2f}  TO {r_to:4.2f}")
    against_plates()
    print("digital twin against its truth:")
    twins = {"normal": walk(duration_s=6.0), "drop_foot": walk(duration_s=6.0,
                                                                 pattern="drop_foot"),
             "diagonal": simulate_walk(heading_rad=np.radians(35), duration_s=6.0)}
    for label, trial in twins.items():
        print(f" twin {label}")
        for name, make in DETECTORS.items():
            _row(name, trial, make())


if __name__ == "__main__":
    main()
