"""The direction of progression: the walk's own heading, the lab axis, a treadmill."""

from __future__ import annotations

import numpy as np
import pytest

from gaitscope.errors import InvalidInput
from gaitscope.kinematics.progression import progression_frame


def _walk(heading_deg: float, length_m: float = 4.0, n: int = 400) -> np.ndarray:
    """A pelvis path ``(n, 3)`` along ``heading_deg`` with a ±3 cm side-to-side sway
    (two strides' worth of cycles per metre)."""
    h = np.radians(heading_deg)
    s = np.linspace(0.0, length_m, n)
    sway = 0.03 * np.sin(2 * np.pi * s / 1.3 * 2)
    fwd, left = np.array([np.cos(h), np.sin(h)]), np.array([-np.sin(h), np.cos(h)])
    xy = s[:, None] * fwd + sway[:, None] * left
    return np.column_stack([xy, np.full(n, 0.95)])


def _anterior(heading_deg: float, n: int = 400) -> np.ndarray:
    h = np.radians(heading_deg)
    return np.tile([np.cos(h), np.sin(h), 0.0], (n, 1))


def test_a_diagonal_walk_is_read_in_its_own_heading():
    p = progression_frame(_walk(34.0), _anterior(34.0))
    assert p.method == "heading"
    assert p.heading_deg == pytest.approx(34.0, abs=0.2)      # the sway does not tilt it
    x, y, z = p.frame.T
    np.testing.assert_allclose(z, [0, 0, 1])
    np.testing.assert_allclose(np.cross(z, x), y, atol=1e-12)  # Y to the walker's left
    assert p.travel_m == pytest.approx(4.0, abs=0.01)


def test_direction_travelled_gives_the_sign():
    back = _walk(34.0)[::-1]                                   # the same line, walked back
    assert progression_frame(back, _anterior(214.0)).heading_deg == \
        pytest.approx(-146.0, abs=0.2)


@pytest.mark.parametrize(("heading", "axis"), [(1.5, 0.0), (-2.9, 0.0), (91.0, 90.0),
                                               (179.0, 180.0)])
def test_near_a_lab_axis_is_that_axis(heading, axis):
    p = progression_frame(_walk(heading), _anterior(heading))
    assert p.method == "lab_axis"
    assert abs((p.heading_deg - axis + 180) % 360 - 180) < 1e-9


def test_lab_mode_is_vicons_axis_whatever_the_heading():
    p = progression_frame(_walk(34.0), _anterior(34.0), mode="lab")
    assert p.method == "lab_axis" and p.heading_deg == pytest.approx(0.0)
    p = progression_frame(_walk(56.0), _anterior(56.0), mode="lab")
    assert p.heading_deg == pytest.approx(90.0)


def test_a_treadmill_takes_the_lab_axis_the_pelvis_faces():
    still = np.tile([0.6, 1.0, 0.95], (300, 1)) + 0.01 * np.sin(np.arange(300) / 9)[:, None]
    p = progression_frame(still, _anterior(100.0, 300))
    assert p.method == "facing" and p.heading_deg == pytest.approx(90.0)
    assert p.travel_m < 0.5


def test_unseen_pelvis_and_unknown_mode_are_refused():
    with pytest.raises(InvalidInput) as e:
        progression_frame(np.full((10, 3), np.nan), np.full((10, 3), np.nan), source="w.c3d")
    assert e.value.field == "pelvis"
    with pytest.raises(InvalidInput) as e:
        progression_frame(_walk(0.0), _anterior(0.0), mode="north")
    assert e.value.field == "progression"
