"""Each seed's laboratory as one call, and a writer that puts a scene on disk.

- :func:`stereo_lab` — seed 002: two (or more) webcams beside the walkway, skin
  markers, the marked rod, the dropped object, unsynchronised cameras;
- :func:`rgbd_robot` — seed 001: one RGB-D camera on a robot following the subject
  across a 2 m × 3 m area (or a static camera);
- :func:`walkway_lab` — seed 000: a pressure walkway and one camera facing it;
- :func:`gaitscope.sim.cohort.cohort` — seed 001's 16 × 6 × 8 recognition cohort.

Each returns a :class:`Scene`: the true :class:`~gaitscope.data.Trial` plus every
sensor's rendering with its own truth.  :func:`write_scene` writes the motion as C3D
and TRC, cameras as calibration TOML, pixel tracks as OpenPose JSON and NPZ, images
as PNG, depth as 16-bit PNG and pressure as Tekscan-style ASCII.
"""

from __future__ import annotations

import dataclasses
import json
import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from scipy.spatial.transform import Rotation

from gaitscope import io
from gaitscope.data import CameraRig, Motion, Trial
from gaitscope.errors import InvalidInput
from gaitscope.io.depth import write_depth_png
from gaitscope.io.files import atomic_path
from gaitscope.io.tracks import write_tracks
from gaitscope.io.video import write_image_sequence
from gaitscope.sim import cameras, rgbd
from gaitscope.sim import walkway as ww
from gaitscope.sim.anthropometry import random_body
from gaitscope.sim.cameras import smooth_at
from gaitscope.sim.cohort import AREA_M
from gaitscope.sim.detector import detect_keypoints
from gaitscope.sim.patterns import PATTERNS, random_style
from gaitscope.sim.subject_walk import simulate_walk
from gaitscope.sim.targets import checkerboard_views, shared_board_views

__all__ = ["Scene", "SCENES", "stereo_lab", "rgbd_robot", "walkway_lab", "write_scene",
           "make_scene"]


@dataclass
class Scene:
    """A simulated recording: the truth and what each sensor saw.

    Attributes
    ----------
    name
        ``"stereo"``, ``"rgbd"`` or ``"walkway"``.
    trial
        The ground-truth trial (motion, angles, events, subject, label).
    sensors
        Renderings by sensor, e.g. ``{"rig": CameraRig, "markers": TrialView, …}``.
    """

    name: str
    trial: Trial
    sensors: dict[str, Any] = field(default_factory=dict)


def _subject_trial(rng: np.random.Generator, pattern: str, *, duration_s: float,
                   rate_hz: float, heading_rad: float = 0.0,
                   start_xy: tuple[float, float] = (0.0, 0.0)) -> Trial:
    if pattern not in PATTERNS:
        raise InvalidInput(f"unknown gait pattern {pattern!r}; known: {', '.join(PATTERNS)}",
                           source="sim.scenes", field="pattern")
    body = random_body(rng, subject_id="S01")
    style = random_style(rng, pattern)
    return simulate_walk(body, pattern, style, duration_s=duration_s, rate_hz=rate_hz,
                         heading_rad=heading_rad, start_xy=start_xy,
                         start_phase=float(rng.uniform()), rng=rng)


def stereo_lab(*, seed: int = 0, pattern: str = "normal", n_cameras: int = 2,
               duration_s: float = 4.0, rate_hz: float = 50.0, noise_px: float = 0.3,
               drop_rate: float = 0.01, images: bool = False,
               calibration_views: int = 0, extrinsic_views: int = 0,
               board_square_m: float = 0.06, rig_options: dict[str, Any] | None = None
               ) -> Scene:
    """Seed 002's two-webcam marker lab (§4.1, §5.1).

    The subject walks along +x past the cameras (x from 0 to about 5 m); the cameras
    start with unknown offsets (≤ 0.5 s), drop ``drop_rate`` of their frames, and see
    the rod lying on the path and the ball dropped before the walk.

    Returns
    -------
    Scene
        ``sensors``: ``rig`` (CameraRig), ``markers`` (TrialView: marker pixels on each
        camera's clock + truth), ``rod`` (RodView), ``drop`` (DropView), and with
        ``images`` the rendered marker images of the first camera (``marker_images``),
        ``checkerboard`` ``{camera name: [BoardView(image, corners_px, R, t), …]}``
        (``calibration_views`` per camera, for intrinsics) and ``extrinsic``
        (``extrinsic_views`` SharedBoardViews: one board placement imaged by all cameras
        at once).  With ``extrinsic_views`` the rod view also holds one image per camera.
        Both boards are 9 × 6 inner corners of ``board_square_m``.  ``rig_options`` go
        to :func:`gaitscope.sim.cameras.stereo_rig` (``distance_m``, ``baseline_m``,
        ``image_size``, ``focal_px`` …).
    """
    rng = np.random.default_rng(seed)
    trial = _subject_trial(rng, pattern, duration_s=duration_s, rate_hz=100.0,
                           start_xy=(0.3, 0.0))
    rig = cameras.stereo_rig(n_cameras=n_cameras, rng=rng, **(rig_options or {}))
    offsets = cameras.camera_offsets(n_cameras, rng=rng)
    markers = cameras.render_trial(trial, rig, rate_hz=rate_hz, start_offsets_s=offsets,
                                   noise_px=noise_px, drop_rate=drop_rate, rng=rng)
    rod = cameras.rod_views(rig, rng=rng)
    drop = cameras.dropped_object(rig, release_s=0.5, duration_s=1.5, rate_hz=rate_hz,
                                  start_offsets_s=offsets, rng=rng)
    sensors: dict[str, Any] = {"rig": rig, "markers": markers, "rod": rod, "drop": drop}
    if calibration_views:
        sensors["checkerboard"] = {cam.name: checkerboard_views(cam, n_views=calibration_views,
                                                                square_m=board_square_m,
                                                                rng=rng) for cam in rig}
    if images:
        frames = np.arange(0, trial.motion.n_frames, max(1, int(100 // rate_hz)))
        sensors["marker_images"] = cameras.render_marker_images(trial.motion, rig[0], frames,
                                                                rng=rng)
    if extrinsic_views:
        sensors["extrinsic"] = shared_board_views(rig, square_m=board_square_m,
                                                  n_views=extrinsic_views, rng=rng)
        pole = Motion(rod.points_m[None], tuple(f"rod_{i}" for i in range(len(rod.points_m))),
                      1.0)
        pictures = tuple(cameras.render_marker_images(pole, cam, [0], occlusion=False,
                                                      rng=rng)[0][0] for cam in rig)
        sensors["rod"] = dataclasses.replace(rod, images=pictures)
    return Scene("stereo", trial, sensors)


def rgbd_robot(*, seed: int = 0, pattern: str = "normal", moving: bool = True,
               n_frames: int | None = None, image_size: tuple[int, int] = (640, 480),
               noise: bool = True, survey_frames: int = 0) -> Scene:
    """Seed 001's robot-mounted RGB-D camera following a subject across the area.

    The subject walks the diagonal of the 2 m × 3 m area (§IV.A) at 30 fps; the camera
    follows on the robot (``moving``) or stands still.

    Returns
    -------
    Scene
        ``sensors``: ``poses`` (per-frame world→camera poses), ``rgbd`` (colour
        frames, depth in metres with sensor noise and holes, and truth), ``keypoints``
        (a simulated BODY_25 detector on the colour frames, one camera) and, with
        ``survey_frames``, ``survey``: that many frames of the empty room
        ``(color, depth_m, R, t)`` from poses spread over it (the pre-built map of
        seed 001 §II.B).
    """
    rng = np.random.default_rng(seed)
    heading = float(np.arctan2(AREA_M[1], AREA_M[0]))
    trial = _subject_trial(rng, pattern, duration_s=3.5, rate_hz=30.0, heading_rad=heading,
                           start_xy=(-0.5 * np.cos(heading), -0.5 * np.sin(heading)))
    motion = trial.motion if n_frames is None else trial.motion.slice_frames(0, n_frames)
    centre = (AREA_M[0] / 2, AREA_M[1] / 2)
    camera = rgbd.RGBDCamera(size=image_size, room=rgbd.make_room(center_m=centre, seed=seed))
    if moving:
        poses = rgbd.robot_camera(motion, room=camera.room, rng=rng)
    else:
        poses = rgbd.static_camera(motion, position_m=(centre[0] + 2.3, centre[1] - 1.8, 1.0),
                                   target_m=(centre[0], centre[1], 0.8))
    seq = rgbd.render_sequence(motion, poses, camera=camera, rng=rng, noise=noise)
    height = trial.subject.height_m if trial.subject is not None else 1.75
    kp, _ = detect_keypoints(seq.joints, camera.camera((np.eye(3), np.zeros(3))),
                             model="body25", rng=np.random.default_rng([seed, 1]),
                             height_m=height)
    sensors: dict[str, Any] = {"camera": camera, "poses": poses, "rgbd": seq, "keypoints": kp}
    if survey_frames:
        sensors["survey"] = rgbd.survey(camera, survey_frames,
                                        rng=np.random.default_rng([seed, 2]), noise=noise)
    return Scene("rgbd", trial, sensors)


def walkway_lab(*, seed: int = 0, pattern: str = "normal", rate_hz: float = 50.0,
                camera_fps: float = 30.0, camera_start_s: float = 0.137,
                keypoint_noise: float = 0.0) -> Scene:
    """Seed 000's plantar-pressure walkway and the monocular camera facing it.

    Parameters
    ----------
    seed, pattern
        Subject and gait pattern.
    rate_hz
        The walkway's frame rate (seed 000: 50 Hz).
    camera_fps, camera_start_s
        The camera's frame rate and the walkway time of its first frame (the offset
        temporal fusion must find; its own clock starts at 0).
    keypoint_noise
        The BODY_25 detector's noise as a fraction of body height (0: the exact
        projections, still hidden where the body occludes them or outside the image).

    Returns
    -------
    Scene
        ``sensors``: ``walkway`` (geometry, 2035 × 455 mm frame, 208 × 44 sensors of
        8.4 mm), ``pressure`` (Pressure at 50 Hz), ``pressure_truth`` (forces, centres of
        pressure, steps with their M points), ``camera`` placed so the frame's image
        satisfies seed 000 eq. (2), ``corners`` (a', b', c', d' pixels, ``(4, 2)``),
        ``keypoints`` (the camera's 2D joints on its own clock) and ``camera_start_s``.
    """
    rng = np.random.default_rng(seed)
    trial = _subject_trial(rng, pattern, duration_s=3.5, rate_hz=100.0, start_xy=(0.0, 0.0))
    walkway = ww.Walkway(centre_m=(2.2, 0.0))
    pressure, truth = ww.render_pressure(trial, walkway, rate_hz=rate_hz,
                                         body_mass_kg=trial.subject.mass_kg, rng=rng)
    camera = ww.walkway_camera(walkway)
    corners = ww.frame_corner_pixels(camera, walkway)
    m = trial.motion
    t = camera_start_s + np.arange(int((m.times_s[-1] - camera_start_s) * camera_fps)
                                   ) / camera_fps
    seen = Motion(smooth_at(m, t), m.names, camera_fps)          # t0 = 0: its own clock
    clean = {} if keypoint_noise else {"dropout_fraction": 0.0, "swap_fraction": 0.0}
    keypoints, _ = detect_keypoints(seen, camera, model="body25",
                                    rng=np.random.default_rng([seed, 3]),
                                    noise_frac=keypoint_noise, **clean)
    return Scene("walkway", trial, {"walkway": walkway, "pressure": pressure,
                                    "pressure_truth": truth, "camera": camera,
                                    "corners": corners, "keypoints": keypoints,
                                    "camera_start_s": float(camera_start_s)})


SCENES = {"stereo": stereo_lab, "rgbd": rgbd_robot, "walkway": walkway_lab}


def make_scene(name: str, **options: Any) -> Scene:
    """The scene called ``name`` (``stereo``, ``rgbd``, ``walkway``)."""
    if name not in SCENES:
        raise InvalidInput(f"unknown scene {name!r}; known: {', '.join(SCENES)}, cohort",
                           source="sim.scenes", field="scene")
    return SCENES[name](**options)


def _npz(path: Path, **arrays: np.ndarray) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **arrays)


def _write_poses(path: Path, R: np.ndarray, t: np.ndarray) -> None:
    """World → camera poses as TUM ``groundtruth.txt`` rows (camera → world:
    ``index tx ty tz qx qy qz qw``)."""
    R_cw = np.swapaxes(R, 1, 2)
    c = -np.einsum("fij,fj->fi", R_cw, t)
    q = Rotation.from_matrix(R_cw).as_quat()
    rows = ["# frame tx ty tz qx qy qz qw (camera -> world)"]
    rows += [" ".join(f"{v:.9f}" for v in (k, *c[k], *q[k])) for k in range(len(R))]
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(rows) + "\n")


def _put(path: Path, obj: Any) -> list[Path]:
    """Write ``obj`` in the format its file name says (:func:`gaitscope.io.write`)."""
    io.write(path, obj)
    return [path]


# -- one writer per sensor: (out_dir, sensors) -> the files and folders written ----------
def _write_rig(out: Path, s: dict[str, Any]) -> list[Path]:
    return _put(out / "calibration.toml", s["rig"])


def _write_markers(out: Path, s: dict[str, Any]) -> list[Path]:
    view = s["markers"]
    write_tracks(out / "markers.npz", view.keypoints, truth_xy=view.truth_xy,
                 times_s=view.times_s, offsets_s=view.offsets_s)
    return [out / "markers.npz"]


def _write_drop(out: Path, s: dict[str, Any]) -> list[Path]:
    d = s["drop"]
    write_tracks(out / "drop.npz", d.keypoints, truth_xy=d.truth_xy,
                 offsets_s=d.offsets_s, release_s=np.array(d.release_s))
    return [out / "drop.npz"]


def _write_rod(out: Path, s: dict[str, Any]) -> list[Path]:
    r = s["rod"]
    _npz(out / "rod.npz", points_m=r.points_m, xy=r.xy, truth_xy=r.truth_xy)
    return [out / "rod.npz"]


def _write_marker_images(out: Path, s: dict[str, Any]) -> list[Path]:
    images, truth = s["marker_images"]
    folder = out / "marker_images"
    write_image_sequence(folder, images)
    _npz(out / "marker_images_truth.npz", truth_xy=truth)
    return [folder, out / "marker_images_truth.npz"]


def _write_checkerboards(out: Path, s: dict[str, Any]) -> list[Path]:
    files = []
    for name, views in s["checkerboard"].items():
        folder = out / "calibration" / "intrinsic" / name
        folder.mkdir(parents=True, exist_ok=True)
        for k, view in enumerate(views):
            cv2.imwrite(str(folder / f"{k:03d}.png"), view.image)
        _npz(folder / "truth.npz", corners_px=np.stack([v.corners_px for v in views]),
             R=np.stack([v.R for v in views]), t=np.stack([v.t for v in views]))
        files.append(folder)
    return files


def _write_extrinsic(out: Path, s: dict[str, Any]) -> list[Path]:
    files = []
    for c, cam in enumerate(s["rig"]):
        folder = out / "calibration" / "extrinsic" / cam.name
        folder.mkdir(parents=True, exist_ok=True)
        for k, view in enumerate(s["extrinsic"]):
            if view.images[c] is not None:
                cv2.imwrite(str(folder / f"{k:03d}.png"), view.images[c])
        files.append(folder)
    _npz(out / "calibration" / "extrinsic" / "truth.npz",
         corners_px=np.stack([v.corners_px for v in s["extrinsic"]]),
         R_w=np.stack([v.R_w for v in s["extrinsic"]]),
         t_w=np.stack([v.t_w for v in s["extrinsic"]]))
    return files


def _write_rod_images(out: Path, s: dict[str, Any]) -> list[Path]:
    if s["rod"].images is None:
        return []
    folder = out / "calibration" / "rod"
    folder.mkdir(parents=True, exist_ok=True)
    for cam, image in zip(s["rig"], s["rod"].images, strict=True):
        cv2.imwrite(str(folder / f"{cam.name}.png"), image)
    return [folder]


def _write_rgbd(out: Path, s: dict[str, Any]) -> list[Path]:
    seq = s["rgbd"]
    (out / "rgb").mkdir(exist_ok=True)
    (out / "depth").mkdir(exist_ok=True)
    for k in range(len(seq.color)):
        cv2.imwrite(str(out / "rgb" / f"{k:06d}.png"), seq.color[k])
        write_depth_png(out / "depth" / f"{k:06d}.png", seq.depth_m[k])
    _npz(out / "rgbd_truth.npz", R_world_to_camera=seq.path.R, t_world_to_camera=seq.path.t,
         depth_true_m=seq.depth_true_m, body_mask=seq.body_mask,
         joints_camera_m=seq.joints.positions, joint_names=np.array(seq.joints.names),
         K=seq.camera.K)
    files = [out / "rgb", out / "depth", out / "rgbd_truth.npz"]
    files += _put(out / "camera.toml", CameraRig((seq.camera.camera((np.eye(3), np.zeros(3))),)))
    files += _put(out / "keypoints", s["keypoints"])
    if "survey" in s:
        files += _write_survey(out / "map_frames", s["survey"])
    return files


def _write_survey(folder: Path, survey: tuple[np.ndarray, ...]) -> list[Path]:
    """The empty room's frames and their poses (what the room's map is built from)."""
    color, depth, R, t = survey
    (folder / "rgb").mkdir(parents=True, exist_ok=True)
    (folder / "depth").mkdir(exist_ok=True)
    for k in range(len(color)):
        cv2.imwrite(str(folder / "rgb" / f"{k:06d}.png"), color[k])
        write_depth_png(folder / "depth" / f"{k:06d}.png", depth[k])
    _write_poses(folder / "poses.txt", R, t)
    return [folder]


def _write_pressure(out: Path, s: dict[str, Any]) -> list[Path]:
    return _put(out / "pressure.asf", s["pressure"])


def _write_camera(out: Path, s: dict[str, Any]) -> list[Path]:
    if "rgbd" in s:                      # the RGB-D writer writes its own camera
        return []
    return _put(out / "camera.toml", CameraRig((s["camera"],)))


def _write_corners(out: Path, s: dict[str, Any]) -> list[Path]:
    corners = np.asarray(s["corners"], dtype=float)
    text = json.dumps({name: corners[i].tolist() for i, name in enumerate("abcd")}, indent=1)
    with atomic_path(out / "frame_corners.json") as tmp:
        tmp.write_text(text)
    return [out / "frame_corners.json"]


def _write_walkway_keypoints(out: Path, s: dict[str, Any]) -> list[Path]:
    if "keypoints" not in s:
        return []
    return _put(out / "keypoints", s["keypoints"])


def _write_pressure_truth(out: Path, s: dict[str, Any]) -> list[Path]:
    truth = s["pressure_truth"]
    _npz(out / "pressure_truth.npz", times_s=truth.times_s, force_n=truth.force_n,
         camera_start_s=s.get("camera_start_s", np.nan),
         cop_m=truth.cop_m, equal_load_s=truth.equal_load_s,
         m_points_m=np.array([st.m_m for st in truth.steps]),
         heel_points_m=np.array([st.heel_m for st in truth.steps]),
         step_sides=np.array([st.side for st in truth.steps]))
    return [out / "pressure_truth.npz"]


_SENSOR_WRITERS: tuple[tuple[str, Callable[[Path, dict[str, Any]], list[Path]]], ...] = (
    ("rig", _write_rig), ("markers", _write_markers), ("drop", _write_drop),
    ("rod", _write_rod), ("marker_images", _write_marker_images),
    ("checkerboard", _write_checkerboards), ("extrinsic", _write_extrinsic),
    ("rod", _write_rod_images), ("rgbd", _write_rgbd), ("pressure", _write_pressure),
    ("camera", _write_camera), ("corners", _write_corners),
    ("pressure", _write_walkway_keypoints), ("pressure_truth", _write_pressure_truth),
)
"""``(sensor, writer)`` in writing order: a writer runs when its sensor is in
``Scene.sensors``, and returns the files and folders it wrote."""


def write_scene(scene: Scene, out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write a scene's truth and renderings into ``out_dir``; returns the files written.

    The truth goes to ``truth.c3d``, ``truth.trc`` and ``truth_angles.mot``; then each
    sensor of ``scene.sensors`` is written by its writer, in a fixed order (calibration
    TOML, tracks and truth NPZ, PNG images, 16-bit depth PNG, pressure ASCII, OpenPose
    JSON keypoints).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = _put(out / "truth.c3d", scene.trial)
    files += _put(out / "truth.trc", scene.trial.motion)
    files += _put(out / "truth_angles.mot", scene.trial.angles)
    for sensor, writer in _SENSOR_WRITERS:
        if sensor in scene.sensors:
            files += writer(out, scene.sensors)
    return files
