"""Canonical names and the mappings from pose models and Plug-in Gait."""

import pytest

from gaitscope import skeleton
from gaitscope.errors import InvalidInput


@pytest.mark.parametrize("model,count", [("body25", 25), ("coco18", 18), ("coco17", 17),
                                         ("mediapipe33", 33)])
def test_every_model_maps_to_unique_known_joints(model, count):
    names = skeleton.keypoint_names(model)
    assert len(names) == count
    assert len(set(names)) == count
    assert set(names) <= set(skeleton.JOINTS)
    assert skeleton.keypoint_model_for_count(count) == model


def test_model_orders_match_the_published_layouts():
    body25 = skeleton.keypoint_names("body25")
    # OpenPose BODY_25: 8 = MidHip, 11 = RAnkle, 19 = LBigToe, 24 = RHeel
    assert (body25[8], body25[11], body25[19], body25[24]) == ("mid_hip", "ankle_r", "toe_l",
                                                                "heel_r")
    mp = skeleton.keypoint_names("mediapipe33")
    # MediaPipe Pose: 23 = left_hip, 28 = right_ankle, 31 = left_foot_index
    assert (mp[23], mp[28], mp[31]) == ("hip_l", "ankle_r", "toe_l")
    coco = skeleton.keypoint_names("coco17")
    assert (coco[0], coco[5], coco[16]) == ("nose", "shoulder_l", "ankle_r")


def test_pig_markers_round_trip_and_prefixes():
    labels = ["RASI", "LKNE", "RANK", "RHEE", "LTOE", "SACR", "Subject1:LPSI", "CustomMarker"]
    names = skeleton.canonical_names(labels)
    assert names == ("asis_r", "knee_lat_l", "ankle_lat_r", "heel_r", "toe_l", "sacrum",
                     "psis_l", "CustomMarker")
    assert [skeleton.pig_label(n) for n in names[:6]] == labels[:6]
    assert len(set(skeleton.PIG_MARKERS.values())) == len(skeleton.PIG_MARKERS)


def test_pig_angle_components_and_sides():
    assert skeleton.PIG_ANGLE_COMPONENTS["LKneeAngles"] == ("knee_flexion_l", "knee_adduction_l",
                                                            "knee_rotation_l")
    assert skeleton.PIG_ANGLE_COMPONENTS["RFootProgressAngles"][2] == "foot_progression_r"
    assert len(set(skeleton.ANGLE_NAMES)) == len(skeleton.ANGLE_NAMES) == 72
    assert skeleton.side_of("hip_l") == "L" and skeleton.side_of("sacrum") == ""
    assert skeleton.mirror("knee_lat_r") == "knee_lat_l"


def test_segments_name_existing_joints():
    for prox, dist in skeleton.SEGMENTS.values():
        assert prox in skeleton.JOINTS and dist in skeleton.JOINTS


def test_unknown_model_is_invalid_input():
    with pytest.raises(InvalidInput, match="unknown pose model"):
        skeleton.keypoint_names("body99")
    with pytest.raises(InvalidInput, match="no known pose model has 7"):
        skeleton.keypoint_model_for_count(7)
