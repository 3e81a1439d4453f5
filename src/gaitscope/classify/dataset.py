"""Recognition data sets: every trial's three feature sets, labels and subjects.

One :class:`GaitDataset` holds, per sample (one walking trial):

- ``angles`` — the 30 Table I angles (:func:`gaitscope.kinematics.features.segment_angles`),
  cycle-stacked, radians (:mod:`gaitscope.classify.features`): input of the SVM (via
  histograms) and the BiLSTM;
- ``seven`` — ref. [11]'s seven angles, cycle-stacked the same way (BiLSTM-[11]);
- ``steps`` — ref. [7]'s gait features ``(3,)`` (SVM-[7]).

:func:`build_dataset` makes one from motions and events, :func:`folder_dataset` from a
folder of C3D trials named as a cohort's (:mod:`gaitscope.naming`); the twin's cohort
sets are built by :func:`gaitscope.pipelines.twin.twin_datasets`.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gaitscope import io
from gaitscope.classify.baselines import seven_angles, step_features
from gaitscope.classify.features import gait_cycles, stack_cycles
from gaitscope.data import Events, Motion, Trial
from gaitscope.errors import InvalidInput
from gaitscope.gait.events import ZeniEvents
from gaitscope.io.limits import check_npz
from gaitscope.kinematics.features import segment_angles
from gaitscope.naming import parse_trial_name

__all__ = ["GaitDataset", "FOUR_CLASSES", "sample_features", "build_dataset",
           "folder_dataset"]

FOUR_CLASSES = ("normal", "in_toeing", "out_toeing", "drop_foot")
"""The four patterns of seed 001, Table IV."""

@dataclass(frozen=True, eq=False)
class GaitDataset:
    """Features of ``n`` samples (module notes).

    Attributes
    ----------
    angles : numpy.ndarray
        ``(n, frames, 30)`` radians, cycle-stacked.
    seven : numpy.ndarray
        ``(n, frames7, 7)`` radians, cycle-stacked.
    steps : numpy.ndarray
        ``(n, 3)``: step length (m), cycle time (s), step-length symmetry (%).
    y : numpy.ndarray
        ``(n,)`` pattern labels.
    subjects : numpy.ndarray
        ``(n,)`` subject ids.
    ids : numpy.ndarray
        ``(n,)`` sample names (file stems, ``S01_normal_01`` …).
    source : str
        Where the features come from (``"GT"``, or the EST pipeline).
    dropped : tuple of str
        Trials left out (no usable gait cycle), with the reason.
    """

    angles: np.ndarray
    seven: np.ndarray
    steps: np.ndarray
    y: np.ndarray
    subjects: np.ndarray
    ids: np.ndarray
    source: str = ""
    dropped: tuple[str, ...] = field(default=())

    def __len__(self) -> int:
        return len(self.y)

    def subset(self, keep: np.ndarray | Sequence[str]) -> GaitDataset:
        """The samples where ``keep`` (a boolean mask or a list of labels to keep)."""
        keep = np.asarray(keep)
        if keep.dtype != bool:
            keep = np.isin(self.y, keep)
        return GaitDataset(self.angles[keep], self.seven[keep], self.steps[keep], self.y[keep],
                           self.subjects[keep], self.ids[keep], self.source, self.dropped)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write to a ``.npz`` file atomically; returns the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".npz.part")
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez_compressed(f, angles=self.angles, seven=self.seven, steps=self.steps,
                                    y=self.y.astype(str), subjects=self.subjects.astype(str),
                                    ids=self.ids.astype(str),
                                    source=np.array(self.source),
                                    dropped=np.array(self.dropped, dtype=str))
            os.replace(tmp, path)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> GaitDataset:
        """Read a file written by :meth:`save`; :class:`InvalidInput` naming it if unusable."""
        check_npz(path)
        try:
            with np.load(path, allow_pickle=False) as z:
                return cls(z["angles"], z["seven"], z["steps"], z["y"], z["subjects"],
                           z["ids"], str(z["source"]), tuple(z["dropped"].tolist()))
        except (OSError, KeyError, ValueError, EOFError) as e:
            raise InvalidInput(f"not a readable gait data set ({type(e).__name__}: {e})",
                               source=path) from None


def sample_features(motion: Motion, events: Events, *,
                    floor_normal: Sequence[float] = (0.0, 0.0, 1.0), level_frame: bool = True,
                    **cycle_options) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
    """The three feature sets of one trial.

    Parameters
    ----------
    motion
        Joint centres ``(frames, points, 3)``, metres, canonical names.
    events
        Heel strikes (and toe offs, for the step features), same clock.
    floor_normal
        Up normal ``(3,)`` in ``motion``'s frame.
    level_frame
        Body frame {H} levelled by the floor (``True``, our default) or from the
        pelvis velocity (seed 001, eq. (2)).  Levelled because the velocity frame
        follows the noise of estimated hips (on the twin's EST joints the RMS error of
        φ_y is 24° with eq. (2), 9° levelled) and because it recognised better even
        on GT (SVM, LOSO, 16 × 6 × 8 twin: 37.9 % levelled vs 33.6 %).
    **cycle_options
        Passed to :func:`~gaitscope.classify.features.gait_cycles`.

    Returns
    -------
    angle_cycles, seven_cycles
        Lists of ``(frames_c, 30)`` and ``(frames_c, 7)`` radians.
    steps
        ``(3,)`` ref. [7]'s features.
    """
    table1 = segment_angles(motion, floor_normal=floor_normal, level_frame=level_frame)
    a = gait_cycles(table1, events, **cycle_options)
    s = gait_cycles(seven_angles(motion, floor_normal=floor_normal), events, **cycle_options)
    return a, s, step_features(Trial(motion), events)


def build_dataset(items: Iterable[tuple[Motion, Events, str, str, str]], *, source: str = "",
                  on_item: Callable[[], None] | None = None, **options) -> GaitDataset:
    """Features of many trials.

    Parameters
    ----------
    items
        ``(motion, events, label, subject, sample_id)`` per trial.
    source
        Stored in the data set (``"GT"``, the EST pipeline …).
    on_item
        Called after each trial (progress).
    **options
        Passed to :func:`sample_features`.

    Returns
    -------
    GaitDataset
        Trials without a usable cycle are left out and listed in ``dropped``.
    """
    a_all, s_all, st_all, ys, subs, ids, dropped = [], [], [], [], [], [], []
    for motion, events, label, subject, sample_id in items:
        try:
            a, s, st = sample_features(motion, events, **options)
        except InvalidInput as e:
            dropped.append(f"{sample_id}: {e}")
            continue
        if not a or not s:
            dropped.append(f"{sample_id}: no usable gait cycle")
        else:
            a_all.append(a)
            s_all.append(s)
            st_all.append(st)
            ys.append(label)
            subs.append(subject)
            ids.append(sample_id)
        if on_item is not None:
            on_item()
    if not ys:
        raise InvalidInput("no trial has a usable gait cycle", source=source or "dataset",
                           field="items")
    return GaitDataset(stack_cycles(a_all), stack_cycles(s_all), np.array(st_all),
                       np.array(ys), np.array(subs), np.array(ids), source, tuple(dropped))


def folder_dataset(folder: str | os.PathLike[str], *, labelled: bool = True,
                   on_item: Callable[[], None] | None = None, **options) -> GaitDataset:
    """Data set of a folder of C3D trials (as ``gaitscope simulate --scene cohort`` writes).

    Labels and subjects come from the file names (:func:`parse_trial_name`; the C3D
    does not store the label); events from the file, else detected with
    :class:`~gaitscope.gait.events.ZeniEvents`; the floor is z = 0 (lab frame, +z up).
    ``folder`` may also be one C3D file.  With ``labelled=False`` a name that does not
    parse gets the label ``""`` and its stem as subject (for prediction).
    """
    folder = Path(folder)
    files = sorted(folder.glob("*.c3d")) if folder.is_dir() else \
        [folder] if folder.suffix.lower() == ".c3d" and folder.is_file() else []
    if not files:
        raise InvalidInput("no .c3d trials found", source=folder, field="folder")

    def items():
        for f in files:
            try:
                subject, pattern, _ = parse_trial_name(f)
            except InvalidInput:
                if labelled:
                    raise
                subject, pattern = f.stem, ""
            trial = io.read(f)
            ev = trial.events if trial.events is not None and len(trial.events) else \
                ZeniEvents().detect(trial).events_
            yield trial.motion, ev, pattern, subject, f.stem

    return build_dataset(items(), source=f"C3D folder {folder}", on_item=on_item, **options)
