"""Seed 000 spatial fusion (eqs. 2–6) against the twin's exact camera geometry."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.errors import InvalidInput
from gaitscope.sim import walkway as ww
from gaitscope.tactile import spatial as sp

P = 0.027


@pytest.fixture(params=[("R", 2.33), ("L", 1.85)])
def rig(request):
    side, dist = request.param
    walkway = ww.Walkway(centre_m=(2.2, 0.0))
    cam = ww.walkway_camera(walkway, distance_m=dist, side=side)
    corners = sp.image_coordinates(cam, ww.frame_corner_pixels(cam, walkway), focal_m=P)
    return walkway, cam, corners, side, dist


def test_eq2_holds_for_the_adjusted_camera(rig):
    _, _, corners, _, _ = rig
    assert sp.eq2_deviation(corners) < 1e-12


def test_eq2_deviation_reports_a_misaligned_camera():
    walkway = ww.Walkway()
    cam = ww.walkway_camera(walkway, misalignment_deg=1.0, rng=np.random.default_rng(3))
    corners = sp.image_coordinates(cam, ww.frame_corner_pixels(cam, walkway), focal_m=P)
    assert sp.eq2_deviation(corners) > 1e-3


def test_gammas_are_the_distance_ratios(rig):
    # level camera square to the walkway: |Z_b| = distance, |Z_a| = distance + W
    walkway, _, corners, _, dist = rig
    ga, gb, gc = sp.frame_gammas(corners, length_m=walkway.frame_length_m)
    assert gb == gc
    assert gb == pytest.approx(dist / P, rel=1e-9)
    assert ga == pytest.approx((dist + walkway.frame_width_m) / P, rel=1e-9)


def test_eq6_maps_walkway_points_to_the_true_camera_coordinates(rig):
    walkway, cam, corners, side, _ = rig
    g = sp.frame_gammas(corners)
    rng = np.random.default_rng(0)
    xy_paper = rng.uniform([0, 0], [walkway.frame_length_m, walkway.frame_width_m], (50, 2))
    # O2 origin is corner b: from the left the walkway's labels turn by 180°
    xy_walkway = xy_paper if side == "R" else np.array(
        [walkway.frame_length_m, walkway.frame_width_m]) - xy_paper
    truth = sp.lab_to_o1(cam, walkway.to_lab(xy_walkway))
    got = sp.walkway_to_camera(xy_paper, corners, g, focal_m=P)
    np.testing.assert_allclose(got, truth, atol=1e-9)
    assert (got[:, 2] < 0).all()
    ij = xy_paper[:, ::-1] / walkway.pitch_m
    np.testing.assert_allclose(sp.sensor_to_camera(ij, corners, g, focal_m=P), truth,
                               atol=1e-9)


def test_o1_round_trip(rig):
    _, cam, _, _, _ = rig
    pts = np.random.default_rng(1).normal(size=(10, 3))
    np.testing.assert_allclose(sp.o1_to_lab(cam, sp.lab_to_o1(cam, pts)), pts, atol=1e-12)


def test_invalid_inputs_raise(rig):
    _, cam, corners, _, _ = rig
    with pytest.raises(InvalidInput):
        sp.frame_gammas(corners[:3])
    with pytest.raises(InvalidInput):
        sp.frame_gammas(corners[[0, 2, 1, 3]])  # x_b' < x_c'
    with pytest.raises(InvalidInput):
        sp.eq2_deviation(np.array([[0.0, 1.0], [1, 1], [1, 1], [1, 1]]))
    with pytest.raises(InvalidInput):
        sp.image_coordinates(cam, np.zeros((3, 3)), focal_m=P)
    with pytest.raises(InvalidInput):
        sp.image_coordinates(cam, np.zeros((3, 2)), focal_m=-1.0)
    with pytest.raises(InvalidInput):
        sp.walkway_to_camera(np.zeros((2, 2)), corners, np.ones(2), focal_m=P)
