"""One camera facing a pressure walkway: an individual skeleton and its bone lengths
(seed 000).

Steps: the walkway's footprints (steps, the pressure peak M of each, the moments of
equal load); temporal fusion (the camera frames of those moments, T1); spatial fusion
(the frame image against eq. 2, γ ratios, M → camera coordinates, eq. 6); the paper's
skeleton geometry at each equal-load frame (eqs. 3, 7–13, hips and shoulders from their
keypoints' directions); and, beyond the paper, the least-squares bone lengths over the
whole pass (:class:`~gaitscope.tactile.PassBoneFit`), which needs no camera position
adjustment.

The walkway's frame is ``frame_size_m`` (seed 000: 2035 × 455 mm) with the sensing area
centred in it unless ``sensing_offset_m`` is given.  The camera stands on the walker's
right (``side="R"``: the subject crosses the image left to right) or left.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from gaitscope.data import Camera, Keypoints2D, Pressure
from gaitscope.errors import InvalidInput

__all__ = ["WalkwayResult", "read_corners", "run_walkway", "write_walkway"]

_SOURCE = "pipelines.walkway"


@dataclass
class WalkwayResult:
    """What :func:`run_walkway` found.

    Attributes
    ----------
    t1_s
        Walkway time of the camera's first frame (temporal fusion).
    eq2_deviation
        Largest relative gap between eq. (2)'s four ratios (0: the camera is adjusted).
    gammas
        ``(γa, γb, γc)`` of eqs. (4)–(5).
    frames
        Camera frames of the equal-load moments used by the paper's method.
    paper_lengths_m
        Bone → median over those frames, the paper's method.
    paper_per_frame_m
        Bone → ``(frames,)`` lengths.
    fit_lengths_m, fit_sd_m
        Bone → least-squares length and its standard deviation (``None`` when skipped).
    steps
        The walkway's steps: side, start, end, M (walkway metres).
    notes
        Warnings.
    """

    t1_s: float
    eq2_deviation: float
    gammas: tuple[float, float, float]
    frames: np.ndarray
    paper_lengths_m: dict[str, float]
    paper_per_frame_m: dict[str, np.ndarray]
    fit_lengths_m: dict[str, float] | None
    fit_sd_m: dict[str, float] | None
    steps: list[dict]
    notes: list[str] = field(default_factory=list)


def read_corners(path: str | os.PathLike[str]) -> np.ndarray:
    """The frame corners a', b', c', d' in the image from a JSON file
    ``{"a": [u, v], "b": …, "c": …, "d": …}`` (pixels), as ``(4, 2)``."""
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
        px = np.array([doc[k] for k in "abcd"], dtype=float)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InvalidInput(f"expected corners a, b, c, d as [u, v] ({exc})", source=path,
                           field="corners") from None
    if px.shape != (4, 2) or not np.isfinite(px).all():
        raise InvalidInput(f"expected corners a, b, c, d as finite [u, v], got shape "
                           f"{px.shape}", source=path, field="corners")
    return px


def _uv(keypoints: Keypoints2D, names: tuple[str, ...]) -> np.ndarray:
    missing = [n for n in names if n not in keypoints.names]
    if missing:
        raise InvalidInput(f"the keypoints lack {', '.join(missing)}", source=_SOURCE,
                           field="keypoints")
    return keypoints.xy[0][:, [keypoints.names.index(n) for n in names]]


def _sensing_columns(pressure: Pressure, corners_px: np.ndarray, length_m: float,
                     width_m: float, offset_m) -> tuple[float, float]:
    """Image column range ``(u_min, u_max)`` of the walkway's sensing area, through the
    homography of the frame's corners (a = (0, W), b = (0, 0), c = (L, 0), d = (L, W))."""
    import cv2

    frame = np.float32([[0, width_m], [0, 0], [length_m, 0], [length_m, width_m]])
    H = cv2.getPerspectiveTransform(frame, np.float32(corners_px))
    rows, cols = pressure.kpa.shape[1:]
    pr, pc = np.broadcast_to(np.asarray(pressure.pitch_m, float), (2,))
    o = np.asarray(offset_m, float)
    area = np.float32([[o, o + [rows * pr, 0], o + [rows * pr, cols * pc], o + [0, cols * pc]]])
    u = cv2.perspectiveTransform(area, H)[0][:, 0]
    return float(u.min()), float(u.max())


def _forefoot_anchors(fa, t_s: np.ndarray, side: str, size: np.ndarray,
                      fraction: float = 0.2, margin: int = 3) -> np.ndarray:
    """M of each step at the camera frames (walkway times ``t_s``) in which its forefoot
    carries at least ``fraction`` of its largest load — the toe is planted, so the
    ankle–M distance is the foot's.  ``(frames, 2, 3)`` (R, L), NaN elsewhere; the
    sub-sensel peak (``m_refined_m``), turned into the near/far frame for ``side``.
    A step touching the mat's border still anchors if it is as long as the whole steps
    (≥ 90 % of their median: only its side was clipped) and its peak lies ``margin``
    sensels or more inside the sensing area; a step cut short along the walk does not
    (its peak may be a heel's)."""
    m = np.full((len(t_s), 2, 3), np.nan)
    rows, cols = fa.labels_.shape[-2:]
    whole = [s.length_m for s in fa.steps_ if not s.on_edge]
    for s in fa.steps_:
        fore = s.region_force_n[:, 2]
        if s.on_edge:            # cut by the mat's border: usable if only the side was
            r, c = s.m_sensel    # touched — as long as a whole step, peak well inside
            if (not whole or s.length_m < 0.9 * float(np.median(whole))
                    or min(r, c, rows - 1 - r, cols - 1 - c) < margin):
                continue
        if not fore.max() > 0:
            continue
        load = np.interp(t_s, fa.times_s_, fore, left=0.0, right=0.0)
        xy = s.m_refined_m if side == "R" else size - s.m_refined_m
        m[load >= fraction * fore.max(), "RL".index(s.side)] = [*xy, 0.0]
    return m


def run_walkway(pressure: Pressure, keypoints: Keypoints2D, camera: Camera,
                corners_px: np.ndarray, *, frame_size_m: tuple[float, float] = (2.035, 0.455),
                sensing_offset_m: tuple[float, float] | None = None, focal_m: float = 0.027,
                side: str = "R", fit_pass: bool = True, pass_step: int = 2,
                refine_clock: bool = True, distance_cutoff_hz: float | None = None,
                stance_cutoff_hz: float | None = None) -> WalkwayResult:
    """Bone lengths of the subject who crossed the walkway.

    Parameters
    ----------
    pressure
        The walkway recording ``(frames, rows, cols)`` kPa, rows along the walk.
    keypoints
        One camera's 2D joints (canonical names with heels, toes, hips, knees, ankles,
        shoulders, elbows, wrists, e.g. BODY_25), on the camera's own clock.
    camera
        The camera's intrinsics (pose unused).
    corners_px
        Frame corners a', b', c', d' in the image, ``(4, 2)`` pixels.
    frame_size_m, sensing_offset_m
        The walkway frame and the sensing area's corner in it (default centred).
    focal_m
        The lens' focal length in metres (seed 000: 27 mm), for the image-plane units.
    side
        ``"R"`` (camera on the walker's right) or ``"L"``.
    refine_clock
        Refine T1 by the feet's stance intervals (beyond the paper; ``False`` = the
        paper's equal-load moments alone, ~40 ms late on the twin).
    distance_cutoff_hz, stance_cutoff_hz
        Low-pass the feet distance (the paper's moments) and the foot tracks (the
        stance refinement) first; ``None`` = raw, as the paper.  For detector
        keypoints 3 and 4 Hz (``bench/walkway_twin.py``, noisy-keypoint study).
    fit_pass, pass_step
        Also run the least-squares fit (beyond the paper) on every ``pass_step``-th
        camera frame showing at least 4 of the 12 joints; joints a detector hides drop
        out, and M anchors the scale in every frame whose forefoot is planted.
    """
    from gaitscope.tactile import (
        JOINTS_2D,
        LENGTH_NAMES,
        FootprintAnalysis,
        PassBoneFit,
        TemporalFusion,
        WalkwaySkeleton,
        eq2_deviation,
        frame_gammas,
        image_coordinates,
        walkway_rays,
        walkway_to_camera,
    )

    if side not in ("R", "L"):
        raise InvalidInput(f"expected 'R' or 'L', got {side!r}", source=_SOURCE, field="side")
    if not isinstance(keypoints, Keypoints2D) or keypoints.n_cameras != 1:
        raise InvalidInput("expected the 2D keypoints of one camera", source=_SOURCE,
                           field="keypoints")
    corners_px = np.asarray(corners_px, dtype=float)
    if corners_px.shape != (4, 2) or not np.isfinite(corners_px).all():
        raise InvalidInput(f"expected (4, 2) finite pixels, got {corners_px.shape}",
                           source=_SOURCE, field="corners")
    L, W = (float(v) for v in frame_size_m)
    if sensing_offset_m is None:
        rows, cols = pressure.kpa.shape[1:]
        pr, pc = np.broadcast_to(np.asarray(pressure.pitch_m, float), (2,))
        sensing_offset_m = ((L - rows * pr) / 2, (W - cols * pc) / 2)
    notes: list[str] = []
    fa = FootprintAnalysis(sensing_offset_m=tuple(sensing_offset_m)).fit(pressure)
    # gait is periodic: T1 is ambiguous by a step unless the camera counts only the
    # double supports the walkway sees — those with both feet over the sensing area's
    # image columns (the area mapped into the image through the frame corners)
    # then the stance of every step wholly on the sensing area refines the clock
    # (beyond the paper: removes the widest-feet ≠ equal-load bias, tactile.temporal)
    stance = [(s.side, s.onset_s, s.offset_s) for s in fa.steps_ if not s.on_edge]
    tf = TemporalFusion(cutoff_hz=distance_cutoff_hz, stance_cutoff_hz=stance_cutoff_hz).fit(
        keypoints, fa.equal_load_s_, steps=stance if refine_clock else None,
        roi_x_px=_sensing_columns(pressure, corners_px, L, W, sensing_offset_m))
    rate = keypoints.rate_hz
    # camera frames of the equal-load moments, and the two feet's M then
    size = np.array([L, W])
    frames, m_walkway = [], []
    for t in fa.equal_load_s_:
        k = int(round((t - tf.offset_s_) * rate))
        on = {s.side: s.m_m for s in fa.steps_ if s.start_s <= t <= s.end_s}
        if 0 <= k < keypoints.n_frames and {"R", "L"} <= set(on):
            frames.append(k)
            m = np.array([on["R"], on["L"]])
            m_walkway.append(m if side == "R" else size - m)
    if not frames:
        raise InvalidInput("no equal-load moment falls within the camera's recording with "
                           "both feet on the walkway", source=_SOURCE, field="keypoints")
    frames = np.array(frames)
    corners = image_coordinates(camera, corners_px, focal_m=focal_m)
    dev = float(eq2_deviation(corners))
    if dev > 0.02:
        notes.append(f"the frame image breaks eq. (2) by {100 * dev:.1f} %: the camera is not "
                     "adjusted as seed 000 needs; trust the least-squares lengths")
    g = frame_gammas(corners, length_m=L)
    m_o1 = walkway_to_camera(np.array(m_walkway), corners, g, focal_m=focal_m, length_m=L,
                             width_m=W)
    uv = _uv(keypoints, JOINTS_2D)
    image = image_coordinates(camera, uv[frames], focal_m=focal_m)
    if side == "L":                      # the paper's right = the near side
        swap = np.arange(12).reshape(6, 2)[:, ::-1].ravel()
        image, m_o1 = image[:, swap], m_o1[:, ::-1]
    sk = WalkwaySkeleton(focal_m, proximal="keypoints").solve(image, m_o1)
    per_frame = {b: np.asarray(v) for b, v in sk.bone_lengths_m_.items()}
    paper = {b: float(np.nanmedian(v)) if np.isfinite(v).any() else float("nan")
             for b, v in per_frame.items()}
    fit_l = fit_sd = None
    if fit_pass:
        idx = np.arange(0, keypoints.n_frames, max(1, int(pass_step)))
        idx = idx[np.isfinite(uv[idx]).all(axis=-1).sum(axis=1) >= 4]
        m = _forefoot_anchors(fa, tf.camera_to_walkway_s(idx), side, size)
        if len(idx) < 5 or np.isfinite(m).all(-1).sum() < 2:
            notes.append("fewer than 5 frames show the joints, or fewer than 2 show a "
                         "planted forefoot: no least-squares fit")
        else:
            rays, centre = walkway_rays(camera, corners_px, uv[idx], length_m=L, width_m=W)
            try:
                fit = PassBoneFit().fit(rays, centre, m, near_side="RL".index(side))
            except InvalidInput as e:
                notes.append(f"no least-squares fit: {e}")
            else:
                fit_l = dict(zip(LENGTH_NAMES, map(float, fit.lengths_m_), strict=True))
                fit_sd = dict(zip(LENGTH_NAMES, map(float, fit.lengths_sd_m_), strict=True))
    steps = [{"side": s.side, "start_s": float(s.start_s), "end_s": float(s.end_s),
              "m_m": [float(v) for v in s.m_m]} for s in fa.steps_]
    return WalkwayResult(float(tf.offset_s_), dev, tuple(float(v) for v in g), frames, paper,
                         per_frame, fit_l, fit_sd, steps, notes)


def write_walkway(result: WalkwayResult, out_dir: str | os.PathLike[str]) -> list[Path]:
    """Write ``bones.json`` (lengths in mm, T1, eq. 2 check, steps) into ``out_dir``."""
    from gaitscope.io.files import atomic_path

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    def mm(d):
        return None if d is None else {k: None if not np.isfinite(v) else round(1e3 * v, 2)
                                       for k, v in d.items()}

    doc = {"t1_s": result.t1_s, "eq2_deviation": result.eq2_deviation,
           "gammas": list(result.gammas), "equal_load_frames": result.frames.tolist(),
           "bone_lengths_mm_paper": mm(result.paper_lengths_m),
           "bone_lengths_mm_least_squares": mm(result.fit_lengths_m),
           "bone_lengths_sd_mm_least_squares": mm(result.fit_sd_m),
           "steps": result.steps, "notes": result.notes}
    with atomic_path(out / "bones.json") as tmp:
        Path(tmp).write_text(json.dumps(doc, indent=1))
    return [out / "bones.json"]
