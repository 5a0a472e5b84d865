import numpy as np

from tactex_vmc.vmc import VmcConfig, joint_velocities


def test_redundant_joints_realise_the_target_without_overshoot():
    # Two prismatic joints both move the single RCP along x: each answers fully, then the global
    # least-squares factor halves them so the RCP moves exactly at the target speed.
    jacobians = np.array([[[1.0, 1.0], [0.0, 0.0], [0.0, 0.0]]])
    qdot = joint_velocities(jacobians, [[0.1, 0, 0]], np.zeros(2), -np.ones(2), np.ones(2), np.ones(2))
    np.testing.assert_allclose(jacobians[0] @ qdot, [0.1, 0, 0])


def test_lever_arm_does_not_change_the_realised_speed():
    for lever in (0.02, 0.2):
        jacobians = np.array([[[0.0], [lever], [0.0]]])  # revolute joint, RCP at distance `lever`
        qdot = joint_velocities(jacobians, [[0, 0.05, 0]], np.zeros(1), -np.ones(1) * 3, np.ones(1) * 3,
                                np.ones(1) * 100)
        np.testing.assert_allclose(jacobians[0] @ qdot, [0, 0.05, 0])


def test_joints_stop_at_limits_and_speed_limits_hold():
    jacobians = np.array([[[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]])
    q = np.array([0.99, 0.0])
    qdot = joint_velocities(jacobians, [[1.0, 5.0, 0]], q, -np.ones(2), np.ones(2), np.array([1.0, 0.5]),
                            VmcConfig(limit_margin=0.02))
    assert qdot[0] == 0.0  # would leave the range
    assert abs(qdot[1]) <= 0.5 + 1e-12


def test_opposite_targets_cancel_on_a_shared_joint():
    jacobians = np.array([[[1.0], [0], [0]], [[1.0], [0], [0]]])
    qdot = joint_velocities(jacobians, [[0.1, 0, 0], [-0.1, 0, 0]], np.zeros(1), -np.ones(1), np.ones(1), np.ones(1))
    np.testing.assert_allclose(qdot, [0.0], atol=1e-12)


def test_homing_moves_toward_home_within_speed_limits():
    from tactex_vmc.vmc import homing_velocities
    qdot = homing_velocities(np.array([0.0, 1.0]), np.array([1.0, 0.9]), np.array([0.5, 0.5]), gain=2.0)
    np.testing.assert_allclose(qdot, [0.5, -0.2])


def test_viewpoints_override_their_joints_and_wrap_around():
    import pytest
    from tactex_vmc.vmc import viewpoint_configuration, viewpoint_overrides
    names = ['arm_x', 'arm_y', 'finger']
    overrides = viewpoint_overrides(names, ['arm_x', 'arm_y'], [1.0, 2.0, 3.0, 4.0])
    initial = np.array([0.1, 0.2, 0.3])
    np.testing.assert_allclose(viewpoint_configuration(initial, overrides, 0), initial)
    np.testing.assert_allclose(viewpoint_configuration(initial, overrides, 1), [1.0, 2.0, 0.3])
    np.testing.assert_allclose(viewpoint_configuration(initial, overrides, 2), [3.0, 4.0, 0.3])
    np.testing.assert_allclose(viewpoint_configuration(initial, overrides, 3), initial)  # modulo the three
    assert viewpoint_overrides(names, [], []) == []  # the paper: only the start
    np.testing.assert_allclose(viewpoint_configuration(initial, [], 5), initial)
    with pytest.raises(ValueError, match='unknown joints'):
        viewpoint_overrides(names, ['wrist'], [1.0])
    with pytest.raises(ValueError, match='not a multiple'):
        viewpoint_overrides(names, ['arm_x', 'arm_y'], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match='NaN'):
        viewpoint_overrides(names, ['arm_x'], [float('nan')])
