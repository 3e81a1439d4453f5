"""A Plug-in-Gait-style lower-body model: joint centres and clinical angles from markers.

The model follows the published Plug-in Gait (Vicon) method:

- pelvis frame from LASI/RASI and the sacrum (SACR, else the mid-point of LPSI/RPSI,
  frame by frame: a SACR label that is there but not seen in a frame falls back to
  the PSIs there): origin mid-ASIS, X anterior, Y left, Z up;
- hip centres by the Davis et al. (1991) regression in the pelvis frame (mean leg
  length, inter-ASIS distance, ASIS–trochanter distance or its regression
  ``0.1288 · leg length − 48.56 mm``, marker radius); or, for marker sets without leg
  length, by Harrington et al. (2007) from the pelvis's width and depth; or the mean
  position in the pelvis frame of hip-centre points the file holds (OpenCap's);
- knee centre from the hip centre, THI and KNE by the chord function at half the knee
  width plus the marker radius from KNE; ankle centre likewise from the knee centre,
  TIB and ANK with the ankle width.  Where a medial marker is seen (KNM at the knee,
  MED at the ankle, as the OpenSim and OpenCap marker sets have), the centre is the
  mid-point of the lateral and medial markers instead, and no width or wand is needed;
- thigh and tibia frames: Z from the distal to the proximal centre, Y (left) along the
  centre–lateral-marker line, X anterior;
- foot: the uncorrected foot (X from the ankle centre to TOE, Y the ankle flexion axis)
  turned by the static plantar-flexion and rotation offsets, which :meth:`calibrate`
  measures against the HEE→TOE line of the static trial (heel at toe height with
  ``flat_foot``);
- angles as Cardan sequences (flexion about the proximal Y first), with Plug-in Gait's
  sign conventions per side; pelvis and foot progression relative to the direction of
  progression (:mod:`gaitscope.kinematics.progression`: the walk's own heading, or the
  lab axis along the walk as Vicon reads it).

Where each subject measurement comes from: :mod:`gaitscope.kinematics.measurements`.
Lab Z must be vertical (up), as in Vicon files.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from gaitscope.data.angles import Angles
from gaitscope.data.motion import Motion
from gaitscope.data.trial import Trial
from gaitscope.errors import CalibrationError, InvalidInput
from gaitscope.kinematics import _pig_geometry as geo
from gaitscope.kinematics import _pig_markers as pm
from gaitscope.kinematics._pig_markers import HIP_CENTRES
from gaitscope.kinematics.measurements import Measurement, completed, subject_measurements
from gaitscope.kinematics.progression import Progression, progression_frame
from gaitscope.skeleton import PIG_ANGLE_COMPONENTS, pig_label

__all__ = ["PlugInGait", "PIG_OUTPUTS", "JOINT_CENTRES", "PIG_MARKERS_NEEDED",
           "HIP_CENTRES", "has_pig_markers"]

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
_VICON_MARKER_DIAMETER_M = 0.014   # Vicon's default, used when no source gives one


class _Used(dict):
    """A dict of measurements that remembers which keys were asked for."""

    def __init__(self, *args: object) -> None:
        super().__init__(*args)
        self.used: set[str] = set()

    def __getitem__(self, key: str) -> Measurement:
        self.used.add(key)
        return super().__getitem__(key)


class PlugInGait:
    """Plug-in-Gait-style lower-body model.

    Parameters
    ----------
    flat_foot
        The foot was flat on the floor in the static trial: the heel is taken at the
        toe marker's height when the static foot offsets are measured.
    marker_diameter_m
        Marker diameter, metres; ``None``: the subject's ``marker_diameter_m`` (the
        static's, else the walk's ``PROCESSING:MarkerDiameter``), else Vicon's 14 mm.
    measurements
        Subject measurements given for this analysis (keys of
        :data:`gaitscope.data.SUBJECT_PARAMETERS`, metres); they come before the
        trials' ``subject.parameters`` (:mod:`gaitscope.kinematics.measurements`).
    foot_offsets_rad
        ``{"l": (plantar_flexion, rotation), "r": ...}`` static foot offsets in radians
        (Vicon's ``StaticPlantFlex`` / ``StaticRotOff``), used when :meth:`calibrate`
        has not been called; default zero.
    hip_centres_pelvis_m
        Known hip centres instead of ``hip_centre`` (e.g. functional ones), shape
        ``(2, 3)`` for (left, right), metres, in the pelvis frame (origin mid-ASIS, X
        anterior, Y left, Z up).
    hip_centre
        ``"davis"`` (Plug-in Gait: Davis et al. 1991, needs leg length),
        ``"harrington"`` (Harrington et al. 2007 from the pelvis's width and depth,
        measured on the markers: no subject measurement) or ``"markers"`` (the trial's
        own ``hip_l`` / ``hip_r`` points, their mean position in the pelvis frame).
    progression
        ``"walk"`` (the walk's own heading) or ``"lab"`` (the lab axis along the walk,
        as Vicon Nexus and pyCGM2 read it), see :mod:`gaitscope.kinematics.progression`.
    lab_axis_tolerance_deg
        With ``progression="walk"``: a heading this close to a lab axis is that axis.

    Attributes
    ----------
    measurements_
        The measurements used, metres (after :meth:`calibrate`).
    measurement_sources_
        The same, each a :class:`~gaitscope.kinematics.measurements.Measurement` with
        its source (after :meth:`calibrate`).
    plantar_flexion_offset_rad_, rotation_offset_rad_
        Static foot offsets per side ``{"l": ..., "r": ...}``, radians (after
        :meth:`calibrate`; Vicon's sign: positive plantar flexion offset when the
        ankle-centre→TOE line points below the heel→toe line).
    progression_
        The :class:`~gaitscope.kinematics.progression.Progression` of the last walk
        :meth:`angles` measured.

    Examples
    --------
    >>> model = PlugInGait(flat_foot=True).calibrate(static)  # doctest: +SKIP
    >>> model.angles(walk)["knee_flexion_l"]  # doctest: +SKIP
    """

    def __init__(self, *, flat_foot: bool = False, marker_diameter_m: float | None = None,
                 measurements: Mapping[str, float] | None = None,
                 foot_offsets_rad: Mapping[str, tuple[float, float]] | None = None,
                 hip_centres_pelvis_m: np.ndarray | None = None, hip_centre: str = "davis",
                 progression: str = "walk", lab_axis_tolerance_deg: float = 3.0) -> None:
        self.flat_foot = flat_foot
        self.marker_diameter_m = marker_diameter_m
        self.measurements = measurements
        self.foot_offsets_rad = foot_offsets_rad
        self.hip_centres_pelvis_m = hip_centres_pelvis_m
        self.hip_centre = hip_centre
        self.progression = progression
        self.lab_axis_tolerance_deg = lab_axis_tolerance_deg

    # -- measurements ----------------------------------------------------------------
    def _gather(self, trial: Trial, walk: Trial | None = None) -> dict[str, Measurement]:
        """Measurements with their sources: given, ``trial``'s (the static when ``walk``
        is given, else the walk), ``walk``'s, then derived on ``trial``'s markers."""
        src = str(trial.meta.get("source", "Trial"))
        given = dict(self.measurements or {})
        if self.marker_diameter_m is not None:
            d = self.marker_diameter_m
            if not (np.isfinite(d) and d >= 0):
                raise InvalidInput(f"must be finite and >= 0, got {d!r}", source="PlugInGait",
                                   field="marker_diameter_m")
        pairs = [("static", trial), ("walk", walk)] if walk is not None else [("walk", trial)]
        known = subject_measurements(given, pairs)
        mo = trial.motion
        m = completed(known, inter_asis=lambda: (
            pm.mean_distance(pm.marker(mo, "LASI", src), pm.marker(mo, "RASI", src)), src))
        if self.marker_diameter_m is not None:
            m["marker_diameter_m"] = Measurement(float(self.marker_diameter_m), "given")
        elif "marker_diameter_m" not in m:
            m["marker_diameter_m"] = Measurement(_VICON_MARKER_DIAMETER_M, "default")
        if self.hip_centre == "harrington" and self.hip_centres_pelvis_m is None:
            origin, pelvis, back = pm.pelvis(mo, src)
            depth = np.einsum("fi,fi->f", origin - back, pelvis[:, :, 0])
            depth = depth[np.isfinite(depth)]
            if depth.size:
                m["pelvis_depth_m"] = Measurement(float(np.mean(depth)), "markers", src)
        return m

    def _measurements(self, trial: Trial) -> dict[str, Measurement]:
        if hasattr(self, "measurement_sources_"):
            return dict(self.measurement_sources_)
        return self._gather(trial)

    def measurements_for(self, walk: Trial) -> dict[str, Measurement]:
        """The measurements :meth:`angles` uses for ``walk``, each with its source (the
        calibrated ones after :meth:`calibrate`, else the given and the walk's own):
        only those its joint centres need (none for a knee between medial and lateral
        markers, for instance)."""
        m = _Used(self._measurements(walk))
        self._segments(walk, m)
        return {k: v for k, v in m.items() if k in m.used}

    # -- segments ----------------------------------------------------------------------
    def _hips(self, mo: Motion, origin: np.ndarray, pelvis: np.ndarray,
              m: Mapping[str, Measurement], src: str) -> np.ndarray:
        """Hip centres ``(2, 3)`` in the pelvis frame (left, right), metres."""
        if self.hip_centres_pelvis_m is not None:
            hips = np.asarray(self.hip_centres_pelvis_m, dtype=float)
            if hips.shape != (2, 3) or not np.isfinite(hips).all():
                raise InvalidInput(f"expected finite (2, 3) metres, got shape {hips.shape}",
                                   source="PlugInGait", field="hip_centres_pelvis_m")
            return hips
        if hasattr(self, "hip_centres_pelvis_m_"):
            return self.hip_centres_pelvis_m_
        return pm.hip_centres(self.hip_centre, mo, origin, pelvis, m, src)

    def _segments(self, trial: Trial, m: Mapping[str, Measurement]) -> dict[str, np.ndarray]:
        """Joint centres ``(frames, 3)`` and segment frames ``(frames, 3, 3)`` of a trial."""
        mo = trial.motion
        src = str(trial.meta.get("source", "Trial"))
        origin, pelvis, _ = pm.pelvis(mo, src)
        out = {"pelvis": pelvis, "pelvis_origin": origin}
        hips = self._hips(mo, origin, pelvis, m, src)

        for i, s in enumerate(_SIDES):
            S = s.upper()
            side = 1.0 if s == "l" else -1.0  # Y points left: lateral for l, medial for r
            hip = origin + np.einsum("fij,j->fi", pelvis, hips[i])
            kne, ank = pm.marker(mo, f"{S}KNE", src), pm.marker(mo, f"{S}ANK", src)
            knee = pm.joint_centre(mo, hip, kne, f"{S}KNM", f"{S}THI", m,
                                   f"knee_width_{s}_m", src)
            ankle = pm.joint_centre(mo, knee, ank, f"{S}MED", f"{S}TIB", m,
                                    f"ankle_width_{s}_m", src)
            thigh = geo.frame_from_yz(side * (kne - knee), hip - knee)
            tibia = geo.frame_from_yz(side * (ank - ankle), knee - ankle)
            toe = pm.marker(mo, f"{S}TOE", src)
            foot_unc = geo.frame_from_xz(toe - ankle, np.cross(toe - ankle, tibia[:, :, 1]))
            out.update({f"hip_{s}": hip, f"knee_{s}": knee, f"ankle_{s}": ankle,
                        f"thigh_{s}": thigh, f"tibia_{s}": tibia, f"foot_unc_{s}": foot_unc,
                        f"toe_{s}": toe})
        return out

    # -- public API --------------------------------------------------------------------
    def calibrate(self, static: Trial, *, walk: Trial | None = None) -> PlugInGait:
        """Measure the static offsets (and missing measurements) on a static trial.

        Parameters
        ----------
        static
            Standing trial with the PiG lower-body markers, ``motion`` in metres.
        walk
            A walking trial of the same session: its subject measurements stand in for
            those the static lacks (Vicon writes both; some exports zero the static's).

        Returns
        -------
        PlugInGait
            ``self``, with ``measurements_``, ``measurement_sources_``,
            ``plantar_flexion_offset_rad_`` and ``rotation_offset_rad_`` set.

        Raises
        ------
        InvalidInput
            A marker (named in ``field``) or a measurement is missing.
        CalibrationError
            No static frame sees every marker one side's foot offsets need.

        Notes
        -----
        The measurements are taken as PiG takes them from the static session
        (:mod:`gaitscope.kinematics.measurements`: given, the static's, the walk's); a
        missing inter-ASIS distance (and, for Harrington hips, the pelvis depth) is
        measured on the static's markers.  They are then used for every walk.
        """
        for attr in ("measurements_", "measurement_sources_", "plantar_flexion_offset_rad_",
                     "rotation_offset_rad_", "hip_centres_pelvis_m_"):
            self.__dict__.pop(attr, None)
        m = self._gather(static, walk)
        seg = self._segments(static, m)
        plantar, rotation = {}, {}
        src = str(static.meta.get("source", "Trial"))
        for s in _SIDES:
            heel, toe = pm.marker(static.motion, f"{s.upper()}HEE", src).copy(), seg[f"toe_{s}"]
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
        if self.hip_centre == "markers" and self.hip_centres_pelvis_m is None:
            origin, pelvis = seg["pelvis_origin"], seg["pelvis"]
            self.hip_centres_pelvis_m_ = self._hips(static.motion, origin, pelvis, m, src)
        self.measurements_ = {k: v.value_m for k, v in m.items()}
        self.measurement_sources_ = m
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
        """The direction of progression's frame, shape ``(3, 3)`` (columns X, Y, Z in
        lab coordinates): :func:`gaitscope.kinematics.progression.progression_frame` of
        the mid-ASIS path, with the pelvis's X axis for a trial that does not travel.

        Raises
        ------
        InvalidInput
            No frame has all the pelvis markers.
        """
        return self._progression(self._segments(walk, self._measurements(walk)), walk).frame

    def _progression(self, seg: Mapping[str, np.ndarray], walk: Trial) -> Progression:
        return progression_frame(seg["pelvis_origin"], seg["pelvis"][:, :, 0],
                                 mode=self.progression,
                                 lab_axis_tolerance_deg=self.lab_axis_tolerance_deg,
                                 source=str(walk.meta.get("source", "Trial")))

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
            progression Y axis minus 90°, as Plug-in Gait reports it.  The direction of
            progression used is kept in :attr:`progression_`.

        Raises
        ------
        InvalidInput
            A marker (named in ``field``) or a measurement is missing.
        """
        seg = self._segments(walk, self._measurements(walk))
        n = walk.motion.n_frames
        self.progression_ = self._progression(seg, walk)
        prog = np.broadcast_to(self.progression_.frame, (n, 3, 3))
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
