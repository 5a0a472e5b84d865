import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tactex_sim.sensor_model import (OrientedPointSet, SensorGeometry, read_sensors, rotation_matrix, rotation_z_axis,
                                     sensors_from_urdf)

URDF = """<robot name="r">
  <link name="base"/>
  <link name="tip_sensor"><collision><geometry><sphere radius="0.01"/></geometry></collision></link>
  <link name="pad_sensor"><collision><geometry><box size="0.02 0.02 0.002"/></geometry></collision></link>
  <link name="phalanx">
    <collision><origin xyz="0 0 -0.02"/><geometry><cylinder radius="0.01" length="0.04"/></geometry></collision>
    <collision><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <link name="palm"><collision><origin xyz="0 0 -0.05"/><geometry><box size="0.02 0.08 0.1"/></geometry></collision>
  </link>
  <tactile_skin link="phalanx"/>
  <tactile_skin link="palm"/>
</robot>"""


def contact(sensor_id, on_sensor, force, sensor_position=(0, 0, 0), orientation=(0, 0, 0, 1), true_normal=(0, 0, 1)):
    return {'sensor_id': sensor_id, 'position_on_sensor': np.array(on_sensor, float), 'normal_force': force,
            'sensor_position': np.array(sensor_position, float), 'sensor_orientation': np.array(orientation, float),
            'normal_on_object': np.array(true_normal, float)}


def columns(*contacts):
    """The contacts as the columns read_sensors takes (a RawContactArray's)."""
    return {key: np.array([c[key] for c in contacts]) for key in contacts[0]}


def test_sensors_come_from_the_urdf_in_order():
    sensors = sensors_from_urdf(URDF)
    assert sensors == [SensorGeometry('tip_sensor', 'sphere', 0.01), SensorGeometry('pad_sensor', 'pad'),
                       SensorGeometry('phalanx', 'capsule', 0.01, (0.0, 0.0, 0.0), (0.0, 0.0, -0.04)),
                       SensorGeometry('palm', 'box', 0.0, (0.0, 0.0, -0.05), (0.01, 0.04, 0.05))]
    assert [sensor.skin for sensor in sensors] == [False, False, True, True]


def test_a_skin_on_an_unknown_link_or_shape_is_named():
    with pytest.raises(ValueError, match="tactile skin on unknown link 'wing'"):
        sensors_from_urdf(URDF.replace('link="palm"/>', 'link="wing"/>'))
    with pytest.raises(ValueError, match="tactile skin link 'base' has no axis-aligned cylinder or box"):
        sensors_from_urdf(URDF.replace('link="palm"/>', 'link="base"/>'))


def test_sphere_normal_is_estimated_from_the_contact_location_on_the_sensor():
    sensors = sensors_from_urdf(URDF)
    # true object normal deliberately different: the estimate must not use it
    readings = read_sensors(sensors, columns(contact(0, [0.0, 0.01, 0.0], 1.0, true_normal=(1, 0, 0))), 0.05, 0.0,
                            np.random.default_rng(0))
    assert readings[0].in_contact and not readings[1].in_contact
    # the object touches the sphere at +y: its outward normal there points back to the sphere centre
    np.testing.assert_allclose(readings[0].normal, [0, -1, 0])
    np.testing.assert_allclose(readings[0].position, [0, 0.01, 0])


def test_a_reading_at_the_sphere_centre_takes_the_sensor_axis_as_a_unit_normal():
    sensors = sensors_from_urdf(URDF)
    # A quaternion the tactile node accepts (within UNIT_TOLERANCE of unit) but not of unit length.
    unit = np.array([0.3, 0.2, 0.1, 0.9]) / np.linalg.norm([0.3, 0.2, 0.1, 0.9])
    raw = columns(contact(0, [0.0, 0.0, 0.0], 1.0, orientation=tuple(1.0009 * unit)))
    normal = read_sensors(sensors, raw, 0.05, 0.0, np.random.default_rng(0))[0].normal
    np.testing.assert_allclose(normal, -Rotation.from_quat(unit).as_matrix()[:, 2], atol=1e-12)
    assert np.linalg.norm(normal) == pytest.approx(1.0, abs=1e-12)


def test_pad_normal_is_the_pad_axis_and_true_normals_are_an_option():
    sensors = sensors_from_urdf(URDF)
    rotated = (np.sin(np.pi / 4), 0, 0, np.cos(np.pi / 4))  # 90 deg about x: z axis -> -y
    raw = columns(contact(1, [0, 0, 0], 1.0, orientation=rotated, true_normal=(0, 0, 1)))
    # the pad faces -y, so the object it touches faces +y
    np.testing.assert_allclose(read_sensors(sensors, raw, 0.05, 0.0, np.random.default_rng(0))[1].normal, [0, 1, 0],
                               atol=1e-12)
    np.testing.assert_allclose(read_sensors(sensors, raw, 0.05, 0.0, np.random.default_rng(0), 'true')[1].normal,
                               [0, 0, 1])
    np.testing.assert_allclose(rotation_z_axis(rotated), [0, -1, 0], atol=1e-12)


def test_rotation_matrix_of_a_quaternion_matches_scipy_and_normalises():
    quaternions = np.random.default_rng(3).normal(size=(200, 4))  # not unit: the matrix normalises
    for quaternion in quaternions:
        matrix = rotation_matrix(quaternion)
        np.testing.assert_allclose(matrix, Rotation.from_quat(quaternion).as_matrix(), atol=1e-15)
        np.testing.assert_allclose(matrix @ matrix.T, np.eye(3), atol=1e-14)


def test_phalanx_skin_normal_points_to_the_nearest_point_of_its_axis():
    sensors = sensors_from_urdf(URDF)
    rotated = (np.sin(np.pi / 4), 0, 0, np.cos(np.pi / 4))  # 90 deg about x: the phalanx's axis (-z) along +y
    at = np.array([0.1, 0.0, 0.0])
    side = contact(2, at + [0.0, 0.03, 0.01], 1.0, sensor_position=at, orientation=rotated, true_normal=(1, 0, 0))
    joint = contact(2, at + [0.0, -0.01, 0.0], 1.0, sensor_position=at, orientation=rotated)  # the joint sphere
    for raw, expected in ((side, [0, 0, -1]), (joint, [0, 1, 0])):
        reading = read_sensors(sensors, columns(raw), 0.05, 0.0, np.random.default_rng(0))[2]
        np.testing.assert_allclose(reading.normal, expected, atol=1e-12)


def test_palm_skin_normal_is_the_touched_face_and_its_location_the_strongest_contact():
    sensors = sensors_from_urdf(URDF)
    back, side = contact(3, [-0.01, 0.0, -0.03], 0.2), contact(3, [0.0, 0.04, -0.09], 0.1)
    reading = read_sensors(sensors, columns(back, side), 0.05, 0.0, np.random.default_rng(0))[3]
    np.testing.assert_allclose(reading.position, [-0.01, 0.0, -0.03])  # not the mean, inside the palm
    np.testing.assert_allclose(reading.normal, [1, 0, 0])
    side['normal_force'] = 0.3
    reading = read_sensors(sensors, columns(back, side), 0.05, 0.0, np.random.default_rng(0))[3]
    np.testing.assert_allclose(reading.normal, [0, -1, 0])


def test_force_threshold_location_weighting_and_noise():
    sensors = sensors_from_urdf(URDF)
    raw = columns(contact(0, [0.01, 0, 0], 0.03), contact(0, [0, 0.01, 0], 0.01))
    assert read_sensors(sensors, raw, 0.05, 0.0, np.random.default_rng(0))[0].in_contact is False
    reading = read_sensors(sensors, raw, 0.01, 0.0, np.random.default_rng(0))[0]
    np.testing.assert_allclose(reading.position, [0.0075, 0.0025, 0])
    noisy = [read_sensors(sensors, raw, 0.01, 0.001, np.random.default_rng(s))[0].position for s in range(400)]
    assert abs(np.std(np.array(noisy)[:, 0]) - 0.001) < 0.0002


def test_interleaved_points_are_grouped_per_sensor_and_unknown_sensors_ignored():
    sensors = sensors_from_urdf(URDF)
    tip = [contact(0, [0.01, 0, 0], 0.03), contact(0, [0, 0.01, 0], 0.01)]
    pad = contact(1, [0.002, 0.001, 0], 0.5)
    alone = read_sensors(sensors, columns(*tip), 0.01, 0.0, np.random.default_rng(0))[0]
    mixed = read_sensors(sensors, columns(tip[0], pad, contact(99, [0, 0, 0], 9.0), tip[1]), 0.01, 0.0,
                         np.random.default_rng(0))
    assert len(mixed) == len(sensors) and [r.in_contact for r in mixed] == [True, True, False, False]
    assert mixed[0].position.tolist() == alone.position.tolist() and mixed[0].force == alone.force
    np.testing.assert_allclose(mixed[1].position, [0.002, 0.001, 0])


def test_point_set_keeps_readings_a_minimum_distance_apart_in_arrival_order():
    points = OrientedPointSet(0.01)
    assert points.add([0.0, 0.0, 0.0], [0, 0, 1], 0.0, 0)
    assert not points.add([0.009, 0.002, 0.003], [1, 0, 0], 1.0, 1)   # 9.7 mm from the first
    assert points.add([0.011, 0.0, 0.0], [1, 0, 0], 2.0, 1)           # another voxel would not matter
    assert not points.add([0.0205, 0.0, 0.0], [1, 0, 0], 3.0, 2)      # 9.5 mm from the last, across a cell edge
    assert points.add([-0.0101, 0.0, 0.0], [0, 1, 0], 4.0, 3)
    p, n, stamps, ids = points.arrays()
    assert len(points) == 3 and stamps.tolist() == [0.0, 2.0, 4.0] and ids.tolist() == [0, 1, 3]
    distances = np.linalg.norm(p[:, None] - p[None], axis=-1)
    assert np.min(distances[np.triu_indices(3, 1)]) >= 0.01


def test_point_set_keeps_the_first_reading_per_voxel():
    points = OrientedPointSet(0.01, 'voxel')
    assert points.add([0.001, 0.001, 0.001], [0, 0, 1], 0.0, 0)
    assert not points.add([0.009, 0.002, 0.003], [1, 0, 0], 1.0, 1)
    assert points.add([0.011, 0.0, 0.0], [1, 0, 0], 2.0, 1)
    p, n, stamps, ids = points.arrays()
    assert len(points) == 2 and stamps.tolist() == [0.0, 2.0] and ids.tolist() == [0, 1]
    np.testing.assert_allclose(n[0], [0, 0, 1])
    with pytest.raises(ValueError, match="'grid'"):
        OrientedPointSet(0.01, 'grid')


def test_estimated_normals_agree_with_the_simulator_on_a_real_contact(touch_box_top):
    """A fingertip pressed onto the box top: the sensor estimate and PyBullet's normal both point up (+z)."""
    from tactex_sim.hand_description import default_urdf_path
    contacts, _ = touch_box_top()
    sensors = sensors_from_urdf(open(default_urdf_path()).read())
    touching = [r for r in read_sensors(sensors, contacts, 0.0, 0.0, np.random.default_rng(0)) if r.in_contact]
    assert touching and all(sensors[r.sensor_id].kind == 'sphere' for r in touching)  # fingertips first
    for reading in touching:
        if reading.in_contact:
            true = read_sensors(sensors, contacts, 0.0, 0.0, np.random.default_rng(0), 'true')[reading.sensor_id]
            assert reading.normal @ true.normal > 0.7  # same hemisphere as the simulator's outward normal
            assert true.normal[2] > 0.7
