"""The pressure walkway of seed 000 and its monocular camera, rendered with ground truth.

Seed 000 (Dai, Wang & Zhang, vision–tactile fusion, §3) uses a Tekscan *Walkway
Metric 3150TL*: a black frame of 2035 × 455 mm holding 9152 square sensors of 8.4 mm,
sampled at 50 Hz (185 Hz with an extra module), saturating at 862 kPa.

Sensor layout (assumed: the seed gives only the count)
    242 × 54 sensors would fill the frame (13068 ≠ 9152).  9152 = 4 × 2288, and
    2288 = 52 × 44 is one Tekscan 3150 tile; four tiles in a row give **208 rows along
    the walk × 44 columns across** (1747.2 × 369.6 mm).  176 × 52 (also 9152) has too
    few rows for the seed's own Table 4, whose M points reach 184 sensors along and 35
    across.  The sensing area is centred in the frame (margins 143.9 mm at the ends,
    42.7 mm at the sides); Table 4 suggests the seed's O2 origin sits on the first
    sensor — pass ``sensing_offset_m=(0, 0)`` for that reading.

Walkway coordinates
    The seed's O2-xy (§2.1.2) in metres: origin at frame corner *b*, x along *bc* (the
    walking direction, lab +x), y along *ba* (lab +y).  Sensor ``(row, col)`` is
    centred at ``sensing_offset_m + ((row + ½), (col + ½)) · pitch``; frames are
    ``Pressure.kpa[frame, row, col]``.  With the camera on the walker's right (lab −y)
    *b* = (0, 0), *c* = (L, 0), *a* = (0, W), *d* = (L, W); from the left the labels
    turn by 180° so that *bc* is always the near edge and *b* at the image's left.

Plantar pressure (:func:`render_pressure`)
    Each stance (heel strike → toe off from the trial's events, else floor contact of
    ``heel_*`` / ``toe_*``) leaves one footprint fixed on the floor: heel at the planted
    ``heel_*``, second metatarsal head M (§2.2.1) where ``toe_*`` is at the step's
    pressure peak (late stance; the twin's toe may slide a little while down), length
    ``|heel→M| / BALL_FRACTION``, width 0.38 × length, axis along heel→M.  Pressure is a
    mixture of smooth kernels in a soft-edged outline — heel pad, lateral midfoot band,
    metatarsal heads peaking at M, toes (Fig. 4's heel / midfoot / forefoot) — each
    component normalised to 1 N.  The load rolls heel → midfoot → forefoot with the
    stance phase and with the floor contact of heel and M (a point 10 mm above its
    planted height carries nothing).  Both feet together carry ``BW (1 + swing cos 2πψ)``,
    ψ the step phase (whole at the middle of each double support): above BW in double
    support, below it at mid single support, so each foot shows the double hump.  In
    double support the load passes from the trailing to the leading foot by a
    smoothstep, so the feet carry equal loads at its middle: §2.1.1's moments t_j.

Camera (:func:`walkway_camera`), reading of seed 000 §2.1.2
    O1-xyz has its origin at the optical centre and Z along the optical axis; eq. (3)
    ``(X, Y, Z) = −γ (x, y, p)`` puts the image plane at z = +p and the scene at Z < 0,
    so O1 = (x_cv, −y_cv, −z_cv) in OpenCV camera axes and ``x' = −p x_n``,
    ``y' = p y_n``.  Eq. (2) alone says that lines a'b' and c'd' pass through the
    principal point with opposite slopes (true of any frame whose short edges run along
    the optical axis); the text after it fixes the rest — frame plane ⊥ Y, bc ∥ X, ab
    and cd mirror images about yOz — so the camera is level, looks square across the
    walkway and stands opposite its middle: the image is symmetric under x' → −x'.
    Then eq. (4) γ_b = γ_c = L / (x_b' − x_c') follows from X_c − X_b = L, and eq. (5)
    γ_a = γ_b x_b' / x_a' from X_a = X_b.  Eq. (6) as printed lacks eq. (3)'s minus
    sign (harmless for the seed: lengths do not change under x → −x); *i* counts
    sensors along *ba* and *j* along *bc*.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gaitscope.data import Camera, Events, Motion, Pressure, Trial, rodrigues_to_matrix
from gaitscope.data.timeseries import resample_linear
from gaitscope.data.validate import set_frozen
from gaitscope.errors import InvalidInput
from gaitscope.sim._plantar import (
    LIFT_M,
    PLANTED_M,
    FootModel,
    double_supports,
    find_stances,
    foot_forces,
    load_shares,
    stance_anchors,
)

__all__ = ["Walkway", "FootStep", "WalkwayTruth", "render_pressure", "walkway_camera",
           "frame_corner_pixels", "REGIONS", "GRAVITY_M_S2"]

GRAVITY_M_S2 = 9.80665
REGIONS = ("heel", "midfoot", "forefoot")
"""Seed 000 Fig. 4's regions: < 0.30, 0.30–0.55 and ≥ 0.55 foot lengths from the heel."""
@dataclass(frozen=True)
class Walkway:
    """A pressure walkway on the floor (z = 0), its long side along lab +x.

    Parameters
    ----------
    centre_m
        Lab ``(x, y)`` of the frame's centre, metres.
    frame_length_m, frame_width_m
        The black frame L × W (seed 000 §3: 2035 × 455 mm).
    pitch_m
        Sensor side and spacing (8.4 mm).
    rows, cols
        Sensors along and across the walk (208 × 44 = 9152, see the module notes).
    max_kpa
        Saturation pressure (862 kPa).
    sensing_offset_m
        Walkway coordinates of the sensing area's corner nearest *b*; ``None`` centres
        it in the frame.  The resolved offset is stored (so ``dataclasses.replace``
        keeps it).
    """

    centre_m: tuple[float, float] = (0.0, 0.0)
    frame_length_m: float = 2.035
    frame_width_m: float = 0.455
    pitch_m: float = 0.0084
    rows: int = 208
    cols: int = 44
    max_kpa: float = 862.0
    sensing_offset_m: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        for name in ("frame_length_m", "frame_width_m", "pitch_m", "max_kpa"):
            _number(getattr(self, name), name, where="Walkway")
        for name in ("rows", "cols"):
            _whole(getattr(self, name), name, where="Walkway")
        size = np.array([self.rows, self.cols]) * self.pitch_m
        frame = np.array([self.frame_length_m, self.frame_width_m])
        off = (frame - size) / 2 if self.sensing_offset_m is None \
            else np.asarray(self.sensing_offset_m, float)
        if off.shape != (2,) or not np.isfinite(off).all() or (off < -1e-12).any() \
                or (off + size > frame + 1e-12).any():
            raise InvalidInput(f"{self.rows} × {self.cols} sensors of {self.pitch_m * 1e3:g} mm "
                               f"at {off.tolist()} m do not fit in the {frame.tolist()} m "
                               "frame", source="Walkway", field="sensing_offset_m")
        centre = np.asarray(self.centre_m, float)
        if centre.shape != (2,) or not np.isfinite(centre).all():
            raise InvalidInput(f"expected lab (x, y), got {self.centre_m!r}", source="Walkway",
                               field="centre_m")
        set_frozen(self, "sensing_offset_m", (float(off[0]), float(off[1])))
        set_frozen(self, "centre_m", (float(centre[0]), float(centre[1])))

    @property
    def n_sensors(self) -> int:
        return self.rows * self.cols

    @property
    def origin_m(self) -> np.ndarray:
        """Lab ``(x, y)`` of corner *b*, the walkway-coordinate origin, ``(2,)``."""
        return np.asarray(self.centre_m) - [self.frame_length_m / 2, self.frame_width_m / 2]

    def to_lab(self, xy_m: np.ndarray) -> np.ndarray:
        """Walkway coordinates ``(..., 2)`` → lab points on the floor ``(..., 3)``."""
        xy = np.asarray(xy_m, float) + self.origin_m
        return np.concatenate([xy, np.zeros(xy.shape[:-1] + (1,))], axis=-1)

    def to_walkway(self, points_m: np.ndarray) -> np.ndarray:
        """Lab points ``(..., 3)`` or ``(..., 2)`` → walkway coordinates ``(..., 2)``."""
        return np.asarray(points_m, float)[..., :2] - self.origin_m

    def sensel_centres_m(self) -> np.ndarray:
        """Walkway coordinates of the sensor centres, ``(rows, cols, 2)``."""
        x = self.sensing_offset_m[0] + (np.arange(self.rows) + 0.5) * self.pitch_m
        y = self.sensing_offset_m[1] + (np.arange(self.cols) + 0.5) * self.pitch_m
        return np.stack(np.meshgrid(x, y, indexing="ij"), axis=-1)

    def on_sensors(self, xy_m: np.ndarray) -> np.ndarray:
        """Whether walkway points ``(..., 2)`` lie on the sensing area, ``(...)``."""
        rel = np.asarray(xy_m, float) - self.sensing_offset_m
        return ((rel >= 0) & (rel < np.array([self.rows, self.cols]) * self.pitch_m)).all(-1)

    def frame_corners_m(self, side: str = "R") -> np.ndarray:
        """Lab coordinates of the frame corners *a, b, c, d* (seed 000 Fig. 8), ``(4, 3)``.

        ``side``: where the camera stands, on the walker's right (``"R"``, lab −y) or
        left.  *bc* is the near long edge, *b* at the image's left, *a* behind *b*.
        """
        L, W = self.frame_length_m, self.frame_width_m
        xy = {"R": [(0, W), (0, 0), (L, 0), (L, W)], "L": [(L, 0), (L, W), (0, W), (0, 0)]}
        if side not in xy:
            raise InvalidInput(f"expected 'L' or 'R', got {side!r}", source="Walkway",
                               field="side")
        return self.to_lab(np.array(xy[side], float))


def _freeze(obj: object) -> None:
    """Make every array field of a frozen dataclass read-only."""
    for value in vars(obj).values():
        if isinstance(value, np.ndarray):
            value.setflags(write=False)


@dataclass(frozen=True, eq=False)
class FootStep:
    """One footprint (positions in walkway coordinates, metres).

    Attributes
    ----------
    side
        ``"L"`` or ``"R"``.
    start_s, end_s, complete
        Heel strike and toe off; ``complete`` is False where one lay outside the
        recording and was extrapolated with the mean stance time.
    heel_m
        The planted ``heel_*``, ``(2,)``.
    m_m, peak_s
        ``toe_*`` (M, seed 000 §2.2.1), ``(2,)``, at ``peak_s``, the time of the step's
        highest pressure (NaN if no frame falls in the stance).
    direction
        Unit progression direction of the foot, ``(2,)``.
    foot_length_m
        Heel to toe tip.
    outline_m
        Footprint polygon, ``(n, 2)``.
    coverage
        Fraction of the footprint's area on the sensors.
    """

    side: str
    start_s: float
    end_s: float
    complete: bool
    heel_m: np.ndarray
    m_m: np.ndarray
    peak_s: float
    direction: np.ndarray
    foot_length_m: float
    outline_m: np.ndarray
    coverage: float

    def __post_init__(self) -> None:
        _freeze(self)


@dataclass(frozen=True, eq=False)
class WalkwayTruth:
    """Ground truth of a rendered recording (positions in walkway coordinates, metres).

    Attributes
    ----------
    times_s
        Frame times, ``(frames,)``.
    sides
        ``("L", "R")``, the order of the foot axis below.
    force_n
        Vertical force of each foot, ``(frames, 2)``, on the sensors or not.
    region_force_n
        Force per foot and :data:`REGIONS` region, ``(frames, 2, 3)``.
    cop_m
        Centre of pressure of each foot, ``(frames, 2, 2)``; NaN while unloaded.
    steps
        The footprints, in time order.
    double_support_s
        Start and end of each double support, ``(k, 2)``.
    equal_load_s
        The moment of equal left and right load in each double support (seed 000
        §2.1.1, t_j), ``(k,)``.
    body_weight_n
        Mass × g.
    """

    times_s: np.ndarray
    sides: tuple[str, str]
    force_n: np.ndarray
    region_force_n: np.ndarray
    cop_m: np.ndarray
    steps: tuple[FootStep, ...]
    double_support_s: np.ndarray
    equal_load_s: np.ndarray
    body_weight_n: float

    def __post_init__(self) -> None:
        _freeze(self)


def render_pressure(data: Trial | Motion, walkway: Walkway, *, body_mass_kg: float | None = None,
                    rate_hz: float = 50.0, rng: np.random.Generator | None = None,
                    noise_kpa: float = 0.0, threshold_kpa: float = 0.0, supersample: int = 3,
                    load_swing: float = 0.08) -> tuple[Pressure, WalkwayTruth]:
    """Render the plantar pressure a walk leaves on ``walkway`` (model: module notes).

    Parameters
    ----------
    data
        A Trial (its ``events`` time the stances, its ``subject`` gives the mass) or a
        Motion (stances from floor contact).  Needs ``heel_l/r`` and ``toe_l/r`` (toe =
        M) in the lab frame, floor at z = 0.
    walkway
        Where the sensors are.
    body_mass_kg
        Overrides ``trial.subject.mass_kg``; required for a Motion.
    rate_hz
        Frame rate (seed 000: 50 Hz).  Frames fall on whole multiples of
        ``1 / rate_hz`` inside the motion's time span (positions interpolated linearly).
    rng
        Needed only for noise.
    noise_kpa
        Standard deviation of Gaussian noise on every reading.
    threshold_kpa
        Readings below it read 0 (Tekscan's noise threshold).
    supersample
        A reading is the mean pressure over ``supersample²`` points of its sensor.
    load_swing
        Amplitude of the two feet's summed force about body weight, fraction of BW.

    Returns
    -------
    pressure, truth
        ``Pressure(kpa (frames, rows, cols), rate_hz, pitch_m, t0_s)``, clipped at
        ``walkway.max_kpa``; the :class:`WalkwayTruth`.

    Raises
    ------
    InvalidInput
        Missing points or mass, a motion not in the lab frame, bad options, noise
        without ``rng``.
    """
    motion, events, bw = _render_inputs(data, walkway, body_mass_kg)
    rate = _number(rate_hz, "rate_hz")
    noise = _number(noise_kpa, "noise_kpa", strict=False)
    threshold = _number(threshold_kpa, "threshold_kpa", strict=False)
    swing = _number(load_swing, "load_swing", strict=False, below=0.5)
    supersample = _whole(supersample, "supersample")
    if noise > 0 and not isinstance(rng, np.random.Generator):
        raise InvalidInput("noise needs an explicit numpy.random.Generator",
                           source="render_pressure", field="rng")
    t_m = motion.times_s
    k0 = math.ceil(t_m[0] * rate - 1e-6)
    times = np.arange(k0, math.floor(t_m[-1] * rate + 1e-6) + 1) / rate
    names = [f"{p}_{s}" for s in "lr" for p in ("heel", "toe")]
    pos = {k: resample_linear(motion[k], t_m, times) for k in names}
    planted = {k: float(np.nanmin(motion[k][:, 2])) for k in names}
    stances = find_stances(motion, events)
    ds = double_supports(stances)
    force, active = foot_forces(times, stances, ds, bw, swing)

    n = len(times)
    kpa = np.zeros((n, walkway.rows * walkway.cols))
    region, cop = np.zeros((n, 2, 3)), np.full((n, 2, 2), np.nan)
    steps = []
    for k, ((side, start, end, complete), anchor) in enumerate(
            zip(stances, stance_anchors(motion, stances, planted), strict=True)):
        if anchor is None:
            continue
        s, j = side.lower(), "LR".index(side)
        idx = np.flatnonzero(active[:, j] == k)
        contact = [np.clip(1 - (pos[f"{p}_{s}"][idx, 2] - planted[f"{p}_{s}"]) / LIFT_M, 0, 1)
                   for p in ("heel", "toe")]
        load = force[idx, j, None] * load_shares((times[idx] - start) / (end - start), *contact)
        heel_xy, m_xy = (walkway.to_walkway(a) for a in anchor)
        foot = FootModel(side, heel_xy, m_xy)
        peak_s = math.nan
        if len(idx):  # the step's highest pressure is at M: put M where toe_* is then
            i = idx[int(np.argmax(load @ foot.density(m_xy)))]
            peak_s = float(times[i])
            toe = walkway.to_walkway(pos[f"toe_{s}"][i])
            if pos[f"toe_{s}"][i, 2] <= planted[f"toe_{s}"] + PLANTED_M \
                    and np.hypot(*(toe - m_xy)) > 1e-6:  # toe_* slid while down
                m_xy = toe
                foot = FootModel(side, heel_xy, m_xy)
        cells, dens = foot.cells(walkway, supersample)
        kpa[np.ix_(idx, cells)] += load @ dens / 1e3
        region[idx, j] = load @ foot.region
        on = force[idx, j] > 0
        cop[idx[on], j] = load[on] @ foot.cop / force[idx[on], j, None]
        steps.append(FootStep(side, start, end, complete, foot.heel, m_xy, peak_s, foot.dir,
                              foot.L, foot.outline(), foot.coverage(walkway)))

    kpa = kpa.reshape(n, walkway.rows, walkway.cols)
    if noise > 0:
        kpa += noise * rng.standard_normal(kpa.shape)
    kpa[kpa < threshold] = 0.0
    np.clip(kpa, 0.0, walkway.max_kpa, out=kpa)
    truth = WalkwayTruth(
        times_s=times, sides=("L", "R"), force_n=force, region_force_n=region, cop_m=cop,
        steps=tuple(steps), double_support_s=np.array([d[:2] for d in ds]).reshape(-1, 2),
        equal_load_s=np.array([(a + b) / 2 for a, b, _, _ in ds]), body_weight_n=bw)
    return Pressure(kpa, rate, walkway.pitch_m, t0_s=k0 / rate), truth


def walkway_camera(walkway: Walkway, *, distance_m: float = 2.33, height_m: float = 0.8,
                   side: str = "R", focal_mm: float = 27.0, pixel_mm: float = 0.01875,
                   image_size: tuple[int, int] = (1920, 1280), misalignment_deg: float = 0.0,
                   rng: np.random.Generator | None = None, name: str = "walkway_mono") -> Camera:
    """Seed 000's monocular camera, placed so the frame's image satisfies its eq. (2).

    The camera is level, looks square across the walkway and stands opposite its
    middle (module notes): the frame's short edges run along the optical axis, their
    images meet at the principal point, and the image is symmetric about its y' axis.

    Parameters
    ----------
    walkway
        The walkway whose frame is imaged.
    distance_m
        Horizontal distance from the optical centre to the near edge *bc*, which is
        γ_b × the focal length (seed 000 Table 3: 86.17 × 27 mm = 2.33 m, distance 1;
        68.42 × 27 mm = 1.85 m, distance 2).
    height_m
        Height of the optical centre above the floor, > 0.
    side
        ``"R"``: on the walker's right (lab −y), the walker crossing the image from left
        to right as in the seed; ``"L"``: on the left.
    focal_mm, pixel_mm, image_size
        Focal length (seed: 27 mm), pixel pitch and ``(width, height)``: by default a
        36 × 24 mm sensor of 1920 × 1280 pixels.  Principal point at the image centre,
        no lens distortion.
    misalignment_deg, rng
        Optional position-adjustment error (seed 000 §3.1): the camera turns about its
        optical centre by three angles drawn from ``N(0, misalignment_deg)``; eq. (2)
        then holds only approximately.
    name
        Camera name.

    Returns
    -------
    Camera
        With ``R``, ``t`` world (lab) → camera, OpenCV axes.

    Raises
    ------
    InvalidInput
        Bad options, a misalignment without ``rng``, or a frame corner outside the image.
    """
    if not isinstance(walkway, Walkway):
        raise InvalidInput(f"expected a Walkway, got {type(walkway).__name__}",
                           source="walkway_camera", field="walkway")
    where = "walkway_camera"
    dist, h = _number(distance_m, "distance_m", where=where), _number(height_m, "height_m",
                                                                       where=where)
    f_px = _number(focal_mm, "focal_mm", where=where) / _number(pixel_mm, "pixel_mm",
                                                                where=where)
    mis = _number(misalignment_deg, "misalignment_deg", strict=False, where=where)
    if side not in ("L", "R"):
        raise InvalidInput(f"expected 'L' or 'R', got {side!r}", source=where, field="side")
    try:
        width, height = (_whole(v, "image_size", where=where) for v in image_size)
    except TypeError:
        raise InvalidInput(f"expected (width, height), got {image_size!r}", source=where,
                           field="image_size") from None
    sign = 1.0 if side == "R" else -1.0
    centre = np.array([walkway.centre_m[0],
                       walkway.centre_m[1] - sign * (walkway.frame_width_m / 2 + dist), h])
    # OpenCV axes: x along the image (lab ±x), y down (lab −z), z across the walkway
    R = np.array([[sign, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, sign, 0.0]])
    if mis > 0:
        if not isinstance(rng, np.random.Generator):
            raise InvalidInput("misalignment needs an explicit numpy.random.Generator",
                               source=where, field="rng")
        R = rodrigues_to_matrix(np.radians(rng.normal(0.0, mis, 3))) @ R
    K = np.array([[f_px, 0, (width - 1) / 2], [0, f_px, (height - 1) / 2], [0, 0, 1]])
    cam = Camera(name, (width, height), K, np.zeros(5), R, -R @ centre)
    uv = frame_corner_pixels(cam, walkway)
    if not (np.isfinite(uv).all() and (uv >= -0.5).all()
            and (uv <= np.array([width, height]) - 0.5).all()):
        raise InvalidInput(f"frame corners outside the {width}×{height} image (pixels "
                           f"{np.round(uv, 1).tolist()}): move the camera back or lower it, "
                           "or shorten the focal length", source=where, field="distance_m")
    return cam


def frame_corner_pixels(camera: Camera, walkway: Walkway) -> np.ndarray:
    """True pixels of the frame corners a', b', c', d' (seed 000 Fig. 8), ``(4, 2)``.

    The labels follow the camera's side of the walkway (its optical centre's lab y
    against the walkway's centre line), as in :meth:`Walkway.frame_corners_m`.
    """
    side = "R" if camera.center[1] < walkway.centre_m[1] else "L"
    return camera.project(walkway.frame_corners_m(side))


# --------------------------------------------------------------------------- helpers


def _number(value: object, field: str, *, strict: bool = True, below: float = math.inf,
            where: str = "render_pressure") -> float:
    """``value`` as a finite float > 0 (``strict``) or ≥ 0, and < ``below``."""
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise InvalidInput(f"expected a number, got {value!r}", source=where,
                           field=field) from None
    if not (math.isfinite(x) and (x > 0 if strict else x >= 0) and x < below):
        raise InvalidInput(f"must be finite, {'>' if strict else '≥'} 0 and < {below:g}, "
                           f"got {x!r}", source=where, field=field)
    return x


def _whole(value: object, field: str, *, where: str = "render_pressure") -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise InvalidInput(f"must be a whole number ≥ 1, got {value!r}", source=where,
                           field=field)
    return int(value)


def _render_inputs(data: Trial | Motion, walkway: Walkway, body_mass_kg: float | None
                   ) -> tuple[Motion, Events | None, float]:
    """The motion, events and body weight (N) of ``data``, checked."""
    where = "render_pressure"
    if isinstance(data, Trial):
        motion, events, subject = data.motion, data.events, data.subject
    elif isinstance(data, Motion):
        motion, events, subject = data, None, None
    else:
        raise InvalidInput(f"expected a Trial or Motion, got {type(data).__name__}",
                           source=where, field="data")
    if not isinstance(walkway, Walkway):
        raise InvalidInput(f"expected a Walkway, got {type(walkway).__name__}", source=where,
                           field="walkway")
    if motion.frame != "lab" or motion.n_frames < 2:
        raise InvalidInput(f"need a lab-frame motion of ≥ 2 frames, got {motion!r}",
                           source=where, field="motion")
    missing = [f"{p}_{s}" for s in "lr" for p in ("heel", "toe") if f"{p}_{s}" not in motion]
    if missing:
        raise InvalidInput(f"the motion lacks {', '.join(missing)}", source=where,
                           field="motion")
    mass = body_mass_kg if body_mass_kg is not None else (
        subject.mass_kg if subject is not None else math.nan)
    if isinstance(mass, float) and math.isnan(mass):
        raise InvalidInput("the body mass is unknown: pass body_mass_kg=", source=where,
                           field="body_mass_kg")
    return motion, events, _number(mass, "body_mass_kg") * GRAVITY_M_S2
