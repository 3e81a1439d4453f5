"""One-screen summaries of data containers, as (field, value) rows for ``gaitscope info``."""

from __future__ import annotations

from collections import Counter
from typing import Any

import numpy as np

from gaitscope.data import (
    Analog,
    Angles,
    CameraRig,
    Events,
    Keypoints2D,
    Motion,
    Pressure,
    Subject,
    Trial,
)
from gaitscope.io.pose2sim import Pose2SimProject
from gaitscope.io.pose_model import PoseModelChoice
from gaitscope.skeleton import POSE_MODEL_TITLES

__all__ = ["summarize", "pose_model_rows"]

Rows = list[tuple[str, str]]


def _names(names: tuple[str, ...], limit: int = 12) -> str:
    shown = ", ".join(names[:limit])
    return f"{shown}, … (+{len(names) - limit})" if len(names) > limit else shown


def _motion(m: Motion) -> Rows:
    missing = m.missing_fraction()
    return [
        ("points", f"{m.n_points}: {_names(m.names)}"),
        ("frames", f"{m.n_frames} @ {m.rate_hz:g} Hz "
                   f"({m.duration_s:.2f} s, from t = {m.t0_s:g} s)"),
        ("frame", m.frame),
        ("missing", f"{missing.mean() * 100:.1f} % of point-frames"
                    + (f"; worst {m.names[int(missing.argmax())]} {missing.max() * 100:.0f} %"
                       if m.n_points and missing.max() > 0 else "")),
    ]


def _angles(a: Angles) -> Rows:
    return [("angles", f"{len(a.names)}: {_names(a.names)}"),
            ("angle frames", f"{a.n_frames} @ {a.rate_hz:g} Hz")]


def _events(e: Events) -> Rows:
    counts = Counter(f"{k} {s}".strip() for k, s in zip(e.kind, e.side, strict=True))
    if not len(e):
        return [("events", "none")]
    return [("events", f"{len(e)}: " + ", ".join(f"{k} ×{n}" for k, n in sorted(counts.items())))]


def _subject(s: Subject) -> Rows:
    rows = [("subject", f"{s.id}, height {s.height_m:g} m, mass {s.mass_kg:g} kg")]
    if s.parameters:
        rows.append(("parameters", ", ".join(f"{k} = {v:.4g}" for k, v in s.parameters.items())))
    return rows


def _analog(a: Analog) -> Rows:
    return [("analog", f"{len(a.names)} channels @ {a.rate_hz:g} Hz: {_names(a.names, 8)}")]


def _trial(t: Trial) -> Rows:
    rows = _motion(t.motion)
    for part, fn in ((t.angles, _angles), (t.events, _events), (t.subject, _subject),
                     (t.analog, _analog)):
        if part is not None:
            rows += fn(part)
    if t.label:
        rows.append(("label", t.label))
    return rows


def _rig(rig: CameraRig) -> Rows:
    rows = [("cameras", str(len(rig)))]
    for c in rig:
        rows.append((c.name, f"{c.size[0]}×{c.size[1]} px, "
                             f"f = ({c.K[0, 0]:.1f}, {c.K[1, 1]:.1f}), "
                             f"c = ({c.K[0, 2]:.1f}, {c.K[1, 2]:.1f}), "
                             f"k = {np.round(c.dist, 4).tolist()}, "
                             f"centre {np.round(c.center, 4).tolist()} m"))
    return rows


def _pressure(p: Pressure) -> Rows:
    force = p.force_n()
    return [
        ("frames", f"{p.n_frames} @ {p.rate_hz:g} Hz ({p.duration_s:.2f} s)"),
        ("sensels", f"{p.shape[0]} rows × {p.shape[1]} cols, pitch "
                    f"{p.pitch_m[0] * 1e3:g} × {p.pitch_m[1] * 1e3:g} mm"),
        ("peak pressure", f"{np.nanmax(p.kpa) if p.kpa.size else 0:.1f} kPa"),
        ("peak force", f"{force.max() if force.size else 0:.1f} N"),
    ]


def _keypoints(k: Keypoints2D) -> Rows:
    det = np.isfinite(k.confidence)
    return [("cameras", _names(k.camera_names)),
            ("keypoints", f"{k.n_points}: {_names(k.names)}"),
            ("frames", f"{k.n_frames} @ {k.rate_hz:g} Hz"),
            ("detected", f"{det.mean() * 100 if det.size else 0:.1f} % of keypoint-frames")]


def pose_model_rows(choice: PoseModelChoice) -> Rows:
    """The pose model keypoints were read with, how it was chosen and how well the
    people's anatomy fits it."""
    how = {"given": "as asked", "count": "the only model with this many points",
           "anatomy": "told by the body's layout"}[choice.how]
    rows = [("pose model", f"{choice.title} ({how})")]
    if choice.checked:
        others = [f"{POSE_MODEL_TITLES[m]} {100 * f:.0f} %" for m, f in choice.fit.items()
                  if m != choice.model and f == f]
        fit = choice.fit[choice.model]
        rows.append(("anatomy check", f"hip–knee–ankle order fits {100 * fit:.0f} % of "
                                      f"{choice.checked} frames"
                                      + (f" ({', '.join(others)})" if others else "")))
    return rows


def _pose2sim(p: Pose2SimProject) -> Rows:
    rows = [("Config.toml", ", ".join(str(c) for c in p.config) or "none"),
            ("pose model (Config)", POSE_MODEL_TITLES[p.pose_model] if p.pose_model else "—"),
            ("frame rate", f"{p.rate_hz:g} Hz" if p.rate_hz else "not stated"),
            ("calibration", str(p.calibration))]
    how = "by name" if p.matched_by == "name" else "in order"
    rows += [(cam, f"{folder} (matched {how})") for cam, folder in
             zip(p.rig.names, p.keypoints, strict=True)]
    return rows


def _depth(d: np.ndarray) -> Rows:
    valid = np.isfinite(d)
    rows = [("image", f"{d.shape[1]}×{d.shape[0]} px"),
            ("valid", f"{valid.mean() * 100:.1f} % of pixels")]
    if valid.any():
        rows.append(("depth", f"{np.nanmin(d):.3f} – {np.nanmax(d):.3f} m "
                              f"(median {np.nanmedian(d):.3f} m)"))
        if np.nanpercentile(d, 99) > _FARTHEST_M:
            rows.append(("check", f"over 1 % of the pixels lie beyond {_FARTHEST_M:g} m, farther "
                                  "than RGB-D cameras measure: is the depth scale right? "
                                  "(--depth-scale; TUM files: 5000 units per metre)"))
    return rows


_FARTHEST_M = 10.0
"""Farther than RGB-D cameras measure (Kinect, RealSense, Azure Kinect: 0.3–10 m)."""


def summarize(obj: Any) -> Rows:
    """(field, value) rows describing any gaitscope container or reader result."""
    for cls, fn in ((Trial, _trial), (Motion, _motion), (Angles, _angles), (CameraRig, _rig),
                    (Pressure, _pressure), (Keypoints2D, _keypoints), (Events, _events),
                    (PoseModelChoice, pose_model_rows), (Pose2SimProject, _pose2sim)):
        if isinstance(obj, cls):
            return fn(obj)
    if isinstance(obj, np.ndarray) and obj.ndim == 2:
        return _depth(obj)
    if hasattr(obj, "__dataclass_fields__"):  # e.g. VideoInfo
        return [(k, str(getattr(obj, k))) for k in obj.__dataclass_fields__]
    return [("value", repr(obj))]
