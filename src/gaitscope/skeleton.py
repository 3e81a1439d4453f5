"""Canonical point names, and mappings from the common pose models and marker sets.

Every point in gaitscope is named once, here, in snake_case with a ``_l`` / ``_r``
side suffix (``hip_r``, ``knee_l``, ``asis_r`` …).  Readers map the labels of other
tools onto these names:

- 2D pose models: COCO-17, OpenPose COCO-18 and BODY_25, MediaPipe Pose (33);
- Vicon Plug-in Gait marker labels (``RASI``, ``LKNE``, ``RANK``, ``RHEE``, ``RTOE`` …)
  and its model outputs (``LKneeAngles`` …).

Conventions that matter downstream:

- ``hip_*``, ``knee_*``, ``ankle_*`` are joint *centres* (or a detector's estimate of
  them); markers on the skin have their own names (``knee_lat_r`` for PiG ``RKNE``).
- ``toe_*`` is the distal end of the foot: the PiG ``TOE`` marker (2nd metatarsal
  head), BODY_25 ``BigToe`` or MediaPipe ``foot_index``; seed 000 calls the
  second-phalanx end of the foot joint M.
- ``mid_hip`` and ``mid_shoulder`` are seed 000's H_C and S_C (centres of the hips and
  of the shoulders).
"""

from __future__ import annotations

from collections.abc import Iterable

from gaitscope.errors import InvalidInput

__all__ = [
    "JOINTS", "MARKERS", "SEGMENTS", "KEYPOINT_MODELS", "PIG_MARKERS", "PIG_ANGLE_COMPONENTS",
    "ANGLE_NAMES", "keypoint_names", "keypoint_model_for_count", "canonical_names",
    "pig_label", "side_of", "mirror", "pose_model_labels_to_canonical",
]


def _sided(*bases: str) -> tuple[str, ...]:
    return tuple(f"{b}_{s}" for b in bases for s in ("l", "r"))


JOINTS: tuple[str, ...] = (
    "nose", "neck", "head", "mid_shoulder", "mid_hip",
    *_sided("eye", "eye_inner", "eye_outer", "ear", "mouth", "shoulder", "elbow", "wrist",
            "pinky", "index", "thumb", "hip", "knee", "ankle", "heel", "toe", "small_toe"),
)
"""Anatomical landmarks and joint centres (2D keypoints and 3D skeletons)."""

# PiG label stem → canonical marker base; the side comes from the L/R prefix.
_PIG_SIDED = {
    "ASI": "asis", "PSI": "psis", "THI": "thigh_wand", "KNE": "knee_lat", "KNM": "knee_med",
    "TIB": "tibia_wand", "ANK": "ankle_lat", "MED": "ankle_med", "HEE": "heel", "TOE": "toe",
    "FHD": "head_front", "BHD": "head_back", "SHO": "acromion", "UPA": "upper_arm_wand",
    "ELB": "elbow_lat", "FRM": "forearm_wand", "WRA": "wrist_radial", "WRB": "wrist_ulnar",
    "FIN": "finger",
}
_PIG_SINGLE = {"SACR": "sacrum", "C7": "c7", "T10": "t10", "CLAV": "clavicle", "STRN": "sternum",
               "RBAK": "back_r"}

PIG_MARKERS: dict[str, str] = {
    **{f"{side.upper()}{stem}": f"{base}_{side}" for stem, base in _PIG_SIDED.items()
       for side in ("l", "r")},
    **_PIG_SINGLE,
}
"""Plug-in Gait marker label → canonical marker name (``RASI`` → ``asis_r``)."""

MARKERS: tuple[str, ...] = tuple(PIG_MARKERS.values())
"""Canonical skin-marker names."""

SEGMENTS: dict[str, tuple[str, str]] = {
    **{f"thigh_{s}": (f"hip_{s}", f"knee_{s}") for s in "lr"},
    **{f"shank_{s}": (f"knee_{s}", f"ankle_{s}") for s in "lr"},
    **{f"foot_{s}": (f"heel_{s}", f"toe_{s}") for s in "lr"},
    **{f"upper_arm_{s}": (f"shoulder_{s}", f"elbow_{s}") for s in "lr"},
    **{f"forearm_{s}": (f"elbow_{s}", f"wrist_{s}") for s in "lr"},
    "pelvis_width": ("hip_l", "hip_r"),
    "shoulder_width": ("shoulder_l", "shoulder_r"),
    "trunk": ("mid_hip", "mid_shoulder"),
}
"""Segment name → (proximal, distal) joint whose distance is the segment length."""

# --- 2D pose models: labels in the model's own order, with their canonical names ----
_BODY25 = ("Nose", "Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist",
           "MidHip", "RHip", "RKnee", "RAnkle", "LHip", "LKnee", "LAnkle", "REye", "LEye",
           "REar", "LEar", "LBigToe", "LSmallToe", "LHeel", "RBigToe", "RSmallToe", "RHeel")
_COCO18 = ("Nose", "Neck", "RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist",
           "RHip", "RKnee", "RAnkle", "LHip", "LKnee", "LAnkle", "REye", "LEye", "REar", "LEar")
_COCO17 = ("nose", "left_eye", "right_eye", "left_ear", "right_ear", "left_shoulder",
           "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist",
           "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle")
_MEDIAPIPE33 = ("nose", "left_eye_inner", "left_eye", "left_eye_outer", "right_eye_inner",
                "right_eye", "right_eye_outer", "left_ear", "right_ear", "mouth_left",
                "mouth_right", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
                "left_wrist", "right_wrist", "left_pinky", "right_pinky", "left_index",
                "right_index", "left_thumb", "right_thumb", "left_hip", "right_hip",
                "left_knee", "right_knee", "left_ankle", "right_ankle", "left_heel",
                "right_heel", "left_foot_index", "right_foot_index")

_OPENPOSE_BASE = {"Nose": "nose", "Neck": "neck", "MidHip": "mid_hip", "Shoulder": "shoulder",
                  "Elbow": "elbow", "Wrist": "wrist", "Hip": "hip", "Knee": "knee",
                  "Ankle": "ankle", "Eye": "eye", "Ear": "ear", "BigToe": "toe",
                  "SmallToe": "small_toe", "Heel": "heel"}
_SNAKE_BASE = {"foot_index": "toe"}


def _openpose_canonical(label: str) -> str:
    if label in _OPENPOSE_BASE:
        return _OPENPOSE_BASE[label]
    side, base = label[0].lower(), label[1:]
    return f"{_OPENPOSE_BASE[base]}_{side}"


def _snake_canonical(label: str) -> str:
    for prefix, side in (("left_", "l"), ("right_", "r")):
        if label.startswith(prefix):
            base = label[len(prefix):]
            return f"{_SNAKE_BASE.get(base, base)}_{side}"
    if label.startswith("mouth_"):  # MediaPipe writes mouth_left / mouth_right
        return f"mouth_{label[6]}"
    return label


KEYPOINT_MODELS: dict[str, dict[str, str]] = {
    "body25": {lab: _openpose_canonical(lab) for lab in _BODY25},
    "coco18": {lab: _openpose_canonical(lab) for lab in _COCO18},
    "coco17": {lab: _snake_canonical(lab) for lab in _COCO17},
    "mediapipe33": {lab: _snake_canonical(lab) for lab in _MEDIAPIPE33},
}
"""Pose model → {the model's label → canonical name}, in the model's keypoint order."""


def keypoint_names(model: str) -> tuple[str, ...]:
    """Canonical names of a pose model's keypoints, in the model's order.

    Parameters
    ----------
    model
        ``"body25"``, ``"coco18"``, ``"coco17"`` or ``"mediapipe33"``.
    """
    key = model.lower().replace("-", "").replace("_", "")
    if key not in KEYPOINT_MODELS:
        raise InvalidInput(f"unknown pose model {model!r}; known: {', '.join(KEYPOINT_MODELS)}",
                           source="skeleton", field="model")
    return tuple(KEYPOINT_MODELS[key].values())


def keypoint_model_for_count(n: int) -> str:
    """The pose model with ``n`` keypoints (25 → body25, 18 → coco18 …)."""
    for name, labels in KEYPOINT_MODELS.items():
        if len(labels) == n:
            return name
    raise InvalidInput(f"no known pose model has {n} keypoints "
                       f"(known: {', '.join(f'{k}={len(v)}' for k, v in KEYPOINT_MODELS.items())})",
                       source="skeleton", field="model")


def canonical_names(labels: Iterable[str], scheme: str = "pig") -> tuple[str, ...]:
    """Map labels of ``scheme`` (``"pig"`` or a pose model) to canonical names.

    Labels the scheme does not know are kept as they are, so a file's extra markers
    survive.  A ``Subject:`` prefix (Vicon Nexus) is ignored.
    """
    table = PIG_MARKERS if scheme == "pig" else KEYPOINT_MODELS.get(scheme.lower())
    if table is None:
        raise InvalidInput(f"unknown naming scheme {scheme!r}", source="skeleton", field="scheme")
    return tuple(table.get(lab.rsplit(":", 1)[-1], lab) for lab in labels)


_PIG_FROM_CANONICAL = {v: k for k, v in PIG_MARKERS.items()}


def pig_label(name: str) -> str:
    """The Plug-in Gait label of a canonical marker name (unknown names unchanged)."""
    return _PIG_FROM_CANONICAL.get(name, name)


# --- Plug-in Gait model outputs ------------------------------------------------------
_PIG_ANGLE_AXES = {
    "Pelvis": ("pelvis_tilt", "pelvis_obliquity", "pelvis_rotation"),
    "Hip": ("hip_flexion", "hip_adduction", "hip_rotation"),
    "Knee": ("knee_flexion", "knee_adduction", "knee_rotation"),
    "Ankle": ("ankle_dorsiflexion", "ankle_inversion", "ankle_rotation"),
    "FootProgress": ("foot_tilt", "foot_obliquity", "foot_progression"),
    "Thorax": ("thorax_tilt", "thorax_obliquity", "thorax_rotation"),
    "Spine": ("spine_flexion", "spine_lateral", "spine_rotation"),
    "Neck": ("neck_flexion", "neck_lateral", "neck_rotation"),
    "Head": ("head_tilt", "head_obliquity", "head_rotation"),
    "Shoulder": ("shoulder_flexion", "shoulder_abduction", "shoulder_rotation"),
    "Elbow": ("elbow_flexion", "elbow_y", "elbow_z"),
    "Wrist": ("wrist_flexion", "wrist_ulnar_deviation", "wrist_rotation"),
}

PIG_ANGLE_COMPONENTS: dict[str, tuple[str, str, str]] = {
    f"{side.upper()}{joint}Angles": tuple(f"{axis}_{side}" for axis in axes)  # type: ignore[misc]
    for joint, axes in _PIG_ANGLE_AXES.items() for side in ("l", "r")
}
"""PiG angle output label → canonical names of its X, Y, Z components, in degrees.

X is sagittal, Y frontal, Z transverse, in PiG's clinical sign conventions
(``LKneeAngles`` → ``knee_flexion_l``, ``knee_adduction_l``, ``knee_rotation_l``).
Pelvis, thorax, head, spine and neck angles are reported per side by PiG (the right
side is (X, −Y, −Z) of the left), so they keep the side suffix.
"""

ANGLE_NAMES: tuple[str, ...] = tuple(n for comps in PIG_ANGLE_COMPONENTS.values() for n in comps)
"""Every canonical angle name."""


# --- sides ---------------------------------------------------------------------------
def side_of(name: str) -> str:
    """``"L"``, ``"R"`` or ``""`` from a canonical name's suffix."""
    if name.endswith("_l"):
        return "L"
    if name.endswith("_r"):
        return "R"
    return ""


def mirror(name: str) -> str:
    """The same point on the other side (``hip_l`` ↔ ``hip_r``); unsided names unchanged."""
    if name.endswith("_l"):
        return name[:-2] + "_r"
    if name.endswith("_r"):
        return name[:-2] + "_l"
    return name


def pose_model_labels_to_canonical(labels: Iterable[str]) -> tuple[str, ...]:
    """``labels`` with pose-model joint labels (BODY_25, COCO, MediaPipe: ``RHip``,
    ``LHeel``, ``midHip`` … as OpenPose and OpenCap write them, any case) turned into
    canonical names; the labels as they are when none is a pose model's, or when
    renaming would give two points one name."""
    table = {label.lower(): name for model in KEYPOINT_MODELS.values()
             for label, name in model.items()}
    labels = tuple(labels)
    renamed = tuple(table.get(n.lower(), n) for n in labels)
    return labels if len(set(renamed)) != len(renamed) else renamed
