"""HandKinematics against PyBullet on the tactex hand: frame positions, linear Jacobians, limits, errors."""

import numpy as np
import pybullet
import pytest

from tactex_sim.hand_description import HOME_POSITIONS, RCP_FRAMES, default_urdf_path
from tactex_vmc.kinematics import HandKinematics


@pytest.fixture(scope='module')
def kinematics():
    return HandKinematics(default_urdf_path(), RCP_FRAMES)


@pytest.fixture(scope='module')
def sim():
    """PyBullet DIRECT client with the hand; yields (client, body, movable joint names in PyBullet dof order,
    joint index by name, link index by name)."""
    client = pybullet.connect(pybullet.DIRECT)
    body = pybullet.loadURDF(default_urdf_path(), useFixedBase=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
                             physicsClientId=client)
    infos = [pybullet.getJointInfo(body, index, physicsClientId=client)
             for index in range(pybullet.getNumJoints(body, physicsClientId=client))]
    dof_order = [info[1].decode() for info in infos if info[2] != pybullet.JOINT_FIXED]
    joints = {info[1].decode(): info[0] for info in infos}
    links = {info[12].decode(): info[0] for info in infos}
    yield client, body, dof_order, joints, links
    pybullet.disconnect(client)


def _random_configurations(kinematics, count=10):
    rng = np.random.default_rng(7)
    return [rng.uniform(kinematics.lower, kinematics.upper) for _ in range(count)]


def test_joint_order_and_limits_match_the_urdf(kinematics, sim):
    client, body, dof_order, joints, _ = sim
    assert sorted(kinematics.joint_names) == sorted(dof_order)
    assert kinematics.nq == len(kinematics.joint_names) == 26
    for index, name in enumerate(kinematics.joint_names):
        lower, upper, effort, velocity = pybullet.getJointInfo(body, joints[name], physicsClientId=client)[8:12]
        assert (kinematics.lower[index], kinematics.upper[index]) == pytest.approx((lower, upper))
        assert kinematics.model.effortLimit[index] == pytest.approx(effort)
        assert kinematics.velocity_limit[index] == pytest.approx(velocity)


def test_index_of_maps_external_orderings(kinematics):
    names = ['thumb_ip', 'arm_x', 'index_mcp']
    indices = kinematics.index_of(names)
    assert [kinematics.joint_names[i] for i in indices] == names
    with pytest.raises(ValueError, match='no_such_joint'):
        kinematics.index_of(['arm_x', 'no_such_joint'])


def test_positions_agree_with_pybullet_link_frames(kinematics, sim):
    client, body, _, joints, links = sim
    for q in _random_configurations(kinematics):
        for name, value in zip(kinematics.joint_names, q):
            pybullet.resetJointState(body, joints[name], value, physicsClientId=client)
        expected = [pybullet.getLinkState(body, links[frame], computeForwardKinematics=True,
                                          physicsClientId=client)[4] for frame in RCP_FRAMES]
        np.testing.assert_allclose(kinematics.positions(q), expected, atol=1e-6)
        np.testing.assert_allclose(kinematics.forward(q)[0], expected, atol=1e-6)


def test_linear_jacobians_agree_with_pybullet(kinematics, sim):
    client, body, dof_order, joints, links = sim
    columns = kinematics.index_of(dof_order)
    for q in _random_configurations(kinematics):
        for name, value in zip(kinematics.joint_names, q):
            pybullet.resetJointState(body, joints[name], value, physicsClientId=client)
        q_pybullet = list(q[columns])
        jacobians = kinematics.forward(q)[1]
        for frame, jacobian in zip(RCP_FRAMES, jacobians):
            # PyBullet 3.2.7 takes localPosition in the URDF link frame (despite docs saying the centre-of-mass
            # frame: passing the link origin in COM coordinates is off by the COM offset), so the origin is 0.
            linear, _ = pybullet.calculateJacobian(body, links[frame], [0.0, 0.0, 0.0], q_pybullet,
                                                   [0.0] * len(q_pybullet), [0.0] * len(q_pybullet),
                                                   physicsClientId=client)
            np.testing.assert_allclose(jacobian[:, columns], np.array(linear), atol=1e-6)


def test_thumb_can_pinch_the_index_and_middle_fingertips(kinematics):
    """Damped least squares on the thumb-to-fingertip vector, from the home posture, within limits."""
    q_home = np.zeros(kinematics.nq)
    q_home[kinematics.index_of(list(HOME_POSITIONS))] = list(HOME_POSITIONS.values())
    thumb = RCP_FRAMES.index('thumb_tip_sensor')
    for finger in ('index', 'middle'):
        other = RCP_FRAMES.index(f'{finger}_tip_sensor')
        moving = kinematics.index_of([name for name in kinematics.joint_names
                                      if name.startswith(('thumb_', f'{finger}_'))])
        q = q_home.copy()
        for _ in range(100):
            positions, jacobians = kinematics.forward(q)
            gap = positions[other] - positions[thumb]
            jacobian = (jacobians[thumb] - jacobians[other])[:, moving]
            step = jacobian.T @ np.linalg.solve(jacobian @ jacobian.T + 1e-4 * np.eye(3), gap)
            q[moving] = np.clip(q[moving] + step, kinematics.lower[moving], kinematics.upper[moving])
        # Tip spheres (radius ~ 1 cm) touch well before their centres meet.
        assert np.linalg.norm(gap) < 0.005, finger


def test_errors_name_the_problem(kinematics, tmp_path):
    with pytest.raises(ValueError, match='nonexistent_sensor'):
        HandKinematics(default_urdf_path(), ['palm_sensor', 'nonexistent_sensor'])
    with pytest.raises(FileNotFoundError):
        HandKinematics(tmp_path / 'missing.urdf', RCP_FRAMES)
    with pytest.raises(ValueError, match='shape'):
        kinematics.positions(np.zeros(kinematics.nq - 1))
    with pytest.raises(ValueError, match='shape'):
        kinematics.forward(np.zeros((2, kinematics.nq)))
