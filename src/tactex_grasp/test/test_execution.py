"""Grasp execution geometry and trial outcomes."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
import trimesh

from tactex_grasp.execution import face_reach, GraspTrial, TrialConfig, run_trial, wrist_angles, wrist_pose
from tactex_sim.hand_description import default_urdf_path
from tactex_sim.objects import resolve_object


def test_wrist_pose_puts_the_pinch_on_the_grasp_line(pinch):
    a, b = np.array([0.01, 0.03, 0.26]), np.array([0.01, -0.03, 0.25])
    approach = np.array([0.0, 0.0, -1.0])
    width = 0.08
    position, rotation = wrist_pose(pinch, a, b, approach, width)
    assert np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-9) and np.linalg.det(rotation) == pytest.approx(1)
    thumb, fingers = (position + rotation @ p for p in pinch.tips(width))
    axis = (b - a) / np.linalg.norm(b - a)
    assert np.allclose(0.5 * (thumb + fingers), 0.5 * (a + b), atol=1e-9)
    assert (fingers - thumb) / np.linalg.norm(fingers - thumb) == pytest.approx(axis, abs=1e-9)
    palm = rotation @ pinch.approach
    assert palm @ approach > 0.99 * np.linalg.norm(approach - (approach @ axis) * axis)


def test_wrist_angles_stay_within_the_joint_limits_for_the_same_rotation():
    # A yaw of 3.135 rad: the principal Z-Y-X angles lie past a +-3.1 rad limit, the other set within it.
    rotation = Rotation.from_euler('ZYX', [3.135, 0.4, -0.3]).as_matrix()
    angles = wrist_angles(rotation, [-3.1] * 3, [3.1] * 3)
    assert angles is not None and all(abs(a) <= 3.1 for a in angles)
    np.testing.assert_allclose(Rotation.from_euler('ZYX', angles).as_matrix(), rotation, atol=1e-12)
    assert wrist_angles(np.eye(3), [0.5] * 3, [1.0] * 3) is None  # no angle set reaches it


def test_the_object_s_mass_sits_at_its_solid_s_centre(tmp_path):
    # A box whose mesh origin lies 20 cm from the box, as a mesh's origin can lie outside its solid.
    mesh = trimesh.creation.box(extents=(0.06, 0.04, 0.04))
    mesh.apply_translation((0.2, 0.0, 0.0))
    path = tmp_path / 'offset_box.obj'
    mesh.export(path)
    orientation = Rotation.from_euler('z', 0.5)
    trial = GraspTrial(default_urdf_path(), path, 1.0, (0.0, 0.0, 0.3), orientation.as_quat())
    try:
        centre = [0.0, 0.0, 0.3] + orientation.apply([0.2, 0.0, 0.0])
        np.testing.assert_allclose(trial.object_position(), centre, atol=1e-6)
        # ... and its collision shape where the mesh puts the box: about that centre.
        lower, upper = trial._client.getAABB(trial.object)
        np.testing.assert_allclose(0.5 * (np.array(lower) + upper), centre, atol=2e-3)
    finally:
        trial.close()


def _explored_box(spacing=0.002, holes=40, seed=0):
    """The box's surface as an exploration leaves it: one point per ``spacing`` voxel, and holes of 4 mm."""
    box = resolve_object('box')  # 10 x 7 x 5 cm
    points, _ = trimesh.sample.sample_surface(box.world_mesh(), 60000, seed=seed)
    _, first = np.unique(np.floor(points / spacing), axis=0, return_index=True)
    points = points[np.sort(first)]
    rng = np.random.default_rng(seed)
    centres = points[rng.choice(len(points), holes, replace=False)]
    keep = np.linalg.norm(points[:, None] - centres[None], axis=2).min(axis=1) > 0.004
    return box, points[keep]


def _clear_pose(pinch, box, a, b, approach, open_width, points):
    config = TrialConfig()
    trial = GraspTrial(default_urdf_path(), box.mesh_path, box.scale, box.position, box.orientation, config)
    try:
        return trial._clear_pose(pinch, a, b, approach, open_width, points), config
    finally:
        trial.close()


def test_the_way_in_keeps_the_grasp_points_on_the_explored_faces(pinch):
    box, points = _explored_box()
    centre = np.asarray(box.position)
    a, b = centre - [0.0, 0.035, 0.0], centre + [0.0, 0.035, 0.0]  # the y faces end 5 cm either side along x
    # Coming in along -x, the first clear pose lies past the faces' end (54 mm along them, 4 mm beyond) ...
    (_, _, _, clear), config = _clear_pose(pinch, box, a, b, np.array([-1.0, 0.0, 0.0]), 0.09, points)
    assert not clear
    # ... where the faces' explored points end: the raise may go no further than 3 mm short of it.
    along_x = np.array([1.0, 0.0, 0.0])
    for point in (a, b):
        assert face_reach(points, point, along_x, config.support_radius, config.support_gap) == \
            pytest.approx(0.05, abs=0.002)


def test_the_face_reach_spans_holes_but_not_a_gap_to_another_surface():
    face = np.c_[np.zeros(11), np.zeros(11), np.arange(0.0, 0.0201, 0.002)]  # 0-20 mm, 2 mm apart
    holed = face[(face[:, 2] < 0.007) | (face[:, 2] > 0.009)]                # a hole: a 4 mm step
    beyond = np.c_[np.full(6, 0.004), np.zeros(6), np.arange(0.045, 0.0501, 0.001)]  # another surface, 4 mm off
    up = np.array([0.0, 0.0, 1.0])
    assert face_reach(holed, np.zeros(3), up, 0.005, 0.006) == pytest.approx(0.02)
    assert face_reach(np.vstack([face, beyond]), np.zeros(3), up, 0.005, 0.006) == pytest.approx(0.02)
    assert face_reach(face[5:], np.zeros(3), up, 0.005, 0.006) == 0.0  # the face starts 10 mm away
    assert face_reach(face[:0], np.zeros(3), up, 0.005, 0.006) == 0.0


def test_the_way_in_raises_a_grasp_from_above_along_its_faces_across_the_holes_of_the_point_set(pinch):
    box, points = _explored_box()
    centre = np.asarray(box.position)
    a, b = centre - [0.0, 0.035, 0.0], centre + [0.0, 0.035, 0.0]  # mid-height: the palm would sit on the top
    (raised_a, raised_b, _, clear), config = _clear_pose(pinch, box, a, b, np.array([0.0, 0.0, -1.0]), 0.09, points)
    assert clear
    rise = raised_a[2] - a[2]
    assert 0.0 < rise <= 0.025 - config.raise_support + 0.001 and raised_b[2] == pytest.approx(raised_a[2])


def test_a_grasp_wider_than_the_hand_fails_without_simulating_a_lift(pinch):
    scene = resolve_object('box')
    a, b = np.array([0.0, 0.1, 0.25]), np.array([0.0, -0.1, 0.25])
    result = run_trial(default_urdf_path(), pinch, (scene.mesh_path, scene.scale, scene.position,
                                                    scene.orientation), (a, b, np.array([0.0, 0.0, -1.0])),
                       TrialConfig())
    assert not result.success and 'spread' in result.reason


def _tilted_box_trial(pinch, config):
    """The box tilted 20 degrees about y (its y faces stay vertical), pinched across them from above."""
    scene = resolve_object('box')
    tilted = Rotation.from_euler('y', 20.0, degrees=True) * Rotation.from_quat(scene.orientation)
    a, b = np.array([0.0, 0.035, 0.25]), np.array([0.0, -0.035, 0.25])
    return run_trial(default_urdf_path(), pinch, (scene.mesh_path, scene.scale, scene.position, tilted.as_quat()),
                     (a, b, np.array([0.0, 0.0, -1.0])), config)


def test_an_object_that_cannot_rest_in_its_explored_pose_is_reported_as_tipped_over(pinch):
    result = _tilted_box_trial(pinch, TrialConfig(hold_unrestable=False))
    assert not result.success and not result.held and result.reason.startswith('tipped over')


def test_an_object_that_cannot_rest_in_its_explored_pose_is_held_there_then_released_for_the_lift(pinch):
    result = _tilted_box_trial(pinch, TrialConfig())
    assert result.held and 'fixture' in result.reason
    assert result.lifted > 0.05, result.reason  # it rose with the hand: the fixture let it go


def test_soft_finger_contacts_keep_an_off_centre_pinch_from_swinging_about_its_axis(pinch):
    """The box pinched across its y faces 4 cm off its centre of mass: point contacts make the pinch a hinge."""
    scene = resolve_object('box')
    points = trimesh.sample.sample_surface(scene.world_mesh(), 3000, seed=1)[0]   # stands in for explored points
    a, b = np.array([0.04, 0.035, 0.25]), np.array([0.04, -0.035, 0.25])
    results = {torsion: run_trial(default_urdf_path(), pinch, (scene.mesh_path, scene.scale, scene.position,
                                                               scene.orientation),
                                  (a, b, np.array([0.0, 0.0, -1.0])), TrialConfig(torsional_friction=torsion),
                                  points=points)
               for torsion in (0.0, 0.003)}
    soft, point = results[0.003], results[0.0]
    assert soft.success, soft.reason
    assert soft.swing < 0.5 * point.swing, (np.degrees(soft.swing), np.degrees(point.swing))
