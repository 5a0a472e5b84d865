import numpy as np
import pytest
from std_msgs.msg import Header

from tactex_common.conversions import cloud_from_msg, cloud_to_msg, ns_from_time, time_from_ns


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
