from types import SimpleNamespace

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Header

from tactex_common.conversions import (RAW_CONTACT_FIELDS, cloud_from_msg, cloud_to_msg, ns_from_time,
                                       raw_contacts_from_msg, raw_contacts_to_msg, tactile_contacts_from_msg,
                                       tactile_contacts_to_msg, time_from_ns)
from tactex_interfaces.msg import RawContactArray, TactileContactArray


def test_point_cloud_round_trip():
    rng = np.random.default_rng(0)
    points, normals = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    stamps, ids = rng.uniform(0, 60, 50), rng.integers(0, 15, 50)
    msg = cloud_to_msg(points, normals, stamps, ids, Header(frame_id='world'))
    assert [f.name for f in msg.fields] == ['x', 'y', 'z', 'normal_x', 'normal_y', 'normal_z', 'stamp', 'sensor_id']
    p, n, s, i = cloud_from_msg(msg)
    np.testing.assert_allclose(p, points, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(n, normals, rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(s, stamps)
    np.testing.assert_array_equal(i, ids)


def test_empty_cloud_round_trip():
    p, n, s, i = cloud_from_msg(cloud_to_msg(np.zeros((0, 3)), np.zeros((0, 3)), [], [], Header()))
    assert p.shape == (0, 3) and n.shape == (0, 3) and len(s) == 0


def test_malformed_clouds_are_rejected():
    msg = cloud_to_msg(np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3), np.zeros(3), Header())
    msg.data = msg.data[:10]
    with pytest.raises(ValueError, match='fewer than'):
        cloud_from_msg(msg)
    msg = cloud_to_msg(np.zeros((3, 3)), np.zeros((3, 3)), np.zeros(3), np.zeros(3), Header())
    msg.fields = [f for f in msg.fields if f.name != 'normal_y']
    with pytest.raises(ValueError, match='normal_y'):
        cloud_from_msg(msg)


def test_time_conversion_is_exact():
    for ns in (0, 20_000_000, 59_999_999_999, 10**15 + 7):
        assert ns_from_time(time_from_ns(ns)) == ns


def test_raw_contacts_round_trip_through_cdr_bit_for_bit():
    rng = np.random.default_rng(0)
    columns = {name: rng.normal(size=(5, width) if width > 1 else 5) for name, width in RAW_CONTACT_FIELDS.items()}
    contacts = dict(columns, sensor_id=np.arange(5) * 7, sensor=[f's{i}' for i in range(5)])
    msg = raw_contacts_to_msg(contacts, Header(frame_id='world'))
    assert list(msg.sensor) == ['s0', 's1', 's2', 's3', 's4']
    sensor_ids, arrays = raw_contacts_from_msg(deserialize_message(serialize_message(msg), RawContactArray))
    assert sensor_ids.tolist() == [0, 7, 14, 21, 28]
    for name in RAW_CONTACT_FIELDS:
        np.testing.assert_array_equal(arrays[name], np.reshape(contacts[name], (5, -1)))
    no_contacts = dict({name: [] for name in RAW_CONTACT_FIELDS}, sensor_id=[], sensor=[])
    empty_ids, empty = raw_contacts_from_msg(raw_contacts_to_msg(no_contacts, Header()))
    assert len(empty_ids) == 0 and all(a.shape == (0, RAW_CONTACT_FIELDS[n]) for n, a in empty.items())


def test_raw_contacts_whose_arrays_do_not_fit_are_refused_naming_the_array():
    msg = RawContactArray(sensor_id=[1, 2], sensor=['a', 'b'], sensor_position=[0.0] * 6,
                          sensor_orientation=[0.0] * 8, position_on_sensor=[0.0] * 6, position_on_object=[0.0] * 6,
                          normal_on_object=[0.0] * 5, normal_force=[1.0, 1.0])
    with pytest.raises(ValueError, match='normal_on_object holds 5 numbers'):
        raw_contacts_from_msg(msg)
    with pytest.raises(ValueError, match='raw_contacts sensor holds 1 entries for 2 sensor ids'):
        raw_contacts_from_msg(RawContactArray(sensor_id=[1, 2], sensor=['a']))


def test_tactile_contacts_round_trip_through_cdr_and_refuse_arrays_that_do_not_fit():
    rng = np.random.default_rng(1)
    readings = [SimpleNamespace(sensor_id=i, in_contact=bool(i % 2), position=rng.normal(size=3),
                                normal=rng.normal(size=3), force=float(i)) for i in range(4)]
    msg = tactile_contacts_to_msg(['a', 'b', 'c', 'd'], readings, Header())
    names, in_contact, arrays = tactile_contacts_from_msg(
        deserialize_message(serialize_message(msg), TactileContactArray))
    assert names == ['a', 'b', 'c', 'd'] and in_contact.tolist() == [False, True, False, True]
    np.testing.assert_array_equal(arrays['position'], [r.position for r in readings])
    np.testing.assert_array_equal(arrays['normal'], [r.normal for r in readings])
    assert arrays['force'][:, 0].tolist() == [0.0, 1.0, 2.0, 3.0]
    msg.in_contact = [True]
    with pytest.raises(ValueError, match='in_contact holds 1 entries for 4 sensor ids'):
        tactile_contacts_from_msg(msg)
