"""A Plug-in-Gait-style lower-body model: joint centres and clinical angles from markers.

The model follows the published Plug-in Gait (Vicon) method:

- pelvis frame from LASI/RASI and the sacrum (SACR, else the mid-point of LPSI/RPSI):
  origin mid-ASIS, X anterior, Y left, Z up;
- hip centres by the Davis et al. (1991) regression in the pelvis frame (mean leg
  length, inter-ASIS distance, ASIS–trochanter distance or its regression
  ``0.1288 · leg length − 48.56 mm``, marker radius);
- knee centre from the hip centre, THI and KNE by the chord function at half the knee
  width plus the marker radius from KNE; ankle centre likewise from the knee centre,
  TIB and ANK with the ankle width;
- thigh and tibia frames: Z from the distal to the proximal centre, Y (left) along the
  centre–lateral-marker line, X anterior;
- foot: the uncorrected foot (X from the ankle centre to TOE, Y the ankle flexion axis)
  turned by the static plantar-flexion and rotation offsets, which :meth:`calibrate`
  measures against the HEE→TOE line of the static trial (heel at toe height with
  ``flat_foot``);
- angles as Cardan sequences (flexion about the proximal Y first), with Plug-in Gait's
  sign conventions per side; pelvis and foot progression relative to the progression
  frame (X along the walking direction on the dominant lab axis, Z up).

Lab Z must be vertical (up), as in Vicon files.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from gaitscope.data.angles import Angles
from gaitscope.data.motion import Motion
from gaitscope.data.subject import SUBJECT_PARAMETERS
from gaitscope.data.trial import Trial
from gaitscope.errors import CalibrationError, InvalidInput
from gaitscope.kinematics import _pig_geometry as geo
from gaitscope.skeleton import PIG_ANGLE_COMPONENTS, PIG_MARKERS, pig_label

__all__ = ["PlugInGait", "PIG_OUTPUTS", "JOINT_CENTRES", "PIG_MARKERS_NEEDED",
           "has_pig_markers"]

PIG_OUTPUTS: tuple[str, ...] = tuple(
    f"{s}{j}Angles" for j in ("Pelvis", "Hip", "Knee", "Ankle", "FootProgress") for s in "LR")
"""The Plug-in Gait angle outputs :meth:`PlugInGait.angles` computes."""

JOINT_CENTRES: tuple[str, ...] = ("hip_l", "hip_r", "knee_l", "knee_r", "ankle_l", "ankle_r")
"""Names of the joint centres :meth:`PlugInGait.joint_centres` returns."""

_SIDES = ("l", "r")
# Per side, the sign of each Cardan component (a about Y, b about X, c about Z) in
# Plug-in Gait's clinical convention: flexion, adduction / varus / inversion and
# internal rotation positive; pelvis tilt anterior, obliquity up and rotation forward.
_SIGNS = {
    "Pelvis": {"l": (1, 1, -1), "r": (1, -1, 1)},
    "Hip": {"l": (-1, -1, -1), "r": (-1, 1, 1)},
    "Knee": {"l": (1, -1, -1), "r": (1, 1, 1)},
    "Ankle": {"l": (-1, -1, -1), "r": (-1, 1, 1)},
    "FootProgress": {"l": (1, 1, -1), "r": (1, -1, 1)},
}
_DISPLACEMENT_FOR_PROGRESSION_M = 0.5


def _marker(motion: Motion, label: str, source: str) -> np.ndarray:
    """Trajectory ``(frames, 3)`` of a PiG label, or of its canonical name."""
    for name in (label, PIG_MARKERS.get(label, label)):
        if name in motion.names:
            return motion[name]
    raise InvalidInput(f"marker {label} ({PIG_MARKERS.get(label, label)}) is missing",
                       source=source, field=label)


class PlugInGait:
    """Plug-in-Gait-style lower-body model.

    Parameters
    ----------
    flat_foot
        The foot was flat on the floor in the static trial: the heel is taken at the
        toe marker's height when the static foot offsets are measured.
    marker_diameter_m
        Marker diameter, metres (Vicon's default 14 mm).
    measurements
        Overrides of the subject's measurements, keyed by
        :data:`gaitscope.data.SUBJECT_PARAMETERS`, metres; the rest come from the
        trial's ``subject.parameters``.
    foot_offsets_rad
        ``{"l": (plantar_flexion, rotation), "r": ...}`` static foot offsets in radians
        (Vicon's ``StaticPlantFlex`` / ``StaticRotOff``), used when :meth:`calibrate`
        has not been called; default zero.
    hip_centres_pelvis_m
        Known hip centres instead of the Davis regression (e.g. functional ones), shape
        ``(2, 3)`` for (left, right), metres, in the pelvis frame (origin mid-ASIS, X
        anterior, Y left, Z up).

    Attributes
    ----------
    measurements_
        The measurements used, metres (after :meth:`calibrate`).
    plantar_flexion_offset_rad_, rotation_offset_rad_
        Static foot offsets per side ``{"l": ..., "r": ...}``, radians (after
        :meth:`calibrate`; Vicon's sign: positive plantar flexion offset when the
        ankle-centre→TOE line points below the heel→toe line).

    Examples
    --------
    >>> model = PlugInGait(flat_foot=True).calibrate(static)  # doctest: +SKIP
    >>> model.angles(walk)["knee_flexion_l"]  # doctest: +SKIP
    """

    def __init__(self, *, flat_foot: bool = False, marker_diameter_m: float = 0.014,
                 measurements: Mapping[str, float] | None = None,
                 foot_offsets_rad: Mapping[str, tuple[float, float]] | None = None,
                 hip_centres_pelvis_m: np.ndarray | None = None) -> None:
        self.flat_foot = flat_foot
        self.marker_diameter_m = marker_diameter_m
        self.measurements = measurements
        self.foot_offsets_rad = foot_offsets_rad
        self.hip_centres_pelvis_m = hip_centres_pelvis_m

    # -- measurements ----------------------------------------------------------------
    def _measurements(self, trial: Trial) -> dict[str, float]:
        if hasattr(self, "measurements_"):
            return dict(self.measurements_)
        source = str(trial.meta.get("source", "Trial"))
        given = dict(trial.subject.parameters) if trial.subject is not None else {}
        for key, value in dict(self.measurements or {}).items():
            if key not in SUBJECT_PARAMETERS:
                raise InvalidInput(f"unknown measurement; known: {', '.join(SUBJECT_PARAMETERS)}",
                                   source="PlugInGait", field=f"measurements[{key}]")
            try:
                given[key] = float(value)
            except (TypeError, ValueError):
                raise InvalidInput(f"expected a number in metres, got {value!r}",
                                   source="PlugInGait", field=f"measurements[{key}]") from None
        m = {k: float(v) for k, v in given.items() if np.isfinite(v) and v > 0}
        for base in ("leg_length", "knee_width", "ankle_width"):
            left, right = f"{base}_l_m", f"{base}_r_m"
            if left not in m and right not in m:
                raise InvalidInput("subject measurement is missing (give it in "
                                   "subject.parameters or PlugInGait(measurements=...))",
                                   source=source, field=left)
            m.setdefault(left, m.get(right, np.nan))
            m.setdefault(right, m[left])
        if "inter_asis_m" not in m:
            d = np.linalg.norm(_marker(trial.motion, "LASI", source)
                               - _marker(trial.motion, "RASI", source), axis=1)
            m["inter_asis_m"] = float(np.nanmean(d))
        for s in _SIDES:  # Plug-in Gait's regression of the ASIS–trochanter distance
            m.setdefault(f"asis_trochanter_{s}_m", 0.1288 * m[f"leg_length_{s}_m"] - 0.04856)
        return m

    # -- segments ----------------------------------------------------------------------
    def _segments(self, trial: Trial, m: Mapping[str, float]) -> dict[str, np.ndarray]:
        """Joint centres ``(frames, 3)`` and segment frames ``(frames, 3, 3)`` of a trial."""
        mo = trial.motion
        src = str(trial.meta.get("source", "Trial"))
        if not (np.isfinite(self.marker_diameter_m) and self.marker_diameter_m >= 0):
            raise InvalidInput(f"must be finite and >= 0, got {self.marker_diameter_m!r}",
                               source="PlugInGait", field="marker_diameter_m")
        r_marker = self.marker_diameter_m / 2.0
        lasi, rasi = _marker(mo, "LASI", src), _marker(mo, "RASI", src)
        if "SACR" in mo.names or "sacrum" in mo.names:
            sacr = _marker(mo, "SACR", src)
        else:
            sacr = (_marker(mo, "LPSI", src) + _marker(mo, "RPSI", src)) / 2.0
        origin = (lasi + rasi) / 2.0
        y = geo.unit(lasi - rasi)
        x = geo.unit((origin - sacr) - np.sum((origin - sacr) * y, axis=1, keepdims=True) * y)
        pelvis = np.stack([x, y, np.cross(x, y)], axis=-1)
        out = {"pelvis": pelvis, "pelvis_origin": origin}
        if self.hip_centres_pelvis_m is not None:
            hips = np.asarray(self.hip_centres_pelvis_m, dtype=float)
            if hips.shape != (2, 3) or not np.isfinite(hips).all():
                raise InvalidInput(f"expected finite (2, 3) metres, got shape {hips.shape}",
                                   source="PlugInGait", field="hip_centres_pelvis_m")
        else:
            leg = (m["leg_length_l_m"] + m["leg_length_r_m"]) / 2.0
            hips = geo.davis_hip_centres(leg, m["inter_asis_m"],
                                         (m["asis_trochanter_l_m"], m["asis_trochanter_r_m"]),
                                         r_marker)
        for i, s in enumerate(_SIDES):
            S = s.upper()
            side = 1.0 if s == "l" else -1.0  # Y points left: lateral for l, medial for r
            hip = origin + np.einsum("fij,j->fi", pelvis, hips[i])
            kne, ank = _marker(mo, f"{S}KNE", src), _marker(mo, f"{S}ANK", src)
            knee = geo.chord_centre(hip, _marker(mo, f"{S}THI", src), kne,
                                    m[f"knee_width_{s}_m"] / 2.0 + r_marker)
            ankle = geo.chord_centre(knee, _marker(mo, f"{S}TIB", src), ank,
                                     m[f"ankle_width_{s}_m"] / 2.0 + r_marker)
            thigh = geo.frame_from_yz(side * (kne - knee), hip - knee)
            tibia = geo.frame_from_yz(side * (ank - ankle), knee - ankle)
            toe = _marker(mo, f"{S}TOE", src)
            foot_unc = geo.frame_from_xz(toe - ankle, np.cross(toe - ankle, tibia[:, :, 1]))
            out.update({f"hip_{s}": hip, f"knee_{s}": knee, f"ankle_{s}": ankle,
                        f"thigh_{s}": thigh, f"tibia_{s}": tibia, f"foot_unc_{s}": foot_unc,
                        f"toe_{s}": toe})
        return out

    # -- public API --------------------------------------------------------------------
    def calibrate(self, static: Trial) -> PlugInGait:
        """Measure the static offsets (and missing measurements) on a static trial.

        Parameters
        ----------
        static
            Standing trial with the PiG lower-body markers, ``motion`` in metres.

        Returns
        -------
        PlugInGait
            ``self``, with ``measurements_``, ``plantar_flexion_offset_rad_`` and
            ``rotation_offset_rad_`` set.

        Raises
        ------
        InvalidInput
            A marker (named in ``field``) or a measurement is missing.
        CalibrationError
            No static frame sees every marker one side's foot offsets need.

        Notes
        -----
        The measurements are taken from ``static.subject.parameters`` and the
        ``measurements`` overrides, as PiG takes them from the static session; a missing
        inter-ASIS distance is measured between the ASIS markers. They are then used for
        every walk, whatever the walk's own ``subject.parameters`` say.
        """
        for attr in ("measurements_", "plantar_flexion_offset_rad_", "rotation_offset_rad_"):
            self.__dict__.pop(attr, None)
        m = self._measurements(static)
        seg = self._segments(static, m)
        plantar, rotation = {}, {}
        src = str(static.meta.get("source", "Trial"))
        for s in _SIDES:
            heel, toe = _marker(static.motion, f"{s.upper()}HEE", src).copy(), seg[f"toe_{s}"]
            if self.flat_foot:
                heel[:, 2] = toe[:, 2]
            tib_y = seg[f"tibia_{s}"][:, :, 1]
            flat = geo.frame_from_xz(toe - heel, np.cross(toe - heel, tib_y))
            abc = geo.cardan_yzx(geo.relative(seg[f"foot_unc_{s}"], flat))
            seen = np.isfinite(abc).all(axis=1)
            if not seen.any():
                raise CalibrationError(f"no static frame with every {s.upper()} leg and "
                                       "pelvis marker: cannot measure the foot offsets")
            plantar[s] = float(-np.mean(abc[seen, 0]))
            rotation[s] = float(np.mean(abc[seen, 2])) * (-1.0 if s == "l" else 1.0)
        self.measurements_ = m
        self.plantar_flexion_offset_rad_ = plantar
        self.rotation_offset_rad_ = rotation
        return self

    def _foot_offsets(self, s: str) -> tuple[float, float]:
        if hasattr(self, "plantar_flexion_offset_rad_"):
            return self.plantar_flexion_offset_rad_[s], self.rotation_offset_rad_[s]
        return tuple((self.foot_offsets_rad or {}).get(s, (0.0, 0.0)))

    def joint_centres(self, walk: Trial) -> Motion:
        """Hip, knee and ankle centres of a trial.

        Parameters
        ----------
        walk
            Trial with the PiG lower-body markers.

        Returns
        -------
        Motion
            Points :data:`JOINT_CENTRES`, shape ``(frames, 6, 3)``, metres, on the
            trial's clock; NaN where a marker needed is missing.
        """
        seg = self._segments(walk, self._measurements(walk))
        pos = np.stack([seg[n] for n in JOINT_CENTRES], axis=1)
        return Motion(pos, JOINT_CENTRES, rate_hz=walk.motion.rate_hz,
                      frame=walk.motion.frame, t0_s=walk.motion.t0_s)

    def progression_frame(self, walk: Trial) -> np.ndarray:
        """The progression frame, shape ``(3, 3)`` (columns X, Y, Z in lab coordinates).

        X is the lab's horizontal axis (±X or ±Y) along which the mid-ASIS moved most
        between its first and last seen frames; when it moved less than 0.5 m (a static
        trial), the axis closest to the mean pelvis X axis. Z is lab Z (up).

        Raises
        ------
        InvalidInput
            No frame has all the pelvis markers.
        """
        return self._progression(self._segments(walk, self._measurements(walk)), walk)

    @staticmethod
    def _progression(seg: Mapping[str, np.ndarray], walk: Trial) -> np.ndarray:
        origin = seg["pelvis_origin"]
        ok = np.flatnonzero(np.isfinite(seg["pelvis"]).all(axis=(1, 2)))
        if ok.size == 0:
            raise InvalidInput("no frame with all the pelvis markers", field="LASI",
                               source=str(walk.meta.get("source", "Trial")))
        d = origin[ok[-1]] - origin[ok[0]]
        if np.hypot(d[0], d[1]) < _DISPLACEMENT_FOR_PROGRESSION_M:
            d = np.mean(seg["pelvis"][ok, :, 0], axis=0)
        axis = int(np.argmax(np.abs(d[:2])))
        x = np.zeros(3)
        x[axis] = np.sign(d[axis])
        z = np.array([0.0, 0.0, 1.0])
        return np.stack([x, np.cross(z, x), z], axis=-1)

    def angles(self, walk: Trial) -> Angles:
        """Pelvis, hip, knee, ankle and foot-progression angles, as Plug-in Gait reports them.

        Parameters
        ----------
        walk
            Trial with the PiG lower-body markers.

        Returns
        -------
        Angles
            ``(frames, 30)``, degrees: the X, Y, Z components of :data:`PIG_OUTPUTS`
            named by :data:`gaitscope.skeleton.PIG_ANGLE_COMPONENTS`
            (``knee_flexion_l`` …), on the trial's clock; each column is unwrapped over
            time (no 360° jumps), as Plug-in Gait reports them, so segment-to-lab angles
            of a turning walk may leave ±180°. Foot tilt is the foot's rotation about the
            progression Y axis minus 90°, as Plug-in Gait reports it.

        Raises
        ------
        InvalidInput
            A marker (named in ``field``) or a measurement is missing.
        """
        seg = self._segments(walk, self._measurements(walk))
        n = walk.motion.n_frames
        prog = np.broadcast_to(self._progression(seg, walk), (n, 3, 3))
        cols, names = [], []
        for s in _SIDES:
            plantar, rotation = self._foot_offsets(s)
            turn = -rotation if s == "l" else rotation
            foot = seg[f"foot_unc_{s}"] @ geo.rot_y(-plantar) @ geo.rot_z(turn)
            pairs = {
                "Pelvis": (prog, seg["pelvis"], geo.cardan_yxz),
                "Hip": (seg["pelvis"], seg[f"thigh_{s}"], geo.cardan_yxz),
                "Knee": (seg[f"thigh_{s}"], seg[f"tibia_{s}"], geo.cardan_yxz),
                "Ankle": (seg[f"tibia_{s}"], foot, geo.cardan_yzx),
                "FootProgress": (prog, foot, geo.cardan_yzx),
            }
            for joint, (prox, dist, cardan) in pairs.items():
                deg = np.rad2deg(cardan(geo.relative(prox, dist)) * np.asarray(_SIGNS[joint][s]))
                if joint == "FootProgress":  # PiG measures foot tilt from the vertical
                    deg[:, 0] -= 90.0
                cols.append(deg)
                names.extend(PIG_ANGLE_COMPONENTS[f"{s.upper()}{joint}Angles"])
        deg = np.concatenate(cols, axis=1)
        for k in range(deg.shape[1]):  # continuous over time, as Plug-in Gait reports them
            ok = np.isfinite(deg[:, k])
            deg[ok, k] = np.unwrap(deg[ok, k], period=360.0)
        return Angles(deg, tuple(names), rate_hz=walk.motion.rate_hz, t0_s=walk.motion.t0_s)


PIG_MARKERS_NEEDED = ("LASI", "RASI", "LTHI", "RTHI", "LKNE", "RKNE", "LTIB", "RTIB", "LANK",
                      "RANK", "LTOE", "RTOE")
"""Markers whose presence selects the Plug-in-Gait model."""


def has_pig_markers(trial: Trial) -> bool:
    """Whether the Plug-in-Gait lower-body markers (:data:`PIG_MARKERS_NEEDED`) are
    there, and seen together in some frame."""
    m = trial.motion
    index = {pig_label(n): i for i, n in enumerate(m.names)}
    if not all(k in index for k in PIG_MARKERS_NEEDED):
        return False
    cols = [index[k] for k in PIG_MARKERS_NEEDED]
    return bool(np.isfinite(m.positions[:, cols]).all(axis=(1, 2)).any())
