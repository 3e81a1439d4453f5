"""The set-ups: each acquisition lab's whole path, declared once.

:data:`SETUPS` maps each command to its :class:`~gaitscope.pipelines.setup.Setup`:

- ``analyze`` (:mod:`~gaitscope.pipelines.analyze`) — the analysis of a 3D trial;
- ``calibrate`` (:mod:`~gaitscope.pipelines.calibrate`) — a camera rig from board and
  rod images;
- ``mocap`` (:mod:`~gaitscope.pipelines.mocap`) — a calibrated rig's 2D tracks or
  keypoints to a 3D trial and its analysis (two webcams with markers, or a
  multi-camera markerless lab, one person or several);
- ``rgbd-map`` and ``rgbd`` (:mod:`~gaitscope.pipelines.rgbd`) — the room's map, then
  one RGB-D camera's recording, still or moving;
- ``walkway`` (:mod:`~gaitscope.pipelines.walkway`) — one camera and a pressure walkway.

The command line, ``gaitscope batch``, session files (:mod:`~gaitscope.pipelines.session`)
and the demo (:mod:`~gaitscope.pipelines.demo`, over the labs of
:mod:`~gaitscope.pipelines.labs`) are built from this table and run each set-up
through :func:`~gaitscope.pipelines.setup.execute`.  Stage algorithms live in their
stage packages; these modules only compose them.
"""

from gaitscope.pipelines import analyze, calibrate, mocap, rgbd, walkway
from gaitscope.pipelines.setup import Input, Option, Outcome, Setup, Summary, execute

SETUPS: dict[str, Setup] = {s.name: s for s in (
    analyze.SETUP, calibrate.SETUP, mocap.SETUP, rgbd.MAP_SETUP, rgbd.SETUP, walkway.SETUP)}
"""Every set-up by its command name, in the order the help lists them."""

BATCH_SETUPS = tuple(name for name, s in SETUPS.items() if s.row is not None)
"""The set-ups a batch can run (those that give a cohort row)."""

__all__ = ["BATCH_SETUPS", "SETUPS", "Input", "Option", "Outcome", "Setup", "Summary",
           "execute"]
