"""Convert trajectories between C3D, TRC and CSV (and C3D model angles to MOT)."""

from __future__ import annotations

import os
from pathlib import Path

from gaitscope import io
from gaitscope.data import Angles, Motion, Trial
from gaitscope.errors import InvalidInput

__all__ = ["convert_file"]


def convert_file(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> list[str]:
    """Read ``src`` and write what ``dst``'s format can hold.

    Returns
    -------
    list of str
        What ``src`` held that ``dst``'s format cannot (e.g. events in a TRC file).
    """
    src, dst = Path(src), Path(dst)
    if src.resolve() == dst.resolve():
        raise InvalidInput("input and output are the same file", source=dst)
    obj = io.read(src)
    out_fmt = io.format_of(dst)
    holds = out_fmt.holds
    trial = obj if isinstance(obj, Trial) else None
    if holds == "Trial":
        if isinstance(obj, Motion):
            obj = Trial(obj)
        elif not isinstance(obj, Trial):
            raise InvalidInput(f"a {type(obj).__name__} cannot be written as {out_fmt.name}",
                               source=src)
        io.write(dst, obj)
        return []
    if holds == "Angles":
        angles = trial.angles if trial is not None else obj
        if not isinstance(angles, Angles):
            raise InvalidInput("holds no joint angles to write as MOT", source=src)
        io.write(dst, angles)
        return [] if trial is None else _dropped(trial, keep="angles")
    if holds == "Motion":
        motion = trial.motion if trial is not None else obj
        if not isinstance(motion, Motion | Angles):
            raise InvalidInput(f"a {type(obj).__name__} cannot be written as {out_fmt.name}",
                               source=src)
        if out_fmt.name != "CSV" and isinstance(motion, Angles):
            raise InvalidInput(f"holds angles, not trajectories, for {out_fmt.name}", source=src)
        io.write(dst, motion)
        return [] if trial is None else _dropped(trial, keep="motion")
    raise InvalidInput(f"convert writes C3D, TRC, CSV or MOT, not {out_fmt.name}", source=dst)


def _dropped(trial: Trial, keep: str) -> list[str]:
    parts = {"motion": "marker trajectories", "angles": "model angles", "events": "events",
             "analog": "analog channels", "subject": "subject parameters"}
    return [what for name, what in parts.items()
            if name != keep and getattr(trial, name) is not None
            and not (name == "motion" and trial.motion.n_points == 0)]
