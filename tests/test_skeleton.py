"""Canonical names and the mappings from pose models and Plug-in Gait."""

import pytest

from gaitscope import skeleton
from gaitscope.errors import InvalidInput


@pytest.mark.parametrize("model,count", [("body25", 25), ("body25b", 25), ("coco18", 18),
                                         ("coco17", 17), ("mediapipe33", 33), ("halpe26", 26),
                                         ("coco133", 133)])
def test_every_model_maps_to_unique_known_joints(model, count):
    names = skeleton.keypoint_names(model)
    assert len(names) == count
    assert len(set(names)) == count
    assert set(names) <= set(skeleton.JOINTS)
    assert model in skeleton.keypoint_models_for_count(count)
    if count != 25:
        assert skeleton.keypoint_model_for_count(count) == model


def test_a_shared_count_is_never_guessed():
    assert skeleton.keypoint_models_for_count(25) == ("body25", "body25b")
    with pytest.raises(InvalidInput, match="25 keypoints could be BODY_25 or BODY_25B"):
        skeleton.keypoint_model_for_count(25)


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
    # OpenPose BODY_25B (openpose_train experimental models): 0 Nose, 5 LShoulder,
    # 11 LHip, 16 RAnkle, 17 UpperNeck, 18 HeadTop, 19 LBigToe, 24 RHeel
    b = skeleton.keypoint_names("body25b")
    assert (b[0], b[5], b[11], b[16], b[17], b[18], b[19], b[24]) == (
        "nose", "shoulder_l", "hip_l", "ankle_r", "upper_neck", "head_top", "toe_l", "heel_r")
    # HALPE_26 (AlphaPose): COCO-17 first, then 17 head, 18 neck, 19 hip, 20 LBigToe,
    # 21 RBigToe, 22 LSmallToe, 23 RSmallToe, 24 LHeel, 25 RHeel
    h = skeleton.keypoint_names("halpe26")
    assert h[:17] == coco
    assert h[17:] == ("head_top", "neck", "mid_hip", "toe_l", "toe_r", "small_toe_l",
                      "small_toe_r", "heel_l", "heel_r")
    # COCO-WholeBody (133): COCO-17, 17–22 feet (left big toe, small toe, heel, then
    # right), 23–90 face, 91–111 left hand (root, thumb 1–4, fore-, middle, ring, pinky
    # fingers 1–4), 112–132 right hand
    w = skeleton.keypoint_names("coco133")
    assert w[:17] == coco
    assert w[17:23] == ("toe_l", "small_toe_l", "heel_l", "toe_r", "small_toe_r", "heel_r")
    assert (w[23], w[90], w[91], w[93], w[96], w[108], w[112], w[132]) == (
        "face_0", "face_67", "hand_root_l", "thumb_l", "index_l", "pinky_l", "hand_root_r",
        "pinky_4_r")
    # MediaPipe's thumb (knuckle 2), index and pinky (knuckle 1) are the same points
    assert {"thumb_l", "index_l", "pinky_l"} <= set(mp)


@pytest.mark.parametrize("spelling,key", [("BODY_25B", "body25b"), ("Body_with_feet", "halpe26"),
                                          ("HALPE_26", "halpe26"), ("WHOLE_BODY", "coco133"),
                                          ("COCO_133", "coco133"), ("BLAZEPOSE", "mediapipe33"),
                                          ("COCO", "coco18"), ("coco-17", "coco17")])
def test_other_tools_names_of_the_models(spelling, key):
    assert skeleton.pose_model_key(spelling) == key


def test_pose2sim_halpe_labels_in_a_trc_are_renamed_but_gaitscopes_head_is_kept():
    # Pose2Sim writes HALPE_26 TRC columns Hip, Neck, Head (the crown); gaitscope's own
    # files write the head centre as "head", which must not become the crown
    assert skeleton.pose_model_labels_to_canonical(["Hip", "RKnee", "left_big_toe"]) == (
        "mid_hip", "knee_r", "toe_l")
    assert skeleton.pose_model_labels_to_canonical(["head", "knee_r"]) == ("head", "knee_r")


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
