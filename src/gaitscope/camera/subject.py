"""One subject among several people in view: the person every camera agrees on.

A 2D detector lists everyone it sees.  Taking each camera's most confident person on
its own lets the cameras disagree on who the subject is (a bystander close to one
camera outshines the walker there), and the triangulation then mixes two people.
:func:`main_person` associates the people across cameras and over time
(:class:`~gaitscope.camera.associate.PersonAssociator`) and keeps the one seen the
most — the most camera frames (a person in one camera's frame counts once) — the
others ignored.

Assumed: the subject is the person the cameras see the most over the recording (a
gait laboratory films its subject; bystanders pass, stand at the side or are seen
by fewer cameras).  When a second person is seen nearly as much the choice is
reported as uncertain, and capturing each person (``--people``) is the way out.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitscope.camera.associate import Detections, PersonAssociator
from gaitscope.data.camera import CameraRig
from gaitscope.data.keypoints import Keypoints2D
from gaitscope.errors import InvalidInput

__all__ = ["MainPerson", "main_person"]

_SOURCE = "camera.subject"


@dataclass(frozen=True, eq=False)
class MainPerson:
    """The subject found among the people in view, and how clearly.

    Attributes
    ----------
    keypoints
        The subject's 2D keypoints ``(cameras, frames, points, 2)``, each camera on its
        own clock and frame count (as :func:`gaitscope.io.openpose.read_openpose`
        gives them), NaN where the subject was not found.
    views
        ``(persons,)`` camera frames in which each associated person was seen.
    index
        Which of them is the subject.
    n_cameras
        ``(persons,)`` cameras that saw each person at least once.
    note
        One sentence for the user: who was followed and who was left out.
    """

    keypoints: Keypoints2D
    views: np.ndarray
    index: int
    n_cameras: np.ndarray
    note: str


def _shifts(offsets_s: np.ndarray | None, n_cameras: int, rate_hz: float) -> np.ndarray:
    """Whole frames by which each camera starts after the earliest, ``(cameras,)``."""
    off = np.zeros(n_cameras) if offsets_s is None else np.asarray(offsets_s, dtype=float)
    if off.shape != (n_cameras,) or not np.isfinite(off).all():
        raise InvalidInput(f"expected {n_cameras} finite offsets, got {offsets_s!r}",
                           source=_SOURCE, field="offsets_s")
    shift = np.rint((off - off[0]) * rate_hz).astype(int)
    return shift - shift.min()


def main_person(detections: Detections, rig: CameraRig, *, rate_hz: float,
                names: Sequence[str], offsets_s: np.ndarray | None = None,
                associator: PersonAssociator | None = None, close_share: float = 0.8
                ) -> MainPerson:
    """The person seen the most across the cameras (module notes).

    Parameters
    ----------
    detections
        ``[camera][frame] (people, points, 3)`` of ``x, y, confidence``, each camera on
        its own clock (:func:`gaitscope.io.openpose.read_openpose_people`).
    rig
        The calibrated cameras, in the order of ``detections``.
    rate_hz
        Frame rate of every camera.
    names
        The keypoint names.
    offsets_s
        Start of each camera's clock on camera 0's, seconds (default: synchronous).  The
        people are associated on frames aligned to the nearest whole frame; the result
        goes back to each camera's own clock.
    associator
        A :class:`~gaitscope.camera.associate.PersonAssociator` (default settings if
        None).
    close_share
        A second person seen in at least this share of the subject's camera frames makes
        the note say that the choice is uncertain.

    Raises
    ------
    InvalidInput
        Camera counts that differ from the rig, bad offsets, or nobody seen
        consistently by two cameras at once.
    """
    if len(detections) != len(rig):
        raise InvalidInput(f"{len(detections)} cameras of detections but {len(rig)} in the "
                           "calibration", source=_SOURCE, field="cameras")
    names = tuple(names)
    shift = _shifts(offsets_s, len(rig), rate_hz)
    lengths = [len(d) for d in detections]
    n = max(k + s for k, s in zip(lengths, shift, strict=True))
    empty = np.zeros((0, len(names), 3))
    aligned = [[empty] * s + list(d) + [empty] * (n - s - len(d))
               for d, s in zip(detections, shift, strict=True)]
    assoc = associator if associator is not None else PersonAssociator()
    assoc.fit(aligned, rig, rate_hz=rate_hz, names=names)
    if not assoc.persons_:
        raise InvalidInput("no person was seen consistently by two cameras at once: check "
                           "that the calibration belongs to these cameras and that they are "
                           "synchronised (offsets)", source=_SOURCE, field="keypoints")
    seen = np.stack([np.isfinite(p.xy).all(axis=-1).any(axis=-1) for p in assoc.persons_])
    views = seen.sum(axis=(1, 2))                                     # (persons,)
    cams = seen.any(axis=2).sum(axis=1)
    best = int(np.argmax(views))
    p = assoc.persons_[best]
    xy = np.full((len(rig), max(lengths), len(names), 2), np.nan)
    conf = np.full(xy.shape[:3], np.nan)
    for c, (k, s) in enumerate(zip(lengths, shift, strict=True)):
        xy[c, :k], conf[c, :k] = p.xy[c, s:s + k], p.confidence[c, s:s + k]
    frames = 100 * seen[best].any(axis=0).mean()
    where = f"{cams[best]} cameras, {frames:.0f} % of the frames"
    if len(views) == 1:
        note = ("several people in view: the analysis follows the one seen consistently "
                f"across the cameras ({where}); the others are left out")
    else:
        note = (f"{len(views)} people seen across the cameras: the analysis follows the one "
                f"seen most ({where}); the others are left out")
    close = [k for k in range(len(views)) if k != best and views[k] >= close_share * views[best]]
    if close:
        note += (f"; {len(close)} other{'s' if len(close) > 1 else ''} seen nearly as much: "
                 "check who was followed, or capture every person (--people)")
    return MainPerson(Keypoints2D(xy, conf, names, rate_hz, rig.names), views, best, cams,
                      note)
