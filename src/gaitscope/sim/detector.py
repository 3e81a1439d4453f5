"""A model of a 2D keypoint detector (OpenPose / RTMPose / MediaPipe-like) on the twin.

:func:`detect_keypoints` projects the twin's true joints into each camera and corrupts
them the way learned 2D detectors do, returning the detections beside their truth:

- **Noise that scales with the person's image size.**  Per-axis SD
  ``noise_frac × NOISE_FACTORS[joint] × scale_px``, where ``scale_px = fy · height_m / z``
  is the person's nominal image height (``z`` the mean depth of the body's points).
  The factors are larger for wrists, ankles and feet than for hips and shoulders;
  with the default ``noise_frac = 0.015`` the mean radial error is ~1.9 % of the
  person's height for the torso and ~3.2 % for the ankles, the 2–5 % of bounding-box
  height that published detectors reach.  Occluded points err ``occluded_noise_gain``
  times more.
- **Temporally correlated jitter.**  The noise is a unit-variance AR(1) process per
  camera, keypoint and axis, with correlation ``exp(-1 / (rate_hz · jitter_tau_s))``
  from one frame to the next, scaled by the SD of each frame.
- **Confidences in [0, 1]** ``= base_confidence × (occluded_confidence if hidden by the
  body) × (1 − centre_falloff · ρ²) × edge`` plus AR(1) noise of SD ``confidence_sd``,
  with ``ρ`` the distance from the image centre (1 at the corners) and ``edge`` rising
  from 0 on the image border to 1 at ``edge_margin_px`` inside it.  Occlusion is the
  twin's body capsules (:mod:`gaitscope.sim.body`) between camera and joint.
- **Dropouts.**  A detection whose confidence is below ``min_confidence`` (ε = 0.2 of
  seed 001, Table II) is missing (NaN); besides, bursts of whole misses (mean length
  ``dropout_duration_s``) cover a ``dropout_fraction`` of each keypoint's frames.
- **Left/right swaps.**  Bursts (mean length ``swap_duration_s``) in which a whole
  limb chain (leg: hip … toes; arm: shoulder … fingers) takes the other side's labels,
  covering a ``swap_fraction`` of each camera's frames per chain.
- **Out of view.**  Joints behind the camera or outside the image, and detections
  that noise pushes out of the image, are NaN.

Keypoints are named and ordered by :func:`gaitscope.skeleton.keypoint_names`; a
keypoint the twin's :class:`~gaitscope.data.Motion` lacks is NaN.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gaitscope.data import Camera, CameraRig, Keypoints2D, Motion
from gaitscope.errors import InvalidInput
from gaitscope.sim.body import BODY_CAPSULES, capsules_at, ray_capsule_hits
from gaitscope.skeleton import keypoint_names

__all__ = ["NOISE_FACTORS", "SWAP_CHAINS", "DetectionTruth", "detect_keypoints"]

_SOURCE = "sim.detector"

NOISE_FACTORS: dict[str, float] = {
    "nose": 0.6, "eye": 0.6, "eye_inner": 0.6, "eye_outer": 0.6, "ear": 0.7, "mouth": 0.7,
    "head": 1.0, "neck": 1.0, "mid_shoulder": 1.0, "shoulder": 1.0, "mid_hip": 1.0, "hip": 1.0,
    "elbow": 1.3, "knee": 1.3, "wrist": 1.7, "ankle": 1.7, "heel": 1.9, "toe": 1.9,
    "small_toe": 1.9, "pinky": 2.0, "index": 2.0, "thumb": 2.0,
}
"""Noise SD of each joint (side suffix removed) relative to the hips and shoulders.

Faces are sharp (0.6), elbows and knees 1.3, wrists and ankles 1.7 (they move fastest
and blur), feet 1.9, fingers 2.0.  Joints not listed get 1.0.
"""

SWAP_CHAINS: dict[str, tuple[str, ...]] = {
    "leg": ("hip", "knee", "ankle", "heel", "toe", "small_toe"),
    "arm": ("shoulder", "elbow", "wrist", "pinky", "index", "thumb"),
}
"""Limb chains whose left and right labels a detector swaps together (joint bases)."""


@dataclass(frozen=True, eq=False)
class DetectionTruth:
    """What really happened in :func:`detect_keypoints`, per output slot.

    All arrays index ``(cameras, frames, points)`` like the detections; ``points``
    follow the model's keypoint order.

    Attributes
    ----------
    xy_px
        True projections ``(cameras, frames, points, 2)``, pixels, not limited to the
        image; NaN where the twin lacks the point or it is behind the camera.
    visible
        True projection in front of the camera and inside the image.
    occluded
        The twin's body hides the joint from the camera.
    swapped
        The slot carries the detection of the other side's joint (a left/right swap).
    dropped
        The slot's detection (its joint in view, its position in the image) was
        discarded: its confidence fell below ``min_confidence`` or a dropout burst hit it.
    sd_px
        Per-axis noise SD used for the slot's own joint, ``(cameras, frames, points)``.
    scale_px
        Nominal image height of the person, ``(cameras, frames)``, pixels.
    """

    xy_px: np.ndarray
    visible: np.ndarray
    occluded: np.ndarray
    swapped: np.ndarray
    dropped: np.ndarray
    sd_px: np.ndarray
    scale_px: np.ndarray


def _base(name: str) -> str:
    return name[:-2] if name.endswith(("_l", "_r")) else name


def _check(value: float, field: str, lo: float, hi: float = math.inf, *,
           hi_open: bool = False) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise InvalidInput(f"expected a number, got {value!r}", source=_SOURCE,
                           field=field) from None
    if not (lo <= out <= hi) or (hi_open and out == hi):           # NaN fails too
        bracket = ")" if hi_open else "]"
        raise InvalidInput(f"must lie in [{lo:g}, {hi:g}{bracket}, got {out!r}",
                           source=_SOURCE, field=field)
    return out


def _cameras(rig_or_camera: Camera | CameraRig | Sequence[Camera]) -> tuple[Camera, ...]:
    if isinstance(rig_or_camera, Camera):
        return (rig_or_camera,)
    if isinstance(rig_or_camera, CameraRig):
        return rig_or_camera.cameras
    try:
        return CameraRig(tuple(rig_or_camera)).cameras
    except TypeError:
        raise InvalidInput(f"expected a Camera or CameraRig, got {type(rig_or_camera).__name__}",
                           source=_SOURCE, field="rig_or_camera") from None


def _ar1(white: np.ndarray, phi: float, axis: int = 1) -> np.ndarray:
    """Unit-variance stationary AR(1) series from unit white noise along ``axis``."""
    if phi == 0.0:
        return white
    s = math.sqrt(1.0 - phi * phi)
    x = white.copy()
    first = [slice(None)] * white.ndim
    first[axis] = 0
    x[tuple(first)] /= s  # so the first sample is already unit-variance
    from scipy.signal import lfilter  # slow to import: on use

    return lfilter([s], [1.0, -phi], x, axis=axis)


def _bursts(u: np.ndarray, fraction: float, mean_frames: float) -> np.ndarray:
    """Two-state Markov bursts along axis 1 of uniforms ``u``: stationary ``fraction`` on.

    A burst ends with probability ``1 / mean_frames`` per frame and starts with the
    probability that keeps the on-fraction at ``fraction``; the first frame is drawn
    from the stationary distribution.
    """
    on = np.zeros(u.shape, dtype=bool)
    if fraction <= 0.0:
        return on
    leave = 1.0 / max(mean_frames, 1.0)
    enter = min(fraction * leave / (1.0 - fraction), 1.0)
    on[:, 0] = u[:, 0] < fraction
    for f in range(1, u.shape[1]):
        on[:, f] = np.where(on[:, f - 1], u[:, f] >= leave, u[:, f] < enter)
    return on


def _inside_depth_m(pts: np.ndarray, a: np.ndarray, b: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Radius of the largest capsule containing each point, ``(frames, points)``; 0 if none.

    ``pts (F, P, 3)``, capsule ends ``a, b (F, M, 3)``, radii ``(M,)``.
    """
    ab = (b - a)[:, None]                                              # (F, 1, M, 3)
    ap = pts[:, :, None] - a[:, None]                                  # (F, P, M, 3)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.clip((ap * ab).sum(-1) / (ab * ab).sum(-1), 0.0, 1.0)
        d = np.linalg.norm(ap - s[..., None] * ab, axis=-1)
    inside = d < r
    return np.where(inside, r, 0.0).max(axis=-1, initial=0.0)


def _occlusion(motion: Motion, pts: np.ndarray, cameras: tuple[Camera, ...], height_m: float,
               skin_m: float) -> np.ndarray:
    """Whether the body's capsules hide each keypoint, ``(cameras, frames, points)``.

    A point is hidden when the ray from the camera enters a capsule more than
    ``skin_m + depth`` before reaching it, where ``depth`` is the radius of the largest
    capsule that contains the point: a joint centre lies about that deep inside its own
    segments, and a detector sees it through them.  For points on the skin
    (``depth = 0``) this is :func:`gaitscope.sim.body.occluded`.
    """
    n_c, n_f, n_p = len(cameras), pts.shape[0], pts.shape[1]
    hidden = np.zeros((n_c, n_f, n_p), dtype=bool)
    if not any(c.a in motion and c.b in motion for c in BODY_CAPSULES) or n_f == 0:
        return hidden
    a, b, r = capsules_at(motion, slice(None), height_m=height_m)
    depth = _inside_depth_m(pts, a, b, r)
    for ci, cam in enumerate(cameras):
        origin = cam.center
        vec = pts - origin
        dist = np.linalg.norm(vec, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            dirs = vec / dist[..., None]
        for f in range(n_f):
            ok = np.isfinite(dirs[f]).all(axis=1)
            if not ok.any():
                continue
            t = ray_capsule_hits(origin, dirs[f, ok], a[f], b[f], r)
            limit = dist[f, ok] - skin_m - depth[f, ok]
            hidden[ci, f, ok] = (t < limit[:, None]).any(axis=1)
    return hidden


def _person_scale_px(motion: Motion, cam: Camera, height_m: float) -> np.ndarray:
    """``fy · height_m / z̄`` per frame, ``z̄`` the mean camera depth of the body's points."""
    z = cam.to_camera(motion.positions)[..., 2]
    ok = np.isfinite(z) & (z > 0)
    n = ok.sum(axis=1)
    zbar = np.where(ok, z, 0.0).sum(axis=1) / np.maximum(n, 1)
    with np.errstate(divide="ignore"):
        return np.where(n > 0, cam.K[1, 1] * height_m / np.where(n > 0, zbar, 1.0), np.nan)


@dataclass(frozen=True)
class _Corruption:
    """The checked corruption parameters of :func:`detect_keypoints`.

    As its arguments, except ``phi`` (the AR(1) correlation from one frame to the next)
    and the burst lengths in frames.
    """

    noise_frac: float
    noise_px: float | None
    phi: float
    occluded_noise_gain: float
    base_confidence: float
    occluded_confidence: float
    confidence_sd: float
    centre_falloff: float
    edge_margin_px: float
    dropout_fraction: float
    dropout_frames: float
    swap_fraction: float
    swap_frames: float
    min_confidence: float
    height_m: float
    skin_m: float


def _corruption(rate_hz: float, *, noise_frac: float, noise_px: float | None,
                jitter_tau_s: float, occluded_noise_gain: float, base_confidence: float,
                occluded_confidence: float, confidence_sd: float, centre_falloff: float,
                edge_margin_px: float, dropout_fraction: float, dropout_duration_s: float,
                swap_fraction: float, swap_duration_s: float, min_confidence: float,
                height_m: float, skin_m: float) -> _Corruption:
    """Check :func:`detect_keypoints`' parameters (in its order) for a motion at ``rate_hz``."""
    noise_frac = _check(noise_frac, "noise_frac", 0.0)
    if noise_px is not None:
        noise_px = _check(noise_px, "noise_px", 0.0)
    jitter_tau_s = _check(jitter_tau_s, "jitter_tau_s", 0.0)
    occluded_noise_gain = _check(occluded_noise_gain, "occluded_noise_gain", 0.0)
    base_confidence = _check(base_confidence, "base_confidence", 0.0, 1.0)
    occluded_confidence = _check(occluded_confidence, "occluded_confidence", 0.0, 1.0)
    confidence_sd = _check(confidence_sd, "confidence_sd", 0.0)
    centre_falloff = _check(centre_falloff, "centre_falloff", 0.0, 1.0)
    edge_margin_px = _check(edge_margin_px, "edge_margin_px", 0.0)
    dropout_fraction = _check(dropout_fraction, "dropout_fraction", 0.0, 1.0, hi_open=True)
    swap_fraction = _check(swap_fraction, "swap_fraction", 0.0, 1.0, hi_open=True)
    dropout_frames = _check(dropout_duration_s, "dropout_duration_s", 0.0) * rate_hz
    swap_frames = _check(swap_duration_s, "swap_duration_s", 0.0) * rate_hz
    min_confidence = _check(min_confidence, "min_confidence", 0.0, 1.0)
    height_m = _check(height_m, "height_m", 0.0)
    skin_m = _check(skin_m, "skin_m", 0.0)
    phi = math.exp(-1.0 / (rate_hz * jitter_tau_s)) if jitter_tau_s > 0 else 0.0
    return _Corruption(noise_frac, noise_px, phi, occluded_noise_gain, base_confidence,
                       occluded_confidence, confidence_sd, centre_falloff, edge_margin_px,
                       dropout_fraction, dropout_frames, swap_fraction, swap_frames,
                       min_confidence, height_m, skin_m)


def _inside(xy: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Whether pixels ``(C, F, P, 2)`` fall inside their camera's image ``sizes (C, 1, 1, 2)``."""
    with np.errstate(invalid="ignore"):
        return ((xy >= -0.5) & (xy < sizes - 0.5)).all(axis=-1)


def _noisy_xy(true_xy: np.ndarray, occ: np.ndarray, scale: np.ndarray,
              names: Sequence[str], white_xy: np.ndarray, c: _Corruption
              ) -> tuple[np.ndarray, np.ndarray]:
    """Detections with AR(1) jitter ``(C, F, P, 2)`` and the per-axis SD ``(C, F, P)``.

    The SD scales with the person's image height ``scale (C, F)`` (or is ``noise_px``),
    by :data:`NOISE_FACTORS`, and by ``occluded_noise_gain`` where ``occ`` hides a joint.
    """
    n_c, n_f, n_p = occ.shape
    factor = np.array([NOISE_FACTORS.get(_base(n), 1.0) for n in names])
    if c.noise_px is None:
        sd = c.noise_frac * factor[None, None, :] * scale[..., None]
    else:
        sd = np.broadcast_to(c.noise_px * factor, (n_c, n_f, n_p)).copy()
    sd = np.where(occ, sd * c.occluded_noise_gain, sd)
    xy = true_xy + np.where(sd > 0, sd, 0.0)[..., None] * _ar1(white_xy, c.phi)
    return xy, sd


def _confidence(true_xy: np.ndarray, sizes: np.ndarray, occ: np.ndarray,
                white_conf: np.ndarray, c: _Corruption) -> np.ndarray:
    """Confidences ``(C, F, P)`` in [0, 1]: body occlusion, distance from the image
    centre, closeness to the border, plus AR(1) noise."""
    centre = (sizes - 1.0) / 2.0
    with np.errstate(invalid="ignore"):
        rho2 = (((true_xy - centre) / centre) ** 2).sum(axis=-1) / 2.0
        edge_px = np.minimum(true_xy + 0.5, sizes - 0.5 - true_xy).min(axis=-1)
        edge = (np.clip(edge_px / c.edge_margin_px, 0.0, 1.0) if c.edge_margin_px > 0
                else np.ones_like(edge_px))
    conf = (c.base_confidence * np.where(occ, c.occluded_confidence, 1.0)
            * (1.0 - c.centre_falloff * np.clip(rho2, 0.0, 1.0)) * edge)
    return np.clip(conf + c.confidence_sd * _ar1(white_conf, c.phi), 0.0, 1.0)


def _swap_limbs(xy: np.ndarray, conf: np.ndarray, seen: np.ndarray, true_xy: np.ndarray,
                chains: list[list[tuple[int, int]]], u_swap: np.ndarray, c: _Corruption
                ) -> np.ndarray:
    """Swap the left/right slots of whole limb ``chains`` during bursts, in place in
    ``xy``, ``conf`` and ``seen``; returns which slots were swapped ``(C, F, P)``."""
    n_f = u_swap.shape[-1]
    swapped = np.zeros(conf.shape, dtype=bool)
    on = _bursts(u_swap.reshape(-1, n_f), c.swap_fraction, c.swap_frames).reshape(u_swap.shape)
    have = np.isfinite(true_xy).all(axis=-1)
    for k, pairs in enumerate(chains):
        for il, ir in pairs:
            m = on[:, k, :] & (have[..., il] | have[..., ir])                 # (C, F)
            for arr in (xy, conf, seen):
                arr[m, il], arr[m, ir] = arr[m, ir], arr[m, il].copy()
            swapped[m, il] = swapped[m, ir] = True
    return swapped


def detect_keypoints(
    motion: Motion,
    rig_or_camera: Camera | CameraRig | Sequence[Camera],
    *,
    model: str = "coco17",
    rng: np.random.Generator,
    noise_frac: float = 0.015,
    noise_px: float | None = None,
    jitter_tau_s: float = 0.05,
    occluded_noise_gain: float = 1.5,
    base_confidence: float = 0.9,
    occluded_confidence: float = 0.4,
    confidence_sd: float = 0.08,
    centre_falloff: float = 0.25,
    edge_margin_px: float = 20.0,
    dropout_fraction: float = 0.02,
    dropout_duration_s: float = 0.1,
    swap_fraction: float = 0.01,
    swap_duration_s: float = 0.2,
    min_confidence: float = 0.2,
    height_m: float = 1.75,
    skin_m: float = 0.02,
) -> tuple[Keypoints2D, DetectionTruth]:
    """Simulate a 2D keypoint detector looking at the twin through each camera.

    Parameters
    ----------
    motion
        The twin's joints, ``(frames, points, 3)`` metres, world frame of the cameras,
        canonical names (any subset; missing keypoints are NaN).
    rig_or_camera
        One :class:`~gaitscope.data.Camera`, a :class:`~gaitscope.data.CameraRig` or
        a sequence of cameras.
    model
        Pose model whose keypoints are reported, in its order: ``"coco17"``,
        ``"body25"`` (or ``"coco18"``, ``"mediapipe33"``).
    rng
        Source of all randomness.  The draws do not depend on the parameters, so two
        calls with the same seed differ only by what the parameters change.
    noise_frac
        Per-axis noise SD of hips and shoulders as a fraction of the person's image
        height ``scale_px``; other joints scale by :data:`NOISE_FACTORS`.  0 = exact.
    noise_px
        If given, the per-axis SD of hips and shoulders in pixels instead (the image
        size is then ignored).
    jitter_tau_s
        Correlation time of the AR(1) jitter (and of the confidence noise); 0 = white.
    occluded_noise_gain
        Noise SD multiplier for joints the body hides.
    base_confidence
        Confidence of a clearly visible joint at the image centre, in ``[0, 1]``.
    occluded_confidence
        Confidence multiplier for hidden joints, in ``[0, 1]``.
    confidence_sd
        SD of the (AR(1)) noise added to the confidences before clipping to ``[0, 1]``.
    centre_falloff
        Relative confidence loss at the image corners (quadratic in the distance from
        the centre), in ``[0, 1]``.
    edge_margin_px
        Confidence ramps linearly from 0 at the image border to full at this distance.
    dropout_fraction
        Fraction of each keypoint's frames lost to whole-miss bursts, in ``[0, 1)``.
    dropout_duration_s
        Mean length of a dropout burst.
    swap_fraction
        Fraction of frames, per camera and limb chain, whose left/right labels are
        swapped, in ``[0, 1)``.
    swap_duration_s
        Mean length of a swap burst.
    min_confidence
        Detections below this confidence are missing (seed 001, Table II: ε = 0.2).
    height_m
        Subject height: sets ``scale_px`` and the body capsules' radii.
    skin_m
        Tolerance of the occlusion test (see :func:`gaitscope.sim.body.occluded`).

    Returns
    -------
    keypoints
        :class:`~gaitscope.data.Keypoints2D` with ``xy (cameras, frames, points, 2)``
        pixels and ``confidence (cameras, frames, points)``, NaN where missing; the
        motion's rate and start time.
    truth
        :class:`DetectionTruth` for the same slots.

    Raises
    ------
    InvalidInput
        If an argument is of the wrong type or out of range, or ``model`` is unknown.
    """
    if not isinstance(motion, Motion):
        raise InvalidInput(f"expected a Motion, got {type(motion).__name__}", source=_SOURCE,
                           field="motion")
    if not isinstance(rng, np.random.Generator):
        raise InvalidInput(f"expected a numpy.random.Generator, got {type(rng).__name__}",
                           source=_SOURCE, field="rng")
    cameras = _cameras(rig_or_camera)
    if not cameras:
        raise InvalidInput("no cameras given", source=_SOURCE, field="rig_or_camera")
    c = _corruption(motion.rate_hz, noise_frac=noise_frac, noise_px=noise_px,
                    jitter_tau_s=jitter_tau_s, occluded_noise_gain=occluded_noise_gain,
                    base_confidence=base_confidence, occluded_confidence=occluded_confidence,
                    confidence_sd=confidence_sd, centre_falloff=centre_falloff,
                    edge_margin_px=edge_margin_px, dropout_fraction=dropout_fraction,
                    dropout_duration_s=dropout_duration_s, swap_fraction=swap_fraction,
                    swap_duration_s=swap_duration_s, min_confidence=min_confidence,
                    height_m=height_m, skin_m=skin_m)

    names = keypoint_names(model)
    idx = np.array([motion.index(n) if n in motion else -1 for n in names])
    n_c, n_f, n_p = len(cameras), motion.n_frames, len(names)
    pts = np.full((n_f, n_p, 3), np.nan)
    pts[:, idx >= 0] = motion.positions[:, idx[idx >= 0]]

    # all random draws first, in shapes that the corruption parameters do not change
    chains = [[(names.index(f"{b}_l"), names.index(f"{b}_r")) for b in chain
               if f"{b}_l" in names and f"{b}_r" in names] for chain in SWAP_CHAINS.values()]
    white_xy = rng.standard_normal((n_c, n_f, n_p, 2))
    white_conf = rng.standard_normal((n_c, n_f, n_p))
    u_drop = rng.random((n_c, n_p, n_f))
    u_swap = rng.random((n_c, len(chains), n_f))

    true_xy = np.stack([cam.project(pts) for cam in cameras])              # (C, F, P, 2)
    sizes = np.array([cam.size for cam in cameras], dtype=float)[:, None, None, :]
    visible = _inside(true_xy, sizes)
    occ = _occlusion(motion, pts, cameras, c.height_m, c.skin_m)
    scale = np.stack([_person_scale_px(motion, cam, c.height_m) for cam in cameras])  # (C, F)
    xy, sd = _noisy_xy(true_xy, occ, scale, names, white_xy, c)
    conf = _confidence(true_xy, sizes, occ, white_conf, c)
    # left/right swaps of whole limb chains: a slot carries the other side's detection
    seen = visible.copy()
    swapped = _swap_limbs(xy, conf, seen, true_xy, chains, u_swap, c)

    # a detection needs its joint in view and lands inside the image, unless it drops out
    burst = _bursts(u_drop.reshape(-1, n_f), c.dropout_fraction, c.dropout_frames)
    burst = burst.reshape(n_c, n_p, n_f).transpose(0, 2, 1)
    found = seen & _inside(xy, sizes)
    dropped = found & (burst | (conf < c.min_confidence))
    keep = found & ~dropped
    kp = Keypoints2D(np.where(keep[..., None], xy, np.nan), np.where(keep, conf, np.nan),
                     names, motion.rate_hz, tuple(cam.name for cam in cameras), motion.t0_s)
    truth = DetectionTruth(true_xy, visible, occ, swapped, dropped, sd, scale)
    for arr in (truth.xy_px, truth.visible, truth.occluded, truth.swapped, truth.dropped,
                truth.sd_px, truth.scale_px):
        arr.setflags(write=False)
    return kp, truth
