"""Canonical point names, and mappings from the common pose models and marker sets.

Every point in gaitscope is named once, here, in snake_case with a ``_l`` / ``_r``
side suffix (``hip_r``, ``knee_l``, ``asis_r`` …).  Readers map the labels of other
tools onto these names:

- 2D pose models: COCO-17, OpenPose COCO-18, BODY_25 and BODY_25B, MediaPipe Pose (33),
  HALPE_26 (AlphaPose, RTMPose "body with feet") and COCO-133 (COCO-WholeBody: RTMPose /
  MMPose "whole body");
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
- ``neck`` is the base of the neck (BODY_25, COCO-18, HALPE_26 ``Neck``); BODY_25B's
  ``UpperNeck`` (below the skull) is ``upper_neck``; BODY_25B ``HeadTop`` and HALPE_26
  ``head`` (the crown: our reading of their annotation guides) are ``head_top``, not the
  head centre ``head``.
- Hands (COCO-133): ``hand_root_*`` and ``{thumb,index,middle,ring,pinky}_{1..4}_*``
  from the palm out (1 = metacarpo-phalangeal joint, thumb: 1 = carpo-metacarpal),
  except that MediaPipe's ``thumb`` (thumb knuckle 2), ``index`` and ``pinky`` (knuckle
  1) keep their names there; the 68 face points are ``face_0`` … ``face_67``.
- Pose models are named by lower-case keys (``body25b``, ``halpe26``, ``coco133`` …);
  :func:`pose_model_key` also takes the names other tools write (``BODY_25B``,
  ``HALPE_26``, Pose2Sim's ``Body_with_feet``, ``Whole_body``, ``BLAZEPOSE`` …).
"""

from __future__ import annotations

from collections.abc import Iterable

from gaitscope.errors import InvalidInput

__all__ = [
    "JOINTS", "MARKERS", "SEGMENTS", "KEYPOINT_MODELS", "PIG_MARKERS", "PIG_ANGLE_COMPONENTS",
    "ANGLE_NAMES", "POSE_MODEL_TITLES", "keypoint_names", "keypoint_model_for_count",
    "keypoint_models_for_count", "pose_model_key", "canonical_names", "pig_label", "side_of",
    "mirror", "pose_model_labels_to_canonical",
]


def _sided(*bases: str) -> tuple[str, ...]:
    return tuple(f"{b}_{s}" for b in bases for s in ("l", "r"))


_FINGERS = ("thumb", "index", "middle", "ring", "pinky")
# COCO-133's hand points (knuckle k of each finger); MediaPipe's three keep their names
_HAND_POINTS = ("hand_root", *(f"{f}_{k}" for f in _FINGERS for k in range(1, 5)))
_MEDIAPIPE_HAND = {"thumb_2": "thumb", "index_1": "index", "pinky_1": "pinky"}
_FACE_POINTS = tuple(f"face_{k}" for k in range(68))

JOINTS: tuple[str, ...] = (
    "nose", "neck", "upper_neck", "head", "head_top", "mid_shoulder", "mid_hip",
    *_sided("eye", "eye_inner", "eye_outer", "ear", "mouth", "shoulder", "elbow", "wrist",
            "pinky", "index", "thumb", "hip", "knee", "ankle", "heel", "toe", "small_toe"),
    *_sided(*(p for p in _HAND_POINTS if p not in _MEDIAPIPE_HAND)),
    *_FACE_POINTS,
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

_BODY25B = ("Nose", "LEye", "REye", "LEar", "REar", "LShoulder", "RShoulder", "LElbow",
            "RElbow", "LWrist", "RWrist", "LHip", "RHip", "LKnee", "RKnee", "LAnkle", "RAnkle",
            "UpperNeck", "HeadTop", "LBigToe", "LSmallToe", "LHeel", "RBigToe", "RSmallToe",
            "RHeel")
_FEET = ("left_big_toe", "left_small_toe", "left_heel", "right_big_toe", "right_small_toe",
         "right_heel")
_HALPE26 = (*_COCO17, "head", "neck", "hip", "left_big_toe", "right_big_toe",
            "left_small_toe", "right_small_toe", "left_heel", "right_heel")
_COCO_HAND = ("hand_root", *(f"{f}{k}" for f in ("thumb", "forefinger", "middle_finger",
                                                 "ring_finger", "pinky_finger")
                             for k in range(1, 5)))
_COCO133 = (*_COCO17, *_FEET, *(f"face-{k}" for k in range(68)),
            *(f"{side}_{p}" for side in ("left", "right") for p in _COCO_HAND))

_OPENPOSE_BASE = {"Nose": "nose", "Neck": "neck", "MidHip": "mid_hip", "Shoulder": "shoulder",
                  "Elbow": "elbow", "Wrist": "wrist", "Hip": "hip", "Knee": "knee",
                  "Ankle": "ankle", "Eye": "eye", "Ear": "ear", "BigToe": "toe",
                  "SmallToe": "small_toe", "Heel": "heel", "UpperNeck": "upper_neck",
                  "HeadTop": "head_top"}
_COCO_FINGERS = {"thumb": "thumb", "forefinger": "index", "middle_finger": "middle",
                 "ring_finger": "ring", "pinky_finger": "pinky"}
_SNAKE_BASE = {"foot_index": "toe", "big_toe": "toe",
               **{f"{c}{k}": _MEDIAPIPE_HAND.get(f"{f}_{k}", f"{f}_{k}")
                  for c, f in _COCO_FINGERS.items() for k in range(1, 5)}}
_SNAKE_SINGLE = {"head": "head_top", "hip": "mid_hip"}     # HALPE_26's crown and pelvis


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
    if label.startswith("face-"):   # COCO-WholeBody's 68 face points
        return f"face_{label[5:]}"
    return _SNAKE_SINGLE.get(label, label)


KEYPOINT_MODELS: dict[str, dict[str, str]] = {
    "body25": {lab: _openpose_canonical(lab) for lab in _BODY25},
    "body25b": {lab: _openpose_canonical(lab) for lab in _BODY25B},
    "coco18": {lab: _openpose_canonical(lab) for lab in _COCO18},
    "coco17": {lab: _snake_canonical(lab) for lab in _COCO17},
    "mediapipe33": {lab: _snake_canonical(lab) for lab in _MEDIAPIPE33},
    "halpe26": {lab: _snake_canonical(lab) for lab in _HALPE26},
    "coco133": {lab: _snake_canonical(lab) for lab in _COCO133},
}
"""Pose model → {the model's label → canonical name}, in the model's keypoint order.

``body25`` and ``body25b`` have the same count (25) in different orders: read by
count alone one would be taken for the other, every joint misnamed; see
:func:`keypoint_models_for_count`.
"""

POSE_MODEL_TITLES: dict[str, str] = {
    "body25": "BODY_25", "body25b": "BODY_25B", "coco18": "COCO-18", "coco17": "COCO-17",
    "mediapipe33": "MediaPipe-33", "halpe26": "HALPE_26", "coco133": "COCO-133",
}
"""Pose model → the name a user knows it by."""

# other tools' names of the same models (Pose2Sim's, MMPose's), squeezed as pose_model_key does
_ALIASES = {"coco": "coco18", "body": "coco17", "mediapipe": "mediapipe33",
            "blazepose": "mediapipe33", "bodywithfeet": "halpe26", "wholebody": "coco133",
            "wholebodywrist": "coco133", "coco133wrist": "coco133",
            "cocowholebody": "coco133"}


def pose_model_key(model: str) -> str:
    """The key of a pose model in :data:`KEYPOINT_MODELS`, from any spelling of its name
    (``"BODY_25B"``, ``"halpe-26"``, Pose2Sim's ``"Body_with_feet"`` …).

    Raises
    ------
    InvalidInput
        An unknown name (``field="model"``), listing the known ones.
    """
    key = str(model).lower().replace("-", "").replace("_", "").replace(" ", "")
    key = _ALIASES.get(key, key)
    if key not in KEYPOINT_MODELS:
        known = ", ".join(POSE_MODEL_TITLES[k] for k in KEYPOINT_MODELS)
        raise InvalidInput(f"unknown pose model {model!r}; known: {known}",
                           source="skeleton", field="model")
    return key


def keypoint_names(model: str) -> tuple[str, ...]:
    """Canonical names of a pose model's keypoints, in the model's order.

    Parameters
    ----------
    model
        ``"body25"``, ``"body25b"``, ``"coco18"``, ``"coco17"``, ``"mediapipe33"``,
        ``"halpe26"``, ``"coco133"`` (or another spelling, :func:`pose_model_key`).
    """
    return tuple(KEYPOINT_MODELS[pose_model_key(model)].values())


def keypoint_models_for_count(n: int) -> tuple[str, ...]:
    """Every pose model with ``n`` keypoints (25 → body25, body25b; none: empty)."""
    return tuple(name for name, labels in KEYPOINT_MODELS.items() if len(labels) == n)


def keypoint_model_for_count(n: int) -> str:
    """The one pose model with ``n`` keypoints (18 → coco18, 26 → halpe26 …).

    Raises
    ------
    InvalidInput
        When no model has ``n`` keypoints, or several do (25: BODY_25 and BODY_25B):
        never a guess between them (:func:`gaitscope.io.openpose.openpose_pose_model`
        tells them apart by anatomy).
    """
    models = keypoint_models_for_count(n)
    if len(models) > 1:
        raise InvalidInput(f"{n} keypoints could be "
                           f"{' or '.join(POSE_MODEL_TITLES[m] for m in models)}; "
                           "say which pose model it is", source="skeleton", field="model")
    if not models:
        known = ", ".join(f"{POSE_MODEL_TITLES[k]}={len(v)}" for k, v in KEYPOINT_MODELS.items())
        raise InvalidInput(f"no known pose model has {n} keypoints (known: {known})",
                           source="skeleton", field="model")
    return models[0]


def canonical_names(labels: Iterable[str], scheme: str = "pig") -> tuple[str, ...]:
    """Map labels of ``scheme`` (``"pig"`` or a pose model) to canonical names.

    Labels the scheme does not know are kept as they are, so a file's extra markers
    survive.  A ``Subject:`` prefix (Vicon Nexus) is ignored.
    """
    if scheme == "pig":
        table = PIG_MARKERS
    else:
        try:
            table = KEYPOINT_MODELS[pose_model_key(scheme)]
        except InvalidInput:
            raise InvalidInput(f"unknown naming scheme {scheme!r}", source="skeleton",
                               field="scheme") from None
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
    # a label that is itself another point's canonical name (HALPE_26 "head", the crown)
    # is left alone: gaitscope's own files use it
    table = {label.lower(): name for model in KEYPOINT_MODELS.values()
             for label, name in model.items()
             if label.lower() == name or label.lower() not in JOINTS}
    labels = tuple(labels)
    renamed = tuple(table.get(n.lower(), n) for n in labels)
    return labels if len(set(renamed)) != len(renamed) else renamed
