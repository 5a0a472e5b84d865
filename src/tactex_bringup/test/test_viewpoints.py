from pathlib import Path

import numpy as np
import pytest

from tactex_bringup.placement import VIEWPOINT_YAWS, object_estimate, start_configuration, viewpoint_parameters
from tactex_sim.objects import resolve_object


def test_every_viewpoint_faces_the_box_from_outside_at_the_start_height():
    center, extents = (0.1, -0.05, 0.25), (0.12, 0.07, 0.05)
    params = viewpoint_parameters(center, extents, 4)
    names = params['viewpoint_joint_names']
    values = np.reshape(params['viewpoint_joint_positions'], (-1, len(names)))
    assert len(values) == 3  # viewpoint 0 is the start itself
    start = start_configuration(center, extents)
    for yaw, row in zip(VIEWPOINT_YAWS[1:], values):
        pose = dict(zip(names, row))
        assert pose['wrist_yaw'] == pytest.approx(yaw) and abs(yaw) < 3.1  # inside the wrist's range
        assert pose['arm_z'] == pytest.approx(start['arm_z'])
        offset = np.array([pose['arm_x'], pose['arm_y']]) - center[:2]
        facing = np.array([np.cos(yaw), np.sin(yaw)])
        assert offset @ facing < 0  # the wrist is on the far side of what the palm faces
        support = abs(facing[0]) * extents[0] / 2 + abs(facing[1]) * extents[1] / 2
        assert -offset @ facing == pytest.approx(support + 0.015)
    assert start['arm_x'] == pytest.approx(center[0] - extents[0] / 2 - 0.015) and start['wrist_yaw'] == 0.0


def test_one_viewpoint_is_the_paper_and_too_many_is_an_error():
    assert viewpoint_parameters((0, 0, 0), (0.1, 0.1, 0.1), 1) == {'viewpoint_joint_names': [''],
                                                                  'viewpoint_joint_positions': [0.0]}
    with pytest.raises(ValueError, match='viewpoints must be between 1 and 4, got 5'):
        viewpoint_parameters((0, 0, 0), (0.1, 0.1, 0.1), 5)


def test_the_object_estimate_is_the_true_box_with_seeded_noise():
    scene = resolve_object('box')
    center, _, extents = scene.bounding_box()
    first, again, other = (object_estimate(scene, seed, 0.01, 0.05, 0.1) for seed in (3, 3, 4))
    np.testing.assert_array_equal(first.center, again.center)
    np.testing.assert_array_equal(first.size, again.size)
    assert not np.allclose(first.center, other.center)
    assert 0.0 < np.linalg.norm(first.center - center) < 0.06  # 1 cm per axis: within 3.5 sigma
    assert np.all(np.abs(first.size / np.asarray(extents) - 1.0) <= 0.5)
    exact = object_estimate(scene, 3, 0.0, 0.0, 0.0)
    np.testing.assert_allclose(exact.center, center)
    np.testing.assert_allclose(exact.size, extents)


@pytest.mark.parametrize('count, field', [(1, {'viewpoints': False}), (4, {})])
def test_one_viewpoint_also_turns_the_field_s_viewpoint_changes_off(count, field):
    from tactex_bringup.orchestrator import _run_parameters, ExploreOptions
    from tactex_bringup.placement import StartPlacement
    scene = resolve_object('box')
    estimate = object_estimate(scene, 1, 0.0, 0.0, 0.0)
    params = _run_parameters(ExploreOptions(object='box', viewpoints=count), scene, Path('bag'), estimate,
                             StartPlacement())
    assert params['/**/field']['ros__parameters'] == field  # with 4 the parameter file's value stands
