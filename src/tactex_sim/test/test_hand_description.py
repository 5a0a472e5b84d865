"""The generated hand URDF: packaged file up to date, loads in PyBullet, dimensions, conventions, sensors."""

import math
import pathlib
import xml.etree.ElementTree as ET

import numpy as np
import pybullet
import pytest

from tactex_sim import hand_description as hd
from tactex_sim.sensor_model import sensors_from_urdf

URDF_TEXT = hd.build_urdf()


@pytest.fixture(scope='module')
def sim():
    """PyBullet DIRECT client with the hand loaded; yields (client, body, joint index by name, link index by name)."""
    client = pybullet.connect(pybullet.DIRECT)
    body = pybullet.loadURDF(hd.default_urdf_path(), useFixedBase=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE,
                             physicsClientId=client)
    infos = [pybullet.getJointInfo(body, index, physicsClientId=client)
             for index in range(pybullet.getNumJoints(body, physicsClientId=client))]
    joints = {info[1].decode(): info[0] for info in infos}
    links = {info[12].decode(): info[0] for info in infos}
    yield client, body, joints, links
    pybullet.disconnect(client)


def _reset(sim, positions):
    client, body, joints, _ = sim
    for name, index in joints.items():
        pybullet.resetJointState(body, index, positions.get(name, 0.0), physicsClientId=client)


def _link_pose(sim, link):
    client, body, _, links = sim
    state = pybullet.getLinkState(body, links[link], computeForwardKinematics=True, physicsClientId=client)
    return np.array(state[4]), np.array(pybullet.getMatrixFromQuaternion(state[5])).reshape(3, 3)


def _collisions(link_name):
    link = ET.fromstring(URDF_TEXT).find(f"link[@name='{link_name}']")
    return [(collision.find('geometry')[0], collision.find('origin')) for collision in link.findall('collision')]


def test_packaged_urdfs_are_the_generated_ones():
    assert pathlib.Path(hd.default_urdf_path()).read_text() == URDF_TEXT
    assert pathlib.Path(hd.default_urdf_path(skin=True)).read_text() == hd.build_urdf(
        hd.HandDimensions(tactile_skin=True))


def test_loads_in_pybullet_with_every_link_inertial_from_the_file(sim):
    client, body, _, links = sim
    inertials = {link.get('name'): link.find('inertial') for link in ET.fromstring(URDF_TEXT).findall('link')}
    assert set(links) | {'world'} == set(inertials)
    for name, index in links.items():
        mass = pybullet.getDynamicsInfo(body, index, physicsClientId=client)[0]
        # Without an <inertial> PyBullet silently uses 1 kg; every moving link must state its own.
        assert mass == pytest.approx(float(inertials[name].find('mass').get('value')))
        assert 0.0 < mass <= 0.5


def test_sensors_are_named_and_shaped_for_the_sensor_model():
    sensors = [sensor.name for sensor in sensors_from_urdf(URDF_TEXT) if not sensor.skin]
    assert len(sensors) >= 6 and len(set(sensors)) == len(sensors)
    # The field's and the vmc's default control points are these sensors.
    assert set(hd.RCP_FRAMES) == {'thumb_tip_sensor', 'index_tip_sensor', 'middle_tip_sensor', 'ring_tip_sensor',
                                  'little_tip_sensor', 'palm_sensor'}
    assert set(hd.RCP_FRAMES) <= set(sensors)
    for name in sensors:
        (geometry, origin), = _collisions(name)
        if name.endswith('_tip_sensor'):
            assert geometry.tag == 'sphere' and origin.get('xyz') == '0 0 0'
        else:
            thickness = float(geometry.get('size').split()[2])
            assert geometry.tag == 'box'
            assert [float(v) for v in origin.get('xyz').split()] == pytest.approx([0.0, 0.0, -thickness / 2])


def test_sensor_ids_follow_the_document_and_match_pybullet_link_order(sim):
    _, _, _, links = sim
    sensors = [sensor.name for sensor in sensors_from_urdf(URDF_TEXT)]
    assert sensors[:3] == ['palm_sensor', 'thumb_proximal_sensor', 'thumb_tip_sensor']
    assert sensors[3:6] == ['index_proximal_sensor', 'index_middle_sensor', 'index_tip_sensor']
    assert sorted(sensors, key=links.get) == sensors


def test_tip_sphere_is_what_touches_at_the_fingertip():
    for finger in hd.FINGERS:
        (sphere, _), = _collisions(f'{finger}_tip_sensor')
        tip_offset = -float(ET.fromstring(URDF_TEXT).find(
            f"joint[@name='{finger}_tip_sensor_joint']/origin").get('xyz').split()[2])
        cylinder, origin = _collisions(f'{finger}_distal')[0]
        assert cylinder.tag == 'cylinder'
        cylinder_end = -float(origin.get('xyz').split()[2]) + float(cylinder.get('length')) / 2
        assert cylinder_end <= tip_offset + 1e-9
        assert float(cylinder.get('radius')) < float(sphere.get('radius'))


def test_wrist_to_middle_fingertip_is_human_sized(sim):
    _reset(sim, {})
    wrist, _ = _link_pose(sim, 'hand_base')
    tip, _ = _link_pose(sim, 'middle_tip_sensor')
    (sphere, _), = _collisions('middle_tip_sensor')
    length = np.linalg.norm(tip - wrist) + float(sphere.get('radius'))
    assert 0.17 <= length <= 0.21


def test_zero_pose_conventions(sim):
    _reset(sim, {})
    wrist, _ = _link_pose(sim, 'hand_base')
    for finger in hd.FOUR_FINGERS:
        tip, _ = _link_pose(sim, f'{finger}_tip_sensor')
        direction = (tip - wrist) / np.linalg.norm(tip - wrist)
        assert direction[2] < -0.98  # fingers hang along world -z
    thumb_tip, _ = _link_pose(sim, 'thumb_tip_sensor')
    index_tip, _ = _link_pose(sim, 'index_tip_sensor')
    assert thumb_tip[1] > index_tip[1] and thumb_tip[0] > 0.02  # thumb on +y, in front of the palm
    for pad in ['palm_sensor'] + [f'{finger}_{phalanx}_sensor' for finger in hd.FOUR_FINGERS
                                  for phalanx in ('proximal', 'middle')]:
        _, rotation = _link_pose(sim, pad)
        # PyBullet reports link poses in single precision.
        assert rotation[:, 2] == pytest.approx([1.0, 0.0, 0.0], abs=1e-6), pad  # pads face the palmar side
        assert rotation[:, 0] == pytest.approx([0.0, 0.0, -1.0], abs=1e-6), pad  # pad +x runs distally


def test_positive_flexion_curls_toward_the_palmar_side(sim):
    for finger in hd.FOUR_FINGERS:
        for joint in ('mcp', 'pip', 'dip'):
            _reset(sim, {})
            straight, _ = _link_pose(sim, f'{finger}_tip_sensor')
            _reset(sim, {f'{finger}_{joint}': 0.5})
            curled, _ = _link_pose(sim, f'{finger}_tip_sensor')
            assert curled[0] - straight[0] > 0.002


def test_thumb_flexion_brings_its_tip_toward_the_curled_index_and_middle_tips(sim):
    curled = {f'{finger}_{joint}': value for finger in ('index', 'middle')
              for joint, value in (('mcp', 0.6), ('pip', 0.8), ('dip', 0.5))}

    def gaps(positions):
        _reset(sim, positions)
        thumb, _ = _link_pose(sim, 'thumb_tip_sensor')
        return np.array([np.linalg.norm(_link_pose(sim, f'{finger}_tip_sensor')[0] - thumb)
                         for finger in ('index', 'middle')])

    open_gaps = gaps(curled)
    for joint in ('thumb_cmc_flexion', 'thumb_mcp', 'thumb_ip'):
        assert np.all(gaps({**curled, joint: 0.4}) < open_gaps - 0.001), joint


def test_every_finger_has_abduction_and_flexion_joints_with_limits(sim):
    client, body, joints, _ = sim
    for finger in hd.FOUR_FINGERS:
        assert {f'{finger}_{joint}' for joint in ('abduction', 'mcp', 'pip', 'dip')} <= set(joints)
    assert {'thumb_cmc_abduction', 'thumb_cmc_flexion', 'thumb_mcp', 'thumb_ip'} <= set(joints)
    movable = [name for name, index in joints.items()
               if pybullet.getJointInfo(body, index, physicsClientId=client)[2] != pybullet.JOINT_FIXED]
    assert len(movable) == len(hd.ARM_JOINTS) + 4 * 4 + 4
    for name in movable:
        lower, upper, effort, velocity = pybullet.getJointInfo(body, joints[name], physicsClientId=client)[8:12]
        assert lower < upper and effort > 0 and velocity > 0, name
    lower, upper, effort, velocity = pybullet.getJointInfo(body, joints['arm_x'], physicsClientId=client)[8:12]
    assert (lower, upper, effort, velocity) == pytest.approx((-0.6, 0.6, 300.0, 0.3))


def test_arm_prismatic_values_are_the_wrist_position(sim):
    _reset(sim, {'arm_x': 0.1, 'arm_y': -0.2, 'arm_z': 0.3, 'wrist_yaw': 1.0, 'wrist_pitch': -0.5})
    wrist, _ = _link_pose(sim, 'hand_base')
    assert wrist == pytest.approx([0.1, -0.2, 0.3], abs=1e-6)


def test_home_posture_is_within_limits_and_holds_stably_at_4ms(sim):
    client, body, joints, _ = sim
    assert not set(hd.HOME_POSITIONS) & set(hd.ARM_JOINTS)
    infos = {name: pybullet.getJointInfo(body, index, physicsClientId=client) for name, index in joints.items()}
    movable = [name for name, info in infos.items() if info[2] != pybullet.JOINT_FIXED]
    for name, value in hd.HOME_POSITIONS.items():
        assert infos[name][8] <= value <= infos[name][9], name
    _reset(sim, hd.HOME_POSITIONS)
    targets = [hd.HOME_POSITIONS.get(name, 0.0) for name in movable]
    pybullet.setGravity(0, 0, -9.81, physicsClientId=client)
    pybullet.setTimeStep(0.004, physicsClientId=client)
    for _ in range(250):
        pybullet.setJointMotorControlArray(body, [joints[name] for name in movable], pybullet.POSITION_CONTROL,
                                           targetPositions=targets, forces=[infos[name][10] for name in movable],
                                           physicsClientId=client)
        pybullet.stepSimulation(physicsClientId=client)
    states = pybullet.getJointStates(body, [joints[name] for name in movable], physicsClientId=client)
    positions = np.array([state[0] for state in states])
    assert np.all(np.isfinite(positions))
    assert np.max(np.abs(positions - targets)) < 0.01
    assert np.max(np.abs([state[1] for state in states])) < 0.01


def test_dimensions_drive_the_model():
    longer = hd.HandDimensions(palm_length=0.12)
    root = ET.fromstring(hd.build_urdf(longer))
    mcp_z = float(root.find("joint[@name='middle_abduction']/origin").get('xyz').split()[2])
    assert mcp_z == pytest.approx(-0.12)
    assert root.find("link[@name='palm']/collision/geometry/box").get('size') == '0.025 0.085 0.12'
    assert math.isclose(float(ET.fromstring(URDF_TEXT).find(
        "joint[@name='middle_abduction']/origin").get('xyz').split()[2]), -0.1)


def test_the_skinned_hand_has_a_skin_on_every_phalanx_and_the_palm_after_the_sensor_links():
    skinned = hd.HandDimensions(tactile_skin=True)
    text = hd.build_urdf(skinned)
    sensors = sensors_from_urdf(text)
    skins = [sensor.name for sensor in sensors if sensor.skin]
    phalanges = {link.get('name') for link in ET.fromstring(text).iter('link')
                 if link.find('collision/geometry/cylinder') is not None and not link.get('name').endswith('_sensor')}
    assert skins == hd.skinned_links(skinned) and set(skins) == phalanges | {'palm'} and len(sensors) == 31
    assert [sensor.name for sensor in sensors[:len(sensors) - len(skins)]] == \
        [sensor.name for sensor in sensors_from_urdf(URDF_TEXT)]
    # The skins are all that differs: the same links, joints and shapes, so the same physics.
    strip = [line for line in text.splitlines() if 'tactile_skin' not in line and 'Tactile skins' not in line]
    assert strip == URDF_TEXT.splitlines()
    assert not any(sensor.skin for sensor in sensors_from_urdf(URDF_TEXT)) and hd.skinned_links() == []
