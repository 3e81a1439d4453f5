"""Which pose model a keypoint file holds: by its count, and by anatomy where counts tie.

Keypoint files (OpenPose JSON and the formats that copy it) store the points of a pose
model in that model's order, without naming the model.  The count tells most models
apart, but not all: OpenPose BODY_25 and BODY_25B both have 25 points, in different
orders, and a file of one read as the other gives every joint a wrong name.  So the
count alone never decides between models that share it; :func:`choose_pose_model`
reads each candidate order against the anatomy of the people in the files:

- **limb order** — down each leg, every detected pair of hip, knee and ankle is in
  that order in the image (the hip above the knee above the ankle), the heel and the
  big toe lie below the knee, and where all three joints are seen the thigh is between
  a third and three times the shank's image length (a close camera foreshortens);
- **trunk** — the shoulders lie above the hips;
- **left/right** — where the hips and the shoulders are each wider apart than a fifth
  of the trunk, the left hip lies on the same side of the right one as the left
  shoulder of the right one.

A detection *fits* when every check that its detected points allow passes; it counts
when a pair of hip, knee and ankle of one leg is detected (a camera close to the floor
may see no hip).  The model whose fit is at least ``min_fit``
and at least ``min_margin`` above every other candidate's is chosen (or one nearly
faultless, at least 95 %, while another fails at least four times as often and 10 points
more: a camera that sees the legs alone leaves a wrong order few checks to fail), and
the user is told so; otherwise no model is chosen and the user is asked to name it.

Assumed (and the reason the checks are what they are): the people are standing or
walking upright in cameras held upright (image y pointing down to the floor), the
situation of a gait laboratory.  A lying or upside-down person, or a rotated camera,
fails the checks: then the model must be named.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field

import numpy as np

from gaitscope.errors import InvalidInput
from gaitscope.skeleton import (
    POSE_MODEL_TITLES,
    keypoint_models_for_count,
    keypoint_names,
    pose_model_key,
)

__all__ = ["PoseModelChoice", "anatomical_fit", "choose_pose_model"]

_SIDES = ("l", "r")


@dataclass(frozen=True)
class PoseModelChoice:
    """The pose model a file is read with, and why.

    Attributes
    ----------
    model
        Its key in :data:`gaitscope.skeleton.KEYPOINT_MODELS` (``"body25b"`` …).
    how
        ``"given"`` (named by the user), ``"count"`` (the only model with that many
        points) or ``"anatomy"`` (chosen among models of the same count).
    fit
        Candidate model → share of the checked detections whose anatomy fits its order
        (NaN when none could be checked).
    checked
        Detections (a person in one camera frame) whose legs could be checked.
    note
        What the user should be told (the choice by anatomy, or a poor fit), or None.
    """

    model: str
    how: str
    fit: dict[str, float] = field(default_factory=dict)
    checked: int = 0
    note: str | None = None

    @property
    def title(self) -> str:
        """The model's name as users know it (``"BODY_25B"``)."""
        return POSE_MODEL_TITLES[self.model]


def _pct(v: float) -> str:
    return "—" if not math.isfinite(v) else f"{100 * v:.0f} %"


def _centre(pair: dict[str, np.ndarray]) -> np.ndarray:
    """Mean of the detected ones of a left/right pair ``(detections, 2)``; NaN if none."""
    both = np.stack([pair["l"], pair["r"]])
    seen = np.isfinite(both)
    with np.errstate(invalid="ignore"):
        return np.where(seen, both, 0.0).sum(axis=0) / seen.sum(axis=0)


def anatomical_fit(people: np.ndarray, model: str, *, min_confidence: float = 0.2
                   ) -> tuple[float, int]:
    """How well detections fit the anatomy of a standing person in ``model``'s order.

    Parameters
    ----------
    people
        ``(detections, points, 3)`` of ``x, y, confidence`` (pixels, y down; NaN or
        confidence 0 where a point is missing): every person of every camera frame.
    model
        The pose model whose order is tried (its point count must be ``points``).
    min_confidence
        Points below this confidence are taken as missing.

    Returns
    -------
    fit, checked
        The share of checked detections passing every check of the module notes (NaN
        when none could be checked), and how many were checked.
    """
    names = keypoint_names(model)
    a = np.asarray(people, dtype=float)
    if a.ndim != 3 or a.shape[1:] != (len(names), 3):
        raise InvalidInput(f"expected (detections, {len(names)}, 3), got {a.shape}",
                           source="io.pose_model", field="people")
    seen = np.isfinite(a).all(axis=-1) & (np.nan_to_num(a[..., 2]) >= min_confidence)
    xy = np.where(seen[..., None], a[..., :2], np.nan)
    where = {n: i for i, n in enumerate(names)}

    def point(name: str) -> np.ndarray:
        return xy[:, where[name]] if name in where else np.full((len(a), 2), np.nan)

    hip, knee, ankle, heel, toe, shoulder = (
        {s: point(f"{j}_{s}") for s in _SIDES}
        for j in ("hip", "knee", "ankle", "heel", "toe", "shoulder"))
    ok = np.ones(len(a), dtype=bool)
    checked = np.zeros(len(a), dtype=bool)
    with np.errstate(invalid="ignore", divide="ignore"):
        for s in _SIDES:
            # each detected pair down the leg in order (hip, knee, ankle; the knee above
            # the heel and toe); a pair of hip, knee and ankle makes the detection count
            for upper, lower, counts in ((hip, knee, True), (knee, ankle, True),
                                         (hip, ankle, True), (knee, heel, False),
                                         (knee, toe, False)):
                pair = np.isfinite(upper[s][:, 1] + lower[s][:, 1])
                ok &= (upper[s][:, 1] < lower[s][:, 1]) | ~pair
                if counts:
                    checked |= pair
            thigh = np.linalg.norm(hip[s] - knee[s], axis=1)
            shank = np.linalg.norm(knee[s] - ankle[s], axis=1)
            leg = np.isfinite(thigh + shank)
            ok &= ((thigh > shank / 3) & (thigh < 3 * shank)) | ~leg
        hips_c, shoulders_c = _centre(hip), _centre(shoulder)
        trunk = np.isfinite(hips_c[:, 1] + shoulders_c[:, 1])
        ok &= (shoulders_c[:, 1] < hips_c[:, 1]) | ~trunk
        length = np.linalg.norm(hips_c - shoulders_c, axis=1)
        dx_hip = hip["l"][:, 0] - hip["r"][:, 0]
        dx_sh = shoulder["l"][:, 0] - shoulder["r"][:, 0]
        wide = (np.abs(dx_hip) > 0.2 * length) & (np.abs(dx_sh) > 0.2 * length)
        ok &= (np.sign(dx_hip) == np.sign(dx_sh)) | ~wide
    n = int(checked.sum())
    return (float((ok & checked).sum() / n) if n else float("nan")), n


def choose_pose_model(people: np.ndarray, *, model: str | None = None,
                      source: str | os.PathLike[str] | None = None, min_fit: float = 0.8,
                      min_margin: float = 0.3, min_checked: int = 10, poor_fit: float = 0.5
                      ) -> PoseModelChoice:
    """The pose model of detections ``(detections, points, 3)`` (module notes).

    Parameters
    ----------
    people
        Every person of every camera frame: ``x, y, confidence`` (see
        :func:`anatomical_fit`).
    model
        The model the user named (any spelling, :func:`gaitscope.skeleton.
        pose_model_key`): used as it is, after checking its count.
    source
        The file or folder to name in errors.
    min_fit, min_margin, min_checked
        Between models of the same count, the chosen one fits at least ``min_fit`` of
        the checked detections, and ``min_margin`` more than any other, over at least
        ``min_checked`` checked detections.
    poor_fit
        A model named or alone at its count whose fit is below this is read as it is,
        with a note asking the user to check it.

    Raises
    ------
    InvalidInput
        Naming ``source`` and ``field="model"``: an unknown model, a named model whose
        count is not the files', no model with that count, or several whose anatomy
        does not settle it.
    """
    a = np.asarray(people, dtype=float)
    n = a.shape[1] if a.ndim == 3 else 0
    if model is not None:
        try:
            key = pose_model_key(model)
        except InvalidInput as exc:
            raise InvalidInput(exc.message, source=source, field="model") from None
        size = len(keypoint_names(key))
        if size != n:
            raise InvalidInput(f"{POSE_MODEL_TITLES[key]} has {size} keypoints but the files "
                               f"have {n}", source=source, field="model")
        candidates: tuple[str, ...] = (key,)
    else:
        candidates = keypoint_models_for_count(n)
    if not candidates:
        known = ", ".join(f"{POSE_MODEL_TITLES[k]} {len(keypoint_names(k))}"
                          for k in POSE_MODEL_TITLES)
        raise InvalidInput(f"no known pose model has {n} keypoints (known: {known}); pass "
                           "model= (--pose-model)", source=source, field="model")
    fits = {c: anatomical_fit(a, c) for c in candidates}
    fit = {c: f for c, (f, _) in fits.items()}
    checked = max(k for _, k in fits.values())
    if len(candidates) == 1:
        key = candidates[0]
        how = "given" if model is not None else "count"
        note = None
        if not checked:
            note = (f"read as {POSE_MODEL_TITLES[key]}; no frame shows a hip, knee and ankle, "
                    "so its keypoint order could not be checked")
        elif fit[key] < poor_fit:
            why = "as asked" if how == "given" else f"the only model with {n} keypoints"
            note = (f"read as {POSE_MODEL_TITLES[key]} ({why}), but only {_pct(fit[key])} of "
                    "the frames show its hip–knee–ankle order of an upright person: check "
                    "the pose model (--pose-model)")
        return PoseModelChoice(key, how, fit, checked, note)
    ranked = sorted(candidates, key=lambda c: -np.nan_to_num(fit[c], nan=-1.0))
    best, others = ranked[0], ranked[1:]
    runner = max(np.nan_to_num(fit[c], nan=0.0) for c in others)
    scores = ", ".join(f"{POSE_MODEL_TITLES[c]} {_pct(fit[c])}" for c in ranked)
    # clear: ``min_margin`` ahead, or nearly faultless where the other fails several times
    # as often (a close camera that sees the legs alone leaves a wrong order few checks
    # to fail: BODY_25 100 % against BODY_25B 87 % on an RGB-D camera behind the walker)
    clear = (fit[best] - runner >= min_margin or
             (fit[best] >= 0.95 and fit[best] - runner >= 0.1
              and 1 - runner >= 4 * (1 - fit[best])))
    if checked < min_checked or not (fit[best] >= min_fit and clear):
        why = (f"too few frames ({checked}) show a leg's hip, knee or ankle to tell them apart"
               if checked < min_checked else
               f"neither keypoint order fits the frames' anatomy clearly ({scores})")
        raise InvalidInput(f"{n} keypoints could be "
                           f"{' or '.join(POSE_MODEL_TITLES[c] for c in candidates)}, and "
                           f"{why}; pass model= (--pose-model)", source=source, field="model")
    rest = ", ".join(f"{POSE_MODEL_TITLES[c]}'s in {_pct(fit[c])}" for c in others)
    note = (f"read as {POSE_MODEL_TITLES[best]}: its hip–knee–ankle order fits in "
            f"{_pct(fit[best])} of the frames, {rest}")
    return PoseModelChoice(best, "anatomy", fit, checked, note)
