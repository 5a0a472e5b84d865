"""Pinch postures and the thresholds derived from the hand URDF."""

import numpy as np
import pytest

from tactex_grasp.hand_model import default_parameters, sphere_radii
from tactex_sim.hand_description import default_urdf_path


def test_tip_radii_come_from_the_urdf():
    radii = sphere_radii(default_urdf_path())
    assert radii['index_tip_sensor'] == pytest.approx(0.009)
    assert radii['thumb_tip_sensor'] == pytest.approx(0.010)


def test_pinch_postures_reach_their_widths_across_the_approach(pinch):
    assert pinch.max_width > 0.06
    assert np.all(np.diff(pinch.widths) > 0)
    for width in pinch.widths:
        thumb, fingers = pinch.tips(width)
        gap = fingers - thumb
        assert np.linalg.norm(gap) - 0.019 == pytest.approx(width, abs=0.0021)
        assert abs(gap @ pinch.approach) < 0.01 * np.linalg.norm(gap) + 1e-3
    posture = pinch.posture(pinch.max_width * 2)
    assert posture == pinch.posture(pinch.max_width)


def test_default_parameters_follow_the_hand(pinch):
    params = default_parameters(default_urdf_path(), pinch)
    # Every width the face-distance filter accepts is a pinch the hand can make: the tips' centres a tip radius
    # off each face, within the widths the pinch postures were solved for.
    assert pinch.widths[0] <= params.min_width < params.max_width <= pinch.max_width - 2 * pinch.tip_radius + 1e-12
    # A face takes at least a fingertip's patch.
    assert params.min_face_area >= pinch.tip_radius ** 2 - 1e-15
